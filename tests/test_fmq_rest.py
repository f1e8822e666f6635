"""FMQ: rest detection with gyro-bias estimation at rest, translation, magnetometer lag."""
import numpy as np

import fieldahrs as fa
from fieldahrs.metrics import quat_errors
from fieldahrs.rest import RestDetector
from fieldahrs.rotation import quat_to_dcm
from fieldahrs.sim.synthetic import from_rates, ideal_imu, tumbling


def test_rest_detector_thresholds():
    det = RestDetector()
    dt = 0.01
    still = [det.update((0.004, -0.002, 0.006), (0.0, 0.0, -9.81), dt) for _ in range(200)]
    assert not any(still[:149]) and all(still[151:])      # rest after min_time = 1.5 s
    assert not det.update((0.2, 0.0, 0.0), (0.0, 0.0, -9.81), dt)   # a turn ends it
    det.reset()
    # a constant rate above bias_clip (2 °/s) is a turn, not a bias
    assert not any(det.update((0.05, 0.0, 0.0), (0.0, 0.0, -9.81), dt) for _ in range(300))
    assert not det.update((0.0, 0.0, 0.0), None, dt)


def _rest_after_motion(step):
    """60 s of tumbling, then 20 s at rest during which the gyro bias steps by ``step`` (rad/s)."""
    rate = 100.0
    m = tumbling(duration=60.0, rate=rate, amplitude=0.3)
    w = np.vstack([m.gyro, np.zeros((2000, 3))])
    mo = from_rates(w, 1.0 / rate)
    rng = np.random.default_rng(3)
    b0 = np.array([0.004, -0.003, 0.005])
    bias = np.tile(b0, (len(w), 1))
    bias[6000:] += step
    gyro = w + bias + rng.normal(scale=1e-4 * np.sqrt(rate), size=w.shape)    # 1e-4 rad/s/√Hz
    acc = mo.acc + rng.normal(scale=0.02, size=w.shape)
    mag = mo.mag + rng.normal(scale=0.2, size=w.shape)
    return mo, gyro, acc, mag, bias


def test_rest_pins_a_gyro_bias_step():
    step = np.array([0.006, -0.005, 0.008])                # 0.3-0.5 °/s, at the start of the rest
    mo, gyro, acc, mag, bias = _rest_after_motion(step)
    errs = {}
    for rest in (True, False):
        est = fa.FMQ(bias_compensation=False, rest=rest)
        fa.run(est, gyro, acc, mag, mo.dt)
        errs[rest] = np.abs(est.gyro_bias_estimate - bias[-1]).max()
        if rest:
            assert est.rest.rest
    assert errs[True] < 3e-4                               # 0.017 °/s after 20 s at rest
    assert errs[False] > 5 * errs[True]


def test_rest_bias_converges_within_five_seconds_of_detection():
    """The same 0.3-0.5 °/s gyro-bias step at the start of a rest: the detector needs min_time
    (1.5 s) plus its low-pass's settling; from the sample it declares rest, the bias estimate is
    within 0.02 °/s of the truth on every axis 5 s later (each gyro sample is a measurement of
    the bias with rest_gyro_noise²/Δt: the std after T s is rest_gyro_noise/√T, 0.004 °/s at
    5 s, the rest is the step's transient).  Without rest detection it is still 0.4 °/s off."""
    step = np.array([0.006, -0.005, 0.008])
    mo, gyro, acc, mag, bias = _rest_after_motion(step)
    err = {}
    for rest in (True, False):
        est = fa.FMQ(bias_compensation=False, rest=rest)
        first, e = None, []
        for k in range(len(gyro)):
            est.step(gyro[k], acc[k], mag[k], mo.dt)
            e.append(np.abs(est.gyro_bias_estimate - bias[k]).max())
            if rest and first is None and est.rest.rest:
                first = k
        err[rest] = (first, np.array(e))
    first, e = err[True]
    assert 6000 < first < 6000 + 300                        # within 3 s of the rest's start
    assert e[first + 500] < np.radians(0.02)
    assert err[False][1][first + 500] > np.radians(0.3)


