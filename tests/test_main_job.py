"""The main job and its build step: FMUs rebuilt only when an input changed (build_fmu.ensure), the
win64 line, the decimated results CSV of examples/main.py, and the yaw plot."""
import csv
import importlib.util
import shutil
import sys
import zipfile

import numpy as np
import pytest

from fieldahrs.fmu import native_fmu
from fieldahrs.fmu.cosim import CoSimResult

from conftest import ROOT, build_fmu

needs_cc = pytest.mark.skipif(native_fmu.find_cc() is None, reason="no C compiler: no native FMU")


def _sources_copy(tmp_path, monkeypatch):
    """The native FMU's C sources copied into ``tmp_path``, the builder pointed at the copy."""
    kernel, model = tmp_path / "src" / "native", tmp_path / "src" / "AttitudeEstimatorNative"
    shutil.copytree(native_fmu.KERNEL_DIR, kernel)
    shutil.copytree(native_fmu.MODEL_DIR, model)
    monkeypatch.setattr(native_fmu, "KERNEL_DIR", kernel)
    monkeypatch.setattr(native_fmu, "MODEL_DIR", model)
    return kernel, model


@needs_cc
def test_ensure_rebuilds_when_a_source_byte_changes_and_not_otherwise(tmp_path, monkeypatch):
    """Built when missing; kept (same file) when nothing changed, also after every source's mtime
    moved (a checkout); rebuilt, from the changed source, when one byte of a kernel file changes."""
    kernel, _ = _sources_copy(tmp_path, monkeypatch)
    dest = tmp_path / "models"
    log = []
    got = build_fmu.ensure(dest, log.append, models=["AttitudeEstimator"])
    fmu = dest / "AttitudeEstimator.fmu"
    assert got == {"AttitudeEstimator": fmu}
    assert log[0] == f"built {fmu}" and log[-1].startswith("win64: ")
    first, stamp0 = fmu.read_bytes(), build_fmu.stamp(fmu)
    assert stamp0 == build_fmu.inputs_hash("AttitudeEstimator")
    ino = fmu.stat().st_ino

    for f in kernel.iterdir():                    # newer mtimes, same bytes
        f.touch()
    log.clear()
    build_fmu.ensure(dest, log.append, models=["AttitudeEstimator"])
    assert log[0] == f"up to date: {fmu}"
    assert fmu.stat().st_ino == ino and fmu.read_bytes() == first

    src = kernel / "fm.c"
    text = bytearray(src.read_bytes())
    k = text.index(b"/*") + 3                     # one byte inside the first comment
    text[k] = ord("X") if text[k] != ord("X") else ord("Y")
    src.write_bytes(bytes(text))
    log.clear()
    build_fmu.ensure(dest, log.append, models=["AttitudeEstimator"])
    assert log[0] == f"built {fmu}"
    with zipfile.ZipFile(fmu) as z:
        assert z.read("sources/fm.c") == bytes(text)           # built from the changed copy
    assert build_fmu.stamp(fmu) == build_fmu.inputs_hash("AttitudeEstimator") != stamp0
    assert [p.name for p in dest.iterdir()] == ["AttitudeEstimator.fmu"]   # no staging folder left


