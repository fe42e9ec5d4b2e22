/**
 * @file cache.c
 * @brief The SQLite prediction cache behind gp_db.h.
 *
 * One connection per pool slot, each with its statements prepared once at
 * open. WAL lets readers run beside the one writer; the busy timeout makes
 * writers queue instead of failing at once. A hit refreshes last_used at
 * most once a second, so a hot key does not turn every read into a write.
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sqlite3.h>

#include "gp_db.h"

/** A hit refreshes last_used only when it is older than this [ms]. */
#define TOUCH_INTERVAL_MS 1000

/** Schema migrations; migration i brings user_version from i to i + 1. */
static const char *const MIGRATIONS[GP_DB_SCHEMA_VERSION] = {
    "CREATE TABLE cache ("
    "  key TEXT PRIMARY KEY NOT NULL,"
    "  model_version TEXT NOT NULL,"
    "  body BLOB NOT NULL,"
    "  created_ms INTEGER NOT NULL,"
    "  last_used_ms INTEGER NOT NULL"
    ");"
    "CREATE INDEX cache_lru ON cache(last_used_ms);",
};

enum stmt_id { S_GET, S_TOUCH, S_PUT, S_COUNT, S_EVICT, S_PING, S_COUNT_ };

static const char *const SQL[S_COUNT_] = {
    [S_GET] = "SELECT body, last_used_ms FROM cache WHERE key = ?1",
    [S_TOUCH] = "UPDATE cache SET last_used_ms = ?1 WHERE key = ?2",
    [S_PUT] = "INSERT OR IGNORE INTO cache(key, model_version, body, created_ms, last_used_ms)"
              " VALUES (?1, ?2, ?3, ?4, ?4)",
    [S_COUNT] = "SELECT count(*) FROM cache",
    [S_EVICT] = "DELETE FROM cache WHERE rowid IN"
                " (SELECT rowid FROM cache ORDER BY last_used_ms, rowid LIMIT ?1)",
    [S_PING] = "SELECT count(*) FROM (SELECT 1 FROM cache LIMIT 1)",
};

typedef struct conn {
    sqlite3 *db;
    sqlite3_stmt *st[S_COUNT_];
} conn;

struct gp_db {
    conn *conns;
    conn **free_list; /**< stack of idle connections */
    unsigned nconns, nfree;
    pthread_mutex_t lock;
    pthread_cond_t idle;
    long long max_rows;
    atomic_llong rows;
};

static void set_err(char *errbuf, size_t errlen, const char *what, sqlite3 *db, int rc)
{
    if (errbuf == NULL || errlen == 0)
        return;
    snprintf(errbuf, errlen, "%s: %s", what, db != NULL ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
}

static long long now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void conn_close(conn *c)
{
    for (int i = 0; i < S_COUNT_; i++)
        sqlite3_finalize(c->st[i]);
    if (c->db != NULL)
        sqlite3_close(c->db);
    memset(c, 0, sizeof *c);
}

/** Run SQL returning no rows (or ignoring them); 1 on success. */
static int exec_sql(sqlite3 *db, const char *sql, const char *what, char *errbuf,
                    size_t errlen)
{
    int rc = sqlite3_exec(db, sql, NULL, NULL, NULL);
    if (rc != SQLITE_OK) {
        set_err(errbuf, errlen, what, db, rc);
        return 0;
    }
    return 1;
}

static int user_version(sqlite3 *db, int *out, char *errbuf, size_t errlen)
{
    sqlite3_stmt *st;
    int rc = sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &st, NULL);
    if (rc == SQLITE_OK && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        *out = sqlite3_column_int(st, 0);
        sqlite3_finalize(st);
        return 1;
    }
    set_err(errbuf, errlen, "cannot read the schema version", db, rc);
    sqlite3_finalize(st);
    return 0;
}

