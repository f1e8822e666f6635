"""FMQ: the quaternion field-measurement filter."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import fmq
from fieldahrs.metrics import quat_errors
from fieldahrs.rotation import euler_to_dcm, quat_from_rotvec, quat_multiply, quat_to_dcm
from fieldahrs.sim.synthetic import from_rates, tumbling


def test_measurement_jacobian_matches_finite_differences(rng):
    for _ in range(10):
        q = quat_from_rotvec(*rng.normal(size=3))
        r = rng.normal(size=3)
        r /= np.linalg.norm(r)
        _, H = fmq.measurement_rows(q, r)
        eps = 1e-6
        Hd = np.zeros((3, 3))
        for j in range(3):
            d = np.zeros(3)
            d[j] = eps
            vp = quat_to_dcm(quat_multiply(q, quat_from_rotvec(*d))).T @ r
            vm = quat_to_dcm(quat_multiply(q, quat_from_rotvec(*(-d)))).T @ r
            Hd[:, j] = (vp - vm) / (2 * eps)
        np.testing.assert_allclose(np.array(H), Hd, atol=1e-8)


def test_estimates_a_constant_gyro_bias():
    m = tumbling(duration=200.0, amplitude=0.3)
    bias = np.array([0.01, -0.02, 0.015])            # rad/s (0.6-1.1 °/s)
    est = fa.FMQ(bias_compensation=False)
    r = fa.run(est, m.gyro + bias, m.acc, m.mag, m.dt)
    np.testing.assert_allclose(est.gyro_bias_estimate, bias, atol=1e-3)
    assert np.degrees(quat_errors(r.quat[-2000:], m.quat[-2000:])[0]).max() < 0.2
    fm = fa.run(fa.FM(), m.gyro + bias, m.acc, m.mag, m.dt)   # FM has no bias state
    assert np.degrees(quat_errors(fm.quat[-2000:], m.quat[-2000:])[0]).mean() > 0.5


def test_converges_from_a_wrong_attitude_with_gyro_bias():
    m = tumbling(duration=120.0, amplitude=0.2, x0=(0.2, -0.1, 0.8))
    est = fa.FMQ(x0=(-0.5, 0.6, -2.0))
    r = fa.run(est, m.gyro + 0.005, m.acc, m.mag, m.dt)
    err = np.degrees(quat_errors(r.quat, m.quat)[0])
    assert err[0] > 60 and err[-1000:].max() < 0.3


def test_magnet_passing_by_is_gated_and_heading_recovers():
    """A magnet passes the vehicle for 10 s (a 40 µT world-frame disturbance): FMQ rejects the
    field, keeps the heading error bounded, and returns to the truth afterwards; FM follows it."""
    n, dt = 9000, 0.01
    t = np.arange(n) * dt
    w = np.column_stack([0.1 * np.sin(0.5 * t), 0.1 * np.cos(0.4 * t), 0.2 * np.sin(0.05 * t)])
    m = from_rates(w, dt)
    dist = np.zeros((n, 3))
    on = (t > 40) & (t < 50)
    dist[on] = 40.0 * np.sin(np.pi * (t[on] - 40) / 10)[:, None] * np.array([0.0, 1.0, 0.3])
    R = np.array([euler_to_dcm(*e) for e in m.euler])
    mag = m.mag + np.einsum("nji,nj->ni", R, dist)
    heads = {}
    for cls in (fa.FMQ, fa.FM):
        r = fa.run(cls(bias_compensation=False), m.gyro, m.acc, mag, dt)
        h = np.degrees(quat_errors(r.quat, m.quat)[1])
        heads[cls.name] = (h[(t > 40) & (t < 55)].max(), h[t > 80].max())
        if cls is fa.FMQ:
            assert np.any(r.status & fa.Status.MAG_DISTURBED)
    assert heads["FMQ"][0] < 5.0 and heads["FMQ"][1] < 1.0
    assert heads["FM"][0] > 5 * heads["FMQ"][0]


def test_through_pitch_90_and_tumbling():
    n, dt = 3000, 0.01
    w = np.tile([0.0, 1.0, 0.0], (n, 1))              # loops in pitch, through ±90°
    m = from_rates(w, dt, x0=(0.0, 0.0, 0.3))
    r = fa.run(fa.FMQ(x0=(0.0, 0.0, 0.3)), m.gyro, m.acc, m.mag, dt)
    assert np.all(np.isfinite(r.quat)) and np.all(np.isfinite(r.euler))
    assert np.degrees(np.abs(m.euler[:, 1])).max() > 89
    assert np.degrees(quat_errors(r.quat, m.quat)[0]).max() < 0.5


def test_bad_parameters_are_named():
    for kw, name in (({"tau_acc": 0}, "tau_acc"), ({"gyro_noise": -1}, "gyro_noise"),
                     ({"mag_dip_gate": float("nan")}, "mag_dip_gate"), ({"P0": (1, 0, 1)}, r"P0\[1\]"),
                     ({"bias_floor": -0.1}, "bias_floor"), ({"acc_lowpass_order": 3}, "acc_lowpass_order")):
        with pytest.raises(ValueError, match=name):
            fa.FMQ(**kw)


def _hard_iron_run(bias, **kw):
    m = tumbling(duration=120.0, amplitude=0.3, x0=(0.2, -0.1, 0.8), mag_bias=bias)
    rng = np.random.default_rng(5)
    mag = m.mag + rng.normal(scale=0.5, size=m.mag.shape)
    r = fa.run(fa.FMQ(x0=(0.2, -0.1, 0.8), **kw), m.gyro, m.acc, mag, m.dt)
    return r, np.degrees(quat_errors(r.quat, m.quat)[1])


def test_a_large_hard_iron_bias_is_removed_whole():
    """A 30 µT hard-iron bias (a magnet on the vehicle) is far above the floor: FMQ removes it
    and its heading settles; without the bias filter the heading stays wrong."""
    bias = (20.0, -15.0, 15.0)
    r, head = _hard_iron_run(bias)
    _, head_raw = _hard_iron_run(bias, bias_compensation=False)
    np.testing.assert_allclose(r.mag_bias[-1], bias, atol=0.5)
    assert head[-3000:].max() < 0.5 and head_raw[-3000:].max() > 5.0


def test_a_bias_below_the_floor_is_not_applied():
    """A 0.8 µT bias (under bias_floor |m_g|, about 2.5 µT here) is left alone by the gyro-based
    estimate: without the ellipsoid fit (and with the full field throughout: no horizontal-only
    start) the run is the uncompensated run bit for bit; with bias_floor=0 the estimate is
    applied and the run differs."""
    bias = (0.5, -0.4, 0.5)
    r, _ = _hard_iron_run(bias, ellipsoid=False, horizontal_until_confident=False)
    r0, _ = _hard_iron_run(bias, bias_compensation=False)
    r1, _ = _hard_iron_run(bias, bias_floor=0.0, ellipsoid=False, horizontal_until_confident=False)
    assert np.linalg.norm(r.mag_bias[-1]) > 0.3            # the filter did estimate it
    assert np.array_equal(r.quat, r0.quat)
    assert not np.array_equal(r1.quat, r0.quat)


def test_the_ellipsoid_fit_removes_a_bias_below_the_floor():
    """The same 0.8 µT bias, with the default ellipsoid fit: its centre is the bias within
    0.05 µT (0.5 µT noise) and the heading error of the last minute drops to a fifth."""
    bias = (0.5, -0.4, 0.5)
    m = tumbling(duration=120.0, amplitude=0.3, x0=(0.2, -0.1, 0.8), mag_bias=bias)
    mag = m.mag + np.random.default_rng(5).normal(scale=0.5, size=m.mag.shape)
    est = fa.FMQ(x0=(0.2, -0.1, 0.8))
    r = fa.run(est, m.gyro, m.acc, mag, m.dt)
    np.testing.assert_allclose(est.ellipsoid.centre, bias, atol=0.05)
    np.testing.assert_allclose(est.applied_mag_bias, est.ellipsoid.centre, atol=1e-12)   # under the floor
    _, head0 = _hard_iron_run(bias, ellipsoid=False)
    head = np.degrees(quat_errors(r.quat, m.quat)[1])
    assert head[6000:].mean() < 0.2 * head0[6000:].mean()


def test_a_burst_of_acceleration_does_not_pull_the_attitude():
    """1 s of 3 g along the body z axis: the low-passed specific force is gated, and held out
    until its direction has recovered too (acc_hold); without the hold it tilts the estimate."""
    m = tumbling(duration=25.0, amplitude=0.2)
    acc = m.acc.copy()
    acc[1000:1100] = (0.0, 0.0, -30.0)
    worst = {}
    for hold in (2.0, 0.0):
        # acc_lowpass 1 s: the windows below are that time constant's (the norm back by 1200)
        r = fa.run(fa.FMQ(bias_compensation=False, acc_hold=hold, acc_lowpass=1.0), m.gyro, acc, m.mag, m.dt)
        worst[hold] = np.degrees(quat_errors(r.quat, m.quat)[0])[1000:].max()
        held = r.status[1200:1300] & fa.Status.ACC_DISTURBED     # the low-pass's norm is back by 1200
        assert np.all(held) if hold > 0 else not np.any(held)
    assert worst[2.0] < 5.0 and worst[0.0] > 10.0


def _rest_with_gyro_bias(seed, b, ref=(15.0, 0.0, 37.0), duration=40.0, **kw):
    """A level sensor at rest for ``duration`` s at BROAD's rate (2000/7 Hz) and noise (gyro
    0.12 °/s, accelerometer 0.05 m/s², magnetometer 0.7 µT per sample; BROAD's indoor field,
    |m_g,h|/|m_g| = 0.38), the gyro biased by ``b`` (rad/s): FMQ's final gyro-bias estimate."""
    rate = 2000.0 / 7.0
    n = int(duration * rate)
    m = from_rates(np.zeros((n, 3)), 1.0 / rate, x0=(0.05, -0.03, 1.0), mag_ref=ref)
    rng = np.random.default_rng(seed)
    gyro = m.gyro + b + rng.normal(scale=np.radians(0.12), size=(n, 3))
    acc = m.acc + rng.normal(scale=0.05, size=(n, 3))
    mag = m.mag + rng.normal(scale=0.7, size=(n, 3))
    est = fa.FMQ(mag_ref=ref, **kw)
    fa.run(est, gyro, acc, mag, m.dt)
    return est.gyro_bias_estimate


