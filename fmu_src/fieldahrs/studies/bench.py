"""Speed benchmark of the estimators, next to the peers run in the same process.

``fieldahrs bench [--samples N] [--json] [--first-use R] [--native]`` (or ``python -m fieldahrs.studies.bench``)

Every method gets the same N-sample, 100 Hz input (a noisy tumbling motion with a
hard-iron bias) and is timed per sample, one Python call per sample, as a user's loop
or the FMU calls it.  The peers are ``ahrs`` 0.4 (EKF, Mahony, Madgwick), ``imufusion`` and
``vqf`` (per-sample ``update``; ``vqf`` also through its compiled batch loop).  A peer that
is not installed is reported as such.  Timings are wall-clock medians of ``--repeat`` runs.

Every method runs on the C kernel (:mod:`fieldahrs.native`) where it is built ("fieldahrs (C)"),
interpreted otherwise; the rows "run()" time :func:`fieldahrs.run` over the whole arrays per sample (one call for N
samples, as vqf's compiled batch call), the rows "fa_fm_run" the C loop alone, and the rows
"BatchFM" :class:`fieldahrs.batch.BatchFM` with ``--batch`` M runs (µs per run and sample; the
steps/s are printed below the table).  The rows "(interpreted)" run FM's step function
interpreted, as without the kernel.  Every method being compiled alike, method-to-method ratios
(the paper's Table 5) compare algorithms.  The "first use, fresh process" table (``--first-use R``
processes each, :func:`bench_first_use`) is the time from ``import fieldahrs`` to the first
estimate in a new interpreter, with the interpreter's own start for reference.

``--native`` times the C kernel alone instead (:func:`bench_native_calls`: one FM step from Python
by each calling convention of :mod:`fieldahrs.native`; :func:`bench_native_methods`: ``fieldahrs.run``
of every paper method on the kernel against its interpreted reference; no progress lines).

Each row is reported on stderr as it is measured (``bench: FM + bias step() ... 0.820 µs/sample``;
not with ``--json``); stdout has the table alone.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time

import numpy as np

from .. import CF, EKF, FM, FMQ, NECF, SR
from .. import fm as _fm
from ..fm import fm_step
from ..sim.synthetic import tumbling

__all__ = ["make_input", "progress_to", "bench_ours", "bench_run", "bench_peers", "bench_batch", "bench_first_use",
           "bench_native_calls", "bench_native_methods", "vqf_ratios", "InterpretedFM", "main"]


def make_input(n: int = 100_000, rate: float = 100.0, seed: int = 1):
    """Noisy tumbling motion with a hard-iron bias: (gyro, acc, mag, dt)."""
    rng = np.random.default_rng(seed)
    m = tumbling(duration=n / rate, rate=rate, amplitude=0.3, mag_bias=(8.0, -5.0, 12.0))
    gyro = m.gyro + rng.normal(scale=0.003, size=m.gyro.shape)
    acc = m.acc + rng.normal(scale=0.03, size=m.acc.shape)
    mag = m.mag + rng.normal(scale=0.3, size=m.mag.shape)
    return gyro, acc, mag, m.dt


class InterpretedFM(FM):
    """FM on the interpreted :func:`fieldahrs.fm.fm_step` with list state vectors, as it runs
    without the C kernel: the interpreted reference's own speed, next to the C rows."""
    _kernel = staticmethod(fm_step)

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._xs = [float(v) for v in self._xs]
        bf = self.bias_filter
        bf._a, bf._p = [float(v) for v in bf._a], [float(v) for v in bf._p]

    def _params(self):
        p = [float(v) for v in super()._params()]
        object.__setattr__(self, "_prm", p)
        return p


#: the backend FM's own rows run on
FM_BACKEND = "C" if _fm.NATIVE else "interpreted"

