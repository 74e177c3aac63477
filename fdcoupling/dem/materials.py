# SPDX-License-Identifier: MIT
"""Materials and their pair tables, as LIGGGHTS' ``peratomtypepair`` properties.

Effective properties (LIGGGHTS ``model hertz tangential history``; Di Renzo & Di Maio 2004):
1/Y* = (1 - nu_i^2)/Y_i + (1 - nu_j^2)/Y_j, 1/G* = 2(2 - nu_i)(1 + nu_i)/Y_i + (same for j),
beta = ln e / sqrt(ln^2 e + pi^2) with e the pair's coefficient of restitution.
"""

from __future__ import annotations

import typing
from collections.abc import Sequence

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["Material", "PairTable", "check_material_ids"]


class Material(typing.NamedTuple):
    """One material type.

    Args:
        young: Young's modulus Y (Pa, > 0).
        poisson: Poisson ratio nu (in (-1, 0.5)).
        restitution: coefficient of restitution e (in (0, 1]).
        friction: Coulomb friction coefficient mu (>= 0).
        rolling_friction: rolling resistance coefficient (>= 0, constant directional torque).
    """

    young: float
    poisson: float = 0.3
    restitution: float = 0.9
    friction: float = 0.3
    rolling_friction: float = 0.0

    def check(self, name: str = "material") -> None:
        if not (np.isfinite(self.young) and self.young > 0):
            raise InputError(f"{name}: young must be positive, got {self.young}")
        if not (-1.0 < self.poisson < 0.5):
            raise InputError(f"{name}: poisson must be in (-1, 0.5), got {self.poisson}")
        if not (0.0 < self.restitution <= 1.0):
            raise InputError(f"{name}: restitution must be in (0, 1], got {self.restitution}")
        if not self.friction >= 0 or not self.rolling_friction >= 0:
            raise InputError(f"{name}: friction and rolling_friction must be >= 0")

    @property
    def shear_modulus(self) -> float:
        return self.young / (2.0 * (1.0 + self.poisson))


class PairTable(typing.NamedTuple):
    """Per pair of material types (n_types x n_types arrays)."""

    y_star: np.ndarray
    g_star: np.ndarray
    beta: np.ndarray
    friction: np.ndarray
    rolling: np.ndarray

    @classmethod
    def from_materials(cls, materials: Sequence[Material], restitution: np.ndarray | None = None,
                       friction: np.ndarray | None = None) -> PairTable:
        """Mix the materials pairwise; ``restitution``/``friction`` override pair values.

        Without overrides, a pair's e and mu are the smaller of the two materials'.
        """
        if not materials:
            raise InputError("materials: at least one material is needed")
        for k, m in enumerate(materials):
            m.check(f"material {k}")
        Y = np.array([m.young for m in materials])
        nu = np.array([m.poisson for m in materials])
        inv_y = (1 - nu**2) / Y
        inv_g = 2 * (2 - nu) * (1 + nu) / Y
        y_star = 1.0 / (inv_y[:, None] + inv_y[None, :])
        g_star = 1.0 / (inv_g[:, None] + inv_g[None, :])
        e = np.array([m.restitution for m in materials])
        mu = np.array([m.friction for m in materials])
        mur = np.array([m.rolling_friction for m in materials])
        e_pair = (np.minimum(e[:, None], e[None, :]) if restitution is None
                  else np.asarray(restitution))
        mu_pair = np.minimum(mu[:, None], mu[None, :]) if friction is None else np.asarray(friction)
        log_e = np.log(e_pair)
        beta = log_e / np.sqrt(log_e**2 + np.pi**2)
        return cls(y_star, g_star, beta, mu_pair.astype(float),
                   np.minimum(mur[:, None], mur[None, :]))


def check_material_ids(count: int, **ids: np.ndarray) -> None:
    """Refuse material ids outside 0 … count - 1 (keyword: what holds them)."""
    for what, values in ids.items():
        bad = (values < 0) | (values >= count)
        if np.any(bad):
            raise InputError(f"dem: {what} material id {int(values[bad][0])} is unknown; "
                             f"material ids are 0 … {count - 1}")
