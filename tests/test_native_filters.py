"""The C twins of EKF, SR, CF and NECF (fmu_src/native/filters.c, necf.c) give the interpreted
Python reference's floats bit for bit: every element of the method's and the bias filter's state
vectors, the status and the 13 published outputs after every sample, for each method x bias
compensation on/off x gate on/off, over a regression set (injected faults from
``fieldahrs.sim.faults``, gaps, NaN/Inf, zero vectors, zero and huge dt, saturated ranges, pitch
through ±90°, the gates firing and re-anchoring), a long run, ``run`` over arrays, the classes'
``step``/``run`` against their interpreted reference, state save/restore mid-run and threads.

The reference is the plain Python functions (``ekf.ekf_step``, ``sr.sr_step``, ``cf.cf_step``,
``necf.necf_step`` with ``fieldahrs.front.sample``), run on lists of Python floats exactly as with
``FIELDAHRS_NATIVE=0``."""
import ctypes
import importlib
import json
import math
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import magbias, native, registry
from fieldahrs.sim import faults
from fieldahrs.base import PITCH_MARGIN
from fieldahrs.sim.synthetic import from_rates, tumbling

from test_native import DT, bits, faulty, first_difference, gate_faults, mission, noisy

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"C kernel not built: {native.REASON}")

def _kernels(m):
    """(class, Python step, Python outputs, C step, C outputs, C run) of the list's method m."""
    mod = importlib.import_module(f"fieldahrs.{m.module}")
    return (m.cls(), getattr(mod, f"{m.module}_step"), getattr(mod, f"{m.module}_outputs"),
            *(getattr(native, f"{m.module}_{w}", None) for w in ("step", "outputs", "run")))


#: method -> (class, Python step, Python outputs, C step, C outputs, C run): every method of the
#: list with the four vectors but FM (tests/test_native.py's), EKF, SR, CF, NECF among them
METHODS = {m.name: _kernels(m) for m in registry.flat().values() if m.module != "fm"}
assert {"EKF", "SR", "CF", "NECF"} <= set(METHODS)
CONFIGS = [(m, comp, gate) for m in METHODS for comp in (False, True) for gate in (True, False)]
IDS = [f"{m}{'+bias' if comp else ''}{'' if gate else '-nogate'}" for m, comp, gate in CONFIGS]


def make(method, comp, gate, **kw):
    if not gate:
        kw["gate"] = False
    return METHODS[method][0](bias_compensation=comp, **kw)


def vectors(est):
    """The four vectors of an instance (copies): numpy for C, lists of floats for Python."""
    arrays = (np.array(est._xs, dtype=float), np.array(est.bias_filter._a, dtype=float),
              np.array(est._params(), dtype=float), np.array(est.bias_filter._p, dtype=float))
    return arrays, tuple([float(v) for v in a] for a in arrays)


def python_run(method, lists, g, a, m, dts):
    step, outputs = METHODS[method][1], METHODS[method][2]
    xs, bs, prm, bprm = lists
    n = len(dts)
    st, X, B, O = (np.empty(n, np.int64), np.empty((n, len(xs))), np.empty((n, magbias.BIAS_STATE_SIZE)),
                   np.empty((n, 13)))
    out = [0.0] * 13
    for k, (gk, ak, mk, d) in enumerate(zip(g.tolist(), a.tolist(), m.tolist(), dts.tolist())):
        st[k] = step(xs, bs, prm, bprm, gk[0], gk[1], gk[2], ak[0], ak[1], ak[2], mk[0], mk[1], mk[2], d)
        outputs(xs, bs, prm, out)
        X[k], B[k], O[k] = xs, bs, out
    return st, X, B, O


