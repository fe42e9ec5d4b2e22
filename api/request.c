/**
 * @file request.c
 * @brief Request fields (JSON object or key/value strings) to a
 *        gp_api_request, and range errors in the client's own unit.
 *
 * Both parsers feed one accumulator (struct acc) through one setter per
 * field kind, so JSON, query strings and CLI flags obey the same rules.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "gp_api.h"
#include "gp_model.h"
#include "gp_units.h"
#include "json_body.h"

enum field_id {
    F_LEG_M = 0,
    F_LEG_CM,
    F_LEG_IN,
    F_MASS_KG,
    F_MASS_LB,
    F_CAD_SPM,
    F_CAD_SPS,
    F_SAMPLES,
    F_DS,
    F_VARIANT,
    F_NORM,
    F_MODEL,
    F_COUNT
};

enum field_kind { K_NUMBER, K_INTEGER, K_STRING };

static const struct field_def {
    const char *name;
    enum field_kind kind;
} FIELDS[F_COUNT] = {
    [F_LEG_M] = {"leg_length_m", K_NUMBER},
    [F_LEG_CM] = {"leg_length_cm", K_NUMBER},
    [F_LEG_IN] = {"leg_length_in", K_NUMBER},
    [F_MASS_KG] = {"body_mass_kg", K_NUMBER},
    [F_MASS_LB] = {"body_mass_lb", K_NUMBER},
    [F_CAD_SPM] = {"cadence_steps_per_min", K_NUMBER},
    [F_CAD_SPS] = {"cadence_strides_per_s", K_NUMBER},
    [F_SAMPLES] = {"samples", K_INTEGER},
    [F_DS] = {"double_support_fraction", K_NUMBER},
    [F_VARIANT] = {"variant", K_STRING},
    [F_NORM] = {"normalisation", K_STRING},
    [F_MODEL] = {"model", K_STRING},
};

/** Fields seen so far (per request, on the caller's stack). */
struct acc {
    int seen[F_COUNT];
    double num[F_COUNT];
    size_t samples;
    gp_zhao_variant variant;
    gp_api_normalisation norm;
    gp_model_id model;
};

