# SPDX-License-Identifier: MIT
"""Neighbour lists, cohesion laws, sub-cycling, static equilibrium and bad input."""

import math

import numpy as np
import pytest

from fdcoupling.dem import (
    DEM,
    Cylinder,
    Interactions,
    Material,
    Models,
    Particles,
    Plane,
    Walls,
    box_walls,
)
from fdcoupling.dem.contact.cohesion import EPSILON_0
from fdcoupling.dem.neighbours import bin_grid, brute_force_pairs, build_pairs
from fdcoupling.dem.packing import random_in_box
from fdcoupling.dem.threads import max_threads
from fdcoupling.errors import InputError

from .engines import ENGINES, make

R, RHO = 1e-3, 2500.0
MAT = Material(1e7, 0.3, restitution=0.5, friction=0.5)


def test_verlet_list_matches_brute_force_after_many_rebuilds():
    rng = np.random.default_rng(0)
    lo, hi = (0, 0, 0), (0.02, 0.02, 0.02)
    radii = rng.uniform(0.5e-3, 1e-3, 300)
    x = random_in_box(300, 1e-3, lo, hi, seed=2)
    p = Particles.create(x, radii, RHO, velocities=rng.normal(0, 0.5, (300, 3)))
    dem = DEM(p, [MAT], walls=box_walls(lo, hi), gravity=(0, 0, -9.81), dt=1e-6, skin=2e-4)
    checked = 0
    for _ in range(3000):
        dem.step()
        if dem.stats.steps % 300 == 0:
            # every pair within contact range is in the list
            touching = brute_force_pairs(p.x, p.radius, 0.0)
            listed = set(zip(*(a.tolist() for a in dem.pairs), strict=True))
            assert touching <= listed
            checked += 1
    assert dem.stats.builds > 20 and checked == 10
    # a fresh build equals brute force exactly
    pi, pj = build_pairs(p.x, p.radius, dem.reach)
    assert set(zip(pi.tolist(), pj.tolist(), strict=True)) == brute_force_pairs(p.x, p.radius,
                                                                               dem.reach)
    assert dem.stats.mean_lifetime > 1 and np.isfinite(dem.stats.estimate)


def test_tiny_particles_far_apart_are_binned_in_a_bounded_grid():
    """2000 spheres of 2.5 nm in a 6 cm box asked for 1024^3 bins (8 GB) before the bins
    were capped at about 32 per particle (found by the scene fuzzer)."""
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 0.06, (2000, 3))
    x[:2, :] = [[0.01, 0.01, 0.01], [0.01, 0.01, 0.01 + 4e-9]]  # one touching pair
    r = np.full(2000, 2.5e-9)
    _, cell, n = bin_grid(x, r, 1e-9)
    assert np.prod(n) <= 32 * len(x) + 1000 and cell >= 2 * 2.5e-9 + 1e-9
    pi, pj = build_pairs(x, r, 1e-9)
    assert set(zip(pi.tolist(), pj.tolist(), strict=True)) == brute_force_pairs(x, r, 1e-9)
    assert (0, 1) in set(zip(pi.tolist(), pj.tolist(), strict=True))
    # a dense packing keeps bins of one reach
    dense = random_in_box(300, 1e-3, (0, 0, 0), (0.02, 0.02, 0.02), seed=2)
    assert bin_grid(dense, np.full(300, 1e-3), 0.0)[1] == 2e-3


def test_a_large_particle_among_small_ones_gets_every_pair_in_the_same_order(monkeypatch):
    from fdcoupling.dem import neighbours

    rng = np.random.default_rng(5)
    x = np.vstack([[0.015, 0.015, 0.015], rng.uniform(0.0, 0.03, (400, 3))])
    r = np.concatenate([[1e-2], np.full(400, 1e-3)])
    # rows of partners as long as the large particle's ~80
    monkeypatch.setattr(neighbours, "MAX_PARTNERS", 1000)
    monkeypatch.setattr(neighbours, "_partners", 16)
    rows = neighbours.build_pairs(x, r, 1e-4)
    assert 64 < neighbours._partners <= 1000
    # rows no longer than 64: one flat serial pass instead
    monkeypatch.setattr(neighbours, "MAX_PARTNERS", 64)
    monkeypatch.setattr(neighbours, "_partners", 16)
    flat = neighbours.build_pairs(x, r, 1e-4)
    assert neighbours._partners > neighbours.MAX_PARTNERS
    assert set(zip(*(a.tolist() for a in flat), strict=True)) == brute_force_pairs(x, r, 1e-4)
    np.testing.assert_array_equal(flat[0], rows[0])
    np.testing.assert_array_equal(flat[1], rows[1])


