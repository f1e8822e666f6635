"""Noise-free synthetic IMU data for known rotations (used by tests and benchmarks).

The full vehicle and sensor models (noise, bias instability, soft iron, DVL) build on the
ideal sensor functions here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..base import GRAVITY, MAG_REF_EXP1
from ..rotation import euler_to_quat, quat_from_rotvec, quat_multiply, quat_to_dcm, quat_to_euler

__all__ = ["Motion", "constant_rotation", "from_rates", "tumbling", "ideal_imu"]


@dataclass
class Motion:
    t: np.ndarray      #: (N,) s
    quat: np.ndarray   #: (N,4) true attitude, body -> NED
    euler: np.ndarray  #: (N,3) true roll, pitch, yaw
    gyro: np.ndarray   #: (N,3) body rate over the step ending at each sample, rad/s
    acc: np.ndarray    #: (N,3) specific force, m/s²
    mag: np.ndarray    #: (N,3) µT
    dt: float


def ideal_imu(quat, mag_ref=MAG_REF_EXP1, gravity=GRAVITY, mag_bias=(0.0, 0.0, 0.0),
              lin_acc_ned=None):
    """Specific force and magnetic field seen in the body frame for attitudes ``quat`` (N,4).

    :math:`f_b = R^T(a_{NED} - (0,0,g))`, :math:`\\tilde m = R^T m_g + b_m` (eq. 11, no noise).
    """
    q = np.asarray(quat, dtype=float)
    n = q.shape[0]
    R = np.array([quat_to_dcm(qk) for qk in q])                       # (N,3,3) body->NED
    g = np.array([0.0, 0.0, gravity])
    a_ned = np.zeros((n, 3)) if lin_acc_ned is None else np.asarray(lin_acc_ned, float)
    acc = np.einsum("nji,nj->ni", R, a_ned - g)
    mag = np.einsum("nji,j->ni", R, np.asarray(mag_ref, float)) + np.asarray(mag_bias, float)
    return acc, mag


def from_rates(gyro, dt: float, x0=(0.0, 0.0, 0.0), mag_ref=MAG_REF_EXP1,
               mag_bias=(0.0, 0.0, 0.0), gravity=GRAVITY) -> Motion:
    """Attitude history of body rates ``gyro`` (N,3) held over each step of ``dt``.

    Sample k is the attitude after applying exp(ω_k dt) to sample k-1 (sample 0 follows
    ``x0``); the ideal sensors read ``gyro`` and :func:`ideal_imu` of that attitude.
    """
    w = np.asarray(gyro, dtype=float)
    n = w.shape[0]
    q = euler_to_quat(*x0)
    quats = np.empty((n, 4))
    for k in range(n):
        q = quat_multiply(q, quat_from_rotvec(*(w[k] * dt)))
        qn = np.array(q) / np.linalg.norm(q)
        q = tuple(qn)
        quats[k] = qn
    euler = np.array([quat_to_euler(qk) for qk in quats])
    acc, mag = ideal_imu(quats, mag_ref, gravity, mag_bias)
    return Motion(dt * np.arange(1, n + 1), quats, euler, w.copy(), acc, mag, dt)


def constant_rotation(omega_body, duration=10.0, rate=100.0, x0=(0.0, 0.0, 0.0),
                      mag_ref=MAG_REF_EXP1, mag_bias=(0.0, 0.0, 0.0), gravity=GRAVITY) -> Motion:
    """Rotation at a constant body rate from the Euler attitude ``x0``, sampled exactly."""
    n = int(round(duration * rate))
    return from_rates(np.tile(np.asarray(omega_body, float), (n, 1)), 1.0 / float(rate), x0,
                      mag_ref, mag_bias, gravity)


def tumbling(duration=120.0, rate=100.0, amplitude=0.4, x0=(0.0, 0.0, 0.0), mag_ref=MAG_REF_EXP1,
             mag_bias=(0.0, 0.0, 0.0), gravity=GRAVITY) -> Motion:
    """Smooth rotation about a time-varying axis (excites every bias direction)."""
    n = int(round(duration * rate))
    t = np.arange(n) / rate
    w = amplitude * np.stack([np.sin(0.31 * t), np.cos(0.17 * t), 0.5 + 0.5 * np.sin(0.05 * t + 1.0)], axis=1)
    return from_rates(w, 1.0 / rate, x0, mag_ref, mag_bias, gravity)
