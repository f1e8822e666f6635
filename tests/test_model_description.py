"""What an importer reads in the native estimator FMUs (FMI 2.0 and 3.0), from the built archives:
the model description (parsed by fmpy and as raw XML, valid against the standard's schemas) with
units carrying their SI BaseUnit, display units deg and deg/s, ``method`` an Enumeration (FMI 3.0:
through the Int64 API), ``dependencies=""`` on every output and initial unknown, the parameter
bounds of :mod:`fieldahrs.bounds` as ``min``/``max`` (and, generated from the same table, the
``fa_bounds.h`` of ``sources/``), ``generationTool`` with the package version and
``generationDateAndTime``; FMI 3.0's ``buildDescription.xml`` with ``compilerOptions`` and
``terminalsAndIcons/`` (an IMU terminal in, an attitude terminal out, the icon); the documentation
``documentation/index.html`` generated from the README, the licence, the icon ``model.png``; no FMI
headers in ``sources/``."""
import datetime
import math
import pathlib
import re
import struct
import xml.etree.ElementTree as ET
import zipfile
import zlib

import pytest

from fieldahrs.bounds import BOUNDS, check, markdown_table
from fieldahrs import registry
from fieldahrs.fmu import native_fmu

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _schema_dir():
    import fmpy
    return pathlib.Path(fmpy.__file__).parent / "schema"


def _read(path, name):
    with zipfile.ZipFile(path) as z:
        return z.read(name)


def _xml(path, name="modelDescription.xml"):
    return ET.fromstring(_read(path, name))


def _variables(root, fmi):
    """name -> (element of the variable, element carrying its type attributes, type tag)"""
    out = {}
    if fmi == 2:
        for sv in root.iter("ScalarVariable"):
            t = sv[0]
            out[sv.get("name")] = (sv, t, t.tag)
    else:
        for v in root.find("ModelVariables"):
            out[v.get("name")] = (v, v, v.tag)
    return out


def _validate(xml_bytes, xsd):
    from lxml import etree
    schema = etree.XMLSchema(file=str(xsd))
    doc = etree.fromstring(xml_bytes)
    assert schema.validate(doc), [str(e) for e in schema.error_log]


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def fmu(native, request):
    return request.param, native[request.param]


# ------------------------------------------------------------------ validity
def test_validate_fmu_and_the_schemas_are_clean(fmu):
    from fmpy.validation import validate_fmu
    fmi, path = fmu
    assert validate_fmu(str(path)) == []
    d = _schema_dir() / f"fmi{fmi}"
    _validate(_read(path, "modelDescription.xml"), d / f"fmi{fmi}ModelDescription.xsd")
    if fmi == 3:
        _validate(_read(path, "sources/buildDescription.xml"), d / "fmi3BuildDescription.xsd")
        _validate(_read(path, "terminalsAndIcons/terminalsAndIcons.xml"), d / "fmi3TerminalsAndIcons.xsd")


# ------------------------------------------------------------------ units
#: the SI dimension (kg, m, s, A, rad) and factor each unit must declare
SI = {"uT": ({"kg": 1, "A": -1, "s": -2}, 1e-6), "uT2": ({"kg": 2, "A": -2, "s": -4}, 1e-12),
      "uT2/s": ({"kg": 2, "A": -2, "s": -5}, 1e-12), "rad": ({"rad": 1}, 1.0), "rad/s": ({"rad": 1, "s": -1}, 1.0),
      "rad2": ({"rad": 2}, 1.0), "rad2/s": ({"rad": 2, "s": -1}, 1.0), "m/s2": ({"m": 1, "s": -2}, 1.0),
      "s": ({"s": 1}, 1.0), "1/s2": ({"s": -2}, 1.0)}


