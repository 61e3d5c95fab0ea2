"""The cases of docs/reliability.md: bad input, output folders, restarts, under one and two ranks.

COARSE stands for ``--set R=0.5 --set h_lamina=2.0 --set eps0_max=0.004`` (a small leaf, 2763
unknowns, flat up to eps0 = 0.004). Each case prepares a folder (a plain file, a finished run,
a damaged checkpoint, a run still going on, a full disk, ...), runs
``leafshell`` as a user would, and records the exit code, the first line it printed on
stderr (stdout if none) and what it wrote (the files of the case folder that changed).
Process ids, host names and times in the line read PID, HOST and TIME.

    python scripts/reliability_cases.py          # prints the table of docs/reliability.md
    python scripts/reliability_cases.py 3 7      # only the rows of cases 3 and 7

Run it from the repository root (about 5 minutes). tests/test_reliability_cases.py runs every
case, checks its expected exit code and message, and that its row is in docs/reliability.md.
The cases on a full disk and a read-only folder mount a small tmpfs: they need root (the
script leaves their rows out, the test skips them, elsewhere).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COARSE = ["--set", "R=0.5", "--set", "h_lamina=2.0", "--set", "eps0_max=0.004", "--quiet"]
TIMEOUT = 300  # s; a case that hangs fails


@dataclass(frozen=True)
class Case:
    """argv: leafshell's arguments, run in the case folder where OUT is the output folder and
    FILE a file; setup: what OUT (or FILE) holds first (see SETUPS); code: the expected exit
    code; message: text the first line must contain (None: no line); ranks: MPI ranks (mpiexec if > 1);
    unset: environment variables removed for the run."""

    argv: tuple
    setup: str
    code: int
    message: str | None
    ranks: int = 1
    unset: tuple = ()

    def shown(self) -> str:
        words = " ".join(a or '""' for a in self.argv if a != "--quiet").replace(" ".join(COARSE[:-1]), "COARSE")
        mpi = "mpiexec -n 2 " if self.ranks > 1 else ""
        env = "".join(f"env -u {v} " for v in self.unset)
        return f"`{env}{mpi}leafshell {words}` ({SETUPS[self.setup]})"


SETUPS = {
    "none": "OUT absent",
    "plain": "run in an empty folder",
    "finished": "OUT holds a finished run",
    "file": "OUT is a file",
    "path_only": "OUT holds path.h5, config.toml, no checkpoint",
    "bad_newest": "OUT: killed run, checkpoint.npz truncated",
    "bad_both": "OUT: killed run, both checkpoints truncated",
    "short_path": "OUT: killed run, path.h5 cut to 1 row",
    "toml_outside": "FILE: `E_v = 3000` beside `[leaf]`",
    "toml_table": "FILE: a `[mesh]` table",
    "sweep_collide": "FILE: grid `h = [0.1, 0.1]`",
    "not_a_run": "OUT an empty folder",
    "no_file": "FILE absent",
    "running": "a run into OUT is at work",
    "foreign": "OUT holds another tool's config.toml, summary.json, states/README.txt, states/mydata.npz, "
               "displacement.bp/mine.txt",
    "finished_note": "OUT holds a finished run and notes.txt",
    "finished_foreign_state": "OUT holds a finished run and states/notes.txt",
    "bad_states": "OUT: killed run, states/*.npz truncated, checkpoints whole",
    "bad_vtx": "OUT: killed run, displacement.bp/data.0 truncated",
    "bad_config": "OUT: killed run, config.toml not UTF-8",
    "empty_path": "OUT holds a finished run, path.h5 of 0 bytes",
    "half_path": "OUT holds a finished run, path.h5 cut to half",
    "non_utf8": "FILE: not UTF-8",
    "dangling": "OUT a symlink to a missing folder",
    "loop": "OUT a symlink to itself",
    "sweep_out_file": "FILE: `out = \"OUT\"`, OUT is a file",
    "sweep_out_empty": "FILE: `out = \"\"`",
    "sweep_running": "FILE: `out = \"OUT\"`, a run into OUT is at work",
    "full_disk": "OUT on a full disk: a 600 KiB tmpfs",
    "read_only": "OUT holds a finished run, on a read-only file system",
}
NEEDS_ROOT = ("full_disk", "read_only")  # they mount a tmpfs

RUN = ("run", "--out", "OUT")
CASES = (
    Case((*RUN, "--set", "sample_nx=0"), "finished", 2, "sample_nx: must be >= 5, got 0"),
    Case((*RUN, "--set", "seed_amplitude=inf"), "none", 2, "seed_amplitude: must be a finite number, got inf"),
    Case((*RUN, "--set", "taper_tip=nan"), "none", 2, "taper_tip: must be a finite number, got nan"),
    Case((*RUN, "--set", "W=true"), "none", 2, "W: expects a number, got True"),
    Case((*RUN, "--set", "cells_across_vein=4.9"), "none", 2, "cells_across_vein: expects an integer, got 4.9"),
    Case((*RUN, "--set", "outline=abc"), "none", 2, "outline: expects a list of [x, y] points"),
    Case((*RUN, "--set", "eps0_stations=0.001"), "none", 2, "eps0_stations: expects a list of numbers"),
    Case(("run", "FILE", "--out", "OUT"), "toml_outside", 2, "E_v outside [leaf]"),
    Case(("run", "FILE", "--out", "OUT"), "toml_table", 2, "unknown table(s) [mesh]"),
    Case((*RUN, "--set", "h_lamina=0.002"), "none", 2, "GB), above max_dofs = 500,000"),
    Case((*RUN, *COARSE), "file", 2, "--out OUT: exists and is not a folder"),
    Case(("run", "--out", "OUT/sub", *COARSE), "file", 2, "--out OUT/sub: cannot write in OUT"),
    Case((*RUN, *COARSE), "finished", 2, "OUT holds a run"),
    Case((*RUN, *COARSE, "--restart"), "none", 2, "OUT: no checkpoint to resume from"),
    Case((*RUN, *COARSE, "--restart"), "path_only", 2, "OUT: no checkpoint to resume from"),
    Case((*RUN, *COARSE, "--restart", "--set", "E_v=3000", "--set", "eps0_max=0.006"), "finished", 2,
         "OUT was run with another configuration (E_v: 1000.0 -> 3000.0)"),
    Case((*RUN, *COARSE, "--restart", "--set", "eps0_max=0.002"), "finished", 2,
         "eps0_max = 0.002 is below the run's 0.004"),
    Case((*RUN, *COARSE, "--restart"), "finished", 0, "the run is finished (eps0 = 0.004); nothing to resume"),
    Case((*RUN, *COARSE, "--restart", "--overwrite"), "finished", 2, "not allowed with argument"),
    Case((*RUN, *COARSE, "--restart"), "bad_both", 2, "no checkpoint left to resume from"),
    Case((*RUN, *COARSE, "--restart"), "short_path", 2, "OUT/path.h5 has 1 of the checkpoint's"),
    Case(("plot", "OUT"), "not_a_run", 2, "OUT is not a run folder (no path.h5)"),
    Case(("sweep", "FILE"), "sweep_collide", 2, "share the folder 'h=0.1'"),
    Case(("sweep", "FILE"), "no_file", 2, "leafshell sweep: FILE: cannot read (No such file or directory)"),
    Case((*RUN, *COARSE, "--set", "newton_max_it=2", "--set", "descent_step=1e-12", "--set",
          "newton_step_limit=1e-9"), "none", 3, "computation failed: minimum step"),
    Case((*RUN, *COARSE, "--set", "eps0_start=0.0125", "--set", "eps0_max=0.0126", "--set", "branch_switch=false"),
         "none", 1, None),
    Case((*RUN, *COARSE, "--overwrite"), "finished", 0, None),
    Case((*RUN, *COARSE, "--restart"), "bad_newest", 0, "note: OUT/checkpoint.npz cannot be read"),
    Case((*RUN, *COARSE), "file", 2, "--out OUT: exists and is not a folder", ranks=2),
    Case((*RUN, "--set", "W=-1"), "none", 2, "W: must be > 0, got -1.0", ranks=2),
    Case((*RUN, "--set", "h_lamina=0.002"), "none", 2, "GB), above max_dofs", ranks=2),
    Case((*RUN, *COARSE, "--restart"), "none", 2, "OUT: no checkpoint to resume from", ranks=2),
    Case((*RUN, *COARSE, "--restart"), "finished", 2, "written by 1 rank(s); resume it with as many", ranks=2),
    Case((*RUN, *COARSE), "finished", 2, "OUT holds a run", ranks=2),
    # one writer per folder
    Case((*RUN, *COARSE, "--set", "E_v=3000", "--overwrite"), "running", 2,
         "OUT: in use by leafshell run (pid PID on HOST, since TIME)"),
    Case((*RUN, *COARSE, "--restart"), "running", 2, "OUT: in use by leafshell run"),
    Case(("plot", "OUT"), "running", 2, "OUT: in use by leafshell run"),
    Case(("sweep", "FILE"), "sweep_running", 2, "OUT: in use by leafshell run"),
    Case((*RUN, *COARSE, "--set", "E_v=3000", "--overwrite"), "running", 2, "OUT: in use by leafshell run", ranks=2),
    # --overwrite removes the run's files only
    Case((*RUN, *COARSE, "--overwrite"), "foreign", 2, "--overwrite would remove files that no leafshell run wrote"),
    Case((*RUN, *COARSE, "--overwrite"), "foreign", 2, "--overwrite would remove files that no leafshell run wrote",
         ranks=2),
    Case((*RUN, *COARSE, "--overwrite"), "finished_foreign_state", 2, "wrote there: states/notes.txt"),
    Case((*RUN, *COARSE, "--overwrite"), "finished_note", 0, None),
    # damaged files
    Case((*RUN, *COARSE, "--restart"), "bad_states", 2, "OUT/states/00000.npz cannot be read (BadZipFile"),
    Case((*RUN, *COARSE, "--restart"), "bad_vtx", 0, None),
    Case((*RUN, *COARSE, "--restart"), "bad_config", 2, "OUT/config.toml: not UTF-8 text"),
    Case(("plot", "OUT"), "empty_path", 2, "OUT/path.h5 cannot be read"),
    Case(("plot", "OUT"), "half_path", 2, "OUT/path.h5 cannot be read"),
    Case(("run", "FILE", "--out", "OUT"), "non_utf8", 2, "FILE: not UTF-8 text"),
    Case(("run", "FILE", "--out", "OUT"), "non_utf8", 2, "FILE: not UTF-8 text", ranks=2),
    # crashes
    Case((*RUN, *COARSE), "none", 0, None, unset=("HOME",)),
    Case((*RUN, *COARSE), "full_disk", 3, "cannot go on: OUT/"),
    Case((*RUN, "--set", "h_lamina=1e-300"), "none", 2, "h_lamina: must be 0 or of magnitude 1e-100 to 1e100"),
    Case((*RUN, "--set", "h_lamina=5e-324"), "none", 2, "h_lamina: must be 0 or of magnitude 1e-100 to 1e100"),
    Case((*RUN, "--set", "h_lamina=1e-300"), "none", 2, "h_lamina: must be 0 or of magnitude", ranks=2),
    # paths checked before any work
    Case(("run", "--out", "/proc/leaf", *COARSE), "plain", 2, "--out /proc/leaf: cannot write in /proc"),
    Case((*RUN, *COARSE), "dangling", 2, "--out OUT: OUT is a symlink to the missing"),
    Case((*RUN, *COARSE), "loop", 2, "--out OUT: OUT is a symlink loop"),
    Case(("run", "--out", "", *COARSE), "plain", 2, "--out is empty"),
    Case(("run", "--out", "", *COARSE), "plain", 2, "--out is empty", ranks=2),
    Case(("sweep", "FILE"), "sweep_out_file", 2, "[sweep] out OUT: exists and is not a folder"),
    Case(("sweep", "FILE"), "sweep_out_empty", 2, "[sweep] out is empty"),
    Case((*RUN, *COARSE, "--set", "h_lamina=1000"), "none", 0, "note: h_lamina = 1000 is above the leaf's size"),
    # one list of model names
    Case((*RUN, *COARSE, "--set", "model=koiter-hhj"), "none", 0, None),
    Case((*RUN, *COARSE, "--set", "model=koiter-hhj", "--set", "bending=penalty"), "none", 2,
         "bending: model koiter-hhj is koiter with bending = hhj and membrane = blend"),
    Case(("plot", "OUT"), "read_only", 2, "OUT: cannot write in it (Read-only file system)"),
)


def python_env() -> dict:
    """Environment of the runs: this checkout's leafshell first; Open MPI allowed as root."""
    from leafshell.runtime.mpi_launch import mpi_env

    env = mpi_env()
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _command(argv, ranks=1):
    from leafshell.runtime.mpi_launch import mpiexec_command

    cmd = [sys.executable, "-m", "leafshell", *argv]
    return mpiexec_command(ranks) + cmd if ranks > 1 else cmd


