r"""What every estimator shares: the estimator classes, status flags, sensor ranges, batch runs.

Each estimator is one small class with the interface

``est.step(gyro, acc, mag, dt) -> (roll, pitch, yaw)``

(body frame; rad/s, m/s² of specific force, µT; dt in s) and the attributes ``roll``,
``pitch``, ``yaw``, ``euler``, ``quaternion``, ``status`` and, where the method has one,
the covariance ``P``.  :func:`run` applies an estimator to arrays of N samples.  The per-sample
sequence every estimator runs (the input checks, the bias compensation, the method's parts) is
:mod:`fieldahrs.front`.

Bad input
---------
Every sample is checked before it is used (:func:`fieldahrs.front.check_inputs`).  What is
invalid is skipped, the reason is reported in :attr:`Estimator.status` (an :class:`Status` bit
set, 0 = every input used) and the estimate is held or predicted; outputs are never NaN.

===================  ================================================================
flag                 meaning and what the estimator does
===================  ================================================================
GYRO_INVALID         gyro non-finite or at its range: attitude not propagated (P grows)
ACC_INVALID          accelerometer non-finite, zero or saturated: not used
ACC_NORM             \\|acc\\| differs from g by more than ``acc_tol``·g: not used (FMQ:
                     beyond ``acc_gate``·g, averaged in its low-pass only)
MAG_INVALID          magnetometer non-finite, zero or saturated: not used
MAG_DEGENERATE       bias-compensated (or horizontal) field ~ 0: not used
DT_INVALID           dt <= 0 or not finite: the whole sample is ignored
DT_GAP               dt > ``dt_max``: no propagation, covariance reset to its prior
PITCH_GUARD          Euler filters: pitch clamped to ±(90° - ``PITCH_MARGIN``)
NOT_INITIALISED      no valid accelerometer + magnetometer sample seen yet (outputs 0)
COV_RESET            covariance lost positive definiteness and was reset
SATURATED            at least one component reached its sensor range
INVALID_PARAMETERS   (FMU only) the parameters were refused at initialisation
MAG_DISTURBED        the field's norm departs from the learned norm (every method with a gate),
                     or FMQ's norm or dip from its reference: not used
ACC_DISTURBED        (FMQ) \|acc\| departs from g beyond FMQ's gate: not used
ACC_GATED            (FM) the accelerometer's innovation is beyond the chi-square gate: not used
MAG_GATED            (FM, and every filter's §3.2 bias filter) the magnetometer's innovation is
                     beyond the chi-square gate: not used, by the bias filter nor the attitude
GATE_REANCHOR        a gate rejected one sensor for longer than ``gate_timeout``: the filter
                     re-anchored on the measurement (P to its prior; bias filter: field state)
GYRO/ACC/MAG_STALE   the sensor repeats bit for bit while the others move (:mod:`fieldahrs.stale`)
DEGRADED             a plausible field 30° off the attitude (FMQ, which re-anchors on it), or the
                     GUARD_PROBATION (10 s) after a gate's re-anchor (FM): not to be trusted
HARD_IRON_CHANGED    the bias filter's guard learned or undid a hard-iron change
                     (:mod:`fieldahrs.guard`)
IMPLAUSIBLE          the first 2 s of inputs look like a unit or wiring error (a field in Gauss
                     or nT, a gyro in deg/s, an inverted magnetometer axis): kept for the run,
                     its likely cause in :attr:`Estimator.plausibility` (:mod:`fieldahrs.plausible`)
===================  ================================================================

Sensor ranges
-------------
On by default, so that a finite but absurd value (1e30, -1e12) is refused like a NaN.  The
defaults are the largest full scales of the MEMS parts used in AHRS units, so that no real
reading of such a unit reaches them: :data:`GYRO_RANGE` ±2000 °/s (Bosch BMI088 datasheet, table
"gyroscope measurement range": ±125 ... ±2000 °/s; TDK ICM-42688-P: ±2000 dps), :data:`ACC_RANGE`
±16 g (ICM-42688-P: ±2/4/8/16 g; Xsens MTi-600 series: ±10 g), :data:`MAG_RANGE` ±800 µT (PNI
RM3100: ±800 µT; Xsens MTi-600 series magnetometer: ±8 G).  Set them to your sensor's full scale:
a component *at* its range is a saturated reading and is refused too.  Innovation gates: see
:mod:`fieldahrs.gating`.
"""
from __future__ import annotations

import math

from . import _numpy_on_demand, trig
from .bounds import KEYWORDS, require, require_all
from .checks import _positive, _vec3  # noqa: F401  (the estimators import them from here)
from .front import (_ATOL, _COMP, _DECL, _DEGEN, _DTMAX, _GCHI, _GRAV, _GSY, _GTO, _INIT, _KEEP, _MG2, _MGU, _RANGES,
                    FM_PARAM_SIZE, NO_SAMPLE, as_dt, no_sample, sample_predict, sample_update)
