/* A minimal non-Python FMI 2.0 co-simulation host, used by tests/test_chost.py.
 *
 *   fmi_host <binary.so> <unzip dir> <guid> <steps> <vr of 9 inputs...> <vr roll> <vr pitch> <vr yaw> <vr status>
 *            [--inputs FILE] [--real VR VALUE]... [--integer VR N]... [--boolean VR 0|1]... [--expect-refused] [--clean-exit]
 *
 * Feeds a level, still vehicle (gyro 0, acc (0, 0, -g), mag = the default reference field) for
 * <steps> steps of 0.01 s, or the rows of FILE (<steps> x 9 native doubles: gyro, acc, mag), and
 * prints one line per step: roll, pitch, yaw (%a, every bit) and status (only the last step's
 * without --inputs).  --real/--integer/--boolean set parameters before initialisation; --expect-refused:
 * fmi2ExitInitializationMode must return fmi2Error, then the instance is freed and the host
 * prints "refused" and exits 0.  --clean-exit: terminate, free, dlclose and return from main
 * (for a native FMU under valgrind; without it the host leaves with _exit, see below).
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2_host.h"

int main(int argc, char **argv) {
    if (argc < 5 + 9 + 4) { fprintf(stderr, "usage: see source\n"); return 2; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    LOAD(Instantiate_t, fmi2Instantiate)
    LOAD(Setup_t, fmi2SetupExperiment)
    LOAD(Mode_t, fmi2EnterInitializationMode)
    LOAD(Mode_t, fmi2ExitInitializationMode)
    LOAD(SetReal_t, fmi2SetReal)
    LOAD(GetReal_t, fmi2GetReal)
    LOAD(GetInteger_t, fmi2GetInteger)
    LOAD(SetInteger_t, fmi2SetBoolean)
    LOAD(SetInteger_t, fmi2SetInteger)
    LOAD(DoStep_t, fmi2DoStep)
    LOAD(Mode_t, fmi2Terminate)
    LOAD(Free_t, fmi2FreeInstance)
    char uri[4096];
    snprintf(uri, sizeof uri, "file://%s/resources", argv[2]);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("chost", 1 /* fmi2CoSimulation */, argv[3], uri, &cb, 0, 1);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 4; }
    int steps = atoi(argv[4]);
    fmi2ValueReference in[9], out[3], st;
    for (int i = 0; i < 9; i++) in[i] = (fmi2ValueReference)atoi(argv[5 + i]);
    for (int i = 0; i < 3; i++) out[i] = (fmi2ValueReference)atoi(argv[14 + i]);
    st = (fmi2ValueReference)atoi(argv[17]);
    if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)) { fprintf(stderr, "setup failed\n"); return 5; }
    FILE *inputs = NULL;
    int expect_refused = 0, clean_exit = 0;
    for (int a = 18; a < argc; a++) {
        if (!strcmp(argv[a], "--inputs") && a + 1 < argc) {
            inputs = fopen(argv[++a], "rb");
            if (!inputs) { fprintf(stderr, "cannot open %s\n", argv[a]); return 2; }
        } else if (!strcmp(argv[a], "--real") && a + 2 < argc) {
            fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[a + 1]);
            double v = strtod(argv[a + 2], NULL);
            a += 2;
            if (fmi2SetReal(c, &vr, 1, &v)) { fprintf(stderr, "setReal %u failed\n", vr); return 5; }
        } else if (!strcmp(argv[a], "--integer") && a + 2 < argc) {
            fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[a + 1]);
            int v = atoi(argv[a + 2]);
            a += 2;
            if (fmi2SetInteger(c, &vr, 1, &v)) { fprintf(stderr, "setInteger %u failed\n", vr); return 5; }
        } else if (!strcmp(argv[a], "--boolean") && a + 2 < argc) {
            fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[a + 1]);
            int v = atoi(argv[a + 2]);
            a += 2;
            if (fmi2SetBoolean(c, &vr, 1, &v)) { fprintf(stderr, "setBoolean %u failed\n", vr); return 5; }
        } else if (!strcmp(argv[a], "--expect-refused")) {
            expect_refused = 1;
        } else if (!strcmp(argv[a], "--clean-exit")) {
            clean_exit = 1;
        } else {
            fprintf(stderr, "unknown option %s\n", argv[a]); return 2;
        }
    }
    if (fmi2EnterInitializationMode(c)) { fprintf(stderr, "enter initialisation failed\n"); return 5; }
    int rc = fmi2ExitInitializationMode(c);
    if (expect_refused) {
        if (rc != 3 /* fmi2Error */) { fprintf(stderr, "exit initialisation returned %d, not fmi2Error\n", rc); return 7; }
        fmi2FreeInstance(c);
        printf("refused\n");
        if (inputs) fclose(inputs);
        dlclose(lib);
        return 0;
    }
    if (rc) { fprintf(stderr, "initialisation failed (%d)\n", rc); return 5; }
    double u[9] = {0.0, 0.0, 0.0, 0.0, 0.0, -9.80665, 30.7198, -4.1355, 39.0659};
    double y[3] = {0};
    int status = -1;
    for (int k = 0; k < steps; k++) {
        if (inputs && fread(u, sizeof(double), 9, inputs) != 9) { fprintf(stderr, "short input file\n"); return 2; }
        if (fmi2SetReal(c, in, 9, u) || fmi2DoStep(c, k * 0.01, 0.01, 1)) { fprintf(stderr, "step %d failed\n", k); return 6; }
        if (inputs || k == steps - 1) {
            fmi2GetReal(c, out, 3, y);
            fmi2GetInteger(c, &st, 1, &status);
            printf("%a %a %a %d\n", y[0], y[1], y[2], status);
        }
    }
    if (inputs) fclose(inputs);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    if (clean_exit) {
        dlclose(lib);
        return 0;
    }
    /* pythonfmu 0.7.0's library destructor (finalizePythonInterpreter) reads its PyState after
     * the C++ static destructors freed it (valgrind: "Invalid read of size 4 ... 8 bytes inside a
     * block of size 128 free'd"), and the heap corruption that follows aborts the process in
     * numpy's libgfortran at exit, depending on heap layout.  Every FMI call has returned by now;
     * leave without running the library destructors, as docs/fmu.md advises C hosts of a pythonfmu
     * FMU (UUVSensors) to do; a native FMU under valgrind takes --clean-exit. */
    fflush(stdout);
    fflush(stderr);
    _exit(0);
}
