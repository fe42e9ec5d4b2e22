/**
 * @file test_db.c
 * @brief The SQLite cache: hits and misses, persistence across reopen, LRU
 *        eviction, concurrent writers, and refusal of files it must not use.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <sqlite3.h>

#include "gp_db.h"
#include "fixture.h"

static int setup(void **state) { return fixture_setup(state, "gp_db_test", "cache.sqlite"); }

static int teardown(void **state) { return fixture_remove(state) != 0 ? -1 : 0; }

static gp_db *open_db(const char *path, unsigned conns, long long max_rows)
{
    gp_db_config cfg = {.path = path, .connections = conns, .max_rows = max_rows,
                        .busy_timeout_ms = 5000};
    gp_db *db = NULL;
    char err[256] = "";
    gp_db_status st = gp_db_open(&cfg, &db, err, sizeof err);
    if (st != GP_DB_OK)
        fprintf(stderr, "open: %s\n", err);
    assert_int_equal(st, GP_DB_OK);
    assert_non_null(db);
    return db;
}

static void put(gp_db *db, const char *key, const char *body)
{
    char err[256];
    assert_int_equal(gp_db_put(db, key, "1.0.0", body, strlen(body), err, sizeof err), GP_DB_OK);
}

static int has(gp_db *db, const char *key)
{
    char *body = NULL;
    size_t len = 0;
    char err[256];
    gp_db_status st = gp_db_get(db, key, &body, &len, err, sizeof err);
    assert_int_not_equal(st, GP_DB_ERROR);
    free(body);
    return st == GP_DB_OK;
}

static void test_miss_then_hit(void **state)
{
    fixture *f = *state;
    gp_db *db = open_db(f->path, 2, 0);
    char *body = NULL;
    size_t len = 0;
    char err[256];
    assert_int_equal(gp_db_get(db, "k1", &body, &len, err, sizeof err), GP_DB_MISS);
    assert_null(body);
    put(db, "k1", "{\"x\":1}");
    assert_int_equal(gp_db_get(db, "k1", &body, &len, err, sizeof err), GP_DB_OK);
    assert_int_equal(len, 7);
    assert_string_equal(body, "{\"x\":1}");
    free(body);
    put(db, "k1", "{\"x\":1}"); /* a repeat keeps one row */
    assert_int_equal(gp_db_rows(db), 1);
    assert_int_equal(gp_db_ping(db, err, sizeof err), GP_DB_OK);
    gp_db_close(db);
}

static void test_survives_reopen(void **state)
{
    fixture *f = *state;
    gp_db *db = open_db(f->path, 1, 0);
    put(db, "persist", "body");
    gp_db_close(db);
    db = open_db(f->path, 3, 0);
    assert_int_equal(gp_db_rows(db), 1);
    assert_true(has(db, "persist"));
    gp_db_close(db);
}

static void test_lru_eviction(void **state)
{
    fixture *f = *state;
    gp_db *db = open_db(f->path, 1, 3);
    put(db, "a", "1");
    put(db, "b", "2");
    put(db, "c", "3");
    nanosleep(&(struct timespec){1, 100000000}, NULL); /* hits refresh last_used at most once a second */
    assert_true(has(db, "a"));
    put(db, "d", "4"); /* evicts b, the least recently used */
    assert_int_equal(gp_db_rows(db), 3);
    assert_true(has(db, "a"));
    assert_false(has(db, "b"));
    assert_true(has(db, "c"));
    assert_true(has(db, "d"));
    gp_db_close(db);
}

static gp_db *open_bytes(const char *path, long long max_bytes, size_t write_queue)
{
    gp_db_config cfg = {.path = path, .connections = 1, .max_rows = 0, .max_bytes = max_bytes,
                        .busy_timeout_ms = 5000, .write_queue_bytes = write_queue};
    gp_db *db = NULL;
    char err[256] = "";
    assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
    return db;
}

