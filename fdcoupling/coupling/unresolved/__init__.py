# SPDX-License-Identifier: MIT
"""Unresolved coupling (particles smaller than the cells), beside the resolved one.

- :mod:`.drag`: the drag closures, each a file, chosen by name.

The volume-averaged fluid, coarse graining and the unresolved coupled step are not built
yet (docs/method.md, "Unresolved coupling").
"""
