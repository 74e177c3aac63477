# SPDX-License-Identifier: MIT
import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.errors import InputError, SimulationError
from fdcoupling.fluid import NoSlip, Outflow, Probe, ProjectionSolver, SolverOptions, Velocity

H, L, U_MAX, MU = 1.0, 3.0, 1.0, 0.1


def _poiseuille(x, t=0.0):
    return np.vstack([4 * U_MAX * x[1] * (H - x[1]) / H**2, np.zeros_like(x[0])])


def _channel(elements="P2/P1", dt=0.1):
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (L, H), (12, 4))
    bcs = [Velocity("left", _poiseuille, time_dependent=False), NoSlip("bottom"), NoSlip("top"),
           Outflow("right")]
    return ProjectionSolver(domain, bcs, density=1.0, viscosity=MU, dt=dt, elements=elements)


@pytest.mark.mpi
def test_poiseuille_is_exact_for_taylor_hood():
    """P2/P1 holds the parabolic profile and the linear pressure exactly."""
    solver = _channel()
    solver.set_initial(u0=_poiseuille, p0=lambda x: 8 * MU * U_MAX / H**2 * (L - x[0]))
    for _ in range(20):
        solver.step()
    x = np.linspace(0.05, L - 0.05, 7)
    pts = np.column_stack([x, 0.3 + 0 * x])
    u = Probe(solver.mesh, pts)(solver.u)
    assert np.allclose(u[:, 0], 4 * U_MAX * 0.3 * 0.7, atol=1e-7)
    assert np.allclose(u[:, 1], 0.0, atol=1e-7)
    # the pressure drop balances the shear on both walls: dp/dx = -8 mu U / H^2
    p = Probe(solver.mesh, np.array([[0.5, 0.5], [2.5, 0.5]]))(solver.p)[:, 0]
    assert np.isclose(p[0] - p[1], 8 * MU * U_MAX / H**2 * 2.0, rtol=1e-6)


@pytest.mark.mpi
@pytest.mark.parametrize("elements", ["P2/P1", "P1/P1"])
def test_couette_wall_force_is_the_exact_shear(elements):
    """Plane Couette flow: the reaction force on the resting wall is mu U L / H along x."""
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (L, H), (6, 3))

    def couette(x, t=0.0):
        return np.vstack([U_MAX * x[1] / H, np.zeros_like(x[0])])

    bcs = [NoSlip("bottom"), Velocity("top", couette, False), Velocity("left", couette, False),
           Velocity("right", couette, False)]
    solver = ProjectionSolver(domain, bcs, density=1.0, viscosity=MU, dt=0.1, elements=elements)
    solver.set_initial(u0=couette)
    for _ in range(3):
        solver.step()
    assert np.allclose(solver.boundary_force("bottom"), [MU * U_MAX * L / H, 0.0], atol=1e-8)
    assert np.allclose(solver.boundary_force("top"), [-MU * U_MAX * L / H, 0.0], atol=1e-8)


@pytest.mark.mpi
def test_the_walls_together_carry_the_body_force_once():
    """Liquid at rest under a uniform body force in a closed box: the walls' reaction is the
    body force's integral, with the corners counted once; the sum of the four walls'
    forces counts each corner twice."""
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (L, H), (6, 3))
    f = np.array([0.3, -2.0])
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=1.0,
                              viscosity=MU, dt=0.1, body_force=f)
    for _ in range(40):  # the pressure settles from zero to f . x (speeds below 1e-4)
        solver.step()
    together = solver.boundary_force(domain.boundary_names)
    assert np.allclose(together, f * L * H, rtol=1e-4)
    apart = sum(solver.boundary_force(name) for name in domain.boundary_names)
    assert np.all(np.abs(apart / (f * L * H) - 1) > 0.02)  # 1.11 and 1.06


