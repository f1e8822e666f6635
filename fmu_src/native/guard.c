/* guard.c - the hard-iron guard (guard.py): the bias filter learns only what is consistent; part
 * of the one-unit kernel (fieldahrs_kernel.c).  The state is kept after the stale-sensor
 * detector's in the bias filter's state vector (FA_GU_*), the reference norm after the detector's
 * parameters (FA_GU_PMGN).  Every operation as guard.py writes it, in its order. */
#include <math.h>

#include "fieldahrs_kernel.h"

/* guard.guard_params */
FA_FUNC void fa_guard_params(double *bprm, double mg_norm)
{
    bprm[FA_GU_PMGN] = mg_norm;
}

/* guard.guard_accept */
FA_FUNC void fa_guard_accept(double *a, double dt)
{
    a[FA_GU_SUS] = 0.0;
    if (a[FA_GU_PROB] > 0.0)
        a[FA_GU_PROB] = a[FA_GU_PROB] > dt ? a[FA_GU_PROB] - dt : 0.0;
}

/* guard.guard_lose_track: the rotation since is unknown; no episode, no kept field, no probation */
FA_FUNC void fa_guard_lose_track(double *a)
{
    a[FA_GU_SUS] = a[FA_GU_PROB] = a[FA_GU_KEEP] = a[FA_GU_TRET] = 0.0;
}

/* guard.guard_consistent: after the norm test, a sample with |nu|^2 <= FA_GUARD_CONSISTENT r, no
 * departure, no suspicious episode, no probation: its bias estimate and tr B = vb are the last
 * consistent pair */
FA_FUNC void fa_guard_consistent(double *a, double nu2, double r, double vb)
{
    if (nu2 <= FA_GUARD_CONSISTENT * r && a[FA_GU_TDEV] == 0.0 && a[FA_GU_SUS] == 0.0 && a[FA_GU_PROB] == 0.0) {
        a[FA_GU_BCON] = a[3];
        a[FA_GU_BCON + 1] = a[4];
        a[FA_GU_BCON + 2] = a[5];
        a[FA_GU_VBCON] = vb;
    }
}

/* guard.guard_norm: the norm test of |m~ - b| against the learned norm N on a sample the gate
 * accepted (the bias after it); MAG_DISTURBED in a departure episode, B opened to it, else 0 */
FA_FUNC int fa_guard_norm(double *a, const double *p, double mx, double my, double mz, double dt, double vb)
{
    double bx = mx - a[3], by = my - a[4], bz = mz - a[5], n, s3, N, d, band, v;
    int i;
    if (!(p[FA_GU_PMGN] > 0.0))
        return 0;
    n = fa_sqrt(bx * bx + by * by + bz * bz);
    s3 = 3.0 * fa_sqrt(vb);
    N = a[FA_GU_NORM];
    if (N == 0.0) { /* a candidate, N once it has held for FA_GUARD_NORM_SETTLE s */
        double c = a[FA_GU_NCAND];
        if (!(s3 < 0.05 * n)) {
            a[FA_GU_NCAND] = a[FA_GU_TCAND] = 0.0;
        } else if (c == 0.0 || fa_fabs(n - c) > FA_GUARD_DEPART * c) {
            a[FA_GU_NCAND] = n;
            a[FA_GU_TCAND] = 0.0;
        } else {
            a[FA_GU_NCAND] = c + (n - c) * (dt < FA_GUARD_NORM_TAU ? dt / FA_GUARD_NORM_TAU : 1.0);
            a[FA_GU_TCAND] += dt;
            if (a[FA_GU_TCAND] >= FA_GUARD_NORM_SETTLE)
                a[FA_GU_NORM] = a[FA_GU_NCAND];
        }
        return 0;
    }
    d = fa_fabs(n - N);
    band = FA_GUARD_DEPART * N;
    if (a[FA_GU_TDEV] < FA_GUARD_DEPART_HOLD) {
        if (d <= band + s3) {
            a[FA_GU_TDEV] = 0.0;
            a[FA_GU_NORM] = N + (n - N) * (dt < FA_GUARD_NORM_TAU ? dt / FA_GUARD_NORM_TAU : 1.0);
            return 0;
        }
        a[FA_GU_TDEV] += dt;
        if (a[FA_GU_TDEV] < FA_GUARD_DEPART_HOLD)
            return 0;
        if (!(a[FA_GU_KEEP] > 0.0)) /* the episode begins: the pair to return to */
            fa_guard_keep(a, vb);
    } else if (d <= band || a[FA_GU_TDEV] >= FA_GUARD_MAX) {
        if (d > band)
            a[FA_GU_NORM] = n;
        a[FA_GU_TDEV] = 0.0;
        return 0;
    } else {
        a[FA_GU_TDEV] += dt;
    }
    v = d * d / 3.0;
    for (i = 0; i < 9; i += 4)
        if (a[FA_B_B + i] < v)
            a[FA_B_B + i] = v;
    return FA_MAG_DISTURBED;
}

