"""NECF: Mahony's nonlinear explicit complementary filter on SO(3) (Mahony, Hamel & Pflimlin,
IEEE TAC 53(5), 2008), with the gyro-bias integral term, as the paper uses it: the
accelerometer and only the horizontal magnetic component.

With body-frame measured directions :math:`v_i` and their predictions
:math:`\\hat v_i = \\hat R^T v_{0,i}`:

.. math::

    \\omega_{mes} = \\sum_i k_i\\, v_i \\times \\hat v_i, \\qquad
    \\dot{\\hat R} = \\hat R\\,[\\omega_y - \\hat b + k_P\\, \\omega_{mes}]_\\times, \\qquad
    \\dot{\\hat b} = -k_I\\, \\omega_{mes}.

Directions: gravity :math:`v_a = a^u`, :math:`v_{0,a} = (0, 0, -1)` (specific force points
up); magnetic :math:`v_m` = the unit horizontal part of m (eq. 46, perpendicular to
:math:`a^u`), :math:`v_{0,m}` = the unit NE part of :math:`m_g` (eq. 49).  The attitude is a
unit quaternion advanced by the exact exponential of the corrected rate over each step.

One sample is :func:`necf_step` (:func:`fieldahrs.front.sample` with NECF's parts) on the state
vector: Euler angles of q (3), q (4), the step of the pending feedback, the snap flag (re-initialise
at the next usable fields, after a gap), initialised, b̂ (3); parameters: the header (the unit
horizontal reference at ``_MGH``), then kp, ki, k_acc, k_mag (``fieldahrs_kernel.h``).
"""
from __future__ import annotations

import functools
import math

from . import _numpy_on_demand
from . import native as _native
from .native import vector
from .base import FlatEstimator, _positive, _vec3
from .bounds import Bounded, require
from .fm import horizontal_component, horizontal_reference
from .layout import NECF_PARAM, NECF_STATE, SIZES
from .front import _COMP, _DECL, _INIT, _MGH, field_attitude, lost_nothing, sample, sample_run, sample_step_out
from .rotation import euler_to_quat, quat_from_rotvec, quat_multiply, quat_rotate_inv, quat_to_euler

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["NECF", "necf_step", "necf_outputs", "necf_step_out", "necf_run", "NECF_STATE_SIZE", "NECF_PARAM_SIZE"]

# state: e (Euler angles of q) at 0, q at _QQ, pending step, snap flag, initialised (_INIT), b̂
_QQ, _DT, _SNAP, _GB = NECF_STATE.offsets("Q", "DT", "SNAP", "B")
NECF_STATE_SIZE = SIZES["NECF_STATE_SIZE"]
# parameters: the header, then the gains
_KP, _KI, _KACC, _KMAG = NECF_PARAM.offsets("KP", "KI", "KACC", "KMAG")
NECF_PARAM_SIZE = SIZES["NECF_PARAM_SIZE"]


def necf_init(xs, prm, phi, theta, psi):
    """Initialise at an attitude: q of the Euler angles (w >= 0), e of q."""
    q = euler_to_quat(phi, theta, psi)
    xs[3], xs[4], xs[5], xs[6] = q
    xs[0], xs[1], xs[2] = quat_to_euler(q)
    xs[_INIT] = 1.0


def necf_rotate(xs, vx, vy, vz):
    """q <- q ⊗ exp(v), renormalised, w >= 0."""
    q = quat_multiply((xs[3], xs[4], xs[5], xs[6]), quat_from_rotvec(vx, vy, vz))
    n = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if q[0] < 0.0:
        n = -n
    xs[3], xs[4], xs[5], xs[6] = q[0] * n, q[1] * n, q[2] * n, q[3] * n


def necf_gap(xs, prm, dt):
    """After a gap: no feedback step pending, re-initialise at the next usable fields."""
    xs[_DT] = 0.0
    xs[_SNAP] = 1.0
    return dt


def necf_predict(xs, prm, gx, gy, gz, dt):
    """Gyro part of the attitude ODE, exact over the step: q <- q ⊗ exp((ω - b̂)Δt)."""
    necf_rotate(xs, (gx - xs[_GB]) * dt, (gy - xs[_GB + 1]) * dt, (gz - xs[_GB + 2]) * dt)
    xs[_DT] = dt
    return dt


