/* trig.py: sine and cosine, atan2, asin, exp, erfc in IEEE operations (fdlibm's methods), the exact
 * fabs, floor, ceil, sqrt; no libm.  Each computes its Python twin's operations in its order. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "fieldahrs_kernel.h"

/* ------------------------------------------------------------------ the exact operations */
#if defined(FA_NO_SQRT_INSTRUCTION)
#elif defined(__GNUC__) && defined(__NO_MATH_ERRNO__)
#define FA__SQRT_BUILTIN 1
#elif defined(__SSE2__) || defined(_M_X64) || defined(_M_AMD64) || (defined(_M_IX86_FP) && _M_IX86_FP >= 2)
#include <emmintrin.h>
#define FA__SQRT_SSE2 1
#elif defined(__aarch64__) || defined(_M_ARM64)
#include <arm_neon.h>
#define FA__SQRT_NEON 1
#endif

/* 2^k for -1022 <= k <= 1023 (its bits) */
static double fa__pow2(int k)
{
    uint64_t b = (uint64_t)(k + 1023) << 52;
    double d;
    memcpy(&d, &b, sizeof d);
    return d;
}

/* whether x's sign bit is set (-0.0 too) */
static int fa__negative(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return (int)(b >> 63);
}

/* trig._high: x with the low 32 bits of its representation cleared (fdlibm's SET_LOW_WORD(x, 0)) */
static double fa__high(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    b &= 0xFFFFFFFF00000000u;
    memcpy(&x, &b, sizeof b);
    return x;
}

/* |x| (gcc, clang: an instruction at every -O; MSVC's fabs is an intrinsic) */
FA_FUNC double fa_fabs(double x)
{
#if defined(__GNUC__)
    return __builtin_fabs(x);
#else
    return fabs(x);
#endif
}

/* float(math.floor(x)) (a zero +0.0): (x + c) - c, c = +-2^52, rounds |x| < 2^52 to an integer, less
 * one where that rounded up; selects only (BatchFM's lanes vectorise it) */
FA_FUNC double fa_floor(double x)
{
    double c = x < 0.0 ? -4503599627370496.0 : 4503599627370496.0;
    double r = (x + c) - c;
    r = r > x ? r - 1.0 : r;
    return fa_fabs(x) < 4503599627370496.0 ? r : x;
}

/* math.ceil(x) as a float, as fa_floor */
FA_FUNC double fa_ceil(double x)
{
    double c = x < 0.0 ? -4503599627370496.0 : 4503599627370496.0;
    double r = (x + c) - c;
    r = r < x ? r + 1.0 : r;
    return fa_fabs(x) < 4503599627370496.0 ? r : x;
}

#if !defined(FA__SQRT_BUILTIN) && !defined(FA__SQRT_SSE2) && !defined(FA__SQRT_NEON)
/* sqrt(x) correctly rounded, digit by digit (targets with none of the above) */
static double fa__sqrt_digits(double x)
{
    uint64_t b, m, q = 0, r = 0, t;
    int e, i;
    if (x != x || x == 0.0 || x == (double)INFINITY)
        return x;
    if (x < 0.0)
        return NAN;
    memcpy(&b, &x, sizeof b);
    e = (int)(b >> 52);
    m = b & 0xFFFFFFFFFFFFFu;
    if (e == 0) { /* subnormal: normalised */
        e = 1;
        while (!(m & 0x10000000000000u)) {
            m <<= 1;
            e--;
        }
    } else {
        m |= 0x10000000000000u;
    }
    e -= 1075; /* x = m 2^e, 2^52 <= m < 2^53 */
    if (e & 1) {
        m <<= 1;
        e--;
    }
    /* q = floor(sqrt(m 2^52)), r the remainder */
    for (i = 52; i >= 0; i--) {
        uint64_t pair = 2 * i >= 52 ? (m >> (2 * i - 52)) & 3u : 0u;
        r = (r << 2) | pair;
        t = (q << 2) | 1u;
        if (r >= t) {
            r -= t;
            q = (q << 1) | 1u;
        } else {
            q <<= 1;
        }
    }
    if (r > q) /* above q + 1/2: (q + 1/2)^2 = q^2 + q + 1/4, no tie */
        q++;
    return (double)q * fa__pow2((e - 52) / 2);
}
#endif

