"""The benchmark script runs and reports every method (its numbers are not asserted)."""
import json
import math

from fieldahrs.studies import bench
def test_bench_reports_all_methods(capsys):
    assert bench.main(["--samples", "300", "--repeat", "1", "--json", "--batch", "20"]) == 0
    d = json.loads(capsys.readouterr().out)
    for label in ("FM run()", "FM + bias run()", "FM BatchFM M=20", "FM + bias BatchFM M=20"):
        assert d[label]["us_per_sample"] > 0, label
    assert d["batch"]["FM"]["steps_per_s"] > 0
    for label, _, _ in bench.OURS:
        assert d[label]["us_per_sample"] > 0 and math.isfinite(d[label]["us_per_sample"])
    assert {"ahrs EKF", "ahrs Mahony", "ahrs Madgwick", "imufusion", "vqf"} <= set(d)
