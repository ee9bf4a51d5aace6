/*
 * Which C-library math functions make the Windows binary's outputs differ from the Linux
 * binary's. The FMU calls three of them, whatever the platform gives: exp, expm1 and pow (the
 * Linux binary imports them from glibc's libm; the Windows DLL imports exp and pow from
 * msvcrt.dll and has MinGW-w64's own expm1 linked in; tests/platforms/run lists the imports).
 *
 *   Linux only, as an LD_PRELOAD library that records the arguments of every call (at most
 *   LIMIT calls) while the Linux binary runs:
 *     cc -O2 -shared -fPIC -o libm_log.so libm.c -DRECORD -ldl -lm
 *     MRDAMPER_LIBM_LOG=calls.bin LD_PRELOAD=./libm_log.so fmucheck run ...
 *   Both platforms, as a program that evaluates the recorded calls with its own C library:
 *     cc -O2 -o libm libm.c -lm         x86_64-w64-mingw32-gcc -O2 -o libm.exe libm.c -lmsvcrt
 *     libm calls.bin results.bin
 *   (-lmsvcrt first, before MinGW's libmingwex, as rustc links the DLL: exp and pow from
 *   msvcrt.dll, expm1 from libmingwex.) tests/platforms/libm_calls.py compares the two results.
 *
 * A record is one byte (e, m or p), the two arguments and the result, little-endian doubles.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    char f; /* 'e' exp, 'm' expm1, 'p' pow */
    double a, b, y;
} Call;

static void write_call(FILE *f, const Call *c) {
    fwrite(&c->f, 1, 1, f);
    fwrite(&c->a, 8, 1, f);
    fwrite(&c->b, 8, 1, f);
    fwrite(&c->y, 8, 1, f);
}

#ifdef RECORD
#include <dlfcn.h>
enum { LIMIT = 3000000 };
static FILE *out;
static long calls;

static void record(char f, double a, double b, double y) {
    if (!out) {
        const char *path = getenv("MRDAMPER_LIBM_LOG");
        if (!path || !(out = fopen(path, "wb"))) return;
    }
    if (calls++ >= LIMIT) return;
    Call c = {f, a, b, y};
    write_call(out, &c);
}

/* glibc's own versions, as the FMU's binary references them */
double exp(double x) {
    static double (*real)(double);
    if (!real) real = (double (*)(double))dlvsym(RTLD_NEXT, "exp", "GLIBC_2.29");
    double y = real(x);
    record('e', x, 0.0, y);
    return y;
}
/* MRDAMPER_LIBM_PERTURB=SEED:FRACTION: expm1's result one ulp up or down in that fraction of
 * the calls (a deterministic choice per call), the kind of difference another C library's expm1
 * makes; the outputs' spread under it is the model's own sensitivity to the last bit. */
static unsigned long long perturb_state;
static double perturb_fraction = -1.0;

static double perturbed(double y) {
    if (perturb_fraction < 0.0) {
        const char *spec = getenv("MRDAMPER_LIBM_PERTURB");
        perturb_fraction = 0.0;
        if (spec) {
            char *colon;
            perturb_state = strtoull(spec, &colon, 10) * 2654435761u + 1;
            if (*colon == ':') perturb_fraction = strtod(colon + 1, NULL);
        }
    }
    if (perturb_fraction == 0.0) return y;
    perturb_state ^= perturb_state << 13; /* xorshift64 */
    perturb_state ^= perturb_state >> 7;
    perturb_state ^= perturb_state << 17;
    double u = (double)(perturb_state >> 11) / 9007199254740992.0;
    if (u >= perturb_fraction) return y;
    return nextafter(y, (perturb_state & 1) ? INFINITY : -INFINITY);
}

double expm1(double x) {
    static double (*real)(double);
    if (!real) real = (double (*)(double))dlvsym(RTLD_NEXT, "expm1", "GLIBC_2.2.5");
    double y = perturbed(real(x));
    record('m', x, 0.0, y);
    return y;
}
double pow(double x, double p) {
    static double (*real)(double, double);
    if (!real) real = (double (*)(double, double))dlvsym(RTLD_NEXT, "pow", "GLIBC_2.29");
    double y = real(x, p);
    record('p', x, p, y);
    return y;
}
__attribute__((destructor)) static void done(void) {
    if (out) fclose(out);
}
#else
int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: libm CALLS RESULTS\n");
        return 2;
    }
    FILE *in = fopen(argv[1], "rb"), *res = fopen(argv[2], "wb");
    if (!in || !res) {
        fprintf(stderr, "libm: cannot open %s or %s\n", argv[1], argv[2]);
        return 2;
    }
    Call c;
    /* volatile: every call made at run time, by the C library, not folded by the compiler */
    double (*volatile e)(double) = exp, (*volatile m)(double) = expm1;
    double (*volatile p)(double, double) = pow;
    while (fread(&c.f, 1, 1, in) == 1 && fread(&c.a, 8, 1, in) == 1 && fread(&c.b, 8, 1, in) == 1 &&
           fread(&c.y, 8, 1, in) == 1) {
        c.y = c.f == 'e' ? e(c.a) : c.f == 'm' ? m(c.a) : p(c.a, c.b);
        write_call(res, &c);
    }
    fclose(in);
    return fclose(res) == 0 ? 0 : 2;
}
#endif