/* math.sqrt without libm's symbol (gcc calls it for errno unless -fno-math-errno) */
FA_FUNC double fa_sqrt(double x)
{
#if defined(FA__SQRT_BUILTIN)
    return __builtin_sqrt(x);
#elif defined(FA__SQRT_SSE2)
    return _mm_cvtsd_f64(_mm_sqrt_sd(_mm_setzero_pd(), _mm_set_sd(x)));
#elif defined(FA__SQRT_NEON)
    return vget_lane_f64(vsqrt_f64(vdup_n_f64(x)), 0);
#else
    return fa__sqrt_digits(x);
#endif
}

/* ------------------------------------------------------------------ sine and cosine */

#define FA_INVPIO2 6.36619772367581382433e-01 /* 2/pi */
#define FA_PIO2_1 1.57079632673412561417e+00  /* first 33 bits of pi/2 */
#define FA_PIO2_2 6.07710050630396597660e-11  /* next 33 bits */
#define FA_PIO2_3 2.02226624871116645580e-21  /* next 33 bits */
#define FA_PIO4_INSIDE 0.78                   /* |x| below: n = floor(2x/pi + 1/2) = 0 for certain */
#define FA__PIO2_HI 1.5707963267948966       /* pi/2 rounded */
#define FA__PIO2_LO 6.123233995736766e-17    /* pi/2 - FA__PIO2_HI */
#define FA__SPLIT 134217729.0                 /* 2^27 + 1 (Veltkamp's split) */
#define FA__DIGITS 11                         /* digits of 2x/pi below its first */
#define FA_S1 -1.66666666666666324348e-01
#define FA_S2 8.33333333332248946124e-03
#define FA_S3 -1.98412698298579493134e-04
#define FA_S4 2.75573137070700676789e-06
#define FA_S5 -2.50507602534068634195e-08
#define FA_S6 1.58969099521155010221e-10
#define FA_C1 4.16666666666666019037e-02
#define FA_C2 -1.38888888888741095749e-03
#define FA_C3 2.48015872894767294178e-05
#define FA_C4 -2.75573143513906633035e-07
#define FA_C5 2.08757232129817482790e-09
#define FA_C6 -1.13596475577881948265e-11

/* k_sin.c and k_cos.c on r + e (type T: double, or a GCC vector of lanes, element by element) */
#define FA_SINCOS_POLY(T, r, e, s_out, c_out)                                                              \
    do {                                                                                                   \
        T z_ = (r) * (r);                                                                                  \
        T v_ = z_ * (r);                                                                                   \
        T sr_ = FA_S2 + z_ * (FA_S3 + z_ * (FA_S4 + z_ * (FA_S5 + z_ * FA_S6)));                           \
        T w2_ = z_ * z_;                                                                                   \
        T cr_ = z_ * (FA_C1 + z_ * (FA_C2 + z_ * FA_C3)) + w2_ * w2_ * (FA_C4 + z_ * (FA_C5 + z_ * FA_C6)); \
        T hz_ = 0.5 * z_;                                                                                  \
        T w_ = 1.0 - hz_;                                                                                  \
        (s_out) = (r) - ((z_ * (0.5 * (e) - v_ * sr_) - (e)) - v_ * FA_S1);                                \
        (c_out) = w_ + (((1.0 - w_) - hz_) + (z_ * cr_ - (r) * (e)));                                      \
    } while (0)

/* trig.TWO_OVER_PI: 2/pi = sum of fa__two_over_pi[j] 2^(-24 (j + 1)) */
static const double fa__two_over_pi[56] = {
    10680707, 7228996, 1387004, 2578385, 16069853, 12639074, 9804092, 4427841, 16666979, 11263675, 12935607, 2387514,
    4345298, 14681673, 3074569, 13734428, 16653803, 1880361, 10960616, 8533493, 3062596, 8710556, 7349940, 6258241,
    3772886, 3769171, 3798172, 8675211, 12450088, 3874808, 9961438, 366607, 15675153, 9132554, 7151469, 3571407,
    2607881, 12013382, 4155038, 6285869, 7677882, 13102053, 15825725, 473591, 9065106, 15363067, 6271263, 9264392,
    5636912, 4652155, 7056368, 13614112, 10155062, 1944035, 9527646, 15080200};