@pytest.mark.mpi
def test_the_walls_reaction_closes_the_momentum_balance_of_every_step():
    """A body force switched on in a closed box: while the pressure builds up, the liquid
    moves, and at every step the walls' reaction is the body force less the rate of the
    liquid's momentum (BDF1, then BDF2); the residual of the end-of-step velocity alone
    was 0.76 of the body force at the first step, where the balance says 0.89."""
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (L, H), (6, 3))
    f, dt = np.array([0.3, -2.0]), 0.1
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=1.0,
                              viscosity=MU, dt=dt, body_force=f)
    forms = [dolfinx.fem.form(solver.u[k] * ufl.dx) for k in range(2)]
    momentum = [np.zeros(2)]
    for step in range(6):
        solver.step()
        momentum.append(np.array([MPI.COMM_WORLD.allreduce(dolfinx.fem.assemble_scalar(form))
                                  for form in forms]))
        rate = (momentum[-1] - momentum[-2] if step == 0
                else 1.5 * momentum[-1] - 2 * momentum[-2] + 0.5 * momentum[-3]) / dt
        expected = f * L * H - rate
        assert np.allclose(solver.boundary_force(domain.boundary_names), expected, rtol=1e-4)
        if step == 0:
            assert np.all(np.abs(expected / (f * L * H) - 1) > 0.05)  # a real transient


@pytest.mark.mpi
def test_the_boundary_force_needs_only_the_cells_next_to_the_boundary():
    """The residual tested with the boundary's unit vectors, assembled over the cells that
    hold one of their degrees of freedom, equals its assembly over the whole mesh (on
    several ranks: a cell whose boundary degree of freedom another rank located too)."""
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (L, H), (9, 5))

    def lid(x, t=0.0):
        return np.vstack([np.sin(np.pi * x[0] / L) * x[1] / H, np.zeros_like(x[0])])

    bcs = [Velocity("top", lid, False), NoSlip("bottom"), NoSlip("left"), NoSlip("right")]
    solver = ProjectionSolver(domain, bcs, density=1.0, viscosity=MU, dt=0.1,
                              body_force=np.array([0.3, -2.0]))
    for _ in range(3):
        solver.step()
    for names in ("bottom", ("left", "top")):
        force = solver.boundary_force(names)
        key = names if isinstance(names, str) else frozenset(names)
        whole = np.array([-MPI.COMM_WORLD.allreduce(dolfinx.fem.assemble_scalar(
            dolfinx.fem.form(solver._residual(w)))) for _, w in solver._force_forms[key]])
        assert np.allclose(force, whole, rtol=1e-12, atol=1e-14)
        assert np.all(np.abs(whole) > 1e-3)


@pytest.mark.mpi
def test_flow_develops_from_rest_to_poiseuille():
    solver = _channel(elements="P1/P1", dt=0.05)
    for _ in range(200):
        solver.step()
    u = Probe(solver.mesh, np.array([[2.0, 0.5]]))(solver.u)
    assert np.isclose(u[0, 0], U_MAX, rtol=0.03)


def test_hook_runs_between_tentative_step_and_projection_and_nan_stops_the_run():
    solver = _channel()
    seen = []

    def poison(s):
        seen.append(s.step_count)
        if s.step_count == 2:
            s.u_star.x.array[:] = np.nan

    solver.pre_projection_hooks.append(poison)
    solver.step()
    solver.step()
    with pytest.raises(SimulationError, match=r"step 2, t = 0\.3"):
        for _ in range(3):
            solver.step()
    assert seen == [0, 1, 2]


@pytest.mark.mpi
def test_a_stalled_momentum_solve_is_done_by_lu():
    """A Krylov solve that runs out of iterations (here: allowed two) is redone by MUMPS'
    LU, counted, and gives the flow of the converged iterative solve."""
    reference = _channel()
    options = SolverOptions.default(2, parallel=MPI.COMM_WORLD.size > 1)
    options.momentum["ksp_max_it"] = 2
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (L, H), (12, 4))
    bcs = [Velocity("left", _poiseuille, time_dependent=False), NoSlip("bottom"),
           NoSlip("top"), Outflow("right")]
    stalled = ProjectionSolver(domain, bcs, density=1.0, viscosity=MU, dt=0.1, options=options,
                               petsc_options_prefix="fdc_stall_")
    for _ in range(3):
        reference.step()
        stalled.step()
    assert stalled.direct_solves == {"momentum": 3, "pressure": 0, "correction": 0}
    assert reference.direct_solves["momentum"] == 0
    scale = np.abs(reference.u.x.array).max()
    assert np.abs(stalled.u.x.array - reference.u.x.array).max() < 1e-6 * scale


