"""Mutation testing of the Python reference of the estimator (the executable specification).

Plants one textual error at a time in ``fmu_src/fieldahrs`` and runs the tests that should see
it, interpreted (``FIELDAHRS_NATIVE=0``) and without the C-against-Python tests (which compare two
implementations, not one against an oracle).  A mutant is *killed* when a test fails.  The source
file is restored after each mutant, whatever happens.

    .venv/bin/python tools/mutants.py            # every mutant
    .venv/bin/python tools/mutants.py 3 7 12     # these indices only
    .venv/bin/python tools/mutants.py --list     # the mutants and their indices
"""
import os
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = ROOT / "fmu_src" / "fieldahrs"
TESTS = {"guard.py": "tests/test_guard.py", "euler.py": "tests/test_euler.py", "base.py": "tests/test_base.py",
         "front.py": "tests/test_front.py", "stale.py": "tests/test_stale.py",
         "plausible.py": "tests/test_plausible.py", "magbias.py": "tests/test_magbias.py",
         "magcal.py": "tests/test_magcal.py",
         "fmq.py": "tests/test_fmq.py", "gating.py": "tests/test_gating.py", "fm.py": "tests/test_fm.py"}
# C against Python is not an oracle; the long BROAD false-alarm run of the stale detector is left
# out of the loop (run it by hand on a stale.py survivor: FULL=1)
DESELECT = "not c_equals and not identical and not bit_for_bit and not native and not real_recordings"
# the end-to-end runs (a second or more each, interpreted) come after the quick rules: a mutant the
# quick tests kill costs seconds
SLOW = ("broad or covers_its_yaw_error or body_magnet or wrong_sign_is_kept or back_within_twenty or gate_false"
        " or hard_iron_ramp or 10hz or frozen_magnetometer_is_flagged or stuck_gyro_is_flagged"
        " or each_cause_is_named or norm_test_flags or predict_then_update or run_with_masks_is_step"
        " or chased or gyro_glitch")

