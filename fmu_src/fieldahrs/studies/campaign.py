"""The fault campaign: how wrong each estimator gets under a realistic sensor fault, how soon it is
back, and whether it said so.

``fieldahrs faults [--methods FM+bias,FMQ,vqf] [--faults name,...] [--seed N] [--start S] [--after S]
[--json] [--out FILE] [--list]``

Scenario: a 2 m circle at 0.21 m/s (exp1's, one lap a minute, always turning the same way) sampled at
100 Hz, with roll and pitch swaying by up to ±10° (two sinusoids each, :data:`SWAY`); the
3DM-GX4-25's noise, bias instability and turn-on biases (:mod:`fieldahrs.sim.sensors`), a 6/-4/9 µT
hard iron (11.5 µT) with the default soft iron, the reference field ``MAG_REF_EXP1``.  One fault per
run, starting at ``--start`` (60 s); the run lasts until ``--after`` (300 s) past the fault's end (a
transient) or the end of its change (a lasting fault: the ramp's end, the step).  Every fault class
runs on the same sensor noise (one simulation, seed 0, or ``--seed``).

Fault classes (:mod:`fieldahrs.sim.faults`; nominal values, and with ``--seed N`` the ranges they are
drawn from, uniformly, per fault from its own stream so that a selection draws the same values):

==============  ===========================================  ================================================
name            nominal                                      drawn with ``--seed``
==============  ===========================================  ================================================
none            no fault (the control run)                   —
mag_frozen      magnetometer frozen for 30 s                 duration 15–60 s
gyro_stuck      gyro stuck at its last value for 30 s        duration 15–60 s
body_magnet     +50 µT body-fixed (along (2,-1,2)/3), 20 s   25–75 µT, 10–40 s, direction on the sphere
hard_iron_ramp  hard iron +20 µT (along (1,2,-2)/3) over     10–30 µT, ramp 30–120 s, direction on the sphere
                60 s, lasting
gyro_glitch     gyro z reads 20 rad/s for 0.1 s              ±10–30 rad/s, 0.05–0.2 s, any axis
gyro_bias_step  gyro z bias +1 °/s, lasting                  ±0.5–1.5 °/s, any axis
mag_zero        magnetometer reads 0 for 15 s                duration 7.5–30 s
mag_sign_flip   magnetometer y with the wrong sign for 30 s  duration 15–60 s, any axis
acc_stuck       accelerometer stuck for 30 s                 duration 15–60 s
acc_shock       +3 g along body x for 1 s                    1.5–4.5 g, 0.5–2 s, direction on the sphere
world_magnet    a magnet near the path: 20 µT east (NED)     10–30 µT, 10–40 s, direction on the sphere
                peak, sin² over 20 s
==============  ===========================================  ================================================

With ``--seed`` the start is drawn from 0.75–1.5 × ``--start`` (45–90 s), durations from 0.5–2 ×
nominal, magnitudes from 0.5–1.5 × nominal.

Methods: ``FM+bias`` (:class:`fieldahrs.FM` with the §3.2 hard-iron filter), ``FMQ``
(:class:`fieldahrs.FMQ`), both through :func:`fieldahrs.run` (the C kernel where built), on the raw
magnetometer; and ``vqf`` (where installed, :func:`fieldahrs.studies.peers.run_peer`) on a perfectly
calibrated magnetometer, :math:`S_{si}^{-1}(m - b)` with the simulation's true soft iron and offset
(the faults applied to that stream alike), since it estimates no hard iron.

Metrics per fault and method, on the total attitude error e (the rotation angle between estimated and
true attitude, :func:`fieldahrs.metrics.quat_errors`), from the fault's start to the end of the run:

- *max error*: the largest e, degrees;
- *back after*: seconds from the fault's end (transient) or the end of its change (lasting) until e
  stays below 3° to the end of the run; ``never`` if the last sample is not below;
- *flagged*: the share of samples with ``status != 0``;
- *silent*: the share of samples with e > max(3σ, 3°) and ``status == 0``, σ the estimator's own
  total-angle uncertainty :math:`\\sqrt{\\sigma_\\phi^2 + \\sigma_\\theta^2 + \\sigma_\\psi^2}` (its
  ``std``); ``-`` for vqf, which reports neither σ nor a status.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import zlib
from dataclasses import dataclass, field

import numpy as np

from ..sim import faults as _f

__all__ = ["SWAY", "HARD_IRON", "RATE", "THRESHOLD", "FaultClass", "CLASSES", "METHODS", "nominal", "draw",
           "scenario", "calibrated_mag", "back_after", "flagged_share", "silent_share", "score", "campaign",
           "format_faults", "format_table", "main"]

RATE = 100.0
HARD_IRON = (6.0, -4.0, 9.0)          #: µT (norm 11.5)
SPEED, RADIUS = 0.21, 2.0             #: exp1's circle, m/s and m
THRESHOLD = 3.0                       #: degrees: "back" below it, "silent" above max(3σ, it)
NSIGMA = 3.0
START = 60.0                          #: s, the nominal fault start
AFTER = 300.0                         #: s of run after the fault's end
MAX_RUN = 6 * 3600.0                  #: s, the longest run simulated (memory: 2.2 M samples)


def _sway():
    from ..sim.vehicle import Sway
    d = math.radians
    # exp1's frequencies and phases, amplitudes 7° + 3°: roll and pitch within ±10°
    return Sway(roll=((d(7.0), 0.11, 0.3), (d(3.0), 0.37, 1.1)), pitch=((d(7.0), 0.07, 2.0), (d(3.0), 0.29, 0.4)))


SWAY = _sway()


@dataclass(frozen=True)
class FaultClass:
    """A fault of the campaign: its function of :mod:`fieldahrs.sim.faults`, nominal parameters and
    how they are drawn with a seed."""
    name: str
    func: object                  #: ``f(gyro, acc, mag, k, rate, **params) -> n``
    what: str                     #: one line for the tables
    nominal: dict = field(default_factory=dict)
    unit: str = ""                #: of ``magnitude`` as displayed
    scale: float = 1.0            #: display value = magnitude * scale
    signed: bool = False          #: drawn magnitudes take a random sign
    lasting: bool = False


def _none(gyro, acc, mag, k, rate):
    return 0


_D = math.degrees(1.0)

#: name -> fault class: the control (no fault), then the eleven realistic fault classes
CLASSES = {c.name: c for c in (
    FaultClass("none", _none, "no fault (control)"),
    FaultClass("mag_frozen", _f.mag_frozen, "magnetometer frozen", {"duration": 30.0}),
    FaultClass("gyro_stuck", _f.gyro_stuck, "gyro stuck at its last value", {"duration": 30.0}),
    FaultClass("body_magnet", _f.body_magnet, "magnet fixed to the body",
               {"magnitude": 50.0, "duration": 20.0, "direction": (2 / 3, -1 / 3, 2 / 3)}, "µT"),
    FaultClass("hard_iron_ramp", _f.hard_iron_ramp, "hard iron changes (ramp), lasting",
               {"magnitude": 20.0, "duration": 60.0, "direction": (1 / 3, 2 / 3, -2 / 3)}, "µT", lasting=True),
    FaultClass("gyro_glitch", _f.gyro_glitch, "gyro glitch on one axis",
               {"magnitude": 20.0, "duration": 0.1, "axis": 2}, "rad/s", signed=True),
    FaultClass("gyro_bias_step", _f.gyro_bias_step, "gyro bias step, lasting",
               {"magnitude": math.radians(1.0), "axis": 2}, "°/s", _D, signed=True, lasting=True),
    FaultClass("mag_zero", _f.mag_zero, "magnetometer reads 0", {"duration": 15.0}),
    FaultClass("mag_sign_flip", _f.mag_sign_flip, "magnetometer axis with the wrong sign",
               {"duration": 30.0, "axis": 1}),
    FaultClass("acc_stuck", _f.acc_stuck, "accelerometer stuck", {"duration": 30.0}),
    FaultClass("acc_shock", _f.acc_shock, "shock", {"magnitude": 3.0, "duration": 1.0, "direction": (1.0, 0.0, 0.0)},
               "g"),
    FaultClass("world_magnet", _f.world_magnet, "magnet near the path (world frame, sin² peak)",
               {"magnitude": 20.0, "duration": 20.0, "direction": (0.0, 1.0, 0.0)}, "µT"),
)}

METHODS = ("FM+bias", "FMQ", "vqf")


def nominal(name: str, start: float = START) -> dict:
    """The nominal fault: ``{"start": s, **parameters}``."""
    return {"start": float(start), **CLASSES[name].nominal}


def draw(name: str, seed: int, start: float = START) -> dict:
    """The fault's parameters drawn around the nominal ones (ranges in the module text) from a
    stream of its own: the same ``(name, seed)`` always draws the same values."""
    c = CLASSES[name]
    rng = np.random.default_rng([int(seed), zlib.crc32(name.encode())])
    p = {"start": float(start) * rng.uniform(0.75, 1.5)}
    for k, v in c.nominal.items():
        if k == "duration":
            p[k] = v * rng.uniform(0.5, 2.0)
        elif k == "magnitude":
            p[k] = v * rng.uniform(0.5, 1.5) * (rng.choice((-1.0, 1.0)) if c.signed else 1.0)
        elif k == "direction":
            d = rng.normal(size=3)
            p[k] = tuple((d / np.linalg.norm(d)).tolist())
        elif k == "axis":
            p[k] = int(rng.integers(3))
        else:                                  # pragma: no cover - every parameter has a range above
            raise AssertionError(f"no range for {k}")
    return p


def scenario(duration: float, seed: int = 0):
    """``(trajectory, sensor data)``: ``duration`` s of the circle (module text) at 100 Hz."""
    from ..sim.sensors import SensorConfig, simulate
    from ..sim.vehicle import Move, mission
    traj = mission([Move(SPEED * float(duration), SPEED, RADIUS, +1)], RATE, sway=SWAY, name="fault campaign circle")
    return traj, simulate(traj, SensorConfig(hard_iron=HARD_IRON), seed=seed)


def calibrated_mag(data, mag=None):
    """``mag`` (default ``data.mag``) perfectly calibrated: :math:`S_{si}^{-1}(m - b)` with the true
    soft iron of the default :class:`~fieldahrs.sim.sensors.SensorConfig` and the true offset."""
    from ..sim.sensors import SensorConfig
    si = np.asarray(SensorConfig().soft_iron, dtype=float)
    m = data.mag if mag is None else mag
    return np.linalg.solve(si, (np.asarray(m, float) - data.mag_bias).T).T


# --- metrics -----------------------------------------------------------------------------------------

def back_after(err, k_end: int, rate: float, threshold: float = THRESHOLD):
    """Seconds from sample ``k_end`` until ``err`` stays below ``threshold`` to its end (0 if it
    already is); None ("never") if its last sample is not below.  NaN counts as not below.

    Examples
    --------
    >>> back_after([5.0, 1.0, 4.0, 1.0, 1.0], 1, rate=10.0), back_after([1.0, 1.0, 4.0], 0, 10.0)
    (0.2, None)
    """
    e = np.asarray(err, dtype=float)[int(k_end):]
    bad = np.flatnonzero(~(e < threshold))
    if len(bad) == 0:
        return 0.0
    if bad[-1] == len(e) - 1:
        return None
    return float(bad[-1] + 1) / float(rate)


def flagged_share(status, k0: int) -> float:
    """The share of samples from ``k0`` on with ``status != 0``."""
    s = np.asarray(status)[int(k0):]
    return float(np.mean(s != 0)) if len(s) else math.nan


def silent_share(err, sigma, status, k0: int, threshold: float = THRESHOLD, nsigma: float = NSIGMA) -> float:
    """The share of samples from ``k0`` on whose ``err`` exceeds ``max(nsigma * sigma, threshold)``
    while ``status == 0`` (a NaN error or σ counts as exceeding: nothing vouches for it).

    Examples
    --------
    >>> silent_share([4.0, 4.0, 4.0, 10.0], [0.1, 2.0, 0.1, 0.1], [0, 0, 1, 0], 0)
    0.5
    """
    e = np.asarray(err, dtype=float)[int(k0):]
    bound = np.maximum(nsigma * np.asarray(sigma, dtype=float)[int(k0):], threshold)
    s = np.asarray(status)[int(k0):]
    return float(np.mean(~(e <= bound) & (s == 0))) if len(e) else math.nan


def score(err, status, sigma, k0: int, k_end: int, rate: float, threshold: float = THRESHOLD) -> dict:
    """The four metrics (module text) of one run: ``err`` and ``sigma`` in degrees, ``status`` and
    ``sigma`` None for a method without them."""
    e = np.asarray(err, dtype=float)
    tail = e[int(k0):]
    mx = float(np.max(tail)) if len(tail) else math.nan
    return {"max_error_deg": mx, "back_after_s": back_after(e, k_end, rate, threshold),
            "flagged": None if status is None else flagged_share(status, k0),
            "silent": None if status is None or sigma is None else silent_share(e, sigma, status, k0, threshold)}


# --- the runs ----------------------------------------------------------------------------------------

def _run_method(method, gyro, acc, mag, mag_cal, dt, mag_ref):
    """``(quaternions, status, total σ in degrees)`` of one method; status and σ None for vqf."""
    if method == "vqf":
        from .peers import run_peer
        return run_peer("vqf", gyro, acc, mag_cal, dt, mag_ref=mag_ref), None, None
    from .. import FM, FMQ, run
    est = FM(mag_ref=mag_ref, bias_compensation=True) if method == "FM+bias" else FMQ(mag_ref=mag_ref)
    r = run(est, gyro, acc, mag, dt)
    sigma = None if r.std is None else np.degrees(np.sqrt(np.sum(np.asarray(r.std) ** 2, axis=1)))
    return r.quat, r.status, sigma


def _samples_of(c: FaultClass, p: dict, rate: float) -> int:
    """The samples the fault's return value will have (without running it)."""
    if c.name in ("none", "gyro_bias_step"):
        return 0
    return max(1, int(round(p["duration"] * rate)))


