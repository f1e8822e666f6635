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
 *     (fieldahrs.native.Bound).
 * fm_step_out(xs, bs, prm, bprm, u, dt, out) -> int
 *     fa_fm_step_out (u: 9 inputs, out: FM_OUTPUT_SIZE, both float64 vectors), checked.
 * bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt) -> (bx, by, bz, gate status)
 * bias_predict(a, p, has_gyro, gx, gy, gz, dt) -> None
 * bias_update(a, p, mx, my, mz, dt, gx, gy, gz) -> gate status
 *     the bias filter's entries (MagBiasKF), a and p checked.
 * None releases the GIL (a step takes about 0.1 µs). */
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

static int fa_get_n_doubles(PyObject *const *args, int n, double *d)
{
    int i;
    for (i = 0; i < n; i++) {
        d[i] = PyFloat_AsDouble(args[i]);
        if (d[i] == -1.0 && PyErr_Occurred())
            return -1;
    }
    return 0;
}

static int fa_get_flag(PyObject *o, int *flag)
{
    int v = PyObject_IsTrue(o);
    if (v < 0)
        return -1;
    *flag = v;
    return 0;
}

static PyObject *fa_py_fm_step_out(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const Py_ssize_t sizes[6] = {FM_STATE_SIZE, BIAS_STATE_SIZE, FM_PARAM_SIZE, BIAS_PARAM_SIZE, 9,
                                        FM_OUTPUT_SIZE};
    static const char *names[6] = {"xs", "bs", "prm", "bprm", "u", "out"};
    static const int writeable[6] = {1, 1, 0, 0, 0, 1};
    static const int argpos[6] = {0, 1, 2, 3, 4, 6};
    Py_buffer b[6];
    double dt;
    int i, st;
    (void)self;
    if (nargs != 7) {
        PyErr_Format(PyExc_TypeError, "fm_step_out takes 7 arguments (%zd given)", nargs);
        return NULL;
    }
    dt = PyFloat_AsDouble(args[5]);
    if (dt == -1.0 && PyErr_Occurred())
        return NULL;
    for (i = 0; i < 6; i++) {
        if (fa_get_vector(args[argpos[i]], &b[i], sizes[i], writeable[i], names[i]) < 0) {
            while (i-- > 0)
                PyBuffer_Release(&b[i]);
            return NULL;
        }
    }
    if (b[0].buf == b[1].buf || b[5].buf == b[0].buf || b[5].buf == b[1].buf) {
        for (i = 0; i < 6; i++)
            PyBuffer_Release(&b[i]);
        PyErr_SetString(PyExc_ValueError, "xs, bs and out must be different arrays");
        return NULL;
    }
    st = fa_fm_step_out((double *)b[0].buf, (double *)b[1].buf, (const double *)b[2].buf,
                        (const double *)b[3].buf, (const double *)b[4].buf, dt, (double *)b[5].buf);
    for (i = 0; i < 6; i++)
        PyBuffer_Release(&b[i]);
    return PyLong_FromLong(st);
}

/* a and p of the bias filter, checked; 0 or -1 (buffers released on failure) */
static int fa_get_bias(PyObject *const *args, Py_buffer b[2])
{
    if (fa_get_vector(args[0], &b[0], BIAS_STATE_SIZE, 1, "a") < 0)
        return -1;
    if (fa_get_vector(args[1], &b[1], BIAS_PARAM_SIZE, 0, "p") < 0) {
        PyBuffer_Release(&b[0]);
        return -1;
    }
    return 0;
}

static PyObject *fa_py_bias_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[2];
    double g[3], m[3], dt;
    int has_g, has_m, gst;
    double *a;
    (void)self;
    if (nargs != 11) {
        PyErr_Format(PyExc_TypeError, "bias_step takes 11 arguments (%zd given)", nargs);
        return NULL;
    }
    if (fa_get_flag(args[2], &has_g) < 0 || fa_get_n_doubles(args + 3, 3, g) < 0 || fa_get_flag(args[6], &has_m) < 0 ||
        fa_get_n_doubles(args + 7, 3, m) < 0 || fa_get_n_doubles(args + 10, 1, &dt) < 0)
        return NULL;
    if (fa_get_bias(args, b) < 0)
        return NULL;
    a = (double *)b[0].buf;
    gst = fa_bias_step(a, (const double *)b[1].buf, has_g, g[0], g[1], g[2], has_m, m[0], m[1], m[2], dt, NULL);
    PyBuffer_Release(&b[0]);
    PyBuffer_Release(&b[1]);
    return Py_BuildValue("(dddi)", a[3], a[4], a[5], gst);
}

