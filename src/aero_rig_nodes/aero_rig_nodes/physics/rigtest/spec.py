"""One test segment as a 7-post engineer specifies it: ``TestSpec`` and its parameter list.

A spec says what the rig is asked to do ("pitch sweep_log 1-20 Hz at 0.1 m/s for 30 s"),
not how a post computes it: ``channels`` turns it into each post's displacement and
``loaders`` into the aero loaders' speed and accelerations. The fields are the ROS
parameters the rig nodes declare, as ``test.<field>`` (``TEST_PARAMETERS`` lists them with
default, description, unit and range). Validation as in ``vehicle.schema``: a frozen
dataclass checked in ``__post_init__``; every error names the dotted key and the value
(``test.f0_hz = -1.0: must be in (0, 5000] (sweep start frequency)``). Nothing is clamped.

Time inside a segment runs from 0 to ``duration_s``; the signal starts at ``start_s`` (the
posts rest before it). ``taper_s`` ramps sines, sweeps and the random road in and out with
a raised cosine (a step is a step, a drive file plays as it is). Sweeps take a constant
displacement ``amplitude_m`` or, with ``velocity_mps`` > 0, a constant velocity amplitude:
displacement amplitude v / (2 pi f) at each instant, capped at ``max_amplitude_m`` (a sine
dwell takes the same rule). The random road is ISO 8608 class ``road_class`` at
``speed_mps`` in the temporal band ``band_hz``.

``mode`` is a row of ``modes.MODE_SIGNS`` (every post follows its sign times the one
signal) or ``road``: the car drives over the signal, each post on its own wheel track (the
random road's right track with the ``coherence`` model) and the rear posts ``wheelbase_m``
behind the front. ``wheelbase_m`` and ``track_m`` of 0 mean "the car's" (given to
``channels`` by the node, from ``vehicle.CarParams``). The posts' road runs at
``speed_mps``; ``speed_source`` (constant, ramp, file) is what the loaders follow.
"""
from __future__ import annotations

import dataclasses
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, ClassVar, Iterator, Mapping, NamedTuple

from ..errors import ParameterError
from ..road import COHERENCE_MODELS, ISO8608_CLASSES
from ..vehicle.schema import Section, choice, number, vector
from .errors import TestSpecError
from .modes import MODES

__all__ = ["TestSpec", "TestParameter", "TEST_PARAMETERS", "SEGMENTS_PARAMETER", "SIGNALS", "SWEEPS", "TAPERED",
           "SPEED_SOURCES", "PREFIX", "ROAD_MODE", "TEST_MODES"]

PREFIX = "test"
# road: the signal is a road the car drives over: every post in phase, each on its own
# wheel track, the rear posts the wheelbase behind the front (``channels``). Not a row of
# MODE_SIGNS: its signs are heave's, what differs is where and when each post sees it.
ROAD_MODE = "road"
TEST_MODES = MODES + (ROAD_MODE,)
SIGNALS = ("rest", "step", "sine", "sweep_log", "sweep_lin", "random", "replay")
SWEEPS = ("sweep_log", "sweep_lin")
TAPERED = ("sine", "sweep_log", "sweep_lin", "random")  # signals that taper in and out
SPEED_SOURCES = ("constant", "ramp", "file")
MAX_SEED = 2 ** 31 - 1


def _num(lo: float, hi: float, unit: str, doc: str, **open_ends: bool) -> dict[str, Any]:
    return {**number(lo, hi, doc, **open_ends), "unit": unit}


def _pick(options: tuple[str, ...], doc: str) -> dict[str, Any]:
    return {**choice(options, f"{doc}: {' | '.join(options)}"), "unit": ""}


def _integer(lo: int, hi: int, doc: str) -> dict[str, Any]:
    return {"kind": "integer", "range": (lo, hi, False, False), "doc": doc, "unit": ""}


def _text(doc: str) -> dict[str, Any]:
    return {"kind": "text", "doc": doc, "unit": ""}


class TestParameter(NamedTuple):
    """(name, default, description, unit, low, high): one ROS parameter a node declares."""

    __test__ = False  # not a pytest test class
    name: str
    default: Any
    description: str
    unit: str
    low: float | None
    high: float | None


