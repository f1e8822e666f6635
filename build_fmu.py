"""Build the project's FMUs into models/: the estimator (native C), and the pythonfmu sensor model.

    python build_fmu.py [--dest models] [--model native|UUVSensors ...] [--no-native]
                        [--if-stale] [--write-references]

``AttitudeEstimator.fmu`` (FMI 2.0) and ``AttitudeEstimator_fmi3.fmu`` (FMI 3.0) are the
estimator: the model of ``fmu_src/AttitudeEstimatorNative/`` over the C kernel, compiled with the
system C compiler (:mod:`fieldahrs.fmu.native_fmu`), no Python inside; a ``win64`` binary too where
``x86_64-w64-mingw32-gcc`` is installed.  Without a C compiler they are skipped with a message.
They run the six methods registered in the table of ``methods.c``
(:func:`fieldahrs.fmu.native_fmu.registered_methods`).

``UUVSensors.fmu`` (the simulation model) is a pythonfmu FMU.

Also writes ``models/UUVSystem.ssp``: the two-FMU system (UUVSensors -> the estimator,
name-to-name connections, the estimator's ``status`` among its output connectors) as an SSP 1.0 package,
the standard way to hand it to another tool; the estimator in it is the native
``AttitudeEstimator.fmu``.

Every FMU and the SSP is written to a temporary file in ``dest`` and moved into place with
``os.replace`` (a reader never sees half a file), and carries in its ZIP comment the SHA-256 of
every input that went into it (:func:`inputs_hash`: its sources, the packed modules, this file,
``native_fmu.py``, the compilers' identity).  :func:`ensure` (``--if-stale``, the main job, the
tests' fixture) rebuilds only what is missing or whose inputs changed; a plain ``python
build_fmu.py`` rebuilds everything, as before.

Each pythonfmu model lives in ``fmu_src/<Model>/`` (slave class ``<Model>.py`` and its README.md,
which goes into the FMU's documentation folder as ``index.md`` and, converted, ``index.html``).  Each pythonfmu FMU's resources carry the
``fieldahrs`` modules its slave runs (:func:`packed_modules`: the core modules and
:mod:`fieldahrs.sim` modules it imports, transitively, the C kernel's shared object when built in
place, and :mod:`fieldahrs.fmu.fmi`, its slave's base class; nothing of :mod:`fieldahrs.studies`
nor the rest of :mod:`fieldahrs.fmu`), together with ``requirements.txt`` (the Python packages it
needs; install them on another machine with ``pythonfmu deploy -f models/<Model>.fmu``).
"""
from __future__ import annotations

import argparse
import contextlib
import hashlib
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import zipfile

ROOT = pathlib.Path(__file__).resolve().parent
SRC = ROOT / "fmu_src"
#: the pythonfmu FMUs
MODELS = ("UUVSensors",)
#: the native estimator FMUs: name (the key in the tests' ``fmus`` fixture) -> FMI version
NATIVE = {"AttitudeEstimator": 2, "AttitudeEstimator_fmi3": 3}
#: the system package written by :func:`write_ssp`
SYSTEM = "UUVSystem"
#: the cross compiler of the win64 binary (looked up on the PATH, as :mod:`fieldahrs.fmu.native_fmu` does)
MINGW = "x86_64-w64-mingw32-gcc"
#: where each model's reference.csv (and input.csv) lives: one folder per model
REFERENCE_DIR = {"AttitudeEstimator": "AttitudeEstimatorNative", "UUVSensors": "UUVSensors"}

#: what the packed core imports at run time: numpy alone (scipy only for the scenario "csv",
#: whose splines need it; the FMU then says so)
REQUIREMENTS = """numpy>=2.1.3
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
    :data:`NOT_PACKED` except :data:`SLAVE_BASE` (an import of one there would sit in a function the
    FMU never calls); the C kernel's lists that :data:`LISTS`' modules read at import, with the
    method modules the method list names; plus the C kernel's compiled extension when it is built
    in place."""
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
        if name in LISTS:
            # the C kernel's list the module reads at import (next to it in the FMU: the first
            # place it looks), and for the method list the method modules it imports by name
            lst = src / "native" / LISTS[name]
            files.add(lst)
            if name == "fieldahrs.registry":
                todo.extend(f"fieldahrs.{m.module}" for m in _native_registry().read(lst).values())
    files.update(p for p in (src / "fieldahrs").iterdir() if p.suffix in (".so", ".pyd"))
    return sorted(files)


