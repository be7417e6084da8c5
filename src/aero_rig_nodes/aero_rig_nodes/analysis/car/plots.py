"""The 7-post report's figures (matplotlib ``Figure`` objects on Agg, no pyplot: no global state).

* ``bode_<mode>.png``: gain, phase and coherence of body heave/pitch/roll and both ride
  heights per test mode, runs overlaid; the rig loop model dashed, the continuous car dotted;
* ``grip_front.png``, ``grip_rear.png``, ``grip_car.png``: contact-patch load variation
  against frequency per corner (% of static per mm of the mode's input), one panel per mode;
* ``cpl_histogram.png``: each corner's CPL distribution with static, threshold and zero;
* ``ride_heights.png``: front and rear ride height, heave and pitch against time, the
  minimum and the plank height marked (min/max-decimated: a long run plots as fast);
* ``dampers.png``: damper velocity histograms per corner with the knees marked;
* ``aero_balance.png``: downforce and aero balance (delivered and steady) against time.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullFormatter

from ..bode import db, deg
from ..plots import DPI, _near, decimate_minmax
from .frf import CPL_OUTPUTS
from .metrics import damper_velocity_mps, front_share
from .record import AXLE_CORNERS, CORNER_NAMES

if TYPE_CHECKING:
    from .results import CarReportOptions, CarRunAnalysis

__all__ = ["car_figures"]

DEG = 180.0 / np.pi
# output, title, scale from SI per metre of input to the display unit
BODY_OUTPUTS = (("heave_m", "heave", 1.0, "mm/mm"), ("pitch_rad", "pitch", DEG * 1e-3, "deg/mm"),
                ("roll_rad", "roll", DEG * 1e-3, "deg/mm"), ("front_ride_height_m", "front ride height", 1.0, "mm/mm"),
                ("rear_ride_height_m", "rear ride height", 1.0, "mm/mm"))


def _save(fig: Figure, path: Path) -> str:
    fig.savefig(path, dpi=DPI)
    return Path(path).name


def _log_axis(ax) -> None:
    ax.set_xscale("log")
    ax.xaxis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.grid(True, which="both", alpha=0.3)


def plot_mode_bode(path: Path, runs: Sequence["CarRunAnalysis"], mode: str, min_coherence: float) -> str | None:
    """Body and ride-height FRFs of one test mode (gain, phase, coherence), models overlaid."""
    outputs = [o for o in BODY_OUTPUTS if any(mode in r.frf and o[0] in r.frf[mode].bode for r in runs)]
    if not outputs:
        return None
    fig = Figure(figsize=(3.4 * len(outputs) + 1.0, 8.0))
    fig.subplots_adjust(left=0.07, right=0.98, top=0.9, bottom=0.07, hspace=0.08, wspace=0.3)
    axes = fig.subplots(3, len(outputs), sharex=True, squeeze=False, height_ratios=[3, 3, 1.4])
    for col, (name, title, scale, unit) in enumerate(outputs):
        ax_g, ax_p, ax_c = axes[:, col]
        first_phase = None
        for i, r in enumerate(runs):
            frf = r.frf.get(mode)
            if frf is None or name not in frf.bode:
                continue
            b, color = frf.bode[name], f"C{i}"
            good = b.coherence >= min_coherence
            gain, phase = db(b.response * scale), deg(b.response)
            if first_phase is None:
                first_phase = (b.freq_hz, phase)
            else:   # the same branch as the first run's, so runs compare on one scale
                phase = _near(phase, np.interp(b.freq_hz, *first_phase))
            ax_g.plot(b.freq_hz, np.where(good, gain, np.nan), color=color, lw=1.4, label=f"{r.label} measured")
            ax_g.plot(b.freq_hz, np.where(good, np.nan, gain), color=color, lw=1.0, alpha=0.25)
            if name in frf.rig_model:
                ax_g.plot(b.freq_hz, db(frf.rig_model[name] * scale), color=color, ls="--", lw=1.0,
                          label=f"{r.label} rig loop model")
                ax_p.plot(b.freq_hz, _near(deg(frf.rig_model[name]), phase), color=color, ls="--", lw=1.0)
            ax_g.plot(b.freq_hz, db(frf.car_model[name] * scale), color=color, ls=":", lw=1.0,
                      label=f"{r.label} car model")
            ax_p.plot(b.freq_hz, np.where(good, phase, np.nan), color=color, lw=1.4)
            ax_p.plot(b.freq_hz, _near(deg(frf.car_model[name]), phase), color=color, ls=":", lw=1.0)
            ax_c.plot(b.freq_hz, b.coherence, color=color, lw=1.0)
        ax_g.set_title(f"{title} [{unit}]", fontsize=10)
        ax_c.axhline(min_coherence, color="0.5", lw=0.6, ls=":")
        ax_c.set(ylim=(0, 1.05), xlabel="frequency [Hz]")
        for ax in (ax_g, ax_p, ax_c):
            _log_axis(ax)
    axes[0, 0].set_ylabel("gain [dB]")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[2, 0].set_ylabel("coherence")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{mode} test: response per unit of the {mode} post input")
    return _save(fig, path)


def plot_grip(path: Path, runs: Sequence["CarRunAnalysis"], corners: Sequence[int], title: str) -> str | None:
    """CPL variation per mm of input, % of static, against frequency; one panel per test mode."""
    modes = sorted({m for r in runs for m, f in r.frf.items() if any(CPL_OUTPUTS[c] in f.bode for c in corners)})
    if not modes:
        return None
    height = 2.8 * len(modes) + 1.0
    fig = Figure(figsize=(8.0, height))
    fig.subplots_adjust(left=0.1, right=0.97, top=1 - 0.75 / height, bottom=0.6 / height, hspace=0.4)
    axes = fig.subplots(len(modes), 1, squeeze=False)[:, 0]
    styles = ("-", "-.", "--", ":")
    for ax, mode in zip(axes, modes):
        for i, r in enumerate(runs):
            frf = r.frf.get(mode)
            if frf is None:
                continue
            static = r.model.static_tire_load_N
            for j, c in enumerate(corners):
                output = CPL_OUTPUTS[c]
                if output not in frf.bode:
                    continue
                b = frf.bode[output]
                good = b.coherence >= 0.9
                pct = 100.0 * np.abs(b.response) * 1e-3 / static[c]
                ax.plot(b.freq_hz, np.where(good, pct, np.nan), color=f"C{i}", ls=styles[j % 4], lw=1.3,
                        label=f"{r.label} {CORNER_NAMES[c]}")
                ax.plot(b.freq_hz, 100.0 * np.abs(frf.model_of(output)) * 1e-3 / static[c], color=f"C{i}",
                        ls=styles[j % 4], lw=0.7, alpha=0.5)
        ax.set(ylabel="CPL variation [% static / mm]", title=f"{mode} test", ylim=(0, None))
        _log_axis(ax)
        ax.legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("frequency [Hz] (thin: the model)")
    fig.suptitle(title)
    return _save(fig, path)


def plot_cpl_histogram(path: Path, runs: Sequence["CarRunAnalysis"], threshold_fraction: float) -> str:
    fig = Figure(figsize=(9.0, 6.5))
    fig.subplots_adjust(left=0.08, right=0.98, top=0.92, bottom=0.08, hspace=0.35, wspace=0.2)
    axes = fig.subplots(2, 2).ravel()
    for c, ax in enumerate(axes):
        loads = [r.record.corners["tire_load_N"][:, c] for r in runs]
        lo, hi = min(min(float(x.min()) for x in loads), 0.0), max(float(x.max()) for x in loads)
        edges = np.linspace(lo, hi, 61)
        for i, (r, load) in enumerate(zip(runs, loads)):
            static = float(r.model.static_tire_load_N[c])
            ax.hist(load, bins=edges, weights=np.full(load.size, 1.0 / load.size), color=f"C{i}", alpha=0.45,
                    label=r.label)
            ax.axvline(static, color=f"C{i}", lw=1.0)
            ax.axvline(threshold_fraction * static, color=f"C{i}", lw=0.8, ls=":")
        ax.axvline(0.0, color="k", lw=0.8, ls="--")
        ax.set(title=CORNER_NAMES[c], xlabel="CPL [N]", ylabel="fraction of time")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Contact-patch load (solid: static, dotted: {threshold_fraction:g} x static, dashed: lift-off)")
    return _save(fig, path)


def plot_ride_heights(path: Path, runs: Sequence["CarRunAnalysis"]) -> str:
    fig = Figure(figsize=(9.5, 8.0))
    fig.subplots_adjust(left=0.09, right=0.98, top=0.94, bottom=0.07, hspace=0.12)
    axes = fig.subplots(4, 1, sharex=True)
    rows = (("front_ride_height_m", 1e3, "front ride height [mm]"), ("rear_ride_height_m", 1e3,
                                                                     "rear ride height [mm]"),
            ("heave_m", 1e3, "heave [mm]"), ("pitch_rad", DEG, "pitch (nose down) [deg]"))
    for i, r in enumerate(runs):
        t = r.record.time_s
        for ax, (name, scale, _) in zip(axes, rows):
            tt, yy = decimate_minmax(t, r.record.chassis[name])
            ax.plot(tt, scale * yy, color=f"C{i}", lw=0.8, label=r.label)
        for ax, axle in zip(axes[:2], ("front", "rear")):
            m = r.ride_height[axle]
            ax.axhline(1e3 * m.minimum_m, color=f"C{i}", lw=0.8, ls=":")
            ax.axhline(1e3 * m.plank_height_m, color="k", lw=0.8, ls="--")
    for ax, (_, _, label) in zip(axes, rows):
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title("Platform (dotted: minimum ride height, dashed: plank height)")
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path)


def plot_dampers(path: Path, runs: Sequence["CarRunAnalysis"]) -> str:
    fig = Figure(figsize=(9.0, 6.5))
    fig.subplots_adjust(left=0.08, right=0.98, top=0.92, bottom=0.08, hspace=0.35, wspace=0.2)
    axes = fig.subplots(2, 2).ravel()
    velocities = [damper_velocity_mps(r.record, r.params) for r in runs]
    span = max(float(np.max(np.abs(v))) for v in velocities) or 1.0
    edges = np.linspace(-span, span, 61) * 1e3
    for c, ax in enumerate(axes):
        for i, (r, v) in enumerate(zip(runs, velocities)):
            vc = 1e3 * v[:, c]
            ax.hist(vc, bins=edges, weights=np.full(vc.size, 1.0 / vc.size), color=f"C{i}", alpha=0.45,
                    label=r.label)
            d = r.dampers[CORNER_NAMES[c]]
            ax.axvline(1e3 * d.bump_knee_mps, color=f"C{i}", lw=0.8, ls=":")
            ax.axvline(-1e3 * d.rebound_knee_mps, color=f"C{i}", lw=0.8, ls=":")
        ax.set(title=CORNER_NAMES[c], xlabel="damper velocity [mm/s] (bump +)", ylabel="fraction of time")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Damper velocity (dotted: bump and rebound knees)")
    return _save(fig, path)


def plot_aero(path: Path, runs: Sequence["CarRunAnalysis"]) -> str | None:
    aero = [(i, r) for i, r in enumerate(runs) if r.record.aero is not None]
    if not aero:
        return None
    fig = Figure(figsize=(9.5, 6.0))
    fig.subplots_adjust(left=0.09, right=0.98, top=0.93, bottom=0.09, hspace=0.12)
    ax_f, ax_b = fig.subplots(2, 1, sharex=True)
    for i, r in aero:
        a, cfg, t = r.record.aero, r.model.config, r.record.time_s
        tt, yy = decimate_minmax(t, a["delivered_N"].sum(axis=1))
        ax_f.plot(tt, yy, color=f"C{i}", lw=0.8, label=f"{r.label} delivered")
        for values, style, what in ((a["delivered_N"], "-", "delivered"), (a["steady_N"], ":", "steady (map)")):
            tt, yy = decimate_minmax(t, 100.0 * front_share(values, cfg.loader_x_m, cfg.axle_x_m))
            ax_b.plot(tt, yy, color=f"C{i}", ls=style, lw=0.8, label=f"{r.label} {what}")
    ax_f.set_ylabel("total downforce [N]")
    ax_b.set(ylabel="aero balance [% front]", xlabel="time [s]")
    for ax in (ax_f, ax_b):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    ax_f.set_title("Aero load and balance")
    return _save(fig, path)


def car_figures(runs: Sequence["CarRunAnalysis"], out: Path, options: "CarReportOptions") -> list[str]:
    """Every figure of the report; returns the file names written."""
    files: list[str | None] = []
    for mode in sorted({m for r in runs for m in r.frf}):
        files.append(plot_mode_bode(out / f"bode_{mode}.png", runs, mode, options.min_coherence))
    for axle, corners in AXLE_CORNERS.items():
        files.append(plot_grip(out / f"grip_{axle}.png", runs, corners, f"Grip, {axle} axle: CPL variation against "
                               "frequency"))
    files.append(plot_grip(out / "grip_car.png", runs, range(4), "Grip, the car: CPL variation against frequency"))
    files.append(plot_cpl_histogram(out / "cpl_histogram.png", runs, options.threshold_fraction))
    files.append(plot_ride_heights(out / "ride_heights.png", runs))
    files.append(plot_dampers(out / "dampers.png", runs))
    files.append(plot_aero(out / "aero_balance.png", runs))
    return [f for f in files if f]
