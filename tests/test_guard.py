"""The hard-iron guard (fieldahrs.guard): hand-computed decisions and covariances, the campaign's
faults it is for (a magnet on the body learned and unlearned, a wrong sign kept out, a gyro glitch
recovered), the C kernel's floats equal to the interpreted ones on them, and nothing changed where
it must not act (no reference norm, gate=False)."""
import math
import sys
import pathlib

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import guard as G
from fieldahrs.magbias import BIAS_PARAM_SIZE, BIAS_STATE_SIZE, _A, _B, _C, MagBiasKF
from fieldahrs.studies import campaign as C

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from test_native import assert_identical  # noqa: E402
from test_native_fmq import assert_identical as assert_identical_fmq  # noqa: E402
from _campaign import campaign_run as _campaign_run  # noqa: E402

HI_CHANGED, MAG_GATED, REANCHOR = 2097152, 32768, 65536


def _vectors(mg=50.0):
    a, p = [0.0] * BIAS_STATE_SIZE, [0.0] * BIAS_PARAM_SIZE
    a[3], a[4], a[5] = 6.0, -4.0, 9.0                # the bias estimate
    a[G._JUMP] = 1.0                                 # the raw field jumped as the rejection began
    G.guard_params(p, mg)
    return a, p


def test_timeout_with_an_earth_field_reanchors_and_opens_probation():
    """|m̃ - b| = 50 µT = |m_g|: the field state is what is wrong (0), and a probation begins."""
    a, p = _vectors()
    assert G.guard_timeout(a, p, 1.0, 2.0, 3.0, 6.0 + 30.0, -4.0 + 40.0, 9.0, 0.01, 0.0, 0.0) == 0
    assert a[G._PROB] == G.GUARD_PROBATION and a[G._SUS] == 0.0
    # a second lasting rejection within the probation is a disturbance whatever the norm
    assert G.guard_timeout(a, p, 1.0, 2.0, 3.0, 6.0 + 30.0, -4.0 + 40.0, 9.0, 0.01, 0.0, 0.0) == 1
    # the probation runs down with accepted samples only, to exactly zero
    G.guard_accept(a, 4.0)
    assert a[G._PROB] == G.GUARD_PROBATION - 4.0 and a[G._SUS] == 0.0 and G.guard_probation(a)
    G.guard_accept(a, 100.0)
    assert a[G._PROB] == 0.0 and not G.guard_probation(a)


@pytest.mark.parametrize("norm,expect", [(50.0 * 1.0999, 0), (50.0 * 1.1001, 1), (50.0 * 0.8, 1)])
def test_norm_threshold_is_ten_percent_of_the_reference(norm, expect):
    a, p = _vectors()
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0 + norm, -4.0, 9.0, 0.01, 0.0, 0.0) == expect


def test_onset_jump_by_hand_and_no_jump_reanchors():
    """The onset test: a raw change beyond 3 µT + 2|ω||m̃|Δt is a jump (50 µT, ω = 1 rad/s, Δt = 0.01 s:
    bound 4 µT); a field far off |m_g| without a jump (a glitch under a bias not yet learned) is
    re-anchored."""
    a, p = _vectors()
    G.guard_onset(a, 30.0, 40.0, 0.0, 3.99 ** 2, 0.01, 1.0)
    assert a[G._JUMP] == 0.0
    G.guard_onset(a, 30.0, 40.0, 0.0, 4.01 ** 2, 0.01, 1.0)
    assert a[G._JUMP] == 1.0
    a[G._JUMP] = 0.0
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0 + 80.0, -4.0, 9.0, 0.01, 0.0, 0.0) == 0


def test_steady_body_offset_is_learned_after_ten_seconds_and_thirty_degrees():
    """A steady ν while the body turns at 0.1 rad/s: suspicious until 10 s and 0.5236 rad (5.24 s of
    turn) have both passed, then learned (2); a ν that jumps by more than 3 µT starts again."""
    a, p = _vectors()
    nu, raw = (20.0, 0.0, 0.0), (6.0 + 80.0, -4.0, 9.0)           # |raw - b| = 80: far off 50
    assert G.guard_timeout(a, p, *nu, *raw, 0.01, 0.01, 0.0) == 1
    t, n = 0.0, 0                      # the steps until the summed 0.01 s reach 10 s (1001 in floats)
    while not t >= G.GUARD_LEARN:
        t, n = t + 0.01, n + 1
    decisions = [G.guard_timeout(a, p, *nu, *raw, 0.01, 0.01, 0.0) for _ in range(n - 1)]
    assert set(decisions) == {1}                                   # not yet
    assert G.guard_timeout(a, p, *nu, *raw, 0.01, 0.01, 0.0) == 2       # 10 s (turn 1.0 rad)
    a, p = _vectors()
    G.guard_timeout(a, p, *nu, *raw, 0.01, 0.0, 0.0)
    for k in range(3000):                                          # no turn: never learned
        assert G.guard_timeout(a, p, *nu, *raw, 0.01, 0.0, 0.0) == 1
    a, p = _vectors()
    G.guard_timeout(a, p, *nu, *raw, 0.01, 0.01, 0.0)
    for k in range(2000):                                          # ν turning: never steady
        ang = 0.01 * k
        v = (20.0 * math.cos(ang), 20.0 * math.sin(ang), 0.0)
        assert G.guard_timeout(a, p, *v, *raw, 0.01, 0.01, 0.0) == 1


def test_learn_then_restore_by_hand():
    """b ← b + ν, B ← A + rI, C ← -A (b = m̃ - m: Cov(b) = Cov(m) + r I, Cov(m, b) = -Cov(m)), and the
    restore brings back b and B exactly with C = 0."""
    a, p = _vectors()
    rng = np.random.default_rng(4)
    M = rng.normal(size=(3, 3))
    A = M @ M.T + np.eye(3)
    Bold = np.diag([0.1, 0.2, 0.3])
    a[_A:_A + 9] = A.ravel().tolist()
    a[_B:_B + 9] = Bold.ravel().tolist()
    a[_C:_C + 9] = (0.01 * np.ones(9)).tolist()
    G.guard_learn(a, 0.25, 1.5, -2.5, 3.5, _A, _B, _C)
    assert a[3:6] == [7.5, -6.5, 12.5]
    np.testing.assert_array_equal(np.reshape(a[_B:_B + 9], (3, 3)), A + 0.25 * np.eye(3))
    np.testing.assert_array_equal(np.reshape(a[_C:_C + 9], (3, 3)), -A)
    # a raw field that fits the estimate before the change within 3 µT: restore (3)
    assert G.guard_timeout(a, p, -1.5 + 1.0, 2.5, -3.5, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0) == 3
    G.guard_restore(a, _B, _C)
    assert a[3:6] == [6.0, -4.0, 9.0]
    np.testing.assert_array_equal(np.reshape(a[_B:_B + 9], (3, 3)), Bold)
    assert a[_C:_C + 9] == [0.0] * 9


