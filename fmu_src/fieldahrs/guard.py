r"""The hard-iron guard: the §3.2 bias filter learns only what is consistent.

The bias filter's gate (:func:`fieldahrs.magbias.bias_update`) rejects a raw field sample
:math:`\tilde m` whose innovation :math:`\nu = \tilde m - (m + b_m)` is implausible.  Once it has
rejected for ``gate_timeout`` seconds something has lasted, and there are three causes, which need
three different answers:

1. **The field state is wrong, the sensor is right** (a gyro glitch turned the predicted field
   away): the raw field less the hard iron is still an Earth field, of the reference's norm
   :math:`|m_g|` (within ``GUARD_NORM`` of it plus three standard deviations of the bias
   estimate, :math:`3\sqrt{\mathrm{tr}\,B}`).  The field state is re-anchored on the sample, :math:`m = \tilde m - b_m`, the bias
   kept (``GATE_REANCHOR``, as without the guard).
2. **A disturbance** (a magnet fixed to the body or near the path, a wrong sign on one axis): the
   raw field less the bias is off :math:`|m_g|` by more than ``GUARD_NORM`` of it, and the raw
   field itself jumped as the rejection began (by more than ``GUARD_STEADY`` plus twice the turn
   :math:`|\omega||\tilde m|\Delta t` of the step, :func:`guard_onset`): a glitch turns the
   prediction, not the measurement, so a field state gone wrong under a bias not yet learned (whose
   norm test cannot be trusted) is still re-anchored.  The filter is
   *suspicious*: nothing is learned and the magnetometer is not used (``MAG_GATED``) while the field
   state goes on turning with the gyro; the bias estimate and its covariance stay what they were.
   The first sample the gate accepts again ends the episode with the estimate untouched: a
   transient disturbance leaves no trace.
3. **A lasting change of the hard iron** (a magnet attached for good, a re-magnetised part): the
   innovation stays the same vector *in the body frame* while the body turns (a field of the world,
   or a wrong sign, turns with the world instead).  Once it has stayed within ``GUARD_STEADY`` µT
   of one value for ``GUARD_LEARN`` seconds while the body turned by ``GUARD_TURN`` rad, it is taken
   as the new hard iron at once — a restart of the bias on the propagated field, since the steady
   innovation *is* the change: :math:`b_m \leftarrow b_m + \nu`, so that
   :math:`b_m = \tilde m - m`, with :math:`\mathrm{Cov}(b_m) = A + rI`,
   :math:`\mathrm{Cov}(m, b_m) = -A` (A the field state's covariance, r the sample's noise):
   ``HARD_IRON_CHANGED``.  Restart rather than inflated process noise: the change is known to the
   accuracy of the propagated field the moment it is steady, and a process-noise inflation would
   teach the filter the change at the pace of the inflation (tens of seconds), while the
   magnetometer could not be used.

A learned change that is undone (the magnet removed again) is recognised at once: when the raw
field less the estimate *before* the change fits the propagated field within ``GUARD_STEADY`` µT,
that estimate and its covariance come back (``HARD_IRON_CHANGED``).

A re-anchor is on probation for ``GUARD_PROBATION`` seconds: if the gate rejects for
``gate_timeout`` again within it, re-anchoring did not help — the sensor itself disagrees with the
gyro (one axis with the wrong sign turns the wrong way) — and the episode is suspicious whatever
the norm says, with the bias estimate back to the one before the re-anchor (what the filter learned
from the samples it accepted since is forgotten).  While the probation lasts the attitude filters do not re-anchor on the field
either (:func:`guard_probation`).  The field state that re-anchor replaced is kept and turned with
the gyro as the field state is (:func:`guard_turn`): it is the field before the disagreement began.
Such an episode ends as soon as a raw sample less the bias fits it again within ``GUARD_STEADY``
µT — the sensor agrees with the gyro again (the wrong sign is gone) — with a re-anchor on that sample
and a new probation; a disagreement that goes on goes back to suspicious at its next timeout.

A suspicious episode that lasts ``GUARD_MAX`` seconds without becoming steady (the vehicle moved to
another field, or the field state drifted) ends as case 1 does.

Without a reference norm (:class:`~fieldahrs.magbias.MagBiasKF` on its own: ``p[_MGN] = 0``) the
guard is off and a timeout always re-anchors.  It keeps its state after the stale-sensor
detector's in the bias filter's state vector (from :data:`GUARD_BASE`) and the reference norm
after the detector's parameters (at :data:`GUARD_PARAM_BASE`).  C twin: ``guard.c``.
"""
from __future__ import annotations

