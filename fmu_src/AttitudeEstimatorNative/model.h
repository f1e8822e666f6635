/*
 * model.h - the AttitudeEstimator model behind the native FMUs (FMI 2.0 glue: fmi2.c, FMI 3.0
 * glue: fmi3.c).  The model knows nothing of FMI: its variables (value reference = position
 * in FA_VARIABLES), parameter checks, life cycle, doStep on the C kernel (fmu_src/native/) and
 * its state image are here; the glue only maps FMI calls and types onto these functions.  Its
 * units: model.c (life cycle, doStep, the FMI contract), methods.c (the method table), values.c
 * (the variables, get/set, the parameter checks), fmustate.c (the FMU states).
 *
 * Rules: no allocation (the glue allocates the fa_model struct once, at instantiation, and
 * frees it), no global mutable data, no I/O but the logger callback.  FMU states are kept in
 * FA_STATE_SLOTS slots inside the instance, so getting one allocates nothing either.
 */
#ifndef FA_MODEL_H
#define FA_MODEL_H

#include <stddef.h>

#include "fieldahrs_params.h"

#define FA_MODEL_IDENTIFIER "AttitudeEstimator"
/* GUID (FMI 2.0) and instantiation token (FMI 3.0); change it whenever a variable changes */
#define FA_MODEL_GUID "{6b1f3c2e-7d0a-4e55-9c1b-fa0000000008}"

/* X(name, type, kind, unit, start, description): type R (Real/Float64), I (Integer/Int32),
 * B (Boolean); kind IN (input), OUT (output, calculated), FIX (fixed parameter), TUN (tunable
 * parameter).  The builder (fieldahrs.fmu.native_fmu) writes modelDescription.xml from this list. */