def test_a_failed_probation_forgets_its_bias_and_ends_back_on_the_kept_field():
    """The re-anchor that opens a probation keeps the field state it replaces and the bias; a
    second lasting rejection within the probation restores that bias (what the probation learned,
    here (1, 2, 1) µT, is forgotten; ν shifted by it) and is suspicious; the episode ends with a
    re-anchor and a new probation on the first sample within 3 µT of the kept field, turned."""
    a, p = _vectors()
    a[0], a[1], a[2] = 30.0, 0.0, 40.0                             # the field state before
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0 + 30.0, -4.0 + 40.0, 9.0, 0.01, 0.0, 0.0) == 0
    assert a[G._MOLD:G._MOLD + 3] == [30.0, 0.0, 40.0] and a[G._BOLD:G._BOLD + 3] == [6.0, -4.0, 9.0]
    a[3], a[4], a[5] = 7.0, -2.0, 10.0                             # learned on probation
    assert G.guard_timeout(a, p, 1.0, 2.0, 3.0, 6.0 + 30.0, -4.0, 9.0 - 40.0, 0.01, 0.0, 0.0) == 1
    assert a[3:6] == [6.0, -4.0, 9.0] and a[G._DREF:G._DREF + 3] == [2.0, 4.0, 4.0]
    G.guard_turn(a, (0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0))    # 90° about z
    assert a[G._MOLD:G._MOLD + 3] == [0.0, 30.0, 40.0]
    # 3.1 µT off the kept field: still suspicious; 2.9 µT: back, a new probation
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0, -4.0 + 33.1, 9.0 + 40.0, 0.01, 0.0, 0.0) == 1
    a[G._PROB] = 4.0
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0, -4.0 + 32.9, 9.0 + 40.0, 0.01, 0.0, 0.0) == 0
    assert a[G._SUS] == 0.0 and a[G._PROB] == G.GUARD_PROBATION


def test_a_suspicious_episode_without_probation_does_not_look_at_the_kept_field():
    """A disturbance that was never re-anchored (a norm off and a jump) ends by the gate or after
    GUARD_MAX only: a sample on the (stale) kept field does not end it."""
    a, p = _vectors()
    a[G._MOLD], a[G._MOLD + 1], a[G._MOLD + 2] = 30.0, 0.0, 40.0
    raw = (6.0 + 30.0, -4.0, 9.0 + 40.0)
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0 + 80.0, -4.0, 9.0, 0.01, 0.0, 0.0) == 1
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, *raw, 0.01, 0.0, 0.0) == 1


def test_the_kept_field_turns_as_the_field_state_does():
    """bias_predict turns the kept field by the same Φ11 as the field state, bit for bit, while it
    is kept; with nothing kept and no probation it is left alone (nobody reads it)."""
    from fieldahrs import magbias
    kf = MagBiasKF()
    a, p = kf._a, kf._p
    magbias.bias_update(a, p, 36.0, -4.0, 49.0, 0.01, 0.0, 0.0, 0.0)             # anchors
    G.guard_keep(a, 0.5)
    assert a[G._KEEP] == G.GUARD_MAX and a[G._VBOLD] == 0.5
    m0 = list(a[0:3])
    for k in range(300):
        magbias.bias_predict(a, p, True, 0.3, -0.2, 0.5 + 0.001 * k, 0.01)
    assert list(a[G._MOLD:G._MOLD + 3]) == list(a[0:3])
    assert np.linalg.norm(np.subtract(a[0:3], m0)) > 20.0                        # it did turn
    a[G._KEEP] = a[G._PROB] = 0.0
    kept = list(a[G._MOLD:G._MOLD + 3])
    magbias.bias_predict(a, p, True, 0.3, -0.2, 0.5, 0.01)
    assert list(a[G._MOLD:G._MOLD + 3]) == kept
    a[G._PROB] = 1.0                                  # a probation reads it, kept or not
    a[G._MOLD:G._MOLD + 3] = list(a[0:3])
    magbias.bias_predict(a, p, True, 0.3, -0.2, 0.5, 0.01)
    assert list(a[G._MOLD:G._MOLD + 3]) == list(a[0:3])


def test_the_kept_pair_is_returned_to_when_the_sample_fits_it_and_not_the_estimate():
    """guard_return by hand: kept field (30, 0, 40), kept bias (6, -4, 9), tr B then 0.3; the
    estimate moved to b = (16, 6, -1) with m = (30, -10, 50), m + b = (46, -4, 49).  A sample that
    fits the estimate is no return (a filter tracking a slow change), even where it fits the kept
    pair too (m = (20, -10, 50)); nor a bias within 3 µT of the kept one; nor a
    sample 3.1 µT off the kept pair at age 0.  A sample 2.9 µT off it is: the kept bias, B = 3 I
    (the fit's 3 µT tolerance squared over three axes, not the kept tr B / 3 = 0.1) with no
    off-diagonal, every episode over; a kept tr B of 30 gives B = 10 I."""
    a, p = _vectors()
    a[0], a[1], a[2] = 30.0, 0.0, 40.0
    G.guard_keep(a, 0.3)
    a[G._KEEP] = G.GUARD_MAX + 0.01                                  # age 0 after this sample's dt
    a[0], a[1], a[2], a[3], a[4], a[5] = 30.0, -10.0, 50.0, 16.0, 6.0, -1.0
    for i in range(9):
        a[_B + i] = 40.0
    a[G._SUS], a[G._TDEV] = 1.0, 3.0
    assert not G.guard_return(a, 46.0 + 2.0, -4.0, 49.0, 0.01, _B)   # fits the estimate within 3
    assert a[G._KEEP] == G.GUARD_MAX
    assert not G.guard_return(a, 36.0 + 3.1, 0.0 - 4.0, 49.0, 0.0, _B)
    a[3], a[4], a[5] = 8.0, -2.0, 9.0                                # |b - b_kept| = 2.83 <= 3
    a[0], a[1], a[2] = 38.0, -2.0, 40.0
    assert not G.guard_return(a, 36.0, -4.0, 49.0, 0.0, _B)
    a[0], a[1], a[2], a[3], a[4], a[5] = 20.0, -10.0, 50.0, 16.0, 6.0, -1.0   # m + b = the kept sum:
    assert not G.guard_return(a, 36.0, -4.0, 49.0, 0.0, _B)        # the estimate fits, no return
    a[0], a[1], a[2], a[3], a[4], a[5] = 30.0, -10.0, 50.0, 16.0, 6.0, -1.0
    assert a[3:6] == [16.0, 6.0, -1.0] and a[_B] == 40.0
    assert G.guard_return(a, 36.0 + 2.9, -4.0, 49.0, 0.0, _B)
    assert a[3:6] == [6.0, -4.0, 9.0]
    v = 3.0 * 3.0 / 3.0                 # the fit's tolerance at age 0 (3 µT), above tr B kept = 0.3
    assert [a[_B + i] for i in range(9)] == [v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, v]
    assert a[G._SUS] == a[G._TDEV] == a[G._PROB] == a[G._KEEP] == 0.0
    # a kept tr B above the tolerance's square is kept
    a[0], a[1], a[2], a[3], a[4], a[5] = 30.0, -10.0, 50.0, 16.0, 6.0, -1.0
    a[G._KEEP], a[G._VBOLD] = G.GUARD_MAX, 30.0
    assert G.guard_return(a, 36.0, -4.0, 49.0, 0.0, _B)
    assert [a[_B + i] for i in (0, 4, 8)] == [10.0, 10.0, 10.0]


