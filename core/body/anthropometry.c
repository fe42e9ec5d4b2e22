/**
 * @file anthropometry.c
 * @brief Segment parameters from Winter DA, Biomechanics and Motor Control of
 *        Human Movement, 4th ed., Wiley 2009, Table 4.1.
 */
#include <math.h>

#include "gp_body.h"

/* Winter (2009) Table 4.1: segment mass / body mass, centre of mass from the
 * proximal end / segment length, radius of gyration about the centre of
 * mass / segment length. */
static const gp_winter_row winter_table[GP_WINTER_SEGMENT_COUNT] = {
    [GP_WINTER_THIGH]        = {"thigh",        0.100,  0.433, 0.323},
    [GP_WINTER_LEG]          = {"leg",          0.0465, 0.433, 0.302},
    [GP_WINTER_FOOT]         = {"foot",         0.0145, 0.50,  0.475},
    [GP_WINTER_FOOT_AND_LEG] = {"foot and leg", 0.061,  0.606, 0.416},
    [GP_WINTER_TOTAL_LEG]    = {"total leg",    0.161,  0.447, 0.326},
    [GP_WINTER_HAT]          = {"HAT",          0.678,  0.626, 0.496},
};

const gp_winter_row *gp_winter_table(gp_winter_segment id)
{
    if ((int)id < 0 || id >= GP_WINTER_SEGMENT_COUNT)
        return NULL;
    return &winter_table[id];
}

gp_status gp_segment_winter(gp_winter_segment id, double body_mass_kg,
                            double length_m, gp_segment *out)
{
    const gp_winter_row *row = gp_winter_table(id);
    if (!row || !out)
        return GP_EINVAL;
    if (!isfinite(body_mass_kg) || !isfinite(length_m))
        return GP_ENOTFINITE;
    if (!(body_mass_kg > 0.0) || !(length_m > 0.0))
        return GP_ERANGE;
    const double m = row->mass_fraction * body_mass_kg;
    const double rg = row->gyration_com * length_m;
    out->mass_kg = m;
    out->length_m = length_m;
    out->com_m = row->com_proximal * length_m;
    out->inertia_kg_m2 = m * rg * rg;
    return GP_OK;
}
