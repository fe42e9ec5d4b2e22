/**
 * @file test_hot.c
 * @brief The in-memory hot cache: hits and misses, the byte bound and
 *        least-recently-used order, entries outliving their eviction while
 *        referenced, duplicates and oversized bodies refused, the NULL
 *        (disabled) cache, the touch interval, and threads hammering it.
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

#include "gp_hot.h"

/** Cost of an entry as gp_hot counts it. */
static size_t cost(const char *key, size_t len) { return strlen(key) + len + GP_HOT_ENTRY_OVERHEAD; }

static void test_hit_miss(void **state)
{
    (void)state;
    gp_hot *h = gp_hot_new(1 << 20);
    assert_non_null(h);
    assert_null(gp_hot_get(h, "a"));
    assert_int_equal(gp_hot_put(h, "a", "body-a", 6), 1);
    assert_int_equal(gp_hot_put(h, "a", "other", 5), 0); /* kept as it is */
    gp_hot_entry *e = gp_hot_get(h, "a");
    assert_non_null(e);
    size_t len;
    const char *b = gp_hot_body(e, &len);
    assert_int_equal(len, 6);
    assert_memory_equal(b, "body-a", 6);
    gp_hot_release(e);
    assert_null(gp_hot_get(h, "b"));
    assert_null(gp_hot_get(h, "a\x01")); /* prefix is not a match */
    gp_hot_stats st;
    gp_hot_get_stats(h, &st);
    assert_int_equal(st.hits, 1);
    assert_int_equal(st.misses, 3);
    assert_int_equal(st.inserts, 1);
    assert_int_equal(st.entries, 1);
    assert_int_equal(st.bytes, cost("a", 6));
    assert_int_equal(st.max_bytes, 1 << 20);
    gp_hot_free(h);
}

/** Keys that land in one shard, so the per-shard bound is what binds. */
static void same_shard_keys(gp_hot *h, char keys[][32], int n)
{
    /* find the shard of "k0" by filling a probe cache: simpler to brute
     * force with a scratch cache of one shard's budget */
    (void)h;
    gp_hot *probe = gp_hot_new((size_t)GP_HOT_SHARDS * (cost("k000000", 1) + 8));
    assert_non_null(probe);
    int found = 0;
    assert_int_equal(gp_hot_put(probe, "k000000", "x", 1), 1);
    snprintf(keys[found++], 32, "k000000");
    for (int i = 1; found < n && i < 1000000; i++) {
        char k[32];
        snprintf(k, sizeof k, "k%06d", i);
        /* the probe holds one entry per shard: a put that evicts k000000
         * shares its shard */
        if (gp_hot_put(probe, k, "x", 1)) {
            gp_hot_entry *e = gp_hot_get(probe, "k000000");
            if (e == NULL) {
                snprintf(keys[found++], 32, "%s", k);
                gp_hot_put(probe, "k000000", "x", 1); /* evicts k again */
            } else {
                gp_hot_release(e);
            }
        }
    }
    assert_int_equal(found, n);
    gp_hot_free(probe);
}

static void test_bound_and_lru(void **state)
{
    (void)state;
    char body[1000];
    memset(body, 'b', sizeof body);
    size_t c = cost("k000000", sizeof body);
    /* each shard holds three bodies */
    gp_hot *h = gp_hot_new((size_t)GP_HOT_SHARDS * (3 * c + 10));
    assert_non_null(h);
    char keys[5][32];
    same_shard_keys(h, keys, 5);
    for (int i = 0; i < 3; i++)
        assert_int_equal(gp_hot_put(h, keys[i], body, sizeof body), 1);
    gp_hot_entry *e = gp_hot_get(h, keys[0]); /* keys[0] now most recent */
    assert_non_null(e);
    gp_hot_release(e);
    assert_int_equal(gp_hot_put(h, keys[3], body, sizeof body), 1); /* evicts keys[1] */
    assert_null(gp_hot_get(h, keys[1]));
    e = gp_hot_get(h, keys[0]);
    assert_non_null(e);
    gp_hot_release(e);
    gp_hot_stats st;
    gp_hot_get_stats(h, &st);
    assert_int_equal(st.entries, 3);
    assert_int_equal(st.evictions, 1);
    assert_true(st.bytes <= st.max_bytes);
    gp_hot_free(h);
}

