/**
 * @file savgol.c
 * @brief Savitzky-Golay weights by least squares, and the filter with
 *        polynomial-at-the-edge handling. Method and edge rule: gp_savgol.h.
 *
 * Savitzky & Golay (1964): the smoothed value / derivative at a sample is a
 * fixed linear combination of the window's samples, the combination being
 * row k of (A^T A)^-1 A^T for the Vandermonde matrix A of the window
 * (their eq. 4-6, written here for an arbitrary evaluation point so the same
 * code serves the edges).
 */
#include <math.h>

#include "gp_savgol.h"

enum { NP_MAX = GP_SAVGOL_MAX_ORDER + 1, WIN_MAX = 2 * GP_SAVGOL_MAX_HALF_WINDOW + 1 };

static int spec_ok(const gp_savgol_spec *s)
{
    return s->half_window >= 1 && s->half_window <= GP_SAVGOL_MAX_HALF_WINDOW &&
           s->order <= GP_SAVGOL_MAX_ORDER && (size_t)s->order <= 2 * s->half_window;
}

/* Solve the np x np system a y = b in place (Gaussian elimination with
 * partial pivoting); a is row-major NP_MAX wide. 0 on success. */
static int solve_small(double a[NP_MAX][NP_MAX], double b[NP_MAX], size_t np)
{
    for (size_t c = 0; c < np; c++) {
        size_t piv = c;
        for (size_t r = c + 1; r < np; r++)
            if (fabs(a[r][c]) > fabs(a[piv][c]))
                piv = r;
        if (!(fabs(a[piv][c]) > 0.0))
            return -1;
        if (piv != c) {
            for (size_t k = 0; k < np; k++) {
                const double t = a[c][k];
                a[c][k] = a[piv][k];
                a[piv][k] = t;
            }
            const double t = b[c];
            b[c] = b[piv];
            b[piv] = t;
        }
        for (size_t r = c + 1; r < np; r++) {
            const double f = a[r][c] / a[c][c];
            for (size_t k = c; k < np; k++)
                a[r][k] -= f * a[c][k];
            b[r] -= f * b[c];
        }
    }
    for (size_t c = np; c-- > 0;) {
        double s = b[c];
        for (size_t k = c + 1; k < np; k++)
            s -= a[c][k] * b[k];
        b[c] = s / a[c][c];
    }
    return 0;
}

/* Weights (spec already checked, deriv <= order, eval_index <= 2m). */
static int weights(const gp_savgol_spec *spec, unsigned deriv, size_t eval_index,
                   double dt_s, double *w)
{
    const size_t m = spec->half_window, nw = 2 * m + 1, np = (size_t)spec->order + 1;
    const double md = (double)m;
    double ata[NP_MAX][NP_MAX] = {{0.0}};
    double y[NP_MAX] = {0.0};
    /* Normal matrix A^T A with A_ji = u_j^i, u_j = (j - m) / m in [-1, 1]
     * (Savitzky & Golay 1964, eq. 5, on scaled abscissae). */
    for (size_t j = 0; j < nw; j++) {
        const double u = ((double)j - md) / md;
        double pw[2 * NP_MAX];
        pw[0] = 1.0;
        for (size_t k = 1; k < 2 * np - 1; k++)
            pw[k] = pw[k - 1] * u;
        for (size_t r = 0; r < np; r++)
            for (size_t c = 0; c < np; c++)
                ata[r][c] += pw[r + c];
    }
    /* b_i = d^k/du^k (u^i) at u0 = i!/(i-k)! u0^(i-k). */
    const double u0 = ((double)eval_index - md) / md;
    for (size_t i = deriv; i < np; i++) {
        double f = 1.0;
        for (size_t k = 0; k < deriv; k++)
            f *= (double)(i - k);
        y[i] = f * pow(u0, (double)(i - deriv));
    }
    if (solve_small(ata, y, np) != 0)
        return -1;
    /* h_j = sum_i u_j^i y_i, then d/dt = d/du / (m dt). */
    const double scale = deriv == 0 ? 1.0 : pow(md * dt_s, -(double)deriv);
    for (size_t j = 0; j < nw; j++) {
        const double u = ((double)j - md) / md;
        double s = 0.0, p = 1.0;
        for (size_t i = 0; i < np; i++) {
            s += y[i] * p;
            p *= u;
        }
        w[j] = s * scale;
    }
    return 0;
}

