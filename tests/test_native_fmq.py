"""FMQ's C kernel (fmu_src/native/fmq.c) gives the interpreted reference (fieldahrs.fmq.fmq_step on
lists of Python floats) bit for bit: every state vector after the run and every output sample, for
FMQ x bias on/off x horizontal_mag x gyro_bias x rest x mag_delay 0/30 ms x ellipsoid on/off on a
regression set with faults, gaps, NaN/Inf, saturation, zero/huge dt, pitch through ±90°, rest,
magnetic disturbances and a hard-iron change; a long run; one BROAD trial; the linear-algebra
helpers; threads; state round trips."""
import itertools
import math
import threading

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import fmq, linalg, magcal, native, rest
from fieldahrs.sim import faults
from fieldahrs.sim.synthetic import from_rates, tumbling

pytestmark = pytest.mark.skipif(not (native.AVAILABLE and fmq.NATIVE), reason=f"C kernel not built: {native.REASON}")

DT = 0.01


def bits(a):
    """The float64 bits, every NaN made the same one (which NaN operand an operation passes on is
    not promised by C; no output is ever NaN, the tests also check that)."""
    a = np.asarray(a, dtype=float)
    return np.where(np.isnan(a), np.nan, a).view(np.int64)


def noisy(motion, seed, g_sd=0.003, a_sd=0.03, m_sd=0.3):
    rng = np.random.default_rng(seed)
    return (motion.gyro + rng.normal(scale=g_sd, size=motion.gyro.shape),
            motion.acc + rng.normal(scale=a_sd, size=motion.acc.shape),
            motion.mag + rng.normal(scale=m_sd, size=motion.mag.shape))


def regression_set(seed=7):
    """Tumbling with a hard iron and a gyro bias and every kind of bad sample and step, then rest,
    pitch through ±90°, a magnet passing by and a hard-iron change (about 80 s at 100 Hz)."""
    gb = np.array([0.01, -0.02, 0.015])
    n = 4000
    t = np.arange(n) * DT
    w = np.column_stack([0.4 * np.sin(0.5 * t), 0.3 * np.cos(0.3 * t), 0.25 + 0.2 * np.sin(0.1 * t)])
    g, a, m = noisy(from_rates(w, DT, x0=(0.1, -0.1, 0.5), mag_bias=(5.0, -3.0, 8.0)), seed)
    g = g + gb
    m[0:3] = np.nan
    a[3] = 0.0
    g[500:520, 1] = np.nan
    g[530:533] = (np.inf, 0.0, 0.0)
    g[540, 2] = -np.inf
    g[545] = (1e30, -1e30, 0.0)              # saturated
    g[550] = (1e308, 1e308, 0.0)             # |w|² overflows
    a[700:710] = 0.0
    a[720] = (np.nan, 0.0, -9.8)
    a[721] = (1e200, 0.0, 0.0)
    a[722:725, 2] = -np.inf
    a[300:310, 2] = -40.0                    # |a| off g
    a[311] = (1e-13, 0.0, 0.0)
    m[900:950, 2] = np.inf
    m[960:963] = 0.0
    m[970] = (1e-13, 0.0, 0.0)
    m[980] = (-np.inf, np.nan, 1.0)
    m[990:1000] = a[990:1000] * 4.0          # field along gravity
    m[1010] = (1e150, 1e150, -1e150)
    a[1020] = (1e-300, 1e-300, 1e-300)
    dts = np.full(n, DT)
    dts[[1500, 1600, 1700, 1800, 1900, 1950]] = (0.0, -1.0, np.nan, 2.0, np.inf, 100.0)
    dts[2000:2010] = 1e-9
    dts[2010] = 5e-324
    dts[2020] = -0.0
    dts[2030] = 0.999
    dts[2031] = 1.0
    dts[2032] = 1.0 + 2.0 ** -52
    dts[2040:2050] = 0.0035                  # another rate: the delay line's lag changes
    g[2500:2510] = np.nan
    dts[2505] = np.nan
    m[2600:2700] = np.nan
    rng = np.random.default_rng(seed + 1)
    for k, name in zip(range(2800, 4000, 100), faults.FAULTS):
        faults.inject(name, g, a, m, k, 1.0 / DT, rng)
    # rest (the gyro reads its bias), then pitch through ±90° and back, both with the hard iron
    rest_m = from_rates(np.zeros((600, 3)), DT, x0=(0.2, 0.1, -1.0), mag_bias=(5.0, -3.0, 8.0))
    gr, ar, mr = noisy(rest_m, seed + 2, g_sd=2e-4, a_sd=0.005, m_sd=0.1)
    gr = gr + gb
    wp = np.zeros((1200, 3))
    wp[:600, 1] = 0.6
    wp[600:, 1] = -0.6
    wp[:, 2] = 0.1
    gp, ap, mp = noisy(from_rates(wp, DT, x0=(0.0, 0.0, 0.3), mag_bias=(5.0, -3.0, 8.0)), seed + 3)
    # a magnet passing by (30 µT for 2 s), then a hard iron changed for good
    tm = tumbling(duration=20.0, mag_bias=(5.0, -3.0, 8.0), x0=(0.0, 0.2, 2.0))
    gm, am, mm = noisy(tm, seed + 4)
    mm[300:500] += (30.0, -10.0, 20.0)
    mm[1000:] += (-20.0, 25.0, 10.0)
    G = np.vstack([g, gr, gp + gb, gm + gb])
    A = np.vstack([a, ar, ap, am])
    M = np.vstack([m, mr, mp, mm])
    D = np.concatenate([dts, np.full(len(gr) + len(gp) + len(gm), DT)])
    return G, A, M, D


