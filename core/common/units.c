/**
 * @file units.c
 * @brief Every clinical <-> SI conversion of the project, in one place.
 */
#include <math.h>

#include "gp_body.h"
#include "gp_units.h"

/* A stride is two steps (one gait cycle), a minute 60 s. */
double gp_steps_per_min_to_strides_per_s(double steps_per_min) { return steps_per_min / 120.0; }
double gp_strides_per_s_to_steps_per_min(double strides_per_s) { return strides_per_s * 120.0; }
double gp_cm_to_m(double cm) { return cm / 100.0; }
double gp_m_to_cm(double m) { return m * 100.0; }
double gp_in_to_m(double in) { return in * 0.0254; }       /* exact, 1959 */
double gp_m_to_in(double m) { return m / 0.0254; }
double gp_kg_to_lb(double kg) { return kg / 0.45359237; }
double gp_lb_to_kg(double lb) { return lb * 0.45359237; }   /* exact, 1959 */
double gp_rad_to_deg(double rad) { return rad * (180.0 / GP_PI); }
double gp_deg_to_rad(double deg) { return deg * (GP_PI / 180.0); }
double gp_moment_per_kg(double moment_Nm, double body_mass_kg) { return moment_Nm / body_mass_kg; }
double gp_force_to_bw(double force_N, double body_mass_kg)
{
    return force_N / (body_mass_kg * GP_GRAVITY_M_S2);
}
double gp_force_to_percent_bw(double force_N, double body_mass_kg)
{
    return 100.0 * gp_force_to_bw(force_N, body_mass_kg);
}

void gp_rad_to_deg_n(const double *rad, double *deg, size_t n)
{
    for (size_t i = 0; i < n; i++)
        deg[i] = gp_rad_to_deg(rad[i]);
}
void gp_moment_per_kg_n(const double *moment_Nm, double *out, size_t n, double body_mass_kg)
{
    for (size_t i = 0; i < n; i++)
        out[i] = gp_moment_per_kg(moment_Nm[i], body_mass_kg);
}
void gp_force_to_percent_bw_n(const double *force_N, double *out, size_t n, double body_mass_kg)
{
    for (size_t i = 0; i < n; i++)
        out[i] = gp_force_to_percent_bw(force_N[i], body_mass_kg);
}
