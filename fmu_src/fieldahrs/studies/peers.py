"""The peers (``vqf``, ``imufusion``, ``ahrs``) behind one call, in the project's conventions.

:func:`run_peer` takes body-frame (x forward, y right, z down) gyro (rad/s), specific force (m/s²)
and magnetometer (µT) arrays and returns the peer's attitude as (N, 4) quaternions body -> NED,
so that it is scored exactly like our estimators.  Each package has its own frames; the mappings
below were established on noise-free synthetic data and are checked by the tests:

=================  ============================  =====================================================
peer               input                         output frame -> NED
=================  ============================  =====================================================
vqf                body x fwd, y left, z up      ENU with y = magnetic north; rotate by the declination
imufusion (NED)    as given, gyro °/s, acc in g  NED to magnetic north; rotate by the declination
ahrs EKF (NED)     as given, acc negated         NED referenced to ``magnetic_ref`` (true north)
ahrs Madgwick      body x fwd, y left, z up      NWU to magnetic north; rotate by the declination
ahrs Mahony        body x fwd, y left, z up      ENU with y = magnetic north; rotate by the declination
=================  ============================  =====================================================

Quirks handled: imufusion 1.3 ignores ``AhrsSettings(convention=...)`` in the constructor (the
convention is set afterwards); ahrs 0.4's EKF wants the accelerometer along gravity and ignores the
magnetometer unless its ``mag`` attribute is set; ahrs's Madgwick and Mahony return the previous
quaternion unchanged when the gyro sample is exactly zero.

What each peer gets (the same data, the same start, its authors' documented settings)
------------------------------------------------------------------------------------
Every peer is started from the first sample, like FMQ: the ahrs filters, which in their
sample-by-sample use start wherever the caller's quaternion is, get :func:`initial_attitude`,
the attitude of the first accelerometer and magnetometer sample (roll and pitch from the specific
force, the tilt-compensated heading of the raw field, :func:`fieldahrs.front.field_attitude`,
as FMQ initialises itself), turned into the peer's own frames; vqf and imufusion initialise
themselves from their first samples (vqf: tilt from the first accelerometer sample, heading from
the first magnetometer one; imufusion: its start-up, the gain ramped from 10 down to its own over
3 s with the rejections off).  Without it a filter of small gain spends the first tens of
seconds turning from the identity: ahrs Madgwick's 0.041 moves at most 0.041 rad/s.

=================  ===============================================================================
peer               settings (:data:`DEFAULTS`)
=================  ===============================================================================
vqf                its defaults (``VQFParams``: tuned by its authors on BROAD), rest and motion
                   bias estimation and magnetic-disturbance rejection on
imufusion          the settings Fusion's README calls appropriate for most applications: gain 0.5,
                   acceleration and magnetic rejection 10°, recovery (``rejection_timeout``) 5 s;
                   gyroscope range 0 (off: BROAD does not state its IMU's); and its gyroscope offset
                   correction (``imufusion.Bias``, default thresholds), which the README says to use
                   with the AHRS
ahrs EKF           its defaults (``noises`` = 0.3², 0.5², 0.8²), the reference field of the trial
ahrs Madgwick      gain β = 0.041 (ahrs's default for MARG, Madgwick's)
ahrs Mahony        k_P 0.74, k_I 0.0012 (BROAD's best common gains)
=================  ===============================================================================
"""
from __future__ import annotations

import math

import numpy as np

from ..base import GRAVITY, MAG_REF_EXP1
from ..front import field_attitude
from ..rotation import dcm_to_quat, euler_to_quat, quat_to_dcm

__all__ = ["PEERS", "run_peer", "available", "initial_attitude"]

_FLU = np.diag([1.0, -1.0, -1.0])                      # FRD <-> FLU (its own inverse)
_ENU_TO_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_NWU_TO_NED = np.diag([1.0, -1.0, -1.0])

#: default parameters (module docstring: whose they are); imufusion's ``bias``: use its gyroscope
#: offset correction, ``rejection_timeout`` in seconds (imufusion 1.3 counts it with ``sample_rate``)
DEFAULTS = {"vqf": {}, "imufusion": {"gain": 0.5, "acceleration_rejection": 10.0, "magnetic_rejection": 10.0,
                                     "rejection_timeout": 5.0, "bias": True},
            "ahrs_ekf": {}, "ahrs_madgwick": {"gain": 0.041}, "ahrs_mahony": {"k_P": 0.74, "k_I": 0.0012}}
PEERS = tuple(DEFAULTS)


def available(name: str) -> bool:
    mod = {"vqf": "vqf", "imufusion": "imufusion"}.get(name, "ahrs")
    try:
        __import__(mod)
        return True
    except ImportError:
        return False


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _to_ned(quats, left, right):
    """q -> quaternion of left @ R(q) @ right for each row."""
    return np.array([dcm_to_quat(left @ quat_to_dcm(q) @ right) for q in quats])