def necf_hold(xs, prm, dt):
    """No usable gyro: the attitude held; only the feedback term acts."""
    xs[_DT] = dt
    return dt


def necf_correct(xs, bs, prm, dtc, a_ok, aux, auy, auz, m_ok, mx, my, mz, w2, ctx=None):
    """The feedback ω_mes of the measured directions (module docstring): ḃ = -k_I ω_mes, and the
    k_P ω_mes part of the attitude ODE over the pending step; returns status bits (0)."""
    if xs[_SNAP] != 0.0 and a_ok and m_ok:
        xs[_SNAP] = 0.0
        necf_init(xs, prm, *field_attitude((aux, auy, auz), (mx, my, mz), prm[_DECL]))
        return 0
    dt = xs[_DT]
    xs[_DT] = 0.0
    q = (xs[3], xs[4], xs[5], xs[6])
    if dt == 0.0:
        xs[0], xs[1], xs[2] = quat_to_euler(q)
        return 0
    wx = wy = wz = 0.0
    vhx, vhy, vhz = quat_rotate_inv(q, (0.0, 0.0, -1.0))   # predicted v̂_a = R̂^T (0, 0, -1)
    if a_ok:
        k = prm[_KACC]
        wx += k * (auy * vhz - auz * vhy)
        wy += k * (auz * vhx - aux * vhz)
        wz += k * (aux * vhy - auy * vhx)
    if m_ok:
        hx, hy, hz = horizontal_component((mx, my, mz), (aux, auy, auz) if a_ok else (vhx, vhy, vhz))
        n = math.sqrt(hx * hx + hy * hy + hz * hz)
        if n > 1e-3 * math.sqrt(mx * mx + my * my + mz * mz):
            hx, hy, hz = hx / n, hy / n, hz / n
            vx, vy, vz = quat_rotate_inv(q, (prm[_MGH], prm[_MGH + 1], prm[_MGH + 2]))   # v̂_m = R̂^T v0_m
            k = prm[_KMAG]
            wx += k * (hy * vz - hz * vy)
            wy += k * (hz * vx - hx * vz)
            wz += k * (hx * vy - hy * vx)
    # feedback: ḃ = -k_I ω_mes, and the k_P ω_mes part of the attitude ODE
    kp, ki = prm[_KP], prm[_KI]
    xs[_GB], xs[_GB + 1], xs[_GB + 2] = xs[_GB] - ki * wx * dt, xs[_GB + 1] - ki * wy * dt, xs[_GB + 2] - ki * wz * dt
    necf_rotate(xs, kp * wx * dt, kp * wy * dt, kp * wz * dt)
    xs[0], xs[1], xs[2] = quat_to_euler((xs[3], xs[4], xs[5], xs[6]))
    return 0


def necf_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt):
    """One sample of NECF on its state vectors; returns the status bits."""
    return sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, *NECF_PARTS)


#: NECF's parts of :func:`~fieldahrs.front.sample` (lost, init, gap, predict, hold, correct)
NECF_PARTS = (lost_nothing, necf_init, necf_gap, necf_predict, necf_hold, necf_correct)


def necf_outputs(xs, bs, prm, out):
    """The 13 published numbers: roll, pitch, yaw, q, bias (zeros without compensation), and 0 for
    the standard deviations (NECF has no covariance)."""
    out[0], out[1], out[2] = xs[0], xs[1], xs[2]
    out[3], out[4], out[5], out[6] = xs[3], xs[4], xs[5], xs[6]
    if prm[_COMP] != 0.0:
        out[7], out[8], out[9] = bs[3], bs[4], bs[5]
    else:
        out[7] = out[8] = out[9] = 0.0
    out[10] = out[11] = out[12] = 0.0


necf_step_out = functools.partial(sample_step_out, necf_step, necf_outputs)
necf_run = functools.partial(sample_run, necf_step, necf_outputs)


