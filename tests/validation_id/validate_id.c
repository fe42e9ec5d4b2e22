/**
 * @file validate_id.c
 * @brief Boon 2026 inverse dynamics (core/boon) against OpenSim's own
 *        inverse dynamics of its example walking trial subject01_walk.
 *
 *   validate_id --data DIR --out DOCS
 *
 * reads DIR/raw/{subject01_walk.trc, subject01_static.trc,
 * subject01_walk_grf.mot, subject01_walk_ID.sto, subject01.osim} through
 * the lab-data readers (gp_lab.h), builds the thigh-shank-foot chain of each
 * leg from the markers, runs gp_boon_run, and writes
 * DOCS/validation-inverse-dynamics.md and
 * DOCS/figures/inverse_dynamics_subject01.svg. The document is generated:
 * never edit it by hand. No dates or host names go into it, so it only
 * changes when the results do.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_boon.h"
#include "gp_lab.h"
#include "gp_savgol.h"
#include "gp_stats.h"
#include "../validation/labfiles.h"
#include "osim.h"

typedef gp_v3 v3;
typedef gp_frame3 frame3;

static void die(const char *what, const char *detail)
{
    vd_die("validate_id", what, detail);
}

/* ---- files ------------------------------------------------------------------ */

static char *slurp(const char *dir, const char *name, size_t *len)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/raw/%s", dir, name);
    return vd_slurp("validate_id", path, len);
}

static gp_lab_markers *read_trc(const char *dir, const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/raw/%s", dir, name);
    return vd_read_trc("validate_id", path);
}

static gp_lab_table *read_mot(const char *dir, const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/raw/%s", dir, name);
    return vd_read_mot("validate_id", path);
}

static long marker_idx(const gp_lab_markers *m, const char *name)
{
    return vd_marker("validate_id", m, name);
}

static v3 mk(const gp_lab_markers *m, long idx, size_t f) { return vd_marker_at(m, idx, f); }

static v3 mkn(const gp_lab_markers *m, const char *name, size_t f)
{
    return mk(m, marker_idx(m, name), f);
}

/* ---- technical frames, calibration, hip centres: gp_markers.h, labfiles.h ---- */

static v3 calibrate(const gp_lab_markers *st, const char *c1, const char *c2,
                    const char *c3, const char *l1, const char *l2)
{
    return vd_calibrate("validate_id", st, c1, c2, c3, l1, l2);
}

/* ---- interpolation ------------------------------------------------------------ */

static double interp(const double *t, const double *y, size_t stride, size_t n, double tq)
{
    return gp_lab_interp(t, y, stride, n, tq);
}

/* ---- one side ------------------------------------------------------------------ */

enum { NVAR_SG = 3 };

typedef struct side_t {
    const char *name;   /* "right" / "left" */
    char p;             /* 'R' / 'L' */
    double sign;        /* +1 right, -1 left (z) */
    size_t n;
    double dt;
    gp_vec2 *hip_a, *hip_b, *knee, *ankle, *meta, *grf, *cop;
    gp_vec2 *ik[4];        /* hip, knee, ankle, meta from OpenSim's IK (variant C) */
    double *mz, *pelvis_w;
    gp_boon_model model_a, model_b, model_c;
    double l_open[3];      /* OpenSim's hip-knee, knee-ankle, ankle-meta (sagittal) */
    double hip_ab_mm;      /* mean distance between the two hip centres */
    double ankle_dev_mm;   /* mean |model ankle - ankle marker| */
    double dev_mm[4][2];   /* mean (x, y) of marker-based point - IK point, stance */
    double len_sd_mm[3];   /* s.d. of the marker segment lengths */
    size_t i0, i1;         /* gait cycle, frames [i0, i1] */
    double hs0, hs1, to;   /* heel strike, next heel strike, toe off [s] */
    const double *ref[3];  /* OpenSim, clinical sign */
    double *refbuf;
} side_t;

typedef struct agree3 {
    gp_agreement a[3];
    double peak_ref[3], peak_ours[3];
} agree3;

