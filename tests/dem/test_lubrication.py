# SPDX-License-Identifier: MIT
"""Squeeze-film lubrication against its analytic approach (Brenner 1961 leading term).

Without other forces m* dv_n/dt = -c(gap) v_n with v_n = d gap / dt, so the normal speed
is a function of the gap alone: v_n(gap) = v_n0 + (1/m*) int_gap^gap0 c(s) ds, with
c = 6 pi mu R*^2 (1/s - 1/cutoff) for spheres and 3 sqrt(2) pi mu R*^1.5 (s^-1.5 -
cutoff^-1.5) for disks.
"""

import math

import numpy as np
import pytest

from fdcoupling.dem import (
    DEM,
    Interactions,
    Material,
    Models,
    Particles,
    Plane,
    TriangleMesh,
    Walls,
)
from fdcoupling.errors import InputError

R, RHO, MU = 1e-3, 1500.0, 1e-2
CUTOFF, MIN_GAP = 0.2 * R, 1e-3 * R
LUB = Models(lubrication=True)


def _interactions(cutoff=CUTOFF):
    return Interactions(viscosity=MU, lubrication_range=cutoff, lubrication_min_gap=MIN_GAP)


def _integral(r_star, gap0, gap, dim):
    """int_gap^gap0 c(s) ds."""
    if dim == 3:
        return 6 * math.pi * MU * r_star**2 * (math.log(gap0 / gap) - (gap0 - gap) / CUTOFF)
    k = 3 * math.sqrt(2) * math.pi * MU * r_star**1.5
    return k * (2 * (gap**-0.5 - gap0**-0.5) - (gap0 - gap) * CUTOFF**-1.5)


def _approach(dem, gap_of, stop):
    """Step until the gap falls below ``stop``; return the gap and the normal speed."""
    for _ in range(200000):
        dem.step()
        gap, vn = gap_of()
        if gap < stop or vn >= 0:
            return gap, vn
    raise AssertionError("never reached the gap")


@pytest.mark.parametrize("dim", [3, 2])
def test_sphere_approaching_a_wall_follows_the_film_resistance(dim):
    gap0, stop = 0.15 * R, 0.02 * R
    p = Particles.create([[0, R + gap0] + [0] * (dim - 2)], R, RHO, dim=dim)
    v0 = 2 * _integral(R, gap0, stop, dim) / p.mass[0]  # arrives at `stop` with v0 / 2
    p.v[0, 1] = -v0
    walls = Walls([Plane((0, 0, 0), (0, 1, 0))])
    dem = DEM(p, [Material(1e7, 0.3)], walls=walls, gravity=(0,) * dim, models=LUB,
              interactions=_interactions(), dt=1e-6)
    gap, vn = _approach(dem, lambda: (p.x[0, 1] - R, p.v[0, 1]), stop)
    expected = -v0 + _integral(R, gap0, gap, dim) / p.mass[0]
    assert expected < -0.2 * v0 and expected > -0.8 * v0  # the film slowed it, not stopped
    assert vn == pytest.approx(expected, rel=0.01)
    assert np.allclose(dem.wall_force[0, 1], -dem.force[0, 1])  # reaction on the wall


def test_a_triangulated_floor_carries_the_same_film_as_the_plane():
    """One film per particle against its nearest triangle: on a floor of two triangles,
    above their shared edge, the approach is the plane's to round-off."""
    gap0, stop = 0.15 * R, 0.02 * R
    square = TriangleMesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]) * 0.01,
                          np.array([[0, 1, 2], [0, 2, 3]]))
    speeds = []
    for walls in (Walls([Plane((0, 0, 0), (0, 0, 1))]), Walls(meshes=[square])):
        p = Particles.create([[0.001, 0.001, R + gap0]], R, RHO)  # above the diagonal
        v0 = 2 * _integral(R, gap0, stop, 3) / p.mass[0]
        p.v[0, 2] = -v0
        dem = DEM(p, [Material(1e7, 0.3)], walls=walls, gravity=(0, 0, 0), models=LUB,
                  interactions=_interactions(), dt=1e-6)
        gap, vn = _approach(dem, lambda p=p: (p.x[0, 2] - R, p.v[0, 2]), stop)
        speeds.append((gap, vn, dem.wall_force[0, 2], dem.force[0, 2]))
    (gap_p, vn_p, _, _), (gap_m, vn_m, wall_m, force_m) = speeds
    assert vn_p < -0.2 * (2 * _integral(R, gap0, stop, 3) / p.mass[0])
    assert gap_m == pytest.approx(gap_p, rel=1e-9) and vn_m == pytest.approx(vn_p, rel=1e-9)
    assert wall_m == pytest.approx(-force_m)  # reaction on the mesh wall


