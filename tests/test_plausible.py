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
