/**
 * @file test_writebehind.c
 * @brief The cache's write-behind mode: a queued row is a hit at once,
 *        close stores everything queued (the rows survive a reopen), a
 *        full queue waits instead of dropping (or, in the daemon's mode,
 *        skips the row at once and counts it), concurrent writers of the
 *        same and of distinct keys, the row bound still evicts, and a batch
 *        the writer cannot store (database locked) is reported through
 *        on_error while the file stays intact.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <sqlite3.h>

#include "gp_db.h"
#include "fixture.h"

static int setup(void **state) { return fixture_setup(state, "gp_wb_test", "cache.sqlite"); }

static int teardown(void **state) { return fixture_remove(state) != 0 ? -1 : 0; }

typedef struct errors {
    atomic_uint calls, rows;
    char last[256];
} errors;

/* The writer thread calls this; the test thread polls `calls`. So `calls`
 * is counted last: a poller that sees it also sees the message and the
 * rows (seq_cst atomics order the plain write of `last` before it). */
static void on_error(void *cls, const char *op, unsigned rows, const char *msg)
{
    errors *e = cls;
    assert_string_equal(op, "put");
    snprintf(e->last, sizeof e->last, "%s", msg);
    atomic_fetch_add(&e->rows, rows);
    atomic_fetch_add(&e->calls, 1);
}

static long long mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Poll every 2 ms until COND holds or 10 s have passed (the writer thread
 * needs milliseconds; a loaded machine may not run it for a while, so the
 * deadline is far above that, and a COND that never holds still fails the
 * assertion that follows). */
#define WAIT_UNTIL(cond)                                                                       \
    do {                                                                                       \
        const long long until_ = mono_ms() + 10000;                                            \
        while (!(cond) && mono_ms() < until_)                                                  \
            nanosleep(&(struct timespec){0, 2000000}, NULL);                                   \
    } while (0)

static gp_db *open_wb(const char *path, long long max_rows, size_t queue, int busy_ms,
                      errors *e)
{
    gp_db_config cfg = {.path = path, .connections = 2, .max_rows = max_rows,
                        .busy_timeout_ms = busy_ms, .write_queue_bytes = queue,
                        .on_error = on_error, .on_error_cls = e};
    gp_db *db = NULL;
    char err[256] = "";
    gp_db_status st = gp_db_open(&cfg, &db, err, sizeof err);
    if (st != GP_DB_OK)
        fprintf(stderr, "open: %s\n", err);
    assert_int_equal(st, GP_DB_OK);
    return db;
}

static void put(gp_db *db, const char *key, const char *body)
{
    char err[256];
    assert_int_equal(gp_db_put(db, key, "1.0.0", body, strlen(body), err, sizeof err), GP_DB_OK);
}

static int has(gp_db *db, const char *key, const char *want)
{
    char *body = NULL;
    size_t len = 0;
    char err[256];
    gp_db_status st = gp_db_get(db, key, &body, &len, err, sizeof err);
    assert_int_not_equal(st, GP_DB_ERROR);
    int ok = st == GP_DB_OK && (want == NULL || (len == strlen(want) && strcmp(body, want) == 0));
    free(body);
    return ok;
}

/** Rows in the file as another connection sees them. */
/**
 * Take SQLite's write lock from a second connection. The cache's writer can
 * still hold it for a moment after its rows are visible (a reader sees a WAL
 * commit before the writer thread releases the lock, and a loaded machine
 * can preempt it in between), so this waits for it like any other writer:
 * a busy timeout of 5 s, far above the microseconds that window lasts.
 */
static void take_write_lock(sqlite3 *locker)
{
    assert_int_equal(sqlite3_busy_timeout(locker, 5000), SQLITE_OK);
    assert_int_equal(sqlite3_exec(locker, "BEGIN IMMEDIATE", NULL, NULL, NULL), SQLITE_OK);
}