/** The byte bound (issue 14 item 3): rows of 3000 body bytes under a bound
 *  of 10000 bytes keep the newest three, oldest evicted first, with and
 *  without write-behind; a body larger than the bound is not stored. */
static void test_byte_bound(void **state)
{
    fixture *f = *state;
    static char body[3001];
    memset(body, 'x', 3000);
    for (int wb = 0; wb < 2; wb++) {
        char path[160];
        snprintf(path, sizeof path, "%s.%d", f->path, wb);
        gp_db *db = open_bytes(path, 10000, wb ? 1u << 20 : 0);
        assert_int_equal(gp_db_max_bytes(db), 10000);
        char key[16];
        for (int i = 0; i < 10; i++) {
            snprintf(key, sizeof key, "k%d", i);
            put(db, key, body);
        }
        gp_db_close(db); /* write-behind: stores everything queued */
        db = open_bytes(path, 10000, 0);
        assert_int_equal(gp_db_bytes(db), 9000); /* the running total, read back at open */
        assert_int_equal(gp_db_rows(db), 3);
        assert_false(has(db, "k0"));
        assert_false(has(db, "k6"));
        assert_true(has(db, "k7"));
        assert_true(has(db, "k9"));
        static char big[10002];
        memset(big, 'y', 10001);
        put(db, "big", big);
        assert_false(has(db, "big"));
        assert_true(has(db, "k9"));
        gp_db_close(db);
    }
}

/** Run SQL on path with the sqlite3 command-line tool (to build files of
 *  older schemas); the test is skipped, saying so, where the tool is missing. */
#define SQLITE_CLI_OR_SKIP(name, path, sql)                                                    \
    do {                                                                                       \
        char cmd_[1200];                                                                       \
        snprintf(cmd_, sizeof cmd_, "sqlite3 %s \"%s\"", (path), (sql));                       \
        if (system(cmd_) != 0) {                                                               \
            printf("[  SKIPPED ] %s: sqlite3 command-line tool not found\n", (name));          \
            skip();                                                                            \
        }                                                                                      \
    } while (0)

/** A schema 1 file (rows, no byte total) opens as schema 2 with its bodies
 *  counted; the automatic bound is positive and at most its cap. */
static void test_migration_counts_bytes(void **state)
{
    fixture *f = *state;
    SQLITE_CLI_OR_SKIP("migration_counts_bytes", f->path,
                       "CREATE TABLE cache (key TEXT PRIMARY KEY NOT NULL, model_version "
                       "TEXT NOT NULL, body BLOB NOT NULL, created_ms INTEGER NOT NULL, "
                       "last_used_ms INTEGER NOT NULL); CREATE INDEX cache_lru ON "
                       "cache(last_used_ms); INSERT INTO cache VALUES "
                       "('a','1',zeroblob(1000),1,1),('b','1',zeroblob(234),2,2); "
                       "PRAGMA user_version = 1;");
    gp_db *db = open_bytes(f->path, -1, 0);
    assert_int_equal(gp_db_bytes(db), 1234);
    assert_int_equal(gp_db_rows(db), 2);
    assert_true(gp_db_max_bytes(db) > 0 && gp_db_max_bytes(db) <= GP_DB_AUTO_MAX_BYTES);
    /* rows from before checksums (schema 3) are unverifiable: a miss each,
     * dropped on that read, stored again with a sum by the next put */
    assert_false(has(db, "a"));
    assert_false(has(db, "b"));
    assert_int_equal(gp_db_rows(db), 0);
    put(db, "a", "again");
    assert_true(has(db, "a"));
    char err[256];
    assert_int_equal(gp_db_check(db, f->path, err, sizeof err), GP_DB_HEALTH_OK);
    gp_db_close(db);
}

typedef struct damage_log {
    int calls;
    char op[16];
} damage_log;