static gp_status check(const gp_savgol_spec *spec, unsigned deriv, double dt_s)
{
    if (!spec_ok(spec) || deriv > spec->order)
        return GP_ERANGE;
    if (deriv > 0 && !(isfinite(dt_s) && dt_s > 0.0))
        return GP_ERANGE;
    return GP_OK;
}

gp_status gp_savgol_weights(const gp_savgol_spec *spec, unsigned deriv,
                            size_t eval_index, double dt_s, double *w, size_t w_len)
{
    if (!spec || !w)
        return GP_EINVAL;
    gp_status st = check(spec, deriv, dt_s);
    if (st != GP_OK)
        return st;
    if (eval_index > 2 * spec->half_window)
        return GP_ERANGE;
    if (w_len < 2 * spec->half_window + 1)
        return GP_ESIZE;
    double tmp[WIN_MAX];
    if (weights(spec, deriv, eval_index, dt_s, tmp) != 0)
        return GP_ENUMERIC;
    for (size_t j = 0; j < 2 * spec->half_window + 1; j++)
        w[j] = tmp[j];
    return GP_OK;
}

gp_status gp_savgol_filter(const gp_savgol_spec *spec, unsigned deriv, double dt_s,
                           const double *x, size_t n, double *out)
{
    if (!spec || !x || !out)
        return GP_EINVAL;
    gp_status st = check(spec, deriv, dt_s);
    if (st != GP_OK)
        return st;
    const size_t m = spec->half_window, nw = 2 * m + 1;
    if (n < nw)
        return GP_ESIZE;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return GP_ENOTFINITE;
    double w[WIN_MAX];
    /* Interior: the centred weights, once. Checked before writing out. */
    if (weights(spec, deriv, m, dt_s, w) != 0)
        return GP_ENUMERIC;
    double we[WIN_MAX];
    if (weights(spec, deriv, 0, dt_s, we) != 0)
        return GP_ENUMERIC;
    for (size_t i = m; i + m < n; i++) {
        double s = 0.0;
        for (size_t j = 0; j < nw; j++)
            s += w[j] * x[i - m + j];
        out[i] = s;
    }
    /* Edges: the first / last full window's polynomial at the sample's own
     * offset (gp_savgol.h). The solve cannot fail here: same normal matrix
     * as above, which was solved. */
    for (size_t e = 0; e < m; e++) {
        (void)weights(spec, deriv, e, dt_s, we);
        double s = 0.0;
        for (size_t j = 0; j < nw; j++)
            s += we[j] * x[j];
        out[e] = s;
        (void)weights(spec, deriv, nw - 1 - e, dt_s, we);
        s = 0.0;
        for (size_t j = 0; j < nw; j++)
            s += we[j] * x[n - nw + j];
        out[n - 1 - e] = s;
    }
    return GP_OK;
}

/* Schafer (2011) eq. 11, both ways (gp_savgol.h) */
double gp_savgol_cutoff_hz(const gp_savgol_spec *spec, double rate_hz)
{
    return (spec->order + 1) / (3.2 * (double)spec->half_window - 4.6) * (rate_hz / 2.0);
}

size_t gp_savgol_half_window_for_cutoff(unsigned order, double rate_hz, double cutoff_hz)
{
    return (size_t)lround(((order + 1) * (rate_hz / 2.0) / cutoff_hz + 4.6) / 3.2);
}
