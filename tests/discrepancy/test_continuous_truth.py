"""The independent continuous-time truth (``continuous_truth.py``) against independent computations.

Every reference here is written in the test: the 2-DOF frequency response by complex algebra,
the paper's H_p(s) with Jones' C(k) (Eq. 21), the static equilibrium as a linear solve, the
locked-suspension and locked-frame 1-DOF limits, an energy balance by quadrature of the
sampled solution, and the noise statistics. Nothing calls the project's simulators.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.optimize import brentq

from aero_rig_nodes.physics import RigParams

from .continuous_truth import (CATALOGUE, EFFECTS, LIBRARY_ANALOGUE, NOISE, ContinuousQuarterCar, SineSignal,
                               continuous_record, expected_verdict, flat_road, library_equivalent, simulate,
                               sine_road)

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

RIG = RigParams.paper()
QC, WING = RIG.quarter_car, RIG.wing
MS, MU, KS, CS, KT = (QC.sprung_mass_kg, QC.unsprung_mass_kg, QC.suspension_stiffness_Npm,
                      QC.suspension_damping_Nspm, QC.tire_stiffness_Npm)
RHO, U, CHORD, SPAN, CL = (WING.air_density_kgpm3, WING.air_speed_mps, WING.chord_m, WING.span_m,
                           WING.lift_coefficient)
M_A = math.pi / 4 * RHO * CHORD**2 * SPAN
C_A = math.pi * RHO * CHORD * U * SPAN
K_R = CHORD / (2 * U)
D0 = 0.5 * RHO * U**2 * CHORD * SPAN * CL


def jones(k):
    """Paper Eq. 21 (Jones' C(k), a1 = 0.045, a2 = 0.30) at x = j k."""
    x = 1j * k
    return (0.5 * x**2 + 0.280425 * x + 0.0135) / (x**2 + 0.345 * x + 0.0135)


def h_p(w):
    """Paper Eq. 24, downforce per metre of upward heave: m_a s^2 + c_a s C(k), s = j w, k = w c / 2U."""
    s = 1j * w
    return M_A * s**2 + C_A * s * jones(w * K_R)


def frf_2dof(w, *, wing: bool, ct: float = 0.0, mount_kb: float | None = None):
    """(Y1/R, Y2/R) of the 2-DOF car by Cramer's rule; with the wing the sprung row gets H_p;
    ``mount_kb``: the damper in series with a top-mount spring, impedance cs s kb / (cs s + kb)."""
    s = 1j * w
    zd = CS * s if mount_kb is None else CS * s * mount_kb / (CS * s + mount_kb)
    a11 = MS * s**2 + zd + KS + (h_p(w) if wing else 0.0)
    a12 = -(zd + KS)
    a22 = MU * s**2 + zd + ct * s + KS + KT
    det = a11 * a22 - a12 * a12
    f2 = KT + ct * s
    return -a12 * f2 / det, a11 * f2 / det


def phasor(t, y, f_hz, *, mean=False):
    """Complex amplitude Y of y = Re(Y e^{j w t}) + y0, least squares (and y0 with ``mean``)."""
    w = 2 * np.pi * f_hz
    basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
    a, b, y0 = np.linalg.lstsq(basis, y, rcond=None)[0]
    return (a - 1j * b, y0) if mean else a - 1j * b


def steady_sine(f_hz, effects=None, *, wing=True, amplitude=0.005, duration=16.0, periods_s=4.0, rate=4000.0):
    car = ContinuousQuarterCar(effects, wing=wing)
    t = np.arange(int(duration * rate) + 1) / rate
    res = simulate(car, sine_road(amplitude, f_hz), t)
    n_per = int(round(periods_s * f_hz)) / f_hz            # an integer number of periods at the end
    keep = t >= t[-1] - n_per
    return car, res, t[keep], keep


@pytest.mark.parametrize("f_hz", [0.7, 2.0, 6.0, 11.0, 25.0])
def test_no_wing_sine_matches_closed_form_2dof_frf(f_hz) -> None:
    car, res, t, keep = steady_sine(f_hz, wing=False)
    r = phasor(t, res.signals["road"][keep], f_hz)
    assert abs(r - (-0.005j)) < 1e-9                        # the road is the sine it should be
    f1, f2 = frf_2dof(2 * np.pi * f_hz, wing=False)
    for got, want in ((phasor(t, res.states[keep, 0], f_hz) / r, f1), (phasor(t, res.states[keep, 1], f_hz) / r, f2)):
        assert abs(abs(got) / abs(want) - 1) < 1e-4, (f_hz, got, want)
        assert abs(np.angle(got / want)) < 1e-4, (f_hz, np.angle(got, deg=True), np.angle(want, deg=True))
    # the tyre-damping path too (ct in the tyre force and the road velocity)
    if f_hz == 6.0:
        car, res, t, keep = steady_sine(f_hz, {"tire_damping": {"damping_Nspm": 150.0}}, wing=False)
        r = phasor(t, res.signals["road"][keep], f_hz)
        f1, f2 = frf_2dof(2 * np.pi * f_hz, wing=False, ct=150.0)
        assert abs(phasor(t, res.states[keep, 1], f_hz) / r / f2 - 1) < 1e-4
        tyre = phasor(t, res.signals["tyre"][keep], f_hz) / r
        assert abs(tyre / ((KT + 150.0 * 2j * np.pi * f_hz) * (1 - f2)) - 1) < 1e-4
    # the damper on a compliant top mount (Maxwell element), and the sensor bracket's mode
    if f_hz == 11.0:
        car, res, t, keep = steady_sine(f_hz, {"damper_top_mount": {"mount_stiffness_Npm": 6e4}}, wing=False)
        r = phasor(t, res.signals["road"][keep], f_hz)
        f1, f2 = frf_2dof(2 * np.pi * f_hz, wing=False, mount_kb=6e4)
        assert abs(phasor(t, res.states[keep, 0], f_hz) / r / f1 - 1) < 1e-4
        assert abs(phasor(t, res.states[keep, 1], f_hz) / r / f2 - 1) < 1e-4
        car, res, t, keep = steady_sine(f_hz, {"sensor_mode": {"frequency_hz": 18.0, "damping_ratio": 0.03}},
                                        wing=False)
        s, wn = 2j * np.pi * f_hz, 2 * np.pi * 18.0
        reading = phasor(t, res.states[keep, 0] + res.signals["sensor_q"][keep], f_hz)
        y1 = phasor(t, res.states[keep, 0], f_hz)
        assert abs(reading / y1 / (1 - s**2 / (s**2 + 2 * 0.03 * wn * s + wn**2)) - 1) < 1e-4


@pytest.mark.parametrize("f_hz", [1.0, 4.0, 10.0, 30.0])
def test_wing_sine_aero_force_matches_paper_h_p(f_hz) -> None:
    car, res, t, keep = steady_sine(f_hz)
    y1 = phasor(t, res.states[keep, 0], f_hz)
    aero = car.d0 + res.signals["circ"] + car.m_a * res.signals["acc1"]   # aero_force_N before noise
    rec_aero, aero_mean = phasor(t, aero[keep], f_hz, mean=True)
    want = h_p(2 * np.pi * f_hz)
    got = rec_aero / y1
    assert abs(got / want - 1) < 1e-3, (f_hz, got, want)
    # the mean aero force is D0; the car's response with the wing is the
    # closed form with H_p in the sprung row
    assert aero_mean == pytest.approx(D0, abs=1e-6)
    r = phasor(t, res.signals["road"][keep], f_hz)
    f1, f2 = frf_2dof(2 * np.pi * f_hz, wing=True)
    assert abs(y1 / r / f1 - 1) < 1e-4
    assert abs(phasor(t, res.states[keep, 1], f_hz) / r / f2 - 1) < 1e-4


def test_wing_constants_and_d0() -> None:
    car = ContinuousQuarterCar()
    assert D0 == pytest.approx(245.261121, abs=1e-6)        # 1/2 1.204 50^2 0.241 1 0.6762
    assert (car.d0, car.m_a, car.c_a, car.kr) == pytest.approx((D0, M_A, C_A, K_R), rel=1e-15)
    k = np.array([0.0, 1e-3, 0.05, 0.3, 5.0])
    assert jones(k)[0] == pytest.approx(1.0) and abs(jones(np.array([1e6]))[0] - 0.5) < 1e-6


@pytest.mark.parametrize("effects", [
    {}, {"spring_error": {"factor": 1.3}, "tire_stiffness_error": {"factor": 0.8}},
    {"lift_coefficient_error": {"factor": 1.15}},
    {"bump_stop": {"gap_m": 0.001, "stiffness_Npm": 5e4}, "cubic_spring": {}, "ground_effect_chassis": {},
     "ground_effect_road": {}, "damper_friction": {}, "frame_friction": {}, "damper_asymmetry": {},
     "sensor_mode": {}, "tire_damping": {}, "sprung_mass_error": {}},
])
def test_static_equilibrium_under_d0_is_exact(effects) -> None:
    f = lambda name: effects[name]["factor"] if name in effects else 1.0  # noqa: E731
    ks, kt, d0 = KS * f("spring_error"), KT * f("tire_stiffness_error"), D0 * f("lift_coefficient_error")
    # ks (y2 - y1) = D0 on the sprung mass; kt (0 - y2) = ks (y2 - y1) on the unsprung
    y1, y2 = np.linalg.solve([[-ks, ks], [ks, -ks - kt]], [d0, 0.0])
    assert y1 == pytest.approx(-d0 * (1 / ks + 1 / kt), rel=1e-14) and y2 == pytest.approx(-d0 / kt, rel=1e-14)
    rec = continuous_record(effects, duration_s=2.0, road=flat_road(), noise={k: 0.0 for k in NOISE})
    car = ContinuousQuarterCar(effects)
    x0 = car.initial_state()
    assert (x0[0], x0[1]) == pytest.approx((y1, y2), rel=1e-15, abs=0.0)
    dx = car.evaluate(0.0, x0, flat_road(), None)[0]
    assert np.max(np.abs(dx)) < 1e-12                       # at rest and in equilibrium (rounding)
    assert rec["sprung_m"][0] == pytest.approx(y1, rel=1e-15) and rec["unsprung_m"][0] == pytest.approx(y2, rel=1e-15)
    assert np.max(np.abs(rec["sprung_m"] - y1)) < 1e-11      # stays there, within the integrator's atol
    assert np.max(np.abs(rec["unsprung_m"] - y2)) < 1e-11
    assert np.max(np.abs(rec["tire_force_N"] - d0)) < 1e-6     # kt x atol, and friction slopes x velocity atol
    assert np.max(np.abs(rec["aero_force_N"] - d0)) < 1e-6
    assert np.all(rec["road_m"] == 0.0)


def test_damper_friction_huge_locks_the_suspension() -> None:
    """Fc = 10 kN never breaks out: the car is one mass M1 + mu on the tyre (and the wing); a
    tyre damper (300 N s/m) damps that mode so that 10 s reach the steady state. The "lock" is
    tanh's slope Fc / v_b = 1e7 N s/m: the suspension creeps at ~ force / 1e7 m/s."""
    f_hz = 3.0
    ct = 300.0
    car, res, t, keep = steady_sine(f_hz, {"damper_friction": {"friction_force_N": 1e4, "breakout_velocity_mps": 1e-3},
                                           "tire_damping": {"damping_Nspm": ct}},
                                    duration=10.0, periods_s=3.0, rate=2000.0)
    c = res.states[:, 1] - res.states[:, 0] - car.c_static
    y1 = phasor(t, res.states[keep, 0], f_hz)
    r = phasor(t, res.signals["road"][keep], f_hz)
    w = 2 * np.pi * f_hz
    locked = (KT + 1j * w * ct) / (-(MS + MU) * w**2 + h_p(w) + KT + 1j * w * ct)
    assert np.max(np.abs(c)) < 1e-3 * np.max(np.abs(res.states[:, 0] - car.y1_static))
    assert abs(y1 / r / locked - 1) < 1e-3
    assert np.max(np.abs(res.signals["susp"] - car.d0 - KS * c)) < 1e4  # friction inside its bound


def test_frame_friction_huge_holds_the_chassis() -> None:
    """Fg = 10 kN on the sprung guide: the chassis stays put, the wheel is a 1-DOF on ks + kt."""
    f_hz = 5.0
    car, res, t, keep = steady_sine(f_hz, {"frame_friction": {"friction_force_N": 1e4, "breakout_velocity_mps": 1e-3}},
                                    wing=False, duration=8.0, periods_s=3.0, rate=2000.0)
    w = 2 * np.pi * f_hz
    r = phasor(t, res.signals["road"][keep], f_hz)
    y2 = phasor(t, res.states[keep, 1], f_hz)
    assert np.max(np.abs(res.states[:, 0])) < 1e-3 * np.max(np.abs(res.states[:, 1]))  # creep ~ force / 1e7
    assert abs(y2 / r / (KT / (-MU * w**2 + 1j * w * CS + KS + KT)) - 1) < 1e-3


def test_energy_balance_with_friction_free_decay() -> None:
    """No wing, flat road, released from an offset: E(0) - E(T) = integral of the dissipation
    (viscous + damper friction + frame friction), by Simpson on the sampled solution."""
    eff = {"damper_friction": {"friction_force_N": 40.0, "breakout_velocity_mps": 1e-3},
           "frame_friction": {"friction_force_N": 15.0, "breakout_velocity_mps": 2e-3}}
    car = ContinuousQuarterCar(eff, wing=False)
    t = np.arange(0, 3.0 + 1e-12, 1 / 50000.0)
    res = simulate(car, flat_road(), t, initial_offset=(0.03, 0.005))
    y1, y2, v1, v2 = res.states[:, :4].T
    energy = 0.5 * MS * v1**2 + 0.5 * MU * v2**2 + 0.5 * KS * (y2 - y1) ** 2 + 0.5 * KT * y2**2
    w = v2 - v1
    power = CS * w**2 + 40.0 * w * np.tanh(w / 1e-3) + 15.0 * v1 * np.tanh(v1 / 2e-3)
    dissipated = simpson(power, x=t)
    friction = simpson(power - CS * w**2, x=t)
    assert np.all(power >= 0.0)
    assert energy[0] - energy[-1] == pytest.approx(dissipated, rel=1e-5)
    assert 0.1 * dissipated < friction < dissipated       # the friction did a good part of it
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])       # never gains energy


