r"""The kernels' elementary functions in plain IEEE arithmetic: sine and cosine, atan2, asin, exp
and erfc, with no call to the platform's libm.

The filter kernels (:mod:`fieldahrs.euler`, :mod:`fieldahrs.fm`, :mod:`fieldahrs.magbias`,
:mod:`fieldahrs.rotation`, ...) take every transcendental function from here, and the C kernel
(``fmu_src/native/trig.c``) computes the same functions operation by operation, so that

* a loop over several runs vectorised over the runs (the C kernel's BatchFM lanes, lanes.c)
  computes exactly the floats of the per-run step: a call to libm cannot be vectorised, these
  multiplications and additions can, and they round the same way in a vector register as in a
  scalar one (IEEE arithmetic, no fast-math, no fused multiply-add);
* the native FMU gives the same floats whichever compiler, C library and operating system built
  it, and needs no libm (libm's functions differ in their last bits between platforms; only
  ``sqrt``, correctly rounded by IEEE 754, is taken as it is, here ``math.sqrt``).

The methods are fdlibm's (Sun Microsystems, freely distributable; the FreeBSD msun versions), with
its coefficients; the comparisons on the high word of a double are comparisons with the double of
that high word, and the constants are the same decimal literals in both languages.

:func:`sincos` (``k_sin.c``, ``k_cos.c``, ``e_rem_pio2.c``, ``k_rem_pio2.c``):

* for :math:`|x| <` :data:`SINCOS_LIMIT`, the reduction :math:`x = n\,\pi/2 + r + e`,
  :math:`|r| \le \pi/4`, with :math:`n` the nearest integer to :math:`2x/\pi` and :math:`\pi/2`
  split into three parts of 33 bits (Cody-Waite), so that :math:`n\,(\pi/2)_1` and
  :math:`n\,(\pi/2)_2` are exact for :math:`|n| < 2^{20}`; the rounding error of the second
  subtraction is kept (two-sum) in the tail :math:`e`;
* beyond it, :math:`2x/\pi` from 24-bit digits of :math:`x` and of :math:`2/\pi` (1344 bits,
  :data:`TWO_OVER_PI`): exact products and carries, :math:`n \bmod 4` and the fraction exact to
  well beyond 100 bits after its leading zeros whatever :math:`x` (Payne-Hanek), then times
  :math:`\pi/2` in double-double (:math:`r + e` to about :math:`2^{-100}` relative);
* :math:`\sin(r + e) = r + r^3 S(r^2) + e(1 - r^2/2)`, :math:`\cos(r + e) = 1 - r^2/2 + r^4 C(r^2) - re`
  with fdlibm's minimax polynomials (degree 13 and 14), the cosine summed as
  :math:`w + ((1 - w) - r^2/2 + \dots)`, :math:`w = 1 - r^2/2`;
* the quadrant :math:`n \bmod 4` swaps and negates the pair.

Accuracy, measured against numpy's 80-bit long double (``tests/test_trig.py``): sine and cosine
below 0.78 ulp wherever the result exceeds 1e-9 (86 % correctly rounded; glibc: 0.51 ulp, 99.9 %),
and an absolute error below 7e-28 near the zeros at the nonzero multiples of π/2 below the limit,
where the 99 bits of π/2 used limit the relative accuracy; beyond the limit below 0.8 ulp up to
the largest double (the double closest to a multiple of π/2 included).  :func:`atan2` at most
1.25 ulp (1e5 pairs over every quadrant and exponent, 86 % correctly rounded; glibc: 0.51 ulp),
:func:`atan`, :func:`asin` and :func:`exp` below 0.9 ulp, :func:`erfc` at most 2.8 ulp (against a
40-digit reference; glibc's, from the same fdlibm source, is 2.8 ulp off at x = 16.8 too).  The sign of a zero argument is not
kept by :func:`sincos` (``sincos(-0.0)[0]`` is +0.0); NaN and infinities give NaN.
"""
from __future__ import annotations

import math
import struct

