/**
 * @file gp_units.h
 * @brief The one place where clinical units meet SI.
 *
 * Every conversion between what clinicians write (cm, steps/min, deg,
 * N*m/kg, %BW) and the SI the core computes in lives here.
 */
#ifndef GP_UNITS_H
#define GP_UNITS_H

#include <stddef.h>

/** 1 stride = 2 steps; strides/s = steps/min / 120. */
double gp_steps_per_min_to_strides_per_s(double steps_per_min);
double gp_strides_per_s_to_steps_per_min(double strides_per_s);
double gp_cm_to_m(double cm);
double gp_m_to_cm(double m);
double gp_m_to_in(double m);
double gp_kg_to_lb(double kg);
double gp_in_to_m(double in);
double gp_lb_to_kg(double lb);
double gp_rad_to_deg(double rad);
double gp_deg_to_rad(double deg);
/** N*m -> N*m/kg of body mass. */
double gp_moment_per_kg(double moment_Nm, double body_mass_kg);
/** N -> fraction of body weight (m g); multiply by 100 for %BW. */
double gp_force_to_bw(double force_N, double body_mass_kg);
/** N -> percent of body weight. */
double gp_force_to_percent_bw(double force_N, double body_mass_kg);

/* The same conversions over n contiguous values (out may be in), each
 * element exactly as the scalar function gives it: for the series of a
 * response, without a call per number. */
void gp_rad_to_deg_n(const double *rad, double *deg, size_t n);
void gp_moment_per_kg_n(const double *moment_Nm, double *out, size_t n, double body_mass_kg);
void gp_force_to_percent_bw_n(const double *force_N, double *out, size_t n,
                              double body_mass_kg);

#endif /* GP_UNITS_H */
