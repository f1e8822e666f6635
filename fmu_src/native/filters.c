/* filters.c - the per-sample front-end and the Euler filters EKF, SR, CF (front.py, euler.py, ekf.py, sr.py, cf.py); part of the one-unit kernel (fieldahrs_kernel.c). */
#include <math.h>

#include "fieldahrs_kernel.h"

/* ------------------------------------------------------------------ front.py: the front-end */

/* front.sample_predict's result, what fa_sample_update needs of it (the Python's tuple, in its
 * order): the status, whether the sample is processed at all, whether the bias filter had a usable
 * rate, the gyro as used (NaN when stale), the bias filter's rate, dt, the step the method's gate
 * clocks advance by, |w|^2 of a usable gyro (else 0) */
typedef struct {
    int st, dt_ok, use_g;
    double g[3], w[3], dt, dtc, w2;
} fa_pending;

/* front.sample_predict: the prediction half of fa_sample: the stale-gyro test, the rate and dt
 * checks (an unusable dt: the sample ignored), the bias filter's prediction, the method's gap,
 * predict or hold; what fa_sample_update needs of it into *pd */
FA_FUNC void fa_sample_predict(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                               double gz, double dt, const fa_parts *pt, const fa_front *fe, fa_pending *pd)
{
    const double *h = prm + fe->head; /* gravity, acc_tol, dt_max, ranges (3), compensation, degenerate |m|^2 */
    int st, dt_ok, g_ok, use_g, comp, stale = 0;
    double w[3], dtc;
    if (fa_stale_gyro(bs, bprm, gx, gy, gz, dt, h[2])) { /* a stale rate is not used */
        gx = gy = gz = NAN;
        stale = FA_GYRO_STALE;
    }
    st = fa_check_rate(gx, gy, gz, dt, h[2], h[3], &dt_ok, &g_ok) | stale;
    comp = h[6] != 0.0;
    pd->dt = dt;
    if (!dt_ok) {
        if (comp)
            fa_bias_lose_track(bs);
        pt->lost(xs);
        pd->st = st | (xs[fe->init] != 0.0 ? 0 : FA_NOT_INITIALISED);
        pd->dt_ok = pd->use_g = 0;
        pd->g[0] = pd->g[1] = pd->g[2] = pd->w[0] = pd->w[1] = pd->w[2] = pd->dtc = pd->w2 = 0.0;
        return;
    }
    use_g = g_ok && !(st & FA_DT_GAP);
    w[0] = gx;
    w[1] = gy;
    w[2] = gz;
    if (comp) {
        if (fe->bias_rate) {
            w[0] = w[1] = w[2] = 0.0;
            if (use_g)
                fe->bias_rate(xs, prm, gx, gy, gz, w);
        }
        fa_bias_step_predict(bs, bprm, use_g, w[0], w[1], w[2], dt);
    }
    dtc = 0.0;
    if (xs[fe->init] != 0.0) {
        if (st & FA_DT_GAP)
            dtc = pt->gap(xs, prm, dt);
        else if (g_ok)
            dtc = pt->predict(xs, prm, gx, gy, gz, dt);
        else
            dtc = pt->hold(xs, prm, dt);
    }
    pd->st = st;
    pd->dt_ok = 1;
    pd->use_g = use_g;
    pd->g[0] = gx;
    pd->g[1] = gy;
    pd->g[2] = gz;
    pd->w[0] = w[0];
    pd->w[1] = w[1];
    pd->w[2] = w[2];
    pd->dtc = dtc;
    pd->w2 = g_ok ? fa_rate2(gx, gy, gz) : 0.0;
}

/* front.sample_update: the correction half of fa_sample after fa_sample_predict, whose result is
 * *pd: the plausibility test, the stale-field test, the field checks, the bias filter's update and
 * eq. (20), then the initialisation or the method's correct; returns the status bits */
