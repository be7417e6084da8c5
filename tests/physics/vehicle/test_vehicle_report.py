"""The physics report's full-car section: written by the command, with its tables and plots."""

from __future__ import annotations

import pytest

from aero_rig_nodes.cli.physics_report import main

pytestmark = pytest.mark.slow


def test_full_car_section(tmp_path, capsys) -> None:
    assert main(["--out", str(tmp_path), "--cars", "paper_corners,f4_single_seater"]) == 0
    text = (tmp_path / "report.md").read_text()
    for heading in ("## Full car on the 7-post rig", "### paper_corners", "### f4_single_seater", "Loader split",
                    "Aero platform", "own pitching moment", "sampled loop", "| heave |", "| pitch |", "| roll |"):
        assert heading in text, heading
    assert "| none | 15.039 | 15.039 |" in text and "| transient | 14.243 | 14.243 |" in text
    for name in ("paper_corners", "f4_single_seater"):
        assert (tmp_path / f"car_frf_{name}.png").stat().st_size > 10_000
    capsys.readouterr()
    assert main(["--out", str(tmp_path), "--cars", "no_such_car"]) == 2
    assert "no_such_car.yaml not found" in capsys.readouterr().err
    assert main(["--out", str(tmp_path), "--cars", "none"]) == 0
    assert "Full car" not in (tmp_path / "report.md").read_text()
