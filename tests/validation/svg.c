/**
 * @file svg.c
 * @brief SVG line plots (see svg.h).
 */
#include "svg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "csv.h"

/* Geometry of one panel cell, px. */
#define PANEL_W 380.0
#define PANEL_H 250.0
#define PAD_L 64.0
#define PAD_R 16.0
#define PAD_T 30.0
#define PAD_B 46.0
#define HEAD_H 64.0

static void put_text(FILE *f, const char *s)
{
    for (; s != NULL && *s != '\0'; s++) {
        switch (*s) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        default: fputc(*s, f); break;
        }
    }
}

/** A "nice" tick step (1, 2, 2.5 or 5 times a power of ten) for ~target ticks. */
static double nice_step(double span, double target)
{
    if (!(span > 0.0))
        return 1.0;
    double raw = span / target;
    double p = pow(10.0, floor(log10(raw)));
    double m = raw / p;
    double s;
    if (m <= 1.0)
        s = 1.0;
    else if (m <= 2.0)
        s = 2.0;
    else if (m <= 2.5)
        s = 2.5;
    else if (m <= 5.0)
        s = 5.0;
    else
        s = 10.0;
    return s * p;
}

static int decimals_for(double step)
{
    int d = 0;
    double s = step;
    while (d < 6 && fabs(s - round(s)) > 1e-9 * fmax(1.0, fabs(s))) {
        s *= 10.0;
        d++;
    }
    return d;
}

static void dash_attr(FILE *f, svg_dash d, double width)
{
    if (d == SVG_DASHED)
        fprintf(f, " stroke-dasharray=\"%.1f,%.1f\"", 4.0 * width + 2.0,
                2.0 * width + 1.5);
    else if (d == SVG_DOTTED)
        fprintf(f, " stroke-dasharray=\"0.1,%.1f\" stroke-linecap=\"round\"",
                2.2 * width + 0.8);
}

