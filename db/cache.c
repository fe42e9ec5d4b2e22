/**
 * @file cache.c
 * @brief The SQLite prediction cache behind gp_db.h.
 *
 * One connection per pool slot, each with its statements prepared once at
 * open. WAL lets readers run beside the one writer; the busy timeout makes
 * writers queue instead of failing at once. A hit refreshes last_used at
 * most once a second, so a hot key does not turn every read into a write.
 *
 * Write-behind (gp_db.h): puts go to a queue, hashed by key so gets see
 * them; a writer thread with its own connection takes the whole queue as a
 * batch and stores it in one transaction (inserts, then eviction). Rows
 * leave the hash only once committed (or given up), so there is no moment
 * at which a put row is in neither place. One writer also means the pool's
 * connections never contend for SQLite's write lock (which the busy
 * handler resolves by sleeping: 1, 2, 5 ... ms).
 *
 * The keys of the file (keys_*): a Bloom filter of every key stored since
 * open and of those the file held at open, so that a get of a key never
 * stored (a clinic's one-off inputs: nearly every request) answers "miss"
 * without a read transaction, whose WAL read lock costs two fcntl calls and
 * the statement ~4 us of a ~65 us miss (docs/performance.md). A key is set
 * before its row is queued or written, so a get never misses a row this
 * process stored; deleted rows keep their bits (a false positive is only a
 * lookup). Rows another process adds while this one is open are not seen
 * until it reopens the file: the file is one daemon's (docs/performance.md,
 * "what stays per instance"), and such a row is only recomputed.
 */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <sqlite3.h>

#include "dbfile.h"
#include "gp_db.h"
#include "pool.h"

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
    /* 2: the stored body bytes as a running total, kept by triggers in the
     * same transaction as every insert and delete (so eviction by bytes
     * never scans the table: measured, SUM(length(body)) reads every row) */
    "CREATE TABLE cache_size (id INTEGER PRIMARY KEY CHECK (id = 1),"
    "  body_bytes INTEGER NOT NULL);"
    "INSERT INTO cache_size VALUES (1, (SELECT coalesce(sum(length(body)), 0) FROM cache));"
    "CREATE TRIGGER cache_size_ins AFTER INSERT ON cache BEGIN"
    "  UPDATE cache_size SET body_bytes = body_bytes + length(NEW.body) WHERE id = 1; END;"
    "CREATE TRIGGER cache_size_del AFTER DELETE ON cache BEGIN"
    "  UPDATE cache_size SET body_bytes = body_bytes - length(OLD.body) WHERE id = 1; END;",
    /* 3: a checksum of key and body (row_sum), checked on every read: SQLite
     * pages carry none, so a flipped bit in the file was served as it came.
     * Rows from before have NULL: unverifiable, so a read treats them as a
     * miss and drops them (the prediction is recomputed and stored again
     * with its sum); nothing is rewritten here, so opening a large cache
     * stays quick. */
    "ALTER TABLE cache ADD COLUMN body_sum INTEGER;",
    /* 4: the checksum read eight bytes at a time (row_sum): byte-wise FNV-1a
     * cost ~7 instructions a byte, ~380,000 for a 54 kB default body, a fifth
     * of a cache miss's instructions (docs/performance.md). The new sum goes
     * in a column of its own, so that rows summed the old way read as NULL,
     * unverifiable: each is a miss at its next read, dropped without a
     * damage warning and stored again, as schema 3 treated rows from before
     * checksums; nothing is rewritten here, so opening a large cache stays
     * quick. body_sum stays, unused (SQLite's ALTER TABLE DROP COLUMN would
     * rewrite the table). */
    "ALTER TABLE cache ADD COLUMN body_sum2 INTEGER;",
};

enum stmt_id {
    S_GET, S_TOUCH, S_PUT, S_COUNT, S_EVICT, S_PING, S_BYTES, S_LRU, S_DROP, S_COUNT_
};

