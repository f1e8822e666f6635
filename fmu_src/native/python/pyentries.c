/* The kernel's entries of fieldahrs._kernel (METH_FASTCALL), the one binding fieldahrs.native
 * calls: every array argument checked through the buffer protocol (fa_py_array, pymodule.c;
 * TypeError or ValueError naming it), the states written in place.
 *
 * For each method m of the list with four vectors (fieldahrs_methods.h: fm, ekf, sr, cf, necf, ...),
 * on its four vectors xs, bs, prm, bprm:
 *   <m>_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status
 *   <m>_step_out(xs, bs, prm, bprm, u, dt, out) -> status      u: 9 inputs, out: 13 outputs
 *   <m>_outputs(xs, bs, prm, out) -> None
 *   <m>_run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std) -> None
 *       N = len(gyro); gyro, acc, mag, euler, bias, std (N, 3), quat (N, 4), dts (N,) float64,
 *       status (N,) int64; the GIL released
 * fmq_step, fmq_step_out, fmq_outputs, fmq_run: the same on FMQ's eight vectors xs, es, rs, bs,
 *   prm, eprm, rprm, bprm (fmq_outputs on xs, bs, prm); fmq_reset_state(xs, es, rs, prm, eprm)
 * _fm_bind(xs, bs, prm, bprm) -> (pxs, pbs, pprm, pbprm): fm_step's checks, the addresses;
 *   _fm_step_at(pxs, pbs, pprm, pbprm, gx, ..., dt) -> status on them (fieldahrs.native.Bound,
 *   which keeps the vectors alive)
 * bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt) -> (bx, by, bz, gate status),
 *   bias_predict(a, p, has_gyro, gx, gy, gz, dt), bias_update(a, p, mx, my, mz, dt, gx, gy, gz)
 * ellipsoid_update(s, p, gx, gy, gz, mx, my, mz, dt) -> bool, rest_update(s, p, has_gyro, gx, gy,
 *   gz, has_acc, ax, ay, az, dt) -> bool
 * sym3_eigh(a00, a01, a02, a11, a12, a22) -> (w, V), ldlt_pd(A, n, shift) -> bool,
 *   ldlt_solve(A, n, y) -> list or None (A n*n, y n float64; the tests' entries)
 * image_pack(method, status, vectors) -> bytes, image_unpack(method, vectors, data) -> (code, status)
 * fm_lanes(W, prm, bprm, gyro, acc, mag, dt, status): BatchFM, M = len(status), the GIL released */
#include "pymodule.h"

#include <stdint.h>
#include <stdio.h>

#define FA_D(i) ((double *)b[i].buf)

typedef int (*fa_step_out_fn)(double *xs, double *bs, const double *prm, const double *bprm, const double *u,
                              double dt, double *out);
typedef void (*fa_run_fn)(double *xs, double *bs, const double *prm, const double *bprm, int64_t n,
                          const double *gyro, const double *acc, const double *mag, const double *dts, double *euler,
                          double *quat, int64_t *status, double *bias, double *std);

/* ------------------------------------------------------------------ (methods) the list's, fm, ekf, sr, cf, necf, ... */
/* a method's xs, bs (written, different), prm, bprm from args[0..3] */
static int fa_method_vectors(PyObject *const *args, Py_ssize_t xsize, Py_ssize_t psize, Py_buffer b[4])
{
    const fa_py_vec spec[4] = {
        {0, xsize, 1, "xs"}, {1, BIAS_STATE_SIZE, 1, "bs"}, {2, psize, 0, "prm"}, {3, BIAS_PARAM_SIZE, 0, "bprm"}};
    if (fa_py_vectors(args, spec, 4, b) < 0)
        return -1;
    return fa_py_distinct(b, 4, 0x3u, "xs and bs must be different arrays");
}

