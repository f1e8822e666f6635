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

#define FA_KERNEL_VERSION 19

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

/* ------------------------------------------------------- FM state vector (fm.py, 57 doubles)
 * [0..2]   x = (roll, pitch, yaw), rad
 * [3..8]   P, upper triangle (P00, P01, P02, P11, P12, P22)
 * [9]      initialised (1.0 / 0.0)
 * [10]     has-last flag (K bookkeeping)
 * [11..16] P- of the last correction (upper triangle)
 * [17]     number n of rows of the last correction
 * [18..47] the rows (6 x 5: nu, H0, H1, H2, r)
 * [48] [49] time (s) the accelerometer's / magnetometer's gate has been rejecting (FA_LOST:
 *          after an ignored sample, past any timeout)
 * [50..55] the low-passed innovations, the accelerometer's (3) and the field's (3), for the std
 *          (gating.innovation_variance; FM's, zero in EKF's and SR's)
 * [56]     time (s) left of the probation after a gate's re-anchor (FM: DEGRADED meanwhile)  */
#define FM_STATE_SIZE 57
#define FA_FM_PP 3
#define FA_FM_INIT 9
#define FA_FM_HAS_LAST 10
#define FA_FM_PM 11
#define FA_FM_NROWS 17
#define FA_FM_ROWS 18
#define FA_FM_TACC 48
#define FA_FM_TMAG 49
#define FA_FM_INNOV 50
#define FA_FM_TPROB 56
/* front.LOST: a gate clock past any timeout */
#define FA_LOST 1e300

/* -------------------------------------------------- FM parameter vector (fm.py, 30 doubles)
 * [0..2] Q (rad²/s)  [3] q_no_gyro  [4..6] P0  [7] r_acc  [8] r_mag  [9] horizontal (1/0)
 * [10..12] unit reference field  [13..15] unit horizontal reference  [16] declination
 * [17] gravity  [18] acc_tol  [19] dt_max  [20..22] gyro/acc/mag range (inf: none)
 * [23] bias compensation (1/0)  [24] degenerate |m|² threshold  [25] keep K rows (1/0)
 * [26] chi-square gate bound (inf: no gate)  [27] gate_timeout (s)  [28] |m_g|²
 * [29] gate_sync² (s²)                                                                        */
#define FM_PARAM_SIZE 30
#define FA_FM_Q 0
#define FA_FM_QN 3
#define FA_FM_P0 4
#define FA_FM_RA 7
#define FA_FM_RM 8
#define FA_FM_HOR 9
#define FA_FM_MGU 10
#define FA_FM_MGH 13
#define FA_FM_DECL 16
#define FA_FM_GRAV 17
#define FA_FM_ATOL 18
#define FA_FM_DTMAX 19
#define FA_FM_RANGES 20
#define FA_FM_COMP 23
#define FA_FM_DEGEN 24
#define FA_FM_KEEP 25
#define FA_FM_GCHI 26
#define FA_FM_GTO 27
#define FA_FM_MG2 28
#define FA_FM_GSY 29

/* fm_outputs: roll, pitch, yaw, quaternion (w, x, y, z), bias (3), std of roll/pitch/yaw */
#define FM_OUTPUT_SIZE 13

/* --------------------------------------------- bias-filter state vector (magbias.py, 41 + 27)
 * [0..5] s = (m, b) in internal coordinates (m = m~ - b)
 * [6..14] A = P_mm, [15..23] C = P_mb, [24..32] B = P_bb, each 3x3 row major
 * [33] initialised, [34] gain ready, [35] has covariance
 * [36] time (s) the gate has been rejecting, [37..39] previous raw sample, [40] it is the
 * sample just before (1/0)                                                                  */
#define FA_BIAS_OWN 41              /* the bias filter's own part; stale.py's state follows, then guard.py's */
#define BIAS_STATE_SIZE (FA_BIAS_OWN + FA_STALE_STATE_SIZE + FA_GUARD_STATE_SIZE + FA_PLAUSIBLE_STATE_SIZE)
/* stale.py's state, from FA_BIAS_OWN: the last gyro, acc, mag samples (3 each), the time each has
 * repeated (s), the turn the gyro saw while acc and mag repeated (rad), the field predicted with
 * the repeating gyro (3), the three stale flags */
