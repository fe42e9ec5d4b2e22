/**
 * @file handlers.c
 * @brief The routing table and its endpoint handlers: predictions (POST
 *        body, GET query; JSON or CSV; cache; ETag), health, version, the
 *        OpenAPI document and the metrics.
 *
 * The cache never fails a prediction: a read or write error is logged,
 * counted (gaitpredict_cache_errors_total) and the computed result served.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_api.h"
#include "gp_api_ren.h"
#include "gp_api_sim.h"
#include "gp_door.h"
#include "gp_lab_http.h"
#include "gp_jobs.h"
#include "gp_security.h"
#include "gp_server.h"
#include "gp_web.h"

#define MAX_QUERY_FIELDS 32
#define CACHE_CONTROL "public, max-age=86400"
/** A body served from memory refreshes its SQLite row this often [ms]. */
#define HOT_TOUCH_INTERVAL_MS 10000

static enum MHD_Result api_error(gp_req *r, struct MHD_Connection *conn, const gp_api_error *e)
{
    size_t len = 0;
    char *body = gp_api_error_json(e, &len);
    if (body == NULL)
        return MHD_NO;
    return gp_http_respond(r, conn, e->http_status, "application/json", body, len, NULL);
}

static void hot_release(void *entry) { gp_hot_release(entry); }

static long long wall_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* A computed body into memory as a hit will serve it: JSON says
 * "cached":true there (gp_api_mark_cached, on a copy: the miss's response
 * says false). */
static void hot_put_computed(gp_hot *hot, const char *key, gp_api_format fmt, const char *body,
                             size_t len)
{
    if (fmt != GP_API_FORMAT_JSON) {
        gp_hot_put(hot, key, body, len);
        return;
    }
    char *copy = malloc(len + 1);
    if (copy == NULL)
        return; /* only a cache: the next ask reads SQLite */
    memcpy(copy, body, len);
    copy[len] = '\0';
    gp_hot_put(hot, key, copy, gp_api_mark_cached(copy, len));
    free(copy);
}

