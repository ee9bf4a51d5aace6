/*
 * Cross-platform checks of the FMU's binary, compiled for Linux (cc) and for Windows (MinGW,
 * run under wine) from this one file, so that both platforms run exactly the same calls:
 *
 *   fmucheck inputs INPUTS SECONDS STEP
 *       writes experiment 1's inputs (x, xdot, v at every communication point, as benches/harness.c
 *       computes them) to INPUTS. Written once, on one platform, and read by every run below, so
 *       that the binaries under comparison get the same input bits (the harness's own sin/cos are
 *       the C library's and differ between glibc and msvcrt).
 *   fmucheck run LIBRARY MODEL_DESCRIPTION INPUTS OUT [--save=K,STATE] [--final=STATE] [name=value ...]
 *       experiment 1 through FMI 2.0: every output after every step into OUT; with --save, the
 *       serialized FMU state after step K (before step K+1's inputs) into STATE; with --final, the
 *       serialized state after the last step.
 *   fmucheck resume LIBRARY MODEL_DESCRIPTION INPUTS OUT K STATE [--final=STATE] [name=value ...]
 *       a new instance, initialized, restored from STATE (fmi2DeSerializeFMUstate +
 *       fmi2SetFMUstate), whose state serialized again must be STATE byte for byte; then the steps
 *       after K, their outputs into OUT (rows K.. of a `run`).
 *   fmucheck smoke LIBRARY MODEL_DESCRIPTION INSTANCES
 *       INSTANCES instances alive at once through FMI 2.0 and again through FMI 3.0: instantiate,
 *       initialize, step, get/set FMU state, serialize/deserialize, reset, terminate, free; a
 *       restored or reset instance must repeat its outputs bit for bit, instances with the same
 *       parameters must agree, and FMI 3.0 must agree with FMI 2.0.
 *
 * OUT is one text line with the output names, then one row of doubles per step (the machine's
 * little-endian IEEE 754 bytes; Integer and Boolean outputs converted, exactly). name=value
 * arguments are parameters set before initialization, as benches/harness.c takes them. Exit
 * status 0 on success, 1 on a failed check or FMI call, 2 on a usage or file error.
 *
 * Only the C library and <dlfcn.h> (benches/win/dlfcn.h for Windows).
 */
#define _DEFAULT_SOURCE
#include <dlfcn.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- FMI 2.0 and 3.0 types (fmi2FunctionTypes.h, fmi3FunctionTypes.h) ------------------- */
typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void *stepFinished;
    void *componentEnvironment;
} fmi2CallbackFunctions;
typedef fmi2Component (*Instantiate2)(const char *, int, const char *, const char *,
                                      const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*Setup2)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*Simple2)(fmi2Component);
typedef void (*Free2)(fmi2Component);
typedef fmi2Status (*GetReal2)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef fmi2Status (*SetReal2)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
typedef fmi2Status (*GetInt2)(fmi2Component, const fmi2ValueReference *, size_t, int *);
typedef fmi2Status (*SetInt2)(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef fmi2Status (*DoStep2)(fmi2Component, double, double, int);
typedef fmi2Status (*GetState2)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*SetState2)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*StateSize2)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*Serialize2)(fmi2Component, fmi2FMUstate, char *, size_t);
typedef fmi2Status (*Deserialize2)(fmi2Component, const char *, size_t, fmi2FMUstate *);

typedef void *fmi3Instance;
typedef void *fmi3FMUState;
typedef int fmi3Status;
typedef void (*LogMessage3)(void *, fmi3Status, const char *, const char *);
typedef fmi3Instance (*Instantiate3)(const char *, const char *, const char *, bool, bool, bool,
                                     bool, const unsigned *, size_t, void *, LogMessage3, void *);
typedef fmi3Status (*EnterInit3)(fmi3Instance, bool, double, double, bool, double);
typedef fmi3Status (*Simple3)(fmi3Instance);
typedef void (*Free3)(fmi3Instance);
typedef fmi3Status (*GetF64_3)(fmi3Instance, const unsigned *, size_t, double *, size_t);
typedef fmi3Status (*SetF64_3)(fmi3Instance, const unsigned *, size_t, const double *, size_t);
typedef fmi3Status (*SetI32_3)(fmi3Instance, const unsigned *, size_t, const int32_t *, size_t);
typedef fmi3Status (*DoStep3)(fmi3Instance, double, double, bool, bool *, bool *, bool *, double *);
typedef fmi3Status (*GetState3)(fmi3Instance, fmi3FMUState *);
typedef fmi3Status (*SetState3)(fmi3Instance, fmi3FMUState);
typedef fmi3Status (*StateSize3)(fmi3Instance, fmi3FMUState, size_t *);
typedef fmi3Status (*Serialize3)(fmi3Instance, fmi3FMUState, uint8_t *, size_t);
typedef fmi3Status (*Deserialize3)(fmi3Instance, const uint8_t *, size_t, fmi3FMUState *);

