"""The package's rooms: every package is on docs/guide.md's map, and no room imports one below it."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "leafshell"
# the map's order, bottom up: a room may import itself and rooms earlier in this list
ORDER = ["runtime", "errors", "analysis", "io", "meshing", "shell", "solve", "plot", "verify", "leaf", "info", "cli"]


def packages() -> list[str]:
    return sorted(str(p.parent.relative_to(ROOT)) for p in PACKAGE.rglob("__init__.py"))


def test_every_package_is_on_the_map():
    guide = (ROOT / "docs" / "guide.md").read_text()
    layout = guide[guide.index("## Layout"):]
    on_map = set(re.findall(r"`(leafshell/[a-z_/]+?)/?`", layout)) | {
        f"leafshell/{m}" for m in re.findall(r"`(leaf/[a-z_]+)/`", layout)}
    missing = [p for p in packages() if p != "leafshell" and p not in on_map]
    assert not missing, f"packages not on docs/guide.md's map: {missing}"


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_no_room_imports_a_room_above_it():
    bad = []
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        here = rel.parts[1] if len(rel.parts) > 1 else ""
        if here in ("__init__", "__main__"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            mods = []
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods = [node.module]
            elif isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            for m in mods:
                if not m.startswith("leafshell.") or here not in ORDER:
                    continue
                there = _room(m)
                if there in ORDER and ORDER.index(there) > ORDER.index(here):
                    bad.append(f"{rel}: imports {m}")
    assert not bad, "\n".join(bad)