/* trig._reduce_large: ax = (4k + q) pi/2 + r + e, |r| <= pi/4, finite ax >= 2^13; returns q */
static FA_CALLED double fa__reduce_large(double ax, double *r_out, double *e_out)
{
    double d[FA__DIGITS + 1], p[FA__DIGITS + 1], v, x0, x1, x2, a, c, ps, big, a0, n, h, lo, hi, ph, t, ah, al, bh,
        bl, pe, tail, r, e;
    uint64_t b;
    int ex, e0, top, s, k, i, f, neg;
    memcpy(&b, &ax, sizeof b);
    ex = (int)(b >> 52) - 1023; /* 2^ex <= ax < 2^(ex + 1) */
    /* ax = x0 2^e0 + x1 2^(e0 - 24) + x2 2^(e0 - 48), digits < 2^24; e0 = 24 j + s, -22 <= s <= 0 */
    e0 = ex - 23 > 2 ? ex - 23 : 2;
    if (e0 % 24 == 1)
        e0 += 1;
    top = (e0 + 23) / 24 - 1; /* the first digit of 2/pi used */
    s = e0 - 24 * (top + 1);
    v = ax * fa__pow2(-e0);
    x0 = fa_floor(v);
    v = (v - x0) * 16777216.0;
    x1 = fa_floor(v);
    x2 = (v - x1) * 16777216.0;
    /* digit i of 2 ax / pi, weight 2^(s - 24 i) (exact) */
    for (i = 0; i <= FA__DIGITS; i++) {
        k = top + i;
        a = x0 * fa__two_over_pi[k];
        if (k >= 1)
            a = a + x1 * fa__two_over_pi[k - 1];
        if (k >= 2)
            a = a + x2 * fa__two_over_pi[k - 2];
        d[i] = a;
    }
    for (i = FA__DIGITS; i > 0; i--) { /* carries: every digit below 2^24 */
        c = fa_floor(d[i] * 5.9604644775390625e-08);
        d[i] = d[i] - c * 16777216.0;
        d[i - 1] = d[i - 1] + c;
    }
    /* n mod 4 and the fraction's first digit a0 2^s */
    ps = fa__pow2(s);
    big = fa_floor(d[0] * ps);
    a0 = d[0] - big * fa__pow2(-s);
    n = big - 4.0 * fa_floor(big * 0.25);
    neg = a0 * ps + d[1] * fa__pow2(s - 24) >= 0.5; /* exact: the fraction >= 1/2 */
    if (neg) {
        /* round up: -(1 - f), digits complemented */
        n = n + 1.0;
        a0 = fa__pow2(-s) - 1.0 - a0;
        for (i = 1; i <= FA__DIGITS; i++)
            d[i] = 16777215.0 - d[i];
        d[FA__DIGITS] = d[FA__DIGITS] + 1.0;
    }
    /* the fraction's pieces, exact, from the first nonzero */
    p[0] = a0 * ps;
    for (i = 1; i <= FA__DIGITS; i++)
        p[i] = d[i] * fa__pow2(s - 24 * i);
    f = 0;
    while (f < FA__DIGITS - 5 && p[f] == 0.0)
        f++;
    h = p[f] + p[f + 1]; /* exact, as the next two sums */
    lo = p[f + 2] + p[f + 3];
    hi = h + lo;
    lo = ((h - hi) + lo) + (p[f + 4] + p[f + 5]);
    /* (hi + lo) pi/2, hi * FA__PIO2_HI exactly (Dekker) */
    ph = hi * FA__PIO2_HI;
    t = FA__SPLIT * hi;
    ah = t - (t - hi);
    al = hi - ah;
    t = FA__SPLIT * FA__PIO2_HI;
    bh = t - (t - FA__PIO2_HI);
    bl = FA__PIO2_HI - bh;
    pe = ((ah * bh - ph) + ah * bl + al * bh) + al * bl;
    tail = pe + (hi * FA__PIO2_LO + lo * FA__PIO2_HI);
    r = ph + tail;
    e = (ph - r) + tail;
    if (neg) {
        *r_out = -r;
        *e_out = -e;
        return n - 4.0 * fa_floor(n * 0.25);
    }
    *r_out = r;
    *e_out = e;
    return n;
}

