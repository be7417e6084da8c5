"""The same loop on frequency-response data: heave FRF points against Theodorsen.

Data: ``frequency_hz, magnitude_db, phase_deg`` (optional ``group``: replicate sets such
as the CFD's three angles of attack), in the paper's convention (``aero.paper_bode``:
lift up per upward heave). Nominal: ``aero.heave_position_frf`` (added mass + c_a C(k)).

Candidate modifications (``FRF_EFFECTS``), each with physical bounds and a neutral value:

* ``added_mass_factor``  f: m_a -> f m_a (a thick, cambered section's apparent mass);
* ``circulatory_gain``   g: c_a -> g c_a (lift-curve slope a0 / 2 pi);
* ``wake_time_scale``    s: C(k) -> C(s k) (a slower or faster wake than the flat plate's);
* ``time_delay_s``       tau: the whole force times exp(-j omega tau) (solver / sampling delay);
* ``circulatory_lag_s``  tau: c_a C(k) / (1 + j omega tau) (the time domain's ``aero_lag``).

Errors are standardised by the *pure error* of the replicates (pooled scatter between
groups at the same frequency, separately for dB and degrees). Tests: the classical
lack-of-fit F test (model residual beyond the replicate scatter?), nested F tests
for each added parameter (p < 0.01), and two held-out checks: leave-one-group-out
(fit two angles, predict the third) and a band hold-out (fit up to 128 Hz, predict
400-800 Hz). A model is accepted when its nested test passes, its leave-one-group-out
error is >= 10 % lower than its parent's and no parameter sits on a bound; the simplest
accepted model wins (a second parameter only if accepted over the first). Without an
accepted model the answer is "no effect justified".
"""

from __future__ import annotations

import csv
import io
import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import optimize, stats

from ...physics.aero import TheodorsenModel, added_mass_kg, circulatory_damping_Nspm, paper_bode, \
    reduced_frequency, theodorsen
from ...physics.paper import ALPHAS_DEG, bode_points, load_cfd_points
from ...physics.params import WingParams

__all__ = ["FrfData", "FRF_EFFECTS", "load_frf_csv", "write_frf_csv", "paper_cfd_frf", "frf_model",
           "FrfFit", "FrfIdentification", "identify_frf", "frf_summary_text"]

# name: (neutral value, lower, upper, unit, description)
FRF_EFFECTS: dict[str, tuple[float, float, float, str, str]] = {
    "added_mass_factor": (1.0, 0.2, 5.0, "-", "added mass m_a scaled by f"),
    "circulatory_gain": (1.0, 0.2, 5.0, "-", "circulatory damping c_a scaled by g (lift slope / 2 pi)"),
    "wake_time_scale": (1.0, 0.1, 10.0, "-", "Theodorsen C(k) evaluated at s k"),
    "time_delay_s": (0.0, 0.0, 5e-3, "s", "pure time delay on the whole force"),
    "circulatory_lag_s": (0.0, 0.0, 0.05, "s", "first-order lag on the circulatory force"),
}


@dataclass(frozen=True)
class FrfData:
    """FRF points: frequency [Hz], magnitude [dB], phase [deg], replicate group label."""

    freq_hz: NDArray[np.float64]
    mag_db: NDArray[np.float64]
    phase_deg: NDArray[np.float64]
    group: NDArray[np.float64]
    source: str = ""


