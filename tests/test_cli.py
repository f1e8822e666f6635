"""The ``fieldahrs`` command (:mod:`fieldahrs.cli`), in this process through ``cli.main([...])`` and as
a user runs it, ``python -m fieldahrs ...``: ``--version``, a mistyped flag named in the error,
``geomag --fmu-params`` in µT, and ``bench`` / ``fmubench`` / ``soak`` handing their arguments to
the ``main(argv)`` of :mod:`fieldahrs.studies.bench`, :mod:`fieldahrs.fmu.fmubench` and
:mod:`fieldahrs.studies.soak`, each run here with its smallest options."""
import importlib.metadata
import json
import os
import pathlib
import re
import subprocess
import sys

import pytest

import fieldahrs
from fieldahrs import cli
from fieldahrs.sim import geomag

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC = str(pathlib.Path(fieldahrs.__file__).resolve().parents[1])
GEOMAG = ["geomag", "--lat", "35", "--lon", "130", "--alt", "0", "--date", "2019-01-09", "--model", "WMM2015v2"]


def _run(*args):
    """``python -m fieldahrs *args`` in a fresh process, on this checkout's package."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC] + [p for p in [os.environ.get("PYTHONPATH")] if p])}
    return subprocess.run([sys.executable, "-m", "fieldahrs", *args], capture_output=True, text=True, env=env,
                          timeout=120)


def _exit(capsys, argv):
    """``cli.main(argv)`` that ends in SystemExit (argparse's usage, help or version): (status, out, err)."""
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    c = capsys.readouterr()
    return e.value.code, c.out, c.err


# ------------------------------------------------------------------------------------- --version
def test_version_is_the_package_s(capsys):
    code, out, _ = _exit(capsys, ["--version"])
    assert code == 0 and out == f"fieldahrs {fieldahrs.__version__}\n"
    assert fieldahrs.__version__ == importlib.metadata.version("fieldahrs")   # the installed one


def test_version_from_python_m():
    r = _run("--version")
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"fieldahrs {fieldahrs.__version__}\n"


# ----------------------------------------------------------------------------- mistyped flags
@pytest.mark.parametrize("argv,prog", [
    (["--bogus"], "fieldahrs"),                                          # was: "required: command"
    (["geomag", "--bogus"], "fieldahrs geomag"),                         # was: "required: --lat, --lon"
    (["geomag", "--lat", "35", "--bogus"], "fieldahrs geomag"),
    (["geomag", "--lat", "35", "--lon", "130", "--bogus"], "fieldahrs geomag"),
    (["reproduce", "exp1", "--bogus"], "fieldahrs reproduce"),
    (["--bogus", "geomag", "--lat", "35", "--lon", "130"], "fieldahrs geomag"),
])
def test_an_unknown_flag_is_named(capsys, argv, prog):
    code, out, err = _exit(capsys, argv)
    assert code == 2 and out == ""
    assert err.startswith(f"usage: {prog} ")
    assert f"{prog}: error: unrecognized arguments: --bogus" in err
    assert "required" not in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [["--bogus"], ["geomag", "--bogus=3"]])
def test_an_unknown_flag_is_named_by_python_m(argv):
    r = _run(*argv)
    assert r.returncode == 2 and r.stdout == ""
    assert "usage: fieldahrs" in r.stderr and f"unrecognized arguments: {argv[-1]}" in r.stderr
    assert "Traceback" not in r.stderr


def test_missing_arguments_are_still_named(capsys):
    """The unknown-flag check leaves argparse's own message when every flag is known: a negative
    number is a value and an abbreviation of a flag is that flag."""
    code, _, err = _exit(capsys, [])
    assert code == 2 and "the following arguments are required: command" in err
    code, _, err = _exit(capsys, ["geomag", "--lat", "-35", "--alt", "-100", "--mod", "WMM2020"])
    assert code == 2 and "the following arguments are required: --lon" in err and "unrecognized" not in err
    assert cli.main(["geomag", "--lat", "-35", "--lo", "130", "--date", "2019-01-09", "--js"]) == 0
    assert json.loads(capsys.readouterr().out)["model"] == "WMM2015v2"


def test_existing_argument_errors_are_kept(capsys):
    assert cli.main(["reproduce", "--runs", "0"]) == 2
    assert "fieldahrs reproduce: error: --runs must be at least 1" in capsys.readouterr().err
    code, _, err = _exit(capsys, ["reproduce", "--runs", "x"])
    assert code == 2 and "argument --runs: invalid int value: 'x'" in err
    code, _, err = _exit(capsys, ["reproduce", "exp3"])
    assert code == 2 and "invalid choice: 'exp3'" in err
    code, _, err = _exit(capsys, ["nope"])
    assert code == 2 and "invalid choice: 'nope'" in err


