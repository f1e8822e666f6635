"""Sensor faults to inject into simulated data: the cases the estimators must ride out.

Each fault of :data:`FAULTS` is a function ``(gyro, acc, mag, k, rate, rng) -> n`` that corrupts the
(N, 3) arrays in place from sample ``k`` on and returns how many samples it spans, so the inputs are
healthy again from ``k + n``.  The recovery tests (``tests/test_faults.py``) and the day-long run
(:mod:`fieldahrs.studies.soak`) draw on them.

The realistic faults of the fault campaign (:mod:`fieldahrs.studies.campaign`) are functions with
their magnitude and duration as parameters, ``f(gyro, acc, mag, k, rate, **params) -> n``, each
corrupting the arrays in place from sample ``k``.  A *transient* fault returns the samples it spans
(the inputs are healthy again from ``k + n``); a *lasting* one (:data:`LASTING`: the hard iron's
ramp, the gyro bias step) returns the samples until the change is complete (the ramp's length; 0
for the step) and stays in the data to its end.  Durations are rounded to whole samples (at least
one).

==================  ==========================================================================
function            what the sensor does
==================  ==========================================================================
mag_frozen          the magnetometer repeats its reading of sample k for ``duration`` s
gyro_stuck          the gyro repeats its reading of sample k for ``duration`` s
acc_stuck           the accelerometer repeats its reading of sample k for ``duration`` s
mag_zero            the magnetometer reads (0, 0, 0) for ``duration`` s
mag_sign_flip       one magnetometer axis reads with the wrong sign for ``duration`` s
body_magnet         a magnet fixed to the body: a constant body-frame vector of norm ``magnitude``
                    (µT) added to the magnetometer for ``duration`` s
hard_iron_ramp      the hard iron changes by a body-frame vector of norm ``magnitude`` (µT), a
                    linear ramp over ``duration`` s, and stays (lasting)
gyro_glitch         one gyro axis reads ``magnitude`` (rad/s) for ``duration`` s
gyro_bias_step      one gyro axis gains a bias of ``magnitude`` (rad/s) from sample k on (lasting)
acc_shock           a shock: ``magnitude`` g along a body direction added to the accelerometer
                    for ``duration`` s
world_magnet        a magnet near the path: a world-frame (NED) field of peak norm ``magnitude``
                    (µT), rising and falling as sin² over ``duration`` s, rotated into the body
                    by the true attitude (the vehicle's soft iron not applied to it)
==================  ==========================================================================
"""
from __future__ import annotations

import math

import numpy as np

from ..base import GRAVITY

__all__ = ["FAULTS", "inject", "LASTING", "mag_frozen", "gyro_stuck", "acc_stuck", "mag_zero", "mag_sign_flip",
           "body_magnet", "hard_iron_ramp", "gyro_glitch", "gyro_bias_step", "acc_shock", "world_magnet"]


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
    """The sensor stuck at its value at the fault's start (:func:`_frozen`), or at zero
    (:func:`_zeroed`)."""
    def f(gyro, acc, mag, k, rate, rng):
        a = {"gyro": gyro, "acc": acc, "mag": mag}[arr]
        return (_zeroed if zero else _frozen)(a, k, rate, seconds)
    return f


def _nan(arr, seconds):
    return _set(arr, slice(None), np.nan, seconds)


#: name -> fault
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
    # further cases: another axis, weaker and longer faults, a zero field, a frozen accelerometer,
    # every sensor NaN at once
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


# --- the fault campaign's faults: magnitude and duration as parameters -------------------------------

#: the faults whose change stays in the data (their return value is the samples until it is complete)
LASTING = ("hard_iron_ramp", "gyro_bias_step")


def _start(a, k):
    """``k`` as a sample index of the (N, 3) array ``a``."""
    n = len(a)
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < n:
        raise ValueError(f"fault start k must be a sample index in [0, {n}), got {k!r}")
    return int(k)


def _samples(name, seconds, rate):
    """``seconds`` at ``rate`` as whole samples (at least one)."""
    try:
        s, r = float(seconds), float(rate)
    except (TypeError, ValueError):
        raise ValueError(f"{name} and rate must be numbers, got {seconds!r} and {rate!r}") from None
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f"{name} must be a positive number of seconds, got {seconds!r}")
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    return _span(s, r)


def _magnitude(value, allow_negative=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"magnitude must be a number, got {value!r}") from None
    if not math.isfinite(v) or (v < 0 and not allow_negative):
        raise ValueError(f"magnitude must be a {'' if allow_negative else 'non-negative '}finite number, got {value!r}")
    return v


def _unit(direction):
    d = np.asarray(direction, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
        raise ValueError(f"direction must be three finite numbers, not all zero, got {direction!r}")
    return d / np.linalg.norm(d)


def _axis(axis):
    if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)) or axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2 (x, y, z), got {axis!r}")
    return int(axis)


def _frozen(a, k, rate, duration):
    k = _start(a, k)
    n = _samples("duration", duration, rate)
    a[k:k + n] = a[k].copy()
    return n