/* ---- helpers ------------------------------------------------------------------------------ */
static void die(int code, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    fputs("fmucheck: ", stderr);
    vfprintf(stderr, format, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(code);
}

static void ok(int status, const char *what) {
    if (status != 0) die(1, "%s returned status %d", what, status);
}

static void logger2(void *env, const char *instance, fmi2Status status, const char *category,
                    const char *message, ...) {
    (void)env;
    fprintf(stderr, "[%s %s status %d] %s\n", instance ? instance : "?", category ? category : "",
            status, message ? message : "");
}

static void logger3(void *env, fmi3Status status, const char *category, const char *message) {
    (void)env;
    fprintf(stderr, "[fmi3 %s status %d] %s\n", category ? category : "", status,
            message ? message : "");
}

static char *read_all(const char *path, size_t *size) {
    FILE *f = fopen(path, "rb"); /* binary: no CR-LF translation on Windows */
    if (!f) die(2, "cannot open %s", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (!s || fread(s, 1, (size_t)n, f) != (size_t)n) die(2, "cannot read %s", path);
    s[n] = 0;
    fclose(f);
    if (size) *size = (size_t)n;
    return s;
}

static void write_all(const char *path, const void *data, size_t size) {
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) die(2, "cannot write %s", path);
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) die(1, "%s is not exported", name);
    return p;
}

/* ---- the model description: variables in document order --------------------------------- */
typedef struct {
    char name[64];
    char type[16]; /* Real, Integer, Boolean, String, Enumeration */
    char causality[16];
    fmi2ValueReference vr;
} Variable;

static Variable *variables;
static int n_variables;
static char guid[128];

/* The value of attribute `key` in the start tag [tag, end), "" if absent. */
static void attribute(const char *tag, const char *end, const char *key, char *out, size_t size) {
    char pattern[40];
    snprintf(pattern, sizeof pattern, " %s=\"", key);
    const char *a = strstr(tag, pattern);
    out[0] = 0;
    if (!a || a > end) return;
    a += strlen(pattern);
    size_t n = strcspn(a, "\"");
    if (n >= size) n = size - 1;
    memcpy(out, a, n);
    out[n] = 0;
}

static void read_model_description(const char *path) {
    char *xml = read_all(path, NULL);
    const char *g = strstr(xml, "guid=\"");
    if (!g) die(2, "%s: no guid", path);
    g += 6;
    size_t n = strcspn(g, "\"");
    if (n >= sizeof guid) die(2, "%s: guid too long", path);
    memcpy(guid, g, n);
    guid[n] = 0;
    int capacity = 256;
    variables = malloc(sizeof(Variable) * (size_t)capacity);
    for (const char *p = strstr(xml, "<ScalarVariable "); p; p = strstr(p + 1, "<ScalarVariable ")) {
        const char *end = strchr(p, '>');
        if (!end) break;
        if (n_variables == capacity) variables = realloc(variables, sizeof(Variable) * (size_t)(capacity *= 2));
        Variable *v = &variables[n_variables++];
        char vr[32];
        attribute(p, end, "name", v->name, sizeof v->name);
        attribute(p, end, "causality", v->causality, sizeof v->causality);
        attribute(p, end, "valueReference", vr, sizeof vr);
        v->vr = (fmi2ValueReference)strtoul(vr, NULL, 10);
        if (!strcmp(v->causality, "")) strcpy(v->causality, "local");
        const char *t = strchr(end, '<'); /* the type element, the first child */
        if (!t || t[1] == '/') die(2, "%s: %s has no type element", path, v->name);
        size_t k = strcspn(t + 1, " \t\r\n/>");
        if (k >= sizeof v->type) k = sizeof v->type - 1;
        memcpy(v->type, t + 1, k);
        v->type[k] = 0;
    }
    free(xml);
    if (n_variables == 0) die(2, "%s: no ScalarVariable", path);
}

static const Variable *variable(const char *name) {
    for (int i = 0; i < n_variables; i++)
        if (!strcmp(variables[i].name, name)) return &variables[i];
    die(2, "variable %s is not in the model description", name);
    return NULL;
}

