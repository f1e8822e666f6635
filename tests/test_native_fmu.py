"""The native (C) estimator FMUs AttitudeEstimator.fmu (FMI 2.0) and AttitudeEstimator_fmi3.fmu
(FMI 3.0), built by build_fmu.py (the session fixture ``fmus``): valid, equal to the interpreted
Python library bit for bit (gates on and off, gates firing; every method 1-6 against its
class; the gyro-bias outputs FMQ's and NECF's estimates, FMQ's low-pass and gyro-bias prior set
through the FMU), the committed interface (interface.csv beside model.c), refusing bad parameters and
corrupted states with an error, bit-exact state, independent instances, no Python, rebuildable
from their sources/; fa_fm_params and fa_gate_bound equal to FM._params(), MagBiasKF and
gating.gate_bound."""
import ctypes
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

from fieldahrs.fmu import native_fmu

H = 0.01
N = 400
INPUTS = [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"]
OUTPUTS = ["roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y", "mag_bias_z",
           "roll_std", "pitch_std", "yaw_std"]
CC = native_fmu.find_cc()
SO = native_fmu.MODEL + ".so"
ACC_GATED, MAG_GATED, GATE_REANCHOR = 16384, 32768, 65536

#: the library runs of the equality test: FMU parameters -> FM(...) keywords, input set
#: ("clean": noise and a few invalid samples; "glitch": also a 20 rad/s one-sample gyro glitch and a
#: magnetometer reading 10 times the field for 0.5 s, which make the gates fire)
CASES = {
    "bias": ({}, {"bias_compensation": True}, "clean"),
    "plain": ({"bias_compensation": False}, {"bias_compensation": False}, "clean"),
    "horizontal": ({"horizontal_mag": True}, {"bias_compensation": True, "horizontal_mag": True}, "clean"),
    "tuned": ({"q_yaw": 3e-5, "r_mag": 1e-3, "bias_std0": 20.0, "dt_max": 0.5, "gyro_range": 4.0},
              {"bias_compensation": True, "Q": (1e-6, 1e-6, 3e-5), "r_mag": 1e-3, "dt_max": 0.5,
               "gyro_range": 4.0, "bias_filter": {"bias_std0": 20.0}}, "clean"),
    "nogate": ({"gate": False}, {"bias_compensation": True, "gate": False}, "clean"),
    "glitch": ({}, {"bias_compensation": True}, "glitch"),
    "glitch_nogate": ({"gate": False}, {"bias_compensation": True, "gate": False}, "glitch"),
    "glitch_plain": ({"bias_compensation": False}, {"bias_compensation": False}, "glitch"),
    "glitch_tuned": ({"gate_alpha": 1e-3, "gate_timeout": 0.3, "gate_sync": 0.0, "horizontal_mag": True},
                     {"bias_compensation": True, "gate": 1e-3, "gate_timeout": 0.3, "gate_sync": 0.0,
                      "horizontal_mag": True}, "glitch"),
}


REFERENCE = r"""
import json, sys
import numpy as np
import fieldahrs as fa
import fieldahrs.fm
assert fieldahrs.fm._c_fm_run is fieldahrs.fm.fm_run, "the reference must be the interpreted Python"
from fieldahrs.sim.synthetic import tumbling
m = tumbling(duration=8.0, mag_bias=(6.0, -4.0, 9.0))
rng = np.random.default_rng(0)
u = np.hstack([m.gyro + rng.normal(scale=0.003, size=m.gyro.shape), m.acc + rng.normal(scale=0.03, size=m.acc.shape),
               m.mag + rng.normal(scale=0.3, size=m.mag.shape)])[:%d]
u[50, 0] = np.nan          # faults: a bad gyro, an accelerometer at zero, a saturated gyro
u[60, 3:6] = 0.0
u[70, 2] = 5.0
g = u.copy()
g[100, 0] += 20.0           # a one-sample gyro glitch of 20 rad/s (0.2 rad in one step)
g[320:370, 6:] *= 10.0      # the magnetometer at 10 times the field for 0.5 s
inputs = {"clean": u, "glitch": g}
np.save(sys.argv[1] + "/inputs.npy", u)
np.save(sys.argv[1] + "/inputs_glitch.npy", g)
for name, (kw, which) in json.loads(sys.argv[2]).items():
    if "Q" in kw:
        kw["Q"] = tuple(kw["Q"])
    x = inputs[which]
    r = fa.run(fa.FM(**kw), x[:, :3], x[:, 3:6], x[:, 6:], %r)
    np.save(sys.argv[1] + "/" + name + ".npy", np.hstack([r.euler, r.quat, r.mag_bias, r.std, r.status[:, None]]))
""" % (N, H)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Inputs and the interpreted library's outputs (FIELDAHRS_NATIVE=0, in a fresh process)."""
    d = tmp_path_factory.mktemp("reference")
    env = dict(os.environ, FIELDAHRS_NATIVE="0")
    out = subprocess.run([sys.executable, "-c", REFERENCE, str(d),
                          json.dumps({k: (v[1], v[2]) for k, v in CASES.items()})],
                         capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    refs = {k: np.load(d / f"{k}.npy") for k in CASES}
    refs["_inputs"] = {"clean": np.load(d / "inputs.npy"), "glitch": np.load(d / "inputs_glitch.npy")}
    return refs["_inputs"]["clean"], refs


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
        if self.fmi == 2:
            from fmpy.fmi2 import FMU2Slave
            from conftest import fmi2_callbacks
            cb = self._cb = fmi2_callbacks(lambda st, cat, msg: self.messages.append((st, msg)))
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
        elif v.type == "Enumeration":           # method: fmi2SetInteger, FMI 3.0's Int64 API
            (f.setInteger if self.fmi == 2 else f.setInt64)([v.valueReference], [int(value)])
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
def test_validates_and_follows_the_contract(native, fmi):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    path = native[fmi]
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
    assert f"binaries/{plat}/" + SO in names
    listed = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert set(listed) == set(native_fmu.UNITS[fmi]) and all(f"sources/{f}" in names for f in listed)
    if fmi == 3:
        assert "sources/buildDescription.xml" in names
    assert "documentation/index.html" in names and "documentation/licenses/license.txt" in names
    assert not any(n.startswith("sources/fmi") and n.endswith(".h") for n in names)   # the importer's own
    # the 200 kB limit: the FMU with its sources and the Linux binary; a win64 binary built where
    # mingw-w64 is installed comes on top (about 69 kB compressed), and is reported, not limited
    with zipfile.ZipFile(path) as z:
        other = sum(i.compress_size for i in z.infolist()
                    if i.filename.startswith("binaries/") and f"binaries/{plat}/" not in i.filename)
    assert path.stat().st_size - other <= 200_000, (path.stat().st_size, other)


def test_no_python_in_the_binary(native, tmp_path):
    if shutil.which("ldd") is None:
        pytest.skip("no ldd on this machine")
    for fmi, path in native.items():
        plat = "linux64" if fmi == 2 else "x86_64-linux"
        with zipfile.ZipFile(path) as z:
            z.extract(f"binaries/{plat}/" + SO, tmp_path / str(fmi))
        out = subprocess.run(["ldd", str(tmp_path / str(fmi) / "binaries" / plat / SO)],
                             capture_output=True, text=True, check=True).stdout
        libs = [line.split()[0] for line in out.strip().splitlines()]
        for lib in libs:
            assert lib.startswith(("linux-vdso", "libc.so", "libm.so", "/lib64/ld-linux", "ld-linux")), out


# ------------------------------------------------------------------ equality with the library
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("case", list(CASES))
def test_outputs_equal_the_interpreted_library_bit_for_bit(native, reference, fmi, case):
    _, ref = reference
    params, kw, which = CASES[case]
    u = ref["_inputs"][which]
    inst = Inst(native[fmi], params=params).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    exp = ref[case]
    assert np.array_equal(got[:, 13], exp[:, 13])                     # status bits
    assert got[:, :13].tobytes() == exp[:, :13].tobytes()             # every float, bit for bit
    st = exp[:, 13].astype(int)
    assert (st & 1).any()                                              # the faults were exercised
    gated = st & (ACC_GATED | MAG_GATED | GATE_REANCHOR)
    if params.get("gate", True) is False:
        assert not gated.any()
    elif which == "glitch":                                            # the gates fired
        assert (st[100:140] & (ACC_GATED | MAG_GATED)).any(), np.unique(gated)      # after the gyro glitch
        assert (st & GATE_REANCHOR).any(), np.unique(gated)                          # and re-anchored
        if kw["bias_compensation"]:      # the 10x field (invisible to FM alone, which normalises it)
            assert (st[320:370] & MAG_GATED).any(), np.unique(gated)
    elif case == "bias":                 # clean data, bias compensated: never (uncompensated, the
        assert not gated.any()           # biased field is rightly rejected: case "plain")


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("bias", [True, False], ids=["bias", "nobias"])
@pytest.mark.parametrize("method", sorted(native_fmu.METHOD_NAMES), ids=lambda m: native_fmu.METHOD_NAMES[m])
def test_every_method_equals_its_class_bit_for_bit(native, reference, fmi, method, bias):
    """Each of the six methods, bias compensation on and off, FMI 2.0 and 3.0: the FMU's 13 outputs
    and status over 400 steps (a NaN gyro, a zero accelerometer and a saturated gyro among them)
    are those of ``fieldahrs.run(<the class>(bias_compensation=...))``, bit for bit; CF and NECF,
    which have no covariance, give std 0."""
    import fieldahrs as fa
    u, _ = reference
    inst = Inst(native[fmi], params={"method": method, "bias_compensation": bias}).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    cls = fa.METHODS[method]
    assert cls.name == native_fmu.METHOD_NAMES[method]
    r = fa.run(cls(bias_compensation=bias), u[:, :3], u[:, 3:6], u[:, 6:], H)
    std = r.std if r.std is not None else np.zeros((N, 3))
    want = np.hstack([r.euler, r.quat, r.mag_bias, std, r.status[:, None]])
    assert got.shape == want.shape == (N, 14)
    assert got.tobytes() == want.tobytes(), np.abs(got - want).max(axis=0)
    assert (got[:, 13] != 0).any() and np.isfinite(got).all()   # the faults were flagged
    if not bias:
        assert (got[:, 7:10] == 0).all()


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("method", sorted(native_fmu.METHOD_NAMES), ids=lambda m: native_fmu.METHOD_NAMES[m])
def test_acc_valid_and_mag_valid_are_the_librarys_masks(native, biased, fmi, method):
    """The inputs ``acc_valid`` and ``mag_valid``: a 10 Hz magnetometer (true on every tenth step,
    garbage in mag_x/y/z between) and an accelerometer that misses every fifth step give
    ``fieldahrs.run(..., acc_valid, mag_valid)``'s outputs bit for bit, and no INVALID bit."""
    import fieldahrs as fa
    u = biased[:1500].copy()
    n = len(u)
    mv, av = np.arange(n) % 10 == 0, np.arange(n) % 5 != 4
    junk = u.copy()
    junk[~mv, 6:] = 1e30                 # ignored: would be saturated if it were used
    junk[~av, 3:6] = np.nan
    inst = Inst(native[fmi], params={"method": method}).initialise()
    try:
        rows = []
        for k in range(n):
            inst.set("acc_valid", av[k])
            inst.set("mag_valid", mv[k])
            rows.append(inst.step(junk[k], k))
        got = np.array(rows)
    finally:
        inst.close()
    r = fa.run(fa.METHODS[method](bias_compensation=True), u[:, :3], u[:, 3:6], u[:, 6:], H, acc_valid=av,
               mag_valid=mv)
    std = r.std if r.std is not None else np.zeros((n, 3))
    want = np.hstack([r.euler, r.quat, r.mag_bias, std, r.status[:, None]])
    assert got.tobytes() == want.tobytes(), np.abs(got - want).max(axis=0)
    assert not (got[:, 13].astype(int) & (2 | 8)).any()          # ACC_INVALID, MAG_INVALID


# ------------------------------------------------------------------ gyro bias; FMQ's low-pass and prior
GYRO_BIAS = ["gyro_bias_x", "gyro_bias_y", "gyro_bias_z"]
#: the true gyro bias of the biased run, rad/s (0.6-1.1 deg/s, as test_fmq's)
TRUE_GYRO_BIAS = np.array([0.01, -0.02, 0.015])


@pytest.fixture(scope="module")
def biased():
    """40 s of tumbling at 100 Hz with the gyro biased by TRUE_GYRO_BIAS and a little noise."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=40.0, amplitude=0.3)
    assert m.dt == H
    rng = np.random.default_rng(18)
    return np.hstack([m.gyro + TRUE_GYRO_BIAS + rng.normal(scale=0.002, size=m.gyro.shape),
                      m.acc + rng.normal(scale=0.02, size=m.acc.shape), m.mag + rng.normal(scale=0.2, size=m.mag.shape)])


def _gyro_bias(inst):
    vr = [inst.vars[n].valueReference for n in GYRO_BIAS]
    return list((inst.fmu.getReal if inst.fmi == 2 else inst.fmu.getFloat64)(vr))


def _run_with_gyro_bias(inst, u, k0=0, k1=None):
    """The 13 outputs and status of every step k0 .. k1, and gyro_bias_x/y/z after it (first row:
    before step k0, after ExitInitializationMode for k0 = 0)."""
    rows, gb = [], [_gyro_bias(inst)]
    for k in range(k0, len(u) if k1 is None else k1):
        rows.append(inst.step(u[k], k))
        gb.append(_gyro_bias(inst))
    return np.array(rows), np.array(gb)


def _python_with_gyro_bias(est, u, attr):
    """The class's outputs (fieldahrs.run's layout) and its gyro-bias estimate ``attr`` after each
    step (first row: after the reset), one est.step per sample."""
    gb = [np.array(getattr(est, attr), dtype=float)]
    for k in range(len(u)):
        est.step(u[k, :3], u[k, 3:6], u[k, 6:], H)
        gb.append(np.array(getattr(est, attr), dtype=float))
    return np.array(gb)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("method", sorted(native_fmu.METHOD_NAMES), ids=lambda m: native_fmu.METHOD_NAMES[m])
def test_gyro_bias_outputs_are_the_estimators_bit_for_bit(native, biased, fmi, method):
    """gyro_bias_x/y/z: FMQ's gyro_bias_estimate (method 6) and NECF's integral term gyro_bias
    (method 4; both the b of the rate gyro - b they integrate), bit for bit at every communication
    step of a run with a biased gyro, ending near the true bias; 0 for FM, EKF, CF and SR, which
    have no gyro-bias state."""
    import fieldahrs as fa
    u = biased
    inst = Inst(native[fmi], params={"method": method}).initialise()
    try:
        got, gb = _run_with_gyro_bias(inst, u)
    finally:
        inst.close()
    r = fa.run(fa.METHODS[method](bias_compensation=True), u[:, :3], u[:, 3:6], u[:, 6:], H)
    std = r.std if r.std is not None else np.zeros((len(u), 3))
    assert got.tobytes() == np.hstack([r.euler, r.quat, r.mag_bias, std, r.status[:, None]]).tobytes()
    if method in (4, 6):
        est = fa.NECF(bias_compensation=True) if method == 4 else fa.FMQ(bias_compensation=True)
        want = _python_with_gyro_bias(est, u, "gyro_bias" if method == 4 else "gyro_bias_estimate")
        assert gb.shape == want.shape == (len(u) + 1, 3)
        assert gb.tobytes() == want.tobytes(), np.abs(gb - want).max(axis=0)
        assert (gb[0] == 0).all() and (gb[1:] != 0).any()
        if method == 6:            # FMQ learns it (NECF's slow integral, ki = 0.02, does not in 40 s)
            np.testing.assert_allclose(gb[-1], TRUE_GYRO_BIAS, atol=1e-3)
            assert np.abs(gb[-500:] - TRUE_GYRO_BIAS).max() < 1.5e-3
    else:
        assert (gb == 0).all()


#: FMQ's settings through the FMU: FMU parameters -> FMQ(...) keywords
FMQ_SETTINGS = {
    "order1": ({"acc_lowpass_order": 1}, {"acc_lowpass_order": 1}),
    "lowpass": ({"acc_lowpass": 0.5}, {"acc_lowpass": 0.5}),
    "lowpass_off": ({"acc_lowpass": 0.0}, {"acc_lowpass": 0.0}),
    "prior": ({"gyro_bias_std0": 0.01}, {"bias_std0": 0.01}),
    "all": ({"acc_lowpass_order": 1, "acc_lowpass": 0.5, "gyro_bias_std0": 0.01},
            {"acc_lowpass_order": 1, "acc_lowpass": 0.5, "bias_std0": 0.01}),
}


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("case", list(FMQ_SETTINGS))
def test_fmq_lowpass_and_gyro_bias_prior_set_through_the_fmu_equal_fmq(native, biased, fmi, case):
    """acc_lowpass, acc_lowpass_order and gyro_bias_std0 reach FMQ's acc_lowpass, acc_lowpass_order
    and bias_std0: the FMU's outputs, status and gyro bias are those of FMQ(...) with them, bit for
    bit, and not those of the defaults (acc_tol: the FMU passes its own, 0.5)."""
    import fieldahrs as fa
    params, kw = FMQ_SETTINGS[case]
    u = biased[:1000]
    out = {}
    for name, p in (("set", params), ("default", {})):
        inst = Inst(native[fmi], params={"method": 6, **p}).initialise()
        try:
            out[name] = _run_with_gyro_bias(inst, u)
        finally:
            inst.close()
    got, gb = out["set"]
    est = fa.FMQ(bias_compensation=True, acc_tol=0.5, **kw)
    r = fa.run(est, u[:, :3], u[:, 3:6], u[:, 6:], H)
    assert got.tobytes() == np.hstack([r.euler, r.quat, r.mag_bias, r.std, r.status[:, None]]).tobytes()
    want = _python_with_gyro_bias(fa.FMQ(bias_compensation=True, acc_tol=0.5, **kw), u, "gyro_bias_estimate")
    assert gb.tobytes() == want.tobytes()
    assert got[:, :13].tobytes() != out["default"][0][:, :13].tobytes()      # the setting acts
    assert gb.tobytes() != out["default"][1].tobytes()


def test_fmq_defaults_are_fmqs(native):
    """The start values of acc_lowpass, acc_lowpass_order and gyro_bias_std0 are FMQ's defaults
    (bias_std0 = math.radians(0.5) to the last bit)."""
    import inspect
    import fieldahrs as fa
    from fmpy import read_model_description
    sig = inspect.signature(fa.FMQ.__init__).parameters
    for path in native.values():
        by = {v.name: v for v in read_model_description(str(path)).modelVariables}
        assert float(by["acc_lowpass"].start) == sig["acc_lowpass"].default == 1.0
        assert int(by["acc_lowpass_order"].start) == sig["acc_lowpass_order"].default == 2
        assert float(by["gyro_bias_std0"].start) == sig["bias_std0"].default == math.radians(0.5)
        assert (by["acc_lowpass"].unit, by["gyro_bias_std0"].unit) == ("s", "rad/s")
        assert all(by[n].causality == "output" and by[n].unit == "rad/s" for n in GYRO_BIAS)
        assert all(by[n].variability == "fixed" and by[n].description.startswith("FMQ:")
                   for n in ("acc_lowpass", "acc_lowpass_order", "gyro_bias_std0"))
    assert [v["name"] for v in native_fmu.variables()][-10:] == GYRO_BIAS + [
        "acc_lowpass", "acc_lowpass_order", "gyro_bias_std0", "stale_time", "stale_angle", "acc_valid", "mag_valid"]


def test_stale_defaults_are_the_estimators(native):
    """stale_time and stale_angle: the Estimator's defaults, after every older variable."""
    import inspect
    from fmpy import read_model_description
    from fieldahrs.base import Estimator
    sig = inspect.signature(Estimator.__init__).parameters
    for fmi in (2, 3):
        by = {v.name: v for v in read_model_description(str(native[fmi])).modelVariables}
        assert float(by["stale_time"].start) == sig["stale_time"].default == 0.25
        assert float(by["stale_angle"].start) == sig["stale_angle"].default == math.radians(5.0)
        assert (by["stale_time"].unit, by["stale_angle"].unit) == ("s", "rad")
        assert by["stale_time"].valueReference == 67 and by["stale_angle"].valueReference == 68


#: values FMQ refuses (ValueError) and the FMU with them: FMU parameters, FMQ keywords, the message
FMQ_REFUSED = [
    ({"acc_lowpass_order": 3}, {"acc_lowpass_order": 3}, "parameter acc_lowpass_order: must be 1 or 2, got 3"),
    ({"acc_lowpass_order": 0}, {"acc_lowpass_order": 0}, "parameter acc_lowpass_order: must be 1 or 2, got 0"),
    ({"acc_lowpass": -1.0}, {"acc_lowpass": -1.0}, "parameter acc_lowpass: must not be negative, got -1"),
    ({"acc_lowpass": float("inf")}, {"acc_lowpass": float("inf")}, "parameter acc_lowpass: must be a finite number"),
    ({"acc_lowpass": float("nan")}, {"acc_lowpass": float("nan")}, "parameter acc_lowpass: must be a finite number"),
    ({"gyro_bias_std0": float("nan")}, {"bias_std0": float("nan")},
     "parameter gyro_bias_std0: must be a finite number, got nan"),
    ({"gyro_bias_std0": 0.0}, {"bias_std0": 0.0}, "parameter gyro_bias_std0: must be positive, got 0"),
    ({"gyro_bias_std0": -0.01}, {"bias_std0": -0.01}, "parameter gyro_bias_std0: must be positive"),
]


def _exit_init_refused(inst, fmi):
    """Enter initialisation, expect ExitInitializationMode to fail; its FMICallException."""
    from fmpy.fmi1 import FMICallException
    if fmi == 2:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
    else:
        inst.fmu.enterInitializationMode(startTime=0.0)
    with pytest.raises(FMICallException) as e:
        inst.fmu.exitInitializationMode()
    return e.value


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params,kw,message", FMQ_REFUSED, ids=[str(p) for p, _, _ in FMQ_REFUSED])
def test_fmq_settings_fmq_refuses_are_refused_by_name(native, fmi, params, kw, message):
    """What FMQ refuses the FMU refuses at ExitInitializationMode (Error, not Fatal) with the
    message naming the variable, INVALID_PARAMETERS in status, doStep refused; the host goes on
    (a second, valid instance then runs)."""
    import fieldahrs as fa
    from fmpy.fmi1 import FMICallException
    with pytest.raises(ValueError):
        fa.FMQ(**kw)
    inst = Inst(native[fmi], "bad", {"method": 6, **params})
    try:
        assert _exit_init_refused(inst, fmi).status == 3
        assert any(st == 3 and message in m for st, m in inst.messages), inst.messages
        assert inst.status() & 2048
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    finally:
        inst.fmu.freeInstance()
    ok = Inst(native[fmi], "good", {"method": 6}).initialise()
    try:
        ok.step([0.0, 0.0, 0.0, 0.0, 0.0, -9.80665, 30.7198, -4.1355, 39.0659], 0)
        assert ok.status() & 2048 == 0
    finally:
        ok.close()


# ------------------------------------------------------------------ refused parameters
REFUSED = [({"method": 9}, "method"), ({"method": 0}, "method"), ({"method": 6, "mag_delay": 1.5}, "mag_delay"),
           ({"method": 2, "r_yaw": 0.0}, "r_yaw"), ({"method": 5, "r_roll": -1.0}, "r_roll"),
           ({"method": 3, "cf_tau": 0.0}, "cf_tau"), ({"method": 4, "necf_kp": -0.5}, "necf_kp"),
           ({"method": 4, "necf_ki": float("nan")}, "necf_ki"),
           ({"method": 4, "mag_ref_north": 0.0, "mag_ref_east": 0.0}, "mag_ref"),
           ({"r_acc": -1.0}, "r_acc"), ({"mag_ref_north": 0.0, "mag_ref_east": 0.0, "mag_ref_down": 0.0}, "mag_ref"),
           ({"q_yaw": float("nan")}, "q_yaw"), ({"dt_max": 0.0}, "dt_max"), ({"bias_std0": 0.0}, "bias_std0"),
           ({"gravity": float("inf")}, "gravity"), ({"gyro_range": -1.0}, "gyro_range"),
           ({"init_from_fields": False, "init_yaw": float("nan")}, "init_yaw"),
           ({"horizontal_mag": True, "mag_ref_north": 0.0, "mag_ref_east": 0.0}, "horizontal_mag"),
           ({"gyro_range": 0.0}, "gyro_range"), ({"mag_range": float("inf")}, "mag_range"),
           ({"gate_alpha": 1.0}, "gate_alpha"), ({"gate_alpha": 0.0}, "gate_alpha"),
           ({"gate": False, "gate_alpha": float("nan")}, "gate_alpha"), ({"gate_timeout": 0.0}, "gate_timeout"),
           ({"gate_sync": -0.01}, "gate_sync"), ({"mag_delay": -1.0}, "mag_delay"),
           ({"mag_delay": float("nan")}, "mag_delay")]


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params,name", REFUSED, ids=[f"{n}-{i}" for i, (_, n) in enumerate(REFUSED)])
def test_refused_parameter_gives_error_at_exit_initialisation(native, fmi, params, name):
    from fmpy.fmi1 import FMICallException
    inst = Inst(native[fmi], "bad", params)
    try:
        assert _exit_init_refused(inst, fmi).status == 3               # fmi2Error / fmi3Error, not Fatal
        errors = [m for st, m in inst.messages if st == 3]
        assert any(f"parameter {name}" in m for m in errors), inst.messages
        if name == "method":
            assert any("must be one of [1, 2, 3, 4, 5, 6]" in m for m in errors)
        assert inst.status() & 2048
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    finally:
        inst.fmu.freeInstance()                                        # always safe


#: every Real parameter: NaN is refused, naming it (init_*: checked when init_from_fields is false)
REAL_PARAMETERS = [v["name"] for v in native_fmu.variables() if v["type"] == "R" and v["kind"] in ("FIX", "TUN")]


@pytest.mark.parametrize("name", REAL_PARAMETERS)
def test_every_real_parameter_refuses_nan_by_name(native, name):
    from fmpy.fmi1 import FMICallException
    params = {name: float("nan")}
    if name.startswith("init_"):
        params["init_from_fields"] = False
    inst = Inst(native[3], "bad", params)
    try:
        inst.fmu.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException) as e:
            inst.fmu.exitInitializationMode()
        assert e.value.status == 3
        assert any(st == 3 and f"parameter {name}: must be a finite number" in m for st, m in inst.messages), \
            inst.messages
    finally:
        inst.fmu.freeInstance()


