/* methods.c - the methods of the AttitudeEstimator model (see model.h and README.md): the table
 * FA_METHODS, whose entry the parameter `method` selects, made from the method list
 * (fieldahrs_methods.h), and each method's adapter from the FMU variables to the kernel's settings
 * and parameter vectors (docs/adding-a-method.md). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

/* ------------------------------------------------------------------ the methods
 * One adapter per method: its settings struct (fieldahrs_params.h) from the FMU variables, then
 * the kernel's fa_<m>_params.  FA_FIT(n) is n, and does not compile when n > FA_MAX_VECTOR. */
#define FA_FIT(n) ((int)(sizeof(char[(n) <= FA_MAX_VECTOR ? 1 : -1]) - 1 + (n)))

/* the settings every method takes from the FMU variables (x0 goes to the reset instead): the other
 * settings keep the class's defaults */
static void fa__common_settings(const double *v, const double mag_ref[3], fa_fm_settings *st)
{
    fa_fm_settings_default(st);
    st->mag_ref[0] = mag_ref[0];
    st->mag_ref[1] = mag_ref[1];
    st->mag_ref[2] = mag_ref[2];
    st->bias_compensation = v[FA_V_bias_compensation] != 0.0;
    st->gravity = v[FA_V_gravity];
    st->acc_tol = v[FA_V_acc_tol];
    st->dt_max = v[FA_V_dt_max];
    st->ranges[0] = v[FA_V_gyro_range];
    st->ranges[1] = v[FA_V_acc_range];
    st->ranges[2] = v[FA_V_mag_range];
    st->bias_q_field = v[FA_V_bias_q_field];
    st->bias_q_bias = v[FA_V_bias_q_bias];
    st->bias_r = v[FA_V_bias_r];
    st->bias_std0 = v[FA_V_bias_std0];
    st->gate_alpha = v[FA_V_gate] != 0.0 ? v[FA_V_gate_alpha] : 0.0;   /* gate=false: gate=False */
    st->gate_timeout = v[FA_V_gate_timeout];
    st->gate_sync = v[FA_V_gate_sync];
    st->stale_time = v[FA_V_stale_time];
    st->stale_angle = v[FA_V_stale_angle];
}

/* FM (fa_fm_settings): the common keywords and FM's own, Q, r_acc, r_mag, horizontal_mag */
static void fa__fm_settings(const double *v, const double mag_ref[3], fa_fm_settings *st)
{
    fa__common_settings(v, mag_ref, st);
    st->horizontal_mag = v[FA_V_horizontal_mag] != 0.0;
    st->Q[0] = v[FA_V_q_roll];
    st->Q[1] = v[FA_V_q_pitch];
    st->Q[2] = v[FA_V_q_yaw];
    st->r_acc = v[FA_V_r_acc];
    st->r_mag = v[FA_V_r_mag];
}

static int fa__fm_params(const double *v, const double mag_ref[3], double *prm, double *bprm, const char **which)
{
    fa_fm_settings st;
    fa__fm_settings(v, mag_ref, &st);
    return fa_fm_params(&st, prm, bprm, which);
}

/* EKF and SR (fa_ekf_settings): the common keywords, Q (q_roll, q_pitch, q_yaw) and r_roll,
 * r_pitch, r_yaw (as _method_kwargs; r_acc, r_mag, horizontal_mag do not reach them) */
static void fa__ekf_settings(const double *v, const double mag_ref[3], fa_ekf_settings *st)
{
    fa_ekf_settings_default(st);
    fa__common_settings(v, mag_ref, &st->base);
    st->base.Q[0] = v[FA_V_q_roll];
    st->base.Q[1] = v[FA_V_q_pitch];
    st->base.Q[2] = v[FA_V_q_yaw];
    st->r_roll = v[FA_V_r_roll];
    st->r_pitch = v[FA_V_r_pitch];
    st->r_yaw = v[FA_V_r_yaw];
}

