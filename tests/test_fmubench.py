"""The FMU benchmark script runs and prints its tables (shape only; its numbers are not asserted)."""
import re

import pytest

from fieldahrs import fmubench
from fieldahrs.native_fmu import find_cc


@pytest.mark.skipif(find_cc() is None, reason="no C compiler: the native rows need one")
def test_fmubench_prints_every_table(fmus, capsys):
    models = fmus["UUVSensors"].parent
    assert fmubench.main(["--models", str(models), "--steps", "200", "--c-steps", "2000",
                          "--cosim-seconds", "1", "--no-fresh-startup"]) == 0
    out = capsys.readouterr().out
    num = r"\s+\d+\.\d+"
    for row in ("empty pythonfmu FMU", "empty FMU on fieldahrs glue", r"empty C FMU \(fmi2.c, no-op doStep\)",
                r"C FM \+ bias \(AttitudeEstimator\)", r"C FM \(AttitudeEstimator\)", r"FM \+ bias \(default\)",
                r"SR \+ bias"):
        assert re.search(rf"^{row}{num}{num}{num}$", out, re.M), row
    assert "C host (tests/chost/fmi_bench.c" in out
    for row in ("empty C FMU", r"C FM \+ bias", "C FM"):
        assert re.search(rf"^{row}\s+{num}{num}{num}{num}$".replace(r"\s+\s+", r"\s+"), out, re.M), row
    assert re.search(r"^AttitudeEstimator\.fmu, C host \(dlopen included\)\s+\d+\.\d+ ms$", out, re.M)
    assert re.search(r"^AttitudeEstimator\.fmu, fmpy\s+\d+\.\d+ ms$", out, re.M)
    assert re.search(r"^AttitudeEstimator\.fmu\s+\d+\.\d+ kB$", out, re.M)
    assert out.count("macro steps/s") == 2
