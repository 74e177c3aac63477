# SPDX-License-Identifier: MIT
"""Output that ParaView reads: fields (VTX/ADIOS2) and, later, particles."""

from fdcoupling.io.fields import FieldWriter

__all__ = ["FieldWriter"]
