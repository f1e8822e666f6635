/* fm.py: the FM (field measurement) method, Ko et al. 2019 §3: measurement model eqs. (21)-(42),
 * horizontal option eqs. (46)-(49), correction eqs. (43)-(45), one whole sample (fm_step). */
#include <math.h>

#include "fieldahrs_kernel.h"

/* fm.acc_model: eq. (22) a^u = R^T (0, 0, -1)^T and its Jacobian rows, eqs. (31)-(33) */
FA_FUNC void fa_acc_model(double sf, double cf, double st, double ct, double ha[3], double Ha[3][3])
{
    ha[0] = st;
    ha[1] = -sf * ct;
    ha[2] = -cf * ct;
    Ha[0][0] = 0.0; /* eq. (31) */
    Ha[0][1] = ct;
    Ha[0][2] = 0.0;
    Ha[1][0] = -cf * ct; /* eq. (32) */
    Ha[1][1] = sf * st;
    Ha[1][2] = 0.0;
    Ha[2][0] = sf * ct; /* eq. (33) */
    Ha[2][1] = cf * st;
    Ha[2][2] = 0.0;
}

/* fm.mag_model: eqs. (26)-(28) m^u = R^T m_g^u for a unit reference (eq. 25, or eq. 49's
 * horizontal one) and its Jacobian, eqs. (34)-(42) */
FA_FUNC void fa_mag_model(double sf, double cf, double st, double ct, double sp, double cp, double mgx, double mgy,
                  double mgz, double hm[3], double Hm[3][3])
{
    double ss = sf * st;
    double cs = cf * st;
    double r1x = ss * cp - cf * sp, r1y = ss * sp + cf * cp;
    double r2x = cs * cp + sf * sp, r2y = cs * sp - sf * cp;
    hm[0] = ct * cp * mgx + ct * sp * mgy - st * mgz;  /* eq. (26) */
    hm[1] = r1x * mgx + r1y * mgy + sf * ct * mgz;     /* eq. (27) */
    hm[2] = r2x * mgx + r2y * mgy + cf * ct * mgz;     /* eq. (28) */
    Hm[0][0] = 0.0;                                                  /* eq. (34) */
    Hm[0][1] = -st * cp * mgx - st * sp * mgy - ct * mgz;            /* eq. (35) */
    Hm[0][2] = -ct * sp * mgx + ct * cp * mgy;                       /* eq. (36) */
    Hm[1][0] = r2x * mgx + r2y * mgy + cf * ct * mgz;                /* eq. (37) */
    Hm[1][1] = sf * ct * cp * mgx + sf * ct * sp * mgy - ss * mgz;   /* eq. (38) */
    Hm[1][2] = -r1y * mgx + r1x * mgy;                               /* eq. (39) */
    Hm[2][0] = -r1x * mgx - r1y * mgy - sf * ct * mgz;               /* eq. (40) */
    Hm[2][1] = cf * ct * cp * mgx + cf * ct * sp * mgy - cs * mgz;   /* eq. (41) */
    Hm[2][2] = -r2y * mgx + r2x * mgy;                               /* eq. (42) */
}

/* fm.horizontal_component: eq. (46), hm = m - (m . a) a with a unit a^u */
FA_FUNC void fa_horizontal_component(const double m[3], const double au[3], double h[3])
{
    double mx = m[0], my = m[1], mz = m[2];
    double ax = au[0], ay = au[1], az = au[2];
    double d = mx * ax + my * ay + mz * az;
    h[0] = mx - d * ax;
    h[1] = my - d * ay;
    h[2] = mz - d * az;
}

/* eq. (46) at a correction: the component of m = (mx, my, mz) perpendicular to the measured
 * gravity direction a^u when a_ok, else to the predicted one g (the Python's
 * horizontal_component((mx, my, mz), (aux, auy, auz) if a_ok else g), in FM, NECF and FMQ) */
FA_FUNC void fa_horizontal_of(double mx, double my, double mz, int a_ok, double aux, double auy, double auz,
                              const double g[3], double h[3])
{
    double m[3], au[3];
    m[0] = mx;
    m[1] = my;
    m[2] = mz;
    if (a_ok) {
        au[0] = aux;
        au[1] = auy;
        au[2] = auz;
    } else {
        au[0] = g[0];
        au[1] = g[1];
        au[2] = g[2];
    }
    fa_horizontal_component(m, au, h);
}

/* fm._keep_rows: store P- and the n used rows for FM.K */
FA_FUNC void fa__keep_rows(double *xs, const double P[6], const double (*rows)[5], int n)
{
    int i;
    const double *r = rows[0]; /* the n rows are contiguous: 5 n numbers */
    for (i = 0; i < 6; i++)
        xs[FA_FM_PM + i] = P[i];
    for (i = 0; i < 5 * n; i++)
        xs[FA_FM_ROWS + i] = r[i];
    xs[FA_FM_HAS_LAST] = 1.0;
    xs[FA_FM_NROWS] = (double)n;
}

