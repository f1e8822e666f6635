/* fmq.c - FMQ (fmq.py; the quaternions are rotation.c's), and the one part of magbias.py only FMQ
 * uses (bias_reopen); part of the one-unit kernel (fieldahrs_kernel.c).  Its ellipsoid fit is
 * magcal.c, its rest detector rest.c, its linear algebra linalg.c.  Every function is the C twin of
 * the Python function of the same name (prefix fa_), every expression in Python's order, so the
 * floats are the interpreted reference's bit for bit (tests/test_native_fmq.py).  No allocation:
 * the work arrays are on the stack (fixed sizes). */
#include <math.h>

#include "fieldahrs_kernel.h"

/* ------------------------------------------------------------------ magbias.py (the part only FMQ uses) */

/* magbias.bias_reopen: the bias covariance back to its prior, the field state re-anchored */
FA_API void fa_bias_reopen(double *a, const double *p, double mx, double my, double mz)
{
    a[FA_B_HAS_P] = 0.0;
    fa_bias_init_from(a, p, mx, my, mz);
    a[FA_B_GTIME] = 0.0;
}

/* ------------------------------------------------------------------ fmq.py */

/* fmq.REST_FIELD_FLOOR2: radians(0.1)**2 (rad/s)^2; with rest the field's rows leave a gyro bias
 * whose vertical variance is below this alone (fa__apply_rows_ns) */
#define FA_FMQ_REST_FIELD_FLOOR2 3.046174197867086e-06

/* fmq.measurement_rows: v = R(q)^T r and the rows of H = [v]x */
FA_FUNC void fa_measurement_rows(const double q[4], const double r[3], double v[3], double H[3][3])
{
    fa_quat_rotate_inv(q, r, v);
    H[0][0] = 0.0;
    H[0][1] = -v[2];
    H[0][2] = v[1];
    H[1][0] = v[2];
    H[1][1] = 0.0;
    H[1][2] = -v[0];
    H[2][0] = -v[1];
    H[2][1] = v[0];
    H[2][2] = 0.0;
}

/* fmq.fmq_prior */
FA_FUNC void fa_fmq_prior(double *xs, const double *prm)
{
    int i;
    for (i = 0; i < 36; i++)
        xs[FA_Q_P + i] = 0.0;
    xs[FA_Q_P] = prm[FA_QP_P0];
    xs[FA_Q_P + 7] = prm[FA_QP_P0 + 1];
    xs[FA_Q_P + 14] = prm[FA_QP_P0 + 2];
    if (prm[FA_QP_NS] > 3.0) {
        double v = prm[FA_QP_VB0];
        xs[FA_Q_P + 21] = xs[FA_Q_P + 28] = xs[FA_Q_P + 35] = v;
    }
}

/* fmq.fmq_reset_state */
FA_API void fa_fmq_reset_state(double *xs, double *es, double *rs, const double *prm, const double *eprm)
{
    int i;
    for (i = 0; i < FMQ_STATE_SIZE; i++)
        xs[i] = 0.0;
    xs[FA_Q_Q] = 1.0;
    xs[FA_Q_ANORM] = prm[FA_QP_GRAV];
    xs[FA_Q_DT] = 0.01;
    fa_fmq_prior(xs, prm);
    fa_ellipsoid_reset(es, eprm);
    fa_rest_reset(rs);
}

/* fmq.fmq_init */
FA_API void fa_fmq_init(double *xs, const double *prm, double phi, double theta, double psi)
{
    double q[4];
    fa_euler_to_quat(phi, theta, psi, q);
    xs[FA_Q_Q] = q[0];
    xs[FA_Q_Q + 1] = q[1];
    xs[FA_Q_Q + 2] = q[2];
    xs[FA_Q_Q + 3] = q[3];
    fa_quat_to_euler(q, xs + FA_Q_E);
    fa_fmq_prior(xs, prm);
    xs[FA_Q_INIT] = 1.0;
}

/* fmq._round_half_even: Python's round() of a finite x >= 0 */
FA_FUNC double fa__round_half_even(double x)
{
    double r = fa_floor(x);
    double d = x - r;
    if (d > 0.5 || (d == 0.5 && r - 2.0 * fa_floor(0.5 * r) != 0.0))
        r += 1.0;
    return r;
}

/* fmq.fmq_gyro_for_bias: omega - b, through the delay line with mag_delay */
FA_FUNC void fa_fmq_gyro_for_bias(double *xs, const double *prm, double gx, double gy, double gz, double w[3])
{
    double wx = gx - xs[FA_Q_BG], wy = gy - xs[FA_Q_BG + 1], wz = gz - xs[FA_Q_BG + 2];
    double lagf, lag, head, n, j;
    int o;
    if (!(prm[FA_QP_MDELAY] > 0.0)) {
        w[0] = wx;
        w[1] = wy;
        w[2] = wz;
        return;
    }
    lagf = prm[FA_QP_MDELAY] / xs[FA_Q_DT];
    lag = lagf < FA_FMQ_MAX_LAG ? fa__round_half_even(lagf) : (double)FA_FMQ_MAX_LAG;
    head = xs[FA_Q_HHEAD];
    n = xs[FA_Q_HLEN];
    j = head + n;
    if (j >= FA_FMQ_HCAP)
        j -= FA_FMQ_HCAP;
    o = FA_Q_HIST + 3 * (int)j;
    xs[o] = wx;
    xs[o + 1] = wy;
    xs[o + 2] = wz;
    n += 1.0;
    if (n > lag + 1.0) {
        head += 1.0;
        if (head >= FA_FMQ_HCAP)
            head -= FA_FMQ_HCAP;
        n -= 1.0;
    }
    xs[FA_Q_HHEAD] = head;
    xs[FA_Q_HLEN] = n;
    o = FA_Q_HIST + 3 * (int)head;
    w[0] = xs[o];
    w[1] = xs[o + 1];
    w[2] = xs[o + 2];
}

