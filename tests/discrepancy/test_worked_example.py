"""The discrepancy worked example of docs/results.md, run as it is run there (~20 s).

``write_example`` puts a bump stop (gap 6 mm, 20 kN/m) and ground effect (600 N/m) into the
paper's car, plus white sensor noise; the CLI identifies them from the CSV alone. Checked:

* the effects found against the truth put in, at the precision docs/results.md prints them
  (600.11 N/m, 5.9998 mm, 20,005 N/m: within 0.15 N/m, 1 um, 8 N/m), and the truth inside
  the reported 99 % intervals;
* the held-out NRMSE after the fit against the noise alone: a right model leaves the sensor
  noise, so RMS = sigma to within the scatter of an RMS of N white samples (1/sqrt(2N));
* the held-out NRMSE and RMS before (the nominal model) against the nominal simulated here with
  python-control (its continuous-time response, the road joined by lines between samples) from
  the static sag worked out by hand, not through the identification's simulator, and the
  figures of docs/results.md.
"""
from __future__ import annotations

import json

import control
import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from aero_rig_nodes.analysis.measured import load_csv
from aero_rig_nodes.cli.discrepancy import EXAMPLE_EFFECTS, EXAMPLE_NOISE, main, write_example
from aero_rig_nodes.physics import RigParams, added_mass_kg, quarter_car_ss
from aero_rig_nodes.physics.effects import load_model

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]

TRUTH_GROUND_EFFECT_NPM = 600.0
TRUTH_BUMP_GAP_M, TRUTH_BUMP_STIFFNESS_NPM = 0.006, 20000.0
# docs/results.md: 'noise sigma' column (what write_example adds)
NOISE_SIGMA = {"sprung_m": 50e-6, "unsprung_m": 50e-6, "tire_force_N": 3.0, "aero_force_N": 0.5}
CHANNEL_COLUMN = {"sprung": "sprung_m", "unsprung": "unsprung_m", "tire_load": "tire_force_N",
                  "aero_force": "aero_force_N"}
# docs/results.md table, held-out part of the record: NRMSE and RMS of the nominal model
RESULTS_BEFORE_NRMSE = {"sprung": 0.2001, "unsprung": 0.0605, "tire_load": 0.1449, "aero_force": 0.8990}
RESULTS_BEFORE_RMS = {"sprung": (3.576e-3, 0.5e-6), "unsprung": (1.010e-3, 0.5e-6), "tire_load": (15.46, 0.005),
                     "aero_force": (10.45, 0.005)}  # (value, half a unit of the printed digit)


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    """(measured record, JSON report, corrected params path) of the two commands of docs/results.md."""
    base = tmp_path_factory.mktemp("worked_example")
    csv, report, params = base / "example.csv", base / "example.json", base / "corrected.yaml"
    write_example(csv)
    assert main([str(csv), "--json", str(report), "--params-out", str(params), "--quiet"]) == 0
    return load_csv(csv), json.loads(report.read_text()), params


def holdout_mask(record, data) -> np.ndarray:
    start_s, _end = data["segments"]["holdout_s"]
    return record.time_s >= start_s - 0.5 * record.dt_s


def test_the_example_holds_the_readme_truth_and_nothing_names_it(example) -> None:
    record, _data, _params = example
    assert EXAMPLE_EFFECTS == {"bump_stop": {"gap_m": TRUTH_BUMP_GAP_M, "stiffness_Npm": TRUTH_BUMP_STIFFNESS_NPM},
                               "ground_effect": {"aero_stiffness_Npm": TRUTH_GROUND_EFFECT_NPM}}
    assert EXAMPLE_NOISE == NOISE_SIGMA
    assert set(record.channels) == {"road_m", *NOISE_SIGMA}   # the CSV contract's columns only
    assert record.rate_hz == pytest.approx(1000.0) and len(record) == 40_000


