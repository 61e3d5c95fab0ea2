"""`leafshell info`: versions of the stack."""

from __future__ import annotations


def main() -> int:
    """Print the versions of the stack, one per line.

    Returns:
        The exit code 0.
    """
    from leafshell.runtime.compat import versions

    v = versions()
    width = max(map(len, v))
    for k, val in v.items():
        print(f"{k:<{width}}  {val}")
    return 0