def test_effect_signs_in_statics_with_a_constant_actuator_force() -> None:
    """A constant force F between the masses (positive extends): y2 stays (internal force),
    the compression changes by -F/ks; compressing past a bump stop or a cubic spring follows
    ks c + k (c - gap) = -F and ks c + k3 c^3 = -F."""
    t = np.arange(0, 12.0, 1 / 200.0)
    const = lambda f: SineSignal(f, 0.0, ramp_s=2.0, phase_rad=math.pi / 2)  # noqa: E731
    car = ContinuousQuarterCar()
    res = simulate(car, flat_road(), t, force=const(100.0))
    assert res.states[-1, 1] == pytest.approx(car.y2_static, abs=1e-9)
    assert res.states[-1, 0] - car.y1_static == pytest.approx(100.0 / KS, rel=1e-6)
    car = ContinuousQuarterCar({"bump_stop": {"gap_m": 0.01, "stiffness_Npm": 2e4}})
    c = simulate(car, flat_road(), t, force=const(-60.0)).states[-1]
    assert c[1] - c[0] - car.c_static == pytest.approx((60.0 + 2e4 * 0.01) / (KS + 2e4), rel=1e-6)
    car = ContinuousQuarterCar({"cubic_spring": {"k3_Npm3": 2e7}})
    c = simulate(car, flat_road(), t, force=const(-60.0)).states[-1]
    want = brentq(lambda x: KS * x + 2e7 * x**3 - 60.0, 0.0, 0.1)
    assert c[1] - c[0] - car.c_static == pytest.approx(want, rel=1e-6)


