/* magbias.py: the magnetometer hard-iron bias Kalman filter, Ko et al. 2019 §3.2 (eqs. 11-20),
 * exact discretisation of eq. (18), state (m, b_m) with m = m~ - b_m (see magbias.py).
 * The working tuple t (bias_load): s (6), A upper (a00 a01 a02 a11 a12 a22), C (9, row major),
 * B upper (b00 b01 b02 b11 b12 b22). */
#include <math.h>

#include "fieldahrs_kernel.h"

/* magbias.bias_reset: no field seen yet, bias at its prior, no covariance */
FA_API void fa_bias_reset(double *a, const double *p)
{
    int i;
    for (i = 0; i < BIAS_STATE_SIZE; i++)
        a[i] = 0.0;
    a[FA_B_S + 3] = p[FA_B_B0];
    a[FA_B_S + 4] = p[FA_B_B0 + 1];
    a[FA_B_S + 5] = p[FA_B_B0 + 2];
}

/* magbias.bias_init_from: anchor the field state on a raw sample, m = m~ - b_m, bias kept;
 * Cov(m) = r I + B, Cov(m, b) = -B */
FA_API void fa_bias_init_from(double *a, const double *p, double mx, double my, double mz)
{
    int i;
    double r;
    a[0] = mx - a[3];
    a[1] = my - a[4];
    a[2] = mz - a[5];
    r = p[FA_B_R];
    if (a[FA_B_HAS_P] == 0.0) {
        double vb = p[FA_B_VB0];
        for (i = 0; i < 9; i++)
            a[FA_B_B + i] = (i % 4 == 0) ? vb : 0.0;
        a[FA_B_HAS_P] = 1.0;
    }
    for (i = 0; i < 9; i++) {
        a[FA_B_A + i] = ((i % 4 == 0) ? r : 0.0) + a[FA_B_B + i];
        a[FA_B_C + i] = -a[FA_B_B + i];
    }
    a[FA_B_INIT] = 1.0;
}

/* magbias.bias_lose_track: the field's rotation since the last sample is unknown (the gate's
 * clock and the previous sample forgotten too) */
FA_API void fa_bias_lose_track(double *a)
{
    if (a[FA_B_INIT] != 0.0) {
        a[FA_B_INIT] = 0.0;
        a[FA_B_K_READY] = 0.0;
    }
    a[FA_B_GTIME] = 0.0;
    a[FA_B_HAS_MP] = 0.0;
    fa_guard_lose_track(a);
}

/* the upper triangle u = (m00 m01 m02 m11 m12 m22) of a symmetric 3x3 M (row major), and M from it */
FA_FUNC void fa__sym3_upper(const double *M, double u[6])
{
    u[0] = M[0];
    u[1] = M[1];
    u[2] = M[2];
    u[3] = M[4];
    u[4] = M[5];
    u[5] = M[8];
}

FA_FUNC void fa__sym3_full(double *M, const double u[6])
{
    M[0] = u[0];
    M[1] = M[3] = u[1];
    M[2] = M[6] = u[2];
    M[4] = u[3];
    M[5] = M[7] = u[4];
    M[8] = u[5];
}

/* magbias.bias_load: the state vector as the 27-number working tuple */
FA_FUNC void fa_bias_load(const double *a, double t[FA_BIAS_TUPLE])
{
    int i;
    for (i = 0; i < 6; i++)
        t[i] = a[i];
    fa__sym3_upper(a + FA_B_A, t + 6);
    for (i = 0; i < 9; i++)
        t[12 + i] = a[FA_B_C + i];
    fa__sym3_upper(a + FA_B_B, t + 21);
}

/* magbias.bias_store: write a working tuple back (A and B mirrored to full blocks) */
FA_FUNC void fa_bias_store(double *a, const double t[FA_BIAS_TUPLE])
{
    int i;
    for (i = 0; i < 6; i++)
        a[i] = t[i];
    for (i = 0; i < 9; i++)
        a[FA_B_C + i] = t[12 + i];
    fa__sym3_full(a + FA_B_A, t + 6);
    fa__sym3_full(a + FA_B_B, t + 21);
}

/* magbias.bias_rotate: the rotation part of the time update, Phi = diag(Phi11, I) (eq. 18, exact):
 * m <- Phi11 m, A <- Phi11 A Phi11^T, C <- Phi11 C, B unchanged; f = Phi11 row major; in place on
 * the parts of a state: m (3), A's upper triangle A6 = (a00 a01 a02 a11 a12 a22), C (9, row major) */
