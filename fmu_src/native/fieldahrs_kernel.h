/*
 * fieldahrs_kernel.h - the FM method (Ko, Jeong, Hwang & Pyun, Sensors 19(2):330, 2019) and its
 * §3.2 magnetometer-bias filter, one sample at a time, in C99.
 *
 * This is a port of the Python reference in fmu_src/fieldahrs/ (fm.py, front.py, base.py, euler.py,
 * magbias.py, gating.py, rotation.py, trig.py), which stays the executable specification.  Every Python
 * kernel function has exactly one C function here, named like it with the prefix "fa_" (a
 * leading underscore kept: _bias_row -> fa__bias_row), with the same arguments in the same
 * order; where the Python returns a tuple, the C function returns the first integer of it (a
 * status) and/or writes the rest through output pointers appended after the Python arguments.
 * Every expression is evaluated in Python's order (left to right: a*b + c*d + e is
 * ((a*b)+(c*d))+e), so that, compiled with
 *
 *     -O2 -std=c99 -ffp-contract=off -fno-fast-math     (no fused multiply-add, no reassociation)
 *
 * the results are the interpreted Python's floats bit for bit (tests/test_native.py).  A change of
 * a Python kernel function must be made in its C twin too, or that test fails.  (The pragmas below
 * turn contraction off for gcc, clang and MSVC whatever the flags.)
 *
 * Rules of the kernel: no allocation, no global or static mutable data, no I/O; all state lives
 * in the caller's arrays (reentrant: independent instances may run in different threads).  No libm:
 * trig.c's functions (trig.py's), the same floats with every C library.
 *
 * Where the interpreted Python would raise (math.sin(inf) -> ValueError, a float division by an
 * exact zero -> ZeroDivisionError), the C code carries on with IEEE inf/NaN; the reference guards
 * those cases itself (|w|² finite for a usable gyro, inverse_sym3 of a singular matrix,
 * sync_variance for dt² = 0), so the regression set reaches none.
 */
#ifndef FIELDAHRS_KERNEL_H
#define FIELDAHRS_KERNEL_H

#include <stdint.h>

/* no fused multiply-add (gcc ignores the standard pragma; its vectorisers fuse a*b +- c*d where the
 * target has FMA, -ffp-contract=off or not: off there) */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#if defined(__FP_FAST_FMA)
#pragma GCC optimize("no-tree-slp-vectorize", "no-tree-loop-vectorize")
#endif
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define FA_KERNEL_VERSION 20

/* FA_API marks the entry points (always external).  FA_FUNC marks the other kernel functions:
 * external too when each .c file is compiled on its own, static in the one-translation-unit build
 * (fieldahrs_kernel.c defines FA_UNITY), so that the compiler inlines them into the entry points
 * (about a quarter fewer instructions per sample); always, except in the native FMU's compact
 * build (FA_COMPACT), where gcc decides: each shared function once rather than in every entry
 * point, 18 kB less of the compressed FMU, the C host's median step within its noise.  Either
 * way the floats are the same. */
#ifndef FA_API
#define FA_API
#endif
/* FA_SETUP marks the entry points that run once per instantiation or parameter change (the
 * settings' defaults, fa_<m>_params, fa_<m>_reset): cold, so optimised for size and kept out of the
 * per-sample code (about 0.5 kB of the compressed FMU); the floats are the same either way */
#if defined(__GNUC__)
#define FA_SETUP __attribute__((cold))
#else
#define FA_SETUP
#endif
#if defined(FA_UNITY) && defined(__GNUC__) && !defined(FA_COMPACT)
#define FA_FUNC static inline __attribute__((always_inline))
#elif defined(FA_UNITY)
#define FA_FUNC static
#else
#define FA_FUNC
#endif
/* FA_FLATTEN marks FM's and FMQ's step: in the one-unit build with gcc or clang every kernel function it calls
 * is inlined into it, the entry points fa_sincos and fa_bias_* included.  FA_HOT marks the loops
 * (FM's run, step_out and lanes, FMQ's run and step_out): flattened too (fa_fm_step inlined), and with gcc on x86-64 glibc
 * compiled twice, for the baseline ISA and for AVX (target_clones: the loader picks one).  The AVX
 * clone's 3-operand scalar instructions save register copies; they round alike (IEEE per operation;
 * no FMA: AVX has none and -ffp-contract=off), so both clones give the Python reference's floats.  FA_COMPACT turns both off
 * (the native FMU, whose binary must stay small). */
#if defined(FA_UNITY) && defined(__GNUC__) && !defined(FA_COMPACT)
#define FA_FLATTEN __attribute__((flatten))
#if defined(__x86_64__) && defined(__ELF__) && defined(__GLIBC__) && !defined(__clang__)
#define FA_HOT __attribute__((flatten, target_clones("avx", "default")))
#else
#define FA_HOT __attribute__((flatten))
#endif
#else
#define FA_FLATTEN
#define FA_HOT
#endif

/* ---------------------------------------------------------------- status bits (base.Status) */
#define FA_GYRO_INVALID 1
#define FA_ACC_INVALID 2
#define FA_ACC_NORM 4
#define FA_MAG_INVALID 8
#define FA_MAG_DEGENERATE 16
#define FA_DT_INVALID 32
#define FA_DT_GAP 64
#define FA_PITCH_GUARD 128
#define FA_NOT_INITIALISED 256
#define FA_COV_RESET 512
#define FA_SATURATED 1024
#define FA_ACC_GATED 16384
#define FA_MAG_GATED 32768
#define FA_GATE_REANCHOR 65536
#define FA_GYRO_STALE 131072   /* stale.py: the gyro repeats while the field turns elsewhere: not used */
#define FA_ACC_STALE 262144    /* stale.py: the accelerometer repeats while the gyro turns it: not used */
#define FA_MAG_STALE 524288    /* stale.py: the magnetometer repeats while the gyro turns it: not used */

/* ------------------------------------------------------------------ the flat vectors' layout
 * Every state, parameter and output vector's slots are listed once, in fieldahrs_layout.h; from
 * that list come here, for each slot VEC(prefix, NAME, n, field, ...) or ONE(prefix, NAME, field,
 * ...) of a block, its offset FA_<prefix>_<NAME> in the vector (an enum constant: offsets run on
 * cumulatively, from where the block's `after` ends), the block's FA_<block>_BASE, _SIZE and _END,
 * a struct of the block's doubles (`type`, member `field`) to read a vector through, and each
 * vector's size (FM_STATE_SIZE, ...).  The struct has no padding (checked: its size is the
 * block's doubles), so its members lie at the offsets less FA_<block>_BASE; tests/test_layout.py
 * compares the lot with fieldahrs/layout.py's reading of the same list. */
