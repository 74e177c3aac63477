# SPDX-License-Identifier: MIT
"""fdcoupling: resolved fluid-particle simulation on DOLFINx with a DEM.

The top level imports nothing heavy: ``fdcoupling.dem`` works with numpy alone, and
``fdcoupling.fluid``/``fdcoupling.meshing`` bring in DOLFINx only when imported.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("fdcoupling")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
