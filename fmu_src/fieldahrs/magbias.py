"""Magnetometer hard-iron bias Kalman filter, Ko et al. 2019 §3.2 (after Troni & Whitcomb 2013).

Model
-----
The measured field is the rotated true field plus a constant bias and noise, eq. (11):

.. math:: \\tilde m = {}^v_r R\\, {}^r m_{tr} + b_m + n_m .

With a constant world field and a constant bias, differentiating gives eq. (17):
:math:`\\dot{\\tilde m} = -S(\\omega)(\\tilde m - b_m)`, i.e. the linear time-varying system
of eqs. (18)-(19) on the state :math:`(\\tilde m, b_m)`:

.. math::

    \\frac{d}{dt}\\begin{pmatrix}\\tilde m\\\\ b_m\\end{pmatrix} =
    \\begin{pmatrix}-S(\\omega) & S(\\omega)\\\\ 0 & 0\\end{pmatrix}
    \\begin{pmatrix}\\tilde m\\\\ b_m\\end{pmatrix}, \\qquad
    \\tilde m = (I\\;\\; 0)\\begin{pmatrix}\\tilde m\\\\ b_m\\end{pmatrix}.

Discretisation (exact for the deterministic part)
-------------------------------------------------
For the step the gyro rate is held constant (zero-order hold).  The transition matrix of
eq. (18) is then exactly

.. math:: \\Phi = \\begin{pmatrix}\\Phi_{11} & I-\\Phi_{11}\\\\ 0 & I\\end{pmatrix},
          \\qquad \\Phi_{11} = \\exp(-S(\\omega)\\Delta t)

(Rodrigues' formula), because :math:`\\int_0^{\\Delta t} e^{-S\\tau} S\\, d\\tau = I - e^{-S\\Delta t}`.
The process noise is discretised to first order, :math:`Q_d = Q\\,\\Delta t`.

Internally the filter keeps the state in the coordinates :math:`(m, b_m)` with
:math:`m = \\tilde m - b_m` (the calibrated field of eq. (20)).  In these coordinates
:math:`\\Phi = \\mathrm{diag}(\\Phi_{11}, I)` and :math:`H = (I\\;\\; I)`, so the prediction
costs one 3x3 rotation of the field block; the measurement update is done as three
sequential scalar updates (R is diagonal, no matrix inverse).  The public ``x`` and ``P``
are given in the paper's coordinates :math:`(\\tilde m, b_m)`.

The state lives in one float vector (layout below) so that the same functions run interpreted
and as their C twins (:mod:`fieldahrs.native`).

Process noise is specified on :math:`m` (``q_field``: gyro noise and field changes,
µT²/s) and on :math:`b_m` (``q_bias``: bias random walk, µT²/s).

Gating (beyond the paper): before the update, the raw sample's normalised innovation squared
:math:`\nu^T S^{-1}\nu`, :math:`\nu = \tilde m - (m + b_m)`, :math:`S = HPH^T + rI`, is tested against
the chi-square bound of :mod:`fieldahrs.gating` (3 degrees of freedom).  A sample beyond it (a spike,
a field far off the predicted one, a stuck sensor whose value the rotation leaves behind, or a
prediction a gyro glitch has turned away) is not used, so it cannot teach the filter a bias that is
not there; once the gate has rejected for longer than ``gate_timeout`` the field state is re-anchored
on the sample, m = m̃ - b_m, keeping the bias and its covariance (as after a data gap).

Observability: the bias is observable only along directions the rotation excites.  A rotation
about one fixed axis n leaves :math:`n^T b_m` unobservable (its variance stays at its prior).
"""
from __future__ import annotations

from . import _numpy_on_demand

import math

from . import bounds as _bounds
from .checks import _positive, _vec3
from .gating import _MAG_GATED, _REANCHOR, GATE_ALPHA, GATE_SYNC, GATE_TIMEOUT, gate_bound, gate_clear, nis3, sync_variance
from .native import vector
from .rotation import rotvec_exp_scalar
from .layout import BIAS_OWN as _BO, BIAS_PARAM as _BP, SIZES
from .guard import (_HI_CHANGED, _KEEP, GUARD_BASE, GUARD_PARAM_BASE, GUARD_PARAM_SIZE, GUARD_STATE_SIZE,
                    guard_accept, guard_learn, guard_lose_track, guard_norm, guard_onset, guard_restore,
                    guard_return, guard_timeout, guard_turn, guard_consistent)

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["MagBiasKF", "bias_step", "bias_predict", "bias_update", "bias_nis", "bias_lose_track", "bias_reset",
           "bias_reopen",
           "BIAS_STATE_SIZE", "BIAS_PARAM_SIZE"]

