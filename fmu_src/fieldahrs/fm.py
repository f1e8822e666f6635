"""The FM (field measurement) method, Ko et al. 2019 §3.

An EKF on the Euler angles x = (φ, θ, ψ):

* prediction from the gyro, eqs. (3)-(10) (:mod:`fieldahrs.euler`);
* optional magnetometer bias estimation and compensation, eqs. (11)-(20)
  (:mod:`fieldahrs.magbias`);
* measurement z = (a^u, m^u): the normalised specific force and the normalised
  bias-compensated magnetic field, used as vectors, not converted to angles,
  eqs. (21)-(29), with the analytic Jacobian of eqs. (30)-(42);
* correction, eqs. (43)-(45) (information form, see :mod:`fieldahrs.euler`);
* optionally only the horizontal magnetic component, eqs. (46)-(49);
* beyond the paper (``gate``, on by default): each vector measurement's normalised innovation
  squared with the filter's own :math:`S = HP^-H^T + R` is tested against a chi-square bound and a
  sample beyond it is not used (:mod:`fieldahrs.gating`; ``gate=False`` is the paper's filter).

The measurement-model functions take the sines and cosines of the angles and the unit
reference field and use only arithmetic, so the same code serves the per-sample filter
(floats), the public array versions :func:`h` and :func:`H` and the linear analysis.

One sample of the whole method is :func:`fm_step`, a function of a state vector, a parameter
vector and the inputs.  The :class:`FM` class and the FMU run its C twin (:mod:`fieldahrs.native`)
where the kernel is built, the interpreted function otherwise, with the same results; the batch
engine (:mod:`fieldahrs.batch`) runs the kernel's lanes over many runs.
"""
from __future__ import annotations

import math

import numpy as np

from .base import (_DT_GAP, _MAG_DEGENERATE, _NOT_INIT, BatchResult, accel_tilt, as_dt, check_inputs,
                   compensate, tilt_yaw)
from .euler import (EulerFilter, finish, hold_covariance, information_update, initial_state, predict,
                    prior_covariance)
from .gating import _ACC_GATED, _MAG_GATED, _REANCHOR, innovation_cov3, nis3
from .jit import borrowed, inline, vector
from .magbias import bias_lose_track, bias_step, bias_variance
from .rotation import dcm_entries, euler_to_quat
from .trig import sincos

__all__ = ["FM", "acc_model", "mag_model", "h", "H", "horizontal_component",
           "horizontal_reference", "fm_step", "fm_run", "FM_STATE_SIZE", "FM_PARAM_SIZE", "FM_OUTPUT_SIZE"]


@inline
def acc_model(sf, cf, st, ct):
    """Accelerometer part of the measurement model and its Jacobian rows.

    Eq. (22): :math:`a^u = R^T(0,0,-1)^T = (S\\theta, -S\\phi C\\theta, -C\\phi C\\theta)`;
    eqs. (31)-(33): the rows of :math:`\\partial a^u/\\partial x`.

    Returns ``(hax, hay, haz), ((d/dφ, d/dθ, d/dψ) of each)``.
    """
    return ((st, -sf * ct, -cf * ct),
            ((0.0, ct, 0.0),                 # eq. (31)
             (-cf * ct, sf * st, 0.0),       # eq. (32)
             (sf * ct, cf * st, 0.0)))       # eq. (33)


