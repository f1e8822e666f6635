"""UUVSensors FMU: simulated vehicle motion, AHRS and DVL from the fieldahrs core.

The whole scenario is simulated at initialisation (deterministic for the seed); each doStep
then outputs the sample at the end of the step (zero-order hold: no interpolation between
samples).  The outputs carry the estimator's input names, so a name-to-name connection wires
the two FMUs.  See README.md beside this file.
"""
import numpy as np

from fieldahrs.fmu.fmi import Fmi2Slave, Fmi2Status
from fieldahrs.sim.sensors import DVL_PRESETS, IMU_PRESETS, POOL_FIELDS, SensorConfig, simulate
from fieldahrs.sim.vehicle import SCENARIOS, from_csv, scenario as make_scenario
from pythonfmu import DefaultExperiment

_AXES = "xyz"
_DEFAULT = SensorConfig()
_NOISE = ("gyro_noise_density", "gyro_bias_instability", "gyro_turn_on_bias", "acc_noise_density",
          "acc_turn_on_bias", "mag_noise_density")
_NOISE_UNITS = {"gyro_noise_density": "rad/s/sqrt(Hz)", "gyro_bias_instability": "rad/s", "gyro_turn_on_bias": "rad/s",
                "acc_noise_density": "m/s2/sqrt(Hz)", "acc_turn_on_bias": "m/s2", "mag_noise_density": "uT/sqrt(Hz)"}
#: output order of the per-sample table
_OUT = ([f"gyro_{a}" for a in _AXES] + [f"acc_{a}" for a in _AXES] + [f"mag_{a}" for a in _AXES]
        + ["dvl_u", "dvl_v", "dvl_w", "true_roll", "true_pitch", "true_yaw", "pos_north", "pos_east", "pos_down"])


