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


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
