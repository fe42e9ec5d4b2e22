/**
 * @file ranges.c
 * @brief The accepted input ranges in every unit the API takes, computed
 *        from the core's limits (gp_zhao.h) through gp_units.h.
 *
 * GET /v1/version serves this object as "inputs"; the web page validates
 * its form with it, so no range is copied into JavaScript, and a unit test
 * checks that api/openapi.json states the same numbers.
 */
#include <stdio.h>

#include "gp_api.h"
#include "gp_units.h"

static double m_to_cm(double m) { return m / gp_cm_to_m(1.0); }

gp_status gp_api_input_ranges_json(char *buf, size_t len)
{
    if (buf == NULL || len == 0)
        return GP_EINVAL;
    const double lmin = GP_ZHAO_LEG_LENGTH_MIN_M, lmax = GP_ZHAO_LEG_LENGTH_MAX_M;
    const double mmin = GP_ZHAO_BODY_MASS_MIN_KG, mmax = GP_ZHAO_BODY_MASS_MAX_KG;
    const double cmin = GP_ZHAO_CADENCE_MIN_STRIDES_PER_S;
    const double cmax = GP_ZHAO_CADENCE_MAX_STRIDES_PER_S;
    int n = snprintf(
        buf, len,
        "{\"leg_length_m\":{\"quantity\":\"leg_length\",\"unit\":\"m\",\"min\":%.17g,\"max\":%.17g},"
        "\"leg_length_cm\":{\"quantity\":\"leg_length\",\"unit\":\"cm\",\"min\":%.17g,\"max\":%.17g},"
        "\"leg_length_in\":{\"quantity\":\"leg_length\",\"unit\":\"in\",\"min\":%.17g,\"max\":%.17g},"
        "\"body_mass_kg\":{\"quantity\":\"body_mass\",\"unit\":\"kg\",\"min\":%.17g,\"max\":%.17g},"
        "\"body_mass_lb\":{\"quantity\":\"body_mass\",\"unit\":\"lb\",\"min\":%.17g,\"max\":%.17g},"
        "\"cadence_steps_per_min\":{\"quantity\":\"cadence\",\"unit\":\"steps/min\","
        "\"min\":%.17g,\"max\":%.17g},"
        "\"cadence_strides_per_s\":{\"quantity\":\"cadence\",\"unit\":\"strides/s\","
        "\"min\":%.17g,\"max\":%.17g},"
        "\"samples\":{\"quantity\":\"samples\",\"unit\":\"1\",\"min\":%d,\"max\":%d},"
        "\"double_support_fraction\":{\"quantity\":\"double_support_fraction\",\"unit\":\"1\","
        "\"min\":%.17g,\"max\":%.17g}}",
        lmin, lmax, m_to_cm(lmin), m_to_cm(lmax), gp_m_to_in(lmin), gp_m_to_in(lmax), mmin, mmax,
        gp_kg_to_lb(mmin), gp_kg_to_lb(mmax), gp_strides_per_s_to_steps_per_min(cmin),
        gp_strides_per_s_to_steps_per_min(cmax), cmin, cmax, GP_ZHAO_SAMPLES_MIN,
        GP_API_SAMPLES_MAX, GP_ZHAO_DOUBLE_SUPPORT_MIN, GP_ZHAO_DOUBLE_SUPPORT_MAX);
    if (n < 0 || (size_t)n >= len) {
        buf[len - 1] = '\0';
        return GP_ESIZE;
    }
    return GP_OK;
}
