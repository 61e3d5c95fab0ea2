"""Locks in the form compiler's cache: who compiles a form, and waiting for them out loud.

FFCx marks a form as being compiled by creating its ``NAME.c`` in the cache and marks it
done with ``NAME.c.cached``; every other process that needs the form waits for the mark,
silently, up to the JIT timeout. A process killed while it compiles (SIGKILL, SIGTERM,
Ctrl-C: FFCx cleans up only after an Exception) leaves the ``.c`` behind without the mark,
and every later process that needs that form waited the whole timeout and failed.

:func:`install` replaces FFCx's wait (``ffcx.codegeneration.jit.get_cached_module``) by one
that knows the compiling process: a process creates ``NAME.c`` only while it holds an
exclusive flock on ``NAME.c.owner``, which names it (pid, host, start), and keeps that lock
until the form is compiled (the kernel lets go of it when the process dies, however it dies).
A process that finds ``NAME.c`` without the mark tries that lock: held, it waits (saying
after :data:`SAY_AFTER` seconds whom it waits for, and every :data:`SAY_EVERY` seconds after
that); free although the owner file names a process, that process is gone, and the waiting
one takes the lock over at once (``NAME.c`` renamed to ``NAME.c.stale``) and compiles the
form itself. A ``NAME.c`` that no owner file names (a compile by a process without this
protocol) is taken over once nothing has touched its files for :data:`STALE_AFTER` seconds,
as :func:`clear_stale_locks` does.

:func:`ensure_home` gives a process without HOME the account's home folder (ADIOS2 crashes
without HOME), :func:`check_cache_dir` refuses a cache folder that cannot be written.
"""

from __future__ import annotations

import fcntl
import importlib
import json
import os
import socket
import sys
import threading
import time
from pathlib import Path

STALE_AFTER = 900.0  # s; the largest form here (koiter-hhj) generates and compiles in ~30 s
SAY_AFTER = 2.0  # s of waiting for another process's compile before saying so
SAY_EVERY = 60.0  # s between the reminders after that
POLL = 0.1  # s between looks at the cache while waiting
OWNER = ".owner"  # NAME.c.owner: the lock (and name) of the process compiling NAME

_owned = threading.local()  # the owner files this thread holds, released when its compile returns
_original = {}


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
        if _untouched_for(cache, name, names, now) <= older_than:
            continue
        c = cache / name
        try:
            os.replace(c, c.with_suffix(".c.stale"))
        except FileNotFoundError:  # another process renamed it first
            continue
        renamed.append(c)
    return renamed


def _untouched_for(cache: Path, c_name: str, names, now: float) -> float:
    """Seconds since any file NAME.* of the form ``c_name`` (NAME.c) was modified (0 if gone)."""
    prefix = c_name[:-1]  # "NAME."
    try:
        return now - max((cache / n).stat().st_mtime for n in names if n.startswith(prefix))
    except (FileNotFoundError, ValueError):
        return 0.0


# ----------------------------------------------------------------------------- lock holders
def _start_ticks(pid) -> str:
    """The start time of process ``pid`` in clock ticks since boot ('' if it does not run)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return ""


def _boot_id() -> str:
    try:
        with open("/proc/sys/kernel/random/boot_id") as f:
            return f.read().strip()
    except OSError:
        return ""


def process_record(**extra) -> dict:
    """This process as a lock's holder: pid, host, boot id, start time (clock ticks), since
    (now, local time), and ``extra``."""
    return {"pid": os.getpid(), "host": socket.gethostname(), "boot": _boot_id(), "start": _start_ticks(os.getpid()),
            "since": time.strftime("%Y-%m-%d %H:%M:%S"), **extra}


def record_alive(info: dict) -> bool:
    """False if ``info`` (a :func:`process_record`) names a process of this machine that has
    ended (its pid no longer runs, or runs another process, or the machine restarted since);
    a process of another machine counts as alive."""
    if info.get("host") != socket.gethostname():
        return True
    if info.get("boot") and info["boot"] != _boot_id():
        return False
    start = _start_ticks(info.get("pid"))
    return bool(start) and start == info.get("start", start)


def read_record(fd) -> dict:
    """The record in the lock file ``fd`` ({} if empty or unreadable)."""
    try:
        data = os.pread(fd, 4096, 0)
        return json.loads(data) if data.strip() else {}
    except (OSError, ValueError):
        return {}


def write_record(fd, info: dict | None):
    """Replace the lock file ``fd``'s content by ``info`` (nothing for None), synced."""
    os.ftruncate(fd, 0)
    if info is not None:
        os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
    os.fsync(fd)


