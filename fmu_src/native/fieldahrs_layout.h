/*
 * fieldahrs_layout.h - the one list of the kernels' flat vectors: every state, parameter and output
 * vector's slots, in order.  fieldahrs_kernel.h generates from it the offsets FA_<prefix>_<NAME>
 * (an enum), each block's FA_<block>_BASE, _SIZE and _END, a struct per block overlaying the
 * vector (a compile-time check that it has no padding) and the vectors' sizes; fieldahrs/layout.py
 * reads the same lines for the Python reference.  No offset is written anywhere else.
 *
 * A block is a list FA_LAYOUT_<block>(VEC, ONE) of slots, VEC(prefix, NAME, n, field, "what") for
 * n numbers, ONE(prefix, NAME, field, "what") for one; the field is the struct member (NAME in
 * lower case).  FA_LAYOUT_BLOCKS lists the blocks BLOCK(block, after, type): a block's slots follow
 * those of `after` in the same vector (NONE: it starts the vector at 0), so that a part another
 * module keeps at the end of a vector (stale.py's, guard.py's and plausible.py's in the bias
 * filter's; EKF's, CF's and NECF's parameters after the common header) is a block of its own.
 * FA_LAYOUT_VECTORS lists the vectors VECTOR(size name, last block): the size is where that block
 * ends.  A size n may use the constants defined here.  Keep each line's form: fieldahrs/layout.py
 * parses it (one slot per line, descriptions without double quotes).
 */
#ifndef FIELDAHRS_LAYOUT_H
#define FIELDAHRS_LAYOUT_H

/* fmq.MAX_LAG: the most samples of magnetometer delay; the delay line's ring holds two more */
#define FA_FMQ_MAX_LAG 100
#define FA_FMQ_HCAP (FA_FMQ_MAX_LAG + 2)

/* ------------------------------------------------------------------ FM, EKF, SR (fm.py, front.py) */
#define FA_LAYOUT_FM_STATE(VEC, ONE)                                                               \
    VEC(FM, X, 3, x, "x = (roll, pitch, yaw), rad")                                                \
    VEC(FM, PP, 6, pp, "P, upper triangle (P00, P01, P02, P11, P12, P22)")                         \
    ONE(FM, INIT, init, "initialised (1/0; every method keeps it here but FMQ)")                   \
    ONE(FM, HAS_LAST, has_last, "the last correction is kept (K bookkeeping)")                     \
    VEC(FM, PM, 6, pm, "P- of the last correction, upper triangle")                                \
    ONE(FM, NROWS, nrows, "number n of rows of the last correction")                               \
    VEC(FM, ROWS, 30, rows, "the rows, 6 x 5 (nu, H0, H1, H2, r); EKF, SR at most 3")              \
    ONE(FM, TACC, tacc, "time (s) the accelerometer's (EKF, SR: the tilt's) gate has rejected (FA_LOST: ignored)") \
    ONE(FM, TMAG, tmag, "time (s) the magnetometer's (EKF, SR: the yaw's) gate has rejected (FA_LOST: ignored)") \
    VEC(FM, INNOV, 6, innov, "low-passed innovations for the std, the accelerometer's (3), the field's (3)") \
    ONE(FM, TPROB, tprob, "time (s) left of the probation after a gate's re-anchor (FM: DEGRADED)")