static void on_damage(void *cls, const char *op, unsigned rows, const char *msg)
{
    damage_log *d = cls;
    assert_int_equal(rows, 1);
    assert_non_null(strstr(msg, "checksum"));
    d->calls++;
    snprintf(d->op, sizeof d->op, "%s", op);
}

/** Change the first occurrence of `from` in the file to `to` (same length). */
static void patch_file(const char *path, const char *from, const char *to)
{
    FILE *fp = fopen(path, "r+b");
    assert_non_null(fp);
    static char buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf, fp);
    size_t k = strlen(from);
    assert_int_equal(strlen(to), k);
    long at = -1;
    for (size_t i = 0; i + k <= n && at < 0; i++)
        if (memcmp(buf + i, from, k) == 0)
            at = (long)i;
    assert_true(at >= 0);
    assert_int_equal(fseek(fp, at, SEEK_SET), 0);
    assert_int_equal(fwrite(to, 1, k, fp), k);
    fclose(fp);
}

/** One flipped digit inside a stored body, in the file itself (SQLite pages
 *  carry no checksum, so SQLite reads it without complaint): never served,
 *  a miss (the caller recomputes), reported once, and the row stored again
 *  is served. Both write paths (direct and write-behind) store the sum. */
static void test_checksum_flipped_digit(void **state)
{
    fixture *f = *state;
    const char *good = "{\"hip_flexion_deg\":[31.4159,-2.7182]}";
    for (int wb = 0; wb < 2; wb++) {
        char path[160];
        snprintf(path, sizeof path, "%s.%d", f->path, wb);
        damage_log d = {0};
        gp_db_config cfg = {.path = path, .connections = 1, .busy_timeout_ms = 5000,
                            .write_queue_bytes = wb ? 1u << 20 : 0, .on_error = on_damage,
                            .on_error_cls = &d};
        gp_db *db = NULL;
        char err[256] = "";
        assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
        put(db, "hip", good);
        put(db, "other", "{\"x\":1}");
        gp_db_close(db); /* stores what is queued and checkpoints the WAL into the file */
        patch_file(path, "31.4159", "91.4159");

        assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
        char *body = NULL;
        size_t len = 0;
        assert_int_equal(gp_db_get(db, "hip", &body, &len, err, sizeof err), GP_DB_MISS);
        assert_null(body);
        assert_int_equal(d.calls, 1);
        assert_string_equal(d.op, "checksum");
        /* the damaged row is gone: a plain miss now, no second warning */
        assert_int_equal(gp_db_get(db, "hip", &body, &len, err, sizeof err), GP_DB_MISS);
        assert_int_equal(d.calls, 1);
        assert_true(has(db, "other")); /* the undamaged row is served */
        put(db, "hip", good); /* what the daemon does after a miss */
        gp_db_close(db);
        assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
        assert_int_equal(gp_db_get(db, "hip", &body, &len, err, sizeof err), GP_DB_OK);
        assert_string_equal(body, good);
        free(body);
        assert_int_equal(d.calls, 1);
        gp_db_close(db);
    }
}

/** The sum reads the body a word at a time in four lanes and the last
 *  n mod 32 bytes one by one: a changed byte is caught wherever it falls
 *  (first and last byte of a word, of a lane's block, in the tail), on a
 *  body long enough for every path (100 bytes: three 32-byte blocks and a
 *  4-byte tail). */
