"""Sine fits and H1 against signals whose answer is known independently of the estimators."""
from __future__ import annotations

import control
import numpy as np
import pytest
from scipy import signal

from aero_rig_nodes.analysis import (AnalysisError, BodeData, Dwell, InsufficientDataError, fit_sine, h1_bode,
                                     model_frf, sine_dwell_bode, wrap_deg)

FS = 1000.0


def test_sine_fit_is_exact_for_a_clean_sine_over_a_non_integer_number_of_periods():
    t = np.arange(1733) / FS  # 1.733 s of 3.7 Hz: 6.4 periods
    y = 0.25 + 0.0123 * np.sin(2 * np.pi * 3.7 * t + 0.6)
    fit = fit_sine(t, y, 3.7)
    assert fit.mean == pytest.approx(0.25, abs=1e-14)
    assert fit.amplitude == pytest.approx(0.0123, rel=1e-12)
    assert fit.phase_rad == pytest.approx(0.6, abs=1e-12)
    assert fit.r2 == pytest.approx(1.0, abs=1e-12) and fit.residual_rms < 1e-14


def test_sine_fit_phase_is_relative_to_t_ref():
    t = 10.0 + np.arange(2000) / FS
    fit = fit_sine(t, np.sin(2 * np.pi * 2.0 * (t - 10.0) - 1.0), 2.0, t_ref_s=10.0)
    assert fit.phase_rad == pytest.approx(-1.0, abs=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_sine_fit_in_white_noise_is_within_its_standard_error(seed):
    """Least squares of A sin + noise sigma over N samples: std(A) = std(A phi) = sigma sqrt(2 / N)."""
    rng = np.random.default_rng(seed)
    t = np.arange(5000) / FS
    amp, phase, sigma = 2e-3, -2.0, 5e-4
    y = -1e-3 + amp * np.sin(2 * np.pi * 7.0 * t + phase) + rng.normal(0.0, sigma, t.size)
    fit = fit_sine(t, y, 7.0)
    se = sigma * np.sqrt(2.0 / t.size)
    assert abs(fit.amplitude - amp) < 4 * se
    assert abs(wrap_deg(np.degrees(fit.phase_rad - phase))) < np.degrees(4 * se / amp)
    assert abs(fit.mean + 1e-3) < 4 * sigma / np.sqrt(t.size)
    # R^2 = signal variance / (signal + noise variance)
    assert fit.r2 == pytest.approx((amp**2 / 2) / (amp**2 / 2 + sigma**2), abs=0.02)
    assert fit.residual_rms == pytest.approx(sigma, rel=0.05)


def test_sine_dwell_bode_gives_eq8_gain_and_eq9_phase_per_dwell_after_the_settling():
    """Output = gain x input shifted by a phase per dwell, plus a decaying transient the settling removes."""
    gains_db, phases_deg = [6.0, 0.0, -20.0, -45.0], [-10.0, -90.0, -170.0, -250.0]
    freqs = [1.0, 4.0, 16.0, 40.0]
    t_parts, x_parts, y_parts, dwells, t0 = [], [], [], [], 0.0
    for f, g, p in zip(freqs, gains_db, phases_deg):
        t = t0 + np.arange(3000) / FS
        x = 0.002 * np.sin(2 * np.pi * f * (t - t0) + 0.3)
        y = 10 ** (g / 20) * 0.002 * np.sin(2 * np.pi * f * (t - t0) + 0.3 + np.radians(p))
        y = y + 0.01 * np.exp(-(t - t0) / 0.05)  # transient: gone (e^-20) after 1 s
        t_parts.append(t), x_parts.append(x), y_parts.append(y), dwells.append(Dwell(f, t0, t0 + 3.0))
        t0 += 3.0
    bode = sine_dwell_bode(np.concatenate(t_parts), np.concatenate(x_parts), np.concatenate(y_parts),
                           dwells[::-1], settle_s=1.0)
    np.testing.assert_allclose(bode.freq_hz, freqs)  # sorted whatever the schedule order
    np.testing.assert_allclose(bode.magnitude_db, gains_db, atol=1e-6)
    np.testing.assert_allclose(bode.phase_deg, phases_deg, atol=1e-6)  # unwrapped past -180
    assert np.all(bode.coherence > 0.999999) and bode.method == "sine_dwell"


def test_sine_dwell_needs_whole_periods_after_the_settling():
    t = np.arange(2500) / FS
    x = np.sin(2 * np.pi * 1.0 * t)
    with pytest.raises(InsufficientDataError, match="1 Hz .* 1 whole period"):
        sine_dwell_bode(t, x, x, [Dwell(1.0, 0.0, 2.5)], settle_s=1.0)
    with pytest.raises(InsufficientDataError, match="does not move"):
        sine_dwell_bode(t, np.zeros_like(t), x, [Dwell(5.0, 0.0, 2.5)], settle_s=1.0)


class _Resonator:
    """A known discrete LTI: the ZOH of a 2nd-order 12 Hz, zeta 0.15 resonance (scipy, not our code)."""

    def __init__(self, fs: float) -> None:
        wn, zeta = 2 * np.pi * 12.0, 0.15
        self.a, self.b, self.c, self.d, _ = signal.cont2discrete(signal.tf2ss([wn**2], [1, 2 * zeta * wn, wn**2]),
                                                                 1 / fs, method="zoh")
        self.fs = fs

    def simulate(self, x: np.ndarray) -> np.ndarray:
        _, y, _ = signal.dlsim((self.a, self.b, self.c, self.d, 1 / self.fs), x)
        return y[:, 0]

    def frf(self, freq_hz: np.ndarray) -> np.ndarray:
        """C (zI - A)^-1 B + D at z = exp(j w dt)."""
        z = np.exp(2j * np.pi * np.asarray(freq_hz) / self.fs)
        eye = np.eye(self.a.shape[0])
        return np.array([(self.c @ np.linalg.solve(zi * eye - self.a, self.b) + self.d)[0, 0] for zi in z])


def test_h1_of_a_known_lti_under_white_noise_matches_its_exact_frf():
    fs = 500.0
    sys = _Resonator(fs)
    rng = np.random.default_rng(1)
    x = rng.normal(size=int(240 * fs))
    bode = h1_bode(x, sys.simulate(x), fs, segment_s=4.0)
    exact = sys.frf(bode.freq_hz)
    band = (bode.freq_hz >= 1.0) & (bode.freq_hz <= 100.0)
    ratio = bode.response[band] / exact[band]
    # No output noise: what is left is Hann leakage at the resonance (bandwidth 3.6 Hz, bins 0.25 Hz),
    # which also dents the coherence there (0.993 measured).
    assert np.all(bode.coherence[band] > 0.99)
    assert np.max(np.abs(20 * np.log10(np.abs(ratio)))) < 0.1
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 0.6


def test_h1_is_unbiased_by_output_noise_and_its_coherence_and_scatter_follow_theory():
    """Output noise lowers the coherence to Syy / (Syy + Snn) and scatters H1 by about
    sqrt(1 - coh) / (sqrt(coh) sqrt(2 n)) with n independent segments, without bias."""
    fs = 500.0
    sys = _Resonator(fs)
    rng = np.random.default_rng(2)
    x = rng.normal(size=int(400 * fs))
    noise_sigma = 0.5
    bode = h1_bode(x, sys.simulate(x) + rng.normal(0.0, noise_sigma, x.size), fs, segment_s=4.0)
    exact = sys.frf(bode.freq_hz)
    band = (bode.freq_hz >= 1.0) & (bode.freq_hz <= 60.0)
    # Both spectra are flat-density white: Sxx = 2 / fs one-sided, Snn = 2 sigma^2 / fs.
    coh_theory = np.abs(exact) ** 2 / (np.abs(exact) ** 2 + noise_sigma**2)
    # Coherence estimates scatter by ~sqrt(2) (1 - coh) sqrt(coh) / sqrt(n): a few hundredths here.
    np.testing.assert_allclose(bode.coherence[band], coh_theory[band], atol=0.12)
    assert abs(np.mean(bode.coherence[band] - coh_theory[band])) < 0.01
    rel_err = np.abs(bode.response[band] / exact[band] - 1.0)
    n_independent = 400 / 4.0  # non-overlapping segments: conservative
    bound = np.sqrt(1 - coh_theory[band]) / np.sqrt(coh_theory[band] * 2 * n_independent)
    assert np.mean(rel_err < 3 * bound + 0.01) > 0.98
    assert abs(np.mean(np.abs(bode.response[band]) / np.abs(exact[band])) - 1.0) < 0.01  # no bias


def test_h1_input_psd_marks_the_excited_band_and_erodes_its_edges():
    fs = 200.0
    rng = np.random.default_rng(3)
    x = signal.sosfilt(signal.butter(8, [5.0, 20.0], "bandpass", fs=fs, output="sos"), rng.normal(size=20000))
    bode = h1_bode(x, 2 * x, fs, segment_s=4.0)
    mask = bode.excited(-30.0, margin_bins=2)
    f_in = bode.freq_hz[mask]
    assert 3.0 < f_in.min() < 5.0 and 20.0 < f_in.max() < 30.0
    assert np.all(np.abs(bode.response[mask] - 2.0) < 1e-9)
    loose = bode.excited(-30.0, margin_bins=0)
    assert loose.sum() == mask.sum() + 4  # one band, two bins dropped at each edge


def test_h1_refuses_what_it_cannot_estimate():
    with pytest.raises(InsufficientDataError):
        h1_bode(np.arange(100.0), np.arange(100.0), 1000.0)
    with pytest.raises(InsufficientDataError, match="does not move"):
        h1_bode(np.ones(5000), np.arange(5000.0), 1000.0)
    with pytest.raises(AnalysisError):
        h1_bode(np.ones(5000), np.ones(4000), 1000.0)


def test_model_frf_evaluates_continuous_and_discrete_systems_with_a_delay():
    f = np.array([0.5, 3.0, 30.0])
    s = 2j * np.pi * f
    g = control.tf([2.0, 3.0], [1.0, 4.0, 25.0])
    np.testing.assert_allclose(model_frf(g, f), (2 * s + 3) / (s**2 + 4 * s + 25), rtol=1e-12)
    np.testing.assert_allclose(model_frf(g, f, delay_s=0.01), (2 * s + 3) / (s**2 + 4 * s + 25) * np.exp(-s * 0.01),
                               rtol=1e-12)
    gd = control.sample_system(g, 1e-3, "zoh")
    z = np.exp(s * 1e-3)
    num, den = np.squeeze(gd.num), np.squeeze(gd.den)
    np.testing.assert_allclose(model_frf(gd, f), np.polyval(num, z) / np.polyval(den, z), rtol=1e-9)


def test_compare_reports_a_known_gain_and_phase_offset_and_ignores_whole_turns():
    f = np.geomspace(1, 30, 12)
    model = model_frf(control.tf([1.0], [1.0, 1.0]), f)
    offset = 10 ** (0.05 / 20) * np.exp(1j * np.radians(2.0 + 360.0))
    coherence = np.where(f < 20, 1.0, 0.5)
    data = BodeData(f, model * offset, coherence, "h1")
    cmp = data.compare(model, min_coherence=0.9)
    assert cmp.n == int(np.sum(f < 20))
    assert cmp.max_abs_db == pytest.approx(0.05, abs=1e-12) and cmp.max_abs_deg == pytest.approx(2.0, abs=1e-9)
    assert cmp.f_max_hz < 20
    assert data.compare(model, min_coherence=2.0).n == 0
    with pytest.raises(AnalysisError):
        data.compare(model[:-1])


# ---- the sine-dwell figure of docs/results.md on the rig's discrete quarter car ----------------------------
# The paper's car (sec. 5.2) and wing, written out; the rig's discrete model is built from them
# with scipy below, the continuous F1/F2 by solving Eq. 26 (with Eq. 13's force) at each s.
QC_MS_KG, QC_MU_KG, QC_KU_NPM, QC_KS_NPM, QC_CS_NSPM = 40.0, 8.0, 15000.0, 2000.0, 1200.0
WING_MA_KG = np.pi / 4 * 1.204 * 0.241**2 * 1.0          # added mass, pi/4 rho c^2 span
WING_CA_NSPM = np.pi * 1.204 * 0.241 * 50.0 * 1.0        # circulatory damping, pi rho c U span
WING_KR_S = 0.241 / (2 * 50.0)                            # c / 2U
JONES = ((0.165, 0.045), (0.335, 0.30))                   # Eq. 18, k <= 0.5 set
RIG_DT_S = 1e-3


def jones_c(s: np.ndarray) -> np.ndarray:
    """C(s) = 1 - sum b k_r s / (k_r s + a)."""
    return 1 - sum(b * WING_KR_S * s / (WING_KR_S * s + a) for b, a in JONES)


def continuous_f1_f2(freq_hz: np.ndarray, aero: bool) -> tuple[np.ndarray, np.ndarray]:
    """Y1/Y3 and Y2/Y3 from the 2x2 dynamic stiffness of the quarter car (y up, downforce down)."""
    s = 2j * np.pi * np.asarray(freq_hz, float)
    sprung = (QC_MS_KG + (WING_MA_KG if aero else 0.0)) * s**2 + QC_CS_NSPM * s + QC_KS_NPM
    if aero:
        sprung = sprung + WING_CA_NSPM * s * jones_c(s)
    coupling = QC_CS_NSPM * s + QC_KS_NPM
    unsprung = QC_MU_KG * s**2 + QC_CS_NSPM * s + QC_KS_NPM + QC_KU_NPM
    det = sprung * unsprung - coupling**2
    return QC_KU_NPM * coupling / det, QC_KU_NPM * sprung / det


def rig_loop(aero: bool) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) of x_k+1 = A x_k + b r_k, the node graph's timing: the road r_k and the downforce
    are held over [t_k, t_k+1) (exact ZOH of the car), the downforce being the Tustin-sampled
    c_a C(s) of the sprung heave velocity at t_k. x = [y1, y2, y1', y2'(, filter states)]."""
    m1 = QC_MS_KG + (WING_MA_KG if aero else 0.0)
    ks, cs = QC_KS_NPM, QC_CS_NSPM
    a = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-ks / m1, ks / m1, -cs / m1, cs / m1],
                  [ks / QC_MU_KG, -(ks + QC_KU_NPM) / QC_MU_KG, cs / QC_MU_KG, -cs / QC_MU_KG]])
    b = np.array([[0, 0], [0, 0], [0, -1 / m1], [QC_KU_NPM / QC_MU_KG, 0]])  # [road, downforce]
    ad, bd, *_ = signal.cont2discrete((a, b, np.eye(4), np.zeros((4, 2))), RIG_DT_S, method="zoh")
    if not aero:
        return ad, bd[:, 0]
    (b1, a1), (b2, a2) = JONES
    lag1, lag2 = np.array([WING_KR_S, a1]), np.array([WING_KR_S, a2])
    num = np.polymul(lag1, lag2) - b1 * np.polymul([WING_KR_S, 0], lag2) - b2 * np.polymul([WING_KR_S, 0], lag1)
    num_d, den_d, _ = signal.cont2discrete((WING_CA_NSPM * num, np.polymul(lag1, lag2)), RIG_DT_S, method="bilinear")
    af, bf, cf, df = signal.tf2ss(num_d.ravel(), den_d)
    vel = np.array([[0.0, 0.0, 1.0, 0.0]])
    force_in = bd[:, 1:2]
    a_loop = np.block([[ad + force_in @ df @ vel, force_in @ cf], [bf @ vel, af]])
    return a_loop, np.concatenate([bd[:, 0], np.zeros(af.shape[0])])


def graph_drive() -> tuple[np.ndarray, np.ndarray, list[Dwell]]:
    """The graph acceptance test's drive: a 10 mm step at 0.5 s, then 2 mm dwells on top of it."""
    step_end_s, dwells_hz_s = 3.0, ((1.0, 4.0), (3.0, 3.0), (5.0, 2.4), (8.0, 2.5), (20.0, 2.5), (30.0, 2.5))
    t_step = np.arange(int(round(step_end_s / RIG_DT_S))) * RIG_DT_S
    parts, dwells, t0 = [np.where(t_step >= 0.5, 0.010, 0.0)], [], step_end_s
    for f, dur in dwells_hz_s:
        n = int(round(dur / RIG_DT_S))
        parts.append(0.010 + 0.002 * np.sin(2 * np.pi * f * np.arange(n) * RIG_DT_S))
        dwells.append(Dwell(f, t0, t0 + dur))
        t0 += dur
    road = np.concatenate(parts)
    return np.arange(road.size) * RIG_DT_S, road, dwells