@pytest.mark.parametrize("kwargs, match", [
    ({"viscosity": -1.0}, "viscosity must be a positive number"),
    ({"density": 0.0}, "density must be a positive number"),
    ({"dt": float("nan")}, "dt must be a positive number"),
    ({"elements": "P3/P0"}, "elements must be one of"),
])
def test_bad_parameters_are_refused(kwargs, match):
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), (2, 2))
    args = {"density": 1.0, "viscosity": 1.0, "dt": 0.1} | kwargs
    with pytest.raises(InputError, match=match):
        ProjectionSolver(domain, [NoSlip("left")], **args)


def test_boundary_condition_on_unknown_tag_is_refused():
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), (2, 2))
    with pytest.raises(InputError, match="no boundary tag named 'lid'"):
        ProjectionSolver(domain, [NoSlip("lid")], density=1.0, viscosity=1.0, dt=0.1)


@pytest.mark.mpi
def test_state_moves_to_a_refined_mesh_exactly_where_the_space_holds_it():
    """Poiseuille flow (quadratic velocity, linear pressure) lies in P2/P1 on any mesh: on a
    locally refined one (a remesh) take_state keeps it exactly, with t and the step count,
    and the flow goes on unchanged; from a solver whose linear algebra was freed first (as
    a remesh does), which refuses to step again."""
    solver = _channel()
    solver.set_initial(u0=_poiseuille, p0=lambda x: 8 * MU * U_MAX / H**2 * (L - x[0]))
    for _ in range(3):
        solver.step()
    solver.free_linear_algebra()
    assert solver.A.handle == solver.A_p.handle == solver.ksp_pressure.handle == 0
    with pytest.raises(RuntimeError, match="freed"):
        solver.step()
    fine = meshing.refine_locally(solver.domain, [meshing.Refinement((1.2, 0.4), 0.2, 0.03,
                                                                     0.2)])
    assert fine.mesh.topology.index_map(2).size_global > 4 * solver.mesh.topology.index_map(
        2).size_global
    bcs = [Velocity("left", _poiseuille, time_dependent=False), NoSlip("bottom"),
           NoSlip("top"), Outflow("right")]
    moved = ProjectionSolver(fine, bcs, density=1.0, viscosity=MU, dt=solver.dt)
    moved.take_state(solver)
    assert (moved.t, moved.step_count) == (solver.t, solver.step_count)
    pts = np.array([[0.3, 0.3], [1.2, 0.45], [1.25, 0.35], [2.6, 0.8]])
    for s in (solver, moved):
        u = Probe(s.mesh, pts)(s.u)
        assert np.allclose(u[:, 0], 4 * U_MAX * pts[:, 1] * (H - pts[:, 1]), atol=1e-7)
        assert np.allclose(u[:, 1], 0.0, atol=1e-7)
    for _ in range(3):
        moved.step()
    u = Probe(moved.mesh, pts)(moved.u)
    assert np.allclose(u[:, 0], 4 * U_MAX * pts[:, 1] * (H - pts[:, 1]), atol=1e-7)
    p = Probe(moved.mesh, np.array([[0.5, 0.5], [2.5, 0.5]]))(moved.p)[:, 0]
    assert np.isclose(p[0] - p[1], 8 * MU * U_MAX / H**2 * 2.0, rtol=1e-6)


