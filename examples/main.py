"""Main job: build the FMUs that are missing or stale, co-simulate UUVSensors -> AttitudeEstimator
with fmpy, print the paper's statistics and the dead-reckoned end point, and save a yaw plot (like
the paper's Fig. 4) and the results CSV.

    python examples/main.py [--scenario exp1_circle] [--stop-time S] [--method 1..6] [--no-bias]
                            [--seed N] [--out out] [--csv-rate HZ | --full-rate] [--realtime]

The FMUs of ``models/`` are reused when their stamped inputs hash matches their sources
(``build_fmu.ensure``); the CSV holds every 10th macro step (10 Hz of the 100 Hz run, about 13 MB
for the whole exp1 run) unless ``--csv-rate`` or ``--full-rate`` asks otherwise.
"""
from __future__ import annotations

import argparse
import os
import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import build_fmu  # noqa: E402
from fieldahrs.fmu.cosim import CoSimulation  # noqa: E402
from fieldahrs.fmu.native_fmu import METHOD_NAMES  # noqa: E402
from fieldahrs.sim.sensors import POOL_FIELDS  # noqa: E402
from fieldahrs.studies.study import SCENARIO_DEFAULTS  # noqa: E402

#: the macro step (s): one filter step per sample of the 100 Hz sensors
STEP = 0.01
#: rows per simulated second of the results CSV by default
CSV_RATE = 10.0


def ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th, ..., 11th, 12th, 13th, ..., 21st."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def csv_every(rate_hz: float, step: float = STEP) -> int:
    """The macro steps per CSV row for ``rate_hz`` rows per second; ValueError unless it divides
    the macro rate (1/step)."""
    macro = 1.0 / step
    if not (rate_hz > 0 and math.isfinite(rate_hz)) or rate_hz > macro * (1 + 1e-9):
        raise ValueError(f"--csv-rate must be in (0, {macro:g}] Hz (the macro rate), got {rate_hz:g}")
    every = round(macro / rate_hz)
    if abs(macro / rate_hz - every) > 1e-6 * every:
        raise ValueError(f"--csv-rate {rate_hz:g} Hz does not divide the {macro:g} Hz macro rate "
                         f"(e.g. {macro:g}, {macro / 2:g}, {macro / 10:g}, {macro / 100:g})")
    return every


def csv_note(every: int, step: float = STEP) -> str:
    """The CSV's rate in words, e.g. ``10 Hz, every 10th of 100 Hz steps``."""
    macro = 1.0 / step
    if every == 1:
        return f"{macro:g} Hz, every macro step"
    return f"{macro / every:g} Hz, every {ordinal(every)} of {macro:g} Hz steps"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="exp1_circle", choices=sorted(SCENARIO_DEFAULTS))
    p.add_argument("--stop-time", type=float, default=None, help="s (default: the whole scenario)")
    p.add_argument("--method", type=int, default=1, choices=sorted(METHOD_NAMES), metavar="{1..6}",
                   help=", ".join(f"{i}={n}" for i, n in METHOD_NAMES.items()))
    p.add_argument("--no-bias", action="store_true", help="switch the magnetometer bias filter off")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=str(ROOT / "out"))
    rate = p.add_mutually_exclusive_group()
    rate.add_argument("--csv-rate", type=float, default=CSV_RATE, metavar="HZ",
                      help=f"rows per simulated second in the results CSV (default {CSV_RATE:g}: every "
                           f"{ordinal(round(1 / STEP / CSV_RATE))} macro step; it must divide {1 / STEP:g} Hz)")
    rate.add_argument("--full-rate", action="store_true",
                      help=f"every macro step in the CSV ({1 / STEP:g} Hz; ~130 MB for the whole exp1 run)")
    p.add_argument("--realtime", action="store_true", help="pace to the wall clock (HIL style)")
    args = p.parse_args(argv)
    try:
        every = 1 if args.full_rate else csv_every(args.csv_rate)
    except ValueError as e:
        p.error(str(e))
    if args.stop_time is not None and not args.stop_time >= STEP:
        p.error(f"--stop-time must be at least one macro step ({STEP:g} s), got {args.stop_time:g}")
    if args.seed < 0:
        p.error(f"--seed must be a non-negative integer, got {args.seed}")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    models = ROOT / "models"
    built = build_fmu.ensure(models)
    if "AttitudeEstimator" not in built:
        sys.exit("the main job needs models/AttitudeEstimator.fmu, which needs a C compiler (set CC or install gcc)")
    imu, dvl, pool = SCENARIO_DEFAULTS[args.scenario]
    field = POOL_FIELDS[pool]
    sensors = {"scenario": args.scenario, "sensor_preset": imu, "dvl_preset": dvl, "seed": args.seed,
               **{f"mag_field_{n}": v for n, v in zip(("north", "east", "down"), field)}}
    estimator = {"method": args.method, "bias_compensation": not args.no_bias,
                 **{f"mag_ref_{n}": v for n, v in zip(("north", "east", "down"), field)}}
    # the native AttitudeEstimator.fmu (no Python inside), which runs every method
    cs = CoSimulation(models / "UUVSensors.fmu", models, sensors, estimator, step=STEP)
    print(f"estimator FMU: {cs.estimator_path.name}")
    if args.stop_time is None:
        from fieldahrs.sim.vehicle import scenario
        args.stop_time = scenario(args.scenario).duration
    r = cs.run(stop_time=args.stop_time, realtime=args.realtime)
    print()
    print(r.report())
    png = r.plot(out / f"cosim_{args.scenario}_yaw.png")
    csv_path = r.to_csv(out / f"cosim_{args.scenario}.csv", every=every)
    print(f"plot saved to {png}\nresults ({csv_note(every)}) saved to {csv_path}")


if __name__ == "__main__":
    code = main() or 0
    # The sensor FMU is a PythonFMU FMU, which runs inside this interpreter; its library has been
    # seen to corrupt the heap at interpreter exit now and then (an abort, "corrupted double-linked
    # list", after all the output was written; PythonFMU issue 228).  Everything is written and
    # closed here, so the process ends without the interpreter's finalisation.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