def leafshell(argv, cwd, ranks=1, env=None):
    """Run ``leafshell argv`` in ``cwd`` (a CompletedProcess; TimeoutExpired if it hangs)."""
    return subprocess.run(_command(argv, ranks), cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT,
                          env=env or python_env())


HOLDER = ["run", "--out", "OUT", *COARSE[:-3], "--set", "eps0_max=0.02", "--quiet"]  # a longer run, E_v = 1000
_background = {}  # case folder -> the run at work there


def start_holder(folder: Path):
    """Start a run into ``folder``/OUT and wait until it holds the folder and wrote its first row."""
    proc = subprocess.Popen(_command(HOLDER), cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, env=python_env())
    _background[folder] = proc
    deadline = time.monotonic() + TIMEOUT
    while not ((folder / "OUT" / ".leafshell.lock").exists() and (folder / "OUT" / "path.h5").exists()):
        if proc.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"the run at work did not start: {proc.communicate()[1]}")
        time.sleep(0.05)


def holder_outcome(folder: Path) -> str:
    """'whole' if the run at work in ``folder`` (if any) ended well with its own path.h5 (one
    row per step of its summary, eps0 increasing, its configuration), else what is wrong."""
    proc = _background.pop(folder, None)
    if proc is None:
        return "whole"
    err = proc.communicate(timeout=TIMEOUT)[1]
    if proc.returncode != 0:
        return f"the run at work failed ({proc.returncode}): {err}"
    from leafshell.io.run_files import read_path

    out = folder / "OUT"
    data, summary = read_path(out), json.loads((out / "summary.json").read_text())
    eps0 = list(data["parameter"])
    if not (data["n_rows"] == summary["steps"] == len(eps0) and eps0 == sorted(set(eps0))
            and summary["config"]["E_v"] == 1000.0 and "E_v = 1000.0" in (out / "config.toml").read_text()):
        return f"path.h5 is not the run's: {data['n_rows']} rows, eps0 {eps0}, summary {summary['steps']} steps"
    return "whole"