import math

from .layout import GUARD_PARAM as _GP, GUARD_STATE as _GS

__all__ = ["GUARD_BASE", "GUARD_STATE_SIZE", "GUARD_PARAM_BASE", "GUARD_PARAM_SIZE", "GUARD_NORM", "GUARD_STEADY",
           "GUARD_LEARN", "GUARD_TURN", "GUARD_MAX", "guard_params", "guard_timeout", "guard_accept",
           "guard_learn", "guard_restore", "guard_probation", "guard_onset", "guard_norm", "GUARD_PROBATION",
           "GUARD_DEPART", "GUARD_DEPART_HOLD", "GUARD_NORM_TAU", "GUARD_NORM_SETTLE", "guard_turn", "guard_keep",
           "guard_tolerance", "guard_return", "guard_lose_track", "GUARD_DRIFT", "guard_consistent",
           "GUARD_CONSISTENT", "GUARD_RETURN_HOLD", "GUARD_RETURN_COS"]

#: relative departure of |m̃ - b_m| from |m_g| beyond which a lasting rejection is a disturbance
GUARD_NORM = 0.1
#: µT: how far the innovation may wander (in the body frame) and still be one steady offset
GUARD_STEADY = 3.0
#: s: how long a steady offset must last to be a new hard iron
GUARD_LEARN = 10.0
#: rad: the turn of the body over that time that tells a body-fixed offset from a world-fixed one
GUARD_TURN = 0.5235987755982988   # 30°
#: s: the longest suspicious episode; then the field state is re-anchored
GUARD_MAX = 60.0
#: s: the probation after a re-anchor, in which another lasting rejection is a disturbance
GUARD_PROBATION = 10.0
#: relative departure of |m̃ - b_m| from its learned norm (plus 3 sqrt(tr B)) that is not an Earth field
GUARD_DEPART = 0.06
#: s: how long the departure must last to be one (a sample's noise is not)
GUARD_DEPART_HOLD = 1.0
#: rad/s: the gyro's drift allowed for the kept field, which is turned with the gyro alone
GUARD_DRIFT = 8.726646259971648e-4   # 0.05 °/s
#: a sample is consistent when the squared norm of its innovation is at most this many times r (the
#: raw field's variance per axis): the last such sample's bias is the one a departure returns to
GUARD_CONSISTENT = 4.0
#: s: how long the last consistent bias must give the learned norm before a departure returns to it
GUARD_RETURN_HOLD = 3.0
#: the cosine of the body's rotation (the angle of the gyro's rotation since, not ∫|ω|dt, which a sway
#: adds to without a turn) over which the field less the consistent bias must stay fixed in the world
#: before the departure returns to it: 60°, over which a hard iron left changed by 3 µT across the
#: rotation's axis would have left the world-fixed field by 3 µT
GUARD_RETURN_COS = 0.5
#: s: time constant of the learned norm (the Earth's field changes over kilometres, not seconds)
GUARD_NORM_TAU = 60.0
#: s: how long the norm must stay within GUARD_DEPART of a candidate before it is the learned norm
GUARD_NORM_SETTLE = 10.0

