"""The native estimator FMUs need nothing from libm: rebuilt from their own ``sources/`` by
``fmpy compile`` (fmpy's CMake project and default flags; also -O0, gcc's -march=native
-ffp-contract=fast, and clang -march=native where installed), the binary names no libm symbol,
needs no libm.so, loads with RTLD_NOW into a host that has no libm, and gives the prebuilt FMU's
floats bit for bit for every method.  Where mingw-w64 and wine are installed, the win64 DLLs built
from the same sources import no maths from msvcrt and give the same floats under wine; where the
aarch64 cross compiler and qemu are, the aarch64 binary (FMA in its base ISA) gives them too."""
import os
import pathlib
import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from fieldahrs import registry

CC = shutil.which("cc") or shutil.which("gcc")
HERE = pathlib.Path(__file__).resolve().parent
MINGW = shutil.which("x86_64-w64-mingw32-gcc")
ARM = shutil.which("aarch64-linux-gnu-gcc")
WINE = shutil.which("wine64") or shutil.which("wine") or next(
    (p for p in ("/usr/lib/wine/wine64", "/usr/lib/wine/wine") if os.access(p, os.X_OK)), None)
STEPS = 500
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux") or CC is None,
                                reason="needs Linux and a C compiler (the native FMU's Linux binary)")

# the maths a C library exports (the fallback where libm's own list cannot be read)
MATHS = {"sin", "cos", "tan", "sincos", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "exp2",
         "expm1", "log", "log2", "log10", "log1p", "pow", "sqrt", "cbrt", "hypot", "fabs", "floor", "ceil", "trunc",
         "round", "lround", "rint", "nearbyint", "fmod", "remainder", "erf", "erfc", "lgamma", "tgamma", "ldexp",
         "frexp", "modf", "copysign", "fmin", "fmax", "fma", "scalbn"}

# an FMI 2.0 host for Linux (dlopen, linked without libm) and Windows (LoadLibrary, mingw-w64):
#   host LIB GUID STEPS INPUTS OUTPUT METHOD_VR METHOD IN_VR*9 K OUT_VR*K STATUS_VR
# reads STEPS x 9 doubles (gyro, acc, mag), sets the Integer parameter method, writes K + 1 doubles
# per step (the K Real outputs, the status) to OUTPUT
HOST = r"""
#include <stdio.h>
#include <stdlib.h>
#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif
typedef unsigned int vr_t;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t);
    void (*release)(void *);
    void (*finished)(void *, int);
    void *env;
} callbacks;
typedef void *(*inst_fn)(const char *, int, const char *, const char *, const callbacks *, int, int);
typedef int (*setup_fn)(void *, int, double, double, int, double);
typedef int (*mode_fn)(void *);
typedef int (*setr_fn)(void *, const vr_t *, size_t, const double *);
typedef int (*getr_fn)(void *, const vr_t *, size_t, double *);
typedef int (*seti_fn)(void *, const vr_t *, size_t, const int *);
typedef int (*geti_fn)(void *, const vr_t *, size_t, int *);
typedef int (*step_fn)(void *, double, double, int);
static void logger(void *e, const char *n, int s, const char *c, const char *m, ...)
{
    (void)e;
    (void)c;
    fprintf(stderr, "[%s %d] %s\n", n, s, m);
}
static void *lib;
static void *sym(const char *name)
{
#ifdef _WIN32
    void *f = (void *)GetProcAddress((HMODULE)lib, name);
#else
    void *f = dlsym(lib, name);
#endif
    if (!f) {
        fprintf(stderr, "no %s\n", name);
        exit(3);
    }
    return f;
}
int main(int argc, char **argv)
{
    int steps, k, i, nout, method, st;
    vr_t in[9], out[32], mvr, svr;
    double u[9], y[33];
    FILE *fi, *fo;
    callbacks cb = {logger, calloc, free, NULL, NULL};
    void *c;
    if (argc < 18) {
        fprintf(stderr, "usage: see test_libm_free.py\n");
        return 2;
    }
#ifdef _WIN32
    lib = (void *)LoadLibraryA(argv[1]);
    if (!lib) {
        fprintf(stderr, "LoadLibrary %s: error %lu\n", argv[1], (unsigned long)GetLastError());
        return 3;
    }
#else
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 3;
    }
#endif
    steps = atoi(argv[3]);
    mvr = (vr_t)atoi(argv[6]);
    method = atoi(argv[7]);
    for (i = 0; i < 9; i++)
        in[i] = (vr_t)atoi(argv[8 + i]);
    nout = atoi(argv[17]);
    if (nout > 32 || argc != 19 + nout) {
        fprintf(stderr, "bad output list\n");
        return 2;
    }
    for (i = 0; i < nout; i++)
        out[i] = (vr_t)atoi(argv[18 + i]);
    svr = (vr_t)atoi(argv[18 + nout]);
    fi = fopen(argv[4], "rb");
    fo = fopen(argv[5], "wb");
    if (!fi || !fo) {
        fprintf(stderr, "cannot open the input or output file\n");
        return 2;
    }
    c = ((inst_fn)sym("fmi2Instantiate"))("host", 1, argv[2], "file:///nowhere", &cb, 0, 0);
    if (!c || ((setup_fn)sym("fmi2SetupExperiment"))(c, 0, 0.0, 0.0, 0, 0.0) ||
        ((mode_fn)sym("fmi2EnterInitializationMode"))(c) || ((seti_fn)sym("fmi2SetInteger"))(c, &mvr, 1, &method) ||
        ((mode_fn)sym("fmi2ExitInitializationMode"))(c)) {
        fprintf(stderr, "initialisation failed\n");
        return 4;
    }
    for (k = 0; k < steps; k++) {
        if (fread(u, sizeof(double), 9, fi) != 9) {
            fprintf(stderr, "short input\n");
            return 2;
        }
        if (((setr_fn)sym("fmi2SetReal"))(c, in, 9, u) || ((step_fn)sym("fmi2DoStep"))(c, k * 0.01, 0.01, 1) ||
            ((getr_fn)sym("fmi2GetReal"))(c, out, (size_t)nout, y) || ((geti_fn)sym("fmi2GetInteger"))(c, &svr, 1, &st)) {
            fprintf(stderr, "step %d failed\n", k);
            return 5;
        }
        y[nout] = st;
        fwrite(y, sizeof(double), (size_t)nout + 1, fo);
    }
    fclose(fo);
    ((mode_fn)sym("fmi2Terminate"))(c);
    ((void (*)(void *))sym("fmi2FreeInstance"))(c);
    return 0;
}
"""


