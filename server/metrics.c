/**
 * @file metrics.c
 * @brief Request, latency and cache counters (atomics in the gp_server)
 *        and their Prometheus text rendering for GET /metrics.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_server.h"

/** Statuses counted individually; anything else lands in the last slot. */
static const int STATUSES[GP_METRIC_STATUSES] = {200, 201, 202, 304, 400, 401, 403,
                                                 404, 405, 406, 408, 409, 413, 415,
                                                 422, 429, 431, 500, 503, 507, 0};

/** Upper bounds of the latency buckets [s]; the last is +Inf. */
static const double BUCKETS[GP_METRIC_BUCKETS - 1] = {0.0001, 0.00025, 0.0005, 0.001,
                                                      0.0025, 0.005,   0.01,   0.025,
                                                      0.05,   0.1,     0.5,    2.5};

static const char *const ROUTE_LABELS[GP_ROUTE_COUNT] = {
    [GP_ROUTE_PREDICTIONS] = "/v1/predictions",
    [GP_ROUTE_HEALTH] = "/v1/health",
    [GP_ROUTE_RECORDS] = "/v1/records",
    [GP_ROUTE_AUDIT] = "/v1/audit",
    [GP_ROUTE_VERSION] = "/v1/version",
    [GP_ROUTE_OPENAPI] = "/v1/openapi.json",
    [GP_ROUTE_METRICS] = "/metrics",
    [GP_ROUTE_WEB] = "/ (web page)",
    [GP_ROUTE_JOBS] = "/v1/jobs",
    [GP_ROUTE_LAB] = "/v1/lab",
    [GP_ROUTE_FHIR] = GP_EXPORT_FHIR_CODESYSTEM_PATH,
    [GP_ROUTE_OTHER] = "other",
};

const char *gp_route_label(int route)
{
    return route >= 0 && route < GP_ROUTE_COUNT ? ROUTE_LABELS[route] : "other";
}

void gp_metrics_record(gp_metrics *m, int route, int status, double seconds)
{
    if (route < 0 || route >= GP_ROUTE_COUNT)
        route = GP_ROUTE_OTHER;
    int si = GP_METRIC_STATUSES - 1;
    for (int i = 0; i < GP_METRIC_STATUSES - 1; i++)
        if (STATUSES[i] == status)
            si = i;
    atomic_fetch_add_explicit(&m->requests[route][si], 1, memory_order_relaxed);
    int b = GP_METRIC_BUCKETS - 1;
    for (int i = 0; i < GP_METRIC_BUCKETS - 1; i++)
        if (seconds <= BUCKETS[i]) {
            b = i;
            break;
        }
    atomic_fetch_add_explicit(&m->latency_bucket[b], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->latency_count, 1, memory_order_relaxed);
    double us = seconds * 1e6;
    atomic_fetch_add_explicit(&m->latency_sum_us, us > 0 ? (unsigned long long)us : 0,
                              memory_order_relaxed);
}

typedef struct out {
    char *p;
    size_t len, cap;
    int failed;
} out;

static void put(out *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(out *o, const char *fmt, ...)
{
    for (int attempt = 0; attempt < 2 && !o->failed; attempt++) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(o->p + o->len, o->cap - o->len, fmt, ap);
        va_end(ap);
        if (n < 0) {
            o->failed = 1;
            return;
        }
        if ((size_t)n < o->cap - o->len) {
            o->len += (size_t)n;
            return;
        }
        size_t cap = o->cap * 2 + (size_t)n;
        char *np = realloc(o->p, cap);
        if (np == NULL) {
            o->failed = 1;
            return;
        }
        o->p = np;
        o->cap = cap;
    }
}

static unsigned long long load(const atomic_ullong *a)
{
    return atomic_load_explicit(a, memory_order_relaxed);
}

