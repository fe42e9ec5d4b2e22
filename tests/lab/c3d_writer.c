/**
 * @file c3d_writer.c
 * @brief Test helper: a minimal C3D writer (see c3d_writer.h).
 */
#include "c3d_writer.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct obuf {
    unsigned char *b;
    size_t n, cap;
    int proc;
    int fail;
} obuf;

static void put(obuf *o, const void *p, size_t n)
{
    if (o->fail)
        return;
    if (o->n + n > o->cap) {
        size_t nc = o->cap ? o->cap : 1024;
        while (nc < o->n + n)
            nc *= 2;
        unsigned char *nb = realloc(o->b, nc);
        if (nb == NULL) {
            o->fail = 1;
            return;
        }
        o->b = nb;
        o->cap = nc;
    }
    memcpy(o->b + o->n, p, n);
    o->n += n;
}

static void put8(obuf *o, int v)
{
    unsigned char c = (unsigned char)(v & 0xff);
    put(o, &c, 1);
}

static void put16(obuf *o, int v)
{
    unsigned u = (unsigned)v & 0xffffu;
    unsigned char c[2];
    if (o->proc == 86) {
        c[0] = (unsigned char)(u >> 8);
        c[1] = (unsigned char)(u & 0xffu);
    } else {
        c[0] = (unsigned char)(u & 0xffu);
        c[1] = (unsigned char)(u >> 8);
    }
    put(o, c, 2);
}

static void putf(obuf *o, double v)
{
    float f = (float)(o->proc == 85 ? v * 4.0 : v);
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    unsigned char i[4] = {(unsigned char)(u & 0xffu), (unsigned char)((u >> 8) & 0xffu),
                          (unsigned char)((u >> 16) & 0xffu), (unsigned char)(u >> 24)};
    unsigned char c[4];
    if (o->proc == 86) {
        c[0] = i[3]; c[1] = i[2]; c[2] = i[1]; c[3] = i[0];
    } else if (o->proc == 85) {
        if (v == 0.0) {
            i[0] = i[1] = i[2] = i[3] = 0;
        }
        c[0] = i[2]; c[1] = i[3]; c[2] = i[0]; c[3] = i[1];
    } else {
        memcpy(c, i, 4);
    }
    put(o, c, 4);
}

static void pad_to_block(obuf *o)
{
    static const unsigned char z[512] = {0};
    size_t r = o->n % 512;
    if (r)
        put(o, z, 512 - r);
}

static void group(obuf *o, int id, const char *name)
{
    size_t n = strlen(name);
    put8(o, (int)n);
    put8(o, -id);
    put(o, name, n);
    put16(o, 3); /* offset word + desc length byte */
    put8(o, 0);
}

/* One parameter: type -1/1/2/4, dims, values (numbers) or text (chars). */
static void param(obuf *o, int gid, const char *name, int type, int nd,
                  const int *dims, const double *vals, const char *text)
{
    size_t n = strlen(name), count = 1;
    for (int d = 0; d < nd; d++)
        count *= (size_t)dims[d];
    size_t es = (size_t)(type < 0 ? -type : type);
    put8(o, (int)n);
    put8(o, gid);
    put(o, name, n);
    put16(o, (int)(2 + 2 + (size_t)nd + count * es + 1));
    put8(o, type);
    put8(o, nd);
    for (int d = 0; d < nd; d++)
        put8(o, dims[d]);
    for (size_t i = 0; i < count; i++) {
        if (type == -1)
            put8(o, text[i]);
        else if (type == 1)
            put8(o, (int)vals[i]);
        else if (type == 2)
            put16(o, (int)vals[i]);
        else
            putf(o, vals[i]);
    }
    put8(o, 0); /* description length */
}

static void scalar_i(obuf *o, int gid, const char *name, double v)
{
    param(o, gid, name, 2, 0, NULL, &v, NULL);
}

static void scalar_f(obuf *o, int gid, const char *name, double v)
{
    param(o, gid, name, 4, 0, NULL, &v, NULL);
}