__all__ = ["sincos", "sincos_reduced", "atan", "atan2", "asin", "exp", "erfc", "SINCOS_LIMIT", "TWO_OVER_PI"]

#: |x| below which :func:`sincos` uses :func:`sincos_reduced` (and is at most 1 ulp off)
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

#: 2/pi in 24-bit digits: 2/pi = sum TWO_OVER_PI[j] 2^(-24 (j + 1)) (enough for every double)
TWO_OVER_PI = (
    10680707, 7228996, 1387004, 2578385, 16069853, 12639074, 9804092, 4427841, 16666979, 11263675, 12935607,
    2387514, 4345298, 14681673, 3074569, 13734428, 16653803, 1880361, 10960616, 8533493, 3062596, 8710556,
    7349940, 6258241, 3772886, 3769171, 3798172, 8675211, 12450088, 3874808, 9961438, 366607, 15675153, 9132554,
    7151469, 3571407, 2607881, 12013382, 4155038, 6285869, 7677882, 13102053, 15825725, 473591, 9065106,
    15363067, 6271263, 9264392, 5636912, 4652155, 7056368, 13614112, 10155062, 1944035, 9527646, 15080200)
_T2P = tuple(float(d) for d in TWO_OVER_PI)
_DIGITS = 11                             # digits of 2x/pi kept below its (partial) integer digit
_PIO2_HI = 1.5707963267948966            # pi/2 rounded
_PIO2_LO = 6.123233995736766e-17         # pi/2 - _PIO2_HI
_SPLIT = 134217729.0                     # 2^27 + 1 (Veltkamp's split)

_F64 = struct.Struct("<d")
_U64 = struct.Struct("<Q")


def _poly(r, e, q):
    """k_sin.c and k_cos.c on r + e, then the quadrant q (0.0 to 3.0)."""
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


def sincos_reduced(x):
    """``(sin x, cos x)`` by Cody-Waite reduction and polynomials only: valid for
    ``|x| < SINCOS_LIMIT``; for larger or non-finite x the result is meaningless (callers check)."""
    if abs(x) < _PIO4_INSIDE:
        # n = 0: the reduction below gives exactly r = x + 0.0 (a zero as +0.0), e = 0.0, so skip it
        return _poly(x + 0.0, 0.0, 0.0)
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
    return _poly(r, e, fn - 4.0 * float(math.floor(fn * 0.25)))     # n mod 4


