/**
 * @file main.c
 * @brief gaitpredictd: configuration, the database, the listening socket,
 *        libmicrohttpd's thread pool on epoll, and graceful shutdown.
 *
 * Signals: SIGTERM and SIGINT are blocked in every thread and taken with
 * sigwait() here, so no handler runs asynchronously and nothing global is
 * needed. On one, the daemon stops accepting (quiesce), lets requests in
 * flight finish (up to SHUTDOWN_GRACE_S), stops MHD and closes the
 * database.
 */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "gp_api.h"
#include "gp_door.h"
#include "gp_jobs.h"
#include "gp_security.h"
#include "gp_server.h"

#define SHUTDOWN_GRACE_S 10
#define LISTEN_BACKLOG 1024
/** Cache rows waiting for the database writer (~800 responses): puts wait beyond. */
#define WRITE_QUEUE_BYTES (16u * 1024 * 1024)

/** A batch of cache rows the writer thread could not store (db/cache.c). */
static void db_write_error(void *cls, const char *op, unsigned rows, const char *msg)
{
    gp_server *s = cls;
    atomic_fetch_add(&s->metrics.cache_errors, rows);
    gp_log(s, GP_LOG_WARN, "event=cache_error op=%s rows=%u %s", op, rows, msg);
}

static void mhd_log(void *cls, const char *fmt, va_list ap) __attribute__((format(printf, 2, 0)));
static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    char msg[512];
    vsnprintf(msg, sizeof msg, fmt, ap);
    gp_log(cls, GP_LOG_WARN, "event=http_layer msg=\"%s\"", msg);
}

/** Bind and listen ourselves: clear errors, and port 0 reports its port. */
static int open_listener(const gp_server_config *cfg, unsigned *port_out)
{
    struct sockaddr_storage ss;
    socklen_t sl;
    memset(&ss, 0, sizeof ss);
    struct sockaddr_in *a4 = (struct sockaddr_in *)&ss;
    struct sockaddr_in6 *a6 = (struct sockaddr_in6 *)&ss;
    if (inet_pton(AF_INET, cfg->bind, &a4->sin_addr) == 1) {
        a4->sin_family = AF_INET;
        a4->sin_port = htons((uint16_t)cfg->port);
        sl = sizeof *a4;
    } else if (inet_pton(AF_INET6, cfg->bind, &a6->sin6_addr) == 1) {
        a6->sin6_family = AF_INET6;
        a6->sin6_port = htons((uint16_t)cfg->port);
        sl = sizeof *a6;
    } else {
        fprintf(stderr, "gaitpredictd: --bind must be an IPv4 or IPv6 address (got '%s')\n",
                cfg->bind);
        return -1;
    }
    int fd = socket(ss.ss_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        fprintf(stderr, "gaitpredictd: cannot create a socket: %s\n", strerror(errno));
        return -1;
    }
    int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(fd, (struct sockaddr *)&ss, sl) != 0 || listen(fd, LISTEN_BACKLOG) != 0) {
        int e = errno;
        fprintf(stderr, "gaitpredictd: cannot listen on %s port %u: %s%s\n", cfg->bind,
                cfg->port, strerror(e),
                e == EADDRINUSE ? " (is another gaitpredictd running? try --port)" : "");
        close(fd);
        return -1;
    }
    getsockname(fd, (struct sockaddr *)&ss, &sl);
    *port_out = ss.ss_family == AF_INET6 ? ntohs(a6->sin6_port) : ntohs(a4->sin_port);
    return fd;
}

/**
 * The CodeSystem canonical URL Bundles carry: --fhir-codesystem-url, else
 * GP_EXPORT_FHIR_CODESYSTEM_PATH on the address and port this daemon
 * listens on (https with --tls-cert), which it serves itself. A wildcard
 * bind names no address a client can reach (main warns); behind a proxy
 * or NAT the operator sets the public URL.
 */
