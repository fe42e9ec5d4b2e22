/**
 * @file gp_numfmt.h
 * @brief Fast, locale-independent "%.*g" for the series of a response,
 *        and the shortest round-trip form for the numbers it echoes.
 *
 * gp_fmt_g(buf, v, p) writes exactly the bytes snprintf(buf, n, "%.*g", p, v)
 * writes in the C locale under round-to-nearest (the correctly rounded
 * p-significant-digit value, trailing zeros removed, the exponent form for
 * exponents below -4 or at least p), for 1 <= p <= 9. From 1e-19 to 2^64
 * every digit is decided without printf: one multiplication by a tabled
 * power of ten where its proven error cannot cross a rounding boundary, else
 * exact integer arithmetic (ties to even); smaller, larger and subnormal
 * magnitudes take snprintf itself. So the output is identical to it
 * everywhere, whatever the process's locale (the decimal point is always
 * '.'). Bytes of buf after the NUL, within GP_FMT_G_MAX, may be overwritten.
 *
 * Thread-safe, no state. Non-finite values are not numbers in JSON: they
 * write nothing and return 0.
 */
#ifndef GP_NUMFMT_H
#define GP_NUMFMT_H

#include <stddef.h>

/** Bytes a buffer must offer gp_fmt_g (the longest output plus its NUL). */
#define GP_FMT_G_MAX 32

/**
 * Write v with `digits` significant digits (clamped to 1..9) and a NUL into
 * buf (at least GP_FMT_G_MAX bytes); return the length, 0 if v is NaN or
 * infinite (buf then holds "").
 */
size_t gp_fmt_g(char *buf, double v, int digits);

/**
 * Write v[0..n) as gp_fmt_g(.., digits) writes each, separated by ','
 * (nothing else), and a NUL into buf, which must offer at least
 * n * (GP_FMT_G_MAX + 1) + 1 bytes; return the length. A NaN or infinite
 * value anywhere: return 0 with buf "" (a JSON array cannot hold it); n = 0
 * also returns 0. The bytes are exactly those of n gp_fmt_g calls joined by
 * commas: at 7 digits on a CPU with AVX-512 (F, BW, DQ, CD, VBMI2) the
 * common case (zero, or a normal double with decimal exponent -4..6, not
 * near a rounding tie) is decided eight numbers at a time by the same
 * operations, on one with AVX2 four at a time (zero there by gp_fmt_g), the
 * rest by gp_fmt_g itself.
 */
size_t gp_fmt_g_list(char *buf, const double *v, size_t n, int digits);

/** 1 if gp_fmt_g_list takes the vectorised path for this precision on
 *  this CPU (for tests and benchmarks to say which path they measured). */
int gp_fmt_g_list_vectorised(int digits);

/** gp_fmt_g_list's ways through (for tests and benchmarks, which hold every
 *  path the CPU runs to gp_fmt_g, not only the one the dispatch picks). */
enum { GP_NUMFMT_PATH_SCALAR = 0, GP_NUMFMT_PATH_AVX2 = 1, GP_NUMFMT_PATH_AVX512 = 2 };

/** 1 if this CPU runs `path` (GP_NUMFMT_PATH_*), 0 if not. */
int gp_fmt_g_list_path_supported(int path);

/** gp_fmt_g_list by the given path, one the CPU runs (ask
 *  gp_fmt_g_list_path_supported first); the vector paths at 7 digits only,
 *  other precisions take the scalar loop as gp_fmt_g_list does. */
size_t gp_fmt_g_list_path(char *buf, const double *v, size_t n, int digits, int path);

/**
 * Write v in the shortest of "%.15g", "%.16g" and "%.17g" that strtod reads
 * back as exactly v (so 0.89 is "0.89", 0.1 + 0.2 is "0.30000000000000004";
 * 17 significant digits always read back), with '.' as the decimal point
 * whatever the locale, and a NUL, into buf (at least GP_FMT_G_MAX bytes);
 * return the length, 0 if v is NaN or infinite (buf then holds ""). For the
 * few numbers a response echoes (inputs, options), not the series.
 */
size_t gp_fmt_shortest(char *buf, double v);

#endif /* GP_NUMFMT_H */
