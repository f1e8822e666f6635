"""AttitudeEstimatorPy FMU (pythonfmu): the fieldahrs estimators behind the FMI 2.0 co-simulation interface.

Only maps FMI variables onto :mod:`fieldahrs`; the equations live in the core (see README.md
beside this file).  One doStep = one filter iteration with dt = the communication step.
"""
import math

import numpy as np

from fieldahrs import GRAVITY, MAG_REF_EXP1, METHODS
from fieldahrs.base import ACC_RANGE, GYRO_RANGE, MAG_RANGE, Status
from fieldahrs.gating import GATE_ALPHA, GATE_SYNC, GATE_TIMEOUT
from fieldahrs.fm import FM_OUTPUT_SIZE
from fieldahrs.fmi import Fmi2Slave, Fmi2Status
from pythonfmu import DefaultExperiment

_AXES = "xyz"
#: status bit -> (kind, what the estimator did), for the one-per-kind log message
_FAULTS = {
    Status.GYRO_INVALID: "gyro input NaN/Inf or saturated: attitude held, uncertainty grows",
    Status.ACC_INVALID: "accelerometer input NaN/Inf, zero or saturated: not used",
    Status.ACC_NORM: "|acc| far from g (vehicle accelerating): accelerometer not used",
    Status.MAG_INVALID: "magnetometer input NaN/Inf, zero or saturated: not used",
    Status.MAG_DEGENERATE: "bias-compensated or horizontal magnetic field ~ 0: not used",
    Status.DT_INVALID: "communication step <= 0: sample ignored",
    Status.DT_GAP: "communication step > dt_max: treated as a data gap, covariance reset",
    Status.PITCH_GUARD: "pitch reached the +-90 deg guard of the Euler state: clamped",
    Status.NOT_INITIALISED: "waiting for a valid accelerometer and magnetometer sample to initialise",
    Status.COV_RESET: "covariance lost positive definiteness and was reset",
    Status.SATURATED: "a sensor component reached its range (gyro_range, acc_range, mag_range): that sensor "
                      "not used",
    Status.MAG_DISTURBED: "magnetic field norm or dip far from the reference: magnetometer not used",
    Status.ACC_DISTURBED: "|acc| far from g in the low-pass: accelerometer not used",
    Status.ACC_GATED: "accelerometer innovation beyond the chi-square gate: not used",
    Status.MAG_GATED: "magnetometer innovation beyond the chi-square gate: not used",
    Status.GATE_REANCHOR: "a gate rejected one sensor for longer than gate_timeout: filter re-anchored on it",
}
_STATUS_DOC = "; ".join(f"{int(b)}={b.name}" for b in Status if b)

#: what FM's compiled step writes into its output vector, in order (fieldahrs.fm.fm_outputs)
_OUTPUTS = ("roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y", "mag_bias_z",
            "roll_std", "pitch_std", "yaw_std")
assert len(_OUTPUTS) == FM_OUTPUT_SIZE
#: estimator arguments fixed at initialisation (not re-applied with the tunables)
_STRUCTURAL = frozenset(("horizontal_mag", "rest", "mag_delay", "hard_iron_step"))
#: tunable parameters -> how they reach the estimator
_TUNABLE = ("q_roll", "q_pitch", "q_yaw", "r_acc", "r_mag", "r_roll", "r_pitch", "r_yaw", "cf_tau",
            "necf_kp", "necf_ki", "mag_ref_north", "mag_ref_east", "mag_ref_down")


