/**
 * @file numfmt.c
 * @brief gp_fmt_g: "%.*g" without printf's general machinery (see
 *        gp_numfmt.h for the contract).
 *
 * gp_fmt_g decides every digit on the exact value, in integers; there is no
 * tie window. A finite v > 0 (the sign is written first) is M * 2^q with M an
 * integer, 2^52 <= M < 2^53 for a normal double, q = (biased exponent) - 1075.
 * Its p significant digits are n = round(v * 10^(p-1-e)), e = floor(log10 v),
 * rounded half to even as glibc rounds under round-to-nearest:
 *
 * 1. e. v lies in [2^b, 2^(b+1)), b = q + 52, so log10 v lies in
 *    [b L, (b+1) L) with L = log10 2 < 1: e is floor(b L) or one more.
 *    (b * 78913) >> 18 is floor(b L) for every exponent of a double
 *    (78913 / 2^18 is L to 8e-7, and no b L with |b| < 1100 lies within 1e-3
 *    above an integer; enumerated once, and every power of two and its
 *    neighbours is among the tests). One comparison with 10^(e+1) from a
 *    table of doubles picks between the two. 10^0 .. 10^20 are exact doubles.
 *    10^-1 .. 10^-27 are not: the table holds the double T nearest 10^-j, no
 *    double lies strictly between T and 10^-j, so "v >= T" and "v >= 10^-j"
 *    differ only for v == T < 10^-j. e is then one too high and
 *    v * 10^(p-1-e) is 10^(p-1) less under 10^8 * 2^-53 < 1e-8, which rounds
 *    up to 10^(p-1): the digit 1 with that e, as the true e gives too
 *    (10^p less a hair rounds to 10^p, carried into e + 1).
 * 2. n, with k = p - 1 - e. First in doubles (k <= 20): u = floor(v *
 *    10^k * 2^21) from a table of 10^k * 2^21, within 0.47 units of 2^-21
 *    of the exact product (two roundings of 2^-53, s < 10^9); unless u is
 *    one of the two units next to n + 1/2, no half-integer lies between, so
 *    n = (u + 2^20) >> 21 (fmt_normal has the argument). Otherwise exactly:
 *    k >= 0 (v < 10^(p-1)): v * 10^k =
 *    M * 5^k / 2^sh with sh = -(q + k), and sh >= 22 (s < 10^9 < 2^30 while
 *    M * 5^k >= 2^52). M * 5^k < 2^53 * 5^27 < 2^116 is formed exactly as
 *    two 64-bit words (k <= 27); n is it shifted right by sh, the bit below
 *    n the rounding bit, the bits below that the sticky bits: n + 1 when the
 *    rounding bit is set and a sticky bit is set or n is odd.
 *    k < 0 (v >= 10^p) and v < 2^64 (q <= 11): v / 10^-k is
 *    (M * 2^max(q,0)) / (10^-k * 2^max(-q,0)), the numerator below 2^64, the
 *    divisor at most M / 10^(p-1) (as n >= 10^(p-1)); one 64-bit division,
 *    and twice the remainder against the divisor (greater: up; equal: to
 *    even).
 *    Outside these ranges (|v| below about 10^(p-29), from 2^64 up, and
 *    subnormals) snprintf does it, with the locale's radix written as '.';
 *    no series of a response comes near them.
 * 3. n == 10^p (9.9999996 at 7 digits) is 10^(p-1) with e + 1, and %g's
 *    choice of form (-4 <= e < p: fixed) is made on that e, as C requires.
 *
 * Digits: n * 10^(8-p) (p <= 8) has exactly 8 digits, trailing zeros
 * included; they come out as one 64-bit word of 8 digit bytes: the number
 * split into halves of 4 digits in 32-bit lanes, each lane into pairs
 * (x / 100 as (x * 5243) >> 19, exact for x < 10^4) in 16-bit lanes, each
 * pair into digits (x / 10 as (x * 103) >> 10, exact for x < 100) in bytes;
 * every identity was checked for every x in range, and each product fits
 * its lane (below 2^27 in 32 bits, 2^14 in 16), so all lanes divide at
 * once. The first digit lands in the lowest byte and is written first
 * whatever the byte order (stored byte by byte, which compilers merge into
 * one store). The trailing zero digits are the word's zero high bytes:
 * count of leading zero bits / 8. At p = 9 the first digit is split off
 * first. The three forms (d.ddde+XX, ddd.ddd, 0.000ddd) then place the
 * digits with fixed-size copies at offsets the form and e give, and put the
 * NUL at the computed length; bytes after it, within GP_FMT_G_MAX, are
 * scratch.
 *
 * gp_fmt_shortest: a round trip needs at most 17 significant digits, and
 * most inputs a person types need far fewer; "%.15g" (which drops trailing
 * zeros) is tried first, then 16, then 17, and the first that strtod reads
 * back bit for bit is kept (subnormals, with fewer digits of their own,
 * from 1 digit up). Both run in the process's locale, so the test
 * is exact even where the radix is a comma; '.' is written afterwards.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_numfmt.h"

/* 10^j for j = P10_MIN .. 20, the nearest double (exact from 10^0 up). */
#define P10_MIN (-27)
static const double P10[] = {
    1e-27, 1e-26, 1e-25, 1e-24, 1e-23, 1e-22, 1e-21, 1e-20, 1e-19, 1e-18, 1e-17, 1e-16,
    1e-15, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10, 1e-9,  1e-8,  1e-7,  1e-6,  1e-5,  1e-4,
    1e-3,  1e-2,  1e-1,  1e0,   1e1,   1e2,   1e3,   1e4,   1e5,   1e6,   1e7,   1e8,
    1e9,   1e10,  1e11,  1e12,  1e13,  1e14,  1e15,  1e16,  1e17,  1e18,  1e19,  1e20};