def test_inputs_hash_of_the_sensor_fmu_follows_its_packed_modules(tmp_path):
    """The sensor FMU's hash changes with a byte of a module it packs or of a kernel list one of them
    reads, not with a module it does not pack (fieldahrs.studies) nor with mtimes."""
    src = tmp_path / "fmu_src"
    shutil.copytree(build_fmu.SRC / "UUVSensors", src / "UUVSensors")
    shutil.copytree(build_fmu.SRC / "fieldahrs", src / "fieldahrs", ignore=shutil.ignore_patterns("__pycache__"))
    (src / "native").mkdir()
    for name in build_fmu.LISTS.values():          # the kernel's lists its packed modules read
        shutil.copy2(build_fmu.SRC / "native" / name, src / "native" / name)
    h0 = build_fmu.inputs_hash("UUVSensors", src=src)
    for f in (src / "fieldahrs").rglob("*.py"):
        f.touch()
    assert build_fmu.inputs_hash("UUVSensors", src=src) == h0
    studies = src / "fieldahrs" / "studies" / "plotting.py"
    studies.write_text(studies.read_text() + "\n# not packed\n")
    assert build_fmu.inputs_hash("UUVSensors", src=src) == h0
    packed = src / "fieldahrs" / "sim" / "sensors.py"
    assert packed in build_fmu.packed_modules(src / "UUVSensors" / "UUVSensors.py", src)
    packed.write_text(packed.read_text() + "\n# packed\n")
    h1 = build_fmu.inputs_hash("UUVSensors", src=src)
    assert h1 != h0
    lst = src / "native" / "fieldahrs_layout.h"
    lst.write_text(lst.read_text() + "\n")
    assert build_fmu.inputs_hash("UUVSensors", src=src) != h1
    with pytest.raises(ValueError, match="unknown model"):
        build_fmu.inputs_hash("NoSuchModel")
    with pytest.raises(ValueError, match="unknown model"):
        build_fmu.ensure(tmp_path, models=["NoSuchModel"])


FAKE_CC = """#!{python}
import sys
if "--version" in sys.argv:
    print("fake compiler 1.0")
    sys.exit(0)
with open(sys.argv[sys.argv.index("-o") + 1], "wb") as fh:
    fh.write(b"not a real binary")
"""


def test_win64_line_says_whether_it_was_built_and_why_not(tmp_path, monkeypatch, capsys):
    """With the cross compiler missing (its lookup answers None) the build says so and how to get it;
    with one on the PATH (a fake compiler, as the host's) the FMUs are rebuilt (the compiler is an
    input), hold binaries/win64 and the line says built; ``python build_fmu.py`` prints it too."""
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    for name in ("cc", build_fmu.MINGW):
        (bin_ / name).write_text(FAKE_CC.format(python=sys.executable))
        (bin_ / name).chmod(0o755)
    monkeypatch.setenv("CC", str(bin_ / "cc"))
    monkeypatch.setenv("PATH", str(bin_), prepend=":")
    which = shutil.which
    hidden = {build_fmu.MINGW}
    monkeypatch.setattr(shutil, "which", lambda cmd, *a, **k: None if cmd in hidden else which(cmd, *a, **k))
    dest = tmp_path / "models"

    log = []
    build_fmu.ensure(dest, log.append, models=list(build_fmu.NATIVE))
    assert log[-1] == f"win64: not built ({build_fmu.MINGW} not found; apt-get install mingw-w64)"
    assert not build_fmu.has_win64(dest / "AttitudeEstimator.fmu")

    hidden.clear()
    log.clear()
    build_fmu.ensure(dest, log.append, models=list(build_fmu.NATIVE))
    assert log == [f"built {dest / 'AttitudeEstimator.fmu'}", f"built {dest / 'AttitudeEstimator_fmi3.fmu'}",
                   f"win64: built ({build_fmu.MINGW})"]
    with zipfile.ZipFile(dest / "AttitudeEstimator.fmu") as z:
        assert "binaries/win64/AttitudeEstimator.dll" in z.namelist()
    with zipfile.ZipFile(dest / "AttitudeEstimator_fmi3.fmu") as z:
        assert "binaries/x86_64-windows/AttitudeEstimator.dll" in z.namelist()

    hidden.add(build_fmu.MINGW)
    capsys.readouterr()
    assert build_fmu.main(["--dest", str(dest), "--model", "native"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == f"win64: not built ({build_fmu.MINGW} not found; apt-get install mingw-w64)", out


def test_without_a_c_compiler_native_fmus_are_skipped_or_kept(tmp_path, monkeypatch):
    """No C compiler: nothing native is built, one line says why, a native FMU already there is
    kept (and named as not checked) instead of being dropped."""
    monkeypatch.setattr(native_fmu, "find_cc", lambda: None)
    dest = tmp_path / "models"
    log = []
    assert build_fmu.ensure(dest, log.append, models=list(build_fmu.NATIVE)) == {}
    assert log == ["skipped the native FMUs (AttitudeEstimator.fmu, AttitudeEstimator_fmi3.fmu): no C compiler "
                   "found (set CC or install cc/gcc)"]
    dest.mkdir(exist_ok=True)
    (dest / "AttitudeEstimator.fmu").write_bytes(b"PK\x05\x06" + bytes(18))      # an empty zip
    log.clear()
    assert build_fmu.ensure(dest, log.append, models=list(build_fmu.NATIVE)) == {
        "AttitudeEstimator": dest / "AttitudeEstimator.fmu"}
    assert log[1] == f"kept {dest / 'AttitudeEstimator.fmu'} (not checked against its sources without a C compiler)"


SLOW_CC = FAKE_CC.replace("import sys", "import sys, time").replace('with open(', 'time.sleep(1.5)\nwith open(')


def test_sessions_building_at_once_take_turns(tmp_path):
    """Two processes ensuring the same folder at once (a compiler slow enough for both to find the
    FMU missing without the lock): one builds, the other then finds it up to date; the FMU is
    whole and stamped."""
    import subprocess
    cc = tmp_path / "cc"
    cc.write_text(SLOW_CC.format(python=sys.executable))
    cc.chmod(0o755)
    dest = tmp_path / "models"
    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); import build_fmu; "
            f"build_fmu.ensure({str(dest)!r}, models=['AttitudeEstimator'])")
    env = {**__import__("os").environ, "CC": str(cc)}
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env) for _ in range(2)]
    outs = [pr.communicate(timeout=120) for pr in procs]
    assert all(pr.returncode == 0 for pr in procs), outs
    lines = [ln for out, _ in outs for ln in out.splitlines() if "AttitudeEstimator.fmu" in ln]
    assert sorted(ln.split(":")[0].split(" ")[0] for ln in lines) == ["built", "up"], lines
    assert build_fmu.stamp(dest / "AttitudeEstimator.fmu") is not None
    assert [p.name for p in dest.iterdir()] == ["AttitudeEstimator.fmu"]


