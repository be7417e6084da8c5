"""The effect library and its simulator: nominal equals the physics core, streaming equals offline."""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics import DiscreteQuarterCar, OfflineSimulator, ParameterError, RigParams
from aero_rig_nodes.physics.effects import (REGISTRY, EffectSet, EffectSimulator, TruthQuarterCar, load_model,
                                            parameter_declarations, scheme_error, write_params_yaml)
from aero_rig_nodes.physics.road import RandomRoad

RIG = RigParams.paper()
DT = 1e-3
ROAD = RandomRoad("C", 20.0, seed=3).displacement(np.arange(5000) * DT)
NONLINEAR = {"bump_stop": {"gap_m": 0.004, "stiffness_Npm": 20000.0},
             "damper_asymmetry": {"half_difference_Nspm": 300.0},
             "coulomb_friction": {"friction_force_N": 20.0}}


def test_library_has_the_issue_effects_with_units_bounds_and_neutral_defaults() -> None:
    need = {"ground_effect", "tire_damping", "damper_asymmetry", "coulomb_friction", "bump_stop", "aero_lag",
            "spring_error", "damper_error", "sprung_mass_error", "unsprung_mass_error", "tire_stiffness_error"}
    assert need <= set(REGISTRY)
    for effect in REGISTRY.values():
        for p in effect.parameters:
            assert p.lower <= p.default <= p.upper and p.unit
        assert not effect.is_active(effect.defaults())  # neutral defaults: the effect is off
    names = [d.name for d in parameter_declarations()]
    assert "effects.bump_stop.gap_m" in names and len(names) == len(set(names))


def test_no_effects_equals_the_physics_core_offline_simulator() -> None:
    ref = OfflineSimulator(RIG, DT).run(ROAD)
    out = EffectSimulator(RIG, None, DT).run(ROAD)
    np.testing.assert_allclose(out["sprung_disp_m"], ref[:, 0], atol=1e-12)
    np.testing.assert_allclose(out["tire_load_change_N"], ref[:, 8], atol=1e-8)


def test_streaming_truth_car_without_effects_equals_discrete_quarter_car() -> None:
    force = 10.0 * np.sin(np.arange(ROAD.size) * DT * 40.0)
    a, b = DiscreteQuarterCar.from_params(RIG, DT), TruthQuarterCar.from_params(RIG, DT)
    ya = np.array([a.step(r, f) for r, f in zip(ROAD[:1500], force[:1500])])
    yb = np.array([b.step(r, f) for r, f in zip(ROAD[:1500], force[:1500])])
    np.testing.assert_allclose(yb, ya, atol=1e-9)
    assert b.static_tire_load_N == a.static_tire_load_N
    assert b.sprung_velocity_mps == pytest.approx(a.sprung_velocity_mps, abs=1e-12)


@pytest.mark.parametrize("effects", [NONLINEAR, {"ground_effect": {"aero_stiffness_Npm": 500.0},
                                                 "aero_lag": {"time_constant_s": 0.004},
                                                 "tire_damping": {"damping_Nspm": 80.0}}])
def test_streaming_truth_car_equals_offline_external_aero(effects) -> None:
    eff = EffectSet.from_dict(effects)
    force = 10.0 * np.sin(np.arange(ROAD.size) * DT * 40.0)
    off = EffectSimulator(RIG, eff, DT, aero="external").run(ROAD[:2000], force[:2000])
    car = TruthQuarterCar.from_params(RIG, DT, eff)
    rows = np.array([car.step(r, f) for r, f in zip(ROAD[:2000], force[:2000])])
    # step k returns the state at t_k+1: positions and velocities equal the offline row k+1
    np.testing.assert_allclose(rows[:-1, :4], off.outputs[1:, :4], atol=1e-12)


def test_batch_equals_single_runs_and_scheme_error_is_small() -> None:
    eff = EffectSet.from_dict(NONLINEAR)
    single = EffectSimulator(RIG, eff, DT).run(ROAD)
    other = EffectSimulator(RIG, eff.with_effect("bump_stop", {"gap_m": 0.005, "stiffness_Npm": 30000.0}), DT)
    from aero_rig_nodes.physics.effects import run_batch
    both = run_batch([EffectSimulator(RIG, eff, DT), other], ROAD)
    np.testing.assert_allclose(both[0].outputs, single.outputs, atol=1e-15)
    err = scheme_error(RIG, eff, ROAD, DT)
    effect_size = np.max(np.abs(single["sprung_disp_m"] - EffectSimulator(RIG, None, DT).run(ROAD)["sprung_disp_m"]))
    assert err["sprung_disp_m"] < 0.05 * effect_size  # the held force: a few % of the effect at 1 kHz