static long long file_rows(const char *path)
{
    sqlite3 *d;
    assert_int_equal(sqlite3_open(path, &d), SQLITE_OK);
    sqlite3_stmt *st;
    assert_int_equal(sqlite3_prepare_v2(d, "SELECT count(*) FROM cache", -1, &st, NULL),
                     SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    long long n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    sqlite3_close(d);
    return n;
}

static void test_queued_is_a_hit_and_close_stores(void **state)
{
    fixture *f = *state;
    errors e = {0};
    gp_db *db = open_wb(f->path, 0, 1 << 20, 2000, &e);
    for (int i = 0; i < 200; i++) {
        char k[32], b[64];
        snprintf(k, sizeof k, "k%d", i);
        snprintf(b, sizeof b, "{\"i\":%d}", i);
        put(db, k, b);
        assert_true(has(db, k, b)); /* at once, stored or not */
    }
    put(db, "k7", "{\"i\":7}"); /* a repeat keeps one row */
    gp_db_close(db);
    assert_int_equal(file_rows(f->path), 200);
    db = open_wb(f->path, 0, 1 << 20, 2000, &e);
    assert_int_equal(gp_db_rows(db), 200);
    assert_true(has(db, "k199", "{\"i\":199}"));
    gp_db_close(db);
    assert_int_equal(atomic_load(&e.calls), 0);
}

typedef struct worker {
    gp_db *db;
    int id;
} worker;

static void *writer(void *arg)
{
    worker *w = arg;
    char body[3000];
    memset(body, 'x', sizeof body - 1);
    body[sizeof body - 1] = '\0';
    for (int i = 0; i < 300; i++) {
        char k[32];
        snprintf(k, sizeof k, "t%d-%d", w->id, i);
        put(w->db, k, body);
        put(w->db, "shared", "same bytes from every thread");
    }
    return NULL;
}

static void test_threads_small_queue(void **state)
{
    fixture *f = *state;
    errors e = {0};
    /* a queue of ~3 rows: producers wait for the writer, nothing dropped */
    gp_db *db = open_wb(f->path, 0, 10000, 5000, &e);
    pthread_t t[4];
    worker w[4];
    for (int i = 0; i < 4; i++) {
        w[i] = (worker){db, i};
        assert_int_equal(pthread_create(&t[i], NULL, writer, &w[i]), 0);
    }
    for (int i = 0; i < 4; i++)
        pthread_join(t[i], NULL);
    gp_db_close(db);
    assert_int_equal(file_rows(f->path), 4 * 300 + 1);
    assert_int_equal(atomic_load(&e.calls), 0);
}

/* The daemon's mode (drop_when_full): with the writer stalled on a lock
 * another connection holds, puts beyond the queue's room return at once
 * without storing their row (counted), instead of waiting for the disk; the
 * queued rows are hits and are all stored once the lock goes; none is
 * reported lost. Without the mode the puts would wait here until the
 * writer's 5 s lock timeout dropped its batch, and nothing would be skipped. */
static void test_full_queue_skips_in_drop_mode(void **state)
{
    fixture *f = *state;
    errors e = {0};
    gp_db_config cfg = {.path = f->path, .connections = 2, .busy_timeout_ms = 5000,
                        .write_queue_bytes = 10000, .drop_when_full = 1,
                        .on_error = on_error, .on_error_cls = &e};
    gp_db *db = NULL;
    char err[256] = "";
    assert_int_equal(gp_db_open(&cfg, &db, err, sizeof err), GP_DB_OK);
    sqlite3 *locker;
    assert_int_equal(sqlite3_open(f->path, &locker), SQLITE_OK);
    take_write_lock(locker);
    char body[2001];
    memset(body, 'x', 2000);
    body[2000] = '\0';
    enum { N = 20 };
    for (int i = 0; i < N; i++) {
        char k[32];
        snprintf(k, sizeof k, "d%d", i);
        put(db, k, body);
    }
    const unsigned long long skipped = gp_db_writes_skipped(db);
    /* ~2 kB rows in a 10 kB queue: at most 5 queued, the rest skipped */
    assert_true(skipped >= N - 5 && skipped < N);
    int hits = 0;
    for (int i = 0; i < N; i++) {
        char k[32];
        snprintf(k, sizeof k, "d%d", i);
        hits += has(db, k, body);
    }
    assert_int_equal(hits, N - (int)skipped);
    assert_int_equal(sqlite3_exec(locker, "ROLLBACK", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(locker);
    gp_db_close(db);
    assert_int_equal(file_rows(f->path), N - (long long)skipped);
    assert_int_equal(atomic_load(&e.calls), 0);
    assert_int_equal(gp_db_writes_skipped(NULL), 0);
}

static void test_bound_evicts(void **state)
{
    fixture *f = *state;
    errors e = {0};
    gp_db *db = open_wb(f->path, 50, 1 << 20, 2000, &e);
    for (int i = 0; i < 500; i++) {
        char k[32];
        snprintf(k, sizeof k, "e%d", i);
        put(db, k, "b");
    }
    gp_db_close(db);
    assert_true(file_rows(f->path) <= 50);
    assert_true(file_rows(f->path) > 0);
}

static void test_locked_reports_and_stays_intact(void **state)
{
    fixture *f = *state;
    errors e = {0};
    gp_db *db = open_wb(f->path, 0, 1 << 20, 200, &e);
    put(db, "before", "1");
    WAIT_UNTIL(file_rows(f->path) >= 1); /* stored by the writer thread */
    assert_int_equal(file_rows(f->path), 1);

    sqlite3 *locker;
    assert_int_equal(sqlite3_open(f->path, &locker), SQLITE_OK);
    take_write_lock(locker);
    put(db, "during", "2");
    assert_true(has(db, "during", "2")); /* queued: still served */
    WAIT_UNTIL(atomic_load(&e.calls) != 0); /* after the writer's 200 ms busy timeout */
    assert_int_equal(atomic_load(&e.calls), 1);
    assert_int_equal(atomic_load(&e.rows), 1);
    assert_non_null(strstr(e.last, "lock"));
    assert_int_equal(sqlite3_exec(locker, "ROLLBACK", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(locker);

    /* given up: a miss, not an error. The writer reports the batch before it
     * takes it out of the queue, so the row is still served for a moment
     * after on_error: wait for the miss (a row never given up stays a hit,
     * and the assertion fails after the deadline). */
    WAIT_UNTIL(!has(db, "during", NULL));
    assert_false(has(db, "during", NULL));
    put(db, "after", "3");
    gp_db_close(db);
    assert_int_equal(file_rows(f->path), 2);
    sqlite3 *chk;
    assert_int_equal(sqlite3_open(f->path, &chk), SQLITE_OK);
    sqlite3_stmt *st;
    assert_int_equal(sqlite3_prepare_v2(chk, "PRAGMA integrity_check", -1, &st, NULL), SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    assert_string_equal((const char *)sqlite3_column_text(st, 0), "ok");
    sqlite3_finalize(st);
    sqlite3_close(chk);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_queued_is_a_hit_and_close_stores, setup, teardown),
        cmocka_unit_test_setup_teardown(test_threads_small_queue, setup, teardown),
        cmocka_unit_test_setup_teardown(test_full_queue_skips_in_drop_mode, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bound_evicts, setup, teardown),
        cmocka_unit_test_setup_teardown(test_locked_reports_and_stays_intact, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
