/**
 * @file lab_compare.c
 * @brief POST /v1/comparisons: measured (or computed) series over the gait
 *        cycle against the Zhao prediction for the same leg length, mass
 *        and cadence: RMSE, rRMSE, Pearson rho (Zhao 2026 eq. 17-19,
 *        gp_agreement_compute) and the size and timing of peak differences.
 *
 * The prediction is computed on a fine grid (1001 points) and interpolated,
 * periodically, at the client's % cycle points. A side's cycle starts at its
 * own heel strike: for "right" the prediction is shifted by the right heel
 * strike's fraction of the (left-heel-strike based) predicted cycle.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "gp_lab_api.h"
#include "gp_stats.h"
#include "gp_units.h"
#include "gp_model.h"
#include "gp_zhao.h"
#include "json_body.h"

#define PRED_SAMPLES 1001
#define NAME_MAX_LEN 64

enum conv { C_ANGLE_DEG, C_ANGLE_RAD, C_MOMENT, C_MOMENT_KG, C_FORCE, C_FORCE_BW };

static const struct unit_def {
    const char *suffix;
    enum conv conv;
    const char *si; /* the series' SI unit (gp_gait_side_series_unit) it applies to */
    const char *unit;
} UNITS[] = {
    {"deg", C_ANGLE_DEG, "rad", "deg"},   {"rad", C_ANGLE_RAD, "rad", "rad"},
    {"Nm", C_MOMENT, "N*m", "N*m"},       {"Nm_per_kg", C_MOMENT_KG, "N*m", "N*m/kg"},
    {"N", C_FORCE, "N", "N"},             {"percent_bw", C_FORCE_BW, "N", "%BW"},
};
#define N_UNITS (sizeof UNITS / sizeof UNITS[0])

static double conv_apply(enum conv c, double v, double mass)
{
    switch (c) {
    case C_ANGLE_DEG: return gp_rad_to_deg(v);
    case C_MOMENT_KG: return gp_moment_per_kg(v, mass);
    case C_FORCE_BW: return gp_force_to_percent_bw(v, mass);
    default: return v;
    }
}

/** "knee_extensor_moment_Nm" -> series 3, unit "Nm"; -1 if not a predicted variable. */
static int variable_lookup(const char *name, const struct unit_def **unit)
{
    for (size_t i = 0; i < GP_ZHAO_SIDE_SERIES; i++) {
        const char *base = gp_gait_side_series_name(i);
        size_t bl = strlen(base);
        if (strncmp(name, base, bl) != 0 || name[bl] != '_')
            continue;
        for (size_t u = 0; u < N_UNITS; u++)
            if (strcmp(name + bl + 1, UNITS[u].suffix) == 0 &&
                strcmp(UNITS[u].si, gp_gait_side_series_unit(i)) == 0) {
                *unit = &UNITS[u];
                return (int)i;
            }
        return -2; /* right variable, unit not accepted */
    }
    return -1;
}

static json_t *num(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

/** Read an array of numbers (null = missing, NaN) of at most cap values. */
static gp_status read_array(const char *name, const json_t *a, double **out, size_t *n,
                            gp_api_error *err)
{
    if (!json_is_array(a)) {
        gp_api_error_set(err, 422, "wrong_type", name,
                         "series.%s must be an array of numbers (null for a missing value)",
                         name);
        return GP_EINVAL;
    }
    size_t len = json_array_size(a);
    if (len < 3 || len > GP_LAB_API_MAX_POINTS) {
        gp_api_error_set(err, 422, "out_of_range", name,
                         "series.%s has %zu values; between 3 and %d are accepted", name, len,
                         GP_LAB_API_MAX_POINTS);
        return GP_ERANGE;
    }
    double *v = malloc(len * sizeof *v);
    if (v == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "out of memory");
        return GP_ESIZE;
    }
    for (size_t i = 0; i < len; i++) {
        const json_t *x = json_array_get(a, i);
        if (json_is_null(x)) {
            v[i] = NAN;
        } else if (json_is_number(x)) {
            v[i] = json_number_value(x);
        } else {
            gp_api_error_set(err, 422, "wrong_type", name,
                             "series.%s[%zu] is not a number (null marks a missing value)",
                             name, i);
            free(v);
            return GP_EINVAL;
        }
    }
    *out = v;
    *n = len;
    return GP_OK;
}

