"""The whole car's first pass on 7-post records it never saw: the effect, and the corner it sits at.

Records from the F4 written out for the tests (``tests/support/f4_truth.py``: its own
equations and integrator, none of the project's car classes), 4 s at 500 Hz, a random road
on the four posts and swinging loaders, at DAQ noise. Checked: a nominal record is no
significant effect (no candidate passes the screen's threshold); a spring 4 kN/m stiffer at
the front right is a spring error at the front right, fitted within 2 %, the residual left
at the noise; a bump stop at the rear left (3 mm gap, 100 kN/m) is a bump stop at the rear
left, its gap within 5 % and its rate within 10 %, not the progressive spring that also
screens well there; a damper potentiometer reading 5 % high and a ride-height laser 0.3 mm
off are sensor faults on those channels, no physics named; a chassis that twists between
its axles is the chassis's torsion, its compliance found.
"""
from __future__ import annotations

import functools

import numpy as np

import pytest

from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect
from aero_rig_nodes.analysis.discrepancy.car_report import interval
from aero_rig_nodes.analysis.measured_car import validate_car
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

from support.f4_truth import f4_record

# One worker for the module: its findings are cached (``finding``) and shared between tests.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(300), pytest.mark.xdist_group("car_loop")]
PARAMS = CarParams.named("f4_single_seater")
CONFIG = VehicleConfig.from_car_params(PARAMS).with_(nonlinear=())   # the linear car, as the written-out truth
SECONDS = 4.0   # 2,000 samples at 500 Hz: the verdicts below are the same as on 6 s (run here)


@functools.lru_cache(maxsize=None)
def finding(sensor: tuple[str, str, float] | None = None, **truth):
    """The first pass on an F4 record; ``sensor``: (channel, "gain" | "offset", value) misread."""
    t, channels = f4_record(PARAMS, seconds=SECONDS, **truth)
    if sensor is not None:
        name, kind, value = sensor
        channels[name] = channels[name] * (1.0 + value) if kind == "gain" else channels[name] + value
    return find_car_effect(validate_car(t, channels, f"f4 truth {truth} {sensor}"), CONFIG)


def within(found, param: str, truth: float) -> bool:
    """The truth inside the found parameter's reported 99 % interval."""
    lo, hi = interval(found.params[param], found.stderr[param])
    return lo <= truth <= hi


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_a_nominal_record_is_no_significant_effect(seed):
    """Nothing found: no candidate significant (seed 7), or only terms below the practical
    resolution (seeds 8, 9: a bump stop whose whole effect is under a tenth of every channel's
    noise; the load cells' noise, driving the model, colours the residual the screen sees)."""
    f = finding(seed=seed)
    assert f.status in ("no significant effect", "negligible effect"), (f.status, [e.label for e in f.effects])
    assert f.best is None and not f.effects
    if seed == 7:
        assert f.status == "no significant effect" and not any(c.significant for c in f.screened)


def test_a_stiffer_spring_at_one_corner_is_found_at_that_corner():
    f = finding(wheel_rate_change=(1, 4000.0))                # FR
    assert f.status == "effect found" and f.best.label == "spring_error[FR]", f.best
    assert f.best.params["delta_Npm"] == pytest.approx(4000.0, rel=0.02)
    assert within(f.best, "delta_Npm", 4000.0)
    assert not f.indistinguishable
    nominal = finding().j0_hold                               # the noise's own held-out sum of squares
    assert f.best.j_hold < 1.05 * nominal, (f.best.j_hold, nominal)


def test_a_bump_stop_at_one_corner_is_a_bump_stop_at_that_corner():
    f = finding(bump=(2, 0.003, 100000.0))                    # RL
    assert f.status == "effect found" and f.best.label == "bump_stop[RL]", (f.best, f.indistinguishable)
    assert f.best.params["gap_m"] == pytest.approx(0.003, rel=0.05)
    assert f.best.params["stiffness_Npm"] == pytest.approx(100000.0, rel=0.10)
    assert within(f.best, "gap_m", 0.003) and within(f.best, "stiffness_Npm", 100000.0)
    assert not f.indistinguishable
    assert f.best.j_hold < 0.05 * f.j0_hold                   # the residual the stop made, 95 % gone
    assert {c.where for c in f.screened[:3]} == {"RL"}       # the screen already points at the corner


