"""README.md's promises to a newcomer: every fenced code block of it runs as printed.

The blocks are read from README.md itself: an ``sh`` block is one command a line (a trailing
``# comment`` is not part of it), a ``python`` block one snippet, a ``text`` block printed output.
Each has an entry in :data:`COMMANDS`, :data:`SNIPPETS` or :data:`OUTPUTS` saying how it is run
and what is checked; a block without one fails :func:`test_every_block_is_listed`, and so does an
entry no block uses.

``.venv/bin/python`` is this interpreter (``sys.executable``) and ``.venv/bin/fieldahrs`` the
console script beside it.  Pip is never run (it would rebuild the loaded C extension in place):
the test command must be ``.ci/run``'s, the main job's install must have its shape, and the part
after the last ``&&`` runs.  The main job runs in the clone, as printed; every other command and
snippet runs in a temporary folder that links the clone's ``models``, ``fmu_src``, ``examples``,
``tests`` and ``build_fmu.py``, so that what it writes relative to the current folder (``out/``)
lands there and a tracked file cannot be overwritten through a relative path (``docs`` is not
linked).  A command using an option the program does not have skips until it has it; a
command needing the C compiler or the BROAD data skips without them; one that takes minutes runs
in the shorter form its entry gives, with the reason.  Most of the time goes to the main job,
fmubench, reproduce, analyse, bench and build_fmu.py.
"""
import functools
import importlib.util
import math
import os
import pathlib
import re
import shlex
import subprocess
import sys
import time

import numpy as np
import pytest

import fieldahrs

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BIN = pathlib.Path(sys.executable).parent
#: hang protection only (no test here is timed)
TIMEOUT = 1800
#: what the temporary working folder links from the clone
LINKED = ("models", "fmu_src", "examples", "tests", "build_fmu.py")
sys.path.insert(0, str(ROOT))
import build_fmu  # noqa: E402
from fieldahrs.fmu.native_fmu import find_cc  # noqa: E402


# ---------------------------------------------------------------------------------------------
# the README's blocks

def blocks(text=None):
    """The fenced code blocks of README.md, in order: ``(language, body)``."""
    text = README.read_text(encoding="utf-8") if text is None else text
    return [(m.group(1), m.group(2)) for m in re.finditer(r"^```(\w*)\n(.*?)^```[ \t]*$", text, re.M | re.S)]


def items(text=None):
    """The README's runnable pieces: ``(kind, key, body)`` with kind ``sh`` (key = the command
    without its comment), ``python`` or ``text`` (key = the block's first line)."""
    out = []
    for lang, body in blocks(text):
        if lang == "sh":
            for line in body.splitlines():
                cmd = re.sub(r"\s+#.*$", "", line).strip()
                if cmd and not cmd.startswith("#"):
                    out.append(("sh", cmd, cmd))
        else:
            out.append((lang, body.splitlines()[0] if body.strip() else "", body))
    return out


def test_items_split_commands_and_comments():
    text = "x\n```sh\n.venv/bin/fieldahrs a --b 1   # what it does\n\n# a note\n.venv/bin/python c.py\n```\n" \
           "```python\nimport os\nprint(1)\n```\n"
    assert items(text) == [("sh", ".venv/bin/fieldahrs a --b 1", ".venv/bin/fieldahrs a --b 1"),
                           ("sh", ".venv/bin/python c.py", ".venv/bin/python c.py"),
                           ("python", "import os", "import os\nprint(1)\n")]


# ---------------------------------------------------------------------------------------------
# running a command as printed

def fieldahrs_argv():
    """``.venv/bin/fieldahrs``: the console script beside this interpreter, else its entry point."""
    exe = BIN / ("fieldahrs.exe" if os.name == "nt" else "fieldahrs")
    if exe.exists():
        return [str(exe)]
    return [sys.executable, "-c", "import sys; from fieldahrs.cli import main; sys.exit(main())"]


def argv_of(cmd: str) -> list:
    """The README command ``cmd`` as an argument list for this environment."""
    words = shlex.split(cmd)
    head = {".venv/bin/python": [sys.executable], ".venv/bin/fieldahrs": fieldahrs_argv()}.get(words[0])
    assert head is not None, f"README command {cmd!r} starts with {words[0]!r}: the test knows .venv/bin/python " \
                             f"and .venv/bin/fieldahrs"
    return head + words[1:]


