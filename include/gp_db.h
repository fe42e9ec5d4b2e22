/**
 * @file gp_db.h
 * @brief The prediction cache: SQLite, WAL, a pool of connections with
 *        statements prepared once, schema migrations by PRAGMA
 *        user_version, a row bound with least-recently-used eviction.
 *
 * The cache maps a key (gp_api_cache_key: canonical inputs, options and
 * model version) to a stored response body. It is only a cache: callers
 * treat every failure here as "miss, log it, count it" and serve the
 * computed prediction anyway.
 *
 * Thread-safe: every call takes a connection from the pool for its
 * duration (blocking while all are busy) and returns it. No global state.
 * Error texts are written into caller-owned buffers.
 *
 * Write-behind (write_queue_bytes > 0): gp_db_put only queues a copy; one
 * writer thread with its own connection stores queued rows in batches, one
 * transaction per batch. Queued rows are visible to gp_db_get at once (a
 * repeat request hits), gp_db_close stores everything queued before it
 * returns, and a full queue makes gp_db_put wait for room (memory stays
 * bounded, nothing is dropped). A crash can lose rows still queued, never
 * corrupt the file: each batch is one SQLite transaction (WAL,
 * synchronous=NORMAL: a committed batch survives a process crash; a power
 * cut may roll back the last ones, the file stays consistent). A batch the
 * writer cannot store (locked, full disk) is reported through on_error and
 * dropped: it is only a cache.
 */
#ifndef GP_DB_H
#define GP_DB_H

#include <stddef.h>

/** Newest schema version this build knows (PRAGMA user_version). */
#define GP_DB_SCHEMA_VERSION 1

typedef struct gp_db gp_db;

typedef enum gp_db_status {
    GP_DB_OK = 0,   /**< done (for get: a hit) */
    GP_DB_MISS = 1, /**< get: no such key */
    GP_DB_ERROR = 2 /**< SQLite failed; errbuf says why */
} gp_db_status;

typedef struct gp_db_config {
    const char *path;        /**< database file; created if missing */
    unsigned connections;    /**< pool size, >= 1 (one per worker thread) */
    long long max_rows;      /**< evict least recently used beyond this; <= 0: no bound */
    int busy_timeout_ms;     /**< wait this long for a lock before failing */
    size_t write_queue_bytes; /**< > 0: write-behind, queue bounded by this; 0: puts write */
    /** Write-behind failures: called from the writer thread with the rows
     *  lost and why (op is "put"). May be NULL. */
    void (*on_error)(void *cls, const char *op, unsigned rows, const char *msg);
    void *on_error_cls;
} gp_db_config;

/**
 * Open (creating if needed) and migrate the database, and open the pool.
 * On success *out owns everything; close it with gp_db_close. On failure
 * *out is untouched and errbuf says what went wrong in one line (e.g. the
 * path cannot be created, the file is not a database, its schema is newer).
 */
gp_db_status gp_db_open(const gp_db_config *cfg, gp_db **out, char *errbuf, size_t errlen);

/** Close every connection (checkpointing the WAL). NULL is a no-op. */
void gp_db_close(gp_db *db);

/**
 * Look a key up. GP_DB_OK: *body is a malloc'd copy (NUL-terminated, the
 * caller frees it), *len its length, and the row counts as recently used.
 * GP_DB_MISS: nothing written. GP_DB_ERROR: errbuf says why.
 */
gp_db_status gp_db_get(gp_db *db, const char *key, char **body, size_t *len, char *errbuf,
                       size_t errlen);

/**
 * Store a body under a key (an existing row is kept: results are
 * deterministic), then evict beyond max_rows. The body is copied. With
 * write-behind it is queued (see above) and GP_DB_OK means queued.
 */
gp_db_status gp_db_put(gp_db *db, const char *key, const char *model_version,
                       const char *body, size_t len, char *errbuf, size_t errlen);

/**
 * Mark a key's row as used now (for rows served from a cache in front of
 * this one, so SQLite's LRU eviction still sees them). A missing row is no
 * error: nothing to refresh.
 */
gp_db_status gp_db_touch(gp_db *db, const char *key, char *errbuf, size_t errlen);

/** Rows in the cache as this process counts them (cheap; for metrics). */
long long gp_db_rows(gp_db *db);

/** Whether the database answers a query now (health checks). */
gp_db_status gp_db_ping(gp_db *db, char *errbuf, size_t errlen);

#endif /* GP_DB_H */