/* the nine arrays of a run from args[0..8] into b[0..8]; N = len(gyro) */
static int fa_run_arrays(PyObject *const *args, Py_buffer b[9], int64_t *n)
{
    static const struct {
        const char *name;
        int ndim, cols, writeable;
        char kind;
    } spec[9] = {{"gyro", 2, 3, 0, 'd'},  {"acc", 2, 3, 0, 'd'},    {"mag", 2, 3, 0, 'd'},
                 {"dts", 1, 0, 0, 'd'},   {"euler", 2, 3, 1, 'd'},  {"quat", 2, 4, 1, 'd'},
                 {"status", 1, 0, 1, 'q'}, {"bias", 2, 3, 1, 'd'}, {"std", 2, 3, 1, 'd'}};
    Py_ssize_t N = -1, shape[2];
    int i;
    for (i = 0; i < 9; i++) {
        shape[0] = N;
        shape[1] = spec[i].cols;
        if (fa_py_array(args[i], &b[i], spec[i].name, spec[i].kind, spec[i].ndim, shape, spec[i].writeable) < 0) {
            fa_py_release(b, i);
            return -1;
        }
        N = shape[0];
    }
    *n = (int64_t)N;
    return 0;
}

static PyObject *fa_py_step(PyObject *const *args, Py_ssize_t nargs, const char *name, Py_ssize_t xsize,
                            Py_ssize_t psize, fa_step_fn fn)
{
    Py_buffer b[4];
    double d[10];
    int st;
    if (fa_py_nargs(name, nargs, 14) < 0 || fa_py_doubles(args + 4, 10, d) < 0 ||
        fa_method_vectors(args, xsize, psize, b) < 0)
        return NULL;
    st = fn(FA_D(0), FA_D(1), FA_D(2), FA_D(3), d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9]);
    fa_py_release(b, 4);
    return PyLong_FromLong(st);
}

static PyObject *fa_py_step_out(PyObject *const *args, Py_ssize_t nargs, const char *name, Py_ssize_t xsize,
                                Py_ssize_t psize, fa_step_out_fn fn)
{
    static const fa_py_vec io[2] = {{4, 9, 0, "u"}, {6, FM_OUTPUT_SIZE, 1, "out"}};
    Py_buffer b[6];
    double dt;
    int st;
    if (fa_py_nargs(name, nargs, 7) < 0 || fa_py_doubles(args + 5, 1, &dt) < 0 ||
        fa_method_vectors(args, xsize, psize, b) < 0)
        return NULL;
    if (fa_py_vectors(args, io, 2, b + 4) < 0) {
        fa_py_release(b, 4);
        return NULL;
    }
    if (fa_py_distinct(b, 6, 0x23u, "xs, bs and out must be different arrays") < 0)
        return NULL;
    st = fn(FA_D(0), FA_D(1), FA_D(2), FA_D(3), FA_D(4), dt, FA_D(5));
    fa_py_release(b, 6);
    return PyLong_FromLong(st);
}

static PyObject *fa_py_outputs(PyObject *const *args, Py_ssize_t nargs, const char *name, Py_ssize_t xsize,
                               Py_ssize_t psize, Py_ssize_t osize, fa_outputs_fn fn)
{
    const fa_py_vec spec[4] = {
        {0, xsize, 0, "xs"}, {1, BIAS_STATE_SIZE, 0, "bs"}, {2, psize, 0, "prm"}, {3, osize, 1, "out"}};
    Py_buffer b[4];
    if (fa_py_nargs(name, nargs, 4) < 0 || fa_py_vectors(args, spec, 4, b) < 0)
        return NULL;
    fn(FA_D(0), FA_D(1), FA_D(2), FA_D(3));
    fa_py_release(b, 4);
    Py_RETURN_NONE;
}

