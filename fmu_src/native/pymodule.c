/* The Python extension module of the C kernel, fieldahrs._kernel: so that setuptools builds the
 * kernel as an ordinary (optional) extension, and a per-sample entry with less call overhead than
 * ctypes.  fieldahrs.native loads the same shared object with ctypes for everything else.  The
 * kernel sources never include Python.h (they also go into an FMU's sources/); this file does.
 *
 * fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int
 *     fa_fm_step on four buffers, each checked: C-contiguous native float64, one dimension, the
 *     kernel's size, aligned, the states writeable (TypeError or ValueError otherwise).
 * _fm_step_at(pxs, pbs, pprm, pbprm, gx, ..., dt) -> int
 *     the same on four addresses (ints) that the caller has checked and keeps alive
 *     (fieldahrs.native.Bound).  Neither releases the GIL (a step takes about 0.1 µs). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

#include "fieldahrs_kernel.h"

static int fa_native_double(const char *f)
{
    const uint16_t one = 1;
    int little = *(const unsigned char *)&one == 1;
    if (!f)
        return 0;
    if (*f == '@' || *f == '=' || (*f == '<' && little) || (*f == '>' && !little))
        f++;
    return f[0] == 'd' && f[1] == '\0';
}

static int fa_get_vector(PyObject *o, Py_buffer *b, Py_ssize_t n, int writeable, const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writeable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(o, b, flags) < 0) {
        if (PyErr_ExceptionMatches(PyExc_BufferError)) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s must be a C-contiguous%s float64 array", name,
                         writeable ? ", writeable" : "");
        }
        return -1;
    }
    if (b->itemsize != 8 || !fa_native_double(b->format)) {
        PyErr_Format(PyExc_TypeError, "%s must have dtype float64 (native byte order), got format %s", name,
                     b->format ? b->format : "?");
    } else if (b->ndim != 1 || b->len != n * 8) {
        PyErr_Format(PyExc_ValueError, "%s must have shape (%zd,)", name, n);
    } else if (((uintptr_t)b->buf) % sizeof(double) != 0) {
        PyErr_Format(PyExc_ValueError, "%s must be aligned", name);
    } else {
        return 0;
    }
    PyBuffer_Release(b);
    return -1;
}

static int fa_get_doubles(PyObject *const *args, double d[10])
{
    int i;
    for (i = 0; i < 10; i++) {
        d[i] = PyFloat_AsDouble(args[i]);
        if (d[i] == -1.0 && PyErr_Occurred())
            return -1;
    }
    return 0;
}

static PyObject *fa_py_fm_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const Py_ssize_t sizes[4] = {FM_STATE_SIZE, BIAS_STATE_SIZE, FM_PARAM_SIZE, BIAS_PARAM_SIZE};
    static const char *names[4] = {"xs", "bs", "prm", "bprm"};
    Py_buffer b[4];
    double d[10];
    int i, st;
    (void)self;
    if (nargs != 14) {
        PyErr_Format(PyExc_TypeError, "fm_step takes 14 arguments (%zd given)", nargs);
        return NULL;
    }
    if (fa_get_doubles(args + 4, d) < 0)
        return NULL;
    for (i = 0; i < 4; i++) {
        if (fa_get_vector(args[i], &b[i], sizes[i], i < 2, names[i]) < 0) {
            while (i-- > 0)
                PyBuffer_Release(&b[i]);
            return NULL;
        }
    }
    if (b[0].buf == b[1].buf) {
        for (i = 0; i < 4; i++)
            PyBuffer_Release(&b[i]);
        PyErr_SetString(PyExc_ValueError, "xs and bs must be different arrays");
        return NULL;
    }
    st = fa_fm_step((double *)b[0].buf, (double *)b[1].buf, (const double *)b[2].buf, (const double *)b[3].buf,
                    d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9]);
    for (i = 0; i < 4; i++)
        PyBuffer_Release(&b[i]);
    return PyLong_FromLong(st);
}

static PyObject *fa_py_fm_step_at(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    void *p[4];
    double d[10];
    int i;
    (void)self;
    if (nargs != 14) {
        PyErr_Format(PyExc_TypeError, "_fm_step_at takes 14 arguments (%zd given)", nargs);
        return NULL;
    }
    for (i = 0; i < 4; i++) {
        p[i] = PyLong_AsVoidPtr(args[i]);
        if (!p[i]) {
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_ValueError, "null address");
            return NULL;
        }
    }
    if (fa_get_doubles(args + 4, d) < 0)
        return NULL;
    return PyLong_FromLong(fa_fm_step((double *)p[0], (double *)p[1], (const double *)p[2], (const double *)p[3],
                                      d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9]));
}

static PyMethodDef fa_methods[] = {
    {"fm_step", (PyCFunction)(void (*)(void))fa_py_fm_step, METH_FASTCALL,
     "fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_fm_step, arrays checked"},
    {"_fm_step_at", (PyCFunction)(void (*)(void))fa_py_fm_step_at, METH_FASTCALL,
     "_fm_step_at(pxs, pbs, pprm, pbprm, gx, ..., dt) -> status: fa_fm_step on checked addresses"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef fa_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The fieldahrs C kernel (fmu_src/native/); fieldahrs.native loads it (ctypes, and fm_step here).", -1,
    fa_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kernel(void)
{
    return PyModule_Create(&fa_module);
}