static void set_codesystem_url(gp_server *srv, const gp_server_config *cfg, unsigned port)
{
    if (cfg->fhir_codesystem_url != NULL) {
        snprintf(srv->fhir_codesystem_url, sizeof srv->fhir_codesystem_url, "%s",
                 cfg->fhir_codesystem_url);
        return;
    }
    const int v6 = strchr(cfg->bind, ':') != NULL;
    snprintf(srv->fhir_codesystem_url, sizeof srv->fhir_codesystem_url,
             "%s://%s%.64s%s:%u" GP_EXPORT_FHIR_CODESYSTEM_PATH,
             cfg->tls_cert != NULL ? "https" : "http", v6 ? "[" : "", cfg->bind, v6 ? "]" : "",
             port);
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "keys") == 0)
        return gp_keys_main(argc - 1, argv + 1); /* API keys: server/keys_cmd.c */
    gp_server_config cfg;
    switch (gp_config_parse(argc, argv, &cfg)) {
    case GP_CONFIG_EXIT_OK: return 0;
    case GP_CONFIG_ERROR: return 2;
    default: break;
    }

    /* Block before any thread exists, so every thread inherits the mask. */
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);
    signal(SIGPIPE, SIG_IGN);

    static gp_server srv; /* large (counters); one per process, owned here */
    srv.cfg = &cfg;
    clock_gettime(CLOCK_MONOTONIC, &srv.started);

    if (gp_security_check_cache(&srv) != 0) /* a corrupted cache is moved aside */
        return 1;
    char err[512] = "";
    gp_db_config dbc = {.path = cfg.db_path, .connections = cfg.threads,
                        .max_rows = cfg.cache_max_rows, .max_bytes = cfg.cache_max_bytes,
                        .busy_timeout_ms = cfg.busy_timeout_ms,
                        .write_queue_bytes = WRITE_QUEUE_BYTES, /* puts off the request path */
                        .drop_when_full = 1, /* and never waiting for the disk */
                        .on_error = db_write_error, .on_error_cls = &srv};
    if (gp_db_open(&dbc, &srv.db, err, sizeof err) != GP_DB_OK) {
        fprintf(stderr, "gaitpredictd: %s\n", err);
        return 1;
    }

    srv.hot = gp_hot_new(cfg.hot_cache_bytes); /* NULL (off) if 0 or no memory */
    if (cfg.hot_cache_bytes > 0 && srv.hot == NULL)
        gp_log(&srv, GP_LOG_WARN, "event=hot_cache_off reason=out_of_memory");
    /* the admission rule's counts (gp_door.h): a fixed table, made once */
    if (cfg.cache_min_uses > 1) {
        srv.door = gp_door_new(GP_DOOR_SLOTS_LOG2);
        if (srv.door == NULL)
            gp_log(&srv, GP_LOG_WARN,
                   "event=cache_min_uses_off reason=out_of_memory every_miss_stored=1");
    }

    unsigned port = 0;
    int lfd = open_listener(&cfg, &port);
    if (lfd < 0) {
        gp_hot_free(srv.hot);
        gp_door_free(srv.door);
        gp_db_close(srv.db);
        return 1;
    }
    set_codesystem_url(&srv, &cfg, port);
    /* its CodeSystem depends only on that URL: rendered once, served as is */
    srv.fhir_codesystem = gp_export_fhir_codesystem(srv.fhir_codesystem_url,
                                                    &srv.fhir_codesystem_len);
    if (srv.fhir_codesystem == NULL) {
        fprintf(stderr, "gaitpredictd: out of memory rendering the FHIR CodeSystem\n");
        close(lfd);
        gp_hot_free(srv.hot);
        gp_door_free(srv.door);
        gp_db_close(srv.db);
        return 1;
    }
    /* Records database, keys vs bind, TLS, limits (server/security.c). */
    int sec_rc = gp_security_init(&srv);
    if (sec_rc == 0)
        sec_rc = gp_jobs_start(&srv); /* Ren job workers; resumes queued jobs */
    /* head and body deadlines, clients' shares of the body budgets
     * (server/conn_guard.c): its reaper thread, before MHD notifies it */
    if (sec_rc == 0 && gp_guard_start(&srv) != 0) {
        fprintf(stderr, "gaitpredictd: cannot start the connection guard thread\n");
        sec_rc = 1;
    }
    if (sec_rc != 0) {
        close(lfd);
        gp_jobs_stop(&srv);
        gp_guard_stop(&srv);
        gp_security_fini(&srv);
        gp_hot_free(srv.hot);
        gp_door_free(srv.door);
        gp_db_close(srv.db);
        free(srv.fhir_codesystem);
        return sec_rc;
    }

    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_USE_ITC |
                     MHD_USE_ERROR_LOG;
    if (strchr(cfg.bind, ':') != NULL)
        flags |= MHD_USE_IPv6;
    flags |= gp_security_mhd_flags(&srv);
    unsigned per_thread = cfg.max_connections / cfg.threads;
    struct MHD_Daemon *d = MHD_start_daemon(
        flags, 0, NULL, NULL, gp_http_access, &srv,
        MHD_OPTION_EXTERNAL_LOGGER, mhd_log, &srv, /* first, or MHD logs elsewhere */
        MHD_OPTION_LISTEN_SOCKET, (MHD_socket)lfd,
        MHD_OPTION_THREAD_POOL_SIZE, cfg.threads,
        MHD_OPTION_CONNECTION_LIMIT, (per_thread ? per_thread : 1) * cfg.threads,
        MHD_OPTION_CONNECTION_TIMEOUT, cfg.connection_timeout_s,
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, cfg.max_header_bytes,
        MHD_OPTION_ARRAY, gp_security_mhd_options(&srv), /* TLS, per-IP limit */
        MHD_OPTION_URI_LOG_CALLBACK, gp_http_uri_log, &srv,
        MHD_OPTION_NOTIFY_COMPLETED, gp_http_completed, &srv,
        /* every connection registered with the guard, for its deadlines */
        MHD_OPTION_NOTIFY_CONNECTION, gp_guard_notify, &srv,
        MHD_OPTION_END);
    if (d == NULL) {
        fprintf(stderr, "gaitpredictd: cannot start the HTTP server on %s port %u\n", cfg.bind,
                port);
        close(lfd);
        gp_jobs_stop(&srv);
        gp_guard_stop(&srv);
        gp_hot_free(srv.hot);
        gp_door_free(srv.door);
        gp_db_close(srv.db);
        free(srv.fhir_codesystem);
        return 1;
    }
    gp_log(&srv, GP_LOG_INFO, "event=fhir_codesystem url=%s bytes=%zu", srv.fhir_codesystem_url,
           srv.fhir_codesystem_len);
    if (cfg.fhir_codesystem_url == NULL &&
        (strcmp(cfg.bind, "0.0.0.0") == 0 || strcmp(cfg.bind, "::") == 0))
        gp_log(&srv, GP_LOG_WARN,
               "event=fhir_codesystem_url_unresolvable url=%s reason=wildcard_bind "
               "fix=--fhir-codesystem-url_with_the_address_clients_reach",
               srv.fhir_codesystem_url);
    gp_log(&srv, GP_LOG_INFO,
           "event=listening bind=%s port=%u db=%s threads=%u max_body_bytes=%zu "
           "max_connections=%u cache_max_rows=%lld cache_max_bytes=%lld model=%s/%s "
           "cache_rows=%lld cache_min_uses=%u",
           cfg.bind, port, cfg.db_path, cfg.threads, cfg.max_body_bytes, cfg.max_connections,
           cfg.cache_max_rows, gp_db_max_bytes(srv.db), gp_model_get(GP_MODEL_DEFAULT)->name,
           cfg.key_model_version ? cfg.key_model_version : gp_model_get(GP_MODEL_DEFAULT)->version,
           gp_db_rows(srv.db), srv.door != NULL ? cfg.cache_min_uses : 1u);

    int sig = 0;
    while (sigwait(&sigs, &sig) != 0)
        ;
    gp_log(&srv, GP_LOG_INFO, "event=shutdown signal=%s inflight=%d",
           sig == SIGTERM ? "SIGTERM" : "SIGINT", atomic_load(&srv.inflight));

    MHD_socket q = MHD_quiesce_daemon(d); /* no new connections from here */
    if (q != MHD_INVALID_SOCKET)
        close(q);
    for (int i = 0; i < SHUTDOWN_GRACE_S * 100 && atomic_load(&srv.inflight) > 0; i++)
        nanosleep(&(struct timespec){0, 10 * 1000 * 1000}, NULL);
    if (atomic_load(&srv.inflight) > 0)
        gp_log(&srv, GP_LOG_WARN, "event=shutdown_timeout inflight=%d",
               atomic_load(&srv.inflight));
    MHD_stop_daemon(d);
    gp_guard_stop(&srv); /* after MHD: it has notified every connection closed */
    gp_jobs_stop(&srv); /* cancel running solves (rows back to queued), join workers */
    gp_hot_free(srv.hot);
    gp_door_free(srv.door);
    gp_db_close(srv.db);
    gp_security_fini(&srv);
    free(srv.fhir_codesystem); /* after MHD_stop_daemon: no response holds it */
    gp_log(&srv, GP_LOG_INFO, "event=stopped");
    return 0;
}
