/**
 * @file gp_savgol.h
 * @brief Savitzky-Golay smoothing and differentiation of a uniformly
 *        sampled series (Savitzky & Golay, Anal. Chem. 36:1627, 1964).
 *
 * Each output sample is the k-th derivative, at that sample, of the
 * polynomial of degree `order` fitted by least squares to the `window`
 * samples (window = 2 * half_window + 1) around it. The weights are computed
 * here from the least-squares normal equations (no tabulated coefficients):
 * for sample offsets u_j = j / half_window, j = -m..m, the weight of sample j
 * for the k-th derivative at offset u0 is
 *   h_j = sum_i u_j^i y_i,   (A^T A) y = b,   A_ji = u_j^i,
 *   b_i = d^k(u^i)/du^k at u0 = i!/(i-k)! u0^(i-k),
 * divided by (half_window * dt)^k to return to seconds. Offsets are scaled
 * to [-1, 1] so the normal equations stay well conditioned up to
 * GP_SAVGOL_MAX_ORDER.
 *
 * Edge handling ("polynomial at the edge", as SciPy's mode='interp'): the
 * first half_window outputs use the polynomial fitted to the first full
 * window, evaluated at their own offsets (u0 = (i - m) / m); the last
 * half_window likewise with the last full window. No padding or reflection
 * is invented, so a polynomial of degree <= order is reproduced exactly
 * everywhere, edges included; the edge outputs are noisier than interior
 * ones (a one-sided fit).
 *
 * Pure functions: no globals, no allocation, thread-safe. Inputs and
 * outputs are in the caller's unit; a derivative is in unit / s^k.
 */
#ifndef GP_SAVGOL_H
#define GP_SAVGOL_H

#include <stddef.h>

#include "gp_error.h"

/** Highest polynomial order accepted. */
#define GP_SAVGOL_MAX_ORDER 10
/** Largest half window accepted (window up to 2 * 500 + 1 samples). */
#define GP_SAVGOL_MAX_HALF_WINDOW 500

/** A filter: window 2 * half_window + 1 samples, polynomial `order`. */
typedef struct gp_savgol_spec {
    size_t half_window;  /**< m >= 1 */
    unsigned order;      /**< 0 <= order <= min(2m, GP_SAVGOL_MAX_ORDER) */
} gp_savgol_spec;

/**
 * The 2m+1 weights giving the `deriv`-th derivative [unit / s^deriv] at the
 * window sample `eval_index` (0 .. 2m; m is the centre) of the polynomial
 * fitted to the window: value = sum_j w[j] x[j] with x[0] the window's first
 * sample. dt_s is the sampling interval [s] (ignored when deriv = 0).
 * `w_len` must be >= 2m+1. GP_EINVAL for NULL, GP_ERANGE for a bad spec,
 * eval_index, deriv > order or dt_s <= 0 (or not finite), GP_ESIZE for a
 * short w. Writes w only on success.
 */
gp_status gp_savgol_weights(const gp_savgol_spec *spec, unsigned deriv,
                            size_t eval_index, double dt_s, double *w, size_t w_len);

/**
 * Filter a series: out[i] = deriv-th derivative at sample i [unit / s^deriv]
 * (deriv = 0: the smoothed value), edges as in the file comment. Needs
 * n >= 2m+1 (GP_ESIZE otherwise). Non-finite input: GP_ENOTFINITE.
 * `out` must not overlap `x`. Writes out only on success.
 */
gp_status gp_savgol_filter(const gp_savgol_spec *spec, unsigned deriv, double dt_s,
                           const double *x, size_t n, double *out);

/**
 * Schafer's rule for the -3 dB cut-off of a smoothing Savitzky-Golay filter
 * (Schafer, IEEE Signal Process. Mag. 28(4):111, 2011, eq. 11):
 * f_c / (f_s / 2) ~ (order + 1) / (3.2 m - 4.6). gp_savgol_cutoff_hz gives
 * f_c [Hz] of the filter at sampling rate rate_hz [Hz];
 * gp_savgol_half_window_for_cutoff the half window m whose f_c is nearest
 * cutoff_hz (the rule solved for m, rounded), for choosing a filter beside a
 * lab's low-pass.
 */
double gp_savgol_cutoff_hz(const gp_savgol_spec *spec, double rate_hz);
size_t gp_savgol_half_window_for_cutoff(unsigned order, double rate_hz, double cutoff_hz);

#endif /* GP_SAVGOL_H */
