# SPDX-License-Identifier: MIT
"""Unresolved coupling (particles smaller than the cells), beside the resolved one.

- :mod:`.drag`: the drag closures, each a file, chosen by name;
- :mod:`.coarse_graining`: particle quantities to fields and back (centroid, Gaussian
  kernel, diffusion), conservative and adjoint.

The volume-averaged fluid and the unresolved coupled step are not built yet
(docs/method.md, "Unresolved coupling").
"""
