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
 * ekf_step, sr_step, cf_step, necf_step and their _step_out: the same two entries on each
 *     method's vectors (one pair of functions, FA__METHOD_ENTRIES); fmq_step, fmq_step_out on
 *     FMQ's eight.
 * bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt) -> (bx, by, bz, gate status)
 * bias_predict(a, p, has_gyro, gx, gy, gz, dt) -> None
 * bias_update(a, p, mx, my, mz, dt, gx, gy, gz) -> gate status
 *     the bias filter's entries (MagBiasKF), a and p checked.
 * None releases the GIL: a step is too short for releasing it to pay. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stddef.h>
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
        } else if (PyErr_ExceptionMatches(PyExc_TypeError)) { /* no buffer at all (a list, a tuple) */
            PyErr_Clear();
            PyErr_Format(PyExc_TypeError, "%s must be a float64 vector (fieldahrs.native.vector or a numpy array), got %.200s",
                         name, Py_TYPE(o)->tp_name);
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

/* every method's entries on its four vectors (FMQ has eight: below): <m>_step(xs, bs, prm, bprm,
 * gx, ..., dt) and <m>_step_out(xs, bs, prm, bprm, u, dt, out), the arrays checked, on the
 * method's state and parameter sizes */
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
FA__METHOD_ENTRIES(fm, FM_STATE_SIZE, FM_PARAM_SIZE)
FA__METHOD_ENTRIES(ekf, FM_STATE_SIZE, EKF_PARAM_SIZE)
FA__METHOD_ENTRIES(sr, FM_STATE_SIZE, EKF_PARAM_SIZE)
FA__METHOD_ENTRIES(cf, CF_STATE_SIZE, CF_PARAM_SIZE)
FA__METHOD_ENTRIES(necf, NECF_STATE_SIZE, NECF_PARAM_SIZE)
#undef FA__METHOD_ENTRIES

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

/* ------------------------------------------------------------------ (stepper) FM.step */
/* Stepper(xs, bs, prm, bprm, owner_dict, method=1): the method's step entry (fa_fm_step, fa_ekf_step,
 * fa_cf_step, fa_necf_step, fa_sr_step by the FMU's method number) bound to four checked buffers (held while
 * the Stepper lives).  stepper(gyro, acc, mag, dt) -> (roll, pitch, yaw) unpacks the three
 * 3-sequences (any sequence of numbers, as FM.step's tuple unpacking and float()), takes dt as
 * front.as_dt (NaN if it is not a number), steps, and stores the status as owner_dict["status"]
 * (FM.step's self.status, without a Python frame) and in the attribute .status. */
typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    Py_buffer b[4];
    int nbuf;
    PyObject *dict;
    int status;
    fa_step_fn step;
} fa_Stepper;

/* the methods a Stepper steps, by the FMU's method number: the step entry and the sizes of the
 * state and parameter vectors (FMQ, 6, has more vectors: not here) */
static const struct {
    fa_step_fn step;
    Py_ssize_t xs, prm;
} fa_stepper_methods[6] = {{NULL, 0, 0},
                           {fa_fm_step, FM_STATE_SIZE, FM_PARAM_SIZE},
                           {fa_ekf_step, FM_STATE_SIZE, EKF_PARAM_SIZE},
                           {fa_cf_step, CF_STATE_SIZE, CF_PARAM_SIZE},
                           {fa_necf_step, NECF_STATE_SIZE, NECF_PARAM_SIZE},
                           {fa_sr_step, FM_STATE_SIZE, EKF_PARAM_SIZE}};

static PyObject *fa_status_key = NULL;

static int fa_get_xyz(PyObject *o, double d[3], const char *name)
{
    PyObject *seq = PySequence_Fast(o, name);
    Py_ssize_t i;
    if (seq == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(seq) != 3) {
        PyErr_Format(PyExc_ValueError, "%s must have 3 components, got %zd", name, PySequence_Fast_GET_SIZE(seq));
        Py_DECREF(seq);
        return -1;
    }
    for (i = 0; i < 3; i++) {
        PyObject *v = PySequence_Fast_GET_ITEM(seq, i);
        if (PyFloat_CheckExact(v)) {
            d[i] = PyFloat_AS_DOUBLE(v);
        } else {
            PyObject *f = PyNumber_Float(v); /* float(v), as FM.step */
            if (f == NULL) {
                Py_DECREF(seq);
                return -1;
            }
            d[i] = PyFloat_AS_DOUBLE(f);
            Py_DECREF(f);
        }
    }
    Py_DECREF(seq);
    return 0;
}