from .gating import GATE_ALPHA, GATE_SYNC, GATE_TIMEOUT
from .linalg import norm3
from .native import vector
from .magbias import MagBiasKF
from .rotation import euler_to_quat
from .guard import guard_params
from .plausible import plausible_cause, plausible_params
from .stale import STALE_ANGLE, STALE_TIME, stale_params
from .status import NOT_INITIALISED as _NOT_INIT

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["Status", "Estimator", "BatchResult", "run", "MAG_REF_EXP1", "MAG_REF_EXP2", "GRAVITY", "PITCH_MARGIN",
           "GYRO_RANGE", "ACC_RANGE", "MAG_RANGE"]

GRAVITY = 9.80665
#: default gyro range, rad/s: ±2000 °/s (see "Sensor ranges" above)
GYRO_RANGE = math.radians(2000.0)
#: default accelerometer range, m/s²: ±16 g
ACC_RANGE = 16.0 * GRAVITY
#: default magnetometer range, µT: ±800 µT
MAG_RANGE = 800.0
#: experiment-1 pool (Gwangju), paper §4: (0.307198, -0.041355, 0.390659) G in µT
MAG_REF_EXP1 = (30.7198, -4.1355, 39.0659)
#: experiment-2 pool (Daejeon), paper §4: (0.300684, -0.042526, 0.401987) G in µT
MAG_REF_EXP2 = (30.0684, -4.2526, 40.1987)
#: distance of the pitch guard from ±90°, rad (0.057°)
PITCH_MARGIN = 1e-3


#: the docstring of :class:`Status` (its examples also run as ``__test__``: the class is made at its
#: first use)
_STATUS_DOC = """Bit flags of :attr:`Estimator.status` (0 = all inputs used).

Examples
--------
>>> from fieldahrs import Status
>>> Status(12)
<Status.ACC_NORM|MAG_INVALID: 12>
>>> bool(Status(12) & Status.MAG_INVALID)
True
"""


def _make_status():
    """:class:`Status`, made at its first use (``fieldahrs.base.Status``, PEP 562 below): enum costs
    more to import than the rest of FM's first step."""
    import enum

    from . import status as S

    class Status(enum.IntFlag):
        OK = 0
        GYRO_INVALID = S.GYRO_INVALID
        ACC_INVALID = S.ACC_INVALID
        ACC_NORM = S.ACC_NORM
        MAG_INVALID = S.MAG_INVALID
        MAG_DEGENERATE = S.MAG_DEGENERATE
        DT_INVALID = S.DT_INVALID
        DT_GAP = S.DT_GAP
        PITCH_GUARD = S.PITCH_GUARD
        NOT_INITIALISED = S.NOT_INITIALISED
        COV_RESET = S.COV_RESET
        SATURATED = S.SATURATED
        #: FMU only: parameters refused at initialisation, nothing computed
        INVALID_PARAMETERS = S.INVALID_PARAMETERS
        #: field norm (any gated method) or FMQ's dip departs, magnetometer not used
        MAG_DISTURBED = S.MAG_DISTURBED
        #: FMQ: |acc| departs from g beyond the gate, accelerometer not used
        ACC_DISTURBED = S.ACC_DISTURBED
        #: FM: accelerometer innovation beyond the chi-square gate, not used
        ACC_GATED = S.ACC_GATED
        #: magnetometer innovation beyond the chi-square gate (FM or bias filter), not used
        MAG_GATED = S.MAG_GATED
        #: a gate rejected longer than gate_timeout: filter re-anchored on the sample
        GATE_REANCHOR = S.GATE_REANCHOR
        #: the gyro repeats bit for bit while the field turns elsewhere: not used
        GYRO_STALE = S.GYRO_STALE
        #: the accelerometer repeats bit for bit while the gyro turns it: not used
        ACC_STALE = S.ACC_STALE
        #: the magnetometer repeats bit for bit while the gyro turns it: not used
        MAG_STALE = S.MAG_STALE
        #: the estimate is not trustworthy: coasting or rejecting for long (see guard)
        DEGRADED = S.DEGRADED
        #: the bias filter took a lasting change of the hard iron, or undid one
        HARD_IRON_CHANGED = S.HARD_IRON_CHANGED
        #: the first 2 s look like a unit or wiring error (fieldahrs.plausible)
        IMPLAUSIBLE = S.IMPLAUSIBLE

    Status.__doc__, Status.__qualname__ = _STATUS_DOC, "Status"
    return Status


__test__ = {"Status": _STATUS_DOC}


