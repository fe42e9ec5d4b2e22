/**
 * @file fuzz_request_query.c
 * @brief libFuzzer: a GET /v1/predictions query string, split and
 *        percent-decoded as libmicrohttpd does (MHD_http_unescape), at most
 *        32 fields as the daemon allows, through gp_api_parse_kv ->
 *        gp_api_validate -> gp_api_cache_key (JSON and CSV).
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <microhttpd.h>

#include "gp_api.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_FIELDS 32

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *q = malloc(size + 1);
    if (q == NULL)
        return 0;
    memcpy(q, data, size);
    q[size] = '\0';
    gp_api_kv kv[MAX_FIELDS];
    size_t n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(q, "&", &save); tok != NULL; tok = strtok_r(NULL, "&", &save)) {
        if (n == MAX_FIELDS)
            goto out; /* the daemon answers 422 too_many_fields */
        char *eq = strchr(tok, '=');
        if (eq != NULL) {
            *eq = '\0';
            MHD_http_unescape(eq + 1);
        }
        MHD_http_unescape(tok);
        kv[n].key = tok;
        kv[n].value = eq != NULL ? eq + 1 : NULL;
        n++;
    }
    gp_api_request req;
    gp_api_error e;
    memset(&e, 0, sizeof e);
    if (gp_api_parse_kv(kv, n, &req, &e) != GP_OK || gp_api_validate(&req, &e) != GP_OK) {
        if (e.code == NULL || memchr(e.message, '\0', sizeof e.message) == NULL ||
            (e.http_status != 400 && e.http_status != 422))
            abort();
        goto out;
    }
    char key[512];
    if (gp_api_cache_key(&req, GP_API_FORMAT_CSV, NULL, key, sizeof key) != GP_OK ||
        gp_api_cache_key(&req, GP_API_FORMAT_JSON, "9.9.9", key, sizeof key) != GP_OK)
        abort();
out:
    free(q);
    return 0;
}