#include "fieldahrs_layout.h"
#if defined(_MSC_VER) && !defined(__cplusplus)
#define FA__INLINE __inline
#else
#define FA__INLINE inline
#endif
enum { FA_NONE_END = 0 };
#define FA__OFFSET_V(p, N, n, f, d) FA_##p##_##N, FA__##p##_##N##_LAST = FA_##p##_##N + (n) - 1,
#define FA__OFFSET_S(p, N, f, d) FA_##p##_##N,
#define FA__OFFSETS(blk, after, type)                                                                 \
    enum {                                                                                            \
        FA_##blk##_BASE = FA_##after##_END,                                                           \
        FA__##blk##_BEFORE = FA_##blk##_BASE - 1,                                                     \
        FA_LAYOUT_##blk(FA__OFFSET_V, FA__OFFSET_S) FA_##blk##_END,                                   \
        FA_##blk##_SIZE = FA_##blk##_END - FA_##blk##_BASE                                            \
    };
FA_LAYOUT_BLOCKS(FA__OFFSETS)
#define FA__MEMBER_V(p, N, n, f, d) double f[n];
#define FA__MEMBER_S(p, N, f, d) double f;
#define FA__STRUCT(blk, after, type)                                                                  \
    typedef struct {                                                                                  \
        FA_LAYOUT_##blk(FA__MEMBER_V, FA__MEMBER_S)                                                   \
    } type;                                                                                           \
    typedef char fa__##type##_unpadded[(sizeof(type) == FA_##blk##_SIZE * sizeof(double)) ? 1 : -1]; \
    static FA__INLINE type *fa__block_##blk(double *v)                                                \
    {                                                                                                 \
        void *b = v + FA_##blk##_BASE;                                                                \
        return (type *)b;                                                                             \
    }                                                                                                 \
    static FA__INLINE const type *fa__cblock_##blk(const double *v)                                   \
    {                                                                                                 \
        const void *b = v + FA_##blk##_BASE;                                                          \
        return (const type *)b;                                                                       \
    }
FA_LAYOUT_BLOCKS(FA__STRUCT)
/* FA_BLOCK(blk, v): the block blk of the vector v (double *) as its struct, FA_CBLOCK of a const
 * vector: FA_BLOCK(FMQ_PARAM, prm)->tm2 is prm[FA_QP_TM2].  Valid C: each member is a double at the
 * double the vector holds there, and an access by a struct lvalue to doubles is one by "an aggregate
 * type that includes [double] among its members" (C99 6.5p7); gcc's type-based alias analysis
 * agrees (a struct's alias set contains its members'), so mixing v[k] with the struct is safe under
 * -fstrict-aliasing.  The pointer passes through a void * variable rather than one cast, which
 * -Wstrict-aliasing=1 (any cast between unlike pointer types, "least accurate") would flag.  One
 * rule: a vector is read through one block type at a place, never two overlaying the same doubles
 * (FM's, CF's and NECF's states all start at 0): to gcc two structs of doubles do not alias. */
#define FA_BLOCK(blk, v) fa__block_##blk(v)
#define FA_CBLOCK(blk, v) fa__cblock_##blk(v)
#define FA__VECTOR(size, last) size = FA_##last##_END,
enum { FA_LAYOUT_VECTORS(FA__VECTOR) FA__VECTORS_END };
/* the front-end reads every method's initialised flag at FA_FM_INIT but FMQ's (fa_front.init) */
typedef char fa__init_shared[((int)FA_CF_INIT == (int)FA_FM_INIT && (int)FA_NECF_INIT == (int)FA_FM_INIT) ? 1 : -1];
/* front.LOST: a gate clock past any timeout */
#define FA_LOST 1e300

/* the bias filter's working tuple (bias_load): s (6), A upper (6), C (9, row major), B upper (6) */
#define FA_BIAS_TUPLE 27

/* ================================================================== stale.py */
/* FA_RARE marks functions every method's step calls on every sample that are still not inlined
 * into each (in the one-unit build), so that the FMU stays small: a call costs a few ns, the
 * floats are the same either way */
#if defined(FA_UNITY) && defined(__GNUC__)
#define FA_RARE static __attribute__((noinline))
#else
#define FA_RARE FA_FUNC
#endif
/* stale_gyro: whether the rate is stale (bs the bias filter's state, bprm its parameters) */
FA_RARE int fa_stale_gyro(double *bs, const double *bprm, double gx, double gy, double gz, double dt, double dt_max);
/* stale_fields: bit 1 the accelerometer is stale, bit 2 the magnetometer; g the rate as used */
FA_RARE int fa_stale_fields(double *bs, const double *bprm, double gx, double gy, double gz, double ax, double ay,
                            double az, double mx, double my, double mz, double dt, double dt_max);
/* stale_params */
FA_FUNC void fa_stale_params(double *bprm, double stale_time, double stale_angle);
/* stale.turn_seen: a world-fixed direction at a[k .. k + 2] as the body sees it after dt at w */
FA_FUNC void fa__stale_turn_seen(double *a, int k, double wx, double wy, double wz, double dt);
/* stale._apart: the angle between u and v exceeds the one of squared cosine c2 */
FA_FUNC int fa__stale_apart(double ux, double uy, double uz, double vx, double vy, double vz, double c2);

/* ================================================================== plausible.py */
#define FA_IMPLAUSIBLE 4194304            /* a likely unit or wiring error found at start-up */
#define FA_PLAUSIBLE_TIME 2.0             /* s of usable samples looked at */
#define FA_PLAUSIBLE_SAMPLES 20           /* ... and at least this many */
FA_FUNC void fa_plausible_params(double *bprm, double sin_dip);
FA_RARE int fa_plausible(double *a, const double *p, double gx, double gy, double gz, double ax, double ay, double az,
                         double mx, double my, double mz, double dt, double dt_max);

