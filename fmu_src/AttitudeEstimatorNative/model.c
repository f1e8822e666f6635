/* model.c - the AttitudeEstimator model (see model.h and README.md).  The methods are the entries
 * of the table FA_METHODS below; one doStep is one call of the running method's step (kernel
 * fa_<m>_step and fa_<m>_outputs) with dt = the communication step size. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "fa_bounds.h"

/* ------------------------------------------------------------------ the variable table */
typedef struct {
    const char *name;
    int type, kind;
    double start;
} fa_var;

#define FA__ROW(name, type, kind, unit, start, desc) {#name, FA_TYPE_##type, FA_KIND_##kind, (double)(start)},
static const fa_var FA_VARS[FA_NV] = {FA_VARIABLES(FA__ROW)};
#undef FA__ROW

const char *fa_var_name(unsigned int vr) { return vr < FA_NV ? FA_VARS[vr].name : "?"; }
int fa_var_type(unsigned int vr) { return vr < FA_NV ? FA_VARS[vr].type : -1; }
int fa_var_kind(unsigned int vr) { return vr < FA_NV ? FA_VARS[vr].kind : -1; }

static const char *const FA_TYPE_NAMES[3] = {"Real", "Integer", "Boolean"};

/* the status bits logged by episode (model.h: fa_episode): each kind's bit, name and meaning; startup
 * 1 for the kinds that are part of a normal start (the gates and disturbance tests while the bias
 * filter converges), which are not logged in the first FA_STARTUP seconds after the filter starts
 * (an episode still on after that is logged then, with its start time) */
static const struct {
    int bit, startup;
    const char *kind, *what;
} FA_FAULTS[FA_NFAULT] = {
    {FA_GYRO_INVALID, 0, "GYRO_INVALID", "gyro input NaN/Inf or saturated: attitude held, uncertainty grows"},
    {FA_ACC_INVALID, 0, "ACC_INVALID", "accelerometer input NaN/Inf, zero or saturated: not used"},
    {FA_ACC_NORM, 0, "ACC_NORM", "|acc| far from g (vehicle accelerating): accelerometer not used"},
    {FA_MAG_INVALID, 0, "MAG_INVALID", "magnetometer input NaN/Inf, zero or saturated: not used"},
    {FA_MAG_DEGENERATE, 0, "MAG_DEGENERATE", "bias-compensated or horizontal magnetic field ~ 0: not used"},
    {FA_DT_INVALID, 0, "DT_INVALID", "communication step <= 0: sample ignored"},
    {FA_DT_GAP, 0, "DT_GAP", "communication step > dt_max: treated as a data gap, covariance reset"},
    {FA_PITCH_GUARD, 0, "PITCH_GUARD", "pitch reached the +-90 deg guard of the Euler state: clamped"},
    {FA_NOT_INITIALISED, 1, "NOT_INITIALISED", "waiting for a valid accelerometer and magnetometer sample to initialise"},
    {FA_COV_RESET, 0, "COV_RESET", "covariance lost positive definiteness and was reset"},
    {FA_SATURATED, 0, "SATURATED", "a sensor component reached its range (gyro_range, acc_range, mag_range): that "
                                   "sensor not used"},
    {4096, 1, "MAG_DISTURBED", "magnetic field norm or dip far from the reference: magnetometer not used"},
    {8192, 1, "ACC_DISTURBED", "|acc| far from g in the low-pass: accelerometer not used"},
    {FA_ACC_GATED, 1, "ACC_GATED", "accelerometer innovation beyond the chi-square gate: not used"},
    {FA_MAG_GATED, 1, "MAG_GATED", "magnetometer innovation beyond the chi-square gate: not used"},
    {FA_GATE_REANCHOR, 1, "GATE_REANCHOR", "a gate rejected one sensor for longer than gate_timeout: filter re-anchored on it"},
    {FA_GYRO_STALE, 0, "GYRO_STALE", "gyro stale (its inputs repeat bit for bit while the other sensors show motion): "
                                     "not used until they change"},
    {FA_ACC_STALE, 0, "ACC_STALE", "accelerometer stale (its inputs repeat bit for bit while the gyro shows motion): "
                                   "not used until they change"},
    {FA_MAG_STALE, 0, "MAG_STALE", "magnetometer stale (its inputs repeat bit for bit while the gyro shows motion): "
                                   "not used until they change"},
    {FA_DEGRADED, 1, "DEGRADED", "estimate not trustworthy (the field disagrees with the attitude): see the *_std outputs"},
    {FA_HARD_IRON_CHANGED, 0, "HARD_IRON_CHANGED", "the magnetometer's hard iron changed: the bias estimate took the "
                                                   "lasting offset"},
    {FA_IMPLAUSIBLE, 0, "IMPLAUSIBLE", "the first 2 s of inputs look like a unit or wiring error"},
};

/* plausible.CAUSES: the likely cause of IMPLAUSIBLE, by the code the kernel keeps (FA_PL_CAUSE) */
static const char *const FA_CAUSES[6] = {
    "", "magnetometer in Gauss? its field is about 1/100 of mag_ref's norm (1 G = 100 uT)",
    "magnetometer in nT? its field is about 1000 times mag_ref's norm",
    "gyro in deg/s? in rad/s it turns the accelerometer far from where it is measured, in deg/s it fits",
    "gyro scale or wiring? it turns the accelerometer by more than 20 deg while it stays put",
    "magnetometer axis of the wrong sign? the field's dip has the other sign than mag_ref's"};

/* episodes: a bit clear for FA_EPISODE_HOLD s ends its episode (flicker within is one episode); at
 * most one logged start per kind in FA_EPISODE_GAP s; the start-up kinds quiet for FA_STARTUP s */
#define FA_EPISODE_HOLD 1.0
#define FA_EPISODE_GAP 10.0
#define FA_STARTUP 10.0

#define FA_INVALID_PARAMETERS 2048
static const char *const FA_METHOD_NAMES[7] = {"", "FM", "EKF", "CF", "NECF", "SR", "FMQ"};

/* ------------------------------------------------------------------ logging */
/* the log categories of the model description, in the order of the FA_LOG_* bits */
static const char *const FA_LOG_NAMES[FA_NLOG] = {"logStatusError", "logStatusWarning", "logEvents"};

static unsigned int fa__log_bit(const char *category)
{
    int i;
    for (i = 0; i < FA_NLOG; i++)
        if (strcmp(category, FA_LOG_NAMES[i]) == 0)
            return 1u << i;
    return FA_LOG_ERROR;
}

void fa_model_log(fa_model *m, fa_status status, const char *category, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    (void)status;
    if (m->log == NULL || category == NULL || !(m->log_on & fa__log_bit(category)))
        return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    m->log(m->log_env, status, category, buf);
}

#define LOG_ERROR(m, ...) fa_model_log((m), FA_ERROR, "logStatusError", __VA_ARGS__)
#define LOG_WARNING(m, ...) fa_model_log((m), FA_WARNING, "logStatusWarning", __VA_ARGS__)

