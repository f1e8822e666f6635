"""Command line: ``fieldahrs <command> ...``."""
from __future__ import annotations

import argparse
import json
import sys

__all__ = ["main"]


def _geomag(args) -> int:
    from .sim.geomag import field_nT
    r = field_nT(args.lat, args.lon, args.alt, args.date, args.model)
    if args.json:
        print(json.dumps({k: r[k] for k in ("north_nT", "east_nT", "down_nT", "model")}))
    else:
        print(f"model {r['model']}, decimal year {r['decimal_year']:.4f}")
        print(f"north {r['north_nT']:.1f} nT")
        print(f"east  {r['east_nT']:.1f} nT")
        print(f"down  {r['down_nT']:.1f} nT")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fieldahrs", description="Field-measurement attitude estimation tools")
    sub = p.add_subparsers(dest="command", required=True)
    g = sub.add_parser("geomag", help="geomagnetic field (NED, nT) from the World Magnetic Model")
    g.add_argument("--lat", type=float, required=True, help="geodetic latitude, degrees")
    g.add_argument("--lon", type=float, required=True, help="longitude, degrees")
    g.add_argument("--alt", type=float, default=0.0, help="altitude above the ellipsoid, m")
    g.add_argument("--date", default=None, help="ISO date YYYY-MM-DD (default today)")
    g.add_argument("--model", default=None, help="WMM2010, WMM2015, WMM2015v2, WMM2020 or WMM2025 (default by date)")
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.set_defaults(func=_geomag)
    a = sub.add_parser("analyse", help="linearised observability, stability and tuning (python-control)")
    a.add_argument("--scenario", action="append", choices=["exp1_circle", "exp2_circle", "exp2_rectangle", "static"],
                   help="also report the bias-filter observability for this simulated scenario (repeatable)")
    a.add_argument("--out", default=None, help="folder for the PNG plots")
    a.set_defaults(func=_analyse)
    r = sub.add_parser("reproduce", help="the paper's Tables 3-5 and Figures 4, 5, 8 as Monte Carlo studies")
    r.add_argument("what", nargs="?", default="all", choices=["exp1", "exp2", "timing", "all"])
    r.add_argument("--runs", type=int, default=8, help="seeds per study (mean ± std over them)")
    r.add_argument("--out", default="out/reproduce")
    r.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    r.add_argument("--workers", type=int, default=2, help="local cluster size when no --scheduler")
    r.set_defaults(func=_reproduce)
    b = sub.add_parser("broad", help="FM, FMQ and the peers on the BROAD recordings (real data, optical truth)")
    b.add_argument("--data", default=None, help="folder with the BROAD .mat trials (default ../shared/data/broad)")
    b.add_argument("--out", default=None, help="also write the tables as Markdown, with the commit and machine, "
                   "to this file (e.g. docs/results/broad.md)")
    b.add_argument("--json", action="store_true", help="print {trial: {method: {total, heading, inclination}}}")
    b.set_defaults(func=_broad)
    return p


def _broad(args) -> int:
    from .studies.broad import main_cli
    return main_cli(args)


def _reproduce(args) -> int:
    if args.runs < 1:
        print("fieldahrs reproduce: error: --runs must be at least 1", file=sys.stderr)
        return 2
    from .studies.experiments import main_cli
    return main_cli(args)


def _analyse(args) -> int:
    from .studies.analysis import main_cli
    return main_cli(args)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as e:
        print(f"fieldahrs {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
