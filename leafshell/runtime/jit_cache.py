"""Stale locks in the form compiler's cache.

FFCx marks a form as being compiled by creating its ``NAME.c`` in the cache and marks it
done with ``NAME.c.cached``; every other process that needs the form waits for the mark,
up to the JIT timeout. A process killed while it compiles (SIGKILL, SIGTERM, Ctrl-C: FFCx
cleans up only after an Exception) leaves the ``.c`` behind without the mark, and every
later process that needs that form waits the whole timeout and fails.
:func:`clear_stale_locks` renames such leftovers (to ``NAME.c.stale``) once nothing has
touched them for STALE_AFTER seconds, so the next process compiles the form again.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

STALE_AFTER = 900.0  # s; the largest form here (koiter-hhj) generates and compiles in ~30 s


def clear_stale_locks(cache_dir, older_than: float = STALE_AFTER) -> list[Path]:
    """Rename every ``*.c`` in ``cache_dir`` that has no ``.c.cached`` mark and whose files
    (``NAME.*``) were all last modified more than ``older_than`` seconds ago. Returns the
    renamed paths. Safe to call from several processes at once."""
    cache = Path(cache_dir)
    try:
        names = set(os.listdir(cache))  # one listing: the cache holds thousands of files
    except (FileNotFoundError, NotADirectoryError):
        return []
    now = time.time()
    renamed = []
    for name in names:
        if not name.endswith(".c") or name + ".cached" in names:
            continue
        prefix = name[:-1]  # "NAME."
        try:
            latest = max((cache / n).stat().st_mtime for n in names if n.startswith(prefix))
        except FileNotFoundError:  # removed meanwhile
            continue
        if now - latest <= older_than:
            continue
        c = cache / name
        try:
            os.replace(c, c.with_suffix(".c.stale"))
        except FileNotFoundError:  # another process renamed it first
            continue
        renamed.append(c)
    return renamed
