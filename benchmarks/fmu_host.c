/* Minimal FMI 2.0 Co-Simulation host for benchmarks/bench_fmu.py: loads an unzipped FMU's
 * binary, runs it from 0 to tf at a fixed communication step reading a few outputs per step,
 * and prints the wall time of the stepping loop (s) and the last output values.
 *
 * usage: fmu_host LIBRARY GUID TF DT VR [VR ...] */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env; (void)category;
    fprintf(stderr, "[%s] status %d: %s\n", name, status, message);
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

#define LOAD(name) \
    name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv) {
    if (argc < 6) { fprintf(stderr, "usage: %s LIB GUID TF DT VR...\n", argv[0]); return 2; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2GetReal) LOAD(fmi2Terminate)
    LOAD(fmi2FreeInstance)
    double tf = atof(argv[3]), dt = atof(argv[4]);
    int nvr = argc - 5;
    fmi2ValueReference *vr = calloc(nvr, sizeof *vr);
    double *y = calloc(nvr, sizeof *y);
    for (int i = 0; i < nvr; ++i) vr[i] = (fmi2ValueReference)atol(argv[5 + i]);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, argv[2], "", &cb, fmi2False,
                                      fmi2False);
    if (!c) return 3;
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK ||
        fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK)
        return 4;
    long n = (long)(tf / dt + 0.5);
    double t0 = now();
    for (long k = 0; k < n; ++k) {
        if (fmi2DoStep(c, k * dt, dt, fmi2True) != fmi2OK) return 5;
        if (fmi2GetReal(c, vr, nvr, y) != fmi2OK) return 6;
    }
    double wall = now() - t0;
    printf("%.6f", wall);
    for (int i = 0; i < nvr; ++i) printf(" %.17g", y[i]);
    printf("\n");
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    return 0;
}
