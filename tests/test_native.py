"""The C kernel (fmu_src/native/, loaded by fieldahrs.native) gives the interpreted Python
reference's floats bit for bit: every element of the FM and bias-filter state vectors, the status
and the published outputs after every sample, over a regression set (bias on/off x horizontal
on/off, a simulated mission, injected faults, gaps, sensor ranges that saturate, pitch through
±90°, K bookkeeping on and off, the chi-square gates firing and re-anchoring, gate=False).

The reference is the plain Python functions (``fm.fm_step``, ``magbias.bias_step``, ... are the
interpreted functions), run on lists of Python floats exactly as with ``FIELDAHRS_NATIVE=0``
(``tests/test_interpreted.py`` runs that mode itself in a fresh process)."""
import ctypes
import math
import threading

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import fm, magbias, native, trig
from fieldahrs.base import PITCH_MARGIN
from fieldahrs.sim.synthetic import from_rates, tumbling

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"C kernel not built: {native.REASON}")

DT = 0.01
CONFIGS = {
    "FM": {},
    "FM+bias": {"bias_compensation": True},
    "FM+horizontal": {"horizontal_mag": True},
    "FM+horizontal+bias": {"bias_compensation": True, "horizontal_mag": True},
}


def bits(a):
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.int64)


def vectors(est, keep=None):
    """The four vectors of an FM instance (copies): numpy for C, lists of floats for Python."""
    prm = np.array(est._params(), dtype=float)
    if keep is not None:
        prm[fm._KEEP] = keep
    arrays = (np.array(est._xs, dtype=float), np.array(est.bias_filter._a, dtype=float), prm,
              np.array(est.bias_filter._p, dtype=float))
    return arrays, tuple([float(v) for v in a] for a in arrays)


def python_run(lists, g, a, m, dts):
    """The interpreted reference over N samples: status, states and outputs after every sample."""
    xs, bs, prm, bprm = lists
    n = len(dts)
    st, X, B, O = np.empty(n, np.int64), np.empty((n, fm.FM_STATE_SIZE)), np.empty((n, magbias.BIAS_STATE_SIZE)), \
        np.empty((n, fm.FM_OUTPUT_SIZE))
    out = [0.0] * fm.FM_OUTPUT_SIZE
    for k, (gk, ak, mk, d) in enumerate(zip(g.tolist(), a.tolist(), m.tolist(), dts.tolist())):
        st[k] = fm.fm_step(xs, bs, prm, bprm, gk[0], gk[1], gk[2], ak[0], ak[1], ak[2], mk[0], mk[1], mk[2], d)
        fm.fm_outputs(xs, bs, prm, out)
        X[k], B[k], O[k] = xs, bs, out
    return st, X, B, O


def c_run(arrays, g, a, m, dts):
    """The C kernel one sample at a time (``Bound.step``), with the same records."""
    xs, bs, prm, bprm = arrays
    step = native.bind(xs, bs, prm, bprm).step
    n = len(dts)
    st, X, B, O = np.empty(n, np.int64), np.empty((n, fm.FM_STATE_SIZE)), np.empty((n, magbias.BIAS_STATE_SIZE)), \
        np.empty((n, fm.FM_OUTPUT_SIZE))
    out = np.empty(fm.FM_OUTPUT_SIZE)
    for k, (gk, ak, mk, d) in enumerate(zip(g.tolist(), a.tolist(), m.tolist(), dts.tolist())):
        st[k] = step(gk[0], gk[1], gk[2], ak[0], ak[1], ak[2], mk[0], mk[1], mk[2], d)
        native.fm_outputs(xs, bs, prm, out)
        X[k], B[k], O[k] = xs, bs, out
    return st, X, B, O


def c_run_arrays(arrays, g, a, m, dts):
    """The C kernel over the whole arrays in one call (``fa_fm_run``)."""
    n = len(dts)
    euler, quat, bias, std = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3))
    status = np.empty(n, np.int64)
    native.fm_run(*arrays, np.ascontiguousarray(g, float), np.ascontiguousarray(a, float),
                  np.ascontiguousarray(m, float), np.ascontiguousarray(dts, float), euler, quat, status, bias, std)
    return status, np.hstack([euler, quat, bias, std])


def first_difference(ref, got):
    bad = np.nonzero((bits(ref) != bits(got)).reshape(len(ref), -1).any(axis=1))[0]
    if not len(bad):
        return None
    k = bad[0]
    cols = np.nonzero(bits(ref[k]) != bits(got[k]))[0]
    return f"{len(bad)} samples differ, first k={k}, elements {cols.tolist()}: {ref[k][cols]} vs {got[k][cols]}"


