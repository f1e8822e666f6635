"""The interpreted fallback (no C kernel: ``FIELDAHRS_NATIVE=0``, as after an install without a
compiler), run for real in a fresh process: it says so once, and its key paths give the C
kernel's numbers bit for bit (``fieldahrs.run`` on FM, ``FM.step`` and ``FM.step_outputs``,
``BatchFM``, ``MagBiasKF``)."""
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import native
from fieldahrs.batch import BatchFM
from test_native import CONFIGS, faulty

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=native.REASON or "C kernel not built")

SRC = str(pathlib.Path(fa.__file__).resolve().parents[1])

# run in the child (FIELDAHRS_NATIVE=0) and in this process (C): every output as float64 bits
PATHS = r'''
import sys, warnings
import numpy as np
import fieldahrs as fa
from fieldahrs import fm, native
from fieldahrs.batch import BatchFM
from fieldahrs.magbias import MagBiasKF


def compute(d, configs):
    g, a, m, dts = d["g"], d["a"], d["m"], d["dts"]
    out = {}
    for name, kw in configs.items():
        r = fa.run(fa.FM(**kw), g, a, m, dts)
        out[name + ":run"] = np.hstack([r.euler, r.quat, r.mag_bias, r.std, r.status[:, None]])
        e = fa.FM(**kw)
        steps = [e.step(g[k], a[k], m[k], dts[k]) + (e.status,) for k in range(600)]
        out[name + ":step"] = np.array(steps, dtype=float)
        e, o, rows = fa.FM(**kw), np.zeros(13), []
        for k in range(600):
            u = np.concatenate([g[k], a[k], m[k]])
            st = e.step_outputs(u, float(dts[k]), o)
            rows.append(np.append(o, st))
        out[name + ":step_outputs"] = np.array(rows)
        out[name + ":P"] = np.asarray(e.P)
    G, A, M = d["G"], d["A"], d["M"]
    b = BatchFM(G.shape[1], bias_compensation=True)
    out["batch"] = np.array([np.hstack([b.step(G[k], A[k], M[k], 0.01).ravel(), b.status]) for k in range(len(G))])
    kf, bb = MagBiasKF(), []
    for k in range(5, 450):      # clean samples: MagBiasKF alone does not check its inputs
        kf.step(g[k], m[k], float(dts[k]))
        bb.append(np.concatenate([kf.bias, kf.field]))
    out["magbias"] = np.array(bb)
    return {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in out.items()}
'''


def inputs():
    g, a, m, dts = faulty(n=3000, seed=11)
    rng = np.random.default_rng(5)
    G = g[:150, None, :] + rng.normal(scale=0.003, size=(150, 5, 3))
    A = a[:150, None, :] + rng.normal(scale=0.03, size=(150, 5, 3))
    M = m[:150, None, :] + rng.normal(scale=0.3, size=(150, 5, 3))
    G[60:65, 2] = np.nan
    return dict(g=g, a=a, m=m, dts=dts, G=G, A=A, M=M)


def child(tmp_path, code, env=None):
    env = {**os.environ, "PYTHONPATH": SRC, "FIELDAHRS_NATIVE": "0", **(env or {})}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=env,
                          cwd=tmp_path)


def test_interpreted_paths_equal_c_bit_for_bit(tmp_path):
    d = inputs()
    np.savez(tmp_path / "in.npz", **d)
    code = (PATHS + "\nassert not native.AVAILABLE and fm._c_fm_run is fm.fm_run\n"
            f"d = dict(np.load('in.npz'))\nnp.savez('out.npz', **compute(d, {CONFIGS!r}))\n")
    r = child(tmp_path, code)
    assert r.returncode == 0, r.stderr
    ref = dict(np.load(tmp_path / "out.npz"))
    ns = {}
    exec(compile(PATHS, "paths", "exec"), ns)
    ours = ns["compute"](d, CONFIGS)
    assert ref.keys() == ours.keys()
    for k in ours:
        assert ref[k].shape == ours[k].shape, k
        same = ref[k].view(np.int64) == ours[k].view(np.int64)
        assert same.all(), f"{k}: first difference at {np.argwhere(~same)[0]}"


def test_interpreted_mode_says_so_once(tmp_path):
    code = ("import warnings\nwarnings.simplefilter('always')\n"
            "import fieldahrs as fa\nfrom fieldahrs import native, fm, batch, magbias\nfrom fieldahrs.studies import bench\n"
            "e = fa.FM(bias_compensation=True); e.step((0, 0, 0.1), (0, 0, -9.81), (20, 0, 40), 0.01)\n"
            "import importlib\n"
            "print(native.AVAILABLE, repr(native.REASON))\n")
    r = child(tmp_path, code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[0] == "False" and "FIELDAHRS_NATIVE=0" in r.stdout
    assert r.stderr.count("InterpretedWarning") == 1 and "runs interpreted" in r.stderr, r.stderr
    # with the kernel: silent
    r = child(tmp_path, code, env={"FIELDAHRS_NATIVE": "1"})
    assert r.returncode == 0 and "InterpretedWarning" not in r.stderr, r.stderr
    assert r.stdout.split()[0] == "True"


def test_batch_interpreted_fallback_in_process():
    """BatchFM's interpreted step (what runs without the kernel) equals separate FM runs too."""
    d = inputs()
    G, A, M = d["G"][:80], d["A"][:80], d["M"][:80]
    b = BatchFM(5, bias_compensation=True)
    out = []
    for k in range(len(G)):
        prm, bprm = b._prm()
        b._step_interpreted(prm.tolist(), bprm.tolist(), [G[k], A[k], M[k]], 0.01)
        out.append(b.x)
    out = np.array(out)
    for j in range(5):
        r = fa.run(fa.FM(bias_compensation=True), G[:, j], A[:, j], M[:, j], 0.01)
        np.testing.assert_array_equal(out[:, j], r.euler)
