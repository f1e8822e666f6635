"""Speed of the FMUs: estimator doStep cost and the two-FMU co-simulation rate.

``fieldahrs fmubench [--models DIR] [--steps N] [--c-steps N] [--json]`` (or ``python -m fieldahrs.fmu.fmubench``)

The targets (speed, start-up, size), side by side in one run (:data:`TARGETS`; each printed with
its verdict, ``met`` or ``NOT MET``, and the unmet ones named at the end: a benchmark, not a test,
so the exit status is 0 either way):

* C host (``tests/chost/fmi_bench.c``, compiled here; no Python in it) on the native
  ``AttitudeEstimator.fmu`` (FMI 2.0): p50, p99.9 and max per macro step (one ``fmi2SetReal`` of
  the 9 inputs, ``fmi2DoStep``, one ``fmi2GetReal`` of the 13 outputs, one ``fmi2GetInteger`` of
  ``status``) over ``--c-steps`` (default 1 million) steps, each method with bias compensation
  and FM without, next to an *empty* C FMU with the same interface: the same FMI 2.0 glue (``fmi2.c``) and model
  (``model.c``, ``values.c`` ...: variables, sets, gets) with a no-op ``fa_model_do_step`` (:func:`build_empty_c`);
* the same macro step from an fmpy ``FMU2Slave`` loop (estimator vs the empty C FMU, same run);
* instantiation to the first completed doStep (C host: dlopen included; fmpy: extract and
  modelDescription parse included) and FMU sizes (with and without the win64 binary);
* macro steps per second of the UUVSensors -> AttitudeEstimator co-simulation at 100 Hz
  (:class:`fieldahrs.fmu.cosim.CoSimulation`, what the main job runs) and the real-time factor.

The C host and fmpy rows cover every method of the native FMU (all six), with bias compensation
and, for FM, without.

FMUs are taken from ``--models`` (default ``models/``) and built there first if missing.
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import statistics
import sys
import tempfile
import time

import numpy as np

from .cosim import CONNECTED, ESTIMATOR_OUTPUTS, CoSimulation, Fmu, _RealPort
from ..sim.synthetic import tumbling

__all__ = ["build_empty_c", "build_c_host", "time_c_host", "time_estimator", "startup_fmpy",
           "TARGETS", "targets", "format_report", "main"]

ROOT = pathlib.Path(__file__).resolve().parents[3]
C_HOST = ROOT / "tests" / "chost" / "fmi_bench.c"

#: the empty C model: model.c compiled with its fa_model_do_step renamed away, this one linked instead
_EMPTY_STEP_C = """/* the benchmark's empty model step: the model's variables, sets and gets, no computation */
#include "model.h"
fa_status fa_model_do_step(fa_model *m, double t, double h)
{
    m->s.time = t + h;
    return FA_OK;
}
"""

def build_empty_c(dest, cc=None) -> pathlib.Path:
    """An FMI 2.0 FMU with AttitudeEstimator's modelDescription and glue whose doStep does nothing.

    Compiled from the same units as the native FMU (``fmi2.c``, ``model.c``, ``values.c`` ...: so
    sets, gets and the life cycle are the real ones), with ``-Dfa_model_do_step=...`` on ``model.c``
    only and a stub ``fa_model_do_step`` in its place: the cost of the FMI interface alone.
    """
    import subprocess
    import zipfile
    from . import native_fmu as nf
    cc = cc or nf.find_cc()
    if not cc:
        raise RuntimeError("no C compiler found")
    dest = pathlib.Path(dest)
    with tempfile.TemporaryDirectory(prefix="fieldahrs_empty_") as tmp:
        tmp = pathlib.Path(tmp)
        src = tmp / "sources"
        nf._sources(src, 2)
        (src / "empty_step.c").write_text(_EMPTY_STEP_C)
        objs = []
        units = [(u, ["-Dfa_model_do_step=fa__unused_do_step"] if u == "model.c" else []) for u in nf.UNITS[2]]
        for unit, extra in (*units, ("empty_step.c", [])):
            o = tmp / (unit[:-2] + ".o")
            subprocess.run([cc, *nf.CFLAGS, *extra, "-I", str(src), "-c", "-o", str(o), str(src / unit)],
                           check=True, capture_output=True, text=True)
            objs.append(str(o))
        so = tmp / "binaries" / "linux64" / f"{nf.MODEL}.so"
        so.parent.mkdir(parents=True)
        subprocess.run([cc, "-shared", "-o", str(so), *objs, "-lm"], check=True, capture_output=True, text=True)
        (tmp / "modelDescription.xml").write_text(nf.model_description(2))
        out = dest / "EmptyC.fmu"
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(tmp / "modelDescription.xml", "modelDescription.xml")
            z.write(so, f"binaries/linux64/{nf.MODEL}.so")
    return out


def build_c_host(dest, cc=None) -> pathlib.Path:
    """Compile ``tests/chost/fmi_bench.c`` into ``dest``; returns the executable."""
    import subprocess
    from . import native_fmu as nf
    cc = cc or nf.find_cc()
    if not cc or not C_HOST.exists():
        raise RuntimeError("no C compiler or no tests/chost/fmi_bench.c (a source checkout is needed)")
    exe = pathlib.Path(dest) / "fmi_bench"
    subprocess.run([cc, "-O2", "-std=c99", "-o", str(exe), str(C_HOST), "-ldl", "-lm"], check=True,
                   capture_output=True, text=True)
    return exe


def time_c_host(exe, fmu, steps=1_000_000, bias=None, method=None) -> dict:
    """Run the C host on a native FMI 2.0 FMU; returns its key=value line as a dict (times in µs).

    ``bias``: set ``bias_compensation`` (None: leave the FMU's default); ``method``: set
    ``method`` (None: leave it)."""
    import subprocess
    import zipfile
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with tempfile.TemporaryDirectory(prefix="fieldahrs_chost_") as tmp:
        with zipfile.ZipFile(fmu) as z:
            z.extractall(tmp)
        so = pathlib.Path(tmp) / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
        args = [str(exe), str(so), tmp, md.guid, str(steps), str(-1 if bias is None else int(bias)),
                str(vr["bias_compensation"]), *[str(vr[n]) for n in CONNECTED + ESTIMATOR_OUTPUTS],
                str(vr["status"])]
        if method is not None:
            args += [str(int(method)), str(vr["method"])]
        out = subprocess.run(args, capture_output=True, text=True, timeout=600)
    if out.returncode:
        raise RuntimeError(f"fmi_bench failed ({out.returncode}): {out.stderr}")
    d = dict(kv.split("=", 1) for kv in out.stdout.split())
    res = {k[:-3] + "_us": float(d[k]) / 1e3 for k in ("p50_ns", "p999_ns", "max_ns", "mean_ns", "clock_ns")}
    res["startup_us"] = float(d["startup_us"])
    res["status"] = int(d["status"])
    res["last"] = tuple(float.fromhex(d[k]) for k in ("roll", "pitch", "yaw"))   # the last outputs
    return res


def startup_fmpy(path, params=None) -> float:
    """Seconds from nothing to the first completed doStep through fmpy (extract, parse,
    instantiate, initialise, one step)."""
    t = time.perf_counter()
    f = Fmu(path, "start", params)
    f.initialise()
    f.fmu.doStep(0.0, 0.01)
    dt = time.perf_counter() - t
    f.close()
    return dt


def time_estimator(path, params=None, steps=20000, repeat=3) -> float:
    """Median µs per macro step: set 9 inputs, doStep, get 13 Reals and the status."""
    from fmpy.fmi2 import fmi2Integer, fmi2ValueReference
    m = tumbling(duration=steps * 0.01, mag_bias=(6.0, -4.0, 9.0))
    inputs = np.ascontiguousarray(np.hstack([m.gyro, m.acc, m.mag]))
    res = []
    for _ in range(repeat):
        f = Fmu(path, "bench", params)
        f.initialise()
        port_in = _RealPort(f, CONNECTED)
        port_out = _RealPort(f, ESTIMATOR_OUTPUTS)
        st_vr = (fmi2ValueReference * 1)(f.vars["status"].valueReference)
        st = (fmi2Integer * 1)()
        fmu = f.fmu
        bufs = [(port_in.values._type_ * 9)(*row) for row in inputs.tolist()]
        t0 = time.perf_counter()
        for k in range(steps):
            port_in.set(bufs[k])
            fmu.fmi2DoStep(fmu.component, k * 0.01, 0.01, 1)
            port_out.get()
            fmu.fmi2GetInteger(fmu.component, st_vr, 1, st)
        res.append((time.perf_counter() - t0) / steps * 1e6)
        f.close()
    return statistics.median(res)


def _size_without_win64(path) -> int:
    """The FMU's size less its compressed win64 binary (FMI 2.0 ``binaries/win64/``, FMI 3.0
    ``binaries/x86_64-windows/``): what the 200 kB limit of test_native_fmu applies to."""
    import zipfile
    with zipfile.ZipFile(path) as z:
        win = sum(i.compress_size for i in z.infolist()
                  if i.filename.startswith(("binaries/win64/", "binaries/x86_64-windows/")))
    return path.stat().st_size - win


#: the row of the empty C FMU in the fmpy loop's table
EMPTY_ROW = "empty C FMU (fmi2.c, no-op doStep)"
#: the FMUs the size target is for (the native estimator FMUs; test_native_fmu's limit)
SIZED = ("AttitudeEstimator.fmu", "AttitudeEstimator_fmi3.fmu")
#: the limits: fmpy loop's C FM + bias over the empty C FMU; the C host's median µs of FM + bias
#: and of FMQ + bias; ms from nothing to the first doStep; bytes of a native FMU less its win64 binary
TARGETS = {"fmpy_ratio": 1.3, "chost_fm_us": 1.0, "chost_fmq_us": 2.0, "startup_ms": 10.0, "size_bytes": 200_000}


def targets(res) -> list:
    """Each target of :data:`TARGETS` that ``res`` measured, with its verdict.

    ``res`` is what ``--json`` prints: ``estimator_us_per_step``, ``c_host``, ``startup_s`` and
    ``sizes_bytes`` (as :func:`main` measures them).  Returns a list of dicts ``{"target",
    "value", "limit", "unit", "met"}`` in the order the report prints them; a target whose
    measurement is absent (no C host, an FMU not built) is left out.
    """
    out = []

    def add(name, value, limit, unit):
        out.append({"target": name, "value": value, "limit": limit, "unit": unit, "met": value <= limit})
    rows, chost = res.get("estimator_us_per_step", {}), res.get("c_host", {})
    if "C FM + bias" in rows and EMPTY_ROW in rows:
        add("fmpy loop: C FM + bias / empty C FMU", rows["C FM + bias"] / rows[EMPTY_ROW], TARGETS["fmpy_ratio"], "×")
    for case, key in (("C FM + bias", "chost_fm_us"), ("C FMQ + bias", "chost_fmq_us")):
        if case in chost:
            add(f"C host: {case[2:]} median", chost[case]["p50_us"], TARGETS[key], "µs")
    for k, v in res.get("startup_s", {}).items():
        add(f"instantiation to the first doStep, {k}", v * 1e3, TARGETS["startup_ms"], "ms")
    for k, v in res.get("sizes_bytes", {}).items():
        if k in SIZED:
            add(f"size less win64, {k}", v[1], TARGETS["size_bytes"], "bytes")
    return out


def _verdict(t) -> str:
    return "met" if t["met"] else "NOT MET"


def _value(t) -> str:
    v, u = t["value"], t["unit"]
    if u == "bytes":
        return f"{v:,.0f} bytes"
    return f"{v:.2f}×" if u == "×" else f"{v:.3f} {u}" if u == "µs" else f"{v:.2f} {u}"


def _limit(t) -> str:
    v, u = t["limit"], t["unit"]
    return f"{v:,.0f} bytes" if u == "bytes" else f"{v:g}×" if u == "×" else f"{v:g} {u}"


def format_report(res, steps, c_steps, cosim_seconds) -> str:
    """The text report of ``res`` (what ``--json`` prints; see :func:`targets`): the tables, each
    target with its verdict beside it, and a last line naming the targets not met.  ``steps``,
    ``c_steps``, ``cosim_seconds``: the run's options, for the headings."""
    rows, chost, startup = res["estimator_us_per_step"], res["c_host"], res["startup_s"]
    sizes, cos = res["sizes_bytes"], res["cosimulation"]
    tg = {t["target"]: t for t in targets(res)}

    def said(name):              # "value, verdict" of a target, or that it was not measured
        t = tg.get(name)
        return "not measured" if t is None else f"{_value(t)}, {_verdict(t)}"
    base_c = rows[EMPTY_ROW]
    out = [f"fmpy FMU2Slave loop: macro step (setReal 9 + doStep + getReal 13 + getInteger status), "
           f"{steps} steps, median of 3",
           f"{'FMU':<36} {'µs/step':>9} {'× empty C':>10}"]
    for k, v in rows.items():
        out.append(f"{k:<36} {v:>9.2f} {v / base_c:>10.2f}")
    out.append(f"  (target: C FM + bias ≤ {TARGETS['fmpy_ratio']:g}× the empty C FMU: "
               f"{said('fmpy loop: C FM + bias / empty C FMU')})")
    if chost:
        clock = chost.get("C FM", next(iter(chost.values())))["clock_us"]
        out += ["", f"C host (tests/chost/fmi_bench.c, no Python), AttitudeEstimator.fmu FMI 2.0, {c_steps:,} "
                f"macro steps each (same four calls, clock read of ~{clock * 1e3:.0f} ns included)",
                f"{'case':<16} {'p50 µs':>8} {'p99.9 µs':>9} {'max µs':>8} {'mean µs':>8}"]
        for k, v in chost.items():
            out.append(f"{k:<16} {v['p50_us']:>8.3f} {v['p999_us']:>9.3f} {v['max_us']:>8.1f} {v['mean_us']:>8.3f}")
        out.append(f"  (targets: FM + bias ≤ {TARGETS['chost_fm_us']:g} µs median: {said('C host: FM + bias median')}; "
                   f"FMQ ≤ {TARGETS['chost_fmq_us']:g} µs: {said('C host: FMQ + bias median')})")
    out += ["", f"Instantiation to the first completed doStep (target ≤ {TARGETS['startup_ms']:g} ms)"]
    for k, v in startup.items():
        out.append(f"{k:<60} {v * 1e3:>10.2f} ms  {_verdict(tg[f'instantiation to the first doStep, {k}'])}")
    out += ["", f"FMU sizes (target ≤ {TARGETS['size_bytes']:,} bytes without the win64 binary, for "
            f"{' and '.join(SIZED)})",
            f"{'FMU':<36} {'all kB':>8} {'less win64 kB':>14}"]
    for k, (a, b) in sizes.items():
        t = tg.get(f"size less win64, {k}")
        out.append(f"{k:<36} {a / 1024:>8.1f} {b / 1024:>14.1f}" + (f"  {_verdict(t)} ({b:,} bytes)" if t else ""))
    out += ["", f"UUVSensors -> AttitudeEstimator (native, the main job's) co-simulation, exp1_circle, 100 Hz, "
            f"{cosim_seconds:g} s simulated:",
            f"{cos['macro_steps_per_s']:,.0f} macro steps/s, {cos['us_per_macro_step']:.1f} µs per macro step, "
            f"{cos['real_time_factor']:.0f}x faster than real time"]
    unmet = [t for t in tg.values() if not t["met"]]
    if unmet:
        out += ["", f"targets: {len(tg) - len(unmet)} of {len(tg)} met; NOT MET: " +
                "; ".join(f"{t['target']} {_value(t)} > {_limit(t)}" for t in unmet)]
    else:
        out += ["", f"targets: all {len(tg)} met"]
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="fieldahrs fmubench", description=__doc__.split("\n")[0])
    p.add_argument("--models", default="models", help="folder of the FMUs, built there where missing (default models)")
    p.add_argument("--steps", type=int, default=20000, help="fmpy loop steps per repeat (default 20000)")
    p.add_argument("--c-steps", type=int, default=1_000_000, help="C host steps per case (default 1000000)")
    p.add_argument("--cosim-seconds", type=float, default=600.0,
                   help="simulated seconds of the co-simulation (default 600)")
    p.add_argument("--json", action="store_true", help="print one JSON object (with the targets) instead of the report")
    args = p.parse_args(argv)
    for opt in ("steps", "c_steps"):
        if getattr(args, opt) < 1:
            p.error(f"--{opt.replace('_', '-')} must be at least 1, got {getattr(args, opt)}")
    if not (math.isfinite(args.cosim_seconds) and args.cosim_seconds >= 0.01):
        p.error(f"--cosim-seconds must be at least one macro step (0.01 s), got {args.cosim_seconds:g}")
    models = pathlib.Path(args.models)
    sens, native = models / "UUVSensors.fmu", models / "AttitudeEstimator.fmu"
    sys.path.insert(0, str(ROOT))
    import build_fmu
    build_fmu.ensure(models, log=lambda m: print(m, file=sys.stderr))
    if not native.exists():
        print("models/AttitudeEstimator.fmu could not be built (no C compiler): nothing to time", file=sys.stderr)
        return 1
    from .native_fmu import METHOD_NAMES, fmu_methods
    methods = sorted(fmu_methods(native))
    rows, chost, startup, sizes = {}, {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        empty_c = build_empty_c(tmp)
        rows[EMPTY_ROW] = time_estimator(empty_c, steps=args.steps)
        for m in methods:
            rows[f"C {METHOD_NAMES[m]} + bias"] = time_estimator(native, {"method": m}, steps=args.steps)
        rows["C FM"] = time_estimator(native, {"bias_compensation": False}, steps=args.steps)
        rows["C FM horizontal + bias"] = time_estimator(native, {"horizontal_mag": True}, steps=args.steps)
        try:
            exe = build_c_host(tmp)
        except (RuntimeError, OSError) as e:
            print(f"C host skipped: {e}", file=sys.stderr)
        else:
            chost["empty C FMU"] = time_c_host(exe, empty_c, args.c_steps)
            for m in methods:
                chost[f"C {METHOD_NAMES[m]} + bias"] = time_c_host(exe, native, args.c_steps, bias=True, method=m)
            chost["C FM"] = time_c_host(exe, native, args.c_steps, bias=False)
        sizes["EmptyC.fmu"] = (empty_c.stat().st_size, _size_without_win64(empty_c))
        startup["AttitudeEstimator.fmu, fmpy"] = startup_fmpy(native)
        if chost:
            startup["AttitudeEstimator.fmu, C host (dlopen included)"] = chost["C FM + bias"]["startup_us"] / 1e6
    for f in ("AttitudeEstimator.fmu", "AttitudeEstimator_fmi3.fmu", "UUVSensors.fmu"):
        if (models / f).exists():
            sizes[f] = ((models / f).stat().st_size, _size_without_win64(models / f))
    r = CoSimulation(sens, native).run(stop_time=args.cosim_seconds)
    cos = {"macro_steps_per_s": len(r.data) / r.wall_time, "real_time_factor": r.real_time_factor,
           "us_per_macro_step": r.wall_time / len(r.data) * 1e6}
    res = {"estimator_us_per_step": rows, "c_host": chost, "startup_s": startup, "sizes_bytes": sizes,
           "cosimulation": cos}
    if args.json:
        print(json.dumps({**res, "targets": targets(res)}))
    else:
        print(format_report(res, args.steps, args.c_steps, args.cosim_seconds))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
