"""The native estimator FMUs' binaries and their building: no Python in the Linux binary; methods.c
not compiling a method larger than its buffers; the FMU rebuilt from its sources/ giving the same
outputs; a C host under valgrind; the win64 binary (where mingw-w64 is installed) a PE32+ DLL
exporting the FMI functions and importing only the C runtime."""
import math
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

from fieldahrs.fmu import native_fmu

from _fmu_helpers import CC, INPUTS, SO, Inst, run


# ------------------------------------------------------------------ the Linux binary
def test_no_python_in_the_binary(native, tmp_path):
    if shutil.which("ldd") is None:
        pytest.skip("no ldd on this machine")
    for fmi, path in native.items():
        plat = "linux64" if fmi == 2 else "x86_64-linux"
        with zipfile.ZipFile(path) as z:
            z.extract(f"binaries/{plat}/" + SO, tmp_path / str(fmi))
        out = subprocess.run(["ldd", str(tmp_path / str(fmi) / "binaries" / plat / SO)],
                             capture_output=True, text=True, check=True).stdout
        libs = [line.split()[0] for line in out.strip().splitlines()]
        for lib in libs:
            assert lib.startswith(("linux-vdso", "libc.so", "libm.so", "/lib64/ld-linux", "ld-linux")), out


# ------------------------------------------------------------------ compiled from methods.c
def test_a_method_larger_than_the_buffers_does_not_compile(tmp_path):
    """FA_FIT: methods.c (the method table) does not compile when a registered method's vector
    exceeds FA_MAX_VECTOR (here FM's 50-double state against a maximum of 32)."""
    if CC is None:
        pytest.skip("no C compiler")
    from fmpy import __file__ as fmpy_file
    hdr = pathlib.Path(fmpy_file).parent / "c-code"
    (tmp_path / "fa_bounds.h").write_text(native_fmu.bounds_header())      # generated at build time
    cmd = [CC, *native_fmu.CFLAGS, "-c", "-I", str(native_fmu.KERNEL_DIR), "-I", str(hdr), "-I", str(tmp_path),
           "-o", str(tmp_path / "m.o"), str(native_fmu.MODEL_DIR / "methods.c")]
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    out = subprocess.run(cmd + ["-DFA_MAX_VECTOR=32"], capture_output=True, text=True)
    assert out.returncode != 0 and "FA_FIT" in out.stderr, out.stderr[-2000:]


# ------------------------------------------------------------------ rebuilt from sources/
@pytest.mark.parametrize("fmi", [2, 3])
def test_rebuilt_from_sources_gives_the_same_outputs(native, reference, fmi, tmp_path):
    if shutil.which("cmake") is None and not (pathlib.Path(sys.executable).parent / "cmake").exists():
        pytest.skip("no cmake: fmpy's builder needs it")
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive
    u, ref = reference
    unzip = tmp_path / "unzip"
    with zipfile.ZipFile(native[fmi]) as z:
        z.extractall(unzip)
    shutil.rmtree(unzip / "binaries")
    env_path = os.environ.get("PATH", "")
    os.environ["PATH"] = str(pathlib.Path(sys.executable).parent) + os.pathsep + env_path
    try:
        (tmp_path / "build").mkdir()
        build_platform_binary(unzip, tmp_path / "build")
    finally:
        os.environ["PATH"] = env_path
    rebuilt = tmp_path / native[fmi].name
    create_zip_archive(str(rebuilt), str(unzip))
    inst = Inst(rebuilt).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    assert got.tobytes() == ref["bias"].tobytes()


# ------------------------------------------------------------------ C host, valgrind
HOST = pathlib.Path(__file__).parent / "chost" / "fmi_host.c"


