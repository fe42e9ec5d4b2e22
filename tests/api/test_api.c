/**
 * @file test_api.c
 * @brief The api layer: parsing (JSON and key/value), each bad input with
 *        its status, code, field and a message in the client's unit; cache
 *        keys; ETags; rendering; the OpenAPI document.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "gp_api.h"
#include "gp_reference.h"

#define OK_JSON "{\"leg_length_cm\":92,\"body_mass_kg\":72,\"cadence_steps_per_min\":110}"

static gp_api_request parse_ok(const char *json)
{
    gp_api_request r;
    gp_api_error e;
    memset(&e, 0, sizeof e);
    gp_status st = gp_api_parse_json(json, strlen(json), &r, &e);
    if (st != GP_OK)
        fprintf(stderr, "unexpected: %s\n", e.message);
    assert_int_equal(st, GP_OK);
    return r;
}

/** Parse and validate; expect failure with status, code, field, message part. */
static void expect_json_error(const char *json, int status, const char *code, const char *field,
                              const char *message_part)
{
    gp_api_request r;
    gp_api_error e;
    memset(&e, 0, sizeof e);
    gp_status st = gp_api_parse_json(json, strlen(json), &r, &e);
    if (st == GP_OK)
        st = gp_api_validate(&r, &e);
    assert_int_not_equal(st, GP_OK);
    if (strstr(e.message, message_part) == NULL || strcmp(e.code, code) != 0)
        fprintf(stderr, "got %d %s [%s] %s\n", e.http_status, e.code, e.field, e.message);
    assert_int_equal(e.http_status, status);
    assert_string_equal(e.code, code);
    assert_string_equal(e.field, field);
    assert_non_null(strstr(e.message, message_part));
}

static void test_parse_units_to_si(void **state)
{
    (void)state;
    gp_api_request r = parse_ok(OK_JSON);
    assert_true(fabs(r.input.leg_length_m - 0.92) < 1e-12);
    assert_true(fabs(r.input.body_mass_kg - 72.0) < 1e-12);
    assert_true(fabs(r.input.cadence_strides_per_s - 110.0 / 120.0) < 1e-12);
    gp_zhao_options d = gp_zhao_options_default();
    assert_int_equal(r.options.samples, d.samples);
    assert_int_equal(r.options.variant, d.variant);
    assert_int_equal(r.normalisation, GP_API_NORM_NONE);

    r = parse_ok("{\"leg_length_m\":0.9,\"body_mass_kg\":70,\"cadence_strides_per_s\":1,"
                 "\"samples\":51,\"double_support_fraction\":0.1,\"variant\":\"literal\","
                 "\"normalisation\":\"body_mass\",\"model\":\"zhao2026\"}");
    assert_int_equal(r.model, GP_MODEL_ZHAO2026);
    assert_true(r.input.leg_length_m == 0.9);
    assert_int_equal(r.options.samples, 51);
    assert_true(r.options.double_support_fraction == 0.1);
    assert_int_equal(r.options.variant, GP_ZHAO_LITERAL);
    assert_int_equal(r.normalisation, GP_API_NORM_BODY_MASS);
    gp_api_error e;
    assert_int_equal(gp_api_validate(&r, &e), GP_OK);
}

static void test_kv_matches_json(void **state)
{
    (void)state;
    gp_api_kv kv[] = {{"leg_length_cm", "92"}, {"body_mass_kg", "72"},
                      {"cadence_steps_per_min", "110"}};
    gp_api_request a, b = parse_ok(OK_JSON);
    gp_api_error e;
    assert_int_equal(gp_api_parse_kv(kv, 3, &a, &e), GP_OK);
    char ka[512], kb[512];
    assert_int_equal(gp_api_cache_key(&a, GP_API_FORMAT_JSON, NULL, ka, sizeof ka), GP_OK);
    assert_int_equal(gp_api_cache_key(&b, GP_API_FORMAT_JSON, NULL, kb, sizeof kb), GP_OK);
    assert_string_equal(ka, kb);

    /* strings that strtod would take but the API must not */
    const char *bad[] = {"0x1p0", "nan", "inf", " 72", "72 ", "72kg", "", "1e999"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        gp_api_kv k2[] = {{"leg_length_cm", "92"}, {"body_mass_kg", bad[i]},
                          {"cadence_steps_per_min", "110"}};
        memset(&e, 0, sizeof e);
        assert_int_not_equal(gp_api_parse_kv(k2, 3, &a, &e), GP_OK);
        assert_int_equal(e.http_status, 422);
        assert_string_equal(e.field, "body_mass_kg");
    }
    gp_api_kv dup[] = {{"leg_length_cm", "92"}, {"leg_length_cm", "93"}};
    assert_int_not_equal(gp_api_parse_kv(dup, 2, &a, &e), GP_OK);
    assert_string_equal(e.code, "duplicate_field");
    gp_api_kv novalue[] = {{"leg_length_cm", NULL}};
    assert_int_not_equal(gp_api_parse_kv(novalue, 1, &a, &e), GP_OK);
    assert_int_equal(e.http_status, 422);
}