/* ================================================================== guard.py */
#define FA_GUARD_NORM 0.1                 /* relative departure of |m~ - b| from |m_g|: a disturbance */
#define FA_GUARD_STEADY 3.0               /* uT: one steady offset */
#define FA_GUARD_LEARN 10.0               /* s: a steady offset this long is a new hard iron */
#define FA_GUARD_TURN 0.5235987755982988  /* rad (30 deg): the turn that tells body from world */
#define FA_GUARD_MAX 60.0                 /* s: the longest suspicious episode */
#define FA_GUARD_PROBATION 10.0           /* s: the probation after a re-anchor */
#define FA_GUARD_DEPART 0.06               /* relative departure of |m~ - b| from N: not an Earth field */
#define FA_GUARD_DEPART_HOLD 1.0           /* s: how long it must last */
#define FA_GUARD_DRIFT 8.726646259971648e-4 /* rad/s (0.05 deg/s): the gyro drift allowed for the kept field */
#define FA_GUARD_NORM_TAU 60.0             /* s: time constant of the learned norm */
#define FA_GUARD_NORM_SETTLE 10.0          /* s: a candidate held this long is the learned norm */
#define FA_GUARD_CONSISTENT 4.0            /* |nu|^2 <= this x r: a consistent sample */
#define FA_GUARD_RETURN_HOLD 3.0           /* s: the consistent bias gives N this long: back to it */
#define FA_GUARD_RETURN_COS 0.5            /* cos 60 deg: the body's rotation over that hold, at least */
#define FA_HARD_IRON_CHANGED 2097152
#define FA_DEGRADED 1048576
#define FA_MAG_DISTURBED 4096
FA_FUNC void fa_guard_params(double *bprm, double mg_norm);
FA_FUNC void fa_guard_accept(double *a, double dt);
FA_FUNC int fa_guard_norm(double *a, const double *p, double mx, double my, double mz, double dt, double vb);
FA_FUNC int fa_guard_probation(const double *a);
FA_FUNC void fa_guard_turn(double *a, const double f[9]);
FA_RARE void fa_guard_keep(double *a, double vb);
FA_FUNC double fa_guard_tolerance(const double *a);
FA_FUNC int fa_guard_return(double *a, double mx, double my, double mz, double dt);
FA_FUNC void fa_guard_lose_track(double *a);
FA_FUNC void fa_guard_consistent(double *a, double nu2, double r, double vb);
FA_RARE void fa_guard_onset(double *a, double mx, double my, double mz, double dm2, double dt, double w2);
FA_RARE int fa_guard_timeout(double *a, const double *p, double v0, double v1, double v2, double mx, double my,
                             double mz, double dt, double w2, double vb);
FA_RARE void fa_guard_learn(double *a, double r, double v0, double v1, double v2);
FA_RARE void fa_guard_restore(double *a);

/* ================================================================== trig.py */
/* not inlined: FA_OUTLINE(_FUNC) in the compact build (FA_COMPACT), FA_CALLED in any */
#if defined(FA_UNITY) && defined(__GNUC__) && defined(FA_COMPACT)
#define FA_OUTLINE __attribute__((noinline))
#define FA_OUTLINE_FUNC static __attribute__((noinline))
#else
#define FA_OUTLINE
#define FA_OUTLINE_FUNC FA_FUNC
#endif
#if defined(__GNUC__)
#define FA_CALLED __attribute__((noinline))
#else
#define FA_CALLED
#endif
#define FA_SINCOS_LIMIT 1.0e4
/* GCC vector types (element-wise IEEE operations, no FMA under -ffp-contract=off); other compilers,
 * FA_COMPACT (lanes out of line: faster so) or -DFA_NO_VECTOR get the same operations lane by lane */
#if defined(__GNUC__) && !defined(FA_NO_VECTOR) && !defined(FA_COMPACT)
typedef double fa_v2 __attribute__((vector_size(16)));
typedef double fa_v4 __attribute__((vector_size(32)));
#endif

/* fa_sincos_lanes: up to FA_LANES arguments at once */
#define FA_LANES 4
FA_OUTLINE_FUNC void fa_sincos_lanes(int n, const double *x, int full, double *s_out, double *c_out);
FA_FUNC void fa_sincos2(double x0, double x1, double *s0, double *c0, double *s1, double *c1);
FA_FUNC void fa_sincos3(double x0, double x1, double x2, double *s0, double *c0, double *s1, double *c1, double *s2,
                        double *c2);
/* sincos_reduced: |x| < SINCOS_LIMIT only */
FA_FUNC void fa_sincos_reduced(double x, double *s, double *c);
/* sincos: any x */
FA_API FA_OUTLINE void fa_sincos(double x, double *s, double *c);
FA_API FA_CALLED double fa_atan(double x);
FA_API FA_CALLED double fa_atan2(double y, double x);
FA_API FA_CALLED double fa_asin(double x);
FA_API FA_CALLED double fa_exp(double x);
FA_API FA_CALLED double fa_erfc(double x);
FA_FUNC double fa_fabs(double x);
FA_FUNC double fa_floor(double x);
FA_FUNC double fa_ceil(double x);
FA_FUNC double fa_sqrt(double x);

/* ================================================================== rotation.py */
FA_FUNC double fa_wrap_angle(double a);
/* euler_to_quat: quaternion (w, x, y, z), w >= 0, of ZYX Euler angles (euler_to_quat_trig) */
FA_FUNC void fa_euler_to_quat(double phi, double theta, double psi, double q[4]);
FA_FUNC void fa_euler_to_quat_trig(double phi, double theta, double psi, double q[4]);
FA_FUNC void fa_quat_of_half_angles(double cr, double sr, double cp, double sp, double cy, double sy, double q[4]);
FA_FUNC void fa__rodrigues(double vx, double vy, double vz, double a2, double s, double c, double f[9]);
FA_FUNC void fa_rodrigues_coefficients(double a2, double sa, double ca, double *s, double *c);
FA_FUNC double fa__rotvec_exp(double vx, double vy, double vz, int full, double f[9]);
FA_FUNC void fa_rotvec_exp_scalar(double vx, double vy, double vz, double f[9]);
FA_FUNC void fa_rotvec_exp_trig(double vx, double vy, double vz, double a2, double sa, double ca, double f[9]);

/* quaternions (scalar first, Hamilton, body -> world): rotation.quat_multiply, quat_rotate_inv,
 * quat_from_rotvec (fa_sincos), quat_to_euler (fa_atan2, fa_asin) */
FA_FUNC void fa_quat_multiply(const double p[4], const double q[4], double o[4]);
FA_FUNC void fa_quat_rotate_inv(const double q[4], const double v[3], double o[3]);
FA_FUNC void fa_quat_from_rotvec(double vx, double vy, double vz, double q[4]);
FA_FUNC void fa_quat_to_euler(const double q[4], double e[3]);

/* ================================================================== front.py */
/* accel_tilt: roll, pitch from a^u (inverse of eq. 22) */
FA_FUNC void fa_accel_tilt(const double au[3], double *phi, double *theta);
/* tilt_yaw: tilt-compensated yaw from the field m */
FA_FUNC double fa_tilt_yaw(double phi, double theta, const double m[3], double declination);
/* field_attitude: fa_accel_tilt of a^u, then fa_tilt_yaw of m (NULL: psi untouched) */
FA_FUNC void fa_field_attitude(double aux, double auy, double auz, const double *m, double declination, double *phi,
                               double *theta, double *psi);
/* check_rate: the step and the gyro; returns st, outputs dt_ok, g_ok */
FA_FUNC int fa_check_rate(double gx, double gy, double gz, double dt, double dt_max, double gyro_range, int *dt_ok,
                          int *g_ok);