static const char *const SQL[S_COUNT_] = {
    [S_GET] = "SELECT body, last_used_ms, body_sum2 FROM cache WHERE key = ?1",
    [S_TOUCH] = "UPDATE cache SET last_used_ms = ?1 WHERE key = ?2",
    [S_PUT] = "INSERT OR IGNORE INTO cache(key, model_version, body, created_ms, last_used_ms,"
              " body_sum2) VALUES (?1, ?2, ?3, ?4, ?4, ?5)",
    [S_COUNT] = "SELECT count(*) FROM cache",
    [S_EVICT] = "DELETE FROM cache WHERE rowid IN"
                " (SELECT rowid FROM cache ORDER BY last_used_ms, rowid LIMIT ?1)",
    [S_PING] = "SELECT count(*) FROM (SELECT 1 FROM cache LIMIT 1)",
    [S_BYTES] = "SELECT body_bytes FROM cache_size WHERE id = 1",
    /* the eviction order, with each row's size (walks the cache_lru index) */
    [S_LRU] = "SELECT length(body) FROM cache ORDER BY last_used_ms, rowid",
    /* a row that failed its checksum; only if it still holds that sum */
    [S_DROP] = "DELETE FROM cache WHERE key = ?1 AND body_sum2 IS ?2",
};

typedef struct conn {
    sqlite3 *db;
    sqlite3_stmt *st[S_COUNT_];
} conn;

#define QBUCKETS 1024 /* pending-row hash buckets (a power of two) */
/** Rows per writer transaction: large enough to share the commit, small
 *  enough that a producer waiting for queue room waits for one short batch. */
#define BATCH_ROWS 32
/** ... and at most this many body bytes (the first row always goes): a
 *  transaction's rows pass through the WAL file, so a batch of 32 5-MB
 *  responses would need 160 MB of disk before its checkpoint. */
#define BATCH_BYTES (4u * 1024 * 1024)
/** WAL file kept after a checkpoint [bytes] (PRAGMA journal_size_limit). */
#define WAL_KEEP_BYTES (4LL * 1024 * 1024)

/** A row queued for the writer. One allocation: struct, key, version, body. */
typedef struct pending {
    struct pending *next;  /**< queue order */
    struct pending *hnext; /**< hash chain */
    uint64_t hash;
    const char *key, *model_version, *body;
    size_t len, cost;
    long long created_ms;
    char data[];
} pending;

struct gp_db {
    conn *conns;
    unsigned nconns;
    gp_db_pool pool; /**< the idle ones among conns */
    long long max_rows;
    long long max_bytes; /**< effective body-byte bound; <= 0: none */
    atomic_llong rows;
    atomic_llong bytes;  /**< stored body bytes (cache_size), as last read or added */
    /** 1 while the writer's last batch failed for want of space (health). */
    atomic_int write_full;

    /* the keys' filter (the file's comment); keys_words a power of two */
    _Atomic uint64_t *keys;
    size_t keys_words;
    atomic_ullong lookups_skipped; /**< gets answered "miss" by the filter */