/* ------------------------------------------------------------------ life cycle */
static void fa__start_values(fa_model_state *s)
{
    int i;
    memset(s, 0, sizeof *s);
    for (i = 0; i < FA_NV; i++)
        s->v[i] = FA_VARS[i].start;
    s->mode = FA_MODE_INSTANTIATED;
}

void fa_model_init(fa_model *m, const char *instance_name, fa_log_fn log, void *log_env, int logging_on)
{
    int i;
    m->log = log;
    m->log_env = log_env;
    m->log_on = logging_on ? FA_LOG_ALL : FA_LOG_ERROR;
    m->stop_defined = 0;
    m->stop_time = 0.0;
    m->dt_max_unchecked = 0;
    m->name[0] = '\0';
    if (instance_name != NULL) {
        strncpy(m->name, instance_name, sizeof m->name - 1);
        m->name[sizeof m->name - 1] = '\0';
    }
    for (i = 0; i < FA_STATE_SLOTS; i++)
        m->slot_used[i] = 0;
    fa__start_values(&m->s);
}

void fa_model_reset(fa_model *m)
{
    fa__start_values(&m->s);
    m->stop_defined = 0;
    m->stop_time = 0.0;
}

fa_status fa_model_enter_init(fa_model *m, double start_time)
{
    if (m->s.mode != FA_MODE_INSTANTIATED) {
        LOG_ERROR(m, "EnterInitializationMode is only allowed right after instantiation or reset");
        return FA_ERROR;
    }
    m->s.time = start_time;
    m->s.mode = FA_MODE_INIT;
    return FA_OK;
}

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

/* THE TABLE: a method is registered by its line here (and its adapter above); until then its id
 * is refused at ExitInitializationMode, naming the parameter `method`.  The builder
 * (fieldahrs.fmu.native_fmu.registered_methods) reads the ids and names of this table. */
static const fa_method FA_METHODS[] = {
    {1, "FM", FA_FIT(FM_STATE_SIZE), FA_FIT(BIAS_STATE_SIZE), FA_FIT(FM_PARAM_SIZE), FA_FIT(BIAS_PARAM_SIZE),
     fa__fm_params, fa_fm_reset, fa_fm_step_out, fa_fm_outputs, NULL},
    {2, "EKF", FA_FIT(FM_STATE_SIZE), FA_FIT(BIAS_STATE_SIZE), FA_FIT(EKF_PARAM_SIZE), FA_FIT(BIAS_PARAM_SIZE),
     fa__ekf_params, fa_ekf_reset, fa_ekf_step_out, fa_ekf_outputs, NULL},
    {3, "CF", FA_FIT(CF_STATE_SIZE), FA_FIT(BIAS_STATE_SIZE), FA_FIT(CF_PARAM_SIZE), FA_FIT(BIAS_PARAM_SIZE),
     fa__cf_params, fa_cf_reset, fa_cf_step_out, fa_cf_outputs, NULL},
    {4, "NECF", FA_FIT(NECF_STATE_SIZE), FA_FIT(BIAS_STATE_SIZE), FA_FIT(NECF_PARAM_SIZE), FA_FIT(BIAS_PARAM_SIZE),
     fa__necf_params, fa_necf_reset, fa_necf_step_out, fa_necf_outputs,
     fa__necf_gyro_bias},
    {5, "SR", FA_FIT(FM_STATE_SIZE), FA_FIT(BIAS_STATE_SIZE), FA_FIT(EKF_PARAM_SIZE), FA_FIT(BIAS_PARAM_SIZE),
     fa__sr_params, fa_sr_reset, fa_sr_step_out, fa_sr_outputs, NULL},
    {6, "FMQ", FA_FIT(FA_FMQ_XS), FA_FIT(BIAS_STATE_SIZE), FA_FIT(FA_FMQ_PRM), FA_FIT(BIAS_PARAM_SIZE),
     fa__fmq_params, fa__fmq_reset, fa__fmq_step, fa_fmq_outputs,
     fa__fmq_gyro_bias},
};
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

/* refuse: the message (naming the parameter) is logged and kept */
static fa_status fa__refuse(fa_model *m, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m->s.failed, sizeof m->s.failed, fmt, ap);
    va_end(ap);
    LOG_ERROR(m, "%s", m->s.failed);
    m->s.mode = FA_MODE_FAILED;
    m->s.v[FA_V_status] = FA_INVALID_PARAMETERS;
    return FA_ERROR;
}

/* why x is refused, in the words of Fmi2Slave.check_finite (fieldahrs/fmu/fmi.py): NULL = ok */
static const char *fa__why(double x, int positive, int nonneg)
{
    if (!isfinite(x))
        return "must be a finite number";
    if (positive && !(x > 0.0))
        return "must be positive";
    if (nonneg && x < 0.0)
        return "must not be negative";
    return NULL;
}

/* the check of one parameter at ExitInitializationMode: 0 = ok, else refused */
static int fa__check(fa_model *m, int vr, int positive, int nonneg)
{
    double x = m->s.v[vr];
    const char *why = fa__why(x, positive, nonneg);
    if (why != NULL) {
        fa__refuse(m, "parameter %s: %s, got %.17g", FA_VARS[vr].name, why, x);
        return 1;
    }
    return 0;
}

/* the parameter bounds (fa_bounds.h, generated from fieldahrs/bounds.py, where each bound's reason
 * is): a value outside [lo, hi] is refused, as are NaN and the infinities */
typedef struct {
    int vr;
    double lo, hi;
} fa_bound;

#define FA__BOUND(name, lo, hi) {FA_V_##name, (lo), (hi)},
static const fa_bound FA_BOUND[] = {FA_BOUNDS(FA__BOUND)};
#undef FA__BOUND
#define FA_NBOUND ((int)(sizeof FA_BOUND / sizeof FA_BOUND[0]))

/* why x is refused for the bound b (into buf), or NULL when it lies in it */
static const char *fa__bound_why(const fa_bound *b, double x, char *buf, size_t n)
{
    if (!isfinite(x))
        return "must be a finite number";
    if (x >= b->lo && x <= b->hi)
        return NULL;
    snprintf(buf, n, "must be in [%g, %g]", b->lo, b->hi);
    return buf;
}

/* the bound of a value reference, NULL without one */
static const fa_bound *fa__bound_of(int vr)
{
    int i;
    for (i = 0; i < FA_NBOUND; i++)
        if (FA_BOUND[i].vr == vr)
            return &FA_BOUND[i];
    return NULL;
}

/* what a method's parameter builder refused (its FA_PRM_ code), for the messages */
static const char *fa__prm_why(int rc)
{
    return rc == FA_PRM_TOO_LARGE ? "too large" : rc == FA_PRM_NOT_POSITIVE ? "not positive"
           : rc == FA_PRM_NOT_FINITE ? "not finite" : rc == FA_PRM_NOT_PROBABILITY ? "not in (0, 1)"
           : rc == FA_PRM_BELOW_ONE ? "below 1" : "not allowed";
}