def libm_names():
    """The functions libm exports: its dynamic symbols (the libm this interpreter loaded), else MATHS."""
    try:
        with open("/proc/self/maps") as f:
            path = next(line.split()[-1] for line in f if re.search(r"/libm[.-][^/]*\.so", line))
        out = subprocess.run(["nm", "-D", "--defined-only", path], capture_output=True, text=True, check=True).stdout
        names = {line.split()[-1].split("@")[0] for line in out.splitlines() if line.strip()}
        return (names - {"_init", "_fini"}) | MATHS
    except (StopIteration, OSError, subprocess.CalledProcessError):
        return MATHS


def undefined(so):
    out = subprocess.run(["nm", "-D", "--undefined-only", str(so)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1].split("@")[0] for line in out.splitlines() if line.strip()}


def needed(so):
    out = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True, check=True).stdout
    return re.findall(r"\(NEEDED\).*\[(.*)\]", out)


def dll_imports(dll):
    """{DLL name: imported function names} of a PE file (mingw's objdump)."""
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    out = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    got, cur = {}, None
    for line in out.splitlines():
        m = re.match(r"\s*DLL Name: (\S+)", line)
        if m:
            cur = got.setdefault(m.group(1).lower(), set())
        elif cur is not None and re.match(r"\s+[0-9a-f]+\s+\d+\s+\w+$", line):
            cur.add(line.split()[-1])
        elif not line.strip():
            cur = None
    return got


def fmpy_compile(fmu, tmp, env=None, configuration="Release"):
    """fmpy compile on a copy of ``fmu`` (its sources/ rebuilt by fmpy's CMake project); the
    unzipped result's folder."""
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed: fmpy compile cannot rebuild the FMU here")
    tmp.mkdir(parents=True)
    dest = tmp / fmu.name
    shutil.copy2(fmu, dest)
    out = subprocess.run([sys.executable, "-m", "fmpy", "compile", "--configuration", configuration, str(dest)],
                         capture_output=True, text=True, env={**os.environ, **(env or {})}, timeout=600)
    assert out.returncode == 0, (out.stdout[-3000:], out.stderr[-3000:])
    with zipfile.ZipFile(dest) as z:
        z.extractall(tmp / "x")
    return tmp / "x"