def mount_tmpfs(where: Path, size: str):
    where.mkdir(exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], check=True,
                   capture_output=True)


def can_mount() -> bool:
    """True if this process may mount a tmpfs (root, in a system that lets it)."""
    if os.geteuid() != 0:
        return False
    with tempfile.TemporaryDirectory() as tmp:
        try:
            mount_tmpfs(Path(tmp) / "m", "64k")
        except (subprocess.CalledProcessError, OSError):
            return False
        subprocess.run(["umount", str(Path(tmp) / "m")], check=False)
    return True


def cleanup(case: "Case", folder: Path):
    """Undo what prepare mounted."""
    if case.setup in NEEDS_ROOT:
        subprocess.run(["umount", str(folder / "OUT")], check=False, capture_output=True)


def finished_run(folder: Path) -> Path:
    """A finished coarse run in ``folder``/OUT (made once, copied into each case)."""
    out = folder / "OUT"
    if not (out / "summary.json").exists():
        res = leafshell(["run", "--out", "OUT", *COARSE], folder)
        if res.returncode != 0:
            raise RuntimeError(f"the finished run failed: {res.stderr}")
    return out


def _killed(out: Path):
    """A finished run made into one killed after its last checkpoint, before its summary."""
    (out / "summary.json").unlink()


