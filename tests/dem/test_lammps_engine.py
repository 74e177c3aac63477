# SPDX-License-Identifier: MIT
"""The LAMMPS engine: what it maps and what it refuses, the force held over a fluid step,
and the particles spread over two ranks (the laws themselves: test_contacts.py and
test_system.py run on both engines)."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling.dem import Material, Models, Particles, Plane, TriangleMesh, Walls
from fdcoupling.dem.engine import make_dem
from fdcoupling.dem.lammps_engine import equivalent_material
from fdcoupling.dem.materials import PairTable
from fdcoupling.errors import InputError

from .engines import NEEDS_LAMMPS

pytestmark = NEEDS_LAMMPS

R, RHO = 1e-3, 2500.0
MAT = Material(1e7, 0.3, restitution=0.5, friction=0.5)
FLOOR = Walls([Plane((0, 0, 0), (0, 0, 1))])


def _lammps(particles, materials=(MAT,), comm=None, **options):
    return make_dem(comm, "lammps", particles, list(materials), **options)


def test_a_pair_of_materials_is_given_as_one_material_with_the_pair_moduli():
    table = PairTable.from_materials([MAT, Material(3e8, 0.2)])
    young, nu = equivalent_material(table.y_star[0, 1], table.g_star[0, 1])
    assert young / (2 * (1 - nu**2)) == pytest.approx(table.y_star[0, 1], rel=1e-12)
    assert young / (4 * (2 - nu) * (1 + nu)) == pytest.approx(table.g_star[0, 1], rel=1e-12)
    assert equivalent_material(*table.y_star[:1, 0], *table.g_star[:1, 0]) == pytest.approx(
        (MAT.young, MAT.poisson), rel=1e-12)


def test_two_materials_collide_as_on_the_builtin_engine():
    """A soft and a stiff sphere of different restitution meet off-centre: the pair's Y*
    and e (without friction: with it the two Mindlin forms part, see lammps_engine)."""
    materials = [Material(1e7, 0.3, restitution=0.8, friction=0.0),
                 Material(2e8, 0.2, restitution=0.5, friction=0.0)]
    rebound = {}
    for engine in ("builtin", "lammps"):
        p = Particles.create([[-1.001 * R, 0, 0], [1.001 * R, 0.2 * R, 0]], R, RHO,
                             velocities=[[0.5, 0, 0], [-0.5, 0, 0]], material=[0, 1])
        dem = make_dem(None, engine, p, materials, gravity=(0, 0, 0), dt=1e-7)
        dem.run(3000)
        rebound[engine] = p.v.copy(), p.omega.copy()
    assert np.abs(rebound["builtin"][0][0, 1]) > 0.01  # deflected: not a head-on test
    assert rebound["lammps"][0] == pytest.approx(rebound["builtin"][0], abs=1e-9)


def test_facing_planes_of_one_axis_and_material_share_a_fix():
    """One ``fix wall/gran`` for a low and a high plane (LAMMPS' loop over the particles
    once instead of twice); not where a particle reaches both, nor across materials."""
    p = Particles.create([[0.005, 0.75 * R, 0.005]], R, RHO)  # touches y's two planes
    walls = Walls([Plane((0, 0, 0), (0, 0, 1)),                 # 0 zmin
                   Plane((0, 0, 0), (1, 0, 0)), Plane((0.01, 0, 0), (-1, 0, 0)),  # 1, 2 x
                   Plane((0, 0, 0), (0, 1, 0)), Plane((0, 1.5 * R, 0), (0, -1, 0)),  # 3, 4
                   Plane((0, 0, 0.01), (0, 0, -1), material=1)])  # 5 zmax, another material
    dem = _lammps(p, materials=(MAT, MAT), walls=walls, gravity=(0, 0, 0))
    assert dem._plane_fixes() == [(0,), (1, 2), (3,), (4,), (5,)]


def test_advance_subcycles_to_the_fluid_time_with_the_force_held():
    p = Particles.create([[0, 0, 0.5]], R, RHO)
    dem = _lammps(p, dt=1e-5)
    weight = p.mass[0] * 9.81
    n = dem.advance(1e-4, external_force=np.array([[0, 0, weight]]))
    assert n == 10 and dem.time == pytest.approx(1e-4)
    assert np.allclose(p.v, 0.0, atol=1e-15)  # the force balances gravity from the first kick
    n = dem.advance(2.5e-5)
    assert n == 3 and dem.dt == 1e-5
    assert p.v[0, 2] == pytest.approx(-9.81 * 2.5e-5, rel=1e-12)


def test_buoyancy_lightens_the_weight():
    p = Particles.create([[0, 0, 0.5]], R, RHO)
    dem = _lammps(p, dt=1e-5, fluid_density=1000.0)
    dem.run(100)
    assert p.v[0, 2] == pytest.approx(-9.81 * (1 - 1000.0 / RHO) * 1e-3, rel=1e-12)


@pytest.mark.parametrize("make, match", [
    (lambda: _lammps(Particles.create([[0, 0.01]], R, RHO, dim=2), gravity=(0, -9.81)),
     "runs spheres"),
    (lambda: _lammps(Particles.create([[0, 0, 0.01]], R, RHO), models=Models(normal="linear")),
     "Hertz normal law only"),
    (lambda: _lammps(Particles.create([[0, 0, 0.01]], R, RHO),
                     models=Models(van_der_waals=True)), "does not map van_der_waals"),
    (lambda: _lammps(Particles.create([[0, 0, 0.01]], R, RHO), walls=Walls(meshes=[
        TriangleMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])])), "not triangulated"),
    (lambda: _lammps(Particles.create([[0, 0, 0.01]], R, RHO), walls=Walls([
        Plane((0, 0, 0), (0, 0, 1), velocity=(0, 0, 0.1))])), "fixed walls only"),
    (lambda: _lammps(Particles.create([[0, 0, 0.01]], R, RHO), walls=Walls([
        Plane((0, 0, 0), (0, 1, 1))])), "plane normal along x, y or z"),
    (lambda: _lammps(Particles.create([[0, 0, 0.01]], R, RHO)).advance(
        1e-4, external_torque=np.ones((1, 3))), "no external torques"),
])
def test_what_lammps_cannot_run_is_refused(make, match):
    with pytest.raises(InputError, match=match):
        make()


@pytest.mark.mpi
def test_the_force_of_each_particle_reaches_the_rank_that_owns_it():
    """Spheres along x, split between the ranks: each gets its own external force (a
    different acceleration each), and every rank sees every particle's velocity."""
    n = 12
    x = np.column_stack([np.linspace(0, 0.1, n), np.zeros(n), np.full(n, 0.05)])
    p = Particles.create(x, R, RHO)
    dem = _lammps(p, comm=MPI.COMM_WORLD, gravity=(0, 0, 0), dt=1e-5)
    accel = np.column_stack([np.arange(n), -np.arange(n), np.ones(n)]).astype(float)
    dem.advance(1e-4, external_force=p.mass[:, None] * accel)
    assert p.v == pytest.approx(accel * 1e-4, rel=1e-12)
    assert MPI.COMM_WORLD.allgather(p.v.tobytes()) == [p.v.tobytes()] * MPI.COMM_WORLD.size


