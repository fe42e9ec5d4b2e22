/**
 * @file config.c
 * @brief gaitpredictd's configuration: defaults, GAITPREDICT_* environment
 *        variables, then command-line flags, from one table.
 */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gp_api.h"
#include "gp_export.h"
#include "gp_server.h"

/* O_FHIR_URL: a string that must pass gp_export_check_codesystem_url */
enum opt_kind { O_STRING, O_UINT, O_SIZE, O_LLONG, O_INT, O_LEVEL, O_FHIR_URL };

static const struct opt {
    const char *flag;
    const char *env;
    enum opt_kind kind;
    size_t offset;
    long long min, max;
    const char *deflt;
    const char *help;
} OPTS[] = {
    {"bind", "GAITPREDICT_BIND", O_STRING, offsetof(gp_server_config, bind), 0, 0,
     "127.0.0.1", "address to listen on (IPv4 or IPv6 literal)"},
    {"port", "GAITPREDICT_PORT", O_UINT, offsetof(gp_server_config, port), 0, 65535, "8080",
     "TCP port; 0 picks a free one (logged at start)"},
    {"db", "GAITPREDICT_DB", O_STRING, offsetof(gp_server_config, db_path), 0, 0,
     "./gaitpredict-cache.sqlite", "SQLite cache file, created if missing"},
    {"threads", "GAITPREDICT_THREADS", O_UINT, offsetof(gp_server_config, threads), 1, 256,
     "number of CPUs", "worker threads (each with its own database connection)"},
    {"max-body-bytes", "GAITPREDICT_MAX_BODY_BYTES", O_SIZE,
     offsetof(gp_server_config, max_body_bytes), 64, 16 * 1024 * 1024, "16384",
     "largest request body accepted; larger gets 413"},
    {"max-upload-bytes", "GAITPREDICT_MAX_UPLOAD_BYTES", O_SIZE,
     offsetof(gp_server_config, max_upload_bytes), 1024, 256 * 1024 * 1024, "8388608",
     "largest lab-data upload (POST /v1/inverse-dynamics, /v1/comparisons); larger gets 413"},
    {"max-connections", "GAITPREDICT_MAX_CONNECTIONS", O_UINT,
     offsetof(gp_server_config, max_connections), 1, 100000, "1024",
     "simultaneous client connections"},
    {"cache-max-rows", "GAITPREDICT_CACHE_MAX_ROWS", O_LLONG,
     offsetof(gp_server_config, cache_max_rows), 0, LLONG_MAX, "100000",
     "cached predictions kept (least recently used evicted); 0 = no bound"},
    /* the cache's byte bound (issue 14 item 3): gp_db.h */
    {"cache-max-bytes", "GAITPREDICT_CACHE_MAX_BYTES", O_LLONG,
     offsetof(gp_server_config, cache_max_bytes), -1, LLONG_MAX,
     "-1 (a quarter of the free space, at most 1 GiB)",
     "bytes of cached response bodies kept (least recently used evicted); 0 = no bound; "
     "-1: a quarter of the space free for the cache at start, at most 1073741824"},
    /* the admission rule: server/gp_door.h, docs/api.md ("Cache") */
    {"cache-min-uses", "GAITPREDICT_CACHE_MIN_USES", O_UINT,
     offsetof(gp_server_config, cache_min_uses), 1, 16, "2",
     "store a computed prediction (disk and memory) only from the N-th ask for it on, as "
     "nginx's proxy_cache_min_uses; 1: store every one (one-off inputs cost disk writes)"},
    {"hot-cache-bytes", "GAITPREDICT_HOT_CACHE_BYTES", O_SIZE,
     offsetof(gp_server_config, hot_cache_bytes), 0, 1LL << 40, "33554432",
     "memory for the hottest responses in front of the database; 0 = off"},
    {"busy-timeout-ms", "GAITPREDICT_BUSY_TIMEOUT_MS", O_INT,
     offsetof(gp_server_config, busy_timeout_ms), 0, 600000, "2000",
     "wait this long for a database lock before serving uncached"},
    {"connection-timeout-s", "GAITPREDICT_CONNECTION_TIMEOUT_S", O_UINT,
     offsetof(gp_server_config, connection_timeout_s), 1, 3600, "30",
     "close connections idle this long"},
    {"log-level", "GAITPREDICT_LOG_LEVEL", O_LEVEL, offsetof(gp_server_config, log_level), 0,
     0, "info", "error | warn | info (one access line per request) | debug"},
    /* security: server/security.c, docs/security.md */
    {"records-db", "GAITPREDICT_RECORDS_DB", O_STRING, offsetof(gp_server_config, records_db),
     0, 0, "gaitpredict-records.sqlite beside --db",
     "API keys, patient records and the audit log (never replaced): SQLite file, or a "
     "PostgreSQL connection string (postgresql://... or key=value) shared by several daemons"},
    {"jobs-db", "GAITPREDICT_JOBS_DB", O_STRING, offsetof(gp_server_config, jobs_db), 0, 0,
     "the --db file",
     "the jobs queue: SQLite file, or a PostgreSQL connection string shared by several daemons"},
    {"anonymous", "GAITPREDICT_ANONYMOUS", O_STRING, offsetof(gp_server_config, anonymous), 0,
     0, "loopback", "loopback: predictions without a key when bound to loopback | off"},
    {"tls-cert", "GAITPREDICT_TLS_CERT", O_STRING, offsetof(gp_server_config, tls_cert), 0, 0,
     "none", "PEM certificate (chain) file: serve HTTPS"},
    {"tls-key", "GAITPREDICT_TLS_KEY", O_STRING, offsetof(gp_server_config, tls_key), 0, 0,
     "none", "PEM private key file for --tls-cert"},
    {"rate-limit-per-s", "GAITPREDICT_RATE_LIMIT_PER_S", O_INT,
     offsetof(gp_server_config, rate_limit_per_s), -1, 1000000, "-1",
     "requests per second per client (key, else address), 429 beyond; "
     "-1: off on loopback, 50 elsewhere; 0: off"},
    {"rate-limit-burst", "GAITPREDICT_RATE_LIMIT_BURST", O_INT,
     offsetof(gp_server_config, rate_limit_burst), 0, 1000000, "0",
     "token-bucket size; 0: twice the rate"},
    {"max-connections-per-ip", "GAITPREDICT_MAX_CONNECTIONS_PER_IP", O_INT,
     offsetof(gp_server_config, max_conn_per_ip), -1, 100000, "-1",
     "simultaneous connections from one address; -1: off on loopback, 64 elsewhere; 0: off"},
    {"max-header-bytes", "GAITPREDICT_MAX_HEADER_BYTES", O_SIZE,
     offsetof(gp_server_config, max_header_bytes), 4096, 1024 * 1024, "65536",
     "request line + headers per connection; larger gets 431"},
    /* deadlines and shares of the body budgets: server/conn_guard.c */
    {"request-head-timeout-s", "GAITPREDICT_REQUEST_HEAD_TIMEOUT_S", O_UINT,
     offsetof(gp_server_config, request_head_timeout_s), 1, 3600, "10",
     "from accept (or the previous request's end) to a complete request head; "
     "beyond, the connection is closed (idle kept-alive connections too)"},
    {"request-body-timeout-s", "GAITPREDICT_REQUEST_BODY_TIMEOUT_S", O_UINT,
     offsetof(gp_server_config, request_body_timeout_s), 1, 86400, "120",
     "from the complete head to the last body byte; beyond, the connection is closed"},
    {"request-body-grace-s", "GAITPREDICT_REQUEST_BODY_GRACE_S", O_UINT,
     offsetof(gp_server_config, request_body_grace_s), 0, 3600, "5",
     "seconds of a body before --request-body-min-bytes-per-s applies"},
    {"request-body-min-bytes-per-s", "GAITPREDICT_REQUEST_BODY_MIN_BYTES_PER_S", O_SIZE,
     offsetof(gp_server_config, request_body_min_bytes_per_s), 0, 1LL << 30, "1024",
     "a body arriving slower on average (after the grace) is closed; 0 = off"},
    {"max-uploads-per-client", "GAITPREDICT_MAX_UPLOADS_PER_CLIENT", O_UINT,
     offsetof(gp_server_config, max_uploads_per_client), 0, 1000, "2",
     "lab-data uploads one address may send at once (of 8 the daemon buffers); "
     "beyond, 503; 0 = no cap"},
    {"check-at-start", "GAITPREDICT_CHECK_AT_START", O_INT,
     offsetof(gp_server_config, check_at_start), 0, 1, "1",
     "1: PRAGMA quick_check both databases at start (a bad cache is moved aside)"},
    /* Ren jobs: server/jobs.c */
    {"job-workers", "GAITPREDICT_JOB_WORKERS", O_UINT, offsetof(gp_server_config, job_workers),
     1, 64, "1", "threads solving POST /v1/jobs (apart from the HTTP threads)"},
    {"job-queue-size", "GAITPREDICT_JOB_QUEUE_SIZE", O_SIZE,
     offsetof(gp_server_config, job_queue_size), 1, 100000, "16",
     "jobs waiting for a worker; beyond, POST /v1/jobs gets 503 + Retry-After"},
    /* per-key job quotas (issue 14 item 4): server/jobs.c */
    {"job-queue-per-key", "GAITPREDICT_JOB_QUEUE_PER_KEY", O_SIZE,
     offsetof(gp_server_config, job_queue_per_key), 0, 100000, "4",
     "jobs one API key (or all anonymous loopback calls together) may have queued or "
     "running; beyond, 429 job_quota; 0 = no quota"},
    {"job-evaluations-per-key", "GAITPREDICT_JOB_EVALUATIONS_PER_KEY", O_LLONG,
     offsetof(gp_server_config, job_evaluations_per_key), 0, LLONG_MAX, "320000",
     "energy evaluations (starts x max_evaluations per Ren job) one API key may have queued "
     "or running; beyond, 429 job_quota; 0 = no quota"},
    /* FHIR export: api/export_fhir.c, docs/api.md ("FHIR R4") */
    {"fhir-codesystem-url", "GAITPREDICT_FHIR_CODESYSTEM_URL", O_FHIR_URL,
     offsetof(gp_server_config, fhir_codesystem_url), 0, 0,
     "http(s)://BIND:PORT" GP_EXPORT_FHIR_CODESYSTEM_PATH,
     "FHIR Bundles' CodeSystem URL as clients reach it (http(s), no query or fragment, "
     "ending " GP_EXPORT_FHIR_CODESYSTEM_TAIL "); served at " GP_EXPORT_FHIR_CODESYSTEM_PATH},
};
#define NOPTS (sizeof OPTS / sizeof OPTS[0])

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gaitpredictd [options]\n"
            "       gaitpredictd keys create --role predict|records|admin [--label TEXT]\n"
            "       gaitpredictd keys list | keys revoke KEY_ID   (API keys; docs/security.md)\n"
            "\n"
            "The gaitpredict HTTP/JSON daemon (API %s, default model %s %s). Every option\n"
            "can also be set by its environment variable; a flag wins over the\n"
            "environment. Flags take --name VALUE or --name=VALUE.\n\n",
            GP_API_VERSION, gp_model_get(GP_MODEL_DEFAULT)->name,
            gp_model_get(GP_MODEL_DEFAULT)->version);
    for (size_t i = 0; i < NOPTS; i++)
        fprintf(f, "  --%-22s %s\n  %-24s %s (default %s)\n", OPTS[i].flag, OPTS[i].env, "",
                OPTS[i].help, OPTS[i].deflt);
    fprintf(f, "  --%-22s this text\n  --%-22s print versions\n\n"
               "SIGTERM or SIGINT: stop accepting, finish requests in flight, close the\n"
               "database, exit 0. Start-up errors exit 1 with one line on stderr.\n",
            "help", "version");
}

