/**
 * @file render.c
 * @brief A validated request through the core, and the prediction out as
 *        the JSON document (or CSV) the API and the CLI return.
 *
 * The documents are written by hand into a growing buffer: the layout is
 * fixed, every name is a static ASCII string, and numbers need control of
 * their precision. Inputs are echoed in the shortest form that reads back
 * exactly (gp_fmt_shortest: 0.89, not 0.89000000000000001).
 * Series carry SERIES_DIGITS = 7 significant digits: a relative resolution
 * of 5e-7, five orders of magnitude finer than the model's own accuracy
 * (~10 %) and than any gait lab's measurement; written by gp_fmt_g, which
 * gives snprintf's "%.7g" bytes exactly at about a seventh of its cost
 * (formatting ~1,800 numbers was ~40 % of a cache miss's CPU).
 */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_api.h"
#include "gp_strbuf.h"
#include "predict_render.h"
#include "gp_numfmt.h"
#include "gp_units.h"

#define SERIES_DIGITS 7
#define CACHED_FALSE "{\"cached\":false,"
#define CACHED_TRUE "{\"cached\":true,"

/* ---- a growing string ------------------------------------------------- */


#define sb_reserve gp_strbuf_reserve
#define sb_put gp_strbuf_put
#define sb_printf gp_strbuf_printf

/** A number with `digits` significant digits (above 9: the shortest form that
 *  round-trips); a non-finite one voids the doc. */
static void sb_num(gp_strbuf *b, double v, int digits)
{
    if (!isfinite(v)) {
        b->failed = 2;
        return;
    }
    gp_strbuf_reserve(b, 32);
    if (b->failed)
        return;
    if (digits <= 9) { /* the series: the fast formatter */
        b->len += gp_fmt_g(b->p + b->len, v, digits);
        return;
    }
    b->len += gp_fmt_shortest(b->p + b->len, v);
}

/* ---- the series ------------------------------------------------------- */

enum conv { C_NONE, C_ANGLE, C_MOMENT, C_FORCE };

static const struct side_def {
    const char *base;
    enum conv conv;
} SIDE[GP_GAIT_SIDE_SERIES] = {
    {"hip_flexion", C_ANGLE},
    {"knee_flexion", C_ANGLE},
    {"hip_extensor_moment", C_MOMENT},
    {"knee_extensor_moment", C_MOMENT},
    {"ankle_plantarflexor_moment", C_MOMENT},
    {"grf_vertical", C_FORCE},
    {"grf_anterior", C_FORCE},
    {"ankle_dorsiflexion", C_ANGLE},
};

/** Series of a side this result carries (the ankle only where predicted). */
static int side_count(const gp_zhao_result *r)
{
    return r->has_ankle ? GP_GAIT_SIDE_SERIES : GP_ZHAO_SIDE_SERIES;
}

static const gp_model *model_of(const gp_api_request *req)
{
    return gp_model_get(req->model);
}

static const double *side_series(const gp_zhao_side *s, int i)
{
    return gp_gait_side_series(s, (size_t)i);
}

/** Unit suffix of a converted quantity (also the "units" map's value). */
static const char *conv_suffix(enum conv c, gp_api_normalisation norm)
{
    switch (c) {
    case C_ANGLE: return "deg";
    case C_MOMENT: return norm == GP_API_NORM_BODY_MASS ? "Nm_per_kg" : "Nm";
    case C_FORCE: return norm == GP_API_NORM_BODY_MASS ? "percent_bw" : "N";
    default: return "";
    }
}

static const char *conv_unit(enum conv c, gp_api_normalisation norm)
{
    switch (c) {
    case C_ANGLE: return "deg";
    case C_MOMENT: return norm == GP_API_NORM_BODY_MASS ? "N*m/kg" : "N*m";
    case C_FORCE: return norm == GP_API_NORM_BODY_MASS ? "%BW" : "N";
    default: return "1";
    }
}