def assert_identical(kw, g, a, m, dts, keep=None, with_arrays=True):
    """Python and C from the same FM(**kw), sample by sample (full states) and in one fm_run call."""
    est = fa.FM(**kw)
    arrays, lists = vectors(est, keep)
    arrays2 = tuple(v.copy() for v in arrays)
    dts = np.broadcast_to(np.asarray(dts, float), (len(g),))
    ref = python_run(lists, g, a, m, dts)
    got = c_run(arrays, g, a, m, dts)
    np.testing.assert_array_equal(ref[0], got[0], err_msg="status")
    for name, r, c in zip(("FM state", "bias state", "outputs"), ref[1:], got[1:]):
        msg = first_difference(r, c)
        assert msg is None, f"{name}: {msg}"
    if with_arrays:
        status, outs = c_run_arrays(arrays2, g, a, m, dts)
        np.testing.assert_array_equal(ref[0], status, err_msg="status (fm_run)")
        msg = first_difference(ref[3], outs)
        assert msg is None, f"outputs (fm_run): {msg}"
        assert np.array_equal(bits(arrays2[0]), bits(lists[0])) and np.array_equal(bits(arrays2[1]), bits(lists[1]))
    return ref


# ------------------------------------------------------------------------------- the inputs
def noisy(motion, seed, g_sd=0.003, a_sd=0.03, m_sd=0.3):
    rng = np.random.default_rng(seed)
    return (motion.gyro + rng.normal(scale=g_sd, size=motion.gyro.shape),
            motion.acc + rng.normal(scale=a_sd, size=motion.acc.shape),
            motion.mag + rng.normal(scale=m_sd, size=motion.mag.shape))


def faulty(n=4000, seed=7):
    """A tumbling run with a hard iron and every kind of bad sample and step."""
    t = np.arange(n) * DT
    w = np.column_stack([0.4 * np.sin(0.5 * t), 0.3 * np.cos(0.3 * t), 0.25 + 0.2 * np.sin(0.1 * t)])
    g, a, m = noisy(from_rates(w, DT, x0=(0.1, -0.1, 0.5), mag_bias=(5.0, -3.0, 8.0)), seed)
    # the first samples without a usable field: initialisation waits
    m[0:3] = np.nan
    a[3] = 0.0
    # NaN, +-inf, zero vectors, huge values, an accelerometer off g, a field along gravity
    g[500:520, 1] = np.nan
    g[530:533] = (np.inf, 0.0, 0.0)
    g[540, 2] = -np.inf
    g[545] = (1e30, -1e30, 0.0)              # huge: saturated (usable with ranges=None)
    g[550] = (1e308, 1e308, 0.0)             # |w|² overflows: invalid
    a[700:710] = 0.0
    a[720] = (np.nan, 0.0, -9.8)
    a[721] = (1e200, 0.0, 0.0)               # |a|² overflows -> invalid
    a[722:725, 2] = -np.inf
    a[300:310, 2] = -40.0                    # |a| off g: ACC_NORM
    a[311] = (1e-13, 0.0, 0.0)               # |a|² below 1e-24
    m[900:950, 2] = np.inf
    m[960:963] = 0.0
    m[970] = (1e-13, 0.0, 0.0)
    m[980] = (-np.inf, np.nan, 1.0)
    m[990:1000] = a[990:1000] * 4.0          # field along gravity: no horizontal component
    m[1010] = (1e150, 1e150, -1e150)         # huge but finite field
    a[1020] = (1e-300, 1e-300, 1e-300)
    dts = np.full(n, DT)
    dts[[1500, 1600, 1700, 1800, 1900, 1950]] = (0.0, -1.0, np.nan, 2.0, np.inf, 100.0)
    dts[2000:2010] = 1e-9
    dts[2010] = 5e-324
    dts[2020] = -0.0
    dts[2030] = 0.999
    dts[2031] = 1.0
    dts[2032] = 1.0 + 2.0 ** -52
    # a gap during bad data: the bias filter loses and regains track
    g[2500:2510] = np.nan
    dts[2505] = np.nan
    m[2600:2700] = np.nan
    return g, a, m, dts


