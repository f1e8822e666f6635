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

from . import _numpy_on_demand
from .bounds import Bounded, require, require_all
from .euler import (EulerFilter, euler_gap, euler_outputs, keep_rows as _keep_rows, euler_hold, euler_init, euler_lost,
                    euler_predict, finish, information_update, initial_state, prior_covariance)
from .front import (_COMP, _DECL, _GCHI, _GSY, _GTO, _HOR, _KEEP, _MG2, _MGH, _MGU, _P0, _RA, _RM, _INNOV, _TACC, _TMAG,
                    _TPROB, FM_PARAM_SIZE, FM_STATE_SIZE, LOST, field_attitude, sample)
from .gating import _ACC_GATED, _MAG_GATED, _REANCHOR, gate_rejects3, innovation_alpha
from .guard import GUARD_PROBATION, guard_probation
from .layout import SIZES
from .linalg import lowpass3, norm2
from .magbias import bias_variance
from .rotation import dcm_entries
from .status import DEGRADED as _DEGRADED, MAG_DEGENERATE as _MAG_DEGENERATE
from .trig import sincos

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["FM", "acc_model", "mag_model", "h", "H", "horizontal_component",
           "horizontal_reference", "fm_step", "fm_run", "FM_STATE_SIZE", "FM_PARAM_SIZE", "FM_OUTPUT_SIZE"]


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
    n = norm2(mgx, mgy)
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
# the state and parameter vectors: FM's layout is the common one (fieldahrs.front, fieldahrs_layout.h)
#: outputs written by fm_outputs: roll, pitch, yaw, quaternion (4), bias (3), std (3)
FM_OUTPUT_SIZE = SIZES["FM_OUTPUT_SIZE"]


