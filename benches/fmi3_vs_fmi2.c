/* The same communication steps through the FMI 2.0 and the FMI 3.0 functions of one binary:
 * set x, xdot, v; DoStep; get F. Prints ns/step and a checksum (equal for both APIs: the same
 * core). scripts/bench runs it under callgrind with --toggle-collect on the three calls of each
 * API, for the FMI 3 / FMI 2 instruction ratio.
 *
 *   cc -O2 -o target/fmi3_vs_fmi2 benches/fmi3_vs_fmi2.c -ldl -lm
 *   target/fmi3_vs_fmi2 LIBRARY GUID fmi2|fmi3 SECONDS STEP [bank|bw]
 *
 * (alvarez2002, the FMU's start values; `bank`: identifier_model = 2, the observer bank; `bw`:
 * identifier_model = 3, the Bouc-Wen bank)
 */
#include <dlfcn.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *(*instantiate2_t)(const char *, int, const char *, const char *, const void *, int, int);
typedef int (*setup2_t)(void *, int, double, double, int, double);
typedef int (*mode_t_)(void *);
typedef int (*set_real_t)(void *, const unsigned *, size_t, const double *);
typedef int (*get_real_t)(void *, const unsigned *, size_t, double *);
typedef int (*do_step2_t)(void *, double, double, int);
typedef int (*set_int2_t)(void *, const unsigned *, size_t, const int *);
typedef int (*set_i32_3_t)(void *, const unsigned *, size_t, const int *, size_t);
typedef void (*free_t)(void *);

typedef void *(*instantiate3_t)(const char *, const char *, const char *, bool, bool, bool, bool,
                                const unsigned *, size_t, void *, void *, void *);
typedef int (*enter3_t)(void *, bool, double, double, bool, double);
typedef int (*set_f64_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*get_f64_t)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*do_step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);

struct callbacks2 {
    void *logger, *allocate, *free_memory, *step_finished, *environment;
};

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "missing %s\n", name);
        exit(2);
    }
    return p;
}

static void fail(const char *what) {
    fprintf(stderr, "%s failed\n", what);
    exit(1);
}

int main(int argc, char **argv) {
    if (argc != 6 && !(argc == 7 && (strcmp(argv[6], "bank") == 0 || strcmp(argv[6], "bw") == 0))) {
        fprintf(stderr, "usage: %s LIBRARY GUID fmi2|fmi3 SECONDS STEP [bank|bw]\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
    const char *guid = argv[2];
    bool v3 = strcmp(argv[3], "fmi3") == 0;
    double seconds = atof(argv[4]), h = atof(argv[5]);
    long steps = lround(seconds / h);
    const unsigned in_vr[3] = {0, 1, 2}, out_vr[1] = {10}, model_vr[1] = {1001};
    const int bank[1] = {argc == 7 && strcmp(argv[6], "bw") == 0 ? 3 : 2};
    bool use_bank = argc == 7;
    double in[3], out[1], checksum = 0.0;
    void *c;
    set_real_t set2 = 0;
    get_real_t get2 = 0;
    do_step2_t step2 = 0;
    set_f64_t set3 = 0;
    get_f64_t get3 = 0;
    do_step3_t step3 = 0;
    if (v3) {
        c = ((instantiate3_t)sym(lib, "fmi3InstantiateCoSimulation"))(
            "bench", guid, NULL, false, false, false, false, NULL, 0, NULL, NULL, NULL);
        if (c && use_bank && ((set_i32_3_t)sym(lib, "fmi3SetInt32"))(c, model_vr, 1, bank, 1))
            fail("fmi3SetInt32");
        if (!c || ((enter3_t)sym(lib, "fmi3EnterInitializationMode"))(c, false, 0, 0, false, 0) ||
            ((mode_t_)sym(lib, "fmi3ExitInitializationMode"))(c))
            fail("fmi3 initialization");
        set3 = (set_f64_t)sym(lib, "fmi3SetFloat64");
        get3 = (get_f64_t)sym(lib, "fmi3GetFloat64");
        step3 = (do_step3_t)sym(lib, "fmi3DoStep");
    } else {
        struct callbacks2 cb = {0};
        c = ((instantiate2_t)sym(lib, "fmi2Instantiate"))("bench", 1, guid, NULL, &cb, 0, 0);
        if (c && use_bank && ((set_int2_t)sym(lib, "fmi2SetInteger"))(c, model_vr, 1, bank))
            fail("fmi2SetInteger");
        if (!c || ((setup2_t)sym(lib, "fmi2SetupExperiment"))(c, 0, 0, 0, 0, 0) ||
            ((mode_t_)sym(lib, "fmi2EnterInitializationMode"))(c) ||
            ((mode_t_)sym(lib, "fmi2ExitInitializationMode"))(c))
            fail("fmi2 initialization");
        set2 = (set_real_t)sym(lib, "fmi2SetReal");
        get2 = (get_real_t)sym(lib, "fmi2GetReal");
        step2 = (do_step2_t)sym(lib, "fmi2DoStep");
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long i = 0; i < steps; i++) {
        double t = i * h, w = 8.6 * M_PI;
        /* experiment 1's inputs (docs/model.md §5) */
        in[0] = 0.0115 * sin(w * t);
        in[1] = 0.0115 * w * cos(w * t);
        in[2] = fabs(sin(1.2 * M_PI * t));
        if (v3) {
            bool event, terminate, early;
            double last;
            if (set3(c, in_vr, 3, in, 3) || step3(c, t, h, true, &event, &terminate, &early, &last) ||
                get3(c, out_vr, 1, out, 1))
                fail("fmi3 step");
        } else {
            if (set2(c, in_vr, 3, in) || step2(c, t, h, 1) || get2(c, out_vr, 1, out))
                fail("fmi2 step");
        }
        checksum += out[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)steps;
    printf("%s steps %ld  ns/step %.1f  checksum %.17g\n", argv[3], steps, ns, checksum);
    ((free_t)sym(lib, v3 ? "fmi3FreeInstance" : "fmi2FreeInstance"))(c);
    return 0;
}
