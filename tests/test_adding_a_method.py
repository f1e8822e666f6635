"""docs/adding-a-method.md adds a method in four places, and nothing else has to change.

In a copy of the sources (``fmu_src/fieldahrs``, ``fmu_src/native``,
``fmu_src/AttitudeEstimatorNative``) the test writes the recipe's blocks, and only them, into their
places: TOY, the gyro integrated alone. It then compiles the copy's extension module and builds its
native FMU, and checks in a Python process on the copy that TOY is registered everywhere: the
method list (``fieldahrs.registry``), ``fieldahrs.METHODS`` and ``fieldahrs.TOY``,
``fieldahrs.native.METHOD_SIZES`` and the C entries (which give the Python reference's floats,
through the entries and through the ``Stepper``), the bound of ``method``, the FMU's Enumeration
items and method table; and the FMU runs ``method = 7`` as the Python class does.
"""
import hashlib
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import sysconfig

import pytest

from fieldahrs.fmu import native_fmu

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "adding-a-method.md"
#: the recipe's four places
PLACES = {"fmu_src/fieldahrs/toy.py", "fmu_src/native/toy.c", "fmu_src/native/fieldahrs_layout.h",
          "fmu_src/native/fieldahrs_methods.h"}
#: what the copy holds
TREES = ("fmu_src/fieldahrs", "fmu_src/native", "fmu_src/AttitudeEstimatorNative")
_BLOCK = re.compile(r'<!-- recipe: (\S+)(?: before "(.*?)")? -->\n```\w*\n(.*?)```', re.S)


def recipe():
    """The recipe's blocks: (path, the start of the line they go before or None for a new file, text)."""
    return [(p, a or None, t) for p, a, t in _BLOCK.findall(DOC.read_text())]


def apply(root: pathlib.Path, blocks):
    """Write the blocks into the tree at ``root``: a new file, or the text put before the line that
    starts with its anchor."""
    for path, anchor, text in blocks:
        f = root / path
        if anchor is None:
            assert not f.exists(), f"{path}: the recipe's new file exists already"
            f.write_text(text)
            continue
        lines = f.read_text().splitlines(keepends=True)
        at = _anchored(lines, anchor)
        assert len(at) == 1, f"{path}: not one line starts with the recipe's anchor {anchor!r}"
        f.write_text("".join(lines[:at[0]]) + text + "".join(lines[at[0]:]))


def _anchored(lines, anchor):
    """The indices of the lines that start with ``anchor``."""
    return [i for i, line in enumerate(lines) if line.startswith(anchor)]


def digests(root: pathlib.Path):
    return {f.relative_to(root).as_posix(): hashlib.sha256(f.read_bytes()).hexdigest()
            for t in TREES for f in (root / t).rglob("*") if f.is_file()}


def test_the_recipe_names_four_places_and_the_toy_method():
    blocks = recipe()
    assert {p for p, _, _ in blocks} == PLACES
    assert [p for p, a, _ in blocks if a is None] == ["fmu_src/fieldahrs/toy.py", "fmu_src/native/toy.c"]
    for path, anchor, _ in blocks:           # every anchor is a line of today's file, once
        if anchor is not None:
            assert len(_anchored((ROOT / path).read_text().splitlines(), anchor)) == 1, (path, anchor)


