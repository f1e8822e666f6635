"""A day-long run: does anything grow, drift or lose definiteness over 8.64 million samples?

``fieldahrs soak [--hours H] [--period S] [--seed N] [--methods FM+bias,FMQ]``

A survey mission repeated for H simulated hours at 100 Hz (default 24: 8.64 million samples):
190 m lawnmower legs at 1 m/s with 180° turns in place and an 80 s rest each hour, the exp1 sway, the
3DM-GX4-25's noise and bias instability, a 6/-4/9 µT hard iron with the default soft iron, and a
gyro bias that drifts slowly on top of it (0.05 °/s amplitude, a 6-hour period, a different phase
per axis).  Two faults an hour, drawn from :data:`fieldahrs.sim.faults.FAULTS` at random times.  Each
estimator runs over the whole day with its state carried from chunk to chunk (the data are made a
chunk at a time, so memory stays flat).

Printed per ``--period`` seconds (default one hour) and method: the RMS and largest error of roll,
pitch and yaw (degrees, wrapped), the hard-iron error at the end of the period (µT, the §3.2 estimate
against the truth), the largest :math:`|P - P^T|` and condition number of the attitude covariance
and its smallest eigenvalue (checked every 60 s), and the wall time taken.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from ..sim.faults import FAULTS, inject
from ..metrics import euler_errors
from ..sim.sensors import SensorConfig, simulate
from ..sim.vehicle import Hold, Move, Sway, Turn, mission

__all__ = ["survey_hour", "soak", "format_rows", "main"]

RATE = 100.0
HARD_IRON = (6.0, -4.0, 9.0)
DRIFT_AMPLITUDE = math.radians(0.05)    # rad/s
DRIFT_PERIOD = 6 * 3600.0               # s
CHUNK = 60.0                            # s between covariance checks


def survey_hour(hour: int, rate: float = RATE, seed: int = 0, faults_per_hour: int = 2):
    """One hour of the survey: ``(trajectory, sensor data, faults)``; the faults are
    ``(name, first sample, samples)`` and are already in the data."""
    legs = []
    for i in range(16):          # 16 x (190 s leg + 30 s turn) + an 80 s rest = 3600 s, heading back at 0
        legs += [Move(190.0, 1.0), Turn(math.pi if i % 2 == 0 else -math.pi, 30.0)]
    legs.append(Hold(3600.0 - 16 * (190.0 + 30.0)))
    t0 = 3600.0 * hour                 # the sway continues across the hours
    sw = Sway()
    sway = Sway(*(tuple((a, f, p + 2 * math.pi * f * t0) for a, f, p in terms) for terms in (sw.roll, sw.pitch)))
    traj = mission(legs, rate, sway=sway, name="survey")
    n = int(round(3600.0 * rate))
    if len(traj) < n:
        raise RuntimeError(f"survey hour has {len(traj)} samples, expected {n}")
    traj = type(traj)(**{k: (v[:n] if isinstance(v, np.ndarray) and v.shape[:1] == (len(traj),) else v)
                         for k, v in vars(traj).items()})
    cfg = SensorConfig(hard_iron=HARD_IRON, overrides={"gyro_turn_on_bias": 0.0, "mag_turn_on_bias": 0.0})
    data = simulate(traj, cfg, seed=seed * 100003 + hour)
    t = traj.t + 3600.0 * hour
    drift = DRIFT_AMPLITUDE * np.sin(2 * math.pi * t[:, None] / DRIFT_PERIOD + np.array([0.0, 2.1, 4.2]))
    data.gyro += drift
    data.gyro_bias = data.gyro_bias + drift
    rng = np.random.default_rng(seed * 7919 + hour)
    faults = []
    n = len(traj)
    names = sorted(FAULTS)
    for k in np.sort(rng.integers(int(300 * rate), n - int(300 * rate), size=faults_per_hour)):
        name = names[rng.integers(len(names))]
        faults.append((name, int(k), inject(name, data.gyro, data.acc, data.mag, int(k), rate, rng)))
    return traj, data, faults


#: the estimators a soak runs, by their label in the table
METHODS = ("FM+bias", "FMQ")


def _estimator(label):
    from .. import FM, FMQ
    from ..sim.sensors import MAG_REF_EXP1
    if label == "FM+bias":
        return FM(mag_ref=MAG_REF_EXP1, bias_compensation=True)
    if label == "FMQ":
        return FMQ(mag_ref=MAG_REF_EXP1)
    raise ValueError(f"soak runs FM+bias and FMQ, not {label!r}")


def _cov_check(P):
    P = np.asarray(P, dtype=float)
    w = np.linalg.eigvalsh(0.5 * (P + P.T))
    return float(np.abs(P - P.T).max()), float(w[-1] / w[0]) if w[0] > 0 else math.inf, float(w[0])


def soak(hours: float = 24.0, period: float = 3600.0, seed: int = 0, methods=("FM+bias", "FMQ"), out=None,
         skip: float = 60.0):
    """Run the survey for ``hours``; returns one dict per method and period (see the module text;
    ``period`` divides an hour).  ``out`` (a file) receives each row's line as soon as it is done."""
    from ..base import run
    from ..metrics import rms
    if not hours > 0 or not 0 < period <= 3600.0 or abs(3600.0 / period - round(3600.0 / period)) > 1e-9:
        raise ValueError("hours must be positive and period a divisor of 3600 s")
    ests = {m: _estimator(m) for m in methods}
    rows = []
    per, chunk = int(round(period * RATE)), int(round(CHUNK * RATE))
    total = int(round(hours * 3600.0 * RATE))
    for h in range(int(math.ceil(hours))):
        traj, data, faults = survey_hour(h, seed=seed)
        n = min(len(traj), total - h * int(round(3600.0 * RATE)))
        for k0 in range(0, n, per):
            k1 = min(k0 + per, n)
            sl = slice(k0, k1)
            for m, est in ests.items():
                t0 = time.perf_counter()
                euler, bias, status, cov = [], None, 0, []
                for k in range(k0, k1, chunk):
                    ke = min(k + chunk, k1)
                    r = run(est, data.gyro[k:ke], data.acc[k:ke], data.mag[k:ke], data.dt)
                    euler.append(r.euler)
                    bias = r.mag_bias[-1]
                    status |= int(np.bitwise_or.reduce(r.status))
                    cov.append(_cov_check(est.P))
                elapsed = time.perf_counter() - t0
                err = np.degrees(np.abs(euler_errors(np.concatenate(euler), traj.euler[sl])))
                t = h * 3600.0 + np.arange(k0, k1) / RATE
                err = err[t >= skip]
                row = {"method": m, "from_h": h + k0 / RATE / 3600.0, "to_h": h + k1 / RATE / 3600.0,
                       "rms": rms(err, axis=0) if len(err) else np.full(3, np.nan),
                       "max": err.max(axis=0) if len(err) else np.full(3, np.nan),
                       "hard_iron": float(np.linalg.norm(bias - data.mag_bias)),
                       "asym": max(c[0] for c in cov), "cond": max(c[1] for c in cov),
                       "min_eig": min(c[2] for c in cov), "status": status,
                       "faults": [f[0] for f in faults if k0 <= f[1] < k1], "seconds": elapsed}
                rows.append(row)
                if out is not None:
                    print(format_rows([row], header=False), file=out, flush=True)
    return rows


