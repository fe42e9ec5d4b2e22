/**
 * @file zhao.c
 * @brief Zhao et al. (2026) predictor: joint angles from leg length and
 *        cadence, then GRF and joint moments by inverse dynamics.
 *
 * Every equation is cited as (Zhao eq. N) where it is implemented; every
 * departure from the printed paper is marked DEPARTURE with the MODEL-NOTES
 * point it answers. The derivation is in docs/model.md.
 *
 * Structure: gp_zhao_state_at() builds the kinematic state at one instant
 * (joint angles, which feet are down, the hip's path); gp_zhao_dynamics()
 * turns one state into GRF per foot and joint moments with the planar
 * Newton-Euler layer (gp_body.h); gp_zhao_predict() samples a cycle.
 */
#include <math.h>
#include <string.h>

#include "gp_body.h"
#include "gp_zhao.h"

/* ---- Table 1 of Zhao et al. (2026): B_j [rad/m], phi_j [rad] ------------ */

typedef struct fourier_row {
    double b[4];   /* B_0 .. B_3 */
    double phi[4]; /* phi_1 .. phi_3 in [1..3]; [0] unused */
} fourier_row;

static const fourier_row zhao_hip = {
    {0.086, -0.316, -0.067, 0.026}, {0.0, -1.105, 1.433, 0.187}};

/* DEPARTURE (MODEL-NOTES 2): the printed knee row is half a cycle out of
 * phase with the hip row (taken literally the left knee peaks at ~20 % of the
 * cycle, in stance). Harmonic j is shifted by j*pi, i.e. half a cycle, which
 * gives a textbook left knee (swing peak near 70 %). The shift is applied
 * here, to the data, so every variant uses the same knee. */
static const fourier_row zhao_knee = {
    {0.468, 0.465, 0.311, -0.093},
    {0.0, 0.244 + 1.0 * GP_PI, -0.990 + 2.0 * GP_PI, 0.266 + 3.0 * GP_PI}};

/* Zhao eq. 1 (left) and eq. 2 (right, + j*pi per harmonic), with the
 * leg length multiplying every coefficient (MODEL-NOTES 1: B_j is in rad/m
 * and eq. 2 multiplies by l; eq. 1 misprints it). Exact derivatives. */
static gp_zhao_angle fourier_angle(const fourier_row *row, double l_m,
                                   double f_hz, int side, double t_s)
{
    gp_zhao_angle a = {row->b[0] * l_m, 0.0, 0.0};
    for (int j = 1; j <= 3; j++) {
        const double w = 2.0 * GP_PI * (double)j * f_hz;
        const double arg = w * t_s + row->phi[j] + (side ? (double)j * GP_PI : 0.0);
        const double bl = row->b[j] * l_m;
        a.value += bl * sin(arg);
        a.rate += bl * w * cos(arg);
        a.accel -= bl * w * w * sin(arg);
    }
    return a;
}

/* ---- names, defaults, validation --------------------------------------- */

static const char *const variant_names[GP_ZHAO_VARIANT_COUNT] = {
    [GP_ZHAO_PENDULUM] = "pendulum",
    [GP_ZHAO_LITERAL] = "literal",
    [GP_ZHAO_ROLLOVER] = "rollover",
};

/* What each variant does differently (docs/model.md, section 9). */
typedef struct variant_props {
    int lock_stance_knee;   /* a foot on the ground makes its leg one rod */
    int grf_towards_hip;    /* each foot's GRF points from its contact to the hip */
    int literal_split;      /* eq. 9 and corrected eq. 10 per foot */
    int eq16_stance_knee;   /* eq. 16 as printed for the stance knee */
    double rocker_per_stature; /* roll-over radius / stature; 0: contact at rod end */
} variant_props;

static const variant_props variant_table[GP_ZHAO_VARIANT_COUNT] = {
    [GP_ZHAO_PENDULUM] = {1, 1, 0, 0, 0.0},
    [GP_ZHAO_LITERAL] = {1, 0, 1, 1, 0.0},
    [GP_ZHAO_ROLLOVER] = {0, 1, 0, 0, GP_ZHAO_ROLLOVER_RADIUS_PER_STATURE},
};

const char *gp_zhao_variant_name(gp_zhao_variant v)
{
    if ((int)v < 0 || v >= GP_ZHAO_VARIANT_COUNT)
        return NULL;
    return variant_names[v];
}

gp_status gp_zhao_variant_from_name(const char *name, gp_zhao_variant *out)
{
    if (!name || !out)
        return GP_EINVAL;
    for (int v = 0; v < GP_ZHAO_VARIANT_COUNT; v++) {
        if (strcmp(name, variant_names[v]) == 0) {
            *out = (gp_zhao_variant)v;
            return GP_OK;
        }
    }
    return GP_EVARIANT;
}

