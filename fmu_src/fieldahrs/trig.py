r"""Sine and cosine of one angle, in plain arithmetic, for the kernels.

The filter kernels (:mod:`fieldahrs.euler`, :mod:`fieldahrs.fm`, :mod:`fieldahrs.magbias`) take
their sines and cosines from :func:`sincos` instead of libm, so that a loop over runs vectorised
over several runs at a time (numba's batch lanes did so until issue 15; the C kernel's lanes.c may
again) computes exactly the floats of the per-run step: a call to libm cannot be vectorised, these
multiplications and additions can, and they round the same way in a vector register as in a
scalar one (IEEE arithmetic, no fast-math, no fused multiply-add).

Method (fdlibm / FreeBSD ``k_sin.c``, ``k_cos.c``, ``e_rem_pio2.c``):

* reduction :math:`x = n\,\pi/2 + r + e`, :math:`|r| \le \pi/4`, with :math:`n` the nearest
  integer to :math:`2x/\pi` and :math:`\pi/2` split into three parts of 33 bits (Cody-Waite), so
  that :math:`n\,(\pi/2)_1` and :math:`n\,(\pi/2)_2` are exact for :math:`|n| < 2^{20}`; the
  rounding error of the second subtraction is kept (two-sum) in the tail :math:`e`;
* :math:`\sin(r + e) = r + r^3 S(r^2) + e(1 - r^2/2)`, :math:`\cos(r + e) = 1 - r^2/2 + r^4 C(r^2) - re`
  with fdlibm's minimax polynomials (degree 13 and 14), the cosine summed as
  :math:`w + ((1 - w) - r^2/2 + \dots)`, :math:`w = 1 - r^2/2`;
* the quadrant :math:`n \bmod 4` swaps and negates the pair.

Accuracy, measured against numpy's 80-bit long double on 40 000 angles up to 10^4 in magnitude
(random, and on and around the multiples of π/4): below 0.78 ulp wherever the result exceeds 1e-9
(86 % correctly rounded; glibc: 0.51 ulp, 99.9 %), and an absolute error below 7e-28 near the zeros
at the nonzero multiples of π/2, where the 99 bits of π/2 used limit the relative accuracy
(fdlibm reduces further there; no filter angle is that close to a multiple of π/2 and needs it).
Beyond :data:`SINCOS_LIMIT`, or for NaN and infinities, :func:`sincos` returns libm's values (the
attitude kernels never get there with a usable sample: their angles are wrapped to (−π, π] every
step).  The sign of a zero argument is not kept (``sincos(-0.0)[0]`` is +0.0).
"""
from __future__ import annotations

import math


__all__ = ["sincos", "sincos_reduced", "sincos_libm", "SINCOS_LIMIT"]

#: |x| below which :func:`sincos_reduced` is used (and is at most 1 ulp off)
SINCOS_LIMIT = 1.0e4

_INVPIO2 = 6.36619772367581382433e-01    # 2/pi
_PIO2_1 = 1.57079632673412561417e+00     # first 33 bits of pi/2
_PIO2_2 = 6.07710050630396597660e-11     # next 33 bits
_PIO2_3 = 2.02226624871116645580e-21     # next 33 bits
#: |x| below which n = floor(2x/pi + 1/2) is 0 for certain (pi/4 = 0.785...)
_PIO4_INSIDE = 0.78
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


def sincos_reduced(x):
    """``(sin x, cos x)`` by reduction and polynomials only (no call): valid for
    ``|x| < SINCOS_LIMIT``; for larger or non-finite x the result is meaningless (callers check)."""
    if abs(x) < _PIO4_INSIDE:
        # n = 0: the reduction below gives exactly r = x + 0.0 (a zero as +0.0), e = 0.0, so skip it
        r, e, q = x + 0.0, 0.0, 0.0
    else:
        y = x * _INVPIO2 + 0.5
        # the float -> integer conversion of floor must not see NaN or a huge value (undefined in
        # compiled code); no valid argument comes near 1e6
        fn = float(math.floor(y if abs(y) < 1.0e6 else 0.0))
        # x - n pi/2 as r + e: the first product and difference are exact, the second difference is
        # a two-sum (its rounding error kept in e), the third part goes into e
        r1 = x - fn * _PIO2_1
        w = fn * _PIO2_2
        r2 = r1 - w
        bb = r2 - r1
        e = ((r1 - (r2 - bb)) - (w + bb)) - fn * _PIO2_3
        r = r2 + e
        e = (r2 - r) + e
        q = fn - 4.0 * float(math.floor(fn * 0.25))      # n mod 4
    # k_sin.c, k_cos.c with the tail e
    z = r * r
    v = z * r
    sr = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    s = r - ((z * (0.5 * e - v * sr) - e) - v * _S1)
    w2 = z * z
    cr = z * (_C1 + z * (_C2 + z * _C3)) + w2 * w2 * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + (z * cr - r * e))
    if q == 0.0:
        return s, c
    if q == 1.0:
        return c, -s
    if q == 2.0:
        return -s, -c
    return -c, s


def sincos(x):
    """``(sin x, cos x)``: :func:`sincos_reduced` for ``|x| < SINCOS_LIMIT``, libm otherwise."""
    if abs(x) < SINCOS_LIMIT:
        return sincos_reduced(x)
    return math.sin(x), math.cos(x)


def sincos_libm(x):
    """``(math.sin(x), math.cos(x))``: for the estimators that always run interpreted (EKF, SR, CF),
    where libm is five times faster than :func:`sincos` in Python and no lane needs their floats."""
    return math.sin(x), math.cos(x)
