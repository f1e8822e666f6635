/* params_fmq.c - FMQ parameter vectors from plain settings (twin of FMQ._params() with
 * Estimator.set_mag_ref, FMQ._on_mag_ref, EllipsoidFit._params, RestDetector._params and the
 * MagBiasKF constructor), and the reset of an FMQ estimator; included by fieldahrs_params.c. */
#include "fieldahrs_params.h"

FA_SETUP FA_API void fa_fmq_settings_default(fa_fmq_settings *s)
{
    int i;
    s->mag_ref[0] = 30.7198;
    s->mag_ref[1] = -4.1355;
    s->mag_ref[2] = 39.0659;
    s->bias_compensation = 1;
    s->horizontal_mag = 0;
    s->gyro_bias = 1;
    s->gyro_noise = 0.002;
    s->gyro_bias_noise = 5e-5;
    s->tau_acc = 3.0;
    s->tau_mag = 6.0;
    s->acc_gate = 0.3;
    s->acc_soft = 0.05;
    s->mag_norm_gate = 0.25;
    s->mag_dip_gate = 12.0 * (3.141592653589793 / 180.0);  /* math.radians(12.0) */
    s->mag_norm_soft = 0.05;
    s->mag_dip_soft = 3.0 * (3.141592653589793 / 180.0);   /* math.radians(3.0) */
    s->P0[0] = 0.05;
    s->P0[1] = 0.05;
    s->P0[2] = 0.5;
    s->bias_std0 = 0.5 * (3.141592653589793 / 180.0);   /* math.radians(0.5) */
    s->bias_confidence = 1.0;
    s->acc_lowpass = 1.0;
    s->bias_lock = 0.05;
    s->bias_floor = 0.05;
    s->acc_hold = 2.0;
    s->ellipsoid = 1;
    s->bias_directions = 1;
    s->horizontal_until_confident = 1;
    s->rest = 0;
    s->rest_gyro_noise = 1.75e-4;
    s->mag_delay = 0.0;
    s->hard_iron_step = 1;
    s->rest_bias_std = 0.03 * (3.141592653589793 / 180.0); /* math.radians(0.03) */
    s->rest_hold = 1;
    s->gravity = 9.80665;
    s->acc_tol = INFINITY;     /* FMQ's default with acc_lowpass > 0 */
    s->dt_max = 1.0;
    s->ranges[0] = FA_FM_DEFAULT_GYRO_RANGE;
    s->ranges[1] = FA_FM_DEFAULT_ACC_RANGE;
    s->ranges[2] = FA_FM_DEFAULT_MAG_RANGE;
    s->gate_alpha = FA_FM_DEFAULT_GATE_ALPHA;
    s->gate_timeout = FA_FM_DEFAULT_GATE_TIMEOUT;
    s->gate_sync = FA_FM_DEFAULT_GATE_SYNC;
    s->stale_time = FA_DEFAULT_STALE_TIME;
    s->stale_angle = FA_DEFAULT_STALE_ANGLE;
    s->bias_q_field = 0.05;
    s->bias_q_bias = 1e-4;
    s->bias_r = 0.25;
    s->bias_filter_std0 = 60.0;
    for (i = 0; i < 3; i++)
        s->bias0[i] = 0.0;
    s->ell_prior = 0.1;
    s->ell_min_rate = 0.05;
    s->ell_warm_time = 10.0;
    s->ell_max_ratio = 1.2;
    s->ell_min_excitation = 1e-3;
    s->ell_residual_gate = 0.1;
    s->ell_max_drift = 0.01;
    s->rest_tau = 0.5;
    s->rest_gyro_th = 2.0 * (3.141592653589793 / 180.0);
    s->rest_acc_th = 0.5;
    s->rest_min_time = 1.5;
    s->rest_bias_clip = 2.0 * (3.141592653589793 / 180.0);
    s->acc_lowpass_order = 2;
}