@pytest.mark.xfail(strict=True, reason="the bias lock censors the horizontal field's noise at rest")
def test_the_gyro_bias_is_learned_at_rest_with_the_horizontal_field():
    """At rest the §3.2 hard iron is unobservable, so FMQ uses the horizontal field only
    (horizontal_until_confident) and the heading holds the vertical gyro bias.  The horizontal
    unit vector's per-sample noise is |m_g|/|m_g,h| (2.6 here) times the whole field's, about
    0.045 rad at 0.7 µT in 15 µT, against a bias lock of 0.05: it locks a quarter of the samples,
    and those left to the bias are the ones whose noise opposed the bias's drift, so after 40 s
    the estimate is off by up to 65 % of a 0.12 °/s bias (25-65 % on three of these four runs;
    BROAD 32: 0.15 °/s, which its magnet phase carries as 1-2° of heading).  Known to fail: the
    fixes that pass it (bias_lock's docstring) cost BROAD 06, 15 and 30."""
    for seed in (1, 2):
        for bz in (0.12, -0.12):
            b = np.radians([0.03, -0.04, bz])
            e = np.degrees(_rest_with_gyro_bias(seed, b) - b)
            assert abs(e[2]) < 0.12 * 0.12, (seed, bz, e)
            assert np.abs(e[:2]).max() < 0.01, (seed, bz, e)


