"""FM.step through the C kernel's Stepper (pymodule.c) keeps FM.step's semantics: the same floats
and status as the interpreted step, parameter changes, set_state and set_image taking effect at
the next step, and the inputs taken as FM.step takes them."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import native
from fieldahrs.studies.bench import InterpretedFM
from test_native import faulty

pytestmark = pytest.mark.skipif(native.Stepper is None, reason=native.REASON or "no extension module")


def test_step_equals_interpreted_through_changes():
    g, a, m, dts = faulty(n=3000, seed=9)
    est, ref = fa.FM(bias_compensation=True), InterpretedFM(bias_compensation=True)
    saved = None
    for k in range(3000):
        if k == 700:
            est.r_acc = ref.r_acc = 1e-3                 # a parameter: the Stepper is rebound
        if k == 900:
            est.bias_filter.q_bias = ref.bias_filter.q_bias = 1e-2      # in the bias vector, in place
        if k == 1100:
            saved = est.get_state()
        if k == 1300:                                    # set_state replaces _xs: rebound
            est.set_state(saved)
            ref.set_state(saved)
        if k == 1350:
            img = est.get_image()
        if k == 1400:
            est.set_image(img)
            ref.set_image(img)
        r1 = est.step(g[k], a[k], m[k], dts[k])
        r2 = ref.step(g[k], a[k], m[k], dts[k])
        assert type(r1) is tuple and np.array_equal(np.array(r1).view(np.int64), np.array(r2).view(np.int64)), k
        assert est.status == ref.status, k
    assert isinstance(est._stepper, native.Stepper) and est._stepper.status == est.status


def test_inputs_as_fm_step_takes_them():
    est, ref = fa.FM(), InterpretedFM()
    for e in (est, ref):
        e.step(np.array([0.0, 0.0, 0.1]), [0, 0, -9.81], (20.0, np.float32(1.0), 40), 0.01)
        e.step((0.0, 0.0, 0.1), (0.0, 0.0, -9.81), (20.0, 1.0, 40.0), "x")      # dt not a number: NaN
    assert est.status == ref.status and est.status & fa.Status.DT_INVALID
    assert est.x.tolist() == ref.x.tolist()
    for bad in ((0.0, 0.0), (0.0, 0.0, 0.0, 0.0)):
        with pytest.raises(ValueError):
            est.step(bad, (0.0, 0.0, -9.81), (20.0, 1.0, 40.0), 0.01)
    with pytest.raises(TypeError):
        est.step((0.0, None, 0.0), (0.0, 0.0, -9.81), (20.0, 1.0, 40.0), 0.01)
    with pytest.raises(TypeError):
        est.step(1.0, (0.0, 0.0, -9.81), (20.0, 1.0, 40.0), 0.01)
    r = est.step((math.nan,) * 3, (0.0, 0.0, -9.81), (20.0, 1.0, 40.0), 0.01)
    assert est.status & fa.Status.GYRO_INVALID and all(map(math.isfinite, r))


def test_stepper_checks_its_vectors_and_is_collected():
    import gc
    import weakref
    e = fa.FM()
    with pytest.raises(ValueError):
        native.Stepper(e._xs, e._xs, e._params(), e.bias_filter._p)
    with pytest.raises(ValueError):
        native.Stepper(e._xs[:10], e.bias_filter._a, e._params(), e.bias_filter._p)
    e.step((0.0, 0.0, 0.1), (0.0, 0.0, -9.81), (20.0, 1.0, 40.0), 0.01)
    w = weakref.ref(e)
    del e
    gc.collect()
    assert w() is None            # the Stepper's reference to the instance dict does not leak it


def test_copies_and_pickles_step_their_own_state():
    import copy
    import pickle
    g, a, m, dts = faulty(n=3000, seed=2)
    est = fa.FM(bias_compensation=True)
    for k in range(800):
        est.step(g[k], a[k], m[k], dts[k])
    twins = [copy.deepcopy(est), pickle.loads(pickle.dumps(est))]
    for k in range(800, 2200):
        r = est.step(g[k], a[k], m[k], dts[k])
        for t in twins:
            assert t.step(g[k], a[k], m[k], dts[k]) == r and t.status == est.status
    assert all(t._xs is not est._xs and t._stepper.xs is t._xs for t in twins)