# ------------------------------------------------------------------------- geomag --fmu-params
def test_fmu_params_from_python_m_are_the_field_in_uT():
    r = _run(*GEOMAG, "--fmu-params")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert [ln.split("=")[0] for ln in lines] == ["mag_ref_north", "mag_ref_east", "mag_ref_down"]
    got = [float(ln.split("=")[1]) for ln in lines]
    nt = geomag.field_nT(35, 130, 0, "2019-01-09", "WMM2015v2")
    assert got == [nt["north_nT"] / 1000, nt["east_nT"] / 1000, nt["down_nT"] / 1000]     # every digit
    assert got == pytest.approx([30.77606, -4.3060, 37.89166], abs=2e-5)    # test_geomag's WMM values


def test_fmu_params_json_from_python_m():
    r = _run(*GEOMAG, "--fmu-params", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    nt = geomag.field_nT(35, 130, 0, "2019-01-09", "WMM2015v2")
    assert d == {"mag_ref_north": nt["north_nT"] / 1000, "mag_ref_east": nt["east_nT"] / 1000,
                 "mag_ref_down": nt["down_nT"] / 1000}


# ------------------------------------------------------------------------- forwarded commands
#: command, the module behind it, every option its own --help lists
FORWARDED = [("bench", "fieldahrs.studies.bench",
              ["--samples", "--repeat", "--no-peers", "--json", "--batch", "--first-use"]),
             ("fmubench", "fieldahrs.fmu.fmubench", ["--models", "--steps", "--c-steps", "--cosim-seconds", "--json"]),
             ("soak", "fieldahrs.studies.soak", ["--hours", "--period", "--seed", "--methods", "--out"])]


def test_forwarded_commands_are_the_cli_s():
    """The table the parametrised tests below walk is the CLI's own (none left out, none extra)."""
    assert {c: m for c, m, _ in FORWARDED} == {c: m for c, (m, _) in cli.FORWARDED.items() if c != "faults"}


@pytest.mark.parametrize("cmd,module,options", FORWARDED)
def test_forwarded_help_is_the_module_s(capsys, cmd, module, options):
    code, out, _ = _exit(capsys, [cmd, "--help"])
    assert code == 0
    assert out.startswith(f"usage: fieldahrs {cmd} ") and all(o in out for o in options), out


@pytest.mark.parametrize("cmd,module,options", FORWARDED)
def test_forwarded_help_from_python_m(cmd, module, options):
    r = _run(cmd, "--help")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"usage: fieldahrs {cmd} ") and all(o in r.stdout for o in options), r.stdout


@pytest.mark.parametrize("cmd,module,options", FORWARDED)
def test_forwarded_arguments_reach_main_unchanged(monkeypatch, cmd, module, options):
    """Every string after the command, in order (values, negative numbers, ``--x=y``, a
    ``--help`` among them), is the module's ``main(argv)``, whose status is the command's."""
    __import__(module)
    seen = []
    monkeypatch.setattr(sys.modules[module], "main", lambda argv: seen.append(argv) or 7)
    argv = [options[0], "12", "--seed", "-3", "--json", f"{options[1]}=5", "pos"]
    assert cli.main([cmd, *argv]) == 7
    assert seen == [argv]
    assert cli.main([cmd]) == 7 and seen[-1] == []


@pytest.mark.parametrize("argv,message", [
    (["bench", "--samples", "10"], "--samples must be at least 100"),
    (["bench", "--repeat", "0"], "--repeat must be at least 1, got 0"),
    (["bench", "--first-use", "-1"], "--first-use must be 0 or more, got -1"),
    (["bench", "--samples", "1e4"], "argument --samples: invalid int value: '1e4'"),
    (["fmubench", "--steps", "0"], "--steps must be at least 1, got 0"),
    (["fmubench", "--cosim-seconds", "nan"], "--cosim-seconds must be at least one macro step"),
    (["soak", "--bogus"], "unrecognized arguments: --bogus"),
    (["soak", "--hours", "0"], "--hours must be a positive number, got 0"),
    (["soak", "--hours", "inf"], "--hours must be a positive number, got inf"),
    (["soak", "--period", "7"], "--period must divide 3600 s"),
    (["soak", "--methods", "FM+bias,EKF"], "unknown method(s) 'EKF'; choose from FM+bias, FMQ"),
    (["soak", "--methods", ","], "unknown method(s) (none given)"),
])
def test_forwarded_usage_error_is_the_module_s(capsys, argv, message):
    """A bad option of a forwarded command is argparse's error, under the command's own usage,
    before any work is done (nothing on stdout)."""
    code, out, err = _exit(capsys, argv)
    assert code == 2 and out == "", out
    assert err.startswith(f"usage: fieldahrs {argv[0]} ") and f"fieldahrs {argv[0]}: error: {message}" in err, err
    assert "Traceback" not in err