static void test_errors(void **state)
{
    (void)state;
    expect_json_error("{\"leg_length_cm\":92,", 400, "malformed_json", "", "malformed JSON");
    expect_json_error("{\"a\":1,\"a\":2}", 400, "malformed_json", "", "duplicate");
    expect_json_error("[1]", 422, "invalid_body", "", "JSON object");
    expect_json_error("{\"leg_length_cm\":200,\"body_mass_kg\":72,\"cadence_steps_per_min\":110}",
                      422, "out_of_range", "leg_length_cm",
                      "leg_length_cm must be between 60 and 120 cm (got 200)");
    expect_json_error("{\"leg_length_m\":2,\"body_mass_kg\":72,\"cadence_steps_per_min\":110}",
                      422, "out_of_range", "leg_length_m",
                      "leg_length_m must be between 0.6 and 1.2 m");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":20,\"cadence_steps_per_min\":110}",
                      422, "out_of_range", "body_mass_kg",
                      "body_mass_kg must be between 30 and 250 kg");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_steps_per_min\":50}",
                      422, "out_of_range", "cadence_steps_per_min",
                      "cadence_steps_per_min must be between 60 and 180 steps/min");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":2}",
                      422, "out_of_range", "cadence_strides_per_s",
                      "cadence_strides_per_s must be between 0.5 and 1.5 strides/s");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"samples\":2}",
                      422, "out_of_range", "samples", "between 3 and 10001");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"samples\":100001}",
                      422, "out_of_range", "samples", "between 3 and 10001");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"samples\":-1}",
                      422, "out_of_range", "samples", "between 3 and 10001");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"samples\":11.5}",
                      422, "invalid_type", "samples", "integer");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"double_support_fraction\":0.5,\"model\":\"zhao2026\"}",
                      422, "out_of_range", "double_support_fraction", "between 0.04 and 0.2");
    /* the Zhao options are refused, not ignored, for the default model */
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"double_support_fraction\":0.1}",
                      422, "invalid_value", "double_support_fraction",
                      "applies only to model zhao2026");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"model\":\"average\"}",
                      422, "invalid_value", "model", "model must be one of: reference, zhao2026");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"variant\":\"x\"}",
                      422, "invalid_value", "variant", "variant must be one of: ");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"normalisation\":\"x\"}",
                      422, "invalid_value", "normalisation", "none, body_mass");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72}", 422, "missing_field",
                      "cadence_steps_per_min or cadence_strides_per_s", "is required");
    expect_json_error("{\"body_mass_kg\":72,\"cadence_strides_per_s\":1}", 422, "missing_field",
                      "leg_length_m or leg_length_cm", "is required");
    expect_json_error("{\"leg_length_m\":0.9,\"leg_length_cm\":90,\"body_mass_kg\":72,"
                      "\"cadence_strides_per_s\":1}",
                      422, "conflicting_fields", "leg_length_cm", "not both");
    expect_json_error("{\"leg_length_m\":0.9,\"body_mass_kg\":72,\"cadence_strides_per_s\":1,"
                      "\"height_m\":1.8}",
                      422, "unknown_field", "height_m", "unknown field 'height_m'");
    expect_json_error("{\"leg_length_m\":\"0.9\",\"body_mass_kg\":72,\"cadence_strides_per_s\":1}",
                      422, "invalid_type", "leg_length_m", "must be a number");
    expect_json_error("{\"leg_length_m\":null,\"body_mass_kg\":72,\"cadence_strides_per_s\":1}",
                      422, "invalid_type", "leg_length_m", "must be a number");
}

static void test_error_json(void **state)
{
    (void)state;
    gp_api_error e;
    gp_api_error_set(&e, 422, "out_of_range", "x\"y", "quote \" backslash \\ newline \n end");
    size_t len;
    char *s = gp_api_error_json(&e, &len);
    assert_non_null(s);
    json_error_t je;
    json_t *j = json_loads(s, 0, &je);
    assert_non_null(j);
    json_t *err = json_object_get(j, "error");
    assert_string_equal(json_string_value(json_object_get(err, "code")), "out_of_range");
    assert_string_equal(json_string_value(json_object_get(err, "field")), "x\"y");
    json_decref(j);
    free(s);
}

