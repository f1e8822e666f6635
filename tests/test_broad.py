"""BROAD loader, frames, leave-one-out protocol and benchmark CLI (skipped where the recordings are
not available)."""
import json
import re

import numpy as np
import pytest

from fieldahrs.studies import broad

from fieldahrs import cli
from fieldahrs.rotation import quat_to_dcm

DATA = broad.DEFAULT_DIR
HAVE = DATA.is_dir() and any(DATA.glob("*.mat"))
needs_data = pytest.mark.skipif(not HAVE, reason=f"BROAD recordings not found in {DATA}")


@needs_data
def test_frames_on_the_rest_phase():
    t = broad.load(broad.trials()[0])
    r = t.rest
    assert r.stop > 1000
    ok = np.all(np.isfinite(t.quat[r]), axis=1)
    qs, acc, mag = t.quat[r][ok][::50], t.acc[r][ok][::50], t.mag[r][ok][::50]
    R = np.array([quat_to_dcm(q) for q in qs])
    f = np.einsum("nij,nj->ni", R, acc)
    np.testing.assert_allclose(f.mean(0), [0.0, 0.0, -9.81], atol=0.15)     # specific force (0, 0, -g) NED
    m = np.einsum("nij,nj->ni", R, mag).mean(0)
    assert abs(m[1]) < 0.05 * np.linalg.norm(m)                              # zero declination
    ref = broad.reference_field(t)
    assert ref[1] == 0 and 60 < np.degrees(np.arctan2(ref[2], ref[0])) < 75  # Berlin dip
    np.testing.assert_allclose(ref[[0, 2]], m[[0, 2]], rtol=0.05)