static void model_for(side_t *s, const char *xml, const gp_vec2 *hip, const gp_vec2 *knee,
                      const gp_vec2 *ankle, const gp_vec2 *meta, gp_boon_model *md)
{
    char fem[16], tib[16], tal[16], cal[16], toe[16], sub[16], mtp[16], ank[16], mk_[32];
    snprintf(fem, sizeof fem, "femur_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(tib, sizeof tib, "tibia_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(tal, sizeof tal, "talus_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(cal, sizeof cal, "calcn_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(toe, sizeof toe, "toes_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(sub, sizeof sub, "subtalar_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(mtp, sizeof mtp, "mtp_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(ank, sizeof ank, "ankle_%c", s->p == 'R' ? 'r' : 'l');
    snprintf(mk_, sizeof mk_, "%c.Toe.Lat", s->p);
    osim_body_t bf, bt, bta, bc, bto;
    if (osim_body(xml, fem, &bf) || osim_body(xml, tib, &bt) || osim_body(xml, tal, &bta) ||
        osim_body(xml, cal, &bc) || osim_body(xml, toe, &bto))
        die("body missing from the .osim", fem);
    double t_ank[3], t_sub[3], t_mtp[3], loc_meta[3];
    char body[32];
    if (osim_joint_parent_offset(xml, ank, t_ank) || osim_joint_parent_offset(xml, sub, t_sub) ||
        osim_joint_parent_offset(xml, mtp, t_mtp) ||
        osim_marker(xml, mk_, body, sizeof body, loc_meta) || strcmp(body, cal) != 0)
        die("joint or marker missing from the .osim", ank);
    /* Segment lengths: mean sagittal distances of the marker-based joint
     * centres over the trial (Boon 2026 Table A1: "distance between the
     * hip and knee markers", etc.). */
    double l[3] = {0, 0, 0}, l2s[3] = {0, 0, 0};
    for (size_t i = 0; i < s->n; i++) {
        const double d[3] = {hypot(hip[i].x - knee[i].x, hip[i].y - knee[i].y),
                             hypot(knee[i].x - ankle[i].x, knee[i].y - ankle[i].y),
                             hypot(ankle[i].x - meta[i].x, ankle[i].y - meta[i].y)};
        for (int k = 0; k < 3; k++) {
            l[k] += d[k];
            l2s[k] += d[k] * d[k];
        }
    }
    for (int k = 0; k < 3; k++) {
        l[k] /= (double)s->n;
        s->len_sd_mm[k] = 1000.0 * sqrt(fmax(l2s[k] / (double)s->n - l[k] * l[k], 0.0));
    }
    /* Thigh: femur origin = hip centre; a1 = |mass centre| from it. */
    md->thigh.mass_kg = bf.mass_kg;
    md->thigh.length_m = l[0];
    md->thigh.com_m = hypot(bf.com_m[0], bf.com_m[1]);
    md->thigh.inertia_kg_m2 = bf.izz_kg_m2;
    /* Shank: the tibia's mass centre measured up from the ankle (whose
     * OpenSim position the malleoli midpoint matches within ~1.5 mm): a2 =
     * l2 - |ankle - COM|. */
    const double com_to_ankle = hypot(t_ank[0] - bt.com_m[0], t_ank[1] - bt.com_m[1]);
    md->shank.mass_kg = bt.mass_kg;
    md->shank.length_m = l[1];
    md->shank.com_m = fmax(l[1] - com_to_ankle, 0.0);
    md->shank.inertia_kg_m2 = bt.izz_kg_m2;
    /* Foot: talus + calcaneus + toes (welded), in the talus (ankle) frame;
     * a3 = projection of the combined mass centre on the ankle -> 5th
     * metatarsal (Toe.Lat) axis; I3 about the combined centre (parallel
     * axes). */
    const double rt[2] = {bta.com_m[0], bta.com_m[1]};
    const double rc[2] = {t_sub[0] + bc.com_m[0], t_sub[1] + bc.com_m[1]};
    const double ro[2] = {t_sub[0] + t_mtp[0] + bto.com_m[0], t_sub[1] + t_mtp[1] + bto.com_m[1]};
    const double mf = bta.mass_kg + bc.mass_kg + bto.mass_kg;
    const double cx = (bta.mass_kg * rt[0] + bc.mass_kg * rc[0] + bto.mass_kg * ro[0]) / mf;
    const double cy = (bta.mass_kg * rt[1] + bc.mass_kg * rc[1] + bto.mass_kg * ro[1]) / mf;
    double I3 = bta.izz_kg_m2 + bc.izz_kg_m2 + bto.izz_kg_m2;
    I3 += bta.mass_kg * (pow(rt[0] - cx, 2) + pow(rt[1] - cy, 2));
    I3 += bc.mass_kg * (pow(rc[0] - cx, 2) + pow(rc[1] - cy, 2));
    I3 += bto.mass_kg * (pow(ro[0] - cx, 2) + pow(ro[1] - cy, 2));
    const double mx = t_sub[0] + loc_meta[0], my = t_sub[1] + loc_meta[1];
    const double ml = hypot(mx, my);
    md->foot.mass_kg = mf;
    md->foot.length_m = l[2];
    md->foot.com_m = (cx * mx + cy * my) / ml;
    md->foot.inertia_kg_m2 = I3;
    s->l_open[1] = hypot(t_ank[0], t_ank[1]);
    s->l_open[2] = ml;
}

static int find_events(const gp_lab_forces *fo, size_t plate, double thr, double *hs,
                       size_t max_hs, double *to)
{
    const double *F = fo->plates[plate].force_n;
    size_t nh = 0;
    *to = NAN;
    for (size_t i = 1; i < fo->n_samples; i++) {
        const double a = F[(i - 1) * 3 + 1], b = F[i * 3 + 1];
        if (a <= thr && b > thr && nh < max_hs)
            hs[nh++] = fo->time_s[i];
        if (a > thr && b <= thr && nh == 1 && isnan(*to))
            *to = fo->time_s[i];
    }
    return (int)nh;
}

static void agreement(const side_t *s, const gp_boon_result *r, size_t i0, size_t i1,
                      agree3 *out)
{
    const double *ours[3] = {r->hip_extensor_Nm, r->knee_extensor_Nm, r->ankle_plantarflexor_Nm};
    for (int j = 0; j < 3; j++) {
        if (gp_agreement_compute(ours[j] + i0, s->ref[j] + i0, i1 - i0 + 1, &out->a[j]) != GP_OK)
            die("agreement failed", s->name);
        double pr = 0, po = 0;
        for (size_t i = i0; i <= i1; i++) {
            pr = fmax(pr, fabs(s->ref[j][i]));
            po = fmax(po, fabs(ours[j][i]));
        }
        out->peak_ref[j] = pr;
        out->peak_ours[j] = po;
    }
}

static void run(const side_t *s, const gp_boon_model *md, const gp_vec2 *const pts[4],
                const gp_savgol_spec *sg, gp_boon_result *r)
{
    const gp_boon_trial tr = {s->n, s->dt, pts[0], pts[1], pts[2], pts[3],
                              s->grf, s->cop, s->mz, s->pelvis_w};
    gp_boon_options opt = gp_boon_default_options();
    opt.savgol = *sg;
    gp_field_error fe;
    const gp_status st = gp_boon_run(md, &tr, &opt, r, &fe);
    if (st != GP_OK)
        die("gp_boon_run failed", gp_strerror(st));
}


/* Variant C: the joint centres of OpenSim's own IK solution, by forward
 * kinematics of subject01.osim's planar chain: pelvis (tx, ty, tilt) ->
 * hip offset -> femur (hip_flexion) -> knee (tibia origin, translating with
 * knee_angle along the model's splines, linearly interpolated between
 * knots) -> ankle offset (knee_angle) -> foot (ankle_angle) -> Toe.Lat. */
static double knot_interp(const double *x, const double *y, size_t n, double v)
{
    if (v <= x[0])
        return y[0];
    for (size_t k = 1; k < n; k++)
        if (v <= x[k])
            return y[k - 1] + (y[k] - y[k - 1]) * (v - x[k - 1]) / (x[k] - x[k - 1]);
    return y[n - 1];
}

static gp_vec2 rot_add(gp_vec2 o, double phi, double bx, double by)
{
    return (gp_vec2){o.x + cos(phi) * bx - sin(phi) * by, o.y + sin(phi) * bx + cos(phi) * by};
}

static void ik_points(side_t *s, const char *xml, const gp_lab_table *ik)
{
    const char lr = s->p == 'R' ? 'r' : 'l';
    char hipj[16], knee[16], ankj[16], sub[16], mkr[32], c_h[32], c_k[32], c_a[32];
    snprintf(hipj, sizeof hipj, "hip_%c", lr);
    snprintf(knee, sizeof knee, "knee_%c", lr);
    snprintf(ankj, sizeof ankj, "ankle_%c", lr);
    snprintf(sub, sizeof sub, "subtalar_%c", lr);
    snprintf(mkr, sizeof mkr, "%c.Toe.Lat", s->p);
    snprintf(c_h, sizeof c_h, "hip_flexion_%c", lr);
    snprintf(c_k, sizeof c_k, "knee_angle_%c", lr);
    snprintf(c_a, sizeof c_a, "ankle_angle_%c", lr);
    double th[3], ta[3], ts[3], lm[3], sx[16], sy[16], yx[16], yy[16], scx, scy;
    size_t nx, ny;
    char body[32];
    if (osim_joint_parent_offset(xml, hipj, th) || osim_joint_parent_offset(xml, ankj, ta) ||
        osim_joint_parent_offset(xml, sub, ts) || osim_marker(xml, mkr, body, sizeof body, lm) ||
        osim_joint_spline(xml, knee, 0, sx, sy, 16, &nx, &scx) ||
        osim_joint_spline(xml, knee, 1, yx, yy, 16, &ny, &scy))
        die("model chain missing from the .osim", knee);
    const long cols[6] = {gp_lab_table_col(ik, "pelvis_tilt"), gp_lab_table_col(ik, "pelvis_tx"),
                          gp_lab_table_col(ik, "pelvis_ty"), gp_lab_table_col(ik, c_h),
                          gp_lab_table_col(ik, c_k), gp_lab_table_col(ik, c_a)};
    for (int k = 0; k < 6; k++)
        if (cols[k] < 0)
            die("IK column missing", c_h);
    if (ik->n_rows != s->n)
        die("IK and TRC frame counts differ", NULL);
    const double deg = ik->in_degrees == 0 ? 1.0 : GP_PI / 180.0;
    for (size_t f = 0; f < s->n; f++) {
        const double *row = ik->data + f * ik->n_cols;
        const double tilt = row[cols[0]] * deg, hf = row[cols[3]] * deg;
        const double ka = row[cols[4]] * deg, aa = row[cols[5]] * deg;
        const gp_vec2 pel = {row[cols[1]], row[cols[2]]};
        const gp_vec2 hip = rot_add(pel, tilt, th[0], th[1]);
        const double pf = tilt + hf, pt = pf + ka, pa = pt + aa;
        const gp_vec2 kn = rot_add(hip, pf, scx * knot_interp(sx, sy, nx, ka),
                                   scy * knot_interp(yx, yy, ny, ka));
        const gp_vec2 an = rot_add(kn, pt, ta[0], ta[1]);
        const gp_vec2 me = rot_add(an, pa, ts[0] + lm[0], ts[1] + lm[1]);
        s->ik[0][f] = hip;
        s->ik[1][f] = kn;
        s->ik[2][f] = an;
        s->ik[3][f] = me;
    }
}

/* ---- the figure ----------------------------------------------------------------- */

static void svg(const char *path, side_t *sides, gp_boon_result *res, double mass)
{
    FILE *f = fopen(path, "w");
    if (!f)
        die("cannot write", path);
    const double W = 900, H = 760, ml = 70, mt = 50, pw = 360, ph = 190, gx = 90, gy = 50;
    const char *jn[3] = {"hip extensor", "knee extensor", "ankle plantarflexor"};
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
               "viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" font-size=\"12\">\n",
            W, H, W, H);
    fprintf(f, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    fprintf(f, "<text x=\"%.0f\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">"
               "subject01_walk: joint moments [N m/kg], Boon 2026 chain (solid) over OpenSim ID "
               "(dashed); one gait cycle per side</text>\n", W / 2);
    for (int c = 0; c < 2; c++) {
        const side_t *s = &sides[c];
        const gp_boon_result *r = &res[c];
        const double *ours[3] = {r->hip_extensor_Nm, r->knee_extensor_Nm,
                                 r->ankle_plantarflexor_Nm};
        const double span = (double)(s->i1 - s->i0);
        for (int j = 0; j < 3; j++) {
            const double x0 = ml + c * (pw + gx), y0 = mt + j * (ph + gy);
            double lo = 0, hi = 0;
            for (size_t i = s->i0; i <= s->i1; i++) {
                lo = fmin(lo, fmin(ours[j][i], s->ref[j][i]) / mass);
                hi = fmax(hi, fmax(ours[j][i], s->ref[j][i]) / mass);
            }
            lo = floor(lo * 2.0) / 2.0;
            hi = ceil(hi * 2.0) / 2.0;
            const double sy = ph / (hi - lo);
            fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
                       "fill=\"none\" stroke=\"#888\"/>\n", x0, y0, pw, ph);
            const double tx = x0 + pw * (s->to - s->hs0) / (s->hs1 - s->hs0);
            fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ccc\"/>\n",
                    tx, y0, tx, y0 + ph);
            fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#bbb\" "
                       "stroke-dasharray=\"2,2\"/>\n", x0, y0 + hi * sy, x0 + pw, y0 + hi * sy);
            for (double v = lo; v <= hi + 1e-9; v += 0.5)
                fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\" font-size=\"10\">"
                           "%.1f</text>\n", x0 - 4, y0 + (hi - v) * sy + 3, v);
            fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" font-size=\"12\">%s %s</text>\n", x0 + 4,
                    y0 - 6, s->name, jn[j]);
            for (int k = 0; k < 2; k++) {
                fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.6\"%s "
                           "points=\"", k == 0 ? "#c0392b" : "#2c3e50",
                        k == 0 ? "" : " stroke-dasharray=\"5,3\"");
                for (size_t i = s->i0; i <= s->i1; i++) {
                    const double v = (k == 0 ? ours[j][i] : s->ref[j][i]) / mass;
                    fprintf(f, "%.1f,%.1f ", x0 + pw * (double)(i - s->i0) / span,
                            y0 + (hi - v) * sy);
                }
                fprintf(f, "\"/>\n");
            }
            if (j == 2)
                fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%% of %s gait "
                           "cycle (grey line: toe off)</text>\n", x0 + pw / 2, y0 + ph + 18,
                        s->name);
        }
    }
    fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" font-size=\"11\" fill=\"#c0392b\">solid: this "
               "model (markers, Harrington hip centre)</text>\n", ml, H - 12);
    fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" font-size=\"11\" fill=\"#2c3e50\">dashed: "
               "OpenSim 4 inverse dynamics (subject01_walk_ID.sto)</text>\n", ml + 420, H - 12);
    fprintf(f, "</svg>\n");
    fclose(f);
}

