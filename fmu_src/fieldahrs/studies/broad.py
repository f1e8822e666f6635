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

Leave one out.  Eleven trials are few, and a default chosen for its mean over them is tuned to
them; the trials not here and other sensors would see it do worse.  So FMQ is also scored by
leaving one trial out at a time (:func:`fmq_loo`): for each trial k, of the candidate settings
:data:`FMQ_GRID` the one with the lowest mean total RMSE over the other trials is chosen
(:func:`loo_select`; ties go to the earlier point, the defaults first) and scored on k.  The mean
of those scores, the LOO mean, estimates what choosing among the candidates on data is worth on a
trial that took no part in the choice; the defaults' plain mean sits beside it.
"""
from __future__ import annotations

import itertools
import math
import pathlib
from dataclasses import dataclass

import numpy as np

from ..metrics import quat_errors, rms
from ..rotation import quat_multiply_array

__all__ = ["Trial", "load", "trials", "reference_field", "score", "DEFAULT_DIR", "METHOD_KEYS", "benchmark",
           "format_table", "main_cli", "data_folder", "DATA_ENV", "FMQ_GRID", "GRID_AXES", "grid_scores",
           "loo_select", "fmq_loo", "format_loo", "markdown_loo", "run_fmq"]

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
        return run_fmq(trial)
    from .peers import run_peer
    return run_peer(name, trial.gyro, trial.acc, trial.mag, trial.dt, mag_ref=ref)


#: The axes of the leave-one-out grid: (what, ((label, FMQ keywords), ...)), the first value of each
#: FMQ's default (so that ``g0`` is FMQ with its defaults, tested).  Each is a choice the physics
#: leaves open and that vqf (tuned by its authors on BROAD) settles otherwise:
#:
#: * ``rest``: the gyro bias measured at rest (``rest``, vqf's rest detector and thresholds), the
#:   bias variances opened to ``rest_bias_std`` = 0.03 °/s on leaving rest (``on``) or not at all
#:   (``on,0``: the bias learnt at rest kept as it is);
#: * ``hm``: the magnetometer's full vector (FMQ's default) or its horizontal part only (eqs. 46-49,
#:   ``horizontal_mag``; vqf's magnetometer corrects the heading alone), i.e. whether the field's
#:   dip is trusted to inform the inclination;
#: * ``alp``: the accelerometer's low-pass ``acc_lowpass``, 1 s or 2 s (the longer one averages
#:   more of a translation out and more of the gyro's errors in);
#: * ``tm``: the magnetometer's correction time constant ``tau_mag``, FMQ's 6 s or vqf's 9 s.
GRID_AXES = (
    ("rest", (("off", {"rest": False}), ("on", {"rest": True, "rest_bias_std": math.radians(0.03)}),
              ("on,0", {"rest": True, "rest_bias_std": 0.0}))),
    ("hm", (("off", {"horizontal_mag": False}), ("on", {"horizontal_mag": True}))),
    ("alp", (("1", {"acc_lowpass": 1.0}), ("2", {"acc_lowpass": 2.0}))),
    ("tm", (("6", {"tau_mag": 6.0}), ("9", {"tau_mag": 9.0}))),
)


def _grid(axes=GRID_AXES):
    """The full factorial of ``axes``: ``((id, description, FMQ keywords), ...)``, ids ``g0``,
    ``g1``, ... in the order of :func:`itertools.product` (the first values of every axis first)."""
    out = []
    for i, combo in enumerate(itertools.product(*(vals for _, vals in axes))):
        kw = {}
        for _, k in combo:
            kw.update(k)
        what = " ".join(f"{a}={lab}" for (a, _), (lab, _) in zip(axes, combo))
        out.append((f"g{i}", what, kw))
    return tuple(out)


#: the candidate FMQ settings of :func:`fmq_loo`: ``(id, description, FMQ keywords)``, 3 x 2 x 2 x 2
#: = 24 points of :data:`GRID_AXES`, ``g0`` FMQ's defaults
FMQ_GRID = _grid()


def run_fmq(trial: Trial, **kw) -> np.ndarray:
    """FMQ's quaternions on a trial with its defaults changed by ``kw``."""
    from ..base import run
    from ..fmq import FMQ
    return run(FMQ(mag_ref=reference_field(trial), **kw), trial.gyro, trial.acc, trial.mag, trial.dt).quat


def grid_scores(data_dir=None, grid=FMQ_GRID, progress=None) -> dict:
    """``{trial: [score of each grid point]}`` (each :func:`score`'s dict) over every trial found."""
    out = {}
    for f in trials(data_dir):
        t = load(f)
        out[t.name] = [score(run_fmq(t, **kw), t) for _, _, kw in grid]
        if progress:
            progress(t.name, out[t.name])
    return out