def test_every_unit_has_its_si_base_unit_and_angles_their_display_units(fmu):
    """Each unit used has a BaseUnit with the exponents and factor of SI (uT = T x 1e-6 = kg A-1
    s-2 x 1e-6); rad and rad/s offer the display units deg and deg/s (factor 180/pi), read the same
    by fmpy."""
    from fmpy import read_model_description
    fmi, path = fmu
    root = _xml(path)
    units = {u.get("name"): u for u in root.find("UnitDefinitions")}
    used = {t.get("unit") for _, t, _ in _variables(root, fmi).values() if t.get("unit")}
    assert used <= set(units) and set(SI) == set(units), (used, set(units))
    for name, (dims, factor) in SI.items():
        base = units[name].find("BaseUnit")
        assert base is not None, name
        got = {k: int(v) for k, v in base.attrib.items() if k != "factor"}
        assert got == dims, name
        assert float(base.get("factor", "1")) == factor, name
    for name, disp in (("rad", "deg"), ("rad/s", "deg/s")):
        d = units[name].findall("DisplayUnit")
        assert [x.get("name") for x in d] == [disp] and float(d[0].get("factor")) == 180.0 / math.pi
    md = read_model_description(str(path))
    fm = {u.name: u for u in md.unitDefinitions}
    assert fm["uT"].baseUnit.kg == 1 and fm["uT"].baseUnit.A == -1 and fm["uT"].baseUnit.s == -2
    assert fm["uT"].baseUnit.factor == 1e-6


def test_angles_and_rates_display_in_degrees(fmu):
    """Every input, output and parameter in rad shows in deg, in rad/s in deg/s, but for the gain
    necf_kp; no other variable has a display unit."""
    from fmpy import read_model_description
    fmi, path = fmu
    by = {v.name: v for v in read_model_description(str(path)).modelVariables}
    for n in ("gyro_x", "gyro_y", "gyro_z", "gyro_bias_x", "gyro_range", "gyro_bias_std0"):
        assert by[n].unit == "rad/s" and by[n].displayUnit == "deg/s", n
    for n in ("roll", "pitch", "yaw", "roll_std", "yaw_std", "init_yaw", "stale_angle"):
        assert by[n].unit == "rad" and by[n].displayUnit == "deg", n
    assert by["necf_kp"].unit == "rad/s" and by["necf_kp"].displayUnit is None
    assert all(v.displayUnit is None for v in by.values() if v.unit not in ("rad", "rad/s"))


# ------------------------------------------------------------------ method: an Enumeration
def test_method_is_an_enumeration_of_the_six_methods(fmu):
    fmi, path = fmu
    from fmpy import read_model_description
    root = _xml(path)
    tdef = root.find("TypeDefinitions")
    if fmi == 2:
        t = tdef.find("SimpleType[@name='Method']")
        items = t.find("Enumeration").findall("Item")
    else:
        t = tdef.find("EnumerationType[@name='Method']")
        items = t.findall("Item")
    assert {int(i.get("value")): i.get("name") for i in items} == native_fmu.METHOD_NAMES == {
        i: m.name for i, m in registry.METHODS.items()}
    assert {1: "FM", 2: "EKF", 3: "CF", 4: "NECF", 5: "SR", 6: "FMQ"}.items() <= native_fmu.METHOD_NAMES.items()
    assert all(i.get("description") for i in items)
    var, typed, tag = _variables(root, fmi)["method"]
    assert tag == "Enumeration" and typed.get("declaredType") == "Method" and typed.get("start") == "1"
    md = read_model_description(str(path))
    m = next(v for v in md.modelVariables if v.name == "method")
    assert m.type == "Enumeration" and m.declaredType.name == "Method" and m.variability == "fixed"


U = [0.01, -0.02, 0.03, 0.1, -0.2, -9.80665, 30.7198, -4.1355, 39.0659]       # a valid sample


class Fmi3:
    """One FMI 3.0 instance through fmpy's FMU3Slave, with its log."""

    def __init__(self, path, name):
        from fmpy import extract, read_model_description
        from fmpy.fmi3 import FMU3Slave
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def log(env, status, cat, msg):
            self.messages.append((int(status), msg.decode()))
        self._log = log
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=True, logMessage=log)

    def run(self, n):
        """ExitInitializationMode done by the caller; n steps of U: the outputs after each."""
        f, out = self.fmu, []
        ins = [self.vr[f"{s}_{a}"] for s in ("gyro", "acc", "mag") for a in "xyz"]
        outs = [self.vr[n] for n in ("roll", "pitch", "yaw", "gyro_bias_x", "gyro_bias_y", "gyro_bias_z")]
        for k in range(n):
            f.setFloat64(ins, U)
            f.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
            out.append(list(f.getFloat64(outs)))
        return out