def test_a_method_larger_than_the_buffers_does_not_compile(tmp_path):
    """FA_FIT: model.c does not compile when a registered method's vector exceeds FA_MAX_VECTOR
    (here FM's 50-double state against a maximum of 32)."""
    if CC is None:
        pytest.skip("no C compiler")
    from fmpy import __file__ as fmpy_file
    hdr = pathlib.Path(fmpy_file).parent / "c-code"
    (tmp_path / "fa_bounds.h").write_text(native_fmu.bounds_header())      # generated at build time
    cmd = [CC, *native_fmu.CFLAGS, "-c", "-I", str(native_fmu.KERNEL_DIR), "-I", str(hdr), "-I", str(tmp_path),
           "-o", str(tmp_path / "m.o"), str(native_fmu.MODEL_DIR / "model.c")]
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    out = subprocess.run(cmd + ["-DFA_MAX_VECTOR=32"], capture_output=True, text=True)
    assert out.returncode != 0 and "FA_FIT" in out.stderr, out.stderr[-2000:]


def test_gate_alpha_is_not_used_without_gates_but_bounded(native, reference):
    """gate = false: gate_alpha does not act (any value in its bounds gives the ungated run, bit for
    bit), but a value outside its bounds is refused all the same (the model description declares
    them: an importer refuses it too)."""
    from fieldahrs.bounds import BOUNDS
    _, ref = reference
    inst = Inst(native[2], params={"gate": False, "gate_alpha": BOUNDS["gate_alpha"].max}).initialise()
    try:
        assert run(inst, ref["_inputs"]["clean"]).tobytes() == ref["nogate"].tobytes()
    finally:
        inst.close()
    bad = Inst(native[2], "bad", {"gate": False, "gate_alpha": 5.0})
    try:
        assert _exit_init_refused(bad, 2).status == 3
        assert any("parameter gate_alpha: must be in [1e-12, 0.1], got 5" in m for _, m in bad.messages), bad.messages
    finally:
        bad.fmu.freeInstance()


