/* lanes.c - BatchFM lanes (batch.py); part of the one-unit kernel (fieldahrs_kernel.c).
 *
 * fa_fm_lanes steps M independent FM runs by one sample each.  Each run's state is FM's state
 * vector (FM_STATE_SIZE) then the bias filter's (BIAS_STATE_SIZE), FA_LANE_ROW doubles, kept in
 * W's blocks of FA_LANE_BLOCK runs, struct of arrays (number k of run j at
 * W[((j / FA_LANE_BLOCK) * FA_LANE_ROW + k) * FA_LANE_BLOCK + j % FA_LANE_BLOCK]; the last block
 * padded with runs nobody reads), so that the lanes read and write W itself, each number of a
 * block's runs in one contiguous vector.  The runs go a block at a time through fa__fm_lane,
 * fm_step's common path only (every sensor usable, no gap, both filters initialised, no gate
 * rejecting: the path of nearly every sample), computed by the same functions as fa_fm_step but
 * not all in its order: here every check and the bias filter's whole step (prediction, update,
 * eq. 20) come before FM's prediction, which fa_sample runs between the bias filter's prediction
 * and the field checks (the filters share no state: the same floats), with no branch the compiler
 * cannot turn into a select, so that gcc vectorises the loop over the block's runs
 * (one run per SIMD lane; IEEE per lane, no FMA, no reassociation: the same floats).  A lane
 * stores its results only where that path holds (ok: a select per number, W keeps the old state
 * elsewhere); every other run is then stepped by fa_fm_step itself on its state gathered into a
 * row (and scattered back), so each run gets the numbers of a separate FM run
 * (tests/test_batch.py checks it bit for bit). */
#include <math.h>

#include "fieldahrs_kernel.h"

/* fa_fm_lanes's attributes: FA_HOT's, with clones for AVX2 and AVX-512 (x86-64-v3, -v4: the
 * lanes' vector width; no FMA under -ffp-contract=off, so the same floats) */
#if defined(FA_UNITY) && defined(__GNUC__) && !defined(FA_COMPACT) && defined(__x86_64__) && defined(__ELF__) && \
    defined(__GLIBC__) && !defined(__clang__)
#define FA_LANES_HOT __attribute__((flatten, target_clones("arch=x86-64-v4", "arch=x86-64-v3", "avx", "default")))
#else
#define FA_LANES_HOT FA_HOT
#endif

/* the samples of a block's runs, struct of arrays (gyro, acc, mag: number k of lane l at
 * [k * FA_LANE_BLOCK + l]) */
#define FA_LB_IN 9

/* fm_step's common path on lane l of block B (FA_LANE_ROW x FA_LANE_BLOCK, W's) with the samples
 * In (FA_LB_IN x FA_LANE_BLOCK): where the path holds, its new state (x, P, the gate clocks, with
 * comp the bias state) into B and its status into *status; returns whether the path holds (B's
 * lane l then unchanged, *status meaningless).  comp: bias compensation (a constant for each
 * instantiation, the parameter vector's flag); dt valid and no gap (the caller's check) */
