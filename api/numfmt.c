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
 * The common case, a number typed with at most 9 digits between 1e-4 and
 * 1e9, is answered by gp_fmt_g at 9 digits and an exact read-back in one
 * division, with the same bytes (the proof is at gp_fmt_shortest).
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

/**
 * gp_fmt_shortest's fast path: the bytes the loop below writes, or 0 when
 * it cannot tell (the loop then runs as before). For v = 0 and -0 those are
 * "0" and "-0" ("%.15g" reads back bit for bit), which gp_fmt_g writes.
 *
 * Otherwise (v normal, as 1e-4 <= |v| < 1e9 is) let s be gp_fmt_g(v, 9),
 * exactly "%.9g": D, v correctly rounded to 9 significant digits, in the
 * fixed form ([-]ddd[.ddd], [-]0.000ddd) unless its decimal exponent X is
 * below -4 or at least 9. The path takes s only if it is in the fixed form
 * and D reads back as v; then "%.15g" of v is s, byte for byte, and as
 * strtod reads it back the loop stops there and writes s:
 * - v normal, so the loop starts at 15 digits.
 * - D reads back as v: v is the double nearest D, so |v - D| is at most
 *   half the gap to v's neighbour on D's side, 2^(E-53) for 2^E <= |v| <
 *   2^(E+1), hence |v - D| <= 2^-53 |v|.
 * - With 10^e <= |v| < 10^(e+1), "%.15g" rounds v to the nearest multiple
 *   of 10^(e-14) (10^(e+1) included, if it carries). D is one (a multiple
 *   of 10^(e-8), 10^(e+1) when it carried), and |v - D| <= 2^-53 |v| <
 *   2^-53 10^(e+1) < 1.12 10^(e-15), less than half that quantum, 5
 *   10^(e-15): D is the 15-digit value too, with no tie to break.
 * - Both print D, so X is the same; s fixed means -4 <= X <= 8, so "%.15g"
 *   (fixed for -4 <= X < 15) is fixed too, and the fixed forms of one value
 *   with trailing zeros (and a bare '.') removed are the same text, sign
 *   first. The magnitude test is only a filter: near 1e9 D can carry to
 *   10^9 ("1e+09"), which is not the fixed form, and is refused as such.
 * - Radix: gp_fmt_g writes '.' whatever the locale, which is the byte
 *   copy_radix_dot turns the locale's radix into.
 * The read-back is exact without strtod: s fixed is m / 10^f with m its
 *   digits as an integer (m < 10^9 < 2^53) and f < 23 digits after the
 *   point, both exact doubles, so the IEEE division m / 10^f is the double
 *   nearest that value (ties to even), which is what strtod returns, under
 *   the same rounding mode. That needs FLT_EVAL_METHOD == 0 (no wider
 *   intermediate rounded twice); elsewhere the path is left out.
 */
static size_t shortest_fast(char *buf, double v)
{
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
    const double a = fabs(v);
    if (!(v == 0.0 || (a >= 1e-4 && a < 1e9)))
        return 0;
    char tmp[GP_FMT_G_MAX];
    const size_t n = gp_fmt_g(tmp, v, 9);
    if (v != 0.0) {
        uint64_t m = 0;
        int f = 0, point = 0;
        for (const char *p = tmp + (tmp[0] == '-'); *p != '\0'; p++) {
            if (*p == '.' && !point) {
                point = 1;
            } else if (*p >= '0' && *p <= '9') {
                m = m * 10 + (uint64_t)(*p - '0');
                f += point;
            } else {
                return 0; /* "e": not the fixed form */
            }
        }
        /* m < 10^9 and f <= 12 in the fixed form of 9 digits; checked,
         * as the exactness rests on them */
        if (m >> 53 != 0 || f > 22 || (double)m / P10[f - P10_MIN] != a)
            return 0;
    }
    memcpy(buf, tmp, n + 1); /* buf after the NUL untouched, as before */
    return n;
#else
    (void)buf;
    (void)v;
    return 0;
#endif
}

