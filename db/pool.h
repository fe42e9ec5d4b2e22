/**
 * @file pool.h
 * @brief Internal to db/: a fixed set of idle SQLite connections shared by
 *        threads; a thread takes one (waiting while none is idle) and gives
 *        it back. Used by the cache (cache.c) and the records (records.c).
 */
#ifndef GP_DB_POOL_H
#define GP_DB_POOL_H

#include <pthread.h>

typedef struct gp_db_pool {
    pthread_mutex_t lock;
    pthread_cond_t idle;
    void **idle_conns; /**< stack of idle connections (not owned) */
    unsigned nidle, capacity;
    int ready;         /**< initialised; destroy is a no-op otherwise */
} gp_db_pool;

/** An empty pool for up to `capacity` connections; 0, or -1 when out of
 *  memory (then the pool is left not ready). */
int gp_db_pool_init(gp_db_pool *p, unsigned capacity);
/** Release the pool's own memory (not the connections). Safe on a pool
 *  whose init failed or never ran (zeroed). */
void gp_db_pool_destroy(gp_db_pool *p);
/** Take an idle connection, waiting while there is none. */
void *gp_db_pool_take(gp_db_pool *p);
/** Give a connection (back) to the pool; wakes one waiting thread. */
void gp_db_pool_give(gp_db_pool *p, void *conn);

#endif
