"""The bounds of the estimator FMU's parameters: one table, each bound with why.

:data:`BOUNDS` maps every Real and Integer parameter of the native estimator FMU
(``fmu_src/AttitudeEstimatorNative``, FMU variable names) to its closed interval ``[min, max]``
and the reason for it.  The FMU builder (:mod:`fieldahrs.fmu.native_fmu`) writes the intervals into
both model descriptions (``min``/``max``) and into the C header ``fa_bounds.h`` of the FMU's
sources, from which ``values.c`` refuses a value outside them: a fixed parameter at
ExitInitializationMode, a tunable one when it is set in Step Mode (the value in use kept), each
with an Error naming it.

The bounds are physical: what a sensor, a vehicle or the filter's own model can have, with a
margin; a value outside them is a unit mistake, a typo or a number no instrument has (1e308, a
denormal "positive" variance), which would make an output non-finite (``bias_std0`` >= 1e155
squares to infinity, ``necf_kp`` = 1e308 turns every output NaN) or the filter silently wrong
(``r_acc``, ``bias_r`` or ``bias_q_field`` at 1e308: the accelerometer or the bias filter ignored,
15-20 deg of error with ``status`` 0).  Inside them a filter can still be tuned badly; the
bounds only keep every value one that some sensor could justify.

The checks the FMU made before (finite; the variances and time constants positive, the process
noises and gains not negative; ``gate_alpha`` < 1 while ``gate``; ``stale_angle`` < pi/4; a
non-zero reference field) stay, with their messages; the bounds come on top.  ``dt_max`` has one
more check the table cannot hold: a first communication step longer than it (every step would be
a data gap) is refused at that doStep.

The estimator classes take their checks from the same table: each bound's ``keyword`` is the
class keyword the FMU parameter reaches (the FMU's adapters in ``methods.c`` fill the classes'
settings from the variables this way; ``"Q[2]"`` is a component of a vector keyword,
``"bias_filter.r"`` a setting of the magnetometer-bias filter; None: the same name), and
:func:`require` refuses a keyword's value outside its parameter's bounds with a ``ValueError``
naming the keyword, the FMU parameter, the value, the range and why: the FMU's decision.  A class
also takes ``inf`` where it documents it as "off" (the ranges, ``acc_tol``: ``allow_inf``), which
the FMU, whose parameters are finite numbers, cannot express.

>>> from fieldahrs.bounds import BOUNDS, check
>>> BOUNDS["r_acc"].min, BOUNDS["r_acc"].max
(1e-10, 1.0)
>>> check("bias_std0", 60.0) is None
True
>>> check("bias_std0", 1e155)
'must be in [0.01, 10000], got 1e+155'
>>> require("tau", 2.0)
2.0
>>> require("tau", 1e-5)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: tau (the FMU's cf_tau) must be in [0.001, 10000], got 1e-05: 1 ms (below it the filter ...
"""
from __future__ import annotations

import math
from collections import namedtuple

from .checks import _is_scalar
from .registry import METHODS as _METHODS

__all__ = ["Bound", "BOUNDS", "KEYWORDS", "check", "require", "require_all", "Bounded", "markdown_table"]


class Bound(namedtuple("Bound", ("min", "max", "why", "keyword"), defaults=(None,))):
    """The closed interval ``[min, max]`` a parameter must lie in, why, and the estimator classes'
    keyword the parameter reaches (None: the parameter's own name).  (A ``collections.namedtuple``:
    ``typing`` costs more to import than FM's first step.)"""
    __slots__ = ()


_PI = math.pi
#: the largest double below pi/4: stale_angle must be below pi/4 (FMI's max is inclusive)
_BELOW_QUARTER_PI = math.nextafter(_PI / 4, 0.0)

_MAG_REF = ("each component within +-1000 uT: the geomagnetic field is 22-67 uT, coils on a test bench "
            "reach a few times that; a field given in nT (30 000) is refused")
_Q = ("0 (the gyro taken as perfect) to 1 rad2/s (1 rad of drift in 1 s): the worst MEMS gyro's "
      "noise density is ~3e-4 rad2/s")
_R_UNIT = ("variance of a component of the unit vector: 1e-10 (std 1e-5: 10 ug, 0.5 nT in the "
           "Earth's field, below any navigation sensor's noise; denormals and 1/r overflow refused) "
           "to 1 (noise as large as the unit vector itself)")
_R_ANGLE = ("1e-10 rad2 (std 2 arcsec, below any measured angle's noise) to pi^2 (std pi: the angle "
            "unknown)")
_INIT = "an angle of the ZYX Euler convention"

