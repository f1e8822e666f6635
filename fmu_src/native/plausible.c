/* plausible.c - start-up plausibility (plausible.py): units and wiring the filters cannot see;
 * part of the one-unit kernel (fieldahrs_kernel.c).  The state is kept after the guard's in the
 * bias filter's state vector (FA_PL_*), the reference dip's sine after the guard's parameter
 * (FA_PL_PSD).  Every operation as plausible.py writes it, in its order. */
#include <math.h>

#include "fieldahrs_kernel.h"

#define FA_PL_COS2_20 0.8830222215594891 /* cos^2(20 deg) */
#define FA_PL_COS2_5 0.9924038765061041  /* cos^2(5 deg) */
#define FA_PL_DEG 0.017453292519943295   /* pi / 180 */

/* plausible.plausible_params */
FA_FUNC void fa_plausible_params(double *bprm, double sin_dip)
{
    bprm[FA_PL_PSD] = sin_dip;
}

/* plausible.plausible: FA_IMPLAUSIBLE once a cause was found, else 0 */
FA_RARE int fa_plausible(double *a, const double *p, double gx, double gy, double gz, double ax, double ay, double az,
                         double mx, double my, double mz, double dt, double dt_max)
{
    double na2, nm2, w2, na, nm, r, sd;
    int far, cause, k;
    if (!(p[FA_GU_PMGN] > 0.0))
        return 0;
    if (a[FA_PL_DONE] != 0.0)
        return a[FA_PL_CAUSE] != 0.0 ? FA_IMPLAUSIBLE : 0;
    na2 = ax * ax + ay * ay + az * az;
    nm2 = mx * mx + my * my + mz * mz;
    w2 = gx * gx + gy * gy + gz * gz;
    if (!(dt > 0.0 && dt <= dt_max && isfinite(w2) && na2 > 0.0 && isfinite(na2) && nm2 > 0.0 &&
          isfinite(nm2)))
        return 0;
    na = fa_sqrt(na2);
    nm = fa_sqrt(nm2);
    if (a[FA_PL_N] == 0.0) {
        for (k = FA_PL_UA; k <= FA_PL_A0; k += 3) {
            a[k] = ax / na;
            a[k + 1] = ay / na;
            a[k + 2] = az / na;
        }
    } else {
        fa__stale_turn_seen(a, FA_PL_UA, gx, gy, gz, dt);
        fa__stale_turn_seen(a, FA_PL_UD, gx * FA_PL_DEG, gy * FA_PL_DEG, gz * FA_PL_DEG, dt);
        a[FA_PL_T] += dt;
    }
    a[FA_PL_N] += 1.0;
    a[FA_PL_M] += nm;
    a[FA_PL_D] -= (ax * mx + ay * my + az * mz) / (na * nm);
    if (a[FA_PL_T] < FA_PLAUSIBLE_TIME || a[FA_PL_N] < FA_PLAUSIBLE_SAMPLES)
        return 0;
    a[FA_PL_DONE] = 1.0;
    r = a[FA_PL_M] / a[FA_PL_N] / p[FA_GU_PMGN];
    sd = a[FA_PL_D] / a[FA_PL_N];
    far = fa__stale_apart(a[FA_PL_UA], a[FA_PL_UA + 1], a[FA_PL_UA + 2], ax, ay, az, FA_PL_COS2_20);
    if (1.0 / 300.0 <= r && r <= 1.0 / 30.0)
        cause = 1;
    else if (300.0 <= r && r <= 3000.0)
        cause = 2;
    else if (far && !fa__stale_apart(a[FA_PL_UD], a[FA_PL_UD + 1], a[FA_PL_UD + 2], ax, ay, az, FA_PL_COS2_5))
        cause = 3;
    else if (far && !fa__stale_apart(a[FA_PL_A0], a[FA_PL_A0 + 1], a[FA_PL_A0 + 2], ax, ay, az, FA_PL_COS2_5))
        cause = 4;
    else if (fa_fabs(p[FA_PL_PSD]) > 0.3 && fa_fabs(sd) > 0.3 && (sd > 0.0) != (p[FA_PL_PSD] > 0.0))
        cause = 5;
    else
        cause = 0;
    a[FA_PL_CAUSE] = (double)cause;
    return cause ? FA_IMPLAUSIBLE : 0;
}