def binary(unzip, fmi):
    return unzip / "binaries" / ("linux64" if fmi == 2 else "x86_64-linux") / "AttitudeEstimator.so"


@pytest.fixture(scope="module")
def libm():
    if shutil.which("nm") is None or shutil.which("readelf") is None:
        pytest.skip("binutils (nm, readelf) not installed: the symbol tables cannot be read")
    return libm_names()


@pytest.fixture(scope="module")
def prebuilt(native, tmp_path_factory):
    """The prebuilt native FMUs (models/, the session's), unzipped, by FMI version."""
    got = {}
    for fmi, path in native.items():
        d = tmp_path_factory.mktemp(f"prebuilt{fmi}")
        with zipfile.ZipFile(path) as z:
            z.extractall(d)
        got[fmi] = (pathlib.Path(path), d)
    return got


VARIANTS = {
    "default": {},
    "O0": {"configuration": "Debug"},
    "native-fast-contract": {"env": {"CFLAGS": "-march=native -ffp-contract=fast"}},
    # (clang contracts within a statement by default; an explicit -ffp-contract=fast overrides the
    # header's pragma by clang's design, and fast-math is out of bounds for any compiler)
    "clang": {"env": {"CC": "clang", "CFLAGS": "-march=native"}},
}


@pytest.fixture(scope="module")
def rebuilt(prebuilt, tmp_path_factory):
    """The FMUs rebuilt by fmpy compile, by (FMI version, variant), made when first asked for."""
    made = {}

    def get(fmi, variant):
        if (fmi, variant) not in made:
            if variant == "clang" and shutil.which("clang") is None:
                pytest.skip("clang is not installed")
            kw = VARIANTS[variant]
            made[fmi, variant] = fmpy_compile(prebuilt[fmi][0], tmp_path_factory.mktemp(f"re{fmi}{variant}") / "b",
                                              kw.get("env"), kw.get("configuration", "Release"))
        return made[fmi, variant]
    return get


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """STEPS samples of a tumbling vehicle with noise, a hard iron, a gyro glitch and a disturbed
    magnetometer (the gates fire), as STEPS x 9 native doubles."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=STEPS * 0.01 + 1.0, mag_bias=(6.0, -4.0, 9.0))
    rng = np.random.default_rng(2)
    u = np.hstack([m.gyro + rng.normal(scale=0.003, size=m.gyro.shape), m.acc + rng.normal(scale=0.03, size=m.acc.shape),
                   m.mag + rng.normal(scale=0.3, size=m.mag.shape)])[:STEPS]
    u[90, 0] += 20.0
    u[300:340, 6:] *= 10.0
    path = tmp_path_factory.mktemp("libm_inputs") / "inputs.bin"
    np.ascontiguousarray(u).tofile(path)
    return path


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """The FMI 2.0 host for Linux, linked with libdl only (no libm in its process)."""
    d = tmp_path_factory.mktemp("libm_host")
    (d / "host.c").write_text(HOST)
    subprocess.run([CC, "-O1", "-Wall", "-Werror", "-o", str(d / "host"), str(d / "host.c"), "-ldl"], check=True)
    if shutil.which("ldd"):
        libs = subprocess.run(["ldd", str(d / "host")], capture_output=True, text=True, check=True).stdout
        assert "libm." not in libs, libs
    return d / "host"


def run_fmi2(cmd, lib, fmu, inputs, method, out, env=None, path=str):
    """The host's outputs (STEPS x (K + 1) doubles) for one method of the FMI 2.0 FMU."""
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    reals = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    ins = [vr[f"{s}_{a}"] for s in ("gyro", "acc", "mag") for a in "xyz"]
    args = [path(lib), md.guid, str(STEPS), path(inputs), path(out), str(vr["method"]), str(method),
            *map(str, ins), str(len(reals)), *map(str, reals), str(vr["status"])]
    res = subprocess.run([*cmd, *args], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    return np.fromfile(out).reshape(STEPS, len(reals) + 1)


# ------------------------------------------------------------------ the symbols
@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("fmi", [2, 3])
def test_rebuilt_binary_needs_no_libm(rebuilt, prebuilt, libm, fmi, variant):
    """Neither the prebuilt nor the rebuilt binary has an undefined libm symbol (sin, cos, sincos,
    atan2, asin, sqrt, exp, erfc, floor ... : libm's whole export list) or needs libm.so."""
    for so in (binary(prebuilt[fmi][1], fmi), binary(rebuilt(fmi, variant), fmi)):
        assert not undefined(so) & libm, (so, sorted(undefined(so) & libm))
        assert not any(n.startswith("libm.") for n in needed(so)), needed(so)


# ------------------------------------------------------------------ the floats
@pytest.mark.parametrize("variant", list(VARIANTS))
def test_rebuilt_fmi2_gives_the_prebuilt_floats(rebuilt, prebuilt, host, inputs, variant, tmp_path):
    """Every method, every output of every step: the rebuilt FMU's floats are the prebuilt's, bit
    for bit, in a host without libm (dlopen with RTLD_NOW: no symbol left to resolve)."""
    fmu, pre = prebuilt[2]
    re_ = rebuilt(2, variant)
    runs = []
    for method in registry.METHODS:
        a = run_fmi2([str(host)], binary(pre, 2), fmu, inputs, method, tmp_path / f"a{method}.bin")
        b = run_fmi2([str(host)], binary(re_, 2), fmu, inputs, method, tmp_path / f"b{method}.bin")
        assert a.tobytes() == b.tobytes(), f"method {method}: {np.sum(a != b)} numbers differ"
        runs.append(a)
    assert all(np.isfinite(r).all() for r in runs) and len({r.tobytes() for r in runs}) == 6
    assert (runs[0][:, -1] != 0).any()            # the gates fired: their paths are compared too


def test_rebuilt_fmi3_gives_the_prebuilt_floats(rebuilt, prebuilt, inputs, tmp_path):
    """FMI 3.0, every method: tests/chost/fmi3_host.c's roll, pitch, yaw and status of the rebuilt
    FMU are the prebuilt's (every bit: printed with %a)."""
    from fmpy import read_model_description
    from fieldahrs.fmu.native_fmu import _fmi_headers
    exe = tmp_path / "fmi3_host"
    subprocess.run([CC, "-O1", "-I", str(_fmi_headers()), "-o", str(exe), str(HERE / "chost" / "fmi3_host.c"), "-ldl"],
                   check=True)
    fmu, pre = prebuilt[3]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"] + ["roll", "pitch", "yaw", "status"]
    outs = []
    for method in registry.METHODS:
        got = []
        for unzip in (pre, rebuilt(3, "default")):
            res = subprocess.run([str(exe), str(binary(unzip, 3)), str(unzip), md.instantiationToken, str(STEPS),
                                  *[str(vr[n]) for n in names], "--inputs", str(inputs), "--integer",
                                  str(vr["method"]), str(method)], capture_output=True, text=True, timeout=300)
            assert res.returncode == 0, res.stderr[-3000:]
            got.append(res.stdout)
        assert got[0] == got[1] and len(got[0].splitlines()) == STEPS, f"method {method}"
        outs.append(got[0])
    assert len(set(outs)) == 6


# ------------------------------------------------------------------ win64
def cross_build(fmu, tmp, system, cc, pattern):
    """The binary built from the FMU's sources/ by fmpy's CMake project with the cross compiler cc."""
    from fmpy.build import build_platform_binary
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed")
    unzip = tmp / "x"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzip)
    shutil.rmtree(unzip / "binaries")
    (tmp / "build").mkdir()
    build_platform_binary(unzip, build_dir=tmp / "build", cmake_options={
        "CMAKE_SYSTEM_NAME:STRING": system, "CMAKE_C_COMPILER:FILEPATH": cc,
        # (fmpy's project enables C++ too, which nothing here compiles)
        "CMAKE_CXX_COMPILER:FILEPATH": cc, "CMAKE_CXX_COMPILER_WORKS:BOOL": "1"})
    (out,) = (unzip / "binaries").rglob(pattern)
    return out