/* fmq.fmq_mag_sample */
FA_FUNC void fa_fmq_mag_sample(double *xs, const double *prm, double gx, double gy, double gz, double mx, double my,
                               double mz, double dt, void *ctx)
{
    const fa_fmq_ctx *fc = (const fa_fmq_ctx *)ctx;
    xs[FA_Q_HAS_MRAW] = 1.0;
    xs[FA_Q_MRAW] = mx;
    xs[FA_Q_MRAW + 1] = my;
    xs[FA_Q_MRAW + 2] = mz;
    if (prm[FA_QP_HAS_ELL] != 0.0)
        fa_ellipsoid_update(fc->es, fc->eprm, gx, gy, gz, mx, my, mz, dt);
}

/* fmq.fmq_bias_usable */
FA_FUNC int fa_fmq_bias_usable(const double *bs, const double *prm)
{
    double v;
    if (bs[FA_B_HAS_P] == 0.0)
        return 0;
    v = prm[FA_QP_CONF2];
    return bs[FA_B_B] < v && bs[FA_B_B + 4] < v && bs[FA_B_B + 8] < v;
}

/* fmq.fmq_confident_part */
FA_FUNC void fa_fmq_confident_part(const double *bs, const double *prm, double bx, double by, double bz, double o[3])
{
    const double *B = bs + FA_B_B;
    double w[3], V[9], px = 0.0, py = 0.0, pz = 0.0;
    int k;
    if (bs[FA_B_HAS_P] == 0.0 || (!fa_fmq_bias_usable(bs, prm) && prm[FA_QP_BDIR] == 0.0)) {
        o[0] = o[1] = o[2] = 0.0;
        return;
    }
    if (fa_fmq_bias_usable(bs, prm)) {
        o[0] = bx;
        o[1] = by;
        o[2] = bz;
        return;
    }
    fa_sym3_eigh(B[0], B[1], B[2], B[4], B[5], B[8], w, V);
    for (k = 0; k < 3; k++) {
        if (w[k] < prm[FA_QP_CONF2]) {
            double c = V[k] * bx + V[3 + k] * by + V[6 + k] * bz;
            px += V[k] * c;
            py += V[3 + k] * c;
            pz += V[6 + k] * c;
        }
    }
    o[0] = px;
    o[1] = py;
    o[2] = pz;
}

/* fmq.fmq_floor_ramp */
FA_FUNC void fa_fmq_floor_ramp(const double *bs, const double *prm, double bx, double by, double bz, double o[3])
{
    double c[3], fl, n, k;
    fa_fmq_confident_part(bs, prm, bx, by, bz, c);
    fl = prm[FA_QP_FLOOR];
    n = fa_sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    if (n >= 2.0 * fl) {
        o[0] = c[0];
        o[1] = c[1];
        o[2] = c[2];
        return;
    }
    if (n <= fl) {
        o[0] = o[1] = o[2] = 0.0;
        return;
    }
    k = n / fl - 1.0;
    o[0] = c[0] * k;
    o[1] = c[1] * k;
    o[2] = c[2] * k;
}

/* fmq.fmq_hard_iron_step: the guard took or undid a hard-iron change: the ellipsoid fit afresh */
FA_FUNC int fa_fmq_hard_iron_step(double *xs, double *es, const double *prm, const double *eprm, int gst)
{
    if (!(prm[FA_QP_HISTEP] != 0.0 && (gst & FA_HARD_IRON_CHANGED)))
        return 0;
    if (prm[FA_QP_HAS_ELL] != 0.0)
        fa_ellipsoid_reset(es, eprm);
    xs[FA_Q_HI_STEPS] += 1.0;
    return 1;
}

/* fmq.fmq_bias_applied */
FA_FUNC void fa_fmq_bias_applied(double *xs, double *bs, const double *prm, const double *bprm, int gst, double bx,
                                 double by, double bz, void *ctx, double o[3])
{
    const fa_fmq_ctx *fc = (const fa_fmq_ctx *)ctx;
    const double *es = fc->es;
    fa_fmq_hard_iron_step(xs, fc->es, prm, fc->eprm, gst);
    if (xs[FA_Q_AT_REST] != 0.0 && xs[FA_Q_INIT] != 0.0 && prm[FA_QP_RHOLD] != 0.0) {
        o[0] = xs[FA_Q_APPLIED];
        o[1] = xs[FA_Q_APPLIED + 1];
        o[2] = xs[FA_Q_APPLIED + 2];
        return;
    }
    if (prm[FA_QP_HAS_ELL] != 0.0 && es[FA_E_HAS_C] != 0.0) {
        double cx = es[FA_E_C], cy = es[FA_E_C + 1], cz = es[FA_E_C + 2], d[3];
        fa_fmq_floor_ramp(bs, prm, bx - cx, by - cy, bz - cz, d);
        o[0] = cx + d[0];
        o[1] = cy + d[1];
        o[2] = cz + d[2];
    } else {
        fa_fmq_floor_ramp(bs, prm, bx, by, bz, o);
    }
    xs[FA_Q_APPLIED] = o[0];
    xs[FA_Q_APPLIED + 1] = o[1];
    xs[FA_Q_APPLIED + 2] = o[2];
}

/* P's lower triangle <- its upper one on the n x n block of a 6 x 6 row-major P (fmq._mirror on xs, or
 * on a work copy) */