def campaign(names=None, methods=("FM+bias", "FMQ"), seed=None, start: float = START, after: float = AFTER,
             progress=None) -> dict:
    """Run the campaign; returns ``{"faults": [...], ...}`` (the ``--json`` output).

    Parameters
    ----------
    names : sequence of str, optional
        Fault classes of :data:`CLASSES` (default all).
    methods : sequence of str
        Of :data:`METHODS`.
    seed : int, optional
        None: the nominal faults on seed 0's noise; else the faults drawn with this seed, on its noise.
    start, after : float
        Nominal fault start and the run's length past the fault's end, s.
    progress : callable, optional
        Called with one line of text per fault run.
    """
    from ..base import MAG_REF_EXP1
    from ..metrics import quat_errors
    names = list(CLASSES) if names is None else list(names)
    for n in names:
        if n not in CLASSES:
            raise ValueError(f"unknown fault {n!r}; choose from {', '.join(CLASSES)}")
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
    if not (math.isfinite(start) and start > 0):
        raise ValueError(f"start must be a positive number of seconds, got {start!r}")
    if not (math.isfinite(after) and after > 0):
        raise ValueError(f"after must be a positive number of seconds, got {after!r}")
    params = {n: nominal(n, start) if seed is None else draw(n, seed, start) for n in names}
    ends = {n: round(p["start"] * RATE) + _samples_of(CLASSES[n], p, RATE) for n, p in params.items()}
    k_after = int(round(after * RATE))
    length = (max(ends.values()) + k_after + 1) / RATE
    if length > MAX_RUN:
        raise ValueError(f"the runs would last {length:.0f} s (start, duration and after); at most {MAX_RUN:.0f} s")
    t0 = time.perf_counter()
    traj, data = scenario(length, 0 if seed is None else seed)
    if progress:
        progress(f"simulated {len(traj)} samples ({len(traj) / RATE:.0f} s) in {time.perf_counter() - t0:.1f} s")
    mag_cal0 = calibrated_mag(data)
    out = []
    for i, n in enumerate(names):
        c, p = CLASSES[n], params[n]
        k0 = int(round(p["start"] * RATE))
        kw = {k: v for k, v in p.items() if k != "start"}
        if n == "world_magnet":
            kw["euler"] = traj.euler
        g, a, m, mc = data.gyro.copy(), data.acc.copy(), data.mag.copy(), mag_cal0.copy()
        ns = c.func(g, a, m, k0, RATE, **kw)
        c.func(g.copy(), a.copy(), mc, k0, RATE, **kw)        # the same fault in vqf's calibrated stream
        k_end = k0 + ns
        N = k_end + k_after + 1
        if ns != _samples_of(c, p, RATE) or N > len(traj):   # the simulation was sized by _samples_of
            raise AssertionError(f"{n}: {ns} faulty samples, {_samples_of(c, p, RATE)} expected")
        res = {}
        line = [f"[{i + 1}/{len(names)}] {n}:"]
        for meth in methods:
            t1 = time.perf_counter()
            q, status, sigma = _run_method(meth, g[:N], a[:N], m[:N], mc[:N], data.dt, MAG_REF_EXP1)
            err = np.degrees(quat_errors(q, traj.quat[:N])[0])
            r = res[meth] = score(err, status, sigma, k0, k_end, RATE)
            back = "never" if r["back_after_s"] is None else f"{r['back_after_s']:.1f} s"
            line.append(f"{meth} {r['max_error_deg']:.1f}° back {back} ({time.perf_counter() - t1:.1f} s);")
        if progress:
            progress(" ".join(line))
        out.append({"name": n, "what": c.what, "lasting": c.lasting,
                    "params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in p.items()},
                    "start_s": k0 / RATE, "end_s": k_end / RATE, "run_s": (N - 1) / RATE, "results": res})
    return {"seed": seed, "methods": list(methods), "threshold_deg": THRESHOLD, "nsigma": NSIGMA,
            "scenario": {"rate_hz": RATE, "hard_iron_uT": list(HARD_IRON), "sway_deg": 10.0,
                         "circle_radius_m": RADIUS, "speed_m_s": SPEED, "after_s": after},
            "faults": out}