void gp_api_error_set(gp_api_error *err, int http_status, const char *code,
                      const char *field, const char *fmt, ...)
{
    if (err == NULL)
        return;
    err->http_status = http_status;
    err->code = code;
    snprintf(err->field, sizeof err->field, "%s", field != NULL ? field : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    err->n_items = 0;
    err->n_dropped = 0;
}

/** err->message: the items' messages joined by "; " while they fit whole,
 *  then how many more there are. */
static void join_messages(gp_api_error *err)
{
    static const char MORE[] = "; and %zu more problem%s (see \"errors\")";
    const size_t reserve = sizeof MORE + 8;
    size_t used = 0, i = 0;
    err->message[0] = '\0';
    for (; i < err->n_items; i++) {
        const char *m = err->items[i].message;
        const size_t need = strlen(m) + (i ? 2 : 0);
        const int last = i + 1 == err->n_items && err->n_dropped == 0;
        if (i > 0 && used + need + (last ? 0 : reserve) >= sizeof err->message)
            break;
        used += (size_t)snprintf(err->message + used, sizeof err->message - used, "%s%s",
                                 i ? "; " : "", m);
        if (used >= sizeof err->message)
            return; /* the first alone fills it (truncated) */
    }
    const size_t more = err->n_items - i + err->n_dropped;
    if (more > 0)
        snprintf(err->message + used, sizeof err->message - used, MORE, more, more > 1 ? "s" : "");
}

void gp_api_error_add(gp_api_error *err, int http_status, const char *code,
                      const char *field, const char *fmt, ...)
{
    if (err == NULL)
        return;
    char msg[sizeof err->items[0].message];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (err->n_items == 0) {
        gp_api_error_set(err, http_status, code, field, "%s", msg);
    } else if (err->n_items == GP_API_ERRORS_MAX) {
        err->n_dropped++;
        join_messages(err);
        return;
    }
    gp_api_error_item *it = &err->items[err->n_items++];
    it->code = code;
    snprintf(it->field, sizeof it->field, "%s", field != NULL ? field : "");
    snprintf(it->message, sizeof it->message, "%s", msg);
    join_messages(err);
}

static double round_inward(double x, int up);

/** The accepted range of a numeric field in its own unit, as messages show it. */
static void field_range(int id, double *lo, double *hi, const char **unit)
{
    const double lmin = GP_ZHAO_LEG_LENGTH_MIN_M, lmax = GP_ZHAO_LEG_LENGTH_MAX_M;
    const double cmin = GP_ZHAO_CADENCE_MIN_STRIDES_PER_S;
    const double cmax = GP_ZHAO_CADENCE_MAX_STRIDES_PER_S;
    double a = 0.0, b = 0.0;
    const char *u = "";
    switch (id) {
    case F_LEG_M: a = lmin, b = lmax, u = "m"; break;
    case F_LEG_CM: a = lmin / gp_cm_to_m(1.0), b = lmax / gp_cm_to_m(1.0), u = "cm"; break;
    case F_LEG_IN: a = gp_m_to_in(lmin), b = gp_m_to_in(lmax), u = "in"; break;
    case F_MASS_KG: a = GP_ZHAO_BODY_MASS_MIN_KG, b = GP_ZHAO_BODY_MASS_MAX_KG, u = "kg"; break;
    case F_MASS_LB:
        a = gp_kg_to_lb(GP_ZHAO_BODY_MASS_MIN_KG), b = gp_kg_to_lb(GP_ZHAO_BODY_MASS_MAX_KG);
        u = "lb";
        break;
    case F_CAD_SPM:
        a = gp_strides_per_s_to_steps_per_min(cmin), b = gp_strides_per_s_to_steps_per_min(cmax);
        u = "steps/min";
        break;
    case F_CAD_SPS: a = cmin, b = cmax, u = "strides/s"; break;
    case F_SAMPLES: a = GP_ZHAO_SAMPLES_MIN, b = GP_API_SAMPLES_MAX, u = ""; break;
    case F_DS:
        a = GP_ZHAO_DOUBLE_SUPPORT_MIN, b = GP_ZHAO_DOUBLE_SUPPORT_MAX;
        u = "(fraction of the gait cycle)";
        break;
    default: break;
    }
    *lo = round_inward(a, 1);
    *hi = round_inward(b, 0);
    *unit = u;
}

/** "a number between 0.6 and 1.2 m" or "an integer between 3 and 10001". */
static void what_is_wanted(int id, char *buf, size_t len)
{
    double lo, hi;
    const char *unit;
    field_range(id, &lo, &hi, &unit);
    if (FIELDS[id].kind == K_INTEGER)
        snprintf(buf, len, "an integer between %.0f and %.0f", lo, hi);
    else
        snprintf(buf, len, "a number between %.6g and %.6g%s%s", lo, hi, unit[0] ? " " : "",
                 unit);
}

static int field_lookup(const char *name)
{
    for (int i = 0; i < F_COUNT; i++)
        if (strcmp(FIELDS[i].name, name) == 0)
            return i;
    return -1;
}

static gp_status unknown_field(const char *name, gp_api_error *err)
{
    /* Never echo an arbitrarily long name in full. */
    gp_api_error_add(err, 422, "unknown_field", name,
                     "unknown field '%.64s'; accepted: leg_length_m | leg_length_cm | "
                     "leg_length_in, body_mass_kg | body_mass_lb, cadence_steps_per_min | cadence_strides_per_s, "
                     "samples, double_support_fraction, variant, normalisation, model",
                     name);
    return GP_EINVAL;
}

static gp_status mark_seen(struct acc *a, int id, gp_api_error *err)
{
    if (a->seen[id]) {
        gp_api_error_add(err, 422, "duplicate_field", FIELDS[id].name,
                         "%s given more than once", FIELDS[id].name);
        return GP_EINVAL;
    }
    a->seen[id] = 1;
    return GP_OK;
}

static gp_status samples_range_error(double got, gp_api_error *err)
{
    gp_api_error_set(err, 422, "out_of_range", "samples",
                     "samples must be an integer between %d and %d (got %.17g)",
                     GP_ZHAO_SAMPLES_MIN, GP_API_SAMPLES_MAX, got);
    return GP_ERANGE;
}

static gp_status set_number(struct acc *a, int id, double v, gp_api_error *err)
{
    if (!isfinite(v)) {
        char want[96];
        what_is_wanted(id, want, sizeof want);
        gp_api_error_add(err, 422, "invalid_number", FIELDS[id].name, "%s must be %s",
                         FIELDS[id].name, want);
        return GP_ENOTFINITE;
    }
    a->num[id] = v;
    return GP_OK;
}

static gp_status set_integer(struct acc *a, long long v, gp_api_error *err)
{
    /* Anything beyond the cap is rejected now: no size_t overflow later. */
    if (v < GP_ZHAO_SAMPLES_MIN || v > GP_API_SAMPLES_MAX) {
        gp_api_error_add(err, 422, "out_of_range", "samples",
                         "samples must be an integer between %d and %d (got %lld)",
                         GP_ZHAO_SAMPLES_MIN, GP_API_SAMPLES_MAX, v);
        return GP_ERANGE;
    }
    a->samples = (size_t)v;
    return GP_OK;
}

static gp_status set_string(struct acc *a, int id, const char *s, gp_api_error *err)
{
    if (id == F_MODEL) {
        if (gp_model_from_name(s, &a->model) != GP_OK) {
            char names[128];
            gp_api_models(names, sizeof names);
            gp_api_error_add(err, 422, "invalid_value", "model",
                             "model must be one of: %s (got '%.32s')", names, s);
            return GP_EVARIANT;
        }
        return GP_OK;
    }
    if (id == F_VARIANT) {
        gp_zhao_variant v;
        if (gp_zhao_variant_from_name(s, &v) != GP_OK) {
            char names[128];
            gp_api_variants(names, sizeof names, 0);
            gp_api_error_add(err, 422, "invalid_value", "variant",
                             "variant must be one of: %s (got '%.32s')", names, s);
            return GP_EVARIANT;
        }
        a->variant = v;
        return GP_OK;
    }
    if (strcmp(s, "none") == 0) {
        a->norm = GP_API_NORM_NONE;
    } else if (strcmp(s, "body_mass") == 0) {
        a->norm = GP_API_NORM_BODY_MASS;
    } else {
        gp_api_error_add(err, 422, "invalid_value", "normalisation",
                         "normalisation must be one of: none, body_mass (got '%.32s')", s);
        return GP_EINVAL;
    }
    return GP_OK;
}

static void conflict(const char *a, const char *b, gp_api_error *err)
{
    gp_api_error_add(err, 422, "conflicting_fields", b, "give either %s or %s, not both", a, b);
}

/** A required quantity not given: the fields that give it, e.g. "body_mass_kg
 *  is required (or body_mass_lb): 30..250 kg = 66.1387..551.155 lb". */
static void missing(const char *what, const char *also, int first, int last,
                    gp_api_error *err)
{
    char ranges[128];
    size_t used = 0;
    ranges[0] = '\0';
    for (int id = first; id <= last && used < sizeof ranges; id++) {
        double lo, hi;
        const char *unit;
        field_range(id, &lo, &hi, &unit);
        int n = snprintf(ranges + used, sizeof ranges - used, "%s%.6g..%.6g %s",
                         id > first ? " = " : "", lo, hi, unit);
        if (n < 0)
            break;
        used += (size_t)n;
    }
    gp_api_error_add(err, 422, "missing_field", what, "%s is required%s%s%s: %s", what,
                     also ? " (or " : "", also ? also : "", also ? ")" : "", ranges);
}

/** Conflicts, missing fields (every one of them), unit conversion to SI.
 *  Writes *out on success; `failed`: problems found before (err holds them). */
static gp_status acc_finish(const struct acc *a, int failed, gp_api_request *out,
                            gp_api_error *err)
{
    if (a->seen[F_LEG_M] && a->seen[F_LEG_CM])
        conflict("leg_length_m", "leg_length_cm", err), failed = 1;
    if ((a->seen[F_LEG_M] || a->seen[F_LEG_CM]) && a->seen[F_LEG_IN])
        conflict(a->seen[F_LEG_M] ? "leg_length_m" : "leg_length_cm", "leg_length_in", err),
            failed = 1;
    if (a->seen[F_MASS_KG] && a->seen[F_MASS_LB])
        conflict("body_mass_kg", "body_mass_lb", err), failed = 1;
    if (a->seen[F_CAD_SPM] && a->seen[F_CAD_SPS])
        conflict("cadence_steps_per_min", "cadence_strides_per_s", err), failed = 1;
    if (!a->seen[F_LEG_M] && !a->seen[F_LEG_CM] && !a->seen[F_LEG_IN])
        missing("leg_length_m or leg_length_cm", "leg_length_in", F_LEG_M, F_LEG_IN, err),
            failed = 1;
    if (!a->seen[F_MASS_KG] && !a->seen[F_MASS_LB])
        missing("body_mass_kg", "body_mass_lb", F_MASS_KG, F_MASS_LB, err), failed = 1;
    if (!a->seen[F_CAD_SPM] && !a->seen[F_CAD_SPS])
        missing("cadence_steps_per_min or cadence_strides_per_s", NULL, F_CAD_SPM, F_CAD_SPS,
                err),
            failed = 1;
    if (failed)
        return GP_EINVAL;

    /* The options that only zhao2026 takes are refused for the others,
     * rather than silently ignored. */
    const gp_model_id model = a->seen[F_MODEL] ? a->model : GP_MODEL_DEFAULT;
    const gp_model *m = gp_model_get(model);
    static const int ZHAO_ONLY[] = {F_DS, F_VARIANT};
    if (!m->takes_zhao_options)
        for (size_t k = 0; k < sizeof ZHAO_ONLY / sizeof *ZHAO_ONLY; k++)
            if (a->seen[ZHAO_ONLY[k]]) {
                const int id = ZHAO_ONLY[k];
                gp_api_error_add(err, 422, "invalid_value", FIELDS[id].name,
                                 "%s applies only to model %s (this request's model is %s)",
                                 FIELDS[id].name, GP_ZHAO_MODEL_NAME, m->name);
                return GP_EINVAL;
            }
    gp_api_request r;
    memset(&r, 0, sizeof r);
    r.model = model;
    r.options = gp_zhao_options_default();
    if (a->seen[F_LEG_CM]) {
        r.leg_length_unit = GP_API_LEN_CM;
        r.leg_length_sent = a->num[F_LEG_CM];
        r.input.leg_length_m = gp_cm_to_m(a->num[F_LEG_CM]);
    } else if (a->seen[F_LEG_IN]) {
        r.leg_length_unit = GP_API_LEN_IN;
        r.leg_length_sent = a->num[F_LEG_IN];
        r.input.leg_length_m = gp_in_to_m(a->num[F_LEG_IN]);
    } else {
        r.leg_length_unit = GP_API_LEN_M;
        r.leg_length_sent = a->num[F_LEG_M];
        r.input.leg_length_m = a->num[F_LEG_M];
    }
    if (a->seen[F_MASS_LB]) {
        r.mass_unit = GP_API_MASS_LB;
        r.body_mass_sent = a->num[F_MASS_LB];
        r.input.body_mass_kg = gp_lb_to_kg(a->num[F_MASS_LB]);
    } else {
        r.mass_unit = GP_API_MASS_KG;
        r.body_mass_sent = a->num[F_MASS_KG];
        r.input.body_mass_kg = a->num[F_MASS_KG];
    }
    if (a->seen[F_CAD_SPM]) {
        r.cadence_unit = GP_API_CAD_STEPS_PER_MIN;
        r.cadence_sent = a->num[F_CAD_SPM];
        r.input.cadence_strides_per_s = gp_steps_per_min_to_strides_per_s(a->num[F_CAD_SPM]);
    } else {
        r.cadence_unit = GP_API_CAD_STRIDES_PER_S;
        r.cadence_sent = a->num[F_CAD_SPS];
        r.input.cadence_strides_per_s = a->num[F_CAD_SPS];
    }
    if (a->seen[F_SAMPLES])
        r.options.samples = a->samples;
    if (a->seen[F_DS])
        r.options.double_support_fraction = a->num[F_DS];
    if (a->seen[F_VARIANT])
        r.options.variant = a->variant;
    if (a->seen[F_NORM])
        r.normalisation = a->norm;
    *out = r;
    return GP_OK;
}

/** What a JSON value is, for "(got ...)": "null", "a string", the number. */
static void describe_json(const json_t *v, char *buf, size_t len)
{
    if (json_is_null(v))
        snprintf(buf, len, "null");
    else if (json_is_true(v))
        snprintf(buf, len, "true");
    else if (json_is_false(v))
        snprintf(buf, len, "false");
    else if (json_is_string(v))
        snprintf(buf, len, "a string");
    else if (json_is_object(v))
        snprintf(buf, len, "an object");
    else if (json_is_array(v))
        snprintf(buf, len, "an array");
    else if (json_is_number(v))
        snprintf(buf, len, "%.10g", json_number_value(v));
    else
        snprintf(buf, len, "something else");
}

/** A field of the wrong JSON type (got: what came, or NULL): unit and range. */
static gp_status wrong_type(int id, const char *got, gp_api_error *err)
{
    char want[96];
    if (FIELDS[id].kind == K_STRING)
        snprintf(want, sizeof want, "a string");
    else
        what_is_wanted(id, want, sizeof want);
    if (got != NULL)
        gp_api_error_add(err, 422, "invalid_type", FIELDS[id].name, "%s must be %s (got %s)",
                         FIELDS[id].name, want, got);
    else
        gp_api_error_add(err, 422, "invalid_type", FIELDS[id].name, "%s must be %s",
                         FIELDS[id].name, want);
    return GP_EINVAL;
}

json_t *gp_api_json_load(const char *body, size_t len, int quote_parser_text,
                         gp_api_error *err)
{
    json_error_t jerr;
    json_t *root = json_loadb(body, len, JSON_REJECT_DUPLICATES, &jerr);
    if (root == NULL) {
        if (quote_parser_text)
            gp_api_error_set(err, 400, "malformed_json", NULL,
                             "malformed JSON at line %d, column %d: %.120s", jerr.line,
                             jerr.column, jerr.text);
        else
            gp_api_error_set(err, 400, "malformed_json", NULL,
                             "malformed JSON, or a duplicate key, at line %d, column %d",
                             jerr.line, jerr.column);
    }
    return root;
}

gp_status gp_api_parse_json(const char *body, size_t len, gp_api_request *out,
                            gp_api_error *err)
{
    if (body == NULL || out == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: no body");
        return GP_EINVAL;
    }
    gp_api_error scratch;
    if (err == NULL)
        err = &scratch;
    /* never quote the parser's text: a body may carry a patient reference */
    json_t *root = gp_api_json_load(body, len, 0, err);
    if (root == NULL)
        return GP_EINVAL;
    gp_status st = GP_OK;
    if (!json_is_object(root)) {
        gp_api_error_set(err, 422, "invalid_body", NULL,
                         "the body must be a JSON object with the prediction's fields");
        st = GP_EINVAL;
        goto done;
    }
    struct acc a;
    memset(&a, 0, sizeof a);
    const char *key;
    json_t *val;
    /* A value of the wrong type is listed and the next field read, so that
     * every such field, and every missing one, is reported at once. */
    int failed = 0;
    err->n_items = 0;
    json_object_foreach(root, key, val) {
        int id = field_lookup(key);
        if (id < 0) {
            unknown_field(key, err);
            failed = 1;
            continue;
        }
        if (mark_seen(&a, id, err) != GP_OK) { /* cannot happen: duplicates are malformed */
            failed = 1;
            continue;
        }
        char got[48];
        describe_json(val, got, sizeof got);
        switch (FIELDS[id].kind) {
        case K_NUMBER:
            if (!json_is_number(val)) {
                failed = 1;
                wrong_type(id, got, err);
                continue;
            }
            st = set_number(&a, id, json_number_value(val), err);
            break;
        case K_INTEGER:
            if (!json_is_integer(val)) {
                failed = 1;
                wrong_type(id, got, err);
                continue;
            }
            st = set_integer(&a, (long long)json_integer_value(val), err);
            break;
        case K_STRING:
            if (!json_is_string(val)) {
                failed = 1;
                wrong_type(id, got, err);
                continue;
            }
            st = set_string(&a, id, json_string_value(val), err);
            break;
        }
        if (st != GP_OK)
            failed = 1;
    }
    st = acc_finish(&a, failed, out, err);
done:
    json_decref(root);
    return st;
}

/** A complete decimal number, nothing before or after it. */
static int parse_double(const char *s, double *out)
{
    if (s == NULL || *s == '\0' || *s == ' ' || *s == '\t' || *s == '\n')
        return 0;
    /* strtod also accepts hex floats, "inf" and "nan": only plain decimals. */
    for (const char *p = s; *p; p++)
        if (!strchr("0123456789+-.eE", *p))
            return 0;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (*end != '\0' || errno == ERANGE)
        return 0;
    *out = v;
    return 1;
}

static int parse_integer(const char *s, long long *out)
{
    if (s == NULL || *s == '\0')
        return 0;
    const char *p = s;
    if (*p == '-' || *p == '+')
        p++;
    if (*p == '\0')
        return 0;
    for (const char *q = p; *q; q++)
        if (*q < '0' || *q > '9')
            return 0;
    char *end;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (*end != '\0')
        return 0;
    if (errno == ERANGE) /* clamp: still out of range, reported as such */
        v = (s[0] == '-') ? -1 : GP_API_SAMPLES_MAX + 1LL;
    *out = v;
    return 1;
}

/** What a query-string field wants, for its error messages. */
static void kv_wanted(int id, char *buf, size_t len)
{
    if (FIELDS[id].kind == K_STRING)
        snprintf(buf, len, "a name");
    else
        what_is_wanted(id, buf, len);
}

gp_status gp_api_parse_kv(const gp_api_kv *pairs, size_t n, gp_api_request *out,
                          gp_api_error *err)
{
    if ((pairs == NULL && n > 0) || out == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: no fields");
        return GP_EINVAL;
    }
    gp_api_error scratch;
    if (err == NULL)
        err = &scratch;
    struct acc a;
    memset(&a, 0, sizeof a);
    /* as gp_api_parse_json: every unreadable value and missing field at once */
    int failed = 0;
    err->n_items = 0;
    for (size_t i = 0; i < n; i++) {
        const char *key = pairs[i].key != NULL ? pairs[i].key : "";
        const char *val = pairs[i].value;
        int id = field_lookup(key);
        if (id < 0) {
            unknown_field(key, err);
            failed = 1;
            continue;
        }
        gp_status st = mark_seen(&a, id, err);
        if (st != GP_OK) {
            failed = 1;
            continue;
        }
        char want[96]; /* what the field wants: written only for a message */
        if (val == NULL || *val == '\0') {
            kv_wanted(id, want, sizeof want);
            gp_api_error_add(err, 422, "invalid_type", FIELDS[id].name, "%s needs a value: %s",
                             FIELDS[id].name, want);
            failed = 1;
            continue;
        }
        switch (FIELDS[id].kind) {
        case K_NUMBER: {
            double v;
            if (!parse_double(val, &v)) {
                kv_wanted(id, want, sizeof want);
                gp_api_error_add(err, 422, "invalid_number", FIELDS[id].name,
                                 "%s must be %s, written as a decimal (got '%.32s')",
                                 FIELDS[id].name, want, val);
                failed = 1;
                continue;
            }
            st = set_number(&a, id, v, err);
            break;
        }
        case K_INTEGER: {
            long long v;
            if (!parse_integer(val, &v)) {
                char got[48];
                snprintf(got, sizeof got, "'%.32s'", val);
                wrong_type(id, got, err);
                failed = 1;
                continue;
            }
            st = set_integer(&a, v, err);
            break;
        }
        case K_STRING:
            st = set_string(&a, id, val, err);
            break;
        }
        if (st != GP_OK)
            failed = 1;
    }
    return acc_finish(&a, failed, out, err);
}

void gp_api_models(char *buf, size_t len)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < GP_MODEL_COUNT && used < len; i++)
        used += (size_t)snprintf(buf + used, len - used, "%s%s", i ? ", " : "",
                                 gp_model_get((gp_model_id)i)->name);
}

