"""Magnetometer bias filter (§3.2, eqs. 11-20)."""
import numpy as np
import pytest
from scipy.linalg import expm

import fieldahrs as fa
from fieldahrs import magbias, native
from fieldahrs.rotation import skew
from fieldahrs.sim.synthetic import constant_rotation, tumbling


def A_eq18(w):
    S = skew(w)
    return np.block([[-S, S], [np.zeros((3, 3)), np.zeros((3, 3))]])


def test_prediction_is_exact_discretisation_of_eq18(rng):
    kf = fa.MagBiasKF(q_field=0.0, q_bias=0.0)
    kf.update([20.0, -5.0, 40.0])
    kf.x = [20.0, -5.0, 40.0, 3.0, -2.0, 1.0]
    P = rng.normal(size=(6, 6))
    kf.P = P @ P.T + np.eye(6)
    x0, P0 = kf.x, kf.P
    w, dt = np.array([0.4, -0.7, 1.1]), 0.05
    kf.predict(w, dt)
    Phi = expm(A_eq18(w) * dt)
    np.testing.assert_allclose(kf.x, Phi @ x0, atol=1e-12)
    np.testing.assert_allclose(kf.P, Phi @ P0 @ Phi.T, atol=1e-10)


#: the bias filter's prediction on both paths: the interpreted reference (magbias.bias_predict)
#: and the C kernel's (fa_bias_predict, what MagBiasKF calls where it is built)
PATHS = [pytest.param("python", id="python"),
         pytest.param("c", id="c",
                      marks=pytest.mark.skipif(not native.AVAILABLE, reason=f"no C kernel: {native.REASON}"))]


@pytest.mark.parametrize("path", PATHS)
def test_prediction_with_process_noise_is_phi_p_phi_t_plus_q_dt(rng, monkeypatch, path):
    """Oracle: the module docstring's discretisation of eq. (18), built here in numpy: Φ = expm(A Δt)
    with A of eq. (18) (the rate held over the step), Q_d = Q Δt.  The noise densities are given on
    m = m̃ - b_m (q_field) and b_m (q_bias), independent, so in the paper's coordinates (m̃, b_m),
    m̃ = m + b_m, Q = [[(q_f + q_b) I, q_b I], [q_b I, q_b I]].  A rate about all three axes and
    q_f ≠ q_b, both non-zero, so that a wrong scale of either density shows (the existing test
    above has q = 0)."""
    if path == "python":
        monkeypatch.setattr(magbias, "_c_predict", magbias.bias_predict)
    else:
        assert magbias._c_predict is native.bias_predict_fast
    qf, qb, w, dt = 0.3, 0.02, np.array([0.4, -0.7, 1.1]), 0.05
    kf = fa.MagBiasKF(q_field=qf, q_bias=qb)
    kf.update([20.0, -5.0, 40.0])
    kf.x = [20.0, -5.0, 40.0, 3.0, -2.0, 1.0]
    L = rng.normal(size=(6, 6))
    kf.P = L @ L.T + np.eye(6)
    x0, P0 = kf.x, kf.P
    kf.predict(w, dt)
    Phi = expm(A_eq18(w) * dt)
    I3 = np.eye(3)
    Q = np.block([[(qf + qb) * I3, qb * I3], [qb * I3, qb * I3]])
    np.testing.assert_allclose(kf.x, Phi @ x0, atol=1e-12)
    np.testing.assert_allclose(kf.P, Phi @ P0 @ Phi.T + Q * dt, atol=1e-10)
    # without a rate (gyro=None) the state stays and P grows by Q dt alone
    x1, P1 = kf.x, kf.P
    kf.predict(None, dt)
    np.testing.assert_array_equal(kf.x, x1)
    np.testing.assert_allclose(kf.P, P1 + Q * dt, atol=1e-12)


def test_update_is_batch_kalman_update(rng):
    kf = fa.MagBiasKF(r=0.3)
    kf.update([20.0, -5.0, 40.0])
    P = rng.normal(size=(6, 6))
    kf.P = P @ P.T + np.eye(6)
    x0, P0 = kf.x, kf.P
    z = np.array([21.0, -4.0, 38.5])
    kf.update(z)
    H = np.hstack([np.eye(3), np.zeros((3, 3))])                      # eq. (19)
    K = P0 @ H.T @ np.linalg.inv(H @ P0 @ H.T + 0.3 * np.eye(3))
    np.testing.assert_allclose(kf.x, x0 + K @ (z - H @ x0), atol=1e-10)
    np.testing.assert_allclose(kf.P, P0 - K @ H @ P0, atol=1e-10)
    np.testing.assert_allclose(kf.K, K, atol=1e-10)
    kf.predict([0.1, 0.0, 0.0], 0.01)
    assert kf.K is None   # the gain belongs to the last update only


