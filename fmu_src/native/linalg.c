/* linalg.c - small dense linear algebra in plain arithmetic (linalg.py): the symmetric 3x3
 * eigen-decomposition, LDL^T factor, test and solve, the 3-vector low-pass; part of the one-unit
 * kernel (fieldahrs_kernel.c).  Every function is the C twin of the Python function of the same
 * name (prefix fa_), every sum in index order, so the floats are the interpreted reference's bit
 * for bit (tests/test_native_fmq.py).  No allocation: the work arrays are on the stack (fixed sizes). */
#include <stddef.h>

#include "fieldahrs_kernel.h"

/* ------------------------------------------------------------------ linalg.py */

static const int fa__jacobi_pairs[3][3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}};

/* linalg.sym3_eigh: cyclic Jacobi; w ascending, V row major with the eigenvectors as columns (V NULL:
 * eigenvalues only, the same ones) */
FA_FUNC void fa_sym3_eigh(double a00, double a01, double a02, double a11, double a12, double a22, double w[3],
                          double V[9])
{
    double a[9], v[9], ww[3];
    int sweep = 0, k, i, order[3], tmp;
    a[0] = a00; a[1] = a01; a[2] = a02;
    a[3] = a01; a[4] = a11; a[5] = a12;
    a[6] = a02; a[7] = a12; a[8] = a22;
    for (i = 0; i < 9; i++)
        v[i] = (i % 4 == 0) ? 1.0 : 0.0;
    while (sweep < FA_JACOBI_SWEEPS) {
        if (a[1] == 0.0 && a[2] == 0.0 && a[5] == 0.0)
            break;
        for (k = 0; k < 3; k++) {
            int p = fa__jacobi_pairs[k][0], q = fa__jacobi_pairs[k][1], r = fa__jacobi_pairs[k][2];
            double apq = a[3 * p + q], app, aqq, g, theta, t, c, s, tau, h, arp, arq;
            if (apq == 0.0)
                continue;
            app = a[4 * p];
            aqq = a[4 * q];
            g = 100.0 * fa_fabs(apq);
            if (sweep >= 4 && fa_fabs(app) + g == fa_fabs(app) && fa_fabs(aqq) + g == fa_fabs(aqq)) {
                a[3 * p + q] = a[3 * q + p] = 0.0;
                continue;
            }
            theta = (aqq - app) / (2.0 * apq);
            if (fa_fabs(theta) > 1e150) {
                t = 0.5 / theta;
            } else {
                t = 1.0 / (fa_fabs(theta) + fa_sqrt(theta * theta + 1.0));
                if (theta < 0.0)
                    t = -t;
            }
            c = 1.0 / fa_sqrt(t * t + 1.0);
            s = t * c;
            tau = s / (1.0 + c);
            h = t * apq;
            a[4 * p] = app - h;
            a[4 * q] = aqq + h;
            a[3 * p + q] = a[3 * q + p] = 0.0;
            arp = a[3 * r + p];
            arq = a[3 * r + q];
            a[3 * r + p] = a[3 * p + r] = arp - s * (arq + arp * tau);
            a[3 * r + q] = a[3 * q + r] = arq + s * (arp - arq * tau);
            for (i = 0; V != NULL && i < 3; i++) {
                double vp = v[3 * i + p], vq = v[3 * i + q];
                v[3 * i + p] = vp - s * (vq + vp * tau);
                v[3 * i + q] = vq + s * (vp - vq * tau);
            }
        }
        sweep++;
    }
    ww[0] = a[0];
    ww[1] = a[4];
    ww[2] = a[8];
    order[0] = 0;
    order[1] = 1;
    order[2] = 2;
    if (ww[order[1]] < ww[order[0]]) {
        tmp = order[0]; order[0] = order[1]; order[1] = tmp;
    }
    if (ww[order[2]] < ww[order[1]]) {
        tmp = order[1]; order[1] = order[2]; order[2] = tmp;
        if (ww[order[1]] < ww[order[0]]) {
            tmp = order[0]; order[0] = order[1]; order[1] = tmp;
        }
    }
    for (k = 0; k < 3; k++) {
        w[k] = ww[order[k]];
        for (i = 0; V != NULL && i < 3; i++)
            V[3 * i + k] = v[3 * i + order[k]];
    }
}

