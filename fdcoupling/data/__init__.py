# SPDX-License-Identifier: MIT
"""Reference data shipped with fdcoupling (each file cites its source) and the loaders of
its two formats: CSV tables whose provenance lines start with ``#``, and TOML."""

from __future__ import annotations

import tomllib
from importlib.resources import files

import numpy as np

__all__ = ["load_table", "load_toml", "parse_table"]


def parse_table(text: str, text_columns: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Columns of a CSV text whose provenance lines start with ``#`` (numbers, except the
    ``text_columns``)."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    names = [n.strip() for n in lines[0].split(",")]
    rows = [[v.strip() for v in ln.split(",")] for ln in lines[1:]]
    return {n: np.array([r[i] if n in text_columns else float(r[i]) for r in rows])
            for i, n in enumerate(names)}


def load_table(name: str, text_columns: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """The columns of the package's table ``name`` (a CSV file of this folder)."""
    return parse_table(files(__name__).joinpath(name).read_text(), text_columns)


def load_toml(name: str) -> dict:
    """The package's TOML file ``name``."""
    return tomllib.loads(files(__name__).joinpath(name).read_text())