static double fa_as_dt(PyObject *o)
{
    PyObject *f;
    double dt;
    if (PyFloat_CheckExact(o))
        return PyFloat_AS_DOUBLE(o);
    f = PyNumber_Float(o);
    if (f == NULL) {
        if (PyErr_ExceptionMatches(PyExc_TypeError) || PyErr_ExceptionMatches(PyExc_ValueError)) {
            PyErr_Clear();
            return Py_NAN;
        }
        return -1.0; /* another error: propagated (PyErr_Occurred) */
    }
    dt = PyFloat_AS_DOUBLE(f);
    Py_DECREF(f);
    return dt;
}

static PyObject *fa_stepper_call(PyObject *self_, PyObject *const *args, size_t nargsf, PyObject *kwnames)
{
    fa_Stepper *self = (fa_Stepper *)self_;
    double g[3], a[3], m[3], dt;
    double *xs;
    PyObject *st;
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
    if (nargs != 4 || (kwnames && PyTuple_GET_SIZE(kwnames))) {
        PyErr_SetString(PyExc_TypeError, "step takes 4 positional arguments (gyro, acc, mag, dt)");
        return NULL;
    }
    if (fa_get_xyz(args[0], g, "gyro") < 0 || fa_get_xyz(args[1], a, "acc") < 0 || fa_get_xyz(args[2], m, "mag") < 0)
        return NULL;
    dt = fa_as_dt(args[3]);
    if (dt == -1.0 && PyErr_Occurred())
        return NULL;
    xs = (double *)self->b[0].buf;
    self->status = self->step(xs, (double *)self->b[1].buf, (const double *)self->b[2].buf,
                              (const double *)self->b[3].buf, g[0], g[1], g[2], a[0], a[1], a[2], m[0], m[1], m[2], dt);
    if (self->dict != NULL) {
        st = PyLong_FromLong(self->status);
        if (st == NULL || PyDict_SetItem(self->dict, fa_status_key, st) < 0) {
            Py_XDECREF(st);
            return NULL;
        }
        Py_DECREF(st);
    }
    return Py_BuildValue("(ddd)", xs[0], xs[1], xs[2]);
}

static int fa_stepper_clear(fa_Stepper *self)
{
    Py_CLEAR(self->dict);
    return 0;
}

static int fa_stepper_traverse(fa_Stepper *self, visitproc visit, void *arg)
{
    int i;
    Py_VISIT(self->dict);
    for (i = 0; i < self->nbuf; i++)
        Py_VISIT(self->b[i].obj);
    return 0;
}

static void fa_stepper_dealloc(fa_Stepper *self)
{
    int i;
    PyObject_GC_UnTrack(self);
    for (i = 0; i < self->nbuf; i++)
        PyBuffer_Release(&self->b[i]);
    self->nbuf = 0;
    fa_stepper_clear(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *fa_stepper_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
    Py_ssize_t sizes[4] = {FM_STATE_SIZE, BIAS_STATE_SIZE, FM_PARAM_SIZE, BIAS_PARAM_SIZE};
    static const char *names[4] = {"xs", "bs", "prm", "bprm"};
    PyObject *o[4], *dict = Py_None;
    fa_Stepper *self;
    int i, method = 1;
    if (kw && PyDict_GET_SIZE(kw)) {
        PyErr_SetString(PyExc_TypeError, "Stepper takes positional arguments only");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "OOOO|Oi:Stepper", &o[0], &o[1], &o[2], &o[3], &dict, &method))
        return NULL;
    if (dict != Py_None && !PyDict_Check(dict)) {
        PyErr_SetString(PyExc_TypeError, "owner_dict must be a dict or None");
        return NULL;
    }
    if (method < 1 || method > 5) {
        PyErr_Format(PyExc_ValueError, "method must be 1 (FM), 2 (EKF), 3 (CF), 4 (NECF) or 5 (SR), got %d", method);
        return NULL;
    }
    sizes[0] = fa_stepper_methods[method].xs;
    sizes[2] = fa_stepper_methods[method].prm;
    self = (fa_Stepper *)type->tp_alloc(type, 0);
    if (self == NULL)
        return NULL;
    self->vectorcall = fa_stepper_call;
    self->step = fa_stepper_methods[method].step;
    for (i = 0; i < 4; i++) {
        if (fa_get_vector(o[i], &self->b[i], sizes[i], i < 2, names[i]) < 0) {
            Py_DECREF(self);
            return NULL;
        }
        self->nbuf = i + 1;
    }
    if (self->b[0].buf == self->b[1].buf) {
        Py_DECREF(self);
        PyErr_SetString(PyExc_ValueError, "xs and bs must be different arrays");
        return NULL;
    }
    if (dict != Py_None) {
        Py_INCREF(dict);
        self->dict = dict;
    }
    return (PyObject *)self;
}