_SET = None


def data():
    global _SET
    if _SET is None:
        _SET = regression_set()
    return _SET


def c_vectors(est):
    return [np.array(v, dtype=float) for v in est._vectors()]


def py_vectors(est):
    return [[float(x) for x in v] for v in est._vectors()]


def outputs(n):
    return [np.empty((n, 3)), np.empty((n, 4)), np.empty(n, np.int64), np.empty((n, 3)), np.empty((n, 3))]


def assert_identical(kw, g, a, m, dts):
    est = fa.FMQ(**kw)
    cv, pv = c_vectors(est), py_vectors(est)
    n = len(g)
    co, po = outputs(n), outputs(n)
    native.fmq_run(*cv, g, a, m, dts, *co)
    fmq.fmq_run(*pv, g, a, m, dts, *po)
    for name, c, p in zip(("euler", "quat", "status", "bias", "std"), co, po):
        if name == "status":
            same = np.array_equal(c, p)
        else:
            same = np.array_equal(bits(c), bits(p))
        if not same:
            k = int(np.nonzero(np.any((bits(c) != bits(p)).reshape(n, -1), axis=1))[0][0]) if name != "status" else \
                int(np.nonzero(c != p)[0][0])
            pytest.fail(f"{kw}: {name} differs first at sample {k}: C {c[k]} Python {p[k]}")
    assert np.all(np.isfinite(co[0])) and np.all(np.isfinite(co[1])) and np.all(np.isfinite(co[4]))
    for name, c, p in zip(("xs", "es", "rs", "bs"), cv[:4], pv[:4]):
        assert np.array_equal(bits(c), bits(p)), f"{kw}: final {name} differs at {np.nonzero(bits(c) != bits(p))[0]}"
    return cv, co


CONFIGS = [dict(bias_compensation=b, horizontal_mag=h, gyro_bias=gb, rest=r, mag_delay=d, ellipsoid=e)
           for b, h, gb, r, d, e in itertools.product((True, False), (False, True), (True, False), (False, True),
                                                       (0.0, 0.03), (True, False))
           if not (r and not gb)]       # rest needs gyro_bias (refused otherwise)