#: the modules that read a list of the C kernel at import, and the list
LISTS = {"fieldahrs.layout": "fieldahrs_layout.h", "fieldahrs.registry": "fieldahrs_methods.h"}


def _native_registry():
    """fieldahrs.registry (its ``read``), from :data:`SRC`."""
    if str(SRC) not in sys.path:
        sys.path.insert(0, str(SRC))
    from fieldahrs import registry
    return registry


def build(model: str, dest=ROOT / "models", src=SRC) -> pathlib.Path:
    """Build ``models/<model>.fmu``; returns its path."""
    from pythonfmu import FmuBuilder
    folder = src / model
    script = folder / f"{model}.py"
    if not script.exists():
        raise FileNotFoundError(f"no slave script {script}")
    dest = pathlib.Path(dest)
    digest = inputs_hash(model, src=src)          # before the build: a source edited meanwhile reads stale
    with tempfile.TemporaryDirectory(prefix="fieldahrs_build_") as tmp, _staging(dest) as stage:
        tmp = pathlib.Path(tmp)
        core = tmp / "fieldahrs"
        for f in packed_modules(script, src):
            to = core / f.name if f.suffix == ".h" else tmp / f.relative_to(src)   # a list beside its reader
            to.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, to)
        req = tmp / "requirements.txt"
        req.write_text(REQUIREMENTS)
        doc = tmp / "documentation"
        doc.mkdir()
        for f in folder.glob("*.md"):
            shutil.copy2(f, doc / ("index.md" if f.name == "README.md" else f.name))
        if (folder / "README.md").exists():      # FMI's entry point, beside the markdown
            (doc / "index.html").write_text(_native().markdown_html((folder / "README.md").read_text(),
                                                                     f"{model} (fieldahrs)"))
        if str(src) not in sys.path:
            sys.path.insert(0, str(src))   # the slave imports fieldahrs while its description is built
        out = FmuBuilder.build_FMU(script, dest=stage, project_files=[core, req], documentation_folder=doc,
                                   canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                   canHandleVariableCommunicationStepSize=True, needsExecutionTool=True)
        return _place(pathlib.Path(out), dest, digest)


def _native():
    if str(SRC) not in sys.path:
        sys.path.insert(0, str(SRC))
    from fieldahrs.fmu import native_fmu
    return native_fmu


def _no_cc(log):
    log("skipped the native FMUs (" + ", ".join(f"{n}.fmu" for n in NATIVE) + "): no C compiler found "
        "(set CC or install cc/gcc)")


def build_native_one(name: str, dest=ROOT / "models") -> pathlib.Path:
    """Build the native estimator FMU ``name`` (a key of :data:`NATIVE`) into ``dest``; returns its path."""
    nf = _native()
    dest = pathlib.Path(dest)
    digest = inputs_hash(name)
    with _staging(dest) as stage:
        return _place(nf.build(stage, NATIVE[name]), dest, digest)


def build_native(dest=ROOT / "models", log=print) -> "dict[str, pathlib.Path]":
    """Build the native estimator FMUs (:data:`NATIVE`) into ``dest``; returns name -> path, empty
    (after a message through ``log``) when no C compiler is found.  Logs whether the win64 binary
    was built (:func:`win64_note`)."""
    if _native().find_cc() is None:
        _no_cc(log)
        return {}
    paths = {name: build_native_one(name, dest) for name in NATIVE}
    log(win64_note(paths.values()))
    return paths


def has_win64(fmu) -> bool:
    """Whether the FMU file holds a Windows binary (``binaries/win64/`` or ``binaries/x86_64-windows/``)."""
    with zipfile.ZipFile(fmu) as z:
        return any(n.startswith(("binaries/win64/", "binaries/x86_64-windows/")) for n in z.namelist())


def win64_note(paths) -> str:
    """One line: whether the native FMUs ``paths`` hold a win64 binary and, if not, why."""
    paths = list(paths)
    if paths and all(has_win64(p) for p in paths):
        return f"win64: built ({MINGW})"
    if shutil.which(MINGW) is None:
        return f"win64: not built ({MINGW} not found; apt-get install mingw-w64)"
    return f"win64: not built (not in {', '.join(_show(p) for p in paths if not has_win64(p))})"


# ------------------------------------------------------------------ staleness
#: the ZIP comment that carries an FMU's (or the SSP's) inputs hash
STAMP = b"fieldahrs-inputs-sha256:"


