"""Theodorsen/Jones aerodynamics against closed forms, the paper's printed coefficients and scipy's Hankel functions."""

from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics import (
    JONES_HIGH_K, JONES_LOW_K, RigParams, added_mass_kg, circulatory_damping_Nspm, circulatory_ss,
    heave_acceleration_frf, heave_position_frf, jones_polynomials, paper_bode, reduced_frequency,
    steady_downforce_N, theodorsen, theodorsen_exact, theodorsen_jones, theodorsen_tf,
)

WING = RigParams.paper().wing
RHO, C, U, B = 1.204, 0.241, 50.0, 1.0


def jones_eq18(k: np.ndarray, a1: float, a2: float) -> np.ndarray:
    """Eq. 18 written literally."""
    return 1 - 0.165 / (1 - 1j * a1 / k) - 0.335 / (1 - 1j * a2 / k)


def test_added_mass_and_circulatory_damping_closed_form() -> None:
    assert added_mass_kg(WING) == pytest.approx(np.pi / 4 * RHO * C**2 * B)
    assert added_mass_kg(WING) == pytest.approx(0.05492, abs=1e-5)
    assert circulatory_damping_Nspm(WING) == pytest.approx(np.pi * RHO * C * U * B)
    assert circulatory_damping_Nspm(WING) == pytest.approx(45.58, abs=0.01)


def test_reduced_frequency_eq17() -> None:
    assert reduced_frequency(1.0, WING) == pytest.approx(2 * np.pi * C / (2 * U))
    assert reduced_frequency([64.0], WING)[0] == pytest.approx(0.969, abs=1e-3)


@pytest.mark.parametrize("coeffs, printed", [
    (JONES_LOW_K, (0.280425, 0.345, 0.01350)),   # Eq. 21
    (JONES_HIGH_K, (0.294465, 0.361, 0.01312)),  # Eq. 22
])
def test_printed_eq21_eq22_coefficients_follow_from_eq20(coeffs, printed) -> None:
    num, den = jones_polynomials(coeffs)
    assert num[0] == 0.5 and den[0] == 1.0
    assert num[1] == pytest.approx(printed[0], abs=1e-9)
    assert den[1] == pytest.approx(printed[1], abs=1e-12)
    assert num[2] == pytest.approx(printed[2], abs=1e-12) and den[2] == pytest.approx(printed[2], abs=1e-12)


@pytest.mark.parametrize("coeffs", [JONES_LOW_K, JONES_HIGH_K])
def test_rational_form_equals_eq18(coeffs) -> None:
    k = np.geomspace(1e-3, 50, 40)
    assert np.allclose(theodorsen_jones(k, coeffs), jones_eq18(k, *coeffs), rtol=1e-13)


def test_exact_theodorsen_against_tabulated_values() -> None:
    # Theodorsen (1935) / Bisplinghoff, Ashley & Halfman tables: F + iG
    table = {0.05: 0.9090 - 0.1305j, 0.1: 0.8319 - 0.1723j, 0.2: 0.7276 - 0.1886j,
             0.5: 0.5979 - 0.1507j, 1.0: 0.5394 - 0.1003j}
    for k, value in table.items():
        assert theodorsen_exact(k)[0] == pytest.approx(value, abs=2e-4)
    assert theodorsen_exact(0.0)[0] == 1.0
    assert abs(theodorsen_exact(1e4)[0] - 0.5) < 1e-4


def test_jones_approximation_error_bound_against_exact() -> None:
    """Stated bound: |C_jones - C_exact| / |C_exact| <= 2.5 % for all k (max 2.40 % at k ~ 0.5)."""
    k = np.geomspace(1e-4, 100, 3000)
    exact = theodorsen_exact(k)
    for model, bound in [("jones_piecewise", 0.025), ("jones_low_k", 0.025), ("jones_high_k", 0.029)]:
        rel = np.abs(theodorsen(k, model) - exact) / np.abs(exact)
        assert rel.max() <= bound, model
    rel = np.abs(theodorsen(k, "jones_piecewise") - exact) / np.abs(exact)
    assert rel.max() > 0.02  # the bound is tight, not vacuous
    at = np.array([0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0])
    assert np.all(np.abs(theodorsen(at, "jones_piecewise") - theodorsen_exact(at)) < 0.015)  # max |dC| 0.0148


