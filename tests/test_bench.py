"""The benchmark script runs and reports every method (its numbers are not asserted)."""
import json
import math

import pytest

from fieldahrs.studies import bench
def test_bench_reports_all_methods(capsys):
    assert bench.main(["--samples", "300", "--repeat", "1", "--json", "--batch", "20"]) == 0
    c = capsys.readouterr()
    d = json.loads(c.out)
    assert "bench:" not in c.err                                # --json: no progress
    for label in ("FM run()", "FM + bias run()", "FM BatchFM M=20", "FM + bias BatchFM M=20"):
        assert d[label]["us_per_sample"] > 0, label
    assert d["batch"]["FM"]["steps_per_s"] > 0
    for label, _, _ in bench.OURS:
        assert d[label]["us_per_sample"] > 0 and math.isfinite(d[label]["us_per_sample"])
    assert {"ahrs EKF", "ahrs Mahony", "ahrs Madgwick", "imufusion", "vqf"} <= set(d)


def test_bench_reports_each_row_on_stderr_as_it_goes(capsys):
    """Without --json each row's name and result go to stderr, one line a row, in the order of
    the table; stdout has the table alone."""
    assert bench.main(["--samples", "300", "--repeat", "1", "--no-peers", "--batch", "20", "--first-use", "1"]) == 0
    c = capsys.readouterr()
    lines = c.err.splitlines()
    assert all(ln.startswith("bench: ") for ln in lines), lines
    names = [ln[len("bench: "):].split(" ... ")[0] for ln in lines]
    ours = [f"{label} step()" for label, _, _ in bench.OURS]
    assert names[:len(ours)] == ours
    assert {"FM run()", "FM + bias run()", "FMQ run()", "FM BatchFM M=20", "FM + bias BatchFM M=20"} <= set(names)
    assert names[-1].startswith("first use, fresh process (1 ")
    for ln in lines[:len(ours)]:
        assert float(ln.split(" ... ")[1].removesuffix(" µs/sample")) > 0, ln
    assert "bench:" not in c.out and "µs per sample, 300 samples" in c.out


def test_progress_names_a_row_before_it_runs():
    """The row's name is written (and flushed) when it starts, its result when it is done."""
    import io
    buf = io.StringIO()
    done = bench.progress_to(buf)("FM + bias step()")
    assert buf.getvalue() == "bench: FM + bias step() ..."
    done("0.820 µs/sample")
    assert buf.getvalue() == "bench: FM + bias step() ... 0.820 µs/sample\n"


def test_native_times_every_calling_convention_and_method(capsys):
    """--native: the C step by each calling convention and every method's run, C and interpreted."""
    from fieldahrs import native
    if not native.AVAILABLE:
        pytest.skip(native.REASON)
    assert bench.main(["--native", "--samples", "10000", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["samples"] == 10000 and all(v["FM"] > 0 and v["FM+bias"] > 0 for v in d["calls_us"].values())
    assert set(d["methods_us"]) == {m + b for m in ("FM", "EKF", "SR", "CF", "NECF") for b in ("", " + bias")}


def test_native_refuses_too_few_samples():
    with pytest.raises(SystemExit) as e:
        bench.main(["--native", "--samples", "500"])
    assert e.value.code == 2
