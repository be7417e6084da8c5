"""The paper's quarter-car claims recomputed, and the report command end to end."""

from __future__ import annotations

import dataclasses

import pytest

from aero_rig_nodes.physics import RigParams
from aero_rig_nodes.physics import paper_checks as pc

RIG = RigParams.paper()


@pytest.fixture(scope="module")
def comparison() -> pc.StepComparison:
    return pc.step_comparison(RIG)


def test_peak_reduction_is_about_5_percent_not_8(comparison) -> None:
    no, aero = comparison.metrics["no_aero"]["sprung_disp_m"], comparison.metrics["aero"]["sprung_disp_m"]
    assert no.peak == pytest.approx(0.015039, abs=2e-6) and aero.peak == pytest.approx(0.014243, abs=2e-6)
    assert comparison.peak_reduction_pct() == pytest.approx(5.29, abs=0.02)
    assert aero.period_between_peaks_s < no.period_between_peaks_s        # the paper's Ta < Ts
    # the two independent paths (state-space ZOH vs control.step_response of the TF) agree
    variants = {v.label: v.reduction_pct for v in pc.claim_variants(RIG, comparison)}
    ours = 100 * (1 - comparison.aero["sprung_disp_m"].max() / (0.01 * pc._sprung_peak(RIG, None)))
    assert ours == pytest.approx(variants["sprung peak, Jones k<=0.5 set (the paper's equations)"], abs=0.01)
    assert variants["sprung peak, aero force with the wrong sign (-H)"] < 0


def test_span_for_eight_percent(comparison) -> None:
    span = pc.span_for_peak_reduction(RIG, 8.0)
    assert span == pytest.approx(1.55, abs=0.01)
    wide = RIG.replace(wing=dataclasses.replace(RIG.wing, span_m=span))
    assert pc.step_comparison(wide, t_end_s=1.0).peak_reduction_pct() == pytest.approx(8.0, abs=0.02)


def test_discretisation_and_loop_tables_shape() -> None:
    rows = pc.discretisation_table(RIG, (500.0, 1000.0), (1.0, 50.0), (("tustin", None), ("zoh", None)))
    assert len(rows) == 4 and all(len(r.mag_err_db) == 2 for r in rows)
    loop = pc.loop_delay_table(RIG, (500.0,), (0, 1), t_end_s=1.0)
    assert loop[0].max_abs_diff_um < loop[1].max_abs_diff_um                # an extra tick costs more
    f0, z0 = pc.continuous_body_mode(RIG)
    assert abs(loop[0].mode_hz - f0) < 0.01 and abs(loop[0].mode_zeta - z0) < 0.002


def test_report_command_writes_markdown_and_plots(tmp_path, capsys) -> None:
    from aero_rig_nodes.cli.physics_report import main

    assert main(["--out", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text()
    assert "around 8 %" in text and "5.3 % lower" in text and text in capsys.readouterr().out
    for png in ("bode_cfd_vs_theodorsen.png", "bode_residuals.png", "step_10mm.png",
                "discretisation_error.png", "loop_delay.png"):
        assert (tmp_path / png).stat().st_size > 10_000
    bad = tmp_path / "bad.yaml"
    bad.write_text("quarter_car: {}\nwing: {}\n")
    assert main(["--out", str(tmp_path), "--params", str(bad)]) == 2
    assert "quarter_car.sprung_mass_kg: missing key" in capsys.readouterr().err
