/**
 * @file test_door.c
 * @brief The cache's doorkeeper (server/gp_door.h): asks counted per key and
 *        saturating, distinct keys apart, a slot taken by another key
 *        restarting the count, a shared fingerprint sharing it, the one-slot
 *        table, bounds, and no ask lost when threads ask at once.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdio.h>

#include "gp_door.h"

#define KEY_A "gaitpredict/v1;model=reference/1.0.0;leg_length_m=0.92;body_mass_kg=72"
#define KEY_B "gaitpredict/v1;model=reference/1.0.0;leg_length_m=0.92;body_mass_kg=73"

/* counts 1, 2, 3, ... per key, up to GP_DOOR_COUNT_MAX and no further */
static void test_counts_and_saturates(void **state)
{
    (void)state;
    gp_door *d = gp_door_new(GP_DOOR_SLOTS_LOG2);
    assert_non_null(d);
    for (unsigned i = 1; i <= GP_DOOR_COUNT_MAX; i++)
        assert_int_equal(gp_door_ask(d, KEY_A), i);
    assert_int_equal(gp_door_ask(d, KEY_A), GP_DOOR_COUNT_MAX);
    assert_int_equal(gp_door_ask(d, KEY_A), GP_DOOR_COUNT_MAX);
    /* every --cache-min-uses (1..16) is reachable */
    assert_true(GP_DOOR_COUNT_MAX >= 16);
    gp_door_free(d);
}

/* keys that differ in their last character: different hashes, own counts */
static void test_distinct_keys(void **state)
{
    (void)state;
    assert_true(gp_door_hash(KEY_A) != gp_door_hash(KEY_B));
    assert_true(gp_door_hash(KEY_A) == gp_door_hash(KEY_A));
    gp_door *d = gp_door_new(GP_DOOR_SLOTS_LOG2);
    assert_non_null(d);
    assert_int_equal(gp_door_ask(d, KEY_A), 1);
    assert_int_equal(gp_door_ask(d, KEY_A), 2);
    /* 1000 other keys in 2^16 slots: KEY_A's slot is taken with
     * probability ~1.5 %, so the hashes are picked to miss it */
    char k[128];
    unsigned others = 0;
    const uint64_t slot_bits = ((uint64_t)1 << GP_DOOR_SLOTS_LOG2) - 1;
    const uint64_t a_slot = (gp_door_hash(KEY_A) >> GP_DOOR_COUNT_BITS) & slot_bits;
    for (int i = 0; others < 1000; i++) {
        snprintf(k, sizeof k, "%s;samples=%d", KEY_B, i);
        if (((gp_door_hash(k) >> GP_DOOR_COUNT_BITS) & slot_bits) == a_slot)
            continue;
        gp_door_ask(d, k);
        others++;
    }
    assert_int_equal(gp_door_ask(d, KEY_B), 1);
    assert_int_equal(gp_door_ask(d, KEY_A), 3);
    gp_door_free(d);
}

/* one slot: a second key takes it over (count 1), and the first key's count
 * restarts when it comes back: its store is delayed, nothing else */
static void test_slot_collision_restarts(void **state)
{
    (void)state;
    gp_door *d = gp_door_new(0);
    assert_non_null(d);
    assert_int_equal(gp_door_ask(d, KEY_A), 1);
    assert_int_equal(gp_door_ask(d, KEY_A), 2);
    assert_int_equal(gp_door_ask(d, KEY_B), 1);
    assert_int_equal(gp_door_ask(d, KEY_A), 1);
    assert_int_equal(gp_door_ask(d, KEY_A), 2);
    gp_door_free(d);
}

/* two keys with the same fingerprint (forced: the same hash, and hashes
 * that differ only in the count's bits) share one count: admitted early */
