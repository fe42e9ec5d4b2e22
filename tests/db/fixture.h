/**
 * @file fixture.h
 * @brief The db tests' fixture: a fresh temporary directory per test with
 *        a database path inside it, removed afterwards. Header-only (each
 *        test program is one source file).
 */
#ifndef GP_TESTS_DB_FIXTURE_H
#define GP_TESTS_DB_FIXTURE_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

typedef struct fixture {
    char dir[64];
    char path[128];
} fixture;

/** /tmp/<prefix>.XXXXXX/<file> into *state. */
static inline int fixture_setup(void **state, const char *prefix, const char *file)
{
    fixture *f = calloc(1, sizeof *f);
    assert_non_null(f);
    snprintf(f->dir, sizeof f->dir, "/tmp/%s.XXXXXX", prefix);
    assert_non_null(mkdtemp(f->dir));
    snprintf(f->path, sizeof f->path, "%s/%s", f->dir, file);
    *state = f;
    return 0;
}

/** Remove the directory and free the fixture; the status of the removal. */
static inline int fixture_remove(void **state)
{
    fixture *f = *state;
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", f->dir);
    const int rc = system(cmd);
    free(f);
    return rc;
}

#endif