def test_the_bias_clock_opens_the_bias_on_a_lasting_heading_or_tilt_disagreement_only():
    """fmq_bias_clock by hand, level (up (0, 0, -1) in the body) with a unit field (0.5, 0, 0.866):
    a heading disagreement ε = (0, 0.06, 0) (ψ = |(v_m × ε)·v_a|/h = 0.03/0.5 = 0.06 > bias_lock)
    runs the clock, and on the first sample past 3 tau_mag, not before, the bias variances open to
    bias_std0², the attitude variances untouched, the clock then starting again; an accelerometer
    disagreement ε_a = (0.048, 0.036, 0) (θ = 0.06) does the same; (0, 0.04, 0), ε_a of norm 0.04,
    or a tilt disagreement of the field of 0.08 (in its vertical plane) do not run it."""
    from fieldahrs import fmq as q
    prm = fa.FMQ()._params()
    dt, vm, va = 0.01, (0.5, 0.0, math.sqrt(0.75)), (0.0, 0.0, -1.0)

    def run(eps, n, eps_a=(0.0, 0.0, 0.0)):
        xs = [0.0] * q.FMQ_STATE_SIZE
        for j in range(6):
            xs[q._P + 7 * j] = 1e-8
        xs[q._INNOV + 3:q._INNOV + 6] = eps
        xs[q._INNOV:q._INNOV + 3] = eps_a
        opened, att = [], []
        for k in range(n):
            q.fmq_bias_clock(xs, prm, vm, va, dt)
            if xs[q._P + 35] > 1e-8:
                opened.append(k)
                att.append([xs[q._P + 7 * j] for j in range(3)])
                for j in (3, 4, 5):
                    assert xs[q._P + 7 * j] == prm[q._VB0]
                    xs[q._P + 7 * j] = 1e-8
        return opened, att, xs[q._BCLK]

    limit = q.BIAS_OPEN_TAUS * 6.0
    for eps, eps_a in (((0.0, 0.06, 0.0), (0.0, 0.0, 0.0)), ((0.0, 0.0, 0.0), (0.048, 0.036, 0.0))):
        opened, att, clock = run(eps, 2 * int(limit / dt) + 10, eps_a)
        assert len(opened) == 2 and abs((opened[0] + 1) * dt - limit) <= dt
        assert abs((opened[1] - opened[0]) * dt - limit) <= dt
        assert att[0] == [1e-8] * 3
    for eps, eps_a in (((0.0, 0.04, 0.0), (0.0, 0.0, 0.0)), ((-0.08 * math.sqrt(0.75), 0.0, 0.04), (0.0, 0.0, 0.0)),
                       ((0.0, 0.0, 0.0), (0.032, 0.024, 0.0))):
        opened, att, clock = run(eps, int(limit / dt) + 10, eps_a)
        assert opened == [] and clock == 0.0