def test_effects_found_are_the_truth_at_the_readme_precision(example) -> None:
    _record, data, params = example
    assert data["status"] == "effects found"
    found = {e["name"]: (e["parameters"], e["stderr"]) for e in data["effects"]}
    assert set(found) == {"ground_effect", "bump_stop"}
    (ground, ground_se), (bump, bump_se) = found["ground_effect"], found["bump_stop"]
    assert abs(ground["aero_stiffness_Npm"] - TRUTH_GROUND_EFFECT_NPM) < 0.15       # docs/results.md 600.11
    assert abs(bump["gap_m"] - TRUTH_BUMP_GAP_M) < 1e-6                              # docs/results.md 5.9998 mm
    assert abs(bump["stiffness_Npm"] - TRUTH_BUMP_STIFFNESS_NPM) < 8.0              # docs/results.md 20,005
    ci = {e["name"]: e["ci99"] for e in data["effects"]}
    for name, param, truth in [("ground_effect", "aero_stiffness_Npm", TRUTH_GROUND_EFFECT_NPM),
                               ("bump_stop", "gap_m", TRUTH_BUMP_GAP_M),
                               ("bump_stop", "stiffness_Npm", TRUTH_BUMP_STIFFNESS_NPM)]:
        lo, hi = ci[name][param]
        assert lo < truth < hi, (name, param, lo, hi)
    assert 0 < bump_se["gap_m"] and ground_se["aero_stiffness_Npm"] == pytest.approx(0.10, abs=0.005)  # docs/results.md 0.10
    # the corrected params file carries what was found, for the rig nodes to load
    _rig, effects = load_model(params)
    assert effects.params("ground_effect")["aero_stiffness_Npm"] == pytest.approx(ground["aero_stiffness_Npm"])
    assert effects.params("bump_stop")["gap_m"] == pytest.approx(bump["gap_m"])


def test_held_out_error_after_the_fit_is_the_sensor_noise(example) -> None:
    """NRMSE = RMS / std(measured) on the held-out part; a right model leaves RMS = sigma, and an
    RMS of N white samples scatters by sigma / sqrt(2 N) (4 of those allowed, 2.3 % here)."""
    record, data, _params = example
    hold = holdout_mask(record, data)
    scatter = 4.0 / np.sqrt(2.0 * hold.sum())
    for channel, column in CHANNEL_COLUMN.items():
        expected = NOISE_SIGMA[column] / np.std(record[column][hold])
        nrmse = data["final"]["holdout"]["nrmse"][channel]
        assert expected * (1 - scatter) < nrmse < expected * (1 + scatter), channel
        rms = data["final"]["holdout"]["rms"][channel]
        assert NOISE_SIGMA[column] * (1 - scatter) < rms < NOISE_SIGMA[column] * (1 + scatter), channel


def test_held_out_error_before_is_the_nominal_model_simulated_independently(example) -> None:
    """The nominal quarter car with the continuous aero loop, its continuous-time response computed
    by python-control on the CSV's road (the cubic through its samples, finely resampled), from the
    static equilibrium under D0 worked out here; no offsets (the contract defines the zero)."""
    record, data, _params = example
    rig = RigParams.paper()
    qc, wing = rig.quarter_car, rig.wing
    road = record["road_m"]
    sysc = quarter_car_ss(qc, wing)
    # The road between samples as the CSV's default takes it: the cubic Hermite through them with
    # central-difference slopes (scipy's), evaluated 10 times finer for python-control's lines.
    fine = 10
    t_fine = np.arange(record.time_s.size * fine) * record.dt_s / fine
    road_fine = CubicHermiteSpline(record.time_s, road, np.gradient(road, record.dt_s))(t_fine)
    out = control.forced_response(sysc, t_fine, np.vstack([road_fine, np.zeros_like(road_fine)])).outputs[:, ::fine]
    row = {name: out[i] for i, name in enumerate(sysc.output_labels)}
    d0 = 0.5 * wing.air_density_kgpm3 * wing.air_speed_mps ** 2 * wing.chord_m * wing.span_m * wing.lift_coefficient
    model = {"sprung": row["sprung_disp_m"] - d0 * (1 / qc.suspension_stiffness_Npm + 1 / qc.tire_stiffness_Npm),
             "unsprung": row["unsprung_disp_m"] - d0 / qc.tire_stiffness_Npm,
             "tire_load": row["tire_load_change_N"] + d0,
             # force on the chassis: D0, the added mass on the heave acceleration and the circulatory part
             "aero_force": d0 + added_mass_kg(wing) * row["sprung_acc_mps2"] + row["aero_circulatory_downforce_N"]}
    hold = holdout_mask(record, data)
    for channel, column in CHANNEL_COLUMN.items():
        residual = record[column] - model[channel]
        rms = float(np.sqrt(np.mean(residual[hold] ** 2)))
        nrmse = rms / float(np.std(record[column][hold]))
        assert data["baseline"]["holdout"]["nrmse"][channel] == pytest.approx(nrmse, rel=1e-5), channel
        assert nrmse == pytest.approx(RESULTS_BEFORE_NRMSE[channel], abs=5e-5), channel
        value, half_digit = RESULTS_BEFORE_RMS[channel]
        assert rms == pytest.approx(value, abs=half_digit), channel
