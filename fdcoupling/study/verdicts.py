# SPDX-License-Identifier: MIT
"""What the stability map's cells share: a run that the code refuses up front or that stops
is a verdict, not an error."""

from __future__ import annotations

import typing

from fdcoupling.errors import InputError, SimulationError

__all__ = ["attempt"]

def attempt[T](result: dict, run: typing.Callable[[], T]) -> T | None:
    """``run()``'s value; None with ``result`` marked ``refused`` (an InputError: the
    reason kept) or ``unstable`` (a SimulationError: what stopped it)."""
    try:
        return run()
    except InputError as err:
        result.update(verdict="refused", detail=str(err).split(": ", 1)[-1][:200])
    except SimulationError as err:
        result.update(verdict="unstable", detail=str(err)[:200])
    return None
