"""fieldahrs.trig and its C twin (fmu_src/native/trig.c): the kernels' sine and cosine, atan2,
asin, exp and erfc without libm, accurate to an ulp or two over their whole domain, and the same
floats bit for bit in Python and C."""
import ctypes
import math
import os
import subprocess
import sys
from decimal import Decimal, localcontext

import numpy as np
import pytest

from fieldahrs import native, trig
from fieldahrs.trig import SINCOS_LIMIT, TWO_OVER_PI, asin, atan, atan2, erfc, exp, sincos, sincos_reduced

LONG = np.finfo(np.longdouble).nmant >= 63        # an 80- or 128-bit long double to compare with
needs_long = pytest.mark.skipif(not LONG, reason="needs an extended-precision long double for the reference")
SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 1e-17, 0.25, 0.4375, 0.5, 0.6875,
           0.84375, 0.975, 0.9749999046325684, 1.0, -1.0, 1.0000000000000002, 1.1875, 1.25, 2.4375, 6.0, 28.0,
           709.78, 709.79, -745.1, -745.2, 1e4, 1e22, 1.7976931348623157e308, math.inf, -math.inf, math.nan]


def ulps(got, ref):
    """|got - ref| in units of the last place of ref rounded to a double (subnormals: 5e-324)."""
    got = np.asarray(got, dtype=np.longdouble)
    r = np.asarray(ref, dtype=np.longdouble)
    return np.abs(got - r) / np.spacing(np.abs(r.astype(float))).astype(np.longdouble)


def scattered(n, lo, hi, seed):
    """n floats of both signs with log2 |x| uniform in [lo, hi]."""
    rng = np.random.default_rng(seed)
    return rng.choice([-1.0, 1.0], n) * np.exp2(rng.uniform(lo, hi, n))


def angles(seed=0):
    rng = np.random.default_rng(seed)
    xs = [rng.uniform(-b, b, 4000) for b in (1e-6, 1e-2, 1.0, math.pi, 10.0, 1e3, 0.999 * SINCOS_LIMIT)]
    # near the multiples of pi/4 and pi/2 where the reduction changes quadrant
    k = np.arange(-64, 65)
    xs += [k * math.pi / 4 + d for d in (-1e-12, 0.0, 1e-12)]
    return np.concatenate(xs)


# ------------------------------------------------------------------ sine and cosine
@needs_long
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


@needs_long
def test_sincos_beyond_the_limit_is_accurate():
    """The exact reduction: below an ulp up to the largest double, the worst case of all doubles
    (closest to a multiple of pi/2) included."""
    x = np.concatenate([scattered(6000, math.log2(SINCOS_LIMIT), 1023.9, 1),
                        [SINCOS_LIMIT, -SINCOS_LIMIT, 1e22, 2.0 ** 1023, 1.7976931348623157e308,
                         6381956970095103 * 2.0 ** 797]])
    got = np.array([sincos(float(v)) for v in x]).T
    xl = x.astype(np.longdouble)
    for v, ref in zip(got, (np.sin(xl), np.cos(xl))):
        assert ulps(v, ref).max() < 0.8
    assert sincos(1e22)[0] == -0.8522008497671888          # sin(1e22) = -0.852200849767188801...
    # 6381956970095103 2^797 is 4.687e-19 off an odd multiple of pi/2: its cosine to the last bit
    assert sincos(6381956970095103 * 2.0 ** 797)[1] == -4.687165924254628e-19


def test_sincos_special_values():
    assert sincos(0.0) == (0.0, 1.0)
    assert sincos(-0.0) == (0.0, 1.0)
    assert sincos(1e-9) == (1e-9, 1.0)
    for v in (math.inf, -math.inf, math.nan):
        assert all(math.isnan(c) for c in sincos(v))
    # below the limit the reduced form is used, beyond it odd and even as sine and cosine are
    assert sincos(0.5 * SINCOS_LIMIT) == sincos_reduced(0.5 * SINCOS_LIMIT)
    for v in (SINCOS_LIMIT, 3e5, 1e15, 1e300):
        s, c = sincos(v)
        assert sincos(-v) == (-s, c)


def test_sincos_quadrants_consistent():
    x = angles(1)
    x = x[np.abs(x) < 100]
    s, c = np.array([sincos(v) for v in x]).T
    np.testing.assert_allclose(s * s + c * c, 1.0, rtol=0, atol=4e-16)
    s2, c2 = np.array([sincos(v + math.pi / 2) for v in x]).T
    np.testing.assert_allclose(s2, c, atol=2e-15)
    np.testing.assert_allclose(c2, -s, atol=2e-15)