def test_innovations_low_pass_and_the_std_they_add():
    """fmq_innovations against the closed form of a first-order low-pass, ν(1 - (1 - α)^n) from 0
    after n equal samples, the accelerometer's and the field's rows apart (a sensor without rows
    keeps its value); fmq_stds = sqrt(P_ii + max(|ε_a|², |ε_m|²)) by hand."""
    from fieldahrs import fmq as q
    xs = [0.0] * q.FMQ_STATE_SIZE
    dt, n = 0.01, 150
    rows = [0.0] * 30
    for a, nu in enumerate((0.01, -0.02, 0.03, 0.04, 0.0, -0.05)):
        rows[5 * a] = nu
    for _ in range(n):
        q.fmq_innovations(xs, rows, 3, 6, dt)
    al = dt / (2.0 + dt)                                # INNOV_TAU = 2 s
    want = [nu * (1.0 - (1.0 - al) ** n) for nu in (0.01, -0.02, 0.03, 0.04, 0.0, -0.05)]
    np.testing.assert_allclose(xs[q._INNOV:q._INNOV + 6], want, rtol=1e-12, atol=1e-15)
    held = list(xs[q._INNOV:q._INNOV + 6])
    q.fmq_innovations(xs, rows, 0, 3, dt)              # three rows, the field's: the accelerometer's kept
    assert xs[q._INNOV:q._INNOV + 3] == held[:3] and xs[q._INNOV + 3:q._INNOV + 6] != held[3:]
    q.fmq_innovations(xs, rows, 0, 0, dt)              # no rows: both kept
    xs[q._P], xs[q._P + 7], xs[q._P + 14] = 4e-6, 9e-6, -1.0
    ea = sum(v * v for v in xs[q._INNOV:q._INNOV + 3])
    em = sum(v * v for v in xs[q._INNOV + 3:q._INNOV + 6])
    assert em > ea
    prm = fa.FMQ()._params()                           # tau_mag 6 s
    q.fmq_error_memory(xs, prm, dt)
    assert xs[q._EMEM] == em
    assert q.fmq_stds(xs) == (math.sqrt(4e-6 + em), math.sqrt(9e-6 + em), math.sqrt(em))