    /* write-behind; all under qlock */
    size_t q_limit; /**< 0: no writer, puts write themselves */
    int drop_when_full; /**< a full queue skips the row instead of waiting */
    atomic_ullong skipped; /**< rows not queued because the queue was full */
    conn writer;
    pthread_t wthread;
    int wthread_started, stopping;
    pthread_mutex_t qlock;
    pthread_cond_t qwork, qroom;
    pending *qhead, *qtail; /**< not yet taken by the writer */
    pending *hash[QBUCKETS]; /**< queued and being written */
    size_t qbytes;
    void (*on_error)(void *cls, const char *op, unsigned rows, const char *msg);
    void *on_error_cls;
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
    char jsl[96];
    snprintf(jsl, sizeof jsl, "PRAGMA synchronous = NORMAL; PRAGMA journal_size_limit = %lld",
             WAL_KEEP_BYTES);
    if (!exec_sql(c->db, jsl, "cannot set synchronous", errbuf, errlen)) {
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

static void *writer_main(void *arg);

static void keys_build(gp_db *db, conn *c, long long rows);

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
    if (db->conns == NULL || gp_db_pool_init(&db->pool, cfg->connections) != 0) {
        free(db->conns);
        free(db);
        snprintf(errbuf, errlen, "out of memory");
        return GP_DB_ERROR;
    }
    pthread_mutex_init(&db->qlock, NULL);
    pthread_cond_init(&db->qwork, NULL);
    pthread_cond_init(&db->qroom, NULL);
    db->max_rows = cfg->max_rows;
    for (unsigned i = 0; i < cfg->connections; i++) {
        if (!conn_open(&db->conns[i], cfg, i == 0, errbuf, errlen)) {
            gp_db_close(db);
            return GP_DB_ERROR;
        }
        db->nconns = i + 1;
        gp_db_pool_give(&db->pool, &db->conns[i]);
    }
    conn *c = &db->conns[0];
    long long rows = 0;
    if (sqlite3_step(c->st[S_COUNT]) == SQLITE_ROW)
        rows = sqlite3_column_int64(c->st[S_COUNT], 0);
    sqlite3_reset(c->st[S_COUNT]);
    atomic_store(&db->rows, rows);
    keys_build(db, c, rows);
    long long bytes = 0;
    if (sqlite3_step(c->st[S_BYTES]) == SQLITE_ROW)
        bytes = sqlite3_column_int64(c->st[S_BYTES], 0);
    sqlite3_reset(c->st[S_BYTES]);
    atomic_store(&db->bytes, bytes);
    db->max_bytes = cfg->max_bytes >= 0 ? cfg->max_bytes : gp_db_auto_max_bytes(cfg->path, bytes);
    db->on_error = cfg->on_error; /* the writer's lost batches, damaged rows */
    db->on_error_cls = cfg->on_error_cls;
    if (cfg->write_queue_bytes > 0) {
        if (!conn_open(&db->writer, cfg, 0, errbuf, errlen)) {
            gp_db_close(db);
            return GP_DB_ERROR;
        }
        db->q_limit = cfg->write_queue_bytes;
        db->drop_when_full = cfg->drop_when_full;
        if (pthread_create(&db->wthread, NULL, writer_main, db) != 0) {
            snprintf(errbuf, errlen, "cannot start the cache writer thread");
            gp_db_close(db);
            return GP_DB_ERROR;
        }
        db->wthread_started = 1;
    }
    *out = db;
    return GP_DB_OK;
}

void gp_db_close(gp_db *db)
{
    if (db == NULL)
        return;
    if (db->wthread_started) { /* the writer stores what is queued, then exits */
        pthread_mutex_lock(&db->qlock);
        db->stopping = 1;
        pthread_cond_signal(&db->qwork);
        pthread_mutex_unlock(&db->qlock);
        pthread_join(db->wthread, NULL);
    }
    conn_close(&db->writer);
    for (unsigned i = 0; i < db->nconns; i++)
        conn_close(&db->conns[i]);
    pthread_cond_destroy(&db->qroom);
    pthread_cond_destroy(&db->qwork);
    pthread_mutex_destroy(&db->qlock);
    gp_db_pool_destroy(&db->pool);
    free(db->keys);
    free(db->conns);
    free(db);
}

static conn *acquire(gp_db *db) { return gp_db_pool_take(&db->pool); }

static void release(gp_db *db, conn *c) { gp_db_pool_give(&db->pool, c); }

/* ---- write-behind -------------------------------------------------------- */

#define FNV1A_BASIS 14695981039346656037ULL
#define FNV64_PRIME 1099511628211ULL

/** FNV-1a (64 bits) of n bytes, continuing from h. Each step is a bijection
 *  of the state for a given byte, so two inputs of one length that differ
 *  in a single byte always hash differently. */
static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= FNV64_PRIME;
    }
    return h;
}

static uint64_t key_hash(const char *s)
{
    uint64_t h = fnv1a(FNV1A_BASIS, s, strlen(s));
    return h ^ (h >> 31);
}

/* ---- the keys' filter ----------------------------------------------------
 *
 * A blocked Bloom filter: each key sets 4 bits of one 64-bit word, the word
 * and the bits from a mix of its key_hash (splitmix64's finaliser, so the
 * word index and the bit positions come from different bits of the hash).
 * One word per expected row: with about one key per word a key not stored
 * finds all 4 of its bits set with probability ~(4/64)^4 < 2e-5 (more rows
 * than words only raise that rate: more lookups, never a wrong answer). */

