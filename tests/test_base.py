"""fieldahrs.base: the per-sample front-end's two halves as public predict()/update() (issue 17):
predict then update is step, bit for bit, for every flat method; predict gives the prior."""
import numpy as np
import pytest

import fieldahrs as fa
from test_native import faulty

FLAT = [fa.FM, fa.EKF, fa.SR, fa.CF, fa.NECF]


def bits(v):
    return np.asarray(v, dtype=np.float64).view(np.int64)


@pytest.mark.parametrize("bc", [False, True], ids=["raw", "bias"])
@pytest.mark.parametrize("cls", FLAT, ids=[c.name for c in FLAT])
def test_predict_then_update_is_step(cls, bc):
    """On the regression set with gaps, NaN, zero and huge dt: the same attitude, status, state and
    bias-filter vectors after every sample as step() (the C kernel where it is built)."""
    g, a, m, dts = faulty(n=3000, seed=11)
    one, two = cls(bias_compensation=bc), cls(bias_compensation=bc)
    for k in range(len(g)):
        r1 = one.step(g[k], a[k], m[k], dts[k])
        two.predict(g[k], dts[k])
        r2 = two.update(a[k], m[k])
        assert bits(r1).tolist() == bits(r2).tolist() and one.status == two.status, k
    assert np.array_equal(bits(one._xs), bits(two._xs))
    assert np.array_equal(bits(one.bias_filter._a), bits(two.bias_filter._a))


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
