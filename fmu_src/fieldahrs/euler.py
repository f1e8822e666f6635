"""Euler-angle kinematics and the EKF prediction stage, Ko et al. 2019 §3.1 (eqs. 3-10).

Shared by every Euler-state filter of the package (FM, EKF, SR and, for the state
propagation only, CF), so that each equation stands in one place.

The covariance P of the three Euler angles is handled on the hot path as a 6-tuple of its
upper triangle ``(P00, P01, P02, P11, P12, P22)``.

Covariance prediction form
--------------------------
Eq. (10) is the Euler step :math:`P^- = P + (FP + PF^T + Q)\\Delta t`.  We evaluate it as

.. math:: P^- = \\Phi P \\Phi^T + Q\\Delta t, \\qquad \\Phi = I + F\\Delta t,

which equals eq. (10) plus the second-order term :math:`FPF^T\\Delta t^2`; unlike the plain
Euler step it keeps :math:`P^-` symmetric positive semi-definite for any step and rate.

Correction form
---------------
FM, whose six measurement rows all have a known diagonal R, uses the information form of
eqs. (43)-(45) (:func:`information_update`):

.. math:: P^+ = \\left(P^{-\\,-1} + H^T R^{-1} H\\right)^{-1}, \\qquad
          \\hat x^+ = \\hat x^- + P^+ H^T R^{-1} \\nu ,

which is algebraically the batch update (:math:`K = P^+ H^T R^{-1}`) and costs two 3x3
inversions instead of a 6x6 one; a row with :math:`r = \\infty` contributes exactly nothing.

The Euler-difference filters (EKF, SR) use sequential scalar updates: with a diagonal R,
eqs. (43)-(45) are applied one row at a time, all linearised at
:math:`\\hat x^-` (the innovation of the j-th row is corrected by the change already made,
:math:`\\nu_j = z_j - h_j(\\hat x^-) - H_j(\\hat x - \\hat x^-)`), which is algebraically the
batch update of eqs. (43)-(45) without a matrix inverse.  The covariance update
:math:`P \\leftarrow P - u u^T / s` (u = P H_j^T, s = H_j u + r_j) is done on the upper
triangle, so P stays exactly symmetric; positive definiteness is checked after each update
(and P reset to its prior with ``COV_RESET`` if it were ever lost).
"""
from __future__ import annotations

import math

from . import _numpy_on_demand
from .checks import _is_scalar
from .base import PITCH_MARGIN, FlatEstimator, _positive, _vec3
from .front import (_COMP, _GCHI, _GSY, _GTO, _HAS_LAST, _HOR, _INIT, _INNOV, _MG2, _MGU, _NROWS, _P0, _PM, _PP, _QN, _Q,
                    _ROWS, _TACC, _TMAG, FM_STATE_SIZE, LOST, accel_tilt, tilt_yaw)
from .layout import EKF_PARAM, SIZES
from .gating import (_ACC_GATED, _MAG_GATED, _REANCHOR, gate_bound, gate_clear, innovation_variance, inverse_sym3,
                     rows_nis)
from .magbias import _B as _BB, _HAS_P as _BHAS_P, bias_variance
from .native import vector
from .rotation import dcm_entries, euler_to_quat_trig, wrap_angle
from .trig import sincos

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["f", "jacobian_F", "kinematics", "euler_rates_matrix", "f_and_F", "predict_state", "predict_covariance", "sequential_update",
           "information_update",
           "predict", "predict_trig", "hold_covariance", "prior_covariance", "initial_state", "finish",
           "EulerFilter", "P6_to_matrix", "matrix_to_P6", "euler_lost", "euler_init", "euler_gap",
           "euler_predict", "libm_predict", "euler_hold", "euler_update", "gated_rows", "measured_attitude",
           "euler_outputs", "keep_rows", "EKF_PARAM_SIZE"]

_PI = math.pi
_PITCH_LIMIT = 0.5 * math.pi - PITCH_MARGIN
from .status import COV_RESET as _COV_RESET, PITCH_GUARD as _PITCH_GUARD  # noqa: E402