@pytest.mark.mpi
def test_a_message_of_the_callers_in_flight_does_not_reach_lammps():
    """LAMMPS talks on a duplicate of the caller's communicator: a message that rank 0 has
    sent on the caller's and rank 1 not yet received, from the rank and with the tag that
    LAMMPS' exchange of particles uses, stays the caller's while LAMMPS sends particles
    and ghosts between the ranks (on the caller's communicator it would take it for its
    own)."""
    comm = MPI.COMM_WORLD
    if comm.size < 2:
        pytest.skip("needs 2 ranks")
    n = 12
    x = np.column_stack([np.linspace(0, 0.1, n), np.zeros(n), np.full(n, 0.01)])
    p = Particles.create(x, R, RHO, velocities=np.tile([0.5, 0.0, 0.0], (n, 1)))
    dem = _lammps(p, comm=comm, gravity=(0, 0, 0), dt=1e-5)
    payload = np.arange(1000.0)
    request = comm.isend(payload, dest=1, tag=0) if comm.rank == 0 else None
    dem.run(200)  # 1 mm, ten skins: lists rebuilt, ghosts and particles exchanged
    if comm.rank == 1:
        assert np.array_equal(comm.recv(source=0, tag=0), payload)
    elif request is not None:
        request.wait()
    assert p.x[:, 0] == pytest.approx(x[:, 0] + 0.5 * 200 * 1e-5, abs=1e-12)


@pytest.mark.mpi
def test_a_bed_settles_the_same_on_one_and_two_ranks():
    # the ranks may sum the contact forces in another order: the paths may part by
    # round-off, the bed's height must not (measured 2026-12-18, 1000 spheres, 20 advances
    # of 100 steps: mean height 0.098971 m on both, the same to the bit)
    from fdcoupling.verify.dem_settle import RADIUS, settle_scene

    heights = []
    for comm in (MPI.COMM_SELF, MPI.COMM_WORLD):
        dem = settle_scene(1000, engine="lammps", comm=comm)
        for _ in range(20):  # as a coupling advances it, ghost particles and all
            dem.advance(1e-3, external_force=np.zeros((1000, 3)))
        heights.append(dem.particles.x[:, 2].mean())
    assert heights[1] == pytest.approx(heights[0], abs=0.02 * RADIUS)