/** v[0..n) in the unit of c, into t[0..n) (or v itself when nothing
 *  converts): gp_units.h's conversions, the one place the units meet. */
static const double *conv_block(enum conv c, gp_api_normalisation norm, const double *v,
                                double *t, size_t n, double mass)
{
    switch (c) {
    case C_ANGLE: gp_rad_to_deg_n(v, t, n); return t;
    case C_MOMENT:
        if (norm != GP_API_NORM_BODY_MASS)
            return v;
        gp_moment_per_kg_n(v, t, n, mass);
        return t;
    case C_FORCE:
        if (norm != GP_API_NORM_BODY_MASS)
            return v;
        gp_force_to_percent_bw_n(v, t, n, mass);
        return t;
    default: return v;
    }
}

static double conv_apply(enum conv c, gp_api_normalisation norm, double v, double mass)
{
    double t;
    return *conv_block(c, norm, &v, &t, 1, mass);
}

static const char *phase_name(unsigned char p)
{
    const char *n = gp_gait_phase_name((gp_gait_phase)p);
    return n != NULL ? n : "unknown";
}

static const char *norm_name(gp_api_normalisation n)
{
    return n == GP_API_NORM_BODY_MASS ? "body_mass" : "none";
}

static const char *variant_name(gp_zhao_variant v)
{
    const char *n = gp_zhao_variant_name(v);
    return n != NULL ? n : "unknown";
}

static void json_array(gp_strbuf *b, const double *v, size_t n, enum conv c,
                       gp_api_normalisation norm, double mass)
{
    /* room for every number and its comma at once: no per-number checks */
    gp_strbuf_reserve(b, n * (GP_FMT_G_MAX + 1) + 2);
    if (b->failed)
        return;
    char *p = b->p + b->len;
    *p++ = '[';
    double t[128]; /* converted in blocks: one call per block, not per number */
    for (size_t i0 = 0; i0 < n; i0 += 128) {
        const size_t m = n - i0 < 128 ? n - i0 : 128;
        const double *x = conv_block(c, norm, v + i0, t, m, mass);
        if (i0 > 0)
            *p++ = ',';
        const size_t len = gp_fmt_g_list(p, x, m, SERIES_DIGITS);
        if (len == 0) { /* NaN or infinite: not a JSON number */
            b->failed = 2;
            return;
        }
        p += len;
    }
    *p++ = ']';
    *p = '\0';
    b->len = (size_t)(p - b->p);
}

/** lead "base_suffix" tail: a series' key, without printf. */
static void put_key(gp_strbuf *b, const char *lead, const char *base, const char *suffix,
                    const char *tail)
{
    gp_strbuf_put(b, lead);
    gp_strbuf_put(b, base);
    gp_strbuf_put(b, "_");
    gp_strbuf_put(b, suffix);
    gp_strbuf_put(b, tail);
}

static void json_side(gp_strbuf *b, const gp_zhao_result *r, const gp_zhao_side *s, size_t n,
                      gp_api_normalisation norm, double mass)
{
    gp_strbuf_put(b, "{");
    for (int i = 0; i < side_count(r); i++) {
        const char *u = conv_suffix(SIDE[i].conv, norm);
        put_key(b, i ? ",\"" : "\"", SIDE[i].base, u, "\":");
        json_array(b, side_series(s, i), n, SIDE[i].conv, norm, mass);
        if (r->band_level > 0.0) { /* the band beside its series */
            put_key(b, ",\"", SIDE[i].base, u, "_lower\":");
            json_array(b, s->lower[i], n, SIDE[i].conv, norm, mass);
            put_key(b, ",\"", SIDE[i].base, u, "_upper\":");
            json_array(b, s->upper[i], n, SIDE[i].conv, norm, mass);
        }
    }
    gp_strbuf_put(b, "}");
}

