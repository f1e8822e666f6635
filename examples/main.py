"""Main job: build the FMUs, co-simulate UUVSensors -> AttitudeEstimator with fmpy, print the
paper's statistics and the dead-reckoned end point, and save a yaw plot (like the paper's Fig. 4).

    python examples/main.py [--scenario exp1_circle] [--stop-time S] [--out out] [--realtime]
"""
from __future__ import annotations

import argparse
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import build_fmu  # noqa: E402
from fieldahrs.fmu.cosim import CoSimulation  # noqa: E402
from fieldahrs.sim.sensors import POOL_FIELDS  # noqa: E402
from fieldahrs.studies.study import SCENARIO_DEFAULTS  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="exp1_circle", choices=sorted(SCENARIO_DEFAULTS))
    p.add_argument("--stop-time", type=float, default=None, help="default: the whole scenario")
    p.add_argument("--method", type=int, default=1, help="1=FM, 2=EKF, 3=CF, 4=NECF, 5=SR, 6=FMQ")
    p.add_argument("--no-bias", action="store_true", help="switch the magnetometer bias filter off")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=str(ROOT / "out"))
    p.add_argument("--realtime", action="store_true", help="pace to the wall clock (HIL style)")
    args = p.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    models = ROOT / "models"
    for m in build_fmu.MODELS:
        print(f"built {build_fmu.build(m, models)}")
    for p_ in build_fmu.build_native(models).values():
        print(f"built {p_}")
    imu, dvl, pool = SCENARIO_DEFAULTS[args.scenario]
    field = POOL_FIELDS[pool]
    sensors = {"scenario": args.scenario, "sensor_preset": imu, "dvl_preset": dvl, "seed": args.seed,
               **{f"mag_field_{n}": v for n, v in zip(("north", "east", "down"), field)}}
    estimator = {"method": args.method, "bias_compensation": not args.no_bias,
                 **{f"mag_ref_{n}": v for n, v in zip(("north", "east", "down"), field)}}
    print(f"built {build_fmu.write_ssp(models, estimator_params=estimator)}")
    # the native AttitudeEstimator.fmu (no Python inside), which runs every method
    cs = CoSimulation(models / "UUVSensors.fmu", models, sensors, estimator)
    print(f"estimator FMU: {cs.estimator_path.name}")
    if args.stop_time is None:
        from fieldahrs.sim.vehicle import scenario
        args.stop_time = scenario(args.scenario).duration
    r = cs.run(stop_time=args.stop_time, realtime=args.realtime)
    print(f"\nscenario {args.scenario}, sensors {imu} + {dvl}, method {args.method}, "
          f"bias compensation {'off' if args.no_bias else 'on'}, seed {args.seed}")
    print(r.report())
    png = r.plot(out / f"cosim_{args.scenario}_yaw.png")
    csv_path = out / f"cosim_{args.scenario}.csv"
    r.to_csv(csv_path)
    print(f"plot saved to {png}\nresults saved to {csv_path}")


if __name__ == "__main__":
    main()