#: where the guard's state starts in the bias filter's state vector (after the stale detector's)
GUARD_BASE = _GS.base
# state (fieldahrs_layout.h's GUARD_STATE): suspicious (1.0), its time (s), the steady offset's reference ν (3), how long the offset
# has stayed near it (s), the body's turn over that time (rad), whether a hard iron was learned
# (1.0) and the estimate and covariance block B (9) before it, the probation left after a re-anchor (s),
# whether the raw field jumped as the rejection began (1.0); the norm test's learned norm N (µT; 0:
# none yet), how long the norm has departed from it (s), N's candidate (µT) and how long it has held (s),
# the kept field (the field state before the disagreement or departure began, turned with the gyro
# since) and the kept bias estimate then (3 each, µT), how long the kept pair is still one to return
# to (s), and the trace of B then (µT²); how long the last consistent bias has given the learned
# norm in a departure episode (s), that bias (3, µT) and the trace of B then (µT²); when that
# began, the raw field less it and the estimate less it (3 each, µT; turned with the gyro since),
# the latter as it was then (3, µT) and the body's rotation since (Φ11's product, its columns: 9)
(_SUS, _STIME, _DREF, _TWIN, _WTURN, _HAS_PREV, _BPREV, _BBPREV, _PROB, _JUMP, _NORM, _TDEV, _NCAND, _TCAND, _MOLD,
 _BOLD, _KEEP, _VBOLD, _TRET, _BCON, _VBCON, _UREF, _ETURN, _EREF, _CROT) = (
    getattr(_GS, n) for n in ("SUS", "STIME", "DREF", "TWIN", "WTURN", "HAS_PREV", "BPREV", "BBPREV", "PROB", "JUMP",
                              "NORM", "TDEV", "NCAND", "TCAND", "MOLD", "BOLD", "KEEP", "VBOLD", "TRET", "BCON",
                              "VBCON", "UREF", "ETURN", "EREF", "CROT"))
GUARD_STATE_SIZE = _GS.size
#: where its parameters start in the bias filter's parameter vector
GUARD_PARAM_BASE = _GP.base
# parameters: the reference norm |m_g| (µT; 0: guard off)
_MGN = _GP.PMGN
GUARD_PARAM_SIZE = _GP.size

# status bits (fieldahrs.base.Status)
from .status import (GATE_REANCHOR as _REANCHOR, HARD_IRON_CHANGED as _HI_CHANGED,  # noqa: E402
                     MAG_DISTURBED as _MAG_DISTURBED, MAG_GATED as _MAG_GATED)


def guard_params(p, mg_norm):
    """Write the reference norm |m_g| (µT) into the bias filter's parameter vector ``p``."""
    p[_MGN] = mg_norm


def guard_accept(a, dt):
    """The gate accepted a sample: a suspicious episode (if any) is over, the estimate untouched;
    the probation runs on by dt."""
    a[_SUS] = 0.0
    if a[_PROB] > 0.0:
        a[_PROB] = a[_PROB] - dt if a[_PROB] > dt else 0.0


def guard_lose_track(a):
    """The rotation since the last sample is unknown: any suspicious episode is over (the
    estimate untouched), and the kept field, which can no longer be turned, is dropped with the
    probation that reads it."""
    a[_SUS] = a[_PROB] = a[_KEEP] = a[_TRET] = 0.0


def guard_consistent(a, nu2, r, vb):
    """A sample the gate accepted and the norm test found no departure in (``guard_norm`` done),
    ``nu2`` the squared norm of its innovation before the update, ``r`` the raw field's variance
    per axis: if it is consistent (``nu2`` at most :data:`GUARD_CONSISTENT` r) and no suspicious
    episode or probation runs, the bias estimate after it and ``vb`` = tr B are the last
    consistent pair (:func:`guard_return`'s norm path).  A disturbance that builds up slowly is
    partly learned before the norm test sees it; the innovation shows it earlier."""
    if nu2 <= GUARD_CONSISTENT * r and a[_TDEV] == 0.0 and a[_SUS] == 0.0 and a[_PROB] == 0.0:
        a[_BCON], a[_BCON + 1], a[_BCON + 2], a[_VBCON] = a[3], a[4], a[5], vb


