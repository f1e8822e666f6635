r"""The per-sample front end every estimator shares: the sequence of one sample, the input checks.

One sample of every method (FM, EKF, SR, CF, NECF, FMQ) is :func:`sample` on the method's flat
vectors with the method's parts: the input checks (:func:`check_inputs`: ranges, \|a\| against g,
dt; the status bits they set are the table of :mod:`fieldahrs.base`), the §3.2 bias filter's step
and eq. (20) (:func:`compensate`), the initialisation at the field attitude (:func:`accel_tilt`,
:func:`tilt_yaw`, :func:`field_attitude`), then the method's prediction and correction, or its
halves :func:`sample_predict` and :func:`sample_update`.  It is the twin of the C kernel's front
end (``fa_sample`` in ``fmu_src/native/filters.c``, the checks ``fa_check_rate`` and
``fa_check_fields`` in ``base.c``), float for float.

Here too: the layout the kernels' flat vectors share (the state offsets, :data:`FM_STATE_SIZE`,
the common parameter header, :data:`FM_PARAM_SIZE`), :data:`LOST`, a sensor without a new sample
(:data:`NO_SAMPLE`, :func:`no_sample`), and the interpreted ``<m>_step_out`` and ``<m>_run`` of
the methods (:func:`sample_step_out`, :func:`sample_run`).  The estimator classes that call them,
their settings and the batch API :func:`~fieldahrs.base.run` are :mod:`fieldahrs.base`, which
this module does not import.
"""
from __future__ import annotations

import math
from collections import namedtuple

from . import _numpy_on_demand, trig
from .gating import _MAG_GATED
from .layout import FM_PARAM as _FP, FM_STATE as _FS, SIZES
from .magbias import bias_lose_track, bias_step_predict, bias_step_update
from .rotation import wrap_angle
from .plausible import plausible
from .stale import stale_fields, stale_gyro
from .status import (ACC_INVALID as _ACC_INVALID, ACC_NORM as _ACC_NORM, ACC_STALE as _ACC_STALE,
                     DT_GAP as _DT_GAP, DT_INVALID as _DT_INVALID, GYRO_INVALID as _GYRO_INVALID,
                     GYRO_STALE as _GYRO_STALE, MAG_DEGENERATE as _MAG_DEGENERATE, MAG_DISTURBED as _MAG_DISTURBED,
                     MAG_INVALID as _MAG_INVALID, MAG_STALE as _MAG_STALE, NOT_INITIALISED as _NOT_INIT,
                     SATURATED as _SAT)

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["field_attitude", "accel_tilt", "tilt_yaw", "check_inputs", "compensate", "no_sample", "NO_SAMPLE", "sample",
           "Front", "PLAIN", "LOST"]


def accel_tilt(au, atan2=trig.atan2, sqrt=math.sqrt):
    r"""Roll and pitch from the normalised specific force, inverting eq. (22),
    :math:`a^u = (S\theta, -S\phi C\theta, -C\phi C\theta)`.  (Pass numpy's functions for arrays.)"""
    ax, ay, az = au
    return atan2(-ay, -az), atan2(ax, sqrt(ay * ay + az * az))


def tilt_yaw(phi, theta, m, declination, sincos=trig.sincos, atan2=trig.atan2, wrap=wrap_angle):
    r"""Tilt-compensated yaw: level the field, :math:`m_h = R_y(\theta)R_x(\phi)\, m`, then
    :math:`\psi = \delta - \mathrm{atan2}(m_{h,y}, m_{h,x})` with
    :math:`\delta = \mathrm{atan2}(m_{g,y}, m_{g,x})` the declination of the reference."""
    mx, my, mz = m
    sf, cf = sincos(phi)
    st, ct = sincos(theta)
    mhx = ct * mx + st * (sf * my + cf * mz)
    mhy = cf * my - sf * mz
    return wrap(declination - atan2(mhy, mhx))


def check_inputs(gx, gy, gz, ax, ay, az, mx, my, mz, dt, gravity, acc_tol, dt_max, gyro_range,
                 acc_range, mag_range):
    r"""Validate one sample (the table of :mod:`fieldahrs.base`); floats in, no side effects.

    Ranges are ``inf`` when not set.  Returns ``(st, dt_ok, g_ok, a_ok, aux, auy, auz, a_norm,
    m_ok)``: the status bits found, whether the sample is processed at all (False: dt <= 0 or
    NaN), whether the gyro, the accelerometer and the raw magnetometer are usable, and the
    normalised specific force :math:`a^u` with :math:`\|a\|` (zeros when unusable).
    """
    st, dt_ok, g_ok = check_rate(gx, gy, gz, dt, dt_max, gyro_range)
    if not dt_ok:
        return st, False, False, False, 0.0, 0.0, 0.0, 0.0, False
    sf, a_ok, aux, auy, auz, n, m_ok = check_fields(ax, ay, az, mx, my, mz, gravity, acc_tol, acc_range, mag_range)
    return st | sf, True, g_ok, a_ok, aux, auy, auz, n, m_ok


