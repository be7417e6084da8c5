"""Discrete circulatory aero filter for the aero-load node, its error, and a rate check.

The node runs c_a C(s) (circulatory downforce per heave velocity, see
``aero.circulatory_ss``) at the rig's tick. It is sampled with python-control
(Tustin, optionally pre-warped so the response is exact at one frequency, or
ZOH) and then stepped as a fixed 2-state update in numpy with preallocated
buffers. The added-mass part m_a y'' is not filtered here: in the plant it
joins the sprung mass (``quarter_car.mechanical_ss``); ``added_mass_kg``
gives it for reporting.

Convention: input heave velocity [m/s, positive up], output circulatory
downforce increment [N, positive down], i.e. it can be fed straight into
``DiscreteQuarterCar.step(road_m, downforce_N)``.

Two forms of the same discrete filter: ``sample_circulatory`` (python-control's
``sample``: the analysis form) and ``wake_discretisation`` (closed form per first-order
wake lag, numpy only: what the loaders run and reschedule with the air speed, and what the
rate check ``require_rate`` evaluates, so a loader node never imports python-control).
They agree to rounding (tests/physics/test_discretise.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .aero import (JONES_FEEDTHROUGH, JONES_WEIGHTS, TimeDomainModel, circulatory_damping_Nspm, circulatory_ss,
                   reduced_time_s, theodorsen, time_domain_coefficients)
from .errors import ParameterError, SampleRateError
from .params import WingParams

if TYPE_CHECKING:
    import control

__all__ = ["Method", "DiscreteAeroFilter", "sample_circulatory", "wake_discretisation", "circulatory_frf_discrete",
           "discretisation_error", "require_rate"]

Method = Literal["tustin", "zoh"]


def _check_sampling(dt_s: float, method: str, prewarp_hz: float | None) -> None:
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
    if method not in ("tustin", "zoh"):
        raise ParameterError(f"method = {method!r}: must be 'tustin' or 'zoh'")
    if prewarp_hz is not None:
        if method != "tustin":
            raise ParameterError(f"prewarp_hz = {prewarp_hz!r}: only valid with method 'tustin'")
        if not (0 < prewarp_hz < 0.5 / dt_s):
            raise ParameterError(f"prewarp_hz = {prewarp_hz!r}: must be in (0, Nyquist = {0.5 / dt_s:g} Hz)")


def sample_circulatory(wing: WingParams, dt_s: float, method: Method = "tustin",
                       prewarp_hz: float | None = None,
                       model: TimeDomainModel = "jones_low_k") -> control.StateSpace:
    """c_a C(s) sampled at ``dt_s`` [s] by ``method``; ``prewarp_hz`` only with Tustin."""
    _check_sampling(dt_s, method, prewarp_hz)
    sysc = circulatory_ss(wing, model)
    warp = None if prewarp_hz is None else 2.0 * np.pi * prewarp_hz
    return sysc.sample(dt_s, method=method, prewarp_frequency=warp)


# Tustin's (Ad, Bd, Cd, Dd) of p / (s + p) are (1 - h, 2 h, 1, h) / (1 + h) with h = p T / 2:
# numerators = _TUSTIN_ONE + _TUSTIN_H h, all four in one array operation (the loaders reschedule every tick).
_TUSTIN_ONE = np.array([1.0, 0.0, 1.0, 0.0]).reshape(4, 1)
_TUSTIN_H = np.array([-1.0, 2.0, 0.0, 1.0]).reshape(4, 1)


def wake_discretisation(poles_radps: ArrayLike, dt_s: float, method: Method, prewarp_hz: float | None
                        ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """(Ad, Bd, Cd/c, Dd/c) of c p / (s + p) per lag, elementwise (scipy's gbt for Tustin, exact ZOH).

    Tustin's four come as the rows of one (4, n) array for 1-D poles (it unpacks as the tuple)."""
    p = np.asarray(poles_radps, float)
    if method == "zoh":
        ad = np.exp(-p * dt_s)
        return ad, 1.0 - ad, np.ones_like(p), np.zeros_like(p)
    if method != "tustin":
        raise ParameterError(f"method = {method!r}: must be 'tustin' or 'zoh'")
    t = dt_s if prewarp_hz is None else np.tan(np.pi * prewarp_hz * dt_s) / (np.pi * prewarp_hz)
    h = p.reshape(-1) * (0.5 * t)             # = 0.5 p t exactly (a power of two), as scipy's gbt rounds it
    out = _TUSTIN_ONE + _TUSTIN_H * h
    out /= 1.0 + h
    return out.reshape((4,) + p.shape)


def circulatory_frf_discrete(wing: WingParams, dt_s: float, method: Method, freqs_hz: ArrayLike,
                             prewarp_hz: float | None = None, model: TimeDomainModel = "jones_low_k"
                             ) -> NDArray[np.complex128]:
    """The sampled c_a C at z = exp(j omega dt) [N s/m], from the closed form per wake lag.

    C(s) = 0.5 + sum_i w_i p_i / (s + p_i) with p_i = a_i / k_r (``aero.circulatory_ss``);
    each lag is discretised alone (``wake_discretisation``), as the loaders run it.
    """
    _check_sampling(dt_s, method, prewarp_hz)
    f = np.atleast_1d(np.asarray(freqs_hz, float))
    ca = circulatory_damping_Nspm(wing)
    coeffs = time_domain_coefficients(model)
    if coeffs is None:
        return np.full(f.shape, ca, dtype=complex)
    z = np.exp(2j * np.pi * f * dt_s)
    ad, bd, cd, dd = wake_discretisation(np.array(coeffs) / reduced_time_s(wing), dt_s, method, prewarp_hz)
    out = np.full(f.shape, JONES_FEEDTHROUGH, dtype=complex)
    for weight, a, b, c, d in zip(JONES_WEIGHTS, ad, bd, cd, dd):
        out += weight * (c * b / (z - a) + d)
    return ca * out



class DiscreteAeroFilter:
    """Streaming circulatory force: ``step(heave_vel_mps) -> downforce_N``, state kept.

    Output convention y[k] = C z[k] + D v[k] (same-tick feedthrough), then
    z[k+1] = A z[k] + B v[k].
    """

    def __init__(self, sysd: control.StateSpace, *, method: str = "", prewarp_hz: float | None = None) -> None:
        if sysd.ninputs != 1 or sysd.noutputs != 1 or not sysd.isdtime(strict=True):
            raise ParameterError("DiscreteAeroFilter needs a 1-input 1-output discrete system")
        self.sysd, self.dt_s, self.method, self.prewarp_hz = sysd, float(sysd.dt), method, prewarp_hz
        n = sysd.nstates
        self._a = np.asarray(sysd.A, float).reshape(n, n)
        self._b = np.asarray(sysd.B, float).reshape(n)
        self._c = np.asarray(sysd.C, float).reshape(n)
        self._d = float(np.asarray(sysd.D).reshape(()))
        self._z, self._tmp, self._bv = np.zeros(n), np.zeros(n), np.zeros(n)

    @classmethod
    def from_params(cls, wing: WingParams, dt_s: float, method: Method = "tustin",
                    prewarp_hz: float | None = None,
                    model: TimeDomainModel = "jones_low_k") -> "DiscreteAeroFilter":
        """Build from the wing; see ``sample_circulatory`` for the arguments."""
        return cls(sample_circulatory(wing, dt_s, method, prewarp_hz, model), method=method,
                   prewarp_hz=prewarp_hz)

    def step(self, heave_vel_mps: float) -> float:
        """One tick: circulatory downforce [N] for this tick's heave velocity [m/s]."""
        v = float(heave_vel_mps)
        force = float(self._c @ self._z) + self._d * v
        np.dot(self._a, self._z, out=self._tmp)
        np.multiply(self._b, v, out=self._bv)
        self._tmp += self._bv
        self._z, self._tmp = self._tmp, self._z
        return force

    def reset(self, state: ArrayLike | None = None) -> None:
        """Back to rest (zero wake states), or to a given state (e.g. carried over when
        the filter is rebuilt for a new air speed)."""
        self._z[:] = 0.0 if state is None else np.asarray(state, float)

    @property
    def state(self) -> NDArray[np.float64]:
        return self._z.copy()

    def filter(self, heave_vel_mps: ArrayLike) -> NDArray[np.float64]:
        """Vectorised twin of repeated ``step`` from the current state (state advanced too)."""
        from scipy.signal import lfilter

        v = np.asarray(heave_vel_mps, float)
        y = self._d * v
        z = self._z.copy()
        # c_a C(s) is realised diagonally and Tustin/ZOH keep A diagonal: one lfilter per state.
        if self._z.size and np.count_nonzero(self._a - np.diag(np.diag(self._a))) == 0:
            for i, pole in enumerate(np.diag(self._a)):
                zi, zf = lfilter([0.0, 1.0], [1.0, -pole], self._b[i] * v, zi=[z[i]])
                y += self._c[i] * zi
                z[i] = zf[0]
        elif self._z.size:  # general A (a caller-supplied system): plain loop
            for k, vk in enumerate(v):
                y[k] += self._c @ z
                z = self._a @ z + self._b * vk
        self._z[:] = z
        return y

    def frequency_response(self, freq_hz: ArrayLike) -> NDArray[np.complex128]:
        """Discrete response [N s/m] at z = exp(j omega dt)."""
        f = np.atleast_1d(np.asarray(freq_hz, float))
        return np.asarray(self.sysd(np.exp(2j * np.pi * f * self.dt_s)), complex).reshape(f.shape)


def discretisation_error(wing: WingParams, dt_s: float, method: Method, freqs_hz: ArrayLike,
                         prewarp_hz: float | None = None, model: TimeDomainModel = "jones_low_k"
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(magnitude error dB, phase error deg) of the sampled c_a C against the continuous one.

    Error = discrete / continuous at each frequency (positive phase = lead). Both sides
    in numpy (``circulatory_frf_discrete``; c_a C(k) with k = omega c / 2U).
    """
    f = np.atleast_1d(np.asarray(freqs_hz, float))
    disc = circulatory_frf_discrete(wing, dt_s, method, f, prewarp_hz, model)
    k = 2.0 * np.pi * f * reduced_time_s(wing)
    cont = circulatory_damping_Nspm(wing) * theodorsen(k, model)
    ratio = disc / cont
    return 20.0 * np.log10(np.abs(ratio)), np.angle(ratio, deg=True)


def _worst(wing: WingParams, dt_s: float, method: Method, f_max_hz: float,
           prewarp_hz: float | None, model: TimeDomainModel) -> tuple[float, float, float, float]:
    f = np.geomspace(min(0.01, f_max_hz), f_max_hz, 200)
    mag, ph = discretisation_error(wing, dt_s, method, f, prewarp_hz, model)
    i, j = int(np.argmax(np.abs(mag))), int(np.argmax(np.abs(ph)))
    return float(mag[i]), float(f[i]), float(ph[j]), float(f[j])


def require_rate(wing: WingParams, dt_s: float, max_err_db: float, max_err_deg: float,
                 f_max_hz: float, method: Method = "tustin", prewarp_hz: float | None = None,
                 model: TimeDomainModel = "jones_low_k") -> None:
    """Raise ``SampleRateError`` if the filter's error up to ``f_max_hz`` exceeds the limits.

    The message names the rate, the worst errors and where they occur, and the
    lowest rate (on a 2^(1/4) ladder) that would meet the limits.
    """
    rate = 1.0 / dt_s
    problem = None
    if f_max_hz >= 0.5 * rate:
        problem = f"f_max_hz = {f_max_hz:g} is not below the Nyquist frequency {0.5 * rate:g} Hz"
    else:
        mag, f_mag, ph, f_ph = _worst(wing, dt_s, method, f_max_hz, prewarp_hz, model)
        if abs(mag) > max_err_db or abs(ph) > max_err_deg:
            problem = (f"error {mag:+.3g} dB at {f_mag:.3g} Hz, {ph:+.3g} deg at {f_ph:.3g} Hz "
                       f"exceeds {max_err_db:g} dB / {max_err_deg:g} deg up to {f_max_hz:g} Hz")
    if problem is None:
        return
    need = _lowest_rate(wing, max_err_db, max_err_deg, f_max_hz, method, prewarp_hz, model)
    hint = f"; about {need:.0f} Hz would do" if need else ""
    raise SampleRateError(f"aero filter rate {rate:g} Hz (dt_s = {dt_s:g}, {method}): {problem}{hint}")


def _lowest_rate(wing: WingParams, max_err_db: float, max_err_deg: float, f_max_hz: float,
                 method: Method, prewarp_hz: float | None, model: TimeDomainModel) -> float | None:
    rate = 2.5 * f_max_hz
    while rate < 1e6:
        if prewarp_hz is None or prewarp_hz < 0.5 * rate:
            mag, _, ph, _ = _worst(wing, 1.0 / rate, method, f_max_hz, prewarp_hz, model)
            if abs(mag) <= max_err_db and abs(ph) <= max_err_deg:
                return rate
        rate *= 2 ** 0.25
    return None
