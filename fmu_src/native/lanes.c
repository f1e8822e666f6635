/* lanes.c - BatchFM lanes (batch.py); part of the one-unit kernel (fieldahrs_kernel.c).
 *
 * fa_fm_lanes steps M independent FM runs by one sample each.  Each run's state is one row of
 * W: FM's state vector (FM_STATE_SIZE) then the bias filter's (BIAS_STATE_SIZE), FA_LANE_ROW
 * doubles, so that every run is stepped by fa_fm_step itself on its own row, in place: the floats
 * are those of a separate FM run by construction (tests/test_batch.py checks it anyway). */
#include "fieldahrs_kernel.h"

FA_API FA_HOT void fa_fm_lanes(double *W, int64_t M, const double *prm, const double *bprm, const double *gyro,
                        const double *acc, const double *mag, double dt, int64_t *status)
{
    int64_t j;
    for (j = 0; j < M; j++) {
        double *xs = W + FA_LANE_ROW * j;
        const double *g = gyro + 3 * j, *a = acc + 3 * j, *m = mag + 3 * j;
        status[j] = fa_fm_step(xs, xs + FM_STATE_SIZE, prm, bprm, g[0], g[1], g[2], a[0], a[1], a[2], m[0], m[1],
                               m[2], dt);
    }
}