HEADER = ("method   hours      rms roll/pitch/yaw (deg)   max roll/pitch/yaw (deg)   hard iron (uT)"
          "  max|P-P'|   cond(P)   min eig(P)   time (s)  faults")


def format_rows(rows, header=True) -> str:
    lines = [HEADER] if header else []
    for r in rows:
        lines.append(f"{r['method']:8s} {r['from_h']:5.2f}-{r['to_h']:<5.2f} "
                     f"{'/'.join(f'{v:.2f}' for v in r['rms']):>26s} {'/'.join(f'{v:.2f}' for v in r['max']):>26s}"
                     f" {r['hard_iron']:14.2f} {r['asym']:11.1e} {r['cond']:9.1e} {r['min_eig']:12.2e}"
                     f" {r['seconds']:9.1f}  {','.join(r['faults'])}")
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(prog="fieldahrs soak", description=__doc__.splitlines()[0])
    p.add_argument("--hours", type=float, default=24.0,
                   help="simulated hours at 100 Hz (default 24; a fraction runs part of the first hour)")
    p.add_argument("--period", type=float, default=3600.0,
                   help="seconds per printed row, a divisor of 3600 (default 3600)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and the faults (default 0)")
    p.add_argument("--methods", default="FM+bias,FMQ", help="comma-separated, of FM+bias and FMQ (default both)")
    p.add_argument("--out", default=None, help="also write the table, with the commit and machine, to this "
                   "Markdown file (e.g. docs/results/soak.md)")
    a = p.parse_args(argv)
    if not (math.isfinite(a.hours) and a.hours > 0):
        p.error(f"--hours must be a positive number, got {a.hours:g}")
    if not (0 < a.period <= 3600.0 and abs(3600.0 / a.period - round(3600.0 / a.period)) <= 1e-9):
        p.error(f"--period must divide 3600 s (60, 900, 3600 ...), got {a.period:g}")
    methods = tuple(m.strip() for m in a.methods.split(",") if m.strip())
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods:
        p.error(f"unknown method(s) {', '.join(map(repr, bad)) or '(none given)'}; choose from {', '.join(METHODS)}")
    from ..provenance import provenance
    prov = provenance()            # of the code that runs, taken before the hours it takes
    print(HEADER, flush=True)
    rows = soak(a.hours, a.period, a.seed, methods, out=sys.stdout)
    if a.out:
        from ..provenance import write_markdown
        try:
            write_markdown(a.out, f"Soak: {a.hours:g} simulated hours at 100 Hz", "fieldahrs soak " + " ".join(argv),
                           "```\n" + format_rows(rows) + "\n```\n\n" + (__doc__ or "").split("\n\n", 1)[1], prov)
        except OSError as e:
            print(f"fieldahrs soak: error: cannot write {a.out}: {e}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