#: run in a Python process on the copy: every check, the findings as JSON
CHECK = r'''
import json, sys
import fieldahrs as fa
from fieldahrs import bounds, layout, native, registry, toy
from fieldahrs.fmu import native_fmu
assert fa.__file__.startswith(sys.argv[1]), fa.__file__
out = {"kernel": [native.AVAILABLE, native.REASON, native.LIBRARY or ""]}
m = registry.METHODS[7]
out["registry"] = [m.name, m.module, m.kind, list(m.sizes)]
out["classes"] = [fa.METHODS[7] is toy.TOY, fa.TOY is toy.TOY, sorted(fa.METHODS)]
out["sizes"] = [list(native.METHOD_SIZES["toy"]), layout.SIZES["FM_STATE_SIZE"], layout.SIZES["FM_PARAM_SIZE"]]
out["bound"] = [bounds.BOUNDS["method"].min, bounds.BOUNDS["method"].max]
out["enumeration"] = [native_fmu.METHOD_NAMES[7], native_fmu.METHOD_ITEMS[7], native_fmu.registered_methods()[7]]
xml = native_fmu.model_description(3)
out["xml"] = ['<Item name="TOY" value="7"' in xml, '<Method id="7" name="TOY" registered="true"/>' in xml,
              'name="method"' in xml and 'max="7"' in xml]

# the C entries against the Python reference on the same vectors, and the class through the Stepper
e, c = toy.TOY(bias_compensation=True), toy.TOY(bias_compensation=True)
xs, bs, prm, bprm = list(e._xs), list(e.bias_filter._a), list(e._params()), list(e.bias_filter._p)
cx, cb, cp, cbp = (native.vector(v) for v in (xs, bs, prm, bprm))
same, yaw = True, []
for k in range(300):
    g, a, f = (0.01, -0.02, 0.1 + 1e-3 * k), (0.0, 0.0, -9.80665), (30.7198, -4.1355, 39.0659)
    s = toy.toy_step(xs, bs, prm, bprm, *g, *a, *f, 0.01)
    same &= s == native.toy_step(cx, cb, cp, cbp, *g, *a, *f, 0.01)
    yaw.append(c.step(g, a, f, 0.01)[2])
out["c_vs_python"] = [same, list(cx) == xs, list(cb) == bs, list(c._xs) == xs, xs[layout.TOY_STATE.N]]

# the FMU: built from the copy, run with method = 7, against the class
from fmpy import simulate_fmu
fmu = native_fmu.build(sys.argv[2], 2, win64=False)
r = simulate_fmu(str(fmu), start_values={"method": 7, "gyro_z": 0.1}, stop_time=0.5, step_size=0.01,
                 output_interval=0.01, output=["yaw", "status"])
t = toy.TOY(bias_compensation=True)
want = [t.step((0.0, 0.0, 0.1), (0.0, 0.0, -9.80665), (30.7198, -4.1355, 39.0659), 0.01)[2] for _ in range(50)]
out["fmu"] = [sorted(native_fmu.fmu_methods(fmu)), float(r["yaw"][-1]), want[-1], int(r["status"][-1]) & 2048]
print(json.dumps(out))
'''


def test_a_method_added_by_the_recipe_is_registered_everywhere(tmp_path):
    cc = native_fmu.find_cc()
    if cc is None:
        pytest.skip("no C compiler (cc, gcc or $CC): the toy method's kernel cannot be compiled")
    pytest.importorskip("fmpy", reason="fmpy builds and runs the toy method's FMU")
    for t in TREES:
        shutil.copytree(ROOT / t, tmp_path / t, ignore=shutil.ignore_patterns(
            "__pycache__", "*.so", "*.pyd", "*.egg-info"))
    before = digests(tmp_path)
    apply(tmp_path, recipe())
    after = digests(tmp_path)
    changed = {p for p in set(before) | set(after) if before.get(p) != after.get(p)}
    assert changed == PLACES                  # the recipe's places, and no other file

    # the copy's extension module, as setup.py builds it (-O1: the floats do not depend on it)
    src = tmp_path / "fmu_src" / "native"
    so = tmp_path / "fmu_src" / "fieldahrs" / ("_kernel" + sysconfig.get_config_var("EXT_SUFFIX"))
    subprocess.run([*cc.split(), "-O1", "-std=c99", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-shared",
                    "-I", str(src), "-I", sysconfig.get_paths()["include"], "-o", str(so),
                    str(src / "fieldahrs_kernel.c"), str(src / "python" / "pymodule.c"),
                    str(src / "python" / "pyentries.c")], check=True, capture_output=True, text=True)
    env = {k: v for k, v in os.environ.items() if k not in ("FIELDAHRS_NATIVE", "PYTHONPATH")}
    env["PYTHONPATH"] = str(tmp_path / "fmu_src")
    p = subprocess.run([sys.executable, "-c", CHECK, str(tmp_path), str(tmp_path / "models")], env=env,
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])

    available, reason, library = out["kernel"]
    assert available and library.startswith(str(tmp_path)), reason
    assert out["registry"] == ["TOY", "toy", "FA_PLAIN", [out["sizes"][1] + 1, out["sizes"][2]]]
    assert out["classes"] == [True, True, [1, 2, 3, 4, 5, 6, 7]]
    assert out["sizes"][0] == out["registry"][3]              # native.METHOD_SIZES from the layout
    assert out["bound"] == [1, 7]
    assert out["enumeration"] == ["TOY", "TOY: the gyro integrated alone, no correction", "TOY"]
    assert out["xml"] == [True, True, True]
    same, xs_equal, bs_equal, class_equal, n = out["c_vs_python"]
    assert same and xs_equal and bs_equal and class_equal     # the C entries' floats are the reference's
    assert n == 299                                           # the first sample initialises, 299 integrated
    methods, fmu_yaw, class_yaw, invalid = out["fmu"]
    assert methods == [1, 2, 3, 4, 5, 6, 7] and invalid == 0  # method = 7 accepted at ExitInitializationMode
    # 0.1 rad/s integrated over 0.49 s; (fmpy's steps are differences of its times, a few ulps off 0.01)
    assert abs(fmu_yaw - class_yaw) < 1e-12 and abs(fmu_yaw - 0.049) < 1e-12
