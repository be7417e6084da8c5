"""The paper's CFD heave tables (2-5) and steady tables (1, 6, 7), with transcription choices.

The 25 CFD points are embedded (same content as the paper folder's transcription
``docs/paper/cfd_heave_tables.csv``, which the tests hold them to, so the installed package
needs no file); ``load_cfd_points`` can read that CSV instead.

Transcription choices (see the paper README):

* Primary data: Table 5 (dB and degrees), columns taken as labelled.
* Derived data, shown alongside: from Tables 2-4, |H| = 20 log10(L0/Am0) and
  phase = -|wrap(deg(printed value))|, because the "degrees" column holds
  radians including whole turns and Table 5 lists minus the absolute wrapped
  phase. Each table's phases are kept at that table's own angle, so the
  6.15/9.15 deg phases appear swapped relative to Table 5 (the paper does not
  say which pair is right).
* Table 5 at 3.15 deg / 1 Hz prints 49.02 dB; Tables 2's 11.7 N / 0.04 m give 49.32 dB.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .aero import TheodorsenModel, heave_position_frf, lift_coefficient_from_downforce, paper_bode
from .params import WingParams

__all__ = ["CfdPoint", "ALPHAS_DEG", "BANDS_HZ", "load_cfd_points", "bode_points", "residuals",
           "BandSummary", "band_summary", "STEADY_DOWNFORCE_N", "WIND_TUNNEL_CL", "TABLE7_PRINTED",
           "SteadyClRow", "steady_cl_rows", "PAPER_ROAD_STEP_M", "PAPER_PEAK_REDUCTION_CLAIM_PCT"]

Source = Literal["table5", "tables2to4"]
ALPHAS_DEG = (3.15, 6.15, 9.15)
BANDS_HZ = {"<= 32 Hz": (0.0, 32.0), "64-800 Hz": (64.0, 800.0)}
PAPER_ROAD_STEP_M = 0.010
PAPER_PEAK_REDUCTION_CLAIM_PCT = 8.0

_CSV = """alpha_deg,freq_hz,heave_amplitude_m,lift_amplitude_N,phase_printed_tables2to4,mag_db_table5,phase_deg_table5
3.15,1,0.04,11.7,1.57,49.02,-90.83
3.15,4,0.012,13.37,4.557,60.939,-98.896
3.15,8,0.006,11.85,8.066,65.911,-102.148
3.15,16,0.003,9.73,8.114,70.22,-104.91
3.15,32,0.0019,9.732,4.183,74.189,-89.392
3.15,64,0.001,11.53,1.193,81.237,-68.354
3.15,128,0.0005,18.7,13.348,91.457,-44.784
3.15,400,0.0002,66.12,43.58,110.386,-23.05
3.15,800,0.0001,131.9,132.05,122.405,-5.91
6.15,4,0.012,12.53,1.65,60.375,-89.49
6.15,8,0.006,11.64,1.759,65.756,-95.61
6.15,16,0.003,9.413,8.078,69.932,-87.89
6.15,32,0.0019,9.626,7.833,74.094,-81.29
6.15,64,0.001,11.53,5.155,81.237,-63.01
6.15,128,0.0005,18.56,5.421,91.392,-48.39
6.15,400,0.0002,65.6,31.18,110.317,-16.24
6.15,800,0.0001,131.0,0.097,122.345,-12.09
9.15,4,0.012,10.9,1.562,59.165,-94.543
9.15,8,0.006,10.24,1.668,64.643,-100.825
9.15,16,0.003,8.778,1.688,69.328,-102.835
9.15,32,0.0019,9.599,1.508,74.097,-88.798
9.15,64,0.001,11.47,7.383,81.184,-64.64
9.15,128,0.0005,18.19,7.136,91.217,-49.4
9.15,400,0.0002,64.5,25.416,110.171,-13.518
9.15,800,0.0001,129.0,75.96,122.212,-5.558
"""


@dataclass(frozen=True)
class CfdPoint:
    """One CFD heave point: angle [deg], frequency [Hz], amplitudes and the printed phase/gain."""

    alpha_deg: float
    freq_hz: float
    heave_amplitude_m: float
    lift_amplitude_N: float
    phase_printed_tables2to4: float  # radians in fact, whole turns included
    mag_db_table5: float
    phase_deg_table5: float

    @property
    def mag_db_tables2to4(self) -> float:
        return float(20.0 * np.log10(self.lift_amplitude_N / self.heave_amplitude_m))

    @property
    def phase_deg_tables2to4(self) -> float:
        wrapped = (np.degrees(self.phase_printed_tables2to4) + 180.0) % 360.0 - 180.0
        return float(-abs(wrapped))


def load_cfd_points(path: str | Path | None = None) -> tuple[CfdPoint, ...]:
    """The 25 CFD points from the embedded transcription, or from a CSV with the same columns."""
    text = _CSV if path is None else Path(path).read_text(encoding="utf-8")
    rows = csv.DictReader(io.StringIO(text))
    return tuple(CfdPoint(**{k: float(v) for k, v in row.items()}) for row in rows)


def bode_points(points: tuple[CfdPoint, ...], alpha_deg: float,
                source: Source = "table5") -> tuple[NDArray[np.float64], ...]:
    """(freq Hz, magnitude dB, phase deg) at one angle, in the paper's (lift-up) convention."""
    pts = [p for p in points if np.isclose(p.alpha_deg, alpha_deg)]
    f = np.array([p.freq_hz for p in pts])
    if source == "table5":
        return f, np.array([p.mag_db_table5 for p in pts]), np.array([p.phase_deg_table5 for p in pts])
    return f, np.array([p.mag_db_tables2to4 for p in pts]), np.array([p.phase_deg_tables2to4 for p in pts])