def c_run(method, arrays, g, a, m, dts):
    step, outputs = METHODS[method][3], METHODS[method][4]
    xs, bs, prm, bprm = arrays
    n = len(dts)
    st, X, B, O = (np.empty(n, np.int64), np.empty((n, len(xs))), np.empty((n, magbias.BIAS_STATE_SIZE)),
                   np.empty((n, 13)))
    out = np.empty(13)
    for k, (gk, ak, mk, d) in enumerate(zip(g.tolist(), a.tolist(), m.tolist(), dts.tolist())):
        st[k] = step(xs, bs, prm, bprm, gk[0], gk[1], gk[2], ak[0], ak[1], ak[2], mk[0], mk[1], mk[2], d)
        outputs(xs, bs, prm, out)
        X[k], B[k], O[k] = xs, bs, out
    return st, X, B, O


def c_run_arrays(method, arrays, g, a, m, dts):
    n = len(dts)
    euler, quat, status, bias, std = np.empty((n, 3)), np.empty((n, 4)), np.empty(n, np.int64), np.empty((n, 3)), \
        np.empty((n, 3))
    METHODS[method][5](*arrays, np.ascontiguousarray(g, float), np.ascontiguousarray(a, float),
                       np.ascontiguousarray(m, float), np.ascontiguousarray(dts, float), euler, quat, status, bias, std)
    return status, np.hstack([euler, quat, bias, std])


def assert_identical(method, comp, gate, g, a, m, dts, **kw):
    dts = np.broadcast_to(np.asarray(dts, dtype=float), (len(g),)).copy()
    est = make(method, comp, gate, **kw)
    arrays, lists = vectors(est)
    arrays2 = tuple(v.copy() for v in arrays)
    ref = python_run(method, lists, g, a, m, dts)
    got = c_run(method, arrays, g, a, m, dts)
    assert np.array_equal(ref[0], got[0]), f"status differs at {np.flatnonzero(ref[0] != got[0])[:5]}"
    for what, r, c in zip(("state", "bias state", "outputs"), ref[1:], got[1:]):
        msg = first_difference(r, c)
        assert msg is None, f"{what}: {msg}"
    status, outs = c_run_arrays(method, arrays2, g, a, m, dts)
    assert np.array_equal(status, ref[0])
    msg = first_difference(ref[3], outs)
    assert msg is None, f"run outputs: {msg}"
    assert np.array_equal(bits(arrays2[0]), bits(arrays[0])) and np.array_equal(bits(arrays2[1]), bits(arrays[1]))
    return ref


def fault_set(seed=1, duration=60.0):
    """Every fault of fieldahrs.sim.faults, one after the other, on a noisy tumbling run with a hard iron."""
    mo = tumbling(duration=duration, mag_bias=(5.0, -3.0, 8.0))
    g, a, m = noisy(mo, seed)
    step = (len(g) - 400) // len(faults.FAULTS)          # (the longer faults overlap the next one)
    for i, name in enumerate(faults.FAULTS):
        faults.inject(name, g, a, m, 300 + step * i, 100.0)
    return g, a, m, np.full(len(g), DT)


@pytest.mark.parametrize("method,comp,gate", CONFIGS, ids=IDS)
def test_faults_and_gaps_bit_identical(method, comp, gate):
    g, a, m, dts = faulty()
    ref = assert_identical(method, comp, gate, g, a, m, dts)
    st = np.bitwise_or.reduce(ref[0])
    expected = (fa.Status.GYRO_INVALID | fa.Status.ACC_INVALID | fa.Status.ACC_NORM | fa.Status.MAG_INVALID
                | fa.Status.DT_INVALID | fa.Status.DT_GAP | fa.Status.NOT_INITIALISED)
    assert st & expected == expected, fa.Status(st)


@pytest.mark.parametrize("method,comp,gate", CONFIGS, ids=IDS)
def test_injected_faults_bit_identical(method, comp, gate):
    assert_identical(method, comp, gate, *fault_set())


@pytest.mark.parametrize("method,comp,gate", CONFIGS, ids=IDS)
def test_saturation_bit_identical(method, comp, gate):
    mo = tumbling(duration=40.0, amplitude=0.6, mag_bias=(6.0, -4.0, 9.0))
    g, a, m = noisy(mo, 3, a_sd=0.5, m_sd=0.5)
    ref = assert_identical(method, comp, gate, g, a, m, DT, gyro_range=0.5, acc_range=9.9, mag_range=44.0,
                           x0=(0.05, -0.05, 0.3))
    assert (ref[0] & fa.Status.SATURATED).mean() > 0.05