/* The outputs, split by type: Real ones read with fmi2GetReal, Integer/Boolean with
 * fmi2GetInteger/fmi2GetBoolean (both int). */
static fmi2ValueReference real_out[256], int_out[64], bool_out[64];
static int n_real_out, n_int_out, n_bool_out;

static void collect_outputs(void) {
    for (int i = 0; i < n_variables; i++) {
        const Variable *v = &variables[i];
        if (strcmp(v->causality, "output")) continue;
        if (!strcmp(v->type, "Real") && n_real_out < 256) real_out[n_real_out++] = v->vr;
        else if ((!strcmp(v->type, "Integer") || !strcmp(v->type, "Enumeration")) && n_int_out < 64) int_out[n_int_out++] = v->vr;
        else if (!strcmp(v->type, "Boolean") && n_bool_out < 64) bool_out[n_bool_out++] = v->vr;
        else die(2, "output %s of type %s: not handled", v->name, v->type);
    }
}

static int n_outputs(void) { return n_real_out + n_int_out + n_bool_out; }

/* The header line of OUT: the output names in the order of a row. */
static void write_header(FILE *f) {
    const char *types[3] = {"Real", "Integer", "Boolean"};
    int first = 1;
    for (int t = 0; t < 3; t++)
        for (int i = 0; i < n_variables; i++) {
            const Variable *v = &variables[i];
            int match = t == 1 ? (!strcmp(v->type, "Integer") || !strcmp(v->type, "Enumeration"))
                               : !strcmp(v->type, types[t]);
            if (strcmp(v->causality, "output") || !match) continue;
            fprintf(f, first ? "%s" : " %s", v->name);
            first = 0;
        }
    fputc('\n', f);
}

/* ---- FMI 2.0 ------------------------------------------------------------------------------ */
typedef struct {
    Instantiate2 instantiate;
    Setup2 setup;
    Simple2 enter, exit_init, terminate, reset;
    Free2 free_instance;
    GetReal2 get_real;
    SetReal2 set_real;
    GetInt2 get_integer, get_boolean;
    SetInt2 set_integer, set_boolean;
    DoStep2 do_step;
    GetState2 get_state;
    SetState2 set_state;
    GetState2 free_state; /* same signature: (c, fmi2FMUstate *) */
    StateSize2 state_size;
    Serialize2 serialize;
    Deserialize2 deserialize;
} Fmi2;

static Fmi2 load2(void *lib) {
    Fmi2 f;
    f.instantiate = (Instantiate2)sym(lib, "fmi2Instantiate");
    f.setup = (Setup2)sym(lib, "fmi2SetupExperiment");
    f.enter = (Simple2)sym(lib, "fmi2EnterInitializationMode");
    f.exit_init = (Simple2)sym(lib, "fmi2ExitInitializationMode");
    f.terminate = (Simple2)sym(lib, "fmi2Terminate");
    f.reset = (Simple2)sym(lib, "fmi2Reset");
    f.free_instance = (Free2)sym(lib, "fmi2FreeInstance");
    f.get_real = (GetReal2)sym(lib, "fmi2GetReal");
    f.set_real = (SetReal2)sym(lib, "fmi2SetReal");
    f.get_integer = (GetInt2)sym(lib, "fmi2GetInteger");
    f.get_boolean = (GetInt2)sym(lib, "fmi2GetBoolean");
    f.set_integer = (SetInt2)sym(lib, "fmi2SetInteger");
    f.set_boolean = (SetInt2)sym(lib, "fmi2SetBoolean");
    f.do_step = (DoStep2)sym(lib, "fmi2DoStep");
    f.get_state = (GetState2)sym(lib, "fmi2GetFMUstate");
    f.set_state = (SetState2)sym(lib, "fmi2SetFMUstate");
    f.free_state = (GetState2)sym(lib, "fmi2FreeFMUstate");
    f.state_size = (StateSize2)sym(lib, "fmi2SerializedFMUstateSize");
    f.serialize = (Serialize2)sym(lib, "fmi2SerializeFMUstate");
    f.deserialize = (Deserialize2)sym(lib, "fmi2DeSerializeFMUstate");
    return f;
}

static const fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};