/** Periodic linear interpolation of a predicted series at cycle fraction f. */
static double pred_at(const double *y, size_t samples, double f)
{
    f -= floor(f);
    double pos = f * (double)(samples - 1);
    size_t i = (size_t)pos;
    if (i >= samples - 1)
        return y[samples - 1];
    double w = pos - (double)i;
    return y[i] * (1.0 - w) + y[i + 1] * w;
}

typedef struct extreme {
    double value, at;
} extreme;

static json_t *extreme_json(extreme e)
{
    return json_pack("{s:o,s:o}", "value", num(e.value), "percent_cycle", num(e.at));
}

/** Max (sign +1) or min (sign -1) of a series over finite pairs. */
static extreme find_extreme(const double *y, const double *other, const double *x, size_t n,
                            int sign)
{
    extreme e = {NAN, NAN};
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(y[i]) || !isfinite(other[i]))
            continue;
        if (!isfinite(e.value) || (sign > 0 ? y[i] > e.value : y[i] < e.value)) {
            e.value = y[i];
            e.at = x[i];
        }
    }
    return e;
}

static json_t *peak_json(const double *meas, const double *pred, const double *x, size_t n,
                         int sign)
{
    extreme m = find_extreme(meas, pred, x, n, sign);
    extreme p = find_extreme(pred, meas, x, n, sign);
    return json_pack("{s:o,s:o,s:o,s:o}", "measured", extreme_json(m), "predicted",
                     extreme_json(p), "difference", num(p.value - m.value),
                     "timing_difference_percent", num(p.at - m.at));
}

/** One variable's entry; NULL with *err on failure. */
static json_t *compare_one(const char *name, const struct unit_def *u, const double *x,
                           const double *meas, const double *pred, size_t n, gp_api_error *err)
{
    gp_agreement ag;
    gp_status st = gp_agreement_compute(pred, meas, n, &ag);
    if (st == GP_ESIZE) {
        gp_api_error_set(err, 422, "too_few_values", name,
                         "series.%s has fewer than 3 values that are numbers", name);
        return NULL;
    }
    if (st != GP_OK) {
        gp_api_error_set(err, 422, "constant_series", name,
                         "series.%s is constant over the cycle: no correlation can be computed",
                         name);
        return NULL;
    }
    /* The largest difference (predicted - measured) in each direction and in size. */
    extreme hi = {NAN, NAN}, lo = {NAN, NAN};
    for (size_t i = 0; i < n; i++) {
        double d = pred[i] - meas[i];
        if (!isfinite(d))
            continue;
        if (!isfinite(hi.value) || d > hi.value)
            hi = (extreme){d, x[i]};
        if (!isfinite(lo.value) || d < lo.value)
            lo = (extreme){d, x[i]};
    }
    extreme big = fabs(hi.value) >= fabs(lo.value) ? hi : lo;
    return json_pack(
        "{s:s,s:s,s:I,s:o,s:o,s:o,s:o,s:o,s:o,s:o,s:o,s:o,s:o}", "name", name, "unit", u->unit,
        "n", (json_int_t)ag.n, "rmse", num(ag.rmse), "rrmse_percent", num(100.0 * ag.rrmse),
        "rrmse_offset_removed_percent", num(100.0 * ag.rrmse_offset_removed), "rho",
        num(ag.rho), "mean_difference", num(ag.mean_difference), "largest_difference",
        extreme_json(big), "largest_over", extreme_json(hi), "largest_under", extreme_json(lo),
        "peak", peak_json(meas, pred, x, n, 1), "trough", peak_json(meas, pred, x, n, -1));
}

