"""Report figures (matplotlib, no pyplot: figures are plain ``Figure`` objects on Agg).

* ``plot_step`` - time responses to a road step, runs overlaid, model dashed
  (the paper's Fig. 27 sprung mass, Fig. 28 tyre deflection);
* ``plot_bode`` - gain and phase against frequency, data with model overlay and the
  estimate's quality (the paper's Figs. 21-22, gain and phase, in one figure);
* ``plot_tire_load_histogram`` - distribution of the total tyre load with the static
  load, the threshold and zero (lift-off) marked;
* ``plot_overview`` - the whole run (road, sprung, tyre load), min/max-decimated so a
  ten-minute record plots as fast as a short one.

Each function writes one PNG and returns its path. No pyplot means no global state
and no GUI backend, whatever MPLBACKEND says.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullFormatter

from .bode import BodeData, db, deg

__all__ = ["StepTrace", "BodeTrace", "plot_step", "plot_bode", "plot_tire_load_histogram", "plot_overview",
           "decimate_minmax"]

DPI = 110
# Fixed margins, not a layout engine: constrained layout doubled the drawing time of a report.
MARGINS = {"left": 0.1, "right": 0.97, "top": 0.92, "bottom": 0.12}
MAX_POINTS = 4000  # per line in overview plots (min/max pairs)


class StepTrace(NamedTuple):
    """One run's step window: time from the step [s], measured and model deviation [m]."""

    label: str
    t_s: np.ndarray
    measured: np.ndarray
    model: np.ndarray | None = None


class BodeTrace(NamedTuple):
    """One run's estimate and, optionally, the model at the same frequencies."""

    label: str
    data: BodeData
    model: np.ndarray | None = None
    model_label: str = "model"


def _save(fig: Figure, path: Path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path


def plot_step(path: Path, traces: Sequence[StepTrace], *, title: str, ylabel: str) -> Path:
    """Step responses in mm against time from the step, runs overlaid (Figs. 27-28)."""
    fig = Figure(figsize=(8, 4.5))
    fig.subplots_adjust(**MARGINS)
    ax = fig.add_subplot()
    for i, tr in enumerate(traces):
        color = f"C{i}"
        ax.plot(tr.t_s, 1e3 * tr.measured, color=color, lw=1.6, label=f"{tr.label} (measured)")
        if tr.model is not None:
            ax.plot(tr.t_s, 1e3 * tr.model, color=color, lw=1.0, ls="--", label=f"{tr.label} (model)")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set(xlabel="time from the step [s]", ylabel=ylabel, title=title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_bode(path: Path, traces: Sequence[BodeTrace], *, title: str, min_coherence: float | None = None) -> Path:
    """Gain [dB] and phase [deg] on a log frequency axis, plus the estimate's quality.

    Data points whose quality is below ``min_coherence`` are drawn faint.
    """
    fig = Figure(figsize=(8, 8))
    fig.subplots_adjust(**{**MARGINS, "top": 0.95, "bottom": 0.07, "hspace": 0.08})
    ax_g, ax_p, ax_c = fig.subplots(3, 1, sharex=True, height_ratios=[3, 3, 1.4])
    for i, tr in enumerate(traces):
        color, d = f"C{i}", tr.data
        good = d.coherence >= (min_coherence or 0.0)
        style = dict(marker="o", ms=3, ls="none") if d.method == "sine_dwell" else dict(lw=1.3)
        f, gain, phase = d.freq_hz, d.magnitude_db, deg(d.response)
        ax_g.plot(f, np.where(good, gain, np.nan), color=color, label=f"{tr.label} ({d.method})", **style)
        ax_g.plot(f, np.where(good, np.nan, gain), color=color, alpha=0.25, **style)
        ax_p.plot(f, np.where(good, phase, np.nan), color=color, **style)
        ax_p.plot(f, np.where(good, np.nan, phase), color=color, alpha=0.25, **style)
        if tr.model is not None:
            ax_g.plot(d.freq_hz, db(tr.model), color=color, ls="--", lw=1.0, label=f"{tr.label} {tr.model_label}")
            ax_p.plot(d.freq_hz, _near(deg(tr.model), phase), color=color, ls="--", lw=1.0)
        ax_c.plot(d.freq_hz, d.coherence, color=color, lw=1.0, **({"marker": "o", "ms": 3} if
                                                                  d.method == "sine_dwell" else {}))
    if min_coherence:
        ax_c.axhline(min_coherence, color="0.5", lw=0.6, ls=":")
    ax_g.set(ylabel="gain [dB]", title=title, xscale="log")
    ax_p.set(ylabel="phase [deg]")
    ax_c.set(ylabel="coherence", xlabel="frequency [Hz]", ylim=(0, 1.05))
    ax_c.xaxis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))  # all 8 minors cost ~1 s a figure
    ax_c.xaxis.set_minor_formatter(NullFormatter())
    for ax in (ax_g, ax_p, ax_c):
        ax.grid(True, which="both", alpha=0.3)
    ax_g.legend(fontsize=8)
    return _save(fig, path)