# --- tables ------------------------------------------------------------------------------------------

def _param_text(c: FaultClass, p: dict) -> str:
    parts = []
    if "magnitude" in p:
        parts.append(f"{p['magnitude'] * c.scale:.3g} {c.unit}")
    if "axis" in p:
        parts.append("axis " + "xyz"[p["axis"]])
    if "direction" in p:
        parts.append("along (" + ", ".join(f"{v:.2f}" for v in p["direction"]) + ")")
    if "duration" in p:
        parts.append(f"{'ramp ' if c.lasting else ''}{p['duration']:.3g} s")
    return ", ".join(parts) if parts else "-"


def format_faults(result: dict) -> str:
    """The faults run, as a Markdown table."""
    rows = ["| fault | what | parameters | start (s) | end (s) | run to (s) |", "|---|---|---|---:|---:|---:|"]
    for f in result["faults"]:
        c = CLASSES[f["name"]]
        end = f"{f['end_s']:.2f}" + (" (change complete)" if c.lasting else "")
        rows.append(f"| {f['name']} | {f['what']} | {_param_text(c, f['params'])} | {f['start_s']:.2f} | {end} "
                    f"| {f['run_s']:.0f} |")
    return "\n".join(rows)


def _pct(x):
    return "-" if x is None else ("nan" if not math.isfinite(x) else f"{100 * x:.1f} %")


