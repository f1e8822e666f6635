/* A minimal FMI 3.0 co-simulation host (no Python), used by tests/test_chost.py for the native
 * AttitudeEstimator_fmi3.fmu.  Compile with -I <fmpy>/c-code (the FMI 3.0 headers fmpy ships).
 *
 *   fmi3_host <binary.so> <unzip dir> <token> <steps> <vr of 9 inputs...> <vr roll> <vr pitch> <vr yaw> <vr status>
 *             [--inputs FILE] [--real VR VALUE]... [--integer VR N]... [--boolean VR 0|1]... [--expect-refused]
 *
 * As fmi_host.c (FMI 2.0): the rows of FILE (<steps> x 9 doubles) or a still, level vehicle; one
 * line per step (roll, pitch, yaw with %a, status); --expect-refused: fmi3ExitInitializationMode
 * must return fmi3Error.  Always terminates, frees, dlcloses and returns from main.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String cat, fmi3String msg)
{
    (void)env; (void)cat;
    fprintf(stderr, "[fmi3 status %d] %s\n", (int)status, msg);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "no %s\n", #name); return 2; }

int main(int argc, char **argv)
{
    if (argc < 5 + 9 + 4) { fprintf(stderr, "usage: see source\n"); return 2; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    LOAD(fmi3InstantiateCoSimulation)
    LOAD(fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationMode)
    LOAD(fmi3SetFloat64)
    LOAD(fmi3SetBoolean)
    LOAD(fmi3SetInt32)
    LOAD(fmi3GetFloat64)
    LOAD(fmi3GetInt32)
    LOAD(fmi3DoStep)
    LOAD(fmi3Terminate)
    LOAD(fmi3FreeInstance)
    char res[4096];
    snprintf(res, sizeof res, "%s/resources/", argv[2]);
    fmi3Instance c = fmi3InstantiateCoSimulation("chost3", argv[3], res, fmi3False, fmi3True, fmi3False, fmi3False,
                                                 NULL, 0, NULL, logger, NULL);
    if (!c) { fprintf(stderr, "fmi3InstantiateCoSimulation failed\n"); return 4; }
    int steps = atoi(argv[4]);
    fmi3ValueReference in[9], out[3], st;
    for (int i = 0; i < 9; i++) in[i] = (fmi3ValueReference)atoi(argv[5 + i]);
    for (int i = 0; i < 3; i++) out[i] = (fmi3ValueReference)atoi(argv[14 + i]);
    st = (fmi3ValueReference)atoi(argv[17]);
    FILE *inputs = NULL;
    int expect_refused = 0;
    for (int a = 18; a < argc; a++) {
        if (!strcmp(argv[a], "--inputs") && a + 1 < argc) {
            inputs = fopen(argv[++a], "rb");
            if (!inputs) { fprintf(stderr, "cannot open %s\n", argv[a]); return 2; }
        } else if (!strcmp(argv[a], "--real") && a + 2 < argc) {
            fmi3ValueReference vr = (fmi3ValueReference)atoi(argv[a + 1]);
            double v = strtod(argv[a + 2], NULL);
            a += 2;
            if (fmi3SetFloat64(c, &vr, 1, &v, 1)) { fprintf(stderr, "setFloat64 %u failed\n", vr); return 5; }
        } else if (!strcmp(argv[a], "--integer") && a + 2 < argc) {
            fmi3ValueReference vr = (fmi3ValueReference)atoi(argv[a + 1]);
            fmi3Int32 v = atoi(argv[a + 2]);
            a += 2;
            if (fmi3SetInt32(c, &vr, 1, &v, 1)) { fprintf(stderr, "setInt32 %u failed\n", vr); return 5; }
        } else if (!strcmp(argv[a], "--boolean") && a + 2 < argc) {
            fmi3ValueReference vr = (fmi3ValueReference)atoi(argv[a + 1]);
            fmi3Boolean v = atoi(argv[a + 2]) != 0;
            a += 2;
            if (fmi3SetBoolean(c, &vr, 1, &v, 1)) { fprintf(stderr, "setBoolean %u failed\n", vr); return 5; }
        } else if (!strcmp(argv[a], "--expect-refused")) {
            expect_refused = 1;
        } else {
            fprintf(stderr, "unknown option %s\n", argv[a]); return 2;
        }
    }
    if (fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0)) { fprintf(stderr, "enter init failed\n"); return 5; }
    fmi3Status rc = fmi3ExitInitializationMode(c);
    if (expect_refused) {
        fmi3FreeInstance(c);
        if (inputs) fclose(inputs);
        dlclose(lib);
        if (rc != fmi3Error) { fprintf(stderr, "exit initialisation returned %d, not fmi3Error\n", (int)rc); return 7; }
        printf("refused\n");
        return 0;
    }
    if (rc) { fprintf(stderr, "initialisation failed (%d)\n", (int)rc); return 5; }
    double u[9] = {0.0, 0.0, 0.0, 0.0, 0.0, -9.80665, 30.7198, -4.1355, 39.0659}, y[3] = {0}, last = 0;
    fmi3Int32 status = -1;
    fmi3Boolean ev, term, early;
    for (int k = 0; k < steps; k++) {
        if (inputs && fread(u, sizeof(double), 9, inputs) != 9) { fprintf(stderr, "short input file\n"); return 2; }
        if (fmi3SetFloat64(c, in, 9, u, 9) || fmi3DoStep(c, k * 0.01, 0.01, fmi3True, &ev, &term, &early, &last)) {
            fprintf(stderr, "step %d failed\n", k); return 6;
        }
        if (inputs || k == steps - 1) {
            fmi3GetFloat64(c, out, 3, y, 3);
            fmi3GetInt32(c, &st, 1, &status, 1);
            printf("%a %a %a %d\n", y[0], y[1], y[2], (int)status);
        }
    }
    if (inputs) fclose(inputs);
    fmi3Terminate(c);
    fmi3FreeInstance(c);
    dlclose(lib);
    return 0;
}
