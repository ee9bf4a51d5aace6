/*
 * A dependency-free C harness for any FMI 2.0 Co-Simulation binary with the MRDamper
 * interface: dlopens it, runs the paper's experiment 1 (docs/model.md §5) with one step =
 * fmi2SetReal(x, xdot, v) + fmi2DoStep + fmi2GetReal(F and four estimates), and prints ns per
 * step and a checksum. Value references and types are looked up by name in the
 * modelDescription.xml given, so the harness needs no edit when the table changes.
 *
 *   cc -O2 -o target/harness benches/harness.c -ldl -lm
 *   target/harness BINARY.so modelDescription.xml [seconds] [step] [name=value ...]
 *
 * Each name=value is set before initialisation with fmi2SetReal, fmi2SetInteger or
 * fmi2SetBoolean, as the variable's type in the model description says (a Boolean as 0/1 or
 * false/true). The four estimates read after F are theta1..4 (the paper's identifier), or with
 * identifier_model=2 or 3 (the observer bank or the Bouc-Wen bank, whose theta1..4 stay at their
 * start values) its recovered yield_force, post_yield_damping, stiffness_hat and force_offset,
 * as benches/common/mod.rs reads them.
 *
 * Build and run by scripts/bench. Only libc, libdl and libm.
 */
#define _DEFAULT_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* The FMI 2.0 types this harness needs (fmi2TypesPlatform.h, fmi2FunctionTypes.h). */
typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef int fmi2Status; /* fmi2OK = 0 */
typedef struct {
    void *logger, *allocateMemory, *freeMemory, *stepFinished, *componentEnvironment;
} fmi2CallbackFunctions;
typedef fmi2Component (*Instantiate)(fmi2String, int, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*Setup)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                            fmi2Real);
typedef fmi2Status (*Simple)(fmi2Component);
typedef void (*Free)(fmi2Component);
typedef fmi2Status (*Reals)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetReals)(fmi2Component, const fmi2ValueReference *, size_t,
                               const fmi2Real *);
typedef fmi2Status (*SetIntegers)(fmi2Component, const fmi2ValueReference *, size_t,
                                  const fmi2Integer *);
typedef fmi2Status (*SetBooleans)(fmi2Component, const fmi2ValueReference *, size_t,
                                  const fmi2Boolean *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

static char *xml;

static char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); exit(2); }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (!s || fread(s, 1, (size_t)n, f) != (size_t)n) { fprintf(stderr, "read %s\n", path); exit(2); }
    s[n] = 0;
    fclose(f);
    return s;
}

/* The attribute value of `key` of the ScalarVariable called `name` (this model description
 * writes `name` first; other elements, such as the <Output name=...> of <VendorAnnotations>, also
 * have names). */
static const char *attribute(const char *name, const char *key, char *out, size_t size) {
    char pattern[128];
    snprintf(pattern, sizeof pattern, "<ScalarVariable name=\"%s\"", name);
    const char *p = strstr(xml, pattern);
    if (!p) { fprintf(stderr, "variable %s not in the model description\n", name); exit(2); }
    const char *end = strchr(p, '>');
    snprintf(pattern, sizeof pattern, "%s=\"", key);
    const char *a = strstr(p, pattern);
    if (!a || a > end) { fprintf(stderr, "%s has no %s\n", name, key); exit(2); }
    a += strlen(pattern);
    size_t n = strcspn(a, "\"");
    if (n >= size) n = size - 1;
    memcpy(out, a, n);
    out[n] = 0;
    return out;
}

static fmi2ValueReference vr(const char *name) {
    char buf[32];
    return (fmi2ValueReference)strtoul(attribute(name, "valueReference", buf, sizeof buf), 0, 10);
}

/* The type element of the variable called `name` (Real, Integer, Boolean, String, Enumeration):
 * the first child element of its ScalarVariable. */