def test_fmi3_method_goes_through_the_int64_api(native):
    """FMI 3.0: fmi3SetInt64 / fmi3GetInt64 set and read `method` (method 4, NECF, then runs: its
    gyro-bias state moves, where FM's outputs have none); an Int64 call on another variable is an
    Error naming it that sets nothing; an Int64 value that is no method is refused at
    ExitInitializationMode."""
    from fmpy.fmi1 import FMICallException
    runs = {}
    for m in (1, 4):
        a = Fmi3(native[3], f"m{m}")
        vr = a.vr["method"]
        try:
            a.fmu.setInt64([vr], [m])
            a.fmu.enterInitializationMode(startTime=0.0)
            assert a.fmu.getInt64([vr]) == [m]
            with pytest.raises(FMICallException) as e:
                a.fmu.setInt64([vr, a.vr["status"]], [9, 1])
            assert e.value.status == 3 and a.fmu.getInt64([vr]) == [m]           # nothing set
            assert any(s == 3 and "fmi3SetInt64: value reference" in t and "(status) is not an Enumeration" in t
                       for s, t in a.messages), a.messages
            a.fmu.exitInitializationMode()
            runs[m] = a.run(20)
            a.fmu.terminate()
        finally:
            a.fmu.freeInstance()
    assert any(x != 0 for row in runs[4] for x in row[3:]) and all(x == 0 for row in runs[1] for x in row[3:])
    c = Fmi3(native[3], "c")
    try:
        c.fmu.setInt64([c.vr["method"]], [2 ** 40 + 1])
        c.fmu.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException):
            c.fmu.exitInitializationMode()
        assert any("parameter method: must be one of" in t for _, t in c.messages), c.messages
    finally:
        c.fmu.freeInstance()


# ------------------------------------------------------------------ model structure
def test_outputs_and_initial_unknowns_depend_on_nothing(fmu):
    """Every output is listed in Outputs and InitialUnknowns with dependencies="" (present and
    empty: the outputs change only in doStep, no direct feedthrough from any input)."""
    from fmpy import read_model_description
    fmi, path = fmu
    root = _xml(path)
    ms = root.find("ModelStructure")
    outs = {n for n, (v, _, _) in _variables(root, fmi).items() if v.get("causality") == "output"}
    assert len(outs) == 17
    if fmi == 2:
        groups = [ms.find("Outputs").findall("Unknown"), ms.find("InitialUnknowns").findall("Unknown")]
    else:
        groups = [ms.findall("Output"), ms.findall("InitialUnknown")]
    for g in groups:
        assert len(g) == len(outs)
        assert all(u.get("dependencies") == "" for u in g), [u.attrib for u in g]
    md = read_model_description(str(path))
    assert {u.variable.name for u in md.outputs} == outs
    assert all(u.dependencies == [] for u in md.outputs + md.initialUnknowns)


# ------------------------------------------------------------------ bounds
#: every Real and Integer parameter (not the Booleans)
PARAMETERS = [v for v in native_fmu.variables() if v["kind"] in ("FIX", "TUN") and v["type"] in ("R", "I")]


def test_every_real_and_integer_parameter_has_a_bound_with_a_reason():
    assert [v["name"] for v in PARAMETERS] == list(BOUNDS)
    for v in PARAMETERS:
        b = BOUNDS[v["name"]]
        assert b.min < b.max and len(b.why) > 20 and "|" not in b.why, v["name"]
        assert b.min <= float(v["start"]) <= b.max, v["name"]          # the default is accepted
        if v["type"] == "I":
            assert b.min == int(b.min) and b.max == int(b.max)
    assert BOUNDS["stale_angle"].max < math.pi / 4                     # the detector's strict limit


def test_min_and_max_are_the_bounds(fmu):
    """Each parameter's min and max in the raw XML and as fmpy reads them are those of
    fieldahrs.bounds (exactly, as doubles); inputs and outputs declare none."""
    from fmpy import read_model_description
    fmi, path = fmu
    vs = _variables(_xml(path), fmi)
    for name, b in BOUNDS.items():
        _, t, _ = vs[name]
        assert float(t.get("min")) == b.min and float(t.get("max")) == b.max, name
    for name, (v, t, _) in vs.items():
        if v.get("causality") in ("input", "output", "independent"):
            assert t.get("min") is None and t.get("max") is None, name
    by = {v.name: v for v in read_model_description(str(path)).modelVariables}
    assert float(by["bias_std0"].max) == 1e4 and float(by["r_acc"].min) == 1e-10


