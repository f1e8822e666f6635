"""Kinematic UUV motion (ground truth) for the paper's test-tank experiments.

A mission is a list of segments, each with smooth, bounded profiles:

* :class:`Move` — surge along the heading over a straight line or a circular arc, with a
  raised-cosine speed ramp at both ends (bounded acceleration, zero speed at the ends);
* :class:`Turn` — turn in place by an angle, yaw rate :math:`\\dot\\psi = (\\Delta/T)(1-\\cos 2\\pi\\tau/T)`
  (zero at both ends, at most :math:`2\\Delta/T`);
* :class:`Hold` — stay still.

Everything is analytic in time: heading, arc length, NED position, velocity and acceleration.
On top of the horizontal motion the body sways in roll and pitch (sums of sinusoids, as a
small ROV does), so the attitude is :math:`x(t) = (\\phi(t), \\theta(t), \\psi(t))` with analytic
Euler rates; the body rate is :math:`\\omega = E(x)\\dot x` (:func:`fieldahrs.rotation.body_rates_matrix`).

Segment durations are whole numbers of samples.  A path traced back in reverse is then sampled
at mirrored instants, so a back-and-forth mission that ends at its start dead-reckons back to
the origin to rounding error.

Scenarios named after the paper (§4): :func:`exp1_circle`, :func:`exp2_circle`,
:func:`exp2_rectangle`, plus :func:`static` and :func:`from_csv` for a user's own trajectory.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

import numpy as np

from ..rotation import euler_to_quat_array, wrap_angle_array

__all__ = ["Trajectory", "Sway", "Move", "Turn", "Hold", "mission", "exp1_circle", "exp2_circle",
           "exp2_rectangle", "static", "from_csv", "SCENARIOS", "scenario"]


@dataclass
class Trajectory:
    """Ground truth sampled at ``rate``; arrays have N rows."""
    t: np.ndarray          #: (N,) s
    euler: np.ndarray      #: (N,3) roll, pitch, yaw, rad
    quat: np.ndarray       #: (N,4) body -> NED
    omega: np.ndarray      #: (N,3) body angular rate, rad/s
    pos: np.ndarray        #: (N,3) NED position, m
    vel: np.ndarray        #: (N,3) NED velocity, m/s
    acc: np.ndarray        #: (N,3) NED acceleration, m/s²
    rate: float            #: Hz
    name: str = ""
    info: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        return 1.0 / self.rate

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def path_length(self) -> float:
        """Distance travelled: the integral of the speed (trapezoid rule), m."""
        s = np.linalg.norm(self.vel, axis=1)
        return float(np.sum(0.5 * (s[1:] + s[:-1])) * self.dt)

    def __len__(self):
        return len(self.t)


@dataclass
class Sway:
    """Roll and pitch sway: sums of sinusoids (amplitude rad, frequency Hz, phase rad)."""
    roll: tuple = ((math.radians(1.2), 0.11, 0.3), (math.radians(0.5), 0.37, 1.1))
    pitch: tuple = ((math.radians(0.8), 0.07, 2.0), (math.radians(0.4), 0.29, 0.4))

    def eval(self, t):
        def s(terms, d):
            out = np.zeros_like(t)
            for a, f, p in terms:
                w = 2 * math.pi * f
                out += a * (np.sin(w * t + p) if d == 0 else w * np.cos(w * t + p))
            return out
        return s(self.roll, 0), s(self.roll, 1), s(self.pitch, 0), s(self.pitch, 1)


NO_SWAY = Sway(roll=(), pitch=())


def _check(name, value, positive=True, allow_zero=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or (positive and (v < 0 or (v == 0 and not allow_zero))):
        raise ValueError(f"{name} must be a {'positive ' if positive else ''}finite number, got {value!r}")
    return v


@dataclass
class Move:
    """Surge over ``length`` m at mean moving speed ``speed`` m/s along a straight line
    (``radius=inf``) or an arc turning right (``turn=+1``) or left (``turn=-1``).

    Speed ramps up and down with raised cosines of ``ramp`` s; the duration is
    length/speed (so ``speed`` is the mean speed while moving) rounded to whole samples.
    """
    length: float
    speed: float
    radius: float = math.inf
    turn: int = 1
    ramp: float = 4.0


@dataclass
class Turn:
    """Turn in place by ``angle`` rad (positive = to the right) over ``duration`` s."""
    angle: float
    duration: float


@dataclass
class Hold:
    duration: float


def _n_samples(duration, rate):
    return max(1, int(round(duration * rate)))


def mission(segments, rate=100.0, sway: Sway | None = None, name="mission", yaw0=0.0, depth=0.0,
            info=None) -> Trajectory:
    """Sample a list of :class:`Move`, :class:`Turn`, :class:`Hold` segments."""
    rate = _check("rate", rate)
    dt = 1.0 / rate
    sway = Sway() if sway is None else sway
    # per-segment sample counts
    plan = []
    for i, seg in enumerate(segments):
        if isinstance(seg, Move):
            L = _check(f"segment {i} length", seg.length)
            v = _check(f"segment {i} speed", seg.speed)
            ramp = _check(f"segment {i} ramp", seg.ramp, allow_zero=True)
            if seg.turn not in (1, -1):
                raise ValueError(f"segment {i} turn must be +1 or -1, got {seg.turn!r}")
            R = float(seg.radius)
            if not R > 0:
                raise ValueError(f"segment {i} radius must be positive (inf for a straight line), got {seg.radius!r}")
            n = _n_samples(L / v, rate)
            T = n * dt
            ramp = min(ramp, 0.5 * T)
            plan.append(("move", n, (L, R, seg.turn, ramp)))
        elif isinstance(seg, Turn):
            n = _n_samples(_check(f"segment {i} duration", seg.duration), rate)
            plan.append(("turn", n, (_check(f"segment {i} angle", seg.angle, positive=False),)))
        elif isinstance(seg, Hold):
            plan.append(("hold", _n_samples(_check(f"segment {i} duration", seg.duration), rate), ()))
        else:
            raise ValueError(f"segment {i} must be a Move, Turn or Hold, got {seg!r}")
    N = sum(p[1] for p in plan) + 1
    t = np.arange(N) * dt
    psi = np.empty(N)
    dpsi = np.zeros(N)
    pos = np.zeros((N, 3))
    vel = np.zeros((N, 3))
    acc = np.zeros((N, 3))
    k0 = 0
    p0 = np.array([0.0, 0.0, depth])
    y0 = float(yaw0)
    for kind, n, par in plan:
        T = n * dt
        tau = np.arange(n + 1) * dt            # includes the end sample (overwritten next)
        sl = slice(k0, k0 + n + 1)
        if kind == "move":
            L, R, turn, Tr = par
            vc = L / (T - Tr) if T > Tr else 2 * L / T
            s, sd, sdd = _speed_profile(tau, T, Tr, vc)
            if math.isinf(R):
                y, yd = np.full_like(tau, y0), np.zeros_like(tau)
                c, sn = math.cos(y0), math.sin(y0)
                pos[sl, 0] = p0[0] + s * c
                pos[sl, 1] = p0[1] + s * sn
            else:
                y = y0 + turn * s / R
                yd = turn * sd / R
                cx = p0[0] + turn * R * -math.sin(y0)
                cy = p0[1] + turn * R * math.cos(y0)
                pos[sl, 0] = cx + turn * R * np.sin(y)
                pos[sl, 1] = cy - turn * R * np.cos(y)
            cy_, sy_ = np.cos(y), np.sin(y)
            vel[sl, 0], vel[sl, 1] = sd * cy_, sd * sy_
            acc[sl, 0] = sdd * cy_ - sd * yd * sy_
            acc[sl, 1] = sdd * sy_ + sd * yd * cy_
            pos[sl, 2] = p0[2]
            psi[sl], dpsi[sl] = y, yd
        elif kind == "turn":
            (ang,) = par
            u = tau / T
            psi[sl] = y0 + ang * (u - np.sin(2 * math.pi * u) / (2 * math.pi))
            dpsi[sl] = ang / T * (1 - np.cos(2 * math.pi * u))
            pos[sl] = p0
            vel[sl] = 0.0
            acc[sl] = 0.0
        else:
            psi[sl], dpsi[sl] = y0, 0.0
            pos[sl] = p0
            vel[sl] = 0.0
            acc[sl] = 0.0
        k0 += n
        p0 = pos[k0].copy()
        y0 = float(psi[k0])
    phi, dphi, theta, dtheta = sway.eval(t)
    euler = np.column_stack([phi, theta, wrap_angle_array(psi)])
    # ω = E(x) ẋ
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    omega = np.column_stack([dphi - st * dpsi, cf * dtheta + sf * ct * dpsi, -sf * dtheta + cf * ct * dpsi])
    return Trajectory(t, euler, euler_to_quat_array(euler), omega, pos, vel, acc, rate, name, dict(info or {}))


def _speed_profile(tau, T, Tr, vc):
    """Arc length s, speed s' and acceleration s'' of the ramped profile on [0, T]."""
    s = np.empty_like(tau)
    sd = np.empty_like(tau)
    sdd = np.empty_like(tau)
    if Tr <= 0:
        return vc * tau, np.full_like(tau, vc), np.zeros_like(tau)
    up = tau < Tr
    down = tau > T - Tr
    mid = ~(up | down)
    a = math.pi / Tr
    u = tau[up]
    s[up] = vc * (u / 2 - np.sin(a * u) / (2 * a))
    sd[up] = vc * (1 - np.cos(a * u)) / 2
    sdd[up] = vc * a * np.sin(a * u) / 2
    s_ramp = vc * Tr / 2
    s[mid] = s_ramp + vc * (tau[mid] - Tr)
    sd[mid] = vc
    sdd[mid] = 0.0
    u = T - tau[down]
    L = vc * (T - Tr)
    s[down] = L - vc * (u / 2 - np.sin(a * u) / (2 * a))
    sd[down] = vc * (1 - np.cos(a * u)) / 2
    sdd[down] = -vc * a * np.sin(a * u) / 2
    return s, sd, sdd