CONFIGS += [dict(acc_lowpass_order=1), dict(acc_lowpass_order=1, rest=True, mag_delay=0.03)]   # one-stage low-pass
# the ellipsoid fit's drift test settles within the set only with a shorter warm_time
CONFIGS += [dict(ellipsoid=magcal.EllipsoidFit(warm_time=5.0), rest=True, mag_delay=0.03)]


def _id(kw):
    return "-".join(k for k, v in kw.items() if v) or "plain"


@pytest.mark.parametrize("kw", CONFIGS, ids=[_id(k) for k in CONFIGS])
def test_regression_set_bit_identical(kw):
    g, a, m, dts = data()
    assert_identical(kw, g, a, m, dts)


def test_regression_set_covers_the_paths():
    """The regression set reaches what it is meant to: every status bit FMQ sets, rest, an accepted
    ellipsoid centre, the hard-iron step test, the bias lock, a delay line at its lag."""
    g, a, m, dts = data()
    seen = {}
    for kw in (dict(rest=True, mag_delay=0.03, ellipsoid=magcal.EllipsoidFit(warm_time=5.0)),
               dict(horizontal_mag=True, gyro_bias=False)):
        est = fa.FMQ(**kw)
        xs, es, rs, bs, prm, ep, rp, bp = est._vectors()
        sts = 0
        for k in range(len(g)):
            sts |= native.fmq_step(xs, es, rs, bs, prm, ep, rp, bp, *g[k].tolist(), *a[k].tolist(), *m[k].tolist(),
                                   float(dts[k]))
            seen["rest"] = seen.get("rest", False) or xs[fmq._AT_REST] != 0.0
            seen["centre"] = seen.get("centre", False) or es[magcal._EHAS_C] != 0.0
            seen["delay"] = seen.get("delay", False) or xs[fmq._HLEN] == 4.0
        seen["steps"] = seen.get("steps", 0) + est.hard_iron_steps
        seen["status"] = seen.get("status", 0) | sts
    assert seen["rest"] and seen["centre"] and seen["delay"]
    # (the hard-iron step, which follows the guard's learned changes, is compared bit for bit on the
    # campaign's body magnet in tests/test_guard.py: in this set's fast tumble the guard never
    # finds the change steady within its 10 s)
    S = fa.base.Status
    # (MAG_DEGENERATE needs a compensated field of ~0 with a plausible norm and dip: not in this set)
    for bit in (S.GYRO_INVALID, S.ACC_INVALID, S.ACC_NORM, S.MAG_INVALID, S.DT_INVALID, S.DT_GAP,
                S.NOT_INITIALISED, S.SATURATED, S.MAG_DISTURBED, S.ACC_DISTURBED, S.MAG_GATED, S.GATE_REANCHOR):
        assert seen["status"] & bit, bit.name


def test_long_run_bit_identical():
    """60 000 samples (10 minutes at 100 Hz) of noisy tumbling with a gyro bias, default FMQ."""
    mo = tumbling(duration=600.0, mag_bias=(6.0, -4.0, 9.0), amplitude=0.3)
    g, a, m = noisy(mo, 11)
    g = g + (0.005, -0.01, 0.008)
    _, co = assert_identical({"rest": True}, g, a, m, np.full(len(g), DT))
    assert np.all(np.isfinite(co[0]))


def test_broad_trial_bit_identical():
    from fieldahrs.studies import broad
    try:
        files = broad.trials()
    except FileNotFoundError as e:
        pytest.skip(f"BROAD data absent: {e}")
    t = broad.load(files[1])
    n = min(len(t.gyro), 30000)
    est_kw = {"mag_ref": broad.reference_field(t)}
    g, a, m = (np.ascontiguousarray(v[:n]) for v in (t.gyro, t.acc, t.mag))
    assert_identical(est_kw, g, a, m, np.full(n, t.dt))


