/**
 * @file ren_dual.h
 * @brief Forward-mode dual numbers for the Ren model (internal to core/ren).
 *
 * A value with its derivatives along REN_ND local directions: the angle,
 * angular velocity and angular acceleration of the seven segments at one
 * sample time (3 x 7 = 21). Everything the model computes at a sample is a
 * smooth function of those 21 numbers, so one pass with these duals gives
 * exact first derivatives; the chain to the 44 Fourier coefficients is the
 * (linear) Fourier basis, applied afterwards (ren.c).
 */
#ifndef GP_REN_DUAL_H
#define GP_REN_DUAL_H

#include <math.h>
#include <string.h>

#define REN_ND 21

typedef struct rd {
    double v;
    double d[REN_ND];
} rd;

typedef struct rd2 {
    rd x, y;
} rd2;

static inline rd rd_c(double v)
{
    rd r;
    memset(&r, 0, sizeof r);
    r.v = v;
    return r;
}

static inline rd rd_var(double v, int dir)
{
    rd r = rd_c(v);
    r.d[dir] = 1.0;
    return r;
}

static inline rd rd_add(rd a, rd b)
{
    a.v += b.v;
    for (int i = 0; i < REN_ND; i++)
        a.d[i] += b.d[i];
    return a;
}

static inline rd rd_sub(rd a, rd b)
{
    a.v -= b.v;
    for (int i = 0; i < REN_ND; i++)
        a.d[i] -= b.d[i];
    return a;
}

static inline rd rd_scale(rd a, double k)
{
    a.v *= k;
    for (int i = 0; i < REN_ND; i++)
        a.d[i] *= k;
    return a;
}

static inline rd rd_addc(rd a, double k)
{
    a.v += k;
    return a;
}

static inline rd rd_mul(rd a, rd b)
{
    rd r;
    r.v = a.v * b.v;
    for (int i = 0; i < REN_ND; i++)
        r.d[i] = a.d[i] * b.v + a.v * b.d[i];
    return r;
}

/** a + k b */
static inline rd rd_axpy(rd a, double k, rd b)
{
    a.v += k * b.v;
    for (int i = 0; i < REN_ND; i++)
        a.d[i] += k * b.d[i];
    return a;
}

/** f(a) given f(a.v) and f'(a.v). */
static inline rd rd_chain(rd a, double f, double df)
{
    rd r;
    r.v = f;
    for (int i = 0; i < REN_ND; i++)
        r.d[i] = df * a.d[i];
    return r;
}

static inline rd rd_sin(rd a) { return rd_chain(a, sin(a.v), cos(a.v)); }
static inline rd rd_cos(rd a) { return rd_chain(a, cos(a.v), -sin(a.v)); }

static inline rd rd_sqrt(rd a)
{
    const double s = sqrt(a.v);
    return rd_chain(a, s, s > 0.0 ? 0.5 / s : 0.0);
}

static inline rd2 rd2_add(rd2 a, rd2 b)
{
    rd2 r = {rd_add(a.x, b.x), rd_add(a.y, b.y)};
    return r;
}

static inline rd2 rd2_sub(rd2 a, rd2 b)
{
    rd2 r = {rd_sub(a.x, b.x), rd_sub(a.y, b.y)};
    return r;
}

static inline rd2 rd2_scale(rd2 a, double k)
{
    rd2 r = {rd_scale(a.x, k), rd_scale(a.y, k)};
    return r;
}

/** planar cross product a x b (z component) */
static inline rd rd2_cross(rd2 a, rd2 b)
{
    return rd_sub(rd_mul(a.x, b.y), rd_mul(a.y, b.x));
}

#endif /* GP_REN_DUAL_H */