@pytest.fixture(scope="module")
def win64(prebuilt, tmp_path_factory):
    if MINGW is None or shutil.which("x86_64-w64-mingw32-objdump") is None:
        pytest.skip("mingw-w64 (x86_64-w64-mingw32-gcc) is not installed: no win64 DLL to check "
                    "(apt-get install gcc-mingw-w64-x86-64)")
    return {fmi: cross_build(prebuilt[fmi][0], tmp_path_factory.mktemp(f"win{fmi}"), "Windows", MINGW, "*.dll")
            for fmi in (2, 3)}


def test_win64_dll_imports_no_maths(win64, prebuilt, libm):
    """The DLLs (rebuilt from sources/, and the FMU's own where built) import nothing of libm's
    names: msvcrt's asin made NECF and FMQ differ in the last bits on Windows."""
    dlls = list(win64.values()) + [p for fmi, (_, d) in prebuilt.items() for p in (d / "binaries").rglob("*.dll")]
    for dll in dlls:
        imports = dll_imports(dll)
        assert imports and set(imports) <= {"kernel32.dll", "msvcrt.dll"}, imports
        assert not set().union(*imports.values()) & libm, (dll, sorted(set().union(*imports.values()) & libm))


def test_win64_dll_under_wine_gives_the_linux_floats(win64, prebuilt, host, inputs, tmp_path):
    """The FMI 2.0 win64 DLLs (rebuilt, and the FMU's own where built) under wine: every method's
    outputs equal the Linux binary's bit for bit."""
    if WINE is None:
        pytest.skip("wine is not installed: the win64 DLL was checked but not run (apt-get install wine64)")
    (tmp_path / "host.c").write_text(HOST)
    exe = tmp_path / "host.exe"
    subprocess.run([MINGW, "-O1", "-Wall", "-Werror", "-o", str(exe), str(tmp_path / "host.c")], check=True)
    env = {**os.environ, "WINEPREFIX": str(tmp_path / "wine"), "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml="}
    env.pop("DISPLAY", None)

    def win(p):
        return "Z:" + str(p).replace("/", "\\")
    fmu, pre = prebuilt[2]
    dlls = [win64[2]] + list((pre / "binaries").rglob("*.dll"))
    for method in registry.METHODS:
        ref = run_fmi2([str(host)], binary(pre, 2), fmu, inputs, method, tmp_path / f"l{method}.bin")
        for k, dll in enumerate(dlls):
            got = run_fmi2([WINE, str(exe)], dll, fmu, inputs, method, tmp_path / f"w{method}_{k}.bin", env, win)
            assert got.tobytes() == ref.tobytes(), f"{dll}, method {method}: {np.sum(got != ref)} numbers differ"