FA_FUNC void fa__bias_rotate_parts(const double f[9], double *m, double A6[6], double *C)
{
    double m0 = m[0], m1 = m[1], m2 = m[2];
    double a00 = A6[0], a01 = A6[1], a02 = A6[2], a11 = A6[3], a12 = A6[4], a22 = A6[5];
    double c00 = C[0], c01 = C[1], c02 = C[2], c10 = C[3], c11 = C[4], c12 = C[5], c20 = C[6], c21 = C[7],
           c22 = C[8];
    double f0 = f[0], f1 = f[1], f2 = f[2], f3 = f[3], f4 = f[4], f5 = f[5], f6 = f[6], f7 = f[7], f8 = f[8];
    /* T = Phi11 A (A symmetric) */
    double t00 = f0 * a00 + f1 * a01 + f2 * a02;
    double t01 = f0 * a01 + f1 * a11 + f2 * a12;
    double t02 = f0 * a02 + f1 * a12 + f2 * a22;
    double t10 = f3 * a00 + f4 * a01 + f5 * a02;
    double t11 = f3 * a01 + f4 * a11 + f5 * a12;
    double t12 = f3 * a02 + f4 * a12 + f5 * a22;
    double t20 = f6 * a00 + f7 * a01 + f8 * a02;
    double t21 = f6 * a01 + f7 * a11 + f8 * a12;
    double t22 = f6 * a02 + f7 * a12 + f8 * a22;
    m[0] = f0 * m0 + f1 * m1 + f2 * m2;
    m[1] = f3 * m0 + f4 * m1 + f5 * m2;
    m[2] = f6 * m0 + f7 * m1 + f8 * m2;
    /* A <- T Phi11^T (upper triangle) */
    A6[0] = t00 * f0 + t01 * f1 + t02 * f2;
    A6[1] = t00 * f3 + t01 * f4 + t02 * f5;
    A6[2] = t00 * f6 + t01 * f7 + t02 * f8;
    A6[3] = t10 * f3 + t11 * f4 + t12 * f5;
    A6[4] = t10 * f6 + t11 * f7 + t12 * f8;
    A6[5] = t20 * f6 + t21 * f7 + t22 * f8;
    /* C <- Phi11 C */
    C[0] = f0 * c00 + f1 * c10 + f2 * c20;
    C[1] = f0 * c01 + f1 * c11 + f2 * c21;
    C[2] = f0 * c02 + f1 * c12 + f2 * c22;
    C[3] = f3 * c00 + f4 * c10 + f5 * c20;
    C[4] = f3 * c01 + f4 * c11 + f5 * c21;
    C[5] = f3 * c02 + f4 * c12 + f5 * c22;
    C[6] = f6 * c00 + f7 * c10 + f8 * c20;
    C[7] = f6 * c01 + f7 * c11 + f8 * c21;
    C[8] = f6 * c02 + f7 * c12 + f8 * c22;
}

/* magbias.bias_noise: the process noise of the time update, A += q_field dt I, B += q_bias dt I
 * (qf, qb already multiplied by dt), on the diagonals of A and B (pointers to a00 a11 a22, b00 b11 b22) */
FA_FUNC void fa__bias_noise_parts(double *a00, double *a11, double *a22, double *b00, double *b11, double *b22,
                                  double qf, double qb)
{
    *a00 = *a00 + qf;
    *a11 = *a11 + qf;
    *a22 = *a22 + qf;
    *b00 = *b00 + qb;
    *b11 = *b11 + qb;
    *b22 = *b22 + qb;
}

/* bias_predict's time update on an initialised state, Phi11 given (f; NULL: noise only, no rate):
 * bias_rotate, then bias_noise (Q dt), on the state vector itself, bias_load and bias_store reduced
 * to A's upper triangle and the mirrored blocks (the same operations on the same numbers); for
 * bias_predict and the BatchFM lanes (lanes.c) */
FA_FUNC void fa__bias_predict_phi(double *a, const double *p, const double *f, double dt)
{
    double A6[6];
    a[FA_B_K_READY] = 0.0;
    fa__sym3_upper(a + FA_B_A, A6);
    if (f) {
        fa__bias_rotate_parts(f, a, A6, a + FA_B_C);
        fa_guard_turn(a, f);
    }
    fa__bias_noise_parts(&A6[0], &A6[3], &A6[5], &a[FA_B_B], &a[FA_B_B + 4], &a[FA_B_B + 8], p[FA_B_QF] * dt,
                         p[FA_B_QB] * dt);
    /* bias_store's mirrored blocks */
    fa__sym3_full(a + FA_B_A, A6);
    a[FA_B_B + 3] = a[FA_B_B + 1];
    a[FA_B_B + 6] = a[FA_B_B + 2];
    a[FA_B_B + 7] = a[FA_B_B + 5];
}