/* fm.correction_rows: the six scalar measurement rows (nu, H_j, r) of eqs. (21)-(42), or
 * (46)-(49) with hor; an unusable group gets nu = 0 and r = inf.  With a finite gate, a group
 * whose nu^T S^-1 nu, S = H P- H^T + (r + vbm [+ vsync]) I, is not <= gate is unusable too
 * (ACC_GATED, MAG_GATED; fa_gate_rejects3).  Returns those bits and MAG_DEGENERATE; the variances used
 * into *ra_out, *rm_out (inf: group unused) */
FA_FUNC int fa_correction_rows(const fa_rows_in *in, double *ra_out, double *rm_out, double rows[6][5])
{
    int st = 0, m_used = 0, i;
    double ha[3], Ha[3][3], hm[3], Hm[3][3];
    double ea0 = 0.0, ea1 = 0.0, ea2 = 0.0, em0 = 0.0, em1 = 0.0, em2 = 0.0;
    double sf = in->sf, cf = in->cf, s_t = in->st, ct = in->ct, sp = in->sp, cp = in->cp;
    int a_ok = in->a_ok, m_ok = in->m_ok, hor = in->hor;
    double aux = in->au[0], auy = in->au[1], auz = in->au[2], mx = in->m[0], my = in->m[1], mz = in->m[2];
    double ra = in->ra, rm = in->rm, gate = in->gate, vbm = in->vbm, vsync = in->vsync;
    const double *P = in->P;
    /* the reference field: eq. (49)'s horizontal one with hor, else eq. (25)'s (read here, not
     * under the conditions below, so that the BatchFM lanes can if-convert them, lanes.c) */
    const double *mg = hor ? in->mgh : in->mgu;
    double mg0 = mg[0], mg1 = mg[1], mg2 = mg[2];
    fa_acc_model(sf, cf, s_t, ct, ha, Ha); /* eqs. (22), (31)-(33) */
    if (a_ok) {
        ea0 = aux - ha[0];
        ea1 = auy - ha[1];
        ea2 = auz - ha[2];
        if (fa_gate_rejects3(P, (const double (*)[3])Ha, ra + vbm, ea0, ea1, ea2, gate)) {
            st |= FA_ACC_GATED;
            ea0 = ea1 = ea2 = 0.0;
            ra = INFINITY;
        }
    } else {
        ra = INFINITY;
    }
    /* placeholders (Python: hm, Hm = ha, Ha), unused while rm = inf */
    for (i = 0; i < 3; i++) {
        hm[i] = ha[i];
        Hm[i][0] = Ha[i][0];
        Hm[i][1] = Ha[i][1];
        Hm[i][2] = Ha[i][2];
    }
    if (m_ok) {
        double hx, hy, hz, n2;
        if (hor) {
            /* eq. (46) with the measured gravity direction (the predicted one if the accelerometer
             * sample is unusable), eq. (47) normalisation, eq. (49) reference */
            double h[3];
            fa_horizontal_of(mx, my, mz, a_ok, aux, auy, auz, ha, h);
            hx = h[0];
            hy = h[1];
            hz = h[2];
        } else {
            hx = mx;
            hy = my;
            hz = mz;
        }
        n2 = hx * hx + hy * hy + hz * hz;
        if (n2 > 1e-6 * (mx * mx + my * my + mz * mz)) {
            double nn = 1.0 / fa_sqrt(n2);                                       /* eq. (25) / (47) */
            fa_mag_model(sf, cf, s_t, ct, sp, cp, mg0, mg1, mg2, hm, Hm); /* (26)-(28), (34)-(42) */
            em0 = hx * nn - hm[0];
            em1 = hy * nn - hm[1];
            em2 = hz * nn - hm[2];
            m_used = 1;
            if (fa_gate_rejects3(P, (const double (*)[3])Hm, rm + vbm + vsync, em0, em1, em2, gate)) {
                st |= FA_MAG_GATED;
                em0 = em1 = em2 = 0.0;
                m_used = 0;
            }
        } else {
            st |= FA_MAG_DEGENERATE;
        }
    }
    if (!m_used)
        rm = INFINITY;
    rows[0][0] = ea0;
    rows[1][0] = ea1;
    rows[2][0] = ea2;
    rows[3][0] = em0;
    rows[4][0] = em1;
    rows[5][0] = em2;
    for (i = 0; i < 3; i++) {
        rows[i][1] = Ha[i][0];
        rows[i][2] = Ha[i][1];
        rows[i][3] = Ha[i][2];
        rows[i][4] = ra;
        rows[3 + i][1] = Hm[i][0];
        rows[3 + i][2] = Hm[i][1];
        rows[3 + i][3] = Hm[i][2];
        rows[3 + i][4] = rm;
    }
    *ra_out = ra;
    *rm_out = rm;
    return st;
}