def guard_norm(a, p, mx, my, mz, dt, vb, B) -> int:
    r"""A sample the gate accepted, with the bias estimate after it: the norm test of
    :math:`|\tilde m - b_m|` against the learned norm N of the Earth field; returns status bits.

    N is learned from the data, so a reference field with a wrong norm does not matter: a
    candidate follows the norm (with ``GUARD_NORM_TAU``) while 3 sqrt(tr B) is below 5 % of it,
    and starts again whenever the norm leaves ``GUARD_DEPART`` of it; once it has stayed within
    for ``GUARD_NORM_SETTLE`` s it is N (a bias filter that is confident before it has converged,
    at rest, does not teach a wrong N).  N then follows the norm within the tolerance.  A departure d = |n - N| beyond ``GUARD_DEPART`` N + 3 sqrt(tr B) that lasts
    ``GUARD_DEPART_HOLD`` s begins an episode: the hard iron has moved (or a field of the world is
    near), so B is opened to the departure, :math:`B_{ii} \ge d^2/3`, and the bias filter learns
    the change from the turns.  While d is beyond the tolerance the sample is not used
    (``MAG_DISTURBED``); while it is beyond ``GUARD_DEPART`` N only, it is used but the estimate is
    not to be trusted (``DEGRADED``).  The episode ends when the norm is back within
    ``GUARD_DEPART`` N, or after ``GUARD_MAX`` s, when N becomes the norm (the vehicle moved to
    another field).  ``B`` the offset of the bias block."""
    if not p[_MGN] > 0.0:
        return 0
    bx, by, bz = mx - a[3], my - a[4], mz - a[5]
    n = math.sqrt(bx * bx + by * by + bz * bz)
    s3 = 3.0 * math.sqrt(vb)
    N = a[_NORM]
    if N == 0.0:
        c = a[_NCAND]
        if not s3 < 0.05 * n:
            a[_NCAND] = a[_TCAND] = 0.0
        elif c == 0.0 or abs(n - c) > GUARD_DEPART * c:
            a[_NCAND], a[_TCAND] = n, 0.0
        else:
            a[_NCAND] = c + (n - c) * (dt / GUARD_NORM_TAU if dt < GUARD_NORM_TAU else 1.0)
            a[_TCAND] += dt
            if a[_TCAND] >= GUARD_NORM_SETTLE:
                a[_NORM] = a[_NCAND]
        return 0
    d = abs(n - N)
    band = GUARD_DEPART * N
    if a[_TDEV] < GUARD_DEPART_HOLD:
        if d <= band + s3:
            a[_TDEV] = 0.0
            a[_NORM] = N + (n - N) * (dt / GUARD_NORM_TAU if dt < GUARD_NORM_TAU else 1.0)
            return 0
        a[_TDEV] += dt
        if a[_TDEV] < GUARD_DEPART_HOLD:
            return 0
        if not a[_KEEP] > 0.0:         # the episode begins: the pair to return to
            guard_keep(a, vb)
    elif d <= band or a[_TDEV] >= GUARD_MAX:
        if d > band:
            a[_NORM] = n
        a[_TDEV] = 0.0
        return 0
    else:
        a[_TDEV] += dt
    v = d * d / 3.0
    for i in (0, 4, 8):
        if a[B + i] < v:
            a[B + i] = v
    return _MAG_DISTURBED


def guard_onset(a, mx, my, mz, dm2, dt, w2):
    """The gate's first rejection of an episode: whether the raw sample jumped from the one before
    (``dm2`` its squared change, 0 without one) beyond ``GUARD_STEADY`` plus twice its turn."""
    j = GUARD_STEADY + 2.0 * math.sqrt(w2 * (mx * mx + my * my + mz * mz)) * dt
    a[_JUMP] = 1.0 if dm2 > j * j else 0.0


def guard_keep(a, vb):
    """Keep the field state and the bias estimate (and ``vb`` = tr B) as the pair to return to
    for :data:`GUARD_MAX` s (:func:`guard_return`)."""
    for i in range(3):
        a[_MOLD + i], a[_BOLD + i] = a[i], a[3 + i]
    a[_VBOLD], a[_KEEP], a[_TRET] = vb, GUARD_MAX, 0.0


def guard_tolerance(a) -> float:
    """µT: how far a raw sample less the kept bias may be from the kept field and still fit it:
    ``GUARD_STEADY`` plus the turn :data:`GUARD_DRIFT` × its age could have given the kept field."""
    m0, m1, m2 = a[_MOLD], a[_MOLD + 1], a[_MOLD + 2]
    return GUARD_STEADY + GUARD_DRIFT * (GUARD_MAX - a[_KEEP]) * math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)


