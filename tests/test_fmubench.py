"""The FMU benchmark script runs and prints its tables (shape only; its numbers are not asserted)."""
import math
import re

import pytest

from fieldahrs.fmu import fmubench
from fieldahrs.fmu.native_fmu import METHOD_NAMES, find_cc


@pytest.mark.skipif(find_cc() is None, reason="no C compiler: the native rows need one")
def test_fmubench_prints_every_table(fmus, capsys):
    models = fmus["UUVSensors"].parent
    assert fmubench.main(["--models", str(models), "--steps", "200", "--c-steps", "2000",
                          "--cosim-seconds", "1"]) == 0
    out = capsys.readouterr().out
    num = r"\s+\d+\.\d+"
    methods = [rf"C {n} \+ bias" for n in METHOD_NAMES.values()]
    for row in [r"empty C FMU \(fmi2.c, no-op doStep\)", "C FM", r"C FM horizontal \+ bias"] + methods:
        assert re.search(rf"^{row}{num}{num}$", out, re.M), row                  # fmpy loop: µs, × empty C
    assert "C host (tests/chost/fmi_bench.c" in out
    for row in ["empty C FMU", "C FM"] + methods:                                   # every method in C
        assert re.search(rf"^{row}{num}{num}{num}{num}$", out, re.M), row
    assert re.search(r"^AttitudeEstimator\.fmu, C host \(dlopen included\)\s+\d+\.\d+ ms$", out, re.M)
    assert re.search(r"^AttitudeEstimator\.fmu, fmpy\s+\d+\.\d+ ms$", out, re.M)
    assert re.search(rf"^AttitudeEstimator\.fmu{num}{num}$", out, re.M)            # all, less win64
    assert "pythonfmu" not in out and "AttitudeEstimatorPy" not in out
    assert out.count("macro steps/s") == 1


def test_c_host_runs_every_method_with_its_own_result(fmus, tmp_path):
    """fmi_bench sets ``method``: each method's last roll/pitch/yaw differ from FM's (the parameter
    reached the FMU) and the run ends with a status word (no failure)."""
    if find_cc() is None:
        pytest.skip("no C compiler")
    exe = fmubench.build_c_host(tmp_path)
    res = {m: fmubench.time_c_host(exe, fmus["AttitudeEstimator"], 300, bias=True, method=m) for m in METHOD_NAMES}
    assert all(r["status"] >= 0 and all(math.isfinite(x) for x in r["last"]) for r in res.values())
    assert len({r["last"] for r in res.values()}) == len(METHOD_NAMES), res   # six different estimators
