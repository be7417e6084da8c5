"""The paper's quarter-car claims (sec. 5.3) against its own equations, integrated in this file.

The expectation never comes from the package. The 2-DOF quarter car of Eq. 26 with the
wing's Eq. 13 force on the sprung mass is written out below: the added mass
m_a = pi/4 rho c^2 span joins the sprung mass, the circulatory force
pi rho c U span C(s) acts on the sprung heave velocity, and Jones' C(s) (Eq. 18, k <= 0.5 set
a1 = 0.045, a2 = 0.30) is realised as two wake-lag states. scipy's solve_ivp integrates it
(DOP853, rtol 1e-12) and locates the extrema as events, so no sampling error enters.

Each figure is checked twice: the number of docs/results.md at the precision it is printed with, and the
package (step_comparison, claim_variants, span_for_peak_reduction, the report's tables) against
the independent integration, at a tolerance set by how finely the package samples.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import signal
from scipy.integrate import solve_ivp

from aero_rig_nodes.physics import RigParams
from aero_rig_nodes.physics import paper_checks as pc

RIG = RigParams.paper()

# Paper section 5.2 and the CFD wing, written out (not read from the package).
SPRUNG_MASS_KG, UNSPRUNG_MASS_KG = 40.0, 8.0
TIRE_STIFFNESS_NPM, SUSPENSION_STIFFNESS_NPM, SUSPENSION_DAMPING_NSPM = 15000.0, 2000.0, 1200.0
CHORD_M, SPAN_M, AIR_SPEED_MPS = 0.241, 1.0, 50.0
ROAD_STEP_M = 0.010
JONES_NUMERATORS = (0.165, 0.335)
JONES_LOW_K, JONES_HIGH_K = (0.045, 0.30), (0.041, 0.32)
CONFIG = Path(__file__).resolve().parents[2] / "src" / "aero_rig_nodes" / "config" / "quarter_car_paper.yaml"
AIR_DENSITY_KGPM3 = float(yaml.safe_load(CONFIG.read_text())["/**"]["ros__parameters"]["wing"]["air_density_kgpm3"])
HALF_CHORD_TIME_S = CHORD_M / (2 * AIR_SPEED_MPS)  # k = omega c / 2U = omega * this


@dataclass(frozen=True)
class PaperCar:
    """The quarter car with or without the wing, as the paper's equations give it."""

    wing: bool = True
    span_m: float = SPAN_M
    jones: tuple[float, float] | None = JONES_LOW_K  # None: quasi-steady C = 1
    aero_sign: float = 1.0                           # -1: the wing's force with the wrong sign

    def added_mass_kg(self) -> float:
        return self.aero_sign * np.pi / 4 * AIR_DENSITY_KGPM3 * CHORD_M**2 * self.span_m if self.wing else 0.0

    def circulatory_damping_Nspm(self) -> float:
        return self.aero_sign * np.pi * AIR_DENSITY_KGPM3 * CHORD_M * AIR_SPEED_MPS * self.span_m if self.wing else 0.0

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """x' = A x + b y3 for x = [y1, y2, y1', y2', w1, w2] (y up, from static equilibrium).

        Eq. 18 with s = j omega: C(s) = 1 - sum b_i s / (s + p_i), p_i = a_i / (c / 2U). The lag
        state w_i' = y1' - p_i w_i gives s / (s + p_i) y1' = y1' - p_i w_i, so the circulatory
        downforce is c_a (y1' - sum b_i (y1' - p_i w_i)); it pushes the sprung mass down.
        """
        ms, mu = SPRUNG_MASS_KG + self.added_mass_kg(), UNSPRUNG_MASS_KG
        ks, cs, ku = SUSPENSION_STIFFNESS_NPM, SUSPENSION_DAMPING_NSPM, TIRE_STIFFNESS_NPM
        ca = self.circulatory_damping_Nspm()
        b = np.array(JONES_NUMERATORS) if self.jones else np.zeros(2)
        p = np.array(self.jones or (1.0, 1.0)) / HALF_CHORD_TIME_S  # quasi-steady: lags unused
        force = np.array([0.0, 0.0, ca * (1 - b.sum()), 0.0, *(ca * b * p)])  # row: downforce = force @ x
        a = np.zeros((6, 6))
        a[0, 2] = a[1, 3] = 1.0
        a[2, :4] = np.array([-ks, ks, -cs, cs]) / ms
        a[2] -= force / ms
        a[3, :4] = np.array([ks, -(ks + ku), cs, -cs]) / mu
        a[4, 2] = a[5, 2] = 1.0
        a[4, 4], a[5, 5] = -p
        b_road = np.zeros(6)
        b_road[3] = ku / mu
        return a, b_road


