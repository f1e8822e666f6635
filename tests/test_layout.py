"""The kernels' flat vectors are laid out in one list (``fmu_src/native/fieldahrs_layout.h``):
fieldahrs.layout's reading of it is what the C compiler makes of it (offsets, block bounds, the
vectors' sizes, the structs' members), the blocks tile their vectors, and the Python modules take
their offsets from it rather than writing integers of their own."""
import ast
import pathlib
import re
import subprocess

import pytest

from fieldahrs import layout

ROOT = pathlib.Path(__file__).resolve().parents[1]
KERNEL = ROOT / "fmu_src" / "native"
PKG = ROOT / "fmu_src" / "fieldahrs"

from _fmu_helpers import CC  # noqa: E402


def _c_program():
    """A C program printing, for every name the Python side reads, ``name value`` as the kernel's
    header defines it; the structs' members by offsetof."""
    out = ['#include <stdio.h>', '#include <stddef.h>', '#include "fieldahrs_kernel.h"',
           'int main(void)', '{']
    for name in layout.OFFSETS:
        out.append(f'    printf("{name} %d\\n", (int){name});')
    for b in layout.BLOCKS.values():
        for k in ("BASE", "SIZE", "END"):
            out.append(f'    printf("FA_{b.name}_{k} %d\\n", (int)FA_{b.name}_{k});')
        out.append(f'    printf("sizeof {b.type} %d\\n", (int)(sizeof({b.type}) / sizeof(double)));')
        for name, (_, _, _, field, _) in b.slots.items():
            out.append(f'    printf("offsetof {b.type}.{field} %d\\n", '
                       f'(int)(offsetof({b.type}, {field}) / sizeof(double)));')
    for size in layout.SIZES:
        out.append(f'    printf("{size} %d\\n", (int){size});')
    for name in layout.CONSTANTS:
        out.append(f'    printf("{name} %d\\n", (int){name});')
    out += ["    return 0;", "}"]
    return "\n".join(out) + "\n"


def _expected():
    want = dict(layout.OFFSETS)
    for b in layout.BLOCKS.values():
        want[f"FA_{b.name}_BASE"], want[f"FA_{b.name}_SIZE"], want[f"FA_{b.name}_END"] = b.base, b.size, b.end
        want[f"sizeof {b.type}"] = b.size
        for off, _, _, field, _ in b.slots.values():
            want[f"offsetof {b.type}.{field}"] = off - b.base
    want.update(layout.SIZES)
    want.update(layout.CONSTANTS)
    return want


def test_the_c_header_gives_the_python_layout(tmp_path):
    """Compiled (C99, pedantic, warnings as errors), the header's offsets, block bounds, vector
    sizes and struct members are the numbers fieldahrs.layout reads from the same list."""
    if CC is None:
        pytest.skip("no C compiler")
    src = tmp_path / "layout.c"
    src.write_text(_c_program())
    exe = tmp_path / "layout"
    subprocess.run([CC, "-std=c99", "-pedantic", "-Wall", "-Werror", "-I", str(KERNEL), "-o", str(exe), str(src)],
                   check=True, capture_output=True, text=True)
    got = {}
    for line in subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.splitlines():
        key, value = line.rsplit(" ", 1)
        got[key] = int(value)
    assert got == _expected()


def test_a_padded_struct_does_not_compile(tmp_path):
    """The header's check: a block whose struct is not its doubles end to end stops the build."""
    if CC is None:
        pytest.skip("no C compiler")
    orig = (KERNEL / "fieldahrs_kernel.h").read_text()
    # each array member a double longer than its slot: the struct no longer overlays the vector
    hdr = orig.replace("#define FA__MEMBER_V(p, N, n, f, d) double f[n];",
                       "#define FA__MEMBER_V(p, N, n, f, d) double f[(n) + 1];")
    assert hdr != orig, "the member macro is not where the test expects it"
    (tmp_path / "fieldahrs_kernel.h").write_text(hdr)
    (tmp_path / "t.c").write_text('#include "fieldahrs_kernel.h"\nint main(void) { return 0; }\n')
    out = subprocess.run([CC, "-std=c99", "-I", str(tmp_path), "-I", str(KERNEL), "-c", "-o", str(tmp_path / "t.o"),
                          str(tmp_path / "t.c")], capture_output=True, text=True)
    assert out.returncode != 0 and "unpadded" in out.stderr, out.stderr[-2000:]


