"""Drive-file iteration (time waveform replication): find the post drives that make the rig
reproduce a track record.

1. Identify: a low-level random drive (``drives.identification_drive``) runs on the rig;
   the FRF matrix from the four posts to the controlled channels and its regularised
   inverse H+ come from it (``frf``).
2. Iterate: d_1 = ``first_level`` H+ t, then d_(n+1) = d_n + ``gain`` H+ (t - r_n), each
   d_n a real run of the rig (``Rig.run``: the node graph, or the core's loop offline),
   recorded in its own folder. With ``update_frf`` the FRF is corrected after each run
   by what the last drive change did (``frf.secant_update``).
3. Before every run the drive is checked against the rig's limits
   (``rigtest.limits``): beyond them it is refused, not clipped, and the replay stops.

It stops when every controlled channel's relative RMS error is within ``tolerance``
(converged), after ``iterations`` runs, when the worst channel's error grew two runs
running (diverging), on a refused drive or on a rig run that failed; whatever the reason,
the best drive so far (lowest worst-channel error) is the replay's drive. The state is
kept in ``out_dir/replay.json`` after every run: a replay started again on the same
record with the same settings resumes after its last completed run.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Callable, Protocol

import numpy as np
from numpy.typing import NDArray

from aero_rig_nodes.physics.rigtest.drive_file import DriveFile, write_drive_file
from aero_rig_nodes.physics.rigtest.errors import DriveLimitError
from aero_rig_nodes.physics.rigtest.limits import DriveLimits, check_drive_limits

from ..errors import AnalysisError
from .drives import identification_drive, track_drive
from .frf import MimoFrf, RegularisedInverse, estimate_frf, secant_update
from .metrics import ChannelError, channel_error
from .track import REFERENCE_CHANNELS, TrackRecord

__all__ = ["ReplaySettings", "RigRun", "Rig", "TrackReplay", "ReplayResult", "IterationResult", "ReplayError",
           "RigRunFailed", "POST_NAMES"]

POST_NAMES = ("FL", "FR", "RL", "RR")
STATE_FILE = "replay.json"
UPDATED_FRF = "frf_updated.npz"
# The inverse is non-causal: a drive made from it would start with a jump (the posts start at
# rest at 0). Every drive change fades in over this long; a track record starts at rest too.
FADE_IN_S = 0.2


class ReplayError(AnalysisError):
    """A replay that cannot start (another replay's folder, settings out of range)."""


class RigRunFailed(ReplayError):
    """A rig run that did not pass (a trip, a fault, a lost message): not a response."""


@dataclass(frozen=True)
class ReplaySettings:
    """What the engineer sets; every value is in the replay's state and report."""

    iterations: int = 6
    gain: float = 0.8
    first_level: float = 0.8
    tolerance: float = 0.03
    band_hz: tuple[float, float] = (0.5, 40.0)
    min_coherence: float = 0.8
    regularisation: str = "tikhonov"
    relative: float = 0.03
    id_rms_mps: float = 0.15
    id_band_hz: tuple[float, float] = (0.3, 40.0)
    id_seconds: float = 60.0      # the identification drive runs at least this long (its FRF's averages)
    resolution_hz: float = 0.25
    update_frf: bool = False
    control: tuple[str, ...] = ("damper",)
    seed: int = 0

    def __post_init__(self) -> None:
        checks = {"iterations": 1 <= self.iterations <= 100, "gain": 0 < self.gain <= 1.5,
                  "first_level": 0 < self.first_level <= 1.5, "tolerance": 0 < self.tolerance < 1,
                  "id_rms_mps": 0 < self.id_rms_mps <= 1.0, "min_coherence": 0 <= self.min_coherence < 1}
        for name, ok in checks.items():
            if not ok:
                raise AnalysisError(f"replay setting {name} = {getattr(self, name)!r}: out of range")

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> "ReplaySettings":
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


@dataclass
class RigRun:
    """What one run gave: the record's channels at tick k (row k), where it is recorded, its verdict."""

    channels: dict[str, NDArray[np.float64]]
    bag: str | None = None
    verdict: str = "passed"
    passed: bool = True


class Rig(Protocol):
    """A rig to run drives on: the node graph (``apps.replay_rig``) or the core's loop (``rigs``)."""

    description: str

    def run(self, drive: DriveFile, folder: Path, label: str) -> RigRun: ...


@dataclass
class IterationResult:
    index: int
    folder: str
    errors: dict[str, ChannelError]
    bag: str | None = None

    @property
    def worst(self) -> float:
        return max(e.relative_rms for name, e in self.errors.items() if not _reference(name))

    def to_dict(self) -> dict:
        return {"index": self.index, "folder": self.folder, "bag": self.bag,
                "errors": {k: v.to_dict() for k, v in self.errors.items()}}

    @classmethod
    def from_dict(cls, d: dict) -> "IterationResult":
        errors = {k: ChannelError(**{**v, "psd_db": tuple(v["psd_db"])}) for k, v in d["errors"].items()}
        return cls(d["index"], d["folder"], errors, d.get("bag"))


def _reference(name: str) -> bool:
    return name in REFERENCE_CHANNELS


@dataclass
class ReplayResult:
    """The replay's outcome: every run's errors, the best drive and why it stopped."""

    settings: ReplaySettings
    controlled: tuple[str, ...]
    iterations: list[IterationResult] = field(default_factory=list)
    stop: str = ""
    converged: bool = False
    best: int = 0
    drive_file: str = ""
    identification: str = ""
    rig: str = ""
    limits: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"settings": self.settings.to_dict(), "controlled": list(self.controlled), "stop": self.stop,
                "converged": self.converged, "best": self.best, "drive_file": self.drive_file,
                "identification": self.identification, "rig": self.rig,
                "iterations": [it.to_dict() for it in self.iterations],
                "limits": [asdict(m) | {"margin": m.margin} for m in self.limits]}