@dataclass(frozen=True)
class StepResult:
    """The 10 mm road step: extrema found as events of the integration."""

    sprung_max_t_s: np.ndarray
    sprung_max_m: np.ndarray
    unsprung_max_m: np.ndarray
    solution: object  # dense output, x(t)

    @property
    def sprung_peak_m(self) -> float:
        return float(self.sprung_max_m.max())

    @property
    def period_between_peaks_s(self) -> float:
        return float(self.sprung_max_t_s[1] - self.sprung_max_t_s[0])

    @property
    def tire_rebound_m(self) -> float:
        """Least tyre compression y3 - y2 (negative: the tyre extends past static)."""
        return ROAD_STEP_M - float(self.unsprung_max_m.max())


def integrate_step(car: PaperCar, t_end_s: float = 3.0) -> StepResult:
    a, b_road = car.matrices()

    def sprung_velocity(_t, x):
        return x[2]

    def unsprung_velocity(_t, x):
        return x[3]

    sprung_velocity.direction = unsprung_velocity.direction = -1.0  # + to -: a maximum
    sol = solve_ivp(lambda _t, x: a @ x + b_road * ROAD_STEP_M, (0.0, t_end_s), np.zeros(6), method="DOP853",
                    rtol=1e-12, atol=1e-15, events=[sprung_velocity, unsprung_velocity], dense_output=True)
    assert sol.success
    return StepResult(sol.t_events[0], sol.y_events[0][:, 0], sol.y_events[1][:, 1], sol.sol)


def reduction_pct(with_aero: float, without: float) -> float:
    return 100.0 * (1.0 - abs(with_aero) / abs(without))


def body_mode(poles: np.ndarray) -> tuple[float, float]:
    """(f_n Hz, zeta) of the lowest-frequency oscillatory pole pair."""
    osc = poles[np.imag(poles) > 1e-9]
    pole = osc[np.argmin(np.abs(osc))]
    return float(abs(pole) / (2 * np.pi)), float(-pole.real / abs(pole))


@pytest.fixture(scope="module")
def independent() -> dict[str, StepResult]:
    return {"no_aero": integrate_step(PaperCar(wing=False)), "aero": integrate_step(PaperCar())}


@pytest.fixture(scope="module")
def comparison() -> pc.StepComparison:
    return pc.step_comparison(RIG)


def test_readme_step_peaks_and_the_5_3_percent_drop(independent) -> None:
    """docs/results.md: 'sprung peak with aero 5.3 % lower (15.04 -> 14.24 mm)'."""
    no, aero = independent["no_aero"].sprung_peak_m, independent["aero"].sprung_peak_m
    assert 1e3 * no == pytest.approx(15.04, abs=0.005)
    assert 1e3 * aero == pytest.approx(14.24, abs=0.005)
    assert reduction_pct(aero, no) == pytest.approx(5.3, abs=0.05)


def test_readme_period_between_peaks(independent) -> None:
    """docs/results.md: 'shorter with aero: 0.3665 -> 0.3611 s (1.5 %)' (the paper's Ta < Ts)."""
    no, aero = independent["no_aero"].period_between_peaks_s, independent["aero"].period_between_peaks_s
    assert no == pytest.approx(0.3665, abs=5e-5)
    assert aero == pytest.approx(0.3611, abs=5e-5)
    assert reduction_pct(aero, no) == pytest.approx(1.5, abs=0.05)


def test_readme_tire_deflection_rebound_peak_drop(independent) -> None:
    """docs/results.md: 'Tyre-deflection rebound peak: 7.2 % lower' (it starts at +10 mm in both)."""
    no, aero = independent["no_aero"].tire_rebound_m, independent["aero"].tire_rebound_m
    assert no < 0 and aero < 0  # a rebound: the tyre extends past its static length
    assert reduction_pct(aero, no) == pytest.approx(7.2, abs=0.05)


def test_package_step_comparison_equals_the_independent_integration(comparison, independent) -> None:
    """The package samples at 0.1 ms and refines extrema by a parabola: sub-micrometre and
    sub-microsecond against the exact event locations (a wrong sign, mass or lag is mm and ms)."""
    for case in ("no_aero", "aero"):
        sprung = comparison.metrics[case]["sprung_disp_m"]
        tire = comparison.metrics[case]["tire_compression_m"]
        assert sprung.peak == pytest.approx(independent[case].sprung_peak_m, abs=1e-9), case
        assert sprung.period_between_peaks_s == pytest.approx(independent[case].period_between_peaks_s, abs=1e-6), case
        assert tire.peak == pytest.approx(independent[case].tire_rebound_m, abs=1e-9), case
    want = reduction_pct(independent["aero"].sprung_peak_m, independent["no_aero"].sprung_peak_m)
    assert comparison.peak_reduction_pct() == pytest.approx(want, abs=1e-4)
    want = reduction_pct(independent["aero"].tire_rebound_m, independent["no_aero"].tire_rebound_m)
    assert comparison.peak_reduction_pct("tire_compression_m") == pytest.approx(want, abs=1e-4)