#define FA_VARIABLES(X)                                                                                          \
    X(gyro_x, R, IN, "rad/s", 0.0, "body angular rate about body x (body frame x fwd, y right, z down)")        \
    X(gyro_y, R, IN, "rad/s", 0.0, "body angular rate about body y (body frame x fwd, y right, z down)")        \
    X(gyro_z, R, IN, "rad/s", 0.0, "body angular rate about body z (body frame x fwd, y right, z down)")        \
    X(acc_x, R, IN, "m/s2", 0.0, "specific force along body x (level at rest: (0, 0, -g))")                     \
    X(acc_y, R, IN, "m/s2", 0.0, "specific force along body y (level at rest: (0, 0, -g))")                     \
    X(acc_z, R, IN, "m/s2", -9.80665, "specific force along body z (level at rest: (0, 0, -g))")                \
    X(mag_x, R, IN, "uT", 30.7198, "raw magnetic field along body x")                                           \
    X(mag_y, R, IN, "uT", -4.1355, "raw magnetic field along body y")                                           \
    X(mag_z, R, IN, "uT", 39.0659, "raw magnetic field along body z")                                           \
    X(roll, R, OUT, "rad", 0.0, "roll (ZYX Euler, body to NED)")                                                \
    X(pitch, R, OUT, "rad", 0.0, "pitch (ZYX Euler)")                                                           \
    X(yaw, R, OUT, "rad", 0.0, "yaw (ZYX Euler), in (-pi, pi]")                                                 \
    X(q_w, R, OUT, "", 1.0, "attitude quaternion (Hamilton, body to NED, w >= 0), scalar part")                 \
    X(q_x, R, OUT, "", 0.0, "attitude quaternion (Hamilton, body to NED, w >= 0), x part")                      \
    X(q_y, R, OUT, "", 0.0, "attitude quaternion (Hamilton, body to NED, w >= 0), y part")                      \
    X(q_z, R, OUT, "", 0.0, "attitude quaternion (Hamilton, body to NED, w >= 0), z part")                      \
    X(mag_bias_x, R, OUT, "uT", 0.0, "estimated magnetometer bias along body x (0 without bias compensation)")  \
    X(mag_bias_y, R, OUT, "uT", 0.0, "estimated magnetometer bias along body y (0 without bias compensation)")  \
    X(mag_bias_z, R, OUT, "uT", 0.0, "estimated magnetometer bias along body z (0 without bias compensation)")  \
    X(roll_std, R, OUT, "rad", 0.0, "standard deviation of roll from the covariance P (0 for CF/NECF, which have none)") \
    X(pitch_std, R, OUT, "rad", 0.0, "standard deviation of pitch from the covariance P (0 for CF/NECF, which have none)") \
    X(yaw_std, R, OUT, "rad", 0.0, "standard deviation of yaw from the covariance P (0 for CF/NECF, which have none)") \
    X(status, I, OUT, "", 0, "bit flags, 0 = all inputs used: 1=GYRO_INVALID; 2=ACC_INVALID; 4=ACC_NORM; 8=MAG_INVALID; 16=MAG_DEGENERATE; 32=DT_INVALID; 64=DT_GAP; 128=PITCH_GUARD; 256=NOT_INITIALISED; 512=COV_RESET; 1024=SATURATED; 2048=INVALID_PARAMETERS; 4096=MAG_DISTURBED; 8192=ACC_DISTURBED; 16384=ACC_GATED; 32768=MAG_GATED; 65536=GATE_REANCHOR; 131072=GYRO_STALE; 262144=ACC_STALE; 524288=MAG_STALE; 1048576=DEGRADED; 2097152=HARD_IRON_CHANGED; 4194304=IMPLAUSIBLE") \
    X(method, I, FIX, "", 1, "estimator: the value of one of the items of the Enumeration Method, the registered methods") \
    X(bias_compensation, B, FIX, "", 1, "estimate and remove the magnetometer bias (paper sec. 3.2)")           \
    X(horizontal_mag, B, FIX, "", 0, "FM: use only the horizontal magnetic component (paper eqs. 46-49)")       \
    X(mag_ref_north, R, TUN, "uT", 30.7198, "geomagnetic reference field, north component (NED)")              \
    X(mag_ref_east, R, TUN, "uT", -4.1355, "geomagnetic reference field, east component (NED)")                \
    X(mag_ref_down, R, TUN, "uT", 39.0659, "geomagnetic reference field, down component (NED)")                \
    X(q_roll, R, TUN, "rad2/s", 1e-6, "process noise density of roll (FM, EKF, SR)")                            \
    X(q_pitch, R, TUN, "rad2/s", 1e-6, "process noise density of pitch (FM, EKF, SR)")                          \
    X(q_yaw, R, TUN, "rad2/s", 1e-6, "process noise density of yaw (FM, EKF, SR)")                              \
    X(r_acc, R, TUN, "", 4e-4, "FM: variance of each normalised accelerometer component")                      \
    X(r_mag, R, TUN, "", 4e-4, "FM: variance of each normalised magnetometer component")                       \
    X(r_roll, R, TUN, "rad2", 4e-4, "EKF/SR: variance of the measured roll")                                    \
    X(r_pitch, R, TUN, "rad2", 4e-4, "EKF/SR: variance of the measured pitch")                                  \
    X(r_yaw, R, TUN, "rad2", 1e-3, "EKF/SR: variance of the measured yaw")                                      \
    X(cf_tau, R, TUN, "s", 2.0, "CF: time constant")                                                            \
    X(necf_kp, R, TUN, "rad/s", 0.5, "NECF: proportional gain")                                                 \
    X(necf_ki, R, TUN, "1/s2", 0.02, "NECF: integral (gyro-bias) gain")                                         \
    X(bias_q_field, R, FIX, "uT2/s", 0.05, "bias filter: process noise on the calibrated field")               \
    X(bias_q_bias, R, FIX, "uT2/s", 1e-4, "bias filter: random-walk density of the bias")                      \
    X(bias_r, R, FIX, "uT2", 0.25, "bias filter: magnetometer noise variance per axis")                        \
    X(bias_std0, R, FIX, "uT", 60.0, "bias filter: prior standard deviation of each bias component")           \
    X(acc_tol, R, FIX, "", 0.5, "accelerometer used only while ||acc| - g| <= acc_tol * g")                    \
    X(dt_max, R, FIX, "s", 1.0, "longest step propagated; longer ones are a data gap")                         \
    X(gravity, R, FIX, "m/s2", 9.80665, "local gravity")                                                        \
    X(gyro_range, R, FIX, "rad/s", 34.90658503988659, "gyro full scale: a component at or beyond it is saturated and that sample not used (default 2000 deg/s)") \
    X(acc_range, R, FIX, "m/s2", 156.9064, "accelerometer full scale: a component at or beyond it is saturated and that sample not used (default 16 g)") \
    X(mag_range, R, FIX, "uT", 800.0, "magnetometer full scale: a component at or beyond it is saturated and that sample not used (default 800 uT)") \
    X(gate, B, FIX, "", 1, "chi-square innovation gates on the measurements (FM) and in the magnetometer-bias filter (every method); false: the paper's filters") \
    X(gate_alpha, R, FIX, "", 1e-6, "false-alarm probability per sample of the gates (bound: chi-square quantile with 3 degrees of freedom)") \
    X(gate_timeout, R, FIX, "s", 2.0, "a gate rejecting one sensor for longer than this re-anchors the filter on it") \
    X(gate_sync, R, FIX, "s", 0.02, "uncertainty of the magnetometer's sample time against the gyro's, allowed for by the gates") \
    X(rest_detection, B, FIX, "", 0, "FMQ: detect rest (gyro and accelerometer steady, vqf's thresholds) and measure the gyro bias from the resting gyro") \
    X(mag_delay, R, FIX, "s", 0.0, "FMQ: latency of the magnetometer against the gyro, modelled in the magnetometer-bias filter") \
    X(hard_iron_step, B, FIX, "", 1, "FMQ: a field whose norm, less the bias, departs from the reference after the bias filter's gate timed out is a changed hard iron: the bias estimate is re-opened") \
    X(init_from_fields, B, FIX, "", 1, "initialise from the first valid accelerometer and magnetometer sample (else from init_roll/pitch/yaw)") \
    X(init_roll, R, FIX, "rad", 0.0, "initial roll when init_from_fields is false")                             \
    X(init_pitch, R, FIX, "rad", 0.0, "initial pitch when init_from_fields is false")                           \
    X(init_yaw, R, FIX, "rad", 0.0, "initial yaw when init_from_fields is false")                             \
    X(gyro_bias_x, R, OUT, "rad/s", 0.0, "estimated gyro bias along body x; the filter integrates the rate gyro - gyro_bias (FMQ: its gyro-bias state; NECF: its integral term; 0 for FM, EKF, CF, SR, which have none)") \
    X(gyro_bias_y, R, OUT, "rad/s", 0.0, "estimated gyro bias along body y; the filter integrates the rate gyro - gyro_bias (FMQ: its gyro-bias state; NECF: its integral term; 0 for FM, EKF, CF, SR, which have none)") \
    X(gyro_bias_z, R, OUT, "rad/s", 0.0, "estimated gyro bias along body z; the filter integrates the rate gyro - gyro_bias (FMQ: its gyro-bias state; NECF: its integral term; 0 for FM, EKF, CF, SR, which have none)") \
    X(acc_lowpass, R, FIX, "s", 1.0, "FMQ: time constant of the low-pass of the accelerometer in the inertial frame (0 = off), non-negative") \
    X(acc_lowpass_order, I, FIX, "", 2, "FMQ: first-order stages of the accelerometer low-pass, 1 or 2, each of time constant acc_lowpass/acc_lowpass_order") \
    X(gyro_bias_std0, R, FIX, "rad/s", 0.008726646259971648, "FMQ: prior standard deviation of each gyro-bias component (default 0.5 deg/s), positive") \
    X(stale_time, R, FIX, "s", 0.25, "a sensor whose inputs repeat bit for bit this long while the others show motion is stale and not used (status GYRO_STALE, ACC_STALE, MAG_STALE); 0 = off") \
    X(stale_angle, R, FIX, "rad", 0.08726646259971647, "the motion (default 5 deg) the other sensors must show while a sensor repeats for it to be stale, in (0, pi/4)") \
    X(acc_valid, B, IN, "", 1, "true: acc_x/y/z carry a new accelerometer sample in this step; false: none (a slower sensor between its samples), acc_x/y/z ignored, no status bit") \
    X(mag_valid, B, IN, "", 1, "true: mag_x/y/z carry a new magnetometer sample in this step; false: none (e.g. a 10 Hz magnetometer on a 100 Hz IMU), mag_x/y/z ignored, no status bit")

