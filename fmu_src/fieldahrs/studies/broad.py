"""BROAD: real IMU recordings with optical ground truth, as a benchmark in the project's frames.

D. Laidig, M. Caruso, A. Cereatti, T. Seel, *BROAD — A Benchmark for Robust Inertial Orientation
Estimation*, Data 6(7):72, 2021, doi:10.3390/data6070072 (CC BY 4.0).  The ``.mat`` trials are
read from a folder (default ``../shared/data/broad``); they are never copied into the repository.

Frames: the IMU's axes are x forward, y left, z up and the ground truth is body -> ENU.  Every
vector v becomes (v_x, -v_y, -v_z) (body rotated 180° about x), and the truth becomes body(FRD)
-> NED: :math:`q = q_W \\otimes q_{ENU} \\otimes q_B` with :math:`q_W` the ENU->NED swap
(180° about (1, 1, 0)/√2) and :math:`q_B` = 180° about x.  The ENU heading is referenced to the
magnetic north this IMU sees, so the reference field has zero declination, (H, 0, Z) in NED; it is
derived per trial from the trial's own rest phase at the start (accelerometer and magnetometer
only — the ground truth is used for scoring only).

Metrics (BROAD's): :math:`q_{err} = q_{est}\\otimes q_{ref}^*`, total 2 acos|w|, heading
2 atan|z/w|, inclination 2 acos√(w²+z²); RMS over the ``movement`` samples, NaN rows ignored.
"""
from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

import numpy as np

from ..metrics import quat_errors, rms
from ..rotation import quat_multiply_array

__all__ = ["Trial", "load", "trials", "reference_field", "score", "DEFAULT_DIR", "METHOD_KEYS", "benchmark",
           "format_table", "main_cli", "data_folder", "DATA_ENV"]

DEFAULT_DIR = pathlib.Path(__file__).resolve().parents[4] / "shared" / "data" / "broad"
_FLU = np.array([1.0, -1.0, -1.0])
_QW = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])   # ENU -> NED
_QB = np.array([0.0, 1.0, 0.0, 0.0])                          # FRD -> FLU (180° about x)
METHOD_KEYS = ("FM", "FMQ", "vqf", "imufusion", "ahrs_ekf", "ahrs_madgwick", "ahrs_mahony")


@dataclass
class Trial:
    name: str
    gyro: np.ndarray       #: (N,3) rad/s, body FRD
    acc: np.ndarray        #: (N,3) m/s², specific force, body FRD
    mag: np.ndarray        #: (N,3) µT, body FRD (raw)
    quat: np.ndarray       #: (N,4) ground truth body -> NED (NaN where markers were lost)
    movement: np.ndarray   #: (N,) bool, the samples that are scored
    rate: float

    @property
    def dt(self) -> float:
        return 1.0 / self.rate

    @property
    def rest(self) -> slice:
        """The rest phase at the start: samples before the first movement sample."""
        k = int(np.argmax(self.movement)) if self.movement.any() else len(self.movement)
        return slice(0, max(k, 1))


def load(path) -> Trial:
    """Read one BROAD ``.mat`` trial and convert it to the project's frames."""
    from scipy.io import loadmat
    path = pathlib.Path(path)
    try:
        d = loadmat(str(path))
    except Exception as e:
        raise ValueError(f"cannot read BROAD trial {path}: {e}") from None
    need = ("imu_gyr", "imu_acc", "imu_mag", "opt_quat", "movement", "sampling_rate")
    missing = [k for k in need if k not in d]
    if missing:
        raise ValueError(f"{path.name} is not a BROAD trial: missing {', '.join(missing)}")
    n = d["imu_gyr"].shape[0]
    for k in ("imu_acc", "imu_mag", "opt_quat"):
        if d[k].shape[0] != n:
            raise ValueError(f"{path.name}: {k} has {d[k].shape[0]} rows, imu_gyr has {n}")
    q = quat_multiply_array(quat_multiply_array(_QW, d["opt_quat"]), _QB)
    q = np.where(q[:, :1] < 0, -q, q)
    return Trial(path.stem, d["imu_gyr"] * _FLU, d["imu_acc"] * _FLU, d["imu_mag"] * _FLU, q,
                 d["movement"].ravel().astype(bool), float(np.ravel(d["sampling_rate"])[0]))


#: the environment variable naming the folder of the BROAD ``.mat`` trials
DATA_ENV = "FIELDAHRS_BROAD_DATA"
#: where to get the recordings, for the error message
WHERE = ("BROAD is not part of this repository: download the dataset's .mat trials (Laidig et al., "
         "Data 6(7):72, 2021, CC BY 4.0; github.com/dlaidig/broad, folder data_mat) into a folder and "
         f"pass it with --data DIR, or set {DATA_ENV}=DIR")


def data_folder(data_dir=None) -> pathlib.Path:
    """The folder of the BROAD trials: ``data_dir`` if given, else ``$FIELDAHRS_BROAD_DATA``, else
    ``../shared/data/broad`` beside the clone (:data:`DEFAULT_DIR`).  FileNotFoundError naming the
    folder, the flag and where the recordings come from when it is absent."""
    import os
    if data_dir is not None:
        d, how = pathlib.Path(data_dir), "--data"
    elif os.environ.get(DATA_ENV):
        d, how = pathlib.Path(os.environ[DATA_ENV]), f"${DATA_ENV}"
    else:
        d, how = DEFAULT_DIR, "the default folder"
    if not d.is_dir():
        raise FileNotFoundError(f"BROAD data folder {d} ({how}) not found. {WHERE}")
    return d


