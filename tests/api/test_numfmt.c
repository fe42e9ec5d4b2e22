/**
 * @file test_numfmt.c
 * @brief gp_fmt_g against snprintf("%.*g") byte for byte: edge cases (zero,
 *        signed zero, tiny, huge, subnormal, carries such as 9.9999995,
 *        the fixed/exponent switch), exact decimal ties, and millions of
 *        random values (random bit patterns and the series' own ranges), at
 *        every precision 1..9; JSON validity and round-trip within the
 *        stated precision; non-finite values refused. Prints its speed
 *        against snprintf (a figure, not a test).
 *
 *        The edges of gp_fmt_g's own method (api/numfmt.c): powers of two
 *        and ten and their neighbours at every precision, n + 1/2 at p
 *        digits and its neighbours (9.99..95 10^e: the carry into the next
 *        exponent) at every e and p, the -4 and p switch of form,
 *        subnormals; GP_NUMFMT_CASES (default 1,000,000) random doubles
 *        over every magnitude and precision (30,000,000 is the long run:
 *        GP_NUMFMT_CASES=30000000 build/tests/api/test_numfmt). And that no
 *        value from 1e-19 up to 2^64 reaches snprintf: this file's snprintf
 *        counts the calls (libc's vsnprintf does the work), so a decimal tie
 *        that fell back to snprintf would fail here.
 *
 *        gp_fmt_shortest: every output reads back bit for bit, is a JSON
 *        number, and has exactly as many significant digits as the fewest
 *        that round-trip (found by brute force from 1 digit up), on edge
 *        cases, random bit patterns
 *        (subnormals included), decimals as people type them, and the
 *        inputs' own ranges; '.' whatever the locale. Its every byte equals
 *        the snprintf/strtod loop it had before its fast path (a reference
 *        here) on over 600,000 values: typed decimals of 1..9 digits at
 *        exponents -6..16, random bits, the inputs' ranges, powers of ten
 *        and the form switches with their neighbours, subnormals, the
 *        extremes, both signs; typed decimals at exponents -4..8 and zeros
 *        never reach snprintf. Prints its speed against that loop.
 */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS, for the guard page behind a list's buffer */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <float.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include "gp_numfmt.h"

/* every path this CPU runs (gp_fmt_g_list_path) is held to gp_fmt_g, not
 * only the one the dispatch picks */
static const char *const PATH_NAME[3] = {"scalar", "AVX2", "AVX-512"};

/* Calls of snprintf by anything linked in (gp_fmt_g's fallback among them):
 * this definition replaces libc's for the whole program and forwards to
 * vsnprintf, so every caller gets libc's bytes. */
static unsigned long snprintf_calls;
int snprintf(char *restrict s, size_t n, const char *restrict fmt, ...)
{
    snprintf_calls++;
    va_list ap;
    va_start(ap, fmt);
    const int r = vsnprintf(s, n, fmt, ap);
    va_end(ap);
    return r;
}

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#ifndef M_E
#define M_E 2.7182818284590452354
#endif

static uint64_t rng_state = 0x9E3779B97F4A7C15ULL;
static uint64_t rnd(void)
{
    /* xorshift64*: deterministic, so a failure reproduces */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ULL;
}
static double rnd_unit(void) { return (double)(rnd() >> 11) * 0x1.0p-53; }

static unsigned long mismatches;

/** One value at one precision: identical to snprintf, or report it. */
static void check(double v, int digits)
{
    char want[64], got[GP_FMT_G_MAX];
    if (!isfinite(v))
        return; /* test_non_finite */
    snprintf(want, sizeof want, "%.*g", digits, v);
    memset(got, 'X', sizeof got);
    size_t n = gp_fmt_g(got, v, digits);
    if (n != strlen(want) || strcmp(got, want) != 0) {
        if (mismatches++ < 20)
            fprintf(stderr, "mismatch: %a (%.17g) at %d digits: want '%s' got '%s' (len %zu)\n",
                    v, v, digits, want, got, n);
    }
}

static void check_all_digits(double v)
{
    for (int d = 1; d <= 9; d++)
        check(v, d);
}

static void test_edges(void **state)
{
    (void)state;
    const double vals[] = {
        0.0, -0.0, 1.0, -1.0, 0.1, 0.5, 1.5, 2.5, 10.0, 100.0, 1e6, 1e7, 1e8, 1e9, 1e15,
        1e16, 1e22, 1e23, 1e44, 1e45, 1e100, 1e300, DBL_MAX, -DBL_MAX, 1e-4, 1e-5, 9.9999e-5,
        0.0001, 0.00009999999, 0.000099999995, 1e-15, 1e-16, 1e-22, 1e-23, 1e-40, 1e-45,
        1e-300, DBL_MIN, DBL_MIN / 3, 4.9406564584124654e-324, -4.9406564584124654e-324,
        DBL_EPSILON, 9.9999995, 9.9999994999, 9.99999949999999, 9.999999500000001, 99.999995,
        0.99999995, 999999.95, 9999999.5, 99999995.0, 999999995.0, 9.5, 99.5, 0.95, 0.05,
        0.15, 0.25, 0.35, 1.0000005, 1.00000050000001, 123456789.0, 1234567.5, 12345678.5,
        0.1 + 0.2, 1.0 / 3.0, 2.0 / 3.0, M_PI, -M_PI, M_E, 6.02214076e23, 1.602176634e-19,
        299792458.0, 4294967295.0, 4294967296.0, 18446744073709551615.0, 0.30000000000000004,
        -273.15, 72.0, 0.92, 1.1,
    };
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        check_all_digits(vals[i]);
        check_all_digits(-vals[i]);
        check_all_digits(nextafter(vals[i], 0.0));
        check_all_digits(nextafter(vals[i], INFINITY));
    }
    /* every power of ten and its neighbours, both ways of the switch */
    for (int e = -320; e <= 308; e++) {
        char s[32];
        snprintf(s, sizeof s, "1e%d", e);
        double p = strtod(s, NULL);
        check_all_digits(p);
        check_all_digits(nextafter(p, 0.0));
        check_all_digits(nextafter(p, INFINITY));
        check_all_digits(p * 9.9999995);
        check_all_digits(p * 5.0);
    }
    assert_int_equal(mismatches, 0);
}

