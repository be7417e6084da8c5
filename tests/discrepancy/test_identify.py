"""The discrepancy loop on truth records with undeclared effects, through the CSV contract.

Records: 20 s at 1 kHz of an ISO 8608 class C road at 20 m/s, white sensor noise
(50 um on both displacements, 3 N on the tyre load, 0.5 N on the aero force), the
effect present only in the truth simulator. Tolerances stated per test.
"""
from __future__ import annotations

import pytest

from aero_rig_nodes.analysis.discrepancy import identify
from aero_rig_nodes.analysis.discrepancy.report import to_json_dict
from aero_rig_nodes.analysis.measured import load_csv, write_csv
from aero_rig_nodes.physics import RigParams

from .truth import flexible_sensor_mount, maxwell_damper, truth_record

pytestmark = pytest.mark.slow

RIG = RigParams.paper()


def via_csv(tmp_path, record):
    path = tmp_path / "measured.csv"
    write_csv(record, path)
    return load_csv(path)


def run(tmp_path, effects=None, **kw):
    ident = identify(via_csv(tmp_path, truth_record(effects, **kw)), RIG)
    return ident, to_json_dict(ident)


def held_out_falls(data, factor: float) -> None:
    """Held-out NRMSE falls on every channel, by ``factor`` on the sprung displacement, and the
    final held-out residual is noise (excess ratio <= 0.05: RMS within 2.5 % of the sensor noise)."""
    before, after = data["baseline"]["holdout"]["nrmse"], data["final"]["holdout"]["nrmse"]
    assert all(after[ch] < before[ch] for ch in before), (before, after)
    assert after["sprung"] * factor < before["sprung"]
    assert data["final"]["holdout_excess_ratio"] <= 0.05 < data["baseline"]["holdout_excess_ratio"]


def test_nominal_only_record_reports_no_significant_effect(tmp_path) -> None:
    ident, data = run(tmp_path, {})
    assert ident.status == "no significant effect" and data["effects"] == []
    assert abs(data["baseline"]["holdout_excess_ratio"]) < 0.05
    assert data["baseline"]["residual"]["sprung"]["ljung_box_p"] > 1e-3


def test_bump_stop_is_named_and_recovered(tmp_path) -> None:
    ident, data = run(tmp_path, {"bump_stop": {"gap_m": 0.006, "stiffness_Npm": 20000.0}})
    assert ident.status == "effects found" and [e["name"] for e in data["effects"]] == ["bump_stop"]
    p = data["effects"][0]["parameters"]
    assert p["gap_m"] == pytest.approx(0.006, abs=2e-4)              # 0.2 mm
    assert p["stiffness_Npm"] == pytest.approx(20000.0, rel=0.05)     # 5 %
    held_out_falls(data, 5.0)


def test_mis_set_spring_rate_is_a_parameter_error_not_a_new_effect(tmp_path) -> None:
    ident, data = run(tmp_path, rig=RIG.replace(quarter_car=type(RIG.quarter_car)(
        **{**RIG.quarter_car.to_dict(), "suspension_stiffness_Npm": 2400.0})))
    assert [e["name"] for e in data["effects"]] == ["spring_error"]
    assert data["effects"][0]["corrected"]["suspension_stiffness_Npm"] == pytest.approx(2400.0, rel=0.03)
    assert data["corrected_model"]["quarter_car"]["suspension_stiffness_Npm"] == pytest.approx(2400.0, rel=0.03)
    assert "effects" not in data["corrected_model"]
    held_out_falls(data, 3.0)


def test_combination_of_two_effects_is_found(tmp_path) -> None:
    ident, data = run(tmp_path, {"bump_stop": {"gap_m": 0.006, "stiffness_Npm": 20000.0},
                                 "ground_effect": {"aero_stiffness_Npm": 600.0}})
    assert ident.status == "effects found"
    found = {e["name"]: e["parameters"] for e in data["effects"]}
    assert set(found) == {"bump_stop", "ground_effect"}
    assert found["ground_effect"]["aero_stiffness_Npm"] == pytest.approx(600.0, rel=0.03)
    assert found["bump_stop"]["gap_m"] == pytest.approx(0.006, abs=2e-4)
    held_out_falls(data, 5.0)


@pytest.mark.parametrize("extra", [flexible_sensor_mount(), maxwell_damper()], ids=["sensor_mount_mode", "maxwell_damper"])
def test_effect_outside_the_library_is_unexplained_not_a_wrong_effect(tmp_path, extra) -> None:
    ident, data = run(tmp_path, {}, extra=extra)
    assert ident.status == "unexplained residual"
    assert data["effects"] == [] and data["final"]["effects"] == {}
    assert data["signature"]["excess_ratio"] > 1.0     # the residual is reported, with where it lives
    assert data["signature"]["spectrum"]["peak_hz"] > 0
