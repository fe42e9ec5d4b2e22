/**
 * @file test_savgol.c
 * @brief Savitzky-Golay weights and filter (core/common/savgol.c).
 *
 * Tolerances: integer-coefficient tables and polynomial reproduction are
 * exact in exact arithmetic, so only rounding is allowed (1e-12 relative
 * for weights; 1e-9 of the signal's scale for filtered polynomials, whose
 * second derivative divides by (m dt)^2). For a sine the interior error is
 * the filter's truncation error, of order (omega m dt)^(p+1); the bounds
 * below were set about three times above the errors measured when the test
 * was written, and are stated next to each check.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "gp_body.h"
#include "gp_savgol.h"
#include "testutil.h"

/* Savitzky & Golay (1964), Table I: 5-point quadratic smoothing
 * (-3, 12, 17, 12, -3) / 35. */
static void test_table_smooth5(void **state)
{
    (void)state;
    const gp_savgol_spec sp = {2, 2};
    double w[5];
    assert_int_equal(gp_savgol_weights(&sp, 0, 2, 1.0, w, 5), GP_OK);
    const double ref[5] = {-3, 12, 17, 12, -3};
    for (int j = 0; j < 5; j++)
        TU_NEAR(w[j], ref[j] / 35.0, 1e-14);
    /* Cubic gives the same smoothing weights as quadratic (odd terms vanish
     * at the centre): SG 1964 Table I covers both. */
    const gp_savgol_spec sp3 = {2, 3};
    assert_int_equal(gp_savgol_weights(&sp3, 0, 2, 1.0, w, 5), GP_OK);
    for (int j = 0; j < 5; j++)
        TU_NEAR(w[j], ref[j] / 35.0, 1e-14);
}

/* SG 1964 Table III (first derivative, quadratic, 7 points):
 * (-3 -2 -1 0 1 2 3) / 28; Table IV (cubic/quartic, 7 points):
 * (22 -67 -58 0 58 67 -22) / 252; Table VI (second derivative, quadratic,
 * 5 points): (2 -1 -2 -1 2) / 7. dt = 0.5 s checks the 1/dt^k scaling. */
static void test_table_derivatives(void **state)
{
    (void)state;
    const double dt = 0.5;
    double w[7];
    const gp_savgol_spec q7 = {3, 2};
    assert_int_equal(gp_savgol_weights(&q7, 1, 3, dt, w, 7), GP_OK);
    for (int j = 0; j < 7; j++)
        TU_NEAR(w[j], (double)(j - 3) / 28.0 / dt, 1e-13);
    const gp_savgol_spec c7 = {3, 3};
    const double r4[7] = {22, -67, -58, 0, 58, 67, -22};
    assert_int_equal(gp_savgol_weights(&c7, 1, 3, dt, w, 7), GP_OK);
    for (int j = 0; j < 7; j++)
        TU_NEAR(w[j], r4[j] / 252.0 / dt, 1e-13);
    const gp_savgol_spec q5 = {2, 2};
    const double r6[5] = {2, -1, -2, -1, 2};
    assert_int_equal(gp_savgol_weights(&q5, 2, 2, dt, w, 5), GP_OK);
    for (int j = 0; j < 5; j++)
        TU_NEAR(w[j], r6[j] / 7.0 / (dt * dt), 1e-12);
}

/* Smoothing weights form a row of a projection (hat) matrix, so they sum
 * to 1 and the sum of their squares (the white-noise variance ratio) equals
 * the centre weight. Derivative weights sum to 0. */
static void test_weight_identities(void **state)
{
    (void)state;
    for (size_t m = 2; m <= 12; m += 5) {
        for (unsigned p = 0; p <= 6 && p <= 2 * m; p += 2) {
            const gp_savgol_spec sp = {m, p};
            double w[25];
            assert_int_equal(gp_savgol_weights(&sp, 0, m, 1.0, w, 25), GP_OK);
            double s = 0.0, s2 = 0.0;
            for (size_t j = 0; j < 2 * m + 1; j++) {
                s += w[j];
                s2 += w[j] * w[j];
            }
            TU_NEAR(s, 1.0, 1e-12);
            TU_NEAR(s2, w[m], 1e-12);
            if (p >= 1) {
                assert_int_equal(gp_savgol_weights(&sp, 1, 0, 0.01, w, 25), GP_OK);
                s = 0.0;
                for (size_t j = 0; j < 2 * m + 1; j++)
                    s += w[j];
                TU_NEAR(s, 0.0, 1e-8);
            }
        }
    }
}

