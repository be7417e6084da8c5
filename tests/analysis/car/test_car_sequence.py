"""A 7-post test sequence (heave, pitch, roll sweeps one after the other, as the demo runs them)
analysed test by test, and two such runs (steady map only / transient aero) compared mode by mode.

Independent references: each test's window against the drive written here (which rows each
mode moves); the per-test grip and platform figures against ``run_car_loop`` run afresh
over the same rows (numpy std, no analysis code); the identified modes of both runs against
the physics core's modes of each run's rig loop (``car_loop_ss``: the sampled car with its
loaders, what the graph runs), and their shift against the core's shift.
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.analysis.car import analyse_car_run
from aero_rig_nodes.analysis.car.report import differences, run_summary
from aero_rig_nodes.physics.rigtest import MODE_SIGNS
from aero_rig_nodes.physics import equivalent_modes
from aero_rig_nodes.physics.vehicle import (DiscreteCar, LoaderModel, car_loop_ss, loop_labels, run_car_loop,
                                            static_tire_load_N)

from analysis.car.car_lockstep import config_of, lockstep_run, log_sweep, mode_drive
from analysis.car.car_runs import DT_S, record_of

pytestmark = pytest.mark.slow  # ROS-free; long for the quick loop

CAR = "f4_single_seater"
SEQUENCE = ("heave", "pitch", "roll")
CORNERS = ("FL", "FR", "RL", "RR")


def _drive():
    """Each mode: 2 mm log sweep 1-20 Hz over 12 s, 1 s of rest before and 2 s after (so the
    next test's lead-in and this one's ring-down share the rest)."""
    parts, rows = [], {}
    for mode in SEQUENCE:
        x, v = log_sweep(DT_S, 0.002, 1.0, 20.0, 12.0, rest_s=1.0, tail_s=2.0)
        road, vel = mode_drive(MODE_SIGNS[mode], x, v)
        start = sum(p[0].shape[0] for p in parts)
        moving = np.flatnonzero(np.any(road != 0.0, axis=1))
        rows[mode] = (start + moving[0], start + moving[-1])
        parts.append((road, vel))
    return np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts]), rows


@pytest.fixture(scope="module")
def runs():
    params, config = config_of(CAR)
    road, vel, moving = _drive()
    out = {}
    for aero in ("steady", "transient"):
        run = lockstep_run(config, road, DT_S, road_vel_mps=vel, aero_model=aero)
        analysis = analyse_car_run(record_of(run, aero), aero, params)
        car = config.with_aero(aero)
        loop = run_car_loop(DiscreteCar(car, DT_S), [LoaderModel(j, car, DT_S) for j in range(3)], road,
                            road_vel_mps=vel)
        rows = np.vstack([np.zeros((1, loop.shape[1])), loop[:-1]])    # record row k: the car at t_k
        out[aero] = (run, analysis, rows, loop_labels(car), car)
    return out, moving


def _rig_modes(car) -> list[tuple[float, float]]:
    """(Hz, damping ratio) of the rig loop's oscillatory poles (z = 0: the loop's pure delays)."""
    z = np.linalg.eigvals(np.asarray(car_loop_ss(car, DT_S).A))
    return equivalent_modes(z[np.abs(z) > 1e-12], DT_S)


def _nearest(rig: list[tuple[float, float]], freq_hz: float) -> tuple[float, float]:
    return min(rig, key=lambda fz: abs(fz[0] - freq_hz))


def test_each_sweep_is_its_own_test_and_no_window_reaches_into_another(runs) -> None:
    out, moving = runs
    _run, analysis, *_ = out["transient"]
    tests = analysis.tests
    assert [t.modes for t in tests] == [(m,) for m in SEQUENCE]
    assert all(t.shape == "single mode" for t in tests)
    t0 = analysis.record.time_s[0]
    for test, mode in zip(tests, SEQUENCE):
        first, last = moving[mode]
        k0 = int(round(t0 / DT_S))                  # record row r is drive row r + k0
        start, stop = test.start + k0, test.stop + k0
        assert start <= first and last < stop, mode                      # the whole move is inside
        for other in SEQUENCE:
            if other != mode:
                f, l = moving[other]
                assert stop <= f or start > l, (mode, other)             # none of another's move


def test_per_test_grip_and_platform_are_the_loop_over_that_window(runs) -> None:
    out, _moving = runs
    for aero, (_run, analysis, rows, labels, car) in out.items():
        k0 = int(round(analysis.record.time_s[0] / DT_S))
        for test, mode in zip(analysis.tests, SEQUENCE):
            window = slice(test.start + k0, test.stop + k0)
            by = analysis.by_mode[mode]
            for c, name in enumerate(CORNERS):
                cpl = rows[window, labels.index(f"tire_load_change_N[{name}]")] + static_tire_load_N(car)[c]
                assert by["grip"][name].load_variation_rms_N == pytest.approx(np.std(cpl), rel=1e-9), (aero, mode)
            for i, axle in enumerate(("front", "rear")):
                h = car.trim_ride_height_m[i] + rows[window, labels.index(f"ride_height_change_m[{axle}]")]
                assert by["ride_height"][axle].rms_m == pytest.approx(np.std(h), rel=1e-9, abs=1e-12)
            assert by["body"].pitch_rms_rad == pytest.approx(np.std(rows[window, labels.index("pitch_rad")]),
                                                             rel=1e-9, abs=1e-15)


def test_mode_by_mode_comparison_against_the_core(runs) -> None:
    """Each mode's change steady -> transient: CPL variation from the loop's rows, the identified
    modes against each run's car (the core's modes), and their shift against the core's shift."""
    out, _moving = runs
    summaries = {aero: run_summary(out[aero][1]) for aero in out}
    diff = differences(summaries["steady"], summaries["transient"])
    assert list(diff["by_mode"]) == list(SEQUENCE)
    core = {aero: _rig_modes(out[aero][4]) for aero in out}
    for mode in SEQUENCE:
        d = diff["by_mode"][mode]
        for c, name in enumerate(CORNERS):
            std = []
            for aero in ("steady", "transient"):
                _run, analysis, rows, labels, car = out[aero]
                k0 = int(round(analysis.record.time_s[0] / DT_S))
                test = analysis.tests[SEQUENCE.index(mode)]
                std.append(np.std(rows[test.start + k0:test.stop + k0, labels.index(f"tire_load_change_N[{name}]")]))
            assert d["cpl_rms_pct"][name] == pytest.approx(100 * (std[1] / std[0] - 1), abs=1e-6)
        for label, shift in d["modes"].items():
            (fa, fb), (za, zb) = shift["freq_hz"], shift["damping_ratio"]
            (fma, zma), (fmb, zmb) = _nearest(core["steady"], fa), _nearest(core["transient"], fb)
            assert fa == pytest.approx(fma, rel=0.005) and fb == pytest.approx(fmb, rel=0.005), (mode, label)
            # a 12 s sweep fits the damping ratio to ~0.007 (a 24 s one to ~0.005)
            assert abs(za - zma) < 0.01 and abs(zb - zmb) < 0.01, (mode, label)
            # the shift transient aero makes, as the core has it, to a third of the core's own shift
            model_shift = zmb - zma
            assert (zb - za) == pytest.approx(model_shift, abs=max(abs(model_shift) / 3, 1e-3)), (mode, label)
    # heave and pitch sweeps show the heave and pitch modes, the roll sweep the roll mode
    assert {"heave", "pitch"} <= set(diff["by_mode"]["heave"]["modes"])
    assert {"heave", "pitch"} <= set(diff["by_mode"]["pitch"]["modes"])
    assert "roll" in diff["by_mode"]["roll"]["modes"]