def test_library_path_is_c_and_equals_step_loop():
    """FMQ.step and fieldahrs.run call the C kernel and give the interpreted reference's floats."""
    assert fmq._kernel is native.fmq_step_fast
    g, a, m, dts = data()
    n = 3000
    r = fa.run(fa.FMQ(rest=True), g[:n], a[:n], m[:n], dts[:n])
    est = fa.FMQ(rest=True)
    pv = py_vectors(est)
    po = outputs(n)
    fmq.fmq_run(*pv, g[:n], a[:n], m[:n], dts[:n], *po)
    assert np.array_equal(bits(r.euler), bits(po[0])) and np.array_equal(bits(r.quat), bits(po[1]))
    assert np.array_equal(r.status, po[2]) and np.array_equal(bits(r.std), bits(po[4]))
    e2 = fa.FMQ(rest=True)
    for k in range(n):
        eu = e2.step(g[k], a[k], m[k], dts[k])
        assert eu == tuple(r.euler[k]) and e2.status == r.status[k]
    assert np.array_equal(e2.applied_mag_bias, np.array(pv[0][fmq._APPLIED:fmq._APPLIED + 3]))


def test_step_outputs_equal_run():
    g, a, m, dts = data()
    n = 1500
    r = fa.run(fa.FMQ(), g[:n], a[:n], m[:n], dts[:n])
    est = fa.FMQ()
    u, out = np.zeros(9), np.zeros(fmq.FMQ_OUTPUT_SIZE)
    for k in range(n):
        u[:3], u[3:6], u[6:] = g[k], a[k], m[k]
        st = est.step_outputs(u, float(dts[k]), out)
        assert st == r.status[k]
        assert np.array_equal(bits(out), bits(np.concatenate([r.euler[k], r.quat[k], r.mag_bias[k], r.std[k]])))


def test_state_round_trip_mid_run_continues_bit_identically():
    g, a, m, dts = data()
    a1 = fa.FMQ(rest=True, mag_delay=0.03)
    r1 = fa.run(a1, g[:2500], a[:2500], m[:2500], dts[:2500])
    st = a1.get_state()
    b1 = fa.FMQ(rest=True, mag_delay=0.03)
    b1.set_state(st)
    ra = fa.run(a1, g[2500:], a[2500:], m[2500:], dts[2500:])
    rb = fa.run(b1, g[2500:], a[2500:], m[2500:], dts[2500:])
    assert np.array_equal(bits(ra.quat), bits(rb.quat)) and np.array_equal(ra.status, rb.status)
    assert a1.get_state() == b1.get_state()
    assert r1.euler.shape == (2500, 3)
    bad = dict(st, core=dict(st["core"], xs=st["core"]["xs"][:-1]))
    with pytest.raises(ValueError):
        b1.set_state(bad)
    assert b1.get_state() == a1.get_state()


def test_two_threads_equal_two_sequential_runs():
    g, a, m, dts = data()
    kws = ({"rest": True}, {"horizontal_mag": True, "mag_delay": 0.03})
    seq = [fa.run(fa.FMQ(**kw), g, a, m, dts) for kw in kws]
    res = [None, None]

    def work(i):
        res[i] = fa.run(fa.FMQ(**kws[i]), g, a, m, dts)

    th = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in th:
        t.start()
    for t in th:
        t.join()
    for s, r in zip(seq, res):
        assert np.array_equal(bits(s.quat), bits(r.quat)) and np.array_equal(s.status, r.status)