SWEEP = '[sweep]\nout = "{out}"\n[base]\neps0_max = 0.004\n[grid]\n{grid}\n'
FOREIGN = (("OUT/config.toml", b"[tool.other]\nx = 1\n"), ("OUT/summary.json", b"{}\n"),
           ("OUT/states/README.txt", b"mine\n"), ("OUT/states/mydata.npz", b"mine\n"),
           ("OUT/displacement.bp/mine.txt", b"mine\n"))
WRITES = {  # setup -> files (relative to the case folder) and their bytes
    "file": (("OUT", b"not a folder\n"),),
    "toml_outside": (("FILE", b"E_v = 3000.0\n[leaf]\nh = 0.1\n"),),
    "toml_table": (("FILE", b"E_v = 3000.0\n[mesh]\nh_lamina = 0.5\n"),),
    "sweep_collide": (("FILE", SWEEP.format(out="OUT", grid="h = [0.1, 0.1]").encode()),),
    "finished_note": (("OUT/notes.txt", b"mine\n"),),
    "finished_foreign_state": (("OUT/states/notes.txt", b"mine\n"),),
    "foreign": FOREIGN,
    "non_utf8": (("FILE", b"E_v = 3000.0\n# \xff\xfe\n"),),
    "sweep_out_file": (("OUT", b"not a folder\n"), ("FILE", SWEEP.format(out="OUT", grid="E_v = [1000.0]").encode())),
    "sweep_running": (("FILE", SWEEP.format(out="OUT", grid="E_v = [1000.0]").encode()),),
    "sweep_out_empty": (("FILE", SWEEP.format(out="", grid="E_v = [1000.0]").encode()),),
}