static void render_json(gp_strbuf *b, const gp_api_request *req, const gp_zhao_result *r)
{
    const gp_api_normalisation norm = req->normalisation;
    const double mass = req->input.body_mass_kg;
    const char *fs = conv_suffix(C_FORCE, norm);
    const size_t n = r->samples;

    /* the whole document at once (~10 bytes a number, the head and the
     * last array's worst case besides): no growing copy by copy */
    const size_t arrays = 2 + (size_t)(2 * side_count(r) + 2) * (r->band_level > 0.0 ? 3 : 1);
    gp_strbuf_reserve(b, arrays * n * 10 + n * (GP_FMT_G_MAX + 1) + 8192);
    gp_strbuf_put(b, CACHED_FALSE);
    gp_strbuf_printf(b, "\"api_version\":\"%s\",", GP_API_VERSION);
    const gp_model *m = model_of(req);
    gp_strbuf_printf(b, "\"model\":{\"name\":\"%s\",\"version\":\"%s\",", m->name, m->version);
    if (m->takes_zhao_options)
        gp_strbuf_printf(b, "\"variant\":\"%s\",", variant_name(req->options.variant));
    gp_strbuf_printf(b, "\"summary\":\"%s\",\"accuracy\":\"%s\",\"band_level\":", m->summary,
                     gp_api_model_accuracy(req->model));
    if (r->band_level > 0.0)
        sb_num(b, r->band_level, 17);
    else
        gp_strbuf_put(b, "null");
    gp_strbuf_put(b, "},");
    gp_strbuf_put(b, "\"input\":{\"leg_length_m\":");
    sb_num(b, req->input.leg_length_m, 17);
    gp_strbuf_put(b, ",\"body_mass_kg\":");
    sb_num(b, req->input.body_mass_kg, 17);
    gp_strbuf_put(b, ",\"cadence_strides_per_s\":");
    sb_num(b, req->input.cadence_strides_per_s, 17);
    gp_strbuf_printf(b, "},\"options\":{\"samples\":%zu,", req->options.samples);
    if (m->takes_zhao_options) {
        gp_strbuf_put(b, "\"double_support_fraction\":");
        sb_num(b, req->options.double_support_fraction, 17);
        gp_strbuf_printf(b, ",\"variant\":\"%s\",", variant_name(req->options.variant));
    }
    gp_strbuf_printf(b, "\"model\":\"%s\",\"normalisation\":\"%s\"},", m->name, norm_name(norm));

    gp_strbuf_put(b, "\"gait_cycle\":{\"cycle_period_s\":");
    sb_num(b, r->cycle_period_s, SERIES_DIGITS);
    gp_strbuf_put(b, ",\"events_fraction\":{\"left_heel_strike\":");
    sb_num(b, r->events.left_heel_strike, SERIES_DIGITS);
    gp_strbuf_put(b, ",\"right_toe_off\":");
    sb_num(b, r->events.right_toe_off, SERIES_DIGITS);
    gp_strbuf_put(b, ",\"right_heel_strike\":");
    sb_num(b, r->events.right_heel_strike, SERIES_DIGITS);
    gp_strbuf_put(b, ",\"left_toe_off\":");
    sb_num(b, r->events.left_toe_off, SERIES_DIGITS);
    gp_strbuf_printf(b, "},\"mean_grf_vertical_%s\":", fs);
    sb_num(b, conv_apply(C_FORCE, norm, r->mean_grf_vertical_N, mass), SERIES_DIGITS);
    gp_strbuf_printf(b, ",\"mean_grf_anterior_%s\":", fs);
    sb_num(b, conv_apply(C_FORCE, norm, r->mean_grf_anterior_N, mass), SERIES_DIGITS);
    gp_strbuf_printf(b, ",\"min_stance_grf_vertical_%s\":", fs);
    if (isfinite(r->min_stance_grf_vertical_N))
        sb_num(b, conv_apply(C_FORCE, norm, r->min_stance_grf_vertical_N, mass), SERIES_DIGITS);
    else
        gp_strbuf_put(b, "null"); /* the model has no such check */
    gp_strbuf_put(b, "},");
    /* The model's own plausibility check (gp_zhao_result): the ground can
     * only push. Clients should show this beside the curves. */
    gp_strbuf_put(b, "\"warnings\":[");
    if (r->min_stance_grf_vertical_N < 0.0) {
        gp_strbuf_printf(b, "{\"code\":\"implausible_ground_force\",\"message\":\"for these "
                            "inputs the model asks the ground to pull a stance foot (vertical GRF "
                            "%.3g %%BW at %.0f %% of the cycle): the curves are not physical; a "
                            "longer double support or a slower cadence is within the model's "
                            "range\"}",
                         gp_force_to_percent_bw(r->min_stance_grf_vertical_N, mass),
                         100.0 * r->min_stance_grf_at_fraction);
    }
    gp_strbuf_put(b, "],");

    gp_strbuf_put(b, "\"units\":{\"cycle_fraction\":\"1\",\"time_s\":\"s\",\"phase\":\"name\"");
    for (int i = 0; i < side_count(r); i++) {
        put_key(b, ",\"", SIDE[i].base, conv_suffix(SIDE[i].conv, norm), "\":\"");
        gp_strbuf_put(b, conv_unit(SIDE[i].conv, norm));
        gp_strbuf_put(b, "\"");
    }
    gp_strbuf_printf(b, ",\"grf_total_vertical_%s\":\"%s\",\"grf_total_anterior_%s\":\"%s\"},", fs,
              conv_unit(C_FORCE, norm), fs, conv_unit(C_FORCE, norm));

    gp_strbuf_put(b, "\"series\":{\"cycle_fraction\":");
    json_array(b, r->cycle_fraction, n, C_NONE, norm, mass);
    gp_strbuf_put(b, ",\"time_s\":");
    json_array(b, r->time_s, n, C_NONE, norm, mass);
    gp_strbuf_put(b, ",\"phase\":[");
    const char *pname = NULL; /* the phases come in runs: a name's length once a run */
    size_t plen = 0;
    for (size_t i = 0; i < n; i++) {
        if (i == 0 || r->phase[i] != r->phase[i - 1]) {
            pname = phase_name(r->phase[i]);
            plen = strlen(pname);
        }
        gp_strbuf_add(b, i ? ",\"" : "\"", i ? 2 : 1);
        gp_strbuf_add(b, pname, plen);
        gp_strbuf_add(b, "\"", 1);
    }
    gp_strbuf_put(b, "],\"left\":");
    json_side(b, r, &r->left, n, norm, mass);
    gp_strbuf_put(b, ",\"right\":");
    json_side(b, r, &r->right, n, norm, mass);
    for (int t = 0; t < 2; t++) {
        const char *dir = t ? "anterior" : "vertical";
        put_key(b, ",\"grf_total_", dir, fs, "\":");
        json_array(b, t ? r->grf_total_anterior_N : r->grf_total_vertical_N, n, C_FORCE, norm,
                   mass);
        if (r->band_level > 0.0) {
            put_key(b, ",\"grf_total_", dir, fs, "_lower\":");
            json_array(b, r->total_lower[t], n, C_FORCE, norm, mass);
            put_key(b, ",\"grf_total_", dir, fs, "_upper\":");
            json_array(b, r->total_upper[t], n, C_FORCE, norm, mass);
        }
    }
    gp_strbuf_put(b, "}}\n");
}

