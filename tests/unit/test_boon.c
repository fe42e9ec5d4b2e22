/**
 * @file test_boon.c
 * @brief Boon 2026 thigh-shank-foot inverse dynamics (core/boon/boon.c).
 *
 * The oracle is an independent Newton-Euler recursion (gp_newton_euler of
 * the core's body layer, foot -> shank -> thigh) on the same kinematics,
 * with the GRF applied at the centre of pressure itself (not moved onto the
 * foot link): if the Lagrangian's matrices (Table A2), its generalised
 * forces and the Appendix C transmissibility are right, both agree to
 * rounding. Tolerances:
 *   - Lagrangian vs Newton-Euler, single samples: 1e-9 N m / N (the
 *     quantities are O(10-1000); double rounding is ~1e-12 relative);
 *   - Table A2 vs finite differences of T and V: 1e-6 of the sum of the
 *     magnitudes of the terms of the row (central differences in time and
 *     q with step 1e-4: O(h^2) ~ 1e-8 truncation times third derivatives
 *     of O(1e3) for the random q', q'' used; rounding ~1e-16 T / h ~ 1e-10;
 *     the difference in qd is exact because T is quadratic in qd);
 *   - static cases by hand: 1e-9;
 *   - the whole pipeline (markers -> SG -> torques) vs the analytic
 *     derivatives: 0.3 N m interior (see the test for the measured error).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gp_body.h"
#include "gp_boon.h"
#include "testutil.h"

static gp_boon_model ref_model(void)
{
    /* A 75 kg adult, Winter (2009) Table 4.1 style values. */
    gp_boon_model m;
    m.thigh = (gp_segment){7.5, 0.42, 0.182, 0.133};
    m.shank = (gp_segment){3.49, 0.43, 0.186, 0.0528};
    m.foot = (gp_segment){1.09, 0.16, 0.07, 0.0040};
    return m;
}

/* ---- the Newton-Euler oracle (independent of boon.c) --------------------- */

typedef struct ne_out {
    double tau[3];
    gp_vec2 hip_force;
} ne_out;

static ne_out newton_euler(const gp_boon_model *md, const gp_boon_state *s,
                           const gp_boon_grf *grf)
{
    const gp_angle a1 = {s->q[0], s->qd[0], s->qdd[0]};
    const gp_angle a2 = {s->q[1], s->qd[1], s->qdd[1]};
    const gp_angle a3 = {s->q[2], s->qd[2], s->qdd[2]};
    gp_point hip;
    hip.pos_m = (gp_vec2){s->q[3], s->q[4]};
    hip.vel_m_s = (gp_vec2){s->qd[3], s->qd[4]};
    hip.acc_m_s2 = (gp_vec2){s->qdd[3], s->qdd[4]};
    const gp_point knee = gp_point_on_segment(&hip, &a1, md->thigh.length_m);
    const gp_point ankle = gp_point_on_segment(&knee, &a2, md->shank.length_m);
    /* ground on foot at the COP, plus the free moment */
    gp_load ground = {grf->force_N, grf->free_moment_Nm, grf->cop_m};
    const gp_load on_foot = gp_newton_euler(&md->foot, &ankle, &a3, &ground);
    /* the foot acts on the shank with the opposite load at the ankle */
    const gp_load foot_on_shank = {{-on_foot.force_N.x, -on_foot.force_N.y},
                                   -on_foot.moment_Nm, ankle.pos_m};
    const gp_load on_shank = gp_newton_euler(&md->shank, &knee, &a2, &foot_on_shank);
    const gp_load shank_on_thigh = {{-on_shank.force_N.x, -on_shank.force_N.y},
                                    -on_shank.moment_Nm, knee.pos_m};
    const gp_load on_thigh = gp_newton_euler(&md->thigh, &hip, &a1, &shank_on_thigh);
    ne_out o = {{on_thigh.moment_Nm, on_shank.moment_Nm, on_foot.moment_Nm},
                on_thigh.force_N};
    return o;
}

/* ---- helpers --------------------------------------------------------------- */

static double urand(unsigned long *st, double lo, double hi)
{
    *st = *st * 6364136223846793005UL + 1442695040888963407UL;
    return lo + (hi - lo) * (double)(*st >> 11) / 9007199254740992.0;
}