def kinematics(sf, cf, st, ct, p, q, r):
    """Eq. (3) and the non-zero entries of its Jacobian, eq. (8), from the sines and cosines of
    roll and pitch (one evaluation serves both; the prediction needs both).

    Returns ``((φ̇, θ̇, ψ̇), (F00, F01, F10, F20, F21))``; F has a zero third column and F11 = 0.
    """
    t, sec = st / ct, 1.0 / ct    # tan θ, sec θ
    a = q * sf + r * cf           # qS(φ) + rC(φ)
    b = q * cf - r * sf           # qC(φ) - rS(φ)
    return ((p + a * t, b, a * sec),                         # eq. (3)
            (b * t, a * sec * sec, -a, b * sec, a * sec * t))  # eq. (8)


def f_and_F(phi, theta, p, q, r, sincos=sincos):
    """:func:`kinematics` at the angles φ, θ (``sincos``: :func:`fieldahrs.trig.sincos`)."""
    sf, cf = sincos(phi)
    st, ct = sincos(theta)
    return kinematics(sf, cf, st, ct, p, q, r)


def f(phi, theta, p, q, r, sincos=sincos):
    """Euler-angle kinematics :math:`\\dot x = f(x, \\omega)`, eq. (3) without noise."""
    return f_and_F(phi, theta, p, q, r, sincos)[0]


def jacobian_F(phi, theta, p, q, r, sincos=sincos):
    """Non-zero entries (F00, F01, F10, F20, F21) of the Jacobian F, eq. (8)."""
    return f_and_F(phi, theta, p, q, r, sincos)[1]


