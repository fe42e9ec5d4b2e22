/**
 * @file gp_zhao.h
 * @brief The Zhao et al. (2026) gait predictor: leg length, body mass and
 *        cadence in; sagittal joint angles, joint moments and ground
 *        reaction forces over one gait cycle out.
 *
 * Zhao H, Wei G, Xie J, et al. A predictive model of joint dynamics and
 * ground reaction force using only leg length, body mass, and walking
 * cadence. PLoS One 2026;21(1):e0338041. Derivation: docs/model.md.
 *
 * Units: SI inside and in every field of this header (m, kg, s, rad, N,
 * N*m, strides/s). Clinical units are derived in gp_units.h.
 *
 * Sign conventions of the outputs (the clinical ones, so predictions lay
 * over lab data without flips): joint angles flexion positive (the hip
 * angle is the thigh's angle from the vertical: the model's pelvis is
 * upright); internal (net muscle) joint moments with hip extensor, knee
 * extensor and ankle plantarflexor positive; GRF vertical positive up,
 * anterior-posterior positive forward (propulsive).
 *
 * The gait cycle starts at left heel strike. Memory: the caller owns every
 * buffer; gp_zhao_predict allocates nothing and is thread-safe.
 */
#ifndef GP_ZHAO_H
#define GP_ZHAO_H

#include <stddef.h>

#include "gp_error.h"
#include "gp_gait.h"

/** Version of the model's numerics; part of every cache key. */
#define GP_ZHAO_MODEL_NAME "zhao2026"
#define GP_ZHAO_MODEL_VERSION "1.0.0"

/** Model variants (docs/model.md, "Variants"). */
typedef enum gp_zhao_variant {
    /** GRF of each foot along its contact-to-hip line (inverted pendulum),
     *  load moved continuously between the feet; stance leg a rigid rod. */
    GP_ZHAO_PENDULUM = 0,
    /** The printed paper as closely as physics allows. */
    GP_ZHAO_LITERAL = 1,
    /** The default. Pendulum with the stance limb rolling on its
     *  knee-ankle-foot roll-over shape (Hansen & Meier 2010): the hip rides
     *  on the arc, the GRF acts at the centre of pressure under it and
     *  points at the hip, the stance knee bends. */
    GP_ZHAO_ROLLOVER = 2,
    GP_ZHAO_VARIANT_COUNT
} gp_zhao_variant;

/** Radius of the knee-ankle-foot roll-over shape / stature: Hansen AH,
 *  Meier MR, Clin Biomech 2010;25:248-255 (about 17 % in children and
 *  adults alike). */
#define GP_ZHAO_ROLLOVER_RADIUS_PER_STATURE 0.17

/** Name of a variant ("pendulum", "literal", "rollover"), or NULL. */
const char *gp_zhao_variant_name(gp_zhao_variant v);
/** Variant from its name; writes *out only on success (else GP_EVARIANT). */
gp_status gp_zhao_variant_from_name(const char *name, gp_zhao_variant *out);

/** The inputs and the result are the common gait types (gp_gait.h). */
typedef gp_gait_input gp_zhao_input;

typedef struct gp_zhao_options {
    size_t samples;                  /**< points over 0..100 % inclusive */
    double double_support_fraction;  /**< each double-support phase / cycle */
    gp_zhao_variant variant;
} gp_zhao_options;

/** Defaults: 101 samples, 0.12 double support (the paper), rollover. */
gp_zhao_options gp_zhao_options_default(void);

/** Accepted ranges (inclusive): the common ones (gp_gait.h), and the
 *  model's own double-support fraction. */
#define GP_ZHAO_LEG_LENGTH_MIN_M GP_GAIT_LEG_LENGTH_MIN_M
#define GP_ZHAO_LEG_LENGTH_MAX_M GP_GAIT_LEG_LENGTH_MAX_M
#define GP_ZHAO_BODY_MASS_MIN_KG GP_GAIT_BODY_MASS_MIN_KG
#define GP_ZHAO_BODY_MASS_MAX_KG GP_GAIT_BODY_MASS_MAX_KG
#define GP_ZHAO_CADENCE_MIN_STRIDES_PER_S GP_GAIT_CADENCE_MIN_STRIDES_PER_S
#define GP_ZHAO_CADENCE_MAX_STRIDES_PER_S GP_GAIT_CADENCE_MAX_STRIDES_PER_S
#define GP_ZHAO_SAMPLES_MIN GP_GAIT_SAMPLES_MIN
#define GP_ZHAO_SAMPLES_MAX GP_GAIT_SAMPLES_MAX
#define GP_ZHAO_DOUBLE_SUPPORT_MIN 0.04
#define GP_ZHAO_DOUBLE_SUPPORT_MAX 0.20

