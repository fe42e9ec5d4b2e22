/**
 * @file export_sto.c
 * @brief A prediction as an OpenSim storage file (.sto).
 *
 * The header OpenSim's Storage and STOFileAdapter read: a name line,
 * version=1, nRows, nColumns, inDegrees=yes, endheader; then one
 * tab-separated row of column labels starting with time, then one row per
 * sample. Columns use OpenSim's coordinate names (gait2392 / Rajagopal
 * models) and OpenSim's signs, which differ from the API's clinical ones:
 *
 *   hip_flexion_r/l          = +hip flexion [deg]       (flexion positive)
 *   knee_angle_r/l           = -knee flexion [deg]      (OpenSim: flexion negative)
 *   hip_flexion_r/l_moment   = -hip extensor moment     (flexor positive)
 *   knee_angle_r/l_moment    = +knee extensor moment    (along +knee_angle = extension)
 *   ankle_angle_r/l_moment   = -ankle plantarflexor     (dorsiflexor positive)
 *   ground_force_r/l_vx      = +anterior GRF [N]        (ground x forward)
 *   ground_force_r/l_vy      = +vertical GRF [N]        (ground y up)
 *
 * Moments are generalized forces as OpenSim's inverse dynamics writes them
 * (N*m, or N*m/kg with normalisation=body_mass; forces N or %BW).
 */
#include <math.h>
#include <stdio.h>

#include "export_internal.h"
#include "gp_units.h"

#define STO_DIGITS 9

/* One column kind per side: its OpenSim name (pre + r or l + post), the gp_gait.h
 * series and the sign from the API's clinical convention to OpenSim's. */
static const struct sto_col {
    const char *pre, *post;
    size_t series;
    double sign;
} COLS[GP_GAIT_SIDE_SERIES] = {
    {"hip_flexion_", "", GP_GAIT_HIP_FLEXION, +1.0},
    {"knee_angle_", "", GP_GAIT_KNEE_FLEXION, -1.0},
    {"hip_flexion_", "_moment", GP_GAIT_HIP_EXTENSOR_MOMENT, -1.0},
    {"knee_angle_", "_moment", GP_GAIT_KNEE_EXTENSOR_MOMENT, +1.0},
    {"ankle_angle_", "_moment", GP_GAIT_ANKLE_PLANTARFLEXOR_MOMENT, -1.0},
    {"ground_force_", "_vx", GP_GAIT_GRF_ANTERIOR, +1.0},
    {"ground_force_", "_vy", GP_GAIT_GRF_VERTICAL, +1.0},
    /* ankle_angle: + = dorsiflexion, as the API's */
    {"ankle_angle_", "", GP_GAIT_ANKLE_DORSIFLEXION, +1.0},
};

/* Columns: time; the 7 the Zhao model gives, right then left (the layout
 * every earlier file had); the ankle angles where predicted; then, with a
 * band, each of those columns' lower and upper edge in OpenSim's sign (a
 * negated column's lower edge is the clinical upper edge). */
typedef struct sto_ref {
    int side;          /* 0 right, 1 left */
    int col;           /* COLS index */
    int edge;          /* 0 the value, 1 lower, 2 upper */
} sto_ref;

static size_t sto_columns(const gp_zhao_result *r, sto_ref *out)
{
    size_t n = 0;
    const int ncol = r->has_ankle ? GP_GAIT_SIDE_SERIES : GP_ZHAO_SIDE_SERIES;
    for (int edge = 0; edge < (r->band_level > 0.0 ? 3 : 1); edge++) {
        for (int side = 0; side < 2; side++)
            for (int c = 0; c < GP_ZHAO_SIDE_SERIES; c++)
                out[n++] = (sto_ref){side, c, edge};
        for (int c = GP_ZHAO_SIDE_SERIES; c < ncol; c++)
            for (int side = 0; side < 2; side++)
                out[n++] = (sto_ref){side, c, edge};
    }
    return n;
}