static const char *const phase_names[4] = {
    "double_support_left_leading", "single_support_left",
    "double_support_right_leading", "single_support_right"};

const char *gp_gait_phase_name(gp_gait_phase p)
{
    if ((int)p < 0 || (int)p > 3)
        return NULL;
    return phase_names[p];
}

gp_zhao_options gp_zhao_options_default(void)
{
    gp_zhao_options o = {101, 0.12, GP_ZHAO_ROLLOVER};
    return o;
}

static gp_status check_field(const char *field, const char *unit, double v,
                             double lo, double hi, gp_field_error *err)
{
    gp_status st = GP_OK;
    if (!isfinite(v))
        st = GP_ENOTFINITE;
    else if (!(v >= lo && v <= hi))
        st = GP_ERANGE;
    if (st != GP_OK && err) {
        err->field = field;
        err->unit = unit;
        err->min = lo;
        err->max = hi;
        err->value = v;
    }
    return st;
}

gp_status gp_zhao_validate(const gp_zhao_input *in, const gp_zhao_options *opt,
                           gp_field_error *err)
{
    if (!in || !opt)
        return GP_EINVAL;
    gp_status st;
    if ((st = check_field("leg_length", "m", in->leg_length_m, GP_ZHAO_LEG_LENGTH_MIN_M,
                          GP_ZHAO_LEG_LENGTH_MAX_M, err)) != GP_OK)
        return st;
    if ((st = check_field("body_mass", "kg", in->body_mass_kg, GP_ZHAO_BODY_MASS_MIN_KG,
                          GP_ZHAO_BODY_MASS_MAX_KG, err)) != GP_OK)
        return st;
    if ((st = check_field("cadence", "strides/s", in->cadence_strides_per_s,
                          GP_ZHAO_CADENCE_MIN_STRIDES_PER_S,
                          GP_ZHAO_CADENCE_MAX_STRIDES_PER_S, err)) != GP_OK)
        return st;
    if (opt->samples < GP_ZHAO_SAMPLES_MIN || opt->samples > GP_ZHAO_SAMPLES_MAX) {
        if (err) {
            err->field = "samples";
            err->unit = "count";
            err->min = GP_ZHAO_SAMPLES_MIN;
            err->max = GP_ZHAO_SAMPLES_MAX;
            err->value = (double)opt->samples;
        }
        return GP_ESIZE;
    }
    if ((st = check_field("double_support_fraction", "fraction",
                          opt->double_support_fraction, GP_ZHAO_DOUBLE_SUPPORT_MIN,
                          GP_ZHAO_DOUBLE_SUPPORT_MAX, err)) != GP_OK)
        return st;
    if ((int)opt->variant < 0 || opt->variant >= GP_ZHAO_VARIANT_COUNT) {
        if (err) {
            err->field = "variant";
            err->unit = "name";
            err->min = 0;
            err->max = GP_ZHAO_VARIANT_COUNT - 1;
            err->value = (double)opt->variant;
        }
        return GP_EVARIANT;
    }
    return GP_OK;
}

/* ---- body -------------------------------------------------------------- */

/* DEPARTURE (MODEL-NOTES 4): segment masses and geometry follow Winter
 * (2009) Table 4.1 and Fig. 4.1 instead of GB/T 17245-2004 (not available to
 * cite). Masses include the feet (thigh 0.100 M + foot-and-leg 0.061 M =
 * total leg 0.161 M; HAT 0.678 M), so 2 legs + HAT = M exactly and standing
 * still gives GRF_y = M g. The measured leg length is taken as the hip-joint
 * to malleolus length = thigh + leg = (0.245 + 0.246) H, which fixes the
 * stature H; the stance rod reaches the floor: hip height 0.530 H. */
static const double winter_height_thigh = 0.245, winter_height_leg = 0.246,
                    winter_height_ankle = 0.039, winter_height_hip = 0.530;

