/**
 * @file deleva.c
 * @brief de Leva (1996) Table 4 segment inertia parameters (see gp_deleva.h).
 */
#include <math.h>

#include "gp_deleva.h"

/* de Leva (1996) Table 4. Lengths are the reference subjects' mean segment
 * lengths [mm] divided by their stature (1741 mm male, 1735 mm female);
 * masses [% body mass], COM [% length from the first endpoint] and radii of
 * gyration [% length] are the table's values divided by 100. Radii in the
 * order sagittal, transverse, longitudinal. */
#define L_M(mm) ((mm) / 1741.0)
#define L_F(mm) ((mm) / 1735.0)
static const gp_deleva_row deleva_table[GP_DELEVA_SEX_COUNT][GP_DELEVA_SEGMENT_COUNT] = {
    [GP_DELEVA_MALE] = {
        [GP_DELEVA_HEAD]       = {"head",          L_M(203.3), 0.0694, 0.5976, {0.362, 0.376, 0.312}},
        [GP_DELEVA_HEAD_C7]    = {"head (C7)",     L_M(242.9), 0.0694, 0.5002, {0.303, 0.315, 0.261}},
        [GP_DELEVA_TRUNK]      = {"trunk",         L_M(531.9), 0.4346, 0.4486, {0.372, 0.347, 0.191}},
        [GP_DELEVA_TRUNK_C7]   = {"trunk (C7)",    L_M(603.3), 0.4346, 0.5138, {0.328, 0.306, 0.169}},
        [GP_DELEVA_TRUNK_MIDS] = {"trunk (MIDS)",  L_M(515.5), 0.4346, 0.4310, {0.384, 0.358, 0.197}},
        [GP_DELEVA_UPPER_ARM]  = {"upper arm",     L_M(281.7), 0.0271, 0.5772, {0.285, 0.269, 0.158}},
        [GP_DELEVA_FOREARM]    = {"forearm",       L_M(268.9), 0.0162, 0.4574, {0.276, 0.265, 0.121}},
        [GP_DELEVA_HAND]       = {"hand",          L_M(86.2),  0.0061, 0.7900, {0.628, 0.513, 0.401}},
        [GP_DELEVA_THIGH]      = {"thigh",         L_M(422.2), 0.1416, 0.4095, {0.329, 0.329, 0.149}},
        [GP_DELEVA_SHANK]      = {"shank",         L_M(434.0), 0.0433, 0.4459, {0.255, 0.249, 0.103}},
        [GP_DELEVA_FOOT]       = {"foot",          L_M(258.1), 0.0137, 0.4415, {0.257, 0.245, 0.124}},
    },
    [GP_DELEVA_FEMALE] = {
        [GP_DELEVA_HEAD]       = {"head",          L_F(200.2), 0.0668, 0.5894, {0.330, 0.359, 0.318}},
        [GP_DELEVA_HEAD_C7]    = {"head (C7)",     L_F(243.7), 0.0668, 0.4841, {0.271, 0.295, 0.261}},
        [GP_DELEVA_TRUNK]      = {"trunk",         L_F(529.3), 0.4257, 0.4151, {0.357, 0.339, 0.171}},
        [GP_DELEVA_TRUNK_C7]   = {"trunk (C7)",    L_F(614.8), 0.4257, 0.4964, {0.307, 0.292, 0.147}},
        [GP_DELEVA_TRUNK_MIDS] = {"trunk (MIDS)",  L_F(497.9), 0.4257, 0.3782, {0.379, 0.361, 0.182}},
        [GP_DELEVA_UPPER_ARM]  = {"upper arm",     L_F(275.1), 0.0255, 0.5754, {0.278, 0.260, 0.148}},
        [GP_DELEVA_FOREARM]    = {"forearm",       L_F(264.3), 0.0138, 0.4559, {0.261, 0.257, 0.094}},
        [GP_DELEVA_HAND]       = {"hand",          L_F(78.0),  0.0056, 0.7474, {0.531, 0.454, 0.335}},
        [GP_DELEVA_THIGH]      = {"thigh",         L_F(368.5), 0.1478, 0.3612, {0.369, 0.364, 0.162}},
        [GP_DELEVA_SHANK]      = {"shank",         L_F(432.3), 0.0481, 0.4416, {0.271, 0.267, 0.093}},
        [GP_DELEVA_FOOT]       = {"foot",          L_F(228.3), 0.0129, 0.4014, {0.299, 0.279, 0.139}},
    },
};
#undef L_M
#undef L_F

double gp_deleva_reference_stature(gp_deleva_sex sex)
{
    switch (sex) {
    case GP_DELEVA_MALE: return 1.741;
    case GP_DELEVA_FEMALE: return 1.735;
    default: return NAN;
    }
}

const gp_deleva_row *gp_deleva_table(gp_deleva_segment id, gp_deleva_sex sex)
{
    if ((int)id < 0 || id >= GP_DELEVA_SEGMENT_COUNT || (int)sex < 0 || sex >= GP_DELEVA_SEX_COUNT)
        return NULL;
    return &deleva_table[sex][id];
}

gp_status gp_deleva_segment_scaled(gp_deleva_segment id, gp_deleva_sex sex,
                                   gp_deleva_axis axis, double body_mass_kg,
                                   double stature_m, gp_segment *out)
{
    const gp_deleva_row *row = gp_deleva_table(id, sex);
    if (!row || !out || (int)axis < 0 || axis >= GP_DELEVA_AXIS_COUNT)
        return GP_EINVAL;
    if (!isfinite(body_mass_kg) || !isfinite(stature_m))
        return GP_ENOTFINITE;
    if (!(body_mass_kg > 0.0) || !(stature_m > 0.0))
        return GP_ERANGE;
    const double len = row->length_fraction * stature_m;
    const double m = row->mass_fraction * body_mass_kg;
    const double rg = row->gyration[axis] * len;
    out->mass_kg = m;
    out->length_m = len;
    out->com_m = row->com_fraction * len;
    out->inertia_kg_m2 = m * rg * rg;
    return GP_OK;
}