/* trig.sincos's reduction beyond SINCOS_LIMIT, returns q (NaN, inf: r NaN) */
static FA_CALLED int fa__reduce_beyond(double x, double *r, double *e)
{
    double q;
    if (!(fa_fabs(x) < (double)INFINITY)) {
        *r = x - x;
        *e = 0.0;
        return 0;
    }
    q = fa__reduce_large(fa_fabs(x), r, e);
    if (x < 0.0) {
        *r = -*r;
        *e = -*e;
        q = q != 0.0 ? 4.0 - q : 0.0;
    }
    return (int)q;
}

/* trig.sincos_reduced on n <= FA_LANES arguments at once (the C kernel's callers with two or three
 * angles: the prediction's, the correction's, the output quaternion's half angles): per lane
 * exactly sincos_reduced's operations, the reduction lane by lane (its branch), the polynomials
 * of all lanes in one straight loop that the compiler pairs into SIMD instructions (IEEE per
 * lane, no reassociation: the same floats as one at a time).  Beyond FA_SINCOS_LIMIT the exact
 * reduction when full (trig.sincos), else sincos_reduced's meaningless value */
FA_OUTLINE_FUNC void fa_sincos_lanes(int n, const double *x, int full, double *s_out, double *c_out)
{
    double r[FA_LANES], e[FA_LANES], s[FA_LANES], c[FA_LANES];
    int q[FA_LANES], i;
    for (i = 0; i < n; i++) {
        double xi = x[i];
        if (fa_fabs(xi) < FA_PIO4_INSIDE) {
            /* n = 0: the reduction gives exactly r = x + 0.0 (a zero as +0.0), e = 0.0 */
            r[i] = xi + 0.0;
            e[i] = 0.0;
            q[i] = 0;
        } else {
            double y = xi * FA_INVPIO2 + 0.5;
            /* n = floor(y) for |y| < 1e6 (else 0: beyond SINCOS_LIMIT), far inside int (exact); y is
             * never -0.0 (y = x 2/pi + 0.5).  fa_floor is selects only (the BatchFM lanes, lanes.c,
             * vectorise it) */
            double yy = fa_fabs(y) < 1.0e6 ? y : 0.0;
            double fn = fa_floor(yy), r1, r2, bb, w, ee, rr;
            int ni = (int)fn;
            r1 = xi - fn * FA_PIO2_1;
            w = fn * FA_PIO2_2;
            r2 = r1 - w;
            bb = r2 - r1;
            ee = ((r1 - (r2 - bb)) - (w + bb)) - fn * FA_PIO2_3;
            rr = r2 + ee;
            r[i] = rr;
            e[i] = (r2 - rr) + ee;
            q[i] = ni & 3; /* n mod 4 = fn - 4 floor(fn / 4), two's complement */
            if (full && !(fa_fabs(xi) < FA_SINCOS_LIMIT)) {
                double rb, eb; /* (r and e not address-taken: kept in registers) */
                q[i] = fa__reduce_beyond(xi, &rb, &eb);
                r[i] = rb;
                e[i] = eb;
            }
        }
    }
#if defined(__GNUC__) && !defined(FA_NO_VECTOR) && !defined(FA_COMPACT)
    if (n == 1) {
        FA_SINCOS_POLY(double, r[0], e[0], s[0], c[0]);
    } else if (n == 2) {
        fa_v2 rv, ev, sv, cv;
        /* the vectors built from the lanes' registers, not loaded from r and e: a vector load of
         * scalars just stored waits until the stores retire (no store-to-load forwarding for a load
         * spanning two stores), which cost FM + bias's run() about 7 % of its time */
        rv = (fa_v2){r[0], r[1]};
        ev = (fa_v2){e[0], e[1]};
        FA_SINCOS_POLY(fa_v2, rv, ev, sv, cv);
        memcpy(s, &sv, sizeof sv);
        memcpy(c, &cv, sizeof cv);
    } else {
        fa_v4 rv, ev, sv, cv;
        for (i = n; i < FA_LANES; i++)
            r[i] = e[i] = 0.0;
        rv = (fa_v4){r[0], r[1], r[2], r[3]};
        ev = (fa_v4){e[0], e[1], e[2], e[3]};
        FA_SINCOS_POLY(fa_v4, rv, ev, sv, cv);
        memcpy(s, &sv, sizeof sv);
        memcpy(c, &cv, sizeof cv);
    }
#else
    for (i = 0; i < n; i++)
        FA_SINCOS_POLY(double, r[i], e[i], s[i], c[i]);
#endif
    for (i = 0; i < n; i++) {
        double si = s[i], ci = c[i];
        if (q[i] == 0) {
            s_out[i] = si;
            c_out[i] = ci;
        } else if (q[i] == 1) {
            s_out[i] = ci;
            c_out[i] = -si;
        } else if (q[i] == 2) {
            s_out[i] = -si;
            c_out[i] = -ci;
        } else {
            s_out[i] = -ci;
            c_out[i] = si;
        }
    }
}

