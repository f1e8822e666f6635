/* model.c - the AttitudeEstimator model (see model.h and README.md): its life cycle, doStep (one
 * call of the running method's step, kernel fa_<m>_step and fa_<m>_outputs, with dt = the
 * communication step size) with the status bits logged by episode, the logger, and the FMI
 * contract: which call is allowed in which state (fa_model_allowed, over the masks of fmi2.c and
 * fmi3.c) and the checks of its arguments. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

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

#define LOG_WARNING(m, ...) fa_model_log((m), FA_WARNING, "logStatusWarning", __VA_ARGS__)

/* ------------------------------------------------------------------ life cycle */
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

/* refuse: the message (naming the parameter) is logged and kept */
fa_status fa__refuse(fa_model *m, const char *fmt, ...)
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

fa_status fa_model_exit_init(fa_model *m)
{
    fa_model_state *s = &m->s;
    double *v = s->v, mref[3], x0[3];
    const fa_method *me;
    const char *which;
    int i, rc;
    if (s->mode != FA_MODE_INIT) {
        LOG_ERROR(m, "ExitInitializationMode is only allowed in initialisation mode");
        return FA_ERROR;
    }
    /* the checks, in order (values.c): the first refused parameter is the one reported */
    if (fa__check_parameters(m, &me, mref, x0) != FA_OK)
        return FA_ERROR;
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
    /* front.no_sample: a sensor without a new sample has no INVALID bit (normal operation) */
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
