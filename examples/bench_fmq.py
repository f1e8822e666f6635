"""Cost of FMQ per sample on its C kernel and interpreted, next to vqf's batch call:

    python examples/bench_fmq.py [--samples 100000] [--repeat 5]

``fieldahrs.run(FMQ(...))`` over noisy tumbling (fieldahrs.sim.synthetic.tumbling with a hard iron
and a gyro bias), µs per sample, the best of ``--repeat`` runs interleaved so that the rows see
the same machine load; the interpreted reference (fieldahrs.fmq.fmq_run on lists) on a tenth of
the samples; ``vqf.offlineVQF`` and ``VQF.updateBatch`` if vqf is importable.  Prints a table,
asserts nothing (the bit-identity of the two FMQ paths is tests/test_native_fmq.py's)."""
import argparse
import time

import numpy as np


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--samples", type=int, default=100_000)
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args()
    import fieldahrs as fa
    from fieldahrs import fmq
    from fieldahrs.sim.synthetic import tumbling
    n = a.samples
    mo = tumbling(duration=n / 100.0, mag_bias=(6.0, -4.0, 9.0))
    rng = np.random.default_rng(0)
    g = np.ascontiguousarray(mo.gyro + rng.normal(scale=0.003, size=mo.gyro.shape) + (0.005, -0.01, 0.008))
    acc = np.ascontiguousarray(mo.acc + rng.normal(scale=0.03, size=mo.acc.shape))
    mag = np.ascontiguousarray(mo.mag + rng.normal(scale=0.3, size=mo.mag.shape))
    dt = 0.01
    rows = {}

    def add(name, fn, count):
        t0 = time.perf_counter()
        fn()
        rows.setdefault(name, []).append((time.perf_counter() - t0) / count * 1e6)

    cases = [("FMQ run(), C" if fmq.NATIVE else "FMQ run(), interpreted", lambda: fa.run(fa.FMQ(), g, acc, mag, dt), n),
             ("FMQ rest + 30 ms delay, run()", lambda: fa.run(fa.FMQ(rest=True, mag_delay=0.03), g, acc, mag, dt), n),
             ("FMQ no ellipsoid fit, run()", lambda: fa.run(fa.FMQ(ellipsoid=False), g, acc, mag, dt), n),
             ("FMQ no mag. bias, run()", lambda: fa.run(fa.FMQ(bias_compensation=False), g, acc, mag, dt), n),
             ("FM + bias run()", lambda: fa.run(fa.FM(bias_compensation=True), g, acc, mag, dt), n)]
    try:
        import vqf
        cases.append(("vqf.offlineVQF", lambda: vqf.offlineVQF(g, acc, mag, dt), n))

        def batch():
            f = vqf.VQF(dt)
            f.updateBatch(g, acc, mag)
        cases.append(("vqf VQF.updateBatch", batch, n))
    except ImportError:
        vqf = None
    m = max(1, n // 10)

    def interp():
        e = fa.FMQ()
        v = [[float(x) for x in vec] for vec in e._vectors()]
        out = (np.empty((m, 3)), np.empty((m, 4)), np.empty(m, np.int64), np.empty((m, 3)), np.empty((m, 3)))
        fmq.fmq_run(*v, g[:m], acc[:m], mag[:m], np.full(m, dt), *out)
    for _ in range(a.repeat):
        for name, fn, count in cases:
            add(name, fn, count)
    add("FMQ interpreted reference (fmq_run)", interp, m)
    w = max(len(k) for k in rows)
    print(f"{n} samples of noisy tumbling, µs per sample (best of {a.repeat}; the interpreted row: one run of {m})")
    for k, v in rows.items():
        print(f"{k:{w}s}  {min(v):9.3f}")
    if vqf is not None:
        r = min(rows[cases[0][0]]) / min(rows["vqf VQF.updateBatch"])
        print(f"FMQ / vqf updateBatch: {r:.2f}  (target: <= 2)")


if __name__ == "__main__":
    main()
