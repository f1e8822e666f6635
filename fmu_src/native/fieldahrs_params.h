/*
 * fieldahrs_params.h - the FM method's parameter vectors built from plain settings, in C99:
 * the C twin of fieldahrs.fm.FM._params() (with fieldahrs.base.Estimator.set_mag_ref and
 * FM._on_mag_ref) and of the fieldahrs.magbias.MagBiasKF constructor, plus the reset of an FM
 * estimator (fieldahrs.base.Estimator.reset for FM).  For hosts of the kernel that have no
 * Python (the native FMU, fmu_src/AttitudeEstimatorNative/).
 *
 * Only the kernel's layout macros (FA_FM_*, FA_B_*, FM_PARAM_SIZE ...) are used, so that a
 * kernel with longer vectors keeps working: the vectors passed in must have the kernel's sizes.
 *
 * Build: compile fieldahrs_params.c INSTEAD of fieldahrs_kernel.c (it includes the one-unit
 * kernel, so that the kernel's internal helpers stay static and inlined).
 */
#ifndef FIELDAHRS_PARAMS_H
#define FIELDAHRS_PARAMS_H

#include "fieldahrs_kernel.h"

#ifdef __cplusplus
extern "C" {
#endif

/* defaults of the Python classes that the FMU does not expose (euler.EulerFilter, magbias.MagBiasKF) */
#define FA_FM_DEFAULT_P0_ROLL 0.05
#define FA_FM_DEFAULT_P0_PITCH 0.05
#define FA_FM_DEFAULT_P0_YAW 0.5
#define FA_FM_DEFAULT_Q_NO_GYRO 1e-2

/* The settings of an FM estimator, in the units of the Python constructor
 * FM(mag_ref, bias_compensation=, horizontal_mag=, Q=, r_acc=, r_mag=, P0=, q_no_gyro=,
 *    gravity=, acc_tol=, dt_max=, gyro_range=, acc_range=, mag_range=, gate=, gate_timeout=,
 *    gate_sync=, bias_filter=dict(q_field=, q_bias=, r=, bias_std0=, bias0=)).
 * A range must be positive; infinite means "none" (Python: None or inf).  gate_alpha 0 means no
 * gate (Python: gate=False); the same gate settings go to the bias filter (as FM passes them). */
typedef struct fa_fm_settings {
    double mag_ref[3];        /* geomagnetic reference field, NED, uT */
    int bias_compensation;    /* 1: run the §3.2 bias filter */
    int horizontal_mag;       /* 1: horizontal magnetic component only (eqs. 46-49) */
    double Q[3];              /* process noise density of roll, pitch, yaw, rad²/s */
    double q_no_gyro;         /* extra process noise while the gyro is invalid, rad²/s */
    double P0[3];             /* prior variances, rad² */
    double r_acc, r_mag;      /* variances of each component of a^u and m^u */
    double gravity;           /* m/s² */
    double acc_tol;           /* accelerometer used while ||a| - g| <= acc_tol g */
    double dt_max;            /* longest step propagated, s */
    double ranges[3];         /* gyro (rad/s), accelerometer (m/s²), magnetometer (uT) ranges */
    double bias_q_field, bias_q_bias, bias_r, bias_std0; /* MagBiasKF: uT²/s, uT²/s, uT², uT */
    double bias0[3];          /* initial bias estimate, uT */
    double gate_alpha;        /* level of the chi-square gates, in (0, 1); 0: no gate */
    double gate_timeout;      /* s a gate may keep rejecting before the filter re-anchors (> 0) */
    double gate_sync;         /* s, timing uncertainty of the magnetometer against the gyro (>= 0) */
    double stale_time;        /* s a vector may repeat before it can be stale (stale.py; >= 0, 0: off) */
    double stale_angle;       /* rad of motion the others must show meanwhile (0 < . < pi/4) */
} fa_fm_settings;

/* the Python defaults that have no FM keyword of their own here (base.GYRO_RANGE = radians(2000),
 * ACC_RANGE = 16 g, MAG_RANGE; gating.GATE_ALPHA, GATE_TIMEOUT, GATE_SYNC) */
#define FA_FM_DEFAULT_GYRO_RANGE (2000.0 * (3.141592653589793 / 180.0))
#define FA_FM_DEFAULT_ACC_RANGE (16.0 * 9.80665)
#define FA_FM_DEFAULT_MAG_RANGE 800.0
#define FA_FM_DEFAULT_GATE_ALPHA 1e-6
#define FA_FM_DEFAULT_GATE_TIMEOUT 2.0
#define FA_FM_DEFAULT_GATE_SYNC 0.02
#define FA_DEFAULT_STALE_TIME 0.25                             /* stale.STALE_TIME */
#define FA_DEFAULT_STALE_ANGLE (5.0 * (3.141592653589793 / 180.0)) /* stale.STALE_ANGLE, math.radians(5) */

/* the Python constructor's defaults (mag_ref = base.MAG_REF_EXP1, bias compensation on as in the FMU) */
FA_API void fa_fm_settings_default(fa_fm_settings *s);

/* error codes of fa_fm_params (which setting the Python constructor would refuse) */
#define FA_PRM_OK 0
#define FA_PRM_MAG_REF_ZERO 1     /* |mag_ref| < 1e-9 (Estimator.set_mag_ref) */
#define FA_PRM_NO_HORIZONTAL 2    /* horizontal_mag and hypot(north, east) < 1e-9 (fm.horizontal_reference) */
#define FA_PRM_NOT_FINITE 3       /* a NaN or an infinity where a finite number is needed */
#define FA_PRM_NOT_POSITIVE 4     /* a negative value, or zero where a positive one is needed (also:
                                   * FMQ's acc_lowpass_order not 1 or 2) */
#define FA_PRM_NOT_PROBABILITY 5  /* gate_alpha not 0 and not in (0, 1) (gating.gate_bound) */

/* fa_fm_params: FM._params() into prm (FM_PARAM_SIZE) and MagBiasKF._p into bprm
 * (BIAS_PARAM_SIZE), bit for bit as the Python builds them (same libm calls: atan2, pow, sqrt
 * and fma; see fieldahrs_params.c for the two norms).  Returns FA_PRM_OK, or an FA_PRM_ code
 * with *which set to the name of the offending setting (prm/bprm then unspecified). */
FA_API int fa_fm_params(const fa_fm_settings *s, double *prm, double *bprm, const char **which);

/* fa_fm_reset: fieldahrs.base.Estimator.reset of an FM estimator on its state vectors xs
 * (FM_STATE_SIZE) and bs (BIAS_STATE_SIZE): bias filter reset, attitude zero, P = prior, not
 * initialised, no last correction; with x0 (roll, pitch, yaw, rad; or NULL) initialised there
 * (euler.initial_state).  Returns the status after a reset, FA_NOT_INITIALISED (as Python). */
FA_API int fa_fm_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0);