def check_rate(gx, gy, gz, dt, dt_max, gyro_range):
    """The step and the gyro of :func:`check_inputs`: ``(st, dt_ok, g_ok)``."""
    st = 0
    if not dt > 0.0 or dt == math.inf:
        if dt == math.inf:
            st = _DT_GAP
        else:
            return _DT_INVALID, False, False
    elif dt > dt_max:
        st = _DT_GAP
    # the squared norm, not the sum: (1e300, -1e300, 0) is no rate either, and |ω|² is what the
    # kernels compute from it
    g_ok = math.isfinite(gx * gx + gy * gy + gz * gz)
    if not g_ok:
        st |= _GYRO_INVALID
    elif max(abs(gx), abs(gy), abs(gz)) >= gyro_range:
        st |= _GYRO_INVALID | _SAT
        g_ok = False
    return st, True, g_ok


def check_fields(ax, ay, az, mx, my, mz, gravity, acc_tol, acc_range, mag_range):
    """The accelerometer and the magnetometer of :func:`check_inputs`: ``(st, a_ok, aux, auy, auz,
    a_norm, m_ok)``."""
    st = 0
    # accelerometer: normalised specific force a^u (notation of §2.1)
    n2 = ax * ax + ay * ay + az * az
    a_ok = False
    aux = auy = auz = n = 0.0
    if not (math.isfinite(n2) and n2 > 1e-24):
        st |= _ACC_INVALID
    elif max(abs(ax), abs(ay), abs(az)) >= acc_range:
        st |= _ACC_INVALID | _SAT
    else:
        n = math.sqrt(n2)
        if abs(n - gravity) > acc_tol * gravity:
            st |= _ACC_NORM
        else:
            aux, auy, auz = ax / n, ay / n, az / n
            a_ok = True
    # magnetometer (raw)
    n2 = mx * mx + my * my + mz * mz
    m_ok = math.isfinite(n2) and n2 > 1e-24
    if not m_ok:
        st |= _MAG_INVALID
    elif max(abs(mx), abs(my), abs(mz)) >= mag_range:
        st |= _MAG_INVALID | _SAT
        m_ok = False
    return st, a_ok, aux, auy, auz, n, m_ok


def as_dt(dt) -> float:
    """The step as a float; anything that is not a number becomes NaN (then ``DT_INVALID``)."""
    try:
        return float(dt)
    except (TypeError, ValueError):
        return math.nan


#: the field of a sensor with no new sample in a step: NaN, which the front-end does not use
NO_SAMPLE = (math.nan, math.nan, math.nan)


def no_sample(status, acc_new, mag_new):
    """The status of steps in which the accelerometer (``acc_new`` false) or the magnetometer had
    no new sample: they were given :data:`NO_SAMPLE`, whose ``ACC_INVALID`` / ``MAG_INVALID`` bit
    is cleared, since a slower sensor between its samples is normal operation, not a fault.
    Scalars or arrays (the masks of :func:`~fieldahrs.base.run`)."""
    return status & ~(np.where(acc_new, 0, _ACC_INVALID) | np.where(mag_new, 0, _MAG_INVALID))


def compensate(mx, my, mz, bx, by, bz, degenerate2):
    r"""Eq. (20), :math:`m = \tilde m - b_m`; ``ok`` is False when :math:`\|m\|^2` < ``degenerate2``."""
    cx, cy, cz = mx - bx, my - by, mz - bz
    return cx * cx + cy * cy + cz * cz >= degenerate2, cx, cy, cz


