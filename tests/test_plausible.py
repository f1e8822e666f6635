"""fieldahrs.plausible: a likely unit or wiring error named from the first 2 s of inputs."""
import math
import pathlib
import sys

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import plausible as P
from fieldahrs.magbias import BIAS_PARAM_SIZE, BIAS_STATE_SIZE
from fieldahrs.guard import guard_params
from fieldahrs.stale import turn_seen

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from test_native import assert_identical  # noqa: E402
from test_native_fmq import assert_identical as assert_identical_fmq  # noqa: E402

IMPLAUSIBLE = int(fa.Status.IMPLAUSIBLE)


@pytest.fixture(scope="module")
def circle():
    from fieldahrs.studies.campaign import scenario
    return scenario(20.0, 0)[1]


def _cases(d):
    return {"": (d.gyro, d.acc, d.mag), "Gauss": (d.gyro, d.acc, d.mag / 100.0), "nT": (d.gyro, d.acc, d.mag * 1000.0),
            "deg/s": (np.degrees(d.gyro), d.acc, d.mag), "wrong sign": (d.gyro, d.acc, d.mag * (1.0, 1.0, -1.0))}


@pytest.mark.parametrize("cls", [fa.FM, fa.FMQ, fa.EKF, fa.CF, fa.NECF, fa.SR], ids=lambda c: c.__name__)
def test_each_cause_is_named_and_clean_data_has_none(circle, cls):
    """The campaign circle (11 µT hard iron, soft iron, 3DM-GX4 noise) as given and with each
    error: IMPLAUSIBLE from 2 s on to the end, the cause naming it; nothing on the clean run."""
    d = circle
    for what, (g, a, m) in _cases(d).items():
        est = cls(bias_compensation=True, mag_ref=d.mag_ref)
        r = fa.run(est, g, a, m, d.dt)
        bit = (r.status & IMPLAUSIBLE) != 0
        if not what:
            assert not bit.any() and est.plausibility == ""
            continue
        k = int(np.argmax(bit))
        assert bit[k:].all() and 200 <= k <= 210, (what, k)
        assert what in est.plausibility, (what, est.plausibility)


def test_a_y_axis_of_the_wrong_sign_is_a_known_limit(circle):
    """One horizontal axis inverted leaves the dip as it is on a near-level vehicle: not found (the
    bias filter's gates see it later, test_guard)."""
    d = circle
    est = fa.FM(bias_compensation=True, mag_ref=d.mag_ref)
    fa.run(est, d.gyro, d.acc, d.mag * (1.0, -1.0, 1.0), d.dt)
    assert est.plausibility == ""


def test_the_prediction_turns_as_the_closed_form_rotation():
    """Oracle for ``stale.turn_seen`` as the plausibility test uses it: a direction seen from a body turning at a constant ω for 2 s is
    exp(-[ω]× t) u (Rodrigues); the first-order steps of 0.01 s are within 0.3° of it."""
    from scipy.spatial.transform import Rotation
    w = np.array([0.3, -0.2, 0.5])
    a = [0.0] * BIAS_STATE_SIZE
    a[P._UA:P._UA + 3] = [0.0, 0.6, 0.8]
    for _ in range(200):
        turn_seen(a, P._UA, *w, 0.01)
    want = Rotation.from_rotvec(-w * 2.0).apply([0.0, 0.6, 0.8])
    got = np.array(a[P._UA:P._UA + 3])
    ang = math.degrees(math.acos(got @ want / np.linalg.norm(got)))
    assert ang < 0.3


def test_off_without_a_reference_norm_and_decided_once():
    a, p = [0.0] * BIAS_STATE_SIZE, [0.0] * BIAS_PARAM_SIZE
    assert P.plausible(a, p, 0.1, 0.0, 0.0, 0.0, 0.0, -9.8, 0.3, 0.0, 0.4, 0.01, 1.0) == 0 and a[P._PN] == 0.0
    guard_params(p, 50.0)
    P.plausible_params(p, 0.8)
    for _ in range(300):        # 0.5 uT against 50: Gauss; decided at 2 s, then kept
        st = P.plausible(a, p, 0.0, 0.0, 0.0, 0.0, 0.0, -9.8, 0.3, 0.0, 0.4, 0.01, 1.0)
    assert st == IMPLAUSIBLE and a[P._DONE] == 1.0 and a[P._PN] == 201.0
    # a bad step or a NaN is not counted
    b = [0.0] * BIAS_STATE_SIZE
    assert P.plausible(b, p, math.nan, 0.0, 0.0, 0.0, 0.0, -9.8, 0.3, 0.0, 0.4, 0.01, 1.0) == 0
    assert P.plausible(b, p, 0.0, 0.0, 0.0, 0.0, 0.0, -9.8, 0.3, 0.0, 0.4, 2.0, 1.0) == 0 and b[P._PN] == 0.0


