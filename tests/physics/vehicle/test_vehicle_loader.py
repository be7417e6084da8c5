"""The loaders: the 3x3 split, the discrete wake filter, the force loop, active CG, rate check."""

from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics import DiscreteAeroFilter, RigParams, SampleRateError
from aero_rig_nodes.physics.errors import ParameterError
from aero_rig_nodes.physics.vehicle import (CarAeroLoads, LoaderModel, LoaderSplit, VehicleConfig, strip_loads_frf)
from aero_rig_nodes.physics.vehicle.wings import WingStrip

RIG = RigParams.paper()


def test_split_matches_force_pitch_and_roll_moment() -> None:
    loaders_x, loaders_y = np.array([1.6, 1.6, -0.9]), np.array([0.3, -0.3, 0.0])
    split = LoaderSplit(loaders_x, loaders_y, 3)
    rng = np.random.default_rng(5)
    px, py, pf = rng.uniform(-2, 2.5, 7), rng.uniform(-0.7, 0.7, 7), rng.uniform(-500, 900, 7)
    forces = split.shares(px, py) @ pf
    # by hand: sum of forces, moment about y (nose down + = x F), about x (left up + = -y F)
    assert forces.sum() == pytest.approx(pf.sum(), rel=1e-12)
    assert (loaders_x * forces).sum() == pytest.approx((px * pf).sum(), rel=1e-10)
    assert (-loaders_y * forces).sum() == pytest.approx((-py * pf).sum(), rel=1e-10)
    with pytest.raises(ParameterError, match="collinear"):
        LoaderSplit(np.array([1.0, 0.0, -1.0]), np.zeros(3), 3)


@pytest.mark.parametrize("method, prewarp", [("tustin", None), ("tustin", 20.0), ("zoh", None)])
def test_wake_filter_equals_the_quarter_car_filter(method: str, prewarp: float | None) -> None:
    """The speed-schedulable closed form equals python-control's sampled c_a C(s) (DiscreteAeroFilter)."""
    dt = 1e-3
    qcfg = VehicleConfig.from_rig_params(RIG)
    ours = CarAeroLoads(qcfg, dt, method, prewarp)
    ref = DiscreteAeroFilter.from_params(RIG.wing, dt, method, prewarp)
    v = 0.05 * np.random.default_rng(1).standard_normal(2000)
    a = np.array([ours.step([0.0], [vk], [0.0], [0.0])["circulatory_N"][0] for vk in v])
    b = np.array([ref.step(vk) for vk in v])
    assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))


def test_speed_rescheduling_equals_a_filter_built_at_that_speed() -> None:
    dt, u = 1e-3, 35.0
    qcfg = VehicleConfig.from_rig_params(RIG)
    ours = CarAeroLoads(qcfg, dt)
    wing = RIG.wing.__class__(**{**RIG.wing.to_dict(), "air_speed_mps": u})
    ref = DiscreteAeroFilter.from_params(wing, dt)
    v = 0.05 * np.random.default_rng(2).standard_normal(500)
    a = np.array([ours.step([0.0], [vk], [0.0], [0.0], speed_mps=u)["circulatory_N"][0] for vk in v])
    assert np.max(np.abs(a - np.array([ref.step(vk) for vk in v]))) <= 1e-12 * np.max(np.abs(a))
    steady = ours.step([0.0], [0.0], [0.0], [0.0], speed_mps=u)["steady_N"][0]
    assert steady == pytest.approx(0.5 * 1.204 * u**2 * 0.241 * 0.6762, rel=1e-12)   # D0 at 35 m/s


