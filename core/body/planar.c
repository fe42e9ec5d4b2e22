/**
 * @file planar.c
 * @brief Planar rigid-body kinematics and Newton-Euler inverse dynamics.
 *
 * Frame and sign conventions: gp_body.h. Textbook mechanics (e.g. Winter
 * 2009, ch. 5, "link-segment model"); no paper-specific equations here.
 */
#include <math.h>

#include "gp_body.h"

gp_vec2 gp_segment_axis(double theta_rad)
{
    gp_vec2 e = {sin(theta_rad), -cos(theta_rad)};
    return e;
}

double gp_cross(gp_vec2 a, gp_vec2 b) { return a.x * b.y - a.y * b.x; }

gp_vec2 gp_body_newton(const double *mass_kg, const gp_vec2 *com_acc, size_t n)
{
    gp_vec2 f = {0.0, 0.0};
    for (size_t k = 0; k < n; k++) {
        f.x += mass_kg[k] * com_acc[k].x;
        f.y += mass_kg[k] * (com_acc[k].y + GP_GRAVITY_M_S2);
    }
    return f;
}

gp_pose gp_pose_of(const gp_angle *angle)
{
    gp_pose p = {angle->theta_rad, angle->omega_rad_s, angle->alpha_rad_s2,
                 sin(angle->theta_rad), cos(angle->theta_rad)};
    return p;
}

gp_point gp_point_on_segment(const gp_point *proximal, const gp_angle *angle,
                             double d_m)
{
    const gp_pose pose = gp_pose_of(angle);
    return gp_point_on_pose(proximal, &pose, d_m);
}

gp_point gp_point_on_pose(const gp_point *proximal, const gp_pose *pose, double d_m)
{
    const double s = pose->sin_theta, c = pose->cos_theta;
    const gp_vec2 e = {s, -c};   /* axis, proximal -> distal */
    const gp_vec2 de = {c, s};   /* de/dtheta */
    const double w = pose->omega_rad_s, al = pose->alpha_rad_s2;
    gp_point p;
    p.pos_m.x = proximal->pos_m.x + d_m * e.x;
    p.pos_m.y = proximal->pos_m.y + d_m * e.y;
    p.vel_m_s.x = proximal->vel_m_s.x + d_m * de.x * w;
    p.vel_m_s.y = proximal->vel_m_s.y + d_m * de.y * w;
    p.acc_m_s2.x = proximal->acc_m_s2.x + d_m * (de.x * al - e.x * w * w);
    p.acc_m_s2.y = proximal->acc_m_s2.y + d_m * (de.y * al - e.y * w * w);
    return p;
}

gp_load gp_newton_euler(const gp_segment *seg, const gp_point *proximal,
                        const gp_angle *angle, const gp_load *distal)
{
    const gp_point com = gp_point_on_segment(proximal, angle, seg->com_m);
    return gp_newton_euler_com(seg, proximal, &com, angle->alpha_rad_s2, distal);
}

gp_load gp_newton_euler_com(const gp_segment *seg, const gp_point *proximal,
                            const gp_point *com_p, double alpha_rad_s2,
                            const gp_load *distal)
{
    const gp_point com = *com_p;
    const double m = seg->mass_kg;
    gp_load p;
    /* F_p = m a_c - m g - F_d, with g = (0, -g0). */
    p.force_N.x = m * com.acc_m_s2.x - distal->force_N.x;
    p.force_N.y = m * (com.acc_m_s2.y + GP_GRAVITY_M_S2) - distal->force_N.y;
    p.at_m = proximal->pos_m;
    const gp_vec2 rp = {proximal->pos_m.x - com.pos_m.x, proximal->pos_m.y - com.pos_m.y};
    const gp_vec2 rd = {distal->at_m.x - com.pos_m.x, distal->at_m.y - com.pos_m.y};
    /* M_p = I alpha - M_d - rp x F_p - rd x F_d. */
    p.moment_Nm = seg->inertia_kg_m2 * alpha_rad_s2 - distal->moment_Nm
                  - gp_cross(rp, p.force_N) - gp_cross(rd, distal->force_N);
    return p;
}
