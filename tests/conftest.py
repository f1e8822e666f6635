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
def fmus(tmp_path_factory):
    """The FMUs and the SSP, built once per test session into a temporary folder; the native
    estimator FMUs under the keys of ``build_fmu.NATIVE`` (absent without a C compiler: their
    tests skip)."""
    d = tmp_path_factory.mktemp("models")
    paths = {m: build_fmu.build(m, d) for m in build_fmu.MODELS}
    paths.update(build_fmu.build_native(d, log=lambda msg: print(f"\nconftest: {msg}")))
    if "AttitudeEstimator" in paths:          # the SSP holds the native estimator
        paths["ssp"] = build_fmu.write_ssp(d)
    return paths


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