def residuals(points: tuple[CfdPoint, ...], wing: WingParams, alpha_deg: float, source: Source = "table5",
              model: TheodorsenModel = "jones_piecewise") -> tuple[NDArray[np.float64], ...]:
    """(freq Hz, CFD - Theodorsen dB, CFD - Theodorsen deg wrapped to +-180) at one angle."""
    f, mag, ph = bode_points(points, alpha_deg, source)
    th_mag, th_ph = paper_bode(heave_position_frf(wing, f, model))
    return f, mag - th_mag, (ph - th_ph + 180.0) % 360.0 - 180.0


@dataclass(frozen=True)
class BandSummary:
    """Residual statistics in one band: bias (mean), RMS and max |.| in dB and degrees."""

    band: str
    n_points: int
    mean_db: float
    rms_db: float
    max_abs_db: float
    mean_deg: float
    rms_deg: float
    max_abs_deg: float


def band_summary(points: tuple[CfdPoint, ...], wing: WingParams, source: Source = "table5",
                 model: TheodorsenModel = "jones_piecewise",
                 alphas: tuple[float, ...] = ALPHAS_DEG) -> list[BandSummary]:
    """Residuals of all given angles pooled per band of ``BANDS_HZ``."""
    res = [residuals(points, wing, a, source, model) for a in alphas]
    f = np.concatenate([r[0] for r in res])
    db, deg = np.concatenate([r[1] for r in res]), np.concatenate([r[2] for r in res])
    out = []
    for name, (lo, hi) in BANDS_HZ.items():
        m = (f >= lo) & (f <= hi)
        out.append(BandSummary(name, int(m.sum()), float(db[m].mean()), float(np.sqrt(np.mean(db[m] ** 2))),
                               float(np.abs(db[m]).max()), float(deg[m].mean()),
                               float(np.sqrt(np.mean(deg[m] ** 2))), float(np.abs(deg[m]).max())))
    return out


STEADY_DOWNFORCE_N = {3.15: 245.23, 6.15: 371.05, 9.15: 471.41}  # Table 1
WIND_TUNNEL_CL = ((3.0, 0.6966), (3.25, 0.7249), (6.0, 1.0185), (6.25, 1.0392),
                  (9.0, 1.2385), (9.25, 1.2521))  # Table 6, Re 850,000
TABLE7_PRINTED = {3.15: (0.66, 0.709, 7.26), 6.15: (0.99, 1.026, 3.71),
                  9.15: (1.26, 1.243, 1.29)}  # CL-CFD, CL-wind tunnel, error %


@dataclass(frozen=True)
class SteadyClRow:
    """Table 7 recomputed: printed values next to what q = 1/2 rho U^2 and interpolation give."""

    alpha_deg: float
    downforce_N: float
    cl_cfd_printed: float
    cl_cfd: float
    cl_wind_tunnel_printed: float
    cl_wind_tunnel: float
    error_printed_pct: float
    error_pct: float
    implied_q_Pa: float  # dynamic pressure the printed CL-CFD implies


def steady_cl_rows(wing: WingParams) -> list[SteadyClRow]:
    """CL from the CFD downforce (Eq. 14) vs wind tunnel, linearly interpolated in Table 6.

    The recomputed error is |CL_cfd - CL_wt| / CL_wt (wind tunnel as reference).
    """
    alphas, cls = np.array(WIND_TUNNEL_CL).T
    rows = []
    for alpha, force in STEADY_DOWNFORCE_N.items():
        cl_cfd = float(lift_coefficient_from_downforce(force, wing))
        cl_wt = float(np.interp(alpha, alphas, cls))
        printed_cfd, printed_wt, printed_err = TABLE7_PRINTED[alpha]
        rows.append(SteadyClRow(alpha, force, printed_cfd, cl_cfd, printed_wt, cl_wt, printed_err,
                                100.0 * abs(cl_cfd - cl_wt) / cl_wt,
                                force / (printed_cfd * wing.chord_m * wing.span_m)))
    return rows