class AttitudeEstimatorPy(Fmi2Slave):
    watched = frozenset(_TUNABLE)
    author = "fieldahrs"
    description = ("Attitude of an underwater vehicle from gyro, accelerometer and magnetometer: the FM "
                   "field-measurement EKF of Ko et al. (Sensors 2019) with online magnetometer bias "
                   "estimation, and the EKF, CF, NECF and SR methods it is compared with")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._est = None
        self._fast = None            # FM: (input vector, output vector) of its compiled step
        self._tunable_dirty = False
        for a in _AXES:
            self.add_input(f"gyro_{a}", 0.0, f"body angular rate about body {a} (body frame x fwd, y right, z down)",
                           "rad/s")
        for a, v in zip(_AXES, (0.0, 0.0, -GRAVITY)):
            self.add_input(f"acc_{a}", v, f"specific force along body {a} (level at rest: (0, 0, -g))", "m/s2")
        for a, v in zip(_AXES, MAG_REF_EXP1):
            self.add_input(f"mag_{a}", v, f"raw magnetic field along body {a}", "uT")
        for n, d in (("roll", "roll (ZYX Euler, body to NED)"), ("pitch", "pitch (ZYX Euler)"),
                     ("yaw", "yaw (ZYX Euler), in (-pi, pi]")):
            self.add_output(n, d, "rad")
        for c, d in zip("wxyz", ("scalar part", "x part", "y part", "z part")):
            self.add_output(f"q_{c}", f"attitude quaternion (Hamilton, body to NED, w >= 0), {d}",
                            start=1.0 if c == "w" else 0.0)
        for a in _AXES:
            self.add_output(f"mag_bias_{a}", f"estimated magnetometer bias along body {a} (0 without bias "
                            "compensation)", "uT")
        for n in ("roll", "pitch", "yaw"):
            self.add_output(f"{n}_std", f"standard deviation of {n} from the covariance P (0 for CF/NECF, "
                            "which have none)", "rad")
        self.add_output("status", f"bit flags, 0 = all inputs used: {_STATUS_DOC}", kind="Integer", start=0)
        # structural parameters
        self.add_parameter("method", 1, "estimator: 1=FM, 2=EKF, 3=CF, 4=NECF, 5=SR, 6=FMQ (quaternion FM with "
                           "gyro-bias states and gating)", kind="Integer")
        self.add_parameter("bias_compensation", True, "estimate and remove the magnetometer bias (paper sec. 3.2)",
                           kind="Boolean")
        self.add_parameter("horizontal_mag", False, "FM: use only the horizontal magnetic component "
                           "(paper eqs. 46-49)", kind="Boolean")
        for n, v in zip(("north", "east", "down"), MAG_REF_EXP1):
            self.add_parameter(f"mag_ref_{n}", v, f"geomagnetic reference field, {n} component (NED)", "uT",
                               tunable=True)
        # noise parameters
        for n in ("roll", "pitch", "yaw"):
            self.add_parameter(f"q_{n}", 1e-6, f"process noise density of {n} (FM, EKF, SR)", "rad2/s",
                               tunable=True)
        self.add_parameter("r_acc", 4e-4, "FM: variance of each normalised accelerometer component", tunable=True)
        self.add_parameter("r_mag", 4e-4, "FM: variance of each normalised magnetometer component", tunable=True)
        for n, v in (("roll", 4e-4), ("pitch", 4e-4), ("yaw", 1e-3)):
            self.add_parameter(f"r_{n}", v, f"EKF/SR: variance of the measured {n}", "rad2", tunable=True)
        self.add_parameter("cf_tau", 2.0, "CF: time constant", "s", tunable=True)
        self.add_parameter("necf_kp", 0.5, "NECF: proportional gain", "rad/s", tunable=True)
        self.add_parameter("necf_ki", 0.02, "NECF: integral (gyro-bias) gain", "1/s2", tunable=True)
        self.add_parameter("bias_q_field", 0.05, "bias filter: process noise on the calibrated field", "uT2/s")
        self.add_parameter("bias_q_bias", 1e-4, "bias filter: random-walk density of the bias", "uT2/s")
        self.add_parameter("bias_r", 0.25, "bias filter: magnetometer noise variance per axis", "uT2")
        self.add_parameter("bias_std0", 60.0, "bias filter: prior standard deviation of each bias component", "uT")
        self.add_parameter("acc_tol", 0.5, "accelerometer used only while ||acc| - g| <= acc_tol * g")
        self.add_parameter("dt_max", 1.0, "longest step propagated; longer ones are a data gap", "s")
        self.add_parameter("gravity", GRAVITY, "local gravity", "m/s2")
        for n, v, what, dflt, unit in (("gyro", GYRO_RANGE, "gyro", "2000 deg/s", "rad/s"),
                                       ("acc", ACC_RANGE, "accelerometer", "16 g", "m/s2"),
                                       ("mag", MAG_RANGE, "magnetometer", "800 uT", "uT")):
            self.add_parameter(f"{n}_range", v, f"{what} full scale: a component at or beyond it is saturated and "
                               f"that sample not used (default {dflt})", unit)
        self.add_parameter("gate", True, "chi-square innovation gates on the measurements (FM) and in the "
                           "magnetometer-bias filter (every method); false: the paper's filters", kind="Boolean")
        self.add_parameter("gate_alpha", GATE_ALPHA, "false-alarm probability per sample of the gates (bound: "
                           "chi-square quantile with 3 degrees of freedom)")
        self.add_parameter("gate_timeout", GATE_TIMEOUT, "a gate rejecting one sensor for longer than this "
                           "re-anchors the filter on it", "s")
        self.add_parameter("gate_sync", GATE_SYNC, "uncertainty of the magnetometer's sample time against the "
                           "gyro's, allowed for by the gates", "s")
        self.add_parameter("rest_detection", False, "FMQ: detect rest (gyro and accelerometer steady, vqf's "
                           "thresholds) and measure the gyro bias from the resting gyro", kind="Boolean")
        self.add_parameter("mag_delay", 0.0, "FMQ: latency of the magnetometer against the gyro, modelled in "
                           "the magnetometer-bias filter", "s")
        self.add_parameter("hard_iron_step", True, "FMQ: a field whose norm, less the bias, departs from the "
                           "reference after the bias filter's gate timed out is a changed hard iron: the "
                           "bias estimate is re-opened", kind="Boolean")
        self.add_parameter("init_from_fields", True, "initialise from the first valid accelerometer and "
                           "magnetometer sample (else from init_roll/pitch/yaw)", kind="Boolean")
        for n in ("roll", "pitch", "yaw"):
            self.add_parameter(f"init_{n}", 0.0, f"initial {n} when init_from_fields is false", "rad")

    # tunable parameters mark the estimator for an update before its next step
    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name in _TUNABLE and self.__dict__.get("_est") is not None:
            object.__setattr__(self, "_tunable_dirty", True)

    # ------------------------------------------------------------ initialisation
    def _build(self):
        m = self.method
        if not isinstance(m, int) or m not in METHODS:
            self.fail("method", f"must be one of {sorted(METHODS)} (1=FM, 2=EKF, 3=CF, 4=NECF, 5=SR, 6=FMQ), "
                      f"got {m!r}")
        cls = METHODS[m]
        for n in ("q_roll", "q_pitch", "q_yaw", "bias_q_field", "bias_q_bias"):
            self.check_finite(n, nonneg=True)
        for n in ("r_acc", "r_mag", "r_roll", "r_pitch", "r_yaw", "cf_tau", "bias_r", "bias_std0", "dt_max",
                  "gravity", "acc_tol", "gyro_range", "acc_range", "mag_range", "gate_timeout"):
            self.check_finite(n, positive=True)
        alpha = self.check_finite("gate_alpha", positive=True)
        if self.gate and not alpha < 1.0:
            self.fail("gate_alpha", f"must be a probability in (0, 1), got {alpha!r}")
        for n in ("necf_kp", "necf_ki"):
            self.check_finite(n, nonneg=True)
        self.check_finite("gate_sync", nonneg=True)
        self.check_finite("mag_delay", nonneg=True)
        mref = tuple(self.check_finite(f"mag_ref_{n}") for n in ("north", "east", "down"))
        if math.hypot(*mref) < 1e-6:
            self.fail("mag_ref_north", "the reference field (mag_ref_north, mag_ref_east, mag_ref_down) is zero")
        if self.horizontal_mag and math.hypot(mref[0], mref[1]) < 1e-6:
            self.fail("horizontal_mag", "needs a reference field with a horizontal component")
        x0 = None
        if not self.init_from_fields:
            x0 = tuple(self.check_finite(f"init_{n}") for n in ("roll", "pitch", "yaw"))
        kw = dict(mag_ref=mref, bias_compensation=bool(self.bias_compensation), x0=x0,
                  gravity=self.gravity, acc_tol=self.acc_tol, dt_max=self.dt_max,
                  gyro_range=self.gyro_range, acc_range=self.acc_range, mag_range=self.mag_range,
                  gate=alpha if self.gate else False, gate_timeout=self.gate_timeout, gate_sync=self.gate_sync,
                  bias_filter=dict(q_field=self.bias_q_field, q_bias=self.bias_q_bias, r=self.bias_r,
                                   bias_std0=self.bias_std0))
        kw.update(self._method_kwargs(cls))
        if self.horizontal_mag and cls.name not in ("FM", "FMQ"):
            self.log("horizontal_mag applies to FM only; ignored for " + cls.name, Fmi2Status.warning)
        try:
            return cls(**kw)
        except ValueError as e:  # any remaining check of the core, reported by name
            self.fail("(estimator)", str(e))

    def _method_kwargs(self, cls):
        name = cls.name
        if name == "FM":
            return dict(Q=(self.q_roll, self.q_pitch, self.q_yaw), r_acc=self.r_acc, r_mag=self.r_mag,
                        horizontal_mag=bool(self.horizontal_mag))
        if name in ("EKF", "SR"):
            return dict(Q=(self.q_roll, self.q_pitch, self.q_yaw), r_roll=self.r_roll, r_pitch=self.r_pitch,
                        r_yaw=self.r_yaw)
        if name == "CF":
            return dict(tau=self.cf_tau)
        if name == "FMQ":
            # FMQ's own defaults otherwise
            return dict(horizontal_mag=bool(self.horizontal_mag), rest=bool(self.rest_detection),
                        mag_delay=self.mag_delay, hard_iron_step=bool(self.hard_iron_step))
        return dict(kp=self.necf_kp, ki=self.necf_ki)

    def initialise_model(self):
        self._use(None)
        self._use(self._build())
        object.__setattr__(self, "_tunable_dirty", False)
        self._publish()

    def _use(self, est):
        fast = hasattr(est, "step_outputs")
        object.__setattr__(self, "_est", est)
        object.__setattr__(self, "_fast", (np.zeros(9), np.zeros(FM_OUTPUT_SIZE)) if fast else None)

    def on_failure(self):
        self.__dict__["status"] = int(Status.INVALID_PARAMETERS)

    def _apply_tunables(self):
        """Push changed tunable parameters into the running estimator (invalid ones are refused)."""
        object.__setattr__(self, "_tunable_dirty", False)
        est = self._est
        ok = True
        for n in _TUNABLE:
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and math.isfinite(v)) or (not n.startswith("mag_ref") and v < 0):
                self.log(f"parameter {n}: refused new value {v!r} (must be finite"
                         f"{'' if n.startswith('mag_ref') else ' and non-negative'}); keeping the old one",
                         Fmi2Status.error)
                ok = False
        if not ok:
            return
        try:
            est.set_mag_ref((self.mag_ref_north, self.mag_ref_east, self.mag_ref_down))
        except ValueError as e:
            self.log(f"parameter mag_ref_*: refused ({e})", Fmi2Status.error)
        for k, v in self._method_kwargs(type(est)).items():
            if k in _STRUCTURAL:         # fixed at initialisation (a boolean here would become a float)
                continue
            setattr(est, k, tuple(float(c) for c in v) if isinstance(v, tuple) else float(v))

    # ------------------------------------------------------------ stepping
    def step_model(self, current_time, step_size):
        est = self._est
        if self._tunable_dirty:
            self._apply_tunables()
        d = self.__dict__
        fast = self._fast
        if fast is not None:          # FM: one compiled call does the step and the outputs
            u, out = fast
            u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8] = (
                d["gyro_x"], d["gyro_y"], d["gyro_z"], d["acc_x"], d["acc_y"], d["acc_z"],
                d["mag_x"], d["mag_y"], d["mag_z"])
            st = d["status"] = est.step_outputs(u, float(step_size), out)
            d.update(zip(_OUTPUTS, out.tolist()))
        else:
            est.step((d["gyro_x"], d["gyro_y"], d["gyro_z"]), (d["acc_x"], d["acc_y"], d["acc_z"]),
                     (d["mag_x"], d["mag_y"], d["mag_z"]), step_size)
            self._publish()
            st = est.status
        if st:
            for bit, what in _FAULTS.items():
                if st & bit:
                    self.log_once(bit.name, f"t={current_time:.6g} s: {what}")
        return True

    def _publish(self):
        est = self._est
        d = self.__dict__
        d["roll"], d["pitch"], d["yaw"] = est.attitude
        d["q_w"], d["q_x"], d["q_y"], d["q_z"] = est._quat()
        if est.bias_compensation:
            d["mag_bias_x"], d["mag_bias_y"], d["mag_bias_z"] = est.mag_bias.tolist()
        if est.has_covariance:
            d["roll_std"], d["pitch_std"], d["yaw_std"] = est._std()
        d["status"] = int(est.status)

    # ------------------------------------------------------------ state
    def core_state(self):
        return None if self._est is None else self._est.get_state()

    def set_core_state(self, state):
        if state is not None:
            if self._est is None:
                self._use(self._build())
            self._est.set_state(state)
            object.__setattr__(self, "_tunable_dirty", True)