def test_the_blocks_tile_their_vectors():
    """Each vector is its blocks end to end from 0: each slot starts where the one before ends, each
    block where its ``after`` ends (no gap, no overlap), and every state vector but FMQ's keeps the
    initialised flag where the front-end reads it."""
    for b in layout.BLOCKS.values():
        k = b.base
        for name, (off, n, prefix, field, _) in b.slots.items():
            assert off == k and n >= 1, (b.name, name)
            assert field == name.lower(), (b.name, name, field)
            assert "VEC" not in (prefix, name) and "ONE" not in (prefix, name)
            k += n
        assert b.end == k and b.size == b.end - b.base
        assert b.base == (0 if b.after == "NONE" else layout.BLOCKS[b.after].end)
    # each vector: its blocks from its last back to the one at 0, end to end, their sizes its size;
    # every block in some vector
    seen = set()
    for size, last in layout._VECTORS:
        path = [layout.BLOCKS[last]]
        while path[-1].after != "NONE":
            path.append(layout.BLOCKS[path[-1].after])
        path.reverse()
        assert path[0].base == 0 and all(a.end == c.base for a, c in zip(path, path[1:])), size
        assert sum(p.size for p in path) == layout.SIZES[size]
        seen.update(p.name for p in path)
    assert seen == set(layout.BLOCKS)
    # the names the C header makes are unique across blocks
    names = [f"FA_{s[2]}_{n}" for b in layout.BLOCKS.values() for n, s in b.slots.items()]
    assert len(names) == len(set(names))
    for b in ("FM_STATE", "CF_STATE", "NECF_STATE"):
        assert layout.BLOCKS[b].INIT == layout.FM_STATE.INIT
    assert layout.SIZES["BIAS_STATE_SIZE"] == layout.PLAUSIBLE_STATE.end
    assert layout.STALE_STATE.base == layout.BIAS_OWN.end


def test_a_bad_list_is_refused_with_its_line(tmp_path):
    """A list line out of form names its line; a block following one not listed before it, a quote in a
    description, a list defined twice and a list line cut off from its list are refused."""
    text = (KERNEL / "fieldahrs_layout.h").read_text()
    bad = tmp_path / "a.h"
    bad.write_text(text.replace('ONE(FM, HAS_LAST, has_last,', 'ONE(FM, HAS_LAST has_last,', 1))
    with pytest.raises(RuntimeError, match=r"fieldahrs_layout.h:\d+: not a slot line"):
        layout.read(bad)
    bad.write_text(text.replace("BLOCK(STALE_STATE, BIAS_OWN,", "BLOCK(STALE_STATE, GUARD_STATE,", 1))
    with pytest.raises(RuntimeError, match="follows GUARD_STATE"):
        layout.read(bad)
    bad.write_text(text.replace('ONE(FM, HAS_LAST, has_last, "', 'ONE(FM, HAS_LAST, has_last, "a", "', 1))
    with pytest.raises(RuntimeError, match=r"fieldahrs_layout.h:\d+: not a slot line"):
        layout.read(bad)                                  # a quote in a description
    k = text.index("#define FA_LAYOUT_CF_PARAM")
    bad.write_text(text + "\n" + text[k:text.index("\n\n", k)] + "\n")
    with pytest.raises(RuntimeError, match="FA_LAYOUT_CF_PARAM defined twice"):
        layout.read(bad)                                  # C would keep the second alone
    k = text.rindex("\\\n", 0, text.index("ONE(FM, HAS_LAST"))
    bad.write_text(text[:k] + text[k + 1:])                  # the line before it without its backslash
    with pytest.raises(RuntimeError, match="a list line outside a list"):
        layout.read(bad)                                  # a list cut short: its tail not dropped