/* check_fields: the accelerometer and the magnetometer; returns st, outputs a_ok, a^u, |a|, m_ok */
FA_FUNC int fa_check_fields(double ax, double ay, double az, double mx, double my, double mz, double gravity,
                            double acc_tol, double acc_range, double mag_range, int *a_ok, double au[3],
                            double *a_norm, int *m_ok);
/* check_inputs: check_rate, then check_fields; returns st; outputs dt_ok, g_ok, a_ok, a^u, |a|, m_ok */
FA_FUNC int fa_check_inputs(double gx, double gy, double gz, double ax, double ay, double az, double mx, double my,
                    double mz, double dt, double gravity, double acc_tol, double dt_max, double gyro_range,
                    double acc_range, double mag_range, int *dt_ok, int *g_ok, int *a_ok, double au[3],
                    double *a_norm, int *m_ok);
/* compensate: eq. (20), m = m~ - b; returns ok (|m|² >= degenerate2) */
FA_FUNC int fa_compensate(double mx, double my, double mz, double bx, double by, double bz, double degenerate2,
                  double c[3]);

/* ================================================================== gating.py */
FA_FUNC int fa_gate_clear(double e2, double r, double bound);
/* gating.INNOV_TAU: time constant (s) of the innovations' low-pass that the std adds */
#define FA_INNOV_TAU 2.0
FA_FUNC double fa_innovation_alpha(double dt);
FA_FUNC double fa_innovation_variance(const double *e, double h2);
FA_FUNC void fa_inverse_sym3(const double P[6], double Y[6]);
FA_FUNC double fa_nis3(const double S[6], double v0, double v1, double v2);
FA_FUNC void fa_innovation_cov3(const double P[6], const double H[3][3], double r, double S[6]);
FA_FUNC int fa_gate_rejects3(const double P[6], const double H[3][3], double r, double v0, double v1, double v2,
                             double bound);
FA_FUNC double fa_sync_variance(double sync2, double gx, double gy, double gz, double mx, double my, double mz,
                                double dm2, double dt);

/* ================================================================== euler.py */
FA_FUNC void fa_kinematics(double sf, double cf, double st, double ct, double p, double q, double r, double d[3],
                   double Fe[5]);
FA_FUNC void fa_predict_covariance(const double P[6], const double Fe[5], double dt, const double Q[3], double Pout[6]);
FA_FUNC void fa_information_update(const double x[3], const double P[6], const double (*rows)[5], int nrows,
                           double xn[3], double Pn[6]);
FA_FUNC void fa_predict_trig(const double x[3], const double P[6], const double Q[3], double gx, double gy, double gz,
                     double dt, double sf, double cf, double st, double ct, double xo[3], double Po[6]);
FA_FUNC void fa_hold_covariance(const double P[6], const double Q[3], double q_no_gyro, double dt, double Po[6]);
FA_FUNC void fa_prior_covariance(const double P0[3], double P[6]);
FA_FUNC void fa_initial_state(double phi, double theta, double psi, double x[3]);
FA_FUNC int fa_finish(const double x[3], const double P[6], const double x_prior[3], int corrected, const double P0[3],
              double xo[3], double Po[6]);
FA_FUNC int fa__is_pd(const double P[6]);

/* ================================================================== magbias.py */
FA_API void fa_bias_reset(double *a, const double *p);
FA_API void fa_bias_init_from(double *a, const double *p, double mx, double my, double mz);
FA_API void fa_bias_lose_track(double *a);
FA_FUNC void fa_bias_load(const double *a, double t[FA_BIAS_TUPLE]);
FA_FUNC void fa_bias_store(double *a, const double t[FA_BIAS_TUPLE]);
FA_FUNC void fa__bias_predict_phi(double *a, const double *p, const double *f, double dt);
FA_API void fa_bias_predict(double *a, const double *p, int has_gyro, double gx, double gy, double gz, double dt);
FA_FUNC double fa__bias_take_sample(double *a, double mx, double my, double mz);
FA_FUNC int fa__bias_rejects(const double t[FA_BIAS_TUPLE], const double *p, double mx, double my, double mz,
                             double r, double dt, double gx, double gy, double gz, double dm2);
FA_FUNC void fa__bias_accept(double *a, double t[FA_BIAS_TUPLE], double mx, double my, double mz, double r);
FA_FUNC void fa__bias_row(const double t[FA_BIAS_TUPLE], int j, double z, double r, double out[FA_BIAS_TUPLE]);
FA_FUNC double fa_field_change2(const double *a, double mx, double my, double mz);
FA_FUNC double fa_bias_variance(const double *a);
FA_FUNC void fa_bias_innovation(const double t[FA_BIAS_TUPLE], double mx, double my, double mz, double v[3]);
FA_FUNC double fa_bias_nis(const double t[FA_BIAS_TUPLE], double mx, double my, double mz, double r);
/* bias_update: gated update; returns the gate's status bits (MAG_GATED, GATE_REANCHOR or 0) */
FA_API int fa_bias_update(double *a, const double *p, double mx, double my, double mz, double dt, double gx,
                          double gy, double gz);
/* bias_step_predict, bias_step_update: the two halves of fa_bias_step (b may be NULL) */
FA_FUNC void fa_bias_step_predict(double *a, const double *p, int has_gyro, double gx, double gy, double gz, double dt);
FA_FUNC int fa_bias_step_update(double *a, const double *p, int has_mag, double mx, double my, double mz, double dt,
                                double gx, double gy, double gz, double b[3]);
/* bias_step: predict with the gyro, update with the raw field; the bias estimate into b[3] (or
 * NULL); returns the gate's status bits */
FA_API int fa_bias_step(double *a, const double *p, int has_gyro, double gx, double gy, double gz, int has_mag,
                  double mx, double my, double mz, double dt, double b[3]);

/* ================================================================== fm.py */
FA_FUNC void fa_acc_model(double sf, double cf, double st, double ct, double ha[3], double Ha[3][3]);
FA_FUNC void fa_mag_model(double sf, double cf, double st, double ct, double sp, double cp, double mgx, double mgy,
                  double mgz, double hm[3], double Hm[3][3]);
FA_FUNC void fa_horizontal_component(const double m[3], const double au[3], double h[3]);
/* fa_horizontal_of: eq. (46) of (mx, my, mz) against a^u when a_ok, else against g (C only: the
 * Python writes horizontal_component((mx, my, mz), (aux, auy, auz) if a_ok else g)) */
FA_FUNC void fa_horizontal_of(double mx, double my, double mz, int a_ok, double aux, double auy, double auz,
                              const double g[3], double h[3]);
