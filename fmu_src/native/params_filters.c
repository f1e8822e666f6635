/* params_filters.c - EKF, SR, CF and NECF parameter vectors from plain settings (twins of the classes' _params()); included by fieldahrs_params.c. */
#include "fieldahrs_params.h"

/* fa__check (fieldahrs_params.c): the Python constructors' checks of one setting */

/* The common header (FlatEstimator._header, EulerFilter._header with euler) by fa_fm_params on a
 * copy of the settings whose FM-only entries are valid, then those entries as the class leaves them
 * (0: FM's r_acc, r_mag, horizontal, unit horizontal reference; without euler also Q, q_no_gyro, P0) */
static int fa__header_params(const fa_fm_settings *s, int euler, double *prm, double *bprm, const char **which)
{
    fa_fm_settings c = *s;
    fa_fm_param *h = FA_BLOCK(FM_PARAM, prm);
    int rc, i;
    c.r_acc = c.r_mag = 1.0;
    c.horizontal_mag = 0;
    if (!euler) {
        for (i = 0; i < 3; i++) {
            c.Q[i] = 0.0;
            c.P0[i] = 1.0;
        }
        c.q_no_gyro = 0.0;
    }
    rc = fa_fm_params(&c, prm, bprm, which);
    if (rc != FA_PRM_OK)
        return rc;
    h->ra = h->rm = h->hor = 0.0; /* fa_fm_params gave mgh zeros (horizontal_mag 0) */
    if (!euler) {
        for (i = 0; i < 3; i++)
            h->q[i] = h->p0[i] = 0.0;
        h->qn = 0.0;
    }
    return FA_PRM_OK;
}

FA_SETUP FA_API void fa_ekf_settings_default(fa_ekf_settings *s)
{
    fa_fm_settings_default(&s->base);
    s->r_roll = 4e-4;
    s->r_pitch = 4e-4;
    s->r_yaw = 1e-3;
}

FA_SETUP FA_API int fa_ekf_params(const fa_ekf_settings *s, double *prm, double *bprm, const char **which)
{
    int rc;
    *which = "";
    /* EKF.__init__ checks its variances first */
    if ((rc = fa__check(s->r_roll, "r_roll", 0, 0, which)) || (rc = fa__check(s->r_pitch, "r_pitch", 0, 0, which)) ||
        (rc = fa__check(s->r_yaw, "r_yaw", 0, 0, which)))
        return rc;
    rc = fa__header_params(&s->base, 1, prm, bprm, which);
    if (rc != FA_PRM_OK)
        return rc;
    *FA_BLOCK(EKF_PARAM, prm) = (fa_ekf_param){
        .r = {s->r_roll, s->r_pitch, s->r_yaw},
        .gb1 = fa_gate_bound(s->base.gate_alpha, 1), /* EulerFilter._set_gate */
        .gb2 = fa_gate_bound(s->base.gate_alpha, 2),
    };
    return FA_PRM_OK;
}

FA_SETUP FA_API int fa_sr_params(const fa_ekf_settings *s, double *prm, double *bprm, const char **which)
{
    return fa_ekf_params(s, prm, bprm, which);
}

FA_SETUP FA_API void fa_cf_settings_default(fa_cf_settings *s)
{
    fa_fm_settings_default(&s->base);
    s->tau = 2.0;
}

FA_SETUP FA_API int fa_cf_params(const fa_cf_settings *s, double *prm, double *bprm, const char **which)
{
    int rc;
    *which = "";
    if ((rc = fa__check(s->tau, "tau", 0, 0, which)))
        return rc;
    rc = fa__header_params(&s->base, 1, prm, bprm, which);
    if (rc != FA_PRM_OK)
        return rc;
    FA_BLOCK(CF_PARAM, prm)->tau = s->tau;
    return FA_PRM_OK;
}

FA_SETUP FA_API void fa_necf_settings_default(fa_necf_settings *s)
{
    fa_fm_settings_default(&s->base);
    s->kp = 0.5;
    s->ki = 0.02;
    s->k_acc = 1.0;
    s->k_mag = 1.0;
}

FA_SETUP FA_API int fa_necf_params(const fa_necf_settings *s, double *prm, double *bprm, const char **which)
{
    int rc;
    double hn;
    fa_fm_param *h = FA_BLOCK(FM_PARAM, prm);
    *which = "";
    if ((rc = fa__check(s->kp, "kp", 1, 0, which)) || (rc = fa__check(s->ki, "ki", 1, 0, which)) ||
        (rc = fa__check(s->k_acc, "k_acc", 1, 0, which)) || (rc = fa__check(s->k_mag, "k_mag", 1, 0, which)))
        return rc;
    rc = fa__header_params(&s->base, 0, prm, bprm, which);
    if (rc != FA_PRM_OK)
        return rc;
    /* NECF._on_mag_ref: fm.horizontal_reference */
    hn = fa_norm2(s->base.mag_ref[0], s->base.mag_ref[1]);
    if (hn < 1e-9) {
        *which = "mag_ref";
        return FA_PRM_NO_HORIZONTAL;
    }
    h->mgh[0] = s->base.mag_ref[0] / hn;
    h->mgh[1] = s->base.mag_ref[1] / hn;
    h->mgh[2] = 0.0;
    *FA_BLOCK(NECF_PARAM, prm) = (fa_necf_param){
        .kp = s->kp,
        .ki = s->ki,
        .kacc = s->k_acc,
        .kmag = s->k_mag,
    };
    return FA_PRM_OK;
}

FA_SETUP FA_API int fa_ekf_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0)
{
    return fa_fm_reset(xs, bs, prm, bprm, x0); /* FM's layout; euler.euler_init */
}

FA_SETUP FA_API int fa_sr_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0)
{
    return fa_fm_reset(xs, bs, prm, bprm, x0);
}

FA_SETUP FA_API int fa_cf_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0)
{
    int i;
    fa_bias_reset(bs, bprm);
    for (i = 0; i < CF_STATE_SIZE; i++)
        xs[i] = 0.0;
    fa_prior_covariance(prm + FA_FM_P0, xs + FA_FM_PP);
    if (x0 != NULL)
        fa_euler_init(xs, prm, x0[0], x0[1], x0[2]);
    return FA_NOT_INITIALISED;
}

FA_SETUP FA_API int fa_necf_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0)
{
    int i;
    fa_bias_reset(bs, bprm);
    for (i = 0; i < NECF_STATE_SIZE; i++)
        xs[i] = 0.0;
    xs[FA_NECF_Q] = 1.0;
    if (x0 != NULL)
        fa_necf_init(xs, prm, x0[0], x0[1], x0[2]);
    return FA_NOT_INITIALISED;
}

/* the methods whose kernel is a unit of its own: their fa_<m>_params and fa_<m>_reset, after the
 * builders above (fa__header_params) (fieldahrs_methods.h) */
#define FA_METHOD_PART FA_PART_PARAMS
#include "fieldahrs_methods.h"
#undef FA_METHOD_PART