/** Words for a filter of about `rows` keys: a power of two, 2^14..2^26
 *  (128 KiB .. 512 MiB; the daemon's default 100,000 rows: 1 MiB). */
static size_t keys_words_for(long long rows)
{
    size_t w = (size_t)1 << 14;
    while ((long long)w < rows && w < ((size_t)1 << 26))
        w <<= 1;
    return w;
}

static uint64_t keys_mix(uint64_t h)
{
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebULL;
    return h ^ (h >> 31);
}

/** The word of hash h and its 4 bits (bit places from the top 24 bits). */
static uint64_t keys_probe(const gp_db *db, uint64_t h, size_t *word)
{
    const uint64_t m = keys_mix(h);
    *word = (size_t)m & (db->keys_words - 1);
    return 1ULL << (m >> 58) | 1ULL << (m >> 52 & 63) | 1ULL << (m >> 46 & 63) |
           1ULL << (m >> 40 & 63);
}

static void keys_add(gp_db *db, uint64_t h)
{
    if (db->keys == NULL)
        return;
    size_t w;
    const uint64_t bits = keys_probe(db, h, &w);
    atomic_fetch_or_explicit(&db->keys[w], bits, memory_order_relaxed);
}

/** 0 if the key of hash h was never added (so the file does not hold it,
 *  unless another process wrote it since open); 1 if it may have been. */
static int keys_may_hold(const gp_db *db, uint64_t h)
{
    if (db->keys == NULL)
        return 1;
    size_t w;
    const uint64_t bits = keys_probe(db, h, &w);
    return (atomic_load_explicit(&db->keys[w], memory_order_relaxed) & bits) == bits;
}

/** The filter for the file's rows at open (rows of them): every key read
 *  (the primary key's index, so no body is read). Without memory, or if
 *  the read fails, there is no filter: every get asks SQLite, as before. */
static void keys_build(gp_db *db, conn *c, long long rows)
{
    const long long want = db->max_rows > 0 ? db->max_rows : 2 * rows;
    db->keys_words = keys_words_for(want > rows ? want : rows);
    db->keys = calloc(db->keys_words, sizeof *db->keys);
    if (db->keys == NULL)
        return;
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(c->db, "SELECT key FROM cache", -1, &st, NULL);
    while (rc == SQLITE_OK && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        const unsigned char *k = sqlite3_column_text(st, 0);
        keys_add(db, key_hash(k != NULL ? (const char *)k : ""));
        rc = SQLITE_OK;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        free(db->keys);
        db->keys = NULL;
    }
}

/** Eight bytes as a little-endian word, whatever the host's byte order (a
 *  cache file moved between hosts keeps its sums; compilers make this one
 *  load on a little-endian machine). */
static uint64_t load_le64(const unsigned char *p)
{
    return (uint64_t)p[0] | (uint64_t)p[1] << 8 | (uint64_t)p[2] << 16 |
           (uint64_t)p[3] << 24 | (uint64_t)p[4] << 32 | (uint64_t)p[5] << 40 |
           (uint64_t)p[6] << 48 | (uint64_t)p[7] << 56;
}

/**
 * The body's sum, continuing from h: FNV-1a's step (xor, then multiply by
 * its odd prime) applied to 64-bit words instead of bytes, in four
 * independent lanes (words 4i, 4i+1, 4i+2, 4i+3), so the multiplications
 * overlap instead of waiting on each other; the last n mod 32 bytes go in
 * byte-wise, then the length, then the lanes folded one after another.
 * Every step is a bijection of the state given its input (xor with a fixed
 * word; multiplication by an odd number modulo 2^64), and so is each fold
 * step in either operand, so two bodies of one length that differ in a
 * single word (any number of bits within one aligned 8 bytes, or one tail
 * byte) always sum differently, as with byte-wise FNV-1a. Damage spread
 * over several words goes unseen with probability about 2^-64.
 */
