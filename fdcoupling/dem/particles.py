# SPDX-License-Identifier: MIT
"""Particle state as a structure of arrays: 3D spheres or 2D disks (rotation about z), and
the registry of the per-particle fields other layers keep (like LIGGGHTS' ``fix
property/atom``): adding particles and saving or restoring the state handle every field,
whoever registered it, the same way."""

from __future__ import annotations

import dataclasses
import operator
import typing

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["Field", "Particles", "registered"]

#: the state of every particle (saved; the rest is recomputed from it)
_STATE = ("x", "v", "omega", "ids", "radius", "density", "material")


def registered(name: str, particles: str = "particles") -> property:
    """An attribute of a layer's class that is the registered field ``name`` of the
    particles it holds at the (dotted) attribute ``particles``: the layer reads and writes
    it as its own array, and it grows and is saved with the particles."""
    holder = operator.attrgetter(particles)

    def get(self) -> np.ndarray:
        return holder(self)[name]

    def set_(self, value) -> None:
        holder(self)[name] = value

    return property(get, set_, doc=f"The particles' registered ``{name}``.")


class Field(typing.NamedTuple):
    """A registered per-particle field: its array is ``(n, *shape)``; particles added later
    get ``fill``; ``saved`` fields are part of :meth:`Particles.state_dict`."""

    shape: tuple[int, ...] = ()
    dtype: typing.Any = float
    fill: typing.Any = 0.0
    saved: bool = True


@dataclasses.dataclass
class Particles:
    """Positions, velocities, angular velocities and the properties of every particle.

    Vectors always have three components; for ``dim == 2`` (disks in the x-y plane) the z
    components of x and v and the x, y components of omega stay zero. Disk masses are per
    unit depth (m = rho pi r^2, I = m r^2 / 2); sphere m = 4/3 rho pi r^3, I = 2/5 m r^2.

    ``ids`` are permanent identities: contact history is keyed by them, so it survives
    neighbour-list rebuilds and any reordering of the arrays.

    Other layers keep their per-particle state here (:meth:`register`, ``particles[name]``):
    the DEM its forces and wall-contact history, the coupling the hydrodynamic force, the
    runner which particles are held in place.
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
    fields: dict[str, Field] = dataclasses.field(default_factory=dict, init=False, repr=False)
    _values: dict[str, np.ndarray] = dataclasses.field(default_factory=dict, init=False,
                                                       repr=False)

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
        for name, field in self.fields.items():
            self._values[name] = np.concatenate(
                [self._values[name], np.full((len(other),) + field.shape, field.fill,
                                             dtype=field.dtype)])
        if self.charge is not None or other.charge is not None:
            mine = self.charge if self.charge is not None else np.zeros(len(self) - len(other))
            theirs = other.charge if other.charge is not None else np.zeros(len(other))
            self.charge = np.concatenate([mine, theirs])
        self.__post_init__()

    # -- the registry of per-particle fields ----------------------------------------------
    def register(self, name: str, shape: tuple[int, ...] = (), dtype=float, fill=0.0,
                 saved: bool = True) -> np.ndarray:
        """Add the per-particle field ``name``, ``(n, *shape)``, every entry ``fill``; returns
        it. Registering a name again keeps its values (a layer rebuilt on the same
        particles)."""
        field = Field(tuple(shape), dtype, fill, saved)
        if name in _STATE or name in ("mass", "inertia", "charge", "dim"):
            raise ValueError(f"particles: {name!r} is a built-in field")
        old = self.fields.get(name)
        if old is None or old.shape != field.shape:
            self._values[name] = np.full((len(self),) + field.shape, fill, dtype=dtype)
        self.fields[name] = field
        return self._values[name]

    def __getitem__(self, name: str) -> np.ndarray:
        return self._values[name]

    def __setitem__(self, name: str, value) -> None:
        """Replace a registered field's values (same shape)."""
        field = self.fields[name]
        array = np.asarray(value, dtype=field.dtype)
        if array.shape != (len(self),) + field.shape:
            raise ValueError(f"particles: {name!r} needs shape {(len(self),) + field.shape}, "
                             f"got {array.shape}")
        self._values[name] = array.copy()

    def state_dict(self) -> dict[str, np.ndarray]:
        """The particles' state and every saved registered field, as ``particles.NAME``."""
        state = {f"particles.{k}": np.array(getattr(self, k)) for k in _STATE}
        state.update({f"particles.{k}": self._values[k].copy()
                      for k, f in self.fields.items() if f.saved})
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` into particles of the same number and ids; registered
        fields the state does not hold keep their values."""
        if len(state["particles.x"]) != len(self) or np.any(state["particles.ids"] != self.ids):
            raise InputError("restart: the checkpoint holds other particles than the scene")
        for k in ("x", "v", "omega"):
            getattr(self, k)[...] = state[f"particles.{k}"]
        for k, field in self.fields.items():
            if field.saved and f"particles.{k}" in state:
                self[k] = state[f"particles.{k}"]

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy."""
        return float(0.5 * np.sum(self.mass * np.sum(self.v**2, axis=1))
                     + 0.5 * np.sum(self.inertia * np.sum(self.omega**2, axis=1)))

    def take(self, rows: np.ndarray, fields: typing.Iterable[str] | None = None) -> Particles:
        """A copy of the particles at ``rows``, in that order, with the registered
        ``fields`` (default: all of them); ids go with their particles."""
        def take(a):  # np.take: 5x faster than a[rows] for (n, 3) arrays
            return np.take(a, rows, axis=0)

        new = Particles(x=take(self.x), v=take(self.v), omega=take(self.omega),
                        radius=take(self.radius), density=take(self.density),
                        material=take(self.material), dim=self.dim, ids=take(self.ids),
                        charge=None if self.charge is None else take(self.charge))
        for name in self.fields if fields is None else fields:
            new.fields[name] = self.fields[name]
            new._values[name] = take(self._values[name])
        return new

    def copy(self) -> Particles:
        """A deep copy."""
        new = dataclasses.replace(self, **{f.name: np.copy(getattr(self, f.name))
                                           for f in dataclasses.fields(self) if f.init
                                           and isinstance(getattr(self, f.name), np.ndarray)})
        new.fields = dict(self.fields)
        new._values = {k: v.copy() for k, v in self._values.items()}
        return new
