"""Lazy re-exports for the package ``__init__`` files (PEP 562).

Importing a package of the toolkit costs nothing beyond the package itself: each name it
re-exports is imported from its module on first use, so ``grac --help`` does not pay for cvxpy,
casadi, pandapower or sympy. A package states ``__all__`` and where each name lives::

    __getattr__, __dir__ = lazy_exports(__name__, {"load_case": "toolkit.cases.builtin"})

A function may share its name with its module (``toolkit.network.operating_point`` is both): the
package attribute stays the function even when the module is imported directly, exactly as with
eager ``from ... import`` lines.

Examples
--------
>>> import toolkit.cases
>>> from toolkit.cases import load_case
>>> load_case.__module__
'toolkit.cases.builtin'
>>> "load_case" in dir(toolkit.cases)
True
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Callable, Mapping

__all__ = ["lazy_exports"]


class _Package(types.ModuleType):
    """A package whose re-exported names win over its submodules of the same name."""

    _shadowed: frozenset[str] = frozenset()

    def __setattr__(self, name: str, value: object) -> None:
        if isinstance(value, types.ModuleType) and name in type(self)._shadowed:
            # the import system binds a submodule to its parent after loading it: keep the
            # re-exported name, which ``__getattr__`` resolves on first use
            return
        super().__setattr__(name, value)


def lazy_exports(package: str, exports: Mapping[str, str]
                 ) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of a package that re-exports names lazily.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping of str to str
        Each re-exported name and the module it comes from.

    Returns
    -------
    tuple of callables
        ``(__getattr__, __dir__)``, to bind at the package's top level.
    """
    module = sys.modules[package]
    shadowed = frozenset(name for name, source in exports.items()
                         if source == f"{package}.{name}")
    if shadowed:
        module.__class__ = type("_Package", (_Package,), {"_shadowed": shadowed})
        for name in shadowed:  # a submodule imported before this line is bound already
            module.__dict__.pop(name, None)

    def __getattr__(name: str) -> object:
        source = exports.get(name)
        if source is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(source), name)
        setattr(module, name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(module.__dict__) | set(exports))

    return __getattr__, __dir__