@dataclass(frozen=True)
class TestSpec(Section):
    """One test segment (see the module docstring); build it with ``from_params`` or ``parse_test``."""

    __test__: ClassVar[bool] = False  # not a pytest test class
    SECTION: ClassVar[str] = PREFIX

    mode: str = field(default="heave", metadata=_pick(TEST_MODES, "how the posts move together"))
    signal: str = field(default="rest", metadata=_pick(SIGNALS, "what each post's signal is"))
    duration_s: float = field(default=10.0, metadata=_num(0.0, 1e6, "s", "segment length", lo_open=True))
    start_s: float = field(default=0.0, metadata=_num(0.0, 1e6, "s", "signal start in the segment (posts rest before)"))
    amplitude_m: float = field(default=0.005, metadata=_num(-0.5, 0.5, "m", "step height, sine/sweep displacement "
                                                                                  "amplitude"))
    velocity_mps: float = field(default=0.0, metadata=_num(0.0, 10.0, "m/s", "sine/sweep velocity amplitude "
                                                                             "(0: constant displacement amplitude)"))
    max_amplitude_m: float = field(default=0.025, metadata=_num(0.0, 0.5, "m", "displacement cap of a constant-"
                                                                                "velocity sine/sweep", lo_open=True))
    frequency_hz: float = field(default=5.0, metadata=_num(0.0, 5000.0, "Hz", "sine dwell frequency", lo_open=True))
    f0_hz: float = field(default=1.0, metadata=_num(0.0, 5000.0, "Hz", "sweep start frequency", lo_open=True))
    f1_hz: float = field(default=20.0, metadata=_num(0.0, 5000.0, "Hz", "sweep end frequency", lo_open=True))
    taper_s: float = field(default=0.5, metadata=_num(0.0, 1e3, "s", "raised-cosine taper in and out of sines, "
                                                                     "sweeps and the random road"))
    road_class: str = field(default="C", metadata=_pick(tuple(ISO8608_CLASSES), "ISO 8608 random road class"))
    seed: int = field(default=0, metadata=_integer(0, MAX_SEED, "random road seed"))
    band_hz: tuple[float, ...] = field(default=(0.5, 25.0), metadata={
        **vector(1e-3, 5000.0, "random road temporal band [low, high]", min_len=2, increasing=True), "unit": "Hz"})
    coherence: str = field(default="isotropic", metadata=_pick(COHERENCE_MODELS, "random road left/right coherence"))
    track_m: float = field(default=0.0, metadata=_num(0.0, 5.0, "m", "wheel-track separation for the coherence "
                                                                     "(0: the car's)"))
    wheelbase_m: float = field(default=0.0, metadata=_num(0.0, 10.0, "m", "rear posts run wheelbase / speed behind "
                                                                          "the front in road mode (0: the car's)"))
    speed_source: str = field(default="constant", metadata=_pick(SPEED_SOURCES, "vehicle speed trace"))
    speed_mps: float = field(default=50.0, metadata=_num(0.0, 150.0, "m/s", "vehicle speed (ramp: at the start)"))
    speed_end_mps: float = field(default=50.0, metadata=_num(0.0, 150.0, "m/s", "ramp: speed at the segment end"))
    ax_mps2: float = field(default=0.0, metadata=_num(-100.0, 100.0, "m/s^2", "longitudinal acceleration "
                                                                               "(constant speed source)"))
    ay_mps2: float = field(default=0.0, metadata=_num(-100.0, 100.0, "m/s^2", "lateral acceleration"))
    drive_file: str = field(default="", metadata=_text("drive file CSV: time_s + fl_m fr_m rl_m rr_m, or road_m "
                                                       "(replay; speed_source file)"))

    # -- validation ---------------------------------------------------------------------
    def __post_init__(self) -> None:
        with _as_spec_error():
            super().__post_init__()

    def _checked(self, f: dataclasses.Field, value: Any) -> Any:
        kind = f.metadata.get("kind")
        if kind == "integer":
            lo, hi = f.metadata["range"][:2]
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
                raise self._error(f.name, value, f"must be an integer in [{lo}, {hi}]")
            return int(value)
        if kind == "text":
            if not isinstance(value, str):
                raise self._error(f.name, value, "must be a string")
            return value.strip()
        if kind == "choice" and isinstance(value, str) and f.name == "road_class":
            value = value.strip().upper()
        return super()._checked(f, value)

    def _error(self, name: str, value: Any, rule: str) -> TestSpecError:
        return TestSpecError(f"{self._key(name)} = {value!r}: {rule}")

    def _check_consistency(self) -> None:
        if not self.start_s < self.duration_s:
            raise self._error("start_s", self.start_s, f"must be < {self._key('duration_s')} = {self.duration_s!r}")
        if len(self.band_hz) != 2:
            raise self._error("band_hz", list(self.band_hz), "must be [low, high]")
        if self.signal in TAPERED and 2 * self.taper_s > self.signal_length_s:
            raise self._error("taper_s", self.taper_s, f"the taper in and out must fit in the signal's "
                                                       f"{self.signal_length_s:g} s (duration_s - start_s)")
        if self.signal in SWEEPS and self.f0_hz == self.f1_hz:
            raise self._error("f1_hz", self.f1_hz, "must differ from f0_hz (a fixed frequency is a sine dwell)")
        needs_speed = self.signal == "random" or self.mode == ROAD_MODE
        if needs_speed and not self.speed_mps > 0:
            raise self._error("speed_mps", self.speed_mps, f"must be > 0 for a {self.signal} test in {self.mode} "
                                                           "mode (the road moves past the car)")
        if (self.signal == "replay" or self.speed_source == "file") and not self.drive_file:
            raise self._error("drive_file", self.drive_file, "must name a CSV (replay and speed_source file)")
        if self.speed_source == "ramp" and self.ax_mps2 != 0.0:
            raise self._error("ax_mps2", self.ax_mps2, "must be 0 with speed_source ramp (the ramp sets ax)")

    # -- derived ------------------------------------------------------------------------
    @property
    def signal_length_s(self) -> float:
        """Time from the signal's start to the segment's end [s]."""
        return self.duration_s - self.start_s

    @property
    def highest_frequency_hz(self) -> float | None:
        """The highest frequency the signal asks of the posts: a sine's, a sweep's end, a random
        road band's top; None for a step, a rest or a replay (their samples are what they are)."""
        if self.signal == "sine":
            return self.frequency_hz
        if self.signal in SWEEPS:
            return max(self.f0_hz, self.f1_hz)
        return self.band_hz[-1] if self.signal == "random" else None

    # -- building -----------------------------------------------------------------------
    @classmethod
    def from_params(cls, params: Mapping[str, Any], base: "TestSpec | None" = None) -> "TestSpec":
        """From ``{"test.mode": ..., "test.signal": ...}`` (a node's parameters).

        Keys outside ``test.`` belong to the node and are ignored; an unknown ``test.`` key
        is an error. Missing keys take their value from ``base`` (default: the defaults).
        """
        head = f"{PREFIX}."
        given = {k[len(head):]: v for k, v in params.items() if k.startswith(head) and k != f"{head}segments"}
        return cls.from_fields(given, base)

    @classmethod
    def from_fields(cls, given: Mapping[str, Any], base: "TestSpec | None" = None) -> "TestSpec":
        """From bare field names (``{"mode": "pitch", ...}``) over ``base``'s values."""
        data = {**(base.to_dict() if base is not None else {}), **given}
        with _as_spec_error():
            return cls.from_dict(data, PREFIX)

    @classmethod
    def parameters(cls) -> tuple[TestParameter, ...]:
        """Every field as a ROS parameter (``test.<field>``) with its default."""
        return tuple(_parameter(item) for item in cls().flat_items())

    def as_parameters(self) -> Iterator[TestParameter]:
        """This spec's values as ROS parameters (to declare a node with this test as default)."""
        return (_parameter(item) for item in self.flat_items())


@contextmanager
def _as_spec_error() -> Iterator[None]:
    """Re-raise the schema's ParameterError as a TestSpecError (same message)."""
    try:
        yield
    except TestSpecError:
        raise
    except ParameterError as err:
        raise TestSpecError(str(err)) from err


def _parameter(item: tuple[str, Any, Mapping[str, Any]]) -> TestParameter:
    name, value, meta = item
    rng = meta.get("range")
    low, high = (rng[0], rng[1]) if rng is not None else (None, None)
    return TestParameter(name, value, meta["doc"], meta.get("unit", ""), low, high)


SEGMENTS_PARAMETER = TestParameter(f"{PREFIX}.segments", [""], "test sequence: one test line per segment "
                                   "('pitch sweep_log f0_hz=1 ...'), each continuing from the last one's end; "
                                   "unset keys take the test.* values (empty: the single test above)", "", None, None)
TEST_PARAMETERS: tuple[TestParameter, ...] = TestSpec.parameters() + (SEGMENTS_PARAMETER,)