gp_status gp_api_models_json(char *buf, size_t len)
{
    size_t used = (size_t)snprintf(buf, len, "[");
    for (int i = 0; i < GP_MODEL_COUNT && used < len; i++) {
        const gp_model *m = gp_model_get((gp_model_id)i);
        used += (size_t)snprintf(buf + used, len - used,
                                 "%s{\"name\":\"%s\",\"version\":\"%s\",\"default\":%s,"
                                 "\"summary\":\"%s\",\"accuracy\":\"%s\"}",
                                 i ? "," : "", m->name, m->version,
                                 i == GP_MODEL_DEFAULT ? "true" : "false", m->summary,
                                 gp_api_model_accuracy((gp_model_id)i));
    }
    if (used < len)
        used += (size_t)snprintf(buf + used, len - used, "]");
    return used < len ? GP_OK : GP_ESIZE;
}

void gp_api_variants(char *buf, size_t len, int json)
{
    if (buf == NULL || len == 0)
        return;
    size_t n = 0;
    buf[0] = '\0';
    if (json)
        n += (size_t)snprintf(buf, len, "[");
    for (int v = 0; v < GP_ZHAO_VARIANT_COUNT && n < len; v++) {
        const char *name = gp_zhao_variant_name((gp_zhao_variant)v);
        if (name == NULL)
            continue;
        int k = snprintf(buf + n, len - n, json ? "%s\"%s\"" : "%s%s",
                         n > (json ? 1u : 0u) ? (json ? "," : ", ") : "", name);
        if (k < 0)
            break;
        n += (size_t)k;
    }
    if (json && n < len)
        snprintf(buf + n, len - n, "]");
}