@pytest.mark.parametrize("sensor, fault, param", [
    (("damper_fr_m", "gain", 0.05), "sensor_gain", "gain_error"),
    (("front_ride_height_m", "offset", 3e-4), "sensor_offset", "offset"),
])
def test_a_misreading_sensor_is_a_sensor_fault_on_its_channel_not_physics(sensor, fault, param):
    f = finding(sensor)
    assert f.status == "sensor fault" and f.best.label == f"{fault}[{sensor[0]}]", (f.best, f.screened[:3])
    assert f.best.params[param] == pytest.approx(sensor[2], rel=0.05)
    assert within(f.best, param, sensor[2])
    assert not f.indistinguishable


@pytest.mark.parametrize("truth, label, param, value", [
    ({"bar_rate_change": (1, 6000.0)}, "anti_roll_bar_error[rear]", "delta_Npm", 6000.0),
    ({"mass_change_kg": 25.0}, "body_mass_error[body]", "delta_kg", 25.0),
    ({"cg_shift_m": 0.02}, "cg_position_error[body]", "delta_m", 0.02),
])
def test_a_term_of_the_whole_car_is_found_where_it_acts(truth, label, param, value):
    """A stiffer rear anti-roll bar is the rear axle's bar (not a spring at one corner); 25 kg
    of ballast at the CG is the body's mass (not a corner's); a CG 20 mm further forward than
    the car file says is the CG's position."""
    f = finding(**truth)
    assert f.status == "effect found" and f.best.label == label, (f.best, f.screened[:3])
    assert f.best.params[param] == pytest.approx(value, rel=0.03)
    assert within(f.best, param, value)
    assert not f.indistinguishable


@pytest.mark.parametrize("truth, label, param, value", [
    ({"damper_rate_change": (2, 600.0)}, "damper_error[RL]", "delta_Nspm", 600.0),
    ({"tire_rate_change": (0, 30000.0)}, "tire_stiffness_error[FL]", "delta_Npm", 30000.0),
    ({"unsprung_mass_change": (1, 3.0)}, "unsprung_mass_error[FR]", "delta_kg", 3.0),
])
def test_a_damper_tyre_or_wheel_mass_change_is_found_at_its_corner(truth, label, param, value):
    f = finding(**truth)
    assert f.status == "effect found" and f.best.label == label, (f.best, f.screened[:3])
    assert f.best.params[param] == pytest.approx(value, rel=0.02)
    assert within(f.best, param, value)
    assert not f.indistinguishable


def test_the_same_packers_at_both_rear_corners_are_one_bump_stop_at_the_rear_axle():
    """Both rear packers at 3 mm and 100 kN/m (a setup set per axle): one ``bump_stop[rear]``,
    not two stops nor one corner's; and one corner's packer stays at its corner (the test above)."""
    f = finding(bump=((2, 3), 0.003, 100000.0))               # RL and RR
    assert f.status == "effect found" and [e.label for e in f.effects] == ["bump_stop[rear]"], (
        f.status, [e.label for e in f.effects])
    assert f.best.params["gap_m"] == pytest.approx(0.003, rel=0.05)
    assert f.best.params["stiffness_Npm"] == pytest.approx(100000.0, rel=0.10)
    assert within(f.best, "gap_m", 0.003) and within(f.best, "stiffness_Npm", 100000.0)
    assert not f.indistinguishable
    assert "bump_stop[rear]" not in [e.label for e in finding(bump=(2, 0.003, 100000.0)).effects]