FA_FUNC void fa__keep_rows(double *xs, const double P[6], const double (*rows)[5], int n);
/* what correction_rows builds FM's six measurement rows from (fm.correction_rows's arguments) */
typedef struct {
    double sf, cf, st, ct, sp, cp; /* sin and cos of the predicted roll, pitch, yaw */
    int a_ok, m_ok;                /* the accelerometer's a^u, the compensated field m usable */
    double au[3], m[3];            /* a^u (unit), m (uT) */
    double ra, rm;                 /* r_acc, r_mag */
    int hor;                       /* eq. (49)'s horizontal reference rather than eq. (25)'s */
    const double *mgu, *mgh;       /* the unit reference, the unit horizontal reference (3 each) */
    const double *P;               /* P-, upper triangle (6) */
    double gate;                   /* the chi-square bound of 3 rows (inf: no gate) */
    double vbm, vsync;             /* added to both groups' variance (the bias estimate's), to the field's (timing) */
} fa_rows_in;
/* correction_rows: returns st (ACC_GATED, MAG_GATED, MAG_DEGENERATE); outputs the variances used
 * and the rows */
FA_FUNC int fa_correction_rows(const fa_rows_in *in, double *ra_out, double *rm_out, double rows[6][5]);
/* gate_clock: returns the new clock; *expired set */
FA_FUNC double fa_gate_clock(double t, int gated, int used, double dt, double timeout, int *expired);
/* fm_correct: FM's correction part of the front-end (vbm = tr(B)/|m_g|^2, vsync = gate_sync^2 w2) */
FA_FUNC int fa_fm_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                          double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                          void *ctx);
/* trace B / |m_g|²: the §3.2 estimate's variance in the field's units (0 without compensation) */
FA_FUNC double fa__fm_vbm(const double *bs, const double *prm);
FA_FUNC double fa_fm_gap(double *xs, const double *prm, double dt);
FA_FUNC double fa_fm_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt);
/* fm_step: one sample of FM on xs (FM_STATE_SIZE) and bs (BIAS_STATE_SIZE), the front-end fa_sample
 * (filters.c) with FM's parts; returns the status */
FA_API int fa_fm_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
               double ax, double ay, double az, double mx, double my, double mz, double dt);
FA_API void fa_fm_outputs(const double *xs, const double *bs, const double *prm, double *out);
FA_API int fa_fm_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                   double *out);
/* fm_run: fm_step over n samples; gyro/acc/mag (n,3), dts (n), euler (n,3), quat (n,4), status (n),
 * bias (n,3), std (n,3), all C-contiguous */
FA_API void fa_fm_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
               const double *acc, const double *mag, const double *dts, double *euler, double *quat,
               int64_t *status, double *bias, double *std);

/* ================================================================== the per-sample front-end and the Euler filters (front.py, euler.py, ekf.py, sr.py, cf.py) */
/* Every method's state vector starts with roll, pitch, yaw (rad) and keeps its initialised flag
 * at FA_FM_INIT; every parameter vector starts with FM's (the common header FA_LAYOUT_FM_PARAM: the
 * front-end reads FA_FM_GRAV, _ATOL, _DTMAX, _RANGES, _COMP, _DEGEN, _DECL; the parts what they
 * need), then the method's own entries (fieldahrs_layout.h).  EKF and SR keep FM's state layout
 * (at most 3 rows in the last correction; FA_FM_TACC the tilt gate's clock, FA_FM_TMAG the yaw
 * gate's) and leave the header's FA_FM_RA, _RM, _HOR, _MGH unused (FA_FM_GCHI: the bound of 3
 * rows).  CF holds P at its prior (it has no covariance; finish needs one). */

/* the parts of a method (front.sample's arguments); ctx is passed through to the parts that take it
 * (FMQ's: a struct fa_fmq_ctx of its other vectors; NULL for the other methods) */
typedef void (*fa_lost_fn)(double *xs);
typedef void (*fa_init_fn)(double *xs, const double *prm, double phi, double theta, double psi);
typedef double (*fa_gap_fn)(double *xs, const double *prm, double dt);
typedef double (*fa_predict_fn)(double *xs, const double *prm, double gx, double gy, double gz, double dt);
typedef double (*fa_hold_fn)(double *xs, const double *prm, double dt);
typedef int (*fa_correct_fn)(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                             double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                             void *ctx);
/* the optional hooks of the front-end (front.Front; NULL: the plain behaviour) */
typedef void (*fa_bias_rate_fn)(double *xs, const double *prm, double gx, double gy, double gz, double w[3]);
typedef void (*fa_raw_field_fn)(double *xs, const double *prm, double gx, double gy, double gz, double mx, double my,
                                double mz, double dt, void *ctx);
typedef void (*fa_applied_fn)(double *xs, double *bs, const double *prm, const double *bprm, int gst, double bx,
                              double by, double bz, void *ctx, double o[3]);
/* front.Front: where a method's vectors keep what the front-end reads, and its optional hooks.
 * prm[head .. head + 7] are gravity, acc_tol, dt_max, the three ranges, bias compensation and the
 * degenerate |m|^2, in this order (FA_FM_GRAV .. FA_FM_DEGEN less FA_FM_GRAV).  The front-end is
 * inlined with a constant fa_front, so that these are constants and NULL hooks cost nothing. */
typedef struct {
    int init;                  /* xs[init]: the initialised flag */
    int head;                  /* prm[head]: gravity, then the front-end's other parameters */
    int decl;                  /* prm[decl]: the declination */
    int anorm;                 /* xs[anorm] <- |a| of each usable accelerometer sample; -1: not kept */
    fa_bias_rate_fn bias_rate; /* the rate the bias filter turns with (zeros when unknown); NULL: the gyro's */
    fa_raw_field_fn raw_field; /* each usable raw field with a usable rate, before the bias filter */
    fa_applied_fn applied;     /* the bias subtracted (eq. 20), from the bias filter's; NULL: all of it */
} fa_front;
/* the front of FM, EKF, SR, CF and NECF: the common header, no hooks */
static const fa_front fa_plain_front = {FA_FM_INIT, FA_FM_GRAV, FA_FM_DECL, -1, 0, 0, 0};
/* a method's parts (front.sample's lost .. correct arguments), one constant struct per method */
typedef struct {
    fa_lost_fn lost;       /* an unusable dt: what the method forgets (fa_lost_nothing: nothing) */
    fa_init_fn init;       /* the first usable fields: initialise at their attitude */
    fa_gap_fn gap;         /* a step over dt_max: the method's gap */
    fa_predict_fn predict; /* a usable rate: the prediction */
    fa_hold_fn hold;       /* no usable rate: the hold */
    fa_correct_fn correct; /* the correction with the checked, compensated fields */
} fa_parts;
typedef int (*fa_step_fn)(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                          double gz, double ax, double ay, double az, double mx, double my, double mz, double dt);
typedef void (*fa_outputs_fn)(const double *xs, const double *bs, const double *prm, double *out);