static void test_cache_key_and_etag(void **state)
{
    (void)state;
    gp_api_request r = parse_ok(OK_JSON);
    char k1[512], k2[512], k3[512];
    assert_int_equal(gp_api_cache_key(&r, GP_API_FORMAT_JSON, NULL, k1, sizeof k1), GP_OK);
    /* the default model's name and version are in the key; another model's
     * request has another key (a cached Zhao curve never answers it) */
    assert_non_null(strstr(k1, GP_REFERENCE_MODEL_NAME "/" GP_REFERENCE_MODEL_VERSION));
    gp_api_request rz = r;
    rz.model = GP_MODEL_ZHAO2026;
    char kz[512];
    assert_int_equal(gp_api_cache_key(&rz, GP_API_FORMAT_JSON, NULL, kz, sizeof kz), GP_OK);
    assert_non_null(strstr(kz, GP_ZHAO_MODEL_NAME "/" GP_ZHAO_MODEL_VERSION));
    assert_string_not_equal(k1, kz);
    assert_non_null(strstr(k1, "leg_length_m=0.92000000000000004")); /* %.17g */
    assert_int_equal(gp_api_cache_key(&r, GP_API_FORMAT_JSON, "9.9.9", k2, sizeof k2), GP_OK);
    assert_string_not_equal(k1, k2);
    assert_int_equal(gp_api_cache_key(&r, GP_API_FORMAT_CSV, NULL, k3, sizeof k3), GP_OK);
    assert_string_not_equal(k1, k3);
    char small[16];
    assert_int_equal(gp_api_cache_key(&r, GP_API_FORMAT_JSON, NULL, small, sizeof small),
                     GP_ESIZE);

    char t1[GP_API_ETAG_LEN], t2[GP_API_ETAG_LEN];
    gp_api_etag(k1, t1, sizeof t1);
    gp_api_etag(k2, t2, sizeof t2);
    assert_string_not_equal(t1, t2);
    assert_int_equal(strlen(t1), 20);
    assert_true(gp_api_etag_matches(t1, t1));
    assert_true(gp_api_etag_matches("*", t1));
    assert_true(gp_api_etag_matches(t1 + 2, t1)); /* strong form of the same tag */
    char list[128];
    snprintf(list, sizeof list, "\"nope\", %s , W/\"other\"", t1);
    assert_true(gp_api_etag_matches(list, t1));
    assert_false(gp_api_etag_matches(t2, t1));
    assert_false(gp_api_etag_matches("", t1));
    assert_false(gp_api_etag_matches(NULL, t1));
}

