"""Steady aero map: interpolation, clipping, speed/density scaling, linearisation, balance."""

from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics.vehicle import AeroMap, CarParams


def stated_form(rf, rr):
    """The form config/f4_single_seater.yaml's table was built from (its comment), 50 m/s, 1.225."""
    df, dr = np.asarray(rf) - 0.020, np.asarray(rr) - 0.040
    return (980 - 8000 * df + 3000 * dr - 0.5 * 1.5e5 * df**2,
            1470 - 2000 * df - 6000 * dr - 0.5 * 1.0e5 * dr**2)


@pytest.fixture(scope="module")
def amap(race_params: CarParams) -> AeroMap:
    return AeroMap(race_params.aero.map)


def test_cubic_spline_reproduces_the_stated_form_between_grid_points(amap: AeroMap) -> None:
    rng = np.random.default_rng(3)
    rf, rr = rng.uniform(0.005, 0.050, 200), rng.uniform(0.020, 0.080, 200)
    front, rear = amap.downforce_N(rf, rr, 50.0, 1.225)
    ref_f, ref_r = stated_form(rf, rr)
    assert np.max(np.abs(front - ref_f)) < 1e-9 and np.max(np.abs(rear - ref_r)) < 1e-9


def test_linearisation_is_the_derivative(amap: AeroMap) -> None:
    for rf, rr in ((0.020, 0.040), (0.012, 0.071)):
        lin = amap.linearise(rf, rr, 50.0, 1.225)
        h = 1e-6
        num = np.array([[(stated_form(rf + h, rr)[i] - stated_form(rf - h, rr)[i]) / (2 * h),
                         (stated_form(rf, rr + h)[i] - stated_form(rf, rr - h)[i]) / (2 * h)] for i in range(2)])
        assert np.allclose(lin.stiffness_Npm, num, rtol=1e-6)
        f, r = stated_form(rf, rr)
        assert lin.balance_front == pytest.approx(f / (f + r), rel=1e-12)


def test_dynamic_pressure_scaling_and_clipping(amap: AeroMap) -> None:
    base = np.array(amap.downforce_N(0.02, 0.04, 50.0, 1.225)).ravel()
    scaled = np.array(amap.downforce_N(0.02, 0.04, 70.0, 1.1)).ravel()
    assert scaled == pytest.approx(base * (70 / 50) ** 2 * 1.1 / 1.225, rel=1e-12)
    # outside the grid the map holds its edge value (as rig software clips)
    low = np.array(amap.downforce_N(-0.02, 0.0, 50.0, 1.225)).ravel()
    edge = np.array(amap.downforce_N(0.005, 0.020, 50.0, 1.225)).ravel()
    assert low == pytest.approx(edge, rel=1e-14)
    assert amap.linearise(0.08, 0.04, 50.0, 1.225).front_N == pytest.approx(stated_form(0.05, 0.04)[0])


def test_linear_interpolation_of_a_two_point_grid(paper_params: CarParams) -> None:
    flat = AeroMap(paper_params.aero.map)
    lin = flat.linearise(0.05, 0.05, 50.0, 1.204)
    assert lin.front_N == pytest.approx(490.522242) and np.allclose(lin.stiffness_Npm, 0.0, atol=1e-6)
    assert lin.balance_front == pytest.approx(0.5)


@pytest.mark.parametrize("name", ["f4_single_seater", "paper_corners"])
def test_one_point_evaluation_is_the_spline(name: str) -> None:
    """``table_at`` (the spline as its polynomial on the point's knot cell, the loaders' path)
    equals fitpack's evaluation of the same spline, inside, on the knots and clipped outside."""
    amap = AeroMap(CarParams.named(name).aero.map)
    rng = np.random.default_rng(4)
    lo_f, hi_f, lo_r, hi_r = amap.front_grid_m[0], amap.front_grid_m[-1], amap.rear_grid_m[0], amap.rear_grid_m[-1]
    pts = [(f, r) for f in amap.front_grid_m for r in amap.rear_grid_m]
    pts += list(zip(rng.uniform(lo_f - 0.01, hi_f + 0.01, 300), rng.uniform(lo_r - 0.01, hi_r + 0.01, 300)))
    for f, r in pts:
        ref = np.ravel(amap.downforce_N(f, r, amap.params.reference_speed_mps, amap.params.reference_density_kgpm3))
        assert amap.table_at(f, r) == pytest.approx(ref, rel=1e-13)
    speed, rho = 61.0, 1.19
    ref = np.ravel(amap.downforce_N(0.03, 0.05, speed, rho))
    assert amap.downforce_at(0.03, 0.05, speed, rho) == pytest.approx(ref, rel=1e-13)