/* name=value parameters, typed by the model description. */
static void set_parameters(const Fmi2 *f, fmi2Component c, int argc, char **argv) {
    for (int i = 0; i < argc; i++) {
        char name[64];
        const char *eq = strchr(argv[i], '=');
        if (!eq || (size_t)(eq - argv[i]) >= sizeof name) die(2, "bad parameter %s", argv[i]);
        memcpy(name, argv[i], (size_t)(eq - argv[i]));
        name[eq - argv[i]] = 0;
        const Variable *v = variable(name);
        if (!strcmp(v->type, "Real")) {
            double x = strtod(eq + 1, NULL);
            ok(f->set_real(c, &v->vr, 1, &x), name);
        } else if (!strcmp(v->type, "Integer") || !strcmp(v->type, "Enumeration")) {
            int x = atoi(eq + 1);
            ok(f->set_integer(c, &v->vr, 1, &x), name);
        } else if (!strcmp(v->type, "Boolean")) {
            int x = !strcmp(eq + 1, "true") || atoi(eq + 1) != 0;
            ok(f->set_boolean(c, &v->vr, 1, &x), name);
        } else {
            die(2, "%s: cannot set a %s", name, v->type);
        }
    }
}

/* All outputs, in the header's order, as doubles. */
static void get_outputs(const Fmi2 *f, fmi2Component c, double *row) {
    int ints[64], bools[64];
    ok(f->get_real(c, real_out, (size_t)n_real_out, row), "fmi2GetReal");
    if (n_int_out) ok(f->get_integer(c, int_out, (size_t)n_int_out, ints), "fmi2GetInteger");
    if (n_bool_out) ok(f->get_boolean(c, bool_out, (size_t)n_bool_out, bools), "fmi2GetBoolean");
    for (int i = 0; i < n_int_out; i++) row[n_real_out + i] = ints[i];
    for (int i = 0; i < n_bool_out; i++) row[n_real_out + n_int_out + i] = bools[i] != 0;
}

static char *serialize_state(const Fmi2 *f, fmi2Component c, size_t *size) {
    fmi2FMUstate s = NULL;
    ok(f->get_state(c, &s), "fmi2GetFMUstate");
    ok(f->state_size(c, s, size), "fmi2SerializedFMUstateSize");
    char *bytes = malloc(*size ? *size : 1);
    ok(f->serialize(c, s, bytes, *size), "fmi2SerializeFMUstate");
    ok(f->free_state(c, &s), "fmi2FreeFMUstate");
    if (s != NULL) die(1, "fmi2FreeFMUstate did not set the state to NULL");
    return bytes;
}

/* ---- experiment 1's inputs ---------------------------------------------------------------- */
typedef struct {
    long steps;
    double h;
    double *u; /* 3 per communication point, steps + 1 points */
} Inputs;

static uint64_t bits(double x) {
    uint64_t b;
    memcpy(&b, &x, 8);
    return b;
}

static double from_bits(uint64_t b) {
    double x;
    memcpy(&x, &b, 8);
    return x;
}

static int cmd_inputs(int argc, char **argv) {
    if (argc != 5) die(2, "usage: fmucheck inputs INPUTS SECONDS STEP");
    double duration = atof(argv[3]), h = atof(argv[4]);
    long steps = lround(duration / h);
    FILE *f = fopen(argv[2], "wb");
    if (!f) die(2, "cannot write %s", argv[2]);
    fprintf(f, "%ld %016" PRIx64 "\n", steps, bits(h));
    /* benches/harness.c's experiment 1 (docs/model.md §5) */
    const double amplitude = 0.0115, omega = 8.6 * M_PI, voltage_omega = 1.2 * M_PI;
    for (long k = 0; k <= steps; k++) {
        double t = k * h;
        fprintf(f, "%016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", bits(amplitude * sin(omega * t)),
                bits(amplitude * omega * cos(omega * t)), bits(fabs(sin(voltage_omega * t))));
    }
    if (fclose(f) != 0) die(2, "cannot write %s", argv[2]);
    return 0;
}

static Inputs read_inputs(const char *path) {
    Inputs in;
    char *text = read_all(path, NULL), *p = text;
    in.steps = strtol(p, &p, 10);
    in.h = from_bits(strtoull(p, &p, 16));
    if (in.steps <= 0 || !(in.h > 0)) die(2, "%s: bad header", path);
    in.u = malloc(sizeof(double) * 3 * (size_t)(in.steps + 1));
    for (long i = 0; i < 3 * (in.steps + 1); i++) {
        char *q;
        in.u[i] = from_bits(strtoull(p, &q, 16));
        if (q == p) die(2, "%s: too few values", path);
        p = q;
    }
    free(text);
    return in;
}

/* ---- run / resume ------------------------------------------------------------------------- */
static const char *option(int *argc, char **argv, const char *prefix) {
    size_t n = strlen(prefix);
    for (int i = 0; i < *argc; i++)
        if (!strncmp(argv[i], prefix, n)) {
            const char *value = argv[i] + n;
            memmove(argv + i, argv + i + 1, sizeof(char *) * (size_t)(*argc - i - 1));
            (*argc)--;
            return value;
        }
    return NULL;
}