static PyObject *fa_stepper_get(fa_Stepper *self, void *which)
{
    int i = (int)(intptr_t)which;
    if (i == 4)
        return PyLong_FromLong(self->status);
    Py_INCREF(self->b[i].obj);
    return self->b[i].obj;
}

static PyGetSetDef fa_stepper_getset[] = {
    {"xs", (getter)fa_stepper_get, NULL, "the FM state vector it steps", (void *)0},
    {"bs", (getter)fa_stepper_get, NULL, "the bias-filter state vector", (void *)1},
    {"prm", (getter)fa_stepper_get, NULL, "the FM parameter vector", (void *)2},
    {"bprm", (getter)fa_stepper_get, NULL, "the bias-filter parameter vector", (void *)3},
    {"status", (getter)fa_stepper_get, NULL, "status bits of the last step", (void *)4},
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject fa_StepperType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "fieldahrs._kernel.Stepper",
    .tp_basicsize = sizeof(fa_Stepper),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_doc = "Stepper(xs, bs, prm, bprm, owner_dict=None, method=1): the method's step (1 FM, 2 EKF, 3 CF, 4 NECF, "
              "5 SR) bound to four checked vectors; "
              "stepper(gyro, acc, mag, dt) -> (roll, pitch, yaw), the status into owner_dict['status']",
    .tp_new = fa_stepper_new,
    .tp_dealloc = (destructor)fa_stepper_dealloc,
    .tp_traverse = (traverseproc)fa_stepper_traverse,
    .tp_clear = (inquiry)fa_stepper_clear,
    .tp_vectorcall_offset = offsetof(fa_Stepper, vectorcall),
    .tp_call = PyVectorcall_Call,
    .tp_getset = fa_stepper_getset,
};
/* (end of stepper) */

/* ------------------------------------------------------------------ (lanes) BatchFM */
/* a C-contiguous buffer of n items of 8 bytes ('d': float64, 'q': int64), any shape */
static int fa_get_items(PyObject *o, Py_buffer *b, Py_ssize_t n, int writeable, char kind, const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writeable ? PyBUF_WRITABLE : 0);
    const char *f;
    int ok;
    if (PyObject_GetBuffer(o, b, flags) < 0) {
        if (PyErr_ExceptionMatches(PyExc_BufferError) || PyErr_ExceptionMatches(PyExc_ValueError)) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s must be a C-contiguous%s array", name, writeable ? ", writeable" : "");
        }
        return -1;
    }
    f = b->format ? b->format : "?";
    if (*f == '@' || *f == '=' || *f == '<')
        f++;
    ok = b->itemsize == 8 && (kind == 'd' ? (f[0] == 'd') : (f[0] == 'q' || f[0] == 'l')) && f[1] == '\0' &&
         (kind != 'd' || fa_native_double(b->format));
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "%s must have dtype %s, got format %s", name, kind == 'd' ? "float64" : "int64",
                     b->format ? b->format : "?");
    } else if (b->len != n * 8) {
        PyErr_Format(PyExc_ValueError, "%s must hold %zd numbers, got %zd", name, n, b->len / 8);
    } else if (((uintptr_t)b->buf) % 8 != 0) {
        PyErr_Format(PyExc_ValueError, "%s must be aligned", name);
    } else {
        return 0;
    }
    PyBuffer_Release(b);
    return -1;
}

