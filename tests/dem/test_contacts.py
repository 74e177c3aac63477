# SPDX-License-Identifier: MIT
"""Collisions against the analytic Hertz results (reference README §6), on both engines
where the law exists in both (spheres; the LAMMPS engine runs no disks)."""

import numpy as np
import pytest

from fdcoupling.dem import DEM, Material, Models, Particles, Plane, Walls, hertz_time

from .engines import ENGINES, NEEDS_LAMMPS, make

R, RHO, V0 = 1e-3, 2500.0, 0.5


def _collide(dem, p, index=0, v_axis=0):
    """Step through one contact; return (rebound velocity of particle `index`, duration)."""
    t0 = None
    for _ in range(100000):
        dem.step()
        if dem.contacts and t0 is None:
            t0 = dem.time - dem.dt
        if t0 is not None and not dem.contacts:
            return p.v[index, v_axis], dem.time - dem.dt - t0
    raise AssertionError("no contact ended")


@pytest.mark.parametrize("engine, dim", [("builtin", 2), ("builtin", 3),
                                         pytest.param("lammps", 3, marks=NEEDS_LAMMPS)])
@pytest.mark.parametrize("e", [0.3, 0.5, 0.9])
def test_head_on_restitution_and_duration(e, engine, dim):
    p = Particles.create([[-1.001 * R, 0], [1.001 * R, 0]], R, RHO,
                         velocities=[[V0, 0], [-V0, 0]], dim=dim)
    mat = Material(1e7, 0.3, restitution=e, friction=0.0)
    dem = make(engine, p, [mat], gravity=(0, 0) if dim == 2 else (0, 0, 0), dt=2e-7)
    v, duration = _collide(dem, p)
    assert -v / V0 == pytest.approx(e, rel=0.01)
    if e == 0.9:  # nearly elastic: the Hertz estimate of the duration holds
        m_star, r_star = p.mass[0] / 2, R / 2
        assert duration == pytest.approx(
            hertz_time(m_star, r_star, dem.table.y_star[0, 0], 2 * V0), rel=0.02)


@pytest.mark.parametrize("engine", ENGINES)
def test_elastic_contact_duration_matches_hertz(engine):
    p = Particles.create([[-1.001 * R, 0, 0], [1.001 * R, 0, 0]], R, RHO,
                         velocities=[[V0, 0, 0], [-V0, 0, 0]])
    dem = make(engine, p, [Material(1e7, 0.3, restitution=1.0, friction=0.0)],
               gravity=(0, 0, 0), dt=2e-7)
    v, duration = _collide(dem, p)
    assert -v / V0 == pytest.approx(1.0, abs=1e-3)
    t_h = hertz_time(p.mass[0] / 2, R / 2, dem.table.y_star[0, 0], 2 * V0)
    assert duration == pytest.approx(t_h, rel=0.02)


@pytest.mark.parametrize("engine", ENGINES)
def test_sphere_on_wall_restitution(engine):
    p = Particles.create([[0, 0, 1.001 * R]], R, RHO, velocities=[[0, 0, -V0]])
    walls = Walls([Plane((0, 0, 0), (0, 0, 1))])
    dem = make(engine, p, [Material(1e7, 0.3, restitution=0.5, friction=0.0)], walls=walls,
               gravity=(0, 0, 0), dt=2e-7)
    v, duration = _collide(dem, p, v_axis=2)
    assert v / V0 == pytest.approx(0.5, rel=0.01)
    t_h = hertz_time(p.mass[0], R, dem.table.y_star[0, 0], V0)
    assert duration == pytest.approx(t_h, rel=0.1)  # damped: longer than the elastic estimate
    assert np.allclose(dem.wall_force, 0.0)


@pytest.mark.parametrize("engine", ENGINES)
def test_oblique_impact_in_the_sliding_regime_follows_coulomb(engine):
    """Sliding throughout the contact: the tangential impulse is mu times the normal impulse,
    so v_t' = v_t - mu (1 + e) v_n and w' = (5/2) mu (1 + e) v_n / R (Maw et al. 1976).
    The normal force is kept non-negative (limit_force) as the rigid-body result assumes,
    and e is the rebound measured in this run (the normal impulse is m (1 + e) v_n)."""
    e, mu, vn, vt = 0.5, 0.1, 0.5, 1.0
    p = Particles.create([[0, 0, 1.001 * R]], R, RHO, velocities=[[vt, 0, -vn]])
    dem = make(engine, p, [Material(1e7, 0.3, restitution=e, friction=mu)],
               walls=Walls([Plane((0, 0, 0), (0, 0, 1))]), gravity=(0, 0, 0), dt=2e-7,
               models=Models(limit_force=True))
    _collide(dem, p, v_axis=2)
    e_actual = p.v[0, 2] / vn  # clipping the attraction raises e (about 0.55 here)
    impulse = mu * (1 + e_actual) * vn
    assert vt - p.v[0, 0] == pytest.approx(impulse, rel=0.01)
    assert p.omega[0, 1] == pytest.approx(2.5 * impulse / R, rel=0.01)
    assert p.v[0, 0] - R * p.omega[0, 1] > 0  # still sliding at the end