static uint64_t body_sum(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    uint64_t lane[4] = {h, h ^ 1, h ^ 2, h ^ 3};
    size_t i = 0;
    for (; i + 32 <= n; i += 32)
        for (int k = 0; k < 4; k++)
            lane[k] = (lane[k] ^ load_le64(p + i + 8 * (size_t)k)) * FNV64_PRIME;
    uint64_t t = fnv1a(lane[0], p + i, n - i);
    t = (t ^ (uint64_t)n) * FNV64_PRIME;
    for (int k = 1; k < 4; k++)
        t = (t ^ lane[k]) * FNV64_PRIME;
    return t ^ (t >> 29);
}

/** The stored checksum of a row (schema 4): FNV-1a over the key and a NUL
 *  (a damaged key must not serve another input's body either), continued
 *  over the body by body_sum, as the bits of an SQLite INTEGER. Against
 *  damage (disk, copies, bit flips), not against someone who can write
 *  the file. */
static sqlite3_int64 row_sum(const char *key, const void *body, size_t len)
{
    uint64_t h = fnv1a(FNV1A_BASIS, key, strlen(key) + 1);
    h = body_sum(h, body, len);
    sqlite3_int64 v;
    memcpy(&v, &h, sizeof v);
    return v;
}

/** The queued row of a key, or NULL; qlock held. */
static pending *pending_find(gp_db *db, uint64_t h, const char *key)
{
    for (pending *p = db->hash[h & (QBUCKETS - 1)]; p != NULL; p = p->hnext)
        if (p->hash == h && strcmp(p->key, key) == 0)
            return p;
    return NULL;
}

/** A get answered from the queue (h the key's key_hash): *found says
 *  whether the key was queued. */
static gp_db_status pending_get(gp_db *db, uint64_t h, const char *key, char **body,
                                size_t *len, int *found, char *errbuf, size_t errlen)
{
    pthread_mutex_lock(&db->qlock);
    pending *p = pending_find(db, h, key);
    gp_db_status r = GP_DB_MISS;
    if (p != NULL) {
        *found = 1;
        char *copy = malloc(p->len + 1);
        if (copy == NULL) {
            snprintf(errbuf, errlen, "out of memory reading a cached body");
            r = GP_DB_ERROR;
        } else {
            memcpy(copy, p->body, p->len);
            copy[p->len] = '\0';
            *body = copy;
            *len = p->len;
            r = GP_DB_OK;
        }
    }
    pthread_mutex_unlock(&db->qlock);
    return r;
}

static gp_db_status enqueue(gp_db *db, const char *key, const char *model_version,
                            const char *body, size_t len, char *errbuf, size_t errlen)
{
    size_t kl = strlen(key) + 1, ml = strlen(model_version) + 1;
    pending *p = malloc(sizeof *p + kl + ml + len);
    if (p == NULL) {
        snprintf(errbuf, errlen, "out of memory queueing a cache row");
        return GP_DB_ERROR;
    }
    memcpy(p->data, key, kl);
    memcpy(p->data + kl, model_version, ml);
    memcpy(p->data + kl + ml, body, len);
    p->key = p->data;
    p->model_version = p->data + kl;
    p->body = p->data + kl + ml;
    p->len = len;
    p->cost = sizeof *p + kl + ml + len;
    p->hash = key_hash(key);
    p->created_ms = now_ms();
    p->next = p->hnext = NULL;
    keys_add(db, p->hash); /* before the row can be stored (the file's comment) */

    pthread_mutex_lock(&db->qlock);
    /* Full: wait for the writer (an empty queue takes any one row), or, in
     * the daemon's mode, do not store this one: a response never waits for
     * the disk, and a row not cached is only a later miss. */
    if (db->drop_when_full && db->qbytes > 0 && db->qbytes + p->cost > db->q_limit) {
        pthread_mutex_unlock(&db->qlock);
        free(p);
        atomic_fetch_add(&db->skipped, 1);
        return GP_DB_OK;
    }
    while (db->qbytes > 0 && db->qbytes + p->cost > db->q_limit && !db->stopping)
        pthread_cond_wait(&db->qroom, &db->qlock);
    if (pending_find(db, p->hash, key) != NULL) { /* queued already: same bytes */
        pthread_mutex_unlock(&db->qlock);
        free(p);
        return GP_DB_OK;
    }
    pending **b = &db->hash[p->hash & (QBUCKETS - 1)];
    p->hnext = *b;
    *b = p;
    if (db->qtail != NULL)
        db->qtail->next = p;
    else
        db->qhead = p;
    db->qtail = p;
    db->qbytes += p->cost;
    pthread_cond_signal(&db->qwork);
    pthread_mutex_unlock(&db->qlock);
    return GP_DB_OK;
}