/* trig.sincos_reduced: (sin x, cos x), reduction x = n pi/2 + r + e and fdlibm's polynomials;
 * valid for |x| < SINCOS_LIMIT (meaningless beyond, callers check) */
FA_FUNC void fa_sincos_reduced(double x, double *s_out, double *c_out)
{
    fa_sincos_lanes(1, &x, 0, s_out, c_out);
}

/* trig.sincos: sincos_reduced for |x| < SINCOS_LIMIT, the exact reduction beyond, NaN for NaN and inf */
FA_API void fa_sincos(double x, double *s, double *c)
{
    fa_sincos_lanes(1, &x, 1, s, c);
}

/* trig.sincos of two angles (fa_sincos_lanes) */
FA_FUNC void fa_sincos2(double x0, double x1, double *s0, double *c0, double *s1, double *c1)
{
    double x[2], s[2], c[2];
    x[0] = x0;
    x[1] = x1;
    fa_sincos_lanes(2, x, 1, s, c);
    *s0 = s[0];
    *c0 = c[0];
    *s1 = s[1];
    *c1 = c[1];
}

/* trig.sincos of three angles (fa_sincos_lanes) */
FA_FUNC void fa_sincos3(double x0, double x1, double x2, double *s0, double *c0, double *s1, double *c1, double *s2,
                        double *c2)
{
    double x[4], s[4], c[4];
    x[0] = x0;
    x[1] = x1;
    x[2] = x2;
    fa_sincos_lanes(3, x, 1, s, c);
    *s0 = s[0];
    *c0 = c[0];
    *s1 = s[1];
    *c1 = c[1];
    *s2 = s[2];
    *c2 = c[2];
}

/* ------------------------------------------------------------------ atan, atan2 */
static const double fa__atanhi[4] = {0.4636476090008061, 0.7853981633974483, 0.982793723247329, 1.5707963267948966};
static const double fa__atanlo[4] = {2.2698777452961687e-17, 3.061616997868383e-17, 1.3903311031230998e-17,
                                     6.123233995736766e-17};
#define FA__AT0 0.3333333333333293
#define FA__AT1 -0.19999999999876483
#define FA__AT2 0.14285714272503466
#define FA__AT3 -0.11111110405462356
#define FA__AT4 0.09090887133436507
#define FA__AT5 -0.0769187620504483
#define FA__AT6 0.06661073137387531
#define FA__AT7 -0.058335701337905735
#define FA__AT8 0.049768779946159324
#define FA__AT9 -0.036531572744216916
#define FA__AT10 0.016285820115365782
#define FA__PI 3.141592653589793
#define FA__PI_LO 1.2246467991473532e-16
#define FA__PIO4 0.7853981633974483

