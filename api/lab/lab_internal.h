/**
 * @file lab_internal.h
 * @brief Helpers shared by the lab-data readers (api/lab/ only; not public).
 */
#ifndef GP_LAB_INTERNAL_H
#define GP_LAB_INTERNAL_H

#include <stddef.h>

#include <math.h>

#include "gp_lab.h"

/** A double NaN (NAN is a float, which -Wdouble-promotion flags). */
#define GP_LAB_NAN ((double)NAN)

/** Fill *err (if not NULL) and return st. Any of line/frame/offset may be 0/-1/-1. */
gp_status gp_lab__fail(gp_lab_error *err, gp_status st, long line, long frame,
                       long offset, const char *column, const char *parameter,
                       const char *fmt, ...) __attribute__((format(printf, 8, 9)));

/** malloc(n * size) with overflow and GP_LAB_MAX_VALUES-style checks; NULL on failure. */
void *gp_lab__alloc(size_t n, size_t size);
/** As gp_lab__alloc but zeroed. */
void *gp_lab__calloc(size_t n, size_t size);
/** Copy of s[0..n) with a NUL; NULL on allocation failure. */
char *gp_lab__strndup(const char *s, size_t n);
/** Copy of the string, truncated to fit dst[size]. */
void gp_lab__copy(char *dst, size_t size, const char *src);

/** Allocate an empty markers struct with its arrays (residual only if want_residual). */
gp_lab_markers *gp_lab__markers_new(size_t n_frames, size_t n_markers,
                                    int want_residual, int want_kind);
/** Allocate an empty forces struct with its plates' arrays. */
gp_lab_forces *gp_lab__forces_new(size_t n_samples, size_t n_plates);

/** Strict decimal number (also "NaN"/"nan" -> NaN). 0 ok, -1 not a number, -2 infinite/overflow. */
int gp_lab__number(const char *s, size_t n, double *out);

/** 1 if a and b are equal ignoring ASCII case. */
int gp_lab__strieq(const char *a, const char *b);

#endif /* GP_LAB_INTERNAL_H */