static void csv_value(gp_strbuf *b, enum conv c, gp_api_normalisation norm, double v,
                      double mass)
{
    gp_strbuf_put(b, ",");
    sb_num(b, conv_apply(c, norm, v, mass), SERIES_DIGITS);
}

/* "# key=value" lines first, as the project's other CSV documents (the
 * inverse dynamics' answer, the lab CSV it reads; docs/lab-data.md): the
 * model and its version and the three inputs, canonical SI (the body is
 * cached by the canonical inputs, so the units the client sent cannot be
 * in it). Then the header row and a row per sample. Columns: each series,
 * followed by its band (*_lower, *_upper) where the model gives one. */
static void render_csv(gp_strbuf *b, const gp_api_request *req, const gp_zhao_result *r)
{
    const gp_api_normalisation norm = req->normalisation;
    const double mass = req->input.body_mass_kg;
    const char *fs = conv_suffix(C_FORCE, norm);
    const int band = r->band_level > 0.0;
    static const char *const BAND[2] = {"_lower", "_upper"};
    const gp_model *m = gp_model_get(req->model);

    gp_strbuf_printf(b, "# model=%s\r\n# model_version=%s\r\n", m->name, m->version);
    gp_strbuf_printf(b, "# leg_length_m=%.9g\r\n# body_mass_kg=%.9g\r\n"
                        "# cadence_strides_per_s=%.9g\r\n",
                     req->input.leg_length_m, req->input.body_mass_kg,
                     req->input.cadence_strides_per_s);
    gp_strbuf_put(b, "cycle_fraction,time_s,phase");
    for (int side = 0; side < 2; side++)
        for (int i = 0; i < side_count(r); i++)
            for (int q = 0; q < (band ? 3 : 1); q++)
                gp_strbuf_printf(b, ",%s_%s_%s%s", side ? "right" : "left", SIDE[i].base,
                                 conv_suffix(SIDE[i].conv, norm), q ? BAND[q - 1] : "");
    for (int t = 0; t < 2; t++)
        for (int q = 0; q < (band ? 3 : 1); q++)
            gp_strbuf_printf(b, ",grf_total_%s_%s%s", t ? "anterior" : "vertical", fs,
                             q ? BAND[q - 1] : "");
    gp_strbuf_put(b, "\r\n");
    for (size_t k = 0; k < r->samples && !b->failed; k++) {
        sb_num(b, r->cycle_fraction[k], SERIES_DIGITS);
        gp_strbuf_put(b, ",");
        sb_num(b, r->time_s[k], SERIES_DIGITS);
        gp_strbuf_put(b, ",");
        gp_strbuf_put(b, phase_name(r->phase[k]));
        for (int side = 0; side < 2; side++) {
            const gp_zhao_side *s = side ? &r->right : &r->left;
            for (int i = 0; i < side_count(r); i++) {
                csv_value(b, SIDE[i].conv, norm, side_series(s, i)[k], mass);
                if (band) {
                    csv_value(b, SIDE[i].conv, norm, s->lower[i][k], mass);
                    csv_value(b, SIDE[i].conv, norm, s->upper[i][k], mass);
                }
            }
        }
        for (int t = 0; t < 2; t++) {
            csv_value(b, C_FORCE, norm, t ? r->grf_total_anterior_N[k] : r->grf_total_vertical_N[k],
                      mass);
            if (band) {
                csv_value(b, C_FORCE, norm, r->total_lower[t][k], mass);
                csv_value(b, C_FORCE, norm, r->total_upper[t][k], mass);
            }
        }
        gp_strbuf_put(b, "\r\n");
    }
}