static void test_render_json(void **state)
{
    (void)state;
    gp_api_request r = parse_ok("{\"leg_length_cm\":92,\"body_mass_kg\":72,"
                                "\"cadence_steps_per_min\":110,\"samples\":21}");
    char *doc;
    size_t len;
    gp_api_error e;
    assert_int_equal(gp_api_run(&r, GP_API_FORMAT_JSON, &doc, &len, &e), GP_OK);
    assert_int_equal(strlen(doc), len);
    json_error_t je;
    json_t *j = json_loadb(doc, len, 0, &je);
    assert_non_null(j);
    assert_true(json_is_false(json_object_get(j, "cached")));
    json_t *model = json_object_get(j, "model");
    assert_string_equal(json_string_value(json_object_get(model, "name")), GP_REFERENCE_MODEL_NAME);
    assert_string_equal(json_string_value(json_object_get(model, "version")),
                        GP_REFERENCE_MODEL_VERSION);
    assert_true(json_real_value(json_object_get(model, "band_level")) == GP_REF_BAND_LEVEL);
    /* how accurate it was, from the generated report (api/model_accuracy.c) */
    assert_non_null(strstr(json_string_value(json_object_get(model, "accuracy")), "normative mean"));
    assert_true(json_real_value(json_object_get(json_object_get(j, "input"), "leg_length_m")) ==
                r.input.leg_length_m); /* round-trips exactly */
    json_t *series = json_object_get(j, "series");
    json_t *left = json_object_get(series, "left");
    const char *names[] = {"hip_flexion_deg", "knee_flexion_deg", "hip_extensor_moment_Nm",
                           "knee_extensor_moment_Nm", "ankle_plantarflexor_moment_Nm",
                           "grf_vertical_N", "grf_anterior_N"};
    json_t *units = json_object_get(j, "units");
    for (size_t i = 0; i < 7; i++) {
        assert_int_equal(json_array_size(json_object_get(left, names[i])), 21);
        assert_non_null(json_object_get(units, names[i]));
    }
    /* the default model's bands beside each series, and its ankle angle */
    for (size_t i = 0; i < 7; i++) {
        char lo[96], hi[96];
        snprintf(lo, sizeof lo, "%s_lower", names[i]);
        snprintf(hi, sizeof hi, "%s_upper", names[i]);
        assert_int_equal(json_array_size(json_object_get(left, lo)), 21);
        assert_int_equal(json_array_size(json_object_get(left, hi)), 21);
        assert_true(json_number_value(json_array_get(json_object_get(left, lo), 5)) <=
                    json_number_value(json_array_get(json_object_get(left, names[i]), 5)));
    }
    assert_int_equal(json_array_size(json_object_get(left, "ankle_dorsiflexion_deg")), 21);
    assert_int_equal(json_array_size(json_object_get(series, "grf_total_vertical_N_upper")), 21);
    assert_int_equal(json_array_size(json_object_get(series, "phase")), 21);
    assert_int_equal(json_array_size(json_object_get(series, "grf_total_vertical_N")), 21);
    assert_non_null(json_object_get(json_object_get(j, "gait_cycle"), "events_fraction"));
    json_decref(j);

    gp_api_mark_cached(doc, len);
    j = json_loadb(doc, len, 0, &je);
    assert_non_null(j);
    assert_true(json_is_true(json_object_get(j, "cached")));
    json_decref(j);
    free(doc);

    r.normalisation = GP_API_NORM_BODY_MASS;
    assert_int_equal(gp_api_run(&r, GP_API_FORMAT_JSON, &doc, &len, &e), GP_OK);
    assert_non_null(strstr(doc, "\"hip_extensor_moment_Nm_per_kg\":["));
    assert_non_null(strstr(doc, "\"grf_vertical_percent_bw\":["));
    assert_null(strstr(doc, "\"grf_vertical_N\""));
    free(doc);
}

/* The model's plausibility warning: none for an ordinary walker; present,
 * with its code, where the model asks the ground to pull a stance foot
 * (long legs, 180 steps/min, 4 % double support; see test_zhao.c). */
/* The limits a range message shows in inches and pounds are ones the API
 * accepts (shown rounded inwards; found in review: 23.622 in was shown and
 * refused). Each limit is read back out of the message and submitted. */
static void test_range_limits_shown_are_accepted(void **state)
{
    (void)state;
    const char *fields[2][2] = {{"leg_length_in", "\"body_mass_kg\":72"},
                                {"body_mass_lb", "\"leg_length_m\":0.9"}};
    const double bad[2] = {10.0, 10.0};
    for (int k = 0; k < 2; k++) {
        char body[256];
        snprintf(body, sizeof body, "{\"%s\":%g,%s,\"cadence_steps_per_min\":110}", fields[k][0],
                 bad[k], fields[k][1]);
        gp_api_request r;
        gp_api_error e;
        assert_int_not_equal(gp_api_parse_json(body, strlen(body), &r, &e) == GP_OK &&
                                 gp_api_validate(&r, &e) == GP_OK,
                             1);
        const char *m = strstr(e.message, "between ");
        assert_non_null(m);
        double lo = 0.0, hi = 0.0;
        assert_int_equal(sscanf(m, "between %lf and %lf", &lo, &hi), 2);
        const double lim[2] = {lo, hi};
        for (int j = 0; j < 2; j++) {
            snprintf(body, sizeof body, "{\"%s\":%.17g,%s,\"cadence_steps_per_min\":110}",
                     fields[k][0], lim[j], fields[k][1]);
            gp_api_request ok = parse_ok(body);
            assert_int_equal(gp_api_validate(&ok, &e), GP_OK);
        }
    }
}

static void test_render_warnings(void **state)
{
    (void)state;
    const char *bodies[2] = {
        "{\"leg_length_cm\":92,\"body_mass_kg\":72,\"cadence_steps_per_min\":110,"
        "\"model\":\"zhao2026\"}",
        "{\"leg_length_m\":1.2,\"body_mass_kg\":80,\"cadence_strides_per_s\":1.5,"
        "\"double_support_fraction\":0.04,\"model\":\"zhao2026\"}"};
    for (int k = 0; k < 2; k++) {
        gp_api_request r = parse_ok(bodies[k]);
        char *doc;
        size_t len;
        gp_api_error e;
        assert_int_equal(gp_api_run(&r, GP_API_FORMAT_JSON, &doc, &len, &e), GP_OK);
        json_error_t je;
        json_t *j = json_loadb(doc, len, 0, &je);
        assert_non_null(j);
        json_t *w = json_object_get(j, "warnings");
        assert_true(json_is_array(w));
        assert_int_equal(json_array_size(w), (size_t)k);
        if (k == 1)
            assert_string_equal(json_string_value(json_object_get(json_array_get(w, 0), "code")),
                                "implausible_ground_force");
        json_decref(j);
        free(doc);
    }
}