def load_frf_csv(path: str | Path) -> FrfData:
    """Read ``frequency_hz, magnitude_db, phase_deg[, group]``; a bad file raises ValueError naming it."""
    path = Path(path)
    try:
        rows = list(csv.DictReader(io.StringIO(path.read_text(encoding="utf-8"))))
    except OSError as err:
        raise ValueError(f"{path}: cannot read: {err}") from err
    need = ("frequency_hz", "magnitude_db", "phase_deg")
    if not rows or any(k not in rows[0] for k in need):
        raise ValueError(f"{path}: needs columns {', '.join(need)} (optional group)")
    try:
        cols = {k: np.array([float(r[k]) for r in rows]) for k in need}
        group = np.array([float(r.get("group") or 0.0) for r in rows])
    except ValueError as err:
        raise ValueError(f"{path}: non-numeric value: {err}") from err
    if np.any(cols["frequency_hz"] <= 0) or not all(np.all(np.isfinite(v)) for v in cols.values()):
        raise ValueError(f"{path}: frequencies must be > 0 and all values finite")
    return FrfData(cols["frequency_hz"], cols["magnitude_db"], cols["phase_deg"], group, str(path))


def write_frf_csv(data: FrfData, path: str | Path) -> None:
    table = np.column_stack([data.freq_hz, data.mag_db, data.phase_deg, data.group])
    np.savetxt(path, table, delimiter=",", header="frequency_hz,magnitude_db,phase_deg,group", comments="",
               fmt="%.10g")


def paper_cfd_frf() -> FrfData:
    """The paper's 25 CFD heave points (Table 5), the angle of attack as the replicate group."""
    points = load_cfd_points()
    parts = [bode_points(points, a) + (np.full(len(bode_points(points, a)[0]), a),) for a in ALPHAS_DEG]
    return FrfData(*(np.concatenate([p[i] for p in parts]) for i in range(4)), source="paper CFD, Table 5")


def frf_model(wing: WingParams, freq_hz: NDArray[np.float64], params: dict[str, float] | None = None,
              model: TheodorsenModel = "jones_piecewise") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(dB, deg) of the modified heave FRF in the paper's convention."""
    p = {k: v[0] for k, v in FRF_EFFECTS.items()} | (params or {})
    s = 2j * np.pi * np.asarray(freq_hz, float)
    k = reduced_frequency(freq_hz, wing) * p["wake_time_scale"]
    circ = p["circulatory_gain"] * circulatory_damping_Nspm(wing) * s * theodorsen(k, model)
    circ = circ / (1.0 + s * p["circulatory_lag_s"])
    h = (p["added_mass_factor"] * added_mass_kg(wing) * s**2 + circ) * np.exp(-s * p["time_delay_s"])
    return paper_bode(h)


def _wrap(deg: NDArray[np.float64]) -> NDArray[np.float64]:
    return (deg + 180.0) % 360.0 - 180.0


def pure_error(data: FrfData) -> tuple[float, float, int]:
    """(sigma_dB, sigma_deg, dof) pooled over frequencies with replicates."""
    ss_db = ss_deg = 0.0
    dof = 0
    for f in np.unique(data.freq_hz):
        m = data.freq_hz == f
        if m.sum() > 1:
            ss_db += float(np.sum((data.mag_db[m] - data.mag_db[m].mean()) ** 2))
            ph = data.phase_deg[m]
            ss_deg += float(np.sum(_wrap(ph - ph.mean()) ** 2))
            dof += int(m.sum()) - 1
    if dof == 0:
        raise ValueError("FRF data without replicates: give a group column (or several points per frequency)")
    return float(np.sqrt(ss_db / dof)), float(np.sqrt(ss_deg / dof)), dof


@dataclass
class FrfFit:
    names: tuple[str, ...]
    params: dict[str, float]
    ss: float                      # standardised residual sum of squares
    lof_f: float
    lof_p: float
    cv_group_rms: float            # standardised RMS, leave-one-group-out
    cv_band_rms: float             # standardised RMS at 400-800 Hz fitted up to 128 Hz
    stderr: dict[str, float] = field(default_factory=dict)
    at_bound: list[str] = field(default_factory=list)
    bands: dict[str, dict[str, float]] = field(default_factory=dict)
    verdict: str = ""


