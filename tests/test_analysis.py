"""Linearised observability, stability and tuning (python-control)."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs.studies import analysis as an
from fieldahrs import euler as eu
from fieldahrs import fm
from fieldahrs.sim.synthetic import constant_rotation, tumbling

X = (0.1, -0.2, 0.7)


def test_uses_the_estimators_linearisation():
    sys = an.attitude_system(X, omega=(0.1, 0.2, -0.3), dt=0.01)
    np.testing.assert_array_equal(sys.A, np.eye(3) + eu.F_matrix(0.1, -0.2, 0.1, 0.2, -0.3) * 0.01)
    mgu = np.array(fa.MAG_REF_EXP1) / np.linalg.norm(fa.MAG_REF_EXP1)
    np.testing.assert_array_equal(sys.C, fm.H(X, mgu))
    assert sys.dt == 0.01


def test_full_field_observes_all_three_angles():
    o = an.attitude_observability(X)
    assert o.rank == 3 and all(o.observes(i) for i in range(3)) and o.condition < 10


def test_accelerometer_alone_leaves_yaw_unobservable():
    o = an.attitude_observability(X, omega=(0.05, 0.02, 0.3), use_mag=False)
    assert o.rank == 2
    assert not o.observes(2) and o.observes(0) and o.observes(1)
    np.testing.assert_allclose(np.abs(o.unobservable[:, 0]), [0, 0, 1], atol=1e-9)


def _filter_rows(x, mag_ref, horizontal):
    """H as FM's own correction builds it (fm.correction_rows at the attitude x)."""
    from fieldahrs.fm import acc_model, correction_rows, horizontal_reference, mag_model
    m = np.asarray(mag_ref, float)
    mgu = tuple(m / np.linalg.norm(m))
    mgh = horizontal_reference(m)
    sc = [math.sin(x[0]), math.cos(x[0]), math.sin(x[1]), math.cos(x[1]), math.sin(x[2]), math.cos(x[2])]
    au = acc_model(*sc[:4])[0]
    mb = mag_model(*sc, *mgu)[0]          # the noise-free body field, unit
    _, _, _, rows = correction_rows(*sc, True, *au, True, *mb, 4e-4, 4e-4, horizontal, mgu, mgh,
                                    (1.0, 0.0, 0.0, 1.0, 0.0, 1.0), math.inf, 0.0, 0.0)
    return np.array([r[1:4] for r in rows])


@pytest.mark.parametrize("x", [(0.0, 0.0, 0.7), (0.3, -0.2, 1.2)])
@pytest.mark.parametrize("horizontal", [False, True])
def test_the_analysis_linearises_the_filters_own_rows(x, horizontal):
    H = an.measurement_jacobian(x, horizontal_mag=horizontal)
    np.testing.assert_allclose(H, _filter_rows(x, fa.MAG_REF_EXP1, horizontal), atol=1e-12)


def test_observability_of_the_magnetometer_alone():
    # the filter's horizontal-mode rows depend on tilt too (the horizontal field is a body vector):
    # rank 2, like the full field; what they say about tilt is the accelerometer's (next test)
    o = an.attitude_observability((0.0, 0.0, 0.7), use_acc=False)
    assert o.rank == 2 and not any(o.observes(i) for i in range(3))  # the turn about the field is not seen
    o = an.attitude_observability((0.0, 0.0, 0.7), use_acc=False, horizontal_mag=True)
    # the turn about the horizontal field (a tilt) is not seen; yaw is
    assert o.rank == 2 and o.observes(2) and not o.observes(0) and not o.observes(1)


@pytest.mark.parametrize("x", [(0.0, 0.0, 0.7), (0.3, -0.2, 1.2)])
def test_horizontal_mode_carries_the_accelerometer_noise(x):
    """The measured horizontal component is formed with the measured gravity, so R has the blocks
    r_a J^T and r_m I + r_a J J^T; with FM's diagonal R the steady roll/pitch/yaw are overconfident."""
    R = an.measurement_noise(x, horizontal_mag=True)
    assert np.all(np.linalg.eigvalsh(R) > 0) and np.abs(R[:3, 3:]).max() > 1e-5
    np.testing.assert_allclose(R, R.T, atol=1e-18)
    # J = d(hm^u)/d(a^u): a perturbation along a changes nothing (a^u is normalised); the
    # horizontal unit vector stays perpendicular to a to first order: a^T J = -(hm^u)^T
    J = R[3:, :3] / 4e-4
    a = np.array(fa.fm.acc_model(math.sin(x[0]), math.cos(x[0]), math.sin(x[1]), math.cos(x[1]))[0])
    np.testing.assert_allclose(J @ a, 0.0, atol=1e-6)
    assert np.array_equal(an.measurement_noise(x), np.diag([4e-4] * 6))
    corr = an.steady_state(x, horizontal_mag=True)
    diag = an.steady_state(x, horizontal_mag=True, R=np.diag([4e-4] * 6))
    assert np.trace(diag.P[:2, :2]) < 0.95 * np.trace(corr.P[:2, :2])
    assert diag.P[2, 2] < 0.8 * corr.P[2, 2]


def test_observability_degrades_towards_pitch_90():
    p = [0, 30, 60, 80, 89, 89.9]
    c = an.pitch_sweep(p)
    assert np.all(np.diff(c) > 0)
    assert c[-1] > 100 * c[0]


@pytest.mark.parametrize("pitch", [math.pi / 2, -math.pi / 2, math.radians(89.99)])
def test_pitch_90_is_a_clear_error(pitch):
    with pytest.raises(an.SingularOperatingPoint, match="singular"):
        an.attitude_observability((0.0, pitch, 0.0))