class UUVSensors(Fmi2Slave):
    author = "fieldahrs"
    description = ("Simulated underwater vehicle in the test tanks of Ko et al. (Sensors 2019): kinematic "
                   "motion, MEMS AHRS (gyro, accelerometer, magnetometer with hard and soft iron) and DVL")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2060.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._table = None
        self._k = 0
        for a in _AXES:
            self.add_output(f"gyro_{a}", f"gyro: angular rate about body {a}", "rad/s")
        for a in _AXES:
            self.add_output(f"acc_{a}", f"accelerometer: specific force along body {a}", "m/s2")
        for a in _AXES:
            self.add_output(f"mag_{a}", f"magnetometer: raw field along body {a}", "uT")
        for c, a in zip("uvw", _AXES):
            self.add_output(f"dvl_{c}", f"DVL velocity along body {a} (last valid ping held during dropouts)", "m/s")
        self.add_output("dvl_valid", "false while the DVL is in a dropout (dvl_* then hold the last ping)",
                        kind="Boolean", start=True)
        for n in ("roll", "pitch", "yaw"):
            self.add_output(f"true_{n}", f"true {n} (ZYX Euler, body to NED)", "rad")
        for n in ("north", "east", "down"):
            self.add_output(f"pos_{n}", f"true position, {n}", "m")
        self.add_parameter("scenario", "exp1_circle", "motion: " + ", ".join(SCENARIOS) +
                           ", or csv (read trajectory_file)", kind="String")
        self.add_parameter("trajectory_file", "", "CSV with columns t, roll, pitch, yaw, vn, ve, vd "
                           "(s, rad, m/s) when scenario = csv", kind="String")
        self.add_parameter("sensor_preset", "3dm_gx4_25", "AHRS preset: " + ", ".join(IMU_PRESETS), kind="String")
        self.add_parameter("dvl_preset", "rdi_navigator", "DVL preset: " + ", ".join(DVL_PRESETS) + ", or none",
                           kind="String")
        self.add_parameter("seed", 0, "random seed (same seed, same data)", kind="Integer")
        self.add_parameter("sample_rate", 100.0, "sampling rate of motion and AHRS", "Hz")
        for n, v in zip(("north", "east", "down"), POOL_FIELDS["exp1"]):
            self.add_parameter(f"mag_field_{n}", v, f"true geomagnetic field, {n} (default: the paper's "
                               "experiment-1 pool)", "uT")
        for a, v in zip(_AXES, _DEFAULT.hard_iron):
            self.add_parameter(f"hard_iron_{a}", v, f"vehicle hard-iron bias along body {a}", "uT")
        for i, r in enumerate(_AXES):
            for j, c in enumerate(_AXES):
                self.add_parameter(f"soft_iron_{r}{c}", _DEFAULT.soft_iron[i][j],
                                   f"vehicle soft-iron matrix, row {r}, column {c}")
        for n in _NOISE:
            self.add_parameter(n, -1.0, f"override of the preset's {n.replace('_', ' ')} (negative: preset value)",
                               _NOISE_UNITS[n])
        self.add_parameter("saturate", True, "clip the AHRS outputs at the sensor ranges", kind="Boolean")

    # ------------------------------------------------------------ initialisation
    def initialise_model(self):
        if self.scenario not in SCENARIOS and self.scenario != "csv":
            self.fail("scenario", f"unknown scenario {self.scenario!r}; choose one of "
                      f"{', '.join(SCENARIOS)} or csv")
        if self.sensor_preset not in IMU_PRESETS:
            self.fail("sensor_preset", f"unknown preset {self.sensor_preset!r}; choose one of {', '.join(IMU_PRESETS)}")
        if self.dvl_preset not in DVL_PRESETS and self.dvl_preset != "none":
            self.fail("dvl_preset", f"unknown preset {self.dvl_preset!r}; choose one of {', '.join(DVL_PRESETS)} or none")
        if not isinstance(self.seed, int) or self.seed < 0:
            self.fail("seed", f"must be a non-negative integer, got {self.seed!r}")
        rate = self.check_finite("sample_rate", positive=True)
        mg = tuple(self.check_finite(f"mag_field_{n}") for n in ("north", "east", "down"))
        hi = tuple(self.check_finite(f"hard_iron_{a}") for a in _AXES)
        si = tuple(tuple(self.check_finite(f"soft_iron_{r}{c}") for c in _AXES) for r in _AXES)
        overrides = {"rate": rate}
        for n in _NOISE:
            v = self.check_finite(n)
            if v >= 0:
                overrides[n] = v
        cfg = SensorConfig(preset=self.sensor_preset, overrides=overrides, mag_ref=mg, hard_iron=hi, soft_iron=si,
                           saturate=bool(self.saturate))
        try:
            cfg.check()
        except ValueError as e:
            self.fail("(sensor configuration)", str(e))
        try:
            traj = (from_csv(self.trajectory_file, rate=rate) if self.scenario == "csv"
                    else make_scenario(self.scenario, rate=rate))
        except ValueError as e:
            self.fail("trajectory_file" if self.scenario == "csv" else "scenario", str(e))
        data = simulate(traj, cfg, seed=self.seed, dvl=None if self.dvl_preset == "none" else self.dvl_preset)
        dvl = np.zeros((len(traj), 3)) if data.dvl is None else data.dvl
        valid = np.all(np.isfinite(dvl), axis=1)
        # hold the last valid ping through dropouts (0 before the first)
        idx = np.where(valid, np.arange(len(dvl)), -1)
        np.maximum.accumulate(idx, out=idx)
        held = np.where(idx[:, None] >= 0, dvl[np.maximum(idx, 0)], 0.0)
        table = np.column_stack([data.gyro, data.acc, data.mag, held, traj.euler, traj.pos])
        object.__setattr__(self, "_table", table)
        object.__setattr__(self, "_valid", valid if data.dvl is not None else np.zeros(len(traj), bool))
        object.__setattr__(self, "_rate", rate)
        object.__setattr__(self, "_k", 0)
        self._publish(0)

    def _publish(self, k):
        d = self.__dict__
        for n, v in zip(_OUT, self._table[k].tolist()):
            d[n] = v
        d["dvl_valid"] = bool(self._valid[k])

    # ------------------------------------------------------------ stepping
    def step_model(self, current_time, step_size):
        k = int(round((current_time + step_size) * self._rate))
        n = len(self._table)
        if k >= n:
            self.log_once("scenario_end", f"t={current_time + step_size:.6g} s is past the end of the scenario "
                          f"({(n - 1) / self._rate:.6g} s): outputs held at the last sample")
            k = n - 1
        elif k < 0:
            k = 0
        if abs(k / self._rate - (current_time + step_size)) > 0.5 / self._rate + 1e-9 and k < n - 1:
            self.log_once("off_grid", "communication points fall between samples: the nearest sample is output "
                          "(zero-order hold)", Fmi2Status.ok)
        self._k = k
        self._publish(k)
        return True

    # ------------------------------------------------------------ state
    def core_state(self):
        return {"k": self._k}

    def set_core_state(self, state):
        if self._table is None:
            self.initialise_model()
        self._k = int(state["k"])
        self._publish(self._k)
