/**
 * @file gp_stats.h
 * @brief Agreement between a predicted and a measured series: RMSE,
 *        rRMSE and Pearson's rho as Zhao et al. (2026) eq. 17-19 define them.
 */
#ifndef GP_STATS_H
#define GP_STATS_H

#include <stddef.h>

#include "gp_error.h"

typedef struct gp_agreement {
    double rmse;          /**< eq. 17, in the series' unit */
    double rrmse;         /**< eq. 18: rmse / (max - min of measured), fraction */
    double rrmse_offset_removed; /**< eq. 18 after removing the mean difference */
    double rho;           /**< eq. 19, Pearson correlation */
    double mean_difference; /**< mean(predicted - measured) */
    size_t n;             /**< pairs used (pairs with a non-finite value skipped) */
} gp_agreement;

/**
 * Agreement of `predicted` with `measured` over n samples. Pairs where
 * either is non-finite are skipped. GP_EINVAL for NULL, GP_ESIZE when
 * fewer than 3 pairs remain, GP_ENUMERIC when either series is constant.
 * Writes *out only on success.
 */
gp_status gp_agreement_compute(const double *predicted, const double *measured,
                               size_t n, gp_agreement *out);

#endif /* GP_STATS_H */