class NECF(FlatEstimator):
    """Explicit complementary filter with gyro-bias estimation.

    Parameters
    ----------
    kp : float
        Proportional gain, rad/s (crossover ~ kp).
    ki : float
        Integral gain of the gyro-bias estimate, 1/s².
    k_acc, k_mag : float
        Weights of the gravity and horizontal-magnetic directions.
    Examples
    --------
    At rest with a gyro that reads 0.01 rad/s about z, the integral term learns the bias and the
    heading stays put:

    >>> import numpy as np, fieldahrs as fa
    >>> n = 30000
    >>> g, a = np.tile([0.0, 0.0, 0.01], (n, 1)), np.tile([0.0, 0.0, -9.80665], (n, 1))
    >>> est = fa.NECF(mag_ref=(30.0, 0.0, 40.0))
    >>> r = fa.run(est, g, a, np.tile([30.0, 0.0, 40.0], (n, 1)), 0.01)
    >>> np.round(est.gyro_bias, 4).tolist(), round(float(r.euler[-1, 2]), 4)
    ([0.0, 0.0, 0.01], 0.0)
    """

    name = "NECF"
    _PARTS = NECF_PARTS
    _STATE_SIZE = NECF_STATE_SIZE
    _PARAM_SIZE = NECF_PARAM_SIZE
    _PARAMS = FlatEstimator._PARAMS | {"kp", "ki", "k_acc", "k_mag", "_v0m"}
    _METHOD_ID = 4
    if _native.AVAILABLE:
        _kernel = staticmethod(_native.necf_step_fast)
        _C_STEP = _kernel
        _kernel_out = staticmethod(_native.necf_step_out_fast)
        _kernel_run = staticmethod(_native.necf_run)
    else:
        _kernel = staticmethod(necf_step)
        _kernel_out = staticmethod(functools.partial(sample_step_out, _kernel.__func__, necf_outputs))
        _kernel_run = staticmethod(functools.partial(sample_run, _kernel.__func__, necf_outputs))

    #: the FMU's tunables necf_kp, necf_ki: within their bounds whenever set (fieldahrs.bounds)
    kp, ki = Bounded(), Bounded()

    def __init__(self, mag_ref=None, *, kp: float = 0.5, ki: float = 0.02, k_acc: float = 1.0,
                 k_mag: float = 1.0, **kw):
        self._xs = vector([0.0] * NECF_STATE_SIZE)
        require("kp", kp)
        require("ki", ki)
        self.kp = _positive("kp", kp, allow_zero=True)
        self.ki = _positive("ki", ki, allow_zero=True)
        self.k_acc = _positive("k_acc", k_acc, allow_zero=True)
        self.k_mag = _positive("k_mag", k_mag, allow_zero=True)
        if mag_ref is None:
            super().__init__(**kw)
        else:
            super().__init__(mag_ref, **kw)

    def _on_mag_ref(self):
        self._v0m = horizontal_reference(self._mag_ref)

    def _own_params(self, p):
        p[_MGH:_MGH + 3] = self._v0m
        p[_KP], p[_KI], p[_KACC], p[_KMAG] = self.kp, self.ki, self.k_acc, self.k_mag

    def _reset_state(self):
        xs = self._xs
        for i in range(NECF_STATE_SIZE):
            xs[i] = 0.0
        xs[_QQ] = 1.0

    def _initialise(self, x):
        necf_init(self._xs, None, x[0], x[1], x[2])

    def _quat(self):
        xs = self._xs
        return (float(xs[3]), float(xs[4]), float(xs[5]), float(xs[6]))

    @property
    def _q(self):
        return self._quat()

    @property
    def _b(self):
        xs = self._xs
        return (float(xs[_GB]), float(xs[_GB + 1]), float(xs[_GB + 2]))

    @property
    def gyro_bias(self) -> np.ndarray:
        """Estimated gyro bias, rad/s."""
        return np.array(self._b)

    @property
    def x(self) -> np.ndarray:
        """State: quaternion (w, x, y, z) and gyro bias (rad/s)."""
        return np.array(self._q + self._b)

    @x.setter
    def x(self, v):
        v = [float(c) for c in v]
        if len(v) != 7 or not all(math.isfinite(c) for c in v):
            raise ValueError("x must be 7 finite numbers: quaternion and gyro bias")
        n = math.sqrt(sum(c * c for c in v[:4]))
        if n < 1e-12:
            raise ValueError("the quaternion part of x must be non-zero")
        q = tuple(c / n for c in v[:4])
        b = tuple(_vec3("gyro bias", v[4:]))
        xs = self._xs
        xs[3], xs[4], xs[5], xs[6] = q
        xs[0], xs[1], xs[2] = quat_to_euler(q)
        xs[_GB], xs[_GB + 1], xs[_GB + 2] = b
        self.initialised = True
