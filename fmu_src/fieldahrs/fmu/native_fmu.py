"""Builder of the native (C) AttitudeEstimator FMUs: FMI 2.0 and FMI 3.0 co-simulation, no Python.

    python -m fieldahrs.fmu.native_fmu [--dest DIR] [--fmi 2|3]

:func:`build` writes ``AttitudeEstimator.fmu`` (FMI 2.0) or ``AttitudeEstimator_fmi3.fmu``
(FMI 3.0) into a folder (model identifier ``AttitudeEstimator`` for both): the model of
``fmu_src/AttitudeEstimatorNative/`` (:data:`MODEL_UNITS`: ``model.c``, ``methods.c`` with the
method table, ``values.c``, ``fmustate.c``; the glue ``fmi2.c``/``fmi3.c``) over the C kernel of
``fmu_src/native/``, compiled with the system ``cc`` (``-O2 -std=c99 -ffp-contract=off
-fno-fast-math``: no fused multiply-add, no reassociation, so that the floats are the Python
reference's), its ``sources/`` (listed in the model description; FMI 3.0 also ``sources/buildDescription.xml`` with those flags as its
``compilerOptions``), and a win64 binary where ``x86_64-w64-mingw32-gcc`` is installed.

The model description is generated from the variable list ``FA_VARIABLES`` of ``model.h`` (one
source of truth for names, value references, units, start values and descriptions) and the
parameter bounds of :mod:`fieldahrs.bounds` (``min``/``max``; the same table becomes the C header
``fa_bounds.h`` of ``sources/``, from which ``values.c`` refuses a value outside them): units with
their SI ``BaseUnit`` (:data:`UNIT_DEFINITIONS`) and the display units deg and deg/s on angles and
rates, ``method`` an Enumeration (:data:`ENUMERATIONS`; FMI 3.0: the Int64 API), the outputs and
initial unknowns with ``dependencies=""`` (they change only in doStep: no direct feedthrough),
``generationTool`` with the package version and ``generationDateAndTime``.  The archive also
holds ``documentation/index.html`` (the model's README.md through :func:`markdown_html`, with the
bounds table), ``documentation/licenses/license.txt`` (the project's MIT licence), the icon
(:func:`icon_png`: ``model.png``; FMI 3.0 ``terminalsAndIcons/icon.png``) and, in FMI 3.0,
``terminalsAndIcons/terminalsAndIcons.xml`` (:data:`TERMINALS`: an IMU terminal in, an attitude
terminal out).  The FMI headers come from fmpy (``fmpy/c-code``) at build time and are not
shipped: an importer compiling ``sources/`` brings its own.
"""
from __future__ import annotations

import argparse
import math
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from xml.sax.saxutils import quoteattr

from .. import registry as _registry

__all__ = ["build", "variables", "guid", "registered_methods", "fmu_methods", "model_description",
           "build_description", "bounds_header", "terminals_xml", "icon_png", "markdown_html", "documentation",
           "MODEL", "FILES", "CFLAGS", "COMPILER_OPTIONS", "UNIT_DEFINITIONS", "DISPLAY_UNITS", "ENUMERATIONS",
           "TERMINALS", "LICENSE", "find_cc", "METHOD_NAMES"]

HERE = pathlib.Path(__file__).resolve().parent
SRC = HERE.parents[1]                     # fmu_src
MODEL_DIR = SRC / "AttitudeEstimatorNative"
KERNEL_DIR = SRC / "native"
MODEL = "AttitudeEstimator"
#: the FMU files, by FMI version
FILES = {2: f"{MODEL}.fmu", 3: f"{MODEL}_fmi3.fmu"}
#: the floats' flags are setup.py's; its speed flags are not (-O3 -funroll-loops, and FA_FLATTEN /
#: FA_HOT's inlining and AVX clones, off with FA_COMPACT, would take the FMU past its 200 kB limit)
CFLAGS = ["-O2", "-std=c99", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-fvisibility=hidden",
          "-DFA_COMPACT"]