def euler_rates_matrix(phi, theta) -> np.ndarray:
    """W(x), Euler rates = W(x) @ body rates: the columns of eq. (3) (:func:`kinematics` of the unit
    rates)."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    return np.array([kinematics(sf, cf, st, ct, *e)[0] for e in np.eye(3)]).T


def F_matrix(phi, theta, p, q, r) -> np.ndarray:
    """The full 3x3 Jacobian of eq. (8) as an array."""
    F00, F01, F10, F20, F21 = jacobian_F(phi, theta, p, q, r)
    return np.array([[F00, F01, 0.0], [F10, 0.0, 0.0], [F20, F21, 0.0]])


def predict_state(phi, theta, psi, p, q, r, dt):
    """Eq. (9): :math:`\\hat x^- = \\hat x + f(\\hat x, \\omega)\\Delta t`."""
    d0, d1, d2 = f(phi, theta, p, q, r)
    return phi + d0 * dt, theta + d1 * dt, psi + d2 * dt


def predict_covariance(P, Fe, dt, Q):
    """Eq. (10) in the form :math:`\\Phi P \\Phi^T + Q\\Delta t`, :math:`\\Phi = I + F\\Delta t`.

    ``P`` and the result are upper-triangle 6-tuples; ``Fe`` is :func:`jacobian_F`'s tuple.
    """
    p00, p01, p02, p11, p12, p22 = P
    F00, F01, F10, F20, F21 = Fe
    a0, a1 = F00 * dt, F01 * dt            # row 0 of F dt
    c0 = F10 * dt                          # row 1 of F dt (F11 = 0)
    e0, e1 = F20 * dt, F21 * dt            # row 2 of F dt
    # B = Φ P   (Φ = I + F dt, third column of F dt is zero)
    b00 = p00 + a0 * p00 + a1 * p01
    b01 = p01 + a0 * p01 + a1 * p11
    b02 = p02 + a0 * p02 + a1 * p12
    b10 = p01 + c0 * p00
    b11 = p11 + c0 * p01
    b12 = p12 + c0 * p02
    b20 = p02 + e0 * p00 + e1 * p01
    b21 = p12 + e0 * p01 + e1 * p11
    b22 = p22 + e0 * p02 + e1 * p12
    # Φ P Φ^T = B Φ^T, upper triangle
    q0, q1, q2 = Q
    return (b00 + b00 * a0 + b01 * a1 + q0 * dt,
            b01 + b00 * c0,
            b02 + b00 * e0 + b01 * e1,
            b11 + b10 * c0 + q1 * dt,
            b12 + b10 * e0 + b11 * e1,
            b22 + b20 * e0 + b21 * e1 + q2 * dt)


def sequential_update(x, P, rows):
    """Eqs. (43)-(45) for a diagonal R, one scalar measurement at a time.

    Parameters
    ----------
    x : (phi, theta, psi) predicted state
    P : upper-triangle 6-tuple of P^-
    rows : sequence of (nu, H0, H1, H2, r), or an (n, 5) array
        Innovation :math:`z_j - h_j(\\hat x^-)`, Jacobian row and noise variance of each
        scalar measurement, all evaluated at :math:`\\hat x^-`.

    Returns
    -------
    x, P : corrected state and upper-triangle covariance.
    """
    p00, p01, p02, p11, p12, p22 = P
    d0 = d1 = d2 = 0.0
    for row in rows:
        nu, h0, h1, h2, r = row[0], row[1], row[2], row[3], row[4]
        u0 = p00 * h0 + p01 * h1 + p02 * h2
        u1 = p01 * h0 + p11 * h1 + p12 * h2
        u2 = p02 * h0 + p12 * h1 + p22 * h2
        s = h0 * u0 + h1 * u1 + h2 * u2 + r
        inv = 1.0 / s
        v = (nu - h0 * d0 - h1 * d1 - h2 * d2) * inv
        d0 += u0 * v
        d1 += u1 * v
        d2 += u2 * v
        k0, k1, k2 = u0 * inv, u1 * inv, u2 * inv
        p00 -= k0 * u0
        p01 -= k0 * u1
        p02 -= k0 * u2
        p11 -= k1 * u1
        p12 -= k1 * u2
        p22 -= k2 * u2
    return (x[0] + d0, x[1] + d1, x[2] + d2), (p00, p01, p02, p11, p12, p22)


def information_update(x, P, rows):
    r"""Eqs. (43)-(45) in information form, :math:`P^+ = (P^{-1} + H^T R^{-1} H)^{-1}`,
    :math:`\hat x^+ = \hat x + P^+ H^T R^{-1} \nu` (R diagonal).

    ``rows`` as for :func:`sequential_update`; a row with ``r = inf`` and ``nu = 0`` is
    exactly no measurement.  P must be positive definite (the filters guarantee it).
    """
    y00, y01, y02, y11, y12, y22 = inverse_sym3(P)
    b0 = b1 = b2 = 0.0
    r_last, w = 0.0, 0.0
    for row in rows:
        nu, h0, h1, h2, r = row[0], row[1], row[2], row[3], row[4]
        if r != r_last:            # rows come in groups of equal variance
            r_last, w = r, 1.0 / r
        wh0, wh1, wh2 = w * h0, w * h1, w * h2
        y00 += wh0 * h0
        y01 += wh0 * h1
        y02 += wh0 * h2
        y11 += wh1 * h1
        y12 += wh1 * h2
        y22 += wh2 * h2
        b0 += wh0 * nu
        b1 += wh1 * nu
        b2 += wh2 * nu
    q00, q01, q02, q11, q12, q22 = inverse_sym3((y00, y01, y02, y11, y12, y22))
    return ((x[0] + q00 * b0 + q01 * b1 + q02 * b2, x[1] + q01 * b0 + q11 * b1 + q12 * b2,
             x[2] + q02 * b0 + q12 * b1 + q22 * b2), (q00, q01, q02, q11, q12, q22))


def predict_trig(x, P, Q, gx, gy, gz, dt, sf, cf, st, ct):
    """:func:`predict` with the sines and cosines of x's roll and pitch given (the batch lanes
    compute them themselves)."""
    phi, theta, psi = x
    (d0, d1, d2), Fe = kinematics(sf, cf, st, ct, gx, gy, gz)               # eqs. (3), (5), (8)
    return ((phi + d0 * dt, theta + d1 * dt, psi + d2 * dt),                # eq. (9)
            predict_covariance(P, Fe, dt, Q))                               # eqs. (6), (10)


def predict(x, P, Q, gx, gy, gz, dt, sincos=sincos):
    """The whole prediction stage: eqs. (3), (5), (8) once, then (9) and (10).  Returns (x⁻, P⁻).

    ``sincos`` as for :func:`f_and_F`."""
    sf, cf = sincos(x[0])
    st, ct = sincos(x[1])
    return predict_trig(x, P, Q, gx, gy, gz, dt, sf, cf, st, ct)


def hold_covariance(P, Q, q_no_gyro, dt):
    """No usable gyro: the attitude is held and its variance grows by (Q + q_no_gyro) dt."""
    q0, q1, q2 = Q
    return (P[0] + (q0 + q_no_gyro) * dt, P[1], P[2], P[3] + (q1 + q_no_gyro) * dt, P[4],
            P[5] + (q2 + q_no_gyro) * dt)


def prior_covariance(P0):
    """The upper-triangle 6-tuple of diag(P0)."""
    return (P0[0], 0.0, 0.0, P0[1], 0.0, P0[2])


def initial_state(phi, theta, psi):
    """An attitude as a state: angles wrapped, pitch inside the guard."""
    return wrap_angle(phi), max(-_PITCH_LIMIT, min(_PITCH_LIMIT, theta)), wrap_angle(psi)


def finish(x, P, x_prior, corrected, P0):
    """Guard a corrected state: (status bits, x, P).

    A non-finite x (impossible with validated inputs) falls back to ``x_prior`` with P reset;
    pitch is clamped to the guard (``PITCH_GUARD``); roll and yaw are wrapped; after a
    correction P must be positive definite, else it is reset to its prior (``COV_RESET``).
    """
    st = 0
    phi, theta, psi = x
    if not math.isfinite(phi + theta + psi):
        phi, theta, psi = x_prior
        P = prior_covariance(P0)
        st |= _COV_RESET
    if theta > _PITCH_LIMIT:
        theta = _PITCH_LIMIT
        st |= _PITCH_GUARD
    elif theta < -_PITCH_LIMIT:
        theta = -_PITCH_LIMIT
        st |= _PITCH_GUARD
    if phi > _PI or phi <= -_PI:
        phi = wrap_angle(phi)
    if psi > _PI or psi <= -_PI:
        psi = wrap_angle(psi)
    if corrected and not _is_pd(P):
        P = prior_covariance(P0)
        st |= _COV_RESET
    return st, (phi, theta, psi), P


# ------------------------------------------- the Euler filters' parts of fieldahrs.front.sample
# (on the common state layout: x at 0, P at _PP, initialised at _INIT, gate clocks at _TACC, _TMAG)
def euler_lost(xs):
    """A sample was ignored (bad dt): the motion since is unknown; until a measurement is accepted
    again a rejection means the prediction is off, and re-anchors at once (clocks past any timeout)."""
    xs[_TACC] = xs[_TMAG] = LOST


def euler_init(xs, prm, phi, theta, psi):
    """Initialise at an attitude (:func:`initial_state`), P to its prior."""
    xs[0], xs[1], xs[2] = initial_state(phi, theta, psi)
    xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = prior_covariance((prm[_P0], prm[_P0 + 1], prm[_P0 + 2]))
    xs[_INIT] = 1.0


def euler_gap(xs, prm, dt):
    """After a data gap: P to its prior, the gates' clocks to zero; returns dt."""
    xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = prior_covariance((prm[_P0], prm[_P0 + 1], prm[_P0 + 2]))
    xs[_TACC] = xs[_TMAG] = 0.0
    return dt


