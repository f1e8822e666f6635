"""Shared by the native estimator FMU tests (test_native_fmu*.py): the step and the variables, the
library runs of the equality tests (CASES, REFERENCE: conftest's session fixture ``reference``),
one FMU instance through fmpy (Inst, run), the gyro-bias outputs, and fa_fm_params's settings
(also test_native_filters.py)."""
import ctypes

import numpy as np

from fieldahrs.fmu import native_fmu

H = 0.01
N = 400
INPUTS = [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"]
OUTPUTS = ["roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y", "mag_bias_z",
           "roll_std", "pitch_std", "yaw_std"]
CC = native_fmu.find_cc()


def fill_common_settings(b, kw):
    """The settings every method's C settings struct shares (``b``: fa_fm_settings or a
    fa_*_settings' ``base``), from an estimator's keywords ``kw``: ranges, gravity, acc_tol, dt_max,
    the gates and the bias filter's."""
    b.gravity, b.acc_tol, b.dt_max = kw["gravity"], kw["acc_tol"], kw["dt_max"]
    b.ranges[:] = (kw["gyro_range"], kw["acc_range"], kw["mag_range"])
    f = kw["bias_filter"]
    b.bias_q_field, b.bias_q_bias, b.bias_r, b.bias_std0 = f["q_field"], f["q_bias"], f["r"], f["bias_std0"]
    b.bias0[:] = f["bias0"]
    b.gate_alpha = 0.0 if kw["gate"] is False else kw["gate"]
    b.gate_timeout, b.gate_sync = kw["gate_timeout"], kw["gate_sync"]


def params_library(directory):
    """fieldahrs_params.c compiled alone into ``directory`` and loaded (ctypes); skips without a
    compiler.  The caller declares the functions it calls."""
    import subprocess
    import pytest
    if CC is None:
        pytest.skip("no C compiler")
    so = directory / "libfaparams.so"
    subprocess.run([CC, *native_fmu.CFLAGS, "-fvisibility=default", "-shared", "-I", str(native_fmu.KERNEL_DIR),
                    "-o", str(so), str(native_fmu.KERNEL_DIR / "fieldahrs_params.c"), "-lm"], check=True)
    return ctypes.CDLL(str(so))
SO = native_fmu.MODEL + ".so"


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


# ------------------------------------------------------------------ gyro bias
GYRO_BIAS = ["gyro_bias_x", "gyro_bias_y", "gyro_bias_z"]
#: the true gyro bias of the biased run, rad/s (0.6-1.1 deg/s, as test_fmq's)
TRUE_GYRO_BIAS = np.array([0.01, -0.02, 0.015])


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


# ------------------------------------------------------------------ fa_fm_params
class _Settings(ctypes.Structure):
    _fields_ = [("mag_ref", ctypes.c_double * 3), ("bias_compensation", ctypes.c_int),
                ("horizontal_mag", ctypes.c_int), ("Q", ctypes.c_double * 3), ("q_no_gyro", ctypes.c_double),
                ("P0", ctypes.c_double * 3), ("r_acc", ctypes.c_double), ("r_mag", ctypes.c_double),
                ("gravity", ctypes.c_double), ("acc_tol", ctypes.c_double), ("dt_max", ctypes.c_double),
                ("ranges", ctypes.c_double * 3), ("bias_q_field", ctypes.c_double), ("bias_q_bias", ctypes.c_double),
                ("bias_r", ctypes.c_double), ("bias_std0", ctypes.c_double), ("bias0", ctypes.c_double * 3),
                ("gate_alpha", ctypes.c_double), ("gate_timeout", ctypes.c_double), ("gate_sync", ctypes.c_double),
                ("stale_time", ctypes.c_double), ("stale_angle", ctypes.c_double)]
