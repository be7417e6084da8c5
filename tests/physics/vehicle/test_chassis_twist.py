"""A chassis that twists between its axles (``VehicleConfig.chassis_twist_compliance_radpNm``).

Checked against the test's own written-out F4 (``support.f4_truth``: the body's roll as two
rotations, front and rear halves, joined by a torsion spring; Newton's law per half), a
formulation independent of the project's (mean roll and twist coordinates, point rows):
the same linear car has the same eigenvalues; a very stiff chassis is the rigid car.
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics.errors import ParameterError
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig
from aero_rig_nodes.physics.vehicle.modes import modes
from aero_rig_nodes.physics.vehicle.statespace import plant_lti

from support.f4_truth import F4Equations

PARAMS = CarParams.named("f4_single_seater")
RIGID = VehicleConfig.from_car_params(PARAMS)


def _truth_eigenvalues(torsion_Nmprad: float | None) -> np.ndarray:
    """The test car's rates are linear without a bump stop: their Jacobian is its A matrix."""
    car = F4Equations(PARAMS, 2e-3, torsion_Nmprad=torsion_Nmprad)
    n = 2 * car.nq
    road, zero4, loads = np.zeros(4), np.zeros(4), np.zeros(3)
    a = np.column_stack([car.rates(e, road, zero4, loads) - car.rates(np.zeros(n), road, zero4, loads)
                         for e in np.eye(n)])
    return np.sort_complex(np.linalg.eigvals(a))


def _eigenvalues(config: VehicleConfig) -> np.ndarray:
    return np.sort_complex(np.linalg.eigvals(plant_lti(config, added_mass=False).A))


@pytest.mark.parametrize("stiffness_Nm_per_deg", [3000.0, 30000.0])
def test_the_twisting_car_has_the_independent_cars_eigenvalues(stiffness_Nm_per_deg):
    stiffness = stiffness_Nm_per_deg * 180.0 / np.pi
    ours = _eigenvalues(RIGID.with_(chassis_twist_compliance_radpNm=1.0 / stiffness))
    truth = _truth_eigenvalues(stiffness)
    assert ours.size == truth.size == 16
    assert np.max(np.abs(ours - truth) / np.abs(truth)) < 1e-9
    assert np.max(np.abs(_eigenvalues(RIGID) - _truth_eigenvalues(None)) / np.abs(_truth_eigenvalues(None))) < 1e-9


def test_the_twist_mode_is_labelled_and_a_stiff_chassis_is_the_rigid_car():
    soft = RIGID.with_(chassis_twist_compliance_radpNm=1.0 / (3000.0 * 180.0 / np.pi))
    assert "chassis twist" in [m.label for m in modes(plant_lti(soft, added_mass=False).to_control(), soft)]
    stiff = RIGID.with_(chassis_twist_compliance_radpNm=1e-12)
    slow = lambda ev: np.sort_complex(ev[np.abs(ev) < 2 * np.pi * 200.0])  # noqa: E731  below 200 Hz
    assert np.allclose(slow(_eigenvalues(stiff)), slow(_eigenvalues(RIGID)), rtol=1e-4)


@pytest.mark.parametrize("value", [-1e-6, float("nan"), float("inf")])
def test_a_bad_compliance_is_refused_naming_it(value):
    with pytest.raises(ParameterError, match="chassis_twist_compliance_radpNm"):
        RIGID.with_(chassis_twist_compliance_radpNm=value)
