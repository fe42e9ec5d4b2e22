/**
 * @file gp_gait.h
 * @brief What every gait predictor takes and gives: the three inputs (leg
 *        length, body mass, cadence) and one gait cycle of sagittal joint
 *        angles, joint moments and ground reaction forces per side, with
 *        optional pointwise prediction bands.
 *
 * The models (gp_model.h: the table; gp_reference.h, gp_zhao.h: the models)
 * fill a gp_gait_result; the API, the exports and the page read only this
 * struct, so they serve any model without knowing which.
 *
 * Units: SI in every field (m, kg, s, rad, N, N*m, strides/s). Clinical
 * units are derived in gp_units.h, at the edges.
 *
 * Signs (the clinical ones, so predictions lay over lab data without
 * flips): joint angles flexion positive, ankle dorsiflexion positive (the
 * hip angle is the thigh's angle from the vertical for zhao2026, the
 * thigh's angle from the pelvis for the data-driven reference model);
 * internal (net muscle) joint moments with hip extensor, knee extensor and
 * ankle plantarflexor positive; GRF vertical positive up, anterior-posterior
 * positive forward (propulsive).
 *
 * The gait cycle starts at left heel strike. Memory: the caller owns every
 * buffer (gp_gait_result_bind); predictors allocate nothing.
 */
#ifndef GP_GAIT_H
#define GP_GAIT_H

#include <stddef.h>

#include "gp_error.h"

/** The three inputs, canonical SI. */
typedef struct gp_gait_input {
    double leg_length_m;          /**< ASIS to medial malleolus */
    double body_mass_kg;
    double cadence_strides_per_s; /**< strides (same-foot contacts) per second */
} gp_gait_input;

/** Accepted input ranges (inclusive) common to every model; docs/model.md
 *  justifies them. A model may accept less (its validate says so). */
#define GP_GAIT_LEG_LENGTH_MIN_M 0.60
#define GP_GAIT_LEG_LENGTH_MAX_M 1.20
#define GP_GAIT_BODY_MASS_MIN_KG 30.0
#define GP_GAIT_BODY_MASS_MAX_KG 250.0
#define GP_GAIT_CADENCE_MIN_STRIDES_PER_S 0.50
#define GP_GAIT_CADENCE_MAX_STRIDES_PER_S 1.50
#define GP_GAIT_SAMPLES_MIN 3
#define GP_GAIT_SAMPLES_MAX 100001

/**
 * Check the three inputs and a sample count against the ranges above. On
 * failure fills *err (if non-NULL) with the canonical field ("leg_length",
 * "body_mass", "cadence", "samples"), SI unit, range and rejected value.
 */
gp_status gp_gait_validate_input(const gp_gait_input *in, size_t samples,
                                 gp_field_error *err);

/** Fill *err for field/unit/range/value and return st (a helper for the
 *  models' own checks). */
gp_status gp_gait_field_error(gp_field_error *err, gp_status st, const char *field,
                              const char *unit, double min, double max, double value);

/** Phase of the gait cycle at a sample. */
typedef enum gp_gait_phase {
    GP_PHASE_DOUBLE_SUPPORT_LEFT_LEADING = 0, /**< 0 .. right toe off */
    GP_PHASE_SINGLE_SUPPORT_LEFT = 1,         /**< .. right heel strike */
    GP_PHASE_DOUBLE_SUPPORT_RIGHT_LEADING = 2,/**< .. left toe off */
    GP_PHASE_SINGLE_SUPPORT_RIGHT = 3         /**< .. next left heel strike */
} gp_gait_phase;

/** Name of a phase ("double_support_left_leading", ...), or NULL. */
const char *gp_gait_phase_name(gp_gait_phase p);

/** Gait events as fractions of the cycle (0..1). */
typedef struct gp_gait_events {
    double left_heel_strike;   /**< always 0 */
    double right_toe_off;
    double right_heel_strike;  /**< 0.5 for the symmetric models here */
    double left_toe_off;
} gp_gait_events;

/** The phase at cycle fraction c (0..1) given the events. */
gp_gait_phase gp_gait_phase_at(const gp_gait_events *ev, double c);