static gp_boon_state random_state(unsigned long *st)
{
    gp_boon_state s;
    const double lo[5] = {-0.6, -1.2, 1.0, -0.5, 0.7}, hi[5] = {0.6, 0.3, 2.4, 0.5, 1.0};
    for (int k = 0; k < 5; k++) {
        s.q[k] = urand(st, lo[k], hi[k]);
        s.qd[k] = urand(st, -5.0, 5.0);
        s.qdd[k] = urand(st, -60.0, 60.0);
    }
    return s;
}

static gp_vec2 model_ankle(const gp_boon_model *m, const gp_boon_state *s)
{
    const gp_vec2 e1 = gp_segment_axis(s->q[0]), e2 = gp_segment_axis(s->q[1]);
    gp_vec2 a = {s->q[3] + m->thigh.length_m * e1.x + m->shank.length_m * e2.x,
                 s->q[4] + m->thigh.length_m * e1.y + m->shank.length_m * e2.y};
    return a;
}

/* ---- Lagrangian = Newton-Euler --------------------------------------------- */

static void test_matches_newton_euler(void **state)
{
    (void)state;
    const gp_boon_model md = ref_model();
    unsigned long st = 12345;
    for (int it = 0; it < 500; it++) {
        const gp_boon_state s = random_state(&st);
        const gp_vec2 ank = model_ankle(&md, &s);
        gp_boon_grf g;
        g.force_N = (gp_vec2){urand(&st, -200, 200), urand(&st, 0, 1100)};
        g.cop_m = (gp_vec2){ank.x + urand(&st, -0.1, 0.2), ank.y - urand(&st, 0.03, 0.12)};
        g.free_moment_Nm = it % 2 ? urand(&st, -5, 5) : 0.0;
        gp_boon_joints jo;
        assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &g, 0.0, NULL, &jo), GP_OK);
        const ne_out ne = newton_euler(&md, &s, &g);
        for (int j = 0; j < 3; j++)
            TU_NEAR(jo.tau_Nm[j], ne.tau[j], 1e-9);
        TU_NEAR(jo.hip_force_N.x, ne.hip_force.x, 1e-9);
        TU_NEAR(jo.hip_force_N.y, ne.hip_force.y, 1e-9);
        /* the point found lies on the line of action and on the foot line */
        const gp_vec2 d = {jo.application_m.x - g.cop_m.x, jo.application_m.y - g.cop_m.y};
        TU_NEAR(gp_cross(d, g.force_N), 0.0, 1e-8);
        const gp_vec2 e3 = gp_segment_axis(s.q[2]);
        const gp_vec2 da = {jo.application_m.x - ank.x, jo.application_m.y - ank.y};
        TU_NEAR(gp_cross(e3, da), 0.0, 1e-9);
        TU_NEAR(da.x * e3.x + da.y * e3.y, jo.moment_arm_m, 1e-9);
    }
}

/* Swing (no GRF) and a GRF parallel to the foot link (no intersection:
 * the moment about the ankle is used) also match Newton-Euler. */
static void test_swing_and_parallel(void **state)
{
    (void)state;
    const gp_boon_model md = ref_model();
    unsigned long st = 99;
    for (int it = 0; it < 50; it++) {
        gp_boon_state s = random_state(&st);
        gp_boon_grf g = {{0.0, 0.0}, {0.0, 0.0}, 0.0};
        gp_boon_joints jo;
        assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &g, 20.0, NULL, &jo), GP_OK);
        ne_out ne = newton_euler(&md, &s, &g);
        for (int j = 0; j < 3; j++)
            TU_NEAR(jo.tau_Nm[j], ne.tau[j], 1e-9);
        TU_NEAR(jo.moment_arm_m, 0.0, 0.0);
        /* below the contact threshold the GRF is ignored */
        g.force_N = (gp_vec2){3.0, 15.0};
        assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &g, 20.0, NULL, &jo), GP_OK);
        for (int j = 0; j < 3; j++)
            TU_NEAR(jo.tau_Nm[j], ne.tau[j], 1e-9);
        /* foot vertical, GRF vertical: parallel */
        s.q[2] = 0.0;
        const gp_vec2 ank = model_ankle(&md, &s);
        g.force_N = (gp_vec2){0.0, 700.0};
        g.cop_m = (gp_vec2){ank.x + 0.05, ank.y - 0.1};
        assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &g, 20.0, NULL, &jo), GP_OK);
        ne = newton_euler(&md, &s, &g);
        for (int j = 0; j < 3; j++)
            TU_NEAR(jo.tau_Nm[j], ne.tau[j], 1e-9);
        double a;
        gp_vec2 p;
        assert_int_equal(gp_boon_grf_on_foot(ank, 0.0, &g, 20.0, &a, &p), GP_ERANGE);
    }
}