def test_two_over_pi_digits():
    """TWO_OVER_PI is 2/pi in 24-bit digits: pi from Machin's formula in integers."""
    bits = 24 * len(TWO_OVER_PI) + 64

    def arctan_inv(n):                                     # atan(1/n) 2^bits
        x = s = (1 << bits) // n
        k, sign = 1, -1
        while x:
            x //= n * n
            s += sign * (x // (2 * k + 1))
            sign, k = -sign, k + 1
        return s
    pi = 16 * arctan_inv(5) - 4 * arctan_inv(239)
    v = (2 << (2 * bits)) // pi
    assert list(TWO_OVER_PI) == [(v >> (bits - 24 * (j + 1))) & 0xFFFFFF for j in range(len(TWO_OVER_PI))]


# ------------------------------------------------------------------ atan2, atan, asin
def pairs(n, seed):
    """(y, x) over every quadrant: exponents from -1074 to 1023 apart, near each other and on the axes."""
    rng = np.random.default_rng(seed)
    y = scattered(n, -60, 60, seed)
    x = scattered(n, -60, 60, seed + 1)
    near = rng.random(n) < 0.4                              # |y/x| near 1, 1/2, 3/2 (atan's breakpoints)
    x[near] = y[near] * rng.choice([-1, 1], near.sum()) * rng.choice([0.5, 1.0, 1.5, 0.4375, 2.4375], near.sum()) \
        * (1 + rng.normal(scale=1e-3, size=near.sum()))
    wide = rng.random(n) < 0.1
    x[wide] = scattered(wide.sum(), -1074, 1023, seed + 2)
    return y, x


@needs_long
def test_atan2_accuracy():
    y, x = pairs(100_000, 3)
    got = np.array([atan2(a, b) for a, b in zip(y.tolist(), x.tolist())])
    err = ulps(got, np.arctan2(y.astype(np.longdouble), x.astype(np.longdouble)))
    assert err.max() < 1.5, err.max()                      # measured 1.23 (glibc: 0.51)
    assert np.mean(err < 0.5) > 0.8                         # mostly correctly rounded (87 %)


@needs_long
def test_atan_and_asin_accuracy():
    x = np.concatenate([scattered(20_000, -30, 70, 4), np.random.default_rng(5).uniform(-3, 3, 20_000)])
    assert ulps([atan(v) for v in x.tolist()], np.arctan(x.astype(np.longdouble))).max() < 1.0
    u = np.concatenate([np.random.default_rng(6).uniform(-1, 1, 40_000), scattered(5000, -60, -1, 7),
                        1.0 - np.exp2(-np.random.default_rng(8).uniform(1, 53, 5000))])
    assert ulps([asin(v) for v in u.tolist()], np.arcsin(u.astype(np.longdouble))).max() < 1.0


def same(a, b):
    """Equal floats, the sign of a zero too, or both NaN."""
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1.0, a) == math.copysign(1.0, b))


def test_atan2_special_values():
    """Zeros, infinities and NaNs as C99 Annex F says (libm's): atan2(±0, x) is ±0 for x >= +0 and
    ±pi for x <= -0, ±pi/2 on the y axis, ±pi/4 and ±3pi/4 for the infinities."""
    vals = [0.0, -0.0, 5e-324, -5e-324, 1.0, -1.0, 2.5, -2.5, 1e300, -1e300, math.inf, -math.inf, math.nan]
    for y in vals:
        for x in vals:
            got, ref = atan2(y, x), math.atan2(y, x)
            assert same(got, ref) or abs(got - ref) <= math.ulp(ref), (y, x, got, ref)
    assert atan2(0.0, -1.0) == math.pi and atan2(-0.0, -1.0) == -math.pi
    assert atan2(0.0, -0.0) == math.pi and same(atan2(-0.0, 0.0), -0.0)
    assert atan2(1.0, 0.0) == math.pi / 2 and atan2(-1.0, -0.0) == -math.pi / 2
    # quadrants: |atan2| <= pi, the sign of y's, |.| > pi/2 for x < 0
    y, x = pairs(2000, 9)
    z = np.array([atan2(a, b) for a, b in zip(y.tolist(), x.tolist())])
    assert np.all(np.abs(z) <= math.pi) and np.all(np.sign(z) == np.sign(y))
    assert np.all(np.abs(z[x > 0]) <= math.pi / 2) and np.all(np.abs(z[x < 0]) >= math.pi / 2)