gp_status gp_zhao_body_from_input(const gp_zhao_input *in, gp_zhao_body *out)
{
    if (!in || !out)
        return GP_EINVAL;
    if (!isfinite(in->leg_length_m) || !isfinite(in->body_mass_kg))
        return GP_ENOTFINITE;
    if (!(in->leg_length_m > 0.0) || !(in->body_mass_kg > 0.0))
        return GP_ERANGE;
    const double m = in->body_mass_kg;
    const double h = in->leg_length_m / (winter_height_thigh + winter_height_leg);
    gp_segment thigh, leg;
    gp_status st = gp_segment_winter(GP_WINTER_THIGH, m, winter_height_thigh * h, &thigh);
    if (st == GP_OK)
        st = gp_segment_winter(GP_WINTER_FOOT_AND_LEG, m, winter_height_leg * h, &leg);
    if (st != GP_OK)
        return st;
    gp_zhao_body b;
    b.height_m = h;
    b.rod_length_m = winter_height_hip * h;
    b.thigh_length_m = thigh.length_m;
    b.thigh_mass_kg = thigh.mass_kg;
    b.thigh_com_m = thigh.com_m;
    b.thigh_inertia_kg_m2 = thigh.inertia_kg_m2;
    /* the shank link runs knee -> floor; its mass, COM and inertia are the
     * foot-and-leg segment's (COM measured from the knee). */
    b.shank_length_m = (winter_height_leg + winter_height_ankle) * h;
    b.shank_mass_kg = leg.mass_kg;
    b.shank_com_m = leg.com_m;
    b.shank_inertia_kg_m2 = leg.inertia_kg_m2;
    b.hat_mass_kg = m - 2.0 * (thigh.mass_kg + leg.mass_kg);
    *out = b;
    return GP_OK;
}

gp_status gp_zhao_joint_angles(const gp_zhao_input *in, int side, double t_s,
                               gp_zhao_angle *hip, gp_zhao_angle *knee)
{
    if (!in || !hip || !knee || (side != 0 && side != 1))
        return GP_EINVAL;
    if (!isfinite(t_s) || !isfinite(in->leg_length_m) || !isfinite(in->cadence_strides_per_s))
        return GP_ENOTFINITE;
    *hip = fourier_angle(&zhao_hip, in->leg_length_m, in->cadence_strides_per_s, side, t_s);
    *knee = fourier_angle(&zhao_knee, in->leg_length_m, in->cadence_strides_per_s, side, t_s);
    return GP_OK;
}

/* ---- the kinematic state ---------------------------------------------- */

/* A leg's role at fraction u of its own cycle (u = 0 at its heel strike).
 * Phases (Zhao Fig. 1, section 2.7): double support 0..d (leading), single
 * stance d..0.5, double support 0.5..0.5+d (trailing), swing to 1. */
typedef enum leg_role { ROLE_LEADING, ROLE_STANCE, ROLE_TRAILING, ROLE_SWING } leg_role;

/* Boundary samples belong to the later phase whatever the rounding of
 * u (so sample k of the right side is exactly sample k+n/2 of the left). */
static const double phase_nudge = 1e-12;

static leg_role role_of(double u, double d)
{
    if (u < d) return ROLE_LEADING;
    if (u < 0.5) return ROLE_STANCE;
    if (u < 0.5 + d) return ROLE_TRAILING;
    return ROLE_SWING;
}

/* Fraction of the cycle at x cycles, nudged so that a time that should
 * fall on a phase boundary (e.g. t = T, where t f may round to 1 - 1 ulp)
 * lands in the later phase. Used for phase decisions only; the angles are
 * evaluated at the exact time. */
static double cycle_fraction(double x)
{
    double u = x + phase_nudge;
    u -= floor(u);
    return u >= 1.0 ? 0.0 : u;
}

/* Quintic smoothstep s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its first
 * two derivatives: zero velocity and acceleration at both ends, so blending
 * the two legs' hip placements through double support joins C^2. */
static void smoothstep5(double tau, double *s, double *ds, double *dds)
{
    const double t2 = tau * tau, t3 = t2 * tau;
    *s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    *ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2);
    *dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2);
}

/* Hip relative to where the stance limb meets the floor, for a limb whose
 * thigh axis stands at angle phi from the vertical. Rod (R = 0): a rigid rod
 * of length L, x = -L sin phi, y = L cos phi. Rocker (R > 0): the limb rolls
 * without slipping on a circular arc of radius R centred on the thigh axis
 * L - R from the hip, so x = -R (phi - phi_0) - (L - R) sin phi,
 * y = R + (L - R) cos phi (phi_0, the angle at first contact, only shifts
 * x). Exact derivatives (MODEL-NOTES 5: d/dt of y is -(L - R) sin(phi) phi'). */
static void rod_hip(double L, double R, const gp_zhao_angle *a, double p[2], double v[2],
                    double acc[2])
{
    const double s = sin(a->value), c = cos(a->value), w = a->rate, al = a->accel;
    const double Le = L - R;
    p[0] = -R * a->value - Le * s;
    p[1] = R + Le * c;
    v[0] = -R * w - Le * c * w;
    v[1] = -Le * s * w;
    acc[0] = -R * al - Le * (c * al - s * w * w);
    acc[1] = -Le * (s * al + c * w * w);
}