FA_SETUP FA_API int fa_fmq_params(const fa_fmq_settings *s, double *prm, double *eprm, double *rprm, double *bprm,
                         const char **which)
{
    double n, hn, gb, dip;
    int i, has_rest = s->rest && s->gyro_bias, hor = s->horizontal_mag || s->horizontal_until_confident;
    static const char *const pn[3] = {"P0[0]", "P0[1]", "P0[2]"};
    static const char *const rn[3] = {"gyro_range", "acc_range", "mag_range"};
    *which = "";
    /* checks._positive, in the order of the Python constructors (FMQ's own, the ellipsoid fit's,
     * the rest detector's, then Estimator's and the bias filter's) */
    FA__CHECK(s->gyro_noise, "gyro_noise", 0, 0);
    FA__CHECK(s->gyro_bias_noise, "gyro_bias_noise", 1, 0);
    FA__CHECK(s->tau_acc, "tau_acc", 0, 0);
    FA__CHECK(s->tau_mag, "tau_mag", 0, 0);
    FA__CHECK(s->acc_gate, "acc_gate", 0, 0);
    FA__CHECK(s->acc_soft, "acc_soft", 0, 0);
    FA__CHECK(s->mag_norm_gate, "mag_norm_gate", 0, 0);
    FA__CHECK(s->mag_dip_gate, "mag_dip_gate", 0, 0);
    FA__CHECK(s->mag_norm_soft, "mag_norm_soft", 0, 0);
    FA__CHECK(s->mag_dip_soft, "mag_dip_soft", 0, 0);
    for (i = 0; i < 3; i++)
        FA__CHECK(s->P0[i], pn[i], 0, 0);
    FA__CHECK(s->bias_std0, "bias_std0", 0, 0);
    FA__CHECK(s->bias_confidence, "bias_confidence", 0, 0);
    FA__CHECK(s->acc_lowpass, "acc_lowpass", 1, 0);
    if (s->acc_lowpass_order != 1 && s->acc_lowpass_order != 2) {
        *which = "acc_lowpass_order";
        return FA_PRM_NOT_POSITIVE;      /* FMQ: ValueError, acc_lowpass_order must be 1 or 2 */
    }
    FA__CHECK(s->bias_lock, "bias_lock", 0, 0);
    FA__CHECK(s->bias_floor, "bias_floor", 1, 0);
    FA__CHECK(s->acc_hold, "acc_hold", 1, 0);
    if (s->ellipsoid) {
        FA__CHECK(s->ell_prior, "prior", 0, 0);
        FA__CHECK(s->ell_min_rate, "min_rate", 1, 0);
        FA__CHECK(s->ell_warm_time, "warm_time", 1, 0);
        FA__CHECK(s->ell_max_ratio, "max_ratio", 0, 0);
        FA__CHECK(s->ell_min_excitation, "min_excitation", 1, 0);
        FA__CHECK(s->ell_residual_gate, "residual_gate", 0, 1);
        FA__CHECK(s->ell_max_drift, "max_drift", 0, 1);
        if (s->ell_max_ratio < 1.0) {
            *which = "max_ratio";
            return FA_PRM_BELOW_ONE;
        }
    }
    if (has_rest) {
        FA__CHECK(s->rest_tau, "tau", 0, 0);
        FA__CHECK(s->rest_gyro_th, "gyro_th", 0, 0);
        FA__CHECK(s->rest_acc_th, "acc_th", 0, 0);
        FA__CHECK(s->rest_min_time, "min_time", 1, 0);
        FA__CHECK(s->rest_bias_clip, "bias_clip", 0, 0);
    }
    FA__CHECK(s->mag_delay, "mag_delay", 1, 0);
    if (s->mag_delay > FA_FMQ_MAG_DELAY_MAX) {
        *which = "mag_delay";
        return FA_PRM_TOO_LARGE;
    }
    FA__CHECK(s->rest_bias_std, "rest_bias_std", 1, 0);
    FA__CHECK(s->rest_gyro_noise, "rest_gyro_noise", 0, 0);
    for (i = 0; i < 3; i++) {
        if (!isfinite(s->mag_ref[i])) {
            *which = "mag_ref";
            return FA_PRM_NOT_FINITE;
        }
    }
    FA__CHECK(s->gravity, "gravity", 0, 0);
    FA__CHECK(s->acc_tol, "acc_tol", 0, 1);
    FA__CHECK(s->dt_max, "dt_max", 0, 0);
    for (i = 0; i < 3; i++)
        FA__CHECK(s->ranges[i], rn[i], 0, 1);
    FA__CHECK(s->bias_q_field, "q_field", 1, 0);
    FA__CHECK(s->bias_q_bias, "q_bias", 1, 0);
    FA__CHECK(s->bias_r, "r", 0, 0);
    for (i = 0; i < 3; i++) {
        if (!isfinite(s->bias0[i])) {
            *which = "bias0";
            return FA_PRM_NOT_FINITE;
        }
    }
    FA__CHECK(s->bias_filter_std0, "bias_std0", 0, 0);
    FA__CHECK(s->gate_timeout, "gate_timeout", 0, 0);
    FA__CHECK(s->gate_sync, "gate_sync", 1, 0);
    gb = fa_gate_bound(s->gate_alpha, 3);
    if (isnan(gb)) {
        *which = "gate";
        return FA_PRM_NOT_PROBABILITY;
    }
    /* Estimator.set_mag_ref, FMQ._on_mag_ref (the unit horizontal reference with either horizontal
     * setting) */
    n = fa_norm3(s->mag_ref);
    if (n < 1e-9) {
        *which = "mag_ref";
        return FA_PRM_MAG_REF_ZERO;
    }
    hn = fa_norm2(s->mag_ref[0], s->mag_ref[1]);
    if (hor && hn < 1e-9) {
        *which = "horizontal_mag";
        return FA_PRM_NO_HORIZONTAL;
    }
    dip = s->mag_ref[2] / n;
    dip = dip < 1.0 ? dip : 1.0;    /* min(1.0, x) */
    dip = dip > -1.0 ? dip : -1.0;  /* max(-1.0, x) */
    /* FMQ._params(); each vector is written whole, its slots not named here zero (FA_BLOCK: fieldahrs_kernel.h) */
    *FA_BLOCK(FMQ_PARAM, prm) = (fa_fmq_param){
        .grav = s->gravity,
        .atol = s->acc_tol,
        .dtmax = s->dt_max,
        .ranges = {s->ranges[0], s->ranges[1], s->ranges[2]},
        .comp = s->bias_compensation ? 1.0 : 0.0,
        .degen = 1e-6 * (n * n),
        .ns = s->gyro_bias ? 6.0 : 3.0,
        .gn2 = s->gyro_noise * s->gyro_noise,
        .gbn2 = s->gyro_bias_noise * s->gyro_bias_noise,
        .ta2 = s->tau_acc * s->tau_acc,
        .tm2 = s->tau_mag * s->tau_mag,
        .agate = s->acc_gate,
        .asoft = s->acc_soft,
        .mngate = s->mag_norm_gate,
        .mdgate = s->mag_dip_gate,
        .mnsoft = s->mag_norm_soft,
        .mdsoft = s->mag_dip_soft,
        .p0 = {s->P0[0], s->P0[1], s->P0[2]},
        .vb0 = s->bias_std0 * s->bias_std0,
        .conf2 = s->bias_confidence * s->bias_confidence,
        .alp = s->acc_lowpass,
        .block = s->bias_lock,
        .floor = s->bias_floor * n,
        .holdt = s->acc_hold * s->acc_lowpass,
        .bdir = s->bias_directions ? 1.0 : 0.0,
        .huc = s->horizontal_until_confident ? 1.0 : 0.0,
        .has_ell = s->ellipsoid ? 1.0 : 0.0,
        .has_rest = has_rest ? 1.0 : 0.0,
        .mdelay = s->mag_delay,
        .histep = s->hard_iron_step ? 1.0 : 0.0,
        .rhold = s->rest_hold ? 1.0 : 0.0,
        .rbs2 = s->rest_bias_std * s->rest_bias_std,
        .rgn2 = s->rest_gyro_noise * s->rest_gyro_noise,
        .hor = s->horizontal_mag ? 1.0 : 0.0,
        .mgu = {s->mag_ref[0] / n, s->mag_ref[1] / n, s->mag_ref[2] / n},
        .mgh = {hor ? s->mag_ref[0] / hn : 0.0, hor ? s->mag_ref[1] / hn : 0.0, 0.0},
        .dipref = fa_asin(dip),
        .mghn = hn,
        .mgn = n,
        .decl = fa_atan2(s->mag_ref[1], s->mag_ref[0]),
        .alst = s->acc_lowpass / (double)s->acc_lowpass_order,
        .al2 = s->acc_lowpass_order == 2 ? 1.0 : 0.0,
        .ranc2 = gb < INFINITY ? FA_FMQ_REANCHOR_CHORD2 : INFINITY, /* gate=False: never */
        .rgto = s->gate_timeout,
        .bopen = FA_FMQ_BIAS_OPEN_TAUS * s->tau_mag,
    };
    /* EllipsoidFit._params(), RestDetector._params(): zeros without them */
    *FA_BLOCK(ELLIPSOID_PARAM, eprm) = s->ellipsoid ? (fa_ellipsoid_param){
        .prior2 = s->ell_prior * s->ell_prior,
        .minrate = s->ell_min_rate,
        .warm = s->ell_warm_time,
        .ratio2 = s->ell_max_ratio * s->ell_max_ratio,
        .minexc = s->ell_min_excitation,
        .resgate = s->ell_residual_gate,
        .drift2 = s->ell_max_drift * s->ell_max_drift,
    } : (fa_ellipsoid_param){0};
    *FA_BLOCK(REST_PARAM, rprm) = has_rest ? (fa_rest_param){
        .tau = s->rest_tau,
        .gth2 = s->rest_gyro_th * s->rest_gyro_th,
        .ath2 = s->rest_acc_th * s->rest_acc_th,
        .mint = s->rest_min_time,
        .clip = s->rest_bias_clip,
    } : (fa_rest_param){0};
    /* MagBiasKF(q_field, q_bias, r, bias0, bias_std0, gate, gate_timeout, gate_sync) */
    *FA_BLOCK(BIAS_PARAM, bprm) = (fa_bias_param){
        .qf = s->bias_q_field,
        .qb = s->bias_q_bias,
        .r = s->bias_r,
        .vb0 = s->bias_filter_std0 * s->bias_filter_std0,
        .b0 = {s->bias0[0], s->bias0[1], s->bias0[2]},
        .gate = gb,
        .gto = s->gate_timeout,
        .gsync = s->gate_sync * s->gate_sync,
    };
    fa_guard_params(bprm, n); /* Estimator.set_mag_ref: guard.guard_params, plausible.plausible_params */
    fa_plausible_params(bprm, s->mag_ref[2] / n);
    return fa__stale_settings(bprm, s->stale_time, s->stale_angle, which);
}

FA_SETUP FA_API int fa_fmq_reset(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                        const double *bprm, const double *x0)
{
    fa_bias_reset(bs, bprm);
    fa_fmq_reset_state(xs, es, rs, prm, eprm);
    if (x0 != NULL)
        fa_fmq_init(xs, prm, x0[0], x0[1], x0[2]);
    return FA_NOT_INITIALISED;
}
