/**
 * @file csv.c
 * @brief CSV and minimal JSON readers for the validation program (see csv.h).
 */
#include "csv.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void vd_errorf(char *err, size_t len, const char *fmt, ...)
{
    va_list ap;
    if (err == NULL || len == 0)
        return;
    va_start(ap, fmt);
    vsnprintf(err, len, fmt, ap);
    va_end(ap);
}

uint64_t vd_fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = UINT64_C(14695981039346656037);
    for (size_t i = 0; i < n; i++) {
        h ^= (uint64_t)p[i];
        h *= UINT64_C(1099511628211);
    }
    return h;
}

static char *dup_range(const char *s, size_t n)
{
    char *d = malloc(n + 1);
    if (d == NULL)
        return NULL;
    memcpy(d, s, n);
    d[n] = '\0';
    return d;
}

/** Whole file into a NUL-terminated buffer the caller frees. */
static char *slurp(const char *path, size_t *len, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0;
    if (f == NULL) {
        vd_errorf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    for (;;) {
        if (n + 4096 + 1 > cap) {
            size_t ncap = cap ? cap * 2 : 65536;
            char *nb = realloc(buf, ncap);
            if (nb == NULL) {
                free(buf);
                fclose(f);
                vd_errorf(err, errlen, "%s: out of memory", path);
                return NULL;
            }
            buf = nb;
            cap = ncap;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        vd_errorf(err, errlen, "%s: read error", path);
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    buf[n] = '\0';
    if (strlen(buf) != n) {
        vd_errorf(err, errlen, "%s: contains a NUL byte", path);
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}

/* ---- CSV ----------------------------------------------------------------- */

void vd_table_free(vd_table *t)
{
    if (t == NULL)
        return;
    if (t->names != NULL)
        for (size_t i = 0; i < t->ncols; i++)
            free(t->names[i]);
    if (t->cells != NULL)
        for (size_t i = 0; i < t->nrows * t->ncols; i++)
            free(t->cells[i]);
    free(t->names);
    free(t->cells);
    free(t->row_line);
    free(t->path);
    memset(t, 0, sizeof *t);
}

/** Split one line [s, e) at commas into fresh strings; returns count or 0. */
static size_t split_line(const char *s, const char *e, char ***out)
{
    size_t n = 1;
    for (const char *p = s; p < e; p++)
        if (*p == ',')
            n++;
    char **f = calloc(n, sizeof *f);
    if (f == NULL)
        return 0;
    size_t k = 0;
    const char *start = s;
    for (const char *p = s;; p++) {
        if (p == e || *p == ',') {
            const char *a = start, *b = p;
            while (a < b && (*a == ' ' || *a == '\t'))
                a++;
            while (b > a && (b[-1] == ' ' || b[-1] == '\t'))
                b--;
            f[k] = dup_range(a, (size_t)(b - a));
            if (f[k] == NULL) {
                for (size_t i = 0; i < k; i++)
                    free(f[i]);
                free(f);
                return 0;
            }
            k++;
            start = p + 1;
            if (p == e)
                break;
        }
    }
    *out = f;
    return n;
}

int vd_table_read(const char *path, vd_table *out, char *err, size_t errlen)
{
    size_t len = 0;
    char *buf = slurp(path, &len, err, errlen);
    vd_table t;
    memset(&t, 0, sizeof t);
    if (buf == NULL)
        return -1;
    t.fnv1a = vd_fnv1a((const unsigned char *)buf, len);
    t.bytes = len;
    t.path = dup_range(path, strlen(path));
    if (t.path == NULL)
        goto oom;

    size_t cap_rows = 0;
    long line = 0;
    const char *p = buf, *end = buf + len;
    while (p < end) {
        const char *e = memchr(p, '\n', (size_t)(end - p));
        const char *next;
        if (e == NULL) {
            e = end;
            next = end;
        } else {
            next = e + 1;
        }
        line++;
        const char *le = e;
        if (le > p && le[-1] == '\r')
            le--;
        int blank = 1;
        for (const char *q = p; q < le; q++)
            if (*q != ' ' && *q != '\t') {
                blank = 0;
                break;
            }
        if (blank) {
            p = next;
            continue;
        }
        char **fields = NULL;
        size_t nf = split_line(p, le, &fields);
        if (nf == 0)
            goto oom;
        if (t.names == NULL) {
            t.names = fields;
            t.ncols = nf;
        } else {
            if (nf != t.ncols) {
                vd_errorf(err, errlen,
                          "%s:%ld: %zu fields, the header has %zu", path, line,
                          nf, t.ncols);
                for (size_t i = 0; i < nf; i++)
                    free(fields[i]);
                free(fields);
                goto fail;
            }
            if (t.nrows == cap_rows) {
                size_t nc = cap_rows ? cap_rows * 2 : 128;
                char **ncells = realloc(t.cells, nc * t.ncols * sizeof *ncells);
                if (ncells == NULL) {
                    for (size_t i = 0; i < nf; i++)
                        free(fields[i]);
                    free(fields);
                    goto oom;
                }
                t.cells = ncells;
                size_t *nl = realloc(t.row_line, nc * sizeof *nl);
                if (nl == NULL) {
                    for (size_t i = 0; i < nf; i++)
                        free(fields[i]);
                    free(fields);
                    goto oom;
                }
                t.row_line = nl;
                cap_rows = nc;
            }
            memcpy(t.cells + t.nrows * t.ncols, fields, nf * sizeof *fields);
            free(fields);
            t.row_line[t.nrows] = (size_t)line;
            t.nrows++;
        }
        p = next;
    }
    if (t.names == NULL) {
        vd_errorf(err, errlen, "%s: empty file (no header)", path);
        goto fail;
    }
    free(buf);
    *out = t;
    return 0;
oom:
    vd_errorf(err, errlen, "%s: out of memory", path);
fail:
    free(buf);
    vd_table_free(&t);
    return -1;
}

long vd_table_col(const vd_table *t, const char *name)
{
    for (size_t i = 0; i < t->ncols; i++)
        if (strcmp(t->names[i], name) == 0)
            return (long)i;
    return -1;
}

const char *vd_table_cell(const vd_table *t, size_t row, size_t col)
{
    return t->cells[row * t->ncols + col];
}

int vd_table_numeric(const vd_table *t, const char *name, double *out,
                     char *err, size_t errlen)
{
    long c = vd_table_col(t, name);
    if (c < 0) {
        vd_errorf(err, errlen, "%s:1: no column \"%s\" in the header", t->path,
                  name);
        return -1;
    }
    for (size_t r = 0; r < t->nrows; r++) {
        const char *s = vd_table_cell(t, r, (size_t)c);
        if (s[0] == '\0' || strcmp(s, "NaN") == 0 || strcmp(s, "nan") == 0 ||
            strcmp(s, "NA") == 0) {
            out[r] = NAN;
            continue;
        }
        char *endp = NULL;
        errno = 0;
        double v = strtod(s, &endp);
        if (endp == s || *endp != '\0' || errno == ERANGE || !isfinite(v)) {
            vd_errorf(err, errlen, "%s:%zu: column \"%s\": \"%s\" is not a number",
                      t->path, t->row_line[r], name, s);
            return -1;
        }
        out[r] = v;
    }
    return 0;
}

/* ---- JSON ---------------------------------------------------------------- */

typedef struct jp {
    const char *path;
    const char *s, *end;
    long line;
    int depth;
    char *err;
    size_t errlen;
} jp;

void vd_json_free(vd_json *v)
{
    if (v == NULL)
        return;
    free(v->string);
    for (size_t i = 0; i < v->count; i++) {
        if (v->keys != NULL)
            free(v->keys[i]);
        if (v->items != NULL)
            vd_json_free(&v->items[i]);
    }
    free(v->keys);
    free(v->items);
    memset(v, 0, sizeof *v);
}

static void jp_ws(jp *p)
{
    while (p->s < p->end) {
        char c = *p->s;
        if (c == '\n')
            p->line++;
        else if (c != ' ' && c != '\t' && c != '\r')
            return;
        p->s++;
    }
}

static int jp_fail(jp *p, const char *what)
{
    vd_errorf(p->err, p->errlen, "%s:%ld: JSON: %s", p->path, p->line, what);
    return -1;
}

static int hexval(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/** A string at p->s (on the opening quote); result malloc'd. */
static int jp_string(jp *p, char **out)
{
    size_t cap = 64, n = 0;
    char *b = malloc(cap);
    if (b == NULL)
        return jp_fail(p, "out of memory");
    p->s++; /* opening quote */
    for (;;) {
        if (p->s >= p->end) {
            free(b);
            return jp_fail(p, "unterminated string");
        }
        unsigned char c = (unsigned char)*p->s++;
        if (n + 8 > cap) {
            char *nb = realloc(b, cap * 2);
            if (nb == NULL) {
                free(b);
                return jp_fail(p, "out of memory");
            }
            b = nb;
            cap *= 2;
        }
        if (c == '"')
            break;
        if (c < 0x20) {
            free(b);
            return jp_fail(p, "control character in a string");
        }
        if (c != '\\') {
            b[n++] = (char)c;
            continue;
        }
        if (p->s >= p->end) {
            free(b);
            return jp_fail(p, "unterminated escape");
        }
        char e = *p->s++;
        switch (e) {
        case '"': b[n++] = '"'; break;
        case '\\': b[n++] = '\\'; break;
        case '/': b[n++] = '/'; break;
        case 'b': b[n++] = '\b'; break;
        case 'f': b[n++] = '\f'; break;
        case 'n': b[n++] = '\n'; break;
        case 'r': b[n++] = '\r'; break;
        case 't': b[n++] = '\t'; break;
        case 'u': {
            unsigned long cp = 0;
            if (p->end - p->s < 4) {
                free(b);
                return jp_fail(p, "short \\u escape");
            }
            for (int i = 0; i < 4; i++) {
                int h = hexval(p->s[i]);
                if (h < 0) {
                    free(b);
                    return jp_fail(p, "bad \\u escape");
                }
                cp = cp * 16 + (unsigned long)h;
            }
            p->s += 4;
            /* surrogate pairs are not combined: meta.json has none; encode
             * each code unit as is (BMP only). */
            if (cp < 0x80) {
                b[n++] = (char)cp;
            } else if (cp < 0x800) {
                b[n++] = (char)(0xC0 | (cp >> 6));
                b[n++] = (char)(0x80 | (cp & 0x3F));
            } else {
                b[n++] = (char)(0xE0 | (cp >> 12));
                b[n++] = (char)(0x80 | ((cp >> 6) & 0x3F));
                b[n++] = (char)(0x80 | (cp & 0x3F));
            }
            break;
        }
        default:
            free(b);
            return jp_fail(p, "unknown escape in a string");
        }
    }
    b[n] = '\0';
    *out = b;
    return 0;
}

static int jp_value(jp *p, vd_json *v);

static int jp_push(jp *p, vd_json *v, size_t *cap, char *key)
{
    if (v->count == *cap) {
        size_t nc = *cap ? *cap * 2 : 8;
        vd_json *ni = realloc(v->items, nc * sizeof *ni);
        if (ni == NULL)
            return jp_fail(p, "out of memory");
        v->items = ni;
        if (v->type == VD_JSON_OBJECT) {
            char **nk = realloc(v->keys, nc * sizeof *nk);
            if (nk == NULL)
                return jp_fail(p, "out of memory");
            v->keys = nk;
        }
        *cap = nc;
    }
    memset(&v->items[v->count], 0, sizeof v->items[v->count]);
    if (v->type == VD_JSON_OBJECT)
        v->keys[v->count] = key;
    v->count++;
    return 0;
}

static int jp_container(jp *p, vd_json *v, char close)
{
    size_t cap = 0;
    if (++p->depth > 64)
        return jp_fail(p, "nesting too deep");
    p->s++; /* [ or { */
    jp_ws(p);
    if (p->s < p->end && *p->s == close) {
        p->s++;
        p->depth--;
        return 0;
    }
    for (;;) {
        char *key = NULL;
        jp_ws(p);
        if (close == '}') {
            if (p->s >= p->end || *p->s != '"')
                return jp_fail(p, "expected a key string");
            if (jp_string(p, &key) != 0)
                return -1;
            jp_ws(p);
            if (p->s >= p->end || *p->s != ':') {
                free(key);
                return jp_fail(p, "expected ':' after a key");
            }
            p->s++;
        }
        if (jp_push(p, v, &cap, key) != 0) {
            free(key);
            return -1;
        }
        if (jp_value(p, &v->items[v->count - 1]) != 0)
            return -1;
        jp_ws(p);
        if (p->s >= p->end)
            return jp_fail(p, "unexpected end of file");
        if (*p->s == ',') {
            p->s++;
            continue;
        }
        if (*p->s == close) {
            p->s++;
            p->depth--;
            return 0;
        }
        return jp_fail(p, close == '}' ? "expected ',' or '}'" : "expected ',' or ']'");
    }
}

static int jp_value(jp *p, vd_json *v)
{
    jp_ws(p);
    v->line = p->line;
    if (p->s >= p->end)
        return jp_fail(p, "unexpected end of file");
    char c = *p->s;
    if (c == '{') {
        v->type = VD_JSON_OBJECT;
        return jp_container(p, v, '}');
    }
    if (c == '[') {
        v->type = VD_JSON_ARRAY;
        return jp_container(p, v, ']');
    }
    if (c == '"') {
        v->type = VD_JSON_STRING;
        return jp_string(p, &v->string);
    }
    size_t left = (size_t)(p->end - p->s);
    if (left >= 4 && strncmp(p->s, "true", 4) == 0) {
        v->type = VD_JSON_BOOL;
        v->boolean = 1;
        p->s += 4;
        return 0;
    }
    if (left >= 5 && strncmp(p->s, "false", 5) == 0) {
        v->type = VD_JSON_BOOL;
        p->s += 5;
        return 0;
    }
    if (left >= 4 && strncmp(p->s, "null", 4) == 0) {
        v->type = VD_JSON_NULL;
        p->s += 4;
        return 0;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
        char *endp = NULL;
        errno = 0;
        double d = strtod(p->s, &endp);
        if (endp == p->s || errno == ERANGE || !isfinite(d))
            return jp_fail(p, "bad number");
        v->type = VD_JSON_NUMBER;
        v->number = d;
        p->s = endp;
        return 0;
    }
    return jp_fail(p, "unexpected character");
}

int vd_json_read(const char *path, vd_json *out, uint64_t *fnv1a, char *err,
                 size_t errlen)
{
    size_t len = 0;
    char *buf = slurp(path, &len, err, errlen);
    vd_json v;
    memset(&v, 0, sizeof v);
    if (buf == NULL)
        return -1;
    jp p = {path, buf, buf + len, 1, 0, err, errlen};
    if (jp_value(&p, &v) != 0) {
        vd_json_free(&v);
        free(buf);
        return -1;
    }
    jp_ws(&p);
    if (p.s != p.end) {
        jp_fail(&p, "trailing characters after the value");
        vd_json_free(&v);
        free(buf);
        return -1;
    }
    if (fnv1a != NULL)
        *fnv1a = vd_fnv1a((const unsigned char *)buf, len);
    free(buf);
    *out = v;
    return 0;
}

const vd_json *vd_json_get(const vd_json *v, const char *key)
{
    if (v == NULL || v->type != VD_JSON_OBJECT)
        return NULL;
    for (size_t i = 0; i < v->count; i++)
        if (strcmp(v->keys[i], key) == 0)
            return &v->items[i];
    return NULL;
}

int vd_json_path_number(const vd_json *root, const char *file,
                            const char *keys, double *out, char *err)
{
    char buf[256];
    const vd_json *v = root;
    if (strlen(keys) >= sizeof buf) {
        vd_errorf(err, VD_ERR_LEN, "%s: key path too long", file);
        return -1;
    }
    strcpy(buf, keys);
    for (char *k = buf, *dot = NULL; v != NULL && k != NULL; k = dot) {
        dot = strchr(k, '.');
        if (dot != NULL)
            *dot++ = '\0';
        v = vd_json_get(v, k);
    }
    if (v == NULL || v->type != VD_JSON_NUMBER || !isfinite(v->number)) {
        vd_errorf(err, VD_ERR_LEN, "%s:%ld: missing or non-numeric \"%s\"", file,
                  v ? v->line : root->line, keys);
        return -1;
    }
    *out = v->number;
    return 0;
}

FILE *vd_create_tmp(const char *path, char *tmp, char *err, size_t errlen)
{
    if ((size_t)snprintf(tmp, VD_TMP_LEN, "%s.tmp", path) >= VD_TMP_LEN) {
        vd_errorf(err, errlen, "%s: path too long", path);
        return NULL;
    }
    FILE *f = fopen(tmp, "w");
    if (f == NULL)
        vd_errorf(err, errlen, "%s: cannot create: %s", tmp, strerror(errno));
    return f;
}

int vd_replace_with_tmp(FILE *f, const char *tmp, const char *path, char *err,
                        size_t errlen)
{
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) {
        vd_errorf(err, errlen, "%s: write error", tmp);
        remove(tmp);
        return -1;
    }
    if (rename(tmp, path) != 0) {
        vd_errorf(err, errlen, "%s: cannot rename to %s: %s", tmp, path, strerror(errno));
        remove(tmp);
        return -1;
    }
    return 0;
}