def _back_and_forth(lap, laps, turn_duration, final_hold=5.0):
    """Lap, turn around in place, the same lap traced in reverse, turn around, ... (``laps`` legs)."""
    rev = _reverse(lap)
    segs = [Hold(final_hold)]
    for i in range(laps):
        segs += lap if i % 2 == 0 else rev
        if i < laps - 1:
            segs.append(Turn(math.pi if i % 2 == 0 else -math.pi, turn_duration))
    segs.append(Hold(final_hold))
    return segs


def _reverse(segs):
    out = []
    for s in reversed(segs):
        if isinstance(s, Move):
            out.append(Move(s.length, s.speed, s.radius, -s.turn, s.ramp))
        elif isinstance(s, Turn):
            out.append(Turn(-s.angle, s.duration))
        else:
            out.append(s)
    return out


def exp1_circle(rate=100.0, duration=2060.0, length=264.0, speed=0.21, radius=2.0, sway=None) -> Trajectory:
    """Experiment 1: circles in the 5.5 m Gwangju pool, turning in place after each circle and
    tracing it back in the reverse direction; 34 min 20 s, 264 m, 0.21 m/s when moving."""
    speed = _check("speed", speed)
    radius = _check("radius", radius)
    circ = 2 * math.pi * radius
    laps = max(1, int(round(_check("length", length) / circ)))
    t_move = laps * circ / speed
    t_turns = _check("duration", duration) - t_move - 10.0
    if t_turns <= 0 or laps < 2:
        raise ValueError(f"duration {duration} s is too short for {laps} circles at {speed} m/s")
    lap = [Move(circ, speed, radius, +1)]
    return mission(_back_and_forth(lap, laps, t_turns / (laps - 1)), rate, sway, "exp1_circle",
                   info={"laps": laps, "radius": radius})


