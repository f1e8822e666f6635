"""FMQ: the field-measurement idea as a multiplicative (error-state) quaternion EKF.

The paper's FM filter lives on Euler angles (singular at pitch ±90°) and has no gyro-bias state;
its conclusion names a quaternion form as the next step.  FMQ keeps FM's measurements — the
normalised specific force and the bias-compensated (§3.2, :class:`~fieldahrs.magbias.MagBiasKF`)
magnetometer vector, optionally only its horizontal part (eqs. 46-49) — and estimates a unit
quaternion q (body -> NED) with an optional gyro bias b.

Error state and prediction
--------------------------
:math:`q_{true} = q \\otimes \\exp(\\delta\\theta/2)` with δθ in the body frame; state
:math:`(\\delta\\theta, \\delta b)`.  With :math:`\\hat\\omega = \\omega - b`,
:math:`q \\leftarrow q \\otimes \\exp(\\hat\\omega\\Delta t)` (exact for a constant rate) and

.. math:: \\Phi = \\begin{pmatrix} e^{-[\\hat\\omega]_\\times\\Delta t} & -I\\Delta t\\\\ 0 & I\\end{pmatrix},
          \\qquad P \\leftarrow \\Phi P \\Phi^T + \\mathrm{diag}(\\sigma_g^2 I, \\sigma_b^2 I)\\Delta t .

Measurement
-----------
A reference direction r (world) is seen in the body as :math:`\\hat v = R(q)^T r`.  To first order
:math:`R(q\\otimes e^{\\delta\\theta})^T r = \\hat v + [\\hat v]_\\times\\delta\\theta`, so each vector
measurement has :math:`H = ([\\hat v]_\\times\\;\\; 0)` (tested against finite differences).  The rows are
applied as sequential scalar updates (diagonal R) and the correction is folded into q and b:
:math:`q \\leftarrow q\\otimes\\exp(\\delta\\theta/2)`, :math:`b \\leftarrow b + \\delta b`.

Robustness (what FM lacks)
--------------------------
* accelerometer: low-passed in an inertially fixed frame (``acc_lowpass``, two first-order
  stages by default, ``acc_lowpass_order``), used while
  :math:`||a| - g| \\le` ``acc_gate``·g, with its variance inflated by
  :math:`1 + (e/\\text{acc\\_soft})^2`, :math:`e = (|a|-g)/g`; beyond the gate it is skipped
  (``ACC_DISTURBED``), and for ``acc_hold`` low-pass time constants after;
* magnetometer: the compensated field's norm relative to the reference and its dip (against the
  estimated vertical) are checked; beyond ``mag_norm_gate`` or ``mag_dip_gate`` it is skipped
  (``MAG_DISTURBED``), below them its variance is inflated by the squared relative departures;
* magnetometer bias: the centre of an online ellipsoid fit of the raw field
  (:mod:`fieldahrs.magcal`, needs only the field's norm to be constant) once it is accepted,
  plus the §3.2 estimate's departure from it, subtracted only once confident and large enough
  (``bias_confidence``, ``bias_floor``).

The kernel
----------
One sample is :func:`fmq_step`, a function of flat float vectors (FMQ's state, the ellipsoid fit's,
the rest detector's, the §3.2 filter's, and their parameter vectors; layouts in
``fmu_src/native/fieldahrs_kernel.h``), in plain arithmetic (floats and :mod:`math`, the linear
algebra of :mod:`fieldahrs.linalg`, every sum in a fixed order): the per-sample front-end of every
method, :func:`fieldahrs.front.sample`, with FMQ's parts and hooks (:data:`FMQ_FRONT`).  Its C twin
``fa_fmq_step`` (``fmu_src/native/fmq.c``; the ellipsoid fit in ``magcal.c``, the rest detector in
``rest.c``, the linear algebra in ``linalg.c``) gives the same floats bit for bit
(``tests/test_native_fmq.py``); :class:`FMQ` steps on it when the kernel is built (:data:`NATIVE`).
"""
from __future__ import annotations

import math

from . import _numpy_on_demand, trig
from .base import Estimator, _batch_result, _positive
from .bounds import require
from .fm import horizontal_component, horizontal_reference
from .front import Front, accel_tilt, as_dt, lost_nothing, sample, sample_run, tilt_yaw
from .gating import _MAG_GATED, _REANCHOR, innovation_alpha, innovation_variance
from .linalg import lowpass3, norm2, sym3_eigh
from .guard import _HI_CHANGED, guard_probation
from .layout import CONSTANTS, FMQ_PARAM as _QP, FMQ_STATE as _QS, SIZES
from .magbias import _B as _BB, _HAS_P as _B_HAS_P
from .magcal import (_EC, _EHAS_C, ELLIPSOID_PARAM_SIZE, ELLIPSOID_STATE_SIZE, EllipsoidFit, ellipsoid_reset,
                     ellipsoid_update, state_vector)
from .rest import REST_PARAM_SIZE, REST_STATE_SIZE, RestDetector, rest_reset, rest_update
from .rotation import euler_to_quat, quat_from_rotvec, quat_multiply, quat_rotate_inv, quat_to_euler, rotvec_exp_scalar

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["FMQ", "measurement_rows", "fmq_step", "fmq_outputs", "fmq_run", "FMQ_STATE_SIZE", "FMQ_PARAM_SIZE",
           "TILT_REANCHOR_CHORD2", "FMQ_OUTPUT_SIZE", "MAX_LAG", "MAG_DELAY_MAX"]

from .status import (ACC_DISTURBED as _ACC_DISTURBED, ACC_NORM as _ACC_NORM, COV_RESET as _COV_RESET,  # noqa: E402
                     DEGRADED as _DEGRADED, MAG_DEGENERATE as _MAG_DEGENERATE, MAG_DISTURBED as _MAG_DISTURBED)

#: most samples of magnetometer latency the delay line holds (``mag_delay``/dt is clamped to it)
MAX_LAG = CONSTANTS["FA_FMQ_MAX_LAG"]
#: longest ``mag_delay`` accepted, s (MAX_LAG samples at 100 Hz)
MAG_DELAY_MAX = 1.0
_HCAP = CONSTANTS["FA_FMQ_HCAP"]   # ring capacity: the new entry is written before the oldest is dropped

# ----------------------------------------------------------------------------- the kernel
# state vector (fieldahrs_layout.h's FMQ_STATE): q (4), Euler (3), gyro bias (3), P (6x6 row major;
# 3x3 block used without gyro bias), ...; the delay line: a ring of _HCAP rates (3 each), oldest at
# _HHEAD; then the low-pass's second stage (3), the clocks, the low-passed innovations
_Q, _E, _BG, _P = _QS.offsets("Q", "E", "BG", "P")
_ANORM, _DT, _HAS_FN, _FN, _HOLD, _APPLIED = _QS.offsets("ANORM", "DT", "HAS_FN", "FN", "HOLD", "APPLIED")
_HAS_GRAW, _GRAW, _AT_REST, _HAS_MRAW, _MRAW, _HI_STEPS, _INIT = _QS.offsets(
    "HAS_GRAW", "GRAW", "AT_REST", "HAS_MRAW", "MRAW", "HI_STEPS", "INIT")
_HHEAD, _HLEN, _HIST = _QS.offsets("HHEAD", "HLEN", "HIST")
_FN2, _TMAG, _INNOV, _BCLK, _EMEM, _TACC = _QS.offsets("FN2", "TMAG", "INNOV", "BCLK", "EMEM", "TACC")
FMQ_STATE_SIZE = SIZES["FMQ_STATE_SIZE"]
# parameter vector (FMQ_PARAM)
(_GRAV, _ATOL, _DTMAX, _RANGES, _COMP, _DEGEN, _NS, _GN2, _GBN2, _TA2, _TM2, _AGATE, _ASOFT, _MNGATE, _MDGATE,
 _MNSOFT, _MDSOFT, _P0, _VB0, _CONF2, _ALP, _BLOCK, _FLOOR, _HOLDT, _BDIR, _HUC, _HAS_ELL, _HAS_REST, _MDELAY,
 _HISTEP, _RHOLD, _RBS2, _RGN2, _HOR, _MGU, _MGH, _DIPREF, _MGHN, _MGN, _DECL, _ALST, _AL2, _RANC2, _RGTO,
 _BOPEN) = _QP.offsets(
    "GRAV", "ATOL", "DTMAX", "RANGES", "COMP", "DEGEN", "NS", "GN2", "GBN2", "TA2", "TM2", "AGATE", "ASOFT", "MNGATE",
    "MDGATE", "MNSOFT", "MDSOFT", "P0", "VB0", "CONF2", "ALP", "BLOCK", "FLOOR", "HOLDT", "BDIR", "HUC", "HAS_ELL",
    "HAS_REST", "MDELAY", "HISTEP", "RHOLD", "RBS2", "RGN2", "HOR", "MGU", "MGH", "DIPREF", "MGHN", "MGN", "DECL",
    "ALST", "AL2", "RANC2", "RGTO", "BOPEN")
FMQ_PARAM_SIZE = SIZES["FMQ_PARAM_SIZE"]
#: the squared chord between the measured and the predicted unit field beyond which the attitude,
#: not the field, is taken to be wrong once it lasts ``gate_timeout``: 2 - 2 cos 30°
REANCHOR_CHORD2 = 0.2679491924311228
#: the squared chord between the low-passed unit specific force and the attitude's gravity beyond
#: which the tilt, not the accelerometer, is taken to be wrong once it lasts ``gate_timeout``:
#: 2 - 2 cos 60°.  A specific force within ``acc_gate`` (30 %) of g leans from gravity by at most
#: 40° under a horizontal acceleration (0.83 g); 60° of lean needs 1 g held for seconds
TILT_REANCHOR_CHORD2 = 1.0
#: tau_mag times this: how long the field's heading disagreement or the accelerometer's must exceed
#: ``bias_lock`` before it is taken for a gyro bias (:func:`fmq_bias_clock`).  An attitude error the
#: re-anchor leaves to the correction (under 30°, 0.52 rad) decays below the lock's 0.05 within
#: tau_mag ln(10.5) = 2.35 tau_mag, plus the innovations' low-pass (:data:`~fieldahrs.gating.INNOV_TAU`)
BIAS_OPEN_TAUS = 3.0
#: with ``rest``, the field's rows leave the gyro bias alone while its standard deviation (the
#: vertical component's) is below this, rad/s (0.1 °/s): a field whose direction varies by a few
#: degrees across the space the sensor moves through (BROAD: 2-4° between the rest place and the
#: motion volume) looks, over the tens of seconds of a crossing, like a gyro bias of that order, so
#: the field cannot resolve the bias more finely than this and must not undo what rest measured
#: more finely (:func:`_apply_rows`).  After a rest the bias std is about 0.002 °/s and the random
#: walk ``gyro_bias_noise`` (5e-5) brings it to 0.1 °/s in about 20 min; the field alone does not
#: bring it below 0.02 °/s on BROAD, so before any rest it learns the bias as without ``rest``
REST_FIELD_FLOOR2 = math.radians(0.1) ** 2
#: outputs of fmq_outputs: roll, pitch, yaw, quaternion (4), bias filter's estimate (3), std (3)
FMQ_OUTPUT_SIZE = SIZES["FMQ_OUTPUT_SIZE"]