def trials(data_dir=None):
    """Paths of the ``.mat`` trials in :func:`data_folder` (sorted); a clear error if there are none."""
    d = data_folder(data_dir)
    files = sorted(d.glob("*.mat"))
    if not files:
        raise FileNotFoundError(f"no BROAD .mat trials in {d}. {WHERE}")
    return files


def reference_field(trial: Trial) -> np.ndarray:
    """(H, 0, Z) in NED (µT) from the trial's rest phase: the field's horizontal and vertical parts
    relative to the measured gravity."""
    r = trial.rest
    a = trial.acc[r].mean(0)
    m = trial.mag[r].mean(0)
    down = -a / np.linalg.norm(a)
    z = float(m @ down)
    h = float(np.linalg.norm(m - z * down))
    return np.array([h, 0.0, z])


def score(q_est, trial: Trial) -> dict:
    """BROAD's RMSE (degrees) of total, heading and inclination error over the movement samples."""
    tot, head, inc = quat_errors(q_est, trial.quat)
    mv = trial.movement & np.all(np.isfinite(trial.quat), axis=1)
    return {"total": float(np.degrees(rms(tot[mv]))), "heading": float(np.degrees(rms(head[mv]))),
            "inclination": float(np.degrees(rms(inc[mv])))}


def run_method(name, trial: Trial) -> np.ndarray:
    """Quaternions (N,4) of one method on a trial, one parameter set for every trial."""
    from ..base import run
    ref = reference_field(trial)
    if name == "FM":
        from ..fm import FM
        return run(FM(mag_ref=ref, bias_compensation=True, horizontal_mag=True), trial.gyro, trial.acc,
                   trial.mag, trial.dt).quat
    if name == "FMQ":
        from ..fmq import FMQ
        return run(FMQ(mag_ref=ref), trial.gyro, trial.acc, trial.mag, trial.dt).quat
    from .peers import run_peer
    return run_peer(name, trial.gyro, trial.acc, trial.mag, trial.dt, mag_ref=ref)


def benchmark(data_dir=None, methods=METHOD_KEYS, progress=None) -> dict:
    """``{trial: {method: {"total", "heading", "inclination"}}}`` over every trial found."""
    from .peers import available
    out = {}
    for f in trials(data_dir):
        t = load(f)
        out[t.name] = {}
        for m in methods:
            if m not in ("FM", "FMQ") and not available(m):
                continue
            out[t.name][m] = score(run_method(m, t), t)
            if progress:
                progress(t.name, m, out[t.name][m])
    return out


def format_table(res: dict, metric="total") -> str:
    trials_ = list(res)
    methods = [m for m in METHOD_KEYS if any(m in res[t] for t in trials_)]
    short = [t.split("_")[0] for t in trials_]
    lines = [f"BROAD {metric} RMSE (deg) — Laidig et al., Data 6(7):72, 2021 (CC BY 4.0)",
             f"{'method':<15}" + "".join(f"{s:>9}" for s in short)]
    for m in methods:
        lines.append(f"{m:<15}" + "".join(f"{res[t][m][metric]:>9.2f}" if m in res[t] else f"{'-':>9}"
                                          for t in trials_))
    return "\n".join(lines)


def markdown_tables(res: dict) -> str:
    """The three tables as Markdown (best value of each trial in bold)."""
    trials_ = list(res)
    methods = [m for m in METHOD_KEYS if any(m in res[t] for t in trials_)]
    out = []
    for metric in ("total", "heading", "inclination"):
        out += [f"## {metric} RMSE (deg)", "", "| method | " + " | ".join(t.split("_")[0] for t in trials_) + " | mean |",
                "|---" * (len(trials_) + 2) + "|"]
        best = {t: min(res[t][m][metric] for m in methods if m in res[t]) for t in trials_}
        for m in methods:
            vals = [res[t][m][metric] if m in res[t] else None for t in trials_]
            cells = ["-" if v is None else (f"**{v:.2f}**" if v == best[t] else f"{v:.2f}")
                     for v, t in zip(vals, trials_)]
            mean = f"{np.mean(vals):.2f}" if all(v is not None for v in vals) else "-"
            out.append(f"| {m} | " + " | ".join(cells) + f" | {mean} |")
        out.append("")
    out.append("Trials: " + ", ".join(trials_) + ". Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, BROAD — "
               "A Benchmark for Robust Inertial Orientation Estimation, Data 6(7):72, 2021 (CC BY 4.0).")
    return "\n".join(out)


def main_cli(args) -> int:
    import json
    import sys
    from ..provenance import provenance
    prov = provenance()
    methods = METHOD_KEYS
    if getattr(args, "methods", None):
        methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
        bad = [m for m in methods if m not in METHOD_KEYS]
        if bad or not methods:
            print(f"fieldahrs broad: error: unknown method {', '.join(bad) or '(none)'}; choose from "
                  f"{', '.join(METHOD_KEYS)}", file=sys.stderr)
            return 2
    try:
        res = benchmark(args.data, methods=methods, progress=None if args.json else
                        (lambda t, m, r: print(f"  {t} {m}: {r['total']:.2f}°", file=sys.stderr)))
    except (FileNotFoundError, ValueError) as e:
        print(f"fieldahrs broad: error: {e}", file=sys.stderr)
        return 2
    if getattr(args, "out", None):
        from ..provenance import write_markdown
        path = write_markdown(args.out, "BROAD: FM, FMQ and the peers on real recordings",
                              "fieldahrs broad --out " + str(args.out), markdown_tables(res), prov)
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print(json.dumps(res))
    else:
        for metric in ("total", "heading", "inclination"):
            print(format_table(res, metric))
            print()
    return 0
