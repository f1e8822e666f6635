"""Build configuration beyond pyproject.toml: the optional C kernel (fmu_src/native/).

``pip install .`` or ``pip install -e .`` compiles ``fmu_src/native/fieldahrs_kernel.c`` (the whole
kernel as one translation unit) and its Python binding ``fmu_src/native/python/`` (the extension
module's argument checks and entries) into ``fieldahrs/_kernel.<abi>.so``, which
:mod:`fieldahrs.native` imports.  The extension is optional: without a working C compiler the
build step only warns and the package installs and runs without it.

The kernel must round exactly like the Python reference, so it is compiled without fused
multiply-add contraction and without fast-math (``-ffp-contract=off -fno-fast-math``; MSVC:
``/fp:precise``, which does not contract unless ``/fp:contract`` is given).  It calls no libm
function (``fmu_src/native/trig.c``).
"""
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

# -fno-semantic-interposition: the entry points (fa_fm_step, fa_sincos, fa_bias_step, ...) may be
# inlined into each other and called directly, not through the PLT (the FMU's -fvisibility=hidden
# does as much there).  -O3 -funroll-loops: about 6 % fewer instructions per FM + bias sample
# (SSE2 pairs of the independent products: IEEE per lane, no reassociation without fast-math).
# None of these changes a float (tests/test_native*.py)
# -fopenmp-simd -fno-math-errno -fno-trapping-math --param=max-tree-if-conversion-phi-args=16: what
# gcc needs to vectorise BatchFM's lanes (fmu_src/native/lanes.c): the `omp simd` loop pragma only (no
# OpenMP runtime); sqrt as an instruction (errno is never read); floating-point operations under a
# condition executed unconditionally then selected (if-conversion; no exception traps, the
# rounding the same: NaNs honoured, no reassociation); more than 4 paths joining in one select.
# They are speed flags only: each is left out where the compiler refuses it (clang knows no such
# --param), and the kernel then runs its lanes unvectorised, with the same floats
GCC_FLAGS = ["-O3", "-funroll-loops", "-std=c99", "-ffp-contract=off", "-fno-fast-math", "-fno-semantic-interposition"]
GCC_LANE_FLAGS = ["-fopenmp-simd", "-fno-math-errno", "-fno-trapping-math", "--param=max-tree-if-conversion-phi-args=16"]
MSVC_FLAGS = ["/O2", "/fp:precise"]


def _accepted(compiler, flag):
    """Whether the compiler builds an empty program with ``flag`` and no warning."""
    import os
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        src = os.path.join(d, "flag.c")
        with open(src, "w") as f:
            f.write("int main(void) { return 0; }\n")
        try:
            compiler.compile([src], output_dir=d, extra_postargs=[flag, "-Werror"])
        except Exception:
            return False
    return True


class BuildKernel(build_ext):
    def build_extensions(self):
        if self.compiler.compiler_type == "msvc":
            flags = MSVC_FLAGS
        else:
            flags = GCC_FLAGS + [f for f in GCC_LANE_FLAGS if _accepted(self.compiler, f)]
        for ext in self.extensions:
            ext.extra_compile_args = list(flags)
        super().build_extensions()


class BuildPackage(build_py):
    """The package, and with it the kernel's layout list and method list (fmu_src/native/
    fieldahrs_layout.h, fieldahrs_methods.h), which fieldahrs.layout and fieldahrs.registry read:
    next to them once installed, from fmu_src/native in a source checkout or an editable install."""

    def run(self):
        super().run()
        if not getattr(self, "editable_mode", False):
            for name in ("fieldahrs_layout.h", "fieldahrs_methods.h"):
                self.copy_file(f"fmu_src/native/{name}", f"{self.build_lib}/fieldahrs/{name}")


setup(
    ext_modules=[Extension("fieldahrs._kernel",
                           sources=["fmu_src/native/fieldahrs_kernel.c", "fmu_src/native/python/pymodule.c",
                                    "fmu_src/native/python/pyentries.c"],
                           include_dirs=["fmu_src/native"],
                           depends=sorted(__import__("glob").glob("fmu_src/native/*.[ch]") +
                                          __import__("glob").glob("fmu_src/native/python/*.[ch]")),
                           optional=True)],
    cmdclass={"build_ext": BuildKernel, "build_py": BuildPackage},
)