static void test_checksum_every_position(void **state)
{
    fixture *f = *state;
    const size_t positions[] = {0, 5, 8, 23, 29, 61, 93, 96, 97};
    for (size_t i = 0; i < sizeof positions / sizeof positions[0]; i++) {
        char path[160];
        snprintf(path, sizeof path, "%s.p%zu", f->path, i);
        damage_log d = {0};
        gp_db_config cfg = {.path = path, .connections = 1, .busy_timeout_ms = 5000,
                            .on_error = on_damage, .on_error_cls = &d};
        char body[101];
        memset(body, 'a', 100);
        body[100] = '\0';
        memcpy(body + positions[i], "QZQ", 3);
        gp_db *db = NULL;
        char err[256] = "";
        assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
        put(db, "long", body);
        gp_db_close(db);
        patch_file(path, "QZQ", "QYQ"); /* one byte, at positions[i] + 1 */
        assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
        char *got = NULL;
        size_t len = 0;
        assert_int_equal(gp_db_get(db, "long", &got, &len, err, sizeof err), GP_DB_MISS);
        assert_null(got);
        assert_int_equal(d.calls, 1);
        gp_db_close(db);
    }
}

/** A schema 3 file (rows summed byte-wise) opens as schema 4: its rows are
 *  unverifiable under the new sum, so each is a miss, dropped at that read
 *  with no damage warning, and stored again by the next put. */
static void test_migration_from_bytewise_sums(void **state)
{
    fixture *f = *state;
    SQLITE_CLI_OR_SKIP(
        "migration_from_bytewise_sums", f->path,
        "CREATE TABLE cache (key TEXT PRIMARY KEY NOT NULL, model_version TEXT NOT NULL, "
        "body BLOB NOT NULL, created_ms INTEGER NOT NULL, last_used_ms INTEGER NOT NULL, "
        "body_sum INTEGER); CREATE INDEX cache_lru ON cache(last_used_ms); CREATE TABLE "
        "cache_size (id INTEGER PRIMARY KEY CHECK (id = 1), body_bytes INTEGER NOT NULL); "
        "INSERT INTO cache_size VALUES (1, 0); CREATE TRIGGER cache_size_ins AFTER INSERT ON "
        "cache BEGIN UPDATE cache_size SET body_bytes = body_bytes + length(NEW.body) WHERE "
        "id = 1; END; CREATE TRIGGER cache_size_del AFTER DELETE ON cache BEGIN UPDATE "
        "cache_size SET body_bytes = body_bytes - length(OLD.body) WHERE id = 1; END; INSERT "
        "INTO cache VALUES ('a','1',x'7b7d',1,1,12345); PRAGMA user_version = 3;");
    damage_log d = {0};
    gp_db_config cfg = {.path = f->path, .connections = 1, .busy_timeout_ms = 5000,
                        .on_error = on_damage, .on_error_cls = &d};
    gp_db *db = NULL;
    char err[256] = "";
    assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
    assert_int_equal(gp_db_rows(db), 1);
    assert_false(has(db, "a"));
    assert_int_equal(gp_db_rows(db), 0);
    assert_int_equal(d.calls, 0); /* not damage: summed another way */
    put(db, "a", "{}");
    assert_true(has(db, "a"));
    gp_db_close(db);
}

typedef struct worker_arg {
    gp_db *db;
    int id;
    int failures;
} worker_arg;

static void *worker(void *p)
{
    worker_arg *w = p;
    char key[32], err[256];
    for (int i = 0; i < 50; i++) {
        snprintf(key, sizeof key, "k%d", i % 10); /* all threads share keys */
        if (gp_db_put(w->db, key, "1.0.0", "v", 1, err, sizeof err) != GP_DB_OK)
            w->failures++;
        char *body = NULL;
        size_t len;
        if (gp_db_get(w->db, key, &body, &len, err, sizeof err) != GP_DB_OK)
            w->failures++;
        free(body);
    }
    return NULL;
}

static void test_concurrent(void **state)
{
    fixture *f = *state;
    gp_db *db = open_db(f->path, 4, 0);
    pthread_t th[8];
    worker_arg args[8];
    for (int i = 0; i < 8; i++) {
        args[i] = (worker_arg){db, i, 0};
        assert_int_equal(pthread_create(&th[i], NULL, worker, &args[i]), 0);
    }
    for (int i = 0; i < 8; i++) {
        pthread_join(th[i], NULL);
        assert_int_equal(args[i].failures, 0);
    }
    assert_int_equal(gp_db_rows(db), 10);
    gp_db_close(db);
}