static enum MHD_Result predict(gp_server *s, gp_req *r, struct MHD_Connection *conn,
                               const gp_api_request *req)
{
    gp_api_error e;
    if (gp_api_validate(req, &e) != GP_OK)
        return api_error(r, conn, &e);
    gp_api_format fmt = gp_web_wanted_format(r, conn);
    const char *ctype =
        fmt == GP_API_FORMAT_CSV ? "text/csv; charset=utf-8; header=present" : "application/json";
    char key[512], etag[GP_API_ETAG_LEN];
    const char *model_version = s->cfg->key_model_version != NULL
                                    ? s->cfg->key_model_version
                                    : gp_model_get(req->model)->version;
    if (gp_api_cache_key(req, fmt, model_version, key, sizeof key) != GP_OK)
        return gp_http_error(r, conn, 500, "internal", "cache key too long");
    gp_api_etag(key, etag, sizeof etag);
    /* A CSV is a download: named after its inputs (and the patient, when
     * given, which also keeps it out of shared caches). */
    char disposition[GP_EXPORT_FILE_NAME_MAX + 32] = "";
    const int csv = fmt == GP_API_FORMAT_CSV;
    if (csv)
        gp_web_csv_disposition(r, req, disposition, sizeof disposition);
    const char *cache_control = r->out_patient_reference[0] != '\0' ? "private, no-store"
                                                                     : CACHE_CONTROL;

    const char *inm = MHD_lookup_connection_value(conn, MHD_HEADER_KIND,
                                                  MHD_HTTP_HEADER_IF_NONE_MATCH);
    if (gp_api_etag_matches(inm, etag)) {
        atomic_fetch_add(&s->metrics.not_modified, 1);
        const char *const hdr[] = {MHD_HTTP_HEADER_ETAG, etag, MHD_HTTP_HEADER_CACHE_CONTROL,
                                   cache_control, NULL};
        return gp_http_respond(r, conn, 304, NULL, NULL, 0, hdr);
    }

    char dberr[256];
    /* Hot bodies in memory first: the exact bytes of a hit, sent by reference. */
    gp_hot_entry *he = gp_hot_get(s->hot, key);
    if (he != NULL) {
        atomic_fetch_add(&s->metrics.cache_hits, 1);
        r->cache = "hit";
        if (gp_hot_touch_due(he, wall_ms(), HOT_TOUCH_INTERVAL_MS) &&
            gp_db_touch(s->db, key, dberr, sizeof dberr) != GP_DB_OK) {
            atomic_fetch_add(&s->metrics.cache_errors, 1);
            gp_log(s, GP_LOG_WARN, "event=cache_error op=touch %s", dberr);
        }
        size_t hlen;
        const char *hbody = gp_hot_body(he, &hlen);
        const char *const hdr[] = {MHD_HTTP_HEADER_ETAG, etag, MHD_HTTP_HEADER_CACHE_CONTROL,
                                   cache_control, "X-Cache", "hit",
                                   csv ? "Content-Disposition" : NULL, disposition, NULL};
        return gp_http_respond_ref(r, conn, 200, ctype, hbody, hlen, hot_release, he, hdr);
    }
    char *body = NULL;
    size_t len = 0;
    gp_db_status ds = gp_db_get(s->db, key, &body, &len, dberr, sizeof dberr);
    if (ds == GP_DB_OK) {
        atomic_fetch_add(&s->metrics.cache_hits, 1);
        r->cache = "hit";
        if (fmt == GP_API_FORMAT_JSON)
            len = gp_api_mark_cached(body, len);
        /* Asked for twice: keep it in memory (a one-off miss never is; a
         * miss admitted by the doorkeeper below is its second ask or later). */
        gp_hot_put(s->hot, key, body, len);
        const char *const hdr[] = {MHD_HTTP_HEADER_ETAG, etag, MHD_HTTP_HEADER_CACHE_CONTROL,
                                   cache_control, "X-Cache", "hit",
                                   csv ? "Content-Disposition" : NULL, disposition, NULL};
        return gp_http_respond(r, conn, 200, ctype, body, len, hdr);
    }
    if (ds == GP_DB_ERROR) {
        atomic_fetch_add(&s->metrics.cache_errors, 1);
        gp_log(s, GP_LOG_WARN, "event=cache_error op=get %s", dberr);
    }

    atomic_fetch_add(&s->metrics.cache_misses, 1);
    r->cache = ds == GP_DB_ERROR ? "error" : "miss";
    if (gp_api_run(req, fmt, &body, &len, &e) != GP_OK) {
        if (e.http_status >= 500)
            gp_log(s, GP_LOG_ERROR, "event=predict_failed %s", e.message);
        return api_error(r, conn, &e);
    }
    /* The admission rule (--cache-min-uses N, gp_door.h): stored only from
     * this key's N-th ask on, so that one-off inputs cost no disk write. A
     * collision in the doorkeeper's table can only delay a store or admit
     * one an ask early, never serve wrong bytes: lookups above are by the
     * full key string. */
    unsigned asks = 0;
    const int admit =
        s->door == NULL || (asks = gp_door_ask(s->door, key)) >= s->cfg->cache_min_uses;
    if (!admit) {
        atomic_fetch_add(&s->metrics.cache_writes_deferred, 1);
    } else if (gp_db_put(s->db, key, model_version, body, len, dberr, sizeof dberr) !=
               GP_DB_OK) {
        atomic_fetch_add(&s->metrics.cache_errors, 1);
        r->cache = "error";
        gp_log(s, GP_LOG_WARN, "event=cache_error op=put %s", dberr);
    }
    /* Admitted on its second ask or later: in memory too, so that the next
     * ask is a memory hit rather than a read from SQLite. With N = 1 (no
     * doorkeeper) a first-ask miss stays out of memory, as before. */
    if (admit && asks >= 2 && s->hot != NULL)
        hot_put_computed(s->hot, key, fmt, body, len);
    const char *const hdr[] = {MHD_HTTP_HEADER_ETAG, etag, MHD_HTTP_HEADER_CACHE_CONTROL,
                               cache_control, "X-Cache", "miss",
                               csv ? "Content-Disposition" : NULL, disposition, NULL};
    return gp_http_respond(r, conn, 200, ctype, body, len, hdr);
}

static enum MHD_Result h_predict_post(gp_server *s, gp_req *r, struct MHD_Connection *conn)
{
    if (MHD_get_connection_values(conn, MHD_GET_ARGUMENT_KIND, NULL, NULL) > 0)
        return gp_http_error(r, conn, 422, "unknown_field",
                             "POST takes its fields in the JSON body, not the query string");
    int done = 0;
    enum MHD_Result ret = gp_web_export_post(s, r, conn, &done);
    if (done)
        return ret;
    gp_api_request req;
    gp_api_error e;
    const char *body = r->body != NULL ? r->body : "";
    if (gp_api_parse_json(body, r->body_len, &req, &e) != GP_OK)
        return api_error(r, conn, &e);
    return predict(s, r, conn, &req);
}

typedef struct kv_collect {
    gp_api_kv kv[MAX_QUERY_FIELDS];
    size_t n;
    int overflow;
} kv_collect;

