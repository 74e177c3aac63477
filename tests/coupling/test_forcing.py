# SPDX-License-Identifier: MIT
"""Penalty forcing against the exact Stokes drag and torque; the coupled step with the DEM."""

import time

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling import CoupledStep, DirectForcing, PenaltyForcing
from fdcoupling.coupling.base import HELD_VELOCITY
from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.errors import InputError, SimulationError
from fdcoupling.fluid import NoSlip, ProjectionSolver, SolverOptions
from fdcoupling.verify.stokes_drag import exact_2d, stokes_drag_2d_run


@pytest.mark.mpi
def test_translating_cylinder_drag_matches_exact_stokes():
    fx, tz, _, _ = stokes_drag_2d_run(MPI.COMM_WORLD, 8, u=1e-2, t_max=4.0)
    assert fx == pytest.approx(exact_2d(1e-2, 0.0)[0], rel=0.02)
    assert abs(tz) < 1e-3 * abs(fx)  # no torque on a translating cylinder


def test_rotating_cylinder_torque_matches_couette():
    fx, tz, _, _ = stokes_drag_2d_run(MPI.COMM_WORLD, 8, omega=1e-2, t_max=4.0)
    assert tz == pytest.approx(exact_2d(0.0, 1e-2)[1], rel=0.02)


def test_without_retraction_the_body_is_too_large():
    """The documented reason for the retraction: without it the drag is ~6 % high."""
    fx, _, _, _ = stokes_drag_2d_run(MPI.COMM_WORLD, 8, u=1e-2, t_max=4.0,
                                     forcing_options={"retraction": 0.0})
    assert fx / exact_2d(1e-2, 0.0)[0] - 1 > 0.03


def _settling(comm, d_over_h=5.0, t_end=0.3, x0=None, rtol=None, viscosity=0.05, dt=0.01,
              density=1.5, each_step=None, **coupling):
    d, width, height = 1.0, 4.0, 6.0
    h = d / d_over_h
    x0 = np.array([[width / 2, height - 2]]) if x0 is None else x0
    domain = meshing.box(comm, (0.0, 0.0), (width, height), h=4 * h, refinements=[
        meshing.Refinement(tuple(x0[0]), 1.2 * d, h, 0.5)])
    forcing = PenaltyForcing(domain.mesh)
    options = SolverOptions.default(2)
    if rtol is not None:  # converge the solves far enough for rank-count comparisons
        for opts in options:
            opts.update(ksp_rtol=rtol, ksp_atol=1e-20)
    solver = ProjectionSolver(domain, [NoSlip(n) for n in ("left", "right", "bottom", "top")],
                              density=1.0, viscosity=viscosity, dt=dt,
                              extra_terms=forcing.terms, options=options)
    p = Particles.create(x0, d / 2, density, dim=2)
    dem = DEM(p, [Material(1e5, 0.3)], walls=box_walls((0, 0), (width, height)),
              gravity=(0.0, -10.0), fluid_density=1.0)
    sim = CoupledStep(solver, dem, forcing, **coupling)
    vy = []
    while solver.t < t_end - 1e-12:
        sim.step()
        vy.append(p.v[0, 1])
        if each_step is not None:
            each_step(sim)
    return sim, np.array(vy)


@pytest.mark.mpi
def test_settling_disk_accelerates_then_is_held_back_by_the_fluid():
    start = time.perf_counter()
    sim, vy = _settling(MPI.COMM_WORLD)
    wall = time.perf_counter() - start
    g_reduced = 10.0 * (1.5 - 1.0) / 1.5  # free fall with buoyancy, no drag
    # falls ever faster (sampled every 5 steps: the explicit coupling adds a small
    # sawtooth of a few steps' period at this density ratio)
    assert np.all(np.diff(vy[4::5]) < 0)
    # the fluid (added mass and drag) holds it well below buoyant free fall
    assert -vy[-1] < 0.8 * g_reduced * 0.3
    # on the axis: no drift beyond what the unstructured (asymmetric) mesh causes
    assert np.abs(sim.dem.particles.x[0, 0] - 2.0) < 1e-3
    # without contacts the DEM gave the velocity the held forces alone give: the implicit
    # drag's correction for what contacts took (test_a_disk_resting_...) stays zero
    p = sim.dem.particles
    np.testing.assert_allclose(p[HELD_VELOCITY], p.v, rtol=0, atol=1e-12 * np.abs(vy).max())
    # every part of the step timed once: positive, and together within the run's wall time
    times = sim.times
    assert times.steps == 30 and min(times.dem, times.fluid, times.forcing) > 0
    assert times.dem + times.fluid + times.forcing < wall


