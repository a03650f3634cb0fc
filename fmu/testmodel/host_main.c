/*
 * host_main.c - a minimal FMI 2.0 co-simulation importer in plain C.
 *
 * Proves that an FMU built on the glue runs in a process without Python:
 * it loads the shared library with dlopen, instantiates the first-order test
 * model (fmu/testmodel), runs it and prints the final output. It knows the
 * test model's value references (u = 5, x = 6).
 *
 *   usage: host_main <path/to/Fmi2GlueTest.so> <GUID> [steps [h [u]]]
 *   defaults: 100 steps of h = 0.01 with u = 1.0; T, k, x0 keep their
 *   start values. Prints "x=<value>" with 17 significant digits.
 *   Exit status: 0 on success, 1 on any failure (reason on stderr).
 *
 * Build: gcc -std=c11 -Wall -Wextra -Werror -O2 -I<fmi2 headers> \
 *            host_main.c -o host_main -ldl
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define VR_U 5u
#define VR_X 6u

static void host_logger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                        fmi2String category, fmi2String message, ...)
{
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] status %d %s: ", instanceName ? instanceName : "?", (int)status,
            category ? category : "?");
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

/* Look up one symbol; dlsym's object pointer is copied into the function
   pointer with memcpy (the POSIX-sanctioned conversion). */
static int load(void *library, const char *name, void *function_pointer, size_t size)
{
    void *symbol = dlsym(library, name);
    if (symbol == NULL) {
        fprintf(stderr, "host_main: missing symbol %s: %s\n", name, dlerror());
        return 1;
    }
    memcpy(function_pointer, &symbol, size);
    return 0;
}

#define LOAD(var, name) load(library, name, &(var), sizeof(var))

static int check(fmi2Status status, const char *what)
{
    if (status > fmi2Warning) {
        fprintf(stderr, "host_main: %s failed with status %d\n", what, (int)status);
        return 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: %s <library.so> <GUID> [steps [h [u]]]\n", argv[0]);
        return 1;
    }
    const int steps = argc > 3 ? atoi(argv[3]) : 100;
    const double h = argc > 4 ? atof(argv[4]) : 0.01;
    const double u = argc > 5 ? atof(argv[5]) : 1.0;

    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) {
        fprintf(stderr, "host_main: cannot load %s: %s\n", argv[1], dlerror());
        return 1;
    }

    fmi2InstantiateTYPE *instantiate = NULL;
    fmi2FreeInstanceTYPE *free_instance = NULL;
    fmi2SetupExperimentTYPE *setup_experiment = NULL;
    fmi2EnterInitializationModeTYPE *enter_initialization = NULL;
    fmi2ExitInitializationModeTYPE *exit_initialization = NULL;
    fmi2SetRealTYPE *set_real = NULL;
    fmi2GetRealTYPE *get_real = NULL;
    fmi2DoStepTYPE *do_step = NULL;
    fmi2TerminateTYPE *terminate = NULL;
    if (LOAD(instantiate, "fmi2Instantiate") || LOAD(free_instance, "fmi2FreeInstance") ||
        LOAD(setup_experiment, "fmi2SetupExperiment") || LOAD(enter_initialization, "fmi2EnterInitializationMode") ||
        LOAD(exit_initialization, "fmi2ExitInitializationMode") || LOAD(set_real, "fmi2SetReal") ||
        LOAD(get_real, "fmi2GetReal") || LOAD(do_step, "fmi2DoStep") || LOAD(terminate, "fmi2Terminate")) {
        dlclose(library);
        return 1;
    }

    const fmi2CallbackFunctions callbacks = {host_logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("host", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False, fmi2False);
    if (c == NULL) {
        fprintf(stderr, "host_main: fmi2Instantiate returned NULL\n");
        dlclose(library);
        return 1;
    }

    const fmi2ValueReference vr_u = VR_U;
    const fmi2ValueReference vr_x = VR_X;
    const double stop_time = steps * h;
    double x = 0.0;
    int failed = check(setup_experiment(c, fmi2False, 0.0, 0.0, fmi2True, stop_time), "fmi2SetupExperiment") ||
                 check(enter_initialization(c), "fmi2EnterInitializationMode") ||
                 check(set_real(c, &vr_u, 1, &u), "fmi2SetReal(u)") ||
                 check(exit_initialization(c), "fmi2ExitInitializationMode");
    for (int i = 0; !failed && i < steps; i++) {
        failed = check(do_step(c, i * h, h, fmi2True), "fmi2DoStep");
    }
    if (!failed) {
        failed = check(get_real(c, &vr_x, 1, &x), "fmi2GetReal(x)") || check(terminate(c), "fmi2Terminate");
    }
    free_instance(c);
    dlclose(library);
    if (failed) {
        return 1;
    }
    printf("x=%.17g\n", x);
    return 0;
}