static PyObject *fa_py_run(PyObject *const *args, Py_ssize_t nargs, const char *name, Py_ssize_t xsize,
                           Py_ssize_t psize, fa_run_fn fn)
{
    Py_buffer b[13];
    int64_t n;
    if (fa_py_nargs(name, nargs, 13) < 0 || fa_method_vectors(args, xsize, psize, b) < 0)
        return NULL;
    if (fa_run_arrays(args + 4, b + 4, &n) < 0) {
        fa_py_release(b, 4);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    fn(FA_D(0), FA_D(1), FA_D(2), FA_D(3), n, FA_D(4), FA_D(5), FA_D(6), FA_D(7), FA_D(8), FA_D(9),
       (int64_t *)b[10].buf, FA_D(11), FA_D(12));
    Py_END_ALLOW_THREADS
    fa_py_release(b, 13);
    Py_RETURN_NONE;
}

#define FA_METHOD_ENTRIES(m, XS, PS)                                                                              \
    static PyObject *fa_py_##m##_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)                   \
    {                                                                                                           \
        (void)self;                                                                                             \
        return fa_py_step(args, nargs, #m "_step", XS, PS, fa_##m##_step);                                      \
    }                                                                                                           \
    static PyObject *fa_py_##m##_step_out(PyObject *self, PyObject *const *args, Py_ssize_t nargs)               \
    {                                                                                                           \
        (void)self;                                                                                             \
        return fa_py_step_out(args, nargs, #m "_step_out", XS, PS, fa_##m##_step_out);                          \
    }                                                                                                           \
    static PyObject *fa_py_##m##_outputs(PyObject *self, PyObject *const *args, Py_ssize_t nargs)                \
    {                                                                                                           \
        (void)self;                                                                                             \
        return fa_py_outputs(args, nargs, #m "_outputs", XS, PS, FM_OUTPUT_SIZE, fa_##m##_outputs);             \
    }                                                                                                           \
    static PyObject *fa_py_##m##_run(PyObject *self, PyObject *const *args, Py_ssize_t nargs)                    \
    {                                                                                                           \
        (void)self;                                                                                             \
        return fa_py_run(args, nargs, #m "_run", XS, PS, fa_##m##_run);                                         \
    }
/* the entries of every method of the list with the four vectors (fieldahrs_methods.h) */
#define FA__ENTRIES(id, NAME, m, XS, PRM, kind, gyro_bias, doc) FA__ENTRIES_##kind(m, XS, PRM)
#define FA__ENTRIES_FA_FLAT(m, XS, PRM) FA_METHOD_ENTRIES(m, XS, PRM)
#define FA__ENTRIES_FA_PLAIN(m, XS, PRM) FA_METHOD_ENTRIES(m, XS, PRM)
#define FA__ENTRIES_FA_OWN(m, XS, PRM)
FA_METHODS(FA__ENTRIES)
#undef FA__ENTRIES
#undef FA_METHOD_ENTRIES

static PyObject *fa_py_fm_bind(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[4];
    PyObject *r;
    (void)self;
    if (fa_py_nargs("_fm_bind", nargs, 4) < 0 || fa_method_vectors(args, FM_STATE_SIZE, FM_PARAM_SIZE, b) < 0)
        return NULL;
    r = Py_BuildValue("(NNNN)", PyLong_FromVoidPtr(b[0].buf), PyLong_FromVoidPtr(b[1].buf),
                      PyLong_FromVoidPtr(b[2].buf), PyLong_FromVoidPtr(b[3].buf));
    fa_py_release(b, 4);
    return r;
}

static PyObject *fa_py_fm_step_at(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    void *p[4];
    double d[10];
    int i;
    (void)self;
    if (fa_py_nargs("_fm_step_at", nargs, 14) < 0)
        return NULL;
    for (i = 0; i < 4; i++) {
        p[i] = PyLong_AsVoidPtr(args[i]);
        if (!p[i]) {
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_ValueError, "null address");
            return NULL;
        }
    }
    if (fa_py_doubles(args + 4, 10, d) < 0)
        return NULL;
    return PyLong_FromLong(fa_fm_step((double *)p[0], (double *)p[1], (const double *)p[2], (const double *)p[3],
                                      d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9]));
}
/* (end of methods) */

/* ------------------------------------------------------------------ (bias) MagBiasKF */
static const fa_py_vec fa_bias_vectors[2] = {{0, BIAS_STATE_SIZE, 1, "a"}, {1, BIAS_PARAM_SIZE, 0, "p"}};

static PyObject *fa_py_bias_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[2];
    double g[3], m[3], dt, *a;
    int has_g, has_m, gst;
    (void)self;
    if (fa_py_nargs("bias_step", nargs, 11) < 0 || fa_py_flag(args[2], &has_g) < 0 ||
        fa_py_doubles(args + 3, 3, g) < 0 || fa_py_flag(args[6], &has_m) < 0 || fa_py_doubles(args + 7, 3, m) < 0 ||
        fa_py_doubles(args + 10, 1, &dt) < 0 || fa_py_vectors(args, fa_bias_vectors, 2, b) < 0)
        return NULL;
    a = FA_D(0);
    gst = fa_bias_step(a, FA_D(1), has_g, g[0], g[1], g[2], has_m, m[0], m[1], m[2], dt, NULL);
    fa_py_release(b, 2);
    return Py_BuildValue("(dddi)", a[3], a[4], a[5], gst);
}

static PyObject *fa_py_bias_predict(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[2];
    double g[3], dt;
    int has_g;
    (void)self;
    if (fa_py_nargs("bias_predict", nargs, 7) < 0 || fa_py_flag(args[2], &has_g) < 0 ||
        fa_py_doubles(args + 3, 3, g) < 0 || fa_py_doubles(args + 6, 1, &dt) < 0 ||
        fa_py_vectors(args, fa_bias_vectors, 2, b) < 0)
        return NULL;
    fa_bias_predict(FA_D(0), FA_D(1), has_g, g[0], g[1], g[2], dt);
    fa_py_release(b, 2);
    Py_RETURN_NONE;
}

static PyObject *fa_py_bias_update(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[2];
    double d[7];
    int gst;
    (void)self;
    if (fa_py_nargs("bias_update", nargs, 9) < 0 || fa_py_doubles(args + 2, 7, d) < 0 ||
        fa_py_vectors(args, fa_bias_vectors, 2, b) < 0)
        return NULL;
    gst = fa_bias_update(FA_D(0), FA_D(1), d[0], d[1], d[2], d[3], d[4], d[5], d[6]);
    fa_py_release(b, 2);
    return PyLong_FromLong(gst);
}
/* (end of bias) */

/* ------------------------------------------------------------------ (fmq) FMQ, its fit and rest detector */
static const fa_py_vec fa_fmq_vecs[8] = {{0, FMQ_STATE_SIZE, 1, "xs"},       {1, ELLIPSOID_STATE_SIZE, 1, "es"},
                                         {2, REST_STATE_SIZE, 1, "rs"},      {3, BIAS_STATE_SIZE, 1, "bs"},
                                         {4, FMQ_PARAM_SIZE, 0, "prm"},      {5, ELLIPSOID_PARAM_SIZE, 0, "eprm"},
                                         {6, REST_PARAM_SIZE, 0, "rprm"},    {7, BIAS_PARAM_SIZE, 0, "bprm"}};

/* FMQ's eight vectors from args[0..7], the four states different */
static int fa_fmq_vectors(PyObject *const *args, Py_buffer b[8])
{
    if (fa_py_vectors(args, fa_fmq_vecs, 8, b) < 0)
        return -1;
    return fa_py_distinct(b, 8, 0xFu, "xs, es, rs and bs must be different arrays");
}

static PyObject *fa_py_fmq_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[8];
    double d[10];
    int st;
    (void)self;
    if (fa_py_nargs("fmq_step", nargs, 18) < 0 || fa_py_doubles(args + 8, 10, d) < 0 || fa_fmq_vectors(args, b) < 0)
        return NULL;
    st = fa_fmq_step(FA_D(0), FA_D(1), FA_D(2), FA_D(3), FA_D(4), FA_D(5), FA_D(6), FA_D(7), d[0], d[1], d[2], d[3],
                     d[4], d[5], d[6], d[7], d[8], d[9]);
    fa_py_release(b, 8);
    return PyLong_FromLong(st);
}

static PyObject *fa_py_fmq_step_out(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const fa_py_vec io[2] = {{8, 9, 0, "u"}, {10, FMQ_OUTPUT_SIZE, 1, "out"}};
    Py_buffer b[10];
    double dt;
    int st;
    (void)self;
    if (fa_py_nargs("fmq_step_out", nargs, 11) < 0 || fa_py_doubles(args + 9, 1, &dt) < 0 ||
        fa_fmq_vectors(args, b) < 0)
        return NULL;
    if (fa_py_vectors(args, io, 2, b + 8) < 0) {
        fa_py_release(b, 8);
        return NULL;
    }
    if (fa_py_distinct(b, 10, 0x20Fu, "out must not be a state vector") < 0)
        return NULL;
    st = fa_fmq_step_out(FA_D(0), FA_D(1), FA_D(2), FA_D(3), FA_D(4), FA_D(5), FA_D(6), FA_D(7), FA_D(8), dt, FA_D(9));
    fa_py_release(b, 10);
    return PyLong_FromLong(st);
}

static PyObject *fa_py_fmq_outputs(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    return fa_py_outputs(args, nargs, "fmq_outputs", FMQ_STATE_SIZE, FMQ_PARAM_SIZE, FMQ_OUTPUT_SIZE, fa_fmq_outputs);
}

static PyObject *fa_py_fmq_run(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[17];
    int64_t n;
    (void)self;
    if (fa_py_nargs("fmq_run", nargs, 17) < 0 || fa_fmq_vectors(args, b) < 0)
        return NULL;
    if (fa_run_arrays(args + 8, b + 8, &n) < 0) {
        fa_py_release(b, 8);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    fa_fmq_run(FA_D(0), FA_D(1), FA_D(2), FA_D(3), FA_D(4), FA_D(5), FA_D(6), FA_D(7), n, FA_D(8), FA_D(9), FA_D(10),
               FA_D(11), FA_D(12), FA_D(13), (int64_t *)b[14].buf, FA_D(15), FA_D(16));
    Py_END_ALLOW_THREADS
    fa_py_release(b, 17);
    Py_RETURN_NONE;
}

static PyObject *fa_py_fmq_reset_state(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const fa_py_vec spec[5] = {{0, FMQ_STATE_SIZE, 1, "xs"}, {1, ELLIPSOID_STATE_SIZE, 1, "es"},
                                      {2, REST_STATE_SIZE, 1, "rs"}, {3, FMQ_PARAM_SIZE, 0, "prm"},
                                      {4, ELLIPSOID_PARAM_SIZE, 0, "eprm"}};
    Py_buffer b[5];
    (void)self;
    if (fa_py_nargs("fmq_reset_state", nargs, 5) < 0 || fa_py_vectors(args, spec, 5, b) < 0)
        return NULL;
    fa_fmq_reset_state(FA_D(0), FA_D(1), FA_D(2), FA_D(3), FA_D(4));
    fa_py_release(b, 5);
    Py_RETURN_NONE;
}

static PyObject *fa_py_ellipsoid_update(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const fa_py_vec spec[2] = {{0, ELLIPSOID_STATE_SIZE, 1, "s"}, {1, ELLIPSOID_PARAM_SIZE, 0, "p"}};
    Py_buffer b[2];
    double d[7];
    int r;
    (void)self;
    if (fa_py_nargs("ellipsoid_update", nargs, 9) < 0 || fa_py_doubles(args + 2, 7, d) < 0 ||
        fa_py_vectors(args, spec, 2, b) < 0)
        return NULL;
    r = fa_ellipsoid_update(FA_D(0), FA_D(1), d[0], d[1], d[2], d[3], d[4], d[5], d[6]);
    fa_py_release(b, 2);
    return PyBool_FromLong(r);
}

static PyObject *fa_py_rest_update(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const fa_py_vec spec[2] = {{0, REST_STATE_SIZE, 1, "s"}, {1, REST_PARAM_SIZE, 0, "p"}};
    Py_buffer b[2];
    double g[3], a[3], dt;
    int has_g, has_a, r;
    (void)self;
    if (fa_py_nargs("rest_update", nargs, 11) < 0 || fa_py_flag(args[2], &has_g) < 0 ||
        fa_py_doubles(args + 3, 3, g) < 0 || fa_py_flag(args[6], &has_a) < 0 || fa_py_doubles(args + 7, 3, a) < 0 ||
        fa_py_doubles(args + 10, 1, &dt) < 0 || fa_py_vectors(args, spec, 2, b) < 0)
        return NULL;
    r = fa_rest_update(FA_D(0), FA_D(1), has_g, g[0], g[1], g[2], has_a, a[0], a[1], a[2], dt);
    fa_py_release(b, 2);
    return PyBool_FromLong(r);
}
/* (end of fmq) */

/* ------------------------------------------------------------------ (linalg) the tests' entries */
static PyObject *fa_py_sym3_eigh(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double a[6], w[3], V[9];
    (void)self;
    if (fa_py_nargs("sym3_eigh", nargs, 6) < 0 || fa_py_doubles(args, 6, a) < 0)
        return NULL;
    fa_sym3_eigh_api(a, w, V);
    return Py_BuildValue("([ddd][ddddddddd])", w[0], w[1], w[2], V[0], V[1], V[2], V[3], V[4], V[5], V[6], V[7],
                         V[8]);
}

/* A (n*n float64 numbers, 1 <= n <= FA_LDLT_MAX) of args[0], n of args[1] */
static int fa_ldlt_matrix(PyObject *const *args, Py_buffer *b, int *n)
{
    long v = PyLong_AsLong(args[1]);
    Py_ssize_t size;
    if (v == -1 && PyErr_Occurred())
        return -1;
    if (v < 1 || v > FA_LDLT_MAX) {
        PyErr_Format(PyExc_ValueError, "n must be 1 to %d, got %ld", FA_LDLT_MAX, v);
        return -1;
    }
    *n = (int)v;
    size = v * v;
    return fa_py_array(args[0], b, "A", 'd', 0, &size, 0);
}

static PyObject *fa_py_ldlt_pd(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b;
    double shift;
    int n, r;
    (void)self;
    if (fa_py_nargs("ldlt_pd", nargs, 3) < 0 || fa_py_doubles(args + 2, 1, &shift) < 0 ||
        fa_ldlt_matrix(args, &b, &n) < 0)
        return NULL;
    r = fa_ldlt_pd_api((const double *)b.buf, n, shift);
    PyBuffer_Release(&b);
    return PyBool_FromLong(r);
}

static PyObject *fa_py_ldlt_solve(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[2];
    double x[FA_LDLT_MAX] = {0.0};
    Py_ssize_t k;
    int n, r;
    PyObject *l;
    (void)self;
    if (fa_py_nargs("ldlt_solve", nargs, 3) < 0 || fa_ldlt_matrix(args, &b[0], &n) < 0)
        return NULL;
    k = n;
    if (fa_py_array(args[2], &b[1], "y", 'd', 0, &k, 0) < 0) {
        PyBuffer_Release(&b[0]);
        return NULL;
    }
    r = fa_ldlt_solve_api((const double *)b[0].buf, n, (const double *)b[1].buf, x);
    fa_py_release(b, 2);
    if (!r)
        Py_RETURN_NONE;
    l = PyList_New(n);
    for (k = 0; l != NULL && k < n; k++) {
        PyObject *f = PyFloat_FromDouble(x[k]);
        if (f == NULL) {
            Py_CLEAR(l);
            break;
        }
        PyList_SET_ITEM(l, k, f);
    }
    return l;
}
/* (end of linalg) */

/* ------------------------------------------------------------------ (image) state images */
#define FA_IMAGE_MAX_VECTORS 16

/* the float64 vectors of the sequence o into b, their sizes; their number, or -1 (nothing held) */
static int fa_image_vectors(PyObject *o, int writeable, Py_buffer *b, int *sizes)
{
    PyObject *seq = PySequence_Fast(o, "vectors must be a sequence of float64 vectors");
    Py_ssize_t i, n, len;
    char name[32];
    if (seq == NULL)
        return -1;
    n = PySequence_Fast_GET_SIZE(seq);
    if (n > FA_IMAGE_MAX_VECTORS) {
        Py_DECREF(seq);
        PyErr_Format(PyExc_ValueError, "at most %d state vectors, got %zd", FA_IMAGE_MAX_VECTORS, n);
        return -1;
    }
    for (i = 0; i < n; i++) {
        snprintf(name, sizeof name, "state vector %d", (int)i);
        len = -1;
        if (fa_py_array(PySequence_Fast_GET_ITEM(seq, i), &b[i], name, 'd', 1, &len, writeable) < 0) {
            fa_py_release(b, (int)i);
            Py_DECREF(seq);
            return -1;
        }
        sizes[i] = (int)len;
    }
    Py_DECREF(seq); /* each buffer holds its vector */
    return (int)n;
}

static int fa_image_ints(PyObject *const *args, int *method, int *status)
{
    long m = PyLong_AsLong(args[0]);
    unsigned long s = 0;
    if (m == -1 && PyErr_Occurred())
        return -1;
    if (status != NULL) {
        s = PyLong_AsUnsignedLongMask(args[1]); /* the status bits as the image's u32 */
        if (s == (unsigned long)-1 && PyErr_Occurred())
            return -1;
        *status = (int)(uint32_t)s;
    }
    *method = (int)m;
    return 0;
}

static PyObject *fa_py_image_pack(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[FA_IMAGE_MAX_VECTORS];
    const double *vecs[FA_IMAGE_MAX_VECTORS];
    int sizes[FA_IMAGE_MAX_VECTORS], method, status, n, i;
    int64_t cap;
    PyObject *out;
    (void)self;
    if (fa_py_nargs("image_pack", nargs, 3) < 0 || fa_image_ints(args, &method, &status) < 0 ||
        (n = fa_image_vectors(args[2], 0, b, sizes)) < 0)
        return NULL;
    for (i = 0; i < n; i++)
        vecs[i] = (const double *)b[i].buf;
    cap = fa_image_size(n, sizes);
    out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)cap);
    if (out != NULL &&
        fa_image_pack(method, status, n, sizes, vecs, (unsigned char *)PyBytes_AS_STRING(out), cap) != cap) {
        Py_CLEAR(out); /* cap is the size: not reached */
        PyErr_SetString(PyExc_RuntimeError, "fa_image_pack failed");
    }
    fa_py_release(b, n);
    return out;
}