FA_FUNC void fa__mirror6(double *P, int n)
{
    int i, j;
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++)
            P[6 * j + i] = P[6 * i + j];
}

/* fmq._mirror */
FA_FUNC void fa__mirror(double *xs, int n)
{
    fa__mirror6(xs + FA_Q_P, n);
}

/* q <- q (x) exp(d) normalised (fmq_predict, fmq_rest, _apply_rows) */
static void fa__fmq_turn(double *xs, double dx, double dy, double dz)
{
    double r[4], q[4], n;
    fa_quat_from_rotvec(dx, dy, dz, r);
    fa_quat_multiply(xs + FA_Q_Q, r, q);
    n = 1.0 / fa_sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    xs[FA_Q_Q] = q[0] * n;
    xs[FA_Q_Q + 1] = q[1] * n;
    xs[FA_Q_Q + 2] = q[2] * n;
    xs[FA_Q_Q + 3] = q[3] * n;
}

/* fmq._turn3: xs[o..o+2] <- E xs[o..o+2] */
static void fa__fmq_turn3(double *xs, int o, const double E[9])
{
    double f0 = xs[o], f1 = xs[o + 1], f2 = xs[o + 2];
    xs[o] = E[0] * f0 + E[1] * f1 + E[2] * f2;
    xs[o + 1] = E[3] * f0 + E[4] * f1 + E[5] * f2;
    xs[o + 2] = E[6] * f0 + E[7] * f1 + E[8] * f2;
}

/* fmq.fmq_lowpass: the accelerometer low-pass's one or two first-order stages; the last into l */
static void fa__fmq_lowpass(double *xs, const double *prm, double fb0, double fb1, double fb2, double dt, double l[3])
{
    int two = prm[FA_QP_AL2] != 0.0, o;
    if (xs[FA_Q_HAS_FN] == 0.0) {
        xs[FA_Q_HAS_FN] = 1.0;
        xs[FA_Q_FN] = fb0;
        xs[FA_Q_FN + 1] = fb1;
        xs[FA_Q_FN + 2] = fb2;
        if (two) {
            xs[FA_Q_FN2] = fb0;
            xs[FA_Q_FN2 + 1] = fb1;
            xs[FA_Q_FN2 + 2] = fb2;
        }
    } else {
        double a = dt / (prm[FA_QP_ALST] + dt);
        fa_lowpass3(xs + FA_Q_FN, a, fb0, fb1, fb2);
        if (two)
            fa_lowpass3(xs + FA_Q_FN2, a, xs[FA_Q_FN], xs[FA_Q_FN + 1], xs[FA_Q_FN + 2]);
    }
    o = two ? FA_Q_FN2 : FA_Q_FN;
    l[0] = xs[o];
    l[1] = xs[o + 1];
    l[2] = xs[o + 2];
}

/* fmq.fmq_predict on ns = prm[FA_QP_NS] error states: see fa_fmq_predict */
FA_FUNC double fa__fmq_predict_ns(double *xs, const double *prm, double gx, double gy, double gz, double dt, int ns)
{
    double wx, wy, wz, E[9], T[18], P[36], md, qg;
    int i, j;
    xs[FA_Q_HAS_GRAW] = 1.0;
    xs[FA_Q_GRAW] = gx;
    xs[FA_Q_GRAW + 1] = gy;
    xs[FA_Q_GRAW + 2] = gz;
    wx = gx - xs[FA_Q_BG];
    wy = gy - xs[FA_Q_BG + 1];
    wz = gz - xs[FA_Q_BG + 2];
    fa__fmq_turn(xs, wx * dt, wy * dt, wz * dt);
    xs[FA_Q_DT] = dt;
    fa_rotvec_exp_scalar(-wx * dt, -wy * dt, -wz * dt, E);
    if (xs[FA_Q_HAS_FN] != 0.0) { /* the accelerometer low-pass state turns with the body */
        fa__fmq_turn3(xs, FA_Q_FN, E);
        if (prm[FA_QP_AL2] != 0.0)
            fa__fmq_turn3(xs, FA_Q_FN2, E);
    }
    md = -dt;
    for (i = 0; i < 36; i++) /* a local copy of P (no aliasing with xs) */
        P[i] = xs[FA_Q_P + i];
    /* 1. T = Phi P, rows 0-2 only (its rows 3-5 would enter only the lower triangle) */
    for (i = 0; i < 3; i++) {
        for (j = 0; j < ns; j++) {
            double t = E[3 * i] * P[j] + E[3 * i + 1] * P[6 + j] + E[3 * i + 2] * P[12 + j];
            if (ns > 3)
                t = t + md * P[6 * (i + 3) + j];
            T[6 * i + j] = t;
        }
    }
    /* 2. P = T Phi^T on the upper triangle (j >= i): top-left dot products, top-right T's own,
     * bottom-right P's own (unchanged) */
    for (i = 0; i < 3; i++) {
        for (j = i; j < 3; j++) {
            double t = T[6 * i] * E[3 * j] + T[6 * i + 1] * E[3 * j + 1] + T[6 * i + 2] * E[3 * j + 2];
            if (ns > 3)
                t = t + T[6 * i + j + 3] * md;
            P[6 * i + j] = t;
        }
        for (j = 3; j < ns; j++)
            P[6 * i + j] = T[6 * i + j];
    }
    /* 3. + diag(sigma_g^2 I, sigma_b^2 I) dt */
    qg = prm[FA_QP_GN2] * dt;
    for (i = 0; i < 3; i++)
        P[7 * i] += qg;
    if (ns > 3) {
        double qb = prm[FA_QP_GBN2] * dt;
        for (i = 3; i < 6; i++)
            P[7 * i] += qb;
    }
    /* 4. the lower triangle mirrored */
    fa__mirror6(P, ns);
    for (i = 0; i < 36; i++)
        xs[FA_Q_P + i] = P[i];
    return dt;
}