def test_claim_variants_equal_the_independent_integration(comparison, independent) -> None:
    """Every reading of the '8 %' claim in the report, recomputed from the equations above."""
    base = independent["no_aero"].sprung_peak_m
    overshoot = {case: independent[case].sprung_peak_m / ROAD_STEP_M - 1.0 for case in independent}
    want = {
        "sprung peak, Jones k<=0.5 set (the paper's equations)": reduction_pct(independent["aero"].sprung_peak_m, base),
        "sprung peak, Jones k>0.5 set": reduction_pct(integrate_step(PaperCar(jones=JONES_HIGH_K)).sprung_peak_m, base),
        "sprung peak, quasi-steady C = 1": reduction_pct(integrate_step(PaperCar(jones=None)).sprung_peak_m, base),
        "sprung peak, aero force with the wrong sign (-H)":
            100.0 * (1.0 - integrate_step(PaperCar(aero_sign=-1.0)).sprung_peak_m / base),
        "sprung overshoot above 10 mm (not the peak)": reduction_pct(overshoot["aero"], overshoot["no_aero"]),
        "tire-deflection rebound peak (Fig. 28; starts at +10 mm in both)":
            reduction_pct(independent["aero"].tire_rebound_m, independent["no_aero"].tire_rebound_m),
    }
    got = {v.label: v.reduction_pct for v in pc.claim_variants(RIG, comparison)}
    assert set(got) == set(want)
    for label, pct in want.items():
        assert got[label] == pytest.approx(pct, abs=0.005), label  # the report prints 2 decimals
    assert want["sprung peak, aero force with the wrong sign (-H)"] < 0  # the wrong sign raises the peak


def test_span_for_eight_percent_is_1_55_m() -> None:
    """docs/results.md: '8 % would need a 1.55 m span': the independent drop crosses 8 % between 1.545 and 1.555 m."""
    base = integrate_step(PaperCar(wing=False)).sprung_peak_m

    def drop(span_m: float) -> float:
        return reduction_pct(integrate_step(PaperCar(span_m=span_m)).sprung_peak_m, base)

    assert drop(1.545) < 8.0 < drop(1.555)
    span = pc.span_for_peak_reduction(RIG, 8.0)
    assert 1.545 < span < 1.555
    wide = RIG.replace(wing=dataclasses.replace(RIG.wing, span_m=span))
    assert pc.step_comparison(wide, t_end_s=1.0).peak_reduction_pct() == pytest.approx(drop(span), abs=1e-3)


def circulatory_tf() -> tuple[np.ndarray, np.ndarray]:
    """c_a C(s) as (num, den) in s: Eq. 18 multiplied out, C = 1 - sum b_i k_r s / (k_r s + a_i)."""
    ca = PaperCar().circulatory_damping_Nspm()
    (b1, b2), (a1, a2), kr = JONES_NUMERATORS, JONES_LOW_K, HALF_CHORD_TIME_S
    lag1, lag2 = np.array([kr, a1]), np.array([kr, a2])
    num = np.polymul(lag1, lag2) - b1 * np.polymul([kr, 0.0], lag2) - b2 * np.polymul([kr, 0.0], lag1)
    return ca * num, np.polymul(lag1, lag2)


def continuous_circulatory(freq_hz: np.ndarray) -> np.ndarray:
    num, den = circulatory_tf()
    s = 2j * np.pi * freq_hz
    return np.polyval(num, s) / np.polyval(den, s)


def test_discretisation_table_against_the_bilinear_and_hold_maps() -> None:
    """Tustin at z = e^{j w dt} is the continuous response at j (2/dt) tan(w dt / 2), exactly;
    ZOH from scipy's cont2discrete of c_a C(s) built above."""
    rates, freqs = (250.0, 1000.0), np.array([1.0, 10.0, 20.0, 50.0])
    rows = pc.discretisation_table(RIG, rates, tuple(freqs), (("tustin", None), ("zoh", None)))
    assert [(r.method, r.rate_hz) for r in rows] == [("tustin", 250.0), ("tustin", 1000.0), ("zoh", 250.0),
                                                     ("zoh", 1000.0)]
    num, den = circulatory_tf()
    for row in rows:
        dt = 1.0 / row.rate_hz
        w = 2 * np.pi * freqs
        if row.method == "tustin":
            disc = continuous_circulatory(np.tan(w * dt / 2) / (np.pi * dt))
        else:
            num_d, den_d, _ = signal.cont2discrete((num, den), dt, method="zoh")
            disc = signal.freqz(num_d.ravel(), den_d, worN=w * dt)[1]
        ratio = disc / continuous_circulatory(freqs)
        np.testing.assert_allclose(row.mag_err_db, 20 * np.log10(np.abs(ratio)), atol=1e-9)
        np.testing.assert_allclose(row.phase_err_deg, np.degrees(np.angle(ratio)), atol=1e-8)