# state vector: s = (m, b) in internal coordinates, then the covariance in (m, b) coordinates as
# three full 3x3 blocks, row major, P = [[A, C], [C^T, B]] (A = P_mm, C = P_mb, B = P_bb),
# then three flags (1.0 = true), then the time (s) the gate has been rejecting, the previous raw
# sample (3) and whether it is the sample just before (1.0)
# (fieldahrs_layout.h's BIAS_OWN; :mod:`fieldahrs.stale` keeps its state after them, from its
# STALE_BASE, :mod:`fieldahrs.guard` after the detector's, :mod:`fieldahrs.plausible` last)
_S, _A, _C, _B = _BO.S, _BO.A, _BO.C, _BO.B
_INIT, _K_READY, _HAS_P, _GTIME, _MP, _HAS_MP = _BO.INIT, _BO.K_READY, _BO.HAS_P, _BO.GTIME, _BO.MP, _BO.HAS_MP
BIAS_STATE_SIZE = SIZES["BIAS_STATE_SIZE"]
# parameter vector: q_field, q_bias, r, bias_std0², bias0 (3), gate bound, gate timeout (s),
# gate_sync² (s²)
# (BIAS_PARAM; then :mod:`fieldahrs.stale`'s, :mod:`fieldahrs.guard`'s, :mod:`fieldahrs.plausible`'s)
_QF, _QB, _R, _VB0, _B0, _GATE, _GTO, _GSYNC = _BP.QF, _BP.QB, _BP.R, _BP.VB0, _BP.B0, _BP.GATE, _BP.GTO, _BP.GSYNC
BIAS_PARAM_SIZE = SIZES["BIAS_PARAM_SIZE"]


def bias_reset(a, p):
    """Forget everything: no field seen yet, bias at its prior, no covariance."""
    for i in range(BIAS_STATE_SIZE):
        a[i] = 0.0
    a[_S + 3], a[_S + 4], a[_S + 5] = p[_B0], p[_B0 + 1], p[_B0 + 2]


def bias_init_from(a, p, mx, my, mz):
    """Anchor the field state on a raw sample: m = m̃ - b_m, bias (and its covariance) kept."""
    a[0], a[1], a[2] = mx - a[3], my - a[4], mz - a[5]
    r = p[_R]
    if a[_HAS_P] == 0.0:
        vb = p[_VB0]
        for i in range(9):
            a[_B + i] = vb if i % 4 == 0 else 0.0
        a[_HAS_P] = 1.0
    # m̃ ~ r I independent of b (prior or kept);  m = m̃ - b:
    # Cov(m) = r I + B,  Cov(m, b) = -B
    for i in range(9):
        a[_A + i] = (r if i % 4 == 0 else 0.0) + a[_B + i]
        a[_C + i] = -a[_B + i]
    a[_INIT] = 1.0


def bias_reopen(a, p, mx, my, mz):
    """The bias has changed (a magnet attached to or removed from the sensor): its covariance goes
    back to the prior ``bias_std0``², the estimate is kept as the prior mean, and the field state
    is re-anchored on the raw sample, m = m̃ - b_m (:func:`bias_init_from`)."""
    a[_HAS_P] = 0.0
    bias_init_from(a, p, mx, my, mz)
    a[_GTIME] = 0.0


def bias_lose_track(a):
    """The field's rotation since the last sample is unknown (no gyro, bad dt, gap).

    The bias and its covariance are kept (a hard-iron bias does not change when data are
    missing); the field state is re-anchored on the next magnetometer sample as m = m̃ - b_m.
    Without this the unseen rotation would be taken for a bias change.
    """
    if a[_INIT] != 0.0:
        a[_INIT] = 0.0
        a[_K_READY] = 0.0
    a[_GTIME] = 0.0
    a[_HAS_MP] = 0.0
    guard_lose_track(a)


def bias_load(a):
    """The state vector's numbers as a 27-tuple: s (6), A and B as upper triangles (6 each),
    C (9, row major) — the form :func:`bias_rotate`, :func:`bias_noise` and :func:`_bias_row` work on."""
    return (a[0], a[1], a[2], a[3], a[4], a[5],
            a[_A], a[_A + 1], a[_A + 2], a[_A + 4], a[_A + 5], a[_A + 8],
            a[_C], a[_C + 1], a[_C + 2], a[_C + 3], a[_C + 4], a[_C + 5], a[_C + 6], a[_C + 7], a[_C + 8],
            a[_B], a[_B + 1], a[_B + 2], a[_B + 4], a[_B + 5], a[_B + 8])