def _reduce_large(ax):
    """``(q, r, e)``: ax = (4k + q) pi/2 + r + e, |r| <= pi/4, for a finite ax >= 2^13 (Payne-Hanek:
    2 ax / pi from 24-bit digits, every product and carry exact)."""
    m, ex = math.frexp(ax)                  # ax = m 2^ex, 0.5 <= m < 1
    ex -= 1                                 # 2^ex <= ax < 2^(ex + 1)
    # ax = x0 2^e0 + x1 2^(e0 - 24) + x2 2^(e0 - 48), integer digits below 2^24; e0 = 24 j + s
    # with -22 <= s <= 0 (the digits of 2/pi above j weigh multiples of 4: n mod 4 needs none)
    e0 = max(ex - 23, 2)
    if e0 % 24 == 1:
        e0 += 1
    top = (e0 + 23) // 24 - 1               # the first digit of 2/pi used
    s = e0 - 24 * (top + 1)
    v = ax * math.ldexp(1.0, -e0)
    x0 = float(math.floor(v))
    v = (v - x0) * 16777216.0
    x1 = float(math.floor(v))
    x2 = (v - x1) * 16777216.0
    # digit t of 2 ax / pi (weight 2^(s - 24 t)): sum of x_i 2/pi[top + t - i], each product < 2^48
    d = []
    for t in range(_DIGITS + 1):
        k = top + t
        a = x0 * _T2P[k]
        if k >= 1:
            a = a + x1 * _T2P[k - 1]
        if k >= 2:
            a = a + x2 * _T2P[k - 2]
        d.append(a)
    for t in range(_DIGITS, 0, -1):         # carries: every digit below 2^24
        c = float(math.floor(d[t] * 5.9604644775390625e-08))
        d[t] = d[t] - c * 16777216.0
        d[t - 1] = d[t - 1] + c
    # the integer part n of 2 ax / pi (its last two bits) and the fraction's first digit a0 2^s
    ps = math.ldexp(1.0, s)
    big = float(math.floor(d[0] * ps))
    a0 = d[0] - big * math.ldexp(1.0, -s)
    n = big - 4.0 * float(math.floor(big * 0.25))
    neg = a0 * ps + d[1] * math.ldexp(1.0, s - 24) >= 0.5       # exact: the fraction >= 1/2
    if neg:
        # round up: the fraction becomes -(1 - f), 1 - f by complementing each digit
        n = n + 1.0
        a0 = math.ldexp(1.0, -s) - 1.0 - a0
        for t in range(1, _DIGITS + 1):
            d[t] = 16777215.0 - d[t]
        d[_DIGITS] = d[_DIGITS] + 1.0
    # the fraction's pieces (exact, each below the last unit of the one before), from the first nonzero
    p = [a0 * ps] + [d[t] * math.ldexp(1.0, s - 24 * t) for t in range(1, _DIGITS + 1)]
    f = 0
    while f < _DIGITS - 5 and p[f] == 0.0:
        f += 1
    h = p[f] + p[f + 1]                     # exact (48 bits at most), as the next two sums
    lo = p[f + 2] + p[f + 3]
    hi = h + lo
    lo = ((h - hi) + lo) + (p[f + 4] + p[f + 5])
    # (hi + lo) pi/2: hi * _PIO2_HI exactly as ph + pe (Dekker), the rest in double
    ph = hi * _PIO2_HI
    t = _SPLIT * hi
    ah = t - (t - hi)
    al = hi - ah
    t = _SPLIT * _PIO2_HI
    bh = t - (t - _PIO2_HI)
    bl = _PIO2_HI - bh
    pe = ((ah * bh - ph) + ah * bl + al * bh) + al * bl
    tail = pe + (hi * _PIO2_LO + lo * _PIO2_HI)
    r = ph + tail
    e = (ph - r) + tail
    if neg:
        return n - 4.0 * float(math.floor(n * 0.25)), -r, -e
    return n, r, e


def sincos(x):
    """``(sin x, cos x)`` for every float: :func:`sincos_reduced` for ``|x| < SINCOS_LIMIT``, the
    exact reduction beyond; NaN and infinities give NaN."""
    ax = abs(x)
    if ax < SINCOS_LIMIT:
        return sincos_reduced(x)
    if not ax < math.inf:
        return _poly(x - x, 0.0, 0.0)
    q, r, e = _reduce_large(ax)
    if x < 0.0:
        q, r, e = 4.0 - q if q != 0.0 else 0.0, -r, -e
    return _poly(r, e, q)


# ------------------------------------------------------------------ atan, atan2 (s_atan.c, e_atan2.c)
_ATANHI = (0.4636476090008061, 0.7853981633974483, 0.982793723247329, 1.5707963267948966)
_ATANLO = (2.2698777452961687e-17, 3.061616997868383e-17, 1.3903311031230998e-17, 6.123233995736766e-17)
_AT0, _AT1, _AT2, _AT3 = 0.3333333333333293, -0.19999999999876483, 0.14285714272503466, -0.11111110405462356
_AT4, _AT5, _AT6, _AT7 = 0.09090887133436507, -0.0769187620504483, 0.06661073137387531, -0.058335701337905735
_AT8, _AT9, _AT10 = 0.049768779946159324, -0.036531572744216916, 0.016285820115365782
_PI = 3.141592653589793
_PI_LO = 1.2246467991473532e-16
_PIO4 = 0.7853981633974483