/* trig.atan (s_atan.c) */
FA_API double fa_atan(double x)
{
    double ax = fa_fabs(x), t, z, w, s1, s2;
    int i;
    if (!(ax < 7.378697629483821e+19)) { /* |x| >= 2^66, NaN */
        if (x != x)
            return x + x;
        return x > 0.0 ? fa__atanhi[3] + fa__atanlo[3] : -fa__atanhi[3] - fa__atanlo[3];
    }
    if (ax < 0.4375) {
        if (ax < 7.450580596923828e-09) /* 2^-27: atan x = x (the zero's sign kept) */
            return x;
        i = -1;
        t = x;
    } else if (ax < 1.1875) {
        if (ax < 0.6875) {
            i = 0;
            t = (2.0 * ax - 1.0) / (2.0 + ax);
        } else {
            i = 1;
            t = (ax - 1.0) / (ax + 1.0);
        }
    } else if (ax < 2.4375) {
        i = 2;
        t = (ax - 1.5) / (1.0 + 1.5 * ax);
    } else {
        i = 3;
        t = -1.0 / ax;
    }
    z = t * t;
    w = z * z;
    s1 = z * (FA__AT0 + w * (FA__AT2 + w * (FA__AT4 + w * (FA__AT6 + w * (FA__AT8 + w * FA__AT10)))));
    s2 = w * (FA__AT1 + w * (FA__AT3 + w * (FA__AT5 + w * (FA__AT7 + w * FA__AT9))));
    if (i < 0)
        return t - t * (s1 + s2);
    z = fa__atanhi[i] - ((t * (s1 + s2) - fa__atanlo[i]) - t);
    return x < 0.0 ? -z : z;
}

/* trig.atan2 (e_atan2.c) */
FA_API double fa_atan2(double y, double x)
{
    double ax, ay, z;
    int nx, ny;
    if (x != x || y != y)
        return x + y;
    if (x == 1.0)
        return fa_atan(y);
    ny = fa__negative(y);
    nx = fa__negative(x);
    if (y == 0.0) {
        if (!nx)
            return y;
        return ny ? -FA__PI : FA__PI;
    }
    if (x == 0.0)
        return ny ? -fa__atanhi[3] : fa__atanhi[3];
    ax = fa_fabs(x);
    ay = fa_fabs(y);
    if (ax == (double)INFINITY) {
        if (ay == (double)INFINITY)
            z = nx ? 3.0 * FA__PIO4 : FA__PIO4;
        else
            z = nx ? FA__PI : 0.0;
        return ny ? -z : z;
    }
    if (ay == (double)INFINITY)
        return ny ? -fa__atanhi[3] : fa__atanhi[3];
    if (ay > ax * 1.152921504606847e+18) { /* |y/x| > 2^60: pi/2 (rounded) on either side */
        z = fa__atanhi[3] + 0.5 * FA__PI_LO;
        nx = 0;
    } else if (nx && ax > ay * 1.152921504606847e+18) { /* x < 0, |y/x| < 2^-60 */
        z = 0.0;
    } else {
        z = fa_atan(ay / ax);
    }
    if (!nx)
        return ny ? -z : z;
    if (ny)
        return (z - FA__PI_LO) - FA__PI;
    return FA__PI - (z - FA__PI_LO);
}

/* ------------------------------------------------------------------ asin */
#define FA__PS0 0.16666666666666666
#define FA__PS1 -0.3255658186224009
#define FA__PS2 0.20121253213486293
#define FA__PS3 -0.04005553450067941
#define FA__PS4 0.0007915349942898145
#define FA__PS5 3.479331075960212e-05
#define FA__QS1 -2.403394911734414
#define FA__QS2 2.0209457602335057
#define FA__QS3 -0.6882839716054533
#define FA__QS4 0.07703815055590194