@needs_data
def test_benchmark_json_on_a_shortened_trial(tmp_path, capsys):
    from scipy.io import loadmat, savemat
    src = broad.trials()[0]
    d = loadmat(str(src))
    n = 20000
    savemat(str(tmp_path / "01_short.mat"), {k: (v[:n] if getattr(v, "ndim", 0) == 2 and v.shape[0] > n else v)
                                            for k, v in d.items() if not k.startswith("__")})
    assert cli.main(["broad", "--data", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["fmq_loo"] == {"skipped": "needs at least 2 trials, 1 found"}
    res = out["trials"]
    assert list(res) == ["01_short"]
    assert set(res["01_short"]) == set(broad.METHOD_KEYS)
    for m, v in res["01_short"].items():
        assert set(v) == {"total", "heading", "inclination"} and all(np.isfinite(list(v.values())))
    assert res["01_short"]["FMQ"]["total"] < 10.0


def test_absent_folder_is_a_clear_error_that_says_how_to_get_the_data(tmp_path, capsys, monkeypatch):
    assert cli.main(["broad", "--data", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert "not found" in err and "--data" in err and broad.DATA_ENV in err and "dlaidig/broad" in err
    # no --data: the environment variable, then the default folder
    monkeypatch.setenv(broad.DATA_ENV, str(tmp_path / "elsewhere"))
    with pytest.raises(FileNotFoundError, match=r"elsewhere \(\$FIELDAHRS_BROAD_DATA\) not found"):
        broad.trials()
    (tmp_path / "elsewhere").mkdir()
    with pytest.raises(FileNotFoundError, match="no BROAD .mat trials"):
        broad.trials()
    monkeypatch.delenv(broad.DATA_ENV)
    monkeypatch.setattr(broad, "DEFAULT_DIR", tmp_path / "default")
    with pytest.raises(FileNotFoundError, match=r"default \(the default folder\) not found"):
        broad.trials()


def test_unknown_method_is_refused_by_name(capsys):
    assert cli.main(["broad", "--methods", "FM,madgwick"]) == 2
    assert "unknown method madgwick" in capsys.readouterr().err


@needs_data
def test_methods_subset_on_a_shortened_trial(tmp_path, capsys):
    from scipy.io import loadmat, savemat
    d = loadmat(str(broad.trials()[0]))
    savemat(str(tmp_path / "01_short.mat"), {k: (v[:12000] if getattr(v, "ndim", 0) == 2 and v.shape[0] > 12000 else v)
                                            for k, v in d.items() if not k.startswith("__")})
    assert cli.main(["broad", "--data", str(tmp_path), "--json", "--methods", "FMQ,FM"]) == 0
    assert set(json.loads(capsys.readouterr().out)["trials"]["01_short"]) == {"FM", "FMQ"}


def test_loo_select_against_an_oracle():
    """Leave one out on a matrix whose answer is worked out by hand.  Point 1 is the best on the
    mean over all four trials (1.25) because of trial 3 alone; without trial 3 point 0 is (1.0
    against 1.33), so trial 3 is scored with point 0 (4.0), not with its own best (0.0)."""
    s = np.array([[1.0, 1.0, 1.0, 4.0],      # point 0
                  [2.0, 1.0, 1.0, 1.0],      # point 1 (mean 1.25, the lowest)
                  [3.0, 3.0, 0.5, 3.0]])     # point 2
    choice, loo = broad.loo_select(s)
    # without trial 0: sums 6, 3, 6.5 -> 1; trial 1: 6, 4, 6.5 -> 1; trial 2: 6, 4, 9 -> 1;
    # trial 3: 3, 4, 6.5 -> 0
    assert choice.tolist() == [1, 1, 1, 0]
    assert loo.tolist() == [2.0, 1.0, 1.0, 4.0]
    assert loo.mean() == 2.0 > s.mean(axis=1).min()          # selection costs: 2.0 against 1.25


def test_loo_select_ties_go_to_the_earlier_point_and_a_failed_run_never_wins():
    s = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, np.nan, 0.0]])
    choice, loo = broad.loo_select(s)
    # the NaN point is infinite wherever trial 1 counts; without trial 1 it is the best (0)
    assert choice.tolist() == [0, 2, 0] and np.isfinite(loo[[0, 2]]).all() and np.isnan(s[2, 1])
    assert loo[1] == np.inf


def test_loo_select_needs_two_trials():
    with pytest.raises(ValueError, match="at least 2 trials"):
        broad.loo_select(np.ones((3, 1)))
    with pytest.raises(ValueError, match="matrix"):
        broad.loo_select(np.ones(3))


def test_fmq_loo_reports_choices_scores_and_both_means():
    grid = (("g0", "a", {}), ("g1", "b", {"tau_mag": 9.0}))
    def sc(v):
        return {"total": v, "heading": v / 2, "inclination": v / 4}
    g = {"01_x": [sc(1.0), sc(3.0)], "04_y": [sc(2.0), sc(1.0)], "06_z": [sc(2.0), sc(0.5)]}
    r = broad.fmq_loo(g, grid)
    # without 01: g0 4.0, g1 1.5 -> g1 (3.0); without 04: 3.0, 3.5 -> g0 (2.0); without 06: 3.0, 4.0 -> g0
    assert {t: v["choice"] for t, v in r["trials"].items()} == {"01_x": "g1", "04_y": "g0", "06_z": "g0"}
    assert r["trials"]["01_x"] == {"choice": "g1", "total": 3.0, "heading": 1.5, "inclination": 0.75}
    assert r["mean"] == pytest.approx(7.0 / 3) and r["default_mean"] == pytest.approx(5.0 / 3)
    assert r["all_choice"] == "g1" and r["grid"][1]["mean"] == pytest.approx(1.5)
    res = {t: {"vqf": sc(2.0), "ahrs_ekf": sc(2.5)} for t in g}
    text = broad.format_loo(res, r)
    assert "means: FMQ defaults 1.67, FMQ LOO 2.33, vqf 2.00" in text
    assert "FMQ LOO below: vqf 0/3, ahrs_ekf 2/3" in text
    md = broad.markdown_loo(res, r)
    assert "| FMQ LOO | 3.00 | 2.00 | 2.00 | 2.33 |" in md and "| chosen | g1 | g0 | g0 |  |" in md
    assert "| FMQ LOO / vqf | 1.50 | 1.00 | 1.00 |  |" in md


def test_the_grid_starts_at_fmq_s_defaults():
    """``g0`` is FMQ as constructed without arguments, so the LOO table's defaults row is FMQ's
    (a changed default must move the grid's first values with it)."""
    import inspect
    from fieldahrs.fmq import FMQ
    sig = inspect.signature(FMQ.__init__).parameters
    gid, _, kw = broad.FMQ_GRID[0]
    assert gid == "g0" and kw and all(sig[k].default == v for k, v in kw.items()), kw
    ids = [g[0] for g in broad.FMQ_GRID]
    assert len(ids) == len(set(ids)) == 24
    assert len({repr(sorted(g[2].items())) for g in broad.FMQ_GRID}) == 24     # no point twice


@needs_data
def test_cli_prints_the_loo_row_and_both_means(tmp_path, capsys):
    from scipy.io import loadmat, savemat
    for src in broad.trials()[:2]:
        d = loadmat(str(src))
        savemat(str(tmp_path / (src.stem[:2] + "_short.mat")),
                {k: (v[:12000] if getattr(v, "ndim", 0) == 2 and v.shape[0] > 12000 else v)
                 for k, v in d.items() if not k.startswith("__")})
    out = tmp_path / "broad.md"
    assert cli.main(["broad", "--data", str(tmp_path), "--methods", "FMQ", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    row = [ln for ln in text.splitlines() if ln.startswith("FMQ LOO ")]
    assert len(row) == 1 and len(row[0].split()[2:]) == 3, text          # two trials and the mean
    means = re.search(r"^means: FMQ defaults (\d+\.\d\d), FMQ LOO (\d+\.\d\d);", text, re.M)
    assert means, text
    assert cli.main(["broad", "--data", str(tmp_path), "--methods", "FMQ", "--json"]) == 0
    loo = json.loads(capsys.readouterr().out)["fmq_loo"]
    assert set(loo["trials"]) == {"01_short", "04_short"}
    assert loo["mean"] == pytest.approx(np.mean([v["total"] for v in loo["trials"].values()]))
    assert f"{loo['mean']:.2f}" == means.group(2) and f"{loo['default_mean']:.2f}" == means.group(1)
    for t, v in loo["trials"].items():            # each trial scored with the point best on the other
        other = next(o for o in loo["trials"] if o != t)
        chosen = next(e for e in loo["grid"] if e["id"] == v["choice"])
        assert chosen["scores"][other] == min(e["scores"][other] for e in loo["grid"])
        assert v["total"] == chosen["scores"][t]
    md = out.read_text()
    assert "## FMQ leave-one-out (total RMSE, deg)" in md and "## total RMSE (deg)" in md
    assert len(re.findall(r"^\| g\d+ \| rest=", md, re.M)) == 24                     # every candidate's row


def test_corrupted_file_is_a_clear_error(tmp_path):
    p = tmp_path / "bad.mat"
    p.write_bytes(b"not a mat file")
    with pytest.raises(ValueError, match="cannot read BROAD trial"):
        broad.load(p)


def test_score_uses_the_movement_samples_only():
    n = 100
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    ref = q.copy()
    ref[:50] = [np.cos(0.05), 0.0, 0.0, np.sin(0.05)]          # 5.7° heading error outside movement
    mv = np.zeros(n, bool)
    mv[50:] = True
    t = broad.Trial("x", np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), ref, mv, 100.0)
    assert broad.score(q, t) == {"total": 0.0, "heading": 0.0, "inclination": 0.0}
    mv[:] = True
    s = broad.score(q, t)
    assert s["heading"] == pytest.approx(np.degrees(0.1) / np.sqrt(2), rel=1e-6) and s["inclination"] < 1e-6


def _trial(prefix):
    path = next((p for p in broad.trials() if p.name.startswith(prefix)), None)
    if path is None:
        pytest.skip(f"BROAD trial {prefix}* not in {DATA}")
    return broad.load(path)


@needs_data
def test_fmq_beats_vqf_with_a_magnet_on_the_imu():
    """Trial 32 (a magnet 1 cm from the IMU): the online hard-iron estimate is what vqf lacks."""
    pytest.importorskip("vqf")
    t = _trial("32_")
    fmq, vqf = (broad.score(broad.run_method(m, t), t) for m in ("FMQ", "vqf"))
    assert fmq["total"] < 0.5 * vqf["total"] and fmq["heading"] < 2.0
    # the magnet is on the board for the first half of the motion only (hard iron -58 µT in z,
    # then about 0): the hard-iron step test re-opens the bias
    assert fmq["total"] < 1.5


@needs_data
def test_fmq_close_to_vqf_undisturbed():
    """Trial 01 (slow rotation, undisturbed field): within 1.2x of vqf."""
    pytest.importorskip("vqf")
    t = _trial("01_")
    fmq, vqf = (broad.score(broad.run_method(m, t), t) for m in ("FMQ", "vqf"))
    assert fmq["total"] <= 1.2 * vqf["total"]


@needs_data
def test_fmq_beats_vqf_in_fast_translation():
    """Trial 15 (fast translation, accelerations up to 2.5 g): the two-stage inertial-frame
    low-pass (acc_lowpass_order 2) keeps the accelerometer in and its vertical clean.  Measured
    total 1.89° (vqf 2.31°; 3.22° with one stage), inclination 0.60° (vqf 0.47°; 1.30°)."""
    pytest.importorskip("vqf")
    t = _trial("15_")
    fmq, vqf = (broad.score(broad.run_method(m, t), t) for m in ("FMQ", "vqf"))
    assert fmq["total"] < vqf["total"] and fmq["total"] < 2.1
    assert fmq["inclination"] < 0.75


@needs_data
def test_fmq_with_breaks_no_worse():
    """Trial 04 (slow rotation with rest phases): 1.37° (vqf 1.07°)."""
    t = _trial("04_")
    assert broad.score(broad.run_method("FMQ", t), t)["total"] < 1.45