#: the model's units, one concern each (their declarations in model.h): the life cycle, doStep and
#: the FMI contract; the method table and its adapters; the variables, get/set and the parameter
#: checks; the FMU states and their image
MODEL_UNITS = ["model.c", "methods.c", "values.c", "fmustate.c"]
#: the translation units (fieldahrs_params.c includes the one-unit kernel)
UNITS = {fmi: ["fieldahrs_params.c", *MODEL_UNITS, f"fmi{fmi}.c"] for fmi in (2, 3)}
#: the units optimised for size in the shipped binaries: the model's FMI logic (the variables, the
#: state machine, the log, the parameter checks, the state image), which runs once per call around
#: the kernel (which keeps -O2) and holds no float arithmetic whose rounding -Os could change (no
#: fast-math, no contraction either way): about 0.7 kB of the compressed FMU (fmi2.c / fmi3.c, thin
#: wrappers, come out larger with -Os)
SIZE_UNITS = tuple(MODEL_UNITS)
#: the FMI headers the binary is compiled against (fmpy's; left out of the archive's sources/)
HEADERS = {2: ["fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"],
           3: ["fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"]}
#: every value of the parameter ``method``: the methods of the list ``fieldahrs_methods.h``
#: (:mod:`fieldahrs.registry`), from which methods.c makes its table
METHOD_NAMES = {i: m.name for i, m in _registry.METHODS.items()}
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
    """The methods of the table ``FA_METHODS`` in ``methods.c``, one per line of the method list
    ``fieldahrs_methods.h``: id -> name (the ones the native FMU runs; any other value is refused
    at ExitInitializationMode, naming the parameter ``method``)."""
    return dict(METHOD_NAMES)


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


#: the units: name -> BaseUnit exponents and factor (SI; uT = T x 1e-6 = kg A-1 s-2 x 1e-6)
UNIT_DEFINITIONS = {
    "1/s2": {"s": -2},
    "m/s2": {"m": 1, "s": -2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad2": {"rad": 2},
    "rad2/s": {"rad": 2, "s": -1},
    "s": {"s": 1},
    "uT": {"kg": 1, "A": -1, "s": -2, "factor": 1e-6},
    "uT2": {"kg": 2, "A": -2, "s": -4, "factor": 1e-12},
    "uT2/s": {"kg": 2, "A": -2, "s": -5, "factor": 1e-12},
}
#: the display units of a unit: name -> (display unit, factor: value in it = factor x value)
DISPLAY_UNITS = {"rad": ("deg", 180.0 / math.pi), "rad/s": ("deg/s", 180.0 / math.pi)}
#: variables whose unit has a display unit but which are not an angle or a rate (a gain)
NO_DISPLAY = frozenset({"necf_kp"})
#: the items of the Enumeration ``Method``: value -> description (the method list's)
METHOD_ITEMS = {i: m.description for i, m in _registry.METHODS.items()}
#: the Enumeration types of the model description: variable -> (type name, description, items)
ENUMERATIONS = {"method": ("Method", "the estimator method", METHOD_ITEMS)}
#: the FMI 3.0 terminals (terminalsAndIcons/terminalsAndIcons.xml): name -> (description, kind,
#: sub-terminals of (name, variables) or members)
TERMINALS = {
    "imu": ("the IMU's samples in the body frame (x fwd, y right, z down)", "fieldahrs.IMU",
            [("gyro", ("gyro_x", "gyro_y", "gyro_z")), ("acc", ("acc_x", "acc_y", "acc_z")),
             ("mag", ("mag_x", "mag_y", "mag_z"))]),
    "attitude": ("the estimated attitude, body to NED", "fieldahrs.Attitude",
                 ("roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z")),
}
#: the project's licence (pyproject.toml: license = MIT), shipped as documentation/licenses/license.txt
LICENSE = """fieldahrs: the AttitudeEstimator FMU (its binaries, sources and documentation)

MIT License

Copyright (c) the fieldahrs authors

Permission is hereby granted, free of charge, to any person obtaining a copy of this software and
associated documentation files (the "Software"), to deal in the Software without restriction,
including without limitation the rights to use, copy, modify, merge, publish, distribute,
sublicense, and/or sell copies of the Software, and to permit persons to whom the Software is
furnished to do so, subject to the following conditions:

The above copyright notice and this permission notice shall be included in all copies or
substantial portions of the Software.

THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED, INCLUDING BUT
NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A PARTICULAR PURPOSE AND
NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES
OR OTHER LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM, OUT OF OR IN
CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE SOFTWARE.

The FM method is that of Ko, Jeong, Hwang & Pyun, "Attitude Estimation of Underwater Vehicles Using
Field Measurements and Bias Compensation", Sensors 19(2):330, 2019 (CC BY 4.0).
"""


def _units(vs):
    return sorted({v["unit"] for v in vs if v["unit"]})


def _unit_xml(name: str) -> str:
    base = UNIT_DEFINITIONS[name]
    attrs = " ".join(f'{k}="{v!r}"' for k, v in base.items())
    disp = DISPLAY_UNITS.get(name)
    inner = f"<BaseUnit {attrs}/>"
    if disp:
        inner += f'<DisplayUnit name="{disp[0]}" factor="{disp[1]!r}"/>'
    return f"    <Unit name={quoteattr(name)}>{inner}</Unit>"


def _display(v) -> str:
    """The display unit of a variable ("" if none)."""
    d = DISPLAY_UNITS.get(v["unit"])
    return d[0] if d and v["name"] not in NO_DISPLAY else ""


def _bound_attrs(v) -> str:
    """``min``/``max`` of a parameter from :data:`fieldahrs.bounds.BOUNDS` ("" if it has none)."""
    b = _bounds().get(v["name"])
    if b is None or v["kind"] not in ("FIX", "TUN"):
        return ""
    if v["type"] == "R":
        return f' min="{float(b.min)!r}" max="{float(b.max)!r}"'
    return f' min="{int(b.min)}" max="{int(b.max)}"'


def _bounds():
    from ..bounds import BOUNDS
    return BOUNDS


def package_version() -> str:
    """The version of the fieldahrs package this builder belongs to."""
    from .. import __version__
    return __version__


def generation_time() -> str:
    """The model description's generationDateAndTime: ``$SOURCE_DATE_EPOCH`` when set (a
    reproducible build), else now; UTC, ISO 8601."""
    import datetime
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    t = (datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc) if epoch
         else datetime.datetime.now(datetime.timezone.utc))
    return t.strftime("%Y-%m-%dT%H:%M:%SZ")


