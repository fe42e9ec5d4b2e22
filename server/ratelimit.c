/**
 * @file ratelimit.c
 * @brief A per-client token bucket: rate tokens a second, up to burst;
 *        each request takes one. Clients are API key ids, or the peer
 *        address for requests without a valid key.
 *
 * A fixed table (no allocation per client, so a flood of new addresses
 * cannot grow memory): open addressing over GP_RL_PROBE slots; when all are
 * taken, the least recently seen of them is reused (that client starts
 * again from a full bucket, which is the cost of a bounded table).
 */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_security.h"

#define GP_RL_PROBE 8
#define GP_RL_ID 48

typedef struct slot {
    char id[GP_RL_ID];
    double tokens, last;
} slot;

struct gp_ratelimit {
    pthread_mutex_t lock;
    double rate, burst;
    size_t n;
    slot *slots;
};

gp_ratelimit *gp_ratelimit_new(double rate, double burst, size_t slots)
{
    if (!(rate > 0) || !(burst >= 1) || slots < GP_RL_PROBE)
        return NULL;
    gp_ratelimit *rl = calloc(1, sizeof *rl);
    if (rl == NULL)
        return NULL;
    rl->slots = calloc(slots, sizeof *rl->slots);
    if (rl->slots == NULL) {
        free(rl);
        return NULL;
    }
    pthread_mutex_init(&rl->lock, NULL);
    rl->rate = rate;
    rl->burst = burst;
    rl->n = slots;
    return rl;
}

void gp_ratelimit_free(gp_ratelimit *rl)
{
    if (rl == NULL)
        return;
    pthread_mutex_destroy(&rl->lock);
    free(rl->slots);
    free(rl);
}

static uint64_t fnv(const char *s)
{
    uint64_t h = 1469598103934665603ULL;
    for (; *s; s++) {
        h ^= (unsigned char)*s;
        h *= 1099511628211ULL;
    }
    return h;
}

unsigned gp_ratelimit_take(gp_ratelimit *rl, const char *client, double now)
{
    if (rl == NULL || client == NULL)
        return 0;
    char id[GP_RL_ID];
    snprintf(id, sizeof id, "%s", client);
    size_t h = (size_t)(fnv(id) % rl->n);
    unsigned wait = 0;
    pthread_mutex_lock(&rl->lock);
    slot *hit = NULL, *empty = NULL, *oldest = NULL;
    for (size_t i = 0; i < GP_RL_PROBE; i++) {
        slot *sl = &rl->slots[(h + i) % rl->n];
        if (sl->id[0] == '\0') {
            if (empty == NULL)
                empty = sl;
        } else if (strcmp(sl->id, id) == 0) {
            hit = sl;
            break;
        } else if (oldest == NULL || sl->last < oldest->last) {
            oldest = sl;
        }
    }
    slot *victim = empty != NULL ? empty : oldest;
    if (hit == NULL) {
        hit = victim;
        memcpy(hit->id, id, sizeof hit->id);
        hit->tokens = rl->burst;
        hit->last = now;
    }
    double t = hit->tokens + (now - hit->last) * rl->rate;
    if (t > rl->burst)
        t = rl->burst;
    if (now > hit->last)
        hit->last = now;
    if (t >= 1.0) {
        hit->tokens = t - 1.0;
    } else {
        hit->tokens = t;
        double secs = ceil((1.0 - t) / rl->rate);
        wait = secs < 1 ? 1u : (secs > 3600 ? 3600u : (unsigned)secs);
    }
    pthread_mutex_unlock(&rl->lock);
    return wait;
}