#define FA_STALE_STATE_SIZE 27
#define FA_ST_LG (FA_BIAS_OWN + 0)
#define FA_ST_LA (FA_BIAS_OWN + 3)
#define FA_ST_LM (FA_BIAS_OWN + 6)
#define FA_ST_TG (FA_BIAS_OWN + 9)
#define FA_ST_TA (FA_BIAS_OWN + 10)
#define FA_ST_TM (FA_BIAS_OWN + 11)
#define FA_ST_RA (FA_BIAS_OWN + 12)
#define FA_ST_RM (FA_BIAS_OWN + 13)
#define FA_ST_U (FA_BIAS_OWN + 14)
#define FA_ST_FG (FA_BIAS_OWN + 17)
#define FA_ST_FA (FA_BIAS_OWN + 18)
#define FA_ST_FM (FA_BIAS_OWN + 19)
#define FA_ST_RU (FA_BIAS_OWN + 20) /* the prediction's turn since its anchor (rad) */
#define FA_ST_BG (FA_BIAS_OWN + 21) /* the hard-iron estimate as the gyro's repetition began (3) */
#define FA_ST_BM (FA_BIAS_OWN + 24) /* ... as the magnetometer's began (3) */
/* guard.py's state, after stale.py's: suspicious (1/0), its time (s), the steady offset's
 * reference (3), how long the offset stayed near it (s), the body's turn over it (rad), whether a
 * hard iron was learned, the estimate (3) and B (9) before it, the probation left (s), the
 * slots after it as commented below; last the kept pair to return to (guard_keep): the field
 * state, turned with the gyro since, and the bias estimate (3 each, uT), its time left, tr B; then
 * the last consistent bias (guard_consistent) */
#define FA_GUARD_BASE (FA_BIAS_OWN + FA_STALE_STATE_SIZE)
#define FA_GUARD_STATE_SIZE 57
#define FA_GU_SUS (FA_GUARD_BASE + 0)
#define FA_GU_STIME (FA_GUARD_BASE + 1)
#define FA_GU_DREF (FA_GUARD_BASE + 2)
#define FA_GU_TWIN (FA_GUARD_BASE + 5)
#define FA_GU_WTURN (FA_GUARD_BASE + 6)
#define FA_GU_HAS_PREV (FA_GUARD_BASE + 7)
#define FA_GU_BPREV (FA_GUARD_BASE + 8)
#define FA_GU_BBPREV (FA_GUARD_BASE + 11)
#define FA_GU_PROB (FA_GUARD_BASE + 20)   /* the probation left after a re-anchor (s) */
#define FA_GU_JUMP (FA_GUARD_BASE + 21)   /* the raw field jumped as the rejection began (1/0) */
#define FA_GU_NORM (FA_GUARD_BASE + 22)   /* the learned norm N of |m~ - b| (uT; 0: none yet) */
#define FA_GU_TDEV (FA_GUARD_BASE + 23)   /* how long |m~ - b| has departed from N (s) */
#define FA_GU_NCAND (FA_GUARD_BASE + 24)  /* the candidate for N (uT; 0: none) */
#define FA_GU_TCAND (FA_GUARD_BASE + 25)  /* how long the norm has stayed near it (s) */
#define FA_GU_MOLD (FA_GUARD_BASE + 26)   /* the kept field, turned with the gyro since (3, uT) */
#define FA_GU_BOLD (FA_GUARD_BASE + 29)   /* the kept bias estimate (3, uT) */
#define FA_GU_KEEP (FA_GUARD_BASE + 32)   /* how long the kept pair is still one to return to (s) */
#define FA_GU_VBOLD (FA_GUARD_BASE + 33)  /* tr B when it was kept (uT^2) */
#define FA_GU_TRET (FA_GUARD_BASE + 34)   /* how long the consistent bias has given N in a departure (s) */
#define FA_GU_BCON (FA_GUARD_BASE + 35)   /* the last consistent bias estimate (3, uT) */
#define FA_GU_VBCON (FA_GUARD_BASE + 38)  /* tr B then (uT^2) */
#define FA_GU_UREF (FA_GUARD_BASE + 39)   /* m~ less it when the Earth-field test began, turned since (3, uT) */
#define FA_GU_ETURN (FA_GUARD_BASE + 42)  /* the estimate less it then, turned since (3, uT) */
#define FA_GU_EREF (FA_GUARD_BASE + 45)   /* ... as it was then (3, uT) */
#define FA_GU_CROT (FA_GUARD_BASE + 48)   /* the body's rotation since (Phi11's product, its columns: 9) */
/* plausible.py's state, after guard.py's: time (s) and samples counted, sums of |m~| and of the
 * dip's sine, the accelerometer's direction predicted in rad/s and in deg/s (3 each), its first
 * direction (3), done (1/0), the cause found */
