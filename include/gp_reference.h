/**
 * @file gp_reference.h
 * @brief The data-driven reference model: the normative curves of measured
 *        healthy walking, made dimensionless (Hof 1996) and regressed on
 *        dimensionless cadence with shrinkage towards the mean, with
 *        pointwise prediction bands from leave-one-subject-out residuals.
 *
 * Methods (docs/reference.md):
 *  - Hof AL. Scaling gait data to body size. Gait Posture 1996;4:222-223:
 *    moments / (M g l), forces / (M g), cadence * sqrt(l / g), angles as
 *    they are. l is the leg length.
 *  - Fukuchi CA, Duarte M. Gait Posture 2019 (and Moissenet F et al., Sci
 *    Rep 2019): a regression at each % of the cycle on a walking-speed
 *    covariate. Here one covariate (dimensionless cadence, the input the
 *    product takes), linear, with a ridge penalty whose strength is chosen
 *    per series by leave-one-subject-out error with the one-standard-error
 *    rule (Hastie, Tibshirani, Friedman, The Elements of Statistical
 *    Learning, 2nd ed., 2009, sec. 7.10): the most shrunk slope whose error
 *    is within one standard error of the best. With few subjects the rule
 *    keeps the normative mean unless the data show a slope.
 *
 * The coefficients are not typed by hand: gp_reference_fit computes them
 * from observations (the fit program tests/fit/fit_reference.c reads the
 * measured files and writes core/reference/reference_table.c).
 *
 * Units: SI (rad, N*m/kg, N/kg per body-mass unit in the observations).
 * No I/O, no allocation in predict; thread-safe.
 */
#ifndef GP_REFERENCE_H
#define GP_REFERENCE_H

#include <stddef.h>

#include "gp_error.h"
#include "gp_gait.h"

#define GP_REFERENCE_MODEL_NAME "reference"
/** Version of the model's numerics and of its fitted table. */
#define GP_REFERENCE_MODEL_VERSION "1.0.0"

/** Knots of the fitted curves: 0..100 % of a side's own cycle. */
#define GP_REF_KNOTS 101
/** Fitted series: the side series of gp_gait.h (all 8, ankle included),
 *  then the total vertical and total anterior GRF. */
#define GP_REF_TOTAL_VERTICAL GP_GAIT_SIDE_SERIES
#define GP_REF_TOTAL_ANTERIOR (GP_GAIT_SIDE_SERIES + 1)
#define GP_REF_SERIES (GP_GAIT_SIDE_SERIES + 2)
/** Nominal two-sided level of the prediction bands. */
#define GP_REF_BAND_LEVEL 0.90
/** Vertical GRF [body weights] below which a foot counts as off the ground
 *  (the events); 0.02 BW is about the 20 N threshold gait labs use. */
#define GP_REF_CONTACT_BW 0.02
/** Candidate ridge strengths, in units of the training covariate's
 *  variance (INFINITY: no slope, the mean). Weak to strong. */
#define GP_REF_LAMBDAS 10
/** Largest number of observations a fit takes. */
#define GP_REF_MAX_OBS 64

/** One measured condition: a subject walking at one cadence, each side's
 *  mean cycle from its own heel strike. No NaN: a foot in the air has
 *  GRF 0. */
typedef struct gp_reference_obs {
    long subject;                   /**< leave-one-subject-out group */
    gp_gait_input input;            /**< leg length, mass, cadence (SI) */
    /** [side 0 left, 1 right][gp_gait.h series][knot]: rad, N*m/kg, N/kg */
    double curve[2][GP_GAIT_SIDE_SERIES][GP_REF_KNOTS];
} gp_reference_obs;

/** How moments are scaled before averaging. */
typedef enum gp_reference_scaling {
    /** Hof (1996): moments / (M g l); the model's choice. */
    GP_REF_SCALE_HOF = 0,
    /** Per kilogram only: the clinic's normative mean. */
    GP_REF_SCALE_PER_KG = 1
} gp_reference_scaling;

typedef struct gp_reference_fit_options {
    gp_reference_scaling scaling;
    /** 0: choose each series' slope by LOSO (one-SE rule); 1: no slope
     *  (the plain normative mean, banded). */
    int mean_only;
} gp_reference_fit_options;

/** A fitted model. Dimensionless per series (gp_reference_scaling). */
typedef struct gp_reference_coef {
    gp_reference_scaling scaling;
    size_t observations, subjects;
    double x_mean;                  /**< mean dimensionless cadence */
    double x_min, x_max;            /**< its training range */
    double lambda[GP_REF_SERIES];   /**< chosen ridge strength (INFINITY: none) */
    double mean[GP_REF_SERIES][GP_REF_KNOTS];
    double slope[GP_REF_SERIES][GP_REF_KNOTS];  /**< per unit of x */
    /** Leave-one-subject-out residual SD (dimensionless), smoothed. */
    double resid_sd[GP_REF_SERIES][GP_REF_KNOTS];
    double band_multiplier;         /**< Student t quantile (GP_REF_BAND_LEVEL) */
} gp_reference_coef;

/** Dimensionless cadence (Hof 1996): strides/s * sqrt(l / g). */
double gp_reference_dimensionless_cadence(const gp_gait_input *in);

/**
 * Fit from n observations (at least 3 subjects, at most GP_REF_MAX_OBS).
 * Writes *out only on success. GP_EINVAL for NULL, GP_ESIZE for too few or
 * too many, GP_ENOTFINITE for a NaN in an observation. Allocates nothing
 * (the work space lives in *out and on the stack: about 100 kB).
 */
gp_status gp_reference_fit(const gp_reference_obs *obs, size_t n,
                           const gp_reference_fit_options *opt, gp_reference_coef *out);

/** The table fitted by tests/fit/fit_reference.c (core/reference/reference_table.c). */
const gp_reference_coef *gp_reference_builtin(void);
/** Its provenance: data set, licence, files and their fingerprints. */
const char *gp_reference_builtin_provenance(void);

/** Check the inputs (gp_gait_validate_input) and the sample count. */
gp_status gp_reference_validate(const gp_gait_input *in, size_t samples,
                                gp_field_error *err);

/**
 * Predict one cycle from coefficients c into res (bound for `samples`
 * samples): every side series with bands, totals with bands, events from
 * the predicted vertical GRF (GP_REF_CONTACT_BW), phases. The right side is
 * the left one half a cycle later. Validates first; writes nothing on
 * failure. Allocates nothing; thread-safe.
 */
gp_status gp_reference_predict(const gp_reference_coef *c, const gp_gait_input *in,
                               size_t samples, gp_gait_result *res, gp_field_error *err);

/** Student t quantile t_{p, dof} for p in [0.5, 0.9995], dof >= 1: the
 *  Cornish-Fisher expansion of Abramowitz & Stegun (1964) 26.7.5 (error
 *  below 1e-3 for dof >= 3 at p = 0.95). */
double gp_reference_t_quantile(double p, double dof);

#endif /* GP_REFERENCE_H */
