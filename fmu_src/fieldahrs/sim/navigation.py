"""Dead reckoning from attitude and DVL velocity (the paper's experiment 2, Table 4).

:math:`p_{k+1} = p_k + R(\\hat x_k)\\, u_k \\Delta t` — the body-frame DVL velocity turned into
NED with the estimated attitude (eq. 13) and integrated (rectangle rule).  During a DVL dropout
(NaN) the last valid velocity is held; before the first valid ping the vehicle is taken as still.
"""
from __future__ import annotations

import numpy as np

from ..rotation import euler_to_dcm_array

__all__ = ["dead_reckon", "end_point_error"]


def dead_reckon(euler, dvl, dt, p0=(0.0, 0.0, 0.0)) -> np.ndarray:
    """NED positions (N,3) from Euler angles (N,3) and body velocities (N,3)."""
    e = np.asarray(euler, float)
    u = np.asarray(dvl, float)
    if e.shape != u.shape or e.ndim != 2 or e.shape[1] != 3:
        raise ValueError(f"euler and dvl must both have shape (N, 3), got {e.shape} and {u.shape}")
    dt = np.broadcast_to(np.asarray(dt, float), (len(e),))
    if not np.all(np.isfinite(dt)) or np.any(dt <= 0):
        raise ValueError("dt must be positive and finite")
    if not np.all(np.isfinite(e)):
        raise ValueError("euler must be finite")
    # hold the last valid DVL sample through dropouts
    valid = np.all(np.isfinite(u), axis=1)
    idx = np.where(valid, np.arange(len(u)), -1)
    np.maximum.accumulate(idx, out=idx)
    held = np.where(idx[:, None] >= 0, u[np.maximum(idx, 0)], 0.0)
    v_ned = np.einsum("nij,nj->ni", euler_to_dcm_array(e), held)   # R(x̂) u, eq. (13)
    v = v_ned * dt[:, None]
    p = np.empty_like(v)
    p[0] = p0
    p[1:] = np.asarray(p0, float) + np.cumsum(v[:-1], axis=0)
    return p


def end_point_error(pos, destination=(0.0, 0.0, 0.0)):
    """Final position and its distance to ``destination`` (Table 4's two columns)."""
    p = np.asarray(pos, float)[-1]
    return p, float(np.linalg.norm(p - np.asarray(destination, float)))
