"""Transfer functions from measured data, as Bode data comparable with a model FRF.

Two estimators, one result type (``BodeData``: frequencies, complex output/input
response, a quality figure per frequency):

* **Sine dwell** (paper Eqs. 6-9): each dwell's input and output are fitted by least
  squares with ``mean + A sin(2 pi f t + phi)`` after a settling transient is
  discarded; gain ``A_out / A_in`` (Eq. 8 in dB) and phase ``phi_out - phi_in``
  (Eq. 9). Quality is the fits' R^2 (the smaller of input and output): 1 for a clean
  steady sine, lower with noise, leftover transient or a non-linearity. It is not a
  spectral coherence but reads the same way (1 good, toward 0 untrustworthy).
* **H1** (sweep or random input): ``H1 = Pxy / Pxx`` from Welch-averaged cross and
  auto spectra (scipy.signal.csd / welch), with the ordinary coherence
  ``|Pxy|^2 / (Pxx Pyy)``. H1 is unbiased by noise on the output; noise on the input
  biases it low, which the coherence shows.

Comparison with a model: ``model_frf`` evaluates a python-control LTI (continuous or
discrete) at the data's frequencies, optionally with a pure delay; ``BodeData.compare``
gives dB/deg residuals where the quality is high. A rig whose road is a zero-order
hold of samples taken at the stamps (the emulator's post) has the continuous model
delayed by half a sample (plus a sinc(f dt) gain, < 0.013 dB below 30 Hz at 1 kHz):
pass ``delay_s = hold_s / 2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from .errors import AnalysisError, InsufficientDataError

__all__ = ["BodeData", "BodeComparison", "SineFit", "Dwell", "fit_sine", "sine_dwell_bode", "h1_bode",
           "model_frf", "db", "deg", "wrap_deg"]

DEFAULT_SEGMENT_S = 4.0  # Welch segment: 0.25 Hz resolution, enough below the 2.9 Hz body mode
DEFAULT_OVERLAP = 0.75   # Hann^2 sums to a constant at 75 %: sweeps are weighted evenly (see h1_bode)
MIN_WELCH_SAMPLES = 64


def db(h: ArrayLike) -> NDArray[np.float64]:
    """Gain in dB, 20 log10 |h| (Eq. 8)."""
    return 20.0 * np.log10(np.abs(np.asarray(h)))


def deg(h: ArrayLike, unwrap: bool = True) -> NDArray[np.float64]:
    """Phase in degrees; unwrapped along the array (frequency) unless ``unwrap`` is False."""
    phase = np.angle(np.asarray(h))
    return np.degrees(np.unwrap(phase) if unwrap else phase)


def wrap_deg(x: ArrayLike) -> NDArray[np.float64]:
    """Angles into [-180, 180) degrees (for phase residuals)."""
    return (np.asarray(x, float) + 180.0) % 360.0 - 180.0


class BodeComparison(NamedTuple):
    """Data minus model over the frequencies used (quality above the threshold)."""

    n: int
    f_min_hz: float
    f_max_hz: float
    max_abs_db: float
    max_abs_deg: float
    rms_db: float
    rms_deg: float
    worst_db_hz: float
    worst_deg_hz: float

    def summary(self) -> str:
        if self.n == 0:
            return "no frequency with enough quality to compare"
        return (f"{self.n} frequencies {self.f_min_hz:.3g}-{self.f_max_hz:.3g} Hz: max |dGain| "
                f"{self.max_abs_db:.3g} dB at {self.worst_db_hz:.3g} Hz, max |dPhase| {self.max_abs_deg:.3g} deg "
                f"at {self.worst_deg_hz:.3g} Hz (rms {self.rms_db:.3g} dB, {self.rms_deg:.3g} deg)")


@dataclass(frozen=True)
class BodeData:
    """Measured frequency response ``output / input`` at ``freq_hz`` [Hz].

    ``response`` is complex (output unit per input unit); ``coherence`` is the quality
    per frequency in [0, 1] (see the module docstring); ``method`` is "sine_dwell" or "h1".
    """

    freq_hz: NDArray[np.float64]
    response: NDArray[np.complex128]
    coherence: NDArray[np.float64]
    method: str
    input_name: str = ""
    output_name: str = ""
    input_psd: NDArray[np.float64] | None = None  # H1 only: Welch PSD of the input [unit^2/Hz]

    def __len__(self) -> int:
        return int(self.freq_hz.size)

    @property
    def magnitude_db(self) -> NDArray[np.float64]:
        return db(self.response)

    @property
    def phase_deg(self) -> NDArray[np.float64]:
        return deg(self.response)

    def select(self, mask: ArrayLike) -> "BodeData":
        m = np.asarray(mask, bool)
        psd = None if self.input_psd is None else self.input_psd[m]
        return BodeData(self.freq_hz[m], self.response[m], self.coherence[m], self.method,
                        self.input_name, self.output_name, psd)

    def band(self, f_min_hz: float = 0.0, f_max_hz: float = np.inf, min_coherence: float = 0.0) -> "BodeData":
        """The frequencies in [f_min, f_max] whose quality is at least ``min_coherence``."""
        f = self.freq_hz
        return self.select((f >= f_min_hz) & (f <= f_max_hz) & (self.coherence >= min_coherence))

    def excited(self, floor_db: float = -30.0, margin_bins: int = 2) -> NDArray[np.bool_]:
        """Frequencies well inside the band where the input PSD is within ``floor_db`` of its peak.

        ``margin_bins`` bins are dropped at each edge of every excited band: a Welch bin
        at a sweep's first or last frequency mixes excited and unexcited spectrum
        (the window's main lobe is 2 bins wide each side for Hann). A sine dwell's
        points are all excited.
        """
        if self.input_psd is None or not self.input_psd.size:
            return np.ones(self.freq_hz.shape, bool)
        mask = self.input_psd >= self.input_psd.max() * 10.0 ** (floor_db / 10.0)
        for _ in range(margin_bins):
            mask = mask & np.concatenate([[False], mask[:-1]]) & np.concatenate([mask[1:], [False]])
        return mask

    def residuals(self, model: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(dB, deg) of data relative to the model response at the same frequencies.

        The phase residual is the angle of data/model, so wrapping cannot fake a 360 deg error.
        """
        ratio = self.response / np.asarray(model, complex)
        return db(ratio), np.degrees(np.angle(ratio))

    def compare(self, model: ArrayLike, min_coherence: float = 0.0) -> BodeComparison:
        """Residual summary over the frequencies whose quality is at least ``min_coherence``."""
        model = np.asarray(model, complex)
        if model.shape != self.response.shape:
            raise AnalysisError(f"model response has shape {model.shape}, data {self.response.shape}")
        keep = self.coherence >= min_coherence
        if not keep.any():
            nan = float("nan")
            return BodeComparison(0, nan, nan, nan, nan, nan, nan, nan, nan)
        d_db, d_deg = self.select(keep).residuals(model[keep])
        f = self.freq_hz[keep]
        i_db, i_deg = int(np.argmax(np.abs(d_db))), int(np.argmax(np.abs(d_deg)))
        return BodeComparison(int(keep.sum()), float(f.min()), float(f.max()), float(abs(d_db[i_db])),
                              float(abs(d_deg[i_deg])), float(np.sqrt(np.mean(d_db**2))),
                              float(np.sqrt(np.mean(d_deg**2))), float(f[i_db]), float(f[i_deg]))


def model_frf(system, freq_hz: ArrayLike, *, delay_s: float = 0.0) -> NDArray[np.complex128]:
    """Complex response of a SISO python-control LTI at ``freq_hz``, times exp(-j w delay_s).

    Continuous systems are evaluated at s = j w, discrete ones at z = exp(j w dt).
    """
    w = 2.0 * np.pi * np.asarray(freq_hz, float)
    dt = getattr(system, "dt", 0)
    point = np.exp(1j * w * dt) if dt not in (0, None, True) else 1j * w
    if dt is True:
        raise AnalysisError("model_frf: discrete system without a sample time (dt=True)")
    h = np.asarray(system(point), complex).reshape(w.shape)
    return h * np.exp(-1j * w * delay_s) if delay_s else h


# ---- sine dwell (paper Eqs. 6-9) --------------------------------------------------------------
class SineFit(NamedTuple):
    """``y = mean + amplitude sin(2 pi freq_hz (t - t_ref_s) + phase_rad)``, least squares."""

    freq_hz: float
    mean: float
    amplitude: float
    phase_rad: float
    residual_rms: float
    r2: float  # fraction of the mean-removed variance the sine explains


def fit_sine(t_s: ArrayLike, y: ArrayLike, freq_hz: float, *, t_ref_s: float = 0.0) -> SineFit:
    """Least-squares sine of known frequency with a mean (paper Eqs. 6 and 7).

    Linear in (mean, a, b) of ``mean + a sin + b cos``: one lstsq, no iteration, so the
    amplitude and phase are exact for a noise-free sine sampled at any rate.
    """
    t, y = np.asarray(t_s, float), np.asarray(y, float)
    if t.shape != y.shape or t.ndim != 1:
        raise AnalysisError(f"fit_sine: t and y must be 1-D of one length, got {t.shape} and {y.shape}")
    if t.size < 4:
        raise InsufficientDataError(f"fit_sine at {freq_hz:g} Hz: {t.size} samples; need at least 4")
    theta = 2.0 * np.pi * freq_hz * (t - t_ref_s)
    basis = np.column_stack([np.ones_like(t), np.sin(theta), np.cos(theta)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    mean, a, b = (float(c) for c in coef)
    resid = y - basis @ coef
    spread = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid**2)) / spread if spread > 0 else 0.0
    return SineFit(float(freq_hz), mean, float(np.hypot(a, b)), float(np.arctan2(b, a)),
                   float(np.sqrt(np.mean(resid**2))), r2)


class Dwell(NamedTuple):
    """One dwell of a stepped-sine test: ``freq_hz`` held from ``start_s`` to ``end_s``."""

    freq_hz: float
    start_s: float
    end_s: float


def _dwell_window(t: NDArray[np.float64], dwell: Dwell, settle_s: float, min_periods: int) -> NDArray[np.bool_]:
    """Samples of the dwell after ``settle_s``, cut to a whole number of periods."""
    start = dwell.start_s + settle_s
    periods = int(np.floor((dwell.end_s - start) * dwell.freq_hz + 1e-9))
    if periods < min_periods:
        raise InsufficientDataError(
            f"dwell at {dwell.freq_hz:g} Hz ({dwell.start_s:g}-{dwell.end_s:g} s): {max(periods, 0)} whole "
            f"period(s) after the {settle_s:g} s settling time; need {min_periods}")
    end = start + periods / dwell.freq_hz
    return (t >= start - 1e-12) & (t < end - 1e-12)


def sine_dwell_bode(t_s: ArrayLike, x: ArrayLike, y: ArrayLike, dwells: Sequence[Dwell], *,
                    settle_s: float = 1.0, min_periods: int = 2, input_name: str = "",
                    output_name: str = "") -> BodeData:
    """Per-dwell gain and phase of ``y`` against ``x`` by sine fits (Eqs. 6-9).

    ``settle_s`` is discarded at the start of every dwell (the transient of the
    frequency change); the rest, cut to whole periods, is fitted. The response is
    complex, so the phase phi_y - phi_x has no branch to choose here; ``phase_deg``
    unwraps it along frequency (dwells close enough that it moves < 180 deg between them).
    """
    t, x, y = (np.asarray(a, float) for a in (t_s, x, y))
    freqs, resp, quality = [], [], []
    for dwell in dwells:
        if not dwell.freq_hz > 0:
            raise AnalysisError(f"dwell frequency {dwell.freq_hz!r} Hz: must be > 0")
        m = _dwell_window(t, dwell, settle_s, min_periods)
        fx = fit_sine(t[m], x[m], dwell.freq_hz, t_ref_s=dwell.start_s)
        fy = fit_sine(t[m], y[m], dwell.freq_hz, t_ref_s=dwell.start_s)
        if fx.amplitude == 0.0:
            raise InsufficientDataError(f"dwell at {dwell.freq_hz:g} Hz: the input does not move")
        freqs.append(dwell.freq_hz)
        resp.append(fy.amplitude / fx.amplitude * np.exp(1j * (fy.phase_rad - fx.phase_rad)))
        quality.append(min(fx.r2, fy.r2))
    order = np.argsort(freqs, kind="stable")
    return BodeData(np.asarray(freqs)[order], np.asarray(resp, complex)[order], np.asarray(quality)[order],
                    "sine_dwell", input_name, output_name)


# ---- H1 (Welch) -----------------------------------------------------------------------------
def h1_bode(x: ArrayLike, y: ArrayLike, fs_hz: float, *, segment_s: float = DEFAULT_SEGMENT_S,
            overlap: float = DEFAULT_OVERLAP, window: str = "hann", f_max_hz: float | None = None,
            input_name: str = "", output_name: str = "") -> BodeData:
    """H1 = Pxy / Pxx with coherence, Welch-averaged over ``segment_s`` segments.

    The segment sets the resolution (1 / segment_s) and the leakage bias near sharp
    resonances; more segments (longer records) lower the random error, roughly
    sqrt(1 - coh^2) / (|coh| sqrt(2 n_segments)) on |H| for stationary random input.
    A record shorter than two segments uses half its length. The DC bin is dropped.

    Overlap 75 % with a Hann window: the squared Hann windows then sum to a constant,
    so every instant of a *transient* input (a sweep) weighs the same in the averaged
    spectra. At 50 % a sweep's H1 is biased by the windows' ripple: for the paper's
    car, a 20 s 0.5-30 Hz sweep gave 0.44 dB / 4.5 deg error at 50 % and 0.08 dB /
    0.44 deg at 75 %. A sweep record should also end with the response rung down
    (1-3 s of still road), or the frequencies at its end are biased by a few degrees.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape or x.ndim != 1:
        raise AnalysisError(f"h1_bode: x and y must be 1-D of one length, got {x.shape} and {y.shape}")
    if not fs_hz > 0:
        raise AnalysisError(f"h1_bode: fs_hz = {fs_hz!r}: must be > 0")
    nperseg = min(int(round(segment_s * fs_hz)), x.size // 2)
    if nperseg < MIN_WELCH_SAMPLES:
        raise InsufficientDataError(f"h1_bode: {x.size} samples; need at least {2 * MIN_WELCH_SAMPLES}")
    if not np.any(x != x[0]):
        raise InsufficientDataError("h1_bode: the input does not move")
    kw = dict(fs=fs_hz, window=window, nperseg=nperseg, noverlap=int(round(overlap * nperseg)),
              detrend="constant")
    f, pxx = signal.welch(x, **kw)
    _, pyy = signal.welch(y, **kw)
    _, pxy = signal.csd(x, y, **kw)  # scipy: conj(X) Y, so Pxy / Pxx = Y / X
    keep = f > 0
    if f_max_hz is not None:
        keep &= f <= f_max_hz
    with np.errstate(divide="ignore", invalid="ignore"):
        h = pxy[keep] / pxx[keep]
        coh = np.abs(pxy[keep]) ** 2 / (pxx[keep] * pyy[keep])
    coh = np.nan_to_num(coh, nan=0.0, posinf=0.0)
    h = np.where(pxx[keep] > 0, h, np.nan)
    return BodeData(f[keep], h.astype(complex), np.clip(coh, 0.0, 1.0), "h1", input_name, output_name,
                    pxx[keep])
