"""The native (C) AttitudeEstimator FMUs, FMI 2.0 and 3.0 (fieldahrs.native_fmu): valid, equal to
the interpreted Python library bit for bit, refusing bad parameters and corrupted states with an
error, bit-exact state, independent instances, no Python, rebuildable from their sources/."""
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from fieldahrs import native_fmu

H = 0.01
N = 400
INPUTS = [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"]
OUTPUTS = ["roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y", "mag_bias_z",
           "roll_std", "pitch_std", "yaw_std"]
CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler: the native FMU cannot be built")

#: the library runs of the equality test: FMU parameters -> FM(...) keywords
CASES = {
    "bias": ({}, {"bias_compensation": True}),
    "plain": ({"bias_compensation": False}, {"bias_compensation": False}),
    "horizontal": ({"horizontal_mag": True}, {"bias_compensation": True, "horizontal_mag": True}),
    "tuned": ({"q_yaw": 3e-5, "r_mag": 1e-3, "bias_std0": 20.0, "dt_max": 0.5, "gyro_range": 4.0},
              {"bias_compensation": True, "Q": (1e-6, 1e-6, 3e-5), "r_mag": 1e-3, "dt_max": 0.5,
               "gyro_range": 4.0, "bias_filter": {"bias_std0": 20.0}}),
}

REFERENCE = r"""
import json, sys
import numpy as np
import fieldahrs as fa
import fieldahrs.fm
from fieldahrs.jit import ENABLED
assert not ENABLED and fieldahrs.fm._c_fm_run is fieldahrs.fm.fm_run, "the reference must be the interpreted Python"
from fieldahrs.synthetic import tumbling
m = tumbling(duration=8.0, mag_bias=(6.0, -4.0, 9.0))
rng = np.random.default_rng(0)
u = np.hstack([m.gyro + rng.normal(scale=0.003, size=m.gyro.shape), m.acc + rng.normal(scale=0.03, size=m.acc.shape),
               m.mag + rng.normal(scale=0.3, size=m.mag.shape)])[:%d]
u[50, 0] = np.nan          # faults: a bad gyro, an accelerometer at zero, a saturated gyro
u[60, 3:6] = 0.0
u[70, 2] = 5.0
np.save(sys.argv[1] + "/inputs.npy", u)
for name, kw in json.loads(sys.argv[2]).items():
    if "Q" in kw:
        kw["Q"] = tuple(kw["Q"])
    r = fa.run(fa.FM(**kw), u[:, :3], u[:, 3:6], u[:, 6:], %r)
    np.save(sys.argv[1] + "/" + name + ".npy", np.hstack([r.euler, r.quat, r.mag_bias, r.std, r.status[:, None]]))
""" % (N, H)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("native")
    return {2: native_fmu.build(d, 2), 3: native_fmu.build(d, 3)}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Inputs and the interpreted library's outputs (FIELDAHRS_JIT=0, in a fresh process)."""
    d = tmp_path_factory.mktemp("reference")
    env = dict(os.environ, FIELDAHRS_JIT="0", FIELDAHRS_NATIVE="0")
    out = subprocess.run([sys.executable, "-c", REFERENCE, str(d), json.dumps({k: v[1] for k, v in CASES.items()})],
                         capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    return np.load(d / "inputs.npy"), {k: np.load(d / f"{k}.npy") for k in CASES}


class Inst:
    """One instance of a native FMU through fmpy (FMI 2.0 or 3.0), with its log."""

    def __init__(self, path, name="est", params=None):
        from fmpy import extract, read_model_description
        self.md = read_model_description(str(path))
        self.fmi = 2 if self.md.fmiVersion == "2.0" else 3
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzip = extract(str(path))
        self.messages = []
        self._make(name)
        self.params = params or {}
        for k, v in self.params.items():
            self.set(k, v)

    def _make(self, name):
        from fmpy import calloc, free
        if self.fmi == 2:
            from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                                   fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)

            def logger(env, inst, status, cat, msg):
                self.messages.append((int(status), msg.decode()))
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(logger)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            cb.stepFinished = fmi2StepFinishedTYPE()
            self._cb = cb
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
            self.fmu.instantiate(loggingOn=True, callbacks=cb)
        else:
            from fmpy.fmi3 import FMU3Slave

            def logger(env, status, cat, msg):
                self.messages.append((int(status), msg.decode()))
            self._cb = logger
            self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
            self.fmu.instantiate(loggingOn=True, logMessage=logger)
        self.in_vr = [self.vars[n].valueReference for n in INPUTS]
        self.out_vr = [self.vars[n].valueReference for n in OUTPUTS]
        self.st_vr = [self.vars["status"].valueReference]

    def set(self, name, value):
        v = self.vars[name]
        f = self.fmu
        if v.type in ("Real", "Float64"):
            (f.setReal if self.fmi == 2 else f.setFloat64)([v.valueReference], [float(value)])
        elif v.type in ("Integer", "Int32"):
            (f.setInteger if self.fmi == 2 else f.setInt32)([v.valueReference], [int(value)])
        else:
            f.setBoolean([v.valueReference], [bool(value)])

    def status(self):
        return (self.fmu.getInteger if self.fmi == 2 else self.fmu.getInt32)(self.st_vr)[0]

    def initialise(self):
        if self.fmi == 2:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        return self

    def step(self, u, k):
        f = self.fmu
        (f.setReal if self.fmi == 2 else f.setFloat64)(self.in_vr, [float(x) for x in u])
        f.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        return list((f.getReal if self.fmi == 2 else f.getFloat64)(self.out_vr)) + [self.status()]

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()


def run(inst, u, k0=0, k1=None):
    return np.array([inst.step(u[k], k) for k in range(k0, len(u) if k1 is None else k1)])


# ------------------------------------------------------------------ packaging
@pytest.mark.parametrize("fmi", [2, 3])
def test_validates_and_follows_the_contract(fmus, fmi):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    path = fmus[fmi]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    by = {v.name: v for v in md.modelVariables}
    for n in INPUTS:
        assert by[n].causality == "input"
    for n in OUTPUTS + ["status"]:
        assert by[n].causality == "output"
    for n in ("method", "bias_compensation", "horizontal_mag", "mag_ref_north", "q_yaw", "bias_std0", "gyro_range"):
        assert by[n].causality == "parameter"
    assert all(v.description for v in md.modelVariables)
    units = {"gyro_x": "rad/s", "acc_y": "m/s2", "mag_z": "uT", "roll": "rad", "mag_bias_x": "uT", "yaw_std": "rad",
             "q_roll": "rad2/s", "bias_q_field": "uT2/s", "cf_tau": "s"}
    for n, u in units.items():
        assert by[n].unit == u, n
    assert by["status"].type == ("Integer" if fmi == 2 else "Int32")
    assert by["method"].variability == "fixed" and by["q_yaw"].variability == "tunable"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert float(md.defaultExperiment.stepSize) == 0.01
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    assert not any(n.endswith(".py") for n in names)
    plat = "linux64" if fmi == 2 else "x86_64-linux"
    assert f"binaries/{plat}/AttitudeEstimator.so" in names
    listed = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert set(listed) == set(native_fmu.UNITS[fmi]) and all(f"sources/{f}" in names for f in listed)
    if fmi == 3:
        assert "sources/buildDescription.xml" in names
    assert "documentation/index.md" in names
    assert path.stat().st_size <= 200_000


def test_no_python_in_the_binary(fmus, tmp_path):
    if shutil.which("ldd") is None:
        pytest.skip("no ldd on this machine")
    for fmi, path in fmus.items():
        plat = "linux64" if fmi == 2 else "x86_64-linux"
        with zipfile.ZipFile(path) as z:
            z.extract(f"binaries/{plat}/AttitudeEstimator.so", tmp_path / str(fmi))
        out = subprocess.run(["ldd", str(tmp_path / str(fmi) / "binaries" / plat / "AttitudeEstimator.so")],
                             capture_output=True, text=True, check=True).stdout
        libs = [line.split()[0] for line in out.strip().splitlines()]
        for lib in libs:
            assert lib.startswith(("linux-vdso", "libc.so", "libm.so", "/lib64/ld-linux", "ld-linux")), out


# ------------------------------------------------------------------ equality with the library
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("case", list(CASES))
def test_outputs_equal_the_interpreted_library_bit_for_bit(fmus, reference, fmi, case):
    u, ref = reference
    inst = Inst(fmus[fmi], params=CASES[case][0]).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    exp = ref[case]
    assert np.array_equal(got[:, 13], exp[:, 13])                     # status bits
    assert got[:, :13].tobytes() == exp[:, :13].tobytes()             # every float, bit for bit
    assert (exp[:, 13].astype(int) & 1).any()                          # the faults were exercised


# ------------------------------------------------------------------ refused parameters
REFUSED = [({"method": 9}, "method"), ({"method": 2}, "method"), ({"method": 6}, "method"),
           ({"r_acc": -1.0}, "r_acc"), ({"mag_ref_north": 0.0, "mag_ref_east": 0.0, "mag_ref_down": 0.0}, "mag_ref"),
           ({"q_yaw": float("nan")}, "q_yaw"), ({"dt_max": 0.0}, "dt_max"), ({"bias_std0": 0.0}, "bias_std0"),
           ({"gravity": float("inf")}, "gravity"), ({"gyro_range": -1.0}, "gyro_range"),
           ({"init_from_fields": False, "init_yaw": float("nan")}, "init_yaw"),
           ({"horizontal_mag": True, "mag_ref_north": 0.0, "mag_ref_east": 0.0}, "horizontal_mag")]


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params,name", REFUSED, ids=[f"{n}-{i}" for i, (_, n) in enumerate(REFUSED)])
def test_refused_parameter_gives_error_at_exit_initialisation(fmus, fmi, params, name):
    from fmpy.fmi1 import FMICallException
    inst = Inst(fmus[fmi], "bad", params)
    try:
        if fmi == 2:
            inst.fmu.setupExperiment(startTime=0.0)
            inst.fmu.enterInitializationMode()
        else:
            inst.fmu.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException) as e:
            inst.fmu.exitInitializationMode()
        assert e.value.status == 3                                     # fmi2Error / fmi3Error, not Fatal
        errors = [m for st, m in inst.messages if st == 3]
        assert any(f"parameter {name}" in m for m in errors), inst.messages
        if params.get("method") in (2, 6):
            assert any("not in the native FMU yet" in m for m in errors)
        assert inst.status() & 2048
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    finally:
        inst.fmu.freeInstance()                                        # always safe