def _near(model_deg: np.ndarray, data_deg: np.ndarray) -> np.ndarray:
    """Model phase moved by whole turns to the branch of the data (same curve, same plot range)."""
    finite = np.isfinite(data_deg) & np.isfinite(model_deg)
    if not finite.any():
        return model_deg
    turns = np.round(np.median(data_deg[finite] - model_deg[finite]) / 360.0)
    return model_deg + 360.0 * turns


def plot_tire_load_histogram(path: Path, loads: Sequence[tuple[str, np.ndarray]], *, static_N: Sequence[float],
                             threshold_fraction: float, bins: int = 80) -> Path:
    """Histogram (fraction of time) of the total tyre load per run, static/threshold/zero marked."""
    fig = Figure(figsize=(8, 4.5))
    fig.subplots_adjust(**MARGINS)
    ax = fig.add_subplot()
    lo = min(float(np.min(x)) for _, x in loads)
    hi = max(float(np.max(x)) for _, x in loads)
    edges = np.linspace(min(lo, 0.0), hi, bins + 1)
    for i, ((label, load), static) in enumerate(zip(loads, static_N)):
        weights = np.full(load.size, 1.0 / load.size)
        ax.hist(load, bins=edges, weights=weights, color=f"C{i}", alpha=0.45, label=label)
        ax.axvline(static, color=f"C{i}", lw=1.2, label=f"{label} static {static:.0f} N")
        ax.axvline(threshold_fraction * static, color=f"C{i}", lw=1.0, ls=":",
                   label=f"{label} {threshold_fraction:g} x static")
    ax.axvline(0.0, color="k", lw=1.0, ls="--", label="lift-off (0 N)")
    ax.set(xlabel="total tyre load [N]", ylabel="fraction of time", title="Tyre (contact-patch) load")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def decimate_minmax(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most ~``max_points`` points that keep every bucket's min and max (the envelope)."""
    n = t.size
    if n <= max_points:
        return t, y
    per = int(np.ceil(2 * n / max_points))
    m = n // per
    yb = y[:m * per].reshape(m, per)
    tb = t[:m * per].reshape(m, per)
    i_min, i_max = yb.argmin(axis=1), yb.argmax(axis=1)
    first = np.minimum(i_min, i_max)
    second = np.maximum(i_min, i_max)
    rows = np.arange(m)
    tt = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    yy = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return tt, yy


def plot_overview(path: Path, runs: Sequence[tuple[str, np.ndarray, dict[str, np.ndarray]]],
                  spans: Sequence[Sequence[tuple[str, float, float]]] = ()) -> Path:
    """Whole runs: road and sprung (from its first sample) [mm] and total tyre load [N] against time.

    ``runs``: (label, time_s, {"road_m", "sprung_m", "tire_load_N"}); ``spans``: per run,
    (kind, t_start, t_stop) of its segments, shaded.
    """
    fig = Figure(figsize=(9, 6.5))
    fig.subplots_adjust(**{**MARGINS, "top": 0.94, "hspace": 0.1})
    axes = fig.subplots(3, 1, sharex=True)
    keys = (("road_m", 1e3, "road [mm]"), ("sprung_m", 1e3, "sprung from start [mm]"),
            ("tire_load_N", 1.0, "tyre load [N]"))
    for i, (label, t, ch) in enumerate(runs):
        for ax, (key, scale, _) in zip(axes, keys):
            if key in ch:
                tt, yy = decimate_minmax(t, ch[key])
                ax.plot(tt, scale * yy, color=f"C{i}", lw=0.8, label=label)
    for i, run_spans in enumerate(spans):
        for kind, a, b in run_spans:
            axes[0].axvspan(a, b, color="C2" if kind == "step" else "C4", alpha=0.08)
    for ax, (_, _, ylabel) in zip(axes, keys):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axes[0].set_title("Runs (shaded: green step windows, purple excitation windows)")
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(fontsize=8)
    return _save(fig, path)