SCRIPT = """
import sys, numpy as np
from mpi4py import MPI
sys.path.insert(0, {tests!r})
from coupling.test_forcing import _settling
sim, vy = _settling(MPI.COMM_WORLD, t_end=0.1, x0=np.array([[2.1, 4.0]]), rtol=1e-13)
if MPI.COMM_WORLD.rank == 0:
    np.save({out!r}, np.column_stack([vy, np.full_like(vy, sim.dem.particles.x[0, 0])]))
"""


def _track(ranks: int, folder) -> np.ndarray:
    """The settling disk's track from a fresh process on ``ranks`` ranks."""
    import subprocess
    import sys
    from pathlib import Path

    out = folder / f"track{ranks}.npy"
    code = SCRIPT.format(tests=str(Path(__file__).parent.parent), out=str(out))
    launch = [str(Path(sys.executable).with_name("mpiexec")), "-n", str(ranks)] if ranks > 1 else []
    run = subprocess.run([*launch, sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    return np.load(out)


@pytest.fixture(scope="module")
def serial_track(tmp_path_factory):
    """One serial run, shared by the comparisons below."""
    return _track(1, tmp_path_factory.mktemp("serial"))


@pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="launches its own mpiexec")
@pytest.mark.parametrize("ranks", [1, 2])
def test_trajectory_is_the_same_on_1_and_2_ranks(ranks, serial_track, tmp_path):
    track = _track(ranks, tmp_path)
    if ranks == 1:  # a run repeats itself bit for bit (restarts rely on it)
        np.testing.assert_array_equal(serial_track, track)
    else:  # forces are sums over ranks, whose order (and the solvers' partitions) differ
        assert np.allclose(serial_track, track, rtol=1e-6, atol=1e-9)


def test_disk_next_to_a_wall_settles_without_oscillating():
    """Released 0.02 d from the left wall (Ga = 1, dt = tau / 2): the start-up oscillation
    dies out (with the penalty in the wall's cells it blew up in three steps; with the
    momentum of the inner fluid taken as a difference across steps on changing points, it
    grew with the explicit update)."""
    x0 = np.array([[0.52, 4.0]])
    sim, vy = _settling(MPI.COMM_WORLD, d_over_h=6.0, t_end=0.5, x0=x0, viscosity=2.24,
                        dt=0.0186)
    assert np.all(np.isfinite(vy)) and vy[-1] < 0
    assert np.ptp(vy[-10:]) < 0.4 * np.ptp(vy[5:15])
    # no forcing in the cells that touch the wall, though the disk overlaps some of them
    forcing = sim.forcing
    wall_cells = sim.solver.prescribed_velocity_cells()
    chi = forcing.chi.x.array[forcing._dofs]
    assert chi[wall_cells].max() == 0.0
    particles = sim.dem.particles
    inside = np.linalg.norm(forcing.midpoints - particles.x[0, :2], axis=1) < particles.radius[0]
    assert (wall_cells & inside).any()


def test_a_disk_resting_on_the_bottom_presses_with_its_submerged_weight():
    """A disk put on the bottom of liquid at rest: the bottom and the liquid together carry
    its submerged weight. The implicit drag (dt D / m = 0.39 here, with its R / gap growth
    at the wall) acts on the velocity change the disk had, none once it is held: without
    that the load is the weight over 1 + dt D / m."""
    sim, _ = _settling(MPI.COMM_WORLD, d_over_h=6.0, t_end=0.6, x0=np.array([[2.0, 0.4995]]),
                       viscosity=0.5)
    p = sim.dem.particles
    weight = (p.density[0] - 1.0) * np.pi * p.radius[0] ** 2 * 10.0
    assert np.abs(p.v[0]).max() < 1e-3  # at rest
    load = -sim.dem.wall_force[:, 1].sum() + sim.hydro_force[0, 1]
    assert np.isclose(load, weight, rtol=0.005)


def test_a_released_disk_gets_no_momentum_the_liquid_did_not_lose():
    """The momentum of disk and liquid in a closed box, (rho_p - rho_f) V v + integral of
    rho_f u, against the impulse of the submerged weight and the walls' load (the liquid's
    reaction on all walls at once), at density ratio 1.01 with virtual mass 16: the
    stabilisation's impulses sum to its last step's, m_v a dt, which vanishes as the disk
    nears its terminal velocity (0.42 steps of its weight at 1 s). With the virtual mass left
    out of the first step the disk kept m_v times that step's acceleration: 14 steps."""
    from fdcoupling._dolfinx import dolfinx, ufl

    density, dt = 1.01, 0.01
    budget = {"impulse": 0.0, "error": []}

    def account(sim):
        solver, p = sim.solver, sim.dem.particles
        if "form" not in budget:
            budget["form"] = dolfinx.fem.form(solver.density * solver.u[1]
                                              * ufl.dx(domain=solver.mesh))
        weight = float(sim.dem.m_eff[0] * sim.dem.gravity[1])
        load = -solver.boundary_force(("left", "right", "bottom", "top"))[1]
        budget["impulse"] += (load + weight) * dt
        liquid = solver.mesh.comm.allreduce(dolfinx.fem.assemble_scalar(budget["form"]))
        buoyant = (density - 1.0) * np.pi / 4 * p.v[0, 1]
        budget["error"].append((buoyant + liquid - budget["impulse"]) / (-weight * dt))

    _settling(MPI.COMM_WORLD, t_end=1.0, viscosity=0.5, density=density, virtual_mass=16.0,
              each_step=account)
    assert abs(budget["error"][-1]) < 1.0  # steps of the submerged weight's impulse


def _light_disk(comm, **coupling):
    """A disk of density ratio 0.5 rising from rest for 0.2 s: its added mass (about one
    displaced liquid mass, twice its own) outweighs it. Each step: the velocity change
    against the load the fluid gave at the step's end, relative to that load and the
    submerged weight, and the spin's change against the torque, relative to the torque and
    that scale times the radius (the strong coupling's residual)."""
    mismatch, last = [], [np.zeros(3), np.zeros(3)]

    def compare(sim):
        p, dt = sim.dem.particles, sim.solver.dt
        weight = sim.dem.m_eff[0] * sim.dem.gravity
        moved = p.mass[0] * (p.v[0] - last[0]) / dt  # no contacts: m dU/dt = load + W
        turned = p.inertia[0] * (p.omega[0] - last[1]) / dt
        scale = np.linalg.norm(sim.hydro_force[0]) + np.linalg.norm(weight)
        mismatch.append(max(
            np.linalg.norm(moved - sim.hydro_force[0] - weight) / scale,
            np.linalg.norm(turned - sim.hydro_torque[0])
            / (np.linalg.norm(sim.hydro_torque[0]) + p.radius[0] * scale)))
        last[:] = p.v[0].copy(), p.omega[0].copy()

    sim, vy = _settling(comm, t_end=0.2, density=0.5, each_step=compare, **coupling)
    return sim, vy, np.array(mismatch)


@pytest.mark.mpi
def test_a_strongly_coupled_step_moves_the_particle_with_the_load_at_its_end():
    """Strong coupling (coupling_iterations > 1) takes each step again until the particle
    moved with the load the fluid gives at the step's end, m (U^{n+1} - U^n) / dt =
    F^{n+1} + W to the tolerance, whatever the virtual mass: with none the partitioned step
    blows up here, and with the default (4 at this density ratio) it moves the disk with
    loads up to a sixth off the fluid's after the first step."""
    comm = MPI.COMM_WORLD
    strong, vy, mismatch = _light_disk(comm, coupling_iterations=20)
    assert strong.unconverged_steps == 0 and strong.times.steps == 20
    assert np.all(mismatch <= strong.coupling_tolerance * (1 + 1e-9))
    assert 2 * 20 <= strong.passes <= 10 * 20  # the first pass alone does not converge
    # the same fixed point without the stabilisation: the virtual mass only shapes the path
    bare, vy_bare, mismatch_bare = _light_disk(comm, coupling_iterations=20, virtual_mass=0.0)
    assert np.all(mismatch_bare <= bare.coupling_tolerance * (1 + 1e-9))
    np.testing.assert_allclose(vy_bare, vy, rtol=0, atol=2e-3 * np.abs(vy).max())
    assert np.all(np.diff(vy) > 0)  # rises ever faster in the first 0.2 s
    # the partitioned step: its load lags (stabilised), or it blows up (bare); the lag it
    # records from the loads is the mismatch measured here from the velocities
    partitioned, vy_partitioned, mismatch_partitioned = _light_disk(comm)
    assert mismatch_partitioned[1:].max() > 50 * strong.coupling_tolerance
    np.testing.assert_allclose(partitioned.lags, mismatch_partitioned, rtol=1e-6, atol=1e-12)
    assert len(strong.lags) == 20 and np.median(strong.lags) > 10 * strong.coupling_tolerance
    with pytest.raises((InputError, SimulationError)):
        _light_disk(comm, virtual_mass=0.0)
    # two passes are too few here: the steps that stop unconverged are counted, with the
    # largest residual they stopped with (the particle moved with the last pass's load)
    short, _, mismatch_short = _light_disk(comm, coupling_iterations=2)
    assert short.passes == 2 * 20
    assert short.unconverged_steps == np.count_nonzero(
        mismatch_short > short.coupling_tolerance) > 0
    assert short.unconverged_residual >= mismatch_short.max() * (1 - 1e-9)


def test_strong_coupling_s_bad_settings_are_refused():
    with pytest.raises(InputError, match="coupling_iterations must be a whole number >= 1"):
        _settling(MPI.COMM_WORLD, t_end=0.01, coupling_iterations=0)
    with pytest.raises(InputError, match="coupling_tolerance must be a positive number"):
        _settling(MPI.COMM_WORLD, t_end=0.01, coupling_iterations=3, coupling_tolerance=0.0)


def test_particle_leaving_the_refined_region_is_stopped():
    """A disk pushed out of its refinement (4 cells per d) into cells of 1.25 per d."""
    with pytest.raises(SimulationError, match=r"cells per diameter.*refine the mesh along"):
        _settling(MPI.COMM_WORLD, d_over_h=5.0, t_end=3.0, x0=np.array([[2.0, 4.6]]))


def test_under_resolved_particle_is_refused():
    comm = MPI.COMM_WORLD
    domain = meshing.box(comm, (0.0, 0.0), (4.0, 4.0), (8, 8))
    forcing = PenaltyForcing(domain.mesh)
    with pytest.raises(InputError, match=r"cells per diameter.*needs at least 4"):
        forcing.check_resolution(np.array([[2.0, 2.0, 0.0]]), np.array([0.5]))


@pytest.mark.parametrize("kind", ["penalty", "direct"])
def test_a_particle_outside_the_refined_zone_is_refused_where_it_is(kind):
    """The check is per particle, against the cells under it (as a scene's): a zone of
    d/8 cells elsewhere in the mesh does not make a disk in d/2.5 cells resolved."""
    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (4.0, 4.0), h=0.4, refinements=[
        meshing.Refinement((1.0, 1.0), 0.6, 0.125, 0.3)])
    if kind == "penalty":
        forcing = PenaltyForcing(domain.mesh)
    else:
        solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names],
                                  density=1.0, viscosity=0.1, dt=0.01)
        forcing = DirectForcing(solver)
    radius = np.array([0.5, 0.5])
    forcing.check_resolution(np.array([[1.0, 1.0, 0.0]]), radius[:1])  # in the zone
    with pytest.raises(InputError, match=r"particle 1 .* where it is placed"):
        forcing.check_resolution(np.array([[1.0, 1.0, 0.0], [3.0, 3.0, 0.0]]), radius)


