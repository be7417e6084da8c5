"""The discrepancy loop's problem: one record against one nominal model.

``Problem`` holds the record's channels (``CHANNELS``: what is measured and how it maps onto
the model's outputs), the fit and held-out segments, the record's aero loop and input hold,
the known forces, the fitted sensor offsets and noise, and simulates any model of effects on
the record (``predict``) and prices it (``costs``). ``ModelFit`` is one fitted model,
``Identification`` the loop's answer, ``SelectionRule`` the thresholds it decides by.
``corrected_model`` turns an answer back into a params file's model.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ...physics.effects import FORCE_FIELDS, INPUT_HOLDS, MODEL_OUTPUTS, EffectSet, EffectSimulator, static_outputs
from ...physics.effects.parameter_errors import ParameterErrorEffect
from ...physics.aero import steady_downforce_N
from ...physics.params import RigParams
from ..measured import KNOWN_FORCES, MeasuredDataError, MeasuredRecord
from .residual import ChannelResidual, analyse_channel, autocorrelation

__all__ = ["Channel", "CHANNELS", "AERO_LOOPS", "NUMERICAL_PRECISION", "SelectionRule", "ModelFit", "Identification",
           "Problem", "describe_input", "describe_aero_loop", "residuals_of", "corrected_model"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Channel:
    """A measured channel and the model output it is compared with."""

    name: str
    column: str     # MeasuredRecord channel
    output: str     # MODEL_OUTPUTS name
    unit: str


CHANNELS = (Channel("sprung", "sprung_m", "sprung_disp_m", "m"),
            Channel("unsprung", "unsprung_m", "unsprung_disp_m", "m"),
            Channel("tire_load", "tire_force_N", "tire_load_change_N", "N"),
            Channel("aero_force", "aero_force_N", "aero_force_N", "N"),
            Channel("sprung_acc", "sprung_acc_mps2", "sprung_acc_mps2", "m/s^2"))


# How the record's aero force came about -> the simulator's aero mode. ``sampled``: the rig's
# node graph (the loader's force over a tick from the heave velocity at its start, through the
# discrete Theodorsen filter; ``physics.loop``), what ``analysis.from_bag`` records in
# ``meta["aero_loop"]``; ``continuous``: force from the heave velocity at every instant (a
# DAQ record unless told otherwise); ``none``: no wing (a bag recorded with aero off).
AERO_LOOPS = {"continuous": "internal", "sampled": "sampled", "none": "none"}
# Relative precision of the simulated outputs: the floor of a channel's noise sigma.
NUMERICAL_PRECISION = 1e-9


@dataclass(frozen=True)
class SelectionRule:
    """The numbers of the selection rule (module docstring)."""

    noise_excess: float = 0.05
    significance: float = 1e-3
    min_gain: float = 0.10
    min_gain_unexplained: float = 0.5  # ... when the model's own residual is still not noise-like
    claim_fraction: float = 0.9
    min_t: float = 3.0
    bound_margin: float = 0.005   # fraction of the range that counts as "on the bound"
    max_effects: int = 2


@dataclass
class ModelFit:
    """One candidate model: the effects added to the nominal, its costs and evidence."""

    added: EffectSet
    j_fit: float
    j_hold: float
    n_params: int
    stderr: dict[str, dict[str, float]] = field(default_factory=dict)
    at_bound: list[str] = field(default_factory=list)
    stage: str = "refined"
    notes: list[str] = field(default_factory=list)

    @property
    def names(self) -> tuple[str, ...]:
        return self.added.names


@dataclass
class Identification:
    """Everything ``identify`` found (``report.py`` turns it into text, JSON and YAML)."""

    problem: "Problem"
    status: str
    baseline: ModelFit
    selected: ModelFit
    screen: list[dict]
    candidates: list[ModelFit]
    decisions: list[str]
    baseline_residuals: dict[str, ChannelResidual]
    final_residuals: dict[str, ChannelResidual]
    rule: SelectionRule


# The fit and the held-out parts need enough samples for a noise estimate and a fair score.
MIN_SEGMENT_SAMPLES = 500


class Problem:
    """The record, the nominal model and the cost: fit and held-out segments, weights."""

    def __init__(self, record: MeasuredRecord, rig: RigParams, base: EffectSet | None = None, *,
                 fit_fraction: float = 0.6, warmup_s: float = 1.0, channels: Sequence[str] | None = None,
                 aero_loop: str | None = None, input_hold: str | None = None,
                 zero_unknown: Sequence[str] | None = None) -> None:
        self.record, self.base = record, base or EffectSet()
        self.dt_s = record.dt_s
        self.aero_loop = _aero_loop(record, aero_loop)
        self.input_hold = _input_hold(record, self.aero_loop, input_hold)
        if record.has("speed_mps"):  # the air speed the wing saw (mean; the model is LTI)
            rig = rig.replace(wing=dataclasses.replace(rig.wing, air_speed_mps=float(np.mean(record["speed_mps"]))))
        self.rig = rig
        self.road = np.asarray(record["road_m"], float)
        self.channels = [c for c in CHANNELS if record.has(c.column) and (channels is None or c.name in channels)]
        self.y = np.column_stack([record[c.column] for c in self.channels])
        self.cols = [MODEL_OUTPUTS.index(c.output) for c in self.channels]
        self.known_forces = _known_forces(record)  # (N, 5) or None: inputs, not effects
        self.zero_unknown = _zero_unknown(record, zero_unknown)
        # Channels whose zero is not the contract's: a constant offset is fitted for them only.
        self.offset = np.array([c.column in self.zero_unknown for c in self.channels])
        n = self.road.size
        start = min(int(round(warmup_s / self.dt_s)), n // 4)
        split = start + int(round(fit_fraction * (n - start)))
        self.fit = np.zeros(n, bool)
        self.hold = np.zeros(n, bool)
        n_fit, n_hold = split - start, n - split
        if min(n_fit, n_hold) < MIN_SEGMENT_SAMPLES:
            need_s = (start + MIN_SEGMENT_SAMPLES / min(fit_fraction, 1 - fit_fraction)) * self.dt_s
            raise MeasuredDataError(
                f"{record.source}: too short for the discrepancy loop: {n} samples give {n_fit} to fit and "
                f"{n_hold} held out; each needs at least {MIN_SEGMENT_SAMPLES} (record at least {need_s:.2g} s "
                f"at {1 / self.dt_s:.0f} Hz)")
        self.fit[start:split], self.hold[split:] = True, True
        self.split, self.start = split, start
        self.sigma = np.ones(len(self.channels))
        self.noise_free = np.zeros(len(self.channels), bool)  # sigma at the numerical floor (set by identify)
        self.n_sims = 0

    # ---- model evaluation ----------------------------------------------------------------
    def simulator(self, added: EffectSet, substeps: int | None = None) -> EffectSimulator:
        loop = self.aero_loop
        return EffectSimulator(self.rig, self.base + added, self.dt_s, substeps=substeps, aero=AERO_LOOPS[loop["loop"]],
                               discretisation=loop.get("discretisation", "tustin"),
                               prewarp_hz=loop.get("prewarp_hz"), input_hold=self.input_hold)

    def static(self, added: EffectSet) -> NDArray[np.float64]:
        """The model's static equilibrium from the contract's zero (``static_outputs``)."""
        return static_outputs(self.rig, self.base + added, AERO_LOOPS[self.aero_loop["loop"]])

    def predict(self, added: EffectSet, upto: int | None = None) -> NDArray[np.float64]:
        """The model's outputs from the contract's zero: the dynamics plus the equilibrium."""
        self.n_sims += 1
        known = None if self.known_forces is None else self.known_forces[:upto]
        return self.simulator(added).run(self.road[:upto], known_forces=known).outputs + self.static(added)

    def weighted_residual(self, outputs: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N', nc) residual / sigma (N' = len(outputs)); the fit-segment mean is removed
        only on the zero-unknown channels (the others' zero is the contract's: data)."""
        n = outputs.shape[0]
        r = self.y[:n] - outputs[:, self.cols]
        if self.offset.any():
            fit = self.fit[:n]
            r[:, self.offset] -= r[fit][:, self.offset].mean(axis=0)
        return r / self.sigma

    def costs(self, outputs: NDArray[np.float64]) -> tuple[float, float]:
        w = self.weighted_residual(outputs)
        return float(np.sum(w[self.fit] ** 2)), float(np.sum(w[self.hold] ** 2))

    @property
    def n_noisy(self) -> int:
        """Channels whose residual is expected to be unit-variance noise: those with sensor
        noise (a noise-free channel reproduced to rounding adds ~0 to J, not 1 per sample)."""
        return int(np.count_nonzero(~self.noise_free)) or len(self.channels)

    @property
    def n_fit(self) -> int:
        return int(self.fit.sum()) * self.n_noisy

    @property
    def n_hold(self) -> int:
        return int(self.hold.sum()) * self.n_noisy

    def excess(self, j_hold: float) -> float:
        return j_hold / self.n_hold - 1.0

    def inflation(self, outputs: NDArray[np.float64], lags: int = 50) -> float:
        """N / N_eff of the held-out weighted residual (Bartlett: 1 + 2 sum rho_k), >= 1."""
        w = self.weighted_residual(outputs)[self.hold]
        infl = [1.0 + 2.0 * float(np.sum(autocorrelation(w[:, i], lags))) for i in range(w.shape[1])]
        return max(1.0, float(np.average(infl, weights=np.sum(w**2, axis=0) + 1e-12)))