/* gating.chi2_sf: the chi-square survival function for 1, 2 or 3 degrees of freedom (closed
 * forms with libm erfc, exp, sqrt, as Python's math calls them); NaN for another dof */
FA_API double fa_chi2_sf(double x, int dof);

/* gating.gate_bound(alpha, dof): the x with chi2_sf(x, dof) = alpha by the same bisection
 * (gating._upper_quantile), bit for bit; alpha 0: no gate, inf; NaN when alpha is not in [0, 1) */
FA_API double fa_gate_bound(double alpha, int dof);

/* linalg.norm2 and linalg.norm3: the plain sums of squares, rounded as written */
FA_API double fa_norm2(double x, double y);
FA_API double fa_norm3(const double m[3]);

/* ---- EKF, SR, CF, NECF (params_filters.c) */
/* The settings of the other methods: FM's (the common ones; r_acc, r_mag, horizontal_mag unused,
 * and for NECF also Q, q_no_gyro, P0) and the method's own keywords, in the units of the Python
 * constructors EKF/SR(r_roll=, r_pitch=, r_yaw=), CF(tau=), NECF(kp=, ki=, k_acc=, k_mag=). */
typedef struct fa_ekf_settings {
    fa_fm_settings base;
    double r_roll, r_pitch, r_yaw; /* variances of the measured roll, pitch, yaw (SR: of nu), rad² (> 0) */
} fa_ekf_settings;
typedef struct fa_cf_settings {
    fa_fm_settings base;
    double tau; /* time constant, s (> 0) */
} fa_cf_settings;
typedef struct fa_necf_settings {
    fa_fm_settings base;
    double kp, ki, k_acc, k_mag; /* gains (>= 0) */
} fa_necf_settings;