/* ---- Table A2 against finite differences of T and V ------------------------ */

static double kinetic(const gp_boon_model *m, const double q[5], const double qd[5])
{
    const double l1 = m->thigh.length_m, l2 = m->shank.length_m;
    const double a[3] = {m->thigh.com_m, m->shank.com_m, m->foot.com_m};
    const double ms[3] = {m->thigh.mass_kg, m->shank.mass_kg, m->foot.mass_kg};
    const double I[3] = {m->thigh.inertia_kg_m2, m->shank.inertia_kg_m2, m->foot.inertia_kg_m2};
    double vx[3], vy[3];
    const double c1 = cos(q[0]), s1 = sin(q[0]), c2 = cos(q[1]), s2 = sin(q[1]);
    const double c3 = cos(q[2]), s3 = sin(q[2]);
    vx[0] = qd[3] + a[0] * c1 * qd[0];
    vy[0] = qd[4] + a[0] * s1 * qd[0];
    vx[1] = qd[3] + l1 * c1 * qd[0] + a[1] * c2 * qd[1];
    vy[1] = qd[4] + l1 * s1 * qd[0] + a[1] * s2 * qd[1];
    vx[2] = qd[3] + l1 * c1 * qd[0] + l2 * c2 * qd[1] + a[2] * c3 * qd[2];
    vy[2] = qd[4] + l1 * s1 * qd[0] + l2 * s2 * qd[1] + a[2] * s3 * qd[2];
    double T = 0.0;
    for (int i = 0; i < 3; i++)
        T += 0.5 * ms[i] * (vx[i] * vx[i] + vy[i] * vy[i]) + 0.5 * I[i] * qd[i] * qd[i];
    return T;
}

static double potential(const gp_boon_model *m, const double q[5])
{
    const double l1 = m->thigh.length_m, l2 = m->shank.length_m;
    const double y1 = q[4] - m->thigh.com_m * cos(q[0]);
    const double y2 = q[4] - l1 * cos(q[0]) - m->shank.com_m * cos(q[1]);
    const double y3 = q[4] - l1 * cos(q[0]) - l2 * cos(q[1]) - m->foot.com_m * cos(q[2]);
    return GP_GRAVITY_M_S2 *
           (m->thigh.mass_kg * y1 + m->shank.mass_kg * y2 + m->foot.mass_kg * y3);
}

/* dT/dqd_k at (q, qd) by central differences: T is quadratic in qd, so a
 * central difference is exact (up to rounding) whatever the step. */
static double momentum(const gp_boon_model *m, const double q[5], const double qd[5], int k)
{
    const double h = 1e-2;
    double a[5], b[5];
    memcpy(a, qd, sizeof a);
    memcpy(b, qd, sizeof b);
    a[k] += h;
    b[k] -= h;
    return (kinetic(m, q, a) - kinetic(m, q, b)) / (2 * h);
}

