"""Property-based fault tests: random sequences of faulty samples through every estimator, and the
fault campaign's classes with random parameters.

Whatever the sequence (NaN, ±Inf, 1e30, zero vectors, frozen sensors; dt of 0, NaN, 1e-9 and 100 s):
no output is ever non-finite, P stays symmetric positive definite, every invalid sample sets a bit
of ``status``, and the state saved in the middle of the sequence continues bit for bit.
"""
import math

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis", reason="hypothesis is a test dependency: pip install -e '.[test]'")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import fieldahrs as fa  # noqa: E402
from fieldahrs.sim.synthetic import tumbling  # noqa: E402

MOTION = tumbling(duration=6.0, mag_bias=(6.0, -4.0, 9.0))
WARM = 150
KINDS = ("clean", "nan", "inf", "-inf", "huge", "zero", "frozen")
DTS = (0.01, 0.01, 0.01, 0.0, math.nan, 1e-9, 100.0)
ESTIMATORS = [(fa.FM, {}), (fa.FM, {"bias_compensation": True}), (fa.FM, {"bias_compensation": True,
                                                                          "horizontal_mag": True}),
              (fa.EKF, {"bias_compensation": True}), (fa.CF, {}), (fa.NECF, {"bias_compensation": True}),
              (fa.SR, {"bias_compensation": True}), (fa.FMQ, {})]
sample = st.tuples(st.sampled_from(KINDS), st.sampled_from(KINDS), st.sampled_from(KINDS),
                   st.integers(0, 2), st.sampled_from(DTS))


def corrupt(kind, v, prev, axis):
    v = list(v)
    if kind == "clean":
        return v, False
    if kind == "frozen":
        return list(prev), False
    if kind == "zero":
        return [0.0, 0.0, 0.0], True
    v[axis] = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "huge": 1e30}[kind]
    return v, True


def build(seq):
    """Inputs and whether each sample is invalid (gyro zero is a valid reading)."""
    rows, bad = [], []
    prev = [MOTION.gyro[WARM], MOTION.acc[WARM], MOTION.mag[WARM]]
    for j, (kg, ka, km, axis, dt) in enumerate(seq):
        k = WARM + j
        g, bg = corrupt(kg, MOTION.gyro[k], prev[0], axis)
        a, ba = corrupt(ka, MOTION.acc[k], prev[1], axis)
        m, bm = corrupt(km, MOTION.mag[k], prev[2], axis)
        bg = bg and kg != "zero"
        rows.append((g, a, m, dt))
        bad.append(bg or ba or bm or not dt > 0 or math.isnan(dt) or dt > 1.0)
        prev = [g, a, m]
    return rows, bad


def outputs(est):
    return np.concatenate([est.euler, est.quaternion, est.mag_bias])


@pytest.mark.parametrize("cls,kw", ESTIMATORS, ids=[f"{c.name}{'+bias' if k.get('bias_compensation') else ''}"
                                                     f"{'+hor' if k.get('horizontal_mag') else ''}"
                                                     for c, k in ESTIMATORS])
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seq=st.lists(sample, min_size=4, max_size=40), cut=st.floats(0.0, 1.0))
def test_random_faults(cls, kw, seq, cut):
    est = cls(**kw)
    fa.run(est, MOTION.gyro[:WARM], MOTION.acc[:WARM], MOTION.mag[:WARM], 0.01)
    rows, bad = build(seq)
    mid = min(int(cut * len(rows)), len(rows) - 1)
    saved = None
    after = []
    for j, (g, a, m, dt) in enumerate(rows):
        if j == mid:
            saved = est.get_state()
        est.step(g, a, m, dt)
        out = outputs(est)
        assert np.all(np.isfinite(out)), (j, rows[j], out)
        if bad[j]:
            assert est.status != 0, (j, rows[j])
        if est.has_covariance:
            P = est.P
            assert np.array_equal(P, P.T)
            assert np.all(np.linalg.eigvalsh(P) > 0), (j, np.linalg.eigvalsh(P))
        if j >= mid:
            after.append((out, est.status))
    twin = cls(**kw)
    twin.set_state(saved)
    for j in range(mid, len(rows)):
        g, a, m, dt = rows[j]
        twin.step(g, a, m, dt)
        out, status = after[j - mid]
        assert np.array_equal(outputs(twin).view(np.int64), out.view(np.int64)), j
        assert twin.status == status


# ------------------------------------------------------------------ the fault campaign's classes
from fieldahrs.studies import campaign as C  # noqa: E402

_TRAJ, _DATA = C.scenario(90.0, 0)
#: the classes whose every episode must show in ``status`` (a bit while it lasts or within 2.5 s:
#: the stale test's 0.25 s, the gates' 2 s timeout)
FLAGGED = {"mag_frozen", "gyro_stuck", "acc_stuck", "mag_zero", "body_magnet", "mag_sign_flip", "gyro_glitch"}


@settings(max_examples=80, deadline=None)
@given(name=st.sampled_from(sorted(C.CLASSES)), method=st.sampled_from(["FM+bias", "FMQ"]),
       start=st.floats(15.0, 30.0), scale=st.floats(0.5, 1.5), length=st.floats(0.5, 2.0),
       sign=st.sampled_from([-1.0, 1.0]), direction=st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(
           lambda d: sum(c * c for c in d) > 0.01), axis=st.integers(0, 2), mask=st.booleans())
def test_every_fault_class_keeps_the_outputs_finite_and_is_seen(name, method, start, scale, length, sign, direction,
                                                                 axis, mask):
    """Any fault of the campaign's classes, with its magnitude, duration, start, direction and
    axis drawn (the ranges of ``fieldahrs faults --seed``), with a 10 Hz or a 100 Hz magnetometer:
    every output and its std is finite, the std positive, and the sensor faults that make the
    data inconsistent (stale, zero, a magnet, a wrong sign, a glitch) show in ``status`` while
    they last."""
    c = C.CLASSES[name]
    p = dict(c.nominal)
    for k in p:
        if k == "duration":
            p[k] = p[k] * length * (0.5 if name in ("hard_iron_ramp", "mag_sign_flip", "mag_frozen") else 1.0)
        elif k == "magnitude":
            p[k] = p[k] * scale * (sign if c.signed else 1.0)
        elif k == "direction":
            p[k] = direction
        elif k == "axis":
            p[k] = axis
    if name == "world_magnet":
        p["euler"] = _TRAJ.euler
    g, a, m = _DATA.gyro.copy(), _DATA.acc.copy(), _DATA.mag.copy()
    k0 = int(start * C.RATE)
    n = c.func(g, a, m, k0, C.RATE, **p)
    est = (fa.FM(mag_ref=_DATA.mag_ref, bias_compensation=True) if method == "FM+bias"
           else fa.FMQ(mag_ref=_DATA.mag_ref))
    mv = (np.arange(len(g)) % 10 == 0) if mask else None
    r = fa.run(est, g, a, m, _DATA.dt, mag_valid=mv)
    for v in (r.euler, r.quat, r.mag_bias, r.std):
        assert np.all(np.isfinite(v))
    assert np.all(r.std > 0.0)
    if name in FLAGGED and n > 0:
        assert np.any(r.status[k0:k0 + n + int(2.5 * C.RATE)] != 0), (name, p)