/* 10^j and 5^j as integers: 10^19 and 5^27 are the last below 2^64. */
static const uint64_t U10[20] = {1ULL,
                                 10ULL,
                                 100ULL,
                                 1000ULL,
                                 10000ULL,
                                 100000ULL,
                                 1000000ULL,
                                 10000000ULL,
                                 100000000ULL,
                                 1000000000ULL,
                                 10000000000ULL,
                                 100000000000ULL,
                                 1000000000000ULL,
                                 10000000000000ULL,
                                 100000000000000ULL,
                                 1000000000000000ULL,
                                 10000000000000000ULL,
                                 100000000000000000ULL,
                                 1000000000000000000ULL,
                                 10000000000000000000ULL};
static const uint64_t U5[28] = {1ULL,
                                5ULL,
                                25ULL,
                                125ULL,
                                625ULL,
                                3125ULL,
                                15625ULL,
                                78125ULL,
                                390625ULL,
                                1953125ULL,
                                9765625ULL,
                                48828125ULL,
                                244140625ULL,
                                1220703125ULL,
                                6103515625ULL,
                                30517578125ULL,
                                152587890625ULL,
                                762939453125ULL,
                                3814697265625ULL,
                                19073486328125ULL,
                                95367431640625ULL,
                                476837158203125ULL,
                                2384185791015625ULL,
                                11920928955078125ULL,
                                59604644775390625ULL,
                                298023223876953125ULL,
                                1490116119384765625ULL,
                                7450580596923828125ULL};

/* 10^k * 2^21 for k = -19 .. 20, the nearest double: exact from k = 0 up
 * (an exact double times a power of two), within 2^-53 of it below. */
#define HALF21 (1ULL << 20)
static const double S21[40] = {
    1e-19 * 0x1p21, 1e-18 * 0x1p21, 1e-17 * 0x1p21, 1e-16 * 0x1p21, 1e-15 * 0x1p21,
    1e-14 * 0x1p21, 1e-13 * 0x1p21, 1e-12 * 0x1p21, 1e-11 * 0x1p21, 1e-10 * 0x1p21,
    1e-9 * 0x1p21, 1e-8 * 0x1p21, 1e-7 * 0x1p21, 1e-6 * 0x1p21, 1e-5 * 0x1p21,
    1e-4 * 0x1p21, 1e-3 * 0x1p21, 1e-2 * 0x1p21, 1e-1 * 0x1p21, 1e0 * 0x1p21,
    1e1 * 0x1p21, 1e2 * 0x1p21, 1e3 * 0x1p21, 1e4 * 0x1p21, 1e5 * 0x1p21,
    1e6 * 0x1p21, 1e7 * 0x1p21, 1e8 * 0x1p21, 1e9 * 0x1p21, 1e10 * 0x1p21,
    1e11 * 0x1p21, 1e12 * 0x1p21, 1e13 * 0x1p21, 1e14 * 0x1p21, 1e15 * 0x1p21,
    1e16 * 0x1p21, 1e17 * 0x1p21, 1e18 * 0x1p21, 1e19 * 0x1p21, 1e20 * 0x1p21};

