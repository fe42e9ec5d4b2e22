/**
 * @file gp_server.h
 * @brief The daemon's internals: configuration, logging, metrics, and the
 *        per-request state the libmicrohttpd callbacks share.
 *
 * Everything mutable lives in one gp_server owned by main(); the callbacks
 * get it as their closure. Counters are atomics; nothing is global.
 */
#ifndef GP_SERVER_H
#define GP_SERVER_H

#include <stdatomic.h>
#include <stddef.h>
#include <time.h>

#include <microhttpd.h>

#include "gp_db.h"
#include "gp_export.h"
#include "gp_hot.h"

/* ---- configuration ------------------------------------------------------ */

enum gp_log_level { GP_LOG_ERROR = 0, GP_LOG_WARN, GP_LOG_INFO, GP_LOG_DEBUG };

typedef struct gp_server_config {
    const char *bind;            /**< IPv4 or IPv6 address literal */
    unsigned port;               /**< 0: any free port (logged at start) */
    const char *db_path;
    unsigned threads;            /**< MHD thread pool size = DB pool size */
    size_t max_body_bytes;
    size_t max_upload_bytes;     /**< lab-data uploads (POST /v1/inverse-dynamics, /v1/comparisons) */
    unsigned max_connections;
    long long cache_max_rows;
    long long cache_max_bytes;   /**< body bytes in the cache; 0 none, -1 automatic (gp_db.h) */
    unsigned cache_min_uses;     /**< a miss is stored from its key's N-th ask (gp_door.h) */
    size_t hot_cache_bytes;      /**< in-memory LRU of hot bodies; 0 = off */
    int busy_timeout_ms;
    unsigned connection_timeout_s;
    int log_level;
    /** Test-only (GAITPREDICT_TEST_MODEL_VERSION): the model version used
     *  in cache keys, to prove a version change misses. */
    const char *key_model_version;
    /* security (server/security.c, docs/security.md) */
    const char *records_db;      /**< NULL: gaitpredict-records.sqlite beside db_path */
    const char *jobs_db;         /**< NULL: the jobs rows in db_path (the cache file); a
                                      PostgreSQL connection string shares them (gp_pg.h) */
    const char *anonymous;       /**< "loopback" | "off": anonymous predict on loopback */
    const char *tls_cert, *tls_key; /**< PEM files; both or neither */
    int rate_limit_per_s;        /**< per client; -1 auto (off on loopback, 50 elsewhere) */
    int rate_limit_burst;        /**< bucket size; 0: twice the rate */
    int max_conn_per_ip;         /**< -1 auto (off on loopback, 64 elsewhere); 0 off */
    size_t max_header_bytes;     /**< request line + headers (MHD memory pool) */
    /* deadlines and each client's share of the body budgets (server/conn_guard.c) */
    unsigned request_head_timeout_s;   /**< accept (or the previous request's end) to full head */
    unsigned request_body_timeout_s;   /**< full head to the last body byte */
    unsigned request_body_grace_s;     /**< before the minimum body rate applies */
    size_t request_body_min_bytes_per_s; /**< average body rate after the grace; 0 = off */
    unsigned max_uploads_per_client;   /**< upload-route bodies held per address; 0 = no cap */
    int check_at_start;          /**< quick_check both databases at start */
    /* Ren jobs (server/jobs.c, gp_jobs.h) */
    unsigned job_workers;        /**< solver threads, apart from the HTTP pool */
    size_t job_queue_size;       /**< queued jobs beyond which POST /v1/jobs gets 503 */
    /* per-key job quotas (issue 14 item 4; server/jobs.c): 0 = none */
    size_t job_queue_per_key;    /**< one key's jobs queued or running; beyond, 429 */
    long long job_evaluations_per_key; /**< one key's evaluations (starts x
                                            max_evaluations) queued or running */

    /** The FHIR CodeSystem's canonical URL (gp_export_check_codesystem_url);
     *  NULL: GP_EXPORT_FHIR_CODESYSTEM_PATH on the listen address
     *  (gp_server.fhir_codesystem_url has the one in use). */
    const char *fhir_codesystem_url;
} gp_server_config;