def _input_hold(record: MeasuredRecord, loop: Mapping, override: str | None) -> str:
    """The road between samples: ``override`` (the CLI's ``--input-hold``), else the record's
    ``meta["input_hold"]`` (a rig bag says ``zoh``: its posts hold each tick), else ``zoh``
    for the rig's sampled loop and ``cubic`` for a DAQ record (samples of a continuous road,
    through which a cubic interpolates to O(dt^4); ``foh``, straight lines, is O(dt^2) and at
    500 Hz with 5 um noise its error alone reached X = 0.05)."""
    hold = override or (record.meta or {}).get("input_hold") or ("zoh" if loop["loop"] == "sampled" else "cubic")
    if hold not in INPUT_HOLDS:
        raise ValueError(f"input hold {hold!r}: must be one of {', '.join(INPUT_HOLDS)}")
    if hold != "zoh" and loop["loop"] == "sampled":
        raise ValueError(f"input hold {hold!r} with the sampled aero loop: the rig's posts hold each tick's road")
    return str(hold)


def _known_forces(record: MeasuredRecord) -> NDArray[np.float64] | None:
    """The record's known force inputs (``measured.KNOWN_FORCES``) as simulator force inputs."""
    present = [(col, field) for col, field in KNOWN_FORCES.items() if record.has(col)]
    if not present:
        return None
    out = np.zeros((len(record), len(FORCE_FIELDS)))
    for col, field in present:
        out[:, FORCE_FIELDS.index(field)] = record[col]
    return out