# ------------------------------------------------------------------ examples/main.py
def _main_job():
    spec = importlib.util.spec_from_file_location("main_job", ROOT / "examples" / "main.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@needs_cc
def test_main_job_reuses_the_fmus_and_writes_a_decimated_csv(fmus, tmp_path, capsys):
    """After the session's build the main job builds nothing; its CSV holds every 10th macro step
    (10 Hz) by default, every step with --full-rate, the same numbers at the rows they share."""
    main = _main_job()
    capsys.readouterr()
    main.main(["--stop-time", "20", "--out", str(tmp_path / "a")])
    out = capsys.readouterr().out
    assert out.count("up to date: ") == 4, out
    assert not [ln for ln in out.splitlines() if ln.startswith("built ")], out
    assert "results (10 Hz, every 10th of 100 Hz steps) saved to" in out
    low = _rows(tmp_path / "a" / "cosim_exp1_circle.csv")
    assert len(low) == 200                                 # 2000 macro steps, t = 0, 0.1, ..., 19.9
    t = np.array([float(r["time"]) for r in low])
    assert t[0] == 0.0 and np.allclose(np.diff(t), 0.1, atol=1e-9, rtol=0)
    assert low[7]["time"] == "0.7"                         # no 0.7000000000000001

    main.main(["--stop-time", "20", "--out", str(tmp_path / "b"), "--full-rate"])
    out = capsys.readouterr().out
    assert "results (100 Hz, every macro step) saved to" in out
    full = _rows(tmp_path / "b" / "cosim_exp1_circle.csv")
    assert len(full) == 2000
    assert full[::10] == low
    assert (tmp_path / "b" / "cosim_exp1_circle_yaw.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args,message", [
    (["--csv-rate", "7"], "does not divide the 100 Hz macro rate"),
    (["--csv-rate", "0"], "--csv-rate must be in (0, 100] Hz"),
    (["--csv-rate", "200"], "--csv-rate must be in (0, 100] Hz"),
    (["--csv-rate", "10", "--full-rate"], "not allowed with argument"),
    (["--stop-time", "0"], "--stop-time must be at least one macro step"),
    (["--method", "9"], "invalid choice"),
])
def test_main_job_refuses_bad_options_with_a_message(args, message, capsys):
    with pytest.raises(SystemExit) as e:
        _main_job().main(args)
    assert e.value.code == 2
    assert message in capsys.readouterr().err


def test_csv_rates_name_their_steps():
    main = _main_job()
    assert [main.csv_every(r) for r in (100, 50, 10, 1, 0.5)] == [1, 2, 10, 100, 200]
    assert main.csv_note(10) == "10 Hz, every 10th of 100 Hz steps"
    assert main.csv_note(2) == "50 Hz, every 2nd of 100 Hz steps"
    assert main.csv_note(1) == "100 Hz, every macro step"
    assert [main.ordinal(n) for n in (1, 2, 3, 4, 11, 12, 13, 21, 22, 101, 111)] == [
        "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "101st", "111th"]


# ------------------------------------------------------------------ the plot
def _circling(n=6000, step=0.01):
    """A result whose yaw turns at 0.9 rad/s (wrapping every ~7 s), estimated with a small error
    that starts large."""
    names = ("time", "roll", "pitch", "yaw", "true_roll", "true_pitch", "true_yaw")
    d = np.zeros(n, dtype=[(nm, np.float64) for nm in names])
    t = np.arange(n) * step
    d["time"] = t
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi                        # noqa: E731
    d["true_yaw"] = wrap(0.9 * t)
    d["yaw"] = wrap(0.9 * t + np.radians(0.5 * np.sin(0.3 * t) + 20 * np.exp(-t)))
    return CoSimResult(d, step, 1.0, settings={"method": 4, "bias_compensation": False, "scenario": "exp2_circle",
                                              "seed": 2})


def test_plot_breaks_yaw_at_the_wraps_and_names_the_run(tmp_path, monkeypatch):
    from fieldahrs.studies import plotting
    figs = []
    save = plotting.save
    monkeypatch.setattr(plotting, "save", lambda fig, path, dpi=110: figs.append(fig) or save(fig, path, dpi))
    r = _circling()
    png = r.plot(tmp_path / "yaw.png")
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 10_000
    (fig,) = figs
    a1, a2 = fig.axes
    lines = {ln.get_label(): ln for ln in a1.get_lines()}
    true, est = lines["true"], lines["estimated"]
    wraps = int(np.sum(np.abs(np.diff(r.data["true_yaw"])) > np.pi))
    assert wraps >= 5
    for ln in (true, est):
        x, y = (np.asarray(v, dtype=float) for v in ln.get_data())
        both = np.isfinite(y[1:]) & np.isfinite(y[:-1])
        assert np.all(np.abs(np.diff(y))[both] <= 180.0)                    # no stroke across the panel
        assert np.sum(np.isfinite(y)) == len(r.data)                       # every sample drawn
        assert np.sum(np.isnan(y)) >= wraps
    assert true.get_linewidth() > est.get_linewidth() and true.get_zorder() < est.get_zorder()
    assert true.get_color() != est.get_color()
    title = fig._suptitle.get_text()
    assert "NECF" in title and "bias compensation off" in title and "exp2_circle" in title
    assert all(ax.xaxis.get_gridlines()[0].get_visible() and ax.yaxis.get_gridlines()[0].get_visible()
               for ax in (a1, a2))
    spans = [p for p in a2.patches if "not in statistics" in p.get_label()]
    assert len(spans) == 1
    x0, x1 = spans[0].get_x(), spans[0].get_x() + spans[0].get_width()
    assert (x0, x1) == pytest.approx((0.0, 10.0))
    # the error panel's range is that of the statistics' part: the 20 deg start runs off it
    assert a2.get_ylim()[1] < 5.0 and "(off scale)" in spans[0].get_label()


def test_break_wraps_inserts_a_gap_per_wrap():
    from fieldahrs.studies.plotting import break_wraps
    x, y = break_wraps([0, 1, 2, 3, 4], [170, 179, -179, -170, 170])
    assert np.array_equal(np.isnan(y), [False, False, True, False, False, True, False])
    assert np.array_equal(x[~np.isnan(x)], [0, 1, 2, 3, 4]) and np.array_equal(y[~np.isnan(y)],
                                                                               [170, 179, -179, -170, 170])
    with pytest.raises(ValueError, match="one length"):
        break_wraps([0, 1], [0.0])