@pytest.mark.parametrize("method,comp,gate", CONFIGS, ids=IDS)
def test_pitch_through_90_degrees_bit_identical(method, comp, gate):
    n = 6000
    t = np.arange(n) * DT
    q = np.where(t < 15, 0.15, np.where(t < 50, -0.15, 0.15))
    mo = from_rates(np.column_stack([0 * t, q, 0 * t]), DT, x0=(0.0, 1.3, 0.3), mag_bias=(3.0, 2.0, -4.0))
    g, a, m = noisy(mo, 5, g_sd=0.0, a_sd=0.01, m_sd=0.1)
    ref = assert_identical(method, comp, gate, g, a, m, DT, acc_tol=0.2)
    if method != "NECF":         # the Euler filters' guard (NECF's quaternion has no singularity)
        assert ((ref[0] & fa.Status.PITCH_GUARD) != 0).sum() > 0
        assert np.abs(ref[1][:, 1]).max() == 0.5 * math.pi - PITCH_MARGIN
    assert np.abs(ref[3][:, 1]).max() > 1.5


@pytest.mark.parametrize("kind", ("glitch", "mag10", "frozen", "lost"))
@pytest.mark.parametrize("method,comp,gate", CONFIGS, ids=IDS)
def test_gates_bit_identical(method, comp, gate, kind):
    assert_identical(method, comp, gate, *gate_faults(kind, n=2500))


@pytest.mark.parametrize("method", ["EKF", "SR"])
def test_gates_fire_and_reanchor(method):
    """The Euler-difference filters' own gates: every gate bit occurs over the gate fault set."""
    seen = 0
    for kind in ("glitch", "mag10", "frozen", "lost"):
        ref = assert_identical(method, True, True, *gate_faults(kind, n=2500))
        seen |= int(np.bitwise_or.reduce(ref[0]))
    want = fa.Status.ACC_GATED | fa.Status.MAG_GATED | fa.Status.GATE_REANCHOR
    assert seen & want == want, fa.Status(seen)


@pytest.mark.parametrize("method", list(METHODS))
def test_huge_gyro_and_dt_without_ranges_bit_identical(method):
    g, a, m, dts = faulty(n=3000, seed=13)
    g[1200] = (1e150, -1e150, 1e150)
    g[1300:1303] = (1e150, 0.0, 0.0)
    g[1400] = (1e300, 1e300, 0.5)
    dts[1600] = 1e300
    for comp in (False, True):
        ref = assert_identical(method, comp, True, g, a, m, dts, gyro_range=None, acc_range=None, mag_range=None)
        assert ref[0][1400] & fa.Status.GYRO_INVALID and not ref[0][1200] & fa.Status.GYRO_INVALID


@pytest.mark.parametrize("method", list(METHODS))
def test_simulated_mission_bit_identical(method):
    g, a, m, dt, mag_ref = mission(duration=150.0)
    for comp in (False, True):
        assert_identical(method, comp, True, g, a, m, dt, mag_ref=mag_ref)