def run(argv, cwd):
    """Run ``argv`` in ``cwd``; its CompletedProcess, which must have exited 0."""
    r = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT)
    assert r.returncode == 0, (f"{' '.join(map(str, argv))} exited {r.returncode}:\n"
                               f"{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return r


@functools.lru_cache(maxsize=None)
def help_of(*command) -> str:
    r = subprocess.run(fieldahrs_argv() + list(command) + ["--help"], capture_output=True, text=True, timeout=300)
    return r.stdout + r.stderr


def subcommands() -> set:
    """The commands ``fieldahrs --help`` lists."""
    m = re.search(r"\{([\w,-]+)\}", help_of())
    return set(m.group(1).split(",")) if m else set()


@pytest.fixture
def view(tmp_path):
    """A working folder that looks like the clone for reading (models, fmu_src, examples, tests,
    build_fmu.py) and keeps what is written relative to it."""
    for name in LINKED:
        (tmp_path / name).symlink_to(ROOT / name, target_is_directory=(ROOT / name).is_dir())
    return tmp_path


def numbers(line):
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?", line)]


# ---------------------------------------------------------------------------------------------
# checks of each command's result: (completed process, working folder, start time)

def _check_help(r, cwd, t0):
    assert {"geomag", "analyse", "reproduce", "broad"} <= subcommands(), r.stdout


def _check_version(r, cwd, t0):
    assert r.stdout.strip() == f"fieldahrs {fieldahrs.__version__}"


def _check_geomag_fmu_params(r, cwd, t0):
    from fieldahrs.sim.geomag import field_nT
    got = dict(line.split("=", 1) for line in r.stdout.split())
    assert list(got) == ["mag_ref_north", "mag_ref_east", "mag_ref_down"], r.stdout
    nt = field_nT(35, 130, 0, "2019-01-09", "WMM2015v2")
    for name, key in zip(got, ("north_nT", "east_nT", "down_nT")):
        assert float(got[name]) == pytest.approx(nt[key] / 1000.0, rel=1e-12), name        # µT = nT / 1000
    assert 20.0 < math.sqrt(sum(float(v) ** 2 for v in got.values())) < 70.0               # Earth's field, µT


def _check_build_fmu(r, cwd, t0):
    built = [f"{m}.fmu" for m in build_fmu.MODELS]
    if find_cc():                          # the native estimators, and the SSP that holds one
        built += [f"{n}.fmu" for n in build_fmu.NATIVE] + ["UUVSystem.ssp"]
    for name in built:                     # there, and named by the run (built, or found up to date)
        p = ROOT / "models" / name
        assert p.exists() and p.stat().st_size > 0 and name in r.stdout + r.stderr, name


def _check_compare(r, cwd, t0):
    for method in ("FM", "SR", "NECF", "EKF", "CF"):
        assert re.search(rf"^{method}\s+compensated(\s+-?\d+\.\d+){{12}}$", r.stdout.replace(" |", ""), re.M), method
    assert "roll (deg)" in r.stdout and "yaw (deg)" in r.stdout          # the units
    assert (cwd / "out" / "yaw_error.png").stat().st_size > 0


def _check_analyse(r, cwd, t0):
    assert "Attitude observability" in r.stdout and "Bias-filter Gramian, exp1_circle" in r.stdout
    pngs = sorted(p.name for p in (cwd / "out" / "analysis").glob("*.png"))
    assert pngs == ["bias_observability.png", "complementary_bode.png", "observability_vs_pitch.png"]


def _check_reproduce(r, cwd, t0):
    assert "Table 3 analogue: exp1_circle" in r.stdout and "mean ± std over 1 runs" in r.stdout
    assert re.search(r"^\| FM\+bias( \| -?\d+\.\d+ ± \d+\.\d+){12} \|$", r.stdout, re.M)
    assert "## Findings of the paper, checked" in r.stdout
    assert (cwd / "out" / "reproduce" / "README.md").exists()


def _check_bench(r, cwd, t0):
    assert "µs per sample, 10000 samples at 100 Hz" in r.stdout
    for label in ("FM", "FM + bias", "FMQ", "vqf"):
        m = re.search(rf"^{re.escape(label)}\s{{2,}}\S.*?\s(\d+\.\d+)\s+[\d,]+\s+\d+\.\d+$", r.stdout, re.M)
        assert m and float(m.group(1)) > 0, label
    assert "first use, fresh process" in r.stdout


def _check_fmubench(r, cwd, t0):
    assert re.search(r"^C FM \+ bias\s+\d+\.\d+\s+\d+\.\d+", r.stdout, re.M), r.stdout
    assert re.search(r"^[\d,]+ macro steps/s", r.stdout, re.M)


def _check_soak(r, cwd, t0):
    from fieldahrs.studies.soak import HEADER
    lines = r.stdout.splitlines()
    assert HEADER in lines
    for method in ("FM+bias", "FMQ"):
        row = [ln for ln in lines if ln.startswith(method + " ") and "0.00-1.00" in ln]
        assert len(row) == 1, (method, r.stdout)
        rms = [float(v) for v in row[0].split()[2].split("/")]
        assert all(0.0 < v < 5.0 for v in rms), row                # degrees, over a simulated hour


def _check_faults(r, cwd, t0):
    rows = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in r.stdout.splitlines()
            if ln.startswith("| ")]
    for fault in ("mag_frozen", "gyro_stuck", "body_magnet", "hard_iron_ramp", "gyro_glitch"):
        methods = {c[1] for c in rows if c[0] == fault and len(c) == 6}
        assert {"FM+bias", "FMQ"} <= methods, (fault, r.stdout)