gp_status gp_api_predict_render(const gp_api_request *req, gp_api_renderer fn,
                                const void *ctx, const char *what, char **out,
                                size_t *out_len, gp_api_error *err)
{
    gp_status st = gp_api_validate(req, err);
    if (st != GP_OK)
        return st;

    size_t nb = gp_gait_result_bytes(req->options.samples);
    void *storage = malloc(nb);
    if (storage == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "out of memory for %zu samples",
                         req->options.samples);
        return GP_ESIZE;
    }
    gp_zhao_result r;
    st = gp_gait_result_bind(&r, storage, nb, req->options.samples);
    if (st == GP_OK) {
        gp_field_error fe;
        memset(&fe, 0, sizeof fe);
        st = model_of(req)->predict(&req->input, &req->options, &r, &fe);
    }
    if (st != GP_OK) {
        free(storage);
        /* Validation passed, so any failure here is ours, not the client's. */
        gp_api_error_set(err, 500, "internal", NULL, "prediction failed: %s", gp_strerror(st));
        return st;
    }

    gp_strbuf b = {0};
    fn(&b, req, &r, ctx);
    free(storage);
    if (b.failed || b.p == NULL) {
        int numeric = b.failed == 2;
        free(b.p);
        if (numeric)
            gp_api_error_set(err, 500, "internal", NULL,
                             "prediction failed: a non-finite value in the output");
        else
            gp_api_error_set(err, 500, "internal", NULL, "out of memory while rendering the %s",
                             what);
        return numeric ? GP_ENUMERIC : GP_ESIZE;
    }
    *out = b.p;
    *out_len = b.len;
    return GP_OK;
}