char *gp_metrics_render(const gp_server *s, size_t *len)
{
    const gp_metrics *m = &s->metrics;
    out o = {malloc(8192), 0, 8192, 0};
    if (o.p == NULL)
        return NULL;
    o.p[0] = '\0';
    put(&o, "# HELP gaitpredict_requests_total HTTP requests by route and status.\n"
            "# TYPE gaitpredict_requests_total counter\n");
    for (int r = 0; r < GP_ROUTE_COUNT; r++)
        for (int i = 0; i < GP_METRIC_STATUSES; i++) {
            unsigned long long v = load(&m->requests[r][i]);
            if (v == 0)
                continue;
            if (STATUSES[i] != 0)
                put(&o, "gaitpredict_requests_total{route=\"%s\",status=\"%d\"} %llu\n",
                    ROUTE_LABELS[r], STATUSES[i], v);
            else
                put(&o, "gaitpredict_requests_total{route=\"%s\",status=\"other\"} %llu\n",
                    ROUTE_LABELS[r], v);
        }
    put(&o, "# HELP gaitpredict_request_duration_seconds Time from the request line "
            "to the response sent.\n"
            "# TYPE gaitpredict_request_duration_seconds histogram\n");
    unsigned long long cum = 0;
    for (int b = 0; b < GP_METRIC_BUCKETS; b++) {
        cum += load(&m->latency_bucket[b]);
        if (b < GP_METRIC_BUCKETS - 1)
            put(&o, "gaitpredict_request_duration_seconds_bucket{le=\"%g\"} %llu\n", BUCKETS[b],
                cum);
        else
            put(&o, "gaitpredict_request_duration_seconds_bucket{le=\"+Inf\"} %llu\n", cum);
    }
    put(&o, "gaitpredict_request_duration_seconds_sum %.6f\n",
        (double)load(&m->latency_sum_us) / 1e6);
    put(&o, "gaitpredict_request_duration_seconds_count %llu\n", load(&m->latency_count));
    put(&o,
        "# HELP gaitpredict_cache_hits_total Predictions served from the cache.\n"
        "# TYPE gaitpredict_cache_hits_total counter\n"
        "gaitpredict_cache_hits_total %llu\n"
        "# HELP gaitpredict_cache_misses_total Predictions computed.\n"
        "# TYPE gaitpredict_cache_misses_total counter\n"
        "gaitpredict_cache_misses_total %llu\n"
        "# HELP gaitpredict_cache_errors_total Cache reads or writes that failed "
        "(the prediction was served anyway).\n"
        "# TYPE gaitpredict_cache_errors_total counter\n"
        "gaitpredict_cache_errors_total %llu\n"
        "# HELP gaitpredict_not_modified_total Predictions answered 304 from If-None-Match.\n"
        "# TYPE gaitpredict_not_modified_total counter\n"
        "gaitpredict_not_modified_total %llu\n"
        "# HELP gaitpredict_cache_writes_skipped_total Computed predictions not stored "
        "because the cache's write queue was full (the response never waits for the disk).\n"
        "# TYPE gaitpredict_cache_writes_skipped_total counter\n"
        "gaitpredict_cache_writes_skipped_total %llu\n"
        "# HELP gaitpredict_cache_writes_deferred_total Computed predictions not stored "
        "because their key had been asked for fewer than --cache-min-uses times.\n"
        "# TYPE gaitpredict_cache_writes_deferred_total counter\n"
        "gaitpredict_cache_writes_deferred_total %llu\n"
        "# HELP gaitpredict_cache_lookups_skipped_total Cache misses answered without "
        "reading the file: the key was never stored (a filter of the file's keys).\n"
        "# TYPE gaitpredict_cache_lookups_skipped_total counter\n"
        "gaitpredict_cache_lookups_skipped_total %llu\n"
        "# HELP gaitpredict_cache_rows Predictions stored in the cache.\n"
        "# TYPE gaitpredict_cache_rows gauge\n"
        "gaitpredict_cache_rows %lld\n"
        "# HELP gaitpredict_requests_in_flight Requests being handled.\n"
        "# TYPE gaitpredict_requests_in_flight gauge\n"
        "gaitpredict_requests_in_flight %d\n",
        load(&m->cache_hits), load(&m->cache_misses), load(&m->cache_errors),
        load(&m->not_modified), gp_db_writes_skipped(s->db),
        load(&m->cache_writes_deferred), gp_db_lookups_skipped(s->db), gp_db_rows(s->db),
        atomic_load(&s->inflight));
    gp_hot_stats hs;
    gp_hot_get_stats(s->hot, &hs);
    put(&o,
        "# HELP gaitpredict_hot_cache_hits_total Cache hits served from memory "
        "(part of gaitpredict_cache_hits_total).\n"
        "# TYPE gaitpredict_hot_cache_hits_total counter\n"
        "gaitpredict_hot_cache_hits_total %llu\n"
        "# HELP gaitpredict_hot_cache_misses_total Lookups not in memory "
        "(then tried in the database).\n"
        "# TYPE gaitpredict_hot_cache_misses_total counter\n"
        "gaitpredict_hot_cache_misses_total %llu\n"
        "# HELP gaitpredict_hot_cache_evictions_total Bodies dropped from memory "
        "to stay within its bound.\n"
        "# TYPE gaitpredict_hot_cache_evictions_total counter\n"
        "gaitpredict_hot_cache_evictions_total %llu\n"
        "# HELP gaitpredict_hot_cache_entries Bodies held in memory.\n"
        "# TYPE gaitpredict_hot_cache_entries gauge\n"
        "gaitpredict_hot_cache_entries %zu\n"
        "# HELP gaitpredict_hot_cache_bytes Bytes held in memory (bound: "
        "gaitpredict_hot_cache_max_bytes).\n"
        "# TYPE gaitpredict_hot_cache_bytes gauge\n"
        "gaitpredict_hot_cache_bytes %zu\n"
        "# HELP gaitpredict_hot_cache_max_bytes The configured bound (--hot-cache-bytes).\n"
        "# TYPE gaitpredict_hot_cache_max_bytes gauge\n"
        "gaitpredict_hot_cache_max_bytes %zu\n",
        hs.hits, hs.misses, hs.evictions, hs.entries, hs.bytes, s->cfg->hot_cache_bytes);
    if (o.failed) {
        free(o.p);
        return NULL;
    }
    *len = o.len;
    return o.p;
}