/** Series of one side, in this order (gp_gait_side_series index). */
enum {
    GP_GAIT_HIP_FLEXION = 0,
    GP_GAIT_KNEE_FLEXION,
    GP_GAIT_HIP_EXTENSOR_MOMENT,
    GP_GAIT_KNEE_EXTENSOR_MOMENT,
    GP_GAIT_ANKLE_PLANTARFLEXOR_MOMENT,
    GP_GAIT_GRF_VERTICAL,
    GP_GAIT_GRF_ANTERIOR,
    GP_GAIT_ANKLE_DORSIFLEXION,
    GP_GAIT_SIDE_SERIES
};

/** Series of one side; each points at `samples` doubles. */
typedef struct gp_gait_side {
    double *hip_flexion_rad;
    double *knee_flexion_rad;
    double *hip_extensor_moment_Nm;
    double *knee_extensor_moment_Nm;
    double *ankle_plantarflexor_moment_Nm;
    double *grf_vertical_N;
    double *grf_anterior_N;
    double *ankle_dorsiflexion_rad; /**< only where gp_gait_result.has_ankle */
    /** Prediction band of series i (same index and unit), only where
     *  gp_gait_result.band_level > 0. */
    double *lower[GP_GAIT_SIDE_SERIES];
    double *upper[GP_GAIT_SIDE_SERIES];
} gp_gait_side;

/** Series `index` (0 .. GP_GAIT_SIDE_SERIES-1, in the order of the enum
 *  above) of a side, or NULL for a bad index. */
const double *gp_gait_side_series(const gp_gait_side *side, size_t index);
/** The same, writable (for the models that fill a result). */
double *gp_gait_side_series_mut(gp_gait_side *side, size_t index);
/** Its base name ("hip_flexion", "knee_flexion", "hip_extensor_moment",
 *  "knee_extensor_moment", "ankle_plantarflexor_moment", "grf_vertical",
 *  "grf_anterior", "ankle_dorsiflexion") and SI unit ("rad", "N*m", "N");
 *  NULL for a bad index. */
const char *gp_gait_side_series_name(size_t index);
const char *gp_gait_side_series_unit(size_t index);

/**
 * A prediction. Bind it to caller storage with gp_gait_result_bind; the
 * series then point into that storage (no ownership is taken).
 */
typedef struct gp_gait_result {
    size_t samples;
    double *cycle_fraction;        /**< 0 .. 1 */
    double *time_s;                /**< from left heel strike */
    unsigned char *phase;          /**< gp_gait_phase per sample */
    gp_gait_side left, right;
    double *grf_total_vertical_N;
    double *grf_total_anterior_N;
    /** Bands of the two totals (vertical, anterior), where band_level > 0. */
    double *total_lower[2], *total_upper[2];
    gp_gait_events events;
    double cycle_period_s;
    double mean_grf_vertical_N;    /**< over samples 0 .. n-2 (one period) */
    double mean_grf_anterior_N;
    /** Physical plausibility (zhao2026): the smallest vertical GRF under a
     *  foot that is on the ground [N] and where it occurs; negative means
     *  the ground would have to pull the foot down. Models without such a
     *  check leave INFINITY. */
    double min_stance_grf_vertical_N;
    double min_stance_grf_at_fraction;
    /** 1 when the model predicts the ankle angle (ankle_dorsiflexion_rad). */
    int has_ankle;
    /** Nominal coverage of the bands (e.g. 0.90), 0 when the model gives
     *  none. */
    double band_level;
} gp_gait_result;

/** Bytes of storage a result of n samples needs (doubles, then phases). */
size_t gp_gait_result_bytes(size_t samples);

/**
 * Point the result's series into `storage` (at least
 * gp_gait_result_bytes(samples) bytes, aligned for double). The caller keeps
 * ownership of storage. GP_EINVAL for NULL, GP_ESIZE if bytes is too small
 * or samples is outside GP_GAIT_SAMPLES_MIN..MAX.
 */
gp_status gp_gait_result_bind(gp_gait_result *res, void *storage, size_t bytes,
                              size_t samples);

/** Fill totals (left + right) and their one-period means from the sides. */
void gp_gait_result_totals(gp_gait_result *res);

#endif /* GP_GAIT_H */