static const char DIGIT_PAIRS[201] = "00010203040506070809"
                                     "10111213141516171819"
                                     "20212223242526272829"
                                     "30313233343536373839"
                                     "40414243444546474849"
                                     "50515253545556575859"
                                     "60616263646566676869"
                                     "70717273747576777879"
                                     "80818283848586878889"
                                     "90919293949596979899";

/** tmp[0..n) (snprintf's "%g" output) into buf with the locale's radix as '.'. */
static size_t copy_radix_dot(char *buf, const char *tmp, int n)
{
    size_t o = 0;
    int in_radix = 0;
    for (int i = 0; i < n && o + 1 < GP_FMT_G_MAX; i++) {
        char c = tmp[i];
        if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == 'e') {
            buf[o++] = c;
            in_radix = 0;
        } else if (!in_radix) {
            buf[o++] = '.';
            in_radix = 1;
        }
    }
    buf[o] = '\0';
    return o;
}

/** snprintf itself, with whatever the locale's radix is written as '.'
 *  (out of line: gp_fmt_g's common path then needs no stack frame). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static size_t slow_path(char *buf, double v, int digits)
{
    char tmp[64];
    int n = snprintf(tmp, sizeof tmp, "%.*g", digits < 1 ? 1 : digits > 9 ? 9 : digits, v);
    if (n <= 0 || (size_t)n >= sizeof tmp) {
        buf[0] = '\0';
        return 0;
    }
    return copy_radix_dot(buf, tmp, n);
}

size_t gp_fmt_shortest(char *buf, double v)
{
    if (!isfinite(v)) {
        buf[0] = '\0';
        return 0;
    }
    char tmp[64];
    int n = 0;
    /* A normal double carries 15.9 decimal digits, so when fewer than 15
     * round-trip, "%.15g" (trailing zeros dropped) is that shorter form;
     * a subnormal carries fewer, so there the search starts at 1 digit. */
    const int first = fabs(v) < DBL_MIN ? 1 : 15;
    for (int digits = first; digits <= 17; digits++) {
        n = snprintf(tmp, sizeof tmp, "%.*g", digits, v);
        if (n <= 0 || (size_t)n >= sizeof tmp) {
            buf[0] = '\0';
            return 0;
        }
        if (digits == 17)
            break; /* 17 significant digits identify every double */
        char *end = NULL;
        const double back = strtod(tmp, &end);
        if (end == tmp + n && memcmp(&back, &v, sizeof v) == 0)
            break;
    }
    return copy_radix_dot(buf, tmp, n);
}


#if defined(__GNUC__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

/** a * b as two 64-bit words: the high one into *hi, the low one returned. */
static uint64_t mul_64x64(uint64_t a, uint64_t b, uint64_t *hi)
{
#if defined(__SIZEOF_INT128__)
    __extension__ typedef unsigned __int128 u128;
    const u128 r = (u128)a * b;
    *hi = (uint64_t)(r >> 64);
    return (uint64_t)r;
#else
    const uint64_t a0 = a & 0xffffffffU, a1 = a >> 32, b0 = b & 0xffffffffU, b1 = b >> 32;
    const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    const uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffU) + (p10 & 0xffffffffU);
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
    return (mid << 32) | (p00 & 0xffffffffU);
#endif
}

/** The 8 decimal digits of n < 10^8 (leading zeros included) as byte values
 *  0..9, the first in the lowest byte (see the file's comment). */
static ALWAYS_INLINE uint64_t digits8(uint64_t n)
{
    const uint64_t hi = (n * 109951163) >> 40, lo = n - hi * 10000; /* n / 10^4 */
    const uint64_t w4 = hi | lo << 32;                                  /* 2 x 4 digits */
    const uint64_t q4 = ((w4 * 5243) >> 19) & 0x0000007F0000007FULL;    /* lane / 100 */
    const uint64_t w2 = q4 | (w4 - q4 * 100) << 16;                     /* 4 x 2 digits */
    const uint64_t q2 = ((w2 * 103) >> 10) & 0x000F000F000F000FULL;     /* lane / 10 */
    return q2 | (w2 - q2 * 10) << 8;                                     /* 8 x 1 digit */
}