/* fmq.fmq_predict: returns dt (the body with the state's size as a constant, as fa__apply_rows) */
FA_FUNC double fa_fmq_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt)
{
    if (prm[FA_QP_NS] > 3.0)
        return fa__fmq_predict_ns(xs, prm, gx, gy, gz, dt, 6);
    return fa__fmq_predict_ns(xs, prm, gx, gy, gz, dt, 3);
}

/* fmq.fmq_predict_no_gyro: returns dt */
FA_FUNC double fa_fmq_predict_no_gyro(double *xs, const double *prm, double dt)
{
    double v = 0.01 * dt;
    int i;
    (void)prm;
    for (i = 0; i < 3; i++)
        xs[FA_Q_P + 7 * i] += v;
    return dt;
}

/* fmq.fmq_gap: P back to its prior, the accelerometer low-pass restarted; returns dt */
FA_FUNC double fa_fmq_gap(double *xs, const double *prm, double dt)
{
    fa_fmq_prior(xs, prm);
    xs[FA_Q_HAS_FN] = 0.0;
    return dt;
}

/* fmq.fmq_rest */
FA_FUNC void fa_fmq_rest(double *xs, double *rs, const double *prm, const double *rprm, int a_ok, double aux,
                         double auy, double auz, double an)
{
    int has_g = xs[FA_Q_HAS_GRAW] != 0.0, was, at, i, l, m;
    double g[3], dt, r, dx[6], u[6];
    g[0] = xs[FA_Q_GRAW];
    g[1] = xs[FA_Q_GRAW + 1];
    g[2] = xs[FA_Q_GRAW + 2];
    xs[FA_Q_HAS_GRAW] = 0.0;
    was = xs[FA_Q_AT_REST] != 0.0;
    dt = xs[FA_Q_DT];
    at = fa_rest_update(rs, rprm, has_g, g[0], g[1], g[2], a_ok, aux * an, auy * an, auz * an, dt);
    xs[FA_Q_AT_REST] = at ? 1.0 : 0.0;
    if (!at) {
        if (was && prm[FA_QP_RBS2] > 0.0) {
            double v = prm[FA_QP_RBS2];
            int j;
            for (j = 3; j < 6; j++)
                if (xs[FA_Q_P + 7 * j] < v)
                    xs[FA_Q_P + 7 * j] = v;
        }
        return;
    }
    r = prm[FA_QP_RGN2] / dt;
    for (i = 0; i < 6; i++)
        dx[i] = 0.0;
    for (i = 0; i < 3; i++) {
        int j = 3 + i;
        double s, nu;
        for (l = 0; l < 6; l++) /* u = P e_j = column j, from the upper triangle */
            u[l] = l <= j ? xs[FA_Q_P + 6 * l + j] : xs[FA_Q_P + 6 * j + l];
        s = u[j] + r;
        nu = g[i] - (xs[FA_Q_BG + i] + dx[j]);
        for (l = 0; l < 6; l++) {
            double k = u[l] / s;
            dx[l] += k * nu;
            for (m = l; m < 6; m++) /* P -= k u^T on the upper triangle */
                xs[FA_Q_P + 6 * l + m] = xs[FA_Q_P + 6 * l + m] - k * u[m];
        }
    }
    fa__mirror(xs, 6);
    fa__fmq_turn(xs, dx[0], dx[1], dx[2]);
    xs[FA_Q_BG] = xs[FA_Q_BG] + dx[3];
    xs[FA_Q_BG + 1] = xs[FA_Q_BG + 1] + dx[4];
    xs[FA_Q_BG + 2] = xs[FA_Q_BG + 2] + dx[5];
}

