"""Metrics against closed forms: sines, a second-order step, a tyre load that lifts off."""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.analysis import (AnalysisError, InsufficientDataError, MeasuredRecord, aero_metrics,
                                     grip_metrics, ride_metrics, step_metrics_of, total_tire_load_N)
from aero_rig_nodes.physics import RigParams

FS = 1000.0
F_HZ = 4.0
N = int(5 * FS)  # 20 whole periods of 4 Hz
RIG = RigParams.paper()
WEIGHT_N = RIG.gravity_mps2 * (RIG.quarter_car.sprung_mass_kg + RIG.quarter_car.unsprung_mass_kg)


def _record(**channels) -> MeasuredRecord:
    t = np.arange(N) / FS
    base = {"road_m": np.zeros(N), "sprung_m": np.zeros(N), "unsprung_m": np.zeros(N)}
    return MeasuredRecord(t, {**base, **{k: v(t) if callable(v) else v for k, v in channels.items()}}, "synthetic")


def _sine(amplitude: float, phase: float = 0.0, mean: float = 0.0):
    return lambda t: mean + amplitude * np.sin(2 * np.pi * F_HZ * t + phase)


def test_ride_metrics_of_sines_are_their_closed_forms():
    a, b, phi = 3e-3, 2e-3, 1.1
    rec = _record(sprung_m=_sine(a, mean=0.05), unsprung_m=_sine(b, phi, mean=0.01), sprung_acc_mps2=_sine(2.5))
    m = ride_metrics(rec)
    assert m.sprung_rms_m == pytest.approx(a / np.sqrt(2), rel=1e-9)  # about the mean: the 50 mm offset is out
    assert m.sprung_peak_to_peak_m == pytest.approx(2 * a, rel=2e-4)
    assert m.sprung_acc_rms_mps2 == pytest.approx(2.5 / np.sqrt(2), rel=1e-9)
    # compression = unsprung - sprung = a sine of amplitude |b e^{j phi} - a|
    c_amp = abs(b * np.exp(1j * phi) - a)
    assert m.suspension_travel_used_m == pytest.approx(2 * c_amp, rel=2e-4)
    c0 = b * np.sin(phi)  # compression at t = 0 (deviation reference), minus the mean offsets
    assert m.suspension_max_compression_m == pytest.approx(c_amp - c0, abs=2e-4 * c_amp)
    assert m.suspension_max_extension_m == pytest.approx(c_amp + c0, abs=2e-4 * c_amp)


def test_ride_metrics_without_acceleration_give_nan():
    assert np.isnan(ride_metrics(_record(sprung_m=_sine(1e-3))).sprung_acc_rms_mps2)


def test_grip_metrics_of_a_sine_load_are_their_closed_forms():
    """Total load W + D + F sin: RMS F/sqrt2, DLC over the static W + D, P(sin < x) = 1/2 + asin(x)/pi."""
    downforce, amp = 245.0, 200.0
    rec = _record(tire_force_N=_sine(amp, mean=downforce), aero_force_N=np.full(N, downforce))
    static = WEIGHT_N + downforce
    g = grip_metrics(rec, RIG, threshold_fraction=0.8)
    assert g.static_load_N == pytest.approx(static, rel=1e-12)
    assert g.load_variation_rms_N == pytest.approx(amp / np.sqrt(2), rel=1e-9)
    assert g.dynamic_load_coefficient == pytest.approx(amp / np.sqrt(2) / static, rel=1e-9)
    assert g.min_load_N == pytest.approx(static - amp, abs=amp * 1e-4)
    assert g.max_load_N == pytest.approx(static + amp, abs=amp * 1e-4)
    x = (0.8 * static - static) / amp
    assert g.time_below_threshold_fraction == pytest.approx(0.5 + np.arcsin(x) / np.pi, abs=2 / (FS / F_HZ))
    assert g.lift_off_fraction == 0.0 and g.lift_off_events == 0