/** The 8 bytes of w into out, the lowest first: one store. */
static ALWAYS_INLINE void put8(char *out, uint64_t w)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    memcpy(out, &w, sizeof w);
#else
    for (int i = 0; i < 8; i++)
        out[i] = (char)(unsigned char)(w >> (8 * i));
#endif
}

/** Leading zero bits of w != 0. */
static int clz64(uint64_t w)
{
#if defined(__GNUC__)
    return __builtin_clzll(w);
#else
    int c = 0;
    while (!(w >> 63)) {
        w <<= 1;
        c++;
    }
    return c;
#endif
}

/**
 * round(m * 2^q * 10^k) exactly, half to even (the file's comment, 2.), for
 * -19 <= k <= 27 and q <= 11; UINT64_MAX where the value is out of reach.
 */
static ALWAYS_INLINE uint64_t round_exact(uint64_t m, int q, int k)
{
    if (k >= 0) { /* m * 5^k / 2^sh */
        const int sh = -(q + k);
        if (sh < 22 || sh > 116)
            return UINT64_MAX;
        uint64_t hi;
        const uint64_t lo = mul_64x64(m, U5[k], &hi);
        const int r = sh - 1; /* the rounding bit's place */
        uint64_t t, sticky;
        if (r >= 64) {
            t = hi >> (r - 64);
            sticky = lo | (hi << (127 - r) << 1);
        } else {
            t = hi << (64 - r) | lo >> r;
            sticky = lo << (64 - r);
        }
        /* t = 2n + rounding bit: up when that bit and (sticky or n odd) */
        return (t + (((t >> 1) | (sticky != 0)) & 1)) >> 1;
    }
    const uint64_t num = q >= 0 ? m << q : m;
    const uint64_t den = q >= 0 ? U10[-k] : U10[-k] << -q;
    const uint64_t n = num / den, twice_rem = 2 * (num - n * den);
    return n + (twice_rem > den || (twice_rem == den && (n & 1)));
}

/**
 * The digits placed in the form %g picks (the file's comment, "Digits"): c
 * the digit bytes (ASCII, the first in the lowest byte; with first = 1 the
 * digit c0 comes before them), nd of them without trailing zeros, decimal
 * exponent e, at p; the NUL after them; returns the end. Shared by
 * gp_fmt_g and the vectorised list (gp_fmt_g_list).
 */
static ALWAYS_INLINE char *place_digits(char *p, char c0, uint64_t c, int nd, int e, int digits,
                                        int first)
{
    if (e < -4 || e >= digits) { /* d[.ddd]e±XX */
        p[0] = c0;
        p[1] = '.';
        put8(p + 2, first ? c : c >> 8);
        p += nd > 1 ? nd + 1 : 1;
        const int x = e < 0 ? -e : e; /* |e| <= 28 here */
        p[0] = 'e';
        p[1] = e < 0 ? '-' : '+';
        p[2] = DIGIT_PAIRS[2 * x];
        p[3] = DIGIT_PAIRS[2 * x + 1];
        p += 4;
    } else if (e >= 0) { /* ddd[.ddd] */
        const int ip = e + 1;
        p[0] = c0;
        put8(p + first, c);
        if (nd > ip) { /* then ip - first <= 7 */
            p[ip] = '.';
            put8(p + ip + 1, c >> (8 * (ip - first)));
            p += nd + 1;
        } else {
            p += ip;
        }
    } else { /* 0.000ddd */
        memcpy(p, "0.000000", 8);
        p[1 - e] = c0;
        put8(p + 1 - e + first, c);
        p += 1 - e + nd;
    }
    *p = '\0';
    return p;
}

static size_t fmt_exact(char *buf, char *p, double v, double a, uint64_t bits, int digits);

/**
 * gp_fmt_g of v, with p = buf or buf + 1 past its sign, a = |v| normal (bits
 * its representation), p digits (1..9); with exact = 0 n comes from doubles
 * where they decide it and fmt_exact does the rest, with exact = 1 from
 * round_exact. (Each rare path is a tail call, so the common one needs no
 * stack frame.)
 */
