import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import fieldahrs as fa

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import build_fmu  # noqa: E402

#: every method of the list (fieldahrs_methods.h): FM, EKF, CF, NECF, SR, FMQ and any added since
ALL = list(fa.METHODS.values())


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


# ------------------------------------------------------------------ the native estimator FMUs' tests
# (test_native_fmu*.py; computed once a session for all of them; test_chost.py has its own reference)
@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    """Inputs and the interpreted library's outputs (FIELDAHRS_NATIVE=0, in a fresh process)."""
    from _fmu_helpers import CASES, REFERENCE
    d = tmp_path_factory.mktemp("reference")
    env = dict(os.environ, FIELDAHRS_NATIVE="0")
    out = subprocess.run([sys.executable, "-c", REFERENCE, str(d),
                          json.dumps({k: (v[1], v[2]) for k, v in CASES.items()})],
                         capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    refs = {k: np.load(d / f"{k}.npy") for k in CASES}
    refs["_inputs"] = {"clean": np.load(d / "inputs.npy"), "glitch": np.load(d / "inputs_glitch.npy")}
    return refs["_inputs"]["clean"], refs


@pytest.fixture(scope="session")
def biased():
    """40 s of tumbling at 100 Hz with the gyro biased by TRUE_GYRO_BIAS and a little noise."""
    from _fmu_helpers import H, TRUE_GYRO_BIAS
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=40.0, amplitude=0.3)
    assert m.dt == H
    rng = np.random.default_rng(18)
    return np.hstack([m.gyro + TRUE_GYRO_BIAS + rng.normal(scale=0.002, size=m.gyro.shape),
                      m.acc + rng.normal(scale=0.02, size=m.acc.shape), m.mag + rng.normal(scale=0.2, size=m.mag.shape)])