/* fmq._apply_rows on ns = prm[FA_QP_NS] error states (3, or 6 with the gyro bias): see fa__apply_rows */
FA_FUNC int fa__apply_rows_ns(double *xs, const double *prm, const double *rows, int nrows, int na, int ns)
{
    int st = 0, lock = 0, fl, whole = 0, a, i, j, bad = 0;
    double dx[6], u[6], k[6], hP[6], r4[4], q[4], nq, P[36];
    /* P is worked on in a local copy (no aliasing with xs: the compiler keeps it in registers and
     * may use packed SSE2 arithmetic, which rounds like the scalar one; no contraction) */
    for (i = 0; i < 36; i++)
        P[i] = xs[FA_Q_P + i];
    for (i = 0; i < 6; i++)
        dx[i] = u[i] = k[i] = hP[i] = 0.0;
    if (ns > 3) {
        double big = 0.0;
        for (a = 0; a < nrows; a++) {
            double v = fa_fabs(rows[5 * a]);
            if (v > big)
                big = v;
        }
        lock = big > prm[FA_QP_BLOCK];
    }
    fl = ns > 3 && prm[FA_QP_HAS_REST] != 0.0;
    for (a = 0; a < nrows; a++) {
        double nu = rows[5 * a], h0 = rows[5 * a + 1], h1 = rows[5 * a + 2], h2 = rows[5 * a + 3], r = rows[5 * a + 4];
        double s, v;
        int joseph;
        if (!(r < INFINITY))
            continue; /* no information: k = 0 exactly */
        /* 1. u = P h from the upper triangle only, P[c][i] for P[i][c] (without the lock the lower
         * triangle is stale until the mirror after the last row) */
        u[0] = P[0] * h0 + P[1] * h1 + P[2] * h2;
        u[1] = P[1] * h0 + P[7] * h1 + P[8] * h2;
        u[2] = P[2] * h0 + P[8] * h1 + P[14] * h2;
        for (i = 3; i < ns; i++)
            u[i] = P[i] * h0 + P[6 + i] * h1 + P[12 + i] * h2;
        /* 2. innovation variance, gain, innovation */
        s = h0 * u[0] + h1 * u[1] + h2 * u[2] + r;
        v = nu - (h0 * dx[0] + h1 * dx[1] + h2 * dx[2]);
        for (i = 0; i < ns; i++)
            k[i] = u[i] / s;
        joseph = lock;
        if (!lock && fl && a >= na && P[35] < FA_FMQ_REST_FIELD_FLOOR2) {
            /* a field row with rest and a bias finer than the field can tell: zero bias gain too, the
             * lower triangle mirrored first (the accelerometer's rows updated only the upper one) */
            joseph = 1;
            if (!whole) {
                fa__mirror6(P, ns);
                whole = 1;
            }
        }
        if (joseph) {
            /* 3a. Joseph form: M = (I - k h^T) P in full, then P = M (I - k h^T)^T + r k k^T on the
             * upper triangle, mirrored at once (the next row's h^T P and M read whole rows) */
            for (i = 3; i < ns; i++)
                k[i] = 0.0;
            for (j = 0; j < ns; j++)
                hP[j] = h0 * P[j] + h1 * P[6 + j] + h2 * P[12 + j];
            for (i = 0; i < ns; i++)
                for (j = 0; j < ns; j++)
                    P[6 * i + j] = P[6 * i + j] - k[i] * hP[j];
            for (i = 0; i < ns; i++) {
                double mh = P[6 * i] * h0 + P[6 * i + 1] * h1 + P[6 * i + 2] * h2;
                double rk = r * k[i];
                for (j = i; j < ns; j++)
                    P[6 * i + j] = P[6 * i + j] - mh * k[j] + rk * k[j];
            }
            fa__mirror6(P, ns);
        } else {
            /* 3b. P -= k u^T on the upper triangle */
            for (i = 0; i < ns; i++)
                for (j = i; j < ns; j++)
                    P[6 * i + j] = P[6 * i + j] - k[i] * u[j];
        }
        /* 4. the correction */
        for (i = 0; i < ns; i++)
            dx[i] += k[i] * v;
    }
    /* 5. the lower triangle mirrored (with the lock a no-op: done after each row) */
    fa__mirror6(P, ns);
    for (i = 0; i < 36; i++)
        xs[FA_Q_P + i] = P[i];
    for (i = 0; i < ns; i++) {
        if (!(xs[FA_Q_P + 7 * i] > 0.0))
            bad = 1;
        for (j = 0; j < ns; j++)
            if (!isfinite(xs[FA_Q_P + 6 * i + j]))
                bad = 1;
    }
    if (bad) {
        fa_fmq_prior(xs, prm);
        st |= FA_COV_RESET;
    }
    if (!(isfinite(dx[0]) && isfinite(dx[1]) && isfinite(dx[2]) && isfinite(dx[3]) && isfinite(dx[4]) &&
          isfinite(dx[5])))
        return st | FA_COV_RESET; /* a correction that is not a number is dropped */
    fa_quat_from_rotvec(dx[0], dx[1], dx[2], r4);
    fa_quat_multiply(xs + FA_Q_Q, r4, q);
    nq = 1.0 / fa_sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    q[0] = q[0] * nq;
    q[1] = q[1] * nq;
    q[2] = q[2] * nq;
    q[3] = q[3] * nq;
    if (!(q[0] >= 0.0)) {
        q[0] = -q[0];
        q[1] = -q[1];
        q[2] = -q[2];
        q[3] = -q[3];
    }
    xs[FA_Q_Q] = q[0];
    xs[FA_Q_Q + 1] = q[1];
    xs[FA_Q_Q + 2] = q[2];
    xs[FA_Q_Q + 3] = q[3];
    if (ns > 3) {
        xs[FA_Q_BG] = xs[FA_Q_BG] + dx[3];
        xs[FA_Q_BG + 1] = xs[FA_Q_BG + 1] + dx[4];
        xs[FA_Q_BG + 2] = xs[FA_Q_BG + 2] + dx[5];
    }
    return st;
}

/* fmq._apply_rows: the sequential scalar updates; returns COV_RESET or 0.  Rows from na on are the
 * field's (na = nrows: none are).  The body is called with the state's size as a constant (6 or 3),
 * so that in the one-unit build gcc unrolls and vectorises its loops for that size: the same
 * operations in the same order, the same floats. */
FA_FUNC int fa__apply_rows(double *xs, const double *prm, const double *rows, int nrows, int na)
{
    if (prm[FA_QP_NS] > 3.0)
        return fa__apply_rows_ns(xs, prm, rows, nrows, na, 6);
    return fa__apply_rows_ns(xs, prm, rows, nrows, na, 3);
}

/* fmq.fmq_correct: returns the status bits */
/* fmq.fmq_open_attitude: P's attitude block to its prior P0, no cross terms with the gyro bias */
FA_RARE void fa_fmq_open_attitude(double *xs, const double *prm)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 6; j++) {
            xs[FA_Q_P + 6 * i + j] = 0.0;
            xs[FA_Q_P + 6 * j + i] = 0.0;
        }
    xs[FA_Q_P] = prm[FA_QP_P0];
    xs[FA_Q_P + 7] = prm[FA_QP_P0 + 1];
    xs[FA_Q_P + 14] = prm[FA_QP_P0 + 2];
}