static fmi2Component initialized(const Fmi2 *f, const Inputs *in, int argc, char **argv) {
    fmi2Component c = f->instantiate("fmucheck", 1 /* fmi2CoSimulation */, guid, "", &callbacks, 0, 0);
    if (!c) die(1, "fmi2Instantiate failed");
    ok(f->setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    set_parameters(f, c, argc, argv);
    const fmi2ValueReference inputs[3] = {variable("x")->vr, variable("xdot")->vr, variable("v")->vr};
    ok(f->enter(c), "fmi2EnterInitializationMode");
    ok(f->set_real(c, inputs, 3, in->u), "fmi2SetReal inputs");
    ok(f->exit_init(c), "fmi2ExitInitializationMode");
    return c;
}

/* Steps [from, in->steps) with the harness's communication points, one row each into out;
 * after step `save_at` (if >= 0) the serialized state into save_path. */
static void steps(const Fmi2 *f, fmi2Component c, const Inputs *in, long from, FILE *out,
                  long save_at, const char *save_path) {
    const fmi2ValueReference inputs[3] = {variable("x")->vr, variable("xdot")->vr, variable("v")->vr};
    double *row = malloc(sizeof(double) * (size_t)n_outputs());
    for (long k = from; k < in->steps; k++) {
        if (k == save_at) {
            size_t size;
            char *state = serialize_state(f, c, &size);
            write_all(save_path, state, size);
            free(state);
        }
        double h = in->h;
        ok(f->set_real(c, inputs, 3, in->u + 3 * k), "fmi2SetReal");
        fmi2Status s = f->do_step(c, k * h, (k + 1) * h - k * h, 1);
        if (s != 0) die(1, "fmi2DoStep of step %ld returned %d", k, s);
        get_outputs(f, c, row);
        if (fwrite(row, sizeof(double), (size_t)n_outputs(), out) != (size_t)n_outputs()) die(2, "write failed");
    }
    free(row);
}

static FILE *open_out(const char *path) {
    FILE *f = fopen(path, "wb");
    if (!f) die(2, "cannot write %s", path);
    write_header(f);
    return f;
}

static void finish(const Fmi2 *f, fmi2Component c, FILE *out, const char *final_path) {
    if (fclose(out) != 0) die(2, "write failed");
    if (final_path) {
        size_t size;
        char *state = serialize_state(f, c, &size);
        write_all(final_path, state, size);
        free(state);
    }
    ok(f->terminate(c), "fmi2Terminate");
    f->free_instance(c);
}

static int cmd_run(int argc, char **argv) {
    const char *save = option(&argc, argv, "--save="), *final_path = option(&argc, argv, "--final=");
    if (argc < 6) die(2, "usage: fmucheck run LIBRARY MODEL_DESCRIPTION INPUTS OUT [--save=K,STATE] [--final=STATE] [name=value ...]");
    long save_at = -1;
    const char *save_path = NULL;
    if (save) {
        char *comma;
        save_at = strtol(save, &comma, 10);
        if (*comma != ',' || save_at < 0) die(2, "--save=K,STATE expected, not --save=%s", save);
        save_path = comma + 1;
    }
    void *lib = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!lib) die(2, "%s: %s", argv[2], dlerror());
    read_model_description(argv[3]);
    collect_outputs();
    Inputs in = read_inputs(argv[4]);
    if (save_at >= in.steps) die(2, "--save: step %ld is past the last step", save_at);
    Fmi2 f = load2(lib);
    fmi2Component c = initialized(&f, &in, argc - 6, argv + 6);
    FILE *out = open_out(argv[5]);
    steps(&f, c, &in, 0, out, save_at, save_path);
    finish(&f, c, out, final_path);
    return 0;
}