gp_status gp_lab_api_compare(const char *body, size_t len, char **out, size_t *out_len,
                             gp_api_error *err)
{
    if (body == NULL || out == NULL || out_len == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: bad arguments");
        return GP_EINVAL;
    }
    json_t *root = gp_api_json_load(body, len, 1, err);
    if (root == NULL)
        return GP_EINVAL;
    gp_status st = GP_EINVAL;
    json_t *person = NULL, *doc = NULL, *vars = NULL, *skipped = NULL, *predicted = NULL;
    double *x = NULL, *meas = NULL, *pred = NULL;
    void *store = NULL;
    char *person_text = NULL;
    if (!json_is_object(root)) {
        gp_api_error_set(err, 422, "invalid_body", NULL,
                         "the body must be a JSON object: the person's leg length, mass and "
                         "cadence and \"series\"");
        goto done;
    }
    /* Split: the person's fields go through the prediction's own parser. */
    json_t *series = NULL;
    const char *side = "left";
    person = json_object();
    const char *key;
    json_t *val;
    json_object_foreach(root, key, val) {
        if (strcmp(key, "series") == 0 || strcmp(key, "measured") == 0) {
            if (series != NULL) {
                gp_api_error_set(err, 422, "conflicting_fields", key,
                                 "give the measured curves once, as \"series\" or \"measured\"");
                goto done;
            }
            series = val;
        } else if (strcmp(key, "side") == 0) {
            if (!json_is_string(val) || (strcmp(json_string_value(val), "left") != 0 &&
                                         strcmp(json_string_value(val), "right") != 0)) {
                gp_api_error_set(err, 422, "invalid_value", "side",
                                 "side must be \"left\" or \"right\" (whose heel strike starts "
                                 "the measured cycle)");
                goto done;
            }
            side = json_string_value(val);
        } else if (strcmp(key, "samples") == 0) {
            gp_api_error_set(err, 422, "unknown_field", "samples",
                             "samples does not apply: the prediction is taken at the points of "
                             "series.percent_cycle");
            goto done;
        } else {
            json_object_set(person, key, val);
        }
    }
    if (series == NULL || !json_is_object(series)) {
        gp_api_error_set(err, 422, series == NULL ? "missing_field" : "wrong_type", "series",
                         "\"series\" must be an object of arrays: {\"percent_cycle\": [0, ..., "
                         "100], \"knee_flexion_deg\": [...], ...}");
        goto done;
    }
    person_text = json_dumps(person, JSON_COMPACT);
    if (person_text == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "out of memory");
        goto done;
    }
    gp_api_request req;
    if ((st = gp_api_parse_json(person_text, strlen(person_text), &req, err)) != GP_OK ||
        (st = gp_api_validate(&req, err)) != GP_OK)
        goto done;
    st = GP_EINVAL;

    /* The x axis. */
    size_t n = 0;
    const json_t *px = json_object_get(series, "percent_cycle");
    if (px != NULL) {
        if ((st = read_array("percent_cycle", px, &x, &n, err)) != GP_OK)
            goto done;
        st = GP_EINVAL;
        for (size_t i = 0; i < n; i++) {
            if (!isfinite(x[i]) || x[i] < 0.0 || x[i] > 100.0 || (i > 0 && x[i] <= x[i - 1])) {
                gp_api_error_set(err, 422, "out_of_range", "percent_cycle",
                                 "series.percent_cycle[%zu] must be a number in 0..100 greater "
                                 "than the one before it",
                                 i);
                goto done;
            }
        }
    }

    /* The prediction, on a fine grid. */
    req.options.samples = PRED_SAMPLES;
    gp_zhao_result res;
    size_t bytes = gp_gait_result_bytes(PRED_SAMPLES);
    store = malloc(bytes);
    gp_field_error fe;
    if (store == NULL || gp_gait_result_bind(&res, store, bytes, PRED_SAMPLES) != GP_OK ||
        gp_model_get(req.model)->predict(&req.input, &req.options, &res, &fe) != GP_OK) {
        gp_api_error_set(err, 500, "internal", NULL, "the prediction failed");
        goto done;
    }
    const int right = strcmp(side, "right") == 0;
    const double shift = right ? res.events.right_heel_strike : res.events.left_heel_strike;
    const gp_zhao_side *zs = right ? &res.right : &res.left;
    const double mass = req.input.body_mass_kg;

    vars = json_array();
    skipped = json_array();
    predicted = json_object();
    size_t n_series = 0;
    json_object_foreach(series, key, val) {
        if (strcmp(key, "percent_cycle") == 0)
            continue;
        if (++n_series > GP_LAB_API_MAX_SERIES) {
            gp_api_error_set(err, 422, "too_many_fields", key,
                             "at most %d series can be compared at once", GP_LAB_API_MAX_SERIES);
            goto done;
        }
        const struct unit_def *u = NULL;
        int idx = variable_lookup(key, &u);
        if (idx < 0) {
            json_array_append_new(
                skipped, json_pack("{s:s,s:s}", "name", key, "reason",
                                   idx == -2 ? "unit not accepted for this variable (deg or rad; "
                                               "Nm or Nm_per_kg; N or percent_bw)"
                                             : "the prediction has no such variable"));
            continue;
        }
        size_t m = 0;
        free(meas);
        meas = NULL;
        if ((st = read_array(key, val, &meas, &m, err)) != GP_OK)
            goto done;
        st = GP_EINVAL;
        if (x == NULL) { /* evenly over 0..100 inclusive */
            x = malloc(m * sizeof *x);
            if (x == NULL) {
                gp_api_error_set(err, 500, "internal", NULL, "out of memory");
                goto done;
            }
            for (size_t i = 0; i < m; i++)
                x[i] = 100.0 * (double)i / (double)(m - 1);
            n = m;
        }
        if (m != n) {
            gp_api_error_set(err, 422, "length_mismatch", key,
                             "series.%s has %zu values but percent_cycle has %zu", key, m, n);
            goto done;
        }
        free(pred);
        pred = malloc(n * sizeof *pred);
        if (pred == NULL) {
            gp_api_error_set(err, 500, "internal", NULL, "out of memory");
            goto done;
        }
        const double *y = gp_gait_side_series(zs, (size_t)idx);
        json_t *pa = json_array();
        for (size_t i = 0; i < n; i++) {
            pred[i] = conv_apply(u->conv, pred_at(y, PRED_SAMPLES, x[i] / 100.0 + shift), mass);
            json_array_append_new(pa, num(pred[i]));
        }
        json_object_set_new(predicted, key, pa);
        json_t *one = compare_one(key, u, x, meas, pred, n, err);
        if (one == NULL)
            goto done;
        json_array_append_new(vars, one);
    }
    if (json_array_size(vars) == 0) {
        gp_api_error_set(err, 422, "no_comparable_series", "series",
                         "no series names a predicted variable with its unit, e.g. "
                         "knee_flexion_deg, hip_extensor_moment_Nm, ankle_plantarflexor_moment_"
                         "Nm_per_kg, grf_vertical_percent_bw");
        goto done;
    }
    json_t *xa = json_array();
    for (size_t i = 0; i < n; i++)
        json_array_append_new(xa, json_real(x[i]));
    json_object_set_new(predicted, "percent_cycle", xa);
    doc = json_pack("{s:s,s:{s:s,s:s},s:{s:f,s:f,s:f},s:s,s:s,s:I,s:O,s:O,s:O}", "api_version",
                    GP_API_VERSION, "model", "name", gp_model_get(req.model)->name, "version",
                    gp_model_get(req.model)->version, "input", "leg_length_m", req.input.leg_length_m,
                    "body_mass_kg", req.input.body_mass_kg, "cadence_strides_per_s",
                    req.input.cadence_strides_per_s, "side", side, "cycle_start",
                    right ? "right_heel_strike" : "left_heel_strike", "points", (json_int_t)n,
                    "variables", vars, "predicted", predicted, "skipped", skipped);
    char *text = doc != NULL ? json_dumps(doc, JSON_COMPACT | JSON_REAL_PRECISION(7)) : NULL;
    if (text == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "out of memory rendering the comparison");
        goto done;
    }
    *out_len = strlen(text);
    *out = text;
    st = GP_OK;
done:
    free(person_text);
    free(x);
    free(meas);
    free(pred);
    free(store);
    json_decref(doc);
    json_decref(vars);
    json_decref(skipped);
    json_decref(predicted);
    json_decref(person);
    json_decref(root);
    return st;
}