/* fm_lanes(W, prm, bprm, gyro, acc, mag, dt, status) -> None: fa_fm_lanes, M = len(status), W
 * ceil(M / FA_LANE_BLOCK) blocks of FA_LANE_ROW x FA_LANE_BLOCK numbers */
static PyObject *fa_py_fm_lanes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *names[7] = {"W", "prm", "bprm", "gyro", "acc", "mag", "status"};
    static const int argpos[7] = {0, 1, 2, 3, 4, 5, 7};
    static const int writeable[7] = {1, 0, 0, 0, 0, 0, 1};
    static const char kinds[7] = {'d', 'd', 'd', 'd', 'd', 'd', 'q'};
    Py_buffer b[7], sb;
    Py_ssize_t M, n[7];
    double dt;
    int i;
    (void)self;
    if (nargs != 8) {
        PyErr_Format(PyExc_TypeError, "fm_lanes takes 8 arguments (%zd given)", nargs);
        return NULL;
    }
    dt = PyFloat_AsDouble(args[6]);
    if (dt == -1.0 && PyErr_Occurred())
        return NULL;
    if (PyObject_GetBuffer(args[7], &sb, PyBUF_ND) < 0)
        return NULL;
    M = sb.len / 8;
    PyBuffer_Release(&sb);
    n[0] = FA_LANE_ROW * FA_LANE_BLOCK * ((M + FA_LANE_BLOCK - 1) / FA_LANE_BLOCK);
    n[1] = FM_PARAM_SIZE;
    n[2] = BIAS_PARAM_SIZE;
    n[3] = n[4] = n[5] = 3 * M;
    n[6] = M;
    for (i = 0; i < 7; i++) {
        if (fa_get_items(args[argpos[i]], &b[i], n[i], writeable[i], kinds[i], names[i]) < 0) {
            while (i-- > 0)
                PyBuffer_Release(&b[i]);
            return NULL;
        }
    }
    Py_BEGIN_ALLOW_THREADS
    fa_fm_lanes((double *)b[0].buf, (int64_t)M, (const double *)b[1].buf, (const double *)b[2].buf,
                (const double *)b[3].buf, (const double *)b[4].buf, (const double *)b[5].buf, dt,
                (int64_t *)b[6].buf);
    Py_END_ALLOW_THREADS
    for (i = 0; i < 7; i++)
        PyBuffer_Release(&b[i]);
    Py_RETURN_NONE;
}
/* (end of lanes) */

/* fmq: fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status and
 * fmq_step_out(xs, es, rs, bs, prm, eprm, rprm, bprm, u, dt, out) -> status, every buffer checked
 * (fa_get_vector), the four states and out pairwise distinct */
static const Py_ssize_t fa_fmq_sizes[8] = {FMQ_STATE_SIZE, ELLIPSOID_STATE_SIZE, REST_STATE_SIZE, BIAS_STATE_SIZE,
                                           FMQ_PARAM_SIZE, ELLIPSOID_PARAM_SIZE, REST_PARAM_SIZE, BIAS_PARAM_SIZE};
static const char *fa_fmq_names[8] = {"xs", "es", "rs", "bs", "prm", "eprm", "rprm", "bprm"};

/* the 8 vectors of an FMQ call from args[0..7], checked; 0 or -1 (nothing held on failure) */
static int fa_get_fmq(PyObject *const *args, Py_buffer b[8])
{
    int i, j;
    for (i = 0; i < 8; i++) {
        if (fa_get_vector(args[i], &b[i], fa_fmq_sizes[i], i < 4, fa_fmq_names[i]) < 0) {
            while (i-- > 0)
                PyBuffer_Release(&b[i]);
            return -1;
        }
    }
    for (i = 0; i < 4; i++)
        for (j = i + 1; j < 4; j++)
            if (b[i].buf == b[j].buf) {
                for (i = 0; i < 8; i++)
                    PyBuffer_Release(&b[i]);
                PyErr_SetString(PyExc_ValueError, "xs, es, rs and bs must be different arrays");
                return -1;
            }
    return 0;
}