# ------------------------------------------------------------------ FMU state
def _get_state(inst):
    return inst.fmu.getFMUstate() if inst.fmi == 2 else inst.fmu.getFMUState()


def _set_state(inst, s):
    return inst.fmu.setFMUstate(s) if inst.fmi == 2 else inst.fmu.setFMUState(s)


def _free_state(inst, s):
    return inst.fmu.freeFMUstate(s) if inst.fmi == 2 else inst.fmu.freeFMUState(s)


def _serialize(inst, s):
    return bytes(inst.fmu.serializeFMUstate(s) if inst.fmi == 2 else inst.fmu.serializeFMUState(s))


def _deserialize(inst, b):
    return inst.fmu.deSerializeFMUstate(b) if inst.fmi == 2 else inst.fmu.deserializeFMUState(b)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params", [{}, {"bias_compensation": False}])
def test_state_get_set_serialize_round_trip_bit_exact(fmus, reference, fmi, params):
    u, _ = reference
    inst = Inst(fmus[fmi], params=params).initialise()
    try:
        run(inst, u, 0, 150)
        s = _get_state(inst)
        first = run(inst, u, 150, 300)
        _set_state(inst, s)
        again = run(inst, u, 150, 300)
        assert again.tobytes() == first.tobytes()
        blob = _serialize(inst, s)
        _free_state(inst, s)
        run(inst, u, 300, 350)
        s2 = _deserialize(inst, blob)
        _set_state(inst, s2)
        third = run(inst, u, 150, 300)
        assert third.tobytes() == first.tobytes()
        assert _serialize(inst, s2) == blob
        _free_state(inst, s2)
    finally:
        inst.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_corrupted_serialized_state_is_refused_and_the_instance_is_unchanged(fmus, reference, fmi):
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    inst = Inst(fmus[fmi]).initialise()
    try:
        run(inst, u, 0, 80)
        s = _get_state(inst)
        blob = _serialize(inst, s)
        ref = run(inst, u, 80, 120)
        _set_state(inst, s)
        flipped = bytearray(blob)
        flipped[len(blob) // 2] ^= 0x10
        for bad, why in ((blob[: len(blob) // 2], "wrong size"), (bytes(flipped), "checksum"),
                         (b"x" * len(blob), "not an AttitudeEstimator state")):
            n = len(inst.messages)
            with pytest.raises(FMICallException) as e:
                _deserialize(inst, bad)
            assert e.value.status == 3
            assert any("refused an invalid FMU state" in m and why in m for _, m in inst.messages[n:])
        assert run(inst, u, 80, 120).tobytes() == ref.tobytes()       # unchanged, carries on
        _free_state(inst, s)
    finally:
        inst.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_instances_are_independent_and_reset_works(fmus, reference, fmi):
    u, ref = reference
    a, b = Inst(fmus[fmi], "a").initialise(), Inst(fmus[fmi], "b", {"bias_compensation": False}).initialise()
    try:
        out_a = []
        for k in range(N):
            out_a.append(a.step(u[k], k))
            b.step(u[(k * 7) % N], k)                                  # other data in the other instance
        assert np.array(out_a).tobytes() == ref["bias"].tobytes()
        a.fmu.reset()
        for k, v in a.params.items():
            a.set(k, v)
        a.initialise()
        assert run(a, u).tobytes() == ref["bias"].tobytes()
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_tunable_change_and_refusal(fmus, reference, fmi):
    """A tunable parameter set between steps applies from the next step; an invalid one is refused
    with an error message and the old value kept (the pythonfmu FMU's behaviour)."""
    u, ref = reference
    inst = Inst(fmus[fmi]).initialise()
    try:
        first = run(inst, u, 0, 100)
        assert first.tobytes() == ref["bias"][:100].tobytes()
        inst.set("q_yaw", -1.0)
        n = len(inst.messages)
        assert run(inst, u, 100, 200).tobytes() == ref["bias"][100:200].tobytes()   # refused: unchanged
        assert any("q_yaw" in m and "refused" in m for st, m in inst.messages[n:] if st == 3)
        inst.set("q_yaw", 1e-6)
        assert run(inst, u, 200, N).tobytes() == ref["bias"][200:].tobytes()
    finally:
        inst.close()


def test_bad_inputs_logged_once_per_kind_and_counted(fmus, reference):
    u, _ = reference
    inst = Inst(fmus[2]).initialise()
    bad = u.copy()
    bad[100:130, 0] = np.nan
    try:
        out = run(inst, bad)
        assert np.isfinite(out).all()
        assert sum("gyro input" in m for _, m in inst.messages) == 1
        inst.fmu.terminate()
        assert any("GYRO_INVALID" in m and "occurrences in total" in m for _, m in inst.messages)
    finally:
        inst.fmu.freeInstance()


# ------------------------------------------------------------------ rebuilt from sources/
@pytest.mark.parametrize("fmi", [2, 3])
def test_rebuilt_from_sources_gives_the_same_outputs(fmus, reference, fmi, tmp_path):
    if shutil.which("cmake") is None and not (pathlib.Path(sys.executable).parent / "cmake").exists():
        pytest.skip("no cmake: fmpy's builder needs it")
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive
    u, ref = reference
    unzip = tmp_path / "unzip"
    with zipfile.ZipFile(fmus[fmi]) as z:
        z.extractall(unzip)
    shutil.rmtree(unzip / "binaries")
    env_path = os.environ.get("PATH", "")
    os.environ["PATH"] = str(pathlib.Path(sys.executable).parent) + os.pathsep + env_path
    try:
        (tmp_path / "build").mkdir()
        build_platform_binary(unzip, tmp_path / "build")
    finally:
        os.environ["PATH"] = env_path
    rebuilt = tmp_path / fmus[fmi].name
    create_zip_archive(str(rebuilt), str(unzip))
    inst = Inst(rebuilt).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    assert got.tobytes() == ref["bias"].tobytes()


# ------------------------------------------------------------------ C host, valgrind
HOST = pathlib.Path(__file__).parent / "chost" / "fmi_host.c"


def test_c_host_under_valgrind(fmus, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    from fmpy import read_model_description
    exe = tmp_path / "fmi_host"
    subprocess.run([CC, "-O1", "-g", "-Wall", "-o", str(exe), str(HOST), "-ldl"], check=True)
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(fmus[2]) as z:
        z.extractall(unzip)
    md = read_model_description(str(fmus[2]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = INPUTS + ["roll", "pitch", "yaw", "status"]
    so = unzip / "binaries" / "linux64" / "AttitudeEstimator.so"
    out = subprocess.run(["valgrind", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite",
                          str(exe), str(so), str(unzip), md.guid, "300", *[str(vr[n]) for n in names]],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    roll, pitch, yaw, status = out.stdout.split()
    assert int(status) == 0 and all(math.isfinite(float(v)) for v in (roll, pitch, yaw))
    assert "ERROR SUMMARY: 0 errors" in out.stderr