#define FA_PLAUSIBLE_BASE (FA_GUARD_BASE + FA_GUARD_STATE_SIZE)
#define FA_PLAUSIBLE_STATE_SIZE 15
#define FA_PL_T (FA_PLAUSIBLE_BASE + 0)
#define FA_PL_N (FA_PLAUSIBLE_BASE + 1)
#define FA_PL_M (FA_PLAUSIBLE_BASE + 2)
#define FA_PL_D (FA_PLAUSIBLE_BASE + 3)
#define FA_PL_UA (FA_PLAUSIBLE_BASE + 4)
#define FA_PL_UD (FA_PLAUSIBLE_BASE + 7)
#define FA_PL_A0 (FA_PLAUSIBLE_BASE + 10)
#define FA_PL_DONE (FA_PLAUSIBLE_BASE + 13)
#define FA_PL_CAUSE (FA_PLAUSIBLE_BASE + 14)
#define FA_B_S 0
#define FA_B_A 6
#define FA_B_C 15
#define FA_B_B 24
#define FA_B_INIT 33
#define FA_B_K_READY 34
#define FA_B_HAS_P 35
#define FA_B_GTIME 36
#define FA_B_MP 37
#define FA_B_HAS_MP 40

/* ------------------------------------------ bias-filter parameter vector (magbias.py, 10 + 3)
 * [0] q_field  [1] q_bias  [2] r  [3] bias_std0²  [4..6] bias0  [7] gate bound (inf: none)
 * [8] gate_timeout (s)  [9] gate_sync² (s²)                                                 */
#define BIAS_PARAM_SIZE 15
/* stale.py's parameters, from 10: stale_time (s, 0: off), stale_angle (rad), cos²(2 stale_angle) */
#define FA_ST_PT 10
#define FA_ST_PA 11
#define FA_ST_PC2 12
/* guard.py's parameter, from 13: the reference norm |m_g| (uT; 0: guard off) */
#define FA_GU_PMGN 13
/* plausible.py's parameter, from 14: the sine of the reference field's dip */
#define FA_PL_PSD 14
#define FA_B_QF 0
#define FA_B_QB 1
#define FA_B_R 2
#define FA_B_VB0 3
#define FA_B_B0 4
#define FA_B_GATE 7
#define FA_B_GTO 8
#define FA_B_GSYNC 9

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
/* correction_rows: returns st (ACC_GATED, MAG_GATED, MAG_DEGENERATE); outputs the variances used
 * and the rows */
FA_FUNC int fa_correction_rows(double sf, double cf, double s_t, double ct, double sp, double cp, int a_ok, double aux,
                       double auy, double auz, int m_ok, double mx, double my, double mz, double ra, double rm,
                       int hor, const double mgu[3], const double mgh[3], const double P[6], double gate,
                       double vbm, double vsync, double *ra_out, double *rm_out, double rows[6][5]);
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
 * at FA_FM_INIT (9); every parameter vector starts with FM's 30 (the common header: the front-end
 * reads FA_FM_GRAV, _ATOL, _DTMAX, _RANGES, _COMP, _DEGEN, _DECL; the parts what they need), then
 * the method's own entries.
 *
 * EKF and SR state: FM's layout (FM_STATE_SIZE); the last correction keeps at most 3 rows;
 * [48] the tilt gate's clock, [49] the yaw gate's.
 * EKF and SR parameters (EKF_PARAM_SIZE): [0..29] the header (FA_FM_RA, _RM, _HOR, _MGH unused;
 * FA_FM_GCHI the bound of 3 rows), [30..32] r_roll, r_pitch, r_yaw (rad²), [33] [34] the
 * chi-square bounds of 1 and 2 rows (inf: no gate).                                             */
#define EKF_PARAM_SIZE 35
#define FA_EKF_R 30
#define FA_EKF_GB1 33
#define FA_EKF_GB2 34
/* CF state (CF_STATE_SIZE): [0..2] x, [3..8] P (held at its prior: CF has no covariance; finish
 * needs one), [9] initialised, [10] alpha of the pending blend.
 * CF parameters (CF_PARAM_SIZE): [0..29] the header, [30] tau (s).                              */