/* fm.gate_clock: a gate's clock, the time it has been rejecting one sensor (unchanged while the
 * sensor gives nothing); returns the clock, *expired: past the timeout */
FA_FUNC double fa_gate_clock(double t, int gated, int used, double dt, double timeout, int *expired)
{
    if (gated) {
        t += dt;
        *expired = t > timeout;
        return t;
    }
    *expired = 0;
    return used ? 0.0 : t;
}

/* fm_correct's variance of the bias estimate in the field's units (trace B / |m_g|²; 0 without
 * compensation), added to the magnetometer rows' */
FA_FUNC double fa__fm_vbm(const double *bs, const double *prm)
{
    return prm[FA_FM_COMP] != 0.0 ? fa_bias_variance(bs) / prm[FA_FM_MG2] : 0.0;
}

/* fm.fm_correct: correction of the predicted state in xs with a^u and m (eqs. 21-49), gated; a
 * gate rejecting longer than gate_timeout re-anchors (the state to the sample's field attitude
 * with a usable a^u, P to its prior, the sample taken) */
FA_FUNC int fa_fm_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                          double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                          void *ctx)
{
    (void)ctx;
    double x[3], P[6], ra, rm, rows[6][5], P0[3], xo[3], Po[6], al;
    int st, st2, i, ea, em;
    fa_rows_in rin;
    const double *mgu = prm + FA_FM_MGU, *mgh = prm + FA_FM_MGH;
    double vbm = fa__fm_vbm(bs, prm);
    double vsync = prm[FA_FM_GSY] * w2;
    x[0] = xs[0];
    x[1] = xs[1];
    x[2] = xs[2];
    for (i = 0; i < 6; i++)
        P[i] = xs[3 + i];
    fa_sincos3(x[0], x[1], x[2], &rin.sf, &rin.cf, &rin.st, &rin.ct, &rin.sp, &rin.cp);
    rin.a_ok = a_ok;
    rin.m_ok = m_ok;
    rin.au[0] = aux;
    rin.au[1] = auy;
    rin.au[2] = auz;
    rin.m[0] = mx;
    rin.m[1] = my;
    rin.m[2] = mz;
    rin.ra = prm[FA_FM_RA];
    rin.rm = prm[FA_FM_RM];
    rin.hor = prm[FA_FM_HOR] != 0.0;
    rin.mgu = mgu;
    rin.mgh = mgh;
    rin.P = P;
    rin.gate = prm[FA_FM_GCHI];
    rin.vbm = vbm;
    rin.vsync = vsync;
    st = fa_correction_rows(&rin, &ra, &rm, rows);
    P0[0] = prm[FA_FM_P0];
    P0[1] = prm[FA_FM_P0 + 1];
    P0[2] = prm[FA_FM_P0 + 2];
    xs[FA_FM_TACC] = fa_gate_clock(xs[FA_FM_TACC], (st & FA_ACC_GATED) != 0, ra != INFINITY, dt, prm[FA_FM_GTO], &ea);
    xs[FA_FM_TMAG] = fa_gate_clock(xs[FA_FM_TMAG], (st & FA_MAG_GATED) != 0, rm != INFINITY, dt, prm[FA_FM_GTO], &em);
    em = em && !fa_guard_probation(bs); /* not on a field the bias filter's re-anchor has not yet vouched for */
    if (ea || em) {
        /* the filter, not the sensor, is wrong (a gyro glitch, a real change): start again from
         * the prior covariance and take the sample; on probation after a rejection that lasted (a
         * clock at FA_LOST is the restart after an ignored sample) */
        int lasted = (ea && xs[FA_FM_TACC] < FA_LOST) || (em && xs[FA_FM_TMAG] < FA_LOST);
        fa_prior_covariance(P0, P);
        xs[FA_FM_TACC] = xs[FA_FM_TMAG] = 0.0;
        if (a_ok) { /* from the sample's field attitude (fm.fm_correct says why) */
            double m[3], phi, theta, psi = x[2];
            m[0] = mx;
            m[1] = my;
            m[2] = mz;
            fa_field_attitude(aux, auy, auz, m_ok ? m : 0, prm[FA_FM_DECL], &phi, &theta, &psi);
            fa_initial_state(phi, theta, psi, x);
            fa_sincos3(x[0], x[1], x[2], &rin.sf, &rin.cf, &rin.st, &rin.ct, &rin.sp, &rin.cp);
        }
        rin.gate = INFINITY; /* (rin.P is P, now the prior) */
        st = fa_correction_rows(&rin, &ra, &rm, rows);
        st |= FA_GATE_REANCHOR;
        xs[FA_FM_TPROB] = lasted ? FA_GUARD_PROBATION : 0.0; /* the field's attitude against the gyro's */
    } else {
        double t = xs[FA_FM_TPROB] - dt; /* Python's max(t, 0.0) */
        xs[FA_FM_TPROB] = 0.0 > t ? 0.0 : t;
    }
    if (xs[FA_FM_TPROB] > 0.0)
        st |= FA_DEGRADED;
    al = fa_innovation_alpha(dt);
    if (ra != INFINITY)
        fa_lowpass3(xs + FA_FM_INNOV, al, rows[0][0], rows[1][0], rows[2][0]);
    if (rm != INFINITY)
        fa_lowpass3(xs + FA_FM_INNOV + 3, al, rows[3][0], rows[4][0], rows[5][0]);
    if (ra == INFINITY && rm == INFINITY) {
        st2 = fa_finish(x, P, x, 0, P0, xo, Po);
    } else {
        double xn[3], Pn[6];
        if (prm[FA_FM_KEEP] != 0.0) { /* K bookkeeping */
            if (ra == INFINITY)
                fa__keep_rows(xs, P, (const double (*)[5])(rows + 3), 3);
            else
                fa__keep_rows(xs, P, (const double (*)[5])rows, rm == INFINITY ? 3 : 6);
        }
        fa_information_update(x, P, (const double (*)[5])rows, 6, xn, Pn); /* eqs. (43)-(45) */
        st2 = fa_finish(xn, Pn, x, 1, P0, xo, Po);
    }
    xs[0] = xo[0];
    xs[1] = xo[1];
    xs[2] = xo[2];
    for (i = 0; i < 6; i++)
        xs[3 + i] = Po[i];
    return st | st2;
}

