"""FRFs per test mode from lockstep 7-post "bags", against independent computations.

* The measured H1 (band-averaged whole-record spectra) matches the rig's sampled loop
  within 0.15 dB / 1 deg wherever the coherence is at least 0.99 and the input is excited:
  f4_single_seater and paper_corners, heave/pitch/roll sweeps, with transient aero,
  quasi-steady aero (the rig without transient aero), the steady map alone and without aero.
* The rig model itself (``CarModel.rig_frf``) is checked against the physics core's loop
  in the time domain: steady sines through ``simulate_car_loop`` (vectorised, not the
  streaming objects the "bags" came from), fitted with ``bode.fit_sine``.
* The continuous car overlay is ``physics.vehicle.frf`` of ``car_ss`` delayed by half a
  tick for an output without feedthrough, written out here.
* The identified natural frequencies are within 2 % of ``physics.vehicle.modes`` of the
  car, computed here; a wrong car is told apart (the comparison can fail).
* Four posts at once (independent random): the multiple-input estimate per mode.
"""
from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
import pytest

from aero_rig_nodes.analysis.bode import db, fit_sine
from aero_rig_nodes.analysis.car import CarModel, find_tests, mode_frfs
from aero_rig_nodes.physics.vehicle import (CarParams, VehicleConfig, car_ss, frf, loop_labels, modes,
                                            simulate_car_loop)

from analysis.car.car_runs import DT_S, MODE_SIGNS, model_of, random_run, record_of, sweep_run

# ROS-free; long for the quick loop. One worker for the module: its tests share the cached
# lockstep runs (``car_runs``: 1.7 s a sweep, 4.5 s a random run), which another worker would redo.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("car_frf")]

F4, PAPER = "f4_single_seater", "paper_corners"
MAX_DB, MAX_DEG, MIN_COHERENCE = 0.15, 1.0, 0.99
CASES = [(F4, "pitch", "transient"), (F4, "heave", "transient"), (F4, "roll", "transient"),
         (F4, "pitch", "quasi_steady"), (F4, "pitch", "steady"), (F4, "pitch", "none"), (PAPER, "heave", "transient"),
         (PAPER, "pitch", "transient")]
# The car's modes each test must find (by the car's symmetry and the model's mode shapes).
EXPECTED = {(F4, "pitch"): {"heave", "pitch"}, (F4, "heave"): {"heave", "pitch"}, (F4, "roll"): {"roll"},
            (PAPER, "heave"): {"heave", "pitch"}, (PAPER, "pitch"): {"heave", "pitch"}}
CPL = [f"tire_load_N[{c}]" for c in ("FL", "FR", "RL", "RR")]
OUTPUTS = {"heave": ["heave_m", "pitch_rad", "front_ride_height_m", "rear_ride_height_m", *CPL],
           "pitch": ["heave_m", "pitch_rad", "front_ride_height_m", "rear_ride_height_m", *CPL],
           "roll": ["roll_rad", *CPL]}


@lru_cache(maxsize=None)
def _analysed(car: str, mode: str, aero: str):
    run = sweep_run(car, mode, aero)
    record, model = record_of(run), model_of(run)
    frfs, notes = mode_frfs(record, model, find_tests(record), min_coherence=MIN_COHERENCE)
    assert notes == [] and list(frfs) == [mode]
    return run, record, model, frfs[mode]


@pytest.mark.parametrize("car, mode, aero", CASES)
def test_measured_frfs_match_the_rig_loop_model(car, mode, aero):
    _, _, _, result = _analysed(car, mode, aero)
    expected = OUTPUTS[mode] if not (car == PAPER and mode == "heave") else \
        ["heave_m", "front_ride_height_m", "rear_ride_height_m", *CPL]
    if car == PAPER and mode == "pitch":
        expected = ["pitch_rad", "front_ride_height_m", "rear_ride_height_m", *CPL]
    assert sorted(result.bode) == sorted(expected)       # what the mode cannot move is left out
    lo, hi = result.excited_band_hz
    assert lo < 1.1 and hi > 19.0                          # the sweep's band, nothing beyond it
    for output, cmp in result.compare_rig.items():
        assert cmp["n"] >= 90, (output, cmp)
        assert cmp["max_abs_db"] <= MAX_DB and cmp["max_abs_deg"] <= MAX_DEG, (output, cmp["text"])
        assert cmp["f_min_hz"] < 2.0 and cmp["f_max_hz"] > 18.0  # the coherence excludes little


@pytest.mark.parametrize("car, mode", [(F4, "pitch"), (F4, "roll"), (PAPER, "heave")])
def test_the_rig_model_is_the_lockstep_loop_in_the_time_domain(car, mode):
    """Steady sines through ``simulate_car_loop``: row k of the record is loop row k-1, input r_k."""
    run = sweep_run(car, mode, "transient")
    model = model_of(run)
    outputs = [o for o in OUTPUTS[mode] if not (car == PAPER and o == "pitch_rad")]   # decoupled: no pitch
    labels = loop_labels(run.config)
    columns = {"heave_m": "heave_m", "pitch_rad": "pitch_rad", "roll_rad": "roll_rad",
               "front_ride_height_m": "ride_height_change_m[front]", "rear_ride_height_m": "ride_height_change_m[rear]",
               **{c: "tire_load_change_N" + c[len("tire_load_N"):] for c in CPL}}
    for f in (1.5, 3.5, 4.5, 9.4, 16.0):
        n = int(round((4.0 + 8.0 / f) / DT_S))
        t = np.arange(n) * DT_S
        u, du = 0.001 * np.sin(2 * np.pi * f * t), 0.002 * np.pi * f * np.cos(2 * np.pi * f * t)
        signs = np.asarray(MODE_SIGNS[mode])
        y = simulate_car_loop(run.config, u[:, None] * signs, DT_S, road_vel_mps=du[:, None] * signs)
        rec = np.vstack([np.zeros((1, y.shape[1])), y[:-1]])           # the car at t_k
        fit = slice(n - int(round(8.0 / f / DT_S)), n)                  # the last 8 periods, steady
        fu = fit_sine(t[fit], u[fit], f)
        h_model = model.rig_frf(mode, outputs, [f])[:, 0]
        for i, o in enumerate(outputs):
            fy = fit_sine(t[fit], rec[fit, labels.index(columns[o])], f)
            h_time = fy.amplitude / fu.amplitude * np.exp(1j * (fy.phase_rad - fu.phase_rad))
            ratio = h_time / h_model[i]
            assert abs(db(ratio)) < 1e-4 and abs(np.degrees(np.angle(ratio))) < 1e-3, (f, o, h_time, h_model[i])