static int fa__ekf_params(const double *v, const double mag_ref[3], double *prm, double *bprm, const char **which)
{
    fa_ekf_settings st;
    fa__ekf_settings(v, mag_ref, &st);
    return fa_ekf_params(&st, prm, bprm, which);
}

static int fa__sr_params(const double *v, const double mag_ref[3], double *prm, double *bprm, const char **which)
{
    fa_ekf_settings st;
    fa__ekf_settings(v, mag_ref, &st);
    return fa_sr_params(&st, prm, bprm, which);
}

/* CF (fa_cf_settings): the common keywords and tau = cf_tau (CF(tau=): its Q stays the class's) */
static int fa__cf_params(const double *v, const double mag_ref[3], double *prm, double *bprm, const char **which)
{
    fa_cf_settings st;
    int rc;
    fa_cf_settings_default(&st);
    fa__common_settings(v, mag_ref, &st.base);
    st.tau = v[FA_V_cf_tau];
    rc = fa_cf_params(&st, prm, bprm, which);
    if (rc != FA_PRM_OK && strcmp(*which, "tau") == 0)
        *which = "cf_tau";                  /* the FMU variable's name */
    return rc;
}

/* NECF (fa_necf_settings): the common keywords, kp = necf_kp, ki = necf_ki (k_acc, k_mag: NECF's) */
static int fa__necf_params(const double *v, const double mag_ref[3], double *prm, double *bprm, const char **which)
{
    fa_necf_settings st;
    int rc;
    fa_necf_settings_default(&st);
    fa__common_settings(v, mag_ref, &st.base);
    st.kp = v[FA_V_necf_kp];
    st.ki = v[FA_V_necf_ki];
    rc = fa_necf_params(&st, prm, bprm, which);
    if (rc != FA_PRM_OK && (strcmp(*which, "kp") == 0 || strcmp(*which, "ki") == 0))
        *which = (*which)[1] == 'p' ? "necf_kp" : "necf_ki";   /* the FMU variables' names */
    return rc;
}

/* NECF's integral term b (NECF.gyro_bias: the rate integrated is gyro - b, rad/s) */
static void fa__necf_gyro_bias(const double *xs, const double *prm, double b[3])
{
    (void)prm;
    b[0] = xs[FA_NECF_B];
    b[1] = xs[FA_NECF_B + 1];
    b[2] = xs[FA_NECF_B + 2];
}

/* FMQ (fa_fmq_settings): the settings FMQ takes from the FMU variables (FMQ's own defaults for
 * the rest).  FMQ has four state vectors (FMQ, ellipsoid fit, rest detector; bias filter) and four
 * parameter vectors: the first three of each kind lie one after the other in the method's xs and
 * prm (FA_FMQ_XS, FA_FMQ_PRM), the bias filter's in bs and bprm as for every method. */
#define FA_FMQ_ES FMQ_STATE_SIZE
#define FA_FMQ_RS (FMQ_STATE_SIZE + ELLIPSOID_STATE_SIZE)
#define FA_FMQ_XS (FMQ_STATE_SIZE + ELLIPSOID_STATE_SIZE + REST_STATE_SIZE)
#define FA_FMQ_EP FMQ_PARAM_SIZE
#define FA_FMQ_RP (FMQ_PARAM_SIZE + ELLIPSOID_PARAM_SIZE)
#define FA_FMQ_PRM (FMQ_PARAM_SIZE + ELLIPSOID_PARAM_SIZE + REST_PARAM_SIZE)