/**
 * Check inputs and options. On failure fills *err (if non-NULL) with the
 * canonical field name, SI unit, accepted range and rejected value.
 */
gp_status gp_zhao_validate(const gp_zhao_input *in, const gp_zhao_options *opt,
                           gp_field_error *err);

typedef gp_gait_side gp_zhao_side;
typedef gp_gait_result gp_zhao_result;

/** Number of series the model predicts per side (gp_gait.h order; it has
 *  no ankle angle: MODEL-NOTES 3). */
#define GP_ZHAO_SIDE_SERIES 7

/**
 * Predict one gait cycle. `res` must be bound for opt->samples samples.
 * Validates first; on any failure nothing in *res is written and *err (if
 * non-NULL) names the field. Allocates nothing; thread-safe.
 */
gp_status gp_zhao_predict(const gp_zhao_input *in, const gp_zhao_options *opt,
                          gp_zhao_result *res, gp_field_error *err);

/* ---- Lower-level access, for tests and for models built on this one ---- */

/** Segment parameters the model derives from the inputs (docs/model.md). */
typedef struct gp_zhao_body {
    double height_m;        /**< stature implied by the leg length */
    double rod_length_m;    /**< hip joint to floor, knee straight */
    double hat_mass_kg;     /**< head-arms-trunk, a point mass at the hip */
    double thigh_length_m;
    double thigh_mass_kg, thigh_com_m, thigh_inertia_kg_m2;
    double shank_length_m;  /**< knee to floor (leg plus ankle height) */
    double shank_mass_kg, shank_com_m, shank_inertia_kg_m2; /**< leg + foot */
} gp_zhao_body;

/** Body of a subject; writes *out only on success. */
gp_status gp_zhao_body_from_input(const gp_zhao_input *in, gp_zhao_body *out);

/** Angle and its first two time derivatives [rad, rad/s, rad/s^2]. */
typedef struct gp_zhao_angle {
    double value, rate, accel;
} gp_zhao_angle;

/**
 * The empirical joint-angle model (paper eq. 1-2, Table 1) at time t_s for
 * one side (0 = left, 1 = right): hip and knee flexion with exact analytic
 * derivatives. Writes only on success.
 */
gp_status gp_zhao_joint_angles(const gp_zhao_input *in, int side, double t_s,
                               gp_zhao_angle *hip, gp_zhao_angle *knee);

/** The state of the whole model at one instant (what dynamics consumes). */
typedef struct gp_zhao_state {
    gp_zhao_angle hip[2], knee[2];  /**< joint angles per side (0 left) */
    int stance[2];                  /**< 1 if that foot is on the ground */
    double load_share[2];           /**< fraction of vertical load per foot */
    int leading;                    /**< in double support, the leading side */
    double hip_pos_m[2], hip_vel_m_s[2], hip_acc_m_s2[2]; /**< x, y */
} gp_zhao_state;

/** One instant's outputs, SI, clinical signs, index 0 left, 1 right. */
typedef struct gp_zhao_sample {
    double hip_extensor_Nm[2], knee_extensor_Nm[2], ankle_plantarflexor_Nm[2];
    double grf_vertical_N[2], grf_anterior_N[2];
    /** Whole-body Newton: sum over bodies of m (a + g), x and y [N]. */
    double newton_x_N, newton_y_N;
    /** COM acceleration of each body used: hat, L thigh, L shank, R thigh,
     *  R shank; x then y [m/s^2]. */
    double body_acc_m_s2[5][2];
    /** Segment angles used (L thigh, L shank, R thigh, R shank): angle
     *  from the downward vertical, rate, acceleration (a stance shank is
     *  locked to its thigh in the literal and pendulum variants). */
    double segment_angle[4][3];
    /** Where each foot's GRF acts, relative to the hip [m] (x, y). */
    double contact_from_hip_m[2][2];
} gp_zhao_sample;

/** The model's state at time t_s of the cycle. Writes only on success. */
gp_status gp_zhao_state_at(const gp_zhao_input *in, const gp_zhao_options *opt,
                           double t_s, gp_zhao_state *out);

/**
 * Dynamics of one state: GRF per foot and joint moments. For tests (a state
 * may be built by hand, e.g. standing still). Writes only on success.
 */
gp_status gp_zhao_dynamics(const gp_zhao_body *body, gp_zhao_variant variant,
                           const gp_zhao_state *st, gp_zhao_sample *out);

#endif /* GP_ZHAO_H */
