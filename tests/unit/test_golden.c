/**
 * @file test_golden.c
 * @brief The model against tests/golden/zhao_reference.csv: values for the
 *        reference subject computed by tests/golden/zhao_golden.py, an
 *        independent implementation written from docs/model.md alone
 *        (Lagrangian generalised forces, not Newton-Euler; see
 *        tests/golden/README.md).
 *
 * Tolerances: angles 1e-12 rad (the same closed form in two languages);
 * forces 1e-9 of body weight and moments 1e-9 of M g L: two double-precision
 * implementations by different methods agree to ~1e-12 relative, so 1e-9
 * leaves room for rounding but not for any modelling difference.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gp_body.h"
#include "gp_zhao.h"
#include "testutil.h"

#define GOLDEN_PATH "tests/golden/zhao_reference.csv"
enum { COLS = 2 + 2 * GP_ZHAO_SIDE_SERIES };

static void check_variant(const char *name)
{
    FILE *f = fopen(GOLDEN_PATH, "r");
    assert_non_null(f);
    gp_zhao_input in = {0.89, 74.3, 112.852664576803 / 120.0};
    gp_zhao_options opt = gp_zhao_options_default();
    assert_int_equal(gp_zhao_variant_from_name(name, &opt.variant), GP_OK);
    tu_result t;
    tu_predict(&in, &opt, &t);
    gp_zhao_body b;
    assert_int_equal(gp_zhao_body_from_input(&in, &b), GP_OK);
    const double W = in.body_mass_kg * GP_GRAVITY_M_S2, ML = W * b.rod_length_m;
    const gp_zhao_side *sd[2] = {&t.r.left, &t.r.right};

    char line[4096];
    int rows = 0, header = 0;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == '\n')
            continue;
        if (!header) { /* column names */
            header = 1;
            assert_non_null(strstr(line, "left_hip_flexion_rad"));
            continue;
        }
        char *save = NULL, *tok = strtok_r(line, ",\n", &save);
        assert_non_null(tok);
        if (strcmp(tok, name) != 0)
            continue;
        double v[COLS];
        for (int c = 1; c < COLS; c++) {
            tok = strtok_r(NULL, ",\n", &save);
            assert_non_null(tok);
            v[c] = strtod(tok, NULL);
        }
        const size_t i = (size_t)v[1];
        assert_true(i < t.r.samples);
        for (int s = 0; s < 2; s++) {
            const double *g = &v[2 + s * GP_ZHAO_SIDE_SERIES];
            TU_NEAR(sd[s]->hip_flexion_rad[i], g[0], 1e-12);
            TU_NEAR(sd[s]->knee_flexion_rad[i], g[1], 1e-12);
            TU_NEAR(sd[s]->hip_extensor_moment_Nm[i], g[2], 1e-9 * ML);
            TU_NEAR(sd[s]->knee_extensor_moment_Nm[i], g[3], 1e-9 * ML);
            TU_NEAR(sd[s]->ankle_plantarflexor_moment_Nm[i], g[4], 1e-9 * ML);
            TU_NEAR(sd[s]->grf_vertical_N[i], g[5], 1e-9 * W);
            TU_NEAR(sd[s]->grf_anterior_N[i], g[6], 1e-9 * W);
        }
        rows++;
    }
    fclose(f);
    assert_int_equal(rows, 101);
    tu_result_free(&t);
}

static void test_golden_pendulum(void **state) { (void)state; check_variant("pendulum"); }
static void test_golden_literal(void **state) { (void)state; check_variant("literal"); }
static void test_golden_rollover(void **state) { (void)state; check_variant("rollover"); }

/* tests/golden/README.md hand check, swing leg raised (6 significant
 * digits): right hip extensor -10.8696, right knee extensor -6.00517,
 * stance ankle +10.8696 N*m. Tolerance: half a unit of the 6th digit. */
static void test_golden_static_hand_check(void **state)
{
    (void)state;
    gp_zhao_input in = {0.89, 74.3, 112.852664576803 / 120.0};
    gp_zhao_body b;
    assert_int_equal(gp_zhao_body_from_input(&in, &b), GP_OK);
    gp_zhao_state s;
    memset(&s, 0, sizeof s);
    s.stance[0] = 1;
    s.load_share[0] = 1.0;
    s.leading = -1;
    s.hip_pos_m[1] = b.rod_length_m;
    s.hip[1].value = GP_PI / 6.0;
    s.knee[1].value = GP_PI / 3.0;
    gp_zhao_sample o;
    assert_int_equal(gp_zhao_dynamics(&b, GP_ZHAO_PENDULUM, &s, &o), GP_OK);
    TU_NEAR(o.hip_extensor_Nm[1], -10.8696, 5e-5);
    TU_NEAR(o.knee_extensor_Nm[1], -6.00517, 5e-6);
    TU_NEAR(o.ankle_plantarflexor_Nm[0], 10.8696, 5e-5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_golden_pendulum),
        cmocka_unit_test(test_golden_literal),
        cmocka_unit_test(test_golden_rollover),
        cmocka_unit_test(test_golden_static_hand_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