/* The state at t_s, for validated inputs (cannot fail). */
static void state_compute(const gp_zhao_input *in, const gp_zhao_body *bodyp, double d,
                          double rocker_m, double t_s, gp_zhao_state *out)
{
    const double f = in->cadence_strides_per_s, T = 1.0 / f;
    const double L = bodyp->rod_length_m;
    gp_zhao_state s;
    memset(&s, 0, sizeof s);
    const double c = cycle_fraction(t_s * f);
    double u[2];
    u[0] = c;
    u[1] = cycle_fraction(c + 0.5 - phase_nudge);
    leg_role role[2];
    for (int i = 0; i < 2; i++) {
        gp_zhao_joint_angles(in, i, t_s, &s.hip[i], &s.knee[i]);
        role[i] = role_of(u[i], d);
        s.stance[i] = role[i] != ROLE_SWING;
    }

    int lead = -1;
    for (int i = 0; i < 2; i++)
        if (role[i] == ROLE_LEADING)
            lead = i;
    double hp[2], hv[2], ha[2];
    if (lead < 0) {
        /* Single support: the hip is placed by the stance rod at the stance
         * hip's flexion angle (the literal reading, MODEL-NOTES 8). x is
         * measured from the stance foot. */
        const int k = s.stance[0] ? 0 : 1;
        rod_hip(L, rocker_m, &s.hip[k], hp, hv, ha);
        s.load_share[k] = 1.0;
        s.leading = -1;
    } else {
        /* Double support. DEPARTURE (MODEL-NOTES 8, phase hand-over): the
         * paper's two-rod chain cannot close with both angles prescribed;
         * the hip moves from the trailing rod's placement to the leading
         * rod's with a quintic blend s(tau), tau = u_lead / d, continuous in
         * position, velocity and acceleration at both ends. x from the
         * trailing foot; the leading foot lands where its rod reaches the
         * floor at its heel strike. Load moves linearly (Zhao section 2.5). */
        const int a = lead, b = 1 - lead;
        const double tau = u[a] / d;
        const double tau_c = tau > 1.0 ? 1.0 : tau;
        const double t_hs = t_s - u[a] * T; /* leading heel strike */
        gp_zhao_angle ha_hs, kn;
        gp_zhao_angle hb_hs;
        gp_zhao_joint_angles(in, a, t_hs, &ha_hs, &kn);
        gp_zhao_joint_angles(in, b, t_hs, &hb_hs, &kn);
        double pa[2], va[2], aa[2], pb[2], vb[2], ab[2];
        rod_hip(L, rocker_m, &s.hip[a], pa, va, aa);
        rod_hip(L, rocker_m, &s.hip[b], pb, vb, ab);
        /* leading foot's x relative to the trailing foot */
        double p_hs_a[2], p_hs_b[2], unused_v[2], unused_a[2];
        rod_hip(L, rocker_m, &ha_hs, p_hs_a, unused_v, unused_a);
        rod_hip(L, rocker_m, &hb_hs, p_hs_b, unused_v, unused_a);
        const double step = p_hs_b[0] - p_hs_a[0];
        double D[2] = {step + pa[0] - pb[0], pa[1] - pb[1]};
        double Dv[2] = {va[0] - vb[0], va[1] - vb[1]};
        double Da[2] = {aa[0] - ab[0], aa[1] - ab[1]};
        double w, dw, ddw;
        smoothstep5(tau_c, &w, &dw, &ddw);
        const double tds = d * T;
        dw /= tds;
        ddw /= tds * tds;
        for (int k = 0; k < 2; k++) {
            hp[k] = pb[k] + w * D[k];
            hv[k] = vb[k] + dw * D[k] + w * Dv[k];
            ha[k] = ab[k] + ddw * D[k] + 2.0 * dw * Dv[k] + w * Da[k];
        }
        s.load_share[a] = tau_c;
        s.load_share[b] = 1.0 - tau_c;
        s.leading = a;
    }
    for (int k = 0; k < 2; k++) {
        s.hip_pos_m[k] = hp[k];
        s.hip_vel_m_s[k] = hv[k];
        s.hip_acc_m_s2[k] = ha[k];
    }
    *out = s;
}

gp_status gp_zhao_state_at(const gp_zhao_input *in, const gp_zhao_options *opt,
                           double t_s, gp_zhao_state *out)
{
    if (!in || !opt || !out)
        return GP_EINVAL;
    gp_status st = gp_zhao_validate(in, opt, NULL);
    if (st != GP_OK)
        return st;
    if (!isfinite(t_s))
        return GP_ENOTFINITE;
    gp_zhao_body body;
    if ((st = gp_zhao_body_from_input(in, &body)) != GP_OK)
        return st;
    state_compute(in, &body, opt->double_support_fraction,
                  variant_table[opt->variant].rocker_per_stature * body.height_m, t_s, out);
    return GP_OK;
}