@inline
def mag_model(sf, cf, st, ct, sp, cp, mgx, mgy, mgz):
    """Magnetometer part of the measurement model and its Jacobian rows.

    ``(mgx, mgy, mgz)`` is the unit reference :math:`m_g^u` (eq. 25), or the unit
    horizontal reference :math:`{}^h m_g^u` (eq. 49).  Eqs. (26)-(28):
    :math:`m^u = R^T m_g^u`; eqs. (34)-(42): its Jacobian.
    """
    ss = sf * st          # S(φ)S(θ)
    cs = cf * st          # C(φ)S(θ)
    R00, r1x, r2x, R10, r1y, r2y, R20, R21, R22 = dcm_entries(sf, cf, st, ct, sp, cp)   # R, eq. (13)
    hmx = R00 * mgx + R10 * mgy + R20 * mgz                               # eq. (26): m^u = R^T m_g^u
    hmy = r1x * mgx + r1y * mgy + R21 * mgz                               # eq. (27)
    hmz = r2x * mgx + r2y * mgy + R22 * mgz                               # eq. (28)
    return ((hmx, hmy, hmz),
            ((0.0,                                                          # eq. (34)
              -st * cp * mgx - st * sp * mgy - ct * mgz,                    # eq. (35)
              -ct * sp * mgx + ct * cp * mgy),                              # eq. (36)
             (r2x * mgx + r2y * mgy + cf * ct * mgz,                        # eq. (37)
              sf * ct * cp * mgx + sf * ct * sp * mgy - ss * mgz,           # eq. (38)
              -r1y * mgx + r1x * mgy),                                      # eq. (39)
             (-r1x * mgx - r1y * mgy - sf * ct * mgz,                       # eq. (40)
              cf * ct * cp * mgx + cf * ct * sp * mgy - cs * mgz,           # eq. (41)
              -r2y * mgx + r2x * mgy)))                                     # eq. (42)


def horizontal_component(m, au):
    """Eq. (46): :math:`{}^h m = m - (m\\cdot a)a/(a\\cdot a)` with a unit :math:`a^u`."""
    mx, my, mz = m
    ax, ay, az = au
    d = mx * ax + my * ay + mz * az
    return mx - d * ax, my - d * ay, mz - d * az


def horizontal_reference(mag_ref):
    """Eq. (49) normalised: the unit NE-plane reference :math:`{}^h m_g^u`."""
    mgx, mgy = float(mag_ref[0]), float(mag_ref[1])
    n = math.hypot(mgx, mgy)
    if n < 1e-9:
        raise ValueError("horizontal_mag needs a reference field with a horizontal component "
                         f"(mag_ref north/east = {mgx}, {mgy})")
    return mgx / n, mgy / n, 0.0


def _trig(x):
    phi, theta, psi = (float(c) for c in x)
    return (math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta),
            math.sin(psi), math.cos(psi))


def h(x, mag_ref_unit) -> np.ndarray:
    """Measurement function h(x) of eq. (29) for a unit reference field (array form)."""
    sf, cf, st, ct, sp, cp = _trig(x)
    ha, _ = acc_model(sf, cf, st, ct)
    hm, _ = mag_model(sf, cf, st, ct, sp, cp, *mag_ref_unit)
    return np.array(ha + hm)


def H(x, mag_ref_unit) -> np.ndarray:
    """Jacobian H(x) of eq. (30), 6x3, from eqs. (31)-(42)."""
    sf, cf, st, ct, sp, cp = _trig(x)
    _, Ha = acc_model(sf, cf, st, ct)
    _, Hm = mag_model(sf, cf, st, ct, sp, cp, *mag_ref_unit)
    return np.array(Ha + Hm)


# ----------------------------------------------------------------------------- the kernel
# state vector: x (3), upper triangle of P (6), initialised, then the last correction for K:
# has-last flag, P⁻ (6), number of rows n, rows (6 x 5: ν, H0, H1, H2, r), then the time (s) the
# accelerometer's and the magnetometer's gates have been rejecting
_PP, _INIT, _HAS_LAST, _PM, _NROWS, _ROWS, _TACC, _TMAG = 3, 9, 10, 11, 17, 18, 48, 49   # x is at 0
FM_STATE_SIZE = 50
#: a gate clock past any timeout (after an ignored sample)
LOST = 1e300
# parameter vector
_Q, _QN, _P0, _RA, _RM, _HOR, _MGU, _MGH, _DECL = 0, 3, 4, 7, 8, 9, 10, 13, 16
_GRAV, _ATOL, _DTMAX, _RANGES, _COMP, _DEGEN, _KEEP, _GCHI, _GTO, _MG2, _GSY = 17, 18, 19, 20, 23, 24, 25, 26, 27, 28, 29
FM_PARAM_SIZE = 30
#: outputs written by fm_outputs: roll, pitch, yaw, quaternion (4), bias (3), std (3)
FM_OUTPUT_SIZE = 13