/* FA_V_<name>: the value reference of each variable */
#define FA__ENUM(name, type, kind, unit, start, desc) FA_V_##name,
enum { FA_VARIABLES(FA__ENUM) FA_NV };
#undef FA__ENUM

typedef enum { FA_TYPE_R = 0, FA_TYPE_I = 1, FA_TYPE_B = 2 } fa_type;
typedef enum { FA_KIND_IN = 0, FA_KIND_OUT = 1, FA_KIND_FIX = 2, FA_KIND_TUN = 3 } fa_kind;

/* status codes: the numbers of fmi2Status and fmi3Status */
typedef enum { FA_OK = 0, FA_WARNING = 1, FA_DISCARD = 2, FA_ERROR = 3, FA_FATAL = 4 } fa_status;

typedef enum { FA_MODE_INSTANTIATED = 0, FA_MODE_INIT = 1, FA_MODE_STEP = 2, FA_MODE_TERMINATED = 3,
               FA_MODE_FAILED = 4 } fa_mode;

/* the states of the FMI state machines as bits, for the allowed-state masks of the glue (MASK_fmi2*
 * in fmi2.c, MASK_fmi3* in fmi3.c: one per FMI function).  FA_S_ERROR is the state after a refused
 * ExitInitializationMode (FA_MODE_FAILED): the instance cannot run.  Every other Error leaves the
 * instance as it was. */