/* fmq.fmq_anchor: q at (phi, theta, psi), P's attitude block to its prior, both 30 deg clocks at 0 */
static void fa__fmq_anchor(double *xs, const double *prm, double phi, double theta, double psi)
{
    double q[4];
    int i;
    fa_euler_to_quat(phi, theta, psi, q);
    for (i = 0; i < 4; i++)
        xs[FA_Q_Q + i] = q[i];
    fa_quat_to_euler(q, xs + FA_Q_E);
    fa_fmq_open_attitude(xs, prm);
    xs[FA_Q_TMAG] = 0.0;
    xs[FA_Q_TACC] = 0.0;
}

/* fmq.fmq_reanchor: the attitude from the field attitude of this sample, P's attitude block to its
 * prior (no cross terms), the gyro bias and its covariance kept */
FA_RARE void fa_fmq_reanchor(double *xs, const double *prm, int a_ok, double aux, double auy, double auz, double mx,
                             double my, double mz)
{
    double phi, theta, m[3];
    if (a_ok) {
        double au[3];
        au[0] = aux;
        au[1] = auy;
        au[2] = auz;
        fa_accel_tilt(au, &phi, &theta);
    } else {
        phi = xs[FA_Q_E];
        theta = xs[FA_Q_E + 1];
    }
    m[0] = mx;
    m[1] = my;
    m[2] = mz;
    fa__fmq_anchor(xs, prm, phi, theta, fa_tilt_yaw(phi, theta, m, prm[FA_QP_DECL]));
}

/* fmq.fmq_field_departures: |m|, and (en, ed) the norm's relative departure from the reference's
 * and the dip's against the gravity of the unit specific force up (rad) */
static double fa__fmq_field_departures(const double *prm, double mx, double my, double mz, const double up[3],
                                       double *en, double *ed)
{
    double mn = fa_sqrt(mx * mx + my * my + mz * mz);
    double c = (mx * -up[0] + my * -up[1] + mz * -up[2]) / mn;
    double dip = fa_asin(c < -1.0 ? -1.0 : (c > 1.0 ? 1.0 : c));
    *en = mn / prm[FA_QP_MGN] - 1.0;
    *ed = dip - prm[FA_QP_DIPREF];
    return mn;
}

/* fmq.fmq_tilt_reanchor: the low-passed specific force 60 deg off the attitude's gravity for
 * gate_timeout: roll and pitch from it, yaw from the field where it is a plausible Earth field
 * against the measured gravity, else q's yaw */
static void fa__fmq_tilt_reanchor(double *xs, const double *prm, double aux, double auy, double auz, int m_ok,
                                  double mx, double my, double mz)
{
    double phi, theta, psi = xs[FA_Q_E + 2], au[3];
    au[0] = aux;
    au[1] = auy;
    au[2] = auz;
    fa_accel_tilt(au, &phi, &theta);
    if (m_ok) {
        double en, ed;
        fa__fmq_field_departures(prm, mx, my, mz, au, &en, &ed);
        if (fa_fabs(en) <= prm[FA_QP_MNGATE] && fa_fabs(ed) <= prm[FA_QP_MDGATE]) {
            double m[3];
            m[0] = mx;
            m[1] = my;
            m[2] = mz;
            psi = fa_tilt_yaw(phi, theta, m, prm[FA_QP_DECL]);
        }
    }
    fa__fmq_anchor(xs, prm, phi, theta, psi);
}

/* fmq.fmq_bias_clock: the heading part of the field's low-passed innovation or the accelerometer's
 * low-passed innovation over bias_lock for BIAS_OPEN_TAUS tau_mag opens the bias variances to at
 * least bias_std0^2 */
static void fa__fmq_bias_clock(double *xs, const double *prm, const double *vm, const double *va, double dt)
{
    const double *e = xs + FA_Q_INNOV + 3, *ea = xs + FA_Q_INNOV;
    double x = (vm[1] * e[2] - vm[2] * e[1]) * va[0] + (vm[2] * e[0] - vm[0] * e[2]) * va[1] +
               (vm[0] * e[1] - vm[1] * e[0]) * va[2];
    double d = vm[0] * va[0] + vm[1] * va[1] + vm[2] * va[2], hh = 1.0 - d * d,
           t2 = ea[0] * ea[0] + ea[1] * ea[1] + ea[2] * ea[2], c = prm[FA_QP_BLOCK];
    int j, head = hh > 0.0 && x * x > c * c * hh;
    if (!(head || t2 > c * c)) {
        xs[FA_Q_BCLK] = 0.0;
        return;
    }
    xs[FA_Q_BCLK] += dt;
    if (xs[FA_Q_BCLK] > prm[FA_QP_BOPEN]) {
        xs[FA_Q_BCLK] = 0.0;
        for (j = 3; j < 6; j++)
            if (xs[FA_Q_P + 7 * j] < prm[FA_QP_VB0])
                xs[FA_Q_P + 7 * j] = prm[FA_QP_VB0];
    }
}

/* fmq.fmq_error_memory: e², the innovations' size or the earlier e² decayed at tau_mag's pace */
static void fa__fmq_error_memory(double *xs, const double *prm, double dt)
{
    double e2 = fa_innovation_variance(xs + FA_Q_INNOV, 1.0), tau = fa_sqrt(prm[FA_QP_TM2]);
    double d = tau / (tau + dt), m = xs[FA_Q_EMEM] * d * d;
    xs[FA_Q_EMEM] = e2 > m ? e2 : m;
}

/* fmq.fmq_innovations: the low-pass of the accelerometer's and the field's innovations apart */
static void fa__fmq_innovations(double *xs, const double *rows, int na, int nrows, double dt)
{
    double al = fa_innovation_alpha(dt);
    int k;
    for (k = 0; k < 2; k++) {
        int a0 = k ? na : 0, a1 = k ? nrows : na;
        if (a1 - a0 == 3)
            fa_lowpass3(xs + FA_Q_INNOV + 3 * k, al, rows[5 * a0], rows[5 * a0 + 5], rows[5 * a0 + 10]);
    }
}

