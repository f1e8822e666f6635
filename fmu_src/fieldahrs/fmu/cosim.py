"""A small fixed-step co-simulation master for the two FMUs (fmpy ``FMU2Slave`` based).

``UUVSensors -> AttitudeEstimator``: every macro step the master reads the sensor FMU's
outputs, writes them to the estimator's inputs of the same names, and advances both FMUs by
the step (a Jacobi scheme).  The row recorded at time t_k holds the sensor outputs at t_k and
the estimator's outputs after it has processed that sample.

Values are exchanged through preallocated ctypes arrays handed straight from ``fmi2GetReal``
of one FMU to ``fmi2SetReal`` of the other (no per-step Python lists).

Real-time mode (``realtime=True``) paces every macro step to the wall clock, as a HIL bench
does, and reports overruns (steps that finished after their deadline) and the jitter of the
step start times.

Note: fmpy's ``simulate_fmu`` ignores ``step_size`` for co-simulation; pass
``output_interval`` there.  This driver takes ``step`` directly.
"""
from __future__ import annotations

import csv
import pathlib
import shutil
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Fmu", "CoSimulation", "CoSimResult", "SETTINGS", "CONNECTED", "ESTIMATOR_OUTPUTS", "SENSOR_OUTPUTS",
           "estimator_fmu", "NATIVE_ESTIMATOR"]

_AX = "xyz"
#: names connected sensor output -> estimator input
CONNECTED = tuple(f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in _AX)
SENSOR_OUTPUTS = CONNECTED + ("dvl_u", "dvl_v", "dvl_w", "true_roll", "true_pitch", "true_yaw",
                              "pos_north", "pos_east", "pos_down")
ESTIMATOR_OUTPUTS = ("roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y",
                     "mag_bias_z", "roll_std", "pitch_std", "yaw_std")

#: the estimator FMU (native C, FMI 2.0; its FMI 3.0 twin ``AttitudeEstimator_fmi3.fmu``): all six methods
NATIVE_ESTIMATOR = "AttitudeEstimator.fmu"


def estimator_fmu(models="models", params=None) -> pathlib.Path:
    """The estimator FMU of folder ``models``: the native ``AttitudeEstimator.fmu``, which runs
    every method (``params`` is accepted for the callers that passed it when a pythonfmu fallback
    existed; it does not change the choice).  FileNotFoundError when it was not built
    (``python build_fmu.py`` needs a C compiler)."""
    native = pathlib.Path(models) / NATIVE_ESTIMATOR
    if not native.exists():
        raise FileNotFoundError(f"{native} not found: build it with `python build_fmu.py` (needs a C compiler)")
    return native


