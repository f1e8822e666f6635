/* necf.c - NECF (necf.py); part of the one-unit kernel (fieldahrs_kernel.c). */
#include <math.h>

#include "fieldahrs_kernel.h"

/* ------------------------------------------------------------------ necf.py */

/* necf.necf_init */
FA_FUNC void fa_necf_init(double *xs, const double *prm, double phi, double theta, double psi)
{
    (void)prm;
    fa_euler_to_quat(phi, theta, psi, xs + FA_NECF_Q);
    fa_quat_to_euler(xs + FA_NECF_Q, xs);
    xs[FA_FM_INIT] = 1.0;
}

/* necf.necf_rotate: q <- q (x) exp(v), renormalised, w >= 0 */
FA_FUNC void fa_necf_rotate(double *xs, double vx, double vy, double vz)
{
    double r[4], q[4], n;
    fa_quat_from_rotvec(vx, vy, vz, r);
    fa_quat_multiply(xs + FA_NECF_Q, r, q);
    n = 1.0 / fa_sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (q[0] < 0.0)
        n = -n;
    xs[FA_NECF_Q] = q[0] * n;
    xs[FA_NECF_Q + 1] = q[1] * n;
    xs[FA_NECF_Q + 2] = q[2] * n;
    xs[FA_NECF_Q + 3] = q[3] * n;
}

/* necf.necf_gap */
FA_FUNC double fa_necf_gap(double *xs, const double *prm, double dt)
{
    (void)prm;
    xs[FA_NECF_DT] = 0.0;
    xs[FA_NECF_SNAP] = 1.0;
    return dt;
}

/* necf.necf_predict */
FA_FUNC double fa_necf_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt)
{
    (void)prm;
    fa_necf_rotate(xs, (gx - xs[FA_NECF_B]) * dt, (gy - xs[FA_NECF_B + 1]) * dt, (gz - xs[FA_NECF_B + 2]) * dt);
    xs[FA_NECF_DT] = dt;
    return dt;
}

/* necf.necf_hold */
FA_FUNC double fa_necf_hold(double *xs, const double *prm, double dt)
{
    (void)prm;
    xs[FA_NECF_DT] = dt;
    return dt;
}

/* necf.necf_correct */
FA_FUNC int fa_necf_correct(double *xs, const double *bs, const double *prm, double dtc, int a_ok, double aux,
                            double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                            void *ctx)
{
    (void)ctx;
    double dt, q[4], wx = 0.0, wy = 0.0, wz = 0.0, vh[3], kp, ki;
    static const double down[3] = {0.0, 0.0, -1.0};
    int i;
    (void)bs;
    (void)dtc;
    (void)w2;
    if (xs[FA_NECF_SNAP] != 0.0 && a_ok && m_ok) {
        double m[3], phi, theta, psi;
        xs[FA_NECF_SNAP] = 0.0;
        m[0] = mx;
        m[1] = my;
        m[2] = mz;
        fa_field_attitude(aux, auy, auz, m, prm[FA_FM_DECL], &phi, &theta, &psi);
        fa_necf_init(xs, prm, phi, theta, psi);
        return 0;
    }
    dt = xs[FA_NECF_DT];
    xs[FA_NECF_DT] = 0.0;
    for (i = 0; i < 4; i++)
        q[i] = xs[FA_NECF_Q + i];
    if (dt == 0.0) {
        fa_quat_to_euler(q, xs);
        return 0;
    }
    fa_quat_rotate_inv(q, down, vh); /* predicted v^_a = R^T (0, 0, -1) */
    if (a_ok) {
        double k = prm[FA_NECF_KACC];
        wx += k * (auy * vh[2] - auz * vh[1]);
        wy += k * (auz * vh[0] - aux * vh[2]);
        wz += k * (aux * vh[1] - auy * vh[0]);
    }
    if (m_ok) {
        double h[3], n;
        fa_horizontal_of(mx, my, mz, a_ok, aux, auy, auz, vh, h);
        n = fa_sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        if (n > 1e-3 * fa_sqrt(mx * mx + my * my + mz * mz)) {
            double v[3], k = prm[FA_NECF_KMAG], hx = h[0] / n, hy = h[1] / n, hz = h[2] / n;
            fa_quat_rotate_inv(q, prm + FA_FM_MGH, v); /* v^_m = R^T v0_m */
            wx += k * (hy * v[2] - hz * v[1]);
            wy += k * (hz * v[0] - hx * v[2]);
            wz += k * (hx * v[1] - hy * v[0]);
        }
    }
    /* feedback: b' = -k_I w_mes, and the k_P w_mes part of the attitude ODE */
    kp = prm[FA_NECF_KP];
    ki = prm[FA_NECF_KI];
    xs[FA_NECF_B] = xs[FA_NECF_B] - ki * wx * dt;
    xs[FA_NECF_B + 1] = xs[FA_NECF_B + 1] - ki * wy * dt;
    xs[FA_NECF_B + 2] = xs[FA_NECF_B + 2] - ki * wz * dt;
    fa_necf_rotate(xs, kp * wx * dt, kp * wy * dt, kp * wz * dt);
    fa_quat_to_euler(xs + FA_NECF_Q, xs);
    return 0;
}

static const fa_parts fa_necf_parts = {fa_lost_nothing, fa_necf_init, fa_necf_gap, fa_necf_predict, fa_necf_hold,
                                       fa_necf_correct};

FA_API int fa_necf_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                        double gz, double ax, double ay, double az, double mx, double my, double mz, double dt)
{
    return fa_sample_shared(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt, &fa_necf_parts,
                            &fa_plain_front, 0);
}

/* necf.necf_outputs: the standard deviations 0 (no covariance) */
FA_API void fa_necf_outputs(const double *xs, const double *bs, const double *prm, double *out)
{
    int i;
    for (i = 0; i < 7; i++)
        out[i] = xs[i];
    if (prm[FA_FM_COMP] != 0.0) {
        out[7] = bs[3];
        out[8] = bs[4];
        out[9] = bs[5];
    } else {
        out[7] = out[8] = out[9] = 0.0;
    }
    out[10] = out[11] = out[12] = 0.0;
}

FA_API int fa_necf_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                            double *out)
{
    return fa_sample_step_out(fa_necf_step, fa_necf_outputs, xs, bs, prm, bprm, u, dt, out);
}

FA_API void fa_necf_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                        const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                        int64_t *status, double *bias, double *std)
{
    fa_sample_run(fa_necf_step, fa_necf_outputs, xs, bs, prm, bprm, n, gyro, acc, mag, dts, euler, quat, status, bias,
                  std);
}