static void draw_panel(FILE *f, const svg_panel *p, double ox, double oy,
                       size_t idx)
{
    double pw = PANEL_W - PAD_L - PAD_R, ph = PANEL_H - PAD_T - PAD_B;
    double x0 = ox + PAD_L, y0 = oy + PAD_T; /* top-left of the plot area */

    /* y range over every finite point */
    double lo = INFINITY, hi = -INFINITY;
    for (size_t s = 0; s < p->nseries; s++)
        for (size_t i = 0; i < p->series[s].n && !p->series[s].no_autoscale; i++) {
            double v = p->series[s].y[i];
            if (isfinite(v)) {
                lo = fmin(lo, v);
                hi = fmax(hi, v);
            }
        }
    if (!isfinite(lo)) {
        lo = -1.0;
        hi = 1.0;
    }
    if (hi - lo < 1e-12) {
        lo -= 0.5;
        hi += 0.5;
    }
    double step = nice_step(hi - lo, 5.0);
    lo = floor(lo / step + 1e-9) * step;
    hi = ceil(hi / step - 1e-9) * step;
    double xlo = p->xmin, xhi = p->xmax;
    if (!(xhi > xlo)) {
        xlo = 0.0;
        xhi = 1.0;
    }
    double xstep = nice_step(xhi - xlo, 5.0);

#define SX(v) (x0 + ((v) - xlo) / (xhi - xlo) * pw)
#define SY(v) (y0 + ph - ((v) - lo) / (hi - lo) * ph)

    fprintf(f, "<g>\n<clipPath id=\"clip%zu\"><rect x=\"%.2f\" y=\"%.2f\" "
               "width=\"%.2f\" height=\"%.2f\"/></clipPath>\n",
            idx, x0, y0, pw, ph);
    /* grid and ticks */
    int yd = decimals_for(step), xd = decimals_for(xstep);
    long nyt = lround((hi - lo) / step);
    for (long k = 0; k <= nyt; k++) {
        double t = lo + (double)k * step;
        double v = fabs(t) < step * 1e-6 ? 0.0 : t;
        double y = SY(v);
        fprintf(f, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" "
                   "stroke=\"#e4e4e4\" stroke-width=\"1\"/>\n",
                x0, y, x0 + pw, y);
        fprintf(f, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" "
                   "stroke=\"#000\" stroke-width=\"1\"/>\n",
                x0 - 4.0, y, x0, y);
        fprintf(f, "<text x=\"%.2f\" y=\"%.2f\" text-anchor=\"end\" "
                   "font-size=\"11\">%.*f</text>\n",
                x0 - 7.0, y + 3.8, yd, v);
    }
    long nxt = lround(floor((xhi - xlo) / xstep + 1e-6));
    for (long k = 0; k <= nxt; k++) {
        double t = xlo + (double)k * xstep;
        double x = SX(t);
        fprintf(f, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" "
                   "stroke=\"#e4e4e4\" stroke-width=\"1\"/>\n",
                x, y0, x, y0 + ph);
        fprintf(f, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" "
                   "stroke=\"#000\" stroke-width=\"1\"/>\n",
                x, y0 + ph, x, y0 + ph + 4.0);
        fprintf(f, "<text x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\" "
                   "font-size=\"11\">%.*f</text>\n",
                x, y0 + ph + 16.0, xd, t);
    }
    for (size_t i = 0; i < p->nvlines; i++) {
        double v = p->vlines[i];
        if (v < xlo || v > xhi)
            continue;
        fprintf(f, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" "
                   "stroke=\"#b0b0b0\" stroke-width=\"1\" "
                   "stroke-dasharray=\"2,3\"/>\n",
                SX(v), y0, SX(v), y0 + ph);
    }
    if (lo < 0.0 && hi > 0.0)
        fprintf(f, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" "
                   "stroke=\"#888\" stroke-width=\"1\"/>\n",
                x0, SY(0.0), x0 + pw, SY(0.0));
    /* curves */
    for (size_t s = 0; s < p->nseries; s++) {
        const svg_series *se = &p->series[s];
        int pen = 0;
        fprintf(f, "<path clip-path=\"url(#clip%zu)\" fill=\"none\" "
                   "stroke=\"%s\" stroke-width=\"%.2f\" "
                   "stroke-linejoin=\"round\"",
                idx, se->style.color, se->style.width);
        dash_attr(f, se->style.dash, se->style.width);
        fputs(" d=\"", f);
        for (size_t i = 0; i < se->n; i++) {
            if (!isfinite(se->y[i]) || !isfinite(se->x[i])) {
                pen = 0;
                continue;
            }
            fprintf(f, "%s%.2f %.2f", pen ? " L" : (i ? " M" : "M"),
                    SX(se->x[i]), SY(se->y[i]));
            pen = 1;
        }
        fputs("\"/>\n", f);
    }
    /* frame, labels */
    fprintf(f, "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" "
               "fill=\"none\" stroke=\"#000\" stroke-width=\"1\"/>\n",
            x0, y0, pw, ph);
    fprintf(f, "<text x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\" "
               "font-size=\"13\" font-weight=\"bold\">",
            x0 + pw / 2.0, oy + PAD_T - 10.0);
    put_text(f, p->title);
    fputs("</text>\n", f);
    fprintf(f, "<text x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\" "
               "font-size=\"11\">",
            x0 + pw / 2.0, y0 + ph + 34.0);
    put_text(f, p->xlabel);
    fputs("</text>\n", f);
    fprintf(f, "<text transform=\"translate(%.2f,%.2f) rotate(-90)\" "
               "text-anchor=\"middle\" font-size=\"11\">",
            ox + 16.0, y0 + ph / 2.0);
    put_text(f, p->ylabel);
    fputs("</text>\n</g>\n", f);
#undef SX
#undef SY
}

/* Legend geometry, shared by draw_legend and the figure's height. */
#define LEG_TITLE_DY 24.0
#define LEG_ENTRY_DY 22.0
#define LEG_NOTE_GAP 6.0
#define LEG_NOTE_DY 15.0

/** Baseline of the legend's last text line, relative to the cell's top. */
static double legend_last_baseline(const svg_figure *fig)
{
    double y = PAD_T + 10.0 + LEG_TITLE_DY + LEG_ENTRY_DY * (double)fig->nlegend;
    if (fig->legend_note != NULL && fig->legend_note[0] != '\0') {
        size_t lines = 1;
        for (const char *s = fig->legend_note; *s != '\0'; s++)
            lines += s[0] == '\n' && s[1] != '\0';
        return y + LEG_NOTE_GAP + LEG_NOTE_DY * (double)(lines - 1);
    }
    return y - LEG_ENTRY_DY;
}