class Estimator:
    """Common front end of the attitude estimators.

    Parameters
    ----------
    mag_ref : array_like (3,)
        Geomagnetic reference field :math:`m_g` in NED, µT (eq. 23).  Default: the paper's
        experiment-1 pool.
    bias_compensation : bool
        Run the §3.2 bias filter (:class:`~fieldahrs.magbias.MagBiasKF`) and use
        :math:`m = \\tilde m - b_m` (eq. 20) instead of the raw field.
    bias_filter : MagBiasKF or dict, optional
        The bias filter to use, or keyword arguments for a new one.
    x0 : array_like (3,), optional
        Initial roll, pitch, yaw (rad).  Default: from the first sample with a valid
        accelerometer and magnetometer (:func:`~fieldahrs.front.field_attitude`).
    gravity : float
        Local gravity, m/s².
    acc_tol : float
        The accelerometer is used only while | \\|a\\| - g | <= acc_tol * g.
    dt_max : float
        Largest step (s) that is propagated; longer steps are treated as a data gap.
    gyro_range, acc_range, mag_range : float
        Sensor full-scale ranges (rad/s, m/s², µT); a component at or beyond it marks the vector
        invalid and ``SATURATED``.  Defaults :data:`GYRO_RANGE`, :data:`ACC_RANGE`,
        :data:`MAG_RANGE` (module docstring); ``None`` or ``inf``: no range.
    gate : float or False
        Level α of the chi-square innovation gates (:mod:`fieldahrs.gating`; default 1e-6) of the
        filter's measurements (FM) and of its §3.2 bias filter; False gives the paper's filters,
        which take every valid sample.
    gate_timeout : float
        Seconds a gate may keep rejecting one sensor before the filter re-anchors on it.
    gate_sync : float
        Uncertainty (s) of the magnetometer's sample time against the gyro's, allowed for by the
        gates (:data:`~fieldahrs.gating.GATE_SYNC`, 20 ms).
    stale_time, stale_angle : float
        A sensor whose vector repeats bit for bit for ``stale_time`` seconds (default 0.25; 0: off)
        while the others show a motion of more than ``stale_angle`` (rad, default 5°, below 45°) is
        stale and not used (:mod:`fieldahrs.stale`: ``GYRO_STALE``, ``ACC_STALE``, ``MAG_STALE``).

    A setting that the estimator FMU has a parameter for must lie within that parameter's bounds
    (:mod:`fieldahrs.bounds`), else ``ValueError`` names it, its value, the range and why, as the FMU
    refuses it; ``inf`` (or None) for a range or ``acc_tol`` stays "off".
    """

    #: short name used in tables and the FMU's ``method`` parameter
    name = "base"
    has_covariance = False

    def __init__(self, mag_ref=MAG_REF_EXP1, *, bias_compensation: bool = False,
                 bias_filter=None, x0=None, gravity: float = GRAVITY, acc_tol: float = 0.5,
                 dt_max: float = 1.0, gyro_range=GYRO_RANGE, acc_range=ACC_RANGE, mag_range=MAG_RANGE,
                 gate=GATE_ALPHA, gate_timeout=GATE_TIMEOUT, gate_sync=GATE_SYNC, stale_time=STALE_TIME,
                 stale_angle=STALE_ANGLE):
        self.set_mag_ref(mag_ref)
        # first the bounds of the FMU's parameters (fieldahrs.bounds: the FMU's decision), then the class's own checks
        require("gravity", gravity)
        require("acc_tol", acc_tol, allow_inf=True)
        require("dt_max", dt_max)
        self.gravity = _positive("gravity", gravity)
        self.acc_tol = _positive("acc_tol", acc_tol, allow_inf=True)
        self.dt_max = _positive("dt_max", dt_max)
        for nm, r in (("gyro_range", gyro_range), ("acc_range", acc_range), ("mag_range", mag_range)):
            if r is not None:                                         # None, inf: no range
                require(nm, r, allow_inf=True)
        self._ranges = tuple(math.inf if r is None else _positive(nm, r, allow_inf=True) for nm, r in
                             (("gyro_range", gyro_range), ("acc_range", acc_range), ("mag_range", mag_range)))
        self.bias_compensation = bool(bias_compensation)
        if not (gate is None or gate is False or gate == 0):         # gate_bound's "no gate"
            require("gate", gate)
        require("gate_timeout", gate_timeout)
        require("gate_sync", gate_sync)
        # the bias filter's settings (before its own checks): the FMU's bias_*, and its gate's,
        # which the FMU sets with the estimator's gate_alpha, gate_timeout and gate_sync
        given = ({k: getattr(bias_filter, k) for k in ("q_field", "q_bias", "r", "bias_std0", "gate", "gate_timeout",
                                                         "gate_sync")}
                 if isinstance(bias_filter, MagBiasKF) else dict(bias_filter or {}))
        for k, v in given.items():
            fmu = {"gate": "gate_alpha", "gate_timeout": "gate_timeout", "gate_sync": "gate_sync"}.get(k)
            if (fmu or KEYWORDS.get("bias_filter." + k)) and not (k == "gate" and (v is None or v is False or v == 0)):
                require("bias_filter." + k, v, name=fmu)
        if isinstance(bias_filter, MagBiasKF):
            self.bias_filter = bias_filter
        else:
            self.bias_filter = MagBiasKF(**{"gate": gate, "gate_timeout": gate_timeout, "gate_sync": gate_sync,
                                            **(bias_filter or {})})
        guard_params(self.bias_filter._p, self._mg_norm)
        plausible_params(self.bias_filter._p, self._mgu[2])
        self._set_gate(gate, gate_timeout)
        self.gate_sync = _positive("gate_sync", gate_sync, allow_zero=True)
        self._stale = (STALE_TIME, STALE_ANGLE)
        self.stale_time, self.stale_angle = stale_time, stale_angle
        self._x0 = None if x0 is None else _vec3("x0", x0)
        if self._x0 is not None:
            require_all("x0", self._x0)
        self.reset()

    @property
    def stale_time(self) -> float:
        """Seconds a sensor's vector may repeat bit for bit before it can be stale (0: no detector)."""
        return self._stale[0]

    @stale_time.setter
    def stale_time(self, v):
        require("stale_time", v)
        self._stale = (_positive("stale_time", v, allow_zero=True), self._stale[1])
        stale_params(self.bias_filter._p, *self._stale)

    @property
    def stale_angle(self) -> float:
        """The motion (rad) the other sensors must show while a sensor repeats for it to be stale."""
        return self._stale[1]

    @stale_angle.setter
    def stale_angle(self, v):
        require("stale_angle", v)
        x = _positive("stale_angle", v)
        if not x < math.pi / 4:
            raise ValueError(f"stale_angle must be below pi/4 (45 degrees), got {v!r}")
        self._stale = (self._stale[0], x)
        stale_params(self.bias_filter._p, *self._stale)

    def set_mag_ref(self, mag_ref):
        """Set the geomagnetic reference m_g (NED, µT); allowed at any time (the paper's §4:
        update it as the vehicle travels)."""
        m = _vec3("mag_ref", mag_ref)
        require_all("mag_ref", m)
        n = norm3(*m)
        if n < 1e-9:
            raise ValueError("mag_ref must be a non-zero field vector (µT)")
        self._mag_ref = m
        self._mgu = tuple(float(c) / n for c in m)
        self.declination = trig.atan2(m[1], m[0])
        self._mg_norm = n
        self._degenerate2 = 1e-6 * (n * n)  # |m|² below this: bias-compensated field degenerate
        if hasattr(self, "bias_filter"):
            guard_params(self.bias_filter._p, n)
            plausible_params(self.bias_filter._p, self._mgu[2])
        self._on_mag_ref()

    @property
    def mag_ref(self) -> np.ndarray:
        """The geomagnetic reference m_g (NED, µT), a new array; setting it is :meth:`set_mag_ref`."""
        return np.array(self._mag_ref)

    @mag_ref.setter
    def mag_ref(self, value):
        self.set_mag_ref(value)

    def _on_mag_ref(self):
        """Hook for filters that derive more from m_g."""

    def _set_gate(self, gate, gate_timeout):
        """The attitude filter's own gates (FM has them; by default nothing)."""
        from .gating import gate_bound
        self.gate_chi2 = gate_bound(gate, 3)
        self.gate_timeout = _positive("gate_timeout", gate_timeout)

    # ------------------------------------------------------------ life cycle
    def reset(self):
        """Return to the state right after construction."""
        self.bias_filter.reset()
        self.status = _NOT_INIT
        self.initialised = False
        self._reset_state()
        if self._x0 is not None:
            self._initialise(self._x0)

    def _reset_state(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _initialise(self, x):  # pragma: no cover - abstract
        raise NotImplementedError

    # ------------------------------------------------------------------ step
    def step(self, gyro, acc, mag, dt):  # pragma: no cover - abstract
        """Process one sample; returns (roll, pitch, yaw) in rad and sets :attr:`status`.  Every
        estimator's step is the front-end :func:`~fieldahrs.front.sample` with the method's parts
        (:meth:`FlatEstimator.step`, :meth:`fieldahrs.fmq.FMQ.step`).  ``acc`` or ``mag`` None:
        that sensor has no new sample in this step (a slower magnetometer between its samples;
        :meth:`_step_without`); the gyro drives every step."""
        raise NotImplementedError

    def _step_without(self, gyro, acc, mag, dt):
        """:meth:`step` with a sensor that has no new sample (None): it gets
        :data:`~fieldahrs.front.NO_SAMPLE` and the status has no bit for it
        (:func:`~fieldahrs.front.no_sample`)."""
        att = self.step(gyro, NO_SAMPLE if acc is None else acc, NO_SAMPLE if mag is None else mag, dt)
        self.status = int(no_sample(self.status, acc is not None, mag is not None))
        return att

    # -------------------------------------------------------------- outputs
    @property
    def plausibility(self) -> str:
        """The likely unit or wiring error found in the first 2 s of inputs (``IMPLAUSIBLE``), ""
        if none was found or the test has not decided yet (:mod:`fieldahrs.plausible`)."""
        return plausible_cause(self.bias_filter._a)

    @property
    def attitude(self):
        """(roll, pitch, yaw) as a tuple of floats, rad."""
        raise NotImplementedError  # pragma: no cover

    @property
    def euler(self) -> np.ndarray:
        return np.array(self.attitude)

    @property
    def roll(self) -> float:
        return self.attitude[0]

    @property
    def pitch(self) -> float:
        return self.attitude[1]

    @property
    def yaw(self) -> float:
        return self.attitude[2]

    def _quat(self):
        return euler_to_quat(*self.attitude)

    @property
    def quaternion(self) -> np.ndarray:
        """Attitude quaternion (w, x, y, z), body -> NED, w >= 0."""
        return np.array(self._quat())

    @property
    def mag_bias(self) -> np.ndarray:
        """Bias filter estimate b_m (µT); zeros when compensation is off."""
        if not self.bias_compensation:
            return np.zeros(3)
        return self.bias_filter.bias

    @property
    def euler_std(self):
        """Standard deviations of roll, pitch, yaw from P (rad), or None."""
        if not self.has_covariance:
            return None
        return np.array(self._std())

    # ------------------------------------------------------------ state I/O
    def _get_core_state(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def _set_core_state(self, st: dict):  # pragma: no cover - abstract
        raise NotImplementedError

    def get_state(self) -> dict:
        """All internal state as plain Python data (floats, lists), for save/restore."""
        return {"core": self._get_core_state(), "bias": self.bias_filter.get_state(),
                "status": int(self.status), "initialised": self.initialised}

    def set_state(self, st: dict):
        """Restore what :meth:`get_state` returned; continues bit for bit.  A state that does
        not fit (missing keys, wrong sizes) raises and leaves the estimator as it was."""
        saved = self.get_state()
        try:
            self._set_core_state(st["core"])
            self.bias_filter.set_state(st["bias"])
            self.status = int(st["status"])
            self.initialised = bool(st["initialised"])
        except Exception:
            self._set_core_state(saved["core"])
            self.bias_filter.set_state(saved["bias"])
            self.status, self.initialised = saved["status"], saved["initialised"]
            raise

    # state images (fieldahrs.image): a method takes part with _IMAGE_METHOD and _image_vectors()
    def get_image(self) -> bytes:
        """The whole state as a flat, versioned byte image with a checksum (:mod:`fieldahrs.image`):
        the vectors of ``_image_vectors()`` under the method number ``_IMAGE_METHOD``."""
        from .image import get_image
        return get_image(self)

    def set_image(self, data):
        """Restore :meth:`get_image`'s bytes; a bad image raises ``ValueError``, the state unchanged."""
        from .image import set_image
        set_image(self, data)


class FlatEstimator(Estimator):
    """An estimator whose whole state is one flat float64 vector ``_xs`` (its layout in
    ``fieldahrs_kernel.h``), advanced by the method's step function: :func:`~fieldahrs.front.sample` with the
    method's parts, interpreted, or its C twin when :data:`fieldahrs.native.AVAILABLE` (the same
    floats).  The parameters are the vector :meth:`_params` (the common header, then the method's
    own entries), rebuilt before the next step after an attribute in ``_PARAMS`` was set.

    A subclass sets ``_STATE_SIZE``, ``_PARAM_SIZE``, ``_PARAMS``, :meth:`_own_params` and the
    kernels: ``_kernel`` (``<m>_step``), ``_kernel_out`` (``<m>_step_out``) and ``_kernel_run``
    (``<m>_run``)."""

    _STATE_SIZE = 0
    _PARAM_SIZE = FM_PARAM_SIZE
    #: attributes that enter the parameter vector (setting one rebuilds it before the next step)
    _PARAMS = frozenset(("declination", "gravity", "acc_tol", "dt_max", "_ranges", "bias_compensation", "gate_chi2",
                         "gate_timeout", "_mg_norm", "gate_sync", "_degenerate2", "_mgu"))
    _prm = None
    #: the method's number (the FMU's ``method``: 1 FM, 2 EKF, 3 CF, 4 NECF, 5 SR): the C kernel's
    #: ``Stepper`` and the state images (:mod:`fieldahrs.image`) name it
    _METHOD_ID = 0
    _IMAGE_METHOD = property(lambda self: self._METHOD_ID)
    #: the class's C step entry: :meth:`step` goes through a ``Stepper`` while ``_kernel`` is it
    #: (not a subclass's own ``_kernel``, as the Table 5 timing's interpreted FM)
    _C_STEP = None
    #: attributes whose replacement leaves :attr:`_stepper` on stale vectors
    _BOUND = frozenset(("_xs", "bias_filter", "_prm"))
    #: the per-sample call :meth:`step` makes (:meth:`_bind_stepper`; None: bind at the next step)
    _stepper = None

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name in self._PARAMS:
            object.__setattr__(self, "_prm", None)
            object.__setattr__(self, "_stepper", None)
        elif name in self._BOUND:
            object.__setattr__(self, "_stepper", None)

    def __getstate__(self):
        # copy, deepcopy and pickle without the Stepper (bound to this instance's vectors)
        d = dict(self.__dict__)
        d.pop("_stepper", None)
        return d

    # ------------------------------------------------------------ parameters
    def _header(self, p):
        """The common header of the parameter vector (the Estimator's settings)."""
        p[_MGU:_MGU + 3] = self._mgu
        p[_DECL], p[_GRAV], p[_ATOL], p[_DTMAX] = self.declination, self.gravity, self.acc_tol, self.dt_max
        p[_RANGES:_RANGES + 3] = self._ranges
        p[_COMP], p[_DEGEN], p[_KEEP] = float(self.bias_compensation), self._degenerate2, 1.0
        p[_GCHI], p[_GTO], p[_MG2], p[_GSY] = self.gate_chi2, self.gate_timeout, self._mg_norm * self._mg_norm, self.gate_sync * self.gate_sync

    def _own_params(self, p):
        """The method's own entries of the parameter vector."""

    def _params(self):
        """The parameter vector of the step function (rebuilt after a parameter changed)."""
        p = [0.0] * self._PARAM_SIZE
        self._header(p)
        self._own_params(p)
        p = vector(p)
        object.__setattr__(self, "_prm", p)
        return p

    # ------------------------------------------------------------------ step
    def step(self, gyro, acc, mag, dt):
        """Process one sample (the method's step function); returns (roll, pitch, yaw) in rad.
        ``acc`` or ``mag`` None: no new sample of that sensor (:meth:`Estimator.step`)."""
        if acc is None or mag is None:
            return self._step_without(gyro, acc, mag, dt)
        s = self._stepper
        if s is None:
            s = self._bind_stepper()
        return s(gyro, acc, mag, dt)

    #: the method's parts of :func:`~fieldahrs.front.sample` (lost, init, gap, predict, hold, correct)
    _PARTS = None
    #: what :meth:`predict` left for :meth:`update` (:func:`~fieldahrs.front.sample_predict`'s result)
    _pending = None

    def predict(self, gyro, dt):
        """The prediction alone (eqs. 3-10 for the Euler filters): the state and P advanced over
        ``dt`` with the gyro, and the §3.2 bias filter's prediction (:func:`~fieldahrs.front.sample_predict`).
        Returns (roll, pitch, yaw), rad, the prior; :attr:`status` has the rate's and dt's bits.

        ``predict(gyro, dt)`` then :meth:`update` ``(acc, mag)`` is ``step(gyro, acc, mag, dt)``, bit
        for bit (tested).  Both run the interpreted reference, on the same state vectors as the C
        kernel's :meth:`step`."""
        gx, gy, gz = (float(v) for v in gyro)
        lost, _, gap, pred, hold, _ = self._PARTS
        prm = self._prm if self._prm is not None else self._params()
        bf = self.bias_filter
        p = sample_predict(self._xs, bf._a, prm, bf._p, gx, gy, gz, as_dt(dt), lost, gap, pred, hold)
        object.__setattr__(self, "_pending", p)
        self.status = p[0]
        return self.attitude

    def update(self, acc, mag):
        """The correction alone, with the specific force ``acc`` (m/s²) and the raw field ``mag``
        (µT) of the step :meth:`predict` began (:func:`~fieldahrs.front.sample_update`: the field checks, the bias
        filter's update and eq. (20), then the method's correction; for FM eqs. 21-45, with its
        innovation :attr:`y`, its covariance :attr:`S` and gain :attr:`K` kept).  Returns
        (roll, pitch, yaw), rad; :attr:`status` is the whole step's.  ``RuntimeError`` without a
        :meth:`predict` before it."""
        p = self._pending
        if p is None:
            raise RuntimeError("update() follows a predict(gyro, dt): it needs that step's rate and dt")
        object.__setattr__(self, "_pending", None)
        (ax, ay, az), (mx, my, mz) = (float(v) for v in acc), (float(v) for v in mag)
        _, init, _, _, _, correct = self._PARTS
        prm = self._prm if self._prm is not None else self._params()
        bf = self.bias_filter
        self.status = sample_update(self._xs, bf._a, prm, bf._p, p, ax, ay, az, mx, my, mz, init, correct)
        return self.attitude

    def _bind_stepper(self):
        """The C kernel's ``Stepper`` bound to this filter's four vectors (it sets :attr:`status`
        itself, without a Python frame, which would cost more than the step), or
        :meth:`_step_kernel` (a subclass's own ``_kernel``, or no C kernel)."""
        from . import native
        prm = self._prm if self._prm is not None else self._params()
        bf = self.bias_filter
        if (native.Stepper is not None and self._C_STEP is not None and self._kernel is self._C_STEP
                and type(self._xs) is not list):
            s = native.Stepper(self._xs, bf._a, prm, bf._p, self.__dict__, self._METHOD_ID)
        else:
            s = self._step_kernel
        object.__setattr__(self, "_stepper", s)
        return s

    def _step_kernel(self, gyro, acc, mag, dt):
        """:meth:`step` on :attr:`_kernel` (the method's step function or its C twin)."""
        (gx, gy, gz), (ax, ay, az), (mx, my, mz) = gyro, acc, mag
        prm = self._prm if self._prm is not None else self._params()
        bf = self.bias_filter
        self.status = self._kernel(self._xs, bf._a, prm, bf._p, float(gx), float(gy), float(gz), float(ax),
                                   float(ay), float(az), float(mx), float(my), float(mz), as_dt(dt))
        xs = self._xs
        return (float(xs[0]), float(xs[1]), float(xs[2]))

    def step_outputs(self, u, dt, out) -> int:
        """The FMU's step: inputs ``u`` (9 floats: gyro, acc, mag), outputs into ``out`` (13 floats:
        roll, pitch, yaw, quaternion, bias, std).  Returns and sets :attr:`status`."""
        prm = self._prm
        if prm is None:
            prm = self._params()
        bf = self.bias_filter
        st = self.status = self._kernel_out(self._xs, bf._a, prm, bf._p, u, dt, out)
        return st

    def _run_arrays(self, gyro, acc, mag, dts) -> BatchResult:
        n = gyro.shape[0]
        euler, quat, bias, std = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3))
        status = np.empty(n, dtype=np.int64)
        if n:
            prm = self._prm if self._prm is not None else self._params()
            bf = self.bias_filter
            f8 = np.float64
            self._kernel_run(self._xs, bf._a, prm, bf._p, np.ascontiguousarray(gyro, f8), np.ascontiguousarray(acc, f8),
                             np.ascontiguousarray(mag, f8), np.ascontiguousarray(dts, f8), euler, quat, status, bias,
                             std)
            self.status = int(status[-1])
        return _batch_result(euler, quat, status, bias, std if self.has_covariance else None)

    @property
    def attitude(self):
        xs = self._xs
        return (float(xs[0]), float(xs[1]), float(xs[2]))

    @property
    def initialised(self) -> bool:
        return bool(self._xs[_INIT] != 0.0)

    @initialised.setter
    def initialised(self, v):
        self._xs[_INIT] = 1.0 if v else 0.0

    # ------------------------------------------------------------ state I/O
    def _get_core_state(self):
        return {"xs": [float(v) for v in self._xs]}

    def _set_core_state(self, st):
        xs = np.array(st["xs"], dtype=float)
        if xs.shape != (self._STATE_SIZE,):
            raise ValueError(f"{self.name} state must have {self._STATE_SIZE} numbers, got shape {xs.shape}")
        self._xs = vector(xs)

    # ------------------------------------------------------------ state images (fieldahrs.image)
    def _image_vectors(self):
        """The state vectors of a state image, in its order: the method's, then the bias filter's."""
        return [self._xs, self.bias_filter._a]