# ------------------------------------------------------------ the flat vectors of the kernels
# Every kernel's state vector starts with the attitude (roll, pitch, yaw; rad) and keeps its
# "initialised" flag at _INIT; every parameter vector starts with the common header (FM's own
# layout).  The slots are listed, with what each holds, in the kernel's fieldahrs_layout.h
# (fieldahrs.layout reads it): FM_STATE (x, P's upper triangle, initialised, then FM's, EKF's and
# SR's last correction for K, the gates' clocks, the low-passed innovations the std adds, the
# probation after a gate's re-anchor) and FM_PARAM.
_PP, _INIT, _HAS_LAST, _PM, _NROWS = _FS.PP, _FS.INIT, _FS.HAS_LAST, _FS.PM, _FS.NROWS
_ROWS, _TACC, _TMAG, _INNOV, _TPROB = _FS.ROWS, _FS.TACC, _FS.TMAG, _FS.INNOV, _FS.TPROB
FM_STATE_SIZE = SIZES["FM_STATE_SIZE"]
#: a gate clock past any timeout (after an ignored sample)
LOST = 1e300
_Q, _QN, _P0, _RA, _RM, _HOR = _FP.Q, _FP.QN, _FP.P0, _FP.RA, _FP.RM, _FP.HOR
_MGU, _MGH, _DECL = _FP.MGU, _FP.MGH, _FP.DECL
_GRAV, _ATOL, _DTMAX, _RANGES, _COMP, _DEGEN = _FP.GRAV, _FP.ATOL, _FP.DTMAX, _FP.RANGES, _FP.COMP, _FP.DEGEN
_KEEP, _GCHI, _GTO, _MG2, _GSY = _FP.KEEP, _FP.GCHI, _FP.GTO, _FP.MG2, _FP.GSY
FM_PARAM_SIZE = SIZES["FM_PARAM_SIZE"]


def lost_nothing(xs):
    """The ``lost`` part of a method without gates of its own: nothing to do."""


class Front(namedtuple("Front", ("init", "head", "decl", "anorm", "bias_rate", "raw_field", "applied"),
                       defaults=(None, None, None, None))):
    r"""Where a method's vectors keep what :func:`sample` reads, and its optional hooks (None: the
    plain behaviour).  FM, EKF, SR, CF and NECF use :data:`PLAIN`; FMQ its own (``FMQ_FRONT``).

    Fields: ``init``, the index of the initialised flag in the state vector; ``head``, the index of
    gravity in the parameter vector (acc_tol, dt_max, the three ranges, bias compensation and the
    degenerate \|m\|² follow in this order: the header's ``_GRAV`` .. ``_DEGEN``); ``decl``, the
    index of the declination in the parameter vector; ``anorm``, the index in the state vector where
    \|a\| of each usable accelerometer sample is kept (None: not kept); ``bias_rate(xs, prm, gx, gy,
    gz) -> (wx, wy, wz)``, the rate the bias filter turns its field with, when the gyro is usable
    (zeros otherwise; None: the gyro's rate); ``raw_field(xs, prm, gx, gy, gz, mx, my, mz, dt,
    ctx)``, called with each usable raw field with a usable rate, before the bias filter's step;
    ``applied(xs, bs, prm, bprm, gst, bx, by, bz, ctx) -> (bx, by, bz)``, the bias subtracted in
    eq. (20), from the bias filter's estimate and gate bits ``gst`` (None: all of the estimate).
    (A ``collections.namedtuple``: ``typing.NamedTuple`` costs more to import than FM's first step.)"""
    __slots__ = ()


#: the front of the methods on the common parameter header, without hooks
PLAIN = Front(_INIT, _GRAV, _DECL)


def sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, lost, init, gap, predict, hold, correct,
           front=PLAIN, ctx=None):
    r"""One sample of an estimator on its flat vectors: the sequence every method shares (FMQ's too);
    returns the status bits.

    Parameters
    ----------
    xs, bs : vectors
        The method's state vector (its initialised flag at ``front.init``) and the §3.2 bias
        filter's (:mod:`fieldahrs.magbias`).
    prm, bprm : vectors
        The method's parameter vector (the front-end's entries at ``front.head`` and
        ``front.decl``: the common header above, or FMQ's own layout) and the bias filter's.
    gx, gy, gz, ax, ay, az, mx, my, mz, dt : float
        The sample: rate (rad/s), specific force (m/s²), raw field (µT), step (s).
    lost, init, gap, predict, hold, correct : functions
        The method's parts (below).
    front : Front
        Where the vectors keep what the front-end reads, and the optional hooks (:class:`Front`).
    ctx : object
        Passed through to ``correct`` and to the hooks that take it (FMQ: its other vectors).

    Notes
    -----
    The sequence, written here once (the C kernel's ``fa_sample`` in filters.c is its twin, in the
    same order and split the same way, ``fa_sample_predict`` then ``fa_sample_update``):

    1. :func:`check_inputs` (ranges, |a| against g, dt); a sample with an unusable dt is ignored:
       the bias filter loses track (the rotation since is unknown) and ``lost(xs)``; else, with a
       usable accelerometer, ``xs[front.anorm] = |a|`` where the method keeps it;
    2. with bias compensation, the bias filter's step on the rate ``front.bias_rate`` gives (the
       gyro's without it): its prediction (:func:`~fieldahrs.magbias.bias_step_predict`), then,
       after ``front.raw_field`` has seen the raw field, its update
       (:func:`~fieldahrs.magbias.bias_step_update`) and eq. (20), :math:`m = \tilde m - b_m`
       (:func:`compensate`) with :math:`b_m` the estimate, or what ``front.applied`` makes of it; a
       sample the bias filter's gate rejects is not used at all;
    3. not initialised: ``init(xs, prm, φ, θ, ψ)`` at the field attitude (:func:`accel_tilt`,
       :func:`tilt_yaw`) of the first sample with a usable a^u and m; nothing else;
    4. ``dtc = gap(xs, prm, dt)`` after a data gap (dt > dt_max), else ``predict(xs, prm, gx, gy, gz,
       dt)`` with a usable gyro, else ``hold(xs, prm, dt)``: each returns the step the gates'
       clocks advance by;
    5. ``correct(xs, bs, prm, dtc, a_ok, aux, auy, auz, m_ok, mx, my, mz, w2, ctx)`` with the usable
       a^u and field m (flags and values) and :math:`|\omega|^2` (0 without a usable gyro); returns
       its status bits.

    Steps 1 and 2 each come in two parts, one in each half; the order is :func:`sample_predict`'s
    step 1 for the rate and dt (after the stale-gyro test), step 2's prediction and step 4 (the
    method predicts only once initialised), then :func:`sample_update`'s step 1 for the fields
    (after the plausibility and stale-field tests), step 2's update and eq. (20), and step 3 or 5.

    The method's parts are passed as functions (each method's ``<m>_step`` passes its own), so that
    the sequence stands here once.
    """
    pending = sample_predict(xs, bs, prm, bprm, gx, gy, gz, dt, lost, gap, predict, hold, front)
    return sample_update(xs, bs, prm, bprm, pending, ax, ay, az, mx, my, mz, init, correct, front, ctx)


def sample_predict(xs, bs, prm, bprm, gx, gy, gz, dt, lost, gap, predict, hold, front=PLAIN):
    """The prediction half of :func:`sample` (steps 1 for the rate and dt, 2's bias-filter
    prediction, 4): returns what :func:`sample_update` needs of it, ``(st, dt_ok, use_g, gyro (3),
    the bias filter's rate (3), dt, dtc, |ω|²)``.  Split from the correction so that a user can
    call them apart (:meth:`~fieldahrs.base.FlatEstimator.predict`); :func:`sample` is the two
    in turn, as the C kernel's ``fa_sample`` is ``fa_sample_predict`` then ``fa_sample_update``
    (tested bit for bit)."""
    h = front.head
    stale = 0
    if stale_gyro(bs, bprm, gx, gy, gz, dt, prm[h + 2]):      # a stale rate is not used
        gx = gy = gz = math.nan
        stale = _GYRO_STALE
    st, dt_ok, g_ok = check_rate(gx, gy, gz, dt, prm[h + 2], prm[h + 3])
    st |= stale
    comp = prm[h + 6] != 0.0
    if not dt_ok:
        if comp:
            bias_lose_track(bs)
        lost(xs)
        return st | (0 if xs[front.init] != 0.0 else _NOT_INIT), False, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, dt, \
            0.0, 0.0
    use_g = g_ok and not st & _DT_GAP
    wx, wy, wz = gx, gy, gz
    if comp:
        if front.bias_rate is not None:
            wx, wy, wz = front.bias_rate(xs, prm, gx, gy, gz) if use_g else (0.0, 0.0, 0.0)
        bias_step_predict(bs, bprm, use_g, wx, wy, wz, dt)
    dtc = 0.0
    if xs[front.init] != 0.0:
        if st & _DT_GAP:
            dtc = gap(xs, prm, dt)
        elif g_ok:
            dtc = predict(xs, prm, gx, gy, gz, dt)
        else:
            dtc = hold(xs, prm, dt)
    w2 = gx * gx + gy * gy + gz * gz if g_ok else 0.0
    return st, True, use_g, gx, gy, gz, wx, wy, wz, dt, dtc, w2