static void test_exact_ties(void **state)
{
    (void)state;
    /* d.ddd5 written out: the nearest double lies just above or below the
     * tie (or on it, for short ones), and must round as the exact value does */
    char s[64];
    for (int i = 0; i < 200000; i++) {
        int d = 1 + (int)(rnd() % 9);
        uint64_t m = rnd() % 1000000000ULL;
        int e = (int)(rnd() % 40) - 20;
        snprintf(s, sizeof s, "%llu5e%d", (unsigned long long)(m % (uint64_t)pow(10, d)), e);
        double v = strtod(s, NULL);
        check(v, d);
        check(-v, d);
        check(nextafter(v, 0.0), d);
        check(nextafter(v, INFINITY), d);
    }
    assert_int_equal(mismatches, 0);
}

static void test_random(void **state)
{
    (void)state;
    for (int i = 0; i < 300000; i++) { /* any finite double */
        uint64_t bits = rnd();
        double v;
        memcpy(&v, &bits, sizeof v);
        if (!isfinite(v))
            continue;
        check(v, 1 + (int)(rnd() % 9));
        check(v, 7);
    }
    for (int i = 0; i < 1000000; i++) { /* the series' ranges: angles, moments, forces */
        double mag = pow(10.0, rnd_unit() * 12.0 - 8.0);
        double v = (rnd() & 1 ? -1.0 : 1.0) * mag * rnd_unit();
        check(v, 7);
        if ((i & 7) == 0)
            check(v, 1 + (int)(rnd() % 9));
    }
    assert_int_equal(mismatches, 0);
}

/** v and its two neighbours, at every precision. */
static void check_around(double v)
{
    check_all_digits(v);
    check_all_digits(nextafter(v, 0.0));
    check_all_digits(nextafter(v, INFINITY));
    check_all_digits(-v);
}

static void test_method_edges(void **state)
{
    (void)state;
    mismatches = 0;
    /* every power of two (the exponent estimate from the binary exponent) */
    for (int b = -1074; b <= 1023; b++)
        check_around(ldexp(1.0, b));
    char s[64];
    for (int p = 1; p <= 9; p++) {
        for (int e = -30; e <= 25; e++) {
            /* n + 1/2 at p digits: n = 10^(p-1), a middle one, and n =
             * 10^p - 1, whose tie is the carry into e + 1 */
            snprintf(s, sizeof s, "1%.*s5e%d", p - 1, "000000000", e - p);
            check_around(strtod(s, NULL));
            snprintf(s, sizeof s, "%.*s5e%d", p, "123456789", e - p);
            check_around(strtod(s, NULL));
            snprintf(s, sizeof s, "%.*s5e%d", p, "999999999", e - p);
            check_around(strtod(s, NULL));
        }
        /* the switch of form: 1e-5 and 1e-4 (-4 <= e), 10^(p-1) and 10^p
         * (e < p), each with the value just below it that rounds up to it */
        const double sw[] = {1e-5, 1e-4, pow(10.0, p - 1), pow(10.0, p)};
        for (size_t j = 0; j < sizeof sw / sizeof sw[0]; j++) {
            check_around(sw[j]);
            check_around(sw[j] * (1.0 - 0.5 * pow(10.0, -p)));
            check_around(sw[j] * (1.0 - 0.49 * pow(10.0, -p)));
            check_around(sw[j] * (1.0 - 0.51 * pow(10.0, -p)));
        }
    }
    /* subnormals: powers of two above (done), random ones, the largest */
    for (int i = 0; i < 20000; i++) {
        uint64_t bits = rnd() >> (12 + rnd() % 52);
        double v;
        memcpy(&v, &bits, sizeof v);
        check(v, 1 + (int)(rnd() % 9));
    }
    check_around(nextafter(DBL_MIN, 0.0));
    check_around(DBL_MAX);
    check_all_digits(-0.0);
    assert_int_equal(mismatches, 0);
}

/** GP_NUMFMT_CASES random doubles (default 1,000,000) over every magnitude
 *  and precision, half as random bit patterns, half log-uniform in
 *  1e-30 .. 1e30 (where the method's branches are). */
static void test_random_many(void **state)
{
    (void)state;
    mismatches = 0;
    const char *env = getenv("GP_NUMFMT_CASES");
    const unsigned long cases = env != NULL ? strtoul(env, NULL, 10) : 1000000UL;
    for (unsigned long i = 0; i < cases; i++) {
        double v;
        if (i & 1) {
            uint64_t bits = rnd();
            memcpy(&v, &bits, sizeof v);
        } else {
            v = (rnd() & 1 ? -1.0 : 1.0) * pow(10.0, rnd_unit() * 60.0 - 30.0);
        }
        check(v, 1 + (int)(rnd() % 9));
    }
    if (env != NULL)
        fprintf(stderr, "(%lu random doubles checked)\n", cases);
    assert_int_equal(mismatches, 0);
}

/** From 1e-19 to 2^64 gp_fmt_g decides every digit itself, exact decimal
 *  ties included: no call of snprintf (api/numfmt.c, 2.). */