FA_FUNC int fa__fm_lane(double *B, const double *In, int l, const double *prm, const double *bprm, double dt, int comp,
                        int *status)
{
#define FA_S(k) B[(k) * FA_LANE_BLOCK + l]
#define FA_I(k) In[(k) * FA_LANE_BLOCK + l]
/* (a select, not a branch: the store is made in every lane, of the old number where not ok) */
#define FA_PUT(k, v) (FA_S(k) = ok ? (v) : FA_S(k))
#define FA_PUT_ON(k, v) (FA_S(k) = (ok & stale_on) ? (v) : FA_S(k))
    const double *h = prm + FA_FM_GRAV;
    double gx = FA_I(0), gy = FA_I(1), gz = FA_I(2);
    double ax = FA_I(3), ay = FA_I(4), az = FA_I(5);
    double mx = FA_I(6), my = FA_I(7), mz = FA_I(8);
    double au[3], a_norm, cx = mx, cy = my, cz = mz, bsl[BIAS_STATE_SIZE], vbm, tacc, tmag, gnorm = 0.0, gtdev = 0.0,
           nu2 = 0.0, vbc = 0.0;
    double x[3], P[6], xp[3], Pp[6], sf, cf, s_t, ct, sp, cp, ra, rm, rows[6][5], xn[3], Pn[6], xo[3], Po[6], P0[3], e[6], al;
    int st, dt_ok, g_ok, a_ok, m_ok, ok, stc, st2, ea, em, i, stale_on;
    fa_rows_in rin;
    /* front.sample: the checks */
    st = fa_check_inputs(gx, gy, gz, ax, ay, az, mx, my, mz, dt, h[0], h[1], h[2], h[3], h[4], h[5], &dt_ok, &g_ok,
                         &a_ok, au, &a_norm, &m_ok);
    /* (& not &&: every operand evaluated, no branch) */
    ok = (st == 0) & g_ok & a_ok & m_ok & (FA_S(FA_FM_INIT) != 0.0);
    /* stale.py's common path: off, or every vector differs from the sample before (then each
     * repetition starts again: stale_on below) */
    stale_on = bprm[FA_ST_PT] > 0.0;
    ok &= (!stale_on) | (((gx != FA_S(FM_STATE_SIZE + FA_ST_LG)) | (gy != FA_S(FM_STATE_SIZE + FA_ST_LG + 1)) |
                        (gz != FA_S(FM_STATE_SIZE + FA_ST_LG + 2))) &
                       ((ax != FA_S(FM_STATE_SIZE + FA_ST_LA)) | (ay != FA_S(FM_STATE_SIZE + FA_ST_LA + 1)) |
                        (az != FA_S(FM_STATE_SIZE + FA_ST_LA + 2))) &
                       ((mx != FA_S(FM_STATE_SIZE + FA_ST_LM)) | (my != FA_S(FM_STATE_SIZE + FA_ST_LM + 1)) |
                        (mz != FA_S(FM_STATE_SIZE + FA_ST_LM + 2))));
    /* plausible.py done with nothing found (or off), with or without bias compensation */
    ok &= (!(bprm[FA_GU_PMGN] > 0.0)) |
          ((FA_S(FM_STATE_SIZE + FA_PL_DONE) != 0.0) & (FA_S(FM_STATE_SIZE + FA_PL_CAUSE) == 0.0));
    if (comp) {
        /* bias_step with a usable rate and field: bias_predict, bias_update accepting the sample */
        double f[9], t[FA_BIAS_TUPLE], dm2, ang, r = bprm[FA_B_R], c[3];
#pragma GCC unroll 64
        for (i = 0; i < FA_BIAS_OWN_SIZE; i++)
            bsl[i] = FA_S(FM_STATE_SIZE + i);
        ok &= (bsl[FA_B_INIT] != 0.0) & (FA_S(FM_STATE_SIZE + FA_GU_SUS) == 0.0) &
              (FA_S(FM_STATE_SIZE + FA_GU_PROB) == 0.0) &
              (FA_S(FM_STATE_SIZE + FA_GU_KEEP) == 0.0); /* the guard idle: no episode, nothing kept */
        ang = fa__rotvec_exp(-gx * dt, -gy * dt, -gz * dt, 0, f); /* Phi11 */
        ok &= ang < FA_SINCOS_LIMIT;
        fa__bias_predict_phi(bsl, bprm, f, dt);
        dm2 = fa__bias_take_sample(bsl, mx, my, mz);
        fa_bias_load(bsl, t);
        ok &= !fa__bias_rejects(t, bprm, mx, my, mz, r, dt, gx, gy, gz, dm2);
        fa_bias_innovation(t, mx, my, mz, c); /* (c: the innovation before the update, for now) */
        nu2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        fa__bias_accept(bsl, t, mx, my, mz, r);
        {   /* guard.guard_norm's common path: a learned norm, no departure episode, the norm within
             * the tolerance; N follows it (the guard off: nothing) */
            double nrm = FA_S(FM_STATE_SIZE + FA_GU_NORM), bx = mx - bsl[3], by = my - bsl[4], bz = mz - bsl[5];
            double nb = fa_sqrt(bx * bx + by * by + bz * bz), s3;
            vbc = fa_bias_variance(bsl);
            s3 = 3.0 * fa_sqrt(vbc);
            int on = (bprm[FA_GU_PMGN] > 0.0) & (bprm[FA_B_GATE] < INFINITY);
            ok &= (!on) | ((nrm != 0.0) & (FA_S(FM_STATE_SIZE + FA_GU_TDEV) < FA_GUARD_DEPART_HOLD) &
                           (fa_fabs(nb - nrm) <= FA_GUARD_DEPART * nrm + s3));
            gnorm = on ? nrm + (nb - nrm) * (dt < FA_GUARD_NORM_TAU ? dt / FA_GUARD_NORM_TAU : 1.0) : nrm;
            gtdev = on ? 0.0 : FA_S(FM_STATE_SIZE + FA_GU_TDEV);
        }
        ok &= fa_compensate(mx, my, mz, bsl[3], bsl[4], bsl[5], h[7], c); /* eq. (20) */
        cx = c[0];
        cy = c[1];
        cz = c[2];
    }
    /* fm_predict (euler_predict): eqs. (3)-(10) */
    for (i = 0; i < 3; i++)
        x[i] = FA_S(i);
    for (i = 0; i < 6; i++)
        P[i] = FA_S(FA_FM_PP + i);
    fa_sincos_reduced(x[0], &sf, &cf);
    fa_sincos_reduced(x[1], &s_t, &ct);
    ok &= (fa_fabs(x[0]) < FA_SINCOS_LIMIT) & (fa_fabs(x[1]) < FA_SINCOS_LIMIT);
    fa_predict_trig(x, P, prm + FA_FM_Q, gx, gy, gz, dt, sf, cf, s_t, ct, xp, Pp);
    /* fm_correct */
    vbm = comp ? fa__fm_vbm(bsl, prm) : 0.0; /* (prm's flag is comp) */
    fa_sincos_reduced(xp[0], &sf, &cf);
    fa_sincos_reduced(xp[1], &s_t, &ct);
    fa_sincos_reduced(xp[2], &sp, &cp);
    ok &= (fa_fabs(xp[0]) < FA_SINCOS_LIMIT) & (fa_fabs(xp[1]) < FA_SINCOS_LIMIT) & (fa_fabs(xp[2]) < FA_SINCOS_LIMIT);
    rin.sf = sf;
    rin.cf = cf;
    rin.st = s_t;
    rin.ct = ct;
    rin.sp = sp;
    rin.cp = cp;
    rin.a_ok = rin.m_ok = 1;
    rin.au[0] = au[0];
    rin.au[1] = au[1];
    rin.au[2] = au[2];
    rin.m[0] = cx;
    rin.m[1] = cy;
    rin.m[2] = cz;
    rin.ra = prm[FA_FM_RA];
    rin.rm = prm[FA_FM_RM];
    rin.hor = prm[FA_FM_HOR] != 0.0;
    rin.mgu = prm + FA_FM_MGU;
    rin.mgh = prm + FA_FM_MGH;
    rin.P = Pp;
    rin.gate = prm[FA_FM_GCHI];
    rin.vbm = vbm;
    rin.vsync = prm[FA_FM_GSY] * fa_rate2(gx, gy, gz);
    stc = fa_correction_rows(&rin, &ra, &rm, rows);
    /* (both rows used: both innovations low-passed; no re-anchor's probation running) */
    ok &= (stc == 0) & (ra != INFINITY) & (rm != INFINITY) & (FA_S(FA_FM_TPROB) == 0.0);
    /* (ok final from here on: the stores) */
    P0[0] = prm[FA_FM_P0];
    P0[1] = prm[FA_FM_P0 + 1];
    P0[2] = prm[FA_FM_P0 + 2];
    tacc = fa_gate_clock(FA_S(FA_FM_TACC), 0, ra != INFINITY, dt, prm[FA_FM_GTO], &ea);
    tmag = fa_gate_clock(FA_S(FA_FM_TMAG), 0, rm != INFINITY, dt, prm[FA_FM_GTO], &em);
    FA_PUT(FA_FM_TACC, tacc);
    FA_PUT(FA_FM_TMAG, tmag);
    al = fa_innovation_alpha(dt);
    for (i = 0; i < 6; i++)
        e[i] = FA_S(FA_FM_INNOV + i);
    fa_lowpass3(e, al, rows[0][0], rows[1][0], rows[2][0]);
    fa_lowpass3(e + 3, al, rows[3][0], rows[4][0], rows[5][0]);
    for (i = 0; i < 6; i++)
        FA_PUT(FA_FM_INNOV + i, e[i]);
    fa_information_update(xp, Pp, (const double (*)[5])rows, 6, xn, Pn); /* eqs. (43)-(45) */
    st2 = fa_finish(xn, Pn, xp, 1, P0, xo, Po);
    for (i = 0; i < 3; i++)
        FA_PUT(i, xo[i]);
    for (i = 0; i < 6; i++)
        FA_PUT(FA_FM_PP + i, Po[i]);
    if (comp) {
#pragma GCC unroll 64
        for (i = 0; i < FA_BIAS_OWN_SIZE; i++)
            FA_PUT(FM_STATE_SIZE + i, bsl[i]);
        FA_PUT(FM_STATE_SIZE + FA_GU_NORM, gnorm);
        FA_PUT(FM_STATE_SIZE + FA_GU_TDEV, gtdev);
        {   /* guard.guard_consistent: no suspicious episode or probation on this path */
            int con = ok & (bprm[FA_B_GATE] < INFINITY) & (nu2 <= FA_GUARD_CONSISTENT * bprm[FA_B_R]) & (gtdev == 0.0);
            for (i = 0; i < 3; i++)
                FA_S(FM_STATE_SIZE + FA_GU_BCON + i) = con ? bsl[3 + i] : FA_S(FM_STATE_SIZE + FA_GU_BCON + i);
            FA_S(FM_STATE_SIZE + FA_GU_VBCON) = con ? vbc : FA_S(FM_STATE_SIZE + FA_GU_VBCON);
        }
    }
    /* stale.py on the common path: the samples kept, every repetition at its start */
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LG, gx);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LG + 1, gy);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LG + 2, gz);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LA, ax);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LA + 1, ay);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LA + 2, az);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LM, mx);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LM + 1, my);
    FA_PUT_ON(FM_STATE_SIZE + FA_ST_LM + 2, mz);