def test_ground_effect_signs() -> None:
    """Chassis 5 mm below static under a constant force: k_a more downforce per metre of drop."""
    t = np.arange(0, 12.0, 1 / 200.0)
    force = SineSignal(-40.0, 0.0, ramp_s=2.0, phase_rad=math.pi / 2)
    for name in ("ground_effect_chassis", "ground_effect_road"):   # flat road: the same
        car = ContinuousQuarterCar({name: {"aero_stiffness_Npm": 500.0}})
        res = simulate(car, flat_road(), t, force=force)
        drop = car.y1_static - res.states[-1, 0]
        assert drop > 0 and res.signals["ground"][-1] == pytest.approx(500.0 * drop, rel=1e-9)
    # a road raised by 4 mm: the whole car rises 4 mm under a road-referenced ground effect (the gap
    # to the road is unchanged, no extra force); a chassis-referenced one loses downforce, the car rises more
    raised = SineSignal(0.004, 0.0, ramp_s=2.0, phase_rad=math.pi / 2)
    car = ContinuousQuarterCar({"ground_effect_road": {"aero_stiffness_Npm": 500.0}})
    res = simulate(car, raised, t)
    assert res.states[-1, 0] - car.y1_static == pytest.approx(0.004, rel=1e-7)
    assert abs(res.signals["ground"][-1]) < 1e-6
    car = ContinuousQuarterCar({"ground_effect_chassis": {"aero_stiffness_Npm": 500.0}})
    res = simulate(car, raised, t)
    rise = res.states[-1, 0] - car.y1_static
    assert rise > 0.004 and res.signals["ground"][-1] == pytest.approx(-500.0 * rise, rel=1e-9)