static PyObject *fa_py_image_unpack(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[FA_IMAGE_MAX_VECTORS], data;
    double *vecs[FA_IMAGE_MAX_VECTORS];
    int sizes[FA_IMAGE_MAX_VECTORS], method, status = 0, n, i, code;
    (void)self;
    if (fa_py_nargs("image_unpack", nargs, 3) < 0 || fa_image_ints(args, &method, NULL) < 0)
        return NULL;
    if (PyObject_GetBuffer(args[2], &data, PyBUF_SIMPLE) < 0)
        return NULL;
    n = fa_image_vectors(args[1], 1, b, sizes);
    if (n < 0) {
        PyBuffer_Release(&data);
        return NULL;
    }
    for (i = 0; i < n; i++)
        vecs[i] = (double *)b[i].buf;
    code = fa_image_unpack(method, n, sizes, vecs, &status, (const unsigned char *)data.buf, (int64_t)data.len);
    fa_py_release(b, n);
    PyBuffer_Release(&data);
    return Py_BuildValue("(ii)", code, status);
}
/* (end of image) */

/* ------------------------------------------------------------------ (lanes) BatchFM */
static PyObject *fa_py_fm_lanes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer b[7];
    Py_ssize_t M = -1;
    double dt;
    int i;
    (void)self;
    if (fa_py_nargs("fm_lanes", nargs, 8) < 0 || fa_py_doubles(args + 6, 1, &dt) < 0 ||
        fa_py_array(args[7], &b[6], "status", 'q', 1, &M, 1) < 0)
        return NULL;
    {
        struct {
            int ndim, writeable;
            Py_ssize_t shape[3];
            const char *name;
        } spec[6] = {{3, 1, {(M + FA_LANE_BLOCK - 1) / FA_LANE_BLOCK, FA_LANE_ROW, FA_LANE_BLOCK}, "W"},
                     {1, 0, {FM_PARAM_SIZE}, "prm"}, {1, 0, {BIAS_PARAM_SIZE}, "bprm"},
                     {2, 0, {M, 3}, "gyro"}, {2, 0, {M, 3}, "acc"}, {2, 0, {M, 3}, "mag"}};
        for (i = 0; i < 6; i++) {
            if (fa_py_array(args[i], &b[i], spec[i].name, 'd', spec[i].ndim, spec[i].shape, spec[i].writeable) < 0) {
                fa_py_release(b, i);
                PyBuffer_Release(&b[6]);
                return NULL;
            }
        }
    }
    Py_BEGIN_ALLOW_THREADS
    fa_fm_lanes(FA_D(0), (int64_t)M, FA_D(1), FA_D(2), FA_D(3), FA_D(4), FA_D(5), dt, (int64_t *)b[6].buf);
    Py_END_ALLOW_THREADS
    fa_py_release(b, 7);
    Py_RETURN_NONE;
}
/* (end of lanes) */