/* the parameters that must be non-negative or positive: checked at ExitInitializationMode in this order
 * (the first refused one is reported) and at every tunable change */
static const int FA_NONNEG[] = {FA_V_q_roll, FA_V_q_pitch, FA_V_q_yaw, FA_V_bias_q_field, FA_V_bias_q_bias};
static const int FA_POSITIVE[] = {FA_V_r_acc, FA_V_r_mag, FA_V_r_roll, FA_V_r_pitch, FA_V_r_yaw, FA_V_cf_tau,
                                  FA_V_bias_r, FA_V_bias_std0, FA_V_dt_max, FA_V_gravity, FA_V_acc_tol,
                                  FA_V_gyro_range, FA_V_acc_range, FA_V_mag_range, FA_V_gate_timeout};
static const int FA_NONNEG2[] = {FA_V_necf_kp, FA_V_necf_ki, FA_V_gate_sync};

/* gyro_bias_x/y/z: the running method's gyro-bias estimate (0 without one) */
static void fa__publish_gyro_bias(fa_model_state *s)
{
    double b[3] = {0.0, 0.0, 0.0};
    if (s->method->gyro_bias != NULL)
        s->method->gyro_bias(s->xs, s->prm, b);
    s->v[FA_V_gyro_bias_x] = b[0];
    s->v[FA_V_gyro_bias_y] = b[1];
    s->v[FA_V_gyro_bias_z] = b[2];
}

static void fa__publish(fa_model_state *s)
{
    double out[FM_OUTPUT_SIZE];
    int i;
    s->method->outputs(s->xs, s->bs, s->prm, out);
    for (i = 0; i < FM_OUTPUT_SIZE; i++)
        s->v[FA_V_roll + i] = out[i];
    fa__publish_gyro_bias(s);
}

/* the registered methods, for the refusal message: "1 = FM, ..." */
static void fa__registered(char *buf, size_t n)
{
    size_t k = 0;
    int i;
    buf[0] = '\0';
    for (i = 0; i < FA_NREGISTERED && k < n; i++)
        k += (size_t)snprintf(buf + k, n - k, "%s%d = %s", i ? ", " : "", FA_METHODS[i].id, FA_METHODS[i].name);
}

fa_status fa_model_exit_init(fa_model *m)
{
    fa_model_state *s = &m->s;
    double *v = s->v, mref[3], x0[3], method = v[FA_V_method];
    const fa_method *me;
    const char *which;
    char reg[128], buf[64];
    int i, rc;
    if (s->mode != FA_MODE_INIT) {
        LOG_ERROR(m, "ExitInitializationMode is only allowed in initialisation mode");
        return FA_ERROR;
    }
    /* the checks, in order: the first refused parameter is the one reported */
    if (!(method >= 1 && method <= 6 && method == (double)(int)method))
        return fa__refuse(m, "parameter method: must be one of [1, 2, 3, 4, 5, 6] (1=FM, 2=EKF, 3=CF, 4=NECF, "
                             "5=SR, 6=FMQ), got %.17g", method);
    me = fa_method_find((int)method);
    if (me == NULL) {
        fa__registered(reg, sizeof reg);
        return fa__refuse(m, "parameter method: %d (%s) is not registered in this FMU (registered: %s)", (int)method,
                          FA_METHOD_NAMES[(int)method], reg);
    }
    for (i = 0; i < (int)(sizeof FA_NONNEG / sizeof FA_NONNEG[0]); i++)
        if (fa__check(m, FA_NONNEG[i], 0, 1))
            return FA_ERROR;
    for (i = 0; i < (int)(sizeof FA_POSITIVE / sizeof FA_POSITIVE[0]); i++)
        if (fa__check(m, FA_POSITIVE[i], 1, 0))
            return FA_ERROR;
    if (fa__check(m, FA_V_gate_alpha, 1, 0))
        return FA_ERROR;
    if (v[FA_V_gate] != 0.0 && !(v[FA_V_gate_alpha] < 1.0))
        return fa__refuse(m, "parameter gate_alpha: must be a probability in (0, 1), got %.17g", v[FA_V_gate_alpha]);
    for (i = 0; i < (int)(sizeof FA_NONNEG2 / sizeof FA_NONNEG2[0]); i++)
        if (fa__check(m, FA_NONNEG2[i], 0, 1))
            return FA_ERROR;
    if (fa__check(m, FA_V_mag_delay, 0, 1))
        return FA_ERROR;
    if (fa__check(m, FA_V_acc_lowpass, 0, 1) || fa__check(m, FA_V_gyro_bias_std0, 1, 0))
        return FA_ERROR;
    if (v[FA_V_acc_lowpass_order] != 1.0 && v[FA_V_acc_lowpass_order] != 2.0)
        return fa__refuse(m, "parameter acc_lowpass_order: must be 1 or 2, got %.17g", v[FA_V_acc_lowpass_order]);
    if (fa__check(m, FA_V_stale_time, 0, 1) || fa__check(m, FA_V_stale_angle, 1, 0))
        return FA_ERROR;
    if (!(v[FA_V_stale_angle] < 0.7853981633974483))     /* Estimator.stale_angle: below pi/4 */
        return fa__refuse(m, "parameter stale_angle: must be below pi/4 (45 deg), got %.17g", v[FA_V_stale_angle]);
    for (i = 0; i < 3; i++) {
        if (fa__check(m, FA_V_mag_ref_north + i, 0, 0))
            return FA_ERROR;
        mref[i] = v[FA_V_mag_ref_north + i];
    }
    if (fa_norm3(mref) < 1e-9)   /* the kernel's own test (Estimator.set_mag_ref) */
        return fa__refuse(m, "parameter mag_ref_north: the reference field (mag_ref_north, mag_ref_east, "
                             "mag_ref_down) is zero");
    if (v[FA_V_horizontal_mag] != 0.0 && fa_norm2(mref[0], mref[1]) < 1e-9)
        return fa__refuse(m, "parameter horizontal_mag: needs a reference field with a horizontal component");
    if (v[FA_V_init_from_fields] == 0.0)
        for (i = 0; i < 3; i++) {
            if (fa__check(m, FA_V_init_roll + i, 0, 0))
                return FA_ERROR;
            x0[i] = v[FA_V_init_roll + i];
        }
    for (i = 0; i < FA_NBOUND; i++) {       /* then every parameter against its bounds */
        const char *why = fa__bound_why(&FA_BOUND[i], v[FA_BOUND[i].vr], buf, sizeof buf);
        if (why != NULL)
            return fa__refuse(m, "parameter %s: %s, got %.17g", FA_VARS[FA_BOUND[i].vr].name, why,
                              v[FA_BOUND[i].vr]);
    }
    if (v[FA_V_horizontal_mag] != 0.0 && me->id != 1 && me->id != 6)
        LOG_WARNING(m, "horizontal_mag applies to FM only; ignored for %s", me->name);
    memset(s->xs, 0, sizeof s->xs);
    memset(s->bs, 0, sizeof s->bs);
    memset(s->prm, 0, sizeof s->prm);
    memset(s->bprm, 0, sizeof s->bprm);
    rc = me->params(v, mref, s->prm, s->bprm, &which);
    if (rc != FA_PRM_OK)
        return fa__refuse(m, "parameter %s: refused by the %s estimator (%s)", which, me->name, fa__prm_why(rc));
    for (i = 0; i < 3; i++)
        s->applied_mag_ref[i] = mref[i];
    s->method = me;
    v[FA_V_status] = me->reset(s->xs, s->bs, s->prm, s->bprm, v[FA_V_init_from_fields] == 0.0 ? x0 : NULL);
    fa__publish(s);
    s->failed[0] = '\0';
    s->tunable_dirty = 0;
    s->mode = FA_MODE_STEP;
    m->dt_max_unchecked = 1;
    return FA_OK;
}