/* magbias.bias_predict: time update over dt with the rate held (exact Phi of eq. 18):
 * bias_rotate with Phi11 = exp(-S(w) dt), then bias_noise (Q dt); has_gyro = 0: noise only */
FA_API void fa_bias_predict(double *a, const double *p, int has_gyro, double gx, double gy, double gz, double dt)
{
    double f[9];
    if (a[FA_B_INIT] == 0.0)
        return;
    if (has_gyro)
        fa_rotvec_exp_scalar(-gx * dt, -gy * dt, -gz * dt, f); /* Phi11 */
    fa__bias_predict_phi(a, p, has_gyro ? f : 0, dt);
}

/* magbias._bias_row: one scalar update (row j of H = (I I), measurement z, eq. 19) */
FA_FUNC void fa__bias_row(const double t[FA_BIAS_TUPLE], int j, double z, double r, double out[FA_BIAS_TUPLE])
{
    double s0 = t[0], s1 = t[1], s2 = t[2], s3 = t[3], s4 = t[4], s5 = t[5];
    double a00 = t[6], a01 = t[7], a02 = t[8], a11 = t[9], a12 = t[10], a22 = t[11];
    double c00 = t[12], c01 = t[13], c02 = t[14], c10 = t[15], c11 = t[16], c12 = t[17], c20 = t[18], c21 = t[19],
           c22 = t[20];
    double b00 = t[21], b01 = t[22], b02 = t[23], b11 = t[24], b12 = t[25], b22 = t[26];
    double um0, um1, um2, ub0, ub1, ub2, umj, ubj, sj, bj, inv, nu, k0, k1, k2, l0, l1, l2;
    /* u = P H_j^T: u_m = A[:, j] + C[:, j], u_b = C[j, :] + B[:, j] */
    if (j == 0) {
        um0 = a00 + c00;
        um1 = a01 + c10;
        um2 = a02 + c20;
        ub0 = c00 + b00;
        ub1 = c01 + b01;
        ub2 = c02 + b02;
        umj = um0;
        ubj = ub0;
        sj = s0;
        bj = s3;
    } else if (j == 1) {
        um0 = a01 + c01;
        um1 = a11 + c11;
        um2 = a12 + c21;
        ub0 = c10 + b01;
        ub1 = c11 + b11;
        ub2 = c12 + b12;
        umj = um1;
        ubj = ub1;
        sj = s1;
        bj = s4;
    } else {
        um0 = a02 + c02;
        um1 = a12 + c12;
        um2 = a22 + c22;
        ub0 = c20 + b02;
        ub1 = c21 + b12;
        ub2 = c22 + b22;
        umj = um2;
        ubj = ub2;
        sj = s2;
        bj = s5;
    }
    inv = 1.0 / (umj + ubj + r);
    nu = (z - sj - bj) * inv;
    k0 = um0 * inv;
    k1 = um1 * inv;
    k2 = um2 * inv;
    l0 = ub0 * inv;
    l1 = ub1 * inv;
    l2 = ub2 * inv;
    out[0] = s0 + um0 * nu;
    out[1] = s1 + um1 * nu;
    out[2] = s2 + um2 * nu;
    out[3] = s3 + ub0 * nu;
    out[4] = s4 + ub1 * nu;
    out[5] = s5 + ub2 * nu;
    /* A -= k um^T (upper triangle) */
    out[6] = a00 - k0 * um0;
    out[7] = a01 - k0 * um1;
    out[8] = a02 - k0 * um2;
    out[9] = a11 - k1 * um1;
    out[10] = a12 - k1 * um2;
    out[11] = a22 - k2 * um2;
    /* C -= k ub^T */
    out[12] = c00 - k0 * ub0;
    out[13] = c01 - k0 * ub1;
    out[14] = c02 - k0 * ub2;
    out[15] = c10 - k1 * ub0;
    out[16] = c11 - k1 * ub1;
    out[17] = c12 - k1 * ub2;
    out[18] = c20 - k2 * ub0;
    out[19] = c21 - k2 * ub1;
    out[20] = c22 - k2 * ub2;
    /* B -= l ub^T (upper triangle) */
    out[21] = b00 - l0 * ub0;
    out[22] = b01 - l0 * ub1;
    out[23] = b02 - l0 * ub2;
    out[24] = b11 - l1 * ub1;
    out[25] = b12 - l1 * ub2;
    out[26] = b22 - l2 * ub2;
}

/* magbias.field_change2: squared change of the raw field since the previous sample (0 if there is
 * none just before) */
