"""The README's library example, copied out and run as a newcomer would, prints the number it promises."""

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs_and_matches_the_exact_arc(tmp_path):
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1, "the README has one Python example"
    script = tmp_path / "example.py"
    script.write_text(blocks[0])
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert res.returncode == 0, res.stderr
    m = re.search(r"stable (\w+), tip height ([0-9.]+) mm \(exact 2 L / pi = ([0-9.]+)\)", res.stdout)
    assert m, res.stdout
    stable, tip, exact = m.group(1), float(m.group(2)), float(m.group(3))
    assert stable == "True"
    # 24 x 2 naghdi cells: the tip height of the half circle within 0.2 % (measured 0.07 %)
    assert abs(tip - exact) / exact < 2e-3
    # the README quotes what the example prints
    assert m.group(0).split(", ", 1)[1] in text
