# SPDX-License-Identifier: MIT
"""The quick levels of the reference cases, through the command line's JSON."""

import pytest
from conftest import run_cli
from mpi4py import MPI


def _check(record, name, metrics):
    if MPI.COMM_WORLD.rank != 0:
        return
    assert record["case"] == name and record["level"] == "quick"
    assert record["ranks"] == MPI.COMM_WORLD.size and record["dofs"] > 0
    assert set(metrics) <= set(record["metrics"])
    for key in metrics:
        m = record["metrics"][key]
        assert m["passed"], f"{name}: {key} = {m}"
    assert record["passed"] is True


@pytest.mark.mpi
def test_dfg_2d_1(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "dfg-2d-1", "--json", "--out", str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "dfg-2d-1", ["C_D", "C_L", "delta_p"])


@pytest.mark.slow
def test_dfg_2d_2(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "dfg-2d-2", "--json", "--out", str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "dfg-2d-2", ["C_D_max", "C_L_max", "St"])
    assert (shared_tmp / "dfg_2d_2_coefficients.png").is_file()


@pytest.mark.mpi
def test_cavity(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "cavity", "--json", "--out", str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "cavity", ["u_error_Re100", "v_error_Re100", "u_error_Re1000",
                              "v_error_Re1000"])


def test_taylor_green(capsys):
    code, record, _ = run_cli(["verify", "taylor-green", "--json"], capsys)
    assert code == 0
    _check(record, "taylor-green", ["order_space_P2P1", "order_space_P1P1", "order_time"])


def test_list_and_unknown_case(capsys):
    assert run_cli(["verify", "--list"], capsys)[0] == 0
    code, _, err = run_cli(["verify", "nope"], capsys)
    assert code == 2 and "unknown case 'nope'" in err and "dfg-2d-1" in err


@pytest.mark.slow
def test_stokes_drag_2d(capsys):
    code, record, _ = run_cli(["verify", "stokes-drag-2d", "--json"], capsys)
    assert code == 0
    _check(record, "stokes-drag-2d", ["drag_dh8", "torque_dh8", "drag_dh16", "torque_dh16"])


@pytest.mark.slow
def test_stokes_drag_3d(capsys):
    code, record, _ = run_cli(["verify", "stokes-drag-3d", "--json"], capsys)
    assert code == 0
    _check(record, "stokes-drag-3d", ["drag_dh4", "drag_dh8"])


@pytest.mark.mpi
def test_added_mass(capsys, shared_tmp):
    """The direct forcing's added mass within 5 % of potential flow's, the penalty's within
    its measured excess; the convergence plot is written."""
    code, record, _ = run_cli(["verify", "added-mass", "--json", "--out", str(shared_tmp)],
                              capsys)
    assert code == 0
    _check(record, "added-mass", ["c_a_penalty_2d_dh16", "c_a_direct_2d_dh16"])
    assert MPI.COMM_WORLD.rank != 0 or (shared_tmp / "added_mass.png").is_file()


@pytest.mark.slow
def test_ten_cate(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "ten-cate", "--json", "--out", str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "ten-cate", ["u_max"])
    assert (shared_tmp / "ten_cate_E1_velocity.png").is_file()
    assert (shared_tmp / "ten_cate_E1_gap.png").is_file()


def test_settling_disk_2d(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "settling-disk-2d", "--json", "--out",
                               str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "settling-disk-2d", ["Re_terminal", "x_final_over_d"])
    assert MPI.COMM_WORLD.rank != 0 or (shared_tmp / "settling_disk_2d_trajectory.png").is_file()


@pytest.mark.slow
@pytest.mark.parametrize(("ratio", "metric"), [("1", "speed_r1"), ("2", "u_r2"),
                                               ("10", "u_r10")])
def test_density_ratio(capsys, ratio, metric):
    code, record, _ = run_cli(["verify", "density-ratio", "--json", "--case", ratio], capsys)
    assert code == 0
    _check(record, "density-ratio", [metric])
    code, _, err = run_cli(["verify", "density-ratio", "--case", "3"], capsys)
    assert code == 2 and (MPI.COMM_WORLD.rank != 0 or "density ratios are 1, 2, 10" in err)


@pytest.mark.slow
def test_dkt_2d_adaptive(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "dkt-2d-adaptive", "--json", "--out", str(shared_tmp)],
                              capsys)
    assert code == 0
    _check(record, "dkt-2d-adaptive", ["t_kiss_difference", "t_reached_static",
                                       "t_reached_dynamic"])
    if MPI.COMM_WORLD.rank == 0:
        assert record["metrics"]["remeshes"]["value"] > 0
        assert record["metrics"]["dofs_dynamic"]["value"] < record["metrics"]["dofs_static"][
            "value"]