/* ---- dynamics ---------------------------------------------------------- */

typedef struct leg_kin {
    gp_angle thigh, shank;
    gp_point hip, knee, foot; /* joint / end points */
    gp_segment thigh_seg, shank_seg;
} leg_kin;

static gp_angle angle_of(const gp_zhao_angle *a)
{
    gp_angle r = {a->value, a->rate, a->accel};
    return r;
}

/* Segment angles of one leg. Thigh: theta = hip flexion (upright pelvis,
 * Zhao section 2.6: theta_hip = phi_hip). Shank: theta = hip - knee
 * flexion (Zhao section 2.6: theta_knee = theta_hip - phi_knee), except on
 * the ground, where thigh and shank form one rigid rod (Zhao section 2.3:
 * "the standing leg is simplified as a rigid rod") unless the variant lets
 * the stance knee bend (rollover). */
static void leg_kinematics(const gp_zhao_body *b, const gp_zhao_state *st, int i,
                           int lock_stance_knee, const gp_point *hip, leg_kin *k)
{
    k->thigh = angle_of(&st->hip[i]);
    if (st->stance[i] && lock_stance_knee) {
        k->shank = k->thigh;
    } else {
        k->shank.theta_rad = st->hip[i].value - st->knee[i].value;
        k->shank.omega_rad_s = st->hip[i].rate - st->knee[i].rate;
        k->shank.alpha_rad_s2 = st->hip[i].accel - st->knee[i].accel;
    }
    k->thigh_seg.mass_kg = b->thigh_mass_kg;
    k->thigh_seg.length_m = b->thigh_length_m;
    k->thigh_seg.com_m = b->thigh_com_m;
    k->thigh_seg.inertia_kg_m2 = b->thigh_inertia_kg_m2;
    k->shank_seg.mass_kg = b->shank_mass_kg;
    k->shank_seg.length_m = b->shank_length_m;
    k->shank_seg.com_m = b->shank_com_m;
    k->shank_seg.inertia_kg_m2 = b->shank_inertia_kg_m2;
    k->hip = *hip;
    k->knee = gp_point_on_segment(hip, &k->thigh, b->thigh_length_m);
    k->foot = gp_point_on_segment(&k->knee, &k->shank, b->shank_length_m);
}

/* sum over a leg's segments of m * a (x, y) */
static void leg_momentum_rate(const leg_kin *k, double out[2], double acc[2][2])
{
    const gp_point ct = gp_point_on_segment(&k->hip, &k->thigh, k->thigh_seg.com_m);
    const gp_point cs = gp_point_on_segment(&k->knee, &k->shank, k->shank_seg.com_m);
    out[0] = k->thigh_seg.mass_kg * ct.acc_m_s2.x + k->shank_seg.mass_kg * cs.acc_m_s2.x;
    out[1] = k->thigh_seg.mass_kg * ct.acc_m_s2.y + k->shank_seg.mass_kg * cs.acc_m_s2.y;
    acc[0][0] = ct.acc_m_s2.x;
    acc[0][1] = ct.acc_m_s2.y;
    acc[1][0] = cs.acc_m_s2.x;
    acc[1][1] = cs.acc_m_s2.y;
}