def test_effect_set_round_trip_and_errors_name_the_key(tmp_path) -> None:
    eff = EffectSet.from_dict(NONLINEAR)
    assert EffectSet.from_dict(eff.to_dict()) == eff
    assert not EffectSet.from_dict({"bump_stop": {"gap_m": 0.01}})  # stiffness 0: off
    with pytest.raises(ParameterError, match=r"effects\.bump_stop\.stiffness_Npm = -1\.0"):
        EffectSet.from_dict({"bump_stop": {"stiffness_Npm": -1.0}})
    with pytest.raises(ParameterError, match=r"effects\.bump_stop\.gap: unknown|effects\.bump_stop\.gap = "):
        EffectSet.from_dict({"bump_stop": {"gap": 0.01}})
    with pytest.raises(ParameterError, match="unknown effect"):
        EffectSet.from_dict({"warp_drive": {}})
    path = tmp_path / "model.yaml"
    write_params_yaml(path, RIG, eff)
    assert RigParams.from_yaml(path) == RIG          # the rig nodes' loader ignores the effects section
    rig, loaded = load_model(path)
    assert rig == RIG and loaded == eff


def test_a_zero_referenced_ride_height_map_moves_the_equilibrium_by_the_force_balance() -> None:
    """ground_effect_zero: the static sag and forces solve ks (y2 - y1) = D0 - k y1 (spring holds the
    body's downforce at its own height), kt (0 - y2) = ks (y2 - y1) (tyre holds the spring), solved
    here as a 2x2 linear system; about the equilibrium the dynamics are ground_effect's."""
    from aero_rig_nodes.physics.aero import steady_downforce_N
    from aero_rig_nodes.physics.effects import MODEL_OUTPUTS, static_outputs

    rig = RigParams.paper()
    qc, k = rig.quarter_car, 400.0
    ks, kt, d0 = qc.suspension_stiffness_Npm, qc.tire_stiffness_Npm, steady_downforce_N(rig.wing)
    # unknowns (y1, y2): -ks y1 + ks y2 = D0 - k y1 ... moved: (k - ks) y1 + ks y2 = D0; ks y1 - (ks + kt) y2 = 0
    y1, y2 = np.linalg.solve([[k - ks, ks], [ks, -(ks + kt)]], [d0, 0.0])
    got = dict(zip(MODEL_OUTPUTS, static_outputs(rig, EffectSet.from_dict({"ground_effect_zero": {
        "aero_stiffness_Npm": k}}))))
    assert got["sprung_disp_m"] == pytest.approx(y1, rel=1e-12)
    assert got["unsprung_disp_m"] == pytest.approx(y2, rel=1e-12)
    assert got["aero_force_N"] == pytest.approx(d0 - k * y1, rel=1e-12)
    assert got["aero_force_N"] - d0 > 60.0  # the paper's car: ~68 N more under its 0.17 m sag
    same = EffectSet.from_dict({"ground_effect": {"aero_stiffness_Npm": k}}).linear_terms().gains
    assert np.array_equal(EffectSet.from_dict({"ground_effect_zero": {"aero_stiffness_Npm": k}}).linear_terms().gains,
                          same)


def test_a_ride_height_map_stiffer_than_the_springs_has_no_equilibrium() -> None:
    from aero_rig_nodes.physics import PhysicsError
    from aero_rig_nodes.physics.effects import static_outputs

    rig = RigParams.paper()
    qc = rig.quarter_car
    series = 1.0 / (1.0 / qc.suspension_stiffness_Npm + 1.0 / qc.tire_stiffness_Npm)
    with pytest.raises(PhysicsError, match="ground_effect_zero.*no static equilibrium"):
        static_outputs(rig, EffectSet.from_dict({"ground_effect_zero": {"aero_stiffness_Npm": 1.01 * series}}))