/** Bring the schema to GP_DB_SCHEMA_VERSION, one transaction per step. */
static int migrate(sqlite3 *db, const char *path, char *errbuf, size_t errlen)
{
    for (;;) {
        if (!exec_sql(db, "BEGIN IMMEDIATE", "cannot lock the database for migration", errbuf,
                      errlen))
            return 0;
        int v;
        if (!user_version(db, &v, errbuf, errlen)) {
            exec_sql(db, "ROLLBACK", "rollback", NULL, 0);
            return 0;
        }
        if (v == GP_DB_SCHEMA_VERSION)
            return exec_sql(db, "COMMIT", "commit", errbuf, errlen);
        if (v < 0 || v > GP_DB_SCHEMA_VERSION) {
            exec_sql(db, "ROLLBACK", "rollback", NULL, 0);
            snprintf(errbuf, errlen,
                     "%s has schema version %d; this gaitpredictd knows up to %d", path, v,
                     GP_DB_SCHEMA_VERSION);
            return 0;
        }
        char setv[64];
        snprintf(setv, sizeof setv, "PRAGMA user_version = %d", v + 1);
        if (!exec_sql(db, MIGRATIONS[v], "schema migration failed", errbuf, errlen) ||
            !exec_sql(db, setv, "schema migration failed", errbuf, errlen)) {
            exec_sql(db, "ROLLBACK", "rollback", NULL, 0);
            return 0;
        }
        if (!exec_sql(db, "COMMIT", "schema migration failed", errbuf, errlen))
            return 0;
    }
}

static int conn_open(conn *c, const gp_db_config *cfg, int first, char *errbuf, size_t errlen)
{
    memset(c, 0, sizeof *c);
    /* NOMUTEX: a connection is used by one thread at a time (the pool). */
    int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
    int rc = sqlite3_open_v2(cfg->path, &c->db, flags, NULL);
    if (rc != SQLITE_OK) {
        char what[512];
        snprintf(what, sizeof what, "cannot open database %s", cfg->path);
        set_err(errbuf, errlen, what, c->db, rc);
        conn_close(c);
        return 0;
    }
    sqlite3_extended_result_codes(c->db, 1);
    sqlite3_busy_timeout(c->db, cfg->busy_timeout_ms > 0 ? cfg->busy_timeout_ms : 0);
    if (first) {
        /* Reading the mode also proves the file is a database. */
        sqlite3_stmt *st = NULL;
        rc = sqlite3_prepare_v2(c->db, "PRAGMA journal_mode = WAL", -1, &st, NULL);
        if (rc == SQLITE_OK)
            rc = sqlite3_step(st);
        if (rc != SQLITE_ROW ||
            strcmp((const char *)sqlite3_column_text(st, 0), "wal") != 0) {
            char what[512];
            snprintf(what, sizeof what, "cannot use %s as the cache (WAL mode)", cfg->path);
            if (rc == SQLITE_ROW)
                snprintf(errbuf, errlen, "%s: journal mode stays '%s' (read-only?)", what,
                         (const char *)sqlite3_column_text(st, 0));
            else
                set_err(errbuf, errlen, what, c->db, rc);
            sqlite3_finalize(st);
            conn_close(c);
            return 0;
        }
        sqlite3_finalize(st);
        if (!migrate(c->db, cfg->path, errbuf, errlen)) {
            conn_close(c);
            return 0;
        }
    }
    if (!exec_sql(c->db, "PRAGMA synchronous = NORMAL", "cannot set synchronous", errbuf,
                  errlen)) {
        conn_close(c);
        return 0;
    }
    for (int i = 0; i < S_COUNT_; i++) {
        rc = sqlite3_prepare_v3(c->db, SQL[i], -1, SQLITE_PREPARE_PERSISTENT, &c->st[i], NULL);
        if (rc != SQLITE_OK) {
            set_err(errbuf, errlen, "cannot prepare a cache statement", c->db, rc);
            conn_close(c);
            return 0;
        }
    }
    return 1;
}