OURS = [
    ("FM", FM, {}),
    ("FM + bias", FM, {"bias_compensation": True}),

    ("FM (interpreted)", InterpretedFM, {}),
    ("FM + bias (interpreted)", InterpretedFM, {"bias_compensation": True}),
    ("FM horizontal + bias", FM, {"bias_compensation": True, "horizontal_mag": True}),
    ("SR", SR, {}),
    ("SR + bias", SR, {"bias_compensation": True}),
    ("NECF", NECF, {}),
    ("NECF + bias", NECF, {"bias_compensation": True}),
    ("EKF", EKF, {}),
    ("EKF + bias", EKF, {"bias_compensation": True}),
    ("CF", CF, {}),
    ("CF + bias", CF, {"bias_compensation": True}),
    ("FMQ", FMQ, {}),
    ("FMQ, no ellipsoid fit", FMQ, {"ellipsoid": False}),
    ("FMQ, no mag. bias", FMQ, {"bias_compensation": False}),
]


def _quiet(label):
    """The progress reporter that reports nothing (see :func:`progress_to`)."""
    return _ignore


def _ignore(text):
    pass


def progress_to(stream):
    """A progress reporter writing ``bench: <row> ... <result>`` lines to ``stream``.

    The benchmark's functions call it with a row's name when the row starts (written at once, so
    that a slow row shows what is running) and call what it returns with the row's result."""
    def start(label):
        stream.write(f"bench: {label} ...")
        stream.flush()

        def done(text):
            stream.write(f" {text}\n")
            stream.flush()
        return done
    return start


def _time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def bench_ours(gyro, acc, mag, dt, repeat=3, progress=None):
    """µs per sample of every :data:`OURS` row, one ``step()`` call per sample; ``progress``: a
    reporter as :func:`progress_to` returns (default none)."""
    progress = progress or _quiet
    g, a, m = gyro.tolist(), acc.tolist(), mag.tolist()
    n = len(g)
    rows = []
    for label, cls, kw in OURS:
        done = progress(f"{label} step()")
        cls(**kw).step(g[0], a[0], m[0], dt)          # first use (imports, parameter vectors) before timing

        def loop():
            est = cls(**kw)
            step = est.step
            for k in range(n):
                step(g[k], a[k], m[k], dt)
        pkg = "fieldahrs" if cls is InterpretedFM else f"fieldahrs ({FM_BACKEND})"
        rows.append((label, pkg, _time(loop, repeat) / n * 1e6))
        done(f"{rows[-1][2]:.3f} µs/sample")
    return rows


def _row(progress, rows, label, pkg, fn, repeat, n):
    """Time ``fn`` (median of ``repeat``), append its µs per sample (of ``n``) to ``rows`` as
    ``(label, pkg, µs)`` and report it."""
    done = progress(label)
    rows.append((label, pkg, _time(fn, repeat) / n * 1e6))
    done(f"{rows[-1][2]:.3f} µs/sample")


def bench_run(gyro, acc, mag, dt, repeat=3, progress=None):
    """:func:`fieldahrs.run` over the whole arrays, µs per sample: FM and FM + bias on FM's backend
    (and FMQ, and the C loop alone); ``progress`` as in :func:`bench_ours`."""
    from ..base import run
    progress = progress or _quiet
    n = gyro.shape[0]
    rows = []
    for label, kw in (("FM run()", {}), ("FM + bias run()", {"bias_compensation": True})):
        run(FM(**kw), gyro[:200], acc[:200], mag[:200], dt)
        _row(progress, rows, label, f"fieldahrs ({FM_BACKEND})", lambda: run(FM(**kw), gyro, acc, mag, dt), repeat, n)
    from .. import fmq as _fmq
    _row(progress, rows, "FMQ run()", f"fieldahrs ({'C' if _fmq.NATIVE else 'interpreted'})",
         lambda: run(FMQ(), gyro, acc, mag, dt), repeat, n)
    if _fm.NATIVE:       # the C loop alone (fa_fm_run), without run()'s checks and allocations
        from .. import native
        dts = np.full(n, float(dt))
        outs = (np.empty((n, 3)), np.empty((n, 4)), np.empty(n, np.int64), np.empty((n, 3)), np.empty((n, 3)))
        for label, kw in (("FM fa_fm_run", {}), ("FM + bias fa_fm_run", {"bias_compensation": True})):
            def c_run():
                e = FM(**kw)
                native.fm_run(e._xs, e.bias_filter._a, e._params(), e.bias_filter._p, gyro, acc, mag, dts, *outs)
            _row(progress, rows, label, "fieldahrs (C)", c_run, repeat, n)
    return rows


