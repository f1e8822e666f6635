"""Rotations: ZYX Euler angles, direction cosine matrices and quaternions.

Conventions (fixed for the whole project)
-----------------------------------------
* World frame NED, body frame x forward, y right, z down.
* Attitude ``x = (phi, theta, psi)`` = (roll, pitch, yaw), ZYX order, with

  .. math:: R = R_z(\\psi) R_y(\\theta) R_x(\\phi)

  mapping body vectors to world vectors (Ko et al. 2019, eq. 13).
* Quaternions are scalar first ``(w, x, y, z)``, Hamilton product, body -> world:
  :math:`v_w = q \\otimes v_b \\otimes q^*`.
* Yaw and roll are wrapped into (-pi, pi]; pitch lies in [-pi/2, pi/2].

Functions that take plain floats return tuples of floats (they sit on the
estimators' hot path); the ``*_array`` helpers work on numpy arrays of shape
(N, ...).
"""
from __future__ import annotations

import math

from . import _numpy_on_demand
from .trig import asin, atan2, sincos

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = [
    "wrap_angle", "skew", "dcm_entries", "euler_to_dcm", "euler_to_dcm_array", "dcm_to_euler", "euler_to_quat",
    "euler_to_quat_trig", "quat_of_half_angles",
    "quat_to_euler", "quat_to_dcm", "dcm_to_quat", "quat_multiply", "quat_conj", "quat_rotate_inv",
    "quat_multiply_array",
    "quat_from_rotvec", "rotvec_exp", "euler_rates_matrix", "body_rates_matrix",
    "euler_to_quat_array", "quat_to_euler_array", "wrap_angle_array",
]

_TWO_PI = 2.0 * math.pi


def wrap_angle(a: float) -> float:
    """Wrap an angle into (-pi, pi] (NaN and ±inf give NaN).

    From 1e15 rad on, where a float's spacing is 0.125 rad and no phase is left to keep, but the
    formula's integer would overflow a compiled int64 or put the result outside the interval, it
    is 0 (only a corrupted state gets there; the filters flag and reset it)."""
    if abs(a) < 1e15:
        return a - _TWO_PI * math.ceil((a - math.pi) / _TWO_PI) + 0.0     # (a zero as +0.0)
    return a * 0.0


def wrap_angle_array(a):
    """Vectorised :func:`wrap_angle`."""
    a = np.asarray(a, dtype=float)
    return a - _TWO_PI * np.ceil((a - np.pi) / _TWO_PI)


def skew(w) -> np.ndarray:
    """Skew-symmetric cross-product matrix S(w), Ko et al. 2019 eq. (16).

    ``skew(w) @ v == np.cross(w, v)``.
    """
    wx, wy, wz = (float(c) for c in w)
    return np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])


def dcm_entries(sf, cf, st, ct, sp, cp):
    """The nine entries (row major) of R = Rz(ψ)Ry(θ)Rx(φ), eq. (13), from the sines and
    cosines of φ, θ, ψ.  Works on floats and, element-wise, on numpy arrays."""
    return (ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp,
            ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp,
            -st, sf * ct, cf * ct)