static int evict(gp_db *db, conn *c, long long incoming, char *errbuf, size_t errlen);

/** A failed write for want of space marks the cache full (health) until a
 *  write succeeds. */
static void note_failure(gp_db *db, sqlite3 *s)
{
    int ec = sqlite3_extended_errcode(s) & 0xff;
    int e = sqlite3_system_errno(s);
    if (ec == SQLITE_FULL || (ec == SQLITE_IOERR && (e == ENOSPC || e == EDQUOT)))
        atomic_store(&db->write_full, 1);
}

/** Store a batch in one transaction; the number of rows lost (0 or all). */
static unsigned write_batch(gp_db *db, pending *batch, char *errbuf, size_t errlen)
{
    conn *c = &db->writer;
    unsigned n = 0;
    for (pending *p = batch; p != NULL; p = p->next)
        n++;
    if (!exec_sql(c->db, "BEGIN IMMEDIATE", "cache write failed (lock)", errbuf, errlen))
        return n;
    long long added = 0, incoming = 0;
    for (pending *p = batch; p != NULL; p = p->next)
        incoming += (long long)p->len;
    /* room first: the freed pages take the new rows, so the file never holds
     * the bound plus a batch */
    int rc = evict(db, c, incoming, errbuf, errlen) ? SQLITE_DONE : SQLITE_ERROR;
    for (pending *p = batch; p != NULL && rc == SQLITE_DONE; p = p->next) {
        sqlite3_stmt *st = c->st[S_PUT];
        rc = sqlite3_bind_text(st, 1, p->key, -1, SQLITE_STATIC);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_text(st, 2, p->model_version, -1, SQLITE_STATIC);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_blob(st, 3, p->body, (int)p->len, SQLITE_STATIC);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(st, 4, p->created_ms);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(st, 5, row_sum(p->key, p->body, p->len));
        if (rc == SQLITE_OK)
            rc = sqlite3_step(st);
        if (rc == SQLITE_DONE)
            added += sqlite3_changes(c->db);
        else
            set_err(errbuf, errlen, "cache write failed", c->db, rc);
        sqlite3_reset(st);
        sqlite3_clear_bindings(st);
    }
    long long before = atomic_fetch_add(&db->rows, added);
    if (rc == SQLITE_DONE && evict(db, c, 0, errbuf, errlen) &&
        exec_sql(c->db, "COMMIT", "cache write failed (commit)", errbuf, errlen)) {
        atomic_store(&db->write_full, 0);
        return 0;
    }
    note_failure(db, c->db);
    exec_sql(c->db, "ROLLBACK", "rollback", NULL, 0);
    atomic_store(&db->rows, before); /* approximate: another process may write too */
    return n;
}

static void *writer_main(void *arg)
{
    gp_db *db = arg;
    char err[256];
    pthread_mutex_lock(&db->qlock);
    for (;;) {
        while (db->qhead == NULL && !db->stopping)
            pthread_cond_wait(&db->qwork, &db->qlock);
        if (db->qhead == NULL)
            break; /* stopping, and everything is stored */
        pending *batch = db->qhead, *last = batch;
        size_t bbytes = batch->len;
        for (int n = 1; n < BATCH_ROWS && last->next != NULL &&
                        bbytes + last->next->len <= BATCH_BYTES;
             n++) {
            last = last->next;
            bbytes += last->len;
        }
        db->qhead = last->next;
        if (db->qhead == NULL)
            db->qtail = NULL;
        last->next = NULL;
        pthread_mutex_unlock(&db->qlock);

        err[0] = '\0';
        unsigned lost = write_batch(db, batch, err, sizeof err);
        if (lost > 0 && db->on_error != NULL)
            db->on_error(db->on_error_cls, "put", lost, err);

        pthread_mutex_lock(&db->qlock);
        while (batch != NULL) { /* committed (or given up): out of the hash */
            pending *p = batch;
            batch = p->next;
            pending **pp = &db->hash[p->hash & (QBUCKETS - 1)];
            while (*pp != p)
                pp = &(*pp)->hnext;
            *pp = p->hnext;
            db->qbytes -= p->cost;
            free(p);
        }
        pthread_cond_broadcast(&db->qroom);
    }
    pthread_mutex_unlock(&db->qlock);
    return NULL;
}