def test_noise_levels_are_as_asked_and_seeded() -> None:
    sigma = {"sprung_m": 2e-5, "unsprung_m": 4e-5, "tire_force_N": 1.5, "aero_force_N": 0.4,
             "sprung_acc_mps2": 0.05}
    kw = dict(duration_s=20.0, with_acc=True, seed=7)
    clean = continuous_record({}, noise={k: 0.0 for k in NOISE}, **kw)
    noisy = continuous_record({}, noise=sigma, **kw)
    again = continuous_record({}, noise=sigma, **kw)
    n = len(clean)
    assert np.array_equal(noisy["road_m"], clean["road_m"])
    draws = []
    for name, s in sigma.items():
        e = noisy[name] - clean[name]
        draws.append(e / s)
        assert np.std(e) == pytest.approx(s, rel=0.02), name           # 2 %: ~4 sigma of the estimate
        assert abs(np.mean(e)) < 4 * s / math.sqrt(n)
        assert abs(np.corrcoef(e[1:], e[:-1])[0, 1]) < 4 / math.sqrt(n)  # white
        assert np.array_equal(noisy[name], again[name])                  # seeded
    cross = np.corrcoef(np.array(draws))
    assert np.max(np.abs(cross - np.eye(len(sigma)))) < 4 / math.sqrt(n)  # independent channels
    other = continuous_record({}, noise=sigma, duration_s=20.0, with_acc=True, seed=8)
    assert not np.allclose(other["sprung_m"], noisy["sprung_m"])


