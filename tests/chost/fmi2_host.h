/* The part of the FMI 2.0 API the test hosts use (tests/chost/fmi_host.c, fmi_bench.c): the
 * types of fmi2Functions.h they need, declared here so that the hosts build with no header
 * from fmpy, a logger that prints to stderr, and LOAD, which looks a function up in the FMU's
 * shared library or returns 2 from main. */
#ifndef FIELDAHRS_TEST_FMI2_HOST_H
#define FIELDAHRS_TEST_FMI2_HOST_H

#include <stddef.h>
#include <stdio.h>
#include <dlfcn.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, int);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, int status, const char *cat, const char *msg, ...) {
    (void)env; (void)cat;
    fprintf(stderr, "[%s status %d] %s\n", name, status, msg);
}

typedef fmi2Component (*Instantiate_t)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *,
                                       int, int);
typedef int (*Setup_t)(fmi2Component, int, double, double, int, double);
typedef int (*Mode_t)(fmi2Component);
typedef int (*SetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
typedef int (*GetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef int (*GetInteger_t)(fmi2Component, const fmi2ValueReference *, size_t, int *);
typedef int (*SetInteger_t)(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef int (*SetBoolean_t)(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef int (*DoStep_t)(fmi2Component, double, double, int);
typedef void (*Free_t)(fmi2Component);

#define LOAD(T, name) T name = (T)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "no %s\n", #name); return 2; }

#endif
