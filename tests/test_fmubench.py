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
    verdict = r"  (met|NOT MET)"
    assert re.search(rf"^AttitudeEstimator\.fmu, C host \(dlopen included\)\s+\d+\.\d+ ms{verdict}$", out, re.M)
    assert re.search(rf"^AttitudeEstimator\.fmu, fmpy\s+\d+\.\d+ ms{verdict}$", out, re.M)
    assert re.search(rf"^AttitudeEstimator\.fmu{num}{num}{verdict} \([\d,]+ bytes\)$", out, re.M)  # all, less win64
    assert re.search(r"^targets: (all \d+ met|\d+ of \d+ met; NOT MET: .+)$", out, re.M)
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


def _res(fmpy_fm=1.2, chost_fm=0.6, chost_fmq=1.1, startup_ms=(15.4, 0.9), size=150_000):
    """A made-up measurement as main() gathers it (no timing): the values set the verdicts."""
    c = {"p50_us": 0.0, "p999_us": 1.0, "max_us": 9.0, "mean_us": 0.5, "clock_us": 0.02}
    return {"estimator_us_per_step": {fmubench.EMPTY_ROW: 10.0, "C FM + bias": 10.0 * fmpy_fm, "C FM": 11.0},
            "c_host": {"empty C FMU": dict(c, p50_us=0.1), "C FM + bias": dict(c, p50_us=chost_fm),
                       "C FMQ + bias": dict(c, p50_us=chost_fmq), "C FM": dict(c, p50_us=0.5)},
            "startup_s": {"AttitudeEstimator.fmu, fmpy": startup_ms[0] / 1e3,
                          "AttitudeEstimator.fmu, C host (dlopen included)": startup_ms[1] / 1e3},
            "sizes_bytes": {"EmptyC.fmu": (300_000, 300_000), "AttitudeEstimator.fmu": (size + 70_000, size),
                            "UUVSensors.fmu": (900_000, 900_000)},
            "cosimulation": {"macro_steps_per_s": 5e4, "real_time_factor": 500.0, "us_per_macro_step": 20.0}}


def _report(res):
    return fmubench.format_report(res, 200, 2000, 1.0).splitlines()


def test_each_target_line_says_met_or_not():
    """15.4 ms against the 10 ms instantiation target is NOT MET, on its row and in the last line,
    which names it; the other targets met say so; the FMUs without a size target get no verdict."""
    lines = _report(_res())
    row = next(ln for ln in lines if ln.startswith("AttitudeEstimator.fmu, fmpy"))
    assert row.endswith("15.40 ms  NOT MET")
    assert next(ln for ln in lines if ln.startswith("AttitudeEstimator.fmu, C host")).endswith("0.90 ms  met")
    assert "  (target: C FM + bias ≤ 1.3× the empty C FMU: 1.20×, met)" in lines
    assert "  (targets: FM + bias ≤ 1 µs median: 0.600 µs, met; FMQ ≤ 2 µs: 1.100 µs, met)" in lines
    size = next(ln for ln in lines if ln.startswith("AttitudeEstimator.fmu "))
    assert size.endswith("  met (150,000 bytes)")
    assert not any(ln.startswith(("EmptyC.fmu", "UUVSensors.fmu")) and "met" in ln for ln in lines)
    assert lines[-1] == ("targets: 5 of 6 met; NOT MET: instantiation to the first doStep, "
                         "AttitudeEstimator.fmu, fmpy 15.40 ms > 10 ms")


@pytest.mark.parametrize("kw,unmet", [
    ({"fmpy_fm": 1.31}, "fmpy loop: C FM + bias / empty C FMU 1.31× > 1.3×"),
    ({"chost_fm": 1.001}, "C host: FM + bias median 1.001 µs > 1 µs"),
    ({"chost_fmq": 2.5}, "C host: FMQ + bias median 2.500 µs > 2 µs"),
    ({"size": 200_001}, "size less win64, AttitudeEstimator.fmu 200,001 bytes > 200,000 bytes"),
])
def test_every_target_can_fail(kw, unmet):
    lines = _report(_res(startup_ms=(9.9, 0.9), **kw))
    assert lines[-1] == f"targets: 5 of 6 met; NOT MET: {unmet}"
    assert sum("NOT MET" in ln for ln in lines) == 2              # its own line and the summary


def test_all_met_and_the_limits_are_inclusive():
    lines = _report(_res(fmpy_fm=1.3, chost_fm=1.0, chost_fmq=2.0, startup_ms=(10.0, 10.0), size=200_000))
    assert lines[-1] == "targets: all 6 met" and not any("NOT MET" in ln for ln in lines)


def test_targets_leave_out_what_was_not_measured():
    """Without the C host (no compiler) its targets are not measured, not failed."""
    res = _res(startup_ms=(5.0, 5.0))
    res["c_host"] = {}
    del res["startup_s"]["AttitudeEstimator.fmu, C host (dlopen included)"]
    names = [t["target"] for t in fmubench.targets(res)]
    assert not any(n.startswith("C host") for n in names) and len(names) == 3
    assert _report(res)[-1] == "targets: all 3 met"