def measurement_rows(q, r):
    """Predicted body vector v̂ = R(q)^T r and the rows of H = [v̂]× (3x3, the δθ block)."""
    vx, vy, vz = quat_rotate_inv(q, r)
    return (vx, vy, vz), ((0.0, -vz, vy), (vz, 0.0, -vx), (-vy, vx, 0.0))


def fmq_prior(xs, prm):
    """P <- its prior diag(P0, bias_std0² I) (zeros elsewhere, and beyond the n states in use)."""
    for i in range(36):
        xs[_P + i] = 0.0
    xs[_P], xs[_P + 7], xs[_P + 14] = prm[_P0], prm[_P0 + 1], prm[_P0 + 2]
    if prm[_NS] > 3.0:
        v = prm[_VB0]
        xs[_P + 21] = xs[_P + 28] = xs[_P + 35] = v


def fmq_reset_state(xs, es, rs, prm, eprm):
    """:meth:`FMQ._reset_state` on the vectors: identity attitude, zero biases, P at its prior,
    nothing low-passed, held or delayed; the ellipsoid fit and the rest detector afresh."""
    for i in range(FMQ_STATE_SIZE):
        xs[i] = 0.0
    xs[_Q] = 1.0
    xs[_ANORM] = prm[_GRAV]
    xs[_DT] = 0.01
    fmq_prior(xs, prm)
    ellipsoid_reset(es, eprm)
    rest_reset(rs)


def fmq_init(xs, prm, phi, theta, psi):
    """:meth:`FMQ._initialise`: q from the Euler angles of the first usable sample, P at its prior."""
    q = euler_to_quat(phi, theta, psi)
    xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3] = q
    xs[_E], xs[_E + 1], xs[_E + 2] = quat_to_euler(q)
    fmq_prior(xs, prm)
    xs[_INIT] = 1.0


def _round_half_even(x):
    """Python's round() of a finite x >= 0 (ties to even), with floor only."""
    r = math.floor(x)
    d = x - r
    if d > 0.5 or (d == 0.5 and r - 2.0 * math.floor(0.5 * r) != 0.0):
        r += 1.0
    return r


def fmq_gyro_for_bias(xs, prm, gx, gy, gz):
    r"""FMQ's ``bias_rate`` (:class:`~fieldahrs.front.Front`): the bias-corrected rate :math:`\omega - b` the §3.2 filter turns
    its field with; with ``mag_delay`` the rate of ``round(mag_delay/Δt)`` samples earlier (Δt of
    the last prediction), from a delay line of at most :data:`MAX_LAG` + 1 rates (the lag clamped
    to MAX_LAG): the magnetometer measured the field as it was then."""
    wx, wy, wz = gx - xs[_BG], gy - xs[_BG + 1], gz - xs[_BG + 2]
    if not prm[_MDELAY] > 0.0:
        return wx, wy, wz
    lagf = prm[_MDELAY] / xs[_DT]
    lag = _round_half_even(lagf) if lagf < MAX_LAG else float(MAX_LAG)
    head, n = xs[_HHEAD], xs[_HLEN]
    j = head + n
    if j >= _HCAP:
        j -= _HCAP
    o = _HIST + 3 * int(j)
    xs[o], xs[o + 1], xs[o + 2] = wx, wy, wz
    n += 1.0
    if n > lag + 1.0:                  # one dropped per sample (the list's del h[0])
        head += 1.0
        if head >= _HCAP:
            head -= _HCAP
        n -= 1.0
    xs[_HHEAD], xs[_HLEN] = head, n
    o = _HIST + 3 * int(head)
    return xs[o], xs[o + 1], xs[o + 2]


def fmq_mag_sample(xs, prm, gx, gy, gz, mx, my, mz, dt, ctx):
    """FMQ's ``raw_field`` (:class:`~fieldahrs.front.Front`): a valid raw field with a valid rate:
    remembered for the hard-iron step test, and taken by the ellipsoid fit (raw gyro)."""
    xs[_HAS_MRAW], xs[_MRAW], xs[_MRAW + 1], xs[_MRAW + 2] = 1.0, mx, my, mz
    if prm[_HAS_ELL] != 0.0:
        es, _, eprm, _ = ctx
        ellipsoid_update(es, eprm, gx, gy, gz, mx, my, mz, dt)


def fmq_bias_usable(bs, prm):
    """The §3.2 estimate's standard deviation below ``bias_confidence`` on every axis."""
    if bs[_B_HAS_P] == 0.0:
        return False
    v = prm[_CONF2]
    return bs[_BB] < v and bs[_BB + 4] < v and bs[_BB + 8] < v


def fmq_confident_part(bs, prm, bx, by, bz):
    r"""The estimate along the directions in which it is confident: :math:`\sum_k v_k v_k^T b` over
    the eigenvectors :math:`v_k` of its covariance B (:func:`~fieldahrs.linalg.sym3_eigh`) whose
    eigenvalue is below ``bias_confidence``²; all of b once every axis is confident; nothing
    before the first field sample or, without ``bias_directions``, until all are."""
    if bs[_B_HAS_P] == 0.0:
        return 0.0, 0.0, 0.0
    if fmq_bias_usable(bs, prm):
        return bx, by, bz
    if prm[_BDIR] == 0.0:
        return 0.0, 0.0, 0.0
    B = _BB
    w, V = sym3_eigh(bs[B], bs[B + 1], bs[B + 2], bs[B + 4], bs[B + 5], bs[B + 8])
    px = py = pz = 0.0
    for k in range(3):
        if w[k] < prm[_CONF2]:
            c = V[k] * bx + V[3 + k] * by + V[6 + k] * bz
            px += V[k] * c
            py += V[3 + k] * c
            pz += V[6 + k] * c
    return px, py, pz


def fmq_floor_ramp(bs, prm, bx, by, bz):
    r"""The confident part (:func:`fmq_confident_part`), then nothing below the floor
    :math:`f|m_g|`, all of it above :math:`2f|m_g|`, :math:`\hat b(|\hat b|/(f|m_g|) - 1)` between."""
    bx, by, bz = fmq_confident_part(bs, prm, bx, by, bz)
    fl = prm[_FLOOR]
    n = math.sqrt(bx * bx + by * by + bz * bz)
    if n >= 2.0 * fl:
        return bx, by, bz
    if n <= fl:
        return 0.0, 0.0, 0.0
    k = n / fl - 1.0
    return bx * k, by * k, bz * k


def fmq_hard_iron_step(xs, es, prm, eprm, gst):
    r"""The hard-iron step: the §3.2 filter's guard (:mod:`fieldahrs.guard`) took a lasting change
    of the hard iron, or undid one (``HARD_IRON_CHANGED`` in ``gst``): the ellipsoid fit, which
    averaged the old hard iron, starts afresh.  Returns whether it did."""
    if not (prm[_HISTEP] != 0.0 and gst & _HI_CHANGED):
        return False
    if prm[_HAS_ELL] != 0.0:
        ellipsoid_reset(es, eprm)
    xs[_HI_STEPS] += 1.0
    return True


def fmq_bias_applied(xs, bs, prm, bprm, gst, bx, by, bz, ctx):
    r"""FMQ's ``applied`` (:class:`~fieldahrs.front.Front`): after the hard-iron step test
    (:func:`fmq_hard_iron_step`), the hard iron subtracted, :math:`c + \mathrm{ramp}(b - c)` with c
    the accepted ellipsoid centre (0 if none), ``ramp`` :func:`fmq_floor_ramp`; at rest (with
    ``rest_hold``) what it was."""
    es, _, eprm, _ = ctx
    fmq_hard_iron_step(xs, es, prm, eprm, gst)
    if xs[_AT_REST] != 0.0 and xs[_INIT] != 0.0 and prm[_RHOLD] != 0.0:
        return xs[_APPLIED], xs[_APPLIED + 1], xs[_APPLIED + 2]
    if prm[_HAS_ELL] != 0.0 and es[_EHAS_C] != 0.0:
        cx, cy, cz = es[_EC], es[_EC + 1], es[_EC + 2]
        dx, dy, dz = fmq_floor_ramp(bs, prm, bx - cx, by - cy, bz - cz)
        ax, ay, az = cx + dx, cy + dy, cz + dz
    else:
        ax, ay, az = fmq_floor_ramp(bs, prm, bx, by, bz)
    xs[_APPLIED], xs[_APPLIED + 1], xs[_APPLIED + 2] = ax, ay, az
    return ax, ay, az


def _mirror(xs, n):
    """P's lower triangle <- its upper one (P[j][i] = P[i][j], j > i) on the n x n block: the updates of P
    compute only the upper triangle (diagonal included), so P is exactly symmetric by construction."""
    for i in range(n):
        for j in range(i + 1, n):
            xs[_P + 6 * j + i] = xs[_P + 6 * i + j]


def _turn3(xs, o, E):
    """xs[o:o+3] <- E xs[o:o+3] (E 3x3 row major)."""
    f0, f1, f2 = xs[o], xs[o + 1], xs[o + 2]
    xs[o] = E[0] * f0 + E[1] * f1 + E[2] * f2
    xs[o + 1] = E[3] * f0 + E[4] * f1 + E[5] * f2
    xs[o + 2] = E[6] * f0 + E[7] * f1 + E[8] * f2