def test_c_host_under_valgrind(native, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    from fmpy import read_model_description
    exe = tmp_path / "fmi_host"
    subprocess.run([CC, "-O1", "-g", "-Wall", "-o", str(exe), str(HOST), "-ldl"], check=True)
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(native[2]) as z:
        z.extractall(unzip)
    md = read_model_description(str(native[2]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = INPUTS + ["roll", "pitch", "yaw", "status"]
    so = unzip / "binaries" / "linux64" / SO
    out = subprocess.run(["valgrind", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite",
                          str(exe), str(so), str(unzip), md.guid, "300", *[str(vr[n]) for n in names]],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    roll, pitch, yaw, status = out.stdout.split()
    assert int(status) == 0 and all(math.isfinite(float.fromhex(v)) for v in (roll, pitch, yaw))
    assert "ERROR SUMMARY: 0 errors" in out.stderr


# ------------------------------------------------------------------ the win64 binary
def _pe(data: bytes):
    """(machine, PE32+?, exported names, imported DLL names) of a PE image, from its headers."""
    import struct
    off = struct.unpack_from("<I", data, 0x3C)[0]
    assert data[:2] == b"MZ" and data[off:off + 4] == b"PE\0\0", "not a PE image"
    machine, nsec = struct.unpack_from("<HH", data, off + 4)
    opt_size = struct.unpack_from("<H", data, off + 20)[0]
    opt = off + 24
    magic = struct.unpack_from("<H", data, opt)[0]
    dirs = opt + (112 if magic == 0x20B else 96)
    sections = []
    for k in range(nsec):
        s = opt + opt_size + 40 * k
        vsize, va, rsize, raw = struct.unpack_from("<IIII", data, s + 8)
        sections.append((va, max(vsize, rsize), raw))

    def at(rva):
        for va, size, raw in sections:
            if va <= rva < va + size:
                return raw + rva - va
        raise ValueError(f"RVA {rva:#x} in no section")

    def cstr(rva):
        p = at(rva)
        return data[p:data.index(b"\0", p)].decode()

    exp_rva, imp_rva = struct.unpack_from("<I", data, dirs)[0], struct.unpack_from("<I", data, dirs + 8)[0]
    exports = []
    if exp_rva:
        e = at(exp_rva)
        n, names = struct.unpack_from("<I", data, e + 24)[0], struct.unpack_from("<I", data, e + 32)[0]
        exports = [cstr(struct.unpack_from("<I", data, at(names) + 4 * i)[0]) for i in range(n)]
    imports = []
    p = at(imp_rva) if imp_rva else None
    while p is not None:
        desc = struct.unpack_from("<IIIII", data, p)
        if not any(desc):
            break
        imports.append(cstr(desc[3]))
        p += 20
    return machine, magic == 0x20B, exports, imports


FMI2_FUNCTIONS = ["fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
                  "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
                  "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
                  "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
                  "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
                  "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
                  "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
                  "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                  "fmi2GetBooleanStatus", "fmi2GetStringStatus"]


@pytest.mark.parametrize("fmi", [2, 3])
def test_win64_binary_is_pe32plus_exporting_fmi_and_importing_only_the_c_runtime(native, fmi):
    """binaries/win64/AttitudeEstimator.dll (FMI 3.0: x86_64-windows), cross-compiled where
    Debian's mingw-w64 is installed: a PE32+ x86-64 DLL that exports the FMI functions (only
    those) and imports nothing but KERNEL32, msvcrt or api-ms-win-crt (no Python)."""
    plat = "win64" if fmi == 2 else "x86_64-windows"
    with zipfile.ZipFile(native[fmi]) as z:
        name = f"binaries/{plat}/{native_fmu.MODEL}.dll"
        if name not in z.namelist():
            assert shutil.which("x86_64-w64-mingw32-gcc") is None, "mingw-w64 is installed but no win64 binary"
            pytest.skip("x86_64-w64-mingw32-gcc is not installed (Debian: apt-get install mingw-w64): "
                        "no win64 binary was built")
        data = z.read(name)
    machine, pe32plus, exports, imports = _pe(data)
    assert machine == 0x8664 and pe32plus
    if fmi == 2:
        assert sorted(exports) == sorted(FMI2_FUNCTIONS)
    else:
        for f in ("fmi3InstantiateCoSimulation", "fmi3DoStep", "fmi3FreeInstance", "fmi3GetFloat64",
                  "fmi3SetFloat64", "fmi3SerializeFMUState", "fmi3DeserializeFMUState", "fmi3Reset"):
            assert f in exports, f
        assert all(e.startswith("fmi3") for e in exports), exports
    for dll in imports:
        assert dll.lower() in ("kernel32.dll", "msvcrt.dll") or dll.lower().startswith("api-ms-win-crt-"), imports
    assert not any("python" in d.lower() for d in imports)
