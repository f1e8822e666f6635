/* The Python extension module of the C kernel, fieldahrs._kernel: the one binding of the kernel
 * (fieldahrs.native calls nothing else).  This file holds the argument checks every entry uses, the
 * types Stepper (FM.step's per-sample call) and Vector (the state and parameter vectors) and the
 * module; pyentries.c the kernel's entries, each array argument checked here (fa_py_array).  None
 * but the whole-run and lane entries releases the GIL: a step is too short for releasing it to pay. */
#include "pymodule.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* ------------------------------------------------------------------ (checks) the arguments */
/* whether a buffer's format is one item of kind ('d' float64, 'q' int64) in native byte order */
static int fa_native_format(const char *f, char kind)
{
    const uint16_t one = 1;
    int little = *(const unsigned char *)&one == 1;
    if (!f)
        return 0;
    if (*f == '@' || *f == '=' || (*f == '<' && little) || (*f == '>' && !little))
        f++;
    if (f[0] == '\0' || f[1] != '\0')
        return 0;
    return kind == 'd' ? f[0] == 'd' : (f[0] == 'q' || f[0] == 'l');
}

/* "(N, 3)", "(57,)": a shape for a message, -1 as N */
static void fa_shape_text(char *s, size_t cap, int ndim, const Py_ssize_t *shape)
{
    size_t k = 0;
    int i;
    s[k++] = '(';
    for (i = 0; i < ndim && k + 24 < cap; i++) {
        if (shape[i] < 0)
            k += (size_t)snprintf(s + k, cap - k, "%sN", i ? ", " : "");
        else
            k += (size_t)snprintf(s + k, cap - k, "%s%lld", i ? ", " : "", (long long)shape[i]);
    }
    snprintf(s + k, cap - k, "%s)", ndim == 1 ? "," : "");
}

static int fa_shape_fits(const Py_buffer *b, int ndim, const Py_ssize_t *shape)
{
    int i;
    if (b->ndim != ndim || (ndim && b->shape == NULL))
        return 0;
    for (i = 0; i < ndim; i++)
        if (shape[i] >= 0 && b->shape[i] != shape[i])
            return 0;
    return 1;
}

int fa_py_array(PyObject *o, Py_buffer *b, const char *name, char kind, int ndim, Py_ssize_t *shape, int writeable)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writeable ? PyBUF_WRITABLE : 0);
    const char *dtype = kind == 'd' ? "float64" : "int64";
    char want[80], got[80];
    int i;
    if (PyObject_GetBuffer(o, b, flags) < 0) {
        if (PyErr_ExceptionMatches(PyExc_BufferError) || PyErr_ExceptionMatches(PyExc_ValueError)) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s must be a C-contiguous%s %s array", name,
                         writeable ? ", writeable" : "", dtype);
        } else if (PyErr_ExceptionMatches(PyExc_TypeError)) { /* no buffer at all (a list, a tuple) */
            PyErr_Clear();
            PyErr_Format(PyExc_TypeError, "%s must be a %s %s (%s), got %.200s", name, dtype,
                         ndim == 1 ? "vector" : "array",
                         kind == 'd' && ndim == 1 ? "fieldahrs.native.vector or a numpy array" : "a numpy array",
                         Py_TYPE(o)->tp_name);
        }
        return -1;
    }
    if (b->itemsize != 8 || !fa_native_format(b->format, kind)) {
        PyErr_Format(PyExc_TypeError, "%s must have dtype %s (native byte order), got format %s", name, dtype,
                     b->format ? b->format : "?");
    } else if (ndim == 0 && b->len != shape[0] * 8) {
        PyErr_Format(PyExc_ValueError, "%s must hold %zd numbers, got %zd", name, shape[0], b->len / 8);
    } else if (ndim > 0 && !fa_shape_fits(b, ndim, shape)) {
        fa_shape_text(want, sizeof want, ndim, shape);
        fa_shape_text(got, sizeof got, b->shape ? b->ndim : 0, b->shape);
        PyErr_Format(PyExc_ValueError, "%s must have shape %s, got %s", name, want, got);
    } else if (((uintptr_t)b->buf) % 8 != 0) {
        PyErr_Format(PyExc_ValueError, "%s must be aligned", name);
    } else {
        for (i = 0; i < ndim; i++)
            shape[i] = b->shape[i];
        return 0;
    }
    PyBuffer_Release(b);
    return -1;
}

