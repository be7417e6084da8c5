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

__all__ = ["noise_floor"]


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
