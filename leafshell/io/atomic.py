"""Files replaced atomically: written to a temporary file beside them, flushed, renamed over.

A process killed at any moment leaves either the old or the new file, never a partial one.
The files get the usual permissions (0666 less the umask, e.g. 0644), not mkstemp's 0600.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temporary_beside(path, suffix=".tmp") -> Path:
    """A new empty file in ``path``'s folder (hidden name, mode 0666 & ~umask); the caller
    renames it over ``path`` (os.replace) or deletes it."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".", suffix=suffix)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())
    return Path(tmp)


def fsync(path) -> None:
    """Flush the file ``path``'s data to the disk (os.fsync)."""
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def replace_with(path, write, suffix=".tmp") -> None:
    """Replace ``path`` by a file that ``write(tmp_path)`` fills; atomic, synced to disk."""
    path = Path(path)
    tmp = temporary_beside(path, suffix)
    try:
        write(tmp)
        fsync(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename is None:  # name the file (a full disk's error names none)
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(path, data: bytes) -> None:
    """``path`` := ``data``, atomically."""
    replace_with(path, lambda tmp: Path(tmp).write_bytes(data))


def write_text(path, text: str) -> None:
    """``path`` := ``text`` (UTF-8), atomically."""
    write_bytes(path, text.encode("utf-8"))
