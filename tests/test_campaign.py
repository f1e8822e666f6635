"""The fault campaign (``fieldahrs faults``): its faults corrupt exactly the samples they say, its
metrics give hand-computed values, and the command runs, reproducibly."""
import json
import math

import numpy as np
import pytest

from fieldahrs.base import GRAVITY
from fieldahrs.rotation import euler_to_dcm_array, quat_multiply_array
from fieldahrs.sim import faults as F
from fieldahrs.studies import campaign as C

RATE = 100.0
N = 400
K = 100


@pytest.fixture
def arrays():
    rng = np.random.default_rng(3)
    return rng.normal(size=(N, 3)), rng.normal(size=(N, 3)) * 9.8, rng.normal(size=(N, 3)) * 40.0


def _apply(func, arrays, k=K, **kw):
    g, a, m = (x.copy() for x in arrays)
    n = func(g, a, m, k, RATE, **kw)
    return n, (g, a, m)


def _untouched(before, after, rows):
    """Every row outside ``rows`` is the same float as before."""
    keep = np.ones(len(before), bool)
    keep[rows] = False
    return np.array_equal(before[keep], after[keep])


@pytest.mark.parametrize("func,which", [(F.mag_frozen, 2), (F.gyro_stuck, 0), (F.acc_stuck, 1)])
def test_frozen_repeats_sample_k_bit_for_bit_and_nothing_else(arrays, func, which):
    n, out = _apply(func, arrays, duration=0.5)
    assert n == 50
    x = out[which]
    assert np.array_equal(x[K:K + n], np.broadcast_to(arrays[which][K], (n, 3)))
    assert _untouched(arrays[which], x, slice(K, K + n))
    assert not np.array_equal(x[K + n], arrays[which][K])                # healthy again at K + n
    for i in {0, 1, 2} - {which}:
        assert np.array_equal(out[i], arrays[i])


def test_mag_zero_and_sign_flip_touch_their_span_only(arrays):
    n, (g, a, m) = _apply(F.mag_zero, arrays, duration=0.15)
    assert n == 15 and np.all(m[K:K + n] == 0.0) and _untouched(arrays[2], m, slice(K, K + n))
    n, (g, a, m) = _apply(F.mag_sign_flip, arrays, duration=0.3, axis=0)
    assert n == 30
    assert np.array_equal(m[K:K + n, 0], -arrays[2][K:K + n, 0])
    assert np.array_equal(m[:, 1:], arrays[2][:, 1:])
    assert _untouched(arrays[2], m, slice(K, K + n))
    assert np.array_equal(g, arrays[0]) and np.array_equal(a, arrays[1])


def test_body_magnet_adds_one_vector_of_norm_50(arrays):
    n, (g, a, m) = _apply(F.body_magnet, arrays, duration=0.2)
    d = m - arrays[2]
    assert n == 20
    assert np.allclose(np.linalg.norm(d[K:K + n], axis=1), 50.0, rtol=0, atol=1e-9)
    assert np.allclose(d[K:K + n], d[K], rtol=0, atol=1e-9)              # fixed in the body
    assert np.allclose(d[K] / 50.0, np.array([2.0, -1.0, 2.0]) / 3.0)
    assert _untouched(arrays[2], m, slice(K, K + n))


def test_hard_iron_ramp_reaches_20_at_its_end_and_stays(arrays):
    n, (g, a, m) = _apply(F.hard_iron_ramp, arrays, duration=1.0)
    d = m - arrays[2]
    size = np.linalg.norm(d, axis=1)
    assert n == 100
    assert np.array_equal(m[:K], arrays[2][:K])
    assert size[K] == pytest.approx(20.0 / n)                            # the first step of the ramp
    assert np.allclose(np.diff(size[K:K + n]), 20.0 / n)                # linear
    assert size[K + n - 1] == pytest.approx(20.0)                        # whole at its last sample
    assert np.allclose(size[K + n - 1:], 20.0) and np.allclose(d[K + n - 1:], d[-1])   # and stays to the end
    assert np.array_equal(g, arrays[0]) and np.array_equal(a, arrays[1])


