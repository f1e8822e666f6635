/* fieldahrs_params.c - see fieldahrs_params.h.  This file is a translation unit of its own that
 * contains the whole one-unit kernel: compile it instead of fieldahrs_kernel.c, never both. */
/* the hosts of this unit (the native FMU, plain C hosts) step one instance at a time: no BatchFM
 * lanes, no AVX clones, whatever flags it is compiled with (fmpy compile's, say) */
#ifndef FA_COMPACT
#define FA_COMPACT 1
#endif
#include "fieldahrs_kernel.c"

#include <float.h>
#include <stddef.h>
#include <math.h>

#include "fieldahrs_params.h"

FA_SETUP FA_API void fa_fm_settings_default(fa_fm_settings *s)
{
    int i;
    s->mag_ref[0] = 30.7198;
    s->mag_ref[1] = -4.1355;
    s->mag_ref[2] = 39.0659;
    s->bias_compensation = 1;
    s->horizontal_mag = 0;
    for (i = 0; i < 3; i++) {
        s->Q[i] = 1e-6;
        s->bias0[i] = 0.0;
    }
    s->ranges[0] = FA_FM_DEFAULT_GYRO_RANGE;
    s->ranges[1] = FA_FM_DEFAULT_ACC_RANGE;
    s->ranges[2] = FA_FM_DEFAULT_MAG_RANGE;
    s->gate_alpha = FA_FM_DEFAULT_GATE_ALPHA;
    s->gate_timeout = FA_FM_DEFAULT_GATE_TIMEOUT;
    s->gate_sync = FA_FM_DEFAULT_GATE_SYNC;
    s->stale_time = FA_DEFAULT_STALE_TIME;
    s->stale_angle = FA_DEFAULT_STALE_ANGLE;
    s->q_no_gyro = FA_FM_DEFAULT_Q_NO_GYRO;
    s->P0[0] = FA_FM_DEFAULT_P0_ROLL;
    s->P0[1] = FA_FM_DEFAULT_P0_PITCH;
    s->P0[2] = FA_FM_DEFAULT_P0_YAW;
    s->r_acc = 4e-4;
    s->r_mag = 4e-4;
    s->gravity = 9.80665;
    s->acc_tol = 0.5;
    s->dt_max = 1.0;
    s->bias_q_field = 0.05;
    s->bias_q_bias = 1e-4;
    s->bias_r = 0.25;
    s->bias_std0 = 60.0;
}

/* linalg.norm2: sqrt(x*x + y*y) rounded as written (no fused multiply-add, no scaling) */
FA_API double fa_norm2(double x, double y)
{
    double xx = x * x, yy = y * y;
    return fa_sqrt(xx + yy);
}

/* linalg.norm3: sqrt((x*x + y*y) + z*z) rounded as written, left to right */
FA_API double fa_norm3(const double m[3])
{
    double xx = m[0] * m[0], yy = m[1] * m[1], zz = m[2] * m[2];
    return fa_sqrt((xx + yy) + zz);
}

static int fa__finite(double v) { return isfinite(v); }

FA_API double fa_chi2_sf(double x, int dof)
{
    if (x <= 0.0)
        return 1.0;
    if (dof == 1)
        return fa_erfc(fa_sqrt(0.5 * x));
    if (dof == 2)
        return fa_exp(-0.5 * x);
    if (dof == 3)
        return fa_erfc(fa_sqrt(0.5 * x)) + fa_sqrt(2.0 * x / 3.141592653589793) * fa_exp(-0.5 * x);
    return NAN;
}

FA_SETUP FA_API double fa_gate_bound(double alpha, int dof)
{
    double lo = 0.0, hi = 1.0, mid;
    int k;
    if (alpha == 0.0)
        return HUGE_VAL;
    if (!(alpha > 0.0 && alpha < 1.0) || dof < 1 || dof > 3)
        return NAN;
    /* gating._upper_quantile */
    while (fa_chi2_sf(hi, dof) > alpha)
        hi *= 2.0;
    for (k = 0; k < 200; k++) {
        mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi)
            break;
        if (fa_chi2_sf(mid, dof) > alpha)
            lo = mid;
        else
            hi = mid;
    }
    return hi;
}