/* ---- reads and synchronous writes ------------------------------------------- */

/**
 * A row whose checksum does not match (or that has none, from before
 * schema 3) is deleted, so the recomputed prediction's put stores it anew
 * and the warning (on_error, op "checksum") comes once per damaged row. If
 * it cannot be deleted (read-only file) it stays a miss on every read, and
 * the warning says so each time.
 */
static void drop_bad_row(gp_db *db, conn *c, const char *key, int legacy,
                         sqlite3_int64 stored, sqlite3_int64 computed)
{
    sqlite3_stmt *st = c->st[S_DROP];
    int rc = sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = legacy ? sqlite3_bind_null(st, 2) : sqlite3_bind_int64(st, 2, stored);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(st);
    int dropped = rc == SQLITE_DONE && sqlite3_changes(c->db) > 0;
    char msg[256];
    if (rc != SQLITE_DONE)
        set_err(msg, sizeof msg, "and it cannot be dropped", c->db, rc);
    else
        snprintf(msg, sizeof msg, "dropped");
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (dropped)
        atomic_fetch_sub(&db->rows, 1);
    if (legacy || db->on_error == NULL)
        return; /* a row from before checksums: not damage, nothing to report */
    char text[400];
    snprintf(text, sizeof text,
             "a cached body failed its checksum (stored %016llx, computed %016llx): not "
             "served, recomputed; %s",
             (unsigned long long)stored, (unsigned long long)computed, msg);
    db->on_error(db->on_error_cls, "checksum", 1, text);
}

