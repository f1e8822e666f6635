r"""Stale sensors: a vector repeated bit for bit while the others say the body moves.

A live sensor has noise: its samples are never the same number for long (on the BROAD recordings
the longest run of equal samples is 8, 28 ms, for the magnetometer, 5 for the gyro and the
accelerometer).  A vector that repeats for ``stale_time`` seconds is *stale* (frozen: a bus or
driver that repeats its last value, a stuck sensor) when the other sensors show a motion it
should have seen:

* the accelerometer or the magnetometer, when the gyro says the body turned them by more than
  ``stale_angle`` while they repeated: :math:`\int |\omega \times \hat v|\,dt > \theta`, with
  :math:`\hat v` the repeated vector's direction (a rotation about :math:`\hat v` itself does not
  change it);
* the gyro, when the field no longer points where the repeated rate turns it: the raw field at
  the start of the repetition, turned by the repeated rate,
  :math:`u \leftarrow u - (\omega \times u)\,\Delta t`, differs from the measured one by more than
  2 ``stale_angle``.  The prediction is anchored again on the measured field after each
  8 ``stale_angle`` (40°) of its turn: the hard iron b in the raw field turns with the body, not
  with the world, and adds at most about :math:`0.7\,|b|/|m|` rad in a window.  A gyro that
  repeats the true rate of a steady turn, as an ideal simulated sensor does, is therefore not stale
  while the hard iron is below about a quarter of the field (the raw field is used, not the
  compensated one, so that the bias filter's early, possibly wild, estimate cannot make it so); nor
  is any sensor of a body at rest.

Each sensor is judged by live witnesses only: the turn of a repeated field counts while the gyro
itself changes, and a repeated rate is tested against the field only where the field changes.  So
an ideal simulation whose sensors are all constant (a body at rest, with or without a constant gyro
bias) has nothing stale, and neither does a bus that freezes all three at once (nothing then says
which one is right; the innovation gates are what guard that case).

A stale sensor's sample is not used (as a NaN: ``GYRO_INVALID`` etc.), with its own bit
``GYRO_STALE``, ``ACC_STALE`` or ``MAG_STALE``, until its value changes.  ``stale_time = 0``
turns the detector off.  A sample with an unusable step changes nothing here; after a data gap
(dt > dt_max) every repetition starts again.

The detector keeps its state after the §3.2 bias filter's in the bias filter's state vector
(every method has one, used or not), from :data:`STALE_BASE`, and its parameters after the bias
filter's in the bias filter's parameter vector, from :data:`STALE_PARAM_BASE`.  C twin:
``stale.c`` (``fa_stale_gyro``, ``fa_stale_fields``).
"""
from __future__ import annotations

import math

from .layout import STALE_PARAM as _STP, STALE_STATE as _ST

from .trig import sincos

__all__ = ["STALE_BASE", "STALE_STATE_SIZE", "STALE_PARAM_BASE", "STALE_PARAM_SIZE", "STALE_TIME", "STALE_ANGLE",
           "stale_gyro", "stale_fields", "stale_params"]

#: defaults: repeated for a quarter of a second while the body turned it by 5°
STALE_TIME = 0.25
STALE_ANGLE = math.radians(5.0)

#: where the detector's state starts in the bias filter's state vector: the size of the bias
#: filter's own part.  Its state (fieldahrs_layout.h's STALE_STATE): the last gyro, accelerometer
#: and magnetometer samples (3 each), the time each has repeated (s), the turn the gyro saw while
#: the accelerometer and the magnetometer repeated (rad), the field predicted with the repeating
#: gyro (3), the three stale flags (1: stale; the gyro's 0.5: its field went astray, stale_time
#: not yet reached), the turn (rad) of that prediction since it was last anchored, the hard-iron
#: estimate when the gyro's and when the magnetometer's repetition began (3 each)
STALE_BASE = _ST.base
_LG, _LA, _LM, _TG, _TA, _TM, _RA, _RM = _ST.LG, _ST.LA, _ST.LM, _ST.TG, _ST.TA, _ST.TM, _ST.RA, _ST.RM
_U, _FG, _FA, _FM, _RU, _BG, _BM = _ST.U, _ST.FG, _ST.FA, _ST.FM, _ST.RU, _ST.BG, _ST.BM
STALE_STATE_SIZE = _ST.size
#: where the detector's parameters start in the bias filter's parameter vector (its own count):
#: stale_time (s), stale_angle (rad), cos²(2 stale_angle) (the gyro's test)
STALE_PARAM_BASE = _STP.base
_PT, _PA, _PC2 = _STP.PT, _STP.PA, _STP.PC2
STALE_PARAM_SIZE = _STP.size


def stale_params(p, stale_time, stale_angle):
    """Write the detector's parameters into the bias filter's parameter vector ``p`` (the cosine
    by the kernel's own :func:`~fieldahrs.trig.sincos`, as the C twin)."""
    c = sincos(2.0 * stale_angle)[1]
    p[_PT], p[_PA], p[_PC2] = stale_time, stale_angle, c * c


def _apart(ux, uy, uz, vx, vy, vz, c2):
    """The angle between u and v exceeds the one whose squared cosine is ``c2`` (< 90°); False
    when either is zero (the state before any sample) or not finite."""
    d = ux * vx + uy * vy + uz * vz
    return d < 0.0 or d * d < c2 * (ux * ux + uy * uy + uz * uz) * (vx * vx + vy * vy + vz * vz)