def atan(x):
    """arctan x (fdlibm ``s_atan.c``): reduced by atan(x) = atan(c) + atan((x - c)/(1 + cx)), c in
    {0, 1/2, 1, 3/2, inf}, then an odd polynomial of degree 23."""
    ax = abs(x)
    if not ax < 7.378697629483821e+19:              # |x| >= 2^66, NaN
        if x != x:
            return x + x
        return _ATANHI[3] + _ATANLO[3] if x > 0.0 else -_ATANHI[3] - _ATANLO[3]
    if ax < 0.4375:
        if ax < 7.450580596923828e-09:              # 2^-27: atan x = x (the zero's sign kept)
            return x
        i = -1
        t = x
    elif ax < 1.1875:
        if ax < 0.6875:
            i = 0
            t = (2.0 * ax - 1.0) / (2.0 + ax)
        else:
            i = 1
            t = (ax - 1.0) / (ax + 1.0)
    elif ax < 2.4375:
        i = 2
        t = (ax - 1.5) / (1.0 + 1.5 * ax)
    else:
        i = 3
        t = -1.0 / ax
    z = t * t
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    if i < 0:
        return t - t * (s1 + s2)
    z = _ATANHI[i] - ((t * (s1 + s2) - _ATANLO[i]) - t)
    return -z if x < 0.0 else z


def atan2(y, x):
    """The angle of (x, y) in [-pi, pi] (fdlibm ``e_atan2.c``): atan |y/x| placed in its quadrant,
    with pi's rounding error added back; atan2(±0, x) is ±0 for x >= +0 and ±pi for x <= -0,
    ±pi/2 for x = ±0 and y != 0, NaN for a NaN."""
    if x != x or y != y:
        return x + y
    if x == 1.0:
        return atan(y)
    ny = math.copysign(1.0, y) < 0.0
    nx = math.copysign(1.0, x) < 0.0
    if y == 0.0:
        if not nx:
            return y
        return -_PI if ny else _PI
    if x == 0.0:
        return -_ATANHI[3] if ny else _ATANHI[3]
    ax, ay = abs(x), abs(y)
    if ax == math.inf:
        if ay == math.inf:
            z = 3.0 * _PIO4 if nx else _PIO4
        else:
            z = _PI if nx else 0.0
        return -z if ny else z
    if ay == math.inf:
        return -_ATANHI[3] if ny else _ATANHI[3]
    if ay > ax * 1.152921504606847e+18:             # |y/x| > 2^60: pi/2 (rounded) on either side
        z = _ATANHI[3] + 0.5 * _PI_LO
        nx = False
    elif nx and ax > ay * 1.152921504606847e+18:    # x < 0, |y/x| < 2^-60
        z = 0.0
    else:
        z = atan(ay / ax)
    if not nx:
        return -z if ny else z
    if ny:
        return (z - _PI_LO) - _PI
    return _PI - (z - _PI_LO)


# ------------------------------------------------------------------ asin (e_asin.c)
_PS0, _PS1, _PS2 = 0.16666666666666666, -0.3255658186224009, 0.20121253213486293
_PS3, _PS4, _PS5 = -0.04005553450067941, 0.0007915349942898145, 3.479331075960212e-05
_QS1, _QS2 = -2.403394911734414, 2.0209457602335057
_QS3, _QS4 = -0.6882839716054533, 0.07703815055590194
_ASIN_NEAR1 = 0.9749999046325684                    # the double of high word 0x3FEF3333 (|x| > 0.975)


def _high(x):
    """x with the low 32 bits of its representation cleared (fdlibm's SET_LOW_WORD(x, 0))."""
    return _F64.unpack(_U64.pack(_U64.unpack(_F64.pack(x))[0] & 0xFFFFFFFF00000000))[0]


