/* fmi_bench - per-doStep timing of a native FMI 2.0 co-simulation FMU in a C host (no Python),
 * driven by fieldahrs.fmu.fmubench.
 *
 *   fmi_bench <binary.so> <unzip dir> <guid> <steps> <bias: 0|1|-1 (leave)> <vr bias_compensation>
 *             <vr of the 9 inputs> <vr of the 13 Real outputs> <vr status> [<method> <vr method>]
 *
 * With the last two, the Integer parameter ``method`` is set before initialisation (0: left).
 * Each step: the inputs of a vehicle turning at a constant body rate (gyro (0.3, -0.2, 0.5) rad/s,
 * acc and a biased magnetometer rotated accordingly; computed outside the timed window), then
 * timed: one fmi2SetReal of the 9 inputs, fmi2DoStep, one fmi2GetReal of the 13 outputs and one
 * fmi2GetInteger of status (CLOCK_MONOTONIC around the four calls, so the ~20 ns of a clock read
 * are included).  Prints one line of key=value:
 *   startup_us  dlopen + fmi2Instantiate + initialisation + the first completed doStep
 *   p50_ns p999_ns max_ns mean_ns  per timed step, over <steps> steps after the first
 *   clock_ns  the median cost of one clock_gettime pair with nothing between
 *   status    the last status output, roll/pitch/yaw the last outputs (%a)
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2_host.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* rotate v by angle a about the unit axis k (Rodrigues) */
static void rot(const double k[3], double a, const double v[3], double out[3])
{
    double c = cos(a), s = sin(a), d = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
    double x[3] = {k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]};
    for (int i = 0; i < 3; i++)
        out[i] = v[i] * c + x[i] * s + k[i] * d * (1 - c);
}

/* the sample at t: body rate w constant, so body-frame vectors turn by -|w| t about w */
static void inputs(double t, double u[9])
{
    static const double w[3] = {0.3, -0.2, 0.5}, g[3] = {0.0, 0.0, -9.80665},
                        m[3] = {30.7198, -4.1355, 39.0659}, bias[3] = {6.0, -4.0, 9.0};
    double n = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), k[3] = {w[0] / n, w[1] / n, w[2] / n};
    rot(k, -n * t, g, u + 3);
    rot(k, -n * t, m, u + 6);
    for (int i = 0; i < 3; i++) {
        u[i] = w[i];
        u[6 + i] += bias[i];
    }
}

int main(int argc, char **argv)
{
    if (argc != 7 + 9 + 13 + 1 && argc != 7 + 9 + 13 + 3) { fprintf(stderr, "usage: see source\n"); return 2; }
    int method = argc > 30 ? atoi(argv[30]) : 0;
    fmi2ValueReference vr_method = argc > 31 ? (fmi2ValueReference)atoi(argv[31]) : 0;
    long steps = atol(argv[4]);
    int bias = atoi(argv[5]);
    fmi2ValueReference vr_bias = (fmi2ValueReference)atoi(argv[6]), in[9], out[13], st;
    for (int i = 0; i < 9; i++) in[i] = (fmi2ValueReference)atoi(argv[7 + i]);
    for (int i = 0; i < 13; i++) out[i] = (fmi2ValueReference)atoi(argv[16 + i]);
    st = (fmi2ValueReference)atoi(argv[29]);
    double *d = malloc(sizeof(double) * (size_t)(steps > 1 ? steps : 1));
    if (!d) return 2;
    double u[9], y[13];
    int status = -1;
    inputs(0.0, u);

    double t0 = now_ns();
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    LOAD(Instantiate_t, fmi2Instantiate)
    LOAD(Setup_t, fmi2SetupExperiment)
    LOAD(Mode_t, fmi2EnterInitializationMode)
    LOAD(Mode_t, fmi2ExitInitializationMode)
    LOAD(SetReal_t, fmi2SetReal)
    LOAD(GetReal_t, fmi2GetReal)
    LOAD(GetInteger_t, fmi2GetInteger)
    LOAD(SetBoolean_t, fmi2SetBoolean)
    LOAD(SetInteger_t, fmi2SetInteger)
    LOAD(DoStep_t, fmi2DoStep)
    LOAD(Mode_t, fmi2Terminate)
    LOAD(Free_t, fmi2FreeInstance)
    char uri[4096];
    snprintf(uri, sizeof uri, "file://%s/resources", argv[2]);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("bench", 1 /* fmi2CoSimulation */, argv[3], uri, &cb, 0, 0);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 4; }
    if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)) return 5;
    if (bias >= 0 && fmi2SetBoolean(c, &vr_bias, 1, &bias)) return 5;
    if (method > 0 && fmi2SetInteger(c, &vr_method, 1, &method)) return 5;
    if (fmi2EnterInitializationMode(c) || fmi2ExitInitializationMode(c)) { fprintf(stderr, "init failed\n"); return 5; }
    if (fmi2SetReal(c, in, 9, u) || fmi2DoStep(c, 0.0, 0.01, 1) || fmi2GetReal(c, out, 13, y)) return 6;
    double startup = now_ns() - t0;

    for (long k = 0; k < steps; k++) {
        double t = (k + 1) * 0.01;
        inputs(t, u);
        double a = now_ns();
        int r = fmi2SetReal(c, in, 9, u) | fmi2DoStep(c, t, 0.01, 1) | fmi2GetReal(c, out, 13, y) |
                fmi2GetInteger(c, &st, 1, &status);
        d[k] = now_ns() - a;
        if (r) { fprintf(stderr, "step %ld failed\n", k); return 6; }
    }
    double sum = 0;
    for (long k = 0; k < steps; k++) sum += d[k];
    qsort(d, (size_t)steps, sizeof *d, cmp);
    double clk[1001];
    for (int i = 0; i < 1001; i++) { double a = now_ns(); clk[i] = now_ns() - a; }
    qsort(clk, 1001, sizeof *clk, cmp);
    long i999 = (long)ceil(0.999 * steps) - 1;
    printf("startup_us=%.1f p50_ns=%.0f p999_ns=%.0f max_ns=%.0f mean_ns=%.1f clock_ns=%.0f status=%d "
           "roll=%a pitch=%a yaw=%a\n",
           startup / 1e3, steps ? d[steps / 2] : 0.0, steps ? d[i999 < 0 ? 0 : i999] : 0.0,
           steps ? d[steps - 1] : 0.0, steps ? sum / steps : 0.0, clk[500], status, y[0], y[1], y[2]);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    dlclose(lib);
    free(d);
    return 0;
}