#pragma GCC unroll 8
    for (i = FA_ST_TG; i <= FA_ST_RM; i++)
        FA_PUT_ON(FM_STATE_SIZE + i, 0.0);
#pragma GCC unroll 8
    for (i = FA_ST_FG; i <= FA_ST_FM; i++)
        FA_PUT_ON(FM_STATE_SIZE + i, 0.0);
    *status = st2;
    return ok;
#undef FA_PUT_ON
#undef FA_PUT
#undef FA_I
#undef FA_S
}

/* fa_fm_step on lane l of block B: its numbers gathered into a row, stepped, scattered back */
FA_FUNC int fa__fm_lane_scalar(double *B, int l, const double *prm, const double *bprm, const double *g,
                               const double *a, const double *m, double dt)
{
    double row[FA_LANE_ROW];
    int k, st;
    for (k = 0; k < FA_LANE_ROW; k++)
        row[k] = B[k * FA_LANE_BLOCK + l];
    st = fa_fm_step(row, row + FM_STATE_SIZE, prm, bprm, g[0], g[1], g[2], a[0], a[1], a[2], m[0], m[1], m[2], dt);
    for (k = 0; k < FA_LANE_ROW; k++)
        B[k * FA_LANE_BLOCK + l] = row[k];
    return st;
}

