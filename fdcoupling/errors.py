# SPDX-License-Identifier: MIT
"""Errors a user can act on; the command line maps them to exit codes without tracebacks."""


class FdcError(Exception):
    """Base class of fdcoupling's own errors."""

    exit_code = 1


class InputError(FdcError, ValueError):
    """Bad input: a file, key or value outside what is allowed (exit code 2)."""

    exit_code = 2


class SimulationError(FdcError, RuntimeError):
    """A run that failed while running, e.g. NaN or blow-up (exit code 1)."""

    exit_code = 1