static void test_table_a2_finite_differences(void **state)
{
    (void)state;
    const gp_boon_model md = ref_model();
    unsigned long st = 7;
    for (int it = 0; it < 40; it++) {
        const gp_boon_state s = random_state(&st);
        gp_boon_matrices mx;
        assert_int_equal(gp_boon_matrices_at(&md, &s, &mx), GP_OK);
        const double h = 1e-4;
        for (int k = 0; k < 5; k++) {
            /* d/dt dT/dqd_k along q(t) = q + qd t + qdd t^2/2 */
            double qp[5], qm[5], vp[5], vm[5];
            for (int j = 0; j < 5; j++) {
                qp[j] = s.q[j] + s.qd[j] * h + 0.5 * s.qdd[j] * h * h;
                qm[j] = s.q[j] - s.qd[j] * h + 0.5 * s.qdd[j] * h * h;
                vp[j] = s.qd[j] + s.qdd[j] * h;
                vm[j] = s.qd[j] - s.qdd[j] * h;
            }
            const double dpdt = (momentum(&md, qp, vp, k) - momentum(&md, qm, vm, k)) / (2 * h);
            double a[5], b[5];
            memcpy(a, s.q, sizeof a);
            memcpy(b, s.q, sizeof b);
            a[k] += h;
            b[k] -= h;
            const double dTdq = (kinetic(&md, a, s.qd) - kinetic(&md, b, s.qd)) / (2 * h);
            const double dVdq = (potential(&md, a) - potential(&md, b)) / (2 * h);
            const double lagrange = dpdt - dTdq + dVdq; /* eq. 3, left side */
            double lhs = mx.G[k], scale = fabs(mx.G[k]);
            for (int j = 0; j < 5; j++) {
                lhs += mx.J[k][j] * s.qdd[j] + mx.C[k][j] * s.qd[j];
                scale += fabs(mx.J[k][j] * s.qdd[j]) + fabs(mx.C[k][j] * s.qd[j]);
            }
            TU_NEAR(lhs, lagrange, 1e-6 * (1.0 + scale));
            TU_NEAR(mx.G[k], dVdq, 1e-6 * (1.0 + fabs(dVdq)));
            for (int j = 0; j < 5; j++)
                TU_NEAR(mx.J[k][j], mx.J[j][k], 0.0); /* symmetric */
        }
    }
}

/* ---- static cases by hand ------------------------------------------------- */

static void test_static_hanging(void **state)
{
    (void)state;
    const gp_boon_model md = ref_model();
    const double g = GP_GRAVITY_M_S2, M = 7.5 + 3.49 + 1.09;
    gp_boon_state s;
    memset(&s, 0, sizeof s);
    s.q[4] = 0.9;
    const gp_boon_grf none = {{0, 0}, {0, 0}, 0};
    gp_boon_joints jo;
    /* a straight leg hanging with the foot straight down: no torques */
    assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &none, 20.0, NULL, &jo), GP_OK);
    for (int j = 0; j < 3; j++)
        TU_NEAR(jo.tau_Nm[j], 0.0, 1e-12);
    TU_NEAR(jo.hip_force_N.x, 0.0, 1e-12);
    TU_NEAR(jo.hip_force_N.y, M * g, 1e-9);
    /* thigh forward horizontal, shank vertical, foot forward horizontal:
     * tau3 = m3 g a3; tau2 = m3 g a3; tau1 = g (m1 a1 + m2 l1 + m3 (l1 + a3)) */
    s.q[0] = GP_PI / 2;
    s.q[2] = GP_PI / 2;
    assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &none, 20.0, NULL, &jo), GP_OK);
    TU_NEAR(jo.tau_Nm[2], 1.09 * g * 0.07, 1e-9);
    TU_NEAR(jo.tau_Nm[1], 1.09 * g * 0.07, 1e-9);
    TU_NEAR(jo.tau_Nm[0], g * (7.5 * 0.182 + 3.49 * 0.42 + 1.09 * (0.42 + 0.07)), 1e-9);
    TU_NEAR(jo.hip_force_N.y, M * g, 1e-9);
}

/* Standing on one straight leg, foot flat (alpha3 = pi/2), body weight W
 * straight up at a COP d ahead of the ankle, 8 cm below the foot line:
 * a* = d, tau3 = tau2 = tau1 = m3 g a3 - W d; hip force Fy = M g - W.
 * d < 0 (heel) gives a dorsiflexor moment and a negative a*. */