def _check_broad(r, cwd, t0):
    for metric in ("total", "heading", "inclination"):
        assert f"BROAD {metric} RMSE (deg)" in r.stdout
    for method in ("FM", "FMQ"):
        rows = re.findall(rf"^{method}\s+(\d+\.\d+)$", r.stdout, re.M)
        assert len(rows) == 3 and all(math.isfinite(float(v)) for v in rows), (method, r.stdout)


# ---------------------------------------------------------------------------------------------
# what each README command needs before it can run as printed

def _need_fmu_params():
    if "--fmu-params" not in help_of("geomag"):
        pytest.skip("fieldahrs geomag has no --fmu-params yet")


def _need_version_module():
    if importlib.util.find_spec("fieldahrs.__main__") is None:
        pytest.skip("python -m fieldahrs: no fieldahrs/__main__.py yet")
    if "--version" not in help_of():
        pytest.skip("fieldahrs has no --version yet")


def _need_cc():
    if find_cc() is None:
        pytest.skip("no C compiler: the native FMUs are not built")


def _need_broad():
    from fieldahrs.studies import broad
    if not (broad.DEFAULT_DIR.is_dir() and any(broad.DEFAULT_DIR.glob("*.mat"))):
        pytest.skip(f"BROAD recordings not found in {broad.DEFAULT_DIR}")


def _short_broad(argv, cwd):
    """The first BROAD trial cut to its rest phase and the first 2300 samples of movement
    (12 000 of its 56 940): every method, every table, at a fraction of the whole trial's time."""
    from scipy.io import loadmat, savemat
    from fieldahrs.studies import broad
    d = loadmat(str(broad.trials()[0]))
    n = 12000
    (cwd / "broad").mkdir()
    savemat(str(cwd / "broad" / "01_short.mat"),
            {k: (v[:n] if getattr(v, "ndim", 0) == 2 and v.shape[0] > n else v) for k, v in d.items()
             if not k.startswith("__")})
    return argv + ["--data", str(cwd / "broad")]


MAIN_JOB = ("python3 -m venv .venv && .venv/bin/pip install -q -e '.[all,peers]' && "
            ".venv/bin/python examples/main.py")
CI_COMMAND = "python3 -m venv .venv && .venv/bin/pip install -q -e '.[test]' && .venv/bin/python -m pytest -q"

#: every sh command of the README: how it runs and what it must show.  ``check(result, cwd, t0)``;
#: ``need()`` skips while the program lacks what the command uses; ``short(argv, cwd)`` a shorter
#: run, with ``why``
COMMANDS = {
    MAIN_JOB: {"setup": "main job: its install has .ci/run's shape; examples/main.py runs (test_main_job)"},
    CI_COMMAND: {"setup": "the test command: character for character .ci/run's (this suite is its last part)"},
    ".venv/bin/fieldahrs --help": {"check": _check_help},
    ".venv/bin/python -m fieldahrs --version": {"check": _check_version, "need": _need_version_module},
    ".venv/bin/fieldahrs geomag --lat 35 --lon 130 --alt 0 --date 2019-01-09 --model WMM2015v2 --fmu-params":
        {"check": _check_geomag_fmu_params, "need": _need_fmu_params},
    ".venv/bin/python build_fmu.py": {"check": _check_build_fmu},
    ".venv/bin/python examples/compare_methods.py": {"check": _check_compare},
    ".venv/bin/fieldahrs analyse --scenario exp1_circle --out out/analysis": {"check": _check_analyse},
    ".venv/bin/fieldahrs reproduce exp1 --runs 1": {"check": _check_reproduce},
    ".venv/bin/fieldahrs bench --samples 10000": {"check": _check_bench},
    ".venv/bin/fieldahrs fmubench": {"check": _check_fmubench, "need": _need_cc},
    ".venv/bin/fieldahrs soak --hours 1": {"check": _check_soak},
    ".venv/bin/fieldahrs faults": {"check": _check_faults},
    ".venv/bin/fieldahrs broad": {"check": _check_broad, "need": _need_broad, "short": _short_broad,
                                  "why": "about 13 min on the 11 trials: run on one shortened trial (--data)"},
}