def test_the_tolerance_grows_with_the_kept_fields_age_by_the_gyros_drift():
    """GUARD_STEADY + GUARD_DRIFT · age · |m_kept|: 3 µT at once, 3 + 8.7266e-4 · 40 · 50 = 4.745 µT
    after 40 s (0.05 °/s over 40 s turns a 50 µT field by 1.745 µT)."""
    a, p = _vectors()
    a[0], a[1], a[2] = 30.0, 0.0, 40.0
    G.guard_keep(a, 0.0)
    assert G.guard_tolerance(a) == G.GUARD_STEADY
    a[G._KEEP] = G.GUARD_MAX - 40.0
    assert G.guard_tolerance(a) == pytest.approx(3.0 + math.radians(0.05) * 40.0 * 50.0, rel=1e-12)
    assert G.GUARD_DRIFT == pytest.approx(math.radians(0.05), rel=1e-15)


def test_a_departure_episode_keeps_the_pair_it_began_from_unless_one_is_kept():
    """The norm test's episode keeps (m, b, tr B) as it begins, for GUARD_MAX s; a pair kept
    already (a re-anchor's, older and from before the disagreement) is not overwritten."""
    a, p = _vectors()
    a[G._NORM] = 50.0
    a[0], a[1], a[2] = 30.0, 0.0, 40.0
    far = (6.0 + 54.0, -4.0, 9.0)
    for _ in range(100):
        G.guard_norm(a, p, *far, 0.01, 0.01, _B)
    assert a[G._KEEP] == G.GUARD_MAX and a[G._VBOLD] == 0.01
    assert a[G._MOLD:G._MOLD + 3] == [30.0, 0.0, 40.0] and a[G._BOLD:G._BOLD + 3] == [6.0, -4.0, 9.0]
    b, _ = _vectors()
    b[G._NORM] = 50.0
    b[G._MOLD:G._MOLD + 3] = [1.0, 2.0, 3.0]
    b[G._KEEP] = 12.0
    for _ in range(100):
        G.guard_norm(b, p, *far, 0.01, 0.01, _B)
    assert b[G._KEEP] == 12.0 and b[G._MOLD:G._MOLD + 3] == [1.0, 2.0, 3.0]


def test_losing_track_drops_the_kept_pair_and_the_probation():
    """A gap: the kept field cannot be turned through it, so it is no longer one to return to."""
    from fieldahrs import magbias
    kf = MagBiasKF()
    a = kf._a
    a[G._KEEP], a[G._PROB], a[G._SUS] = 30.0, 5.0, 1.0
    magbias.bias_lose_track(a)
    assert a[G._KEEP] == a[G._PROB] == a[G._SUS] == 0.0


def test_without_a_reference_norm_a_timeout_reanchors_as_before():
    """MagBiasKF on its own has no |m_g|: the guard is off, the lasting rejection re-anchors."""
    a, p = _vectors(mg=0.0)
    assert G.guard_timeout(a, p, 20.0, 0.0, 0.0, 500.0, 0.0, 0.0, 0.01, 1.0, 0.0) == 0
    kf = MagBiasKF()
    sts = 0
    for k in range(1000):
        t = 0.01 * k
        g = (0.0, 0.0, 0.5)
        m = np.array([30.0 * math.cos(0.5 * t), -30.0 * math.sin(0.5 * t), 40.0]) + (6.0, -4.0, 9.0)
        if k >= 500:
            m = m + (60.0, 0.0, 0.0)
        kf.step(g, m, 0.01)
        sts |= kf.gate_status
    assert sts & REANCHOR and not sts & HI_CHANGED


# ----------------------------------------------------------------- the campaign's faults, end to end



@pytest.mark.parametrize("method", ["FM+bias", "FMQ"])
def test_body_magnet_is_learned_and_unlearned(method):
    """+50 µT along (2,-1,2)/3 for 20 s: the §3.2 estimate moves by the magnet (within 1.5 µT) while
    it is on and comes back to within 0.5 µT of where it was once it is off; the attitude stays
    within 5°, nothing silent."""
    x = _campaign_run("body_magnet", method)
    r, k0, k1 = x["r"], x["k0"], x["k_end"]
    before = r.mag_bias[k0 - 1]
    magnet = 50.0 * np.array(x["kw"]["direction"])
    np.testing.assert_allclose(r.mag_bias[k1 - 100], before + magnet, atol=1.5)
    np.testing.assert_allclose(r.mag_bias[k1 + 1000], before, atol=0.5)
    assert np.count_nonzero(np.asarray(r.status[k0:]) & HI_CHANGED) == 2     # learned, undone
    assert x["err"][k0:].max() < 5.0
    assert C.silent_share(x["err"], x["sigma"], r.status, k0) < 0.01


#: a body magnet (33.7 µT, 25.6 s) whose norm at the gate's timeout is within 10 % of |m_g|: the
#: timeout re-anchors and the norm test then opens B (the campaign's draw with seed 3)
LONG_MAGNET = dict(start=60.0, seed=3)


@pytest.mark.parametrize("method", ["FM+bias", "FMQ"])
def test_a_magnet_the_bias_filter_chased_is_forgotten_when_it_goes(method):
    """33.7 µT for 25.6 s (seed 3's draw): the re-anchor keeps the pair from before; while the magnet is on, the
    opened bias filter chases it (more than 5 µT away from the kept bias); the first samples
    after it is removed fit the kept pair, not the estimate: the kept bias is back (within 0.5 µT
    of the one before the fault, 1 s after), no episode left, back below 3° within 20 s (before:
    FM 102 s, FMQ 105 s, with the bias 10-20 µT off for 100 s), nothing silent."""
    x = _campaign_run("body_magnet", method, **LONG_MAGNET)
    r, k0, k1 = x["r"], x["k0"], x["k_end"]
    b = np.asarray(r.mag_bias)
    assert np.abs(b[k0:k1] - b[k0 - 1]).max(axis=1).max() > 5.0
    np.testing.assert_allclose(b[k1 + 100], b[k0 - 1], atol=0.5)
    returned = np.flatnonzero(np.asarray(r.status[k1:k1 + 100]) & HI_CHANGED)
    assert len(returned) == 1
    back = C.back_after(x["err"], k1, C.RATE)
    assert back is not None and back <= 20.0
    assert C.silent_share(x["err"], x["sigma"], r.status, k0) < 0.01


#: a magnet near the path that the norm test sees, 27.7 µT for 11.4 s from 47.0 s (the campaign's
#: draw with seed 4): the departure opens B and the bias filter chases the field of the world
WORLD_MAGNET = dict(start=60.0, seed=4)


@pytest.mark.parametrize("method", ["FM+bias", "FMQ"])
def test_a_world_magnet_the_bias_filter_chased_is_forgotten_when_it_goes(method):
    """While the magnet is near, the opened bias filter follows it around the body (more than
    10 µT from the bias before); within 12 s of its end (8.7 s: the body must turn by 60°) the raw
    field less the last consistent bias is an Earth field again and that bias is back (within 1 µT of the one before the
    fault, 1 s after; 0.1-0.6 µT), once; back below 3° within 20 s, nothing silent.  Before: the open
    filter fitted every sample, the episode ran its 60 s and FMQ was back after 127 s."""
    x = _campaign_run("world_magnet", method, **WORLD_MAGNET)
    r, k0, k1 = x["r"], x["k0"], x["k_end"]
    b = np.asarray(r.mag_bias)
    assert np.abs(b[k0:k1] - b[k0 - 1]).max(axis=1).max() > 10.0
    returned = np.flatnonzero(np.asarray(r.status[k0:]) & HI_CHANGED)
    assert len(returned) == 1 and k1 <= k0 + returned[0] <= k1 + 1200, returned
    np.testing.assert_allclose(b[k0 + returned[0] + 100], b[k0 - 1], atol=1.0)
    back = C.back_after(x["err"], k1, C.RATE)
    assert back is not None and back <= 20.0
    assert C.silent_share(x["err"], x["sigma"], r.status, k0) < 0.01