static void test_static_standing(void **state)
{
    (void)state;
    const gp_boon_model md = ref_model();
    const double g = GP_GRAVITY_M_S2, M = 7.5 + 3.49 + 1.09, W = 735.0;
    const double ds[3] = {0.11, 0.0, -0.04};
    for (int c = 0; c < 3; c++) {
        gp_boon_state s;
        memset(&s, 0, sizeof s);
        s.q[2] = GP_PI / 2;
        s.q[3] = 0.2;
        s.q[4] = 0.93;
        const gp_vec2 ank = model_ankle(&md, &s);
        const gp_boon_grf grf = {{0.0, W}, {ank.x + ds[c], ank.y - 0.08}, 0.0};
        gp_boon_joints jo;
        assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &grf, 20.0, NULL, &jo), GP_OK);
        const double t = 1.09 * g * 0.07 - W * ds[c];
        TU_NEAR(jo.moment_arm_m, ds[c], 1e-12);
        for (int j = 0; j < 3; j++)
            TU_NEAR(jo.tau_Nm[j], t, 1e-9);
        TU_NEAR(jo.hip_force_N.y, M * g - W, 1e-9);
        TU_NEAR(jo.hip_force_N.x, 0.0, 1e-12);
        /* the ankle point passed explicitly changes only the moment arm */
        const gp_vec2 moved = {ank.x + 0.01, ank.y};
        assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &grf, 20.0, &moved, &jo), GP_OK);
        TU_NEAR(jo.moment_arm_m, ds[c] - 0.01, 1e-12);
        TU_NEAR(jo.tau_Nm[2], t + W * 0.01, 1e-9);
    }
}

/* Appendix B: the angle from the downward vertical, all four quadrants. */
static void test_segment_angle(void **state)
{
    (void)state;
    const gp_vec2 o = {1.0, 1.0};
    TU_NEAR(gp_boon_segment_angle(o, (gp_vec2){1.0, 0.5}), 0.0, 1e-15);
    TU_NEAR(gp_boon_segment_angle(o, (gp_vec2){1.5, 1.0}), GP_PI / 2, 1e-15);
    TU_NEAR(gp_boon_segment_angle(o, (gp_vec2){0.5, 1.0}), -GP_PI / 2, 1e-15);
    TU_NEAR(gp_boon_segment_angle(o, (gp_vec2){1.2, 1.2}), 3 * GP_PI / 4, 1e-15);
    TU_NEAR(gp_boon_segment_angle(o, (gp_vec2){1.1, 1.0 - 0.1 * sqrt(3.0)}), GP_PI / 6, 1e-15);
}

/* ---- the whole pipeline ----------------------------------------------------- */

/* Smooth analytic motion: each q_k = c_k + A_k sin(2 pi f t + ph_k) (+ v t
 * for x), markers placed on the rigid chain, a GRF ramping on and off with
 * a COP moving forward under the foot. The pipeline's torques (SG
 * derivatives, m = 7, cubic, 200 Hz) are compared with the oracle on the
 * analytic derivatives. Interior error measured 0.086 N m on torques up to
 * ~100 N m (SG truncation of q''); bound 0.3 N m. */
enum { PN = 240 };

static void analytic(double t, gp_boon_state *s)
{
    const double w = 2.0 * GP_PI * 0.9;
    const double c[5] = {0.1, -0.3, 1.75, 0.0, 0.92}, A[5] = {0.35, 0.45, 0.2, 0.02, 0.03};
    const double ph[5] = {0.0, -1.1, 0.4, 0.7, 2.0};
    for (int k = 0; k < 5; k++) {
        const double a = w * t + ph[k];
        s->q[k] = c[k] + A[k] * sin(a);
        s->qd[k] = A[k] * w * cos(a);
        s->qdd[k] = -A[k] * w * w * sin(a);
    }
    s->q[3] += 1.2 * t;
    s->qd[3] += 1.2;
}

static void grf_at(double t, const gp_vec2 ank, gp_vec2 *f, gp_vec2 *cop)
{
    const double on = t > 0.3 && t < 0.9 ? sin(GP_PI * (t - 0.3) / 0.6) : 0.0;
    f->x = 120.0 * on * cos(GP_PI * (t - 0.3) / 0.6);
    f->y = 750.0 * on;
    cop->x = ank.x - 0.05 + 0.25 * (t - 0.3) / 0.6;
    cop->y = 0.0;
}

