"""First use in a fresh process: ``import fieldahrs`` and an estimator's first steps load
no numpy (nor enum, dataclasses, typing, ctypes), with the C kernel and without it, and give the
floats of a process where numpy is loaded, bit for bit; the kernel's state vectors
(``fieldahrs.native.vector``: ``_kernel.Vector``) behave as the numpy arrays they replace where the
library uses them, and the kernel's entries still refuse a wrong vector with a clear error.  (The
time itself is the benchmark's: ``fieldahrs bench``, "first use, fresh process".)"""
import ast
import copy
import os
import pathlib
import pickle
import subprocess
import sys

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import native

SRC = str(pathlib.Path(fa.__file__).resolve().parents[1])

#: the estimators whose construction and step load no numpy, as the benchmark's rows build them
NUMPY_FREE = {
    "FM": ("FM", {}), "FM + bias": ("FM", {"bias_compensation": True}),
    "FM horizontal + bias": ("FM", {"bias_compensation": True, "horizontal_mag": True}),
    "EKF + bias": ("EKF", {"bias_compensation": True}), "SR + bias": ("SR", {"bias_compensation": True}),
    "CF + bias": ("CF", {"bias_compensation": True}), "NECF + bias": ("NECF", {"bias_compensation": True}),
    "FMQ": ("FMQ", {}), "FMQ, no mag. bias": ("FMQ", {"bias_compensation": False}),
}
#: modules the first use must not load (numpy, and what costs more to import than FM's first step)
HEAVY = ("numpy", "enum", "dataclasses", "typing", "ctypes", "inspect", "importlib")

# a short tumble with a hard iron and a NaN gyro sample: initialisation, prediction, correction
CHILD = r'''
import math, sys
preloaded = set(sys.modules)      # what the interpreter's own start-up (site, .pth files) loaded
import fieldahrs
samples = []
for k in range(200):
    t = 0.01 * k
    g = (0.3 * math.sin(t), 0.2 * math.cos(1.3 * t), 0.1) if k != 50 else (float("nan"), 0.0, 0.0)
    a = (0.5 * math.sin(t), -0.4 * math.cos(t), -9.7)
    m = (30.0 + 8.0 * math.cos(t), -4.0 + 5.0 * math.sin(t), 39.0 - 2.0 * math.sin(2 * t))
    samples.append((g, a, m))
out = {}
for name, (cls, kw) in eval(sys.argv[1]).items():       # a repr of the test's dict (no json: it imports re, enum)
    e = getattr(fieldahrs, cls)(**kw)
    out[name] = [[float(v).hex() for v in e.step(g, a, m, 0.01)] + [e.status] for g, a, m in samples]
print(repr({"out": out, "loaded": [k for k in %r if k in sys.modules and k not in preloaded]}))
''' % (HEAVY,)


