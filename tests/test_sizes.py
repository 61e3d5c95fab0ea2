"""Size limits that keep the package readable: no module over 400 lines, no function over 60
(its docstring not counted), unless a comment on the def's line says why it must be one piece."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "leafshell"
MODULE_LINES, FUNCTION_LINES = 400, 60
EXEMPT = "# one piece:"  # on the def line: the reason a longer function is not split


def function_lengths(path: Path):
    lines = path.read_text().splitlines()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = node.end_lineno - node.lineno + 1
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
                    and isinstance(body[0].value.value, str):
                n -= body[0].end_lineno - body[0].lineno + 1
            yield node, n, EXEMPT in lines[node.lineno - 1]


def test_no_module_over_400_lines():
    long = [f"{p.relative_to(PACKAGE.parent)}: {n}" for p in sorted(PACKAGE.rglob("*.py"))
            if (n := len(p.read_text().splitlines())) > MODULE_LINES]
    assert not long, long


def test_no_function_over_60_lines():
    long = [f"{p.relative_to(PACKAGE.parent)}:{node.lineno} {node.name}: {n}" for p in sorted(PACKAGE.rglob("*.py"))
            for node, n, exempt in function_lengths(p) if n > FUNCTION_LINES and not exempt]
    assert not long, long