def fmq_lowpass(xs, prm, fb0, fb1, fb2, dt):
    r"""The accelerometer low-pass of :func:`fmq_correct`, held in the inertial frame (its stages
    are turned with the body in :func:`fmq_predict`): one or two first-order stages of time
    constant :math:`\tau_s` = ``acc_lowpass``/``acc_lowpass_order``,
    :math:`\alpha = \Delta t/(\tau_s + \Delta t)`, :math:`F_1 \leftarrow F_1 + \alpha(f - F_1)`, then
    :math:`F_2 \leftarrow F_2 + \alpha(F_1 - F_2)`; both start at the first sample f.  Returns the last
    stage."""
    two = prm[_AL2] != 0.0
    if xs[_HAS_FN] == 0.0:
        xs[_HAS_FN], xs[_FN], xs[_FN + 1], xs[_FN + 2] = 1.0, fb0, fb1, fb2
        if two:
            xs[_FN2], xs[_FN2 + 1], xs[_FN2 + 2] = fb0, fb1, fb2
    else:
        a = dt / (prm[_ALST] + dt)
        lowpass3(xs, _FN, a, fb0, fb1, fb2)
        if two:
            lowpass3(xs, _FN2, a, xs[_FN], xs[_FN + 1], xs[_FN + 2])
    o = _FN2 if two else _FN
    return xs[o], xs[o + 1], xs[o + 2]


def fmq_predict(xs, prm, gx, gy, gz, dt):
    r"""FMQ's ``predict``: :math:`q \leftarrow q\otimes\exp(\hat\omega\Delta t)` normalised, the
    accelerometer low-pass turned with the body by :math:`E = e^{-[\hat\omega]_\times\Delta t}`,
    and :math:`P \leftarrow \Phi P\Phi^T + \mathrm{diag}(\sigma_g^2 I, \sigma_b^2 I)\Delta t`,
    :math:`\Phi = \begin{pmatrix}E & -I\Delta t\\ 0 & I\end{pmatrix}`: only its upper triangle (diagonal
    included) is computed, the lower one mirrored (:func:`_mirror`).  Returns dt (FMQ's correction keeps
    its own)."""
    xs[_HAS_GRAW], xs[_GRAW], xs[_GRAW + 1], xs[_GRAW + 2] = 1.0, gx, gy, gz
    wx, wy, wz = gx - xs[_BG], gy - xs[_BG + 1], gz - xs[_BG + 2]
    q = quat_multiply((xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3]), quat_from_rotvec(wx * dt, wy * dt, wz * dt))
    n = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3] = q[0] * n, q[1] * n, q[2] * n, q[3] * n
    xs[_DT] = dt
    E = rotvec_exp_scalar(-wx * dt, -wy * dt, -wz * dt)
    if xs[_HAS_FN] != 0.0:               # the accelerometer low-pass state turns with the body
        _turn3(xs, _FN, E)
        if prm[_AL2] != 0.0:
            _turn3(xs, _FN2, E)
    ns = int(prm[_NS])
    md = -dt
    T = [0.0] * 18
    # 1. T = Phi P, rows 0-2 only: E P[0:3] - dt P[3:6] (its rows 3-5, P[3:6], would enter only the lower
    #    triangle of T Phi^T)
    for i in range(3):
        for j in range(ns):
            t = E[3 * i] * xs[_P + j] + E[3 * i + 1] * xs[_P + 6 + j] + E[3 * i + 2] * xs[_P + 12 + j]
            if ns > 3:
                t = t + md * xs[_P + 6 * (i + 3) + j]
            T[6 * i + j] = t
    # 2. P = T Phi^T on the upper triangle (j >= i): top-left T[0:3] E^T - dt T[0:3, 3:6], top-right
    #    T[0:3, 3:6] itself, bottom-right P[3:6, 3:6] unchanged
    for i in range(3):
        for j in range(i, 3):
            t = T[6 * i] * E[3 * j] + T[6 * i + 1] * E[3 * j + 1] + T[6 * i + 2] * E[3 * j + 2]
            if ns > 3:
                t = t + T[6 * i + j + 3] * md
            xs[_P + 6 * i + j] = t
        for j in range(3, ns):
            xs[_P + 6 * i + j] = T[6 * i + j]
    # 3. + diag(sigma_g^2 I, sigma_b^2 I) dt
    qg = prm[_GN2] * dt
    for i in range(3):
        xs[_P + 7 * i] += qg
    if ns > 3:
        qb = prm[_GBN2] * dt
        for i in range(3, 6):
            xs[_P + 7 * i] += qb
    # 4. the lower triangle mirrored
    _mirror(xs, ns)
    return dt


def fmq_predict_no_gyro(xs, prm, dt):
    """FMQ's ``hold``: the attitude held, its covariance grown by 0.01 rad²/s; returns dt."""
    v = 0.01 * dt
    for i in range(3):
        xs[_P + 7 * i] += v
    return dt


def fmq_gap(xs, prm, dt):
    """FMQ's ``gap``: after a data gap P goes back to its prior, and the accelerometer's low-pass
    starts afresh: its state was turned with the body by the gyro, and the rotation during the gap
    is unknown (kept, it would hold a wrong direction for a few time constants, enough to pull the
    gyro bias off).  Returns dt."""
    fmq_prior(xs, prm)
    xs[_HAS_FN] = 0.0
    return dt


def fmq_rest(xs, rs, prm, rprm, a_ok, aux, auy, auz, an):
    r"""The rest update of :func:`fmq_correct`: the rest detector on the raw gyro of this step's prediction and the
    specific force :math:`a^u|a|`.  At rest each raw gyro component is a direct measurement of the
    bias, :math:`z = b + n`, :math:`H = (0\;\;e_i^T)`, :math:`r` = ``rest_gyro_noise``²/Δt, three
    sequential scalar updates :math:`u = Pe_{3+i}`, :math:`k = u/(u_{3+i} + r)`,
    :math:`P \leftarrow P - ku^T` (u read from, and P computed on, the upper triangle; the lower one
    mirrored after the three); leaving rest, the bias variances are opened to at least
    ``rest_bias_std``²."""
    has_g = xs[_HAS_GRAW] != 0.0
    gx, gy, gz = xs[_GRAW], xs[_GRAW + 1], xs[_GRAW + 2]
    xs[_HAS_GRAW] = 0.0
    was = xs[_AT_REST] != 0.0
    dt = xs[_DT]
    at = rest_update(rs, rprm, has_g, gx, gy, gz, a_ok, aux * an, auy * an, auz * an, dt)
    xs[_AT_REST] = 1.0 if at else 0.0
    if not at:
        if was and prm[_RBS2] > 0.0:
            v = prm[_RBS2]
            for j in range(3, 6):
                if xs[_P + 7 * j] < v:
                    xs[_P + 7 * j] = v
        return
    r = prm[_RGN2] / dt
    g = (gx, gy, gz)
    dx = [0.0] * 6
    u = [0.0] * 6
    for i in range(3):
        j = 3 + i
        for l in range(6):             # u = P e_j = column j, from the upper triangle (P[l][j] = P[j][l])
            u[l] = xs[_P + 6 * l + j] if l <= j else xs[_P + 6 * j + l]
        s = u[j] + r
        nu = g[i] - (xs[_BG + i] + dx[j])
        for l in range(6):
            k = u[l] / s
            dx[l] += k * nu
            for m in range(l, 6):      # P -= k u^T on the upper triangle
                xs[_P + 6 * l + m] = xs[_P + 6 * l + m] - k * u[m]
    _mirror(xs, 6)
    q = quat_multiply((xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3]), quat_from_rotvec(dx[0], dx[1], dx[2]))
    nq = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3] = q[0] * nq, q[1] * nq, q[2] * nq, q[3] * nq
    xs[_BG], xs[_BG + 1], xs[_BG + 2] = xs[_BG] + dx[3], xs[_BG + 1] + dx[4], xs[_BG + 2] + dx[5]


