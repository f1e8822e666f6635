"""fieldahrs.front: the per-sample front-end (the sequence every method shares).  Its two halves,
sample_predict then sample_update (public as predict() and update()), are sample bit for bit for
every flat method; a field the bias filter's norm test flags is not used."""
import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import registry
from test_native import faulty

#: every method of the list with the four vectors (FM, EKF, SR, CF, NECF among them)
FLAT = [m.cls() for m in registry.flat().values()]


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


@pytest.fixture(scope="module")
def circle():
    """Five minutes of the fault campaign's circle (±10° roll/pitch, an 11 µT hard iron, 100 Hz)."""
    from fieldahrs.studies.campaign import scenario
    traj, d = scenario(300.0, seed=0)
    return traj, d


@pytest.mark.parametrize("cls", [fa.FM, fa.EKF, fa.FMQ], ids=lambda c: c.__name__)
def test_a_field_the_norm_test_flags_is_not_used(circle, cls):
    """A sample the bias filter accepts but whose norm test is in a departure episode
    (MAG_DISTURBED: here the learned norm set 20 % low, the episode begun) gives the attitude a
    step without a magnetometer sample gives, bit for bit; without the episode the field is used."""
    import copy
    from fieldahrs import guard as G
    traj, d = circle
    k = 3000
    est = cls(bias_compensation=True, mag_ref=d.mag_ref)
    fa.run(est, d.gyro[:k], d.acc[:k], d.mag[:k], d.dt)
    used, unused = copy.deepcopy(est), copy.deepcopy(est)
    assert used.step(d.gyro[k], d.acc[k], d.mag[k], d.dt) != unused.step(d.gyro[k], d.acc[k], None, d.dt)
    a = est.bias_filter._a
    assert a[G._NORM] > 0.0
    a[G._NORM], a[G._TDEV] = 0.8 * a[G._NORM], G.GUARD_DEPART_HOLD
    twin = copy.deepcopy(est)
    att = est.step(d.gyro[k], d.acc[k], d.mag[k], d.dt)
    assert est.status & int(fa.Status.MAG_DISTURBED)
    assert att == twin.step(d.gyro[k], d.acc[k], None, d.dt)
