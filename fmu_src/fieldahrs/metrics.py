"""Attitude error metrics.

* :func:`euler_errors`: wrapped Euler-angle errors (the paper's Table 3 statistics are taken
  over these).
* :func:`quat_errors`: BROAD's error decomposition (Laidig et al., Data 6(7):72, 2021):
  :math:`q_{err} = q_{est} \\otimes q_{ref}^*` in the world frame, total error
  :math:`2\\arccos|w|`, heading error :math:`2\\arctan|z/w|` and inclination error
  :math:`2\\arccos\\sqrt{w^2+z^2}`.  With the NED world frame z is the vertical, so the
  heading/inclination split is the same as in BROAD's ENU.
"""
from __future__ import annotations

import numpy as np

from .rotation import quat_multiply_array, wrap_angle_array

__all__ = ["euler_errors", "quat_errors", "rms", "paper_stats", "allan_deviation", "STAT_NAMES"]

#: the paper's statistics (Table 3): mean, mean absolute, standard deviation, peak to peak
STAT_NAMES = ("Mn", "MnA", "Std", "PtP")


def euler_errors(est, ref) -> np.ndarray:
    """Wrapped (N,3) roll, pitch, yaw errors est - ref, rad."""
    return wrap_angle_array(np.asarray(est, float) - np.asarray(ref, float))


def quat_errors(q_est, q_ref):
    """(total, heading, inclination) error arrays in rad for (N,4) quaternions."""
    conj = np.asarray(q_ref, float) * [1.0, -1.0, -1.0, -1.0]
    e = quat_multiply_array(q_est, conj)            # q_err = q_est ⊗ conj(q_ref)
    w, z = e[..., 0], e[..., 3]
    w_abs = np.clip(np.abs(w), 0.0, 1.0)
    total = 2.0 * np.arccos(w_abs)
    heading = 2.0 * np.arctan(np.abs(z) / np.maximum(w_abs, 1e-300))
    incl = 2.0 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0.0, 1.0))
    return total, heading, incl


def rms(x, axis=0):
    """Root mean square ignoring NaN."""
    x = np.asarray(x, float)
    return np.sqrt(np.nanmean(x * x, axis=axis))


def paper_stats(err) -> dict:
    """The paper's Table 3 statistics of (N,3) wrapped errors, per axis.

    Returns ``{"Mn": (3,), "MnA": (3,), "Std": (3,), "PtP": (3,)}`` in the unit of ``err``
    (NaN rows are ignored; Std is the population standard deviation).

    Examples
    --------
    >>> import numpy as np
    >>> s = paper_stats(np.array([[1.0, -2.0, 0.5], [3.0, 2.0, -0.5]]))
    >>> s["Mn"].tolist(), s["MnA"].tolist(), s["PtP"].tolist()
    ([2.0, 0.0, 0.0], [2.0, 2.0, 0.5], [2.0, 4.0, 1.0])
    """
    e = np.asarray(err, float)
    if e.ndim != 2 or e.shape[1] != 3:
        raise ValueError(f"err must have shape (N, 3), got {e.shape}")
    e = e[np.all(np.isfinite(e), axis=1)]
    if len(e) == 0:
        raise ValueError("no finite error samples")
    return {"Mn": e.mean(0), "MnA": np.abs(e).mean(0), "Std": e.std(0), "PtP": e.max(0) - e.min(0)}


def allan_deviation(x, rate: float, taus=None):
    r"""Overlapping Allan deviation of a rate signal ``x`` (N,) or (N, k) sampled at ``rate``.

    Returns ``(taus, adev)``; ``taus`` default to about 10 per decade from one sample to
    a tenth of the record.  With the cumulative sum θ of x·dt,
    :math:`\sigma^2(\tau) = \langle(\theta_{k+2m} - 2\theta_{k+m} + \theta_k)^2\rangle / (2\tau^2)`.
    """
    x = np.asarray(x, float)
    if x.ndim == 1:
        x = x[:, None]
    n = x.shape[0]
    dt = 1.0 / float(rate)
    if taus is None:
        ms = np.unique(np.logspace(0, np.log10(max(1, n // 10)), 60).astype(int))
    else:
        ms = np.unique(np.maximum(1, np.round(np.asarray(taus, float) / dt)).astype(int))
    ms = ms[2 * ms < n]
    theta = np.vstack([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0) * dt])
    out = np.empty((len(ms), x.shape[1]))
    for i, m in enumerate(ms):
        d = theta[2 * m:] - 2 * theta[m:-m] + theta[:-2 * m]
        out[i] = np.sqrt(np.mean(d * d, axis=0) / (2 * (m * dt) ** 2))
    return ms * dt, out.squeeze()