/* the common header of every parameter vector but FMQ's */
#define FA_LAYOUT_FM_PARAM(VEC, ONE)                                                               \
    VEC(FM, Q, 3, q, "Q (rad^2/s)")                                                                \
    ONE(FM, QN, qn, "q_no_gyro")                                                                   \
    VEC(FM, P0, 3, p0, "P0")                                                                       \
    ONE(FM, RA, ra, "r_acc")                                                                       \
    ONE(FM, RM, rm, "r_mag")                                                                       \
    ONE(FM, HOR, hor, "horizontal (1/0)")                                                          \
    VEC(FM, MGU, 3, mgu, "unit reference field")                                                   \
    VEC(FM, MGH, 3, mgh, "unit horizontal reference")                                              \
    ONE(FM, DECL, decl, "declination (rad)")                                                       \
    ONE(FM, GRAV, grav, "gravity (m/s^2)")                                                         \
    ONE(FM, ATOL, atol, "acc_tol")                                                                 \
    ONE(FM, DTMAX, dtmax, "dt_max (s)")                                                            \
    VEC(FM, RANGES, 3, ranges, "gyro, acc, mag range (inf: none)")                                 \
    ONE(FM, COMP, comp, "bias compensation (1/0)")                                                 \
    ONE(FM, DEGEN, degen, "degenerate |m|^2 threshold")                                            \
    ONE(FM, KEEP, keep, "keep K rows (1/0)")                                                       \
    ONE(FM, GCHI, gchi, "chi-square gate bound of 3 rows (inf: no gate)")                          \
    ONE(FM, GTO, gto, "gate_timeout (s)")                                                          \
    ONE(FM, MG2, mg2, "|m_g|^2")                                                                   \
    ONE(FM, GSY, gsy, "gate_sync^2 (s^2)")

/* EKF and SR: the header, then their own */
#define FA_LAYOUT_EKF_PARAM(VEC, ONE)                                                              \
    VEC(EKF, R, 3, r, "r_roll, r_pitch, r_yaw (rad^2)")                                            \
    ONE(EKF, GB1, gb1, "chi-square bound of 1 row (inf: no gate)")                                 \
    ONE(EKF, GB2, gb2, "chi-square bound of 2 rows (inf: no gate)")

/* outputs of every method: roll, pitch, yaw, quaternion, bias, std */
#define FA_LAYOUT_OUTPUTS(VEC, ONE)                                                                \
    VEC(OUT, EULER, 3, euler, "roll, pitch, yaw (rad)")                                            \
    VEC(OUT, QUAT, 4, quat, "quaternion (w, x, y, z)")                                             \
    VEC(OUT, BIAS, 3, bias, "magnetometer bias estimate (uT; zeros without compensation)")         \
    VEC(OUT, STD, 3, std, "std of roll, pitch, yaw (rad; CF: 0)")

/* ------------------------------------------------------------------ CF (cf.py) */
#define FA_LAYOUT_CF_STATE(VEC, ONE)                                                               \
    VEC(CF, X, 3, x, "x = (roll, pitch, yaw), rad")                                                \
    VEC(CF, PP, 6, pp, "P held at its prior (CF has no covariance; finish needs one)")             \
    ONE(CF, INIT, init, "initialised (1/0)")                                                       \
    ONE(CF, ALPHA, alpha, "alpha of the pending blend")

#define FA_LAYOUT_CF_PARAM(VEC, ONE)                                                               \
    ONE(CF, TAU, tau, "tau (s)")

/* ------------------------------------------------------------------ NECF (necf.py) */
#define FA_LAYOUT_NECF_STATE(VEC, ONE)                                                             \
    VEC(NECF, E, 3, e, "Euler angles of q (rad)")                                                  \
    VEC(NECF, Q, 4, q, "q (w, x, y, z)")                                                           \
    ONE(NECF, DT, dt, "step of the pending feedback (s)")                                          \
    ONE(NECF, SNAP, snap, "1: re-initialise at the next usable fields (after a gap)")              \
    ONE(NECF, INIT, init, "initialised (1/0)")                                                     \
    VEC(NECF, B, 3, b, "gyro bias estimate (rad/s)")

/* the header (FA_FM_MGH: the unit horizontal reference v0_m; Q, P0 unused), then the gains */
#define FA_LAYOUT_NECF_PARAM(VEC, ONE)                                                             \
    ONE(NECF, KP, kp, "kp")                                                                        \
    ONE(NECF, KI, ki, "ki")                                                                        \
    ONE(NECF, KACC, kacc, "k_acc")                                                                 \
    ONE(NECF, KMAG, kmag, "k_mag")