def _make_batch_result():
    """:class:`BatchResult`, made at its first use (``fieldahrs.base.BatchResult``, PEP 562 below):
    dataclasses costs more to import than the rest of FM's first step."""
    from dataclasses import dataclass

    @dataclass
    class BatchResult:
        """Outputs of :func:`run` for N samples."""
        euler: np.ndarray       #: (N,3) roll, pitch, yaw, rad
        quat: np.ndarray        #: (N,4) w, x, y, z
        status: np.ndarray      #: (N,) int status bits
        mag_bias: np.ndarray    #: (N,3) µT (zeros without compensation)
        std: np.ndarray | None  #: (N,3) rad from P, or None

    BatchResult.__qualname__ = "BatchResult"
    return BatchResult


_LAZY = {"Status": _make_status, "BatchResult": _make_batch_result}


def __getattr__(name):
    """PEP 562: :class:`Status` and :class:`BatchResult` are made at their first use."""
    make = _LAZY.get(name)
    if make is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = globals()[name] = make()
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


def _batch_result(*fields):
    """A :class:`BatchResult` of these fields (the class made at its first use)."""
    cls = globals().get("BatchResult") or __getattr__("BatchResult")
    return cls(*fields)


def _as_n3(name, a, n=None):
    a = np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or (n is not None and a.shape[0] != n):
        raise ValueError(f"{name} must have shape (N, 3){'' if n is None else f' with N={n}'}, got {a.shape}")
    return a


