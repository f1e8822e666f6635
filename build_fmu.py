"""Build the project's FMUs into models/: the estimator (native C), and the pythonfmu sensor model.

    python build_fmu.py [--dest models] [--model native|UUVSensors ...] [--no-native]
                        [--write-references]

``AttitudeEstimator.fmu`` (FMI 2.0) and ``AttitudeEstimator_fmi3.fmu`` (FMI 3.0) are the
estimator: the model of ``fmu_src/AttitudeEstimatorNative/`` over the C kernel, compiled with the
system C compiler (:mod:`fieldahrs.fmu.native_fmu`), no Python inside; a ``win64`` binary too where
``x86_64-w64-mingw32-gcc`` is installed.  Without a C compiler they are skipped with a message.
They run the six methods registered in the table of ``model.c``
(:func:`fieldahrs.fmu.native_fmu.registered_methods`).

``UUVSensors.fmu`` (the simulation model) is a pythonfmu FMU.

Also writes ``models/UUVSystem.ssp``: the two-FMU system (UUVSensors -> the estimator,
name-to-name connections, the estimator's ``status`` to a system output) as an SSP 1.0 package,
the standard way to hand it to another tool; the estimator in it is the native
``AttitudeEstimator.fmu``.

Each pythonfmu model lives in ``fmu_src/<Model>/`` (slave class ``<Model>.py`` and its README.md,
which goes into the FMU's documentation folder).  Each pythonfmu FMU's resources carry the
``fieldahrs`` modules its slave runs (:func:`packed_modules`: the core modules and
:mod:`fieldahrs.sim` modules it imports, transitively, the C kernel's shared object when built in
place, and :mod:`fieldahrs.fmu.fmi`, its slave's base class; nothing of :mod:`fieldahrs.studies`
nor the rest of :mod:`fieldahrs.fmu`), together with ``requirements.txt`` (the Python packages it
needs; install them on another machine with ``pythonfmu deploy -f models/<Model>.fmu``).
"""
from __future__ import annotations

import argparse
import pathlib
import shutil
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent
SRC = ROOT / "fmu_src"
#: the pythonfmu FMUs
MODELS = ("UUVSensors",)
#: the native estimator FMUs: name (the key in the tests' ``fmus`` fixture) -> FMI version
NATIVE = {"AttitudeEstimator": 2, "AttitudeEstimator_fmi3": 3}
#: where each model's reference.csv (and input.csv) lives: one folder per model
REFERENCE_DIR = {"AttitudeEstimator": "AttitudeEstimatorNative", "UUVSensors": "UUVSensors"}

#: what the packed core imports at run time
REQUIREMENTS = """numpy>=1.24
scipy>=1.10
pygeomag>=1.1
"""


#: the subpackages whose modules a pythonfmu FMU never runs (tools around the FMUs), but for the
#: slave base class
NOT_PACKED = ("fieldahrs.studies", "fieldahrs.fmu")
SLAVE_BASE = "fieldahrs.fmu.fmi"


def _imports(path: pathlib.Path, module: str) -> "set[str]":
    """The ``fieldahrs`` modules that ``path`` (module ``module``) imports anywhere in it (module level
    and inside functions), absolute names; a ``from X import name`` yields ``X.name`` too, kept
    when it is a module."""
    import ast
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module
            found.add(name)
            found.update(f"{name}.{a.name}" for a in node.names)
    return {n for n in found if n == "fieldahrs" or n.startswith("fieldahrs.")}


def packed_modules(script, src=SRC) -> "list[pathlib.Path]":
    """The files of ``src/fieldahrs`` that the slave ``script`` runs: every ``fieldahrs`` module it
    imports, transitively, with the ``__init__.py`` of their packages, but no module of
    :data:`NOT_PACKED` except :data:`SLAVE_BASE` (an import of one there sits in a function the FMU
    never calls, e.g. the C kernel's self-timing in :mod:`fieldahrs.native`); plus the C kernel's
    compiled extension when it is built in place."""
    src = pathlib.Path(src)

    def file_of(name):
        p = src.joinpath(*name.split("."))
        return p / "__init__.py" if p.is_dir() else p.with_suffix(".py")

    files, todo, seen = set(), ["fieldahrs"] + sorted(_imports(pathlib.Path(script), "__main__")), set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if name != SLAVE_BASE and any(name == s or name.startswith(s + ".") for s in NOT_PACKED):
            continue
        path = file_of(name)
        if not path.exists():          # a name imported from a module, not a module
            continue
        parts = name.split(".")
        files.update(file_of(".".join(parts[:i])) for i in range(1, len(parts)))   # its packages
        files.add(path)
        todo.extend(_imports(path, name))
    files.update(p for p in (src / "fieldahrs").iterdir() if p.suffix in (".so", ".pyd"))
    return sorted(files)