/* linalg.sym3_eigvals: the same rotations without accumulating V */
FA_FUNC void fa_sym3_eigvals(double a00, double a01, double a02, double a11, double a12, double a22, double w[3])
{
    fa_sym3_eigh(a00, a01, a02, a11, a12, a22, w, NULL);
}

/* linalg.ldlt_factor: A - shift I = L D L^T (n <= FA_LDLT_MAX; lower triangle read; L n x n row major,
 * its diagonal and upper part 0); returns 0 at the first pivot that is not > 0 */
FA_FUNC int fa_ldlt_factor(const double *A, int n, double shift, double *L, double *d)
{
    int i, j, k;
    for (i = 0; i < n * n; i++)
        L[i] = 0.0;
    for (j = 0; j < n; j++) {
        double dj = A[j * n + j] - shift;
        for (k = 0; k < j; k++)
            dj -= L[j * n + k] * L[j * n + k] * d[k];
        if (!(dj > 0.0))
            return 0;
        d[j] = dj;
        for (i = j + 1; i < n; i++) {
            double lij = A[i * n + j];
            for (k = 0; k < j; k++)
                lij -= L[i * n + k] * L[j * n + k] * d[k];
            L[i * n + j] = lij / dj;
        }
    }
    return 1;
}

/* linalg.ldlt_pd: A - shift I positive definite */
FA_FUNC int fa_ldlt_pd(const double *A, int n, double shift)
{
    double L[FA_LDLT_MAX * FA_LDLT_MAX], d[FA_LDLT_MAX];
    return fa_ldlt_factor(A, n, shift, L, d);
}

/* linalg.ldlt_solve: x = A^-1 y by LDL^T; returns 0 (x untouched) if a pivot is not > 0 */
FA_FUNC int fa_ldlt_solve(const double *A, int n, const double *y, double *x)
{
    double L[FA_LDLT_MAX * FA_LDLT_MAX], d[FA_LDLT_MAX], z[FA_LDLT_MAX];
    int i, k;
    if (!fa_ldlt_factor(A, n, 0.0, L, d))
        return 0;
    for (i = 0; i < n; i++) {
        double zi = y[i];
        for (k = 0; k < i; k++)
            zi -= L[i * n + k] * z[k];
        z[i] = zi;
    }
    for (i = 0; i < n; i++)
        z[i] = z[i] / d[i];
    for (i = n - 1; i >= 0; i--) {
        double xi = z[i];
        for (k = i + 1; k < n; k++)
            xi -= L[k * n + i] * x[k];
        x[i] = xi;
    }
    return 1;
}

/* linalg.lowpass3: v <- v + a (u - v), one first-order low-pass step of a 3-vector, in place */
FA_FUNC void fa_lowpass3(double *v, double a, double x, double y, double z)
{
    v[0] = v[0] + a * (x - v[0]);
    v[1] = v[1] + a * (y - v[1]);
    v[2] = v[2] + a * (z - v[2]);
}

/* the linalg functions as entry points, for the tests against numpy */
FA_API void fa_sym3_eigh_api(const double a[6], double w[3], double V[9])
{
    fa_sym3_eigh(a[0], a[1], a[2], a[3], a[4], a[5], w, V);
}

FA_API int fa_ldlt_pd_api(const double *A, int n, double shift)
{
    return n >= 1 && n <= FA_LDLT_MAX ? fa_ldlt_pd(A, n, shift) : -1;
}

FA_API int fa_ldlt_solve_api(const double *A, int n, const double *y, double *x)
{
    return n >= 1 && n <= FA_LDLT_MAX ? fa_ldlt_solve(A, n, y, x) : -1;
}