static double sto_value(const gp_zhao_result *r, sto_ref c, size_t k, int body_mass,
                        double mass)
{
    const gp_zhao_side *d = c.side == 0 ? &r->right : &r->left;
    const struct sto_col *col = &COLS[c.col];
    /* OpenSim's sign flips a band: its lower edge is the clinical upper one */
    const int clinical_upper = c.edge == 2 ? col->sign > 0 : c.edge == 1 && col->sign < 0;
    const double *v = c.edge == 0 ? gp_gait_side_series(d, col->series)
                                  : clinical_upper ? d->upper[col->series] : d->lower[col->series];
    double x = v[k];
    switch (col->series) {
    case GP_GAIT_HIP_FLEXION:
    case GP_GAIT_KNEE_FLEXION:
    case GP_GAIT_ANKLE_DORSIFLEXION:
        x = gp_rad_to_deg(x);
        break;
    case GP_GAIT_GRF_ANTERIOR:
    case GP_GAIT_GRF_VERTICAL:
        if (body_mass)
            x = gp_force_to_percent_bw(x, mass);
        break;
    default:
        if (body_mass)
            x = gp_moment_per_kg(x, mass);
        break;
    }
    return col->sign * x;
}

void gp_export_render_sto(gp_strbuf *b, const gp_api_request *req, const gp_zhao_result *r)
{
    const int body_mass = req->normalisation == GP_API_NORM_BODY_MASS;
    const double mass = req->input.body_mass_kg;
    const gp_model *m = gp_model_get(req->model);
    const char *variant = m->takes_zhao_options ? gp_zhao_variant_name(req->options.variant) : "-";
    sto_ref cols[3 * 2 * GP_GAIT_SIDE_SERIES];
    const size_t ncols = sto_columns(r, cols);

    gp_strbuf_printf(b, "gaitpredict_%s\n", m->name);
    gp_strbuf_put(b, "version=1\n");
    gp_strbuf_printf(b, "nRows=%zu\n", r->samples);
    gp_strbuf_printf(b, "nColumns=%zu\n", 1 + ncols);
    gp_strbuf_put(b, "inDegrees=yes\n");
    gp_strbuf_printf(b, "model=%s %s %s\n", m->name, m->version,
                   variant != NULL ? variant : "unknown");
    gp_strbuf_printf(b, "units=time s; angles deg; moments %s; forces %s\n",
                   body_mass ? "N*m/kg" : "N*m", body_mass ? "%BW" : "N");
    gp_strbuf_put(b, "signs=OpenSim coordinates: knee_angle negative in flexion; moments "
                   "positive along their coordinate; ground x forward, y up\n");
    if (r->band_level > 0.0)
        gp_strbuf_printf(b, "bands=*_lower and *_upper: the edges of the model's pointwise "
                            "%.0f %% prediction band, in the column's own sign\n",
                         100.0 * r->band_level);
    gp_strbuf_put(b, "endheader\n");

    static const char *const SIDE[2] = {"r", "l"};
    static const char *const EDGE[3] = {"", "_lower", "_upper"};
    gp_strbuf_put(b, "time");
    for (size_t i = 0; i < ncols; i++) {
        const struct sto_col *c = &COLS[cols[i].col];
        gp_strbuf_printf(b, "\t%s%s%s%s", c->pre, SIDE[cols[i].side], c->post,
                         EDGE[cols[i].edge]);
    }
    gp_strbuf_put(b, "\n");

    for (size_t k = 0; k < r->samples && !b->failed; k++) {
        gp_xbuf_num(b, r->time_s[k], STO_DIGITS, 0);
        for (size_t i = 0; i < ncols; i++) {
            const double v = sto_value(r, cols[i], k, body_mass, mass);
            gp_strbuf_put(b, "\t");
            /* round-off of exact zeros (a swing foot's force) prints as 0 */
            gp_xbuf_num(b, fabs(v) < 1e-6 ? 0.0 : v, STO_DIGITS, 0);
        }
        gp_strbuf_put(b, "\n");
    }
}
