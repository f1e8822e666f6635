/* magcal.c - the online ellipsoid fit of the raw magnetometer (magcal.py): a hard-iron estimate
 * from the field's norm, which FMQ's step runs on each raw field; part of the one-unit kernel
 * (fieldahrs_kernel.c).  The state and parameter vectors' layouts (FA_E_*) are in
 * fieldahrs_kernel.h.  Every operation as magcal.py writes it, in its order, so the floats are the
 * interpreted reference's bit for bit (tests/test_native_fmq.py). */
#include <math.h>

#include "fieldahrs_kernel.h"

/* ------------------------------------------------------------------ magcal.py */

/* magcal.quadric_row: h(u) */
FA_FUNC void fa_quadric_row(double ux, double uy, double uz, double h[9])
{
    h[0] = ux * ux;
    h[1] = uy * uy;
    h[2] = uz * uz;
    h[3] = 2.0 * ux * uy;
    h[4] = 2.0 * ux * uz;
    h[5] = 2.0 * uy * uz;
    h[6] = 2.0 * ux;
    h[7] = 2.0 * uy;
    h[8] = 2.0 * uz;
}

/* magcal._rls_row: one RLS step on the ellipsoid state in place */
FA_FUNC void fa__rls_row(double *s, const double h[9], double y)
{
    double u[9], k[9], hu = 0.0, hx = 0.0, den, e;
    int i, j;
    for (i = 0; i < 9; i++) {
        double acc = 0.0;
        for (j = 0; j < 9; j++)
            acc += s[FA_E_P + 9 * i + j] * h[j];
        u[i] = acc;
    }
    for (i = 0; i < 9; i++) {
        hu += h[i] * u[i];
        hx += h[i] * s[FA_E_X + i];
    }
    den = 1.0 + hu;
    e = y - hx;
    for (i = 0; i < 9; i++) {
        k[i] = u[i] / den;
        s[FA_E_X + i] = s[FA_E_X + i] + k[i] * e;
    }
    for (i = 0; i < 9; i++) {
        s[FA_E_P + 10 * i] = s[FA_E_P + 10 * i] - k[i] * u[i];
        for (j = i + 1; j < 9; j++) {
            double v = 0.5 * ((s[FA_E_P + 9 * i + j] - k[i] * u[j]) + (s[FA_E_P + 9 * j + i] - k[j] * u[i]));
            s[FA_E_P + 9 * i + j] = v;
            s[FA_E_P + 9 * j + i] = v;
        }
    }
}

/* magcal._near_sphere: Q positive definite with lambda_max < lambda_min ratio2 (Gershgorin's discs
 * where they decide it, the Jacobi eigenvalues otherwise) */
FA_FUNC int fa__near_sphere(double q00, double q01, double q02, double q11, double q12, double q22, double ratio2)
{
    double a01 = fa_fabs(q01), a02 = fa_fabs(q02), a12 = fa_fabs(q12), w[3];
    double l0 = q00 - (a01 + a02), l1 = q11 - (a01 + a12), l2 = q22 - (a02 + a12);
    double h0 = q00 + (a01 + a02), h1 = q11 + (a01 + a12), h2 = q22 + (a02 + a12);
    double lo = l0 < l1 ? l0 : l1, hi = h0 > h1 ? h0 : h1;
    lo = lo < l2 ? lo : l2;
    hi = hi > h2 ? hi : h2;
    if (lo > 0.0 && hi < lo * ratio2)
        return 1;
    fa_sym3_eigvals(q00, q01, q02, q11, q12, q22, w);
    return w[0] > 0.0 && w[2] < w[0] * ratio2;
}

/* magcal._centre: the centre of the quadric if it is a near-sphere ellipsoid; returns ok */
FA_FUNC int fa__centre(const double x[9], double ratio2, double c[3])
{
    double Q[9], y[3], cc[3];
    if (!fa__near_sphere(x[0], x[3], x[4], x[1], x[5], x[2], ratio2)) {
        c[0] = c[1] = c[2] = 0.0;
        return 0;
    }
    Q[0] = x[0]; Q[1] = x[3]; Q[2] = x[4];
    Q[3] = x[3]; Q[4] = x[1]; Q[5] = x[5];
    Q[6] = x[4]; Q[7] = x[5]; Q[8] = x[2];
    y[0] = x[6];
    y[1] = x[7];
    y[2] = x[8];
    if (!fa_ldlt_solve(Q, 3, y, cc)) {
        c[0] = c[1] = c[2] = 0.0;
        return 0;
    }
    c[0] = -cc[0];
    c[1] = -cc[1];
    c[2] = -cc[2];
    return 1;
}