/* ---- range errors in the client's unit ---------------------------------- */

static int starts_with(const char *s, const char *prefix)
{
    return s != NULL && strncmp(s, prefix, strlen(prefix)) == 0;
}

/**
 * Turn the core's canonical SI field error into one naming the field the
 * client sent, in its unit. Conversions go through gp_units.h only.
 */

/* A limit shown in the client's unit (e.g. 0.6 m = 23.62204724 in) rounded
 * to 6 significant digits towards the inside of the range, so that the value
 * a message shows is one the API accepts; exact limits stay as they are. */
static double round_inward(double x, int up)
{
    if (!(x != 0.0) || !isfinite(x))
        return x;
    const double scale = pow(10.0, 5.0 - floor(log10(fabs(x))));
    const double y = x * scale, r = round(y);
    if (fabs(y - r) < 1e-6)
        return r / scale;
    return (up ? ceil(y) : floor(y)) / scale;
}

static void convert_field_error(const gp_api_request *req, gp_status st,
                                const gp_field_error *fe, gp_api_error *err)
{
    const char *name = fe->field != NULL ? fe->field : "input";
    const char *unit = fe->unit != NULL ? fe->unit : "";
    double lo = fe->min, hi = fe->max, got = fe->value;
    int integer = 0;

    if (starts_with(name, "leg_length")) {
        if (req->leg_length_unit == GP_API_LEN_CM) {
            double m_per_cm = gp_cm_to_m(1.0);
            name = "leg_length_cm";
            unit = " cm";
            lo /= m_per_cm;
            hi /= m_per_cm;
        } else if (req->leg_length_unit == GP_API_LEN_IN) {
            name = "leg_length_in";
            unit = " in";
            lo = gp_m_to_in(lo);
            hi = gp_m_to_in(hi);
        } else {
            name = "leg_length_m";
            unit = " m";
        }
        got = req->leg_length_sent;
    } else if (starts_with(name, "body_mass")) {
        if (req->mass_unit == GP_API_MASS_LB) {
            name = "body_mass_lb";
            unit = " lb";
            lo = gp_kg_to_lb(lo);
            hi = gp_kg_to_lb(hi);
            got = req->body_mass_sent;
        } else {
            name = "body_mass_kg";
            unit = " kg";
            got = req->input.body_mass_kg;
        }
    } else if (starts_with(name, "cadence")) {
        if (req->cadence_unit == GP_API_CAD_STEPS_PER_MIN) {
            name = "cadence_steps_per_min";
            unit = " steps/min";
            lo = gp_strides_per_s_to_steps_per_min(lo);
            hi = gp_strides_per_s_to_steps_per_min(hi);
        } else {
            name = "cadence_strides_per_s";
            unit = " strides/s";
        }
        got = req->cadence_sent;
    } else if (starts_with(name, "samples")) {
        name = "samples";
        unit = "";
        integer = 1;
        if (hi > GP_API_SAMPLES_MAX)
            hi = GP_API_SAMPLES_MAX;
        got = (double)req->options.samples;
    } else if (starts_with(name, "double_support")) {
        name = "double_support_fraction";
        unit = " (fraction of the gait cycle)";
        got = req->options.double_support_fraction;
    } else if (starts_with(name, "variant")) {
        char names[128];
        gp_api_variants(names, sizeof names, 0);
        gp_api_error_set(err, 422, "invalid_value", "variant", "variant must be one of: %s",
                         names);
        return;
    }
    /* Otherwise a field this layer does not know: the core's own words. */

    if (st == GP_ENOTFINITE) {
        gp_api_error_set(err, 422, "invalid_number", name,
                         "%s must be a finite number between %.6g and %.6g%s%s", name,
                         round_inward(lo, 1), round_inward(hi, 0),
                         unit[0] == ' ' || unit[0] == '\0' ? "" : " ", unit);
        return;
    }
    if (integer)
        gp_api_error_set(err, 422, "out_of_range", name,
                         "%s must be an integer between %.0f and %.0f (got %.17g)", name, lo, hi,
                         got);
    else
        gp_api_error_set(err, 422, "out_of_range", name,
                         "%s must be between %.6g and %.6g%s%s (got %.10g)", name,
                         round_inward(lo, 1), round_inward(hi, 0),
                         unit[0] == ' ' || unit[0] == '\0' ? "" : " ", unit, got);
}

gp_status gp_api_validate(const gp_api_request *req, gp_api_error *err)
{
    if (req == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: no request");
        return GP_EINVAL;
    }
    gp_field_error fe;
    memset(&fe, 0, sizeof fe);
    const gp_model *m = gp_model_get(req->model);
    if (m == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: no model %d", (int)req->model);
        return GP_EINVAL;
    }
    gp_status st = m->validate(&req->input, &req->options, &fe);
    if (st == GP_OK) {
        if (req->options.samples > GP_API_SAMPLES_MAX)
            return samples_range_error((double)req->options.samples, err);
        return GP_OK;
    }
    if (st == GP_EINVAL && fe.field == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: %s", gp_strerror(st));
        return st;
    }
    convert_field_error(req, st, &fe, err);
    return st;
}