/* dt_max against the host's step, which ExitInitializationMode cannot know: a first step longer
 * than dt_max would be a data gap, and so would every later one of that size (nothing propagated,
 * the covariance reset each step): refused, nothing computed; a later step within dt_max goes on */
fa_status fa_model_check_dt_max(fa_model *m, const char *fn, double h)
{
    if (!m->dt_max_unchecked)
        return FA_OK;
    if (h > m->s.v[FA_V_dt_max]) {
        LOG_ERROR(m, "%s: parameter dt_max: %.17g s is shorter than the first communicationStepSize %.17g s (every "
                  "step would be a data gap: DT_GAP, nothing propagated); nothing was computed", fn,
                  m->s.v[FA_V_dt_max], h);
        return FA_ERROR;
    }
    m->dt_max_unchecked = 0;
    return FA_OK;
}

/* The tunable parameters.  In Step Mode a set call that changes one is checked when it is made, as
 * ExitInitializationMode checks that parameter (fa__check: finite; the q_* and necf_* non-negative,
 * the r_* and cf_tau positive; within its bounds, FA_BOUND; the reference field non-zero, with a
 * horizontal component under horizontal_mag), then by the running method's parameter builder; a
 * refused call changes nothing (the values in use stay, and read back), an accepted one rebuilds
 * the parameter vector at once. */
static const int FA_TUNABLES[] = {FA_V_q_roll, FA_V_q_pitch, FA_V_q_yaw, FA_V_r_acc, FA_V_r_mag, FA_V_r_roll,
                                  FA_V_r_pitch, FA_V_r_yaw, FA_V_cf_tau, FA_V_necf_kp, FA_V_necf_ki,
                                  FA_V_mag_ref_north, FA_V_mag_ref_east, FA_V_mag_ref_down};

static int fa__in(const int *list, size_t n, int vr)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (list[i] == vr)
            return 1;
    return 0;
}

#define FA__IN(list, vr) fa__in((list), sizeof(list) / sizeof((list)[0]), (vr))

/* the tunable values v (the instance's, with the new ones of the call) checked; the running
 * method's parameter vector rebuilt from them into prm, the reference field into mref.  1: accepted;
 * 0: refused, logged naming fn and the parameter */
static int fa__tunables(fa_model *m, const char *fn, const double *v, double *prm, double mref[3])
{
    const fa_model_state *s = &m->s;
    const fa_method *me = s->method;
    double bprm[FA_MAX_VECTOR];
    const char *which, *why;
    char buf[64];
    int i, vr, rc;
    for (i = 0; i < (int)(sizeof FA_TUNABLES / sizeof FA_TUNABLES[0]); i++) {
        vr = FA_TUNABLES[i];
        why = fa__why(v[vr], FA__IN(FA_POSITIVE, vr), FA__IN(FA_NONNEG, vr) || FA__IN(FA_NONNEG2, vr));
        if (why == NULL && fa__bound_of(vr) != NULL)
            why = fa__bound_why(fa__bound_of(vr), v[vr], buf, sizeof buf);
        if (why != NULL) {
            LOG_ERROR(m, "%s: parameter %s: refused new value %.17g (%s); the value in use, %.17g, is kept", fn,
                      FA_VARS[vr].name, v[vr], why, s->v[vr]);
            return 0;
        }
    }
    for (i = 0; i < 3; i++)
        mref[i] = v[FA_V_mag_ref_north + i];
    if (fa_norm3(mref) < 1e-9 || (v[FA_V_horizontal_mag] != 0.0 && fa_norm2(mref[0], mref[1]) < 1e-9)) {
        LOG_ERROR(m, "%s: parameter mag_ref_north: refused the new reference field (%.17g, %.17g, %.17g): %s; the "
                  "field in use is kept", fn, mref[0], mref[1], mref[2],
                  fa_norm3(mref) < 1e-9 ? "it is zero" : "it has no horizontal component (horizontal_mag)");
        return 0;
    }
    /* the method's whole parameter vector again from the variables (as Python re-applies every
     * tunable keyword of the method); a method's adapter reads only what its class takes */
    rc = me->params(v, mref, prm, bprm, &which);
    if (rc != FA_PRM_OK) {
        LOG_ERROR(m, "%s: parameter %s: refused the new value by the %s estimator (%s); the values in use are kept",
                  fn, which, me->name, fa__prm_why(rc));
        return 0;
    }
    return 1;
}

/* the rebuilt parameter vector and reference field in use (the bias filter's parameters are fixed:
 * bprm unchanged) */
static void fa__commit_tunables(fa_model_state *s, const double *prm, const double mref[3])
{
    int i;
    for (i = 0; i < 3; i++)
        s->applied_mag_ref[i] = mref[i];
    memcpy(s->prm, prm, (size_t)s->method->prm_size * sizeof prm[0]);
    s->tunable_dirty = 0;
}

/* an FMU state image of an earlier build can carry tunable values set but not yet applied
 * (tunable_dirty): they are applied at its first doStep, or refused there, the old parameters kept */
static void fa__apply_tunables(fa_model *m)
{
    double prm[FA_MAX_VECTOR], mref[3];
    m->s.tunable_dirty = 0;
    if (fa__tunables(m, "DoStep", m->s.v, prm, mref))
        fa__commit_tunables(&m->s, prm, mref);
}

static void fa__episode(fa_model *m, int k, int st, double t, double h);