/* ------------------------------------------------------------------ the bias filter (magbias.py) */
/* its own part; stale.py's state follows, then guard.py's, then plausible.py's */
#define FA_LAYOUT_BIAS_OWN(VEC, ONE)                                                               \
    VEC(B, S, 6, s, "s = (m, b) in internal coordinates (m = m~ - b)")                             \
    VEC(B, A, 9, a, "A = P_mm, 3x3 row major")                                                     \
    VEC(B, C, 9, c, "C = P_mb, 3x3 row major")                                                     \
    VEC(B, B, 9, b, "B = P_bb, 3x3 row major")                                                     \
    ONE(B, INIT, init, "initialised (1/0)")                                                        \
    ONE(B, K_READY, k_ready, "gain ready (1/0)")                                                   \
    ONE(B, HAS_P, has_p, "has covariance (1/0)")                                                   \
    ONE(B, GTIME, gtime, "time (s) the gate has been rejecting")                                   \
    VEC(B, MP, 3, mp, "previous raw sample (uT)")                                                  \
    ONE(B, HAS_MP, has_mp, "it is the sample just before (1/0)")

#define FA_LAYOUT_STALE_STATE(VEC, ONE)                                                            \
    VEC(ST, LG, 3, lg, "the last gyro sample")                                                     \
    VEC(ST, LA, 3, la, "the last accelerometer sample")                                            \
    VEC(ST, LM, 3, lm, "the last magnetometer sample")                                             \
    ONE(ST, TG, tg, "time (s) the gyro has repeated")                                              \
    ONE(ST, TA, ta, "time (s) the accelerometer has repeated")                                     \
    ONE(ST, TM, tm, "time (s) the magnetometer has repeated")                                      \
    ONE(ST, RA, ra, "the turn (rad) the gyro saw while the accelerometer repeated")                \
    ONE(ST, RM, rm, "the turn (rad) the gyro saw while the magnetometer repeated")                 \
    VEC(ST, U, 3, u, "the field predicted with the repeating gyro")                                \
    ONE(ST, FG, fg, "the gyro's stale flag (1: stale; 0.5: its field went astray)")                \
    ONE(ST, FA, fa, "the accelerometer's stale flag")                                              \
    ONE(ST, FM, fm, "the magnetometer's stale flag")                                               \
    ONE(ST, RU, ru, "the prediction's turn since its anchor (rad)")                                \
    VEC(ST, BG, 3, bg, "the hard-iron estimate as the gyro's repetition began")                    \
    VEC(ST, BM, 3, bm, "the hard-iron estimate as the magnetometer's began")

#define FA_LAYOUT_GUARD_STATE(VEC, ONE)                                                            \
    ONE(GU, SUS, sus, "suspicious (1/0)")                                                          \
    ONE(GU, STIME, stime, "its time (s)")                                                          \
    VEC(GU, DREF, 3, dref, "the steady offset's reference")                                        \
    ONE(GU, TWIN, twin, "how long the offset stayed near it (s)")                                  \
    ONE(GU, WTURN, wturn, "the body's turn over it (rad)")                                         \
    ONE(GU, HAS_PREV, has_prev, "a hard iron was learned (1/0)")                                   \
    VEC(GU, BPREV, 3, bprev, "the estimate before it")                                             \
    VEC(GU, BBPREV, 9, bbprev, "B before it")                                                      \
    ONE(GU, PROB, prob, "the probation left after a re-anchor (s)")                                \
    ONE(GU, JUMP, jump, "the raw field jumped as the rejection began (1/0)")                       \
    ONE(GU, NORM, norm, "the learned norm N of |m~ - b| (uT; 0: none yet)")                        \
    ONE(GU, TDEV, tdev, "how long |m~ - b| has departed from N (s)")                               \
    ONE(GU, NCAND, ncand, "the candidate for N (uT; 0: none)")                                     \
    ONE(GU, TCAND, tcand, "how long the norm has stayed near it (s)")                              \
    VEC(GU, MOLD, 3, mold, "the kept field, turned with the gyro since (uT)")                      \
    VEC(GU, BOLD, 3, bold, "the kept bias estimate (uT)")                                          \
    ONE(GU, KEEP, keep, "how long the kept pair is still one to return to (s)")                    \
    ONE(GU, VBOLD, vbold, "tr B when it was kept (uT^2)")                                          \
    ONE(GU, TRET, tret, "how long the consistent bias has given N in a departure (s)")             \
    VEC(GU, BCON, 3, bcon, "the last consistent bias estimate (uT)")                               \
    ONE(GU, VBCON, vbcon, "tr B then (uT^2)")                                                      \
    VEC(GU, UREF, 3, uref, "m~ less it when the Earth-field test began, turned since (uT)")        \
    VEC(GU, ETURN, 3, eturn, "the estimate less it then, turned since (uT)")                       \
    VEC(GU, EREF, 3, eref, "the estimate less it as it was then (uT)")                             \
    VEC(GU, CROT, 9, crot, "the body's rotation since (Phi11's product, its columns)")