#: the interface of the estimator FMU (name, value reference, causality, variability, type, unit,
#: start, description of every variable), written once from the pythonfmu AttitudeEstimatorPy.fmu
#: that it replaced: the variable names are contracts
INTERFACE = native_fmu.MODEL_DIR / "interface.csv"


def test_interface_is_the_committed_one(native):
    """Both native FMUs declare every variable of interface.csv with the same value reference,
    causality, variability, type, unit, start value (inputs and parameters) and description, and no
    other (FMI 3.0's ``time`` apart).  Every difference is listed in the failure."""
    import csv
    from fmpy import read_model_description
    with open(INTERFACE, newline="") as fh:
        want = list(csv.DictReader(fh))
    assert len(want) == 71 and len({r["name"] for r in want}) == 71
    conv = {"Real": float, "Integer": int, "Enumeration": int, "Boolean": lambda s: str(s).lower() in ("true", "1")}
    diffs = []
    for fmi, path in native.items():
        nat = {v.name: v for v in read_model_description(str(path)).modelVariables}
        for row in want:
            name = row["name"]
            if name not in nat:
                diffs.append(f"FMI {fmi}: {name} missing")
                continue
            w = nat[name]
            got = {"valueReference": w.valueReference, "causality": w.causality, "variability": w.variability,
                   "type": {"Float64": "Real", "Int32": "Integer"}.get(w.type, w.type),
                   "unit": w.unit or None, "description": w.description}
            exp = {"valueReference": int(row["valueReference"]), "causality": row["causality"],
                   "variability": row["variability"], "type": row["type"], "unit": row["unit"] or None,
                   "description": row["description"]}
            if row["causality"] in ("parameter", "input"):
                got["start"], exp["start"] = conv[row["type"]](w.start), conv[row["type"]](row["start"])
            for k in exp:
                if got[k] != exp[k]:
                    diffs.append(f"FMI {fmi}: {name}.{k} = {got[k]!r}, interface.csv {exp[k]!r}")
        extra = set(nat) - {r["name"] for r in want} - {"time"}
        if extra:
            diffs.append(f"FMI {fmi}: variables not in interface.csv: {sorted(extra)}")
    assert not diffs, "\n".join(diffs)