fa_status fa_model_do_step(fa_model *m, double t, double h)
{
    fa_model_state *s = &m->s;
    double u[9], out[FM_OUTPUT_SIZE];
    int st, i, k;
    if (s->mode == FA_MODE_FAILED) {
        if (!s->faults_logged) {
            s->faults_logged = 1;
            LOG_ERROR(m, "not computing: %s (logged once)", s->failed);
        }
        return FA_ERROR;
    }
    if (s->mode != FA_MODE_STEP) {
        LOG_ERROR(m, "DoStep is only allowed after ExitInitializationMode");
        return FA_ERROR;
    }
    if (s->tunable_dirty)
        fa__apply_tunables(m);
    for (i = 0; i < 9; i++)
        u[i] = s->v[FA_V_gyro_x + i];
    /* acc_valid / mag_valid false: no new sample of that sensor in this step, its inputs ignored */
    if (s->v[FA_V_acc_valid] == 0.0)
        u[3] = u[4] = u[5] = NAN;
    if (s->v[FA_V_mag_valid] == 0.0)
        u[6] = u[7] = u[8] = NAN;
    st = s->method->step(s->xs, s->bs, s->prm, s->bprm, u, h, out);
    /* base.no_sample: a sensor without a new sample has no INVALID bit (normal operation) */
    if (s->v[FA_V_acc_valid] == 0.0)
        st &= ~FA_ACC_INVALID;
    if (s->v[FA_V_mag_valid] == 0.0)
        st &= ~FA_MAG_INVALID;
    for (i = 0; i < FM_OUTPUT_SIZE; i++)
        s->v[FA_V_roll + i] = out[i];
    fa__publish_gyro_bias(s);
    s->v[FA_V_status] = st;
    s->time = t + h;
    if (!s->started && !(st & FA_NOT_INITIALISED)) {
        s->started = 1;
        s->t_started = t;
    }
    for (k = 0; k < FA_NFAULT; k++)
        fa__episode(m, k, st, t, h);
    return FA_OK;
}

/* the episode of kind k after the step from t over h with status st (FA_FAULTS, fa_episode) */
static void fa__episode(fa_model *m, int k, int st, double t, double h)
{
    fa_model_state *s = &m->s;
    fa_episode *e = &s->episode[k];
    if (st & FA_FAULTS[k].bit) {
        s->fault_count[k]++;
        if (!e->active) {
            e->active = 1;
            e->logged = 0;
            e->samples = 0;
            e->start = t;
            e->episodes++;
        }
        e->samples++;
        e->last = t + h;
        if (!e->logged && (!FA_FAULTS[k].startup || (s->started && t >= s->t_started + FA_STARTUP)) &&
            (e->episodes == e->quiet + 1 || !(t < e->logged_at + FA_EPISODE_GAP))) {
            char more[96] = "";
            if (e->quiet && e->episodes == e->quiet + 1)        /* none logged before */
                snprintf(more, sizeof more, "; %u earlier episode%s not logged", e->quiet, e->quiet == 1 ? "" : "s");
            else if (e->quiet)
                snprintf(more, sizeof more, "; %u shorter episode%s since t=%.6g s not logged", e->quiet,
                         e->quiet == 1 ? "" : "s", e->logged_at);
            const char *what = FA_FAULTS[k].what;
            if (FA_FAULTS[k].bit == FA_IMPLAUSIBLE) {
                double c = s->bs[FA_PL_CAUSE];
                what = c >= 1.0 && c <= 5.0 ? FA_CAUSES[(int)c] : what;
            }
            if (e->start < t)
                LOG_WARNING(m, "t=%.6g s: %s (%s since t=%.6g s%s)", t, FA_FAULTS[k].kind, what, e->start, more);
            else
                LOG_WARNING(m, "t=%.6g s: %s (%s%s)", t, FA_FAULTS[k].kind, what, more);
            e->logged = 1;
            e->logged_at = t;
            e->quiet = 0;
        }
    } else if (e->active && !(t + h < e->last + FA_EPISODE_HOLD)) {
        e->active = 0;
        if (e->logged)
            fa_model_log(m, FA_OK, "logEvents", "t=%.6g s: %s ended (from t=%.6g s, %u samples)", e->last,
                         FA_FAULTS[k].kind, e->start, e->samples);
        else
            e->quiet++;
    }
}

fa_status fa_model_terminate(fa_model *m)
{
    int i, j, k, done[FA_NFAULT] = {0};
    for (j = 0; j < FA_NFAULT; j++) {       /* in alphabetical order of the kind */
        k = -1;
        for (i = 0; i < FA_NFAULT; i++)
            if (!done[i] && (k < 0 || strcmp(FA_FAULTS[i].kind, FA_FAULTS[k].kind) < 0))
                k = i;
        done[k] = 1;
        if (m->s.fault_count[k] > 0)
            fa_model_log(m, FA_OK, "logEvents", "%s: %u samples in %u episode%s in total%s", FA_FAULTS[k].kind,
                         m->s.fault_count[k], m->s.episode[k].episodes, m->s.episode[k].episodes == 1 ? "" : "s",
                         m->s.episode[k].active ? " (the last still on)" : "");
    }
    m->s.mode = FA_MODE_TERMINATED;
    return FA_OK;
}

/* ------------------------------------------------------------------ the FMI contract
 * The glue checks every call with these before it acts: a refused call logs an Error naming the
 * FMI function and changes nothing. */
static const char *const FA_STATE_NAMES[FA_MODE_FAILED + 1] = {"Instantiated", "Initialization Mode", "Step Mode",
                                                                "Terminated", "Error"};

const char *fa_model_state_name(const fa_model *m)
{
    return m->s.mode >= 0 && m->s.mode <= FA_MODE_FAILED ? FA_STATE_NAMES[m->s.mode] : "?";
}

fa_status fa_model_allowed(fa_model *m, const char *fn, unsigned int mask)
{
    char allowed[128];
    size_t k = 0;
    int i;
    if (mask & (1u << m->s.mode))
        return FA_OK;
    allowed[0] = '\0';
    for (i = 0; i <= FA_MODE_FAILED; i++)
        if (mask & (1u << i))
            k += (size_t)snprintf(allowed + k, sizeof allowed - k, "%s%s", k ? ", " : "", FA_STATE_NAMES[i]);
    LOG_ERROR(m, "%s: not allowed in the state %s%s%s%s (allowed in: %s); nothing was changed", fn,
              fa_model_state_name(m), m->s.failed[0] ? " (" : "", m->s.failed, m->s.failed[0] ? ")" : "",
              mask ? allowed : "no state of this FMU");
    return FA_ERROR;
}

fa_status fa_model_array(fa_model *m, const char *fn, const char *what, const void *p, size_t n)
{
    if (n == 0 || p != NULL)
        return FA_OK;
    LOG_ERROR(m, "%s: %s is NULL but %lu values are asked for; nothing was changed", fn, what, (unsigned long)n);
    return FA_ERROR;
}

fa_status fa_model_pointer(fa_model *m, const char *fn, const char *what, const void *p)
{
    if (p != NULL)
        return FA_OK;
    LOG_ERROR(m, "%s: %s must not be NULL; nothing was changed", fn, what);
    return FA_ERROR;
}

