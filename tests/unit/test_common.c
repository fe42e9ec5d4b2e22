/**
 * @file test_common.c
 * @brief Units, statistics (Zhao eq. 17-19), error strings, anthropometry.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "gp_body.h"
#include "gp_stats.h"
#include "gp_units.h"
#include "testutil.h"

/* Conversions are exact definitions; 1e-12 allows for binary rounding. */
static void test_units(void **state)
{
    (void)state;
    TU_NEAR(gp_steps_per_min_to_strides_per_s(120.0), 1.0, 1e-12);
    TU_NEAR(gp_strides_per_s_to_steps_per_min(0.9), 108.0, 1e-12);
    TU_NEAR(gp_cm_to_m(89.0), 0.89, 1e-12);
    TU_NEAR(gp_m_to_cm(0.89), 89.0, 1e-12);
    TU_NEAR(gp_m_to_in(0.0254), 1.0, 1e-12);
    TU_NEAR(gp_kg_to_lb(0.45359237), 1.0, 1e-12);
    TU_NEAR(gp_in_to_m(1.0), 0.0254, 1e-12);
    TU_NEAR(gp_lb_to_kg(1.0), 0.45359237, 1e-12);
    TU_NEAR(gp_rad_to_deg(GP_PI / 2.0), 90.0, 1e-12);
    TU_NEAR(gp_deg_to_rad(180.0), GP_PI, 1e-12);
    TU_NEAR(gp_moment_per_kg(148.6, 74.3), 2.0, 1e-12);
    TU_NEAR(gp_force_to_bw(74.3 * 9.80665, 74.3), 1.0, 1e-12);
    TU_NEAR(gp_force_to_percent_bw(74.3 * 9.80665 / 2.0, 74.3), 50.0, 1e-10);
}

/* The array forms give each element bit for bit as the scalar function
 * does (the response's series are converted by them), in place too. */
static void test_units_arrays(void **state)
{
    (void)state;
    enum { N = 37 };
    double v[N], out[N], in_place[N];
    for (int i = 0; i < N; i++)
        v[i] = -3.7 + 0.213 * i + 1e-3 * (i % 5);
    const double mass = 74.3;
    gp_rad_to_deg_n(v, out, N);
    for (int i = 0; i < N; i++)
        assert_memory_equal(&out[i], &(double){gp_rad_to_deg(v[i])}, sizeof(double));
    gp_moment_per_kg_n(v, out, N, mass);
    for (int i = 0; i < N; i++)
        assert_memory_equal(&out[i], &(double){gp_moment_per_kg(v[i], mass)}, sizeof(double));
    gp_force_to_percent_bw_n(v, out, N, mass);
    for (int i = 0; i < N; i++)
        assert_memory_equal(&out[i], &(double){gp_force_to_percent_bw(v[i], mass)},
                            sizeof(double));
    memcpy(in_place, v, sizeof v);
    gp_rad_to_deg_n(in_place, in_place, N);
    gp_rad_to_deg_n(v, out, N);
    assert_memory_equal(in_place, out, sizeof out);
    gp_rad_to_deg_n(v, out, 0); /* n = 0 writes nothing */
    assert_memory_equal(in_place, out, sizeof out);
}

/* Hand-computed: predicted = measured + 1 everywhere -> RMSE 1, offset 1,
 * offset-removed rRMSE 0, rho 1; measured range 4 -> rRMSE 0.25. */
static void test_agreement_offset(void **state)
{
    (void)state;
    const double m[5] = {0, 1, 2, 3, 4}, p[5] = {1, 2, 3, 4, 5};
    gp_agreement a;
    assert_int_equal(gp_agreement_compute(p, m, 5, &a), GP_OK);
    TU_NEAR(a.rmse, 1.0, 1e-12);
    TU_NEAR(a.rrmse, 0.25, 1e-12);
    TU_NEAR(a.rrmse_offset_removed, 0.0, 1e-12);
    TU_NEAR(a.rho, 1.0, 1e-12);
    TU_NEAR(a.mean_difference, 1.0, 1e-12);
    assert_int_equal(a.n, 5);
}

