# SPDX-License-Identifier: MIT
"""Particle state as a structure of arrays: 3D spheres or 2D disks (rotation about z)."""

from __future__ import annotations

import dataclasses

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["Particles"]


@dataclasses.dataclass
class Particles:
    """Positions, velocities, angular velocities and the properties of every particle.

    Vectors always have three components; for ``dim == 2`` (disks in the x-y plane) the z
    components of x and v and the x, y components of omega stay zero. Disk masses are per
    unit depth (m = rho pi r^2, I = m r^2 / 2); sphere m = 4/3 rho pi r^3, I = 2/5 m r^2.

    ``ids`` are permanent identities: contact history is keyed by them, so it survives
    neighbour-list rebuilds and any reordering of the arrays.
    """

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    density: np.ndarray
    material: np.ndarray
    dim: int = 3
    ids: np.ndarray | None = None
    charge: np.ndarray | None = None
    mass: np.ndarray = dataclasses.field(init=False)
    inertia: np.ndarray = dataclasses.field(init=False)

    @classmethod
    def create(cls, positions, radius, density, *, velocities=None, omega=None, material=0,
               dim: int = 3, charge=None) -> Particles:
        """Particles at ``positions`` (n x dim or n x 3); scalars broadcast to all particles."""
        pos = np.atleast_2d(np.asarray(positions, dtype=float))
        n = len(pos)
        x = np.zeros((n, 3))
        x[:, : pos.shape[1]] = pos

        def vec(value):
            out = np.zeros((n, 3))
            if value is not None:
                val = np.atleast_2d(np.asarray(value, dtype=float))
                out[:, : val.shape[1]] = val
            return out

        return cls(
            x=x, v=vec(velocities), omega=vec(omega),
            radius=np.broadcast_to(np.asarray(radius, float), (n,)).copy(),
            density=np.broadcast_to(np.asarray(density, float), (n,)).copy(),
            material=np.broadcast_to(np.asarray(material, np.int64), (n,)).copy(),
            dim=dim, charge=None if charge is None else
            np.broadcast_to(np.asarray(charge, float), (n,)).copy(),
        )

    def __post_init__(self) -> None:
        if self.dim not in (2, 3):
            raise InputError(f"particles: dim must be 2 or 3, got {self.dim}")
        n = len(self.x)
        for name in ("radius", "density"):
            arr = getattr(self, name)
            bad = ~(np.isfinite(arr) & (arr > 0))
            if bad.any():
                i = int(np.argmax(bad))
                raise InputError(f"particles: {name} must be positive; particle {i} has {arr[i]}")
        if self.ids is None:
            self.ids = np.arange(n, dtype=np.int64)
        if self.dim == 2:
            if np.any(self.x[:, 2] != 0) or np.any(self.v[:, 2] != 0):
                raise InputError("particles: 2D disks need z = 0 and v_z = 0")
            self.omega[:, :2] = 0.0
            self.mass = self.density * np.pi * self.radius**2
            self.inertia = 0.5 * self.mass * self.radius**2
        else:
            self.mass = self.density * 4.0 / 3.0 * np.pi * self.radius**3
            self.inertia = 0.4 * self.mass * self.radius**2

    def __len__(self) -> int:
        return len(self.x)

    def append(self, other: Particles) -> None:
        """Add ``other``'s particles in place (new ids after the largest; every holder of
        this object sees them)."""
        if other.dim != self.dim:
            raise InputError(f"particles: cannot add {other.dim}D particles to {self.dim}D ones")
        start = int(self.ids.max()) + 1 if len(self) else 0
        for name in ("x", "v", "omega", "radius", "density", "material"):
            setattr(self, name, np.concatenate([getattr(self, name), getattr(other, name)]))
        self.ids = np.concatenate([self.ids, start + np.arange(len(other), dtype=np.int64)])
        if self.charge is not None or other.charge is not None:
            mine = self.charge if self.charge is not None else np.zeros(len(self) - len(other))
            theirs = other.charge if other.charge is not None else np.zeros(len(other))
            self.charge = np.concatenate([mine, theirs])
        self.__post_init__()

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy."""
        return float(0.5 * np.sum(self.mass * np.sum(self.v**2, axis=1))
                     + 0.5 * np.sum(self.inertia * np.sum(self.omega**2, axis=1)))

    def copy(self) -> Particles:
        """A deep copy."""
        return dataclasses.replace(self, **{f.name: np.copy(getattr(self, f.name))
                                            for f in dataclasses.fields(self) if f.init
                                            and isinstance(getattr(self, f.name), np.ndarray)})