def _keep_rows(xs, P, rows, n):
    """Store P⁻ and the n used rows for :attr:`FM.K`."""
    for i in range(6):
        xs[_PM + i] = P[i]
    for j in range(n):
        for i in range(5):
            xs[_ROWS + 5 * j + i] = rows[j][i]
    xs[_HAS_LAST], xs[_NROWS] = 1.0, float(n)


@inline
def correction_rows(sf, cf, s_t, ct, sp, cp, a_ok, aux, auy, auz, m_ok, mx, my, mz, ra, rm, hor, mgu, mgh, P, gate,
                    vbm, vsync):
    """The six scalar measurement rows (ν, H_j, r) of eqs. (21)-(42), or (46)-(49) with ``hor``,
    at the predicted state given by the sines and cosines of its angles.

    ``(aux, auy, auz)`` is a^u, ``(mx, my, mz)`` the bias-compensated field m; ``mgu``/``mgh``
    the unit reference and unit horizontal reference.  An unusable group gets ν = 0 and r = inf
    (exactly no measurement for :func:`~fieldahrs.euler.information_update`).  With a finite
    ``gate``, a group whose normalised innovation squared ν^T S^-1 ν, S = H P H^T + r I (P the
    predicted covariance), exceeds it is unusable too (``ACC_GATED``, ``MAG_GATED``).  Both
    groups' S add ``vbm`` = tr(B)/|m_g|² to r, B the bias filter's covariance of b_m (µT²; 0
    without it): the compensated field's direction is uncertain by about that variance (rad²),
    and the state, corrected with it, carries an error of that size that P does not know of; so
    the gate does not take the bias filter's convergence for a fault; the magnetometer's adds
    ``vsync`` = (|ω| gate_sync)², the direction change over the timing uncertainty
    (:mod:`fieldahrs.gating`).  (The update itself uses r, as the paper.)  Returns
    ``(st, ra, rm, rows)``: those bits and ``MAG_DEGENERATE`` if the field has no usable direction,
    the variances used (inf: group unused) and the rows.
    """
    st = 0
    ha, Ha = acc_model(sf, cf, s_t, ct)                           # eqs. (22), (31)-(33)
    ea0, ea1, ea2 = 0.0, 0.0, 0.0
    if a_ok:
        ea0, ea1, ea2 = aux - ha[0], auy - ha[1], auz - ha[2]
        if gate < math.inf and not nis3(innovation_cov3(P, Ha, ra + vbm), ea0, ea1, ea2) <= gate:
            st |= _ACC_GATED
            ea0, ea1, ea2 = 0.0, 0.0, 0.0
            ra = math.inf
    else:
        ra = math.inf
    em0, em1, em2 = 0.0, 0.0, 0.0
    hm, Hm = ha, Ha                  # placeholders of the right type, unused while rm = inf
    m_used = False
    if m_ok:
        if hor:
            # eq. (46) with the measured gravity direction (the predicted one if the
            # accelerometer sample is unusable), eq. (47) normalisation, eq. (49) reference
            hx, hy, hz = horizontal_component((mx, my, mz), (aux, auy, auz) if a_ok else ha)
            mg = mgh
        else:
            hx, hy, hz = mx, my, mz
            mg = mgu
        n2 = hx * hx + hy * hy + hz * hz
        if n2 > 1e-6 * (mx * mx + my * my + mz * mz):
            nn = 1.0 / math.sqrt(n2)                              # eq. (25) / (47)
            hm, Hm = mag_model(sf, cf, s_t, ct, sp, cp, mg[0], mg[1], mg[2])  # (26)-(28), (34)-(42)
            em0, em1, em2 = hx * nn - hm[0], hy * nn - hm[1], hz * nn - hm[2]
            m_used = True
            if gate < math.inf and not nis3(innovation_cov3(P, Hm, rm + vbm + vsync), em0, em1, em2) <= gate:
                st |= _MAG_GATED
                em0, em1, em2 = 0.0, 0.0, 0.0
                m_used = False
        else:
            st |= _MAG_DEGENERATE
    if not m_used:
        rm = math.inf
    return st, ra, rm, ((ea0, Ha[0][0], Ha[0][1], Ha[0][2], ra), (ea1, Ha[1][0], Ha[1][1], Ha[1][2], ra),
                        (ea2, Ha[2][0], Ha[2][1], Ha[2][2], ra),
                        (em0, Hm[0][0], Hm[0][1], Hm[0][2], rm), (em1, Hm[1][0], Hm[1][1], Hm[1][2], rm),
                        (em2, Hm[2][0], Hm[2][1], Hm[2][2], rm))