def euler_predict(xs, prm, gx, gy, gz, dt, sincos=sincos):
    """The prediction eqs. (3)-(10) (:func:`predict`) on the state vector; returns dt."""
    x, P = predict((xs[0], xs[1], xs[2]), (xs[3], xs[4], xs[5], xs[6], xs[7], xs[8]),
                   (prm[_Q], prm[_Q + 1], prm[_Q + 2]), gx, gy, gz, dt, sincos)
    xs[0], xs[1], xs[2] = x
    xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = P
    return dt


def euler_hold(xs, prm, dt):
    """No usable gyro: attitude held, P grown (:func:`hold_covariance`); returns dt."""
    xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = hold_covariance(
        (xs[3], xs[4], xs[5], xs[6], xs[7], xs[8]), (prm[_Q], prm[_Q + 1], prm[_Q + 2]), prm[_QN], dt)
    return dt


def P6_to_matrix(P) -> np.ndarray:
    p00, p01, p02, p11, p12, p22 = P
    return np.array([[p00, p01, p02], [p01, p11, p12], [p02, p12, p22]])


def matrix_to_P6(M):
    M = np.asarray(M, dtype=float)
    if M.shape != (3, 3) or not np.all(np.isfinite(M)):
        raise ValueError("P must be a finite 3x3 matrix")
    M = 0.5 * (M + M.T)
    return (M[0, 0], M[0, 1], M[0, 2], M[1, 1], M[1, 2], M[2, 2])