static PyObject *fa_py_fmq_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[8];
    double d[10];
    int i, st;
    (void)self;
    if (nargs != 18) {
        PyErr_Format(PyExc_TypeError, "fmq_step takes 18 arguments (%zd given)", nargs);
        return NULL;
    }
    if (fa_get_doubles(args + 8, d) < 0)
        return NULL;
    if (fa_get_fmq(args, b) < 0)
        return NULL;
    st = fa_fmq_step((double *)b[0].buf, (double *)b[1].buf, (double *)b[2].buf, (double *)b[3].buf,
                     (const double *)b[4].buf, (const double *)b[5].buf, (const double *)b[6].buf,
                     (const double *)b[7].buf, d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9]);
    for (i = 0; i < 8; i++)
        PyBuffer_Release(&b[i]);
    return PyLong_FromLong(st);
}

static PyObject *fa_py_fmq_step_out(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[8], bu, bo;
    double dt;
    int i, st;
    (void)self;
    if (nargs != 11) {
        PyErr_Format(PyExc_TypeError, "fmq_step_out takes 11 arguments (%zd given)", nargs);
        return NULL;
    }
    dt = PyFloat_AsDouble(args[9]);
    if (dt == -1.0 && PyErr_Occurred())
        return NULL;
    if (fa_get_fmq(args, b) < 0)
        return NULL;
    if (fa_get_vector(args[8], &bu, 9, 0, "u") < 0) {
        for (i = 0; i < 8; i++)
            PyBuffer_Release(&b[i]);
        return NULL;
    }
    if (fa_get_vector(args[10], &bo, FMQ_OUTPUT_SIZE, 1, "out") < 0) {
        for (i = 0; i < 8; i++)
            PyBuffer_Release(&b[i]);
        PyBuffer_Release(&bu);
        return NULL;
    }
    for (i = 0; i < 4; i++)
        if (bo.buf == b[i].buf)
            break;
    if (i < 4) {
        for (i = 0; i < 8; i++)
            PyBuffer_Release(&b[i]);
        PyBuffer_Release(&bu);
        PyBuffer_Release(&bo);
        PyErr_SetString(PyExc_ValueError, "out must not be a state vector");
        return NULL;
    }
    st = fa_fmq_step_out((double *)b[0].buf, (double *)b[1].buf, (double *)b[2].buf, (double *)b[3].buf,
                         (const double *)b[4].buf, (const double *)b[5].buf, (const double *)b[6].buf,
                         (const double *)b[7].buf, (const double *)bu.buf, dt, (double *)bo.buf);
    for (i = 0; i < 8; i++)
        PyBuffer_Release(&b[i]);
    PyBuffer_Release(&bu);
    PyBuffer_Release(&bo);
    return PyLong_FromLong(st);
}
/* (end of fmq entries) */

/* ------------------------------------------------------------------ (vector) the state vectors */
/* Vector(values): n float64 in one object, what fieldahrs.native.vector returns with the kernel: the
 * buffer protocol (format "d", one dimension, writeable) for the entries above and ctypes; an index
 * gives a float, a slice a new Vector (a copy; numpy's is a view); assignment of a float to an index,
 * or of any sequence of numbers of the slice's length to a slice (all converted first: a bad one
 * leaves the vector unchanged), as a numpy array's; len, iteration, ==, tolist(), tobytes(), pickle
 * and copy.  Its size is fixed. */
typedef struct {
    PyObject_VAR_HEAD
    Py_ssize_t itemsize; /* 8: the buffer's strides */
    double d[1];
} fa_Vector;

static PyTypeObject fa_VectorType;

static fa_Vector *fa_vector_alloc(Py_ssize_t n)
{
    fa_Vector *v = PyObject_NewVar(fa_Vector, &fa_VectorType, n);
    if (v != NULL)
        v->itemsize = sizeof(double);
    return v;
}