@inline
def gate_clock(t, gated, used, dt, timeout):
    """A gate's clock: the time it has been rejecting one sensor (unchanged while the sensor gives
    nothing).  Returns ``(t, expired)``."""
    if gated:
        t += dt
        return t, t > timeout
    return (0.0 if used else t), False


def fm_correct(xs, prm, dt, a_ok, aux, auy, auz, m_ok, mx, my, mz, vbm, vsync):
    """Correction of the predicted state in ``xs`` with a^u and m (eqs. 21-49); returns status bits.

    A gate that has rejected its sensor for longer than ``gate_timeout`` re-anchors the filter:
    P back to its prior, and the sample is taken (``GATE_REANCHOR``)."""
    x = (xs[0], xs[1], xs[2])
    P = (xs[3], xs[4], xs[5], xs[6], xs[7], xs[8])
    sf, cf = sincos(x[0])
    s_t, ct = sincos(x[1])
    sp, cp = sincos(x[2])
    mgu, mgh = (prm[_MGU], prm[_MGU + 1], prm[_MGU + 2]), (prm[_MGH], prm[_MGH + 1], prm[_MGH + 2])
    hor = prm[_HOR] != 0.0
    st, ra, rm, rows = correction_rows(sf, cf, s_t, ct, sp, cp, a_ok, aux, auy, auz, m_ok, mx, my, mz,
                                       prm[_RA], prm[_RM], hor, mgu, mgh, P, prm[_GCHI], vbm, vsync)
    P0 = (prm[_P0], prm[_P0 + 1], prm[_P0 + 2])
    xs[_TACC], ea = gate_clock(xs[_TACC], st & _ACC_GATED != 0, ra != math.inf, dt, prm[_GTO])
    xs[_TMAG], em = gate_clock(xs[_TMAG], st & _MAG_GATED != 0, rm != math.inf, dt, prm[_GTO])
    if ea or em:
        # the filter, not the sensor, is wrong (a gyro glitch, a real change): start again from
        # the prior covariance and take the sample
        P = prior_covariance(P0)
        xs[_TACC] = xs[_TMAG] = 0.0
        st, ra, rm, rows = correction_rows(sf, cf, s_t, ct, sp, cp, a_ok, aux, auy, auz, m_ok, mx, my, mz,
                                           prm[_RA], prm[_RM], hor, mgu, mgh, P, math.inf, vbm, vsync)
        st |= _REANCHOR
    if ra == math.inf and rm == math.inf:
        st2, x, P = finish(x, P, x, False, P0)
    else:
        if prm[_KEEP] != 0.0:     # K bookkeeping (the batch engine has no use for it)
            if ra == math.inf:
                _keep_rows(xs, P, rows[3:], 3)
            else:
                _keep_rows(xs, P, rows, 3 if rm == math.inf else 6)
        xn, Pn = information_update(x, P, rows)                   # eqs. (43)-(45)
        st2, x, P = finish(xn, Pn, x, True, P0)
    xs[0], xs[1], xs[2] = x
    xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = P
    return st | st2


def fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
    """One sample of the FM method on its state vectors; returns the status bits.

    ``xs`` is the filter's state vector (layout above), ``bs`` the bias filter's
    (:mod:`fieldahrs.magbias`), ``prm``/``bprm`` their parameter vectors.  This is
    :meth:`fieldahrs.base.Estimator.step` with FM's prediction and correction, as one function.
    """
    xs, bs, prm, bprm = borrowed(xs), borrowed(bs), borrowed(prm), borrowed(bprm)
    st, dt_ok, g_ok, a_ok, aux, auy, auz, _, m_ok = check_inputs(
        gx, gy, gz, ax, ay, az, mx, my, mz, dt, prm[_GRAV], prm[_ATOL], prm[_DTMAX], prm[_RANGES],
        prm[_RANGES + 1], prm[_RANGES + 2])
    comp = prm[_COMP] != 0.0
    if not dt_ok:
        if comp:
            bias_lose_track(bs)
        # the motion during an ignored sample is unknown: until a measurement is accepted again,
        # a rejection means the prediction is off, and re-anchors at once (a clock past any timeout)
        xs[_TACC] = xs[_TMAG] = LOST
        return st | (0 if xs[_INIT] != 0.0 else _NOT_INIT)
    # magnetometer, bias compensated m = m̃ - b_m (eq. 20)
    mc_ok = m_ok
    cx, cy, cz = mx, my, mz
    if comp:
        bx, by, bz, gst = bias_step(bs, bprm, g_ok and not st & _DT_GAP, gx, gy, gz, m_ok, mx, my, mz, dt)
        st |= gst
        if gst & _MAG_GATED:           # the bias filter found the sample implausible: not used at all
            mc_ok = m_ok = False
        if m_ok:
            mc_ok, cx, cy, cz = compensate(mx, my, mz, bx, by, bz, prm[_DEGEN])
            if not mc_ok:
                st |= _MAG_DEGENERATE
    if xs[_INIT] == 0.0:
        if a_ok and mc_ok:
            phi, theta = accel_tilt((aux, auy, auz))
            psi = tilt_yaw(phi, theta, (cx, cy, cz), prm[_DECL])
            xs[0], xs[1], xs[2] = initial_state(phi, theta, psi)
            xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = prior_covariance((prm[_P0], prm[_P0 + 1], prm[_P0 + 2]))
            xs[_INIT] = 1.0
        else:
            st |= _NOT_INIT
        return st
    dtc = dt
    if st & _DT_GAP:
        P = prior_covariance((prm[_P0], prm[_P0 + 1], prm[_P0 + 2]))
        xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = P
        xs[_TACC] = xs[_TMAG] = dtc = 0.0       # after a gap the gates start afresh
    elif g_ok:
        x, P = predict((xs[0], xs[1], xs[2]), (xs[3], xs[4], xs[5], xs[6], xs[7], xs[8]),
                       (prm[_Q], prm[_Q + 1], prm[_Q + 2]), gx, gy, gz, dt)
        xs[0], xs[1], xs[2] = x
        xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = P
    else:
        P = hold_covariance((xs[3], xs[4], xs[5], xs[6], xs[7], xs[8]), (prm[_Q], prm[_Q + 1], prm[_Q + 2]),
                            prm[_QN], dt)
        xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = P
    vbm = bias_variance(bs) / prm[_MG2] if comp else 0.0
    vsync = prm[_GSY] * (gx * gx + gy * gy + gz * gz) if g_ok else 0.0
    return st | fm_correct(xs, prm, dtc, a_ok, aux, auy, auz, mc_ok, cx, cy, cz, vbm, vsync)


def fm_outputs(xs, bs, prm, out):
    """Everything the FMU publishes after a step, into ``out`` (13 floats): roll, pitch, yaw,
    quaternion (w, x, y, z), bias (3, zeros without compensation), roll/pitch/yaw standard
    deviation from P."""
    out[0], out[1], out[2] = xs[0], xs[1], xs[2]
    out[3], out[4], out[5], out[6] = euler_to_quat(xs[0], xs[1], xs[2])
    if prm[_COMP] != 0.0:
        out[7], out[8], out[9] = bs[3], bs[4], bs[5]
    else:
        out[7] = out[8] = out[9] = 0.0
    out[10], out[11], out[12] = math.sqrt(max(xs[3], 0.0)), math.sqrt(max(xs[6], 0.0)), math.sqrt(max(xs[8], 0.0))