def euler_to_dcm(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-world DCM :math:`R = R_z(\\psi)R_y(\\theta)R_x(\\phi)`, eq. (13)."""
    return np.array(dcm_entries(math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta),
                                math.sin(psi), math.cos(psi))).reshape(3, 3)


def euler_to_dcm_array(euler) -> np.ndarray:
    """(N,3) Euler angles -> (N,3,3) body-to-world matrices (eq. 13)."""
    e = np.asarray(euler, dtype=float)
    ent = dcm_entries(np.sin(e[..., 0]), np.cos(e[..., 0]), np.sin(e[..., 1]), np.cos(e[..., 1]),
                      np.sin(e[..., 2]), np.cos(e[..., 2]))
    return np.stack(ent, axis=-1).reshape(e.shape[:-1] + (3, 3))


def dcm_to_euler(R) -> tuple[float, float, float]:
    """Inverse of :func:`euler_to_dcm` (pitch clipped to [-pi/2, pi/2])."""
    R = np.asarray(R, dtype=float)
    theta = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    phi = math.atan2(R[2, 1], R[2, 2])
    psi = math.atan2(R[1, 0], R[0, 0])
    return phi, theta, wrap_angle(psi)


def euler_to_quat(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of the ZYX Euler angles, with w >= 0 (:func:`euler_to_quat_trig`)."""
    return euler_to_quat_trig(phi, theta, psi)


def euler_to_quat_trig(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """:func:`euler_to_quat` with the half angles' sines and cosines from :func:`~fieldahrs.trig.sincos`
    (the Euler filters' published quaternion)."""
    sr, cr = sincos(0.5 * phi)
    sp, cp = sincos(0.5 * theta)
    sy, cy = sincos(0.5 * psi)
    return quat_of_half_angles(cr, sr, cp, sp, cy, sy)


def quat_of_half_angles(cr, sr, cp, sp, cy, sy) -> tuple[float, float, float, float]:
    """The ZYX quaternion, w >= 0, from the cosines and sines of the half roll, pitch and yaw."""
    w = cr * cp * cy + sr * sp * sy
    x = sr * cp * cy - cr * sp * sy
    y = cr * sp * cy + sr * cp * sy
    z = cr * cp * sy - sr * sp * cy
    if w < 0.0:
        return -w, -x, -y, -z
    return w, x, y, z


def quat_to_euler(q) -> tuple[float, float, float]:
    """ZYX Euler angles of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    phi = atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    theta = asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
    psi = atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return wrap_angle(phi), theta, wrap_angle(psi)


def quat_to_dcm(q) -> np.ndarray:
    """Body-to-world DCM of a unit quaternion."""
    w, x, y, z = (float(c) for c in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def dcm_to_quat(R) -> tuple[float, float, float, float]:
    """Unit quaternion (w >= 0) of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = (0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s)
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = ((R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s)
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = ((R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = ((R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s)
    n = math.sqrt(sum(c * c for c in q))
    q = tuple(c / n for c in q)
    return q if q[0] >= 0 else tuple(-c for c in q)


def quat_multiply(p, q) -> tuple[float, float, float, float]:
    """Hamilton product p ⊗ q."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


def quat_rotate_inv(q, v) -> tuple[float, float, float]:
    """R(q)^T v: a world vector seen in the body frame (floats)."""
    w, x, y, z = q
    vx, vy, vz = v
    return ((1 - 2 * (y * y + z * z)) * vx + 2 * (x * y + w * z) * vy + 2 * (x * z - w * y) * vz,
            2 * (x * y - w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z + w * x) * vz,
            2 * (x * z + w * y) * vx + 2 * (y * z - w * x) * vy + (1 - 2 * (x * x + y * y)) * vz)


def quat_multiply_array(p, q) -> np.ndarray:
    """Hamilton product p ⊗ q of (..., 4) arrays (broadcasting)."""
    pw, px, py, pz = np.moveaxis(np.asarray(p, float), -1, 0)
    qw, qx, qy, qz = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack([pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw], axis=-1)


def quat_conj(q) -> tuple[float, float, float, float]:
    """Conjugate (inverse of a unit quaternion)."""
    return q[0], -q[1], -q[2], -q[3]


def quat_from_rotvec(vx: float, vy: float, vz: float) -> tuple[float, float, float, float]:
    """Quaternion of the rotation vector v (axis * angle), exact exponential map."""
    a = math.sqrt(vx * vx + vy * vy + vz * vz)
    if a < 1e-12:
        # second-order series keeps unit norm to rounding
        return 1.0 - a * a / 8.0, 0.5 * vx, 0.5 * vy, 0.5 * vz
    sh, ch = sincos(0.5 * a)
    s = sh / a
    return ch, vx * s, vy * s, vz * s


def _rodrigues(vx, vy, vz, a2, s, c):
    # exp(S) = I + s*S + c*S^2,  S^2 = v v^T - |v|^2 I,  s = sin|v|/|v|,  c = (1 - cos|v|)/|v|^2
    return (1.0 + c * (vx * vx - a2), -s * vz + c * vx * vy, s * vy + c * vx * vz,
            s * vz + c * vx * vy, 1.0 + c * (vy * vy - a2), -s * vx + c * vy * vz,
            -s * vy + c * vx * vz, s * vx + c * vy * vz, 1.0 + c * (vz * vz - a2))


def rodrigues_coefficients(a2, sa, ca):
    """``(sin a / a, (1 - cos a) / a²)`` of Rodrigues' formula from a² = |v|² and sin, cos of
    a = |v| (series below a² = 1e-16, where the quotients lose their digits)."""
    if a2 < 1e-16:
        return 1.0 - a2 / 6.0, 0.5 - a2 / 24.0
    a = math.sqrt(a2)
    return sa / a, (1.0 - ca) / a2


def rotvec_exp_scalar(vx: float, vy: float, vz: float) -> tuple:
    """:func:`rotvec_exp` for one rotation vector of floats (the kernels' version)."""
    a2 = vx * vx + vy * vy + vz * vz
    sa, ca = sincos(math.sqrt(a2))
    return rotvec_exp_trig(vx, vy, vz, a2, sa, ca)


def rotvec_exp_trig(vx, vy, vz, a2, sa, ca):
    """:func:`rotvec_exp_scalar` from a² = |v|² and the sine and cosine of |v|."""
    s, c = rodrigues_coefficients(a2, sa, ca)
    return _rodrigues(vx, vy, vz, a2, s, c)


def rotvec_exp(vx, vy, vz) -> tuple:
    """Rotation matrix exp(S(v)) as a 9-tuple, row major (Rodrigues' formula).

    Works on floats and, element-wise, on numpy arrays of rotation vectors.
    """
    a2 = vx * vx + vy * vy + vz * vz
    if isinstance(a2, float):
        return rotvec_exp_scalar(vx, vy, vz)
    small = a2 < 1e-16
    a = np.sqrt(np.where(small, 1.0, a2))
    s = np.where(small, 1.0 - a2 / 6.0, np.sin(a) / a)
    c = np.where(small, 0.5 - a2 / 24.0, (1.0 - np.cos(a)) / np.where(small, 1.0, a2))
    return _rodrigues(vx, vy, vz, a2, s, c)


def euler_rates_matrix(phi: float, theta: float) -> np.ndarray:
    """W(x) with Euler rates = W(x) @ body rates; the matrix of eq. (3) (from
    :func:`fieldahrs.euler.kinematics`, where eq. 3 is written)."""
    from .euler import euler_rates_matrix as W
    return W(phi, theta)


def body_rates_matrix(phi: float, theta: float) -> np.ndarray:
    """E(x) = W(x)^-1, body rates = E(x) @ Euler rates."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cf, sf * ct], [0.0, -sf, cf * ct]])


def euler_to_quat_array(euler) -> np.ndarray:
    """(N,3) Euler angles -> (N,4) quaternions (w >= 0)."""
    e = np.asarray(euler, dtype=float)
    h = 0.5 * e
    cr, sr = np.cos(h[..., 0]), np.sin(h[..., 0])
    cp, sp = np.cos(h[..., 1]), np.sin(h[..., 1])
    cy, sy = np.cos(h[..., 2]), np.sin(h[..., 2])
    q = np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                  cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=-1)
    return np.where(q[..., :1] < 0, -q, q)


def quat_to_euler_array(q) -> np.ndarray:
    """(N,4) quaternions -> (N,3) ZYX Euler angles."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([wrap_angle_array(phi), theta, wrap_angle_array(psi)], axis=-1)