def test_hard_iron_held_at_rest():
    mo, gyro, acc, mag, _ = _rest_after_motion(np.zeros(3))
    mag = mag + np.array([12.0, -8.0, 5.0])
    est = fa.FMQ(rest=True)
    applied = []
    for k in range(len(gyro)):
        est.step(gyro[k], acc[k], mag[k], mo.dt)
        applied.append(est.applied_mag_bias)
    applied = np.array(applied)
    rest = applied[6300:]                                   # well inside the rest phase
    assert np.ptp(rest, axis=0).max() == 0.0               # frozen while resting
    np.testing.assert_allclose(rest[-1], [12.0, -8.0, 5.0], atol=1.0)


def test_translation_low_pass_removes_a_known_acceleration():
    """Back-and-forth translation north, 3 m/s² at 0.5 Hz starting at rest at t = 10 s, slow
    yaw: the inertially fixed low-pass of dv/dt leaves about Δv/τ of it."""
    rate = 100.0
    n = 6000
    t = np.arange(n) / rate
    w = np.zeros((n, 3))
    w[:, 2] = 0.05 * np.sin(0.1 * t)
    mo = from_rates(w, 1.0 / rate, x0=(0.05, -0.03, 0.0))
    lin = np.zeros((n, 3))
    lin[:, 0] = 3.0 * np.sin(2 * np.pi * 0.5 * t) * (t > 10.0)
    acc, mag = ideal_imu(mo.quat, lin_acc_ned=lin)
    inc = {}
    for lp in (3.0, 1.0):
        r = fa.run(fa.FMQ(bias_compensation=False, acc_lowpass=lp), mo.gyro, acc, mag, mo.dt)
        inc[lp] = np.degrees(quat_errors(r.quat[1000:], mo.quat[1000:])[2]).max()
    # the low-passed acceleration is at most about Δv/τ (Δv = A/ω = 0.95 m/s, the mean
    # velocity the sine starts with): a tilt bound of Δv/(gτ)
    dv = 3.0 / (2 * np.pi * 0.5)
    assert inc[3.0] < np.degrees(dv / (9.81 * 3.0))          # 1.86°; measured 1.30°
    assert inc[1.0] > 1.3 * inc[3.0]                        # measured 1.83°


def test_mag_delay_models_a_lagged_magnetometer_for_the_bias_filter():
    """The magnetometer sees the field of 3 samples ago; with mag_delay the §3.2 filter's model
    is exact and its hard-iron estimate lands on the true one."""
    rate = 100.0
    m = tumbling(duration=120.0, rate=rate, amplitude=1.5, mag_bias=(15.0, -10.0, 6.0))
    lag = 3
    mag = np.vstack([np.repeat(m.mag[:1], lag, 0), m.mag[:-lag]])
    err = {}
    for d in (lag / rate, 0.0):
        est = fa.FMQ(mag_delay=d, ellipsoid=False, rest=False)
        fa.run(est, m.gyro, m.acc, mag, m.dt)
        err[d] = np.abs(est.mag_bias - np.array([15.0, -10.0, 6.0])).max()
    assert err[lag / rate] < 0.2
    assert err[0.0] > 3 * err[lag / rate]


def test_state_round_trip_with_rest_and_delay():
    mo, gyro, acc, mag, _ = _rest_after_motion(np.zeros(3))
    a = fa.FMQ(mag_delay=0.03)
    for k in range(6500):
        a.step(gyro[k], acc[k], mag[k], mo.dt)
    st = a.get_state()
    b = fa.FMQ(mag_delay=0.03)
    b.set_state(st)
    for k in range(6500, 6800):
        ea = a.step(gyro[k], acc[k], mag[k], mo.dt)
        eb = b.step(gyro[k], acc[k], mag[k], mo.dt)
        assert ea == eb


