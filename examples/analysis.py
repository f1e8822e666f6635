"""Linearised observability, stability and tuning of the FM filter (python-control): prints the
report and saves the plots (observability vs pitch, bias observability in the paper's scenarios,
Bode of the equivalent complementary filter) to out/analysis/.

    python examples/analysis.py
"""
import pathlib

from fieldahrs.studies.analysis import plots, report
from fieldahrs.sim.vehicle import scenario

out = pathlib.Path(__file__).resolve().parents[1] / "out" / "analysis"
out.mkdir(parents=True, exist_ok=True)
gyros = {name: scenario(name).omega for name in ("exp1_circle", "exp2_circle", "exp2_rectangle")}
print(report(gyros))
for p in plots(out, gyros):
    print(f"saved {p}")