def _apply_rows(xs, prm, rows, nrows, na=None):
    r"""The sequential scalar updates of :func:`fmq_correct` (rows of 5: ν, H (3, the δθ block), r),
    then the correction folded into q and b; returns ``COV_RESET`` or 0.  Rows from ``na`` on are
    the field's (None: none are).

    A row with an infinite r is skipped (it carries no information; the Joseph form's
    :math:`r\,kk^T` would be ∞·0).  If P is no longer finite with a positive diagonal it goes back
    to its prior (``COV_RESET``), and a non-finite correction δx is dropped (``COV_RESET``).

    Per row: :math:`u = Ph`, :math:`s = h^Tu + r`, :math:`k = u/s`, :math:`v = \nu - h^T\delta x`,
    :math:`P \leftarrow P - ku^T`, :math:`\delta x \mathrel{+}= kv`.  With the bias lock (some
    :math:`|\nu|` > ``bias_lock``, gyro bias on) the bias rows of k are zero, a suboptimal gain, so
    the Joseph form :math:`P \leftarrow (I - kh^T)P(I - kh^T)^T + r\,kk^T`.  The same for a field row
    with ``rest`` while the vertical bias variance :math:`P_{b_zb_z}` is below
    :data:`REST_FIELD_FLOOR2` (the bias measured at rest is finer than the field can tell; the lower
    triangle mirrored first, the accelerometer's rows having updated only the upper one).  The new
    P is computed on its upper triangle only (diagonal included) and the lower one mirrored (:func:`_mirror`): P is
    exactly symmetric by construction."""
    ns = int(prm[_NS])
    st = 0
    lock = False
    if ns > 3:
        big = 0.0
        for a in range(nrows):
            v = abs(rows[5 * a])
            if v > big:
                big = v
        lock = big > prm[_BLOCK]
    floor = ns > 3 and prm[_HAS_REST] != 0.0 and na is not None
    whole = False                      # the lower triangle mirrored before a field row's Joseph form
    dx = [0.0] * 6
    u = [0.0] * 6
    k = [0.0] * 6
    hP = [0.0] * 6
    for a in range(nrows):
        nu, h0, h1, h2, r = rows[5 * a], rows[5 * a + 1], rows[5 * a + 2], rows[5 * a + 3], rows[5 * a + 4]
        if not r < math.inf:
            continue                   # no information (dt ~ 0 makes r = τ²σ²/Δt infinite): k = 0 exactly
        # 1. u = P h (h is zero past the δθ block), read from the upper triangle only, P[c][i] for P[i][c]
        #    (without the lock the lower triangle is stale until the mirror after the last row)
        u[0] = xs[_P] * h0 + xs[_P + 1] * h1 + xs[_P + 2] * h2
        u[1] = xs[_P + 1] * h0 + xs[_P + 7] * h1 + xs[_P + 8] * h2
        u[2] = xs[_P + 2] * h0 + xs[_P + 8] * h1 + xs[_P + 14] * h2
        for i in range(3, ns):
            u[i] = xs[_P + i] * h0 + xs[_P + 6 + i] * h1 + xs[_P + 12 + i] * h2
        # 2. innovation variance s, gain k, innovation v (after the rows applied so far)
        s = h0 * u[0] + h1 * u[1] + h2 * u[2] + r
        v = nu - (h0 * dx[0] + h1 * dx[1] + h2 * dx[2])
        for i in range(ns):
            k[i] = u[i] / s
        joseph = lock
        if not lock and floor and a >= na and xs[_P + 35] < REST_FIELD_FLOOR2:
            joseph = True
            if not whole:
                _mirror(xs, ns)
                whole = True
        if joseph:
            # 3a. suboptimal gain (bias rows zero) -> Joseph form: M = (I - k h^T) P in full (its rows' δθ
            #     columns give M h), then P = M (I - k h^T)^T + r k k^T on the upper triangle, mirrored at
            #     once (the next row's h^T P and M read whole rows)
            for i in range(3, ns):
                k[i] = 0.0
            for j in range(ns):
                hP[j] = h0 * xs[_P + j] + h1 * xs[_P + 6 + j] + h2 * xs[_P + 12 + j]
            for i in range(ns):
                for j in range(ns):
                    xs[_P + 6 * i + j] = xs[_P + 6 * i + j] - k[i] * hP[j]
            for i in range(ns):
                mh = xs[_P + 6 * i] * h0 + xs[_P + 6 * i + 1] * h1 + xs[_P + 6 * i + 2] * h2
                rk = r * k[i]
                for j in range(i, ns):
                    xs[_P + 6 * i + j] = xs[_P + 6 * i + j] - mh * k[j] + rk * k[j]
            _mirror(xs, ns)
        else:
            # 3b. P -= k u^T on the upper triangle
            for i in range(ns):
                for j in range(i, ns):
                    xs[_P + 6 * i + j] = xs[_P + 6 * i + j] - k[i] * u[j]
        # 4. the correction
        for i in range(ns):
            dx[i] += k[i] * v
    # 5. the lower triangle mirrored (with the lock a no-op: done after each row)
    _mirror(xs, ns)
    bad = False
    for i in range(ns):
        if not xs[_P + 7 * i] > 0.0:
            bad = True
        for j in range(ns):
            if not math.isfinite(xs[_P + 6 * i + j]):
                bad = True
    if bad:
        fmq_prior(xs, prm)
        st |= _COV_RESET
    if not (math.isfinite(dx[0]) and math.isfinite(dx[1]) and math.isfinite(dx[2]) and math.isfinite(dx[3])
            and math.isfinite(dx[4]) and math.isfinite(dx[5])):
        return st | _COV_RESET         # a correction that is not a number is dropped (never NaN out)
    q = quat_multiply((xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3]), quat_from_rotvec(dx[0], dx[1], dx[2]))
    nq = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    q0, q1, q2, q3 = q[0] * nq, q[1] * nq, q[2] * nq, q[3] * nq
    if not q0 >= 0.0:
        q0, q1, q2, q3 = -q0, -q1, -q2, -q3
    xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3] = q0, q1, q2, q3
    if ns > 3:
        xs[_BG], xs[_BG + 1], xs[_BG + 2] = xs[_BG] + dx[3], xs[_BG + 1] + dx[4], xs[_BG + 2] + dx[5]
    return st


def fmq_correct(xs, bs, prm, dtc, a_ok, aux, auy, auz, m_ok, mx, my, mz, w2, ctx):
    r"""FMQ's ``correct`` with :math:`a^u` (``a_ok``) and the compensated field m (``m_ok``) (``dtc`` and
    ``w2`` unused: the step is the last prediction's, kept in the state; ``ctx`` gives the rest
    detector's vectors): rest update, the accelerometer's low-pass and gates, the magnetometer's norm/dip gates and
    horizontal mode, the rows :math:`(\nu, [\hat v]_\times, r)` with
    :math:`r = \tau^2\sigma_g^2/\Delta t\,(1 + \ldots)` (class docstring), then
    :func:`_apply_rows`; the Euler angles of q last.  Returns the status bits."""
    st = 0
    an = xs[_ANORM]
    if prm[_HAS_REST] != 0.0:
        _, rs, _, rprm = ctx
        fmq_rest(xs, rs, prm, rprm, a_ok, aux, auy, auz, an)
    q = (xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3])
    dt = xs[_DT]
    rows = [0.0] * 30
    nrows = 0
    g2 = prm[_GN2] / dt
    va, Ha = measurement_rows(q, (0.0, 0.0, -1.0))
    grav = prm[_GRAV]
    if a_ok and prm[_ALP] > 0.0:
        # low-pass of the specific force held fixed in the inertial frame (fmq_predict turns it):
        # every valid sample enters, the gate below tests the low-passed vector
        fb0, fb1, fb2 = aux * an, auy * an, auz * an
        if abs(an - grav) > prm[_AGATE] * grav:
            st |= _ACC_NORM               # reported; the sample is only averaged, not used alone
        l0, l1, l2 = fmq_lowpass(xs, prm, fb0, fb1, fb2, dt)
        an = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        aux, auy, auz = l0 / an, l1 / an, l2 / an
    if a_ok:
        e = (an - grav) / grav
        if abs(e) > prm[_AGATE]:
            st |= _ACC_DISTURBED
            if xs[_HAS_FN] != 0.0:
                xs[_HOLD] = prm[_HOLDT]
        elif xs[_HOLD] > 0.0:
            # the low-pass still holds the disturbance: its norm returns to g before its direction
            xs[_HOLD] -= dt
            st |= _ACC_DISTURBED
        else:
            t = e / prm[_ASOFT]
            r = prm[_TA2] * g2 * (1.0 + t * t)
            au = (aux, auy, auz)
            d0, d1, d2 = aux - va[0], auy - va[1], auz - va[2]
            c2 = d0 * d0 + d1 * d1 + d2 * d2
            # gravity of g's norm 60° off the attitude (and, once so, still 30° off): the tilt is
            # not to be trusted
            if prm[_RANC2] < math.inf and (c2 > TILT_REANCHOR_CHORD2 or (xs[_TACC] > 0.0 and c2 > prm[_RANC2])):
                st |= _DEGRADED
                xs[_TACC] += dt
                if xs[_TACC] > prm[_RGTO]:
                    fmq_tilt_reanchor(xs, prm, aux, auy, auz, m_ok, mx, my, mz)
                    return st | _REANCHOR
            else:
                xs[_TACC] = 0.0
            for i in range(3):
                rows[5 * nrows:5 * nrows + 5] = (au[i] - va[i], Ha[i][0], Ha[i][1], Ha[i][2], r)
                nrows += 1
    na = nrows
    if m_ok:
        mn, en, ed = fmq_field_departures(prm, mx, my, mz, va)
        if abs(en) > prm[_MNGATE] or abs(ed) > prm[_MDGATE]:
            st |= _MAG_DISTURBED
        else:
            tn, td = en / prm[_MNSOFT], ed / prm[_MDSOFT]
            r = prm[_TM2] * g2 * (1.0 + tn * tn + td * td)
            hor = prm[_HOR] != 0.0 or (prm[_HUC] != 0.0 and prm[_COMP] != 0.0 and not fmq_bias_usable(bs, prm))
            if hor:
                hx, hy, hz = horizontal_component((mx, my, mz), (aux, auy, auz) if a_ok else va)
                ref = (prm[_MGH], prm[_MGH + 1], prm[_MGH + 2])
            else:
                hx, hy, hz = mx, my, mz
                ref = (prm[_MGU], prm[_MGU + 1], prm[_MGU + 2])
            hn = math.sqrt(hx * hx + hy * hy + hz * hz)
            eh = hn / prm[_MGHN] - 1.0 if hor else 0.0
            if abs(eh) > prm[_MNGATE]:
                # in horizontal mode the horizontal intensity is what must match the reference
                st |= _MAG_DISTURBED
            elif hn > 1e-3 * mn:
                th = eh / prm[_MNSOFT]
                r = r * (1.0 + th * th)
                vm, Hm = measurement_rows(q, ref)
                z = (hx / hn, hy / hn, hz / hn)
                d0, d1, d2 = z[0] - vm[0], z[1] - vm[1], z[2] - vm[2]
                use = True
                if d0 * d0 + d1 * d1 + d2 * d2 > prm[_RANC2]:
                    st |= _DEGRADED            # a plausible field 30° off the attitude: not to be trusted
                    xs[_TMAG] += dt
                    if guard_probation(bs):
                        # the bias filter has just re-anchored and not yet vouched for the field
                        # (a wrong sign looks like this for a few seconds): not used
                        st |= _MAG_GATED
                        use = False
                    elif xs[_TMAG] > prm[_RGTO]:
                        fmq_reanchor(xs, prm, a_ok, aux, auy, auz, mx, my, mz)
                        return st | _REANCHOR
                else:
                    xs[_TMAG] = 0.0
                for i in range(3 if use else 0):
                    rows[5 * nrows:5 * nrows + 5] = (z[i] - vm[i], Hm[i][0], Hm[i][1], Hm[i][2], r)
                    nrows += 1
            else:
                st |= _MAG_DEGENERATE
    if nrows:
        fmq_innovations(xs, rows, na, nrows, dt)
    if nrows > na and prm[_NS] > 3.0:
        fmq_bias_clock(xs, prm, vm, va, dt)
    else:
        xs[_BCLK] = 0.0
    fmq_error_memory(xs, prm, dt)
    if nrows:
        st |= _apply_rows(xs, prm, rows, nrows, na)
    xs[_E], xs[_E + 1], xs[_E + 2] = quat_to_euler((xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3]))
    return st