/** Outcome of parsing argv and the environment. */
enum gp_config_result { GP_CONFIG_OK, GP_CONFIG_EXIT_OK, GP_CONFIG_ERROR };

/**
 * Defaults, then GAITPREDICT_* environment variables, then flags (which
 * win). --help/--version print and return GP_CONFIG_EXIT_OK; a bad value
 * prints one line to stderr and returns GP_CONFIG_ERROR. Strings in *cfg
 * point into argv, the environment or static storage.
 */
enum gp_config_result gp_config_parse(int argc, char **argv, gp_server_config *cfg);

/* ---- metrics ------------------------------------------------------------ */

/** Route ids (gp_routes' order); GP_ROUTE_OTHER for unmatched paths. */
enum gp_route_id {
    GP_ROUTE_PREDICTIONS = 0,
    GP_ROUTE_HEALTH,
    GP_ROUTE_RECORDS,   /**< /v1/records (server/records_http.c) */
    GP_ROUTE_AUDIT,     /**< /v1/audit */
    GP_ROUTE_VERSION,
    GP_ROUTE_OPENAPI,
    GP_ROUTE_METRICS,
    GP_ROUTE_WEB,       /**< the web page and its files (server/web.c) */
    GP_ROUTE_JOBS,      /**< /v1/jobs and /v1/jobs/{id} (server/jobs.c) */
    GP_ROUTE_LAB,       /**< /v1/inverse-dynamics, /v1/comparisons (server/handlers_lab.c) */
    GP_ROUTE_FHIR,      /**< GP_EXPORT_FHIR_CODESYSTEM_PATH, the CodeSystem */
    GP_ROUTE_OTHER,
    GP_ROUTE_COUNT
};

#define GP_METRIC_STATUSES 21 /* see metrics.c STATUSES */
#define GP_METRIC_BUCKETS 13

typedef struct gp_metrics {
    atomic_ullong requests[GP_ROUTE_COUNT][GP_METRIC_STATUSES];
    atomic_ullong latency_bucket[GP_METRIC_BUCKETS]; /**< cumulative at render */
    atomic_ullong latency_count;
    atomic_ullong latency_sum_us;
    atomic_ullong cache_hits, cache_misses, cache_errors, not_modified;
    /** misses not stored: their key had fewer than cache_min_uses asks */
    atomic_ullong cache_writes_deferred;
} gp_metrics;

/* ---- the server --------------------------------------------------------- */

typedef struct gp_server {
    const gp_server_config *cfg;
    gp_db *db;
    gp_hot *hot; /**< NULL when --hot-cache-bytes is 0 */
    /** asks per cache key (gp_door.h); NULL when --cache-min-uses is 1
     *  (every miss stored, nothing counted) */
    struct gp_door *door;
    gp_metrics metrics;
    atomic_int inflight; /**< requests between first callback and completion */
    /** Bytes of request-body buffers held by all requests together; bounded
     *  by GP_BODY_BUDGET_UPLOADS x max_upload_bytes (server/http.c). */
    atomic_size_t body_bytes;
    /** The same for the upload routes (GP_ROUTE_BODY_UPLOAD), apart, so that
     *  slow uploads never refuse a prediction or a record (server/http.c). */
    atomic_size_t upload_bytes;
    struct gp_guard *guard;  /**< connection deadlines (server/conn_guard.c) */
    struct timespec started;
    struct gp_security *sec; /**< keys, records, limits, TLS (gp_security.h) */
    struct gp_jobs *jobs;    /**< Ren job queue and workers (gp_jobs.h) */
    /** The CodeSystem canonical URL Bundles carry; set once before serving. */
    char fhir_codesystem_url[GP_EXPORT_FHIR_URL_MAX + 1];
    /** GET /fhir/CodeSystem/gaitpredict's body, rendered once from
     *  fhir_codesystem_url before serving (it depends on nothing else) and
     *  sent by reference; read-only while MHD runs, freed after it stops. */
    char *fhir_codesystem;
    size_t fhir_codesystem_len;
} gp_server;