/* guard.guard_onset: whether the raw field jumped as the gate's rejection began */
FA_RARE void fa_guard_onset(double *a, double mx, double my, double mz, double dm2, double dt, double w2)
{
    double j = FA_GUARD_STEADY + 2.0 * fa_sqrt(w2 * (mx * mx + my * my + mz * mz)) * dt;
    a[FA_GU_JUMP] = dm2 > j * j ? 1.0 : 0.0;
}

/* guard.guard_keep: the field state and the bias estimate (and tr B) kept for FA_GUARD_MAX s */
FA_RARE void fa_guard_keep(double *a, double vb)
{
    int i;
    for (i = 0; i < 3; i++) {
        a[FA_GU_MOLD + i] = a[i];
        a[FA_GU_BOLD + i] = a[3 + i];
    }
    a[FA_GU_VBOLD] = vb;
    a[FA_GU_KEEP] = FA_GUARD_MAX;
    a[FA_GU_TRET] = 0.0;
}

/* guard.guard_tolerance: FA_GUARD_STEADY plus the turn FA_GUARD_DRIFT x its age gives the kept field */
FA_FUNC double fa_guard_tolerance(const double *a)
{
    double m0 = a[FA_GU_MOLD], m1 = a[FA_GU_MOLD + 1], m2 = a[FA_GU_MOLD + 2];
    return FA_GUARD_STEADY + FA_GUARD_DRIFT * (FA_GUARD_MAX - a[FA_GU_KEEP]) * fa_sqrt(m0 * m0 + m1 * m1 + m2 * m2);
}

/* guard._guard_back: guard_return's return to the bias (bx, by, bz) with tr B = vb then:
 * B = max(vb, tol^2) / 3 I, no episode */
FA_RARE void fa__guard_back(double *a, double bx, double by, double bz, double vb, double tol)
{
    double v = vb / 3.0;
    int i;
    a[3] = bx;
    a[4] = by;
    a[5] = bz;
    if (v < tol * tol / 3.0) /* the test vouches for the bias only within its tolerance */
        v = tol * tol / 3.0;
    for (i = 0; i < 9; i++)
        a[FA_B_B + i] = i % 4 == 0 ? v : 0.0;
    a[FA_GU_SUS] = a[FA_GU_TDEV] = a[FA_GU_KEEP] = a[FA_GU_TRET] = 0.0;
}

/* guard.guard_return: 1 when, no probation running, the disturbance is gone: in a departure
 * m~ less the last consistent bias has been an Earth field (the learned norm, fixed in the world)
 * for FA_GUARD_RETURN_HOLD s, a rotation of the body by 60 deg (FA_GUARD_RETURN_COS) and until the
 * estimate less it of then, turned with the gyro, is 2 FA_GUARD_STEADY from itself, while the estimate is away from it (the Earth field), or the raw
 * sample fits the kept pair, not the estimate, and the bias estimate has moved from the kept one
 * (the kept field); then back to that bias (fa__guard_back) */
