/* rest.c - the rest detector (rest.py): gyro and accelerometer close to their own low-passed values
 * for a while, which FMQ's step runs on each sample; part of the one-unit kernel
 * (fieldahrs_kernel.c).  The state and parameter vectors' layouts (FA_R_*) are in
 * fieldahrs_kernel.h.  Every operation as rest.py writes it, in its order, so the floats are the
 * interpreted reference's bit for bit (tests/test_native_fmq.py). */
#include "fieldahrs_kernel.h"

/* ------------------------------------------------------------------ rest.py */

/* rest.rest_reset */
FA_API void fa_rest_reset(double *s)
{
    int i;
    for (i = 0; i < REST_STATE_SIZE; i++)
        s[i] = 0.0;
}

/* rest.rest_update: one sample; returns whether at rest */
FA_API int fa_rest_update(double *s, const double *p, int has_gyro, double gx, double gy, double gz, int has_acc,
                          double ax, double ay, double az, double dt)
{
    double d0, d1, d2, dg, da, clip;
    if (!(has_acc && has_gyro) || !(dt > 0.0)) {
        s[FA_R_TIME] = 0.0;
        s[FA_R_REST] = 0.0;
        return 0;
    }
    if (s[FA_R_HAS] == 0.0) {
        s[FA_R_HAS] = 1.0;
        s[FA_R_G] = gx;
        s[FA_R_G + 1] = gy;
        s[FA_R_G + 2] = gz;
        s[FA_R_A] = ax;
        s[FA_R_A + 1] = ay;
        s[FA_R_A + 2] = az;
    } else {
        double a = dt / (p[FA_R_TAU] + dt);
        fa_lowpass3(s + FA_R_G, a, gx, gy, gz);
        fa_lowpass3(s + FA_R_A, a, ax, ay, az);
    }
    d0 = gx - s[FA_R_G];
    d1 = gy - s[FA_R_G + 1];
    d2 = gz - s[FA_R_G + 2];
    dg = d0 * d0 + d1 * d1 + d2 * d2;
    d0 = ax - s[FA_R_A];
    d1 = ay - s[FA_R_A + 1];
    d2 = az - s[FA_R_A + 2];
    da = d0 * d0 + d1 * d1 + d2 * d2;
    clip = p[FA_R_CLIP];
    if (dg >= p[FA_R_GTH2] || da >= p[FA_R_ATH2] || fa_fabs(s[FA_R_G]) > clip || fa_fabs(s[FA_R_G + 1]) > clip ||
        fa_fabs(s[FA_R_G + 2]) > clip) {
        s[FA_R_TIME] = 0.0;
        s[FA_R_REST] = 0.0;
    } else {
        s[FA_R_TIME] += dt;
        s[FA_R_REST] = s[FA_R_TIME] >= p[FA_R_MINT] ? 1.0 : 0.0;
    }
    return s[FA_R_REST] != 0.0;
}