FA_FUNC double fa_field_change2(const double *a, double mx, double my, double mz)
{
    double dx, dy, dz;
    if (a[FA_B_HAS_MP] == 0.0)
        return 0.0;
    dx = mx - a[FA_B_MP];
    dy = my - a[FA_B_MP + 1];
    dz = mz - a[FA_B_MP + 2];
    return dx * dx + dy * dy + dz * dz;
}

/* magbias.bias_variance: trace of the bias covariance B (µT²) */
FA_FUNC double fa_bias_variance(const double *a)
{
    return a[FA_B_B] + a[FA_B_B + 4] + a[FA_B_B + 8];
}

/* magbias.bias_innovation: nu = m~ - (m + b_m) of the raw sample m~ */
FA_FUNC void fa_bias_innovation(const double t[FA_BIAS_TUPLE], double mx, double my, double mz, double v[3])
{
    v[0] = mx - (t[0] + t[3]);
    v[1] = my - (t[1] + t[4]);
    v[2] = mz - (t[2] + t[5]);
}

/* magbias.bias_nis: normalised innovation squared of the raw sample m~ (the gate before eq. 19):
 * nu = m~ - (m + b_m), S = A + C + C^T + B + r I (H = (I I) in (m, b) coordinates) */
FA_FUNC double fa_bias_nis(const double t[FA_BIAS_TUPLE], double mx, double my, double mz, double r)
{
    double v[3];
    double a00 = t[6], a01 = t[7], a02 = t[8], a11 = t[9], a12 = t[10], a22 = t[11];
    double c00 = t[12], c01 = t[13], c02 = t[14], c10 = t[15], c11 = t[16], c12 = t[17], c20 = t[18], c21 = t[19],
           c22 = t[20];
    double b00 = t[21], b01 = t[22], b02 = t[23], b11 = t[24], b12 = t[25], b22 = t[26];
    double S[6];
    S[0] = a00 + c00 + c00 + b00 + r;
    S[1] = a01 + c01 + c10 + b01;
    S[2] = a02 + c02 + c20 + b02;
    S[3] = a11 + c11 + c11 + b11 + r;
    S[4] = a12 + c12 + c21 + b12;
    S[5] = a22 + c22 + c22 + b22 + r;
    fa_bias_innovation(t, mx, my, mz, v);
    return fa_nis3(S, v[0], v[1], v[2]);
}

/* bias_update's first part: the squared field change since the previous raw sample
 * (field_change2, returned), which becomes the previous one */
FA_FUNC double fa__bias_take_sample(double *a, double mx, double my, double mz)
{
    double dm2 = fa_field_change2(a, mx, my, mz);
    a[FA_B_MP] = mx;
    a[FA_B_MP + 1] = my;
    a[FA_B_MP + 2] = mz;
    a[FA_B_HAS_MP] = 1.0;
    return dm2;
}

/* magbias.bias_rejects: bias_update's gate rejects the raw sample (bias_nis against p[GATE], r plus
 * sync_variance; S formed only where fa_gate_clear does not decide) */
FA_FUNC int fa__bias_rejects(const double t[FA_BIAS_TUPLE], const double *p, double mx, double my, double mz,
                             double r, double dt, double gx, double gy, double gz, double dm2)
{
    double v[3];
    if (!(p[FA_B_GATE] < INFINITY))
        return 0;
    r = r + fa_sync_variance(p[FA_B_GSYNC], gx, gy, gz, mx, my, mz, dm2, dt);
    fa_bias_innovation(t, mx, my, mz, v);
    return !fa_gate_clear(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], r, p[FA_B_GATE]) &&
           !(fa_bias_nis(t, mx, my, mz, r) <= p[FA_B_GATE]);
}

/* bias_update's accepted sample: the three rows in place (each reads all of t before it writes),
 * stored, the gain ready, the gate's clock at 0 */
FA_FUNC void fa__bias_accept(double *a, double t[FA_BIAS_TUPLE], double mx, double my, double mz, double r)
{
    fa__bias_row(t, 0, mx, r, t);
    fa__bias_row(t, 1, my, r, t);
    fa__bias_row(t, 2, mz, r, t);
    fa_bias_store(a, t);
    a[FA_B_K_READY] = 1.0;
    a[FA_B_GTIME] = 0.0;
}

/* magbias.bias_update: measurement update with the raw field m~ (eq. 19), three scalar rows,
 * gated first (bias_nis against p[GATE], the timing variance sync_variance added to r): a rejected
 * sample is not used and dt is added to the gate's clock; past gate_timeout the field state is
 * re-anchored on the sample (bias_init_from).  Returns MAG_GATED, GATE_REANCHOR or 0. */