def _is_pd(P) -> bool:
    p00, p01, p02, p11, p12, p22 = P
    # Sylvester's criterion on the leading minors
    if not (p00 > 0.0 and math.isfinite(p00 + p01 + p02 + p11 + p12 + p22)):
        return False
    m2 = p00 * p11 - p01 * p01
    if not m2 > 0.0:
        return False
    det = p00 * (p11 * p22 - p12 * p12) - p01 * (p01 * p22 - p12 * p02) + p02 * (p01 * p12 - p11 * p02)
    return det > 0.0


def keep_rows(xs, P, rows, n):
    """Store P⁻ and the n used rows of a correction (the state's last-correction block) for K."""
    for i in range(6):
        xs[_PM + i] = P[i]
    for j in range(n):
        for i in range(5):
            xs[_ROWS + 5 * j + i] = rows[j][i]
    xs[_HAS_LAST], xs[_NROWS] = 1.0, float(n)


def attitude_outputs(xs, bs, prm, out):
    """The first ten of the 13 published numbers of an Euler-angle filter (FM, EKF, SR, CF):
    roll, pitch, yaw, their quaternion (w, x, y, z), and the bias estimate (3, zeros without
    compensation)."""
    out[0], out[1], out[2] = xs[0], xs[1], xs[2]
    out[3], out[4], out[5], out[6] = euler_to_quat_trig(xs[0], xs[1], xs[2])
    if prm[_COMP] != 0.0:
        out[7], out[8], out[9] = bs[3], bs[4], bs[5]
    else:
        out[7] = out[8] = out[9] = 0.0


def bias_yaw_variance(xs, bs, prm):
    r"""The yaw variance (rad²) that the hard-iron estimate's uncertainty adds to P's.

    The paper's filters take the compensated field :math:`m = \tilde m - b_m` (eq. 20) as exact,
    but :math:`b_m` is known to within B, the §3.2 filter's covariance.  A bias error
    :math:`\delta b` (body frame) turns the horizontal field in the world frame by
    :math:`e_\perp^T R\,\delta b / |m_h|` rad, :math:`e_\perp` the horizontal unit vector 90° east
    of the reference's horizontal field (NED), R the attitude's (eq. 13), :math:`|m_h|` the
    reference's horizontal intensity; so the yaw variance it adds is :math:`w^T B w / |m_h|^2`,
    :math:`w = R^T e_\perp`.  0 without bias compensation, before the bias filter has a
    covariance, or at a magnetic pole."""
    if prm[_COMP] == 0.0 or bs[_BHAS_P] == 0.0:
        return 0.0
    hn, he = prm[_MGU], prm[_MGU + 1]
    h2 = hn * hn + he * he
    if not h2 > 0.0:
        return 0.0
    h = math.sqrt(h2)
    en, ee = -he / h, hn / h
    sf, cf = sincos(xs[0])
    st, ct = sincos(xs[1])
    sp, cp = sincos(xs[2])
    r = dcm_entries(sf, cf, st, ct, sp, cp)
    w0, w1, w2 = r[0] * en + r[3] * ee, r[1] * en + r[4] * ee, r[2] * en + r[5] * ee
    b = _BB
    q = (w0 * (bs[b] * w0 + bs[b + 1] * w1 + bs[b + 2] * w2) + w1 * (bs[b + 3] * w0 + bs[b + 4] * w1 + bs[b + 5] * w2)
         + w2 * (bs[b + 6] * w0 + bs[b + 7] * w1 + bs[b + 8] * w2))
    return q / (prm[_MG2] * h2)