def test_neutrally_buoyant_disk_stays_at_rest():
    comm = MPI.COMM_WORLD
    domain = meshing.box(comm, (0.0, 0.0), (4.0, 4.0), h=0.4, refinements=[
        meshing.Refinement((2.0, 2.0), 0.8, 0.1, 0.5)])
    forcing = PenaltyForcing(domain.mesh)
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=1.0,
                              viscosity=0.05, dt=0.01, extra_terms=forcing.terms)
    p = Particles.create([[2.0, 2.0]], 0.5, 1.0, dim=2)
    dem = DEM(p, [Material(1e5, 0.3)], walls=box_walls((0, 0), (4, 4)), gravity=(0.0, -10.0),
              fluid_density=1.0)
    sim = CoupledStep(solver, dem, forcing)
    for _ in range(30):
        sim.step()
    assert np.abs(p.v).max() < 1e-10 and np.abs(p.x[0, :2] - 2.0).max() < 1e-12


@pytest.mark.mpi
def test_local_cell_size_is_the_smallest_cell_in_each_ball():
    """Against a brute-force search over every cell midpoint on a locally refined mesh;
    a ball holding no midpoint takes the size of the cell nearest to its centre."""
    import dolfinx

    from fdcoupling.coupling.resolved.locate import local_cell_size

    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=0.1,
                         refinements=[meshing.Refinement((0.3, 0.5), 0.1, 0.02, 0.1)])
    mesh = domain.mesh
    centres = np.array([[0.3, 0.5, 0.0], [0.8, 0.5, 0.0], [0.55, 0.5, 0.0], [0.8, 0.8, 0.0]])
    radius = np.array([0.05, 0.1, 0.2, 1e-6])
    size = local_cell_size(mesh, centres, radius)
    cells = np.arange(mesh.topology.index_map(2).size_local, dtype=np.int32)
    mid = np.vstack(MPI.COMM_WORLD.allgather(
        dolfinx.mesh.compute_midpoints(mesh, 2, cells)[:, :2]))
    h = np.concatenate(MPI.COMM_WORLD.allgather(mesh.h(2, cells)))
    dist = np.linalg.norm(mid[None, :, :] - centres[None, :, :2].transpose(1, 0, 2), axis=2)
    for k in range(3):
        assert size[k] == pytest.approx(h[dist[k] < radius[k]].min())
    assert size[3] == pytest.approx(h[np.argmin(dist[3])])
    assert size[0] < 0.5 * size[1]  # the refined ball is seen