@pytest.mark.skipif(not fa.native.AVAILABLE, reason="the C kernel is not built")
@pytest.mark.parametrize("what", ["deg/s", "wrong sign"])
def test_c_equals_python(circle, what):
    g, a, m = _cases(circle)[what]
    n = 400
    kw = {"bias_compensation": True, "mag_ref": circle.mag_ref}
    assert_identical(kw, g[:n], a[:n], m[:n], np.full(n, circle.dt), with_arrays=False)
    assert_identical_fmq({"mag_ref": circle.mag_ref}, g[:n], a[:n], m[:n], np.full(n, circle.dt))


def test_no_false_alarm_on_the_broad_recordings_and_the_errors_found():
    """The eleven BROAD trials' first 10 s (real IMUs: rest, motion, vibration, magnets): none flags;
    in Gauss, in nT or with the magnetometer's z inverted every one does."""
    from fieldahrs.studies import broad as B
    paths = B.trials()
    if not paths:
        pytest.skip("no BROAD recordings (../shared/data/broad)")
    for path in paths:
        t = B.load(path)
        n = int(10 / t.dt)
        ref = B.reference_field(t)
        for scale, want in ((1.0, False), (0.01, True), (1000.0, True), (np.array([1.0, 1.0, -1.0]), True)):
            r = fa.run(fa.FMQ(bias_compensation=True, mag_ref=ref), t.gyro[:n], t.acc[:n], t.mag[:n] * scale, t.dt)
            assert bool(np.any(r.status & IMPLAUSIBLE)) == want, (t.name, scale)


# --- each threshold and each predictor against hand-derived values (the mutants a first suite let through)

def _decide(mgn, samples, sin_dip=0.0, dt=0.01, dt_max=1.0):
    """The test on a list of (gyro, acc, mag) samples, all of step dt: the status of each."""
    a, p = [0.0] * BIAS_STATE_SIZE, [0.0] * BIAS_PARAM_SIZE
    guard_params(p, mgn)
    P.plausible_params(p, sin_dip)
    return a, [P.plausible(a, p, *g, *acc, *m, dt, dt_max) for g, acc, m in samples]


@pytest.mark.parametrize("mgn,norm,cause", [(300.0, 1.0, 1), (30.0, 1.0, 1), (301.0, 1.0, 0), (29.0, 1.0, 0),
                                            (1.0, 300.0, 2), (1.0, 3000.0, 2), (1.0, 299.0, 0), (1.0, 3001.0, 0)])
def test_the_unit_ratios_are_inclusive_bounds(mgn, norm, cause):
    """The mean field over |m_g| exactly at 1/300, 1/30, 300 and 3000 (a norm and |m_g| whose
    mean and ratio are exact in floats) is Gauss or nT; just beyond a bound it is neither."""
    at_rest = ((0.0, 0.0, 0.0), (0.0, 0.0, -9.8), (norm, 0.0, 0.0))
    a, st = _decide(mgn, [at_rest] * 201)
    assert a[P._DONE] == 1.0 and a[P._PM] / a[P._PN] == norm
    assert st[-1] == (IMPLAUSIBLE if cause else 0) and a[P._CAUSE] == cause


def test_decided_at_two_seconds_exactly_and_at_least_twenty_samples():
    """Steps of 1/16 s (exact sums): the first sample starts the clock, the 33rd ends 2 s and
    decides; with steps of 1/4 s, 2 s are over at the 9th but the 20th decides."""
    gauss = ((0.0, 0.0, 0.0), (0.0, 0.0, -9.8), (0.3, 0.0, 0.4))
    a, st = _decide(50.0, [gauss] * 40, dt=0.0625)
    assert st.index(IMPLAUSIBLE) == 32 and a[P._PN] == 33.0 and a[P._PT] == 2.0
    a, st = _decide(50.0, [gauss] * 40, dt=0.25)
    assert st.index(IMPLAUSIBLE) == 19 and a[P._PN] == 20.0


def _about_x(turn, steps=200, dt=0.01):
    """The rate about x (rad/s) whose first-order steps u <- u - (w x u) dt turn a direction
    across x by ``turn`` rad in ``steps``: each step is a rotation by atan(w dt) (and a scaling)."""
    return math.tan(turn / steps) / dt


