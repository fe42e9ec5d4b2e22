/**
 * @file hot.c
 * @brief The in-memory LRU of hot response bodies (gp_hot.h).
 *
 * GP_HOT_SHARDS shards, chosen by the key's hash, each with its own mutex,
 * a chained hash table and a doubly linked recency list; so threads that
 * serve different keys rarely meet on a lock, and a lookup holds one for a
 * hash-table probe and four pointer writes. Entries are one allocation
 * (struct, key, body) with a reference count: the table holds one
 * reference, every gp_hot_get hands out another, the last release frees.
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gp_hot.h"

#define INITIAL_BUCKETS 64

struct gp_hot_entry {
    struct gp_hot_entry *hnext;       /**< hash chain */
    struct gp_hot_entry *prev, *next; /**< recency list, most recent first */
    uint64_t hash;
    atomic_int refs;
    atomic_llong touched_ms;
    size_t key_len, body_len, cost;
    const char *body;
    char data[]; /**< key, NUL, body, NUL */
};

typedef struct shard {
    pthread_mutex_t lock;
    gp_hot_entry **buckets;
    size_t nbuckets; /**< a power of two */
    size_t count, bytes, budget;
    gp_hot_entry *head, *tail;
} shard;

struct gp_hot {
    shard shards[GP_HOT_SHARDS];
    size_t max_bytes;
    atomic_ullong hits, misses, inserts, evictions;
};

static uint64_t hash_key(const char *s, size_t *len)
{
    uint64_t h = 14695981039346656037ULL; /* FNV-1a */
    const unsigned char *p = (const unsigned char *)s;
    for (; *p; p++) {
        h ^= *p;
        h *= 1099511628211ULL;
    }
    *len = (size_t)(p - (const unsigned char *)s);
    return h ^ (h >> 29); /* mix the high bits into the low (bucket) bits */
}

static long long wall_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static shard *shard_of(gp_hot *h, uint64_t hash)
{
    return &h->shards[hash >> 60 & (GP_HOT_SHARDS - 1)];
}

gp_hot *gp_hot_new(size_t max_bytes)
{
    if (max_bytes == 0)
        return NULL;
    gp_hot *h = calloc(1, sizeof *h);
    if (h == NULL)
        return NULL;
    h->max_bytes = max_bytes;
    for (int i = 0; i < GP_HOT_SHARDS; i++) {
        shard *s = &h->shards[i];
        s->buckets = calloc(INITIAL_BUCKETS, sizeof *s->buckets);
        if (s->buckets == NULL) {
            for (int j = 0; j < i; j++) {
                pthread_mutex_destroy(&h->shards[j].lock);
                free(h->shards[j].buckets);
            }
            free(h);
            return NULL;
        }
        s->nbuckets = INITIAL_BUCKETS;
        s->budget = max_bytes / GP_HOT_SHARDS;
        pthread_mutex_init(&s->lock, NULL);
    }
    return h;
}

void gp_hot_release(gp_hot_entry *e)
{
    if (e != NULL && atomic_fetch_sub_explicit(&e->refs, 1, memory_order_acq_rel) == 1)
        free(e);
}

void gp_hot_free(gp_hot *h)
{
    if (h == NULL)
        return;
    for (int i = 0; i < GP_HOT_SHARDS; i++) {
        shard *s = &h->shards[i];
        for (gp_hot_entry *e = s->head, *next; e != NULL; e = next) {
            next = e->next;
            gp_hot_release(e);
        }
        pthread_mutex_destroy(&s->lock);
        free(s->buckets);
    }
    free(h);
}

static void list_unlink(shard *s, gp_hot_entry *e)
{
    if (e->prev != NULL)
        e->prev->next = e->next;
    else
        s->head = e->next;
    if (e->next != NULL)
        e->next->prev = e->prev;
    else
        s->tail = e->prev;
    e->prev = e->next = NULL;
}

static void list_push_front(shard *s, gp_hot_entry *e)
{
    e->prev = NULL;
    e->next = s->head;
    if (s->head != NULL)
        s->head->prev = e;
    s->head = e;
    if (s->tail == NULL)
        s->tail = e;
}

static gp_hot_entry *find(shard *s, uint64_t hash, const char *key, size_t klen)
{
    for (gp_hot_entry *e = s->buckets[hash & (s->nbuckets - 1)]; e != NULL; e = e->hnext)
        if (e->hash == hash && e->key_len == klen && memcmp(e->data, key, klen) == 0)
            return e;
    return NULL;
}

gp_hot_entry *gp_hot_get(gp_hot *h, const char *key)
{
    if (h == NULL || key == NULL)
        return NULL;
    size_t klen;
    uint64_t hash = hash_key(key, &klen);
    shard *s = shard_of(h, hash);
    pthread_mutex_lock(&s->lock);
    gp_hot_entry *e = find(s, hash, key, klen);
    if (e != NULL) {
        atomic_fetch_add_explicit(&e->refs, 1, memory_order_relaxed);
        if (s->head != e) {
            list_unlink(s, e);
            list_push_front(s, e);
        }
    }
    pthread_mutex_unlock(&s->lock);
    atomic_fetch_add_explicit(e != NULL ? &h->hits : &h->misses, 1, memory_order_relaxed);
    return e;
}

