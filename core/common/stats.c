/**
 * @file stats.c
 * @brief RMSE, rRMSE and Pearson's rho (Zhao et al. 2026, eq. 17-19).
 */
#include <math.h>

#include "gp_stats.h"

static int usable(double a, double b) { return isfinite(a) && isfinite(b); }

gp_status gp_agreement_compute(const double *predicted, const double *measured,
                               size_t n, gp_agreement *out)
{
    if (!predicted || !measured || !out)
        return GP_EINVAL;
    size_t k = 0;
    double sp = 0.0, sm = 0.0, lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        if (!usable(predicted[i], measured[i]))
            continue;
        k++;
        sp += predicted[i];
        sm += measured[i];
        if (measured[i] < lo) lo = measured[i];
        if (measured[i] > hi) hi = measured[i];
    }
    if (k < 3)
        return GP_ESIZE;
    const double kn = (double)k;
    const double mp = sp / kn, mm = sm / kn, offset = mp - mm;
    double se = 0.0, se0 = 0.0, cov = 0.0, vp = 0.0, vm = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!usable(predicted[i], measured[i]))
            continue;
        const double d = predicted[i] - measured[i];
        se += d * d;                      /* eq. 17 */
        se0 += (d - offset) * (d - offset);
        const double dp = predicted[i] - mp, dm = measured[i] - mm;
        cov += dp * dm;                   /* eq. 19 numerator */
        vp += dp * dp;
        vm += dm * dm;
    }
    const double range = hi - lo;
    if (!(vp > 0.0) || !(vm > 0.0) || !(range > 0.0))
        return GP_ENUMERIC;
    out->rmse = sqrt(se / kn);
    out->rrmse = out->rmse / range;                 /* eq. 18 */
    out->rrmse_offset_removed = sqrt(se0 / kn) / range;
    out->rho = cov / (sqrt(vp) * sqrt(vm));         /* eq. 19 */
    out->mean_difference = offset;
    out->n = k;
    return GP_OK;
}
