"""fieldahrs.trig: the kernels' sine and cosine."""
import math

import numpy as np
import pytest

from fieldahrs.trig import SINCOS_LIMIT, sincos, sincos_reduced

LONG = np.finfo(np.longdouble).nmant >= 63        # an 80- or 128-bit long double to compare with


def angles(seed=0):
    rng = np.random.default_rng(seed)
    xs = [rng.uniform(-b, b, 4000) for b in (1e-6, 1e-2, 1.0, math.pi, 10.0, 1e3, 0.999 * SINCOS_LIMIT)]
    # near the multiples of pi/4 and pi/2 where the reduction changes quadrant
    k = np.arange(-64, 65)
    xs += [k * math.pi / 4 + d for d in (-1e-12, 0.0, 1e-12)]
    return np.concatenate(xs)


@pytest.mark.skipif(not LONG, reason="needs an extended-precision long double for the reference")
def test_sincos_accuracy():
    x = np.concatenate([angles(), np.arange(-6366, 6367) * (math.pi / 2)])
    got = np.array([sincos(v) for v in x]).T
    xl = x.astype(np.longdouble)
    for v, ref in zip(got, (np.sin(xl), np.cos(xl))):
        err = np.abs(v - ref)
        big = np.abs(ref) > 1e-9
        ulp = err[big] / np.spacing(np.abs(ref[big].astype(float)))
        assert ulp.max() < 0.8, ulp.max()                  # faithful (libm: 0.51)
        assert err[~big].max() < 1e-27                     # near the zeros at k pi/2, k != 0
        assert np.mean(v == ref.astype(float)) > 0.8      # mostly correctly rounded


def test_sincos_special_values():
    assert sincos(0.0) == (0.0, 1.0)
    assert sincos(-0.0) == (0.0, 1.0)
    assert sincos(1e-9) == (1e-9, 1.0)
    # beyond the limit and for NaN: libm's values
    for v in (SINCOS_LIMIT, -2.5e4, 1e300, math.nan):
        got, ref = sincos(v), (math.sin(v), math.cos(v))
        np.testing.assert_array_equal(got, ref)
    # below the limit the reduced form is used
    assert sincos(0.5 * SINCOS_LIMIT) == sincos_reduced(0.5 * SINCOS_LIMIT)


def test_sincos_quadrants_consistent():
    x = angles(1)
    x = x[np.abs(x) < 100]
    s, c = np.array([sincos(v) for v in x]).T
    np.testing.assert_allclose(s * s + c * c, 1.0, rtol=0, atol=4e-16)
    s2, c2 = np.array([sincos(v + math.pi / 2) for v in x]).T
    np.testing.assert_allclose(s2, c, atol=2e-15)
    np.testing.assert_allclose(c2, -s, atol=2e-15)
