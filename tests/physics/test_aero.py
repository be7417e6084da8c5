"""Theodorsen/Jones aerodynamics against closed forms, the paper's printed coefficients and scipy's Hankel functions."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from scipy.special import hankel2

from aero_rig_nodes.physics import (
    JONES_HIGH_K, JONES_LOW_K, RigParams, added_mass_kg, circulatory_damping_Nspm, circulatory_ss,
    heave_acceleration_frf, heave_position_frf, jones_polynomials, paper_bode, reduced_frequency,
    steady_downforce_N, theodorsen, theodorsen_exact, theodorsen_jones, theodorsen_tf,
)

WING = RigParams.paper().wing
RHO, C, U, B = 1.204, 0.241, 50.0, 1.0
# The paper folder's transcription of Tables 2-5, as the repository carries it (docs/paper/).
SHARED_CSV = Path(__file__).resolve().parents[2] / "docs" / "paper" / "cfd_heave_tables.csv"


def jones_eq18(k: np.ndarray, a1: float, a2: float) -> np.ndarray:
    """Eq. 18 written literally."""
    return 1 - 0.165 / (1 - 1j * a1 / k) - 0.335 / (1 - 1j * a2 / k)


def jones_piecewise_eq18(k: np.ndarray) -> np.ndarray:
    """Eq. 18 with the k <= 0.5 set (0.045, 0.30) and the k > 0.5 set (0.041, 0.32)."""
    k = np.asarray(k, float)
    return np.where(k <= 0.5, jones_eq18(k, 0.045, 0.30), jones_eq18(k, 0.041, 0.32))


def exact_eq19(k: np.ndarray) -> np.ndarray:
    """Theodorsen's C(k) = H1(k) / (H1(k) + i H0(k)), Hankel functions of the 2nd kind (scipy)."""
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def lift_up_bode_eq24(freq_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(dB, deg) of -H_p = -(m_a s^2 + c_a s C(k)): the paper's lift-up-per-upward-heave plots."""
    w = 2 * np.pi * np.asarray(freq_hz, float)
    s = 1j * w
    lift = -(np.pi / 4 * RHO * C**2 * B * s**2 + np.pi * RHO * C * U * B * s * jones_piecewise_eq18(w * C / (2 * U)))
    return 20 * np.log10(np.abs(lift)), np.degrees(np.angle(lift))


def table5() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(freq Hz, dB, deg) of Table 5's 25 CFD points, from the transcription (test_paper holds the
    package's embedded copy equal to it)."""
    rows = list(csv.DictReader(SHARED_CSV.read_text(encoding="utf-8").splitlines()))
    columns = ("freq_hz", "mag_db_table5", "phase_deg_table5")
    return tuple(np.array([float(r[key]) for r in rows]) for key in columns)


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


def test_jones_approximation_error_against_exact() -> None:
    """docs/results.md: 'Jones' C(k) is within 2.4 % of the exact (Hankel-function) Theodorsen function for
    all k'; physics.md: |dC| <= 0.0148, 0.15 dB, 1.3 deg piecewise, 2.32 % / 2.81 % for one set alone.
    The piecewise worst case sits just above the switch at k = 0.5, so that k is on the grid."""
    k = np.unique(np.concatenate([np.geomspace(1e-4, 100, 20000), [0.5, 0.5 * (1 + 1e-12)]]))
    exact = exact_eq19(k)
    assert np.allclose(theodorsen_exact(k), exact, rtol=1e-12)
    piecewise = theodorsen(k, "jones_piecewise")
    assert np.allclose(piecewise, jones_piecewise_eq18(k), rtol=1e-12)
    rel = np.abs(piecewise - exact) / np.abs(exact)
    assert 100 * rel.max() == pytest.approx(2.4, abs=0.05) and k[rel.argmax()] == pytest.approx(0.5, rel=1e-6)
    assert np.abs(piecewise - exact).max() == pytest.approx(0.0148, abs=5e-5)
    ratio = piecewise / exact
    assert np.abs(20 * np.log10(np.abs(ratio))).max() == pytest.approx(0.15, abs=0.005)
    assert np.abs(np.degrees(np.angle(ratio))).max() == pytest.approx(1.3, abs=0.05)
    for model, pct in [("jones_low_k", 2.32), ("jones_high_k", 2.81)]:
        rel = np.abs(theodorsen(k, model) - exact) / np.abs(exact)
        assert 100 * rel.max() == pytest.approx(pct, abs=0.005), model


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


def test_paper_convention_equals_eq24_written_out() -> None:
    f = np.geomspace(0.1, 2000, 60)
    mag, ph = paper_bode(heave_position_frf(WING, f))
    want_mag, want_ph = lift_up_bode_eq24(f)
    np.testing.assert_allclose(mag, want_mag, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ph, want_ph, rtol=0, atol=1e-9)
    assert np.all((ph < 0) & (ph > -180))  # lift lags heave by 90 deg at low f, less as f rises
    _, ph_down = paper_bode(-heave_position_frf(WING, f))
    assert np.allclose((ph_down - ph) % 360, 180.0)


def test_theory_against_table5_at_the_reports_figures() -> None:
    """Table 5 (CFD) minus Theodorsen (piecewise Jones, paper convention), pooled over the three
    angles. docs/results.md / physics report: gain within 0.98 dB up to 32 Hz and 0.70 dB at 64-800 Hz
    (CFD 0.44 dB low on average there); phase up to 9.1 deg up to 32 Hz and 20.2 deg at
    64-800 Hz, mean -10 deg there (the CFD lags; -10.1 in docs/discrepancy.md)."""
    f, cfd_db, cfd_deg = table5()
    assert f.size == 25
    th_db, th_deg = paper_bode(heave_position_frf(WING, f))
    d_db, d_deg = cfd_db - th_db, (cfd_deg - th_deg + 180.0) % 360.0 - 180.0
    low, high = f <= 32.0, f >= 64.0
    assert low.sum() == 13 and high.sum() == 12
    assert np.abs(d_db[low]).max() == pytest.approx(0.98, abs=0.005)
    assert np.abs(d_db[high]).max() == pytest.approx(0.70, abs=0.005)
    assert d_db[high].mean() == pytest.approx(-0.44, abs=0.005)
    assert np.abs(d_deg[low]).max() == pytest.approx(9.1, abs=0.05)
    assert np.abs(d_deg[high]).max() == pytest.approx(20.2, abs=0.05)
    assert d_deg[high].mean() == pytest.approx(-10.1, abs=0.05)


def test_acceleration_frf_eq25() -> None:
    f = np.array([0.5, 5, 50, 500])
    s = 2j * np.pi * f
    ha = heave_acceleration_frf(WING, f, "exact")
    k = np.imag(s) * C / (2 * U)
    assert np.allclose(ha, np.pi / 4 * RHO * C**2 * B + np.pi * RHO * C * U * B * exact_eq19(k) / s, rtol=1e-12)


def test_steady_downforce_eq14() -> None:
    assert steady_downforce_N(WING) == pytest.approx(0.5 * RHO * U**2 * C * B * 0.6762, rel=1e-12)
    assert steady_downforce_N(WING) == pytest.approx(245.23, rel=1e-3)  # Table 1, 3.15 deg


def test_added_mass_force_is_the_s2_term() -> None:
    from aero_rig_nodes.physics import added_mass_downforce_N
    ma = np.pi / 4 * RHO * C**2 * B
    assert added_mass_downforce_N(WING, [1.0, -9.81]) == pytest.approx([ma, -9.81 * ma])
