"""Modes: closed forms for the decoupled car, labels for the race car, the change with aero."""

from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics.vehicle import VehicleConfig, car_ss, frf, modes
from aero_rig_nodes.physics.vehicle.corner_forces import DamperCurves
from aero_rig_nodes.physics.vehicle.mechanics import mass_matrix, stiffness_matrix

MS, MU, KS, KT = 40.0, 8.0, 2000.0, 15000.0          # paper sec. 5.2, per corner


def two_dof_frequencies_hz() -> tuple[float, float]:
    """Undamped quarter car: roots of ms mu w^4 - (ms (ks + kt) + mu ks) w^2 + ks kt = 0."""
    b = MS * (KS + KT) + MU * KS
    disc = np.sqrt(b**2 - 4 * MS * MU * KS * KT)
    w2 = np.array([(b - disc), (b + disc)]) / (2 * MS * MU)
    return tuple(np.sqrt(w2) / (2 * np.pi))


def test_decoupled_car_frequencies_are_the_quarter_cars(paper: VehicleConfig) -> None:
    """No damping, no wings: heave, pitch and roll each at the quarter car's two frequencies
    (Iyy = m a b, Ixx = m (t/2)^2); the rigid body cannot warp, so the wheels' warp mode sees
    spring and tyre in parallel: sqrt((ks + kt) / mu)."""
    cfg = paper.with_(strips=(), dampers=DamperCurves.linear(np.zeros(4)))
    w2 = np.linalg.eigvals(np.linalg.solve(mass_matrix(cfg), stiffness_matrix(cfg)))
    f = np.sort(np.sqrt(w2.real) / (2 * np.pi))
    body, hop = two_dof_frequencies_hz()
    warp = np.sqrt((KS + KT) / MU) / (2 * np.pi)
    assert f == pytest.approx(np.sort([body] * 3 + [hop] * 3 + [warp]), rel=1e-10)
    # the textbook approximations: body on the series spring, wheel on both springs
    ride = np.sqrt(KS * KT / (KS + KT) / MS) / (2 * np.pi)
    assert body == pytest.approx(ride, rel=0.03) and hop == pytest.approx(np.sqrt((KS + KT) / MU) / (2 * np.pi),
                                                                          rel=0.03)
    # and what modes() reports without damping is the same set
    found = sorted(m.freq_hz for m in modes(car_ss(cfg, "none"), cfg))
    assert found == pytest.approx(np.sort([body] * 3 + [hop] * 3 + [warp]), rel=1e-9)


def test_damped_decoupled_body_mode_is_the_quarter_cars(paper: VehicleConfig) -> None:
    """With the paper's damper and wings: heave and pitch body modes equal the quarter car's
    continuous body mode (2.8784 Hz, zeta 0.2762 in docs/physics.md)."""
    found = [m for m in modes(car_ss(paper, "transient"), paper) if m.oscillatory]
    heave_pitch = [m for m in found if m.label in ("heave", "pitch")]
    assert len(heave_pitch) == 2
    for m in heave_pitch:
        assert m.freq_hz == pytest.approx(2.8784, abs=1e-4) and m.damping_ratio == pytest.approx(0.2762, abs=1e-4)


def test_repeated_modes_are_labelled_by_their_pure_shapes(paper: VehicleConfig) -> None:
    """Heave and pitch share one eigenvalue here, so LAPACK may return any mix of the two:
    modes() must still report one pure heave and one pure pitch mode, whatever the mix.
    The state is relabelled through a random orthogonal change of the pair's basis."""
    sys = car_ss(paper, "transient")
    body = [m for m in modes(sys, paper) if m.oscillatory and m.label in ("heave", "pitch")]
    assert sorted(m.label for m in body) == ["heave", "pitch"]
    dof = {"heave": "heave_m", "pitch": "pitch_rad"}
    for m in body:
        other = dof["pitch" if m.label == "heave" else "heave"]
        assert abs(m.participation[other]) < 1e-6, m.participation  # pure: the other body DOF has nothing
    # A mixed basis of the same eigenspace, as another machine's LAPACK could return it:
    import importlib
    modes_module = importlib.import_module("aero_rig_nodes.physics.vehicle.modes")  # (the package exports modes())
    lam, vec = np.linalg.eig(np.asarray(sys.A, float))
    pair = np.flatnonzero(np.abs(lam - body[0].eigenvalue) < 1e-6 * abs(lam[0]) + 1e-9)
    assert pair.size == 2
    mixed = vec.copy()
    c, s_ = np.cos(0.7), np.sin(0.7)
    mixed[:, pair] = vec[:, pair] @ np.array([[c, -s_], [s_, c]])
    m = mass_matrix(paper, added_mass=True)
    untangled = modes_module._untangle_repeated(lam, mixed, paper.n_dof, m)
    n = paper.n_dof
    labels = sorted(modes_module._label(paper, untangled[:n, i], modes_module._shares(paper, untangled[:n, i], m))
                    for i in pair)
    mixed_heave = [modes_module._shares(paper, mixed[:n, i], m)[0] for i in pair]
    assert labels == ["heave", "pitch"]
    assert all(0.1 < share < 0.9 for share in mixed_heave)  # the mix itself is not pure