int fa_py_vector(PyObject *o, Py_buffer *b, Py_ssize_t n, int writeable, const char *name)
{
    return fa_py_array(o, b, name, 'd', 1, &n, writeable);
}

void fa_py_release(Py_buffer *b, int k)
{
    while (k-- > 0)
        PyBuffer_Release(&b[k]);
}

int fa_py_vectors(PyObject *const *args, const fa_py_vec *spec, int k, Py_buffer *b)
{
    int i;
    for (i = 0; i < k; i++) {
        if (fa_py_vector(args[spec[i].arg], &b[i], spec[i].size, spec[i].writeable, spec[i].name) < 0) {
            fa_py_release(b, i);
            return -1;
        }
    }
    return 0;
}

int fa_py_distinct(Py_buffer *b, int k, unsigned mask, const char *msg)
{
    int i, j;
    for (i = 0; i < k; i++)
        for (j = i + 1; j < k; j++)
            if ((mask >> i & 1u) && (mask >> j & 1u) && b[i].buf == b[j].buf) {
                fa_py_release(b, k);
                PyErr_SetString(PyExc_ValueError, msg);
                return -1;
            }
    return 0;
}

int fa_py_doubles(PyObject *const *args, int n, double *d)
{
    int i;
    for (i = 0; i < n; i++) {
        d[i] = PyFloat_AsDouble(args[i]);
        if (d[i] == -1.0 && PyErr_Occurred())
            return -1;
    }
    return 0;
}

int fa_py_flag(PyObject *o, int *flag)
{
    int v = PyObject_IsTrue(o);
    if (v < 0)
        return -1;
    *flag = v;
    return 0;
}

int fa_py_nargs(const char *name, Py_ssize_t nargs, Py_ssize_t want)
{
    if (nargs == want)
        return 0;
    PyErr_Format(PyExc_TypeError, "%s takes %zd arguments (%zd given)", name, want, nargs);
    return -1;
}
/* (end of checks) */

/* ------------------------------------------------------------------ (stepper) FM.step */
/* Stepper(xs, bs, prm, bprm, owner_dict, method=1): the method's step entry (fa_fm_step, fa_ekf_step,
 * fa_cf_step, fa_necf_step, fa_sr_step, ...: the list's, by the FMU's method number) bound to four checked buffers (held while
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

/* the methods a Stepper steps, by the FMU's method number: every method of the list with the four
 * vectors (fieldahrs_methods.h; FMQ has more vectors: not here), its step entry and the sizes of
 * its state and parameter vectors */