def build(model: str, dest=ROOT / "models", src=SRC) -> pathlib.Path:
    """Build ``models/<model>.fmu``; returns its path."""
    from pythonfmu import FmuBuilder
    folder = src / model
    script = folder / f"{model}.py"
    if not script.exists():
        raise FileNotFoundError(f"no slave script {script}")
    dest = pathlib.Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fieldahrs_build_") as tmp:
        tmp = pathlib.Path(tmp)
        core = tmp / "fieldahrs"
        for f in packed_modules(script, src):
            (tmp / f.relative_to(src)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, tmp / f.relative_to(src))
        req = tmp / "requirements.txt"
        req.write_text(REQUIREMENTS)
        doc = tmp / "documentation"
        doc.mkdir()
        for f in folder.glob("*.md"):
            shutil.copy2(f, doc / ("index.md" if f.name == "README.md" else f.name))
        if str(src) not in sys.path:
            sys.path.insert(0, str(src))   # the slave imports fieldahrs while its description is built
        out = FmuBuilder.build_FMU(script, dest=dest, project_files=[core, req], documentation_folder=doc,
                                   canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                   canHandleVariableCommunicationStepSize=True, needsExecutionTool=True)
    return pathlib.Path(out)


def build_native(dest=ROOT / "models", log=print) -> "dict[str, pathlib.Path]":
    """Build the native estimator FMUs (:data:`NATIVE`) into ``dest``; returns name -> path, empty
    (after a message through ``log``) when no C compiler is found."""
    if str(SRC) not in sys.path:
        sys.path.insert(0, str(SRC))
    from fieldahrs.fmu import native_fmu
    if native_fmu.find_cc() is None:
        log("skipped the native FMUs (" + ", ".join(f"{n}.fmu" for n in NATIVE) + "): no C compiler found "
            "(set CC or install cc/gcc)")
        return {}
    return {name: native_fmu.build(dest, fmi) for name, fmi in NATIVE.items()}


SSD_NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"')