static void test_refuses_bad_files(void **state)
{
    fixture *f = *state;
    char err[256] = "";
    gp_db *db = NULL;
    gp_db_config cfg = {.path = "/nonexistent-dir/x/cache.sqlite", .connections = 1};
    assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_ERROR);
    assert_null(db);
    assert_non_null(strstr(err, "/nonexistent-dir/x/cache.sqlite"));

    /* not a database: refused, and left as it was */
    FILE *fp = fopen(f->path, "w");
    assert_non_null(fp);
    fputs("this is not an SQLite database, and it is not ours to overwrite\n", fp);
    fclose(fp);
    cfg.path = f->path;
    err[0] = '\0';
    assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_ERROR);
    assert_null(db);
    assert_true(strlen(err) > 0);
    fp = fopen(f->path, "r");
    char line[128];
    assert_non_null(fgets(line, sizeof line, fp));
    fclose(fp);
    assert_non_null(strstr(line, "not ours"));
    unlink(f->path);

    /* a schema newer than this build */
    db = open_db(f->path, 1, 0);
    gp_db_close(db);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "sqlite3 '%s' 'PRAGMA user_version = 99'", f->path);
    if (system(cmd) == 0) {
        err[0] = '\0';
        assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_ERROR);
        assert_non_null(strstr(err, "schema version 99"));
    }
}

/* ---- the keys' filter (db/cache.c): a get of a key never stored reads no file ---- */

