/**
 * @file gp_boon.h
 * @brief Inverse dynamics of a thigh-shank-foot chain with a free hip:
 *        Boonlupyanan, Jintanawan & Phanomchoeng, Mathematics 2026, 14, 2400
 *        ("Boon 2026" below).
 *
 * Generalised coordinates (Boon 2026 eq. 4): q = (alpha1, alpha2, alpha3,
 * x_hip, y_hip) — the absolute angles [rad] of thigh, shank and foot and
 * the hip position [m]. Frame and angle convention are gp_body.h's: x
 * forward, y up, an angle measured counter-clockwise from the downward
 * vertical, so a segment's axis (proximal to distal) is (sin a, -cos a);
 * the foot link (ankle to 5th metatarsal head) lies near alpha3 = pi/2.
 *
 * Equations of motion (Boon 2026 eq. 5, Table A2):
 *   J(q) q'' + C(q, q') q' + G(q) = Q,
 *   Q = (tau1 - tau2 + l1 (Gx cos a1 + Gy sin a1),
 *        tau2 - tau3 + l2 (Gx cos a2 + Gy sin a2),
 *        tau3        + a* (Gx cos a3 + Gy sin a3) + M_free,
 *        Fx + Gx,  Fy + Gy),
 * solved here for the five unknowns (tau1, tau2, tau3, Fx, Fy) given the
 * measured motion and the ground reaction force (GRF) G, whose point of
 * application is moved along its line of action onto the foot link
 * (Boon 2026 Appendix C) at signed distance a* from the ankle.
 *
 * Torque sign (Boon 2026 Fig. 4d): tau_i is the torque the proximal body
 * exerts ON segment i, counter-clockwise (+z) positive; tau1 acts from the
 * pelvis on the thigh. With x forward this means tau1 > 0 hip FLEXOR,
 * tau2 > 0 knee EXTENSOR, tau3 > 0 ankle DORSIFLEXOR (= OpenSim's
 * hip_flexion, knee_angle and ankle_angle generalised forces). The result
 * also carries the clinical convention: hip extensor, knee extensor and
 * ankle plantarflexor positive:
 *   hip_extensor = -tau1, knee_extensor = tau2, ankle_plantarflexor = -tau3.
 *
 * Joint power (Boon 2026 Appendix D): P = tau (omega_distal - omega_proximal)
 * [W], positive when the joint generates energy (see DEPARTURE in boon.c:
 * the printed eq. A5 reads tau (omega1 - omega2)). The proximal body of the
 * hip is the pelvis; its angular velocity is an optional input (0 if not
 * given).
 *
 * Core rules: no I/O, no globals, no allocation; the caller owns every
 * buffer. Functions that can fail return gp_status and write their outputs
 * only on success. SI units throughout.
 */
#ifndef GP_BOON_H
#define GP_BOON_H

#include <stddef.h>

#include "gp_body.h"
#include "gp_error.h"
#include "gp_savgol.h"

/** Indices into q (Boon 2026 eq. 4). */
enum { GP_BOON_A1 = 0, GP_BOON_A2, GP_BOON_A3, GP_BOON_X, GP_BOON_Y, GP_BOON_NQ };

/** Joints, proximal to distal. */
enum { GP_BOON_HIP = 0, GP_BOON_KNEE, GP_BOON_ANKLE, GP_BOON_NJ };

/**
 * The chain (Boon 2026 Table A1). thigh.length_m = l1 (hip to knee),
 * shank.length_m = l2 (knee to ankle), foot.length_m = l3 (ankle to 5th
 * metatarsal; used only to report where on the link the GRF acts);
 * com_m = a_i from the proximal joint along the segment's axis; inertia
 * about the centre of mass.
 */
typedef struct gp_boon_model {
    gp_segment thigh, shank, foot;
} gp_boon_model;

/** q, q' and q'' (units: rad, rad/s, rad/s^2 for angles; m, m/s, m/s^2). */
typedef struct gp_boon_state {
    double q[GP_BOON_NQ], qd[GP_BOON_NQ], qdd[GP_BOON_NQ];
} gp_boon_state;