@pytest.mark.mpi
@pytest.mark.parametrize("indicator", ["sharp", "smoothed"])
def test_many_particles_force_as_the_sum_of_each_alone(indicator):
    """Particles given in an order the mesh's cells are not in (the k-d tree returns each
    ball's cells unsorted): the indicator fields and each particle's force and torque are
    those of the particle forced alone (a first vectorised version added the rows to the
    wrong cells whenever the cells came unsorted)."""
    from fdcoupling.coupling.base import RigidBodies

    comm = MPI.COMM_WORLD
    domain = meshing.box(comm, (0.0, 0.0), (4.0, 4.0), h=0.1)
    forcing = PenaltyForcing(domain.mesh, indicator=indicator)
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=1.0,
                              viscosity=0.05, dt=0.01, extra_terms=forcing.terms)
    forcing.attach(solver)
    solver.u_star.interpolate(lambda x: np.vstack([np.sin(x[1]), x[0] * x[1]]))
    x = np.array([[3.0, 3.1, 0.0], [0.9, 1.0, 0.0], [2.9, 0.8, 0.0], [1.1, 3.0, 0.0]])
    v = np.array([[1.0, -2.0, 0.0], [0.5, 0.3, 0.0], [-1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    omega = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.5], [0.0, 0.0, 0.0]])
    radius = np.array([0.45, 0.5, 0.4, 0.5])

    def forced(index):
        forcing.update(RigidBodies(x[index], v[index], omega[index], radius[index]))
        forcing.measure(solver)
        force, torque, _, _ = forcing.reduce()
        return forcing.chi.x.array.copy(), forcing.chi_u.x.array.copy(), force, torque

    chi, chi_u, force, torque = forced(np.arange(len(radius)))
    alone = [forced(np.array([k])) for k in range(len(radius))]
    scale = forcing.kappa
    assert chi.max() > 0.5 * scale  # the particles are there
    np.testing.assert_allclose(chi, sum(a[0] for a in alone), atol=1e-12 * scale)
    np.testing.assert_allclose(chi_u, sum(a[1] for a in alone), atol=1e-11 * scale)
    np.testing.assert_allclose(force, np.vstack([a[2] for a in alone]), rtol=1e-10,
                               atol=1e-12 * np.abs(force).max())
    np.testing.assert_allclose(torque, np.vstack([a[3] for a in alone]), rtol=1e-10,
                               atol=1e-12 * np.abs(torque).max())