const char *gp_hot_body(const gp_hot_entry *e, size_t *len)
{
    if (len != NULL)
        *len = e != NULL ? e->body_len : 0;
    return e != NULL ? e->body : NULL;
}

int gp_hot_touch_due(gp_hot_entry *e, long long now_ms, long long interval_ms)
{
    if (e == NULL)
        return 0;
    long long last = atomic_load_explicit(&e->touched_ms, memory_order_relaxed);
    if (now_ms - last < interval_ms)
        return 0;
    return atomic_compare_exchange_strong(&e->touched_ms, &last, now_ms);
}

/** Remove e from the table and the list; drop the table's reference. */
static void evict(gp_hot *h, shard *s, gp_hot_entry *e)
{
    gp_hot_entry **pp = &s->buckets[e->hash & (s->nbuckets - 1)];
    while (*pp != e)
        pp = &(*pp)->hnext;
    *pp = e->hnext;
    list_unlink(s, e);
    s->count--;
    s->bytes -= e->cost;
    atomic_fetch_add_explicit(&h->evictions, 1, memory_order_relaxed);
    gp_hot_release(e);
}

/** Double the table when it is fuller than one entry per bucket. */
static void maybe_grow(shard *s)
{
    if (s->count <= s->nbuckets)
        return;
    size_t nb = s->nbuckets * 2;
    gp_hot_entry **b = calloc(nb, sizeof *b);
    if (b == NULL)
        return; /* longer chains, still correct */
    for (size_t i = 0; i < s->nbuckets; i++)
        for (gp_hot_entry *e = s->buckets[i], *next; e != NULL; e = next) {
            next = e->hnext;
            e->hnext = b[e->hash & (nb - 1)];
            b[e->hash & (nb - 1)] = e;
        }
    free(s->buckets);
    s->buckets = b;
    s->nbuckets = nb;
}

int gp_hot_put(gp_hot *h, const char *key, const char *body, size_t len)
{
    if (h == NULL || key == NULL || body == NULL)
        return 0;
    size_t klen;
    uint64_t hash = hash_key(key, &klen);
    shard *s = shard_of(h, hash);
    size_t cost = klen + len + GP_HOT_ENTRY_OVERHEAD;
    if (cost > s->budget || len > SIZE_MAX - klen - sizeof(gp_hot_entry) - 2)
        return 0;
    /* Copy outside the lock; a racing put of the same key loses below. */
    gp_hot_entry *e = malloc(sizeof *e + klen + 1 + len + 1);
    if (e == NULL)
        return 0;
    memcpy(e->data, key, klen + 1);
    memcpy(e->data + klen + 1, body, len);
    e->data[klen + 1 + len] = '\0';
    e->body = e->data + klen + 1;
    e->hash = hash;
    e->key_len = klen;
    e->body_len = len;
    e->cost = cost;
    e->hnext = e->prev = e->next = NULL;
    atomic_init(&e->refs, 1);
    atomic_init(&e->touched_ms, wall_ms());

    pthread_mutex_lock(&s->lock);
    if (find(s, hash, key, klen) != NULL) {
        pthread_mutex_unlock(&s->lock);
        free(e);
        return 0;
    }
    while (s->tail != NULL && s->bytes + cost > s->budget)
        evict(h, s, s->tail);
    size_t bi = hash & (s->nbuckets - 1);
    e->hnext = s->buckets[bi];
    s->buckets[bi] = e;
    list_push_front(s, e);
    s->count++;
    s->bytes += cost;
    maybe_grow(s);
    pthread_mutex_unlock(&s->lock);
    atomic_fetch_add_explicit(&h->inserts, 1, memory_order_relaxed);
    return 1;
}

void gp_hot_get_stats(gp_hot *h, gp_hot_stats *out)
{
    memset(out, 0, sizeof *out);
    if (h == NULL)
        return;
    out->hits = atomic_load_explicit(&h->hits, memory_order_relaxed);
    out->misses = atomic_load_explicit(&h->misses, memory_order_relaxed);
    out->inserts = atomic_load_explicit(&h->inserts, memory_order_relaxed);
    out->evictions = atomic_load_explicit(&h->evictions, memory_order_relaxed);
    out->max_bytes = h->max_bytes;
    for (int i = 0; i < GP_HOT_SHARDS; i++) {
        shard *s = &h->shards[i];
        pthread_mutex_lock(&s->lock);
        out->bytes += s->bytes;
        out->entries += s->count;
        pthread_mutex_unlock(&s->lock);
    }
}