# ------------------------------------------------------------------ no offsets of their own
#: the modules whose vectors the list lays out
MODULES = ["front", "magbias", "guard", "plausible", "stale", "fmq", "magcal", "rest", "cf", "necf", "euler", "fm",
           "native"]
#: module-level names that are integers but no offsets
NOT_OFFSETS = {"MAX_LAG", "LANE_BLOCK", "KERNEL_VERSION", "PLAUSIBLE_SAMPLES", "MAG_DELAY_MAX", "_IMAGE_METHOD",
               "_METHOD_ID", "STALE_TIME"}


def _int_assignments(tree):
    """(line, name) of every module- or class-level assignment of an integer literal, or of a
    tuple / generator of them, or of a name plus an integer (BASE + 3), to an upper-case name."""
    def literal(v):
        if isinstance(v, ast.Constant) and type(v.value) is int:
            return True
        if isinstance(v, (ast.Tuple, ast.List)):
            return any(literal(e) for e in v.elts)
        if isinstance(v, ast.GeneratorExp):
            return any(literal(g.iter) for g in v.generators)
        if isinstance(v, ast.BinOp) and isinstance(v.op, (ast.Add, ast.Sub, ast.Mult)):
            return literal(v.left) or literal(v.right)
        if isinstance(v, ast.Dict):
            return any(literal(e) for e in v.values)
        return False

    found = []
    level = list(tree.body) + [s for c in tree.body if isinstance(c, ast.ClassDef) for s in c.body]
    for node in level:
        if isinstance(node, ast.Assign) and literal(node.value):
            for t in node.targets:
                for n in (t.elts if isinstance(t, ast.Tuple) else [t]):
                    if isinstance(n, ast.Name) and n.id.lstrip("_").isupper() and n.id not in NOT_OFFSETS:
                        found.append((node.lineno, n.id))
    return found


@pytest.mark.parametrize("module", MODULES)
def test_the_modules_write_no_offsets(module):
    """No offset, base or size of a flat vector is an integer written in the module (``_PP, _INIT
    = 3, 9``, ``STALE_BASE = 41``, ``_LG = (STALE_BASE + k for k in (0, 3))``, ``_FN2 = _HIST +
    3 * _HCAP``): each comes from fieldahrs.layout."""
    path = PKG / f"{module}.py"
    bad = _int_assignments(ast.parse(path.read_text(), str(path)))
    assert not bad, f"{module}.py writes offsets of its own: " + ", ".join(f"{n} (line {k})" for k, n in bad)


def test_the_scan_sees_the_old_offsets():
    """The scan above is not blind: it finds the forms the modules used to write."""
    old = ("_PP, _INIT, _HAS_LAST = 3, 9, 10\nFM_STATE_SIZE = 57\n"
           "_LG, _LA = (STALE_BASE + k for k in (0, 3))\n_FN2 = _HIST + 3 * _HCAP\n"
           "METHOD_SIZES = {'cf': (11, 31)}\n_MGN = GUARD_PARAM_BASE\n")
    found = {n for _, n in _int_assignments(ast.parse(old))}
    assert {"_PP", "_INIT", "_HAS_LAST", "FM_STATE_SIZE", "_LG", "_LA", "_FN2", "METHOD_SIZES"} <= found
    assert "_MGN" not in found


def test_the_installed_list_is_the_kernels():
    """fieldahrs.layout reads the kernel's list (a source checkout), or a byte-identical copy."""
    assert pathlib.Path(layout.FILE).read_bytes() == (KERNEL / "fieldahrs_layout.h").read_bytes()
    assert re.search(r"#include \"fieldahrs_layout.h\"", (KERNEL / "fieldahrs_kernel.h").read_text())


def test_the_fmu_sources_carry_the_list(tmp_path):
    """The native FMU's sources/ (which an importer compiles) hold the list the kernel includes."""
    pytest.importorskip("fmpy")
    from fieldahrs.fmu import native_fmu
    native_fmu._sources(tmp_path / "sources", 2)
    for name in ("fieldahrs_layout.h", "fieldahrs_methods.h"):
        assert (tmp_path / "sources" / name).read_bytes() == (KERNEL / name).read_bytes()
