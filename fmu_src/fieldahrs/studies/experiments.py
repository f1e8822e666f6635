"""The paper's experiments reproduced in simulation, as Monte Carlo studies distributed with Dask.

``fieldahrs reproduce [exp1|exp2|timing|all] [--runs N] [--out DIR] [--scheduler ADDRESS] [--workers N]``

* **Table 3 analogue** — ``exp1_circle`` with the 3DM-GX4-25 preset, errors against a FOG-grade
  reference (Spatial FOG preset): Mn, MnA, Std, PtP of roll, pitch, yaw for FM, SR, NECF, EKF, CF
  with and without bias compensation, FM with the horizontal-only option, and the off-the-shelf
  AHRS row (the paper's vendor "AHRS CF") stood in by ``imufusion`` and ``vqf`` on the same data.
* **Table 4 analogue** — ``exp2_circle`` and ``exp2_rectangle`` with the 3DM-GX3-25 and a DVL:
  dead-reckoned end point and distance error per method.
* **Table 5 analogue** — time per iteration of each method in one process (:mod:`fieldahrs.studies.bench`).

Every number is a mean ± standard deviation over ``--runs`` seeds.  Each run is one Dask task that
simulates its data, runs every method and returns only its statistics (no raw series are kept,
except a decimated yaw-error trace of the first seed for the figures), so memory does not grow
with the number of runs.  Results are ordered by seed, so they are identical whatever the number
of workers.  Without ``--scheduler`` a local cluster is started (``--workers``, default 2).
"""
from __future__ import annotations

import pathlib
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..metrics import STAT_NAMES
from .study import SCENARIO_DEFAULTS, parse_estimator, score_methods

__all__ = ["EXP1_METHODS", "EXP2_METHODS", "run_one", "connect", "monte_carlo", "StudySummary", "reproduce", "main_cli"]

EXP1_METHODS = ("FM+bias", "FM", "FM+horizontal+bias", "SR+bias", "SR", "NECF+bias", "NECF", "EKF+bias", "EKF",
                "CF+bias", "CF")
EXP1_PEERS = ("imufusion", "vqf")
EXP2_METHODS = ("FM+bias", "FM", "SR+bias", "NECF+bias", "EKF+bias", "EKF", "CF+bias", "CF")
_DECIMATE = 10


def run_one(spec: dict) -> dict:
    """One Monte Carlo run: simulate ``spec['scenario']`` with ``spec['seed']``, score every method
    (:func:`fieldahrs.studies.study.score_methods`).

    Returns plain data: per method the paper's statistics (degrees) and, with a DVL, the
    dead-reckoned end point and distance to the origin (m); with ``keep`` a decimated yaw-error
    trace and dead-reckoned path for the figures.
    """
    keep = spec.get("keep", False)
    _, traj, data, rows = score_methods(
        spec["scenario"], spec["seed"], spec["methods"], spec.get("peers", ()), spec.get("preset"), spec.get("dvl"),
        spec.get("reference", "spatial_fog"), spec.get("skip", 10.0), spec.get("scenario_kw"), spec.get("sensor_kw"))
    out = {"seed": spec["seed"], "attitude": {}, "dr": {}, "series": {}, "paths": {}}
    for row in rows:
        label = row["method"]
        out["attitude"][label] = {k: v.tolist() for k, v in row["stats"].items()}
        if "end" in row:
            out["dr"][label] = {"end": row["end"].tolist(), "distance": row["distance"]}
            if keep:
                out["paths"][label] = row["path"][::_DECIMATE * 10, :2].tolist()
        if keep:
            out["series"][label] = row["err"][::_DECIMATE, 2].tolist()
    if keep and data.dvl is not None:
        out["paths"]["truth"] = traj.pos[::_DECIMATE * 10, :2].tolist()
    return out