def _sha256(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class TrackReplay:
    """One replay of ``record`` on ``rig``, its runs and state in ``out_dir`` (module docstring)."""

    def __init__(self, record: TrackRecord, rig: Rig, out_dir: str | Path, settings: ReplaySettings | None = None,
                 *, limits: DriveLimits | None = None, loader_estimate: NDArray[np.float64] | None = None,
                 progress: Callable[[str], None] = lambda _m: None) -> None:
        self.record, self.rig, self.out = record, rig, Path(out_dir)
        self.settings = settings or ReplaySettings()
        self.limits = limits or DriveLimits()
        self.loader_estimate = loader_estimate
        self.say = progress
        self.controlled = record.control_channels(self.settings.control)
        s = self.settings
        id_s = max(record.duration_s, s.id_seconds)
        if 2 * int(id_s * s.resolution_hz) - 1 < 2 * len(POST_NAMES):   # Welch segments, 50 % overlap
            raise ReplayError(f"an identification of {id_s:g} s at {s.resolution_hz:g} Hz resolution averages too "
                              f"few segments for {len(POST_NAMES)} posts; give at least "
                              f"{(2 * len(POST_NAMES) + 1) / (2 * s.resolution_hz):g} s (--id-seconds)")
        self.target = np.column_stack([record.targets[c] for c in self.controlled])
        self.result = ReplayResult(self.settings, self.controlled, rig=rig.description)
        self.frf: MimoFrf | None = None
        self.drives: dict[int, NDArray[np.float64]] = {}
        self.responses: dict[int, NDArray[np.float64]] = {}
        self.loader_demand: NDArray[np.float64] | None = None

    # -- state ----------------------------------------------------------------------------
    def _identity(self) -> dict:
        source = self.record.source
        return {"track": source, "track_sha256": _sha256(source) if Path(source).is_file() else "",
                "settings": self.settings.to_dict(), "rig": self.rig.description}

    def _save(self) -> None:
        state = {**self._identity(), "result": self.result.to_dict()}
        tmp = self.out / (STATE_FILE + ".tmp")
        tmp.write_text(json.dumps(state, indent=1))
        tmp.replace(self.out / STATE_FILE)   # a replay killed mid-write keeps the last whole state

    def _resume(self) -> None:
        path = self.out / STATE_FILE
        if not path.is_file():
            return
        state = json.loads(path.read_text())
        ours = self._identity()
        differ = [k for k in ours if state.get(k) != ours[k]]
        if differ:
            raise ReplayError(f"{self.out}: holds a replay with another {', '.join(differ)}; give a new --out "
                              "folder (or remove this one) to start again")
        result = state["result"]
        if result.get("identification"):
            updated = self.out / UPDATED_FRF
            self.frf = MimoFrf.load(updated if updated.is_file() else self.out / "identification" / "frf.npz")
            self.result.identification = result["identification"]
        for item in result["iterations"]:
            it = IterationResult.from_dict(item)
            with np.load(self.out / it.folder / "response.npz") as z:
                self.drives[it.index], self.responses[it.index] = z["drive"], z["controlled"]
                if "loader_demand" in z:
                    self.loader_demand = z["loader_demand"]
            self.result.iterations.append(it)
        if self.result.iterations:
            self.say(f"resuming after run {self.result.iterations[-1].index} of a replay in {self.out}")

    # -- runs -----------------------------------------------------------------------------
    def _send(self, drive: DriveFile, label: str, loader_demand: NDArray[np.float64] | None) -> tuple[Path, RigRun]:
        self.result.limits = check_drive_limits(drive.time_s, drive.posts_m, self.limits,
                                                loader_demand_N=loader_demand, what=f"the {label} drive")
        folder = self.out / label.replace(" ", "_")
        folder.mkdir(parents=True, exist_ok=True)
        if (folder / "bag").exists():   # a run interrupted before it completed: kept aside, not reused
            kept = next(folder / f"bag.interrupted.{i}" for i in range(1, 1000)
                        if not (folder / f"bag.interrupted.{i}").exists())
            (folder / "bag").rename(kept)
            self.say(f"{folder.name}: the interrupted run's bag kept as {kept.name}; running it again")
        drive = replace(drive, path=str(folder / "drive.csv"))
        write_drive_file(drive.path, drive)
        run = self.rig.run(drive, folder, label)
        if not run.passed:
            raise RigRunFailed(f"the {label} run failed on the rig: {run.verdict}")
        return folder, run

    def identify(self) -> MimoFrf:
        s, rec = self.settings, self.record
        n = max(len(rec), int(round(s.id_seconds / rec.dt_s)))
        drive = identification_drive(n, rec.dt_s, band_hz=s.id_band_hz, rms_mps=s.id_rms_mps, seed=s.seed,
                                     speed_mps=float(np.mean(rec.speed_mps)))
        self.say(f"identification: {s.id_rms_mps:g} m/s RMS random on the four posts, "
                 f"{s.id_band_hz[0]:g}-{s.id_band_hz[1]:g} Hz, {n * rec.dt_s:g} s")
        folder, run = self._send(drive, "identification", None)
        response = np.column_stack([run.channels[c] for c in self.controlled])
        self.frf = estimate_frf(drive.posts_m, response, rec.rate_hz, resolution_hz=s.resolution_hz,
                                input_names=POST_NAMES, output_names=self.controlled)
        self.frf.save(folder / "frf.npz")
        np.savez(folder / "response.npz", drive=drive.posts_m, controlled=response)
        self._id_data = (drive.posts_m, response)
        self.result.identification = str(folder.relative_to(self.out))
        self._save()
        return self.frf

    def inverse(self) -> RegularisedInverse:
        s = self.settings
        return RegularisedInverse(self.frf, s.band_hz, s.min_coherence, s.regularisation, s.relative)

    def _update_frf(self) -> None:
        """The FRF corrected by the last two runs' drive and response changes (``frf.secant_update``)."""
        a, b = sorted(self.drives)[-2:]
        self.frf = secant_update(self.frf, self.drives[b] - self.drives[a], self.responses[b] - self.responses[a],
                                 self.record.dt_s)
        self.frf.save(self.out / UPDATED_FRF)   # a resumed replay goes on from this one

    def _errors(self, run: RigRun) -> dict[str, ChannelError]:
        fs, rec = self.record.rate_hz, self.record
        errors = {c: channel_error(rec.targets[c], run.channels[c], fs) for c in self.controlled}
        errors.update({c: channel_error(rec.references[c], run.channels[c], fs)
                       for c in REFERENCE_CHANNELS if c in rec.references and c in run.channels})
        return errors

    def _next_drive(self) -> NDArray[np.float64]:
        """The next drive; every change fades in over ``FADE_IN_S`` (the posts start at rest, at 0)."""
        s, dt = self.settings, self.record.dt_s
        inv = self.inverse()
        t = np.arange(len(self.record)) * dt
        fade = (0.5 - 0.5 * np.cos(np.pi * np.clip(t / FADE_IN_S, 0.0, 1.0)))[:, None]
        if not self.drives:
            return s.first_level * fade * inv.apply(self.target, dt)
        last = max(self.drives)
        return self.drives[last] + s.gain * fade * inv.apply(self.target - self.responses[last], dt)

    def _iterate_once(self, index: int) -> IterationResult:
        posts = self._next_drive()
        demand = self.loader_demand if self.loader_demand is not None else self.loader_estimate
        drive = track_drive(self.record, posts, f"iteration {index}")
        folder, run = self._send(drive, f"iteration_{index:02d}", demand)
        response = np.column_stack([run.channels[c] for c in self.controlled])
        loader = [v for k, v in sorted(run.channels.items()) if k.startswith("loader_demand_")]
        extra = {"loader_demand": np.column_stack(loader)} if loader else {}
        np.savez(folder / "response.npz", drive=posts, controlled=response, **extra)
        if loader:
            self.loader_demand = extra["loader_demand"]
        self.drives[index], self.responses[index] = posts, response
        result = IterationResult(index, str(folder.relative_to(self.out)), self._errors(run), run.bag)
        self.result.iterations.append(result)
        return result

    # -- the loop -------------------------------------------------------------------------
    def run(self) -> ReplayResult:
        self.out.mkdir(parents=True, exist_ok=True)
        self._resume()
        try:
            if self.frf is None:
                self.identify()
            self._loop()
        except (DriveLimitError, RigRunFailed) as err:
            self._finish(f"stopped: {err}")
        return self.result

    def _loop(self) -> None:
        s = self.settings
        done = self.result.iterations
        if done and self._stopped():
            return
        while len(done) < s.iterations:
            if s.update_frf and len(self.drives) >= 2:
                self._update_frf()
            it = self._iterate_once(len(done) + 1)
            worst = max(self.controlled, key=lambda c: it.errors[c].relative_rms)
            self.say(f"run {it.index}/{s.iterations}: worst relative RMS error {100 * it.worst:.2f} % ({worst}), "
                     f"TRAC {min(it.errors[c].trac for c in self.controlled):.4f}")
            self._save()
            if self._stopped():
                return
        self._finish(f"not converged: worst channel {100 * done[-1].worst:.2f} % after {len(done)} runs "
                     f"(tolerance {100 * s.tolerance:g} %)")

    def _stopped(self) -> bool:
        done, s = self.result.iterations, self.settings
        if done[-1].worst <= s.tolerance:
            self._finish(f"converged: every controlled channel within {100 * s.tolerance:g} % after {len(done)} "
                         "run(s)", converged=True)
            return True
        if len(done) >= 3 and done[-1].worst > done[-2].worst > done[-3].worst:
            self._finish(f"diverging: the worst channel's error grew two runs running "
                         f"({', '.join(f'{100 * it.worst:.2f} %' for it in done[-3:])})")
            return True
        return False

    def _finish(self, why: str, converged: bool = False) -> None:
        done = self.result.iterations
        self.result.stop, self.result.converged = why, converged
        if done:
            best = min(done, key=lambda it: it.worst)
            self.result.best = best.index
            final = self.out / "final_drive.csv"
            drive = track_drive(self.record, self.drives[best.index], str(final))
            write_drive_file(final, drive)
            self.result.drive_file = str(final)
        self._save()
