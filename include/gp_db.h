/**
 * @file gp_db.h
 * @brief The prediction cache: SQLite, WAL, a pool of connections with
 *        statements prepared once, schema migrations by PRAGMA
 *        user_version, a row bound and a byte bound with
 *        least-recently-used eviction.
 *
 * The cache maps a key (gp_api_cache_key: canonical inputs, options and
 * model version) to a stored response body. It is only a cache: callers
 * treat every failure here as "miss, log it, count it" and serve the
 * computed prediction anyway.
 *
 * Bounds: max_rows rows and max_bytes bytes of stored bodies (the file is
 * larger by its keys, index and page slack, a few percent for bodies of
 * kilobytes and more, plus a WAL file of 4 MiB kept after a checkpoint, more
 * only while a batch is being written: a batch holds at most 4 MiB of
 * bodies, or one larger row). The least recently used rows are deleted in
 * the same transaction as the insert, before it for the byte bound (room
 * first), so the file stops growing at about the bound: its free pages take
 * the new rows. The body total
 * is a running figure in the table cache_size, kept by triggers (schema 2).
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
 * bounded, nothing is dropped) — or, with drop_when_full, return at once
 * without storing the row (counted by gp_db_writes_skipped): the daemon's
 * mode, so that a burst of misses never waits for the disk. A crash can lose rows still queued, never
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
#define GP_DB_SCHEMA_VERSION 4

/** The automatic byte bound (max_bytes < 0): this fraction of the space
 *  free for the cache at open (free on its filesystem plus its bodies) ... */
#define GP_DB_AUTO_FRACTION 0.25
/** ... capped here [bytes] (1 GiB: about 200 of the largest responses,
 *  samples=10001 at ~5 MB, or 10^5 of the default ~10 kB ones) */
#define GP_DB_AUTO_MAX_BYTES (1LL << 30)
/** A store whose filesystem has less free than this reports "full" in
 *  health [bytes]: 8 MiB, the largest record body (samples=10001, ~5 MB)
 *  with its WAL frames and audit row; a write of that size may fail. */
#define GP_DB_MIN_FREE_BYTES (8LL * 1024 * 1024)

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
    /** evict least recently used beyond this many body bytes; 0: no bound;
     *  < 0: automatic (GP_DB_AUTO_FRACTION of the free space, capped by
     *  GP_DB_AUTO_MAX_BYTES). A body larger than the bound is not stored. */
    long long max_bytes;
    int busy_timeout_ms;     /**< wait this long for a lock before failing */
    size_t write_queue_bytes; /**< > 0: write-behind, queue bounded by this; 0: puts write */
    int drop_when_full;       /**< write-behind: a full queue skips the row, never waits */
    /** Write-behind failures: called from the writer thread with the rows
     *  lost and why (op "put"); and a row that failed its checksum, from
     *  the reading thread (op "checksum", rows 1). May be NULL. */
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

/** Rows gp_db_put did not store because the write-behind queue was full
 *  (drop_when_full); 0 for NULL. */
unsigned long long gp_db_writes_skipped(gp_db *db);

/** Gets answered "miss" without reading the file: the key was never stored
 *  by this process nor held by the file when it was opened (a filter of the
 *  keys, db/cache.c). Rows another process adds while this one has the file
 *  open are therefore not found until it reopens it (only a cache: they are
 *  recomputed). 0 for NULL. */
unsigned long long gp_db_lookups_skipped(gp_db *db);

/**
 * Look a key up. GP_DB_OK: *body is a malloc'd copy (NUL-terminated, the
 * caller frees it), *len its length, and the row counts as recently used.
 * GP_DB_MISS: nothing written. GP_DB_ERROR: errbuf says why.
 * Every row carries a checksum of its key and body (schema 3), checked
 * here: a row that fails it, or has none (stored before schema 3), is
 * never returned: it is a miss, the row is deleted (so the caller's put
 * stores the recomputed body) and a damaged one is reported (on_error).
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

/** Body bytes in the cache as this process counts them (cheap; metrics). */
long long gp_db_bytes(gp_db *db);
/** The byte bound in force (the automatic one resolved at open); 0: none. */
long long gp_db_max_bytes(gp_db *db);

/** Whether the database answers a query now (health checks). */
gp_db_status gp_db_ping(gp_db *db, char *errbuf, size_t errlen);

/** Whether a store can take writes now (health), worst first wins. */
typedef enum gp_db_health {
    GP_DB_HEALTH_OK = 0,
    GP_DB_HEALTH_FULL,        /**< its last write failed for space, or less than
                                   GP_DB_MIN_FREE_BYTES free on its filesystem */
    GP_DB_HEALTH_READ_ONLY,   /**< the file or connection cannot be written */
    GP_DB_HEALTH_UNAVAILABLE  /**< it does not answer a query */
} gp_db_health;

/** "ok" | "full" | "read_only" | "unavailable" */
const char *gp_db_health_name(gp_db_health h);

/** The cache's health (path: its file, for the free-space check). */
gp_db_health gp_db_check(gp_db *db, const char *path, char *errbuf, size_t errlen);

/** The automatic byte bound for a cache at path holding `bytes` of bodies. */
long long gp_db_auto_max_bytes(const char *path, long long bytes);

#endif /* GP_DB_H */