/* trig.asin (e_asin.c) */
FA_API double fa_asin(double x)
{
    double ax = fa_fabs(x), t, w, p, q, s, c, r;
    if (!(ax < 1.0)) {
        if (ax == 1.0)
            return x * FA__PIO2_HI + x * FA__PIO2_LO;
        if (x != x)
            return x + x;
        return NAN;
    }
    if (ax < 0.5) {
        if (ax < 1.4901161193847656e-08) /* 2^-26: asin x = x (the zero's sign kept) */
            return x;
        t = x * x;
        p = t * (FA__PS0 + t * (FA__PS1 + t * (FA__PS2 + t * (FA__PS3 + t * (FA__PS4 + t * FA__PS5)))));
        q = 1.0 + t * (FA__QS1 + t * (FA__QS2 + t * (FA__QS3 + t * FA__QS4)));
        return x + x * (p / q);
    }
    w = 1.0 - ax;
    t = w * 0.5;
    p = t * (FA__PS0 + t * (FA__PS1 + t * (FA__PS2 + t * (FA__PS3 + t * (FA__PS4 + t * FA__PS5)))));
    q = 1.0 + t * (FA__QS1 + t * (FA__QS2 + t * (FA__QS3 + t * FA__QS4)));
    s = fa_sqrt(t);
    if (ax >= 0.9749999046325684) { /* the double of high word 0x3FEF3333 (|x| > 0.975) */
        w = p / q;
        t = FA__PIO2_HI - (2.0 * (s + s * w) - FA__PIO2_LO);
    } else {
        w = fa__high(s);
        c = (t - w * w) / (s + w);
        r = p / q;
        p = 2.0 * s * r - (FA__PIO2_LO - 2.0 * c);
        q = FA__PIO4 - 2.0 * w;
        t = FA__PIO4 - (p - q);
    }
    return x > 0.0 ? t : -t;
}

/* ------------------------------------------------------------------ exp, erfc */
#define FA__O_THRESHOLD 709.782712893384
#define FA__U_THRESHOLD -745.1332191019411
#define FA__LN2HI 0.6931471803691238
#define FA__LN2LO 1.9082149292705877e-10
#define FA__INVLN2 1.4426950408889634
#define FA__P1 0.16666666666666602
#define FA__P2 -0.0027777777777015593
#define FA__P3 6.613756321437934e-05
#define FA__P4 -1.6533902205465252e-06
#define FA__P5 4.1381367970572385e-08

/* trig.exp (e_exp.c) */
FA_API double fa_exp(double x)
{
    double ax = fa_fabs(x), hi, lo, r, t, c, y;
    int k;
    if (!(ax < 709.7822265625)) { /* the double of high word 0x40862E42, NaN */
        if (x != x)
            return x + x;
        if (x > FA__O_THRESHOLD)
            return (double)INFINITY;
        if (x < FA__U_THRESHOLD)
            return 0.0;
    }
    if (ax >= 0.3465735912322998) {    /* high word above 0x3fd62e42 (|x| > ln2/2) */
        if (ax < 1.0397205352783203) { /* high word below 0x3FF0A2B2 (|x| < 1.5 ln2) */
            if (x > 0.0) {
                hi = x - FA__LN2HI;
                lo = FA__LN2LO;
                k = 1;
            } else {
                hi = x + FA__LN2HI;
                lo = -FA__LN2LO;
                k = -1;
            }
        } else {
            k = (int)(FA__INVLN2 * x + (x > 0.0 ? 0.5 : -0.5));
            t = (double)k;
            hi = x - t * FA__LN2HI;
            lo = t * FA__LN2LO;
        }
        r = hi - lo;
    } else if (ax < 3.725290298461914e-09) { /* 2^-28 */
        return 1.0 + x;
    } else {
        r = x;
        hi = 0.0;
        lo = 0.0;
        k = 0;
    }
    t = r * r;
    c = r - t * (FA__P1 + t * (FA__P2 + t * (FA__P3 + t * (FA__P4 + t * FA__P5))));
    if (k == 0)
        return 1.0 - ((r * c) / (c - 2.0) - r);
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    if (k >= -1021) {
        if (k == 1024)
            return y * 2.0 * 8.98846567431158e+307;
        return y * fa__pow2(k);
    }
    return y * fa__pow2(k + 1000) * 9.332636185032189e-302;
}

static const double fa__erfc_pp[5] = {0.12837916709551256, -0.3250421072470015, -0.02848174957559851,
                                      -0.005770270296489442, -2.3763016656650163e-05};
static const double fa__erfc_qq[5] = {0.39791722395915535, 0.0650222499887673, 0.005081306281875766,
                                      0.00013249473800432164, -3.960228278775368e-06};
static const double fa__erfc_pa[7] = {-0.0023621185607526594, 0.41485611868374833, -0.3722078760357013,
                                      0.31834661990116175, -0.11089469428239668, 0.035478304325618236,
                                      -0.002166375594868791};