def bench_peers(gyro, acc, mag, dt, repeat=1, batch_repeat=5, progress=None):
    """µs per sample of the peers (a row "not installed" for each one missing); ``progress`` as in
    :func:`bench_ours`."""
    progress = progress or _quiet
    n = gyro.shape[0]
    rows = []
    try:
        import ahrs
        from ahrs.filters import EKF as AEKF, Madgwick, Mahony
        ver = f"ahrs {ahrs.__version__}"
        g_l, a_l, m_l = list(gyro), list(-acc), list(mag)   # ahrs wants acc along gravity

        def run_ekf():
            f = AEKF(frequency=1.0 / dt, frame="NED", magnetic_ref=[30.7198, -4.1355, 39.0659])
            f.mag = m_l[0]   # ahrs 0.4 ignores the magnetometer in update() unless this is set
            q = np.array([1.0, 0.0, 0.0, 0.0])
            for k in range(n):
                q = f.update(q, g_l[k], a_l[k], m_l[k])

        def run_mahony():
            f = Mahony(frequency=1.0 / dt)
            q = np.array([1.0, 0.0, 0.0, 0.0])
            for k in range(n):
                q = f.updateMARG(q, g_l[k], a_l[k], m_l[k])

        def run_madgwick():
            f = Madgwick(frequency=1.0 / dt)
            q = np.array([1.0, 0.0, 0.0, 0.0])
            for k in range(n):
                q = f.updateMARG(q, g_l[k], a_l[k], m_l[k])

        for label, fn in (("ahrs EKF", run_ekf), ("ahrs Mahony", run_mahony), ("ahrs Madgwick", run_madgwick)):
            _row(progress, rows, label, ver, fn, repeat, n)
    except ImportError:
        rows.append(("ahrs", "not installed", float("nan")))
        progress("ahrs")("not installed")
    try:
        import imufusion
        ver = f"imufusion {getattr(imufusion, '__version__', '')}".strip()
        gd, ag = list(np.degrees(gyro)), list(acc / 9.80665)
        ml = list(mag)

        def run_fusion():
            f = imufusion.Ahrs()
            s = imufusion.AhrsSettings()
            s.convention = imufusion.CONVENTION_NED
            s.sample_rate = 1.0 / dt
            f.set_settings(s)
            for k in range(n):
                f.update(gd[k], ag[k], ml[k])
                f.get_quaternion()
        _row(progress, rows, "imufusion", ver, run_fusion, repeat, n)
    except ImportError:
        rows.append(("imufusion", "not installed", float("nan")))
        progress("imufusion")("not installed")
    try:
        import vqf
        from vqf import VQF
        ver = f"vqf {getattr(vqf, '__version__', '')}".strip()
        gc, ac, mc = (np.ascontiguousarray(x) for x in (gyro, acc, mag))
        gl, al, mlist = list(gc), list(ac), list(mc)

        def run_vqf():
            f = VQF(dt)
            for k in range(n):
                f.update(gl[k], al[k], mlist[k])
                f.getQuat9D()

        def run_vqf_batch():
            VQF(dt).updateBatch(gc, ac, mc)
        _row(progress, rows, "vqf", ver, run_vqf, repeat, n)
        # the reference of the run() ratios: timed as our run() rows are (one untimed call first,
        # then the median of batch_repeat calls); one cold call read 10-40 % slow and flattered them
        run_vqf_batch()
        _row(progress, rows, "vqf (compiled batch)", ver, run_vqf_batch, batch_repeat, n)
    except ImportError:
        rows.append(("vqf", "not installed", float("nan")))
        progress("vqf")("not installed")
    return rows