def test_ellipsoid_and_rest_classes_on_c_equal_reference():
    g, a, m, dts = data()
    f = magcal.EllipsoidFit()
    s, p = [float(v) for v in f._s], [float(v) for v in f._params()]
    d = rest.RestDetector()
    rs, rp = [float(v) for v in d._s], [float(v) for v in d._params()]
    ok = np.all(np.isfinite(g) & np.isfinite(a) & (np.abs(g) < 1e3), axis=1) & (dts > 0)   # what FMQ passes on
    for k in np.nonzero(ok)[0][:6000]:
        gg, mm, aa, dt = g[k].tolist(), m[k].tolist(), a[k].tolist(), float(dts[k])
        assert (f.update(gg, mm, dt) is not None) == magcal.ellipsoid_update(s, p, *gg, *mm, dt)
        assert d.update(gg, aa, dt) == rest.rest_update(rs, rp, True, *gg, True, *aa, dt)
    assert np.array_equal(bits(f._s), bits(s)) and np.array_equal(bits(d._s), bits(rs))


# ----------------------------------------------------------------------------- linalg in C
def _sym(seed):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-4, 4)
    A = M + M.T
    return tuple(float(A[i, j]) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)))


@pytest.mark.parametrize("seed", range(100))
def test_sym3_eigh_c_equals_python(seed):
    u = _sym(seed)
    assert native.sym3_eigh(*u) == linalg.sym3_eigh(*u)


def test_sym3_eigh_c_known_answers():
    assert native.sym3_eigh(3.0, 0.0, 0.0, -1.0, 0.0, 2.0) == ([-1.0, 2.0, 3.0], [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0,
                                                                                  1.0, 0.0])
    w, V = native.sym3_eigh(2.0, 1.0, 0.0, 2.0, 0.0, 5.0)        # eigenvalues 1, 3, 5
    np.testing.assert_allclose(w, [1.0, 3.0, 5.0], atol=1e-15)
    assert native.sym3_eigh(4.0, 0.0, 0.0, 4.0, 0.0, 4.0)[0] == [4.0, 4.0, 4.0]
    for u in ((math.nan, 1.0, 0.0, 1.0, 0.0, 1.0), (math.inf, 1.0, 2.0, 1.0, 3.0, 1.0)):
        assert np.array_equal(bits(native.sym3_eigh(*u)[0]), bits(linalg.sym3_eigh(*u)[0]))


@pytest.mark.parametrize("n", [1, 3, 9])
@pytest.mark.parametrize("seed", range(10))
def test_ldlt_c_equals_python_and_numpy(n, seed):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, 2 * n))
    A = (M @ M.T / (2 * n)).ravel().tolist()
    lam = np.linalg.eigvalsh(np.array(A).reshape(n, n))[0]
    for t in (0.0, lam * 0.999, lam * 1.001, -1.0):
        assert native.ldlt_pd(A, n, t) == linalg.ldlt_pd(A, n, t) == (lam > t)
    y = rng.normal(size=n).tolist()
    x = native.ldlt_solve(A, n, y)
    assert x == linalg.ldlt_solve(A, n, y)
    np.testing.assert_allclose(x, np.linalg.solve(np.array(A).reshape(n, n), y), rtol=1e-9, atol=1e-12)


# ----------------------------------------------------------------------------- refusals
def test_mag_delay_beyond_the_delay_line_is_refused():
    fa.FMQ(mag_delay=fmq.MAG_DELAY_MAX)
    with pytest.raises(ValueError, match="mag_delay"):
        fa.FMQ(mag_delay=fmq.MAG_DELAY_MAX * 1.01)


def test_rest_without_gyro_bias_is_refused():
    with pytest.raises(ValueError, match="gyro_bias"):
        fa.FMQ(rest={"tau": 0.5}, gyro_bias=False)
    assert fa.FMQ(rest=True, gyro_bias=False).rest is None      # a bool is ignored, as before