gp_db_status gp_db_open(const gp_db_config *cfg, gp_db **out, char *errbuf, size_t errlen)
{
    if (cfg == NULL || cfg->path == NULL || out == NULL || cfg->connections == 0) {
        snprintf(errbuf, errlen, "gp_db_open: bad arguments");
        return GP_DB_ERROR;
    }
    gp_db *db = calloc(1, sizeof *db);
    if (db == NULL) {
        snprintf(errbuf, errlen, "out of memory");
        return GP_DB_ERROR;
    }
    db->conns = calloc(cfg->connections, sizeof *db->conns);
    db->free_list = calloc(cfg->connections, sizeof *db->free_list);
    if (db->conns == NULL || db->free_list == NULL) {
        free(db->conns);
        free(db->free_list);
        free(db);
        snprintf(errbuf, errlen, "out of memory");
        return GP_DB_ERROR;
    }
    pthread_mutex_init(&db->lock, NULL);
    pthread_cond_init(&db->idle, NULL);
    db->max_rows = cfg->max_rows;
    for (unsigned i = 0; i < cfg->connections; i++) {
        if (!conn_open(&db->conns[i], cfg, i == 0, errbuf, errlen)) {
            gp_db_close(db);
            return GP_DB_ERROR;
        }
        db->nconns = i + 1;
        db->free_list[db->nfree++] = &db->conns[i];
    }
    conn *c = &db->conns[0];
    long long rows = 0;
    if (sqlite3_step(c->st[S_COUNT]) == SQLITE_ROW)
        rows = sqlite3_column_int64(c->st[S_COUNT], 0);
    sqlite3_reset(c->st[S_COUNT]);
    atomic_store(&db->rows, rows);
    *out = db;
    return GP_DB_OK;
}

void gp_db_close(gp_db *db)
{
    if (db == NULL)
        return;
    for (unsigned i = 0; i < db->nconns; i++)
        conn_close(&db->conns[i]);
    pthread_cond_destroy(&db->idle);
    pthread_mutex_destroy(&db->lock);
    free(db->conns);
    free(db->free_list);
    free(db);
}

static conn *acquire(gp_db *db)
{
    pthread_mutex_lock(&db->lock);
    while (db->nfree == 0)
        pthread_cond_wait(&db->idle, &db->lock);
    conn *c = db->free_list[--db->nfree];
    pthread_mutex_unlock(&db->lock);
    return c;
}

static void release(gp_db *db, conn *c)
{
    pthread_mutex_lock(&db->lock);
    db->free_list[db->nfree++] = c;
    pthread_cond_signal(&db->idle);
    pthread_mutex_unlock(&db->lock);
}

gp_db_status gp_db_get(gp_db *db, const char *key, char **body, size_t *len, char *errbuf,
                       size_t errlen)
{
    if (db == NULL || key == NULL || body == NULL || len == NULL) {
        snprintf(errbuf, errlen, "gp_db_get: bad arguments");
        return GP_DB_ERROR;
    }
    conn *c = acquire(db);
    sqlite3_stmt *st = c->st[S_GET];
    gp_db_status result = GP_DB_ERROR;
    long long last_used = 0;
    int rc = sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        const void *blob = sqlite3_column_blob(st, 0);
        int n = sqlite3_column_bytes(st, 0);
        last_used = sqlite3_column_int64(st, 1);
        char *copy = malloc((size_t)n + 1);
        if (copy == NULL) {
            snprintf(errbuf, errlen, "out of memory reading a cached body");
        } else {
            if (n > 0)
                memcpy(copy, blob, (size_t)n);
            copy[n] = '\0';
            *body = copy;
            *len = (size_t)n;
            result = GP_DB_OK;
        }
    } else if (rc == SQLITE_DONE) {
        result = GP_DB_MISS;
    } else {
        set_err(errbuf, errlen, "cache read failed", c->db, rc);
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);

    long long now = now_ms();
    if (result == GP_DB_OK && now - last_used >= TOUCH_INTERVAL_MS) {
        /* Best effort: a failed refresh only makes eviction less exact. */
        sqlite3_stmt *t = c->st[S_TOUCH];
        sqlite3_bind_int64(t, 1, now);
        sqlite3_bind_text(t, 2, key, -1, SQLITE_STATIC);
        sqlite3_step(t);
        sqlite3_reset(t);
        sqlite3_clear_bindings(t);
    }
    release(db, c);
    return result;
}

