"""fieldahrs.base: the estimators' public predict()/update() (predict gives the prior, update the
posterior, update needs a predict) and run() with masks of the steps without a new sample."""
import numpy as np
import pytest

import fieldahrs as fa


def test_predict_gives_the_prior_and_update_the_posterior():
    est = fa.FM(mag_ref=(30.0, 0.0, 40.0))
    est.step((0.0, 0.0, 0.0), (0.0, 0.0, -9.80665), (30.0, 0.0, 40.0), 0.01)
    P0 = est.P.copy()
    roll, pitch, yaw = est.predict((0.0, 0.0, 0.5), 0.1)
    assert yaw == pytest.approx(0.05, abs=1e-12) and roll == 0.0 and pitch == 0.0   # eq. (9): ψ + r dt
    assert np.all(np.diag(est.P) > np.diag(P0))                                   # eq. (10): P grows
    P_prior = est.P.copy()
    est.update((0.0, 0.0, -9.80665), (30.0, 0.0, 40.0))
    assert abs(est.yaw) < 0.05 and np.all(np.diag(est.P) < np.diag(P_prior))      # pulled back, surer
    assert est.y.shape == (6,) and est.S.shape == (6, 6) and est.K.shape == (3, 6)


def test_update_without_predict_is_refused():
    est = fa.FM()
    with pytest.raises(RuntimeError, match="predict"):
        est.update((0.0, 0.0, -9.80665), (30.0, 0.0, 40.0))
    est.predict((0.0, 0.0, 0.0), 0.01)
    est.update((0.0, 0.0, -9.80665), (30.0, 0.0, 40.0))
    with pytest.raises(RuntimeError):                      # one update per predict
        est.update((0.0, 0.0, -9.80665), (30.0, 0.0, 40.0))


# ------------------------------------------------------------------ a sensor without a new sample
MAG_INVALID, MAG_STALE = int(fa.Status.MAG_INVALID), int(fa.Status.MAG_STALE)


@pytest.fixture(scope="module")
def circle():
    """Five minutes of the fault campaign's circle (±10° roll/pitch, an 11 µT hard iron, 100 Hz)."""
    from fieldahrs.studies.campaign import scenario
    traj, d = scenario(300.0, seed=0)
    return traj, d


@pytest.mark.parametrize("cls", [fa.FM, fa.FMQ, fa.EKF, fa.CF, fa.NECF, fa.SR], ids=lambda c: c.__name__)
def test_run_with_masks_is_step_with_none_and_ignores_the_values(cls):
    """``run(..., acc_valid, mag_valid)`` gives ``step`` with None bit for bit, whatever the masked
    rows hold (NaN or 1e30), and no INVALID bit on them; a masked NaN is not a fault."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=20.0, mag_bias=(6.0, -4.0, 9.0))
    n = len(m.gyro)
    mv = np.arange(n) % 10 == 0
    av = np.arange(n) % 4 != 3
    kw = {"bias_compensation": True} if cls in (fa.FM, fa.FMQ, fa.EKF) else {}
    junk_acc, junk_mag = m.acc.copy(), m.mag.copy()
    junk_acc[~av] = 1e30
    junk_mag[~mv] = np.nan
    r = fa.run(cls(**kw), m.gyro, junk_acc, junk_mag, m.dt, acc_valid=av, mag_valid=mv)
    est = cls(**kw)
    eul, st = [], []
    for k in range(n):
        eul.append(est.step(m.gyro[k], m.acc[k] if av[k] else None, m.mag[k] if mv[k] else None, m.dt))
        st.append(est.status)
    assert np.asarray(eul).tobytes() == r.euler.tobytes()
    assert np.array_equal(np.asarray(st), r.status)
    assert not (r.status & (MAG_INVALID | int(fa.Status.ACC_INVALID))).any()
    assert r.status[-1] == est.status
    # the same rows as NaN without the masks: the same floats, with the fault bits
    nan_acc, nan_mag = m.acc.copy(), m.mag.copy()
    nan_acc[~av] = np.nan
    nan_mag[~mv] = np.nan
    f = fa.run(cls(**kw), m.gyro, nan_acc, nan_mag, m.dt)
    assert f.euler.tobytes() == r.euler.tobytes()
    assert (f.status[~mv] & MAG_INVALID).all()


@pytest.mark.parametrize("cls", [fa.FM, fa.FMQ], ids=lambda c: c.__name__)
def test_a_10hz_magnetometer_keeps_attitude_and_hard_iron(circle, cls):
    """A 10 Hz magnetometer on the 100 Hz IMU (mag_valid on every tenth step): after the first
    100 s the attitude error stays within 3° and the hard iron within 3 µT of the truth (measured:
    FM 2.7° / 1.2 µT, FMQ 0.5° / 0.8 µT, the same as at 100 Hz within 0.3°)."""
    traj, d = circle
    n = len(d.gyro)
    mv = np.arange(n) % 10 == 0
    r = fa.run(cls(bias_compensation=True, mag_ref=d.mag_ref), d.gyro, d.acc, d.mag, d.dt, mag_valid=mv)
    k = n // 3
    err = np.degrees(np.abs(fa.rotation.wrap_angle_array(r.euler[k:] - traj.euler[k:])))
    assert err.max() < 3.0
    assert np.linalg.norm(r.mag_bias[k:] - d.mag_bias, axis=1).max() < 3.0
    assert not (r.status & MAG_INVALID).any()


def test_a_frozen_10hz_magnetometer_is_stale():
    """A magnetometer that repeats its value at 10 Hz (the steps between masked) is found stale as
    one at 100 Hz is: the steps without a sample do not restart its repetition."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=20.0)
    n = len(m.gyro)
    mv = np.arange(n) % 10 == 0
    mag = m.mag.copy()
    mag[1000:1500] = mag[1000]
    r = fa.run(fa.FM(bias_compensation=True), m.gyro, m.acc, mag, m.dt, mag_valid=mv)
    stale = np.flatnonzero(r.status & MAG_STALE)
    assert len(stale) and 1000 < stale[0] < 1000 + 60        # within stale_time and a sample
    assert not (r.status[1600:] & MAG_STALE).any()