/* A char array of n strings of width w (blank padded). */
static void strings(obuf *o, int gid, const char *name, size_t n, size_t w,
                    const char *(*get)(size_t i, void *ctx), void *ctx)
{
    char *t = malloc(n * w + 1);
    if (t == NULL) {
        o->fail = 1;
        return;
    }
    memset(t, ' ', n * w);
    for (size_t i = 0; i < n; i++) {
        const char *s = get(i, ctx);
        size_t k = strlen(s);
        memcpy(t + i * w, s, k < w ? k : w);
    }
    int dims[2] = {(int)w, (int)n};
    param(o, gid, name, -1, 2, dims, NULL, t);
    free(t);
}

static const char *point_label(size_t i, void *ctx)
{
    static const char *const names[] = {"LASI", "RASI", "LHEE", "RHEE", "LTOE", "RTOE", "C7", "T10"};
    (void)ctx;
    return names[i % 8];
}

static const char *analog_label(size_t i, void *ctx)
{
    char *buf = ctx;
    buf[0] = 'A';
    buf[1] = (char)('0' + (int)(i / 10) % 10);
    buf[2] = (char)('0' + (int)(i % 10));
    buf[3] = '\0';
    return buf;
}

static const char *analog_unit(size_t i, void *ctx)
{
    const char *const *u = ctx;
    return u != NULL ? u[i] : "N";
}

static const char *str_one(size_t i, void *ctx)
{
    (void)i;
    return ctx;
}