static int set_value(const struct opt *o, const char *value, const char *source,
                     gp_server_config *cfg)
{
    char *base = (char *)cfg + o->offset;
    if (o->kind == O_FHIR_URL) {
        char why[160];
        if (gp_export_check_codesystem_url(value, why, sizeof why) != GP_OK) {
            fprintf(stderr, "gaitpredictd: %s %s (got '%.200s')\n", source, why, value);
            return 0;
        }
        memcpy(base, &value, sizeof value);
        return 1;
    }
    if (o->kind == O_STRING) {
        if (value[0] == '\0') {
            fprintf(stderr, "gaitpredictd: %s must not be empty\n", source);
            return 0;
        }
        memcpy(base, &value, sizeof value);
        return 1;
    }
    if (o->kind == O_LEVEL) {
        int lv = gp_log_level_from_name(value);
        if (lv < 0) {
            fprintf(stderr, "gaitpredictd: %s must be error, warn, info or debug (got '%s')\n",
                    source, value);
            return 0;
        }
        memcpy(base, &lv, sizeof lv);
        return 1;
    }
    char *end;
    errno = 0;
    long long v = strtoll(value, &end, 10);
    if (value[0] == '\0' || *end != '\0' || errno != 0 || v < o->min || v > o->max) {
        fprintf(stderr, "gaitpredictd: %s must be an integer between %lld and %lld (got '%s')\n",
                source, o->min, o->max, value);
        return 0;
    }
    switch (o->kind) {
    case O_UINT: {
        unsigned u = (unsigned)v;
        memcpy(base, &u, sizeof u);
        break;
    }
    case O_SIZE: {
        size_t z = (size_t)v;
        memcpy(base, &z, sizeof z);
        break;
    }
    case O_INT: {
        int i = (int)v;
        memcpy(base, &i, sizeof i);
        break;
    }
    default:
        memcpy(base, &v, sizeof v);
        break;
    }
    return 1;
}

