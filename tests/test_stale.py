"""The stale-sensor detector (fieldahrs.stale): hand-made repetitions against the rule, an ideal
steady turn that must not be stale, the real BROAD recordings (never stale), the estimators
through a frozen magnetometer and a stuck gyro, and C against Python bit for bit."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import stale
from fieldahrs.magbias import BIAS_PARAM_SIZE, BIAS_STATE_SIZE
from fieldahrs.studies import broad

DT = 0.01


def _detector(stale_time=stale.STALE_TIME, stale_angle=stale.STALE_ANGLE):
    a, p = [0.0] * BIAS_STATE_SIZE, [0.0] * BIAS_PARAM_SIZE
    stale.stale_params(p, stale_time, stale_angle)
    return a, p


def _feed(a, p, g, acc, mag, dt=DT, dt_max=1.0):
    """The detector on one sample: (gyro, acc, mag) stale flags, as front.sample calls it."""
    sg = stale.stale_gyro(a, p, *g, dt, dt_max)
    gu = (math.nan,) * 3 if sg else tuple(g)
    sa, sm = stale.stale_fields(a, p, *gu, *acc, *mag, dt, dt_max)
    return sg, sa, sm


def _rotz(v, ang):
    c, s = math.cos(ang), math.sin(ang)
    return (c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2])     # a world vector seen by a body turned by ang


def _expected_first_flag(rate_perp, T=stale.STALE_TIME, theta=stale.STALE_ANGLE):
    """The sample index (0 = the repetition's first sample) at which a repeated field is first
    stale: the time and the turn accumulated as the rule adds them, one dt a sample."""
    t = turn = 0.0
    k = 0
    while True:
        k += 1
        t += DT
        turn += rate_perp * DT
        if t >= T and turn > theta:
            return k


def test_frozen_field_while_the_gyro_turns_is_stale_exactly_when_the_rule_says():
    a, p = _detector()
    w = 0.5                                           # rad/s about z
    m0 = (20.0, 0.0, 40.0)
    flags = []
    for k in range(200):
        acc = (0.01 * math.sin(k), 0.0, -9.81 + 0.01 * math.cos(k))    # a live accelerometer
        flags.append(_feed(a, p, (0.001 * math.sin(3 * k), 0.0, w), acc, m0))
    m_stale = [f[2] for f in flags]
    # |w x m^| = w |m_h| / |m|: 0.2236 rad/s; 5 deg after 0.39 s (stale_time 0.25 s: the angle decides)
    k1 = _expected_first_flag(w * 20.0 / math.hypot(20.0, 40.0))
    assert m_stale.index(True) == k1 and all(m_stale[k1:]) and not any(m_stale[:k1])
    assert not any(f[0] or f[1] for f in flags)
    # the field changes: live again at once
    assert _feed(a, p, (0.0, 0.0, w), (0.0, 0.0, -9.81), (20.5, 0.0, 40.0))[2] is False


def test_slow_turn_makes_the_angle_decide():
    a, p = _detector()
    w = 0.05                                          # 5 deg needs 1.95 s of turn at 0.045 rad/s
    flags = [_feed(a, p, (0.0, 0.0, w + 1e-6 * (k % 2)), (0.0, 1e-3 * (k % 3), -9.81), (20.0, 0.0, 40.0))[2]
             for k in range(400)]
    k1 = _expected_first_flag(w * 20.0 / math.hypot(20.0, 40.0) + 0.0)
    assert abs(flags.index(True) - k1) <= 1 and flags.index(True) > 150


def test_a_body_at_rest_is_never_stale_however_long_its_sensors_repeat():
    a, p = _detector()
    for k in range(1000):           # gyro exactly zero, fields live but quantised: nothing moves
        assert _feed(a, p, (0.0, 0.0, 0.0), (0.0, 0.0, -9.81 + 0.02 * (k % 2)), (20.0, 0.0, 40.0)) == \
            (False, False, False)


def test_an_ideal_steady_turn_is_not_stale():
    """A noise-free simulated sensor in a steady turn repeats the same rate bit for bit while the
    fields turn exactly as that rate says: nothing is stale."""
    a, p = _detector()
    w = (0.0, 0.0, 0.3)
    g_w, m_w = (0.0, 0.0, 9.81), (20.0, 3.0, 40.0)
    for k in range(3000):
        ang = w[2] * DT * k
        acc = tuple(-c for c in _rotz(g_w, ang))
        mag = tuple(c + b for c, b in zip(_rotz(m_w, ang), (6.0, -4.0, 9.0)))    # with a hard iron
        assert _feed(a, p, w, acc, mag) == (False, False, False), k


def test_a_gyro_stuck_while_the_body_stops_turning_is_stale():
    a, p = _detector()
    m_w = (20.0, 0.0, 40.0)
    out = []
    for k in range(600):
        t = k * DT
        rate = 0.4 if t < 1.0 else 0.0                # the body stops turning at 1 s ...
        ang = 0.4 * min(t, 1.0)
        g = (0.0, 0.0, 0.4 + 1e-4 * math.sin(7 * k)) if t < 1.0 else (0.0, 0.0, 0.4)   # ... the gyro sticks
        assert rate >= 0.0
        acc = (0.0, 0.01 * math.sin(k), -9.81)
        mag = tuple(c + 0.05 * math.sin(k + i) for i, c in enumerate(_rotz(m_w, ang)))
        out.append(_feed(a, p, g, acc, mag))
    g_stale = [o[0] for o in out]
    k_first = g_stale.index(True)
    # the predicted field turns at 0.4 rad/s about z, the real one not: its horizontal part
    # (20 of 44.7 uT) gives 10 deg of the whole field after about 0.9 s; stale_time does not decide
    assert 150 <= k_first <= 250 and all(g_stale[k_first:])
    assert not any(o[1] or o[2] for o in out)


def test_constant_sensors_are_not_stale_even_with_a_gyro_bias():
    """Sensors are judged by live witnesses only: an ideal simulation at rest (all three constant),
    with or without a constant gyro bias, has nothing stale; so has a bus that freezes all three."""
    for rate in ((0.0, 0.0, 0.0), (0.01, -0.005, 0.02), (0.3, 0.0, 0.3)):
        a, p = _detector()
        assert not any(any(_feed(a, p, rate, (0.5, 0.0, -9.81), (20.0, 0.0, 40.0))) for _ in range(1000)), rate


def test_off_gap_and_ignored_samples():
    a, p = _detector(stale_time=0.0)
    assert all(_feed(a, p, (0.0, 0.0, 1.0), (0.0, 0.0, -9.81), (20.0, 0.0, 40.0)) == (False,) * 3
               for _ in range(300))
    assert a == [0.0] * BIAS_STATE_SIZE                    # off: the state is not touched
    a, p = _detector()
    for k in range(100):             # a live gyro, a frozen field
        f = _feed(a, p, (0.0, 1e-6 * (k % 2), 1.0), (0.0, 0.0, -9.81 + 1e-3 * k), (20.0, 0.0, 40.0))
    assert f[2]
    before = list(a)
    assert _feed(a, p, (0.0, 0.0, 1.0), (0.0, 0.0, -9.81), (20.0, 0.0, 40.0), dt=math.nan)[2] is False
    assert a == before                                     # an ignored sample changes nothing
    assert _feed(a, p, (0.0, 0.0, 1.0), (0.0, 0.0, -9.8), (20.0, 0.0, 40.0), dt=5.0)[2] is False  # a gap
    assert not any(_feed(a, p, (0.0, 1e-6 * (k % 2), 1.0), (0.0, 0.0, -9.8 + 1e-3 * k), (20.0, 0.0, 40.0))[2]
                   for k in range(round(stale.STALE_TIME / DT) - 2))   # the repetition starts again after it


@pytest.mark.parametrize("kw", [dict(stale_time=-1.0), dict(stale_time=math.nan), dict(stale_angle=0.0),
                                dict(stale_angle=math.pi / 4), dict(stale_angle=math.inf)])
def test_settings_are_checked_by_name(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        fa.FM(**kw)


HAVE_BROAD = broad.DEFAULT_DIR.is_dir() and any(broad.DEFAULT_DIR.glob("*.mat"))


@pytest.mark.skipif(not HAVE_BROAD, reason=f"BROAD recordings not found in {broad.DEFAULT_DIR}")
def test_real_recordings_are_never_stale():
    """Eleven real recordings (BROAD), every sample through FMQ and FM + bias: no stale bit."""
    bits = fa.Status.GYRO_STALE | fa.Status.ACC_STALE | fa.Status.MAG_STALE
    for path in broad.trials():
        t = broad.load(path)
        for est in (fa.FMQ(mag_ref=broad.reference_field(t)),
                    fa.FM(mag_ref=broad.reference_field(t), bias_compensation=True)):
            st = fa.run(est, t.gyro, t.acc, t.mag, t.dt).status
            assert not np.any(st & int(bits)), (path.name, type(est).__name__)


def _circle(n=9000, seed=0):
    """A noisy 100 Hz turn (0.2 rad/s with a sway), a hard iron: (gyro, acc, mag, truth quaternions)."""
    from fieldahrs.sim.synthetic import from_rates
    t = np.arange(n) * DT
    w = np.column_stack([0.1 * np.cos(0.7 * t), 0.1 * np.sin(0.5 * t), np.full(n, 0.2)])
    m = from_rates(w, DT, x0=(0.05, -0.05, 0.3), mag_bias=(6.0, -4.0, 9.0))
    rng = np.random.default_rng(seed)
    return (m.gyro + rng.normal(scale=0.002, size=(n, 3)), m.acc + rng.normal(scale=0.02, size=(n, 3)),
            m.mag + rng.normal(scale=0.2, size=(n, 3)), m)


def _total_error_deg(q, m):
    from fieldahrs.metrics import quat_errors
    return np.degrees(quat_errors(q, m.quat)[0])


@pytest.mark.parametrize("cls", [fa.FM, fa.FMQ])
def test_frozen_magnetometer_is_flagged_and_not_learnt(cls):
    g, a, m, truth = _circle()
    k0, n = 3000, 3000                               # frozen from 30 s for 30 s
    m[k0:k0 + n] = m[k0]
    kw = dict(mag_ref=fa.MAG_REF_EXP1, bias_compensation=True)
    r = fa.run(cls(**kw), g, a, m, DT)
    st = r.status & int(fa.Status.MAG_STALE)
    assert not st[:k0 + 40].any() and st[k0 + 60:k0 + n].all() and not st[k0 + n:].any()
    err = _total_error_deg(r.quat, truth)
    assert err[k0 + n + 500:].max() < 3.0            # back within 5 s of the fault's end
    clean = fa.run(cls(**kw), *_circle()[:3], DT)
    assert np.abs(r.mag_bias[-1] - clean.mag_bias[-1]).max() < 1.0


@pytest.mark.parametrize("cls", [fa.FM, fa.FMQ])
def test_stuck_gyro_is_flagged(cls):
    g, a, m, truth = _circle()
    k0, n = 3000, 3000
    g[k0:k0 + n] = g[k0]
    r = fa.run(cls(mag_ref=fa.MAG_REF_EXP1, bias_compensation=True), g, a, m, DT)
    st = r.status & int(fa.Status.GYRO_STALE)
    first = int(np.argmax(st[k0:] != 0))
    assert not st[:k0].any() and 50 <= first <= 1000 and st[k0 + first:k0 + n].all() and not st[k0 + n + 1:].any()


def test_stale_samples_bit_identical_in_c_and_python():
    if not fa.native.AVAILABLE:
        pytest.skip("the C kernel is not built or FIELDAHRS_NATIVE=0")
    from test_native import CONFIGS, assert_identical
    g, a, m, _ = _circle(n=4000)
    m[1000:1200] = m[1000]                           # frozen field
    g[2000:2300] = g[2000]                           # stuck gyro
    a[2100:2200] = a[2100]
    g[3000:3100], a[3000:3100], m[3000:3100] = g[3000], a[3000], m[3000]   # all three
    dts = np.full(len(g), DT)
    dts[3050] = 2.0                                  # a gap inside a repetition
    for name in ("FM", "FM+bias", "FM+horizontal+bias"):
        if name in CONFIGS:
            ref = assert_identical(CONFIGS[name], g, a, m, dts)
            assert np.bitwise_or.reduce(ref[0]) & int(fa.Status.MAG_STALE | fa.Status.GYRO_STALE)


# --- each rule of the detector against its own oracle (the mutants a first suite let through)

def test_apart_is_the_angle_test_of_its_parameter():
    """_apart(u, v, cos²(2 stale_angle)): beyond 10° (the default's 2 stale_angle), opposite too."""
    a, p = _detector()
    c2 = p[stale.STALE_PARAM_BASE + 2]
    assert c2 == pytest.approx(math.cos(math.radians(10.0)) ** 2, rel=1e-15)
    for deg, want in ((8.0, False), (9.9, False), (10.1, True), (90.0, True), (150.0, True), (180.0, True)):
        r = math.radians(deg)
        assert stale._apart(1.0, 0.0, 0.0, math.cos(r), math.sin(r), 0.0, c2) is want, deg
    assert stale._apart(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, c2) is False          # the state before any sample


def test_prediction_is_the_rotation_of_the_anchored_field():
    """While a rate repeats, u follows du/dt = -w x u: against the exact rotation by -w t
    (Rodrigues), to first order in w dt (the error of the Euler steps)."""
    a, p = _detector(stale_angle=0.7)                  # never re-anchored in this run
    m0 = np.array([20.0, 15.0, 40.0])
    w = np.array([0.2, -0.3, 0.1])
    _feed(a, p, w + 1e-3, (0.0, 0.0, -9.81), m0)       # the sample before: the field at the start
    n = 100
    for k in range(n):
        _feed(a, p, w, (0.0, 0.0, -9.81), m0 + 1e-3 * (k % 2 + 1))   # a changing field, a repeated rate
    from scipy.spatial.transform import Rotation
    t = n * DT
    exact = Rotation.from_rotvec(-w * t).apply(m0 + 1e-3 * 0)   # anchored on the first repeat's field
    u = np.array(a[stale._U:stale._U + 3])
    # (the anchor is the field of the sample before the first repetition, m0 + 0.002: within 1e-3)
    assert np.abs(u - exact).max() < 0.01 * np.linalg.norm(m0) * (np.linalg.norm(w) * DT) * n + 1e-2


def test_turn_of_a_frozen_field_is_the_rate_across_it_about_any_axis():
    """A frozen field with the gyro turning about x: the turn that counts is |w x m^|, here with
    every component of the cross product (numpy's cross as the oracle)."""
    a, p = _detector()
    m0 = (20.0, 15.0, 40.0)
    w = (0.1, 0.0, 0.0)                                # slow: the angle decides, not stale_time
    rate = float(np.linalg.norm(np.cross(w, m0)) / np.linalg.norm(m0))
    flags = [_feed(a, p, (w[0] + 1e-9 * (k % 2), 0.0, 0.0), (0.0, 1e-3 * (k % 3), -9.81), m0)[2] for k in range(400)]
    assert flags.index(True) == _expected_first_flag(rate) > round(2 * stale.STALE_TIME / DT)


def test_a_fast_divergence_waits_for_stale_time_exactly():
    """A gyro stuck at 2 rad/s while the body stops: the field is 10° off within 0.1 s, but the
    gyro is stale only once it has repeated stale_time."""
    a, p = _detector()
    m = (20.0, 0.0, 40.0)
    _feed(a, p, (0.0, 0.0, 2.0 + 1e-6), (0.0, 0.0, -9.81), m)
    flags = [_feed(a, p, (0.0, 0.0, 2.0), (0.0, 1e-3 * (k % 2), -9.81), (20.0 + 1e-3 * (k % 2), 0.0, 40.0))[0]
             for k in range(60)]
    t = 0.0
    k_t = 0                # flags[0] is the rate's first sample, flags[k] its k-th repetition
    while t < stale.STALE_TIME:                       # the repetition's time, as the rule adds it
        t += DT
        k_t += 1
    assert flags.index(True) == k_t and all(flags[k_t:])


def test_a_new_repetition_starts_its_turn_from_zero():
    """A field that repeats, changes once, and repeats again: its turn counts from the new start
    (not from the old repetition's), so the angle decides again."""
    a, p = _detector()
    m0 = (20.0, 0.0, 40.0)
    w = 0.2                                            # about z: 0.0894 rad/s across the field
    rate = w * 20.5 / math.hypot(20.5, 40.0)          # across the second repetition's field, m1
    g = lambda k: (0.0, 1e-9 * (k % 2), w)             # noqa: E731  (a live gyro)
    acc = lambda k: (0.0, 1e-3 * (k % 3), -9.81)       # noqa: E731
    for k in range(80):                                # 0.8 s: 0.07 rad, below 5 deg
        assert not _feed(a, p, g(k), acc(k), m0)[2]
    m1 = (20.5, 0.0, 40.0)
    flags = [_feed(a, p, g(k), acc(k), m1)[2] for k in range(200)]
    assert flags.index(True) == _expected_first_flag(rate)


def test_the_accelerometer_repetition_also_starts_from_zero():
    a, p = _detector()
    w = 0.2
    g = lambda k: (1e-9 * (k % 2), 0.0, w)             # noqa: E731
    a0, a1 = (3.0, 0.0, -9.3), (3.1, 0.0, -9.3)
    rate = float(np.linalg.norm(np.cross((0.0, 0.0, w), a1)) / np.linalg.norm(a1))
    for k in range(int(0.9 * stale.STALE_ANGLE / rate / DT)):
        assert not _feed(a, p, g(k), a0, (20.0 + 1e-3 * (k % 2), 0.0, 40.0))[1]
    flags = [_feed(a, p, g(k), a1, (20.0 + 1e-3 * (k % 2), 0.0, 40.0))[1] for k in range(300)]
    assert flags.index(True) == _expected_first_flag(rate)


def test_the_hard_iron_goes_back_to_its_value_when_the_repetition_began():
    """What the bias filter learnt from a repetition before it was found stale is forgotten: the
    estimate (the bias filter's a[3:6]) returns to its value at the repetition's first sample."""
    for which in ("mag", "gyro"):
        a, p = _detector()
        a[3:6] = [1.0, 2.0, 3.0]
        m = (20.0, 0.0, 40.0)
        for k in range(3):
            _feed(a, p, (0.0, 1e-6 * k, 0.5), (0.0, 0.0, -9.81), (20.0 + 0.1 * k, 0.0, 40.0))
        for k in range(200):
            if which == "mag":
                f = _feed(a, p, (0.0, 1e-6 * (k % 2), 0.5), (0.0, 1e-3 * (k % 2), -9.81), m)[2]
            else:      # the body stops, the gyro sticks at 0.5 rad/s, the field is live
                f = _feed(a, p, (0.0, 0.0, 0.5), (0.0, 1e-3 * (k % 2), -9.81), (20.0 + 1e-3 * (k % 2), 0.0, 40.0))[0]
            if f:
                break
            a[3:6] = [1.0 + 0.01 * (k + 1), 2.0, 3.0]      # the bias filter learning from it meanwhile
        assert f, which
        assert a[3:6] == [1.0, 2.0, 3.0] or a[3:6] == [1.01, 2.0, 3.0], (which, a[3:6])


def test_a_gap_restarts_the_gyro_repetition():
    a, p = _detector()
    _feed(a, p, (0.0, 0.0, 2.0 + 1e-6), (0.0, 0.0, -9.81), (20.0, 0.0, 40.0))
    flags = [_feed(a, p, (0.0, 0.0, 2.0), (0.0, 1e-3 * (k % 2), -9.81), (20.0 + 1e-3 * (k % 2), 0.0, 40.0))[0]
             for k in range(60)]
    assert flags[-1]
    assert not _feed(a, p, (0.0, 0.0, 2.0), (0.0, 0.0, -9.81), (20.0, 0.0, 40.0), dt=5.0)[0]     # a gap
    after = [_feed(a, p, (0.0, 0.0, 2.0), (0.0, 1e-3 * (k % 2), -9.81), (20.0 + 1e-3 * (k % 2), 0.0, 40.0))[0]
             for k in range(10)]
    assert not any(after)


def test_a_field_without_a_sample_is_judged_on_the_next_sample():
    """A field given once, then no sample (NaN) for 0.4 s while the live gyro turns it by more
    than 5° (0.5 rad/s about x): the repetition goes on, but neither field is stale on a step
    without a sample; the next sample of the same value is stale at once."""
    a, p = _detector()
    acc, mag, none = (0.0, 0.0, -9.81), (20.0, 0.0, 40.0), (math.nan,) * 3
    g = lambda k: (0.5 + 1e-6 * (k % 2), 0.0, 0.0)      # noqa: E731  (a live gyro)
    assert _feed(a, p, g(0), acc, mag)[1:] == (False, False)
    flags = [_feed(a, p, g(k), none, none)[1:] for k in range(1, 41)]
    assert not any(f[0] or f[1] for f in flags)
    assert a[stale._TA] >= stale.STALE_TIME and a[stale._TM] >= stale.STALE_TIME
    assert _feed(a, p, g(41), acc, mag)[1:] == (True, True)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_one_nan_component_is_no_sample(axis):
    """A field with one NaN component (any axis) is no sample either: between samples of the same
    value it does not restart the repetition, which is found stale (on a sample) within 0.3 s."""
    a, p = _detector()
    acc, mag = (0.0, 0.0, -9.81), (20.0, 0.0, 40.0)
    part = lambda v: tuple(math.nan if i == axis else c for i, c in enumerate(v))   # noqa: E731
    flags = []
    for k in range(40):
        full = k % 2 == 0
        flags.append((full, _feed(a, p, (0.5 + 1e-6 * (k % 2), 0.0, 0.0), acc if full else part(acc),
                                  mag if full else part(mag))[1:]))
    for which in (0, 1):
        first = next(k for k, (full, f) in enumerate(flags) if f[which])
        assert flags[first][0] and first <= 30, (which, first)