FA_FUNC int fa_sample_update(double *xs, double *bs, const double *prm, const double *bprm, const fa_pending *pd,
                             double ax, double ay, double az, double mx, double my, double mz, const fa_parts *pt,
                             const fa_front *fe, void *ctx)
{
    const double *h = prm + fe->head;
    double gx = pd->g[0], gy = pd->g[1], gz = pd->g[2], dt = pd->dt, au[3], a_norm, cx, cy, cz;
    int st = pd->st, a_ok, m_ok, mc_ok, sf;
    if (!pd->dt_ok) /* an ignored sample: the fields are not looked at */
        return st;
    st |= fa_plausible(bs, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, h[2]); /* units and wiring */
    sf = fa_stale_fields(bs, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, h[2]);
    if (sf & 1) { /* a stale field is not used */
        ax = ay = az = NAN;
        st |= FA_ACC_STALE;
    }
    if (sf & 2) {
        mx = my = mz = NAN;
        st |= FA_MAG_STALE;
    }
    st |= fa_check_fields(ax, ay, az, mx, my, mz, h[0], h[1], h[4], h[5], &a_ok, au, &a_norm, &m_ok);
    if (a_ok && fe->anorm >= 0)
        xs[fe->anorm] = a_norm;
    /* magnetometer, bias compensated m = m~ - b_m (eq. 20) */
    mc_ok = m_ok;
    cx = mx;
    cy = my;
    cz = mz;
    if (h[6] != 0.0) {
        int gst;
        double b[3];
        if (fe->raw_field && pd->use_g && m_ok)
            fe->raw_field(xs, prm, gx, gy, gz, mx, my, mz, dt, ctx);
        gst = fa_bias_step_update(bs, bprm, m_ok, mx, my, mz, dt, pd->w[0], pd->w[1], pd->w[2], b);
        st |= gst;
        if (gst & (FA_MAG_GATED | FA_MAG_DISTURBED)) /* implausible to the bias filter: not used at all */
            mc_ok = m_ok = 0;
        if (m_ok) {
            double c[3];
            if (fe->applied)
                fe->applied(xs, bs, prm, bprm, gst, b[0], b[1], b[2], ctx, b);
            mc_ok = fa_compensate(mx, my, mz, b[0], b[1], b[2], h[7], c);
            cx = c[0];
            cy = c[1];
            cz = c[2];
            if (!mc_ok)
                st |= FA_MAG_DEGENERATE;
        }
    }
    if (xs[fe->init] == 0.0) {
        if (a_ok && mc_ok) {
            double phi, theta, m[3];
            fa_accel_tilt(au, &phi, &theta);
            m[0] = cx;
            m[1] = cy;
            m[2] = cz;
            pt->init(xs, prm, phi, theta, fa_tilt_yaw(phi, theta, m, prm[fe->decl]));
        } else {
            st |= FA_NOT_INITIALISED;
        }
        return st;
    }
    return st | pt->correct(xs, bs, prm, pd->dtc, a_ok, au[0], au[1], au[2], mc_ok, cx, cy, cz, pd->w2, ctx);
}

/* front.sample: one sample of a method on its flat vectors, the method's parts in pt, where its vectors keep what the front-end reads (and its optional hooks) in fe, and ctx passed
 * through to the parts that take it; returns the status bits.  As the Python, its two halves in
 * turn: fa_sample_predict (the bias filter's prediction, then the method's) and fa_sample_update
 * (the bias filter's update and eq. 20, then the method's correction).  In the one-unit build the
 * three are inlined (always_inline) into each method's step with its parts and fe as constants, so
 * that gcc calls (and inlines) them directly and drops the branches of the hooks a method has not. */
FA_FUNC int fa_sample(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                      double ax, double ay, double az, double mx, double my, double mz, double dt, const fa_parts *pt,
                      const fa_front *fe, void *ctx)
{
    fa_pending pending;
    fa_sample_predict(xs, bs, prm, bprm, gx, gy, gz, dt, pt, fe, &pending);
    return fa_sample_update(xs, bs, prm, bprm, &pending, ax, ay, az, mx, my, mz, pt, fe, ctx);
}

/* front.sample for EKF, SR, CF and NECF: in the compact build (the native FMU, whose binary must stay
 * small) one out-of-line copy of the front-end serves the four, FM and FMQ keep theirs inlined
 * (their speed is measured); elsewhere it is fa_sample inlined */
FA_OUTLINE_FUNC int fa_sample_shared(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                                     double gz, double ax, double ay, double az, double mx, double my, double mz,
                                     double dt, const fa_parts *pt, const fa_front *fe, void *ctx)
{
    return fa_sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, pt, fe, ctx);
}

/* front.sample's |w|² of a usable rate (the correction's timing variance) */
FA_FUNC double fa_rate2(double gx, double gy, double gz)
{
    return gx * gx + gy * gy + gz * gz;
}

/* front.lost_nothing */
FA_FUNC void fa_lost_nothing(double *xs)
{
    (void)xs;
}

/* front.sample_step_out: step on the 9 inputs u, then outputs */
FA_FUNC int fa_sample_step_out(fa_step_fn step, fa_outputs_fn outputs, double *xs, double *bs, const double *prm,
                               const double *bprm, const double *u, double dt, double *out)
{
    int st = step(xs, bs, prm, bprm, u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8], dt);
    outputs(xs, bs, prm, out);
    return st;
}

