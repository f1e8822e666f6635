/*
 * fieldahrs_methods.h - the one list of the estimator methods: a method is registered by its line
 * in FA_METHODS and, when its kernel is a unit of its own, that unit's #include below (see
 * docs/adding-a-method.md).  From the list come the extension module's entries and its Stepper's
 * table (python/pyentries.c, python/pymodule.c), the prototypes of a method's entries
 * (fieldahrs_kernel.h, fieldahrs_params.h), the native FMU's method table FA_METHODS, its check of
 * the parameter `method` and the adapter of a method without FMU parameters of its own
 * (AttitudeEstimatorNative/methods.c, values.c); fieldahrs/registry.py reads the same lines for the
 * Python side (fieldahrs.METHODS, fieldahrs.native.METHOD_SIZES, the FMU's Enumeration items and
 * the bound of `method`).  Keep each line's form: registry.py parses it (one method per line, the
 * description without double quotes).
 *
 * X(id, NAME, m, XS, PRM, kind, gyro_bias, "description"):
 *   id          the value of the FMU parameter `method` (and the state images' method id);
 *   NAME        the FMU Enumeration item's name and the Python class, fieldahrs.<m>.<NAME>;
 *   m           the C prefix of its entries, fa_<m>_step, fa_<m>_step_out, fa_<m>_outputs,
 *               fa_<m>_run, fa_<m>_reset, fa_<m>_params, and its Python module fieldahrs/<m>.py;
 *   XS, PRM     the sizes of its state and parameter vectors (fieldahrs_layout.h's VECTOR names);
 *   kind        FA_FLAT: the four vectors xs, bs, prm, bprm, the generic entries, its FMU adapter
 *               fa__<m>_params written in methods.c (it has FMU parameters of its own);
 *               FA_PLAIN: as FA_FLAT, and no FMU parameter of its own: fa_<m>_params takes the
 *               common settings (fa_fm_settings), and methods.c's adapter is generated;
 *               FA_OWN: entries, sizes and FMU adapters of its own (FMQ's eight vectors);
 *   gyro_bias   1: the FMU's outputs gyro_bias_* are the method's fa__<m>_gyro_bias (methods.c; an
 *               FA_PLAIN method's fa_<m>_gyro_bias, in its unit), 0: none (zeros);
 *   description the Enumeration item's description.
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