fa_status fa_model_setup(fa_model *m, const char *fn, double start_time, int stop_defined, double stop_time)
{
    if (!isfinite(start_time)) {
        LOG_ERROR(m, "%s: startTime must be a finite number, got %.17g; nothing was changed", fn, start_time);
        return FA_ERROR;
    }
    if (stop_defined && !(isfinite(stop_time) && stop_time >= start_time)) {
        LOG_ERROR(m, "%s: stopTime must be a finite number not before startTime %.17g, got %.17g; nothing was "
                  "changed", fn, start_time, stop_time);
        return FA_ERROR;
    }
    m->s.time = start_time;
    m->stop_defined = stop_defined != 0;
    m->stop_time = stop_defined ? stop_time : 0.0;
    return FA_OK;
}

fa_status fa_model_check_step(fa_model *m, const char *fn, double t, double h)
{
    double now = m->s.time, tol = FA_TIME_TOL(now);
    if (!(isfinite(h) && h > 0.0)) {
        LOG_ERROR(m, "%s: communicationStepSize must be a finite number > 0, got %.17g; nothing was computed", fn, h);
        return FA_ERROR;
    }
    if (!(isfinite(t) && t - now <= tol && now - t <= tol)) {
        LOG_ERROR(m, "%s: currentCommunicationPoint %.17g is not the FMU's time %.17g (tolerance %.3g s); nothing "
                  "was computed", fn, t, now, tol);
        return FA_ERROR;
    }
    if (!isfinite(t + h) || (m->stop_defined && t + h > m->stop_time + FA_TIME_TOL(m->stop_time))) {
        LOG_ERROR(m, "%s: a step from %.17g by %.17g goes past the %s %.17g; nothing was computed", fn, t, h,
                  m->stop_defined ? "stop time" : "largest finite time", m->stop_defined ? m->stop_time : t + h);
        return FA_ERROR;
    }
    return FA_OK;
}

fa_status fa_model_set_logging(fa_model *m, const char *fn, int on, size_t n, const char *const categories[])
{
    unsigned int bits = 0;
    size_t i;
    int j;
    if (fa_model_array(m, fn, "categories", categories, n) != FA_OK)
        return FA_ERROR;
    for (i = 0; i < n; i++) {
        if (categories[i] == NULL) {
            LOG_ERROR(m, "%s: categories[%lu] is NULL; nothing was changed", fn, (unsigned long)i);
            return FA_ERROR;
        }
        for (j = 0; j < FA_NLOG && strcmp(categories[i], FA_LOG_NAMES[j]) != 0; j++)
            ;
        if (j == FA_NLOG) {
            LOG_ERROR(m, "%s: unknown log category \"%.64s\" (this FMU's: %s, %s, %s); nothing was changed", fn,
                      categories[i], FA_LOG_NAMES[0], FA_LOG_NAMES[1], FA_LOG_NAMES[2]);
            return FA_ERROR;
        }
        bits |= 1u << j;
    }
    if (n == 0)
        bits = FA_LOG_ALL;
    /* on: only the categories named (n = 0: all); off: those named are switched off */
    m->log_on = on ? bits : m->log_on & ~bits;
    return FA_OK;
}

/* ------------------------------------------------------------------ values */
static fa_status fa__check_vr(fa_model *m, fa_type type, unsigned int vr)
{
    if (vr >= FA_NV) {
        LOG_ERROR(m, "unknown value reference %u", vr);
        return FA_ERROR;
    }
    if (FA_VARS[vr].type != (int)type) {
        LOG_ERROR(m, "value reference %u (%s) is a %s variable, not %s", vr, FA_VARS[vr].name,
                  FA_TYPE_NAMES[FA_VARS[vr].type], FA_TYPE_NAMES[type]);
        return FA_ERROR;
    }
    return FA_OK;
}

fa_status fa_model_get(fa_model *m, fa_type type, unsigned int vr, double *value)
{
    if (fa__check_vr(m, type, vr) != FA_OK)
        return FA_ERROR;
    *value = m->s.v[vr];
    return FA_OK;
}

fa_status fa_model_check_set(fa_model *m, fa_type type, unsigned int vr)
{
    int kind;
    if (fa__check_vr(m, type, vr) != FA_OK)
        return FA_ERROR;
    kind = FA_VARS[vr].kind;
    if (kind == FA_KIND_OUT) {
        LOG_ERROR(m, "variable %s is an output: it cannot be set", FA_VARS[vr].name);
        return FA_ERROR;
    }
    if (kind == FA_KIND_FIX && m->s.mode != FA_MODE_INSTANTIATED && m->s.mode != FA_MODE_INIT) {
        LOG_ERROR(m, "parameter %s is fixed: it can only be set before ExitInitializationMode", FA_VARS[vr].name);
        return FA_ERROR;
    }
    return FA_OK;
}

fa_status fa_model_set(fa_model *m, fa_type type, unsigned int vr, double value)
{
    if (type == FA_TYPE_R)
        return fa_model_set_reals(m, "SetReal", &vr, 1, &value);
    if (fa_model_check_set(m, type, vr) != FA_OK)
        return FA_ERROR;
    m->s.v[vr] = type == FA_TYPE_B ? (value != 0.0 ? 1.0 : 0.0) : value;
    return FA_OK;
}

fa_status fa_model_get_reals(fa_model *m, const unsigned int vr[], size_t n, double value[], long time_vr)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (time_vr >= 0 && vr[i] == (unsigned long)time_vr)
            value[i] = m->s.time;
        else if (fa_model_get(m, FA_TYPE_R, vr[i], &value[i]) != FA_OK)
            return FA_ERROR;
    }
    return FA_OK;
}

fa_status fa_model_set_reals(fa_model *m, const char *fn, const unsigned int vr[], size_t n, const double value[])
{
    fa_model_state *s = &m->s;
    double v[FA_NV], prm[FA_MAX_VECTOR], mref[3];
    size_t i;
    int tunable = 0;
    for (i = 0; i < n; i++) {               /* every value reference first: a refused call sets nothing */
        if (fa_model_check_set(m, FA_TYPE_R, vr[i]) != FA_OK)
            return FA_ERROR;
        tunable |= FA_VARS[vr[i]].kind == FA_KIND_TUN;
    }
    if (tunable && s->mode == FA_MODE_STEP) {
        memcpy(v, s->v, sizeof v);
        for (i = 0; i < n; i++)
            v[vr[i]] = value[i];
        if (!fa__tunables(m, fn, v, prm, mref))
            return FA_ERROR;
        memcpy(s->v, v, sizeof v);
        fa__commit_tunables(s, prm, mref);
        return FA_OK;
    }
    for (i = 0; i < n; i++)
        s->v[vr[i]] = value[i];
    return FA_OK;
}

fa_status fa_model_get_ints(fa_model *m, const unsigned int vr[], size_t n, int value[])
{
    size_t i;
    double v;
    for (i = 0; i < n; i++) {
        if (fa_model_get(m, FA_TYPE_I, vr[i], &v) != FA_OK)
            return FA_ERROR;
        value[i] = (int)v;
    }
    return FA_OK;
}

