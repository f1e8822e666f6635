"""fieldahrs.euler: the reported uncertainty of the Euler filters (FM, EKF, SR)."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import euler as E
from fieldahrs import fm, native
from fieldahrs.front import tilt_yaw
from fieldahrs.magbias import _B, _HAS_P
from fieldahrs.rotation import euler_to_dcm


def _state(x, B):
    est = fa.FM(bias_compensation=True)
    xs, bs, prm = list(est._xs), list(est.bias_filter._a), list(est._params())
    xs[0:3] = x
    bs[_HAS_P] = 1.0
    bs[_B:_B + 9] = np.asarray(B, float).ravel().tolist()
    return xs, bs, prm, est


@pytest.mark.parametrize("seed", range(6))
def test_bias_yaw_variance_is_the_yaw_jacobian_of_the_field_through_b(seed):
    """Oracle: the yaw of the field attitude (tilt_yaw, the filters' yaw measurement) of the
    reference field seen in the body, differentiated numerically with respect to a bias error
    δb; J B Jᵀ is bias_yaw_variance's wᵀBw/|m_h|² to first order."""
    rng = np.random.default_rng(seed)
    x = (rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-math.pi, math.pi))
    L = rng.normal(size=(3, 3))
    B = L @ L.T + 0.1 * np.eye(3)                      # µT², any symmetric positive definite
    xs, bs, prm, est = _state(x, B)
    m_body = euler_to_dcm(*x).T @ np.asarray(est.mag_ref, float)
    h = 1e-4
    J = [(tilt_yaw(x[0], x[1], m_body + h * e, 0.0) - tilt_yaw(x[0], x[1], m_body - h * e, 0.0)) / (2 * h)
         for e in np.eye(3)]
    J = np.asarray(J)
    assert E.bias_yaw_variance(xs, bs, prm) == pytest.approx(J @ B @ J, rel=1e-6)


def test_the_reported_yaw_std_adds_it_and_nothing_else_changes():
    """The yaw std is sqrt(P_ψψ + wᵀBw/|m_h|²), roll and pitch P's; none without compensation or
    before the bias filter has a covariance."""
    xs, bs, prm, _ = _state((0.1, -0.2, 1.0), np.diag([4.0, 1.0, 9.0]))
    xs[3], xs[6], xs[8] = 1e-4, 2e-4, 3e-4
    v = E.bias_yaw_variance(xs, bs, prm)
    assert v > 1e-3
    assert E.euler_std(xs, bs, prm) == (math.sqrt(1e-4), math.sqrt(2e-4), math.sqrt(3e-4 + v))
    bs[_HAS_P] = 0.0
    assert E.bias_yaw_variance(xs, bs, prm) == 0.0
    bs[_HAS_P] = 1.0
    prm_off = list(prm)
    prm_off[fa.front._COMP] = 0.0
    assert E.bias_yaw_variance(xs, bs, prm_off) == 0.0


def test_fm_yaw_std_covers_its_yaw_error_on_clean_runs():
    """Clean Monte Carlo runs of the fault campaign's circle (its soft iron and 11 µT hard iron, no
    fault): the mean normalised yaw error squared after 60 s is below 20, 1 for a consistent
    filter (measured 13.8, 8.6, 16.7 on seeds 0-2; P alone, without the bias estimate's
    uncertainty, gave 20-96 on such runs).  Still overconfident, by about 1.9x in std; roll and
    pitch (their errors correlated by the circle's accelerations) are not covered by it."""
    from fieldahrs.studies import campaign as C
    from fieldahrs.rotation import wrap_angle_array
    nees = []
    for seed in range(3):
        traj, d = C.scenario(180.0, seed)
        r = fa.run(fa.FM(bias_compensation=True, mag_ref=d.mag_ref), d.gyro, d.acc, d.mag, d.dt)
        e = wrap_angle_array(r.euler[6000:, 2] - traj.euler[6000:, 2])
        nees.append(np.mean((e / r.std[6000:, 2]) ** 2))
    assert np.mean(nees) < 20.0, nees