size_t gp_fmt_shortest(char *buf, double v)
{
    const size_t fast = shortest_fast(buf, v);
    if (fast != 0)
        return fast;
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

/* The byte shuffles of the two fixed forms (place_digits' "ddd[.ddd]" and
 * "0.000ddd"): rows (e + 4) + 11 * (v < 0) for e = -4..6, on a source of
 * the 8 digit bytes (0..7), '.' (8), '0' (9), '-' (10), ',' (11); 0x80
 * writes 0. e >= 0: ip = e + 1 digits, '.', the other 8 - ip; e < 0: "0.",
 * -e - 1 zeros, the 8 digits; byte 15 the comma. list_avx2 uses the first
 * eleven rows (its sign and comma written apart; its source has 0 at byte
 * 11, and the bytes past a number are scratch), list_avx512 all of them.
 * The tests compare every row's bytes with gp_fmt_g's. */
static const unsigned char FIXED_FORM[22][16] __attribute__((aligned(16))) = {
    {0x09, 0x08, 0x09, 0x09, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x0b}, /* e = -4 */
    {0x09, 0x08, 0x09, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x0b}, /* e = -3 */
    {0x09, 0x08, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = -2 */
    {0x09, 0x08, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = -1 */
    {0x00, 0x08, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 0 */
    {0x00, 0x01, 0x08, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 1 */
    {0x00, 0x01, 0x02, 0x08, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 2 */
    {0x00, 0x01, 0x02, 0x03, 0x08, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 3 */
    {0x00, 0x01, 0x02, 0x03, 0x04, 0x08, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 4 */
    {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x08, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 5 */
    {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 6 */
    {0x0a, 0x09, 0x08, 0x09, 0x09, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x0b}, /* e = -4, '-' */
    {0x0a, 0x09, 0x08, 0x09, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x0b}, /* e = -3, '-' */
    {0x0a, 0x09, 0x08, 0x09, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x0b}, /* e = -2, '-' */
    {0x0a, 0x09, 0x08, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = -1, '-' */
    {0x0a, 0x00, 0x08, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 0, '-' */
    {0x0a, 0x00, 0x01, 0x08, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 1, '-' */
    {0x0a, 0x00, 0x01, 0x02, 0x08, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 2, '-' */
    {0x0a, 0x00, 0x01, 0x02, 0x03, 0x08, 0x04, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 3, '-' */
    {0x0a, 0x00, 0x01, 0x02, 0x03, 0x04, 0x08, 0x05, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 4, '-' */
    {0x0a, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x08, 0x06, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 5, '-' */
    {0x0a, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x07, 0x80, 0x80, 0x80, 0x80, 0x80, 0x0b}, /* e = 6, '-' */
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

/* ---- AVX-512: eight numbers per iteration, placed without a lane loop ----
 *
 * The same decisions as list_avx2 (and so as fmt_normal's double path),
 * lane for lane, on eight lanes: native 64-bit compares into masks, the
 * tables read by two-register permutes (vpermt2pd, 16 entries), the floor
 * and truncation as one conversion (vcvttpd2qq of the positive product: the
 * scalar's (int64_t) cast). Zero and -0.0 (a quarter of the GRF samples of
 * a swing phase) are placed here too, as "0" and "-0" (gp_fmt_g's bytes):
 * digit word 0, e = 0. Each number is then built in its own 16-byte slot by
 * one vpshufb per four numbers, from a control row picked by e and the sign
 * (FIXED_FORM: '-' first when negative, the form of e, the comma at byte 15);
 * its length (sign + form of e + digits without trailing zeros, those from
 * vplzcntq of the digit word) gives the slot's byte mask, bytes [0, len) and
 * byte 15; vpcompressb (register form: its memory form is slow on Zen 4)
 * joins four slots, one 64-byte store writes them, the pointer advances by
 * the mask's popcount. A group of four with a lane to hand to gp_fmt_g
 * (not a normal double or zero, decimal exponent outside -4..6, near a tie,
 * rounding to 10^7) is written slot by slot instead. The last n mod 8 numbers
 * come in by a masked load (the missing lanes read as +0.0, masked out of
 * the byte masks) and go out by a masked store.
 *
 * Stores stay inside n * (GP_FMT_G_MAX + 1) + 1 bytes: every number with its
 * comma takes at most GP_FMT_G_MAX bytes, so with i numbers written p <= buf
 * + 32 i; a full group's stores end by p + 60 + 64 <= buf + 32 i + 124, and
 * slot by slot by buf + 32 (i + 7) + 32, both within 33 (i + 8) + 1; the last
 * group's masked store writes only its own bytes, its slot-by-slot route ends
 * by buf + 32 (i + j) + 32 for lane j < n - i. */

#define AVX512_TARGET "avx512f,avx512bw,avx512dq,avx512cd,avx512vbmi2,popcnt"


/** The slot-by-slot route for four slots (lanes lo..lo+3 of the eight,
 *  cnt_lanes of them live) with a lane in fl to hand to gp_fmt_g: out of
 *  line and cold, so that the common path's loop keeps its constants in
 *  registers (a call clobbers every vector register). */
__attribute__((noinline, cold)) static char *put4_slow(char *p, const double *v,
                                                       const unsigned char *slots,
                                                       const int64_t *len, unsigned fl, int lo,
                                                       int cnt_lanes)
{
    for (int j = 0; j < cnt_lanes; j++) {
        if (fl >> (lo + j) & 1) {
            const size_t l = gp_fmt_g(p, v[lo + j], 7);
            if (l == 0)
                return NULL;
            p += l;
        } else {
            memcpy(p, slots + 16 * j, 16);
            p += len[lo + j];
        }
        *p++ = ',';
    }
    return p;
}

/** Four slots (lanes lo..lo+3 of the eight) written at p, the comma after
 *  each; returns the new end, NULL if a lane is NaN or infinite. */
__attribute__((target(AVX512_TARGET)))
static ALWAYS_INLINE char *put4_avx512(char *p, const double *v, __m512i src, const int64_t *row,
                                       __m512i lens, uint64_t km, unsigned fl, int lo,
                                       int cnt_lanes, int last)
{
    const unsigned char *f0 = FIXED_FORM[row[lo]], *f1 = FIXED_FORM[row[lo + 1]],
                        *f2 = FIXED_FORM[row[lo + 2]], *f3 = FIXED_FORM[row[lo + 3]];
    __m512i ctrl = _mm512_castsi128_si512(_mm_load_si128((const __m128i *)(const void *)f0));
    ctrl = _mm512_inserti32x4(ctrl, _mm_load_si128((const __m128i *)(const void *)f1), 1);
    ctrl = _mm512_inserti32x4(ctrl, _mm_load_si128((const __m128i *)(const void *)f2), 2);
    ctrl = _mm512_inserti32x4(ctrl, _mm_load_si128((const __m128i *)(const void *)f3), 3);
    const __m512i slots = _mm512_shuffle_epi8(src, ctrl);
    if (__builtin_expect(fl != 0, 0)) {
        unsigned char tmp[64] __attribute__((aligned(64)));
        int64_t len[8];
        _mm512_store_si512((void *)tmp, slots);
        _mm512_storeu_si512((void *)len, lens);
        return put4_slow(p, v, tmp, len, fl, lo, cnt_lanes);
    }
    const __m512i joined = _mm512_maskz_compress_epi8(_cvtu64_mask64(km), slots);
    const int cnt = __builtin_popcountll(km);
    if (last)
        _mm512_mask_storeu_epi8(p, _cvtu64_mask64((1ULL << cnt) - 1), joined);
    else
        _mm512_storeu_si512((void *)p, joined);
    return p + cnt;
}

/** Up to eight numbers v[0..cnt) (cnt < 8 only for the last group). */
__attribute__((target(AVX512_TARGET)))
static ALWAYS_INLINE char *group8_avx512(char *p, const double *v, int cnt, int last)
{
    /* P10[j] for j = -6..9 (the index j + 6), S21 for k = -1..14 (k + 1) */
    const double *p10 = P10 + (-6 - P10_MIN), *s21 = S21 + (-1 + 19);
    const __mmask8 live = (__mmask8)((1u << cnt) - 1);
    const __m512d x = last ? _mm512_maskz_loadu_pd(live, v) : _mm512_loadu_pd(v);
    const __m512i bits = _mm512_castpd_si512(x);
    const __m512i abits = _mm512_and_si512(bits, _mm512_set1_epi64(0x7fffffffffffffffLL));
    const __m512d a = _mm512_castsi512_pd(abits);
    const __mmask8 zero = _mm512_testn_epi64_mask(abits, abits);
    /* b = q + 52 clamped to -20..27, e0 = floor(b * 78913 / 2^18) (as list_avx2) */
    const __m512i b = _mm512_min_epi64(
        _mm512_max_epi64(_mm512_sub_epi64(_mm512_srli_epi64(abits, 52), _mm512_set1_epi64(1023)),
                         _mm512_set1_epi64(-20)),
        _mm512_set1_epi64(27));
    const __m512i e0 = _mm512_srai_epi64(_mm512_mul_epi32(b, _mm512_set1_epi64(78913)), 18);
    const __m512d t10 = _mm512_permutex2var_pd(_mm512_loadu_pd(p10),
                                               _mm512_add_epi64(e0, _mm512_set1_epi64(7)),
                                               _mm512_loadu_pd(p10 + 8));
    /* e += a >= 10^(e+1) */
    __m512i e = _mm512_mask_add_epi64(e0, _mm512_cmp_pd_mask(a, t10, _CMP_GE_OQ), e0,
                                      _mm512_set1_epi64(1));
    __mmask8 flag = _mm512_cmpgt_epi64_mask(e, _mm512_set1_epi64(6)) |
                    _mm512_cmplt_epi64_mask(e, _mm512_set1_epi64(-4));
    /* k = 6 - e, e clamped to -5..7 for the read */
    const __m512i kidx = _mm512_sub_epi64(
        _mm512_set1_epi64(7),
        _mm512_min_epi64(_mm512_max_epi64(e, _mm512_set1_epi64(-5)), _mm512_set1_epi64(7)));
    const __m512d s = _mm512_permutex2var_pd(_mm512_loadu_pd(s21), kidx, _mm512_loadu_pd(s21 + 8));
    /* u = (int64) (a 10^k 2^21), < 2^45 on the common lanes */
    const __m512i u = _mm512_cvttpd_epi64(_mm512_mul_pd(a, s));
    const __m512i t = _mm512_and_si512(_mm512_sub_epi64(u, _mm512_set1_epi64((long long)(HALF21 - 1))),
                                       _mm512_set1_epi64((long long)(2 * HALF21 - 1)));
    flag |= _mm512_cmplt_epu64_mask(t, _mm512_set1_epi64(2)); /* the tie window */
    __m512i nn = _mm512_srli_epi64(_mm512_add_epi64(u, _mm512_set1_epi64((long long)HALF21)), 21);
    flag |= _mm512_cmpeq_epi64_mask(nn, _mm512_set1_epi64(10000000)); /* 9.9999996 */
    /* zero: digit word 0, e = 0 ("0", "-0"), never flagged */
    flag &= (__mmask8)~zero;
    nn = _mm512_maskz_mov_epi64((__mmask8)~zero, nn);
    e = _mm512_maskz_mov_epi64((__mmask8)~zero, e);
    if (last)
        flag &= live;
    /* the 8 digits of nn * 10 (digits8, lane by lane) */
    const __m512i m = _mm512_mul_epu32(nn, _mm512_set1_epi64(10));
    const __m512i hi = _mm512_srli_epi64(_mm512_mul_epu32(m, _mm512_set1_epi64(109951163)), 40);
    const __m512i lo = _mm512_sub_epi64(m, _mm512_mul_epu32(hi, _mm512_set1_epi64(10000)));
    const __m512i w4 = _mm512_or_si512(hi, _mm512_slli_epi64(lo, 32));
    const __m512i q4 = _mm512_and_si512(
        _mm512_srli_epi32(_mm512_mullo_epi32(w4, _mm512_set1_epi32(5243)), 19),
        _mm512_set1_epi32(0x7f));
    const __m512i w2 = _mm512_or_si512(
        q4, _mm512_slli_epi32(_mm512_sub_epi32(w4, _mm512_mullo_epi32(q4, _mm512_set1_epi32(100))),
                              16));
    const __m512i q2 = _mm512_and_si512(
        _mm512_srli_epi16(_mm512_mullo_epi16(w2, _mm512_set1_epi16(103)), 10),
        _mm512_set1_epi16(0x000f));
    const __m512i w = _mm512_or_si512(
        q2, _mm512_slli_epi16(_mm512_sub_epi16(w2, _mm512_mullo_epi16(q2, _mm512_set1_epi16(10))),
                              8));
    /* length: sign + (e >= 0: nd > e + 1 ? nd + 1 : e + 1; e < 0: 1 - e + nd),
     * nd = 8 - (leading zero bits of w) / 8 (0 for zero) */
    const __m512i nd = _mm512_sub_epi64(_mm512_set1_epi64(8),
                                        _mm512_srli_epi64(_mm512_lzcnt_epi64(w), 3));
    const __m512i ip = _mm512_add_epi64(e, _mm512_set1_epi64(1));
    const __m512i sign = _mm512_srli_epi64(bits, 63);
    __m512i len = _mm512_mask_add_epi64(ip, _mm512_cmpgt_epi64_mask(nd, ip), nd,
                                        _mm512_set1_epi64(1));
    len = _mm512_mask_add_epi64(len, _mm512_cmplt_epi64_mask(e, _mm512_setzero_si512()),
                                _mm512_sub_epi64(_mm512_set1_epi64(1), e), nd);
    len = _mm512_add_epi64(len, sign);
    /* the control rows (e + 4) + 11 sign, e clamped for flagged lanes */
    int64_t row[8];
    _mm512_storeu_si512((void *)row,
                        _mm512_add_epi64(_mm512_mullo_epi64(sign, _mm512_set1_epi64(11)),
                                         _mm512_min_epi64(_mm512_max_epi64(
                                             _mm512_add_epi64(e, _mm512_set1_epi64(4)),
                                             _mm512_setzero_si512()), _mm512_set1_epi64(10))));
    /* each 16-byte slot's source: its digit bytes, then '.', '0', '-', ',' */
    const __m512i wc = _mm512_or_si512(w, _mm512_set1_epi8('0'));
    const __m512i tail = _mm512_set1_epi64((long long)('.' | '0' << 8 | '-' << 16 | ',' << 24));
    const __m512i src0 = _mm512_permutex2var_epi64(wc, _mm512_setr_epi64(0, 8, 1, 8, 2, 8, 3, 8), tail);
    const __m512i src1 = _mm512_permutex2var_epi64(wc, _mm512_setr_epi64(4, 8, 5, 8, 6, 8, 7, 8), tail);
    /* the byte mask of each slot: [0, len) and the comma at 15; 16 bits a
     * lane, so lanes 0..3 are the low 64 bits, 4..7 the high */
    const __m512i one = _mm512_set1_epi64(1);
    const __m512i m16 = _mm512_maskz_or_epi64(
        live, _mm512_sub_epi64(_mm512_sllv_epi64(one, len), one), _mm512_set1_epi64(0x8000));
    const __m128i w16 = _mm512_cvtepi64_epi16(m16);
    const unsigned fl = flag;
    p = put4_avx512(p, v, src0, row, len, (uint64_t)_mm_cvtsi128_si64(w16), fl & 0x0F, 0,
                    cnt < 4 ? cnt : 4, last);
    if (p == NULL || cnt <= 4)
        return p;
    return put4_avx512(p, v, src1, row, len, (uint64_t)_mm_extract_epi64(w16, 1), fl & 0xF0, 4,
                       cnt - 4, last);
}

__attribute__((target(AVX512_TARGET)))
static size_t list_avx512(char *buf, const double *v, size_t n)
{
    char *p = buf;
    *p = '\0';
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        p = group8_avx512(p, v + i, 8, 0);
        if (p == NULL) {
            buf[0] = '\0';
            return 0;
        }
    }
    if (i < n) {
        p = group8_avx512(p, v + i, (int)(n - i), 1);
        if (p == NULL) {
            buf[0] = '\0';
            return 0;
        }
    }
    if (n == 0)
        return 0;
    *--p = '\0'; /* the last comma out */
    return (size_t)(p - buf);
}
#endif

/* ---- which path: the widest the CPU runs, at 7 digits ----
 *
 * GP_NUMFMT_PATH_* and the two entry points below (gp_numfmt.h) let the
 * tests run every path the CPU has against gp_fmt_g, whatever the dispatch
 * picks. Under valgrind, whose CPUID hides AVX-512, the dispatch picks AVX2. */

/** 1 if this CPU runs `path` (GP_NUMFMT_PATH_*), 0 if not. */
int gp_fmt_g_list_path_supported(int path)
{
    switch (path) {
    case GP_NUMFMT_PATH_SCALAR: return 1;
#ifdef GP_NUMFMT_AVX2
    case GP_NUMFMT_PATH_AVX2: return __builtin_cpu_supports("avx2");
    case GP_NUMFMT_PATH_AVX512:
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
               __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512cd") &&
               __builtin_cpu_supports("avx512vbmi2") && __builtin_cpu_supports("popcnt");
#endif
    default: return 0;
    }
}

/** gp_fmt_g_list by the given path (one the CPU runs: the caller asks
 *  gp_fmt_g_list_path_supported first); the vector paths at 7 digits only,
 *  other precisions take the scalar loop as gp_fmt_g_list does. */
size_t gp_fmt_g_list_path(char *buf, const double *v, size_t n, int digits, int path)
{
#ifdef GP_NUMFMT_AVX2
    if (digits == 7 && path == GP_NUMFMT_PATH_AVX512)
        return list_avx512(buf, v, n);
    if (digits == 7 && path == GP_NUMFMT_PATH_AVX2)
        return list_avx2(buf, v, n);
#else
    (void)path;
#endif
    return list_scalar(buf, v, n, digits);
}

/** The path gp_fmt_g_list takes at this precision on this CPU. */
static int list_path(int digits)
{
    if (digits != 7)
        return GP_NUMFMT_PATH_SCALAR;
    if (gp_fmt_g_list_path_supported(GP_NUMFMT_PATH_AVX512))
        return GP_NUMFMT_PATH_AVX512;
    if (gp_fmt_g_list_path_supported(GP_NUMFMT_PATH_AVX2))
        return GP_NUMFMT_PATH_AVX2;
    return GP_NUMFMT_PATH_SCALAR;
}

int gp_fmt_g_list_vectorised(int digits)
{
    return list_path(digits) != GP_NUMFMT_PATH_SCALAR;
}

size_t gp_fmt_g_list(char *buf, const double *v, size_t n, int digits)
{
    return gp_fmt_g_list_path(buf, v, n, digits, list_path(digits));
}