/* the 13 outputs of sample k into the run's arrays (euler, quat, bias, std: (n, 3), (n, 4), (n, 3), (n, 3)) */
FA_FUNC void fa_store_outputs(const double *out, int64_t k, double *euler, double *quat, double *bias, double *std)
{
    euler[3 * k] = out[0];
    euler[3 * k + 1] = out[1];
    euler[3 * k + 2] = out[2];
    quat[4 * k] = out[3];
    quat[4 * k + 1] = out[4];
    quat[4 * k + 2] = out[5];
    quat[4 * k + 3] = out[6];
    bias[3 * k] = out[7];
    bias[3 * k + 1] = out[8];
    bias[3 * k + 2] = out[9];
    std[3 * k] = out[10];
    std[3 * k + 1] = out[11];
    std[3 * k + 2] = out[12];
}

/* front.sample_run: step over n samples, the 13 outputs of each into the arrays */
FA_FUNC void fa_sample_run(fa_step_fn step, fa_outputs_fn outputs, double *xs, double *bs, const double *prm,
                           const double *bprm, int64_t n, const double *gyro, const double *acc, const double *mag,
                           const double *dts, double *euler, double *quat, int64_t *status, double *bias, double *std)
{
    double out[FM_OUTPUT_SIZE];
    int64_t k;
    for (k = 0; k < n; k++) {
        const double *g = gyro + 3 * k, *a = acc + 3 * k, *m = mag + 3 * k;
        status[k] = step(xs, bs, prm, bprm, g[0], g[1], g[2], a[0], a[1], a[2], m[0], m[1], m[2], dts[k]);
        outputs(xs, bs, prm, out);
        fa_store_outputs(out, k, euler, quat, bias, std);
    }
}

/* ------------------------------------------------------------------ rotation.py, gating.py */

/* rotation.dcm_entries: the nine entries (row major) of R = Rz(psi)Ry(theta)Rx(phi), eq. (13) */
FA_FUNC void fa_dcm_entries(double sf, double cf, double st, double ct, double sp, double cp, double e[9])
{
    e[0] = ct * cp;
    e[1] = sf * st * cp - cf * sp;
    e[2] = cf * st * cp + sf * sp;
    e[3] = ct * sp;
    e[4] = sf * st * sp + cf * cp;
    e[5] = cf * st * sp - sf * cp;
    e[6] = -st;
    e[7] = sf * ct;
    e[8] = cf * ct;
}

/* gating.rows_nis (its local pu: P h) */
static void fa__pu(const double P[6], double h0, double h1, double h2, double u[3])
{
    u[0] = P[0] * h0 + P[1] * h1 + P[2] * h2;
    u[1] = P[1] * h0 + P[3] * h1 + P[4] * h2;
    u[2] = P[2] * h0 + P[4] * h1 + P[5] * h2;
}

/* gating.rows_nis: nu^T S^-1 nu of 1-3 rows (nu, H0, H1, H2, r), S = H P H^T + diag(r_j + extra) */
FA_FUNC double fa_rows_nis(const double P[6], const double (*rows)[5], int n, double extra)
{
    double u[3], v[3], w[3], s00, s01, s11, S[6];
    const double *ra = rows[0], *rb, *rc;
    fa__pu(P, ra[1], ra[2], ra[3], u);
    s00 = ra[1] * u[0] + ra[2] * u[1] + ra[3] * u[2] + ra[4] + extra;
    if (n == 1)
        return ra[0] * ra[0] / s00;
    rb = rows[1];
    fa__pu(P, rb[1], rb[2], rb[3], v);
    s01 = ra[1] * v[0] + ra[2] * v[1] + ra[3] * v[2];
    s11 = rb[1] * v[0] + rb[2] * v[1] + rb[3] * v[2] + rb[4] + extra;
    if (n == 2)
        return (s11 * ra[0] * ra[0] - 2.0 * s01 * ra[0] * rb[0] + s00 * rb[0] * rb[0]) / (s00 * s11 - s01 * s01);
    rc = rows[2];
    fa__pu(P, rc[1], rc[2], rc[3], w);
    S[0] = s00;
    S[1] = s01;
    S[2] = ra[1] * w[0] + ra[2] * w[1] + ra[3] * w[2];
    S[3] = s11;
    S[4] = rb[1] * w[0] + rb[2] * w[1] + rb[3] * w[2];
    S[5] = rc[1] * w[0] + rc[2] * w[1] + rc[3] * w[2] + rc[4] + extra;
    return fa_nis3(S, ra[0], rb[0], rc[0]);
}

/* ------------------------------------------------------------------ euler.py: the Euler filters' parts */