gp_db_status gp_db_get(gp_db *db, const char *key, char **body, size_t *len, char *errbuf,
                       size_t errlen)
{
    if (db == NULL || key == NULL || body == NULL || len == NULL) {
        snprintf(errbuf, errlen, "gp_db_get: bad arguments");
        return GP_DB_ERROR;
    }
    const uint64_t h = key_hash(key);
    if (db->q_limit > 0) {
        int found = 0;
        gp_db_status r = pending_get(db, h, key, body, len, &found, errbuf, errlen);
        if (found)
            return r;
    }
    if (!keys_may_hold(db, h)) { /* never stored: no read transaction */
        atomic_fetch_add_explicit(&db->lookups_skipped, 1, memory_order_relaxed);
        return GP_DB_MISS;
    }
    conn *c = acquire(db);
    sqlite3_stmt *st = c->st[S_GET];
    gp_db_status result = GP_DB_ERROR;
    long long last_used = 0;
    int rc = sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(st);
    int bad_sum = 0, legacy = 0;
    sqlite3_int64 stored_sum = 0, want_sum = 0;
    if (rc == SQLITE_ROW) {
        const void *blob = sqlite3_column_blob(st, 0);
        int n = sqlite3_column_bytes(st, 0);
        last_used = sqlite3_column_int64(st, 1);
        legacy = sqlite3_column_type(st, 2) == SQLITE_NULL;
        stored_sum = sqlite3_column_int64(st, 2);
        want_sum = row_sum(key, blob != NULL ? blob : "", (size_t)n);
        bad_sum = legacy || stored_sum != want_sum;
        char *copy = bad_sum ? NULL : malloc((size_t)n + 1);
        if (bad_sum) {
            result = GP_DB_MISS; /* never served: the caller recomputes and stores it */
        } else if (copy == NULL) {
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
    if (bad_sum)
        drop_bad_row(db, c, key, legacy, stored_sum, want_sum);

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

/** Rows to evict, oldest first, for the body bytes beyond max_bytes once
 *  `incoming` more are stored. */
static long long bytes_excess_rows(gp_db *db, conn *c, long long incoming)
{
    if (db->max_bytes <= 0)
        return 0;
    long long bytes = atomic_load(&db->bytes);
    sqlite3_stmt *st = c->st[S_BYTES]; /* the running total: one row */
    if (sqlite3_step(st) == SQLITE_ROW)
        bytes = sqlite3_column_int64(st, 0);
    sqlite3_reset(st);
    atomic_store(&db->bytes, bytes);
    long long need = bytes + incoming - db->max_bytes, freed = 0, k = 0;
    if (need <= 0)
        return 0;
    st = c->st[S_LRU]; /* walks the LRU index; stops once enough is freed */
    while (freed < need && sqlite3_step(st) == SQLITE_ROW) {
        freed += sqlite3_column_int64(st, 0);
        k++;
    }
    sqlite3_reset(st);
    return k;
}

/** Delete the least recently used rows beyond max_rows and beyond
 *  max_bytes of bodies (counting `incoming` bytes about to be stored);
 *  recount. */
static int evict(gp_db *db, conn *c, long long incoming, char *errbuf, size_t errlen)
{
    long long excess = db->max_rows > 0 ? atomic_load(&db->rows) - db->max_rows : 0;
    long long by_bytes = bytes_excess_rows(db, c, incoming);
    if (by_bytes > excess)
        excess = by_bytes;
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
    st = c->st[S_BYTES];
    if (sqlite3_step(st) == SQLITE_ROW)
        atomic_store(&db->bytes, sqlite3_column_int64(st, 0));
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
    if (db->max_bytes > 0 && (long long)len > db->max_bytes)
        return GP_DB_OK; /* larger than the whole bound: not stored (only a cache) */
    if (db->q_limit > 0)
        return enqueue(db, key, model_version, body, len, errbuf, errlen);
    keys_add(db, key_hash(key)); /* before the row is written (the file's comment) */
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
        rc = sqlite3_bind_int64(st, 5, row_sum(key, body, len));
    if (rc == SQLITE_OK)
        rc = sqlite3_step(st);
    int added = rc == SQLITE_DONE && sqlite3_changes(c->db) > 0;
    gp_db_status result = GP_DB_OK;
    if (rc != SQLITE_DONE) {
        set_err(errbuf, errlen, "cache write failed", c->db, rc);
        note_failure(db, c->db);
        result = GP_DB_ERROR;
    } else {
        atomic_store(&db->write_full, 0);
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (added) {
        atomic_fetch_add(&db->rows, 1);
        if (!evict(db, c, 0, errbuf, errlen))
            result = GP_DB_ERROR;
    }
    release(db, c);
    return result;
}

unsigned long long gp_db_writes_skipped(gp_db *db)
{
    return db != NULL ? atomic_load(&db->skipped) : 0ULL;
}

unsigned long long gp_db_lookups_skipped(gp_db *db)
{
    return db != NULL ? atomic_load(&db->lookups_skipped) : 0ULL;
}

long long gp_db_rows(gp_db *db)
{
    return db != NULL ? atomic_load(&db->rows) : 0;
}

long long gp_db_bytes(gp_db *db)
{
    return db != NULL ? atomic_load(&db->bytes) : 0;
}

long long gp_db_max_bytes(gp_db *db)
{
    return db != NULL ? db->max_bytes : 0;
}

gp_db_health gp_db_check(gp_db *db, const char *path, char *errbuf, size_t errlen)
{
    if (gp_db_ping(db, errbuf, errlen) != GP_DB_OK)
        return GP_DB_HEALTH_UNAVAILABLE;
    conn *c = acquire(db);
    int ro = sqlite3_db_readonly(c->db, "main") == 1;
    release(db, c);
    if (ro || access(path, W_OK) != 0) {
        snprintf(errbuf, errlen, "the cache file %s cannot be written", path);
        return GP_DB_HEALTH_READ_ONLY;
    }
    if (atomic_load(&db->write_full)) {
        snprintf(errbuf, errlen, "the cache's last write failed: the disk is full");
        return GP_DB_HEALTH_FULL;
    }
    return (gp_db_health)gp_db_space_health(path, errbuf, errlen);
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