/* the numbers of a sequence (or iterable) as a new array of doubles; *n its length */
static double *fa_doubles_of(PyObject *o, Py_ssize_t *n, const char *what)
{
    PyObject *seq = PySequence_Fast(o, what);
    Py_ssize_t i, len;
    double *d;
    if (seq == NULL)
        return NULL;
    len = PySequence_Fast_GET_SIZE(seq);
    d = PyMem_Malloc((len ? len : 1) * sizeof(double));
    if (d == NULL) {
        Py_DECREF(seq);
        PyErr_NoMemory();
        return NULL;
    }
    for (i = 0; i < len; i++) {
        d[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
        if (d[i] == -1.0 && PyErr_Occurred()) {
            PyMem_Free(d);
            Py_DECREF(seq);
            return NULL;
        }
    }
    Py_DECREF(seq);
    *n = len;
    return d;
}

static PyObject *fa_vector_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
    PyObject *values;
    Py_ssize_t n;
    double *d;
    fa_Vector *v;
    (void)type;
    if ((kw && PyDict_GET_SIZE(kw)) || !PyArg_ParseTuple(args, "O:Vector", &values))
        return NULL;
    d = fa_doubles_of(values, &n, "Vector takes a sequence of numbers");
    if (d == NULL)
        return NULL;
    v = fa_vector_alloc(n);
    if (v != NULL)
        memcpy(v->d, d, n * sizeof(double));
    PyMem_Free(d);
    return (PyObject *)v;
}

static Py_ssize_t fa_vector_len(fa_Vector *self)
{
    return Py_SIZE(self);
}

static PyObject *fa_vector_item(fa_Vector *self, Py_ssize_t i)
{
    if (i < 0 || i >= Py_SIZE(self)) {
        PyErr_SetString(PyExc_IndexError, "Vector index out of range");
        return NULL;
    }
    return PyFloat_FromDouble(self->d[i]);
}

static PyObject *fa_vector_list(fa_Vector *self, Py_ssize_t start, Py_ssize_t step, Py_ssize_t n)
{
    PyObject *l = PyList_New(n), *f;
    Py_ssize_t k;
    if (l == NULL)
        return NULL;
    for (k = 0; k < n; k++) {
        f = PyFloat_FromDouble(self->d[start + k * step]);
        if (f == NULL) {
            Py_DECREF(l);
            return NULL;
        }
        PyList_SET_ITEM(l, k, f);
    }
    return l;
}

static PyObject *fa_vector_subscript(fa_Vector *self, PyObject *key)
{
    Py_ssize_t i, n, start, stop, step;
    fa_Vector *v;
    if (PyIndex_Check(key)) {
        i = PyNumber_AsSsize_t(key, PyExc_IndexError);
        if (i == -1 && PyErr_Occurred())
            return NULL;
        if (i < 0)
            i += Py_SIZE(self);
        return fa_vector_item(self, i);
    }
    if (PySlice_Check(key)) {
        if (PySlice_Unpack(key, &start, &stop, &step) < 0)
            return NULL;
        n = PySlice_AdjustIndices(Py_SIZE(self), &start, &stop, step);
        v = fa_vector_alloc(n);
        for (i = 0; v != NULL && i < n; i++)
            v->d[i] = self->d[start + i * step];
        return (PyObject *)v;
    }
    PyErr_Format(PyExc_TypeError, "Vector indices must be integers or slices, not %.200s", Py_TYPE(key)->tp_name);
    return NULL;
}