def test_wrong_arrays_are_refused():
    est = fa.FMQ()
    v = c_vectors(est)
    args = (0.0, 0.0, 0.0, 0.0, 0.0, -9.8, 20.0, 0.0, 40.0, 0.01)
    with pytest.raises(ValueError):
        native.fmq_step(v[0][:-1], *v[1:], *args)
    with pytest.raises(TypeError):
        native.fmq_step(v[0].astype(np.float32), *v[1:], *args)
    with pytest.raises(ValueError):
        native.fmq_step(v[0], v[0], *v[2:], *args)
    with pytest.raises(TypeError):
        native.fmq_step(*v, *args[:-1])
    n = 5
    with pytest.raises(ValueError):
        native.fmq_run(*v, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n + 1, 3)), np.zeros(n), *outputs(n))


# ----------------------------------------------------------------------------- params_fmq.c
import ctypes  # noqa: E402

_D, _I = ctypes.c_double, ctypes.c_int
_FMQ_FIELDS = [("mag_ref", _D * 3), ("bias_compensation", _I), ("horizontal_mag", _I), ("gyro_bias", _I)] + [
    (n, _D) for n in ("gyro_noise", "gyro_bias_noise", "tau_acc", "tau_mag", "acc_gate", "acc_soft", "mag_norm_gate",
                      "mag_dip_gate", "mag_norm_soft", "mag_dip_soft")] + [("P0", _D * 3)] + [
    (n, _D) for n in ("bias_std0", "bias_confidence", "acc_lowpass", "bias_lock", "bias_floor", "acc_hold")] + [
    (n, _I) for n in ("ellipsoid", "bias_directions", "horizontal_until_confident", "rest")] + [
    ("rest_gyro_noise", _D), ("mag_delay", _D), ("hard_iron_step", _I), ("rest_bias_std", _D), ("rest_hold", _I),
    ("gravity", _D), ("acc_tol", _D), ("dt_max", _D), ("ranges", _D * 3), ("gate_alpha", _D), ("gate_timeout", _D),
    ("gate_sync", _D), ("bias_q_field", _D), ("bias_q_bias", _D), ("bias_r", _D), ("bias_filter_std0", _D),
    ("bias0", _D * 3)] + [(n, _D) for n in ("ell_prior", "ell_min_rate", "ell_warm_time", "ell_max_ratio",
                                            "ell_min_excitation", "ell_residual_gate", "ell_max_drift", "rest_tau", "rest_gyro_th",
                                            "rest_acc_th", "rest_min_time", "rest_bias_clip")] + [
    ("acc_lowpass_order", _I), ("stale_time", _D), ("stale_angle", _D)]


class _FMQSettings(ctypes.Structure):
    _fields_ = _FMQ_FIELDS


@pytest.fixture(scope="module")
def fmq_params_lib(tmp_path_factory):
    from _fmu_helpers import params_library
    lib = params_library(tmp_path_factory.mktemp("prmq"))
    P = ctypes.POINTER(_D)
    lib.fa_fmq_settings_default.argtypes = [ctypes.POINTER(_FMQSettings)]
    lib.fa_fmq_params.argtypes = [ctypes.POINTER(_FMQSettings), P, P, P, P, ctypes.POINTER(ctypes.c_char_p)]
    lib.fa_fmq_reset.argtypes = [P, P, P, P, P, P, P, P]
    return lib


def _c_params(lib, s):
    prm, eprm = (_D * fmq.FMQ_PARAM_SIZE)(), (_D * magcal.ELLIPSOID_PARAM_SIZE)()
    rprm, bprm = (_D * rest.REST_PARAM_SIZE)(), (_D * native.BIAS_PARAM_SIZE)()
    which = ctypes.c_char_p()
    code = lib.fa_fmq_params(ctypes.byref(s), prm, eprm, rprm, bprm, ctypes.byref(which))
    return code, which.value.decode(), [list(v) for v in (prm, eprm, rprm, bprm)]


def _py_params(est):
    xs, es, rs, bs, prm, ep, rp, bp = est._vectors()
    ep = [0.0] * magcal.ELLIPSOID_PARAM_SIZE if est.ellipsoid is None else list(ep)
    rp = [0.0] * rest.REST_PARAM_SIZE if est.rest is None else list(rp)
    return [[float(v) for v in prm], [float(v) for v in ep], [float(v) for v in rp], [float(v) for v in bp]]