static void render_csv_fn(gp_strbuf *b, const gp_api_request *req, const gp_zhao_result *r,
                          const void *ctx)
{
    (void)ctx;
    render_csv(b, req, r);
}

static void render_json_fn(gp_strbuf *b, const gp_api_request *req, const gp_zhao_result *r,
                           const void *ctx)
{
    (void)ctx;
    render_json(b, req, r);
}

gp_status gp_api_run(const gp_api_request *req, gp_api_format format, char **out,
                     size_t *out_len, gp_api_error *err)
{
    if (req == NULL || out == NULL || out_len == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: bad arguments");
        return GP_EINVAL;
    }
    return gp_api_predict_render(req, format == GP_API_FORMAT_CSV ? render_csv_fn : render_json_fn,
                                 NULL, "prediction", out, out_len, err);
}

size_t gp_api_mark_cached(char *doc, size_t len)
{
    const size_t n = sizeof CACHED_FALSE - 1, t = sizeof CACHED_TRUE - 1;
    if (doc == NULL || len < n || memcmp(doc, CACHED_FALSE, n) != 0)
        return len;
    /* "true" is a byte shorter than "false": the rest moves up one byte */
    memcpy(doc, CACHED_TRUE, t);
    memmove(doc + t, doc + n, len - n);
    doc[len - (n - t)] = '\0';
    return len - (n - t);
}

/* ---- keys and ETags --------------------------------------------------- */

gp_status gp_api_cache_key(const gp_api_request *req, gp_api_format format,
                           const char *model_version, char *buf, size_t len)
{
    if (req == NULL || buf == NULL || len == 0)
        return GP_EINVAL;
    int n = snprintf(buf, len,
                     "gaitpredict/%s;model=%s/%s;leg_length_m=%.17g;body_mass_kg=%.17g;"
                     "cadence_strides_per_s=%.17g;samples=%zu;double_support_fraction=%.17g;"
                     "variant=%s;normalisation=%s;format=%s;series_digits=%d;echo=shortest",
                     GP_API_VERSION, gp_model_get(req->model)->name,
                     model_version != NULL ? model_version : gp_model_get(req->model)->version,
                     req->input.leg_length_m, req->input.body_mass_kg,
                     req->input.cadence_strides_per_s, req->options.samples,
                     req->options.double_support_fraction, variant_name(req->options.variant),
                     norm_name(req->normalisation),
                     /* csv+inputs: the CSV with its "# key=value" lines (rows
                      * cached before them are not served any more) */
                     format == GP_API_FORMAT_CSV ? "csv+inputs" : "json",
                     SERIES_DIGITS);
    if (n < 0 || (size_t)n >= len) {
        buf[0] = '\0';
        return GP_ESIZE;
    }
    return GP_OK;
}

uint64_t gp_api_hash(const char *s)
{
    uint64_t h = 14695981039346656037ULL;
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        h ^= *p;
        h *= 1099511628211ULL;
    }
    return h;
}

void gp_api_etag(const char *key, char *buf, size_t len)
{
    if (buf == NULL || len == 0)
        return;
    snprintf(buf, len, "W/\"%016" PRIx64 "\"", gp_api_hash(key != NULL ? key : ""));
}