FA_FUNC int fa_fmq_correct(double *xs, const double *bs, const double *prm, double dtc, int a_ok, double aux,
                           double auy, double auz, int m_ok, double mx, double my, double mz, double w2, void *ctx)
{
    const fa_fmq_ctx *fc = (const fa_fmq_ctx *)ctx;
    int st = 0, nrows = 0, na, i;
    double an = xs[FA_Q_ANORM], q[4], dt, rows[30], g2, va[3], Ha[3][3], grav, down[3], vm[3];
    (void)dtc;
    (void)w2;
    if (prm[FA_QP_HAS_REST] != 0.0)
        fa_fmq_rest(xs, fc->rs, prm, fc->rprm, a_ok, aux, auy, auz, an);
    for (i = 0; i < 4; i++)
        q[i] = xs[FA_Q_Q + i];
    dt = xs[FA_Q_DT];
    g2 = prm[FA_QP_GN2] / dt;
    down[0] = 0.0;
    down[1] = 0.0;
    down[2] = -1.0;
    fa_measurement_rows(q, down, va, Ha);
    grav = prm[FA_QP_GRAV];
    if (a_ok && prm[FA_QP_ALP] > 0.0) {
        double fb0 = aux * an, fb1 = auy * an, fb2 = auz * an, l[3];
        if (fa_fabs(an - grav) > prm[FA_QP_AGATE] * grav)
            st |= FA_ACC_NORM;
        fa__fmq_lowpass(xs, prm, fb0, fb1, fb2, dt, l);
        an = fa_sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
        aux = l[0] / an;
        auy = l[1] / an;
        auz = l[2] / an;
    }
    if (a_ok) {
        double e = (an - grav) / grav;
        if (fa_fabs(e) > prm[FA_QP_AGATE]) {
            st |= FA_ACC_DISTURBED;
            if (xs[FA_Q_HAS_FN] != 0.0)
                xs[FA_Q_HOLD] = prm[FA_QP_HOLDT];
        } else if (xs[FA_Q_HOLD] > 0.0) {
            xs[FA_Q_HOLD] -= dt;
            st |= FA_ACC_DISTURBED;
        } else {
            double t = e / prm[FA_QP_ASOFT];
            double r = prm[FA_QP_TA2] * g2 * (1.0 + t * t);
            double au[3], d0 = aux - va[0], d1 = auy - va[1], d2 = auz - va[2];
            double c2 = d0 * d0 + d1 * d1 + d2 * d2;
            au[0] = aux;
            au[1] = auy;
            au[2] = auz;
            /* gravity of g's norm 60 deg off the attitude (and, once so, still 30 deg off): the tilt
             * is not to be trusted */
            if (prm[FA_QP_RANC2] < INFINITY &&
                (c2 > FA_FMQ_TILT_REANCHOR_CHORD2 || (xs[FA_Q_TACC] > 0.0 && c2 > prm[FA_QP_RANC2]))) {
                st |= FA_DEGRADED;
                xs[FA_Q_TACC] += dt;
                if (xs[FA_Q_TACC] > prm[FA_QP_RGTO]) {
                    fa__fmq_tilt_reanchor(xs, prm, aux, auy, auz, m_ok, mx, my, mz);
                    return st | FA_GATE_REANCHOR;
                }
            } else {
                xs[FA_Q_TACC] = 0.0;
            }
            for (i = 0; i < 3; i++) {
                double *row = rows + 5 * nrows;
                row[0] = au[i] - va[i];
                row[1] = Ha[i][0];
                row[2] = Ha[i][1];
                row[3] = Ha[i][2];
                row[4] = r;
                nrows++;
            }
        }
    }
    na = nrows;
    if (m_ok) {
        double en, ed, mn = fa__fmq_field_departures(prm, mx, my, mz, va, &en, &ed);
        if (fa_fabs(en) > prm[FA_QP_MNGATE] || fa_fabs(ed) > prm[FA_QP_MDGATE]) {
            st |= FA_MAG_DISTURBED;
        } else {
            double tn = en / prm[FA_QP_MNSOFT], td = ed / prm[FA_QP_MDSOFT];
            double r = prm[FA_QP_TM2] * g2 * (1.0 + tn * tn + td * td);
            int hor = prm[FA_QP_HOR] != 0.0 ||
                      (prm[FA_QP_HUC] != 0.0 && prm[FA_QP_COMP] != 0.0 && !fa_fmq_bias_usable(bs, prm));
            double h[3], ref[3], hn, eh;
            if (hor) {
                fa_horizontal_of(mx, my, mz, a_ok, aux, auy, auz, va, h);
                ref[0] = prm[FA_QP_MGH];
                ref[1] = prm[FA_QP_MGH + 1];
                ref[2] = prm[FA_QP_MGH + 2];
            } else {
                h[0] = mx;
                h[1] = my;
                h[2] = mz;
                ref[0] = prm[FA_QP_MGU];
                ref[1] = prm[FA_QP_MGU + 1];
                ref[2] = prm[FA_QP_MGU + 2];
            }
            hn = fa_sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
            eh = hor ? hn / prm[FA_QP_MGHN] - 1.0 : 0.0;
            if (fa_fabs(eh) > prm[FA_QP_MNGATE]) {
                st |= FA_MAG_DISTURBED;
            } else if (hn > 1e-3 * mn) {
                double th = eh / prm[FA_QP_MNSOFT], Hm[3][3], z[3];
                r = r * (1.0 + th * th);
                fa_measurement_rows(q, ref, vm, Hm);
                z[0] = h[0] / hn;
                z[1] = h[1] / hn;
                z[2] = h[2] / hn;
                int use = 1;
                {
                    double d0 = z[0] - vm[0], d1 = z[1] - vm[1], d2 = z[2] - vm[2];
                    if (d0 * d0 + d1 * d1 + d2 * d2 > prm[FA_QP_RANC2]) {
                        st |= FA_DEGRADED; /* a plausible field 30 deg off the attitude: not to be trusted */
                        xs[FA_Q_TMAG] += dt;
                        if (fa_guard_probation(bs)) {
                            /* the bias filter has just re-anchored and not yet vouched for it */
                            st |= FA_MAG_GATED;
                            use = 0;
                        } else if (xs[FA_Q_TMAG] > prm[FA_QP_RGTO]) {
                            fa_fmq_reanchor(xs, prm, a_ok, aux, auy, auz, mx, my, mz);
                            return st | FA_GATE_REANCHOR;
                        }
                    } else {
                        xs[FA_Q_TMAG] = 0.0;
                    }
                }
                for (i = 0; i < (use ? 3 : 0); i++) {
                    double *row = rows + 5 * nrows;
                    row[0] = z[i] - vm[i];
                    row[1] = Hm[i][0];
                    row[2] = Hm[i][1];
                    row[3] = Hm[i][2];
                    row[4] = r;
                    nrows++;
                }
            } else {
                st |= FA_MAG_DEGENERATE;
            }
        }
    }
    if (nrows)
        fa__fmq_innovations(xs, rows, na, nrows, dt);
    if (nrows > na && prm[FA_QP_NS] > 3.0)
        fa__fmq_bias_clock(xs, prm, vm, va, dt);
    else
        xs[FA_Q_BCLK] = 0.0;
    fa__fmq_error_memory(xs, prm, dt);
    if (nrows)
        st |= fa__apply_rows(xs, prm, rows, nrows, na);
    fa_quat_to_euler(xs + FA_Q_Q, xs + FA_Q_E);
    return st;
}

