/* trig.py: sine and cosine in plain arithmetic (fdlibm k_sin.c, k_cos.c, e_rem_pio2.c). */
#include <math.h>
#include <string.h>

#include "fieldahrs_kernel.h"

#define FA_INVPIO2 6.36619772367581382433e-01 /* 2/pi */
#define FA_PIO2_1 1.57079632673412561417e+00  /* first 33 bits of pi/2 */
#define FA_PIO2_2 6.07710050630396597660e-11  /* next 33 bits */
#define FA_PIO2_3 2.02226624871116645580e-21  /* next 33 bits */
#define FA_PIO4_INSIDE 0.78                   /* |x| below: n = floor(2x/pi + 1/2) = 0 for certain */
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

/* trig.sincos_reduced on n <= FA_LANES arguments at once (the C kernel's callers with two or three
 * angles: the prediction's, the correction's, the output quaternion's half angles): per lane
 * exactly sincos_reduced's operations, the reduction lane by lane (its branch), the polynomials
 * of all lanes in one straight loop that the compiler pairs into SIMD instructions (IEEE per
 * lane, no reassociation: the same floats as one at a time).  q[i] = -1: lane i beyond
 * FA_SINCOS_LIMIT (libm's sin and cos, trig.sincos) when libm_beyond, else sincos_reduced's
 * meaningless value as for one argument */
FA_FUNC void fa_sincos_lanes(int n, const double *x, int libm_beyond, double *s_out, double *c_out)
{
    double r[FA_LANES], e[FA_LANES], s[FA_LANES], c[FA_LANES];
    int q[FA_LANES], i;
    for (i = 0; i < n; i++) {
        double xi = x[i];
        if (fabs(xi) < FA_PIO4_INSIDE) {
            /* n = 0: the reduction gives exactly r = x + 0.0 (a zero as +0.0), e = 0.0 */
            r[i] = xi + 0.0;
            e[i] = 0.0;
            q[i] = 0;
        } else {
            double y = xi * FA_INVPIO2 + 0.5;
            /* n = floor(y) for |y| < 1e6 (else 0: beyond SINCOS_LIMIT), far inside int (exact); y is
             * never -0.0 (y = x 2/pi + 0.5).  floor is an instruction from SSE4.1 on (vroundsd; the
             * BatchFM lanes, lanes.c, vectorise it) */
            double yy = fabs(y) < 1.0e6 ? y : 0.0;
            double fn = floor(yy), r1, r2, bb, w, ee, rr;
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
            if (libm_beyond && !(fabs(xi) < FA_SINCOS_LIMIT))
                q[i] = -1;
        }
    }
#if defined(__GNUC__) && !defined(FA_NO_VECTOR)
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
        } else if (q[i] == 3) {
            s_out[i] = -ci;
            c_out[i] = si;
        } else {
            s_out[i] = sin(x[i]);
            c_out[i] = cos(x[i]);
        }
    }
}

/* trig.sincos_reduced: (sin x, cos x), reduction x = n pi/2 + r + e and fdlibm's polynomials;
 * valid for |x| < SINCOS_LIMIT (meaningless beyond, callers check) */
FA_FUNC void fa_sincos_reduced(double x, double *s_out, double *c_out)
{
    fa_sincos_lanes(1, &x, 0, s_out, c_out);
}

/* trig.sincos: sincos_reduced for |x| < SINCOS_LIMIT, libm otherwise (NaN, inf, huge) */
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