@pytest.mark.parametrize("name", list(CONFIGS))
def test_faults_and_gaps_bit_identical(name):
    g, a, m, dts = faulty()
    ref = assert_identical(CONFIGS[name], g, a, m, dts)
    st = np.bitwise_or.reduce(ref[0])
    expected = (fa.Status.GYRO_INVALID | fa.Status.ACC_INVALID | fa.Status.ACC_NORM | fa.Status.MAG_INVALID
                | fa.Status.DT_INVALID | fa.Status.DT_GAP | fa.Status.NOT_INITIALISED)
    assert st & expected == expected, fa.Status(st)
    if name == "FM+horizontal":                  # the field along gravity (with the bias filter,
        assert st & fa.Status.MAG_DEGENERATE     # the compensated field is not)


@pytest.mark.parametrize("name", ["FM", "FM+horizontal+bias"])
def test_without_k_bookkeeping_bit_identical(name):
    g, a, m, dts = faulty(n=3000, seed=11)
    assert_identical(CONFIGS[name], g, a, m, dts, keep=0.0)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_saturation_bit_identical(name):
    """Finite sensor ranges that the data reach: SATURATED, the vector not used."""
    mo = tumbling(duration=40.0, amplitude=0.6, mag_bias=(6.0, -4.0, 9.0))
    g, a, m = noisy(mo, 3, a_sd=0.5, m_sd=0.5)
    kw = dict(CONFIGS[name], gyro_range=0.5, acc_range=9.9, mag_range=44.0, x0=(0.05, -0.05, 0.3))
    ref = assert_identical(kw, g, a, m, DT)
    st = np.bitwise_or.reduce(ref[0])
    assert st & fa.Status.SATURATED and st & fa.Status.GYRO_INVALID
    assert (ref[0] & fa.Status.SATURATED).mean() > 0.05


@pytest.mark.parametrize("name", list(CONFIGS))
def test_pitch_through_90_degrees_bit_identical(name):
    """Pitching up through +90° and down through -90° (PITCH_GUARD: the Euler singularity)."""
    n = 6000
    t = np.arange(n) * DT
    q = np.where(t < 15, 0.15, np.where(t < 50, -0.15, 0.15))
    mo = from_rates(np.column_stack([0 * t, q, 0 * t]), DT, x0=(0.0, 1.3, 0.3), mag_bias=(3.0, 2.0, -4.0))
    g, a, m = noisy(mo, 5, g_sd=0.0, a_sd=0.01, m_sd=0.1)
    kw = dict(CONFIGS[name], Q=(1e-5, 2e-6, 3e-5), P0=(0.02, 0.01, 0.3), r_acc=1e-3, r_mag=2e-3, acc_tol=0.2)
    ref = assert_identical(kw, g, a, m, DT)
    assert ((ref[0] & fa.Status.PITCH_GUARD) != 0).sum() > 0
    assert np.abs(ref[1][:, 1]).max() == 0.5 * math.pi - PITCH_MARGIN


def mission(duration=200.0, seed=0):
    from fieldahrs.sim import sensors, vehicle
    traj = vehicle.exp1_circle(duration=duration, length=30.0)
    d = sensors.simulate(traj, sensors.SensorConfig(), seed=seed)
    return d.gyro, d.acc, d.mag, d.dt, d.mag_ref


@pytest.mark.parametrize("name", ["FM+bias", "FM+horizontal+bias", "FM"])
def test_simulated_mission_bit_identical(name):
    """The paper's experiment-1 mission (shortened), simulated sensors with hard iron, 20 000 samples."""
    g, a, m, dt, mag_ref = mission()
    assert_identical(dict(CONFIGS[name], mag_ref=mag_ref), g, a, m, dt)


def test_long_run_outputs_bit_identical():
    """100 000 samples (1000 s) with the bias filter: the per-sample outputs of one fm_run call and
    the final states (the per-sample states are compared on the shorter runs above)."""
    g, a, m, dt, mag_ref = mission(duration=1000.0, seed=4)
    g, a, m = g.copy(), a.copy(), m.copy()
    g[50000:50100] = np.nan                 # a stretch without gyro in the middle
    dts = np.full(len(g), dt)
    dts[70000] = 3.0
    for kw in ({"bias_compensation": True}, {"bias_compensation": True, "horizontal_mag": True}):
        est = fa.FM(mag_ref=mag_ref, **kw)
        arrays, (xs, bs, prm, bprm) = vectors(est)
        status, outs = c_run_arrays(arrays, g, a, m, dts)
        out = [0.0] * fm.FM_OUTPUT_SIZE
        ref = np.empty_like(outs)
        for k, (gk, ak, mk, d) in enumerate(zip(g.tolist(), a.tolist(), m.tolist(), dts.tolist())):
            s = fm.fm_step(xs, bs, prm, bprm, gk[0], gk[1], gk[2], ak[0], ak[1], ak[2], mk[0], mk[1], mk[2], d)
            assert s == status[k], k
            fm.fm_outputs(xs, bs, prm, out)
            ref[k] = out
        msg = first_difference(ref, outs)
        assert msg is None, msg
        assert np.array_equal(bits(arrays[0]), bits(xs)) and np.array_equal(bits(arrays[1]), bits(bs))