/* euler.sequential_update: eqs. (43)-(45), one scalar row at a time */
FA_FUNC void fa_sequential_update(const double x[3], const double P[6], const double (*rows)[5], int nrows,
                                  double xo[3], double Po[6])
{
    double p00 = P[0], p01 = P[1], p02 = P[2], p11 = P[3], p12 = P[4], p22 = P[5];
    double d0 = 0.0, d1 = 0.0, d2 = 0.0;
    int j;
    for (j = 0; j < nrows; j++) {
        double nu = rows[j][0], h0 = rows[j][1], h1 = rows[j][2], h2 = rows[j][3], r = rows[j][4];
        double u0 = p00 * h0 + p01 * h1 + p02 * h2;
        double u1 = p01 * h0 + p11 * h1 + p12 * h2;
        double u2 = p02 * h0 + p12 * h1 + p22 * h2;
        double s = h0 * u0 + h1 * u1 + h2 * u2 + r;
        double inv = 1.0 / s;
        double v = (nu - h0 * d0 - h1 * d1 - h2 * d2) * inv;
        double k0, k1, k2;
        d0 += u0 * v;
        d1 += u1 * v;
        d2 += u2 * v;
        k0 = u0 * inv;
        k1 = u1 * inv;
        k2 = u2 * inv;
        p00 -= k0 * u0;
        p01 -= k0 * u1;
        p02 -= k0 * u2;
        p11 -= k1 * u1;
        p12 -= k1 * u2;
        p22 -= k2 * u2;
    }
    xo[0] = x[0] + d0;
    xo[1] = x[1] + d1;
    xo[2] = x[2] + d2;
    Po[0] = p00;
    Po[1] = p01;
    Po[2] = p02;
    Po[3] = p11;
    Po[4] = p12;
    Po[5] = p22;
}

/* euler.euler_lost */
FA_FUNC void fa_euler_lost(double *xs)
{
    xs[FA_FM_TACC] = xs[FA_FM_TMAG] = FA_LOST;
}

/* euler.euler_init */
FA_FUNC void fa_euler_init(double *xs, const double *prm, double phi, double theta, double psi)
{
    fa_initial_state(phi, theta, psi, xs);
    fa_prior_covariance(prm + FA_FM_P0, xs + FA_FM_PP);
    xs[FA_FM_INIT] = 1.0;
}

/* euler.euler_gap */
FA_FUNC double fa_euler_gap(double *xs, const double *prm, double dt)
{
    fa_prior_covariance(prm + FA_FM_P0, xs + FA_FM_PP);
    xs[FA_FM_TACC] = xs[FA_FM_TMAG] = 0.0;
    return dt;
}

/* euler.euler_predict (sincos: libm's sin and cos when libm, else fa_sincos) */
FA_FUNC double fa_euler_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt, int libm)
{
    double x[3], P[6], xo[3], Po[6], sf, cf, st, ct;
    int i;
    for (i = 0; i < 3; i++)
        x[i] = xs[i];
    for (i = 0; i < 6; i++)
        P[i] = xs[FA_FM_PP + i];
    if (libm) {
        fa_sincos(x[0], &sf, &cf);
        fa_sincos(x[1], &st, &ct);
    } else {
        fa_sincos2(x[0], x[1], &sf, &cf, &st, &ct);
    }
    fa_predict_trig(x, P, prm + FA_FM_Q, gx, gy, gz, dt, sf, cf, st, ct, xo, Po);
    for (i = 0; i < 3; i++)
        xs[i] = xo[i];
    for (i = 0; i < 6; i++)
        xs[FA_FM_PP + i] = Po[i];
    return dt;
}

/* euler.libm_predict */
FA_FUNC double fa_libm_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt)
{
    return fa_euler_predict(xs, prm, gx, gy, gz, dt, 1);
}

/* euler.euler_hold */
FA_FUNC double fa_euler_hold(double *xs, const double *prm, double dt)
{
    double P[6];
    int i;
    for (i = 0; i < 6; i++)
        P[i] = xs[FA_FM_PP + i];
    fa_hold_covariance(P, prm + FA_FM_Q, prm[FA_FM_QN], dt, xs + FA_FM_PP);
    return dt;
}

/* euler.euler_outputs */
/* euler.attitude_outputs: roll, pitch, yaw, their quaternion, the bias estimate (zeros without) */
FA_FUNC void fa_attitude_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    double q[4];
    out[0] = xs[0];
    out[1] = xs[1];
    out[2] = xs[2];
    fa_euler_to_quat_trig(xs[0], xs[1], xs[2], q);
    out[3] = q[0];
    out[4] = q[1];
    out[5] = q[2];
    out[6] = q[3];
    if (prm[FA_FM_COMP] != 0.0) {
        out[7] = bs[3];
        out[8] = bs[4];
        out[9] = bs[5];
    } else {
        out[7] = out[8] = out[9] = 0.0;
    }
}

