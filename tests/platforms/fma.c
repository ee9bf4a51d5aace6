/*
 * The C library's fma on pseudo-random arguments, the same ones on every platform:
 *
 *   fma OUT [COUNT]
 *
 * writes a, b, c and fma(a, b, c) for COUNT (default 20000) triples to OUT, one line each, the
 * doubles' bits in hex. Half of the triples have c close to -(a * b), where the product's low
 * bits decide the result. tests/platforms/run builds it with cc (glibc's fma) and with MinGW
 * (libmingwex's fma, linked in statically) and counts the results that are not the exact
 * a * b + c correctly rounded. The MinGW build is also the control of the search for
 * libmingwex's fma code, which must not be in the Windows DLL and must be in this program.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint64_t state = 0x9E3779B97F4A7C15u;

static uint64_t next(void) { /* xorshift64*: integer operations, the same bits everywhere */
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return state * 0x2545F4914F6CDD1Du;
}

/* a double with a random sign and mantissa, its exponent in [-span, span] */
static double random_double(int span) {
    uint64_t r = next();
    uint64_t exponent = (uint64_t)(1023 - span + (int)(next() % (uint64_t)(2 * span + 1)));
    uint64_t bits = (r & 0x800FFFFFFFFFFFFFu) | (exponent << 52);
    double x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

/* through a pointer: the compiler neither folds nor inlines the call */
static double (*volatile fma_of_the_c_library)(double, double, double) = fma;

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: fma OUT [COUNT]\n");
        return 2;
    }
    long count = argc > 2 ? strtol(argv[2], NULL, 10) : 20000;
    FILE *out = fopen(argv[1], "wb"); /* no CRLF on Windows */
    if (!out) {
        perror(argv[1]);
        return 2;
    }
    for (long i = 0; i < count; i++) {
        double a = random_double(20), b = random_double(20), c;
        if (i % 2) {
            double product = a * b; /* rounded: c cancels all but the product's low bits */
            double nudge = (double)(int64_t)(next() % 2001 - 1000) * 0x1p-60;
            c = -product * (1.0 + nudge);
        } else {
            c = random_double(40);
        }
        double v[4] = {a, b, c, fma_of_the_c_library(a, b, c)};
        for (int k = 0; k < 4; k++) {
            uint64_t bits;
            memcpy(&bits, &v[k], sizeof bits);
            fprintf(out, "%016llx%c", (unsigned long long)bits, k < 3 ? ' ' : '\n');
        }
    }
    return fclose(out) ? 2 : 0;
}