unsigned char *c3dw_write(const c3dw_spec *s, size_t *len)
{
    obuf o = {NULL, 0, 0, s->proc, 0};
    obuf h = {NULL, 0, 0, s->proc, 0};
    obuf p = {NULL, 0, 0, s->proc, 0};
    obuf d = {NULL, 0, 0, s->proc, 0};
    double sc = s->float_storage ? -s->scale : s->scale;
    int n_points = s->point_used_override > 0 ? s->point_used_override : (int)s->n_points;

    /* parameter section (without its 4-byte prefix, added below) */
    group(&p, 1, "POINT");
    group(&p, 2, "ANALOG");
    scalar_i(&p, 1, "USED", n_points);
    scalar_f(&p, 1, "SCALE", sc);
    scalar_f(&p, 1, "RATE", s->rate);
    scalar_i(&p, 1, "FRAMES", (double)s->n_frames);
    strings(&p, 1, "UNITS", 1, strlen(s->units), str_one, (void *)(uintptr_t)s->units);
    strings(&p, 1, "Y_SCREEN", 1, 2, str_one, (void *)(uintptr_t)"+Z");
    if (s->n_points > 0)
        strings(&p, 1, "LABELS", s->n_points, 4, point_label, NULL);
    scalar_i(&p, 2, "USED", (double)s->n_analog);
    if (s->n_analog > 0) {
        char tmp[8];
        scalar_f(&p, 2, "RATE", s->rate * (double)s->per_frame);
        scalar_f(&p, 2, "GEN_SCALE", s->gen_scale != 0 ? s->gen_scale : 1.0);
        size_t na = s->n_analog - (s->short_scale ? 1 : 0);
        double *v = malloc(s->n_analog * sizeof *v);
        if (v == NULL)
            return NULL;
        for (size_t i = 0; i < s->n_analog; i++)
            v[i] = s->an_scale != NULL ? s->an_scale[i] : 1.0;
        int dim = (int)na;
        param(&p, 2, "SCALE", 4, 1, &dim, v, NULL);
        dim = (int)s->n_analog;
        for (size_t i = 0; i < s->n_analog; i++)
            v[i] = s->an_offset != NULL ? s->an_offset[i] : 0.0;
        param(&p, 2, "OFFSET", 2, 1, &dim, v, NULL);
        free(v);
        strings(&p, 2, "LABELS", s->n_analog, 3, analog_label, tmp);
        strings(&p, 2, "UNITS", s->n_analog, 4, analog_unit, (void *)(uintptr_t)s->an_units);
    }
    if (s->n_plates > 0) {
        group(&p, 3, "FORCE_PLATFORM");
        size_t np = s->n_plates;
        double v[36 * C3DW_MAX_PLATES] = {0};
        scalar_i(&p, 3, "USED", (double)np);
        for (size_t i = 0; i < np; i++)
            v[i] = s->plates[i].type;
        int dim1 = (int)np;
        param(&p, 3, "TYPE", 2, 1, &dim1, v, NULL);
        for (size_t i = 0; i < np; i++)
            for (int k = 0; k < 12; k++)
                v[12 * i + (size_t)k] = s->plates[i].corners[k];
        int dc[3] = {3, 4, (int)np};
        param(&p, 3, "CORNERS", 4, 3, dc, v, NULL);
        for (size_t i = 0; i < np; i++)
            for (int k = 0; k < 3; k++)
                v[3 * i + (size_t)k] = s->plates[i].origin[k];
        int dor[2] = {3, (int)np};
        param(&p, 3, "ORIGIN", 4, 2, dor, v, NULL);
        for (size_t i = 0; i < np; i++)
            for (int k = 0; k < 8; k++)
                v[8 * i + (size_t)k] = s->plates[i].channel[k];
        int dch[2] = {8, (int)np};
        param(&p, 3, "CHANNEL", 2, 2, dch, v, NULL);
        int any4 = 0;
        for (size_t i = 0; i < np; i++)
            any4 |= s->plates[i].type == 4;
        if (any4 && !s->omit_cal) {
            for (size_t i = 0; i < np; i++)
                for (int k = 0; k < 36; k++)
                    v[36 * i + (size_t)k] = s->plates[i].cal[k];
            int dcal[3] = {6, 6, (int)np};
            param(&p, 3, "CAL_MATRIX", 4, 3, dcal, v, NULL);
        }
    }
    if (s->huge_param) {
        /* claims 200 x 200 floats, far more than the section holds */
        put8(&p, 4);
        put8(&p, 1);
        put(&p, "HUGE", 4);
        put16(&p, 0);
        put8(&p, 4);
        put8(&p, 2);
        put8(&p, 200);
        put8(&p, 200);
    }
    size_t pblocks = (p.n + 4 + 2 * 16) / 512 + 1; /* room for DATA_START */
    int data_block = (int)(2 + pblocks);
    scalar_i(&p, 1, "DATA_START", data_block);

    /* header block */
    put8(&h, 2);
    put8(&h, 0x50);
    put16(&h, n_points);
    put16(&h, (int)(s->n_analog * s->per_frame));
    put16(&h, s->first_frame);
    put16(&h, s->first_frame + (int)s->n_frames - 1);
    put16(&h, 10);
    putf(&h, sc);
    put16(&h, data_block);
    put16(&h, (int)s->per_frame);
    putf(&h, s->rate);
    pad_to_block(&h);

    /* data */
    for (size_t f = 0; f < s->n_frames; f++) {
        for (size_t i = 0; i < s->n_points; i++) {
            int bad = s->invalid != NULL && s->invalid[f * s->n_points + i];
            const double *x = s->xyz + (f * s->n_points + i) * 3;
            int word = bad ? -1 : (0x0300 | (s->residual_byte & 0xff));
            for (int k = 0; k < 3; k++) {
                if (s->float_storage)
                    putf(&d, bad ? 0.0 : x[k]);
                else
                    put16(&d, bad ? 0 : (int)lround(x[k] / s->scale));
            }
            if (s->float_storage)
                putf(&d, (double)word);
            else
                put16(&d, word);
        }
        for (size_t j = 0; j < s->per_frame; j++)
            for (size_t c = 0; c < s->n_analog; c++) {
                double v = s->analog[(f * s->per_frame + j) * s->n_analog + c];
                if (s->float_storage)
                    putf(&d, v);
                else
                    put16(&d, (int)lround(v));
            }
    }

    put(&o, h.b, h.n);
    put8(&o, 1);
    put8(&o, 0x50);
    put8(&o, (int)pblocks);
    put8(&o, s->proc);
    put(&o, p.b, p.n);
    static const unsigned char z[512 * 4] = {0};
    size_t want = 512 + pblocks * 512;
    if (o.n < want)
        put(&o, z, want - o.n);
    put(&o, d.b, d.n);
    pad_to_block(&o);
    free(h.b);
    free(p.b);
    free(d.b);
    if (o.fail || h.fail || p.fail || d.fail) {
        free(o.b);
        return NULL;
    }
    *len = o.n;
    return o.b;
}