TAU = "(dt / GUARD_NORM_TAU if dt < GUARD_NORM_TAU else 1.0)"
M = [
    # ------------------------------------------------------------- guard.py: guard_norm
    ("guard.py", "if d <= band + s3:\n            a[_TDEV] = 0.0", "if d <= band:\n            a[_TDEV] = 0.0"),
    ("guard.py", "v = d * d / 3.0", "v = d * d / 2.0"),
    ("guard.py", "        if a[B + i] < v:\n            a[B + i] = v", "        if a[B + i] < v or True:\n            a[B + i] = v"),
    ("guard.py", "c + (n - c) * " + TAU, "c + (n - c) * (dt / (2.0 * GUARD_NORM_TAU) if dt < GUARD_NORM_TAU else 1.0)"),
    ("guard.py", "if not s3 < 0.05 * n:", "if not s3 < 0.5 * n:"),
    ("guard.py", "        if d > band:\n            a[_NORM] = n", "        if d > band:\n            pass"),
    ("guard.py", "    return _MAG_DISTURBED\n", "    return 0\n"),
    ("guard.py", "elif d <= band or a[_TDEV] >= GUARD_MAX:", "elif d <= band + s3 or a[_TDEV] >= GUARD_MAX:"),
    ("guard.py", "if a[_TDEV] < GUARD_DEPART_HOLD:\n            return 0", "if a[_TDEV] < 0.1:\n            return 0"),
    ("guard.py", "GUARD_NORM_SETTLE = 10.0", "GUARD_NORM_SETTLE = 5.0"),
    ("guard.py", "if a[_TCAND] >= GUARD_NORM_SETTLE:", "if a[_TCAND] > GUARD_NORM_SETTLE:"),
    ("guard.py", "abs(n - c) > GUARD_DEPART * c", "abs(n - c) > GUARD_NORM * c"),
    ("guard.py", "elif c == 0.0 or abs(n - c)", "elif abs(n - c)"),
    ("guard.py", "a[_NCAND] = a[_TCAND] = 0.0", "a[_TCAND] = 0.0"),
    ("guard.py", "a[_NORM] = a[_NCAND]", "a[_NORM] = n"),
    ("guard.py", "N + (n - N) * " + TAU, "N + (n - N) * dt / GUARD_NORM_TAU"),
    ("guard.py", "d = abs(n - N)", "d = n - N"),
    ("guard.py", "band = GUARD_DEPART * N", "band = GUARD_DEPART * n"),
    ("guard.py", "            a[_TDEV] = 0.0\n            a[_NORM] = N", "            a[_NORM] = N"),
    ("guard.py", "elif d <= band or a[_TDEV] >= GUARD_MAX:", "elif d <= band:"),
    ("guard.py", "    else:\n        a[_TDEV] += dt\n    v = d", "    else:\n        pass\n    v = d"),
    ("guard.py", "    for i in (0, 4, 8):\n        if a[B + i] < v:", "    for i in (0, 4):\n        if a[B + i] < v:"),
    ("guard.py", "if a[_TDEV] < GUARD_DEPART_HOLD:\n            return 0", "if a[_TDEV] <= GUARD_DEPART_HOLD:\n            return 0"),
    ("guard.py", "    if a[_TDEV] < GUARD_DEPART_HOLD:\n        if d", "    if a[_TDEV] <= GUARD_DEPART_HOLD:\n        if d"),
    ("guard.py", "    if not p[_MGN] > 0.0:\n        return 0\n    bx", "    if False:\n        return 0\n    bx"),
    # ------------------------------------------------------------- magbias.py: the call of guard_norm
    ("magbias.py", "    if not p[_GATE] < math.inf:        # the norm test", "    if False:        # the norm test"),
    ("magbias.py", "st = guard_norm(a, p, mx, my, mz, dt, vb, _B)", "st = guard_norm(a, p, mx, my, mz, dt, 0.0, _B)"),
    # ------------------------------------------------------------- euler.py
    ("euler.py", "en, ee = -he / h, hn / h", "en, ee = he / h, hn / h"),
    ("euler.py", "en, ee = -he / h, hn / h", "en, ee = he / h, -hn / h"),
    ("euler.py", "return q / (prm[_MG2] * h2)", "return q / prm[_MG2]"),
    ("euler.py", "w0, w1, w2 = r[0] * en + r[3] * ee, r[1] * en + r[4] * ee, r[2] * en + r[5] * ee",
     "w0, w1, w2 = r[0] * en + r[1] * ee, r[3] * en + r[4] * ee, r[6] * en + r[7] * ee"),
    ("euler.py", "math.sqrt(max(xs[8] + bias_yaw_variance(xs, bs, prm), 0.0))", "math.sqrt(max(xs[8], 0.0))"),
    ("euler.py", "math.sqrt(max(xs[8] + bias_yaw_variance(xs, bs, prm), 0.0))",
     "math.sqrt(max(0.0, xs[8] + bias_yaw_variance(xs, bs, prm)))"),
    ("euler.py", "if prm[_COMP] == 0.0 or bs[_BHAS_P] == 0.0:\n        return 0.0\n    hn",
     "if prm[_COMP] == 0.0 and bs[_BHAS_P] == 0.0:\n        return 0.0\n    hn"),
    ("euler.py", "    if not h2 > 0.0:\n        return 0.0\n    h = math.sqrt(h2)", "    h = math.sqrt(h2)"),
    ("euler.py", "st, ct = sincos(xs[1])\n    sp, cp = sincos(xs[2])", "st, ct = sincos(xs[1])\n    sp, cp = sincos(-xs[2])"),
    ("euler.py", "w0 * (bs[b] * w0 + bs[b + 1] * w1 + bs[b + 2] * w2)", "w0 * (bs[b] * w0 + bs[b + 3] * w1 + bs[b + 6] * w2)"),
    ("euler.py", "hn, he = prm[_MGU], prm[_MGU + 1]", "hn, he = prm[_MGU + 1], prm[_MGU]"),
    # ------------------------------------------------------------- stale.py: a NaN field is no sample
    ("stale.py", "if m_none or (mx == a[_LM]", "if (mx == a[_LM]"),
    ("stale.py", "if not m_none and a[_FM] == 0.0", "if a[_FM] == 0.0"),
    ("stale.py", "if a_none or (ax == a[_LA]", "if (ax == a[_LA]"),
    ("stale.py", "if not a_none and a[_TA] >= T", "if a[_TA] >= T"),
    ("stale.py", "a_none = ax != ax or ay != ay or az != az", "a_none = ax != ax"),
    ("stale.py", "m_none = mx != mx or my != my or mz != mz", "m_none = mx != mx or my != my"),
    ("stale.py", "if a[_TG] == 0.0 and n2 > 0.0:", "if n2 > 0.0:"),
    ("stale.py", "        if a[_TM] == 0.0:\n            _keep_bias(a, _BM)\n", ""),
    # ------------------------------------------------------------- front.py
    ("front.py", "np.where(acc_new, 0, _ACC_INVALID)", "np.where(acc_new, 0, 0)"),
    ("front.py", "np.where(mag_new, 0, _MAG_INVALID)", "np.where(mag_new, 0, 0)"),
    ("front.py", "np.where(acc_new, 0, _ACC_INVALID) | np.where(mag_new, 0, _MAG_INVALID)",
     "np.where(mag_new, 0, _ACC_INVALID) | np.where(acc_new, 0, _MAG_INVALID)"),
    ("front.py", "if gst & (_MAG_GATED | _MAG_DISTURBED):", "if gst & _MAG_GATED:"),
    ("front.py", "            mc_ok = m_ok = False\n        if m_ok:", "            m_ok = False\n        if m_ok:"),
    # ------------------------------------------------------------- base.py
    ("base.py", "        if n:\n            est.status = int(r.status[-1])\n", ""),
    ("base.py", "    return None if v.all() else v", "    return v"),
    ("base.py", "            acc[~av] = math.nan", "            acc[~av] = 0.0"),
    ("base.py", "r.status = no_sample(r.status, True if av is None else av, True if mv is None else mv)",
     "r.status = no_sample(r.status, True if av is None else av, True if mv is None else av)"),
    # ------------------------------------------------------------- plausible.py
    ("plausible.py", "if 1.0 / 300.0 <= r <= 1.0 / 30.0:", "if 1.0 / 250.0 <= r <= 1.0 / 30.0:"),
    ("plausible.py", "if 1.0 / 300.0 <= r <= 1.0 / 30.0:", "if 1.0 / 300.0 <= r <= 1.0 / 40.0:"),
    ("plausible.py", "if 1.0 / 300.0 <= r <= 1.0 / 30.0:", "if 1.0 / 300.0 < r < 1.0 / 30.0:"),
    ("plausible.py", "elif 300.0 <= r <= 3000.0:", "elif 350.0 <= r <= 3000.0:"),
    ("plausible.py", "elif 300.0 <= r <= 3000.0:", "elif 300.0 <= r <= 2500.0:"),
    ("plausible.py", "elif 300.0 <= r <= 3000.0:", "elif 300.0 < r < 3000.0:"),
    ("plausible.py", "_COS2_20 = 0.8830222215594891", "_COS2_20 = 0.8213938048432696"),    # cos²(25°)
    ("plausible.py", "_COS2_20 = 0.8830222215594891", "_COS2_20 = 0.9330127018922194"),    # cos²(15°)
    ("plausible.py", "_COS2_5 = 0.9924038765061041", "_COS2_5 = 0.9698463103929542"),      # cos²(10°)
    ("plausible.py", "_COS2_5 = 0.9924038765061041", "_COS2_5 = 0.9981001469508102"),      # cos²(2.5°)
    ("plausible.py", "abs(p[_PSD]) > 0.3 and", "abs(p[_PSD]) > 0.5 and"),
    ("plausible.py", "and abs(sd) > 0.3 and", "and abs(sd) > 0.5 and"),
    ("plausible.py", "and abs(sd) > 0.3 and", "and abs(sd) > 0.1 and"),
    ("plausible.py", "(sd > 0.0) != (p[_PSD] > 0.0)", "(sd > 0.0) == (p[_PSD] > 0.0)"),
    ("plausible.py", "a[_PD] -= (ax * mx", "a[_PD] += (ax * mx"),
    ("plausible.py", "PLAUSIBLE_SAMPLES = 20", "PLAUSIBLE_SAMPLES = 10"),
    ("plausible.py", "PLAUSIBLE_TIME = 2.0", "PLAUSIBLE_TIME = 1.0"),
    ("plausible.py", "a[_PT] < PLAUSIBLE_TIME or a[_PN] < PLAUSIBLE_SAMPLES", "a[_PT] < PLAUSIBLE_TIME and a[_PN] < PLAUSIBLE_SAMPLES"),
    ("plausible.py", "a[_PT] < PLAUSIBLE_TIME or", "a[_PT] <= PLAUSIBLE_TIME or"),
    ("plausible.py", "    a[k] = ux - (wy * uz - wz * uy) * dt", "    a[k] = ux + (wy * uz - wz * uy) * dt"),
    ("plausible.py", "    a[k + 1] = uy - (wz * ux - wx * uz) * dt", "    a[k + 1] = uy + (wz * ux - wx * uz) * dt"),
    ("plausible.py", "    a[k + 2] = uz - (wx * uy - wy * ux) * dt", "    a[k + 2] = uz - (wy * ux - wx * uy) * dt"),
    ("plausible.py", "_turn(a, _UD, gx * _DEG, gy * _DEG, gz * _DEG, dt)", "_turn(a, _UD, gx / _DEG, gy / _DEG, gz / _DEG, dt)"),
    ("plausible.py", "elif far and not _apart(a[_UD], a[_UD + 1], a[_UD + 2]", "elif far and not _apart(a[_A0], a[_A0 + 1], a[_A0 + 2]"),
    ("plausible.py", "elif far and not _apart(a[_A0], a[_A0 + 1], a[_A0 + 2]", "elif far and not _apart(a[_UD], a[_UD + 1], a[_UD + 2]"),
    ("plausible.py", "far = _apart(a[_UA], a[_UA + 1], a[_UA + 2]", "far = _apart(a[_UD], a[_UD + 1], a[_UD + 2]"),
    ("plausible.py", "ax, ay, az, _COS2_5):\n        cause = 3", "ax, ay, az, _COS2_20):\n        cause = 3"),
    ("plausible.py", "    if a[_DONE] != 0.0:\n        return _IMPLAUSIBLE if a[_CAUSE] != 0.0 else 0",
     "    if a[_DONE] != 0.0:\n        return 0"),
    ("plausible.py", "    a[_DONE] = 1.0\n", ""),
    ("plausible.py", "dt > 0.0 and dt <= dt_max and math.isfinite(w2)", "dt > 0.0 and math.isfinite(w2)"),
    ("plausible.py", "and math.isfinite(w2) and na2 > 0.0", "and na2 > 0.0"),
    ("plausible.py", "        a[_PT] += dt\n    a[_PN] += 1.0", "    a[_PT] += dt\n    a[_PN] += 1.0"),
    ("plausible.py", "r = a[_PM] / a[_PN] / p[_MGN]", "r = a[_PM] / (a[_PN] - 1.0) / p[_MGN]"),
    # ------------------------------------------------------------- magcal.py: the drift test
    ("magcal.py", "<= p[_EDRIFT2] * (sc * sc)", ">= p[_EDRIFT2] * (sc * sc)"),
    ("magcal.py", "<= p[_EDRIFT2] * (sc * sc)", "<= p[_EDRIFT2] * sc"),
    ("magcal.py", "if s[_ETIME] - s[_ETCK] < p[_EWARM]:", "if s[_ETIME] - s[_ETCK] < 0.5 * p[_EWARM]:"),
    ("magcal.py", "dx * dx + dy * dy + dz * dz <=", "dx * dx + dy * dy <="),
    ("magcal.py", "        s[_ESETTLED] = 1.0\n    s[_ECK], s[_ECK + 1], s[_ECK + 2], s[_ETCK] = cx, cy, cz, s[_ETIME]",
     "        s[_ESETTLED] = 1.0"),
    ("magcal.py", "if p[_EDRIFT2] == math.inf:", "if False:"),
    ("magcal.py", "s[_EHAS_C] = s[_EFIT] if s[_ESETTLED] != 0.0 else 0.0", "s[_EHAS_C] = s[_EFIT]"),
    ("magcal.py", "    if s[_EFIT] != 0.0:\n        hx = 0.0", "    if s[_EHAS_C] != 0.0:\n        hx = 0.0"),
    ("magcal.py", "            s[_EREJ] += 1.0          # off the fitted ellipsoid: a disturbance, not shape\n"
     "            return s[_EHAS_C] != 0.0", "            s[_EREJ] += 1.0          # off the fitted ellipsoid: a disturbance, not shape\n"
     "            return True"),
    ("magcal.py", "        if c is not None and (f is None or f != c or not st[\"settled\"]):", "        if False:"),
    # ------------------------------------------------------------- fmq.py: the std and the innovations
    ("gating.py", "return dt / (INNOV_TAU + dt)", "return dt / INNOV_TAU"),
    ("fmq.py", "lowpass3(xs, o, al, rows[5 * a0], rows[5 * a0 + 5], rows[5 * a0 + 10])",
     "lowpass3(xs, o, al, rows[0], rows[5], rows[10])"),
    ("fmq.py", "        fmq_innovations(xs, rows, na, nrows, dt)", "        fmq_innovations(xs, rows, 0, nrows, dt)"),
    ("gating.py", "    return ea if ea > em else em", "    return ea"),
    ("gating.py", "    return ea if ea > em else em", "    return (ea if ea > em else em) / 3.0"),
    ("gating.py", "    em = xs[o + 3] * xs[o + 3] + xs[o + 4] * xs[o + 4] + xs[o + 5] * xs[o + 5]",
     "    em = xs[o + 3] * xs[o + 3] + xs[o + 4] * xs[o + 4]"),
    # ------------------------------------------------------------- FM's innovations for the std
    ("fm.py", "        lowpass3(xs, _INNOV, al, rows[0][0], rows[1][0], rows[2][0])", "        pass"),
    ("fm.py", "    if rm != math.inf:\n        lowpass3(xs, _INNOV + 3,", "    if True:\n        lowpass3(xs, _INNOV + 3,"),
    ("euler.py", "    e2 = innovation_variance(xs, _INNOV, h2)", "    e2 = 0.0"),
    ("euler.py", "    h2 = 1.0 if prm[_HOR] != 0.0 else", "    h2 = 1.0 if True else"),
    ("gating.py", "    if h2 > 0.0:\n        em = em / h2", "    if h2 > 0.0:\n        em = em"),
    ("gating.py", "    if h2 > 0.0:\n        em = em / h2", "    if True:\n        em = em / h2"),
    # ------------------------------------------------------------- FMQ's error memory, bias clock
    ("fmq.py", "    m = xs[_EMEM] * d * d", "    m = xs[_EMEM] * d"),
    ("fmq.py", "    xs[_EMEM] = e2 if e2 > m else m", "    xs[_EMEM] = e2"),
    ("fmq.py", "    e2 = xs[_EMEM]\n", "    e2 = innovation_variance(xs, _INNOV, 1.0)\n"),
    ("fmq.py", "    if xs[_BCLK] > prm[_BOPEN]:", "    if xs[_BCLK] > 2.0 * prm[_BOPEN]:"),
    ("fmq.py", "    if not (head or t2 > c * c):", "    if not head:"),
    ("fmq.py", "    t2 = a0 * a0 + a1 * a1 + a2 * a2", "    t2 = a1 * a1 + a2 * a2"),
    ("fmq.py", "    if not (hh > 0.0 and x * x > c * c * hh):", "    if not (hh > 0.0 and x * x > c * c):"),
    ("fmq.py", "            if xs[_P + 7 * j] < v:\n                xs[_P + 7 * j] = v", "            if xs[_P + 7 * j] < v:\n                pass"),
    # ------------------------------------------------------------- guard.py: the kept field and bias
    ("guard.py", "        a[_MOLD + i], a[_BOLD + i] = a[i], a[3 + i]", "        a[_MOLD + i], a[_BOLD + i] = a[i], a[i]"),
    ("guard.py", "            a[3], a[4], a[5] = a[_BOLD], a[_BOLD + 1], a[_BOLD + 2]", "            pass"),
    ("guard.py", "        if d0 * d0 + d1 * d1 + d2 * d2 <= GUARD_STEADY * GUARD_STEADY:\n            a[_SUS], a[_PROB]",
     "        if d0 * d0 + d1 * d1 + d2 * d2 <= 4.0 * GUARD_STEADY * GUARD_STEADY:\n            a[_SUS], a[_PROB]"),
    ("guard.py", "    a[o + 1] = f[3] * m0 + f[4] * m1 + f[5] * m2", "    a[o + 1] = f[1] * m0 + f[4] * m1 + f[5] * m2"),
    ("euler.py", "math.sqrt(max(xs[8] + bias_yaw_variance(xs, bs, prm), 0.0) + e2)",
     "math.sqrt(max(xs[8] + bias_yaw_variance(xs, bs, prm), 0.0))"),
    # ------------------------------------------------------------- guard.py: the return to a kept pair
    ("guard.py", "if v0 * v0 + v1 * v1 + v2 * v2 <= GUARD_STEADY * GUARD_STEADY:\n        return False",
     "if False:\n        return False"),
    ("guard.py", "if e0 * e0 + e1 * e1 + e2 * e2 <= GUARD_STEADY * GUARD_STEADY:\n        return False",
     "if False:\n        return False"),
    ("guard.py", "return GUARD_STEADY + GUARD_DRIFT * (GUARD_MAX - a[_KEEP])", "return GUARD_STEADY + GUARD_DRIFT * a[_KEEP]"),
    ("guard.py", "    v = vb / 3.0", "    v = vb"),
    ("guard.py", "    a[_SUS] = a[_TDEV] = a[_KEEP] = a[_TRET] = 0.0\n\n\ndef guard_turn", "    a[_SUS] = a[_KEEP] = a[_TRET] = 0.0\n\n\ndef guard_turn"),
    ("guard.py", "        if not a[_KEEP] > 0.0:         # the episode begins", "        if True:         # the episode begins"),
    ("guard.py", "    a[_SUS] = a[_PROB] = a[_KEEP] = a[_TRET] = 0.0\n\n\ndef guard_consistent", "    a[_SUS] = a[_PROB] = a[_TRET] = 0.0\n\n\ndef guard_consistent"),
    ("guard.py", "    if a[_KEEP] > 0.0 or a[_PROB] > 0.0:\n        _turn(a, _MOLD, f)", "    if a[_KEEP] > 0.0:\n        _turn(a, _MOLD, f)"),
    ("guard.py", "    if d0 * d0 + d1 * d1 + d2 * d2 > tol * tol:\n        return False", "    if d0 * d0 + d1 * d1 + d2 * d2 > 9.0 * tol * tol:\n        return False"),
    ("guard.py", "    if a[_PROB] > 0.0:\n        return False                   # a wrong sign", "    if False:\n        return False                   # a wrong sign"),
    ("magbias.py", "guard_return(a, mx, my, mz, dt, _B):\n        bias_init_from(a, p, mx, my, mz)",
     "guard_return(a, mx, my, mz, dt, _B):\n        pass"),
    # ------------------------------------------------------------- fmq.py: the tilt re-anchor
    ("fmq.py", "(c2 > TILT_REANCHOR_CHORD2 or (xs[_TACC] > 0.0 and c2 > prm[_RANC2]))",
     "(c2 > 2.0 or (xs[_TACC] > 0.0 and c2 > prm[_RANC2]))"),
    ("fmq.py", "(c2 > TILT_REANCHOR_CHORD2 or (xs[_TACC] > 0.0 and c2 > prm[_RANC2]))", "c2 > TILT_REANCHOR_CHORD2"),
    ("fmq.py", "TILT_REANCHOR_CHORD2 = 1.0", "TILT_REANCHOR_CHORD2 = 0.2679491924311228"),
    ("guard.py", "    if v < tol * tol / 3.0:", "    if False:"),
    ("fmq.py", "if xs[_TACC] > prm[_RGTO]:", "if xs[_TACC] > 2.0 * prm[_RGTO]:"),
    ("fmq.py", "            else:\n                xs[_TACC] = 0.0", "            else:\n                pass"),
    ("fmq.py", "            psi = tilt_yaw(phi, theta, (mx, my, mz), prm[_DECL])\n    fmq_anchor", "            pass\n    fmq_anchor"),
    ("fmq.py", "if abs(en) <= prm[_MNGATE] and abs(ed) <= prm[_MDGATE]:", "if abs(en) <= prm[_MNGATE]:"),
    ("fmq.py", "c = (mx * -up[0] + my * -up[1] + mz * -up[2]) / mn", "c = (mx * up[0] + my * up[1] + mz * up[2]) / mn"),
    ("fmq.py", "    xs[_TMAG] = xs[_TACC] = 0.0", "    xs[_TMAG] = 0.0"),
    ("fmq.py", "    phi, theta = accel_tilt((aux, auy, auz))\n    psi = xs[_E + 2]", "    phi, theta = xs[_E], xs[_E + 1]\n    psi = xs[_E + 2]"),
    # ------------------------------------------------------------- guard.py: the consistent bias and the Earth-field return
    ("guard.py", "if nu2 <= GUARD_CONSISTENT * r and a[_TDEV] == 0.0", "if nu2 <= 10.0 * GUARD_CONSISTENT * r and a[_TDEV] == 0.0"),
    ("guard.py", "if nu2 <= GUARD_CONSISTENT * r and a[_TDEV] == 0.0 and", "if nu2 <= GUARD_CONSISTENT * r and"),
    ("guard.py", "and a[_SUS] == 0.0 and a[_PROB] == 0.0:\n        a[_BCON]", "and a[_PROB] == 0.0:\n        a[_BCON]"),
    ("guard.py", "a[_BCON], a[_BCON + 1], a[_BCON + 2], a[_VBCON] = a[3], a[4], a[5], vb", "a[_BCON], a[_BCON + 1], a[_BCON + 2], a[_VBCON] = a[3], a[4], a[5], 0.0"),
    ("guard.py", "if (a[_TDEV] >= GUARD_DEPART_HOLD and N > 0.0 and e0", "if (N > 0.0 and e0"),
    ("guard.py", "and abs(math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - N) <= GUARD_DEPART * N):", "and abs(math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - N) <= GUARD_NORM * N):"),
    ("guard.py", "        if a[_TRET] == 0.0 or d0 * d0 + d1 * d1 + d2 * d2 > GUARD_STEADY * GUARD_STEADY:", "        if a[_TRET] == 0.0:"),
    ("guard.py", "if a[_TRET] >= GUARD_RETURN_HOLD and s0 * s0", "if s0 * s0"),
    ("guard.py", "and s0 * s0 + s1 * s1 + s2 * s2 >= 4.0 * GUARD_STEADY * GUARD_STEADY:", "and s0 * s0 + s1 * s1 + s2 * s2 >= 0.0:"),
    ("guard.py", "        _turn(a, _ETURN, f)\n", ""),
    ("guard.py", "        _turn(a, _UREF, f)\n", ""),
    ("guard.py", "            _guard_back(a, a[_BCON], a[_BCON + 1], a[_BCON + 2], a[_VBCON], tol, B)", "            _guard_back(a, a[_BOLD], a[_BOLD + 1], a[_BOLD + 2], a[_VBCON], tol, B)"),
    ("guard.py", "    else:\n        a[_TRET] = 0.0\n    v0, v1, v2", "    v0, v1, v2"),
    ("guard.py", "    a[_VBOLD], a[_KEEP], a[_TRET] = vb, GUARD_MAX, 0.0", "    a[_VBOLD], a[_KEEP] = vb, GUARD_MAX"),
    ("magbias.py", "guard_consistent(a, v0 * v0 + v1 * v1 + v2 * v2, r, vb)", "guard_consistent(a, 0.0, r, vb)"),
    ("guard.py", "    a[_SUS] = a[_PROB] = a[_KEEP] = a[_TRET] = 0.0\n\n\ndef guard_consistent", "    a[_SUS] = a[_PROB] = a[_KEEP] = 0.0\n\n\ndef guard_consistent"),
    ("guard.py", "\n                and a[_CROT] + a[_CROT + 4] + a[_CROT + 8] <= 1.0 + 2.0 * GUARD_RETURN_COS):", "):"),
    ("guard.py", "        for j in range(3):             # the rotation since: f times it, a column at a time\n            _turn(a, _CROT + 3 * j, f)\n", ""),
    ("guard.py", "                a[_CROT + i] = 1.0 if i % 4 == 0 else 0.0", "                a[_CROT + i] = 0.0"),
    # ------------------------------------------------------------- fm.py: the re-anchor from the field attitude
    ("fm.py", "        if a_ok:\n            # from the field attitude", "        if False:\n            # from the field attitude"),
    ("fm.py", "tilt_yaw(phi, theta, (mx, my, mz), prm[_DECL]) if m_ok else x[2])", "x[2])"),
    ("fm.py", "            sp, cp = sincos(x[2])\n        st, ra, rm, rows", "        st, ra, rm, rows"),
]