def fmq_innovations(xs, rows, na, nrows, dt):
    r"""The low-pass (:func:`~fieldahrs.gating.innovation_alpha`) of this sample's
    innovations ν (unit-vector components, ~ rad), the accelerometer's (the first ``na`` rows, 0 or
    3) and the field's (the others, 0 or 3) apart; a sensor without rows in the sample keeps its
    low-pass.  Noise averages out of it; what stays is an attitude error the filter has not
    explained (a gyro bias it has not learned yet, a field it follows): :func:`fmq_stds` adds its
    size to the reported standard deviations."""
    al = innovation_alpha(dt)
    for o, a0, a1 in ((_INNOV, 0, na), (_INNOV + 3, na, nrows)):
        if a1 - a0 == 3:
            lowpass3(xs, o, al, rows[5 * a0], rows[5 * a0 + 5], rows[5 * a0 + 10])


def fmq_bias_clock(xs, prm, vm, va, dt):
    r"""The bias lock's expiry, on a sample whose field rows are applied (gyro bias on), after
    :func:`fmq_innovations`: the heading part of the field's low-passed innovation ε, the rotation
    :math:`\hat v_m\times\varepsilon` about the vertical :math:`\hat v_a` (q's, in the body frame)
    scaled to an innovation, :math:`|(\hat v_m\times\varepsilon)\cdot\hat v_a|/h` with
    :math:`h = \sqrt{1 - (\hat v_m\cdot\hat v_a)^2}` (for a heading error ψ both are ψh), and the
    accelerometer's low-passed innovation :math:`\varepsilon_a` (for a tilt error θ,
    :math:`|\varepsilon_a|` = θ), each compared with ``bias_lock``.  While either is over, a clock
    runs; once it has run for :data:`BIAS_OPEN_TAUS` tau_mag, a disagreement the attitude
    correction has not removed is a gyro bias the lock kept out: the bias variances are opened to
    at least their prior ``bias_std0``² (the cross terms kept, P stays positive definite) and the
    clock starts again.

    Only the heading part of the field's innovation: a tilt error the low-passed accelerometer
    carries (a translation) also turns the field, but the accelerometer, not the gyro bias, is what
    is wrong then.  The accelerometer's own disagreement is a translation only while the vehicle
    accelerates one way, which on a vehicle that turns and surges back and forth does not last
    3 tau_mag; a gyro bias about a horizontal axis does (it tilts the attitude by about the bias
    times tau_acc, over the lock for a bias above about 1 °/s)."""
    o = _INNOV + 3
    e0, e1, e2 = xs[o], xs[o + 1], xs[o + 2]
    x = (vm[1] * e2 - vm[2] * e1) * va[0] + (vm[2] * e0 - vm[0] * e2) * va[1] + (vm[0] * e1 - vm[1] * e0) * va[2]
    d = vm[0] * va[0] + vm[1] * va[1] + vm[2] * va[2]
    hh = 1.0 - d * d
    a0, a1, a2 = xs[_INNOV], xs[_INNOV + 1], xs[_INNOV + 2]
    t2 = a0 * a0 + a1 * a1 + a2 * a2            # theta^2, the tilt disagreement squared
    c = prm[_BLOCK]
    head = hh > 0.0 and x * x > c * c * hh
    if not (head or t2 > c * c):
        xs[_BCLK] = 0.0
        return
    xs[_BCLK] += dt
    if xs[_BCLK] > prm[_BOPEN]:
        xs[_BCLK] = 0.0
        v = prm[_VB0]
        for j in range(3, 6):
            if xs[_P + 7 * j] < v:
                xs[_P + 7 * j] = v


def fmq_error_memory(xs, prm, dt):
    r"""e², what the std adds to P: the size of the low-passed innovations
    (:func:`~fieldahrs.gating.innovation_variance`), or the e² of earlier samples decayed at the
    pace the field corrects the attitude, :math:`e \leftarrow e\,\tau/(\tau + \Delta t)`,
    τ = ``tau_mag``, where that is larger.  An error the innovations revealed is corrected at that
    pace, not at the low-pass's; the innovation itself can pass through zero while the error is
    largest (a disturbance that recedes while the attitude it pulled lags), and the std must not
    fall with it."""
    e2 = innovation_variance(xs, _INNOV, 1.0)
    tau = math.sqrt(prm[_TM2])
    d = tau / (tau + dt)
    m = xs[_EMEM] * d * d
    xs[_EMEM] = e2 if e2 > m else m


def fmq_stds(xs):
    r"""The reported standard deviations of the three attitude error angles: :math:`\sqrt{P_{ii} + e^2}`, e² the
    larger of the two low-passed innovations' squared norms (:func:`fmq_innovations`,
    :func:`~fieldahrs.gating.innovation_variance`, the field's as it is: h2 = 1).  P alone says how
    well the filter would know the attitude if its model held; e says by how much the sensors have
    disagreed with it of late.  The field's innovation is not read as a heading here (as FM's is):
    on BROAD a good part of it is the lab field's non-uniformity, a dip FMQ cannot and need not
    follow, and read as heading it makes σ three times the error (median σ 6.6° at 1.3° RMSE on
    trial 01; error > max(3σ, 3°) on 0.3 % of the samples instead of 0.7 %)."""
    e2 = xs[_EMEM]
    return tuple(math.sqrt(max(xs[_P + 7 * i], 0.0) + e2) for i in range(3))


def fmq_reanchor(xs, prm, a_ok, aux, auy, auz, mx, my, mz):
    r"""The field, a plausible Earth field (it passed the bias filter's guard and FMQ's norm and dip
    tests), has disagreed with the attitude by over 30° for ``gate_timeout`` (and the bias filter's
    last re-anchor is off probation: during it such a field is not used, ``MAG_GATED``): the attitude is what
    is wrong (a gyro glitch turned it).  q from the field attitude of this sample (:func:`accel_tilt`
    of the low-passed a^u, or q's tilt without one, then :func:`tilt_yaw` of the compensated field
    m), the attitude block of P back to its prior (no cross terms), the gyro bias and its
    covariance kept (``GATE_REANCHOR``)."""
    if a_ok:
        phi, theta = accel_tilt((aux, auy, auz))
    else:
        phi, theta = xs[_E], xs[_E + 1]
    fmq_anchor(xs, prm, phi, theta, tilt_yaw(phi, theta, (mx, my, mz), prm[_DECL]))


def fmq_tilt_reanchor(xs, prm, aux, auy, auz, m_ok, mx, my, mz):
    r"""The low-passed specific force, of g's norm, has disagreed with the attitude's gravity by
    over 60° (:data:`TILT_REANCHOR_CHORD2`), and since then by over 30° (the accelerometer's rows
    pull the tilt back meanwhile), for ``gate_timeout``: the tilt is what is wrong (a gyro
    glitch about a horizontal axis turned it; the field cannot say so, since its dip is tested
    against that gravity; an acceleration that leans the specific force so far for so long is not
    a vehicle's).  Roll and
    pitch from a^u (:func:`accel_tilt`); yaw from the compensated field m where it is a plausible
    Earth field against the *measured* gravity (the bias filter passed it, ``m_ok``, and its norm
    and its dip with a^u are within ``mag_norm_gate`` and ``mag_dip_gate``), else q's yaw
    (:func:`fmq_anchor`, ``GATE_REANCHOR``)."""
    phi, theta = accel_tilt((aux, auy, auz))
    psi = xs[_E + 2]
    if m_ok:
        _, en, ed = fmq_field_departures(prm, mx, my, mz, (aux, auy, auz))
        if abs(en) <= prm[_MNGATE] and abs(ed) <= prm[_MDGATE]:
            psi = tilt_yaw(phi, theta, (mx, my, mz), prm[_DECL])
    fmq_anchor(xs, prm, phi, theta, psi)


def fmq_field_departures(prm, mx, my, mz, up):
    """``(|m|, e_n, e_d)`` of the compensated field m: its norm, the norm's relative departure
    from the reference's, :math:`|m|/|m_g| - 1`, and its dip's, :math:`\\arcsin(m \\cdot (-u)/|m|) -
    \\delta_g` (rad), against the gravity of the unit specific force ``up`` (u: the attitude's
    prediction or a measurement)."""
    mn = math.sqrt(mx * mx + my * my + mz * mz)
    c = (mx * -up[0] + my * -up[1] + mz * -up[2]) / mn
    dip = trig.asin(-1.0 if c < -1.0 else (1.0 if c > 1.0 else c))
    return mn, mn / prm[_MGN] - 1.0, dip - prm[_DIPREF]


def fmq_anchor(xs, prm, phi, theta, psi):
    """q at the Euler angles (φ, θ, ψ), P's attitude block back to its prior
    (:func:`fmq_open_attitude`), the gyro bias and its covariance kept, both re-anchor clocks at 0."""
    q = euler_to_quat(phi, theta, psi)
    xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3] = q
    xs[_E], xs[_E + 1], xs[_E + 2] = quat_to_euler(q)
    fmq_open_attitude(xs, prm)
    xs[_TMAG] = xs[_TACC] = 0.0


def fmq_open_attitude(xs, prm):
    """P's attitude block back to its prior ``P0``, its cross terms with the gyro bias zero."""
    for i in range(3):
        for j in range(6):
            xs[_P + 6 * i + j] = 0.0
            xs[_P + 6 * j + i] = 0.0
    xs[_P], xs[_P + 7], xs[_P + 14] = prm[_P0], prm[_P0 + 1], prm[_P0 + 2]


#: where FMQ's vectors keep what the front-end reads (its own parameter layout), and its hooks
FMQ_FRONT = Front(_INIT, _GRAV, _DECL, _ANORM, fmq_gyro_for_bias, fmq_mag_sample, fmq_bias_applied)


def fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
    """One sample of FMQ on its state vectors; returns the status bits.

    ``xs`` FMQ's state, ``es`` the ellipsoid fit's (:mod:`fieldahrs.magcal`), ``rs`` the rest
    detector's (:mod:`fieldahrs.rest`), ``bs`` the §3.2 bias filter's (:mod:`fieldahrs.magbias`),
    and their parameter vectors.  The front-end :func:`fieldahrs.front.sample` (the sequence is
    described there) with FMQ's parts (:func:`fmq_init`, :func:`fmq_gap`, :func:`fmq_predict`,
    :func:`fmq_predict_no_gyro`, :func:`fmq_correct`) and front (:data:`FMQ_FRONT`: |a| kept in
    the state, :func:`fmq_gyro_for_bias`, :func:`fmq_mag_sample`, :func:`fmq_bias_applied`);
    ``(es, rs, eprm, rprm)`` is the context passed to the parts that take it.
    """
    return sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, lost_nothing, fmq_init, fmq_gap,
                  fmq_predict, fmq_predict_no_gyro, fmq_correct, FMQ_FRONT, (es, rs, eprm, rprm))


def fmq_outputs(xs, bs, prm, out):
    """Everything the FMU publishes after a step, into ``out`` (13 floats): roll, pitch, yaw,
    quaternion (w, x, y, z), the §3.2 filter's bias estimate (3, zeros without compensation: what
    :attr:`~fieldahrs.base.Estimator.mag_bias` and ``run()`` report), and the standard deviations
    of the three attitude error angles (:func:`fmq_stds`)."""
    out[0], out[1], out[2] = xs[_E], xs[_E + 1], xs[_E + 2]
    out[3], out[4], out[5], out[6] = xs[_Q], xs[_Q + 1], xs[_Q + 2], xs[_Q + 3]
    if prm[_COMP] != 0.0:
        out[7], out[8], out[9] = bs[3], bs[4], bs[5]
    else:
        out[7] = out[8] = out[9] = 0.0
    out[10], out[11], out[12] = fmq_stds(xs)


def fmq_run(xs, es, rs, bs, prm, eprm, rprm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
    """:func:`fmq_step` over N samples (arrays (N, 3) and dts (N,)), filling the output arrays
    (:func:`~fieldahrs.front.sample_run`)."""
    def step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
        return fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)
    sample_run(step, fmq_outputs, xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std)


