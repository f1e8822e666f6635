"""Builder of the native (C) AttitudeEstimator FMUs: FMI 2.0 and FMI 3.0 co-simulation, no Python.

    python -m fieldahrs.fmu.native_fmu [--dest DIR] [--fmi 2|3]

:func:`build` writes ``AttitudeEstimator.fmu`` (FMI 2.0) or ``AttitudeEstimator_fmi3.fmu``
(FMI 3.0) into a folder (model identifier ``AttitudeEstimator`` for both): the model of
``fmu_src/AttitudeEstimatorNative/`` (``model.c``, its method table, the
glue ``fmi2.c``/``fmi3.c``) over the C kernel of ``fmu_src/native/``, compiled with the system
``cc`` (``-O2 -std=c99 -ffp-contract=off -fno-fast-math -fno-builtin-sin -fno-builtin-cos``: no fused multiply-add, no
reassociation, so that the floats are the Python reference's), its ``sources/`` (listed in the
model description; FMI 3.0 also ``sources/buildDescription.xml``), and a win64 binary where
``x86_64-w64-mingw32-gcc`` is installed.  The modelDescription is generated from the variable
list ``FA_VARIABLES`` of ``model.h`` (one source of truth for names, value references, units,
start values and descriptions).  The FMI headers are those fmpy ships (``fmpy/c-code``): compiled
with, not shipped (an importer compiling ``sources/`` brings its own).
"""
from __future__ import annotations

import argparse
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from xml.sax.saxutils import quoteattr

__all__ = ["build", "variables", "guid", "registered_methods", "fmu_methods", "MODEL", "FILES", "CFLAGS",
           "find_cc", "METHOD_NAMES"]

HERE = pathlib.Path(__file__).resolve().parent
SRC = HERE.parents[1]                     # fmu_src
MODEL_DIR = SRC / "AttitudeEstimatorNative"
KERNEL_DIR = SRC / "native"
MODEL = "AttitudeEstimator"
#: the FMU files, by FMI version
FILES = {2: f"{MODEL}.fmu", 3: f"{MODEL}_fmi3.fmu"}
#: the floats' flags are setup.py's; its speed flags are not (-O3 -funroll-loops, and FA_FLATTEN /
#: FA_HOT's inlining and AVX clones, off with FA_COMPACT, would take the FMU past the issue's 200 kB)
CFLAGS = ["-O2", "-std=c99", "-ffp-contract=off", "-fno-fast-math", "-fno-builtin-sin", "-fno-builtin-cos", "-fPIC", "-fvisibility=hidden",
          "-DFA_COMPACT"]
#: the translation units (fieldahrs_params.c includes the one-unit kernel)
UNITS = {2: ["fieldahrs_params.c", "model.c", "fmi2.c"], 3: ["fieldahrs_params.c", "model.c", "fmi3.c"]}
#: the FMI headers the binary is compiled against (fmpy's; left out of the archive's sources/)
HEADERS = {2: ["fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"],
           3: ["fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"]}
#: every value of the parameter ``method``; the native FMU runs those of :func:`registered_methods`
METHOD_NAMES = {1: "FM", 2: "EKF", 3: "CF", 4: "NECF", 5: "SR", 6: "FMQ"}
_METHOD_ROW = re.compile(r'^\s*\{(\d+),\s*"(\w+)",', re.M)
_KINDS = {"IN": "input", "OUT": "output", "FIX": "parameter", "TUN": "parameter"}
_ROW = re.compile(r'X\((\w+),\s*([RIB]),\s*(IN|OUT|FIX|TUN),\s*"([^"]*)",\s*([^,]+),\s*"((?:[^"\\]|\\.)*)"\)')


def _fmi_headers() -> pathlib.Path:
    import fmpy
    return pathlib.Path(fmpy.__file__).parent / "c-code"


def variables():
    """The model's variables from ``model.h``: dicts with name, vr, type, kind, unit, start, description."""
    text = (MODEL_DIR / "model.h").read_text()
    block = text[text.index("#define FA_VARIABLES(X)"):]
    block = block[:block.index("\n\n")]
    out = []
    for k, m in enumerate(_ROW.finditer(block)):
        name, typ, kind, unit, start, desc = m.groups()
        out.append(dict(name=name, vr=k, type=typ, kind=kind, unit=unit, start=start.strip(), description=desc))
    if not out:
        raise RuntimeError("no variables found in model.h")
    return out