static enum MHD_Result collect_kv(void *cls, enum MHD_ValueKind kind, const char *key,
                                  const char *value)
{
    kv_collect *c = cls;
    (void)kind;
    if (c->n == MAX_QUERY_FIELDS) {
        c->overflow = 1;
        return MHD_NO;
    }
    c->kv[c->n].key = key;
    c->kv[c->n].value = value;
    c->n++;
    return MHD_YES;
}

static enum MHD_Result h_predict_get(gp_server *s, gp_req *r, struct MHD_Connection *conn)
{
    kv_collect c;
    memset(&c, 0, sizeof c);
    MHD_get_connection_values(conn, MHD_GET_ARGUMENT_KIND, collect_kv, &c);
    if (c.overflow)
        return gp_http_error(r, conn, 422, "too_many_fields", "too many query parameters");
    int done = 0;
    enum MHD_Result ret = gp_web_export_get(s, r, conn, c.kv, &c.n, &done);
    if (done)
        return ret;
    gp_api_request req;
    gp_api_error e;
    if (gp_api_parse_kv(c.kv, c.n, &req, &e) != GP_OK)
        return api_error(r, conn, &e);
    return predict(s, r, conn, &req);
}

static enum MHD_Result h_health(gp_server *s, gp_req *r, struct MHD_Connection *conn)
{
    char dberr[512] = "";
    /* each store: "ok" only if it can take writes (gp_db_health) */
    const char *database = gp_db_health_name(gp_db_check(s->db, s->cfg->db_path, dberr, sizeof dberr));
    int ok = strcmp(database, "ok") == 0;
    if (!ok)
        gp_log(s, GP_LOG_WARN, "event=health_db_error state=%s %s", database, dberr);
    char *body = malloc(320);
    if (body == NULL)
        return MHD_NO;
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    const char *records = gp_security_records_health(s);
    int n = snprintf(body, 320,
                     "{\"status\":\"%s\",\"database\":\"%s\",\"records\":\"%s\","
                     "\"cache_rows\":%lld,\"cache_bytes\":%lld,\"cache_max_bytes\":%lld,"
                     "\"uptime_s\":%lld}\n",
                     ok && strcmp(records, "ok") == 0 ? "ok" : "degraded", database, records,
                     gp_db_rows(s->db), gp_db_bytes(s->db), gp_db_max_bytes(s->db),
                     (long long)(now.tv_sec - s->started.tv_sec));
    const char *const hdr[] = {MHD_HTTP_HEADER_CACHE_CONTROL, "no-store", NULL};
    return gp_http_respond(r, conn, 200, "application/json", body, (size_t)n, hdr);
}

static enum MHD_Result h_version(gp_server *s, gp_req *r, struct MHD_Connection *conn)
{
    (void)s;
    char variants[160], inputs[1536], models[1024];
    gp_api_variants(variants, sizeof variants, 1);
    gp_api_models_json(models, sizeof models);
    if (gp_api_input_ranges_json(inputs, sizeof inputs) != GP_OK)
        return gp_http_error(r, conn, 500, "internal", "input ranges do not fit");
    char *body = malloc(4096);
    if (body == NULL)
        return MHD_NO;
    /* the job kinds, each marked for what it is (issue: the optimisation
     * predictor's gaits are stiff-kneed, docs/validation-ren.md) */
    static const char JOBS[] =
        "[{\"kind\":\"" GP_REN_MODEL_NAME "\",\"version\":\"" GP_REN_MODEL_VERSION
        "\",\"path\":\"/v1/jobs\",\"experimental\":true,\"note\":\"optimisation-based "
        "prediction (Ren 2007): its lowest-energy gaits are stiff-kneed (swing knee 9-21 deg, "
        "people flex about 60) and the paper's 285 J family is not reproduced; "
        "docs/validation-ren.md\"},"
        "{\"kind\":\"simulation\",\"version\":\"" GP_API_SIM_VERSION
        "\",\"path\":\"/v1/simulations\",\"experimental\":true,\"note\":\"forward "
        "simulation (Gilchrist & Winter 1997): a stride holds only with a weak feedback towards "
        "the measured angles, a stated departure; docs/validation-forward.md\"}]";
    int n = snprintf(body, 4096,
                     "{\"service\":\"gaitpredictd\",\"version\":\"%s\",\"api_version\":\"%s\","
                     "\"model\":{\"name\":\"%s\",\"version\":\"%s\","
                     "\"variants\":%s},\"models\":%s,\"jobs\":%s,\"inputs\":%s}\n",
                     GP_SERVICE_VERSION, GP_API_VERSION, gp_model_get(GP_MODEL_DEFAULT)->name,
                     gp_model_get(GP_MODEL_DEFAULT)->version, variants, models, JOBS, inputs);
    if (n < 0 || n >= 4096) {
        free(body);
        return gp_http_error(r, conn, 500, "internal", "the version document does not fit");
    }
    return gp_http_respond(r, conn, 200, "application/json", body, (size_t)n, NULL);
}

