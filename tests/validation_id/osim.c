/**
 * @file osim.c
 * @brief The few numbers the validation needs from an OpenSim 4 .osim model
 *        (body mass, mass centre, inertia; a joint's parent-frame offset; a
 *        marker's location), found by plain text search. Not an XML parser:
 *        it relies on the element order OpenSim writes (a joint's first
 *        <translation> is its parent offset frame's).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "osim.h"

/* The text right after `<tag>` at or after p, before `limit` (NULL: none). */
static const char *after_tag(const char *p, const char *tag, const char *limit)
{
    char open[96];
    snprintf(open, sizeof open, "<%s>", tag);
    const char *q = strstr(p, open);
    if (!q || (limit && q >= limit))
        return NULL;
    return q + strlen(open);
}

static int read3(const char *p, double v[3])
{
    char *end;
    for (int k = 0; k < 3; k++) {
        v[k] = strtod(p, &end);
        if (end == p)
            return -1;
        p = end;
    }
    return 0;
}

/* Start of the element `<kind name="name">` (kind may be a suffix, e.g.
 * "Joint" matches PinJoint/CustomJoint), or NULL. */
static const char *element(const char *xml, const char *kind, const char *name)
{
    char pat[160];
    snprintf(pat, sizeof pat, "%s name=\"%s\">", kind, name);
    return strstr(xml, pat);
}

int osim_body(const char *xml, const char *body, osim_body_t *out)
{
    const char *b = element(xml, "<Body", body);
    if (!b)
        return -1;
    const char *end = strstr(b, "</Body>");
    const char *p;
    double v[6];
    if (!(p = after_tag(b, "mass", end)))
        return -1;
    out->mass_kg = strtod(p, NULL);
    if (!(p = after_tag(b, "mass_center", end)) || read3(p, out->com_m) != 0)
        return -1;
    if (!(p = after_tag(b, "inertia", end)) || read3(p, v) != 0)
        return -1;
    out->izz_kg_m2 = v[2]; /* Ixx Iyy Izz Ixy Ixz Iyz: z is the sagittal axis */
    return 0;
}

int osim_joint_parent_offset(const char *xml, const char *joint, double t_m[3])
{
    const char *j = element(xml, "Joint", joint);
    if (!j)
        return -1;
    const char *p = after_tag(j, "translation", NULL);
    return p ? read3(p, t_m) : -1;
}

int osim_marker(const char *xml, const char *marker, char *body, size_t body_len,
                double loc_m[3])
{
    const char *m = element(xml, "<Marker", marker);
    if (!m)
        return -1;
    const char *end = strstr(m, "</Marker>");
    const char *p = after_tag(m, "socket_parent_frame", end);
    if (!p)
        return -1;
    const char *slash = strrchr(p, '<');
    const char *b = p;
    for (const char *q = p; q < slash && *q != '<'; q++)
        if (*q == '/')
            b = q + 1;
    size_t k = 0;
    while (b[k] && b[k] != '<' && k + 1 < body_len) {
        body[k] = b[k];
        k++;
    }
    body[k] = '\0';
    if (!(p = after_tag(m, "location", end)))
        return -1;
    return read3(p, loc_m);
}

int osim_joint_spline(const char *xml, const char *joint, int which, double *x, double *y,
                      size_t max, size_t *n, double *scale)
{
    const char *p = element(xml, "Joint", joint);
    if (!p)
        return -1;
    const char *end = strstr(p, "Joint>"); /* the closing tag of this joint */
    for (int k = 0; k <= which; k++) {
        p = strstr(p + 1, "<SimmSpline>");
        if (!p || (end && p > end))
            return -1;
    }
    const char *px = after_tag(p, "x", end), *py = after_tag(p, "y", end);
    const char *ps = after_tag(p, "scale", end);
    if (!px || !py || !ps)
        return -1;
    size_t k = 0;
    char *e1, *e2;
    while (k < max) {
        const double a = strtod(px, &e1), b = strtod(py, &e2);
        if (e1 == px || e2 == py)
            break;
        x[k] = a;
        y[k] = b;
        k++;
        px = e1;
        py = e2;
    }
    *n = k;
    *scale = strtod(ps, NULL);
    return k >= 2 ? 0 : -1;
}