static double poly(double t, int k)
{
    /* 0.3 - 1.2 t + 2.5 t^2 - 0.8 t^3 + 0.15 t^4 and its derivatives */
    switch (k) {
    case 0: return 0.3 - 1.2 * t + 2.5 * t * t - 0.8 * t * t * t + 0.15 * t * t * t * t;
    case 1: return -1.2 + 5.0 * t - 2.4 * t * t + 0.6 * t * t * t;
    default: return 5.0 - 4.8 * t + 1.8 * t * t;
    }
}

/* A polynomial of degree <= order is reproduced exactly at every sample,
 * the edges included, for the value and its first two derivatives. */
static void test_polynomial_exact(void **state)
{
    (void)state;
    enum { N = 61 };
    const double dt = 0.05;
    double x[N], y[N];
    for (int i = 0; i < N; i++)
        x[i] = poly(-1.0 + dt * i, 0);
    const size_t ms[3] = {2, 5, 9};
    for (int a = 0; a < 3; a++) {
        for (unsigned p = 4; p <= 6; p++) {
            if (p > 2 * ms[a])
                continue;
            const gp_savgol_spec sp = {ms[a], p};
            for (unsigned k = 0; k <= 2; k++) {
                assert_int_equal(gp_savgol_filter(&sp, k, dt, x, N, y), GP_OK);
                for (int i = 0; i < N; i++)
                    TU_NEAR(y[i], poly(-1.0 + dt * i, (int)k), 1e-9);
            }
        }
    }
}

/* A 1.3 Hz sine sampled at 100 Hz, window 15 (m = 7), quartic. Errors
 * measured when the test was written (interior / edge samples):
 *   value        1.3e-6 / 3.0e-5   (amplitude 1)
 *   derivative   2.1e-3 / 1.0e-2   (amplitude 8.2 /s)
 *   2nd deriv.   1.1e-2 / 1.14     (amplitude 66.7 /s^2)
 * Bounds are about three times these: interior within 0.1 % of each
 * amplitude; the one-sided edge fits are much worse for the second
 * derivative (5 % of its amplitude), which is why a trial should carry m
 * samples of margin at each end. */
static void test_sine_derivatives(void **state)
{
    (void)state;
    enum { N = 200 };
    const double dt = 0.01, w0 = 2.0 * GP_PI * 1.3;
    double x[N], y[N];
    for (int i = 0; i < N; i++)
        x[i] = sin(w0 * dt * i + 0.4);
    const gp_savgol_spec sp = {7, 4};
    const double tol[3] = {4e-6, 6e-3, 3e-2}, tol_edge[3] = {1e-4, 3e-2, 3.5};
    for (unsigned k = 0; k <= 2; k++) {
        assert_int_equal(gp_savgol_filter(&sp, k, dt, x, N, y), GP_OK);
        for (int i = 0; i < N; i++) {
            const double t = w0 * dt * i + 0.4;
            const double ref = k == 0 ? sin(t) : k == 1 ? w0 * cos(t) : -w0 * w0 * sin(t);
            const int edge = i < 7 || i >= N - 7;
            TU_NEAR(y[i], ref, edge ? tol_edge[k] : tol[k]);
        }
    }
}

