/**
 * @file fuzz_request_json.c
 * @brief libFuzzer: a POST /v1/predictions body through the daemon's path
 *        gp_api_parse_json -> gp_api_validate -> gp_api_cache_key ->
 *        gp_api_etag, and (small sample counts) gp_api_run, whose JSON must
 *        parse back. Invariants: errors are 400/422 with a code and a
 *        NUL-terminated message; a validated input is inside the ranges.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "gp_api.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_error(const gp_api_error *e)
{
    if (e->code == NULL || memchr(e->message, '\0', sizeof e->message) == NULL ||
        memchr(e->field, '\0', sizeof e->field) == NULL ||
        (e->http_status != 400 && e->http_status != 422))
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gp_api_request req;
    gp_api_error e;
    memset(&e, 0, sizeof e);
    if (gp_api_parse_json((const char *)data, size, &req, &e) != GP_OK) {
        check_error(&e);
        return 0;
    }
    if (gp_api_validate(&req, &e) != GP_OK) {
        check_error(&e);
        return 0;
    }
    const gp_zhao_input *in = &req.input;
    if (!(in->leg_length_m >= 0.6 && in->leg_length_m <= 1.2) ||
        !(in->body_mass_kg >= 30 && in->body_mass_kg <= 250) ||
        !(in->cadence_strides_per_s >= 0.5 && in->cadence_strides_per_s <= 1.5) ||
        req.options.samples > GP_API_SAMPLES_MAX)
        abort();
    char key[512], etag[GP_API_ETAG_LEN];
    if (gp_api_cache_key(&req, GP_API_FORMAT_JSON, NULL, key, sizeof key) != GP_OK)
        abort();
    gp_api_etag(key, etag, sizeof etag);
    if (!gp_api_etag_matches(etag, etag))
        abort();
    if (req.options.samples <= 21) {
        char *doc = NULL;
        size_t len = 0;
        if (gp_api_run(&req, GP_API_FORMAT_JSON, &doc, &len, &e) == GP_OK) {
            json_error_t je;
            json_t *j = json_loadb(doc, len, 0, &je);
            if (j == NULL)
                abort(); /* we rendered invalid JSON */
            json_decref(j);
            free(doc);
        }
    }
    return 0;
}