def guard_return(a, mx, my, mz, dt, B) -> bool:
    r"""While a kept pair (:func:`guard_keep`) is young enough and no probation runs (a failed one
    puts the bias back itself): whether the disturbance is gone and what the bias filter learned
    during it was the disturbance.  Two tests, either suffices:

    * **the Earth field** (in a departure episode, :func:`guard_norm`): with the last consistent
      bias :math:`b_c` (:func:`guard_consistent`), :math:`u = \tilde m - b_c` is an Earth field:
      of the learned norm N, :math:`||u| - N| \le` ``GUARD_DEPART`` N, and fixed in the world,
      within ``GUARD_STEADY`` µT of where it was when that began (turned with the gyro since), for
      :data:`GUARD_RETURN_HOLD` s and until the body has turned enough to tell: by 60°
      (:data:`GUARD_RETURN_COS`, the angle of the gyro's rotation since) and until
      :math:`e = b_m - b_c` of then, turned with the gyro, is 2 ``GUARD_STEADY`` from itself
      unturned.  Had the hard iron changed by e (the estimate right), u would have stayed e
      turned minus e away from the world-fixed field: twice what the test allows.  The estimate
      must be more than ``GUARD_STEADY`` from :math:`b_c`.  An open B fits every sample (the
      estimate follows a field of the world around the body), so the norm test of the estimate
      cannot end such an episode; :math:`b_c` is the bias from before the disturbance began to be
      learned;
    * **the kept field**: the raw sample m̃ fits the kept pair,
      :math:`|\tilde m - b_{kept} - m_{kept}| \le` :func:`guard_tolerance`, while it does not fit
      the estimate, :math:`|\tilde m - m - b_m| >` ``GUARD_STEADY``, and the bias estimate has
      moved from the kept one by more than ``GUARD_STEADY`` (a filter that tracks a slow change
      fits every sample).

    Then the bias estimate is that bias again, B = max(tr B then, tol²)/3 I (tol
    :func:`guard_tolerance`: the test vouches for it only within it; a residual of the
    disturbance is learned, not hidden), no cross-covariance, and every episode is over; the
    caller re-anchors the field state on the sample.  ``B`` the offset of the bias block."""
    k = a[_KEEP]
    a[_KEEP] = k - dt if k > dt else 0.0
    if a[_PROB] > 0.0:
        return False                   # a wrong sign fits the kept field as its axis crosses zero
    tol = guard_tolerance(a)
    N = a[_NORM]
    e0, e1, e2 = a[3] - a[_BCON], a[4] - a[_BCON + 1], a[5] - a[_BCON + 2]
    c0, c1, c2 = mx - a[_BCON], my - a[_BCON + 1], mz - a[_BCON + 2]
    if (a[_TDEV] >= GUARD_DEPART_HOLD and N > 0.0 and e0 * e0 + e1 * e1 + e2 * e2 > GUARD_STEADY * GUARD_STEADY
            and abs(math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - N) <= GUARD_DEPART * N):
        d0, d1, d2 = c0 - a[_UREF], c1 - a[_UREF + 1], c2 - a[_UREF + 2]
        if a[_TRET] == 0.0 or d0 * d0 + d1 * d1 + d2 * d2 > GUARD_STEADY * GUARD_STEADY:
            a[_UREF], a[_UREF + 1], a[_UREF + 2], a[_TRET] = c0, c1, c2, 0.0
            a[_ETURN], a[_ETURN + 1], a[_ETURN + 2] = e0, e1, e2
            a[_EREF], a[_EREF + 1], a[_EREF + 2] = e0, e1, e2
            for i in range(9):
                a[_CROT + i] = 1.0 if i % 4 == 0 else 0.0
        a[_TRET] += dt
        s0, s1, s2 = a[_ETURN] - a[_EREF], a[_ETURN + 1] - a[_EREF + 1], a[_ETURN + 2] - a[_EREF + 2]
        if (a[_TRET] >= GUARD_RETURN_HOLD and s0 * s0 + s1 * s1 + s2 * s2 >= 4.0 * GUARD_STEADY * GUARD_STEADY
                and a[_CROT] + a[_CROT + 4] + a[_CROT + 8] <= 1.0 + 2.0 * GUARD_RETURN_COS):
            _guard_back(a, a[_BCON], a[_BCON + 1], a[_BCON + 2], a[_VBCON], tol, B)
            return True
    else:
        a[_TRET] = 0.0
    v0, v1, v2 = mx - a[0] - a[3], my - a[1] - a[4], mz - a[2] - a[5]
    if v0 * v0 + v1 * v1 + v2 * v2 <= GUARD_STEADY * GUARD_STEADY:
        return False                   # the estimate fits the sample: nothing to return from
    e0, e1, e2 = a[3] - a[_BOLD], a[4] - a[_BOLD + 1], a[5] - a[_BOLD + 2]
    if e0 * e0 + e1 * e1 + e2 * e2 <= GUARD_STEADY * GUARD_STEADY:
        return False
    d0, d1, d2 = mx - a[_BOLD] - a[_MOLD], my - a[_BOLD + 1] - a[_MOLD + 1], mz - a[_BOLD + 2] - a[_MOLD + 2]
    if d0 * d0 + d1 * d1 + d2 * d2 > tol * tol:
        return False
    _guard_back(a, a[_BOLD], a[_BOLD + 1], a[_BOLD + 2], a[_VBOLD], tol, B)
    return True


