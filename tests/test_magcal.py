"""magcal: the online ellipsoid fit of the raw magnetometer (hard iron from the field's norm)."""
import math

import numpy as np
import pytest

from fieldahrs import magcal
from fieldahrs.magcal import EllipsoidFit
from fieldahrs.rotation import euler_to_dcm
from fieldahrs.sim.synthetic import constant_rotation, tumbling

BIAS = np.array([3.0, -2.0, 1.5])                    # µT
_U = euler_to_dcm(0.3, -0.5, 1.1)                    # soft-iron axes, not the body axes
SOFT = _U @ np.diag([0.97, 1.0, 1.03]) @ _U.T        # a few per cent, as on a real sensor


def _tumbling_field(noise=0.3, soft=SOFT, bias=BIAS, seed=1, **kw):
    m = tumbling(duration=kw.pop("duration", 120.0), amplitude=kw.pop("amplitude", 0.5), **kw)
    h = m.mag                                       # R^T m_g, no bias
    mag = h @ soft.T + bias + np.random.default_rng(seed).normal(scale=noise, size=h.shape)
    return m, mag


def _fit(m, mag, **kw):
    f = EllipsoidFit(**kw)
    for g, b in zip(m.gyro, mag):
        f.update(g, b, m.dt)
    return f


def test_rls_equals_the_regularised_batch_solution(rng):
    H = rng.normal(size=(40, 9))
    y = rng.normal(size=40)
    x0 = rng.normal(size=9)
    P0 = np.diag(rng.uniform(0.5, 2.0, size=9))
    x, P = x0, P0
    for h, yk in zip(H, y):
        x, P = magcal.rls_update(x, P, h, yk)
    A = H.T @ H + np.linalg.inv(P0)
    np.testing.assert_allclose(x, np.linalg.solve(A, H.T @ y + np.linalg.inv(P0) @ x0), rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(P, np.linalg.inv(A), rtol=1e-9, atol=1e-12)


def test_centre_is_the_hard_iron_whatever_the_soft_iron():
    m, mag = _tumbling_field()
    f = _fit(m, mag)
    np.testing.assert_allclose(f.centre, BIAS, atol=0.1)      # 3 % of the bias (the prior's pull)
    # the quadric's matrix is proportional to SOFT^-2
    x = f.x
    Q = np.array([[x[0], x[3], x[4]], [x[3], x[1], x[5]], [x[4], x[5], x[2]]])
    want = np.linalg.inv(SOFT @ SOFT)
    np.testing.assert_allclose(Q / np.trace(Q), want / np.trace(want), atol=2e-3)
    # a sphere fit (no soft iron) of the same data misses the centre by more
    A = np.column_stack([2 * mag, np.ones(len(mag))])
    c_sphere = np.linalg.lstsq(A, (mag ** 2).sum(1), rcond=None)[0][:3]
    assert np.linalg.norm(c_sphere - BIAS) > 2 * np.linalg.norm(f.centre - BIAS)


def _first_accepted(f, m, mag):
    seen = []
    for g, b in zip(m.gyro, mag):
        seen.append((f.update(g, b, m.dt) is not None, f.time))
    return next((t for ok, t in seen if ok), None), seen


def test_no_centre_before_warm_time():
    m, mag = _tumbling_field(duration=30.0)
    first, seen = _first_accepted(EllipsoidFit(warm_time=10.0, min_excitation=0.0, max_drift=math.inf), m, mag)
    assert first == pytest.approx(10.0, abs=2 * m.dt)
    assert not any(ok for ok, t in seen if t < 10.0 - 1e-9)


def test_the_centre_is_accepted_once_it_has_settled():
    """Tumbling with the excitation test off: the first centre, at warm_time, is pulled by the
    prior and more than 1 µT off; the drift test waits until two centres warm_time apart agree to
    1 % of the norm, and what it then accepts is within 0.3 µT of the hard iron."""
    m, mag = _tumbling_field(duration=90.0)
    f = EllipsoidFit(warm_time=10.0, min_excitation=0.0, max_drift=math.inf)
    for g, b in zip(m.gyro, mag):
        if f.update(g, b, m.dt) is not None:
            break
    assert f.time == pytest.approx(10.0, abs=2 * m.dt) and np.linalg.norm(f.centre - BIAS) > 1.0
    g = EllipsoidFit(warm_time=10.0, min_excitation=0.0)
    first, seen = _first_accepted(g, m, mag)
    assert first is not None and first > 2 * 10.0 and g.settled
    k = next(i for i, (ok, _) in enumerate(seen) if ok)
    h = EllipsoidFit(warm_time=10.0, min_excitation=0.0)
    for gy, b in zip(m.gyro[:k + 1], mag[:k + 1]):
        h.update(gy, b, m.dt)
    assert np.linalg.norm(h.centre - BIAS) < 0.3
    st = h.get_state()
    assert np.linalg.norm(np.subtract(h.centre, st["checkpoint"])) == 0.0      # the check that settled it


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_the_drift_test_measures_every_axis(axis):
    """ellipsoid_settle on its vectors: the first centre is the checkpoint; warm_time later a
    centre 2 % of the norm away along one axis is refused (and the next checkpoint), warm_time
    after that one 0.4 % away settles it."""
    f = EllipsoidFit(warm_time=10.0)
    p, s = f._params(), [0.0] * magcal.ELLIPSOID_STATE_SIZE
    s[magcal._EHAS_SCALE], s[magcal._ESCALE] = 1.0, 50.0
    c = [3.0, -2.0, 1.5]
    for t, step in ((10.0, 0.0), (15.0, 0.0), (20.0, 1.0), (30.0, 0.2)):
        c[axis] += step
        s[magcal._ETIME] = t
        magcal.ellipsoid_settle(s, p, *c)
        assert s[magcal._ESETTLED] == (1.0 if t == 30.0 else 0.0), t
        assert s[magcal._ETCK] == (10.0 if t < 20.0 else t)


def test_samples_off_the_fit_are_left_out_before_it_settles():
    """The residual gate works from the fit's first centre, settled or not: a sample 30 % off the
    norm is counted as rejected, teaches nothing, and no centre is accepted yet."""
    m, mag = _tumbling_field(duration=15.0)
    f = EllipsoidFit(warm_time=10.0, min_excitation=0.0)
    k = 0
    while f.fitted is None:
        f.update(m.gyro[k], mag[k], m.dt)
        k += 1
    assert not f.settled and f.centre is None
    x, n = f.x, f.rejected
    g, b = m.gyro[k], 1.3 * mag[k]
    assert magcal.ellipsoid_update(f._s, f._params(), *map(float, g), *map(float, b), m.dt) is False
    assert f.rejected == n + 1 and np.array_equal(f.x, x)


def test_set_state_refuses_an_accepted_centre_that_has_not_settled():
    m, mag = _tumbling_field(duration=90.0)
    f = _fit(m, mag, min_excitation=0.0)
    st = f.get_state()
    assert st["c"] is not None and st["settled"]
    g = EllipsoidFit()
    g.set_state(st)
    assert g.get_state() == st
    for bad in ({"settled": False}, {"fitted": None}, {"fitted": [0.0, 0.0, 0.0]}):
        with pytest.raises(ValueError, match="settled"):
            g.set_state({**st, **bad})


@pytest.mark.parametrize("gyro, mag, dt", [
    ((0.5, 0.2, 0.1), (math.nan, 1.0, 2.0), 0.01),
    ((0.5, 0.2, 0.1), (math.inf, 1.0, 2.0), 0.01),
    ((0.5, 0.2, 0.1), (0.0, 0.0, 0.0), 0.01),
    ((math.nan, 0.2, 0.1), (20.0, 1.0, 40.0), 0.01),
    ((0.02, 0.02, 0.02), (20.0, 1.0, 40.0), 0.01),       # not turning (below min_rate)
    ((0.5, 0.2, 0.1), (20.0, 1.0, 40.0), 0.0),
    ((0.5, 0.2, 0.1), (20.0, 1.0, 40.0), math.nan),
])
def test_bad_samples_are_left_out(gyro, mag, dt):
    m, good = _tumbling_field(duration=15.0)
    f = _fit(m, good)
    before = f.get_state()
    assert f.update(gyro, mag, dt) == (None if before["c"] is None else tuple(before["c"]))
    assert f.get_state() == before


def test_data_that_are_not_a_near_sphere_give_no_centre():
    # a strongly elongated ellipsoid (axes 1 : 1 : 1.5) is refused at the default max_ratio and
    # accepted, with the right centre, when the ratio allows it
    long = np.diag([1.0, 1.0, 1.5])
    m, mag = _tumbling_field(soft=long, noise=0.1)
    assert _fit(m, mag).centre is None
    # accepted, though the sphere prior pulls it (the residual gate, made for near-spheres, off:
    # it would refuse the data the early, prior-pulled fit does not explain)
    c = _fit(m, mag, max_ratio=2.0, residual_gate=math.inf).centre
    assert np.linalg.norm(c - BIAS) < 0.25 * np.linalg.norm(BIAS)
    # a field that is not uniform (a magnet a centimetre away: the "bias" grows with the field
    # along one axis) is not an ellipsoid at all
    m, mag = _tumbling_field(noise=0.1)
    bent = mag + np.outer(0.02 * mag[:, 0] ** 2, (0.0, 0.0, 1.0))
    assert _fit(m, bent).centre is None


@pytest.mark.parametrize("noise", [0.3, 2.0])
def test_rotation_about_one_axis_gives_no_centre(noise):
    """Turning about body z only: the samples lie on a circle, which many quadrics fit, and the
    prior-decided centre is wrong by more than a µT.  The excitation test refuses it, at a
    realistic and at a large noise; with the test switched off the centre is that wrong one."""
    m = constant_rotation((0.0, 0.0, 0.6), duration=120.0, x0=(0.0, 0.0, 0.0))
    mag = m.mag + BIAS + np.random.default_rng(2).normal(scale=noise, size=m.mag.shape)
    f = _fit(m, mag)
    assert f.time > 100 and not f.excited and f.centre is None
    bad = _fit(m, mag, min_excitation=0.0).centre
    assert bad is not None and np.linalg.norm(bad - BIAS) > 1.0


def test_excitation_is_reached_by_tumbling():
    m, mag = _tumbling_field(duration=60.0)
    f = _fit(m, mag)
    assert f.excited and np.linalg.eigvalsh(f.S / f.n)[0] >= f.min_excitation


def test_a_magnet_passing_by_does_not_move_the_centre():
    """10 s of a 40 µT world-frame disturbance after the fit was accepted: the residual gate
    leaves those samples out and the centre stays within 0.1 µT of the undisturbed fit's; without
    the gate it moves by more than 1 µT and stays there."""
    m, mag = _tumbling_field(duration=150.0, noise=0.3)
    clean = _fit(m, mag).centre
    t = np.arange(len(mag)) * m.dt
    on = (t > 60) & (t < 70)
    R = np.array([euler_to_dcm(*e) for e in m.euler[on]])
    d = 40.0 * np.sin(np.pi * (t[on] - 60) / 10)[:, None] * np.array([0.0, 1.0, 0.3])
    mag = mag.copy()
    mag[on] += np.einsum("nji,nj->ni", R, d)
    f = _fit(m, mag)
    assert f.rejected > 0
    np.testing.assert_allclose(f.centre, clean, atol=0.1)
    g = _fit(m, mag, residual_gate=math.inf)
    assert np.linalg.norm(g.centre - BIAS) > 1.0


def test_state_round_trip_is_bit_exact():
    m, mag = _tumbling_field(duration=40.0)
    a = EllipsoidFit()
    for g, b in zip(m.gyro[:2000], mag[:2000]):
        a.update(g, b, m.dt)
    b_ = EllipsoidFit()
    b_.set_state(a.get_state())
    for g, b in zip(m.gyro[2000:], mag[2000:]):
        assert a.update(g, b, m.dt) == b_.update(g, b, m.dt)
    assert a.get_state() == b_.get_state()
    with pytest.raises(ValueError):
        b_.set_state({**a.get_state(), "x": [1.0, 2.0]})
    assert b_.get_state() == a.get_state()


@pytest.mark.parametrize("kw", [{"prior": 0.0}, {"prior": math.nan}, {"min_rate": -1.0},
                                {"warm_time": math.inf}, {"max_ratio": 0.5}, {"min_excitation": -1.0},
                                {"residual_gate": 0.0}])
def test_bad_parameters_are_refused(kw):
    with pytest.raises(ValueError):
        EllipsoidFit(**kw)


@pytest.mark.parametrize("name, bad", [("max_drift", math.nan), ("max_drift", -1.0), ("max_drift", "x"),
                                       ("max_drift", 1e-300), ("max_drift", 0.0), ("max_ratio", 0.9),
                                       ("warm_time", -1.0), ("prior", math.inf)])
def test_a_parameter_is_checked_whenever_it_is_set(name, bad):
    """In the constructor and as an attribute: a ValueError naming it, and the value in use kept."""
    with pytest.raises(ValueError, match=name):
        EllipsoidFit(**{name: bad})
    f = EllipsoidFit()
    before = getattr(f, name)
    p = list(f._params())
    with pytest.raises(ValueError, match=name):
        setattr(f, name, bad)
    assert getattr(f, name) == before and list(f._params()) == p
    f.max_drift = 0.02                                # a good value goes through to the vector
    assert f._params()[magcal._EDRIFT2] == 0.02 * 0.02