/* euler.bias_yaw_variance: w^T B w / |m_h|^2, w = R^T e_perp, the yaw variance the bias estimate's
 * uncertainty B adds (0 without compensation, before B exists, at a magnetic pole) */
FA_FUNC double fa_bias_yaw_variance(const double *xs, const double *bs, const double *prm)
{
    const double *B = bs + FA_B_B;
    double hn = prm[FA_FM_MGU], he = prm[FA_FM_MGU + 1], h2, h, en, ee, sf, cf, st, ct, sp, cp, r[9], w0, w1, w2, q;
    if (prm[FA_FM_COMP] == 0.0 || bs[FA_B_HAS_P] == 0.0)
        return 0.0;
    h2 = hn * hn + he * he;
    if (!(h2 > 0.0))
        return 0.0;
    h = fa_sqrt(h2);
    en = -he / h;
    ee = hn / h;
    fa_sincos(xs[0], &sf, &cf);
    fa_sincos(xs[1], &st, &ct);
    fa_sincos(xs[2], &sp, &cp);
    fa_dcm_entries(sf, cf, st, ct, sp, cp, r);
    w0 = r[0] * en + r[3] * ee;
    w1 = r[1] * en + r[4] * ee;
    w2 = r[2] * en + r[5] * ee;
    q = w0 * (B[0] * w0 + B[1] * w1 + B[2] * w2) + w1 * (B[3] * w0 + B[4] * w1 + B[5] * w2) +
        w2 * (B[6] * w0 + B[7] * w1 + B[8] * w2);
    return q / (prm[FA_FM_MG2] * h2);
}

/* euler.euler_std, then euler.euler_outputs */
FA_FUNC void fa_euler_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    const double *u = prm + FA_FM_MGU;
    double vy = xs[8] + fa_bias_yaw_variance(xs, bs, prm);
    double e2 = fa_innovation_variance(xs + FA_FM_INNOV, prm[FA_FM_HOR] != 0.0 ? 1.0 : u[0] * u[0] + u[1] * u[1]);
    fa_attitude_outputs(xs, bs, prm, out);
    /* Python's max(v, 0.0): v unless 0.0 > v (NaN stays NaN, -0.0 stays -0.0) */
    out[10] = fa_sqrt((0.0 > xs[3] ? 0.0 : xs[3]) + e2);
    out[11] = fa_sqrt((0.0 > xs[6] ? 0.0 : xs[6]) + e2);
    out[12] = fa_sqrt((0.0 > vy ? 0.0 : vy) + e2);
}

/* euler.measured_attitude: the field attitude; *has_tilt, *has_yaw tell which angles exist */
FA_FUNC void fa_measured_attitude(const double x[3], int a_ok, double aux, double auy, double auz, int m_ok, double mx,
                                  double my, double mz, double declination, int *has_tilt, double *phi,
                                  double *theta, int *has_yaw, double *psi)
{
    *has_tilt = a_ok;
    *has_yaw = m_ok;
    *phi = *theta = *psi = 0.0;
    if (a_ok) {
        double au[3];
        au[0] = aux;
        au[1] = auy;
        au[2] = auz;
        fa_accel_tilt(au, phi, theta);
    }
    if (m_ok) {
        double m[3];
        m[0] = mx;
        m[1] = my;
        m[2] = mz;
        *psi = fa_tilt_yaw(a_ok ? *phi : x[0], a_ok ? *theta : x[1], m, declination);
    }
}

/* tilt_rows + yaw_rows */
static void fa__all_rows(const double (*tilt)[5], int nt, const double (*yaw)[5], int ny, double rows[3][5], int *n)
{
    int j, i;
    for (j = 0; j < nt; j++)
        for (i = 0; i < 5; i++)
            rows[j][i] = tilt[j][i];
    for (j = 0; j < ny; j++)
        for (i = 0; i < 5; i++)
            rows[nt + j][i] = yaw[j][i];
    *n = nt + ny;
}