def _guard_back(a, bx, by, bz, vb, tol, B):
    """:func:`guard_return`'s return to the bias (bx, by, bz) with tr B = ``vb`` then."""
    a[3], a[4], a[5] = bx, by, bz
    v = vb / 3.0
    if v < tol * tol / 3.0:            # the test vouches for the bias only within its tolerance
        v = tol * tol / 3.0
    for i in range(9):
        a[B + i] = v if i % 4 == 0 else 0.0
    a[_SUS] = a[_TDEV] = a[_KEEP] = a[_TRET] = 0.0


def guard_turn(a, f):
    """The kept field (:func:`guard_keep`), turned as the field state is by the prediction: by
    Φ11 = ``f`` (row-major 9-tuple); only while it is kept or a probation reads it.  So is the
    references of :func:`guard_return`'s Earth-field test while that runs."""
    if a[_TRET] > 0.0:
        _turn(a, _UREF, f)
        _turn(a, _ETURN, f)
        for j in range(3):             # the rotation since: f times it, a column at a time
            _turn(a, _CROT + 3 * j, f)
    if a[_KEEP] > 0.0 or a[_PROB] > 0.0:
        _turn(a, _MOLD, f)


def _turn(a, o, f):
    """a[o:o+3] <- f a[o:o+3] (``f`` row-major 9-tuple)."""
    m0, m1, m2 = a[o], a[o + 1], a[o + 2]
    a[o] = f[0] * m0 + f[1] * m1 + f[2] * m2
    a[o + 1] = f[3] * m0 + f[4] * m1 + f[5] * m2
    a[o + 2] = f[6] * m0 + f[7] * m1 + f[8] * m2


def guard_probation(a) -> bool:
    """Whether a re-anchor of the bias filter is still on probation (:data:`GUARD_PROBATION`)."""
    return a[_PROB] > 0.0


