/*
 * fieldahrs_methods.h - the one list of the estimator methods (docs/adding-a-method.md): a method is
 * its line in FA_METHODS and, when its kernel is a unit of its own, that unit's #include below.
 * The extension's entries and Stepper (python/), the entries' prototypes, the native FMU's method
 * table, its check of `method` and an FA_PLAIN method's adapter (methods.c) come from it;
 * fieldahrs/registry.py parses the same lines (keep their form; no double quote in a description).
 *
 * X(id, NAME, m, XS, PRM, kind, gyro_bias, "description"): id, the value of `method`; NAME, the
 * Enumeration item and the class fieldahrs.<m>.<NAME>; m, the prefix of fa_<m>_step, _step_out,
 * _outputs, _run, _reset, _params and the module fieldahrs/<m>.py; XS, PRM, its state and parameter
 * vectors' sizes (fieldahrs_layout.h); kind FA_FLAT (four vectors; FMU adapter fa__<m>_params in
 * methods.c), FA_PLAIN (the same without FMU parameters of its own: fa_<m>_params takes an
 * fa_fm_settings, the adapter is generated) or FA_OWN (FMQ: entries and adapters of its own);
 * gyro_bias 1: the outputs gyro_bias_* are fa__<m>_gyro_bias's (FA_PLAIN: fa_<m>_gyro_bias's).
 */
#ifndef FIELDAHRS_METHODS_H
#define FIELDAHRS_METHODS_H

#define FA_METHODS(X)                                                                                              \
    X(1, FM, fm, FM_STATE_SIZE, FM_PARAM_SIZE, FA_FLAT, 0, "FM: the field-measurement EKF of Ko et al. (Sensors 2019) on Euler angles") \
    X(2, EKF, ekf, FM_STATE_SIZE, EKF_PARAM_SIZE, FA_FLAT, 0, "EKF: the paper's Euler-angle EKF with the field attitude as measurement") \
    X(3, CF, cf, CF_STATE_SIZE, CF_PARAM_SIZE, FA_FLAT, 0, "CF: Euler-angle complementary filter of time constant cf_tau") \
    X(4, NECF, necf, NECF_STATE_SIZE, NECF_PARAM_SIZE, FA_FLAT, 1, "NECF: Mahony's nonlinear explicit complementary filter with a gyro-bias integral (necf_kp, necf_ki)") \
    X(5, SR, sr, FM_STATE_SIZE, EKF_PARAM_SIZE, FA_FLAT, 0, "SR: Euler-angle EKF with the sine-rotation-vector innovation (Ko, Jeong & Bae, Sensors 2016)") \
    X(6, FMQ, fmq, FMQ_STATE_SIZE, FMQ_PARAM_SIZE, FA_OWN, 1, "FMQ: the field measurements in a multiplicative quaternion EKF with gyro-bias states and gating") \
    /* (a new method's line goes above this one) */

/* the parts of a method's own unit, FA_METHOD_PART when the list is included for them */
#define FA_PART_KERNEL 1 /* its per-sample functions and entries: by the one-unit kernel, fieldahrs_kernel.c */
#define FA_PART_PARAMS 2 /* fa_<m>_params and fa_<m>_reset: after the other builders, params_filters.c */

#endif

/* the units of the methods whose kernel is a file of its own (not one of the kernel's files that
 * fieldahrs_kernel.c includes): one #include each.  Outside the guard: included once per part. */
#ifdef FA_METHOD_PART
#endif /* FA_METHOD_PART (a new unit's #include goes above this line) */