@pytest.mark.mpi
def test_a_stalling_momentum_solve_raises_the_ilu_fill(monkeypatch):
    """A momentum solve past STALL_ITERATIONS takes the default ILU(0) to ILU(1) for the
    rest of the run (3D: ILU(0) is the default there); a checkpoint's state and a remesh's
    take_state carry it."""
    from fdcoupling.fluid import projection

    def levels(solver):
        """Per momentum solver: 1 where its ILU has fill (more entries than the matrix)."""
        filled = set()
        for ksp in solver._momentum.ksps:
            sub = ksp.getPC().getBJacobiSubKSP()[0]
            factor, (matrix, _) = sub.getPC().getFactorMatrix(), sub.getOperators()
            filled.add(int(factor.getInfo()["nz_used"] > matrix.getInfo()["nz_used"]))
        return filled

    def column():
        domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (1, 1, 2), n=(2, 2, 4))
        bcs = [Velocity("bottom", lambda x, t: np.vstack([0 * x[0], 0 * x[0], 1 + 0 * x[0]]),
                        time_dependent=False), Outflow("top")]
        return ProjectionSolver(domain, bcs + [NoSlip(n) for n in ("left", "right", "front",
                                                                    "back")],
                                density=1.0, viscosity=0.1, dt=0.1)

    monkeypatch.setattr(projection, "STALL_ITERATIONS", 10**9)
    calm = column()
    calm.step()
    calm.step()
    assert not calm._momentum_fill and levels(calm) == {0}
    monkeypatch.setattr(projection, "STALL_ITERATIONS", 0)
    stalled = column()
    stalled.step()
    assert stalled._momentum_fill
    stalled.step()  # the new preconditioners are set up in this solve
    assert levels(stalled) == {1}
    monkeypatch.setattr(projection, "STALL_ITERATIONS", 10**9)
    resumed = column()
    resumed.load_state_dict(stalled.state_dict())
    resumed.step()
    assert resumed._momentum_fill and levels(resumed) == {1}
    remeshed = column()  # a remesh's new solver takes the state of the old one
    remeshed.take_state(stalled)
    remeshed.step()
    assert remeshed._momentum_fill and levels(remeshed) == {1}


@pytest.mark.mpi
@pytest.mark.parametrize("averaged", [False, True])
def test_repeat_tentative_adds_the_increment_as_the_momentum_it_is(averaged):
    """A liquid at rest with (almost) no viscosity: the momentum matrix is its time term
    rho eps a0 / dt M alone, so solved again with the source rho eps a0 / dt du the
    tentative velocity moves by du exactly: BDF2's a0 (1.5 from the second step) and a
    fluid fraction varying in space are both in the source."""
    from fdcoupling._dolfinx import dolfinx
    from fdcoupling.fluid import VolumeAveraging

    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), (8, 8))
    averaging = None
    if averaged:
        eps = dolfinx.fem.Function(dolfinx.fem.functionspace(domain.mesh, ("Lagrange", 1)))
        eps.interpolate(lambda x: 0.55 + 0.4 * x[0] * x[1])
        averaging = VolumeAveraging(eps)
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=2.0,
                              viscosity=1e-12, dt=1e-2, volume_averaging=averaging)
    for _ in range(2):
        solver.step()
    assert solver.time_coefficient == 1.5
    before = solver.u_star.x.array.copy()
    assert np.abs(before).max() < 1e-12
    solver.tentative_increment.interpolate(lambda x: np.vstack(
        [np.sin(np.pi * x[0]) * np.sin(np.pi * x[1]), -2 * x[0] * (1 - x[0]) * x[1] * (1 - x[1])]))
    solver.repeat_tentative()
    change = solver.u_star.x.array - before
    assert np.abs(solver.tentative_increment.x.array).max() > 0.5
    np.testing.assert_allclose(change, solver.tentative_increment.x.array, atol=1e-6)


@pytest.mark.mpi
def test_a_rewound_step_is_taken_again_to_the_bit():
    """A strongly coupled step's passes: rewound to its snapshot, the solver takes the same
    steps again (same flow, t, step count and BDF order) and keeps counting its work."""
    solver = _channel(elements="P1/P1", dt=0.05)
    solver.step()  # a first step: BDF1; the snapshot below is BDF2 with a history
    snapshot = solver.snapshot()
    runs = []
    for _ in range(2):
        for _ in range(2):
            solver.step()
        runs.append([solver.u.x.array.copy(), solver.p.x.array.copy(), solver.t,
                     solver.step_count, solver.iterations["momentum"]])
        solver.rewind(snapshot)
        assert (solver.t, solver.step_count) == (0.05, 1)
    for first, again in zip(runs[0][:4], runs[1][:4], strict=True):
        np.testing.assert_array_equal(first, again)
    assert np.abs(runs[0][0]).max() > 0.1  # the flow moved on in those steps
    assert runs[1][4] > runs[0][4] > 0  # the passes' solves are counted, not undone