static ALWAYS_INLINE size_t fmt_normal(char *buf, char *p, double v, double a, uint64_t bits,
                                       int digits, int exact)
{
    const int q = (int)(bits >> 52) - 1075;
    int e = ((q + 52) * 78913) >> 18; /* floor(b log10 2); arithmetic shift */
    /* e <= 18: b <= 63, so a < 2^64 (q <= 11); k = p - 1 - e >= -19 */
    if ((unsigned)(e - (P10_MIN - 1)) > (unsigned)(18 - (P10_MIN - 1)))
        return slow_path(buf, v, digits);
    e += a >= P10[e + 1 - P10_MIN];
    const int k = digits - 1 - e;

    uint64_t n;
    if (!exact) {
        /* u = floor(a * 10^k * 2^21) in doubles, for -19 <= k <= 20: the
         * table's entry and the product are each rounded once, so the
         * product is within 2^-52 (1 + 2^-54) s 2^21 < 0.47 units of 2^-21
         * of the exact value (s = a * 10^k < 10^9). Unless u is one of the
         * two units next to n + 1/2 (n = u >> 21), the product lies at least
         * one unit from it, so no half-integer lies between the product and
         * the exact value: both round the same way, to (u + 2^20) >> 21. */
        if (k > 20)
            return fmt_exact(buf, p, v, a, bits, digits);
        const uint64_t u = (uint64_t)(int64_t)(a * S21[k + 19]); /* < 2^51 */
        if (((u - (HALF21 - 1)) & (2 * HALF21 - 1)) < 2)
            return fmt_exact(buf, p, v, a, bits, digits);
        n = (u + HALF21) >> 21;
    } else {
        if (k > 27)
            return slow_path(buf, v, digits);
        n = round_exact((bits & 0x000FFFFFFFFFFFFFULL) | 0x0010000000000000ULL, q, k);
        if (n == UINT64_MAX)
            return slow_path(buf, v, digits);
    }
    if (n == U10[digits]) { /* 9.9999996 -> 10.00000 */
        n = U10[digits - 1];
        e++;
    }

    /* the digits: [lead (p = 9)] then the 8 bytes of c, nd of them without
     * the trailing zeros */
    const int first = digits > 8; /* p = 9: the first digit apart */
    const uint64_t lead = first ? n / 100000000 : 0;
    const uint64_t w = digits8(first ? n - lead * 100000000 : n * U10[8 - digits]);
    const uint64_t c = w | 0x3030303030303030ULL;
    const char c0 = first ? (char)('0' + lead) : (char)(unsigned char)c;
    const int nd = first ? (w ? 9 - (clz64(w) >> 3) : 1) : 8 - (clz64(w) >> 3);

    p = place_digits(p, c0, c, nd, e, digits, first);
    return (size_t)(p - buf);
}

/** fmt_normal with n decided on the exact value (out of line: rare). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static size_t fmt_exact(char *buf, char *p, double v, double a, uint64_t bits, int digits)
{
    return fmt_normal(buf, p, v, a, bits, digits, 1);
}

size_t gp_fmt_g(char *buf, double v, int digits)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    char *p = buf;
    double a = v;
    if (bits >> 63) {
        *p = '-';
        p++;
        bits &= ~(1ULL << 63);
        a = -v;
    }
    if ((bits >> 52) - 1 >= 0x7fe) { /* zero, subnormal, infinite, NaN */
        if (bits >> 52 == 0x7ff) {
            buf[0] = '\0';
            return 0;
        }
        if (bits == 0) {
            p[0] = '0';
            p[1] = '\0';
            return (size_t)(p + 1 - buf);
        }
        return slow_path(buf, v, digits);
    }
    if (digits == 7) /* the series' precision: its constants folded in */
        return fmt_normal(buf, p, v, a, bits, 7, 0);
    return fmt_normal(buf, p, v, a, bits, digits < 1 ? 1 : digits > 9 ? 9 : digits, 0);
}

/* ---- gp_fmt_g_list: the series of a response, four numbers at a time ----
 *
 * Where the CPU has AVX2 (asked per call: __builtin_cpu_supports), the
 * common case is decided for four numbers at once by the same steps as
 * fmt_normal's double path (the file's comment, 1.-2. and "Digits"), lane
 * for lane the same operations on the same values: the exponent estimate
 * floor(b * 78913 / 2^18), the comparison with the tabled 10^(e+1), the
 * product with the tabled 10^k * 2^21 (an IEEE multiplication, as the
 * scalar mulsd), its floor (the scalar's truncation, the product being
 * positive), the tie window, n = (u + 2^20) >> 21 and the digit word (the
 * scalar digits8 works in 32- and 16-bit lanes of one 64-bit word; here
 * each of those lanes is a vector lane). The tables are read by permutes of
 * four registers, 16 entries each (the window the common case needs). A
 * lane is handed to gp_fmt_g itself when it is not that common case: not a
 * normal double, a decimal exponent outside -4..6 (so only the two fixed
 * forms are placed here), u in the tie window, or n rounding up to 10^7.
 * So every byte is the one gp_fmt_g writes (tests/api/test_numfmt.c
 * compares the two on random and edge arrays, besides comparing gp_fmt_g
 * with snprintf). */