def bias_store(a, t):
    """Write a :func:`bias_load` tuple back (A and B mirrored to full blocks)."""
    (a[0], a[1], a[2], a[3], a[4], a[5], a00, a01, a02, a11, a12, a22, a[_C], a[_C + 1], a[_C + 2], a[_C + 3],
     a[_C + 4], a[_C + 5], a[_C + 6], a[_C + 7], a[_C + 8], b00, b01, b02, b11, b12, b22) = t
    a[_A], a[_A + 1], a[_A + 2], a[_A + 3], a[_A + 4], a[_A + 5] = a00, a01, a02, a01, a11, a12
    a[_A + 6], a[_A + 7], a[_A + 8] = a02, a12, a22
    a[_B], a[_B + 1], a[_B + 2], a[_B + 3], a[_B + 4], a[_B + 5] = b00, b01, b02, b01, b11, b12
    a[_B + 6], a[_B + 7], a[_B + 8] = b02, b12, b22


def bias_rotate(t, f):
    """The rotation part of the time update, Φ = diag(Φ11, I) in (m, b) coordinates:
    m <- Φ11 m,  A <- Φ11 A Φ11^T,  C <- Φ11 C,  B unchanged (eq. 18, exact).

    ``t`` is a :func:`bias_load` tuple, ``f`` = Φ11 as a row-major 9-tuple."""
    (m0, m1, m2, b0, b1, b2, a00, a01, a02, a11, a12, a22, c00, c01, c02, c10, c11, c12, c20, c21, c22,
     b00, b01, b02, b11, b12, b22) = t
    f0, f1, f2, f3, f4, f5, f6, f7, f8 = f
    # T = Φ11 A  (A symmetric)
    t00 = f0 * a00 + f1 * a01 + f2 * a02
    t01 = f0 * a01 + f1 * a11 + f2 * a12
    t02 = f0 * a02 + f1 * a12 + f2 * a22
    t10 = f3 * a00 + f4 * a01 + f5 * a02
    t11 = f3 * a01 + f4 * a11 + f5 * a12
    t12 = f3 * a02 + f4 * a12 + f5 * a22
    t20 = f6 * a00 + f7 * a01 + f8 * a02
    t21 = f6 * a01 + f7 * a11 + f8 * a12
    t22 = f6 * a02 + f7 * a12 + f8 * a22
    return (f0 * m0 + f1 * m1 + f2 * m2, f3 * m0 + f4 * m1 + f5 * m2, f6 * m0 + f7 * m1 + f8 * m2,
            b0, b1, b2,
            # A <- T Φ11^T (upper triangle)
            t00 * f0 + t01 * f1 + t02 * f2, t00 * f3 + t01 * f4 + t02 * f5, t00 * f6 + t01 * f7 + t02 * f8,
            t10 * f3 + t11 * f4 + t12 * f5, t10 * f6 + t11 * f7 + t12 * f8, t20 * f6 + t21 * f7 + t22 * f8,
            # C <- Φ11 C
            f0 * c00 + f1 * c10 + f2 * c20, f0 * c01 + f1 * c11 + f2 * c21, f0 * c02 + f1 * c12 + f2 * c22,
            f3 * c00 + f4 * c10 + f5 * c20, f3 * c01 + f4 * c11 + f5 * c21, f3 * c02 + f4 * c12 + f5 * c22,
            f6 * c00 + f7 * c10 + f8 * c20, f6 * c01 + f7 * c11 + f8 * c21, f6 * c02 + f7 * c12 + f8 * c22,
            b00, b01, b02, b11, b12, b22)


def bias_noise(t, qf, qb):
    """The process noise of the time update: A += q_field Δt I, B += q_bias Δt I."""
    (m0, m1, m2, b0, b1, b2, a00, a01, a02, a11, a12, a22, c00, c01, c02, c10, c11, c12, c20, c21, c22,
     b00, b01, b02, b11, b12, b22) = t
    return (m0, m1, m2, b0, b1, b2, a00 + qf, a01, a02, a11 + qf, a12, a22 + qf,
            c00, c01, c02, c10, c11, c12, c20, c21, c22, b00 + qb, b01, b02, b11 + qb, b12, b22 + qb)


def bias_predict(a, p, has_gyro, gx, gy, gz, dt):
    """Time update over dt with the gyro rate held constant (exact Φ of eq. 18):
    :func:`bias_rotate` with Φ11 = exp(-S(ω)Δt), then :func:`bias_noise` (Q Δt).
    ``has_gyro=False`` propagates without rotation (process noise only).
    """
    if a[_INIT] == 0.0:
        return
    a[_K_READY] = 0.0
    t = bias_load(a)
    if has_gyro:
        f = rotvec_exp_scalar(-gx * dt, -gy * dt, -gz * dt)     # Φ11
        t = bias_rotate(t, f)
        guard_turn(a, f)
    bias_store(a, bias_noise(t, p[_QF] * dt, p[_QB] * dt))