/* the Python constructors' defaults (bias compensation on, as fa_fm_settings_default) */
FA_API void fa_ekf_settings_default(fa_ekf_settings *s);
FA_API void fa_cf_settings_default(fa_cf_settings *s);
FA_API void fa_necf_settings_default(fa_necf_settings *s);

/* fa_<m>_params: the class's _params() into prm (EKF_PARAM_SIZE for EKF and SR, CF_PARAM_SIZE,
 * NECF_PARAM_SIZE) and MagBiasKF._p into bprm, bit for bit; FA_PRM_OK or an FA_PRM_ code with
 * *which the name of the offending setting (the method's own settings are checked first, as the
 * constructors do; NECF without a horizontal reference: FA_PRM_NO_HORIZONTAL, "mag_ref") */
FA_API int fa_ekf_params(const fa_ekf_settings *s, double *prm, double *bprm, const char **which);
FA_API int fa_sr_params(const fa_ekf_settings *s, double *prm, double *bprm, const char **which);
FA_API int fa_cf_params(const fa_cf_settings *s, double *prm, double *bprm, const char **which);
FA_API int fa_necf_params(const fa_necf_settings *s, double *prm, double *bprm, const char **which);

/* fa_<m>_reset: Estimator.reset of the method on its state vectors (sizes EKF/SR FM_STATE_SIZE,
 * CF_STATE_SIZE, NECF_STATE_SIZE) and bs; with x0 (roll, pitch, yaw, or NULL) initialised there.
 * Returns FA_NOT_INITIALISED (the status after a reset, as Python). */
FA_API int fa_ekf_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0);
FA_API int fa_sr_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0);
FA_API int fa_cf_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0);
FA_API int fa_necf_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0);
/* an FA_PLAIN method of the list (fieldahrs_methods.h; no FMU parameter of its own): its
 * parameter vectors from the common settings, and its reset, as the ones above */
#define FA__PARAMS_PROTOTYPES(id, NAME, m, XS, PRM, kind, gyro_bias, doc) FA__PARAMS_PROTOTYPES_##kind(m)
#define FA__PARAMS_PROTOTYPES_FA_PLAIN(m)                                                                          \
    FA_API int fa_##m##_params(const fa_fm_settings *s, double *prm, double *bprm, const char **which);            \
    FA_API int fa_##m##_reset(double *xs, double *bs, const double *prm, const double *bprm, const double *x0);
#define FA__PARAMS_PROTOTYPES_FA_FLAT(m)
#define FA__PARAMS_PROTOTYPES_FA_OWN(m)
FA_METHODS(FA__PARAMS_PROTOTYPES)
#undef FA__PARAMS_PROTOTYPES
/* (end of params_filters.c) */