#define FA_LAYOUT_PLAUSIBLE_STATE(VEC, ONE)                                                        \
    ONE(PL, T, t, "time (s) counted")                                                              \
    ONE(PL, N, n, "samples counted")                                                               \
    ONE(PL, M, m, "sum of |m~|")                                                                   \
    ONE(PL, D, d, "sum of the dip's sine")                                                         \
    VEC(PL, UA, 3, ua, "the accelerometer's direction predicted with the rate in rad/s")           \
    VEC(PL, UD, 3, ud, "the accelerometer's direction predicted with the rate in deg/s")           \
    VEC(PL, A0, 3, a0, "its first direction")                                                      \
    ONE(PL, DONE, done, "done (1/0)")                                                              \
    ONE(PL, CAUSE, cause, "the cause found")

#define FA_LAYOUT_BIAS_PARAM(VEC, ONE)                                                             \
    ONE(B, QF, qf, "q_field")                                                                      \
    ONE(B, QB, qb, "q_bias")                                                                       \
    ONE(B, R, r, "r")                                                                              \
    ONE(B, VB0, vb0, "bias_std0^2")                                                                \
    VEC(B, B0, 3, b0, "bias0")                                                                     \
    ONE(B, GATE, gate, "gate bound (inf: none)")                                                   \
    ONE(B, GTO, gto, "gate_timeout (s)")                                                           \
    ONE(B, GSYNC, gsync, "gate_sync^2 (s^2)")

#define FA_LAYOUT_STALE_PARAM(VEC, ONE)                                                            \
    ONE(ST, PT, pt, "stale_time (s, 0: off)")                                                      \
    ONE(ST, PA, pa, "stale_angle (rad)")                                                           \
    ONE(ST, PC2, pc2, "cos^2(2 stale_angle)")

#define FA_LAYOUT_GUARD_PARAM(VEC, ONE)                                                            \
    ONE(GU, PMGN, pmgn, "the reference norm |m_g| (uT; 0: guard off)")

#define FA_LAYOUT_PLAUSIBLE_PARAM(VEC, ONE)                                                        \
    ONE(PL, PSD, psd, "the sine of the reference field's dip")

