/* euler.py: Euler-angle kinematics, the EKF prediction (eqs. 3-10) and the information-form
 * correction (eqs. 43-45) of Ko et al. 2019 §3.1; P as its upper triangle (P00 P01 P02 P11 P12 P22). */
#include <math.h>

#include "fieldahrs_kernel.h"

#define FA_PI 3.141592653589793
#define FA_PITCH_LIMIT (0.5 * FA_PI - 1e-3) /* base.PITCH_MARGIN */

/* euler.kinematics: eq. (3) (d = Euler rates) and the non-zero entries of eq. (8)
 * (Fe = F00, F01, F10, F20, F21) */
FA_FUNC void fa_kinematics(double sf, double cf, double st, double ct, double p, double q, double r, double d[3],
                   double Fe[5])
{
    double t = st / ct, sec = 1.0 / ct;
    double a = q * sf + r * cf;
    double b = q * cf - r * sf;
    d[0] = p + a * t; /* eq. (3) */
    d[1] = b;
    d[2] = a * sec;
    Fe[0] = b * t; /* eq. (8) */
    Fe[1] = a * sec * sec;
    Fe[2] = -a;
    Fe[3] = b * sec;
    Fe[4] = a * sec * t;
}

/* euler.predict_covariance: eq. (10) as Phi P Phi^T + Q dt, Phi = I + F dt */
FA_FUNC void fa_predict_covariance(const double P[6], const double Fe[5], double dt, const double Q[3], double Pout[6])
{
    double p00 = P[0], p01 = P[1], p02 = P[2], p11 = P[3], p12 = P[4], p22 = P[5];
    double F00 = Fe[0], F01 = Fe[1], F10 = Fe[2], F20 = Fe[3], F21 = Fe[4];
    double a0 = F00 * dt, a1 = F01 * dt;
    double c0 = F10 * dt;
    double e0 = F20 * dt, e1 = F21 * dt;
    double b00 = p00 + a0 * p00 + a1 * p01;
    double b01 = p01 + a0 * p01 + a1 * p11;
    double b02 = p02 + a0 * p02 + a1 * p12;
    double b10 = p01 + c0 * p00;
    double b11 = p11 + c0 * p01;
    double b12 = p12 + c0 * p02;
    double b20 = p02 + e0 * p00 + e1 * p01;
    double b21 = p12 + e0 * p01 + e1 * p11;
    double b22 = p22 + e0 * p02 + e1 * p12;
    double q0 = Q[0], q1 = Q[1], q2 = Q[2];
    Pout[0] = b00 + b00 * a0 + b01 * a1 + q0 * dt;
    Pout[1] = b01 + b00 * c0;
    Pout[2] = b02 + b00 * e0 + b01 * e1;
    Pout[3] = b11 + b10 * c0 + q1 * dt;
    Pout[4] = b12 + b10 * e0 + b11 * e1;
    Pout[5] = b22 + b20 * e0 + b21 * e1 + q2 * dt;
}

/* euler.information_update: eqs. (43)-(45) in information form, P+ = (P^-1 + H^T R^-1 H)^-1,
 * x+ = x + P+ H^T R^-1 nu (R diagonal); rows (nu, H0, H1, H2, r), r = inf: no measurement */
FA_FUNC void fa_information_update(const double x[3], const double P[6], const double (*rows)[5], int nrows,
                           double xn[3], double Pn[6])
{
    double Y[6], q[6];
    double y00, y01, y02, y11, y12, y22;
    double b0 = 0.0, b1 = 0.0, b2 = 0.0;
    double r_last = 0.0, w = 0.0;
    int j;
    fa_inverse_sym3(P, Y);
    y00 = Y[0];
    y01 = Y[1];
    y02 = Y[2];
    y11 = Y[3];
    y12 = Y[4];
    y22 = Y[5];
    for (j = 0; j < nrows; j++) {
        double nu = rows[j][0], h0 = rows[j][1], h1 = rows[j][2], h2 = rows[j][3], r = rows[j][4];
        double wh0, wh1, wh2;
        if (r != r_last) { /* rows come in groups of equal variance */
            r_last = r;
            w = 1.0 / r;
        }
        wh0 = w * h0;
        wh1 = w * h1;
        wh2 = w * h2;
        y00 += wh0 * h0;
        y01 += wh0 * h1;
        y02 += wh0 * h2;
        y11 += wh1 * h1;
        y12 += wh1 * h2;
        y22 += wh2 * h2;
        b0 += wh0 * nu;
        b1 += wh1 * nu;
        b2 += wh2 * nu;
    }
    Y[0] = y00;
    Y[1] = y01;
    Y[2] = y02;
    Y[3] = y11;
    Y[4] = y12;
    Y[5] = y22;
    fa_inverse_sym3(Y, q);
    xn[0] = x[0] + q[0] * b0 + q[1] * b1 + q[2] * b2;
    xn[1] = x[1] + q[1] * b0 + q[3] * b1 + q[4] * b2;
    xn[2] = x[2] + q[2] * b0 + q[4] * b1 + q[5] * b2;
    Pn[0] = q[0];
    Pn[1] = q[1];
    Pn[2] = q[2];
    Pn[3] = q[3];
    Pn[4] = q[4];
    Pn[5] = q[5];
}