/* ---- FMQ (params_fmq.c) */
/* The settings of an FMQ estimator, in the units of the Python constructor
 * FMQ(mag_ref, bias_compensation=, horizontal_mag=, gyro_bias=, gyro_noise=, ..., rest=, mag_delay=,
 *     gravity=, acc_tol=, dt_max=, gyro_range=, ..., gate=, gate_timeout=, gate_sync=,
 *     bias_filter=dict(q_field=, q_bias=, r=, bias_std0=, bias0=),
 *     ellipsoid=dict(prior=, ...) or False, rest=dict(tau=, ...) or False).
 * acc_tol is explicit here (the Python default is inf when acc_lowpass > 0, else acc_gate; the
 * Python FMU passes its own acc_tol).  rest without gyro_bias is no rest (Python: rest=True is
 * ignored without gyro_bias). */
typedef struct fa_fmq_settings {
    double mag_ref[3];
    int bias_compensation, horizontal_mag, gyro_bias;
    double gyro_noise, gyro_bias_noise, tau_acc, tau_mag, acc_gate, acc_soft;
    double mag_norm_gate, mag_dip_gate, mag_norm_soft, mag_dip_soft;
    double P0[3];
    double bias_std0;          /* gyro-bias prior std, rad/s (FMQ's bias_std0) */
    double bias_confidence, acc_lowpass, bias_lock, bias_floor, acc_hold;
    int ellipsoid, bias_directions, horizontal_until_confident, rest;
    double rest_gyro_noise, mag_delay;
    int hard_iron_step;
    double rest_bias_std;
    int rest_hold;
    /* base.Estimator */
    double gravity, acc_tol, dt_max, ranges[3], gate_alpha, gate_timeout, gate_sync;
    /* MagBiasKF (bias_filter=) */
    double bias_q_field, bias_q_bias, bias_r, bias_filter_std0, bias0[3];
    /* EllipsoidFit (ellipsoid=) */
    double ell_prior, ell_min_rate, ell_warm_time, ell_max_ratio, ell_min_excitation, ell_residual_gate,
        ell_max_drift;
    /* RestDetector (rest=) */
    double rest_tau, rest_gyro_th, rest_acc_th, rest_min_time, rest_bias_clip;
    int acc_lowpass_order;     /* stages of the accelerometer low-pass, 1 or 2 (FMQ's acc_lowpass_order) */
    double stale_time, stale_angle;  /* Estimator's: stale.py's detector (as fa_fm_settings) */
} fa_fmq_settings;

/* the Python constructors' defaults (mag_ref = base.MAG_REF_EXP1, acc_tol = inf) */
FA_API void fa_fmq_settings_default(fa_fmq_settings *s);

/* error code of fa_fmq_params beyond fa_fm_params': mag_delay longer than the delay line
 * (fmq.MAG_DELAY_MAX), max_ratio below 1 */
#define FA_PRM_TOO_LARGE 6
#define FA_PRM_BELOW_ONE 7
#define FA_FMQ_MAG_DELAY_MAX 1.0

/* fa_fmq_params: FMQ._params() into prm (FMQ_PARAM_SIZE), EllipsoidFit._params() into eprm
 * (ELLIPSOID_PARAM_SIZE; zeros without the fit), RestDetector._params() into rprm
 * (REST_PARAM_SIZE; zeros without it), MagBiasKF._p into bprm (BIAS_PARAM_SIZE), bit for bit as
 * Python builds them.  Returns FA_PRM_OK or an FA_PRM_ code with *which the setting's name. */
FA_API int fa_fmq_params(const fa_fmq_settings *s, double *prm, double *eprm, double *rprm, double *bprm,
                         const char **which);

/* fa_fmq_reset: fieldahrs.base.Estimator.reset of an FMQ estimator on xs, es, rs, bs (bias filter
 * reset, fmq_reset; with x0 (roll, pitch, yaw, rad; or NULL) initialised there, fmq_init).
 * Returns the status after a reset, FA_NOT_INITIALISED. */
FA_API int fa_fmq_reset(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                            const double *bprm, const double *x0);
/* (end of params_fmq.c) */

#ifdef __cplusplus
}
#endif
#endif
