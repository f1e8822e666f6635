"""Complementary filter on Euler angles (the paper's CF baseline).

The gyro-propagated attitude (eq. 9) is high-passed and the field attitude
(:func:`fieldahrs.euler.measured_attitude`) low-passed with one first-order time constant τ:

.. math:: \\hat x_k = \\hat x^-_k + \\alpha\\,\\mathrm{wrap}(x_{m,k} - \\hat x^-_k),
          \\qquad \\alpha = \\frac{\\Delta t}{\\tau + \\Delta t},

the discrete form of :math:`\\hat X(s) = \\frac{\\tau s}{\\tau s + 1}\\frac{\\Omega(s)}{s}
+ \\frac{1}{\\tau s + 1}X_m(s)`: the crossover frequency is 1/τ rad/s.

One sample is :func:`cf_step` (:func:`fieldahrs.front.sample` with CF's parts) on the state vector
x (3), P (6, held at its prior: CF has no covariance), initialised, α, and the parameter vector
header then τ (``fieldahrs_kernel.h``).
"""
from __future__ import annotations

import functools

from . import native as _native
from .base import _positive
from .bounds import Bounded, require, require_all
from .euler import EulerFilter, attitude_outputs, euler_init, f, finish, measured_attitude
from .front import _DECL, _P0, lost_nothing, sample, sample_run, sample_step_out
from .layout import CF_PARAM, CF_STATE, SIZES
from .rotation import wrap_angle
from .trig import sincos

__all__ = ["CF", "cf_step", "cf_outputs", "cf_step_out", "cf_run", "CF_STATE_SIZE", "CF_PARAM_SIZE"]

_ALPHA = CF_STATE.ALPHA      # state: x, P, initialised (the common layout), then α
CF_STATE_SIZE = SIZES["CF_STATE_SIZE"]
_TAU = CF_PARAM.TAU          # parameters: the header, then τ
CF_PARAM_SIZE = SIZES["CF_PARAM_SIZE"]


def cf_gap(xs, prm, dt):
    """After a gap the field attitude is all we know: α = 1."""
    xs[_ALPHA] = 1.0
    return dt


def cf_predict(xs, prm, gx, gy, gz, dt):
    """Eq. (3), eq. (9); α = Δt/(τ + Δt)."""
    phi, theta, psi = xs[0], xs[1], xs[2]
    d0, d1, d2 = f(phi, theta, gx, gy, gz, sincos)             # eq. (3)
    xs[0], xs[1], xs[2] = phi + d0 * dt, theta + d1 * dt, psi + d2 * dt  # eq. (9)
    xs[_ALPHA] = dt / (prm[_TAU] + dt)
    return dt


def cf_hold(xs, prm, dt):
    """No usable gyro: the attitude held, α = Δt/(τ + Δt)."""
    xs[_ALPHA] = dt / (prm[_TAU] + dt)
    return dt


def cf_correct(xs, bs, prm, dt, a_ok, aux, auy, auz, m_ok, mx, my, mz, w2, ctx=None):
    """The blend with the field attitude, then :func:`~fieldahrs.euler.finish`; returns status bits."""
    x = (xs[0], xs[1], xs[2])
    phi_m, theta_m, psi_m = measured_attitude(x, a_ok, aux, auy, auz, m_ok, mx, my, mz, prm[_DECL])
    a = xs[_ALPHA]
    phi, theta, psi = x
    if phi_m is not None:
        phi += a * wrap_angle(phi_m - phi)
        theta += a * (theta_m - theta)
    if psi_m is not None:
        psi += a * wrap_angle(psi_m - psi)
    st, x, P = finish((phi, theta, psi), (xs[3], xs[4], xs[5], xs[6], xs[7], xs[8]), x, False,
                      (prm[_P0], prm[_P0 + 1], prm[_P0 + 2]))
    xs[0], xs[1], xs[2] = x
    xs[3], xs[4], xs[5], xs[6], xs[7], xs[8] = P
    return st


def cf_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
    """One sample of CF on its state vectors; returns the status bits."""
    return sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, *CF_PARTS)


#: CF's parts of :func:`~fieldahrs.front.sample` (lost, init, gap, predict, hold, correct)
CF_PARTS = (lost_nothing, euler_init, cf_gap, cf_predict, cf_hold, cf_correct)


def cf_outputs(xs, bs, prm, out):
    """The 13 published numbers: roll, pitch, yaw, quaternion, bias (zeros without compensation),
    and 0 for the standard deviations (CF has no covariance)."""
    attitude_outputs(xs, bs, prm, out)
    out[10] = out[11] = out[12] = 0.0


cf_step_out = functools.partial(sample_step_out, cf_step, cf_outputs)
cf_run = functools.partial(sample_run, cf_step, cf_outputs)


class CF(EulerFilter):
    """Euler-angle complementary filter with time constant ``tau`` (s).

    Examples
    --------
    One step moves each angle by α = dt/(τ + dt) of its distance to the field attitude (a field
    turned to heading east, π/2):

    >>> import math, fieldahrs as fa
    >>> est = fa.CF(mag_ref=(30.0, 0.0, 40.0), tau=2.0)
    >>> _ = est.step((0.0, 0.0, 0.0), (0.0, 0.0, -9.80665), (30.0, 0.0, 40.0), 0.01)
    >>> yaw = est.step((0.0, 0.0, 0.0), (0.0, 0.0, -9.80665), (0.0, -30.0, 40.0), 0.01)[2]
    >>> math.isclose(yaw, 0.01 / 2.01 * math.pi / 2, rel_tol=1e-12), est.P
    (True, None)
    """

    name = "CF"
    _PARTS = CF_PARTS
    has_covariance = False
    _STATE_SIZE = CF_STATE_SIZE
    _PARAM_SIZE = CF_PARAM_SIZE
    _PARAMS = EulerFilter._PARAMS | {"tau"}
    _METHOD_ID = 3
    if _native.AVAILABLE:
        _kernel = staticmethod(_native.cf_step_fast)
        _C_STEP = _kernel
        _kernel_out = staticmethod(_native.cf_step_out_fast)
        _kernel_run = staticmethod(_native.cf_run)
    else:
        _kernel = staticmethod(cf_step)
        _kernel_out = staticmethod(functools.partial(sample_step_out, _kernel.__func__, cf_outputs))
        _kernel_run = staticmethod(functools.partial(sample_run, _kernel.__func__, cf_outputs))

    #: the FMU's tunable cf_tau, and Q as FM's: within their bounds whenever set (fieldahrs.bounds)
    tau, Q = Bounded(), Bounded()

    def __init__(self, mag_ref=None, *, tau: float = 2.0, **kw):
        require("tau", tau)
        if "Q" in kw:
            require_all("Q", kw["Q"])
        self.tau = _positive("tau", tau)
        super().__init__(mag_ref, **kw)

    def _own_params(self, p):
        p[_TAU] = self.tau

    @property
    def _alpha(self):
        return float(self._xs[_ALPHA])

    @property
    def _last(self):
        return None

    @property
    def P(self):
        return None

    @property
    def K(self):
        return None
