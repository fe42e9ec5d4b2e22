/** @file pool.c  @brief The connection pool of db/ (pool.h). */
#include <stdlib.h>

#include "pool.h"

int gp_db_pool_init(gp_db_pool *p, unsigned capacity)
{
    p->ready = 0;
    p->nidle = 0;
    p->capacity = capacity;
    p->idle_conns = calloc(capacity ? capacity : 1, sizeof *p->idle_conns);
    if (p->idle_conns == NULL)
        return -1;
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->idle, NULL);
    p->ready = 1;
    return 0;
}

void gp_db_pool_destroy(gp_db_pool *p)
{
    if (!p->ready)
        return;
    pthread_cond_destroy(&p->idle);
    pthread_mutex_destroy(&p->lock);
    free(p->idle_conns);
    p->idle_conns = NULL;
    p->ready = 0;
}

void *gp_db_pool_take(gp_db_pool *p)
{
    pthread_mutex_lock(&p->lock);
    while (p->nidle == 0)
        pthread_cond_wait(&p->idle, &p->lock);
    void *c = p->idle_conns[--p->nidle];
    pthread_mutex_unlock(&p->lock);
    return c;
}

void gp_db_pool_give(gp_db_pool *p, void *conn)
{
    pthread_mutex_lock(&p->lock);
    p->idle_conns[p->nidle++] = conn;
    pthread_cond_signal(&p->idle);
    pthread_mutex_unlock(&p->lock);
}
