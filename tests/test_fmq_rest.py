"""FMQ issue 18: rest detection with gyro-bias estimation at rest, translation, magnetometer lag."""
import numpy as np

import fieldahrs as fa
from fieldahrs.metrics import quat_errors
from fieldahrs.rest import RestDetector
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
