"""Linear analysis of the car: modes (frequency, damping, labelled shape) and FRFs.

Modes are the eigenvalues of the continuous state matrix (``statespace.car_ss`` or
``plant_ss``). Each mode's shape is its displacement part phi (body heave/pitch/roll,
unsprung heave per corner); it is labelled by **modal participation** in kinetic
energy, e_i = Re(conj(phi_i) (M phi)_i) / Re(phi^H M phi) with M the mass matrix (the
wings' apparent mass included): the body DOF with the largest share names a body mode
(heave / pitch / roll), otherwise the wheels that carry it name a wheel-hop mode
(one corner, or an axle in or out of phase, or the four wheels' heave/pitch/roll/warp
pattern). A mode living in the wake states (ten times their velocity in the DOF
velocities; both are m/s) is labelled "wake lag". A body label names one mode only: when
two oscillatory modes would both be "roll" (a heavily damped wheel mode that drags the
body with it), the one with the larger share in that DOF keeps it and the other is named
by its wheels, "with roll".

Three frequencies per mode, because on a damped car they differ by several per cent:
``freq_hz`` = |lambda| / 2 pi (the natural frequency of the damped eigenvalue: for one
degree of freedom exactly sqrt(k/m)), ``damped_freq_hz`` = Im(lambda) / 2 pi (where a
lightly damped mode rings), and ``undamped_freq_hz``, the frequency of the same shape with
every damper and the aero damping removed (the stiffness and mass of the state matrix
alone; matched to the damped mode by its shape, MAC >= 0.8, NaN when no undamped shape is
this mode's: heavy damping can make a mode of its own).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config import VehicleConfig
from .geometry import BODY_DOF
from .mechanics import mass_matrix

if TYPE_CHECKING:
    import control

__all__ = ["Mode", "modes", "frf"]

_BODY_NAMES = ("heave", "pitch", "roll")


class Mode(NamedTuple):
    """One mode: frequencies [Hz] (see the module docstring), damping ratio, label, participation."""

    freq_hz: float              # |lambda| / 2 pi
    damping_ratio: float        # -Re(lambda) / |lambda|
    label: str
    participation: dict[str, float]
    oscillatory: bool
    eigenvalue: complex
    damped_freq_hz: float = float("nan")     # Im(lambda) / 2 pi
    undamped_freq_hz: float = float("nan")   # the same shape without damping


def _corner_pattern(config: VehicleConfig, phi: NDArray[np.complex128], corners: list[int]) -> str:
    names = config.corner_names
    if len(corners) == 1:
        return f"wheel hop {names[corners[0]]}"
    ref = phi[config.n_body + corners[0]]
    sign = {c: np.sign(np.real(phi[config.n_body + c] / ref)) for c in corners}
    if len(corners) == 2:
        phase = "in phase" if sign[corners[1]] > 0 else "anti-phase"
        return f"wheel hop {'+'.join(names[c] for c in corners)} {phase}"
    if len(corners) == 4 and config.n_corners == 4:
        s = [sign[c] for c in range(4)]
        pattern = {(1, 1, 1, 1): "heave", (1, 1, -1, -1): "pitch", (1, -1, 1, -1): "roll", (1, -1, -1, 1): "warp"}
        return f"wheel hop, 4 wheels {pattern.get(tuple(int(x) for x in s), 'mixed')}"
    return "wheel hop " + "+".join(names[c] for c in corners)


def _shares(config: VehicleConfig, phi: NDArray[np.complex128], m: NDArray[np.float64]) -> NDArray[np.float64]:
    energy = np.real(np.conj(phi) * (m @ phi))
    total = energy.sum()
    return energy / total if total > 0 else np.zeros_like(energy)


def _wheel_label(config: VehicleConfig, phi: NDArray[np.complex128], share: NDArray[np.float64]) -> str:
    wheels = share[config.n_body:config.n_body + config.n_corners]
    corners = [int(i) for i in np.flatnonzero(wheels >= 0.2 * wheels.sum())]
    return _corner_pattern(config, phi, corners)


def _label(config: VehicleConfig, phi: NDArray[np.complex128], share: NDArray[np.float64]) -> str:
    body = share[:config.n_body]
    if body.sum() >= 0.5:
        return _BODY_NAMES[int(np.argmax(body))]
    if config.n_twist and share[-1] >= 0.5:
        return "chassis twist"
    return _wheel_label(config, phi, share)


def _undamped_freqs_hz(a: NDArray[np.float64], n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Frequencies [Hz] and shapes of x'' = A21 x (A's stiffness block, no damping, no wake)."""
    w2, shapes = np.linalg.eig(-a[n:2 * n, :n])
    return np.sqrt(np.clip(np.real(w2), 0.0, None)) / (2 * np.pi), np.real(shapes)


def _undamped_match(phi: NDArray[np.complex128], freqs: NDArray[np.float64], shapes: NDArray[np.float64],
                    min_mac: float = 0.8) -> float:
    """The undamped frequency whose shape (the span of a repeated one) holds ``phi`` (MAC >=
    ``min_mac``); NaN when none does: the dampers then make the mode (a locked damper turns
    body and wheel into one mass on the tyre), and no undamped frequency is its own."""
    best, best_mac = float("nan"), min_mac
    norm = float(np.real(np.vdot(phi, phi))) or 1.0
    for f in np.unique(np.round(freqs, 9)):
        basis, _ = np.linalg.qr(shapes[:, np.abs(freqs - f) <= 1e-9 * max(1.0, f)])
        mac = float(np.sum(np.abs(basis.T @ phi) ** 2)) / norm
        if mac >= best_mac:
            best, best_mac = float(f), mac
    return best


