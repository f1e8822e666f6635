"""BROAD loader, frames and benchmark CLI (skipped where the recordings are not available)."""
import json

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
    res = json.loads(capsys.readouterr().out)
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
    assert set(json.loads(capsys.readouterr().out)["01_short"]) == {"FM", "FMQ"}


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
    # then about 0): the hard-iron step test re-opens the bias (1.87° without it, 1.60° with;
    # 1.32° with issue 18's gyro-bias prior and low-pass)
    assert fmq["total"] < 1.5


@needs_data
def test_fmq_close_to_vqf_undisturbed():
    """Trial 01 (slow rotation, undisturbed field): within 1.2x of vqf (the issue's target)."""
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
    """Trial 04 (slow rotation with rest phases): 1.37° (vqf 1.07°), 1.36° before issue 18's changes."""
    t = _trial("04_")
    assert broad.score(broad.run_method("FMQ", t), t)["total"] < 1.45