enum gp_config_result gp_config_parse(int argc, char **argv, gp_server_config *cfg)
{
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    *cfg = (gp_server_config){
        .bind = "127.0.0.1",
        .port = 8080,
        .db_path = "./gaitpredict-cache.sqlite",
        .threads = ncpu > 0 ? (unsigned)(ncpu < 64 ? ncpu : 64) : 2,
        .max_body_bytes = 16384,
        .max_upload_bytes = 8 * 1024 * 1024,
        .max_connections = 1024,
        .cache_max_rows = 100000,
        .cache_max_bytes = -1, /* automatic: gp_db_auto_max_bytes */
        .cache_min_uses = 2, /* the second ask stores: a one-off is never written */
        .hot_cache_bytes = 32 * 1024 * 1024,
        .busy_timeout_ms = 2000,
        .connection_timeout_s = 30,
        .log_level = GP_LOG_INFO,
        .key_model_version = NULL, /* each model's own version (gp_model.h) */
        .anonymous = "loopback",
        .rate_limit_per_s = -1,
        .max_conn_per_ip = -1,
        .max_header_bytes = 64 * 1024,
        .request_head_timeout_s = 10,   /* deadlines: server/conn_guard.c */
        .request_body_timeout_s = 120,
        .request_body_grace_s = 5,
        .request_body_min_bytes_per_s = 1024,
        .max_uploads_per_client = 2,
        .check_at_start = 1,
        .job_workers = 1,
        .job_queue_size = 16,
        .job_queue_per_key = 4,           /* a quarter of the default queue */
        .job_evaluations_per_key = 320000, /* two of the largest jobs (32 x 5000) */
    };
    for (size_t i = 0; i < NOPTS; i++) {
        const char *v = getenv(OPTS[i].env);
        if (v != NULL && !set_value(&OPTS[i], v, OPTS[i].env, cfg))
            return GP_CONFIG_ERROR;
    }
    /* Hidden, test-only: not in --help (docs/api.md mentions it). */
    const char *tv = getenv("GAITPREDICT_TEST_MODEL_VERSION");
    if (tv != NULL && tv[0] != '\0')
        cfg->key_model_version = tv;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return GP_CONFIG_EXIT_OK;
        }
        if (strcmp(a, "--version") == 0) {
            printf("gaitpredictd %s (api %s, default model %s %s)\n", GP_SERVICE_VERSION,
                   GP_API_VERSION, gp_model_get(GP_MODEL_DEFAULT)->name,
                   gp_model_get(GP_MODEL_DEFAULT)->version);
            return GP_CONFIG_EXIT_OK;
        }
        if (strncmp(a, "--", 2) != 0) {
            fprintf(stderr, "gaitpredictd: unexpected argument '%s' (see --help)\n", a);
            return GP_CONFIG_ERROR;
        }
        const char *name = a + 2, *eq = strchr(name, '=');
        size_t nlen = eq != NULL ? (size_t)(eq - name) : strlen(name);
        const struct opt *o = NULL;
        for (size_t k = 0; k < NOPTS; k++)
            if (strlen(OPTS[k].flag) == nlen && strncmp(OPTS[k].flag, name, nlen) == 0)
                o = &OPTS[k];
        if (o == NULL) {
            fprintf(stderr, "gaitpredictd: unknown option '%s' (see --help)\n", a);
            return GP_CONFIG_ERROR;
        }
        const char *value;
        if (eq != NULL) {
            value = eq + 1;
        } else if (i + 1 < argc) {
            value = argv[++i];
        } else {
            fprintf(stderr, "gaitpredictd: option '%s' needs a value (see --help)\n", a);
            return GP_CONFIG_ERROR;
        }
        char source[64];
        snprintf(source, sizeof source, "--%s", o->flag);
        if (!set_value(o, value, source, cfg))
            return GP_CONFIG_ERROR;
    }
    return GP_CONFIG_OK;
}