/* fmq.FMQ_FRONT: where FMQ's vectors keep what the front-end reads, and its hooks */
static const fa_front fa_fmq_front = {FA_Q_INIT, FA_QP_GRAV, FA_QP_DECL, FA_Q_ANORM, fa_fmq_gyro_for_bias,
                                      fa_fmq_mag_sample, fa_fmq_bias_applied};
static const fa_parts fa_fmq_parts = {fa_lost_nothing, fa_fmq_init, fa_fmq_gap, fa_fmq_predict, fa_fmq_predict_no_gyro,
                                      fa_fmq_correct};

/* fmq.fmq_step: the front-end (fa_sample, filters.c) with FMQ's parts; returns the status bits */
FA_API FA_FLATTEN int fa_fmq_step(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                       const double *rprm, const double *bprm, double gx, double gy, double gz, double ax, double ay,
                       double az, double mx, double my, double mz, double dt)
{
    fa_fmq_ctx ctx;
    ctx.es = es;
    ctx.rs = rs;
    ctx.eprm = eprm;
    ctx.rprm = rprm;
    return fa_sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, &fa_fmq_parts, &fa_fmq_front, &ctx);
}

/* fmq.fmq_stds: sqrt(P_ii + e²), e² fmq_error_memory's */
static void fa__fmq_stds(const double *xs, double std[3])
{
    double e2 = xs[FA_Q_EMEM];
    int i;
    for (i = 0; i < 3; i++) {
        double v = xs[FA_Q_P + 7 * i];
        if (0.0 > v) /* Python's max(v, 0.0): v unless 0.0 > v (NaN and -0.0 kept) */
            v = 0.0;
        std[i] = fa_sqrt(v + e2);
    }
}

/* fmq.fmq_outputs: the 13 published numbers */
FA_API void fa_fmq_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    int i;
    for (i = 0; i < 3; i++)
        out[i] = xs[FA_Q_E + i];
    for (i = 0; i < 4; i++)
        out[3 + i] = xs[FA_Q_Q + i];
    if (prm[FA_QP_COMP] != 0.0) {
        out[7] = bs[3];
        out[8] = bs[4];
        out[9] = bs[5];
    } else {
        out[7] = out[8] = out[9] = 0.0;
    }
    fa__fmq_stds(xs, out + 10);
}

/* fmq_step then fmq_outputs on the 9 inputs u (the FMU's per-step call) */
FA_API FA_HOT int fa_fmq_step_out(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                           const double *rprm, const double *bprm, const double *u, double dt, double *out)
{
    int st = fa_fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8],
                         dt);
    fa_fmq_outputs(xs, bs, prm, out);
    return st;
}

/* fmq.fmq_run: fmq_step over n samples, filling the output arrays */
FA_API FA_HOT void fa_fmq_run(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                       const double *rprm, const double *bprm, int64_t n, const double *gyro, const double *acc,
                       const double *mag, const double *dts, double *euler, double *quat, int64_t *status,
                       double *bias, double *std)
{
    double out[FMQ_OUTPUT_SIZE];
    int64_t k;
    for (k = 0; k < n; k++) {
        const double *g = gyro + 3 * k, *a = acc + 3 * k, *m = mag + 3 * k;
        status[k] = fa_fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, g[0], g[1], g[2], a[0], a[1], a[2], m[0], m[1],
                                m[2], dts[k]);
        fa_fmq_outputs(xs, bs, prm, out);
        fa_store_outputs(out, k, euler, quat, bias, std);
    }
}