def sampled_loop(dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The node graph's loop, built here: the car (m_s + m_a) ZOH-sampled with road and downforce
    held over each tick; the downforce over [t_k, t_k+1) is the Tustin-sampled c_a C(s) of the
    heave velocity at t_k (same-tick feedthrough). Returns (A, b) of x_k+1 = A x_k + b r_k."""
    car = PaperCar()
    a6, _ = car.matrices()
    m1 = SPRUNG_MASS_KG + car.added_mass_kg()
    a_mech = a6[:4, :4].copy()
    a_mech[2] = np.array([-SUSPENSION_STIFFNESS_NPM, SUSPENSION_STIFFNESS_NPM, -SUSPENSION_DAMPING_NSPM,
                          SUSPENSION_DAMPING_NSPM]) / m1  # without the aero feedback: it comes from outside
    b_mech = np.zeros((4, 2))
    b_mech[3, 0], b_mech[2, 1] = TIRE_STIFFNESS_NPM / UNSPRUNG_MASS_KG, -1.0 / m1  # [road, downforce]
    ad, bd, *_ = signal.cont2discrete((a_mech, b_mech, np.eye(4), np.zeros((4, 2))), dt_s, method="zoh")
    num_d, den_d, _ = signal.cont2discrete(circulatory_tf(), dt_s, method="bilinear")
    af, bf, cf, df = signal.tf2ss(num_d.ravel(), den_d)
    velocity = np.zeros((1, 4))
    velocity[0, 2] = 1.0
    force_in = bd[:, 1:2]
    a = np.block([[ad + force_in @ df @ velocity, force_in @ cf], [bf @ velocity, af]])
    return a, np.concatenate([bd[:, 0], np.zeros(af.shape[0])])


def test_loop_delay_at_1khz_against_an_independent_sampled_loop(independent) -> None:
    """docs/results.md: the graph's one-sample loop delay is '3.7 um on the 14 mm step peak at 1 kHz'."""
    dt, n = 1e-3, 3000
    a, b = sampled_loop(dt)
    x, loop_y1 = np.zeros(a.shape[0]), np.empty(n)
    for k in range(n):  # road step held from t_0: x at t_k+1
        x = a @ x + b * ROAD_STEP_M
        loop_y1[k] = x[0]
    continuous_y1 = independent["aero"].solution(dt * np.arange(1, n + 1))[0]
    diff_um = 1e6 * np.max(np.abs(loop_y1 - continuous_y1))
    assert diff_um == pytest.approx(3.7, abs=0.05)
    row = pc.loop_delay_table(RIG, (1000.0,), (0,))[0]
    assert row.max_abs_diff_um == pytest.approx(diff_um, abs=1e-3)
    assert row.peak_mm == pytest.approx(1e3 * loop_y1.max(), abs=1e-6)
    # body mode: continuous poles of the equations above, sampled loop's mapped by ln(z) / dt
    f_c, zeta_c = body_mode(np.linalg.eigvals(PaperCar().matrices()[0]))
    assert pc.continuous_body_mode(RIG) == pytest.approx((f_c, zeta_c), abs=1e-9)
    f_d, zeta_d = body_mode(np.log(np.linalg.eigvals(a).astype(complex)) / dt)
    assert (row.mode_hz, row.mode_zeta) == pytest.approx((f_d, zeta_d), abs=1e-9)
    assert f_d > f_c and zeta_d < zeta_c  # the held feedback acts late: a little less damping


def test_report_command_writes_markdown_and_plots(tmp_path, capsys) -> None:
    from aero_rig_nodes.cli.physics_report import main

    assert main(["--out", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text()
    assert "around 8 %" in text and "5.3 % lower" in text and text in capsys.readouterr().out
    for png in ("bode_cfd_vs_theodorsen.png", "bode_residuals.png", "step_10mm.png",
                "discretisation_error.png", "loop_delay.png"):
        assert (tmp_path / png).stat().st_size > 10_000
    bad = tmp_path / "bad.yaml"
    bad.write_text("quarter_car: {}\nwing: {}\n")
    assert main(["--out", str(tmp_path), "--params", str(bad)]) == 2
    assert "quarter_car.sprung_mass_kg: missing key" in capsys.readouterr().err