def bias_noise_densities(p):
    """``(q_field, q_bias, r)`` of the parameter vector."""
    return p[_QF], p[_QB], p[_R]


def _bias_row(t, j, z, r):
    """One scalar update of :func:`bias_update` (row j of H, measurement z) on the state as a
    27-tuple: s (6), A and B as upper triangles (6 each), C (9, row major)."""
    (s0, s1, s2, s3, s4, s5, a00, a01, a02, a11, a12, a22, c00, c01, c02, c10, c11, c12, c20, c21, c22,
     b00, b01, b02, b11, b12, b22) = t
    # u = P H_j^T: u_m = A[:, j] + C[:, j], u_b = C[j, :] + B[:, j]
    if j == 0:
        um0, um1, um2 = a00 + c00, a01 + c10, a02 + c20
        ub0, ub1, ub2 = c00 + b00, c01 + b01, c02 + b02
        umj, ubj, sj, bj = um0, ub0, s0, s3
    elif j == 1:
        um0, um1, um2 = a01 + c01, a11 + c11, a12 + c21
        ub0, ub1, ub2 = c10 + b01, c11 + b11, c12 + b12
        umj, ubj, sj, bj = um1, ub1, s1, s4
    else:
        um0, um1, um2 = a02 + c02, a12 + c12, a22 + c22
        ub0, ub1, ub2 = c20 + b02, c21 + b12, c22 + b22
        umj, ubj, sj, bj = um2, ub2, s2, s5
    inv = 1.0 / (umj + ubj + r)
    nu = (z - sj - bj) * inv
    k0, k1, k2 = um0 * inv, um1 * inv, um2 * inv
    l0, l1, l2 = ub0 * inv, ub1 * inv, ub2 * inv
    return (s0 + um0 * nu, s1 + um1 * nu, s2 + um2 * nu, s3 + ub0 * nu, s4 + ub1 * nu, s5 + ub2 * nu,
            # A -= k um^T (symmetric: upper triangle)
            a00 - k0 * um0, a01 - k0 * um1, a02 - k0 * um2, a11 - k1 * um1, a12 - k1 * um2, a22 - k2 * um2,
            # C -= k ub^T
            c00 - k0 * ub0, c01 - k0 * ub1, c02 - k0 * ub2, c10 - k1 * ub0, c11 - k1 * ub1, c12 - k1 * ub2,
            c20 - k2 * ub0, c21 - k2 * ub1, c22 - k2 * ub2,
            # B -= l ub^T (symmetric)
            b00 - l0 * ub0, b01 - l0 * ub1, b02 - l0 * ub2, b11 - l1 * ub1, b12 - l1 * ub2, b22 - l2 * ub2)


def field_change2(a, mx, my, mz):
    """Squared change of the raw field since the previous sample (0 if there is none just before)."""
    if a[_HAS_MP] == 0.0:
        return 0.0
    dx, dy, dz = mx - a[_MP], my - a[_MP + 1], mz - a[_MP + 2]
    return dx * dx + dy * dy + dz * dz


def bias_variance(a):
    """Trace of the bias covariance B (µT²)."""
    return a[_B] + a[_B + 4] + a[_B + 8]


def bias_innovation(t, mx, my, mz):
    """The innovation ν = m̃ - (m + b_m) of the raw sample m̃ on a :func:`bias_load` tuple."""
    return mx - (t[0] + t[3]), my - (t[1] + t[4]), mz - (t[2] + t[5])


def bias_nis(t, mx, my, mz, r):
    """Normalised innovation squared of the raw sample m̃ on a :func:`bias_load` tuple:
    ν = m̃ - (m + b_m), S = A + C + C^T + B + r I (H = (I I) in (m, b) coordinates)."""
    (_, _, _, _, _, _, a00, a01, a02, a11, a12, a22, c00, c01, c02, c10, c11, c12, c20, c21, c22,
     b00, b01, b02, b11, b12, b22) = t
    v0, v1, v2 = bias_innovation(t, mx, my, mz)
    return nis3((a00 + c00 + c00 + b00 + r, a01 + c01 + c10 + b01, a02 + c02 + c20 + b02,
                 a11 + c11 + c11 + b11 + r, a12 + c12 + c21 + b12, a22 + c22 + c22 + b22 + r), v0, v1, v2)