@pytest.mark.slow
def test_hybrid_buoyancy(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "hybrid-buoyancy", "--json", "--out",
                               str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "hybrid-buoyancy", ["force_eps0.6", "drag_share_eps0.6"])
    assert MPI.COMM_WORLD.rank != 0 or (shared_tmp / "hybrid_buoyancy.csv").is_file()


@pytest.mark.slow
def test_hybrid_intruder(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "hybrid-intruder", "--json", "--out",
                               str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "hybrid-intruder", ["rises_light", "rises_heavy"])


@pytest.mark.slow
def test_dkt_2d(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "dkt-2d", "--json", "--out", str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "dkt-2d", ["dkt_in_order"])
    assert MPI.COMM_WORLD.rank != 0 or (shared_tmp / "dkt_2d_trajectories.png").is_file()


def test_ten_cate_case_option_is_checked(capsys):
    code, _, err = run_cli(["verify", "ten-cate", "--case", "E9"], capsys)
    assert code == 2 and (MPI.COMM_WORLD.rank != 0 or "E1" in err)
    code, _, err = run_cli(["verify", "cavity", "--case", "E1"], capsys)
    assert code == 2 and (MPI.COMM_WORLD.rank != 0 or "no sub-cases" in err)


def test_ten_cate_strongly_coupled_from_the_command_line(capsys):
    """--coupling-iterations takes the case's steps strongly coupled (more than one pass
    per step, u_max within the level's tolerance); a case without resolved particles, or
    a count below one, is refused."""
    code, record, _ = run_cli(["verify", "ten-cate", "--json", "--coupling-iterations", "10",
                               "--coupling-tolerance", "0.01"], capsys)
    assert code == 0
    _check(record, "ten-cate", ["u_max"])
    if MPI.COMM_WORLD.rank == 0:
        assert record["metrics"]["passes_per_step"]["value"] > 1.2
    code, _, err = run_cli(["verify", "cavity", "--coupling-iterations", "3"], capsys)
    assert code == 2 and (MPI.COMM_WORLD.rank != 0 or "no --coupling-iterations" in err)
    code, _, err = run_cli(["verify", "ten-cate", "--coupling-iterations", "0"], capsys)
    assert code == 2 and (MPI.COMM_WORLD.rank != 0 or "must be positive" in err)


@pytest.mark.mpi
def test_coarse_graining(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "coarse-graining", "--json", "--out", str(shared_tmp)],
                              capsys)
    assert code == 0
    _check(record, "coarse-graining", ["conservation_error", "adjoint_error", "variance_kernel",
                                       "variance_diffusion", "peak_kernel", "centroid_diverges"])


@pytest.mark.mpi
def test_vans_mms(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "vans-mms", "--json", "--out", str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "vans-mms", ["order_space_P2P1", "order_space_P1P1", "order_space_B_P2P1",
                                "order_space_P2P1_graddiv", "divergence_ratio_P2P1_graddiv"])


@pytest.mark.slow
def test_single_particle_unresolved(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "single-particle-unresolved", "--json", "--out",
                               str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "single-particle-unresolved", ["terminal_velocity_diffusion_dh0.2",
                                                  "terminal_velocity_diffusion_dh0.5"])


@pytest.mark.slow
def test_ergun_packed_bed(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "ergun-packed-bed", "--json", "--out",
                               str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "ergun-packed-bed", ["dp_ergun_error"])
    for name in ("ergun_packed_bed.csv", "ergun_packed_bed_layers.csv", "ergun_packed_bed.png"):
        assert (shared_tmp / name).is_file()


@pytest.mark.slow
def test_hindered_settling(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "hindered-settling", "--json", "--out",
                               str(shared_tmp)], capsys)
    assert code == 0
    _check(record, "hindered-settling", ["settling_velocity_phi0.1", "settling_velocity_phi0.3",
                                         "settling_velocity_B_phi0.3"])


@pytest.mark.slow
def test_richardson_zaki(capsys, shared_tmp):
    code, record, _ = run_cli(["verify", "richardson-zaki", "--json", "--out", str(shared_tmp)],
                              capsys)
    assert code == 0
    _check(record, "richardson-zaki", ["fluid_fraction_particles_U0.157"])