static const double fa__erfc_qa[6] = {0.10642088040084423, 0.540397917702171, 0.07182865441419627,
                                      0.12617121980876164, 0.01363708391202905, 0.011984499846799107};
static const double fa__erfc_ra[8] = {-0.009864944034847148, -0.6938585727071818, -10.558626225323291,
                                      -62.375332450326006, -162.39666946257347, -184.60509290671104,
                                      -81.2874355063066, -9.814329344169145};
static const double fa__erfc_sa[8] = {19.651271667439257, 137.65775414351904, 434.56587747522923, 645.3872717332679,
                                      429.00814002756783, 108.63500554177944, 6.570249770319282, -0.0604244152148581};
static const double fa__erfc_rb[7] = {-0.0098649429247001, -0.799283237680523, -17.757954917754752,
                                      -160.63638485582192, -637.5664433683896, -1025.0951316110772,
                                      -483.5191916086514};
static const double fa__erfc_sb[7] = {30.33806074348246, 325.7925129965739, 1536.729586084437, 3199.8582195085955,
                                      2553.0504064331644, 474.52854120695537, -22.44095244658582};
#define FA__ERX 0.8450629115104675

/* trig.erfc (s_erf.c) */
FA_API double fa_erfc(double x)
{
    const double *pp = fa__erfc_pp, *qq = fa__erfc_qq, *pa = fa__erfc_pa, *qa = fa__erfc_qa;
    const double *ra = fa__erfc_ra, *sa = fa__erfc_sa, *rb = fa__erfc_rb, *sb = fa__erfc_sb;
    double ax = fa_fabs(x), z, r, s, y, P, Q, R, S;
    if (!(ax < (double)INFINITY)) {
        if (x != x)
            return x + x;
        return x > 0.0 ? 0.0 : 2.0;
    }
    if (ax < 0.84375) {
        if (ax < 1.3877787807814457e-17) /* 2^-56 */
            return 1.0 - x;
        z = x * x;
        r = pp[0] + z * (pp[1] + z * (pp[2] + z * (pp[3] + z * pp[4])));
        s = 1.0 + z * (qq[0] + z * (qq[1] + z * (qq[2] + z * (qq[3] + z * qq[4]))));
        y = r / s;
        if (x < 0.25)
            return 1.0 - (x + x * y);
        r = x * y;
        r = r + (x - 0.5);
        return 0.5 - r;
    }
    if (ax < 1.25) {
        s = ax - 1.0;
        P = pa[0] + s * (pa[1] + s * (pa[2] + s * (pa[3] + s * (pa[4] + s * (pa[5] + s * pa[6])))));
        Q = 1.0 + s * (qa[0] + s * (qa[1] + s * (qa[2] + s * (qa[3] + s * (qa[4] + s * qa[5])))));
        if (x > 0.0)
            return (1.0 - FA__ERX) - P / Q;
        return 1.0 + (FA__ERX + P / Q);
    }
    if (ax < 28.0) {
        s = 1.0 / (ax * ax);
        if (ax < 2.8571414947509766) { /* the double of high word 0x4006DB6D (1/0.35) */
            R = ra[0] + s * (ra[1] + s * (ra[2] + s * (ra[3] + s * (ra[4] + s * (ra[5] + s * (ra[6] + s * ra[7]))))));
            S = 1.0 + s * (sa[0] + s * (sa[1] + s * (sa[2] + s * (sa[3] + s * (sa[4] + s * (sa[5] + s * (sa[6] +
                                                                                                   s * sa[7])))))));
        } else {
            if (x < 0.0 && ax >= 6.0)
                return 2.0;
            R = rb[0] + s * (rb[1] + s * (rb[2] + s * (rb[3] + s * (rb[4] + s * (rb[5] + s * rb[6])))));
            S = 1.0 + s * (sb[0] + s * (sb[1] + s * (sb[2] + s * (sb[3] + s * (sb[4] + s * (sb[5] + s * sb[6]))))));
        }
        z = fa__high(ax);
        r = fa_exp(-z * z - 0.5625) * fa_exp((z - ax) * (z + ax) + R / S);
        if (x > 0.0)
            return r / ax;
        return 2.0 - r / ax;
    }
    return x > 0.0 ? 0.0 : 2.0;
}