static void test_no_snprintf_in_range(void **state)
{
    (void)state;
    mismatches = 0;
    unsigned long calls = 0;
    char s[64], got[GP_FMT_G_MAX];
    for (int i = 0; i < 300000; i++) {
        double v;
        int d = 1 + (int)(rnd() % 9);
        if (i % 3 == 0) { /* an exact or near decimal tie at d digits */
            uint64_t m = rnd() % 1000000000ULL;
            snprintf(s, sizeof s, "%llu5e%d", (unsigned long long)(m % (uint64_t)pow(10, d)),
                     (int)(rnd() % 36) - 19 - d);
            v = strtod(s, NULL);
            if (i & 1)
                v = nextafter(v, i & 2 ? 0.0 : (double)INFINITY);
        } else {
            v = (rnd() & 1 ? -1.0 : 1.0) * pow(10.0, rnd_unit() * 38.0 - 19.0);
        }
        if (!(fabs(v) >= 1e-19 && fabs(v) < 0x1p64))
            continue;
        snprintf_calls = 0;
        gp_fmt_g(got, v, d);
        calls += snprintf_calls;
        check(v, d);
    }
    /* every value of the default response's ranges at 7 digits, ties too */
    for (int i = 0; i < 100000; i++) {
        snprintf(s, sizeof s, "%.8g", (rnd() & 1 ? -1.0 : 1.0) * 2000.0 * rnd_unit());
        const double v = strtod(s, NULL);
        snprintf_calls = 0;
        gp_fmt_g(got, v, 7);
        calls += snprintf_calls;
        check(v, 7);
    }
    if (calls != 0)
        fprintf(stderr, "snprintf called %lu times in 1e-19 .. 2^64\n", calls);
    assert_int_equal(calls, 0);
    /* and it still is the fallback outside: a subnormal, 1e-300, 2^64 */
    snprintf_calls = 0;
    gp_fmt_g(got, 1e-310, 7);
    gp_fmt_g(got, 1e-300, 7);
    gp_fmt_g(got, 0x1p64, 7);
    assert_int_equal(snprintf_calls, 3);
    assert_int_equal(mismatches, 0);
}

/** The output is a JSON number and reads back within half a unit in the last place. */
static void test_json_and_round_trip(void **state)
{
    (void)state;
    for (int i = 0; i < 200000; i++) {
        double v = (rnd() & 1 ? -1.0 : 1.0) * pow(10.0, rnd_unit() * 40.0 - 20.0);
        for (int d = 6; d <= 9; d++) {
            char buf[GP_FMT_G_MAX];
            size_t n = gp_fmt_g(buf, v, d);
            assert_true(n > 0 && n < GP_FMT_G_MAX);
            /* JSON: -? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)? */
            const char *p = buf;
            if (*p == '-')
                p++;
            assert_true(*p >= '0' && *p <= '9');
            if (*p == '0')
                p++;
            else
                while (*p >= '0' && *p <= '9')
                    p++;
            if (*p == '.') {
                p++;
                assert_true(*p >= '0' && *p <= '9');
                while (*p >= '0' && *p <= '9')
                    p++;
            }
            if (*p == 'e') {
                p++;
                if (*p == '+' || *p == '-')
                    p++;
                assert_true(*p >= '0' && *p <= '9');
                while (*p >= '0' && *p <= '9')
                    p++;
            }
            assert_int_equal(*p, '\0');
            double back = strtod(buf, NULL);
            double ulp = pow(10.0, floor(log10(fabs(v))) - d + 1);
            assert_true(fabs(back - v) <= 0.5 * ulp * (1 + 1e-9));
        }
    }
}

/* ---- gp_fmt_shortest ---------------------------------------------------- */

/** Whether s is exactly one JSON number. */
static int is_json_number(const char *s)
{
    const char *p = s;
    if (*p == '-')
        p++;
    if (!(*p >= '0' && *p <= '9'))
        return 0;
    if (*p == '0')
        p++;
    else
        while (*p >= '0' && *p <= '9')
            p++;
    if (*p == '.') {
        p++;
        if (!(*p >= '0' && *p <= '9'))
            return 0;
        while (*p >= '0' && *p <= '9')
            p++;
    }
    if (*p == 'e' || *p == 'E') {
        p++;
        if (*p == '+' || *p == '-')
            p++;
        if (!(*p >= '0' && *p <= '9'))
            return 0;
        while (*p >= '0' && *p <= '9')
            p++;
    }
    return *p == '\0';
}

/** Significant digits of a "%g"-style string (leading, trailing zeros not counted). */
static int sig_digits(const char *s)
{
    char d[64];
    int n = 0;
    for (const char *p = s; *p && *p != 'e' && n < 63; p++)
        if (*p >= '0' && *p <= '9')
            d[n++] = *p;
    int a = 0;
    while (a < n && d[a] == '0')
        a++;
    while (n > a && d[n - 1] == '0')
        n--;
    return n > a ? n - a : 1;
}

/** The fewest significant digits whose correctly rounded "%.*g" reads back as v. */
static int fewest_round_trip_digits(double v)
{
    for (int p = 1; p <= 17; p++) {
        char t[64];
        snprintf(t, sizeof t, "%.*g", p, v);
        double back = strtod(t, NULL);
        if (memcmp(&back, &v, sizeof v) == 0)
            return p;
    }
    return 99; /* never: 17 digits identify every double */
}

static unsigned long shortest_bad;

static void check_shortest(double v)
{
    char buf[GP_FMT_G_MAX];
    memset(buf, 'X', sizeof buf);
    size_t n = gp_fmt_shortest(buf, v);
    double back = strtod(buf, NULL);
    int want = fewest_round_trip_digits(v);
    int ok = n > 0 && n == strlen(buf) && n < GP_FMT_G_MAX && is_json_number(buf) &&
             memcmp(&back, &v, sizeof v) == 0 && sig_digits(buf) == want;
    if (!ok && shortest_bad++ < 20)
        fprintf(stderr, "shortest: %a (%.17g): got '%s' (%d digits), fewest round trip %d\n", v,
                v, buf, sig_digits(buf), want);
}