/* euler.predict_trig: predict with the sines and cosines of roll and pitch given:
 * eqs. (3), (5), (8), then (9) and (10) */
FA_FUNC void fa_predict_trig(const double x[3], const double P[6], const double Q[3], double gx, double gy, double gz,
                     double dt, double sf, double cf, double st, double ct, double xo[3], double Po[6])
{
    double phi = x[0], theta = x[1], psi = x[2];
    double d[3], Fe[5];
    fa_kinematics(sf, cf, st, ct, gx, gy, gz, d, Fe);
    fa_predict_covariance(P, Fe, dt, Q, Po); /* eqs. (6), (10) (P may alias Po: read first) */
    xo[0] = phi + d[0] * dt;                 /* eq. (9) */
    xo[1] = theta + d[1] * dt;
    xo[2] = psi + d[2] * dt;
}

/* euler.hold_covariance: no usable gyro, attitude held, variance grows by (Q + q_no_gyro) dt */
FA_FUNC void fa_hold_covariance(const double P[6], const double Q[3], double q_no_gyro, double dt, double Po[6])
{
    double q0 = Q[0], q1 = Q[1], q2 = Q[2];
    double r0 = P[0] + (q0 + q_no_gyro) * dt, r1 = P[1], r2 = P[2];
    double r3 = P[3] + (q1 + q_no_gyro) * dt, r4 = P[4];
    double r5 = P[5] + (q2 + q_no_gyro) * dt;
    Po[0] = r0;
    Po[1] = r1;
    Po[2] = r2;
    Po[3] = r3;
    Po[4] = r4;
    Po[5] = r5;
}

/* euler.prior_covariance: the upper triangle of diag(P0) */
FA_FUNC void fa_prior_covariance(const double P0[3], double P[6])
{
    P[0] = P0[0];
    P[1] = 0.0;
    P[2] = 0.0;
    P[3] = P0[1];
    P[4] = 0.0;
    P[5] = P0[2];
}

/* euler.initial_state: angles wrapped, pitch inside the guard (Python's max(-L, min(L, theta))) */
FA_FUNC void fa_initial_state(double phi, double theta, double psi, double x[3])
{
    double m = FA_PITCH_LIMIT;   /* min(L, theta): L unless theta < L */
    if (theta < m)
        m = theta;
    x[0] = fa_wrap_angle(phi);
    x[1] = (m > -FA_PITCH_LIMIT) ? m : -FA_PITCH_LIMIT; /* max(-L, m): -L unless m > -L */
    x[2] = fa_wrap_angle(psi);
}

/* euler.finish: guard a corrected state; returns the status bits (COV_RESET, PITCH_GUARD) */
FA_FUNC int fa_finish(const double x[3], const double P[6], const double x_prior[3], int corrected, const double P0[3],
              double xo[3], double Po[6])
{
    int st = 0, i;
    double phi = x[0], theta = x[1], psi = x[2];
    double Pw[6];
    for (i = 0; i < 6; i++)
        Pw[i] = P[i];
    if (!isfinite(phi + theta + psi)) {
        phi = x_prior[0];
        theta = x_prior[1];
        psi = x_prior[2];
        fa_prior_covariance(P0, Pw);
        st |= FA_COV_RESET;
    }
    if (theta > FA_PITCH_LIMIT) {
        theta = FA_PITCH_LIMIT;
        st |= FA_PITCH_GUARD;
    } else if (theta < -FA_PITCH_LIMIT) {
        theta = -FA_PITCH_LIMIT;
        st |= FA_PITCH_GUARD;
    }
    if (phi > FA_PI || phi <= -FA_PI)
        phi = fa_wrap_angle(phi);
    if (psi > FA_PI || psi <= -FA_PI)
        psi = fa_wrap_angle(psi);
    if (corrected && !fa__is_pd(Pw)) {
        fa_prior_covariance(P0, Pw);
        st |= FA_COV_RESET;
    }
    xo[0] = phi;
    xo[1] = theta;
    xo[2] = psi;
    for (i = 0; i < 6; i++)
        Po[i] = Pw[i];
    return st;
}

/* euler._is_pd: Sylvester's criterion on the leading minors */
FA_FUNC int fa__is_pd(const double P[6])
{
    double p00 = P[0], p01 = P[1], p02 = P[2], p11 = P[3], p12 = P[4], p22 = P[5];
    double m2, det;
    if (!(p00 > 0.0 && isfinite(p00 + p01 + p02 + p11 + p12 + p22)))
        return 0;
    m2 = p00 * p11 - p01 * p01;
    if (!(m2 > 0.0))
        return 0;
    det = p00 * (p11 * p22 - p12 * p12) - p01 * (p01 * p22 - p12 * p02) + p02 * (p01 * p12 - p11 * p02);
    return det > 0.0;
}
