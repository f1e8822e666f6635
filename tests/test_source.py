"""Every source file compiles without warnings (e.g. an invalid escape in a docstring's maths)."""
import pathlib
import warnings

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILES = sorted(ROOT.glob("fmu_src/**/*.py")) + [ROOT / "build_fmu.py"] + sorted(ROOT.glob("examples/*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_compiles_cleanly(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compile(path.read_text(), str(path), "exec")


def test_the_estimators_import_nothing_but_numpy():
    """The core (`import fieldahrs` and a run of every estimator, interpreted, as without the C
    kernel) loads none of the extras' packages, so `pip install
    fieldahrs` with numpy alone is enough for it."""
    import os
    import subprocess
    import sys
    code = ("import sys, numpy as np, fieldahrs as fa\n"
            "from fieldahrs.sim.synthetic import tumbling\n"
            "m = tumbling(duration=1.0)\n"
            "[fa.run(c(bias_compensation=True), m.gyro, m.acc, m.mag, m.dt) for c in fa.METHODS.values()]\n"
            "bad = [k for k in ('scipy', 'matplotlib', 'fmpy', 'pythonfmu', 'control', 'dask', 'distributed',"
            " 'pygeomag', 'numba', 'llvmlite') if k in sys.modules]\n"
            "print(','.join(bad))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "FIELDAHRS_NATIVE": "0"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"the core imported {out.stdout.strip()}"


def test_numba_is_no_dependency():
    """Issue 15: numba left the dependencies (every extra) and nothing imports it."""
    import pathlib
    import re
    root = pathlib.Path(__file__).resolve().parents[1]
    assert "numba" not in (root / "pyproject.toml").read_text().lower()
    for path in (root / "fmu_src").rglob("*.py"):
        assert not re.search(r"^\s*(import|from)\s+numba", path.read_text(), re.M), path