@pytest.mark.parametrize("aero", [False, True], ids=["no_aero", "aero"])
def test_sine_dwell_of_the_rigs_discrete_car_meets_the_readme_figure(aero):
    """docs/results.md: 'the sine-dwell fit matches F1/F2 to 0.013 dB / 0.04 deg against the continuous model
    with the half-tick hold delay', on the graph acceptance test's drive. The graph runs the discrete
    loop built here (exact ZOH car, Tustin filter, one-tick force hold), so it is simulated without
    ROS. Bound 0.02 dB / 0.06 deg: the hold's sinc(f dt) alone is -0.0129 dB at 30 Hz, the wing's
    sampled loop adds up to ~0.04 deg near the 2.9 Hz body mode, the fit's leftover transient
    a few thousandths of a dB / degree."""
    a, b = rig_loop(aero)
    t, road, dwells = graph_drive()
    x, y = np.zeros(a.shape[0]), np.empty((road.size, 2))
    for k, r in enumerate(road):  # row k: the corner at t_k, before road r_k is applied
        y[k] = x[:2]
        x = a @ x + b * r
    for i, continuous in enumerate(continuous_f1_f2(np.array([d.freq_hz for d in dwells]), aero)):
        bode = sine_dwell_bode(t, road, y[:, i], dwells, settle_s=1.5)
        f = bode.freq_hz
        cmp = bode.compare(continuous * np.exp(-1j * np.pi * f * RIG_DT_S))
        assert cmp.n == len(dwells)
        assert cmp.max_abs_db < 0.02 and cmp.max_abs_deg < 0.06, cmp.summary()
        # the estimator alone, against the discrete loop's exact response C (zI - A)^-1 b
        z = np.exp(2j * np.pi * f * RIG_DT_S)
        exact = np.array([np.linalg.solve(zk * np.eye(a.shape[0]) - a, b)[i] for zk in z])
        estimator = bode.compare(exact)
        assert estimator.max_abs_db < 0.01 and estimator.max_abs_deg < 0.05, estimator.summary()
        # without the half-tick delay the phase is 5.4 deg off at 30 Hz
        assert bode.compare(continuous).max_abs_deg > 5.0