/* ------------------------------------------------------------------ FMQ (fmq.py, magcal.py, rest.py) */
#define FA_LAYOUT_FMQ_STATE(VEC, ONE)                                                              \
    VEC(Q, Q, 4, q, "q = (w, x, y, z), body -> NED")                                               \
    VEC(Q, E, 3, e, "Euler angles of q (roll, pitch, yaw)")                                        \
    VEC(Q, BG, 3, bg, "gyro bias b (rad/s)")                                                       \
    VEC(Q, P, 36, p, "P, 6x6 row major (dtheta, db); without gyro bias only the 3x3 block is used") \
    ONE(Q, ANORM, anorm, "last valid |a| (m/s^2)")                                                 \
    ONE(Q, DT, dt, "dt of the last prediction (s; 0.01 before the first)")                         \
    ONE(Q, HAS_FN, has_fn, "has low-pass (1/0)")                                                   \
    VEC(Q, FN, 3, fn, "low-passed specific force (body frame, m/s^2)")                             \
    ONE(Q, HOLD, hold, "accelerometer hold time left (s)")                                         \
    VEC(Q, APPLIED, 3, applied, "hard iron applied at the last sample (uT)")                       \
    ONE(Q, HAS_GRAW, has_graw, "has raw gyro of this step's prediction (1/0)")                     \
    VEC(Q, GRAW, 3, graw, "that raw gyro (rad/s; rest detection)")                                 \
    ONE(Q, AT_REST, at_rest, "at rest (1/0)")                                                      \
    ONE(Q, HAS_MRAW, has_mraw, "has raw field (1/0)")                                              \
    VEC(Q, MRAW, 3, mraw, "last raw field taken (uT; hard-iron step test)")                        \
    ONE(Q, HI_STEPS, hi_steps, "hard-iron steps counted")                                          \
    ONE(Q, INIT, init, "initialised (1/0)")                                                        \
    ONE(Q, HHEAD, hhead, "delay-line head")                                                        \
    ONE(Q, HLEN, hlen, "delay-line length")                                                        \
    VEC(Q, HIST, 3 * FA_FMQ_HCAP, hist, "the ring of FA_FMQ_HCAP bias-corrected rates, oldest at the head") \
    VEC(Q, FN2, 3, fn2, "the accelerometer low-pass's second stage (body frame, m/s^2)")           \
    ONE(Q, TMAG, tmag, "how long (s) the field has disagreed with q by over 30 deg")               \
    VEC(Q, INNOV, 6, innov, "low-passed innovations, the accelerometer's (3), the field's (3)")    \
    ONE(Q, BCLK, bclk, "how long (s) the field's heading disagreement has exceeded bias_lock")     \
    ONE(Q, EMEM, emem, "e^2, the innovations' size decaying at tau_mag's pace")                    \
    ONE(Q, TACC, tacc, "how long (s) the accelerometer has disagreed with q by over 60 deg")

#define FA_LAYOUT_FMQ_PARAM(VEC, ONE)                                                              \
    ONE(QP, GRAV, grav, "gravity")                                                                 \
    ONE(QP, ATOL, atol, "acc_tol")                                                                 \
    ONE(QP, DTMAX, dtmax, "dt_max")                                                                \
    VEC(QP, RANGES, 3, ranges, "gyro, acc, mag range")                                             \
    ONE(QP, COMP, comp, "bias compensation (1/0)")                                                 \
    ONE(QP, DEGEN, degen, "degenerate |m|^2")                                                      \
    ONE(QP, NS, ns, "number of error states (6 or 3)")                                             \
    ONE(QP, GN2, gn2, "gyro_noise^2")                                                              \
    ONE(QP, GBN2, gbn2, "gyro_bias_noise^2")                                                       \
    ONE(QP, TA2, ta2, "tau_acc^2")                                                                 \
    ONE(QP, TM2, tm2, "tau_mag^2")                                                                 \
    ONE(QP, AGATE, agate, "acc_gate")                                                              \
    ONE(QP, ASOFT, asoft, "acc_soft")                                                              \
    ONE(QP, MNGATE, mngate, "mag_norm_gate")                                                       \
    ONE(QP, MDGATE, mdgate, "mag_dip_gate")                                                        \
    ONE(QP, MNSOFT, mnsoft, "mag_norm_soft")                                                       \
    ONE(QP, MDSOFT, mdsoft, "mag_dip_soft")                                                        \
    VEC(QP, P0, 3, p0, "P0")                                                                       \
    ONE(QP, VB0, vb0, "bias_std0^2")                                                               \
    ONE(QP, CONF2, conf2, "bias_confidence^2")                                                     \
    ONE(QP, ALP, alp, "acc_lowpass")                                                               \
    ONE(QP, BLOCK, block, "bias_lock")                                                             \
    ONE(QP, FLOOR, floor, "bias_floor |m_g|")                                                      \
    ONE(QP, HOLDT, holdt, "acc_hold acc_lowpass")                                                  \
    ONE(QP, BDIR, bdir, "bias_directions")                                                         \
    ONE(QP, HUC, huc, "horizontal_until_confident")                                                \
    ONE(QP, HAS_ELL, has_ell, "has ellipsoid fit (1/0)")                                           \
    ONE(QP, HAS_REST, has_rest, "has rest detector (1/0)")                                         \
    ONE(QP, MDELAY, mdelay, "mag_delay (s)")                                                       \
    ONE(QP, HISTEP, histep, "hard_iron_step")                                                      \
    ONE(QP, RHOLD, rhold, "rest_hold")                                                             \
    ONE(QP, RBS2, rbs2, "rest_bias_std^2")                                                         \
    ONE(QP, RGN2, rgn2, "rest_gyro_noise^2")                                                       \
    ONE(QP, HOR, hor, "horizontal_mag (1/0)")                                                      \
    VEC(QP, MGU, 3, mgu, "unit reference")                                                         \
    VEC(QP, MGH, 3, mgh, "unit horizontal reference (zeros if unused)")                            \
    ONE(QP, DIPREF, dipref, "reference dip asin(m_g,z/|m_g|)")                                     \
    ONE(QP, MGHN, mghn, "hypot(m_g,N, m_g,E)")                                                     \
    ONE(QP, MGN, mgn, "|m_g|")                                                                     \
    ONE(QP, DECL, decl, "declination")                                                             \
    ONE(QP, ALST, alst, "acc_lowpass/acc_lowpass_order (one stage's time constant)")               \
    ONE(QP, AL2, al2, "acc_lowpass_order is 2 (1/0)")                                              \
    ONE(QP, RANC2, ranc2, "the re-anchor's squared chord (inf: gate off)")                         \
    ONE(QP, RGTO, rgto, "gate_timeout (s)")                                                        \
    ONE(QP, BOPEN, bopen, "BIAS_OPEN_TAUS tau_mag (s; fmq_bias_clock)")