static void test_pipeline(void **state)
{
    (void)state;
    const gp_boon_model md = ref_model();
    const double dt = 0.005;
    gp_vec2 *buf = calloc(6 * PN, sizeof *buf);
    assert_non_null(buf);
    gp_vec2 *hip = buf, *knee = buf + PN, *ank = buf + 2 * PN, *meta = buf + 3 * PN,
            *grf = buf + 4 * PN, *cop = buf + 5 * PN;
    for (int i = 0; i < PN; i++) {
        gp_boon_state s;
        analytic(dt * i, &s);
        hip[i] = (gp_vec2){s.q[3], s.q[4]};
        const gp_vec2 e1 = gp_segment_axis(s.q[0]), e2 = gp_segment_axis(s.q[1]),
                      e3 = gp_segment_axis(s.q[2]);
        knee[i] = (gp_vec2){hip[i].x + 0.42 * e1.x, hip[i].y + 0.42 * e1.y};
        ank[i] = (gp_vec2){knee[i].x + 0.43 * e2.x, knee[i].y + 0.43 * e2.y};
        meta[i] = (gp_vec2){ank[i].x + 0.16 * e3.x, ank[i].y + 0.16 * e3.y};
        grf_at(dt * i, ank[i], &grf[i], &cop[i]);
    }
    const gp_boon_trial tr = {PN, dt, hip, knee, ank, meta, grf, cop, NULL, NULL};
    const gp_boon_options opt = gp_boon_default_options();
    gp_boon_result res;
    const size_t nb = gp_boon_result_bytes(PN);
    void *store = malloc(nb);
    assert_non_null(store);
    assert_int_equal(gp_boon_result_bind(&res, store, nb, PN), GP_OK);
    assert_int_equal(gp_boon_run(&md, &tr, &opt, &res, NULL), GP_OK);
    double maxerr = 0.0;
    for (int i = 7; i < PN - 7; i++) {
        gp_boon_state s;
        analytic(dt * i, &s);
        const gp_boon_grf g = {grf[i], cop[i], 0.0};
        ne_out ne = newton_euler(&md, &s, &g);
        if (!(hypot(grf[i].x, grf[i].y) > opt.contact_N))
            ne = newton_euler(&md, &s, &(gp_boon_grf){{0, 0}, {0, 0}, 0});
        for (int j = 0; j < 3; j++) {
            TU_NEAR(res.tau_Nm[j][i], ne.tau[j], 0.3);
            maxerr = fmax(maxerr, fabs(res.tau_Nm[j][i] - ne.tau[j]));
        }
        TU_NEAR(res.hip_extensor_Nm[i], -res.tau_Nm[0][i], 0.0);
        TU_NEAR(res.knee_extensor_Nm[i], res.tau_Nm[1][i], 0.0);
        TU_NEAR(res.ankle_plantarflexor_Nm[i], -res.tau_Nm[2][i], 0.0);
        TU_NEAR(res.q[0][i], s.q[0], 1e-4);
        TU_NEAR(res.qd[2][i], s.qd[2], 1e-2);
        /* P = tau (omega_distal - omega_proximal); pelvis omega = 0 */
        TU_NEAR(res.power_W[1][i], res.tau_Nm[1][i] * (res.qd[1][i] - res.qd[0][i]), 1e-9);
        TU_NEAR(res.power_W[0][i], res.tau_Nm[0][i] * res.qd[0][i], 1e-9);
        assert_int_equal(res.stance[i], hypot(grf[i].x, grf[i].y) > 20.0);
    }
    print_message("pipeline: max |tau - oracle| = %.3g N m\n", maxerr);
    /* work: the phases add up to the whole-trial integral */
    for (int j = 0; j < 3; j++) {
        gp_boon_work all;
        assert_int_equal(gp_boon_work_between(res.power_W[j], PN, dt, 0, PN, &all), GP_OK);
        const gp_boon_work *st = &res.work[j][GP_BOON_STANCE], *sw = &res.work[j][GP_BOON_SWING];
        assert_true(st->positive_J >= 0.0 && sw->positive_J >= 0.0);
        assert_true(st->negative_J <= 0.0 && sw->negative_J <= 0.0);
        TU_NEAR(st->positive_J + sw->positive_J, all.positive_J, 1e-9);
        TU_NEAR(st->negative_J + sw->negative_J, all.negative_J, 1e-9);
        assert_true(st->positive_J - st->negative_J > 0.1); /* something happens */
    }
    free(store);
    free(buf);
}

static void test_work_between(void **state)
{
    (void)state;
    const double P[5] = {2.0, 2.0, -1.0, -1.0, 3.0};
    gp_boon_work w;
    assert_int_equal(gp_boon_work_between(P, 5, 0.5, 0, 2, &w), GP_OK);
    TU_NEAR(w.positive_J, 1.0, 1e-15); /* 2 W for 0.5 s */
    TU_NEAR(w.negative_J, 0.0, 0.0);
    assert_int_equal(gp_boon_work_between(P, 5, 0.5, 2, 4, &w), GP_OK);
    TU_NEAR(w.negative_J, -0.5, 1e-15);
    assert_int_equal(gp_boon_work_between(P, 5, 0.5, 3, 6, &w), GP_ERANGE);
    assert_int_equal(gp_boon_work_between(P, 5, 0.5, 4, 3, &w), GP_ERANGE);
    assert_int_equal(gp_boon_work_between(NULL, 5, 0.5, 0, 3, &w), GP_EINVAL);
}

