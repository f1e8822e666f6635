"""The Examples sections of the public API, run as doctests."""
import doctest
import importlib

import pytest

MODULES = ["fieldahrs.base", "fieldahrs.front", "fieldahrs.gating", "fieldahrs.metrics", "fieldahrs.sim.faults",
           "fieldahrs.magbias", "fieldahrs.fm", "fieldahrs.ekf", "fieldahrs.sr", "fieldahrs.cf", "fieldahrs.necf",
           "fieldahrs.fmq", "fieldahrs.batch"]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0, f"{name} has no examples"
    assert res.failed == 0
