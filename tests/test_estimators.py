"""Properties every estimator shares: convergence, batch = loop, bad input, state I/O."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import Status
from fieldahrs.metrics import quat_errors
from fieldahrs.sim.synthetic import constant_rotation, from_rates, tumbling

from conftest import ALL

BOTH = [(cls, bc) for cls in ALL for bc in (False, True)]
IDS = [f"{c.name}{'-bias' if bc else ''}" for c, bc in BOTH]


@pytest.mark.parametrize("cls", ALL, ids=[c.name for c in ALL])
def test_converges_to_truth_noise_free_constant_rate(cls):
    m = constant_rotation([0.05, -0.04, 0.1], duration=300.0, x0=(0.1, -0.2, 1.0))
    est = cls(x0=(0.6, 0.4, -1.5))        # 30°, 23°, 143° off
    assert np.degrees(quat_errors(est.quaternion[None], m.quat[:1])[0][0]) > 30
    r = fa.run(est, m.gyro, m.acc, m.mag, m.dt)
    err = np.degrees(quat_errors(r.quat, m.quat)[0])
    assert err[-1000:].max() < 0.05, err[-1000:].max()


@pytest.mark.parametrize("cls,bc", BOTH, ids=IDS)
def test_batch_equals_per_sample_loop(cls, bc, rng):
    m = tumbling(duration=5.0, mag_bias=(4.0, -3.0, 6.0))
    gyro = m.gyro + rng.normal(scale=0.01, size=m.gyro.shape)
    dt = m.dt * (1 + 0.1 * rng.uniform(-1, 1, len(m.t)))
    a, b = cls(bias_compensation=bc), cls(bias_compensation=bc)
    r = fa.run(a, gyro, m.acc, m.mag, dt)
    loop = np.array([b.step(g, ac, mg, d) for g, ac, mg, d in zip(gyro, m.acc, m.mag, dt)])
    np.testing.assert_allclose(r.euler, loop, atol=1e-12, rtol=0)
    np.testing.assert_allclose(r.quat[-1], b.quaternion, atol=1e-12, rtol=0)
    np.testing.assert_allclose(r.mag_bias[-1], b.mag_bias, atol=1e-12, rtol=0)
    assert r.status[-1] == b.status
    if cls.has_covariance:
        np.testing.assert_allclose(r.std[-1], b.euler_std, atol=1e-12)


@pytest.mark.parametrize("cls,bc", BOTH, ids=IDS)
def test_state_round_trip_is_bit_exact(cls, bc):
    m = tumbling(duration=6.0, mag_bias=(4.0, -3.0, 6.0))
    est = cls(bias_compensation=bc)
    for k in range(200):
        est.step(m.gyro[k], m.acc[k], m.mag[k], m.dt)
    saved = est.get_state()
    first = [est.step(m.gyro[k], m.acc[k], m.mag[k], m.dt) for k in range(200, 400)]
    est.set_state(saved)
    again = [est.step(m.gyro[k], m.acc[k], m.mag[k], m.dt) for k in range(200, 400)]
    assert first == again


def _noisy(m, rng):
    return (m.gyro + rng.normal(scale=0.005, size=m.gyro.shape),
            m.acc + rng.normal(scale=0.05, size=m.acc.shape),
            m.mag + rng.normal(scale=0.3, size=m.mag.shape))


@pytest.mark.parametrize("cls", [fa.FM, fa.EKF, fa.SR], ids=["FM", "EKF", "SR"])
def test_covariance_stays_symmetric_positive_definite(cls, rng):
    m = tumbling(duration=300.0, amplitude=0.3)
    g, a, mg = _noisy(m, rng)
    est = cls(bias_compensation=True)
    min_eig = np.inf
    for k in range(len(m.t)):
        est.step(g[k], a[k], mg[k], m.dt)
        if k % 97 == 0:
            P = est.P
            assert np.array_equal(P, P.T)
            min_eig = min(min_eig, np.linalg.eigvalsh(P).min())
            assert np.all(np.linalg.eigvalsh(est.bias_filter.P) > 0)
        assert not est.status & Status.COV_RESET
    assert min_eig > 0
    assert np.all(np.isfinite(est.euler))


@pytest.mark.parametrize("cls", ALL, ids=[c.name for c in ALL])
def test_initialises_from_first_valid_fields(cls):
    m = constant_rotation([0.0, 0.0, 0.0], duration=0.05, x0=(0.2, -0.3, 2.5))
    est = cls()
    est.step(m.gyro[0], m.acc[0], [np.nan, 0, 0], m.dt)
    assert est.status & Status.NOT_INITIALISED and est.status & Status.MAG_INVALID
    assert est.attitude == (0.0, 0.0, 0.0)
    est.step(m.gyro[1], m.acc[1], m.mag[1], m.dt)
    assert est.initialised
    np.testing.assert_allclose(est.euler, m.euler[1], atol=1e-12)


BAD = {
    "gyro_nan": (dict(gyro=[np.nan, 0, 0]), Status.GYRO_INVALID),
    "gyro_inf": (dict(gyro=[0, np.inf, 0]), Status.GYRO_INVALID),
    "acc_nan": (dict(acc=[np.nan, 0, -9.8]), Status.ACC_INVALID),
    "acc_zero": (dict(acc=[0.0, 0.0, 0.0]), Status.ACC_INVALID),
    "acc_far_from_g": (dict(acc=[0.0, 0.0, -30.0]), Status.ACC_NORM),
    "mag_inf": (dict(mag=[np.inf, 0, 0]), Status.MAG_INVALID),
    "mag_zero": (dict(mag=[0.0, 0.0, 0.0]), Status.MAG_INVALID),
    "dt_zero": (dict(dt=0.0), Status.DT_INVALID),
    "dt_negative": (dict(dt=-0.01), Status.DT_INVALID),
    "dt_nan": (dict(dt=np.nan), Status.DT_INVALID),
    "dt_huge": (dict(dt=1e9), Status.DT_GAP),
    "dt_inf": (dict(dt=np.inf), Status.DT_GAP),
    "all_nan": (dict(gyro=[np.nan] * 3, acc=[np.nan] * 3, mag=[np.nan] * 3),
                Status.GYRO_INVALID | Status.ACC_INVALID | Status.MAG_INVALID),
}


@pytest.mark.parametrize("bc", [False, True], ids=["raw", "bias"])
@pytest.mark.parametrize("cls", ALL, ids=[c.name for c in ALL])
@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_is_flagged_never_nan_and_recovers(cls, bc, case):
    # FMQ corrects with 9-10 s time constants (the others 1-4 s): give it longer to recover
    m = tumbling(duration=90.0 if cls is fa.FMQ else 40.0, amplitude=0.2)
    est = cls(bias_compensation=bc)
    bad, flag = BAD[case]
    n_bad = range(1000, 1100)
    # FMQ's low-pass takes about 3 time constants to forget a disturbance, and it keeps the
    # accelerometer out for acc_hold x acc_lowpass more (4 s + 6 s with the defaults)
    quiet = 1100 + (round((est.acc_hold + 3.0) * est.acc_lowpass / m.dt) if cls is fa.FMQ else 100)
    for k in range(len(m.t)):
        s = dict(gyro=m.gyro[k], acc=m.acc[k], mag=m.mag[k], dt=m.dt)
        if k in n_bad:
            s.update(bad)
        out = est.step(s["gyro"], s["acc"], s["mag"], s["dt"])
        assert all(math.isfinite(v) for v in out)
        assert np.all(np.isfinite(est.quaternion))
        if k in n_bad:
            assert est.status & flag == flag, (k, Status(est.status))
        elif k > quiet:
            assert est.status == 0
    err = np.degrees(quat_errors(est.quaternion[None], m.quat[-1][None])[0][0])
    assert err < 0.5, err


@pytest.mark.parametrize("cls", ALL, ids=[c.name for c in ALL])
def test_saturated_sensors_are_flagged(cls):
    m = constant_rotation([0.0, 0.0, 0.1], duration=1.0)
    est = cls(gyro_range=0.5, acc_range=20.0, mag_range=60.0)
    est.step(m.gyro[0], m.acc[0], m.mag[0], m.dt)
    est.step([0.0, 0.0, 0.6], m.acc[1], m.mag[1], m.dt)
    assert est.status & (Status.GYRO_INVALID | Status.SATURATED) == Status.GYRO_INVALID | Status.SATURATED
    est.step(m.gyro[2], [0.0, 0.0, -20.0], [60.0, 0.0, 0.0], m.dt)
    assert est.status & Status.ACC_INVALID and est.status & Status.MAG_INVALID
    est.step(m.gyro[3], m.acc[3], m.mag[3], m.dt)
    assert est.status == 0


@pytest.mark.parametrize("cls", ALL, ids=[c.name for c in ALL])
def test_pitch_through_90_degrees_no_nan(cls):
    # pitch up at 0.5 rad/s through +90° and beyond
    n, dt = 600, 0.01
    w = np.tile([0.0, 0.5, 0.0], (n, 1))
    m = from_rates(w, dt, x0=(0.0, 1.2, 0.3))
    est = cls(x0=(0.0, 1.2, 0.3))
    r = fa.run(est, m.gyro, m.acc, m.mag, m.dt)
    assert np.all(np.isfinite(r.euler)) and np.all(np.isfinite(r.quat))
    assert np.all(np.abs(r.euler[:, 1]) <= math.pi / 2)
    if cls not in (fa.NECF, fa.FMQ):            # the quaternion filters have no singularity to guard
        assert np.any(r.status & Status.PITCH_GUARD)
    # once away from the singularity the estimate is right again
    err = np.degrees(quat_errors(r.quat[-50:], m.quat[-50:])[0])
    assert err.max() < 5.0, err.max()


@pytest.mark.parametrize("cls", ALL, ids=[c.name for c in ALL])
@pytest.mark.parametrize("kw,name", [({"mag_ref": (0, 0, 0)}, "mag_ref"), ({"mag_ref": (1, np.nan, 0)}, "mag_ref"),
                                     ({"dt_max": 0}, "dt_max"), ({"gravity": -9.8}, "gravity"),
                                     ({"x0": (0, 0)}, "x0"), ({"acc_tol": np.nan}, "acc_tol")])
def test_bad_configuration_is_named(cls, kw, name):
    with pytest.raises(ValueError, match=name):
        cls(**kw)


def test_bad_filter_noise_is_named():
    with pytest.raises(ValueError, match=r"Q\[1\]"):
        fa.FM(Q=(1e-6, -1.0, 1e-6))
    with pytest.raises(ValueError, match="r_mag"):
        fa.FM(r_mag=0.0)
    with pytest.raises(ValueError, match="tau"):
        fa.CF(tau=-1)
    with pytest.raises(ValueError, match="kp"):
        fa.NECF(kp=np.nan)


def test_run_checks_shapes():
    with pytest.raises(ValueError, match="acc"):
        fa.run(fa.FM(), np.zeros((5, 3)), np.zeros((4, 3)), np.zeros((5, 3)), 0.01)


def test_bias_compensation_removes_hard_iron_yaw_error():
    """With a large hard-iron bias FM's heading is wrong without compensation and right with it."""
    b = (12.0, -9.0, 15.0)
    m = tumbling(duration=200.0, amplitude=0.3, mag_bias=b)
    head = {}
    for bc in (False, True):
        r = fa.run(fa.FM(bias_compensation=bc), m.gyro, m.acc, m.mag, m.dt)
        head[bc] = np.degrees(quat_errors(r.quat, m.quat)[0][-3000:]).max()
    assert head[False] > 5.0
    assert head[True] < 0.3