def _earth_state():
    """A departure episode with a kept pair (its bias (7, -3, 8): taken as the departure began,
    after part of the disturbance was learned), the learned norm 50 µT, the last consistent bias
    (6, -4, 9) with tr B 0.3, the estimate (16, 6, -1): e = (10, 10, -10) from it, B = 40 I."""
    a, p = _vectors()
    G.guard_keep(a, 0.3)
    a[G._BOLD], a[G._BOLD + 1], a[G._BOLD + 2] = 7.0, -3.0, 8.0
    a[G._NORM], a[G._TDEV] = 50.0, 2.0
    a[G._BCON], a[G._BCON + 1], a[G._BCON + 2], a[G._VBCON] = 6.0, -4.0, 9.0, 0.3
    a[0], a[1], a[2], a[3], a[4], a[5] = 30.0, -10.0, 50.0, 16.0, 6.0, -1.0
    for i in range(9):
        a[_B + i] = 40.0 if i % 4 == 0 else 0.0
    return a


def _rz(t):
    c, s_ = math.cos(t), math.sin(t)
    return (c, -s_, 0.0, s_, c, 0.0, 0.0, 0.0, 1.0)


def _earth_run(a, u0, alpha, n, dt=0.1):
    """n samples of a body turning by ``alpha`` rad about z a sample (guard_turn, then
    guard_return with m̃ = b_con + u, u the world-fixed u0 turned with the body); the sample at
    which it returned (None)."""
    f = _rz(alpha)
    u = list(u0)
    for k in range(n):
        if k:
            G.guard_turn(a, f)
            u = [f[0] * u[0] + f[1] * u[1], f[3] * u[0] + f[4] * u[1], u[2]]
        if G.guard_return(a, 6.0 + u[0], -4.0 + u[1], 9.0 + u[2], dt, _B):
            return k
    return None


def test_the_consistent_bias_is_returned_to_once_the_field_less_it_is_an_earth_field():
    """u = m̃ - b_c = (30, 0, 40), |u| = 50 = N, fixed in the world while the body turns 0.01 rad
    a sample about z.  The change the estimate claims, e = (10, 10, -10), turned by θ is
    2 |e_xy| sin(θ/2) = 28.28 sin(θ/2) from itself: 6 µT at θ = 0.4275 rad, after 43 turns; the
    3 s hold is over after 30 samples; the body has turned by 60° (1.0472 rad) after 105 turns:
    back at the 106th sample, not before, with the consistent bias (not the kept one),
    B = max(0.3, 3²)/3 I = 3 I, every episode over.  Turning 0.05 rad a sample (60° after 21
    turns), the 3 s hold decides: back at the 30th or 31st sample (0.1 s steps summed to 3 s)."""
    a = _earth_state()
    assert _earth_run(a, (30.0, 0.0, 40.0), 0.01, 105) is None and a[3:6] == [16.0, 6.0, -1.0]
    a = _earth_state()
    assert _earth_run(a, (30.0, 0.0, 40.0), 0.01, 150) == 105
    assert a[3:6] == [6.0, -4.0, 9.0]
    assert [a[_B + i] for i in range(9)] == [3.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 3.0]
    assert a[G._TDEV] == a[G._KEEP] == a[G._TRET] == a[G._SUS] == 0.0
    a = _earth_state()
    assert _earth_run(a, (30.0, 0.0, 40.0), 0.05, 60) in (29, 30)


def test_no_return_without_the_earth_norm_a_turn_or_a_world_fixed_field():
    """Never back: u 53.2 µT long (3.2 µT, more than 6 % of N, off); a body that does not turn,
    however long u holds; a u that turns with the body (a hard iron changed by e: u = R^T h + e
    stays the same in the body frame), whose turned reference leaves it by more than 3 µT."""
    a = _earth_state()
    assert _earth_run(a, (31.92, 0.0, 42.56), 0.02, 100) is None and a[G._TRET] == 0.0
    a = _earth_state()
    assert _earth_run(a, (30.0, 0.0, 40.0), 0.0, 100) is None and a[G._TRET] > 9.0
    a = _earth_state()
    for _ in range(100):
        G.guard_turn(a, _rz(0.02))
        assert not G.guard_return(a, 36.0, -4.0, 49.0, 0.1, _B)
    assert a[3:6] == [16.0, 6.0, -1.0] and a[G._TRET] < 3.0


def test_a_field_less_the_consistent_bias_that_moves_in_the_world_starts_the_hold_again():
    """u must stay within 3 µT of where it was when the hold began (turned with the gyro, here
    not at all): a step of u by 4.1 µT, still of the norm, restarts the hold, its references
    taken again; by 2.7 µT it does not."""
    a = _earth_state()
    for _ in range(20):
        assert not G.guard_return(a, 36.0, -4.0, 49.0, 0.1, _B)
    assert a[G._TRET] == pytest.approx(2.0)
    assert not G.guard_return(a, 6.0 + 32.0, -4.0 + 1.0, 9.0 + 38.4, 0.1, _B)   # |u| 50.0, 2.7 µT away
    assert a[G._TRET] == pytest.approx(2.1)
    u = (26.74, 0.0, 42.68)                                   # |u| = 50.36, 4.1 µT from (30, 0, 40)
    G.guard_turn(a, _rz(0.5))
    assert a[G._ETURN:G._ETURN + 3] != a[G._EREF:G._EREF + 3]
    assert not G.guard_return(a, 6.0 + u[0], -4.0, 9.0 + u[2], 0.1, _B)
    assert a[G._TRET] == pytest.approx(0.1) and a[G._UREF:G._UREF + 3] == pytest.approx([u[0], 0.0, u[2]])
    assert a[G._ETURN:G._ETURN + 3] == a[G._EREF:G._EREF + 3] == [10.0, 10.0, -10.0]


def test_a_sample_that_is_not_an_earth_field_ends_the_hold():
    """2 s into the hold, one sample 3.2 µT longer than N: the hold is over (its clock at 0), and
    the next Earth-field sample starts it again from one step."""
    a = _earth_state()
    for _ in range(20):
        assert not G.guard_return(a, 36.0, -4.0, 49.0, 0.1, _B)
    assert a[G._TRET] == pytest.approx(2.0)
    assert not G.guard_return(a, 6.0 + 31.92, -4.0, 9.0 + 42.56, 0.1, _B)
    assert a[G._TRET] == 0.0
    assert not G.guard_return(a, 36.0, -4.0, 49.0, 0.1, _B)
    assert a[G._TRET] == pytest.approx(0.1)


def test_a_new_kept_pair_and_a_lost_track_start_the_hold_afresh():
    """A hold left over from an earlier episode (2.5 s) does not count toward the next one: a new
    kept pair (guard_keep) and a lost track (guard_lose_track) both set its clock to 0."""
    for reset in (lambda a: G.guard_keep(a, 0.3), G.guard_lose_track):
        a = _earth_state()
        a[G._TRET] = 2.5
        reset(a)
        assert a[G._TRET] == 0.0