/* front.sample: fa_sample_predict (the rate checks, the bias filter's prediction, gap/predict/hold)
 * then fa_sample_update (the field checks, the bias filter's update, compensation, initialisation or
 * correction), in filters.c (the sequence of every method, FMQ's too; described once, in
 * front.sample's docstring) */
FA_FUNC int fa_sample(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                      double ax, double ay, double az, double mx, double my, double mz, double dt, const fa_parts *pt,
                      const fa_front *fe, void *ctx);
FA_OUTLINE_FUNC int fa_sample_shared(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                                     double gz, double ax, double ay, double az, double mx, double my, double mz,
                                     double dt, const fa_parts *pt, const fa_front *fe, void *ctx);
FA_FUNC void fa_lost_nothing(double *xs);
FA_FUNC double fa_rate2(double gx, double gy, double gz);
FA_FUNC int fa_sample_step_out(fa_step_fn step, fa_outputs_fn outputs, double *xs, double *bs, const double *prm,
                               const double *bprm, const double *u, double dt, double *out);
/* the 13 outputs of sample k into the run's arrays (every <m>_run's) */
FA_FUNC void fa_store_outputs(const double *out, int64_t k, double *euler, double *quat, double *bias, double *std);
FA_FUNC void fa_sample_run(fa_step_fn step, fa_outputs_fn outputs, double *xs, double *bs, const double *prm,
                           const double *bprm, int64_t n, const double *gyro, const double *acc, const double *mag,
                           const double *dts, double *euler, double *quat, int64_t *status, double *bias, double *std);
FA_FUNC void fa_dcm_entries(double sf, double cf, double st, double ct, double sp, double cp, double e[9]);
FA_FUNC double fa_bias_yaw_variance(const double *xs, const double *bs, const double *prm);
FA_FUNC double fa_rows_nis(const double P[6], const double (*rows)[5], int n, double extra);
FA_FUNC void fa_sequential_update(const double x[3], const double P[6], const double (*rows)[5], int nrows,
                                  double xo[3], double Po[6]);
FA_FUNC void fa_euler_lost(double *xs);
FA_FUNC void fa_euler_init(double *xs, const double *prm, double phi, double theta, double psi);
FA_FUNC double fa_euler_gap(double *xs, const double *prm, double dt);
/* euler_predict: fa_sincos of each angle (libm != 0, libm_predict: the name kept) or fa_sincos2, the same floats */
FA_FUNC double fa_euler_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt, int libm);
FA_FUNC double fa_libm_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt);
FA_FUNC double fa_euler_hold(double *xs, const double *prm, double dt);
FA_FUNC void fa_attitude_outputs(const double *xs, const double *bs, const double *prm, double *out);
FA_FUNC void fa_euler_outputs(const double *xs, const double *bs, const double *prm, double *out);
/* measured_attitude: Python's None is has_tilt / has_yaw = 0 */
FA_FUNC void fa_measured_attitude(const double x[3], int a_ok, double aux, double auy, double auz, int m_ok, double mx,
                                  double my, double mz, double declination, int *has_tilt, double *phi,
                                  double *theta, int *has_yaw, double *psi);
FA_FUNC int fa_gated_rows(double *xs, const double *bs, const double *prm, double dt, double w2,
                          const double (*tilt)[5], int nt, const double (*yaw)[5], int ny, double rows[3][5], int *n);
FA_FUNC int fa_euler_update(double *xs, const double *bs, const double *prm, double dt, double w2,
                            const double (*tilt)[5], int nt, const double (*yaw)[5], int ny);
FA_FUNC int fa_ekf_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                           double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                           void *ctx);
FA_FUNC void fa_sine_rotation_vector(const double xp[3], const double xm[3], double s[3]);
FA_FUNC int fa_sr_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                          double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                          void *ctx);
FA_FUNC double fa_cf_gap(double *xs, const double *prm, double dt);
FA_FUNC double fa_cf_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt);
FA_FUNC double fa_cf_hold(double *xs, const double *prm, double dt);
FA_FUNC int fa_cf_correct(double *xs, const double *bs, const double *prm, double dt, int a_ok, double aux,
                          double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                          void *ctx);
/* the entries of each method m in ekf, sr, cf: <m>_step (returns the status), <m>_outputs (the 13
 * outputs of fa_fm_outputs; CF: std 0), <m>_step_out, <m>_run (arrays as fa_fm_run) */
FA_API int fa_ekf_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                       double ax, double ay, double az, double mx, double my, double mz, double dt);
FA_API void fa_ekf_outputs(const double *xs, const double *bs, const double *prm, double *out);
FA_API int fa_ekf_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                           double *out);
FA_API void fa_ekf_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                       const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                       int64_t *status, double *bias, double *std);
FA_API int fa_sr_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                      double ax, double ay, double az, double mx, double my, double mz, double dt);
FA_API void fa_sr_outputs(const double *xs, const double *bs, const double *prm, double *out);
FA_API int fa_sr_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                          double *out);
FA_API void fa_sr_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                      const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                      int64_t *status, double *bias, double *std);
FA_API int fa_cf_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                      double ax, double ay, double az, double mx, double my, double mz, double dt);
FA_API void fa_cf_outputs(const double *xs, const double *bs, const double *prm, double *out);
FA_API int fa_cf_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                          double *out);
FA_API void fa_cf_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                      const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                      int64_t *status, double *bias, double *std);
/* (end of the per-sample front-end and the Euler filters (front.py, euler.py, ekf.py, sr.py, cf.py)) */

/* ================================================================== necf.py */
/* NECF's vectors: FA_LAYOUT_NECF_STATE and _PARAM (fieldahrs_layout.h).  (quat_to_euler calls
 * fa_asin and fa_atan2, quat_from_rotvec fa_sincos, as the Python trig's.) */
FA_FUNC void fa_necf_init(double *xs, const double *prm, double phi, double theta, double psi);
FA_FUNC void fa_necf_rotate(double *xs, double vx, double vy, double vz);
FA_FUNC double fa_necf_gap(double *xs, const double *prm, double dt);
FA_FUNC double fa_necf_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt);
FA_FUNC double fa_necf_hold(double *xs, const double *prm, double dt);
FA_FUNC int fa_necf_correct(double *xs, const double *bs, const double *prm, double dtc, int a_ok, double aux,
                            double auy, double auz, int m_ok, double mx, double my, double mz, double w2,
                            void *ctx);