def bench_batch(M=10_000, steps=100, seed=2, repeat=3, progress=None):
    """Filter steps per second of :class:`fieldahrs.batch.BatchFM` with M runs on one core
    (median of ``repeat``; initialisation is done before timing); ``progress`` as in
    :func:`bench_ours`."""
    from ..batch import BatchFM
    progress = progress or _quiet
    rng = np.random.default_rng(seed)
    m = tumbling(duration=1.0, amplitude=0.2)
    k = np.arange(steps + 1) % 100
    G = m.gyro[k][:, None, :] + rng.normal(scale=0.003, size=(steps + 1, M, 3))
    A = m.acc[k][:, None, :] + rng.normal(scale=0.03, size=(steps + 1, M, 3))
    Mg = m.mag[k][:, None, :] + rng.normal(scale=0.3, size=(steps + 1, M, 3))
    out = {}
    for label, kw in (("FM", {}), ("FM + bias", {"bias_compensation": True})):
        done = progress(f"{label} BatchFM M={M}")
        ts = []
        for _ in range(repeat):
            b = BatchFM(M, **kw)
            b.step(G[0], A[0], Mg[0], 0.01)          # initialise
            t0 = time.perf_counter()
            for j in range(1, steps + 1):
                b.step(G[j], A[j], Mg[j], 0.01)
            ts.append(time.perf_counter() - t0)
        out[label] = M * steps / statistics.median(ts)
        done(f"{out[label] / 1e6:.2f} million filter steps/s")
    return out


# ----------------------------------------------------------------------------- first use
#: the child of :func:`bench_first_use`: perf_counter from before ``import fieldahrs`` to after the
#: first ``step()`` returns; prints that time and whether numpy was loaded
_FIRST_USE_CHILD = """import time
t0 = time.perf_counter()
import fieldahrs
est = fieldahrs.{cls}(**{kw!r})
est.step((0.0, 0.0, 0.01), (0.0, 0.0, -9.80665), (30.7198, -4.1355, 39.0659), 0.01)
t1 = time.perf_counter()
import sys
print(t1 - t0, 'numpy' in sys.modules)
"""

#: (row, class, keyword arguments, FIELDAHRS_NATIVE): FM + bias, FM and FMQ as their rows in
#: :data:`OURS` construct them, and FM + bias without the C kernel
FIRST_USE = [
    ("FM + bias", "FM", {"bias_compensation": True}, "1"),
    ("FM", "FM", {}, "1"),
    ("FMQ", "FMQ", {}, "1"),
    ("FM + bias, FIELDAHRS_NATIVE=0", "FM", {"bias_compensation": True}, "0"),
]


def bench_first_use(runs=9, progress=None):
    """Import to first estimate in a fresh process, ms: for each :data:`FIRST_USE` row, ``runs``
    fresh interpreters (the rows interleaved, so that a busy machine slows them alike), each timing
    itself (:data:`_FIRST_USE_CHILD`) from before ``import fieldahrs`` to after its first
    ``step()``; and ``python -c pass`` timed from outside (the interpreter's own start, for
    reference: not in the other rows).  Returns ``{row: {"median_ms", "min_ms", "max_ms", "runs",
    "numpy_loaded", "bytecode_cached"}}``; ``bytecode_cached`` false (no ``__pycache__`` of the
    package, as under ``PYTHONDONTWRITEBYTECODE=1`` without an install's compiled files) means each
    process compiled fieldahrs' sources, several times the import of their bytecode.  ``progress``
    as in :func:`bench_ours` (one row: the whole series)."""
    import importlib.util
    import os
    import pathlib
    import subprocess

    import fieldahrs
    pkg = pathlib.Path(fieldahrs.__file__).resolve().parent
    src = str(pkg.parent)
    cached = all(os.path.exists(importlib.util.cache_from_source(str(pkg / f"{m}.py")))
                 for m in ("base", "front", "fm", "native"))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src] + [p for p in [os.environ.get("PYTHONPATH")] if p])}
    done = (progress or _quiet)(f"first use, fresh process ({runs} × {len(FIRST_USE) + 1} processes)")
    times = {label: [] for label, *_ in FIRST_USE}
    numpy_loaded = {label: False for label in times}
    start = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], env=env, check=True)
        start.append(time.perf_counter() - t0)
        for label, cls, kw, native in FIRST_USE:
            out = subprocess.run([sys.executable, "-W", "ignore", "-c", _FIRST_USE_CHILD.format(cls=cls, kw=kw)],
                                 env={**env, "FIELDAHRS_NATIVE": native}, capture_output=True, text=True)
            if out.returncode:
                raise RuntimeError(f"first-use child {label!r} failed: {out.stderr.strip()}")
            t, np_loaded = out.stdout.split()
            times[label].append(float(t))
            numpy_loaded[label] |= np_loaded == "True"

    def stats(ts, loaded):
        return {"median_ms": statistics.median(ts) * 1e3, "min_ms": min(ts) * 1e3, "max_ms": max(ts) * 1e3,
                "runs": len(ts), "numpy_loaded": loaded, "bytecode_cached": cached}
    res = {"python -c pass (interpreter start, from outside)": stats(start, False)}
    res.update({label: stats(ts, numpy_loaded[label]) for label, ts in times.items()})
    done(f"{FIRST_USE[0][0]} median {res[FIRST_USE[0][0]]['median_ms']:.1f} ms")
    return res