/** Compare one entity-tag with the weak comparison (W/ ignored). */
static int tag_equal(const char *a, size_t alen, const char *b)
{
    if (alen >= 2 && a[0] == 'W' && a[1] == '/') {
        a += 2;
        alen -= 2;
    }
    if (b[0] == 'W' && b[1] == '/')
        b += 2;
    return strlen(b) == alen && memcmp(a, b, alen) == 0;
}

int gp_api_etag_matches(const char *inm, const char *etag)
{
    if (inm == NULL || etag == NULL)
        return 0;
    const char *p = inm;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        const char *start = p;
        while (*p && *p != ',')
            p++;
        const char *end = p;
        while (end > start && (end[-1] == ' ' || end[-1] == '\t'))
            end--;
        size_t n = (size_t)(end - start);
        if (n == 1 && *start == '*')
            return 1;
        if (n > 0 && tag_equal(start, n, etag))
            return 1;
    }
    return 0;
}

/* ---- error bodies ----------------------------------------------------- */

/** Append s as a JSON string body (without quotes), escaping as needed. */
static void sb_json_escaped(gp_strbuf *b, const char *s)
{
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\')
            gp_strbuf_printf(b, "\\%c", *p);
        else if (*p < 0x20 || *p == 0x7f)
            gp_strbuf_printf(b, "\\u%04x", *p);
        else if (*p >= 0x80)
            gp_strbuf_put(b, "?"); /* never echo bytes that might not be UTF-8 */
        else {
            char c[2] = {(char)*p, 0};
            gp_strbuf_put(b, c);
        }
    }
}

/** A field name as a JSON string, or null for "". */
static void sb_json_field(gp_strbuf *b, const char *field)
{
    if (field != NULL && field[0] != '\0') {
        gp_strbuf_put(b, "\"");
        sb_json_escaped(b, field);
        gp_strbuf_put(b, "\"");
    } else {
        gp_strbuf_put(b, "null");
    }
}

char *gp_api_error_json(const gp_api_error *err, size_t *out_len)
{
    gp_strbuf b = {0};
    gp_strbuf_put(&b, "{\"error\":{\"code\":\"");
    sb_json_escaped(&b, err != NULL && err->code != NULL ? err->code : "internal");
    gp_strbuf_put(&b, "\",\"message\":\"");
    sb_json_escaped(&b, err != NULL ? err->message : "internal error");
    gp_strbuf_put(&b, "\",\"field\":");
    sb_json_field(&b, err != NULL ? err->field : "");
    /* every problem, the first included; one entry for a single problem */
    gp_strbuf_put(&b, ",\"errors\":[");
    const size_t n = err != NULL && err->n_items > 0 && err->n_items <= GP_API_ERRORS_MAX
                         ? err->n_items
                         : 0;
    for (size_t i = 0; i < (n > 0 ? n : 1); i++) {
        const char *code = n > 0 ? err->items[i].code : (err != NULL ? err->code : NULL);
        const char *field = n > 0 ? err->items[i].field : (err != NULL ? err->field : "");
        const char *msg = n > 0 ? err->items[i].message
                                : (err != NULL ? err->message : "internal error");
        gp_strbuf_put(&b, i ? ",{\"code\":\"" : "{\"code\":\"");
        sb_json_escaped(&b, code != NULL ? code : "internal");
        gp_strbuf_put(&b, "\",\"field\":");
        sb_json_field(&b, field);
        gp_strbuf_put(&b, ",\"message\":\"");
        sb_json_escaped(&b, msg);
        gp_strbuf_put(&b, "\"}");
    }
    gp_strbuf_put(&b, "]");
    if (n > 0 && err->n_dropped > 0)
        gp_strbuf_printf(&b, ",\"errors_not_listed\":%zu", err->n_dropped);
    gp_strbuf_put(&b, "}}\n");
    if (b.failed) {
        free(b.p);
        return NULL;
    }
    if (out_len != NULL)
        *out_len = b.len;
    return b.p;
}
