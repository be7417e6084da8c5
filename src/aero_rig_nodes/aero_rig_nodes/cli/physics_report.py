"""``physics_report``: reproduce the paper's numbers from its own equations, and the full car.

Long (~520 lines) because it is the one place that writes every table of the report in
markdown; each section is its own short function, the numbers all come from ``physics``.

Writes ``report.md`` and PNG plots to ``--out`` (default ``docs/physics_report``)
and prints the markdown. All maths is in ``aero_rig_nodes.physics`` (the full car's
in ``physics.vehicle``, its report numbers in ``physics.vehicle.checks``); this file
only formats and plots. Runs in under a minute; matplotlib uses the Agg backend.
``--cars`` names the full-car parameter sets (``config/<name>.yaml``; ``none`` for
the quarter-car report alone).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from aero_rig_nodes.physics import (  # noqa: E402
    PhysicsError, RigParams, added_mass_kg, circulatory_damping_Nspm, heave_position_frf, paper_bode,
    reduced_frequency, reduced_time_s, simulate_node_loop, OfflineSimulator, steady_downforce_N,
    theodorsen, theodorsen_exact, discretisation_error,
)
from aero_rig_nodes.physics import paper, paper_checks  # noqa: E402
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig, car_ss, checks, frf  # noqa: E402
from aero_rig_nodes.physics.vehicle.statics import static_state  # noqa: E402

RATES_HZ = (250.0, 500.0, 1000.0, 2000.0)
ERR_FREQS_HZ = (1.0, 10.0, 20.0, 50.0)
PREWARP_HZ = 20.0
METHODS = (("tustin", None), ("tustin", PREWARP_HZ), ("zoh", None))
LOOP_RATES_HZ = (250.0, 500.0, 1000.0)
CARS = ("paper_corners", "f4_single_seater")
CAR_FREQS_HZ = (1.0, 2.0, 4.0, 8.0, 16.0)
CAR_OUTPUTS = ("heave_m", "pitch_rad", "roll_rad", "ride_height_change_m[front]", "ride_height_change_m[rear]",
               "tire_load_change_N[FL]", "tire_load_change_N[RL]")
COLOURS = {3.15: "tab:red", 6.15: "tab:green", 9.15: "tab:blue"}


def _table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    def cell(x: object) -> str:
        return f"{x:.4g}" if isinstance(x, (float, np.floating)) else str(x)
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows]
    return "\n".join(lines)


def _f(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}f}"


def section_parameters(rig: RigParams) -> str:
    w, qc = rig.wing, rig.quarter_car
    f_body, z_body = paper_checks.continuous_body_mode(rig)
    return "\n".join([
        "## Parameters and derived aero constants", "",
        f"Quarter car: ms = {qc.sprung_mass_kg:g} kg, mu = {qc.unsprung_mass_kg:g} kg, "
        f"ku = {qc.tire_stiffness_Npm:g} N/m, ks = {qc.suspension_stiffness_Npm:g} N/m, "
        f"cs = {qc.suspension_damping_Nspm:g} N s/m. Wing: chord {w.chord_m:g} m, span {w.span_m:g} m, "
        f"U = {w.air_speed_mps:g} m/s, rho = {w.air_density_kgpm3:g} kg/m^3 (air at 20 degC).", "",
        _table(["quantity", "value"], [
            ["added mass m_a = pi/4 rho c^2 span", f"{added_mass_kg(w):.5f} kg"],
            ["circulatory damping c_a = pi rho c U span", f"{circulatory_damping_Nspm(w):.3f} N s/m"],
            ["k_r = c / 2U (k = k_r omega)", f"{reduced_time_s(w) * 1e3:.3f} ms"],
            ["wake-lag poles of C(s), k<=0.5 set (a_i / k_r)",
             f"{0.045 / reduced_time_s(w):.2f} and {0.30 / reduced_time_s(w):.2f} rad/s"],
            ["body mode with aero (abs(lambda)/2pi, zeta)",
             f"{f_body:.3f} Hz, {z_body:.4f} (k = {reduced_frequency(f_body, w).item():.4f})"],
            ["steady downforce D0 = 1/2 rho U^2 c span CL",
             f"{steady_downforce_N(w):.2f} N (CL = {w.lift_coefficient:g})"],
        ]), "",
        "Sign convention: heave y positive up; the Eq. 13 force L = m_a y'' + c_a C y' is the "
        "downforce increment (positive down), so H_p = L/Y adds m_a to the sprung mass and a "
        "sky-hook damper c_a C(s) on the absolute heave velocity. The paper's Bode plots show "
        "-H_p (lift up per upward heave): phase -90 deg at low frequency rising to 0.", ""])


def section_theodorsen() -> str:
    k = np.array([0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0])
    ex, jp = theodorsen_exact(k), theodorsen(k, "jones_piecewise")
    dense = np.geomspace(1e-4, 100, 4000)
    rows = [[f"{kk:g}", f"{e.real:.4f}{e.imag:+.4f}j", f"{j.real:.4f}{j.imag:+.4f}j",
             f"{abs(j - e):.4f}", f"{100 * abs(j - e) / abs(e):.2f}"] for kk, e, j in zip(k, ex, jp)]
    bounds = []
    for model in ("jones_piecewise", "jones_low_k", "jones_high_k"):
        c, e = theodorsen(dense, model), theodorsen_exact(dense)
        rel = np.abs(c - e) / np.abs(e)
        i = int(np.argmax(rel))
        bounds.append([model, f"{100 * rel[i]:.2f} % at k = {dense[i]:.3f}",
                       f"{np.max(np.abs(20 * np.log10(np.abs(c / e)))):.3f}",
                       f"{np.max(np.abs(np.angle(c / e, deg=True))):.2f}"])
    return "\n".join([
        "## C(k): Jones approximation against the exact Theodorsen function", "",
        "Exact C(k) = H1(k) / (H1(k) + i H0(k)) (Hankel functions of the 2nd kind, scipy). "
        "Coefficient sets: a1 = 0.045, a2 = 0.30 for k <= 0.5; a1 = 0.041, a2 = 0.32 for k > 0.5 "
        "(the extracted text lost the comparison signs; this is the standard assignment). "
        "Eqs. 21-22's printed coefficients (0.280425/0.345/0.0135, 0.294465/0.361/0.01312) follow "
        "exactly from Eq. 20. Time-domain models use one set (default k <= 0.5).", "",
        _table(["k", "exact C", "Jones (piecewise)", "abs error", "rel. error %"], rows), "",
        _table(["model", "max rel. error (k = 1e-4..100)", "max dB", "max deg"], bounds), ""])


def section_bode(rig: RigParams, pts: tuple[paper.CfdPoint, ...], out: Path) -> str:
    _plot_bode(rig, pts, out / "bode_cfd_vs_theodorsen.png")
    _plot_residuals(rig, pts, out / "bode_residuals.png")
    low, high = paper.band_summary(pts, rig.wing, "table5")
    summary_rows = []
    for source in ("table5", "tables2to4"):
        for b in paper.band_summary(pts, rig.wing, source):
            summary_rows.append([source, b.band, b.n_points, _f(b.mean_db), _f(b.rms_db), _f(b.max_abs_db),
                                 _f(b.mean_deg, 2), _f(b.rms_deg, 2), _f(b.max_abs_deg, 2)])
    point_rows = []
    for p in pts:
        th_db, th_deg = (x.item() for x in paper_bode(heave_position_frf(rig.wing, [p.freq_hz])))
        point_rows.append([p.alpha_deg, f"{p.freq_hz:g}", _f(p.mag_db_table5), _f(p.mag_db_tables2to4), _f(th_db),
                           _f(p.mag_db_table5 - th_db), _f(p.phase_deg_table5, 2), _f(p.phase_deg_tables2to4, 2),
                           _f(th_deg, 2), _f(p.phase_deg_table5 - th_deg, 2)])
    return "\n".join([
        "## Heave Bode plot: CFD points (Tables 2-5) against Theodorsen (Eq. 24)", "",
        "Transcription choice: **Table 5 is primary**, columns as labelled. Tables 2-4 are shown "
        "too: 20 log10(L0/Am0) and -|wrapped phase| of the printed 'degree' column, which holds "
        "radians including whole turns. Each table's phases stay at its own angle, so 6.15/9.15 "
        "deg look swapped against Table 5 (Table 3's phases equal Table 5's 9.15 column in all 8 "
        "cells; Table 4's equal Table 5's 6.15 column only at 4, 8, 64, 400 Hz, with 128 Hz 0.5 deg "
        "off and 16, 32, 800 Hz 5-20 deg off). Table 5's 3.15 deg / 1 Hz gain is printed 49.02 dB; "
        "Table 2's 11.7 N / 0.04 m give 49.32 dB. Theory: piecewise Jones C(k), paper convention (-H_p).", "",
        "![Bode](bode_cfd_vs_theodorsen.png)", "", "![Residuals](bode_residuals.png)", "",
        "Residuals CFD - Theodorsen, pooled over the three angles:", "",
        _table(["source", "band", "n", "mean dB", "rms dB", "max abs dB", "mean deg", "rms deg", "max abs deg"],
               summary_rows), "",
        f"The paper says the CFD gains lie 'exactly on the curve'; Table 5 is within {low.max_abs_db:.2f} dB "
        f"({100 * (10 ** (low.max_abs_db / 20) - 1):.0f} %) of Theodorsen up to 32 Hz and {high.max_abs_db:.2f} dB "
        f"at 64-800 Hz (mean {high.mean_db:+.2f} dB there). The phase differs by up to {low.max_abs_deg:.1f} deg "
        f"up to 32 Hz and {high.max_abs_deg:.1f} deg at 64-800 Hz (mean {high.mean_deg:+.1f} deg: the CFD lags "
        "more), which is the discrepancy the paper itself reports.", "",
        "<details><summary>All 25 points</summary>", "",
        _table(["alpha deg", "f Hz", "T5 dB", "T2-4 dB", "theory dB", "T5 - th dB", "T5 deg", "T2-4 deg",
                "theory deg", "T5 - th deg"], point_rows), "", "</details>", ""])


def _plot_bode(rig: RigParams, pts: tuple[paper.CfdPoint, ...], path: Path) -> None:
    f = np.geomspace(0.5, 1000, 400)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for model, style in (("jones_piecewise", "-"), ("exact", "--")):
        mag, ph = paper_bode(heave_position_frf(rig.wing, f, model))
        ax_m.semilogx(f, mag, "k" + style, lw=1, label=f"Theodorsen ({model})")
        ax_p.semilogx(f, ph, "k" + style, lw=1)
    for alpha in paper.ALPHAS_DEG:
        for source, marker, fill in (("table5", "o", COLOURS[alpha]), ("tables2to4", "s", "none")):
            ff, mag, ph = paper.bode_points(pts, alpha, source)
            kw = dict(ls="none", marker=marker, mec=COLOURS[alpha], mfc=fill, ms=6 if fill != "none" else 8)
            ax_m.semilogx(ff, mag, label=f"{alpha} deg {source}", **kw)
            ax_p.semilogx(ff, ph, **kw)
    ax_m.set_ylabel("|lift / heave| (dB re 1 N/m)")
    ax_p.set_ylabel("phase (deg), lift up per heave up")
    ax_p.set_xlabel("frequency (Hz)")
    ax_p.set_ylim(-135, 0)
    ax_m.legend(fontsize=7, ncol=2)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_residuals(rig: RigParams, pts: tuple[paper.CfdPoint, ...], path: Path) -> None:
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for alpha in paper.ALPHAS_DEG:
        f, db, deg = paper.residuals(pts, rig.wing, alpha, "table5")
        ax_m.semilogx(f, db, "o-", color=COLOURS[alpha], label=f"{alpha} deg (Table 5)")
        ax_p.semilogx(f, deg, "o-", color=COLOURS[alpha])
    for ax, unit in ((ax_m, "dB"), (ax_p, "deg")):
        ax.axvline(45, color="grey", ls=":")
        ax.axhline(0, color="k", lw=0.8)
        ax.set_ylabel(f"CFD - Theodorsen ({unit})")
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize=8)
    ax_p.set_xlabel("frequency (Hz)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def section_steady(rig: RigParams) -> str:
    data = paper.steady_cl_rows(rig.wing)
    rows = [[r.alpha_deg, r.downforce_N, r.cl_cfd_printed, _f(r.cl_cfd, 4), r.cl_wind_tunnel_printed,
             _f(r.cl_wind_tunnel, 4), r.error_printed_pct, _f(r.error_pct, 2), _f(r.implied_q_Pa, 0)]
            for r in data]
    q = 0.5 * rig.wing.air_density_kgpm3 * rig.wing.air_speed_mps**2
    q_lo, q_hi = min(r.implied_q_Pa for r in data), max(r.implied_q_Pa for r in data)
    wt_gap = [r.cl_wind_tunnel - r.cl_wind_tunnel_printed for r in data]
    signs = ", ".join(f"{r.alpha_deg:g} deg {'over' if r.cl_cfd > r.cl_wind_tunnel else 'under'} "
                      f"{r.error_pct:.1f} %" for r in data)
    return "\n".join([
        "## Steady CL (Tables 1, 6, 7)", "",
        f"CL = D / (q c span) with q = 1/2 rho U^2 = {q:.1f} Pa; wind tunnel CL linearly "
        "interpolated in Table 6 (Re 850,000); error = |CL_cfd - CL_wt| / CL_wt.", "",
        _table(["alpha deg", "downforce N", "CL-CFD printed", "CL-CFD from q", "CL-WT printed",
                "CL-WT interpolated", "error printed %", "error %", "q implied by printed CL (Pa)"], rows), "",
        f"The printed CL-CFD imply q = {q_lo:.0f}-{q_hi:.0f} Pa, not {q:.0f} Pa (rho = "
        f"{rig.wing.air_density_kgpm3:g}); the printed wind-tunnel values are {min(wt_gap):.4f}-{max(wt_gap):.4f} "
        "below a linear interpolation of Table 6, and the printed errors do not follow exactly from the printed (rounded) CLs either. "
        f"Recomputed, the CFD is: {signs} against the wind tunnel.", ""])


def section_step(rig: RigParams, out: Path) -> str:
    cmp_ = paper_checks.step_comparison(rig)
    _plot_step(cmp_, out / "step_10mm.png")
    rows = []
    for sig, unit in (("sprung_disp_m", "sprung displacement"), ("tire_compression_m", "tire compression")):
        for case in ("no_aero", "aero"):
            m = cmp_.metrics[case][sig]
            rows.append([unit, case.replace("_", " "), _f(1e3 * m.peak), _f(m.time_to_peak_s, 4),
                         _f(m.overshoot_pct, 2), _f(m.period_between_peaks_s, 4), _f(m.settling_time_s, 3)])
    variants = [[v.label, _f(v.reduction_pct, 2)] for v in paper_checks.claim_variants(rig, cmp_)]
    span = paper_checks.span_for_peak_reduction(rig, paper.PAPER_PEAK_REDUCTION_CLAIM_PCT)
    red = cmp_.peak_reduction_pct()
    per = {c: cmp_.metrics[c]["sprung_disp_m"].period_between_peaks_s for c in ("no_aero", "aero")}
    n_pk, a_pk = (1e3 * cmp_.metrics[c]["sprung_disp_m"].peak for c in ("no_aero", "aero"))
    qc = rig.quarter_car
    zeta_s = qc.suspension_damping_Nspm / (2 * np.sqrt(qc.suspension_stiffness_Npm * qc.sprung_mass_kg))
    ca_ratio = f"{circulatory_damping_Nspm(rig.wing):.0f}/{qc.suspension_damping_Nspm:g}"
    return "\n".join([
        "## 10 mm road step with and without aero (Figs. 27-28)", "",
        "Exact (ZOH) simulation of the 6-state model (k <= 0.5 C(s)) at 0.1 ms; tire compression = "
        "y3 - y2 (positive compressed; it jumps to +10 mm at t = 0 in both models); settling to 2 % "
        "of the step.", "", "![Step](step_10mm.png)", "",
        _table(["signal", "model", "peak mm", "time to peak s", "overshoot %", "period between peaks s",
                "settling s"], rows), "",
        f"**The paper's 'around 8 %' claim:** its own equations give a sprung-mass peak {red:.1f} % lower "
        f"({n_pk:.2f} -> {a_pk:.2f} mm), and a period between peaks {100 * (1 - per['aero'] / per['no_aero']):.1f} % "
        f"shorter ({per['no_aero']:.4f} -> {per['aero']:.4f} s; the paper's Ta < Ts holds). The effect is "
        f"larger than c_a / cs = {ca_ratio} suggests because the aero damper acts on the absolute heave "
        "velocity (sky-hook, to ground), while cs nearly locks the suspension (sprung-mass damping ratio "
        f"cs / 2 sqrt(ks ms) = {zeta_s:.2f}): the body mode is both masses bouncing on the tire.", "",
        _table(["reading of the claim", "reduction %"], variants), "",
        f"A span of {span:.2f} m (same chord, speed) would give 8 % on the sprung peak. The only "
        "figure near 8 % from the paper's equations is the tire-deflection rebound peak. Which one "
        "the paper meant it does not say.", ""])


def _plot_step(cmp_: paper_checks.StepComparison, path: Path) -> None:
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for r, label, style in ((cmp_.no_aero, "without aero", "k-"), (cmp_.aero, "with aero (Theodorsen)", "r-")):
        ax1.plot(r.t_s, 1e3 * r["sprung_disp_m"], style, lw=1.2, label=label)
        ax2.plot(r.t_s, 1e3 * r["tire_compression_m"], style, lw=1.2, label=label)
    ax1.set_ylabel("sprung mass y1 (mm)")
    ax2.set_ylabel("tire compression y3 - y2 (mm)")
    ax2.set_xlabel("time (s)")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend()
    ax1.set_xlim(0, 1.5)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def section_discretisation(rig: RigParams, out: Path) -> str:
    rows = []
    for r in paper_checks.discretisation_table(rig, RATES_HZ, ERR_FREQS_HZ, METHODS):
        name = r.method + (f" (prewarp {r.prewarp_hz:g} Hz)" if r.prewarp_hz else "")
        cells = [f"{m:+.4f} / {p:+.3f}" for m, p in zip(r.mag_err_db, r.phase_err_deg)]
        rows.append([name, f"{r.rate_hz:g}"] + cells)
    _plot_discretisation(rig, out / "discretisation_error.png")
    return "\n".join([
        "## Discretised aero filter (aero-load node)", "",
        "c_a C(s) (k <= 0.5 set) sampled with python-control; error = discrete / continuous response, "
        "dB / deg (positive = lead). The added mass is not filtered: it joins the plant's sprung mass.", "",
        _table(["method", "rate Hz"] + [f"{f:g} Hz" for f in ERR_FREQS_HZ], rows), "",
        "![Discretisation](discretisation_error.png)", "",
        "Tustin errors fall as dt^2, ZOH as dt (ZOH treats the velocity as held, a half-sample lag). "
        "Pre-warping at 20 Hz makes 20 Hz exact and moves the error elsewhere.", ""])


def _plot_discretisation(rig: RigParams, path: Path) -> None:
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for rate, ls in ((250.0, "--"), (1000.0, "-")):
        f = np.geomspace(0.1, 0.45 * rate, 300)
        for (method, pw), col in zip(METHODS, ("tab:blue", "tab:orange", "tab:green")):
            mag, ph = discretisation_error(rig.wing, 1 / rate, method, f, pw)
            label = f"{method}{' pw ' + str(pw) if pw else ''} @ {rate:g} Hz"
            ax_m.semilogx(f, mag, ls, color=col, label=label)
            ax_p.semilogx(f, ph, ls, color=col)
    ax_m.set_ylabel("magnitude error (dB)")
    ax_p.set_ylabel("phase error (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_m.legend(fontsize=7)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def section_loop(rig: RigParams, out: Path) -> str:
    f0, z0 = paper_checks.continuous_body_mode(rig)
    rows = [[f"{r.rate_hz:g}", r.delay_samples, _f(r.peak_mm, 4), _f(r.peak_continuous_mm, 4),
             _f(r.max_abs_diff_um, 2), _f(r.max_abs_tire_load_diff_N, 3), _f(r.mode_hz, 4), _f(r.mode_zeta, 4)]
            for r in paper_checks.loop_delay_table(rig, LOOP_RATES_HZ)]
    _plot_loop(rig, out / "loop_delay.png")
    return "\n".join([
        "## Plant <-> aero-node loop delay", "",
        "Node graph timing: the plant publishes the corner (heave velocity v_k) at tick k; the aero node "
        "returns F_k = filter(v_k); the plant holds F_k (and road r_k) over [t_k, t_k+1) at tick k+1. "
        "d = 1 is one extra tick (plant not waiting for the aero node). Reference: the continuous "
        "6-state loop, exact at the same sample instants. 10 mm step, Tustin filter.", "",
        _table(["rate Hz", "extra delay d", "peak mm", "continuous peak mm", "max abs diff um",
                "max abs tire-load diff N", "body mode Hz", "body mode zeta"], rows), "",
        f"Continuous body mode: {f0:.4f} Hz, zeta {z0:.4f}. The sample-held feedback is a first-order "
        "error in dt (halving dt halves it); at 1 kHz it is a few micrometres on a 14 mm peak.", "",
        "![Loop delay](loop_delay.png)", ""])


def _plot_loop(rig: RigParams, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for rate in LOOP_RATES_HZ:
        dt, n = 1 / rate, int(1.5 * rate)
        loop = simulate_node_loop(rig, np.full(n, 0.01), dt)
        cont = OfflineSimulator(rig, dt, outputs=("sprung_disp_m",)).run(np.full(n + 1, 0.01))[1:, 0]
        ax.plot(np.arange(1, n + 1) * dt, 1e6 * (loop[:, 0] - cont), label=f"{rate:g} Hz")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("y1 loop - continuous (um)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---- the full car on the 7-post rig ----------------------------------------------------------
def section_full_car(rig: RigParams, out: Path, names: Sequence[str]) -> str:
    parts = ["## Full car on the 7-post rig (physics.vehicle)", "",
             "Four wheel posts, three aero loaders (FL, FR, rear), chassis in heave, pitch and roll, four "
             "unsprung masses; front wing in halves over the front loaders, rear wing; steady aero map; "
             "Theodorsen heave + pitch on each wing strip. Conventions, decisions and assumptions: "
             "docs/physics.md (full-car section). Every number below is computed by this command.", ""]
    for name in names:
        config = VehicleConfig.from_car_params(CarParams.named(name), name)
        parts += [f"### {name}", "", _car_parameters(config), _car_modes(config), _car_frfs(config, out),
                  _car_platform(config), _car_split(config), _car_wing_moment(config), _car_loop(config)]
        if name == "paper_corners":
            parts.append(_car_paper_step(config, rig))
    return "\n".join(parts)


def _car_parameters(cfg: VehicleConfig) -> str:
    st = static_state(cfg)
    rows = [[c, f"{cfg.corner_x_m[i]:+.3f}", f"{cfg.corner_y_m[i]:+.3f}", f"{cfg.unsprung_mass_kg[i]:g}",
             f"{cfg.wheel_rate_Npm[i] / 1e3:.2f}", f"{cfg.dampers.linear_Nspm[i]:.0f}",
             f"{cfg.tire_stiffness_Npm[i] / 1e3:.0f}", f"{st.tire_load_N[i]:.1f}"]
            for i, c in enumerate(cfg.corner_names)]
    m = np.diag(cfg.body_mass_matrix)
    return "\n".join([
        f"Sprung mass {m[0]:g} kg, Iyy {m[1]:g} kg m^2, Ixx {m[2]:g} kg m^2, CG height {cfg.cg_height_m:g} m; "
        f"trim {cfg.air_speed_mps:g} m/s, rho {cfg.air_density_kgpm3:g} kg/m^3, ride heights "
        f"{1e3 * cfg.trim_ride_height_m[0]:.1f} / {1e3 * cfg.trim_ride_height_m[1]:.1f} mm; axle downforce "
        f"{st.axle_downforce_N[0]:.1f} / {st.axle_downforce_N[1]:.1f} N, aero balance "
        f"{100 * st.aero_balance_front:.1f} % "
        f"front. Wheel rate = spring rate MR^2; damper = mean low-speed bump/rebound slope at the wheel.", "",
        _table(["corner", "x m", "y m", "unsprung kg", "wheel rate kN/m", "damper (lin.) N s/m", "tyre kN/m",
                "static tyre load N"], rows), ""])


def _undamped(mode) -> str:
    return "-" if math.isnan(mode.undamped_freq_hz) else f"{mode.undamped_freq_hz:.3f}"


def _car_modes(cfg: VehicleConfig) -> str:
    table = checks.mode_table(cfg)
    labels = list(dict.fromkeys(m.label for aero in table.values() for m in aero))
    rows = []
    for label in labels:
        cells = []
        for aero in ("none", "quasi_steady", "transient"):
            found = [m for m in table[aero] if m.label == label]
            cells.append(" / ".join(f"{m.freq_hz:.3f} Hz ({_undamped(m)}), {m.damping_ratio:.3f}" for m in found)
                         or "-")
        rows.append([label] + cells)
    return "\n".join([
        "Modes (oscillatory): abs(lambda)/2pi of the damped eigenvalue (in brackets the undamped frequency of "
        "the same shape, '-' where the dampers make the mode), damping ratio; labelled by kinetic-energy "
        "participation, one mode per body label; aero 'quasi-steady' is C(k) = 1, 'transient' the Jones C(s) "
        "of the config:", "",
        _table(["mode", "no aero", "quasi-steady aero", "transient aero"], rows), ""])


def _car_frfs(cfg: VehicleConfig, out: Path) -> str:
    rows = []
    picks = {("posts heave", "heave_m"), ("posts heave", "tire_load_change_N[FL]"),
             ("posts pitch", "pitch_rad"), ("posts pitch", "ride_height_change_m[front]"),
             ("posts roll", "roll_rad"), ("loader FL", "heave_m"), ("loader rear", "pitch_rad"),
             ("loader rear", "tire_load_change_N[RL]")}
    for r in checks.frf_table(cfg, CAR_FREQS_HZ, CAR_OUTPUTS):
        if (r.source, r.output) in picks:
            rows.append([r.source, r.output, r.aero.replace("_", " ")] + [f"{m:.4g}" for m in r.magnitude])
    _plot_car_frf(cfg, out / f"car_frf_{cfg.name}.png")
    return "\n".join([
        "FRF magnitudes (SI: m/m, rad/m, N/m from posts of unit amplitude in the pattern; per N from a loader):", "",
        _table(["input", "output", "aero"] + [f"{f:g} Hz" for f in CAR_FREQS_HZ], rows), "",
        f"![FRF {cfg.name}](car_frf_{cfg.name}.png)", ""])


def _plot_car_frf(cfg: VehicleConfig, path: Path) -> None:
    f = np.geomspace(0.3, 50, 300)
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    posts = [f"road_m[{c}]" for c in cfg.corner_names]
    pairs = ((("heave", "heave_m"), "heave / heave posts (m/m)"),
             (("pitch", "pitch_rad"), "pitch / pitch posts (rad/m)"),
             (("heave", "tire_load_change_N[FL]"), "tyre load FL / heave posts (N/m)"),
             (("pitch", "ride_height_change_m[front]"), "front ride height / pitch posts (m/m)"))
    for ax, ((pattern, output), title) in zip(axes.ravel(), pairs):
        for aero, style in (("none", "k-"), ("transient", "r-")):
            h = frf(car_ss(cfg, aero), posts, [output], f)[0]
            ax.loglog(f, np.abs(h.T @ np.asarray(checks.PATTERNS[pattern], float)), style, lw=1.1,
                      label="no aero" if aero == "none" else "transient aero")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("frequency (Hz)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _car_platform(cfg: VehicleConfig) -> str:
    lin = cfg.aero_map.linearise(*cfg.trim_ride_height_m, cfg.air_speed_mps, cfg.air_density_kgpm3)
    k = lin.stiffness_Npm + 0.0   # no "-0"
    k[np.abs(k) < 1e-3] = 0.0
    head = (f"Steady map at trim: dF/drh = [[{k[0, 0]:.0f}, {k[0, 1]:.0f}], [{k[1, 0]:.0f}, {k[1, 1]:.0f}]] N/m "
            "(rows front, rear axle; columns front, rear ride height).")
    if np.allclose(k, 0.0, atol=1e-3):
        return head + " Flat map: the platform does not move with speed.\n"
    rows = [[f"{r.speed_mps:g}", _f(r.front_ride_height_mm, 2), _f(r.rear_ride_height_mm, 2),
             _f(r.front_downforce_N, 1), _f(r.rear_downforce_N, 1), _f(r.balance_front_pct, 2),
             _f(r.min_tire_load_N, 1)]
            for r in checks.platform_table(cfg, (30.0, 40.0, 50.0, 60.0, 70.0))]
    return "\n".join([head + " Aero platform (static equilibrium with the nonlinear map, same density):", "",
                       _table(["speed m/s", "front rh mm", "rear rh mm", "front N", "rear N", "balance % front",
                               "min tyre load N"], rows), ""])


def _car_split(cfg: VehicleConfig) -> str:
    rows = [[r.source] + [f"{v:+.4f}" for v in r.shares] for r in checks.split_table(cfg)]
    return "\n".join(["Loader split (force on each loader per unit source; total force, pitch and roll moment "
                       "matched exactly by the 3x3 solve):", "",
                       _table(["source"] + list(cfg.loader_names), rows), ""])


def _car_wing_moment(cfg: VehicleConfig) -> str:
    f = np.array([1.0, 5.0, 10.0, 20.0])
    ratios = checks.wing_moment_ratio(cfg, f)
    if not ratios:
        return "Wings heave-only (no incidence, no own moment).\n"
    rows = [[name] + [f"{100 * v:.2f} %" for v in r] for name, r in ratios.items()]
    return "\n".join(["Size of the wings' own pitching moment (about the axis, applied through the loaders) "
                       "against the moment of the wing's downforce about the CG, body pitching:", "",
                       _table(["strip"] + [f"{v:g} Hz" for v in f], rows), ""])


def _car_loop(cfg: VehicleConfig) -> str:
    rows = [[f"{r.rate_hz:g}", _f(r.max_pitch_error_mrad, 4), _f(1e3 * r.max_heave_error_mm, 2),
             _f(r.peak_pitch_mrad, 3)]
            for r in checks.loop_table(cfg, (250.0, 500.0, 1000.0, 2000.0))]
    act = checks.actuator_table(cfg, 1e-3, (1.0, 5.0, 10.0, 20.0, 40.0))
    lag = ("ideal loaders (no lag)" if cfg.loader_bandwidth_hz == 0 else
           f"force loop {cfg.loader_bandwidth_hz:g} Hz first order at 1 kHz: " +
           ", ".join(f"{fr:g} Hz {g:.3f} / {p:+.1f} deg" for fr, g, p in act))
    return "\n".join(["Rig's sampled loop (ideal loaders, loads of tick k held over tick k+1) against the "
                       "continuous car, 5 mm step of the front posts:", "",
                       _table(["rate Hz", "max pitch error mrad", "max heave error um", "peak pitch mrad"], rows), "",
                       f"Loaders: {lag}.", ""])


def _car_paper_step(cfg: VehicleConfig, rig: RigParams) -> str:
    step = paper_checks.paper_corners_step(cfg, rig)
    rows = [[aero.replace("_", " "), _f(a, 3), _f(q, 3), f"{d:.1e}"] for aero, (a, q, d) in step.items()]
    return "\n".join(["paper_corners under a 10 mm heave step (all four posts) against the quarter car:", "",
                       _table(["aero", "corner FL peak mm", "quarter car peak mm", "max |difference| m"], rows), ""])


def build_report(rig: RigParams, out: Path, cars: Sequence[str] = CARS) -> str:
    """Compute everything, write the PNGs into ``out`` and return the markdown."""
    out.mkdir(parents=True, exist_ok=True)
    pts = paper.load_cfd_points()
    parts = ["# Physics report: the paper reproduced from its own equations", "",
             "Generated by `physics_report` (aero_rig_nodes.cli.physics_report) from "
             "`config/quarter_car_paper.yaml`. Paper: Briet Blanes, Suarez Marcelo, Scalabroni, "
             "'On the influence of transient aerodynamic heave vibrations on racing car suspension "
             "parameters'. See docs/physics.md for conventions and assumptions.", "",
             section_parameters(rig), section_theodorsen(), section_bode(rig, pts, out), section_steady(rig),
             section_step(rig, out), section_discretisation(rig, out), section_loop(rig, out)]
    if cars:
        parts.append(section_full_car(rig, out, cars))
    return "\n".join(parts)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="physics_report", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/physics_report"), help="output folder")
    parser.add_argument("--params", type=Path, default=None, help="rig YAML (default: the paper's)")
    parser.add_argument("--cars", default=",".join(CARS),
                        help="full-car parameter sets in config/ (comma separated; 'none': quarter car only)")
    args = parser.parse_args(argv)
    cars = () if args.cars in ("", "none") else tuple(args.cars.split(","))
    try:
        rig = RigParams.from_yaml(args.params) if args.params else RigParams.paper()
        markdown = build_report(rig, args.out, cars)
    except PhysicsError as err:
        print(f"physics_report: {err}", file=sys.stderr)
        return 2
    (args.out / "report.md").write_text(markdown, encoding="utf-8")
    print(markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
