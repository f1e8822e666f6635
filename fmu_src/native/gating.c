/* gating.py: the chi-square innovation gates (beyond the paper; Bar-Shalom, Li & Kirubarajan 2001,
 * §5.4): the normalised innovation squared nu^T S^-1 nu with S = H P- H^T + R, and the
 * magnetometer's timing term.  (The bounds, gating.gate_bound, are computed in Python once and
 * passed in the parameter vectors.) */
#include <math.h>

#include "fieldahrs_kernel.h"

/* gating.gate_clear: |nu|^2 = e2 <= bound r, a sample inside every gate whose S = H P H^T + D
 * (P positive semidefinite, D diagonal, no entry below r) without forming S: S's eigenvalues are
 * at least r, so nu^T S^-1 nu <= |nu|^2 / r.  0: the full test decides (also for a NaN) */
FA_FUNC int fa_gate_clear(double e2, double r, double bound)
{
    return e2 <= bound * r;
}


/* gating.innovation_alpha: the gain dt / (INNOV_TAU + dt) of the innovations' low-pass */
FA_FUNC double fa_innovation_alpha(double dt)
{
    return dt / (FA_INNOV_TAU + dt);
}

/* gating.innovation_variance: e², the larger of the squared norms of the low-passed innovations
 * e[0..2] (the accelerometer's) and e[3..5] (the field's) / h2 (the heading they mean) */
FA_FUNC double fa_innovation_variance(const double *e, double h2)
{
    double ea = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    double em = e[3] * e[3] + e[4] * e[4] + e[5] * e[5];
    if (h2 > 0.0)
        em = em / h2;
    return ea > em ? ea : em;
}
/* gating.inverse_sym3: inverse of a symmetric 3x3 matrix (upper triangle) by cofactors; a zero
 * determinant gives inf/NaN (the callers' guards catch it) instead of a division by zero */
FA_FUNC void fa_inverse_sym3(const double P[6], double Y[6])
{
    double p00 = P[0], p01 = P[1], p02 = P[2], p11 = P[3], p12 = P[4], p22 = P[5];
    double c00 = p11 * p22 - p12 * p12, c01 = p02 * p12 - p01 * p22, c02 = p01 * p12 - p02 * p11;
    double c11 = p00 * p22 - p02 * p02, c12 = p01 * p02 - p00 * p12, c22 = p00 * p11 - p01 * p01;
    double det = p00 * c00 + p01 * c01 + p02 * c02;
    double idet = det != 0.0 ? 1.0 / det : INFINITY;
    Y[0] = c00 * idet;
    Y[1] = c01 * idet;
    Y[2] = c02 * idet;
    Y[3] = c11 * idet;
    Y[4] = c12 * idet;
    Y[5] = c22 * idet;
}

/* gating.nis3: nu^T S^-1 nu of a 3-vector innovation, S given as its upper triangle */
FA_FUNC double fa_nis3(const double S[6], double v0, double v1, double v2)
{
    double I[6];
    double i00, i01, i02, i11, i12, i22;
    fa_inverse_sym3(S, I);
    i00 = I[0];
    i01 = I[1];
    i02 = I[2];
    i11 = I[3];
    i12 = I[4];
    i22 = I[5];
    return v0 * (i00 * v0 + i01 * v1 + i02 * v2) + v1 * (i01 * v0 + i11 * v1 + i12 * v2) +
           v2 * (i02 * v0 + i12 * v1 + i22 * v2);
}

/* gating.innovation_cov3: upper triangle of S = H P H^T + r I for three rows H, P upper triangle */
FA_FUNC void fa_innovation_cov3(const double P[6], const double H[3][3], double r, double S[6])
{
    double p00 = P[0], p01 = P[1], p02 = P[2], p11 = P[3], p12 = P[4], p22 = P[5];
    double h00 = H[0][0], h01 = H[0][1], h02 = H[0][2];
    double h10 = H[1][0], h11 = H[1][1], h12 = H[1][2];
    double h20 = H[2][0], h21 = H[2][1], h22 = H[2][2];
    double u00 = p00 * h00 + p01 * h01 + p02 * h02, u01 = p01 * h00 + p11 * h01 + p12 * h02,
           u02 = p02 * h00 + p12 * h01 + p22 * h02;
    double u10 = p00 * h10 + p01 * h11 + p02 * h12, u11 = p01 * h10 + p11 * h11 + p12 * h12,
           u12 = p02 * h10 + p12 * h11 + p22 * h12;
    double u20 = p00 * h20 + p01 * h21 + p02 * h22, u21 = p01 * h20 + p11 * h21 + p12 * h22,
           u22 = p02 * h20 + p12 * h21 + p22 * h22;
    S[0] = h00 * u00 + h01 * u01 + h02 * u02 + r;
    S[1] = h00 * u10 + h01 * u11 + h02 * u12;
    S[2] = h00 * u20 + h01 * u21 + h02 * u22;
    S[3] = h10 * u10 + h11 * u11 + h12 * u12 + r;
    S[4] = h10 * u20 + h11 * u21 + h12 * u22;
    S[5] = h20 * u20 + h21 * u21 + h22 * u22 + r;
}

/* gating.gate_rejects3: a finite gate bound rejects the innovation nu = (v0, v1, v2) of three rows H:
 * nu^T S^-1 nu not <= bound, S = H P H^T + r I, formed only where fa_gate_clear does not decide */
FA_FUNC int fa_gate_rejects3(const double P[6], const double H[3][3], double r, double v0, double v1, double v2,
                             double bound)
{
    double S[6];
    if (!(bound < INFINITY) || fa_gate_clear(v0 * v0 + v1 * v1 + v2 * v2, r, bound))
        return 0;
    fa_innovation_cov3(P, H, r, S);
    return !(fa_nis3(S, v0, v1, v2) <= bound);
}

/* gating.sync_variance: (|w| tau |m|)², the field prediction's variance from a timing uncertainty
 * tau (sync2 = tau²), capped by the raw field's own change since the previous sample, dm2 / dt² */
FA_FUNC double fa_sync_variance(double sync2, double gx, double gy, double gz, double mx, double my, double mz,
                                double dm2, double dt)
{
    double w2m2, dt2, cap;
    if (!(dt > 0.0))
        return 0.0;
    w2m2 = (gx * gx + gy * gy + gz * gz) * (mx * mx + my * my + mz * mz);
    dt2 = dt * dt;
    if (dt2 == 0.0) /* dt below 1.5e-162: the cap is beyond every float */
        return sync2 * w2m2;
    cap = dm2 / dt2;
    /* Python's min(w2m2, cap): w2m2 unless cap < w2m2 */
    return sync2 * (cap < w2m2 ? cap : w2m2);
}
