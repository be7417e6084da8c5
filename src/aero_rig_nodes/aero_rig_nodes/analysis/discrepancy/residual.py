"""Residual analysis: how big, how white, correlated with what, and where in state space.

Definitions (per channel, residual r = measured - model - offset):

* ``rms``   = sqrt(mean r^2), in the channel's unit;
* ``nrmse`` = rms / std(measured): 0 is a perfect model, 1 is no better than the mean;
* ``noise_sigma`` = the sensor-noise level, read from the residual's spectrum above
  ``NOISE_BAND`` of the Nyquist frequency (model errors of a quarter car live below
  ~60 Hz; white noise is flat to Nyquist), so it does not depend on the model being right;
* whiteness: normalised autocorrelation to ``lags`` and the Ljung-Box statistic
  Q = N (N + 2) sum rho_k^2 / (N - k), chi-square with ``lags`` dof under whiteness;
* cross-correlation with the road input (max |rho| over +-``lags`` samples);
* state-space bins: mean and RMS of r by suspension-velocity sign (bump / rebound) and
  by quintiles of suspension compression, ride height (sprung displacement) and tyre
  load (from the model's signals, which are noise-free).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal, stats

__all__ = ["NOISE_BAND", "noise_sigma", "rms", "nrmse", "autocorrelation", "ljung_box", "max_cross_correlation",
           "bin_residual", "ChannelResidual", "analyse_channel", "spectrum_peak"]

NOISE_BAND = (0.55, 0.95)  # fraction of Nyquist used for the noise floor


def rms(x: ArrayLike) -> float:
    return float(np.sqrt(np.mean(np.square(np.asarray(x, float)))))


def nrmse(residual: ArrayLike, measured: ArrayLike) -> float:
    scale = float(np.std(np.asarray(measured, float)))
    return rms(residual) / scale if scale > 0 else float("inf")


def noise_sigma(residual: ArrayLike, rate_hz: float) -> float:
    """White-noise standard deviation from the mean PSD in ``NOISE_BAND`` of Nyquist."""
    r = np.asarray(residual, float)
    nper = int(min(1024, max(64, r.size // 16)))
    f, p = signal.welch(r - r.mean(), fs=rate_hz, nperseg=nper, detrend="constant")
    nyq = 0.5 * rate_hz
    band = (f >= NOISE_BAND[0] * nyq) & (f <= NOISE_BAND[1] * nyq)
    return float(np.sqrt(np.mean(p[band]) * nyq))


def autocorrelation(x: ArrayLike, lags: int) -> NDArray[np.float64]:
    """rho_1..rho_lags (biased estimator, as Ljung-Box uses)."""
    x = np.asarray(x, float) - np.mean(x)
    n = x.size
    spec = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:lags + 1]
    return acf[1:] / acf[0] if acf[0] > 0 else np.zeros(lags)


def ljung_box(x: ArrayLike, lags: int = 20) -> tuple[float, float]:
    """(Q, p-value) of the Ljung-Box whiteness test."""
    n = np.asarray(x).size
    rho = autocorrelation(x, lags)
    q = float(n * (n + 2) * np.sum(rho**2 / (n - np.arange(1, lags + 1))))
    return q, float(stats.chi2.sf(q, lags))


def max_cross_correlation(r: ArrayLike, u: ArrayLike, lags: int) -> tuple[float, int]:
    """(max |normalised cross-correlation|, its lag in samples; r lags u when > 0)."""
    r = np.asarray(r, float) - np.mean(r)
    u = np.asarray(u, float) - np.mean(u)
    denom = np.sqrt(np.sum(r**2) * np.sum(u**2))
    if denom == 0:
        return 0.0, 0
    full = signal.correlate(r, u, mode="full", method="fft") / denom
    mid = u.size - 1
    window = full[mid - lags:mid + lags + 1]
    i = int(np.argmax(np.abs(window)))
    return float(window[i]), i - lags


def bin_residual(r: NDArray[np.float64], by: NDArray[np.float64], sign: bool = False,
                 n_bins: int = 5) -> list[dict[str, float]]:
    """Mean and RMS of ``r`` in bins of ``by`` (its sign, or its quantiles)."""
    if sign:
        edges = [(-np.inf, 0.0), (0.0, np.inf)]
    else:
        q = np.quantile(by, np.linspace(0, 1, n_bins + 1))
        edges = list(zip(q[:-1], q[1:]))
    out = []
    for i, (lo, hi) in enumerate(edges):
        m = (by >= lo) & ((by < hi) if i < len(edges) - 1 else (by <= hi))
        if not m.any():
            continue
        out.append({"low": float(lo), "high": float(hi), "n": int(m.sum()),
                    "mean": float(np.mean(r[m])), "rms": rms(r[m])})
    return out


def spectrum_peak(r: ArrayLike, rate_hz: float, sigma: float) -> dict[str, float]:
    """Where the residual's excess power over the noise floor lives: peak and centroid [Hz]."""
    r = np.asarray(r, float)
    f, p = signal.welch(r - r.mean(), fs=rate_hz, nperseg=int(min(4096, max(64, r.size // 8))))
    floor = sigma**2 / (0.5 * rate_hz)
    excess = np.clip(p - floor, 0.0, None)
    if excess.sum() <= 0:
        return {"peak_hz": 0.0, "centroid_hz": 0.0, "excess_fraction": 0.0}
    return {"peak_hz": float(f[np.argmax(excess)]), "centroid_hz": float(np.sum(f * excess) / excess.sum()),
            "excess_fraction": float(excess.sum() / p.sum())}


@dataclass(frozen=True)
class ChannelResidual:
    """Everything ``analyse_channel`` measures on one channel's residual."""

    channel: str
    unit: str
    rms: float
    nrmse: float
    noise_sigma: float
    excess_ratio: float           # mean (r / sigma)^2 - 1: 0 when the residual is noise
    ljung_box_q: float
    ljung_box_p: float
    autocorrelation: list[float]  # rho_1.. a few lags
    road_xcorr: float
    road_xcorr_lag: int
    spectrum: dict[str, float]
    bins: dict[str, list[dict[str, float]]]

    def to_dict(self) -> dict:
        return asdict(self)


def analyse_channel(channel: str, unit: str, r: NDArray[np.float64], measured: NDArray[np.float64],
                    sigma: float, road: NDArray[np.float64], states: Mapping[str, NDArray[np.float64]],
                    rate_hz: float, lags: int = 20) -> ChannelResidual:
    """Residual statistics of one channel; ``states`` are the model signals used for binning."""
    q, p = ljung_box(r, lags)
    xc, lag = max_cross_correlation(r, road, lags=max(lags, int(0.05 * rate_hz)))
    bins = {"suspension_velocity_sign": bin_residual(r, states["suspension_velocity_mps"], sign=True)}
    for key in ("suspension_compression_m", "ride_height_m", "tire_load_N"):
        if key in states:
            bins[key] = bin_residual(r, states[key])
    return ChannelResidual(channel, unit, rms(r), nrmse(r, measured), sigma,
                           float(np.mean((r / sigma) ** 2) - 1.0) if sigma > 0 else float("inf"),
                           q, p, [float(v) for v in autocorrelation(r, 5)], xc, lag,
                           spectrum_peak(r, rate_hz, sigma), bins)