def _tool(cmd) -> str:
    """A compiler's identity: the command, the file it resolves to and its ``--version`` output
    ("absent" when it is not on the PATH)."""
    if not cmd:
        return "absent"
    argv = cmd.split()
    path = shutil.which(argv[0])
    if path is None:
        return f"{cmd}: absent"
    try:
        r = subprocess.run(argv + ["--version"], capture_output=True, text=True, timeout=60)
        version = r.stdout.strip()
    except (OSError, subprocess.SubprocessError) as e:
        version = f"no version ({e})"
    return f"{cmd}: {os.path.realpath(path)}: {version}"


def inputs_hash(name: str, dest=ROOT / "models", src=SRC) -> str:
    """SHA-256 (hex) of every input that goes into ``name``: a pythonfmu model of :data:`MODELS`
    (its slave script, README, the packed modules of :func:`packed_modules` with the C kernel's
    extension, this file, ``native_fmu.py`` (which converts the README to HTML), the pythonfmu and
    Python versions), a native FMU of :data:`NATIVE` (the C
    sources of ``fmu_src/native`` and ``fmu_src/AttitudeEstimatorNative`` with its README, the FMI
    headers, this file, ``native_fmu.py``, the parameter bounds ``fieldahrs/bounds.py``, the method
    registry ``fieldahrs/registry.py`` (the Enumeration's items), the FMI
    version, the C compiler's and mingw's identity)
    or :data:`SYSTEM` (the bytes of the two FMUs of ``dest`` it packs, this file, ``cosim.py``).
    Each file counts by its name and content, never its mtime."""
    parts = [("build_fmu.py", pathlib.Path(__file__).read_bytes())]
    if name in MODELS:
        import pythonfmu
        folder = pathlib.Path(src) / name
        script = folder / f"{name}.py"
        files = [script, *sorted(folder.glob("*.md")), *packed_modules(script, src)]
        parts += [(f.relative_to(src).as_posix(), f.read_bytes()) for f in files]
        parts.append(("native_fmu.py", pathlib.Path(_native().__file__).read_bytes()))   # its markdown_html
        parts.append(("tools", f"pythonfmu {pythonfmu.__version__}, python {sys.version_info[0]}.{sys.version_info[1]}"
                      .encode()))
    elif name in NATIVE:
        nf = _native()
        files = sorted(f for f in nf.KERNEL_DIR.iterdir() if f.suffix in (".c", ".h"))
        files += sorted(f for f in nf.MODEL_DIR.iterdir() if f.suffix in (".c", ".h", ".md"))
        parts += [(f"{f.parent.name}/{f.name}", f.read_bytes()) for f in files]
        hdr = nf._fmi_headers()
        parts += [(f"fmi/{h}", (hdr / h).read_bytes()) for h in nf.HEADERS[NATIVE[name]]]
        parts += [("native_fmu.py", pathlib.Path(nf.__file__).read_bytes()),
                  ("bounds.py", (pathlib.Path(nf.__file__).parents[1] / "bounds.py").read_bytes()),
                  ("registry.py", (pathlib.Path(nf.__file__).parents[1] / "registry.py").read_bytes()),
                  ("fmi", str(NATIVE[name]).encode()),
                  ("cc", _tool(nf.find_cc()).encode()), ("mingw", _tool(MINGW).encode())]
    elif name == SYSTEM:
        from fieldahrs.fmu import cosim
        parts += [(f, (pathlib.Path(dest) / f).read_bytes()) for f in ("UUVSensors.fmu", cosim.NATIVE_ESTIMATOR)]
        parts.append(("cosim.py", pathlib.Path(cosim.__file__).read_bytes()))
    else:
        raise ValueError(f"unknown model {name!r}: one of {', '.join(MODELS + tuple(NATIVE) + (SYSTEM,))}")
    h = hashlib.sha256()
    for label, data in parts:
        h.update(label.encode() + b"\0" + hashlib.sha256(data).digest())
    return h.hexdigest()


def stamp(path) -> "str | None":
    """The inputs hash an FMU or SSP written here carries (None: missing, unreadable or unstamped)."""
    try:
        with zipfile.ZipFile(path) as z:
            comment = z.comment
    except (OSError, zipfile.BadZipFile):
        return None
    return comment[len(STAMP):].decode(errors="replace") if comment.startswith(STAMP) else None