def exp2_circle(rate=100.0, length=282.7, speed=0.2, radius=2.25, turn_duration=30.0, sway=None) -> Trajectory:
    """Experiment 2, circular trajectory (Daejeon pool): back-and-forth laps ending at the origin,
    282.7 m in total."""
    circ = 2 * math.pi * _check("radius", radius)
    laps = 2 * max(1, int(round(_check("length", length) / circ / 2)))
    lap = [Move(circ, _check("speed", speed), radius, +1)]
    return mission(_back_and_forth(lap, laps, _check("turn_duration", turn_duration)), rate, sway,
                   "exp2_circle", info={"laps": laps, "radius": radius})


def exp2_rectangle(rate=100.0, length=100.8, speed=0.2, size=(4.2, 2.1), corner_duration=12.0,
                   turn_duration=30.0, sway=None) -> Trajectory:
    """Experiment 2, rectangular trajectory: back-and-forth laps of a ``size`` rectangle with
    turns in place at the corners, ending at the origin, 100.8 m in total."""
    a, b = (_check("size", s) for s in size)
    per = 2 * (a + b)
    laps = 2 * max(1, int(round(_check("length", length) / per / 2)))
    v = _check("speed", speed)
    cd = _check("corner_duration", corner_duration)
    lap = [Move(a, v), Turn(math.pi / 2, cd), Move(b, v), Turn(math.pi / 2, cd), Move(a, v),
           Turn(math.pi / 2, cd), Move(b, v)]
    return mission(_back_and_forth(lap, laps, _check("turn_duration", turn_duration)), rate, sway,
                   "exp2_rectangle", info={"laps": laps, "size": (a, b)})