def _rot_x(v, ang):
    """v seen from a body turned by ang about x (the world vector turned by -ang)."""
    c, s = math.cos(ang), math.sin(ang)
    return (v[0], c * v[1] + s * v[2], -s * v[1] + c * v[2])


def _x_turn_run(wx, a_last):
    """201 samples of the gyro wx about x, the accelerometer down until the last sample, which is
    ``a_last``; a 50 µT field of dip sine 0.8 (the reference's too): the cause found (decided on
    the last sample)."""
    down, m = (0.0, 0.0, -9.8), (30.0, 0.0, 40.0)
    samples = [((wx, 0.0, 0.0), down, m)] * 200 + [((wx, 0.0, 0.0), a_last, m)]
    a, st = _decide(50.0, samples, sin_dip=0.8)
    assert a[P._DONE] == 1.0 and a[P._PN] == 201.0
    return int(a[P._CAUSE])


def _angle(u, v):
    u, v = np.asarray(u, float), np.asarray(v, float)
    return math.degrees(math.acos(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1.0, 1.0)))


@pytest.mark.parametrize("deg,cause", [(19.5, 0), (20.5, 3)])
def test_the_rad_per_s_prediction_is_far_beyond_twenty_degrees(deg, cause):
    """The rate in rad/s turns the accelerometer's direction by 19.5° or 20.5° while it stays down
    (the rate in deg/s, 0.36°, fits): within 20° nothing, beyond it deg/s."""
    w = _about_x(math.radians(deg))
    assert math.degrees(200 * math.atan(w * P._DEG * 0.01)) < 0.4
    assert _x_turn_run(w, (0.0, 0.0, -9.8)) == cause


@pytest.mark.parametrize("off,cause", [(4.5, 3), (5.5, 0)])
def test_the_deg_per_s_prediction_fits_within_five_degrees(off, cause):
    """The body turns by 30° about x; the gyro gives it in deg/s.  The rate taken in deg/s turns
    the direction by 30° (the closed form of the steps); the last accelerometer sample 4.5° or
    5.5° beyond it: deg/s only within 5°.  The rad/s prediction and the first direction are far."""
    w = _about_x(math.radians(30.0)) / P._DEG            # the gyro's number, in deg/s
    ud = 200 * math.atan(w * P._DEG * 0.01)               # rad: the deg/s prediction's turn
    ua = 200 * math.atan(w * 0.01)                        # rad: the rad/s prediction's turn
    assert math.degrees(ud) == pytest.approx(30.0, abs=1e-9)
    down = (0.0, 0.0, -9.8)
    a_last = _rot_x(down, ud + math.radians(off))
    assert _angle(_rot_x(down, ua), a_last) > 30.0 and _angle(down, a_last) > 30.0
    assert _x_turn_run(w, a_last) == cause


def test_a_gyro_turning_a_direction_that_stays_put_is_a_scale_error():
    """4 rad/s about x while the accelerometer stays down: the rad/s prediction turns by 98°, the
    deg/s one by 8° (both far: neither unit fits), the direction stays where it began: cause 4."""
    ua, ud = 200 * math.atan(0.04), 200 * math.atan(0.04 * P._DEG)
    down = (0.0, 0.0, -9.8)
    assert _angle(_rot_x(down, ua), down) > 90.0 and 7.0 < _angle(_rot_x(down, ud), down) < 9.0
    assert _x_turn_run(4.0, down) == 4
    assert "scale" in P.CAUSES[4]


@pytest.mark.parametrize("ref,dip,cause", [(0.4, -0.4, 5), (0.8, -0.4, 5), (-0.8, 0.4, 5), (0.8, -0.2, 0),
                                           (0.2, -0.8, 0), (0.8, 0.8, 0), (-0.4, -0.8, 0)])
def test_the_dip_sign_needs_both_sines_beyond_three_tenths(ref, dip, cause):
    """A level body at rest with a 50 µT field of dip sine ``dip`` against the reference's ``ref``:
    the dip sign is wrong only when the signs differ and both are beyond 0.3."""
    m = (50.0 * math.sqrt(1.0 - dip * dip), 0.0, 50.0 * dip)
    a, st = _decide(50.0, [((0.0, 0.0, 0.0), (0.0, 0.0, -9.8), m)] * 201, sin_dip=ref)
    assert a[P._PD] / a[P._PN] == pytest.approx(dip, abs=1e-12)
    assert a[P._CAUSE] == cause and st[-1] == (IMPLAUSIBLE if cause else 0)
