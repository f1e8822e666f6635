/* stale.c - stale sensors (stale.py): a vector repeated bit for bit while the others say the body
 * moves; part of the one-unit kernel (fieldahrs_kernel.c).  The state is kept after the bias
 * filter's own in its state vector (FA_ST_*), the parameters after its own in its parameter vector
 * (FA_ST_P*).  Every operation as stale.py writes it, in its order. */
#include <math.h>

#include "fieldahrs_kernel.h"

/* stale.stale_params (the cosine by the kernel's own sincos, as trig.sincos) */
FA_FUNC void fa_stale_params(double *bprm, double stale_time, double stale_angle)
{
    double s, c;
    fa_sincos(2.0 * stale_angle, &s, &c);
    bprm[FA_ST_PT] = stale_time;
    bprm[FA_ST_PA] = stale_angle;
    bprm[FA_ST_PC2] = c * c;
}

/* stale._apart: the angle between u and v exceeds the one of squared cosine c2 */
FA_FUNC int fa__stale_apart(double ux, double uy, double uz, double vx, double vy, double vz, double c2)
{
    double d = ux * vx + uy * vy + uz * vz;
    return d < 0.0 || d * d < c2 * (ux * ux + uy * uy + uz * uz) * (vx * vx + vy * vy + vz * vz);
}

/* stale.turn_seen: u <- u - (w x u) dt for the direction at a[k .. k + 2] */
FA_FUNC void fa__stale_turn_seen(double *a, int k, double wx, double wy, double wz, double dt)
{
    double ux = a[k], uy = a[k + 1], uz = a[k + 2];
    a[k] = ux - (wy * uz - wz * uy) * dt;
    a[k + 1] = uy - (wz * ux - wx * uz) * dt;
    a[k + 2] = uz - (wx * uy - wy * ux) * dt;
}

/* a 3-vector into a[k .. k + 2] */
FA_FUNC void fa__stale_put3(double *a, int k, double x, double y, double z)
{
    a[k] = x;
    a[k + 1] = y;
    a[k + 2] = z;
}

/* stale._keep_bias, stale._restore_bias */
FA_FUNC void fa__stale_keep_bias(double *a, int k)
{
    fa__stale_put3(a, k, a[3], a[4], a[5]);
}

FA_FUNC void fa__stale_restore_bias(double *a, int k)
{
    fa__stale_put3(a, 3, a[k], a[k + 1], a[k + 2]);
}

/* stale.stale_gyro */
FA_RARE int fa_stale_gyro(double *a, const double *p, double gx, double gy, double gz, double dt, double dt_max)
{
    if (!(p[FA_ST_PT] > 0.0) || !(dt > 0.0))
        return 0;
    if (!(dt <= dt_max)) {
        fa__stale_put3(a, FA_ST_LG, gx, gy, gz);
        a[FA_ST_TG] = a[FA_ST_FG] = 0.0;
        return 0;
    }
    if (gx == a[FA_ST_LG] && gy == a[FA_ST_LG + 1] && gz == a[FA_ST_LG + 2]) {
        if (a[FA_ST_TG] == 0.0)
            fa__stale_keep_bias(a, FA_ST_BG);
        else if (a[FA_ST_FG] == 0.0 && a[FA_ST_TM] == 0.0 &&
                 fa__stale_apart(a[FA_ST_U], a[FA_ST_U + 1], a[FA_ST_U + 2], a[FA_ST_LM], a[FA_ST_LM + 1],
                                 a[FA_ST_LM + 2], p[FA_ST_PC2]))
            a[FA_ST_FG] = 0.5;
        if (a[FA_ST_TG] == 0.0 || a[FA_ST_RU] >= 8.0 * p[FA_ST_PA]) {
            a[FA_ST_U] = a[FA_ST_LM];
            a[FA_ST_U + 1] = a[FA_ST_LM + 1];
            a[FA_ST_U + 2] = a[FA_ST_LM + 2];
            a[FA_ST_RU] = 0.0;
        }
        a[FA_ST_TG] = a[FA_ST_TG] + dt;
        a[FA_ST_RU] = a[FA_ST_RU] + fa_sqrt(gx * gx + gy * gy + gz * gz) * dt;
        fa__stale_turn_seen(a, FA_ST_U, gx, gy, gz, dt);
        if (a[FA_ST_FG] == 0.5 && a[FA_ST_TG] >= p[FA_ST_PT]) {
            a[FA_ST_FG] = 1.0;
            fa__stale_restore_bias(a, FA_ST_BG);
        }
    } else {
        fa__stale_put3(a, FA_ST_LG, gx, gy, gz);
        a[FA_ST_TG] = a[FA_ST_FG] = 0.0;
    }
    return a[FA_ST_FG] == 1.0;
}