def sample_update(xs, bs, prm, bprm, pending, ax, ay, az, mx, my, mz, init, correct, front=PLAIN, ctx=None):
    """The correction half of :func:`sample` (steps 1 for the fields, 2's bias-filter update and
    eq. 20, 3, 5) after :func:`sample_predict`, whose result is ``pending``; returns the status."""
    st, dt_ok, use_g, gx, gy, gz, wx, wy, wz, dt, dtc, w2 = pending
    if not dt_ok:                      # an ignored sample: the fields are not looked at
        return st
    h = front.head
    st |= plausible(bs, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, prm[h + 2])   # units and wiring
    a_stale, m_stale = stale_fields(bs, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, prm[h + 2])
    if a_stale:                        # a stale field is not used
        ax = ay = az = math.nan
        st |= _ACC_STALE
    if m_stale:
        mx = my = mz = math.nan
        st |= _MAG_STALE
    sf, a_ok, aux, auy, auz, an, m_ok = check_fields(ax, ay, az, mx, my, mz, prm[h], prm[h + 1], prm[h + 4],
                                                     prm[h + 5])
    st |= sf
    if a_ok and front.anorm is not None:
        xs[front.anorm] = an
    # magnetometer, bias compensated m = m̃ - b_m (eq. 20)
    mc_ok = m_ok
    cx, cy, cz = mx, my, mz
    if prm[h + 6] != 0.0:
        if front.raw_field is not None and use_g and m_ok:
            front.raw_field(xs, prm, gx, gy, gz, mx, my, mz, dt, ctx)
        bx, by, bz, gst = bias_step_update(bs, bprm, m_ok, mx, my, mz, dt, wx, wy, wz)
        st |= gst
        if gst & (_MAG_GATED | _MAG_DISTURBED):   # implausible to the bias filter: not used at all
            mc_ok = m_ok = False
        if m_ok:
            if front.applied is not None:
                bx, by, bz = front.applied(xs, bs, prm, bprm, gst, bx, by, bz, ctx)
            mc_ok, cx, cy, cz = compensate(mx, my, mz, bx, by, bz, prm[h + 7])
            if not mc_ok:
                st |= _MAG_DEGENERATE
    if xs[front.init] == 0.0:
        if a_ok and mc_ok:
            phi, theta = accel_tilt((aux, auy, auz))
            init(xs, prm, phi, theta, tilt_yaw(phi, theta, (cx, cy, cz), prm[front.decl]))
        else:
            st |= _NOT_INIT
        return st
    return st | correct(xs, bs, prm, dtc, a_ok, aux, auy, auz, mc_ok, cx, cy, cz, w2, ctx)

def field_attitude(au, m, declination: float):
    """Euler angles from the field measurements (the EKF, CF and SR 'measured attitude'):
    :func:`accel_tilt` then :func:`tilt_yaw`.  ``m=None`` gives yaw ``None``.

    Parameters
    ----------
    au : (3,)
        Unit specific force a^u (level and at rest: (0, 0, -1)).
    m : (3,) or None
        Magnetic field in the body frame, µT (bias compensated).
    declination : float
        Added to the magnetic heading, rad.

    Returns
    -------
    (roll, pitch, yaw) : floats, rad (yaw None without m)

    Examples
    --------
    >>> import math
    >>> from fieldahrs.front import field_attitude
    >>> field_attitude((0.0, 0.0, -1.0), (0.0, -30.0, 40.0), 0.0)[2] == math.pi / 2   # north on the left: heading east
    True
    >>> s = math.sin(0.1)                                     # nose 0.1 rad up
    >>> [round(v, 12) + 0.0 for v in field_attitude((s, 0.0, -math.cos(0.1)), None, 0.0)[:2]]
    [0.0, 0.1]
    """
    phi, theta = accel_tilt(au)
    return phi, theta, (None if m is None else tilt_yaw(phi, theta, m, declination))


def sample_step_out(step, outputs, xs, bs, prm, bprm, u, dt, out):
    """``step`` on the 9 inputs ``u`` (gyro, acc, mag), then ``outputs``; returns the status (the
    interpreted ``<m>_step_out`` of the methods)."""
    st = step(xs, bs, prm, bprm, u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8], dt)
    outputs(xs, bs, prm, out)
    return st


def sample_run(step, outputs, xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
    """``step`` over N samples (arrays (N, 3) and dts (N,)), the 13 ``outputs`` of each into the
    output arrays (the interpreted ``<m>_run`` of the methods)."""
    out = [0.0] * 13
    for k, (g, a, m, d) in enumerate(zip(gyro.tolist(), acc.tolist(), mag.tolist(), dts.tolist())):
        status[k] = step(xs, bs, prm, bprm, g[0], g[1], g[2], a[0], a[1], a[2], m[0], m[1], m[2], d)
        outputs(xs, bs, prm, out)
        euler[k] = out[0:3]
        quat[k] = out[3:7]
        bias[k] = out[7:10]
        std[k] = out[10:13]