#define CF_STATE_SIZE 11
#define CF_PARAM_SIZE 31
#define FA_CF_ALPHA 10
#define FA_CF_TAU 30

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
typedef int (*fa_step_fn)(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                          double gz, double ax, double ay, double az, double mx, double my, double mz, double dt);
typedef void (*fa_outputs_fn)(const double *xs, const double *bs, const double *prm, double *out);

/* front.sample: fa_sample_predict (the rate checks, the bias filter's prediction, gap/predict/hold)
 * then fa_sample_update (the field checks, the bias filter's update, compensation, initialisation or
 * correction), in filters.c (the sequence of every method, FMQ's too; described once, in
 * front.sample's docstring) */
FA_FUNC int fa_sample(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy, double gz,
                      double ax, double ay, double az, double mx, double my, double mz, double dt, fa_lost_fn lost,
                      fa_init_fn init, fa_gap_fn gap, fa_predict_fn predict, fa_hold_fn hold, fa_correct_fn correct,
                      const fa_front *fe, void *ctx);
FA_OUTLINE_FUNC int fa_sample_shared(double *xs, double *bs, const double *prm, const double *bprm, double gx, double gy,
                                     double gz, double ax, double ay, double az, double mx, double my, double mz,
                                     double dt, fa_lost_fn lost, fa_init_fn init, fa_gap_fn gap, fa_predict_fn predict,
                                     fa_hold_fn hold, fa_correct_fn correct, const fa_front *fe, void *ctx);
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
/* NECF state (NECF_STATE_SIZE): [0..2] Euler angles of q, [3..6] q (w, x, y, z), [7] step of the
 * pending feedback (s), [8] snap (1: re-initialise at the next usable fields, after a gap),
 * [9] initialised, [10..12] gyro bias estimate (rad/s).
 * NECF parameters (NECF_PARAM_SIZE): [0..29] the header (FA_FM_MGH: the unit horizontal
 * reference v0_m; Q, P0 unused), [30] kp, [31] ki, [32] k_acc, [33] k_mag.
 * (quat_to_euler calls fa_asin and fa_atan2, quat_from_rotvec fa_sincos, as the Python trig's.)  */
#define NECF_STATE_SIZE 13
#define NECF_PARAM_SIZE 34
#define FA_NECF_Q 3
#define FA_NECF_DT 7
#define FA_NECF_SNAP 8
#define FA_NECF_B 10
#define FA_NECF_KP 30
#define FA_NECF_KI 31
#define FA_NECF_KACC 32
#define FA_NECF_KMAG 33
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

/* ---------------------------------------------- FMQ state vector (fmq.py, FMQ_STATE_SIZE = 388)
 * [0..3]   q = (w, x, y, z), body -> NED        [4..6]  Euler angles of q (roll, pitch, yaw)
 * [7..9]   gyro bias b (rad/s)
 * [10..45] P, 6x6 row major (error state dtheta, db); without gyro bias only the 3x3 block is used
 * [46] last valid |a| (m/s²)   [47] dt of the last prediction (s; 0.01 before the first)
 * [48] has low-pass  [49..51] low-passed specific force (body frame, m/s²)
 * [52] accelerometer hold time left (s)   [53..55] hard iron applied at the last sample (µT)
 * [56] has raw gyro of this step's prediction  [57..59] that raw gyro (rad/s; rest detection)
 * [60] at rest (1/0)   [61] has raw field  [62..64] last raw field taken (µT; hard-iron step test)
 * [65] hard-iron steps counted   [66] initialised (1/0)
 * [67] delay-line head, [68] its length, [69..374] the ring of FA_FMQ_HCAP bias-corrected rates
 *      (3 each, oldest at the head): mag_delay's lag round(mag_delay/dt) is clamped to
 *      FA_FMQ_MAX_LAG samples (FMQ refuses mag_delay > MAG_DELAY_MAX = 1 s)
 * [375..377] the accelerometer low-pass's second stage (body frame, m/s²; acc_lowpass_order 2)
 * [378] how long (s) the field has disagreed with q by over 30 deg (the re-anchor's clock)
 * [379..384] low-passed innovations (fmq_innovations): the accelerometer's (3), the field's (3)
 * [385] how long (s) the field's heading disagreement has exceeded bias_lock (fmq_bias_clock)
 * [386] e², the innovations' size decaying at tau_mag's pace (fmq_error_memory): the std's term
 * [387] how long (s) the accelerometer has disagreed with q by over 60 deg (the tilt re-anchor's clock) */