def test_recovers_hard_iron_bias_with_rotation_about_several_axes():
    b = np.array([15.0, -8.0, 20.0])
    m = tumbling(duration=120.0, mag_bias=b)
    kf = fa.MagBiasKF()
    for k in range(len(m.t)):
        kf.step(m.gyro[k], m.mag[k], m.dt)
    np.testing.assert_allclose(kf.bias, b, atol=1e-3)
    assert np.all(kf.bias_std < 0.2)
    np.testing.assert_allclose(kf.field, m.mag[-1] - b, atol=1e-3)   # eq. (20)


def test_recovers_bias_with_noise(rng):
    b = np.array([-30.0, 12.0, 5.0])
    m = tumbling(duration=200.0, mag_bias=b)
    mag = m.mag + rng.normal(scale=0.5, size=m.mag.shape)
    gyro = m.gyro + rng.normal(scale=0.003, size=m.gyro.shape)
    kf = fa.MagBiasKF(r=0.25)
    for k in range(len(m.t)):
        kf.step(gyro[k], mag[k], m.dt)
    assert np.linalg.norm(kf.bias - b) < 0.5


def test_rotation_about_one_axis_leaves_bias_along_it_unobservable():
    b = np.array([6.0, -4.0, 9.0])
    axis = np.array([0.0, 0.0, 1.0])
    m = constant_rotation(0.5 * axis, duration=120.0, mag_bias=b)
    kf = fa.MagBiasKF(bias_std0=60.0, q_bias=0.0)
    for k in range(len(m.t)):
        kf.step(m.gyro[k], m.mag[k], m.dt)
    err = kf.bias - b
    np.testing.assert_allclose(err[:2], 0.0, atol=1e-3)          # excited directions converge
    assert abs(err[2]) > 1.0                                     # the axis component does not
    Pb = kf.P[3:, 3:]
    assert Pb[2, 2] > 100 * max(Pb[0, 0], Pb[1, 1])              # its variance stays large


def test_state_round_trip_continues_bit_for_bit():
    m = tumbling(duration=4.0, mag_bias=(3, 4, 5))
    kf = fa.MagBiasKF()
    for k in range(200):
        kf.step(m.gyro[k], m.mag[k], m.dt)
    saved = kf.get_state()
    a = [kf.step(m.gyro[k], m.mag[k], m.dt) for k in range(200, 400)]
    kf.set_state(saved)
    b = [kf.step(m.gyro[k], m.mag[k], m.dt) for k in range(200, 400)]
    assert a == b


@pytest.mark.parametrize("kw", [{"r": 0.0}, {"r": -1.0}, {"q_bias": float("nan")}, {"bias0": (1, 2)},
                                {"bias_std0": 0.0}, {"q_field": float("inf")}])
def test_bad_parameters_are_named(kw):
    with pytest.raises(ValueError, match=list(kw)[0]):
        fa.MagBiasKF(**kw)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), 1e300])
def test_a_bad_sample_degrades_like_a_missing_one(bad):
    """A NaN/Inf rate is an unknown rotation and a NaN/Inf field no measurement (as None), so the
    standalone filter's state stays finite and equals the run given None; 1e300 rad/s is finite
    and is a (huge) rotation whose prediction must not raise or leave NaN in the field."""
    def run(bad_gyro, bad_mag):
        k = fa.MagBiasKF()
        ok = []
        mo = tumbling(duration=60.0, mag_bias=(6.0, -4.0, 9.0))
        for i in range(len(mo.t)):
            g = bad_gyro if i == 2000 else mo.gyro[i]
            mm = bad_mag if i == 2500 else mo.mag[i]
            k.step(g, mm, mo.dt)
            ok.append(np.all(np.isfinite(k.x)) and np.all(np.isfinite(k.P)))
        return k, all(ok)

    if np.isfinite(bad):
        k, finite = run((bad, 0.0, 0.0), (20.0, 0.0, 40.0))
        assert finite
        return
    k, finite = run((bad, 0.0, 0.0), (20.0, bad, 40.0))
    ref, _ = run(None, None)
    assert finite
    np.testing.assert_array_equal(k.x, ref.x)
    np.testing.assert_array_equal(k.P, ref.P)
    assert np.linalg.norm(k.bias - (6.0, -4.0, 9.0)) < 1.0


def test_predict_and_update_refuse_non_finite_values_and_keep_the_state():
    k = fa.MagBiasKF()
    k.step((0.1, 0.2, 0.3), (20.0, 0.0, 40.0), 0.01)
    x, P = k.x.copy(), k.P.copy()
    with pytest.raises(ValueError, match="gyro"):
        k.predict((float("nan"), 0.0, 0.0), 0.01)
    with pytest.raises(ValueError, match="mag"):
        k.update((float("inf"), 0.0, 40.0), 0.01)
    np.testing.assert_array_equal(k.x, x)
    np.testing.assert_array_equal(k.P, P)