def format_table(result: dict) -> str:
    """The results (fault | method | max error | back after | flagged | silent), as a Markdown table."""
    rows = ["| fault | method | max error (°) | back after (s) | flagged | silent |", "|---|---|---:|---:|---:|---:|"]
    for f in result["faults"]:
        for meth, r in f["results"].items():
            back = "never" if r["back_after_s"] is None else f"{r['back_after_s']:.1f}"
            label = "vqf (calibrated mag)" if meth == "vqf" else meth
            rows.append(f"| {f['name']} | {label} | {r['max_error_deg']:.2f} | {back} | {_pct(r['flagged'])} "
                        f"| {_pct(r['silent'])} |")
    return "\n".join(rows)


def caption(result: dict) -> str:
    a = result["scenario"]["after_s"]
    return (f"Total attitude error (rotation angle between estimate and truth), from the fault's start to "
            f"{a:g} s after its end (a lasting fault: the end of its change). *back after*: from that end "
            f"until the error stays below {THRESHOLD:g}° to the end of the run (*never*: not below at the end). "
            f"*flagged*: samples with status != 0; *silent*: samples with error > max({NSIGMA:g}σ, "
            f"{THRESHOLD:g}°) and status 0, σ the estimator's total-angle σ = "
            f"√(σ_roll² + σ_pitch² + σ_yaw²) "
            f"from its std; both as shares of the samples from the fault's start. "
            + ("vqf runs on a perfectly calibrated magnetometer (S⁻¹(m − b), true soft iron and offset; the "
               "same faults) and reports no σ or status (-). " if "vqf" in result["methods"] else "")
            + "FM+bias and FMQ see the raw magnetometer with the 11.5 µT hard iron. "
            + ("Nominal faults, sensor noise seed 0." if result["seed"] is None else
               f"Faults drawn with seed {result['seed']}, sensor noise seed {result['seed']}."))