static int cmd_resume(int argc, char **argv) {
    const char *final_path = option(&argc, argv, "--final=");
    if (argc < 8) die(2, "usage: fmucheck resume LIBRARY MODEL_DESCRIPTION INPUTS OUT K STATE [--final=STATE] [name=value ...]");
    void *lib = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!lib) die(2, "%s: %s", argv[2], dlerror());
    read_model_description(argv[3]);
    collect_outputs();
    Inputs in = read_inputs(argv[4]);
    long from = atol(argv[6]);
    if (from < 0 || from >= in.steps) die(2, "K=%ld is not a step of the inputs", from);
    size_t size;
    char *saved = read_all(argv[7], &size);
    Fmi2 f = load2(lib);
    fmi2Component c = initialized(&f, &in, argc - 8, argv + 8);
    fmi2FMUstate s = NULL;
    ok(f.deserialize(c, saved, size, &s), "fmi2DeSerializeFMUstate");
    ok(f.set_state(c, s), "fmi2SetFMUstate");
    ok(f.free_state(c, &s), "fmi2FreeFMUstate");
    /* the state as this binary holds it: the same bytes, or the format loses or reorders
     * something between platforms */
    size_t again_size;
    char *again = serialize_state(&f, c, &again_size);
    if (again_size != size || memcmp(again, saved, size) != 0)
        die(1, "%s: the restored state serializes to other bytes (%lu against %lu)", argv[7], (unsigned long)again_size, (unsigned long)size);
    free(again);
    free(saved);
    FILE *out = open_out(argv[5]);
    steps(&f, c, &in, from, out, -1, NULL);
    finish(&f, c, out, final_path);
    return 0;
}

/* ---- smoke: many instances, every life-cycle call ---------------------------------------- */
enum { SMOKE_STEPS = 20, SMOKE_SAVE = 10 };

static void smoke_inputs(long k, double *u) {
    double t = k * 1e-3, w = 8.6 * M_PI;
    u[0] = 0.0115 * sin(w * t);
    u[1] = 0.0115 * w * cos(w * t);
    u[2] = fabs(sin(1.2 * M_PI * t));
}

static void expect_same(const double *a, const double *b, int n, const char *what, int instance) {
    for (int i = 0; i < n; i++)
        if (bits(a[i]) != bits(b[i]))
            die(1, "%s (instance %d): output %d is %.17g, expected %.17g", what, instance, i, b[i], a[i]);
}

static void steps2(const Fmi2 *f, fmi2Component c, long from, long to, double *row) {
    const fmi2ValueReference inputs[3] = {variable("x")->vr, variable("xdot")->vr, variable("v")->vr};
    for (long k = from; k < to; k++) {
        double u[3];
        smoke_inputs(k, u);
        ok(f->set_real(c, inputs, 3, u), "fmi2SetReal");
        ok(f->do_step(c, k * 1e-3, 1e-3, 1), "fmi2DoStep");
    }
    get_outputs(f, c, row);
}