def _translating(n, rate, lin_of_t, x0=(0.05, -0.03, 0.3), amplitude=0.3):
    """Slow tumbling from x0 with the non-gravity acceleration ``lin_of_t(t)`` (NED, (N,3))."""
    t = np.arange(n) / rate
    w = amplitude * np.stack([np.sin(0.31 * t), np.cos(0.17 * t), 0.6 + 0.4 * np.sin(0.05 * t + 1.0)], axis=1)
    mo = from_rates(w, 1.0 / rate, x0=x0)
    acc, mag = ideal_imu(mo.quat, lin_acc_ned=lin_of_t(t))
    return t, mo, acc, mag


def test_two_stage_low_pass_leaves_the_theoretical_residue_of_an_oscillation():
    """A horizontal acceleration A cos ωt (A = 6 m/s², 1 Hz) seen through the inertially fixed
    low-pass of acc_lowpass τ = 1 s: the residue in the world frame is A|G(iω)|, one stage
    :math:`1/\\sqrt{1 + (\\omega\\tau)^2}` (0.95 m/s², a 5.5° tilt of the measured vertical),
    two stages of τ/2 :math:`1/(1 + (\\omega\\tau/2)^2)` (0.55 m/s², 3.2°); the low-passed vector
    (turned back to NED with the true attitude) shows both within 3 %."""
    rate, n, f, A = 100.0, 4000, 1.0, 6.0
    om = 2 * np.pi * f
    t, mo, acc, mag = _translating(n, rate, lambda t: np.stack([A * np.cos(om * t), 0 * t, 0 * t], axis=1))
    for order, gain in ((1, 1.0 / np.sqrt(1.0 + om ** 2)), (2, 1.0 / (1.0 + (om / 2) ** 2))):
        est = fa.FMQ(bias_compensation=False, acc_lowpass=1.0, acc_lowpass_order=order)
        o = fa.fmq._FN2 if order == 2 else fa.fmq._FN
        res = np.empty((n, 3))
        for k in range(n):
            est.step(mo.gyro[k], acc[k], mag[k], mo.dt)
            res[k] = quat_to_dcm(mo.quat[k]) @ np.array(est._xs[o:o + 3]) + (0.0, 0.0, fa.GRAVITY)
        amp = np.sqrt(2.0) * np.sqrt(np.mean(res[2000:, 0] ** 2))      # after 20 s: 20 periods
        assert abs(amp / (A * gain) - 1.0) < 0.03, (order, amp, A * gain)


def test_two_stage_low_pass_keeps_the_accelerometer_through_a_heave():
    """45 s of 2 g vertical and 1 g horizontal acceleration at 1 Hz (a heaving, surging platform):
    through one stage of 1 s the vertical residue is 20/√(1+4π²) = 3.1 m/s² = 0.32 g, beyond the
    0.3 g gate, so the accelerometer is out the whole time; through two stages of 0.5 s it is
    20/(1+π²) = 1.8 m/s² (0.19 g) and the accelerometer keeps correcting (a 0.2 °/s gyro-bias
    step at the start of the heave), the inclination within 1.5° of the truth throughout."""
    rate, n = 100.0, 8000
    ph = lambda t: 2 * np.pi * (t - 30.0)                                   # noqa: E731
    on = lambda t: (t > 30.0) & (t < 75.0)                                  # noqa: E731
    t, mo, acc, mag = _translating(n, rate, lambda t: np.stack(
        [10.0 * np.sin(ph(t)) * on(t), 0 * t, 20.0 * np.sin(ph(t) + 0.7) * on(t)], axis=1), amplitude=0.6)
    gyro = mo.gyro + np.where(t[:, None] > 30.0, np.radians([0.2, -0.15, 0.0]), 0.0)
    used, inc = {}, {}
    for order in (1, 2):
        r = fa.run(fa.FMQ(acc_lowpass_order=order), gyro, acc, mag, mo.dt)
        m = on(t)
        used[order] = np.mean(r.status[m] & fa.Status.ACC_DISTURBED == 0)
        inc[order] = np.degrees(quat_errors(r.quat, mo.quat)[2])[m].max()
    assert used[1] < 0.05 and used[2] > 0.9, used
    assert inc[2] < 1.5, inc