def euler_std(xs, bs, prm):
    r"""The roll, pitch and yaw standard deviations (rad) a filter reports,
    :math:`\sqrt{P_{ii} + e^2}`: P's diagonal, the yaw's with :func:`bias_yaw_variance` added, and
    e² the size of the low-passed innovations (:func:`~fieldahrs.gating.innovation_variance`, the
    field's as a heading: h2 the unit reference's horizontal part squared, 1 with ``horizontal_mag``;
    FM keeps them, 0 for EKF and SR) (``max(v, 0.0)``: a NaN stays NaN)."""
    h2 = 1.0 if prm[_HOR] != 0.0 else prm[_MGU] * prm[_MGU] + prm[_MGU + 1] * prm[_MGU + 1]
    e2 = innovation_variance(xs, _INNOV, h2)
    return (math.sqrt(max(xs[3], 0.0) + e2), math.sqrt(max(xs[6], 0.0) + e2),
            math.sqrt(max(xs[8] + bias_yaw_variance(xs, bs, prm), 0.0) + e2))


def euler_outputs(xs, bs, prm, out):
    """Everything a host publishes after a step of an Euler filter with a covariance (FM, EKF, SR),
    into ``out`` (13 floats): :func:`attitude_outputs`, then :func:`euler_std`."""
    attitude_outputs(xs, bs, prm, out)
    out[10], out[11], out[12] = euler_std(xs, bs, prm)


# ------------------------------------------------ the Euler-difference filters (EKF, SR): layouts
# state: FM's (FM_STATE_SIZE; at most 3 rows in the last-correction block; _TACC the tilt gate's
# clock, _TMAG the yaw gate's); parameters: the header, then the variances of the measured roll,
# pitch, yaw (rad²) and the chi-square bounds of 1 and 2 rows (3 rows: _GCHI)
_R, _GB1, _GB2 = EKF_PARAM.offsets("R", "GB1", "GB2")
EKF_PARAM_SIZE = SIZES["EKF_PARAM_SIZE"]


def measured_attitude(x, a_ok, aux, auy, auz, m_ok, mx, my, mz, declination):
    """Attitude from the fields for the Euler-difference filters (EKF, CF, SR).

    Roll/pitch from the accelerometer (None if unusable); yaw from the magnetometer, levelled with
    the measured tilt or, without one, the predicted tilt ``x`` (None if the magnetometer is
    unusable)."""
    phi = theta = None
    if a_ok:
        phi, theta = accel_tilt((aux, auy, auz))
    if not m_ok:
        return phi, theta, None
    return phi, theta, tilt_yaw(x[0] if phi is None else phi, x[1] if theta is None else theta, (mx, my, mz),
                                declination)