static void test_shortest_edges(void **state)
{
    (void)state;
    static const struct {
        double v;
        const char *want;
    } T[] = {
        {0.89, "0.89"},
        {0.92, "0.92"},
        {74.3, "74.3"},
        {0.1, "0.1"},
        {0.12, "0.12"},
        {0.1 + 0.2, "0.30000000000000004"},
        {0.6, "0.6"},
        {1.2, "1.2"},
        {113.0 / 120.0, "0.9416666666666667"},
        {110.0 / 120.0, "0.9166666666666666"},
        {72.0, "72"},
        {0.0, "0"},
        {-0.0, "-0"},
        {1e23, "1e+23"},
        {1e-7, "1e-07"},
        {123456789012345.0, "123456789012345"},
        {9007199254740993.0, "9007199254740992"},
        {5e-324, "5e-324"},
        {1.5e-320, "1.5e-320"},
        {DBL_MAX, "1.7976931348623157e+308"},
        {DBL_MIN, "2.2250738585072014e-308"},
        {-2.5, "-2.5"},
        {0.45359237, "0.45359237"},
        {2.54, "2.54"},
    };
    char buf[GP_FMT_G_MAX];
    for (size_t i = 0; i < sizeof T / sizeof T[0]; i++) {
        gp_fmt_shortest(buf, T[i].v);
        if (strcmp(buf, T[i].want) != 0)
            fprintf(stderr, "shortest(%.17g): want '%s' got '%s'\n", T[i].v, T[i].want, buf);
        assert_string_equal(buf, T[i].want);
        check_shortest(T[i].v);
    }
    strcpy(buf, "junk");
    assert_int_equal(gp_fmt_shortest(buf, NAN), 0);
    assert_string_equal(buf, "");
    assert_int_equal(gp_fmt_shortest(buf, INFINITY), 0);
    assert_int_equal(gp_fmt_shortest(buf, -INFINITY), 0);
    assert_int_equal(shortest_bad, 0);
}

static void test_shortest_round_trip(void **state)
{
    (void)state;
    shortest_bad = 0;
    /* random bit patterns: every finite double is fair game */
    for (int i = 0; i < 40000; i++) {
        uint64_t bits = rnd();
        double v;
        memcpy(&v, &bits, sizeof v);
        if (isfinite(v))
            check_shortest(v);
    }
    /* subnormals and their neighbours */
    for (int i = 0; i < 5000; i++) {
        uint64_t bits = rnd() >> (12 + rnd() % 40);
        double v;
        memcpy(&v, &bits, sizeof v);
        check_shortest(v);
    }
    /* decimals as people type them: 1..15 digits, any exponent */
    for (int i = 0; i < 40000; i++) {
        char t[64];
        int nd = 1 + (int)(rnd() % 15);
        uint64_t m = rnd() % 1000000000000000ULL;
        snprintf(t, sizeof t, "%.*g", nd, (double)m);
        char typed[80];
        snprintf(typed, sizeof typed, "%se%d", t, (int)(rnd() % 80) - 40);
        double v = strtod(typed, NULL);
        check_shortest(v);
        check_shortest(-v);
        /* a typed value of at most 15 digits never needs more than it has */
        char buf[GP_FMT_G_MAX];
        gp_fmt_shortest(buf, v);
        assert_true(sig_digits(buf) <= nd);
    }
    /* the inputs' own ranges, in every unit: leg length, mass, cadence */
    for (int i = 0; i < 20000; i++) {
        check_shortest(0.5 + rnd_unit());          /* m */
        check_shortest(50.0 + 80.0 * rnd_unit());  /* cm, in */
        check_shortest(30.0 + 520.0 * rnd_unit()); /* kg, lb */
        check_shortest(round(rnd_unit() * 1e4) / 100.0);
    }
    assert_int_equal(shortest_bad, 0);
}

static void test_non_finite(void **state)
{
    (void)state;
    char buf[GP_FMT_G_MAX] = "junk";
    assert_int_equal(gp_fmt_g(buf, NAN, 7), 0);
    assert_string_equal(buf, "");
    assert_int_equal(gp_fmt_g(buf, INFINITY, 7), 0);
    assert_int_equal(gp_fmt_g(buf, -INFINITY, 7), 0);
    /* out-of-range precision is clamped, not undefined */
    assert_int_equal(gp_fmt_g(buf, M_PI, 0), 1);
    assert_string_equal(buf, "3");
    assert_int_equal(gp_fmt_g(buf, M_PI, 40), 10);
    assert_string_equal(buf, "3.14159265");
}