/* Hand-computed: p = (1,0,1,0), m = (0,1,0,1): every error 1 -> RMSE 1,
 * range 1 -> rRMSE 1, perfectly anti-correlated -> rho -1. NaN pairs skipped. */
static void test_agreement_anti_and_nan(void **state)
{
    (void)state;
    const double p[5] = {1, 0, 1, NAN, 0}, m[5] = {0, 1, 0, 5, 1};
    gp_agreement a;
    assert_int_equal(gp_agreement_compute(p, m, 5, &a), GP_OK);
    assert_int_equal(a.n, 4);
    TU_NEAR(a.rmse, 1.0, 1e-12);
    TU_NEAR(a.rrmse, 1.0, 1e-12);
    TU_NEAR(a.rho, -1.0, 1e-12);
}

static void test_agreement_errors(void **state)
{
    (void)state;
    const double c[4] = {1, 1, 1, 1}, v[4] = {0, 1, 2, 3};
    gp_agreement a;
    memset(&a, 0x5a, sizeof a);
    gp_agreement before = a;
    assert_int_equal(gp_agreement_compute(v, c, 4, &a), GP_ENUMERIC); /* constant measured */
    assert_int_equal(gp_agreement_compute(v, v, 2, &a), GP_ESIZE);
    assert_int_equal(gp_agreement_compute(NULL, v, 4, &a), GP_EINVAL);
    assert_memory_equal(&a, &before, sizeof a); /* nothing written on failure */
}

static void test_strerror(void **state)
{
    (void)state;
    for (int s = GP_OK; s <= GP_ENUMERIC; s++) {
        assert_non_null(gp_strerror((gp_status)s));
        assert_true(strlen(gp_strerror((gp_status)s)) > 3);
    }
    assert_string_equal(gp_strerror((gp_status)999), "unknown status");
}

/* Winter (2009) Table 4.1: thigh + foot-and-leg = total leg; two legs plus
 * HAT = the whole body (to the table's 3 digits). */
static void test_winter_table(void **state)
{
    (void)state;
    const gp_winter_row *t = gp_winter_table(GP_WINTER_THIGH);
    const gp_winter_row *fl = gp_winter_table(GP_WINTER_FOOT_AND_LEG);
    const gp_winter_row *tl = gp_winter_table(GP_WINTER_TOTAL_LEG);
    const gp_winter_row *hat = gp_winter_table(GP_WINTER_HAT);
    TU_NEAR(t->mass_fraction + fl->mass_fraction, tl->mass_fraction, 1e-12);
    TU_NEAR(2.0 * tl->mass_fraction + hat->mass_fraction, 1.0, 1e-12);
    assert_null(gp_winter_table(GP_WINTER_SEGMENT_COUNT));

    gp_segment s;
    assert_int_equal(gp_segment_winter(GP_WINTER_THIGH, 80.0, 0.4, &s), GP_OK);
    TU_NEAR(s.mass_kg, 8.0, 1e-12);
    TU_NEAR(s.com_m, 0.433 * 0.4, 1e-12);
    TU_NEAR(s.inertia_kg_m2, 8.0 * (0.323 * 0.4) * (0.323 * 0.4), 1e-12);
    gp_segment before = s;
    assert_int_equal(gp_segment_winter(GP_WINTER_THIGH, -1.0, 0.4, &s), GP_ERANGE);
    assert_int_equal(gp_segment_winter(GP_WINTER_THIGH, NAN, 0.4, &s), GP_ENOTFINITE);
    assert_int_equal(gp_segment_winter(GP_WINTER_SEGMENT_COUNT, 80.0, 0.4, &s), GP_EINVAL);
    assert_memory_equal(&s, &before, sizeof s);
}

/* gp_point_on_segment's analytic velocity/acceleration against central
 * differences of its position along a smooth motion. Step 1e-5 s: the
 * truncation error is O(h^2) ~ 1e-10 of the signal and rounding
 * ~ 1e-16/h^2 ~ 1e-6 for the second difference, hence 1e-5 tolerance. */
