"""Names of a package loaded on first use, so that importing the package imports no dolfinx."""

from __future__ import annotations

import importlib


def lazy_exports(package: str, table: dict[str, str]):
    """Module-level ``__getattr__`` and ``__dir__`` for ``package`` (PEP 562).

    Args:
        package: the importing package's ``__name__``.
        table: exported name -> ``"module"`` (absolute dotted path) that defines the name, or
            ``"module:attribute"`` where the module calls it otherwise. A name whose module is
            the package's own submodule of that name is loaded as the module.

    Returns:
        (__getattr__, __dir__): assign both in the package's namespace; the caller also sets
        ``__all__ = list(table)``.
    """

    def __getattr__(name: str):
        try:
            module = table[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        module, _, attribute = module.partition(":")
        mod = importlib.import_module(module)
        if not attribute and module == f"{package}.{name}":
            return mod
        return getattr(mod, attribute or name)

    def __dir__():
        return sorted(table)

    return __getattr__, __dir__