def test_accelerating_away_with_an_unresolved_hard_iron_writes_no_gyro_bias():
    """The survey's start (fieldahrs.studies.soak): from rest to 1 m/s in 4 s with a 6/-4/9 µT
    hard iron not yet estimated.  The forward acceleration reads as 1.5° of pitch, the heading moves
    as the §3.2 estimate converges, and both are taken by the gyro bias in proportion to its prior:
    with bias_std0 = 0.02 rad/s (1.15 °/s) 0.8-1.0 °/s went into z and stayed (bias_lock holds it
    while the raw field's heading is off); with 0.5 °/s the z bias is within 0.03 °/s of the truth
    after a minute, on three noise seeds."""
    from fieldahrs.sim.sensors import MAG_REF_EXP1, SensorConfig, simulate
    from fieldahrs.sim.vehicle import Move, mission
    traj = mission([Move(60.0, 1.0)], 100.0, name="start")
    cfg = SensorConfig(hard_iron=(6.0, -4.0, 9.0), overrides={"mag_turn_on_bias": 0.0})
    for seed in range(3):
        data = simulate(traj, cfg, seed=seed)
        errs = {}
        for b0 in (0.02, np.radians(0.5)):
            est = fa.FMQ(mag_ref=MAG_REF_EXP1, bias_std0=b0)
            fa.run(est, data.gyro, data.acc, data.mag, data.dt)
            errs[b0] = np.degrees(abs(est.gyro_bias_estimate[2] - data.gyro_bias[-1, 2]))
        assert errs[np.radians(0.5)] < 0.03 and errs[0.02] > 0.3, (seed, errs)
    assert fa.FMQ().bias_std0 == np.radians(0.5)


def _interpreted(monkeypatch):
    """FMQ on the interpreted kernel (the floor of fmq.REST_FIELD_FLOOR2 is the Python reference's)."""
    from fieldahrs import fmq
    monkeypatch.setattr(fmq, "_kernel", fmq.fmq_step)
    monkeypatch.setattr(fmq, "_kernel_run", fmq.fmq_run)
    return fmq


def _rest_then_turning_field():
    """20 s at rest, then 60 s of tumbling while the world field turns by 4° about the vertical (a
    heading anomaly crossed in a minute, the BROAD lab's 2-4°); a constant gyro bias of 0.1, -0.1
    and 0.3 °/s.  Returns (gyro, acc, mag, dt, bias)."""
    from fieldahrs.rotation import quat_to_dcm
    rate = 100.0
    m = tumbling(duration=60.0, rate=rate, amplitude=0.3)
    w = np.vstack([np.zeros((2000, 3)), m.gyro])
    mo = from_rates(w, 1.0 / rate)
    rng = np.random.default_rng(5)
    bias = np.radians([0.1, -0.1, 0.3])
    gyro = w + bias + rng.normal(scale=1e-4 * np.sqrt(rate), size=w.shape)
    acc = mo.acc + rng.normal(scale=0.02, size=w.shape)
    ref = np.array(fa.base.MAG_REF_EXP1)
    psi = np.radians(4.0) * np.clip((np.arange(len(w)) - 2000) / 6000.0, 0.0, 1.0)
    mag = np.empty_like(acc)
    for k in range(len(w)):
        c, s = np.cos(psi[k]), np.sin(psi[k])
        mw = np.array([c * ref[0] - s * ref[1], s * ref[0] + c * ref[1], ref[2]])
        mag[k] = quat_to_dcm(mo.quat[k]).T @ mw
    mag += rng.normal(scale=0.2, size=mag.shape)
    return gyro, acc, mag, mo.dt, bias


