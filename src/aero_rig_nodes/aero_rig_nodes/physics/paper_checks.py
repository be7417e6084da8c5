"""Numbers the paper claims, recomputed from its own equations (used by the report and tests).

* the 10 mm road step with and without aero (Figs. 27-28) and its metrics;
* the "around 8 %" peak-reduction claim, with the variants one might suspect;
* the discretisation error of the aero filter at the rig's rates;
* the effect of the plant <-> aero-node sample delay against the continuous loop.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from .aero import TimeDomainModel
from .discretise import Method, discretisation_error
from .loop import equivalent_modes, node_loop_ss, simulate_node_loop
from .params import RigParams
from .plant import OfflineSimulator
from .quarter_car import quarter_car_ss, road_transfer_functions
from .response import Response, StepMetrics, simulate, step_metrics, step_response
from .vehicle.config import VehicleConfig
from .vehicle.statespace import car_ss

__all__ = ["StepComparison", "step_comparison", "ClaimVariant", "claim_variants", "span_for_peak_reduction",
           "DiscretisationRow", "discretisation_table", "LoopDelayRow", "loop_delay_table",
           "continuous_body_mode", "paper_corners_step"]


@dataclass(frozen=True)
class StepComparison:
    """Step responses without and with aero, and metrics of sprung disp. and tire compression."""

    step_m: float
    no_aero: Response
    aero: Response
    metrics: dict[str, dict[str, StepMetrics]]  # [case][signal]

    def peak_reduction_pct(self, signal: str = "sprung_disp_m") -> float:
        """How much smaller (in %) the aero model's extremum |peak| is, from static equilibrium.

        Sprung displacement: the first maximum (15 mm for 10 mm of road). Tire
        compression: the rebound minimum (it starts at +10 mm in both models).
        """
        a, n = self.metrics["aero"][signal], self.metrics["no_aero"][signal]
        return 100.0 * (1.0 - abs(a.peak) / abs(n.peak))


def step_comparison(rig: RigParams, *, model: TimeDomainModel = "jones_low_k", step_m: float = 0.010,
                    t_end_s: float = 3.0, dt_s: float = 1e-4) -> StepComparison:
    """The paper's sec. 5.3 test: road step, quarter car without and with the wing."""
    qc = rig.quarter_car
    runs = {"no_aero": step_response(qc, None, step_m=step_m, t_end_s=t_end_s, dt_s=dt_s),
            "aero": step_response(qc, rig.wing, model=model, step_m=step_m, t_end_s=t_end_s, dt_s=dt_s)}
    finals = {"sprung_disp_m": step_m, "tire_compression_m": 0.0}
    metrics = {case: {sig: step_metrics(r.t_s, r[sig], final=fin) for sig, fin in finals.items()}
               for case, r in runs.items()}
    return StepComparison(step_m, runs["no_aero"], runs["aero"], metrics)


@dataclass(frozen=True)
class ClaimVariant:
    """One way of reading the 8 % claim: what is compared, and the % it gives."""

    label: str
    reduction_pct: float


def _sprung_peak(rig: RigParams, model: TimeDomainModel | None, scale: float = 1.0,
                 t_end_s: float = 3.0, dt_s: float = 2e-4) -> float:
    f1, _ = road_transfer_functions(rig.quarter_car, rig.wing if model else None, model or "jones_low_k",
                                    aero_scale=scale)
    t = np.arange(int(t_end_s / dt_s) + 1) * dt_s
    return float(np.max(control.step_response(f1, t).outputs))


def claim_variants(rig: RigParams, comparison: StepComparison) -> list[ClaimVariant]:
    """Peak reductions under the paper's equations and under plausible misreadings."""
    base = _sprung_peak(rig, None)
    out = [ClaimVariant("sprung peak, Jones k<=0.5 set (the paper's equations)",
                        comparison.peak_reduction_pct("sprung_disp_m"))]
    for label, model, scale in [("sprung peak, Jones k>0.5 set", "jones_high_k", 1.0),
                                ("sprung peak, quasi-steady C = 1", "quasi_steady", 1.0),
                                ("sprung peak, aero force with the wrong sign (-H)", "jones_low_k", -1.0)]:
        out.append(ClaimVariant(label, 100.0 * (1.0 - _sprung_peak(rig, model, scale) / base)))
    over = {c: comparison.metrics[c]["sprung_disp_m"].overshoot_pct for c in ("no_aero", "aero")}
    out.append(ClaimVariant("sprung overshoot above 10 mm (not the peak)",
                            100.0 * (1 - over["aero"] / over["no_aero"])))
    out.append(ClaimVariant("tire-deflection rebound peak (Fig. 28; starts at +10 mm in both)",
                            comparison.peak_reduction_pct("tire_compression_m")))
    return out