def test_a_constant_velocity_sweep_is_excited_over_its_whole_band() -> None:
    """The rig's usual sweep (0.1 m/s, displacement capped at 5 mm: 29 dB less displacement
    PSD at 20 Hz than at 1 Hz) built by the rig's own test description: the FRF's band runs
    to the sweep's top, so the 9.4 Hz roll mode is in it and identified at the rig loop's."""
    from aero_rig_nodes.physics.rigtest import TestDrive, parse_sequence
    params, config = config_of(CAR)
    drive = TestDrive(parse_sequence("roll rest duration_s=1; roll sweep_log f0_hz=1 f1_hz=20 velocity_mps=0.1 "
                                     "max_amplitude_m=0.005 taper_s=0.5 duration_s=12; roll rest duration_s=2"))
    t = np.arange(15_000) * DT_S
    road = drive.posts(t)                                   # (n, 4), FL FR RL RR
    vel = np.gradient(road, DT_S, axis=0)
    run = lockstep_run(config, road, DT_S, road_vel_mps=vel, aero_model="transient")
    analysis = analyse_car_run(record_of(run, "velocity sweep"), "transient", params)
    frf = analysis.frf["roll"]
    lo, hi = frf.excited_band_hz
    assert lo < 1.2 and hi > 18.0, (lo, hi)
    (roll,) = [m for m in frf.matches if m.label == "roll"]
    rig_f, rig_z = _nearest(_rig_modes(config.with_aero("transient")), 9.4)
    assert roll.identified_freq_hz == pytest.approx(rig_f, rel=0.005)
    assert abs(roll.identified_damping_ratio - rig_z) < 0.01