def test_piecewise_switches_at_half() -> None:
    assert theodorsen(0.5, "jones_piecewise")[0] == theodorsen_jones(0.5, JONES_LOW_K)[0]
    assert theodorsen(0.5001, "jones_piecewise")[0] == theodorsen_jones(0.5001, JONES_HIGH_K)[0]
    assert theodorsen([0.3], "quasi_steady")[0] == 1.0


def test_transfer_function_and_state_space_of_c() -> None:
    f = np.geomspace(0.1, 800, 30)
    w = 2 * np.pi * f
    k = w * C / (2 * U)
    tf = theodorsen_tf(WING)
    assert np.allclose([tf(1j * x) for x in w], jones_eq18(k, 0.045, 0.30), rtol=1e-12)
    assert tf.dcgain() == pytest.approx(1.0)
    ss = circulatory_ss(WING)
    resp = np.array([ss(1j * x)[0, 0] if np.ndim(ss(1j * x)) else ss(1j * x) for x in w])
    assert np.allclose(resp, np.pi * RHO * C * U * B * jones_eq18(k, 0.045, 0.30), rtol=1e-12)
    assert np.asarray(circulatory_ss(WING, "quasi_steady").D).item() == pytest.approx(np.pi * RHO * C * U * B)


def test_position_frf_limits_in_paper_convention() -> None:
    ca, ma = np.pi * RHO * C * U * B, np.pi / 4 * RHO * C**2 * B
    mag, ph = paper_bode(heave_position_frf(WING, [1e-3]))
    assert ph[0] == pytest.approx(-90.0, abs=0.01)          # pure damping, lift lags heave by 90 deg
    assert mag[0] == pytest.approx(20 * np.log10(ca * 2 * np.pi * 1e-3), abs=1e-3)
    f = 1e5                                                   # added mass dominates: -H_p -> m_a w^2 - j w c_a / 2
    w = 2 * np.pi * f
    mag, ph = paper_bode(heave_position_frf(WING, [f], "exact"))
    assert -5.0 < ph[0] < 0.0
    assert 10 ** (mag[0] / 20) == pytest.approx(abs(ma * w**2 - 0.5j * w * ca), rel=1e-3)


def test_paper_convention_phase_at_table5_frequencies() -> None:
    f = np.array([1, 16, 64, 128, 800.0])
    _, ph = paper_bode(heave_position_frf(WING, f))
    assert ph == pytest.approx([-93.45, -95.82, -54.68, -29.17, -4.73], abs=0.02)
    _, ph_down = paper_bode(-heave_position_frf(WING, f))
    assert np.allclose((ph_down - ph) % 360, 180.0)


def test_acceleration_frf_eq25() -> None:
    f = np.array([0.5, 5, 50, 500])
    s = 2j * np.pi * f
    ha = heave_acceleration_frf(WING, f, "exact")
    k = np.imag(s) * C / (2 * U)
    assert np.allclose(ha, np.pi / 4 * RHO * C**2 * B + np.pi * RHO * C * U * B * theodorsen_exact(k) / s)


def test_steady_downforce_eq14() -> None:
    assert steady_downforce_N(WING) == pytest.approx(0.5 * RHO * U**2 * C * B * WING.lift_coefficient)


def test_added_mass_force_is_the_s2_term() -> None:
    from aero_rig_nodes.physics import added_mass_downforce_N
    ma = np.pi / 4 * RHO * C**2 * B
    assert added_mass_downforce_N(WING, [1.0, -9.81]) == pytest.approx([ma, -9.81 * ma])