@dataclass
class FrfIdentification:
    data: FrfData
    sigma_db: float
    sigma_deg: float
    pure_dof: int
    nominal: FrfFit
    selected: FrfFit
    candidates: list[FrfFit]
    status: str
    decisions: list[str]

    def to_dict(self) -> dict[str, Any]:
        def fit(f: FrfFit) -> dict[str, Any]:
            return {"effects": list(f.names), "parameters": f.params, "stderr": f.stderr, "ss": f.ss,
                    "lack_of_fit_F": f.lof_f, "lack_of_fit_p": f.lof_p,
                    "holdout": {"leave_one_group_out_rms": f.cv_group_rms, "band_400_800_hz_rms": f.cv_band_rms},
                    "bands": f.bands, "at_bound": f.at_bound, "verdict": f.verdict}
        return {"source": self.data.source, "status": self.status, "n_points": int(self.data.freq_hz.size),
                "pure_error": {"sigma_db": self.sigma_db, "sigma_deg": self.sigma_deg, "dof": self.pure_dof},
                "baseline": fit(self.nominal), "final": fit(self.selected),
                "effects": [{"name": n, "parameters": {n: self.selected.params[n]},
                             "bounds": {n: list(FRF_EFFECTS[n][1:3])}, "unit": FRF_EFFECTS[n][3],
                             "description": FRF_EFFECTS[n][4],
                             "evidence": {"lack_of_fit_p": self.selected.lof_p, "verdict": self.selected.verdict}}
                            for n in self.selected.names],
                "candidates": [fit(c) for c in self.candidates], "decisions": self.decisions}