/* fm.fm_gap: P to its prior, the gates start afresh (their clocks do not advance over the gap) */
FA_FUNC double fa_fm_gap(double *xs, const double *prm, double dt)
{
    fa_euler_gap(xs, prm, dt);
    return 0.0;
}

/* fm.fm_predict: eqs. (3)-(10) with fa_sincos */
FA_FUNC double fa_fm_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt)
{
    return fa_euler_predict(xs, prm, gx, gy, gz, dt, 0);
}

/* FM's parts of the front-end */
static const fa_parts fa_fm_parts = {fa_euler_lost, fa_euler_init, fa_fm_gap, fa_fm_predict, fa_euler_hold,
                                     fa_fm_correct};

/* fm.fm_step: the front-end (fa_sample, filters.c) with FM's parts; returns the status bits */
FA_API FA_FLATTEN int fa_fm_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
               double ax, double ay, double az, double mx, double my, double mz, double dt)
{
    return fa_sample(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, &fa_fm_parts, &fa_plain_front, 0);
}

/* fm.fm_outputs (= euler.euler_outputs): roll, pitch, yaw, quaternion, bias (zeros without compensation), std from P */
FA_API void fa_fm_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    fa_euler_outputs(xs, bs, prm, out);
}

/* fm.fm_step_out: fm_step on the 9 inputs u (gyro, acc, mag), then fm_outputs */
FA_API FA_HOT int fa_fm_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                   double *out)
{
    int st = fa_fm_step(xs, bs, prm, bprm, u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8], dt);
    fa_fm_outputs(xs, bs, prm, out);
    return st;
}

/* fm.fm_run: fm_step over n samples, filling the output arrays */
FA_API FA_HOT void fa_fm_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
               const double *acc, const double *mag, const double *dts, double *euler, double *quat,
               int64_t *status, double *bias, double *std)
{
    double out[FM_OUTPUT_SIZE];
    int64_t k;
    for (k = 0; k < n; k++) {
        const double *g = gyro + 3 * k, *a = acc + 3 * k, *m = mag + 3 * k;
        status[k] = fa_fm_step(xs, bs, prm, bprm, g[0], g[1], g[2], a[0], a[1], a[2], m[0], m[1], m[2], dts[k]);
        fa_fm_outputs(xs, bs, prm, out);
        fa_store_outputs(out, k, euler, quat, bias, std);
    }
}

FA_API int fa_kernel_abi(int sizes[5])
{
    sizes[0] = FM_STATE_SIZE;
    sizes[1] = FM_PARAM_SIZE;
    sizes[2] = BIAS_STATE_SIZE;
    sizes[3] = BIAS_PARAM_SIZE;
    sizes[4] = FM_OUTPUT_SIZE;
    return FA_KERNEL_VERSION;
}