FA_FUNC int fa_guard_return(double *a, double mx, double my, double mz, double dt)
{
    double k = a[FA_GU_KEEP], v0, v1, v2, e0, e1, e2, c0, c1, c2, d0, d1, d2, tol, N = a[FA_GU_NORM];
    int i;
    a[FA_GU_KEEP] = k > dt ? k - dt : 0.0;
    if (a[FA_GU_PROB] > 0.0)
        return 0; /* a wrong sign fits the kept field as its axis crosses zero */
    tol = fa_guard_tolerance(a);
    e0 = a[3] - a[FA_GU_BCON];
    e1 = a[4] - a[FA_GU_BCON + 1];
    e2 = a[5] - a[FA_GU_BCON + 2];
    c0 = mx - a[FA_GU_BCON];
    c1 = my - a[FA_GU_BCON + 1];
    c2 = mz - a[FA_GU_BCON + 2];
    if (a[FA_GU_TDEV] >= FA_GUARD_DEPART_HOLD && N > 0.0 &&
        e0 * e0 + e1 * e1 + e2 * e2 > FA_GUARD_STEADY * FA_GUARD_STEADY &&
        fa_fabs(fa_sqrt(c0 * c0 + c1 * c1 + c2 * c2) - N) <= FA_GUARD_DEPART * N) {
        d0 = c0 - a[FA_GU_UREF];
        d1 = c1 - a[FA_GU_UREF + 1];
        d2 = c2 - a[FA_GU_UREF + 2];
        if (a[FA_GU_TRET] == 0.0 || d0 * d0 + d1 * d1 + d2 * d2 > FA_GUARD_STEADY * FA_GUARD_STEADY) {
            a[FA_GU_UREF] = c0;
            a[FA_GU_UREF + 1] = c1;
            a[FA_GU_UREF + 2] = c2;
            a[FA_GU_TRET] = 0.0;
            a[FA_GU_ETURN] = a[FA_GU_EREF] = e0;
            a[FA_GU_ETURN + 1] = a[FA_GU_EREF + 1] = e1;
            a[FA_GU_ETURN + 2] = a[FA_GU_EREF + 2] = e2;
            for (i = 0; i < 9; i++)
                a[FA_GU_CROT + i] = i % 4 == 0 ? 1.0 : 0.0;
        }
        a[FA_GU_TRET] += dt;
        d0 = a[FA_GU_ETURN] - a[FA_GU_EREF];
        d1 = a[FA_GU_ETURN + 1] - a[FA_GU_EREF + 1];
        d2 = a[FA_GU_ETURN + 2] - a[FA_GU_EREF + 2];
        if (a[FA_GU_TRET] >= FA_GUARD_RETURN_HOLD &&
            d0 * d0 + d1 * d1 + d2 * d2 >= 4.0 * FA_GUARD_STEADY * FA_GUARD_STEADY &&
            a[FA_GU_CROT] + a[FA_GU_CROT + 4] + a[FA_GU_CROT + 8] <= 1.0 + 2.0 * FA_GUARD_RETURN_COS) {
            fa__guard_back(a, a[FA_GU_BCON], a[FA_GU_BCON + 1], a[FA_GU_BCON + 2], a[FA_GU_VBCON], tol);
            return 1;
        }
    } else {
        a[FA_GU_TRET] = 0.0;
    }
    v0 = mx - a[0] - a[3];
    v1 = my - a[1] - a[4];
    v2 = mz - a[2] - a[5];
    if (v0 * v0 + v1 * v1 + v2 * v2 <= FA_GUARD_STEADY * FA_GUARD_STEADY)
        return 0; /* the estimate fits the sample: nothing to return from */
    e0 = a[3] - a[FA_GU_BOLD];
    e1 = a[4] - a[FA_GU_BOLD + 1];
    e2 = a[5] - a[FA_GU_BOLD + 2];
    if (e0 * e0 + e1 * e1 + e2 * e2 <= FA_GUARD_STEADY * FA_GUARD_STEADY)
        return 0;
    d0 = mx - a[FA_GU_BOLD] - a[FA_GU_MOLD];
    d1 = my - a[FA_GU_BOLD + 1] - a[FA_GU_MOLD + 1];
    d2 = mz - a[FA_GU_BOLD + 2] - a[FA_GU_MOLD + 2];
    if (d0 * d0 + d1 * d1 + d2 * d2 > tol * tol)
        return 0;
    fa__guard_back(a, a[FA_GU_BOLD], a[FA_GU_BOLD + 1], a[FA_GU_BOLD + 2], a[FA_GU_VBOLD], tol);
    return 1;
}