def _zero_unknown(record: MeasuredRecord, given: Sequence[str] | None) -> tuple[str, ...]:
    """Record columns whose zero is not the contract's (the CLI's ``--zero-unknown``, else
    ``meta["zero_unknown"]``): only these get a fitted constant offset."""
    names = tuple(given if given is not None else (record.meta or {}).get("zero_unknown", ()))
    known = [c.column for c in CHANNELS]
    bad = [n for n in names if n not in known]
    if bad:
        raise ValueError(f"zero-unknown channel(s) {', '.join(bad)}: must be among {', '.join(known)}")
    return names


def _aero_loop(record: MeasuredRecord, override: str | None) -> dict:
    """The aero loop to simulate: ``override`` (e.g. the CLI's ``--aero-loop``), else the
    record's ``meta["aero_loop"]`` (a rig bag says ``sampled``), else ``continuous``.

    A sampled loop runs at the record's rate (its filter is sampled at ``dt``), so a
    ``meta["rate_hz"]`` that differs from it (a resampled record) is an error; the
    filter's ``discretisation`` / ``prewarp_hz`` come from ``meta["aero_discretisation"]`` /
    ``meta["aero_prewarp_hz"]`` (default: the aero node's, Tustin without pre-warp).
    """
    meta = record.meta or {}
    loop = override or str(meta.get("aero_loop", "continuous"))
    if loop not in AERO_LOOPS:
        raise ValueError(f"aero loop {loop!r}: must be one of {', '.join(AERO_LOOPS)}")
    out: dict = {"loop": loop}
    if loop == "sampled":
        rate = float(meta.get("rate_hz", record.rate_hz))
        if not math.isclose(rate, record.rate_hz, rel_tol=1e-6):
            raise ValueError(f"{record.source or 'record'}: the aero loop ran at {rate:g} Hz but the record is "
                             f"at {record.rate_hz:g} Hz; a sampled loop is simulated at the record's own rate")
        prewarp = meta.get("aero_prewarp_hz")
        out.update(rate_hz=rate, discretisation=str(meta.get("aero_discretisation", "tustin")),
                   prewarp_hz=float(prewarp) if prewarp else None)
    return out


