# SPDX-License-Identifier: MIT
"""Resolved coupling (particles larger than the cells), fictitious-domain methods:

- :mod:`.indicator`: solid fraction at points, sharp or smoothed;
- :mod:`.locate`: the points of the mesh near each particle (k-d trees);
- :mod:`.penalty`: implicit penalty (Brinkman) forcing at quadrature points (the default);
- :mod:`.direct`: explicit direct forcing of the tentative velocity (nu dt / h^2 < 1);
- :mod:`.adapt`: dynamic refinement, the mesh re-made around the particles as they move.
"""