static const char *type_of(const char *name, char *out, size_t size) {
    char pattern[128];
    snprintf(pattern, sizeof pattern, "<ScalarVariable name=\"%s\"", name);
    const char *p = strstr(xml, pattern);
    if (!p) { fprintf(stderr, "variable %s not in the model description\n", name); exit(2); }
    p = strchr(p, '>');
    if (p) p = strchr(p, '<');
    if (!p || p[1] == '/') { fprintf(stderr, "%s has no type element\n", name); exit(2); }
    p++;
    size_t n = strcspn(p, " \t\r\n/>");
    if (n >= size) n = size - 1;
    memcpy(out, p, n);
    out[n] = 0;
    return out;
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) { fprintf(stderr, "%s not exported\n", name); exit(2); }
    return p;
}

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static void check(fmi2Status s, const char *what) {
    if (s != 0) { fprintf(stderr, "%s returned status %d\n", what, s); exit(1); }
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s BINARY.so modelDescription.xml [seconds] [step] [name=value ...]\n", argv[0]);
        return 2;
    }
    xml = read_file(argv[2]);
    double duration = argc > 3 ? atof(argv[3]) : 36.0;
    double h = argc > 4 ? atof(argv[4]) : 1e-3;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    Instantiate instantiate = (Instantiate)sym(lib, "fmi2Instantiate");
    Setup setup = (Setup)sym(lib, "fmi2SetupExperiment");
    Simple enter = (Simple)sym(lib, "fmi2EnterInitializationMode");
    Simple exit_init = (Simple)sym(lib, "fmi2ExitInitializationMode");
    Simple terminate = (Simple)sym(lib, "fmi2Terminate");
    Free free_instance = (Free)sym(lib, "fmi2FreeInstance");
    SetReals set_real = (SetReals)sym(lib, "fmi2SetReal");
    SetIntegers set_integer = (SetIntegers)sym(lib, "fmi2SetInteger");
    SetBooleans set_boolean = (SetBooleans)sym(lib, "fmi2SetBoolean");
    Reals get_real = (Reals)sym(lib, "fmi2GetReal");
    DoStep do_step = (DoStep)sym(lib, "fmi2DoStep");

    char guid[128];
    const char *g = strstr(xml, "guid=\"");
    if (!g) { fprintf(stderr, "no guid\n"); return 2; }
    g += 6;
    size_t n = strcspn(g, "\"");
    memcpy(guid, g, n);
    guid[n] = 0;

    fmi2CallbackFunctions callbacks = {0};
    fmi2Component c = instantiate("harness", 1 /* fmi2CoSimulation */, guid, "", &callbacks, 0, 0);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 1; }
    check(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    int bank = 0; /* identifier_model=2 or 3: read the bank's recovered quantities */
    for (int i = 5; i < argc; i++) {
        char name[64];
        const char *eq = strchr(argv[i], '=');
        if (!eq || (size_t)(eq - argv[i]) >= sizeof name) { fprintf(stderr, "bad %s\n", argv[i]); return 2; }
        memcpy(name, argv[i], (size_t)(eq - argv[i]));
        name[eq - argv[i]] = 0;
        fmi2ValueReference r = vr(name);
        char type[32];
        const char *text = eq + 1;
        type_of(name, type, sizeof type);
        if (strcmp(type, "Real") == 0) {
            double value = atof(text);
            check(set_real(c, &r, 1, &value), name);
        } else if (strcmp(type, "Integer") == 0) {
            fmi2Integer value = atoi(text);
            check(set_integer(c, &r, 1, &value), name);
            if (strcmp(name, "identifier_model") == 0) bank = value == 2 || value == 3;
        } else if (strcmp(type, "Boolean") == 0) {
            fmi2Boolean value = strcmp(text, "true") == 0 || atoi(text) != 0;
            check(set_boolean(c, &r, 1, &value), name);
        } else {
            fprintf(stderr, "%s: cannot set a %s\n", name, type);
            return 2;
        }
    }
    const fmi2ValueReference in[3] = {vr("x"), vr("xdot"), vr("v")};
    const fmi2ValueReference out[5] = {
        vr("F"), vr(bank ? "yield_force" : "theta1"), vr(bank ? "post_yield_damping" : "theta2"),
        vr(bank ? "stiffness_hat" : "theta3"), vr(bank ? "force_offset" : "theta4")};
    const double amplitude = 0.0115, omega = 8.6 * M_PI, voltage_omega = 1.2 * M_PI;
    long steps = lround(duration / h);
    double *inputs = malloc(sizeof(double) * 3 * (size_t)(steps + 1));
    for (long k = 0; k <= steps; k++) {
        double t = k * h;
        inputs[3 * k] = amplitude * sin(omega * t);
        inputs[3 * k + 1] = amplitude * omega * cos(omega * t);
        inputs[3 * k + 2] = fabs(sin(voltage_omega * t));
    }
    check(enter(c), "fmi2EnterInitializationMode");
    check(set_real(c, in, 3, inputs), "fmi2SetReal inputs");
    check(exit_init(c), "fmi2ExitInitializationMode");
    double values[5], checksum = 0.0;
    double start = now_ns();
    for (long k = 0; k < steps; k++) {
        fmi2Status s = set_real(c, in, 3, inputs + 3 * k);
        s |= do_step(c, k * h, (k + 1) * h - k * h, 1);
        s |= get_real(c, out, 5, values);
        if (s != 0) { fprintf(stderr, "step %ld failed\n", k); return 1; }
        checksum += values[0] + values[1] + values[2] + values[3] + values[4];
    }
    double elapsed = now_ns() - start;
    check(terminate(c), "fmi2Terminate");
    free_instance(c);
    printf("steps %ld  ns/step %.1f  checksum %.17g  final F %.17g %s [%.9g %.9g %.9g %.9g]\n",
           steps, elapsed / steps, checksum, values[0], bank ? "recovered" : "theta", values[1],
           values[2], values[3], values[4]);
    free(inputs);
    free(xml);
    return 0;
}