static const struct {
    int id;
    const char *name;
    fa_step_fn step;
    Py_ssize_t xs, prm;
} fa_stepper_methods[] = {
#define FA__STEPPER(id, NAME, m, XS, PRM, kind, gyro_bias, doc) FA__STEPPER_##kind(id, #NAME, m, XS, PRM)
#define FA__STEPPER_FA_FLAT(id, name, m, XS, PRM) {id, name, fa_##m##_step, XS, PRM},
#define FA__STEPPER_FA_PLAIN(id, name, m, XS, PRM) {id, name, fa_##m##_step, XS, PRM},
#define FA__STEPPER_FA_OWN(id, name, m, XS, PRM)
    FA_METHODS(FA__STEPPER)
#undef FA__STEPPER
};
#define FA_NSTEPPER ((int)(sizeof fa_stepper_methods / sizeof fa_stepper_methods[0]))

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
    int i, k, method = 1;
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
    for (k = 0; k < FA_NSTEPPER && fa_stepper_methods[k].id != method; k++)
        ;
    if (k == FA_NSTEPPER) {
        char ids[256];
        size_t n = 0;
        for (i = 0; i < FA_NSTEPPER && n < sizeof ids; i++)
            n += (size_t)snprintf(ids + n, sizeof ids - n, "%s%d (%s)", i ? ", " : "", fa_stepper_methods[i].id,
                                  fa_stepper_methods[i].name);
        PyErr_Format(PyExc_ValueError, "method must be one of %s, got %d", ids, method);
        return NULL;
    }
    sizes[0] = fa_stepper_methods[k].xs;
    sizes[2] = fa_stepper_methods[k].prm;
    self = (fa_Stepper *)type->tp_alloc(type, 0);
    if (self == NULL)
        return NULL;
    self->vectorcall = fa_stepper_call;
    self->step = fa_stepper_methods[k].step;
    for (i = 0; i < 4; i++) {
        if (fa_py_vector(o[i], &self->b[i], sizes[i], i < 2, names[i]) < 0) {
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
              "5 SR, and every other method of fieldahrs_methods.h with four vectors) bound to four checked vectors; "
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

/* ------------------------------------------------------------------ (vector) the state vectors */
/* Vector(values): n float64 in one object, what fieldahrs.native.vector returns with the kernel: the
 * buffer protocol (format "d", one dimension, writeable) for the entries (pyentries.c); an index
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

/* every slot's offset, in the layout list's order (fieldahrs_layout.h): fieldahrs.native compares
 * them with fieldahrs.layout's, which reads the list at import, so that a kernel built before the
 * list changed is reported stale even where the vectors' sizes did not move */
#define FA__LAYOUT_V(p, N, n, f, d) FA_##p##_##N,
#define FA__LAYOUT_S(p, N, f, d) FA_##p##_##N,
#define FA__LAYOUT_BLOCK(blk, after, type) FA_LAYOUT_##blk(FA__LAYOUT_V, FA__LAYOUT_S)
static const int fa_layout_offsets[] = {FA_LAYOUT_BLOCKS(FA__LAYOUT_BLOCK)};

/* the tuple of fa_layout_offsets, or NULL (an exception set) */
static PyObject *fa_layout_tuple(void)
{
    Py_ssize_t i, n = (Py_ssize_t)(sizeof fa_layout_offsets / sizeof fa_layout_offsets[0]);
    PyObject *t = PyTuple_New(n);
    for (i = 0; t != NULL && i < n; i++) {
        PyObject *v = PyLong_FromLong(fa_layout_offsets[i]);
        if (v == NULL) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, i, v);
    }
    return t;
}

static PyMethodDef fa_methods[] = {
    {"abi", (PyCFunction)fa_py_abi, METH_NOARGS, "abi() -> (kernel version, (the five vector sizes))"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef fa_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The fieldahrs C kernel (fmu_src/native/), the extension module fieldahrs.native loads.", -1, fa_methods, NULL,
    NULL, NULL, NULL};

/* type as the module's attribute name; 0 or -1 */
static int fa_add_type(PyObject *m, const char *name, PyTypeObject *type)
{
    Py_INCREF(type);
    if (PyModule_AddObject(m, name, (PyObject *)type) < 0) {
        Py_DECREF(type);
        return -1;
    }
    return 0;
}

PyMODINIT_FUNC PyInit__kernel(void)
{
    PyObject *m, *layout = NULL;
    if (PyType_Ready(&fa_StepperType) < 0 || PyType_Ready(&fa_VectorType) < 0)
        return NULL;
    fa_status_key = PyUnicode_InternFromString("status");
    if (fa_status_key == NULL)
        return NULL;
    m = PyModule_Create(&fa_module);
    if (m == NULL)
        return NULL;
    /* LANE_BLOCK: fm_lanes's layout (BatchFM's blocks), LAYOUT the list's offsets, for
     * fieldahrs.native's staleness check */
    if (PyModule_AddFunctions(m, fa_entries) < 0 || fa_add_type(m, "Stepper", &fa_StepperType) < 0 ||
        fa_add_type(m, "Vector", &fa_VectorType) < 0 || PyModule_AddIntConstant(m, "LANE_BLOCK", FA_LANE_BLOCK) < 0 ||
        (layout = fa_layout_tuple()) == NULL || PyModule_AddObject(m, "LAYOUT", layout) < 0) {
        Py_XDECREF(layout);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