def test_method_table_is_in_the_model_description(native):
    """The table of model.c (FA_METHODS) registers all six methods under their names, and the builder
    writes it into both model descriptions."""
    reg = native_fmu.registered_methods()
    assert reg == native_fmu.METHOD_NAMES == {1: "FM", 2: "EKF", 3: "CF", 4: "NECF", 5: "SR", 6: "FMQ"}
    for path in native.values():
        assert native_fmu.fmu_methods(path) == frozenset(reg)


@pytest.mark.parametrize("fmi", [2, 3])
def test_image_of_another_method_is_refused(native, reference, fmi):
    """An FMU state image carries its method and vector sizes: an instance configured for another
    method refuses it (Error, named), and an instance of the same method takes it."""
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    a = Inst(native[fmi], "a").initialise()
    other = next(m for m in native_fmu.registered_methods() if m != 1)
    b = Inst(native[fmi], "b", {"method": other})
    c = Inst(native[fmi], "c")
    try:
        run(a, u, 0, 50)
        blob = _serialize(a, _get_state(a))
        with pytest.raises(FMICallException) as e:
            _deserialize(b, blob)
        assert e.value.status == 3
        assert any(st == 3 and "an image of method 1 (FM)" in m and f"configured for method {other}" in m
                   for st, m in b.messages), b.messages
        _set_state(c, _deserialize(c, blob))
        assert run(c, u, 50, 100).tobytes() == run(a, u, 50, 100).tobytes()
    finally:
        a.close()
        b.fmu.freeInstance()
        c.close()