def asin(x):
    """arcsin x in [-pi/2, pi/2] (fdlibm ``e_asin.c``): x + x^3 R(x^2) below 1/2, pi/2 - 2 asin
    sqrt((1 - x)/2) above; NaN outside [-1, 1]."""
    ax = abs(x)
    if not ax < 1.0:
        if ax == 1.0:
            return x * _PIO2_HI + x * _PIO2_LO
        if x != x:
            return x + x
        return math.nan
    if ax < 0.5:
        if ax < 1.4901161193847656e-08:             # 2^-26: asin x = x (the zero's sign kept)
            return x
        t = x * x
        p = t * (_PS0 + t * (_PS1 + t * (_PS2 + t * (_PS3 + t * (_PS4 + t * _PS5)))))
        q = 1.0 + t * (_QS1 + t * (_QS2 + t * (_QS3 + t * _QS4)))
        return x + x * (p / q)
    w = 1.0 - ax
    t = w * 0.5
    p = t * (_PS0 + t * (_PS1 + t * (_PS2 + t * (_PS3 + t * (_PS4 + t * _PS5)))))
    q = 1.0 + t * (_QS1 + t * (_QS2 + t * (_QS3 + t * _QS4)))
    s = math.sqrt(t)
    if ax >= _ASIN_NEAR1:
        w = p / q
        t = _PIO2_HI - (2.0 * (s + s * w) - _PIO2_LO)
    else:
        w = _high(s)
        c = (t - w * w) / (s + w)
        r = p / q
        p = 2.0 * s * r - (_PIO2_LO - 2.0 * c)
        q = _PIO4 - 2.0 * w
        t = _PIO4 - (p - q)
    return t if x > 0.0 else -t


# ------------------------------------------------------------------ exp (e_exp.c), erfc (s_erf.c)
_O_THRESHOLD = 709.782712893384
_U_THRESHOLD = -745.1332191019411
_LN2HI = 0.6931471803691238
_LN2LO = 1.9082149292705877e-10
_INVLN2 = 1.4426950408889634
_P1, _P2, _P3 = 0.16666666666666602, -0.0027777777777015593, 6.613756321437934e-05
_P4, _P5 = -1.6533902205465252e-06, 4.1381367970572385e-08


def exp(x):
    """e^x (fdlibm ``e_exp.c``): x = k ln2 + r, |r| <= ln2/2, exp r = 1 + r + r c/(2 - c) with a
    degree-10 polynomial c, times 2^k; +inf beyond 709.78, 0 below -745.13."""
    ax = abs(x)
    if not ax < 709.7822265625:                     # the double of high word 0x40862E42, NaN
        if x != x:
            return x + x
        if x > _O_THRESHOLD:
            return math.inf
        if x < _U_THRESHOLD:
            return 0.0
    if ax >= 0.3465735912322998:                    # high word above 0x3fd62e42 (|x| > ln2/2)
        if ax < 1.0397205352783203:                 # high word below 0x3FF0A2B2 (|x| < 1.5 ln2)
            if x > 0.0:
                hi, lo, k = x - _LN2HI, _LN2LO, 1
            else:
                hi, lo, k = x + _LN2HI, -_LN2LO, -1
        else:
            k = int(_INVLN2 * x + (0.5 if x > 0.0 else -0.5))
            t = float(k)
            hi = x - t * _LN2HI
            lo = t * _LN2LO
        r = hi - lo
    elif ax < 3.725290298461914e-09:                # 2^-28
        return 1.0 + x
    else:
        r, hi, lo, k = x, 0.0, 0.0, 0
    t = r * r
    c = r - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    if k == 0:
        return 1.0 - ((r * c) / (c - 2.0) - r)
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)
    if k >= -1021:
        if k == 1024:
            return y * 2.0 * 8.98846567431158e+307
        return y * math.ldexp(1.0, k)
    return y * math.ldexp(1.0, k + 1000) * 9.332636185032189e-302


_ERX = 0.8450629115104675
_PP = (0.12837916709551256, -0.3250421072470015, -0.02848174957559851, -0.005770270296489442,
       -2.3763016656650163e-05)
_QQ = (0.39791722395915535, 0.0650222499887673, 0.005081306281875766, 0.00013249473800432164,
       -3.960228278775368e-06)
