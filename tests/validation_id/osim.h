/** @file osim.h  @brief Numbers from an OpenSim .osim model (osim.c). */
#ifndef GP_VALIDATION_OSIM_H
#define GP_VALIDATION_OSIM_H

#include <stddef.h>

typedef struct osim_body_t {
    double mass_kg;
    double com_m[3];    /**< in the body frame */
    double izz_kg_m2;   /**< about the mass centre, sagittal axis */
} osim_body_t;

/** 0 on success, -1 if not found. xml is NUL-terminated. */
int osim_body(const char *xml, const char *body, osim_body_t *out);
/** The joint's parent offset frame translation (in the parent body). */
int osim_joint_parent_offset(const char *xml, const char *joint, double t_m[3]);
/** A marker's body (last path component) and location in that body. */
int osim_marker(const char *xml, const char *marker, char *body, size_t body_len,
                double loc_m[3]);



/** The which-th (0-based) SimmSpline of a joint's transform: knots x, y
 *  (up to max), their count and the MultiplierFunction scale after it. */
int osim_joint_spline(const char *xml, const char *joint, int which, double *x, double *y,
                      size_t max, size_t *n, double *scale);
#endif