@dataclass
class StudySummary:
    scenario: str
    runs: list                                 #: per-run results (statistics only), by seed
    methods: list = field(default_factory=list)

    def attitude(self, method):
        """{stat: (mean (3,), std (3,))} over the runs."""
        out = {}
        for s in STAT_NAMES:
            v = np.array([r["attitude"][method][s] for r in self.runs])
            out[s] = (v.mean(0), v.std(0))
        return out

    def dead_reckoning(self, method):
        ends = np.array([r["dr"][method]["end"] for r in self.runs])
        d = np.array([r["dr"][method]["distance"] for r in self.runs])
        return ends.mean(0), ends.std(0), d.mean(), d.std()

    def table3_rows(self):
        for m in self.methods:
            a = self.attitude(m)
            row = {"method": m}
            for s in STAT_NAMES:
                for i, ax in enumerate(("roll", "pitch", "yaw")):
                    row[f"{s}_{ax}_mean"] = float(a[s][0][i])
                    row[f"{s}_{ax}_std"] = float(a[s][1][i])
            yield row

    def table4_rows(self):
        for m in self.methods:
            if m not in self.runs[0]["dr"]:
                continue
            e, es, d, ds = self.dead_reckoning(m)
            yield {"method": m, "end_north_mean": e[0], "end_east_mean": e[1], "end_down_mean": e[2],
                   "end_north_std": es[0], "end_east_std": es[1], "end_down_std": es[2],
                   "distance_mean": d, "distance_std": ds}


def _progress(done, total, t0, label):
    if not sys.stderr.isatty() and done not in (total,) and done % max(1, total // 10):
        return
    w = 30
    k = int(w * done / total)
    eta = (time.time() - t0) / max(done, 1) * (total - done)
    sys.stderr.write(f"\r{label} [{'#' * k}{'.' * (w - k)}] {done}/{total} runs, eta {eta:5.0f} s")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def connect(scheduler=None, workers=2):
    """A Dask client: to the scheduler at ``scheduler``, or to a new local cluster of ``workers``
    single-threaded processes.  Returns ``(client, cluster)``; ``cluster`` is None when connecting."""
    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, dashboard_address=":0")
    return Client(cluster), cluster


def _disconnect(client, cluster):
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()


def monte_carlo(scenario, runs=8, methods=EXP1_METHODS, peers=(), seeds=None, client=None, scheduler=None,
                workers=2, keep_first=True, progress=True, **spec_kw) -> StudySummary:
    """Run ``runs`` seeds of ``scenario`` as Dask tasks and collect their statistics by seed.

    ``client``: an existing ``distributed.Client``; else ``scheduler`` (address of a running
    cluster) or a new ``LocalCluster`` of ``workers`` single-threaded worker processes.
    """
    if scenario not in SCENARIO_DEFAULTS:
        raise ValueError(f"unknown scenario {scenario!r}; choose one of {', '.join(SCENARIO_DEFAULTS)}")
    seeds = list(range(int(runs))) if seeds is None else [int(s) for s in seeds]
    if not seeds:
        raise ValueError("runs must be at least 1")
    for m in methods:
        parse_estimator(m)
    specs = [dict(scenario=scenario, seed=s, methods=list(methods), peers=list(peers), keep=keep_first and i == 0,
                  **spec_kw) for i, s in enumerate(seeds)]
    own = None
    if client is None:
        client, own = connect(scheduler, workers)
    try:
        from distributed import as_completed
        futures = client.map(run_one, specs, pure=False)
        results = {}
        t0 = time.time()
        for i, fut in enumerate(as_completed(futures), 1):
            r = fut.result()
            results[r["seed"]] = r
            if progress:
                _progress(i, len(specs), t0, scenario)
    finally:
        if own is not None:
            _disconnect(client, own)
    labels = [parse_estimator(m)[0] for m in methods] + [p for p in peers if p in results[seeds[0]]["attitude"]]
    return StudySummary(scenario, [results[s] for s in seeds], labels)


# ----------------------------------------------------------------------------- output
def _pm(mean, std, nd=4):
    return f"{mean:.{nd}f} ± {std:.{nd}f}"


