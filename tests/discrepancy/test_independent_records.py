"""The discrepancy loop on records it never saw: an independent continuous-time simulator.

Records come from ``continuous_truth`` (scipy ``solve_ivp`` on a spline road, its own
equations; nothing of the project's simulators), in the CSV contract, with a real DAQ's
noise (positions 20-50 um, tyre force 3 N, aero force 0.5 N; 5 um at the low end). Checked,
per kind of record:

* nominal (1 kHz, 500 Hz, low noise at 500 Hz, a known actuator force): no significant effect;
* each library effect alone: that effect alone, every fitted force/stiffness/mass the truth
  inside its 99 % interval, and the required accuracy where the rig states one (ride-height aero
  stiffness within 10 % in either reference, dry friction within 15 %);
* two effects: both, nothing else;
* an effect outside the library (a sensor bracket mode): unexplained residual, nothing named;
  beside a library effect, that effect and an unexplained rest.

``tests/discrepancy/scoreboard.py`` runs the whole catalogue (the table in docs/results.md).
"""
from __future__ import annotations

import functools

import pytest

from aero_rig_nodes.analysis.discrepancy import identify
from aero_rig_nodes.analysis.discrepancy.report import to_json_dict
from aero_rig_nodes.physics import RigParams
from aero_rig_nodes.physics.effects import REGISTRY

from .continuous_truth import CATALOGUE, NO_EFFECT, UNEXPLAINED, library_equivalent

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]
RIG = RigParams.paper()
SHORT_S = 10.0  # a single effect shows in 10 s (the refinement fits 8 s of it at most)
PAIR_S = 14.0   # two effects and the out-of-library ones: a little more


@functools.lru_cache(maxsize=None)
def analysed(name: str, duration_s: float | None = None) -> dict:
    case = CATALOGUE[name]
    kwargs = dict(case.kwargs)
    if duration_s is not None:
        kwargs["duration_s"] = duration_s
    from .continuous_truth import continuous_record

    record = continuous_record(case.effects, **kwargs)
    data = to_json_dict(identify(record, RIG))
    data["truth_library"] = library_equivalent(case.effects, RIG)
    return data


@pytest.mark.parametrize("name", ["nominal_1khz", "nominal_500hz", "nominal_low_noise_500hz", "actuator_force_known"])
def test_a_nominal_record_is_no_significant_effect(name):
    data = analysed(name, SHORT_S)
    assert CATALOGUE[name].expected == NO_EFFECT
    assert data["status"] == "no significant effect", data["decisions"]
    assert data["baseline"]["holdout_excess_ratio"] <= 0.05
    assert data["effects"] == []


# One record per library effect (the scoreboard runs the rest of the catalogue: a softer friction,
# the other mass error, 500 Hz and chirp variants); friction at 5 mm/s is in the range-end test.
SINGLES = ["ground_effect_chassis", "ground_effect_road", "ground_effect_zero", "damper_friction_sharp", "frame_friction",
           "frame_stiction",
           "bump_stop", "damper_asymmetry", "spring_error", "damper_error", "unsprung_mass_error",
           "tire_stiffness_error", "tire_damping", "cubic_spring", "lift_coefficient_error"]
# The required accuracy (docs/discrepancy.md), relative, on the parameter that carries the effect.
ACCURACY = {("ground_effect", "aero_stiffness_Npm"): 0.10, ("ground_effect_road", "aero_stiffness_Npm"): 0.10,
            ("ground_effect_zero", "aero_stiffness_Npm"): 0.10,
            # stick-slip: the sliding force to 2 %; the break-away ratio only shows where a stick ends
            # in a break-away, and is weakly identified on a random road (-19 % on the 40 s record)
            ("guide_stiction", "sprung_friction_N"): 0.02, ("guide_stiction", "breakaway_ratio"): 0.25,
            ("coulomb_friction", "friction_force_N"): 0.15, ("guide_friction", "sprung_friction_N"): 0.15}


def _check_effects(data: dict, expected: frozenset) -> None:
    assert data["status"] == "effects found", (data["status"], data["decisions"])
    found = {e["name"]: e for e in data["effects"]}
    assert set(found) == set(expected), sorted(found)
    for name, truth in data["truth_library"].items():
        entry = found[name]
        for param, value in truth.items():
            q = next(q for q in REGISTRY[name].parameters if q.name == param)
            got = entry["parameters"][param]
            tol = ACCURACY.get((name, param))
            if tol is not None:
                assert abs(got / value - 1.0) <= tol, (name, param, got, value)
            if q.linear and value != 0.0:  # forces, stiffnesses, masses: the truth inside the interval
                lo, hi = entry["ci99"][param]
                assert lo <= value <= hi, (name, param, value, (lo, hi))


@pytest.mark.parametrize("name", SINGLES)
def test_each_library_effect_alone_is_found_alone_with_the_truth_in_its_interval(name):
    _check_effects(analysed(name, SHORT_S), CATALOGUE[name].expected)