def test_history_survives_rebuilds_and_reordering():
    """A resting sphere pushed sideways keeps its tangential spring across list rebuilds."""
    p = Particles.create([[0, 0, R * 0.999], [0, 2.1 * R, R * 0.999]], R, RHO,
                         velocities=[[1e-3, 0, 0], [0, 0, 0]])
    walls = Walls([Plane((0, 0, 0), (0, 0, 1))])
    dem = DEM(p, [MAT], walls=walls, dt=1e-6)
    dem.run(200)
    spring = dem.wall_history[0, 0].copy()
    assert np.linalg.norm(spring) > 0
    keys, hist = dem._keys.copy(), dem.pair_history.copy()
    dem._rebuild()
    assert np.array_equal(dem._keys, keys) and np.array_equal(dem.pair_history, hist)


def _two(separation, models, interactions, charge=None):
    p = Particles.create([[0, 0, 0], [2 * R + separation, 0, 0]], R, RHO, charge=charge)
    return DEM(p, [MAT], gravity=(0, 0, 0), models=models, interactions=interactions, dt=1e-7)


def test_van_der_waals_matches_formula_and_cutoff():
    A, lmin = 1e-19, 4e-10
    it = Interactions(hamaker=A, vdw_min_separation=lmin, vdw_cutoff=1e-4)
    for sep in (1e-7, 1e-6, 1e-5):
        dem = _two(sep, Models(van_der_waals=True), it)
        expected = A / (12 * sep**2) * (2 * R) ** 2 / (4 * R)
        assert dem.force[0, 0] == pytest.approx(expected, rel=1e-10)  # pulled towards +x
    dem = _two(1e-11, Models(van_der_waals=True), it)  # below the minimum separation
    assert dem.force[0, 0] == pytest.approx(A / (12 * lmin**2) * R, rel=1e-10)
    assert _two(2e-4, Models(van_der_waals=True), it).force[0, 0] == 0.0


def test_electrostatic_matches_coulomb():
    q = 1e-12
    it = Interactions(eps_r=1.0, elec_cutoff=1.0)
    dem = _two(1e-3, Models(electrostatic=True), it, charge=[q, q])
    d = 2 * R + 1e-3
    assert dem.force[0, 0] == pytest.approx(-q * q / (4 * math.pi * EPSILON_0 * d**2), rel=1e-10)


def test_capillary_bridge_breaks_at_its_rupture_distance():
    gamma, theta, rupture = 0.072, 0.3, 1e-4
    it = Interactions(surface_tension=gamma, contact_angle=theta, rupture_distance=rupture)
    expected = 2 * math.pi * (R / 2) * gamma * math.cos(theta)
    assert _two(0.5 * rupture, Models(capillary=True), it).force[0, 0] == pytest.approx(expected)
    assert _two(1.01 * rupture, Models(capillary=True), it).force[0, 0] == 0.0
    # pulled apart slowly, the bridge holds until the rupture distance, then lets go
    p = Particles.create([[0, 0, 0], [2 * R + 0.5 * rupture, 0, 0]], R, RHO,
                         velocities=[[0, 0, 0], [0.2, 0, 0]])
    dem = DEM(p, [MAT], gravity=(0, 0, 0), models=Models(capillary=True), interactions=it,
              dt=1e-6)
    seps, forces = [], []
    for _ in range(20000):
        dem.step()
        seps.append(np.linalg.norm(p.x[1] - p.x[0]) - 2 * R)
        forces.append(dem.force[0, 0])
        if seps[-1] > 2 * rupture:
            break
    seps, forces = np.array(seps), np.array(forces)
    assert np.all(forces[seps < 0.99 * rupture] > 0)
    assert np.all(forces[seps > 1.01 * rupture] == 0)