@pytest.mark.parametrize("engine", ENGINES)
def test_a_rolling_sphere_decelerates_at_five_sevenths_mu_r_g(engine):
    """Rolling without slip on a floor against the constant torque mu_r R F_n: m a = F_t
    and I a / R = -F_t R - mu_r R m g give a = -5/7 mu_r g for a sphere. It starts on the
    floor at the Hertz overlap of its weight, v = w R."""
    mu_r, g, v0 = 0.05, 9.81, 0.1
    mat = Material(1e7, 0.3, restitution=0.5, friction=0.5, rolling_friction=mu_r)
    mass = 4 / 3 * np.pi * R**3 * RHO
    y_star = mat.young / (2 * (1 - mat.poisson**2))
    overlap = (3 * mass * g / (4 * y_star * np.sqrt(R))) ** (2 / 3)
    p = Particles.create([[0, 0, R - overlap]], R, RHO, velocities=[[v0, 0, 0]],
                         omega=[[0, v0 / R, 0]])
    dem = make(engine, p, [mat], walls=Walls([Plane((0, 0, 0), (0, 0, 1))]),
               gravity=(0, 0, -g), dt=1e-6, models=Models(rolling=True))
    dem.run(20000)
    deceleration = (v0 - p.v[0, 0]) / dem.time
    assert deceleration == pytest.approx(5 / 7 * mu_r * g, rel=0.01)
    assert p.v[0, 0] - R * p.omega[0, 1] == pytest.approx(0.0, abs=1e-3 * v0)  # rolling


def test_energy_is_conserved_without_damping_and_friction():
    """e = 1, mu = 0: 125 spheres colliding in a box, >= 10^4 contacts, drift < 1e-4."""
    from fdcoupling.dem import box_walls
    from fdcoupling.dem.neighbours import pair_keys
    from fdcoupling.dem.packing import lattice

    rng = np.random.default_rng(3)
    side = 12.5 * R
    x = lattice((0, 0, 0), (side, side, side), 2.5 * R)
    p = Particles.create(x, R, RHO, velocities=rng.normal(0, 3.0, size=(len(x), 3)))
    mat = Material(1e7, 0.3, restitution=1.0, friction=0.0)
    dem = DEM(p, [mat], walls=box_walls((0, 0, 0), (side, side, side)), gravity=(0, 0, 0),
              dt=1.5e-6)
    e0 = dem.energy()
    contacts, previous = 0, np.empty(0, dtype=np.int64)
    for _ in range(200000):
        dem.step()
        pi, pj = dem.pairs
        touching = np.sum((p.x[pi] - p.x[pj]) ** 2, axis=1) < (2 * R) ** 2
        now = pair_keys(p.ids, pi[touching], pj[touching])
        contacts += int(np.count_nonzero(~np.isin(now, previous)))
        previous = now
        if contacts >= 10000:
            break
    assert contacts >= 10000
    assert abs(dem.energy() - e0) / e0 < 1e-4


KERNELS = """
import json
from fdcoupling.dem import DEM, Interactions, Material, Models, Particles, box_walls
from fdcoupling.dem.contact.kernels import make_kernels

interactions = Interactions(hamaker=1e-20, vdw_cutoff=1e-4, surface_tension=0.07,
                            rupture_distance=1e-4)
out = {}
for name, models in (("plain", Models()), ("cohesive", Models(van_der_waals=True,
                                                             capillary=True))):
    p = Particles.create([[0, 0, 0], [2.1e-3, 0, 0]], 1e-3, 1000.0)
    DEM(p, [Material(1e7)], walls=box_walls((-0.01,) * 3, (0.01,) * 3), gravity=(0, 0, 0),
        models=models, interactions=interactions, dt=1e-8, free_flight=False).run(2)
    force, run = make_kernels(models).force, make_kernels(models).run
    walls = force.py_func.__globals__["block_walls"]  # the wall loop (serial code)
    hits = sum(run.stats.cache_hits.values())
    out[name] = {"hits": hits, "ir": 0 if hits else len("".join(walls.inspect_llvm().values()))}
print(json.dumps(out))
"""


def test_unused_laws_leave_no_code_and_the_kernels_are_cached_on_disk(tmp_path):
    import json
    import os
    import subprocess
    import sys

    def run():
        # one thread: the serial kernels, whose callees numba lists (the threaded ones
        # compile the wall loop inside the parallel region)
        env = os.environ | {"FDCOUPLING_CACHE": str(tmp_path), "OMP_NUM_THREADS": "1"}
        done = subprocess.run([sys.executable, "-c", KERNELS], capture_output=True, text=True,
                              env=env, timeout=600, check=True)
        return json.loads(done.stdout.strip().splitlines()[-1])

    first, second = run(), run()
    # compiled in the first process; the switches are compile-time constants, so the laws
    # that are off leave no code behind
    assert first["plain"]["hits"] == first["cohesive"]["hits"] == 0
    assert first["plain"]["ir"] < 0.97 * first["cohesive"]["ir"]
    # a new process loads both from the disk cache instead of compiling them
    assert second["plain"]["hits"] > 0 and second["cohesive"]["hits"] > 0