def gated_rows(xs, bs, prm, dt, w2, tilt_rows, yaw_rows):
    """The chi-square gates of the Euler-difference filters (EKF, SR): the tilt rows (roll,
    pitch) and the yaw row are each tested as a group, ν^T S^-1 ν with S = H P H^T + R, R's
    variances plus tr(B)/|m_g|² of the bias filter (and, for yaw, the timing term
    (|ω| gate_sync)², :mod:`fieldahrs.gating`), against the bound for their number of
    rows (:mod:`fieldahrs.gating`; S formed only where :func:`~fieldahrs.gating.gate_clear` does
    not decide); after ``gate_timeout`` of rejection P goes back to its
    prior and the rows are taken.  The clocks advance by ``dt``.  Returns ``(rows, status bits)``."""
    if prm[_GB1] == math.inf:
        return tilt_rows + yaw_rows, 0
    vbm = 0.0
    if prm[_COMP] != 0.0 and bs[_BHAS_P] != 0.0:
        vbm = bias_variance(bs) / prm[_MG2]
    st, keep, expired = 0, [], False
    vsync = prm[_GSY] * w2       # the field's turn over the timing uncertainty
    P = (xs[3], xs[4], xs[5], xs[6], xs[7], xs[8])
    for c, rows, bit, extra in ((_TACC, tilt_rows, _ACC_GATED, vbm), (_TMAG, yaw_rows, _MAG_GATED, vbm + vsync)):
        if not rows:
            continue
        n = len(rows)
        bound = prm[_GB1] if n == 1 else prm[_GB2] if n == 2 else prm[_GCHI]
        e2, r = 0.0, rows[0][4]          # |ν|² and the smallest r_j, for gate_clear
        for row in rows:
            e2 += row[0] * row[0]
            if row[4] < r:
                r = row[4]
        if gate_clear(e2, r + extra, bound) or rows_nis(P, rows, extra) <= bound:
            keep += rows
            xs[c] = 0.0
        else:
            st |= bit
            xs[c] += dt
            expired = expired or xs[c] > prm[_GTO]
    if expired:
        xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = prior_covariance((prm[_P0], prm[_P0 + 1], prm[_P0 + 2]))
        xs[_TACC] = xs[_TMAG] = 0.0
        return tilt_rows + yaw_rows, _REANCHOR
    return keep, st


def euler_update(xs, bs, prm, dt, w2, tilt_rows, yaw_rows):
    """The correction of the Euler-difference filters: :func:`gated_rows`, then
    :func:`sequential_update` with the rows kept (kept for K too) and :func:`finish`; returns
    status bits."""
    rows, st = gated_rows(xs, bs, prm, dt, w2, tilt_rows, yaw_rows)
    x = (xs[0], xs[1], xs[2])
    P = (xs[3], xs[4], xs[5], xs[6], xs[7], xs[8])
    P0 = (prm[_P0], prm[_P0 + 1], prm[_P0 + 2])
    if not rows:
        st2, x, P = finish(x, P, x, False, P0)
    else:
        keep_rows(xs, P, rows, len(rows))
        xn, Pn = sequential_update(x, P, rows)
        st2, x, P = finish(xn, Pn, x, True, P0)
    xs[0], xs[1], xs[2] = x
    xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = P
    return st | st2


def libm_predict(xs, prm, gx, gy, gz, dt):
    """The prediction of EKF and SR: :func:`euler_predict` (with :func:`~fieldahrs.trig.sincos`,
    as FM's; the C kernel's twin keeps its own name)."""
    return euler_predict(xs, prm, gx, gy, gz, dt, sincos)


