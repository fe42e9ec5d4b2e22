/**
 * @file gp_door.h
 * @brief The cache's doorkeeper (--cache-min-uses): how many times each
 *        prediction cache key has been asked for, so that a miss is written
 *        to the disk cache only from its N-th ask on (as nginx's
 *        proxy_cache_min_uses). Most predictions are one-offs (each patient
 *        has their own inputs); writing each one costs the daemon ~30 % of
 *        its miss rate (docs/api.md, "Cache").
 *
 * A fixed table of 2^slots_log2 64-bit words, allocated once: no allocation
 * per ask, bounded memory (8 bytes a slot; 512 KiB for the daemon's 2^16).
 * A key's slot and fingerprint come from one 64-bit hash of the full cache
 * key string; a slot holds the hash's upper 59 bits (the fingerprint) and a
 * 5-bit count of asks, saturating at GP_DOOR_COUNT_MAX. An ask is one
 * compare-and-swap on its slot (lock-free; two threads only retry when they
 * hit the same slot at the same time).
 *
 * Collisions. A key whose slot holds another fingerprint takes the slot
 * over with a count of 1, so the other key's count restarts: its store is
 * only delayed. Two different keys with the same 59-bit fingerprint share a
 * count, so one may be stored an ask early. Neither can ever serve wrong
 * bytes: the doorkeeper only decides whether to store a computed body, and
 * every lookup (memory, SQLite) stays by the full key string.
 *
 * Thread-safe. Nothing global.
 */
#ifndef GP_DOOR_H
#define GP_DOOR_H

#include <stdint.h>

/** The daemon's table: 2^16 slots (512 KiB). */
#define GP_DOOR_SLOTS_LOG2 16
/** The largest slots_log2 gp_door_new takes (2^24 slots, 128 MiB). */
#define GP_DOOR_SLOTS_LOG2_MAX 24
/** Bits of a slot that hold the count; the others hold the fingerprint. */
#define GP_DOOR_COUNT_BITS 5
/** Where a key's count stops (every --cache-min-uses, 1..16, is below). */
#define GP_DOOR_COUNT_MAX ((1u << GP_DOOR_COUNT_BITS) - 1u)

typedef struct gp_door gp_door;

/** A table of 2^slots_log2 empty slots (0..GP_DOOR_SLOTS_LOG2_MAX); NULL if
 *  out of memory or slots_log2 is out of range. */
gp_door *gp_door_new(unsigned slots_log2);

/** Free it. NULL is a no-op. */
void gp_door_free(gp_door *d);

/** The 64-bit hash of a key string the table uses (gp_api_hash's FNV-1a,
 *  then a 64-bit finaliser so that every bit depends on every byte). */
uint64_t gp_door_hash(const char *key);

/**
 * Count one ask for key; returns how many asks its slot has counted,
 * this one included (1 on a first ask or after its slot was taken by
 * another key; at most GP_DOOR_COUNT_MAX).
 */
unsigned gp_door_ask(gp_door *d, const char *key);

/** The same for a hash from gp_door_hash (the tests force collisions with it). */
unsigned gp_door_ask_hash(gp_door *d, uint64_t hash);

#endif /* GP_DOOR_H */