def guard_timeout(a, p, v0, v1, v2, mx, my, mz, dt, w2, vb):
    """The gate has rejected for longer than its timeout; ``(v0, v1, v2)`` the innovation ν of the raw
    sample (mx, my, mz), ``w2`` the squared rate of the step, ``vb`` the trace of the bias
    covariance B (:func:`~fieldahrs.magbias.bias_variance`).  Returns what :func:`bias_update` does:
    0 re-anchor the field state (case 1 and the episode's end), 1 reject (suspicious), 2 take ν as
    the new hard iron (case 3, :func:`guard_learn`), 3 go back to the estimate before the last
    learned change (:func:`guard_restore`)."""
    if not p[_MGN] > 0.0:
        return 0
    if a[_HAS_PREV] != 0.0:
        e0, e1, e2 = v0 + a[3] - a[_BPREV], v1 + a[4] - a[_BPREV + 1], v2 + a[5] - a[_BPREV + 2]
        if e0 * e0 + e1 * e1 + e2 * e2 <= GUARD_STEADY * GUARD_STEADY:
            a[_SUS] = 0.0
            return 3
    if a[_SUS] == 0.0:
        bx, by, bz = mx - a[3], my - a[4], mz - a[5]
        n = math.sqrt(bx * bx + by * by + bz * bz)
        # the tolerance allows for the bias estimate's own uncertainty, 3 sqrt(tr B): a bias not
        # yet learned cannot tell a disturbance from a field state gone wrong
        off = abs(n - p[_MGN]) > GUARD_NORM * p[_MGN] + 3.0 * math.sqrt(vb)
        if not (off and a[_JUMP] != 0.0) and a[_PROB] == 0.0:
            a[_PROB] = GUARD_PROBATION
            guard_keep(a, vb)
            return 0
        if a[_PROB] > 0.0:
            # the re-anchor did not help: what the bias filter learned since is forgotten (its
            # samples disagreed with the gyro), the bias estimate back to the one of then
            d0, d1, d2 = a[3] - a[_BOLD], a[4] - a[_BOLD + 1], a[5] - a[_BOLD + 2]
            a[3], a[4], a[5] = a[_BOLD], a[_BOLD + 1], a[_BOLD + 2]
            v0, v1, v2 = v0 + d0, v1 + d1, v2 + d2
        a[_SUS], a[_STIME] = 1.0, 0.0
        a[_DREF], a[_DREF + 1], a[_DREF + 2] = v0, v1, v2
        a[_TWIN] = a[_WTURN] = 0.0
        return 1
    if a[_PROB] > 0.0:
        # an episode within a probation: the sample back on the field from before the re-anchor
        d0, d1, d2 = mx - a[3] - a[_MOLD], my - a[4] - a[_MOLD + 1], mz - a[5] - a[_MOLD + 2]
        if d0 * d0 + d1 * d1 + d2 * d2 <= GUARD_STEADY * GUARD_STEADY:
            a[_SUS], a[_PROB] = 0.0, GUARD_PROBATION
            return 0
    a[_STIME] += dt
    d0, d1, d2 = v0 - a[_DREF], v1 - a[_DREF + 1], v2 - a[_DREF + 2]
    if d0 * d0 + d1 * d1 + d2 * d2 <= GUARD_STEADY * GUARD_STEADY:
        a[_TWIN] += dt
        a[_WTURN] += math.sqrt(w2) * dt
    else:
        a[_DREF], a[_DREF + 1], a[_DREF + 2] = v0, v1, v2
        a[_TWIN] = a[_WTURN] = 0.0
    if a[_TWIN] >= GUARD_LEARN and a[_WTURN] >= GUARD_TURN:
        a[_SUS] = 0.0
        return 2
    if a[_STIME] >= GUARD_MAX:
        a[_SUS] = 0.0
        return 0
    return 1


def guard_learn(a, r, v0, v1, v2, A, B, C):
    """Case 3: the steady innovation ν becomes part of the hard iron, :math:`b_m \\leftarrow b_m + \\nu`,
    :math:`B \\leftarrow A + rI`, :math:`C \\leftarrow -A`; the estimate and B before it are kept for
    :func:`guard_restore`.  ``A``, ``B``, ``C`` the offsets of the field, bias and cross blocks."""
    a[_HAS_PREV] = 1.0
    a[_BPREV], a[_BPREV + 1], a[_BPREV + 2] = a[3], a[4], a[5]
    for i in range(9):
        a[_BBPREV + i] = a[B + i]
    a[3], a[4], a[5] = a[3] + v0, a[4] + v1, a[5] + v2
    for i in range(9):
        a[B + i] = a[A + i] + (r if i % 4 == 0 else 0.0)
        a[C + i] = -a[A + i]


def guard_restore(a, B, C):
    """The learned change undone: the estimate and B from before it, no cross-covariance."""
    a[_HAS_PREV] = 0.0
    a[3], a[4], a[5] = a[_BPREV], a[_BPREV + 1], a[_BPREV + 2]
    for i in range(9):
        a[B + i] = a[_BBPREV + i]
        a[C + i] = 0.0
