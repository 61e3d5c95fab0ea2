"""A minimal TOML writer (reading is the standard library's ``tomllib``).

Supports nested dicts (tables) of str, int, float (inf/nan included), bool and (nested)
lists of these; tuples count as lists, numpy scalars and arrays and ``pathlib.Path`` are
converted. ``None`` values are left out (TOML has no null). Anything else raises TypeError.
"""

from __future__ import annotations

import math
import re
from pathlib import PurePath

import numpy as np

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _key(k) -> str:
    if not isinstance(k, str):
        raise TypeError(f"TOML keys must be strings, got {k!r}")
    return k if _BARE_KEY.match(k) else _string(k)


def _string(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _plain(v):
    """numpy / Path values as plain Python ones."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, PurePath):
        return str(v)
    return v


def _value(v, where: str) -> str:
    v = _plain(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".e") else r + ".0"
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (list, tuple)):
        items = [_plain(x) for x in v]
        if any(isinstance(x, dict) for x in items):
            raise TypeError(f"{where}: lists of tables are not supported")
        if any(x is None for x in items):
            raise TypeError(f"{where}: None inside a list")
        return "[" + ", ".join(_value(x, where) for x in items) + "]"
    raise TypeError(f"{where}: cannot write {type(v).__name__} {v!r} to TOML")


def _table(d: dict, prefix: list[str], lines: list[str]):
    scalars = [(k, v) for k, v in d.items() if not isinstance(v, dict) and _plain(v) is not None]
    tables = [(k, v) for k, v in d.items() if isinstance(v, dict)]
    if prefix and (scalars or not tables):
        if lines:
            lines.append("")
        lines.append("[" + ".".join(prefix) + "]")
    for k, v in scalars:
        lines.append(f"{_key(k)} = {_value(v, '.'.join(prefix + [str(k)]))}")
    for k, v in tables:
        _table(v, prefix + [_key(k)], lines)


def dumps(data: dict) -> str:
    """TOML text of a nested dict.

    Args:
        data: nested dicts (tables) of the value types of the module docstring; None values
            are left out.

    Returns:
        The TOML text, ending with a newline.

    Raises:
        TypeError: ``data`` is not a dict, a key is not a string, or a value cannot be written
            (lists of tables, None inside a list, other types).
    """
    if not isinstance(data, dict):
        raise TypeError("the top level must be a dict")
    lines: list[str] = []
    _table(data, [], lines)
    return "\n".join(lines) + "\n"