/* guard._turn: a[o..o+2] <- f a[o..o+2] (f row major) */
FA_FUNC void fa__guard_turn3(double *a, int o, const double f[9])
{
    double m0 = a[o], m1 = a[o + 1], m2 = a[o + 2];
    a[o] = f[0] * m0 + f[1] * m1 + f[2] * m2;
    a[o + 1] = f[3] * m0 + f[4] * m1 + f[5] * m2;
    a[o + 2] = f[6] * m0 + f[7] * m1 + f[8] * m2;
}

/* guard.guard_turn: the kept field, turned as the field state is by the prediction (Phi11 = f,
 * row major), while it is kept or a probation reads it; the Earth-field test's references while
 * that runs */
FA_FUNC void fa_guard_turn(double *a, const double f[9])
{
    if (a[FA_GU_TRET] > 0.0) {
        int j;
        fa__guard_turn3(a, FA_GU_UREF, f);
        fa__guard_turn3(a, FA_GU_ETURN, f);
        for (j = 0; j < 3; j++) /* the rotation since: f times it, a column at a time */
            fa__guard_turn3(a, FA_GU_CROT + 3 * j, f);
    }
    if (a[FA_GU_KEEP] > 0.0 || a[FA_GU_PROB] > 0.0)
        fa__guard_turn3(a, FA_GU_MOLD, f);
}

/* guard.guard_probation */
FA_FUNC int fa_guard_probation(const double *a)
{
    return a[FA_GU_PROB] > 0.0;
}

/* guard.guard_timeout: 0 re-anchor, 1 reject (suspicious), 2 learn, 3 restore; vb = tr B, the
 * bias estimate's own uncertainty (fa_bias_variance) */