def test_no_earth_field_return_outside_a_departure_or_near_the_consistent_bias():
    a = _earth_state()
    a[G._TDEV] = 0.5                                          # not (yet) a departure episode
    assert _earth_run(a, (30.0, 0.0, 40.0), 0.05, 100) is None and a[G._TRET] == 0.0
    a = _earth_state()
    a[3], a[4], a[5] = 8.0, -2.0, 9.0                           # 2.8 µT from the consistent bias
    a[0], a[1], a[2] = 28.0, -2.0, 40.0
    assert _earth_run(a, (30.0, 0.0, 40.0), 0.05, 100) is None and a[3:6] == [8.0, -2.0, 9.0]


def test_the_consistent_pair_is_taken_only_from_a_consistent_sample_outside_every_episode():
    """|ν|² ≤ 4 r (r = 0.25: 1 µT²) with no departure, suspicion or probation: the bias and tr B;
    otherwise what was there stays."""
    a, _ = _vectors()
    G.guard_consistent(a, 1.0, 0.25, 0.3)
    assert a[G._BCON:G._BCON + 3] == [6.0, -4.0, 9.0] and a[G._VBCON] == 0.3
    a[3] = 7.0
    for slot, v, nu2 in ((None, 0.0, 1.01), (G._TDEV, 0.01, 0.5), (G._SUS, 1.0, 0.5), (G._PROB, 1.0, 0.5)):
        if slot is not None:
            a[slot] = v
        G.guard_consistent(a, nu2, 0.25, 9.0)
        assert a[G._BCON] == 6.0 and a[G._VBCON] == 0.3, slot
        if slot is not None:
            a[slot] = 0.0
    G.guard_consistent(a, 0.5, 0.25, 9.0)
    assert a[G._BCON] == 7.0 and a[G._VBCON] == 9.0


def test_the_earth_field_references_turn_only_while_its_hold_runs():
    a, _ = _vectors()
    a[G._UREF], a[G._UREF + 1], a[G._UREF + 2] = 1.0, 2.0, 3.0
    a[G._ETURN], a[G._ETURN + 1], a[G._ETURN + 2] = 4.0, 5.0, 6.0
    a[G._EREF] = 7.0
    f = (0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)           # 90° about z
    G.guard_turn(a, f)
    assert a[G._UREF:G._UREF + 3] == [1.0, 2.0, 3.0] and a[G._ETURN:G._ETURN + 3] == [4.0, 5.0, 6.0]
    a[G._TRET] = 0.5
    G.guard_turn(a, f)
    assert a[G._UREF:G._UREF + 3] == [-2.0, 1.0, 3.0] and a[G._ETURN:G._ETURN + 3] == [-5.0, 4.0, 6.0]
    assert a[G._EREF] == 7.0


@pytest.mark.parametrize("method", ["FM+bias", "FMQ"])
def test_wrong_sign_is_kept_out(method):
    """One magnetometer axis with the wrong sign for 30 s keeps the same norm: the probation after
    the first re-anchor finds it out; below 15°, at most 1 % silent (before: FM 180°, 35 %).  The
    bias the probation learned from the wrong sign is forgotten (within 1 µT of the one before the
    fault 1 s after it, 1.8 µT off without), and the episode ends when the field is back on the one
    from before the fault, turned with the gyro: back below 3° within 20 s (before: 39 s, 38 s,
    GUARD_MAX)."""
    x = _campaign_run("mag_sign_flip", method, start=60.0, after=90.0)
    assert x["err"][x["k0"]:].max() < 15.0
    assert C.silent_share(x["err"], x["sigma"], x["r"].status, x["k0"]) < 0.01
    back = C.back_after(x["err"], x["k_end"], C.RATE)
    assert back is not None and back <= 20.0
    b = np.asarray(x["r"].mag_bias)
    assert np.abs(b[x["k_end"] + 100] - b[x["k0"] - 1]).max() < 1.0


def test_fmq_says_how_wrong_it_is_while_it_learns_a_gyro_bias_step():
    """+1 °/s on z from 30 s: FMQ is up to 7° off for a minute while it learns it.  Its std covers
    that (the low-passed innovations, fmq.fmq_stds): nothing silent, σ four times its clean value
    where the error is over 5°, and back within twice it once the bias is learned."""
    x = _campaign_run("gyro_bias_step", "FMQ", after=150.0)
    err, sig, k0 = x["err"], x["sigma"], x["k0"]
    assert err[k0:].max() > 5.0                                  # the fault did what it says
    assert C.silent_share(err, sig, x["r"].status, k0) < 0.01
    clean = np.median(sig[k0 - 1000:k0])
    assert np.median(sig[err > 5.0]) > 4.0 * clean
    assert np.median(sig[-2000:]) < 2.0 * clean


def test_fmq_learns_a_gyro_bias_step_within_a_minute():
    """+1 °/s on z from 60 s: the heading lags by about 6° (bias x tau_mag), over the bias lock on
    most samples, so the bias is learned only from the samples whose noise dips under it.  The
    field's heading disagreement lasting 3 tau_mag opens the bias variances (fmq_bias_clock): back
    below 3° within a minute of the step, nothing silent; C and Python agree through the opening,
    bit for bit."""
    x = _campaign_run("gyro_bias_step", "FMQ", start=60.0, after=150.0)
    err, k0 = x["err"], x["k0"]
    assert err[k0:].max() > 5.0                                  # the fault did what it says
    back = C.back_after(err, x["k_end"], C.RATE)
    assert back is not None and back <= 60.0
    assert C.silent_share(err, x["sigma"], x["r"].status, k0) < 0.01
    if fa.native.AVAILABLE:
        n = k0 + 4500                                            # past the opening (about 40 s after the step)
        cv, _ = assert_identical_fmq({"mag_ref": fa.base.MAG_REF_EXP1}, x["g"][:n], x["a"][:n], x["m"][:n],
                                     np.full(n, x["data"].dt))
        # the z bias variance was opened (it is about 0.023 °/s squared before the step)
        assert cv[0][fa.fmq._P + 35] > math.radians(0.1) ** 2


@pytest.mark.parametrize("seed", [21, 24])
def test_fmq_learns_a_drawn_tilt_axis_gyro_bias_step_within_a_minute(seed):
    """The campaign's drawn steps of seeds 21 (1.43 °/s on y) and 24 (1.32 °/s on y): the
    accelerometer's low-passed tilt disagreement stays over the bias lock, so no sample updates the
    bias; the clock, counting the tilt disagreement as well as the field's heading, opens it: back
    within 60 s, nothing silent (the campaign's own runs, 300 s after: the noise depends on the
    length); C and Python agree through the opening, bit for bit."""
    x = _campaign_run("gyro_bias_step", "FMQ", start=60.0, after=300.0, seed=seed)
    err, k0 = x["err"], x["k0"]
    assert err[k0:].max() > 4.0                                  # the fault did what it says
    back = C.back_after(err, x["k_end"], C.RATE)
    assert back is not None and back <= 60.0, back
    assert C.silent_share(err, x["sigma"], x["r"].status, k0) < 0.01
    if fa.native.AVAILABLE:
        n = k0 + 2900                                            # just past the opening (26-28 s after the step)
        cv, _ = assert_identical_fmq({"mag_ref": fa.base.MAG_REF_EXP1}, x["g"][:n], x["a"][:n], x["m"][:n],
                                     np.full(n, x["data"].dt))
        # a horizontal bias variance was opened (about 0.023 °/s squared before the step)
        assert max(cv[0][fa.fmq._P + 7 * j] for j in (3, 4)) > math.radians(0.1) ** 2


#: a glitch about a horizontal axis: -17.4 rad/s on x for 0.134 s rolls the body by 134°
TILT_GLITCH = dict(axis=0, magnitude=-17.4, duration=0.134)