/* euler.gated_rows: the kept rows into rows (*n of them); returns the status bits */
FA_FUNC int fa_gated_rows(double *xs, const double *bs, const double *prm, double dt, double w2,
                          const double (*tilt)[5], int nt, const double (*yaw)[5], int ny, double rows[3][5], int *n)
{
    int st = 0, expired = 0, g, j, i;
    double vbm = 0.0, vsync, P[6];
    *n = 0;
    if (prm[FA_EKF_GB1] == INFINITY) {
        fa__all_rows(tilt, nt, yaw, ny, rows, n);
        return 0;
    }
    if (prm[FA_FM_COMP] != 0.0 && bs[FA_B_HAS_P] != 0.0)
        vbm = fa_bias_variance(bs) / prm[FA_FM_MG2];
    vsync = prm[FA_FM_GSY] * w2; /* the field's turn over the timing uncertainty */
    for (i = 0; i < 6; i++)
        P[i] = xs[FA_FM_PP + i];
    for (g = 0; g < 2; g++) {
        const double (*gr)[5] = g == 0 ? tilt : yaw;
        int ng = g == 0 ? nt : ny, c = g == 0 ? FA_FM_TACC : FA_FM_TMAG;
        double extra = g == 0 ? vbm : vbm + vsync, bound, e2 = 0.0, r;
        if (ng == 0)
            continue;
        bound = ng == 1 ? prm[FA_EKF_GB1] : (ng == 2 ? prm[FA_EKF_GB2] : prm[FA_FM_GCHI]);
        r = gr[0][4]; /* |nu|^2 and the smallest r_j, for fa_gate_clear */
        for (j = 0; j < ng; j++) {
            e2 += gr[j][0] * gr[j][0];
            if (gr[j][4] < r)
                r = gr[j][4];
        }
        if (fa_gate_clear(e2, r + extra, bound) || fa_rows_nis(P, gr, ng, extra) <= bound) {
            for (j = 0; j < ng; j++)
                for (i = 0; i < 5; i++)
                    rows[*n + j][i] = gr[j][i];
            *n += ng;
            xs[c] = 0.0;
        } else {
            st |= g == 0 ? FA_ACC_GATED : FA_MAG_GATED;
            xs[c] += dt;
            expired = expired || xs[c] > prm[FA_FM_GTO];
        }
    }
    if (expired) {
        fa_prior_covariance(prm + FA_FM_P0, xs + FA_FM_PP);
        xs[FA_FM_TACC] = xs[FA_FM_TMAG] = 0.0;
        fa__all_rows(tilt, nt, yaw, ny, rows, n);
        return FA_GATE_REANCHOR;
    }
    return st;
}

/* euler.euler_update: gated rows, sequential update (rows kept for K), finish; returns status bits */
FA_FUNC int fa_euler_update(double *xs, const double *bs, const double *prm, double dt, double w2,
                            const double (*tilt)[5], int nt, const double (*yaw)[5], int ny)
{
    double rows[3][5], x[3], P[6], xo[3], Po[6];
    int n, st, st2, i;
    st = fa_gated_rows(xs, bs, prm, dt, w2, tilt, nt, yaw, ny, rows, &n);
    for (i = 0; i < 3; i++)
        x[i] = xs[i];
    for (i = 0; i < 6; i++)
        P[i] = xs[FA_FM_PP + i];
    if (n == 0) {
        st2 = fa_finish(x, P, x, 0, prm + FA_FM_P0, xo, Po);
    } else {
        double xn[3], Pn[6];
        fa__keep_rows(xs, P, (const double (*)[5])rows, n);
        fa_sequential_update(x, P, (const double (*)[5])rows, n, xn, Pn);
        st2 = fa_finish(xn, Pn, x, 1, prm + FA_FM_P0, xo, Po);
    }
    for (i = 0; i < 3; i++)
        xs[i] = xo[i];
    for (i = 0; i < 6; i++)
        xs[FA_FM_PP + i] = Po[i];
    return st | st2;
}

static void fa__row(double r[5], double nu, double h0, double h1, double h2, double var)
{
    r[0] = nu;
    r[1] = h0;
    r[2] = h1;
    r[3] = h2;
    r[4] = var;
}

/* ------------------------------------------------------------------ ekf.py */

/* ekf.ekf_correct */
FA_FUNC int fa_ekf_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                           double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                           void *ctx)
{
    (void)ctx;
    double x[3], phi, theta, psi, tilt[2][5], yaw[1][5];
    int ht, hy;
    x[0] = xs[0];
    x[1] = xs[1];
    x[2] = xs[2];
    fa_measured_attitude(x, a_ok, aux, auy, auz, m_ok, mx, my, mz, prm[FA_FM_DECL], &ht, &phi, &theta, &hy, &psi);
    if (ht) {
        fa__row(tilt[0], fa_wrap_angle(phi - x[0]), 1.0, 0.0, 0.0, prm[FA_EKF_R]);
        fa__row(tilt[1], theta - x[1], 0.0, 1.0, 0.0, prm[FA_EKF_R + 1]);
    }
    if (hy)
        fa__row(yaw[0], fa_wrap_angle(psi - x[2]), 0.0, 0.0, 1.0, prm[FA_EKF_R + 2]);
    return fa_euler_update(xs, bs, prm, dt, w2, (const double (*)[5])tilt, ht ? 2 : 0, (const double (*)[5])yaw,
                           hy ? 1 : 0);
}