def _mask(name, valid, n):
    """A sensor's mask of new samples as a bool array (N,), or None when every sample is new."""
    if valid is None:
        return None
    v = np.asarray(valid)
    if v.shape != (n,) or v.dtype.kind not in "biu" or (v.dtype.kind != "b" and not np.isin(v, (0, 1)).all()):
        raise ValueError(f"{name} must be N={n} booleans (true: a new sample in that step), got "
                         f"shape {v.shape} of {v.dtype}")
    v = v.astype(bool)
    return None if v.all() else v


def run(est: Estimator, gyro, acc, mag, dt, *, acc_valid=None, mag_valid=None) -> BatchResult:
    """Run ``est`` over N samples; identical to calling ``est.step`` in a loop.

    Parameters
    ----------
    est : Estimator
        Any estimator of the package (its state continues from where it is).
    gyro, acc, mag : array_like (N, 3)
        Body rates (rad/s), specific force (m/s²), raw field (µT).
    dt : float or array_like (N,)
        Step before each sample (the first one is used like any other).
    acc_valid, mag_valid : array_like (N,) of bool, optional
        False where that sensor has no new sample in the step (a 10 Hz magnetometer on a 100 Hz
        IMU: true on every tenth step): its row is ignored, and no status bit says so (the FMU's
        inputs ``acc_valid`` and ``mag_valid``; ``step`` with None).  Default: every row new.

    Returns
    -------
    BatchResult
        ``euler`` (N, 3), ``quat`` (N, 4), ``status`` (N,), ``mag_bias`` (N, 3), ``std`` (N, 3) or None.

    Examples
    --------
    A minute of tumbling seen through a 6/-4/9 µT hard iron, which FM's bias filter removes:

    >>> import numpy as np, fieldahrs as fa
    >>> from fieldahrs.sim.synthetic import tumbling
    >>> m = tumbling(duration=60.0, mag_bias=(6.0, -4.0, 9.0))
    >>> r = fa.run(fa.FM(bias_compensation=True), m.gyro, m.acc, m.mag, m.dt)
    >>> r.euler.shape, int(r.status[-1])
    ((6000, 3), 0)
    >>> np.round(r.mag_bias[-1], 1).tolist()
    [6.0, -4.0, 9.0]
    >>> bool(np.abs(np.degrees(fa.rotation.wrap_angle_array(r.euler[-1] - m.euler[-1]))).max() < 0.1)
    True
    """
    gyro = _as_n3("gyro", gyro)
    n = gyro.shape[0]
    acc = _as_n3("acc", acc, n)
    mag = _as_n3("mag", mag, n)
    av, mv = _mask("acc_valid", acc_valid, n), _mask("mag_valid", mag_valid, n)
    if av is not None or mv is not None:
        if av is not None:
            acc = acc.copy()
            acc[~av] = math.nan
        if mv is not None:
            mag = mag.copy()
            mag[~mv] = math.nan
        r = run(est, gyro, acc, mag, dt)
        r.status = no_sample(r.status, True if av is None else av, True if mv is None else mv)
        if n:
            est.status = int(r.status[-1])
        return r
    if hasattr(est, "_run_arrays"):       # a compiled loop over the same step function
        return est._run_arrays(gyro, acc, mag, np.broadcast_to(np.asarray(dt, dtype=float), (n,)))
    dts = np.broadcast_to(np.asarray(dt, dtype=float), (n,)).tolist()
    euler = np.empty((n, 3))
    quat = np.empty((n, 4))
    status = np.empty(n, dtype=np.int64)
    bias = np.zeros((n, 3))
    std = np.empty((n, 3)) if est.has_covariance else None
    step = est.step
    comp = est.bias_compensation
    bf = est.bias_filter
    for k, (g, a, m, d) in enumerate(zip(gyro.tolist(), acc.tolist(), mag.tolist(), dts)):
        euler[k] = step(g, a, m, d)
        quat[k] = est._quat()
        status[k] = est.status
        if comp:
            bias[k] = bf._a[3:6]
        if std is not None:
            std[k] = est._std()
    return _batch_result(euler, quat, status, bias, std)
