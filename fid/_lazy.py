"""Names a package exports that load on first use (PEP 562), so that importing the package
(``fid --help``, the settings parser) does not import the numerics behind them."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterable
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: dict[str, str], submodules: Iterable[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``.

    Parameters
    ----------
    package : str
        The package's dotted name (its ``__name__``).
    exports : dict of str to str
        Each exported name and the module that holds it: relative to ``package`` (``"fit"``)
        or absolute (``"fid.methods"``, any name with a dot). A name is imported on its first
        use and kept in the package's namespace.
    submodules : iterable of str, optional
        Subpackages and modules reachable as attributes (``fid.io`` after ``import fid``).
    """
    subs = frozenset(submodules)

    def __getattr__(name: str) -> Any:
        if name in subs:
            return importlib.import_module(f"{package}.{name}")
        mod = exports.get(name)
        if mod is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(mod if "." in mod else f"{package}.{mod}"), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