#: name -> Bound, in the order of the FMU's variables (FMQ's ``bias_std0`` is the FMU's
#: ``gyro_bias_std0``; the bias filter's, ``bias_filter.bias_std0``, the FMU's ``bias_std0``)
BOUNDS: "dict[str, Bound]" = {
    # the methods of the list fieldahrs_methods.h (fieldahrs.registry)
    "method": Bound(min(_METHODS), max(_METHODS),
                    "the registered methods " + ", ".join(f"{i} = {m.name}" for i, m in _METHODS.items())),
    "mag_ref_north": Bound(-1000.0, 1000.0, _MAG_REF, "mag_ref[0]"),
    "mag_ref_east": Bound(-1000.0, 1000.0, _MAG_REF, "mag_ref[1]"),
    "mag_ref_down": Bound(-1000.0, 1000.0, _MAG_REF, "mag_ref[2]"),
    "q_roll": Bound(0.0, 1.0, _Q, "Q[0]"),
    "q_pitch": Bound(0.0, 1.0, _Q, "Q[1]"),
    "q_yaw": Bound(0.0, 1.0, _Q, "Q[2]"),
    "r_acc": Bound(1e-10, 1.0, _R_UNIT),
    "r_mag": Bound(1e-10, 1.0, _R_UNIT),
    "r_roll": Bound(1e-10, _PI ** 2, _R_ANGLE),
    "r_pitch": Bound(1e-10, _PI ** 2, _R_ANGLE),
    "r_yaw": Bound(1e-10, _PI ** 2, _R_ANGLE),
    "cf_tau": Bound(1e-3, 1e4, "1 ms (below it the filter is the measured angle at any IMU rate) to "
                               "1e4 s (2.8 h: no correction within a mission)", "tau"),
    "necf_kp": Bound(0.0, 10.0, "a crossover of at most 10 rad/s (1.6 Hz): above it the filter follows "
                                "the accelerometer's vibration, and at 10 Hz sampling kp dt reaches 1 "
                                "(the correction overshoots); 1e308 made every output NaN", "kp"),
    "necf_ki": Bound(0.0, 10.0, "a gyro-bias loop of at most sqrt(10) = 3.2 rad/s, below kp's bound",
                     "ki"),
    "bias_q_field": Bound(0.0, 1e3, "the calibrated field moves only as the vehicle turns: "
                                    "(67 uT x 2 rad/s)^2 x 0.05 s ~ 900 uT2/s; beyond it the field "
                                    "state absorbs the bias and the bias is not learned (18 deg at 1e6)",
                         "bias_filter.q_field"),
    "bias_q_bias": Bound(0.0, 100.0, "a hard-iron bias drifts slowly: 100 uT2/s is 10 uT in one "
                                     "second, a disturbance rather than a bias", "bias_filter.q_bias"),
    "bias_r": Bound(1e-8, 1e4, "std 0.1 nT (the best fluxgate's noise) to 100 uT (noise above the "
                               "Earth's whole field, 67 uT)", "bias_filter.r"),
    "bias_std0": Bound(1e-2, 1e4, "10 nT (tighter than any calibration) to 10 mT (mag_range's bound: "
                                  "a larger bias saturates the sensor); >= 1e155 squared to infinity",
                       "bias_filter.bias_std0"),
    "acc_tol": Bound(1e-3, 100.0, "1 mg (below every accelerometer's noise: never used) to 100 g "
                                  "(nothing left to exclude)"),
    "dt_max": Bound(1e-4, 10.0, "100 us (10 kHz, faster than any IMU's output) to 10 s (dead reckoning "
                                "on a held gyro, not a sample interval); a first step longer than "
                                "dt_max is refused at doStep"),
    "gravity": Bound(9.5, 10.5, "the Earth's gravity is 9.76-9.84 m/s2 from trench to summit (10 "
                                "allowed for simulators that round it); catches g in other units"),
    "gyro_range": Bound(0.1, 100.0, "5.7 deg/s to 5700 deg/s: every gyro's full scale (MEMS up to "
                                    "4000 deg/s)"),
    "acc_range": Bound(9.5, 1e4, "a full scale below gravity's bound saturates at rest; 1e4 m/s2 "
                                 "(1000 g) is beyond every IMU accelerometer"),
    "mag_range": Bound(10.0, 1e4, "below the weakest geomagnetic field (22 uT) the sensor saturates "
                                  "everywhere; 10 mT is wider than every vehicle magnetometer "
                                  "(4900 uT the widest common)"),
    "gate_alpha": Bound(1e-12, 0.1, "a false alarm in 1e12 samples (30 years at 1 kHz) to one good "
                                    "sample in ten rejected (no longer a gate against outliers)", "gate"),
    "gate_timeout": Bound(1e-3, 3600.0, "one sample at 1 kHz to an hour"),
    "gate_sync": Bound(0.0, 1.0, "a magnetometer's time stamp off by more than 1 s is not synchronised"),
    "mag_delay": Bound(0.0, 1.0, "FMQ models latencies up to 1 s (FA_FMQ_MAG_DELAY_MAX)"),
    "init_roll": Bound(-_PI, _PI, _INIT, "x0[0]"),
    "init_pitch": Bound(-_PI / 2, _PI / 2, _INIT, "x0[1]"),
    "init_yaw": Bound(-_PI, _PI, _INIT, "x0[2]"),
    "acc_lowpass": Bound(0.0, 100.0, "0 = off, to 100 s: longer than any manoeuvre's acceleration"),
    "acc_lowpass_order": Bound(1, 2, "FMQ's low-pass has one or two first-order stages"),
    "gyro_bias_std0": Bound(1e-9, 1.0, "0.0002 deg/h (below a navigation-grade gyro's bias "
                                       "stability) to 57 deg/s (beyond any MEMS gyro's bias)",
                            "bias_std0"),
    "stale_time": Bound(0.0, 60.0, "0 = off, to a minute of bit-identical samples"),
    "stale_angle": Bound(1e-4, _BELOW_QUARTER_PI, "0.006 deg to below pi/4 (45 deg), the detector's "
                                                  "own limit"),
}