#define FA_LAYOUT_ELLIPSOID_STATE(VEC, ONE)                                                        \
    VEC(E, X, 9, x, "quadric coefficients x")                                                      \
    VEC(E, P, 81, p, "their RLS covariance P (9x9 row major)")                                     \
    ONE(E, HAS_SCALE, has_scale, "has scale (1/0)")                                                \
    ONE(E, SCALE, scale, "scale (uT: the first sample's norm)")                                    \
    ONE(E, TIME, time, "time (s) of samples taken")                                                \
    ONE(E, HAS_C, has_c, "centre accepted (1/0)")                                                  \
    VEC(E, C, 3, c, "the fit's centre (uT)")                                                       \
    VEC(E, S, 81, s, "S = sum h h^T (9x9 row major)")                                              \
    ONE(E, N, n, "n")                                                                              \
    ONE(E, EXC, exc, "excited (1/0, latched)")                                                     \
    ONE(E, REJ, rej, "samples rejected by the residual gate")                                      \
    ONE(E, FIT, fit, "the fit has a centre (1/0)")                                                 \
    VEC(E, CK, 3, ck, "its centre at the last drift check (uT)")                                   \
    ONE(E, TCK, tck, "that check's time (s; 0 before the first)")                                  \
    ONE(E, SETTLED, settled, "settled (1/0, latched)")

#define FA_LAYOUT_ELLIPSOID_PARAM(VEC, ONE)                                                        \
    ONE(E, PRIOR2, prior2, "prior^2")                                                              \
    ONE(E, MINRATE, minrate, "min_rate")                                                           \
    ONE(E, WARM, warm, "warm_time")                                                                \
    ONE(E, RATIO2, ratio2, "max_ratio^2")                                                          \
    ONE(E, MINEXC, minexc, "min_excitation")                                                       \
    ONE(E, RESGATE, resgate, "residual_gate")                                                      \
    ONE(E, DRIFT2, drift2, "max_drift^2")

#define FA_LAYOUT_REST_STATE(VEC, ONE)                                                             \
    ONE(R, HAS, has, "has low-pass (1/0)")                                                         \
    VEC(R, G, 3, g, "gyro low-pass")                                                               \
    VEC(R, A, 3, a, "specific-force low-pass")                                                     \
    ONE(R, TIME, time, "time (s) the thresholds held")                                             \
    ONE(R, REST, rest, "rest (1/0)")