def _json_safe(x):
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def _list_text() -> str:
    lines = ["fault classes (nominal; --seed draws around them, see `pydoc fieldahrs.studies.campaign`):"]
    for c in CLASSES.values():
        lines.append(f"  {c.name:15s} {c.what}{': ' + _param_text(c, c.nominal) if c.nominal else ''}")
    return "\n".join(lines)


def main(argv=None) -> int:
    """``fieldahrs faults``: run the campaign and print its tables (or JSON); returns the exit status."""
    from .peers import available
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(prog="fieldahrs faults", description=__doc__.splitlines()[0] + " "
                                + __doc__.splitlines()[1],
                                epilog="Fault classes: " + ", ".join(CLASSES) + ". Details: pydoc "
                                "fieldahrs.studies.campaign.")
    p.add_argument("--methods", default=None,
                   help=f"comma-separated, of {', '.join(METHODS)} (default: all, vqf where installed)")
    p.add_argument("--faults", default=None, help="comma-separated fault classes (default: all; --list names them)")
    p.add_argument("--seed", type=int, default=None,
                   help="draw the faults' start, magnitude, duration, axis/direction at random around the "
                        "nominal values (and the sensor noise) with this seed; default: nominal, noise seed 0")
    p.add_argument("--start", type=float, default=START, help="nominal fault start, s (default %(default)g)")
    p.add_argument("--after", type=float, default=AFTER,
                   help="run length after the fault's end (lasting: after its change), s (default %(default)g)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object instead of the tables")
    p.add_argument("--out", default=None, help="also write the tables, with the commit and machine, to this "
                   "Markdown file (e.g. docs/results/faults.md)")
    p.add_argument("--list", action="store_true", help="list the fault classes and exit")
    a = p.parse_args(argv)
    if a.list:
        print(_list_text())
        return 0
    if a.methods is None:
        methods = [m for m in METHODS if m != "vqf" or available("vqf")]
        if "vqf" not in methods:
            print("fieldahrs faults: vqf is not installed; running FM+bias and FMQ", file=sys.stderr)
    else:
        methods = [m.strip() for m in a.methods.split(",") if m.strip()]
        bad = [m for m in methods if m not in METHODS]
        if bad or not methods:
            p.error(f"unknown method(s) {', '.join(map(repr, bad)) or '(none given)'}; "
                    f"choose from {', '.join(METHODS)}")
        if "vqf" in methods and not available("vqf"):
            p.error("vqf is not installed (pip install vqf, or the package's [peers] extra)")
    names = None
    if a.faults is not None:
        names = [n.strip() for n in a.faults.split(",") if n.strip()]
        bad = [n for n in names if n not in CLASSES]
        if bad or not names:
            p.error(f"unknown fault(s) {', '.join(map(repr, bad)) or '(none given)'}; choose from {', '.join(CLASSES)}")
    if a.seed is not None and a.seed < 0:
        p.error(f"--seed must be non-negative, got {a.seed}")
    for opt in ("start", "after"):
        v = getattr(a, opt)
        if not (math.isfinite(v) and v > 0):
            p.error(f"--{opt} must be a positive number of seconds, got {v:g}")
    from ..provenance import provenance
    prov = provenance()                   # of the code that runs, taken before the runs
    t0 = time.perf_counter()
    try:
        res = campaign(names, methods, a.seed, a.start, a.after,
                       progress=lambda s: print(s, file=sys.stderr, flush=True))
    except ValueError as e:
        p.error(str(e))
    res["seconds"] = time.perf_counter() - t0
    print(f"campaign done in {res['seconds']:.1f} s", file=sys.stderr)
    body = format_faults(res) + "\n\n" + format_table(res) + "\n\n" + caption(res) + "\n"
    if a.out:
        from ..provenance import write_markdown
        try:
            path = write_markdown(a.out, "Fault campaign: realistic sensor faults, " + ", ".join(methods),
                                  "fieldahrs faults " + " ".join(argv), body, prov)
        except OSError as e:
            print(f"fieldahrs faults: error: cannot write {a.out}: {e}", file=sys.stderr)
            return 2
        print(f"wrote {path}", file=sys.stderr)
    if a.json:
        print(json.dumps(_json_safe(res)))
    else:
        print(body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