static PyObject *fa_py_bias_predict(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[2];
    double g[3], dt;
    int has_g;
    (void)self;
    if (nargs != 7) {
        PyErr_Format(PyExc_TypeError, "bias_predict takes 7 arguments (%zd given)", nargs);
        return NULL;
    }
    if (fa_get_flag(args[2], &has_g) < 0 || fa_get_n_doubles(args + 3, 3, g) < 0 ||
        fa_get_n_doubles(args + 6, 1, &dt) < 0)
        return NULL;
    if (fa_get_bias(args, b) < 0)
        return NULL;
    fa_bias_predict((double *)b[0].buf, (const double *)b[1].buf, has_g, g[0], g[1], g[2], dt);
    PyBuffer_Release(&b[0]);
    PyBuffer_Release(&b[1]);
    Py_RETURN_NONE;
}

static PyObject *fa_py_bias_update(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[2];
    double d[7];
    int gst;
    (void)self;
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError, "bias_update takes 9 arguments (%zd given)", nargs);
        return NULL;
    }
    if (fa_get_n_doubles(args + 2, 7, d) < 0)
        return NULL;
    if (fa_get_bias(args, b) < 0)
        return NULL;
    gst = fa_bias_update((double *)b[0].buf, (const double *)b[1].buf, d[0], d[1], d[2], d[3], d[4], d[5], d[6]);
    PyBuffer_Release(&b[0]);
    PyBuffer_Release(&b[1]);
    return PyLong_FromLong(gst);
}

/* ---- (filters) the other methods' entries: <m>_step and <m>_step_out as fm_step and fm_step_out,
 * on the method's state and parameter sizes */
static PyObject *fa__py_method_step(PyObject *const *args, Py_ssize_t nargs, const char *name, Py_ssize_t xsize,
                                    Py_ssize_t psize, fa_step_fn fn)
{
    const Py_ssize_t sizes[4] = {xsize, BIAS_STATE_SIZE, psize, BIAS_PARAM_SIZE};
    static const char *names[4] = {"xs", "bs", "prm", "bprm"};
    Py_buffer b[4];
    double d[10];
    int i, st;
    if (nargs != 14) {
        PyErr_Format(PyExc_TypeError, "%s takes 14 arguments (%zd given)", name, nargs);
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
    st = fn((double *)b[0].buf, (double *)b[1].buf, (const double *)b[2].buf, (const double *)b[3].buf, d[0], d[1],
            d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9]);
    for (i = 0; i < 4; i++)
        PyBuffer_Release(&b[i]);
    return PyLong_FromLong(st);
}

typedef int (*fa__step_out_fn)(double *xs, double *bs, const double *prm, const double *bprm, const double *u,
                               double dt, double *out);

static PyObject *fa__py_method_step_out(PyObject *const *args, Py_ssize_t nargs, const char *name, Py_ssize_t xsize,
                                        Py_ssize_t psize, fa__step_out_fn fn)
{
    const Py_ssize_t sizes[6] = {xsize, BIAS_STATE_SIZE, psize, BIAS_PARAM_SIZE, 9, FM_OUTPUT_SIZE};
    static const char *names[6] = {"xs", "bs", "prm", "bprm", "u", "out"};
    static const int writeable[6] = {1, 1, 0, 0, 0, 1};
    static const int argpos[6] = {0, 1, 2, 3, 4, 6};
    Py_buffer b[6];
    double dt;
    int i, st;
    if (nargs != 7) {
        PyErr_Format(PyExc_TypeError, "%s takes 7 arguments (%zd given)", name, nargs);
        return NULL;
    }
    dt = PyFloat_AsDouble(args[5]);
    if (dt == -1.0 && PyErr_Occurred())
        return NULL;
    for (i = 0; i < 6; i++) {
        if (fa_get_vector(args[argpos[i]], &b[i], sizes[i], writeable[i], names[i]) < 0) {
            while (i-- > 0)
                PyBuffer_Release(&b[i]);
            return NULL;
        }
    }
    if (b[0].buf == b[1].buf || b[5].buf == b[0].buf || b[5].buf == b[1].buf) {
        for (i = 0; i < 6; i++)
            PyBuffer_Release(&b[i]);
        PyErr_SetString(PyExc_ValueError, "xs, bs and out must be different arrays");
        return NULL;
    }
    st = fn((double *)b[0].buf, (double *)b[1].buf, (const double *)b[2].buf, (const double *)b[3].buf,
            (const double *)b[4].buf, dt, (double *)b[5].buf);
    for (i = 0; i < 6; i++)
        PyBuffer_Release(&b[i]);
    return PyLong_FromLong(st);
}