static void test_render_csv(void **state)
{
    (void)state;
    gp_api_request r = parse_ok("{\"leg_length_m\":0.9,\"body_mass_kg\":70,"
                                "\"cadence_strides_per_s\":0.9,\"samples\":5}");
    char *doc;
    size_t len;
    gp_api_error e;
    assert_int_equal(gp_api_run(&r, GP_API_FORMAT_CSV, &doc, &len, &e), GP_OK);
    const char *hdr = "cycle_fraction,time_s,phase,left_hip_flexion_deg,";
    assert_true(strncmp(doc, hdr, strlen(hdr)) == 0);
    size_t lines = 0, commas_first = 0, commas = 0;
    for (size_t i = 0; i < len; i++) {
        if (doc[i] == '\n')
            lines++;
        if (doc[i] == ',') {
            if (lines == 0)
                commas_first++;
            else if (lines == 1)
                commas++;
        }
    }
    assert_int_equal(lines, 6);
    assert_int_equal(commas_first, commas);
    gp_api_mark_cached(doc, len); /* not JSON: untouched */
    assert_true(strncmp(doc, "cycle_fraction", 14) == 0);
    free(doc);
}

static void test_openapi(void **state)
{
    (void)state;
    size_t len;
    const char *doc = gp_api_openapi(&len);
    assert_int_equal(strlen(doc), len);
    json_error_t je;
    json_t *j = json_loadb(doc, len, JSON_REJECT_DUPLICATES, &je);
    assert_non_null(j);
    assert_string_equal(json_string_value(json_object_get(j, "openapi")), "3.0.3");
    json_t *paths = json_object_get(j, "paths");
    const char *p[] = {"/v1/predictions", "/v1/health", "/v1/version", "/v1/openapi.json",
                       "/metrics"};
    for (size_t i = 0; i < 5; i++)
        assert_non_null(json_object_get(paths, p[i]));
    /* the documented variants are exactly the core's */
    json_t *v = json_object_get(
        json_object_get(json_object_get(json_object_get(json_object_get(j, "components"),
                                                        "schemas"),
                                        "PredictionRequest"),
                        "properties"),
        "variant");
    json_t *en = json_object_get(v, "enum");
    assert_int_equal(json_array_size(en), GP_ZHAO_VARIANT_COUNT);
    size_t i;
    json_t *item;
    json_array_foreach(en, i, item) {
        gp_zhao_variant out;
        assert_int_equal(gp_zhao_variant_from_name(json_string_value(item), &out), GP_OK);
    }
    const char *dflt = json_string_value(json_object_get(v, "default"));
    assert_string_equal(dflt, gp_zhao_variant_name(gp_zhao_options_default().variant));
    json_decref(j);
}

static void test_variants_list(void **state)
{
    (void)state;
    char buf[160];
    gp_api_variants(buf, sizeof buf, 1);
    json_error_t je;
    json_t *j = json_loads(buf, 0, &je);
    assert_non_null(j);
    assert_int_equal(json_array_size(j), GP_ZHAO_VARIANT_COUNT);
    json_decref(j);
    gp_api_variants(buf, sizeof buf, 0);
    assert_non_null(strstr(buf, "pendulum, literal"));
    char tiny[4];
    gp_api_variants(tiny, sizeof tiny, 0);
    assert_true(strlen(tiny) < sizeof tiny);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_units_to_si), cmocka_unit_test(test_kv_matches_json),
        cmocka_unit_test(test_errors),            cmocka_unit_test(test_error_json),
        cmocka_unit_test(test_cache_key_and_etag), cmocka_unit_test(test_render_json),
        cmocka_unit_test(test_render_csv),        cmocka_unit_test(test_openapi),
        cmocka_unit_test(test_render_warnings),
        cmocka_unit_test(test_range_limits_shown_are_accepted),
        cmocka_unit_test(test_variants_list),
    };
    return cmocka_run_group_tests_name("api", tests, NULL, NULL);
}
