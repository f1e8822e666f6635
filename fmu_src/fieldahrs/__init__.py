"""fieldahrs: attitude estimation of underwater vehicles from field measurements.

Implements Ko, Jeong, Hwang & Pyun, "Attitude Estimation of Underwater Vehicles Using Field
Measurements and Bias Compensation", Sensors 19(2):330, 2019 (the FM method), its
magnetometer bias filter, and the methods it is compared with (EKF, CF, NECF, SR).

The package imports lazily (PEP 562): ``import fieldahrs`` loads nothing of it, a name below
(``fieldahrs.FM``, ``from fieldahrs import run``) or a submodule (``fieldahrs.rotation``) is
imported at its first use, so that a process needing FM does not pay for every estimator.
"""
import importlib

#: where each public name lives
_NAMES = {
    "GRAVITY": "base", "MAG_REF_EXP1": "base", "MAG_REF_EXP2": "base", "BatchResult": "base",
    "Estimator": "base", "Status": "base", "field_attitude": "base", "run": "base",
    "MagBiasKF": "magbias", "FM": "fm", "EKF": "ekf", "CF": "cf", "SR": "sr", "NECF": "necf", "FMQ": "fmq",
}

__version__ = "0.1.0"

__all__ = ["GRAVITY", "MAG_REF_EXP1", "MAG_REF_EXP2", "BatchResult", "Estimator", "Status",
           "field_attitude", "run", "MagBiasKF", "FM", "EKF", "CF", "SR", "NECF", "FMQ", "METHODS"]


def _methods():
    from .cf import CF
    from .ekf import EKF
    from .fm import FM
    from .fmq import FMQ
    from .necf import NECF
    from .sr import SR
    return {1: FM, 2: EKF, 3: CF, 4: NECF, 5: SR, 6: FMQ}


def __getattr__(name):
    if name.startswith("__"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    if name in _NAMES:
        value = getattr(importlib.import_module("." + _NAMES[name], __name__), name)
    elif name == "METHODS":
        #: the estimators by the FMU's ``method`` number
        value = _methods()
    else:
        try:
            value = importlib.import_module("." + name, __name__)
        except ModuleNotFoundError as e:
            if e.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
