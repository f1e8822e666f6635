/* values.c - the variables of the AttitudeEstimator model (see model.h and README.md): their
 * table, the checks of the parameters (at ExitInitializationMode and when a tunable one changes in
 * Step Mode; the bounds of fa_bounds.h) and the get and set calls of the glue. */
#include <math.h>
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

/* every variable at its start value, the instance Instantiated (model.c: instantiation, reset) */
void fa__start_values(fa_model_state *s)
{
    int i;
    memset(s, 0, sizeof *s);
    for (i = 0; i < FA_NV; i++)
        s->v[i] = FA_VARS[i].start;
    s->mode = FA_MODE_INSTANTIATED;
}

/* ------------------------------------------------------------------ the parameter checks */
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

/* the parameters that must be non-negative or positive: checked at ExitInitializationMode in this order
 * (the first refused one is reported) and at every tunable change */
static const int FA_NONNEG[] = {FA_V_q_roll, FA_V_q_pitch, FA_V_q_yaw, FA_V_bias_q_field, FA_V_bias_q_bias};
static const int FA_POSITIVE[] = {FA_V_r_acc, FA_V_r_mag, FA_V_r_roll, FA_V_r_pitch, FA_V_r_yaw, FA_V_cf_tau,
                                  FA_V_bias_r, FA_V_bias_std0, FA_V_dt_max, FA_V_gravity, FA_V_acc_tol,
                                  FA_V_gyro_range, FA_V_acc_range, FA_V_mag_range, FA_V_gate_timeout};
static const int FA_NONNEG2[] = {FA_V_necf_kp, FA_V_necf_ki, FA_V_gate_sync};

/* ExitInitializationMode's checks, in order: the method, the lists above, the reference field,
 * the initial attitude, every bound */
fa_status fa__check_parameters(fa_model *m, const fa_method **method_entry, double mref[3], double x0[3])
{
    double *v = m->s.v, method = v[FA_V_method];
    const fa_method *me;
    char reg[256], buf[64];
    int i;
    /* one of the method table's ids (fa__registered lists them) */
    me = method >= -1e6 && method <= 1e6 && method == (double)(int)method ? fa_method_find((int)method) : NULL;
    if (me == NULL) {
        fa__registered(reg, sizeof reg);
        return fa__refuse(m, "parameter method: must be one of %s, got %.17g", reg, method);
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
    *method_entry = me;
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
void fa__apply_tunables(fa_model *m)
{
    double prm[FA_MAX_VECTOR], mref[3];
    m->s.tunable_dirty = 0;
    if (fa__tunables(m, "DoStep", m->s.v, prm, mref))
        fa__commit_tunables(&m->s, prm, mref);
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