/* checks._positive: a setting that must be positive (zero_ok: or zero; inf_ok: infinity allowed,
 * a range's "none"); FA_PRM_OK, or the code with *which the setting's name */
static int fa__check(double v, const char *name, int zero_ok, int inf_ok, const char **which)
{
    if (isnan(v) || (!inf_ok && isinf(v))) {
        *which = name;
        return FA_PRM_NOT_FINITE;
    }
    if (v < 0.0 || (v == 0.0 && !zero_ok)) {
        *which = name;
        return FA_PRM_NOT_POSITIVE;
    }
    return FA_PRM_OK;
}

/* fa__check inside a parameter builder: return its code on a refusal (which set) */
#define FA__CHECK(v, name, zero_ok, inf_ok)                                                                      \
    do {                                                                                                        \
        int rc_ = fa__check((v), (name), (zero_ok), (inf_ok), which);                                           \
        if (rc_ != FA_PRM_OK)                                                                                   \
            return rc_;                                                                                         \
    } while (0)

/* Estimator.stale_time, stale_angle setters: checked, then stale.stale_params into bprm */
static int fa__stale_settings(double *bprm, double stale_time, double stale_angle, const char **which)
{
    FA__CHECK(stale_time, "stale_time", 1, 0);
    FA__CHECK(stale_angle, "stale_angle", 0, 0);
    if (!(stale_angle < 0.7853981633974483)) { /* math.pi / 4 */
        *which = "stale_angle";
        return FA_PRM_NOT_POSITIVE;
    }
    fa_stale_params(bprm, stale_time, stale_angle);
    return FA_PRM_OK;
}