fa_status fa_model_set_ints(fa_model *m, const unsigned int vr[], size_t n, const int value[])
{
    size_t i;
    for (i = 0; i < n; i++)                 /* every value reference first: a refused call sets nothing */
        if (fa_model_check_set(m, FA_TYPE_I, vr[i]) != FA_OK)
            return FA_ERROR;
    for (i = 0; i < n; i++)
        m->s.v[vr[i]] = (double)value[i];
    return FA_OK;
}

/* ------------------------------------------------------------------ FMU states */
static int fa__slot(fa_model *m, const void *state)
{
    int i;
    for (i = 0; i < FA_STATE_SLOTS; i++)
        if (state == (const void *)&m->slots[i] && m->slot_used[i])
            return i;
    return -1;
}

static int fa__free_slot(fa_model *m)
{
    int i;
    for (i = 0; i < FA_STATE_SLOTS; i++)
        if (!m->slot_used[i])
            return i;
    LOG_ERROR(m, "no free FMU state slot: an instance holds at most %d FMU states (free one first)",
              FA_STATE_SLOTS);
    return -1;
}

fa_status fa_model_get_state(fa_model *m, void **state)
{
    int i = *state == NULL ? fa__free_slot(m) : fa__slot(m, *state);
    if (i < 0) {
        if (*state != NULL)
            LOG_ERROR(m, "GetFMUstate: not an FMU state of this instance");
        return FA_ERROR;
    }
    m->slots[i] = m->s;
    m->slot_used[i] = 1;
    *state = &m->slots[i];
    return FA_OK;
}

fa_status fa_model_set_state(fa_model *m, const void *state)
{
    int i = fa__slot(m, state);
    if (i < 0) {
        LOG_ERROR(m, "refused an invalid FMU state (not an FMU state of this instance); the current state is kept");
        return FA_ERROR;
    }
    m->s = m->slots[i];
    return FA_OK;
}

fa_status fa_model_free_state(fa_model *m, void **state)
{
    int i;
    if (state == NULL || *state == NULL)
        return FA_OK;
    i = fa__slot(m, *state);
    if (i < 0) {
        LOG_ERROR(m, "FreeFMUstate: not an FMU state of this instance");
        return FA_ERROR;
    }
    m->slot_used[i] = 0;
    *state = NULL;
    return FA_OK;
}

/* The image: magic "FAHRSFMU", then little-endian u32: image version, kernel version, FA_NV,
 * FA_NFAULT, the method id (0: none running yet) and the sizes of its four vectors (xs, bs, prm,
 * bprm; 0 with no method), mode, tunable_dirty, faults_logged, started, then for each kind of
 * FA_FAULTS its sample count and episode (active, logged, samples, episodes, quiet); f64 (IEEE
 * bits): time, t_started, each episode's start, last and logged_at, v, applied_mag_ref, xs, bs,
 * prm, bprm (each of its method's size); the failure message
 * (FA_MSG_LEN bytes); then the u64 FNV-1a hash of everything before it.  An image is accepted only
 * by an instance whose parameter `method` is the image's method, with the same sizes. */
#define FA_IMAGE_VERSION 4
#define FA_IMAGE_U32 (13 + 6 * FA_NFAULT)
#define FA_IMAGE_HEAD (8 + 4 * 9)          /* magic and the u32 up to the vector sizes */
#define FA_IMAGE_SIZE(nvec) ((size_t)(8 + 4 * FA_IMAGE_U32 + 8 * (2 + 3 * FA_NFAULT + FA_NV + 3 + (nvec)) + FA_MSG_LEN + 8))
static const unsigned char FA_MAGIC[8] = {'F', 'A', 'H', 'R', 'S', 'F', 'M', 'U'};

/* the four vector sizes of a state (zeros before a method runs) */
static void fa__sizes(const fa_model_state *s, unsigned int n[4])
{
    const fa_method *me = s->method;
    n[0] = me ? (unsigned)me->xs_size : 0;
    n[1] = me ? (unsigned)me->bs_size : 0;
    n[2] = me ? (unsigned)me->prm_size : 0;
    n[3] = me ? (unsigned)me->bprm_size : 0;
}

static int fa__slot(fa_model *m, const void *state);

fa_status fa_model_state_image_size(fa_model *m, const void *state, size_t *size)
{
    unsigned int n[4];
    int i = fa__slot(m, state);
    if (i < 0) {
        LOG_ERROR(m, "SerializedFMUstateSize: not an FMU state of this instance");
        return FA_ERROR;
    }
    fa__sizes(&m->slots[i], n);
    *size = FA_IMAGE_SIZE(n[0] + n[1] + n[2] + n[3]);
    return FA_OK;
}

