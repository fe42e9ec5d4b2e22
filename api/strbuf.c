/** @file strbuf.c  @brief The growing string of gp_strbuf.h. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_strbuf.h"

void gp_strbuf_reserve(gp_strbuf *b, size_t extra)
{
    if (b->failed || b->len + extra + 1 <= b->cap)
        return;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->len + extra + 1)
        cap *= 2;
    char *np = realloc(b->p, cap);
    if (np == NULL) {
        b->failed = 1;
        return;
    }
    b->p = np;
    b->cap = cap;
}

void gp_strbuf_add(gp_strbuf *b, const char *s, size_t n)
{
    gp_strbuf_reserve(b, n);
    if (b->failed)
        return;
    memcpy(b->p + b->len, s, n);
    b->len += n;
    b->p[b->len] = '\0';
}

void gp_strbuf_put(gp_strbuf *b, const char *s) { gp_strbuf_add(b, s, strlen(s)); }

void gp_strbuf_printf(gp_strbuf *b, const char *fmt, ...)
{
    if (b->p == NULL)
        gp_strbuf_reserve(b, 64);
    for (int attempt = 0; attempt < 2 && !b->failed; attempt++) {
        const size_t room = b->cap - b->len;
        va_list ap;
        va_start(ap, fmt);
        const int n = vsnprintf(b->p + b->len, room, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->failed = 1;
            return;
        }
        if ((size_t)n < room) {
            b->len += (size_t)n;
            return;
        }
        gp_strbuf_reserve(b, (size_t)n);
    }
}
