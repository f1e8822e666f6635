"""fieldahrs: attitude estimation of underwater vehicles from field measurements.

Implements Ko, Jeong, Hwang & Pyun, "Attitude Estimation of Underwater Vehicles Using Field
Measurements and Bias Compensation", Sensors 19(2):330, 2019 (the FM method), its
magnetometer bias filter, and the methods it is compared with (EKF, CF, NECF, SR).

The package imports lazily (PEP 562): ``import fieldahrs`` loads nothing of it, a name below
(``fieldahrs.FM``, ``from fieldahrs import run``) or a submodule (``fieldahrs.rotation``) is
imported at its first use, so that a process needing FM does not pay for every estimator.

Layout: this package is the core (the estimators and their equations, numpy alone and the
optional C kernel); :mod:`fieldahrs.sim` is the simulated vehicle and sensors,
:mod:`fieldahrs.fmu` the FMUs' building and co-simulation, :mod:`fieldahrs.studies` the
experiments, benchmarks and analysis.  The core imports none of them at import time.
"""
import sys

#: where each public name lives
_NAMES = {
    "GRAVITY": "base", "MAG_REF_EXP1": "base", "MAG_REF_EXP2": "base", "BatchResult": "base",
    "Estimator": "base", "Status": "base", "field_attitude": "front", "run": "base",
    "MagBiasKF": "magbias", "FM": "fm", "EKF": "ekf", "CF": "cf", "SR": "sr", "NECF": "necf", "FMQ": "fmq",
}

__version__ = "0.1.0"

__all__ = ["GRAVITY", "MAG_REF_EXP1", "MAG_REF_EXP2", "BatchResult", "Estimator", "Status",
           "field_attitude", "run", "MagBiasKF", "FM", "EKF", "CF", "SR", "NECF", "FMQ", "METHODS"]


class _NumpyOnDemand:
    """numpy in a core module's namespace, imported at the first attribute asked of it: the
    module's import line is ``np = _numpy_on_demand(globals())``, and the first ``np.<name>`` (a
    function that really makes arrays) imports numpy and puts it in the module's ``np``, so that
    the per-sample path (construction and ``step``, which touch no ``np``) never loads it."""

    __slots__ = ("_namespace",)

    def __init__(self, namespace):
        self._namespace = namespace

    def __getattr__(self, name):
        import numpy
        self._namespace["np"] = numpy
        return getattr(numpy, name)

    def __repr__(self):
        return "<numpy, imported at its first use>"


def _numpy_on_demand(namespace):
    return _NumpyOnDemand(namespace)


def _methods():
    """The estimators by the FMU's ``method`` number: every method of the C kernel's method list
    (:mod:`fieldahrs.registry`), its class ``fieldahrs.<module>.<NAME>``."""
    from .registry import classes
    return classes()


def _registered(name):
    """The module of a method class ``name`` of the list that :data:`_NAMES` does not name, or None."""
    from .registry import METHODS
    return next((m.module for m in METHODS.values() if m.name == name), None)


def _submodule(name):
    """``importlib.import_module("." + name, "fieldahrs")`` without importlib (which imports warnings)."""
    __import__(f"{__name__}.{name}")
    return sys.modules[f"{__name__}.{name}"]


def __getattr__(name):
    if name.startswith("__"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    if name in _NAMES:
        value = getattr(_submodule(_NAMES[name]), name)
    elif name == "METHODS":
        #: the estimators by the FMU's ``method`` number
        value = _methods()
    elif name.isupper() and _registered(name):
        value = getattr(_submodule(_registered(name)), name)
    else:
        try:
            value = _submodule(name)
        except ModuleNotFoundError as e:
            if e.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