def _type_definitions(fmi: int, indent: str = "  ") -> str:
    rows = [f"{indent}<TypeDefinitions>"]
    for var, (name, desc, items) in ENUMERATIONS.items():
        its = "\n".join(f'{indent}    {"  " if fmi == 2 else ""}<Item name="{METHOD_NAMES[i]}" value="{i}" '
                        f'description={quoteattr(d)}/>' for i, d in items.items())
        if fmi == 2:
            rows += [f"{indent}  <SimpleType name=\"{name}\" description={quoteattr(desc)}>",
                     f"{indent}    <Enumeration>", its, f"{indent}    </Enumeration>", f"{indent}  </SimpleType>"]
        else:
            rows += [f"{indent}  <EnumerationType name=\"{name}\" description={quoteattr(desc)}>", its,
                     f"{indent}  </EnumerationType>"]
    rows.append(f"{indent}</TypeDefinitions>")
    return "\n".join(rows)


def model_description(fmi: int) -> str:
    """The modelDescription.xml of the FMI ``fmi`` (2 or 3) FMU, from :func:`variables`, the units
    (:data:`UNIT_DEFINITIONS`, display units deg and deg/s), the Enumeration of ``method``, the parameter
    bounds (:mod:`fieldahrs.bounds`) and the method table."""
    vs = variables()
    outs = [v for v in vs if v["kind"] == "OUT"]
    units = "\n".join(_unit_xml(u) for u in _units(vs))
    cats = "\n".join(f'    <Category name="{c}" description="{d}"/>' for c, d in (
        ("logStatusError", "errors: refused parameters, states and calls"),
        ("logStatusWarning", "the start of each fault, rejection or degradation episode, with its time"),
        ("logEvents", "the end of each logged episode; samples and episodes per kind at terminate")))
    tool = f"fieldahrs {package_version()} (fieldahrs.fmu.native_fmu)"
    header = (f'description={quoteattr(description())} author="fieldahrs" version="{package_version()}"\n'
              f'  generationTool="{tool}" generationDateAndTime="{generation_time()}"\n'
              f'  variableNamingConvention="structured"')

    def common(rows, vendor=""):       # the same in both versions
        return (f"  <UnitDefinitions>\n{units}\n  </UnitDefinitions>\n{_type_definitions(fmi)}\n"
                f"  <LogCategories>\n{cats}\n  </LogCategories>\n"
                f'  <DefaultExperiment startTime="0.0" stopTime="60.0" stepSize="0.01"/>\n{vendor}'
                f"  <ModelVariables>\n" + "\n".join(rows) + "\n  </ModelVariables>")

    rows = []
    if fmi == 2:
        for v in vs:
            a = (f'name={quoteattr(v["name"])} valueReference="{v["vr"]}" description={quoteattr(v["description"])} '
                 f'causality="{_KINDS[v["kind"]]}"')
            t = {"R": "Real", "I": "Integer", "B": "Boolean"}[v["type"]]
            extra = ""
            if v["name"] in ENUMERATIONS:
                t = "Enumeration"
                extra = f' declaredType="{ENUMERATIONS[v["name"]][0]}"'
            if v["unit"] and t == "Real":
                extra += f' unit={quoteattr(v["unit"])}'
                if _display(v):
                    extra += f' displayUnit="{_display(v)}"'
            extra += _bound_attrs(v)
            if v["kind"] == "OUT":
                a += f' variability="{"continuous" if t == "Real" else "discrete"}" initial="calculated"'
                inner = f"<{t}{extra}/>"
            elif v["kind"] == "IN":
                a += f' variability="{"continuous" if t == "Real" else "discrete"}"'
                inner = f'<{t} start="{_start(v, 2)}"{extra}/>'
            else:
                a += f' variability="{"fixed" if v["kind"] == "FIX" else "tunable"}" initial="exact"'
                inner = f'<{t} start="{_start(v, 2)}"{extra}/>'
            rows.append(f"    <ScalarVariable {a}>\n      {inner}\n    </ScalarVariable>")
        index = {v["name"]: i + 1 for i, v in enumerate(vs)}
        # the outputs change only in doStep: at a communication point (and in Initialization
        # Mode) they depend on no input directly, so no importer sees a direct feedthrough
        unknowns = "\n".join(f'      <Unknown index="{index[v["name"]]}" dependencies=""/>' for v in outs)
        files = "\n".join(f'        <File name="{f}"/>' for f in UNITS[2])
        vendor = f'  <VendorAnnotations>\n    <Tool name="fieldahrs">\n{_methods_xml("      ")}\n    </Tool>\n  </VendorAnnotations>\n'
        return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{MODEL}" guid="{guid()}"
  {header} numberOfEventIndicators="0">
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
                f'variability="continuous" description="simulation time" unit="s"/>')
    for v in vs:
        t = {"R": "Float64", "I": "Int32", "B": "Boolean"}[v["type"]]
        a = (f'name={quoteattr(v["name"])} valueReference="{v["vr"]}" description={quoteattr(v["description"])} '
             f'causality="{_KINDS[v["kind"]]}"')
        if v["name"] in ENUMERATIONS:        # an Enumeration: the Int64 API
            t = "Enumeration"
            a += f' declaredType="{ENUMERATIONS[v["name"]][0]}"'
        if v["kind"] == "OUT":
            a += f' variability="{"continuous" if t == "Float64" else "discrete"}" initial="calculated"'
        elif v["kind"] == "IN":
            a += f' variability="{"continuous" if t == "Float64" else "discrete"}" start="{_start(v, 3)}"'
        else:
            a += (f' variability="{"fixed" if v["kind"] == "FIX" else "tunable"}" initial="exact" '
                  f'start="{_start(v, 3)}"')
        if v["unit"] and t == "Float64":
            a += f' unit={quoteattr(v["unit"])}'
            if _display(v):
                a += f' displayUnit="{_display(v)}"'
        a += _bound_attrs(v)
        rows.append(f"    <{t} {a}/>")
    outputs = "\n".join(f'    <Output valueReference="{v["vr"]}" dependencies=""/>' for v in outs)
    initial = "\n".join(f'    <InitialUnknown valueReference="{v["vr"]}" dependencies=""/>' for v in outs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{MODEL}" instantiationToken="{guid()}"
  {header}>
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


#: what the sources must be compiled with (FMI 3.0 buildDescription.xml's compilerOptions): the
#: floats' flags of :data:`CFLAGS` (no FMA contraction, libm's sin and cos as called)
COMPILER_OPTIONS = " ".join(f for f in CFLAGS if f not in ("-fPIC", "-fvisibility=hidden", "-DFA_COMPACT"))


def build_description() -> str:
    files = "\n".join(f'      <SourceFile name="{f}"/>' for f in UNITS[3])
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{MODEL}" description="the floats of the Python reference need the compilerOptions (no fused multiply-add); no libm needed">
    <SourceFileSet language="C99" compilerOptions="{COMPILER_OPTIONS}">
{files}
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""


def bounds_header() -> str:
    """``fa_bounds.h``: the parameter bounds of :mod:`fieldahrs.bounds` as the X-macro
    ``FA_BOUNDS(X)``, ``X(name, min, max)`` (values.c refuses a value outside them)."""
    rows = [f"    X({n}, {float(b.min)!r}, {float(b.max)!r})" for n, b in _bounds().items()]
    body = " \\\n".join(rows)
    return ("/* fa_bounds.h - generated by fieldahrs.fmu.native_fmu from fieldahrs/bounds.py (the table of\n"
            " * parameter bounds, and why each): do not edit.  X(name, min, max), closed intervals. */\n"
            "#ifndef FA_BOUNDS_H\n#define FA_BOUNDS_H\n#define FA_BOUNDS(X) \\\n" + body + "\n#endif\n")


def terminals_xml() -> str:
    """``terminalsAndIcons/terminalsAndIcons.xml`` (FMI 3.0): the icon and the terminals of
    :data:`TERMINALS`, an IMU terminal in (gyro, acc, mag) and an attitude terminal out."""
    out = []
    for name, (desc, kind, members) in TERMINALS.items():
        out.append(f'    <Terminal name="{name}" matchingRule="bus" terminalKind="{kind}" '
                   f'description={quoteattr(desc)}>')
        for m in members:
            if isinstance(m, tuple):
                sub, names = m
                out.append(f'      <Terminal name="{sub}" matchingRule="plug" terminalKind="{kind}.{sub}">')
                out += [f'        <TerminalMemberVariable variableName="{n}" memberName="{n.split("_")[1]}" '
                        f'variableKind="signal"/>' for n in names]
                out.append("      </Terminal>")
            else:
                out.append(f'      <TerminalMemberVariable variableName="{m}" memberName="{m}" variableKind="signal"/>')
        out.append("    </Terminal>")
    body = "\n".join(out)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiTerminalsAndIcons fmiVersion="3.0">
  <GraphicalRepresentation>
    <CoordinateSystem x1="-100" y1="-100" x2="100" y2="100" suggestedScalingFactorTo_mm="0.1"/>
    <Icon x1="-100" y1="-100" x2="100" y2="100"/>
  </GraphicalRepresentation>
  <Terminals>
{body}
  </Terminals>
</fmiTerminalsAndIcons>
"""


def icon_png(size: int = 96) -> bytes:
    """The FMU's icon, an attitude indicator (sky over ground, the horizon rolled 15 deg, the
    vehicle's symbol), as an RGBA PNG of ``size`` x ``size`` pixels, drawn here (no image library)."""
    import struct
    import zlib
    c, r = (size - 1) / 2.0, size * 0.46
    cr, sr = math.cos(math.radians(15.0)), math.sin(math.radians(15.0))
    sky, ground, ring, mark = (70, 140, 220, 255), (150, 95, 45, 255), (40, 40, 40, 255), (255, 200, 0, 255)
    rows = []
    for y in range(size):
        row = bytearray([0])                                  # filter type 0 for every row
        for x in range(size):
            dx, dy = x - c, y - c
            d = math.hypot(dx, dy)
            if d > r:
                px = (0, 0, 0, 0)
            elif d > r - size * 0.05:
                px = ring
            elif abs(dy) < size * 0.025 and size * 0.08 < abs(dx) < size * 0.28 or math.hypot(dx, dy) < size * 0.03:
                px = mark                                     # the vehicle's symbol: wings and centre
            else:
                px = sky if dx * sr + dy * cr < 0.0 else ground
            row += bytes(px)
        rows.append(bytes(row))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", size, size, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"".join(rows), 9)) + chunk(b"IEND", b""))


def _inline(text: str) -> str:
    """Markdown's inline code, bold and links of ``text`` as HTML (the rest escaped)."""
    from html import escape
    out, parts = [], re.split(r"(`[^`]*`)", text)
    for p in parts:
        if p.startswith("`") and p.endswith("`") and len(p) > 1:
            out.append(f"<code>{escape(p[1:-1], quote=False)}</code>")
            continue
        p = escape(p, quote=False)
        p = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", p)
        p = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", lambda m: f'<a href="{escape(m.group(2))}">{m.group(1)}</a>', p)
        out.append(p)
    return "".join(out)


def markdown_html(text: str, title: str) -> str:
    """A small markdown -> HTML: headings, paragraphs, ``-`` and ``1.`` lists (continued by indented
    lines), pipe tables, fenced code and the inline forms of :func:`_inline`: what the FMU's
    README uses, for ``documentation/index.html``."""
    from html import escape
    lines, html, i = text.splitlines(), [], 0
    item = re.compile(r"^(\s*)(- |\d+\. )(.*)$")
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
        elif line.startswith("```"):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            html.append("<pre><code>" + escape("\n".join(lines[i + 1:j]), quote=False) + "</code></pre>")
            i = j + 1
        elif re.match(r"#{1,6} ", line):
            n = len(line) - len(line.lstrip("#"))
            html.append(f"<h{n}>{_inline(line[n:].strip())}</h{n}>")
            i += 1
        elif line.startswith("|"):
            rows = []
            while i < len(lines) and lines[i].startswith("|"):
                rows.append([cell.strip() for cell in lines[i].strip().strip("|").split("|")])
                i += 1
            body = [r for r in rows[1:] if not all(set(cell) <= set("-: ") for cell in r)]
            html.append("<table>\n<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in rows[0]) + "</tr>\n" +
                        "\n".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in body) +
                        "\n</table>")
        elif item.match(line):
            ordered = item.match(line).group(2) != "- "
            items = []
            while i < len(lines) and lines[i].strip():
                m = item.match(lines[i])
                if m:
                    items.append(m.group(3))
                else:                                         # a continuation of the item
                    items[-1] += " " + lines[i].strip()
                i += 1
            tag = "ol" if ordered else "ul"
            html.append(f"<{tag}>\n" + "\n".join(f"<li>{_inline(t)}</li>" for t in items) + f"\n</{tag}>")
        else:
            para = []
            while i < len(lines) and lines[i].strip() and not lines[i].startswith(("#", "|", "```")) \
                    and not item.match(lines[i]):
                para.append(lines[i].strip())
                i += 1
            html.append(f"<p>{_inline(' '.join(para))}</p>")
    style = ("body{font-family:sans-serif;max-width:60em;margin:auto;padding:1em;line-height:1.4}"
             "table{border-collapse:collapse}td,th{border:1px solid #999;padding:.2em .4em;vertical-align:top}"
             "code{background:#eee}")
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n<title>{escape(title)}</title>\n'
            f"<style>{style}</style>\n</head>\n<body>\n" + "\n".join(html) + "\n</body>\n</html>\n")