def write_ssp(dest=ROOT / "models", name="UUVSystem", estimator_params=None) -> pathlib.Path:
    """Package the built FMUs and their connections as ``<dest>/<name>.ssp``.

    The estimator is the native ``AttitudeEstimator.fmu`` of ``dest``
    (:func:`fieldahrs.fmu.cosim.estimator_fmu`).  Its ``status`` output is connected to the
    system's ``status`` output connector."""
    import zipfile
    from xml.sax.saxutils import quoteattr
    sys.path.insert(0, str(SRC))
    from fieldahrs.fmu.cosim import CONNECTED, ESTIMATOR_OUTPUTS, SENSOR_OUTPUTS, estimator_fmu
    dest = pathlib.Path(dest)
    est = estimator_fmu(dest, estimator_params).name

    def connectors(ins, outs, status=False):
        rows = [f'<ssd:Connector name={quoteattr(n)} kind="input"><ssc:Real/></ssd:Connector>' for n in ins]
        rows += [f'<ssd:Connector name={quoteattr(n)} kind="output"><ssc:Real/></ssd:Connector>' for n in outs]
        if status:
            rows.append('<ssd:Connector name="status" kind="output"><ssc:Integer/></ssd:Connector>')
        return "\n          ".join(rows)

    conns = "\n      ".join([f'<ssd:Connection startElement="sensors" startConnector="{n}" '
                              f'endElement="estimator" endConnector="{n}"/>' for n in CONNECTED]
                             + ['<ssd:Connection startElement="estimator" startConnector="status" '
                                'endConnector="status"/>'])
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NS} version="1.0" name="{name}">
  <ssd:System name="{name}" description="UUVSensors feeding AttitudeEstimator (fieldahrs)">
    <ssd:Connectors>
      <ssd:Connector name="status" kind="output"><ssc:Integer/></ssd:Connector>
    </ssd:Connectors>
    <ssd:Elements>
      <ssd:Component name="sensors" type="application/x-fmu-sharedlibrary" source="resources/UUVSensors.fmu">
        <ssd:Connectors>
          {connectors((), SENSOR_OUTPUTS)}
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="estimator" type="application/x-fmu-sharedlibrary" source="resources/{est}">
        <ssd:Connectors>
          {connectors(CONNECTED, ESTIMATOR_OUTPUTS, status=True)}
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      {conns}
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"""
    out = dest / f"{name}.ssp"
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for f in ("UUVSensors.fmu", est):
            z.write(dest / f, f"resources/{f}")
    return out


#: reference runs checked by the tests: (model, parameters, inputs, steps)
REFERENCE_STEPS = 200


def reference_inputs(model: str):
    """The inputs of the reference run, ``input.csv`` in the model's folder (time, then the FMU's
    input names; the value at time t is set before the step from t), or None for a model without
    inputs.  Written by :func:`write_reference` so that any FMI tool can replay the run."""
    import csv
    path = SRC / REFERENCE_DIR[model] / "input.csv"
    if not path.exists():
        return None
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    return list(rows[0])[1:], [[float(r[n]) for n in list(rows[0])[1:]] for r in rows]


def _tumbling_inputs(steps, h):
    sys.path.insert(0, str(SRC))
    import numpy as np
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=steps * h, mag_bias=(6.0, -4.0, 9.0))
    return np.hstack([m.gyro, m.acc, m.mag]).tolist()


def reference_run(model: str, fmu_path) -> "list[dict]":
    """Outputs of a fixed run of the built FMU (the content of the model folder's ``reference.csv``)."""
    sys.path.insert(0, str(SRC))
    from fieldahrs.fmu.cosim import Fmu
    f = Fmu(fmu_path, "reference", {"scenario": "exp2_rectangle", "seed": 0} if model == "UUVSensors" else {})
    outs = [v.name for v in f.md.modelVariables if v.causality == "output" and v.type == "Real"]
    rows = []
    ins = reference_inputs(model)
    try:
        f.initialise()
        h = 0.01
        if ins is not None:
            names, inputs = ins
        for k in range(REFERENCE_STEPS):
            if ins is not None:
                f.fmu.setReal(f.vr(names), inputs[k])
            f.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            vals = f.fmu.getReal(f.vr(outs))
            rows.append({"time": (k + 1) * h, **dict(zip(outs, vals))})
    finally:
        f.close()
    return rows


def write_reference(model: str, dest=ROOT / "models") -> pathlib.Path:
    import csv
    folder = SRC / REFERENCE_DIR[model]
    if model == "AttitudeEstimator":
        from fieldahrs.fmu.cosim import CONNECTED
        h = 0.01
        with open(folder / "input.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(("time",) + CONNECTED)
            for k, u in enumerate(_tumbling_inputs(REFERENCE_STEPS, h)):
                w.writerow([repr(round(k * h, 10))] + [repr(v) for v in u])
    rows = reference_run(model, pathlib.Path(dest) / f"{model}.fmu")
    path = folder / "reference.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: repr(v) for k, v in r.items()})
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dest", default=str(ROOT / "models"))
    p.add_argument("--model", action="append", choices=MODELS + ("native",),
                   help="model to build (default: all; native: the estimator FMUs, C)")
    p.add_argument("--no-native", action="store_true",
                   help="do not build the native (C) estimator FMUs " + ", ".join(f"{n}.fmu" for n in NATIVE))
    p.add_argument("--write-references", action="store_true",
                   help="rewrite the reference.csv of UUVSensors and of the estimator (fmu_src/AttitudeEstimatorNative/, "
                        "from the native AttitudeEstimator.fmu) from the built FMUs (checked-in references)")
    args = p.parse_args(argv)
    chosen = args.model or MODELS + ("native",)
    for m in chosen:
        if m in MODELS:
            print(f"built {build(m, args.dest)}")
    if "native" in chosen and not args.no_native:
        for path in build_native(args.dest).values():
            print(f"built {path}")
    dest = pathlib.Path(args.dest)
    if (dest / "UUVSensors.fmu").exists() and (dest / "AttitudeEstimator.fmu").exists():
        print(f"built {write_ssp(args.dest)}")
    if args.write_references:
        for m in ("UUVSensors", "AttitudeEstimator"):
            if (dest / f"{m}.fmu").exists():
                print(f"wrote {write_reference(m, args.dest)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