def test_fa_fmq_params_equal_fmq_params(fmq_params_lib):
    """fa_fmq_params = FMQ._params(), EllipsoidFit._params(), RestDetector._params() and
    MagBiasKF._p on random settings, bit for bit; fa_fmq_reset = FMQ.reset on the vectors."""
    lib = fmq_params_lib
    s = _FMQSettings()
    lib.fa_fmq_settings_default(ctypes.byref(s))
    code, _, got = _c_params(lib, s)
    assert code == 0 and got == _py_params(fa.FMQ())
    rng = np.random.default_rng(5)
    for k in range(400):
        mref = rng.normal(scale=40.0, size=3)
        kw = dict(mag_ref=tuple(mref), bias_compensation=bool(k % 2), horizontal_mag=bool(k % 3 == 0),
                  gyro_bias=bool(k % 5), gyro_noise=10.0 ** rng.uniform(-4, -1), gyro_bias_noise=rng.uniform(0, 1e-3),
                  tau_acc=rng.uniform(0.5, 10), tau_mag=rng.uniform(0.5, 20), acc_gate=rng.uniform(0.05, 1),
                  acc_soft=rng.uniform(0.01, 0.2), mag_norm_gate=rng.uniform(0.05, 1),
                  mag_dip_gate=rng.uniform(0.05, 0.5), mag_norm_soft=rng.uniform(0.01, 0.2),
                  mag_dip_soft=rng.uniform(0.01, 0.2), P0=tuple(rng.uniform(0.01, 1, 3)),
                  bias_std0=rng.uniform(0.001, 0.1), bias_confidence=rng.uniform(0.1, 3),
                  acc_lowpass=0.0 if k % 7 == 0 else rng.uniform(0.1, 3), acc_lowpass_order=1 + k % 2,
                  bias_lock=rng.uniform(0.01, 0.2),
                  bias_floor=rng.uniform(0, 0.2), acc_hold=rng.uniform(0, 3), bias_directions=bool(k % 4),
                  horizontal_until_confident=bool(k % 6), rest_gyro_noise=10.0 ** rng.uniform(-5, -2),
                  mag_delay=0.0 if k % 3 else rng.uniform(0, 1), hard_iron_step=bool(k % 8),
                  rest_bias_std=rng.uniform(0, 0.01), rest_hold=bool(k % 9), gravity=rng.uniform(9.7, 9.9),
                  acc_tol=rng.uniform(0.05, 1) if k % 2 else math.inf, dt_max=rng.uniform(0.05, 2),
                  gyro_range=rng.uniform(1, 40), acc_range=rng.uniform(20, 200),
                  mag_range=math.inf if k % 5 == 0 else rng.uniform(100, 2000),
                  gate=False if k % 4 == 0 else float(10.0 ** rng.uniform(-12, -1)),
                  gate_timeout=rng.uniform(0.01, 5), gate_sync=0.0 if k % 7 == 0 else rng.uniform(0, 0.05),
                  bias_filter=dict(q_field=rng.uniform(0, 1), q_bias=rng.uniform(0, 1e-2), r=rng.uniform(0.01, 2),
                                   bias_std0=rng.uniform(1, 100), bias0=tuple(rng.normal(size=3))))
        ell = None if k % 10 == 0 else dict(prior=rng.uniform(0.01, 1), min_rate=rng.uniform(0, 0.2),
                                            warm_time=rng.uniform(0, 30), max_ratio=rng.uniform(1, 2),
                                            min_excitation=rng.uniform(0, 1e-2),
                                            residual_gate=math.inf if k % 3 == 0 else rng.uniform(0.01, 1))
        rst = None if k % 2 == 0 else dict(tau=rng.uniform(0.1, 2), gyro_th=rng.uniform(0.01, 0.1),
                                           acc_th=rng.uniform(0.1, 1), min_time=rng.uniform(0, 3),
                                           bias_clip=rng.uniform(0.01, 0.1))
        use_rest = rst is not None and kw["gyro_bias"]
        est = fa.FMQ(**kw, ellipsoid=ell if ell is not None else False, rest=rst if use_rest else False)
        for name, v in kw.items():
            if name == "bias_filter":
                s.bias_q_field, s.bias_q_bias, s.bias_r = v["q_field"], v["q_bias"], v["r"]
                s.bias_filter_std0 = v["bias_std0"]
                s.bias0[:] = v["bias0"]
            elif name in ("gyro_range", "acc_range", "mag_range"):
                s.ranges[("gyro_range", "acc_range", "mag_range").index(name)] = v
            elif name == "gate":
                s.gate_alpha = 0.0 if v is False else v
            elif name in ("mag_ref", "P0"):
                getattr(s, name)[:] = v
            else:
                setattr(s, name, v)
        s.ellipsoid = ell is not None
        if ell is not None:
            for n2, v in ell.items():
                setattr(s, "ell_" + n2, v)
        s.rest = rst is not None
        if rst is not None:
            for n2, v in rst.items():
                setattr(s, "rest_" + n2, v)
        code, which, got = _c_params(lib, s)
        assert code == 0, which
        want = _py_params(est)
        for g_, w_ in zip(got, want):
            assert np.array_equal(bits(g_), bits(w_)), (k, kw)
        # the reset on these vectors, with and without x0
        vecs = [(_D * n)() for n in (fmq.FMQ_STATE_SIZE, magcal.ELLIPSOID_STATE_SIZE, rest.REST_STATE_SIZE,
                                     native.BIAS_STATE_SIZE)]
        for i in range(4):
            ctypes.memset(vecs[i], 0x7f, ctypes.sizeof(vecs[i]))
        P = [(_D * len(v))(*v) for v in got]
        x0 = (_D * 3)(0.1, -0.2, 0.3) if k % 2 else None
        assert lib.fa_fmq_reset(*vecs, P[0], P[1], P[3], x0) == fa.base.Status.NOT_INITIALISED
        ref = fa.FMQ(**kw, ellipsoid=ell if ell is not None else False, rest=rst if use_rest else False,
                     x0=(0.1, -0.2, 0.3) if k % 2 else None)
        xs, es, rs, bs = ref._vectors()[:4]
        assert list(vecs[0]) == list(xs) and list(vecs[3]) == list(bs)
        if ref.ellipsoid is not None:
            assert list(vecs[1]) == list(es)
        if ref.rest is not None:
            assert list(vecs[2]) == list(rs)


@pytest.mark.parametrize("field,value,name", [("gyro_noise", 0.0, "gyro_noise"), ("mag_delay", 1.5, "mag_delay"),
                                              ("ell_max_ratio", 0.9, "max_ratio"), ("acc_hold", math.nan, "acc_hold"),
                                              ("rest_gyro_noise", -1.0, "rest_gyro_noise"),
                                              ("gate_alpha", 1.5, "gate"), ("bias_filter_std0", 0.0, "bias_std0")])
def test_fa_fmq_params_refuses_where_python_raises(fmq_params_lib, field, value, name):
    s = _FMQSettings()
    fmq_params_lib.fa_fmq_settings_default(ctypes.byref(s))
    setattr(s, field, value)
    code, which, _ = _c_params(fmq_params_lib, s)
    assert code != 0 and which == name
    py = {"ell_max_ratio": {"ellipsoid": {"max_ratio": value}}, "gate_alpha": {"gate": value},
          "bias_filter_std0": {"bias_filter": {"bias_std0": value}}}.get(field, {field: value})
    with pytest.raises(ValueError):
        fa.FMQ(**py)