def format_first_use(res) -> str:
    first = next(iter(res.values()))
    out = ["first use, fresh process: import fieldahrs to the first step() returned, ms "
           f"({first['runs']} processes each; fieldahrs' bytecode "
           f"{'cached' if first['bytecode_cached'] else 'not cached: each process compiles the sources'})",
           f"{'':<50} {'median':>8} {'min':>8} {'max':>8}  numpy loaded"]
    for label, r in res.items():
        out.append(f"{label:<50} {r['median_ms']:>8.1f} {r['min_ms']:>8.1f} {r['max_ms']:>8.1f}  "
                   f"{'yes' if r['numpy_loaded'] else 'no'}")
    return "\n".join(out)


def vqf_ratios(rows) -> dict:
    """µs per sample of each ``run()`` row over vqf's compiled batch call's (same run): the
    figure of merit for the array paths; empty without vqf."""
    ref = next((us for label, _, us in rows if label == "vqf (compiled batch)"), None)
    if not ref or ref != ref:
        return {}
    return {label: us / ref for label, _, us in rows if label.endswith("run()")}


def format_table(rows, n) -> str:
    ref = next((us for label, _, us in rows if label == "FM"), None)
    out = [f"µs per sample, {n} samples at 100 Hz, one call per sample "
           f"(Python {platform.python_version()}, {platform.machine()})",
           f"{'method':<28} {'package':<23} {'µs/sample':>10} {'samples/s':>12} {'× FM':>7}"]
    for label, pkg, us in rows:
        sps = 1e6 / us if us == us and us > 0 else float("nan")
        rel = us / ref if ref and us == us else float("nan")
        out.append(f"{label:<28} {pkg:<23} {us:>10.3f} {sps:>12,.0f} {rel:>7.2f}")
    return "\n".join(out)