FA_RARE int fa_guard_timeout(double *a, const double *p, double v0, double v1, double v2, double mx, double my,
                             double mz, double dt, double w2, double vb)
{
    double d0, d1, d2;
    if (!(p[FA_GU_PMGN] > 0.0))
        return 0;
    if (a[FA_GU_HAS_PREV] != 0.0) {
        double e0 = v0 + a[3] - a[FA_GU_BPREV], e1 = v1 + a[4] - a[FA_GU_BPREV + 1],
               e2 = v2 + a[5] - a[FA_GU_BPREV + 2];
        if (e0 * e0 + e1 * e1 + e2 * e2 <= FA_GUARD_STEADY * FA_GUARD_STEADY) {
            a[FA_GU_SUS] = 0.0;
            return 3;
        }
    }
    if (a[FA_GU_SUS] == 0.0) {
        double bx = mx - a[3], by = my - a[4], bz = mz - a[5];
        double n = fa_sqrt(bx * bx + by * by + bz * bz);
        int off = fa_fabs(n - p[FA_GU_PMGN]) > FA_GUARD_NORM * p[FA_GU_PMGN] + 3.0 * fa_sqrt(vb);
        if (!(off && a[FA_GU_JUMP] != 0.0) && a[FA_GU_PROB] == 0.0) {
            a[FA_GU_PROB] = FA_GUARD_PROBATION;
            fa_guard_keep(a, vb);
            return 0;
        }
        if (a[FA_GU_PROB] > 0.0) {
            /* the re-anchor did not help: what the bias filter learned since is forgotten (its
             * samples disagreed with the gyro), the bias estimate back to the one of then */
            d0 = a[3] - a[FA_GU_BOLD];
            d1 = a[4] - a[FA_GU_BOLD + 1];
            d2 = a[5] - a[FA_GU_BOLD + 2];
            a[3] = a[FA_GU_BOLD];
            a[4] = a[FA_GU_BOLD + 1];
            a[5] = a[FA_GU_BOLD + 2];
            v0 = v0 + d0;
            v1 = v1 + d1;
            v2 = v2 + d2;
        }
        a[FA_GU_SUS] = 1.0;
        a[FA_GU_STIME] = 0.0;
        a[FA_GU_DREF] = v0;
        a[FA_GU_DREF + 1] = v1;
        a[FA_GU_DREF + 2] = v2;
        a[FA_GU_TWIN] = a[FA_GU_WTURN] = 0.0;
        return 1;
    }
    if (a[FA_GU_PROB] > 0.0) {
        /* an episode within a probation: the sample back on the field from before the re-anchor */
        d0 = mx - a[3] - a[FA_GU_MOLD];
        d1 = my - a[4] - a[FA_GU_MOLD + 1];
        d2 = mz - a[5] - a[FA_GU_MOLD + 2];
        if (d0 * d0 + d1 * d1 + d2 * d2 <= FA_GUARD_STEADY * FA_GUARD_STEADY) {
            a[FA_GU_SUS] = 0.0;
            a[FA_GU_PROB] = FA_GUARD_PROBATION;
            return 0;
        }
    }
    a[FA_GU_STIME] += dt;
    d0 = v0 - a[FA_GU_DREF];
    d1 = v1 - a[FA_GU_DREF + 1];
    d2 = v2 - a[FA_GU_DREF + 2];
    if (d0 * d0 + d1 * d1 + d2 * d2 <= FA_GUARD_STEADY * FA_GUARD_STEADY) {
        a[FA_GU_TWIN] += dt;
        a[FA_GU_WTURN] += fa_sqrt(w2) * dt;
    } else {
        a[FA_GU_DREF] = v0;
        a[FA_GU_DREF + 1] = v1;
        a[FA_GU_DREF + 2] = v2;
        a[FA_GU_TWIN] = a[FA_GU_WTURN] = 0.0;
    }
    if (a[FA_GU_TWIN] >= FA_GUARD_LEARN && a[FA_GU_WTURN] >= FA_GUARD_TURN) {
        a[FA_GU_SUS] = 0.0;
        return 2;
    }
    if (a[FA_GU_STIME] >= FA_GUARD_MAX) {
        a[FA_GU_SUS] = 0.0;
        return 0;
    }
    return 1;
}

/* guard.guard_learn: b += v, B = A + r I, C = -A; the estimate and B before it kept */
FA_RARE void fa_guard_learn(double *a, double r, double v0, double v1, double v2)
{
    int i;
    a[FA_GU_HAS_PREV] = 1.0;
    a[FA_GU_BPREV] = a[3];
    a[FA_GU_BPREV + 1] = a[4];
    a[FA_GU_BPREV + 2] = a[5];
    for (i = 0; i < 9; i++)
        a[FA_GU_BBPREV + i] = a[FA_B_B + i];
    a[3] = a[3] + v0;
    a[4] = a[4] + v1;
    a[5] = a[5] + v2;
    for (i = 0; i < 9; i++) {
        a[FA_B_B + i] = a[FA_B_A + i] + (i % 4 == 0 ? r : 0.0);
        a[FA_B_C + i] = -a[FA_B_A + i];
    }
}

/* guard.guard_restore: the estimate and B from before the learned change, no cross-covariance */
FA_RARE void fa_guard_restore(double *a)
{
    int i;
    a[FA_GU_HAS_PREV] = 0.0;
    a[3] = a[FA_GU_BPREV];
    a[4] = a[FA_GU_BPREV + 1];
    a[5] = a[FA_GU_BPREV + 2];
    for (i = 0; i < 9; i++) {
        a[FA_B_B + i] = a[FA_GU_BBPREV + i];
        a[FA_B_C + i] = 0.0;
    }
}