def documentation() -> str:
    """``documentation/index.html``: the model's README.md with the table of parameter bounds
    (:func:`fieldahrs.bounds.markdown_table`) appended."""
    from ..bounds import markdown_table
    text = (MODEL_DIR / "README.md").read_text()
    text += ("\n\n## Parameter bounds\n\nEvery Real and Integer parameter must lie in its closed interval "
             "(the model description's `min` and `max`; `fieldahrs.bounds`); a value outside is refused "
             "with an Error naming it.\n\n" + markdown_table() + "\n")
    return markdown_html(text, f"{MODEL} (fieldahrs {package_version()})")


def _sources(dest: pathlib.Path, fmi: int):
    """Write what a build needs into ``dest`` (the FMU's sources/): the kernel, the model, the glue,
    the generated ``fa_bounds.h`` and the FMI headers (fmpy's), which :func:`build` compiles with
    and then leaves out of the archive (:func:`_drop_headers`)."""
    dest.mkdir(parents=True)
    for f in sorted(KERNEL_DIR.iterdir()):
        # (not the library's images and BatchFM's lanes: fieldahrs_params.c builds FA_COMPACT;
        # the extension module's binding is in the python/ folder, which iterdir's files skip)
        if f.suffix in (".c", ".h") and f.name not in ("lanes.c", "image.c"):
            shutil.copy2(f, dest / f.name)
    for f in (*MODEL_UNITS, "model.h", f"fmi{fmi}.c"):
        shutil.copy2(MODEL_DIR / f, dest / f)
    (dest / "fa_bounds.h").write_text(bounds_header())
    hdr = _fmi_headers()
    for f in HEADERS[fmi]:
        shutil.copy2(hdr / f, dest / f)