def registered_methods() -> "dict[int, str]":
    """The methods of the table ``FA_METHODS`` in ``model.c``: id -> name (the ones the native
    FMU runs; the others are refused at ExitInitializationMode, naming the parameter ``method``)."""
    text = (MODEL_DIR / "model.c").read_text()
    block = text[text.index("static const fa_method FA_METHODS[] = {"):]
    block = block[:block.index("\n};")]
    got = {int(i): n for i, n in _METHOD_ROW.findall(block)}
    if not got or any(METHOD_NAMES.get(i) != n for i, n in got.items()):
        raise RuntimeError(f"unexpected method table in model.c: {got}")
    return got


def fmu_methods(fmu) -> "frozenset[int]":
    """The method ids a built native FMU runs, from its model description's annotation (written by
    :func:`model_description`); empty for an FMU without it."""
    import xml.etree.ElementTree as ET
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return frozenset(int(e.get("id")) for e in root.iter("Method") if e.get("registered") == "true")


def description() -> str:
    reg = registered_methods()
    runs = ", ".join(f"{i}={n}" for i, n in reg.items())
    return ("Attitude of an underwater vehicle from gyro, accelerometer and magnetometer: the FM "
            "field-measurement EKF of Ko et al. (Sensors 2019) with online magnetometer bias estimation, "
            "the EKF, CF, NECF, SR and FMQ methods it is compared with, and chi-square innovation gates, "
            f"in C (no Python needed); this build runs method {runs}")


def _methods_xml(indent: str) -> str:
    reg = registered_methods()
    rows = "\n".join(f'{indent}  <Method id="{i}" name="{n}" registered="{str(i in reg).lower()}"/>'
                     for i, n in METHOD_NAMES.items())
    return f"{indent}<Methods>\n{rows}\n{indent}</Methods>"


def guid() -> str:
    return re.search(r'#define FA_MODEL_GUID "([^"]+)"', (MODEL_DIR / "model.h").read_text()).group(1)


def _start(v, fmi):
    s = v["start"]
    if v["type"] == "B":
        return "true" if float(s) else "false"
    if v["type"] == "I":
        return str(int(float(s)))
    return repr(float(s))


def _units(vs):
    return sorted({v["unit"] for v in vs if v["unit"]})