def test_the_c_bounds_are_generated_from_the_same_table(fmu):
    """sources/fa_bounds.h is bounds_header(): one X(name, min, max) per bound, the doubles exact."""
    fmi, path = fmu
    text = _read(path, "sources/fa_bounds.h").decode()
    assert text == native_fmu.bounds_header()
    rows = re.findall(r"^    X\((\w+), ([^,]+), ([^)]+)\)", text, re.M)
    assert [(n, float(lo), float(hi)) for n, lo, hi in rows] == [(n, float(b.min), float(b.max))
                                                                 for n, b in BOUNDS.items()]


def test_python_check_agrees_with_the_bounds():
    assert check("r_acc", 4e-4) is None and check("no_such_parameter", 1e308) is None
    assert check("r_acc", 5e-324) == "must be in [1e-10, 1], got 5e-324"
    assert check("necf_kp", math.nan).startswith("must be a finite number")
    assert check("stale_angle", math.pi / 4) is not None and check("stale_angle", BOUNDS["stale_angle"].max) is None


# ------------------------------------------------------------------ header attributes, build description
def test_generation_tool_has_the_version_and_a_date(fmu):
    import fieldahrs
    from fmpy import read_model_description
    fmi, path = fmu
    root = _xml(path)
    assert root.get("generationTool").startswith(f"fieldahrs {fieldahrs.__version__} ")
    assert root.get("version") == fieldahrs.__version__
    t = datetime.datetime.strptime(root.get("generationDateAndTime"), "%Y-%m-%dT%H:%M:%SZ")
    assert t.year >= 2024
    assert read_model_description(str(path)).generationDateAndTime == root.get("generationDateAndTime")


