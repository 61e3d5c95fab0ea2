"""A leaf run's options read from a TOML file and ``--set KEY=VALUE`` strings (checked by leafshell.leaf.config)."""

from __future__ import annotations

import tomllib


def parse_value(text: str):
    """A ``--set`` value read as TOML, else as bare text.

    Args:
        text: the text after '=' of a ``--set KEY=VALUE``.

    Returns:
        The TOML value (number, true/false, "text", [list]), else ``text`` itself.

    Raises:
        ValueError: text that starts like a TOML list, table or string but does not parse.
    """
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        if text.lstrip().startswith(("[", "{", '"', "'")):
            raise ValueError(f"cannot read {text!r} as a TOML value") from None
        return text


def read_toml(path) -> dict:
    """The options in a TOML file, not yet checked.

    Args:
        path: the TOML file.

    Returns:
        {name: value}: the keys of its [leaf] table, or its top-level keys if it has none.

    Raises:
        ValueError: an unreadable file or invalid TOML, a key beside [leaf], another table.
    """
    try:
        with open(path, "rb") as f:
            d = tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text (byte {exc.start}), so not TOML") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot read ({exc.strerror})") from None
    if "leaf" in d and isinstance(d["leaf"], dict):
        others = sorted(set(d) - {"leaf"})
        if others:
            raise ValueError(f"{path}: {', '.join(others)} outside [leaf]; put every option under [leaf]")
        d = d["leaf"]
    tables = sorted(k for k, v in d.items() if isinstance(v, dict))
    if tables:
        raise ValueError(f"{path}: unknown table(s) {', '.join(f'[{t}]' for t in tables)}; options go at top "
                         f"level or under [leaf]")
    return d


def load(path=None, overrides=()):
    """Config from a TOML file (optional) and 'key=value' overrides (applied last).

    Args:
        path: TOML file whose [leaf] table (or top level) holds the options; None: defaults.
        overrides: 'key=value' strings, each value read as TOML (a number, true/false,
            "text", [list]) or else as bare text.

    Returns:
        The LeafConfig, checked by :func:`validate`.

    Raises:
        ValueError: an unreadable or invalid file, keys beside [leaf] or other tables, an
            override without '=', an unknown key or a bad value (naming the key).
    """
    from leafshell.leaf.config import from_dict  # (config imports this module)

    d = read_toml(path) if path is not None else {}
    return from_dict(apply_overrides(d, overrides))


def override_keys(overrides) -> set:
    """The keys named by 'key=value' override strings.

    Args:
        overrides: 'key=value' strings.

    Returns:
        The set of keys (stripped; not checked).
    """
    return {item.partition("=")[0].strip() for item in overrides}


def apply_overrides(d: dict, overrides=()) -> dict:
    """Set each 'key=value' of ``overrides`` in ``d``, values read by :func:`parse_value`.

    The keys are not checked here (from_dict does).

    Args:
        d: {option name: value}, changed in place.
        overrides: 'key=value' strings, applied in order.

    Returns:
        ``d`` itself.

    Raises:
        ValueError: an item without '=' or a value that cannot be read (naming the key).
    """
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        k = k.strip()
        try:
            d[k] = parse_value(v.strip())
        except ValueError as exc:
            raise ValueError(f"config: {k}: {exc}") from None
    return d