def bias_rejects(t, p, mx, my, mz, r, dt, gx, gy, gz, dm2):
    """:func:`bias_update`'s gate: whether it rejects the raw sample m̃ (a finite bound ``p[_GATE]``
    and :func:`bias_nis` above it, r plus the timing variance
    :func:`~fieldahrs.gating.sync_variance` of the rate ω; S is formed only for an innovation
    too long for :func:`~fieldahrs.gating.gate_clear`)."""
    if not p[_GATE] < math.inf:
        return False
    r = r + sync_variance(p[_GSYNC], gx, gy, gz, mx, my, mz, dm2, dt)
    v0, v1, v2 = bias_innovation(t, mx, my, mz)
    return not gate_clear(v0 * v0 + v1 * v1 + v2 * v2, r, p[_GATE]) and not bias_nis(t, mx, my, mz, r) <= p[_GATE]


def bias_update(a, p, mx, my, mz, dt, gx, gy, gz):
    """Measurement update with the raw field m̃ (eq. 19): three sequential scalar updates.

    Row j of H = (I I) in (m, b) coordinates: u = P H_j^T = (A_:j + C_:j, C_j: + B_:j),
    s = u_m[j] + u_b[j] + r, state += u ν/s, P -= u u^T/s (:func:`_bias_row`).  The state is
    read once and written once (the three rows run on locals).

    Gated first (:func:`bias_rejects`: :func:`bias_nis` against the bound ``p[_GATE]``, with the
    timing variance :func:`~fieldahrs.gating.sync_variance` of the rate ω added to r): a rejected sample is not used
    and its ``dt`` is added to the gate's clock; past ``gate_timeout`` the field state is
    re-anchored on the sample instead (:func:`bias_init_from`).  Returns the status bits
    (``MAG_GATED``: rejected; ``GATE_REANCHOR``: re-anchored; 0: used).
    """
    dm2 = field_change2(a, mx, my, mz)
    a[_MP], a[_MP + 1], a[_MP + 2], a[_HAS_MP] = mx, my, mz, 1.0
    if a[_INIT] == 0.0:
        bias_init_from(a, p, mx, my, mz)
        a[_GTIME] = 0.0
        return 0
    if a[_KEEP] > 0.0 and guard_return(a, mx, my, mz, dt, _B):
        bias_init_from(a, p, mx, my, mz)   # the disturbance gone: back on the kept bias
        a[_GTIME] = 0.0
        return _HI_CHANGED
    r = p[_R]
    t = bias_load(a)
    if bias_rejects(t, p, mx, my, mz, r, dt, gx, gy, gz, dm2):
        if a[_GTIME] == 0.0:
            guard_onset(a, mx, my, mz, dm2, dt, gx * gx + gy * gy + gz * gz)
        a[_GTIME] += dt
        if a[_GTIME] <= p[_GTO]:
            return _MAG_GATED
        v0, v1, v2 = bias_innovation(t, mx, my, mz)
        g = guard_timeout(a, p, v0, v1, v2, mx, my, mz, dt, gx * gx + gy * gy + gz * gz, bias_variance(a))
        if g == 1:                     # suspicious: nothing learned, the magnetometer not used
            return _MAG_GATED
        a[_GTIME] = 0.0
        if g == 2:                     # a lasting change of the hard iron, taken at once
            guard_learn(a, r, v0, v1, v2, _A, _B, _C)
            return _HI_CHANGED
        if g == 3:                     # the last learned change undone
            guard_restore(a, _B, _C)
            return _HI_CHANGED
        bias_init_from(a, p, mx, my, mz)
        return _REANCHOR
    guard_accept(a, dt)
    v0, v1, v2 = bias_innovation(t, mx, my, mz)
    t = _bias_row(t, 0, mx, r)
    t = _bias_row(t, 1, my, r)
    t = _bias_row(t, 2, mz, r)
    bias_store(a, t)
    a[_K_READY] = 1.0
    a[_GTIME] = 0.0
    if not p[_GATE] < math.inf:        # the norm test belongs to the gated filter: the paper's filter
        return 0
    vb = bias_variance(a)
    st = guard_norm(a, p, mx, my, mz, dt, vb, _B)
    guard_consistent(a, v0 * v0 + v1 * v1 + v2 * v2, r, vb)   # (B unchanged unless it departs)
    return st


def bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt):
    """Predict with the gyro over dt, then update with the raw magnetometer sample.

    ``has_mag=False`` (invalid sample) skips the update; ``has_gyro=False`` means the rotation
    over the step is unknown (:func:`bias_lose_track`).  Returns the bias estimate (µT) and the
    gate's status bits (:func:`bias_update`).
    """
    bias_step_predict(a, p, has_gyro, gx, gy, gz, dt)
    return bias_step_update(a, p, has_mag, mx, my, mz, dt, gx, gy, gz)