def stale_gyro(a, p, gx, gy, gz, dt, dt_max) -> bool:
    """The gyro's part (before the prediction): whether the rate (rad/s) is stale.  ``a`` is the
    bias filter's state vector, ``p`` its parameter vector."""
    if not p[_PT] > 0.0 or not dt > 0.0:
        return False
    if not dt <= dt_max:
        # a gap (the fields' part restarts their repetitions too): everything starts again
        a[_LG], a[_LG + 1], a[_LG + 2] = gx, gy, gz
        a[_TG] = a[_FG] = 0.0
        return False
    if gx == a[_LG] and gy == a[_LG + 1] and gz == a[_LG + 2]:
        if a[_TG] == 0.0:
            _keep_bias(a, _BG)
        elif a[_FG] == 0.0 and a[_TM] == 0.0 and _apart(a[_U], a[_U + 1], a[_U + 2], a[_LM], a[_LM + 1],
                                                         a[_LM + 2], p[_PC2]):
            # the field of the sample before, a new one, went elsewhere than this rate turns it
            a[_FG] = 0.5
        if a[_TG] == 0.0 or a[_RU] >= 8.0 * p[_PA]:
            # anchored on the raw field of the sample before: at the repetition's start, and again
            # after each 8 stale_angle of predicted turn (the hard iron in the raw field turns with
            # the body, not with the world, and would build up)
            a[_U], a[_U + 1], a[_U + 2] = a[_LM], a[_LM + 1], a[_LM + 2]
            a[_RU] = 0.0
        a[_TG] = a[_TG] + dt
        a[_RU] = a[_RU] + math.sqrt(gx * gx + gy * gy + gz * gz) * dt
        turn_seen(a, _U, gx, gy, gz, dt)
        if a[_FG] == 0.5 and a[_TG] >= p[_PT]:
            a[_FG] = 1.0
            _restore_bias(a, _BG)
    else:
        a[_LG], a[_LG + 1], a[_LG + 2] = gx, gy, gz
        a[_TG] = a[_FG] = 0.0
    return a[_FG] == 1.0


def turn_seen(a, k, wx, wy, wz, dt):
    r"""A world-fixed direction at ``a[k..k+2]`` as the body sees it after turning at ω (rad/s) for
    dt: :math:`u \leftarrow u - (\omega \times u)\,\Delta t` (first order)."""
    ux, uy, uz = a[k], a[k + 1], a[k + 2]
    a[k] = ux - (wy * uz - wz * uy) * dt
    a[k + 1] = uy - (wz * ux - wx * uz) * dt
    a[k + 2] = uz - (wx * uy - wy * ux) * dt


def _keep_bias(a, k):
    """The hard-iron estimate as a repetition begins, kept: what the samples before it taught."""
    a[k], a[k + 1], a[k + 2] = a[3], a[4], a[5]


def _restore_bias(a, k):
    """A repetition turned out stale: the hard-iron estimate back to what it was when it began
    (what the stale samples taught the §3.2 filter before they were found out is forgotten; its
    field state and covariance go on)."""
    a[3], a[4], a[5] = a[k], a[k + 1], a[k + 2]


def _turned(a, t, r, last, gx, gy, gz, dt):
    """One field's repetition: its time and the turn across it (rad) advanced by this sample; the
    turn counts only while the gyro itself is live (its rate changed on this sample)."""
    vx, vy, vz = a[last], a[last + 1], a[last + 2]
    a[t] = a[t] + dt
    cx, cy, cz = gy * vz - gz * vy, gz * vx - gx * vz, gx * vy - gy * vx
    n2 = vx * vx + vy * vy + vz * vz
    if a[_TG] == 0.0 and n2 > 0.0:     # a live (changing) rate; a zero vector turns with nothing
        w = math.sqrt((cx * cx + cy * cy + cz * cz) / n2)
        if w == w:             # the rate is usable (not NaN)
            a[r] = a[r] + w * dt


def stale_fields(a, p, gx, gy, gz, ax, ay, az, mx, my, mz, dt, dt_max):
    """The fields' part (before their checks): ``(acc stale, mag stale)``; ``gx, gy, gz`` the rate
    as the prediction used it (NaN when it was not usable)."""
    if not p[_PT] > 0.0 or not dt > 0.0:
        return False, False
    if not dt <= dt_max:
        a[_LA], a[_LA + 1], a[_LA + 2] = ax, ay, az
        a[_LM], a[_LM + 1], a[_LM + 2] = mx, my, mz
        a[_TA] = a[_TM] = a[_RA] = a[_RM] = a[_FA] = a[_FM] = 0.0
        return False, False
    T = p[_PT]
    # a field with a NaN component is no sample (a slower sensor between its samples, a dropout):
    # the repetition of the last one goes on (its time and turn advance) but is judged only on a
    # sample, so that a sensor stuck at one value is found whatever its rate
    a_none = ax != ax or ay != ay or az != az
    if a_none or (ax == a[_LA] and ay == a[_LA + 1] and az == a[_LA + 2]):
        _turned(a, _TA, _RA, _LA, gx, gy, gz, dt)
        if not a_none and a[_TA] >= T and a[_RA] > p[_PA]:
            a[_FA] = 1.0
    else:
        a[_LA], a[_LA + 1], a[_LA + 2] = ax, ay, az
        a[_TA] = a[_RA] = a[_FA] = 0.0
    m_none = mx != mx or my != my or mz != mz
    if m_none or (mx == a[_LM] and my == a[_LM + 1] and mz == a[_LM + 2]):
        if a[_TM] == 0.0:
            _keep_bias(a, _BM)
        _turned(a, _TM, _RM, _LM, gx, gy, gz, dt)
        if not m_none and a[_FM] == 0.0 and a[_TM] >= T and a[_RM] > p[_PA]:
            a[_FM] = 1.0
            _restore_bias(a, _BM)
    else:
        a[_LM], a[_LM + 1], a[_LM + 2] = mx, my, mz
        a[_TM] = a[_RM] = a[_FM] = 0.0
    return a[_FA] != 0.0, a[_FM] != 0.0
