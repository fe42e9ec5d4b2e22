/**
 * @file gp_hot.h
 * @brief A bounded in-memory LRU of hot response bodies, in front of the
 *        SQLite cache (gp_db.h): a hit costs a hash lookup under one
 *        shard's mutex, and the body is handed out by reference, not
 *        copied.
 *
 * Semantics. Keys are gp_api_cache_key strings, which contain the canonical
 * inputs, the options, the format and the model version; the body stored
 * under a key never changes (predictions are deterministic, a new model
 * version is a new key). So an entry never goes stale and nothing needs
 * invalidating: entries leave only to keep the total under max_bytes
 * (least recently used first, per shard) or when the cache is freed. An
 * entry evicted here may still be in SQLite and the other way round; both
 * hold the same bytes for a key.
 *
 * Memory. max_bytes bounds the sum over entries of body + key + a fixed
 * per-entry overhead (GP_HOT_ENTRY_OVERHEAD); the budget is split evenly
 * across GP_HOT_SHARDS shards, and a body larger than a shard's budget is
 * not kept. An entry handed out by gp_hot_get stays valid until its
 * gp_hot_release, even if it is evicted meanwhile (reference counted), so
 * memory can briefly exceed the bound by the bodies still being sent.
 *
 * Thread-safe; a NULL gp_hot (max_bytes 0) is a valid, always-missing cache.
 */
#ifndef GP_HOT_H
#define GP_HOT_H

#include <stddef.h>

#define GP_HOT_SHARDS 16
/** Bytes counted per entry beyond key and body (struct, table slot). */
#define GP_HOT_ENTRY_OVERHEAD 96

typedef struct gp_hot gp_hot;
typedef struct gp_hot_entry gp_hot_entry;

typedef struct gp_hot_stats {
    unsigned long long hits, misses, inserts, evictions;
    size_t bytes;     /**< counted bytes now held (see GP_HOT_ENTRY_OVERHEAD) */
    size_t entries;
    size_t max_bytes; /**< the configured bound */
} gp_hot_stats;

/** A cache bounded by max_bytes; NULL if max_bytes is 0 or out of memory. */
gp_hot *gp_hot_new(size_t max_bytes);

/** Free the cache. Entries still referenced are freed by their release. */
void gp_hot_free(gp_hot *h);

/**
 * Look a key up. On a hit, the entry is marked most recently used and
 * returned with a reference the caller must give back (gp_hot_release);
 * NULL on a miss.
 */
gp_hot_entry *gp_hot_get(gp_hot *h, const char *key);

/** The entry's body (not NUL-terminated by contract; *len bytes). */
const char *gp_hot_body(const gp_hot_entry *e, size_t *len);

/**
 * Whether the caller should refresh this entry's row in SQLite now: true at
 * most once per interval_ms per entry (the first caller wins), so that rows
 * served from memory still count as recently used for SQLite's eviction.
 */
int gp_hot_touch_due(gp_hot_entry *e, long long now_ms, long long interval_ms);

/** Give back a reference from gp_hot_get. NULL is a no-op. */
void gp_hot_release(gp_hot_entry *e);

/**
 * Store a copy of body under key (evicting the least recently used entries
 * of its shard to make room). A key already present is left as it is.
 * Returns 1 if stored, 0 if not (present, too large, out of memory, NULL h).
 */
int gp_hot_put(gp_hot *h, const char *key, const char *body, size_t len);

/** Counters and sizes (all zero for a NULL cache). */
void gp_hot_get_stats(gp_hot *h, gp_hot_stats *out);

#endif /* GP_HOT_H */