static void init2(const Fmi2 *f, fmi2Component c, int model) {
    const fmi2ValueReference id = variable("identifier_model")->vr;
    ok(f->setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    ok(f->set_integer(c, &id, 1, &model), "fmi2SetInteger identifier_model");
    ok(f->enter(c), "fmi2EnterInitializationMode");
    ok(f->exit_init(c), "fmi2ExitInitializationMode");
}

static void smoke2(void *lib, int count, double *reference) {
    Fmi2 f = load2(lib);
    int n = n_outputs();
    fmi2Component *c = calloc((size_t)count, sizeof *c);
    fmi2FMUstate *saved = calloc((size_t)count, sizeof *saved);
    double *first = malloc(sizeof(double) * (size_t)(n * count)), *row = malloc(sizeof(double) * (size_t)n);
    char name[32];
    for (int i = 0; i < count; i++) {
        snprintf(name, sizeof name, "instance%d", i);
        c[i] = f.instantiate(name, 1, guid, "", &callbacks, 0, 0);
        if (!c[i]) die(1, "fmi2Instantiate of instance %d failed", i);
    }
    for (int i = 0; i < count; i++) init2(&f, c[i], 1 + i % 3);
    /* SMOKE_SAVE steps, the state taken, SMOKE_STEPS - SMOKE_SAVE more: the outputs to repeat */
    for (int i = 0; i < count; i++) {
        steps2(&f, c[i], 0, SMOKE_SAVE, row);
        ok(f.get_state(c[i], &saved[i]), "fmi2GetFMUstate");
        steps2(&f, c[i], SMOKE_SAVE, SMOKE_STEPS, first + i * n);
    }
    for (int i = 0; i < count; i++) /* each identifier model, in every instance of it */
        expect_same(first + (i % 3) * n, first + i * n, n, "fmi2 instances of one model", i);
    for (int i = 0; i < count; i++) { /* back to the state, the same steps again */
        ok(f.set_state(c[i], saved[i]), "fmi2SetFMUstate");
        steps2(&f, c[i], SMOKE_SAVE, SMOKE_STEPS, row);
        expect_same(first + i * n, row, n, "fmi2SetFMUstate", i);
    }
    for (int i = 0; i < count; i++) { /* through the serialized bytes, into another instance */
        size_t size;
        ok(f.state_size(c[i], saved[i], &size), "fmi2SerializedFMUstateSize");
        char *bytes = malloc(size);
        ok(f.serialize(c[i], saved[i], bytes, size), "fmi2SerializeFMUstate");
        ok(f.free_state(c[i], &saved[i]), "fmi2FreeFMUstate");
        int j = (i + 3) % count; /* same identifier model when count is a multiple of 3 */
        if (j % 3 != i % 3) j = i;
        fmi2FMUstate s = NULL;
        ok(f.deserialize(c[j], bytes, size, &s), "fmi2DeSerializeFMUstate");
        ok(f.set_state(c[j], s), "fmi2SetFMUstate of a deserialized state");
        ok(f.free_state(c[j], &s), "fmi2FreeFMUstate");
        steps2(&f, c[j], SMOKE_SAVE, SMOKE_STEPS, row);
        expect_same(first + i * n, row, n, "fmi2DeSerializeFMUstate", i);
        free(bytes);
    }
    for (int i = 0; i < count; i++) { /* reset: the start values and a new run */
        ok(f.reset(c[i]), "fmi2Reset");
        init2(&f, c[i], 1 + i % 3);
        steps2(&f, c[i], 0, SMOKE_STEPS, row);
        expect_same(first + i * n, row, n, "fmi2Reset", i);
    }
    for (int i = 0; i < count; i++) ok(f.terminate(c[i]), "fmi2Terminate");
    for (int i = 0; i < count; i++) f.free_instance(c[i]);
    memcpy(reference, first, sizeof(double) * (size_t)(3 * n));
    free(c);
    free(saved);
    free(first);
    free(row);
}

static void smoke3(void *lib, int count, const double *reference) {
    Instantiate3 instantiate = (Instantiate3)sym(lib, "fmi3InstantiateCoSimulation");
    EnterInit3 enter = (EnterInit3)sym(lib, "fmi3EnterInitializationMode");
    Simple3 exit_init = (Simple3)sym(lib, "fmi3ExitInitializationMode");
    Simple3 terminate = (Simple3)sym(lib, "fmi3Terminate");
    Simple3 reset = (Simple3)sym(lib, "fmi3Reset");
    Free3 free_instance = (Free3)sym(lib, "fmi3FreeInstance");
    GetF64_3 get = (GetF64_3)sym(lib, "fmi3GetFloat64");
    SetF64_3 set = (SetF64_3)sym(lib, "fmi3SetFloat64");
    SetI32_3 set_i32 = (SetI32_3)sym(lib, "fmi3SetInt32");
    DoStep3 do_step = (DoStep3)sym(lib, "fmi3DoStep");
    GetState3 get_state = (GetState3)sym(lib, "fmi3GetFMUState");
    SetState3 set_state = (SetState3)sym(lib, "fmi3SetFMUState");
    GetState3 free_state = (GetState3)sym(lib, "fmi3FreeFMUState");
    StateSize3 state_size = (StateSize3)sym(lib, "fmi3SerializedFMUStateSize");
    Serialize3 serialize = (Serialize3)sym(lib, "fmi3SerializeFMUState");
    Deserialize3 deserialize = (Deserialize3)sym(lib, "fmi3DeserializeFMUState");
    /* the FMI 3.0 description keeps the FMI 2.0 value references (build.rs generates it) */
    const unsigned inputs[3] = {variable("x")->vr, variable("xdot")->vr, variable("v")->vr};
    const unsigned id = variable("identifier_model")->vr;
    int n = n_real_out;
    fmi3Instance *c = calloc((size_t)count, sizeof *c);
    fmi3FMUState *saved = calloc((size_t)count, sizeof *saved);
    double *first = malloc(sizeof(double) * (size_t)(n * count)), *row = malloc(sizeof(double) * (size_t)n);
#define STEPS3(inst, from, to, out)                                                               \
    do {                                                                                          \
        for (long k = (from); k < (to); k++) {                                                    \
            double u[3];                                                                          \
            bool event, stop, early;                                                              \
            double last;                                                                          \
            smoke_inputs(k, u);                                                                   \
            ok(set(inst, inputs, 3, u, 3), "fmi3SetFloat64");                                     \
            ok(do_step(inst, k * 1e-3, 1e-3, false, &event, &stop, &early, &last), "fmi3DoStep"); \
        }                                                                                         \
        ok(get(inst, real_out, (size_t)n, out, (size_t)n), "fmi3GetFloat64");                     \
    } while (0)
#define INIT3(inst, i)                                                                            \
    do {                                                                                          \
        int32_t model = 1 + (i) % 3;                                                              \
        ok(set_i32(inst, &id, 1, &model, 1), "fmi3SetInt32 identifier_model");                    \
        ok(enter(inst, false, 0.0, 0.0, false, 0.0), "fmi3EnterInitializationMode");              \
        ok(exit_init(inst), "fmi3ExitInitializationMode");                                        \
    } while (0)
    char name[32];
    for (int i = 0; i < count; i++) {
        snprintf(name, sizeof name, "instance%d", i);
        c[i] = instantiate(name, guid, NULL, false, false, false, false, NULL, 0, NULL, logger3, NULL);
        if (!c[i]) die(1, "fmi3InstantiateCoSimulation of instance %d failed", i);
    }
    for (int i = 0; i < count; i++) INIT3(c[i], i);
    for (int i = 0; i < count; i++) {
        STEPS3(c[i], 0, SMOKE_SAVE, row);
        ok(get_state(c[i], &saved[i]), "fmi3GetFMUState");
        STEPS3(c[i], SMOKE_SAVE, SMOKE_STEPS, first + i * n);
        /* the Real outputs come first in a row of the FMI 2.0 run */
        expect_same(reference + (i % 3) * n_outputs(), first + i * n, n, "fmi3 against fmi2", i);
    }
    for (int i = 0; i < count; i++) {
        ok(set_state(c[i], saved[i]), "fmi3SetFMUState");
        STEPS3(c[i], SMOKE_SAVE, SMOKE_STEPS, row);
        expect_same(first + i * n, row, n, "fmi3SetFMUState", i);
        size_t size;
        ok(state_size(c[i], saved[i], &size), "fmi3SerializedFMUStateSize");
        uint8_t *bytes = malloc(size);
        ok(serialize(c[i], saved[i], bytes, size), "fmi3SerializeFMUState");
        ok(free_state(c[i], &saved[i]), "fmi3FreeFMUState");
        fmi3FMUState s = NULL;
        ok(deserialize(c[i], bytes, size, &s), "fmi3DeserializeFMUState");
        ok(set_state(c[i], s), "fmi3SetFMUState of a deserialized state");
        ok(free_state(c[i], &s), "fmi3FreeFMUState");
        STEPS3(c[i], SMOKE_SAVE, SMOKE_STEPS, row);
        expect_same(first + i * n, row, n, "fmi3DeserializeFMUState", i);
        free(bytes);
    }
    for (int i = 0; i < count; i++) {
        ok(reset(c[i]), "fmi3Reset");
        INIT3(c[i], i);
        STEPS3(c[i], 0, SMOKE_STEPS, row);
        expect_same(first + i * n, row, n, "fmi3Reset", i);
    }
    for (int i = 0; i < count; i++) ok(terminate(c[i]), "fmi3Terminate");
    for (int i = 0; i < count; i++) free_instance(c[i]);
    free(c);
    free(saved);
    free(first);
    free(row);
}

static int cmd_smoke(int argc, char **argv) {
    if (argc != 5) die(2, "usage: fmucheck smoke LIBRARY MODEL_DESCRIPTION INSTANCES");
    int count = atoi(argv[4]);
    if (count < 3) die(2, "INSTANCES: at least 3 (one per identifier model)");
    void *lib = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!lib) die(2, "%s: %s", argv[2], dlerror());
    read_model_description(argv[3]);
    collect_outputs();
    double *reference = malloc(sizeof(double) * (size_t)(3 * n_outputs()));
    smoke2(lib, count, reference);
    smoke3(lib, count, reference);
    printf("smoke: %d FMI 2.0 and %d FMI 3.0 instances: instantiate, initialize, %d steps, "
           "get/set/serialize/deserialize state, reset, terminate, free: OK\n",
           count, count, SMOKE_STEPS);
    free(reference);
    return 0;
}

int main(int argc, char **argv) {
    if (argc >= 2 && !strcmp(argv[1], "inputs")) return cmd_inputs(argc, argv);
    if (argc >= 2 && !strcmp(argv[1], "run")) return cmd_run(argc, argv);
    if (argc >= 2 && !strcmp(argv[1], "resume")) return cmd_resume(argc, argv);
    if (argc >= 2 && !strcmp(argv[1], "smoke")) return cmd_smoke(argc, argv);
    die(2, "usage: fmucheck inputs|run|resume|smoke ... (see tests/platforms/fmucheck.c)");
    return 2;
}