def test_gates_logged_by_episode(native, reference):
    """The glitch run's gate episodes (a gyro glitch at 1 s, a 10x field at 3.2-3.7 s) fall in the
    first 10 s after the filter starts, its convergence: not logged, but counted at terminate."""
    _, ref = reference
    inst = Inst(native[2]).initialise()
    try:
        run(inst, ref["_inputs"]["glitch"])
        assert not any("MAG_GATED" in m or "GATE_REANCHOR" in m for _, m in inst.messages), inst.messages
        inst.fmu.terminate()
        assert any(m.startswith("MAG_GATED: ") and "episode" in m for _, m in inst.messages), inst.messages
    finally:
        inst.fmu.freeInstance()


# ------------------------------------------------------------------ fa_fm_params, fa_gate_bound
class _Settings(ctypes.Structure):
    _fields_ = [("mag_ref", ctypes.c_double * 3), ("bias_compensation", ctypes.c_int),
                ("horizontal_mag", ctypes.c_int), ("Q", ctypes.c_double * 3), ("q_no_gyro", ctypes.c_double),
                ("P0", ctypes.c_double * 3), ("r_acc", ctypes.c_double), ("r_mag", ctypes.c_double),
                ("gravity", ctypes.c_double), ("acc_tol", ctypes.c_double), ("dt_max", ctypes.c_double),
                ("ranges", ctypes.c_double * 3), ("bias_q_field", ctypes.c_double), ("bias_q_bias", ctypes.c_double),
                ("bias_r", ctypes.c_double), ("bias_std0", ctypes.c_double), ("bias0", ctypes.c_double * 3),
                ("gate_alpha", ctypes.c_double), ("gate_timeout", ctypes.c_double), ("gate_sync", ctypes.c_double),
                ("stale_time", ctypes.c_double), ("stale_angle", ctypes.c_double)]