def initial_attitude(acc, mag, mag_ref=MAG_REF_EXP1) -> np.ndarray:
    """The body -> NED quaternion of the first sample whose specific force and field are finite and
    non-zero: roll and pitch from the specific force, the tilt-compensated heading of the raw field
    against the reference's declination (:func:`~fieldahrs.front.field_attitude`); FMQ starts from the
    same.  ValueError when no sample has both."""
    acc, mag = np.asarray(acc, dtype=float), np.asarray(mag, dtype=float)
    ok = np.all(np.isfinite(acc), axis=1) & np.all(np.isfinite(mag), axis=1)
    ok &= (np.linalg.norm(acc, axis=1) > 0) & (np.linalg.norm(mag, axis=1) > 0)
    if not ok.any():
        raise ValueError("no sample with a finite, non-zero specific force and field to start from")
    k = int(np.argmax(ok))
    a = acc[k] / np.linalg.norm(acc[k])
    phi, theta, psi = field_attitude(tuple(a), tuple(mag[k]), math.atan2(mag_ref[1], mag_ref[0]))
    return np.array(euler_to_quat(phi, theta, psi))


def _from_ned(q, left, right):
    """The inverse of :func:`_to_ned` for one quaternion: R = left^T R(q) right^T."""
    return np.array(dcm_to_quat(left.T @ quat_to_dcm(q) @ right.T))


def run_peer(name, gyro, acc, mag, dt, mag_ref=MAG_REF_EXP1, **params) -> np.ndarray:
    """Run peer ``name`` (one of :data:`PEERS`) over (N,3) arrays; returns (N,4) body->NED quaternions."""
    if name not in DEFAULTS:
        raise ValueError(f"unknown peer {name!r}; choose one of {', '.join(PEERS)}")
    gyro, acc, mag = (np.ascontiguousarray(np.asarray(x, dtype=float)) for x in (gyro, acc, mag))
    n = len(gyro)
    p = {**DEFAULTS[name], **params}
    decl = math.atan2(mag_ref[1], mag_ref[0])
    rot = _rz(decl)
    if name == "vqf":
        from vqf import VQF
        out = VQF(float(dt), **p).updateBatch(np.ascontiguousarray(gyro @ _FLU), np.ascontiguousarray(acc @ _FLU),
                                               np.ascontiguousarray(mag @ _FLU))
        return _to_ned(out["quat9D"], rot @ _ENU_TO_NED, _FLU)
    if name == "imufusion":
        import imufusion
        f = imufusion.Ahrs()
        s = imufusion.AhrsSettings()
        s.convention = imufusion.CONVENTION_NED     # set after construction (1.3 quirk)
        s.gain = float(p["gain"])
        s.sample_rate = 1.0 / float(dt)
        for k, v in p.items():
            if k not in ("gain", "bias"):
                setattr(s, k, v)
        f.set_settings(s)
        bias = None
        if p.get("bias"):
            bias = imufusion.Bias()
            bs = imufusion.BiasSettings()
            bs.sample_rate = 1.0 / float(dt)
            bias.set_settings(bs)
        gd, ag = np.degrees(gyro), acc / GRAVITY
        q = np.empty((n, 4))
        for k in range(n):
            f.update(gd[k] if bias is None else bias.update(gd[k]), ag[k], mag[k])
            q[k] = f.get_quaternion()
        return _to_ned(q, rot, np.eye(3))
    from ahrs.filters import EKF, Madgwick, Mahony
    q = np.empty((n, 4))
    q0 = initial_attitude(acc, mag, mag_ref)
    if name == "ahrs_ekf":
        qk = q0                  # its world frame is NED and its body ours
        f = EKF(frequency=1.0 / float(dt), frame="NED", magnetic_ref=list(map(float, mag_ref)), **p)
        f.mag = mag[:1]          # without it update() ignores the magnetometer (0.4 quirk)
        a = -acc                 # wants the accelerometer along gravity
        for k in range(n):
            qk = f.update(qk, gyro[k], a[k], mag[k])
            q[k] = qk
        return q / np.linalg.norm(q, axis=1, keepdims=True)
    g, a, m = gyro @ _FLU, acc @ _FLU, mag @ _FLU
    if name == "ahrs_madgwick":
        f = Madgwick(frequency=1.0 / float(dt), **p)
        world = _NWU_TO_NED
    else:
        f = Mahony(frequency=1.0 / float(dt), **p)
        world = _ENU_TO_NED
    qk = _from_ned(q0, rot @ world, _FLU)
    for k in range(n):
        qk = f.updateMARG(qk, g[k], a[k], m[k])
        q[k] = qk
    return _to_ned(q, rot @ world, _FLU)