#define FA_S_INSTANTIATED (1u << FA_MODE_INSTANTIATED)
#define FA_S_INIT (1u << FA_MODE_INIT)
#define FA_S_STEP (1u << FA_MODE_STEP)
#define FA_S_TERMINATED (1u << FA_MODE_TERMINATED)
#define FA_S_ERROR (1u << FA_MODE_FAILED)
#define FA_S_ANY (FA_S_INSTANTIATED | FA_S_INIT | FA_S_STEP | FA_S_TERMINATED | FA_S_ERROR)
#define FA_S_NONE 0u

/* doStep: currentCommunicationPoint must be the FMU's time t within FA_TIME_TOL(t) seconds */
#define FA_TIME_TOL(t) (1e-9 * ((t) > 1.0 ? (t) : (t) < -1.0 ? -(t) : 1.0))

/* the log categories of the model description (LogCategories), as bits of fa_model.log_on */
#define FA_NLOG 3
#define FA_LOG_ERROR 1u        /* logStatusError */
#define FA_LOG_WARNING 2u      /* logStatusWarning */
#define FA_LOG_EVENTS 4u       /* logEvents */
#define FA_LOG_ALL 7u

/* the logger the glue gives the model: one finished message (no format string) */
typedef void (*fa_log_fn)(void *env, fa_status status, const char *category, const char *message);

#define FA_NFAULT 22        /* kinds of status bit logged by episode (FA_FAULTS in model.c) */
#define FA_STATE_SLOTS 8    /* FMU states an instance can hold at once */
#define FA_MSG_LEN 240

/* ------------------------------------------------------------------ the method table
 * A method (FMU parameter `method`) is one entry of the static const table FA_METHODS in methods.c,
 * one per line of the method list (fieldahrs_methods.h):
 * its id, name, the sizes of its four kernel vectors and four functions over them (a fifth, the
 * gyro-bias estimate, NULL for a method without one).  The instance
 * keeps every vector in a buffer of FA_MAX_VECTOR doubles (each entry's sizes are checked against
 * it at compile time, FA_FIT in methods.c), so adding a method allocates nothing and changes no
 * struct here.  See docs/adding-a-method.md. */
#ifndef FA_MAX_VECTOR
#define FA_MAX_VECTOR 640   /* doubles per kernel vector (xs, bs, prm, bprm), for the largest method
                               * (FMQ: its state, ellipsoid-fit and rest-detector vectors, 565) */
#endif

typedef struct fa_method {
    int id;                             /* the value of the parameter `method` */
    const char *name;                   /* "FM", "EKF", ... */
    int xs_size, bs_size;               /* state vector, bias-filter state vector */
    int prm_size, bprm_size;            /* parameter vector, bias-filter parameter vector */
    /* the method's settings from the FMU variables v (by value reference) with the reference field
     * mag_ref, then its parameter vectors: the kernel's FA_PRM_ code, *which the refused setting */
    int (*params)(const double *v, const double mag_ref[3], double *prm, double *bprm, const char **which);
    /* base.Estimator.reset on the state vectors; x0 (roll, pitch, yaw) or NULL; returns the status */
    int (*reset)(double *xs, double *bs, const double *prm, const double *bprm, const double *x0);
    /* one sample u (gyro, acc, mag) over dt, then the 13 outputs (roll .. yaw_std); returns the status */
    int (*step)(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                double *out);
    /* the 13 outputs of the current state (after a reset) */
    void (*outputs)(const double *xs, const double *bs, const double *prm, double *out);
    /* the gyro-bias estimate b (rad/s, body frame; the rate used is gyro - b) of the state, or NULL
     * for a method without one (its outputs gyro_bias_* are 0) */
    void (*gyro_bias)(const double *xs, const double *prm, double b[3]);
} fa_method;