def describe_input(problem: Problem) -> str:
    """How the road was taken between samples, and where the channels' zero came from."""
    hold = {"foh": "road joined by straight lines between samples (first-order hold: samples of a continuous road)",
            "cubic": "road through its samples by cubic segments (samples of a continuous road)",
            "zoh": "road held over each sample (zero-order hold, as the rig's posts)"}[problem.input_hold]
    zero = (f"offsets fitted on {', '.join(problem.zero_unknown)} (zero unknown), the contract's zero elsewhere"
            if problem.zero_unknown else "the contract's zero on every channel (no offsets fitted)")
    return f"{hold}; {zero}"


def describe_aero_loop(loop: Mapping) -> str:
    if loop["loop"] == "sampled":
        warp = f", pre-warped at {loop['prewarp_hz']:g} Hz" if loop.get("prewarp_hz") else ""
        return (f"the rig's sampled aero loop (force held over each {1e3 / loop['rate_hz']:g} ms tick from the heave "
                f"velocity at its start, {loop['discretisation']} Theodorsen filter{warp})")
    if loop["loop"] == "none":
        return "no wing (no aero loop)"
    return "the continuous aero loop (Theodorsen closed in the model)"


def residuals_of(problem: Problem, outputs: NDArray[np.float64]) -> dict[str, ChannelResidual]:
    """Per-channel residual analysis over the record after the warm-up."""
    sl = slice(problem.start, None)
    col = {name: outputs[sl, i] for i, name in enumerate(MODEL_OUTPUTS)}
    states = {"suspension_velocity_mps": col["unsprung_vel_mps"] - col["sprung_vel_mps"],
              "suspension_compression_m": col["suspension_compression_m"], "ride_height_m": col["sprung_disp_m"],
              "tire_load_N": col["tire_load_change_N"]}
    w = problem.weighted_residual(outputs)[sl] * problem.sigma
    return {c.name: analyse_channel(c.name, c.unit, w[:, i], problem.y[sl, i], float(problem.sigma[i]),
                                    problem.road[sl], states, problem.record.rate_hz)
            for i, c in enumerate(problem.channels)}


def corrected_model(rig: RigParams, base: EffectSet, added: EffectSet) -> tuple[RigParams, EffectSet]:
    """Fold parameter errors into ``quarter_car`` and a steady downforce error into the
    wing's lift coefficient; the other effects stay effects."""
    qc = rig.quarter_car.to_dict()
    wing = rig.wing
    rest = base
    for effect, p in added:
        if isinstance(effect, ParameterErrorEffect):
            qc[effect.field] = effect.corrected(rig, p)
        elif effect.name == "downforce_error" and steady_downforce_N(wing) > 0.0:
            d0 = steady_downforce_N(wing)
            wing = dataclasses.replace(wing, lift_coefficient=wing.lift_coefficient * (d0 + p["delta_N"]) / d0)
        else:
            rest = rest.with_effect(effect.name, p)
    return rig.replace(quarter_car=type(rig.quarter_car)(**qc), wing=wing), rest