def test_race_car_labels_and_aero_shift(race: VehicleConfig) -> None:
    without = {m.label: m for m in modes(car_ss(race, "none"), race) if m.oscillatory}
    with_aero = {m.label: m for m in modes(car_ss(race, "transient"), race) if m.oscillatory}
    for label in ("heave", "pitch", "roll", "wheel hop FL+FR in phase", "wheel hop FL+FR anti-phase",
                  "wheel hop RL+RR in phase"):
        assert label in without and label in with_aero, label
    # heave below pitch below roll for this car
    assert without["heave"].freq_hz < without["pitch"].freq_hz < without["roll"].freq_hz
    # ground effect (dF/drh < 0) and the wings' incidence stiffness soften heave and pitch; the
    # aero damping (sky-hook on the absolute heave rate) raises their damping
    for label in ("heave", "pitch"):
        assert with_aero[label].freq_hz < without[label].freq_hz
        assert with_aero[label].damping_ratio > without[label].damping_ratio
    assert with_aero["heave"].participation["heave_m"] > 0.8


def test_the_three_frequencies_of_a_mode_say_what_they_are(race: VehicleConfig, paper: VehicleConfig) -> None:
    """|lambda| / 2 pi, Im(lambda) / 2 pi and the undamped frequency of the same shape: the
    eigenvalue from the damped quarter car's characteristic polynomial (det(M s^2 + C s + K),
    written out here), the undamped one from M^-1 K of the mechanics."""
    cfg = paper.with_(strips=())
    c = float(cfg.dampers.linear_Nspm[0])
    body = next(m for m in modes(car_ss(cfg, "none"), cfg) if m.label == "heave")
    poly = np.polysub(np.polymul([MS, c, KS], [MU, c, KS + KT]), np.polymul([c, KS], [c, KS]))
    lam = min((r for r in np.roots(poly) if r.imag > 0), key=abs)
    assert body.freq_hz == pytest.approx(abs(lam) / (2 * np.pi), rel=1e-9)
    assert body.damped_freq_hz == pytest.approx(lam.imag / (2 * np.pi), rel=1e-9)
    assert body.damped_freq_hz == pytest.approx(body.freq_hz * np.sqrt(1 - body.damping_ratio ** 2), rel=1e-12)
    without = [m for m in modes(car_ss(race, "none"), race) if m.oscillatory]
    w2 = np.linalg.eigvals(np.linalg.solve(mass_matrix(race, added_mass=False), stiffness_matrix(race)))
    undamped = np.sqrt(w2.real) / (2 * np.pi)
    for m in without:
        if m.label in ("heave", "pitch", "roll"):
            assert np.min(np.abs(undamped / m.undamped_freq_hz - 1)) < 1e-9, m
            assert m.undamped_freq_hz < m.freq_hz  # the dampers stiffen the F4's body modes
    # the paper's damper locks body and wheel into one mass on the tyre: no undamped shape is that mode's
    assert np.isnan(body.undamped_freq_hz)


def test_a_body_label_names_one_mode_only(race: VehicleConfig) -> None:
    for aero in ("none", "transient"):
        labels = [m.label for m in modes(car_ss(race, aero), race) if m.oscillatory]
        for body in ("heave", "pitch", "roll"):
            assert labels.count(body) == 1, labels
        assert any(lbl.endswith("with roll") and lbl.startswith("wheel hop") for lbl in labels), labels


def test_frf_static_gains(race: VehicleConfig) -> None:
    """Near 0 Hz: all four posts up by 1 m lift the car by 1 m and leave the ride height; a loader's
    1 N ends on the four tyres."""
    sys = car_ss(race, "none")
    posts = [f"road_m[{c}]" for c in race.corner_names]
    h = frf(sys, posts, ["heave_m", "ride_height_change_m[front]", "tire_load_change_N[FL]"], [1e-6])
    assert h[0, :, 0].sum().real == pytest.approx(1.0, abs=1e-9)
    assert h[1, :, 0].sum().real == pytest.approx(0.0, abs=1e-9)
    loader = frf(sys, ["loader_force_change_N[rear]"], [f"tire_load_change_N[{c}]" for c in race.corner_names],
                 [1e-6])[:, 0, 0].real
    assert loader.sum() == pytest.approx(1.0, rel=1e-9)          # 1 N of loader force ends on the tyres