def test_lift_off_fraction_and_events_of_a_load_that_goes_negative_once_a_period():
    amp = 1.5 * WEIGHT_N
    rec = _record(tire_force_N=_sine(amp, phase=0.3))  # no aero: static = weight
    g = grip_metrics(rec, RIG)
    assert g.static_load_N == pytest.approx(WEIGHT_N)
    assert g.lift_off_fraction == pytest.approx(0.5 + np.arcsin(-WEIGHT_N / amp) / np.pi, abs=2 / (FS / F_HZ))
    assert g.lift_off_events == 20  # one per period
    assert g.min_load_N < 0
    np.testing.assert_allclose(total_tire_load_N(rec, RIG), WEIGHT_N + rec["tire_force_N"])


def test_grip_metrics_need_the_tyre_load_and_a_sane_threshold():
    with pytest.raises(AnalysisError, match="synthetic: no tire_force_N"):
        grip_metrics(_record(), RIG)
    with pytest.raises(AnalysisError, match="threshold_fraction"):
        grip_metrics(_record(tire_force_N=np.zeros(N)), RIG, threshold_fraction=1.5)


def test_aero_metrics():
    rec = _record(aero_force_N=_sine(12.0, mean=245.0))
    m = aero_metrics(rec)
    assert m.mean_N == pytest.approx(245.0) and m.variation_rms_N == pytest.approx(12 / np.sqrt(2), rel=1e-9)
    assert m.peak_to_peak_N == pytest.approx(24.0, rel=2e-4)
    assert m.relative_variation == pytest.approx(12 / np.sqrt(2) / 245.0, rel=1e-9)
    assert aero_metrics(_record()) is None


def test_step_metrics_of_a_second_order_step_are_its_closed_forms():
    """y = 1 - e^{-zeta wn t} (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t): peak 1 + exp(-pi zeta / sqrt(1 -
    zeta^2)) at pi / wd, peaks 2 pi / wd apart; the road step sits at 0.2 s, the car 50 mm up already."""
    zeta, wn, step = 0.25, 2 * np.pi * 3.0, 0.01
    wd = wn * np.sqrt(1 - zeta**2)
    t = np.arange(N) / FS
    k0 = 200
    ts = np.clip(t - t[k0], 0.0, None)
    y = step * (1 - np.exp(-zeta * wn * ts) * (np.cos(wd * ts) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * ts)))
    road = np.where(np.arange(N) >= k0, step, 0.0)
    rec = MeasuredRecord(t, {"road_m": road + 0.003, "sprung_m": y + 0.05, "unsprung_m": road.copy()}, "synthetic")
    m = step_metrics_of(rec, "sprung_m")
    assert m.initial == 0.0 and m.final == pytest.approx(step)
    assert m.peak == pytest.approx(step * (1 + np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))), rel=2e-4)
    assert m.time_to_peak_s == pytest.approx(np.pi / wd, abs=1e-4)
    assert m.period_between_peaks_s == pytest.approx(2 * np.pi / wd, abs=1e-4)
    assert m.overshoot_pct == pytest.approx(100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)), rel=1e-3)
    tire = step_metrics_of(rec, "tire_compression_m")  # road - unsprung: 0 throughout here
    assert tire.peak == pytest.approx(0.0, abs=1e-15)


def test_step_metrics_need_a_step_with_a_sample_before_it():
    t = np.arange(N) / FS
    flat = MeasuredRecord(t, {"road_m": np.zeros(N), "sprung_m": np.zeros(N), "unsprung_m": np.zeros(N)}, "x")
    with pytest.raises(InsufficientDataError, match="no road step"):
        step_metrics_of(flat)
    early = MeasuredRecord(t, {"road_m": np.full(N, 0.01), "sprung_m": np.zeros(N), "unsprung_m": np.zeros(N)}, "x")
    early.channels["road_m"][0] = 0.0
    step_metrics_of(early)  # the step at sample 1: sample 0 is the state before it
    early.channels["road_m"][0] = 0.01
    early.channels["road_m"][-1] = 0.0
    with pytest.raises(InsufficientDataError):
        step_metrics_of(early)