@contextlib.contextmanager
def _staging(dest: pathlib.Path):
    """A temporary folder inside ``dest`` (same file system, so that :func:`_place` is atomic)."""
    dest.mkdir(parents=True, exist_ok=True)
    stage = pathlib.Path(tempfile.mkdtemp(prefix=".build-", dir=dest))
    try:
        yield stage
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _place(built: pathlib.Path, dest: pathlib.Path, digest: str) -> pathlib.Path:
    """Stamp ``built`` with ``digest`` and move it into ``dest`` in one step (os.replace)."""
    with zipfile.ZipFile(built, "a") as z:
        z.comment = STAMP + digest.encode()
    out = dest / built.name
    os.replace(built, out)
    return out


@contextlib.contextmanager
def _lock(dest: pathlib.Path):
    """Hold an exclusive lock on the folder ``dest`` itself (flock on its descriptor: no lock file
    left anywhere) so that sessions building into it take turns: the second one finds the first
    one's FMUs up to date instead of replacing them under its tests.  No lock where fcntl is
    missing (Windows)."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    dest.mkdir(parents=True, exist_ok=True)
    fd = os.open(dest, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)                    # releases the lock


def _show(path) -> str:
    """``path`` relative to the working directory when it is under it (as a user typed it)."""
    path = pathlib.Path(path)
    try:
        return str(path.resolve().relative_to(pathlib.Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _built(log, path) -> pathlib.Path:
    log(f"built {_show(path)}")
    return path


def ensure(dest=ROOT / "models", log=print, models=None) -> "dict[str, pathlib.Path]":
    """Build into ``dest`` each FMU and the SSP that is missing or stale, keep the others.

    Stale: the inputs hash stamped in the file (:func:`stamp`) differs from :func:`inputs_hash`
    now (a changed source byte, packed module, builder, compiler), so a checkout that only
    changes mtimes rebuilds nothing.  Logs one line per file, ``up to date: models/X.fmu`` or
    ``built models/X.fmu``, and for the native FMUs whether they hold a win64 binary
    (:func:`win64_note`).  Sessions building into the same ``dest`` at once take turns.

    Parameters
    ----------
    dest : path
        The models folder.
    log : callable
        Receives each line.
    models : iterable of str, optional
        What to consider, of :data:`MODELS`, the keys of :data:`NATIVE` and :data:`SYSTEM`
        (default: all).  The SSP is written only where both FMUs it packs exist.

    Returns
    -------
    dict
        name -> path of each FMU there (without a C compiler, the native ones only where already
        built, kept as they are), and ``"ssp"`` -> the SSP's path when it was considered and
        written.
    """
    dest = pathlib.Path(dest)
    known = MODELS + tuple(NATIVE) + (SYSTEM,)
    chosen = known if models is None else tuple(models)
    unknown = [m for m in chosen if m not in known]
    if unknown:
        raise ValueError(f"unknown model(s) {', '.join(unknown)}: choose from {', '.join(known)}")
    paths = {}

    def fresh(name, file):
        out = dest / file
        if out.exists() and stamp(out) == inputs_hash(name, dest):
            log(f"up to date: {_show(out)}")
            return out
        return None

    with _lock(dest):
        for m in (m for m in MODELS if m in chosen):
            paths[m] = fresh(m, f"{m}.fmu") or _built(log, build(m, dest))
        native = [n for n in NATIVE if n in chosen]
        if native:
            if _native().find_cc() is None:        # nothing to check them with: keep what is there
                _no_cc(log)
                for n in native:
                    if (dest / f"{n}.fmu").exists():
                        paths[n] = dest / f"{n}.fmu"
                        log(f"kept {_show(paths[n])} (not checked against its sources without a C compiler)")
            else:
                for n in native:
                    paths[n] = fresh(n, f"{n}.fmu") or _built(log, build_native_one(n, dest))
                log(win64_note(paths[n] for n in native))
        if SYSTEM in chosen and all((dest / f).exists() for f in ("UUVSensors.fmu", "AttitudeEstimator.fmu")):
            paths["ssp"] = fresh(SYSTEM, f"{SYSTEM}.ssp") or _built(log, write_ssp(dest))
    return paths


SSD_NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"')


def write_ssp(dest=ROOT / "models", name=SYSTEM, estimator_params=None) -> pathlib.Path:
    """Package the built FMUs and their connections as ``<dest>/<name>.ssp`` (stamped with
    :func:`inputs_hash` of :data:`SYSTEM`).

    The estimator is the native ``AttitudeEstimator.fmu`` of ``dest``
    (:func:`fieldahrs.fmu.cosim.estimator_fmu`); its ``status`` is an output connector of the
    estimator element.  Every connection names both its elements: a connection to the system's own
    connector (no ``endElement``) is valid SSP, but libcosim refuses it."""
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

    conns = "\n      ".join(f'<ssd:Connection startElement="sensors" startConnector="{n}" '
                             f'endElement="estimator" endConnector="{n}"/>' for n in CONNECTED)
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NS} version="1.0" name="{name}">
  <ssd:System name="{name}" description="UUVSensors feeding AttitudeEstimator (fieldahrs)">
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
    digest = inputs_hash(SYSTEM, dest)
    with _staging(dest) as stage:
        out = stage / f"{name}.ssp"
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd", ssd)
            for f in ("UUVSensors.fmu", est):
                z.write(dest / f, f"resources/{f}")
        return _place(out, dest, digest)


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


def fmpy_replay(fmu_path) -> "list[dict]":
    """The estimator's reference run: ``fmpy.simulate_fmu`` replaying the checked-in ``input.csv``
    (FMI 2.0 or 3.0 FMU, its start values, 0.01 s output interval), what any FMI tool can do with
    the two files alone; the rows after time 0, every Real output as a float.  fmpy's
    communication points are k x 0.01 and its steps their differences (not exactly 0.01), and it
    interpolates input.csv at those points: the floats are those of that run, bit for bit (the same
    for both FMI versions), up to 1e-11 from a run with steps of exactly 0.01 s."""
    import numpy as np
    from fmpy import read_model_description, simulate_fmu
    md = read_model_description(str(fmu_path))
    outs = [v.name for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]
    inp = np.genfromtxt(SRC / REFERENCE_DIR["AttitudeEstimator"] / "input.csv", delimiter=",", names=True)
    h = 0.01
    res = simulate_fmu(str(fmu_path), input=inp, output=outs, stop_time=REFERENCE_STEPS * h, output_interval=h)
    return [{"time": float(r["time"]), **{n: float(r[n]) for n in outs}} for r in res[1:]]


def reference_run(model: str, fmu_path) -> "list[dict]":
    """Outputs of a fixed run of the built FMU (the content of the model folder's ``reference.csv``):
    the estimator's is :func:`fmpy_replay`, UUVSensors' 200 steps of the co-simulation driver."""
    if model == "AttitudeEstimator":
        return fmpy_replay(fmu_path)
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
    if model == "AttitudeEstimator" and not (folder / "input.csv").exists():
        # the input is checked in: it is made once, not again (its simulated samples depend on
        # numpy's build in the last bits, the reference must not)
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
        for r in rows:                  # repr: the shortest string that reads back as the same double
            w.writerow({k: repr(float(v)) for k, v in r.items()})
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dest", default=str(ROOT / "models"))
    p.add_argument("--model", action="append", choices=MODELS + ("native",),
                   help="model to build (default: all; native: the estimator FMUs, C)")
    p.add_argument("--no-native", action="store_true",
                   help="do not build the native (C) estimator FMUs " + ", ".join(f"{n}.fmu" for n in NATIVE))
    p.add_argument("--if-stale", action="store_true",
                   help="build only what is missing or whose inputs changed (content hash of the sources, "
                        "packed modules, builders and compilers; what the main job and the tests do); "
                        "default: rebuild everything")
    p.add_argument("--write-references", action="store_true",
                   help="rewrite the reference.csv of UUVSensors and of the estimator (fmu_src/AttitudeEstimatorNative/, "
                        "fmpy replaying its input.csv on the native AttitudeEstimator.fmu) from the built FMUs "
                        "(checked-in references); with --model, only those models' (native: the estimator's)")
    args = p.parse_args(argv)
    chosen = args.model or MODELS + ("native",)
    dest = pathlib.Path(args.dest)
    native = "native" in chosen and not args.no_native
    if args.if_stale:
        ensure(dest, models=[m for m in chosen if m in MODELS] + (list(NATIVE) if native else []) + [SYSTEM])
    else:
        with _lock(dest):
            for m in chosen:
                if m in MODELS:
                    _built(print, build(m, dest))
            if native:
                if _native().find_cc() is None:
                    _no_cc(print)
                else:
                    print(win64_note([_built(print, build_native_one(n, dest)) for n in NATIVE]))
            if (dest / "UUVSensors.fmu").exists() and (dest / "AttitudeEstimator.fmu").exists():
                _built(print, write_ssp(dest))
    if args.write_references:
        for m in ("UUVSensors", "AttitudeEstimator"):
            if args.model and ("native" if m == "AttitudeEstimator" else m) not in args.model:
                continue
            if (dest / f"{m}.fmu").exists():
                print(f"wrote {write_reference(m, args.dest)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
