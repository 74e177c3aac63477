# SPDX-License-Identifier: MIT
"""The drag closures of unresolved coupling against their physical limits and against
the Ergun (1952) equation they are built on."""

import numpy as np
import pytest

from fdcoupling.coupling.unresolved.drag import (
    CLOSURES,
    bed_fluid_fraction,
    coefficient,
    drag_force,
    fluidisation_velocity,
    terminal_velocity,
)
from fdcoupling.errors import InputError

RHO, MU, D = 1000.0, 1e-3, 1e-3


def _stokes_ratio(name, eps, speed):
    return coefficient(name, D, eps, speed, RHO, MU) / (3 * np.pi * MU * D)


@pytest.mark.parametrize("name", sorted(CLOSURES))
def test_a_lone_sphere_in_creeping_flow_feels_the_stokes_drag(name):
    # Re = 1e-9: every closure tends to 3 pi mu d w at eps = 1; Di Felice's and Rong's Dallavalle
    # coefficient (0.63 + 4.8 / sqrt(Re))^2 tends to 23.04 / Re, not 24 / Re
    expected = 4.8**2 / 24 if name in ("di-felice", "rong") else 1.0
    assert _stokes_ratio(name, 1.0, 1e-9) == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("name", ["di-felice", "gidaspow", "tang", "koch-hill"])
def test_a_lone_sphere_at_finite_reynolds_is_close_to_schiller_naumann(name):
    re = np.array([1.0, 10.0, 100.0])
    speed = re * MU / (RHO * D)
    ratio = _stokes_ratio(name, 1.0, speed) / _stokes_ratio("schiller-naumann", 1.0, speed)
    # Wen & Yu at eps = 1 is Schiller-Naumann; Di Felice's is Dallavalle's C_D, 7-13 % above;
    # the array fits were made at phi >= 0.1 and reach the lone sphere only roughly (at
    # Re 1, 10, 100 Tang: +7, +16, +18 %; Koch-Hill, whose Re-linear term is a fit for
    # Re / 2 > 20: -9, -16, +21 %)
    tolerance = {"gidaspow": 1e-12, "di-felice": 0.14, "tang": 0.2, "koch-hill": 0.25}[name]
    assert np.all(np.abs(ratio - 1.0) <= tolerance), ratio


def test_rong_is_di_felice_for_a_lone_sphere_and_steeper_in_a_bed():
    # both are Dallavalle's single sphere at eps = 1 (eps^(2 - chi) = 1 for any chi)
    re = np.array([0.1, 1.0, 10.0, 100.0, 1000.0])
    speed = re * MU / (RHO * D)
    lone = [coefficient(name, D, 1.0, speed, RHO, MU) for name in ("rong", "di-felice")]
    assert np.allclose(lone[0], lone[1], rtol=1e-14)
    # Rong's exponent at eps = 0.45: 2.65 * 1.45 - (5.3 - 1.575) * 0.2025 * peak, i.e. 3.09
    # far from Re ~ 30 and 3.09 - 0.754 at it; Di Felice's is 3.7 - 0.65 at the peak
    eps, re_peak = 0.45, 10**1.5
    speed = re_peak * MU / (RHO * eps * D)
    ratio = (coefficient("rong", D, eps, speed, RHO, MU)
             / coefficient("di-felice", D, eps, speed, RHO, MU))
    assert ratio == pytest.approx(eps ** ((3.7 - 0.65) - (3.8425 - 3.725 * 0.2025)), rel=1e-12)


@pytest.mark.parametrize("eps", [0.45, 0.6, 0.9])
def test_tang_in_creeping_flow_is_beetstra(eps):
    # the two share the Stokes fit (van der Hoef et al. 2005); they part at finite Re
    assert (coefficient("tang", D, eps, 1e-20, RHO, MU)
            == pytest.approx(coefficient("beetstra", D, eps, 1e-20, RHO, MU), rel=1e-9))


@pytest.mark.parametrize("eps", [0.4, 0.5, 0.6])
def test_koch_hill_in_a_dense_creeping_bed_is_carman_kozeny_exactly(eps):
    # F0 = 10 phi / eps^3 at phi >= 0.4 is the Carman-Kozeny whole force; its drag eps F0
    volume = np.pi * D**3 / 6
    carman = 180 * (1 - eps) * MU * volume / (eps * D**2)
    assert coefficient("koch-hill", D, eps, 1e-15, RHO, MU) == pytest.approx(carman, rel=1e-9)


@pytest.mark.parametrize("eps", [0.4, 0.5])
def test_beetstra_in_a_dense_creeping_bed_is_carman_kozeny(eps):
    # the lattice-Boltzmann Stokes fit (van der Hoef et al. 2005) agrees with the
    # Carman-Kozeny bed permeability (Kozeny constant 5: 180 (1 - eps)^2 mu U / (eps^3 d^2))
    volume = np.pi * D**3 / 6
    carman = 180 * (1 - eps) * MU * volume / (eps * D**2)
    assert coefficient("beetstra", D, eps, 1e-12, RHO, MU) == pytest.approx(carman, rel=0.03)


