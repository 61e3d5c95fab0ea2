"""Every case of docs/reliability.md (scripts/reliability_cases.py), serially and on two ranks:
its exit code and one-line message, no traceback, no hang (timeout), nothing written on bad
input, a run at work in the folder left whole, and its row in docs/reliability.md as measured here."""

import importlib.util
import stat
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("reliability_cases", ROOT / "scripts" / "reliability_cases.py")
cases = sys.modules.setdefault("reliability_cases", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(cases)
DOC = ROOT / "docs" / "reliability.md"


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    return cases.finished_run(tmp_path_factory.mktemp("finished"))


IDS = [f"{i}-{c.setup}-{c.code}-n{c.ranks}" for i, c in enumerate(cases.CASES)]
MOUNT = cases.can_mount()


@pytest.mark.parametrize("case", cases.CASES, ids=IDS)
def test_case(case, finished, tmp_path):
    if case.setup in cases.NEEDS_ROOT and not MOUNT:
        pytest.skip("mounts a tmpfs: needs root")
    outcome = cases.run_case(case, tmp_path, finished)
    assert outcome["code"] == case.code, outcome["stderr"]
    assert not outcome["traceback"], outcome["stderr"]
    assert "Exception ignored" not in outcome["stderr"], outcome["stderr"]  # nothing printed by destructors
    assert outcome["holder"] == "whole"
    if case.message is None:
        assert outcome["line"] == "", outcome["stderr"]
    else:
        assert case.message in outcome["line"], outcome["stderr"]
    if case.code == 2:
        assert outcome["written"] == "nothing"
        lines = [ln for ln in outcome["stderr"].splitlines() if ln.strip() and not ln.startswith(("usage:", " "))]
        assert len(lines) == 1, outcome["stderr"]  # one line (argparse adds its usage above it)
    from leafshell.runtime.compat import has_adios2

    if has_adios2():  # the table lists displacement.bp (without ADIOS2 it is displacement.xdmf)
        assert cases.row(case, outcome) in DOC.read_text(), \
            "docs/reliability.md is stale: python scripts/reliability_cases.py"


def test_run_files_are_readable_by_others(finished):
    """Files are written with the usual permissions (0666 less the umask), not mkstemp's 0600."""
    files = [p for p in finished.rglob("*") if p.is_file()]
    names = {p.name for p in files}
    assert {"config.toml", "path.h5", "summary.json", "checkpoint.npz", "checkpoint.prev.npz", "00000.npz"} <= names
    for p in files:
        assert p.stat().st_mode & stat.S_IROTH, p


def test_the_pictures_are_written_before_the_summary(finished):
    """summary.json means finished: it comes after the pictures, so a kill between them leaves
    no summary (and --restart draws them again)."""
    summary = (finished / "summary.json").stat().st_mtime_ns
    assert all((finished / name).stat().st_mtime_ns <= summary for name in
               ("shape_final.png", "curves.png", "edge_profiles.png"))


def test_the_launchers_notices_are_not_the_programs_lines():
    # Open MPI's launcher frames its report of a rank's non-zero exit in dashes, and its PMIx
    # server may add an error line (both seen in the Docker image); the program's own lines, a
    # table rule among them, stay
    dashes = "-" * 74
    stderr = "\n".join(["leafshell run: --out OUT: exists and is not a folder", "|---|---|", dashes,
                        "prterun detected that one or more processes exited with non-zero status,",
                        "   Exit code:    2", dashes,
                        "[070d073a1bfb:00087] PMIX ERROR: PMIX_ERR_UNREACH in file pmix_server.c at line 3184"])
    assert cases.without_launcher_notices(stderr).splitlines() == [
        "leafshell run: --out OUT: exists and is not a folder", "|---|---|"]