# ----------------------------------------------------------------------------- the C kernel's calls
def bench_native_calls(n_run=100_000, n_step=20_000, repeat=7):
    """Per-call cost of one C step from Python by each calling convention: the extension module's
    entries (:mod:`fieldahrs.native`, ``FM.step`` on it included) and, for comparison, ctypes on the
    same shared object (loaded here: the library itself has no ctypes binding); per call of fm_run
    on one sample by both; and fm_run per sample.
    Returns ``{row: {"FM": seconds, "FM+bias": seconds}}`` (best of ``repeat``)."""
    import ctypes
    import timeit

    from .. import native
    from ..base import run

    native._need()
    mo = tumbling(duration=n_run / 100.0, mag_bias=(5.0, -3.0, 8.0))
    rng = np.random.default_rng(0)
    g, a, m = (v + rng.normal(scale=s, size=v.shape) for v, s in ((mo.gyro, 0.003), (mo.acc, 0.03), (mo.mag, 0.3)))
    dts = np.full(len(g), 0.01)
    rows = {}

    def best(fn, number):
        return min(timeit.repeat(fn, number=number, repeat=repeat)) / number

    for label, kw in (("FM", {}), ("FM+bias", {"bias_compensation": True})):
        est = FM(**kw)
        run(est, g[:2000], a[:2000], m[:2000], 0.01)              # initialised
        xs, bs = np.array(est._xs, dtype=float), np.array(est.bias_filter._a, dtype=float)
        prm, bprm = np.array(est._params(), dtype=float), np.array(est.bias_filter._p, dtype=float)
        u = (*g[5000].tolist(), *a[5000].tolist(), *m[5000].tolist(), 0.01)
        gx, gy, gz, ax, ay, az, mx, my, mz, dt = u
        pa, pb, pc, pd = xs.ctypes.data, bs.ctypes.data, prm.ctypes.data, bprm.ctypes.data
        lib = ctypes.CDLL(native.LIBRARY)
        f, D, vp = lib.fa_fm_step, ctypes.c_double, ctypes.c_void_p
        f.argtypes, f.restype = [vp] * 4 + [D] * 10, ctypes.c_int
        step = native.bind(xs, bs, prm, bprm).step
        cases = {}
        cases["C: FM.step(gyro, acc, mag, dt)"] = lambda: est.step((gx, gy, gz), (ax, ay, az), (mx, my, mz), dt)
        if native.Stepper is not None:
            stp = native.Stepper(xs, bs, prm, bprm)
            gt, at, mt = (gx, gy, gz), (ax, ay, az), (mx, my, mz)
            cases["C Stepper(gyro, acc, mag, dt) direct"] = lambda: stp(gt, at, mt, dt)
        cases["C fm_step (fastcall, arrays checked)"] = lambda: native.fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay,
                                                                                 az, mx, my, mz, dt)
        cases["C Bound.step (fastcall, bound addresses)"] = lambda: step(gx, gy, gz, ax, ay, az, mx, my, mz, dt)
        if native._ext is not None:
            s_at = native._ext._fm_step_at
            cases["C _fm_step_at direct (fastcall)"] = lambda: s_at(pa, pb, pc, pd, gx, gy, gz, ax, ay, az, mx, my, mz,
                                                                    dt)
        cases["C ctypes, argtypes, int addresses"] = lambda: f(pa, pb, pc, pd, gx, gy, gz, ax, ay, az, mx, my, mz, dt)
        cases["C ctypes, arrays checked in Python"] = lambda: f(*_checked_addresses((xs, bs, prm, bprm)), gx, gy,
                                                                 gz, ax, ay, az, mx, my, mz, dt)
        lib2 = ctypes.CDLL(native.LIBRARY)
        f2 = lib2.fa_fm_step
        f2.restype = ctypes.c_int
        cases["C ctypes, no argtypes, c_double()"] = lambda: f2(vp(pa), vp(pb), vp(pc), vp(pd), D(gx), D(gy), D(gz),
                                                                D(ax), D(ay), D(az), D(mx), D(my), D(mz), D(dt))
        lib3 = ctypes.CDLL(native.LIBRARY)
        f3 = lib3.fa_fm_step
        nd = np.ctypeslib.ndpointer(dtype=np.float64, ndim=1, flags="C_CONTIGUOUS")
        f3.argtypes, f3.restype = [nd] * 4 + [ctypes.c_double] * 10, ctypes.c_int
        cases["C ctypes, ndpointer argtypes"] = lambda: f3(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)
        # fm_run on one sample: the cost of a call with 13 array arguments
        one = (np.array([g[5000]]), np.array([a[5000]]), np.array([m[5000]]), np.full(1, 0.01), np.empty((1, 3)),
               np.empty((1, 4)), np.empty(1, np.int64), np.empty((1, 3)), np.empty((1, 3)))
        r = lib.fa_fm_run
        r.argtypes, r.restype = [vp] * 4 + [ctypes.c_int64] + [vp] * 9, None
        cases["C fm_run, 1 sample (arrays checked)"] = lambda: native.fm_run_fast(xs, bs, prm, bprm, *one)
        ones = [v.ctypes.data for v in one]
        cases["C fm_run, 1 sample (ctypes, int addresses)"] = lambda: r(pa, pb, pc, pd, 1, *ones)
        cases["C fm_run, 1 sample (ctypes, checked in Python)"] = lambda: r(*_checked_addresses((xs, bs, prm, bprm)),
                                                                            1, *_checked_addresses(one))
        for name, fn in cases.items():
            # each call steps the filter on (the same sample again): the cost of a normal step
            rows.setdefault(name, {})[label] = best(fn, n_step)
        n = len(g)
        outs = (np.empty((n, 3)), np.empty((n, 4)), np.empty(n, np.int64), np.empty((n, 3)), np.empty((n, 3)))
        rows.setdefault(f"C: fieldahrs.run, per sample (N={n})", {})[label] = best(
            lambda: run(FM(**kw), g, a, m, dts), 1) / n

        def c_run():
            e = FM(**kw)
            native.fm_run(np.array(e._xs, dtype=float), np.array(e.bias_filter._a, dtype=float),
                          np.array(e._params(), dtype=float), np.array(e.bias_filter._p, dtype=float), g, a, m, dts,
                          *outs)
        rows.setdefault(f"C fm_run, per sample (N={n})", {})[label] = best(c_run, 1) / n
    return rows