FA_API int fa_bias_update(double *a, const double *p, double mx, double my, double mz, double dt, double gx,
                          double gy, double gz)
{
    double t[FA_BIAS_TUPLE], r;
    double dm2 = fa__bias_take_sample(a, mx, my, mz);
    if (a[FA_B_INIT] == 0.0) {
        fa_bias_init_from(a, p, mx, my, mz);
        a[FA_B_GTIME] = 0.0;
        return 0;
    }
    if (a[FA_GU_KEEP] > 0.0 && fa_guard_return(a, mx, my, mz, dt)) {
        fa_bias_init_from(a, p, mx, my, mz); /* the disturbance gone: back on the kept bias */
        a[FA_B_GTIME] = 0.0;
        return FA_HARD_IRON_CHANGED;
    }
    r = p[FA_B_R];
    fa_bias_load(a, t);
    if (fa__bias_rejects(t, p, mx, my, mz, r, dt, gx, gy, gz, dm2)) {
        if (a[FA_B_GTIME] == 0.0)
            fa_guard_onset(a, mx, my, mz, dm2, dt, gx * gx + gy * gy + gz * gz);
        a[FA_B_GTIME] += dt;
        if (a[FA_B_GTIME] <= p[FA_B_GTO])
            return FA_MAG_GATED;
        {
            double v[3];
            int g;
            fa_bias_innovation(t, mx, my, mz, v);
            g = fa_guard_timeout(a, p, v[0], v[1], v[2], mx, my, mz, dt, gx * gx + gy * gy + gz * gz,
                                 fa_bias_variance(a));
            if (g == 1) /* suspicious: nothing learned, the magnetometer not used */
                return FA_MAG_GATED;
            a[FA_B_GTIME] = 0.0;
            if (g == 2) { /* a lasting change of the hard iron, taken at once */
                fa_guard_learn(a, r, v[0], v[1], v[2]);
                return FA_HARD_IRON_CHANGED;
            }
            if (g == 3) { /* the last learned change undone */
                fa_guard_restore(a);
                return FA_HARD_IRON_CHANGED;
            }
        }
        fa_bias_init_from(a, p, mx, my, mz);
        return FA_GATE_REANCHOR;
    }
    fa_guard_accept(a, dt);
    {
        double v[3], vb;
        int st;
        fa_bias_innovation(t, mx, my, mz, v);
        fa__bias_accept(a, t, mx, my, mz, r);
        if (!(p[FA_B_GATE] < INFINITY)) /* the norm test belongs to the gated filter: the paper's filter */
            return 0;
        vb = fa_bias_variance(a);
        st = fa_guard_norm(a, p, mx, my, mz, dt, vb);
        fa_guard_consistent(a, v[0] * v[0] + v[1] * v[1] + v[2] * v[2], r, vb); /* (B unchanged unless it departs) */
        return st;
    }
}

/* magbias.bias_step_predict: the first half of fa_bias_step, the prediction with the
 * rate over dt, or the track lost (has_gyro = 0: the rotation over the step is unknown) */
FA_FUNC void fa_bias_step_predict(double *a, const double *p, int has_gyro, double gx, double gy, double gz, double dt)
{
    if (!has_gyro)
        fa_bias_lose_track(a);
    else if (a[FA_B_INIT] != 0.0 && dt > 0.0)
        fa_bias_predict(a, p, 1, gx, gy, gz, dt);
}

/* magbias.bias_step_update: the second half of fa_bias_step, the update with the raw field (g: the
 * step's rate, for the gate's timing allowance); returns the gate's status bits, the bias into b (may be NULL) */
FA_FUNC int fa_bias_step_update(double *a, const double *p, int has_mag, double mx, double my, double mz, double dt,
                                double gx, double gy, double gz, double b[3])
{
    int gst = 0;
    if (has_mag)
        gst = fa_bias_update(a, p, mx, my, mz, dt, gx, gy, gz);
    else
        a[FA_B_HAS_MP] = 0.0;
    if (b) {
        b[0] = a[3];
        b[1] = a[4];
        b[2] = a[5];
    }
    return gst;
}

/* magbias.bias_step: predict with the gyro over dt, update with the raw field; the bias into b
 * (b may be NULL: it is a[3..5]); returns the gate's status bits (bias_update) */
FA_API int fa_bias_step(double *a, const double *p, int has_gyro, double gx, double gy, double gz, int has_mag,
                  double mx, double my, double mz, double dt, double b[3])
{
    fa_bias_step_predict(a, p, has_gyro, gx, gy, gz, dt);
    return fa_bias_step_update(a, p, has_mag, mx, my, mz, dt, gx, gy, gz, b);
}
