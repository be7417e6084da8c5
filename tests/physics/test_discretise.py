"""Discrete aero filter: against the continuous response, a sine fit of the streaming object, and rate checks."""

from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics import (
    DiscreteAeroFilter, ParameterError, RigParams, SampleRateError, circulatory_ss, discretisation_error,
    require_rate,
)

WING = RigParams.paper().wing
CA = np.pi * 1.204 * 0.241 * 50.0


def continuous(f: np.ndarray) -> np.ndarray:
    k = 2 * np.pi * f * 0.241 / 100.0
    return CA * (1 - 0.165 / (1 - 0.045j / k) - 0.335 / (1 - 0.30j / k))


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


@pytest.mark.parametrize("method, prewarp", [("tustin", None), ("zoh", None), ("tustin", 30.0)])
def test_streaming_sine_response_matches_error_function(method: str, prewarp) -> None:
    dt, f = 1 / 250, 30.0
    filt = DiscreteAeroFilter.from_params(WING, dt, method, prewarp)
    measured = sine_fit(filt, f, 4000)   # slowest wake lag 0.054 s: settled long before n/2
    mag, ph = discretisation_error(WING, dt, method, [f], prewarp)
    predicted = continuous(np.array([f]))[0] * 10 ** (mag[0] / 20) * np.exp(1j * np.radians(ph[0]))
    assert measured == pytest.approx(predicted, rel=1e-6)
    assert abs(measured - continuous(np.array([f]))[0]) > 1e-4 * CA or prewarp  # the error is real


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
    assert np.all(filt.state == 0) and filt.step(2.0) == pytest.approx(0.5 * CA * 2.0 * (1 + 0.0), rel=0.05)
    qs = DiscreteAeroFilter.from_params(WING, 1e-3, model="quasi_steady")
    assert qs.step(1.5) == pytest.approx(CA * 1.5)
    cont_dc = np.asarray(circulatory_ss(WING).dcgain()).item()
    assert np.asarray(filt.sysd.dcgain()).item() == pytest.approx(cont_dc)


def test_require_rate_refuses_too_low_a_rate_with_a_clear_message() -> None:
    with pytest.raises(SampleRateError) as err:
        require_rate(WING, 1 / 250, max_err_db=0.01, max_err_deg=0.1, f_max_hz=50.0)
    msg = str(err.value)
    assert "250 Hz" in msg and "dB" in msg and "deg" in msg and "would do" in msg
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
