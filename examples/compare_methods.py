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


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out")
    args = p.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    m, gyro, acc, mag = scenario()
    rows, yaw_err = [], {}
    for cls in (fa.FM, fa.SR, fa.NECF, fa.EKF, fa.CF):
        for bc in (True, False):
            r = fa.run(cls(bias_compensation=bc), gyro, acc, mag, m.dt)
            e = np.degrees(euler_errors(r.euler, m.euler))[1000:]
            rows.append((cls.name, "compensated" if bc else "not compensated", e))
            if bc:
                yaw_err[cls.name] = e[:, 2]
    print(f"{'method':<6} {'bias':<16} " + " ".join(f"{s + ' ' + a:>11}" for s in STAT_NAMES
                                                   for a in ("roll", "pitch", "yaw")))
    for name, bc, e in rows:
        stats = paper_stats(e)
        print(f"{name:<6} {bc:<16} " + " ".join(f"{v:>11.4f}" for s in STAT_NAMES for v in stats[s]))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    t = m.t[1000:]
    for name, e in yaw_err.items():
        ax.plot(t, e, lw=0.8, label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("yaw error (deg)")
    ax.set_title("Yaw error, bias compensated (simulated)")
    ax.legend()
    path = save(fig, out / "yaw_error.png", dpi=120)
    print(f"plot saved to {path}")


if __name__ == "__main__":
    main()