def test_a_turning_field_leaves_the_bias_measured_at_rest_alone(monkeypatch):
    """After 20 s at rest (bias std ~0.002 °/s, reopened to rest_bias_std 0.03 °/s on leaving), a
    field that turns 4° in a minute of motion reads as a 0.07 °/s vertical gyro bias.  With the
    floor (fmq.REST_FIELD_FLOOR2, 0.1 °/s: the field cannot resolve the bias more finely) the field
    rows do not update the bias, which stays within 0.004 °/s of the rest's measurement (0.003:
    the accelerometer's rows and the gyro-bias random walk); without it (floor 0, what FMQ did
    before) the field pulls it off by over 0.01 °/s (0.017)."""
    fmq = _interpreted(monkeypatch)
    gyro, acc, mag, dt, bias = _rest_then_turning_field()
    err = {}
    for floor in (fmq.REST_FIELD_FLOOR2, 0.0):
        monkeypatch.setattr(fmq, "REST_FIELD_FLOOR2", floor)
        est = fa.FMQ(bias_compensation=False, rest=True)
        fa.run(est, gyro[:2000], acc[:2000], mag[:2000], dt)
        at_rest = est.gyro_bias_estimate.copy()
        assert np.degrees(abs(at_rest[2] - bias[2])) < 0.01         # rest measured it
        fa.run(est, gyro[2000:], acc[2000:], mag[2000:], dt)
        err[floor] = np.degrees(abs(est.gyro_bias_estimate[2] - at_rest[2]))
    floor_err, free_err = err.values()
    assert floor_err < 0.004 and free_err > 0.01, err


def test_field_rows_keep_out_of_a_bias_finer_than_the_floor():
    """_apply_rows with rest on: a bias whose vertical std is below the floor (0.05 °/s) is moved by
    the accelerometer's rows only (the field's three rows after them change the attitude, not the
    bias: the same bias as with the accelerometer's rows alone, bit for bit), P stays symmetric and
    positive definite; above the floor (0.5 °/s) or without rest the field moves it too."""
    from fieldahrs import fmq

    def vectors(rest, bias_std):
        est = fa.FMQ(rest=rest)
        xs, prm = est._xs, est._params()
        P = np.diag([1e-4, 1e-4, 4e-4] + [np.radians(bias_std) ** 2] * 3)
        c = 0.3 * np.sqrt(P[0, 0] * P[3, 3])
        P[0, 4] = P[4, 0] = P[1, 3] = P[3, 1] = c
        P[2, 5] = P[5, 2] = 0.3 * np.sqrt(P[2, 2] * P[5, 5])
        xs[fmq._P:fmq._P + 36] = P.ravel()
        return xs, prm

    r = 1e-3
    rows = [0.004, 0.0, 0.5, 0.0, r, -0.003, -0.5, 0.0, 0.0, r, 0.0, 0.0, 0.0, 0.0, r,      # accelerometer
            0.006, 0.0, 0.3, 0.4, r, -0.002, -0.3, 0.0, 0.2, r, 0.005, -0.4, -0.2, 0.0, r]  # field
    b = {}
    for rest, std in ((True, 0.05), (True, 0.5), (False, 0.05)):
        xs, prm = vectors(rest, std)
        fmq._apply_rows(xs, prm, rows, 6, 3)
        P = np.array(xs[fmq._P:fmq._P + 36]).reshape(6, 6)
        assert np.array_equal(P, P.T) and np.linalg.eigvalsh(P).min() > 0.0
        xa, pa = vectors(rest, std)
        fmq._apply_rows(xa, pa, rows[:15], 3, 3)
        b[rest, std] = (np.array(xs[fmq._BG:fmq._BG + 3]), np.array(xa[fmq._BG:fmq._BG + 3]))
    full, acc_only = b[True, 0.05]
    assert np.array_equal(full, acc_only) and np.abs(full).max() > 0.0
    for key in ((True, 0.5), (False, 0.05)):
        full, acc_only = b[key]
        assert np.abs(full - acc_only).max() > 1e-3 * np.abs(acc_only).max()