def fm_step_out(xs, bs, prm, bprm, u, dt, out):
    """:func:`fm_step` on the 9 inputs ``u`` (gyro, acc, mag) then :func:`fm_outputs`; returns status."""
    st = fm_step(xs, bs, prm, bprm, u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8], dt)
    fm_outputs(xs, bs, prm, out)
    return st


def fm_run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
    """:func:`fm_step` over N samples (arrays (N, 3) and dts (N,)), filling the output arrays."""
    out = np.empty(FM_OUTPUT_SIZE)
    for k in range(gyro.shape[0]):
        status[k] = fm_step(xs, bs, prm, bprm, gyro[k, 0], gyro[k, 1], gyro[k, 2], acc[k, 0], acc[k, 1],
                            acc[k, 2], mag[k, 0], mag[k, 1], mag[k, 2], dts[k])
        fm_outputs(xs, bs, prm, out)
        euler[k, 0], euler[k, 1], euler[k, 2] = out[0], out[1], out[2]
        quat[k, 0], quat[k, 1], quat[k, 2], quat[k, 3] = out[3], out[4], out[5], out[6]
        bias[k, 0], bias[k, 1], bias[k, 2] = out[7], out[8], out[9]
        std[k, 0], std[k, 1], std[k, 2] = out[10], out[11], out[12]


# the compiled path of FM.step, FM.step_outputs and FM._run_arrays: the C kernel where it is built
# (fieldahrs.native, the same floats), else the interpreted functions.  (The batch engine's lanes
# are in fieldahrs.batch and the C kernel's lanes.c.)
from . import native as _native  # noqa: E402

#: whether FM steps on the C kernel (:mod:`fieldahrs.native`)
NATIVE = _native.AVAILABLE

if NATIVE:
    _c_fm_step, _c_fm_step_out, _c_fm_run = _native.fm_step_fast, _native.fm_step_out_fast, _native.fm_run_fast
else:
    _c_fm_step, _c_fm_step_out, _c_fm_run = fm_step, fm_step_out, fm_run


