"""What a perfect model of the car leaves in a 7-post record's residual: the noise floor.

Two parts per output channel, in units of that channel's own noise (``residual.noise_sigma``:
the residual's spectrum near Nyquist, white):

* the channel's own noise: 1;
* the loaders' load-cell noise, which the model takes in with the forces it is driven by:
  white noise of the loader channel's own level (its spectrum near Nyquist: the forces the
  loaders apply are smooth there) passed through the car from its loader inputs to the
  channel. Its variance is exact for the linear car at the record's rate (the stationary
  covariance of the discrete system, ``scipy.linalg.solve_discrete_lyapunov``). It is
  coloured (the car low-passes it), so the near-Nyquist estimate of the channel's noise does
  not hold it (what it does hold, the part near Nyquist, is taken off): without it a nominal
  F4 record at 3 N of load-cell noise leaves a held-out excess of 750 weighted units over the
  channels' noise (5 times that noise's own spread; at 0 N, 37), and a small real effect's
  share of the excess read as unexplained.

On a car with its own nonlinear parts (bump stops closing, damper curves) the noise's path
is not the linear car's (a closed 500 kN/m stop couples wheel and body: on a nominal F4
record whose stops touch, the front hubs' residual from 3 N of load-cell noise is 0.9 of
their noise, the linear car's floor says 0.24), and the parts rectify it: an asymmetric
damper turns the noise's velocities into a slow force the car on the rig never felt (on a
12 s nominal F4 record at 3 N, a 0.4 mm CG shift came out "found"; at 1 N a tenth of
that, at 0 N nothing). Both are simulated there (``load_noise_response``): the car driven
with a fixed realisation n of that white noise added to its loader forces, and with it
taken off; half their difference is the noise's linear response (its mean square less its
part near Nyquist, what ``noise_sigma`` reads of it, is the floor as above), half their sum
less the nominal the rectified part, which (second order in the noise) is what the record's
own noise added to the nominal: taken off every model output. The same response is coloured
and common to every channel (the same loaders drive them all), so its held-out sum of
squares spreads far more than white noise of that power: its variance is estimated from
the simulated response's lagged cross-covariances (``sum_of_squares_variance``) and widens
the noise's own spread, which the verdict holds an unexplained excess against.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import linalg

from aero_rig_nodes.physics.lti import Lti
from aero_rig_nodes.physics.modal import discretise_exact

from ..measured import MeasuredRecord
from ..measured_car import LOADERS
from .residual import NOISE_BAND, noise_sigma

__all__ = ["noise_floor", "load_noise_response"]

SEED = 0            # the simulated noise's realisations: fixed, so a verdict is repeatable
REALISATIONS = 3    # pairs of runs (with the noise added and taken off)


def noise_floor(record: MeasuredRecord, sysc: Lti, rows: list[int], sigma: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per channel (``rows`` of ``sysc``'s outputs, noise ``sigma``): the mean square of the
    weighted residual a perfect model leaves (1 without loader forces in the record)."""
    if not record.has(LOADERS[0]):
        return np.ones(len(rows))
    inputs = list(sysc.input_labels)
    cols = [i for i, name in enumerate(inputs) if name.startswith("loader_force_change_N[")]
    w = np.diag([noise_sigma(record[name], record.rate_hz) ** 2 for name in LOADERS])
    ad, bd, _ = discretise_exact(sysc.A, sysc.B, record.dt_s, "zoh")
    b = np.asarray(bd)[:, cols]
    p = linalg.solve_discrete_lyapunov(np.asarray(ad), b @ w @ b.T)
    c, d = np.asarray(sysc.C)[rows], np.asarray(sysc.D)[np.ix_(rows, cols)]
    var = np.einsum("ij,jk,ik->i", c, p, c) + np.einsum("ij,jk,ik->i", d, w, d)
    # The part of it near Nyquist is in ``sigma`` already (the channel's noise is estimated
    # there): its white-equivalent level, the mean of |H|^2 W over that band, is taken off.
    nyq = 0.5 * record.rate_hz
    band = np.linspace(NOISE_BAND[0], NOISE_BAND[1], 16) * nyq
    eye = np.eye(ad.shape[0])
    level = np.zeros(len(rows))
    for f in band:
        z = np.exp(2j * np.pi * f * record.dt_s)
        h = c @ np.linalg.solve(z * eye - ad, b) + d
        level += np.einsum("ij,jk,ik->i", h, w, h.conj()).real / band.size
    return 1.0 + (var - level) / sigma ** 2


def load_noise_response(loader_force_N: NDArray[np.float64] | None, rate_hz: float, respond,
                        nominal: NDArray[np.float64], sigma: NDArray[np.float64], part: NDArray[np.bool_]
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """(floor, bias, spread) of a car with nonlinear parts, by simulation (module docstring): ``respond(
    [loader_force_N, ...])`` gives the record's channels (N, m) of the car driven with each of those
    loader forces (N, n_loaders), ``nominal`` the same with the record's own; the floor over the samples
    ``part`` (the held-out part it is used on: where the stops close decides what the noise
    does), the bias (N, m) at every sample, and the variance its held-out sum of squares adds to
    the white noise's (``sum_of_squares_variance``). Each loader's noise level is read from its column."""
    if loader_force_N is None:
        return np.ones(len(sigma)), np.zeros_like(nominal), 0.0
    levels = np.array([noise_sigma(col, rate_hz) for col in loader_force_N.T])
    rng = np.random.default_rng(SEED)
    floors, biases, spreads = [], [], []
    noises = [levels * rng.standard_normal(loader_force_N.shape) for _ in range(REALISATIONS)]
    runs = respond([loader_force_N + s * noise for noise in noises for s in (1.0, -1.0)])
    for up, down in zip(runs[::2], runs[1::2]):
        linear = (0.5 * (up - down))[part]
        near_nyquist = np.array([noise_sigma(linear[:, j], rate_hz) for j in range(linear.shape[1])]) ** 2
        floors.append(1.0 + np.maximum(np.mean(linear ** 2, axis=0) - near_nyquist, 0.0) / sigma ** 2)
        biases.append(0.5 * (up + down) - nominal)
        spreads.append(sum_of_squares_variance(linear / sigma))
    # The floor and the bias their means; the spread the largest: the response through closed stops
    # is heavy-tailed (a few contacts carry most of it), and one realisation may miss its tail.
    return np.mean(floors, axis=0), np.mean(biases, axis=0), float(np.max(spreads))


def sum_of_squares_variance(d: NDArray[np.float64]) -> float:
    """The variance of sum_t ||e_t + d_t||^2 over and above white unit noise e's 2 n m: for
    Gaussian d (n, m) with the lagged cross-covariances of this realisation (lags to n / 4:
    beyond them the estimate is its own noise), 2 sum_ij sum_k (n - |k|) (g_ij(k) / n)^2,
    plus the cross term's 4 sum ||d||^2."""
    n, m = d.shape
    lags = max(1, n // 4)
    spec = np.fft.rfft(d - d.mean(axis=0), 2 * n, axis=0)                      # (F, m)
    g = np.fft.irfft(spec[:, :, None] * spec[:, None, :].conj(), 2 * n, axis=0)  # (2n, m, m): g_ij(k)
    k = np.arange(-lags + 1, lags)
    weight = (n - np.abs(k)) / n ** 2
    g2 = (g[k] ** 2).sum(axis=(1, 2))
    return float(2.0 * np.sum(weight * g2) + 4.0 * np.sum(d ** 2))