def test_record_shape_rates_and_known_force() -> None:
    quiet = {k: 0.0 for k in NOISE}
    a = continuous_record({}, duration_s=4.0, rate_hz=1000.0, noise=quiet)
    b = continuous_record({}, duration_s=4.0, rate_hz=500.0, noise=quiet)
    assert len(a) == 4000 and len(b) == 2000 and b.rate_hz == pytest.approx(500.0)
    assert set(a.channels) == {"road_m", "sprung_m", "unsprung_m", "tire_force_N", "aero_force_N"}
    # one continuous solution: the 500 Hz samples are the 1 kHz ones at the even instants
    for name in a.channels:
        scale = np.max(np.abs(a[name] - a[name][0])) + 1e-300
        assert np.max(np.abs(a[name][::2] - b[name])) < 1e-6 * scale, name
    assert a.meta["truth"] == {} and a.meta["sim_wall_s"] > 0
    eff = {"actuator_force": {"rms_N": 120.0}}
    f = continuous_record(eff, duration_s=6.0, known_force=True, noise=quiet)
    assert "actuator_force_N" in f.channels and f.meta["truth"] == eff
    assert np.std(f["actuator_force_N"][1000:]) == pytest.approx(120.0, rel=0.05)
    assert "actuator_force_N" not in continuous_record(eff, duration_s=2.0, noise=quiet).channels
    with pytest.raises(ValueError):
        continuous_record({"bump_stop": {"gap": 0.01}}, duration_s=1.0)


def test_catalogue_is_complete_and_consistent() -> None:
    names = set(CATALOGUE)
    assert {"nominal_1khz", "nominal_500hz", "cubic_spring", "lift_coefficient_error", "sensor_mode",
            "ground_effect_road+bump_stop", "damper_friction+ground_effect_chassis", "spring_error+bump_stop"} <= names
    assert set(LIBRARY_ANALOGUE) == set(EFFECTS)
    for name, case in CATALOGUE.items():
        effects, kwargs, expected = case
        assert expected == expected_verdict(effects, kwargs), name
        if isinstance(expected, frozenset):
            assert expected == set(library_equivalent(effects)) - ({"actuator_force"} if kwargs else set()), name
        else:
            assert expected in ("no significant effect", "unexplained"), name
    # a library without an analogue makes the record unexplained
    assert expected_verdict({"cubic_spring": {}}, {}, {"bump_stop"}) == "unexplained"
    assert expected_verdict({"actuator_force": {}}, {"known_force": True}, set()) == "no significant effect"


def test_a_zero_referenced_ride_height_map_starts_at_rest_at_its_own_sag() -> None:
    """ground_effect_zero: at its equilibrium on a flat road every derivative is zero (the spring holds
    D0 - k_a y1), the mean aero force there is D0 - k_a y1_static, more than D0 under the sag."""
    car = ContinuousQuarterCar({"ground_effect_zero": {"aero_stiffness_Npm": 400.0}})
    dx, sig = car.evaluate(0.0, car.initial_state(), flat_road(), None)
    scale = {0: 1e-12, 1: 1e-12, 2: 1e-9, 3: 1e-9}
    for i, tol in scale.items():
        assert abs(dx[i]) < tol, (i, dx[i])
    assert sig["down"] == pytest.approx(car.d0 - 400.0 * car.y1_static, rel=1e-12)
    assert sig["down"] - car.d0 > 60.0
