/**
 * @file records_request.c
 * @brief POST /v1/records bodies: the identifiers are taken out, the rest
 *        goes through gp_api_parse_json and gp_api_validate unchanged, so a
 *        record's prediction obeys exactly the rules of /v1/predictions.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "gp_api_records.h"
#include "json_body.h"

int gp_api_id_valid(const char *s)
{
    if (s == NULL)
        return 0;
    size_t n = 0;
    for (const char *p = s; *p; p++, n++) {
        char c = *p;
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                 c == '.' || c == '_' || c == ':' || c == '/' || c == '-';
        if (!ok || n >= GP_API_ID_MAX)
            return 0;
    }
    return n > 0;
}

static gp_status take_id(json_t *root, const char *name, char *dst, size_t cap,
                         gp_api_error *err)
{
    json_t *v = json_object_get(root, name);
    if (v == NULL) {
        gp_api_error_set(err, 422, "missing_field", name, "%s is required", name);
        return GP_EINVAL;
    }
    const char *s = json_is_string(v) ? json_string_value(v) : NULL;
    /* json_string_length: an embedded NUL must not pass as a shorter id */
    if (s == NULL || strlen(s) != json_string_length(v) || !gp_api_id_valid(s)) {
        gp_api_error_set(err, 422, "invalid_value", name,
                         "%s must be a string of 1 to %d characters from A-Z a-z 0-9 . _ : / -",
                         name, GP_API_ID_MAX);
        return GP_EINVAL;
    }
    snprintf(dst, cap, "%s", s);
    json_object_del(root, name);
    return GP_OK;
}

gp_status gp_api_parse_record_json(const char *body, size_t len, gp_api_record_request *out,
                                   gp_api_error *err)
{
    if (body == NULL || out == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: no body");
        return GP_EINVAL;
    }
    /* position only: jansson's text quotes the body, which holds ids */
    json_t *root = gp_api_json_load(body, len, 0, err);
    if (root == NULL)
        return GP_EINVAL;
    gp_api_record_request r;
    memset(&r, 0, sizeof r);
    gp_status st = GP_OK;
    if (!json_is_object(root)) {
        gp_api_error_set(err, 422, "invalid_body", NULL,
                         "the body must be a JSON object with patient_id, clinician_id and "
                         "the prediction's fields");
        st = GP_EINVAL;
        goto out;
    }
    if ((st = take_id(root, "patient_id", r.patient_id, sizeof r.patient_id, err)) != GP_OK ||
        (st = take_id(root, "clinician_id", r.clinician_id, sizeof r.clinician_id, err)) != GP_OK)
        goto out;
    r.inputs_json = json_dumps(root, JSON_COMPACT | JSON_SORT_KEYS | JSON_REAL_PRECISION(17));
    if (r.inputs_json == NULL) {
        gp_api_error_set(err, 503, "overloaded", NULL, "out of memory");
        st = GP_EINVAL;
        goto out;
    }
    if ((st = gp_api_parse_json(r.inputs_json, strlen(r.inputs_json), &r.req, err)) != GP_OK ||
        (st = gp_api_validate(&r.req, err)) != GP_OK)
        goto out;
out:
    json_decref(root);
    if (st != GP_OK) {
        free(r.inputs_json);
        return st;
    }
    *out = r;
    return GP_OK;
}

void gp_api_record_request_free(gp_api_record_request *r)
{
    if (r == NULL)
        return;
    free(r->inputs_json);
    r->inputs_json = NULL;
}
