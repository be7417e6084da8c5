"""The estimators on their own, against systems whose answers are known in closed form.

* Band-averaged H1 of a sweep through a discrete IIR filter (scipy.signal.lfilter): its exact
  response is freqz's; with noise on the output the coherence falls and H1 stays unbiased.
* The local polynomial method separates two random inputs through two different filters.
* Vector fitting finds the poles of a rational function built from chosen poles, with and
  without noise; a spare pole pair does not split a mode.
* The 7-post analysis imports no ROS or bag module (docs/architecture.md), checked in a fresh interpreter.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from aero_rig_nodes.analysis.bode import db
from aero_rig_nodes.analysis.car import band_h1, band_spectra, identify_modes, vector_fit
from aero_rig_nodes.analysis.car.spectra import h1_estimates, local_polynomial_h1

FS = 1000.0


def _resonator(f_hz: float, zeta: float):
    """A discrete second-order low-pass (bilinear), DC gain 1."""
    w = 2 * np.pi * f_hz
    return signal.bilinear([w * w], [1.0, 2 * zeta * w, w * w], fs=FS)


def _sweep(seconds: float = 30.0):
    t = np.arange(int(seconds * FS)) / FS
    x = signal.chirp(t, 1.0, seconds, 20.0, method="logarithmic") * np.sin(np.pi * np.clip(t / seconds, 0, 1)) ** 0.1
    return np.concatenate([np.zeros(1000), x, np.zeros(3000)])


def _exact(b, a, f):
    return signal.freqz(b, a, worN=f, fs=FS)[1]


def test_band_h1_of_a_sweep_is_the_filters_response():
    b, a = _resonator(4.0, 0.2)
    x = _sweep()
    y = signal.lfilter(b, a, x)
    h = band_h1(band_spectra(x, y, FS, input_names=["x"], output_names=["y"]))[("x", "y")]
    band = h.excited(-20.0, margin_bins=1)
    ratio = h.response[band] / _exact(b, a, h.freq_hz[band])
    assert band.sum() > 100
    assert np.max(np.abs(db(ratio))) < 0.05 and np.max(np.abs(np.degrees(np.angle(ratio)))) < 0.3
    assert h.coherence[band].min() > 0.99          # H's own change across a band near the peak: 0.997


def test_noise_on_the_output_lowers_the_coherence_not_the_gain():
    b, a = _resonator(4.0, 0.2)
    x = _sweep()
    y = signal.lfilter(b, a, x)
    rng = np.random.default_rng(3)
    noisy = y + 0.05 * np.std(y) * rng.normal(size=y.size)
    h = band_h1(band_spectra(x, noisy, FS, input_names=["x"], output_names=["y"], resolution_hz=0.5))[("x", "y")]
    band = h.excited(-20.0, margin_bins=1) & (h.freq_hz > 2) & (h.freq_hz < 8)
    ratio = h.response[band] / _exact(b, a, h.freq_hz[band])
    assert np.median(h.coherence[band]) < 0.999
    assert abs(np.mean(db(ratio))) < 0.05          # unbiased on average


def test_local_polynomial_h1_separates_two_random_inputs():
    rng = np.random.default_rng(5)
    n = int(120 * FS)
    x = signal.sosfiltfilt(signal.butter(4, [0.5, 30.0], "bandpass", fs=FS, output="sos"), rng.normal(size=(2, n)),
                           axis=1)
    x[:, :2000] *= np.linspace(0, 1, 2000)
    x[:, -2000:] *= np.linspace(1, 0, 2000)
    x = np.hstack([np.zeros((2, 500)), x, np.zeros((2, 3000))])
    (b1, a1), (b2, a2) = _resonator(3.0, 0.25), _resonator(9.0, 0.1)
    y = signal.lfilter(b1, a1, x[0]) + 0.5 * signal.lfilter(b2, a2, x[1])
    est = local_polynomial_h1(x, y[None, :], FS, input_names=["a", "b"], output_names=["y"])
    assert h1_estimates(x, y[None, :], FS, input_names=["a", "b"], output_names=["y"])[("a", "y")].method == "h1_lpm"
    for name, (bb, aa, gain) in {"a": (b1, a1, 1.0), "b": (b2, a2, 0.5)}.items():
        h = est[(name, "y")]
        band = (h.freq_hz > 1.0) & (h.freq_hz < 25.0)
        ratio = h.response[band] / (gain * _exact(bb, aa, h.freq_hz[band]))
        assert np.max(np.abs(db(ratio))) < 0.05 and np.max(np.abs(np.degrees(np.angle(ratio)))) < 0.3, name
        assert h.coherence[band].min() > 0.999 and h.method == "h1_lpm"


def _rational(f, poles, residues, d=0.0):
    s = 2j * np.pi * np.asarray(f)
    return d + sum(r / (s - p) + np.conj(r) / (s - np.conj(p)) for p, r in zip(poles, residues))


def _pole(f_hz, zeta):
    w = 2 * np.pi * f_hz
    return complex(-zeta * w, w * np.sqrt(1 - zeta**2))


def test_vector_fit_finds_the_poles():
    f = np.linspace(1.0, 20.0, 150)
    poles = [_pole(3.47, 0.26), _pole(4.51, 0.30), _pole(9.4, 0.24)]
    rng = np.random.default_rng(2)
    h = np.stack([_rational(f, poles, [complex(*rng.normal(size=2)) * abs(p) for p in poles], d=rng.normal())
                  for _ in range(5)])
    found, fit = identify_modes(f, h)
    assert fit.rms_error < 1e-3
    assert len(found) == 3                                   # spare pairs do not split a mode
    for m, p in zip(found, poles):
        assert m.freq_hz == pytest.approx(abs(p) / (2 * np.pi), rel=1e-4)
        assert m.damping_ratio == pytest.approx(-p.real / abs(p), abs=1e-4)
    noisy = h * (1 + 0.01 * (rng.normal(size=h.shape) + 1j * rng.normal(size=h.shape)))
    found, _ = identify_modes(f, noisy)
    for p in poles:
        nearest = min(found, key=lambda m: abs(m.freq_hz - abs(p) / (2 * np.pi)))
        assert nearest.freq_hz == pytest.approx(abs(p) / (2 * np.pi), rel=0.01)


def test_vector_fit_alone_reproduces_the_data():
    f = np.linspace(0.5, 25.0, 120)
    h = _rational(f, [_pole(5.0, 0.1)], [complex(3.0, -40.0)], d=0.2)[None, :]
    fit = vector_fit(2j * np.pi * f, h, n_pairs=2)
    np.testing.assert_allclose(fit.evaluate(2j * np.pi * f), h, rtol=1e-6, atol=1e-9)


def test_the_car_analysis_imports_no_ros_or_bag_module():
    pkg = Path(__file__).resolve().parents[3] / "src" / "aero_rig_nodes"
    code = ("import sys, aero_rig_nodes.analysis.car as c; c.write_car_report; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags', 'mcap', 'aero_rig_msgs') "
            "or m.startswith(('aero_rig_nodes.bagio', 'aero_rig_nodes.nodes', 'aero_rig_nodes.cli'))]; "
            "print(bad); sys.exit(1 if bad else 0)")
    done = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=str(pkg)),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