@pytest.mark.parametrize("kw", [{}, TILT_GLITCH], ids=["yaw", "roll"])
def test_fmq_is_back_within_twenty_seconds_of_a_gyro_glitch(kw):
    """20 rad/s on z for 0.1 s turns FMQ by 115°: it re-anchors on the field (before: 34 s back, 10.6 %
    silent).  -17.4 rad/s on x for 0.134 s rolls it by 134°: the field's dip, tested against the
    attitude's gravity, is implausible, so the accelerometer re-anchors the tilt (before: 53 s back
    on the campaign's seed 4, the field out until the accelerometer's rows had pulled the tilt back)."""
    x = _campaign_run("gyro_glitch", "FMQ", **kw)
    assert x["err"][x["k0"]:].max() > 90.0                   # the fault did what it says
    back = C.back_after(x["err"], x["k_end"], C.RATE)
    assert back is not None and back <= 20.0
    assert C.silent_share(x["err"], x["sigma"], x["r"].status, x["k0"]) < 0.01
    assert np.any(np.asarray(x["r"].status[x["k0"]:]) & fa.Status.DEGRADED)


@pytest.mark.skipif(not fa.native.AVAILABLE, reason="the C kernel is not built")
@pytest.mark.parametrize("name", ["body_magnet", "mag_sign_flip", "gyro_glitch", "long_magnet", "tilt_glitch",
                                  "world_magnet"])
def test_c_equals_python_through_the_guard(name):
    """Every branch of the guard (learn, restore, probation, the return to a kept pair or to the
    consistent bias, FMQ's re-anchor and opened covariance) in C and interpreted, sample by
    sample, bit for bit."""
    if name == "long_magnet":
        x = _campaign_run("body_magnet", "FM+bias", after=5.0, **LONG_MAGNET)
    elif name == "tilt_glitch":
        x = _campaign_run("gyro_glitch", "FM+bias", start=20.0, after=10.0, **TILT_GLITCH)
    elif name == "world_magnet":
        x = _campaign_run("world_magnet", "FM+bias", after=5.0, **WORLD_MAGNET)
    else:
        x = _campaign_run(name, "FM+bias", start=20.0, after=25.0)
    n = len(x["g"])
    dts = np.full(n, x["data"].dt)
    assert_identical({"bias_compensation": True, "mag_ref": fa.base.MAG_REF_EXP1}, x["g"], x["a"], x["m"], dts,
                     with_arrays=False)
    assert_identical_fmq({"mag_ref": fa.base.MAG_REF_EXP1}, x["g"], x["a"], x["m"], dts)


def test_gate_false_never_engages_the_guard():
    """The paper's filter (gate=False) on the body magnet: no gate bit, no hard-iron change."""
    x = _campaign_run("body_magnet", "FM+bias", after=20.0)
    est = fa.FM(mag_ref=fa.base.MAG_REF_EXP1, bias_compensation=True, gate=False)
    r = fa.run(est, x["g"], x["a"], x["m"], x["data"].dt)
    assert not np.bitwise_or.reduce(np.asarray(r.status)) & (MAG_GATED | REANCHOR | HI_CHANGED)


def test_an_uncertain_bias_widens_the_norm_tolerance():
    """An uncertain bias widens the norm tolerance by 3 sqrt(tr B): here 5 + 3·√12 = 15.39 µT around 50."""
    a, p = _vectors()
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0 + 65.38, -4.0, 9.0, 0.01, 0.0, 12.0) == 0
    a[G._PROB] = 0.0
    assert G.guard_timeout(a, p, 0.0, 0.0, 0.0, 6.0 + 65.40, -4.0, 9.0, 0.01, 0.0, 12.0) == 1


def test_bias_update_hands_the_guard_the_trace_of_b(monkeypatch):
    """The interpreted bias_update calls the guard with vb = tr B of its own state."""
    from fieldahrs import magbias
    seen = []

    def spy(a, p, *args):
        seen.append((args[-1], a[_B] + a[_B + 4] + a[_B + 8]))
        return 1
    monkeypatch.setattr(magbias, "guard_timeout", spy)
    a, p = [0.0] * BIAS_STATE_SIZE, [0.0] * BIAS_PARAM_SIZE
    kf = MagBiasKF(gate_timeout=0.01)
    p[:] = list(kf._p)
    magbias.bias_update(a, p, 30.0, 0.0, 40.0, 0.01, 0.0, 0.0, 0.0)          # anchors
    for i in range(9):                                                        # a confident filter
        a[_A + i] = a[_C + i] = a[_B + i] = 0.0
    for i in (0, 4, 8):
        a[_A + i], a[_B + i] = 0.1, 1.0 + i
    for _ in range(3):
        magbias.bias_update(a, p, 300.0, 0.0, 40.0, 0.01, 0.0, 0.0, 0.0)     # rejected, then timed out
    assert seen and all(vb == tr == 15.0 for vb, tr in seen)


# ------------------------------------------------------------------ the norm test (guard_norm)
DISTURBED = 4096


def test_norm_is_learned_once_it_has_held_and_then_follows_slowly():
    """N is learned from the data (49 µT here, not |m_g| = 50: a wrong reference does not matter):
    a candidate, counted only while 3 sqrt(tr B) is below 5 % of the norm and restarted when the
    norm leaves 6 % of it, becomes N after 10 s; then N moves by (n - N) dt / 60 s."""
    a, p = _vectors()
    m = (6.0 + 49.0, -4.0, 9.0)                        # |m̃ - b| = 49
    assert G.guard_norm(a, p, *m, 0.01, (49.0 * 0.05 / 3.0) ** 2 * 1.0001, _B) == 0 and a[G._NCAND] == 0.0
    assert G.guard_norm(a, p, *m, 0.01, 0.01, _B) == 0 and a[G._NCAND] == 49.0 and a[G._TCAND] == 0.0
    for _ in range(5):
        G.guard_norm(a, p, *m, 1.0, 0.01, _B)
    assert a[G._TCAND] == 5.0 and a[G._NORM] == 0.0
    G.guard_norm(a, p, 6.0 + 53.0, -4.0, 9.0, 1.0, 0.01, _B)          # 8 % off: starts again at 53
    assert a[G._NCAND] == 53.0 and a[G._TCAND] == 0.0
    a[G._NCAND] = 49.0
    for _ in range(10):
        G.guard_norm(a, p, *m, 1.0, 0.01, _B)
    assert a[G._NORM] == 49.0
    assert G.guard_norm(a, p, 6.0 + 51.0, -4.0, 9.0, 0.6, 0.01, _B) == 0
    assert a[G._NORM] == 49.0 + 2.0 * (0.6 / 60.0) and a[G._TDEV] == 0.0