def test_generation_time_follows_source_date_epoch(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    assert native_fmu.generation_time() == "2023-11-14T22:13:20Z"
    assert 'generationDateAndTime="2023-11-14T22:13:20Z"' in native_fmu.model_description(2)


def test_compiler_options_in_the_fmi3_build_description_only(native):
    """FMI 3.0: the SourceFileSet carries compilerOptions, the float flags the binary is built with
    (no FMA contraction), for a tool to read; FMI 2.0's schema has no such attribute: its
    SourceFiles list the units only."""
    bd = _xml(native[3], "sources/buildDescription.xml")
    sfs = bd.find("BuildConfiguration").find("SourceFileSet")
    opts = sfs.get("compilerOptions").split()
    assert opts == ["-O2", "-std=c99", "-ffp-contract=off", "-fno-fast-math"]
    assert set(opts) <= set(native_fmu.CFLAGS)
    assert [f.get("name") for f in sfs.findall("SourceFile")] == native_fmu.UNITS[3]
    assert "-ffp-contract" not in (bd.find("BuildConfiguration").get("description") or "")
    md2 = _xml(native[2])
    assert "compilerOptions" not in _read(native[2], "modelDescription.xml").decode()
    assert [f.get("name") for f in md2.find("CoSimulation").find("SourceFiles")] == native_fmu.UNITS[2]


def test_sources_hold_no_fmi_headers(fmu):
    """The FMI headers are the importer's (fmpy compile brings its own, tested by the rebuild in
    test_native_fmu): not shipped, a tenth of the archive saved."""
    fmi, path = fmu
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    assert not [n for n in names if re.match(r"sources/fmi[23].*\.h$", n)]
    assert "sources/fa_bounds.h" in names and f"sources/fmi{fmi}.c" in names


# ------------------------------------------------------------------ documentation, licence, icon
def test_documentation_is_html_from_the_readme_with_the_bounds(fmu):
    fmi, path = fmu
    html = _read(path, "documentation/index.html").decode()
    assert html.startswith("<!DOCTYPE html>") and html.rstrip().endswith("</html>")
    readme = (native_fmu.MODEL_DIR / "README.md").read_text()
    for h in re.findall(r"^#+ (.+)$", readme, re.M):                 # every heading of the README
        assert native_fmu._inline(h) in html, h
    assert "<table>" in html and "<h2>Parameter bounds</h2>" in html
    for name in BOUNDS:
        assert f"<td><code>{name}</code></td>" in html, name
    assert "<code>fieldahrs_params.c model.c methods.c values.c fmustate.c fmi2.c</code>" in html   # inline code, not markdown
    prose = re.sub(r"<code>.*?</code>", "", html)
    assert "**" not in prose and "```" not in prose and "<strong>Error</strong>" in html


def test_markdown_html_on_each_construct():
    md = ("# Title\n\nA *plain* paragraph with `a<b` and **bold**,\ncontinued.\n\n- one\n  more\n- two\n\n"
          "1. first\n2. second\n\n| a | b |\n|---|---|\n| `x` | y & z |\n\n```\ncode <here>\n```\n")
    html = native_fmu.markdown_html(md, "T")
    body = html[html.index("<body>") + 7:html.index("</body>")].strip().splitlines()
    assert body == ["<h1>Title</h1>",
                    "<p>A *plain* paragraph with <code>a&lt;b</code> and <strong>bold</strong>, continued.</p>",
                    "<ul>", "<li>one more</li>", "<li>two</li>", "</ul>",
                    "<ol>", "<li>first</li>", "<li>second</li>", "</ol>",
                    "<table>", "<tr><th>a</th><th>b</th></tr>", "<tr><td><code>x</code></td><td>y &amp; z</td></tr>",
                    "</table>", "<pre><code>code &lt;here&gt;</code></pre>"]
    assert "<title>T</title>" in html


def test_the_licence_is_the_projects(fmu):
    fmi, path = fmu
    text = _read(path, "documentation/licenses/license.txt").decode()
    assert "MIT License" in text and "THE SOFTWARE IS PROVIDED \"AS IS\"" in text
    assert re.search(r'^license = \{text = "MIT"\}', (ROOT / "pyproject.toml").read_text(), re.M)


def _png(data):
    """(width, height, colour type) of a PNG, every chunk's CRC checked and the image inflated."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    p, chunks = 8, []
    while p < len(data):
        n, tag = struct.unpack(">I4s", data[p:p + 8])
        body, crc = data[p + 8:p + 8 + n], struct.unpack(">I", data[p + 8 + n:p + 12 + n])[0]
        assert zlib.crc32(tag + body) & 0xFFFFFFFF == crc, tag
        chunks.append((tag, body))
        p += 12 + n
    assert [t for t, _ in chunks][0] == b"IHDR" and chunks[-1][0] == b"IEND"
    w, h, depth, colour = struct.unpack(">IIBB", chunks[0][1][:10])
    raw = zlib.decompress(b"".join(b for t, b in chunks if t == b"IDAT"))
    assert depth == 8 and len(raw) == h * (1 + 4 * w)
    return w, h, colour


def test_the_icon(fmu):
    """FMI 2.0: model.png at the root; FMI 3.0: terminalsAndIcons/icon.png; a valid RGBA PNG."""
    fmi, path = fmu
    name = "model.png" if fmi == 2 else "terminalsAndIcons/icon.png"
    assert _png(_read(path, name)) == (96, 96, 6)


def test_fmi3_terminals_name_the_imu_inputs_and_the_attitude_outputs(native):
    """terminalsAndIcons.xml: an IMU terminal whose gyro, acc and mag sub-terminals hold the
    inputs x, y, z, and an attitude terminal of the Euler angles and the quaternion, outputs; every
    member an existing variable of that causality; the icon's extent declared."""
    root = _xml(native[3], "terminalsAndIcons/terminalsAndIcons.xml")
    caus = {n: v.get("causality") for n, (v, _, _) in _variables(_xml(native[3]), 3).items()}
    terms = {t.get("name"): t for t in root.find("Terminals")}
    assert set(terms) == {"imu", "attitude"}
    imu = terms["imu"]
    subs = {t.get("name"): t for t in imu.findall("Terminal")}
    assert set(subs) == {"gyro", "acc", "mag"}
    for s, t in subs.items():
        members = [(m.get("memberName"), m.get("variableName")) for m in t.findall("TerminalMemberVariable")]
        assert members == [(a, f"{s}_{a}") for a in "xyz"]
        assert all(caus[v] == "input" for _, v in members)
    att = [m.get("variableName") for m in terms["attitude"].findall("TerminalMemberVariable")]
    assert att == ["roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z"] and all(caus[v] == "output" for v in att)
    assert all(m.get("variableKind") == "signal" for m in root.iter("TerminalMemberVariable"))
    assert root.find("GraphicalRepresentation/Icon") is not None


def test_docs_carry_the_bounds_table():
    """docs/fmu.md shows the table of fieldahrs.bounds as it is (regenerate it with
    fieldahrs.bounds.markdown_table() after a change)."""
    assert markdown_table() in (ROOT / "docs" / "fmu.md").read_text()


def test_the_bounds_module_examples():
    import doctest
    import fieldahrs.bounds
    res = doctest.testmod(fieldahrs.bounds)
    assert res.attempted >= 4 and res.failed == 0