@pytest.mark.mpi
def test_particles_poured_into_a_running_system_join_it():
    """Inserted between runs on any rank count (LAMMPS' library insertion wrote over the
    ghosts of a set-up system on two ranks and crashed), above the shrink-wrapped box."""
    x = np.column_stack([np.linspace(0, 0.1, 12), np.zeros(12), np.full(12, R)])
    p = Particles.create(x, R, RHO)
    dem = _lammps(p, comm=MPI.COMM_WORLD, walls=FLOOR, dt=1e-6)
    dem.run(100)
    new = Particles.create([[0.02, 0, 0.01], [0.07, 0, 0.02]], 2 * R, RHO, material=1)
    with pytest.raises(InputError, match="material id 1 is unknown"):
        dem.add(new)
    dem.add(Particles.create([[0.02, 0, 0.01], [0.07, 0, 0.02]], 2 * R, RHO))
    dem.run(1000)
    assert len(p) == 14 and dem._lmp.get_natoms() == 14
    assert p.v[12:, 2] == pytest.approx(-9.81 * 1e-3, rel=1e-9)  # falling freely
    assert p.x[12:, :2] == pytest.approx(np.array([[0.02, 0], [0.07, 0]]))
    assert MPI.COMM_WORLD.allgather(p.x.tobytes()) == [p.x.tobytes()] * MPI.COMM_WORLD.size


def _contact_range(dem, log) -> float:
    """The distance within which LAMMPS lists neighbours, from the log of a set-up."""
    lmp = dem._lmp
    lmp.command(f"log {log}")
    lmp.command("compute probe all contact/atom")  # a new list asked for: the lists logged
    lmp.command("run 0 post no")
    lmp.command("uncompute probe")
    lmp.command("log none")
    text = MPI.COMM_WORLD.bcast(log.read_text() if MPI.COMM_WORLD.rank == 0 else None)
    return float(text.split("master list distance cutoff =")[1].split()[0])


@pytest.mark.mpi
def test_a_restart_lists_neighbours_as_far_as_the_start(shared_tmp):
    """LAMMPS' restart file does not keep the granular pair style's global cut-off, and
    reading it left that unset: the neighbour range came from the heap (mostly 0: bins as
    large as the box, a near all-pairs search; now and then inf: an error in the bin
    set-up, on one rank of two a hang). The engine names the style again; the range is
    then the start's, 2 R + skin (measured without: 0 in 3 of 3 runs)."""
    x = np.column_stack([np.linspace(0, 0.02, 8), np.zeros(8), np.full(8, R)])
    first = _lammps(Particles.create(x, R, RHO), walls=FLOOR, comm=MPI.COMM_WORLD, dt=1e-5)
    first.run(10)
    again = _lammps(Particles.create(x, R, RHO), walls=FLOOR, comm=MPI.COMM_WORLD, dt=1e-5)
    again.load_state_dict(first.state_dict())
    start = _contact_range(first, shared_tmp / "first.log")
    assert start == pytest.approx(2 * R + first.skin, rel=1e-6)
    assert _contact_range(again, shared_tmp / "again.log") == start


@pytest.mark.mpi
def test_a_run_goes_on_from_its_checkpoint_as_a_restart_does():
    """Reading a restart file does not give LAMMPS' state back exactly: in this settled
    pile pushed sideways (friction 0.5) the paths of a re-read and of the writer going on
    parted by 6.5e-10 m in 300 advances (measured 2026-12-24, the writer not re-reading).
    The writer therefore goes on from the file it wrote: the two are then the same to the
    bit, on any rank count."""
    rng = np.random.default_rng(4)
    x = np.array([[i, j, k] for i in range(5) for j in range(4) for k in range(3)], float)
    x = x * 2.2 * R + [0, 0, 1.2 * R] + rng.uniform(-0.1, 0.1, x.shape) * R
    walls = Walls([Plane((-R, 0, 0), (1, 0, 0)), Plane((10 * R, 0, 0), (-1, 0, 0)),
                   Plane((0, -R, 0), (0, 1, 0)), Plane((0, 8 * R, 0), (0, -1, 0)),
                   Plane((0, 0, 0), (0, 0, 1))])

    def pile():
        return _lammps(Particles.create(x, R, RHO), walls=walls, comm=MPI.COMM_WORLD,
                       dt=1e-6)

    writer = pile()
    push = np.tile([[2e-6, 0.0, 0.0]], (len(x), 1))  # a held sideways force: rubbing
    for _ in range(300):  # settled into a pile
        writer.advance(1e-4, external_force=push)
    reader = pile()
    reader.load_state_dict(writer.state_dict())
    for _ in range(300):
        for dem in (writer, reader):
            dem.advance(1e-4, external_force=push)
    assert np.abs(writer.particles.v).max() > 1e-3  # in motion
    assert writer.contacts > len(x)  # in contact
    np.testing.assert_array_equal(reader.particles.x, writer.particles.x)
    np.testing.assert_array_equal(reader.particles.omega, writer.particles.omega)
