# SPDX-License-Identifier: MIT
"""Packages that import their names on first use (PEP 562), so that importing one light
module of a package (a table of defaults) does not load its heavy neighbours."""

from __future__ import annotations

import importlib
from collections.abc import Callable

__all__ = ["lazy_exports"]


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[Callable, list[str]]:
    """A module ``__getattr__`` that imports each name of ``exports`` (name -> module) when
    it is first asked for, and the package's ``__all__``."""

    def __getattr__(name: str):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(exports[name]), name)

    return __getattr__, sorted(exports)