#define FA__METHOD_ENTRIES(m, XS, PS)                                                                             \
    static PyObject *fa_py_##m##_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)                   \
    {                                                                                                           \
        (void)self;                                                                                             \
        return fa__py_method_step(args, nargs, #m "_step", XS, PS, fa_##m##_step);                              \
    }                                                                                                           \
    static PyObject *fa_py_##m##_step_out(PyObject *self, PyObject *const *args, Py_ssize_t nargs)               \
    {                                                                                                           \
        (void)self;                                                                                             \
        return fa__py_method_step_out(args, nargs, #m "_step_out", XS, PS, fa_##m##_step_out);                  \
    }
FA__METHOD_ENTRIES(ekf, FM_STATE_SIZE, EKF_PARAM_SIZE)
FA__METHOD_ENTRIES(sr, FM_STATE_SIZE, EKF_PARAM_SIZE)
FA__METHOD_ENTRIES(cf, CF_STATE_SIZE, CF_PARAM_SIZE)
FA__METHOD_ENTRIES(necf, NECF_STATE_SIZE, NECF_PARAM_SIZE)
#undef FA__METHOD_ENTRIES
/* ---- (end of filters) */

static PyMethodDef fa_methods[] = {
    {"fm_step", (PyCFunction)(void (*)(void))fa_py_fm_step, METH_FASTCALL,
     "fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_fm_step, arrays checked"},
    {"_fm_step_at", (PyCFunction)(void (*)(void))fa_py_fm_step_at, METH_FASTCALL,
     "_fm_step_at(pxs, pbs, pprm, pbprm, gx, ..., dt) -> status: fa_fm_step on checked addresses"},
    {"fm_step_out", (PyCFunction)(void (*)(void))fa_py_fm_step_out, METH_FASTCALL,
     "fm_step_out(xs, bs, prm, bprm, u, dt, out) -> status: fa_fm_step_out, arrays checked"},
    {"bias_step", (PyCFunction)(void (*)(void))fa_py_bias_step, METH_FASTCALL,
     "bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt) -> (bx, by, bz, gate status)"},
    {"bias_predict", (PyCFunction)(void (*)(void))fa_py_bias_predict, METH_FASTCALL,
     "bias_predict(a, p, has_gyro, gx, gy, gz, dt) -> None"},
    {"bias_update", (PyCFunction)(void (*)(void))fa_py_bias_update, METH_FASTCALL,
     "bias_update(a, p, mx, my, mz, dt, gx, gy, gz) -> gate status"},
    /* the other estimators' entries (issue 15) below, one block per method */
    /* (filters) */
    {"ekf_step", (PyCFunction)(void (*)(void))fa_py_ekf_step, METH_FASTCALL,
     "ekf_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_ekf_step, arrays checked"},
    {"ekf_step_out", (PyCFunction)(void (*)(void))fa_py_ekf_step_out, METH_FASTCALL,
     "ekf_step_out(xs, bs, prm, bprm, u, dt, out) -> status: fa_ekf_step_out, arrays checked"},
    {"sr_step", (PyCFunction)(void (*)(void))fa_py_sr_step, METH_FASTCALL,
     "sr_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_sr_step, arrays checked"},
    {"sr_step_out", (PyCFunction)(void (*)(void))fa_py_sr_step_out, METH_FASTCALL,
     "sr_step_out(xs, bs, prm, bprm, u, dt, out) -> status: fa_sr_step_out, arrays checked"},
    {"cf_step", (PyCFunction)(void (*)(void))fa_py_cf_step, METH_FASTCALL,
     "cf_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_cf_step, arrays checked"},
    {"cf_step_out", (PyCFunction)(void (*)(void))fa_py_cf_step_out, METH_FASTCALL,
     "cf_step_out(xs, bs, prm, bprm, u, dt, out) -> status: fa_cf_step_out, arrays checked"},
    {"necf_step", (PyCFunction)(void (*)(void))fa_py_necf_step, METH_FASTCALL,
     "necf_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_necf_step, arrays checked"},
    {"necf_step_out", (PyCFunction)(void (*)(void))fa_py_necf_step_out, METH_FASTCALL,
     "necf_step_out(xs, bs, prm, bprm, u, dt, out) -> status: fa_necf_step_out, arrays checked"},
    /* (necf) */
    /* (fmq) */
    /* (image) */
    /* (lanes) */
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef fa_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The fieldahrs C kernel (fmu_src/native/); fieldahrs.native loads it (ctypes, and fm_step here).", -1,
    fa_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kernel(void)
{
    return PyModule_Create(&fa_module);
}