#define FA_FMQ_MAX_LAG 100
#define FA_FMQ_HCAP (FA_FMQ_MAX_LAG + 2)
#define FMQ_STATE_SIZE (69 + 3 * FA_FMQ_HCAP + 13)
#define FA_Q_Q 0
#define FA_Q_E 4
#define FA_Q_BG 7
#define FA_Q_P 10
#define FA_Q_ANORM 46
#define FA_Q_DT 47
#define FA_Q_HAS_FN 48
#define FA_Q_FN 49
#define FA_Q_HOLD 52
#define FA_Q_APPLIED 53
#define FA_Q_HAS_GRAW 56
#define FA_Q_GRAW 57
#define FA_Q_AT_REST 60
#define FA_Q_HAS_MRAW 61
#define FA_Q_MRAW 62
#define FA_Q_HI_STEPS 65
#define FA_Q_INIT 66
#define FA_Q_HHEAD 67
#define FA_Q_HLEN 68
#define FA_Q_HIST 69
#define FA_Q_FN2 (69 + 3 * FA_FMQ_HCAP)
#define FA_Q_TMAG (FA_Q_FN2 + 3)
#define FA_Q_INNOV (FA_Q_TMAG + 1)
#define FA_Q_BCLK (FA_Q_INNOV + 6)
#define FA_Q_EMEM (FA_Q_BCLK + 1)
#define FA_Q_TACC (FA_Q_EMEM + 1)
/* fmq.TILT_REANCHOR_CHORD2: 2 - 2 cos 60 deg, the tilt re-anchor's squared chord */
#define FA_FMQ_TILT_REANCHOR_CHORD2 1.0
/* fmq.BIAS_OPEN_TAUS: the bias clock's limit in tau_mag */
#define FA_FMQ_BIAS_OPEN_TAUS 3.0

/* ------------------------------------------------ FMQ parameter vector (fmq.py, 53 doubles)
 * [0] gravity [1] acc_tol [2] dt_max [3..5] gyro/acc/mag range [6] bias compensation (1/0)
 * [7] degenerate |m|² [8] number of error states (6 or 3) [9] gyro_noise² [10] gyro_bias_noise²
 * [11] tau_acc² [12] tau_mag² [13] acc_gate [14] acc_soft [15] mag_norm_gate [16] mag_dip_gate
 * [17] mag_norm_soft [18] mag_dip_soft [19..21] P0 [22] bias_std0² [23] bias_confidence²
 * [24] acc_lowpass [25] bias_lock [26] bias_floor |m_g| [27] acc_hold acc_lowpass
 * [28] bias_directions [29] horizontal_until_confident [30] has ellipsoid fit [31] has rest
 * detector [32] mag_delay (s) [33] hard_iron_step [34] rest_hold [35] rest_bias_std²
 * [36] rest_gyro_noise² [37] horizontal_mag [38..40] unit reference [41..43] unit horizontal
 * reference (zeros if unused) [44] reference dip asin(m_g,z/|m_g|) [45] hypot(m_g,N, m_g,E)
 * [46] |m_g| [47] declination [48] acc_lowpass/acc_lowpass_order (one stage's time constant)
 * [49] acc_lowpass_order is 2 (1/0) [50] the re-anchor's squared chord (inf: gate off)
 * [51] gate_timeout (s) [52] BIAS_OPEN_TAUS tau_mag (s; fmq_bias_clock)                    */