def test_a_lasting_departure_opens_b_and_ends_back_in_the_band():
    """N = 50: a norm of 54 (d = 4 > 6 % of 50 + 3 sqrt(0.01) = 3.3) for 1 s begins an episode:
    MAG_DISTURBED and B's diagonal at d²/3 = 16/3 (its off-diagonal untouched); it lasts while d is
    above 6 % of N = 3 and ends at d = 2.9, N not moved by it."""
    a, p = _vectors()
    a[G._NORM] = 50.0
    a[_B + 1], a[_B + 8] = 0.5, 7.0                     # a variance above d²/3 stays
    far = (6.0 + 54.0, -4.0, 9.0)
    for _ in range(99):                                 # 0.99 s: not yet
        assert G.guard_norm(a, p, *far, 0.01, 0.01, _B) == 0
    assert G.guard_norm(a, p, *far, 0.01, 0.01, _B) == DISTURBED
    assert [a[_B + i] for i in (0, 4, 8)] == [16.0 / 3.0, 16.0 / 3.0, 7.0] and a[_B + 1] == 0.5
    # within B's widened tolerance but off the band: still disturbed
    assert G.guard_norm(a, p, 6.0 + 53.1, -4.0, 9.0, 0.01, 30.0, _B) == DISTURBED
    assert G.guard_norm(a, p, 6.0 + 52.9, -4.0, 9.0, 0.01, 30.0, _B) == 0
    assert a[G._TDEV] == 0.0 and a[G._NORM] == 50.0


def test_a_departure_past_the_longest_episode_becomes_the_norm():
    """The vehicle moved to another field: after GUARD_MAX s off the band, N is the norm found."""
    a, p = _vectors()
    a[G._NORM], a[G._TDEV] = 50.0, G.GUARD_MAX
    assert G.guard_norm(a, p, 6.0 + 58.0, -4.0, 9.0, 0.01, 0.01, _B) == 0
    assert a[G._NORM] == 58.0 and a[G._TDEV] == 0.0


def test_without_a_reference_norm_the_norm_test_is_off():
    a, p = _vectors(mg=0.0)
    a[G._NORM] = 50.0
    for _ in range(300):
        assert G.guard_norm(a, p, 6.0 + 80.0, -4.0, 9.0, 0.01, 0.01, _B) == 0
    assert a[G._TDEV] == 0.0


@pytest.mark.parametrize("method", ["FM+bias", "FMQ"])
def test_a_slow_hard_iron_ramp_is_flagged_and_learned(method):
    """20 µT over 60 s, then constant: the gate never trips (the field state follows the ramp), the
    norm test does.  Back within 3° at most 60 s after the ramp ends, hard iron within 3 µT of the
    new one by then; silent on at most 5 % (FM) / 1 % (FMQ) of the 150 s from the ramp's start
    (FM: about 5 s of it, where the bias is still being learned and its error just above 3°)."""
    x = _campaign_run("hard_iron_ramp", method, start=60.0, after=90.0)
    r, k0, k1 = x["r"], x["k0"], x["k_end"]
    assert np.any(np.asarray(r.status[k0:k1]) & DISTURBED)
    back = C.back_after(x["err"], k1, C.RATE)
    assert back is not None and back <= 60.0
    true_b = x["data"].mag_bias + 20.0 * np.array(x["kw"]["direction"]) / np.linalg.norm(x["kw"]["direction"])
    assert np.linalg.norm(r.mag_bias[k1 + 6000:] - true_b, axis=1).max() < 3.0
    assert C.silent_share(x["err"], x["sigma"], r.status, k0) < (0.05 if method == "FM+bias" else 0.01)


@pytest.mark.skipif(not fa.native.AVAILABLE, reason="the C kernel is not built")
def test_c_equals_python_through_the_norm_test():
    """The ramp's departure episode in C (the lanes' common path too) and interpreted, bit for bit."""
    x = _campaign_run("hard_iron_ramp", "FM+bias", start=20.0, after=20.0)
    n = len(x["g"])
    dts = np.full(n, x["data"].dt)
    assert_identical({"bias_compensation": True, "mag_ref": fa.base.MAG_REF_EXP1}, x["g"], x["a"], x["m"], dts,
                     with_arrays=False)
    assert_identical_fmq({"mag_ref": fa.base.MAG_REF_EXP1}, x["g"], x["a"], x["m"], dts)


# --- each rule of the norm test against hand-derived values (the mutants a first suite let through)

def test_the_candidate_follows_the_norm_and_settles_on_itself():
    """A candidate of 49 µT fed a norm of 50 with steps of 1 s moves by (50 - c)/60 a step, so
    after k steps it is 50 - (59/60)^k; it becomes N at the 10th step (not the 9th) as it is then,
    not the last norm.  A step of 60 s or more moves it all the way."""
    a, p = _vectors()
    G.guard_norm(a, p, 6.0 + 49.0, -4.0, 9.0, 0.01, 0.01, _B)
    assert a[G._NCAND] == 49.0
    for k in range(1, 11):
        assert G.guard_norm(a, p, 6.0 + 50.0, -4.0, 9.0, 1.0, 0.01, _B) == 0
        assert a[G._NCAND] == pytest.approx(50.0 - (59.0 / 60.0) ** k, rel=1e-14) and a[G._TCAND] == k
        assert a[G._NORM] == (0.0 if k < 10 else a[G._NCAND])
    assert a[G._NORM] != 50.0
    b, _ = _vectors()
    b[G._NCAND] = 49.0
    G.guard_norm(b, p, 6.0 + 50.0, -4.0, 9.0, 120.0, 0.01, _B)
    assert b[G._NCAND] == 50.0


def test_an_unconfident_sample_drops_the_candidate():
    """While 3 sqrt(tr B) is not below 5 % of the norm the candidate is forgotten, not kept: the
    next confident sample starts a new one at its own norm, its time at 0."""
    a, p = _vectors()
    G.guard_norm(a, p, 6.0 + 49.0, -4.0, 9.0, 1.0, 0.01, _B)
    for _ in range(3):
        G.guard_norm(a, p, 6.0 + 49.0, -4.0, 9.0, 1.0, 0.01, _B)
    assert a[G._NCAND] == 49.0 and a[G._TCAND] == 3.0
    G.guard_norm(a, p, 6.0 + 49.0, -4.0, 9.0, 1.0, 100.0, _B)             # 3 sqrt(100) = 30 > 2.45
    assert a[G._NCAND] == 0.0 and a[G._TCAND] == 0.0
    G.guard_norm(a, p, 6.0 + 50.0, -4.0, 9.0, 1.0, 0.01, _B)
    assert a[G._NCAND] == 50.0 and a[G._TCAND] == 0.0


def test_the_learned_norm_follows_within_the_band_and_a_long_step_moves_it_all_the_way():
    """N = 50, a norm of 52 (within 6 % of 50 = 3): N moves by 2 dt/60, and by all of 2 for a step
    of 60 s or more (never past the norm)."""
    for dt, want in ((0.6, 50.0 + 2.0 * 0.6 / 60.0), (60.0, 52.0), (120.0, 52.0)):
        a, p = _vectors()
        a[G._NORM] = 50.0
        assert G.guard_norm(a, p, 6.0 + 52.0, -4.0, 9.0, dt, 0.01, _B) == 0
        assert a[G._NORM] == pytest.approx(want, rel=1e-15, abs=0.0), dt


def test_a_norm_that_drops_is_a_departure_too():
    """N = 50, a norm of 46 (d = 4 below, beyond 3 + 3 sqrt(0.01)): disturbed after 1 s, as above."""
    a, p = _vectors()
    a[G._NORM] = 50.0
    sts = [G.guard_norm(a, p, 6.0 + 46.0, -4.0, 9.0, 0.25, 0.01, _B) for _ in range(5)]
    assert sts == [0, 0, 0, DISTURBED, DISTURBED]
    assert [a[_B + i] for i in (0, 4, 8)] == [16.0 / 3.0] * 3


