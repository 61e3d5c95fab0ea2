"""The cases of docs/reliability.md: bad input, output folders, restarts, under one and two ranks.

COARSE stands for ``--set R=0.5 --set h_lamina=2.0 --set eps0_max=0.004`` (a small leaf, 2763
unknowns, flat up to eps0 = 0.004). Each case prepares a folder (a plain file, a finished run,
a damaged checkpoint, ...), runs
``leafshell`` as a user would, and records the exit code, the first line it printed on
stderr (stdout if none) and what it wrote (the files of the case folder that changed).

    python scripts/reliability_cases.py          # prints the table of docs/reliability.md

Run it from the repository root (about 2 minutes). tests/test_reliability_cases.py runs every
case, checks its expected exit code and message, and that its row is in docs/reliability.md.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COARSE = ["--set", "R=0.5", "--set", "h_lamina=2.0", "--set", "eps0_max=0.004", "--quiet"]
TIMEOUT = 300  # s; a case that hangs fails


@dataclass(frozen=True)
class Case:
    """argv: leafshell's arguments, run in the case folder where OUT is the output folder and
    FILE a file; setup: what OUT (or FILE) holds first (see SETUPS); code: the expected exit
    code; message: text the first line must contain (None: no line); ranks: MPI ranks (mpiexec if > 1)."""

    argv: tuple
    setup: str
    code: int
    message: str | None
    ranks: int = 1

    def shown(self) -> str:
        words = " ".join(a for a in self.argv if a != "--quiet").replace(" ".join(COARSE[:-1]), "COARSE")
        mpi = "mpiexec -n 2 " if self.ranks > 1 else ""
        return f"`{mpi}leafshell {words}` ({SETUPS[self.setup]})"


SETUPS = {
    "none": "OUT absent",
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
}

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
    Case((*RUN, "--set", "h_lamina=0.002"), "none", 2, "unknowns (estimate), above max_dofs = 500,000"),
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
    Case((*RUN, "--set", "h_lamina=0.002"), "none", 2, "unknowns (estimate), above max_dofs", ranks=2),
    Case((*RUN, *COARSE, "--restart"), "none", 2, "OUT: no checkpoint to resume from", ranks=2),
    Case((*RUN, *COARSE, "--restart"), "finished", 2, "written by 1 rank(s); resume it with as many", ranks=2),
    Case((*RUN, *COARSE), "finished", 2, "OUT holds a run", ranks=2),
)


def python_env() -> dict:
    """Environment of the runs: this checkout's leafshell first; Open MPI allowed as root."""
    from leafshell.runtime.mpi_launch import mpi_env

    env = mpi_env()
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


def leafshell(argv, cwd, ranks=1, env=None):
    """Run ``leafshell argv`` in ``cwd`` (a CompletedProcess; TimeoutExpired if it hangs)."""
    from leafshell.runtime.mpi_launch import mpiexec_command

    cmd = [sys.executable, "-m", "leafshell", *argv]
    if ranks > 1:
        cmd = mpiexec_command(ranks) + cmd
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT, env=env or python_env())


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


def prepare(case: Case, folder: Path, finished: Path):
    """Make ``folder`` hold what the case's setup names."""
    out, file = folder / "OUT", folder / "FILE"
    s = case.setup
    if s in ("finished", "path_only", "bad_newest", "bad_both", "short_path"):
        shutil.copytree(finished, out)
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
            data = (out / name).read_bytes()
            (out / name).write_bytes(data[: len(data) // 2])
    if s == "file":
        out.write_text("not a folder\n")
    if s == "not_a_run":
        out.mkdir()
    if s == "toml_outside":
        file.write_text("E_v = 3000.0\n[leaf]\nh = 0.1\n")
    if s == "toml_table":
        file.write_text("E_v = 3000.0\n[mesh]\nh_lamina = 0.5\n")
    if s == "sweep_collide":
        file.write_text('[sweep]\nout = "OUT"\n[base]\neps0_max = 0.004\n[grid]\nh = [0.1, 0.1]\n')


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


def run_case(case: Case, folder: Path, finished: Path) -> dict:
    """Prepare, run and observe one case in the empty ``folder``: code, line, written, and
    the program's stderr (the launcher's notices taken out)."""
    prepare(case, folder, finished)
    before = snapshot(folder)
    res = leafshell(case.argv, folder, ranks=case.ranks)
    stderr = without_launcher_notices(res.stderr)
    lines = [ln.strip() for ln in stderr.splitlines() if ln.startswith(("leafshell", "note:"))]
    line = lines[0] if lines else ""
    return {"code": res.returncode, "line": line, "written": written(before, snapshot(folder)),
            "traceback": "Traceback" in stderr, "stderr": stderr}


def row(case: Case, outcome: dict) -> str:
    """The case's line of the table in docs/reliability.md."""
    msg = outcome["line"].replace("|", "\\|") or "(none)"
    return f"| {case.shown()} | {outcome['code']} | {msg} | {outcome['written']} |"


HEADER = "| input | exit | message (first line) | written |\n|---|---|---|---|"


def main():
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "base").mkdir()
        finished = finished_run(tmp / "base")
        print(HEADER)
        for i, case in enumerate(CASES):
            folder = tmp / f"case{i}"
            folder.mkdir()
            print(row(case, run_case(case, folder, finished)), flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