def modes(sys: control.StateSpace, config: VehicleConfig, *, include_real: bool = True) -> list[Mode]:
    """Modes of ``sys`` (one per complex pair, plus real ones), oscillatory first, by frequency."""
    a = np.asarray(sys.A, float)
    lam, vec = np.linalg.eig(a)
    n = config.n_dof
    m = mass_matrix(config, added_mass=_has_aero(sys))
    vec = _untangle_repeated(lam, vec, n, m)
    f_undamped, shapes = _undamped_freqs_hz(a, n)
    names = list(BODY_DOF[:config.n_body]) + [f"unsprung[{c}]" for c in config.corner_names]
    found: list[tuple[complex, str, NDArray[np.float64], NDArray[np.complex128], bool]] = []
    for i, lam_i in enumerate(lam):
        if lam_i.imag < -1e-9 * max(1.0, abs(lam_i)):
            continue
        oscillatory = lam_i.imag > 1e-9 * max(1.0, abs(lam_i))
        if not oscillatory and not include_real:
            continue
        share = _shares(config, vec[:n, i], m)
        label = _label(config, vec[:n, i], share)
        # Wake states are low-passed downwash velocities (m/s): compare with the DOF velocities.
        if np.linalg.norm(vec[2 * n:, i]) > 10.0 * np.linalg.norm(vec[n:2 * n, i]):
            label = "wake lag"
        found.append((complex(lam_i), label, share, vec[:n, i], bool(oscillatory)))
    _one_mode_per_body_label(config, found)
    out = []
    for lam_i, label, share, phi, oscillatory in found:
        wn = abs(lam_i)
        zeta = -lam_i.real / wn if wn > 0 else 1.0
        undamped = _undamped_match(phi, f_undamped, shapes) if oscillatory else float("nan")
        out.append(Mode(wn / (2 * np.pi), float(zeta), label if oscillatory else f"{label} (real)",
                        {k: float(v) for k, v in zip(names, share)}, oscillatory, lam_i,
                        lam_i.imag / (2 * np.pi), undamped))
    return sorted(out, key=lambda md: (not md.oscillatory, md.freq_hz))


def _one_mode_per_body_label(config: VehicleConfig, found: list) -> None:
    """A body label stays on the oscillatory mode with the largest share in that DOF; the
    others are named by their wheels (in place)."""
    for dof, body in enumerate(_BODY_NAMES[:config.n_body]):
        same = [j for j, f in enumerate(found) if f[4] and f[1] == body]
        if len(same) < 2:
            continue
        keep = max(same, key=lambda j: found[j][2][dof])
        for j in same:
            if j != keep:
                lam_i, _, share, phi, osc = found[j]
                found[j] = (lam_i, f"{_wheel_label(config, phi, share)} with {body}", share, phi, osc)


def _untangle_repeated(lam: NDArray[np.complex128], vec: NDArray[np.complex128], n: int,
                       m: NDArray[np.float64], rel_tol: float = 1e-7) -> NDArray[np.complex128]:
    """Eigenvectors of a repeated eigenvalue, made pure in the DOFs that carry them.

    A car with four equal corners and a = b (the paper's corners) has heave and pitch at
    the same frequency: any mix of the two is an eigenvector, and which mix LAPACK returns
    depends on rounding (the labels then change from machine to machine). For each cluster
    of k equal eigenvalues, the basis is changed so that the k DOFs with the most kinetic
    energy each move in one vector alone (V' = V D^-1, D the eigenvectors at those DOFs).
    """
    out = vec.copy()
    done = np.zeros(lam.size, bool)
    weight = np.sqrt(np.clip(np.diag(m), 0.0, None))
    for i in range(lam.size):
        if done[i]:
            continue
        near = np.flatnonzero(np.abs(lam - lam[i]) <= rel_tol * max(1.0, abs(lam[i])))
        done[near] = True
        if near.size < 2:
            continue
        disp = vec[:n, near] * weight[:, None]
        rows = np.argsort(-np.linalg.norm(disp, axis=1))[:near.size]
        block = vec[:n][rows][:, near]
        if np.linalg.cond(block) > 1e8:
            continue  # the DOFs do not separate the vectors: keep LAPACK's
        out[:, near] = vec[:, near] @ np.linalg.inv(block)
    return out


def _has_aero(sys: control.StateSpace) -> bool:
    return any(lbl.startswith("circulatory_downforce_N[") for lbl in sys.output_labels)


def frf(sys: control.StateSpace, inputs: Sequence[str], outputs: Sequence[str],
        freq_hz: ArrayLike) -> NDArray[np.complex128]:
    """(n_outputs, n_inputs, n_freq) complex frequency response between named signals."""
    f = np.atleast_1d(np.asarray(freq_hz, float))
    ii = [list(sys.input_labels).index(name) for name in inputs]
    oo = [list(sys.output_labels).index(name) for name in outputs]
    resp = np.asarray(sys(2j * np.pi * f), complex).reshape(sys.noutputs, sys.ninputs, f.size)
    return resp[np.ix_(oo, ii, np.arange(f.size))]