FA_API int fa_necf_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                        double gz, double ax, double ay, double az, double mx, double my, double mz, double dt);
FA_API void fa_necf_outputs(const double *xs, const double *bs, const double *prm, double *out);
FA_API int fa_necf_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u, double dt,
                            double *out);
FA_API void fa_necf_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n, const double *gyro,
                        const double *acc, const double *mag, const double *dts, double *euler, double *quat,
                        int64_t *status, double *bias, double *std);
/* (end of necf.py) */

/* ================================================================== fmq.py, magcal.py, rest.py */
/* FMQ (fmq.py): the field measurements in a multiplicative quaternion EKF, with its ellipsoid fit
 * (magcal.py), rest detector (rest.py), magnetometer delay line and the plain-arithmetic linear
 * algebra they need (linalg.py).  Status bits of FMQ (base.Status): */
#ifndef FA_ACC_DISTURBED
#define FA_ACC_DISTURBED 8192
#endif

/* linalg.py: JACOBI_SWEEPS; the largest n of ldlt_pd/ldlt_solve here (the excitation test's 9) */
#define FA_JACOBI_SWEEPS 50
#define FA_LDLT_MAX 9

/* FMQ's vectors: FA_LAYOUT_FMQ_STATE and _PARAM, the ellipsoid fit's FA_LAYOUT_ELLIPSOID_*, the
 * rest detector's FA_LAYOUT_REST_* (fieldahrs_layout.h).  mag_delay's lag round(mag_delay/dt) is
 * clamped to FA_FMQ_MAX_LAG samples (FMQ refuses mag_delay > MAG_DELAY_MAX = 1 s). */
/* fmq.TILT_REANCHOR_CHORD2: 2 - 2 cos 60 deg, the tilt re-anchor's squared chord */
#define FA_FMQ_TILT_REANCHOR_CHORD2 1.0
/* fmq.BIAS_OPEN_TAUS: the bias clock's limit in tau_mag */
#define FA_FMQ_BIAS_OPEN_TAUS 3.0

#define FA_FMQ_REANCHOR_CHORD2 0.2679491924311228 /* fmq.REANCHOR_CHORD2: 2 - 2 cos 30 deg */
/* fmq_outputs: FA_LAYOUT_OUTPUTS, the bias the §3.2 estimate (zeros without compensation), the std
 * of the three attitude error angles from P */

/* rotation.py (the quaternion functions FMQ uses) */
/* linalg.py */
FA_FUNC void fa_sym3_eigh(double a00, double a01, double a02, double a11, double a12, double a22, double w[3],
                          double V[9]);
FA_FUNC void fa_sym3_eigvals(double a00, double a01, double a02, double a11, double a12, double a22, double w[3]);
FA_FUNC int fa_ldlt_factor(const double *A, int n, double shift, double *L, double *d);
FA_FUNC int fa_ldlt_pd(const double *A, int n, double shift);
FA_FUNC int fa_ldlt_solve(const double *A, int n, const double *y, double *x);
FA_FUNC void fa_lowpass3(double *v, double a, double x, double y, double z);
/* linalg helpers for the tests (the same functions as entry points): w (3), V (9); returns nothing */
FA_API void fa_sym3_eigh_api(const double a[6], double w[3], double V[9]);
FA_API int fa_ldlt_pd_api(const double *A, int n, double shift);
FA_API int fa_ldlt_solve_api(const double *A, int n, const double *y, double *x);
/* magcal.py */
FA_FUNC void fa_quadric_row(double ux, double uy, double uz, double h[9]);
FA_FUNC void fa__rls_row(double *s, const double h[9], double y);
FA_FUNC int fa__near_sphere(double q00, double q01, double q02, double q11, double q12, double q22, double ratio2);
FA_FUNC int fa__centre(const double x[9], double ratio2, double c[3]);
FA_API void fa_ellipsoid_reset(double *s, const double *p);
FA_API int fa_ellipsoid_update(double *s, const double *p, double gx, double gy, double gz, double mx, double my,
                               double mz, double dt);
/* rest.py */
FA_API void fa_rest_reset(double *s);
FA_API int fa_rest_update(double *s, const double *p, int has_gyro, double gx, double gy, double gz, int has_acc,
                          double ax, double ay, double az, double dt);
/* magbias.py: MagBiasKF.reopen (used by FMQ's hard-iron step test) */
FA_API void fa_bias_reopen(double *a, const double *p, double mx, double my, double mz);
/* fmq.py: FMQ's parts of the front-end (fa_sample), then the whole sample.  ctx: FMQ's other
 * vectors, the ellipsoid fit's and the rest detector's with their parameters */
typedef struct {
    double *es, *rs;
    const double *eprm, *rprm;
} fa_fmq_ctx;
FA_FUNC void fa_measurement_rows(const double q[4], const double r[3], double v[3], double H[3][3]);
FA_FUNC void fa_fmq_prior(double *xs, const double *prm);
FA_API void fa_fmq_reset_state(double *xs, double *es, double *rs, const double *prm, const double *eprm);
FA_API void fa_fmq_init(double *xs, const double *prm, double phi, double theta, double psi);
FA_FUNC double fa__round_half_even(double x);
FA_FUNC void fa_fmq_gyro_for_bias(double *xs, const double *prm, double gx, double gy, double gz, double w[3]);
FA_FUNC void fa_fmq_mag_sample(double *xs, const double *prm, double gx, double gy, double gz, double mx, double my,
                               double mz, double dt, void *ctx);
FA_FUNC int fa_fmq_bias_usable(const double *bs, const double *prm);
FA_FUNC void fa_fmq_confident_part(const double *bs, const double *prm, double bx, double by, double bz, double o[3]);
FA_FUNC void fa_fmq_floor_ramp(const double *bs, const double *prm, double bx, double by, double bz, double o[3]);
FA_FUNC int fa_fmq_hard_iron_step(double *xs, double *es, const double *prm, const double *eprm, int gst);
FA_FUNC void fa_fmq_bias_applied(double *xs, double *bs, const double *prm, const double *bprm, int gst, double bx,
                                 double by, double bz, void *ctx, double o[3]);
FA_FUNC void fa__mirror(double *xs, int n);
/* predict, hold (predict_no_gyro) and gap return dt (the step FMQ's correction does not use) */
FA_FUNC void fa__mirror6(double *P, int n);
FA_FUNC double fa_fmq_predict(double *xs, const double *prm, double gx, double gy, double gz, double dt);
FA_FUNC double fa_fmq_predict_no_gyro(double *xs, const double *prm, double dt);
FA_FUNC double fa_fmq_gap(double *xs, const double *prm, double dt);
FA_FUNC void fa_fmq_rest(double *xs, double *rs, const double *prm, const double *rprm, int a_ok, double aux,
                         double auy, double auz, double an);
