"""``discrepancy RECORD.csv --car car.yaml``: a 7-post record through the whole-car pass, as an
engineer runs it (in process: the command's ``main``), and what it refuses. The records are of
the linear F4 (``--linear``: the car file's own nonlinear parts left out, in the truth and the
model) but one, of the car with its parts, through the file as it is."""
from __future__ import annotations

import json

import pytest

from aero_rig_nodes.analysis.measured_car import validate_car, write_car_csv
from aero_rig_nodes.cli.discrepancy import main
from aero_rig_nodes.physics.vehicle import CarParams
from aero_rig_nodes.physics.vehicle.params import config_path

from support.f4_truth import f4_record

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]
CAR = config_path("f4_single_seater.yaml")


def test_a_seven_post_csv_gives_the_effect_its_corner_and_each_channel_before_and_after(tmp_path, capsys):
    t, channels = f4_record(CarParams.from_yaml(CAR), seconds=4.0, wheel_rate_change=(3, -5000.0))   # RR softer
    path = tmp_path / "seven_post.csv"
    write_car_csv(validate_car(t, channels, "lab"), path)
    out_json = tmp_path / "out.json"
    assert main([str(path), "--car", str(CAR), "--linear", "--json", str(out_json), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("**effect found**: spring_error at RR (delta_Npm = -")
    assert "- the nominal: f4_single_seater, its linear car" in text
    data = json.loads(out_json.read_text())
    assert data["effect"]["where"] == "RR" and data["effect"]["params"]["delta_Npm"] == pytest.approx(-5000, rel=0.03)
    rows = {r["channel"]: r for r in data["channels"]}
    assert len(rows) == 18 and "| damper_rr_m | m |" in text
    for r in rows.values():                       # after: at the noise on every channel, and below before
        assert r["after_rms"] < 1.3 * r["noise"] and r["after_rms"] < r["before_rms"], r


def test_the_car_file_as_it_is_brings_its_own_nonlinear_parts(tmp_path, capsys):
    """A record of the F4 with its damper curves, bump stops and lift-off (a softer RR spring)
    through the file as it is: the spring, and the report names the parts in the nominal (that
    the parts matter, the car without them 9-54 % off: ``test_own_parts_on_car.py``)."""
    t, channels = f4_record(CarParams.from_yaml(CAR), seconds=4.0, own_nonlinear=True, wheel_rate_change=(3, -5000.0))
    path = tmp_path / "seven_post.csv"
    write_car_csv(validate_car(t, channels, "lab"), path)
    out = tmp_path / "out.json"
    assert main([str(path), "--car", str(CAR), "--json", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("**effect found**: spring_error at RR (delta_Npm = -"), text[:200]
    assert "- the nominal: f4_single_seater with its own damper_curves, bump_stops, tire_lift_off" in text
    report = json.loads(out.read_text())
    assert report["effect"]["params"]["delta_Npm"] == pytest.approx(-5000, rel=0.02)
    assert report["model"] == {"car": "f4_single_seater", "linear": False,
                               "nonlinear_parts": ["damper_curves", "bump_stops", "tire_lift_off"]}


@pytest.mark.parametrize("extra, says", [(["--params-out", "x.yaml"], "--params-out: not options of the whole-car pass"),
                                         (["--input-hold", "cubic"], "--input-hold: not options")])
def test_an_option_the_whole_car_pass_would_ignore_is_refused(tmp_path, capsys, extra, says):
    assert main([str(tmp_path / "none.csv"), "--car", str(CAR), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]


def test_a_one_corner_csv_is_refused_by_name(tmp_path, capsys):
    path = tmp_path / "one_corner.csv"
    path.write_text("time_s,road_m,sprung_m,unsprung_m\n0,0,0,0\n0.001,0,0,0\n0.002,0,0,0\n")
    assert main([str(path), "--car", str(CAR)]) == 2
    err = capsys.readouterr().err
    assert "unknown column(s) road_m, sprung_m, unsprung_m" in err and err.count("\n") == 1


def test_a_channel_whose_zero_is_unknown_gets_its_offset_fitted_and_no_verdict_from_it(tmp_path, capsys):
    """The FR damper pot zeroed somewhere else (+1.5 mm) on a car whose FR spring is 4 kN/m
    stiffer: without ``--zero-unknown`` the spring is not what the loop finds (here: an
    unexplained residual); with it the spring is found, the offset reported, and the
    channel's static level is no evidence."""
    t, channels = f4_record(CarParams.from_yaml(CAR), seconds=4.0, wheel_rate_change=(1, 4000.0))
    channels["damper_fr_m"] = channels["damper_fr_m"] + 1.5e-3
    path = tmp_path / "fr_pot.csv"
    write_car_csv(validate_car(t, channels, "fr pot"), path)
    out = tmp_path / "out.json"
    assert main([str(path), "--car", str(CAR), "--linear", "--json", str(out), "--quiet"]) == 0
    plain = json.loads(out.read_text())                     # the offset spoils the record for the spring
    assert [(e["name"], e["where"]) for e in plain["effects"]] != [("spring_error", "FR")], plain["status"]
    assert main([str(path), "--car", str(CAR), "--linear", "--zero-unknown", "damper_fr_m", "--json", str(out),
                 "--quiet"]) == 0
    report = json.loads(out.read_text())
    assert [(e["name"], e["where"]) for e in report["effects"]] == [("spring_error", "FR")]
    assert report["effects"][0]["params"]["delta_Npm"] == pytest.approx(4000.0, rel=0.02)
    assert report["zero_unknown"]["damper_fr_m"] == pytest.approx(1.5e-3, abs=1e-4)
    assert main([str(path), "--car", str(CAR), "--zero-unknown", "damper_xx_m"]) == 2
    assert "--zero-unknown damper_xx_m: not output channels" in capsys.readouterr().err


def test_linear_is_an_option_of_the_whole_car_pass_only(tmp_path, capsys):
    assert main([str(tmp_path / "one_corner.csv"), "--linear"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--linear: an option of the whole-car pass (--car)" in err[0]