gp_status gp_zhao_dynamics(const gp_zhao_body *b, gp_zhao_variant variant,
                           const gp_zhao_state *st, gp_zhao_sample *out)
{
    if (!b || !st || !out)
        return GP_EINVAL;
    if ((int)variant < 0 || variant >= GP_ZHAO_VARIANT_COUNT)
        return GP_EVARIANT;
    const variant_props *vp = &variant_table[variant];
    const double g = GP_GRAVITY_M_S2;
    const double m_leg = b->thigh_mass_kg + b->shank_mass_kg;
    const double m_tot = b->hat_mass_kg + 2.0 * m_leg;
    gp_zhao_sample o;
    memset(&o, 0, sizeof o);

    gp_point hip = {{st->hip_pos_m[0], st->hip_pos_m[1]},
                    {st->hip_vel_m_s[0], st->hip_vel_m_s[1]},
                    {st->hip_acc_m_s2[0], st->hip_acc_m_s2[1]}};
    leg_kin leg[2];
    double mom[2][2], acc[2][2][2];
    for (int i = 0; i < 2; i++) {
        leg_kinematics(b, st, i, vp->lock_stance_knee, &hip, &leg[i]);
        leg_momentum_rate(&leg[i], mom[i], acc[i]);
    }
    /* Where each foot's force acts. Rod variants: at the rod's end. Rollover:
     * the stance limb rolls on a circular arc of radius R = 0.17 H whose
     * centre lies on the thigh's axis L - R from the hip (so that, upright,
     * it touches the floor where the rod would); the centre of pressure is
     * on the floor under that centre: (L - R) sin(phi) ahead of the hip. */
    gp_vec2 contact[2];
    for (int i = 0; i < 2; i++) {
        if (vp->rocker_per_stature > 0.0) {
            const double R = vp->rocker_per_stature * b->height_m;
            contact[i].x = hip.pos_m.x + (b->rod_length_m - R) * sin(st->hip[i].value);
            contact[i].y = 0.0;
        } else {
            contact[i] = leg[i].foot.pos_m;
        }
    }
    /* Whole-body Newton equations (Zhao eq. 5-8, all bodies, feet
     * included): GRF = sum m (a + g) over the HAT point mass at the hip and
     * the four leg segments. */
    double newton[2];
    newton[0] = b->hat_mass_kg * hip.acc_m_s2.x + mom[0][0] + mom[1][0];
    newton[1] = b->hat_mass_kg * hip.acc_m_s2.y + mom[0][1] + mom[1][1] + m_tot * g;

    double fx[2] = {0.0, 0.0}, fy[2] = {0.0, 0.0};
    const double *w = st->load_share;
    const int dbl = st->stance[0] && st->stance[1];
    if (vp->grf_towards_hip) {
        /* DEPARTURE (MODEL-NOTES 6 and 8), the default. Vertical: each foot
         * carries its linear load share of the whole-body vertical force
         * (Zhao section 2.5's linear transfer, applied to the total so the
         * per-foot force is continuous at heel strike and toe-off).
         * Horizontal: each foot's GRF points from its contact towards the
         * hip (the inverted-pendulum observation), F_x = F_y (x_h - x_c) /
         * (y_h - y_c) = -F_y tan(phi_rod). The body's horizontal
         * acceleration then follows from Newton: the HAT's horizontal
         * acceleration is the one for which sum m a_x = sum F_x. */
        for (int i = 0; i < 2; i++) {
            if (!st->stance[i])
                continue;
            fy[i] = w[i] * newton[1];
            if (vp->rocker_per_stature > 0.0)
                fx[i] = fy[i] * (hip.pos_m.x - contact[i].x) / (hip.pos_m.y - contact[i].y);
            else
                fx[i] = -fy[i] * tan(st->hip[i].value);
        }
        const double fx_tot = fx[0] + fx[1];
        /* horizontal momentum rate of the legs relative to the hip */
        const double rel = mom[0][0] + mom[1][0] - 2.0 * m_leg * hip.acc_m_s2.x;
        hip.acc_m_s2.x = (fx_tot - rel) / m_tot;
        for (int i = 0; i < 2; i++) {
            leg_kinematics(b, st, i, vp->lock_stance_knee, &hip, &leg[i]);
            leg_momentum_rate(&leg[i], mom[i], acc[i]);
        }
        newton[0] = b->hat_mass_kg * hip.acc_m_s2.x + mom[0][0] + mom[1][0];
    } else if (vp->literal_split && dbl) {
        /* Literal: Zhao eq. 9 for the vertical force of each foot (trunk
         * inertia split half and half, weight moved linearly); eq. 10
         * DEPARTURE (MODEL-NOTES 6): as printed its two forces do not add
         * up to eq. 8; the legs' terms are taken without the ramp factor
         * so trail + lead = eq. 8 exactly. The trunk term keeps eq. 10's
         * (1 -/+ s) m xc''/2. */
        const int a = st->leading, c = 1 - a;
        const double sh = w[a];
        const double m = b->hat_mass_kg;
        fy[c] = m_tot * g * (1.0 - sh) + m * hip.acc_m_s2.y / 2.0 + mom[c][1];  /* eq. 9 */
        fy[a] = m_tot * g * sh + m * hip.acc_m_s2.y / 2.0 + mom[a][1];          /* eq. 9 */
        fx[c] = (1.0 - sh) * m * hip.acc_m_s2.x / 2.0 + mom[c][0];              /* eq. 10 */
        fx[a] = (1.0 + sh) * m * hip.acc_m_s2.x / 2.0 + mom[a][0];              /* eq. 10 */
    } else {
        /* Literal single support: the stance foot takes it all (eq. 5-6). */
        const int k = st->stance[0] ? 0 : 1;
        fy[k] = newton[1];
        fx[k] = newton[0];
    }

    /* Joint moments by Newton-Euler from the foot up each leg (the
     * independent counterpart of Zhao eq. 11-15; tests check they agree
     * with the Lagrangian). First with no couple at the ground. */
    double m_hip0[2], m_knee0[2];
    for (int i = 0; i < 2; i++) {
        gp_load foot = {{fx[i], fy[i]}, 0.0, contact[i]};
        gp_load on_shank = gp_newton_euler(&leg[i].shank_seg, &leg[i].knee, &leg[i].shank, &foot);
        gp_load on_thigh_distal = {{-on_shank.force_N.x, -on_shank.force_N.y},
                                   -on_shank.moment_Nm, leg[i].knee.pos_m};
        gp_load on_thigh = gp_newton_euler(&leg[i].thigh_seg, &leg[i].hip, &leg[i].thigh,
                                           &on_thigh_distal);
        m_knee0[i] = on_shank.moment_Nm;
        m_hip0[i] = on_thigh.moment_Nm;
    }
    /* The HAT is a point mass at the hip (Zhao Fig. 2): the moments the two
     * hips apply to it sum to zero. A couple C_i from the ground under foot
     * i lowers every joint moment of that leg by C_i, so sum C_i = sum of
     * the hip moments without couples. In single support that fixes the
     * ankle moment (Zhao eq. 14); in double support the split is a
     * modelling choice: C_i in proportion to the foot's load share
     * (docs/model.md, eq. 15). */
    const double K = m_hip0[0] + m_hip0[1];
    for (int i = 0; i < 2; i++) {
        const double C = st->stance[i] ? w[i] * K : 0.0;
        /* the ankle: the moment the (massless) foot applies to the shank at
         * its end, from the ground force at the contact and the couple */
        const gp_vec2 arm = {contact[i].x - leg[i].foot.pos_m.x, contact[i].y - leg[i].foot.pos_m.y};
        const gp_vec2 force = {fx[i], fy[i]};
        const double m_hip = m_hip0[i] - C, m_ank = C + gp_cross(arm, force);
        double m_knee = m_knee0[i] - C;
        if (vp->eq16_stance_knee && st->stance[i]) {
            /* Zhao eq. 16 as printed (MODEL-NOTES 7: it weights the ankle by
             * l3/l1 and the hip by l2/l1, the reverse of interpolating along
             * the rod at the knee; kept verbatim in the literal variant). */
            m_knee = m_ank * b->shank_length_m / b->rod_length_m
                     + m_hip * b->thigh_length_m / b->rod_length_m;
        }
        /* Clinical signs (gp_zhao.h): the moments above act on the distal
         * segment, counter-clockwise positive with x forward. Hip extensor
         * turns the thigh clockwise; knee extensor turns the shank counter-
         * clockwise; plantarflexor turns the shank counter-clockwise. */
        o.hip_extensor_Nm[i] = -m_hip;
        o.knee_extensor_Nm[i] = m_knee;
        o.ankle_plantarflexor_Nm[i] = m_ank;
        o.grf_vertical_N[i] = fy[i];
        o.grf_anterior_N[i] = fx[i];
    }
    o.newton_x_N = newton[0];
    o.newton_y_N = newton[1];
    o.body_acc_m_s2[0][0] = hip.acc_m_s2.x;
    o.body_acc_m_s2[0][1] = hip.acc_m_s2.y;
    for (int i = 0; i < 2; i++) {
        for (int sgm = 0; sgm < 2; sgm++)
            for (int k = 0; k < 2; k++)
                o.body_acc_m_s2[1 + 2 * i + sgm][k] = acc[i][sgm][k];
        const gp_angle *sa[2] = {&leg[i].thigh, &leg[i].shank};
        for (int sgm = 0; sgm < 2; sgm++) {
            o.segment_angle[2 * i + sgm][0] = sa[sgm]->theta_rad;
            o.segment_angle[2 * i + sgm][1] = sa[sgm]->omega_rad_s;
            o.segment_angle[2 * i + sgm][2] = sa[sgm]->alpha_rad_s2;
        }
        o.contact_from_hip_m[i][0] = contact[i].x - hip.pos_m.x;
        o.contact_from_hip_m[i][1] = contact[i].y - hip.pos_m.y;
    }
    *out = o;
    return GP_OK;
}