def test_bench_runs(capsys):
    """``fieldahrs bench`` at its smallest: every estimator's row timed on 100 samples, the BatchFM
    rows with the M given, the first-use table over one process, no peers; the progress on stderr."""
    assert cli.main(["bench", "--samples", "100", "--repeat", "1", "--no-peers", "--batch", "16",
                     "--first-use", "1"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("µs per sample, 100 samples at 100 Hz, one call per sample"), out
    for label in ("FM", "FM + bias", "EKF", "CF", "NECF", "SR", "FMQ", "FM + bias run()",
                  "FM + bias BatchFM M=16"):
        m = re.search(rf"^{re.escape(label)}\s{{2,}}fieldahrs.*?\s(\d+\.\d+)\s+[\d,]+\s+\d+\.\d+$", out, re.M)
        assert m and float(m.group(1)) > 0, (label, out)
    assert "BatchFM FM + bias  M = 16:" in out and "million filter steps/s" in out
    assert "first use, fresh process" in out and "(1 processes each" in out
    assert not re.search(r"^(vqf|imufusion|ahrs)", out, re.M), out              # --no-peers
    assert "bench: FM + bias step() ... " in err and "bench: " not in out


def test_bench_json(capsys):
    assert cli.main(["bench", "--samples", "100", "--repeat", "1", "--no-peers", "--batch", "0",
                     "--first-use", "0", "--json"]) == 0
    out, err = capsys.readouterr()
    d = json.loads(out)
    assert d["FM + bias"]["us_per_sample"] > 0 and d["FMQ"]["package"].startswith("fieldahrs")
    assert "batch" not in d and "first_use" not in d                              # --batch 0, --first-use 0
    assert "bench: " not in err                                                   # no progress with --json


def test_fmubench_runs(capsys, native):
    """``fieldahrs fmubench`` at its smallest, on the session's ``models/``: the fmpy rows over the
    steps given, the C host over the C steps given, the co-simulation over the seconds given, and
    every target with its verdict."""
    assert cli.main(["fmubench", "--models", str(ROOT / "models"), "--steps", "100", "--c-steps", "1000",
                     "--cosim-seconds", "1"]) == 0
    out = capsys.readouterr().out
    assert "macro step (setReal 9 + doStep + getReal 13 + getInteger status), 100 steps" in out, out
    assert re.search(r"^C FM \+ bias\s+\d+\.\d+\s+\d+\.\d+$", out, re.M), out
    assert "1,000 macro steps each" in out and re.search(r"^C FMQ \+ bias\s+(\d+\.\d+\s+){3}\d+\.\d+$", out, re.M)
    assert "100 Hz, 1 s simulated" in out and re.search(r"^[\d,]+ macro steps/s", out, re.M)
    assert re.search(r"^targets: (all 7 met|\d of 7 met; NOT MET: .+)$", out, re.M), out


def test_soak_runs(capsys, tmp_path):
    """``fieldahrs soak`` over 3 simulated minutes in 90 s rows: the table on stdout, one row per
    method and period, errors of a few degrees at most (the first 60 s of convergence left out), and
    with ``--out`` the Markdown file with the same table under the command that wrote it."""
    from fieldahrs.studies.soak import HEADER
    out_md = tmp_path / "soak.md"
    argv = ["--hours", "0.05", "--period", "90", "--seed", "1", "--out", str(out_md)]
    assert cli.main(["soak", *argv]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == HEADER
    rows = [ln.split() for ln in lines[1:]]
    assert [(r[0], r[1]) for r in rows] == [("FM+bias", "0.00-0.03"), ("FMQ", "0.00-0.03"),
                                            ("FM+bias", "0.03-0.05"), ("FMQ", "0.03-0.05")], lines
    for r in rows:
        rms = [float(v) for v in r[2].split("/")]
        assert all(0.0 < v < 5.0 for v in rms), r                   # degrees, roll/pitch/yaw
    text = out_md.read_text()
    assert text.startswith("# Soak: 0.05 simulated hours at 100 Hz\n")
    assert f"Generated by `fieldahrs soak {' '.join(argv)}` — do not edit by hand." in text
    assert "\n".join(lines) in text


def test_top_level_help_lists_every_command(capsys):
    code, out, _ = _exit(capsys, ["--help"])
    assert code == 0 and "--version" in out
    for cmd in ("geomag", "analyse", "reproduce", "broad", "bench", "fmubench", "soak"):
        assert cmd in out
