# SPDX-License-Identifier: MIT
"""Studies of the method itself (``fdcoupling study``), and the advice built on them.

- :mod:`.tradeoff`: error and cost of every knob that changes the cost;
- :mod:`.stability`: where the coupled method is stable, accurate, or refused;
- :mod:`.advice`: ``fdcoupling check --target-error``, from the fitted trade.
"""