def test_gyro_glitch_and_bias_step(arrays):
    n, (g, a, m) = _apply(F.gyro_glitch, arrays, magnitude=20.0, duration=0.1, axis=1)
    assert n == 10 and np.all(g[K:K + n, 1] == 20.0)
    assert np.array_equal(g[:, [0, 2]], arrays[0][:, [0, 2]]) and _untouched(arrays[0], g, slice(K, K + n))
    n, (g, a, m) = _apply(F.gyro_bias_step, arrays, magnitude=math.radians(1.0), axis=2)
    assert n == 0                                                        # complete at once
    d = g - arrays[0]
    assert np.all(d[:K] == 0.0) and np.allclose(d[K:, 2], math.radians(1.0), rtol=0, atol=1e-15)
    assert np.all(d[:, :2] == 0.0)


def test_acc_shock_adds_3g(arrays):
    n, (g, a, m) = _apply(F.acc_shock, arrays, magnitude=3.0, duration=0.05, direction=(0.0, 0.0, -2.0))
    d = a - arrays[1]
    assert n == 5
    assert np.allclose(d[K:K + n], [0.0, 0.0, -3.0 * GRAVITY], rtol=0, atol=1e-12)
    assert _untouched(arrays[1], a, slice(K, K + n))


def test_world_magnet_is_a_world_field_seen_through_the_attitude(arrays):
    rng = np.random.default_rng(5)
    euler = rng.uniform(-1.0, 1.0, size=(N, 3))
    n, (g, a, m) = _apply(F.world_magnet, arrays, euler=euler, magnitude=20.0, duration=0.51, direction=(0, 3, 0))
    assert n == 51
    d = m - arrays[2]
    world = np.einsum("nij,nj->ni", euler_to_dcm_array(euler), d)        # back into NED
    w = np.sin(np.pi * (np.arange(n) + 0.5) / n) ** 2
    assert np.allclose(world[K:K + n, 1], 20.0 * w, rtol=0, atol=1e-9)
    assert np.allclose(world[K:K + n, [0, 2]], 0.0, atol=1e-9)
    assert world[K + n // 2, 1] == pytest.approx(20.0)                   # the peak, as the vehicle passes
    assert _untouched(arrays[2], m, slice(K, K + n))


@pytest.mark.parametrize("call,match", [
    (lambda g, a, m: F.mag_frozen(g, a, m, N, RATE), "sample index"),
    (lambda g, a, m: F.mag_frozen(g, a, m, 1.5, RATE), "sample index"),
    (lambda g, a, m: F.mag_zero(g, a, m, 0, RATE, duration=0.0), "duration"),
    (lambda g, a, m: F.gyro_glitch(g, a, m, 0, RATE, axis=3), "axis"),
    (lambda g, a, m: F.body_magnet(g, a, m, 0, RATE, direction=(0, 0, 0)), "direction"),
    (lambda g, a, m: F.body_magnet(g, a, m, 0, RATE, magnitude=-1.0), "magnitude"),
    (lambda g, a, m: F.world_magnet(g, a, m, 0, RATE, euler=np.zeros((3, 3))), "euler"),
])
def test_bad_fault_parameters_are_named(arrays, call, match):
    with pytest.raises(ValueError, match=match):
        call(*(x.copy() for x in arrays))


def test_the_soak_faults_are_unchanged():
    """The soak draws from sorted(FAULTS): the campaign's faults are not among them."""
    assert sorted(F.FAULTS) == sorted([
        "mag_axis_1e30_3s", "gyro_axis_1e30_1s", "acc_axis_1e30_1s", "mag_sample_-1e12", "gyro_sample_-1e12",
        "mag_10x_0.5s", "acc_shock_5g_50ms", "gyro_glitch_20rads", "mag_frozen_5s", "gyro_glitch_x_20rads",
        "gyro_glitch_3rads_0.2s", "mag_3x_2s", "mag_zero_2s", "acc_frozen_5s", "all_nan_1s"])


# --- metrics on hand-made arrays ---------------------------------------------------------------------

def test_back_after():
    err = np.array([9.0, 9.0, 1.0, 5.0, 2.9, 3.0, 1.0, 1.0, 1.0, 1.0])
    assert C.back_after(err, 2, rate=10.0) == pytest.approx(0.4)       # last >= 3 at 5: (5 + 1 - 2) / 10
    assert C.back_after(err, 6, rate=10.0) == 0.0                      # below all along from 6
    assert C.back_after(err, 0, rate=2.0) == pytest.approx(3.0)        # 6 samples at 2 Hz
    assert C.back_after(np.r_[err, 3.5], 2, rate=10.0) is None          # not below at the end: never
    assert C.back_after(np.r_[err[:8], np.nan, 1.0], 2, rate=10.0) == pytest.approx(0.7)   # NaN is not below
    assert C.back_after(err, 2, rate=10.0, threshold=6.0) == 0.0


def test_flagged_and_silent_shares():
    status = np.array([0, 1, 0, 4, 0, 0])
    assert C.flagged_share(status, 2) == pytest.approx(0.25)
    assert C.flagged_share(status, 0) == pytest.approx(2 / 6)
    err = np.array([4.0, 4.0, 4.0, 10.0, 2.0])
    sigma = np.array([0.1, 2.0, 0.1, 0.1, 0.1])      # bounds max(3σ, 3°): 3, 6, 3, 3, 3
    st = np.array([0, 0, 1, 0, 0])                     # over the bound: 0, 2, 3; of them unflagged: 0, 3
    assert C.silent_share(err, sigma, st, 0) == pytest.approx(2 / 5)
    assert C.silent_share(err, sigma, st, 1) == pytest.approx(1 / 4)
    wide = np.array([0.1, 0.1, 0.1, 4.0, 0.1])        # 3σ = 12° covers the 10°: over 0, 1, 2
    assert C.silent_share(err, wide, st, 0) == pytest.approx(2 / 5)
    assert C.silent_share(err, wide, np.zeros(5), 0) == pytest.approx(3 / 5)
    assert C.silent_share(err, np.r_[sigma[:4], np.nan], st, 0) == pytest.approx(3 / 5)     # no σ, nothing vouches


def test_examples():
    import doctest
    res = doctest.testmod(C)
    assert res.attempted > 0 and res.failed == 0


def test_score_of_a_method_without_status():
    r = C.score(np.array([1.0, 7.0, 2.0, 1.0]), None, None, 1, 2, 10.0)
    assert r == {"max_error_deg": 7.0, "back_after_s": 0.0, "flagged": None, "silent": None}


# --- the draws ---------------------------------------------------------------------------------------

def test_draws_are_reproducible_and_within_their_ranges():
    for name, c in C.CLASSES.items():
        p = C.draw(name, 7)
        assert p == C.draw(name, 7)
        assert 45.0 <= p["start"] <= 90.0
        if "duration" in p:
            assert 0.5 * c.nominal["duration"] <= p["duration"] <= 2.0 * c.nominal["duration"]
        if "magnitude" in p:
            assert 0.5 <= abs(p["magnitude"]) / c.nominal["magnitude"] <= 1.5
        if "direction" in p:
            assert np.linalg.norm(p["direction"]) == pytest.approx(1.0)
    assert C.draw("body_magnet", 7) != C.draw("body_magnet", 8)
    assert C.nominal("mag_frozen") == {"start": 60.0, "duration": 30.0}


# --- the campaign's bookkeeping, with a stand-in estimator ---------------------------------------------

def test_campaign_scores_what_the_methods_return(monkeypatch):
    """A stand-in method that is exact but for a 10° yaw error from the glitch's first sample to 1.5 s
    past its last, and flags one sample: the campaign finds the glitch where it put it and computes
    the metrics from that sample and that end."""
    seen = {}
    real = C.scenario

    def scenario(duration, seed=0):
        seen["traj"], data = real(duration, seed)
        return seen["traj"], data

    def method(meth, gyro, acc, mag, mag_cal, dt, mag_ref):
        q = seen["traj"].quat[:len(gyro)].copy()
        k = np.arange(len(gyro))
        glitch = np.flatnonzero(gyro[:, 2] == 20.0)
        wrong = (k >= glitch[0]) & (k <= glitch[-1] + 150)
        yaw = np.array([math.cos(math.radians(5.0)), 0.0, 0.0, math.sin(math.radians(5.0))])
        q[wrong] = quat_multiply_array(np.broadcast_to(yaw, (wrong.sum(), 4)), q[wrong])
        seen["glitch"] = glitch
        return q, (k == glitch[0]).astype(np.int64), np.full(len(gyro), 0.1)

    monkeypatch.setattr(C, "scenario", scenario)
    monkeypatch.setattr(C, "_run_method", method)
    res = C.campaign(["gyro_glitch"], ["FM+bias"], start=20.0, after=10.0)
    f = res["faults"][0]
    assert seen["glitch"].tolist() == list(range(2000, 2010))           # 0.1 s from 20 s
    assert (f["start_s"], f["end_s"], f["run_s"]) == (20.0, 20.1, 30.1)
    r = f["results"]["FM+bias"]
    after = 3011 - 2000                                                   # samples from the start on
    assert r["max_error_deg"] == pytest.approx(10.0)
    assert r["back_after_s"] == pytest.approx(1.5)
    assert r["flagged"] == pytest.approx(1 / after)
    assert r["silent"] == pytest.approx((10 + 150 - 1) / after)


# --- the command -------------------------------------------------------------------------------------

def _main_json(capsys, *args):
    assert C.main(["--faults", "gyro_glitch", "--start", "20", "--after", "15", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_main_json_on_one_short_fault(capsys, tmp_path):
    from fieldahrs.studies.peers import available
    methods = "FM+bias,FMQ" + (",vqf" if available("vqf") else "")
    out = tmp_path / "faults.md"
    res = _main_json(capsys, "--methods", methods, "--out", str(out))
    (f,) = res["faults"]
    assert f["name"] == "gyro_glitch" and f["start_s"] == 20.0 and f["end_s"] == pytest.approx(20.1)
    assert list(f["results"]) == methods.split(",")
    for m in ("FM+bias", "FMQ"):
        r = f["results"][m]
        assert math.isfinite(r["max_error_deg"]) and r["max_error_deg"] >= 0.0
        assert r["back_after_s"] is None or 0.0 <= r["back_after_s"] <= 15.0
        assert 0.0 <= r["flagged"] <= 1.0 and 0.0 <= r["silent"] <= 1.0
    if "vqf" in f["results"]:
        r = f["results"]["vqf"]
        assert math.isfinite(r["max_error_deg"]) and r["flagged"] is None and r["silent"] is None
    text = out.read_text()
    assert "- commit:" in text and "| gyro_glitch | FM+bias |" in text and "σ_roll" in text


def test_main_seed_is_reproducible(capsys):
    a = _main_json(capsys, "--methods", "FM+bias", "--seed", "3")
    b = _main_json(capsys, "--methods", "FM+bias", "--seed", "3")
    c = _main_json(capsys, "--methods", "FM+bias", "--seed", "4")
    assert a["faults"] == b["faults"]
    assert a["faults"][0]["params"] != c["faults"][0]["params"]
    p = a["faults"][0]["params"]
    assert 15.0 <= p["start"] <= 30.0 and 10.0 <= abs(p["magnitude"]) <= 30.0 and 0.05 <= p["duration"] <= 0.2


@pytest.mark.parametrize("args,match", [(["--faults", "bogus"], "unknown fault"),
                                        (["--methods", "FM"], "unknown method"),
                                        (["--after", "0"], "--after"),
                                        (["--seed", "-1"], "--seed"),
                                        (["--start", "30000"], "at most")])
def test_main_names_a_bad_option(capsys, args, match):
    with pytest.raises(SystemExit) as e:
        C.main(args)
    assert e.value.code == 2
    assert match in capsys.readouterr().err