# ------------------------------------------------------------------ aarch64
def test_aarch64_build_under_qemu_gives_the_x86_floats(prebuilt, libm, host, inputs, tmp_path):
    """gcc for aarch64 (fused multiply-add in the base ISA, contraction on by default) with fmpy's
    CMake project and its flags: no libm symbol, and under qemu every method's outputs equal the
    x86-64 binary's bit for bit."""
    qemu = shutil.which("qemu-aarch64")
    if ARM is None or qemu is None or not os.path.isdir("/usr/aarch64-linux-gnu"):
        pytest.skip("needs aarch64-linux-gnu-gcc and qemu-aarch64 (apt-get install gcc-aarch64-linux-gnu "
                    "libc6-dev-arm64-cross qemu-user)")
    fmu, pre = prebuilt[2]
    so = cross_build(fmu, tmp_path / "arm", "Linux", ARM, "*.so")
    assert not undefined(so) & libm, sorted(undefined(so) & libm)
    (tmp_path / "host.c").write_text(HOST)
    exe = tmp_path / "host_aarch64"
    subprocess.run([ARM, "-O1", "-Wall", "-Werror", "-o", str(exe), str(tmp_path / "host.c"), "-ldl"], check=True)
    for method in registry.METHODS:
        ref = run_fmi2([str(host)], binary(pre, 2), fmu, inputs, method, tmp_path / f"x{method}.bin")
        got = run_fmi2([qemu, "-L", "/usr/aarch64-linux-gnu", str(exe)], so, fmu, inputs, method,
                       tmp_path / f"a{method}.bin")
        assert got.tobytes() == ref.tobytes(), f"method {method}: {np.sum(got != ref)} numbers differ"
