/*
 * sincos_sweep.c: the float32 sin/cos helper of the generated C, its two spellings against each other
 * and against double libm. Hand-written, not generated; built and run by validation/formal/sweep.py.
 *
 * "sincos_helpers.h" (written by sweep.py) holds the helper twice, taken from the generated float32 C:
 * sc_cc as compilers read it, sc_fc with its __FRAMAC__ branches (the range compares and the clamps of
 * r, rl and the results that Frama-C/Eva analyses), and defines LIM = PSI_MAX as a float.
 *
 *     sincos_sweep slice [DUMP]   the edges and 2^21 seeded values (CI's slice); DUMP: x, sin, cos as uint32
 *     sincos_sweep range LO HI    every float32 bit pattern u in [LO, HI) with |x| <= LIM, both signs
 *
 * Prints one line: n differ libm_bad max_s worst_s max_c worst_c, where differ counts values whose two
 * spellings give different bits (or sin(-0) != -0), libm_bad values beyond LIM (+-Inf, NaN) where the
 * helper's result is not libm's, max_s/max_c the largest error in float32 ulps against double sin/cos
 * (glibc's, whose own error is 2^-29 of a float32 ulp) and worst_s/worst_c (hex) where it occurs.
 */
#define _GNU_SOURCE
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef float casadi_real;
#include "sincos_helpers.h"

static double max_s = 0, max_c = 0, worst_s = 0, worst_c = 0;
static unsigned long long differ = 0, n = 0, libm_bad = 0;
static FILE *dump;

static double ulp32(double y) {
    int e;
    y = fabs(y);
    if (y < 0x1p-126) return 0x1p-149;
    frexp(y, &e);
    return ldexp(1.0, e - 24);
}

static void check(float x) {
    float s, c, s2, c2;
    double rs, rc, es, ec;
    sc_cc(x, &s, &c);
    sc_fc(x, &s2, &c2);
    differ += memcmp(&s, &s2, sizeof s) != 0 || memcmp(&c, &c2, sizeof c) != 0;
    if (dump) {
        uint32_t b[3];
        memcpy(b, &x, 4);
        memcpy(b + 1, &s, 4);
        memcpy(b + 2, &c, 4);
        fwrite(b, 4, 3, dump);
    }
    ++n;
    if (!(fabsf(x) <= LIM)) { /* beyond the domain, +-Inf, NaN: libm's own values */
        float ls = sinf(x), lc = cosf(x);
        libm_bad += memcmp(&s, &ls, sizeof s) != 0 || memcmp(&c, &lc, sizeof c) != 0;
        return;
    }
    sincos((double)x, &rs, &rc);
    es = fabs(s - rs) / ulp32(rs);
    ec = fabs(c - rc) / ulp32(rc);
    if (es > max_s) { max_s = es; worst_s = x; }
    if (ec > max_c) { max_c = ec; worst_c = x; }
    if (x == 0 && signbit(s) != signbit(x)) ++differ; /* sin(-0) = -0 */
}

static void near(double v) { /* the float32 values around v, both signs */
    float f = (float)v;
    for (int d = -2; d <= 2; ++d) {
        uint32_t u;
        float g;
        memcpy(&u, &f, 4);
        u += (uint32_t)d;
        memcpy(&g, &u, 4);
        check(g);
        check(-g);
    }
}

static void slice(void) {
    static const float special[] = {0.0f, -0.0f, 0x1p-149f, -0x1p-149f, 0x1.fffffcp-127f, FLT_MIN, -FLT_MIN, 1e-30f,
                                    0x1p-12f, 1.0f, -1.0f, INFINITY, -INFINITY, NAN, -NAN, FLT_MAX, -FLT_MAX, 1e5f, -3e8f};
    uint64_t st = 0x9e3779b97f4a7c15ull;
    for (unsigned i = 0; i < sizeof special / sizeof special[0]; ++i) check(special[i]);
    near(LIM); /* PSI_MAX: the last reduced value and the first handed to libm */
    for (long k = 1; k * 0.7853981633974483 <= LIM + 1; ++k) near(k * 0.7853981633974483); /* next to each k pi/4 */
    for (long i = 0; i < (1L << 20); ++i) { /* seeded: uniform in [-LIM, LIM], and log-uniform magnitudes */
        double u;
        st ^= st << 13;
        st ^= st >> 7;
        st ^= st << 17;
        u = (double)(st >> 11) * 0x1p-53;
        check((float)((2 * u - 1) * LIM));
        check((float)((st & 1 ? 1 : -1) * LIM * pow(2.0, -40 * u)));
    }
}

int main(int argc, char **argv) {
    if (argc >= 2 && strcmp(argv[1], "slice") == 0) {
        dump = argc > 2 ? fopen(argv[2], "wb") : NULL;
        slice();
        if (dump) fclose(dump);
    } else if (argc == 4 && strcmp(argv[1], "range") == 0) {
        uint32_t top, lo = (uint32_t)strtoul(argv[2], NULL, 0), hi = (uint32_t)strtoul(argv[3], NULL, 0);
        memcpy(&top, &(float){LIM}, 4);
        if (hi > top + 1u) hi = top + 1u; /* |x| <= LIM: the sweep's domain */
        for (uint32_t u = lo; u < hi; ++u) {
            float x, y;
            uint32_t v = u | 0x80000000u;
            memcpy(&x, &u, 4);
            memcpy(&y, &v, 4);
            check(x);
            check(y);
        }
    } else {
        fprintf(stderr, "usage: %s slice [DUMP] | range LO HI\n", argv[0]);
        return 2;
    }
    printf("%llu %llu %llu %.6f %a %.6f %a\n", n, differ, libm_bad, max_s, worst_s, max_c, worst_c);
    return 0;
}
