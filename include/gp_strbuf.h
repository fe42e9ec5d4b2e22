/**
 * @file gp_strbuf.h
 * @brief A growing, NUL-terminated string for building response bodies
 *        (api layer; the server may use it too).
 *
 * Zero-initialise one ({0}), append, then take b.p (malloc'd, owned by the
 * caller, who frees it) unless b.failed is set. Once an append fails (out of
 * memory) every later append is a no-op and b.failed stays set; callers may
 * set failed themselves (e.g. 2 for "a non-finite number") to void a body.
 */
#ifndef GP_STRBUF_H
#define GP_STRBUF_H

#include <stddef.h>

typedef struct gp_strbuf {
    char *p;
    size_t len, cap;
    int failed;
} gp_strbuf;

/** Make room for `extra` more bytes (plus the NUL). */
void gp_strbuf_reserve(gp_strbuf *b, size_t extra);
/** Append n bytes of s. */
void gp_strbuf_add(gp_strbuf *b, const char *s, size_t n);
/** Append the string s. */
void gp_strbuf_put(gp_strbuf *b, const char *s);
/** Append printf-formatted text (any length). */
void gp_strbuf_printf(gp_strbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
