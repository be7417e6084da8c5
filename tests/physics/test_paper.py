"""The paper's tables: transcription facts and CFD against Theodorsen, with the real residuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aero_rig_nodes.physics import RigParams
from aero_rig_nodes.physics.paper import band_summary, bode_points, load_cfd_points, residuals, steady_cl_rows

WING = RigParams.paper().wing
POINTS = load_cfd_points()
SHARED_CSV = Path(__file__).resolve().parents[3] / "shared" / "paper" / "cfd_heave_tables.csv"


@pytest.mark.skipif(not SHARED_CSV.is_file(), reason="shared paper folder not present")
def test_embedded_tables_equal_the_shared_transcription() -> None:
    assert load_cfd_points(SHARED_CSV) == POINTS


def test_table5_db_follows_tables2to4_except_the_1hz_misprint() -> None:
    assert len(POINTS) == 25
    diffs = {(p.alpha_deg, p.freq_hz): p.mag_db_table5 - p.mag_db_tables2to4 for p in POINTS}
    assert diffs.pop((3.15, 1.0)) == pytest.approx(49.02 - 49.323, abs=1e-3)
    assert max(abs(d) for d in diffs.values()) < 0.03  # largest 0.028 dB (9.15 deg, 32 Hz)


def test_phase_columns_6_and_9_deg_are_swapped_between_tables() -> None:
    f6, _, ph6 = bode_points(POINTS, 6.15, "tables2to4")
    f9, _, ph9 = bode_points(POINTS, 9.15, "tables2to4")
    _, _, t5_6 = bode_points(POINTS, 6.15, "table5")
    _, _, t5_9 = bode_points(POINTS, 9.15, "table5")
    assert np.sum(np.abs(ph6 - t5_9) < 0.05) == 8          # Table 3 phases = Table 5's 9.15 column
    # Table 4 vs Table 5's 6.15 column: equal at 4, 8, 64, 400 Hz, 0.47 deg off at 128 Hz,
    # 5-20 deg off at 16, 32 and 800 Hz (more cells than the paper README lists)
    assert list(np.flatnonzero(np.abs(ph9 - t5_6) < 0.05)) == [0, 1, 4, 6]
    assert list(np.flatnonzero(np.abs(ph9 - t5_6) > 1.0)) == [2, 3, 7]
    assert np.sum(np.abs(ph6 - t5_6) < 0.05) == 0
    _, _, ph3 = bode_points(POINTS, 3.15, "tables2to4")
    _, _, t5_3 = bode_points(POINTS, 3.15, "table5")
    assert np.sum(np.abs(ph3 - t5_3) > 0.05) == 2          # 1 Hz (1.57 rad = 89.95) and 32 Hz


def test_table5_against_theodorsen_by_band() -> None:
    """The paper says the CFD magnitudes lie 'exactly on the curve'; they are within 1 dB (<= 32 Hz)."""
    low, high = band_summary(POINTS, WING, "table5")
    assert low.n_points == 13 and high.n_points == 12
    assert 0.9 < low.max_abs_db <= 1.0          # 0.98 dB at 9.15 deg / 4 Hz
    assert high.max_abs_db <= 0.75 and high.mean_db < 0   # CFD a little below theory at high f
    assert low.max_abs_deg <= 10.0              # 9.1 deg
    assert 19.0 < high.max_abs_deg <= 21.0      # 20.2 deg at 128 Hz: the phase is where they disagree


def test_residuals_wrap_and_exact_theodorsen_close_to_jones() -> None:
    f, db, deg = residuals(POINTS, WING, 3.15)
    assert f.size == 9 and np.all(np.abs(deg) < 180)
    _, db_exact, deg_exact = residuals(POINTS, WING, 3.15, model="exact")
    assert np.max(np.abs(db - db_exact)) < 0.15 and np.max(np.abs(deg - deg_exact)) < 1.5


def test_steady_cl_recomputed() -> None:
    rows = steady_cl_rows(WING)
    q_c = 0.5 * 1.204 * 50**2 * 0.241
    assert [r.cl_cfd for r in rows] == pytest.approx([245.23 / q_c, 371.05 / q_c, 471.41 / q_c])
    assert [r.cl_wind_tunnel for r in rows] == pytest.approx(
        [0.6966 + 0.6 * (0.7249 - 0.6966), 1.0185 + 0.6 * (1.0392 - 1.0185), 1.2385 + 0.6 * (1.2521 - 1.2385)])
    assert [r.cl_cfd_printed for r in rows] == [0.66, 0.99, 1.26]
    assert all(r.implied_q_Pa > 0.5 * 1.204 * 50**2 for r in rows)  # the printed CL imply a larger q
