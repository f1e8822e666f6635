"""The native estimator FMUs (FMI 2.0 and 3.0) loaded by a C host (no Python in the host, no
LD_PRELOAD, no Python environment), as the README says: every method's outputs equal the
interpreted library's bit for bit; the FMI 2.0 host under valgrind, after a refused parameter too."""
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from fieldahrs import registry

HERE = os.path.dirname(__file__)
CC = shutil.which("cc") or shutil.which("gcc")


# ------------------------------------------------------------------ the native FMUs
NAMES = [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"] + ["roll", "pitch", "yaw", "status"]
N = 600
REFERENCE = r"""
import sys
import numpy as np
import fieldahrs as fa
import fieldahrs.fm
from fieldahrs.sim.synthetic import tumbling
assert fieldahrs.fm._c_fm_run is fieldahrs.fm.fm_run, "the reference must be the interpreted Python"
m = tumbling(duration=%r, mag_bias=(6.0, -4.0, 9.0))
rng = np.random.default_rng(1)
u = np.hstack([m.gyro + rng.normal(scale=0.003, size=m.gyro.shape), m.acc + rng.normal(scale=0.03, size=m.acc.shape),
               m.mag + rng.normal(scale=0.3, size=m.mag.shape)])[:%d]
u[100, 0] += 20.0           # a gyro glitch and a disturbed magnetometer: the gates fire
u[320:370, 6:] *= 10.0
u = np.ascontiguousarray(u)
u.tofile(sys.argv[1] + "/inputs.bin")
for method, cls in fa.METHODS.items():
    for name, bias in (("bias", True), ("nobias", False)):
        r = fa.run(cls(bias_compensation=bias), u[:, :3], u[:, 3:6], u[:, 6:], 0.01)
        np.save(sys.argv[1] + "/%%d_%%s.npy" %% (method, name), np.hstack([r.euler, r.status[:, None]]))
""" % (N * 0.01 + 1.0, N)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """inputs.bin and the interpreted library's roll, pitch, yaw, status (fresh process, no C kernel)."""
    d = tmp_path_factory.mktemp("chost_ref")
    env = dict(os.environ, FIELDAHRS_NATIVE="0")
    out = subprocess.run([sys.executable, "-c", REFERENCE, str(d)], capture_output=True, text=True, env=env,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    return d, {(m, k): np.load(d / f"{m}_{k}.npy") for m in registry.METHODS for k in ("bias", "nobias")}


def _native(fmus, fmi):
    key = "AttitudeEstimator" if fmi == 2 else "AttitudeEstimator_fmi3"
    if fmus.get(key) is None:
        pytest.skip("the native FMUs were not built (no C compiler)")
    return fmus[key]


def _host(fmi, tmp_path):
    exe = tmp_path / f"fmi{fmi}_host"
    if fmi == 2:
        cmd = [CC, "-O1", "-g", "-Wall", "-Werror", "-o", str(exe), os.path.join(HERE, "chost", "fmi_host.c"), "-ldl"]
    else:
        from fieldahrs.fmu.native_fmu import _fmi_headers
        cmd = [CC, "-O1", "-g", "-Wall", "-Werror", "-I", str(_fmi_headers()), "-o", str(exe),
               os.path.join(HERE, "chost", "fmi3_host.c"), "-ldl"]
    subprocess.run(cmd, check=True)
    return exe


def _args(fmu, fmi, tmp_path):
    from fmpy import read_model_description
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzip)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    so = unzip / "binaries" / ("linux64" if fmi == 2 else "x86_64-linux") / "AttitudeEstimator.so"
    token = md.guid if fmi == 2 else md.instantiationToken
    return [str(so), str(unzip), token], vr


def _clean_env():
    """No Python for the host: no LD_PRELOAD, no PYTHON*, no venv on PATH."""
    return {"PATH": "/usr/bin:/bin", "LANG": "C"}


def _parse(stdout):
    rows = [line.split() for line in stdout.splitlines()]
    return np.array([[float.fromhex(a), float.fromhex(b), float.fromhex(c), float(int(s))] for a, b, c, s in rows])


@pytest.mark.skipif(CC is None, reason="no C compiler on this machine")
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("bias", [True, False], ids=["bias", "nobias"])
@pytest.mark.parametrize("method", sorted(registry.METHODS), ids=[m.name for _, m in sorted(registry.METHODS.items())])
def test_c_host_runs_the_native_fmu_bit_for_bit(fmus, reference, fmi, method, bias, tmp_path):
    """Every method, bias compensation on and off, FMI 2.0 and 3.0: the host's roll, pitch, yaw and
    status (all 600 steps, every bit) are the interpreted library class's."""
    d, ref = reference
    exe = _host(fmi, tmp_path)
    head, vr = _args(_native(fmus, fmi), fmi, tmp_path)
    opts = ["--inputs", str(d / "inputs.bin"), "--integer", str(vr["method"]), str(method)]
    if not bias:
        opts += ["--boolean", str(vr["bias_compensation"]), "0"]
    out = subprocess.run([str(exe), *head, str(N), *[str(vr[n]) for n in NAMES], *opts],
                         capture_output=True, text=True, env=_clean_env(), cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    got = _parse(out.stdout)
    exp = ref[method, "bias" if bias else "nobias"]
    assert got.shape == exp.shape
    assert got.tobytes() == exp.tobytes()
    if method in (1, 6) or bias:             # gates (FM, FMQ; the bias filter's) fired: the comparison covers them
        assert (exp[:, 3] != 0).any()
    others = [ref[m, "bias" if bias else "nobias"] for m in registry.METHODS if m != method]
    assert all(o.tobytes() != exp.tobytes() for o in others)     # the method parameter reached the FMU


@pytest.mark.skipif(CC is None, reason="no C compiler on this machine")
@pytest.mark.parametrize("fmi", [2, 3])
def test_c_host_sees_a_refused_parameter_as_an_error(fmus, fmi, tmp_path):
    exe = _host(fmi, tmp_path)
    head, vr = _args(_native(fmus, fmi), fmi, tmp_path)
    out = subprocess.run([str(exe), *head, "10", *[str(vr[n]) for n in NAMES], "--real", str(vr["r_acc"]), "-1",
                          "--expect-refused"], capture_output=True, text=True, env=_clean_env(), timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "refused"
    assert "r_acc" in out.stderr            # the log message names the parameter


@pytest.mark.skipif(CC is None, reason="no C compiler on this machine")
@pytest.mark.parametrize("case", ["run", "refused"])
def test_native_fmu_in_the_c_host_under_valgrind(fmus, reference, case, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed: the C host's memory check did not run")
    d, ref = reference
    exe = _host(2, tmp_path)
    head, vr = _args(_native(fmus, 2), 2, tmp_path)
    opts = (["--inputs", str(d / "inputs.bin"), "--clean-exit"] if case == "run"
            else ["--real", str(vr["r_acc"]), "-1", "--expect-refused"])
    steps = "200" if case == "run" else "10"
    out = subprocess.run(["valgrind", "--error-exitcode=9", "--leak-check=full", "--show-leak-kinds=all",
                          "--errors-for-leak-kinds=all", str(exe), *head, steps, *[str(vr[n]) for n in NAMES], *opts],
                         capture_output=True, text=True, env=_clean_env(), timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in out.stderr
    assert "All heap blocks were freed -- no leaks are possible" in out.stderr, out.stderr[-3000:]
    if case == "run":
        assert _parse(out.stdout).tobytes() == ref[1, "bias"][:200].tobytes()
    else:
        assert out.stdout.strip() == "refused" and "r_acc" in out.stderr