static size_t list_scalar(char *buf, const double *v, size_t n, int digits)
{
    char *p = buf;
    *p = '\0';
    for (size_t i = 0; i < n; i++) {
        const size_t len = gp_fmt_g(p, v[i], digits);
        if (len == 0) { /* NaN or infinite */
            buf[0] = '\0';
            return 0;
        }
        p += len;
        *p++ = ',';
    }
    if (n > 0)
        *--p = '\0';
    return (size_t)(p - buf);
}

#if defined(__GNUC__) && defined(__x86_64__) && !defined(GP_NUMFMT_NO_SIMD)
#include <immintrin.h>
#define GP_NUMFMT_AVX2 1

/** t[idx] for 64-bit lanes idx in 0..15, t the 16 doubles in r0..r3. */
__attribute__((target("avx2"))) static inline __m256d lookup16(__m256d r0, __m256d r1,
                                                               __m256d r2, __m256d r3,
                                                               __m256i idx)
{
    /* within a register: the 32-bit halves 2 (idx & 3) and 2 (idx & 3) + 1 */
    const __m256i t2 = _mm256_slli_epi64(_mm256_and_si256(idx, _mm256_set1_epi64x(3)), 1);
    const __m256i pidx =
        _mm256_or_si256(t2, _mm256_slli_epi64(_mm256_add_epi64(t2, _mm256_set1_epi64x(1)), 32));
    const __m256d p0 = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(r0), pidx));
    const __m256d p1 = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(r1), pidx));
    const __m256d p2 = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(r2), pidx));
    const __m256d p3 = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(r3), pidx));
    /* which register: bits 2 and 3 of idx, moved to the sign bit */
    const __m256d m2 = _mm256_castsi256_pd(_mm256_slli_epi64(idx, 61));
    const __m256d m3 = _mm256_castsi256_pd(_mm256_slli_epi64(idx, 60));
    return _mm256_blendv_pd(_mm256_blendv_pd(p0, p1, m2), _mm256_blendv_pd(p2, p3, m2), m3);
}

/** x clamped to lo..hi, 64-bit lanes. */
__attribute__((target("avx2"))) static inline __m256i clamp64(__m256i x, long long lo, long long hi)
{
    const __m256i l = _mm256_set1_epi64x(lo), h = _mm256_set1_epi64x(hi);
    x = _mm256_blendv_epi8(x, l, _mm256_cmpgt_epi64(l, x));
    return _mm256_blendv_epi8(x, h, _mm256_cmpgt_epi64(x, h));
}

/* The byte shuffles of the two fixed forms for e = -4..6 (index e + 4), on a
 * source of the 8 digit bytes (0..7), '.' (8) and '0' (9); 0x80 writes 0.
 * e >= 0: ip = e + 1 digits, '.', the other 8 - ip; e < 0: "0.", -e - 1
 * zeros, the 8 digits (place_digits' "ddd[.ddd]" and "0.000ddd"); the
 * tests compare every exponent's bytes with gp_fmt_g's. */