@pytest.fixture(scope="module")
def params_lib(tmp_path_factory):
    if CC is None:
        pytest.skip("no C compiler")
    so = tmp_path_factory.mktemp("prm") / "libfaparams.so"
    subprocess.run([CC, *native_fmu.CFLAGS, "-fvisibility=default", "-shared", "-I", str(native_fmu.KERNEL_DIR),
                    "-o", str(so), str(native_fmu.KERNEL_DIR / "fieldahrs_params.c"), "-lm"], check=True)
    lib = ctypes.CDLL(str(so))
    lib.fa_gate_bound.restype = lib.fa_chi2_sf.restype = ctypes.c_double
    lib.fa_gate_bound.argtypes = lib.fa_chi2_sf.argtypes = [ctypes.c_double, ctypes.c_int]
    lib.fa_fm_settings_default.argtypes = [ctypes.POINTER(_Settings)]
    lib.fa_fm_params.argtypes = [ctypes.POINTER(_Settings), ctypes.POINTER(ctypes.c_double),
                                 ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_char_p)]
    return lib


def test_gate_bound_and_chi2_sf_equal_python_bit_for_bit(params_lib):
    from fieldahrs import gating
    rng = np.random.default_rng(7)
    alphas = np.concatenate([10.0 ** rng.uniform(-300, -1e-9, 1500), rng.uniform(0, 1, 500),
                             [1e-6, 1e-3, 0.05, 0.5, 0.999999, 1e-300, 5e-324]])
    for a in alphas[(alphas > 0) & (alphas < 1)]:
        for dof in (1, 2, 3):
            assert params_lib.fa_gate_bound(float(a), dof) == gating.gate_bound(float(a), dof), (a, dof)
    for x in rng.uniform(0, 300, 2000):
        for dof in (1, 2, 3):
            assert params_lib.fa_chi2_sf(float(x), dof) == gating.chi2_sf(float(x), dof)
    assert params_lib.fa_gate_bound(0.0, 3) == math.inf and math.isnan(params_lib.fa_gate_bound(1.0, 3))