static const fa_parts fa_ekf_parts = {fa_euler_lost, fa_euler_init, fa_euler_gap, fa_libm_predict, fa_euler_hold,
                                      fa_ekf_correct};

FA_API int fa_ekf_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                       double ax, double ay, double az, double mx, double my, double mz, double dt)
{
    return fa_sample_shared(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, &fa_ekf_parts, &fa_plain_front,
                            0);
}

FA_API void fa_ekf_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    fa_euler_outputs(xs, bs, prm, out);
}

FA_API int fa_ekf_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                           double *out)
{
    return fa_sample_step_out(fa_ekf_step, fa_euler_outputs, xs, bs, prm, bprm, u, dt, out);
}

FA_API void fa_ekf_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                       const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                       int64_t *status, double *bias, double *std)
{
    fa_sample_run(fa_ekf_step, fa_euler_outputs, xs, bs, prm, bprm, n, gyro, acc, mag, dts, euler, quat, status, bias,
                  std);
}

/* ------------------------------------------------------------------ sr.py */

/* sr._dcm: R of eq. (13) with libm's sin and cos */
static void fa__sr_dcm(double phi, double theta, double psi, double e[9])
{
    double sf, cf, st, ct, sp, cp;
    fa_sincos3(phi, theta, psi, &sf, &cf, &st, &ct, &sp, &cp);
    fa_dcm_entries(sf, cf, st, ct, sp, cp, e);
}

/* sr.sine_rotation_vector: s = vex((D - D^T)/2), D = R(x_pred)^T R(x_meas) */
FA_FUNC void fa_sine_rotation_vector(const double xp[3], const double xm[3], double s[3])
{
    double A[9], B[9];
    fa__sr_dcm(xp[0], xp[1], xp[2], A);
    fa__sr_dcm(xm[0], xm[1], xm[2], B);
#define FA__D(i, j) (A[(i)] * B[(j)] + A[3 + (i)] * B[3 + (j)] + A[6 + (i)] * B[6 + (j)])
    s[0] = 0.5 * (FA__D(2, 1) - FA__D(1, 2));
    s[1] = 0.5 * (FA__D(0, 2) - FA__D(2, 0));
    s[2] = 0.5 * (FA__D(1, 0) - FA__D(0, 1));
#undef FA__D
}

/* sr.sr_correct */
FA_FUNC int fa_sr_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                          double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                          void *ctx)
{
    (void)ctx;
    double x[3], xm[3], s[3], nu[3], Fe[5], phi, theta, psi, tilt[2][5], yaw[1][5];
    int ht, hy;
    x[0] = xs[0];
    x[1] = xs[1];
    x[2] = xs[2];
    fa_measured_attitude(x, a_ok, aux, auy, auz, m_ok, mx, my, mz, prm[FA_FM_DECL], &ht, &phi, &theta, &hy, &psi);
    if (!ht && !hy)
        return fa_euler_update(xs, bs, prm, dt, w2, (const double (*)[5])tilt, 0, (const double (*)[5])yaw, 0);
    xm[0] = ht ? phi : x[0];
    xm[1] = ht ? theta : x[1];
    xm[2] = hy ? psi : x[2];
    fa_sine_rotation_vector(x, xm, s);
    /* nu = W(x-) s  (W of eq. 3: the kinematics applied to s) */
    double sf, cf, st, ct;
    fa_sincos2(x[0], x[1], &sf, &cf, &st, &ct);
    fa_kinematics(sf, cf, st, ct, s[0], s[1], s[2], nu, Fe);
    if (ht) {
        fa__row(tilt[0], nu[0], 1.0, 0.0, 0.0, prm[FA_EKF_R]);
        fa__row(tilt[1], nu[1], 0.0, 1.0, 0.0, prm[FA_EKF_R + 1]);
    }
    if (hy)
        fa__row(yaw[0], nu[2], 0.0, 0.0, 1.0, prm[FA_EKF_R + 2]);
    return fa_euler_update(xs, bs, prm, dt, w2, (const double (*)[5])tilt, ht ? 2 : 0, (const double (*)[5])yaw,
                           hy ? 1 : 0);
}

static const fa_parts fa_sr_parts = {fa_euler_lost, fa_euler_init, fa_euler_gap, fa_libm_predict, fa_euler_hold,
                                     fa_sr_correct};

