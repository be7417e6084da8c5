"""The F4 on the 7-post rig written out for the tests: Newton's law per body and wheel.

Its own equations from the car's parameter file (``CarParams``, values only: none of the
project's matrices, simulators or effect classes): body heave z, pitch theta (a point x
ahead of the CG rises by -x theta: nose down positive), roll phi (a point y to the left
rises by y phi), four wheels; forces at the corners (spring and linearised damper through
the motion ratio, anti-roll bars by their roll stiffness over the track squared, tyre spring
and damper, an optional bump stop at one corner), the loaders pushing down at their points.
States are deviations from the zero (the static equilibrium under gravity, posts at zero, no
loader force). Integrated by classical Runge-Kutta with the posts and loaders held over each
sample (the rig's hold), the posts' velocity their backward difference (the rig's tyre-damping
convention).
"""
from __future__ import annotations

import functools

import numpy as np

from aero_rig_nodes.physics.vehicle import CarParams

CORNERS = ("fl", "fr", "rl", "rr")


class F4Equations:
    def __init__(self, p: CarParams, dt_s: float, bump: tuple[int, float, float] = (0, 1.0, 0.0), *,
                 wheel_rate_change: tuple[int, float] = (0, 0.0), bar_rate_change: tuple[int, float] = (0, 0.0),
                 mass_change_kg: float = 0.0, damper_rate_change: tuple[int, float] = (0, 0.0),
                 tire_rate_change: tuple[int, float] = (0, 0.0), unsprung_mass_change: tuple[int, float] = (0, 0.0),
                 torsion_Nmprad: float | None = None, cg_shift_m: float = 0.0,
                 damper_knee: tuple[int, float, float] = (0, 1.0, 0.0),
                 bar_lash: tuple[int, float] = (0, 0.0), own_nonlinear: bool = False) -> None:
        """``bump``: (corner, gap m, rate N/m) of a bump stop (corner a tuple: the same stop at each); ``wheel_rate_change``: (corner, N/m)
        added to that corner's wheel rate (a spring the nominal does not know); ``bar_rate_change``:
        (axle 0 front / 1 rear, N/m of wheel-travel difference) added to that bar; ``mass_change_kg``
        added to the sprung mass at the CG; ``damper_rate_change``, ``tire_rate_change``,
        ``unsprung_mass_change``: (corner, N s/m | N/m | kg) added at that corner (the damper at
        the wheel). ``torsion_Nmprad``: the chassis twists between the axles with this torsional
        stiffness (none: rigid). The body's roll is then two rotations, the front half's (the
        front corners and loaders) and the rear half's, joined by the torsion spring; the roll
        inertia is split between them as the sprung mass is (front share b / wheelbase); the
        project's car models the same chassis in other coordinates (mean roll and twist). ``cg_shift_m``: the CG
        sits that far ahead of the file's (every x from it that much less, inertias about it the same).
        ``damper_knee``: (corner, knee m/s, slope drop N s/m): that damper's slope lower above the knee.
        ``bar_lash``: (axle 0 front / 1 rear, lash m): that bar carries nothing while the wheel-travel
        difference is within +-lash, its rate beyond it. ``own_nonlinear``: the car file's own damper
        curves, bump stops and tyre lift-off (``_own_parts``), whatever its ``nonlinear`` switches say."""
        ch, fa, ra = p.chassis, p.front_axle, p.rear_axle
        a, b = ch.cg_to_front_axle_m, ch.cg_to_rear_axle_m
        axles = [fa, fa, ra, ra]
        self.dt = dt_s
        self.x = np.array([a, a, -b, -b])
        self.y = np.array([fa.track_m / 2, -fa.track_m / 2, ra.track_m / 2, -ra.track_m / 2])
        self.axle_x = np.array([a, -b])
        self.k = np.array([ax.motion_ratio ** 2 * ax.spring_rate_Npm for ax in axles])
        self.c = np.array([ax.motion_ratio ** 2 * 0.5 * (ax.damper.bump_low_speed_Nspm + ax.damper.rebound_low_speed_Nspm)
                           for ax in axles])
        self.bar = [(0, 1, fa.anti_roll_bar_Nmprad / fa.track_m ** 2), (2, 3, ra.anti_roll_bar_Nmprad / ra.track_m ** 2)]
        self.kt = np.array([ax.tire_stiffness_Npm for ax in axles])
        self.ct = np.array([ax.tire_damping_Nspm for ax in axles])
        self.mu = np.array([ax.unsprung_mass_kg for ax in axles])
        self.m, self.iyy, self.ixx = ch.sprung_mass_kg, ch.pitch_inertia_kgm2, ch.roll_inertia_kgm2
        ld = p.loaders
        self.loader_x = np.array([ld.front_x_m, ld.front_x_m, ld.rear_x_m]) - cg_shift_m
        self.x, self.axle_x = self.x - cg_shift_m, self.axle_x - cg_shift_m
        self.loader_y = np.array([ld.front_y_m, -ld.front_y_m, 0.0])
        self.bump = bump                     # (corner, gap m, rate N/m)
        self.k[wheel_rate_change[0]] += wheel_rate_change[1]
        axle, dk_bar = bar_rate_change
        self.bar[axle] = (self.bar[axle][0], self.bar[axle][1], self.bar[axle][2] + dk_bar)
        self.m += mass_change_kg
        self.c[damper_rate_change[0]] += damper_rate_change[1]
        self.damper_change = np.zeros(4)                # on the curves too (``own_nonlinear``)
        self.damper_change[damper_rate_change[0]] += damper_rate_change[1]
        self.kt[tire_rate_change[0]] += tire_rate_change[1]
        self.mu[unsprung_mass_change[0]] += unsprung_mass_change[1]
        self.knee = damper_knee
        self.lash = bar_lash
        self.torsion = torsion_Nmprad
        self.nq = 7 if torsion_Nmprad is None else 8     # z, theta, phi (front), 4 wheels [, phi rear]
        self.front_share = b / (a + b)
        self.own = self._own_parts(p, axles) if own_nonlinear else None

    def _own_parts(self, p: CarParams, axles):
        """The file's damper curves at the wheel (slopes MR^2, knees 1/MR: bump low, bump high,
        bump knee, rebound low, high, knee), bump stops and lift-off, in this car's zero.

        A stop's gap is from trim (gravity and the map's downforce at the trim ride heights, read
        from the table's grid point, on the axle lines): loads on the axle lines go straight into
        that axle's springs, so trim compresses a corner by half its axle's downforce over its
        wheel rate. The static tyre load under gravity alone, for the lift-off: the CG on the
        centreline, each corner carries half its axle's share of the body (b / L front) and its wheel."""
        mr = np.array([ax.motion_ratio for ax in axles])
        d = [ax.damper for ax in axles]
        curve = np.array([[x.bump_low_speed_Nspm, x.bump_high_speed_Nspm, x.bump_knee_mps,
                           x.rebound_low_speed_Nspm, x.rebound_high_speed_Nspm, x.rebound_knee_mps] for x in d])
        curve[:, [0, 1, 3, 4]] *= (mr ** 2)[:, None]
        curve[:, [2, 5]] /= mr[:, None]
        aero, table = p.aero, p.aero.map
        i = list(table.front_ride_height_m).index(aero.trim_front_ride_height_m)
        j = list(table.rear_ride_height_m).index(aero.trim_rear_ride_height_m)
        scale = (aero.air_density_kgpm3 / table.reference_density_kgpm3) * (aero.air_speed_mps / table.reference_speed_mps) ** 2
        n_rear = len(table.rear_ride_height_m)
        down = scale * np.array([table.front_downforce_N[i * n_rear + j], table.rear_downforce_N[i * n_rear + j]])
        gap = np.array([ax.bump_stop_gap_m for ax in axles]) + np.repeat(down, 2) / (2.0 * self.k)
        rate = np.array([ax.bump_stop_rate_Npm for ax in axles])
        g = 9.80665
        share = np.repeat([self.axle_x[1] * -1.0, self.axle_x[0]], 2) / (self.axle_x[0] - self.axle_x[1])
        static_tyre = 0.5 * share * self.m * g + self.mu * g
        return curve, gap, rate, static_tyre

    def damper_force(self, sv):
        """The linearised dampers, or the file's curves (``own_nonlinear``; a damper rate change
        added to every slope) [N, resisting compression]."""
        if self.own is None:
            return self.c * sv
        b_lo, b_hi, b_knee, r_lo, r_hi, r_knee = self.own[0].T
        bump = np.where(sv <= b_knee, b_lo * sv, b_lo * b_knee + b_hi * (sv - b_knee))
        reb = np.where(-sv <= r_knee, r_lo * -sv, r_lo * r_knee + r_hi * (-sv - r_knee))
        return np.where(sv >= 0.0, bump, -reb) + self.damper_change * sv

    def heights(self, body, x, y):
        return body[0] - x * body[1] + y * body[2]

    def corner_heights(self, q):
        """The body at the four corners (the rear ones roll with the rear half when it twists)."""
        h = q[0] - self.x * q[1] + self.y * q[2]
        if self.torsion is not None:
            h = h + self._rear_y * (q[7] - q[2])
        return h

    @functools.cached_property
    def _rear_y(self):
        return np.array([0.0, 0.0, 1.0, 1.0]) * self.y

    def suspension_force(self, q, v):
        """Up on the body, down on the wheel, per corner [N]; and the compressions."""
        s = q[3:7] - self.corner_heights(q)
        sv = v[3:7] - self.corner_heights(v)
        f = self.k * s + self.damper_force(sv)
        if self.own is not None:
            _, gap, rate, _ = self.own
            f = f + rate * np.maximum(s - gap, 0.0)
        s_, sv_ = s.tolist(), sv.tolist()      # the per-corner terms on floats (the same arithmetic, faster)
        extra = [0.0, 0.0, 0.0, 0.0]
        for axle, (left, right, kb) in enumerate(self.bar):
            d = s_[left] - s_[right]
            if axle == self.lash[0]:
                d = d - min(max(d, -self.lash[1]), self.lash[1])   # the bar's twist beyond its lash
            extra[left] += kb * d
            extra[right] -= kb * d
        i, gap, rate = self.bump             # i: a corner, or a tuple of them (an axle's packers)
        for c in (i if isinstance(i, tuple) else (i,)):
            extra[c] += rate * max(s_[c] - gap, 0.0)
        j, knee, drop = self.knee
        extra[j] -= drop * max(abs(sv_[j]) - knee, 0.0) * (1.0 if sv_[j] > 0 else -1.0 if sv_[j] < 0 else 0.0)
        return f + extra, s

    def tyre_force(self, state, road, road_vel):
        """Up on the wheel, the change from the zero; with ``own_nonlinear`` the tyre cannot pull
        (its whole load, static under gravity plus the change, at least zero)."""
        f = self.kt * (road - state[3:7]) + self.ct * (road_vel - state[self.nq + 3:self.nq + 7])
        if self.own is not None:
            static = self.own[3]
            f = np.maximum(f + static, 0.0) - static
        return f

    def rates(self, state, road, road_vel, loads):
        nq = self.nq
        q, v = state[:nq], state[nq:]
        f, _ = self.suspension_force(q, v)
        tyre = self.tyre_force(state, road, road_vel)
        out = np.empty(2 * nq)
        out[:nq] = v
        acc = out[nq:]
        acc[0] = (f.sum() - loads.sum()) / self.m
        acc[1] = ((-self.x * f).sum() + (self.loader_x * loads).sum()) / self.iyy
        roll = self.y * f
        loader_roll = self.loader_y * loads
        if self.torsion is None:
            acc[2] = (roll.sum() - loader_roll.sum()) / self.ixx
        else:
            twist = self.torsion * (q[2] - q[7])
            acc[2] = (roll[:2].sum() - loader_roll[:2].sum() - twist) / (self.front_share * self.ixx)
            acc[7] = (roll[2:].sum() - loader_roll[2:].sum() + twist) / ((1.0 - self.front_share) * self.ixx)
        acc[3:7] = (-f + tyre) / self.mu
        return out

    def static_state(self, road, loads):
        """At rest under constant inputs: the forces balance (solved by Newton on the rates,
        exact in one step while the bump stop stays off)."""
        nq = self.nq
        x = np.zeros(2 * nq)
        for _ in range(3):
            r0 = self.rates(x, road, np.zeros(4), loads)[nq:]
            jac = np.column_stack([(self.rates(x + 1e-6 * e, road, np.zeros(4), loads)[nq:] - r0) / 1e-6
                                   for e in np.eye(2 * nq)[:nq]])
            x[:nq] -= np.linalg.solve(jac, r0)
        return x

    def road_velocity(self, road):
        return np.diff(road, axis=0, prepend=road[:1]) / self.dt

    def run(self, road, loads, per_sample: int = 5, x0=None):
        """States at t_k (RK4, inputs held over each sample), from rest at the zero or ``x0``."""
        h = self.dt / per_sample
        road_vel = self.road_velocity(road) if x0 is not None else np.diff(road, axis=0, prepend=0.0) / self.dt
        x = np.zeros(2 * self.nq) if x0 is None else np.array(x0, float)
        out = np.empty((len(road), 2 * self.nq))
        for k in range(len(road)):
            out[k] = x
            args = (road[k], road_vel[k], loads[k])
            for _ in range(per_sample):
                k1 = self.rates(x, *args)
                k2 = self.rates(x + 0.5 * h * k1, *args)
                k3 = self.rates(x + 0.5 * h * k2, *args)
                k4 = self.rates(x + h * k3, *args)
                x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return out

    def channels(self, states, road, loads):
        """The 7-post contract's output channels of the run (noise-free)."""
        road_vel = self.road_velocity(road)
        out = {}
        nq = self.nq
        acc = np.array([self.rates(x, r, rv, ld)[nq:] for x, r, rv, ld in zip(states, road, road_vel, loads)])
        body_q = np.array([self.corner_heights(q) for q in states[:, :nq]])
        body_a = np.array([self.corner_heights(a) for a in acc])
        tyre = np.array([self.tyre_force(x, r, rv) for x, r, rv in zip(states, road, road_vel)])
        for i, c in enumerate(CORNERS):
            out[f"damper_{c}_m"] = states[:, 3 + i] - body_q[:, i]
            out[f"tire_load_{c}_N"] = tyre[:, i]
            out[f"hub_acc_{c}_mps2"] = acc[:, 3 + i]
            out[f"body_acc_{c}_mps2"] = body_a[:, i]
        for j, axle in enumerate(("front", "rear")):
            out[f"{axle}_ride_height_m"] = (self.heights(states[:, :3].T, self.axle_x[j], 0.0)
                                            - road[:, 2 * j:2 * j + 2].mean(axis=1))
        return out