# ---------------------------------------------------------------------------------------------
# the python snippets: run as printed in the working folder, then their results checked

@pytest.fixture(scope="session")
def models():
    """The clone's ``models/`` with the FMUs the snippets open, built where missing (the main job
    builds them too; a C compiler is needed for the native estimator)."""
    _need_cc()
    d = ROOT / "models"
    if not (d / "UUVSensors.fmu").exists():
        build_fmu.build("UUVSensors", d)
    if not (d / "AttitudeEstimator.fmu").exists():
        build_fmu.build_native(d)
    return d


def _check_cosim(ns, cwd, out):
    s = ns["res"].stats()
    assert all(np.all(np.isfinite(v)) for v in s.values())
    assert np.abs(s["MnA"]).max() < 5.0                               # degrees, two minutes of exp1
    assert re.search(r"^\s+Mn\s+MnA\s+Std\s+PtP", out, re.M)
    with open(cwd / "out" / "run.csv") as fh:
        header = fh.readline().strip().split(",")
        rows = sum(1 for _ in fh)
    assert {"time", "roll", "pitch", "yaw", "true_yaw"} <= set(header) and rows == 12000


def _check_fmpy(ns, cwd, out):
    from fmpy.util import read_csv
    res, inp = ns["res"], ns["inp"]
    assert res["time"][-1] == pytest.approx(inp["time"][-1]) and len(res) == len(inp)   # the input's 2 s, not 60
    ref = read_csv(str(ROOT / "fmu_src" / "AttitudeEstimatorNative" / "reference.csv"))
    k = np.searchsorted(ref["time"], res["time"][1:] - 1e-9)
    np.testing.assert_allclose(ref["time"][k], res["time"][1:], atol=1e-9)
    for name in ref.dtype.names[1:]:                                  # the FMU's reference run, replayed by fmpy
        np.testing.assert_allclose(res[name][1:], ref[name][k], rtol=0, atol=1e-9, err_msg=name)
    assert res["status"][-1] == 0 and "status 0" in out
    np.testing.assert_allclose([res[-1]["mag_bias_x"], res[-1]["mag_bias_y"], res[-1]["mag_bias_z"]],
                               [6.0, -4.0, 9.0], atol=0.05)           # input.csv's hard iron, found in 2 s


def _check_library(ns, cwd, out):
    from fieldahrs.rotation import wrap_angle_array
    r, m = ns["r"], ns["m"]
    err = np.degrees(np.abs(wrap_angle_array(r.euler[-1] - m.euler[-1])))
    assert err.max() < 0.1 and "truth:" in out
    np.testing.assert_allclose(r.mag_bias[-1], [6.0, -4.0, 9.0], atol=0.05)


#: every python block of the README, by its first line
SNIPPETS = {
    "import pathlib": {"check": _check_cosim, "models": True},
    "import fmpy": {"check": _check_fmpy, "models": True},
    "import numpy as np": {"check": _check_library},
}

#: every text block of the README, by its first line: output, compared with what prints it
OUTPUTS = {
    "FM, bias compensation on, exp1_circle, sensors 3dm_gx4_25 + rdi_navigator, seed 0":
        "the main job's output: compared with it in test_main_job",
}


def test_every_block_is_listed():
    found = items()
    listed = {"sh": COMMANDS, "python": SNIPPETS, "text": OUTPUTS}
    unknown = [(kind, key) for kind, key, _ in found if key not in listed.get(kind, {})]
    assert not unknown, f"README blocks with no entry in tests/test_readme.py (say how each runs): {unknown}"
    for kind, table in listed.items():
        stale = set(table) - {key for k, key, _ in found if k == kind}
        assert not stale, f"entries of tests/test_readme.py that no README {kind} block has: {stale}"


# ---------------------------------------------------------------------------------------------
# the two setup commands

