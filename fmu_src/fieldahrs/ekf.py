"""The paper's EKF baseline: Euler-angle EKF with the field attitude as measurement.

Prediction as FM (eqs. 3-10).  The measurement is the attitude computed from the fields,
z = (φ_m, θ_m, ψ_m): roll and pitch from the accelerometer, yaw from the tilt-compensated
magnetometer (:func:`fieldahrs.euler.measured_attitude`), so h(x) = x and H = I.  The roll and yaw
innovations are wrapped into (-π, π].  Because yaw is computed with the measured roll and
pitch, accelerometer errors propagate into the yaw measurement (the weakness FM removes).

One sample is :func:`ekf_step`: the front-end :func:`fieldahrs.front.sample` with the EKF's parts,
on FM's state layout and a parameter vector of ``EKF_PARAM_SIZE`` (``fieldahrs_kernel.h``); the
class runs its C twin when :data:`fieldahrs.native.AVAILABLE`.
"""
from __future__ import annotations

import functools

from . import native as _native
from .base import _positive
from .bounds import Bounded, require, require_all
from .euler import (_GB1, _GB2, _R, EKF_PARAM_SIZE, EulerFilter, euler_gap, euler_hold, euler_init, euler_lost,
                    euler_outputs, euler_update, libm_predict, measured_attitude)
from .front import _DECL, sample, sample_run, sample_step_out
from .rotation import wrap_angle

__all__ = ["EKF", "ekf_step", "ekf_correct", "ekf_outputs", "ekf_step_out", "ekf_run"]


def ekf_correct(xs, bs, prm, dt, a_ok, aux, auy, auz, m_ok, mx, my, mz, w2, ctx=None):
    """The EKF's correction part of :func:`~fieldahrs.front.sample`: the rows (ν, H = I, r) of the
    measured roll, pitch and yaw (roll and yaw innovations wrapped), gated and applied by
    :func:`~fieldahrs.euler.euler_update`; returns status bits."""
    x = (xs[0], xs[1], xs[2])
    phi_m, theta_m, psi_m = measured_attitude(x, a_ok, aux, auy, auz, m_ok, mx, my, mz, prm[_DECL])
    tilt, yaw = [], []
    if phi_m is not None:
        tilt = [(wrap_angle(phi_m - x[0]), 1.0, 0.0, 0.0, prm[_R]), (theta_m - x[1], 0.0, 1.0, 0.0, prm[_R + 1])]
    if psi_m is not None:
        yaw = [(wrap_angle(psi_m - x[2]), 0.0, 0.0, 1.0, prm[_R + 2])]
    return euler_update(xs, bs, prm, dt, w2, tilt, yaw)


def ekf_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
    """One sample of the EKF on its state vectors (:func:`fieldahrs.front.sample` with the EKF's
    parts); returns the status bits."""
    return sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, *EKF_PARTS)


#: EKF's parts of :func:`~fieldahrs.front.sample` (lost, init, gap, predict, hold, correct)
EKF_PARTS = (euler_lost, euler_init, euler_gap, libm_predict, euler_hold, ekf_correct)


#: the 13 published numbers after a step (as FM's)
ekf_outputs = euler_outputs
ekf_step_out = functools.partial(sample_step_out, ekf_step, ekf_outputs)
ekf_run = functools.partial(sample_run, ekf_step, ekf_outputs)


class EKF(EulerFilter):
    """Euler EKF with H = I on the accelerometer/magnetometer attitude.

    Parameters
    ----------
    r_roll, r_pitch, r_yaw : float
        Variances of the measured roll, pitch and yaw, rad².
    **kw
        See :class:`~fieldahrs.euler.EulerFilter`.
    Examples
    --------
    The measurement is the field attitude itself (H = I), with the variances of its three angles:

    >>> import fieldahrs as fa
    >>> est = fa.EKF(mag_ref=(30.0, 0.0, 40.0), r_yaw=1e-2)
    >>> est.step((0.0, 0.0, 0.0), (0.0, 0.0, -9.80665), (30.0, 0.0, 40.0), 0.01), est.r
    ((0.0, 0.0, 0.0), (0.0004, 0.0004, 0.01))
    """

    name = "EKF"
    _PARTS = EKF_PARTS
    _PARAM_SIZE = EKF_PARAM_SIZE
    _PARAMS = EulerFilter._PARAMS | {"r"}
    _METHOD_ID = 2
    if _native.AVAILABLE:
        _kernel = staticmethod(_native.ekf_step_fast)
        _C_STEP = _kernel
        _kernel_out = staticmethod(_native.ekf_step_out_fast)
        _kernel_run = staticmethod(_native.ekf_run)
    else:
        _kernel = staticmethod(ekf_step)
        _kernel_out = staticmethod(functools.partial(sample_step_out, _kernel.__func__, ekf_outputs))
        _kernel_run = staticmethod(functools.partial(sample_run, _kernel.__func__, ekf_outputs))

    #: the FMU's tunables q_*: within their bounds whenever set (fieldahrs.bounds)
    Q = Bounded()

    def __init__(self, mag_ref=None, *, r_roll=4e-4, r_pitch=4e-4, r_yaw=1e-3, **kw):
        require("r_roll", r_roll)
        require("r_pitch", r_pitch)
        require("r_yaw", r_yaw)
        if "Q" in kw:
            require_all("Q", kw["Q"])
        self.r = (_positive("r_roll", r_roll), _positive("r_pitch", r_pitch), _positive("r_yaw", r_yaw))
        super().__init__(mag_ref, **kw)

    def _set_r(self, i, name, v):
        require(name, v)
        r = list(self.r)
        r[i] = _positive(name, v)
        self.r = tuple(r)          # (r is a parameter: the vector is rebuilt before the next step)

    r_roll = property(lambda self: self.r[0], lambda self, v: self._set_r(0, "r_roll", v),
                      doc="Variance of the measured roll, rad² (settable: the FMU's tunable)")
    r_pitch = property(lambda self: self.r[1], lambda self, v: self._set_r(1, "r_pitch", v),
                       doc="Variance of the measured pitch, rad²")
    r_yaw = property(lambda self: self.r[2], lambda self, v: self._set_r(2, "r_yaw", v),
                     doc="Variance of the measured yaw, rad²")

    def _own_params(self, p):
        p[_R], p[_R + 1], p[_R + 2] = self.r
        p[_GB1], p[_GB2] = self._gate_bounds[1], self._gate_bounds[2]