def test_lash_in_the_rear_bar_is_the_bars_lash_at_the_rear_axle():
    """The rear bar's links with 1 mm of free play (no bar force while the rear wheel-travel
    difference is within +-1 mm): ``anti_roll_bar_lash[rear]``, the lash within 5 %, the rate it
    loses the bar's own within 5 %, nothing else (not a softer bar, which explains part of it)."""
    bar = next(k for left, right, k in CONFIG.anti_roll_bars if (left, right) == (2, 3))
    f = finding(bar_lash=(1, 0.001))
    assert f.status == "effect found" and [e.label for e in f.effects] == ["anti_roll_bar_lash[rear]"], (
        f.status, [e.label for e in f.effects])
    assert f.best.params["lash_m"] == pytest.approx(0.001, rel=0.05)
    assert f.best.params["bar_rate_Npm"] == pytest.approx(bar, rel=0.05)
    assert within(f.best, "lash_m", 0.001) and within(f.best, "bar_rate_Npm", bar)
    assert not f.indistinguishable


def test_a_digressive_damper_is_a_damper_knee_at_its_corner():
    """The RL damper 1.5 kN s/m softer above 0.05 m/s at the wheel (the car file's is linear):
    its knee and slope, within 1 %, not a damper error (a straight slope change)."""
    f = finding(damper_knee=(2, 0.05, 1500.0))
    assert f.status == "effect found" and f.best.label == "damper_knee[RL]", (f.best, f.screened[:3])
    assert f.best.params["knee_mps"] == pytest.approx(0.05, rel=0.01)
    assert f.best.params["slope_reduction_Nspm"] == pytest.approx(1500.0, rel=0.01)
    assert within(f.best, "knee_mps", 0.05) and within(f.best, "slope_reduction_Nspm", 1500.0)


def test_a_term_below_the_practical_resolution_is_negligible_not_found():
    """A spring 10 N/m stiffer at FR (0.02 % of its wheel rate) is held by the record (its
    fit passes the significance test) but is reported as negligible: nothing is found, and
    nothing goes into a corrected model."""
    f = finding(wheel_rate_change=(1, 10.0))
    assert f.status == "negligible effect" and not f.effects, (f.status, [e.label for e in f.effects])
    assert [e.label for e in f.negligible] == ["spring_error[FR]"]
    assert abs(f.negligible[0].params["delta_Npm"]) < 1e-3 * CONFIG.wheel_rate_Npm[1]


def test_two_effects_at_two_corners_are_both_found_where_they_sit():
    f = finding(bump=(2, 0.003, 100000.0), wheel_rate_change=(1, 4000.0))   # RL stop, FR spring
    assert f.status == "effects found", [e.label for e in f.effects]
    assert sorted(e.label for e in f.effects) == ["bump_stop[RL]", "spring_error[FR]"]
    spring = next(e for e in f.effects if e.effect == "spring_error")
    assert spring.params["delta_Npm"] == pytest.approx(4000.0, rel=0.03)


def test_one_effect_is_one_effect_not_it_and_its_remnant():
    for truth in ({"wheel_rate_change": (1, 4000.0)}, {"bump": (2, 0.003, 100000.0)}, {"mass_change_kg": 25.0}):
        f = finding(**truth)
        assert len(f.effects) == 1, (truth, [e.label for e in f.effects])


def test_an_effect_outside_the_library_is_an_unexplained_residual_with_its_signature():
    """A body accelerometer on a bracket with an 18 Hz mount mode (damping ratio 0.05): no
    effect of the library is that, so none is named; the signature points at the channel and
    the frequency."""
    from scipy import signal

    t, channels = f4_record(PARAMS, seconds=SECONDS)
    wn, zeta = 2 * np.pi * 18.0, 0.05
    bracket = signal.cont2discrete(([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2]), t[1] - t[0], method="bilinear")
    b, a = np.ravel(bracket[0]), np.ravel(bracket[1])
    channels["body_acc_fl_mps2"] = signal.lfilter(b, a, channels["body_acc_fl_mps2"])
    f = find_car_effect(validate_car(t, channels, "bracket"), CONFIG)
    assert f.status == "unexplained residual" and not f.effects, (f.status, [e.label for e in f.effects])
    assert f.signature["channels"][0]["channel"] == "body_acc_fl_mps2"
    assert f.signature["peak_hz"] == pytest.approx(18.0, abs=2.0)


