"""Sensor faults to inject into simulated data: the cases the estimators must ride out.

Each fault is a function ``(gyro, acc, mag, k, rate, rng) -> n`` that corrupts the (N, 3) arrays
in place from sample ``k`` on and returns how many samples it spans, so the inputs are healthy again
from ``k + n``.  :data:`FAULTS` names them; the recovery tests (``tests/test_faults.py``) and the
day-long run (:mod:`fieldahrs.studies.soak`) draw on them.
"""
from __future__ import annotations

import numpy as np

from ..base import GRAVITY

__all__ = ["FAULTS", "inject"]


def _span(seconds, rate):
    return max(1, int(round(seconds * rate)))


def _set(arr, axis, value, seconds):
    def f(gyro, acc, mag, k, rate, rng):
        a = {"gyro": gyro, "acc": acc, "mag": mag}[arr]
        n = _span(seconds, rate)
        a[k:k + n, axis] = value
        return n
    return f


def _mag_scaled(factor, seconds):
    def f(gyro, acc, mag, k, rate, rng):
        n = _span(seconds, rate)
        mag[k:k + n] *= factor
        return n
    return f


def _shock(g, seconds):
    def f(gyro, acc, mag, k, rate, rng):
        n = _span(seconds, rate)
        d = rng.normal(size=3)
        acc[k:k + n] += g * GRAVITY * d / np.linalg.norm(d)
        return n
    return f


def _hold(arr, seconds, zero=False):
    """The sensor stuck at its value at the fault's start (or at zero)."""
    def f(gyro, acc, mag, k, rate, rng):
        a = {"gyro": gyro, "acc": acc, "mag": mag}[arr]
        n = _span(seconds, rate)
        a[k:k + n] = 0.0 if zero else a[k]
        return n
    return f


def _nan(arr, seconds):
    return _set(arr, slice(None), np.nan, seconds)


#: name -> fault (the issue's list first, then further cases)
FAULTS = {
    "mag_axis_1e30_3s": _set("mag", 0, 1e30, 3.0),
    "gyro_axis_1e30_1s": _set("gyro", 1, 1e30, 1.0),
    "acc_axis_1e30_1s": _set("acc", 2, 1e30, 1.0),
    "mag_sample_-1e12": _set("mag", 1, -1e12, 0.0),
    "gyro_sample_-1e12": _set("gyro", 0, -1e12, 0.0),
    "mag_10x_0.5s": _mag_scaled(10.0, 0.5),
    "acc_shock_5g_50ms": _shock(5.0, 0.05),
    "gyro_glitch_20rads": _set("gyro", 2, 20.0, 0.0),
    "mag_frozen_5s": _hold("mag", 5.0),
    # beyond the list
    "gyro_glitch_x_20rads": _set("gyro", 0, 20.0, 0.0),
    "gyro_glitch_3rads_0.2s": _set("gyro", 2, 3.0, 0.2),
    "mag_3x_2s": _mag_scaled(3.0, 2.0),
    "mag_zero_2s": _hold("mag", 2.0, zero=True),
    "acc_frozen_5s": _hold("acc", 5.0),
    "all_nan_1s": lambda g, a, m, k, rate, rng: max(_nan("gyro", 1.0)(g, a, m, k, rate, rng),
                                                    _nan("acc", 1.0)(g, a, m, k, rate, rng),
                                                    _nan("mag", 1.0)(g, a, m, k, rate, rng)),
}


def inject(name, gyro, acc, mag, k, rate, rng=None) -> int:
    """Apply fault ``name`` at sample ``k`` (in place); returns the number of faulty samples.

    Examples
    --------
    >>> import numpy as np
    >>> g, a, m = np.zeros((500, 3)), np.zeros((500, 3)), np.ones((500, 3))
    >>> inject("mag_10x_0.5s", g, a, m, 100, rate=100.0), m[99:101, 0].tolist()
    (50, [1.0, 10.0])
    """
    if name not in FAULTS:
        raise ValueError(f"unknown fault {name!r}; choose one of {', '.join(FAULTS)}")
    return FAULTS[name](gyro, acc, mag, k, rate, np.random.default_rng(0) if rng is None else rng)