static void test_referenced_entry_outlives_eviction(void **state)
{
    (void)state;
    char body[1000];
    memset(body, 'z', sizeof body);
    gp_hot *h = gp_hot_new((size_t)GP_HOT_SHARDS * (cost("k000000", sizeof body) + 10));
    char keys[2][32];
    same_shard_keys(h, keys, 2);
    assert_int_equal(gp_hot_put(h, keys[0], body, sizeof body), 1);
    gp_hot_entry *held = gp_hot_get(h, keys[0]);
    assert_non_null(held);
    assert_int_equal(gp_hot_put(h, keys[1], "y", 1), 1); /* evicts keys[0] */
    assert_null(gp_hot_get(h, keys[0]));
    size_t len;
    const char *b = gp_hot_body(held, &len); /* still valid (ASan would say otherwise) */
    assert_int_equal(len, sizeof body);
    assert_memory_equal(b, body, sizeof body);
    gp_hot_entry *other = gp_hot_get(h, keys[1]);
    gp_hot_free(h);  /* referenced entries survive the cache too */
    gp_hot_release(held);
    assert_int_equal(gp_hot_body(other, &len)[0], 'y');
    gp_hot_release(other);
}

static void test_refusals_and_null(void **state)
{
    (void)state;
    gp_hot *h = gp_hot_new(GP_HOT_SHARDS * 1000);
    char big[2000] = {0};
    assert_int_equal(gp_hot_put(h, "big", big, sizeof big), 0); /* > a shard's budget */
    assert_null(gp_hot_get(h, "big"));
    gp_hot_free(h);

    assert_null(gp_hot_new(0));
    assert_null(gp_hot_get(NULL, "a"));
    assert_int_equal(gp_hot_put(NULL, "a", "b", 1), 0);
    gp_hot_release(NULL);
    gp_hot_free(NULL);
    gp_hot_stats st;
    gp_hot_get_stats(NULL, &st);
    assert_int_equal(st.entries, 0);
    assert_int_equal(gp_hot_touch_due(NULL, 0, 0), 0);
}

static void test_touch_due(void **state)
{
    (void)state;
    gp_hot *h = gp_hot_new(1 << 16);
    gp_hot_put(h, "a", "b", 1);
    gp_hot_entry *e = gp_hot_get(h, "a");
    long long now = 4102444800000LL; /* 2100: later than the insert */
    assert_int_equal(gp_hot_touch_due(e, now, 1000), 1);
    assert_int_equal(gp_hot_touch_due(e, now + 999, 1000), 0);
    assert_int_equal(gp_hot_touch_due(e, now + 1000, 1000), 1);
    gp_hot_release(e);
    gp_hot_free(h);
}

typedef struct worker {
    gp_hot *h;
    unsigned seed;
    unsigned long long bad;
} worker;

static void *hammer(void *arg)
{
    worker *w = arg;
    char key[32], body[600];
    for (int i = 0; i < 100000; i++) {
        w->seed = w->seed * 1103515245u + 12345u;
        unsigned k = (w->seed >> 8) % 400;
        snprintf(key, sizeof key, "key-%u", k);
        gp_hot_entry *e = gp_hot_get(w->h, key);
        if (e == NULL) {
            size_t len = 100 + k; /* the body says which key it belongs to */
            memset(body, (int)('a' + k % 26), len);
            gp_hot_put(w->h, key, body, len);
            continue;
        }
        size_t len;
        const char *b = gp_hot_body(e, &len);
        if (len != 100 + k || b[0] != (char)('a' + k % 26) || b[len - 1] != b[0])
            w->bad++;
        gp_hot_release(e);
    }
    return NULL;
}

static void test_threads(void **state)
{
    (void)state;
    gp_hot *h = gp_hot_new(64 * 1024); /* far less than 400 keys' bodies: constant churn */
    worker w[4];
    pthread_t t[4];
    for (int i = 0; i < 4; i++) {
        w[i] = (worker){h, (unsigned)i * 7919u + 1u, 0};
        assert_int_equal(pthread_create(&t[i], NULL, hammer, &w[i]), 0);
    }
    for (int i = 0; i < 4; i++) {
        pthread_join(t[i], NULL);
        assert_int_equal(w[i].bad, 0);
    }
    gp_hot_stats st;
    gp_hot_get_stats(h, &st);
    assert_true(st.bytes <= st.max_bytes);
    assert_true(st.evictions > 0 && st.hits > 0);
    assert_int_equal(st.hits + st.misses, 400000);
    gp_hot_free(h);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hit_miss),
        cmocka_unit_test(test_bound_and_lru),
        cmocka_unit_test(test_referenced_entry_outlives_eviction),
        cmocka_unit_test(test_refusals_and_null),
        cmocka_unit_test(test_touch_due),
        cmocka_unit_test(test_threads),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