@pytest.mark.parametrize("stiffness_Nm_per_deg", [3000.0, 30000.0])
def test_a_chassis_that_twists_between_its_axles_is_the_chassis_torsion_it_has(stiffness_Nm_per_deg):
    """The written-out F4 with a torsionally compliant chassis (front and rear halves rolling
    apart against a torsion spring, in the test's own equations): the chassis's torsion is
    named, on the chassis, its compliance within 1 % and inside its interval, and nothing else
    (not a softer anti-roll bar, which explains part of it).

    What it leaves above the nominal record's held-out sum (7 % at 30, 11 % at 3 kN m/deg) is the
    loaders' load-cell noise, driving the model, passing through the twist mode (27 / 53 Hz here,
    seen by the body accelerometers) that the rigid car does not have: with the load cells quiet
    the same records leave the noise alone (within 1 %) and the compliance within 0.1 %."""
    stiffness = stiffness_Nm_per_deg * 180.0 / np.pi
    truth = 1.0 / stiffness                                    # rad per N m
    f = finding(torsion_Nmprad=stiffness)
    assert f.status == "effect found" and [e.label for e in f.effects] == ["chassis_torsion[chassis]"], (
        f.status, [e.label for e in f.effects])
    assert f.best.params["compliance_radpNm"] == pytest.approx(truth, rel=0.01)
    assert within(f.best, "compliance_radpNm", truth)
    assert not f.indistinguishable
    assert f.best.j_hold < 1.15 * finding().j0_hold
    quiet = finding(torsion_Nmprad=stiffness, load_cell_noise_N=1e-3)
    assert quiet.best.label == "chassis_torsion[chassis]"
    assert quiet.best.params["compliance_radpNm"] == pytest.approx(truth, rel=1e-3)
    assert quiet.best.j_hold < 1.01 * finding(load_cell_noise_N=1e-3).j0_hold


# ---- the car with its own nonlinear parts (the car file as it is) ----------------------------
CONFIG_AS_FILED = VehicleConfig.from_car_params(PARAMS)     # damper curves, bump stops, tyre lift-off


@functools.lru_cache(maxsize=None)
def finding_as_filed(**truth):
    """The first pass on a record of the F4 with its own nonlinear parts, against the car file as it is."""
    t, channels = f4_record(PARAMS, seconds=SECONDS, own_nonlinear=True, **truth)
    return find_car_effect(validate_car(t, channels, f"f4 truth as filed {truth}"), CONFIG_AS_FILED)


@pytest.mark.parametrize("seed", [7, 9])
def test_a_nominal_record_of_the_car_on_its_packers_is_nothing_found(seed):
    """These records ride on the front packers (the loaders push 650 N over the trim downforce),
    where 3 N of load-cell noise, driving the model, moves the stops' contacts: the floor, the
    noise's rectified part and the spread of its response are simulated (``car_noise``), and
    nothing is found (a pitch-inertia error of about 0.2 kg m^2 held, 0.03 % of it: negligible; seed 8,
    "no significant effect", is the scoreboard's ``nominal_8``)."""
    f = finding_as_filed(seed=seed)
    assert f.status in ("no significant effect", "negligible effect"), (f.status, [e.label for e in f.effects])
    assert f.best is None and not f.effects


def test_a_damper_change_on_the_car_with_its_own_curves_is_found_at_its_corner():
    """600 N s/m more on every slope of the RL damper's curve (at the wheel): a damper error at
    RL, within 3 %, the truth inside its interval."""
    f = finding_as_filed(damper_rate_change=(2, 600.0))
    assert f.status == "effect found" and f.best.label == "damper_error[RL]", (f.status, f.screened[:3])
    assert f.best.params["delta_Nspm"] == pytest.approx(600.0, rel=0.03)
    assert within(f.best, "delta_Nspm", 600.0)