static void test_locale_independent(void **state)
{
    (void)state;
    /* Under a comma-radix locale the output keeps '.' (if one is installed). */
    const char *names[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "nl_NL.UTF-8", NULL};
    const char *set = NULL;
    for (int i = 0; names[i] != NULL && set == NULL; i++)
        set = setlocale(LC_NUMERIC, names[i]);
    char buf[GP_FMT_G_MAX];
    gp_fmt_g(buf, 1.25, 7);
    assert_string_equal(buf, "1.25");
    gp_fmt_g(buf, 1e-300 * 1.25, 7); /* the snprintf path */
    assert_string_equal(buf, "1.25e-300");
    gp_fmt_g(buf, 2.5, 1); /* a tie: the snprintf path */
    assert_string_equal(buf, "2");
    gp_fmt_shortest(buf, 0.89);
    assert_string_equal(buf, "0.89");
    gp_fmt_shortest(buf, 0.1 + 0.2);
    assert_string_equal(buf, "0.30000000000000004");
    gp_fmt_shortest(buf, -1.25e-300);
    assert_string_equal(buf, "-1.25e-300");
    if (set == NULL)
        fprintf(stderr, "(no comma-radix locale installed: checked in the C locale only)\n");
    setlocale(LC_NUMERIC, "C");
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/** ns per number of gp_fmt_g_list by `path` over v[0..n) in the render's
 *  blocks of 101 (one series), best of 5 passes (the machine is shared). */
static double list_ns(const double *v, size_t n, int path, size_t *sink)
{
    char *list = malloc(101 * (GP_FMT_G_MAX + 1) + 1);
    assert_non_null(list);
    double best = 1e9;
    for (int pass = 0; pass < 5; pass++) {
        const double t0 = now_s();
        for (size_t i = 0; i + 101 <= n; i += 101)
            *sink += gp_fmt_g_list_path(list, v + i, 101, 7, path);
        const double ns = (now_s() - t0) / (double)(n / 101 * 101) * 1e9;
        best = ns < best ? ns : best;
    }
    free(list);
    return best;
}

/** Values shaped like a response's series (tests/api/test_numfmt.c's
 *  stand-in for the 5,656 numbers of a default prediction): per block of 101
 *  one quantity, a smooth curve with noise in its range: joint angles
 *  -20..70 deg, moments -1..2 N m/kg, GRF 0..1.2 BW with a quarter of the
 *  samples exactly 0.0 (the swing phase; every eighth of those -0.0). */
static void realistic_values(double *v, size_t n)
{
    for (size_t i0 = 0; i0 < n; i0 += 101) {
        const int kind = (int)(rnd() % 3);
        const double ph = rnd_unit() * 6.283185307179586;
        for (size_t j = 0; j < 101 && i0 + j < n; j++) {
            const double t = (double)j / 100.0 * 6.283185307179586, r = rnd_unit() - 0.5;
            double x;
            if (kind == 0)
                x = 25.0 + 45.0 * sin(t + ph) + r;
            else if (kind == 1)
                x = 0.5 + 1.5 * sin(2.0 * t + ph) + 0.01 * r;
            else
                x = j >= 75 ? (rnd() % 8 ? 0.0 : -0.0) : 0.6 + 0.6 * sin(2.0 * t) + 0.001 * r;
            v[i0 + j] = x;
        }
    }
}

static void test_speed(void **state)
{
    (void)state;
    enum { N = 202000 };
    double *v = malloc(N * sizeof *v);
    assert_non_null(v);
    for (int i = 0; i < N; i++)
        v[i] = (rnd() & 1 ? -1.0 : 1.0) * pow(10.0, rnd_unit() * 6.0 - 2.0);
    char buf[64];
    size_t sink = 0;
    double t0 = now_s();
    for (int i = 0; i < N; i++)
        sink += (size_t)snprintf(buf, sizeof buf, "%.7g", v[i]);
    double t1 = now_s();
    for (int i = 0; i < N; i++)
        sink += gp_fmt_g(buf, v[i], 7);
    double t2 = now_s();
    fprintf(stderr, "(speed, 7 digits, ns per number: snprintf %.1f, gp_fmt_g %.1f; "
                    "gp_fmt_g_list picks %s)\n",
            (t1 - t0) / N * 1e9, (t2 - t1) / N * 1e9,
            gp_fmt_g_list_vectorised(7)
                ? (gp_fmt_g_list_path_supported(GP_NUMFMT_PATH_AVX512) ? "AVX-512" : "AVX2")
                : "scalar");
    double *real = malloc(N * sizeof *real), *scat = malloc(N * sizeof *scat);
    assert_non_null(real);
    assert_non_null(scat);
    realistic_values(real, N);
    /* the same with a quarter of the values 0.0 at random places, not in
     * runs: a group of 8 without a zero is then rare (0.75^8 = 10 %) */
    for (int i = 0; i < N; i++)
        scat[i] = rnd() % 4 ? real[i] : 0.0;
    for (int path = 0; path < 3; path++) {
        if (!gp_fmt_g_list_path_supported(path)) {
            fprintf(stderr, "(speed, gp_fmt_g_list %s: skipped, not on this CPU)\n",
                    PATH_NAME[path]);
            continue;
        }
        const double r = list_ns(v, N, path, &sink), s = list_ns(real, N, path, &sink),
                     z = list_ns(scat, N, path, &sink);
        fprintf(stderr, "(speed, gp_fmt_g_list %s: %.1f ns per number on random 1e-2..1e4, "
                        "%.1f on response-shaped values, %.1f with 25 %% zeros scattered)\n",
                PATH_NAME[path], r, s, z);
    }
    fprintf(stderr, "(%zu)\n", sink);
    free(scat);
    free(real);
    free(v);
}

/* ---- gp_fmt_shortest against the loop it replaced ------------------------
 *
 * The reference is gp_fmt_shortest as it was before its fast path: "%.15g",
 * "%.16g", "%.17g" (subnormals from 1 digit), the first that strtod reads
 * back bit for bit, written out in the C locale (these tests run in it, so
 * snprintf's radix is already '.'). Both write into buffers filled with the
 * same junk first, and all GP_FMT_G_MAX bytes are compared, the ones after
 * the NUL included, and the lengths. */

static size_t shortest_reference(char *buf, double v)
{
    if (!isfinite(v)) {
        buf[0] = '\0';
        return 0;
    }
    char tmp[64];
    int n = 0;
    for (int digits = fabs(v) < DBL_MIN ? 1 : 15; digits <= 17; digits++) {
        n = snprintf(tmp, sizeof tmp, "%.*g", digits, v);
        if (digits == 17)
            break;
        char *end = NULL;
        const double back = strtod(tmp, &end);
        if (end == tmp + n && memcmp(&back, &v, sizeof v) == 0)
            break;
    }
    memcpy(buf, tmp, (size_t)n + 1);
    return (size_t)n;
}

static unsigned long ref_compared, ref_bad;

/** v and -v: gp_fmt_shortest's bytes and length equal the reference's. */
static void check_against_reference(double v)
{
    for (int s = 0; s < 2; s++, v = -v) {
        char want[GP_FMT_G_MAX], got[GP_FMT_G_MAX];
        memset(want, 'X', sizeof want);
        memset(got, 'X', sizeof got);
        const size_t nw = shortest_reference(want, v), ng = gp_fmt_shortest(got, v);
        ref_compared++;
        if (nw != ng || memcmp(want, got, sizeof want) != 0) {
            if (ref_bad++ < 20)
                fprintf(stderr, "shortest vs reference: %a (%.17g): want '%s' (%zu) got '%s' (%zu)\n",
                        v, v, want, nw, got, ng);
        }
    }
}

/** A decimal as a person types it: nd significant digits (the first not 0)
 *  and decimal exponent x, read by strtod. */
static double typed_decimal(int nd, int x)
{
    uint64_t lo = 1;
    for (int i = 1; i < nd; i++)
        lo *= 10;
    const uint64_t m = lo + rnd() % (9 * lo);
    char t[64];
    snprintf(t, sizeof t, "%llue%d", (unsigned long long)m, x - (nd - 1));
    return strtod(t, NULL);
}

/** v and its neighbours, `steps` doubles each way. */
static void check_reference_around(double v, int steps)
{
    check_against_reference(v);
    double up = v, down = v;
    for (int i = 0; i < steps; i++) {
        up = nextafter(up, INFINITY);
        down = nextafter(down, -INFINITY);
        check_against_reference(up);
        check_against_reference(down);
    }
}

static void test_shortest_vs_reference(void **state)
{
    (void)state;
    ref_compared = ref_bad = 0;
    /* the people-typed decimals the brief names, and the zeros */
    static const double typed[] = {0.89, 72.5, 110.0, 1.2345e-5, 0.0, 1.75, 0.45359237, 2.54};
    for (size_t i = 0; i < sizeof typed / sizeof typed[0]; i++)
        check_against_reference(typed[i]);
    /* decimals as people type them: 1..9 significant digits at every
     * decimal exponent -6..16, and their neighbours */
    for (int x = -6; x <= 16; x++)
        for (int nd = 1; nd <= 9; nd++)
            for (int i = 0; i < 600; i++) {
                const double v = typed_decimal(nd, x);
                check_against_reference(v);
                if (i < 20)
                    check_reference_around(v, 2);
            }
    /* random bit patterns (every finite double, subnormals included) */
    for (int i = 0; i < 60000; i++) {
        uint64_t bits = rnd();
        double v;
        memcpy(&v, &bits, sizeof v);
        if (isfinite(v))
            check_against_reference(v);
    }
    /* uniform in the inputs' ranges: leg length 0.5..2.5 m, mass 20..300 kg,
     * cadence 0.1..3 strides/s, and any double from 1e-4 to 1e9 by decade */
    for (int i = 0; i < 20000; i++) {
        check_against_reference(0.5 + 2.0 * rnd_unit());
        check_against_reference(20.0 + 280.0 * rnd_unit());
        check_against_reference(0.1 + 2.9 * rnd_unit());
        check_against_reference(pow(10.0, -5.0 + 15.0 * rnd_unit()));
    }
    /* powers of ten 1e-30..1e30 and their neighbours; the edges of the two
     * forms: values that round up to the next power at 9, 15, 16 digits
     * (9.99999999..e(x-1)), next to 1e-5, 1e-4, 1e8, 1e9, 1e14, 1e15, 1e16 */
    for (int x = -30; x <= 30; x++) {
        char t[32];
        snprintf(t, sizeof t, "1e%d", x);
        const double p = strtod(t, NULL);
        check_reference_around(p, 40);
        for (int k = 1; k <= 17; k++) {
            snprintf(t, sizeof t, "%.*fe%d", k, 10.0 - 5.0 * pow(10.0, -k), x - 1);
            check_reference_around(strtod(t, NULL), 4);
            check_reference_around(p * (1.0 - pow(10.0, -k)), 4);
        }
    }
    /* subnormals, the smallest and largest doubles */
    for (int i = 0; i < 20000; i++) {
        uint64_t bits = rnd() >> (12 + rnd() % 52);
        double v;
        memcpy(&v, &bits, sizeof v);
        check_against_reference(v);
    }
    check_reference_around(DBL_MIN, 40);
    check_reference_around(DBL_TRUE_MIN, 40);
    check_reference_around(DBL_MAX, 40);
    check_against_reference(-0.0);
    fprintf(stderr, "(gp_fmt_shortest: %lu values compared with the reference)\n", ref_compared);
    assert_true(ref_compared >= 300000);
    assert_int_equal(ref_bad, 0);
    /* non-finite: both write "" */
    char buf[GP_FMT_G_MAX] = "junk";
    assert_int_equal(gp_fmt_shortest(buf, NAN), 0);
    assert_string_equal(buf, "");
}

/* Typed decimals of 1..9 significant digits with a decimal exponent from -4
 * to 8, either sign, and zeros are gp_fmt_shortest's fast path: no snprintf
 * call (this file counts them) for any of them. */
static void test_shortest_fast_path(void **state)
{
    (void)state;
    unsigned long slow = 0;
    for (int x = -4; x <= 8; x++)
        for (int nd = 1; nd <= 9; nd++)
            for (int i = 0; i < 300; i++) {
                const double v = (i & 1 ? -1.0 : 1.0) * typed_decimal(nd, x);
                char buf[GP_FMT_G_MAX];
                const unsigned long before = snprintf_calls;
                gp_fmt_shortest(buf, v);
                if (snprintf_calls != before && slow++ < 10)
                    fprintf(stderr, "shortest(%.17g) took the snprintf loop\n", v);
            }
    char buf[GP_FMT_G_MAX];
    const unsigned long before = snprintf_calls;
    gp_fmt_shortest(buf, 0.0);
    gp_fmt_shortest(buf, -0.0);
    slow += snprintf_calls - before;
    assert_int_equal(slow, 0);
}

/** Speed of gp_fmt_shortest against the reference (the loop it replaced)
 *  on typed decimals, 1..9 digits at exponents -4..8: a figure, not a test. */
static void test_shortest_speed(void **state)
{
    (void)state;
    enum { N = 20000 };
    double *v = malloc(N * sizeof *v);
    assert_non_null(v);
    for (int i = 0; i < N; i++)
        v[i] = typed_decimal(1 + (int)(rnd() % 9), (int)(rnd() % 13) - 4);
    char buf[GP_FMT_G_MAX];
    size_t sink = 0;
    double best_ref = 1e9, best_new = 1e9;
    for (int pass = 0; pass < 3; pass++) { /* best of 3: the machine is shared */
        const double t0 = now_s();
        for (int i = 0; i < N; i++)
            sink += shortest_reference(buf, v[i]);
        const double t1 = now_s();
        for (int i = 0; i < N; i++)
            sink += gp_fmt_shortest(buf, v[i]);
        const double t2 = now_s();
        best_ref = (t1 - t0) / N * 1e9 < best_ref ? (t1 - t0) / N * 1e9 : best_ref;
        best_new = (t2 - t1) / N * 1e9 < best_new ? (t2 - t1) / N * 1e9 : best_new;
    }
    fprintf(stderr, "(speed, shortest on typed decimals, ns per number: the old loop %.1f, "
                    "gp_fmt_shortest %.1f) (%zu)\n",
            best_ref, best_new, sink);
    free(v);
}

/* ---- gp_fmt_g_list ------------------------------------------------------ */

/** A value for the list tests: half from the response's ranges, the rest
 *  the cases the vectorised path hands back or must place itself: zeros,
 *  subnormals, every decimal exponent from -8 to 9 with its powers of ten
 *  and their neighbours, near-ties at 7 digits, 9.9999996-like values. */
static double list_value(void)
{
    const double sign = rnd() & 1 ? -1.0 : 1.0;
    switch (rnd() % 10) {
    case 0: return sign * 2000.0 * rnd_unit();
    case 1: return sign * pow(10.0, rnd_unit() * 18.0 - 9.0);
    case 2: { /* a power of ten, or a neighbour */
        char t[32];
        snprintf(t, sizeof t, "1e%d", (int)(rnd() % 18) - 8);
        const double pw = strtod(t, NULL);
        const uint64_t r = rnd() % 3;
        return sign * (r == 0 ? pw : nextafter(pw, r == 1 ? 0.0 : (double)INFINITY));
    }
    case 3: { /* a decimal tie at 7 digits, or next to one */
        char t[48];
        snprintf(t, sizeof t, "%llu5e%d", (unsigned long long)(1000000 + rnd() % 9000000),
                 (int)(rnd() % 14) - 12);
        const double x = strtod(t, NULL);
        const uint64_t r = rnd() % 3;
        return sign * (r == 0 ? x : nextafter(x, r == 1 ? 0.0 : (double)INFINITY));
    }
    case 4: return sign * 9.9999996 * pow(10.0, (double)((int)(rnd() % 14) - 6));
    case 5: return rnd() % 4 ? 0.0 : -0.0;
    case 6: return sign * 4.9406564584124654e-324 * (double)(1 + rnd() % 1000);
    case 7: { /* any bit pattern, finite */
        uint64_t bits = rnd();
        double x;
        memcpy(&x, &bits, sizeof x);
        return isfinite(x) ? x : 1.5;
    }
    default: return sign * pow(10.0, rnd_unit() * 12.0 - 5.0);
    }
}

/** A buffer of exactly `size` bytes whose end is followed by a page that
 *  cannot be read or written: a store past the contract's size faults. */
typedef struct {
    char *map, *buf;
    size_t map_size;
} guarded;

static guarded guarded_alloc(size_t size)
{
    const size_t page = (size_t)sysconf(_SC_PAGESIZE);
    const size_t body = (size + page - 1) / page * page;
    guarded g;
    g.map_size = body + page;
    g.map = mmap(NULL, g.map_size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    assert_true(g.map != MAP_FAILED);
    assert_int_equal(mprotect(g.map + body, page, PROT_NONE), 0);
    g.buf = g.map + body - size;
    return g;
}

static void guarded_free(guarded g) { munmap(g.map, g.map_size); }

/** The list by `path` (-1: gp_fmt_g_list itself) against the same values
 *  through gp_fmt_g, joined by ','; the output buffer is exactly the
 *  contract's n * (GP_FMT_G_MAX + 1) + 1 bytes, a guard page behind it. */
static int list_matches_path(const double *v, size_t n, int digits, int path)
{
    const size_t size = n * (GP_FMT_G_MAX + 1) + 1;
    char *want = malloc(size);
    assert_non_null(want);
    guarded g = guarded_alloc(size);
    size_t w = 0;
    for (size_t i = 0; i < n; i++) {
        if (i)
            want[w++] = ',';
        w += gp_fmt_g(want + w, v[i], digits);
    }
    want[w] = '\0';
    memset(g.buf, 'X', size);
    const size_t len = path < 0 ? gp_fmt_g_list(g.buf, v, n, digits)
                                : gp_fmt_g_list_path(g.buf, v, n, digits, path);
    const int ok = len == w && strcmp(g.buf, want) == 0;
    if (!ok && mismatches++ < 5)
        fprintf(stderr, "list mismatch (%s, %zu values, %d digits):\n want %s\n got  %s (len %zu)\n",
                path < 0 ? "gp_fmt_g_list" : PATH_NAME[path], n, digits, want, g.buf, len);
    guarded_free(g);
    free(want);
    return ok;
}

static int list_matches(const double *v, size_t n, int digits)
{
    return list_matches_path(v, n, digits, -1);
}

/** A value from near the edges: an exponent boundary (10^e, its neighbours,
 *  and 9.9999996 10^(e-1), which rounds up into it) at e = -6..8, a zero. */
static double boundary_value(void)
{
    const double sign = rnd() & 1 ? -1.0 : 1.0;
    char t[32];
    snprintf(t, sizeof t, "1e%d", (int)(rnd() % 15) - 6);
    const double pw = strtod(t, NULL);
    switch (rnd() % 6) {
    case 0: return sign * pw;
    case 1: return sign * nextafter(pw, 0.0);
    case 2: return sign * nextafter(pw, (double)INFINITY);
    case 3: return sign * pw * 0.99999996;
    case 4: return sign * pw * 0.99999994;
    default: return rnd() & 1 ? 0.0 : -0.0;
    }
}

/** One path against gp_fmt_g on: every length 0..17 (each tail n mod 8,
 *  each half of a group of 8) and random ones up to 64, of mixed values
 *  (list_value), of arrays that are mostly 0.0 and -0.0, of exponent
 *  boundaries; every form row (each exponent -4..6, each sign, 1..8
 *  digits without trailing zeros); at 7 digits and, for the scalar path,
 *  at others. */
static void check_list_path(int path)
{
    mismatches = 0;
    double v[64];
    for (int round = 0; round < 30000; round++) {
        const size_t n = round < 18 * 8 ? (size_t)(round % 18) : 1 + rnd() % 64;
        const int kind = round % 3;
        for (size_t i = 0; i < n; i++) {
            if (kind == 0)
                v[i] = list_value();
            else if (kind == 1) /* 3/4 zeros, the rest ordinary */
                v[i] = rnd() % 4 ? (rnd() & 1 ? 0.0 : -0.0)
                                 : (rnd() & 1 ? -1.0 : 1.0) * 100.0 * rnd_unit();
            else
                v[i] = boundary_value();
        }
        list_matches_path(v, n, 7, path);
        if (round % 8 == 0)
            list_matches_path(v, n, 1 + (int)(rnd() % 9), path);
    }
    /* all zeros, all -0.0, at every length */
    for (size_t n = 0; n <= 17; n++) {
        for (size_t i = 0; i < n; i++)
            v[i] = i & 1 ? -0.0 : 0.0;
        list_matches_path(v, n, 7, path);
        for (size_t i = 0; i < n; i++)
            v[i] = -0.0;
        list_matches_path(v, n, 7, path);
    }
    /* every decimal exponent of the fixed forms, both signs, 1..8 digits
     * without trailing zeros, in one list, and shifted by 1..7 so that
     * each lands in every lane */
    double f[7 + 2 * 11 * 8];
    size_t m = 7;
    for (int e = -4; e <= 6; e++)
        for (int nd = 1; nd <= 8; nd++) {
            const double x = 1.2345678 * pow(10.0, e);
            char t[32];
            snprintf(t, sizeof t, "%.*e", nd - 1, x);
            f[m++] = strtod(t, NULL);
            f[m++] = -strtod(t, NULL);
        }
    for (size_t s = 0; s < 8; s++) {
        for (size_t i = 0; i < 7; i++)
            f[i] = 0.5;
        list_matches_path(f + 7 - s, m - 7 + s, 7, path);
    }
    assert_int_equal(mismatches, 0);
}

/** A NaN or an infinity anywhere voids the list: 0 and "" (every position
 *  of every length 1..17, by `path`). */
static void check_list_non_finite(int path)
{
    double v[17];
    for (size_t i = 0; i < 17; i++)
        v[i] = (double)i + 0.5 - (i % 3 == 0 ? 0.5 + (double)i : 0.0); /* zeros among them */
    guarded g = guarded_alloc(17 * (GP_FMT_G_MAX + 1) + 1);
    const double bad[3] = {NAN, INFINITY, -INFINITY};
    for (size_t n = 1; n <= 17; n++)
        for (size_t at = 0; at < n; at++)
            for (int b = 0; b < 3; b++) {
                double w[17];
                memcpy(w, v, sizeof w);
                w[at] = bad[b];
                memset(g.buf, 'X', 17 * (GP_FMT_G_MAX + 1) + 1);
                assert_int_equal(gp_fmt_g_list_path(g.buf, w, n, 7, path), 0);
                assert_string_equal(g.buf, "");
            }
    assert_int_equal(gp_fmt_g_list_path(g.buf, v, 0, 7, path), 0);
    assert_string_equal(g.buf, "");
    guarded_free(g);
}

static void run_path(int path)
{
    if (!gp_fmt_g_list_path_supported(path)) {
        fprintf(stderr, "(gp_fmt_g_list %s path: not on this CPU, skipped)\n", PATH_NAME[path]);
        skip();
    }
    fprintf(stderr, "(gp_fmt_g_list %s path)\n", PATH_NAME[path]);
    check_list_path(path);
    check_list_non_finite(path);
}

static void test_list_path_scalar(void **state)
{
    (void)state;
    run_path(GP_NUMFMT_PATH_SCALAR);
}

static void test_list_path_avx2(void **state)
{
    (void)state;
    run_path(GP_NUMFMT_PATH_AVX2);
}

static void test_list_path_avx512(void **state)
{
    (void)state;
    run_path(GP_NUMFMT_PATH_AVX512);
}

/** gp_fmt_g_list itself (the dispatch's path) gives gp_fmt_g's bytes for
 *  every value, on every length, at the series' 7 digits and at others. */
static void test_list(void **state)
{
    (void)state;
    mismatches = 0;
    fprintf(stderr, "(gp_fmt_g_list at 7 digits picks the %s path)\n",
            gp_fmt_g_list_vectorised(7)
                ? (gp_fmt_g_list_path_supported(GP_NUMFMT_PATH_AVX512) ? "AVX-512" : "AVX2")
                : "scalar");
    double v[64];
    for (int round = 0; round < 20000; round++) {
        const size_t n = round < 18 ? (size_t)round : 1 + rnd() % 64;
        for (size_t i = 0; i < n; i++)
            v[i] = list_value();
        list_matches(v, n, 7);
        if (round % 8 == 0)
            list_matches(v, n, 1 + (int)(rnd() % 9));
    }
    assert_int_equal(mismatches, 0);
}

/** A NaN or an infinity anywhere voids the list: 0 and "". */
static void test_list_non_finite(void **state)
{
    (void)state;
    double v[9] = {1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5};
    char buf[9 * (GP_FMT_G_MAX + 1) + 1];
    for (size_t at = 0; at < 9; at++) {
        const double bad[3] = {NAN, INFINITY, -INFINITY};
        for (int b = 0; b < 3; b++) {
            double w[9];
            memcpy(w, v, sizeof w);
            w[at] = bad[b];
            memset(buf, 'X', sizeof buf);
            assert_int_equal(gp_fmt_g_list(buf, w, 9, 7), 0);
            assert_string_equal(buf, "");
        }
    }
    assert_int_equal(gp_fmt_g_list(buf, v, 0, 7), 0);
    assert_string_equal(buf, "");
    assert_int_equal(gp_fmt_g_list(buf, v, 9, 7), strlen("1.5,2.5,3.5,4.5,5.5,6.5,7.5,8.5,9.5"));
    assert_string_equal(buf, "1.5,2.5,3.5,4.5,5.5,6.5,7.5,8.5,9.5");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_edges),       cmocka_unit_test(test_exact_ties),
        cmocka_unit_test(test_method_edges), cmocka_unit_test(test_random_many),
        cmocka_unit_test(test_no_snprintf_in_range),
        cmocka_unit_test(test_random),      cmocka_unit_test(test_json_and_round_trip),
        cmocka_unit_test(test_non_finite),  cmocka_unit_test(test_locale_independent),
        cmocka_unit_test(test_speed),       cmocka_unit_test(test_shortest_edges),
        cmocka_unit_test(test_shortest_round_trip),
        cmocka_unit_test(test_shortest_vs_reference), cmocka_unit_test(test_shortest_fast_path),
        cmocka_unit_test(test_shortest_speed),
        cmocka_unit_test(test_list),        cmocka_unit_test(test_list_non_finite),
        cmocka_unit_test(test_list_path_scalar), cmocka_unit_test(test_list_path_avx2),
        cmocka_unit_test(test_list_path_avx512),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