# ---- a 7-post record of it, at a DAQ's noise --------------------------------------------------
NOISE = {"m": 20e-6, "N": 3.0, "mps2": 0.05}    # wheel travel and ride heights, tyre loads, accelerations
LOAD_CELL_NOISE_N = 3.0


def channel_noise(channel: str) -> float:
    """The DAQ noise of an output channel, by its unit suffix."""
    return NOISE[channel.rsplit("_", 1)[1]]


def f4_record(params: CarParams, *, rate_hz: float = 500.0, seconds: float = 6.0, seed: int = 7,
              load_cell_noise_N: float = LOAD_CELL_NOISE_N, **truth):
    """Channels of a 7-post run (contract names) of the F4 written out here, from rest under
    its loaders: a random road on the four posts (0.5-20 Hz, 3 mm RMS each: heave, pitch,
    roll and warp all in it), loaders at 900 / 900 / 1300 N with a 2 Hz +-150 N swing, faded
    in over 0.5 s; the outputs with DAQ noise, the loader forces with load-cell noise.
    ``truth``: ``F4Equations`` keywords (a bump stop, a wheel-rate change); ``load_cell_noise_N``:
    the loader channels' noise (default ``LOAD_CELL_NOISE_N``). Returns (time_s, channels)."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    n = int(seconds * rate_hz)
    t = np.arange(n) * dt
    fade = np.clip(t / 0.5, 0.0, 1.0)[:, None]
    spec = np.fft.rfft(rng.standard_normal((n, 4)), axis=0)
    f = np.fft.rfftfreq(n, dt)
    spec[(f < 0.5) | (f > 20.0)] = 0.0
    road = np.fft.irfft(spec, n, axis=0)
    road *= 0.003 / road.std(axis=0) * fade
    loads = np.array([900.0, 900.0, 1300.0]) + 150.0 * np.sin(2 * np.pi * 2.0 * t)[:, None] * fade
    car = F4Equations(params, dt, **truth)
    states = car.run(road, loads, x0=car.static_state(road[0], loads[0]))
    channels = {name: v + channel_noise(name) * rng.standard_normal(n)
                for name, v in car.channels(states, road, loads).items()}
    channels.update({f"post_{c}_m": road[:, i] for i, c in enumerate(CORNERS)})
    channels.update({name: loads[:, j] + load_cell_noise_N * rng.standard_normal(n)
                     for j, name in enumerate(("loader_fl_N", "loader_fr_N", "loader_rear_N"))})
    return t, channels
