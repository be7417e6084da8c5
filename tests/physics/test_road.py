"""Road-post profiles and the post actuator against closed forms and spectra."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import chirp, csd, welch
from scipy.special import k1

from aero_rig_nodes.physics.road import (
    PostActuator, RandomRoad, TwoTrackRoad, isotropic_coherence, iso8608_gd0, iso8608_psd, step_profile,
    sweep_profile, table_profile, taper_window,
)

GD0_C_M3 = 256e-6  # ISO 8608 class C, Gd(n0) at n0 = 0.1 cycle/m


def test_iso8608_class_means_quadruple_per_class():
    assert iso8608_gd0("A") == pytest.approx(16e-6)
    assert iso8608_gd0("c") == pytest.approx(256e-6)
    assert iso8608_gd0("H") == pytest.approx(16e-6 * 4 ** 7)
    with pytest.raises(ValueError, match="road_class = 'Z'"):
        iso8608_gd0("Z")


def test_random_road_variance_equals_psd_integral_over_band():
    road = RandomRoad("C", speed_mps=20.0, seed=3, n_lines=4000)
    # closed form: int Gd0 (n/n0)^-2 dn = Gd0 n0^2 (1/n_min - 1/n_max)
    expected = iso8608_gd0("C") * 0.1 ** 2 * (1 / road.n_min_cpm - 1 / road.n_max_cpm)
    assert road.variance_m2() == pytest.approx(expected, rel=0.005)
    coarse = RandomRoad("C", speed_mps=20.0, seed=3, n_lines=300)
    samples = coarse.displacement(np.arange(0, 600.0, 0.02))
    assert np.var(samples) == pytest.approx(coarse.variance_m2(), rel=0.15)


def test_random_road_temporal_psd_matches_iso_curve():
    speed = 25.0
    road = RandomRoad("D", speed_mps=speed, seed=11, n_lines=1500)
    fs = 128.0
    t = np.arange(0, 256.0, 1 / fs)
    # Resolution 1/16 Hz (Hann main lobe +/- 1/8 Hz): a sum of lines has no power between its
    # lines, so a Welch bin must be about as wide as their spacing (<= 0.11 Hz here).
    f, pxx = welch(road.displacement(t), fs=fs, nperseg=2048)
    band = (f > 1.0) & (f < 50.0)  # inside n = 0.04 .. 2 cycle/m at 25 m/s
    n = f[band] / speed
    iso = 1024e-6 * (n / 0.1) ** -2.0 / speed  # ISO 8608 class D: Gd(n) = Gd0 (n/n0)^-2, G(f) = Gd(n) / V
    assert np.allclose(iso8608_psd(n, "D") / speed, iso, rtol=1e-12)
    ratio_db = 10 * np.log10(pxx[band] / iso)
    assert abs(np.median(ratio_db)) < 1.0
    assert np.percentile(np.abs(ratio_db), 90) < 4.0


def test_random_road_is_reproducible_from_its_seed():
    t = np.linspace(0, 5, 500)
    a = RandomRoad("B", 30.0, seed=7).displacement(t)
    assert np.array_equal(a, RandomRoad("B", 30.0, seed=7).displacement(t))
    assert not np.allclose(a, RandomRoad("B", 30.0, seed=8).displacement(t))


def test_random_road_variance_is_the_iso_integral_for_any_line_count():
    for n_lines in (1, 7, 400, 1000):
        road = RandomRoad("C", 20.0, seed=2, n_min_cpm=0.02, n_max_cpm=1.0, n_lines=n_lines)
        assert road.variance_m2() == pytest.approx(GD0_C_M3 * 0.1 ** 2 * (1 / 0.02 - 1 / 1.0), rel=1e-12)


def _old_equal_grid_road(speed_mps: float, seed: int, n_min: float = 0.011, n_max: float = 2.83, lines: int = 400):
    """The road before the random line frequencies, written out: midpoints of an equal grid."""
    edges = np.linspace(n_min, n_max, lines + 1)
    n, dn = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
    amp = np.sqrt(2 * GD0_C_M3 * (n / 0.1) ** -2 * dn)
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, lines)
    return lambda t: (amp * np.cos(np.outer(t, 2 * np.pi * n * speed_mps) + phase)).sum(axis=1)


def _correlation_at(profile, lag_s: float, record_s: float = 600.0, fs: float = 20.0) -> float:
    t = np.arange(0.0, record_s, 1 / fs)  # correlation needs no Nyquist: products of samples
    return float(np.corrcoef(profile(t), profile(t + lag_s))[0, 1])


def test_random_road_does_not_repeat_itself():
    speed = 50.0
    old_period_s = 1 / ((2.83 - 0.011) / 400 * speed)  # 1 / (dn V) of the equal grid: 2.84 s
    assert old_period_s == pytest.approx(2.838, abs=1e-3)
    # Negative control: the equal-grid road is 0.93 correlated with itself one period later.
    assert _correlation_at(_old_equal_grid_road(speed, seed=3), old_period_s) > 0.9
    road = RandomRoad("C", speed, seed=3)
    assert abs(_correlation_at(road.displacement, old_period_s)) < 0.1
    # No lag from 5 s to half an hour brings it back (autocorrelation of a 1 h record).
    fs = 10.0
    y = road.displacement(np.arange(0.0, 3600.0, 1 / fs))
    y = y - y.mean()
    n_fft = 1 << (2 * y.size - 1).bit_length()
    acf = np.fft.irfft(np.abs(np.fft.rfft(y, n_fft)) ** 2, n_fft)[:y.size]
    acf = acf / (y.size - np.arange(y.size)) / np.var(y)
    lags_s = np.arange(y.size) / fs
    assert np.max(np.abs(acf[(lags_s >= 5.0) & (lags_s <= 1800.0)])) < 0.3


def test_random_road_third_octave_powers_are_the_iso_integrals():
    speed, fs = 20.0, 128.0
    road = RandomRoad("C", speed, seed=4)  # 0.011..2.83 cycle/m: 0.22..57 Hz
    y = road.displacement(np.arange(0.0, 300.0, 1 / fs))
    window = np.hanning(y.size)
    psd = 2 * np.abs(np.fft.rfft(y * window)) ** 2 / (fs * np.sum(window ** 2))  # one-sided, m^2/Hz
    f = np.fft.rfftfreq(y.size, 1 / fs)
    errors_db = []
    for centre in 1000 * 2.0 ** (np.arange(-30, -13) / 3):  # 1 Hz .. 40 Hz
        lo, hi = centre * 2 ** (-1 / 6), centre * 2 ** (1 / 6)
        measured = np.sum(psd[(f >= lo) & (f < hi)]) * (f[1] - f[0])
        iso = GD0_C_M3 * 0.1 ** 2 * (speed / lo - speed / hi)  # int Gd0 (n/n0)^-2 dn, n = f / V
        errors_db.append(10 * np.log10(measured / iso))
    # A band holds whole bins' ISO power but for the two its edges cut: within 0.5 dB.
    assert np.max(np.abs(errors_db)) < 0.5


def test_random_road_blocks_give_the_bits_of_one_evaluation():
    road = RandomRoad("C", 50.0, seed=9)
    t = np.arange(5000) * 1e-3
    whole = road.displacement(t)
    for block in (1, 333, 1000):
        parts = np.concatenate([road.displacement(t[i:i + block]) for i in range(0, t.size, block)])
        assert np.array_equal(parts, whole)


def test_isotropic_coherence_is_the_isotropy_integral():
    """gamma(n) = S_B(k) / S(k) with S_B(k) = int Phi(sqrt(k^2 + l^2)) cos(l B) dl for the
    isotropic 2-D spectrum Phi ~ k^-3 whose profile spectrum is ~ k^-2 (Dodds & Robson)."""
    track = 1.5
    for n in (0.01, 0.1, 0.2, 0.5, 1.0):
        k = 2 * np.pi * n
        profile = quad(lambda ell: (k * k + ell * ell) ** -1.5, 0, np.inf)[0]
        cross = quad(lambda ell: (k * k + ell * ell) ** -1.5, 0, np.inf, weight="cos", wvar=track)[0]
        assert isotropic_coherence(n, track) == pytest.approx(cross / profile, rel=1e-4)
    assert isotropic_coherence(0.0, track) == 1.0


def test_two_track_road_has_the_iso_spectrum_and_the_model_coherence():
    speed, track, fs = 20.0, 1.5, 64.0
    road = TwoTrackRoad("C", speed, track, seed=5, n_min_cpm=0.05, n_max_cpm=1.5, n_lines=300)
    t = np.arange(0.0, 1024.0, 1 / fs)  # ~ 400 Welch averages per band: co-coherence std ~ 0.02
    left, right = road.displacement(t, 0), road.displacement(t, 1)
    assert np.array_equal(left, RandomRoad("C", speed, 5, 0.05, 1.5, 300).displacement(t))
    assert np.var(right) == pytest.approx(road.variance_m2(), rel=0.05)
    f, p_lr = csd(left, right, fs=fs, nperseg=1024)
    p_ll, p_rr = welch(left, fs=fs, nperseg=1024)[1], welch(right, fs=fs, nperseg=1024)[1]
    for centre in (1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0):  # 1/3-octave bands, gamma 0.7 .. 0.07
        sel = (f >= centre * 2 ** (-1 / 6)) & (f < centre * 2 ** (1 / 6))
        measured = np.sum(p_lr[sel].real) / np.sqrt(np.sum(p_ll[sel]) * np.sum(p_rr[sel]))
        x = 2 * np.pi * f[sel] / speed * track  # the model written out: x K1(x), weighted by Gd ~ f^-2
        model = np.sum(x * k1(x) * f[sel] ** -2.0) / np.sum(f[sel] ** -2.0)
        assert measured == pytest.approx(model, abs=0.08), centre
        assert abs(np.sum(p_lr[sel].imag)) / np.sum(p_ll[sel]) < 0.08  # a real cross-spectrum
    assert 10 * np.log10(np.sum(p_rr[(f > 1) & (f < 25)]) / np.sum(p_ll[(f > 1) & (f < 25)])) == pytest.approx(
        0.0, abs=0.3)


def test_two_track_coherence_limits():
    t = np.arange(2000) * 0.01
    same = TwoTrackRoad("C", 30.0, 1.6, seed=1, coherence="identical")
    assert np.array_equal(same.displacement(t, 1), same.displacement(t, 0))
    apart = TwoTrackRoad("C", 30.0, 1.6, seed=1, coherence="independent")
    assert abs(np.corrcoef(apart.displacement(t, 0), apart.displacement(t, 1))[0, 1]) < 0.2
    with pytest.raises(ValueError, match="coherence = 'nope'"):
        TwoTrackRoad("C", 30.0, 1.6, coherence="nope")
    with pytest.raises(ValueError, match="track_m = 0"):
        TwoTrackRoad("C", 30.0, 0.0)


@pytest.mark.parametrize("method", ["linear", "logarithmic"])
@pytest.mark.parametrize("f0, f1", [(0.5, 30.0), (20.0, 1.0), (5.0, 5.0)])
def test_sweep_is_scipys_chirp(method, f0, f1):
    """The sweep's phase is written out (the posts never load scipy.signal); scipy's chirp is its check."""
    t = np.arange(0, 12.5, 1e-3)
    plain = np.where(t <= 12.0, np.asarray(chirp(t, f0, 12.0, f1, method=method, phi=-90.0)), 0.0)
    assert np.max(np.abs(sweep_profile(t, 1.0, f0, f1, 12.0, method=method) - plain)) < 1e-11


def test_sweep_without_taper_is_the_plain_chirp():
    t = np.arange(0, 3.0, 1e-3)
    plain = np.where(t <= 2.0, 0.002 * chirp(t, 0.5, 2.0, 30.0, method="logarithmic", phi=-90.0), 0.0)
    assert np.allclose(sweep_profile(t, 0.002, 0.5, 30.0, 2.0), plain, rtol=0, atol=1e-15)
    assert np.array_equal(sweep_profile(t, 0.002, 0.5, 30.0, 2.0, taper_s=0.0), sweep_profile(t, 0.002, 0.5, 30.0, 2.0))


def test_tapered_sweep_starts_and_ends_at_rest():
    dt, duration, taper = 1e-4, 5.0, 0.5
    t = np.arange(-0.1, duration + 0.1, dt)
    y = sweep_profile(t, 0.002, 0.5, 30.0, duration, taper_s=taper)
    plain = sweep_profile(t, 0.002, 0.5, 30.0, duration)
    last = np.searchsorted(t, duration) - 1  # untapered: it stops dead, at full amplitude
    end_velocity = (plain[last] - plain[last - 1]) / dt
    assert math.hypot(plain[last], end_velocity / (2 * np.pi * 30.0)) == pytest.approx(0.002, rel=0.01)
    velocity = np.gradient(y, dt)
    for end in (0.0, duration):
        near = np.abs(t - end) < 2 * dt
        assert np.max(np.abs(y[near])) < 1e-9 and np.max(np.abs(velocity[near])) < 1e-5
    middle = (t > taper) & (t < duration - taper)
    assert np.array_equal(y[middle], plain[middle])
    assert np.all(y[(t < 0) | (t > duration)] == 0.0)


def test_taper_window_is_a_raised_cosine_both_ways():
    t = np.array([-0.1, 0.0, 0.25, 0.5, 1.0, 1.75, 2.0, 2.1])
    expected = [0.0, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0, 0.0]
    assert np.allclose(taper_window(t, 2.0, 0.5), expected, atol=1e-15)
    assert np.array_equal(taper_window(t, 2.0), [0, 1, 1, 1, 1, 1, 1, 0])
    with pytest.raises(ValueError, match="taper_s = 1.5"):
        taper_window(t, 2.0, 1.5)


def test_linear_sweep_has_the_zero_crossings_of_its_mean_frequency():
    fs, f0, f1, dur = 5000.0, 1.0, 21.0, 10.0
    t = np.arange(0, dur, 1 / fs)
    y = sweep_profile(t, 0.002, f0, f1, dur, method="linear")
    crossings = np.count_nonzero(np.diff(np.signbit(y)))
    assert crossings == pytest.approx(2 * (f0 + f1) / 2 * dur, abs=2)
    assert y[0] == pytest.approx(0.0, abs=1e-12) and np.max(np.abs(y)) <= 0.002 + 1e-15


def test_table_profile_interpolates_and_rejects_bad_time():
    t = np.array([0.0, 0.5, 1.0, 2.0])
    assert np.allclose(table_profile(t, [0.0, 1.0], [0.0, 0.01]), [0, 0.005, 0.01, 0.01])
    with pytest.raises(ValueError, match="strictly increasing"):
        table_profile(t, [0.0, 1.0, 0.5], [0, 0, 0])
    with pytest.raises(ValueError, match="NaN"):
        table_profile(t, [0.0, 1.0], [0.0, math.nan])


def test_ideal_post_reproduces_the_command_exactly():
    dt = 1e-3
    post = PostActuator(dt)
    command = RandomRoad("E", 40.0, seed=1).displacement(np.arange(1000) * dt)
    out = np.array([post.step(c)[0] for c in command])
    assert np.array_equal(out, command)


def test_servo_lag_step_response_is_the_exact_first_order_lag():
    dt, tau = 1e-3, 0.02
    post = PostActuator(dt, servo_time_constant_s=tau)
    k = np.arange(1, 101)
    out = np.array([post.step(0.01)[0] for _ in k])
    assert np.allclose(out, 0.01 * (1 - np.exp(-k * dt / tau)), rtol=0, atol=1e-15)


def test_velocity_and_stroke_limits_hold():
    dt = 1e-3
    post = PostActuator(dt, stroke_limit_m=0.02, velocity_limit_mps=0.5)
    steps = [post.step(0.05) for _ in range(100)]
    disp = np.array([s[0] for s in steps])
    vel = np.array([s[1] for s in steps])
    assert np.all(np.abs(vel) <= 0.5 + 1e-12)
    assert disp[9] == pytest.approx(10 * 0.5 * dt)      # a ramp at the velocity limit
    assert disp.max() == pytest.approx(0.02) and disp[-1] == pytest.approx(0.02)
    assert all(s[3] for s in steps)                      # command beyond stroke: saturated


def test_acceleration_limit_bounds_velocity_change():
    dt = 1e-3
    post = PostActuator(dt, acceleration_limit_mps2=50.0)
    acc = np.array([post.step(0.01)[2] for _ in range(200)])
    assert np.max(np.abs(acc)) <= 50.0 + 1e-9


def test_step_profile_starts_at_its_time():
    assert list(step_profile(np.array([-0.1, 0.0, 0.2]), 0.01, 0.0)) == [0.0, 0.01, 0.01]


def test_sequence_continues_each_segment_from_the_last_ones_end():
    from aero_rig_nodes.physics.road import sequence_profile

    step = (1.0, lambda t: step_profile(t, 0.01, 0.0))
    sine = (2.0, lambda t: 0.002 * np.sin(2 * np.pi * 3.0 * t))
    prof = sequence_profile([step, sine])
    t = np.array([0.0, 0.5, 1.0, 1.0 + 1 / 12, 3.0, 10.0])
    expected = [0.01, 0.01, 0.01, 0.012, 0.01 + 0.002 * np.sin(2 * np.pi * 6.0), 0.01 + 0.002 * np.sin(2 * np.pi * 6.0)]
    assert np.allclose(prof(t), expected, atol=1e-15)
    with pytest.raises(ValueError, match="must all be > 0"):
        sequence_profile([(0.0, sine[1])])
