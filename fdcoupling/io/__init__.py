# SPDX-License-Identifier: MIT
"""Output that ParaView reads: fields (VTX/ADIOS2) and particles (VTU series).

The particle writer needs no DOLFINx; the field writer imports it on first use.
"""

from fdcoupling.io.particles import ParticleWriter

__all__ = ["FieldWriter", "ParticleWriter"]


def __getattr__(name):
    if name == "FieldWriter":
        from fdcoupling.io.fields import FieldWriter

        return FieldWriter
    raise AttributeError(name)