/* ---- a whole cycle ----------------------------------------------------- */

size_t gp_zhao_result_bytes(size_t samples)
{
    const size_t doubles = 2 + 2 * GP_ZHAO_SIDE_SERIES + 2;
    return samples * (doubles * sizeof(double) + sizeof(unsigned char));
}

gp_status gp_zhao_result_bind(gp_zhao_result *res, void *storage, size_t bytes,
                              size_t samples)
{
    if (!res || !storage)
        return GP_EINVAL;
    if (samples == 0 || samples > GP_ZHAO_SAMPLES_MAX || bytes < gp_zhao_result_bytes(samples))
        return GP_ESIZE;
    double *p = storage;
    gp_zhao_result r;
    memset(&r, 0, sizeof r);
    r.samples = samples;
    r.cycle_fraction = p; p += samples;
    r.time_s = p; p += samples;
    gp_zhao_side *sides[2] = {&r.left, &r.right};
    for (int i = 0; i < 2; i++) {
        gp_zhao_side *sd = sides[i];
        sd->hip_flexion_rad = p; p += samples;
        sd->knee_flexion_rad = p; p += samples;
        sd->hip_extensor_moment_Nm = p; p += samples;
        sd->knee_extensor_moment_Nm = p; p += samples;
        sd->ankle_plantarflexor_moment_Nm = p; p += samples;
        sd->grf_vertical_N = p; p += samples;
        sd->grf_anterior_N = p; p += samples;
    }
    r.grf_total_vertical_N = p; p += samples;
    r.grf_total_anterior_N = p; p += samples;
    r.phase = (unsigned char *)p;
    *res = r;
    return GP_OK;
}