/** The ground's load on the foot: force [N] at the centre of pressure
 *  [m], plus a free moment about +z [N m] (0 in Boon 2026). */
typedef struct gp_boon_grf {
    gp_vec2 force_N;
    gp_vec2 cop_m;
    double free_moment_Nm;
} gp_boon_grf;

/** One sample's result. */
typedef struct gp_boon_joints {
    double tau_Nm[GP_BOON_NJ];  /**< Boon 2026 convention (CCW on distal) */
    gp_vec2 hip_force_N;        /**< (Fx, Fy): pelvis on thigh at the hip */
    double moment_arm_m;        /**< signed a*: + ahead of the ankle along
                                     the foot link, - behind it; 0 unloaded */
    gp_vec2 application_m;      /**< (x_a, y_a) on the foot link */
} gp_boon_joints;

/** Matrices of Boon 2026 eq. 5 (Table A2, signs as derived in boon.c). */
typedef struct gp_boon_matrices {
    double J[GP_BOON_NQ][GP_BOON_NQ];
    double C[GP_BOON_NQ][GP_BOON_NQ];
    double G[GP_BOON_NQ];
} gp_boon_matrices;

/**
 * Validate a model: masses > 0, lengths > 0, 0 <= com <= length (foot: any
 * com >= 0), inertia >= 0, all finite. GP_EINVAL for NULL, GP_ERANGE with
 * *fe filled (fe may be NULL) otherwise.
 */
gp_status gp_boon_model_check(const gp_boon_model *model, gp_field_error *fe);

/** J(q), C(q, q') and G(q) of Boon 2026 Table A2. GP_EINVAL for NULL. */
gp_status gp_boon_matrices_at(const gp_boon_model *model, const gp_boon_state *s,
                              gp_boon_matrices *out);

/**
 * Boon 2026 Appendix C: where the GRF's line of action through the COP
 * crosses the foot link's line (through `ankle_m`, direction
 * (sin alpha3, -cos alpha3)). Writes the signed distance a* [m] along the
 * link from the ankle and the point. GP_ERANGE when the force is shorter
 * than min_force_N or (nearly) parallel to the link (|sin| < 1e-6): no
 * intersection. Writes outputs only on success.
 */
gp_status gp_boon_grf_on_foot(gp_vec2 ankle_m, double alpha3_rad, const gp_boon_grf *grf,
                              double min_force_N, double *a_star_m, gp_vec2 *point_m);

/**
 * Inverse dynamics of one sample: solves Boon 2026 eq. 5 for (tau, F).
 * A GRF shorter than min_force_N [N] is taken as no contact (G = 0).
 * `ankle_m` is the ankle point the GRF's line of action is intersected from
 * (Appendix C uses the ankle marker); NULL uses the model's own ankle,
 * hip + l1 e(alpha1) + l2 e(alpha2).
 * When the GRF is parallel to the foot link (no intersection) the moment of
 * the GRF about the ankle is used directly (same value the transmissibility
 * gives whenever it exists). GP_EINVAL for NULL, GP_ENOTFINITE for a
 * non-finite input. Writes *out only on success.
 */
gp_status gp_boon_inverse_dynamics(const gp_boon_model *model, const gp_boon_state *s,
                                   const gp_boon_grf *grf, double min_force_N,
                                   const gp_vec2 *ankle_m, gp_boon_joints *out);

/**
 * Appendix B: absolute angle [rad] of the segment from `prox` to `dist`
 * (counter-clockwise from the downward vertical): atan2(xd - xp, yp - yd).
 * See DEPARTURE in boon.c (the printed single-argument arctangent).
 */
double gp_boon_segment_angle(gp_vec2 prox_m, gp_vec2 dist_m);

/* ---- a whole trial ------------------------------------------------------ */

/** Marker (or joint-centre) trajectories and force-plate data, n samples at
 *  interval dt_s. All arrays length n; positions [m] in the sagittal plane. */