/* Bad inputs fail with the stated code and leave the output untouched. */
static void test_errors(void **state)
{
    (void)state;
    double x[9] = {0, 1, 2, 3, 4, 5, 6, 7, 8}, y[9];
    for (int i = 0; i < 9; i++)
        y[i] = -42.0;
    gp_savgol_spec sp = {5, 3};
    assert_int_equal(gp_savgol_filter(&sp, 0, 0.01, x, 9, y), GP_ESIZE); /* n < 11 */
    sp.half_window = 2;
    sp.order = 5;
    assert_int_equal(gp_savgol_filter(&sp, 0, 0.01, x, 9, y), GP_ERANGE); /* p > 2m */
    sp.order = 2;
    assert_int_equal(gp_savgol_filter(&sp, 3, 0.01, x, 9, y), GP_ERANGE); /* k > p */
    assert_int_equal(gp_savgol_filter(&sp, 1, 0.0, x, 9, y), GP_ERANGE);
    assert_int_equal(gp_savgol_filter(&sp, 1, NAN, x, 9, y), GP_ERANGE);
    sp.half_window = 0;
    assert_int_equal(gp_savgol_filter(&sp, 0, 0.01, x, 9, y), GP_ERANGE);
    sp.half_window = GP_SAVGOL_MAX_HALF_WINDOW + 1;
    assert_int_equal(gp_savgol_filter(&sp, 0, 0.01, x, 9, y), GP_ERANGE);
    sp.half_window = 2;
    sp.order = GP_SAVGOL_MAX_ORDER + 1;
    assert_int_equal(gp_savgol_filter(&sp, 0, 0.01, x, 9, y), GP_ERANGE);
    sp.order = 2;
    assert_int_equal(gp_savgol_filter(NULL, 0, 0.01, x, 9, y), GP_EINVAL);
    assert_int_equal(gp_savgol_filter(&sp, 0, 0.01, NULL, 9, y), GP_EINVAL);
    x[4] = INFINITY;
    assert_int_equal(gp_savgol_filter(&sp, 0, 0.01, x, 9, y), GP_ENOTFINITE);
    for (int i = 0; i < 9; i++)
        assert_true(y[i] == -42.0);
    double w[5];
    assert_int_equal(gp_savgol_weights(&sp, 0, 5, 1.0, w, 5), GP_ERANGE); /* index > 2m */
    assert_int_equal(gp_savgol_weights(&sp, 0, 2, 1.0, w, 4), GP_ESIZE);
    assert_int_equal(gp_savgol_weights(&sp, 0, 2, 1.0, NULL, 5), GP_EINVAL);
}

/* The largest accepted filter still reproduces a polynomial (the scaled
 * normal equations stay well conditioned at order 10). */
static void test_high_order(void **state)
{
    (void)state;
    enum { N = 81 };
    double x[N], y[N];
    for (int i = 0; i < N; i++)
        x[i] = poly(-1.0 + 0.025 * i, 0);
    const gp_savgol_spec sp = {20, GP_SAVGOL_MAX_ORDER};
    assert_int_equal(gp_savgol_filter(&sp, 1, 0.025, x, N, y), GP_OK);
    for (int i = 0; i < N; i++)
        TU_NEAR(y[i], poly(-1.0 + 0.025 * i, 1), 1e-7);
}

/* Schafer's rule (gp_savgol.h) by hand: cubic, m = 8 at 60 Hz gives
 * 4 / (3.2 * 8 - 4.6) * 30 = 5.714 Hz; asked for 6 Hz at 60 Hz the rule
 * solved for m is (4 * 30 / 6 + 4.6) / 3.2 = 7.69, so m = 8; at 600 Hz,
 * (4 * 300 / 6 + 4.6) / 3.2 = 63.94 -> 64. 1e-12 Hz: rounding of the last bits. */
static void test_cutoff_rule(void **state)
{
    (void)state;
    const gp_savgol_spec sg = {8, 3};
    assert_true(fabs(gp_savgol_cutoff_hz(&sg, 60.0) - 4.0 / 21.0 * 30.0) < 1e-12);
    assert_int_equal(gp_savgol_half_window_for_cutoff(3, 60.0, 6.0), 8);
    assert_int_equal(gp_savgol_half_window_for_cutoff(3, 600.0, 6.0), 64);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table_smooth5),
        cmocka_unit_test(test_table_derivatives),
        cmocka_unit_test(test_weight_identities),
        cmocka_unit_test(test_polynomial_exact),
        cmocka_unit_test(test_sine_derivatives),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_high_order),
        cmocka_unit_test(test_cutoff_rule),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