def static(duration=600.0, rate=100.0, yaw=0.0, sway=None) -> Trajectory:
    """Stationary vehicle (swaying unless ``sway=NO_SWAY``)."""
    return mission([Hold(_check("duration", duration))], rate, sway, "static", yaw0=yaw)


_CSV_COLUMNS = ("t", "roll", "pitch", "yaw", "vn", "ve", "vd")


def from_csv(path, rate=100.0) -> Trajectory:
    """A user's trajectory: CSV with header ``t, roll, pitch, yaw, vn, ve, vd`` (s, rad, m/s).

    The columns are interpolated with cubic splines (yaw unwrapped) and resampled at
    ``rate``; body rates come from the spline derivatives (ω = E(x)ẋ), accelerations from the
    velocity spline, positions from its integral (starting at the origin).
    """
    try:
        from scipy.interpolate import CubicSpline
    except ImportError:
        raise ValueError("a trajectory from a CSV file needs scipy (pip install scipy) for its splines; "
                         "the built-in scenarios need numpy only") from None
    rate = _check("rate", rate)
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as e:
        raise ValueError(f"cannot read trajectory CSV {path}: {e}") from None
    if not rows:
        raise ValueError(f"trajectory CSV {path} is empty")
    header = [h.strip().lower() for h in rows[0]]
    missing = [c for c in _CSV_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"trajectory CSV {path} lacks column(s) {', '.join(missing)}; "
                         f"needs {', '.join(_CSV_COLUMNS)}")
    idx = [header.index(c) for c in _CSV_COLUMNS]
    data = []
    for ln, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        vals = []
        for c, i in zip(_CSV_COLUMNS, idx):
            try:
                v = float(row[i])
            except (IndexError, ValueError):
                raise ValueError(f"trajectory CSV {path} line {ln}: column {c!r} is not a number "
                                 f"({row[i] if i < len(row) else 'missing'!r})") from None
            if not math.isfinite(v):
                raise ValueError(f"trajectory CSV {path} line {ln}: column {c!r} is not finite")
            vals.append(v)
        data.append(vals)
    if len(data) < 4:
        raise ValueError(f"trajectory CSV {path} needs at least 4 rows, has {len(data)}")
    d = np.array(data)
    tt = d[:, 0]
    if np.any(np.diff(tt) <= 0):
        bad = int(np.argmax(np.diff(tt) <= 0)) + 3
        raise ValueError(f"trajectory CSV {path}: column 't' must increase strictly (line {bad})")
    if np.any(np.abs(d[:, 2]) >= math.pi / 2):
        raise ValueError(f"trajectory CSV {path}: column 'pitch' must stay within (-pi/2, pi/2) rad")
    ang = np.column_stack([np.unwrap(d[:, 1]), d[:, 2], np.unwrap(d[:, 3])])
    sa = CubicSpline(tt, ang)
    sv = CubicSpline(tt, d[:, 4:7])
    n = int(math.floor((tt[-1] - tt[0]) * rate + 1e-9)) + 1
    t = tt[0] + np.arange(n) / rate
    e, ed = sa(t), sa(t, 1)
    phi, theta = e[:, 0], e[:, 1]
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    omega = np.column_stack([ed[:, 0] - st * ed[:, 2], cf * ed[:, 1] + sf * ct * ed[:, 2],
                             -sf * ed[:, 1] + cf * ct * ed[:, 2]])
    pos = sv.antiderivative()(t) - sv.antiderivative()(tt[0])
    euler = np.column_stack([wrap_angle_array(phi), theta, wrap_angle_array(e[:, 2])])
    return Trajectory(t - tt[0], euler, euler_to_quat_array(euler), omega, pos, sv(t), sv(t, 1), rate,
                      "csv", {"path": str(path)})


SCENARIOS = {"exp1_circle": exp1_circle, "exp2_circle": exp2_circle, "exp2_rectangle": exp2_rectangle,
             "static": static}


def scenario(name: str, **kw) -> Trajectory:
    """A named scenario (:data:`SCENARIOS`) or a path to a trajectory CSV."""
    if name in SCENARIOS:
        return SCENARIOS[name](**kw)
    if str(name).lower().endswith(".csv"):
        return from_csv(name, **kw)
    raise ValueError(f"unknown scenario {name!r}; choose one of {', '.join(SCENARIOS)} or a .csv path")
