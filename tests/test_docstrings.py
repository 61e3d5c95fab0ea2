"""Every exported callable documents its arguments and its return value (Google-style sections).

The callables checked: each function or class in the ``__all__`` of a package of PACKAGES that
is defined in leafshell outside OUT_OF_SCOPE, the public methods a class defines itself, and the
public functions and classes of an exported module (``leafshell.verify.cantilever``, ...).
Each has a docstring; an ``Args:`` section naming every parameter but self/cls (for a class in
its docstring or ``__init__``'s, dataclass fields included; a record may list its fields under
``Attributes:`` instead); and a ``Returns:`` or ``Yields:`` section if it returns a value: a
return annotation other than None, or a ``return <expr>`` (expr not None) or a yield in its own
body (read with ast). A public property needs a docstring. ``ruff check`` (pydocstyle, Google
convention, pyproject.toml) checks the form of the same docstrings.
"""

import ast
import importlib
import inspect
import re
import textwrap

import pytest

from test_public_api import PACKAGES

# defining modules whose names are skipped wherever they are exported: none, every module is in scope
OUT_OF_SCOPE: set[str] = set()

_SECTION = re.compile(r"^(\s*)(\w[\w ]*):\s*$")
_ITEM = re.compile(r"^\s*\*{0,2}(\w+)\s*(\([^)]*\))?\s*:")


def sections(doc: str) -> dict[str, list[str]]:
    """The Google-style sections of ``doc``: header -> the lines indented under it."""
    found, current, indent = {}, None, 0
    for line in inspect.cleandoc(doc).splitlines():
        head = _SECTION.match(line)
        if head and head.group(2) in {"Args", "Returns", "Yields", "Raises", "Attributes", "Example", "Examples",
                                       "Note", "Notes"}:
            current, indent = head.group(2), len(head.group(1))
            found[current] = []
        elif current and line.strip() and len(line) - len(line.lstrip()) <= indent:
            current = None
        elif current:
            found[current].append(line)
    return found


def documented_args(lines: list[str]) -> set[str]:
    """The parameter names of an ``Args:`` section (the items at its shallowest indentation)."""
    items = [ln for ln in lines if ln.strip()]
    if not items:
        return set()
    depth = min(len(ln) - len(ln.lstrip()) for ln in items)
    return {m.group(1) for ln in items if len(ln) - len(ln.lstrip()) == depth and (m := _ITEM.match(ln))}


def _in_scope(obj) -> bool:
    module = obj.__name__ if inspect.ismodule(obj) else getattr(obj, "__module__", None) or ""
    return module.split(".")[0] == "leafshell" and not any(
        module == m or module.startswith(m + ".") for m in OUT_OF_SCOPE)


def _function_node(func):
    """The ast of ``func``'s definition (None without source)."""
    try:
        source = textwrap.dedent(inspect.getsource(func))
    except (OSError, TypeError):
        return None
    node = ast.parse(source).body[0]
    return node if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) else None


def _own_nodes(node):
    """The nodes of a function's body, not descending into nested functions, classes or lambdas."""
    todo = list(node.body)
    while todo:
        n = todo.pop()
        yield n
        if not isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
            todo.extend(ast.iter_child_nodes(n))


def _is_none(node) -> bool:
    return node is None or (isinstance(node, ast.Constant) and node.value is None)


def returns_value(func) -> bool:
    """Whether ``func`` returns (or yields) a value, from its source and its return annotation."""
    node = _function_node(func)
    if node is None:
        return False
    own = list(_own_nodes(node))
    return (not _is_none(node.returns)
            or any(isinstance(n, ast.Return) and not _is_none(n.value) for n in own)
            or any(isinstance(n, (ast.Yield, ast.YieldFrom)) for n in own))


def parameters(func, skip_first: bool) -> list[str]:
    """The parameter names of ``func`` (without self/cls)."""
    names = list(inspect.signature(func).parameters)
    return names[1:] if skip_first and names else names


def problems_of_function(func, label: str, method: bool = False) -> list[str]:
    """What the docstring of the function or method ``func`` lacks."""
    doc = func.__doc__
    if not doc:
        return [f"{label}: no docstring"]
    found, bad = sections(doc), []
    params = parameters(func, skip_first=method)
    if params:
        if "Args" not in found:
            bad.append(f"{label}: no Args: section for {params}")
        else:
            missing = [p for p in params if p not in documented_args(found["Args"])]
            if missing:
                bad.append(f"{label}: Args: does not describe {missing}")
    if returns_value(func) and not {"Returns", "Yields"} & found.keys():
        bad.append(f"{label}: returns a value but has no Returns: (or Yields:) section")
    return bad


def problems_of_class(cls, label: str) -> list[str]:
    """What the docstrings of the class ``cls`` and its own public methods lack."""
    doc = cls.__doc__
    if not doc:
        return [f"{label}: no docstring"]
    bad = []
    try:
        params = list(inspect.signature(cls).parameters)
    except (TypeError, ValueError):
        params = []
    if params:
        init = cls.__dict__.get("__init__")
        found = sections(doc)
        # a record's fields may be listed as its Attributes: (Google style for a result)
        described = documented_args(found.get("Args", [])) | documented_args(found.get("Attributes", []))
        if init is not None and init.__doc__:
            described |= documented_args(sections(init.__doc__).get("Args", []))
        missing = [p for p in params if p not in described]
        if missing:
            bad.append(f"{label}: the class (or __init__) docstring's Args: (or Attributes:) does not describe "
                       f"{missing}")
    for name, attr in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(attr, property):
            if not attr.__doc__:
                bad.append(f"{label}.{name}: a property without a docstring")
            continue
        func = attr.__func__ if isinstance(attr, (staticmethod, classmethod)) else attr
        if inspect.isfunction(func):
            bad += problems_of_function(func, f"{label}.{name}", method=not isinstance(attr, staticmethod))
    return bad


def _callable_in_scope(obj) -> bool:
    return (inspect.isfunction(obj) or inspect.isclass(obj)) and _in_scope(obj)


def exported_callables(package: str):
    """(name, object) of the functions and classes in ``package.__all__`` defined in scope, and
    of those that an exported module (``leafshell.verify.cantilever``, ...) defines under a
    public name."""
    mod = importlib.import_module(package)
    for name in mod.__all__:
        obj = getattr(mod, name)
        if _callable_in_scope(obj):
            yield name, obj
        elif inspect.ismodule(obj) and _in_scope(obj) and obj.__name__ not in PACKAGES:
            for inner, value in vars(obj).items():
                if not inner.startswith("_") and _callable_in_scope(value) and value.__module__ == obj.__name__:
                    yield f"{name}.{inner}", value


@pytest.mark.parametrize("package", [p for p in PACKAGES if p not in OUT_OF_SCOPE])
def test_exported_callables_document_arguments_and_returns(package):
    bad, seen = [], 0
    for name, obj in exported_callables(package):
        seen += 1
        label = f"{package}.{name}"
        bad += problems_of_class(obj, label) if inspect.isclass(obj) else problems_of_function(obj, label)
    assert seen, f"{package} exports no callable in scope"
    assert not bad, "\n".join(bad)