/* block B of W, runs j0 .. j0 + n - 1 (n <= FA_LANE_BLOCK; lanes n.. are padding: they take run
 * j0 + n - 1's sample, their numbers are never read): the samples into In, the lanes (the loop gcc
 * vectorises: the runs on the common path stepped in B), fa_fm_step on the others */
FA_FUNC void fa__fm_block(double *restrict B, int64_t j0, int n, const double *restrict prm,
                          const double *restrict bprm, const double *restrict gyro, const double *restrict acc,
                          const double *restrict mag, double dt, int comp, int64_t *restrict status)
{
    /* the parameters as local arrays: reads of them never trap, so that the lanes' reads under a
     * condition (sync_variance's, the gates') can be if-converted */
    double pl[FM_PARAM_SIZE], bpl[BIAS_PARAM_SIZE], In[FA_LB_IN * FA_LANE_BLOCK];
    int l, k, okl[FA_LANE_BLOCK], stl[FA_LANE_BLOCK];
    /* the caller's guarantee (dt > 0, and dt² > 0: sync_variance's cases), told to the compiler so
     * that the lanes hold no select on a condition that is the same in every lane (gcc 12 does
     * not vectorise those) */
#if defined(__GNUC__)
    if (!(dt > 0.0) || dt * dt == 0.0)
        __builtin_unreachable();
#endif
    for (k = 0; k < FM_PARAM_SIZE; k++)
        pl[k] = prm[k];
    for (k = 0; k < BIAS_PARAM_SIZE; k++)
        bpl[k] = bprm[k];
    gyro += 3 * j0;
    acc += 3 * j0;
    mag += 3 * j0;
    status += j0;
    for (l = 0; l < FA_LANE_BLOCK; l++) {
        int s = l < n ? l : n - 1;
        for (k = 0; k < 3; k++) {
            In[k * FA_LANE_BLOCK + l] = gyro[3 * s + k];
            In[(3 + k) * FA_LANE_BLOCK + l] = acc[3 * s + k];
            In[(6 + k) * FA_LANE_BLOCK + l] = mag[3 * s + k];
        }
    }
#pragma omp simd
    for (l = 0; l < FA_LANE_BLOCK; l++)
        okl[l] = fa__fm_lane(B, In, l, pl, bpl, dt, comp, &stl[l]);
    for (l = 0; l < n; l++) {
        if (okl[l])
            status[l] = stl[l];
        else
            status[l] = fa__fm_lane_scalar(B, l, prm, bprm, gyro + 3 * l, acc + 3 * l, mag + 3 * l, dt);
    }
}