static const unsigned char FIXED_FORM[11][16] __attribute__((aligned(16))) = {
    {0x09, 0x08, 0x09, 0x09, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80}, /* e = -4 */
    {0x09, 0x08, 0x09, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80}, /* e = -3 */
    {0x09, 0x08, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = -2 */
    {0x09, 0x08, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = -1 */
    {0x00, 0x08, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = 0 */
    {0x00, 0x01, 0x08, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = 1 */
    {0x00, 0x01, 0x02, 0x08, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = 2 */
    {0x00, 0x01, 0x02, 0x03, 0x08, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = 3 */
    {0x00, 0x01, 0x02, 0x03, 0x04, 0x08, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = 4 */
    {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x08, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = 5 */
    {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80}, /* e = 6 */
};

__attribute__((target("avx2"))) static size_t list_avx2(char *buf, const double *v, size_t n)
{
    /* P10[j] for j = -6..9 (the index j + 6), S21 for k = -1..11 (k + 1) */
    const double *p10 = P10 + (-6 - P10_MIN), *s21 = S21 + (-1 + 19);
    const __m256d pa = _mm256_loadu_pd(p10), pb = _mm256_loadu_pd(p10 + 4),
                  pc = _mm256_loadu_pd(p10 + 8), pd = _mm256_loadu_pd(p10 + 12);
    const __m256d sa = _mm256_loadu_pd(s21), sb = _mm256_loadu_pd(s21 + 4),
                  sc = _mm256_loadu_pd(s21 + 8), sdd = _mm256_loadu_pd(s21 + 12);
    const __m256i abs_mask = _mm256_set1_epi64x(0x7fffffffffffffffLL);
    const __m256d two52 = _mm256_set1_pd(0x1p52);
    const __m256i half_m1 = _mm256_set1_epi64x((long long)(HALF21 - 1));
    const __m256i win = _mm256_set1_epi64x((long long)(2 * HALF21 - 1));
    const __m256i two = _mm256_set1_epi64x(2), half = _mm256_set1_epi64x((long long)HALF21);
    const __m256i ten7 = _mm256_set1_epi64x(10000000);
    const __m256i m10 = _mm256_set1_epi64x(10), m1e4 = _mm256_set1_epi64x(10000);
    const __m256i mdiv4 = _mm256_set1_epi64x(109951163);
    const __m256i m5243 = _mm256_set1_epi32(5243), m100 = _mm256_set1_epi32(100);
    const __m256i mask7f = _mm256_set1_epi32(0x7f);
    const __m256i m103 = _mm256_set1_epi16(103), m10w = _mm256_set1_epi16(10);
    const __m256i maskf = _mm256_set1_epi16(0x000f);
    const __m128i dot_zero = _mm_setr_epi8(0, 0, 0, 0, 0, 0, 0, 0, '.', '0', 0, 0, 0, 0, 0, 0);

    char *p = buf;
    *p = '\0';
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        const __m256d x = _mm256_loadu_pd(v + i);
        const __m256i abits = _mm256_and_si256(_mm256_castpd_si256(x), abs_mask);
        const __m256d a = _mm256_castsi256_pd(abits);
        /* b = q + 52, clamped to -20..27: every common-case lane (1e-4 <=
         * a < 1e7, b in -14..23) keeps its own; the others end with e
         * outside -4..6 and are flagged (a below 2^-19: e <= -6; from 2^27:
         * e >= 8; zero, subnormal, infinite and NaN among them) */
        const __m256i b = clamp64(_mm256_sub_epi64(_mm256_srli_epi64(abits, 52),
                                                   _mm256_set1_epi64x(1023)), -20, 27);
        /* e0 = floor(b * 78913 / 2^18), the signed shift as an unsigned one
         * of b * 78913 + 2^24 (positive: |b * 78913| < 2^22) */
        const __m256i e0 = _mm256_sub_epi64(
            _mm256_srli_epi64(_mm256_add_epi64(_mm256_mul_epi32(b, _mm256_set1_epi64x(78913)),
                                               _mm256_set1_epi64x(1LL << 24)), 18),
            _mm256_set1_epi64x(64)); /* -7..8 */
        const __m256d t10 = lookup16(pa, pb, pc, pd, _mm256_add_epi64(e0, _mm256_set1_epi64x(7)));
        /* e += a >= 10^(e+1): the comparison's mask is -1 */
        const __m256i e =
            _mm256_sub_epi64(e0, _mm256_castpd_si256(_mm256_cmp_pd(a, t10, _CMP_GE_OQ)));
        /* the fixed forms only: -4 <= e <= 6 */
        __m256i flag = _mm256_or_si256(_mm256_cmpgt_epi64(e, _mm256_set1_epi64x(6)),
                                       _mm256_cmpgt_epi64(_mm256_set1_epi64x(-4), e));
        /* k = 6 - e, from e clamped to -5..7 for the read (flagged lanes) */
        const __m256i kidx = _mm256_sub_epi64(_mm256_set1_epi64x(7), clamp64(e, -5, 7));
        const __m256d s = lookup16(sa, sb, sc, sdd, kidx);
        /* u = floor(a 10^k 2^21) < 2^45 on the common lanes: exact in the
         * mantissa of u + 2^52 */
        const __m256d prod = _mm256_floor_pd(_mm256_mul_pd(a, s));
        const __m256i u = _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(prod, two52)),
                                           _mm256_castpd_si256(two52));
        const __m256i t = _mm256_and_si256(_mm256_sub_epi64(u, half_m1), win);
        flag = _mm256_or_si256(flag, _mm256_cmpgt_epi64(two, t)); /* the tie window */
        const __m256i nn = _mm256_srli_epi64(_mm256_add_epi64(u, half), 21);
        flag = _mm256_or_si256(flag, _mm256_cmpeq_epi64(nn, ten7)); /* 9.9999996 */
        /* the 8 digits of nn * 10 (digits8, lane by lane) */
        const __m256i m = _mm256_mul_epu32(nn, m10);
        const __m256i hi = _mm256_srli_epi64(_mm256_mul_epu32(m, mdiv4), 40);
        const __m256i lo = _mm256_sub_epi64(m, _mm256_mul_epu32(hi, m1e4));
        const __m256i w4 = _mm256_or_si256(hi, _mm256_slli_epi64(lo, 32));
        const __m256i q4 =
            _mm256_and_si256(_mm256_srli_epi32(_mm256_mullo_epi32(w4, m5243), 19), mask7f);
        const __m256i w2 = _mm256_or_si256(
            q4, _mm256_slli_epi32(_mm256_sub_epi32(w4, _mm256_mullo_epi32(q4, m100)), 16));
        const __m256i q2 =
            _mm256_and_si256(_mm256_srli_epi16(_mm256_mullo_epi16(w2, m103), 10), maskf);
        const __m256i w = _mm256_or_si256(
            q2, _mm256_slli_epi16(_mm256_sub_epi16(w2, _mm256_mullo_epi16(q2, m10w)), 8));

        uint64_t wd[4];
        int64_t ed[4];
        _mm256_storeu_si256((__m256i *)(void *)wd, w);
        _mm256_storeu_si256((__m256i *)(void *)ed, e);
        const int flags = _mm256_movemask_pd(_mm256_castsi256_pd(flag));
        const int signs = _mm256_movemask_pd(x);
        for (int j = 0; j < 4; j++) {
            if (flags >> j & 1) {
                const size_t len = gp_fmt_g(p, v[i + (size_t)j], 7);
                if (len == 0) {
                    buf[0] = '\0';
                    return 0;
                }
                p += len;
            } else {
                /* place_digits' two fixed forms by one byte shuffle: the
                 * digit bytes, '.' and '0' in, the form of e out, 16 bytes
                 * stored (those past the number are scratch), then the
                 * length place_digits would give */
                *p = '-';
                p += signs >> j & 1;
                const int ej = (int)ed[j], nd = 8 - (clz64(wd[j]) >> 3), ip = ej + 1;
                const __m128i src = _mm_or_si128(
                    _mm_cvtsi64_si128((long long)(wd[j] | 0x3030303030303030ULL)), dot_zero);
                _mm_storeu_si128((__m128i *)(void *)p,
                                 _mm_shuffle_epi8(src, _mm_load_si128((const __m128i *)(const void *)FIXED_FORM[ej + 4])));
                p += ej >= 0 ? (nd > ip ? nd + 1 : ip) : 1 - ej + nd;
            }
            *p++ = ',';
        }
    }
    if (i == n) { /* the last comma out */
        if (n > 0)
            *--p = '\0';
        return (size_t)(p - buf);
    }
    const size_t len = list_scalar(p, v + i, n - i, 7); /* the last n mod 4 */
    if (len == 0) {
        buf[0] = '\0';
        return 0;
    }
    return (size_t)(p + len - buf);
}
#endif

int gp_fmt_g_list_vectorised(int digits)
{
#ifdef GP_NUMFMT_AVX2
    return digits == 7 && __builtin_cpu_supports("avx2");
#else
    (void)digits;
    return 0;
#endif
}

size_t gp_fmt_g_list(char *buf, const double *v, size_t n, int digits)
{
#ifdef GP_NUMFMT_AVX2
    if (gp_fmt_g_list_vectorised(digits))
        return list_avx2(buf, v, n);
#endif
    return list_scalar(buf, v, n, digits);
}