_PA = (-0.0023621185607526594, 0.41485611868374833, -0.3722078760357013, 0.31834661990116175, -0.11089469428239668,
       0.035478304325618236, -0.002166375594868791)
_QA = (0.10642088040084423, 0.540397917702171, 0.07182865441419627, 0.12617121980876164, 0.01363708391202905,
       0.011984499846799107)
_RA = (-0.009864944034847148, -0.6938585727071818, -10.558626225323291, -62.375332450326006, -162.39666946257347,
       -184.60509290671104, -81.2874355063066, -9.814329344169145)
_SA = (19.651271667439257, 137.65775414351904, 434.56587747522923, 645.3872717332679, 429.00814002756783,
       108.63500554177944, 6.570249770319282, -0.0604244152148581)
_RB = (-0.0098649429247001, -0.799283237680523, -17.757954917754752, -160.63638485582192, -637.5664433683896,
       -1025.0951316110772, -483.5191916086514)
_SB = (30.33806074348246, 325.7925129965739, 1536.729586084437, 3199.8582195085955, 2553.0504064331644,
       474.52854120695537, -22.44095244658582)


def erfc(x):
    """1 - erf x (fdlibm ``s_erf.c``): rational approximations on [0, 0.84375), [0.84375, 1.25),
    and exp(-x^2 - 0.5625 + R/S)/x up to 28 (0 beyond, 2 below -6)."""
    ax = abs(x)
    if not ax < math.inf:
        if x != x:
            return x + x
        return 0.0 if x > 0.0 else 2.0
    if ax < 0.84375:
        if ax < 1.3877787807814457e-17:             # 2^-56
            return 1.0 - x
        z = x * x
        r = _PP[0] + z * (_PP[1] + z * (_PP[2] + z * (_PP[3] + z * _PP[4])))
        s = 1.0 + z * (_QQ[0] + z * (_QQ[1] + z * (_QQ[2] + z * (_QQ[3] + z * _QQ[4]))))
        y = r / s
        if x < 0.25:
            return 1.0 - (x + x * y)
        r = x * y
        r = r + (x - 0.5)
        return 0.5 - r
    if ax < 1.25:
        s = ax - 1.0
        P = _PA[0] + s * (_PA[1] + s * (_PA[2] + s * (_PA[3] + s * (_PA[4] + s * (_PA[5] + s * _PA[6])))))
        Q = 1.0 + s * (_QA[0] + s * (_QA[1] + s * (_QA[2] + s * (_QA[3] + s * (_QA[4] + s * _QA[5])))))
        if x > 0.0:
            return (1.0 - _ERX) - P / Q
        return 1.0 + (_ERX + P / Q)
    if ax < 28.0:
        s = 1.0 / (ax * ax)
        if ax < 2.8571414947509766:                 # the double of high word 0x4006DB6D (1/0.35)
            R = _RA[0] + s * (_RA[1] + s * (_RA[2] + s * (_RA[3] + s * (_RA[4] + s * (_RA[5] + s * (
                _RA[6] + s * _RA[7]))))))
            S = 1.0 + s * (_SA[0] + s * (_SA[1] + s * (_SA[2] + s * (_SA[3] + s * (_SA[4] + s * (
                _SA[5] + s * (_SA[6] + s * _SA[7])))))))
        else:
            if x < 0.0 and ax >= 6.0:
                return 2.0
            R = _RB[0] + s * (_RB[1] + s * (_RB[2] + s * (_RB[3] + s * (_RB[4] + s * (_RB[5] + s * _RB[6])))))
            S = 1.0 + s * (_SB[0] + s * (_SB[1] + s * (_SB[2] + s * (_SB[3] + s * (_SB[4] + s * (
                _SB[5] + s * _SB[6]))))))
        z = _high(ax)
        r = exp(-z * z - 0.5625) * exp((z - ax) * (z + ax) + R / S)
        if x > 0.0:
            return r / ax
        return 2.0 - r / ax
    return 0.0 if x > 0.0 else 2.0