class FM(EulerFilter):
    """Field-measurement EKF of Ko et al. (2019).

    Parameters
    ----------
    mag_ref : array_like (3,)
        Geomagnetic field :math:`m_g` in NED, µT.
    bias_compensation : bool
        Estimate and remove the magnetometer bias (§3.2).
    horizontal_mag : bool
        Use only the horizontal magnetic component, eqs. (46)-(49).
    Q : float or (3,)
        Process noise density, rad²/s (eq. 4).
    r_acc, r_mag : float
        Variance of each component of :math:`a^u` and of :math:`m^u` (dimensionless,
        the diagonal of R in eq. 21).
    **kw
        See :class:`~fieldahrs.euler.EulerFilter` and :class:`~fieldahrs.base.Estimator`.

    Attributes
    ----------
    x, P, Q, R, K
        State, covariance, process noise, measurement noise (6x6 diagonal), last gain.
    """

    name = "FM"

    #: the step function (the compiled twin of :func:`fm_step`; a subclass may set the
    #: interpreted one, as the Table 5 timing does to compare like with like)
    _kernel = staticmethod(_c_fm_step)
    #: the same for :meth:`step_outputs` (:func:`fm_step_out`) and ``run()`` (:func:`fm_run`)
    _kernel_out = staticmethod(_c_fm_step_out)
    _kernel_run = staticmethod(_c_fm_run)

    #: attributes that enter the parameter vector (setting one rebuilds it before the next step)
    _PARAMS = frozenset(("Q", "q_no_gyro", "P0", "r_acc", "r_mag", "horizontal_mag", "_mgu", "_mg_h",
                         "declination", "gravity", "acc_tol", "dt_max", "_ranges", "bias_compensation",
                         "gate_chi2", "gate_timeout", "_mg_norm", "gate_sync",
                         "_degenerate2"))

    def __init__(self, mag_ref=None, *, horizontal_mag: bool = False, r_acc: float = 4e-4,
                 r_mag: float = 4e-4, **kw):
        from .base import _positive
        self._xs = vector([0.0] * FM_STATE_SIZE)
        self._prm = None
        self.r_acc = _positive("r_acc", r_acc)
        self.r_mag = _positive("r_mag", r_mag)
        self.horizontal_mag = bool(horizontal_mag)
        super().__init__(mag_ref, **kw)

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name in FM._PARAMS:
            object.__setattr__(self, "_prm", None)
            object.__setattr__(self, "_stepper", None)
        elif name in FM._BOUND:
            object.__setattr__(self, "_stepper", None)

    def _on_mag_ref(self):
        self._mg_h = horizontal_reference(self.mag_ref) if self.horizontal_mag else (0.0, 0.0, 0.0)

    def _reset_state(self):
        super()._reset_state()
        self._xs[_TACC] = self._xs[_TMAG] = 0.0

    def _params(self) -> np.ndarray:
        """The parameter vector of :func:`fm_step` (rebuilt after a parameter changed)."""
        p = [0.0] * FM_PARAM_SIZE
        p[_Q:_Q + 3] = self.Q
        p[_QN] = self.q_no_gyro
        p[_P0:_P0 + 3] = self.P0
        p[_RA], p[_RM], p[_HOR] = self.r_acc, self.r_mag, float(self.horizontal_mag)
        p[_MGU:_MGU + 3] = self._mgu
        p[_MGH:_MGH + 3] = self._mg_h
        p[_DECL], p[_GRAV], p[_ATOL], p[_DTMAX] = self.declination, self.gravity, self.acc_tol, self.dt_max
        p[_RANGES:_RANGES + 3] = self._ranges
        p[_COMP], p[_DEGEN], p[_KEEP] = float(self.bias_compensation), self._degenerate2, 1.0
        p[_GCHI], p[_GTO], p[_MG2], p[_GSY] = self.gate_chi2, self.gate_timeout, self._mg_norm ** 2, self.gate_sync ** 2
        p = vector(p)
        object.__setattr__(self, "_prm", p)
        return p

    @property
    def R(self) -> np.ndarray:
        """Measurement noise covariance of z = (a^u, m^u), eq. (21)."""
        return np.diag([self.r_acc] * 3 + [self.r_mag] * 3)

    # ---------------------------------------------- the state lives in the state vector _xs
    @property
    def _x(self):
        xs = self._xs
        return (float(xs[0]), float(xs[1]), float(xs[2]))

    @_x.setter
    def _x(self, v):
        self._xs[0:3] = v

    @property
    def _P(self):
        return tuple(float(v) for v in self._xs[_PP:_PP + 6])

    @_P.setter
    def _P(self, v):
        self._xs[_PP:_PP + 6] = v

    @property
    def initialised(self) -> bool:
        return bool(self._xs[_INIT] != 0.0)

    @initialised.setter
    def initialised(self, v):
        self._xs[_INIT] = 1.0 if v else 0.0

    @property
    def _last(self):
        xs = self._xs
        if xs[_HAS_LAST] == 0.0:
            return None
        n = int(xs[_NROWS])
        rows = [tuple(float(v) for v in xs[_ROWS + 5 * j:_ROWS + 5 * j + 5]) for j in range(n)]
        return tuple(float(v) for v in xs[_PM:_PM + 6]), rows

    @_last.setter
    def _last(self, v):
        xs = self._xs
        if v is None:
            xs[_HAS_LAST] = xs[_NROWS] = 0.0
            return
        Pm, rows = v
        xs[_HAS_LAST], xs[_NROWS] = 1.0, float(len(rows))
        xs[_PM:_PM + 6] = [float(v) for v in Pm]
        xs[_ROWS:_ROWS + 5 * len(rows)] = [float(v) for r in rows for v in r]

    # ---------------------------------------------------------------- step
    #: attributes whose replacement leaves :attr:`_stepper` on stale vectors
    _BOUND = frozenset(("_xs", "bias_filter", "_prm"))
    #: the per-sample call :meth:`step` makes (:meth:`_bind_stepper`; None: bind at the next step)
    _stepper = None

    def step(self, gyro, acc, mag, dt):
        """Process one sample (:func:`fm_step`); returns (roll, pitch, yaw) in rad."""
        s = self._stepper
        if s is None:
            s = self._bind_stepper()
        return s(gyro, acc, mag, dt)

    def __getstate__(self):
        # copy, deepcopy and pickle without the Stepper (bound to this instance's vectors)
        d = dict(self.__dict__)
        d.pop("_stepper", None)
        return d

    def _bind_stepper(self):
        """The C kernel's ``Stepper`` bound to this filter's four vectors (it sets :attr:`status`
        itself), or :meth:`_step_kernel` (a subclass's own ``_kernel``, or no C kernel)."""
        prm = self._prm if self._prm is not None else self._params()
        bf = self.bias_filter
        if _native.Stepper is not None and type(self)._kernel is FM._kernel and type(self._xs) is not list:
            s = _native.Stepper(self._xs, bf._a, prm, bf._p, self.__dict__)
        else:
            s = self._step_kernel
        object.__setattr__(self, "_stepper", s)
        return s

    def _step_kernel(self, gyro, acc, mag, dt):
        """:meth:`step` on :attr:`_kernel` (:func:`fm_step` or its C twin)."""
        (gx, gy, gz), (ax, ay, az), (mx, my, mz) = gyro, acc, mag
        prm = self._prm if self._prm is not None else self._params()
        bf = self.bias_filter
        self.status = self._kernel(self._xs, bf._a, prm, bf._p, float(gx), float(gy), float(gz), float(ax),
                                   float(ay), float(az), float(mx), float(my), float(mz), as_dt(dt))
        xs = self._xs
        return (float(xs[0]), float(xs[1]), float(xs[2]))

    def step_outputs(self, u, dt, out) -> int:
        """The FMU's step: inputs ``u`` (9 floats: gyro, acc, mag), outputs into ``out`` (13 floats,
        :func:`fm_outputs`).  Returns and sets :attr:`status`."""
        prm = self._prm
        if prm is None:
            prm = self._params()
        bf = self.bias_filter
        st = self.status = self._kernel_out(self._xs, bf._a, prm, bf._p, u, dt, out)
        return st

    def _run_arrays(self, gyro, acc, mag, dts) -> BatchResult:
        n = gyro.shape[0]
        euler, quat, bias, std = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3))
        status = np.empty(n, dtype=np.int64)
        if n:
            prm = self._prm if self._prm is not None else self._params()
            bf = self.bias_filter
            f8 = np.float64
            self._kernel_run(self._xs, bf._a, prm, bf._p, np.ascontiguousarray(gyro, f8), np.ascontiguousarray(acc, f8),
                      np.ascontiguousarray(mag, f8), np.ascontiguousarray(dts, f8), euler, quat, status, bias, std)
            self.status = int(status[-1])
        return BatchResult(euler, quat, status, bias, std)

    def _get_core_state(self):
        return {"xs": [float(v) for v in self._xs]}

    def _set_core_state(self, st):
        xs = np.array(st["xs"], dtype=float)
        if xs.shape != (FM_STATE_SIZE,):
            raise ValueError(f"FM state must have {FM_STATE_SIZE} numbers, got shape {xs.shape}")
        self._xs = vector(xs)

    # ------------------------------------------------------------ state images (fieldahrs.image)
    _IMAGE_METHOD = 1

    def _image_vectors(self):
        """The state vectors of a state image, in its order: FM's, then the bias filter's."""
        return [self._xs, self.bias_filter._a]

    def get_image(self) -> bytes:
        """The whole state as a flat, versioned byte image with a checksum (:mod:`fieldahrs.image`)."""
        from .image import get_image
        return get_image(self)

    def set_image(self, data):
        """Restore :meth:`get_image`'s bytes; a bad image raises ``ValueError``, the state unchanged."""
        from .image import set_image
        set_image(self, data)