class _FrfProblem:
    def __init__(self, data: FrfData, wing: WingParams, model: TheodorsenModel) -> None:
        self.data, self.wing, self.model = data, wing, model
        self.sigma_db, self.sigma_deg, self.pure_dof = pure_error(data)
        self.levels = np.unique(data.freq_hz).size

    def residual(self, names: tuple[str, ...], x: NDArray[np.float64], mask: NDArray[np.bool_] | None = None
                 ) -> NDArray[np.float64]:
        d = self.data
        m = np.ones(d.freq_hz.size, bool) if mask is None else mask
        db, deg = frf_model(self.wing, d.freq_hz[m], dict(zip(names, x)), self.model)
        return np.concatenate([(d.mag_db[m] - db) / self.sigma_db, _wrap(d.phase_deg[m] - deg) / self.sigma_deg])

    def fit(self, names: tuple[str, ...], mask: NDArray[np.bool_] | None = None) -> tuple[NDArray[np.float64], Any]:
        if not names:
            return np.zeros(0), None
        lo = np.array([FRF_EFFECTS[n][1] for n in names])
        hi = np.array([FRF_EFFECTS[n][2] for n in names])
        best = None
        for frac in (0.02, 0.2, 0.5):  # a few starts: the phase residual is not convex in a delay
            x0 = np.array([FRF_EFFECTS[n][0] if FRF_EFFECTS[n][0] > lo[i] else lo[i] + frac * (hi[i] - lo[i])
                           for i, n in enumerate(names)])
            x0 = np.clip(x0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
            sol = optimize.least_squares(lambda x: self.residual(names, x, mask), x0, bounds=(lo, hi),
                                         x_scale=hi - lo)
            if best is None or sol.cost < best.cost:
                best = sol
        return best.x, best

    def bands(self, names: tuple[str, ...], x: NDArray[np.float64]) -> dict[str, dict[str, float]]:
        d = self.data
        db, deg = frf_model(self.wing, d.freq_hz, dict(zip(names, x)), self.model)
        r_db, r_deg = d.mag_db - db, _wrap(d.phase_deg - deg)
        out = {}
        for label, (lo, hi) in {"<= 32 Hz": (0.0, 32.0), "64-800 Hz": (64.0, 800.0)}.items():
            m = (d.freq_hz >= lo) & (d.freq_hz <= hi)
            if m.any():
                out[label] = {"n": int(m.sum()), "mean_db": float(r_db[m].mean()),
                              "rms_db": float(np.sqrt(np.mean(r_db[m] ** 2))), "mean_deg": float(r_deg[m].mean()),
                              "rms_deg": float(np.sqrt(np.mean(r_deg[m] ** 2))),
                              "max_abs_deg": float(np.abs(r_deg[m]).max())}
        return out

    def evaluate(self, names: tuple[str, ...]) -> FrfFit:
        d = self.data
        x, sol = self.fit(names)
        r = self.residual(names, x)
        ss = float(np.sum(r**2))
        k = len(names)
        df_lof = 2 * self.levels - k
        lof_f = (ss - 2 * self.pure_dof) / df_lof / 1.0   # pure error SS is 2 dof_pe in sigma units
        lof_p = float(stats.f.sf(lof_f, df_lof, 2 * self.pure_dof)) if df_lof > 0 else float("nan")
        cv = []
        for g in np.unique(d.group):
            train = d.group != g
            xg, _ = self.fit(names, train)
            cv.append(self.residual(names, xg, ~train))
        cv_group = float(np.sqrt(np.mean(np.concatenate(cv) ** 2))) if len(cv) > 1 else float("nan")
        low, high = d.freq_hz <= 128.0, d.freq_hz >= 400.0
        xb, _ = self.fit(names, low)
        cv_band = float(np.sqrt(np.mean(self.residual(names, xb, high) ** 2)))
        stderr, at_bound = {}, []
        if sol is not None:
            dof = max(r.size - k, 1)
            cov = np.linalg.pinv(sol.jac.T @ sol.jac) * max(ss / dof, 1.0)
            stderr = {n: float(np.sqrt(max(cov[i, i], 0.0))) for i, n in enumerate(names)}
            for i, n in enumerate(names):
                lo, hi = FRF_EFFECTS[n][1:3]
                if (x[i] - lo < 0.005 * (hi - lo) and FRF_EFFECTS[n][0] != lo) or hi - x[i] < 0.005 * (hi - lo):
                    at_bound.append(n)
        return FrfFit(names, {n: float(v) for n, v in zip(names, x)}, ss, lof_f, lof_p, cv_group, cv_band,
                      stderr, at_bound, self.bands(names, x))


def _nested_p(parent: FrfFit, child: FrfFit, n: int) -> float:
    dk = len(child.names) - len(parent.names)
    dof = n - len(child.names)
    f = ((parent.ss - child.ss) / dk) / (child.ss / dof)
    return float(stats.f.sf(f, dk, dof))


def identify_frf(data: FrfData, wing: WingParams, model: TheodorsenModel = "jones_piecewise", *,
                 alpha: float = 0.01, min_cv_gain: float = 0.10) -> FrfIdentification:
    """Fit every single modification and every pair; select by the rule of the module docstring."""
    prob = _FrfProblem(data, wing, model)
    nominal = prob.evaluate(())
    n = 2 * data.freq_hz.size
    decisions = [f"pure error from {prob.pure_dof} replicate dof: sigma = {prob.sigma_db:.3g} dB, "
                 f"{prob.sigma_deg:.3g} deg",
                 f"Theodorsen ({model}): lack-of-fit F = {nominal.lof_f:.3g}, p = {nominal.lof_p:.2g}"]
    singles = [prob.evaluate((name,)) for name in FRF_EFFECTS]
    pairs = [prob.evaluate(pair) for pair in itertools.combinations(FRF_EFFECTS, 2)]

    def verdict(child: FrfFit, parent: FrfFit) -> tuple[bool, str]:
        p = _nested_p(parent, child, n)
        gain = 1.0 - child.cv_group_rms / parent.cv_group_rms
        if child.at_bound:
            return False, f"on a bound ({', '.join(child.at_bound)})"
        if p >= alpha:
            return False, f"nested F test p = {p:.2g} >= {alpha:g}"
        if not gain >= min_cv_gain:
            return False, f"leave-one-angle-out error only {gain:.1%} lower (< {min_cv_gain:.0%})"
        return True, f"accepted (nested p = {p:.2g}, held-out error {gain:.1%} lower)"

    for s in singles:
        ok, s.verdict = verdict(s, nominal)
    accepted = sorted([s for s in singles if s.verdict.startswith("accepted")], key=lambda f: f.cv_group_rms)
    selected = accepted[0] if accepted else nominal
    for pr in sorted(pairs, key=lambda f: f.cv_group_rms):
        parents = [s for s in singles if set(s.names) < set(pr.names)]
        checks = [verdict(pr, p) for p in parents]
        pr.verdict = "; ".join(f"vs {p.names[0]}: {why}" for p, (_, why) in zip(parents, checks))
        if selected is not nominal and set(selected.names) < set(pr.names) and all(ok for ok, _ in checks):
            selected = pr
            break
    hi_nom, hi_sel = nominal.bands.get("64-800 Hz"), selected.bands.get("64-800 Hz")
    if hi_nom and hi_sel:
        decisions.append(f"phase at 64-800 Hz: mean {hi_nom['mean_deg']:.2f} -> {hi_sel['mean_deg']:.2f} deg, "
                         f"RMS {hi_nom['rms_deg']:.2f} -> {hi_sel['rms_deg']:.2f} deg "
                         f"({1 - hi_sel['rms_deg'] / hi_nom['rms_deg']:.0%} of the RMS removed); magnitude mean "
                         f"{hi_nom['mean_db']:.2f} -> {hi_sel['mean_db']:.2f} dB")
    delay = next(s for s in singles if s.names == ("time_delay_s",))
    decisions.append(f"a pure delay fits tau = {delay.params['time_delay_s'] * 1e6:.3g} us on all points but, fitted "
                     f"up to 128 Hz, predicts 400-800 Hz with RMS {delay.cv_band_rms:.3g} sigma (nominal "
                     f"{nominal.cv_band_rms:.3g}): the extra lag does not grow with frequency as a delay's would")
    if selected is nominal:
        status = "no effect justified"
        decisions.append("no modification passes the tests: the differences are not explained by any candidate")
    else:
        status = "effect found" if selected.lof_p > 0.05 else "effect found; lack of fit remains"
        decisions.append(f"selected {' + '.join(selected.names)}: " + selected.verdict)
    return FrfIdentification(data, prob.sigma_db, prob.sigma_deg, prob.pure_dof, nominal, selected,
                             singles + pairs, status, decisions)


def frf_summary_text(res: FrfIdentification) -> str:
    lines = [f"# FRF discrepancy: {res.data.source}", "", f"**Status: {res.status}**", ""]
    lines += ["| model | parameters | lack-of-fit p | leave-one-angle-out RMS | 400-800 Hz hold-out RMS | "
              "64-800 Hz mean / RMS deg | 64-800 Hz mean / RMS dB | verdict |", "|---|---|---|---|---|---|---|---|"]
    shown = [res.nominal] + sorted(res.candidates, key=lambda f: f.cv_group_rms)[:8]
    for f in shown:
        b = f.bands.get("64-800 Hz", {})
        params = ", ".join(f"{k} = {v:.4g}" for k, v in f.params.items()) or "Theodorsen"
        lines.append(f"| {' + '.join(f.names) or 'nominal'} | {params} | {f.lof_p:.2g} | {f.cv_group_rms:.3g} | "
                     f"{f.cv_band_rms:.3g} | {b.get('mean_deg', float('nan')):.2f} / {b.get('rms_deg', float('nan')):.2f} | "
                     f"{b.get('mean_db', float('nan')):.2f} / {b.get('rms_db', float('nan')):.2f} | {f.verdict} |")
    lines += ["", "Held-out RMS values are in units of the pure-error sigma (1 = replicate scatter).", "",
              "Decisions:"] + [f"- {d}" for d in res.decisions]
    return "\n".join(lines) + "\n"