gp_db_status gp_db_touch(gp_db *db, const char *key, char *errbuf, size_t errlen)
{
    if (db == NULL || key == NULL) {
        snprintf(errbuf, errlen, "gp_db_touch: bad arguments");
        return GP_DB_ERROR;
    }
    conn *c = acquire(db);
    sqlite3_stmt *t = c->st[S_TOUCH];
    int rc = sqlite3_bind_int64(t, 1, now_ms());
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(t, 2, key, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(t);
    gp_db_status result = GP_DB_OK;
    if (rc != SQLITE_DONE) {
        set_err(errbuf, errlen, "cache touch failed", c->db, rc);
        result = GP_DB_ERROR;
    }
    sqlite3_reset(t);
    sqlite3_clear_bindings(t);
    release(db, c);
    return result;
}

/** Delete the least recently used rows beyond max_rows; recount. */
static int evict(gp_db *db, conn *c, char *errbuf, size_t errlen)
{
    long long excess = atomic_load(&db->rows) - db->max_rows;
    if (excess <= 0)
        return 1;
    sqlite3_stmt *st = c->st[S_EVICT];
    sqlite3_bind_int64(st, 1, excess);
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (rc != SQLITE_DONE) {
        set_err(errbuf, errlen, "cache eviction failed", c->db, rc);
        return 0;
    }
    /* Another process (or a deleted file) may have changed the count. */
    st = c->st[S_COUNT];
    if (sqlite3_step(st) == SQLITE_ROW)
        atomic_store(&db->rows, sqlite3_column_int64(st, 0));
    sqlite3_reset(st);
    return 1;
}

gp_db_status gp_db_put(gp_db *db, const char *key, const char *model_version,
                       const char *body, size_t len, char *errbuf, size_t errlen)
{
    if (db == NULL || key == NULL || model_version == NULL || body == NULL ||
        len > (size_t)0x7fffffff) {
        snprintf(errbuf, errlen, "gp_db_put: bad arguments");
        return GP_DB_ERROR;
    }
    conn *c = acquire(db);
    sqlite3_stmt *st = c->st[S_PUT];
    int rc = sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(st, 2, model_version, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_blob(st, 3, body, (int)len, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(st, 4, now_ms());
    if (rc == SQLITE_OK)
        rc = sqlite3_step(st);
    int added = rc == SQLITE_DONE && sqlite3_changes(c->db) > 0;
    gp_db_status result = GP_DB_OK;
    if (rc != SQLITE_DONE) {
        set_err(errbuf, errlen, "cache write failed", c->db, rc);
        result = GP_DB_ERROR;
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (added) {
        atomic_fetch_add(&db->rows, 1);
        if (db->max_rows > 0 && !evict(db, c, errbuf, errlen))
            result = GP_DB_ERROR;
    }
    release(db, c);
    return result;
}

long long gp_db_rows(gp_db *db)
{
    return db != NULL ? atomic_load(&db->rows) : 0;
}

gp_db_status gp_db_ping(gp_db *db, char *errbuf, size_t errlen)
{
    if (db == NULL) {
        snprintf(errbuf, errlen, "no database");
        return GP_DB_ERROR;
    }
    conn *c = acquire(db);
    sqlite3_stmt *st = c->st[S_PING];
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    gp_db_status result = GP_DB_OK;
    if (rc != SQLITE_ROW) {
        set_err(errbuf, errlen, "database check failed", c->db, rc);
        result = GP_DB_ERROR;
    }
    release(db, c);
    return result;
}
