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
#define STO_COLUMNS 1 + 2 * 7 /* time, then 7 per side */

void gp_export_render_sto(gp_strbuf *b, const gp_api_request *req, const gp_zhao_result *r)
{
    const int body_mass = req->normalisation == GP_API_NORM_BODY_MASS;
    const double mass = req->input.body_mass_kg;
    const gp_model *m = gp_model_get(req->model);
    const char *variant = m->takes_zhao_options ? gp_zhao_variant_name(req->options.variant) : "-";

    gp_strbuf_printf(b, "gaitpredict_%s\n", m->name);
    gp_strbuf_put(b, "version=1\n");
    gp_strbuf_printf(b, "nRows=%zu\n", r->samples);
    gp_strbuf_printf(b, "nColumns=%d\n", STO_COLUMNS);
    gp_strbuf_put(b, "inDegrees=yes\n");
    gp_strbuf_printf(b, "model=%s %s %s\n", m->name, m->version,
                   variant != NULL ? variant : "unknown");
    gp_strbuf_printf(b, "units=time s; angles deg; moments %s; forces %s\n",
                   body_mass ? "N*m/kg" : "N*m", body_mass ? "%BW" : "N");
    gp_strbuf_put(b, "signs=OpenSim coordinates: knee_angle negative in flexion; moments "
                   "positive along their coordinate; ground x forward, y up\n");
    gp_strbuf_put(b, "endheader\n");

    gp_strbuf_put(b, "time");
    static const char *const SIDE[2] = {"r", "l"};
    for (int s = 0; s < 2; s++)
        gp_strbuf_printf(b,
                       "\thip_flexion_%s\tknee_angle_%s\thip_flexion_%s_moment"
                       "\tknee_angle_%s_moment\tankle_angle_%s_moment"
                       "\tground_force_%s_vx\tground_force_%s_vy",
                       SIDE[s], SIDE[s], SIDE[s], SIDE[s], SIDE[s], SIDE[s], SIDE[s]);
    gp_strbuf_put(b, "\n");

    for (size_t k = 0; k < r->samples && !b->failed; k++) {
        gp_xbuf_num(b, r->time_s[k], STO_DIGITS, 0);
        for (int s = 0; s < 2; s++) {
            const gp_zhao_side *d = s == 0 ? &r->right : &r->left;
            double m_hip = d->hip_extensor_moment_Nm[k];
            double m_knee = d->knee_extensor_moment_Nm[k];
            double m_ankle = d->ankle_plantarflexor_moment_Nm[k];
            double fx = d->grf_anterior_N[k], fy = d->grf_vertical_N[k];
            if (body_mass) {
                m_hip = gp_moment_per_kg(m_hip, mass);
                m_knee = gp_moment_per_kg(m_knee, mass);
                m_ankle = gp_moment_per_kg(m_ankle, mass);
                fx = gp_force_to_percent_bw(fx, mass);
                fy = gp_force_to_percent_bw(fy, mass);
            }
            const double v[7] = {gp_rad_to_deg(d->hip_flexion_rad[k]),
                                 -gp_rad_to_deg(d->knee_flexion_rad[k]),
                                 -m_hip,
                                 m_knee,
                                 -m_ankle,
                                 fx,
                                 fy};
            for (int i = 0; i < 7; i++) {
                gp_strbuf_put(b, "\t");
                /* round-off of exact zeros (a swing foot's force) prints as 0 */
                gp_xbuf_num(b, fabs(v[i]) < 1e-6 ? 0.0 : v[i], STO_DIGITS, 0);
            }
        }
        gp_strbuf_put(b, "\n");
    }
}