@pytest.mark.parametrize("bad", [np.ones(5, bool), np.full(2000, 2), np.full(2000, 0.5), [[True]] * 2000])
def test_a_mask_of_the_wrong_shape_or_type_is_refused(bad):
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=20.0)
    with pytest.raises(ValueError, match="mag_valid must be N=2000 booleans"):
        fa.run(fa.FM(), m.gyro, m.acc, m.mag, m.dt, mag_valid=bad)


def test_run_with_masks_leaves_the_estimator_with_the_last_rows_status():
    """The estimator after a masked run has the status of its last row, which has no MAG_INVALID
    for a masked field (the status the next step starts from; what the FMU publishes)."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=2.0, mag_bias=(6.0, -4.0, 9.0))
    n = len(m.gyro)
    mv = np.arange(n) % 10 == 0                        # the last row (199) has no sample
    est = fa.FM(bias_compensation=True)
    r = fa.run(est, m.gyro, m.acc, m.mag, m.dt, mag_valid=mv)
    assert not mv[-1] and est.status == int(r.status[-1]) and not est.status & MAG_INVALID


def test_a_frozen_accelerometer_at_a_lower_rate_is_stale():
    """An accelerometer given on every 4th step (acc_valid) that repeats its value is stale as a
    frozen magnetometer is: the masked steps are no sample (NaN), not some value, so they do not
    restart its repetition."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=20.0)
    n = len(m.gyro)
    av = np.arange(n) % 4 == 0
    acc = m.acc.copy()
    acc[1000:1500] = acc[1000]
    r = fa.run(fa.FM(bias_compensation=True), m.gyro, acc, m.mag, m.dt, acc_valid=av)
    stale = np.flatnonzero(r.status & int(fa.Status.ACC_STALE))
    assert len(stale) and 1000 < stale[0] < 1000 + 60 and not (r.status[1600:] & int(fa.Status.ACC_STALE)).any()


def test_positive_says_whether_inf_is_allowed():
    """checks._positive's message names what it takes: "finite" only where inf is refused."""
    from fieldahrs.checks import _positive
    with pytest.raises(ValueError, match=r"^t must be a positive \(or inf\) number, got -1$"):
        _positive("t", -1, allow_inf=True)
    with pytest.raises(ValueError, match=r"^t must be a non-negative finite number, got inf$"):
        _positive("t", float("inf"), allow_zero=True)
    assert _positive("t", float("inf"), allow_inf=True) == float("inf")
