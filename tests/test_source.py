"""Every source file compiles without warnings (e.g. an invalid escape in a docstring's maths)."""
import pathlib
import warnings

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILES = sorted(ROOT.glob("fmu_src/**/*.py")) + [ROOT / "build_fmu.py"] + sorted(ROOT.glob("examples/*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_compiles_cleanly(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compile(path.read_text(), str(path), "exec")


def test_the_estimators_import_nothing_but_numpy():
    """The core (`import fieldahrs` and a run of every estimator, interpreted, as without the C
    kernel) loads none of the extras' packages, so `pip install
    fieldahrs` with numpy alone is enough for it."""
    import os
    import subprocess
    import sys
    code = ("import sys, numpy as np, fieldahrs as fa\n"
            "from fieldahrs.sim.synthetic import tumbling\n"
            "m = tumbling(duration=1.0)\n"
            "[fa.run(c(bias_compensation=True), m.gyro, m.acc, m.mag, m.dt) for c in fa.METHODS.values()]\n"
            "bad = [k for k in ('scipy', 'matplotlib', 'fmpy', 'pythonfmu', 'control', 'dask', 'distributed',"
            " 'pygeomag', 'numba', 'llvmlite') if k in sys.modules]\n"
            "print(','.join(bad))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "FIELDAHRS_NATIVE": "0"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"the core imported {out.stdout.strip()}"


def test_numba_is_no_dependency():
    """numba is in no dependency list (nor any extra) and nothing imports it."""
    import pathlib
    import re
    root = pathlib.Path(__file__).resolve().parents[1]
    assert "numba" not in (root / "pyproject.toml").read_text().lower()
    for path in (root / "fmu_src").rglob("*.py"):
        assert not re.search(r"^\s*(import|from)\s+numba", path.read_text(), re.M), path


#: each layer may import, at import time, only the layers before it
LAYERS = ["", "sim", "fmu", "studies"]


def _import_time_statements(body):
    """The statements of ``body`` that run when the module is imported: those of the module and
    of its ``if`` / ``try`` / ``with`` / loop / class blocks, not of functions, nor of an
    ``if __name__ == "__main__":`` block."""
    import ast
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        if isinstance(node, ast.If) and "__main__" in ast.unparse(node.test):
            yield from _import_time_statements(node.orelse)
            continue
        yield node
        for field in ("body", "orelse", "finalbody"):
            yield from _import_time_statements(getattr(node, field, []))
        for handler in getattr(node, "handlers", []):
            yield from _import_time_statements(handler.body)


def test_each_layer_imports_only_the_layers_before_it_at_import_time():
    """Import-time imports (:func:`_import_time_statements`), in every module: the core (flat
    ``fieldahrs``) none of the subpackages, ``sim`` not ``fmu`` nor ``studies``, ``fmu`` not
    ``studies`` (imports inside functions are free)."""
    import ast
    pkg = ROOT / "fmu_src" / "fieldahrs"
    for path in sorted(pkg.rglob("*.py")):
        rel = path.relative_to(pkg)
        layer = rel.parts[0] if len(rel.parts) > 1 else ""
        allowed = LAYERS[:LAYERS.index(layer) + 1]
        package = ["fieldahrs"] + ([layer] if layer else [])
        for node in _import_time_statements(ast.parse(path.read_text()).body):
            if isinstance(node, ast.ImportFrom):
                mod = node.module or ""
                name = ".".join(package[:len(package) - node.level + 1] + [mod]) if node.level else mod
                names = [name] + [f"{name}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for n in names:
                parts = n.split(".")
                if parts[0] == "fieldahrs" and len(parts) > 1 and parts[1] in LAYERS[1:]:
                    assert parts[1] in allowed, f"{rel} imports {n} at import time"


def test_the_moved_modules_have_no_flat_names():
    """A module of ``sim``, ``fmu`` or ``studies`` is reached by its full name only: its old flat
    name is no attribute of ``fieldahrs`` and no module (no redirect, no re-exporting module)."""
    import importlib.util
    import subprocess
    import sys
    pkg = ROOT / "fmu_src" / "fieldahrs"
    moved = sorted({p.stem for sub in LAYERS[1:] for p in (pkg / sub).glob("*.py") if p.stem != "__init__"})
    assert {"sensors", "cosim", "fmubench", "bench", "soak"} <= set(moved)
    assert not [m for m in moved if (pkg / f"{m}.py").exists()]
    assert not [m for m in moved if importlib.util.find_spec(f"fieldahrs.{m}") is not None]
    code = ("import fieldahrs\n"
            f"print(','.join(m for m in {moved!r} if hasattr(fieldahrs, m)))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "", r.stdout + r.stderr


#: the flat modules of ``fieldahrs`` that are not the core: the package's namespace (its lazy
#: names resolve to the subpackages) and the command line
NOT_CORE = {"__init__", "__main__", "cli"}
#: the subpackages the core must not import, at import time or later
OUTER = ("sim", "fmu", "studies")


def _imports_anywhere(tree, moved):
    """``(line, module)`` of every import in a core module's ``tree`` (every node, functions
    included): ``import``/``from ... import``, absolute or relative to ``fieldahrs``,
    ``importlib.import_module``/``__import__`` of a string, and ``fieldahrs.<name>`` on the package
    imported as a name; the package's lazy old names (``moved``, e.g. ``synthetic``) resolved to
    the modules they load.  A relative import above ``fieldahrs`` gives ``"..<module>"``, a dynamic
    import of anything but a string ``"<not a string>"``."""
    import ast

    def resolved(name):
        parts = name.split(".")
        if parts[0] == "fieldahrs" and len(parts) > 1 and parts[1] in moved:
            parts[1:2] = moved[parts[1]].split(".")
        return ".".join(parts)

    def relative(level, module):
        if level > 1:            # a core module is fieldahrs.<name>: one dot is the package
            return "." * level + (module or "")
        return "fieldahrs" + (f".{module}" if module else "")

    package_names = set()        # the names the package itself is bound to (import fieldahrs as fa)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                found.append((node.lineno, a.name))
                if a.name == "fieldahrs" or (a.asname is None and a.name.startswith("fieldahrs.")):
                    package_names.add(a.asname or "fieldahrs")
        elif isinstance(node, ast.ImportFrom):
            base = relative(node.level, node.module) if node.level else node.module
            found.append((node.lineno, base))
            if base == "fieldahrs":          # from fieldahrs import sim / from . import synthetic
                found += [(node.lineno, f"{base}.{a.name}") for a in node.names]
        elif isinstance(node, ast.Call):
            f = node.func
            if (f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None) in (
                    "import_module", "__import__"):
                arg = node.args[0] if node.args else None
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    name = arg.value
                    dots = len(name) - len(name.lstrip("."))
                    found.append((node.lineno, relative(dots, name[dots:]) if dots else name))
                else:
                    found.append((node.lineno, "<not a string>"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in package_names:
            found.append((node.lineno, f"fieldahrs.{node.attr}"))
    return [(line, resolved(name)) for line, name in found]


def test_the_core_imports_no_subpackage_anywhere():
    """No core module (the flat ``fieldahrs`` modules but :data:`NOT_CORE`) imports
    ``fieldahrs.sim``, ``fieldahrs.fmu`` or ``fieldahrs.studies``, not even inside a function nor
    through ``importlib`` or the package's lazy old names: the core runs without them.  Every
    offending import is listed with its module and line."""
    import ast
    import fieldahrs
    moved = vars(fieldahrs).get("_MOVED", {})
    pkg = ROOT / "fmu_src" / "fieldahrs"
    core = [p for p in sorted(pkg.glob("*.py")) if p.stem not in NOT_CORE]
    assert {"base", "fm", "fmq", "native", "magbias"} <= {p.stem for p in core}
    bad = []
    for path in core:
        for line, name in _imports_anywhere(ast.parse(path.read_text(), str(path)), moved):
            parts = name.split(".")
            if name.startswith(".") or name == "<not a string>" or (
                    parts[0] == "fieldahrs" and len(parts) > 1 and parts[1] in OUTER):
                why = " (relative, above fieldahrs)" if name.startswith(".") else ""
                bad.append(f"fieldahrs/{path.name}:{line} imports {name}{why}")
    assert not bad, "the core imports a subpackage:\n" + "\n".join(bad)