class FMQ(Estimator):
    r"""Multiplicative quaternion EKF on the field measurements, with gyro-bias states and gating.

    Parameters
    ----------
    mag_ref : (3,)
        Reference field, NED µT.
    bias_compensation : bool
        Magnetometer bias filter (default on).
    horizontal_mag : bool
        Use only the horizontal magnetic component (eqs. 46-49).
    gyro_bias : bool
        Estimate a gyro bias (6-state filter) or not (3 states).
    gyro_noise : float
        Gyro noise density σ_g, rad/s/√Hz (attitude random walk).
    gyro_bias_noise : float
        Bias random-walk density σ_b, rad/s²/√Hz.  (vqf's ``biasForgettingTime``, 0.1 °/s in
        100 s, would be 1.75e-4; tried with ``rest``: BROAD 32 1.82 -> 1.28° but 04/15/21 worse,
        2.00/2.97/4.33°, and a magnet passing by in simulation 4.6 -> 5.7° of heading; kept 5e-5.)
    tau_acc, tau_mag : float
        Correction time constants (s) of the accelerometer and magnetometer.  The per-sample
        variance of each normalised component is :math:`r = \tau^2\sigma_g^2/\Delta t`, which gives
        a steady-state time constant of about τ whatever the sampling rate (a random walk of
        density σ_g observed with noise r: τ = sqrt(r Δt)/σ_g).
    acc_gate, acc_soft : float
        Accelerometer gate and inflation scale (fractions of g), applied to the norm of the
        low-passed specific force (to the raw sample when ``acc_lowpass`` is 0).
    mag_norm_gate, mag_dip_gate : float
        Magnetometer gates: relative norm departure and dip departure (rad).
    P0 : (3,)
        Prior variances of the three attitude error angles, rad².
    bias_std0 : float
        Prior standard deviation of each gyro-bias component, rad/s: how far the turn-on bias of
        the gyro may be from zero.  Default 0.5 °/s (vqf's ``biasSigmaInit``; vqf measures
        about 0.1, 0.1 and 0.45 °/s on BROAD's IMU at rest).  The prior decides how much of the
        first seconds' disagreements the bias takes: with a prior of 1.15 °/s, a vehicle that
        accelerates away from rest (0.25 m/s² for 4 s reads as 1.5° of pitch) while its hard iron
        is not yet resolved writes about 1 °/s into the z bias and keeps it (``bias_lock``); the
        §3.2 filter, turning its field with that rate on a straight leg, then absorbs the
        horizontal field into its hard-iron estimate (tens of degrees of yaw in the survey of
        :mod:`fieldahrs.studies.soak`).  With 0.5 °/s the z bias error stays below 0.03 °/s there.
    acc_lowpass : float
        Time constant (s) of a low-pass of the specific force held fixed in the inertial frame
        (its state is turned with the body by the gyro each step), where gravity is constant and
        oscillating accelerations average out — the idea vqf uses; its direction is the
        accelerometer measurement.  Every valid sample enters it (the front end's ``acc_tol``
        norm test is then off): dropping the strongly accelerated samples first would bias the
        average.  0 uses the raw sample, gated by ``acc_gate``.  With the average free of
        vehicle acceleration, the accelerometer correction can be fast: ``tau_acc`` 3 s (vqf's
        value).  What passes of a translation is about Δv/τ (a tilt of Δv/(gτ), tested).  It is
        the sum of the stages' time constants (``acc_lowpass_order``), so the low-pass's delay
        (and the window over which the gyro's errors enter it) is τ whatever the order.  Longer
        windows (two stages) help no trial much and cost the slow rotations 01/04 0.1-0.2° (2 s:
        1.44/1.55° instead of 1.33/1.37°; the gyro's errors over the longer window: the
        one-stage low-passed vertical against the truth on 04, with vqf's bias, is 0.62° at 1 s,
        0.66° at 2 s, 0.76° at 3 s); 1 s stays.  (The
        37-55° of yaw in the survey's first turns that 2 s once showed came from the gyro-bias
        prior, see ``bias_std0``, not from the low-pass.)
    acc_lowpass_order : int
        Stages of that low-pass, 1 or 2, each a first-order stage of time constant
        τ/``acc_lowpass_order`` (:func:`fmq_lowpass`), turned with the body like the first.  What
        a first-order stage leaves of a translation is :math:`(v - \bar v)/\tau`, the velocity's
        departure from its own average; two stages leave :math:`(\bar v_1 - \bar v_2)/\tau_s`,
        the departure of the once- from the twice-averaged velocity: a back-and-forth
        acceleration at ω is divided by :math:`1 + (\omega\tau_s)^2` instead of
        :math:`\sqrt{1 + (\omega\tau)^2}` (tested against these gains; vqf low-passes with a
        second-order Butterworth filter for the same reason).  At 1 Hz with τ = 1 s that is
        0.092 of the acceleration instead of 0.157, so a 2 g heave stays inside ``acc_gate``
        (tested) and the accelerometer keeps correcting the gyro.  The vertical measured on
        BROAD against the truth (vqf's bias): trial 15 (fast translation) 8.5° RMS with one stage,
        4.4° with two; 01 and 04 0.54/0.62° -> 0.48/0.59°.  FMQ on BROAD 01/04/06/15/21/30/32 with
        two stages instead of one: 1.33/1.37/2.00/1.89/4.11/1.79/1.32° (mean 1.97°) instead of
        1.34/1.37/1.99/3.22/4.18/2.04/1.29° (2.20°); 1 is the low-pass FMQ had before.
    acc_hold : float
        After the low-passed specific force failed the gate, the accelerometer stays out for
        ``acc_hold`` × ``acc_lowpass`` seconds more: the low-pass still holds the disturbance
        (its norm returns to g before its direction does; after 2 time constants 14 % of it is
        left).  A 1 s burst of 3 g then costs 4° of attitude instead of 18°.
    bias_lock : float
        A sample with any scalar innovation larger than this (a unit-vector component, ~ rad)
        does not update the gyro bias: far from convergence the error is attitude, not bias.
        A heading disagreement of the field that outlasts the attitude correction (3 tau_mag) is
        a bias after all: it opens the bias variances (:func:`fmq_bias_clock`).
        Known limitation: the per-sample test also censors noise.  With the
        horizontal field (``horizontal_until_confident``, at rest before the hard iron is
        observable) the unit vector's noise is :math:`|m_g|/|m_{g,h}|` times the whole field's,
        on BROAD about 0.045 rad: a quarter of the samples lock, those left to the bias are the
        ones whose noise opposed its drift, and the vertical gyro bias stays off by up to 65 % of
        itself after 40 s at rest (``tests/test_fmq.py``, xfail), by 0.15 °/s on BROAD 32.
    bias_confidence : float
        The magnetometer-bias estimate is applied only in the directions in which its standard
        deviation is below this (µT; the eigenvectors of its covariance), whole once it is below on
        every axis; before, the raw field is used (the bias is unobservable along the axis of
        rotation and its estimate wanders with any gyro error).
    bias_directions : bool
        Apply the confident directions before all of them are (default); False waits for all.
    horizontal_until_confident : bool
        Until the bias estimate is confident on every axis, use only the horizontal part of the
        compensated field (eqs. 46-49), gated and weighted by its intensity against the
        reference's horizontal intensity (``mag_norm_gate``, ``mag_norm_soft``): a vehicle turning
        on a level course observes the hard iron across its vertical axis long before along it,
        and the unresolved vertical part tilts the field's direction; its horizontal part, which
        gives the heading, is clean.
    bias_floor : float
        f, a fraction of the reference field's norm: a bias estimate shorter than
        :math:`f|m_g|` is not applied, one longer than :math:`2f|m_g|` is applied whole, and
        between the two the applied part ramps up linearly, :math:`\hat b\,(|\hat b|/(f|m_g|) - 1)`.
        A hard-iron-only model fitted to a real sensor absorbs its unmodelled errors: a few per
        cent of soft iron and the factory calibration's residue make the estimate wander by
        1-2 µT (|m_g| ≈ 43 µT) on an undisturbed sensor, and 1 µT across a horizontal field of
        15 µT is 4° of heading.  A magnet near the sensor gives tens of µT and is removed whole.
        0 applies the whole estimate.
    ellipsoid : bool, dict or EllipsoidFit
        The hard iron below that floor comes from the field's norm instead: an online ellipsoid
        fit of the raw magnetometer (:class:`~fieldahrs.magcal.EllipsoidFit`, default on; a dict
        gives its arguments).  Once it is accepted its centre c is subtracted, and the floor rule
        above applies to the §3.2 estimate's departure from c.  Its centre does not depend on
        the soft iron, so it resolves the sub-µT hard iron that the gyro-based filter cannot.
        Used only with ``bias_compensation``.
    rest : bool, dict or RestDetector
        Rest detection (:class:`~fieldahrs.rest.RestDetector`, vqf's thresholds; True turns it
        on, a dict gives its arguments; default off: on the BROAD development trials the right
        rest bias unmasks an offset between the rest place's and the motion volume's field, see
        ``docs/fmq-broad.md``).  While at rest the true rate is zero, so each raw gyro sample is a
        direct measurement of the gyro bias, :math:`z = \omega = b + n`, :math:`H = (0\;\; I)`,
        with the white-noise variance of one sample, ``rest_gyro_noise``²/Δt (after T s at rest
        the bias std is about rest_gyro_noise/√T: 0.003 °/s after 10 s).  The hard iron applied stays what it was when the rest
        began (``rest_hold``: a resting sensor gives no information on it; the §3.2 estimate
        wanders meanwhile), and the ellipsoid fit takes no sample below its ``min_rate``.
        Needs ``gyro_bias``.
    rest_gyro_noise : float
        White-noise density of the gyro at rest, rad/s/√Hz: the sensor's own rate noise, not
        ``gyro_noise`` (which also stands for the scale-factor, misalignment and vibration errors
        of a moving sensor).  Default 1.75e-4 = 0.01 °/s/√Hz, a consumer MEMS datasheet figure
        (InvenSense MPU-9250's rate noise spectral density); BROAD's IMU measures about 1e-4 at rest.
    mag_delay : float
        Latency of the magnetometer against the gyro, s (0: none).  The magnetometer then sees
        the field as it was ``mag_delay`` ago, so the §3.2 bias filter rotates its field state
        with the gyro rate of that many samples earlier (``round(mag_delay/dt)``), which is
        its exact model for a pure delay.

    Examples
    --------
    A minute of tumbling seen through a 6/-4/9 µT hard iron, removed by the §3.2 bias filter:

    >>> import numpy as np, fieldahrs as fa
    >>> from fieldahrs.sim.synthetic import tumbling
    >>> m = tumbling(duration=60.0, mag_bias=(6.0, -4.0, 9.0))
    >>> r = fa.run(fa.FMQ(), m.gyro, m.acc, m.mag, m.dt)
    >>> int(r.status[-1]), np.round(r.mag_bias[-1], 1).tolist()
    (0, [6.0, -4.0, 9.0])
    """

    name = "FMQ"
    has_covariance = True

    #: attributes that enter the parameter vector (setting one rebuilds it before the next step)
    _PARAMS = frozenset(("horizontal_mag", "gyro_bias", "gyro_noise", "gyro_bias_noise", "tau_acc", "tau_mag",
                         "acc_gate", "acc_soft", "mag_norm_gate", "mag_dip_gate", "mag_norm_soft", "mag_dip_soft",
                         "P0", "bias_std0", "bias_confidence", "acc_lowpass", "bias_lock", "bias_floor", "acc_hold",
                         "bias_directions", "horizontal_until_confident", "ellipsoid", "rest", "mag_delay",
                         "hard_iron_step", "rest_hold", "rest_bias_std", "rest_gyro_noise", "acc_lowpass_order",
                         "gravity", "acc_tol", "dt_max", "_ranges", "bias_compensation", "_degenerate2", "_mgu",
                         "_mg_h", "_dip_ref", "_mgh_norm", "_mg_norm", "declination", "gate_chi2", "gate_timeout"))

    def __init__(self, mag_ref=None, *, bias_compensation=True, horizontal_mag=False, gyro_bias=True,
                 gyro_noise=0.002, gyro_bias_noise=5e-5, tau_acc=3.0, tau_mag=6.0, acc_gate=0.3, acc_soft=0.05,
                 mag_norm_gate=0.25, mag_dip_gate=math.radians(12.0), mag_norm_soft=0.05,
                 mag_dip_soft=math.radians(3.0), P0=(0.05, 0.05, 0.5), bias_std0=math.radians(0.5), bias_confidence=1.0,
                 acc_lowpass=1.0, bias_lock=0.05, bias_floor=0.05, acc_hold=2.0, ellipsoid=True,
                 bias_directions=True, horizontal_until_confident=True, rest=False, rest_gyro_noise=1.75e-4,
                 mag_delay=0.0, hard_iron_step=True, rest_bias_std=math.radians(0.03), rest_hold=True,
                 acc_lowpass_order=2, **kw):
        object.__setattr__(self, "_prm", None)
        self._xs = state_vector([0.0] * FMQ_STATE_SIZE)
        self.horizontal_mag = bool(horizontal_mag)
        self.gyro_bias = bool(gyro_bias)
        self.gyro_noise = _positive("gyro_noise", gyro_noise)
        self.gyro_bias_noise = _positive("gyro_bias_noise", gyro_bias_noise, allow_zero=True)
        self.tau_acc = _positive("tau_acc", tau_acc)
        self.tau_mag = _positive("tau_mag", tau_mag)
        self.acc_gate = _positive("acc_gate", acc_gate)
        self.acc_soft = _positive("acc_soft", acc_soft)
        self.mag_norm_gate = _positive("mag_norm_gate", mag_norm_gate)
        self.mag_dip_gate = _positive("mag_dip_gate", mag_dip_gate)
        self.mag_norm_soft = _positive("mag_norm_soft", mag_norm_soft)
        self.mag_dip_soft = _positive("mag_dip_soft", mag_dip_soft)
        self.P0 = tuple(_positive(f"P0[{i}]", v) for i, v in enumerate(P0))
        if len(self.P0) != 3:
            raise ValueError(f"P0 must have 3 components, got {len(self.P0)}")
        require("bias_std0", bias_std0)                   # the FMU's gyro_bias_std0
        self.bias_std0 = _positive("bias_std0", bias_std0)
        self.bias_confidence = _positive("bias_confidence", bias_confidence)
        require("acc_lowpass", acc_lowpass)
        self.acc_lowpass = _positive("acc_lowpass", acc_lowpass, allow_zero=True)
        require("acc_lowpass_order", acc_lowpass_order)
        if acc_lowpass_order not in (1, 2) or isinstance(acc_lowpass_order, bool):
            raise ValueError(f"acc_lowpass_order must be 1 or 2, got {acc_lowpass_order!r}")
        self.acc_lowpass_order = int(acc_lowpass_order)
        self.bias_lock = _positive("bias_lock", bias_lock)
        self.bias_floor = _positive("bias_floor", bias_floor, allow_zero=True)
        self.acc_hold = _positive("acc_hold", acc_hold, allow_zero=True)
        self.bias_directions = bool(bias_directions)
        self.horizontal_until_confident = bool(horizontal_until_confident)
        if isinstance(ellipsoid, EllipsoidFit):
            self.ellipsoid = ellipsoid
        elif isinstance(ellipsoid, dict):
            self.ellipsoid = EllipsoidFit(**ellipsoid)
        elif ellipsoid is True or ellipsoid is False or ellipsoid is None:
            self.ellipsoid = EllipsoidFit() if ellipsoid else None
        else:
            raise ValueError(f"ellipsoid must be a bool, a dict of EllipsoidFit arguments or an EllipsoidFit, "
                             f"got {ellipsoid!r}")
        if isinstance(rest, (RestDetector, dict)) and not self.gyro_bias:
            raise ValueError("rest detection measures the gyro bias: it needs gyro_bias=True")
        if isinstance(rest, RestDetector):
            self.rest = rest
        elif isinstance(rest, dict):
            self.rest = RestDetector(**rest)
        elif rest is True or rest is False or rest is None:
            self.rest = RestDetector() if rest and self.gyro_bias else None
        else:
            raise ValueError(f"rest must be a bool, a dict of RestDetector arguments or a RestDetector, got {rest!r}")
        require("mag_delay", mag_delay)
        self.mag_delay = _positive("mag_delay", mag_delay, allow_zero=True)
        if self.mag_delay > MAG_DELAY_MAX:
            raise ValueError(f"mag_delay must be at most {MAG_DELAY_MAX} s (the delay line holds {MAX_LAG} "
                             f"samples), got {mag_delay!r}")
        self.hard_iron_step = bool(hard_iron_step)
        self.rest_hold = bool(rest_hold)
        self.rest_bias_std = _positive("rest_bias_std", rest_bias_std, allow_zero=True)
        self.rest_gyro_noise = _positive("rest_gyro_noise", rest_gyro_noise)
        # the vectors of an absent ellipsoid fit or rest detector (never read: their flags are off)
        self._es0 = state_vector([0.0] * ELLIPSOID_STATE_SIZE)
        self._ep0 = state_vector([0.0] * ELLIPSOID_PARAM_SIZE)
        self._rs0 = state_vector([0.0] * REST_STATE_SIZE)
        self._rp0 = state_vector([0.0] * REST_PARAM_SIZE)
        kw.setdefault("acc_tol", math.inf if self.acc_lowpass > 0 else self.acc_gate)
        kw.setdefault("bias_compensation", bias_compensation)
        if mag_ref is None:
            super().__init__(**kw)
        else:
            super().__init__(mag_ref, **kw)

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name in FMQ._PARAMS:
            object.__setattr__(self, "_prm", None)

    def _on_mag_ref(self):
        self._mg_h = horizontal_reference(self._mag_ref) if (self.horizontal_mag or self.horizontal_until_confident) \
            else (0.0, 0.0, 0.0)
        self._dip_ref = trig.asin(max(-1.0, min(1.0, self._mgu[2])))
        self._mgh_norm = norm2(self._mag_ref[0], self._mag_ref[1])

    def _params(self):
        """The parameter vector of :func:`fmq_step` (rebuilt after a parameter changed)."""
        p = [0.0] * FMQ_PARAM_SIZE
        p[_GRAV], p[_ATOL], p[_DTMAX] = self.gravity, self.acc_tol, self.dt_max
        p[_RANGES:_RANGES + 3] = self._ranges
        p[_COMP], p[_DEGEN], p[_NS] = float(self.bias_compensation), self._degenerate2, float(self._n)
        p[_GN2], p[_GBN2] = self.gyro_noise * self.gyro_noise, self.gyro_bias_noise * self.gyro_bias_noise
        p[_TA2], p[_TM2] = self.tau_acc * self.tau_acc, self.tau_mag * self.tau_mag
        p[_AGATE], p[_ASOFT], p[_MNGATE], p[_MDGATE] = self.acc_gate, self.acc_soft, self.mag_norm_gate, self.mag_dip_gate
        p[_MNSOFT], p[_MDSOFT] = self.mag_norm_soft, self.mag_dip_soft
        p[_P0:_P0 + 3] = self.P0
        p[_VB0], p[_CONF2] = self.bias_std0 * self.bias_std0, self.bias_confidence * self.bias_confidence
        p[_ALP], p[_BLOCK], p[_FLOOR] = self.acc_lowpass, self.bias_lock, self.bias_floor * self._mg_norm
        p[_HOLDT] = self.acc_hold * self.acc_lowpass
        p[_BDIR], p[_HUC] = float(self.bias_directions), float(self.horizontal_until_confident)
        p[_HAS_ELL], p[_HAS_REST] = float(self.ellipsoid is not None), float(self.rest is not None)
        p[_MDELAY], p[_HISTEP], p[_RHOLD] = self.mag_delay, float(self.hard_iron_step), float(self.rest_hold)
        p[_RBS2], p[_RGN2] = self.rest_bias_std * self.rest_bias_std, self.rest_gyro_noise * self.rest_gyro_noise
        p[_HOR] = float(self.horizontal_mag)
        p[_MGU:_MGU + 3] = self._mgu
        p[_MGH:_MGH + 3] = self._mg_h
        p[_DIPREF], p[_MGHN], p[_MGN], p[_DECL] = self._dip_ref, self._mgh_norm, self._mg_norm, self.declination
        p[_ALST], p[_AL2] = self.acc_lowpass / self.acc_lowpass_order, float(self.acc_lowpass_order == 2)
        p[_RANC2] = REANCHOR_CHORD2 if self.gate_chi2 < math.inf else math.inf   # gate=False: never
        p[_RGTO] = self.gate_timeout
        p[_BOPEN] = BIAS_OPEN_TAUS * self.tau_mag
        p = state_vector([float(v) for v in p])
        object.__setattr__(self, "_prm", p)
        return p

    def _vectors(self):
        """(xs, es, rs, bs, prm, eprm, rprm, bprm): the arguments of :func:`fmq_step`."""
        prm = self._prm if self._prm is not None else self._params()
        e, r, bf = self.ellipsoid, self.rest, self.bias_filter
        es, ep = (self._es0, self._ep0) if e is None else (e._s, e._params())
        rs, rp = (self._rs0, self._rp0) if r is None else (r._s, r._params())
        return self._xs, es, rs, bf._a, prm, ep, rp, bf._p

    # ------------------------------------------------------------ state images (fieldahrs.image)
    _IMAGE_METHOD = 6

    def _image_vectors(self):
        """The state vectors of a state image, in its order: FMQ's, the ellipsoid fit's, the rest
        detector's (their placeholders when off), the bias filter's."""
        xs, es, rs, bs = self._vectors()[:4]
        return [xs, es, rs, bs]

    # ------------------------------------------------------------ state
    @property
    def _n(self):
        return 6 if self.gyro_bias else 3

    @property
    def initialised(self) -> bool:
        return bool(self._xs[_INIT] != 0.0)

    @initialised.setter
    def initialised(self, v):
        self._xs[_INIT] = 1.0 if v else 0.0

    def _reset_state(self):
        xs, es, rs, bs, prm, ep, rp, bp = self._vectors()
        fmq_reset_state(xs, es, rs, prm, ep)

    def _initialise(self, x):
        fmq_init(self._xs, self._prm if self._prm is not None else self._params(), *(float(v) for v in x))

    @property
    def attitude(self):
        xs = self._xs
        return (float(xs[_E]), float(xs[_E + 1]), float(xs[_E + 2]))

    def _quat(self):
        xs = self._xs
        return (float(xs[_Q]), float(xs[_Q + 1]), float(xs[_Q + 2]), float(xs[_Q + 3]))

    def _std(self):
        xs = self._xs
        return tuple(float(v) for v in fmq_stds(xs))

    @property
    def P(self) -> np.ndarray:
        """Error-state covariance (n x n: δθ, and δb with ``gyro_bias``)."""
        n = self._n
        return np.array(self._xs[_P:_P + 36], dtype=float).reshape(6, 6)[:n, :n].copy()

    @property
    def x(self) -> np.ndarray:
        """State: the quaternion (w, x, y, z), then the gyro bias (rad/s) with ``gyro_bias``."""
        xs = self._xs
        q = [float(v) for v in xs[_Q:_Q + 4]]
        return np.array(q + [float(v) for v in xs[_BG:_BG + 3]] if self.gyro_bias else q)

    @property
    def gyro_bias_estimate(self) -> np.ndarray:
        return np.array(self._xs[_BG:_BG + 3], dtype=float)

    @property
    def applied_mag_bias(self) -> np.ndarray:
        """The hard iron subtracted at the last sample (µT): the ellipsoid fit's centre plus the
        part of the §3.2 estimate that passes the floor rule (:attr:`mag_bias` is the §3.2
        estimate itself)."""
        return np.array(self._xs[_APPLIED:_APPLIED + 3], dtype=float)

    @property
    def hard_iron_steps(self) -> int:
        """Times the bias filter's guard took or undid a hard-iron change (the ellipsoid fit restarted)."""
        return int(self._xs[_HI_STEPS])

    # ------------------------------------------------------------ step
    def step(self, gyro, acc, mag, dt):
        """Process one sample (:func:`fmq_step`, the C kernel's when built); returns (roll, pitch, yaw).
        ``acc`` or ``mag`` None: no new sample of that sensor (:meth:`Estimator.step`)."""
        if acc is None or mag is None:
            return self._step_without(gyro, acc, mag, dt)
        (gx, gy, gz), (ax, ay, az), (mx, my, mz) = gyro, acc, mag
        xs, es, rs, bs, prm, ep, rp, bp = self._vectors()
        st = _kernel(xs, es, rs, bs, prm, ep, rp, bp, float(gx), float(gy), float(gz), float(ax), float(ay),
                     float(az), float(mx), float(my), float(mz), as_dt(dt))
        self.status = st
        self.bias_filter.gate_status = st & (_MAG_GATED | _REANCHOR | _HI_CHANGED)
        return (float(xs[_E]), float(xs[_E + 1]), float(xs[_E + 2]))

    def step_outputs(self, u, dt, out) -> int:
        """The FMU's step: inputs ``u`` (9 floats: gyro, acc, mag), outputs into ``out`` (13 floats,
        :func:`fmq_outputs`).  Returns and sets :attr:`status`."""
        xs, es, rs, bs, prm, ep, rp, bp = self._vectors()
        st = _kernel(xs, es, rs, bs, prm, ep, rp, bp, float(u[0]), float(u[1]), float(u[2]), float(u[3]),
                     float(u[4]), float(u[5]), float(u[6]), float(u[7]), float(u[8]), float(dt))
        fmq_outputs(xs, bs, prm, out)
        self.status = st
        self.bias_filter.gate_status = st & (_MAG_GATED | _REANCHOR | _HI_CHANGED)
        return st

    def _run_arrays(self, gyro, acc, mag, dts) -> BatchResult:
        n = gyro.shape[0]
        euler, quat, bias, std = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3))
        status = np.empty(n, dtype=np.int64)
        if n:
            f8 = np.float64
            _kernel_run(*self._vectors(), np.ascontiguousarray(gyro, f8), np.ascontiguousarray(acc, f8),
                        np.ascontiguousarray(mag, f8), np.ascontiguousarray(dts, f8), euler, quat, status, bias, std)
            self.status = int(status[-1])
            self.bias_filter.gate_status = self.status & (_MAG_GATED | _REANCHOR | _HI_CHANGED)
        return _batch_result(euler, quat, status, bias, std)

    # ------------------------------------------------------------ state I/O
    def _get_core_state(self):
        return {"xs": [float(v) for v in self._xs],
                "ellipsoid": None if self.ellipsoid is None else self.ellipsoid.get_state(),
                "rest": None if self.rest is None else self.rest.get_state()}

    def _set_core_state(self, st):
        xs = [float(v) for v in st["xs"]]
        if len(xs) != FMQ_STATE_SIZE:
            raise ValueError(f"FMQ state must have {FMQ_STATE_SIZE} numbers, got {len(xs)}")
        if self.ellipsoid is not None:
            if st.get("ellipsoid") is None:       # a state saved without the fit: start it afresh
                self.ellipsoid.reset()
            else:
                self.ellipsoid.set_state(st["ellipsoid"])
        if self.rest is not None:
            if st.get("rest") is None:
                self.rest.reset()
            else:
                self.rest.set_state(st["rest"])
        self._xs[:] = xs


# the compiled path of FMQ.step and FMQ._run_arrays: the C kernel where it is built
# (fieldahrs.native, the same floats), the interpreted functions otherwise
from . import native as _native  # noqa: E402

#: whether FMQ steps on the C kernel (:mod:`fieldahrs.native`)
NATIVE = _native.AVAILABLE and hasattr(_native, "fmq_step_fast")
_kernel, _kernel_run = (_native.fmq_step_fast, _native.fmq_run_fast) if NATIVE else (fmq_step, fmq_run)