@pytest.mark.parametrize("method", list(METHODS))
def test_long_run_bit_identical(method):
    """60 000 samples with the bias filter, a stretch without gyro and a gap: the outputs of one
    <m>_run call and the final states against the interpreted reference."""
    g, a, m, dt, mag_ref = mission(duration=600.0, seed=4)
    g = g.copy()
    g[30000:30100] = np.nan
    dts = np.full(len(g), dt)
    dts[40000] = 3.0
    assert len(g) >= 50000
    est = make(method, True, True, mag_ref=mag_ref)
    arrays, lists = vectors(est)
    status, outs = c_run_arrays(method, arrays, g, a, m, dts)
    step, outputs = METHODS[method][1], METHODS[method][2]
    xs, bs, prm, bprm = lists
    out = [0.0] * 13
    ref = np.empty_like(outs)
    rst = np.empty_like(status)
    for k, (gk, ak, mk, d) in enumerate(zip(g.tolist(), a.tolist(), m.tolist(), dts.tolist())):
        rst[k] = step(xs, bs, prm, bprm, gk[0], gk[1], gk[2], ak[0], ak[1], ak[2], mk[0], mk[1], mk[2], d)
        outputs(xs, bs, prm, out)
        ref[k] = out
    assert np.array_equal(rst, status)
    msg = first_difference(ref, outs)
    assert msg is None, msg
    assert np.array_equal(bits(arrays[0]), bits(xs)) and np.array_equal(bits(arrays[1]), bits(bs))


# ------------------------------------------------------------- the classes on the C kernel
REFERENCE = r"""
import json, sys, numpy as np, fieldahrs as fa
assert not fa.native.AVAILABLE
d = np.load(sys.argv[1])
res = {}
for name in ("EKF", "SR", "CF", "NECF"):
    for comp in (False, True):
        for gate in (True, False):
            kw = {"bias_compensation": comp} if gate else {"bias_compensation": comp, "gate": False}
            cls = getattr(fa, name)
            r = fa.run(cls(**kw), d["g"], d["a"], d["m"], d["dts"])
            est = cls(**kw)
            steps = [list(est.step(g, a, m, t)) + [est.status] for g, a, m, t in
                     zip(d["g"].tolist(), d["a"].tolist(), d["m"].tolist(), d["dts"].tolist())]
            res[f"{name}{comp}{gate}"] = {"run": np.hstack([r.euler, r.quat, r.mag_bias,
                                                            r.std if r.std is not None else np.zeros((len(r.euler), 3))]).tolist(),
                                          "status": r.status.tolist(), "steps": steps, "state": est.get_state()}
json.dump(res, sys.stdout)
"""


def test_classes_equal_the_interpreted_library(tmp_path):
    """``EKF().step``, ``fieldahrs.run`` ... on the C kernel and with ``FIELDAHRS_NATIVE=0`` (a
    subprocess: the interpreted reference) give the same floats, statuses and states."""
    g, a, m, dts = fault_set(seed=2, duration=25.0)
    f = tmp_path / "data.npz"
    np.savez(f, g=g, a=a, m=m, dts=dts)
    env = dict(os.environ, FIELDAHRS_NATIVE="0")
    out = subprocess.run([sys.executable, "-c", REFERENCE, str(f)], env=env, capture_output=True, text=True,
                         check=True).stdout
    ref = json.loads(out)
    for name in METHODS:
        for comp in (False, True):
            for gate in (True, False):
                r0 = ref[f"{name}{comp}{gate}"]
                est = make(name, comp, gate)
                r = fa.run(est, g, a, m, dts)
                got = np.hstack([r.euler, r.quat, r.mag_bias, r.std if r.std is not None else np.zeros((len(g), 3))])
                assert (r.std is None) == (name in ("CF", "NECF"))
                assert np.array_equal(bits(got), bits(np.array(r0["run"]))), name
                assert r.status.tolist() == r0["status"]
                est = make(name, comp, gate)
                steps = [list(est.step(*u)) + [est.status] for u in zip(g, a, m, dts)]
                assert np.array_equal(bits(np.array(steps, dtype=float)), bits(np.array(r0["steps"], dtype=float)))
                assert json.dumps(est.get_state()) == json.dumps(r0["state"])


@pytest.mark.parametrize("method", list(METHODS))
def test_step_outputs_and_run_agree_with_step(method):
    g, a, m, dts = fault_set(seed=3, duration=20.0)
    e1, e2, e3 = (make(method, True, True) for _ in range(3))
    r = fa.run(e1, g, a, m, dts)
    out = np.empty(13)
    for k in range(len(g)):
        e2.step(g[k], a[k], m[k], dts[k])
        st = e3.step_outputs(np.concatenate([g[k], a[k], m[k]]), float(dts[k]), out)
        assert st == e2.status == r.status[k]
        assert np.array_equal(bits(out[:3]), bits(e2.euler)) and np.array_equal(bits(out[:3]), bits(r.euler[k]))
        assert np.array_equal(bits(out[3:7]), bits(r.quat[k])) and np.array_equal(bits(out[3:7]), bits(e2.quaternion))
        assert np.array_equal(bits(out[7:10]), bits(r.mag_bias[k]))