def _ci_command():
    lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()
             if ln.strip().startswith("python3 -m venv")]
    assert len(lines) == 1, lines
    return lines[0]


def test_the_test_command_is_ci_run():
    assert CI_COMMAND in [key for kind, key, _ in items() if kind == "sh"]
    assert CI_COMMAND == _ci_command()


def test_the_main_job_installs_as_ci_run_does():
    main, ci = MAIN_JOB.split(" && "), _ci_command().split(" && ")
    assert len(main) == len(ci) == 3 and main[0] == ci[0]
    pattern = r"\.venv/bin/pip install -q -e '\.\[([\w,]+)\]'"
    extras = re.fullmatch(pattern, main[1]).group(1).split(",")
    assert re.fullmatch(pattern, ci[1])
    toml = (ROOT / "pyproject.toml").read_text()            # (no tomllib before Python 3.11)
    section = toml[toml.index("[project.optional-dependencies]"):].split("\n[", 1)[0]
    declared = re.findall(r"^(\w+) = \[", section, re.M)
    assert extras and set(extras) <= set(declared), extras
    assert main[2] == ".venv/bin/python examples/main.py"


@pytest.fixture(scope="session")
def main_job():
    """The main job's last part, run once, in the clone, as printed: (completed process, start)."""
    _need_cc()
    t0 = time.time()
    return run(argv_of(MAIN_JOB.split(" && ")[-1]), ROOT), t0


def _skeleton(line):
    return re.sub(r"[-+]?\d+(\.\d+)?", "#", " ".join(line.split()))


def test_main_job(main_job):
    r, t0 = main_job
    out = r.stdout
    assert re.search(r"^\s+Mn\s+MnA\s+Std\s+PtP\s+\(deg, estimate - truth", out, re.M)
    for axis in ("roll", "pitch", "yaw"):
        m = re.search(rf"^{axis}((?:\s+-?\d+\.\d+){{4}})$", out, re.M)
        assert m and all(math.isfinite(v) for v in numbers(m.group(1))), axis
    assert "dead-reckoned end point (N, E, D)" in out
    # the files the README says it saves, written by this run
    text = README.read_text(encoding="utf-8")
    said = text[text.index("## The two commands"):text.index(MAIN_JOB)]
    files = sorted(set(re.findall(r"`(out/[\w./-]+)`", said)))
    assert files, "the README names no out/ file of the main job"
    for f in files:
        p = ROOT / f
        assert p.exists() and p.stat().st_size > 0 and p.stat().st_mtime >= t0 - 1, f
    # the README's sample of the output: every line printed, the numbers as shown
    sample = next(body for kind, key, body in items() if kind == "text" and key in OUTPUTS)
    lines = {_skeleton(ln): ln for ln in out.splitlines()}
    for ln in sample.splitlines():
        got = lines.get(_skeleton(ln))
        assert got is not None, f"the README shows {ln!r}; the main job printed no such line:\n{out}"
        np.testing.assert_allclose(numbers(got), numbers(ln), rtol=0.05, atol=0.01, err_msg=ln)


# ---------------------------------------------------------------------------------------------
# every other command and every snippet

RUNNABLE = [key for kind, key, _ in items() if kind == "sh" and "setup" not in COMMANDS.get(key, {})]


@pytest.mark.parametrize("cmd", RUNNABLE, ids=[c.replace(".venv/bin/", "")[:60] for c in RUNNABLE])
def test_command(cmd, view):
    spec = COMMANDS.get(cmd)
    assert spec is not None, f"README command {cmd!r} has no entry in COMMANDS"
    if "need" in spec:
        spec["need"]()
    argv = argv_of(cmd)
    if "short" in spec:
        argv = spec["short"](argv, view)
    t0 = time.time()
    spec["check"](run(argv, view), view, t0)


SNIPPET_KEYS = [key for kind, key, _ in items() if kind == "python"]


@pytest.mark.parametrize("key", SNIPPET_KEYS)
def test_snippet(key, view, request, monkeypatch, capsys):
    spec = SNIPPETS.get(key)
    assert spec is not None, f"README python block starting {key!r} has no entry in SNIPPETS"
    if spec.get("models"):
        request.getfixturevalue("models")
    body = next(b for kind, k, b in items() if kind == "python" and k == key)
    monkeypatch.chdir(view)
    ns = {"__name__": "__main__"}
    exec(compile(body, "README.md", "exec"), ns)
    spec["check"](ns, view, capsys.readouterr().out)