class Fmu:
    """One FMU instance with access by variable name.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.
    instance_name : str
    start_values : dict, optional
        Parameter values set before initialisation (Real, Integer, Boolean or String).
    log : list, optional
        Messages the FMU logs are appended here as ``(status, message)``.
    """

    def __init__(self, path, instance_name="fmu", start_values=None, log=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        self.path = pathlib.Path(path)
        if not self.path.exists():
            raise FileNotFoundError(f"{self.path} not found (build it with: python build_fmu.py)")
        self.md = read_model_description(str(self.path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(str(self.path))
        self.messages = [] if log is None else log

        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                               fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)

        def logger(component, instance, status, category, message):
            self.messages.append((int(status), message.decode(errors="replace") if isinstance(message, bytes)
                                  else str(message)))
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cb.stepFinished = fmi2StepFinishedTYPE()
        self._callbacks = cb   # keep the ctypes callbacks alive as long as the instance
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(loggingOn=True, callbacks=cb)
        self.fmu.setupExperiment(startTime=0.0)
        self.set(start_values or {})

    def vr(self, names):
        missing = [n for n in names if n not in self.vars]
        if missing:
            raise KeyError(f"{self.path.name} has no variable(s) {', '.join(missing)}")
        return [self.vars[n].valueReference for n in names]

    def set(self, values: dict):
        for name, value in values.items():
            v = self.vars.get(name)
            if v is None:
                raise KeyError(f"{self.path.name} has no variable {name!r}")
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                self.fmu.setString([v.valueReference], [str(value)])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type in ("Integer", "Enumeration"):
            return self.fmu.getInteger([v.valueReference])[0]
        if v.type == "Boolean":
            return bool(self.fmu.getBoolean([v.valueReference])[0])
        return self.fmu.getString([v.valueReference])[0]

    def initialise(self):
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.unzipdir, ignore_errors=True)


class _RealPort:
    """Preallocated ctypes arrays for one fmi2GetReal/fmi2SetReal of a fixed variable list."""

    def __init__(self, fmu: Fmu, names):
        from fmpy.fmi2 import fmi2Real, fmi2ValueReference
        self.fmu = fmu.fmu
        self.n = len(names)
        self.vr = (fmi2ValueReference * self.n)(*fmu.vr(names))
        self.values = (fmi2Real * self.n)()

    def get(self):
        self.fmu.fmi2GetReal(self.fmu.component, self.vr, self.n, self.values)
        return self.values

    def set(self, values):
        self.fmu.fmi2SetReal(self.fmu.component, self.vr, self.n, values)


#: the parameters of each FMU a result records in :attr:`CoSimResult.settings` (those it has)
SETTINGS = {"estimator": ("method", "bias_compensation"),
            "sensors": ("scenario", "seed", "sensor_preset", "dvl_preset")}


def _settings(sensors: Fmu, estimator: Fmu) -> dict:
    """The values of :data:`SETTINGS` the two initialised FMUs run with (their start values where
    the caller set none); Strings as str."""
    got = {}
    for fmu, names in ((estimator, SETTINGS["estimator"]), (sensors, SETTINGS["sensors"])):
        for n in names:
            if n in fmu.vars:
                v = fmu.get(n)
                got[n] = v.decode(errors="replace") if isinstance(v, bytes) else v
    return got


@dataclass
class CoSimResult:
    data: np.ndarray                 #: structured array: time, sensor outputs, estimator outputs, status
    step: float
    wall_time: float                 #: s
    realtime: dict | None = None     #: real-time report
    messages: list = field(default_factory=list)
    #: what was run: the estimator's ``method`` and ``bias_compensation``, the sensor FMU's
    #: ``scenario``, ``seed``, ``sensor_preset``, ``dvl_preset`` (:data:`SETTINGS`)
    settings: dict = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(len(self.data) * self.step / self.wall_time) if self.wall_time > 0 else float("inf")

    def to_csv(self, path, every: int = 1):
        """Write the rows (every ``every``-th macro step, from the first; default all) as CSV:
        a header of the field names, floats as ``repr`` (they read back to the same double), the
        time rounded to 1e-9 s (the macro step's multiples, without 0.30000000000000004)."""
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ValueError(f"every must be a positive integer (every n-th macro step), got {every!r}")
        names = self.data.dtype.names
        rows = self.data[::int(every)]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            fmt = [(lambda v: repr(round(v, 9))) if n == "time" else repr for n in names]
            for row in rows.tolist():
                w.writerow([f(v) for f, v in zip(fmt, row)])
        return path

    def euler(self):
        d = self.data
        return np.column_stack([d["roll"], d["pitch"], d["yaw"]])

    def true_euler(self):
        d = self.data
        return np.column_stack([d["true_roll"], d["true_pitch"], d["true_yaw"]])

    def _skipped(self, skip: float) -> int:
        """Rows left out of the statistics: the first ``skip`` seconds, at most half of the run."""
        return min(int(round(skip / self.step)), len(self.data) // 2)

    def stats(self, skip: float = 10.0) -> dict:
        """The paper's Table 3 statistics (degrees) of estimated vs true attitude, leaving out the
        first ``skip`` seconds (at most half of the run)."""
        from ..metrics import euler_errors, paper_stats
        return paper_stats(np.degrees(euler_errors(self.euler(), self.true_euler()))[self._skipped(skip):])

    def dead_reckoning(self):
        """Dead-reckoned end point and its distance to the origin (Table 4)."""
        from ..sim.navigation import dead_reckon, end_point_error
        d = self.data
        dvl = np.column_stack([d["dvl_u"], d["dvl_v"], d["dvl_w"]])
        dvl[~d["dvl_valid"]] = np.nan
        return end_point_error(dead_reckon(self.euler(), dvl, self.step))

    def describe(self) -> str:
        """The run in words from :attr:`settings`, e.g. ``FM, bias compensation on, exp1_circle,
        sensors 3dm_gx3_25 + navquest600_micro, seed 0`` (what is not recorded is left out)."""
        from .native_fmu import METHOD_NAMES
        s = self.settings
        words = []
        if "method" in s:
            words.append(METHOD_NAMES.get(int(s["method"]), f"method {s['method']}"))
        if "bias_compensation" in s:
            words.append(f"bias compensation {'on' if s['bias_compensation'] else 'off'}")
        if "scenario" in s:
            words.append(str(s["scenario"]))
        sensors = [str(s[k]) for k in ("sensor_preset", "dvl_preset") if k in s]
        if sensors:
            words.append("sensors " + " + ".join(sensors))
        if "seed" in s:
            words.append(f"seed {s['seed']}")
        return ", ".join(words)

    def report(self, skip: float = 10.0) -> str:
        s = self.stats(skip)
        lines = [self.describe()] if self.settings else []
        lines.append(f"{'':<5} {'Mn':>9} {'MnA':>9} {'Std':>9} {'PtP':>9}   (deg, estimate - truth, first "
                     f"{self._skipped(skip) * self.step:g} s skipped)")
        for i, a in enumerate(("roll", "pitch", "yaw")):
            lines.append(f"{a:<5} " + " ".join(f"{s[k][i]:>9.4f}" for k in ("Mn", "MnA", "Std", "PtP")))
        end, dist = self.dead_reckoning()
        lines.append(f"dead-reckoned end point (N, E, D) = ({end[0]:.4f}, {end[1]:.4f}, {end[2]:.4f}) m, "
                     f"distance to the origin {dist:.4f} m")
        lines.append(f"{len(self.data)} macro steps of {self.step:g} s in {self.wall_time:.2f} s wall time: "
                     f"{self.real_time_factor:.0f}x real time")
        if self.realtime:
            r = self.realtime
            lines.append(f"real-time mode x{r['speed']:g}: {r['overruns']} overruns of {r['steps']} steps, "
                         f"start jitter std {r['jitter_std_us']:.1f} us, max lateness {r['max_late_us']:.1f} us")
        return "\n".join(lines)

    def plot(self, path, skip: float = 10.0):
        """True vs estimated yaw and the yaw error (like the paper's Figure 4), saved as PNG.

        The yaw lines break where the angle wraps at ±180° (no vertical strokes across the
        panel); the truth is drawn wide and light under the thin estimate; the first ``skip``
        seconds, which :meth:`stats` leaves out, are shaded in the error panel, whose vertical
        range is that of the rest (the start's transient may run off it).  The title names the
        method and settings (:meth:`describe`)."""
        from ..metrics import euler_errors
        from ..studies.plotting import break_wraps, pyplot, save
        plt = pyplot()
        d = self.data
        t = d["time"]
        err = np.degrees(euler_errors(self.euler(), self.true_euler()))[:, 2]
        k0 = self._skipped(skip)
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, height_ratios=(3, 2))
        fig.suptitle(f"{self.describe() or 'AttitudeEstimator FMU'}\n"
                     "AttitudeEstimator FMU co-simulated with the UUVSensors FMU", fontsize=10)
        above = dict(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, frameon=False, fontsize=9,
                     borderaxespad=0.2)                     # over the panel: the lines can be anywhere in it
        yaw = self.stats(skip)
        rest = np.abs(err[k0:])
        rest = rest[np.isfinite(rest)]
        top = max(1.15 * float(rest.max()), 0.5) if rest.size else 1.0
        clipped = k0 and np.nanmax(np.abs(err[:k0])) > top
        for ax in (a1, a2):
            if k0:
                ax.axvspan(t[0], t[k0], color="0.5", alpha=0.15, lw=0,
                           label=f"first {t[k0]:g} s: not in statistics" + (" (off scale)" if clipped else "")
                           if ax is a2 else None)
            ax.grid(True, alpha=0.4)
        a1.plot(*break_wraps(t, np.degrees(d["true_yaw"])), lw=3.5, color="tab:blue", alpha=0.45,
                solid_capstyle="butt", label="true", zorder=2)
        a1.plot(*break_wraps(t, np.degrees(d["yaw"])), lw=0.9, color="tab:red", label="estimated", zorder=3)
        a1.set_ylim(-190, 190)
        a1.set_yticks(range(-180, 181, 90))
        a1.set_ylabel("yaw (deg)")
        a1.legend(**above)
        a2.axhline(0.0, color="0.4", lw=0.6)
        a2.plot(t, err, lw=0.8, color="tab:red",
                label=f"estimate - truth: MnA {yaw['MnA'][2]:.2f}, Std {yaw['Std'][2]:.2f}, PtP {yaw['PtP'][2]:.2f} deg")
        a2.set_ylim(-top, top)
        a2.set_ylabel("yaw error (deg)")
        a2.set_xlabel("time (s)")
        a2.set_xlim(t[0], t[-1])
        a2.legend(**above)
        return save(fig, path, dpi=120)


class CoSimulation:
    """UUVSensors -> AttitudeEstimator at a fixed step.

    Parameters
    ----------
    sensors : path
        The sensor FMU (default ``models/UUVSensors.fmu``).
    estimator : path
        The estimator FMU, or a folder (default ``models``) from which :func:`estimator_fmu`
        takes the native ``AttitudeEstimator.fmu`` (the one used: :attr:`estimator_path`).
    sensor_params, estimator_params : dict
        Parameter values by name.
    step : float
        Macro step, s (one filter iteration per step).
    """

    def __init__(self, sensors="models/UUVSensors.fmu", estimator="models",
                 sensor_params=None, estimator_params=None, step=0.01):
        step = float(step)
        if not step > 0 or step != step:
            raise ValueError(f"step must be positive, got {step}")
        self.step = step
        self.messages = []
        if pathlib.Path(estimator).is_dir():
            estimator = estimator_fmu(estimator, estimator_params)
        self.estimator_path = pathlib.Path(estimator)
        self.sensors = Fmu(sensors, "sensors", sensor_params, self.messages)
        try:
            self.estimator = Fmu(estimator, "estimator", estimator_params, self.messages)
        except Exception:
            self.sensors.close()
            raise

    def run(self, stop_time=None, realtime=False, speed=1.0) -> CoSimResult:
        """Simulate from 0 to ``stop_time`` (default: the sensor FMU's DefaultExperiment)."""
        from fmpy.fmi2 import fmi2Integer, fmi2ValueReference
        if stop_time is None:
            stop_time = float(self.sensors.md.defaultExperiment.stopTime)
        n = int(round(float(stop_time) / self.step))
        if n < 1:
            raise ValueError(f"stop_time {stop_time} is shorter than one step of {self.step}")
        try:
            self.sensors.initialise()
            self.estimator.initialise()
        except Exception as e:
            msgs = "; ".join(m for _, m in self.messages)
            self.close()
            raise RuntimeError(f"initialisation failed: {msgs or e}") from e
        errors = [m for st, m in self.messages if st >= 3]   # fmi2Error: a refused parameter
        if errors:
            self.close()
            raise RuntimeError("initialisation failed: " + "; ".join(errors))
        settings = _settings(self.sensors, self.estimator)
        s_out = _RealPort(self.sensors, SENSOR_OUTPUTS)    # CONNECTED are its first entries
        e_in = _RealPort(self.estimator, CONNECTED)
        e_out = _RealPort(self.estimator, ESTIMATOR_OUTPUTS)
        s_view = np.ctypeslib.as_array(s_out.values)      # numpy views of the ctypes buffers
        e_view = np.ctypeslib.as_array(e_out.values)
        st_vr = (fmi2ValueReference * 1)(self.estimator.vars["status"].valueReference)
        st_val = (fmi2Integer * 1)()
        dv_vr = (fmi2ValueReference * 1)(self.sensors.vars["dvl_valid"].valueReference)
        from fmpy.fmi2 import fmi2Boolean
        dv_val = (fmi2Boolean * 1)()
        sf, ef = self.sensors.fmu, self.estimator.fmu
        s_rec = np.empty((n, len(SENSOR_OUTPUTS)))
        e_rec = np.empty((n, len(ESTIMATOR_OUTPUTS)))
        status = np.empty(n, dtype=np.int32)
        dvl_ok = np.empty(n, dtype=bool)
        h = self.step
        pace = realtime
        lateness = np.zeros(n) if pace else None
        overruns = 0
        t_wall0 = time.perf_counter()
        for k in range(n):
            t = k * h
            if pace:
                target = t_wall0 + t / speed
                now = time.perf_counter()
                if now < target:
                    if target - now > 2e-3:
                        time.sleep(target - now - 1e-3)
                    while time.perf_counter() < target:
                        pass
                lateness[k] = time.perf_counter() - target
            s_out.get()
            s_rec[k] = s_view
            sf.fmi2GetBoolean(sf.component, dv_vr, 1, dv_val)
            dvl_ok[k] = dv_val[0]
            e_in.set(s_out.values)          # the first len(CONNECTED) values: name-to-name wiring
            sf.fmi2DoStep(sf.component, t, h, 1)
            ef.fmi2DoStep(ef.component, t, h, 1)
            e_out.get()
            e_rec[k] = e_view
            ef.fmi2GetInteger(ef.component, st_vr, 1, st_val)
            status[k] = st_val[0]
            if pace and time.perf_counter() > t_wall0 + (t + h) / speed:
                overruns += 1
        wall = time.perf_counter() - t_wall0
        names = ["time", *SENSOR_OUTPUTS, "dvl_valid", *ESTIMATOR_OUTPUTS, "status"]
        dtype = [(nm, np.float64) for nm in names]
        dtype[len(SENSOR_OUTPUTS) + 1] = ("dvl_valid", np.bool_)
        dtype[-1] = ("status", np.int32)
        data = np.empty(n, dtype=dtype)
        data["time"] = np.arange(n) * h
        for i, nm in enumerate(SENSOR_OUTPUTS):
            data[nm] = s_rec[:, i]
        data["dvl_valid"] = dvl_ok
        for i, nm in enumerate(ESTIMATOR_OUTPUTS):
            data[nm] = e_rec[:, i]
        data["status"] = status
        rt = None
        if pace:
            rt = {"speed": float(speed), "steps": n, "overruns": int(overruns),
                  "jitter_std_us": float(np.std(lateness) * 1e6), "max_late_us": float(np.max(lateness) * 1e6)}
        self.close()
        return CoSimResult(data, h, wall, rt, list(self.messages), settings)

    def close(self):
        for f in ("sensors", "estimator"):
            fmu = getattr(self, f, None)
            if fmu is not None:
                try:
                    fmu.close()
                except Exception:
                    pass
                setattr(self, f, None)
