"""The compiled kernels (numba) and the interpreted functions are one source and give the same
numbers, bit for bit."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import fm, jit, magbias
from fieldahrs.jit import borrowed
from fieldahrs.synthetic import from_rates

SCRIPT = r"""
import json, sys
import numpy as np
import fieldahrs as fa
from fieldahrs import jit
from fieldahrs.synthetic import from_rates
d = np.load(sys.argv[1])
out = {"enabled": jit.ENABLED}
for name, kw in json.loads(sys.argv[2]).items():
    r = fa.run(fa.FM(**kw), d["g"], d["a"], d["m"], d["dt"])
    out[name] = [r.euler.tolist(), r.status.tolist(), r.mag_bias.tolist(), r.std.tolist()]
print(json.dumps(out))
"""

CONFIGS = {"FM": {}, "FM+bias": {"bias_compensation": True},
           "FM+horizontal+bias": {"bias_compensation": True, "horizontal_mag": True},
           "ranges": {"bias_compensation": True, "gyro_range": 1.0, "acc_range": 15.0, "mag_range": 200.0}}


def _inputs(tmp_path):
    rng = np.random.default_rng(7)
    n = 3000
    t = np.arange(n) * 0.01
    w = np.column_stack([0.4 * np.sin(0.5 * t), 0.3 * np.cos(0.3 * t), 0.25 + 0.2 * np.sin(0.1 * t)])
    m = from_rates(w, 0.01, x0=(0.1, -0.1, 0.5), mag_bias=(5.0, -3.0, 8.0))
    g = m.gyro + rng.normal(scale=0.003, size=m.gyro.shape)
    a = m.acc + rng.normal(scale=0.03, size=m.acc.shape)
    mg = m.mag + rng.normal(scale=0.3, size=m.mag.shape)
    g[500:520, 1] = np.nan
    a[700:710] = 0.0
    mg[900:950, 2] = np.inf
    a[300:310, 2] = -40.0
    mg[1200:1203] = 0.0
    dt = np.full(n, 0.01)
    dt[[1500, 1600, 1700, 1800]] = (0.0, -1.0, np.nan, 2.0)
    path = tmp_path / "in.npz"
    np.savez(path, g=g, a=a, m=mg, dt=dt)
    return path


def _run(path, jit_env):
    env = dict(os.environ, FIELDAHRS_JIT=jit_env)
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(path), json.dumps(CONFIGS)], capture_output=True,
                         text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.mark.skipif(not jit.ENABLED, reason=f"numba not available: {jit.REASON}")
def test_compiled_and_interpreted_runs_are_bit_identical(tmp_path):
    path = _inputs(tmp_path)
    interpreted = _run(path, "0")
    compiled = _run(path, "1")
    assert interpreted.pop("enabled") is False and compiled.pop("enabled") is True
    for name in CONFIGS:
        for a, b in zip(interpreted[name], compiled[name]):
            assert a == b, name          # floats compared exactly (JSON keeps all 17 digits)


def test_kernels_are_compiled_from_the_one_source():
    twin = jit.compiled(fm.fm_step)
    if not jit.ENABLED:
        assert twin is fm.fm_step
        return
    assert twin.py_func.__code__ is fm.fm_step.__code__
    front = twin.py_func.__globals__["sample"]                    # the front-end fm_step runs on
    assert front.py_func.__globals__["bias_step"].py_func.__code__ is magbias.bias_step.__code__
    assert jit.compiled(fm.fm_step) is twin                       # one twin per function


def test_state_vectors_of_the_wrong_size_are_refused():
    est = fa.FM(bias_compensation=True)
    st = est.get_state()
    st["core"]["xs"] = st["core"]["xs"][:-1]
    with pytest.raises(ValueError, match="FM state"):
        est.set_state(st)
    fa.run(est, np.zeros((5, 3)), np.tile([0, 0, -9.8], (5, 1)), np.tile(fa.MAG_REF_EXP1, (5, 1)), 0.01)
    before = est.get_state()
    st = est.get_state()
    st["core"]["xs"] = [9.0] * len(st["core"]["xs"])
    st["bias"]["a"] = [0.0] * 5
    with pytest.raises(ValueError, match="bias filter state"):
        est.set_state(st)
    assert est.get_state() == before            # nothing half-applied


def _write_rows(A, v):
    A = borrowed(A)
    for j in range(A.shape[0]):
        row = A[j]
        row[1] = v * j + row[0]
    return A.shape[0] * 10 + A.shape[1]


def test_borrowed_arrays_are_the_same_memory():
    # the compiled borrowed() drops only the reference-count handle: same data, shape and
    # strides, writes land in the caller's array (also through row views of a strided array)
    f = jit.compiled(_write_rows)
    base = np.arange(24.0).reshape(4, 6)
    A = base[:, ::2]                        # non-contiguous rows
    expect = A.copy()
    expect[:, 1] = 0.5 * np.arange(4) + expect[:, 0]
    assert f(A, 0.5) == 43
    assert np.array_equal(A, expect)
    assert np.array_equal(base[:, 1::2], np.arange(24.0).reshape(4, 6)[:, 1::2])   # untouched


STALE = r"""
import sys
sys.path.insert(0, sys.argv[1])
import fieldahrs
from fieldahrs import jit, rotation
assert fieldahrs.__file__.startswith(sys.argv[1]), fieldahrs.__file__
k = jit.compiled(rotation.rotvec_exp_scalar)          # inlines trig.sincos from another file
print(repr(k(0.3, 0.2, 0.1)[1]), jit.CACHE, sum(k.stats.cache_hits.values()))
"""


@pytest.mark.skipif(not jit.ENABLED, reason=jit.REASON or "numba not available")
def test_cached_kernels_follow_every_source_file(tmp_path):
    """A kernel cached on disk is recompiled when a file it only inlines from changes (numba alone
    would check the kernel's own file and load the stale code)."""
    import shutil
    pkg = tmp_path / "src" / "fieldahrs"
    shutil.copytree(os.path.dirname(fa.__file__), pkg, ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))

    def value():
        out = subprocess.run([sys.executable, "-c", STALE, str(tmp_path / "src")], env=env, check=True,
                             capture_output=True, text=True).stdout.split()
        assert out[1] == "True"                        # cached on disk
        return float(out[0]), int(out[2])

    first, hits = value()
    assert hits == 0
    assert value() == (first, 1)                       # loaded from the cache
    trig = pkg / "trig.py"
    src = trig.read_text()
    assert "_S1, _S2, _S3 = -1.66666666666666324348e-01" in src
    trig.write_text(src.replace("_S1, _S2, _S3 = -1.66666666666666324348e-01", "_S1, _S2, _S3 = -1.5e-01"))
    assert value()[0] != first                         # recompiled, not the stale code