def test_asin_special_values():
    assert same(asin(0.0), 0.0) and same(asin(-0.0), -0.0) and asin(5e-324) == 5e-324
    assert asin(1.0) == math.pi / 2 and asin(-1.0) == -math.pi / 2
    for v in (1.0000000000000002, -1.0000000000000002, 2.0, math.inf, -math.inf, math.nan):
        assert math.isnan(asin(v))
    assert same(atan(-0.0), -0.0) and atan(math.inf) == math.pi / 2 and math.isnan(atan(math.nan))


# ------------------------------------------------------------------ exp, erfc
@needs_long
def test_exp_accuracy():
    x = np.concatenate([np.random.default_rng(10).uniform(-745.1, 709.78, 30_000),
                        np.random.default_rng(11).uniform(-2, 2, 20_000), scattered(5000, -60, -1, 12)])
    got = np.array([exp(v) for v in x.tolist()])
    assert ulps(got, np.exp(x.astype(np.longdouble))).max() < 1.0


def erfc_reference(x):
    """erfc(x) to 40 digits (a Decimal): the Taylor series of erf below 3, the continued fraction
    exp(-x^2)/sqrt(pi) / (x + (1/2)/(x + 1/(x + (3/2)/(x + ...)))) above."""
    with localcontext() as ctx:
        ctx.prec = 80
        d = Decimal(x)
        pi = Decimal("3.14159265358979323846264338327950288419716939937510582097494459230781640628620899863")
        if abs(d) < 3:
            term, s, n = d, d, 0
            while abs(term) > Decimal(10) ** -70:
                n += 1
                term = -term * d * d / n
                s += term / (2 * n + 1)
            return +(1 - 2 * s / pi.sqrt())
        a = abs(d)
        f = a
        for k in range(400, 0, -1):
            f = a + (Decimal(k) / 2) / f
        v = (-a * a).exp() / pi.sqrt() / f
        return +(v if d > 0 else 2 - v)


def test_erfc_accuracy():
    rng = np.random.default_rng(13)
    x = np.concatenate([rng.uniform(-6, 6, 1500), rng.uniform(0, 27.2, 800), [0.84375, 1.25, 2.8571414947509766]])
    got = [erfc(v) for v in x.tolist()]
    ref = [erfc_reference(v) for v in x.tolist()]
    err = [float(abs(Decimal(g) - r)) / math.ulp(float(r)) for g, r in zip(got, ref)]
    assert max(err) < 3.0, max(err)       # fdlibm's two exps beyond 1.25 (measured 2.2; glibc 2.36: 2.4)
    assert max(e for e, v in zip(err, x) if v < 1.25) < 2.0                 # the rational approximations


def test_exp_erfc_special_values():
    assert exp(0.0) == 1.0 and exp(-0.0) == 1.0 and exp(5e-324) == 1.0
    assert exp(709.79) == math.inf and exp(math.inf) == math.inf
    assert exp(-745.2) == 0.0 and exp(-math.inf) == 0.0 and math.isnan(exp(math.nan))
    assert exp(-745.1) == 5e-324                            # the smallest subnormal, rounded once
    assert erfc(0.0) == 1.0 and erfc(math.inf) == 0.0 and erfc(-math.inf) == 2.0 and math.isnan(erfc(math.nan))
    assert erfc(28.0) == 0.0 and erfc(-6.0) == 2.0 and 0.0 < erfc(26.5) < 1e-306


# ------------------------------------------------------------------ C and Python alike
def c_functions(lib):
    for name, n in (("fa_atan", 1), ("fa_atan2", 2), ("fa_asin", 1), ("fa_exp", 1), ("fa_erfc", 1)):
        f = getattr(lib, name)
        f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double] * n
    return lib


def bits(a):
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.int64)


@pytest.mark.skipif(not native.AVAILABLE, reason=f"C kernel not built: {native.REASON}")
def test_c_twins_bit_identical():
    """fa_atan, fa_atan2, fa_asin, fa_exp and fa_erfc of the C kernel give trig's floats bit for bit."""
    lib = c_functions(ctypes.CDLL(native.LIBRARY))
    rng = np.random.default_rng(14)
    x = np.concatenate([SPECIAL, [-v for v in SPECIAL], scattered(20_000, -1074, 1023, 15), rng.uniform(-3, 3, 20_000),
                        rng.uniform(-800, 800, 5000), rng.uniform(-1, 1, 5000)]).tolist()
    for cf, pf in ((lib.fa_atan, atan), (lib.fa_asin, asin), (lib.fa_exp, exp), (lib.fa_erfc, erfc)):
        assert np.array_equal(bits([cf(v) for v in x]), bits([pf(v) for v in x])), pf.__name__
    y, xx = pairs(20_000, 16)
    y = np.concatenate([y, np.repeat(SPECIAL, len(SPECIAL))]).tolist()
    xx = np.concatenate([xx, np.tile(SPECIAL, len(SPECIAL))]).tolist()
    assert np.array_equal(bits([lib.fa_atan2(a, b) for a, b in zip(y, xx)]),
                          bits([atan2(a, b) for a, b in zip(y, xx)]))


