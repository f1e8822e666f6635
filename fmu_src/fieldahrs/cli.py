"""Command line: ``fieldahrs <command> ...`` (also ``python -m fieldahrs <command> ...``).

``bench``, ``faults``, ``fmubench`` and ``soak`` hand the rest of the command line to the ``main(argv)`` of
:mod:`fieldahrs.studies.bench`, :mod:`fieldahrs.studies.campaign`, :mod:`fieldahrs.fmu.fmubench` and
:mod:`fieldahrs.studies.soak` (:data:`FORWARDED`), whose options they take: ``fieldahrs soak --hours 1``
is ``python -m fieldahrs.studies.soak --hours 1``.
"""
from __future__ import annotations

import argparse
import json
import sys

__all__ = ["main", "build_parser", "FORWARDED"]

#: commands whose arguments are parsed by another module's ``main(argv)``: name -> (module, help)
FORWARDED = {
    "bench": ("fieldahrs.studies.bench", "µs per sample of every estimator and the peers "
              "(python -m fieldahrs.studies.bench, the same options)"),
    "fmubench": ("fieldahrs.fmu.fmubench", "FMU doStep cost, co-simulation rate, each target met or not "
                 "(python -m fieldahrs.fmu.fmubench, the same options)"),
    "faults": ("fieldahrs.studies.campaign", "the fault campaign: realistic sensor faults, max error, "
               "time back below 3°, flagged and silent shares per method (python -m fieldahrs.studies.campaign, "
               "the same options)"),
    "soak": ("fieldahrs.studies.soak", "a long survey with faults: errors, P's symmetry and conditioning "
             "per period (python -m fieldahrs.studies.soak, the same options)"),
}

#: the FMU parameters of the reference field, NED, µT, from field_nT's keys
FMU_PARAMS = {"mag_ref_north": "north_nT", "mag_ref_east": "east_nT", "mag_ref_down": "down_nT"}


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose "required" error names an unknown option first.

    argparse checks the required arguments before it reports the unrecognised ones: with a plain
    parser ``fieldahrs --bogus`` answers "the following arguments are required: command" and
    ``fieldahrs geomag --bogus`` "required: --lat, --lon", never naming the mistyped flag.  This
    parser keeps the strings it was given and, when it is about to report missing arguments,
    reports the options among them that it does not know instead.
    """

    _given = ()

    def parse_known_args(self, args=None, namespace=None):
        self._given = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(args, namespace)

    def _unknown(self) -> list:
        """The given strings that look like options and are none of this parser's (nor a
        unique-prefix abbreviation of one, which argparse accepts)."""
        known = [s for s in self._option_string_actions if s.startswith("--")]
        out = []
        for a in self._given:
            if a == "--":
                break
            if not a.startswith("-") or a == "-":
                continue
            try:
                float(a)                      # a negative number is a value
                continue
            except ValueError:
                pass
            name = a.split("=", 1)[0]
            if name in self._option_string_actions:
                continue
            if name.startswith("--") and any(k.startswith(name) for k in known):
                continue
            out.append(a)
        return out

    def error(self, message):
        if message.startswith("the following arguments are required"):
            unknown = self._unknown()
            if unknown:
                message = "unrecognized arguments: " + " ".join(unknown)
        super().error(message)


def _geomag(args) -> int:
    from .sim.geomag import field_nT
    r = field_nT(args.lat, args.lon, args.alt, args.date, args.model)
    if args.fmu_params:
        # µT, the unit of the FMU's parameters and of the estimators' mag_ref; repr keeps every digit
        p = {name: r[key] / 1000.0 for name, key in FMU_PARAMS.items()}
        if args.json:
            print(json.dumps(p))
        else:
            for name, v in p.items():
                print(f"{name}={v!r}")
        return 0
    if args.json:
        print(json.dumps({k: r[k] for k in ("north_nT", "east_nT", "down_nT", "model")}))
    else:
        print(f"model {r['model']}, decimal year {r['decimal_year']:.4f}; NED field in nT "
              f"(the FMU's mag_ref_* take µT = nT / 1000: --fmu-params)")
        print(f"north {r['north_nT']:.1f} nT")
        print(f"east  {r['east_nT']:.1f} nT")
        print(f"down  {r['down_nT']:.1f} nT")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    p = _Parser(prog="fieldahrs", description="Field-measurement attitude estimation tools")
    p.add_argument("--version", action="version", version=f"fieldahrs {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    g = sub.add_parser("geomag", help="geomagnetic field (NED, nT; µT with --fmu-params) from the World Magnetic Model")
    g.add_argument("--lat", type=float, required=True, help="geodetic latitude, degrees")
    g.add_argument("--lon", type=float, required=True, help="longitude, degrees")
    g.add_argument("--alt", type=float, default=0.0, help="altitude above the ellipsoid, m")
    g.add_argument("--date", default=None, help="ISO date YYYY-MM-DD (default today)")
    g.add_argument("--model", default=None, help="WMM2010, WMM2015, WMM2015v2, WMM2020 or WMM2025 (default by date)")
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.add_argument("--fmu-params", action="store_true",
                   help="print the FMU parameters mag_ref_north/east/down in µT (nT / 1000), one "
                        "name=value a line (with --json: one JSON object)")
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
    b.add_argument("--json", action="store_true",
                   help="print {\"trials\": {trial: {method: {total, heading, inclination}}}, \"fmq_loo\": FMQ's "
                        "leave-one-out result (or {\"skipped\": why})}")
    b.add_argument("--methods", default=None,
                   help="comma-separated subset of FM,FMQ,vqf,imufusion,ahrs_ekf,ahrs_madgwick,ahrs_mahony "
                        "(default all; the ahrs peers take most of the time); FMQ's leave-one-out over its "
                        "candidate settings runs with FMQ and at least 2 trials")
    b.set_defaults(func=_broad)
    for name, (_, text) in FORWARDED.items():
        # no options of its own (not even -h): every argument after the name goes to the module
        sub.add_parser(name, help=text, add_help=False)
    p.subcommands = sub.choices          # name -> its parser, for its own usage in errors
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


def _forward(command, argv) -> int:
    __import__(FORWARDED[command][0])
    return sys.modules[FORWARDED[command][0]].main(argv)


def main(argv=None) -> int:
    """Run ``fieldahrs`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status.

    A usage error (argparse's, or ``--help`` / ``--version``) raises SystemExit as argparse does:
    status 2 with the usage and the message on stderr, 0 after the help or version."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if args.command in FORWARDED:
        return _forward(args.command, extra)
    if extra:                            # argparse's message, with the subcommand's usage
        parser.subcommands[args.command].error("unrecognized arguments: " + " ".join(extra))
    try:
        return args.func(args)
    except ValueError as e:
        print(f"fieldahrs {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