@pytest.mark.parametrize("name", ["ground_effect_road+bump_stop", "spring_error+bump_stop",
                                  "lift_coefficient_error+ground_effect_chassis"])
def test_two_effects_are_both_found(name):
    _check_effects(analysed(name, PAIR_S), CATALOGUE[name].expected)


@pytest.mark.parametrize("name", ["sensor_mode"])  # a damper on a compliant mount: test_identify, scoreboard
def test_an_effect_outside_the_library_is_unexplained(name):
    data = analysed(name, PAIR_S)
    assert CATALOGUE[name].expected == UNEXPLAINED
    assert data["status"] == "unexplained residual", (data["status"], data["effects"])
    assert data["effects"] == [] and "signature" in data


def test_a_library_effect_beside_one_outside_it_is_named_and_the_rest_left_unexplained():
    """A bump stop and an 18 Hz sensor bracket mode: the bump stop, nothing that soaks up part
    of the mode, and the residual reported as not explained."""
    data = analysed("sensor_mode+bump_stop")
    assert data["status"] == "effects found; unexplained residual remains", (data["status"], data["effects"])
    assert [e["name"] for e in data["effects"]] == ["bump_stop"]
    assert data["signature"]["channel"] == "sprung"


def test_a_lab_rig_record_whose_damping_would_go_below_zero_is_analysed_not_aborted():
    """A lab quarter-car rig's record as it comes (no wing, positions only, a chirp at 500 Hz)
    whose damper does less than the nominal's small 20 N s/m: the damping correction is
    bounded at the physical limit (corrected damping >= 0) and reported, never an abort."""
    import dataclasses

    from .continuous_truth import continuous_record

    qc = dataclasses.replace(RIG.quarter_car, suspension_damping_Nspm=20.0)
    lab = RIG.replace(quarter_car=qc)
    record = continuous_record({"damper_error": {"factor": 0.0}}, duration_s=SHORT_S, rate_hz=500.0, road="chirp",
                               rig=lab, wing=False, noise={"sprung_m": 20e-6, "unsprung_m": 20e-6})
    record = dataclasses.replace(record, channels={k: v for k, v in record.channels.items()
                                                   if k in ("road_m", "sprung_m", "unsprung_m")})
    assert REGISTRY["damper_error"].bounds(lab)["delta_Nspm"][0] == -20.0
    data = to_json_dict(identify(record, lab, aero_loop="none"))  # no exception, whatever it finds
    assert data["status"] in ("effects found", "effects found; unexplained residual remains", "unexplained residual")
    for cand in data["candidates"]:
        delta = cand["effects"].get("damper_error", {}).get("delta_Nspm", 0.0)
        assert 20.0 + delta >= 0.0, cand


@pytest.mark.parametrize("effects, library, param", [
    ({"ground_effect_road": {"aero_stiffness_Npm": 150.0}}, "ground_effect_road", "aero_stiffness_Npm"),
    ({"ground_effect_chassis": {"aero_stiffness_Npm": 150.0}}, "ground_effect", "aero_stiffness_Npm"),
    ({"damper_friction": {"friction_force_N": 20.0, "breakout_velocity_mps": 0.0005}}, "coulomb_friction",
     "friction_force_N"),
    ({"damper_friction": {"friction_force_N": 60.0, "breakout_velocity_mps": 0.005}}, "coulomb_friction",
     "friction_force_N")])
def test_the_ends_of_the_ranges(effects, library, param):
    """Ride-height aero stiffness down to 150 N/m in either reference (within 10 %); dry friction
    of 20 N breaking out at 0.5 mm/s and 60 N at 5 mm/s (within 15 %)."""
    from .continuous_truth import continuous_record

    data = to_json_dict(identify(continuous_record(effects, duration_s=SHORT_S, seed=7), RIG))
    truth = library_equivalent(effects, RIG)[library][param]
    assert data["status"] == "effects found", (data["status"], data["decisions"])
    (entry,) = data["effects"]
    assert entry["name"] == library
    assert abs(entry["parameters"][param] / truth - 1.0) <= (0.10 if "ground" in library else 0.15)
    lo, hi = entry["ci99"][param]
    assert lo <= truth <= hi


def test_a_sensor_zero_that_is_not_the_contracts_gets_an_offset_only_where_marked():
    """The sprung sensor zeroed 2 mm off: read as data, the zero names an effect; with the
    column marked zero-unknown the same record is nominal."""
    import dataclasses

    from .continuous_truth import continuous_record

    record = continuous_record({}, duration_s=SHORT_S, seed=3)
    shifted = dataclasses.replace(record, channels={**record.channels, "sprung_m": record["sprung_m"] + 0.002})
    assert identify(shifted, RIG).status != "no significant effect"
    marked = identify(shifted, RIG, zero_unknown=["sprung_m"])
    assert marked.status == "no significant effect" and marked.problem.zero_unknown == ("sprung_m",)
    assert to_json_dict(marked)["zero_unknown"] == ["sprung_m"]