def _restore_on_term(*_):
    raise SystemExit(1)                # runs the finally that puts the source back


def _pytest(env, tests, k):
    out = subprocess.run([str(ROOT / ".venv/bin/python"), "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                          "-k", k, *tests], cwd=ROOT, env=env, capture_output=True, text=True, timeout=1500)
    if out.returncode == 5:            # nothing selected in this phase
        return False, "none selected"
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    return out.returncode != 0, lines[0] if lines else (out.stdout.strip().splitlines() or [out.stderr[-200:]])[-1]


def run(indices, full=False):
    import signal
    signal.signal(signal.SIGTERM, _restore_on_term)
    env = dict(os.environ, FIELDAHRS_NATIVE="0", PYTHONWARNINGS="ignore", PYTHONDONTWRITEBYTECODE="1")
    shutil.rmtree(PKG / "__pycache__", ignore_errors=True)      # no stale bytecode of a mutant
    res = []
    for i in indices:
        f, old, new = M[i]
        p = PKG / f
        src = p.read_text()
        if src.count(old) != 1:
            res.append((i, f, "NOT FOUND", old[:60].replace("\n", " "), ""))
            print(res[-1], flush=True)
            continue
        # the module's own tests first: a killed mutant stops at the first failure (-x)
        tests = [TESTS[f]] + [t for t in TESTS.values() if t != TESTS[f]]
        p.write_text(src.replace(old, new))
        try:
            sel = DESELECT.replace(" and not real_recordings", "") if full else DESELECT
            killed, tail = _pytest(env, tests, f"{sel} and not ({SLOW})")
            if not killed:
                killed, tail = _pytest(env, tests, f"{sel} and ({SLOW})")
        finally:
            p.write_text(src)
        res.append((i, f, "killed" if killed else "SURVIVED", old[:60].replace("\n", " "), tail))
        print(res[-1], flush=True)
    by = {}
    for r in res:
        k, t = by.get(r[1], (0, 0))
        by[r[1]] = (k + (r[2] == "killed"), t + 1)
    for f, (k, t) in by.items():
        print(f"{f:14s} {k}/{t}")
    print("score", sum(r[2] == "killed" for r in res), "/", len(res))
    return res


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--list" in args:
        for i, (f, old, new) in enumerate(M):
            print(i, f, repr(old[:70]), "->", repr(new[:70]))
        sys.exit(0)
    run([int(a) for a in args] if args else range(len(M)), full=os.environ.get("FULL") == "1")