def test_the_std_term_decays_at_the_corrections_pace():
    """fmq_error_memory by hand: e² follows the low-passed innovations' size while that grows, and
    when they vanish (an innovation passing through zero while the error it revealed is still
    there) it decays as e τ/(τ + Δt), τ = tau_mag: after n samples e² (τ/(τ + Δt))^(2n); a larger
    innovation takes over at once."""
    from fieldahrs import fmq as q
    prm = fa.FMQ(tau_mag=6.0)._params()
    xs = [0.0] * q.FMQ_STATE_SIZE
    dt = 0.01
    xs[q._INNOV + 3] = 0.1
    q.fmq_error_memory(xs, prm, dt)
    assert xs[q._EMEM] == pytest.approx(0.01, rel=1e-15)
    xs[q._INNOV + 3] = 0.0
    n = 600                                            # 6 s = tau_mag
    for _ in range(n):
        q.fmq_error_memory(xs, prm, dt)
    assert xs[q._EMEM] == pytest.approx(0.01 * (6.0 / 6.01) ** (2 * n), rel=1e-12)
    assert xs[q._EMEM] == pytest.approx(0.01 * math.exp(-2.0), rel=2e-3)
    xs[q._INNOV] = 0.2                                 # the accelerometer's, larger
    q.fmq_error_memory(xs, prm, dt)
    assert xs[q._EMEM] == pytest.approx(0.04, rel=1e-15)


def test_a_magnet_near_the_path_is_never_silent():
    """The campaign's world-frame magnet (20 µT east, a sin² peak over 20 s, from 60 s) pulls FMQ's
    heading by up to 21°; the innovation passes through zero as the magnet recedes while the
    attitude it pulled still lags, so the std keeps e² decaying at tau_mag's pace: at most 1 % of
    the samples silent (0.2 %; 2.3 % with the low-passed innovation alone)."""
    from fieldahrs.studies import campaign as C
    from _campaign import campaign_run
    x = campaign_run("world_magnet", "FMQ", start=60.0, after=79.0)
    r, err, sig, k0 = x["r"], x["err"], x["sigma"], x["k0"]
    assert err[k0:].max() > 15.0                                     # the fault did what it says
    assert C.silent_share(err, sig, r.status, k0) < 0.01


def test_the_tilt_reanchor_takes_roll_and_pitch_from_gravity_and_yaw_from_a_plausible_field():
    """fmq_tilt_reanchor by hand: a^u of a body rolled by 20° and pitched by -10° gives those
    angles; the field of the reference seen at yaw 40° gives yaw 40° (to 1e-9 rad); a field of
    twice the norm or of the dip's opposite sign (not an Earth field against that gravity) or
    m_ok False keeps q's yaw; P's attitude block is its
    prior with no cross terms, the 30° clocks are 0."""
    from fieldahrs import fmq as q
    from fieldahrs.rotation import euler_to_dcm
    est = fa.FMQ(mag_ref=fa.base.MAG_REF_EXP1)
    prm = est._params()
    phi, theta, psi = math.radians(20.0), math.radians(-10.0), math.radians(40.0)
    R = np.asarray(euler_to_dcm(phi, theta, psi))
    au = R.T @ np.array([0.0, 0.0, -1.0])
    m = R.T @ np.asarray(fa.base.MAG_REF_EXP1, dtype=float)

    def fresh():
        xs = [0.0] * q.FMQ_STATE_SIZE
        xs[q._E + 2] = 1.0                                     # q's yaw, rad
        for i in range(36):
            xs[q._P + i] = 0.3
        xs[q._TMAG], xs[q._TACC] = 1.5, 2.5
        return xs

    xs = fresh()
    q.fmq_tilt_reanchor(xs, prm, *au, True, *m)
    np.testing.assert_allclose(xs[q._E:q._E + 3], (phi, theta, psi), atol=1e-9)
    P = np.reshape(xs[q._P:q._P + 36], (6, 6))
    assert np.all(np.diag(P)[:3] == np.asarray(prm[q._P0:q._P0 + 3]))
    assert np.all(P[:3, 3:] == 0.0) and np.all(P[3:, :3] == 0.0) and P[0, 1] == 0.0
    assert np.all(P[3:, 3:] == 0.3)                            # the gyro bias's block kept
    assert xs[q._TMAG] == xs[q._TACC] == 0.0
    R_level = np.asarray(euler_to_dcm(0.0, 0.0, psi))
    m_dip = R.T @ (R_level @ (np.array([1.0, 1.0, -1.0]) * (R_level.T @ np.asarray(fa.base.MAG_REF_EXP1))))
    for ok, field in ((True, 2.0 * m), (False, m), (True, m_dip)):     # m_dip: the dip's sign wrong
        xs = fresh()
        q.fmq_tilt_reanchor(xs, prm, *au, ok, *field)
        np.testing.assert_allclose(xs[q._E:q._E + 3], (phi, theta, 1.0), atol=1e-9)