static int fa_vector_ass_subscript(fa_Vector *self, PyObject *key, PyObject *value)
{
    Py_ssize_t i, start, stop, step, n, len;
    double *d, x;
    if (value == NULL) {
        PyErr_SetString(PyExc_TypeError, "a Vector's items cannot be deleted (its size is fixed)");
        return -1;
    }
    if (PyIndex_Check(key)) {
        i = PyNumber_AsSsize_t(key, PyExc_IndexError);
        if (i == -1 && PyErr_Occurred())
            return -1;
        if (i < 0)
            i += Py_SIZE(self);
        if (i < 0 || i >= Py_SIZE(self)) {
            PyErr_SetString(PyExc_IndexError, "Vector assignment index out of range");
            return -1;
        }
        x = PyFloat_AsDouble(value);
        if (x == -1.0 && PyErr_Occurred())
            return -1;
        self->d[i] = x;
        return 0;
    }
    if (!PySlice_Check(key)) {
        PyErr_Format(PyExc_TypeError, "Vector indices must be integers or slices, not %.200s", Py_TYPE(key)->tp_name);
        return -1;
    }
    if (PySlice_Unpack(key, &start, &stop, &step) < 0)
        return -1;
    n = PySlice_AdjustIndices(Py_SIZE(self), &start, &stop, step);
    d = fa_doubles_of(value, &len, "a Vector slice takes a sequence of numbers");
    if (d == NULL)
        return -1;
    if (len != n) {
        PyMem_Free(d);
        PyErr_Format(PyExc_ValueError, "cannot assign %zd numbers to a Vector slice of %zd (its size is fixed)", len, n);
        return -1;
    }
    for (i = 0; i < n; i++)
        self->d[start + i * step] = d[i];
    PyMem_Free(d);
    return 0;
}

static int fa_vector_getbuffer(fa_Vector *self, Py_buffer *view, int flags)
{
    view->buf = (void *)self->d;
    view->obj = (PyObject *)self;
    Py_INCREF(self);
    view->len = Py_SIZE(self) * (Py_ssize_t)sizeof(double);
    view->readonly = 0;
    view->ndim = 1;
    view->itemsize = sizeof(double);
    view->suboffsets = NULL;
    view->shape = (flags & PyBUF_ND) == PyBUF_ND ? &((PyVarObject *)self)->ob_size : NULL;
    view->strides = (flags & PyBUF_STRIDES) == PyBUF_STRIDES ? &self->itemsize : NULL;
    view->format = (flags & PyBUF_FORMAT) == PyBUF_FORMAT ? "d" : NULL;
    view->internal = NULL;
    return 0;
}

static PyObject *fa_vector_tolist(fa_Vector *self, PyObject *unused)
{
    (void)unused;
    return fa_vector_list(self, 0, 1, Py_SIZE(self));
}

static PyObject *fa_vector_tobytes(fa_Vector *self, PyObject *unused)
{
    (void)unused;
    return PyBytes_FromStringAndSize((const char *)self->d, Py_SIZE(self) * (Py_ssize_t)sizeof(double));
}

static PyObject *fa_vector_reduce(fa_Vector *self, PyObject *unused)
{
    PyObject *l = fa_vector_tolist(self, unused);
    if (l == NULL)
        return NULL;
    return Py_BuildValue("(O(N))", (PyObject *)Py_TYPE(self), l);
}

static PyObject *fa_vector_richcompare(PyObject *a, PyObject *b, int op)
{
    Py_ssize_t i, n;
    int eq = 1;
    if ((op != Py_EQ && op != Py_NE) || !PyObject_TypeCheck(b, &fa_VectorType))
        Py_RETURN_NOTIMPLEMENTED;
    n = Py_SIZE(a);
    if (n != Py_SIZE(b))
        eq = 0;
    for (i = 0; eq && i < n; i++)
        eq = ((fa_Vector *)a)->d[i] == ((fa_Vector *)b)->d[i];
    if ((op == Py_EQ) == eq)
        Py_RETURN_TRUE;
    Py_RETURN_FALSE;
}

static PyObject *fa_vector_repr(fa_Vector *self)
{
    PyObject *l = fa_vector_tolist(self, NULL), *r;
    if (l == NULL)
        return NULL;
    r = PyUnicode_FromFormat("Vector(%R)", l);
    Py_DECREF(l);
    return r;
}

static PySequenceMethods fa_vector_as_sequence = {
    .sq_length = (lenfunc)fa_vector_len,
    .sq_item = (ssizeargfunc)fa_vector_item,
};

static PyMappingMethods fa_vector_as_mapping = {
    .mp_length = (lenfunc)fa_vector_len,
    .mp_subscript = (binaryfunc)fa_vector_subscript,
    .mp_ass_subscript = (objobjargproc)fa_vector_ass_subscript,
};

static PyBufferProcs fa_vector_as_buffer = {
    .bf_getbuffer = (getbufferproc)fa_vector_getbuffer,
    .bf_releasebuffer = NULL,
};

