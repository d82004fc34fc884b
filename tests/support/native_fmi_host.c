/* A native FMI 2.0 co-simulation host in plain C: no Python of its own, so a pythonfmu FMU
 * runs only when libpython is preloaded (Linux: LD_PRELOAD=libpython3.X.so) and PYTHONPATH
 * points at a site-packages with the FMU's runtime requirements.
 *
 * usage: native_fmi_host UNZIPDIR MODEL_IDENTIFIER GUID STEP N_STEPS VR[,VR...] [VR=VALUE...]
 * Sets the VR=VALUE start values, initialises, takes N_STEPS steps of STEP seconds and
 * prints "time,value,..." of the listed value references after initialisation and after
 * every step.
 *
 * build: gcc -O2 -o native_fmi_host native_fmi_host.c -ldl
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef int fmi2Status; /* 0 ok, 1 warning, 2 discard, 3 error, 4 fatal */

typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                      fmi2Boolean, fmi2Real);
typedef fmi2Status (*ComponentCall)(fmi2Component);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*RealAccess)(fmi2Component, const fmi2ValueReference *, size_t,
                                 fmi2Real *);

static void logger(void *env, const char *instance, fmi2Status status, const char *category,
                   const char *message, ...) {
    va_list args;
    (void)env;
    (void)category;
    fprintf(stderr, "[%s status %d] ", instance, status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void *symbol(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "missing %s: %s\n", name, dlerror());
        exit(2);
    }
    return f;
}

#define CHECK(call, what)                                                   \
    do {                                                                    \
        fmi2Status s_ = (call);                                             \
        if (s_ > 1) {                                                       \
            fprintf(stderr, "%s failed with status %d\n", what, s_);        \
            return 1;                                                       \
        }                                                                   \
    } while (0)

int main(int argc, char **argv) {
    char path[4096], resources[4096];
    fmi2ValueReference outputs[256];
    fmi2Real values[256];
    size_t n_outputs = 0;
    if (argc < 7) {
        fprintf(stderr, "usage: %s UNZIPDIR MODEL_IDENTIFIER GUID STEP N_STEPS VR[,VR...] "
                        "[VR=VALUE...]\n", argv[0]);
        return 2;
    }
    const char *unzipdir = argv[1], *identifier = argv[2], *guid = argv[3];
    double step = atof(argv[4]);
    long n_steps = atol(argv[5]);
    for (char *vr = strtok(argv[6], ","); vr && n_outputs < 256; vr = strtok(NULL, ","))
        outputs[n_outputs++] = (fmi2ValueReference)strtoul(vr, NULL, 10);

    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", unzipdir, identifier);
    snprintf(resources, sizeof resources, "file://%s/resources", unzipdir);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        return 2;
    }
    Instantiate instantiate = (Instantiate)symbol(library, "fmi2Instantiate");
    SetupExperiment setup = (SetupExperiment)symbol(library, "fmi2SetupExperiment");
    ComponentCall enter = (ComponentCall)symbol(library, "fmi2EnterInitializationMode");
    ComponentCall exit_init = (ComponentCall)symbol(library, "fmi2ExitInitializationMode");
    ComponentCall terminate = (ComponentCall)symbol(library, "fmi2Terminate");
    void (*free_instance)(fmi2Component) = symbol(library, "fmi2FreeInstance");
    DoStep do_step = (DoStep)symbol(library, "fmi2DoStep");
    RealAccess get_real = (RealAccess)symbol(library, "fmi2GetReal");
    RealAccess set_real = (RealAccess)symbol(library, "fmi2SetReal");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component instance = instantiate("native", 1 /* fmi2CoSimulation */, guid, resources,
                                         &callbacks, 0, 1);
    if (!instance) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    CHECK(setup(instance, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    for (int i = 7; i < argc; ++i) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
        fmi2Real value = atof(strchr(argv[i], '=') + 1);
        CHECK(set_real(instance, &vr, 1, &value), "fmi2SetReal");
    }
    CHECK(enter(instance), "fmi2EnterInitializationMode");
    CHECK(exit_init(instance), "fmi2ExitInitializationMode");
    for (long k = 0; k <= n_steps; ++k) {
        /* Communication points are k * STEP and a step spans two of them, as in fmpy, so
         * both hosts hand the FMU bit-identical step sizes. */
        if (k > 0)
            CHECK(do_step(instance, (k - 1) * step, k * step - (k - 1) * step, 1),
                  "fmi2DoStep");
        CHECK(get_real(instance, outputs, n_outputs, values), "fmi2GetReal");
        printf("%.17g", k * step);
        for (size_t i = 0; i < n_outputs; ++i) printf(",%.17g", values[i]);
        printf("\n");
    }
    CHECK(terminate(instance), "fmi2Terminate");
    free_instance(instance);
    /* A normal exit runs the libraries' exit handlers: with pythonfmu 0.7.0's stock
     * wrapper it aborts ("free(): corrupted unsorted chunks"), which our FMUs prevent, and
     * Python's finalisation in the wrapper's thread can still crash with scipy and
     * python-control loaded. QUICK_EXIT=1 skips those handlers (the results are printed). */
    fflush(stdout);
    if (getenv("QUICK_EXIT")) _exit(0);
    return 0;
}