def _g(x) -> str:
    """A bound as the C side prints it (``%g``)."""
    return "%g" % x


def check(name: str, value) -> "str | None":
    """Why ``value`` is refused for the parameter ``name``, or None when it lies in its bounds (also
    for a name without bounds).  The wording is the FMU's; the FMU prints the value with ``%.17g``."""
    b = BOUNDS.get(name)
    if b is None:
        return None
    x = float(value)
    if not math.isfinite(x):
        return f"must be a finite number, got {x!r}"
    if not b.min <= x <= b.max:
        return f"must be in [{_g(b.min)}, {_g(b.max)}], got {x!r}"
    return None


#: class keyword -> FMU parameter (the inverse of the bounds' ``keyword``s)
KEYWORDS: "dict[str, str]" = {b.keyword or n: n for n, b in BOUNDS.items()}


def require(keyword: str, value, allow_inf: bool = False, name: "str | None" = None) -> float:
    """``float(value)`` when it lies in the bounds of the FMU parameter that the estimator keyword
    ``keyword`` is (:data:`KEYWORDS`, or ``name``), else ``ValueError``: the keyword, the FMU
    parameter, the value, the range and why, the decision :func:`check` gives the FMU.

    Parameters
    ----------
    keyword : str
        The class's keyword (``"tau"``, ``"Q[2]"``, ``"bias_filter.r"``), named in the error.
    value : float
        The value given.
    allow_inf : bool
        Take ``+inf`` too: the class's "off" (no range, no tolerance), which the FMU has not.
    name : str, optional
        The FMU parameter whose bounds apply, for a keyword not in :data:`KEYWORDS` (the bias
        filter's ``gate``, which the FMU's ``gate_alpha`` sets with the estimator's).
    """
    name = name or KEYWORDS[keyword]
    b = BOUNDS[name]
    who = keyword if keyword == name else f"{keyword} (the FMU's {name})"
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{who} must be a number in [{_g(b.min)}, {_g(b.max)}], got {value!r}: {b.why}") from None
    if allow_inf and x == math.inf:
        return x
    why = check(name, x)
    if why is not None:
        if not math.isfinite(x):        # the range too, which check's wording leaves out here
            why = f"must be a finite number in [{_g(b.min)}, {_g(b.max)}], got {x!r}"
        raise ValueError(f"{who} {why}: {b.why}")
    return x


def require_all(keyword: str, values) -> tuple:
    """The components of the vector keyword ``keyword`` (``"Q"``, ``"mag_ref"``, ``"x0"``), each
    through :func:`require` as ``keyword[i]``, as a tuple of floats; a number stands for all three
    (``Q=1e-6``, as the classes take it)."""
    if _is_scalar(values):
        values = (values,) * 3
    return tuple(require(f"{keyword}[{i}]", v) for i, v in enumerate(values))


class Bounded:
    """An estimator's attribute checked by :func:`require` whenever it is set (a tunable the FMU
    also refuses in Step Mode), a vector one (``Q``) component by component; the value is stored
    as given, in the instance's ``__dict__`` under the same name."""

    def __set_name__(self, owner, attr):
        self.attr = attr

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        try:
            return obj.__dict__[self.attr]
        except KeyError:
            raise AttributeError(self.attr) from None

    def __set__(self, obj, value):
        if self.attr + "[0]" in KEYWORDS:
            require_all(self.attr, value)
        else:
            require(self.attr, value)
        obj.__dict__[self.attr] = value


def markdown_table() -> str:
    """The bounds as a markdown table (parameter, min, max, why), one row per parameter (a reason
    holds no ``|``)."""
    rows = ["| parameter | min | max | why |", "|---|---|---|---|"]
    rows += [f"| `{n}` | {b.min!r} | {b.max!r} | {b.why} |" for n, b in BOUNDS.items()]
    return "\n".join(rows)