/* the table entry of a method id, NULL when it is not registered */
const fa_method *fa_method_find(int id);

/* one kind of status bit's episode: it starts with the bit and ends when the bit has been clear
 * for FA_EPISODE_HOLD; logged when it starts and ends, at most one logged start per kind in
 * FA_EPISODE_GAP (the others counted in quiet) */
typedef struct fa_episode {
    int active, logged;                 /* an episode is on; its start was logged */
    unsigned int samples;               /* samples with the bit in this episode */
    unsigned int episodes, quiet;       /* episodes so far; episodes not logged since the last logged one */
    double start, last, logged_at;      /* its first sample, the end of its last sample, the last logged start */
} fa_episode;

/* everything an FMU state holds: what a doStep depends on */
typedef struct fa_model_state {
    int mode;                           /* fa_mode */
    int tunable_dirty;                  /* a tunable parameter changed since the last step */
    int faults_logged;                  /* "not computing" logged after a refusal */
    const fa_method *method;            /* the running method (NULL before ExitInitializationMode) */
    double time;                        /* current communication point */
    double v[FA_NV];                    /* every variable's value, by value reference */
    double applied_mag_ref[3];          /* the reference field in use (a refused one is not) */
    double xs[FA_MAX_VECTOR];           /* the method's state vector (kernel layout, method->xs_size used) */
    double bs[FA_MAX_VECTOR];           /* bias-filter state vector (bs_size) */
    double prm[FA_MAX_VECTOR];          /* parameter vector (prm_size) */
    double bprm[FA_MAX_VECTOR];         /* bias-filter parameter vector (bprm_size) */
    unsigned int fault_count[FA_NFAULT]; /* samples with each kind's bit */
    fa_episode episode[FA_NFAULT];      /* each kind's episode (model.c, "episodes") */
    int started;                        /* the filter has been initialised (status without NOT_INITIALISED) */
    double t_started;                   /* the time it was */
    char failed[FA_MSG_LEN];            /* why initialisation was refused ("" if not) */
} fa_model_state;

typedef struct fa_model {
    fa_log_fn log;
    void *log_env;
    unsigned int log_on;                /* FA_LOG_* bits: the categories passed to the logger */
    int stop_defined;                   /* the experiment's stop time (SetupExperiment / EnterInitializationMode) */
    double stop_time;
    int dt_max_unchecked;               /* ExitInitializationMode passed, the first step not yet checked against dt_max */
    char name[64];
    fa_model_state s;
    fa_model_state slots[FA_STATE_SLOTS];
    int slot_used[FA_STATE_SLOTS];
} fa_model;

/* the variable table (static const data) */
const char *fa_var_name(unsigned int vr);
int fa_var_type(unsigned int vr);       /* fa_type, or -1 for an unknown value reference */
int fa_var_kind(unsigned int vr);

/* life cycle; logging_on: every category, else logStatusError only (errors are reported unless
 * SetDebugLogging switches them off too) */
void fa_model_init(fa_model *m, const char *instance_name, fa_log_fn log, void *log_env, int logging_on);
void fa_model_reset(fa_model *m);       /* back to the state right after fa_model_init */
fa_status fa_model_enter_init(fa_model *m, double start_time);
fa_status fa_model_exit_init(fa_model *m);
fa_status fa_model_do_step(fa_model *m, double t, double h);
fa_status fa_model_terminate(fa_model *m);

/* values; 'type' is the FMI type the host uses (FA_TYPE_R/I/B) */
fa_status fa_model_get(fa_model *m, fa_type type, unsigned int vr, double *value);
fa_status fa_model_set(fa_model *m, fa_type type, unsigned int vr, double value);
/* the array calls of both FMI versions (fmi2Real = fmi3Float64 = double, fmi2Integer = fmi3Int32 =
 * int): gets stop at the first refused value reference, sets check every one before setting any; time_vr: a value reference that reads the
 * current time (FMI 3.0's independent variable), or -1 */