def _drop_headers(dest: pathlib.Path, fmi: int):
    """The FMI headers out of ``dest`` once the binaries are built: an importer compiling sources/
    brings its own (fmpy compile does), and they are a tenth of the archive (9-10 kB)."""
    for f in HEADERS[fmi]:
        (dest / f).unlink()


def compile_binary(sources: pathlib.Path, out: pathlib.Path, fmi: int, cc: str = "cc", windows: bool = False):
    """Compile the FMU's shared library from its ``sources/`` folder into ``out``: each unit of
    :data:`UNITS` to an object (those of :data:`SIZE_UNITS` with -Os), then linked."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cflags, lflags = list(CFLAGS), ["-shared"]
    if windows:
        cflags = [c for c in cflags if c not in ("-fPIC", "-fvisibility=hidden")]
        lflags += ["-static-libgcc", "-s"]
    elif sys.platform.startswith("linux"):
        # -s: no symbol table beyond the dynamic one the host needs (119 -> ~80 kB with FMQ);
        # sections per function, the unused ones dropped by the linker (the one-unit kernel's
        # library-only functions: 211 -> 199 kB, 6 kB compressed; the code itself is unchanged)
        # no -lm: the kernel calls no libm function, and --no-undefined makes one that came back a
        # link error
        # no unwind tables: plain C that nothing unwinds through (.eh_frame, ~6 kB compressed)
        # no padding to align code and small functions called rather than inlined (~3.5 kB
        # compressed; the C host's median step within 3 %: CHANGELOG.md)
        cflags += ["-ffunction-sections", "-fdata-sections", "-fno-asynchronous-unwind-tables", "-fno-unwind-tables",
                   "-fno-inline-small-functions", "-falign-functions=1", "-falign-jumps=1", "-falign-loops=1",
                   "-falign-labels=1"]
        lflags += ["-Wl,--gc-sections", "-Wl,--no-undefined", "-s"]
    with tempfile.TemporaryDirectory() as tmp:
        objs = []
        for u in UNITS[fmi]:
            obj = str(pathlib.Path(tmp) / (pathlib.Path(u).stem + ".o"))
            opt = ["-Os"] if u in SIZE_UNITS else []
            subprocess.run([cc, *cflags, *opt, "-I", str(sources), "-c", "-o", obj, str(sources / u)], check=True,
                           capture_output=True, text=True)
            objs.append(obj)
        subprocess.run([cc, *cflags, *lflags, "-o", str(out), *objs], check=True, capture_output=True, text=True)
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
        (doc / "licenses").mkdir(parents=True)
        (doc / "index.html").write_text(documentation())
        (doc / "licenses" / "license.txt").write_text(LICENSE)
        if fmi == 2:
            (root / "model.png").write_bytes(icon_png())
        else:
            (root / "terminalsAndIcons").mkdir()
            (root / "terminalsAndIcons" / "icon.png").write_bytes(icon_png())
            (root / "terminalsAndIcons" / "terminalsAndIcons.xml").write_text(terminals_xml())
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