static gp_gait_phase phase_of(const gp_zhao_state *s)
{
    if (s->stance[0] && s->stance[1])
        return s->leading == 0 ? GP_PHASE_DOUBLE_SUPPORT_LEFT_LEADING
                               : GP_PHASE_DOUBLE_SUPPORT_RIGHT_LEADING;
    return s->stance[0] ? GP_PHASE_SINGLE_SUPPORT_LEFT : GP_PHASE_SINGLE_SUPPORT_RIGHT;
}

gp_status gp_zhao_predict(const gp_zhao_input *in, const gp_zhao_options *opt,
                          gp_zhao_result *res, gp_field_error *err)
{
    if (!in || !opt || !res)
        return GP_EINVAL;
    gp_status st = gp_zhao_validate(in, opt, err);
    if (st != GP_OK)
        return st;
    if (res->samples != opt->samples || !res->cycle_fraction || !res->phase)
        return GP_ESIZE;
    gp_zhao_body body;
    if ((st = gp_zhao_body_from_input(in, &body)) != GP_OK)
        return st;
    const size_t n = opt->samples;
    const double T = 1.0 / in->cadence_strides_per_s;
    const double rocker_m = variant_table[opt->variant].rocker_per_stature * body.height_m;
    double sum_fy = 0.0, sum_fx = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double c = (double)i / (double)(n - 1);
        const double t = c * T;
        gp_zhao_state s;
        gp_zhao_sample o;
        /* cannot fail: inputs validated above */
        state_compute(in, &body, opt->double_support_fraction, rocker_m, t, &s);
        gp_zhao_dynamics(&body, opt->variant, &s, &o);
        res->cycle_fraction[i] = c;
        res->time_s[i] = t;
        res->phase[i] = (unsigned char)phase_of(&s);
        gp_zhao_side *sides[2] = {&res->left, &res->right};
        for (int k = 0; k < 2; k++) {
            gp_zhao_side *sd = sides[k];
            sd->hip_flexion_rad[i] = s.hip[k].value;
            sd->knee_flexion_rad[i] = s.knee[k].value;
            sd->hip_extensor_moment_Nm[i] = o.hip_extensor_Nm[k];
            sd->knee_extensor_moment_Nm[i] = o.knee_extensor_Nm[k];
            sd->ankle_plantarflexor_moment_Nm[i] = o.ankle_plantarflexor_Nm[k];
            sd->grf_vertical_N[i] = o.grf_vertical_N[k];
            sd->grf_anterior_N[i] = o.grf_anterior_N[k];
        }
        res->grf_total_vertical_N[i] = o.grf_vertical_N[0] + o.grf_vertical_N[1];
        res->grf_total_anterior_N[i] = o.grf_anterior_N[0] + o.grf_anterior_N[1];
        if (i + 1 < n) {
            sum_fy += res->grf_total_vertical_N[i];
            sum_fx += res->grf_total_anterior_N[i];
        }
    }
    const double d = opt->double_support_fraction;
    res->events.left_heel_strike = 0.0;
    res->events.right_toe_off = d;
    res->events.right_heel_strike = 0.5;
    res->events.left_toe_off = 0.5 + d;
    res->cycle_period_s = T;
    res->mean_grf_vertical_N = sum_fy / (double)(n - 1);
    res->mean_grf_anterior_N = sum_fx / (double)(n - 1);
    return GP_OK;
}