def test_crowding_raises_the_drag_of_every_suspension_closure():
    speed = 10.0 * MU / (RHO * D)
    for name in ("di-felice", "gidaspow", "beetstra", "rong", "tang", "koch-hill"):
        k = coefficient(name, D, np.array([0.95, 0.8, 0.6, 0.45]), speed, RHO, MU)
        assert np.all(np.diff(k) > 0), name


@pytest.mark.parametrize("eps", [0.4, 0.5, 0.7])
def test_gidaspow_in_a_packed_bed_gives_the_ergun_pressure_drop(eps):
    # a fixed bed at superficial velocity U: the fluid's momentum balance (model A),
    # eps dp/dx = n K w with n = (1 - eps) / V_p particles per volume and w = U / eps,
    # must be Ergun's dp/L = 150 mu U (1 - eps)^2 / (eps^3 d^2) + 1.75 rho U^2 (1 - eps) / (eps^3 d)
    for superficial in (1e-4, 1e-2, 0.5):
        w = superficial / eps
        n = (1.0 - eps) / (np.pi * D**3 / 6)
        gradient = n * coefficient("gidaspow", D, eps, w, RHO, MU) * w / eps
        ergun = (150 * MU * superficial * (1 - eps) ** 2 / (eps**3 * D**2)
                 + 1.75 * RHO * superficial**2 * (1 - eps) / (eps**3 * D))
        assert gradient == pytest.approx(ergun, rel=1e-12)


def test_the_force_is_along_the_slip_and_bad_names_are_refused():
    slip = np.array([[1e-3, 0.0, 0.0], [0.0, -2e-3, 0.0], [0.0, 0.0, 0.0]])
    force = drag_force("beetstra", D, 0.6, slip, RHO, MU)
    assert force[0, 0] > 0 and force[1, 1] < 0 and np.all(force[2] == 0)
    assert np.allclose(np.cross(force, slip), 0.0)
    with pytest.raises(InputError, match="unknown drag closure 'wen-yu'.*beetstra"):
        coefficient("wen-yu", D, 0.6, 1e-3, RHO, MU)
    with pytest.raises(InputError, match=r"fluid fraction must be in \(0, 1\]"):
        coefficient("gidaspow", D, 1.2, 1e-3, RHO, MU)


def test_the_terminal_velocity_balances_the_buoyant_weight():
    weight = (2500.0 - RHO) * 9.81 * np.pi * D**3 / 6
    for name in CLOSURES:
        for eps in (1.0, 0.5):
            u_t = terminal_velocity(name, D, 2500.0, RHO, MU, 9.81, eps)
            drag = coefficient(name, D, eps, u_t, RHO, MU) * u_t
            assert drag == pytest.approx(weight, rel=1e-12), (name, eps)
    # the Stokes limit: a tiny sphere settles at (rho_p - rho) g d^2 / (18 mu)
    tiny = 1e-6
    stokes = (2500.0 - RHO) * 9.81 * tiny**2 / (18 * MU)
    assert terminal_velocity("schiller-naumann", tiny, 2500.0, RHO, MU, 9.81) == pytest.approx(
        stokes, rel=1e-3)
    with pytest.raises(InputError, match="heavier than the fluid"):
        terminal_velocity("rong", D, RHO, RHO, MU, 9.81)


def test_a_fluidised_bed_balances_its_buoyant_weight_at_the_closures_fraction():
    # model A's homogeneous bed: the drag on each sphere carries eps of its buoyant weight
    # (the pressure gradient the rest), at the interstitial slip U / eps
    weight = (2500.0 - RHO) * 9.81 * np.pi * D**3 / 6
    for name in CLOSURES:
        u_t = terminal_velocity(name, D, 2500.0, RHO, MU, 9.81)
        for share in (0.05, 0.3, 0.8):
            eps = bed_fluid_fraction(name, share * u_t, D, 2500.0, RHO, MU, 9.81)
            slip = share * u_t / eps
            drag = coefficient(name, D, eps, slip, RHO, MU) * slip
            assert drag == pytest.approx(eps * weight, rel=1e-9), (name, share)
            assert fluidisation_velocity(name, eps, D, 2500.0, RHO, MU, 9.81) == pytest.approx(
                share * u_t, rel=1e-9)
    # creeping flow through a bed of Gidaspow's Ergun branch (eps < 0.8): Ergun's viscous
    # term alone carries the bed, 150 mu U (1 - eps) / (eps^3 d^2) = (rho_p - rho) g
    mu = 0.1
    eps = bed_fluid_fraction("gidaspow", 5e-4, D, 2500.0, RHO, mu, 9.81)
    assert 150 * mu * 5e-4 * (1 - eps) / (eps**3 * D**2) == pytest.approx(1500.0 * 9.81,
                                                                           rel=1e-3)
    with pytest.raises(InputError, match="does not fluidise"):
        bed_fluid_fraction("di-felice", 1.01 * terminal_velocity("di-felice", D, 2500.0, RHO,
                                                                 MU, 9.81),
                           D, 2500.0, RHO, MU, 9.81)