static PyMethodDef fa_vector_methods[] = {
    {"tolist", (PyCFunction)fa_vector_tolist, METH_NOARGS, "the numbers as a list of floats"},
    {"tobytes", (PyCFunction)fa_vector_tobytes, METH_NOARGS, "the numbers as bytes (native float64)"},
    {"__reduce__", (PyCFunction)fa_vector_reduce, METH_NOARGS, "pickle and copy"},
    {NULL, NULL, 0, NULL}};

static PyTypeObject fa_VectorType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "fieldahrs._kernel.Vector",
    .tp_basicsize = offsetof(fa_Vector, d),
    .tp_itemsize = sizeof(double),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Vector(values): a fixed-size vector of float64 (fieldahrs.native.vector), with the buffer protocol; "
              "indexing and slice assignment as a numpy array's (a slice is a copy)",
    .tp_new = fa_vector_new,
    .tp_repr = (reprfunc)fa_vector_repr,
    .tp_richcompare = fa_vector_richcompare,
    .tp_as_sequence = &fa_vector_as_sequence,
    .tp_as_mapping = &fa_vector_as_mapping,
    .tp_as_buffer = &fa_vector_as_buffer,
    .tp_methods = fa_vector_methods,
};
/* (end of vector) */

/* abi() -> (version, (FM_STATE_SIZE, FM_PARAM_SIZE, BIAS_STATE_SIZE, BIAS_PARAM_SIZE, FM_OUTPUT_SIZE)):
 * fa_kernel_abi, for fieldahrs.native's staleness check */
static PyObject *fa_py_abi(PyObject *self, PyObject *unused)
{
    int sizes[5];
    int version = fa_kernel_abi(sizes);
    (void)self;
    (void)unused;
    return Py_BuildValue("(i(iiiii))", version, sizes[0], sizes[1], sizes[2], sizes[3], sizes[4]);
}

static PyMethodDef fa_methods[] = {
    {"abi", (PyCFunction)fa_py_abi, METH_NOARGS, "abi() -> (kernel version, (the five vector sizes))"},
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
    /* the other estimators' entries below, one block per method */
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
    {"fmq_step", (PyCFunction)(void (*)(void))fa_py_fmq_step, METH_FASTCALL,
     "fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_fmq_step"},
    {"fmq_step_out", (PyCFunction)(void (*)(void))fa_py_fmq_step_out, METH_FASTCALL,
     "fmq_step_out(xs, es, rs, bs, prm, eprm, rprm, bprm, u, dt, out) -> status: fa_fmq_step_out"},
    /* (image) */
    /* (lanes) */
    {"fm_lanes", (PyCFunction)(void (*)(void))fa_py_fm_lanes, METH_FASTCALL,
     "fm_lanes(W, prm, bprm, gyro, acc, mag, dt, status) -> None: fa_fm_lanes on M = len(status) runs (W in blocks), checked"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef fa_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The fieldahrs C kernel (fmu_src/native/); fieldahrs.native loads it (ctypes, and fm_step here).", -1,
    fa_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kernel(void)
{
    PyObject *m;
    if (PyType_Ready(&fa_StepperType) < 0 || PyType_Ready(&fa_VectorType) < 0)
        return NULL;
    fa_status_key = PyUnicode_InternFromString("status");
    if (fa_status_key == NULL)
        return NULL;
    m = PyModule_Create(&fa_module);
    if (m == NULL)
        return NULL;
    Py_INCREF(&fa_StepperType);
    if (PyModule_AddObject(m, "Stepper", (PyObject *)&fa_StepperType) < 0) {
        Py_DECREF(&fa_StepperType);
        Py_DECREF(m);
        return NULL;
    }
    Py_INCREF(&fa_VectorType);
    if (PyModule_AddObject(m, "Vector", (PyObject *)&fa_VectorType) < 0) {
        Py_DECREF(&fa_VectorType);
        Py_DECREF(m);
        return NULL;
    }
    /* fm_lanes's layout (BatchFM's blocks), for fieldahrs.native's staleness check */
    if (PyModule_AddIntConstant(m, "LANE_BLOCK", FA_LANE_BLOCK) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