static unsigned long long fa__fnv1a(const unsigned char *p, size_t n)
{
    unsigned long long h = 14695981039346656037ULL;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static void fa__put(unsigned char **p, unsigned long long x, int n)
{
    int i;
    for (i = 0; i < n; i++)
        *(*p)++ = (unsigned char)(x >> (8 * i));
}

static unsigned long long fa__take(const unsigned char **p, int n)
{
    unsigned long long x = 0;
    int i;
    for (i = 0; i < n; i++)
        x |= (unsigned long long)*(*p)++ << (8 * i);
    return x;
}

static void fa__put_f64(unsigned char **p, const double *a, int n)
{
    unsigned long long bits;
    int i;
    for (i = 0; i < n; i++) {
        memcpy(&bits, &a[i], 8);
        fa__put(p, bits, 8);
    }
}

static void fa__take_f64(const unsigned char **p, double *a, int n)
{
    unsigned long long bits;
    int i;
    for (i = 0; i < n; i++) {
        bits = fa__take(p, 8);
        memcpy(&a[i], &bits, 8);
    }
}

fa_status fa_model_serialize(fa_model *m, const void *state, unsigned char *bytes, size_t size)
{
    const fa_model_state *s;
    unsigned char *p = bytes;
    unsigned int n[4];
    size_t need;
    int i = fa__slot(m, state);
    if (i < 0) {
        LOG_ERROR(m, "SerializeFMUstate: not an FMU state of this instance");
        return FA_ERROR;
    }
    s = &m->slots[i];
    fa__sizes(s, n);
    need = FA_IMAGE_SIZE(n[0] + n[1] + n[2] + n[3]);
    if (bytes == NULL || size < need) {
        LOG_ERROR(m, "SerializeFMUstate: %u bytes given, the image needs %u", (unsigned)size, (unsigned)need);
        return FA_ERROR;
    }
    memcpy(p, FA_MAGIC, 8);
    p += 8;
    fa__put(&p, FA_IMAGE_VERSION, 4);
    fa__put(&p, FA_KERNEL_VERSION, 4);
    fa__put(&p, FA_NV, 4);
    fa__put(&p, FA_NFAULT, 4);
    fa__put(&p, s->method ? (unsigned)s->method->id : 0u, 4);
    for (i = 0; i < 4; i++)
        fa__put(&p, n[i], 4);
    fa__put(&p, (unsigned)s->mode, 4);
    fa__put(&p, (unsigned)s->tunable_dirty, 4);
    fa__put(&p, (unsigned)s->faults_logged, 4);
    fa__put(&p, (unsigned)s->started, 4);
    for (i = 0; i < FA_NFAULT; i++) {
        const fa_episode *e = &s->episode[i];
        fa__put(&p, s->fault_count[i], 4);
        fa__put(&p, (unsigned)e->active, 4);
        fa__put(&p, (unsigned)e->logged, 4);
        fa__put(&p, e->samples, 4);
        fa__put(&p, e->episodes, 4);
        fa__put(&p, e->quiet, 4);
    }
    fa__put_f64(&p, &s->time, 1);
    fa__put_f64(&p, &s->t_started, 1);
    for (i = 0; i < FA_NFAULT; i++) {
        fa__put_f64(&p, &s->episode[i].start, 1);
        fa__put_f64(&p, &s->episode[i].last, 1);
        fa__put_f64(&p, &s->episode[i].logged_at, 1);
    }
    fa__put_f64(&p, s->v, FA_NV);
    fa__put_f64(&p, s->applied_mag_ref, 3);
    fa__put_f64(&p, s->xs, (int)n[0]);
    fa__put_f64(&p, s->bs, (int)n[1]);
    fa__put_f64(&p, s->prm, (int)n[2]);
    fa__put_f64(&p, s->bprm, (int)n[3]);
    memcpy(p, s->failed, FA_MSG_LEN);
    p += FA_MSG_LEN;
    fa__put(&p, fa__fnv1a(bytes, (size_t)(p - bytes)), 8);
    return FA_OK;
}

fa_status fa_model_deserialize(fa_model *m, const unsigned char *bytes, size_t size, void **state)
{
    static const unsigned long long layout[4] = {FA_IMAGE_VERSION, FA_KERNEL_VERSION, FA_NV, FA_NFAULT};
    const unsigned char *p = bytes;
    fa_model_state s;
    const fa_method *me = NULL;
    unsigned long long x, id = 0, n[4] = {0, 0, 0, 0};
    int i, slot;
    const char *why = NULL;
    char detail[160];
    detail[0] = '\0';
    if (bytes == NULL || size < FA_IMAGE_HEAD)
        why = "wrong size";
    else if (memcmp(bytes, FA_MAGIC, 8) != 0)
        why = "not an AttitudeEstimator state image";
    if (why == NULL) {
        p = bytes + 8;
        for (i = 0; i < 4 && why == NULL; i++)
            if (fa__take(&p, 4) != layout[i])
                why = "made by another version of the FMU (image version or kernel layout)";
    }
    if (why == NULL) {
        id = fa__take(&p, 4);
        for (i = 0; i < 4; i++)
            if ((n[i] = fa__take(&p, 4)) > FA_MAX_VECTOR)
                why = "made by another version of the FMU (vector sizes)";
    }
    if (why == NULL && size != FA_IMAGE_SIZE(n[0] + n[1] + n[2] + n[3]))
        why = "wrong size";
    else if (why == NULL && fa__fnv1a(bytes, size - 8) != (p = bytes + size - 8, fa__take(&p, 8)))
        why = "checksum mismatch (corrupted)";
    if (why == NULL && id != 0) {      /* the image's method: registered, same sizes, the instance's */
        me = fa_method_find((int)id);
        if (me == NULL || (unsigned long long)me->xs_size != n[0] || (unsigned long long)me->bs_size != n[1] ||
            (unsigned long long)me->prm_size != n[2] || (unsigned long long)me->bprm_size != n[3]) {
            why = detail;
            snprintf(detail, sizeof detail, "an image of method %u, which this FMU %s", (unsigned)id,
                     me == NULL ? "does not run" : "runs with other vector sizes");
        } else if (m->s.v[FA_V_method] != (double)id) {
            why = detail;
            snprintf(detail, sizeof detail, "an image of method %u (%s); this instance is configured for method %.17g",
                     (unsigned)id, me->name, m->s.v[FA_V_method]);
        }
    } else if (why == NULL && (n[0] | n[1] | n[2] | n[3]) != 0)
        why = "inconsistent content (vectors without a method)";
    if (why == NULL) {
        memset(&s, 0, sizeof s);
        p = bytes + FA_IMAGE_HEAD;
        x = fa__take(&p, 4);
        s.mode = (int)x;
        s.method = me;
        s.tunable_dirty = (int)fa__take(&p, 4);
        s.faults_logged = (int)fa__take(&p, 4);
        s.started = (int)fa__take(&p, 4);
        for (i = 0; i < FA_NFAULT; i++) {
            fa_episode *e = &s.episode[i];
            s.fault_count[i] = (unsigned int)fa__take(&p, 4);
            e->active = (int)fa__take(&p, 4);
            e->logged = (int)fa__take(&p, 4);
            e->samples = (unsigned int)fa__take(&p, 4);
            e->episodes = (unsigned int)fa__take(&p, 4);
            e->quiet = (unsigned int)fa__take(&p, 4);
        }
        fa__take_f64(&p, &s.time, 1);
        fa__take_f64(&p, &s.t_started, 1);
        for (i = 0; i < FA_NFAULT; i++) {
            fa__take_f64(&p, &s.episode[i].start, 1);
            fa__take_f64(&p, &s.episode[i].last, 1);
            fa__take_f64(&p, &s.episode[i].logged_at, 1);
        }
        fa__take_f64(&p, s.v, FA_NV);
        fa__take_f64(&p, s.applied_mag_ref, 3);
        fa__take_f64(&p, s.xs, (int)n[0]);
        fa__take_f64(&p, s.bs, (int)n[1]);
        fa__take_f64(&p, s.prm, (int)n[2]);
        fa__take_f64(&p, s.bprm, (int)n[3]);
        memcpy(s.failed, p, FA_MSG_LEN);
        s.failed[FA_MSG_LEN - 1] = '\0';
        if (x > FA_MODE_FAILED || (x == FA_MODE_STEP && me == NULL) ||
            (me != NULL && x != FA_MODE_STEP && x != FA_MODE_TERMINATED) ||
            (me != NULL && s.v[FA_V_method] != (double)me->id))
            why = "inconsistent content";
    }
    if (why != NULL) {
        LOG_ERROR(m, "refused an invalid FMU state (%s); the current state is kept", why);
        return FA_ERROR;
    }
    slot = (*state != NULL) ? fa__slot(m, *state) : fa__free_slot(m);   /* an existing one is overwritten */
    if (slot < 0)
        return FA_ERROR;
    m->slots[slot] = s;
    m->slot_used[slot] = 1;
    *state = &m->slots[slot];
    return FA_OK;
}