/* ---- connection deadlines and shares (conn_guard.c) ---------------------- */

/** One connection as the guard sees it (MHD's socket context). */
typedef struct gp_conn gp_conn;

enum gp_conn_phase { GP_PHASE_HEAD = 0, GP_PHASE_BODY, GP_PHASE_ANSWER };
/** Why the guard closed a connection. */
enum gp_guard_kill { GP_KILL_NONE = 0, GP_KILL_HEAD, GP_KILL_BODY_DEADLINE, GP_KILL_BODY_RATE };
/** Which body budget a request draws from. */
enum gp_body_class { GP_BODY_NONE = 0, GP_BODY_SMALL, GP_BODY_UPLOAD };

/** Start the reaper thread (before MHD); 0 or -1. */
int gp_guard_start(gp_server *s);
/** Stop it and free the list (after MHD_stop_daemon). */
void gp_guard_stop(gp_server *s);
/** MHD_OPTION_NOTIFY_CONNECTION callback; cls is the gp_server. */
void gp_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                     enum MHD_ConnectionNotificationCode toe);
/** This connection's state, NULL if untracked. */
gp_conn *gp_guard_conn(struct MHD_Connection *c);
/** Enter a phase now (enum gp_conn_phase); resets the body count. */
void gp_guard_phase(gp_conn *k, int phase);
/** Count n body bytes; the GP_KILL_* deadline already past, or 0. */
int gp_guard_body(const gp_server *s, gp_conn *k, size_t n);
/** Whether (why) the guard closed this connection: GP_KILL_*. */
int gp_guard_killed(const gp_conn *k);
/** "head", "body", "body_rate" for logs. */
const char *gp_guard_kill_name(int why);
/** Let k hold a body of body_class if its address holds fewer than cap
 *  (0: no cap) such bodies; 1 if so (or it holds one already), else 0. */
int gp_guard_hold(gp_server *s, gp_conn *k, int body_class, unsigned cap);
/** Drop what gp_guard_hold granted. */
void gp_guard_release(gp_server *s, gp_conn *k);
/**
 * Answer a request while MHD still reads its head, where MHD cannot answer
 * (it would run out of its pool, server/http.c): on a plain socket a
 * complete `status` response with the error body, then the end of our side;
 * on TLS the connection is closed. 1 if the answer was sent.
 */
int gp_guard_refuse_early(gp_server *s, gp_conn *k, int status, const char *code,
                          const char *message);
/**
 * The request state the URI callback made for this connection, until the
 * completed callback takes it back (req NULL). MHD does not call the
 * completed callback for a request it drops while still reading its head
 * (its pool ran out, the client went away): the guard then hands the state
 * to gp_http_completed when the connection closes, so it is logged and
 * freed, never leaked.
 */
void gp_guard_pending(gp_conn *k, void *req);

/** State of one request, from the URI callback to the completed callback. */
typedef struct gp_req {
    struct timespec start;
    char path[128];      /**< without the query string (never logged) */
    const char *route_tmpl; /**< the matched route's path (gp_route.path), NULL if none:
                                 what the access log shows (gp_log_route_template) */
    char method[16];
    int route;           /**< enum gp_route_id */
    int dispatched;      /**< the access handler has seen the headers */
    int status;          /**< HTTP status queued, 0 if none */
    const char *cache;   /**< "hit", "miss", "error", "-" */
    char who[20];        /**< API key id, "anonymous" or "-" (access log) */
    int role;            /**< enum gp_role granted to this request */
    char *body;
    size_t body_len, body_cap;
    size_t body_max;     /**< this route's body cap (set when the headers are routed) */
    size_t body_reserved; /**< bytes of the daemon's body budget held (server/http.c) */
    int too_large;
    int body_class;      /**< enum gp_body_class: the budget body_reserved is from */
    gp_conn *conn;       /**< the connection's guard state (may be NULL) */
    int refused_early;   /**< answered by gp_guard_refuse_early: MHD must not go on */
    const char *bad_uri; /**< why the raw URI is refused (400), NULL if fine */
    unsigned query_params; /**< '&'-separated parts of the raw query string */
    int out_format;      /**< gp_export_format asked for by format=, 0: by Accept */
    int vary_accept;     /**< the representation was chosen by Accept: every
                              response says Vary: Accept (server/http.c) */
    /** A CSV's patient_reference ("" when none): it names the download
     *  (gp_export_file_name_for), never the cached body. */
    char out_patient_reference[GP_EXPORT_PATIENT_REF_MAX + 1];
} gp_req;