def test_glowinski_repulsion_against_particle_and_wall():
    rho, eps = 2e-4, 1e-3
    it = Interactions(repulsion_range=rho, eps_particles=eps, eps_walls=eps)
    dem = _two(1e-4, Models(repulsion=True), it)
    d = 2 * R + 1e-4
    assert dem.force[0, 0] == pytest.approx(-d * (2 * R + rho - d) ** 2 / eps)
    p = Particles.create([[0, 0, R + 5e-5]], R, RHO)
    dem = DEM(p, [MAT], walls=Walls([Plane((0, 0, 0), (0, 0, 1))]), gravity=(0, 0, 0),
              models=Models(repulsion=True), interactions=it)
    h = R + 5e-5
    assert dem.force[0, 2] == pytest.approx(2 * h * (2 * R + rho - 2 * h) ** 2 / eps)


@pytest.mark.parametrize("engine", ENGINES)
def test_packed_column_at_rest_carries_its_weight(engine):
    lo, hi = (0, 0, 0), (0.01, 0.01, 0.04)
    x = random_in_box(120, R, lo, hi, seed=5)
    p = Particles.create(x, R, RHO)
    mat = Material(1e6, 0.3, restitution=0.1, friction=0.5)
    dem = make(engine, p, [mat], walls=box_walls(lo, hi), dt=5e-6)
    speed = np.linalg.norm(p.v, axis=1)
    for _ in range(100):
        dem.run(1000)
        speed = np.linalg.norm(p.v, axis=1)
        if np.mean(speed) < 1e-5:
            break
    weight = np.sum(p.mass) * 9.81
    bottom = dem.walls.names.index("zmin")
    # still; without rolling resistance a sphere may roll on along the floor for ever
    # (measured: one at 1.4 mm/s on LAMMPS, 0.5 mm/s on the built-in engine), which
    # changes no load
    movers = speed > 1e-4
    assert np.mean(speed) < 1e-4 and np.count_nonzero(movers) <= 2
    assert np.all(np.abs(p.v[movers, 2]) < 1e-4)  # rolling on the floor, not bouncing:
    assert np.all(p.x[movers, 2] < 1.01 * R)  # v = w x (R n) at the contact
    roll = p.v[movers, :2] - R * np.column_stack([p.omega[movers, 1], -p.omega[movers, 0]])
    assert np.all(np.linalg.norm(roll, axis=1) < 0.01 * speed[movers])
    # the side walls carry part of the weight through friction (Janssen); with the
    # friction, the vertical force on all walls together balances the weight
    assert np.sum(dem.wall_force[:, 2]) == pytest.approx(-weight, rel=1e-3)
    assert -dem.wall_force[bottom, 2] > 0.5 * weight


@pytest.mark.parametrize("engine", ENGINES)
def test_each_of_two_facing_walls_carries_the_push_on_its_side(engine):
    """Three spheres held against xmin, xmax and zmax (LAMMPS runs each axis' two planes
    as one fix and splits its load by the side of the contact)."""
    lo, hi = (0, 0, 0), (0.01, 0.01, 0.01)
    p = Particles.create([[1.2 * R, 5 * R, 3 * R], [8.8 * R, 5 * R, 7 * R],
                          [5 * R, 5 * R, 8.8 * R]], R, RHO)
    push = np.array([[-2e-3, 0, 0], [1e-3, 0, 0], [0, 0, 0.5e-3]])
    dem = make(engine, p, [MAT], walls=box_walls(lo, hi), gravity=(0, 0, 0), dt=1e-6)
    for _ in range(200):
        dem.advance(1e-4, external_force=push)
    assert np.abs(p.v).max() < 1e-4  # at rest against the walls
    expected = np.zeros((6, 3))
    for wall, force in (("xmin", push[0]), ("xmax", push[1]), ("zmax", push[2])):
        expected[dem.walls.names.index(wall)] = force
    np.testing.assert_allclose(dem.wall_force, expected, rtol=1e-6, atol=1e-12)