def _checked_addresses(arrays):
    """The addresses of C-contiguous, aligned float64 or int64 numpy arrays, checked in Python as a
    ctypes binding must (dtype, layout; the shapes left to the caller): the comparison rows of
    :func:`bench_native_calls`."""
    out = []
    for v in arrays:
        if type(v) is not np.ndarray or v.dtype not in (np.float64, np.int64):
            raise TypeError("a float64 or int64 numpy array is needed")
        if not (v.flags.c_contiguous and v.flags.aligned):
            raise ValueError("the array must be C-contiguous and aligned")
        out.append(v.ctypes.data)
    return out


def bench_native_methods(n=100_000, repeat=3):
    """µs per sample of FM, EKF, SR, CF, NECF (with and without the bias filter) over ``n`` samples of
    noisy tumbling (:func:`make_input`): ``fieldahrs.run`` on the C kernel, and the
    interpreted reference ``<m>_run`` (:func:`fieldahrs.front.sample` and the method's parts, on
    lists of floats; the same floats).  Returns ``{row: (C, interpreted)}``."""
    import timeit

    from .. import cf, ekf, fm, native, necf, sr
    from ..base import run
    native._need()
    g, a, m, dt = make_input(n)
    dts = np.full(n, dt)
    outs = (np.empty((n, 3)), np.empty((n, 4)), np.empty(n, np.int64), np.empty((n, 3)), np.empty((n, 3)))
    interpreted = {"FM": (FM, fm.fm_run), "EKF": (EKF, ekf.ekf_run), "SR": (SR, sr.sr_run), "CF": (CF, cf.cf_run),
                   "NECF": (NECF, necf.necf_run)}
    rows = {}
    for name, (cls, ref) in interpreted.items():
        for comp in (False, True):
            c = min(timeit.repeat(lambda: run(cls(bias_compensation=comp), g, a, m, dts), number=1,
                                  repeat=repeat)) / n

            def interp():
                e = cls(bias_compensation=comp)
                vs = [[float(v) for v in x] for x in (e._xs, e.bias_filter._a, e._params(), e.bias_filter._p)]
                ref(*vs, g, a, m, dts, *outs)
            rows[name + (" + bias" if comp else "")] = (c, min(timeit.repeat(interp, number=1, repeat=1)) / n)
    return rows