def test_library_run_agrees_with_c():
    """The library's compiled path (``fieldahrs.run`` on FM) and the C kernel called directly."""
    g, a, m, dts = faulty(n=3000, seed=2)
    for kw in CONFIGS.values():
        est = fa.FM(**kw)
        arrays, _ = vectors(est)
        r = fa.run(est, g, a, m, dts)
        status, outs = c_run_arrays(arrays, g, a, m, dts)
        np.testing.assert_array_equal(r.status, status)
        assert np.array_equal(bits(np.hstack([r.euler, r.quat, r.mag_bias, r.std])), bits(outs))


# ------------------------------------------------------------------------ the pieces
def test_sincos_bit_identical():
    rng = np.random.default_rng(0)
    xs = np.concatenate([rng.uniform(-4, 4, 20000), rng.uniform(-1e4, 1e4, 5000), rng.normal(size=2000) * 1e-8,
                         np.arange(-40, 41) * (math.pi / 4), np.arange(-40, 41) * (math.pi / 4) + 1e-16,
                         [0.0, -0.0, 5e-324, 1e-300, 9999.999999, 1e4, -1e4, 1e4 + 1e-3, 1e6, 1e22, 1e300, -1e300,
                          math.nan]])
    s, c = ctypes_sincos(xs)
    ref = np.array([trig.sincos(float(x)) for x in xs])
    assert np.array_equal(bits(ref[:, 0]), bits(s)) and np.array_equal(bits(ref[:, 1]), bits(c))


