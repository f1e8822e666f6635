"""Benchmark of the native AttitudeEstimator FMU (models/AttitudeEstimator.fmu) through fmpy (FMI 2.0):

    python examples/bench_native_fmu.py [--steps 20000]

prints the FMU size, instantiation to the first completed doStep (ms), and the cost of one
doStep with its setReal of the 9 inputs and getReal of the 13 outputs in fmpy's FMU2Slave loop
(median of 5 runs, µs), with the bare doStep beside it."""
import argparse
import statistics
import tempfile
import time

import numpy as np


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=20000)
    a = p.parse_args()
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fieldahrs.fmu import native_fmu
    d = tempfile.mkdtemp(prefix="fa_bench_")
    path = native_fmu.build(d, 2)
    md = read_model_description(str(path))
    unzip = extract(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr[f"{s}_{x}"] for s in ("gyro", "acc", "mag") for x in "xyz"]
    outs = [vr[n] for n in ("roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y",
                            "mag_bias_z", "roll_std", "pitch_std", "yaw_std")]
    u = [0.0, 0.0, 0.0, 0.0, 0.0, -9.80665, 30.7198, -4.1355, 39.0659]
    t0 = time.perf_counter()
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="b")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.setReal(ins, u)
    f.doStep(0.0, 0.01)
    first = time.perf_counter() - t0
    full, bare = [], []
    n = 1                              # steps done: each doStep starts at the FMU's time, n * 0.01
    for _ in range(5):
        t = time.perf_counter()
        for k in range(n, n + a.steps):
            f.setReal(ins, u)
            f.doStep(k * 0.01, 0.01)
            f.getReal(outs)
        n += a.steps
        full.append((time.perf_counter() - t) / a.steps)
        t = time.perf_counter()
        for k in range(n, n + a.steps):
            f.doStep(k * 0.01, 0.01)
        n += a.steps
        bare.append((time.perf_counter() - t) / a.steps)
    f.terminate()
    f.freeInstance()
    print(f"FMU size                                  {path.stat().st_size / 1000:8.1f} kB")
    print(f"instantiation to first doStep (fmpy)      {first * 1e3:8.2f} ms")
    print(f"doStep + setReal(9) + getReal(13) (fmpy)  {statistics.median(full) * 1e6:8.2f} µs")
    print(f"doStep alone (fmpy)                       {statistics.median(bare) * 1e6:8.2f} µs")


if __name__ == "__main__":
    main()
