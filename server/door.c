/**
 * @file door.c
 * @brief The cache's doorkeeper: counts of asks per cache key in a fixed
 *        table of fingerprints (gp_door.h says what a collision can and
 *        cannot do).
 */
#include <stdatomic.h>
#include <stdlib.h>

#include "gp_api.h"
#include "gp_door.h"

#define COUNT_MASK ((uint64_t)GP_DOOR_COUNT_MAX)

struct gp_door {
    unsigned slots_log2;
    atomic_uint_least64_t *slot; /**< fingerprint (upper bits) | count (COUNT_MASK) */
};

gp_door *gp_door_new(unsigned slots_log2)
{
    if (slots_log2 > GP_DOOR_SLOTS_LOG2_MAX)
        return NULL;
    gp_door *d = malloc(sizeof *d);
    if (d == NULL)
        return NULL;
    d->slots_log2 = slots_log2;
    d->slot = calloc((size_t)1 << slots_log2, sizeof *d->slot);
    if (d->slot == NULL) {
        free(d);
        return NULL;
    }
    /* calloc's zero bytes are a zero atomic on every target we build for;
     * stored explicitly all the same (once, at start) */
    for (size_t i = 0; i < (size_t)1 << slots_log2; i++)
        atomic_init(&d->slot[i], 0);
    return d;
}

void gp_door_free(gp_door *d)
{
    if (d == NULL)
        return;
    free(d->slot);
    free(d);
}

uint64_t gp_door_hash(const char *key)
{
    uint64_t h = gp_api_hash(key); /* FNV-1a 64, the ETag's hash */
    /* FNV-1a's upper bits mix poorly for keys that differ only near their
     * end (the cache keys do): a 64-bit finaliser (MurmurHash3's fmix64) */
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
}

unsigned gp_door_ask_hash(gp_door *d, uint64_t hash)
{
    if (d == NULL)
        return 1;
    const uint64_t fp = hash & ~COUNT_MASK;
    /* the slot from the low fingerprint bits (above the count's) */
    const size_t i = (size_t)((hash >> GP_DOOR_COUNT_BITS) &
                              (((uint64_t)1 << d->slots_log2) - 1));
    atomic_uint_least64_t *s = &d->slot[i];
    uint64_t old = atomic_load_explicit(s, memory_order_relaxed), next;
    do {
        uint64_t count = (old & ~COUNT_MASK) == fp ? (old & COUNT_MASK) + 1 : 1;
        if (count > COUNT_MASK)
            count = COUNT_MASK;
        next = fp | count;
        if (next == old)
            break; /* saturated: nothing to write */
    } while (!atomic_compare_exchange_weak_explicit(s, &old, next, memory_order_relaxed,
                                                    memory_order_relaxed));
    return (unsigned)(next & COUNT_MASK);
}

unsigned gp_door_ask(gp_door *d, const char *key)
{
    return gp_door_ask_hash(d, gp_door_hash(key));
}
