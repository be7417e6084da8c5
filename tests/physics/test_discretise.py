"""Discrete aero filter: against the exact bilinear and hold maps of the continuous c_a C(s) built
here, a sine fit of the streaming object, the accuracy figures of docs/results.md, and rate checks."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy import signal

from aero_rig_nodes.physics import (
    DiscreteAeroFilter, ParameterError, RigParams, SampleRateError, discretisation_error, require_rate,
)

WING = RigParams.paper().wing
CA = np.pi * 1.204 * 0.241 * 50.0
KR_S = 0.241 / 100.0                         # c / 2U: k = omega * KR_S
JONES = ((0.165, 0.045), (0.335, 0.30))      # (numerator, lag) pairs of Eq. 18, k <= 0.5 set


def continuous_s(s: np.ndarray) -> np.ndarray:
    """c_a C(s): Eq. 18 with j/k = -1/(k_r s), i.e. C = 1 - sum b / (1 + a / (k_r s))."""
    s = np.asarray(s, complex)
    return CA * (1 - sum(b / (1 + a / (KR_S * s)) for b, a in JONES))


def continuous(f: np.ndarray) -> np.ndarray:
    return continuous_s(2j * np.pi * np.asarray(f, float))


def circulatory_polynomials() -> tuple[np.ndarray, np.ndarray]:
    """c_a C(s) = num / den in s: C = 1 - sum b k_r s / (k_r s + a) over one common denominator."""
    (b1, a1), (b2, a2) = JONES
    lag1, lag2 = np.array([KR_S, a1]), np.array([KR_S, a2])
    num = np.polymul(lag1, lag2) - b1 * np.polymul([KR_S, 0.0], lag2) - b2 * np.polymul([KR_S, 0.0], lag1)
    return CA * num, np.polymul(lag1, lag2)


def independent_discrete(f: np.ndarray, dt_s: float, method: str, prewarp_hz: float | None = None) -> np.ndarray:
    """The sampled filter's response at z = exp(j w dt), not through python-control.

    Tustin: the bilinear substitution s = K (z - 1) / (z + 1), K = 2 / dt, or w0 / tan(w0 dt / 2)
    when pre-warped at w0, put into c_a C(s). ZOH: scipy's cont2discrete of num / den.
    """
    w = 2 * np.pi * np.asarray(f, float)
    z = np.exp(1j * w * dt_s)
    if method == "tustin":
        gain = 2 / dt_s if prewarp_hz is None else 2 * np.pi * prewarp_hz / np.tan(np.pi * prewarp_hz * dt_s)
        return continuous_s(gain * (z - 1) / (z + 1))
    num_d, den_d, _ = signal.cont2discrete(circulatory_polynomials(), dt_s, method="zoh")
    return np.polyval(num_d.ravel(), z) / np.polyval(den_d, z)


def error_db_deg(f: np.ndarray, dt_s: float, method: str, prewarp_hz: float | None = None) -> tuple[np.ndarray, ...]:
    ratio = independent_discrete(f, dt_s, method, prewarp_hz) / continuous(f)
    return 20 * np.log10(np.abs(ratio)), np.degrees(np.angle(ratio))


def sine_fit(filt: DiscreteAeroFilter, f: float, n: int) -> complex:
    """Run the streaming filter on sin(w t_k); least-squares amplitude/phase of the settled output."""
    t = np.arange(n) * filt.dt_s
    y = np.array([filt.step(v) for v in np.sin(2 * np.pi * f * t)])
    tail = slice(n // 2, n)
    basis = np.column_stack([np.sin(2 * np.pi * f * t[tail]), np.cos(2 * np.pi * f * t[tail])])
    s, c = np.linalg.lstsq(basis, y[tail], rcond=None)[0]
    return complex(s, c)  # y = Re(G) sin + Im(G) cos for G the response to sin


@pytest.mark.parametrize("method, prewarp", [("tustin", None), ("tustin", 20.0), ("zoh", None)])
def test_low_frequency_matches_continuous(method: str, prewarp) -> None:
    mag, ph = discretisation_error(WING, 1e-3, method, [0.01, 0.1], prewarp)
    assert np.all(np.abs(mag) < 1e-3) and np.all(np.abs(ph) < 0.01)


@pytest.mark.parametrize("rate_hz", [250.0, 1000.0])
@pytest.mark.parametrize("method, prewarp", [("tustin", None), ("tustin", 20.0), ("zoh", None)])
def test_error_function_equals_the_independent_maps(method: str, prewarp, rate_hz: float) -> None:
    f = np.geomspace(0.01, 0.45 * rate_hz, 300)
    mag, ph = discretisation_error(WING, 1 / rate_hz, method, f, prewarp)
    want_mag, want_ph = error_db_deg(f, 1 / rate_hz, method, prewarp)
    np.testing.assert_allclose(mag, want_mag, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ph, want_ph, rtol=0, atol=1e-8)


@pytest.mark.parametrize("method, prewarp", [("tustin", None), ("zoh", None), ("tustin", 30.0)])
def test_streaming_sine_response_matches_the_independent_map(method: str, prewarp) -> None:
    dt, f = 1 / 250, 30.0
    filt = DiscreteAeroFilter.from_params(WING, dt, method, prewarp)
    measured = sine_fit(filt, f, 4000)   # slowest wake lag 0.054 s: settled long before n/2
    assert measured == pytest.approx(independent_discrete(np.array([f]), dt, method, prewarp)[0], rel=1e-9)
    off = abs(measured - continuous(np.array([f]))[0])
    if prewarp == f:
        assert off < 1e-9 * CA      # pre-warped Tustin is exact at its frequency
    else:
        assert off > 1e-3 * CA      # 30 Hz at 250 Hz: the sampling error is real (0.5-5 %)


def test_readme_tustin_and_zoh_accuracy_at_1khz_up_to_20hz() -> None:
    """docs/results.md: 'Tustin filter at 1 kHz within 0.003 dB / 0.003 deg of the continuous model up to
    20 Hz (ZOH: 0.11 dB / 1.1 deg)'. From the exact maps: Tustin 0.0029 dB (at 20 Hz) and
    0.0034 deg (at ~16.6 Hz: the phase error is not monotonic), so the 0.003 deg of docs/results.md is
    rounded below the true maximum; ZOH 0.11 dB / 1.1 deg (1.14 deg at 20 Hz)."""
    f = np.linspace(0.0, 20.0, 4001)[1:]
    mag, ph = error_db_deg(f, 1e-3, "tustin")
    assert np.max(np.abs(mag)) == pytest.approx(0.0029, abs=5e-5)
    assert np.max(np.abs(mag)) <= 0.003
    assert np.max(np.abs(ph)) == pytest.approx(0.0034, abs=5e-5)
    assert 15.0 < f[np.argmax(np.abs(ph))] < 18.0
    mag, ph = error_db_deg(f, 1e-3, "zoh")
    assert np.max(np.abs(mag)) == pytest.approx(0.11, abs=5e-3)
    assert np.max(np.abs(ph)) == pytest.approx(1.1, abs=0.05)
    # the node's rate check sees the same worst case
    require_rate(WING, 1e-3, max_err_db=0.003, max_err_deg=0.0035, f_max_hz=20.0)
    with pytest.raises(SampleRateError):
        require_rate(WING, 1e-3, max_err_db=0.003, max_err_deg=0.003, f_max_hz=20.0)


def test_prewarped_tustin_is_exact_at_the_prewarp_frequency() -> None:
    mag, ph = discretisation_error(WING, 1 / 250, "tustin", [20.0], prewarp_hz=20.0)
    assert abs(mag[0]) < 1e-10 and abs(ph[0]) < 1e-8
    mag, _ = discretisation_error(WING, 1 / 250, "tustin", [20.0])
    assert abs(mag[0]) > 1e-2


def test_error_order_in_dt() -> None:
    f = [10.0, 30.0]
    t1, t2 = (discretisation_error(WING, dt, "tustin", f)[0] for dt in (2e-3, 1e-3))
    z1, z2 = (discretisation_error(WING, dt, "zoh", f)[1] for dt in (2e-3, 1e-3))
    assert t1 / t2 == pytest.approx([4.0, 4.0], rel=0.02)   # bilinear: second order
    assert z1 / z2 == pytest.approx([2.0, 2.0], rel=0.02)   # hold: first order


def test_filter_twin_reset_and_quasi_steady() -> None:
    filt = DiscreteAeroFilter.from_params(WING, 1e-3)
    v = np.random.default_rng(3).standard_normal(500)
    stepped = np.array([filt.step(x) for x in v])
    filt.reset()
    assert np.allclose(filt.filter(v[:200]), stepped[:200], rtol=0, atol=1e-12)
    assert np.allclose(filt.filter(v[200:]), stepped[200:], rtol=0, atol=1e-12)  # state carried
    filt.reset()
    # from rest the first output is the feedthrough: Tustin's z -> infinity is s = 2 / dt
    assert np.all(filt.state == 0) and filt.step(2.0) == pytest.approx(2.0 * continuous_s(2 / 1e-3).real, rel=1e-12)
    qs = DiscreteAeroFilter.from_params(WING, 1e-3, model="quasi_steady")
    assert qs.step(1.5) == pytest.approx(CA * 1.5)
    filt.reset()
    assert filt.filter(np.ones(20000))[-1] == pytest.approx(CA, rel=1e-9)  # C(0) = 1: steady heave velocity


def test_require_rate_refuses_too_low_a_rate_with_a_clear_message() -> None:
    with pytest.raises(SampleRateError) as err:
        require_rate(WING, 1 / 250, max_err_db=0.01, max_err_deg=0.1, f_max_hz=50.0)
    msg = str(err.value)
    assert "250 Hz" in msg and "dB" in msg and "deg" in msg and "would do" in msg
    # the rate it suggests meets the limits by the exact map; one step (2^1/4) lower does not
    hint_hz = float(re.search(r"about (\d+) Hz would do", msg).group(1))
    f = np.linspace(0.0, 50.0, 5001)[1:]
    mag, ph = error_db_deg(f, 1 / hint_hz, "tustin")
    assert np.abs(mag).max() <= 0.01 and np.abs(ph).max() <= 0.1
    mag, ph = error_db_deg(f, 2**0.25 / hint_hz, "tustin")
    assert np.abs(mag).max() > 0.01 or np.abs(ph).max() > 0.1
    require_rate(WING, 1 / 2000, max_err_db=0.01, max_err_deg=0.1, f_max_hz=50.0)
    with pytest.raises(SampleRateError, match="Nyquist"):
        require_rate(WING, 1 / 100, max_err_db=1, max_err_deg=10, f_max_hz=60.0)
    with pytest.raises(SampleRateError, match="zoh"):
        require_rate(WING, 1 / 1000, max_err_db=0.1, max_err_deg=0.5, f_max_hz=20.0, method="zoh")


def test_bad_filter_arguments() -> None:
    with pytest.raises(ParameterError, match="prewarp_hz = 10.0: only valid with method 'tustin'"):
        DiscreteAeroFilter.from_params(WING, 1e-3, "zoh", 10.0)
    with pytest.raises(ParameterError, match="dt_s = 0"):
        DiscreteAeroFilter.from_params(WING, 0)
    with pytest.raises(ParameterError, match="method = 'euler'"):
        DiscreteAeroFilter.from_params(WING, 1e-3, "euler")
    with pytest.raises(ParameterError, match="prewarp_hz = 600.0"):
        DiscreteAeroFilter.from_params(WING, 1e-3, "tustin", 600.0)
    with pytest.raises(ParameterError, match="jones_piecewise"):
        DiscreteAeroFilter.from_params(WING, 1e-3, model="jones_piecewise")


@pytest.mark.parametrize("method, prewarp", [("tustin", None), ("tustin", 20.0), ("zoh", None)])
@pytest.mark.parametrize("model", ["jones_low_k", "jones_high_k", "quasi_steady"])
def test_the_closed_form_per_wake_lag_is_python_controls_sampled_filter(method, prewarp, model):
    """The loaders' numpy discretisation (no python-control at run time) against python-control's
    ``sample`` of the continuous c_a C(s), at 1 kHz, to rounding, over 0.01 Hz - Nyquist."""
    from aero_rig_nodes.physics.discretise import circulatory_frf_discrete

    f = np.geomspace(0.01, 499.0, 300)
    ours = circulatory_frf_discrete(WING, 1e-3, method, f, prewarp, model)
    reference = DiscreteAeroFilter.from_params(WING, 1e-3, method, prewarp, model).frequency_response(f)
    np.testing.assert_allclose(ours, reference, rtol=1e-10, atol=0)
