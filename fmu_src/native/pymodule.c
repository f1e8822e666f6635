/* The Python extension stub of the C kernel: only so that setuptools builds fieldahrs/_kernel.*.so
 * as an ordinary (optional) extension module.  fieldahrs.native loads that file with ctypes and
 * calls the fa_* functions; this module itself has no functions.  The kernel sources never include
 * Python.h (they also go into an FMU's sources/). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

static struct PyModuleDef fa_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The fieldahrs C kernel (fmu_src/native/); loaded with ctypes by fieldahrs.native.", -1, NULL,
    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kernel(void)
{
    return PyModule_Create(&fa_module);
}