/* block B's numbers that the lanes read and write (x, P, the flag, the gate clocks, with comp
 * the bias state: rows 0 .. FA_FM_INIT, FA_FM_TACC .. FA_FM_TMAG, FM_STATE_SIZE .. FA_LANE_ROW),
 * prefetched into the cache while the block before them is stepped (a block's rows are apart by
 * the rows the lanes do not touch, which the hardware's stream prefetch does not bridge) */
FA_FUNC void fa__fm_block_prefetch(const double *B, int comp)
{
#if defined(__GNUC__)
    int k;
    for (k = 0; k < (FA_FM_INIT + 1) * FA_LANE_BLOCK; k += 8)
        __builtin_prefetch(B + k, 1, 3);
    for (k = FA_FM_TACC * FA_LANE_BLOCK; k < (FA_FM_TMAG + 1) * FA_LANE_BLOCK; k += 8)
        __builtin_prefetch(B + k, 1, 3);
    if (comp)
        for (k = FM_STATE_SIZE * FA_LANE_BLOCK; k < FA_LANE_ROW * FA_LANE_BLOCK; k += 8)
            __builtin_prefetch(B + k, 1, 3);
#else
    (void)B;
    (void)comp;
#endif
}

FA_API FA_LANES_HOT void fa_fm_lanes(double *W, int64_t M, const double *prm, const double *bprm, const double *gyro,
                               const double *acc, const double *mag, double dt, int64_t *status)
{
    int64_t j;
    /* the lanes: dt valid and no gap (the same for every run; dt² > 0 too, sync_variance's common
     * case), no K bookkeeping (BatchFM keeps none) */
    if (dt > 0.0 && dt * dt != 0.0 && dt <= prm[FA_FM_DTMAX] && prm[FA_FM_KEEP] == 0.0) {
        int comp = prm[FA_FM_COMP] != 0.0;
        for (j = 0; j < M; j += FA_LANE_BLOCK) {
            double *B = W + FA_LANE_ROW * j; /* (j a multiple of FA_LANE_BLOCK) */
            int n = M - j < FA_LANE_BLOCK ? (int)(M - j) : FA_LANE_BLOCK;
            if (j + FA_LANE_BLOCK < M)
                fa__fm_block_prefetch(B + FA_LANE_ROW * FA_LANE_BLOCK, comp);
            if (comp)
                fa__fm_block(B, j, n, prm, bprm, gyro, acc, mag, dt, 1, status);
            else
                fa__fm_block(B, j, n, prm, bprm, gyro, acc, mag, dt, 0, status);
        }
        return;
    }
    for (j = 0; j < M; j++)
        status[j] = fa__fm_lane_scalar(W + FA_LANE_ROW * (j - j % FA_LANE_BLOCK), (int)(j % FA_LANE_BLOCK), prm, bprm,
                                       gyro + 3 * j, acc + 3 * j, mag + 3 * j, dt);
}