def model_description(fmi: int) -> str:
    vs = variables()
    outs = [v for v in vs if v["kind"] == "OUT"]
    units = "\n".join(f'    <Unit name={quoteattr(u)}/>' for u in _units(vs))
    cats = "\n".join(f'    <Category name="{c}" description="{d}"/>' for c, d in (
        ("logStatusError", "errors: refused parameters, states and calls"),
        ("logStatusWarning", "input faults, once per kind"),
        ("logEvents", "fault counts at terminate")))
    def common(rows, vendor=""):       # the same in both versions
        return (f"  <UnitDefinitions>\n{units}\n  </UnitDefinitions>\n  <LogCategories>\n{cats}\n  </LogCategories>\n"
                f'  <DefaultExperiment startTime="0.0" stopTime="60.0" stepSize="0.01"/>\n{vendor}'
                f"  <ModelVariables>\n" + "\n".join(rows) + "\n  </ModelVariables>")

    rows = []
    if fmi == 2:
        for v in vs:
            a = (f'name={quoteattr(v["name"])} valueReference="{v["vr"]}" description={quoteattr(v["description"])} '
                 f'causality="{_KINDS[v["kind"]]}"')
            t = {"R": "Real", "I": "Integer", "B": "Boolean"}[v["type"]]
            unit = f' unit={quoteattr(v["unit"])}' if v["unit"] and t == "Real" else ""
            if v["kind"] == "OUT":
                a += f' variability="{"continuous" if t == "Real" else "discrete"}" initial="calculated"'
                inner = f"<{t}{unit}/>"
            elif v["kind"] == "IN":
                a += f' variability="{"continuous" if t == "Real" else "discrete"}"'
                inner = f'<{t} start="{_start(v, 2)}"{unit}/>'
            else:
                a += f' variability="{"fixed" if v["kind"] == "FIX" else "tunable"}" initial="exact"'
                inner = f'<{t} start="{_start(v, 2)}"{unit}/>'
            rows.append(f"    <ScalarVariable {a}>\n      {inner}\n    </ScalarVariable>")
        index = {v["name"]: i + 1 for i, v in enumerate(vs)}
        unknowns = "\n".join(f'      <Unknown index="{index[v["name"]]}"/>' for v in outs)
        files = "\n".join(f'        <File name="{f}"/>' for f in UNITS[2])
        vendor = f'  <VendorAnnotations>\n    <Tool name="fieldahrs">\n{_methods_xml("      ")}\n    </Tool>\n  </VendorAnnotations>\n'
        return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{MODEL}" guid="{guid()}"
  description={quoteattr(description())} author="fieldahrs" version="0.1.0"
  generationTool="fieldahrs.native_fmu" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{MODEL}" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="false">
    <SourceFiles>
{files}
    </SourceFiles>
  </CoSimulation>
{common(rows, vendor)}
  <ModelStructure>
    <Outputs>
{unknowns}
    </Outputs>
    <InitialUnknowns>
{unknowns}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""
    # FMI 3.0
    rows.append(f'    <Float64 name="time" valueReference="{len(vs)}" causality="independent" '
                f'variability="continuous" description="simulation time"/>')
    for v in vs:
        t = {"R": "Float64", "I": "Int32", "B": "Boolean"}[v["type"]]
        a = (f'name={quoteattr(v["name"])} valueReference="{v["vr"]}" description={quoteattr(v["description"])} '
             f'causality="{_KINDS[v["kind"]]}"')
        if v["kind"] == "OUT":
            a += f' variability="{"continuous" if t == "Float64" else "discrete"}" initial="calculated"'
        elif v["kind"] == "IN":
            a += f' variability="{"continuous" if t == "Float64" else "discrete"}" start="{_start(v, 3)}"'
        else:
            a += (f' variability="{"fixed" if v["kind"] == "FIX" else "tunable"}" initial="exact" '
                  f'start="{_start(v, 3)}"')
        if v["unit"] and t == "Float64":
            a += f' unit={quoteattr(v["unit"])}'
        rows.append(f"    <{t} {a}/>")
    outputs = "\n".join(f'    <Output valueReference="{v["vr"]}"/>' for v in outs)
    initial = "\n".join(f'    <InitialUnknown valueReference="{v["vr"]}"/>' for v in outs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{MODEL}" instantiationToken="{guid()}"
  description={quoteattr(description())} author="fieldahrs" version="0.1.0"
  generationTool="fieldahrs.native_fmu" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="{MODEL}" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="false"
    providesIntermediateUpdate="false"/>
{common(rows)}
  <ModelStructure>
{outputs}
{initial}
  </ModelStructure>
  <Annotations>
    <Annotation type="fieldahrs">
{_methods_xml("      ")}
    </Annotation>
  </Annotations>
</fmiModelDescription>
"""


def build_description() -> str:
    files = "\n".join(f'      <SourceFile name="{f}"/>' for f in UNITS[3])
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{MODEL}" description="compile with -O2 -std=c99 -ffp-contract=off -fno-fast-math -fno-builtin-sin -fno-builtin-cos (no FMA contraction, libm sin and cos as called) for the floats of the Python reference">
    <SourceFileSet language="C99">
{files}
    </SourceFileSet>
    <Library name="m"/>
  </BuildConfiguration>
</fmiBuildDescription>
"""


def _sources(dest: pathlib.Path, fmi: int):
    """Write what a build needs into ``dest`` (the FMU's sources/): the kernel, the model, the glue
    and the FMI headers (fmpy's), which :func:`build` compiles with and then leaves out of the
    archive (:func:`_drop_headers`)."""
    dest.mkdir(parents=True)
    for f in sorted(KERNEL_DIR.iterdir()):
        # (not the extension module's binding, nor BatchFM's lanes: fieldahrs_params.c builds FA_COMPACT)
        if f.suffix in (".c", ".h") and f.name not in ("pymodule.c", "lanes.c"):
            shutil.copy2(f, dest / f.name)
    for f in ("model.c", "model.h", f"fmi{fmi}.c"):
        shutil.copy2(MODEL_DIR / f, dest / f)
    hdr = _fmi_headers()
    for f in HEADERS[fmi]:
        shutil.copy2(hdr / f, dest / f)


def _drop_headers(dest: pathlib.Path, fmi: int):
    """The FMI headers out of ``dest`` once the binaries are built: an importer compiling sources/
    brings its own (fmpy compile does), and they are a tenth of the archive (9-10 kB)."""
    for f in HEADERS[fmi]:
        (dest / f).unlink()


def compile_binary(sources: pathlib.Path, out: pathlib.Path, fmi: int, cc: str = "cc", windows: bool = False):
    """Compile the FMU's shared library from its ``sources/`` folder into ``out``."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc, *CFLAGS, "-shared", "-I", str(sources), "-o", str(out), *[str(sources / u) for u in UNITS[fmi]]]
    if windows:
        cmd = [c for c in cmd if c not in ("-fPIC", "-fvisibility=hidden")] + ["-static-libgcc", "-s"]
    else:
        # -s: no symbol table beyond the dynamic one the host needs (119 -> ~80 kB with FMQ);
        # sections per function, the unused ones dropped by the linker (the one-unit kernel's
        # library-only functions: 211 -> 199 kB, 6 kB compressed; the code itself is unchanged)
        cmd += (["-ffunction-sections", "-fdata-sections", "-Wl,--gc-sections", "-lm", "-Wl,--no-undefined", "-s"]
                if sys.platform.startswith("linux") else ["-lm"])
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out


def find_cc():
    """The C compiler the builder uses: ``$CC``, else ``cc`` or ``gcc`` on the PATH (None: none found)."""
    env = os.environ.get("CC")
    if env and shutil.which(env.split()[0]):
        return env
    return shutil.which("cc") or shutil.which("gcc")


def build(out_dir, fmi_version: int = 2, cc: str | None = None, win64: bool | None = None) -> pathlib.Path:
    """Build the native FMU for ``fmi_version`` (2 or 3) into ``out_dir``; returns its path.

    ``win64``: also cross-compile a Windows binary (default: when ``x86_64-w64-mingw32-gcc`` exists).
    """
    fmi = int(fmi_version)
    if fmi not in (2, 3):
        raise ValueError("fmi_version must be 2 or 3")
    cc = cc or find_cc()
    if not cc:
        raise RuntimeError("no C compiler (cc) found: the native FMU needs one to build")
    mingw = shutil.which("x86_64-w64-mingw32-gcc")
    if win64 is None:
        win64 = mingw is not None
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = FILES[fmi]
    with tempfile.TemporaryDirectory(prefix="fieldahrs_native_") as tmp:
        root = pathlib.Path(tmp)
        (root / "modelDescription.xml").write_text(model_description(fmi))
        src = root / "sources"
        _sources(src, fmi)
        if fmi == 3:
            (src / "buildDescription.xml").write_text(build_description())
        linux = "linux64" if fmi == 2 else "x86_64-linux"
        compile_binary(src, root / "binaries" / linux / f"{MODEL}.so", fmi, cc)
        if win64 and mingw:
            compile_binary(src, root / "binaries" / ("win64" if fmi == 2 else "x86_64-windows") / f"{MODEL}.dll",
                           fmi, mingw, windows=True)
        _drop_headers(src, fmi)
        doc = root / "documentation"
        doc.mkdir()
        shutil.copy2(MODEL_DIR / "README.md", doc / "index.md")
        out = out_dir / name
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as z:
            for f in sorted(root.rglob("*")):
                if f.is_file():
                    z.write(f, f.relative_to(root).as_posix())
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dest", default="models")
    p.add_argument("--fmi", type=int, action="append", choices=(2, 3), help="FMI version (default: both)")
    a = p.parse_args(argv)
    for v in a.fmi or (2, 3):
        print(f"built {build(a.dest, v)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