FA_SETUP FA_API int fa_fm_params(const fa_fm_settings *s, double *prm, double *bprm, const char **which)
{
    double n, hn, gb;
    int i;
    static const char *const qn[3] = {"Q[0]", "Q[1]", "Q[2]"};
    static const char *const pn[3] = {"P0[0]", "P0[1]", "P0[2]"};
    static const char *const rn[3] = {"gyro_range", "acc_range", "mag_range"};
    *which = "";
    /* the checks of the Python constructors (checks._positive, _vec3; FA__CHECK above) */
    for (i = 0; i < 3; i++) {
        FA__CHECK(s->Q[i], qn[i], 1, 0);
        FA__CHECK(s->P0[i], pn[i], 0, 0);
        if (!fa__finite(s->mag_ref[i])) {
            *which = "mag_ref";
            return FA_PRM_NOT_FINITE;
        }
        if (!fa__finite(s->bias0[i])) {
            *which = "bias0";
            return FA_PRM_NOT_FINITE;
        }
        FA__CHECK(s->ranges[i], rn[i], 0, 1);
    }
    FA__CHECK(s->q_no_gyro, "q_no_gyro", 1, 0);
    FA__CHECK(s->r_acc, "r_acc", 0, 0);
    FA__CHECK(s->r_mag, "r_mag", 0, 0);
    FA__CHECK(s->gravity, "gravity", 0, 0);
    FA__CHECK(s->acc_tol, "acc_tol", 0, 1);
    FA__CHECK(s->dt_max, "dt_max", 0, 0);
    FA__CHECK(s->bias_q_field, "q_field", 1, 0);
    FA__CHECK(s->bias_q_bias, "q_bias", 1, 0);
    FA__CHECK(s->bias_r, "r", 0, 0);
    FA__CHECK(s->bias_std0, "bias_std0", 0, 0);
    FA__CHECK(s->gate_timeout, "gate_timeout", 0, 0);
    FA__CHECK(s->gate_sync, "gate_sync", 1, 0);
    gb = fa_gate_bound(s->gate_alpha, 3);
    if (isnan(gb)) {
        *which = "gate";
        return FA_PRM_NOT_PROBABILITY;
    }
    /* Estimator.set_mag_ref: unit reference, declination, degenerate threshold */
    n = fa_norm3(s->mag_ref);
    if (n < 1e-9) {
        *which = "mag_ref";
        return FA_PRM_MAG_REF_ZERO;
    }
    /* FM._on_mag_ref / fm.horizontal_reference */
    hn = fa_norm2(s->mag_ref[0], s->mag_ref[1]);
    if (s->horizontal_mag && hn < 1e-9) {
        *which = "horizontal_mag";
        return FA_PRM_NO_HORIZONTAL;
    }
    /* FM._params(), written whole (its slots not named here zero; the structs overlaying the
     * vectors: fieldahrs_kernel.h) */
    *FA_BLOCK(FM_PARAM, prm) = (fa_fm_param){
        .q = {s->Q[0], s->Q[1], s->Q[2]},
        .qn = s->q_no_gyro,
        .p0 = {s->P0[0], s->P0[1], s->P0[2]},
        .ra = s->r_acc,
        .rm = s->r_mag,
        .hor = s->horizontal_mag ? 1.0 : 0.0,
        .mgu = {s->mag_ref[0] / n, s->mag_ref[1] / n, s->mag_ref[2] / n},
        .mgh = {s->horizontal_mag ? s->mag_ref[0] / hn : 0.0, s->horizontal_mag ? s->mag_ref[1] / hn : 0.0, 0.0},
        .decl = fa_atan2(s->mag_ref[1], s->mag_ref[0]),
        .grav = s->gravity,
        .atol = s->acc_tol,
        .dtmax = s->dt_max,
        .ranges = {s->ranges[0], s->ranges[1], s->ranges[2]},
        .comp = s->bias_compensation ? 1.0 : 0.0,
        .degen = 1e-6 * (n * n),
        .keep = 1.0,
        .gchi = gb,                         /* Estimator._set_gate: gate_bound(gate, 3) */
        .gto = s->gate_timeout,
        .mg2 = n * n,                       /* self._mg_norm * self._mg_norm */
        .gsy = s->gate_sync * s->gate_sync, /* self.gate_sync * self.gate_sync */
    };
    /* MagBiasKF(q_field, q_bias, r, bias0, bias_std0), bias_std0 stored squared; its gate,
     * gate_timeout, gate_sync setters */
    *FA_BLOCK(BIAS_PARAM, bprm) = (fa_bias_param){
        .qf = s->bias_q_field,
        .qb = s->bias_q_bias,
        .r = s->bias_r,
        .vb0 = s->bias_std0 * s->bias_std0,
        .b0 = {s->bias0[0], s->bias0[1], s->bias0[2]},
        .gate = gb,
        .gto = s->gate_timeout,
        .gsync = s->gate_sync * s->gate_sync,
    };
    fa_guard_params(bprm, n); /* Estimator.set_mag_ref: guard.guard_params, plausible.plausible_params */
    fa_plausible_params(bprm, s->mag_ref[2] / n);
    return fa__stale_settings(bprm, s->stale_time, s->stale_angle, which);
}

FA_SETUP FA_API int fa_fm_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0)
{
    fa_fm_state *x = FA_BLOCK(FM_STATE, xs);
    fa_bias_reset(bs, bprm);
    *x = (fa_fm_state){0};
    fa_prior_covariance(FA_CBLOCK(FM_PARAM, prm)->p0, x->pp);
    if (x0 != NULL) {
        fa_initial_state(x0[0], x0[1], x0[2], x->x);
        x->init = 1.0;
    }
    return FA_NOT_INITIALISED;
}

/* the other methods' parameter vectors, one file per method family */
#include "params_filters.c"
#include "params_fmq.c"