static void draw_legend(FILE *f, const svg_figure *fig, double ox, double oy)
{
    double x = ox + PAD_L, y = oy + PAD_T + 10.0;
    fprintf(f, "<g>\n<text x=\"%.2f\" y=\"%.2f\" font-size=\"13\" "
               "font-weight=\"bold\">Legend</text>\n",
            x, y);
    y += LEG_TITLE_DY;
    for (size_t i = 0; i < fig->nlegend; i++) {
        const svg_style *s = &fig->legend[i];
        fprintf(f, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" "
                   "stroke=\"%s\" stroke-width=\"%.2f\"",
                x, y - 4.0, x + 44.0, y - 4.0, s->color, s->width);
        dash_attr(f, s->dash, s->width);
        fputs("/>\n", f);
        fprintf(f, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"12\">", x + 54.0,
                y);
        put_text(f, s->label);
        fputs("</text>\n", f);
        y += LEG_ENTRY_DY;
    }
    if (fig->legend_note != NULL) {
        /* split the note at '\n' into lines */
        const char *s = fig->legend_note;
        y += LEG_NOTE_GAP;
        while (*s != '\0') {
            const char *e = strchr(s, '\n');
            size_t n = e ? (size_t)(e - s) : strlen(s);
            char line[256];
            if (n >= sizeof line)
                n = sizeof line - 1;
            memcpy(line, s, n);
            line[n] = '\0';
            fprintf(f, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"11\" "
                       "fill=\"#444\">",
                    x, y);
            put_text(f, line);
            fputs("</text>\n", f);
            y += LEG_NOTE_DY;
            s += n;
            if (*s == '\n')
                s++;
        }
    }
    fputs("</g>\n", f);
}

int svg_write_figure(const char *path, const svg_figure *fig, char *err,
                     size_t errlen)
{
    size_t cols = fig->cols ? fig->cols : 1;
    size_t cells = fig->npanels + (fig->nlegend ? 1u : 0u);
    size_t rows = (cells + cols - 1) / cols;
    double W = PANEL_W * (double)cols, H = HEAD_H + PANEL_H * (double)rows;
    if (fig->nlegend) {
        /* a long legend note may run past its cell: grow the figure */
        double bottom = HEAD_H + PANEL_H * (double)(fig->npanels / cols) +
                        legend_last_baseline(fig) + 10.0;
        if (bottom > H)
            H = ceil(bottom);
    }
    char tmp[VD_TMP_LEN];
    FILE *f = vd_create_tmp(path, tmp, err, errlen);
    if (f == NULL)
        return -1;
    fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
               "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" "
               "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" "
               "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n",
            W, H, W, H);
    fprintf(f, "<rect width=\"100%%\" height=\"100%%\" fill=\"#fff\"/>\n");
    fprintf(f, "<text x=\"%.2f\" y=\"26\" text-anchor=\"middle\" "
               "font-size=\"16\" font-weight=\"bold\">",
            W / 2.0);
    put_text(f, fig->title);
    fputs("</text>\n", f);
    if (fig->subtitle != NULL) {
        fprintf(f, "<text x=\"%.2f\" y=\"48\" text-anchor=\"middle\" "
                   "font-size=\"12\" fill=\"#333\">",
                W / 2.0);
        put_text(f, fig->subtitle);
        fputs("</text>\n", f);
    }
    for (size_t i = 0; i < fig->npanels; i++) {
        double ox = PANEL_W * (double)(i % cols);
        double oy = HEAD_H + PANEL_H * (double)(i / cols);
        draw_panel(f, &fig->panels[i], ox, oy, i);
    }
    if (fig->nlegend) {
        size_t i = fig->npanels;
        draw_legend(f, fig, PANEL_W * (double)(i % cols),
                    HEAD_H + PANEL_H * (double)(i / cols));
    }
    fputs("</svg>\n", f);
    return vd_replace_with_tmp(f, tmp, path, err, errlen);
}