static int fa__fmq_params(const double *v, const double mag_ref[3], double *prm, double *bprm, const char **which)
{
    fa_fmq_settings st;
    int rc;
    fa_fmq_settings_default(&st);
    st.mag_ref[0] = mag_ref[0];
    st.mag_ref[1] = mag_ref[1];
    st.mag_ref[2] = mag_ref[2];
    st.bias_compensation = v[FA_V_bias_compensation] != 0.0;
    st.horizontal_mag = v[FA_V_horizontal_mag] != 0.0;
    st.rest = v[FA_V_rest_detection] != 0.0;
    st.mag_delay = v[FA_V_mag_delay];
    st.hard_iron_step = v[FA_V_hard_iron_step] != 0.0;
    st.gravity = v[FA_V_gravity];
    st.acc_tol = v[FA_V_acc_tol];               /* the FMU passes its acc_tol (FMQ's own default is inf) */
    st.dt_max = v[FA_V_dt_max];
    st.ranges[0] = v[FA_V_gyro_range];
    st.ranges[1] = v[FA_V_acc_range];
    st.ranges[2] = v[FA_V_mag_range];
    st.gate_alpha = v[FA_V_gate] != 0.0 ? v[FA_V_gate_alpha] : 0.0;
    st.gate_timeout = v[FA_V_gate_timeout];
    st.gate_sync = v[FA_V_gate_sync];
    st.stale_time = v[FA_V_stale_time];
    st.stale_angle = v[FA_V_stale_angle];
    st.bias_q_field = v[FA_V_bias_q_field];
    st.bias_q_bias = v[FA_V_bias_q_bias];
    st.bias_r = v[FA_V_bias_r];
    st.bias_filter_std0 = v[FA_V_bias_std0];
    st.acc_lowpass = v[FA_V_acc_lowpass];
    st.acc_lowpass_order = (int)v[FA_V_acc_lowpass_order];
    st.bias_std0 = v[FA_V_gyro_bias_std0];      /* FMQ's bias_std0: the gyro bias's prior */
    rc = fa_fmq_params(&st, prm, prm + FA_FMQ_EP, prm + FA_FMQ_RP, bprm, which);
    /* FMQ checks its bias_std0 (the FMU's gyro_bias_std0) before the bias filter's (the FMU's bias_std0),
     * under the same name */
    if (rc != FA_PRM_OK && strcmp(*which, "bias_std0") == 0 && !(isfinite(st.bias_std0) && st.bias_std0 > 0.0))
        *which = "gyro_bias_std0";
    return rc;
}

static int fa__fmq_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0)
{
    return fa_fmq_reset(xs, xs + FA_FMQ_ES, xs + FA_FMQ_RS, bs, prm, prm + FA_FMQ_EP, bprm, x0);
}

static int fa__fmq_step(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                        double *out)
{
    return fa_fmq_step_out(xs, xs + FA_FMQ_ES, xs + FA_FMQ_RS, bs, prm, prm + FA_FMQ_EP, prm + FA_FMQ_RP, bprm, u,
                           dt, out);
}

/* FMQ's gyro-bias state (FMQ.gyro_bias_estimate: the rate integrated is gyro - b, rad/s); 0 without
 * gyro_bias (3 error states) */
static void fa__fmq_gyro_bias(const double *xs, const double *prm, double b[3])
{
    int on = prm[FA_QP_NS] == 6.0;
    b[0] = on ? xs[FA_Q_BG] : 0.0;
    b[1] = on ? xs[FA_Q_BG + 1] : 0.0;
    b[2] = on ? xs[FA_Q_BG + 2] : 0.0;
}

/* the adapter of each FA_PLAIN method of the list (no FMU parameter of its own): the common
 * settings, then its fa_<m>_params */
#define FA__ADAPTER(id, NAME, m, XS, PRM, kind, gyro_bias, doc) FA__ADAPTER_##kind(m)
#define FA__ADAPTER_FA_PLAIN(m)                                                                                    \
    static int fa__##m##_params(const double *v, const double mag_ref[3], double *prm, double *bprm,              \
                                const char **which)                                                               \
    {                                                                                                             \
        fa_fm_settings st;                                                                                        \
        fa__common_settings(v, mag_ref, &st);                                                                     \
        return fa_##m##_params(&st, prm, bprm, which);                                                            \
    }
#define FA__ADAPTER_FA_FLAT(m)
#define FA__ADAPTER_FA_OWN(m)
FA_METHODS(FA__ADAPTER)
#undef FA__ADAPTER