def loo_select(scores):
    """Leave one out on a (points, trials) matrix of errors: for each trial k the point with the
    lowest mean over the other trials (the first of equals; a non-finite error counts as infinite).

    Returns
    -------
    choice : (trials,) int
        The point chosen without trial k.
    loo : (trials,) float
        ``scores[choice[k], k]``: its error on trial k.
    """
    s = np.asarray(scores, dtype=float)
    if s.ndim != 2 or s.shape[0] < 1:
        raise ValueError(f"scores must be a (points, trials) matrix, got shape {s.shape}")
    if s.shape[1] < 2:
        raise ValueError(f"leave one out needs at least 2 trials, got {s.shape[1]}")
    s = np.where(np.isfinite(s), s, np.inf)
    k = s.shape[1]
    choice = np.empty(k, dtype=int)
    for j in range(k):
        rest = np.delete(s, j, axis=1).sum(axis=1)       # the sum ranks like the mean (same count)
        choice[j] = int(np.argmin(rest))                 # argmin: the first of equals
    return choice, s[choice, np.arange(k)]


def fmq_loo(grid_res: dict, grid=FMQ_GRID, metric="total") -> dict:
    """The leave-one-out result from :func:`grid_scores`' output.

    Returns ``{"metric", "grid": [{"id", "settings", "keywords", "scores": {trial: error},
    "mean"}], "trials": {trial: {"choice", "total", "heading", "inclination"}}, "mean",
    "default_mean", "all_choice"}``: per trial the point chosen without it and its errors there,
    the LOO mean, the defaults' (``g0``) plain mean and the point the mean over every trial
    chooses (what a default taken from all of them would be).
    """
    names = list(grid_res)
    m = np.array([[grid_res[t][g][metric] for t in names] for g in range(len(grid))])
    choice, loo = loo_select(m)
    full = np.where(np.isfinite(m), m, np.inf).mean(axis=1)
    return {"metric": metric,
            "grid": [{"id": gid, "settings": what, "keywords": kw,
                      "scores": {t: float(m[g, j]) for j, t in enumerate(names)}, "mean": float(full[g])}
                     for g, (gid, what, kw) in enumerate(grid)],
            "trials": {t: {"choice": grid[int(choice[j])][0], **grid_res[t][int(choice[j])]}
                       for j, t in enumerate(names)},
            "mean": float(np.mean(loo)), "default_mean": float(full[0]),
            "all_choice": grid[int(np.argmin(full))][0]}


def _loo_rows(res: dict, loo: dict):
    """(label, [cell per trial], mean or None) rows of the leave-one-out table."""
    names = list(loo["trials"])
    val = [loo["trials"][t]["total"] for t in names]
    rows = [("FMQ LOO", [f"{v:.2f}" for v in val], f"{loo['mean']:.2f}"),
            ("chosen", [loo["trials"][t]["choice"] for t in names], None),
            ("FMQ (defaults, g0)", [f"{loo['grid'][0]['scores'][t]:.2f}" for t in names], f"{loo['default_mean']:.2f}")]
    if all("vqf" in res.get(t, {}) for t in names):
        vq = [res[t]["vqf"]["total"] for t in names]
        rows.append(("vqf", [f"{v:.2f}" for v in vq], f"{np.mean(vq):.2f}"))
        rows.append(("FMQ LOO / vqf", [f"{a / b:.2f}" for a, b in zip(val, vq)], None))
    return rows


def _loo_wins(res: dict, loo: dict):
    """``[(peer, trials where FMQ LOO is below it, trials)]`` for every peer run on every trial."""
    names = list(loo["trials"])
    out = []
    for m in METHOD_KEYS[2:]:
        if all(m in res.get(t, {}) for t in names):
            out.append((m, sum(loo["trials"][t]["total"] < res[t][m]["total"] for t in names), len(names)))
    return out