static void test_fingerprint_match_shares_count(void **state)
{
    (void)state;
    gp_door *d = gp_door_new(GP_DOOR_SLOTS_LOG2);
    assert_non_null(d);
    const uint64_t h = 0x0123456789abcde0ULL;
    assert_int_equal(gp_door_ask_hash(d, h), 1);
    assert_int_equal(gp_door_ask_hash(d, h | 7u), 2);
    assert_int_equal(gp_door_ask_hash(d, h | GP_DOOR_COUNT_MAX), 3);
    /* one bit above the count's: another slot, its own count */
    assert_int_equal(gp_door_ask_hash(d, h ^ ((uint64_t)1 << GP_DOOR_COUNT_BITS)), 1);
    /* the same slot, another fingerprint (a top bit): takes it over */
    assert_int_equal(gp_door_ask_hash(d, h ^ ((uint64_t)1 << 63)), 1);
    assert_int_equal(gp_door_ask_hash(d, h), 1);
    /* a fingerprint of zero in an empty slot counts from 1 like any other */
    assert_int_equal(gp_door_ask_hash(d, 0), 1);
    assert_int_equal(gp_door_ask_hash(d, 0), 2);
    gp_door_free(d);
}

/* --cache-min-uses 1 stores every miss: the first ask already reaches 1;
 * without a table (NULL, the daemon's N = 1) every ask counts as the first,
 * which admits at N = 1 and never above */
static void test_min_uses_one(void **state)
{
    (void)state;
    gp_door *d = gp_door_new(GP_DOOR_SLOTS_LOG2);
    assert_non_null(d);
    assert_true(gp_door_ask(d, KEY_A) >= 1);
    gp_door_free(d);
    assert_int_equal(gp_door_ask(NULL, KEY_A), 1);
    assert_int_equal(gp_door_ask(NULL, KEY_A), 1);
    gp_door_free(NULL);
}

static void test_bounds(void **state)
{
    (void)state;
    assert_null(gp_door_new(GP_DOOR_SLOTS_LOG2_MAX + 1));
    gp_door *d = gp_door_new(1);
    assert_non_null(d);
    gp_door_free(d);
}

#define THREADS 4
#define ASKS_EACH 5 /* 20 asks in all: below the saturation (31) */

struct asker {
    gp_door *d;
    const char *key;
    pthread_barrier_t *go;
};

static void *ask_many(void *arg)
{
    struct asker *a = arg;
    pthread_barrier_wait(a->go);
    for (int i = 0; i < ASKS_EACH; i++)
        gp_door_ask(a->d, a->key);
    return NULL;
}

/* threads asking for one key at once: every ask counted (the CAS retries) */
static void test_threads_lose_no_ask(void **state)
{
    (void)state;
    gp_door *d = gp_door_new(GP_DOOR_SLOTS_LOG2);
    assert_non_null(d);
    for (int round = 0; round < 200; round++) {
        char k[128];
        snprintf(k, sizeof k, "%s;round=%d", KEY_A, round);
        pthread_barrier_t go;
        pthread_barrier_init(&go, NULL, THREADS);
        pthread_t t[THREADS];
        struct asker a = {d, k, &go};
        for (int i = 0; i < THREADS; i++)
            assert_int_equal(pthread_create(&t[i], NULL, ask_many, &a), 0);
        for (int i = 0; i < THREADS; i++)
            pthread_join(t[i], NULL);
        pthread_barrier_destroy(&go);
        /* (an earlier round's key in this slot is taken over by the first ask) */
        assert_int_equal(gp_door_ask(d, k), THREADS * ASKS_EACH + 1);
    }
    gp_door_free(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counts_and_saturates),
        cmocka_unit_test(test_distinct_keys),
        cmocka_unit_test(test_slot_collision_restarts),
        cmocka_unit_test(test_fingerprint_match_shares_count),
        cmocka_unit_test(test_min_uses_one),
        cmocka_unit_test(test_bounds),
        cmocka_unit_test(test_threads_lose_no_ask),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