/* ---- logging (log.c) ---------------------------------------------------- */

/** One line "<time> level=<l> <message>" to stderr if level is enabled. */
void gp_log(const gp_server *s, int level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/**
 * What the access log shows for a request's path: the template of the route
 * it matched (the jobs prefix route as "/v1/jobs/{id}"), or "/{unmatched}" (NULL).
 * Never the path itself: a path or query may carry a patient identifier.
 */
const char *gp_log_route_template(const char *route_path);

/** Parse "error" | "warn" | "info" | "debug"; -1 if unknown. */
int gp_log_level_from_name(const char *name);

/* ---- metrics (metrics.c) ------------------------------------------------ */

/** Count one finished request. */
void gp_metrics_record(gp_metrics *m, int route, int status, double seconds);

/** Prometheus text format; malloc'd, the caller frees; NULL on OOM. */
char *gp_metrics_render(const gp_server *s, size_t *len);

/** Route label for metrics. */
const char *gp_route_label(int route);

/* ---- HTTP (http.c) and handlers (handlers.c) ---------------------------- */

/** The libmicrohttpd access handler; cls is the gp_server. */
enum MHD_Result gp_http_access(void *cls, struct MHD_Connection *conn, const char *url,
                               const char *method, const char *version,
                               const char *upload_data, size_t *upload_data_size,
                               void **req_cls);
/** URI callback: allocates the gp_req before headers are parsed. */
void *gp_http_uri_log(void *cls, const char *uri, struct MHD_Connection *conn);
/** Completed callback: access log line, metrics, frees the gp_req. */
void gp_http_completed(void *cls, struct MHD_Connection *conn, void **req_cls,
                       enum MHD_RequestTerminationCode toe);

/** Queue a response (takes ownership of a malloc'd body). */
enum MHD_Result gp_http_respond(gp_req *r, struct MHD_Connection *conn, int status,
                                const char *content_type, char *body, size_t len,
                                const char *const *headers);
/**
 * Queue a response whose body stays owned by someone else: release(cls) is
 * called once MHD is done with it (also when queueing fails).
 */
enum MHD_Result gp_http_respond_ref(gp_req *r, struct MHD_Connection *conn, int status,
                                    const char *content_type, const char *body, size_t len,
                                    void (*release)(void *), void *cls,
                                    const char *const *headers);
/** Queue {"error":{...}}. */
enum MHD_Result gp_http_error(gp_req *r, struct MHD_Connection *conn, int status,
                              const char *code, const char *message);

typedef enum MHD_Result (*gp_handler)(gp_server *s, gp_req *r, struct MHD_Connection *conn);

/** One row of the routing table. */
typedef struct gp_route {
    const char *method;
    const char *path; /**< exact, or a prefix when it ends in an asterisk (jobs/{id}) */
    int id;           /**< enum gp_route_id */
    int has_body;     /**< the handler reads a request body */
    gp_handler handler;
} gp_route;

/** The routing table, terminated by a row with path NULL. */
extern const gp_route gp_routes[];

/** Whether a request path matches a route's path (exact, or prefix + '*'). */
int gp_route_path_matches(const char *route_path, const char *path);

#endif /* GP_SERVER_H */