def _child(native_flag, methods):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC] + [p for p in [os.environ.get("PYTHONPATH")] if p]),
           "FIELDAHRS_NATIVE": native_flag}
    r = subprocess.run([sys.executable, "-W", "ignore", "-c", CHILD, repr(methods)], capture_output=True,
                       text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    return ast.literal_eval(r.stdout)


def _here(methods):
    """The child's computation in this process, where numpy is loaded."""
    ns = {"__name__": "first_use_child"}
    argv, sys.argv = sys.argv, ["-c", repr(methods)]
    try:
        import contextlib
        import io
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(CHILD, ns)
    finally:
        sys.argv = argv
    return ast.literal_eval(buf.getvalue())["out"]


@pytest.mark.skipif(not native.AVAILABLE, reason=native.REASON or "C kernel not built")
def test_first_use_with_the_kernel_loads_no_numpy_and_gives_the_same_floats():
    d = _child("1", NUMPY_FREE)
    assert d["loaded"] == [], f"the first use loaded {d['loaded']}"
    assert "numpy" in sys.modules
    assert d["out"] == _here(NUMPY_FREE)


def test_first_use_interpreted_loads_no_numpy_and_gives_the_same_floats():
    methods = {k: NUMPY_FREE[k] for k in ("FM", "FM + bias", "EKF + bias", "NECF + bias")}
    d = _child("0", methods)
    assert d["loaded"] == [], f"the interpreted first use loaded {d['loaded']}"
    assert d["out"] == _here(methods)      # this process: the C kernel where it is built


def test_numpy_comes_with_the_first_array():
    code = ("import sys, fieldahrs as fa\ne = fa.FM(bias_compensation=True)\n"
            "e.step((0, 0, 0), (0, 0, -9.81), (20, 0, 40), 0.01)\nassert 'numpy' not in sys.modules\n"
            "import numpy as np\nassert type(e.euler) is np.ndarray and type(e.mag_ref) is np.ndarray\n"
            "assert type(e.P) is np.ndarray and e.bias_filter.P is not None\n"
            "r = fa.run(fa.FM(), [[0.0, 0.0, 0.0]] * 3, [[0.0, 0.0, -9.81]] * 3, [[20.0, 0.0, 40.0]] * 3, 0.01)\n"
            "assert type(r).__name__ == 'BatchResult' and r.euler.shape == (3, 3)\n"
            "assert repr(fa.Status(12)) == '<Status.ACC_NORM|MAG_INVALID: 12>'\n")
    env = {**os.environ, "PYTHONPATH": SRC}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr


def test_mag_ref_is_an_array_and_setting_it_sets_the_reference():
    e = fa.FM(mag_ref=(30.0, 0.0, 40.0))
    assert type(e.mag_ref) is np.ndarray and e.mag_ref.tolist() == [30.0, 0.0, 40.0]
    e.mag_ref = (0.0, 30.0, 40.0)
    assert e._mgu == (0.0, 0.6, 0.8) and e.declination == np.arctan2(30.0, 0.0)
    with pytest.raises(ValueError, match="mag_ref"):
        e.mag_ref = (0.0, 0.0, 0.0)


def _as_written(*v):
    """The oracle of linalg.norm2/norm3: every product and every partial sum rounded once to the
    nearest double (exact rationals, then float(), which rounds correctly), summed left to right,
    then the correctly rounded square root (decimal at 60 digits, rounded to the nearest double)."""
    import decimal
    from fractions import Fraction as F
    s = None
    for c in v:
        sq = float(F(c) * F(c))
        s = sq if s is None else float(F(s) + F(sq))
    with decimal.localcontext() as ctx:
        ctx.prec = 60
        return float(decimal.Decimal(s).sqrt())


def test_norms_are_the_sums_of_squares_as_written_whatever_numpy_does():
    from fieldahrs.linalg import norm2, norm3
    rng = np.random.default_rng(3)
    v = rng.normal(size=(5000, 3)) * rng.choice([1e-150, 1e-3, 1.0, 40.0, 1e6, 1e150], size=(5000, 1))
    for x, y, z in v.tolist():
        assert norm3(x, y, z) == _as_written(x, y, z)
        assert norm2(x, y) == _as_written(x, y)


@pytest.mark.skipif(not native.AVAILABLE, reason=native.REASON or "C kernel not built")
class TestVector:
    def test_indexing_and_assignment_as_a_numpy_array(self):
        v = native.vector(range(6))
        assert type(v) is native.Vector and len(v) == 6 and v[2] == 2.0 and type(v[2]) is float and v[-1] == 5.0
        assert type(v[1:4]) is native.Vector and v[1:4].tolist() == [1.0, 2.0, 3.0] and list(v) == v.tolist()
        assert v[::2].tolist() == [0.0, 2.0, 4.0] and v[4:2].tolist() == [] and v[-2:].tolist() == [4.0, 5.0]
        v[1:4] = (7, np.float64(8.5), 9.0)
        v[0] = np.float64(-1.0)
        assert v.tolist() == [-1.0, 7.0, 8.5, 9.0, 4.0, 5.0]
        v[:] = np.arange(6.0)
        assert v.tobytes() == np.arange(6.0).tobytes()
        a = np.asarray(v)                      # the buffer: a view
        a[5] = 42.0
        assert v[5] == 42.0 and a.dtype == np.float64 and memoryview(v).format == "d"

    def test_refuses_what_a_numpy_array_refuses_and_stays_unchanged(self):
        v = native.vector([1.0, 2.0, 3.0])
        with pytest.raises(ValueError, match="fixed"):
            v[0:2] = (1.0,)
        with pytest.raises(TypeError):
            v[0:2] = (1.0, "x")
        with pytest.raises(TypeError):
            v[0] = "x"
        with pytest.raises(IndexError):
            v[3]
        with pytest.raises(IndexError):
            v[-4] = 0.0
        with pytest.raises(TypeError):
            del v[0]
        with pytest.raises(TypeError):
            native.vector([[1.0, 2.0]])
        assert v.tolist() == [1.0, 2.0, 3.0]

    def test_equality_copy_and_pickle(self):
        v = native.vector([1.0, 2.0, 3.0])
        for w in (copy.copy(v), copy.deepcopy(v), pickle.loads(pickle.dumps(v))):
            assert type(w) is native.Vector and w == v and w is not v
            w[0] = 5.0
            assert w != v and v[0] == 1.0
        assert repr(v) == "Vector([1.0, 2.0, 3.0])"

    def test_the_kernel_entries_refuse_wrong_vectors_clearly(self):
        e = fa.FM(bias_compensation=True)
        xs, bs, prm, bprm = e._xs, e.bias_filter._a, e._params(), e.bias_filter._p
        u = (0.0, 0.0, 0.0, 0.0, 0.0, -9.81, 20.0, 0.0, 40.0, 0.01)
        for bad, exc, what in ((native.vector([0.0] * 56), ValueError, "xs"), ([0.0] * 57, TypeError, "xs"),
                               (np.zeros(57, dtype=np.float32), TypeError, "xs")):
            for f in (native.fm_step, native.fm_step_fast):
                with pytest.raises(exc, match=what):
                    f(bad, bs, prm, bprm, *u)
            with pytest.raises(exc, match=what):
                native.bind(bad, bs, prm, bprm)
            with pytest.raises(exc, match=what):
                native.Stepper(bad, bs, prm, bprm)
        with pytest.raises(ValueError, match="xs"):
            native.fm_outputs(native.vector([0.0] * 10), bs, prm, np.zeros(13))
        with pytest.raises(TypeError, match="out"):
            native.fm_outputs(xs, bs, prm, [0.0] * 13)

    def test_checked_and_bound_entries_agree_on_vectors(self):
        e1, e2 = fa.FM(bias_compensation=True), fa.FM(bias_compensation=True)
        u = [(0.01 * k, -0.02, 0.03, 0.1, -0.2, -9.8, 30.0 + k * 0.1, -4.0, 39.0, 0.01) for k in range(50)]
        step = native.bind(e2._xs, e2.bias_filter._a, e2._params(), e2.bias_filter._p).step
        for s in u:
            a = native.fm_step(e1._xs, e1.bias_filter._a, e1._params(), e1.bias_filter._p, *s)
            assert a == step(*s)
        assert e1._xs.tobytes() == e2._xs.tobytes() and e1.bias_filter._a.tobytes() == e2.bias_filter._a.tobytes()


def test_the_benchmark_reports_first_use():
    from fieldahrs.studies import bench
    res = bench.bench_first_use(1)
    assert set(res) == {"python -c pass (interpreter start, from outside)"} | {r[0] for r in bench.FIRST_USE}
    for label, r in res.items():
        assert r["runs"] == 1 and 0 < r["min_ms"] <= r["median_ms"] <= r["max_ms"], label
    assert not res["FM + bias"]["numpy_loaded"] and not res["FM"]["numpy_loaded"]
    assert "first use, fresh process" in bench.format_first_use(res)


# every family of the kernel's entries, in a process where ctypes cannot be imported at all
NO_CTYPES = r'''
import sys
sys.modules["ctypes"] = None          # from here "import ctypes" raises ImportError
import numpy as np
import fieldahrs as fa
from fieldahrs import native
from fieldahrs.batch import BatchFM
from fieldahrs.magcal import EllipsoidFit
from fieldahrs.rest import RestDetector
assert native.AVAILABLE, native.REASON
n = 60
t = 0.01 * np.arange(n)[:, None]
g = np.hstack([0.3 * np.sin(t), 0.2 * np.cos(t), 0.1 + 0 * t])
a = np.hstack([0.5 * np.sin(t), -0.4 * np.cos(t), -9.7 + 0 * t])
m = np.hstack([30.0 + 8.0 * np.cos(t), -4.0 + 5.0 * np.sin(t), 39.0 + 0 * t])
for cls, kw in ((fa.FM, {"bias_compensation": True}), (fa.EKF, {"bias_compensation": True}),
                (fa.SR, {"bias_compensation": True}), (fa.CF, {"bias_compensation": True}),
                (fa.NECF, {"bias_compensation": True}), (fa.FMQ, {"rest": True})):
    e = cls(**kw)
    r = fa.run(e, g, a, m, 0.01)                          # <m>_run
    e.step(g[0], a[0], m[0], 0.01)                        # the Stepper or <m>_step
    out = np.zeros(13)
    e.step_outputs(np.concatenate([g[1], a[1], m[1]]), 0.01, out)     # <m>_step_out
    cls(**kw).set_image(e.get_image())                    # image_pack, image_unpack
    assert np.isfinite(r.euler).all() and np.isfinite(out).all()
b = BatchFM(3, bias_compensation=True)
b.step(g[:3], a[:3], m[:3], 0.01)                         # fm_lanes
assert EllipsoidFit().update(g[0], m[0], 0.01) is None    # ellipsoid_update
RestDetector().update(g[0], a[0], 0.01)                   # rest_update
e = fa.FM(bias_compensation=True)
bound = native.bind(e._xs, e.bias_filter._a, e._params(), e.bias_filter._p)
bound.step(*g[0], *a[0], *m[0], 0.01)                     # _fm_bind, _fm_step_at
native.fm_outputs(e._xs, e.bias_filter._a, e._params(), out)
native.sym3_eigh(2.0, 0.1, 0.3, 1.5, -0.2, 0.7)
assert native.ldlt_solve(np.eye(3), 3, [1.0, 2.0, 3.0]) == [1.0, 2.0, 3.0] and native.ldlt_pd(np.eye(3), 3)
print("ok")
'''


@pytest.mark.skipif(not native.AVAILABLE, reason=native.REASON or "C kernel not built")
def test_the_kernel_needs_no_ctypes():
    """The one binding is the extension module: every family of the kernel's entries (each
    method's run, step, step_out, outputs; the images, BatchFM's lanes, the ellipsoid fit, the rest
    detector, bind, the linear algebra) runs in a process where ``import ctypes`` fails (numpy
    itself imports ctypes where it can, so its absence from sys.modules proves nothing there); and
    no core module imports ctypes, not even inside a function."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC] + [p for p in [os.environ.get("PYTHONPATH")] if p])}
    r = subprocess.run([sys.executable, "-W", "ignore", "-c", NO_CTYPES], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
    pkg = pathlib.Path(SRC) / "fieldahrs"
    bad = []
    for path in sorted(pkg.glob("*.py")):        # the core: the flat modules (not sim/, fmu/, studies/)
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            bad += [f"{path.name}:{node.lineno} imports {n}" for n in names if n.split(".")[0] == "ctypes"]
    assert not bad, bad


def test_the_import_loads_no_ctypes():
    """``import fieldahrs, fieldahrs.native`` (numpy not loaded) loads no ctypes, with the kernel and without."""
    code = ("import sys, fieldahrs, fieldahrs.native\n"
            "assert 'ctypes' not in sys.modules and 'numpy' not in sys.modules\n")
    for flag in ("1", "0"):
        env = {**os.environ, "PYTHONPATH": SRC, "FIELDAHRS_NATIVE": flag}
        r = subprocess.run([sys.executable, "-W", "ignore", "-c", code], capture_output=True, text=True, env=env,
                           timeout=300)
        assert r.returncode == 0, r.stderr
