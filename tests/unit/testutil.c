/** @file testutil.c  @brief Shared helpers for the core unit tests. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "gp_units.h"
#include "testutil.h"

gp_zhao_input tu_reference_input(void)
{
    gp_zhao_input in = {0.89, 74.3, gp_steps_per_min_to_strides_per_s(112.852664576803)};
    return in;
}

void tu_result_alloc(tu_result *t, size_t samples)
{
    const size_t nb = gp_gait_result_bytes(samples);
    t->storage = malloc(nb);
    assert_non_null(t->storage);
    assert_int_equal(gp_gait_result_bind(&t->r, t->storage, nb, samples), GP_OK);
}

void tu_result_free(tu_result *t)
{
    free(t->storage);
    t->storage = NULL;
}

void tu_predict(const gp_zhao_input *in, const gp_zhao_options *opt, tu_result *t)
{
    tu_result_alloc(t, opt->samples);
    gp_field_error fe;
    assert_int_equal(gp_zhao_predict(in, opt, &t->r, &fe), GP_OK);
}

void tu_near(double a, double b, double tol, const char *ea, const char *eb,
             const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.17g, %s = %.17g, |diff| = %.3g > tol %.3g\n", ea, a, eb, b,
                    fabs(a - b), tol);
        _fail(file, line);
    }
}

double tu_max_abs(const double *x, size_t n)
{
    double m = 0.0;
    for (size_t i = 0; i < n; i++)
        if (fabs(x[i]) > m)
            m = fabs(x[i]);
    return m;
}
