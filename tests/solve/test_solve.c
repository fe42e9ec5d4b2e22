/**
 * @file test_solve.c
 * @brief The optimiser layer on a reduced Ren problem (40 samples, few
 *        evaluations, so the suite stays fast also under ASan): PRNG
 *        determinism, a local run that reduces the violation of a standing
 *        start, families, progress callbacks and cancellation.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gp_ren.h"
#include "gp_solve.h"

static const gp_ren_input paper = {1.5, 1.0, 0.18, 101.7, 1.78};

static void small_model(gp_ren_model *m)
{
    gp_ren_options o;
    gp_ren_options_default(&o);
    o.samples = 40;
    o.constraint_stride = 2;
    assert_int_equal(gp_ren_model_init(m, &paper, &o, NULL), GP_OK);
}

static void small_options(gp_solve_options *o)
{
    gp_solve_options_default(o);
    o->max_evaluations = 60;
    o->phase1_evaluations = 40;
    o->restarts = 0;
    o->starts = 2;
}

static void test_rng_is_seeded_and_uniform(void **state)
{
    (void)state;
    gp_solve_rng a, b;
    gp_solve_rng_seed(&a, 42);
    gp_solve_rng_seed(&b, 42);
    double mean = 0;
    for (int i = 0; i < 10000; i++) {
        const double u = gp_solve_rng_uniform(&a);
        assert_true(u >= 0.0 && u < 1.0);
        assert_true(u == gp_solve_rng_uniform(&b));
        mean += u / 10000.0;
    }
    assert_true(fabs(mean - 0.5) < 0.01); /* 5 sigma of 1/sqrt(12 * 1e4) */
    gp_solve_rng_seed(&b, 43);
    assert_true(gp_solve_rng_next(&a) != gp_solve_rng_next(&b));
}

static void test_local_run_reduces_violation(void **state)
{
    (void)state;
    gp_ren_model m;
    small_model(&m);
    gp_solve_options o;
    small_options(&o);
    double x0[GP_REN_NX], e;
    gp_ren_standing(&m, NULL, x0);
    double *c = malloc(sizeof(double) * m.n_con);
    assert_non_null(c);
    assert_int_equal(gp_ren_evaluate(&m, x0, &e, NULL, c, NULL), GP_OK);
    const double v0 = gp_ren_max_violation(&m, c);
    gp_solve_start s;
    assert_int_equal(gp_solve_local(&m, x0, &o, &s), GP_OK);
    assert_true(s.evaluations > 0);
    assert_true(s.max_violation < 0.5 * v0);
    assert_true(isfinite(s.energy_J) && s.energy_J > 0.0);
    assert_true(s.energy_exact_J >= s.energy_J - 1e-9); /* sqrt(p^2+e^2)-e <= |p| */
    free(c);
}

typedef struct counter {
    int calls;
    int stop_after;
} counter;

static int count_progress(void *user, const gp_solve_progress *p)
{
    counter *c = user;
    assert_true(p->fraction >= 0.0 && p->fraction <= 1.0);
    c->calls++;
    return c->stop_after > 0 && c->calls >= c->stop_after;
}

static void test_multistart_is_reproducible_and_reports(void **state)
{
    (void)state;
    gp_ren_model m;
    small_model(&m);
    gp_solve_options o;
    small_options(&o);
    counter cnt = {0, 0};
    o.progress = count_progress;
    o.progress_user = &cnt;
    gp_solve_result a, b;
    assert_int_equal(gp_solve_ren(&m, &o, &a), GP_OK);
    o.progress = NULL;
    assert_int_equal(gp_solve_ren(&m, &o, &b), GP_OK);
    assert_int_equal(a.n_starts, 2);
    assert_true(cnt.calls >= 2); /* at least once per start */
    for (size_t i = 0; i < a.n_starts; i++) {
        assert_memory_equal(a.starts[i].x0, b.starts[i].x0, sizeof a.starts[i].x0);
        assert_true(a.starts[i].energy_J == b.starts[i].energy_J); /* same seed, same path */
    }
    /* different starts differ (random a0) */
    assert_true(memcmp(a.starts[0].x0, a.starts[1].x0, sizeof a.starts[0].x0) != 0);
    assert_true(a.seconds_total >= a.seconds_median);
    /* families: every feasible start belongs to one; energies sorted */
    size_t members = 0;
    for (size_t f = 0; f < a.n_families; f++) {
        members += a.families[f].members;
        if (f > 0)
            assert_true(a.families[f].energy_min_J >= a.families[f - 1].energy_min_J);
    }
    size_t feasible = 0;
    for (size_t i = 0; i < a.n_starts; i++)
        feasible += a.starts[i].feasible ? 1u : 0u;
    assert_int_equal(members, feasible);
    gp_solve_result_free(&a);
    gp_solve_result_free(&b);
}

static void test_identical_starts_form_one_family(void **state)
{
    (void)state;
    gp_ren_model m;
    small_model(&m);
    gp_solve_options o;
    small_options(&o);
    o.perturb_rad = 0.0; /* every start is exactly upright: same result */
    o.feasibility_tol = 1e9; /* count them all as feasible for the clustering check */
    gp_solve_result r;
    assert_int_equal(gp_solve_ren(&m, &o, &r), GP_OK);
    assert_int_equal(r.n_families, 1);
    assert_int_equal(r.families[0].members, 2);
    assert_true(r.best == r.families[0].best);
    gp_solve_result_free(&r);
}

static void test_cancellation(void **state)
{
    (void)state;
    gp_ren_model m;
    small_model(&m);
    gp_solve_options o;
    small_options(&o);
    o.starts = 5;
    /* by the flag: set before the start, the first evaluation stops */
    volatile int flag = 1;
    o.cancel = &flag;
    gp_solve_result r;
    assert_int_equal(gp_solve_ren(&m, &o, &r), GP_OK);
    assert_true(r.cancelled);
    assert_int_equal(r.n_starts, 0);
    gp_solve_result_free(&r);
    /* by the callback: stop after the first start's report */
    o.cancel = NULL;
    counter cnt = {0, 1};
    o.progress = count_progress;
    o.progress_user = &cnt;
    o.progress_every = 0; /* only the per-start reports */
    assert_int_equal(gp_solve_ren(&m, &o, &r), GP_OK);
    assert_true(r.cancelled);
    assert_int_equal(r.n_starts, 1);
    gp_solve_result_free(&r);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    gp_ren_model m;
    small_model(&m);
    gp_solve_options o;
    small_options(&o);
    o.starts = 0;
    gp_solve_result r;
    assert_int_equal(gp_solve_ren(&m, &o, &r), GP_ERANGE);
    gp_solve_result_free(&r);
    assert_int_equal(gp_solve_ren(NULL, &o, &r), GP_EINVAL);
    assert_int_equal(gp_solve_local(&m, NULL, &o, NULL), GP_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rng_is_seeded_and_uniform),
        cmocka_unit_test(test_local_run_reduces_violation),
        cmocka_unit_test(test_multistart_is_reproducible_and_reports),
        cmocka_unit_test(test_identical_starts_form_one_family),
        cmocka_unit_test(test_cancellation),
        cmocka_unit_test(test_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
