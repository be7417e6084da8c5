"""The paper's tables: transcription facts and CFD against Theodorsen, with the real residuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aero_rig_nodes.physics import RigParams, heave_position_frf, paper_bode
from aero_rig_nodes.physics.paper import band_summary, bode_points, load_cfd_points, residuals, steady_cl_rows

WING = RigParams.paper().wing
POINTS = load_cfd_points()
# The paper folder's transcription of Tables 2-5, as the repository carries it (docs/paper/).
SHARED_CSV = Path(__file__).resolve().parents[2] / "docs" / "paper" / "cfd_heave_tables.csv"


def tables2to4_db(p) -> float:
    """Gain of Tables 2-4: lift amplitude over heave amplitude, in dB."""
    return float(20 * np.log10(p.lift_amplitude_N / p.heave_amplitude_m))


def tables2to4_deg(p) -> float:
    """Phase of Tables 2-4: the 'degree' column holds radians, whole turns included; Table 5
    lists minus the absolute value of the wrapped angle (paper README)."""
    wrapped = (np.degrees(p.phase_printed_tables2to4) + 180.0) % 360.0 - 180.0
    return float(-abs(wrapped))


def at(alpha_deg: float, column) -> np.ndarray:
    return np.array([column(p) for p in POINTS if p.alpha_deg == alpha_deg])


def test_embedded_tables_equal_the_shared_transcription() -> None:
    assert load_cfd_points(SHARED_CSV) == POINTS


def test_table5_db_follows_tables2to4_except_the_1hz_misprint() -> None:
    assert len(POINTS) == 25
    assert all(p.mag_db_tables2to4 == pytest.approx(tables2to4_db(p), abs=1e-12) for p in POINTS)
    diffs = {(p.alpha_deg, p.freq_hz): p.mag_db_table5 - tables2to4_db(p) for p in POINTS}
    assert diffs.pop((3.15, 1.0)) == pytest.approx(49.02 - 49.323, abs=1e-3)  # 11.7 N / 0.04 m
    worst = max(diffs, key=lambda key: abs(diffs[key]))
    # physics.md: within 0.03 dB, not the paper README's 0.003 (0.028 dB at 9.15 deg / 32 Hz)
    assert worst == (9.15, 32.0) and diffs[worst] == pytest.approx(0.028, abs=5e-4)


def test_phase_columns_6_and_9_deg_are_swapped_between_tables() -> None:
    for alpha in (3.15, 6.15, 9.15):
        _, _, package = bode_points(POINTS, alpha, "tables2to4")
        np.testing.assert_allclose(package, at(alpha, tables2to4_deg), rtol=0, atol=1e-12)
        _, _, t5 = bode_points(POINTS, alpha, "table5")
        np.testing.assert_array_equal(t5, at(alpha, lambda p: p.phase_deg_table5))
    ph6, ph9 = at(6.15, tables2to4_deg), at(9.15, tables2to4_deg)
    t5_6, t5_9 = at(6.15, lambda p: p.phase_deg_table5), at(9.15, lambda p: p.phase_deg_table5)
    assert np.sum(np.abs(ph6 - t5_9) < 0.05) == 8          # Table 3 phases = Table 5's 9.15 column
    # Table 4 vs Table 5's 6.15 column: equal at 4, 8, 64, 400 Hz, 0.47 deg off at 128 Hz,
    # 5-20 deg off at 16, 32 and 800 Hz (more cells than the paper README lists)
    assert list(np.flatnonzero(np.abs(ph9 - t5_6) < 0.05)) == [0, 1, 4, 6]
    assert list(np.flatnonzero(np.abs(ph9 - t5_6) > 1.0)) == [2, 3, 7]
    assert np.sum(np.abs(ph6 - t5_6) < 0.05) == 0
    ph3, t5_3 = at(3.15, tables2to4_deg), at(3.15, lambda p: p.phase_deg_table5)
    assert list(np.flatnonzero(np.abs(ph3 - t5_3) > 0.05)) == [0, 4]  # 1 Hz (1.57 rad = 89.95) and 32 Hz


@pytest.mark.parametrize("source, gain, phase", [("table5", lambda p: p.mag_db_table5, lambda p: p.phase_deg_table5),
                                                  ("tables2to4", tables2to4_db, tables2to4_deg)])
def test_band_summary_pools_the_residuals_of_all_angles(source, gain, phase) -> None:
    """band_summary against the statistics taken here of CFD minus the Eq. 24 model (the model
    itself is checked against Eq. 24 written out in test_aero)."""
    f = np.array([p.freq_hz for p in POINTS])
    th_db, th_deg = paper_bode(heave_position_frf(WING, f))
    d_db = np.array([gain(p) for p in POINTS]) - th_db
    d_deg = (np.array([phase(p) for p in POINTS]) - th_deg + 180.0) % 360.0 - 180.0
    for band, mask in zip(band_summary(POINTS, WING, source), (f <= 32.0, f >= 64.0)):
        assert band.n_points == mask.sum()
        want = (d_db[mask].mean(), np.sqrt(np.mean(d_db[mask] ** 2)), np.abs(d_db[mask]).max(),
                d_deg[mask].mean(), np.sqrt(np.mean(d_deg[mask] ** 2)), np.abs(d_deg[mask]).max())
        got = (band.mean_db, band.rms_db, band.max_abs_db, band.mean_deg, band.rms_deg, band.max_abs_deg)
        assert got == pytest.approx(want, abs=1e-9), band.band


def test_residuals_are_cfd_minus_theory_and_exact_theodorsen_is_close_to_jones() -> None:
    f, db, deg = residuals(POINTS, WING, 3.15)
    th_db, th_deg = paper_bode(heave_position_frf(WING, f))
    np.testing.assert_array_equal(f, at(3.15, lambda p: p.freq_hz))
    np.testing.assert_allclose(db, at(3.15, lambda p: p.mag_db_table5) - th_db, rtol=0, atol=1e-12)
    np.testing.assert_allclose(deg, at(3.15, lambda p: p.phase_deg_table5) - th_deg, rtol=0, atol=1e-12)
    # exact C(k) instead of Jones: the model moves by at most Jones' own error in C (0.15 dB, 1.3 deg)
    _, db_exact, deg_exact = residuals(POINTS, WING, 3.15, model="exact")
    assert np.max(np.abs(db - db_exact)) < 0.15 and np.max(np.abs(deg - deg_exact)) < 1.3
    assert np.max(np.abs(db - db_exact)) > 0.01   # and the choice does show


def test_steady_cl_recomputed() -> None:
    rows = steady_cl_rows(WING)
    q_c = 0.5 * 1.204 * 50**2 * 0.241
    assert [r.cl_cfd for r in rows] == pytest.approx([245.23 / q_c, 371.05 / q_c, 471.41 / q_c])
    assert [r.cl_wind_tunnel for r in rows] == pytest.approx(
        [0.6966 + 0.6 * (0.7249 - 0.6966), 1.0185 + 0.6 * (1.0392 - 1.0185), 1.2385 + 0.6 * (1.2521 - 1.2385)])
    assert [r.cl_cfd_printed for r in rows] == [0.66, 0.99, 1.26]
    assert all(r.implied_q_Pa > 0.5 * 1.204 * 50**2 for r in rows)  # the printed CL imply a larger q
