"""The ``fieldahrs`` command (:mod:`fieldahrs.cli`), in this process through ``cli.main([...])`` and as
a user runs it, ``python -m fieldahrs ...``: ``--version``, a mistyped flag named in the error,
``geomag --fmu-params`` in µT, and ``bench`` / ``fmubench`` / ``soak`` handing their arguments to
the modules behind ``python -m fieldahrs.bench`` etc."""
import importlib.metadata
import json
import os
import pathlib
import subprocess
import sys

import pytest

import fieldahrs
from fieldahrs import cli
from fieldahrs.sim import geomag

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
#: command, the module behind it, options its own --help lists
FORWARDED = [("bench", "fieldahrs.studies.bench", ["--samples", "--no-peers", "--first-use"]),
             ("fmubench", "fieldahrs.fmu.fmubench", ["--models", "--c-steps", "--cosim-seconds"]),
             ("soak", "fieldahrs.studies.soak", ["--hours", "--period", "--methods"])]


@pytest.mark.parametrize("cmd,module,options", FORWARDED)
def test_forwarded_help_is_the_module_s(capsys, cmd, module, options):
    code, out, _ = _exit(capsys, [cmd, "--help"])
    assert code == 0
    assert f"python -m fieldahrs.{cmd}" in out and all(o in out for o in options), out


@pytest.mark.parametrize("cmd,module,options", FORWARDED)
def test_forwarded_help_from_python_m(cmd, module, options):
    r = _run(cmd, "--help")
    assert r.returncode == 0, r.stderr
    assert f"python -m fieldahrs.{cmd}" in r.stdout and all(o in r.stdout for o in options), r.stdout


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


def test_forwarded_usage_error_is_the_module_s(capsys):
    code, out, err = _exit(capsys, ["bench", "--samples", "10"])
    assert code == 2 and out == "" and "--samples must be at least 100" in err
    code, _, err = _exit(capsys, ["soak", "--bogus"])
    assert code == 2 and "unrecognized arguments: --bogus" in err


def test_top_level_help_lists_every_command(capsys):
    code, out, _ = _exit(capsys, ["--help"])
    assert code == 0 and "--version" in out
    for cmd in ("geomag", "analyse", "reproduce", "broad", "bench", "fmubench", "soak"):
        assert cmd in out