def test_a_sample_back_in_the_tolerance_restarts_the_hold():
    """0.5 s off, one sample back within the tolerance, 0.75 s off again: no episode (the hold
    counts from the return; together they would exceed 1 s); 0.25 s more and there is one."""
    a, p = _vectors()
    a[G._NORM] = 50.0
    far, near = (6.0 + 54.0, -4.0, 9.0), (6.0 + 50.5, -4.0, 9.0)
    sts = [G.guard_norm(a, p, *far, 0.25, 0.01, _B) for _ in range(2)]
    sts.append(G.guard_norm(a, p, *near, 0.25, 0.01, _B))
    assert a[G._TDEV] == 0.0
    sts += [G.guard_norm(a, p, *far, 0.25, 0.01, _B) for _ in range(4)]
    assert sts == [0] * 6 + [DISTURBED]


def test_an_episode_runs_its_course_in_exact_steps():
    """Steps of 0.5 s (exact sums), N = 50, B = 0.25 µT² a variance (3 sqrt(tr B) = 2.6): a norm
    of 57 (d = 7 beyond 3 + 2.6) begins the episode at exactly 1 s (the 2nd sample) and opens
    every diagonal variance of B to 49/3; a norm of 54.5 (d = 4.5: within 3 + 2.6 but not within
    3) keeps it on; it ends after exactly GUARD_MAX s of it (the 121st sample, TDEV = 60), when N
    becomes the norm; the next sample at that norm is not a departure."""
    a, p = _vectors()
    a[G._NORM] = 50.0
    for i in (0, 4, 8):
        a[_B + i] = 0.25
    far, mid = (6.0 + 57.0, -4.0, 9.0), (6.0 + 54.5, -4.0, 9.0)
    assert G.guard_norm(a, p, *far, 0.5, 0.75, _B) == 0
    assert G.guard_norm(a, p, *far, 0.5, 0.75, _B) == DISTURBED and a[G._TDEV] == 1.0
    assert [a[_B + i] for i in (0, 4, 8)] == [49.0 / 3.0] * 3
    assert G.guard_norm(a, p, *mid, 0.5, 0.75, _B) == DISTURBED and a[G._TDEV] == 1.5
    sts = [G.guard_norm(a, p, *far, 0.5, 0.75, _B) for _ in range(117)]
    assert set(sts) == {DISTURBED} and a[G._TDEV] == G.GUARD_MAX and a[G._NORM] == 50.0
    assert G.guard_norm(a, p, *far, 0.5, 0.75, _B) == 0
    assert a[G._NORM] == 57.0 and a[G._TDEV] == 0.0
    assert G.guard_norm(a, p, *far, 0.5, 0.75, _B) == 0 and a[G._TDEV] == 0.0


def test_bias_update_hands_the_norm_test_the_trace_of_b_after_the_update(monkeypatch):
    """An accepted sample: the norm test sees the raw sample, the step and tr B of the updated
    filter (its uncertainty widens the tolerance); its bits are bias_update's."""
    from fieldahrs import magbias
    seen = []

    def spy(a, p, mx, my, mz, dt, vb, b):
        seen.append(((mx, my, mz, dt, vb, b), a[_B] + a[_B + 4] + a[_B + 8]))
        return DISTURBED
    monkeypatch.setattr(magbias, "guard_norm", spy)
    kf = MagBiasKF()
    a, p = [0.0] * BIAS_STATE_SIZE, list(kf._p)
    assert magbias.bias_update(a, p, 30.0, 0.0, 40.0, 0.01, 0.0, 0.0, 0.0) == 0         # anchors
    assert magbias.bias_update(a, p, 30.1, 0.0, 40.0, 0.01, 0.0, 0.0, 0.0) == DISTURBED
    (args, tr), = seen
    assert args[:4] == (30.1, 0.0, 40.0, 0.01) and args[5] == _B and args[4] == tr > 0.0


def test_bias_update_hands_the_consistency_test_the_innovation_before_the_update(monkeypatch):
    """After the norm test, the consistency test sees |ν|² of the sample against the state before
    its update (anchored on (30, 0, 40), then predicted without a rotation: ν = (0.3, -0.2, 0.1),
    0.14 µT²), r and the tr B the norm test saw; nothing with gate=False."""
    from fieldahrs import magbias
    seen = []
    monkeypatch.setattr(magbias, "guard_consistent", lambda a, nu2, r, vb: seen.append((nu2, r, vb)))
    for gate, calls in ((magbias.GATE_ALPHA, 1), (False, 0)):
        seen.clear()
        kf = MagBiasKF(gate=gate)
        a, p = [0.0] * BIAS_STATE_SIZE, list(kf._p)
        magbias.bias_update(a, p, 30.0, 0.0, 40.0, 0.01, 0.0, 0.0, 0.0)
        magbias.bias_predict(a, p, True, 0.0, 0.0, 0.0, 0.01)
        magbias.bias_update(a, p, 30.3, -0.2, 40.1, 0.01, 0.0, 0.0, 0.0)
        assert len(seen) == calls
        if calls:
            nu2, r, vb = seen[0]
            assert nu2 == pytest.approx(0.3 ** 2 + 0.2 ** 2 + 0.1 ** 2, rel=1e-12)
            assert r == p[2] and vb == pytest.approx(a[_B] + a[_B + 4] + a[_B + 8], rel=1e-15)


def test_gate_false_has_no_norm_test():
    """The paper's filter (gate=False) on the slow hard-iron ramp, which the gated one flags
    (test_a_slow_hard_iron_ramp_is_flagged_and_learned): never MAG_DISTURBED."""
    x = _campaign_run("hard_iron_ramp", "FM+bias", start=20.0, after=10.0)
    assert np.any(np.asarray(x["r"].status) & DISTURBED)
    est = fa.FM(mag_ref=fa.base.MAG_REF_EXP1, bias_compensation=True, gate=False)
    r = fa.run(est, x["g"], x["a"], x["m"], x["data"].dt)
    assert not np.bitwise_or.reduce(np.asarray(r.status)) & DISTURBED


def test_no_return_while_a_probation_runs():
    """bias_update: a sample that fits the kept pair, not the estimate, with the estimate 10 µT
    from the kept bias, returns (HARD_IRON_CHANGED, the kept bias back) only once no probation
    runs: during one, a wrong sign on one axis fits the kept field as that axis crosses zero, and
    the probation itself puts the bias back when it fails."""
    from fieldahrs import magbias
    for prob, expect in ((5.0, False), (0.0, True)):
        kf = MagBiasKF()
        a, p = kf._a, kf._p
        G.guard_params(p, 50.0)
        magbias.bias_update(a, p, 36.0, -4.0, 49.0, 0.01, 0.0, 0.0, 0.0)       # anchors: m = raw - b0
        a[0], a[1], a[2], a[3], a[4], a[5] = 30.0, 0.0, 40.0, 6.0, -4.0, 9.0
        G.guard_keep(a, 0.3)
        a[0], a[1], a[2], a[3] = 25.0, 1.0, 41.0, 16.0   # the estimate moved: m + b = (41, -3, 50)
        a[G._PROB] = prob
        st = magbias.bias_update(a, p, 36.0, -4.0, 49.0, 0.01, 0.0, 0.0, 0.0)
        assert bool(st & HI_CHANGED) == expect
        assert (list(a[3:6]) == [6.0, -4.0, 9.0]) == expect
        if expect:                                     # the field state re-anchored on the sample
            assert list(a[0:3]) == [36.0 - 6.0, -4.0 + 4.0, 49.0 - 9.0]