def test_two_spheres_closing_head_on_use_the_reduced_radius_and_mass():
    gap0, stop = 0.15 * R, 0.02 * R
    half = R + gap0 / 2
    p = Particles.create([[-half, 0, 0], [half, 0, 0]], R, RHO)
    v0 = 2 * _integral(R / 2, gap0, stop, 3) / (p.mass[0] / 2)
    p.v[:, 0] = [v0 / 2, -v0 / 2]
    dem = DEM(p, [Material(1e7, 0.3)], gravity=(0, 0, 0), models=LUB,
              interactions=_interactions(), dt=1e-6)

    def gap_and_speed():
        return p.x[1, 0] - p.x[0, 0] - 2 * R, p.v[1, 0] - p.v[0, 0]

    gap, vn = _approach(dem, gap_and_speed, stop)
    expected = -v0 + _integral(R / 2, gap0, gap, 3) / (p.mass[0] / 2)
    assert vn == pytest.approx(expected, rel=0.01)
    assert p.v[0, 0] == pytest.approx(-p.v[1, 0])  # equal and opposite


def test_a_thin_film_stops_the_approach_within_a_step_without_reversing_it():
    """c dt / m >> 1: the backward-Euler force brings the speed towards zero, no bounce."""
    gap0, v0 = 2 * MIN_GAP, 1e-4
    p = Particles.create([[0, 0, R + gap0]], R, RHO, velocities=[[0, 0, -v0]])
    walls = Walls([Plane((0, 0, 0), (0, 0, 1))])
    dem = DEM(p, [Material(1e7, 0.3)], walls=walls, gravity=(0, 0, 0), models=LUB,
              interactions=_interactions(), dt=1e-3, allow_large_dt=True)
    c = 6 * math.pi * MU * R**2 * (1 / gap0 - 1 / CUTOFF)
    assert c * dem.dt / p.mass[0] > 10
    for _ in range(3):
        dem.step()
        assert -v0 <= p.v[0, 2] <= 0.0


def test_nothing_acts_beyond_the_cut_off():
    p = Particles.create([[0, 0, R + 1.01 * CUTOFF]], R, RHO, velocities=[[0, 0, -1e-4]])
    walls = Walls([Plane((0, 0, 0), (0, 0, 1))])
    dem = DEM(p, [Material(1e7, 0.3)], walls=walls, gravity=(0, 0, 0), models=LUB,
              interactions=_interactions(), dt=1e-6)
    dem.step()
    assert p.v[0, 2] == -1e-4


@pytest.mark.parametrize("kw", [{"viscosity": 0.0}, {"lubrication_min_gap": 0.0},
                                {"lubrication_range": 0.5 * MIN_GAP}])
def test_lubrication_without_its_parameters_is_refused(kw):
    it = {"viscosity": MU, "lubrication_range": CUTOFF, "lubrication_min_gap": MIN_GAP, **kw}
    p = Particles.create([[0, 0, 2 * R]], R, RHO)
    with pytest.raises(InputError, match="lubrication needs"):
        DEM(p, [Material(1e7, 0.3)], gravity=(0, 0, 0), models=LUB,
            interactions=Interactions(**it))


@pytest.mark.parametrize("threads", [1, 2])
def test_only_the_chosen_particles_feel_the_film(threads, monkeypatch):
    """``rows``: the film acts between two chosen particles and between a chosen one and a
    wall, not on a pair with another particle (the hybrid step's small ones), also in a
    run in space order; a particle added later feels it once :meth:`DEM.lubricate` says."""
    monkeypatch.setattr("fdcoupling.dem.system.SORT_MIN_PARTICLES", 1)
    gap0, v0 = 0.15 * R, 0.05
    half = R + gap0 / 2
    x = [[-half, 0, 0.01], [half, 0, 0.01],  # a chosen pair
         [-half, 0.01, 0.01], [half, 0.01, 0.01],  # a chosen particle and another
         [0.02, 0, R + gap0], [0.03, 0, R + gap0]]  # another and a chosen one on the floor
    p = Particles.create(x, R, RHO)
    p.v[[0, 2], 0], p.v[[1, 3], 0], p.v[4:, 2] = v0 / 2, -v0 / 2, -v0
    dem = DEM(p, [Material(1e7, 0.3)], walls=Walls([Plane((0, 0, 0), (0, 0, 1))]),
              gravity=(0, 0, 0), dt=1e-6, threads=threads, sort_interval=3)
    dem.enable_lubrication(MU, CUTOFF, MIN_GAP, rows=np.array([0, 1, 2, 5]))
    start = p.v.copy()
    dem.run(50)
    assert len(dem._order) == len(p)  # it ran in space order
    np.testing.assert_array_equal(p.v[[2, 3, 4]], start[[2, 3, 4]])
    closing = p.v[0, 0] - p.v[1, 0]
    assert 0.5 * v0 < closing < (1 - 1e-4) * v0  # slowed, not stopped
    assert -v0 * (1 - 1e-4) < p.v[5, 2] < -0.5 * v0
    # a particle poured later: no film until lubricated
    dem.add(Particles.create([[0.04, 0, R + gap0]], R, RHO, velocities=[[0, 0, -v0]]))
    dem.run(10)
    assert p.v[6, 2] == -v0
    dem.lubricate([6])
    dem.run(10)
    assert p.v[6, 2] > -v0