def test_zero_reference_field_is_a_clear_error():
    with pytest.raises(an.SingularOperatingPoint, match="zero"):
        an.attitude_observability(X, mag_ref=(0, 0, 0))


def test_bias_rotation_about_one_axis_leaves_exactly_the_bias_along_it_unobservable():
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    m = constant_rotation(0.4 * n, duration=30.0)
    r = an.bias_observability(m.gyro, m.dt)
    assert r.rank == 5
    np.testing.assert_allclose(np.abs(r.weakest), np.r_[0, 0, 0, n], atol=1e-6)


def test_bias_rotation_about_two_axes_is_fully_observable():
    m = tumbling(duration=60.0)
    assert an.bias_observability(m.gyro, m.dt).rank == 6


def test_bias_observability_grows_with_excitation():
    smin = []
    for amp in (0.02, 0.05, 0.1, 0.2):
        m = tumbling(duration=60.0, amplitude=amp)
        smin.append(an.bias_observability(m.gyro, m.dt).singular_values[-1])
    assert np.all(np.diff(smin) > 0)


def test_zero_rate_history_gives_rank_three():
    r = an.bias_observability(np.zeros((500, 3)), 0.01)
    assert r.rank == 3


def test_paper_scenarios_leave_the_vertical_bias_weakest():
    from fieldahrs.sim.vehicle import exp2_rectangle
    tr = exp2_rectangle()
    r = an.bias_observability(tr.omega, tr.dt)
    assert abs(r.weakest_bias_axis[2]) > 0.99                 # the body-z (vertical) bias
    s = r.singular_values
    assert s[-1] / s[0] < 1e-3                                # and only weakly observable
    t, smin, z = an.bias_observability_history(tr.omega[:30000], tr.dt, window=60.0, every=30.0)
    assert len(t) > 5 and np.all(z > 0.9)


def test_steady_state_poles_are_stable_and_match_dlqe():
    import control
    ss = an.steady_state(X, omega=(0.0, 0.0, 0.1))
    assert np.all(np.abs(ss.poles) < 1)
    _, _, E = control.dlqe(ss.Phi, np.eye(3), ss.H, np.eye(3) * 1e-8, np.diag([4e-4] * 6))
    np.testing.assert_allclose(np.sort(np.abs(ss.poles)), np.sort(np.abs(E)), rtol=1e-9)
    assert np.all(ss.time_constants > 0)


def test_steady_gain_is_what_the_filter_converges_to():
    """Run the FM filter at a still, level operating point: its gain tends to dlqe's."""
    x = (0.0, 0.0, 0.3)
    m = constant_rotation([0.0, 0.0, 0.0], duration=60.0, x0=x)
    est = fa.FM(x0=x)
    fa.run(est, m.gyro, m.acc, m.mag, m.dt)
    ss = an.steady_state(x)
    np.testing.assert_allclose(est.K, ss.K, rtol=2e-3, atol=1e-6)


def test_time_constants_shrink_as_process_noise_grows():
    tcs = [an.steady_state(X, Q=q).time_constants.max() for q in (1e-7, 1e-6, 1e-5)]
    assert tcs[0] > tcs[1] > tcs[2]


def test_crossover_matches_hand_derivation_for_direct_angle_measurement():
    """EKF-like H = I, random walk q, noise r: the steady filter crosses over at sqrt(q/(r dt))."""
    q, r, dt = 1e-6, 4e-4, 0.01
    ss = an.steady_state((0.0, 0.0, 0.0), dt=dt, Q=q, R=np.eye(3) * r, H=np.eye(3))
    _, L, G, cross = an.complementary_equivalent(ss)
    np.testing.assert_allclose(cross, math.sqrt(q / (r * dt)), rtol=0.05)
    assert L[0, 0] > 0.99 and G[0, 0] < 0.01 and L[0, -1] < 0.1     # low-pass vs high-pass


def test_cf_crossover_is_one_over_tau_and_fm_equivalent():
    tau, dt = 2.0, 0.01
    alpha = dt / (tau + dt)
    cf = an.SteadyState(alpha * np.eye(3), None, None, None, dt, np.eye(3), np.eye(3))
    _, _, _, cross = an.complementary_equivalent(cf)
    np.testing.assert_allclose(cross, 1.0 / tau, rtol=0.02)
    # FM with a horizontal reference field, level, heading north: H^T H = diag(1, 2, 1) (roll from
    # a_y; pitch from a_x and m_z; yaw from m_y), so each axis is a scalar filter crossing over at
    # sqrt(q (H^T R^-1 H)_ii / dt) = 0.5, 0.707, 0.5 rad/s
    ss = an.steady_state((0.0, 0.0, 0.0), Q=1e-6, mag_ref=(40.0, 0.0, 0.0))
    info = ss.H.T @ ss.H
    np.testing.assert_allclose(info, np.diag([1.0, 2.0, 1.0]), atol=1e-12)
    _, _, _, cross = an.complementary_equivalent(ss)
    np.testing.assert_allclose(cross, [0.5, math.sqrt(0.5), 0.5], rtol=0.05)


def test_report_and_plots(tmp_path):
    from fieldahrs.sim.vehicle import exp2_rectangle
    text = an.report({"exp2_rectangle": exp2_rectangle().omega[:20000]})
    assert "horizontal magnetometer only" in text and "rank 2" in text and "crossover" in text
    assert "overconfident" in text
    paths = an.plots(tmp_path, {"exp2_rectangle": exp2_rectangle().omega[:12000]})
    assert len(paths) == 3 and all(p.stat().st_size > 5000 for p in paths)