class EulerFilter(FlatEstimator):
    """Base of the Euler-angle filters: state x = (φ, θ, ψ), prediction eqs. (3)-(10).

    The state lives in the flat vector ``_xs`` (FM's layout, ``fieldahrs_kernel.h``) that the
    method's step function (:func:`fieldahrs.front.sample` with its parts) advances.

    Parameters
    ----------
    Q : float or array_like (3,)
        Process noise density of roll, pitch, yaw, rad²/s (eq. 4).
    P0 : float or array_like (3,)
        Prior variance of roll, pitch, yaw (rad²) at initialisation and after a gap.
    q_no_gyro : float
        Extra process noise density (rad²/s) while the gyro sample is invalid and the
        attitude is held.
    **kw
        See :class:`~fieldahrs.base.Estimator`.
    """

    has_covariance = True
    _STATE_SIZE = FM_STATE_SIZE
    _PARAMS = FlatEstimator._PARAMS | {"Q", "q_no_gyro", "P0", "_gate_bounds"}

    def __init__(self, mag_ref=None, *, Q=1e-6, P0=(0.05, 0.05, 0.5), q_no_gyro=1e-2, **kw):
        self._xs = vector([0.0] * self._STATE_SIZE)
        self._prm = None
        self.Q = self._diag3("Q", Q)
        self.q_no_gyro = _positive("q_no_gyro", q_no_gyro, allow_zero=True)
        self.P0 = self._diag3("P0", P0, allow_zero=False)
        if mag_ref is None:
            super().__init__(**kw)
        else:
            super().__init__(mag_ref, **kw)

    @staticmethod
    def _diag3(name, v, allow_zero=True):
        if _is_scalar(v):
            v = (v, v, v)
        v = tuple(v)
        if len(v) != 3:
            raise ValueError(f"{name} must be a number or three numbers, got {v!r}")
        return tuple(_positive(f"{name}[{i}]", c, allow_zero=allow_zero) for i, c in enumerate(v))

    def _header(self, p):
        super()._header(p)
        p[_Q:_Q + 3] = self.Q
        p[_QN] = self.q_no_gyro
        p[_P0:_P0 + 3] = self.P0

    # ------------------------------------------------------------ state
    def _reset_state(self):
        xs = self._xs
        for i in range(len(xs)):
            xs[i] = 0.0
        self._P = prior_covariance(self.P0)

    def _initialise(self, x):
        euler_init(self._xs, self._prm if self._prm is not None else self._params(), x[0], x[1], x[2])

    def _quat(self):
        # the published quaternion (attitude_outputs'), not Estimator's libm one
        return euler_to_quat_trig(*self.attitude)

    def _std(self):
        prm = self._prm if self._prm is not None else self._params()
        return tuple(float(v) for v in euler_std(self._xs, self.bias_filter._a, prm))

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
    def _last(self):
        """(P⁻, rows) of the last correction, or None."""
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

    @property
    def x(self) -> np.ndarray:
        """State (roll, pitch, yaw), rad."""
        return np.array(self._x)

    @x.setter
    def x(self, v):
        self._initialise(_vec3("x", v))

    @property
    def P(self) -> np.ndarray:
        """State covariance, rad²."""
        return P6_to_matrix(self._P)

    @P.setter
    def P(self, M):
        P = matrix_to_P6(M)
        if not _is_pd(P):
            raise ValueError("P must be symmetric positive definite")
        self._P = P

    def _last_HS(self):
        Pm, rows = self._last
        Pm = P6_to_matrix(Pm)
        H = np.array([r[1:4] for r in rows], dtype=float)
        return Pm, H, H @ Pm @ H.T + np.diag([r[4] for r in rows])

    @property
    def K(self):
        """Kalman gain of the last correction, eq. (44), in batch form (3 x m), or None."""
        if self._last is None:
            return None
        Pm, H, S = self._last_HS()
        return Pm @ H.T @ np.linalg.inv(S)

    @property
    def y(self):
        """Innovation z - h(x⁻) of the measurement rows the last correction used (m,), or None
        (filterpy's ``y``; for FM the rows are a^u then m^u, three each, those in use)."""
        if self._last is None:
            return None
        return np.array([r[0] for r in self._last[1]], dtype=float)

    @property
    def S(self):
        """Innovation covariance H P⁻ Hᵀ + R of the last correction (m, m), or None."""
        if self._last is None:
            return None
        return self._last_HS()[2]

    @property
    def H(self):
        """Measurement Jacobian rows of the last correction (m, 3), or None."""
        if self._last is None:
            return None
        return self._last_HS()[1]

    def _set_gate(self, gate, gate_timeout):
        super()._set_gate(gate, gate_timeout)
        # by number of rows in a group (3: the Estimator's gate_chi2)
        self._gate_bounds = (math.inf, gate_bound(gate, 1), gate_bound(gate, 2), self.gate_chi2)