/* stale._turned */
FA_FUNC void fa__stale_turned(double *a, int t, int r, int last, double gx, double gy, double gz, double dt)
{
    double vx = a[last], vy = a[last + 1], vz = a[last + 2], cx, cy, cz, w, n2;
    a[t] = a[t] + dt;
    cx = gy * vz - gz * vy;
    cy = gz * vx - gx * vz;
    cz = gx * vy - gy * vx;
    n2 = vx * vx + vy * vy + vz * vz;
    if (a[FA_ST_TG] == 0.0 && n2 > 0.0) {
        w = fa_sqrt((cx * cx + cy * cy + cz * cz) / n2);
        if (w == w)
            a[r] = a[r] + w * dt;
    }
}

/* stale.stale_fields: bit 1 acc stale, bit 2 mag stale */
FA_RARE int fa_stale_fields(double *a, const double *p, double gx, double gy, double gz, double ax, double ay,
                            double az, double mx, double my, double mz, double dt, double dt_max)
{
    double T = p[FA_ST_PT];
    int a_none, m_none;
    if (!(T > 0.0) || !(dt > 0.0))
        return 0;
    if (!(dt <= dt_max)) {
        fa__stale_put3(a, FA_ST_LA, ax, ay, az);
        fa__stale_put3(a, FA_ST_LM, mx, my, mz);
        a[FA_ST_TA] = a[FA_ST_TM] = a[FA_ST_RA] = a[FA_ST_RM] = a[FA_ST_FA] = a[FA_ST_FM] = 0.0;
        return 0;
    }
    /* a field with a NaN component is no sample: its repetition goes on, judged only on a sample */
    a_none = ax != ax || ay != ay || az != az;
    m_none = mx != mx || my != my || mz != mz;
    if (a_none || (ax == a[FA_ST_LA] && ay == a[FA_ST_LA + 1] && az == a[FA_ST_LA + 2])) {
        fa__stale_turned(a, FA_ST_TA, FA_ST_RA, FA_ST_LA, gx, gy, gz, dt);
        if (!a_none && a[FA_ST_TA] >= T && a[FA_ST_RA] > p[FA_ST_PA])
            a[FA_ST_FA] = 1.0;
    } else {
        fa__stale_put3(a, FA_ST_LA, ax, ay, az);
        a[FA_ST_TA] = a[FA_ST_RA] = a[FA_ST_FA] = 0.0;
    }
    if (m_none || (mx == a[FA_ST_LM] && my == a[FA_ST_LM + 1] && mz == a[FA_ST_LM + 2])) {
        if (a[FA_ST_TM] == 0.0)
            fa__stale_keep_bias(a, FA_ST_BM);
        fa__stale_turned(a, FA_ST_TM, FA_ST_RM, FA_ST_LM, gx, gy, gz, dt);
        if (!m_none && a[FA_ST_FM] == 0.0 && a[FA_ST_TM] >= T && a[FA_ST_RM] > p[FA_ST_PA]) {
            a[FA_ST_FM] = 1.0;
            fa__stale_restore_bias(a, FA_ST_BM);
        }
    } else {
        fa__stale_put3(a, FA_ST_LM, mx, my, mz);
        a[FA_ST_TM] = a[FA_ST_RM] = a[FA_ST_FM] = 0.0;
    }
    return (a[FA_ST_FA] != 0.0 ? 1 : 0) | (a[FA_ST_FM] != 0.0 ? 2 : 0);
}