def _cut(path: Path, keep: float = 0.5):
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def prepare(case: Case, folder: Path, finished: Path):
    """Make ``folder`` hold what the case's setup names."""
    out = folder / "OUT"
    s = case.setup
    if s in ("finished", "path_only", "bad_newest", "bad_both", "short_path", "finished_note", "finished_foreign_state",
             "bad_states", "bad_vtx", "bad_config", "empty_path", "half_path"):
        shutil.copytree(finished, out)
    if s in ("bad_states", "bad_vtx", "bad_config"):
        _killed(out)
    if s == "bad_states":
        for p in (out / "states").glob("*.npz"):
            _cut(p)
    if s == "bad_vtx":
        _cut(out / "displacement.bp" / "data.0")
    if s == "bad_config":
        (out / "config.toml").write_bytes((out / "config.toml").read_bytes() + b"# \xff\xfe\n")
    if s == "empty_path":
        (out / "path.h5").write_bytes(b"")
    if s == "half_path":
        _cut(out / "path.h5")
    for name, data in WRITES.get(s, ()):
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    if s == "dangling":
        out.symlink_to("gone")
    if s == "loop":
        out.symlink_to("OUT")
    if s in ("running", "sweep_running"):
        start_holder(folder)
    if s == "full_disk":
        mount_tmpfs(out, "600k")
    if s == "read_only":
        mount_tmpfs(out, "4m")
        shutil.copytree(finished, out, dirs_exist_ok=True)
        subprocess.run(["mount", "-o", "remount,ro", str(out)], check=True, capture_output=True)
    if s == "short_path":
        from leafshell.io.run_files import RunFiles
        from mpi4py import MPI

        _killed(out)
        RunFiles(out, MPI.COMM_SELF).truncate(1)
    if s == "path_only":
        for name in ("checkpoint.npz", "checkpoint.prev.npz", "summary.json"):
            (out / name).unlink()
    if s in ("bad_newest", "bad_both"):
        _killed(out)
        for name in ("checkpoint.npz",) + (("checkpoint.prev.npz",) if s == "bad_both" else ()):
            _cut(out / name)
    if s == "not_a_run":
        out.mkdir()