def bias_step_predict(a, p, has_gyro, gx, gy, gz, dt):
    """The first half of :func:`bias_step`: the prediction with the gyro over dt, or the track lost."""
    if not has_gyro:
        bias_lose_track(a)
    elif a[_INIT] != 0.0 and dt > 0.0:
        bias_predict(a, p, True, gx, gy, gz, dt)


def bias_step_update(a, p, has_mag, mx, my, mz, dt, gx, gy, gz):
    """The second half of :func:`bias_step`: the update with the raw field (the rate of the step
    for the gate's timing allowance); returns the bias estimate and the gate's status bits."""
    gst = 0
    if has_mag:
        gst = bias_update(a, p, mx, my, mz, dt, gx, gy, gz)
    else:
        a[_HAS_MP] = 0.0
    return a[3], a[4], a[5], gst


# the compiled path: the C kernel where it is built (fieldahrs.native), else the interpreted functions
from . import native as _native  # noqa: E402


def _finite_or_none(v):
    """v as 3 floats, or None when it is None or has a NaN or infinite component."""
    if v is None:
        return None
    x, y, z = (float(c) for c in v)
    return (x, y, z) if math.isfinite(x) and math.isfinite(y) and math.isfinite(z) else None


if _native.AVAILABLE:
    _c_step, _c_predict, _c_update = _native.bias_step_fast, _native.bias_predict_fast, _native.bias_update_fast
else:
    _c_step, _c_predict, _c_update = bias_step, bias_predict, bias_update


class _Param:
    """A filter parameter stored in the parameter vector (validated on every set)."""

    def __init__(self, index, allow_zero, square=False):
        self.index, self.allow_zero, self.square = index, allow_zero, square

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return obj.__dict__[self.name]

    def __set__(self, obj, value):
        key = "bias_filter." + self.name
        if key in _bounds.KEYWORDS:      # the bound of the FMU parameter it is (fieldahrs.bounds)
            _bounds.require(key, value)
        v = _positive(self.name, value, allow_zero=self.allow_zero)
        obj.__dict__[self.name] = v
        obj._p[self.index] = v * v if self.square else v