fa_status fa_model_get_reals(fa_model *m, const unsigned int vr[], size_t n, double value[], long time_vr);
/* set_reals: fn names the FMI function in messages; in Step Mode a call with a tunable parameter is
 * checked as a whole (see FA_TUNABLES in values.c) and applied at once, or refused changing nothing */
fa_status fa_model_set_reals(fa_model *m, const char *fn, const unsigned int vr[], size_t n, const double value[]);
fa_status fa_model_get_ints(fa_model *m, const unsigned int vr[], size_t n, int value[]);
fa_status fa_model_set_ints(fa_model *m, const unsigned int vr[], size_t n, const int value[]);

/* FMU states: a handle is a slot of the instance */
fa_status fa_model_get_state(fa_model *m, void **state);       /* *state NULL: a new slot */
fa_status fa_model_set_state(fa_model *m, const void *state);
fa_status fa_model_free_state(fa_model *m, void **state);     /* NULL or *state NULL: nothing; freed: *state = NULL */
fa_status fa_model_state_image_size(fa_model *m, const void *state, size_t *size);
fa_status fa_model_serialize(fa_model *m, const void *state, unsigned char *bytes, size_t size);
fa_status fa_model_deserialize(fa_model *m, const unsigned char *bytes, size_t size, void **state);

/* logging helper for the glue (formats into a bounded buffer); passed on only when the category is on */
void fa_model_log(fa_model *m, fa_status status, const char *category, const char *fmt, ...);

/* ------------------------------------------------------------------ the FMI contract, for the glue
 * Each returns FA_OK, or logs an Error naming the FMI function fn and returns FA_ERROR having
 * changed nothing. */
/* the FMI function fn is allowed in the current state (mask: FA_S_* bits) */
fa_status fa_model_allowed(fa_model *m, const char *fn, unsigned int mask);
/* an array argument: p must not be NULL when n > 0 (what: its name) */
fa_status fa_model_array(fa_model *m, const char *fn, const char *what, const void *p, size_t n);
/* a pointer argument that must not be NULL */
fa_status fa_model_pointer(fa_model *m, const char *fn, const char *what, const void *p);
/* the experiment: a finite start time, and a stop time not before it when defined */
fa_status fa_model_setup(fa_model *m, const char *fn, double start_time, int stop_defined, double stop_time);
/* doStep's arguments: h finite and > 0, t finite and the FMU's time within FA_TIME_TOL, t + h not
 * past the stop time (when defined) */
fa_status fa_model_check_step(fa_model *m, const char *fn, double t, double h);
/* SetDebugLogging: on/off for the n categories named (n = 0: every category); an unknown name is an Error */
fa_status fa_model_set_logging(fa_model *m, const char *fn, int on, size_t n, const char *const categories[]);
/* the first doStep after ExitInitializationMode: dt_max must not be shorter than its step h (every
 * step would be a data gap); Error naming dt_max and fn, nothing changed, else FA_OK */
fa_status fa_model_check_dt_max(fa_model *m, const char *fn, double h);
/* a value reference settable with this type in the current state (nothing set) */
fa_status fa_model_check_set(fa_model *m, fa_type type, unsigned int vr);
/* the name of the current state, for messages */
const char *fa_model_state_name(const fa_model *m);

/* ------------------------------------------------------------------ between the model's units
 * (not for the glue) */
#define LOG_ERROR(m, ...) fa_model_log((m), FA_ERROR, "logStatusError", __VA_ARGS__)

/* model.c: ExitInitializationMode refused, the message (naming the parameter) logged and kept */
fa_status fa__refuse(fa_model *m, const char *fmt, ...);
/* methods.c: the text of a parameter builder's FA_PRM_ code; the registered methods "[1, 2, ...] (1=FM, ...)" */
const char *fa__prm_why(int rc);
void fa__registered(char *buf, size_t n);
/* values.c: the start values; ExitInitializationMode's parameter checks (FA_OK: the method in
 * *me, the reference field in mref, x0 unless init_from_fields); an FMU state image's tunables */
void fa__start_values(fa_model_state *s);
fa_status fa__check_parameters(fa_model *m, const fa_method **me, double mref[3], double x0[3]);
void fa__apply_tunables(fa_model *m);

#endif
