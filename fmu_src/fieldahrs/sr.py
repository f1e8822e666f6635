"""SR: the sine-rotation-vector EKF (Ko, Jeong & Bae, Sensors 2016, 16(8):1213).

An Euler-angle EKF like the paper's EKF baseline (prediction eqs. 3-10), whose innovation
is not the algebraic difference of Euler angles but the sine rotation vector between the
field attitude :math:`x_m` and the predicted attitude :math:`\\hat x^-`, turned back into
Euler-angle differences.

Innovation
----------
With :math:`R(\\cdot)` the body-to-NED matrix of eq. (13), the relative rotation in the body
frame is :math:`D = R(\\hat x^-)^T R(x_m)`.  Its sine rotation vector is

.. math:: s = \\mathrm{vex}\\left(\\tfrac12 (D - D^T)\\right) = \\sin(\\alpha)\\, n,

(n the unit axis, α the angle of D).  A body-frame small rotation s corresponds to Euler-angle
changes :math:`W(\\hat x^-)\\, s`, with :math:`W` the matrix of eq. (3)
(:func:`fieldahrs.rotation.euler_rates_matrix`).  The innovation is
:math:`\\nu = W(\\hat x^-)\\, s`.  Unlike :math:`x_m - \\hat x^-` it needs no wrapping, it is
bounded (|s| <= 1) for gross errors, and it mixes the axes correctly away from level.

Measurement Jacobian (derivation)
---------------------------------
Treat :math:`\\nu(x_m)` as the measurement and the true attitude as :math:`x_m = x + w`.
Write :math:`x_m = \\hat x^- + \\delta x`.  To first order
:math:`R(\\hat x^- + \\delta x) = R(\\hat x^-)\\,(I + [E(\\hat x^-)\\,\\delta x]_\\times)`, where
:math:`E = W^{-1}` maps Euler-angle rates to body rates
(:func:`fieldahrs.rotation.body_rates_matrix`), so :math:`D = I + [E\\delta x]_\\times`,
:math:`s = E\\,\\delta x` and :math:`\\nu = W E\\, \\delta x = \\delta x`.  Hence
:math:`\\partial \\nu / \\partial x = I` at the linearisation point: H = I, and the filter
corrects with :math:`K = P^-(P^- + R)^{-1}` on :math:`\\nu`.  For large errors ν differs from
the Euler difference by the sine and by the axis mixing, which is the point of the method.

When the magnetometer is unusable the measured yaw is replaced by the predicted one and only
the roll and pitch rows are used; without an accelerometer the predicted tilt is used and
only the yaw row.
"""
from __future__ import annotations

import functools

from . import native as _native
from .ekf import EKF
from .euler import (_R, euler_gap, euler_hold, euler_init, euler_lost, euler_outputs, euler_update, kinematics,
                    libm_predict, measured_attitude)
from .front import _DECL, sample, sample_run, sample_step_out
from .rotation import dcm_entries
from .trig import sincos

__all__ = ["SR", "sine_rotation_vector", "sr_step", "sr_correct", "sr_outputs", "sr_step_out", "sr_run"]


def _dcm(phi, theta, psi):
    (sf, cf), (st, ct), (sp, cp) = sincos(phi), sincos(theta), sincos(psi)
    e = dcm_entries(sf, cf, st, ct, sp, cp)  # eq. (13)
    return e[0:3], e[3:6], e[6:9]


def sine_rotation_vector(x_pred, x_meas):
    """Sine rotation vector s = vex((D - D^T)/2) of D = R(x_pred)^T R(x_meas), body frame."""
    A = _dcm(*x_pred)
    B = _dcm(*x_meas)
    # D_ij = sum_k A_ki B_kj
    def d(i, j):
        return A[0][i] * B[0][j] + A[1][i] * B[1][j] + A[2][i] * B[2][j]
    return 0.5 * (d(2, 1) - d(1, 2)), 0.5 * (d(0, 2) - d(2, 0)), 0.5 * (d(1, 0) - d(0, 1))


def sr_correct(xs, bs, prm, dt, a_ok, aux, auy, auz, m_ok, mx, my, mz, w2, ctx=None):
    """SR's correction part of :func:`~fieldahrs.front.sample`: the innovation ν = W(x⁻) s of the
    sine rotation vector s between the predicted and the measured attitude (the predicted angles
    where a field is unusable), H = I, gated and applied by :func:`~fieldahrs.euler.euler_update`;
    returns status bits."""
    x = (xs[0], xs[1], xs[2])
    phi_m, theta_m, psi_m = measured_attitude(x, a_ok, aux, auy, auz, m_ok, mx, my, mz, prm[_DECL])
    if phi_m is None and psi_m is None:
        return euler_update(xs, bs, prm, dt, w2, [], [])
    use_tilt, use_yaw = phi_m is not None, psi_m is not None
    xm = (phi_m if use_tilt else x[0], theta_m if use_tilt else x[1], psi_m if use_yaw else x[2])
    s0, s1, s2 = sine_rotation_vector(x, xm)
    # ν = W(x⁻) s  (W of eq. 3: the kinematics applied to s)
    (sf, cf), (st, ct) = sincos(x[0]), sincos(x[1])
    nu = kinematics(sf, cf, st, ct, s0, s1, s2)[0]
    tilt = [(nu[0], 1.0, 0.0, 0.0, prm[_R]), (nu[1], 0.0, 1.0, 0.0, prm[_R + 1])] if use_tilt else []
    yaw = [(nu[2], 0.0, 0.0, 1.0, prm[_R + 2])] if use_yaw else []
    return euler_update(xs, bs, prm, dt, w2, tilt, yaw)


def sr_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
    """One sample of SR on its state vectors (the EKF's layout; :func:`fieldahrs.front.sample` with
    SR's parts); returns the status bits."""
    return sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, *SR_PARTS)


#: SR's parts of :func:`~fieldahrs.front.sample` (lost, init, gap, predict, hold, correct)
SR_PARTS = (euler_lost, euler_init, euler_gap, libm_predict, euler_hold, sr_correct)


sr_outputs = euler_outputs
sr_step_out = functools.partial(sample_step_out, sr_step, sr_outputs)
sr_run = functools.partial(sample_run, sr_step, sr_outputs)


class SR(EKF):
    """Sine-rotation-vector Euler EKF: the :class:`~fieldahrs.ekf.EKF` with the innovation
    replaced by ν = W(x⁻) s (same parameters; ``r_roll``, ``r_pitch``, ``r_yaw`` are the
    variances of the components of ν, rad²).
    Examples
    --------
    The innovation is built from the sine rotation vector, sin(α)·n (here 0.5 rad about z):

    >>> from fieldahrs.sr import sine_rotation_vector
    >>> [round(v, 12) for v in sine_rotation_vector((0.0, 0.0, 0.0), (0.0, 0.0, 0.5))]
    [0.0, 0.0, 0.479425538604]
    """

    name = "SR"
    _PARTS = SR_PARTS
    _METHOD_ID = 5
    if _native.AVAILABLE:
        _kernel = staticmethod(_native.sr_step_fast)
        _C_STEP = _kernel
        _kernel_out = staticmethod(_native.sr_step_out_fast)
        _kernel_run = staticmethod(_native.sr_run)
    else:
        _kernel = staticmethod(sr_step)
        _kernel_out = staticmethod(functools.partial(sample_step_out, _kernel.__func__, sr_outputs))
        _kernel_run = staticmethod(functools.partial(sample_run, _kernel.__func__, sr_outputs))