static gp_point moving_point(double t)
{
    gp_point base = {{0.3 * sin(2 * t), 1.0 + 0.05 * cos(3 * t)},
                     {0.6 * cos(2 * t), -0.15 * sin(3 * t)},
                     {-1.2 * sin(2 * t), -0.45 * cos(3 * t)}};
    gp_angle a = {0.4 * sin(5 * t), 2.0 * cos(5 * t), -10.0 * sin(5 * t)};
    return gp_point_on_segment(&base, &a, 0.42);
}

static void test_point_derivatives(void **state)
{
    (void)state;
    const double h = 1e-5;
    for (double t = 0.0; t < 2.0; t += 0.173) {
        gp_point p0 = moving_point(t), pm = moving_point(t - h), pp = moving_point(t + h);
        TU_NEAR(p0.vel_m_s.x, (pp.pos_m.x - pm.pos_m.x) / (2 * h), 1e-6);
        TU_NEAR(p0.vel_m_s.y, (pp.pos_m.y - pm.pos_m.y) / (2 * h), 1e-6);
        TU_NEAR(p0.acc_m_s2.x, (pp.pos_m.x - 2 * p0.pos_m.x + pm.pos_m.x) / (h * h), 1e-4);
        TU_NEAR(p0.acc_m_s2.y, (pp.pos_m.y - 2 * p0.pos_m.y + pm.pos_m.y) / (h * h), 1e-4);
        TU_NEAR(p0.acc_m_s2.x, (pp.vel_m_s.x - pm.vel_m_s.x) / (2 * h), 1e-6);
        TU_NEAR(p0.acc_m_s2.y, (pp.vel_m_s.y - pm.vel_m_s.y) / (2 * h), 1e-6);
    }
}

/* Newton-Euler of a hanging pendulum at rest, tilted by 30 deg: the pivot
 * carries the weight and the moment m g c sin(theta) (by hand). */
static void test_newton_euler_static(void **state)
{
    (void)state;
    gp_segment s = {2.0, 0.5, 0.2, 0.03};
    gp_point pivot = {{0, 0}, {0, 0}, {0, 0}};
    gp_angle a = {GP_PI / 6.0, 0, 0};
    gp_load free_end = {{0, 0}, 0, {0.25, -0.5 * cos(GP_PI / 6.0)}};
    gp_load p = gp_newton_euler(&s, &pivot, &a, &free_end);
    TU_NEAR(p.force_N.x, 0.0, 1e-12);
    TU_NEAR(p.force_N.y, 2.0 * GP_GRAVITY_M_S2, 1e-12);
    /* COM at x = 0.2 sin 30 = 0.1 ahead of the pivot: gravity turns it
     * clockwise, so the pivot must apply +m g 0.1 counter-clockwise. */
    TU_NEAR(p.moment_Nm, 2.0 * GP_GRAVITY_M_S2 * 0.1, 1e-12);
}

/* Whole-body Newton by hand: 2 kg at rest and 3 kg accelerating (1, -2)
 * m/s^2 need (3, 5 g - 6) N from outside. */
static void test_body_newton(void **state)
{
    (void)state;
    const double m[2] = {2.0, 3.0};
    const gp_vec2 a[2] = {{0.0, 0.0}, {1.0, -2.0}};
    const gp_vec2 f = gp_body_newton(m, a, 2);
    TU_NEAR(f.x, 3.0, 1e-12);
    TU_NEAR(f.y, 5.0 * GP_GRAVITY_M_S2 - 6.0, 1e-12);
    const gp_vec2 z = gp_body_newton(m, a, 0);
    TU_NEAR(z.x, 0.0, 0.0);
    TU_NEAR(z.y, 0.0, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_units),
        cmocka_unit_test(test_units_arrays),
        cmocka_unit_test(test_agreement_offset),
        cmocka_unit_test(test_agreement_anti_and_nan),
        cmocka_unit_test(test_agreement_errors),
        cmocka_unit_test(test_strerror),
        cmocka_unit_test(test_winter_table),
        cmocka_unit_test(test_point_derivatives),
        cmocka_unit_test(test_newton_euler_static),
        cmocka_unit_test(test_body_newton),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