def test_fa_fm_params_equal_fm_params_and_magbiaskf(params_lib):
    """fa_fm_params = FM._params() and FM.bias_filter._p (30 and 15 doubles: the bias filter's,
    the stale-sensor detector's, the guard's and the plausibility test's) on random settings,
    gates and detector on and off, bit for bit."""
    import fieldahrs as fa
    from fieldahrs.fm import FM_PARAM_SIZE
    from fieldahrs.magbias import BIAS_PARAM_SIZE
    assert (FM_PARAM_SIZE, BIAS_PARAM_SIZE) == (30, 15)
    rng = np.random.default_rng(3)
    s = _Settings()
    params_lib.fa_fm_settings_default(ctypes.byref(s))
    default = fa.FM(bias_compensation=True)
    prm, bprm = (ctypes.c_double * FM_PARAM_SIZE)(), (ctypes.c_double * BIAS_PARAM_SIZE)()
    which = ctypes.c_char_p()
    assert params_lib.fa_fm_params(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == 0
    assert list(prm) == default._params().tolist() and list(bprm) == list(default.bias_filter._p)
    for k in range(1500):
        mref = rng.normal(scale=40.0, size=3)
        kw = dict(mag_ref=tuple(mref), bias_compensation=bool(k % 2), horizontal_mag=bool(k % 3 == 0),
                  Q=tuple(10.0 ** rng.uniform(-9, -2, 3)), r_acc=10.0 ** rng.uniform(-6, -1),
                  r_mag=10.0 ** rng.uniform(-6, -1), gravity=rng.uniform(9.7, 9.9), acc_tol=rng.uniform(0.05, 1),
                  dt_max=rng.uniform(0.05, 2), gyro_range=rng.uniform(1, 40), acc_range=rng.uniform(20, 200),
                  mag_range=math.inf if k % 5 == 0 else rng.uniform(100, 2000),
                  gate=False if k % 4 == 0 else float(10.0 ** rng.uniform(-12, -1)),
                  gate_timeout=rng.uniform(0.01, 5), gate_sync=0.0 if k % 7 == 0 else rng.uniform(0, 0.05),
                  bias_filter=dict(q_field=rng.uniform(0, 1), q_bias=rng.uniform(0, 1e-2), r=rng.uniform(0.01, 2),
                                   bias_std0=rng.uniform(1, 100), bias0=tuple(rng.normal(size=3))),
                  stale_time=0.0 if k % 6 == 0 else rng.uniform(0, 3), stale_angle=rng.uniform(1e-4, 0.78))
        f = fa.FM(**kw)
        s.mag_ref[:] = mref
        s.bias_compensation, s.horizontal_mag = kw["bias_compensation"], kw["horizontal_mag"]
        s.Q[:] = kw["Q"]
        s.r_acc, s.r_mag, s.gravity, s.acc_tol, s.dt_max = kw["r_acc"], kw["r_mag"], kw["gravity"], kw["acc_tol"], kw["dt_max"]
        s.ranges[:] = (kw["gyro_range"], kw["acc_range"], kw["mag_range"])
        b = kw["bias_filter"]
        s.bias_q_field, s.bias_q_bias, s.bias_r, s.bias_std0 = b["q_field"], b["q_bias"], b["r"], b["bias_std0"]
        s.bias0[:] = b["bias0"]
        s.gate_alpha = 0.0 if kw["gate"] is False else kw["gate"]
        s.gate_timeout, s.gate_sync = kw["gate_timeout"], kw["gate_sync"]
        s.stale_time, s.stale_angle = kw["stale_time"], kw["stale_angle"]
        assert params_lib.fa_fm_params(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == 0, which.value
        assert np.array(prm).tobytes() == f._params().tobytes(), k
        assert np.array(bprm).tobytes() == np.asarray(f.bias_filter._p, dtype=float).tobytes(), k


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
@pytest.mark.parametrize("params", [{}, {"bias_compensation": False}] + [{"method": m} for m in range(2, 7)])
def test_state_get_set_serialize_round_trip_bit_exact(native, reference, fmi, params):
    u, _ = reference
    inst = Inst(native[fmi], params=params).initialise()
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
def test_corrupted_serialized_state_is_refused_and_the_instance_is_unchanged(native, reference, fmi):
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    inst = Inst(native[fmi]).initialise()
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
def test_an_image_of_the_layout_before_gyro_bias_is_refused(native, reference, fmi):
    """An image carries FA_NV (the number of variables): one of the 61-variable FMU (before
    gyro_bias_* and FMQ's low-pass parameters were appended) is refused as made by another version,
    and the instance carries on unchanged."""
    import struct
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    inst = Inst(native[fmi]).initialise()
    try:
        run(inst, u, 0, 40)
        s = _get_state(inst)
        blob = bytearray(_serialize(inst, s))
        assert blob[:8] == b"FAHRSFMU" and struct.unpack_from("<I", blob, 16)[0] == len(native_fmu.variables()) == 71
        ref = run(inst, u, 40, 80)
        _set_state(inst, s)
        struct.pack_into("<I", blob, 16, 61)
        n = len(inst.messages)
        with pytest.raises(FMICallException) as e:
            _deserialize(inst, bytes(blob))
        assert e.value.status == 3
        assert any("refused an invalid FMU state" in m and "another version of the FMU" in m
                   for _, m in inst.messages[n:]), inst.messages[n:]
        assert run(inst, u, 40, 80).tobytes() == ref.tobytes()
        _free_state(inst, s)
    finally:
        inst.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_gyro_bias_comes_back_with_the_fmu_state(native, biased, fmi):
    """FMQ's gyro-bias outputs after setting a state (or its serialized image) are those at the
    time it was taken, and the run goes on bit for bit."""
    u = biased[:600]
    inst = Inst(native[fmi], params={"method": 6}).initialise()
    try:
        run(inst, u, 0, 300)
        at = _gyro_bias(inst)
        s = _get_state(inst)
        first, gb1 = _run_with_gyro_bias(inst, u, 300)
        blob = _serialize(inst, s)
        _free_state(inst, s)
        s2 = _deserialize(inst, blob)
        _set_state(inst, s2)
        assert _gyro_bias(inst) == at and any(at)
        again, gb2 = _run_with_gyro_bias(inst, u, 300)
        assert again.tobytes() == first.tobytes() and gb2.tobytes() == gb1.tobytes()
        _free_state(inst, s2)
    finally:
        inst.close()

@pytest.mark.parametrize("fmi", [2, 3])
def test_instances_are_independent_and_reset_works(native, reference, fmi):
    u, ref = reference
    a, b = Inst(native[fmi], "a").initialise(), Inst(native[fmi], "b", {"bias_compensation": False}).initialise()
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
def test_tunable_change_and_refusal(native, reference, fmi):
    """A tunable parameter set between steps applies from the next step; an invalid one is refused
    when it is set (Error, an error message naming it), the old value kept and read back."""
    from fmpy.fmi1 import FMICallException
    u, ref = reference
    inst = Inst(native[fmi]).initialise()
    get = inst.fmu.getReal if fmi == 2 else inst.fmu.getFloat64
    try:
        first = run(inst, u, 0, 100)
        assert first.tobytes() == ref["bias"][:100].tobytes()
        n = len(inst.messages)
        with pytest.raises(FMICallException) as e:
            inst.set("q_yaw", -1.0)
        assert e.value.status == 3
        assert any("q_yaw" in m and "refused" in m for st, m in inst.messages[n:] if st == 3)
        assert get([inst.vars["q_yaw"].valueReference]) == [1e-6]
        assert run(inst, u, 100, 200).tobytes() == ref["bias"][100:200].tobytes()   # refused: unchanged
        inst.set("q_yaw", 1e-6)
        assert run(inst, u, 200, N).tobytes() == ref["bias"][200:].tobytes()
    finally:
        inst.close()


@pytest.mark.parametrize("method,name,bad", [(2, "r_yaw", 0.0), (3, "cf_tau", 0.0), (5, "r_pitch", 0.0)])
def test_a_tunable_refused_by_the_method_keeps_the_running_parameters(native, reference, method, name, bad):
    """A value the method refuses (a zero variance or time constant) is refused when it is set
    (Error, the message naming the FMU variable); the filter goes on with its old parameters, bit
    for bit."""
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    alone = Inst(native[2], "alone", {"method": method}).initialise()
    inst = Inst(native[2], "tuned", {"method": method}).initialise()
    try:
        want = run(alone, u)
        first = run(inst, u, 0, 100)
        with pytest.raises(FMICallException) as e:
            inst.set(name, bad)
        assert e.value.status == 3
        rest = run(inst, u, 100, N)
        assert np.vstack([first, rest]).tobytes() == want.tobytes()
        assert any(st == 3 and f"parameter {name}: refused" in m for st, m in inst.messages), inst.messages
    finally:
        alone.close()
        inst.close()


def test_stale_episode_logged_when_it_starts_and_when_it_ends(native, reference):
    """A frozen magnetometer on the tumble: MAG_STALE in status, one warning as the episode starts
    and one event as it ends, with their times."""
    u, _ = reference
    inst = Inst(native[2]).initialise()
    bad = u.copy()
    bad[100:160, 6:9] = bad[100, 6:9]                 # frozen for 0.6 s while the body tumbles
    try:
        out = run(inst, bad)
        assert np.isfinite(out).all()
        assert (out[100:160, 13].astype(int) & 524288).any()
        msgs = [m for _, m in inst.messages]
        starts = [m for m in msgs if "MAG_STALE (magnetometer stale" in m]
        ends = [m for m in msgs if "MAG_STALE ended" in m]
        assert len(starts) == 1 and len(ends) == 1, msgs
        assert 1.25 <= float(starts[0].split("t=")[1].split(" s")[0]) < 1.6, starts
        assert 1.6 <= float(ends[0].split("t=")[1].split(" s")[0]) < 1.7, ends
    finally:
        inst.close()


def test_bad_inputs_logged_per_episode_rate_limited_and_counted(native, biased):
    """A NaN gyro in five episodes: logged when each starts and ends, with its time; flicker
    within 1 s is one episode; a second start within 10 s of a logged one is counted, not logged,
    and the next logged start says so; terminate gives the samples and episodes."""
    x = biased.copy()                                  # 40 s of clean tumbling
    for a, b in [(2.0, 2.3), (2.5, 2.6), (5.0, 5.5), (20.0, 20.2), (30.0, 30.1)]:
        x[int(round(a / H)):int(round(b / H)), 0] = np.nan
    inst = Inst(native[2]).initialise()
    try:
        out = run(inst, x)
        assert np.isfinite(out).all()
        starts = [m for _, m in inst.messages if m.startswith("t=") and "GYRO_INVALID (" in m]
        ends = [m for _, m in inst.messages if "GYRO_INVALID ended" in m]
        assert [m.split(" s:")[0] for m in starts] == ["t=2", "t=20", "t=30"], starts
        assert "1 shorter episode since t=2 s not logged" in starts[1], starts
        assert [m.split(" s:")[0] for m in ends] == ["t=2.6", "t=20.2", "t=30.1"], ends
        inst.fmu.terminate()
        assert any(m.startswith("GYRO_INVALID: 120 samples in 4 episodes") for _, m in inst.messages), inst.messages
    finally:
        inst.fmu.freeInstance()


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_magnetometer_in_gauss_is_logged_with_its_likely_cause(native, biased, fmi):
    """The field 100 times small (Gauss): IMPLAUSIBLE from 2 s on and one warning naming Gauss."""
    x = biased[:400].copy()
    x[:, 6:9] /= 100.0
    inst = Inst(native[fmi], params={"method": 6}).initialise()
    try:
        out = run(inst, x)
        st = out[:, 13].astype(int)
        assert not (st[:199] & 4194304).any() and (st[205:] & 4194304).all()
        warn = [m for lv, m in inst.messages if lv == 1 and "IMPLAUSIBLE" in m]
        assert len(warn) == 1 and "Gauss" in warn[0], inst.messages
    finally:
        inst.close()


def test_nothing_logged_for_fmqs_start_up(native, biased):
    """FMQ on 40 s of clean tumbling with a 0.6-1.1 °/s gyro bias: its start-up disturbances
    (the field norm while the hard iron is learnt) are not logged; an input fault later is."""
    x = biased.copy()
    x[3000:3010, 6:9] = np.nan
    inst = Inst(native[2], params={"method": 6}).initialise()
    try:
        out = run(inst, x)
        warn = [m for st, m in inst.messages if st == 1]
        assert warn == [w for w in warn if "MAG_INVALID" in w] and len(warn) == 1, warn
    finally:
        inst.close()


# ------------------------------------------------------------------ rebuilt from sources/
@pytest.mark.parametrize("fmi", [2, 3])
def test_rebuilt_from_sources_gives_the_same_outputs(native, reference, fmi, tmp_path):
    if shutil.which("cmake") is None and not (pathlib.Path(sys.executable).parent / "cmake").exists():
        pytest.skip("no cmake: fmpy's builder needs it")
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive
    u, ref = reference
    unzip = tmp_path / "unzip"
    with zipfile.ZipFile(native[fmi]) as z:
        z.extractall(unzip)
    shutil.rmtree(unzip / "binaries")
    env_path = os.environ.get("PATH", "")
    os.environ["PATH"] = str(pathlib.Path(sys.executable).parent) + os.pathsep + env_path
    try:
        (tmp_path / "build").mkdir()
        build_platform_binary(unzip, tmp_path / "build")
    finally:
        os.environ["PATH"] = env_path
    rebuilt = tmp_path / native[fmi].name
    create_zip_archive(str(rebuilt), str(unzip))
    inst = Inst(rebuilt).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    assert got.tobytes() == ref["bias"].tobytes()


# ------------------------------------------------------------------ C host, valgrind
HOST = pathlib.Path(__file__).parent / "chost" / "fmi_host.c"


def test_c_host_under_valgrind(native, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    from fmpy import read_model_description
    exe = tmp_path / "fmi_host"
    subprocess.run([CC, "-O1", "-g", "-Wall", "-o", str(exe), str(HOST), "-ldl"], check=True)
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(native[2]) as z:
        z.extractall(unzip)
    md = read_model_description(str(native[2]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = INPUTS + ["roll", "pitch", "yaw", "status"]
    so = unzip / "binaries" / "linux64" / SO
    out = subprocess.run(["valgrind", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite",
                          str(exe), str(so), str(unzip), md.guid, "300", *[str(vr[n]) for n in names]],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    roll, pitch, yaw, status = out.stdout.split()
    assert int(status) == 0 and all(math.isfinite(float.fromhex(v)) for v in (roll, pitch, yaw))
    assert "ERROR SUMMARY: 0 errors" in out.stderr


# ------------------------------------------------------------------ the win64 binary
def _pe(data: bytes):
    """(machine, PE32+?, exported names, imported DLL names) of a PE image, from its headers."""
    import struct
    off = struct.unpack_from("<I", data, 0x3C)[0]
    assert data[:2] == b"MZ" and data[off:off + 4] == b"PE\0\0", "not a PE image"
    machine, nsec = struct.unpack_from("<HH", data, off + 4)
    opt_size = struct.unpack_from("<H", data, off + 20)[0]
    opt = off + 24
    magic = struct.unpack_from("<H", data, opt)[0]
    dirs = opt + (112 if magic == 0x20B else 96)
    sections = []
    for k in range(nsec):
        s = opt + opt_size + 40 * k
        vsize, va, rsize, raw = struct.unpack_from("<IIII", data, s + 8)
        sections.append((va, max(vsize, rsize), raw))

    def at(rva):
        for va, size, raw in sections:
            if va <= rva < va + size:
                return raw + rva - va
        raise ValueError(f"RVA {rva:#x} in no section")

    def cstr(rva):
        p = at(rva)
        return data[p:data.index(b"\0", p)].decode()

    exp_rva, imp_rva = struct.unpack_from("<I", data, dirs)[0], struct.unpack_from("<I", data, dirs + 8)[0]
    exports = []
    if exp_rva:
        e = at(exp_rva)
        n, names = struct.unpack_from("<I", data, e + 24)[0], struct.unpack_from("<I", data, e + 32)[0]
        exports = [cstr(struct.unpack_from("<I", data, at(names) + 4 * i)[0]) for i in range(n)]
    imports = []
    p = at(imp_rva) if imp_rva else None
    while p is not None:
        desc = struct.unpack_from("<IIIII", data, p)
        if not any(desc):
            break
        imports.append(cstr(desc[3]))
        p += 20
    return machine, magic == 0x20B, exports, imports


FMI2_FUNCTIONS = ["fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
                  "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
                  "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
                  "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
                  "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
                  "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
                  "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
                  "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                  "fmi2GetBooleanStatus", "fmi2GetStringStatus"]


@pytest.mark.parametrize("fmi", [2, 3])
def test_win64_binary_is_pe32plus_exporting_fmi_and_importing_only_the_c_runtime(native, fmi):
    """binaries/win64/AttitudeEstimator.dll (FMI 3.0: x86_64-windows), cross-compiled where
    Debian's mingw-w64 is installed: a PE32+ x86-64 DLL that exports the FMI functions (only
    those) and imports nothing but KERNEL32, msvcrt or api-ms-win-crt (no Python)."""
    plat = "win64" if fmi == 2 else "x86_64-windows"
    with zipfile.ZipFile(native[fmi]) as z:
        name = f"binaries/{plat}/{native_fmu.MODEL}.dll"
        if name not in z.namelist():
            assert shutil.which("x86_64-w64-mingw32-gcc") is None, "mingw-w64 is installed but no win64 binary"
            pytest.skip("x86_64-w64-mingw32-gcc is not installed (Debian: apt-get install mingw-w64): "
                        "no win64 binary was built")
        data = z.read(name)
    machine, pe32plus, exports, imports = _pe(data)
    assert machine == 0x8664 and pe32plus
    if fmi == 2:
        assert sorted(exports) == sorted(FMI2_FUNCTIONS)
    else:
        for f in ("fmi3InstantiateCoSimulation", "fmi3DoStep", "fmi3FreeInstance", "fmi3GetFloat64",
                  "fmi3SetFloat64", "fmi3SerializeFMUState", "fmi3DeserializeFMUState", "fmi3Reset"):
            assert f in exports, f
        assert all(e.startswith("fmi3") for e in exports), exports
    for dll in imports:
        assert dll.lower() in ("kernel32.dll", "msvcrt.dll") or dll.lower().startswith("api-ms-win-crt-"), imports
    assert not any("python" in d.lower() for d in imports)
