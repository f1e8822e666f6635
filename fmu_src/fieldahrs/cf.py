"""Complementary filter on Euler angles (the paper's CF baseline).

The gyro-propagated attitude (eq. 9) is high-passed and the field attitude
(:func:`fieldahrs.base.field_attitude`) low-passed with one first-order time constant τ:

.. math:: \\hat x_k = \\hat x^-_k + \\alpha\\,\\mathrm{wrap}(x_{m,k} - \\hat x^-_k),
          \\qquad \\alpha = \\frac{\\Delta t}{\\tau + \\Delta t},

the discrete form of :math:`\\hat X(s) = \\frac{\\tau s}{\\tau s + 1}\\frac{\\Omega(s)}{s}
+ \\frac{1}{\\tau s + 1}X_m(s)`: the crossover frequency is 1/τ rad/s.
"""
from __future__ import annotations

from .base import _positive
from .euler import EulerFilter, f
from .rotation import wrap_angle
from .trig import sincos_libm

__all__ = ["CF"]


class CF(EulerFilter):
    """Euler-angle complementary filter with time constant ``tau`` (s)."""

    name = "CF"
    has_covariance = False

    def __init__(self, mag_ref=None, *, tau: float = 2.0, **kw):
        self.tau = _positive("tau", tau)
        self._alpha = 0.0
        super().__init__(mag_ref, **kw)

    def _predict(self, gx, gy, gz, dt):
        phi, theta, psi = self._x
        d0, d1, d2 = f(phi, theta, gx, gy, gz, sincos_libm)        # eq. (3) (CF runs interpreted)
        self._x = (phi + d0 * dt, theta + d1 * dt, psi + d2 * dt)  # eq. (9)
        self._alpha = dt / (self.tau + dt)

    def _predict_no_gyro(self, dt):
        self._alpha = dt / (self.tau + dt)

    def _gap(self):
        self._alpha = 1.0   # after a gap the field attitude is all we know

    def _correct(self, au, m) -> int:
        x = self._x
        phi_m, theta_m, psi_m = self._measured_attitude(au, m)
        a = self._alpha
        phi, theta, psi = x
        if phi_m is not None:
            phi += a * wrap_angle(phi_m - phi)
            theta += a * (theta_m - theta)
        if psi_m is not None:
            psi += a * wrap_angle(psi_m - psi)
        return self._finish((phi, theta, psi), self._P, None, None)

    @property
    def P(self):
        return None

    @property
    def K(self):
        return None

    def _get_core_state(self):
        st = super()._get_core_state()
        st["alpha"] = self._alpha
        return st

    def _set_core_state(self, st):
        super()._set_core_state(st)
        self._alpha = st["alpha"]