def test_bias_yaw_variance_by_hand_and_at_a_magnetic_pole():
    """Level, heading north, a reference field (30, 0, 40) µT: the yaw error of a bias error is its
    east (body y) component over |m_h| = 30 µT, so the variance is B_yy/900; with an east
    reference (0, 30, 40) it is B_xx/900.  A vertical reference (a magnetic pole) has no horizontal
    field and no yaw from it: 0, not a division by zero."""
    B = [[4.0, 0.5, 0.2], [0.5, 9.0, 0.3], [0.2, 0.3, 16.0]]
    for ref, want in (((30.0, 0.0, 40.0), 9.0 / 900.0), ((0.0, 30.0, 40.0), 4.0 / 900.0)):
        xs, bs, prm, est = _state((0.0, 0.0, 0.0), B)
        est.mag_ref = ref
        prm = list(est._params())
        assert E.bias_yaw_variance(xs, bs, prm) == pytest.approx(want, rel=1e-12), ref
    prm[fa.front._MGU], prm[fa.front._MGU + 1], prm[fa.front._MGU + 2] = 0.0, 0.0, 1.0
    assert E.bias_yaw_variance(xs, bs, prm) == 0.0


def test_a_nan_variance_is_reported_as_nan():
    """A NaN in P (a filter gone wrong) stays NaN in the reported std, yaw included."""
    xs, bs, prm, _ = _state((0.1, -0.2, 1.0), np.diag([4.0, 1.0, 9.0]))
    xs[3], xs[6], xs[8] = math.nan, 2e-4, math.nan
    roll, pitch, yaw = E.euler_std(xs, bs, prm)
    assert math.isnan(roll) and pitch == math.sqrt(2e-4) and math.isnan(yaw)


#: FM's whole sample on both paths: the interpreted reference (fm.fm_step) and the C kernel's
#: (native.fm_step, what FM.step calls where it is built)
PATHS = [pytest.param("python", id="python"),
         pytest.param("c", id="c",
                      marks=pytest.mark.skipif(not native.AVAILABLE, reason=f"no C kernel: {native.REASON}"))]


@pytest.mark.parametrize("path", PATHS)
def test_no_gyro_hold_grows_the_diagonal_by_q_plus_q_no_gyro_dt(path):
    """The hold of a sample without a usable gyro, by hand: the attitude is kept and P's diagonal
    grows by (Q_i + q_no_gyro) dt, its off-diagonal entries stay.  Q = (1e-4, 2e-4, 3e-4) rad²/s,
    q_no_gyro = 0.01 rad²/s, dt = 0.02 s: + 2.02e-4, 2.04e-4, 2.06e-4.  No field either, so no
    correction follows and the held P is what the sample leaves."""
    P = [[0.04, 0.01, -0.002], [0.01, 0.03, 0.005], [-0.002, 0.005, 0.2]]
    want = [[0.040202, 0.01, -0.002], [0.01, 0.030204, 0.005], [-0.002, 0.005, 0.200206]]
    Q, qn, dt = (1e-4, 2e-4, 3e-4), 0.01, 0.02
    assert E.P6_to_matrix(E.hold_covariance(E.matrix_to_P6(P), Q, qn, dt)) == pytest.approx(np.array(want),
                                                                                            abs=1e-15)
    est = fa.FM(Q=Q, q_no_gyro=qn, bias_compensation=False)
    est.x = (0.1, -0.2, 0.3)
    est.P = P
    nan3 = (math.nan,) * 3
    step = fm.fm_step if path == "python" else native.fm_step
    bf = est.bias_filter
    st = step(est._xs, bf._a, est._params(), bf._p, *nan3, *nan3, *nan3, dt)
    assert st == fa.Status.GYRO_INVALID | fa.Status.ACC_INVALID | fa.Status.MAG_INVALID
    assert tuple(est.x) == (0.1, -0.2, 0.3)
    np.testing.assert_allclose(est.P, want, rtol=0, atol=1e-15)