def test_advance_subcycles_to_the_fluid_time_with_the_force_held():
    p = Particles.create([[0, 0, 0.5]], R, RHO)
    dem = DEM(p, [MAT], dt=1e-5, free_flight=False)
    weight = p.mass[0] * 9.81
    n = dem.advance(1e-4, external_force=np.array([[0, 0, weight]]))
    assert n == 10 and dem.time == pytest.approx(1e-4)
    assert np.allclose(p.v, 0.0, atol=1e-15)  # the force balances gravity
    n = dem.advance(2.5e-5)
    assert n == 3 and dem.dt == 1e-5
    assert p.v[0, 2] == pytest.approx(-9.81 * 2.5e-5, rel=1e-12)


def test_disks_in_2d_stay_in_plane_and_spin_about_z():
    p = Particles.create([[0, R * 1.001]], R, RHO, velocities=[[1.0, -0.5]], dim=2)
    dem = DEM(p, [MAT], walls=Walls([Plane((0, 0), (0, 1))]), gravity=(0, -9.81), dt=1e-7)
    dem.run(5000)
    assert np.all(p.x[:, 2] == 0) and np.all(p.omega[:, :2] == 0)
    assert p.omega[0, 2] < 0  # rolling to +x on a floor spins clockwise
    assert p.mass[0] == pytest.approx(RHO * math.pi * R**2)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("centre", [(0, 0, 0), (0.01, -0.02, 0)])
def test_cylinder_wall_keeps_particles_inside(engine, centre):
    c = np.asarray(centre, float)
    p = Particles.create([c + [0.004 * 0.999 - R, 0, 0]], R, RHO, velocities=[[0.5, 0, 0]])
    dem = make(engine, p, [MAT], walls=Walls(cylinders=[Cylinder(c, (0, 0, 1), 0.004)]),
               gravity=(0, 0, 0), dt=1e-7)
    dem.run(20000)
    assert p.v[0, 0] < 0 and np.hypot(*(p.x[0, :2] - c[:2])) < 0.004
    assert p.v[0, 0] == pytest.approx(-0.5 * MAT.restitution, rel=0.02)  # e of the wall


