/*
 * Load, instantiate, step, free and unload one FMU N times in one process, as a host that dlcloses the
 * library after each use does (the FMI Compliance Checker): tests/fmus/test_loader.py and
 * benchmarks/loader_cycles.py (issue 20, "Unloading").
 *
 * Usage: cycles UNZIPDIR MODEL_IDENTIFIER GUID FMI(2|3) N STEPS
 * Each cycle: dlopen binaries/<platform>/<id>.so, instantiate (co-simulation), initialize, STEPS steps of
 * 0.01 s, terminate, free, dlclose.  After each cycle it prints "CYCLE RSS_KIB" (the resident set from
 * /proc/self/statm) on stdout; any failure ends it with exit status 1.
 *
 * Build: gcc -std=c99 -O2 -Wall -Wextra -I <FMI headers> cycles.c -ldl -o cycles
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

static void logger2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] status %d %s: %s\n", instance ? instance : "?", (int)status, category ? category : "",
            message ? message : "");
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "status %d %s: %s\n", (int)status, category ? category : "", message ? message : "");
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "cycles: symbol %s not found: %s\n", name, dlerror());
        exit(1);
    }
    return p;
}

static void ok(int status, const char *what, long cycle) {
    if (status > 1) { /* worse than a warning (the same values in FMI 2.0 and 3.0) */
        fprintf(stderr, "cycles: %s failed with status %d in cycle %ld\n", what, status, cycle);
        exit(1);
    }
}

static long rss_kib(void) {
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f || fscanf(f, "%ld %ld", &pages, &resident) != 2) {
        perror("/proc/self/statm");
        exit(1);
    }
    fclose(f);
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static void *open_fmu(const char *dir, const char *platform, const char *id) {
    char path[8448];
    snprintf(path, sizeof path, "%s/binaries/%s/%s.so", dir, platform, id);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "cycles: cannot load %s: %s\n", path, dlerror());
        exit(1);
    }
    return lib;
}

static void close_fmu(void *lib) {
    if (dlclose(lib) != 0) {
        fprintf(stderr, "cycles: dlclose: %s\n", dlerror());
        exit(1);
    }
}

static void cycle2(const char *dir, const char *id, const char *guid, long steps, long k) {
    char uri[8448];
    fmi2CallbackFunctions cb = {logger2, calloc, free, NULL, NULL};
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    void *lib = open_fmu(dir, "linux64", id);
    fmi2InstantiateTYPE *inst = (fmi2InstantiateTYPE *)sym(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)sym(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)sym(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_ = (fmi2ExitInitializationModeTYPE *)sym(lib, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *step = (fmi2DoStepTYPE *)sym(lib, "fmi2DoStep");
    fmi2TerminateTYPE *term = (fmi2TerminateTYPE *)sym(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE *freei = (fmi2FreeInstanceTYPE *)sym(lib, "fmi2FreeInstance");
    fmi2Component c = inst("cycle", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "cycles: fmi2Instantiate returned NULL in cycle %ld\n", k);
        exit(1);
    }
    ok(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", k);
    ok(enter(c), "fmi2EnterInitializationMode", k);
    ok(exit_(c), "fmi2ExitInitializationMode", k);
    for (long n = 0; n < steps; ++n) ok(step(c, n * 0.01, 0.01, fmi2True), "fmi2DoStep", k);
    ok(term(c), "fmi2Terminate", k);
    freei(c);
    close_fmu(lib);
}

static void cycle3(const char *dir, const char *id, const char *token, long steps, long k) {
    char res[8448];
    snprintf(res, sizeof res, "%s/resources/", dir);
    void *lib = open_fmu(dir, "x86_64-linux", id);
    fmi3InstantiateCoSimulationTYPE *inst = (fmi3InstantiateCoSimulationTYPE *)sym(lib, "fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE *enter = (fmi3EnterInitializationModeTYPE *)sym(lib, "fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE *exit_ = (fmi3ExitInitializationModeTYPE *)sym(lib, "fmi3ExitInitializationMode");
    fmi3DoStepTYPE *step = (fmi3DoStepTYPE *)sym(lib, "fmi3DoStep");
    fmi3TerminateTYPE *term = (fmi3TerminateTYPE *)sym(lib, "fmi3Terminate");
    fmi3FreeInstanceTYPE *freei = (fmi3FreeInstanceTYPE *)sym(lib, "fmi3FreeInstance");
    fmi3Instance c = inst("cycle", token, res, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, logger3, NULL);
    if (!c) {
        fprintf(stderr, "cycles: fmi3InstantiateCoSimulation returned NULL in cycle %ld\n", k);
        exit(1);
    }
    ok(enter(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), "fmi3EnterInitializationMode", k);
    ok(exit_(c), "fmi3ExitInitializationMode", k);
    for (long n = 0; n < steps; ++n) {
        fmi3Boolean event = fmi3False, stop = fmi3False, early = fmi3False;
        fmi3Float64 last = 0.0;
        ok(step(c, n * 0.01, 0.01, fmi3True, &event, &stop, &early, &last), "fmi3DoStep", k);
    }
    ok(term(c), "fmi3Terminate", k);
    freei(c);
    close_fmu(lib);
}

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: %s UNZIPDIR MODEL_IDENTIFIER GUID FMI N STEPS\n", argv[0]);
        return 2;
    }
    int fmi = atoi(argv[4]);
    long n = atol(argv[5]), steps = atol(argv[6]);
    for (long k = 1; k <= n; ++k) {
        if (fmi == 3) cycle3(argv[1], argv[2], argv[3], steps, k);
        else cycle2(argv[1], argv[2], argv[3], steps, k);
        printf("%ld %ld\n", k, rss_kib());
        fflush(stdout);
    }
    return 0;
}