class MagBiasKF:
    """Kalman filter for the magnetometer bias driven by the gyro (eqs. 11-20).

    Parameters
    ----------
    q_field : float
        Process noise density on the calibrated field m = m̃ - b_m, µT²/s.
    q_bias : float
        Random-walk density of the bias, µT²/s.
    r : float
        Measurement noise variance of one magnetometer axis, µT².
    bias0 : array_like, optional
        Initial bias estimate (µT), default zero.
    bias_std0 : float
        Prior standard deviation of each bias component, µT.
    gate : float or False
        Level α of the chi-square innovation gate (:mod:`fieldahrs.gating`, 3 degrees of freedom;
        default 1e-6, bound 30.66); False (or 0) gives the paper's filter, which takes every sample.
    gate_timeout : float
        Seconds the gate may keep rejecting before the field state is re-anchored on the sample.
    gate_sync : float
        Uncertainty (s) of the magnetometer's sample time against the gyro's, for the gate
        (:mod:`fieldahrs.gating`; default 0.02 s).

    Attributes
    ----------
    x : ndarray (6,)
        State (m̃, b_m) in the paper's coordinates, µT.
    P : ndarray (6, 6)
        Its covariance.
    K : ndarray (6, 3) or None
        Kalman gain of the last measurement update (batch-equivalent form).
    bias, field : ndarray (3,)
        b_m and the calibrated field m = m̃ - b_m (eq. 20).

    Examples
    --------
    The gyro and the raw field of a tumbling motion are all it needs:

    >>> from fieldahrs.sim.synthetic import tumbling
    >>> m = tumbling(duration=60.0, mag_bias=(6.0, -4.0, 9.0))
    >>> kf = MagBiasKF()
    >>> for g, f in zip(m.gyro, m.mag):
    ...     b = kf.step(g, f, m.dt)
    >>> [round(v, 1) for v in b], bool(kf.bias_std.max() < 0.2), kf.gate_status
    ([6.0, -4.0, 9.0], True, 0)
    """

    q_field = _Param(_QF, allow_zero=True)
    q_bias = _Param(_QB, allow_zero=True)
    r = _Param(_R, allow_zero=False)
    bias_std0 = _Param(_VB0, allow_zero=False, square=True)

    def __init__(self, q_field: float = 0.05, q_bias: float = 1e-4, r: float = 0.25,
                 bias0=(0.0, 0.0, 0.0), bias_std0: float = 60.0, gate=GATE_ALPHA, gate_timeout=GATE_TIMEOUT,
                 gate_sync=GATE_SYNC):
        self._p = vector([0.0] * BIAS_PARAM_SIZE)
        self._a = vector([0.0] * BIAS_STATE_SIZE)
        self.q_field, self.q_bias, self.r = q_field, q_bias, r
        self._p[_B0:_B0 + 3] = _vec3("bias0", bias0)
        self.bias_std0 = bias_std0
        self.gate = gate
        self.gate_timeout = gate_timeout
        self.gate_sync = gate_sync
        #: status bits of the last step's update (MAG_GATED, GATE_REANCHOR or 0)
        self.gate_status = 0
        self.reset()

    @property
    def gate(self):
        """Level α of the innovation gate (False: no gate)."""
        return self._gate

    @gate.setter
    def gate(self, alpha):
        self._p[_GATE] = gate_bound(alpha, 3)
        self._gate = False if self._p[_GATE] == math.inf else float(alpha)

    @property
    def gate_bound(self) -> float:
        """The bound on the normalised innovation squared (inf: no gate)."""
        return float(self._p[_GATE])

    @property
    def gate_sync(self) -> float:
        return self._gate_sync

    @gate_sync.setter
    def gate_sync(self, v):
        self._gate_sync = _positive("gate_sync", v, allow_zero=True)
        self._p[_GSYNC] = self._gate_sync * self._gate_sync

    @property
    def gate_timeout(self) -> float:
        return float(self._p[_GTO])

    @gate_timeout.setter
    def gate_timeout(self, v):
        self._p[_GTO] = _positive("gate_timeout", v)

    # ------------------------------------------------------------------ state
    def reset(self):
        """Forget everything: no field seen yet, bias at its prior."""
        bias_reset(self._a, self._p)

    @property
    def initialised(self) -> bool:
        return bool(self._a[_INIT] != 0.0)

    def lose_track(self):
        """See :func:`bias_lose_track`."""
        bias_lose_track(self._a)

    # ------------------------------------------------------------- filtering
    def predict(self, gyro, dt: float):
        """Time update over dt (:func:`bias_predict`); ``gyro=None``: no rotation.  A rate with a
        NaN or infinite component is refused with ValueError (the state is left unchanged); in
        :meth:`step` such a sample is an unknown rotation instead."""
        if gyro is not None and _finite_or_none(gyro) is None:
            raise ValueError(f"gyro must be 3 finite values (rad/s) or None, got {gyro!r}")
        if gyro is None:
            _c_predict(self._a, self._p, False, 0.0, 0.0, 0.0, float(dt))
        else:
            gx, gy, gz = gyro
            _c_predict(self._a, self._p, True, float(gx), float(gy), float(gz), float(dt))

    def update(self, mag, dt: float = 0.0, gyro=(0.0, 0.0, 0.0)):
        """Measurement update with the raw field m̃ (:func:`bias_update`; ``dt`` advances the
        gate's clock, ``gyro`` the rate for its timing term).  Returns the gate's status bits.
        A field with a NaN or infinite component is refused with ValueError, the state unchanged."""
        if _finite_or_none(mag) is None:
            raise ValueError(f"mag must be 3 finite values (µT), got {mag!r}")
        mx, my, mz = mag
        gx, gy, gz = gyro
        self.gate_status = _c_update(self._a, self._p, float(mx), float(my), float(mz), float(dt), float(gx),
                                     float(gy), float(gz))
        return self.gate_status

    def step(self, gyro, mag, dt: float):
        r"""Predict with the gyro over dt, then update with the raw magnetometer sample.

        ``mag=None`` (invalid sample) skips the update; ``gyro=None`` means the rotation
        over the step is unknown (:meth:`lose_track`).  Returns the bias estimate (µT).

        Degraded samples, as the estimators' front-end treats them: a rate with a NaN or infinite
        component is an unknown rotation (as ``gyro=None``), a field with one is no measurement
        (as ``mag=None``), and a finite rate whose squared rotation over the step,
        :math:`|\omega|^2\Delta t^2`, overflows is an unknown rotation too: one bad sample cannot
        leave NaN in the state.
        """
        gyro, mag = _finite_or_none(gyro), _finite_or_none(mag)
        if gyro is not None and not math.isfinite((gyro[0] * gyro[0] + gyro[1] * gyro[1] + gyro[2] * gyro[2])
                                                  * float(dt) * float(dt)):
            gyro = None                     # a rotation over the step beyond any float: unknown as well
        gx, gy, gz = (0.0, 0.0, 0.0) if gyro is None else gyro
        mx, my, mz = (0.0, 0.0, 0.0) if mag is None else mag
        bx, by, bz, self.gate_status = _c_step(self._a, self._p, gyro is not None, float(gx), float(gy),
                                               float(gz), mag is not None, float(mx), float(my), float(mz),
                                               float(dt))
        return bx, by, bz

    # ------------------------------------------------------------ accessors
    def _blocks(self):
        a = self._a
        return tuple(np.array(a[i:i + 9], dtype=float).reshape(3, 3) for i in (_A, _C, _B))

    @property
    def bias(self) -> np.ndarray:
        return np.array(self._a[3:6], dtype=float)

    @bias.setter
    def bias(self, b):
        b = [float(c) for c in b]
        a = self._a
        for i in range(3):                      # keep m̃ fixed
            a[i] = a[i] + a[i + 3] - b[i]
            a[i + 3] = b[i]

    @property
    def field(self) -> np.ndarray:
        """Calibrated field m = m̃ - b_m (eq. 20), µT."""
        return np.array(self._a[0:3], dtype=float)

    @property
    def _T(self):
        """(m, b) -> (m̃, b), 6x6 (made here: numpy at its first use)."""
        return np.block([[np.eye(3), np.eye(3)], [np.zeros((3, 3)), np.eye(3)]])

    @property
    def x(self) -> np.ndarray:
        a = self._a
        return np.array([a[0] + a[3], a[1] + a[4], a[2] + a[5], a[3], a[4], a[5]])

    @x.setter
    def x(self, value):
        v = [float(c) for c in value]
        if len(v) != 6:
            raise ValueError("x must have 6 components (m̃, b_m)")
        a = self._a
        if a[_HAS_P] == 0.0:
            bias_init_from(a, self._p, v[0], v[1], v[2])
        a[0:6] = [v[0] - v[3], v[1] - v[4], v[2] - v[5], v[3], v[4], v[5]]

    @property
    def P(self) -> np.ndarray | None:
        if self._a[_HAS_P] == 0.0:
            return None
        A, C, B = self._blocks()
        T = self._T
        return T @ np.block([[A, C], [C.T, B]]) @ T.T

    @P.setter
    def P(self, value):
        Pp = np.asarray(value, dtype=float)
        if Pp.shape != (6, 6) or not np.all(np.isfinite(Pp)):
            raise ValueError("P must be a finite 6x6 matrix")
        Ti = np.linalg.inv(self._T)
        Pi = Ti @ (0.5 * (Pp + Pp.T)) @ Ti.T
        a = self._a
        a[_A:_A + 9] = Pi[:3, :3].ravel().tolist()
        a[_C:_C + 9] = Pi[:3, 3:].ravel().tolist()
        a[_B:_B + 9] = Pi[3:, 3:].ravel().tolist()
        a[_HAS_P] = a[_INIT] = 1.0

    def reopen(self, mag):
        """The bias has changed (a magnet attached to or removed from the sensor): its covariance
        goes back to the prior ``bias_std0``², the estimate is kept as the prior mean, and the
        field state is re-anchored on the raw sample ``mag`` (µT), m = m̃ - b_m."""
        bias_reopen(self._a, self._p, float(mag[0]), float(mag[1]), float(mag[2]))

    def bias_variances(self):
        """(var b_x, var b_y, var b_z) in µT², or None before the first field sample."""
        a = self._a
        if a[_HAS_P] == 0.0:
            return None
        return float(a[_B]), float(a[_B + 4]), float(a[_B + 8])

    @property
    def bias_std(self) -> np.ndarray:
        if self._a[_HAS_P] == 0.0:
            return np.full(3, self.bias_std0)
        a = self._a
        return np.sqrt(np.maximum([a[_B], a[_B + 4], a[_B + 8]], 0.0))

    @property
    def K(self) -> np.ndarray | None:
        """Kalman gain (6x3) of the last update, or None if a prediction came after it.

        Computed from the updated covariance with the identity :math:`K = P^+ H^T R^{-1}`
        (H of eq. 19), so the hot path keeps no copy of :math:`P^-`.
        """
        if self._a[_K_READY] == 0.0:
            return None
        return self.P[:, :3] / self.r

    # ------------------------------------------------------------ state I/O
    def get_state(self) -> dict:
        """Everything needed to continue the filter bit for bit (plain Python data)."""
        return {"a": [float(v) for v in self._a]}

    def set_state(self, st: dict):
        a = np.array(st["a"], dtype=float)
        if a.shape != (BIAS_STATE_SIZE,):
            raise ValueError(f"bias filter state must have {BIAS_STATE_SIZE} numbers, got shape {a.shape}")
        self._a[:] = a.tolist()        # in place: an FM's bound C step keeps stepping this vector
