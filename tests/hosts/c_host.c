/* A minimal FMI 2.0 co-simulation host in C (tests/hosts/test_c_host.py): loads an FMU's
 * binary with dlopen, no Python in the process and no LD_PRELOAD.
 *   c_host BINARY RESOURCE_URI VR_MODE MODE VR_OUT STEPS H [VR_REAL VALUE]
 * instantiates, sets the String `mode` (and one Real parameter), initializes, saves the FMU state, takes STEPS steps
 * of H seconds and prints the Real VR_OUT, restores the state, takes the same steps and
 * prints it again; exit 0 only if every call returned fmi2OK. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *C;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t);
    void (*free)(void *);
    void *step_finished;
    void *env;
} Callbacks;

static void logger(void *env, const char *name, int status, const char *cat, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    printf("log [%d] %s %s: ", status, name, cat ? cat : "");
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
    (void)env;
}

#define LOAD(T, f) __typeof__(T) f = (__typeof__(T))dlsym(lib, #f); if (!f) { printf("missing %s\n", #f); return 2; }
#define OK(call) do { int s_ = (call); if (s_ != 0) { printf("%s returned %d\n", #call, s_); return 3; } } while (0)

int main(int argc, char **argv) {
    if (argc != 8 && argc != 10) {
        fprintf(stderr, "usage: c_host BINARY URI VR_MODE MODE VR_OUT STEPS H [VR_REAL VALUE]\n");
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { printf("dlopen: %s\n", dlerror()); return 2; }
    unsigned vr_mode = (unsigned)atoi(argv[3]), vr_out = (unsigned)atoi(argv[5]);
    int steps = atoi(argv[6]);
    double h = atof(argv[7]);
    LOAD(C (*)(const char *, int, const char *, const char *, const Callbacks *, int, int), fmi2Instantiate);
    LOAD(int (*)(C, unsigned const *, size_t, const char *const *), fmi2SetString);
    LOAD(int (*)(C, unsigned const *, size_t, const double *), fmi2SetReal);
    LOAD(int (*)(C, int, double, double, int, double), fmi2SetupExperiment);
    LOAD(int (*)(C), fmi2EnterInitializationMode);
    LOAD(int (*)(C), fmi2ExitInitializationMode);
    LOAD(int (*)(C, double, double, int), fmi2DoStep);
    LOAD(int (*)(C, unsigned const *, size_t, double *), fmi2GetReal);
    LOAD(int (*)(C, void **), fmi2GetFMUstate);
    LOAD(int (*)(C, void *), fmi2SetFMUstate);
    LOAD(int (*)(C, void **), fmi2FreeFMUstate);
    LOAD(int (*)(C), fmi2Terminate);
    LOAD(void (*)(C), fmi2FreeInstance);
    Callbacks cb = {logger, calloc, free, 0, 0};
    C c = fmi2Instantiate("c_host", 1, "", argv[2], &cb, 0, 0);
    if (!c) { printf("fmi2Instantiate failed\n"); return 4; }
    const char *mode = argv[4];
    OK(fmi2SetString(c, &vr_mode, 1, &mode));
    if (argc == 10) {
        unsigned vr = (unsigned)atoi(argv[8]);
        double v = atof(argv[9]);
        OK(fmi2SetReal(c, &vr, 1, &v));
    }
    OK(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    OK(fmi2EnterInitializationMode(c));
    OK(fmi2ExitInitializationMode(c));
    void *state = 0;
    OK(fmi2GetFMUstate(c, &state));
    for (int pass = 0; pass < 2; pass++) {
        if (pass) OK(fmi2SetFMUstate(c, state));
        for (int k = 0; k < steps; k++) OK(fmi2DoStep(c, k * h, h, 1));
        double y;
        OK(fmi2GetReal(c, &vr_out, 1, &y));
        printf("value %.17g\n", y);
    }
    OK(fmi2FreeFMUstate(c, &state));
    OK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    printf("done\n");
    return 0;
}