/* THE TABLE, one entry per method of the list (fieldahrs_methods.h): an FA_FLAT method's adapter
 * fa__<m>_params is above, an FA_PLAIN one's generated; an FA_OWN method (FMQ) has its sizes
 * FA_<NAME>_XS, FA_<NAME>_PRM and its wrappers fa__<m>_params, _reset, _step above.  An id not in
 * it is refused at ExitInitializationMode, naming the parameter `method`. */
#define FA__GYRO_BIAS_0(f) NULL
#define FA__GYRO_BIAS_1(f) f
#define FA__ROW(id, NAME, m, XS, PRM, kind, gyro_bias, doc) FA__ROW_##kind(id, #NAME, m, NAME, XS, PRM, gyro_bias)
#define FA__ROW_FA_FLAT(id, name, m, NAME, XS, PRM, gb)                                                            \
    {id, name, FA_FIT(XS), FA_FIT(BIAS_STATE_SIZE), FA_FIT(PRM), FA_FIT(BIAS_PARAM_SIZE), fa__##m##_params,          \
     fa_##m##_reset, fa_##m##_step_out, fa_##m##_outputs, FA__GYRO_BIAS_##gb(fa__##m##_gyro_bias)},
#define FA__ROW_FA_PLAIN(id, name, m, NAME, XS, PRM, gb)                                                           \
    {id, name, FA_FIT(XS), FA_FIT(BIAS_STATE_SIZE), FA_FIT(PRM), FA_FIT(BIAS_PARAM_SIZE), fa__##m##_params,          \
     fa_##m##_reset, fa_##m##_step_out, fa_##m##_outputs, FA__GYRO_BIAS_##gb(fa_##m##_gyro_bias)},
#define FA__ROW_FA_OWN(id, name, m, NAME, XS, PRM, gb)                                                             \
    {id, name, FA_FIT(FA_##NAME##_XS), FA_FIT(BIAS_STATE_SIZE), FA_FIT(FA_##NAME##_PRM), FA_FIT(BIAS_PARAM_SIZE),    \
     fa__##m##_params, fa__##m##_reset, fa__##m##_step, fa_##m##_outputs, FA__GYRO_BIAS_##gb(fa__##m##_gyro_bias)},
static const fa_method FA_METHODS[] = {FA_METHODS(FA__ROW)};
#undef FA__ROW
#define FA_NREGISTERED ((int)(sizeof FA_METHODS / sizeof FA_METHODS[0]))

/* the 13 outputs of every method are those of FM (roll .. yaw_std) */
typedef char fa__outputs_are_13[(FM_OUTPUT_SIZE == FA_V_status - FA_V_roll) ? 1 : -1];

const fa_method *fa_method_find(int id)
{
    int i;
    for (i = 0; i < FA_NREGISTERED; i++)
        if (FA_METHODS[i].id == id)
            return &FA_METHODS[i];
    return NULL;
}

/* what a method's parameter builder refused (its FA_PRM_ code), for the messages */
const char *fa__prm_why(int rc)
{
    return rc == FA_PRM_TOO_LARGE ? "too large" : rc == FA_PRM_NOT_POSITIVE ? "not positive"
           : rc == FA_PRM_NOT_FINITE ? "not finite" : rc == FA_PRM_NOT_PROBABILITY ? "not in (0, 1)"
           : rc == FA_PRM_BELOW_ONE ? "below 1" : "not allowed";
}

/* the registered methods, for the refusal message: "[1, 2, ...] (1=FM, 2=EKF, ...)" */
void fa__registered(char *buf, size_t n)
{
    size_t k = 0;
    int i;
    buf[0] = '\0';
    for (i = 0; i < FA_NREGISTERED && k < n; i++)
        k += (size_t)snprintf(buf + k, n - k, "%s%d%s", i ? ", " : "[", FA_METHODS[i].id,
                              i == FA_NREGISTERED - 1 ? "] (" : "");
    for (i = 0; i < FA_NREGISTERED && k < n; i++)
        k += (size_t)snprintf(buf + k, n - k, "%s%d=%s%s", i ? ", " : "", FA_METHODS[i].id, FA_METHODS[i].name,
                              i == FA_NREGISTERED - 1 ? ")" : "");
}