#define FMQ_PARAM_SIZE 53
#define FA_QP_GRAV 0
#define FA_QP_ATOL 1
#define FA_QP_DTMAX 2
#define FA_QP_RANGES 3
#define FA_QP_COMP 6
#define FA_QP_DEGEN 7
#define FA_QP_NS 8
#define FA_QP_GN2 9
#define FA_QP_GBN2 10
#define FA_QP_TA2 11
#define FA_QP_TM2 12
#define FA_QP_AGATE 13
#define FA_QP_ASOFT 14
#define FA_QP_MNGATE 15
#define FA_QP_MDGATE 16
#define FA_QP_MNSOFT 17
#define FA_QP_MDSOFT 18
#define FA_QP_P0 19
#define FA_QP_VB0 22
#define FA_QP_CONF2 23
#define FA_QP_ALP 24
#define FA_QP_BLOCK 25
#define FA_QP_FLOOR 26
#define FA_QP_HOLDT 27
#define FA_QP_BDIR 28
#define FA_QP_HUC 29
#define FA_QP_HAS_ELL 30
#define FA_QP_HAS_REST 31
#define FA_QP_MDELAY 32
#define FA_QP_HISTEP 33
#define FA_QP_RHOLD 34
#define FA_QP_RBS2 35
#define FA_QP_RGN2 36
#define FA_QP_HOR 37
#define FA_QP_MGU 38
#define FA_QP_MGH 41
#define FA_QP_DIPREF 44
#define FA_QP_MGHN 45
#define FA_QP_MGN 46
#define FA_QP_DECL 47
#define FA_QP_ALST 48
#define FA_QP_AL2 49
#define FA_QP_RANC2 50
#define FA_QP_RGTO 51
#define FA_QP_BOPEN 52
#define FA_FMQ_REANCHOR_CHORD2 0.2679491924311228 /* fmq.REANCHOR_CHORD2: 2 - 2 cos 30 deg */
/* fmq_outputs: roll, pitch, yaw, quaternion (w, x, y, z), the §3.2 bias estimate (zeros without
 * compensation), std of the three attitude error angles from P */
#define FMQ_OUTPUT_SIZE 13

/* ----------------------------------- ellipsoid-fit state vector (magcal.py, 187 doubles)
 * [0..8] quadric coefficients x  [9..89] their RLS covariance P (9x9 row major)
 * [90] has scale [91] scale (µT: the first sample's norm) [92] time (s) of samples taken
 * [93] centre accepted [94..96] the fit's centre (µT) [97..177] S = sum h h^T (9x9 row major)
 * [178] n [179] excited (1/0, latched) [180] samples rejected by the residual gate
 * [181] the fit has a centre [182..184] its centre at the last drift check (µT)
 * [185] that check's time (s; 0 before the first) [186] settled (1/0, latched)              */
#define ELLIPSOID_STATE_SIZE 187
#define FA_E_X 0
#define FA_E_P 9
#define FA_E_HAS_SCALE 90
#define FA_E_SCALE 91
#define FA_E_TIME 92
#define FA_E_HAS_C 93
#define FA_E_C 94
#define FA_E_S 97
#define FA_E_N 178
#define FA_E_EXC 179
#define FA_E_REJ 180
#define FA_E_FIT 181
#define FA_E_CK 182
#define FA_E_TCK 185
#define FA_E_SETTLED 186
/* ellipsoid-fit parameters: [0] prior² [1] min_rate [2] warm_time [3] max_ratio²
 * [4] min_excitation [5] residual_gate [6] max_drift² */
#define ELLIPSOID_PARAM_SIZE 7
#define FA_E_PRIOR2 0
#define FA_E_MINRATE 1
#define FA_E_WARM 2
#define FA_E_RATIO2 3
#define FA_E_MINEXC 4
#define FA_E_RESGATE 5
#define FA_E_DRIFT2 6

/* ---------------- rest-detector state vector (rest.py, 9): [0] has low-pass [1..3] gyro low-pass
 * [4..6] specific-force low-pass [7] time (s) the thresholds held [8] rest (1/0);
 * parameters (5): [0] tau [1] gyro_th² [2] acc_th² [3] min_time [4] bias_clip                */
#define REST_STATE_SIZE 9
#define FA_R_HAS 0
#define FA_R_G 1
#define FA_R_A 4
#define FA_R_TIME 7
#define FA_R_REST 8
#define REST_PARAM_SIZE 5
#define FA_R_TAU 0
#define FA_R_GTH2 1
#define FA_R_ATH2 2
#define FA_R_MINT 3
#define FA_R_CLIP 4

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

/* the kernel's version (returned) and layout, for a loader to check: sizes[0..4] = FM_STATE_SIZE,
 * FM_PARAM_SIZE, BIAS_STATE_SIZE, BIAS_PARAM_SIZE, FM_OUTPUT_SIZE */
FA_API int fa_kernel_abi(int sizes[5]);

#ifdef __cplusplus
}
#endif
#endif