/** Run sql on the file from a connection of the test's own. */
static void sqlite3_fixture_exec(const char *path, const char *sql)
{
    sqlite3 *d = NULL;
    assert_int_equal(sqlite3_open(path, &d), SQLITE_OK);
    assert_int_equal(sqlite3_busy_timeout(d, 5000), SQLITE_OK);
    assert_int_equal(sqlite3_exec(d, sql, NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(d);
}

static void test_keys_filter_skips_unknown_keys(void **state)
{
    fixture *f = *state;
    gp_db *db = open_db(f->path, 2, 0);
    assert_false(has(db, "never"));
    assert_int_equal(gp_db_lookups_skipped(db), 1);
    put(db, "a", "{\"a\":1}");
    assert_true(has(db, "a")); /* set before the row was written: read from the file */
    assert_int_equal(gp_db_lookups_skipped(db), 1);
    assert_false(has(db, "b"));
    assert_int_equal(gp_db_lookups_skipped(db), 2);
    assert_int_equal(gp_db_lookups_skipped(NULL), 0);
    gp_db_close(db);
}

static void test_keys_filter_holds_the_file_at_open(void **state)
{
    fixture *f = *state;
    gp_db *db = open_db(f->path, 1, 0);
    put(db, "stored-before", "1");
    gp_db_close(db);
    /* a row another connection wrote while no gp_db had the file open */
    sqlite3_fixture_exec(f->path, "INSERT INTO cache (key, model_version, body, created_ms,"
                                  " last_used_ms, body_sum2) VALUES ('foreign', 'x', x'30', 0,"
                                  " 0, 0)");
    db = open_db(f->path, 1, 0);
    assert_true(has(db, "stored-before"));
    /* its sum is wrong (0), so it is a miss, but it was read, not skipped */
    assert_false(has(db, "foreign"));
    assert_int_equal(gp_db_lookups_skipped(db), 0);
    assert_false(has(db, "other"));
    assert_int_equal(gp_db_lookups_skipped(db), 1);
    gp_db_close(db);
}

static void test_keys_filter_write_behind(void **state)
{
    fixture *f = *state;
    gp_db_config cfg = {.path = f->path, .connections = 1, .busy_timeout_ms = 5000,
                        .write_queue_bytes = 1 << 20};
    gp_db *db = NULL;
    char err[256] = "";
    assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
    enum { N = 200 };
    for (int i = 0; i < N; i++) {
        char k[32];
        snprintf(k, sizeof k, "wb%d", i);
        put(db, k, "{}");
        assert_true(has(db, k)); /* queued or stored: never skipped */
    }
    /* once the writer has stored them (out of the queue), read from the file */
    for (int t = 0; t < 1000 && gp_db_rows(db) < N; t++)
        nanosleep(&(struct timespec){0, 10000000}, NULL); /* 10 s at most */
    assert_int_equal(gp_db_rows(db), N);
    for (int i = 0; i < N; i++) {
        char k[32];
        snprintf(k, sizeof k, "wb%d", i);
        assert_true(has(db, k));
    }
    assert_int_equal(gp_db_lookups_skipped(db), 0);
    gp_db_close(db); /* stores the queue */
    assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
    for (int i = 0; i < N; i++) {
        char k[32];
        snprintf(k, sizeof k, "wb%d", i);
        assert_true(has(db, k));
    }
    assert_int_equal(gp_db_lookups_skipped(db), 0);
    gp_db_close(db);
}

/* The filter's quality: 20,000 stored keys in a filter sized for them (the
 * row bound), 20,000 others asked for. With 4 bits of one word a key and
 * about one key per word, an unknown key passes with probability ~2e-5
 * (db/cache.c), so a pass rate above 0.5 % (100 of them) means the probes
 * are broken (e.g. the same word or the same bits for every key); all
 * stored keys must still be found. */
static void test_keys_filter_false_positives_are_rare(void **state)
{
    fixture *f = *state;
    enum { N = 20000 };
    gp_db *db = open_db(f->path, 1, N);
    char err[256];
    for (int i = 0; i < N; i++) {
        char k[48];
        snprintf(k, sizeof k, "gaitpredict/1;leg_length_m=%d", i);
        assert_int_equal(gp_db_put(db, k, "1.0.0", "b", 1, err, sizeof err), GP_DB_OK);
    }
    int found = 0;
    for (int i = 0; i < N; i++) {
        char k[48];
        snprintf(k, sizeof k, "gaitpredict/1;leg_length_m=%d", i);
        found += has(db, k);
    }
    assert_int_equal(found, N);
    const unsigned long long before = gp_db_lookups_skipped(db);
    for (int i = 0; i < N; i++) {
        char k[48];
        snprintf(k, sizeof k, "gaitpredict/1;body_mass_kg=%d", i);
        assert_false(has(db, k));
    }
    const unsigned long long skipped = gp_db_lookups_skipped(db) - before;
    assert_true(skipped >= N - 100);
    gp_db_close(db);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_miss_then_hit, setup, teardown),
        cmocka_unit_test_setup_teardown(test_keys_filter_skips_unknown_keys, setup, teardown),
        cmocka_unit_test_setup_teardown(test_keys_filter_holds_the_file_at_open, setup, teardown),
        cmocka_unit_test_setup_teardown(test_keys_filter_write_behind, setup, teardown),
        cmocka_unit_test_setup_teardown(test_keys_filter_false_positives_are_rare, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(test_survives_reopen, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lru_eviction, setup, teardown),
        cmocka_unit_test_setup_teardown(test_concurrent, setup, teardown),
        cmocka_unit_test_setup_teardown(test_refuses_bad_files, setup, teardown),
        cmocka_unit_test_setup_teardown(test_byte_bound, setup, teardown),
        cmocka_unit_test_setup_teardown(test_migration_counts_bytes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_checksum_flipped_digit, setup, teardown),
        cmocka_unit_test_setup_teardown(test_checksum_every_position, setup, teardown),
        cmocka_unit_test_setup_teardown(test_migration_from_bytewise_sums, setup, teardown),
    };
    return cmocka_run_group_tests_name("db", tests, NULL, NULL);
}