FA_FUNC int fa__apply_rows(double *xs, const double *prm, const double *rows, int nrows, int na);
/* fmq_correct: the correction part (its dt and w2 unused: FMQ keeps its step in xs) */
FA_FUNC int fa_fmq_correct(double *xs, const double *bs, const double *prm, double dtc, int a_ok, double aux,
                           double auy, double auz, int m_ok, double mx, double my, double mz, double w2, void *ctx);
/* fmq_step: one sample of FMQ on xs (FMQ_STATE_SIZE), es (ELLIPSOID_STATE_SIZE), rs
 * (REST_STATE_SIZE), bs (BIAS_STATE_SIZE) with their parameter vectors, the front-end fa_sample
 * (filters.c) with FMQ's parts; returns the status */
FA_API int fa_fmq_step(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                       const double *rprm, const double *bprm, double gx, double gy, double gz, double ax, double ay,
                       double az, double mx, double my, double mz, double dt);
FA_API void fa_fmq_outputs(const double *xs, const double *bs, const double *prm, double *out);
FA_API int fa_fmq_step_out(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                           const double *rprm, const double *bprm, const double *u, double dt, double *out);
/* fmq_run: fmq_step over n samples; arrays as fa_fm_run's */
FA_API void fa_fmq_run(double *xs, double *es, double *rs, double *bs, const double *prm, const double *eprm,
                       const double *rprm, const double *bprm, int64_t n, const double *gyro, const double *acc,
                       const double *mag, const double *dts, double *euler, double *quat, int64_t *status,
                       double *bias, double *std);
/* (end of fmq.py, magcal.py, rest.py) */

/* ================================================================== state images (image.c) */
/* the library's state image of an estimator (layout in image.c; fieldahrs/image.py makes the same
 * bytes): magic "FAHRSLIB", format version, method id, status, the state vectors' sizes, their
 * numbers as IEEE bits, FNV-1a 64 of it all; every integer little-endian */
#define FA_IMAGE_FORMAT 1
/* method ids (the native FMU's `method` parameter numbers) */
#define FA_METHOD_FM 1
/* fa_image_unpack's refusals */
#define FA_IMAGE_E_SIZE 1     /* not the size of an image of this layout (truncated, extended) */
#define FA_IMAGE_E_MAGIC 2    /* not a fieldahrs state image */
#define FA_IMAGE_E_CHECKSUM 3 /* checksum mismatch (corrupted) */
#define FA_IMAGE_E_VERSION 4  /* another image format version */
#define FA_IMAGE_E_METHOD 5   /* the image of another method */
#define FA_IMAGE_E_LAYOUT 6   /* another kernel layout (number or sizes of the state vectors) */
/* image_size: bytes of the image of nvec vectors of these sizes */
FA_API int64_t fa_image_size(int nvec, const int *sizes);
/* image_pack: the image into out (cap bytes); returns its size, or -1 if cap is too small */
FA_API int64_t fa_image_pack(int method, int status, int nvec, const int *sizes, const double *const *vecs,
                             unsigned char *out, int64_t cap);
/* image_unpack: checks the n bytes at in against method and layout, then (only then) writes the
 * vectors and *status; returns 0 or an FA_IMAGE_E_* code (nothing written) */
FA_API int fa_image_unpack(int method, int nvec, const int *sizes, double *const *vecs, int *status,
                           const unsigned char *in, int64_t n);
/* (end of state images (image.c)) */

/* ================================================================== BatchFM lanes (lanes.c) */
/* one run of BatchFM: its FM state vector, then its bias-filter state vector */
#define FA_LANE_ROW (FM_STATE_SIZE + BIAS_STATE_SIZE)
/* runs per block of W (16: with AVX-512 the lanes' ints, 32-bit, fill a vector of 16 when their
 * doubles fill two of 8; 8 runs would leave gcc at 256-bit vectors) */
#define FA_LANE_BLOCK 16
/* fm_lanes: fa_fm_step on each of M runs, W in ceil(M / FA_LANE_BLOCK) blocks of FA_LANE_ROW x
 * FA_LANE_BLOCK doubles (number k of run j at W[((j / FA_LANE_BLOCK) * FA_LANE_ROW + k) *
 * FA_LANE_BLOCK + j % FA_LANE_BLOCK], the last block's lanes beyond M padding), run j's sample
 * gyro/acc/mag[3 j ..] ((M, 3), C-contiguous), one dt for all; status (M) receives the bits */
FA_API void fa_fm_lanes(double *W, int64_t M, const double *prm, const double *bprm, const double *gyro,
                        const double *acc, const double *mag, double dt, int64_t *status);
/* (end of BatchFM lanes (lanes.c)) */

/* ================================================================== the methods (fieldahrs_methods.h) */
/* the entries of every method of the list with the four vectors (FA_FLAT, FA_PLAIN; those above
 * declared again, the same), and an FA_PLAIN method's gyro-bias estimate (methods.c's outputs
 * gyro_bias_*, when its line says so) */
#include "fieldahrs_methods.h"
#define FA__ENTRY_PROTOTYPES(m)                                                                                    \
    FA_API int fa_##m##_step(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,  \
                             double gz, double ax, double ay, double az, double mx, double my, double mz, double dt); \
    FA_API void fa_##m##_outputs(const double *xs, const double *bs, const double *prm, double *out);              \
    FA_API int fa_##m##_step_out(double *xs, double *bs, const double *prm, const double *bprm, const double *u,   \
                                 double dt, double *out);                                                          \
    FA_API void fa_##m##_run(double *xs, double *bs, const double *prm, const double *bprm, int64_t n,             \
                             const double *gyro, const double *acc, const double *mag, const double *dts,          \
                             double *euler, double *quat, int64_t *status, double *bias, double *std);
#define FA__PROTOTYPES(id, NAME, m, XS, PRM, kind, gyro_bias, doc) FA__PROTOTYPES_##kind(m)
#define FA__PROTOTYPES_FA_FLAT(m) FA__ENTRY_PROTOTYPES(m)
#define FA__PROTOTYPES_FA_PLAIN(m)                                                                                 \
    FA__ENTRY_PROTOTYPES(m) FA_API void fa_##m##_gyro_bias(const double *xs, const double *prm, double b[3]);
#define FA__PROTOTYPES_FA_OWN(m)
FA_METHODS(FA__PROTOTYPES)
#undef FA__PROTOTYPES

/* the kernel's version (returned) and layout, for a loader to check: sizes[0..4] = FM_STATE_SIZE,
 * FM_PARAM_SIZE, BIAS_STATE_SIZE, BIAS_PARAM_SIZE, FM_OUTPUT_SIZE */
FA_API int fa_kernel_abi(int sizes[5]);

#ifdef __cplusplus
}
#endif
#endif
