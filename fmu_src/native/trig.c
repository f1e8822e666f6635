/* trig.py: sine and cosine in plain arithmetic (fdlibm k_sin.c, k_cos.c, e_rem_pio2.c). */
#include <math.h>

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

/* trig.sincos_reduced: (sin x, cos x), reduction x = n pi/2 + r + e and fdlibm's polynomials;
 * valid for |x| < SINCOS_LIMIT (meaningless beyond, callers check) */
FA_FUNC void fa_sincos_reduced(double x, double *s_out, double *c_out)
{
    double r, e, z, v, sr, s, w, w2, cr, hz, c;
    int q;
    if (fabs(x) < FA_PIO4_INSIDE) {
        /* n = 0: the reduction gives exactly r = x + 0.0 (a zero as +0.0), e = 0.0 */
        r = x + 0.0;
        e = 0.0;
        q = 0;
    } else {
        double y = x * FA_INVPIO2 + 0.5;
        /* floor(), exactly, without the libm call: |y| < 1e6 (else 0) is far inside int64, the
         * truncation is exact and one less for a negative non-integer; y is never -0.0 (y = x 2/pi + 0.5) */
        double yy = fabs(y) < 1.0e6 ? y : 0.0;
        int64_t ni = (int64_t)yy;
        double fn, r1, r2, bb;
        if ((double)ni > yy)
            ni -= 1;
        fn = (double)ni;
        r1 = x - fn * FA_PIO2_1;
        w = fn * FA_PIO2_2;
        r2 = r1 - w;
        bb = r2 - r1;
        e = ((r1 - (r2 - bb)) - (w + bb)) - fn * FA_PIO2_3;
        r = r2 + e;
        e = (r2 - r) + e;
        q = (int)(ni & 3); /* n mod 4 = fn - 4 floor(fn / 4), two's complement */
    }
    z = r * r;
    v = z * r;
    sr = FA_S2 + z * (FA_S3 + z * (FA_S4 + z * (FA_S5 + z * FA_S6)));
    s = r - ((z * (0.5 * e - v * sr) - e) - v * FA_S1);
    w2 = z * z;
    cr = z * (FA_C1 + z * (FA_C2 + z * FA_C3)) + w2 * w2 * (FA_C4 + z * (FA_C5 + z * FA_C6));
    hz = 0.5 * z;
    w = 1.0 - hz;
    c = w + (((1.0 - w) - hz) + (z * cr - r * e));
    if (q == 0) {
        *s_out = s;
        *c_out = c;
    } else if (q == 1) {
        *s_out = c;
        *c_out = -s;
    } else if (q == 2) {
        *s_out = -s;
        *c_out = -c;
    } else {
        *s_out = -c;
        *c_out = s;
    }
}

/* trig.sincos: sincos_reduced for |x| < SINCOS_LIMIT, libm otherwise (NaN, inf, huge) */
FA_API void fa_sincos(double x, double *s, double *c)
{
    if (fabs(x) < FA_SINCOS_LIMIT) {
        fa_sincos_reduced(x, s, c);
        return;
    }
    *s = sin(x);
    *c = cos(x);
}