def test_harmonic_loads_match_theodorsen_at_the_loaders(race: VehicleConfig) -> None:
    """Prescribed heave + pitch at 8 Hz through the streaming loads (10 kHz): the loaders' total
    circulatory + velocity force equals the wings' Theodorsen loads (Jones C, the configured
    model), split by the lever rule, to the Tustin error."""
    dt, f = 1e-4, 8.0
    loads = CarAeroLoads(race.with_(aero_map=None, trim_downforce_N=np.zeros(2)), dt)
    t = np.arange(int(2.0 / dt)) * dt
    w = 2 * np.pi * f
    z0, th0 = 2e-3, 1e-3
    rows = []
    for tk in t:
        q = np.array([z0 * np.sin(w * tk), th0 * np.sin(w * tk + 0.7), 0.0])
        v = np.array([z0 * w * np.cos(w * tk), th0 * w * np.cos(w * tk + 0.7), 0.0])
        p = loads.step(q, v, -w**2 * q, [0.0, 0.0])
        rows.append(p["circulatory_N"] + p["unsteady_velocity_N"] + p["added_mass_N"])
    y = np.array(rows)[t > 1.0]
    tt = t[t > 1.0]
    basis = np.column_stack([np.sin(w * tt), np.cos(w * tt)])
    fitted = np.linalg.lstsq(basis, y, rcond=None)[0]
    measured = fitted[0] + 1j * fitted[1]            # y = A sin + B cos = Im((A + iB) e^(i w t))
    zc, thc = z0 * 1.0, th0 * np.exp(1j * 0.7)
    expected = np.zeros(3, complex)
    for s in race.strips:
        h = strip_loads_frf(s, race.air_density_kgpm3, race.air_speed_mps, [f], "jones_low_k")[:, 0]
        z_axis = zc - s.x_m * thc                     # heave of the wing's axis
        down, moment = h[0] * z_axis + h[1] * thc, h[2] * z_axis + h[3] * thc
        split = loads.split
        expected += split.shares([s.x_m], [s.y_m])[:, 0] * down + split.matrix[:, 1] * moment
    assert np.allclose(measured, expected, rtol=2e-3, atol=1e-3 * np.abs(expected).max())


def test_force_loop_is_an_exact_first_order_lag_with_a_limit(race: VehicleConfig) -> None:
    dt = 1e-3
    cfg = race.with_(loader_bandwidth_hz=10.0, loader_force_limit_N=2000.0)
    rear = LoaderModel(2, cfg, dt)
    trim = rear.trim_N
    zero = np.zeros(3)
    out = [rear.step(zero, zero, zero, [0.0, 0.0], longitudinal_acc_mps2=-3.0) for _ in range(200)]
    demand = out[0].demand_N
    k = np.arange(1, 201)
    lag = trim + (demand - trim) * (1 - np.exp(-2 * np.pi * 10.0 * dt * k))
    assert np.allclose([o.delivered_N for o in out], lag, rtol=1e-12)
    assert out[-1].force_error_N == pytest.approx(demand - out[-1].delivered_N)
    assert out[-1].applied_change_N == pytest.approx(out[-1].delivered_N - trim)
    # a demand beyond the rating is delivered at the rating, the error says by how much
    big = LoaderModel(2, cfg.with_(loader_bandwidth_hz=0.0, loader_force_limit_N=1000.0), dt)
    load = big.step(zero, zero, zero, [0.0, 0.0], longitudinal_acc_mps2=20.0)   # squat loads the rear
    assert load.delivered_N == 1000.0 and load.force_error_N == pytest.approx(load.demand_N - 1000.0)


def test_active_cg_reproduces_the_inertial_load_transfer(race: VehicleConfig) -> None:
    """Braking at 1 g and turning left at 0.5 g: the loaders add no net force, a nose-down
    moment m_s h |ax| and a left-up roll moment m_s h ay, h the sprung CG height."""
    dt, ax, ay = 1e-3, -9.80665, 0.5 * 9.80665
    models = [LoaderModel(j, race, dt) for j in range(3)]
    zero = np.zeros(3)
    parts = np.array([m.step(zero, zero, zero, [0.0, 0.0], None, ax, ay).inertial_N for m in models])
    m_h = 510.0 * 0.30
    assert parts.sum() == pytest.approx(0.0, abs=1e-9)
    assert (race.loader_x_m * parts).sum() == pytest.approx(-m_h * ax, rel=1e-12)   # nose down (+)
    assert (-race.loader_y_m * parts).sum() == pytest.approx(m_h * ay, rel=1e-12)   # left side up (+)


def test_rate_check_and_bad_ids(race: VehicleConfig) -> None:
    with pytest.raises(SampleRateError, match="aero filter rate 50 Hz"):
        LoaderModel(0, race, 1 / 50, accuracy=(0.1, 1.0, 20.0))
    LoaderModel(0, race, 1e-3, accuracy=(0.1, 1.0, 30.0))
    with pytest.raises(ParameterError, match="loader = 3"):
        LoaderModel(3, race, 1e-3)