@pytest.fixture(scope="module")
def plain_trig(tmp_path_factory):
    """trig.c compiled on its own (its functions external) with the portable sqrt, into a shared object."""
    from fieldahrs.fmu.native_fmu import KERNEL_DIR, find_cc
    cc = find_cc()
    if not cc or not sys.platform.startswith("linux"):
        pytest.skip("needs a C compiler on Linux")
    so = tmp_path_factory.mktemp("trig") / "trig.so"
    subprocess.run([*cc.split(), "-O2", "-std=c99", "-fPIC", "-shared", "-DFA_NO_SQRT_INSTRUCTION", "-DFA_NO_VECTOR",
                    "-I", str(KERNEL_DIR), "-o", str(so), os.path.join(KERNEL_DIR, "trig.c")], check=True)
    lib = c_functions(ctypes.CDLL(str(so)))
    for name in ("fa_sqrt", "fa_floor", "fa_ceil"):
        f = getattr(lib, name)
        f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double]
    return lib


def test_portable_sqrt_floor_ceil_exact(plain_trig):
    """The digit-by-digit sqrt (targets without a square-root instruction) is IEEE's, and
    fa_floor / fa_ceil are math.floor / math.ceil, over normals, subnormals and the edges."""
    rng = np.random.default_rng(17)
    x = np.concatenate([np.exp2(rng.uniform(-1074, 1024, 30_000)), rng.uniform(0, 4, 5000), [
        0.0, -0.0, 5e-324, 1e-310, 2.2250738585072014e-308, 1.0, 2.0, 4.0, 1.7976931348623157e308, math.inf]])
    got = [plain_trig.fa_sqrt(v) for v in x.tolist()]
    assert np.array_equal(bits(got), bits(np.sqrt(x)))
    assert math.isnan(plain_trig.fa_sqrt(-1.0)) and math.isnan(plain_trig.fa_sqrt(math.nan))
    y = np.concatenate([rng.uniform(-10, 10, 5000), rng.integers(-100, 100, 500) + 0.5, np.round(rng.uniform(-9, 9, 500)),
                        scattered(3000, -20, 60, 18), [0.0, -0.0, 0.5, -0.5, 2.0 ** 52 - 0.5, -(2.0 ** 52) + 0.5,
                                                      2.0 ** 52, 2.0 ** 53 + 2, 1e300, -1e300]])
    for v in y.tolist():
        assert plain_trig.fa_floor(v) == math.floor(v) and plain_trig.fa_ceil(v) == math.ceil(v), v
    assert math.isnan(plain_trig.fa_floor(math.nan)) and plain_trig.fa_ceil(-math.inf) == -math.inf
    # the zero results are +0.0, as Python's float(math.floor(x)) (the reference's)
    assert math.copysign(1.0, plain_trig.fa_floor(-0.0)) == 1.0 and math.copysign(1.0, plain_trig.fa_ceil(-0.5)) == 1.0


def test_plain_c_trig_bit_identical(plain_trig):
    """trig.c alone, without GCC's vector types (-DFA_NO_VECTOR), gives the same floats too."""
    x = np.concatenate([SPECIAL, scattered(5000, -30, 1023, 19)]).tolist()
    for cf, pf in ((plain_trig.fa_atan, atan), (plain_trig.fa_asin, asin), (plain_trig.fa_exp, exp),
                   (plain_trig.fa_erfc, erfc)):
        assert np.array_equal(bits([cf(v) for v in x]), bits([pf(v) for v in x])), pf.__name__
    f = plain_trig.fa_sincos
    f.restype, f.argtypes = None, [ctypes.c_double, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
    s, c = ctypes.c_double(), ctypes.c_double()
    got = []
    for v in x:
        f(v, ctypes.byref(s), ctypes.byref(c))
        got.append((s.value, c.value))
    assert np.array_equal(bits(got), bits([sincos(v) for v in x]))


def test_module_uses_no_libm_function():
    """trig's functions call nothing of math but sqrt, floor, frexp, ldexp, copysign (all exact) and
    its constants."""
    import ast
    import inspect
    used = {n.attr for n in ast.walk(ast.parse(inspect.getsource(trig)))
            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id == "math"}
    assert used <= {"sqrt", "floor", "frexp", "ldexp", "copysign", "inf", "nan"}, used