FA_API int fa_sr_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                      double ax, double ay, double az, double mx, double my, double mz, double dt)
{
    return fa_sample_shared(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, &fa_sr_parts, &fa_plain_front,
                            0);
}

FA_API void fa_sr_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    fa_euler_outputs(xs, bs, prm, out);
}

FA_API int fa_sr_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                          double *out)
{
    return fa_sample_step_out(fa_sr_step, fa_euler_outputs, xs, bs, prm, bprm, u, dt, out);
}

FA_API void fa_sr_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                      const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                      int64_t *status, double *bias, double *std)
{
    fa_sample_run(fa_sr_step, fa_euler_outputs, xs, bs, prm, bprm, n, gyro, acc, mag, dts, euler, quat, status, bias,
                  std);
}

/* ------------------------------------------------------------------ cf.py */

/* cf.cf_gap */
FA_FUNC double fa_cf_gap(double *xs, const double *prm, double dt)
{
    (void)prm;
    xs[FA_CF_ALPHA] = 1.0;
    return dt;
}

/* cf.cf_predict: eq. (3) with libm's sin and cos (euler.f), eq. (9); alpha = dt / (tau + dt) */
FA_FUNC double fa_cf_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt)
{
    double phi = xs[0], theta = xs[1], psi = xs[2], d[3], Fe[5];
    double sf, cf, st, ct;
    fa_sincos2(phi, theta, &sf, &cf, &st, &ct);
    fa_kinematics(sf, cf, st, ct, gx, gy, gz, d, Fe);
    xs[0] = phi + d[0] * dt;
    xs[1] = theta + d[1] * dt;
    xs[2] = psi + d[2] * dt;
    xs[FA_CF_ALPHA] = dt / (prm[FA_CF_TAU] + dt);
    return dt;
}

/* cf.cf_hold */
FA_FUNC double fa_cf_hold(double *xs, const double *prm, double dt)
{
    xs[FA_CF_ALPHA] = dt / (prm[FA_CF_TAU] + dt);
    return dt;
}

/* cf.cf_correct */
FA_FUNC int fa_cf_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                          double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                          void *ctx)
{
    (void)ctx;
    double x[3], xn[3], P[6], xo[3], Po[6], phi_m, theta_m, psi_m, a, phi, theta, psi;
    int ht, hy, st, i;
    (void)bs;
    (void)dt;
    (void)w2;
    x[0] = xs[0];
    x[1] = xs[1];
    x[2] = xs[2];
    fa_measured_attitude(x, a_ok, aux, auy, auz, m_ok, mx, my, mz, prm[FA_FM_DECL], &ht, &phi_m, &theta_m, &hy,
                         &psi_m);
    a = xs[FA_CF_ALPHA];
    phi = x[0];
    theta = x[1];
    psi = x[2];
    if (ht) {
        phi += a * fa_wrap_angle(phi_m - phi);
        theta += a * (theta_m - theta);
    }
    if (hy)
        psi += a * fa_wrap_angle(psi_m - psi);
    xn[0] = phi;
    xn[1] = theta;
    xn[2] = psi;
    for (i = 0; i < 6; i++)
        P[i] = xs[FA_FM_PP + i];
    st = fa_finish(xn, P, x, 0, prm + FA_FM_P0, xo, Po);
    for (i = 0; i < 3; i++)
        xs[i] = xo[i];
    for (i = 0; i < 6; i++)
        xs[FA_FM_PP + i] = Po[i];
    return st;
}

static const fa_parts fa_cf_parts = {fa_lost_nothing, fa_euler_init, fa_cf_gap, fa_cf_predict, fa_cf_hold,
                                     fa_cf_correct};

FA_API int fa_cf_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                      double ax, double ay, double az, double mx, double my, double mz, double dt)
{
    return fa_sample_shared(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, &fa_cf_parts, &fa_plain_front,
                            0);
}

/* cf.cf_outputs: the standard deviations 0 (no covariance) */
FA_API void fa_cf_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    fa_attitude_outputs(xs, bs, prm, out);
    out[10] = out[11] = out[12] = 0.0;
}

FA_API int fa_cf_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                          double *out)
{
    return fa_sample_step_out(fa_cf_step, fa_cf_outputs, xs, bs, prm, bprm, u, dt, out);
}

FA_API void fa_cf_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                      const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                      int64_t *status, double *bias, double *std)
{
    fa_sample_run(fa_cf_step, fa_cf_outputs, xs, bs, prm, bprm, n, gyro, acc, mag, dts, euler, quat, status, bias, std);
}
