/*
 * The reference for the orchestrator benchmark: a plain C loop over a chain of three FMUs
 * a -> b -> c (output y = vr 1 of one to input u = vr 0 of the next) with exactly the calls the
 * orchestrator makes per base step (2 fmi2SetReal, 3 fmi2DoStep, 2 fmi2GetReal), no recording,
 * in the order of either master algorithm: Jacobi (set b and c from the outputs of the last
 * communication point, step all three, read a and b) or Gauss-Seidel (step a, read it, set b,
 * step b, read it, set c, step c: each step waits for the output before it).
 *
 * usage: c_master jacobi|gauss-seidel RESOURCES_URI STEPS REPEATS A.so A_GUID B.so B_GUID C.so C_GUID
 * prints one line per repeat: microseconds per step.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *fmi2Component;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void *stepFinished;
    void *componentEnvironment;
} Callbacks;
typedef fmi2Component (*InstantiateFn)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef int (*SetupFn)(fmi2Component, int, double, double, int, double);
typedef int (*ComponentFn)(fmi2Component);
typedef int (*RealFn)(fmi2Component, const unsigned *, size_t, double *);
typedef int (*DoStepFn)(fmi2Component, double, double, int);

typedef struct {
    InstantiateFn instantiate;
    SetupFn setup;
    ComponentFn enter, exit_init;
    RealFn get_real, set_real;
    DoStepFn do_step;
} Api;

static void logger(void *env, const char *name, int status, const char *category, const char *message, ...) {
    va_list args;
    (void)env; (void)category;
    va_start(args, message);
    fprintf(stderr, "[%d] %s: ", status, name);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void *symbol(void *lib, const char *name) {
    void *address = dlsym(lib, name);
    if (!address) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return address;
}

static Api load(const char *path) {
    Api api;
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); exit(2); }
    api.instantiate = (InstantiateFn)symbol(lib, "fmi2Instantiate");
    api.setup = (SetupFn)symbol(lib, "fmi2SetupExperiment");
    api.enter = (ComponentFn)symbol(lib, "fmi2EnterInitializationMode");
    api.exit_init = (ComponentFn)symbol(lib, "fmi2ExitInitializationMode");
    api.get_real = (RealFn)symbol(lib, "fmi2GetReal");
    api.set_real = (RealFn)symbol(lib, "fmi2SetReal");
    api.do_step = (DoStepFn)symbol(lib, "fmi2DoStep");
    return api;
}

static fmi2Component start(const Api *api, const char *name, const char *guid, const char *uri,
                           const Callbacks *cb, double stop) {
    fmi2Component c = api->instantiate(name, 1, guid, uri, cb, 0, 0);
    if (!c) { fprintf(stderr, "instantiate %s failed\n", name); exit(3); }
    if (api->setup(c, 0, 0.0, 0.0, 1, stop) || api->enter(c) || api->exit_init(c)) exit(3);
    return c;
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static const unsigned vr_u = 0, vr_y = 1;

/* Each order in a function of its own, so that neither loop's code depends on the other's. */
__attribute__((noinline)) static int jacobi_loop(const Api *a_api, const Api *b_api, const Api *c_api,
                                                 fmi2Component a, fmi2Component b, fmi2Component c,
                                                 long steps, double h) {
    double s = 0, y1 = 0;
    long n;
    int status = 0;
    status |= a_api->get_real(a, &vr_y, 1, &s);
    status |= b_api->get_real(b, &vr_y, 1, &y1);
    for (n = 0; n < steps; ++n) {
        double t = n * h;
        status |= b_api->set_real(b, &vr_u, 1, &s);
        status |= c_api->set_real(c, &vr_u, 1, &y1);
        status |= a_api->do_step(a, t, h, 1);
        status |= b_api->do_step(b, t, h, 1);
        status |= c_api->do_step(c, t, h, 1);
        status |= a_api->get_real(a, &vr_y, 1, &s);
        status |= b_api->get_real(b, &vr_y, 1, &y1);
        if (status) { fprintf(stderr, "FMU call failed at step %ld\n", n); return 3; }
    }
    return 0;
}

__attribute__((noinline)) static int gauss_seidel_loop(const Api *a_api, const Api *b_api, const Api *c_api,
                                                       fmi2Component a, fmi2Component b, fmi2Component c,
                                                       long steps, double h) {
    double s = 0, y1 = 0;
    long n;
    int status = 0;
    for (n = 0; n < steps; ++n) {
        double t = n * h;
        status |= a_api->do_step(a, t, h, 1);
        status |= a_api->get_real(a, &vr_y, 1, &s);
        status |= b_api->set_real(b, &vr_u, 1, &s);
        status |= b_api->do_step(b, t, h, 1);
        status |= b_api->get_real(b, &vr_y, 1, &y1);
        status |= c_api->set_real(c, &vr_u, 1, &y1);
        status |= c_api->do_step(c, t, h, 1);
        if (status) { fprintf(stderr, "FMU call failed at step %ld\n", n); return 3; }
    }
    return 0;
}

int main(int argc, char **argv) {
    Callbacks cb = {logger, calloc, free, NULL, NULL};
    long steps, repeats, r;
    double h = 1e-3;
    Api a_api, b_api, c_api;
    const char *uri;
    int gauss_seidel;
    if (argc != 11 || (strcmp(argv[1], "jacobi") && strcmp(argv[1], "gauss-seidel"))) {
        fprintf(stderr, "usage: c_master jacobi|gauss-seidel URI STEPS REPEATS A.so A_GUID B.so B_GUID C.so C_GUID\n");
        return 2;
    }
    gauss_seidel = strcmp(argv[1], "gauss-seidel") == 0;
    ++argv;
    uri = argv[1];
    steps = atol(argv[2]);
    repeats = atol(argv[3]);
    a_api = load(argv[4]);
    b_api = load(argv[6]);
    c_api = load(argv[8]);
    for (r = 0; r < repeats; ++r) {
        double stop = steps * h, t0, elapsed;
        fmi2Component a = start(&a_api, "a", argv[5], uri, &cb, stop);
        fmi2Component b = start(&b_api, "b", argv[7], uri, &cb, stop);
        fmi2Component c = start(&c_api, "c", argv[9], uri, &cb, stop);
        int status;
        t0 = now();
        status = gauss_seidel ? gauss_seidel_loop(&a_api, &b_api, &c_api, a, b, c, steps, h)
                              : jacobi_loop(&a_api, &b_api, &c_api, a, b, c, steps, h);
        if (status) return 3;
        elapsed = now() - t0;
        printf("%.6f\n", elapsed * 1e6 / steps);
        /* Instances are leaked on purpose: freeing is not part of the measurement. */
    }
    return 0;
}