def mag_frozen(gyro, acc, mag, k, rate, duration=30.0) -> int:
    """The magnetometer frozen at its reading of sample ``k`` for ``duration`` s.

    Examples
    --------
    >>> import numpy as np
    >>> g, a, m = np.zeros((10, 3)), np.zeros((10, 3)), np.arange(30.0).reshape(10, 3)
    >>> mag_frozen(g, a, m, 2, rate=10.0, duration=0.3), m[1:6, 0].tolist()
    (3, [3.0, 6.0, 6.0, 6.0, 15.0])
    """
    return _frozen(mag, k, rate, duration)


def gyro_stuck(gyro, acc, mag, k, rate, duration=30.0) -> int:
    """The gyro stuck at its reading of sample ``k`` for ``duration`` s."""
    return _frozen(gyro, k, rate, duration)


def acc_stuck(gyro, acc, mag, k, rate, duration=30.0) -> int:
    """The accelerometer stuck at its reading of sample ``k`` for ``duration`` s."""
    return _frozen(acc, k, rate, duration)


def _zeroed(a, k, rate, duration):
    k = _start(a, k)
    n = _samples("duration", duration, rate)
    a[k:k + n] = 0.0
    return n


def mag_zero(gyro, acc, mag, k, rate, duration=15.0) -> int:
    """The magnetometer reads (0, 0, 0) for ``duration`` s."""
    return _zeroed(mag, k, rate, duration)


def mag_sign_flip(gyro, acc, mag, k, rate, duration=30.0, axis=1) -> int:
    """Magnetometer ``axis`` (0, 1, 2 = x, y, z) with the wrong sign for ``duration`` s."""
    k, axis = _start(mag, k), _axis(axis)
    n = _samples("duration", duration, rate)
    mag[k:k + n, axis] *= -1.0
    return n


def body_magnet(gyro, acc, mag, k, rate, magnitude=50.0, duration=20.0, direction=(2.0, -1.0, 2.0)) -> int:
    """A magnet fixed to the body: ``magnitude`` µT along the body ``direction`` added to the
    magnetometer for ``duration`` s."""
    k = _start(mag, k)
    n = _samples("duration", duration, rate)
    mag[k:k + n] += _magnitude(magnitude) * _unit(direction)
    return n


def hard_iron_ramp(gyro, acc, mag, k, rate, magnitude=20.0, duration=60.0, direction=(1.0, 2.0, -2.0)) -> int:
    """The hard iron changes by ``magnitude`` µT along the body ``direction``: a linear ramp over
    ``duration`` s (its last sample has the whole change), then the change stays to the end of the
    data.  Returns the ramp's samples."""
    k = _start(mag, k)
    n = _samples("duration", duration, rate)
    v = _magnitude(magnitude) * _unit(direction)
    w = np.arange(1, n + 1, dtype=float)[:len(mag) - k] / n
    mag[k:k + n] += w[:, None] * v
    mag[k + n:] += v
    return n


def gyro_glitch(gyro, acc, mag, k, rate, magnitude=20.0, duration=0.1, axis=2) -> int:
    """Gyro ``axis`` reads ``magnitude`` rad/s for ``duration`` s."""
    k, axis = _start(gyro, k), _axis(axis)
    n = _samples("duration", duration, rate)
    gyro[k:k + n, axis] = _magnitude(magnitude, allow_negative=True)
    return n


def gyro_bias_step(gyro, acc, mag, k, rate, magnitude=math.radians(1.0), axis=2) -> int:
    """Gyro ``axis`` gains a bias of ``magnitude`` rad/s from sample ``k`` to the end of the data.
    Returns 0: the change is complete at once."""
    k, axis = _start(gyro, k), _axis(axis)
    gyro[k:, axis] += _magnitude(magnitude, allow_negative=True)
    return 0


def acc_shock(gyro, acc, mag, k, rate, magnitude=3.0, duration=1.0, direction=(1.0, 0.0, 0.0)) -> int:
    """A shock: ``magnitude`` g (``GRAVITY`` m/s² each) along the body ``direction`` added to the
    accelerometer for ``duration`` s."""
    k = _start(acc, k)
    n = _samples("duration", duration, rate)
    acc[k:k + n] += _magnitude(magnitude) * GRAVITY * _unit(direction)
    return n


def world_magnet(gyro, acc, mag, k, rate, euler, magnitude=20.0, duration=20.0, direction=(0.0, 1.0, 0.0)) -> int:
    """A magnet near the path: the world-frame (NED) field
    :math:`d_i = M\\,u\\,\\sin^2(\\pi (i + 1/2) / n)`, i = 0 … n-1 over ``duration`` s (peak norm
    ``magnitude`` µT, along the NED ``direction`` u), rotated into the body by the true attitude
    ``euler`` ((N, 3) roll, pitch, yaw, rad: :math:`R^T d`) and added to the magnetometer."""
    from ..rotation import euler_to_dcm_array
    k = _start(mag, k)
    n = _samples("duration", duration, rate)
    e = np.asarray(euler, dtype=float)
    if e.shape != (len(mag), 3):
        raise ValueError(f"euler must have shape {(len(mag), 3)} (the true attitude of every sample), got {e.shape}")
    m = min(n, len(mag) - k)
    w = np.sin(math.pi * (np.arange(m) + 0.5) / n) ** 2
    d = (_magnitude(magnitude) * w)[:, None] * _unit(direction)        # NED
    mag[k:k + m] += np.einsum("nji,nj->ni", euler_to_dcm_array(e[k:k + m]), d)
    return n