static enum MHD_Result h_openapi(gp_server *s, gp_req *r, struct MHD_Connection *conn)
{
    (void)s;
    size_t len;
    const char *doc = gp_api_openapi(&len);
    /* MHD never writes a PERSISTENT buffer; the cast only satisfies its API. */
    struct MHD_Response *resp =
        MHD_create_response_from_buffer(len, (void *)(uintptr_t)doc, MHD_RESPMEM_PERSISTENT);
    if (resp == NULL)
        return MHD_NO;
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff");
    enum MHD_Result ret = MHD_queue_response(conn, 200, resp);
    MHD_destroy_response(resp);
    if (ret == MHD_YES)
        r->status = 200;
    return ret;
}

/* The server owns the CodeSystem's bytes until after MHD stops. */
static void codesystem_release(void *cls) { (void)cls; }

/* The FHIR CodeSystem of the exports' codes, at the canonical URL Bundles
 * carry (its default; an operator's public URL maps here): the bytes main
 * rendered at start, the same for every request. */
static enum MHD_Result h_fhir_codesystem(gp_server *s, gp_req *r, struct MHD_Connection *conn)
{
    return gp_http_respond_ref(r, conn, 200, gp_export_content_type(GP_EXPORT_FHIR),
                               s->fhir_codesystem, s->fhir_codesystem_len, codesystem_release,
                               NULL, NULL);
}

static enum MHD_Result h_metrics(gp_server *s, gp_req *r, struct MHD_Connection *conn)
{
    size_t len = 0;
    char *body = gp_metrics_render(s, &len);
    if (body == NULL)
        return gp_http_error(r, conn, 503, "overloaded", "out of memory rendering metrics");
    const char *const hdr[] = {MHD_HTTP_HEADER_CACHE_CONTROL, "no-store", NULL};
    return gp_http_respond(r, conn, 200, "text/plain; version=0.0.4; charset=utf-8", body, len,
                           hdr);
}

const gp_route gp_routes[] = {
    {"POST", "/v1/predictions", GP_ROUTE_PREDICTIONS, 1, h_predict_post},
    {"GET", "/v1/predictions", GP_ROUTE_PREDICTIONS, 0, h_predict_get},
    {"GET", "/v1/health", GP_ROUTE_HEALTH, 0, h_health},
    {"POST", "/v1/records", GP_ROUTE_RECORDS, 1, gp_h_records_post},
    {"GET", "/v1/records", GP_ROUTE_RECORDS, 0, gp_h_records_get},
    {"DELETE", "/v1/records", GP_ROUTE_RECORDS, 0, gp_h_records_delete},
    {"GET", "/v1/audit", GP_ROUTE_AUDIT, 0, gp_h_audit_get},
    {"POST", "/v1/jobs", GP_ROUTE_JOBS, 1, gp_h_jobs_post},
    {"GET", "/v1/jobs/*", GP_ROUTE_JOBS, 0, gp_h_job_get},
    {"DELETE", "/v1/jobs/*", GP_ROUTE_JOBS, 0, gp_h_job_delete},
    {"POST", "/v1/simulations", GP_ROUTE_JOBS, GP_ROUTE_BODY_UPLOAD, gp_h_simulations_post},
    {"POST", "/v1/inverse-dynamics", GP_ROUTE_LAB, GP_ROUTE_BODY_UPLOAD, gp_h_inverse_dynamics},
    {"POST", "/v1/grf-predictions", GP_ROUTE_LAB, GP_ROUTE_BODY_UPLOAD, gp_h_grf_predictions},
    {"POST", "/v1/comparisons", GP_ROUTE_LAB, GP_ROUTE_BODY_UPLOAD, gp_h_comparisons},
    {"GET", "/v1/version", GP_ROUTE_VERSION, 0, h_version},
    {"GET", "/v1/openapi.json", GP_ROUTE_OPENAPI, 0, h_openapi},
    {"GET", "/metrics", GP_ROUTE_METRICS, 0, h_metrics},
    {"GET", GP_EXPORT_FHIR_CODESYSTEM_PATH, GP_ROUTE_FHIR, 0, h_fhir_codesystem},
    {"GET", "/", GP_ROUTE_WEB, 0, gp_web_asset_handler},
    {"GET", "/web/app.js", GP_ROUTE_WEB, 0, gp_web_asset_handler},
    {"GET", "/web/plot.js", GP_ROUTE_WEB, 0, gp_web_asset_handler},
    {"GET", "/web/app.css", GP_ROUTE_WEB, 0, gp_web_asset_handler},
    {NULL, NULL, GP_ROUTE_OTHER, 0, NULL},
};
