/**
 * @file svg.h
 * @brief Hand-written SVG line plots for the validation report: a grid of
 *        panels, each with ticked axes, unit labels and several series,
 *        and a legend. No libraries; test-side code only.
 *
 * Ownership: every pointer in these structs is borrowed for the duration of
 * svg_write_figure and not kept.
 */
#ifndef GP_VALIDATION_SVG_H
#define GP_VALIDATION_SVG_H

#include <stddef.h>

typedef enum svg_dash { SVG_SOLID = 0, SVG_DASHED, SVG_DOTTED } svg_dash;

/** How a series is drawn, and its legend label. */
typedef struct svg_style {
    const char *color; /**< any SVG colour, e.g. "#1f77b4" */
    svg_dash dash;
    double width;      /**< stroke width in px */
    const char *label; /**< legend text */
} svg_style;

/** One curve; non-finite y values break the line. */
typedef struct svg_series {
    const double *x, *y;
    size_t n;
    svg_style style;
    /** 0: the panel's y range includes this curve; 1: it does not (the
     *  curve is clipped at the panel's edges where it leaves the range). */
    int no_autoscale;
} svg_series;

typedef struct svg_panel {
    const char *title;
    const char *xlabel;
    const char *ylabel;
    double xmin, xmax;      /**< fixed x range (e.g. 0..100 %) */
    const svg_series *series;
    size_t nseries;
    const double *vlines;   /**< faint vertical markers at these x (may be NULL) */
    size_t nvlines;
} svg_panel;

typedef struct svg_figure {
    const char *title;
    const char *subtitle;    /**< may be NULL */
    const svg_panel *panels;
    size_t npanels;
    size_t cols;             /**< panels per row (>= 1) */
    const svg_style *legend; /**< legend entries */
    size_t nlegend;
    const char *legend_note; /**< one extra line under the legend, may be NULL */
} svg_figure;

/** Write the figure to `path`. 0 on success, -1 with a message in err. */
int svg_write_figure(const char *path, const svg_figure *fig, char *err,
                     size_t errlen);

#endif /* GP_VALIDATION_SVG_H */