typedef struct gp_boon_trial {
    size_t n;
    double dt_s;
    const gp_vec2 *hip_m, *knee_m, *ankle_m, *meta_m;
    const gp_vec2 *grf_N;             /**< ground on foot */
    const gp_vec2 *cop_m;
    const double *free_moment_Nm;     /**< may be NULL (taken as 0) */
    const double *pelvis_omega_rad_s; /**< may be NULL (taken as 0): hip power */
} gp_boon_trial;

typedef struct gp_boon_options {
    gp_savgol_spec savgol;  /**< smoothing + derivatives of q (Appendix B) */
    double contact_N;       /**< |GRF| above this: stance (default 20 N) */
} gp_boon_options;

/** Defaults: window 15 samples (m = 7), cubic, 20 N contact threshold. */
gp_boon_options gp_boon_default_options(void);

/** Positive and negative work [J] of one joint in one phase. */
typedef struct gp_boon_work {
    double positive_J;  /**< integral of max(P, 0) dt, >= 0 */
    double negative_J;  /**< integral of min(P, 0) dt, <= 0 */
} gp_boon_work;

enum { GP_BOON_STANCE = 0, GP_BOON_SWING, GP_BOON_NPHASE };

/**
 * A trial's result; bind it to caller storage with gp_boon_result_bind.
 * Series of length n; q, qd, qdd hold the smoothed coordinates actually used.
 */
typedef struct gp_boon_result {
    size_t n;
    double *q[GP_BOON_NQ], *qd[GP_BOON_NQ], *qdd[GP_BOON_NQ];
    double *tau_Nm[GP_BOON_NJ];        /**< Boon 2026 sign */
    double *hip_extensor_Nm, *knee_extensor_Nm, *ankle_plantarflexor_Nm;
    double *power_W[GP_BOON_NJ];       /**< + generation */
    double *hip_force_x_N, *hip_force_y_N;
    double *moment_arm_m;              /**< signed a*, 0 in swing */
    double *ankle_x_m, *ankle_y_m;     /**< smoothed ankle marker (Appendix C) */
    unsigned char *stance;             /**< 1 where |GRF| > contact_N */
    gp_boon_work work[GP_BOON_NJ][GP_BOON_NPHASE];
} gp_boon_result;

/** Bytes of storage a result of n samples needs. */
size_t gp_boon_result_bytes(size_t n);

/** Point res's series into storage (>= gp_boon_result_bytes(n) bytes,
 *  aligned for double); the caller keeps ownership. GP_EINVAL for NULL,
 *  GP_ESIZE if too small. */
gp_status gp_boon_result_bind(gp_boon_result *res, void *storage, size_t bytes, size_t n);

/**
 * The whole pipeline: segment angles from the markers (Appendix B), angles
 * unwrapped to a continuous series, q smoothed and differentiated by
 * Savitzky-Golay (Appendix B), inverse dynamics per sample (eq. 5, Table A2,
 * Appendix C), joint powers (Appendix D) and work per phase (stance =
 * contact, swing = the rest; trapezoidal rule on max(P,0) and min(P,0)).
 * The model's segment lengths are the caller's (constant); the markers fix
 * the angles and the hip, and the (smoothed) ankle and 5th-metatarsal
 * markers the foot line the GRF is moved onto (Appendix C). res must be
 * bound for trial->n samples. Every input is checked before anything is
 * written: GP_EINVAL for NULL, GP_ESIZE for n too short for the filter or a
 * result bound for another n, GP_ENOTFINITE, GP_ERANGE (model with *fe,
 * options, dt). Writes *res only on success.
 */
gp_status gp_boon_run(const gp_boon_model *model, const gp_boon_trial *trial,
                      const gp_boon_options *opt, gp_boon_result *res, gp_field_error *fe);

/** Work in [i0, i1) of a power series sampled at dt_s (trapezoids on the
 *  positive and negative parts). GP_EINVAL, GP_ERANGE for i1 > n or i0 > i1. */
gp_status gp_boon_work_between(const double *power_W, size_t n, double dt_s, size_t i0,
                               size_t i1, gp_boon_work *out);

#endif /* GP_BOON_H */