def _write_table(path_base, rows, title, fmt_cols):
    import csv
    rows = list(rows)
    with open(f"{path_base}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    head, getters = zip(*fmt_cols)
    lines = [f"## {title}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join(g(r) for g in getters) + " |")
    text = "\n".join(lines) + "\n"
    with open(f"{path_base}.md", "w") as fh:
        fh.write(text)
    return text


def table3(summary: StudySummary, out) -> str:
    cols = [("method", lambda r: r["method"])]
    for s in STAT_NAMES:
        for ax in ("roll", "pitch", "yaw"):
            cols.append((f"{s} {ax}", lambda r, s=s, ax=ax: _pm(r[f"{s}_{ax}_mean"], r[f"{s}_{ax}_std"], 3)))
    return _write_table(pathlib.Path(out) / "table3_exp1", summary.table3_rows(),
                        f"Table 3 analogue: {summary.scenario}, error statistics in degrees, mean ± std over "
                        f"{len(summary.runs)} runs", cols)


def table4(summaries, out) -> str:
    cols = [("method", lambda r: r["method"]), ("trajectory", lambda r: r["trajectory"]),
            ("end point N, E, D (m)", lambda r: f"({r['end_north_mean']:.3f}, {r['end_east_mean']:.3f}, "
                                                 f"{r['end_down_mean']:.3f})"),
            ("distance error (m)", lambda r: _pm(r["distance_mean"], r["distance_std"], 3))]
    rows = []
    for s in summaries:
        for r in s.table4_rows():
            rows.append({"trajectory": s.scenario, **r})
    return _write_table(pathlib.Path(out) / "table4_exp2", rows,
                        f"Table 4 analogue: dead-reckoned end point, mean ± std over {len(summaries[0].runs)} runs",
                        cols)


def table5(out, samples=20000) -> str:
    from .bench import bench_ours, make_input
    g, a, m, dt = make_input(samples)
    rows = [{"method": lab, "us_per_iteration": us} for lab, _, us in bench_ours(g, a, m, dt, repeat=3)]
    return _write_table(pathlib.Path(out) / "table5_timing", rows,
                        f"Table 5 analogue: time per iteration (µs, {samples} samples, one process; every method "
                        "on the C kernel where it is built, the '(interpreted)' rows FM's interpreted Python)",
                        [("method", lambda r: r["method"]), ("µs / iteration", lambda r: f"{r['us_per_iteration']:.2f}")])


def findings(s1: StudySummary) -> list:
    """The paper's qualitative claims checked on the Table 3 analogue."""
    out = []
    yaw_ptp = {m: s1.attitude(m)["PtP"][0][2] for m in s1.methods}
    comp = [m for m in s1.methods if m.endswith("+bias") and "horizontal" not in m]
    best = min(comp, key=yaw_ptp.get)
    out.append(("FM has the best yaw peak-to-peak (bias compensated methods)", best == "FM+bias",
                "lowest yaw PtP: " + ", ".join(f"{m} {yaw_ptp[m]:.2f}°" for m in sorted(comp, key=yaw_ptp.get)[:3])))
    a_b, a_n = s1.attitude("FM+bias")["MnA"][0][2], s1.attitude("FM")["MnA"][0][2]
    out.append(("bias compensation helps FM (yaw MnA)", a_b < a_n, f"{a_b:.3f}° compensated vs {a_n:.3f}° not"))
    if "FM+horizontal+bias" in s1.methods:
        rp_h = s1.attitude("FM+horizontal+bias")["MnA"][0][:2]
        rp_f = s1.attitude("FM+bias")["MnA"][0][:2]
        out.append(("horizontal-only magnetometer lowers FM's roll/pitch error", bool(np.all(rp_h < rp_f)),
                    f"roll/pitch MnA {rp_h[0]:.3f}/{rp_h[1]:.3f}° horizontal vs {rp_f[0]:.3f}/{rp_f[1]:.3f}° full"))
    return out


def figures(s1: StudySummary | None, s2: list, out):
    from .plotting import pyplot, save
    plt = pyplot()
    out = pathlib.Path(out)
    paths = []
    if s1 is not None:
        r0 = s1.runs[0]
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for ax, comp in zip(axes, (True, False)):
            for m, e in r0["series"].items():
                if (m.endswith("+bias") == comp) or (not comp and m in ("imufusion", "vqf")):
                    if "horizontal" in m:
                        continue
                    t = np.arange(len(e)) * _DECIMATE * 0.01
                    ax.plot(t, e, lw=0.7, label=m)
            ax.set_ylabel("yaw error (deg)")
            ax.set_title("(a) bias estimation used" if comp else "(b) bias estimation not used")
            ax.legend(fontsize=7, ncol=4)
        axes[-1].set_xlabel("time (s)")
        paths.append(save(fig, out / "fig4_yaw_error.png"))
        fig, axes = plt.subplots(1, 4, figsize=(12, 3.5))
        for ax, s in zip(axes, STAT_NAMES):
            vals = [s1.attitude(m)[s] for m in s1.methods]
            ax.bar(range(len(vals)), [v[0][2] for v in vals], yerr=[v[1][2] for v in vals], color="C0")
            ax.set_xticks(range(len(vals)))
            ax.set_xticklabels(s1.methods, rotation=90, fontsize=7)
            ax.set_title(f"yaw {s} (deg)")
        paths.append(save(fig, out / "fig5_yaw_statistics.png"))
    if s2:
        fig, axes = plt.subplots(1, len(s2), figsize=(6 * len(s2), 5))
        axes = np.atleast_1d(axes)
        for ax, s in zip(axes, s2):
            for m, p in s.runs[0]["paths"].items():
                p = np.array(p)
                ax.plot(p[:, 1], p[:, 0], lw=1.2 if m == "truth" else 0.8, label=m,
                        color="k" if m == "truth" else None)
            ax.set_aspect("equal")
            ax.set_xlabel("east (m)")
            ax.set_ylabel("north (m)")
            ax.set_title(s.scenario)
            ax.legend(fontsize=7)
        paths.append(save(fig, out / "fig8_dead_reckoning.png"))
    return paths


def reproduce(what="all", runs=8, out="out/reproduce", scheduler=None, workers=2, scenario_kw=None,
              progress=True):
    """Write the tables (CSV + Markdown), the findings and the figures; returns the Markdown text."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    texts = []
    s1 = None
    s2 = []
    client = cluster = None
    if what in ("exp1", "exp2", "all"):
        client, cluster = connect(scheduler, workers)
    try:
        if what in ("exp1", "all"):
            s1 = monte_carlo("exp1_circle", runs, EXP1_METHODS, EXP1_PEERS, client=client, progress=progress,
                             scenario_kw=(scenario_kw or {}).get("exp1_circle", {}))
            texts.append(table3(s1, out))
            lines = ["## Findings of the paper, checked", ""]
            for claim, holds, detail in findings(s1):
                lines.append(f"- {claim}: **{'holds' if holds else 'does not hold'}** ({detail})")
            texts.append("\n".join(lines) + "\n")
        if what in ("exp2", "all"):
            for sc in ("exp2_circle", "exp2_rectangle"):
                s2.append(monte_carlo(sc, runs, EXP2_METHODS, client=client, progress=progress,
                                      scenario_kw=(scenario_kw or {}).get(sc, {})))
            texts.append(table4(s2, out))
    finally:
        _disconnect(client, cluster)
    if what in ("timing", "all"):
        texts.append(table5(out))
    figures(s1, s2, out)
    text = "\n".join(texts)
    (out / "README.md").write_text("# Reproduction of Ko et al. (2019) in simulation\n\n" + text)
    return text


def main_cli(args) -> int:
    text = reproduce(args.what, args.runs, args.out, args.scheduler, args.workers)
    print(text)
    print(f"written to {args.out}")
    return 0
