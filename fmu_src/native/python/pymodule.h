/* The extension module fieldahrs._kernel, the one Python binding of the C kernel: pymodule.c (the
 * argument checks, the Vector and Stepper types, the module) and pyentries.c (the kernel's
 * entries, fa_entries).  The kernel's own sources, the .c files of fmu_src/native/, never include
 * Python.h (they also go into an FMU's sources/); these files, in their own folder, do. */
#ifndef FA_PYMODULE_H
#define FA_PYMODULE_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "fieldahrs_kernel.h"

/* An array argument through the buffer protocol: C-contiguous, aligned, native byte order, items
 * of kind 'd' (float64) or 'q' (int64), writeable if asked; ndim dimensions of shape[] (an entry
 * -1 takes any length and is filled in), or, ndim 0, any shape of shape[0] items.  0, or -1 with a
 * TypeError (not a buffer, another dtype) or ValueError (shape, layout) naming the argument and
 * what it must be; nothing is held on failure. */
int fa_py_array(PyObject *o, Py_buffer *b, const char *name, char kind, int ndim, Py_ssize_t *shape, int writeable);
/* fa_py_array of a float64 vector of n numbers */
int fa_py_vector(PyObject *o, Py_buffer *b, Py_ssize_t n, int writeable, const char *name);

/* one float64 vector argument: its position, size, whether written, name */
typedef struct {
    int arg;
    Py_ssize_t size;
    int writeable;
    const char *name;
} fa_py_vec;
/* the k vectors of spec from args into b[0..k-1]; 0 or -1 (nothing held) */
int fa_py_vectors(PyObject *const *args, const fa_py_vec *spec, int k, Py_buffer *b);
/* b[i] of the bits of mask pairwise different buffers; else all k released, ValueError(msg), -1 */
int fa_py_distinct(Py_buffer *b, int k, unsigned mask, const char *msg);
void fa_py_release(Py_buffer *b, int k);
/* n floats of args[0..n-1] (anything float() takes); 0 or -1 */
int fa_py_doubles(PyObject *const *args, int n, double *d);
/* the truth of o (bool(o)); 0 or -1 */
int fa_py_flag(PyObject *o, int *flag);
/* 0, or -1 with "name takes want arguments (nargs given)" */
int fa_py_nargs(const char *name, Py_ssize_t nargs, Py_ssize_t want);

/* the kernel's entries (pyentries.c), added to the module by pymodule.c */
extern PyMethodDef fa_entries[];

#endif