def test_the_car_overlay_is_the_continuous_car_half_a_tick_late():
    run = sweep_run(F4, "pitch", "transient")
    model = model_of(run)
    f = np.linspace(0.5, 30.0, 40)
    sys = car_ss(run.config, "transient")
    posts = [f"road_m[{c}]" for c in ("FL", "FR", "RL", "RR")]
    vel = [f"road_vel_mps[{c}]" for c in ("FL", "FR", "RL", "RR")]
    h = frf(sys, posts + vel, ["heave_m", "pitch_rad"], f)
    signs = np.asarray(MODE_SIGNS["pitch"])
    jw = 2j * np.pi * f
    direct = (np.einsum("c,ocf->of", signs, h[:, :4]) + jw * np.einsum("c,ocf->of", signs, h[:, 4:])) \
        * np.exp(-jw * DT_S / 2)
    np.testing.assert_allclose(model.car_frf("pitch", ["heave_m", "pitch_rad"], f), direct, rtol=1e-10)


@pytest.mark.parametrize("car, mode, aero", CASES)
def test_identified_modes_are_within_2_percent_of_the_cars(car, mode, aero):
    run, _, _, result = _analysed(car, mode, aero)
    cfg = run.config.with_aero(aero)
    car_modes: dict = {}
    for m in modes(car_ss(cfg, "none" if aero == "none" else "transient"), cfg):
        if m.oscillatory and m.label not in car_modes:      # the lowest of a label: the body mode
            car_modes[m.label] = m
    found = {m.label: m for m in result.matches}
    assert EXPECTED[(car, mode)] <= set(found), found
    for label in EXPECTED[(car, mode)]:
        match = found[label]
        assert match.model_freq_hz == pytest.approx(car_modes[label].freq_hz, rel=1e-9)
        assert match.identified_freq_hz is not None, match
        assert abs(match.identified_freq_hz / car_modes[label].freq_hz - 1.0) < 0.02, match
        assert abs(match.identified_damping_ratio - car_modes[label].damping_ratio) < 0.02, match


def test_a_wrong_car_is_told_apart():
    """The analysis against a car with 10 % stiffer front springs: the comparison fails as it should."""
    run = sweep_run(F4, "pitch", "transient")
    record = record_of(run)
    params = CarParams.named(F4)
    stiffer = dataclasses.replace(params, front_axle=dataclasses.replace(
        params.front_axle, spring_rate_Npm=1.1 * params.front_axle.spring_rate_Npm))
    wrong = CarModel.for_run(VehicleConfig.from_car_params(stiffer), aero_loaders=True, dt_s=DT_S)
    frfs, _ = mode_frfs(record, wrong, find_tests(record))
    compare = frfs["pitch"].compare_rig.values()
    assert max(c["max_abs_db"] for c in compare) > 3 * MAX_DB and max(c["max_abs_deg"] for c in compare) > 5 * MAX_DEG
    right = {m.label: m for m in _analysed(F4, "pitch", "transient")[3].matches}
    for label, match in {m.label: m for m in frfs["pitch"].matches}.items():
        # the right car within 0.3 %; the wrong car's modes 1.3 % (heave) and 1.8 % (pitch) away
        assert abs(right[label].freq_error_pct) < 0.3 and abs(match.freq_error_pct) > 1.0, (match, right[label])


@pytest.mark.parametrize("car, f_min_hz", [(PAPER, 0.0), (F4, 2.0)])
def test_four_posts_at_once_multiple_inputs(car, f_min_hz):
    """Independent random posts: every mode's FRF from one window with four inputs.

    f4_single_seater's aero map is quadratic in ride height: under random platform motion
    the rig's low-frequency aero stiffness moves away from the map's slope at trim (up to
    1 dB / 2 deg below 1.5 Hz, smooth and coherent, so the coherence cannot flag it); the
    linear paper_corners map has no such effect and is checked over the whole band.
    """
    run = random_run(car)
    record, model = record_of(run), model_of(run)
    tests = find_tests(record)
    assert len(tests) == 1 and tests[0].shape == "multiple modes" and len(tests[0].modes) == 4
    frfs, notes = mode_frfs(record, model, tests)
    assert notes == [] and set(frfs) == {"heave", "pitch", "roll", "warp"}
    for mode, result in frfs.items():
        assert len(result.inputs) == 4
        for output, b in result.bode.items():
            used = b.excited(-20.0, margin_bins=1) & (b.coherence >= MIN_COHERENCE) & (b.freq_hz >= f_min_hz) \
                & (b.freq_hz <= result.excited_band_hz[1])
            assert used.sum() >= 40, (mode, output)
            cmp = b.select(used).compare(result.rig_model[output][used])
            assert cmp.max_abs_db <= MAX_DB and cmp.max_abs_deg <= MAX_DEG, (mode, output, cmp.summary())
