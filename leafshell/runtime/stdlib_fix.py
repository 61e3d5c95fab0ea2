"""A work-around for a memory leak in Python 3.13.0 and 3.13.1's ``functools.singledispatchmethod``.

Those versions cache each bound method in a WeakKeyDictionary keyed by the instance, but the
cached closure holds the instance strongly, so nothing cached is ever freed (CPython issue
gh-127750, reverted in 3.13.2). UFL's derivative and traversal rulesets are
singledispatchmethods: every form derivative then keeps its ruleset, its memo of expressions
and through them every mesh and function space it saw, with the MPI communicators dolfinx dups
for them. A long process (the test suite, a sweep in one process) runs out of communicators
and MPI aborts inside the next factorisation.

:func:`disable_singledispatchmethod_cache` turns that cache off (the code path those versions
take for instances that cannot be weakly referenced). Elsewhere it does nothing.
"""

from __future__ import annotations

import functools
import sys
import weakref


def leaky_cache() -> bool:
    """True when this Python's singledispatchmethod has the instance-keeping cache."""
    probe = functools.singledispatchmethod(lambda self, x: x)
    return isinstance(getattr(probe, "_method_cache", None), weakref.WeakKeyDictionary)


def disable_singledispatchmethod_cache() -> None:
    """Turn the leaking cache off for descriptors made from now on and for UFL's and FFCx's
    already imported ones. Idempotent; a no-op on Pythons without the cache."""
    if not leaky_cache():
        return
    cls = functools.singledispatchmethod
    if not getattr(cls.__init__, "_no_method_cache", False):
        original = cls.__init__

        def __init__(self, func):
            original(self, func)
            self._method_cache = None

        __init__._no_method_cache = True
        cls.__init__ = __init__
    for name, module in list(sys.modules.items()):
        if module is None or name.split(".")[0] not in ("ufl", "ffcx"):
            continue
        for owner in list(vars(module).values()):
            if isinstance(owner, type):
                for attr in vars(owner).values():
                    if isinstance(attr, cls):
                        attr._method_cache = None