def test_gravity_sixty_degrees_off_the_attitude_for_the_timeout_reanchors_the_tilt():
    """fmq_correct, level attitude (tau_acc long: q stays put): a^u 65° off it (of g's norm) flags
    DEGRADED and starts the clock, which runs on while a^u stays over 30° off (here 40°, as the
    accelerometer's rows pull the tilt back); the first sample past gate_timeout re-anchors
    (GATE_REANCHOR) at a^u's tilt.  55° (chord² 0.85 < 2 - 2 cos 60° = 1) or 40° from the start
    never do: a vehicle's acceleration leans the specific force so far; nor 65° once, then 20°
    (the clock back at 0), then 40°."""
    from fieldahrs import fmq as q
    for first, then, expect in ((65.0, 40.0, True), (55.0, 55.0, False), (40.0, 40.0, False), (65.0, 20.0, False)):
        est = fa.FMQ(mag_ref=fa.base.MAG_REF_EXP1, acc_lowpass=0.0, tau_acc=1e4)   # rows that barely pull
        xs, es, rs, bs, prm, eprm, rprm, bprm = est._vectors()
        q.fmq_init(xs, prm, 0.0, 0.0, 0.0)
        hits = []
        for k in range(int(prm[q._RGTO] / 0.01) + 20):
            a = math.radians(first if k == 0 else (then if k < 20 or then != 20.0 else 40.0))
            au = (0.0, math.sin(a), -math.cos(a))            # rolled by -a
            xs[q._DT] = 0.01
            st = q.fmq_correct(xs, bs, prm, 0.01, True, *au, False, 0.0, 0.0, 0.0, 0.0, (es, rs, eprm, rprm))
            if st & fa.Status.GATE_REANCHOR:
                hits.append(k)
                break
            assert bool(st & fa.Status.DEGRADED) == (expect or k == 0 and first > 60.0)
        if expect:
            assert len(hits) == 1 and abs((hits[0] + 1) * 0.01 - prm[q._RGTO]) <= 0.011
            assert xs[q._E] == pytest.approx(-a, abs=1e-12) and abs(xs[q._E + 1]) < 1e-12
        else:
            assert hits == []


def test_a_sustained_surge_does_not_reanchor_the_tilt():
    """A 0.72 g forward surge held 6 s leans the specific force by 36° within acc_gate: a vehicle's
    acceleration, not a wrong tilt.  FMQ does not re-anchor on it and stays within 12° (a 30° tilt
    threshold re-anchored once and put the attitude 36° off)."""
    from fieldahrs.sim.vehicle import Trajectory
    from fieldahrs.sim.sensors import simulate, SensorConfig
    from fieldahrs.rotation import euler_to_quat_array
    g, rate = 9.80665, 100.0
    t = np.arange(int(140 * rate) + 1) / rate

    def ss(t0, t1):
        u = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
        return u * u * (3.0 - 2.0 * u)

    a = 0.72 * g * (ss(119.5, 120.0) - ss(126.0, 126.5))
    v = 1.0 + np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) / rate)])
    phi = np.radians(3.0) * np.sin(2 * np.pi * 0.11 * t + 0.3)
    th = np.radians(3.0) * np.sin(2 * np.pi * 0.07 * t + 2.0)
    dphi, dth = np.gradient(phi, 1 / rate), np.gradient(th, 1 / rate)
    euler = np.column_stack([phi, th, np.zeros_like(t)])
    omega = np.column_stack([dphi, np.cos(phi) * dth, -np.sin(phi) * dth])
    z = np.zeros_like(t)
    vel, acc = np.column_stack([v, z, z]), np.column_stack([a, z, z])
    tr = Trajectory(t, euler, euler_to_quat_array(euler), omega, np.cumsum(vel, 0) / rate, vel, acc, rate, "surge")
    d = simulate(tr, SensorConfig(hard_iron=(6.0, -4.0, 9.0)), seed=0)
    r = fa.run(fa.FMQ(mag_ref=fa.base.MAG_REF_EXP1), d.gyro, d.acc, d.mag, d.dt)
    e = np.degrees(quat_errors(r.quat, tr.quat)[0])
    k = int(118 * rate)
    assert np.degrees(np.arctan(0.72)) > 35.0                        # the lean the surge gives
    assert not np.any(np.asarray(r.status[k:]) & fa.Status.GATE_REANCHOR)
    assert e[k:].max() < 12.0