def correction_rows(sf, cf, s_t, ct, sp, cp, a_ok, aux, auy, auz, m_ok, mx, my, mz, ra, rm, hor, mgu, mgh, P, gate,
                    vbm, vsync):
    """The six scalar measurement rows (ν, H_j, r) of eqs. (21)-(42), or (46)-(49) with ``hor``,
    at the predicted state given by the sines and cosines of its angles.

    ``(aux, auy, auz)`` is a^u, ``(mx, my, mz)`` the bias-compensated field m; ``mgu``/``mgh``
    the unit reference and unit horizontal reference.  An unusable group gets ν = 0 and r = inf
    (exactly no measurement for :func:`~fieldahrs.euler.information_update`).  With a finite
    ``gate``, a group whose normalised innovation squared ν^T S^-1 ν, S = H P H^T + r I (P the
    predicted covariance), exceeds it is unusable too (``ACC_GATED``, ``MAG_GATED``;
    :func:`~fieldahrs.gating.gate_rejects3`).  Both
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
        if gate_rejects3(P, Ha, ra + vbm, ea0, ea1, ea2, gate):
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
            if gate_rejects3(P, Hm, rm + vbm + vsync, em0, em1, em2, gate):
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


def gate_clock(t, gated, used, dt, timeout):
    """A gate's clock: the time it has been rejecting one sensor (unchanged while the sensor gives
    nothing).  Returns ``(t, expired)``."""
    if gated:
        t += dt
        return t, t > timeout
    return (0.0 if used else t), False


def fm_correct(xs, bs, prm, dt, a_ok, aux, auy, auz, m_ok, mx, my, mz, w2, ctx=None):
    """FM's correction part of :func:`~fieldahrs.front.sample`: the predicted state in ``xs`` with
    a^u and m (eqs. 21-49); returns status bits.

    The gates allow for the bias filter's uncertainty, vbm = tr(B)/|m_g|² (0 without compensation),
    and the timing term vsync = gate_sync² |ω|² (:func:`correction_rows`).  A gate that has
    rejected its sensor for longer than ``gate_timeout`` re-anchors the filter: with a usable
    a^u the state goes to the sample's field attitude (:func:`~fieldahrs.front.field_attitude`,
    with the yaw kept without a usable m), P back to its prior,
    and the sample is taken (``GATE_REANCHOR``); the attitude, now the field's against the
    gyro's, is then on probation for ``GUARD_PROBATION`` seconds, flagged ``DEGRADED``: whether
    the gyro or the field was wrong (a glitch, or a magnet near the path) only time tells, and its
    covariance, back to the prior and shrunk again by the very field it re-anchored on, cannot
    say it.  The innovations of the rows used are
    low-passed for the std (:func:`~fieldahrs.gating.innovation_variance`), a sensor's only on the
    samples it corrects with."""
    vbm = bias_variance(bs) / prm[_MG2] if prm[_COMP] != 0.0 else 0.0
    vsync = prm[_GSY] * w2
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
    em = em and not guard_probation(bs)   # not on a field the bias filter's re-anchor has not yet vouched for
    if ea or em:
        # the filter, not the sensor, is wrong (a gyro glitch, a real change): start again from
        # the prior covariance and take the sample; on probation after a rejection that lasted (a
        # clock at LOST is the restart after an ignored sample, which nothing contradicted)
        lasted = (ea and xs[_TACC] < LOST) or (em and xs[_TMAG] < LOST)
        P = prior_covariance(P0)
        xs[_TACC] = xs[_TMAG] = 0.0
        if a_ok:
            # from the field attitude of the sample (the init's): an update linearised at a state
            # far off (a glitch that left the pitch near ±90°) does not reach it, and the gates
            # then reject again
            phi, theta, psi = field_attitude((aux, auy, auz), (mx, my, mz) if m_ok else None, prm[_DECL])
            x = initial_state(phi, theta, x[2] if psi is None else psi)
            sf, cf = sincos(x[0])
            s_t, ct = sincos(x[1])
            sp, cp = sincos(x[2])
        st, ra, rm, rows = correction_rows(sf, cf, s_t, ct, sp, cp, a_ok, aux, auy, auz, m_ok, mx, my, mz,
                                           prm[_RA], prm[_RM], hor, mgu, mgh, P, math.inf, vbm, vsync)
        st |= _REANCHOR
        xs[_TPROB] = GUARD_PROBATION if lasted else 0.0
    else:
        xs[_TPROB] = max(xs[_TPROB] - dt, 0.0)
    if xs[_TPROB] > 0.0:
        st |= _DEGRADED
    al = innovation_alpha(dt)
    if ra != math.inf:
        lowpass3(xs, _INNOV, al, rows[0][0], rows[1][0], rows[2][0])
    if rm != math.inf:
        lowpass3(xs, _INNOV + 3, al, rows[3][0], rows[4][0], rows[5][0])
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


def fm_gap(xs, prm, dt):
    """FM's part of :func:`~fieldahrs.front.sample` after a data gap: P to its prior, the gates start
    afresh (their clocks do not advance over the gap)."""
    euler_gap(xs, prm, dt)
    return 0.0


def fm_predict(xs, prm, gx, gy, gz, dt):
    """FM's prediction part: eqs. (3)-(10) with :func:`fieldahrs.trig.sincos` (the batch lanes' floats)."""
    return euler_predict(xs, prm, gx, gy, gz, dt)


def fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
    """One sample of the FM method on its state vectors; returns the status bits.

    ``xs`` is the filter's state vector (layout above), ``bs`` the bias filter's
    (:mod:`fieldahrs.magbias`), ``prm``/``bprm`` their parameter vectors.  This is the front-end
    :func:`fieldahrs.front.sample` with FM's parts: :func:`~fieldahrs.euler.euler_init`,
    :func:`fm_gap`, :func:`fm_predict`, :func:`~fieldahrs.euler.euler_hold`, :func:`fm_correct`.
    """
    return sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, *FM_PARTS)


#: FM's parts of :func:`~fieldahrs.front.sample` (lost, init, gap, predict, hold, correct)
FM_PARTS = (euler_lost, euler_init, fm_gap, fm_predict, euler_hold, fm_correct)


#: everything the FMU publishes after a step, into ``out`` (13 floats): roll, pitch, yaw, quaternion
#: (w, x, y, z), bias (3, zeros without compensation), roll/pitch/yaw standard deviation from P
fm_outputs = euler_outputs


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

    Examples
    --------
    The first sample with a usable accelerometer and magnetometer initialises the filter at the
    field attitude (here level, heading north); each further sample predicts with the gyro and
    corrects with both fields:

    >>> import fieldahrs as fa
    >>> est = fa.FM(mag_ref=(30.0, 0.0, 40.0))
    >>> est.step((0.0, 0.0, 0.0), (0.0, 0.0, -9.80665), (30.0, 0.0, 40.0), 0.01)
    (0.0, 0.0, 0.0)
    >>> roll, pitch, yaw = est.step((0.0, 0.0, 0.1), (0.0, 0.0, -9.80665), (30.0, 0.0, 40.0), 0.01)
    >>> est.status, est.P.shape, est.K.shape, est.S.shape
    (0, (3, 3), (3, 6), (6, 6))

    The same step in its two halves, filterpy style (:meth:`predict` gives the prior; :meth:`update`
    the posterior, with the innovation ``y``, its covariance ``S`` and the gain ``K``):

    >>> prior = est.predict((0.0, 0.0, 0.1), 0.01)
    >>> posterior = est.update((0.0, 0.0, -9.80665), (30.0, 0.0, 40.0))
    >>> est.y.shape, est.S.shape
    ((6,), (6, 6))

    A NaN gyro is flagged and the sample degrades to a correction without prediction:

    >>> _ = est.step((float("nan"), 0.0, 0.0), (0.0, 0.0, -9.80665), (30.0, 0.0, 40.0), 0.01)
    >>> fa.Status(est.status)
    <Status.GYRO_INVALID: 1>
    """

    name = "FM"
    _PARTS = FM_PARTS

    #: the step function (the compiled twin of :func:`fm_step`; a subclass may set the
    #: interpreted one, as the Table 5 timing does to compare like with like)
    _kernel = staticmethod(_c_fm_step)
    #: the same for :meth:`step_outputs` (:func:`fm_step_out`) and ``run()`` (:func:`fm_run`)
    _kernel_out = staticmethod(_c_fm_step_out)
    _kernel_run = staticmethod(_c_fm_run)

    _C_STEP = _kernel if NATIVE else None
    _METHOD_ID = 1

    _PARAMS = EulerFilter._PARAMS | {"r_acc", "r_mag", "horizontal_mag", "_mg_h"}
    #: the FMU's tunables q_*, r_acc, r_mag: within their bounds whenever set (fieldahrs.bounds)
    Q, r_acc, r_mag = Bounded(), Bounded(), Bounded()

    def __init__(self, mag_ref=None, *, horizontal_mag: bool = False, r_acc: float = 4e-4,
                 r_mag: float = 4e-4, **kw):
        from .base import _positive
        require("r_acc", r_acc)
        require("r_mag", r_mag)
        if "Q" in kw:
            require_all("Q", kw["Q"])
        self.r_acc = _positive("r_acc", r_acc)
        self.r_mag = _positive("r_mag", r_mag)
        self.horizontal_mag = bool(horizontal_mag)
        super().__init__(mag_ref, **kw)

    def _on_mag_ref(self):
        self._mg_h = horizontal_reference(self._mag_ref) if self.horizontal_mag else (0.0, 0.0, 0.0)

    def _own_params(self, p):
        p[_RA], p[_RM], p[_HOR] = self.r_acc, self.r_mag, float(self.horizontal_mag)
        p[_MGH:_MGH + 3] = self._mg_h

    @property
    def R(self) -> np.ndarray:
        """Measurement noise covariance of z = (a^u, m^u), eq. (21)."""
        return np.diag([self.r_acc] * 3 + [self.r_mag] * 3)