def span_for_peak_reduction(rig: RigParams, target_pct: float = 8.0) -> float:
    """Wing span [m] (same chord, speed) at which the sprung step peak drops by ``target_pct``."""
    base = _sprung_peak(rig, None)

    def gap(span: float) -> float:
        wing = dataclasses.replace(rig.wing, span_m=span)
        return 100.0 * (1.0 - _sprung_peak(rig.replace(wing=wing), "jones_low_k") / base) - target_pct

    return float(brentq(gap, 0.1, 10.0, xtol=1e-3))


@dataclass(frozen=True)
class DiscretisationRow:
    method: str
    prewarp_hz: float | None
    rate_hz: float
    freqs_hz: tuple[float, ...]
    mag_err_db: tuple[float, ...]
    phase_err_deg: tuple[float, ...]


def discretisation_table(rig: RigParams, rates_hz: tuple[float, ...], freqs_hz: tuple[float, ...],
                         methods: tuple[tuple[Method, float | None], ...]) -> list[DiscretisationRow]:
    """Aero-filter error (discrete / continuous) for each method x rate at ``freqs_hz``."""
    rows = []
    for method, prewarp in methods:
        for rate in rates_hz:
            mag, ph = discretisation_error(rig.wing, 1.0 / rate, method, freqs_hz, prewarp)
            rows.append(DiscretisationRow(method, prewarp, rate, tuple(freqs_hz), tuple(mag), tuple(ph)))
    return rows


@dataclass(frozen=True)
class LoopDelayRow:
    """Node loop (sample-held aero feedback) against the continuous loop, 10 mm road step."""

    rate_hz: float
    delay_samples: int
    peak_mm: float
    peak_continuous_mm: float
    max_abs_diff_um: float
    max_abs_tire_load_diff_N: float
    mode_hz: float
    mode_zeta: float


def loop_delay_table(rig: RigParams, rates_hz: tuple[float, ...], delays: tuple[int, ...] = (0, 1), *,
                     method: Method = "tustin", step_m: float = 0.010,
                     t_end_s: float = 3.0) -> list[LoopDelayRow]:
    """Peak, worst difference and body-mode (f, zeta) of the node loop vs continuous, per rate."""
    rows = []
    for rate in rates_hz:
        dt = 1.0 / rate
        n = int(round(t_end_s * rate))
        reference = OfflineSimulator(rig, dt, outputs=("sprung_disp_m", "tire_load_change_N"))
        cont = reference.run(np.full(n + 1, step_m))[1:]  # continuous loop at t_k+1
        for d in delays:
            loop = simulate_node_loop(rig, np.full(n, step_m), dt, method, delay_samples=d)
            sysd = node_loop_ss(rig, dt, method, None, "jones_low_k", d)
            f_n, zeta = equivalent_modes(np.linalg.eigvals(np.asarray(sysd.A)), dt)[0]
            rows.append(LoopDelayRow(rate, d, 1e3 * loop[:, 0].max(), 1e3 * cont[:, 0].max(),
                                     1e6 * np.max(np.abs(loop[:, 0] - cont[:, 0])),
                                     float(np.max(np.abs(loop[:, 8] - cont[:, 1]))), f_n, zeta))
    return rows


def continuous_body_mode(rig: RigParams, model: TimeDomainModel | None = "jones_low_k") -> tuple[float, float]:
    """(f_n Hz, zeta) of the quarter car's lowest oscillatory mode, continuous model."""
    sys = quarter_car_ss(rig.quarter_car, rig.wing if model else None, model or "jones_low_k")
    return equivalent_modes(sys.poles())[0]


def paper_corners_step(config: VehicleConfig, rig: RigParams, step_m: float = 0.010) -> dict[str, tuple[float, float, float]]:
    """(peak of corner FL, peak of the quarter car [mm], max |difference| [m]) per aero case, heave step."""
    t = np.arange(20001) * 1e-4
    out = {}
    for aero in ("none", "transient"):
        run = simulate(car_ss(config, aero), t, {f"road_m[{c}]": step_m for c in config.corner_names},
                       outputs=["sprung_disp_m[FL]"])
        quarter = simulate(quarter_car_ss(rig.quarter_car, rig.wing if aero != "none" else None), t,
                           {"road_m": step_m}, outputs=["sprung_disp_m"])
        out[aero] = (1e3 * float(run["sprung_disp_m[FL]"].max()), 1e3 * float(quarter["sprung_disp_m"].max()),
                     float(np.max(np.abs(run["sprung_disp_m[FL]"] - quarter["sprung_disp_m"]))))
    return out