#define FA_ENTRY(name, doc) {#name, (PyCFunction)(void (*)(void))fa_py_##name, METH_FASTCALL, #name doc}
#define FA_METHOD_ROWS(m)                                                                                         \
    FA_ENTRY(m##_step, "(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status: fa_" #m "_step"),  \
        FA_ENTRY(m##_step_out, "(xs, bs, prm, bprm, u, dt, out) -> status: fa_" #m "_step_out"),                  \
        FA_ENTRY(m##_outputs, "(xs, bs, prm, out) -> None: fa_" #m "_outputs"),                                   \
        FA_ENTRY(m##_run, "(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std) -> None: fa_" #m \
                          "_run")
#define FA__ROWS(id, NAME, m, XS, PRM, kind, gyro_bias, doc) FA__ROWS_##kind(m)
#define FA__ROWS_FA_FLAT(m) FA_METHOD_ROWS(m),
#define FA__ROWS_FA_PLAIN(m) FA_METHOD_ROWS(m),
#define FA__ROWS_FA_OWN(m)
PyMethodDef fa_entries[] = {
    FA_METHODS(FA__ROWS)
    {"_fm_bind", (PyCFunction)(void (*)(void))fa_py_fm_bind, METH_FASTCALL,
     "_fm_bind(xs, bs, prm, bprm) -> the four addresses, checked as fm_step's vectors"},
    {"_fm_step_at", (PyCFunction)(void (*)(void))fa_py_fm_step_at, METH_FASTCALL,
     "_fm_step_at(pxs, pbs, pprm, pbprm, gx, ..., dt) -> status: fa_fm_step on _fm_bind's addresses"},
    FA_ENTRY(bias_step, "(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt) -> (bx, by, bz, gate status)"),
    FA_ENTRY(bias_predict, "(a, p, has_gyro, gx, gy, gz, dt) -> None"),
    FA_ENTRY(bias_update, "(a, p, mx, my, mz, dt, gx, gy, gz) -> gate status"),
    FA_ENTRY(fmq_step, "(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status"),
    FA_ENTRY(fmq_step_out, "(xs, es, rs, bs, prm, eprm, rprm, bprm, u, dt, out) -> status"),
    FA_ENTRY(fmq_outputs, "(xs, bs, prm, out) -> None"),
    FA_ENTRY(fmq_run, "(xs, es, rs, bs, prm, eprm, rprm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std)"),
    FA_ENTRY(fmq_reset_state, "(xs, es, rs, prm, eprm) -> None"),
    FA_ENTRY(ellipsoid_update, "(s, p, gx, gy, gz, mx, my, mz, dt) -> whether a centre is accepted"),
    FA_ENTRY(rest_update, "(s, p, has_gyro, gx, gy, gz, has_acc, ax, ay, az, dt) -> whether at rest"),
    FA_ENTRY(sym3_eigh, "(a00, a01, a02, a11, a12, a22) -> (w, V) as lists"),
    FA_ENTRY(ldlt_pd, "(A, n, shift) -> whether A + shift I is positive definite"),
    FA_ENTRY(ldlt_solve, "(A, n, y) -> x as a list, or None"),
    FA_ENTRY(image_pack, "(method, status, vectors) -> the state image (bytes)"),
    FA_ENTRY(image_unpack, "(method, vectors, data) -> (0 or the refusal's code, status)"),
    FA_ENTRY(fm_lanes, "(W, prm, bprm, gyro, acc, mag, dt, status) -> None: fa_fm_lanes on M = len(status) runs"),
    {NULL, NULL, 0, NULL}};