def test_heave_only_wing_at_a_loader_goes_to_that_loader(paper: VehicleConfig) -> None:
    loads = CarAeroLoads(paper, 1e-3)
    assert np.allclose(loads.share_qc, np.eye(3), atol=1e-12)       # FL half, FR half, rear wing
    assert np.allclose(loads.trim_N, [245.261121, 245.261121, 490.522242], rtol=1e-9)
    assert isinstance(paper.strips[0], WingStrip)


def test_one_loader_fast_path_is_the_whole_car_step_folded():
    """LoaderModel.step (one loader's rows, the node's per-tick path) against CarAeroLoads.step
    (every loader, term by term) on random body states, speeds and accelerations."""
    from aero_rig_nodes.physics.vehicle import CarParams, LoaderModel, VehicleConfig

    cfg = VehicleConfig.from_car_params(CarParams.named("f4_single_seater"))
    rng = np.random.default_rng(7)
    whole, alone = CarAeroLoads(cfg, 1e-3), [LoaderModel(j, cfg, 1e-3) for j in range(3)]
    parts = ("steady_N", "circulatory_N", "unsteady_velocity_N", "added_mass_N", "inertial_N", "demand_N")
    for k in range(500):
        q, v, a = rng.normal(0, 0.01, 3), rng.normal(0, 0.1, 3), rng.normal(0, 1.0, 3)
        rh, speed, (ax, ay) = rng.normal(0, 0.005, 2), 50.0 + 5.0 * np.sin(k / 50), rng.normal(0, 5, 2)
        ref = whole.step(q, v, a, rh, speed, ax, ay)
        for j, model in enumerate(alone):
            got = model.step(q, v, a, rh, speed, ax, ay)
            for name in parts:
                assert getattr(got, name) == pytest.approx(ref[name][j], rel=1e-12, abs=1e-9), (k, j, name)


@pytest.mark.parametrize("model", ["none", "steady"])
def test_wingless_aero_models_load_the_steady_map_only(race: VehicleConfig, model: str) -> None:
    """A run without wings (aero_model steady or none) still has three loaders: each applies its
    lever-rule share of the steady map at the current ride heights (none: nothing at all), so the
    three add up to the map's axle downforce evaluated directly, and no wing term appears."""
    config = race.with_aero(model)
    assert config.strips == ()
    change = np.array([-0.004, 0.003])                     # front lower, rear higher [m]
    rh = race.trim_ride_height_m + change
    if model == "steady":
        axle = np.array(race.aero_map.downforce_at(rh[0], rh[1], race.air_speed_mps, race.air_density_kgpm3))
    else:
        axle = np.zeros(2)
    q, v, acc = np.array([0.002, 0.01, -0.004]), np.array([0.1, 0.3, 0.2]), np.array([3.0, -5.0, 2.0])
    parts = [LoaderModel(j, config, 1e-3).loads.step_one(j, q, v, acc, change) for j in range(3)]
    steady, circ, unsteady, added, _inertial, demand = (np.array(p) for p in zip(*parts))
    assert steady.sum() == pytest.approx(axle.sum(), rel=1e-12, abs=1e-9)
    assert np.all(circ == 0.0) and np.all(unsteady == 0.0) and np.all(added == 0.0)
    assert demand == pytest.approx(steady, abs=1e-9)
    # and the same pitch moment as the axle loads (the lever rule, written out)
    assert (race.loader_x_m * steady).sum() == pytest.approx((race.axle_x_m * axle).sum(), rel=1e-10, abs=1e-9)


@pytest.mark.parametrize("name", ["f4_single_seater", "paper_corners"])
def test_a_car_at_rest_at_the_trim_speed_feels_exactly_its_trim_load(name: str) -> None:
    """No rounding residue at rest: each loader's demand is its trim load exactly, so the plant
    (whose inputs are changes from trim) stays exactly at rest, with or without the map."""
    from aero_rig_nodes.physics.vehicle import CarParams

    cfg = VehicleConfig.from_car_params(CarParams.named(name), name)
    for config in (cfg, cfg.with_(aero_map=None)):
        for j in range(3):
            model = LoaderModel(j, config, 1e-3)
            for _ in range(3):
                load = model.step(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(2))
                assert load.applied_change_N == 0.0 and load.demand_N == model.trim_N
        whole = CarAeroLoads(config, 1e-3).step(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(2))
        assert np.array_equal(whole["demand_N"], CarAeroLoads(config, 1e-3).trim_N)
