"""The paper's EKF baseline: Euler-angle EKF with the field attitude as measurement.

Prediction as FM (eqs. 3-10).  The measurement is the attitude computed from the fields,
z = (φ_m, θ_m, ψ_m): roll and pitch from the accelerometer, yaw from the tilt-compensated
magnetometer (:func:`fieldahrs.base.field_attitude`), so h(x) = x and H = I.  The roll and yaw
innovations are wrapped into (-π, π].  Because yaw is computed with the measured roll and
pitch, accelerometer errors propagate into the yaw measurement (the weakness FM removes).
"""
from __future__ import annotations

from .base import _positive
from .euler import EulerFilter, sequential_update
from .rotation import wrap_angle

__all__ = ["EKF"]


class EKF(EulerFilter):
    """Euler EKF with H = I on the accelerometer/magnetometer attitude.

    Parameters
    ----------
    r_roll, r_pitch, r_yaw : float
        Variances of the measured roll, pitch and yaw, rad².
    **kw
        See :class:`~fieldahrs.euler.EulerFilter`.
    """

    name = "EKF"

    def __init__(self, mag_ref=None, *, r_roll=4e-4, r_pitch=4e-4, r_yaw=1e-3, **kw):
        self.r = (_positive("r_roll", r_roll), _positive("r_pitch", r_pitch), _positive("r_yaw", r_yaw))
        super().__init__(mag_ref, **kw)

    def _correct(self, au, m) -> int:
        x = self._x
        phi_m, theta_m, psi_m = self._measured_attitude(au, m)
        r0, r1, r2 = self.r
        tilt, yaw = [], []
        if phi_m is not None:
            tilt = [(wrap_angle(phi_m - x[0]), 1.0, 0.0, 0.0, r0), (theta_m - x[1], 0.0, 1.0, 0.0, r1)]
        if psi_m is not None:
            yaw = [(wrap_angle(psi_m - x[2]), 0.0, 0.0, 1.0, r2)]
        rows, st = self._gated_rows(tilt, yaw)
        if not rows:
            return st | self._finish(x, self._P, None, None)
        Pm = self._P
        xn, Pn = sequential_update(x, Pm, rows)
        return st | self._finish(xn, Pn, rows, Pm)