static void test_errors(void **state)
{
    (void)state;
    gp_boon_model md = ref_model();
    gp_field_error fe;
    assert_int_equal(gp_boon_model_check(&md, &fe), GP_OK);
    md.shank.com_m = 0.5; /* beyond the knee-ankle length */
    assert_int_equal(gp_boon_model_check(&md, &fe), GP_ERANGE);
    assert_string_equal(fe.field, "shank_com");
    md = ref_model();
    md.thigh.mass_kg = -1.0;
    assert_int_equal(gp_boon_model_check(&md, &fe), GP_ERANGE);
    assert_string_equal(fe.field, "thigh_mass");
    md = ref_model();
    md.foot.inertia_kg_m2 = NAN;
    assert_int_equal(gp_boon_model_check(&md, &fe), GP_ERANGE);
    assert_string_equal(fe.field, "foot_inertia");
    md = ref_model();

    gp_boon_state s;
    memset(&s, 0, sizeof s);
    s.qdd[3] = NAN;
    const gp_boon_grf g = {{0, 700}, {0, 0}, 0};
    gp_boon_joints jo;
    memset(&jo, 0x5a, sizeof jo);
    const gp_boon_joints before = jo;
    assert_int_equal(gp_boon_inverse_dynamics(&md, &s, &g, 20, NULL, &jo), GP_ENOTFINITE);
    assert_memory_equal(&jo, &before, sizeof jo);
    assert_int_equal(gp_boon_inverse_dynamics(NULL, &s, &g, 20, NULL, &jo), GP_EINVAL);

    /* pipeline: too few samples, a result bound for another n, NaN marker */
    enum { N = 20 };
    gp_vec2 v[N];
    for (int i = 0; i < N; i++)
        v[i] = (gp_vec2){0.01 * i, 0.0};
    gp_boon_trial tr = {N, 0.01, v, v, v, v, v, v, NULL, NULL};
    gp_boon_options opt = gp_boon_default_options();
    gp_boon_result res;
    static double store[40 * 40];
    assert_true(gp_boon_result_bytes(N) <= sizeof store);
    assert_int_equal(gp_boon_result_bind(&res, store, 10, N), GP_ESIZE);
    assert_int_equal(gp_boon_result_bind(&res, store, sizeof store, N), GP_OK);
    opt.savgol.half_window = 10; /* window 21 > 20 samples */
    assert_int_equal(gp_boon_run(&md, &tr, &opt, &res, NULL), GP_ESIZE);
    opt = gp_boon_default_options();
    opt.savgol.order = 1; /* no second derivative */
    assert_int_equal(gp_boon_run(&md, &tr, &opt, &res, NULL), GP_ERANGE);
    opt = gp_boon_default_options();
    tr.dt_s = 0.0;
    assert_int_equal(gp_boon_run(&md, &tr, &opt, &res, NULL), GP_ERANGE);
    tr.dt_s = 0.01;
    tr.n = N - 1;
    assert_int_equal(gp_boon_run(&md, &tr, &opt, &res, NULL), GP_ESIZE);
    tr.n = N;
    v[3].y = NAN;
    assert_int_equal(gp_boon_run(&md, &tr, &opt, &res, NULL), GP_ENOTFINITE);
    md.thigh.length_m = 0.0;
    assert_int_equal(gp_boon_run(&md, &tr, &opt, &res, &fe), GP_ERANGE);
    assert_string_equal(fe.field, "thigh_length");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matches_newton_euler),
        cmocka_unit_test(test_swing_and_parallel),
        cmocka_unit_test(test_table_a2_finite_differences),
        cmocka_unit_test(test_static_hanging),
        cmocka_unit_test(test_static_standing),
        cmocka_unit_test(test_segment_angle),
        cmocka_unit_test(test_pipeline),
        cmocka_unit_test(test_work_between),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