def format_loo(res: dict, loo: dict) -> str:
    """The leave-one-out block of the text output: the LOO row, the chosen points and the means."""
    names = list(loo["trials"])
    short = [t.split("_")[0] for t in names]
    lines = [f"FMQ leave-one-out over {len(loo['grid'])} candidate settings (broad.FMQ_GRID): each trial with "
             f"the one best on the others ({loo['metric']} RMSE, deg)",
             f"{'':<19}" + "".join(f"{s:>8}" for s in short) + f"{'mean':>8}"]
    for lab, cells, mean in _loo_rows(res, loo):
        lines.append(f"{lab:<19}" + "".join(f"{c:>8}" for c in cells) + (f"{mean:>8}" if mean else ""))
    used = sorted({loo["trials"][t]["choice"] for t in names} | {loo["all_choice"], "g0"}, key=lambda g: int(g[1:]))
    for g in used:
        e = next(e for e in loo["grid"] if e["id"] == g)
        lines.append(f"  {g:<4} {e['settings']:<40} mean {e['mean']:.2f}")
    lines.append(f"means: FMQ defaults {loo['default_mean']:.2f}, FMQ LOO {loo['mean']:.2f}"
                 + "".join(f", {m} {np.mean([res[t][m]['total'] for t in names]):.2f}"
                           for m in ("vqf",) if all(m in res.get(t, {}) for t in names))
                 + f"; the mean over every trial chooses {loo['all_choice']}")
    wins = _loo_wins(res, loo)
    if wins:
        lines.append("FMQ LOO below: " + ", ".join(f"{m} {w}/{n}" for m, w, n in wins))
    return "\n".join(lines)


def markdown_loo(res: dict, loo: dict) -> str:
    """The leave-one-out tables as Markdown: the LOO row with the choices and the means, then every
    candidate's errors."""
    names = list(loo["trials"])
    short = [t.split("_")[0] for t in names]
    out = [f"## FMQ leave-one-out ({loo['metric']} RMSE, deg)", "",
           f"Each trial scored with the candidate setting (below) that has the lowest mean {loo['metric']} RMSE "
           "over the other trials (`FMQ_GRID` in `fieldahrs/studies/broad.py`; ties to the earlier, `g0` is "
           "FMQ's defaults). The LOO mean is what choosing among the candidates is worth on a trial that "
           f"took no part in the choice. The mean over all {len(names)} trials chooses {loo['all_choice']}.", "",
           "| | " + " | ".join(short) + " | mean |", "|---" * (len(names) + 2) + "|"]
    for lab, cells, mean in _loo_rows(res, loo):
        out.append(f"| {lab} | " + " | ".join(cells) + f" | {mean or ''} |")
    wins = _loo_wins(res, loo)
    if wins:
        out += ["", "FMQ LOO below " + ", ".join(f"{m} on {w} of {n}" for m, w, n in wins) + " trials."]
    out += ["", f"## FMQ candidate settings ({loo['metric']} RMSE, deg)", "",
            "| point | settings | " + " | ".join(short) + " | mean |", "|---" * (len(names) + 3) + "|"]
    best = {t: min(e["scores"][t] for e in loo["grid"]) for t in names}
    for e in loo["grid"]:
        cells = [(f"**{e['scores'][t]:.2f}**" if e["scores"][t] == best[t] else f"{e['scores'][t]:.2f}") for t in names]
        out.append(f"| {e['id']} | {e['settings']} | " + " | ".join(cells) + f" | {e['mean']:.2f} |")
    out.append("")
    return "\n".join(out)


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


def markdown_tables(res: dict, loo=None) -> str:
    """The three tables as Markdown (best value of each trial in bold), then the leave-one-out
    tables of ``loo`` (:func:`fmq_loo`) when given."""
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
    if loo is not None:
        out.append(markdown_loo(res, loo))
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
    quiet = args.json
    try:
        res = benchmark(args.data, methods=methods, progress=None if quiet else
                        (lambda t, m, r: print(f"  {t} {m}: {r['total']:.2f}°", file=sys.stderr)))
        loo, why = None, None
        if "FMQ" not in methods:
            why = "FMQ not among --methods"
        elif len(res) < 2:
            why = f"needs at least 2 trials, {len(res)} found"
        else:
            g = grid_scores(args.data, progress=None if quiet else (lambda t, r: print(
                f"  {t} FMQ grid: {min(v['total'] for v in r):.2f}-{max(v['total'] for v in r):.2f}°",
                file=sys.stderr)))
            loo = fmq_loo(g)
    except (FileNotFoundError, ValueError) as e:
        print(f"fieldahrs broad: error: {e}", file=sys.stderr)
        return 2
    if getattr(args, "out", None):
        from ..provenance import write_markdown
        path = write_markdown(args.out, "BROAD: FM, FMQ and the peers on real recordings",
                              "fieldahrs broad --out " + str(args.out), markdown_tables(res, loo), prov)
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print(json.dumps({"trials": res, "fmq_loo": loo if loo is not None else {"skipped": why}}))
    else:
        for metric in ("total", "heading", "inclination"):
            print(format_table(res, metric))
            print()
        print(format_loo(res, loo) if loo is not None else f"FMQ leave-one-out: skipped, {why}")
    return 0