/* magcal.ellipsoid_reset */
FA_API void fa_ellipsoid_reset(double *s, const double *p)
{
    int i;
    for (i = 0; i < ELLIPSOID_STATE_SIZE; i++)
        s[i] = 0.0;
    for (i = 0; i < 9; i++) {
        s[FA_E_X + i] = i < 3 ? 1.0 : 0.0;
        s[FA_E_P + 10 * i] = p[FA_E_PRIOR2];
    }
}

/* magcal.ellipsoid_settle: the drift test on the fit's centre c (µT) */
static void fa__ellipsoid_settle(double *s, const double *p, const double c[3])
{
    double dx, dy, dz, sc;
    if (s[FA_E_SETTLED] != 0.0)
        return;
    if (s[FA_E_TCK] == 0.0) {
        s[FA_E_CK] = c[0];
        s[FA_E_CK + 1] = c[1];
        s[FA_E_CK + 2] = c[2];
        s[FA_E_TCK] = s[FA_E_TIME];
        if (p[FA_E_DRIFT2] == INFINITY) /* no drift test: the first centre is accepted */
            s[FA_E_SETTLED] = 1.0;
        return;
    }
    if (s[FA_E_TIME] - s[FA_E_TCK] < p[FA_E_WARM])
        return;
    dx = c[0] - s[FA_E_CK];
    dy = c[1] - s[FA_E_CK + 1];
    dz = c[2] - s[FA_E_CK + 2];
    sc = s[FA_E_SCALE];
    if (dx * dx + dy * dy + dz * dz <= p[FA_E_DRIFT2] * (sc * sc))
        s[FA_E_SETTLED] = 1.0;
    s[FA_E_CK] = c[0];
    s[FA_E_CK + 1] = c[1];
    s[FA_E_CK + 2] = c[2];
    s[FA_E_TCK] = s[FA_E_TIME];
}

/* magcal.ellipsoid_update: one sample into the fit; returns whether a centre is accepted */
FA_API int fa_ellipsoid_update(double *s, const double *p, double gx, double gy, double gz, double mx, double my,
                               double mz, double dt)
{
    double n = fa_sqrt(mx * mx + my * my + mz * mz);
    double w = fa_sqrt(gx * gx + gy * gy + gz * gz);
    double sc, h[9];
    int i, j;
    if (!(isfinite(n) && n > 0.0 && isfinite(w) && w > p[FA_E_MINRATE] && isfinite(dt) && dt > 0.0))
        return s[FA_E_HAS_C] != 0.0;
    if (s[FA_E_HAS_SCALE] == 0.0) {
        s[FA_E_HAS_SCALE] = 1.0;
        s[FA_E_SCALE] = n;
    }
    sc = s[FA_E_SCALE];
    fa_quadric_row(mx / sc, my / sc, mz / sc, h);
    if (s[FA_E_FIT] != 0.0) {
        double hx = 0.0;
        for (i = 0; i < 9; i++)
            hx += h[i] * s[FA_E_X + i];
        if (fa_fabs(1.0 - hx) > p[FA_E_RESGATE]) {
            s[FA_E_REJ] += 1.0;
            return s[FA_E_HAS_C] != 0.0;
        }
    }
    fa__rls_row(s, h, 1.0);
    s[FA_E_TIME] += dt;
    if (s[FA_E_EXC] == 0.0) {
        for (i = 0; i < 9; i++)
            for (j = 0; j < 9; j++)
                s[FA_E_S + 9 * i + j] = s[FA_E_S + 9 * i + j] + h[i] * h[j];
        s[FA_E_N] += 1.0;
        if (s[FA_E_TIME] >= p[FA_E_WARM]) {
            double cnt = s[FA_E_N], A[81];
            for (i = 0; i < 81; i++)
                A[i] = s[FA_E_S + i] / cnt;
            s[FA_E_EXC] = fa_ldlt_pd(A, 9, p[FA_E_MINEXC]) ? 1.0 : 0.0;
        }
    }
    if (s[FA_E_EXC] != 0.0) {
        double c[3];
        int ok = fa__centre(s + FA_E_X, p[FA_E_RATIO2], c);
        c[0] = c[0] * sc;
        c[1] = c[1] * sc;
        c[2] = c[2] * sc;
        if (ok && isfinite(c[0]) && isfinite(c[1]) && isfinite(c[2])) {
            s[FA_E_FIT] = 1.0;
            s[FA_E_C] = c[0];
            s[FA_E_C + 1] = c[1];
            s[FA_E_C + 2] = c[2];
            fa__ellipsoid_settle(s, p, c);
        } else {
            s[FA_E_FIT] = 0.0;
        }
        s[FA_E_HAS_C] = s[FA_E_SETTLED] != 0.0 ? s[FA_E_FIT] : 0.0;
    }
    return s[FA_E_HAS_C] != 0.0;
}
