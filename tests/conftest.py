import pathlib
import sys

import numpy as np
import pytest

import fieldahrs as fa

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import build_fmu  # noqa: E402

ALL = [fa.FM, fa.EKF, fa.CF, fa.SR, fa.NECF, fa.FMQ]


def make(cls, **kw):
    return cls(**kw)


@pytest.fixture(scope="session")
def fmus():
    """The FMUs and the SSP of the repository's ``models/``, built once per test session where
    missing or stale (:func:`build_fmu.ensure`: reused when their stamped inputs hash matches,
    written atomically, sessions at once take turns), so that the README's test command leaves
    ``models/*.fmu`` built; the native estimator FMUs under the keys of ``build_fmu.NATIVE``
    (absent without a C compiler: their tests skip), the SSP under ``"ssp"``."""
    return build_fmu.ensure(ROOT / "models", log=lambda msg: print(f"\nconftest: {msg}"))


@pytest.fixture(scope="session")
def native(fmus):
    """The native FMUs of the session fixture, by FMI version (skipped where they were not built)."""
    got = {fmi: fmus.get(name) for name, fmi in build_fmu.NATIVE.items()}
    if any(p is None for p in got.values()):
        pytest.skip("the native FMUs were not built (build_fmu.build_native: no C compiler found)")
    return got


def fmi2_callbacks(log):
    """fmpy's fmi2CallbackFunctions whose logger calls ``log(status, category, message)`` (str);
    keep the returned object alive as long as the instance."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)

    def logger(env, name, status, cat, msg):
        log(int(status), cat.decode(), msg.decode())
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.stepFinished = fmi2StepFinishedTYPE()
    return cb


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
