"""Library only: run every estimator on the same simulated motion, print the paper's error
statistics and save a yaw-error plot (like the paper's Figure 4).

    python examples/compare_methods.py [--out out]
"""
from __future__ import annotations

import argparse
import pathlib

import numpy as np

import fieldahrs as fa
from fieldahrs.metrics import STAT_NAMES, euler_errors, paper_stats
from fieldahrs.studies.plotting import pyplot, save
from fieldahrs.sim.synthetic import from_rates


def scenario(seed=0, duration=600.0, rate=100.0):
    """Slow turns with roll/pitch sway, noisy MEMS-grade sensors and a hard-iron bias."""
    rng = np.random.default_rng(seed)
    n = int(duration * rate)
    t = np.arange(n) / rate
    w = np.column_stack([0.15 * np.sin(0.7 * t), 0.12 * np.cos(0.45 * t + 0.3),
                         0.25 * np.sin(0.02 * t) + 0.05])
    m = from_rates(w, 1.0 / rate, mag_bias=(6.0, -4.0, 9.0))
    gyro = m.gyro + 0.002 + rng.normal(scale=0.003, size=m.gyro.shape)
    acc = m.acc + rng.normal(scale=0.04, size=m.acc.shape)
    mag = m.mag + rng.normal(scale=0.3, size=m.mag.shape)
    return m, gyro, acc, mag


#: the start left out of the statistics and the plot, s (the filters converge)
SKIP = 10.0
#: the width of one number of the table
W = 9


def table(rows, duration, rate) -> str:
    """The statistics table: one row per (method, bias), the four statistics of each axis under
    the axis and its unit (deg)."""
    group = 4 * W
    axes = ("roll", "pitch", "yaw")
    lines = [f"attitude error, estimate - truth, in deg ({duration:g} s at {rate:g} Hz, the first {SKIP:g} s "
             "skipped): Mn mean, MnA mean absolute, Std standard deviation, PtP peak to peak",
             f"{'method':<6} {'mag bias':<16}" + "".join(f" | {a + ' (deg)':^{group}}" for a in axes),
             f"{'':<6} {'':<16}" + "".join(" | " + "".join(f"{s:>{W}}" for s in STAT_NAMES) for _ in axes)]
    for name, bc, e in rows:
        stats = paper_stats(e)
        lines.append(f"{name:<6} {bc:<16}" + "".join(" | " + "".join(f"{stats[s][i]:>{W}.4f}" for s in STAT_NAMES)
                                                    for i in range(len(axes))))
    return "\n".join(line.rstrip() for line in lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out")
    args = p.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    m, gyro, acc, mag = scenario()
    k0 = int(round(SKIP / m.dt))
    rows, yaw_err = [], {}
    for cls in (fa.FM, fa.SR, fa.NECF, fa.EKF, fa.CF):
        for bc in (True, False):
            r = fa.run(cls(bias_compensation=bc), gyro, acc, mag, m.dt)
            e = np.degrees(euler_errors(r.euler, m.euler))[k0:]
            rows.append((cls.name, "compensated" if bc else "not compensated", e))
            if bc:
                yaw_err[cls.name] = e[:, 2]
    print(table(rows, len(m.t) * m.dt, 1.0 / m.dt))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    t = m.t[k0:]
    for name, e in yaw_err.items():
        ax.plot(t, e, lw=0.8, label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("yaw error (deg)")
    ax.set_title(f"Yaw error (estimate - truth), bias compensated, simulated; the first {SKIP:g} s left out")
    ax.grid(True, alpha=0.4)
    ax.legend()
    path = save(fig, out / "yaw_error.png", dpi=120)
    print(f"plot saved to {path}")


if __name__ == "__main__":
    main()