#define FA_LAYOUT_REST_PARAM(VEC, ONE)                                                             \
    ONE(R, TAU, tau, "tau")                                                                        \
    ONE(R, GTH2, gth2, "gyro_th^2")                                                                \
    ONE(R, ATH2, ath2, "acc_th^2")                                                                 \
    ONE(R, MINT, mint, "min_time")                                                                 \
    ONE(R, CLIP, clip, "bias_clip")

/* ------------------------------------------------------------------ the blocks and the vectors */
#define FA_LAYOUT_BLOCKS(BLOCK)                                                                    \
    BLOCK(FM_STATE, NONE, fa_fm_state)                                                             \
    BLOCK(FM_PARAM, NONE, fa_fm_param)                                                             \
    BLOCK(EKF_PARAM, FM_PARAM, fa_ekf_param)                                                       \
    BLOCK(OUTPUTS, NONE, fa_outputs)                                                               \
    BLOCK(CF_STATE, NONE, fa_cf_state)                                                             \
    BLOCK(CF_PARAM, FM_PARAM, fa_cf_param)                                                         \
    BLOCK(NECF_STATE, NONE, fa_necf_state)                                                         \
    BLOCK(NECF_PARAM, FM_PARAM, fa_necf_param)                                                     \
    BLOCK(BIAS_OWN, NONE, fa_bias_own)                                                             \
    BLOCK(STALE_STATE, BIAS_OWN, fa_stale_state)                                                   \
    BLOCK(GUARD_STATE, STALE_STATE, fa_guard_state)                                                \
    BLOCK(PLAUSIBLE_STATE, GUARD_STATE, fa_plausible_state)                                        \
    BLOCK(BIAS_PARAM, NONE, fa_bias_param)                                                         \
    BLOCK(STALE_PARAM, BIAS_PARAM, fa_stale_param)                                                 \
    BLOCK(GUARD_PARAM, STALE_PARAM, fa_guard_param)                                                \
    BLOCK(PLAUSIBLE_PARAM, GUARD_PARAM, fa_plausible_param)                                        \
    BLOCK(FMQ_STATE, NONE, fa_fmq_state)                                                           \
    BLOCK(FMQ_PARAM, NONE, fa_fmq_param)                                                           \
    BLOCK(ELLIPSOID_STATE, NONE, fa_ellipsoid_state)                                               \
    BLOCK(ELLIPSOID_PARAM, NONE, fa_ellipsoid_param)                                               \
    BLOCK(REST_STATE, NONE, fa_rest_state)                                                         \
    BLOCK(REST_PARAM, NONE, fa_rest_param)

#define FA_LAYOUT_VECTORS(VECTOR)                                                                  \
    VECTOR(FM_STATE_SIZE, FM_STATE)                                                                \
    VECTOR(FM_PARAM_SIZE, FM_PARAM)                                                                \
    VECTOR(FM_OUTPUT_SIZE, OUTPUTS)                                                                \
    VECTOR(EKF_PARAM_SIZE, EKF_PARAM)                                                              \
    VECTOR(CF_STATE_SIZE, CF_STATE)                                                                \
    VECTOR(CF_PARAM_SIZE, CF_PARAM)                                                                \
    VECTOR(NECF_STATE_SIZE, NECF_STATE)                                                            \
    VECTOR(NECF_PARAM_SIZE, NECF_PARAM)                                                            \
    VECTOR(BIAS_STATE_SIZE, PLAUSIBLE_STATE)                                                       \
    VECTOR(BIAS_PARAM_SIZE, PLAUSIBLE_PARAM)                                                       \
    VECTOR(FMQ_STATE_SIZE, FMQ_STATE)                                                              \
    VECTOR(FMQ_PARAM_SIZE, FMQ_PARAM)                                                              \
    VECTOR(FMQ_OUTPUT_SIZE, OUTPUTS)                                                               \
    VECTOR(ELLIPSOID_STATE_SIZE, ELLIPSOID_STATE)                                                  \
    VECTOR(ELLIPSOID_PARAM_SIZE, ELLIPSOID_PARAM)                                                  \
    VECTOR(REST_STATE_SIZE, REST_STATE)                                                            \
    VECTOR(REST_PARAM_SIZE, REST_PARAM)

#endif