def snapshot(folder: Path) -> dict:
    """{relative path: (size, mtime_ns)} of every file under ``folder``."""
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def written(before: dict, after: dict) -> str:
    """What changed, by top-level name of the case folder ('nothing' if nothing did)."""
    def top(names):
        return sorted({n.split("/")[0] if not n.startswith("OUT/") else "/".join(n.split("/")[:2]) for n in names})

    changed = top(k for k in after if before.get(k) != after[k])
    removed = top(k for k in before if k not in after)
    parts = []
    if changed:
        parts.append("wrote " + ", ".join(c.replace("OUT/", "") for c in changed))
    if removed:
        parts.append("removed " + ", ".join(c.replace("OUT/", "") for c in removed))
    return "; ".join(parts) or "nothing"


PMIX_NOTICE = re.compile(r"^\[[^\]\s]+:\d+\] PMIX ERROR: ")


def without_launcher_notices(stderr: str) -> str:
    """stderr without the MPI launcher's own notices: Open MPI's launcher reports a rank's
    non-zero exit in a block framed by lines of dashes, and its PMIx server may print a
    "[host:pid] PMIX ERROR: ..." line when a rank exits while it is talking to it (MPICH's
    prints nothing); what the program wrote stays."""
    kept, inside = [], False
    for ln in stderr.splitlines():
        if len(ln.strip()) >= 20 and set(ln.strip()) == {"-"}:
            inside = not inside
        elif not inside and not PMIX_NOTICE.match(ln):
            kept.append(ln)
    return "\n".join(kept)


HOLDER_TEXT = re.compile(r"pid \d+ on \S+, since \d{4}-\d\d-\d\d \d\d:\d\d:\d\d")


def run_case(case: Case, folder: Path, finished: Path) -> dict:
    """Prepare, run and observe one case in the empty ``folder``: code, line, written, the
    program's stderr (the launcher's notices taken out) and, where a run was at work in the
    folder, whether its path.h5 is whole ('holder'). With a run at work, 'written' is what
    the case left of its own: nothing if the folder ends as that run alone leaves it."""
    env = python_env()
    for v in case.unset:
        env.pop(v, None)
    try:
        prepare(case, folder, finished)
        running = case.setup in ("running", "sweep_running")  # the run at work changes the folder meanwhile
        before = {} if running else snapshot(folder)
        res = leafshell(case.argv, folder, ranks=case.ranks, env=env)
        after = {} if running else snapshot(folder)
        holder = holder_outcome(folder)  # whether the case changed what the run at work wrote
    finally:
        cleanup(case, folder)
    stderr = without_launcher_notices(res.stderr)
    lines = [ln.strip() for ln in stderr.splitlines() if ln.startswith(("leafshell", "note:"))]
    line = HOLDER_TEXT.sub("pid PID on HOST, since TIME", lines[0]) if lines else ""
    return {"code": res.returncode, "line": line, "written": written(before, after), "holder": holder,
            "traceback": "Traceback" in stderr, "stderr": stderr}


def row(case: Case, outcome: dict) -> str:
    """The case's line of the table in docs/reliability.md (HDF5's byte counts of a cut file,
    which depend on the run folder's path, shown as N)."""
    msg = re.sub(r"eof = \d+", "eof = N", outcome["line"]).replace("|", "\\|") or "(none)"
    return f"| {case.shown()} | {outcome['code']} | {msg} | {outcome['written']} |"


HEADER = "| input | exit | message (first line) | written |\n|---|---|---|---|"


def main(only=None):
    """Print the table (``only``: the indices of the cases to run, default all)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "base").mkdir()
        finished = finished_run(tmp / "base")
        print(HEADER)
        mount = can_mount()
        for i, case in enumerate(CASES):
            if case.setup in NEEDS_ROOT and not mount or only is not None and i not in only:
                continue
            folder = tmp / f"case{i}"
            folder.mkdir()
            print(row(case, run_case(case, folder, finished)), flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main([int(a) for a in sys.argv[1:]] or None)