/* ---- main -------------------------------------------------------------------------- */

static void row(FILE *md, const char *label, const agree3 *r, const char *pr)
{
    fprintf(md, "| %s | %.1f %% | %.1f %% | %.1f %% | %.3f / %.3f / %.3f | %s |\n", label,
            100 * r->a[0].rrmse, 100 * r->a[1].rrmse, 100 * r->a[2].rrmse, r->a[0].rho,
            r->a[1].rho, r->a[2].rho, pr);
}

int main(int argc, char **argv)
{
    const char *data = NULL, *out = NULL;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--data"))
            data = argv[i + 1];
        else if (!strcmp(argv[i], "--out"))
            out = argv[i + 1];
    }
    if (!data || !out)
        die("usage: validate_id --data DIR --out DOCS", NULL);

    gp_lab_markers *walk = read_trc(data, "subject01_walk.trc");
    gp_lab_markers *stat = read_trc(data, "subject01_static.trc");
    gp_lab_table *grf_t = read_mot(data, "subject01_walk_grf.mot");
    gp_lab_table *id_t = read_mot(data, "subject01_walk_ID.sto");
    gp_lab_table *ik_t = read_mot(data, "subject01_walk_IK.mot");
    char *xml = slurp(data, "subject01.osim", NULL);
    gp_lab_forces *fo;
    gp_lab_error err;
    if (gp_lab_forces_from_table(grf_t, NULL, 0, &fo, &err) != GP_OK || fo->n_plates != 2)
        die("force plates", err.message);
    /* subject01_walk_grf.xml: ground_force_* on calcn_r, 1_ground_force_* on calcn_l */
    const size_t plate_of[2] = {0, 1};
    if (strcmp(fo->plates[0].name, "") != 0 || strcmp(fo->plates[1].name, "1_") != 0)
        die("unexpected plate prefixes", fo->plates[0].name);

    const size_t n = walk->n_frames;
    const double dt = 1.0 / walk->rate_hz;
    if (id_t->n_rows != n)
        die("ID and TRC frame counts differ", NULL);
    const double body_mass = 72.6; /* meta.json: subject01_Setup_Scale.xml <mass> */

    /* Savitzky-Golay: cubic; half window from Schafer (2011, IEEE Signal
     * Process. Mag. 28:111) f_c/(f_s/2) ~ (N+1)/(3.2 M - 4.6) so that the
     * cut-off sits near OpenSim's 6 Hz low-pass (walk_Setup_ID.xml). */
    const double fc = 6.0;
    const unsigned order = 3;
    const size_t m_sg = gp_savgol_half_window_for_cutoff(order, walk->rate_hz, fc);
    const gp_savgol_spec sg = {m_sg, order};
    const double fc_eff = gp_savgol_cutoff_hz(&sg, walk->rate_hz);

    side_t sides[2];
    gp_boon_result res[2], res_b[2], res_c[2], res_sg[2][NVAR_SG];
    void *stores[3 * 2 + 2 * NVAR_SG];
    int ns = 0;
    const size_t sg_m[NVAR_SG] = {5, 12, 0};
    agree3 ag_a[2], ag_b[2], ag_c[2], ag_full[2], ag_sg[2][NVAR_SG], ag_nofree[2];
    const size_t nb = gp_boon_result_bytes(n);

    for (int c = 0; c < 2; c++) {
        side_t *s = &sides[c];
        memset(s, 0, sizeof *s);
        s->name = c == 0 ? "right" : "left";
        s->p = c == 0 ? 'R' : 'L';
        s->sign = c == 0 ? 1.0 : -1.0;
        s->n = n;
        s->dt = dt;
        gp_vec2 *v = calloc(11 * n, sizeof *v);
        double *d = calloc(2 * n, sizeof *d);
        if (!v || !d)
            die("out of memory", NULL);
        s->hip_a = v;
        s->hip_b = v + n;
        s->knee = v + 2 * n;
        s->ankle = v + 3 * n;
        s->meta = v + 4 * n;
        s->grf = v + 5 * n;
        s->cop = v + 6 * n;
        for (int k = 0; k < 4; k++)
            s->ik[k] = v + (size_t)(7 + k) * n;
        s->mz = d;
        s->pelvis_w = d + n;
        char a[32], b[32], cc[32], l1[32], l2[32];
#define NM(buf, fmt) snprintf(buf, sizeof buf, fmt, s->p)
        NM(a, "%c.Thigh.Upper"); NM(b, "%c.Thigh.Front"); NM(cc, "%c.Thigh.Rear");
        NM(l1, "%c.Knee.Lat"); NM(l2, "%c.Knee.Med");
        const v3 knee_l = calibrate(stat, a, b, cc, l1, l2);
        const long ti[3] = {marker_idx(walk, a), marker_idx(walk, b), marker_idx(walk, cc)};
        NM(a, "%c.Shank.Upper"); NM(b, "%c.Shank.Front"); NM(cc, "%c.Shank.Rear");
        NM(l1, "%c.Ankle.Lat"); NM(l2, "%c.Ankle.Med");
        const v3 ankle_l = calibrate(stat, a, b, cc, l1, l2);
        const long si[3] = {marker_idx(walk, a), marker_idx(walk, b), marker_idx(walk, cc)};
        NM(a, "%c.Toe.Lat");
        const long mi = marker_idx(walk, a);
#undef NM
        /* model hip centre carried by the pelvis markers (variant B) */
        double loc[3][3], hip_off[3];
        char body[32];
        if (osim_marker(xml, "R.ASIS", body, sizeof body, loc[0]) ||
            osim_marker(xml, "L.ASIS", body, sizeof body, loc[1]) ||
            osim_marker(xml, "V.Sacral", body, sizeof body, loc[2]) ||
            osim_joint_parent_offset(xml, c == 0 ? "hip_r" : "hip_l", hip_off))
            die("pelvis markers / hip joint missing from the .osim", NULL);
        const frame3 pm = gp_pelvis_frame((v3){loc[0][0], loc[0][1], loc[0][2]},
                                       (v3){loc[1][0], loc[1][1], loc[1][2]},
                                       (v3){loc[2][0], loc[2][1], loc[2][2]});
        const v3 hip_model_l = gp_frame3_to_local(&pm, (v3){hip_off[0], hip_off[1], hip_off[2]});
        double *pel = calloc(2 * n, sizeof *pel);
        if (!pel)
            die("out of memory", NULL);
        double hipab = 0.0;
        for (size_t f = 0; f < n; f++) {
            const v3 ra = mkn(walk, "R.ASIS", f), la = mkn(walk, "L.ASIS", f),
                     sa = mkn(walk, "V.Sacral", f);
            const v3 ha = gp_hjc_harrington(ra, la, sa, s->sign);
            const frame3 pf = gp_pelvis_frame(ra, la, sa);
            const v3 hb = gp_frame3_to_global(&pf, hip_model_l);
            const frame3 tf = gp_frame3_of(mk(walk, ti[0], f), mk(walk, ti[1], f), mk(walk, ti[2], f));
            const frame3 sf = gp_frame3_of(mk(walk, si[0], f), mk(walk, si[1], f), mk(walk, si[2], f));
            const v3 kn = gp_frame3_to_global(&tf, knee_l), an = gp_frame3_to_global(&sf, ankle_l), me = mk(walk, mi, f);
            if (!gp_v3_finite(ha) || !gp_v3_finite(kn) || !gp_v3_finite(an) || !gp_v3_finite(me) ||
                !gp_v3_finite(hb))
                die("marker gap in the walking trial", s->name);
            s->hip_a[f] = (gp_vec2){ha.x, ha.y};
            s->hip_b[f] = (gp_vec2){hb.x, hb.y};
            s->knee[f] = (gp_vec2){kn.x, kn.y};
            s->ankle[f] = (gp_vec2){an.x, an.y};
            s->meta[f] = (gp_vec2){me.x, me.y};
            hipab += hypot(ha.x - hb.x, ha.y - hb.y);
            /* pelvis sagittal angle (anterior axis from the horizontal) */
            pel[f] = atan2(pf.ex.y, pf.ex.x);
            /* GRF at the marker frame's time (OpenSim ID evaluates its
             * external loads at the coordinates' times too) */
            const gp_lab_plate *pl = &fo->plates[plate_of[c]];
            const double t = (double)f * dt;
            s->grf[f].x = interp(fo->time_s, pl->force_n + 0, 3, fo->n_samples, t);
            s->grf[f].y = interp(fo->time_s, pl->force_n + 1, 3, fo->n_samples, t);
            s->cop[f].x = interp(fo->time_s, pl->cop_m + 0, 3, fo->n_samples, t);
            s->cop[f].y = interp(fo->time_s, pl->cop_m + 1, 3, fo->n_samples, t);
            s->mz[f] = interp(fo->time_s, pl->moment_nm + 2, 3, fo->n_samples, t);
            if (!isfinite(s->cop[f].x) || !isfinite(s->cop[f].y)) {
                s->grf[f] = (gp_vec2){0, 0};
                s->cop[f] = (gp_vec2){0, 0};
                s->mz[f] = 0.0;
            }
        }
        s->hip_ab_mm = 1000.0 * hipab / (double)n;
        if (gp_savgol_filter(&sg, 1, dt, pel, n, s->pelvis_w) != GP_OK)
            die("pelvis filter", NULL);
        free(pel);
        ik_points(s, xml, ik_t);
        model_for(s, xml, s->hip_a, s->knee, s->ankle, s->meta, &s->model_a);
        model_for(s, xml, s->hip_b, s->knee, s->ankle, s->meta, &s->model_b);
        model_for(s, xml, s->ik[0], s->ik[1], s->ik[2], s->ik[3], &s->model_c);
        const gp_vec2 *const pa[4] = {s->hip_a, s->knee, s->ankle, s->meta};
        const gp_vec2 *const pb[4] = {s->hip_b, s->knee, s->ankle, s->meta};
        const gp_vec2 *const pc[4] = {s->ik[0], s->ik[1], s->ik[2], s->ik[3]};
        /* OpenSim's thigh: hip to tibia origin at full extension */
        s->l_open[0] = 1.14724 * 0.3962;

        /* events from the plate (20 N, meta.json's threshold) */
        double hs[8], to;
        const int nh = find_events(fo, plate_of[c], 20.0, hs, 8, &to);
        if (nh < 2)
            die("fewer than two heel strikes", s->name);
        s->hs0 = hs[0];
        s->hs1 = hs[1];
        s->to = to;
        s->i0 = (size_t)ceil(hs[0] / dt);
        s->i1 = (size_t)floor(hs[1] / dt);
        if (s->i1 >= n)
            s->i1 = n - 1;

        /* reference, clinical signs */
        s->refbuf = calloc(3 * n, sizeof *s->refbuf);
        if (!s->refbuf)
            die("out of memory", NULL);
        const char *cols[3] = {c == 0 ? "hip_flexion_r_moment" : "hip_flexion_l_moment",
                               c == 0 ? "knee_angle_r_moment" : "knee_angle_l_moment",
                               c == 0 ? "ankle_angle_r_moment" : "ankle_angle_l_moment"};
        const double sgn[3] = {-1.0, 1.0, -1.0};
        for (int j = 0; j < 3; j++) {
            const long col = gp_lab_table_col(id_t, cols[j]);
            if (col < 0)
                die("ID column missing", cols[j]);
            for (size_t i = 0; i < n; i++)
                s->refbuf[(size_t)j * n + i] = sgn[j] * id_t->data[i * id_t->n_cols + (size_t)col];
            s->ref[j] = s->refbuf + (size_t)j * n;
        }

        /* runs */
        gp_boon_result *all[3 + NVAR_SG] = {&res[c], &res_b[c], &res_c[c], &res_sg[c][0],
                                            &res_sg[c][1], &res_sg[c][2]};
        for (int k = 0; k < 3 + NVAR_SG; k++) {
            stores[ns] = malloc(nb);
            if (!stores[ns] || gp_boon_result_bind(all[k], stores[ns], nb, n) != GP_OK)
                die("result storage", NULL);
            ns++;
        }
        run(s, &s->model_a, pa, &sg, &res[c]);
        run(s, &s->model_b, pb, &sg, &res_b[c]);
        run(s, &s->model_c, pc, &sg, &res_c[c]);
        for (int k = 0; k < NVAR_SG - 1; k++) {
            const gp_savgol_spec sk = {sg_m[k], order};
            run(s, &s->model_a, pa, &sk, &res_sg[c][k]);
        }
        /* without the plate's free moment (Boon 2026 as printed) */
        {
            double *keep = s->mz;
            s->mz = NULL;
            run(s, &s->model_a, pa, &sg, &res_sg[c][2]);
            s->mz = keep;
        }
        agreement(s, &res[c], s->i0, s->i1, &ag_a[c]);
        agreement(s, &res_b[c], s->i0, s->i1, &ag_b[c]);
        agreement(s, &res_c[c], s->i0, s->i1, &ag_c[c]);
        agreement(s, &res[c], m_sg, n - 1 - m_sg, &ag_full[c]);
        for (int k = 0; k < NVAR_SG - 1; k++)
            agreement(s, &res_sg[c][k], s->i0, s->i1, &ag_sg[c][k]);
        agreement(s, &res_sg[c][2], s->i0, s->i1, &ag_nofree[c]);
        /* model ankle vs ankle marker */
        double dev = 0.0;
        const gp_boon_model *md = &s->model_a;
        for (size_t i = 0; i < n; i++) {
            const gp_vec2 e1 = gp_segment_axis(res[c].q[0][i]), e2 = gp_segment_axis(res[c].q[1][i]);
            const double ax = res[c].q[3][i] + md->thigh.length_m * e1.x + md->shank.length_m * e2.x;
            const double ay = res[c].q[4][i] + md->thigh.length_m * e1.y + md->shank.length_m * e2.y;
            dev += hypot(ax - res[c].ankle_x_m[i], ay - res[c].ankle_y_m[i]);
        }
        s->ankle_dev_mm = 1000.0 * dev / (double)n;
        {
            const gp_vec2 *mkp[4] = {s->hip_a, s->knee, s->ankle, s->meta};
            size_t cnt = 0;
            for (size_t i = s->i0; i <= s->i1; i++) {
                if (!res[c].stance[i])
                    continue;
                for (int k = 0; k < 4; k++) {
                    s->dev_mm[k][0] += 1000.0 * (mkp[k][i].x - s->ik[k][i].x);
                    s->dev_mm[k][1] += 1000.0 * (mkp[k][i].y - s->ik[k][i].y);
                }
                cnt++;
            }
            for (int k = 0; k < 4; k++)
                for (int ax = 0; ax < 2; ax++)
                    s->dev_mm[k][ax] /= (double)(cnt ? cnt : 1);
        }
    }

    /* ---- print and write --------------------------------------------------------- */
    const char *jn[3] = {"hip", "knee", "ankle"};
    printf("Boon 2026 vs OpenSim ID, subject01_walk, NRMSE by reference range (gait cycle)\n");
    printf("%-40s %-6s %8s %8s %8s\n", "variant", "side", jn[0], jn[1], jn[2]);
    {
        const char *vn[3] = {"A markers, Harrington hip", "B markers, model hip on pelvis",
                             "C OpenSim IK joint centres"};
        const agree3 *va[3] = {ag_a, ag_b, ag_c};
        for (int v = 0; v < 3; v++)
            for (int c = 0; c < 2; c++)
                printf("%-40s %-6s %7.1f%% %7.1f%% %7.1f%%\n", vn[v], sides[c].name,
                       100 * va[v][c].a[0].rrmse, 100 * va[v][c].a[1].rrmse,
                       100 * va[v][c].a[2].rrmse);
    }
    printf("paper (Boon 2026 Table 2, walking): hip 6.3-9.2%%, knee 4.5-5.9%%, ankle 2.6-10.5%%\n");

    char path[1024];
    snprintf(path, sizeof path, "%s/figures/inverse_dynamics_subject01.svg", out);
    svg(path, sides, res, body_mass);
    snprintf(path, sizeof path, "%s/validation-inverse-dynamics.md", out);
    FILE *md = fopen(path, "w");
    if (!md)
        die("cannot write", path);
    fprintf(md, "<!-- Generated by tests/validation_id (make validate-id). Do not edit. -->\n");
    fprintf(md, "# Inverse dynamics against OpenSim: Boonlupyanan et al. 2026 on subject01_walk\n\n");
    fprintf(md, "The thigh-shank-foot chain of Boonlupyanan, Jintanawan & Phanomchoeng "
                "(Mathematics 2026, 14, 2400; `core/boon`, `gp_boon.h`) is driven by the raw "
                "markers and force-plate data of OpenSim's example walking trial "
                "`subject01_walk` (60 Hz markers, 600 Hz plates; treadmill, %.1f kg) and its "
                "hip, knee and ankle moments are compared with OpenSim 4's own inverse "
                "dynamics of the same trial (`subject01_walk_ID.sto`, Gait10dof18musc model "
                "`subject01.osim`, coordinates low-passed at 6 Hz).\n\n", body_mass);
    fprintf(md, "Measure: NRMSE = RMSE / (max - min of the OpenSim moment) over one gait "
                "cycle of each side (heel strike to heel strike, vertical GRF > 20 N), as "
                "Boon 2026 Table 2 defines it; rho is Pearson's correlation. Signs: hip and "
                "knee extensor, ankle plantarflexor positive (OpenSim's hip_flexion and "
                "ankle_angle moments negated).\n\n");
    fprintf(md, "![moments](figures/inverse_dynamics_subject01.svg)\n\n");
    fprintf(md, "## Result\n\n");
    fprintf(md, "| case | hip | knee | ankle | rho hip / knee / ankle | note |\n");
    fprintf(md, "| --- | ---: | ---: | ---: | --- | --- |\n");
    const char *vname[3] = {"A: markers, Harrington hip centre",
                            "B: markers, OpenSim model's hip centre on the pelvis markers",
                            "C: joint centres of OpenSim's IK"};
    const agree3 *vag[3] = {ag_a, ag_b, ag_c};
    for (int v = 0; v < 3; v++)
        for (int c = 0; c < 2; c++) {
            char lab[96];
            snprintf(lab, sizeof lab, "**%s** (cycle %.3f-%.3f s)", sides[c].name, sides[c].hs0,
                     sides[c].hs1);
            row(md, lab, &vag[v][c], vname[v]);
        }
    fprintf(md, "| Boon 2026, Uhlrich walking | 9.2 %% | 4.5 %% | 10.5 %% | | Table 2 |\n");
    fprintf(md, "| Boon 2026, Arnold walking | 6.3 %% | 5.9 %% | 2.6 %% | | Table 2 |\n\n");
    const double paper_max[3] = {0.09175, 0.05932, 0.10537};
    fprintf(md, "Target (issue 6): at or below the paper's walking figures (the larger of its "
                "two walking values per joint: hip 9.2 %%, knee 5.9 %%, ankle 10.5 %%).");
    for (int v = 0; v < 3; v++) {
        int within = 1;
        for (int c = 0; c < 2; c++)
            for (int j = 0; j < 3; j++)
                if (vag[v][c].a[j].rrmse > paper_max[j])
                    within = 0;
        fprintf(md, " %c: %s.", "ABC"[v], within ? "met for every joint and side" : "not met for every joint and side");
    }
    fprintf(md, "\n\nA is the paper's method with a standard marker-based hip centre; B keeps "
                "the markers but takes the hip centre's place in the pelvis from the same "
                "scaled model OpenSim used (like with like, as for the masses and inertias); C "
                "replaces the marker-based joint centres by OpenSim's IK, which isolates the "
                "equations of motion from the kinematics.\n\n");
    fprintf(md, "Peak |moment| over the cycle, this model / OpenSim [N m]:\n\n");
    fprintf(md, "| side | hip | knee | ankle |\n| --- | ---: | ---: | ---: |\n");
    for (int c = 0; c < 2; c++)
        fprintf(md, "| %s | %.1f / %.1f | %.1f / %.1f | %.1f / %.1f |\n", sides[c].name,
                ag_a[c].peak_ours[0], ag_a[c].peak_ref[0], ag_a[c].peak_ours[1],
                ag_a[c].peak_ref[1], ag_a[c].peak_ours[2], ag_a[c].peak_ref[2]);
    fprintf(md, "\n## Sensitivity\n\n");
    fprintf(md, "| case | side | hip | knee | ankle | rho hip / knee / ankle |\n");
    fprintf(md, "| --- | --- | ---: | ---: | ---: | --- |\n");
    for (int c = 0; c < 2; c++) {
        const agree3 *rows[5] = {&ag_b[c], &ag_full[c], &ag_sg[c][0], &ag_sg[c][1], &ag_nofree[c]};
        char labs[5][128];
        snprintf(labs[0], sizeof labs[0], "hip centre of the OpenSim model, carried by the pelvis markers");
        snprintf(labs[1], sizeof labs[1], "whole trial (frames %zu-%zu), not one cycle", m_sg, n - 1 - m_sg);
        snprintf(labs[2], sizeof labs[2], "SG window %zu (cut-off ~%.1f Hz)", 2 * sg_m[0] + 1,
                 gp_savgol_cutoff_hz(&(gp_savgol_spec){sg_m[0], order}, walk->rate_hz));
        snprintf(labs[3], sizeof labs[3], "SG window %zu (cut-off ~%.1f Hz)", 2 * sg_m[1] + 1,
                 gp_savgol_cutoff_hz(&(gp_savgol_spec){sg_m[1], order}, walk->rate_hz));
        snprintf(labs[4], sizeof labs[4], "plate free moment left out (the paper's Q3)");
        for (int k = 0; k < 5; k++)
            fprintf(md, "| %s | %s | %.1f %% | %.1f %% | %.1f %% | %.3f / %.3f / %.3f |\n",
                    labs[k], sides[c].name, 100 * rows[k]->a[0].rrmse, 100 * rows[k]->a[1].rrmse,
                    100 * rows[k]->a[2].rrmse, rows[k]->a[0].rho, rows[k]->a[1].rho,
                    rows[k]->a[2].rho);
    }
    fprintf(md, "\n## Method\n\n");
    fprintf(md, "Markers (the walking trial has no knee or ankle markers; the static trial "
                "has them):\n\n");
    fprintf(md, "| model point (Boon 2026) | taken from |\n| --- | --- |\n");
    fprintf(md, "| hip | Harrington et al. (2007) regression in the pelvis frame of R.ASIS, "
                "L.ASIS and V.Sacral (V.Sacral standing in for mid-PSIS): x = -0.24 PD - 9.9 "
                "mm, y = -0.30 PW - 10.9 mm, z = +/-(0.33 PW + 7.3) mm |\n");
    fprintf(md, "| knee | midpoint of Knee.Lat and Knee.Med in the static trial, carried in "
                "the frame of the thigh cluster (Thigh.Upper, .Front, .Rear) |\n");
    fprintf(md, "| ankle | midpoint of Ankle.Lat and Ankle.Med in the static trial, carried "
                "in the frame of the shank cluster (Shank.Upper, .Front, .Rear) |\n");
    fprintf(md, "| 5th metatarsal | Toe.Lat (on calcn, lateral forefoot) |\n\n");
    fprintf(md, "All positions are projected on OpenSim's ground x-y plane (x forward, y up). "
                "Segment angles by Boon 2026 Appendix B (atan2 form), then a cubic "
                "Savitzky-Golay filter of %zu samples (cut-off about %.1f Hz by Schafer's "
                "rule, chosen beside OpenSim's 6 Hz; not tuned on the result) gives q, q', "
                "q''. GRF, COP and the plate's free moment about z are taken at each marker "
                "frame's time by linear interpolation; plate `ground_force` acts on the "
                "right foot and `1_ground_force` on the left (subject01_walk_grf.xml).\n\n",
            2 * m_sg + 1, fc_eff);
    fprintf(md, "Segment parameters (from `subject01.osim`; lengths from the markers, mean "
                "sagittal distance over the trial, s.d. in brackets):\n\n");
    fprintf(md, "| side | segment | m [kg] | l [m] (s.d. mm) | a [m] | I [kg m^2] | OpenSim length [m] |\n");
    fprintf(md, "| --- | --- | ---: | ---: | ---: | ---: | ---: |\n");
    for (int c = 0; c < 2; c++) {
        const gp_segment *sg3[3] = {&sides[c].model_a.thigh, &sides[c].model_a.shank,
                                    &sides[c].model_a.foot};
        const char *sn[3] = {"thigh (femur)", "shank (tibia)", "foot (talus+calcn+toes)"};
        for (int k = 0; k < 3; k++)
            fprintf(md, "| %s | %s | %.3f | %.3f (%.1f) | %.3f | %.4f | %.3f |\n", sides[c].name,
                    sn[k], sg3[k]->mass_kg, sg3[k]->length_m, sides[c].len_sd_mm[k],
                    sg3[k]->com_m, sg3[k]->inertia_kg_m2, sides[c].l_open[k]);
    }
    fprintf(md, "\na1 is the femur's mass centre from the hip centre; a2 is placed from the "
                "ankle (tibia mass centre %.3f m above OpenSim's ankle), because the "
                "epicondyle midpoint sits about 2 cm above the origin of OpenSim's tibia; a3 "
                "is the foot's combined mass centre projected on the ankle-Toe.Lat axis. "
                "The OpenSim thigh length is the femur-to-tibia offset at full extension "
                "(its knee translates with flexion).\n\n",
            hypot(0.0, 0.425065 - 0.184557));
    fprintf(md, "## Why the curves differ\n\n");
    fprintf(md, "- **Where the joint centres are, not the equations.** Variant C drives the "
                "same equations with the hip, knee, ankle and Toe.Lat positions of OpenSim's own "
                "IK solution (forward kinematics of subject01.osim); it agrees with OpenSim to "
                "%.1f / %.1f / %.1f %% (right hip / knee / ankle) and %.1f / %.1f / %.1f %% (left). "
                "What is left between A or B and OpenSim is therefore how the joint centres are "
                "estimated from the markers. Mean sagittal offsets (x forward, y up) of the "
                "marker-based points from the IK points during stance, right / left [mm]: "
                "hip (Harrington) (%.0f, %.0f) / (%.0f, %.0f); knee (%.0f, %.0f) / (%.0f, %.0f); "
                "ankle (%.0f, %.0f) / (%.0f, %.0f); Toe.Lat (%.0f, %.0f) / (%.0f, %.0f). A "
                "centre displaced by d forward moves the moment by about GRF_y x d (7 N m per "
                "cm at body weight), which is the size of the knee's late-stance gap in the "
                "figure.\n",
            100 * ag_c[0].a[0].rrmse, 100 * ag_c[0].a[1].rrmse, 100 * ag_c[0].a[2].rrmse,
            100 * ag_c[1].a[0].rrmse, 100 * ag_c[1].a[1].rrmse, 100 * ag_c[1].a[2].rrmse,
            sides[0].dev_mm[0][0], sides[0].dev_mm[0][1], sides[1].dev_mm[0][0],
            sides[1].dev_mm[0][1], sides[0].dev_mm[1][0], sides[0].dev_mm[1][1],
            sides[1].dev_mm[1][0], sides[1].dev_mm[1][1], sides[0].dev_mm[2][0],
            sides[0].dev_mm[2][1], sides[1].dev_mm[2][0], sides[1].dev_mm[2][1],
            sides[0].dev_mm[3][0], sides[0].dev_mm[3][1], sides[1].dev_mm[3][0],
            sides[1].dev_mm[3][1]);
    fprintf(md, "- **Different model.** OpenSim's Gait10dof18musc is a whole body (pelvis, "
                "trunk, both legs) whose knee translates along a spline as it flexes and whose "
                "joint centres come from a scaled model fitted by inverse kinematics to all "
                "markers at once. Boon 2026 is one leg of three rigid links with a free hip "
                "and pin knee and ankle whose centres come from a few markers. The "
                "hip centres of the two disagree by %.1f mm (right) and %.1f mm (left) on "
                "average in the sagittal plane (Harrington vs the model's hip carried by the "
                "pelvis markers); the sensitivity table shows what that does.\n",
            sides[0].hip_ab_mm, sides[1].hip_ab_mm);
    fprintf(md, "- **Rigid links of constant length.** The marker distances vary by s.d. "
                "%.1f / %.1f / %.1f mm (right thigh / shank / foot) over the trial (soft "
                "tissue and the 3-D leg projected on a plane); the chain's ankle, hip + l1 "
                "e1 + l2 e2, is on average %.1f mm (right) and %.1f mm (left) from the ankle "
                "marker. The GRF's moment arm is measured from the ankle marker, as in "
                "Appendix C, so the ankle moment does not inherit this gap, but the knee and "
                "hip moments do (about |GRF| x gap: 7 N m per cm at body weight).\n",
            sides[0].len_sd_mm[0], sides[0].len_sd_mm[1], sides[0].len_sd_mm[2],
            sides[0].ankle_dev_mm, sides[1].ankle_dev_mm);
    fprintf(md, "- **Filtering.** OpenSim low-passes its coordinates at 6 Hz (a Butterworth "
                "on joint angles); here the marker-based absolute angles and the hip path are "
                "smoothed by Savitzky-Golay. The two differ most where the accelerations are "
                "large (heel strike, swing) and at the ends of the trial, where SG uses "
                "one-sided fits: the left cycle ends %.3f s before the trial does.\n",
            (double)(n - 1) * dt - sides[1].hs1);
    fprintf(md, "- **Planar projection.** Only the sagittal components of GRF, COP and motion "
                "enter; out-of-plane rotation of the leg and the frontal-plane GRF moment do "
                "not. OpenSim's 2-D model also sees only its own planar kinematics, but they "
                "are fitted to 3-D markers differently.\n");
    fprintf(md, "- **Free moment.** The plate's free moment about z (up to a few N m) is "
                "applied to the foot here as OpenSim does; Boon 2026's Q3 has none "
                "(sensitivity table).\n\n");
    fprintf(md, "## Reading of Boon 2026 (errata and departures)\n\n");
    fprintf(md, "Table A2 and the derivation are implemented in `core/boon/boon.c` and "
                "checked in `tests/unit/test_boon.c` against an independent Newton-Euler "
                "recursion (`gp_newton_euler`) and against finite differences of T and V.\n\n");
    fprintf(md, "1. Our stored text of Table A2 has lost every minus sign and bracket (Q1 "
                "reads \"tau1 tau2 + ...\"), so signs were re-derived: C21, C31, C32, C41, "
                "C42, C43 are negative (e.g. C41 = -(m1 a1 + m2 l1 + m3 l1) sin a1 a1'); "
                "J, G and Q as printed once brackets are restored.\n");
    fprintf(md, "2. Appendix B prints a single-argument arctangent of (y_prox - y_dist) / "
                "(x_dist - x_prox), which is the angle from the horizontal, not from the "
                "vertical, and cannot tell quadrants apart; atan2(x_dist - x_prox, y_prox - "
                "y_dist) is used.\n");
    fprintf(md, "3. Appendix C's slope form divides by Gx (zero for a vertical GRF) and by "
                "x_Ankle - x_Meta; the same intersection is solved in parametric form.\n");
    fprintf(md, "4. Eq. 2 makes a* a Euclidean (unsigned) distance; under the heel the "
                "intersection lies behind the ankle and an unsigned a* would flip the GRF's "
                "moment, so a* is signed along the foot link.\n");
    fprintf(md, "5. Appendix D's eq. A5 prints P = tau (w1 - w2); with +tau on the distal "
                "segment and -tau on the proximal one (its own Fig. A2 and text), the joint's "
                "power is tau (w2 - w1), which is what is computed (generation positive).\n\n");
    fprintf(md, "## Power and work (variant A, whole trial, stance = GRF > 20 N)\n\n");
    fprintf(md, "| side | joint | stance +W [J] | stance -W [J] | swing +W [J] | swing -W [J] |\n");
    fprintf(md, "| --- | --- | ---: | ---: | ---: | ---: |\n");
    for (int c = 0; c < 2; c++)
        for (int j = 0; j < 3; j++)
            fprintf(md, "| %s | %s | %.1f | %.1f | %.1f | %.1f |\n", sides[c].name, jn[j],
                    res[c].work[j][GP_BOON_STANCE].positive_J,
                    res[c].work[j][GP_BOON_STANCE].negative_J,
                    res[c].work[j][GP_BOON_SWING].positive_J,
                    res[c].work[j][GP_BOON_SWING].negative_J);
    fprintf(md, "\nHip power uses the pelvis's sagittal angular velocity from its markers; "
                "OpenSim's ID gives no powers, so these are not compared.\n");
    fclose(md);

    for (int k = 0; k < ns; k++)
        free(stores[k]);
    for (int c = 0; c < 2; c++) {
        free(sides[c].hip_a);
        free(sides[c].mz);
        free(sides[c].refbuf);
    }
    free(xml);
    gp_lab_markers_free(walk);
    gp_lab_markers_free(stat);
    gp_lab_table_free(grf_t);
    gp_lab_table_free(id_t);
    gp_lab_table_free(ik_t);
    gp_lab_forces_free(fo);
    return 0;
}