def take_flock(path, flock=None):
    """An fd of ``path`` (created if missing) that holds its exclusive flock, or None if
    another process holds it (or removed the file meanwhile: then try again). ``flock(fd)``
    (default: fcntl.flock, non-blocking; BlockingIOError when held) takes the lock."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        (flock or (lambda f: fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)))(fd)
        if os.path.samestat(os.fstat(fd), os.stat(path)):
            fd, taken = None, fd
            return taken
    except (BlockingIOError, FileNotFoundError):
        pass
    finally:
        if fd is not None:
            os.close(fd)
    return None


def release_flock(fd, path):
    """Remove the lock file ``path`` and let go of it (``fd`` from :func:`take_flock`)."""
    try:
        Path(path).unlink(missing_ok=True)  # while holding it: a process that opened it meanwhile sees it gone
    finally:
        os.close(fd)


def _describe(info: dict) -> str:
    return f"pid {info.get('pid', '?')} on {info.get('host', '?')} (compiling since {info.get('since', '?')})"


def _tell(text: str):
    print(f"note: {text}", file=sys.stderr, flush=True)


def get_cached_module(module_name, object_names, cache_dir, timeout):
    """FFCx's ``get_cached_module`` with owners (see the module docstring): (None, None) when
    this process is to compile the form (it holds NAME.c.owner until its compile returns),
    else the compiled objects and module once the form is ready; TimeoutError after
    ``timeout`` seconds of waiting for a live owner."""
    cache = Path(cache_dir)
    cache.mkdir(parents=True, exist_ok=True)
    c = cache / f"{module_name}.c"
    ready, owner = c.with_suffix(".c.cached"), c.with_suffix(".c" + OWNER)
    start = time.monotonic()
    said = None
    while True:
        if ready.exists():
            return _original["get_cached_module"](module_name, object_names, cache_dir, timeout)
        fd = take_flock(owner)
        if fd is not None:
            previous = read_record(fd)
            if ready.exists():
                release_flock(fd, owner)
                continue
            if c.exists() and previous:  # its owner held the lock until it died
                os.replace(c, c.with_suffix(".c.stale"))
                _tell(f"{c.name} in {cache}: the compile of {_describe(previous)} did not finish (the process is "
                      f"gone); compiling it here")
            elif c.exists() and _untouched_for(cache, c.name, os.listdir(cache), time.time()) > STALE_AFTER:
                os.replace(c, c.with_suffix(".c.stale"))  # no owner named, untouched for long: a killed compile
            write_record(fd, process_record())
            try:
                with open(c, "x"):
                    pass
            except FileExistsError:  # made by a process that takes no owner lock: wait for it
                write_record(fd, None)
                release_flock(fd, owner)
            else:
                held = getattr(_owned, "files", None)
                if held is None:
                    held = _owned.files = []
                held.append((fd, owner))
                return None, None
            previous = {}
        waited = time.monotonic() - start
        if waited > timeout:
            raise TimeoutError(f"JIT compilation of {c.name} in {cache}: waited {waited:.0f} s for another process to "
                               f"compile it; if none does, remove {c}")
        if waited > SAY_AFTER and (said is None or waited - said > SAY_EVERY):
            said = waited
            whom = _describe(_peek(owner)) if owner.exists() else "a process that names no owner"
            _tell(f"waiting {waited:.0f} s for {whom} to compile {c.name} in {cache} (up to {timeout} s)")
        time.sleep(POLL)


def _peek(path: Path) -> dict:
    try:
        return json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        return {}


def _releasing(compile_):
    """``compile_`` (FFCx's compile_forms or compile_expressions) that lets go of the owner
    files taken during it once it returns or fails (the ``.cached`` mark is then written, or
    the ``.c`` renamed ``.failed``)."""
    def compile_and_release(*args, **kwargs):
        held = getattr(_owned, "files", None)
        if held is None:
            held = _owned.files = []
        mark = len(held)
        try:
            return compile_(*args, **kwargs)
        finally:
            while len(held) > mark:
                release_flock(*held.pop())

    compile_and_release.__wrapped__ = compile_
    return compile_and_release


def install():
    """Put the owner protocol into FFCx's JIT (idempotent; every compile in this process then
    follows it)."""
    jit = importlib.import_module("ffcx.codegeneration.jit")
    if _original:
        return
    _original["get_cached_module"] = jit.get_cached_module
    jit.get_cached_module = get_cached_module
    for name in ("compile_forms", "compile_expressions"):
        _original[name] = getattr(jit, name)
        setattr(jit, name, _releasing(getattr(jit, name)))


# ----------------------------------------------------------------------------- folders that work
def ensure_home() -> None:
    """Give a process without HOME the account's home folder (ADIOS2 reads $HOME and crashes
    without it; Python's own look-ups use the same folder)."""
    if os.environ.get("HOME"):
        return
    try:
        import pwd

        home = pwd.getpwuid(os.getuid()).pw_dir
    except (ImportError, KeyError):
        home = ""
    os.environ["HOME"] = home or "/"


def check_cache_dir(cache_dir) -> str:
    """'' if the form cache ``cache_dir`` exists or can be made and is writable, else what is
    wrong with it, in words (makes the folder)."""
    path = Path(cache_dir)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"the form cache {path} cannot be made ({exc.strerror})"
    if not os.access(path, os.W_OK | os.X_OK):
        return f"the form cache {path} is not writable"
    return ""