def format_native(calls, methods, n) -> str:
    """The tables of :func:`bench_native_calls` and of :func:`bench_native_methods` over ``n`` samples, µs."""
    from .. import native
    w = max(len(k) for k in calls)
    out = [f"C kernel {native.LIBRARY} (fastcall entries: {native.FASTCALL})",
           f"{'':{w}s}  {'FM':>9s}  {'FM+bias':>9s}   (µs per call or per sample, best of 7)"]
    out += [f"{k:{w}s}  {v['FM'] * 1e6:9.3f}  {v['FM+bias'] * 1e6:9.3f}" for k, v in calls.items()]
    out += ["", f"fieldahrs.run, µs per sample (N={n}): {'C':>9s}  {'interpreted':>11s}"]
    out += [f"{k:40s}  {c * 1e6:9.3f}  {t * 1e6:11.3f}" for k, (c, t) in methods.items()]
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="fieldahrs bench", description=__doc__.split("\n")[0])
    p.add_argument("--samples", type=int, default=100_000, help="samples of the input (default 100000, at least 100)")
    p.add_argument("--repeat", type=int, default=3, help="runs of each of our methods (median)")
    p.add_argument("--no-peers", action="store_true", help="leave out the peers (ahrs, imufusion, vqf)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument("--batch", type=int, default=10_000, metavar="M",
                   help="BatchFM's rows with M runs (default 10000; 0: leave them out)")
    p.add_argument("--first-use", type=int, default=9, metavar="R",
                   help="the first-use rows over R fresh processes each (default 9; 0: leave them out)")
    p.add_argument("--native", action="store_true",
                   help="instead: the C kernel's own timings, one FM step by each calling convention and "
                        "fieldahrs.run of every method on the kernel against its interpreted reference")
    args = p.parse_args(argv)
    if args.samples < 100:
        p.error("--samples must be at least 100")
    if args.repeat < 1:
        p.error(f"--repeat must be at least 1, got {args.repeat}")
    for opt in ("batch", "first_use"):
        if getattr(args, opt) < 0:
            p.error(f"--{opt.replace('_', '-')} must be 0 or more, got {getattr(args, opt)}")
    if args.native:
        return _main_native(p, args)
    # each row on stderr as it is measured (the whole run takes minutes); stdout is the table alone
    prog = None if args.json else progress_to(sys.stderr)
    gyro, acc, mag, dt = make_input(args.samples)
    rows = bench_ours(gyro, acc, mag, dt, args.repeat, progress=prog)
    rows += bench_run(gyro, acc, mag, dt, args.repeat, progress=prog)
    if not args.no_peers:
        rows += bench_peers(gyro, acc, mag, dt, batch_repeat=max(args.repeat, 5), progress=prog)
    batch = bench_batch(args.batch, progress=prog) if args.batch else {}
    first = bench_first_use(args.first_use, progress=prog) if args.first_use > 0 else {}
    for k, v in batch.items():           # per run and sample, beside the one-run rows
        rows.append((f"{k} BatchFM M={args.batch}", f"fieldahrs ({FM_BACKEND})", 1e6 / v))
    ratios = vqf_ratios(rows)
    if args.json:
        d = {label: {"package": pkg, "us_per_sample": us} for label, pkg, us in rows}
        if ratios:
            d["run_over_vqf_batch"] = ratios
        if batch:
            d["batch"] = {k: {"M": args.batch, "steps_per_s": v} for k, v in batch.items()}
        if first:
            d["first_use"] = first
        print(json.dumps(d))
    else:
        print(format_table(rows, args.samples))
        if ratios:
            print("run() per sample / vqf's compiled batch call: " +
                  ", ".join(f"{k[:-len(' run()')]} {v:.2f}×" for k, v in ratios.items()))
        for k, v in batch.items():
            print(f"BatchFM {k:<10} M = {args.batch}: {v / 1e6:.2f} million filter steps/s (one core)")
        if first:
            print(format_first_use(first))
    return 0


def _main_native(p, args) -> int:
    """``--native``: :func:`bench_native_calls` (``--samples`` long) and :func:`bench_native_methods`
    (``--samples`` samples), as a table or ``--json``."""
    from .. import native
    if args.samples < 10_000:       # the step rows time sample 5000 of a run initialised on 2000
        p.error("--native needs --samples of at least 10000")
    if not native.AVAILABLE:
        print(f"{p.prog}: the C kernel is not available: {native.REASON}", file=sys.stderr)
        return 1
    calls = bench_native_calls(n_run=args.samples)
    methods = bench_native_methods(n=args.samples)
    if args.json:
        print(json.dumps({"calls_us": {k: {m: t * 1e6 for m, t in v.items()} for k, v in calls.items()},
                          "methods_us": {k: {"C": c * 1e6, "interpreted": t * 1e6} for k, (c, t) in methods.items()},
                          "samples": args.samples}))
    else:
        print(format_native(calls, methods, args.samples))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