def ctypes_sincos(xs):
    """fa_sincos of the shared object, an exported kernel function but no entry of the binding:
    loaded here with ctypes (as test_trig.py loads the other trigonometric twins)."""
    f = ctypes.CDLL(native.LIBRARY).fa_sincos
    f.restype, f.argtypes = None, [ctypes.c_double, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
    s, c = ctypes.c_double(), ctypes.c_double()
    out = np.empty((len(xs), 2))
    for k, x in enumerate(xs.tolist()):
        f(x, ctypes.byref(s), ctypes.byref(c))
        out[k] = s.value, c.value
    return out[:, 0], out[:, 1]


def test_bias_step_bit_identical():
    mo = tumbling(duration=30.0, mag_bias=(8.0, -5.0, 3.0))
    g, _, m = noisy(mo, 1)
    kf = magbias.MagBiasKF(q_field=0.02, q_bias=1e-3, r=0.3, bias0=(1.0, 2.0, -1.0), bias_std0=40.0)
    a_c, p = np.array(kf._a, dtype=float), np.array(kf._p, dtype=float)
    a_py, p_py = [float(v) for v in a_c], [float(v) for v in p]
    rng = np.random.default_rng(9)
    has_g, has_m = rng.random(len(g)) > 0.05, rng.random(len(g)) > 0.1
    dts = np.where(rng.random(len(g)) > 0.02, DT, rng.choice([0.0, -1.0, 5.0, 1e-9], len(g)))
    m = m.copy()
    m[400:450] *= 10.0                         # the gate rejects, then re-anchors
    m[1200:1500] = m[1200]
    gst = 0
    for k in range(len(g)):
        args = (bool(has_g[k]), *map(float, g[k]), bool(has_m[k]), *map(float, m[k]), float(dts[k]))
        b_c = native.bias_step(a_c, p, *args)
        b_py = magbias.bias_step(a_py, p_py, *args)
        assert b_c[3] == b_py[3], k
        gst |= b_py[3]
        assert np.array_equal(bits(b_c[:3]), bits(b_py[:3])), k
        assert np.array_equal(bits(a_c), bits(a_py)), k
    assert gst == fa.Status.MAG_GATED | fa.Status.GATE_REANCHOR


def test_bias_predict_and_update_bit_identical():
    """bias_predict and bias_update on their own (MagBiasKF.predict/update), the gate included."""
    mo = tumbling(duration=20.0, mag_bias=(-6.0, 5.0, 2.0))
    g, _, m = noisy(mo, 2)
    m[600:640] *= 8.0
    kf = magbias.MagBiasKF(gate_timeout=0.2)
    a_c, p = np.array(kf._a, dtype=float), np.array(kf._p, dtype=float)
    a_py, p_py = [float(v) for v in a_c], [float(v) for v in p]
    rng = np.random.default_rng(4)
    for k in range(len(g)):
        gk, mk = g[k].tolist(), m[k].tolist()
        has_g = bool(rng.random() > 0.05)
        native.bias_predict(a_c, p, has_g, *gk, DT)
        magbias.bias_predict(a_py, p_py, has_g, *gk, DT)
        assert native.bias_update(a_c, p, *mk, DT, *gk) == magbias.bias_update(a_py, p_py, *mk, DT, *gk), k
        assert np.array_equal(bits(a_c), bits(a_py)), k


def test_checked_and_bound_entries_agree():
    """fm_step (the vectors checked on every call) and Bound.step (their addresses, checked once)."""
    g, a, m, dts = faulty(n=3000, seed=8)
    (xs1, bs1, prm, bprm), _ = vectors(fa.FM(bias_compensation=True, horizontal_mag=True))
    xs2, bs2 = xs1.copy(), bs1.copy()
    step = native.bind(xs2, bs2, prm, bprm).step
    for k in range(len(g)):
        u = (*g[k].tolist(), *a[k].tolist(), *m[k].tolist(), float(dts[k]))
        assert native.fm_step(xs1, bs1, prm, bprm, *u) == step(*u)
        assert np.array_equal(bits(xs1), bits(xs2)) and np.array_equal(bits(bs1), bits(bs2))


def test_fm_step_wrapper_on_the_fm_instance_vectors():
    """native.fm_step takes the very vectors an FM instance holds (native.Vector with the kernel)."""
    est = fa.FM(bias_compensation=True)
    if isinstance(est._xs, list):
        pytest.skip("interpreted mode: the instance holds lists")
    twin = fa.FM(bias_compensation=True)
    g, a, m, dts = faulty(n=3000, seed=4)
    for k in range(len(g)):
        s = native.fm_step(est._xs, est.bias_filter._a, est._params(), est.bias_filter._p, *g[k], *a[k], *m[k],
                           dts[k])
        twin.step(g[k], a[k], m[k], dts[k])
        assert s == twin.status
    assert np.array_equal(bits(est._xs), bits(twin._xs))
    assert np.array_equal(bits(est.bias_filter._a), bits(twin.bias_filter._a))


def test_huge_gyro_without_ranges_bit_identical():
    """ranges=None and gyro rates of 1e150 rad/s (|w|² finite: used; the angles pass 1e15 rad, where
    wrap_angle gives 0) and 1e300 (|w|² overflows: GYRO_INVALID), with and without the bias filter."""
    g, a, m, dts = faulty(n=3000, seed=13)
    g[1200] = (1e150, -1e150, 1e150)
    g[1300:1303] = (1e150, 0.0, 0.0)
    g[1400] = (1e300, 1e300, 0.5)
    g[1500] = (1e154, 1e154, 0.0)
    for name in ("FM", "FM+bias", "FM+horizontal+bias"):
        ref = assert_identical(dict(CONFIGS[name], gyro_range=None, acc_range=None, mag_range=None), g, a, m, dts)
        assert ref[0][1400] & fa.Status.GYRO_INVALID and not ref[0][1200] & fa.Status.GYRO_INVALID


# ---------------------------------------------------------------- the innovation gates
def gate_faults(kind, n=3000, seed=31):
    """A tumbling run (hard iron) with a fault that the chi-square gates catch: ``glitch`` a 20 rad/s
    one-sample gyro spike (the prediction turned away: the gates reject until they re-anchor),
    ``mag10`` the magnetometer at 10x for 0.5 s, ``frozen`` the magnetometer stuck for 4 s while the
    body turns, ``lost`` ignored samples (dt 0, NaN, negative) each followed by a rejected sample
    (the LOST clocks: re-anchoring at once)."""
    t = np.arange(n) * DT
    w = np.column_stack([0.5 * np.sin(0.4 * t), 0.35 * np.cos(0.25 * t), 0.3 + 0.2 * np.sin(0.15 * t)])
    g, a, m = noisy(from_rates(w, DT, x0=(0.1, -0.05, 0.4), mag_bias=(4.0, -6.0, 5.0)), seed)
    dts = np.full(n, DT)
    if kind == "glitch":
        g[800] = (20.0, 0.0, 0.0)
        g[1900] = (0.0, -20.0, 20.0)
    elif kind == "mag10":
        m[900:950] *= 10.0
        m[2000:2050] *= 10.0
    elif kind == "frozen":
        m[1000:1400] = m[1000]
        m[2100:2500] = m[2100]
    elif kind == "lost":
        for k, d in ((700, 0.0), (1200, np.nan), (1700, -1.0), (2200, 0.0)):
            dts[k] = d
            dts[k + 1: k + 3] = d          # a sequence of ignored samples
            g[k + 3] = (0.0, 15.0, 0.0)     # then a glitch: the next rejection re-anchors at once
            m[k + 20] *= 10.0
    return g, a, m, dts


GATE_KINDS = ("glitch", "mag10", "frozen", "lost")


@pytest.mark.parametrize("kind", GATE_KINDS)
@pytest.mark.parametrize("name", list(CONFIGS))
def test_gates_bit_identical(name, kind):
    g, a, m, dts = gate_faults(kind)
    ref = assert_identical(CONFIGS[name], g, a, m, dts)
    st = np.bitwise_or.reduce(ref[0])
    assert st & (fa.Status.ACC_GATED | fa.Status.MAG_GATED), fa.Status(st)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_gates_fire_and_reanchor(name):
    """Over the gate fault set every gate bit occurs, GATE_REANCHOR included (the test above would
    otherwise compare filters whose gates never fire)."""
    seen = 0
    for kind in GATE_KINDS:
        ref = assert_identical(CONFIGS[name], *gate_faults(kind, n=2600), with_arrays=False)
        seen |= int(np.bitwise_or.reduce(ref[0]))
    want = fa.Status.MAG_GATED | fa.Status.GATE_REANCHOR
    assert seen & want == want, fa.Status(seen)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_gate_off_bit_identical(name):
    """gate=False (the paper's filters, no gate bit ever) on the gate faults and the fault set."""
    for g, a, m, dts in (gate_faults("glitch"), gate_faults("frozen"), faulty(n=3000, seed=17)):
        ref = assert_identical(dict(CONFIGS[name], gate=False), g, a, m, dts)
        assert not np.bitwise_or.reduce(ref[0]) & (fa.Status.ACC_GATED | fa.Status.MAG_GATED
                                                    | fa.Status.GATE_REANCHOR)


def test_gate_parameters_bit_identical():
    """A tight gate (level 0.01), a short timeout and no timing term: the gates fire on clean data."""
    g, a, m, dts = gate_faults("mag10", n=2500, seed=5)
    for name in ("FM", "FM+horizontal+bias"):
        kw = dict(CONFIGS[name], gate=0.01, gate_timeout=0.05, gate_sync=0.0)
        ref = assert_identical(kw, g, a, m, dts)
        # with the bias filter its hard-iron guard keeps the 10x field (far off |m_g|) out: rejected
        # throughout, never re-anchored on
        want = fa.Status.MAG_GATED if "bias" in name else fa.Status.GATE_REANCHOR
        assert np.bitwise_or.reduce(ref[0]) & want


# ------------------------------------------------------------------ instances and threads
def test_two_threads_equal_two_sequential_runs():
    g1, a1, m1, d1 = faulty(n=4000, seed=21)
    g2, a2, m2, dt2, mag_ref = mission(duration=150.0, seed=3)
    d2 = np.full(len(g2), dt2)
    jobs = [({"bias_compensation": True}, g1, a1, m1, d1),
            ({"bias_compensation": True, "horizontal_mag": True, "mag_ref": mag_ref}, g2, a2, m2, d2)]

    def once(kw, g, a, m, d, reps=20):
        arrays, _ = vectors(fa.FM(**kw))
        res = [c_run_arrays(arrays, g, a, m, d)[1] for _ in range(reps)]   # the state carries on
        return np.stack(res), arrays

    seq = [once(*j) for j in jobs]
    par = [None, None]

    def worker(i):
        par[i] = once(*jobs[i])

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for (o1, v1), (o2, v2) in zip(seq, par):
        assert np.array_equal(bits(o1), bits(o2))
        for x, y in zip(v1, v2):
            assert np.array_equal(bits(x), bits(y))


# --------------------------------------------------------------------- argument checks
def test_wrong_arrays_raise_and_never_reach_c():
    fm_step = native.fm_step
    arrays, _ = vectors(fa.FM(bias_compensation=True))
    xs, bs, prm, bprm = arrays
    u = (0.0, 0.0, 0.0, 0.0, 0.0, -9.8, 30.0, -4.0, 39.0, DT)
    bad = {
        "list": ([float(v) for v in xs], TypeError),
        "float32": (xs.astype(np.float32), TypeError),
        "int64": (xs.astype(np.int64), TypeError),
        "short": (xs[:-1].copy(), ValueError),
        "long": (np.zeros(fm.FM_STATE_SIZE + 1), ValueError),
        "2-D": (xs.reshape(1, -1), ValueError),
        "strided": (np.zeros(2 * fm.FM_STATE_SIZE)[::2], ValueError),
        "read-only": (np.frombuffer(xs.tobytes(), dtype=float), ValueError),
        "big-endian": (xs.astype(">f8"), TypeError),
    }
    for name, (v, exc) in bad.items():
        with pytest.raises(exc):
            fm_step(v, bs, prm, bprm, *u)
        with pytest.raises(exc):
            native.bind(v, bs, prm, bprm)
    with pytest.raises(ValueError):
        fm_step(xs, xs, prm, bprm, *u)              # bs of the FM state's size
    with pytest.raises(ValueError):
        fm_step(xs, bs, bprm, prm, *u)              # parameters swapped
    with pytest.raises(ValueError):
        native.bias_step(bs[:10].copy(), bprm, True, 0.0, 0.0, 0.0, True, 1.0, 2.0, 3.0, DT)
    with pytest.raises(TypeError):
        fm_step(xs, bs, prm, bprm, "a", *u[1:])            # not a number
    bs2 = bs.copy()
    assert fm_step(xs.copy(), bs2, prm, bprm, *u) == native.bind(xs.copy(), bs.copy(), prm, bprm).step(*u)
    n = 10
    good = dict(gyro=np.zeros((n, 3)), acc=np.zeros((n, 3)), mag=np.zeros((n, 3)), dts=np.zeros(n),
                euler=np.empty((n, 3)), quat=np.empty((n, 4)), status=np.empty(n, np.int64), bias=np.empty((n, 3)),
                std=np.empty((n, 3)))
    native.fm_run(xs, bs, prm, bprm, **good)
    for key, v in (("acc", np.zeros((n - 1, 3))), ("mag", np.zeros((n, 3), np.float32)), ("quat", np.empty((n, 3))),
                   ("status", np.empty(n, np.int32)), ("dts", np.zeros((n, 1))), ("std", np.empty((3, n)).T),
                   ("gyro", np.zeros(3 * n)), ("euler", np.frombuffer(np.zeros(3 * n).tobytes()).reshape(n, 3))):
        with pytest.raises((TypeError, ValueError)):
            native.fm_run(xs, bs, prm, bprm, **dict(good, **{key: v}))


@pytest.mark.parametrize("comp", [False, True], ids=["FM", "FM+bias"])
def test_ignored_step_after_an_implausible_field_bit_identical(comp):
    """Steps with dt 0, < 0 or NaN after the plausibility test found its cause (a field in Gauss):
    the C gives the Python's status, DT_INVALID alone (an ignored sample's fields are not looked
    at, the plausibility test's verdict included), and the same states."""
    from fieldahrs.status import DT_INVALID, IMPLAUSIBLE
    n = 400
    t = np.arange(n) * DT
    w = np.column_stack([0.4 * np.sin(0.5 * t), 0.3 * np.cos(0.3 * t), np.full(n, 0.25)])
    g, a, m = noisy(from_rates(w, DT, x0=(0.1, -0.1, 0.5)), 3)
    dts = np.full(n, DT)
    dts[[350, 360, 370]] = 0.0, -1.0, np.nan
    st = assert_identical({"bias_compensation": comp}, g, a, m / 100.0, dts)[0]
    assert st[349] & IMPLAUSIBLE and (st[[350, 360, 370]] == DT_INVALID).all()


def test_every_entry_names_its_wrong_argument():
    """The extension module's entries other than the steps check their arrays in C as the steps
    do (one checker): the wrong argument is named with what it must be, and the exception is
    TypeError for another type or dtype, ValueError for another shape or layout."""
    n = 4
    ok = dict(gyro=np.zeros((n, 3)), acc=np.zeros((n, 3)), mag=np.zeros((n, 3)), dts=np.zeros(n),
              euler=np.empty((n, 3)), quat=np.empty((n, 4)), status=np.empty(n, np.int64), bias=np.empty((n, 3)),
              std=np.empty((n, 3)))
    est = {m: c(bias_compensation=True) for m, c in (("ekf", fa.EKF), ("cf", fa.CF), ("necf", fa.NECF))}
    v = {m: [np.array(x, dtype=float) for x in (e._xs, e.bias_filter._a, e._params(), e.bias_filter._p)]
         for m, e in est.items()}
    fmq = fa.FMQ(rest=True)
    q = [np.array(x, dtype=float) for x in fmq._vectors()]
    bad = [
        (lambda: native.ekf_run(*v["ekf"], **dict(ok, quat=np.empty((n, 3)))), ValueError,
         "quat must have shape (4, 4), got (4, 3)"),
        (lambda: native.cf_run(*v["cf"], **dict(ok, status=np.empty(n, np.int32))), TypeError,
         "status must have dtype int64"),
        (lambda: native.necf_run(*v["necf"], **dict(ok, gyro=np.zeros(3 * n))), ValueError,
         "gyro must have shape (N, 3), got (12,)"),
        (lambda: native.cf_outputs(*v["cf"][:3], np.zeros(12)), ValueError, "out must have shape (13,)"),
        (lambda: native.necf_outputs(v["necf"][0][:-1].copy(), *v["necf"][1:3], np.zeros(13)), ValueError, "xs"),
        (lambda: native.fmq_outputs(q[0], q[3], q[4], [0.0] * 13), TypeError, "out must be a float64 vector"),
        (lambda: native.fmq_run(*q, **dict(ok, std=np.empty((3, n)).T)), ValueError, "std must be a C-contiguous"),
        (lambda: native.fmq_reset_state(q[0], q[1][:-1].copy(), q[2], q[4], q[5]), ValueError, "es must have shape"),
        (lambda: native.ellipsoid_update(q[1].astype(np.float32), q[5], 0, 0, 0, 1, 2, 3, 0.01), TypeError,
         "s must have dtype float64"),
        (lambda: native.rest_update(q[2], q[6][:-1].copy(), True, 0, 0, 0, True, 0, 0, -9.8, 0.01), ValueError,
         "p must have shape"),
        (lambda: native.image_pack(6, 0, [q[0], [0.0, 1.0]]), TypeError, "state vector 1"),
        (lambda: native.image_unpack(6, [np.frombuffer(q[0].tobytes())], fmq.get_image()), ValueError,
         "state vector 0 must be a C-contiguous, writeable"),
        (lambda: native.ldlt_solve(np.eye(3), 3, [1.0, 2.0]), ValueError, "y n"),
        (lambda: native.bias_predict(v["ekf"][1], v["ekf"][3], True, 0, 0, 0, "x"), TypeError, "must be real number"),
    ]
    for call, exc, text in bad:
        with pytest.raises(exc) as e:
            call()
        assert text in str(e.value), (text, str(e.value))
    with pytest.raises(TypeError, match="13 arguments"):
        native.fm_run_fast(*v["ekf"])


@pytest.mark.skipif(not fa.native.AVAILABLE, reason="needs the C kernel")
def test_a_kernel_built_from_another_layout_list_is_stale():
    """The kernel reports every slot's offset (``_kernel.LAYOUT``, in the list's order); a list that
    moved one slot within its block (the vectors' sizes the same) makes the import run
    interpreted with a reason that says so, instead of the kernel reading the vectors at its old
    offsets."""
    import subprocess
    import sys
    assert tuple(fa.native._ext.LAYOUT) == tuple(fa.layout.OFFSETS.values())
    code = ("import warnings; warnings.simplefilter('ignore')\n"
            "from fieldahrs import layout\n"
            "k = list(layout.OFFSETS)\n"
            "layout.OFFSETS[k[3]], layout.OFFSETS[k[4]] = layout.OFFSETS[k[4]], layout.OFFSETS[k[3]]\n"
            "from fieldahrs import native\n"
            "print(native.AVAILABLE, native.REASON)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("False ") and "stale" in out.stdout and "layout list" in out.stdout, out.stdout