@pytest.mark.parametrize("method", list(METHODS))
def test_set_state_mid_run_continues_bit_identically(method):
    g, a, m, dts = fault_set(seed=4, duration=30.0)
    full = fa.run(make(method, True, True), g, a, m, dts)
    est = make(method, True, True)
    fa.run(est, g[:1234], a[:1234], m[:1234], dts[:1234])
    saved = json.loads(json.dumps(est.get_state()))
    other = make(method, True, True)
    other.set_state(saved)
    rest = fa.run(other, g[1234:], a[1234:], m[1234:], dts[1234:])
    assert np.array_equal(bits(rest.euler), bits(full.euler[1234:]))
    assert np.array_equal(rest.status, full.status[1234:])


def test_two_threads_equal_two_sequential_runs():
    g1, a1, m1, d1 = faulty(n=4000, seed=21)
    g2, a2, m2, dt2, mag_ref = mission(duration=150.0, seed=3)
    d2 = np.full(len(g2), dt2)
    jobs = [("EKF", {}, g1, a1, m1, d1), ("NECF", {"mag_ref": mag_ref}, g2, a2, m2, d2),
            ("SR", {"mag_ref": mag_ref}, g2, a2, m2, d2), ("CF", {}, g1, a1, m1, d1)]

    def once(method, kw, g, a, m, d, reps=10):
        arrays, _ = vectors(make(method, True, True, **kw))
        res = [c_run_arrays(method, arrays, g, a, m, d)[1] for _ in range(reps)]   # the state carries on
        return np.stack(res), arrays

    seq = [once(*j) for j in jobs]
    par = [None] * len(jobs)

    def worker(i):
        par[i] = once(*jobs[i])

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(len(jobs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for (o1, v1), (o2, v2) in zip(seq, par):
        assert np.array_equal(bits(o1), bits(o2))
        for x, y in zip(v1, v2):
            assert np.array_equal(bits(x), bits(y))


@pytest.mark.parametrize("method", list(METHODS))
def test_wrong_arrays_raise_and_never_reach_c(method):
    est = make(method, True, True)
    (xs, bs, prm, bprm), _ = vectors(est)
    step = METHODS[method][3]
    args = (0.0, 0.0, 0.0, 0.0, 0.0, -9.8, 30.0, 0.0, 40.0, 0.01)
    with pytest.raises(ValueError):
        step(xs[:-1].copy(), bs, prm, bprm, *args)
    with pytest.raises(ValueError):
        step(xs, bs, prm[:-1].copy(), bprm, *args)
    with pytest.raises(TypeError):
        step(xs.astype(np.float32), bs, prm, bprm, *args)
    with pytest.raises(ValueError):
        step(xs, xs, prm, bprm, *args)
    ro = xs.copy()
    ro.flags.writeable = False
    with pytest.raises(ValueError):
        step(ro, bs, prm, bprm, *args)


# ------------------------------------------------- params_filters.c: the FMU's parameter vectors
@pytest.fixture(scope="module")
def params_lib(tmp_path_factory):
    from fieldahrs.fmu import native_fmu
    cc = native_fmu.find_cc()
    if cc is None:
        pytest.skip("no C compiler")
    so = tmp_path_factory.mktemp("prm") / "libfaparams.so"
    subprocess.run([cc, *native_fmu.CFLAGS, "-fvisibility=default", "-shared", "-I", str(native_fmu.KERNEL_DIR),
                    "-o", str(so), str(native_fmu.KERNEL_DIR / "fieldahrs_params.c"), "-lm"], check=True)
    return ctypes.CDLL(str(so))


def _settings_types():
    from _fmu_helpers import _Settings

    class EKFSettings(ctypes.Structure):
        _fields_ = [("base", _Settings), ("r_roll", ctypes.c_double), ("r_pitch", ctypes.c_double),
                    ("r_yaw", ctypes.c_double)]

    class CFSettings(ctypes.Structure):
        _fields_ = [("base", _Settings), ("tau", ctypes.c_double)]

    class NECFSettings(ctypes.Structure):
        _fields_ = [("base", _Settings), ("kp", ctypes.c_double), ("ki", ctypes.c_double), ("k_acc", ctypes.c_double),
                    ("k_mag", ctypes.c_double)]
    return {"EKF": EKFSettings, "SR": EKFSettings, "CF": CFSettings, "NECF": NECFSettings}


OWN = {"EKF": ("r_roll", "r_pitch", "r_yaw"), "SR": ("r_roll", "r_pitch", "r_yaw"), "CF": ("tau",),
       "NECF": ("kp", "ki", "k_acc", "k_mag")}


def _random_kw(rng, k, method):
    mref = rng.normal(scale=40.0, size=3)
    kw = dict(mag_ref=tuple(mref), bias_compensation=bool(k % 2), gravity=rng.uniform(9.7, 9.9),
              acc_tol=rng.uniform(0.05, 1), dt_max=rng.uniform(0.05, 2), gyro_range=rng.uniform(1, 40),
              acc_range=rng.uniform(20, 200), mag_range=math.inf if k % 5 == 0 else rng.uniform(100, 2000),
              gate=False if k % 4 == 0 else float(10.0 ** rng.uniform(-12, -1)),
              gate_timeout=rng.uniform(0.01, 5), gate_sync=0.0 if k % 7 == 0 else rng.uniform(0, 0.05),
              bias_filter=dict(q_field=rng.uniform(0, 1), q_bias=rng.uniform(0, 1e-2), r=rng.uniform(0.01, 2),
                               bias_std0=rng.uniform(1, 100), bias0=tuple(rng.normal(size=3))))
    if method != "NECF":
        kw.update(Q=tuple(10.0 ** rng.uniform(-9, -2, 3)), P0=tuple(rng.uniform(0.001, 1, 3)),
                  q_no_gyro=rng.uniform(0, 0.1))
    kw.update({name: (rng.uniform(0.0, 1.0) if method == "NECF" and k % 3 else 10.0 ** rng.uniform(-3, 0.99))
               for name in OWN[method]})
    return kw


def _fill(s, kw, method):
    from _fmu_helpers import fill_common_settings
    b = s.base
    b.mag_ref[:] = kw["mag_ref"]
    b.bias_compensation = kw["bias_compensation"]
    if "Q" in kw:
        b.Q[:], b.P0[:], b.q_no_gyro = kw["Q"], kw["P0"], kw["q_no_gyro"]
    fill_common_settings(b, kw)
    for name in OWN[method]:
        setattr(s, name, kw[name])


@pytest.mark.parametrize("method", list(METHODS))
def test_fa_params_equal_python_params_bit_for_bit(params_lib, method):
    """fa_<m>_params = the class's _params() and its bias filter's _p on random settings, gates on and
    off; the defaults; and a refused setting gives the constructor's setting name."""
    m = method.lower()
    S = _settings_types()[method]
    xsz, psz = native.METHOD_SIZES[m]
    fn = getattr(params_lib, f"fa_{m}_params")
    fn.argtypes = [ctypes.POINTER(S), ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double),
                   ctypes.POINTER(ctypes.c_char_p)]
    prm, bprm, which = (ctypes.c_double * psz)(), (ctypes.c_double * magbias.BIAS_PARAM_SIZE)(), ctypes.c_char_p()
    s = S()
    getattr(params_lib, f"fa_{'ekf' if m == 'sr' else m}_settings_default")(ctypes.byref(s))
    default = METHODS[method][0](bias_compensation=True)
    assert fn(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == 0
    assert np.array(prm).tobytes() == default._params().tobytes()
    assert np.array(bprm).tobytes() == np.asarray(default.bias_filter._p, dtype=float).tobytes()
    rng = np.random.default_rng(11)
    for k in range(400):
        kw = _random_kw(rng, k, method)
        est = METHODS[method][0](**kw)
        _fill(s, kw, method)
        assert fn(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == 0, which.value
        assert np.array(prm).tobytes() == est._params().tobytes(), k
        assert np.array(bprm).tobytes() == np.asarray(est.bias_filter._p, dtype=float).tobytes(), k
    # a refused setting: the name the constructor gives
    for name in OWN[method] + ("gravity", "dt_max"):
        for bad, code in ((-1.0, 4), (math.nan, 3)):
            getattr(params_lib, f"fa_{'ekf' if m == 'sr' else m}_settings_default")(ctypes.byref(s))
            setattr(s.base if name in ("gravity", "dt_max") else s, name, bad)
            with pytest.raises(ValueError, match=name):
                METHODS[method][0](**{name: bad})
            assert fn(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == code
            assert which.value.decode() == name
    if method == "NECF":                     # no horizontal reference field
        getattr(params_lib, "fa_necf_settings_default")(ctypes.byref(s))
        s.base.mag_ref[:] = (0.0, 0.0, 40.0)
        with pytest.raises(ValueError):
            fa.NECF(mag_ref=(0.0, 0.0, 40.0))
        assert fn(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == 2 and which.value == b"mag_ref"


@pytest.mark.parametrize("method", list(METHODS))
def test_fa_reset_equals_python_reset(params_lib, method):
    """fa_<m>_reset = Estimator.reset (with and without x0) on a used state, bit for bit."""
    m = method.lower()
    fn = getattr(params_lib, f"fa_{m}_reset")
    fn.argtypes = [ctypes.c_void_p] * 5
    g, a, mg, dts = faulty(n=3000, seed=9)
    for x0 in (None, (0.3, -0.2, 2.5)):
        est = make(method, True, True, x0=x0)
        fa.run(est, g, a, mg, dts)
        (xs, bs, prm, bprm), _ = vectors(est)
        est.reset()
        x0a = None if x0 is None else np.array(x0, dtype=float)
        assert fn(xs.ctypes.data, bs.ctypes.data, prm.ctypes.data, bprm.ctypes.data,
                  None if x0a is None else x0a.ctypes.data) == fa.Status.NOT_INITIALISED == est.status
        assert np.array_equal(bits(xs), bits(np.asarray(est._xs, dtype=float)))
        assert np.array_equal(bits(bs), bits(np.asarray(est.bias_filter._a, dtype=float)))


@pytest.mark.parametrize("method", ["EKF", "SR", "CF", "NECF"])
def test_a_changed_parameter_reaches_the_kernel(method):
    """Setting a parameter attribute (as the FMU's tunables do) rebuilds the parameter vector: the run
    goes on as a filter constructed with that value (EKF/SR: r_yaw, CF: tau, NECF: kp)."""
    name, value = {"EKF": ("r_yaw", 3e-2), "SR": ("r_yaw", 3e-2), "CF": ("tau", 0.5), "NECF": ("kp", 2.0)}[method]
    g, a, m, dts = fault_set(seed=6, duration=20.0)
    est = make(method, True, True)
    fa.run(est, g[:500], a[:500], m[:500], dts[:500])
    saved = est.get_state()
    setattr(est, name, value)
    r1 = fa.run(est, g[500:], a[500:], m[500:], dts[500:])
    other = make(method, True, True, **{name: value})
    other.set_state(saved)
    r2 = fa.run(other, g[500:], a[500:], m[500:], dts[500:])
    assert np.array_equal(bits(r1.euler), bits(r2.euler))
    r0 = fa.run(make(method, True, True), g, a, m, dts)
    assert not np.array_equal(bits(r1.euler), bits(r0.euler[500:]))
