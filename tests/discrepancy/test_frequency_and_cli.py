"""The FRF loop on the paper's CFD points, and the command line (errors -> one line, exit 2)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from aero_rig_nodes.analysis.discrepancy.frequency import (FrfData, frf_model, identify_frf, load_frf_csv,
                                                           paper_cfd_frf, write_frf_csv)
from aero_rig_nodes.analysis.measured import write_csv
from aero_rig_nodes.cli.discrepancy import main
from aero_rig_nodes.physics import RigParams
from aero_rig_nodes.physics.effects import load_model

from .truth import truth_record

WING = RigParams.paper().wing


def test_cfd_points_against_theodorsen_are_reported_honestly() -> None:
    res = identify_frf(paper_cfd_frf(), WING)
    assert res.nominal.lof_p < 0.01                       # Theodorsen misses beyond the replicate scatter
    hi0 = res.nominal.bands["64-800 Hz"]
    assert hi0["mean_deg"] == pytest.approx(-10.07, abs=0.05)  # the physics report's number
    hi1 = res.selected.bands["64-800 Hz"]
    assert abs(hi1["mean_deg"]) <= abs(hi0["mean_deg"])
    delay = next(c for c in res.candidates if c.names == ("time_delay_s",))
    assert delay.cv_band_rms > 3 * res.nominal.cv_band_rms  # a pure delay does not extrapolate: not it


def test_synthetic_frf_with_a_known_delay_is_found(tmp_path) -> None:
    f = np.tile([1.0, 4, 8, 16, 32, 64, 128, 400, 800], 3)
    db, deg = frf_model(WING, f, {"time_delay_s": 2e-4})
    rng = np.random.default_rng(0)
    data = FrfData(f, db + rng.normal(0, 0.1, f.size), deg + rng.normal(0, 0.5, f.size), np.repeat([1.0, 2, 3], 9))
    write_frf_csv(data, tmp_path / "frf.csv")
    res = identify_frf(load_frf_csv(tmp_path / "frf.csv"), WING)
    assert res.selected.names == ("time_delay_s",)
    assert res.selected.params["time_delay_s"] == pytest.approx(2e-4, rel=0.05)


def test_cli_csv_json_and_corrected_params(tmp_path, capsys) -> None:
    csv = tmp_path / "m.csv"
    write_csv(truth_record({"tire_damping": {"damping_Nspm": 100.0}}, duration_s=12.0), csv)
    out, params = tmp_path / "o.json", tmp_path / "corrected.yaml"
    assert main([str(csv), "--json", str(out), "--params-out", str(params), "--quiet"]) == 0
    data = json.loads(out.read_text())
    for key in ("nrmse", "rms", "holdout"):
        assert set(data["baseline"][key]) and set(data["final"][key])
    assert [e["name"] for e in data["effects"]] == ["tire_damping"]
    assert data["effects"][0]["parameters"]["damping_Nspm"] == pytest.approx(100.0, rel=0.05)
    assert {"bounds", "evidence"} <= set(data["effects"][0])
    rig, effects = load_model(params)
    assert effects.params("tire_damping")["damping_Nspm"] == pytest.approx(100.0, rel=0.05)
    assert "Status: effects found" in capsys.readouterr().out


def test_cli_frequency_on_the_paper_cfd(tmp_path, capsys) -> None:
    out = tmp_path / "f.json"
    assert main(["paper-cfd", "--frequency", "--json", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    assert data["baseline"]["lack_of_fit_p"] < 0.01 and "64-800 Hz" in data["final"]["bands"]


@pytest.mark.parametrize("argv, needle", [
    (["/nonexistent.csv"], "no such file"),
    (["paper-cfd", "--frequency", "--params-out", "x.yaml"], "--params-out"),
])
def test_cli_errors_are_one_line_and_exit_2(argv, needle, capsys) -> None:
    assert main(argv + ["--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("discrepancy: error:") and needle in err


def test_an_option_is_never_taken_for_a_longer_one(tmp_path, capsys) -> None:
    """'--params FILE' is not '--params-out FILE' (which would write over the nominal it names)."""
    nominal = tmp_path / "nominal.yaml"
    nominal.write_text("kept\n")
    with pytest.raises(SystemExit) as stop:
        main([str(tmp_path / "none.csv"), "--params", str(nominal), "--quiet"])
    assert stop.value.code == 2
    assert "unrecognized arguments: --params" in capsys.readouterr().err
    assert nominal.read_text() == "kept\n"


def test_cli_bad_nominal_names_the_key(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("quarter_car: {sprung_mass_kg: -1, unsprung_mass_kg: 8, tire_stiffness_Npm: 1,"
                   " suspension_stiffness_Npm: 1, suspension_damping_Nspm: 1}\n"
                   "wing: {chord_m: 1, span_m: 1, air_speed_mps: 1, air_density_kgpm3: 1, lift_coefficient: 1}\n")
    assert main(["paper-cfd", "--frequency", "--nominal", str(bad)]) == 2
    assert "quarter_car.sprung_mass_kg = -1.0" in capsys.readouterr().err