@pytest.mark.parametrize("make, match", [
    (lambda: Particles.create([[0, 0, 0]], -1.0, RHO), "radius must be positive"),
    (lambda: Particles.create([[0, 0, 0]], R, 0.0), "density must be positive"),
    (lambda: DEM(Particles.create([[0, 0, 0.01]], R, RHO), [Material(-1, 0.3)]),
     "young must be positive"),
    (lambda: DEM(Particles.create([[0, 0, 0.01]], R, RHO), [Material(1e7, 0.3, 1.5)]),
     r"restitution must be in \(0, 1\]"),
    (lambda: DEM(Particles.create([[0, 0, 0.01]], R, RHO), [Material(1e7, 0.3, 0.0)]),
     r"restitution must be in \(0, 1\]"),
    (lambda: DEM(Particles.create([[0, 0, -0.01]], R, RHO), [MAT],
                 walls=Walls([Plane((0, 0, 0), (0, 0, 1))])), "outside wall"),
    (lambda: DEM(Particles.create([[0, 0, 0], [R, 0, 0]], R, RHO), [MAT]),
     "particles 0 and 1 overlap"),
    (lambda: DEM(Particles.create([[0, 0, 0]], R, RHO, material=3), [MAT]),
     "material id 3 is unknown"),
    (lambda: DEM(Particles.create([[0, 0, 0]], R, RHO), [MAT], dt=1.0), "exceeds the Rayleigh"),
])
def test_bad_input_is_refused(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_bad_input_changes_nothing():
    p = Particles.create([[0, 0, 0], [R, 0, 0]], R, RHO)
    before = p.x.copy()
    with pytest.raises(InputError):
        DEM(p, [MAT])
    assert np.array_equal(p.x, before)
    dem = DEM(p, [MAT], overlap_tolerance=1.01)  # asked for: accepted
    assert dem.contacts == 1


def test_moving_plane_pushes_a_resting_sphere():
    """A floor rising at 0.05 m/s lifts a sphere resting on it (LIGGGHTS' moving walls)."""
    p = Particles.create([[0, 0, R]], R, RHO)
    floor = Plane((0, 0, 0), (0, 0, 1), velocity=(0, 0, 0.05))
    dem = DEM(p, [Material(1e7, 0.3, restitution=0.3, friction=0.0)], walls=Walls([floor]),
              dt=1e-6)
    dem.run(20000)
    assert dem.walls.plane_array[0, 2] == pytest.approx(0.05 * dem.time)
    assert p.x[0, 2] > R + 0.5 * 0.05 * dem.time  # carried up
    assert p.x[0, 2] - dem.walls.plane_array[0, 2] < 1.01 * R  # still touching


def test_free_flight_takes_one_step_far_from_walls_and_sub_cycles_near_them():
    """A sphere falling onto the floor: free flight (one step per fluid step while out of
    reach) gives the sub-cycled trajectory to rounding, before and after the bounce."""
    def run(free_flight):
        p = Particles.create([[0.0, 0.0, 0.05]], 0.005, 2500.0)
        dem = DEM(p, [Material(1e7, 0.3, restitution=0.8, friction=0.3)],
                  walls=box_walls((-0.05, -0.05, 0.0), (0.05, 0.05, 0.2)),
                  free_flight=free_flight)
        heights = []
        for _ in range(200):  # 0.2 s: falls 4.5 cm, bounces
            dem.advance(1e-3, np.array([[0.0, 0.0, 1e-4]]))
            heights.append(p.x[0, 2])
        return np.array(heights), dem

    free, dem_free = run(True)
    sub, dem_sub = run(False)
    assert dem_free.free_flight_steps > 100
    assert dem_sub.free_flight_steps == 0
    assert dem_free.stats.steps < dem_sub.stats.steps / 5
    assert free.min() < 0.0051  # it reached the floor
    before = free > 0.0075
    np.testing.assert_allclose(free[before], sub[before], rtol=1e-12)
    np.testing.assert_allclose(free, sub, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("threads", [1, pytest.param(2, marks=pytest.mark.skipif(
    max_threads() < 2, reason="numba may use one thread only here"))])
def test_the_wall_loop_skips_particles_out_of_reach_without_changing_a_bit(monkeypatch,
                                                                           threads):
    """Particles farther than the list's reach from every plane and cylinder at a build
    cannot touch one before the next: skipping them gives the trajectory of the loop over
    all particles, bit for bit (a bed falling into a cylinder onto a floor, bouncing)."""

    def run() -> DEM:
        x = random_in_box(600, 1.5e-3, (-0.012, -0.012, 0.0), (0.012, 0.012, 0.08), seed=5)
        x = x[np.hypot(x[:, 0], x[:, 1]) < 0.0115]
        v = np.random.default_rng(6).normal(0.0, 0.3, x.shape)
        walls = Walls([Plane((0, 0, 0), (0, 0, 1))], [Cylinder((0, 0, 0), (0, 0, 1), 0.013)])
        dem = DEM(Particles.create(x, 1.5e-3, 2500.0, velocities=v),
                  [Material(5e6, 0.3, 0.5, 0.5)], walls=walls, dt=2e-5, skin=3e-4,
                  threads=threads, sort_interval=0)
        skipped = []
        for _ in range(30):
            dem.run(100)
            skipped.append(np.count_nonzero(~dem._near_wall))
        dem.skipped = min(skipped)
        return dem

    fast = run()
    monkeypatch.setattr(DEM, "_near_walls", lambda self, x: np.ones(len(x), bool))
    every = run()
    assert fast.skipped > 100 and every.skipped == 0  # many skipped at every sample
    assert np.count_nonzero(np.linalg.norm(fast.wall_force, axis=1)) == 2  # both walls hit
    for name in ("x", "v", "omega"):
        np.testing.assert_array_equal(getattr(fast.particles, name),
                                      getattr(every.particles, name))
    np.testing.assert_array_equal(fast.wall_force, every.wall_force)
    np.testing.assert_array_equal(fast.wall_history, every.wall_history)
    assert fast.contacts == every.contacts and fast.stats.builds == every.stats.builds
