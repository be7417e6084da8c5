"""The study finds what is known independently.

* A grid case's objective equals the quarter car simulated directly by the core's other
  path (``OfflineSimulator``: ``quarter_car_ss`` run modally), on the same posts, at the
  sample instants as the rig reports them (the left limit: the post's new sample not yet
  applied, so the tyre sees the previous post sample).
* Differential evolution finds the damping that minimises the contact-patch load
  variation of the quarter car without aero on a road whose velocity is white (ISO 8608:
  displacement PSD ~ n^-2), against the optimum of the closed-form variance: the
  stationary covariance from the Lyapunov equation A P + P A' + B B' = 0, written here
  from the quarter car's equations, minimised over c with a bounded scalar search.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov
from scipy.optimize import minimize_scalar

from aero_rig_nodes.analysis.study import evaluate_case, run_study, study_from_dict
from aero_rig_nodes.physics import OfflineSimulator, RigParams
from aero_rig_nodes.physics.rigtest import TestSpec, post_channels

from .common import small_grid

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]


def test_a_grid_case_is_the_core_simulation_of_that_setup():
    spec = study_from_dict(small_grid())
    row = evaluate_case(spec, {"damping_Nspm": 700.0, "air_speed_mps": 60.0}, "transient")
    rig = RigParams.paper()
    rig = rig.replace(quarter_car=dataclasses.replace(rig.quarter_car, suspension_damping_Nspm=700.0),
                      wing=dataclasses.replace(rig.wing, air_speed_mps=60.0))
    test = TestSpec.from_fields({**spec.test.to_dict(), "speed_mps": 60.0})
    dt = 1 / 500.0
    n = int(round(test.duration_s / dt))
    road = post_channels(test, np.arange(n) * dt, 1)[:, 0]
    sim = OfflineSimulator(rig, dt, model="jones_low_k", outputs=("tire_load_change_N", "sprung_disp_m"))
    y = sim.run(road)
    previous = np.concatenate([[0.0], road[:-1]])
    tire_load_left = y[:, 0] - rig.quarter_car.tire_stiffness_Npm * (road - previous)
    window = slice(int(np.ceil(test.taper_s / dt)), int(np.floor((test.duration_s - test.taper_s) / dt)))
    assert row["status"] == "ok"
    assert row["cpl_variation_N"] == pytest.approx(np.std(tire_load_left[window]), rel=1e-9)
    assert row["ride_height_variation_m"] == pytest.approx(np.std(y[window, 1] - previous[window]), rel=1e-9)
    # the right limit (the new post sample applied) is another number: the convention matters
    assert abs(np.std(y[window, 0]) / row["cpl_variation_N"] - 1) > 0.01


def _closed_form_optimum(rig: RigParams) -> float:
    qc = rig.quarter_car
    ms, mu, k, kt = qc.sprung_mass_kg, qc.unsprung_mass_kg, qc.suspension_stiffness_Npm, qc.tire_stiffness_Npm

    def tire_load_variance(c: float) -> float:
        # x = [zs - zu, zu - zr, zs', zu'], input the road velocity zr' (white, unit intensity)
        a = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-k / ms, 0, -c / ms, c / ms],
                      [k / mu, -kt / mu, c / mu, -c / mu]], float)
        b = np.array([[0.0], [-1.0], [0.0], [0.0]])
        p = solve_continuous_lyapunov(a, -b @ b.T)
        return kt ** 2 * p[1, 1]

    return minimize_scalar(tire_load_variance, bounds=(20.0, 5000.0), method="bounded",
                           options={"xatol": 1e-3}).x


def test_differential_evolution_finds_the_closed_form_best_damping(tmp_path):
    study = {"name": "white_road_optimum", "rig": "quarter_car", "car": "quarter_car_paper", "rate_hz": 1000.0,
             # a wide band: the road velocity is white where the car responds (body ~1 Hz, wheel ~7 Hz)
             "test": {"mode": "heave", "signal": "random", "road_class": "C", "speed_mps": 30.0,
                      "duration_s": 240.0, "band_hz": [0.05, 150.0], "taper_s": 1.0, "seed": 11},
             "aero": ["none"],
             "parameters": {"damping_Nspm": {"keys": ["quarter_car.suspension_damping_Nspm"],
                                             "range": [60.0, 3000.0], "scale": "log"}},
             "objectives": ["cpl_variation_N"],
             "method": {"kind": "differential_evolution", "popsize": 6, "maxiter": 25, "seed": 2, "tol": 1e-5},
             "batch_size": 6}
    spec = study_from_dict(study)
    table = run_study(spec, tmp_path / "de", client=None)
    best = table.loc[table["cpl_variation_N"].idxmin()]
    expected = _closed_form_optimum(spec.car)
    assert 100.0 < expected < 1000.0          # the comparison means something: an interior optimum
    assert best["damping_Nspm"] == pytest.approx(expected, rel=0.08)
    # and not by luck: the ends of the range are clearly worse
    ends = [evaluate_case(spec, {"damping_Nspm": v}, "none")["cpl_variation_N"] for v in (60.0, 3000.0)]
    assert min(ends) > 1.1 * best["cpl_variation_N"]


def test_the_full_car_that_decouples_gives_the_quarter_cars_objectives():
    """paper_corners is four copies of the paper's quarter car (its file says why); in heave on the
    7-post rig each corner is the quarter car on the one-post rig, so the two rigs' studies agree."""
    test = {"mode": "heave", "signal": "random", "road_class": "C", "speed_mps": 50.0, "duration_s": 20.0,
            "band_hz": [0.5, 25.0], "taper_s": 1.0, "seed": 5}
    common = {"rate_hz": 500.0, "test": test, "aero": ["transient"], "method": {"kind": "grid", "points": 2},
              "objectives": ["cpl_variation_N", "body_acc_rms_mps2"]}
    quarter = study_from_dict({**common, "name": "qc", "rig": "quarter_car", "car": "quarter_car_paper",
                               "parameters": {"damping_Nspm": {"keys": ["quarter_car.suspension_damping_Nspm"],
                                                               "range": [600.0, 1200.0]}}})
    damper_keys = [f"car.{axle}.damper.{d}_{s}_speed_Nspm" for axle in ("front_axle", "rear_axle")
                   for d in ("bump", "rebound") for s in ("low", "high")]
    full = study_from_dict({**common, "name": "full", "rig": "seven_post", "car": "paper_corners",
                            "parameters": {"damping_Nspm": {"keys": damper_keys, "range": [600.0, 1200.0]}}})
    for damping in (600.0, 1200.0):
        q = evaluate_case(quarter, {"damping_Nspm": damping}, "transient")
        f = evaluate_case(full, {"damping_Nspm": damping}, "transient")
        assert q["status"] == f["status"] == "ok"
        assert f["cpl_variation_N"] == pytest.approx(q["cpl_variation_N"], rel=1e-6)
        assert f["body_acc_rms_mps2"] == pytest.approx(q["body_acc_rms_mps2"], rel=1e-6)
