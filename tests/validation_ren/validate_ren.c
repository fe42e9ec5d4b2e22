/**
 * @file validate_ren.c
 * @brief `make validate-ren`: the Ren (2007) predictor for the paper's case
 *        (families of local minima and the chosen cycle, written as CSV) and
 *        for the Fukuchi 2018 WBDS conditions, whose Ren inputs come from
 *        meta.json (treadmill speed, stride time from cadence, stature,
 *        mass) and from the measured GRF (double stance); writes a
 *        generated markdown report with rRMSE and rho (gp_stats.h).
 *
 * Usage: validate_ren --data DIR --out FILE.md [--csv FILE.csv] [--opensim DIR]
 *                     [--winter MARKERS.csv]
 *                     [--starts N] [--paper-starts N] [--evals N]
 *        validate_ren --data DIR [--opensim DIR] --check-tilt 1   (make validate-ren-tilt-test)
 * Deterministic: seeded PRNG, no dates or timings in the output.
 */
#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../validation/csv.h"
#include "../validation_id/osim.h"
#include "gp_gait.h"
#include "gp_grf.h"
#include "gp_model.h"
#include "gp_ren.h"
#include "gp_savgol.h"
#include "gp_solve.h"
#include "gp_stats.h"
#include "gp_units.h"

#define NPTS 101
#define LOADED_N_PER_KG 0.2 /* the threshold meta.json uses for toe off */

typedef struct condition {
    char file[256];
    double speed, period, height, mass;
    double leg_m;         /* ASIS to medial malleolus (the Zhao and reference models' input) */
    int female;
    double ds_s;          /* double stance from the GRF */
    size_t ds_points;     /* points (of 100) with both feet loaded */
    double hip[NPTS], knee[NPTS], ankle[NPTS], vgrf[NPTS], apgrf[NPTS];
    /* [side][joint] angle (deg) and internal moment (N m/kg, hip extensor,
     * knee extensor, ankle plantarflexor positive), each side in its own cycle */
    double ang[2][3][NPTS], mom[2][3][NPTS];
    /* [side][0 vertical, 1 AP] ground reaction [BW], each side in its own cycle */
    double grf[2][2][NPTS];
    /* plates' centre of pressure [m along the walking direction] of each foot
     * on the RIGHT cycle (NAN unloaded); has_cop = 0 when not recorded */
    double cop[2][NPTS];
    int has_cop;
    /* OpenSim only: the heel and toe-tip markers' forward position [m, the
     * plates' frame] of each foot on the RIGHT cycle (raw/subject01_walk.trc),
     * to place the plates' CoP along the foot; has_foot_markers = 0 without */
    double heel_x[2][NPTS], toe_x[2][NPTS];
    int has_foot_markers;
    /* the pelvis's measured anterior tilt [deg] on the right cycle (lab frame;
     * Visual3D's RPelvisAngleZ, OpenSim's -pelvis_tilt); has_tilt = 0 when
     * not recorded (then a constant offset stands for it) */
    double tilt[NPTS];
    int has_tilt;
    /* the trunk's measured forward lean [deg] on the right cycle (OpenSim:
     * -(pelvis_tilt + lumbar_extension), the torso's pitch in the lab);
     * has_trunk = 0 when not recorded; use_trunk: feed it as the HAT's angle
     * (its change about its mean; the mean lean stays upright) */
    double trunk[NPTS];
    int has_trunk, use_trunk;
    /* OpenSim only: RMS over the right cycle of the measured pelvis origin's
     * acceleration and of the whole-body COM's (plates' total / mass - g),
     * AP then vertical [m/s^2] */
    double pelvis_acc_rms[2], com_acc_rms[2];
    double residual_bw[2];   /* OpenSim ID's pelvis residual forces, RMS over the cycle [BW] */
    double pelvis_pos[2][NPTS]; /* pelvis origin x, y at the right cycle's points [m] */
    int has_pelvis_acc;
    /* OpenSim only (issue 18, fourth pass): the scaled model's own segments
     * (raw/subject01.osim) for sagittal rotation: thigh (femur), shank
     * (tibia), foot (talus + calcaneus + toes, composed): mass [kg], COM from
     * the proximal joint [m] (com_m; the foot's in lab_foot_com), inertia
     * about the COM (Izz) [kg m^2]; length_m is left 0 (the model's lengths
     * are used); lab_foot_com: the foot's COM from the ankle along the sole
     * and up [m]; lab_mass_kg: every body's mass summed; hjc_m: the right hip
     * joint centre in the pelvis frame (x forward, y up) [m] */
    gp_segment lab_seg[3];
    double lab_foot_com[2], lab_mass_kg, hjc_m[2];
    int has_lab_seg;
    /* OpenSim only (issue 18, fifth pass): the scaled model's right leg as
     * its ID sees it: the femur's and tibia's COMs in their own frames (x
     * forward, y up) [m], the ankle in the tibia frame [m], and the knee's
     * tibia origin in the femur frame as knee_angle_r [rad] moves it (the
     * CustomJoint's two SimmSplines: knots, values, scale) */
    double lab_com[2][2], lab_ankle[2];
    double knee_kx[2][16], knee_ky[2][16], knee_scale[2];
    size_t knee_n[2];
    /* OpenSim only: the measured hip joint centre (pelvis origin from IK plus
     * hjc_m turned by pelvis_tilt), its treadmill drift removed, as a
     * 5th-order Fourier series over the right cycle (x then y; fit_series's
     * layout) [m]; has_hip_path = 0 without */
    double hip_fit[2][GP_REN_NCOEF];
    int has_hip_path;
} condition;

static double deg(double r) { return gp_rad_to_deg(r); }

/* periodic linear resampling of n model samples to 101 points over 0..100 % */
static void resample(const double *y, size_t n, double *out)
{
    for (int i = 0; i < NPTS; i++) {
        const double u = (double)i / 100.0 * (double)n;
        size_t k = (size_t)floor(u);
        const double f = u - (double)k;
        k %= n;
        out[i] = (1 - f) * y[k] + f * y[(k + 1) % n];
    }
}

/* solve with model options ro (sex and ds_blend already set by the caller) */
static int solve_with(const gp_ren_input *in, const gp_ren_options *ro, size_t starts,
                      unsigned evals, gp_ren_model *m, gp_solve_result *r)
{
    gp_field_error fe;
    if (gp_ren_model_init(m, in, ro, &fe) != GP_OK) {
        fprintf(stderr, "validate_ren: bad input %s = %g\n", fe.field, fe.value);
        return -1;
    }
    gp_solve_options so;
    gp_solve_options_default(&so);
    so.starts = starts;
    so.max_evaluations = evals;
    so.threads = 2; /* results do not depend on it (tests/solve) */
    return gp_solve_ren(m, &so, r) == GP_OK ? 0 : -1;
}

static int solve_case(const gp_ren_input *in, int female, int blend, size_t starts, unsigned evals,
                      gp_ren_model *m, gp_solve_result *r)
{
    gp_ren_options ro;
    gp_ren_options_default(&ro);
    ro.sex = female ? GP_DELEVA_FEMALE : GP_DELEVA_MALE;
    ro.ds_blend = blend;
    return solve_with(in, &ro, starts, evals, m, r);
}

/* ---- the paper's case under the choices the seed leaves open ------------ */

typedef struct variant {
    const char *what;
    void (*apply)(gp_ren_options *);
} variant;

static void v_default(gp_ren_options *o) { (void)o; }
static void v_linear(gp_ren_options *o) { o->ds_rule = GP_REN_DS_LINEAR; }
static void v_midway(gp_ren_options *o) { o->ds_base = GP_REN_BASE_MIDWAY; }
static void v_mu1(gp_ren_options *o) { o->friction = 1.0; }
static void v_slip10(gp_ren_options *o) { o->slip_tol_m = 0.10; }
static void v_slip100(gp_ren_options *o) { o->slip_tol_m = 1.0; }
static void v_ankle30(gp_ren_options *o) { o->ankle_max_rad = gp_deg_to_rad(30.0); }
static void v_rad15(gp_ren_options *o) { o->foot.radius = 0.15; }
static void v_rad30(gp_ren_options *o) { o->foot.radius = 0.30; }
static void v_cop_ss(gp_ren_options *o) { o->cop_within_foot = GP_REN_COP_SINGLE_SUPPORT; }
static void v_cop_ss_blend(gp_ren_options *o)
{
    o->cop_within_foot = GP_REN_COP_SINGLE_SUPPORT;
    o->ds_blend = 1;
}
static void v_rfx(gp_ren_options *o)
{
    o->ds_rule = GP_REN_DS_LINEAR; /* the ratios belong to that rule */
    o->rfx_hc = 0.3;
    o->rfx_to = 0.7;
}

static int sensitivity_md(FILE *f, const gp_ren_input *in, size_t starts, unsigned evals)
{
    static const variant vs[] = {
        {"none (the defaults: double support `sta`, mu 0.6, slip 3 cm, dorsiflexion <= 20 deg, "
         "arc 0.22 H)", v_default},
        {"chain base passing midway through double support (`ds_base` `midway`; issue 18)",
         v_midway},
        {"double-support rule `linear` (the seed's reading, the default before issue 18; "
         "horizontal ratio 0 -> 1)", v_linear},
        {"friction coefficient mu 1.0", v_mu1},
        {"trailing-foot slip allowance 10 cm", v_slip10},
        {"slip allowance 1 m (the seed's height-only contact)", v_slip100},
        {"dorsiflexion limit 30 deg", v_ankle30},
        {"roll-over arc radius 0.15 H", v_rad15},
        {"roll-over arc radius 0.30 H", v_rad30},
        {"rule `linear` with horizontal-force transfer ratio 0.3 -> 0.7", v_rfx},
        {"not in the seed: CoP between heel and toe in single support", v_cop_ss},
        {"the same, with blended double support (`ds_blend`)", v_cop_ss_blend},
    };
    fprintf(f, "### The paper's case under the choices the seed leaves open\n\n"
               "One choice changed at a time from the defaults; %zu starts each (the same seed), "
               "at most %u evaluations per optimiser run. The seed states none of these values (its "
               "friction coefficient, contact rule for the second stance foot, joint limits, "
               "measured roll-over shape and transfer ratios are in Ren et al. 2005 or not "
               "given); the table shows how far the lowest energy moves with each.\n\n",
            starts, evals);
    fprintf(f, "| changed | feasible starts | lowest energy [J] | swing knee peak [deg] | "
               "stance knee min [deg] | ankle min [deg] | trailing-foot slip [cm] | every "
               "family: lowest energy [J] (swing knee peak, slip) |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (size_t v = 0; v < sizeof vs / sizeof vs[0]; v++) {
        gp_ren_options ro;
        gp_ren_options_default(&ro);
        vs[v].apply(&ro);
        gp_ren_model m;
        gp_solve_result r;
        fprintf(stderr, "validate_ren: paper case, %s\n", vs[v].what);
        if (solve_with(in, &ro, starts, evals, &m, &r) != 0)
            return -1;
        size_t feasible = 0;
        for (size_t i = 0; i < r.n_starts; i++)
            feasible += r.starts[i].feasible ? 1u : 0u;
        if (r.best == SIZE_MAX) {
            fprintf(f, "| %s | 0 of %zu | - | - | - | - | - | - |\n", vs[v].what, r.n_starts);
        } else {
            const gp_solve_family *F = &r.families[0];
            gp_ren_summary sm;
            gp_ren_trajectory(&m, r.starts[r.best].x, NULL, 0, &sm);
            fprintf(f, "| %s | %zu of %zu | %.1f | %.1f | %.1f | %.1f | %.1f |", vs[v].what,
                    feasible, r.n_starts, r.starts[r.best].energy_J, deg(F->swing_knee_peak_rad),
                    deg(F->stance_knee_min_rad), deg(F->ankle_min_rad), 100.0 * sm.max_closure_m);
            for (size_t q = 0; q < r.n_families; q++) {
                gp_ren_summary sq;
                gp_ren_trajectory(&m, r.starts[r.families[q].best].x, NULL, 0, &sq);
                fprintf(f, "%s%.1f (%.0f deg, %.0f cm)", q ? "; " : " ", r.families[q].energy_min_J,
                        deg(r.families[q].swing_knee_peak_rad), 100.0 * sq.max_closure_m);
            }
            fprintf(f, " |\n");
        }
        gp_solve_result_free(&r);
    }
    fprintf(f, "\n(Trailing-foot slip: the largest distance of the trailing foot from its rolling "
               "contact over every sample of double support. The constraints bound its horizontal "
               "and vertical parts separately (`slip_tol_m`, `closure_tol_m`) at every 2nd sample, "
               "so it can exceed the allowance a little between those points.)\n\n");
    return 0;
}

/* the per-side angle and moment columns, as WBDS and the OpenSim cycle files
 * name them (WBDS with a "right_"/"left_" prefix) */
static const char *const ang_col[3] = {"hip_flexion_deg", "knee_flexion_deg",
                                       "ankle_dorsiflexion_deg"};
static const char *const mom_col[3] = {"hip_extensor_moment_Nm_per_kg",
                                       "knee_extensor_moment_Nm_per_kg",
                                       "ankle_plantarflexor_moment_Nm_per_kg"};

/* Double stance from the two feet's vertical GRF [N/kg], each side in its
 * own cycle: the left foot at right-cycle point i is its point i + 50
 * (symmetry); both loaded above LOADED_N_PER_KG; two intervals per cycle. */
static void set_double_stance(condition *out, const double *lv, const double *rv)
{
    size_t both = 0;
    for (size_t i = 0; i < 100; i++) {
        const double l = lv[(i + 50) % 100], r = rv[i];
        if (isfinite(l) && isfinite(r) && l > LOADED_N_PER_KG && r > LOADED_N_PER_KG)
            both++;
    }
    out->ds_points = both;
    out->ds_s = 0.5 * (double)both / 100.0 * out->period;
}

/* The measured pelvic tilt of a WBDS condition: raw_visual3d/WBDSnnwalkTmmang.txt
 * (the source's Visual3D export, tab separated, 101 rows of the right cycle),
 * column RPelvisAngleZ, the pelvis's sagittal angle in the lab, anterior tilt
 * positive (its mean, 12-15 deg, is the constant offset the loop closure picks
 * without it). Leaves has_tilt = 0 when the file or column is missing. */
static void wbds_tilt(const char *dir, condition *out)
{
    int sub = 0;
    char trial[8] = "";
    if (sscanf(out->file, "WBDS%d_treadmill_%3[T0-9]", &sub, trial) != 2)
        return;
    char path[1024], line[8192];
    snprintf(path, sizeof path, "%s/raw_visual3d/WBDS%02dwalk%sang.txt", dir, sub, trial);
    FILE *f = fopen(path, "r");
    if (!f)
        return;
    int col = -1, k = 0;
    if (fgets(line, sizeof line, f))
        for (char *tok = strtok(line, " \t\r\n"); tok; tok = strtok(NULL, " \t\r\n"), k++)
            if (!strcmp(tok, "RPelvisAngleZ"))
                col = k;
    int rows = 0;
    while (col >= 0 && rows < NPTS && fgets(line, sizeof line, f)) {
        char *p = line, *e = NULL;
        double v = NAN;
        int j = 0;
        for (; j <= col; j++, p = e) {
            v = strtod(p, &e);
            if (e == p)
                break;
        }
        if (j <= col || !isfinite(v))
            break;
        out->tilt[rows++] = v;
    }
    fclose(f);
    out->has_tilt = rows == NPTS;
}

static int load_condition(const char *dir, const vd_json *c, condition *out, char *err)
{
    const vd_json *file = vd_json_get(c, "file"), *sp = vd_json_get(c, "treadmill_speed_m_s"),
                  *st = vd_json_get(c, "stride_time_s_from_cadence"),
                  *an = vd_json_get(c, "subject_anthropometrics");
    const vd_json *h = vd_json_get(an, "height_m"), *ms = vd_json_get(an, "body_mass_kg"),
                  *sex = vd_json_get(an, "sex"), *leg = vd_json_get(an, "leg_length_m");
    if (!file || file->type != VD_JSON_STRING || !sp || !st || !h || !ms) {
        vd_errorf(err, VD_ERR_LEN, "meta.json: a condition lacks file/speed/stride time/anthropometrics");
        return -1;
    }
    memset(out, 0, sizeof *out);
    snprintf(out->file, sizeof out->file, "%s", file->string);
    out->speed = sp->number;
    out->period = st->number;
    out->height = h->number;
    out->mass = ms->number;
    out->leg_m = leg && leg->type == VD_JSON_NUMBER ? leg->number : (double)NAN;
    out->female = sex && sex->type == VD_JSON_STRING && sex->string[0] == 'F';
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, file->string);
    vd_table t;
    if (vd_table_read(path, &t, err, VD_ERR_LEN) != 0)
        return -1;
    double *buf = malloc(sizeof(double) * t.nrows * 2);
    int rc = -1;
    if (!buf || t.nrows != NPTS)
        goto done;
    double *lv = buf, *rv = buf + t.nrows;
    if (vd_table_numeric(&t, "right_hip_flexion_deg", out->hip, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "right_knee_flexion_deg", out->knee, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "right_ankle_dorsiflexion_deg", out->ankle, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "right_grf_vertical_BW", out->vgrf, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "right_grf_anterior_BW", out->apgrf, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "right_grf_vertical_N_per_kg", rv, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "left_grf_vertical_N_per_kg", lv, err, VD_ERR_LEN))
        goto done;
    static const char *const side[2] = {"right", "left"};
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 3; j++) {
            char col[96];
            snprintf(col, sizeof col, "%s_%s", side[k], ang_col[j]);
            if (vd_table_numeric(&t, col, out->ang[k][j], err, VD_ERR_LEN))
                goto done;
            snprintf(col, sizeof col, "%s_%s", side[k], mom_col[j]);
            if (vd_table_numeric(&t, col, out->mom[k][j], err, VD_ERR_LEN))
                goto done;
        }
    for (int k = 0; k < 2; k++) {
        char col[96];
        snprintf(col, sizeof col, "%s_grf_vertical_BW", side[k]);
        if (vd_table_numeric(&t, col, out->grf[k][0], err, VD_ERR_LEN))
            goto done;
        snprintf(col, sizeof col, "%s_grf_anterior_BW", side[k]);
        if (vd_table_numeric(&t, col, out->grf[k][1], err, VD_ERR_LEN))
            goto done;
    }
    set_double_stance(out, lv, rv);
    wbds_tilt(dir, out);
    rc = 0;
done:
    free(buf);
    vd_table_free(&t);
    return rc;
}

/* The plates' centre of pressure of each foot (grf_600Hz.csv, per-foot
 * plates), on the right cycle whose times are tcyc[0..100]: the plate
 * sample nearest each cycle point; NAN where that foot carries less than
 * 20 N (meta.json's event threshold). */
static int opensim_cop(const char *dir, const double *tcyc, condition *out, char *err)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/grf_600Hz.csv", dir);
    vd_table t;
    if (vd_table_read(path, &t, err, VD_ERR_LEN) != 0)
        return -1;
    const size_t n = t.nrows;
    double *b = malloc(sizeof(double) * n * 5);
    int rc = -1;
    if (!b || n < 2)
        goto done;
    double *tm = b, *cx[2] = {b + n, b + 2 * n}, *fy[2] = {b + 3 * n, b + 4 * n};
    if (vd_table_numeric(&t, "time_s", tm, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "R_COPx_m", cx[0], err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "L_COPx_m", cx[1], err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "R_Fy_vert_N", fy[0], err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "L_Fy_vert_N", fy[1], err, VD_ERR_LEN))
        goto done;
    const double dtp = (tm[n - 1] - tm[0]) / (double)(n - 1);
    for (int i = 0; i < NPTS; i++) {
        const double u = (tcyc[i] - tm[0]) / dtp;
        const long j = lround(u);
        for (int k = 0; k < 2; k++)
            out->cop[k][i] = (j >= 0 && (size_t)j < n && fy[k][j] >= 20.0) ? cx[k][j] : (double)NAN;
    }
    out->has_cop = 1;
    rc = 0;
done:
    free(b);
    vd_table_free(&t);
    return rc;
}

/* The heel and toe-tip markers of both feet (raw/subject01_walk.trc: the
 * marker file OpenSim's IK used, tab separated, mm, the same lab frame as the
 * plates) at the right cycle's times tcyc[0..100], linear interpolation of the
 * forward (X) coordinate. Leaves has_foot_markers = 0 when the file or a
 * marker is missing. */
/** DIR/meta.json into *meta; on failure says why on stderr. */
static int read_meta(const char *dir, vd_json *meta)
{
    char err[VD_ERR_LEN], path[1024];
    snprintf(path, sizeof path, "%s/meta.json", dir);
    if (vd_json_read(path, meta, NULL, err, sizeof err) != 0) {
        fprintf(stderr, "validate_ren: %s\n", err);
        return 1;
    }
    return 0;
}

/** The interval of t among the ascending times tm[0..n) (n >= 2; the first or
 *  last one beyond the ends) and t's weight in it, for linear interpolation:
 *  y(t) = y[k] + *w (y[k + 1] - y[k]). */
static size_t interval_at(const double *tm, size_t n, double t, double *w)
{
    size_t k = 0;
    while (k + 2 < n && tm[k + 1] < t)
        k++;
    *w = (t - tm[k]) / (tm[k + 1] - tm[k]);
    return k;
}

static void opensim_foot_markers(const char *dir, const double *tcyc, condition *out)
{
    static const char *const name[4] = {"R.Heel", "R.Toe.Tip", "L.Heel", "L.Toe.Tip"};
    char path[1024];
    snprintf(path, sizeof path, "%s/raw/subject01_walk.trc", dir);
    FILE *f = fopen(path, "r");
    if (!f)
        return;
    enum { MAXF = 400 };
    static const size_t line_len = 16384;
    char *line = malloc(line_len);
    double *tm = malloc(sizeof(double) * MAXF), *mx = malloc(sizeof(double) * MAXF * 4);
    int col[4] = {-1, -1, -1, -1}, nf = 0;
    if (!line || !tm || !mx)
        goto done;
    for (int ln = 0; ln < 5 && fgets(line, (int)line_len, f); ln++) {
        if (ln != 3)
            continue;
        int k = 0;
        for (char *p = line, *e; p; p = e ? e + 1 : NULL, k++) {
            e = strchr(p, '\t');
            const size_t len = e ? (size_t)(e - p) : strcspn(p, "\r\n");
            for (int q = 0; q < 4; q++)
                if (len == strlen(name[q]) && !strncmp(p, name[q], len))
                    col[q] = k;
        }
    }
    for (int q = 0; q < 4; q++)
        if (col[q] < 0)
            goto done;
    while (nf < MAXF && fgets(line, (int)line_len, f)) {
        double v[256];
        int k = 0;
        char *p = line, *e = NULL;
        while (k < 256) {
            v[k] = strtod(p, &e);
            if (e == p)
                break;
            p = e;
            k++;
        }
        if (k < 2)
            continue; /* the blank line before the data */
        int okq = 1;
        for (int q = 0; q < 4; q++)
            okq = okq && col[q] < k;
        if (!okq)
            break;
        tm[nf] = v[1];
        for (int q = 0; q < 4; q++)
            mx[q * MAXF + nf] = 1e-3 * v[col[q]];
        nf++;
    }
    if (nf < 2)
        goto done;
    for (int i = 0; i < NPTS; i++) {
        double w;
        const size_t k = interval_at(tm, (size_t)nf, tcyc[i], &w);
        for (int q = 0; q < 4; q++) {
            const double *y = mx + q * MAXF;
            const double val = y[k] + w * (y[k + 1] - y[k]);
            if (q % 2 == 0)
                out->heel_x[q / 2][i] = val;
            else
                out->toe_x[q / 2][i] = val;
        }
    }
    out->has_foot_markers = 1;
done:
    fclose(f);
    free(line);
    free(tm);
    free(mx);
}

/* OpenSim's pelvis (frames_ik_id_60Hz.csv): its tilt at the right cycle's
 * times tcyc[0..100] (linear interpolation; anterior tilt positive, i.e.
 * -pelvis_tilt: OpenSim turns the pelvis about the lab z axis, which points to
 * the right, so a positive pelvis_tilt lifts its front), and, over the frames
 * of that cycle, the RMS of the pelvis origin's acceleration (five-point
 * second difference of pelvis_tx, pelvis_ty) against the whole-body COM's
 * from the plates (grf_600Hz.csv, both feet, the sample nearest each frame). */
static int opensim_pelvis(const char *dir, const double *tcyc, condition *out, char *err)
{
    char path[1024];
    vd_table t, g;
    snprintf(path, sizeof path, "%s/frames_ik_id_60Hz.csv", dir);
    if (vd_table_read(path, &t, err, VD_ERR_LEN) != 0)
        return -1;
    snprintf(path, sizeof path, "%s/grf_600Hz.csv", dir);
    if (vd_table_read(path, &g, err, VD_ERR_LEN) != 0) {
        vd_table_free(&t);
        return -1;
    }
    const size_t n = t.nrows, ng = g.nrows;
    double *rf[2] = {NULL, NULL};
    double *b = malloc(sizeof(double) * (4 * n + 5 * ng));
    int rc = -1;
    if (!b || n < 5 || ng < 2)
        goto done;
    double *tm = b, *tl = b + n, *px = b + 2 * n, *py = b + 3 * n, *gt = b + 4 * n;
    double *lx = NULL;
    double *gx[2] = {gt + ng, gt + 2 * ng}, *gy[2] = {gt + 3 * ng, gt + 4 * ng};
    if (vd_table_numeric(&t, "time_s", tm, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "pelvis_tilt_deg", tl, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "pelvis_tx_m", px, err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "pelvis_ty_m", py, err, VD_ERR_LEN) ||
        vd_table_numeric(&g, "time_s", gt, err, VD_ERR_LEN) ||
        vd_table_numeric(&g, "R_Fx_ant_N", gx[0], err, VD_ERR_LEN) ||
        vd_table_numeric(&g, "L_Fx_ant_N", gx[1], err, VD_ERR_LEN) ||
        vd_table_numeric(&g, "R_Fy_vert_N", gy[0], err, VD_ERR_LEN) ||
        vd_table_numeric(&g, "L_Fy_vert_N", gy[1], err, VD_ERR_LEN))
        goto done;
    for (int i = 0; i < NPTS; i++) {
        double f;
        const size_t k = interval_at(tm, n, tcyc[i], &f);
        out->tilt[i] = -(tl[k] + f * (tl[k + 1] - tl[k]));
        out->trunk[i] = out->tilt[i];
        out->pelvis_pos[0][i] = px[k] + f * (px[k + 1] - px[k]);
        out->pelvis_pos[1][i] = py[k] + f * (py[k + 1] - py[k]);
    }
    rf[0] = malloc(sizeof(double) * n);
    rf[1] = malloc(sizeof(double) * n);
    if (!rf[0] || !rf[1] || vd_table_numeric(&t, "pelvis_tx_force_N", rf[0], err, VD_ERR_LEN) ||
        vd_table_numeric(&t, "pelvis_ty_force_N", rf[1], err, VD_ERR_LEN))
        goto done;
    out->has_tilt = 1;
    lx = malloc(sizeof(double) * n);
    if (lx && vd_table_numeric(&t, "lumbar_extension_deg", lx, err, VD_ERR_LEN) == 0) {
        for (int i = 0; i < NPTS; i++) {
            double f;
            const size_t k = interval_at(tm, n, tcyc[i], &f);
            out->trunk[i] -= lx[k] + f * (lx[k + 1] - lx[k]);
        }
        out->has_trunk = 1;
    }
    const double dt = (tm[n - 1] - tm[0]) / (double)(n - 1);
    const double dtg = (gt[ng - 1] - gt[0]) / (double)(ng - 1);
    double sp[2] = {0, 0}, sc[2] = {0, 0};
    size_t m = 0;
    for (size_t i = 2; i + 2 < n; i++) {
        if (tm[i] < tcyc[0] || tm[i] > tcyc[NPTS - 1])
            continue;
        const double *q[2] = {px, py};
        const long j = lround((tm[i] - gt[0]) / dtg);
        if (j < 0 || (size_t)j >= ng)
            continue;
        for (int a = 0; a < 2; a++) {
            const double rb = rf[a][i] / (out->mass * GP_GRAVITY_M_S2);
            out->residual_bw[a] += rb * rb;
            const double acc = (-q[a][i + 2] + 16 * q[a][i + 1] - 30 * q[a][i] + 16 * q[a][i - 1] -
                                q[a][i - 2]) / (12 * dt * dt);
            const double com = a == 0 ? (gx[0][j] + gx[1][j]) / out->mass
                                      : (gy[0][j] + gy[1][j]) / out->mass - GP_GRAVITY_M_S2;
            sp[a] += acc * acc;
            sc[a] += com * com;
        }
        m++;
    }
    if (m > 0) {
        for (int a = 0; a < 2; a++) {
            out->pelvis_acc_rms[a] = sqrt(sp[a] / (double)m);
            out->com_acc_rms[a] = sqrt(sc[a] / (double)m);
            out->residual_bw[a] = sqrt(out->residual_bw[a] / (double)m);
        }
        out->has_pelvis_acc = 1;
    }
    rc = 0;
done:
    free(b);
    free(rf[0]);
    free(rf[1]);
    free(lx);
    vd_table_free(&t);
    vd_table_free(&g);
    return rc;
}

/* ---- OpenSim's scaled model (issue 18, fourth pass) ------------------- */

/* the numbers after the first `tag` that follows `from` in text (at most
 * n); the count read, 0 when absent */
static int osim_numbers(const char *text, const char *from, const char *tag, double *v, int n)
{
    const char *p = strstr(text, from);
    if (!p || !(p = strstr(p, tag)))
        return 0;
    p += strlen(tag);
    int k = 0;
    while (k < n) {
        char *e;
        const double d = strtod(p, &e);
        if (e == p)
            break;
        v[k++] = d;
        p = e;
    }
    return k;
}

/* raw/subject01.osim: the right leg's segments for sagittal rotation about
 * the joint axes (z), the foot composed of talus (origin at the ankle),
 * calcaneus (at the subtalar joint's offset) and toes (at the MTP's); the
 * sum of every body's mass; the right hip joint centre in the pelvis frame.
 * The foot frame's x is taken as the sole line (forward when the foot is
 * flat), as OpenSim's calcaneus frame is. */
static int opensim_segments(const char *dir, condition *out, char *err)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/raw/subject01.osim", dir);
    FILE *f = fopen(path, "rb");
    if (!f) {
        vd_errorf(err, VD_ERR_LEN, "%s: cannot open", path);
        return -1;
    }
    char *text = NULL;
    size_t len = 0;
    if (fseek(f, 0, SEEK_END) == 0) {
        const long sz = ftell(f);
        if (sz > 0 && fseek(f, 0, SEEK_SET) == 0 && (text = malloc((size_t)sz + 1)) != NULL)
            len = fread(text, 1, (size_t)sz, f);
    }
    fclose(f);
    if (!text) {
        vd_errorf(err, VD_ERR_LEN, "%s: cannot read", path);
        return -1;
    }
    text[len] = '\0';
    int rc = -1;
    double m[5], c[5][3], I[5][3], sub[3], mtp[3], hjc[3], ank[3];
    static const char *const body[5] = {"femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r"};
    for (int b = 0; b < 5; b++) {
        osim_body_t ob;
        if (osim_body(text, body[b], &ob) != 0) {
            vd_errorf(err, VD_ERR_LEN, "%s: body %s lacks mass, mass_center or inertia", path,
                      body[b]);
            goto done;
        }
        m[b] = ob.mass_kg;
        memcpy(c[b], ob.com_m, sizeof c[b]);
        I[b][0] = I[b][1] = 0;
        I[b][2] = ob.izz_kg_m2;
    }
    if (osim_joint_parent_offset(text, "subtalar_r", sub) != 0 ||
        osim_joint_parent_offset(text, "mtp_r", mtp) != 0 ||
        osim_joint_parent_offset(text, "hip_r", hjc) != 0 ||
        osim_joint_parent_offset(text, "ankle_r", ank) != 0) {
        vd_errorf(err, VD_ERR_LEN, "%s: no subtalar_r, mtp_r, hip_r or ankle_r offset", path);
        goto done;
    }
    for (int a = 0; a < 2; a++)
        if (osim_joint_spline(text, "knee_r", a, out->knee_kx[a], out->knee_ky[a], 16,
                              &out->knee_n[a], &out->knee_scale[a]) != 0) {
            vd_errorf(err, VD_ERR_LEN, "%s: knee_r lacks its translation splines", path);
            goto done;
        }
    for (int s = 0; s < 2; s++) {
        out->lab_com[s][0] = c[s][0];
        out->lab_com[s][1] = c[s][1];
        out->lab_ankle[s] = ank[s];
    }
    /* every body's mass: each <Body name=...> block's first <mass> */
    out->lab_mass_kg = 0;
    for (const char *p = strstr(text, "<Body name=\""); p; p = strstr(p + 1, "<Body name=\"")) {
        double mb;
        if (osim_numbers(p, "<Body name=\"", "<mass>", &mb, 1) == 1)
            out->lab_mass_kg += mb;
    }
    /* thigh and shank: origin at the proximal joint, COM on the -y axis */
    for (int s = 0; s < 2; s++) {
        out->lab_seg[s].mass_kg = m[s];
        out->lab_seg[s].com_m = hypot(c[s][0], c[s][1]);
        out->lab_seg[s].inertia_kg_m2 = I[s][2];
        out->lab_seg[s].length_m = 0;
    }
    /* foot: the three bodies' COMs in the talus frame (origin at the ankle) */
    const double px[3] = {c[2][0], sub[0] + c[3][0], sub[0] + mtp[0] + c[4][0]};
    const double py[3] = {c[2][1], sub[1] + c[3][1], sub[1] + mtp[1] + c[4][1]};
    double mf = 0, cx = 0, cy = 0;
    for (int b = 0; b < 3; b++) {
        mf += m[2 + b];
        cx += m[2 + b] * px[b];
        cy += m[2 + b] * py[b];
    }
    cx /= mf;
    cy /= mf;
    double If = 0;
    for (int b = 0; b < 3; b++)
        If += I[2 + b][2] + m[2 + b] * ((px[b] - cx) * (px[b] - cx) + (py[b] - cy) * (py[b] - cy));
    out->lab_seg[2].mass_kg = mf;
    out->lab_seg[2].com_m = hypot(cx, cy);
    out->lab_seg[2].inertia_kg_m2 = If;
    out->lab_seg[2].length_m = 0;
    out->lab_foot_com[0] = cx;
    out->lab_foot_com[1] = cy;
    out->hjc_m[0] = hjc[0];
    out->hjc_m[1] = hjc[1];
    out->has_lab_seg = 1;
    rc = 0;
done:
    free(text);
    return rc;
}

/* one periodic signal at 100 points -> its 5th-order Fourier series
 * (fit_series's layout for one segment) */
static void fit_one(const double *y, double *cf)
{
    memset(cf, 0, sizeof(double) * GP_REN_NCOEF);
    for (int i = 0; i < 100; i++) {
        const double ph = 2.0 * GP_PI * i / 100.0;
        cf[0] += y[i] / 100.0;
        for (int k = 1; k <= GP_REN_ORDER; k++) {
            cf[2 * k - 1] += 2.0 * y[i] * cos(k * ph) / 100.0;
            cf[2 * k] += 2.0 * y[i] * sin(k * ph) / 100.0;
        }
    }
}

/* the measured hip joint centre on the right cycle: the pelvis origin (IK)
 * plus hjc_m turned by pelvis_tilt (OpenSim's rotation about z, = -tilt
 * here), the drift over the cycle removed linearly, as a Fourier series */
static void opensim_hip_path(condition *out)
{
    double h[2][NPTS];
    for (int i = 0; i < NPTS; i++) {
        const double a = gp_deg_to_rad(-out->tilt[i]), ca = cos(a), sa = sin(a);
        h[0][i] = out->pelvis_pos[0][i] + out->hjc_m[0] * ca - out->hjc_m[1] * sa;
        h[1][i] = out->pelvis_pos[1][i] + out->hjc_m[0] * sa + out->hjc_m[1] * ca;
    }
    for (int q = 0; q < 2; q++) {
        const double drift = h[q][NPTS - 1] - h[q][0];
        double y[100];
        for (int i = 0; i < 100; i++)
            y[i] = h[q][i] - drift * i / 100.0;
        fit_one(y, out->hip_fit[q]);
    }
    out->has_hip_path = 1;
}

/* The OpenSim trial as a condition: the right and left cycle files (each
 * side from its own heel strike, the columns already in the clinical signs
 * the WBDS files use; see the dataset's units_and_conventions), inputs from
 * meta.json. */
static int load_opensim(const char *dir, condition *out, char *err)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/meta.json", dir);
    vd_json meta;
    if (vd_json_read(path, &meta, NULL, err, VD_ERR_LEN) != 0)
        return -1;
    memset(out, 0, sizeof *out);
    snprintf(out->file, sizeof out->file, "subject01_walk");
    if (vd_json_path_number(&meta, path, "subject.body_mass_kg", &out->mass, err) ||
        vd_json_path_number(&meta, path, "subject.height_m", &out->height, err) ||
        vd_json_path_number(&meta, path, "trial.estimated_belt_speed_m_per_s", &out->speed, err) ||
        vd_json_path_number(&meta, path, "trial.right_cycle.stride_time_s", &out->period, err)) {
        vd_json_free(&meta);
        return -1;
    }
    {
        /* leg length: the mean of the two sides' static-marker ASIS to medial
         * malleolus (as docs/validation.md's generator takes it) */
        double lr, ll;
        if (vd_json_path_number(&meta, path,
                                "subject.leg_length_mm_static_markers.R.ASIS_to_medial_malleolus_mm",
                                &lr, err) ||
            vd_json_path_number(&meta, path,
                                "subject.leg_length_mm_static_markers.L.ASIS_to_medial_malleolus_mm",
                                &ll, err)) {
            vd_json_free(&meta);
            return -1;
        }
        out->leg_m = 0.5e-3 * (lr + ll);
    }
    vd_json_free(&meta);
    static const char *const file[2] = {"gaitcycle_right_101pts.csv", "gaitcycle_left_101pts.csv"};
    double vbw[2][NPTS], tcyc[NPTS];
    for (int k = 0; k < 2; k++) {
        snprintf(path, sizeof path, "%s/%s", dir, file[k]);
        vd_table t;
        if (vd_table_read(path, &t, err, VD_ERR_LEN) != 0)
            return -1;
        int bad = t.nrows != NPTS ||
                  vd_table_numeric(&t, "grf_vertical_BW", vbw[k], err, VD_ERR_LEN) ||
                  vd_table_numeric(&t, "grf_anterior_BW", out->grf[k][1], err, VD_ERR_LEN) ||
                  (k == 0 && vd_table_numeric(&t, "time_s", tcyc, err, VD_ERR_LEN));
        for (int j = 0; j < 3 && !bad; j++)
            bad = vd_table_numeric(&t, ang_col[j], out->ang[k][j], err, VD_ERR_LEN) ||
                  vd_table_numeric(&t, mom_col[j], out->mom[k][j], err, VD_ERR_LEN);
        if (!bad && k == 0)
            bad = vd_table_numeric(&t, "grf_anterior_BW", out->apgrf, err, VD_ERR_LEN);
        if (t.nrows != NPTS)
            vd_errorf(err, VD_ERR_LEN, "%s: %zu rows, not %d", path, t.nrows, NPTS);
        vd_table_free(&t);
        if (bad)
            return -1;
    }
    memcpy(out->hip, out->ang[0][0], sizeof out->hip);
    memcpy(out->knee, out->ang[0][1], sizeof out->knee);
    memcpy(out->ankle, out->ang[0][2], sizeof out->ankle);
    memcpy(out->vgrf, vbw[0], sizeof out->vgrf);
    memcpy(out->grf[0][0], vbw[0], sizeof out->grf[0][0]);
    memcpy(out->grf[1][0], vbw[1], sizeof out->grf[1][0]);
    if (opensim_cop(dir, tcyc, out, err) != 0 || opensim_pelvis(dir, tcyc, out, err) != 0)
        return -1;
    opensim_foot_markers(dir, tcyc, out);
    if (opensim_segments(dir, out, err) != 0)
        return -1;
    opensim_hip_path(out);
    double nkg[2][NPTS];
    for (int k = 0; k < 2; k++)
        for (int i = 0; i < NPTS; i++)
            nkg[k][i] = vbw[k][i] * GP_GRAVITY_M_S2; /* BW -> N/kg */
    set_double_stance(out, nkg[1], nkg[0]);
    return 0;
}

static void families_md(FILE *f, const gp_solve_result *r)
{
    fprintf(f, "| family | members | lowest energy [J] | highest [J] | swing knee peak [deg] | "
               "stance knee min [deg] | ankle min [deg] | trunk range [deg] |\n");
    fprintf(f, "| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (size_t i = 0; i < r->n_families; i++) {
        const gp_solve_family *F = &r->families[i];
        fprintf(f, "| %zu | %zu | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |\n", i + 1, F->members,
                F->energy_min_J, F->energy_max_J, deg(F->swing_knee_peak_rad),
                deg(F->stance_knee_min_rad), deg(F->ankle_min_rad), deg(F->trunk_range_rad));
    }
    size_t infeasible = 0;
    for (size_t i = 0; i < r->n_starts; i++)
        infeasible += r->starts[i].feasible ? 0u : 1u;
    fprintf(f, "\n%zu start(s), %zu ended infeasible (max scaled violation above 1e-3) or "
               "without convergence.\n\n", r->n_starts, infeasible);
    fprintf(f, "| start | energy [J] | exact | max violation | NLopt code | evaluations | family |\n");
    fprintf(f, "| --- | --- | --- | --- | --- | --- | --- |\n");
    for (size_t i = 0; i < r->n_starts; i++) {
        const gp_solve_start *s = &r->starts[i];
        char fam[32];
        if (s->family == SIZE_MAX)
            snprintf(fam, sizeof fam, "-");
        else
            snprintf(fam, sizeof fam, "%zu", s->family + 1);
        fprintf(f, "| %zu | %.1f | %.1f | %.4f | %d | %u | %s |\n", i, s->energy_J, s->energy_exact_J,
                s->max_violation, s->nlopt_code, s->evaluations, fam);
    }
    fprintf(f, "\n");
}

/* ---- measured walking evaluated in the model ----------------------------- */

/* Total absolute joint work of the lab's own inverse dynamics over one cycle
 * [J]: sum over both sides and the three joints of |M dtheta| (trapezoidal
 * moment over each of the 100 intervals), times body mass. The moment and
 * flexion sign conventions pair up so that the product is the joint power
 * up to a sign per joint, which |.| removes. */
static double lab_work_J(const condition *c)
{
    double w = 0;
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 3; j++)
            for (int i = 0; i < NPTS - 1; i++) {
                const double dth = gp_deg_to_rad(c->ang[k][j][i + 1] - c->ang[k][j][i]);
                w += fabs(0.5 * (c->mom[k][j][i] + c->mom[k][j][i + 1]) * dth);
            }
    return w * c->mass;
}

/* th[j][i]: segment j's angle at i % of the cycle -> its 5th-order Fourier
 * series by the discrete Fourier transform of the 100 samples (the model's
 * own representation, eq. 7) */
static void fit_series(const double th[4][100], double *x)
{
    memset(x, 0, sizeof(double) * GP_REN_NX);
    for (int i = 0; i < 100; i++) {
        const double ph = 2.0 * GP_PI * i / 100.0;
        for (int j = 0; j < 4; j++) {
            double *cf = x + j * GP_REN_NCOEF;
            cf[0] += th[j][i] / 100.0;
            for (int k = 1; k <= GP_REN_ORDER; k++) {
                cf[2 * k - 1] += 2.0 * th[j][i] * cos(k * ph) / 100.0;
                cf[2 * k] += 2.0 * th[j][i] * sin(k * ph) / 100.0;
            }
        }
    }
}

/* The measured right-side cycle as model unknowns: trunk upright (the data
 * have no trunk angle), thigh = hip flexion - pelvic tilt (measured when the
 * condition has it) - a constant offset (the segment definitions differ), shank = thigh - knee flexion, foot = shank + dorsiflexion +
 * pi/2. */
static void measured_angles(const condition *c, double offset_rad, double th[4][100])
{
    double mean = 0, tmean = 0;
    const int trunk = c->has_trunk && c->use_trunk;
    if (c->has_tilt)
        for (int i = 0; i < 100; i++)
            mean += c->tilt[i] / 100.0;
    if (trunk)
        for (int i = 0; i < 100; i++)
            tmean += c->trunk[i] / 100.0;
    for (int i = 0; i < 100; i++) {
        /* the thigh in the lab: hip flexion less the pelvis's anterior tilt,
         * measured (its change over the cycle) when recorded, plus the
         * constant offset fitted to the loop closure */
        const double tilt = c->has_tilt ? gp_deg_to_rad(c->tilt[i] - mean) : 0.0;
        const double thigh = gp_deg_to_rad(c->hip[i]) - tilt - offset_rad;
        const double shank = thigh - gp_deg_to_rad(c->knee[i]);
        /* HAT angle = pi - lean */
        th[0][i] = trunk ? GP_PI - gp_deg_to_rad(c->trunk[i] - tmean) : GP_PI;
        th[1][i] = thigh;
        th[2][i] = shank;
        th[3][i] = shank + gp_deg_to_rad(c->ankle[i]) + 0.5 * GP_PI;
    }
}

static void measured_x(const condition *c, double offset_rad, double *x)
{
    double th[4][100];
    measured_angles(c, offset_rad, th);
    fit_series(th, x);
}

typedef struct in_model {
    double offset_deg, closure_m, energy_J, ds_J, worst[GP_REN_C_GROUPS];
} in_model;

/* blend: the chain in double support -- CHAIN_PLAIN (the default base: the
 * leading foot from heel strike), CHAIN_BLEND (ds_blend) or CHAIN_MIDWAY
 * (plain, the base passing midway: ds_base midway) */
enum { CHAIN_PLAIN = 0, CHAIN_BLEND = 1, CHAIN_MIDWAY = 2 };
static int model_for(const gp_ren_input *in, int female, int blend, gp_ren_ds_rule rule,
                     gp_ren_model *m)
{
    gp_ren_options ro;
    gp_ren_options_default(&ro);
    ro.sex = female ? GP_DELEVA_FEMALE : GP_DELEVA_MALE;
    ro.ds_blend = blend == CHAIN_BLEND;
    if (blend == CHAIN_MIDWAY)
        ro.ds_base = GP_REN_BASE_MIDWAY;
    ro.ds_rule = (int)rule;
    return gp_ren_model_init(m, in, &ro, NULL) == GP_OK ? 0 : -1;
}

/* a measured cycle x evaluated in model m: energy, its double-support part,
 * closure error and each constraint group's worst value */
static int evaluate_x(const gp_ren_model *m, const double *x, in_model *out)
{
    memset(out, 0, sizeof *out);
    gp_ren_summary sm;
    const size_t n = m->opt.samples;
    gp_ren_sample *s = calloc(n, sizeof *s);
    double *cv = malloc(sizeof(double) * m->n_con);
    double e;
    int rc = -1;
    if (!s || !cv || gp_ren_trajectory(m, x, s, n, &sm) != GP_OK ||
        gp_ren_evaluate(m, x, &e, NULL, cv, NULL) != GP_OK)
        goto done;
    out->energy_J = sm.energy_exact_J;
    out->closure_m = sm.max_closure_m;
    out->ds_J = 0;
    for (size_t i = 0; i < n; i++) {
        const double u = s[i].cycle;
        if (u < m->ds || (u >= 0.5 && u < 0.5 + m->ds))
            for (int k = 0; k < 2; k++)
                for (int j = 0; j < 3; j++)
                    out->ds_J += fabs(s[i].power_W[k][j]) * m->in.period_s / (double)n;
    }
    for (int g = 0; g < GP_REN_C_GROUPS; g++) {
        out->worst[g] = -HUGE_VAL;
        for (size_t i = m->group_start[g]; i < m->group_start[g + 1]; i++)
            if (cv[i] > out->worst[g])
                out->worst[g] = cv[i];
    }
    rc = 0;
done:
    free(s);
    free(cv);
    return rc;
}

static int evaluate_measured(const gp_ren_input *in, int female, int blend, gp_ren_ds_rule rule,
                             const condition *c, in_model *out, double *x_out)
{
    gp_ren_model m;
    if (model_for(in, female, blend, rule, &m) != 0)
        return -1;
    /* the pelvic offset is a kinematic fit: the one (0.5 deg grid, +/-20
     * deg) that best closes the two legs' loop in double support; the
     * energy plays no part in choosing it */
    double x[GP_REN_NX], best = HUGE_VAL, offset = 0;
    gp_ren_summary sm;
    for (int k = -40; k <= 40; k++) {
        measured_x(c, gp_deg_to_rad(0.5 * k), x);
        if (gp_ren_trajectory(&m, x, NULL, 0, &sm) == GP_OK && sm.max_closure_m < best) {
            best = sm.max_closure_m;
            offset = 0.5 * k;
        }
    }
    measured_x(c, gp_deg_to_rad(offset), x);
    const int rc = evaluate_x(&m, x, out);
    out->offset_deg = offset;
    if (x_out)
        memcpy(x_out, x, sizeof x);
    return rc;
}

/* ---- issue 18: where measured walking's extra work comes from ---------- */

/* the double-support variants a measured cycle is evaluated under */
typedef struct ds_variant {
    const char *label;
    int blend;
    gp_ren_ds_rule rule;
} ds_variant;
static const ds_variant ds_variants[] = {
    {"`linear`, plain chain (the seed's reading; the default before issue 18)", 0, GP_REN_DS_LINEAR},
    {"`linear`, blended (`ds_blend`)", 1, GP_REN_DS_LINEAR},
    {"`sta` (Ren 2008 smooth transition)", 0, GP_REN_DS_STA},
    {"`sta`, chain base passing midway through double support (`ds_base` `midway`)", 2,
     GP_REN_DS_STA},
    {"`cop` (moment-balanced at the rolling contacts)", 0, GP_REN_DS_COP},
    {"`cop`, blended (`ds_blend`)", 1, GP_REN_DS_COP},
};
#define N_DSV (sizeof ds_variants / sizeof ds_variants[0])

/* a limb's phase at u (its own cycle, 0 = its heel strike), d = double stance / period */
enum { PH_LOAD = 0, PH_SINGLE, PH_PRESWING, PH_SWING, PH_COUNT };
static const char *const phase_name[PH_COUNT] = {
    "leading in double support", "single support", "trailing in double support", "swing"};
static int limb_phase(double u, double d)
{
    u -= floor(u);
    return u < d ? PH_LOAD : (u < 0.5 ? PH_SINGLE : (u < 0.5 + d ? PH_PRESWING : PH_SWING));
}

/* periodic linear interpolation of a 101-point cycle at fraction u */
static double at_cycle(const double *y, double u)
{
    u -= floor(u);
    const double p = 100.0 * u;
    const int k = (int)p;
    const double f = p - k;
    const double a = y[k % 100], b = y[(k + 1) % 100];
    return (1 - f) * a + f * b;
}

typedef struct ds_diag {
    in_model e;
    double work[PH_COUNT][3];       /* model, both limbs, by each limb's own phase [J] */
    double rmse_split[6];           /* over double support [BW]: leading Fy, trailing Fy,
                                       leading Fx, trailing Fx, total Fy, total Fx */
    double lead_share_model, lead_share_lab; /* mean leading vertical share over double support */
    double cop_gap_model, cop_gap_lab, cop_gap_rmse; /* leading minus trailing CoP [m] */
    size_t cop_n;
    double rmse_total_ss[2];        /* whole-body Fy, Fx against the plates' sum, single support [BW] */
    double rule_on_lab[4];          /* the rule's shares applied to the plates' total: RMSE of
                                       leading Fy, trailing Fy, leading Fx, trailing Fx [BW] */
    double ren08_on_lab[2];         /* trailing Fy, Fx: Ren 2008's form (the heel-strike load
                                       times the share) on the plates [BW] */
    double hs_jump_cm, hs_dv_m_s;   /* the hip's horizontal jump at heel strike (position
                                       extrapolated from before) and velocity change */
    double imposed_J;               /* the model's legs with the plates' loads, bottom up */
    double split_plates_J;          /* ... with the plates' total split by the variant's rule
                                       (linear, sta), each foot's force at its rolling contact */
    double closed_J, closed_rms_deg, closed_closure_m; /* the motion made to close the loop
                                       (project_closure): energy, RMS angle change; NAN if none */
    double closed_work[PH_COUNT][3];
    double imposed_work[PH_COUNT][3];
    /* the plates' loads bottom up, each foot's force at the lab's centre of
     * pressure instead of the rolling contact: [0] the CoP the lab's own
     * ankle moment implies (every condition), [1] the plates' CoP placed
     * along the model's foot by its fraction of the heel-to-toe-marker
     * distance (OpenSim); NAN where the condition lacks it */
    double labcop_J[2], labcop_work[2][PH_COUNT][3];
    double labcop_rms_m[2];         /* the model's rolling contact against that CoP: RMS over the
                                       samples with the foot carrying >= COP_MIN_BW [m] */
    double labcop_ankle_rms_Nm;     /* [0]: the model's ankle moment against the lab's, RMS over
                                       those samples (the foot's own mass and inertia only) */
    double cop_frac_model[2], cop_frac_lab[2]; /* [1]: mean CoP along the foot (heel 0, toe 1)
                                       over the first / second half of stance */
    double foot_len_m;              /* the model's foot (heel to toe tip) */
} ds_diag;

/* a centre of pressure is placed (and compared) only where its foot carries
 * at least this share of body weight: below it the plates' CoP is noise
 * (OpenSim's event threshold is 20 N, 0.03 BW) and the implied one divides
 * by a vanishing force */
#define COP_MIN_BW 0.05

/* a measured foot's load [BW] at fraction u of the right cycle; the left
 * series is in its own cycle, half a cycle later; missing = unloaded */
static double meas_load(const condition *c, int k, int q, double u)
{
    const double v = at_cycle(c->grf[k][q], u - 0.5 * k);
    return isfinite(v) ? v : 0.0;
}

static void lab_work_phases(const condition *c, double d, double w[PH_COUNT][3])
{
    memset(w, 0, sizeof(double) * PH_COUNT * 3);
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 3; j++)
            for (int i = 0; i < NPTS - 1; i++) {
                const double dth = gp_deg_to_rad(c->ang[k][j][i + 1] - c->ang[k][j][i]);
                w[limb_phase((i + 0.5) / 100.0, d)][j] +=
                    fabs(0.5 * (c->mom[k][j][i] + c->mom[k][j][i + 1]) * dth) * c->mass;
            }
}

/* ---- measured walking made to close the model's loop --------------------- */

typedef struct proj_ctx {
    const gp_ren_model *m;
    const double *xm;   /* the measured cycle's coefficients */
    double *c, *jac;    /* scratch: the model's constraints and Jacobian */
    int failed;
} proj_ctx;

/* mean square of the segment-angle change over the cycle [rad^2], summed
 * over the four dofs: by Parseval, a0^2 + (a_k^2 + b_k^2) / 2 */
static double proj_objective(unsigned n, const double *x, double *grad, void *data)
{
    const proj_ctx *k = data;
    double f = 0;
    for (unsigned i = 0; i < n; i++) {
        const unsigned h = ((i % GP_REN_NCOEF) + 1) / 2; /* harmonic */
        const double w = h == 0 ? 1.0 : 0.5 * (1.0 + (double)(h * h * h * h)), d = x[i] - k->xm[i];
        f += w * d * d;
        if (grad)
            grad[i] = 2.0 * w * d;
    }
    return f;
}

static void proj_closure(unsigned mc, double *result, unsigned n, const double *x, double *grad,
                         void *data)
{
    proj_ctx *k = data;
    double e;
    if (gp_ren_evaluate(k->m, x, &e, NULL, k->c, grad ? k->jac : NULL) != GP_OK) {
        k->failed = 1;
        for (unsigned i = 0; i < mc; i++)
            result[i] = HUGE_VAL;
        return;
    }
    const size_t g0 = k->m->group_start[GP_REN_C_CLOSURE];
    memcpy(result, k->c + g0, sizeof(double) * mc);
    if (grad)
        memcpy(grad, k->jac + g0 * n, sizeof(double) * mc * n);
}

/* The nearest motion (least mean-square change of the segment angles) that
 * meets the model's double-support closure constraints (gp_ren.h: the
 * trailing foot on its rolling contact within closure_tol_m and slip_tol_m),
 * by NLopt SLSQP from the measured cycle xm. *rms_deg: the RMS change per
 * angle. The energy plays no part. */
static int project_closure(const gp_ren_model *m, const double *xm, double *x, double *rms_deg)
{
    const size_t g0 = m->group_start[GP_REN_C_CLOSURE], g1 = m->group_start[GP_REN_C_CLOSURE + 1];
    proj_ctx k = {m, xm, malloc(sizeof(double) * m->n_con),
                  malloc(sizeof(double) * m->n_con * GP_REN_NX), 0};
    double *tol = malloc(sizeof(double) * (g1 - g0 + 1));
    int rc = -1;
    if (!k.c || !k.jac || !tol)
        goto done;
    for (size_t i = 0; i < g1 - g0; i++)
        tol[i] = 1e-6;
    memcpy(x, xm, sizeof(double) * GP_REN_NX);
    nlopt_opt o = nlopt_create(NLOPT_LD_SLSQP, GP_REN_NX);
    if (!o)
        goto done;
    nlopt_set_min_objective(o, proj_objective, &k);
    nlopt_add_inequality_mconstraint(o, (unsigned)(g1 - g0), proj_closure, &k, tol);
    nlopt_set_xtol_rel(o, 1e-8);
    nlopt_set_maxeval(o, 400);
    double f;
    const nlopt_result r = nlopt_optimize(o, x, &f);
    nlopt_destroy(o);
    double e;
    if (k.failed || r < 0 || gp_ren_evaluate(m, x, &e, NULL, k.c, NULL) != GP_OK)
        goto done;
    double worst = 0;
    for (size_t i = g0; i < g1; i++)
        worst = k.c[i] > worst ? k.c[i] : worst;
    if (worst > 1e-3) /* the scaled feasibility of gp_solve */
        goto done;
    {
        /* the plain RMS change of the four angles over the cycle (Parseval,
         * unweighted), not the weighted objective */
        double ms = 0;
        for (int i = 0; i < GP_REN_NX; i++) {
            const double d = x[i] - xm[i];
            ms += ((i % GP_REN_NCOEF) == 0 ? 1.0 : 0.5) * d * d;
        }
        *rms_deg = deg(sqrt(ms / 4.0));
    }
    rc = 0;
done:
    free(k.c);
    free(k.jac);
    free(tol);
    return rc;
}

/* The plates' loads (g: per foot fx, fy series as ds_diagnose lays them
 * out) bottom up with each foot's force at the lab's centre of pressure
 * (ds_diag.labcop_*). s: the model's own trajectory of the same motion (its
 * ankles, heels, toes). */
static void labcop_variants(const gp_ren_model *m, const condition *c, const double *x,
                            const gp_ren_sample *s, double *g, size_t n, ds_diag *out)
{
    const double bw = c->mass * GP_GRAVITY_M_S2, dt = m->in.period_s / (double)n;
    double *cop = malloc(sizeof(double) * 4 * n), *contact = cop ? cop + 2 * n : NULL;
    gp_ren_sample *s2 = calloc(n, sizeof *s2);
    for (int v = 0; v < 2; v++) {
        out->labcop_J[v] = out->labcop_rms_m[v] = NAN;
        out->cop_frac_model[v] = out->cop_frac_lab[v] = NAN;
    }
    out->labcop_ankle_rms_Nm = NAN;
    out->foot_len_m = m->foot.length_m;
    if (!cop || !s2)
        goto done;
    {
        /* the rolling contacts under the plates' loads (a foot's contact is
         * reported where it is loaded, so take them from the plates' run) */
        const gp_ren_ground g0 = {{g, g + 2 * n}, {g + n, g + 3 * n}, {NULL, NULL}};
        if (gp_ren_trajectory_ground(m, x, &g0, s2, n, NULL) != GP_OK)
            goto done;
        for (size_t i = 0; i < n; i++)
            for (int k = 0; k < 2; k++)
                contact[(size_t)k * n + i] = s2[i].contact_x_m[k];
    }
    for (int v = 0; v < 2; v++) {
        if (v == 1 && !(c->has_cop && c->has_foot_markers))
            continue;
        double se = 0, fm[2] = {0, 0}, fl[2] = {0, 0};
        size_t nn = 0, nh[2] = {0, 0};
        for (size_t i = 0; i < n; i++)
            for (int k = 0; k < 2; k++) {
                const double u = s[i].cycle, fx = g[(size_t)(2 * k) * n + i],
                             fy = g[(size_t)(2 * k + 1) * n + i];
                double cx = NAN;
                if (fy >= COP_MIN_BW * bw) {
                    if (v == 0) {
                        /* plantarflexor moment = (CoP - ankle) Fy + ankle height Fx
                         * (the foot's own mass and inertia left out) */
                        const double mp = at_cycle(c->mom[k][2], u - 0.5 * k) * c->mass;
                        cx = s[i].ankle_m[k].x + (mp - s[i].ankle_m[k].y * fx) / fy;
                    } else {
                        const double h = at_cycle(c->heel_x[k], u), t = at_cycle(c->toe_x[k], u),
                                     p = at_cycle(c->cop[k], u);
                        if (isfinite(p) && fabs(t - h) > 1e-3) {
                            const double fr = (p - h) / (t - h);
                            cx = s[i].heel_m[k].x + fr * (s[i].toe_m[k].x - s[i].heel_m[k].x);
                            /* the model's rolling contact as a fraction of its foot */
                            const double fr_m = (contact[(size_t)k * n + i] - s[i].heel_m[k].x) /
                                                (s[i].toe_m[k].x - s[i].heel_m[k].x);
                            const int half = limb_phase(u - 0.5 * k, m->ds) >= PH_SINGLE &&
                                             fmod(u - 0.5 * k + 1.0, 1.0) >= 0.5 * (0.5 + m->ds);
                            if (isfinite(fr_m)) {
                                fm[half] += fr_m;
                                fl[half] += fr;
                                nh[half]++;
                            }
                        }
                    }
                }
                cop[(size_t)k * n + i] = cx;
                const double ct = contact[(size_t)k * n + i];
                if (isfinite(cx) && isfinite(ct)) {
                    se += (cx - ct) * (cx - ct);
                    nn++;
                }
            }
        const gp_ren_ground gr = {{g, g + 2 * n}, {g + n, g + 3 * n}, {cop, cop + n}};
        gp_ren_summary sm;
        if (gp_ren_trajectory_ground(m, x, &gr, s2, n, &sm) != GP_OK)
            continue;
        out->labcop_J[v] = sm.energy_exact_J;
        out->labcop_rms_m[v] = nn ? sqrt(se / (double)nn) : (double)NAN;
        memset(out->labcop_work[v], 0, sizeof out->labcop_work[v]);
        double sa = 0;
        size_t na = 0;
        for (size_t i = 0; i < n; i++)
            for (int k = 0; k < 2; k++) {
                for (int j = 0; j < 3; j++)
                    out->labcop_work[v][limb_phase(s2[i].cycle - 0.5 * k, m->ds)][j] +=
                        fabs(s2[i].power_W[k][j]) * dt;
                if (v == 0 && isfinite(cop[(size_t)k * n + i])) {
                    const double d = s2[i].ankle_plantarflexor_Nm[k] -
                                     at_cycle(c->mom[k][2], s2[i].cycle - 0.5 * k) * c->mass;
                    sa += d * d;
                    na++;
                }
            }
        if (v == 0)
            out->labcop_ankle_rms_Nm = na ? sqrt(sa / (double)na) : (double)NAN;
        for (int h = 0; h < 2 && v == 1; h++)
            if (nh[h]) {
                out->cop_frac_model[h] = fm[h] / (double)nh[h];
                out->cop_frac_lab[h] = fl[h] / (double)nh[h];
            }
    }
done:
    free(cop);
    free(s2);
}

static int ds_diagnose(const gp_ren_input *in, const condition *c, const ds_variant *v,
                       ds_diag *out)
{
    memset(out, 0, sizeof *out);
    double x[GP_REN_NX];
    if (evaluate_measured(in, c->female, v->blend, v->rule, c, &out->e, x) != 0)
        return -1;
    gp_ren_model m;
    if (model_for(in, c->female, v->blend, v->rule, &m) != 0)
        return -1;
    const size_t n = m.opt.samples;
    gp_ren_sample *s = calloc(n, sizeof *s);
    if (!s || gp_ren_trajectory(&m, x, s, n, NULL) != GP_OK) {
        free(s);
        return -1;
    }
    const double dt = m.in.period_s / (double)n, bw = c->mass * GP_GRAVITY_M_S2;
    double se[6] = {0}, sh_m = 0, sh_l = 0, cg_m = 0, cg_l = 0, cg_se = 0, se_ss[2] = {0},
           se_rule[4] = {0}, se_ren08[2] = {0};
    size_t nds = 0, ncop = 0, nss = 0;
    for (size_t i = 0; i < n; i++) {
        const double u = s[i].cycle;
        for (int k = 0; k < 2; k++)
            for (int j = 0; j < 3; j++)
                out->work[limb_phase(u - 0.5 * k, m.ds)][j] += fabs(s[i].power_W[k][j]) * dt;
        const int ds = u < m.ds || (u >= 0.5 && u < 0.5 + m.ds);
        double mf[2][2], pf[2][2];
        for (int k = 0; k < 2; k++) {
            for (int q = 0; q < 2; q++)
                mf[k][q] = meas_load(c, k, q, u);
            pf[k][0] = s[i].grf_y_N[k] / bw;
            pf[k][1] = s[i].grf_x_N[k] / bw;
        }
        if (!ds) {
            const double ey = pf[0][0] + pf[1][0] - mf[0][0] - mf[1][0];
            const double ex = pf[0][1] + pf[1][1] - mf[0][1] - mf[1][1];
            se_ss[0] += ey * ey;
            se_ss[1] += ex * ex;
            nss++;
            continue;
        }
        const int L = u < 0.5 ? 0 : 1, T = 1 - L; /* leading, trailing foot */
        {
            /* the rule alone: its leading shares on the plates' total */
            const double r = (u - (L ? 0.5 : 0.0)) / m.ds, tds = m.ds * m.in.period_s;
            double ly, lx;
            if (v->rule == GP_REN_DS_LINEAR) {
                ly = r;
                lx = m.opt.rfx_hc + (m.opt.rfx_to - m.opt.rfx_hc) * r;
            } else { /* sta: the same share for both components (ren.c says why) */
                ly = 1.0 - gp_sta_trailing_share(r * tds, tds);
                lx = ly;
            }
            const double ty = mf[0][0] + mf[1][0], tx = mf[0][1] + mf[1][1];
            const double e4[4] = {ly * ty - mf[L][0], (1 - ly) * ty - mf[T][0],
                                  lx * tx - mf[L][1], (1 - lx) * tx - mf[T][1]};
            for (int q = 0; q < 4; q++)
                se_rule[q] += e4[q] * e4[q];
            /* Ren 2008 as published: the trailing foot keeps its load at the
             * heel strike times the share; the leading foot takes the rest */
            const double uh = L ? 0.5 : 0.0;
            const double hy = meas_load(c, T, 0, uh), hx = meas_load(c, T, 1, uh);
            const double e2[2] = {hy * gp_sta_trailing_share(r * tds, tds) - mf[T][0],
                                  hx * gp_sta_trailing_ap_share(r) - mf[T][1]};
            se_ren08[0] += e2[0] * e2[0];
            se_ren08[1] += e2[1] * e2[1];
        }
        const double d6[6] = {pf[L][0] - mf[L][0], pf[T][0] - mf[T][0], pf[L][1] - mf[L][1],
                              pf[T][1] - mf[T][1],
                              pf[0][0] + pf[1][0] - mf[0][0] - mf[1][0],
                              pf[0][1] + pf[1][1] - mf[0][1] - mf[1][1]};
        for (int q = 0; q < 6; q++)
            se[q] += d6[q] * d6[q];
        const double tm = pf[0][0] + pf[1][0], tl = mf[0][0] + mf[1][0];
        sh_m += tm > 0 ? pf[L][0] / tm : 0.0;
        sh_l += tl > 0 ? mf[L][0] / tl : 0.0;
        nds++;
        if (c->has_cop) {
            const double ml = at_cycle(c->cop[L], u), mt = at_cycle(c->cop[T], u);
            const double gm = s[i].cop_x_m[L] - s[i].cop_x_m[T], gl = ml - mt;
            if (isfinite(gm) && isfinite(gl)) {
                cg_m += gm;
                cg_l += gl;
                cg_se += (gm - gl) * (gm - gl);
                ncop++;
            }
        }
    }
    for (int q = 0; q < 6; q++)
        out->rmse_split[q] = nds ? sqrt(se[q] / (double)nds) : (double)NAN;
    for (int q = 0; q < 4; q++)
        out->rule_on_lab[q] = nds ? sqrt(se_rule[q] / (double)nds) : (double)NAN;
    for (int q = 0; q < 2; q++)
        out->ren08_on_lab[q] = nds ? sqrt(se_ren08[q] / (double)nds) : (double)NAN;
    for (int q = 0; q < 2; q++)
        out->rmse_total_ss[q] = nss ? sqrt(se_ss[q] / (double)nss) : (double)NAN;
    {
        /* the hip at the left heel strike (sample n/2), where the chain's base
         * passes to the other foot: jump against the path extrapolated from
         * the two samples before, and the change of finite-difference velocity */
        const size_t h = n / 2;
        const double x0 = s[h - 2].hip_m.x, x1 = s[h - 1].hip_m.x, x2 = s[h].hip_m.x,
                     x3 = s[h + 1].hip_m.x;
        out->hs_jump_cm = 100.0 * (x2 - (2.0 * x1 - x0));
        out->hs_dv_m_s = ((x3 - x2) - (x1 - x0)) / dt;
    }
    {
        /* the same kinematics with the plates' loads, bottom up */
        double *g = malloc(sizeof(double) * n * 4);
        gp_ren_sample *s2 = calloc(n, sizeof *s2);
        gp_ren_summary sm2;
        if (!g || !s2) {
            free(g);
            free(s2);
            free(s);
            return -1;
        }
        for (size_t i = 0; i < n; i++)
            for (int k = 0; k < 2; k++) {
                g[(size_t)(2 * k) * n + i] = meas_load(c, k, 1, s[i].cycle) * bw;
                g[(size_t)(2 * k + 1) * n + i] = meas_load(c, k, 0, s[i].cycle) * bw;
            }
        const gp_ren_ground gr = {{g, g + 2 * n}, {g + n, g + 3 * n}, {NULL, NULL}};
        if (gp_ren_trajectory_ground(&m, x, &gr, s2, n, &sm2) == GP_OK) {
            out->imposed_J = sm2.energy_exact_J;
            for (size_t i = 0; i < n; i++)
                for (int k = 0; k < 2; k++)
                    for (int j = 0; j < 3; j++)
                        out->imposed_work[limb_phase(s2[i].cycle - 0.5 * k, m.ds)][j] +=
                            fabs(s2[i].power_W[k][j]) * dt;
        } else {
            out->imposed_J = NAN;
        }
        labcop_variants(&m, c, x, s, g, n, out);
        /* the plates' total (the whole-body load measured, not the model's)
         * split by the rule's shares, each foot's force at its rolling
         * contact: what the split and the legs cost when the whole-body load
         * is right */
        out->split_plates_J = NAN;
        if (v->blend != CHAIN_BLEND && v->rule != GP_REN_DS_COP) {
            const double tds = m.ds * m.in.period_s;
            for (size_t i = 0; i < n; i++) {
                const double u = s[i].cycle;
                const int L = u < 0.5 ? 0 : 1;
                const double r = (u - (L ? 0.5 : 0.0)) / m.ds;
                double ly = 1.0, lx = 1.0;
                if (r < 1.0) {
                    if (v->rule == GP_REN_DS_LINEAR) {
                        ly = r;
                        lx = m.opt.rfx_hc + (m.opt.rfx_to - m.opt.rfx_hc) * r;
                    } else {
                        ly = lx = 1.0 - gp_sta_trailing_share(r * tds, tds);
                    }
                }
                const double tx = (meas_load(c, 0, 1, u) + meas_load(c, 1, 1, u)) * bw;
                const double ty = (meas_load(c, 0, 0, u) + meas_load(c, 1, 0, u)) * bw;
                g[(size_t)(2 * L) * n + i] = lx * tx;
                g[(size_t)(2 * L + 1) * n + i] = ly * ty;
                g[(size_t)(2 * (1 - L)) * n + i] = (1 - lx) * tx;
                g[(size_t)(2 * (1 - L) + 1) * n + i] = (1 - ly) * ty;
            }
            if (gp_ren_trajectory_ground(&m, x, &gr, s2, n, &sm2) == GP_OK)
                out->split_plates_J = sm2.energy_exact_J;
        }
        free(g);
        free(s2);
    }
    {
        /* the measured motion made to close the model's loop */
        double xc[GP_REN_NX];
        gp_ren_summary sm3;
        gp_ren_sample *s3 = calloc(n, sizeof *s3);
        out->closed_J = out->closed_rms_deg = out->closed_closure_m = NAN;
        const int want = v->blend == CHAIN_PLAIN && v->rule != GP_REN_DS_COP; /* it takes a while */
        if (want && s3 && project_closure(&m, x, xc, &out->closed_rms_deg) == 0 &&
            gp_ren_trajectory(&m, xc, s3, n, &sm3) == GP_OK) {
            out->closed_J = sm3.energy_exact_J;
            out->closed_closure_m = sm3.max_closure_m;
            for (size_t i = 0; i < n; i++)
                for (int k = 0; k < 2; k++)
                    for (int j = 0; j < 3; j++)
                        out->closed_work[limb_phase(s3[i].cycle - 0.5 * k, m.ds)][j] +=
                            fabs(s3[i].power_W[k][j]) * dt;
        }
        free(s3);
    }
    out->lead_share_model = nds ? sh_m / (double)nds : (double)NAN;
    out->lead_share_lab = nds ? sh_l / (double)nds : (double)NAN;
    out->cop_n = ncop;
    if (ncop) {
        out->cop_gap_model = cg_m / (double)ncop;
        out->cop_gap_lab = cg_l / (double)ncop;
        out->cop_gap_rmse = sqrt(cg_se / (double)ncop);
    }
    free(s);
    return 0;
}

static const char *const joint_name[3] = {"hip", "knee", "ankle"};

/* the figures of one measured condition in the model, for the report and for
 * the summary over all conditions */
typedef struct measured_eval {
    double lab_J;
    ds_diag dg[N_DSV];
    int ok[N_DSV];
    double const_offset_J;   /* `sta`, plain chain, the pelvis's tilt a constant (NAN if the
                                condition has no measured tilt: then that is the main column) */
    double const_closure_m;
    double trunk_J;          /* `sta`, plain chain, the HAT turning as the measured trunk
                                (NAN if the condition has no trunk angle: WBDS) */
    double trunk_range_deg;  /* that trunk's range of forward lean over the cycle */
    double hip_rms[2][5];    /* single support (the right foot's), AP and vertical: RMS of
                                the hip's acceleration terms [m/s^2]: ankle roll, shank, thigh,
                                their sum (the hip), and the plates' whole-body COM */
    int hip_ok;
} measured_eval;

/* The stance hip's acceleration in single support, term by term (eq. 3
 * differentiated twice from the rolling ankle, eq. 2): the ankle's, then
 * -l_s d2/dt2 e_shank and -l_t d2/dt2 e_thigh, e = (sin th, -cos th), against
 * the whole-body COM's acceleration the plates measure (g (F / BW - (0, 1))). */
static int hip_terms(const gp_ren_input *in, const condition *c, double rms[2][5])
{
    gp_ren_model m;
    double x[GP_REN_NX];
    in_model e;
    if (evaluate_measured(in, c->female, 0, GP_REN_DS_STA, c, &e, x) != 0 ||
        model_for(in, c->female, 0, GP_REN_DS_STA, &m) != 0)
        return -1;
    double sum[2][5] = {{0}};
    size_t cnt = 0;
    const double ls = m.shank.length_m, lt = m.thigh.length_m;
    for (size_t i = 0; i < m.opt.samples; i++) {
        const double u = (double)i / (double)m.opt.samples, t = u * m.in.period_s;
        if (u < m.ds || u >= 0.5)
            continue;
        const gp_angle f = gp_ren_angle(&m, x, GP_REN_FOOT, t);
        const gp_angle sh = gp_ren_angle(&m, x, GP_REN_SHANK, t);
        const gp_angle th = gp_ren_angle(&m, x, GP_REN_THIGH, t);
        gp_vec2 dp, ddp;
        gp_ren_rolling(&m, f.theta_rad - 0.5 * GP_PI, NULL, &dp, &ddp);
        const double w2 = f.omega_rad_s * f.omega_rad_s;
        double a[2][5];
        a[0][0] = ddp.x * w2 + dp.x * f.alpha_rad_s2;
        a[1][0] = ddp.y * w2 + dp.y * f.alpha_rad_s2;
        const gp_angle *seg[2] = {&sh, &th};
        const double len[2] = {ls, lt};
        for (int k = 0; k < 2; k++) {
            const double sn = sin(seg[k]->theta_rad), cs = cos(seg[k]->theta_rad);
            const double om2 = seg[k]->omega_rad_s * seg[k]->omega_rad_s, al = seg[k]->alpha_rad_s2;
            a[0][1 + k] = len[k] * (sn * om2 - cs * al);
            a[1][1 + k] = -len[k] * (cs * om2 + sn * al);
        }
        for (int q = 0; q < 2; q++)
            a[q][3] = a[q][0] + a[q][1] + a[q][2];
        a[0][4] = GP_GRAVITY_M_S2 * (meas_load(c, 0, 1, u) + meas_load(c, 1, 1, u));
        a[1][4] = GP_GRAVITY_M_S2 * (meas_load(c, 0, 0, u) + meas_load(c, 1, 0, u) - 1.0);
        for (int q = 0; q < 2; q++)
            for (int k = 0; k < 5; k++)
                sum[q][k] += a[q][k] * a[q][k];
        cnt++;
    }
    if (!cnt)
        return -1;
    for (int q = 0; q < 2; q++)
        for (int k = 0; k < 5; k++)
            rms[q][k] = sqrt(sum[q][k] / (double)cnt);
    return 0;
}

static void measured_eval_run(const condition *c, const gp_ren_input *in, measured_eval *me)
{
    me->lab_J = lab_work_J(c);
    for (size_t v = 0; v < N_DSV; v++)
        me->ok[v] = ds_diagnose(in, c, &ds_variants[v], &me->dg[v]) == 0;
    me->const_offset_J = me->const_closure_m = NAN;
    if (c->has_tilt) {
        condition c0 = *c;
        c0.has_tilt = 0;
        in_model e;
        if (evaluate_measured(in, c->female, 0, GP_REN_DS_STA, &c0, &e, NULL) == 0) {
            me->const_offset_J = e.energy_J;
            me->const_closure_m = e.closure_m;
        }
    }
    me->trunk_J = me->trunk_range_deg = NAN;
    if (c->has_trunk) {
        condition ct = *c;
        ct.use_trunk = 1;
        in_model e;
        if (evaluate_measured(in, c->female, 0, GP_REN_DS_STA, &ct, &e, NULL) == 0)
            me->trunk_J = e.energy_J;
        double lo = HUGE_VAL, hi = -HUGE_VAL;
        for (int i = 0; i < NPTS; i++) {
            lo = c->trunk[i] < lo ? c->trunk[i] : lo;
            hi = c->trunk[i] > hi ? c->trunk[i] : hi;
        }
        me->trunk_range_deg = hi - lo;
    }
    me->hip_ok = hip_terms(in, c, me->hip_rms) == 0;
}

static void measured_md(FILE *f, const condition *c, const gp_ren_input *in)
{
    measured_eval me;
    measured_eval_run(c, in, &me);
    const double lab = me.lab_J;
    const ds_diag *dg = me.dg;
    const int *ok = me.ok;
    fprintf(f, "Measured walking in the model (the right-side mean cycle as the model's unknowns, "
               "trunk upright; exact |P| energy; the lab's figure is its own inverse dynamics, "
               "sum of |M dtheta| over both sides): lab %.1f J.\n\n", lab);
    fprintf(f, "| double support | pelvic offset [deg] | closure error [cm] | energy [J] | "
               "model / lab | of which in double support [J] | worst swing clearance [cm] | "
               "worst friction [BW^2] | worst vertical GRF [BW] |\n"
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (size_t v = 0; v < N_DSV; v++) {
        if (!ok[v]) {
            fprintf(f, "| %s | - | - | - | - | - | - | - | - |\n", ds_variants[v].label);
            continue;
        }
        const in_model *r = &dg[v].e;
        fprintf(f, "| %s | %.1f | %.1f | %.1f | %.2f | %.1f | %.2f | %.2f | %.2f |\n",
                ds_variants[v].label, r->offset_deg, 100 * r->closure_m, r->energy_J,
                r->energy_J / lab, r->ds_J, r->worst[GP_REN_C_CLEARANCE],
                r->worst[GP_REN_C_FRICTION], r->worst[GP_REN_C_VERTICAL]);
    }
    if (ok[0])
        fprintf(f, "| the same kinematics with the plates' loads (each foot's measured force at "
                   "its rolling contact, legs solved from the feet up) | %.1f | %.1f | %.1f | %.2f "
                   "| - | - | - | - |\n", dg[0].e.offset_deg, 100 * dg[0].e.closure_m,
                dg[0].imposed_J, dg[0].imposed_J / lab);
    if (ok[0] && isfinite(dg[0].labcop_J[0]))
        fprintf(f, "| the same, each foot's force at the centre of pressure the lab's own ankle "
                   "moment implies (CoP = ankle + (M_ankle - ankle height x Fx) / Fy, where the "
                   "foot carries >= %.2f BW; the model's ankle moment then differs from the "
                   "lab's by %.1f N m RMS, the foot's own mass and inertia) | %.1f | %.1f | %.1f "
                   "| %.2f | - | - | - | - |\n", COP_MIN_BW, dg[0].labcop_ankle_rms_Nm,
                dg[0].e.offset_deg, 100 * dg[0].e.closure_m, dg[0].labcop_J[0],
                dg[0].labcop_J[0] / lab);
    if (ok[0] && isfinite(dg[0].labcop_J[1]))
        fprintf(f, "| the same, each foot's force at the plates' centre of pressure, placed on the "
                   "model's foot at its measured fraction of the heel-to-toe-marker distance | "
                   "%.1f | %.1f | %.1f | %.2f | - | - | - | - |\n", dg[0].e.offset_deg,
                100 * dg[0].e.closure_m, dg[0].labcop_J[1], dg[0].labcop_J[1] / lab);
    for (size_t v = 0; v < N_DSV; v++)
        if (ok[v] && isfinite(dg[v].split_plates_J))
            fprintf(f, "| the same kinematics with the plates' total load split by %s, each "
                       "foot's force at its rolling contact | %.1f | %.1f | %.1f | %.2f | - | - | "
                       "- | - |\n", ds_variants[v].label, dg[v].e.offset_deg,
                    100 * dg[v].e.closure_m, dg[v].split_plates_J, dg[v].split_plates_J / lab);
    if (isfinite(me.const_offset_J))
        fprintf(f, "| `sta`, plain chain, the pelvis's tilt held constant (its measured change "
                   "over the cycle left out, as before) | - | %.1f | %.1f | %.2f | - | - | - | - |\n",
                100 * me.const_closure_m, me.const_offset_J, me.const_offset_J / lab);
    if (isfinite(me.trunk_J))
        fprintf(f, "| `sta`, plain chain, the HAT turning as the measured trunk (OpenSim's "
                   "torso: pelvis_tilt + lumbar_extension, its change about its mean; range "
                   "%.1f deg) | - | - | %.1f | %.2f | - | - | - | - |\n",
                me.trunk_range_deg, me.trunk_J, me.trunk_J / lab);
    for (size_t v = 0; v < N_DSV; v++)
        if (ok[v] && isfinite(dg[v].closed_J))
            fprintf(f, "| %s, the motion made to close the loop (RMS angle change %.1f deg) | "
                       "%.1f | %.1f | %.1f | %.2f | - | - | - | - |\n", ds_variants[v].label,
                    dg[v].closed_rms_deg, dg[v].e.offset_deg, 100 * dg[v].closed_closure_m,
                    dg[v].closed_J, dg[v].closed_J / lab);

    fprintf(f, "\n(Constraint values are c <= 0 when met, scaled as in gp_ren.h: clearance in cm "
               "below the required height, friction F_x^2 - mu^2 F_y^2, vertical -F_y.)\n\n");
    if (ok[0] && isfinite(dg[0].labcop_rms_m[0])) {
        const double fl = 100.0 / dg[0].foot_len_m;
        fprintf(f, "The model's centre of pressure (its rolling contact) against the lab's, RMS "
                   "over the samples where the foot carries >= %.2f BW: %.1f cm (%.0f %% of the "
                   "model's foot length) against the CoP the lab's ankle moment implies",
                COP_MIN_BW, 100 * dg[0].labcop_rms_m[0], fl * dg[0].labcop_rms_m[0]);
        if (isfinite(dg[0].labcop_rms_m[1]))
            fprintf(f, "; %.1f cm (%.0f %%) against the plates' CoP placed along the foot. Along "
                       "the foot (heel 0, toe tip 1), the plates' CoP sits at %.2f on average in "
                       "the first half of stance and %.2f in the second; the model's contact at "
                       "%.2f and %.2f", 100 * dg[0].labcop_rms_m[1], fl * dg[0].labcop_rms_m[1],
                    dg[0].cop_frac_lab[0], dg[0].cop_frac_lab[1], dg[0].cop_frac_model[0],
                    dg[0].cop_frac_model[1]);
        fprintf(f, ".\n\n");
    }
    if (me.hip_ok) {
        fprintf(f, "The stance hip's acceleration in single support (RMS over the right foot's "
                   "single support, m/s^2), term by term as the chain builds it from the rolling "
                   "ankle, against the whole-body COM's acceleration the plates measure (the "
                   "60 %% HAT rides rigidly on this hip):\n\n| direction | ankle (rolling foot) "
                   "| shank term | thigh term | hip (their sum) | whole-body COM, plates |\n"
                   "| --- | --- | --- | --- | --- | --- |\n");
        for (int q = 0; q < 2; q++)
            fprintf(f, "| %s | %.2f | %.2f | %.2f | %.2f | %.2f |\n", q ? "vertical" : "AP",
                    me.hip_rms[q][0], me.hip_rms[q][1], me.hip_rms[q][2], me.hip_rms[q][3],
                    me.hip_rms[q][4]);
        fprintf(f, "\n");
    }
    fprintf(f, "The whole-body load the model's kinematics need, before any split, against the "
               "sum of the plates (RMSE, BW), and the hip at the left heel strike, where the "
               "chain's base passes to the leading foot:\n\n| kinematics | total Fy, double "
               "support | total Fx, double support | total Fy, single support | total Fx, single "
               "support | hip jump at heel strike [cm] | hip velocity change [m/s] |\n"
               "| --- | --- | --- | --- | --- | --- | --- |\n");
    static const size_t kin_v[3] = {0, 1, 3};
    static const char *const kin_name[3] = {"plain chain", "blended (`ds_blend`)",
                                            "plain chain, base passing midway (`midway`)"};
    for (size_t q = 0; q < 3; q++) {
        const size_t v = kin_v[q];
        if (ok[v])
            fprintf(f, "| %s | %.3f | %.3f | %.3f | %.3f | %.1f | %.2f |\n",
                    kin_name[q], dg[v].rmse_split[4],
                    dg[v].rmse_split[5], dg[v].rmse_total_ss[0], dg[v].rmse_total_ss[1],
                    dg[v].hs_jump_cm, dg[v].hs_dv_m_s);
    }
    fprintf(f, "\nThe split in double support against the plates of each foot (RMSE over the "
               "model's double-support samples, BW): with the model's own whole-body load, and "
               "the rule's shares applied to the plates' total (the rule alone; `cop` needs the "
               "model's moment, so it has no such column); the leading foot's mean share of the "
               "vertical force%s:\n\n",
            c->has_cop ? "; and the distance from the trailing foot's centre of pressure to the "
                         "leading foot's, model against the plates (mean over the samples where "
                         "both plates are loaded)" : "");
    fprintf(f, "| double support | leading Fy | trailing Fy | leading Fx | trailing Fx | rule on "
               "the plates' total: leading Fy | trailing Fy | leading Fx | trailing Fx | Ren 2008's "
               "form (heel-strike load x share) on the plates: trailing Fy | trailing Fx | leading "
               "share, model | lab |%s\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | "
               "--- | --- | --- | --- |%s\n",
            c->has_cop ? " CoP gap, model [cm] | plates [cm] | RMSE [cm] |" : "",
            c->has_cop ? " --- | --- | --- |" : "");
    for (size_t v = 0; v < N_DSV; v++) {
        if (!ok[v])
            continue;
        const ds_diag *d = &dg[v];
        fprintf(f, "| %s | %.3f | %.3f | %.3f | %.3f |", ds_variants[v].label, d->rmse_split[0],
                d->rmse_split[1], d->rmse_split[2], d->rmse_split[3]);
        if (ds_variants[v].rule == GP_REN_DS_COP || ds_variants[v].blend == CHAIN_BLEND)
            fprintf(f, " - | - | - | - |");
        else
            fprintf(f, " %.3f | %.3f | %.3f | %.3f |", d->rule_on_lab[0], d->rule_on_lab[1],
                    d->rule_on_lab[2], d->rule_on_lab[3]);
        if (ds_variants[v].rule == GP_REN_DS_STA && ds_variants[v].blend != CHAIN_BLEND)
            fprintf(f, " %.3f | %.3f |", d->ren08_on_lab[0], d->ren08_on_lab[1]);
        else
            fprintf(f, " - | - |");
        fprintf(f, " %.2f | %.2f |", d->lead_share_model, d->lead_share_lab);
        if (c->has_cop)
            fprintf(f, " %.1f | %.1f | %.1f |", 100 * d->cop_gap_model, 100 * d->cop_gap_lab,
                    100 * d->cop_gap_rmse);
        fprintf(f, "\n");
    }
    double lw[PH_COUNT][3];
    const double d = in->double_stance_s / in->period_s;
    lab_work_phases(c, d, lw);
    fprintf(f, "\nEach joint's work [J], both sides, by each limb's own phase (the model's "
               "phases; the lab's work on the same split of its cycle):\n\n| phase | joint | lab |");
    for (size_t v = 0; v < N_DSV; v++)
        fprintf(f, " %s |", ds_variants[v].label);
    fprintf(f, " plates' loads | plates' loads at the CoP the lab's ankle moment implies |%s\n"
               "| --- | --- | --- |", isfinite(dg[0].labcop_J[1]) ? " plates' loads at the plates' "
               "CoP |" : "");
    for (size_t v = 0; v <= N_DSV + 1 + (isfinite(dg[0].labcop_J[1]) ? 1 : 0); v++)
        fprintf(f, " --- |");
    fprintf(f, "\n");
    for (int ph = 0; ph < PH_COUNT; ph++)
        for (int j = 0; j < 3; j++) {
            fprintf(f, "| %s | %s | %.1f |", phase_name[ph], joint_name[j], lw[ph][j]);
            for (size_t v = 0; v < N_DSV; v++)
                fprintf(f, ok[v] ? " %.1f |" : " - |", ok[v] ? dg[v].work[ph][j] : 0.0);
            fprintf(f, ok[0] ? " %.1f |" : " - |", ok[0] ? dg[0].imposed_work[ph][j] : 0.0);
            fprintf(f, ok[0] ? " %.1f |" : " - |", ok[0] ? dg[0].labcop_work[0][ph][j] : 0.0);
            if (isfinite(dg[0].labcop_J[1]))
                fprintf(f, " %.1f |", dg[0].labcop_work[1][ph][j]);
            fprintf(f, "\n");
        }
    fprintf(f, "\n");
}

static void agreement_row(FILE *f, const char *name, const char *unit, const double *pred,
                          const double *meas)
{
    gp_agreement a;
    if (gp_agreement_compute(pred, meas, NPTS, &a) != GP_OK) {
        fprintf(f, "| %s | - | - | - | - |\n", name);
        return;
    }
    fprintf(f, "| %s | %.2f %s | %.1f %% | %.1f %% | %.2f |\n", name, a.rmse, unit, 100 * a.rrmse,
            100 * a.rrmse_offset_removed, a.rho);
}

/* ---- Winter (2009) Table A.1: marker coordinates of one stride --------- */

/* Segment angles (gp_ren.h convention: from the downward vertical, counter-
 * clockwise, axis proximal -> distal) straight from the markers: HAT hip ->
 * rib cage, thigh hip -> knee, shank knee -> ankle (lateral malleolus), foot
 * heel -> toe marker (that line is level when the foot is flat in this
 * trial: heel and toe markers 4.8 cm high at frame 42). */
static double axis_angle(double x0, double y0, double x1, double y1)
{
    return atan2(x1 - x0, -(y1 - y0));
}

/* right toe off, frame (1-based): meta.json gives it only in words, "frames 1
 * and 70 are two successive right toe-offs" (the BMC notebook's statement) */
#define W_TO 70

/* the dataset's meta.json beside the markers: the subject as stated and the
 * right heel contacts (frames, 1-based) inferred from the heel marker */
static int winter_meta(const char *markers, double *mass, double *height, int *hs0, int *hs1,
                       char *err)
{
    char path[1024];
    snprintf(path, sizeof path, "%s", markers);
    char *slash = strrchr(path, '/');
    snprintf(slash ? slash + 1 : path, sizeof path - (size_t)(slash ? slash + 1 - path : 0),
             "meta.json");
    vd_json meta;
    if (vd_json_read(path, &meta, NULL, err, VD_ERR_LEN) != 0)
        return -1;
    int rc = -1;
    const vd_json *hs = vd_json_get(vd_json_get(vd_json_get(&meta, "events"),
                                                "inferred_here_from_heel_marker"),
                                    "right_heel_contact_frames");
    if (vd_json_path_number(&meta, path, "subject_as_stated_by_BMC_notebook.body_mass_kg", mass,
                            err) ||
        vd_json_path_number(&meta, path, "subject_as_stated_by_BMC_notebook.height_m", height, err))
        goto done;
    if (!hs || hs->type != VD_JSON_ARRAY || hs->count != 2 ||
        hs->items[0].type != VD_JSON_NUMBER || hs->items[1].type != VD_JSON_NUMBER) {
        vd_errorf(err, VD_ERR_LEN, "%s: no two right_heel_contact_frames", path);
        goto done;
    }
    *hs0 = (int)hs->items[0].number;
    *hs1 = (int)hs->items[1].number;
    if (!(*hs0 >= 1 && *hs1 > W_TO && W_TO > *hs0)) {
        vd_errorf(err, VD_ERR_LEN, "%s: heel contacts %d, %d do not bracket toe off %d", path,
                  *hs0, *hs1, W_TO);
        goto done;
    }
    rc = 0;
done:
    vd_json_free(&meta);
    return rc;
}

static int winter_md(FILE *f, const char *path, size_t starts, unsigned evals)
{
    char err[VD_ERR_LEN];
    double mass, height;
    int hs0, hs1;
    if (winter_meta(path, &mass, &height, &hs0, &hs1, err) != 0) {
        fprintf(stderr, "validate_ren: %s\n", err);
        return -1;
    }
    vd_table t;
    if (vd_table_read(path, &t, err, sizeof err) != 0) {
        fprintf(stderr, "validate_ren: %s\n", err);
        return -1;
    }
    static const char *cols[] = {"time_s", "rib_cage_x_cm", "rib_cage_y_cm", "right_hip_x_cm",
                                 "right_hip_y_cm", "right_knee_x_cm", "right_knee_y_cm",
                                 "right_ankle_x_cm", "right_ankle_y_cm", "right_heel_x_cm",
                                 "right_heel_y_cm", "right_toe_x_cm", "right_toe_y_cm"};
    enum { NC = sizeof cols / sizeof cols[0] };
    double *v[NC] = {0};
    int rc = -1;
    if (t.nrows < (size_t)hs1) {
        fprintf(stderr, "validate_ren: %s: %zu frames, the stride ends at frame %d\n", path,
                t.nrows, hs1);
        goto done;
    }
    for (size_t k = 0; k < NC; k++) {
        v[k] = malloc(sizeof(double) * t.nrows);
        if (!v[k] || vd_table_numeric(&t, cols[k], v[k], err, sizeof err) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            goto done;
        }
    }
    /* angles at 101 points over the cycle from right heel contact, frames
     * interpolated linearly (times are evenly spaced) */
    double th[4][NPTS];
    for (int n = 0; n < NPTS; n++) {
        const double fr = (hs0 - 1) + (double)n / 100.0 * (hs1 - hs0);
        size_t i = (size_t)floor(fr);
        if (i + 1 >= t.nrows)
            i = t.nrows - 2;
        const double w = fr - (double)i;
        double a[2][4];
        for (int q = 0; q < 2; q++) {
            const size_t r = i + (size_t)q;
#define P(k) (0.01 * v[k][r])
            a[q][0] = axis_angle(P(3), P(4), P(1), P(2));
            if (a[q][0] < 0)
                a[q][0] += 2.0 * GP_PI;
            a[q][1] = axis_angle(P(3), P(4), P(5), P(6));
            a[q][2] = axis_angle(P(5), P(6), P(7), P(8));
            a[q][3] = axis_angle(P(9), P(10), P(11), P(12));
#undef P
        }
        for (int j = 0; j < 4; j++)
            th[j][n] = (1 - w) * a[0][j] + w * a[1][j];
    }
    const double T = v[0][hs1 - 1] - v[0][hs0 - 1];
    const double stride = 0.01 * (v[9][hs1 - 1] - v[9][hs0 - 1]);
    const double stance = (double)(W_TO - hs0) / (double)(hs1 - hs0);
    /* the subject as BMC states it (meta.json): female */
    const gp_ren_input in = {stride / T, T, (stance - 0.5) * T, mass, height};
    double x[GP_REN_NX], th100[4][100];
    for (int j = 0; j < 4; j++)
        memcpy(th100[j], th[j], sizeof th100[j]);
    fit_series(th100, x);
    /* clinical angles of the measured cycle, as the model defines them */
    double meas[4][NPTS];
    for (int n = 0; n < NPTS; n++) {
        const double lean = GP_PI - th[0][n];
        meas[0][n] = deg(lean);
        meas[1][n] = deg(th[1][n] + lean);
        meas[2][n] = deg(th[1][n] - th[2][n]);
        meas[3][n] = deg(th[3][n] - 0.5 * GP_PI - th[2][n]);
    }
    fprintf(f, "## Winter (2009) Table A.1, one overground stride from markers\n\n"
               "Raw sagittal marker coordinates of one stride (`winter2009_tableA1`, unfiltered; "
               "the 5th-order series is the only smoothing). Segment angles come straight from "
               "the markers (HAT hip -> rib cage, thigh, shank, foot heel -> toe), so unlike the "
               "WBDS angles they need no pelvic or ankle offset, and the trunk is measured. "
               "Right heel contacts at frames %d and %d, toe off at frame %d; both sides are "
               "taken as symmetric. Ren inputs: %.2f m/s (heel-marker stride %.3f m), period "
               "%.3f s, double stance %.3f s, %.1f kg, %.2f m, female (as the BMC notebook states them; "
               "meta.json notes the book may say 56.7 kg and that the stated cadence disagrees with "
               "these heel contacts); stride %.2f of stature. Close to the paper's case in speed "
               "and period.\n\n", hs0, hs1, W_TO, in.speed_m_s, stride, T, in.double_stance_s,
            mass, height, stride / in.height_m);
    /* the stance ankle's path against the foot's pitch: the seed's eq. (1)
     * and Fig. 3, measured here, against the model's rolling sole */
    {
        gp_ren_model m;
        if (model_for(&in, 1, 0, GP_REN_DS_STA, &m) != 0) /* the sole only: any rule */
            goto done;
        const size_t h = (size_t)hs0 - 1;
        const double psi0 = atan2(v[12][h] - v[10][h], v[11][h] - v[9][h]);
        gp_vec2 p0, dp, ddp;
        gp_ren_rolling(&m, psi0, &p0, &dp, &ddp);
        fprintf(f, "The stance ankle's path against the foot's pitch (the seed's eq. 1 and Fig. 3: "
                   "forward travel since heel contact and height; measured = ankle marker, model = "
                   "the default rolling sole for this stature, the Hansen & Meier arc with heel and "
                   "toe arcs):\n\n| frame | foot pitch [deg] | measured travel [cm] | model "
                   "[cm] | measured height [cm] | model [cm] |\n| --- | --- | --- | --- | --- | --- |\n");
        double se_x = 0, se_y = 0, mean_dy = 0;
        int cnt = 0;
        for (int fr = hs0; fr <= W_TO; fr++) {
            const size_t i = (size_t)fr - 1;
            const double psi = atan2(v[12][i] - v[10][i], v[11][i] - v[9][i]);
            gp_vec2 p;
            gp_ren_rolling(&m, psi, &p, &dp, &ddp);
            const double mx = 0.01 * (v[7][i] - v[7][h]), my = 0.01 * v[8][i];
            const double px = p.x - p0.x, py = p.y;
            se_x += (px - mx) * (px - mx);
            se_y += (py - my) * (py - my);
            mean_dy += py - my;
            cnt++;
            if ((fr - hs0) % 6 == 0 || fr == W_TO)
                fprintf(f, "| %d | %.1f | %.1f | %.1f | %.1f | %.1f |\n", fr, deg(psi), 100 * mx,
                        100 * px, 100 * my, 100 * py);
        }
        mean_dy /= cnt;
        fprintf(f, "\nRMSE over the %d stance frames: travel %.1f cm, height %.1f cm (%.1f cm "
                   "with the mean height difference, %.1f cm, removed). (The marker sits on the "
                   "lateral malleolus, the model's ankle point, a little off the joint's "
                   "axis.)\n\n", cnt, 100 * sqrt(se_x / cnt), 100 * sqrt(se_y / cnt),
                100 * sqrt(fmax(se_y / cnt - mean_dy * mean_dy, 0.0)), 100 * mean_dy);
    }
    fprintf(f, "Measured walking in the model (exact |P| energy):\n\n"
               "| double support | closure error [cm] | energy [J] | of which in double support "
               "[J] | worst swing clearance [cm] | worst friction [BW^2] | worst vertical GRF "
               "[BW] |\n| --- | --- | --- | --- | --- | --- | --- |\n");
    for (size_t w = 0; w < N_DSV; w++) {
        gp_ren_model m;
        in_model r;
        if (model_for(&in, 1, ds_variants[w].blend, ds_variants[w].rule, &m) != 0 ||
            evaluate_x(&m, x, &r) != 0)
            goto done;
        fprintf(f, "| %s | %.1f | %.1f | %.1f | %.2f | %.2f | %.2f |\n", ds_variants[w].label,
                100 * r.closure_m, r.energy_J, r.ds_J, r.worst[GP_REN_C_CLEARANCE],
                r.worst[GP_REN_C_FRICTION], r.worst[GP_REN_C_VERTICAL]);
    }
    fprintf(f, "\n");
    gp_ren_model m;
    gp_solve_result r;
    fprintf(stderr, "validate_ren: Winter Table A.1, %zu starts\n", starts);
    if (solve_case(&in, 1, 0, starts, evals, &m, &r) != 0)
        goto done;
    families_md(f, &r);
    if (r.best == SIZE_MAX) {
        fprintf(f, "No feasible solution: no comparison.\n\n");
    } else {
        const size_t n = m.opt.samples;
        gp_ren_sample *s = calloc(n, sizeof *s);
        double *y = malloc(sizeof(double) * n * 4);
        if (s && y && gp_ren_trajectory(&m, r.starts[r.best].x, s, n, NULL) == GP_OK) {
            double p[4][NPTS];
            for (size_t i = 0; i < n; i++) {
                y[0 * n + i] = deg(s[i].trunk_lean_rad);
                y[1 * n + i] = deg(s[i].hip_flexion_rad[0]);
                y[2 * n + i] = deg(s[i].knee_flexion_rad[0]);
                y[3 * n + i] = deg(s[i].ankle_dorsiflexion_rad[0]);
            }
            for (int k = 0; k < 4; k++)
                resample(y + (size_t)k * n, n, p[k]);
            fprintf(f, "Chosen solution %.1f J. Agreement with the measured stride (same angle "
                       "definitions on both sides; no force data in this table):\n\n"
                       "| quantity | RMSE | rRMSE | rRMSE, offset removed | rho |\n"
                       "| --- | --- | --- | --- | --- |\n", r.starts[r.best].energy_J);
            agreement_row(f, "trunk lean", "deg", p[0], meas[0]);
            agreement_row(f, "hip flexion (thigh vs HAT)", "deg", p[1], meas[1]);
            agreement_row(f, "knee flexion", "deg", p[2], meas[2]);
            agreement_row(f, "ankle dorsiflexion", "deg", p[3], meas[3]);
            fprintf(f, "\n");
        }
        free(s);
        free(y);
    }
    gp_solve_result_free(&r);
    rc = 0;
done:
    for (size_t k = 0; k < NC; k++)
        free(v[k]);
    vd_table_free(&t);
    return rc;
}

/* The served reference and Zhao 2026 models (gp_model.h) on the same
 * condition, beside Ren's (p: Ren's right-side hip, knee, ankle [deg],
 * vertical and AP GRF [BW] at 101 points): rRMSE and rho of each. Their
 * cycle starts at the left heel strike, so the right side is read from its
 * own heel strike (events.right_heel_strike) on. */
static void other_models_md(FILE *f, const condition *c, double p[5][NPTS])
{
    if (!isfinite(c->leg_m))
        return;
    enum { NS = 201 };
    const size_t bytes = gp_gait_result_bytes(NS);
    void *storage = malloc(bytes);
    if (!storage)
        return;
    static const char *const qname[5] = {"hip flexion", "knee flexion", "ankle dorsiflexion",
                                         "vertical GRF", "AP GRF"};
    const double *meas[5] = {c->hip, c->knee, c->ankle, c->vgrf, c->apgrf};
    double pm[2][5][NPTS];
    int have[2][5] = {{0}};
    const gp_model_id ids[2] = {GP_MODEL_REFERENCE, GP_MODEL_ZHAO2026};
    for (int mi = 0; mi < 2; mi++) {
        const gp_model *md = gp_model_get(ids[mi]);
        gp_gait_result res;
        gp_zhao_options zo = gp_zhao_options_default();
        zo.samples = NS;
        const gp_gait_input gin = {c->leg_m, c->mass, 1.0 / c->period};
        if (!md || gp_gait_result_bind(&res, storage, bytes, NS) != GP_OK ||
            md->predict(&gin, &zo, &res, NULL) != GP_OK)
            continue;
        const double *series[5] = {res.right.hip_flexion_rad, res.right.knee_flexion_rad,
                                   res.has_ankle ? res.right.ankle_dorsiflexion_rad : NULL,
                                   res.right.grf_vertical_N, res.right.grf_anterior_N};
        for (int q = 0; q < 5; q++) {
            if (!series[q])
                continue;
            have[mi][q] = 1;
            for (int i = 0; i < NPTS; i++) {
                double u = (double)i / 100.0 + res.events.right_heel_strike;
                u -= floor(u);
                const double at = u * (NS - 1);
                const size_t k = (size_t)at;
                const double fr = at - (double)k;
                const double y = k + 1 < NS ? (1 - fr) * series[q][k] + fr * series[q][k + 1]
                                            : series[q][NS - 1];
                pm[mi][q][i] = q < 3 ? deg(y) : gp_force_to_bw(y, c->mass);
            }
        }
    }
    free(storage);
    fprintf(f, "Beside the other served models (gp_model.h) on the same condition, right side "
               "from its own heel strike (the reference model is fitted on WBDS conditions, "
               "which may include this one; Zhao 2026 predicts no ankle angle):\n\n"
               "| quantity | Ren 2007: rRMSE | rho | reference: rRMSE | rho | zhao2026: rRMSE "
               "| rho |\n| --- | --- | --- | --- | --- | --- | --- |\n");
    for (int q = 0; q < 5; q++) {
        gp_agreement a;
        fprintf(f, "| %s |", qname[q]);
        if (gp_agreement_compute(p[q], meas[q], NPTS, &a) == GP_OK)
            fprintf(f, " %.1f %% | %.2f |", 100 * a.rrmse, a.rho);
        else
            fprintf(f, " - | - |");
        for (int mi = 0; mi < 2; mi++)
            if (have[mi][q] && gp_agreement_compute(pm[mi][q], meas[q], NPTS, &a) == GP_OK)
                fprintf(f, " %.1f %% | %.2f |", 100 * a.rrmse, a.rho);
            else
                fprintf(f, " - | - |");
        fprintf(f, "\n");
    }
    fprintf(f, "\n");
}

/* the optimised gait of each measured condition, for the closing summary */
typedef struct opt_row {
    char name[64];
    double lab_J, energy_J;           /* lab's joint work; the chosen solution's exact |P| work */
    double swing_model, swing_lab;    /* swing knee flexion peak [deg], right side */
    double load_model, load_lab;      /* loading response: peak knee flexion over 0-20 % [deg] */
    double knee_rrmse;
    int ok;
    /* the local optimiser started from the measured cycle itself (issue 18):
     * its energy there, where it ends, and the knee it ends with */
    double warm_start_J, warm_J, warm_swing, warm_load;
    int warm_ok, warm_feasible;
} opt_row;

typedef struct opt_table {
    opt_row row[16];
    size_t n;
} opt_table;

/* peak of y (n samples over the cycle) over cycle fractions [a, b) */
static double peak_over(const double *y, size_t n, double a, double b)
{
    double v = -HUGE_VAL;
    for (size_t i = 0; i < n; i++) {
        const double u = (double)i / (double)n;
        if (u >= a && u < b && y[i] > v)
            v = y[i];
    }
    return v;
}

/* one measured condition: its inputs, its measured walking in the model, the
 * model's prediction and the agreement */
static int condition_md(FILE *f, const condition *c, size_t starts, unsigned evals,
                        opt_table *ot)
{
    gp_ren_model m;
    gp_solve_result r;
    const gp_ren_input in = {c->speed, c->period, c->ds_s, c->mass, c->height};
    fprintf(stderr, "validate_ren: %s, %zu starts\n", c->file, starts);
    if (starts > 0 && solve_case(&in, c->female, 0, starts, evals, &m, &r) != 0)
        return -1;
    fprintf(f, "### %s\n\n", c->file);
    fprintf(f, "Inputs: %.2f m/s, period %.3f s, double stance %.3f s (%zu of 100 points "
               "both feet loaded), %.1f kg, %.3f m, %s; stride %.3f m, %.2f of stature.\n\n",
            c->speed, c->period, c->ds_s, c->ds_points, c->mass, c->height,
            c->female ? "female" : "male", c->speed * c->period,
            c->speed * c->period / c->height);
    measured_md(f, c, &in);
    if (starts == 0)
        return 0; /* --starts 0: the measured walking only */
    families_md(f, &r);
    if (r.best == SIZE_MAX) {
        fprintf(f, "No feasible solution: no comparison.\n\n");
        gp_solve_result_free(&r);
        return 0;
    }
    const size_t n = m.opt.samples;
    gp_ren_sample *s = calloc(n, sizeof *s);
    double *y = malloc(sizeof(double) * n * 5);
    if (!s || !y) {
        free(s);
        free(y);
        gp_solve_result_free(&r);
        return -1;
    }
    gp_ren_trajectory(&m, r.starts[r.best].x, s, n, NULL);
    double p[5][NPTS];
    for (size_t i = 0; i < n; i++) {
        y[0 * n + i] = deg(s[i].hip_flexion_rad[0]);
        y[1 * n + i] = deg(s[i].knee_flexion_rad[0]);
        y[2 * n + i] = deg(s[i].ankle_dorsiflexion_rad[0]);
        y[3 * n + i] = gp_force_to_bw(s[i].grf_y_N[0], c->mass);
        y[4 * n + i] = gp_force_to_bw(s[i].grf_x_N[0], c->mass);
    }
    for (int k = 0; k < 5; k++)
        resample(y + (size_t)k * n, n, p[k]);
    {
        /* the chosen gait's work and knee against the lab's */
        opt_row *o = ot && ot->n < sizeof ot->row / sizeof ot->row[0] ? &ot->row[ot->n++] : NULL;
        const double lab = lab_work_J(c);
        double kr[NPTS];
        for (int i = 0; i < NPTS; i++)
            kr[i] = p[1][i];
        const double sw_m = peak_over(kr, 100, 0.5 + m.ds, 1.0),
                     sw_l = peak_over(c->knee, 100, 0.5 + m.ds, 1.0);
        const double lr_m = peak_over(kr, 100, 0.0, 0.2), lr_l = peak_over(c->knee, 100, 0.0, 0.2);
        fprintf(f, "Chosen solution %.1f J (%.1f J exact |P|), against the lab's joint work %.1f J: "
                   "%.2f. Right knee: swing peak %.1f deg (measured %.1f), peak flexion over 0-20 %% "
                   "of the cycle (loading response) %.1f deg (measured %.1f). Agreement with the "
                   "measured mean cycle:\n\n",
                r.starts[r.best].energy_J, r.starts[r.best].energy_exact_J, lab,
                r.starts[r.best].energy_exact_J / lab, sw_m, sw_l, lr_m, lr_l);
        if (o) {
            snprintf(o->name, sizeof o->name, "%.*s", (int)(strstr(c->file, "_gaitcycle") ?
                     (size_t)(strstr(c->file, "_gaitcycle") - c->file) : strlen(c->file)), c->file);
            o->lab_J = lab;
            o->energy_J = r.starts[r.best].energy_exact_J;
            o->swing_model = sw_m;
            o->swing_lab = sw_l;
            o->load_model = lr_m;
            o->load_lab = lr_l;
            gp_agreement a;
            o->knee_rrmse = gp_agreement_compute(p[1], c->knee, NPTS, &a) == GP_OK ? a.rrmse
                                                                                   : (double)NAN;
            o->ok = 1;
        }
    }
    {
        /* the same optimiser started from the measured cycle itself (a
         * knee-flexing, human gait): does the model keep it? */
        opt_row *o = ot && ot->n > 0 ? &ot->row[ot->n - 1] : NULL;
        double xm[GP_REN_NX];
        in_model e;
        gp_solve_options so;
        gp_solve_options_default(&so);
        so.max_evaluations = evals;
        gp_solve_start st;
        if (evaluate_measured(&in, c->female, 0, (gp_ren_ds_rule)m.opt.ds_rule, c, &e, xm) == 0 &&
            gp_solve_local(&m, xm, &so, &st) == GP_OK &&
            gp_ren_trajectory(&m, st.x, s, n, NULL) == GP_OK) {
            for (size_t i = 0; i < n; i++)
                y[i] = deg(s[i].knee_flexion_rad[0]);
            double kw[NPTS];
            resample(y, n, kw);
            const double sw = peak_over(kw, 100, 0.5 + m.ds, 1.0), lr = peak_over(kw, 100, 0.0, 0.2);
            fprintf(f, "Started instead from the measured cycle itself (%.1f J in the model), the "
                       "same local optimiser ends %s at %.1f J exact |P| (%.2f of the lab's "
                       "work), right knee swing peak %.1f deg, loading response %.1f deg.\n\n",
                    e.energy_J, st.feasible ? "feasible" : "infeasible", st.energy_exact_J,
                    st.energy_exact_J / lab_work_J(c), sw, lr);
            if (o) {
                o->warm_start_J = e.energy_J;
                o->warm_J = st.energy_exact_J;
                o->warm_swing = sw;
                o->warm_load = lr;
                o->warm_feasible = st.feasible;
                o->warm_ok = 1;
            }
        }
    }
    fprintf(f, "| quantity | RMSE | rRMSE | rRMSE, offset removed | rho |\n");
    fprintf(f, "| --- | --- | --- | --- | --- |\n");
    agreement_row(f, "hip flexion", "deg", p[0], c->hip);
    agreement_row(f, "knee flexion", "deg", p[1], c->knee);
    agreement_row(f, "ankle dorsiflexion", "deg", p[2], c->ankle);
    agreement_row(f, "vertical GRF", "BW", p[3], c->vgrf);
    agreement_row(f, "AP GRF", "BW", p[4], c->apgrf);
    fprintf(f, "\n");
    other_models_md(f, c, p);
    free(s);
    free(y);
    gp_solve_result_free(&r);
    return 0;
}

/* the optimised gaits of the measured conditions, after the fix */
static void opt_summary_md(FILE *f, const opt_table *ot, size_t starts)
{
    fprintf(f, "## The optimised gaits of the measured conditions, in brief\n\n"
               "The chosen (lowest-energy feasible) solution of each measured condition above "
               "(%zu starts, default options: double-support rule `sta`): its exact |P| work "
               "against the lab's joint work, the right knee's swing peak and loading-response "
               "flexion against the measured, and the knee's rRMSE (the reference and Zhao "
               "models' are in each condition's table).\n\n| condition | lab work [J] | model "
               "[J] | model / lab | swing knee peak, model [deg] | measured | loading response, "
               "model [deg] | measured | knee rRMSE |\n| --- | --- | --- | --- | --- | --- | --- "
               "| --- | --- |\n", starts);
    size_t in25 = 0, human = 0, n = 0;
    for (size_t i = 0; i < ot->n; i++) {
        const opt_row *o = &ot->row[i];
        if (!o->ok)
            continue;
        n++;
        const double q = o->energy_J / o->lab_J;
        in25 += q >= 0.75 && q <= 1.25;
        human += o->swing_model >= 50.0 && o->swing_model <= 70.0;
        fprintf(f, "| %s | %.1f | %.1f | %.2f | %.1f | %.1f | %.1f | %.1f | %.1f %% |\n", o->name,
                o->lab_J, o->energy_J, q, o->swing_model, o->swing_lab, o->load_model,
                o->load_lab, 100 * o->knee_rrmse);
    }
    fprintf(f, "\nOf %zu conditions with a feasible solution: %zu within +/-25 %% of the lab's "
               "work, %zu with a swing knee peak of 50-70 deg.\n\n", n, in25, human);
    fprintf(f, "The same local optimiser started from each condition's measured cycle (the "
               "model's unknowns fitted to it as in the issue-18 section), against the "
               "multistart's lowest family above:\n\n| condition | measured cycle in the model "
               "[J] | ends at [J] | feasible | swing knee peak [deg] | loading response [deg] | "
               "multistart's lowest [J] |\n| --- | --- | --- | --- | --- | --- | --- |\n");
    size_t lower = 0, kept = 0, nw = 0;
    for (size_t i = 0; i < ot->n; i++) {
        const opt_row *o = &ot->row[i];
        if (!o->ok || !o->warm_ok)
            continue;
        nw++;
        lower += o->warm_feasible && o->warm_J < o->energy_J;
        kept += o->warm_feasible && o->warm_swing >= 50.0 && o->warm_swing <= 70.0;
        fprintf(f, "| %s | %.1f | %.1f | %s | %.1f | %.1f | %.1f |\n", o->name, o->warm_start_J,
                o->warm_J, o->warm_feasible ? "yes" : "no", o->warm_swing, o->warm_load,
                o->energy_J);
    }
    fprintf(f, "\nOf %zu: %zu end feasible below the multistart's lowest energy; %zu end feasible "
               "with a swing knee peak of 50-70 deg.\n\n", nw, lower, kept);
}

/* ---- issue 18: the summary over every measured condition ---------------- */

static void summary_row(FILE *f, const char *name, const condition *c, double *lo, double *hi,
                        double *pelvis)
{
    const gp_ren_input in = {c->speed, c->period, c->ds_s, c->mass, c->height};
    measured_eval me;
    measured_eval_run(c, &in, &me);
    fprintf(f, "| %s | %.1f |", name, me.lab_J);
    for (size_t v = 0; v < N_DSV; v++) {
        if (!me.ok[v]) {
            fprintf(f, " - |");
            continue;
        }
        const double q = me.dg[v].e.energy_J / me.lab_J;
        fprintf(f, " %.1f (%.2f) |", me.dg[v].e.energy_J, q);
        lo[v] = q < lo[v] ? q : lo[v];
        hi[v] = q > hi[v] ? q : hi[v];
    }
    const double qi = me.ok[0] ? me.dg[0].imposed_J / me.lab_J : (double)NAN;
    const double qc = me.ok[2] ? me.dg[2].closed_J / me.lab_J : (double)NAN;
    const double qs = me.ok[2] ? me.dg[2].split_plates_J / me.lab_J : (double)NAN;
    const double q0 = me.const_offset_J / me.lab_J;
    fprintf(f, me.ok[0] ? " %.1f (%.2f) |" : " - |", me.dg[0].imposed_J, qi);
    fprintf(f, isfinite(qs) ? " %.1f (%.2f) |" : " - |", me.dg[2].split_plates_J, qs);
    fprintf(f, isfinite(qc) ? " %.1f (%.2f) |" : " - |", me.dg[2].closed_J, qc);
    fprintf(f, isfinite(q0) ? " %.1f (%.2f) |" : " - |", me.const_offset_J, q0);
    const double qt = me.trunk_J / me.lab_J;
    fprintf(f, isfinite(qt) ? " %.1f (%.2f) |" : " - |", me.trunk_J, qt);
    /* the plates' loads at the lab's CoP: implied by its ankle moment, and
     * the plates' own (OpenSim); the CoP gap to the model's rolling contact */
    const ds_diag *d0 = &me.dg[0];
    const double qa = me.ok[0] ? d0->labcop_J[0] / me.lab_J : (double)NAN;
    const double qp = me.ok[0] ? d0->labcop_J[1] / me.lab_J : (double)NAN;
    fprintf(f, isfinite(qa) ? " %.1f (%.2f) |" : " - |", d0->labcop_J[0], qa);
    fprintf(f, isfinite(qp) ? " %.1f (%.2f) |" : " - |", d0->labcop_J[1], qp);
    for (int v = 0; v < 2; v++)
        fprintf(f, me.ok[0] && isfinite(d0->labcop_rms_m[v]) ? " %.1f (%.0f %%) |" : " - |",
                100 * d0->labcop_rms_m[v], 100 * d0->labcop_rms_m[v] / d0->foot_len_m);
    fprintf(f, "\n");
    if (me.ok[0]) {
        /* the swing leg carries no ground load, so no CoP touches its work:
         * the model's swing work (hip + knee + ankle, both sides) over the lab's */
        double lw[PH_COUNT][3], wm = 0, wl = 0;
        lab_work_phases(c, in.double_stance_s / in.period_s, lw);
        for (int j = 0; j < 3; j++) {
            wm += d0->imposed_work[PH_SWING][j];
            wl += lw[PH_SWING][j];
        }
        const double qs_w = wm / wl;
        lo[N_DSV + 10] = qs_w < lo[N_DSV + 10] ? qs_w : lo[N_DSV + 10];
        hi[N_DSV + 10] = qs_w > hi[N_DSV + 10] ? qs_w : hi[N_DSV + 10];
    }
    for (size_t v = 0; v < 2; v++) {
        const double q = v ? qp : qa;
        if (!isfinite(q))
            continue;
        lo[N_DSV + 6 + v] = q < lo[N_DSV + 6 + v] ? q : lo[N_DSV + 6 + v];
        hi[N_DSV + 6 + v] = q > hi[N_DSV + 6 + v] ? q : hi[N_DSV + 6 + v];
        if (q < 0.75 || q > 1.25)
            lo[N_DSV + 8 + v] += 1.0; /* outside +/-25 % */
        hi[N_DSV + 8 + v] += 1.0;     /* conditions with the figure */
    }
    if (isfinite(qs) && (qs < 0.75 || qs > 1.25))
        lo[N_DSV + 4] += 1.0; /* conditions outside +/-25 % with the plates' total */
    if (isfinite(qs))
        hi[N_DSV + 4] += 1.0; /* conditions with that figure */
    if (isfinite(qt)) {
        lo[N_DSV + 5] = qt; /* the one condition with a measured trunk (OpenSim) */
        hi[N_DSV + 5] = me.dg[2].e.energy_J / me.lab_J;
    }
    if (isfinite(qs)) {
        lo[N_DSV + 2] = qs < lo[N_DSV + 2] ? qs : lo[N_DSV + 2];
        hi[N_DSV + 2] = qs > hi[N_DSV + 2] ? qs : hi[N_DSV + 2];
    }
    if (isfinite(q0)) {
        lo[N_DSV + 3] = q0 < lo[N_DSV + 3] ? q0 : lo[N_DSV + 3];
        hi[N_DSV + 3] = q0 > hi[N_DSV + 3] ? q0 : hi[N_DSV + 3];
    }
    if (c->has_pelvis_acc) {
        pelvis[0] = c->pelvis_acc_rms[0];
        pelvis[1] = c->pelvis_acc_rms[1];
        pelvis[2] = c->com_acc_rms[0];
        pelvis[3] = c->com_acc_rms[1];
        pelvis[4] = c->residual_bw[0];
        pelvis[5] = c->residual_bw[1];
        /* the model's hip path (default options) against the measured pelvis
         * origin, both less their means over the cycle and the pelvis's
         * drift over it (treadmill) removed: RMS difference, x then y */
        gp_ren_model m;
        double x[GP_REN_NX];
        in_model e;
        gp_ren_sample *sm = NULL;
        if (evaluate_measured(&in, c->female, CHAIN_PLAIN, GP_REN_DS_STA, c, &e, x) == 0 &&
            model_for(&in, c->female, CHAIN_PLAIN, GP_REN_DS_STA, &m) == 0 &&
            (sm = calloc(m.opt.samples, sizeof *sm)) != NULL &&
            gp_ren_trajectory(&m, x, sm, m.opt.samples, NULL) == GP_OK) {
            double d[2][100], mean[2] = {0, 0};
            const double drift = c->pelvis_pos[0][100] - c->pelvis_pos[0][0];
            for (int i = 0; i < 100; i++) {
                const gp_ren_sample *q = &sm[(size_t)i * m.opt.samples / 100];
                d[0][i] = (q->hip_m.x - m.in.speed_m_s * q->t_s) -
                          (c->pelvis_pos[0][i] - drift * i / 100.0);
                d[1][i] = q->hip_m.y - c->pelvis_pos[1][i];
                mean[0] += d[0][i] / 100.0;
                mean[1] += d[1][i] / 100.0;
            }
            for (int a = 0; a < 2; a++) {
                double se = 0;
                for (int i = 0; i < 100; i++)
                    se += (d[a][i] - mean[a]) * (d[a][i] - mean[a]);
                pelvis[6 + a] = sqrt(se / 100.0);
            }
        }
        free(sm);
    }
    if (isfinite(qi)) {
        lo[N_DSV] = qi < lo[N_DSV] ? qi : lo[N_DSV];
        hi[N_DSV] = qi > hi[N_DSV] ? qi : hi[N_DSV];
    }
    if (isfinite(qc)) {
        lo[N_DSV + 1] = qc < lo[N_DSV + 1] ? qc : lo[N_DSV + 1];
        hi[N_DSV + 1] = qc > hi[N_DSV + 1] ? qc : hi[N_DSV + 1];
    }
}

static int measured_summary_md(FILE *f, const vd_json *conds, const char *dir,
                               const char *opensim)
{
    char err[VD_ERR_LEN];
    fprintf(f, "## Measured walking in the model: where the extra work comes from (issue 18)\n\n"
               "Each condition's measured mean cycle is fed to the model as its unknowns (the "
               "motion fixed; trunk upright; the thigh from hip flexion less the pelvis's "
               "measured tilt (WBDS: the Visual3D export's RPelvisAngleZ; OpenSim: pelvis_tilt), "
               "with a constant offset fitted to close the legs' loop) and "
               "its exact |P| work is set against the lab's own inverse dynamics (sum of "
               "|M dtheta| over both sides). Columns: the double-support rules "
               "(`ds_rule`, gp_ren.h), with the plain or blended chain; then the same model "
               "kinematics with each foot's measured force at its rolling contact and the legs "
               "solved from the feet up (the lab's way: no whole-body equations, no split); then "
               "the nearest motion (least change of the segment angles, weighted by harmonic^4 "
               "so as not to add acceleration) that meets the model's closure constraints, under "
               "`sta`; then the plates' total load (the whole-body load measured instead of the "
               "model's) split by `sta`'s shares, each foot's force at its rolling contact; last, "
               "`sta` with the pelvis's tilt held constant (as before its measured change was "
               "used); and `sta` with the HAT turning as the measured trunk where the trunk is "
               "measured (OpenSim: the torso's pitch, pelvis_tilt + lumbar_extension, about its "
               "mean; the WBDS export has no trunk angle, so there the trunk stays upright). "
               "Energy [J] (model / lab):\n\n| condition | lab |");
    for (size_t v = 0; v < N_DSV; v++)
        fprintf(f, " %s |", ds_variants[v].label);
    fprintf(f, " plates' loads, bottom up | plates' total, split by `sta` | `sta`, loop closed | "
               "`sta`, pelvic tilt constant | `sta`, measured trunk | plates' loads at the CoP "
               "the lab's ankle moment implies | plates' loads at the plates' CoP | CoP gap, "
               "rolling contact to the implied CoP, RMS [cm] (of foot length) | to the plates' "
               "CoP |\n| --- | --- |");
    for (size_t v = 0; v < N_DSV + 9; v++)
        fprintf(f, " --- |");
    fprintf(f, "\n");
    /* lo, hi: each column's range of model / lab; [N_DSV + 4]: the count of
     * conditions outside +/-25 % with the plates' total and of all with it;
     * [N_DSV + 5]: OpenSim's measured-trunk and upright figures */
    /* [N_DSV + 6], [N_DSV + 7]: the range with the plates' loads at the
     * implied and at the plates' CoP; [N_DSV + 8], [N_DSV + 9]: their counts
     * outside +/-25 % (lo) and of all (hi) */
    /* [N_DSV + 10]: the swing leg's work, model (plates' loads) over the lab's */
    double lo[N_DSV + 11], hi[N_DSV + 11],
        pelvis[8] = {NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN};
    for (size_t v = 0; v < N_DSV + 4; v++) {
        lo[v] = HUGE_VAL;
        hi[v] = -HUGE_VAL;
    }
    lo[N_DSV + 4] = hi[N_DSV + 4] = 0.0;
    lo[N_DSV + 5] = hi[N_DSV + 5] = NAN;
    for (size_t v = N_DSV + 6; v < N_DSV + 11; v++) {
        if (v == N_DSV + 8 || v == N_DSV + 9)
            continue;
        lo[v] = HUGE_VAL;
        hi[v] = -HUGE_VAL;
    }
    lo[N_DSV + 8] = hi[N_DSV + 8] = lo[N_DSV + 9] = hi[N_DSV + 9] = 0.0;
    for (size_t ci = 0; ci < conds->count; ci++) {
        condition cd;
        if (load_condition(dir, &conds->items[ci], &cd, err) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            return -1;
        }
        char name[64];
        snprintf(name, sizeof name, "%.*s", (int)(strstr(cd.file, "_gaitcycle") ?
                 (size_t)(strstr(cd.file, "_gaitcycle") - cd.file) : strlen(cd.file)), cd.file);
        summary_row(f, name, &cd, lo, hi, pelvis);
    }
    if (opensim) {
        condition cd;
        if (load_opensim(opensim, &cd, err) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            return -1;
        }
        summary_row(f, "OpenSim subject01_walk", &cd, lo, hi, pelvis);
    }
    fprintf(f, "\nModel / lab over the conditions: ");
    for (size_t v = 0; v < N_DSV; v++)
        fprintf(f, "%s %.2f-%.2f; ", ds_variants[v].label, lo[v], hi[v]);
    fprintf(f, "with the plates' loads %.2f-%.2f; the plates' total split by `sta` %.2f-%.2f; "
               "`sta` with the loop closed %.2f-%.2f; `sta` with the pelvic tilt constant "
               "%.2f-%.2f. Within +/-25 %% of the lab on every condition: %s with the model's own "
               "loads (`sta`); %s with the plates' loads; %s with the plates' total split by "
               "`sta`.\n\n", lo[N_DSV], hi[N_DSV], lo[N_DSV + 2], hi[N_DSV + 2],
            lo[N_DSV + 1], hi[N_DSV + 1], lo[N_DSV + 3], hi[N_DSV + 3],
            lo[2] >= 0.75 && hi[2] <= 1.25 ? "yes" : "no",
            lo[N_DSV] >= 0.75 && hi[N_DSV] <= 1.25 ? "yes" : "no",
            lo[N_DSV + 2] >= 0.75 && hi[N_DSV + 2] <= 1.25 ? "yes" : "no");
    fprintf(f, "What a better HAT could do at most: a body whose whole-body load matched the "
               "plates exactly would cost what the column *plates' total, split by `sta`* shows "
               "(the split and the legs the model's), and that is outside +/-25 %% of the lab on "
               "%.0f of %.0f conditions. So no change to the HAT (or to anything else that only "
               "changes the whole-body load) meets the target; the rest is in the legs' own "
               "inverse dynamics on the model's rolling feet (the column *plates' loads, bottom "
               "up*).", lo[N_DSV + 4], hi[N_DSV + 4]);
    if (hi[N_DSV + 9] > 0 || hi[N_DSV + 8] > 0)
        fprintf(f, " Is the rest the model's contact rule (where its feet put the force)? With "
                   "each foot's measured force at the centre of pressure the lab's own ankle "
                   "moment implies (which makes the model's ankle moment the lab's, to the "
                   "foot's own mass and inertia) the legs cost %.2f-%.2f of the lab's work, "
                   "outside +/-25 %% on %.0f of %.0f conditions; at the plates' own CoP "
                   "(OpenSim) %.2f. So moving the model's CoP to the measured one %s. The swing leg, "
                   "which carries no ground load at all, already costs %.2f-%.2f of the lab's "
                   "swing work (the per-condition phase tables): the legs' own inverse dynamics "
                   "on the model's segment kinematics (the hip's path the chain builds, and "
                   "de Leva's segments) is where the rest is.", lo[N_DSV + 6], hi[N_DSV + 6],
                lo[N_DSV + 8], hi[N_DSV + 8], lo[N_DSV + 7],
                lo[N_DSV + 8] > 0 ? "does not bring the work within the target: the contact rule "
                                    "is not the cause"
                                  : "brings the work within the target: the contact rule is the "
                                    "cause",
                lo[N_DSV + 10], hi[N_DSV + 10]);
    if (isfinite(lo[N_DSV + 5]))
        fprintf(f, " The HAT's rotation is not the missing piece either: turned as OpenSim's "
                   "measured torso, the model's HAT (60 %% of the mass, its COM above the hip) "
                   "raises subject01's figure from %.2f to %.2f of the lab's.", hi[N_DSV + 5],
                lo[N_DSV + 5]);
    fprintf(f, "\n\n");
    if (isfinite(pelvis[0]))
        fprintf(f, "The body the model assumes against the measured one (OpenSim's subject01): "
                   "the hip path the model's chain builds from the measured angles differs from "
                   "the measured pelvis origin's (its IK; both less their means, the treadmill "
                   "drift removed) by %.1f cm RMS forward-back and %.1f cm vertically. That "
                   "pelvis origin accelerates %.2f m/s^2 RMS forward-back and %.2f m/s^2 "
                   "vertically over the right cycle (60 Hz, five-point second difference, so "
                   "with some noise), the whole-body COM (the plates' total) %.2f and %.2f; "
                   "OpenSim's own model, its pelvis and torso moving as measured, needs residual "
                   "forces of %.3f and %.3f BW RMS at the pelvis to match the plates. The model "
                   "carries the 60 %% HAT rigidly on one hip point, so its whole-body load "
                   "follows the hip's acceleration; the measured whole body's does not.\n\n",
                100 * pelvis[6], 100 * pelvis[7], pelvis[0], pelvis[1], pelvis[2], pelvis[3],
                pelvis[4], pelvis[5]);
    fprintf(f, "The tables under each condition below break this down: the whole-body load the "
               "model's kinematics need against the sum of the plates (before any split), the "
               "hip's jump where the chain's base passes to the leading foot, each rule's split "
               "against each foot's plate (with the model's load, and the rule's shares alone on "
               "the plates' total), the centre-of-pressure gap between the feet against "
               "OpenSim's per-foot plates, and each joint's work per phase against the lab's.\n\n");
    return 0;
}

/* ---- the swing leg's inverse dynamics (issue 18, fourth pass) ----------- */

/* Where the model's swing-leg work comes from: the swing leg (no ground
 * load) solved top down from its hip, with each candidate cause changed
 * alone. Variants: */
enum {
    SW_MODEL = 0, /* the model's own hip path (the stance chain) and segments: must give
                     back the model's swing work (a check of this code) */
    SW_STILL,     /* the hip unaccelerated: what the hip's acceleration adds at all */
    SW_MEASURED,  /* OpenSim: the measured hip joint centre's path */
    SW_TRANSV,    /* de Leva's "transverse" radii of gyration instead of "sagittal" */
    SW_LABSEG,    /* OpenSim: the scaled model's segment masses, COMs and inertias */
    SW_FD,        /* the angles' rates by central differences of the 101-point means
                     (stance chain included) instead of the Fourier series' derivatives */
    SW_LOWPASS,   /* the angles' harmonics low-passed at 6 Hz (zero-lag 4th-order Butterworth,
                     |H| = 1 / (1 + (f / 6 Hz)^4)), as OpenSim's ID filters its coordinates */
    SW_ALL,       /* all the lab's at once: measured hip path and segments (OpenSim only),
                     angles low-passed */
    SW_COUNT
};
static const char *const sw_label[SW_COUNT] = {
    "model (re-solved)", "hip unaccelerated", "measured hip path", "de Leva transverse radii",
    "lab's segments", "rates by central differences", "angles low-passed at 6 Hz",
    "all the lab's at once"};

/* OpenSim's ID low-pass on the coordinates (raw/walk_Setup_ID.xml) [Hz] */
#define LAB_LOWPASS_HZ 6.0

/* the 6 Hz low-pass (a zero-lag 4th-order Butterworth's magnitude) on a
 * series' harmonics, period T [s] */
static void lowpass_series(double *cf, double T)
{
    for (int h = 1; h <= GP_REN_ORDER; h++) {
        const double fr = h / T / LAB_LOWPASS_HZ, g = 1.0 / (1.0 + fr * fr * fr * fr);
        cf[2 * h - 1] *= g;
        cf[2 * h] *= g;
    }
}

typedef struct swing_ctx {
    const gp_ren_model *m;
    const double *x;
    gp_segment seg[3];      /* thigh, shank, foot of the swing leg */
    double fu, fn;          /* foot COM from the ankle, along the sole and up [m] */
    int hip;                /* 0 stance chain, 1 unaccelerated, 2 measured (c->hip_fit) */
    const condition *c;
    const double (*th)[100]; /* non-NULL: segment angles [rad] at 100 points (HAT, thigh,
                                shank, foot), differentiated by central differences */
} swing_ctx;

static gp_angle sw_angle(const swing_ctx *q, int j, double t_s)
{
    if (!q->th)
        return gp_ren_angle(q->m, q->x, (gp_ren_dof)j, t_s);
    const double T = q->m->in.period_s, u = t_s / T, h = 0.01;
    const double a = at_cycle(q->th[j], u - h), b = at_cycle(q->th[j], u),
                 e = at_cycle(q->th[j], u + h);
    /* at_cycle wraps the 100 points; the angles' one-cycle drift is < 1 deg */
    const gp_angle r = {b, (e - a) / (2 * h * T), (e - 2 * b + a) / (h * T * h * T)};
    return r;
}

static gp_point sw_offset(const gp_point *p0, const gp_angle *q, double a, double b)
{
    /* the point p0 + a e + b e', e = (sin th, -cos th), e' = (cos th, sin th) */
    const double s = sin(q->theta_rad), c = cos(q->theta_rad), w = q->omega_rad_s,
                 al = q->alpha_rad_s2;
    const double gx = a * c - b * s, gy = a * s + b * c, hx = a * s + b * c, hy = -a * c + b * s;
    gp_point r = *p0;
    r.pos_m.x += hx;
    r.pos_m.y += hy;
    r.vel_m_s.x += gx * w;
    r.vel_m_s.y += gy * w;
    r.acc_m_s2.x += gx * al - hx * w * w;
    r.acc_m_s2.y += gy * al - hy * w * w;
    return r;
}

/* leg k (0 right, 1 left) at u, its own cycle's fraction: the joint moments
 * on the thigh (hip), shank (knee), foot (ankle) [N m, CCW], the joint
 * rates [rad/s] (thigh - HAT, shank - thigh, foot - shank) and angles [rad] */
static void swing_at(const swing_ctx *q, int k, double u, double M[3], double rate[3],
                     double ang[3], gp_vec2 *hip_acc)
{
    const gp_ren_model *m = q->m;
    const double T = m->in.period_s;
    gp_angle sw[3], st[3];
    for (int j = 0; j < 3; j++) {
        sw[j] = sw_angle(q, 1 + j, u * T);
        st[j] = sw_angle(q, 1 + j, (u - 0.5) * T);
    }
    const gp_angle hat = sw_angle(q, 0, (u + 0.5 * k) * T);
    gp_point hip = {{0, 0}, {0, 0}, {0, 0}};
    if (q->hip == 0) {
        /* the model's chain in single support: the stance foot's rolling
         * sole, then its shank and thigh up to the hip */
        gp_vec2 dp, ddp;
        gp_ren_rolling(m, st[2].theta_rad - 0.5 * GP_PI, NULL, &dp, &ddp);
        const double w = st[2].omega_rad_s, al = st[2].alpha_rad_s2;
        const gp_point ankle = {{0, 0}, {dp.x * w, dp.y * w},
                                {ddp.x * w * w + dp.x * al, ddp.y * w * w + dp.y * al}};
        const gp_point knee = gp_point_on_segment(&ankle, &st[1], -m->shank.length_m);
        hip = gp_point_on_segment(&knee, &st[0], -m->thigh.length_m);
        hip.pos_m.x = hip.pos_m.y = 0;
    } else if (q->hip == 2) {
        const double ua = u + 0.5 * k, wc = 2.0 * GP_PI;
        for (int a = 0; a < 2; a++) {
            double acc = 0;
            for (int h = 1; h <= GP_REN_ORDER; h++) {
                const double kw = h * wc;
                acc -= kw * kw * (q->c->hip_fit[a][2 * h - 1] * cos(kw * ua) +
                                  q->c->hip_fit[a][2 * h] * sin(kw * ua));
            }
            acc /= T * T;
            if (a == 0)
                hip.acc_m_s2.x = acc;
            else
                hip.acc_m_s2.y = acc;
        }
    }
    if (hip_acc)
        *hip_acc = hip.acc_m_s2;
    const gp_point tcom = gp_point_on_segment(&hip, &sw[0], q->seg[0].com_m);
    const gp_point knee = gp_point_on_segment(&hip, &sw[0], m->thigh.length_m);
    const gp_point scom = gp_point_on_segment(&knee, &sw[1], q->seg[1].com_m);
    const gp_point ankle = gp_point_on_segment(&knee, &sw[1], m->shank.length_m);
    const gp_point fcom = sw_offset(&ankle, &sw[2], q->fu, q->fn);
    const gp_load none = {{0, 0}, 0, ankle.pos_m};
    const gp_load lf = gp_newton_euler_com(&q->seg[2], &ankle, &fcom, sw[2].alpha_rad_s2, &none);
    const gp_load da = {{-lf.force_N.x, -lf.force_N.y}, -lf.moment_Nm, ankle.pos_m};
    const gp_load ls = gp_newton_euler_com(&q->seg[1], &knee, &scom, sw[1].alpha_rad_s2, &da);
    const gp_load dk = {{-ls.force_N.x, -ls.force_N.y}, -ls.moment_Nm, knee.pos_m};
    const gp_load lt = gp_newton_euler_com(&q->seg[0], &hip, &tcom, sw[0].alpha_rad_s2, &dk);
    M[0] = lt.moment_Nm;
    M[1] = ls.moment_Nm;
    M[2] = lf.moment_Nm;
    rate[0] = sw[0].omega_rad_s - hat.omega_rad_s;
    rate[1] = sw[1].omega_rad_s - sw[0].omega_rad_s;
    rate[2] = sw[2].omega_rad_s - sw[1].omega_rad_s;
    ang[0] = sw[0].theta_rad - hat.theta_rad;
    ang[1] = sw[1].theta_rad - sw[0].theta_rad;
    ang[2] = sw[2].theta_rad - sw[1].theta_rad;
}

/* the lab's joint rate [rad/s] of side k at u of its own cycle: central
 * difference of its 101-point angle (the sign is irrelevant under |.|) */
static double lab_rate(const condition *c, int k, int j, double u)
{
    const double h = 0.01;
    return gp_deg_to_rad(at_cycle(c->ang[k][j], u + h) - at_cycle(c->ang[k][j], u - h)) /
           (2 * h * c->period);
}

/* the swing-leg figures of one condition: work [J] over both legs' swing
 * (each leg's own phase, the model's d), [variant][joint]; NAN where the
 * condition lacks the data */
typedef struct swing_diag {
    double w[SW_COUNT][3];
    double model_J[3];       /* the model's own trajectory's swing work (gp_ren_trajectory) */
    double lab[3];           /* the lab's: sum |M dtheta| at its 101 points */
    double lab_exact[3];     /* the lab's moment and rate at the model's samples, |M w| dt */
    double model_lab_rule[3];/* the model's moment and angle at 101 points, the lab's rule */
    double mlab_wmodel[3];   /* the lab's moment with the model's joint rates */
    double mmodel_wlab[3];   /* the model's moment with the lab's joint rates */
    double hip_acc_rms[2][2];/* over the swing: [0] the model's chain, [1] the measured hip,
                                x then y [m/s^2] */
    int has_measured, has_labseg;
} swing_diag;

static int swing_diagnose(const gp_ren_input *in, const condition *c, swing_diag *o)
{
    memset(o, 0, sizeof *o);
    for (int v = 0; v < SW_COUNT; v++)
        for (int j = 0; j < 3; j++)
            o->w[v][j] = NAN;
    double x[GP_REN_NX];
    in_model e;
    gp_ren_model m, mt;
    if (evaluate_measured(in, c->female, CHAIN_PLAIN, GP_REN_DS_STA, c, &e, x) != 0 ||
        model_for(in, c->female, CHAIN_PLAIN, GP_REN_DS_STA, &m) != 0)
        return -1;
    gp_ren_options ot = m.opt;
    ot.gyration_axis = GP_DELEVA_AXIS_TRANSVERSE;
    if (gp_ren_model_init(&mt, in, &ot, NULL) != GP_OK)
        return -1;
    double th[4][100];
    measured_angles(c, gp_deg_to_rad(e.offset_deg), th);
    const size_t n = m.opt.samples;
    const double T = m.in.period_s, dt = T / (double)n, d = m.ds;
    gp_ren_sample *s = calloc(n, sizeof *s);
    if (!s || gp_ren_trajectory(&m, x, s, n, NULL) != GP_OK) {
        free(s);
        return -1;
    }
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 2; k++)
            if (limb_phase(s[i].cycle - 0.5 * k, d) == PH_SWING)
                for (int j = 0; j < 3; j++)
                    o->model_J[j] += fabs(s[i].power_W[k][j]) * dt;
    free(s);
    o->has_measured = c->has_hip_path;
    o->has_labseg = c->has_lab_seg;
    {
        double lw[PH_COUNT][3];
        lab_work_phases(c, d, lw);
        for (int j = 0; j < 3; j++)
            o->lab[j] = lw[PH_SWING][j];
    }
    swing_ctx q[SW_COUNT];
    for (int v = 0; v < SW_COUNT; v++) {
        q[v] = (swing_ctx){&m, x, {m.thigh, m.shank, m.foot}, m.foot_com_u, m.foot_com_n, 0, c,
                           NULL};
    }
    q[SW_STILL].hip = 1;
    q[SW_MEASURED].hip = 2;
    q[SW_TRANSV].seg[0] = mt.thigh;
    q[SW_TRANSV].seg[1] = mt.shank;
    q[SW_TRANSV].seg[2] = mt.foot;
    for (int j = 0; j < 3 && c->has_lab_seg; j++)
        q[SW_LABSEG].seg[j] = c->lab_seg[j];
    if (c->has_lab_seg) {
        q[SW_LABSEG].fu = c->lab_foot_com[0];
        q[SW_LABSEG].fn = c->lab_foot_com[1];
    }
    q[SW_FD].th = (const double(*)[100])th;
    double xl[GP_REN_NX];
    memcpy(xl, x, sizeof xl);
    for (int j = 0; j < 4; j++)
        lowpass_series(xl + j * GP_REN_NCOEF, T);
    q[SW_LOWPASS].x = xl;
    q[SW_ALL] = q[SW_LABSEG];
    q[SW_ALL].x = xl;
    q[SW_ALL].hip = 2;
    size_t nsw = 0;
    for (int v = 0; v < SW_COUNT; v++) {
        if (((v == SW_MEASURED || v == SW_ALL) && !c->has_hip_path) ||
            ((v == SW_LABSEG || v == SW_ALL) && !c->has_lab_seg))
            continue;
        double w[3] = {0, 0, 0};
        for (size_t i = 0; i < n; i++)
            for (int k = 0; k < 2; k++) {
                const double u = (double)i / (double)n - 0.5 * k;
                const double uk = u - floor(u);
                if (limb_phase(uk, d) != PH_SWING)
                    continue;
                double M[3], r[3], a[3];
                gp_vec2 ha;
                swing_at(&q[v], k, uk, M, r, a, &ha);
                for (int j = 0; j < 3; j++) {
                    w[j] += fabs(M[j] * r[j]) * dt;
                    if (v != SW_MODEL)
                        continue;
                    const double ml = at_cycle(c->mom[k][j], uk) * c->mass,
                                 wl = lab_rate(c, k, j, uk);
                    o->lab_exact[j] += fabs(ml * wl) * dt;
                    o->mlab_wmodel[j] += fabs(ml * r[j]) * dt;
                    o->mmodel_wlab[j] += fabs(M[j] * wl) * dt;
                }
                if (v == SW_MODEL || v == SW_MEASURED) {
                    const int hv = v == SW_MODEL ? 0 : 1;
                    o->hip_acc_rms[hv][0] += ha.x * ha.x;
                    o->hip_acc_rms[hv][1] += ha.y * ha.y;
                    if (hv == 0)
                        nsw++;
                }
            }
        for (int j = 0; j < 3; j++)
            o->w[v][j] = w[j];
    }
    for (int hv = 0; hv < 2 && nsw > 0; hv++)
        for (int a = 0; a < 2; a++)
            o->hip_acc_rms[hv][a] = sqrt(o->hip_acc_rms[hv][a] / (double)nsw);
    /* the model's moment and angle at the lab's 101 points, by the lab's rule */
    for (int k = 0; k < 2; k++) {
        double Mp[3], rp[3], ap[3];
        swing_at(&q[SW_MODEL], k, 0.0, Mp, rp, ap, NULL);
        for (int i = 1; i <= 100; i++) {
            double M[3], r[3], a[3];
            swing_at(&q[SW_MODEL], k, i / 100.0, M, r, a, NULL);
            if (limb_phase((i - 0.5) / 100.0, d) == PH_SWING)
                for (int j = 0; j < 3; j++)
                    o->model_lab_rule[j] += fabs(0.5 * (M[j] + Mp[j]) * (a[j] - ap[j]));
            memcpy(Mp, M, sizeof M);
            memcpy(ap, a, sizeof a);
        }
    }
    return 0;
}

/* sum over the joints */
static double sum3(const double *w) { return w[0] + w[1] + w[2]; }

static void swing_cell(FILE *f, const double *w)
{
    if (isfinite(w[0]))
        fprintf(f, " %.1f (%.1f / %.1f) |", sum3(w), w[0], w[1]);
    else
        fprintf(f, " - |");
}

/* The swing leg's work (issue 18, fourth pass): which of the hip's path,
 * the segments, the angles' derivatives and the work measure makes it
 * exceed the lab's. Generated table and sentence. */
static int swing_md(FILE *f, const vd_json *conds, const char *dir, const char *opensim)
{
    char err[VD_ERR_LEN];
    fprintf(f, "### The swing leg's work: hip path, segments, derivatives or the measure? "
               "(issue 18, fourth pass)\n\n"
               "Each condition's measured cycle (fed as above, `sta`), and its swing leg (no "
               "ground load) solved top down from the hip, with one thing changed at a time: "
               "the hip unaccelerated (what the hip's acceleration adds at all); the measured "
               "hip joint centre's path (OpenSim: the pelvis origin from IK plus the scaled "
               "model's hip offset turned by the pelvic tilt, drift removed, 5th-order Fourier "
               "series; WBDS's files have no pelvis position); de Leva's \"transverse\" radii "
               "of gyration; the lab's own segments (OpenSim: raw/subject01.osim's femur, tibia "
               "and talus + calcaneus + toes masses, COMs and Izz, on the model's segment "
               "lengths); the angles' rates and accelerations by central differences of the "
               "101-point means instead of the Fourier series's derivatives. Then the work "
               "measure: the lab's moment with the model's joint rates, the model's moment with "
               "the lab's joint rates, the model's moment and angle summed by the lab's rule "
               "(sum of |M dtheta| over the 100 intervals), and the lab's own moment and rate "
               "integrated as the model's |P| is (200 samples). Swing work of both legs, each "
               "in its own swing (from 0.5 + d of its cycle) [J], total (hip / knee):\n\n"
               "| condition | lab | model |");
    for (int v = 0; v < SW_COUNT; v++)
        fprintf(f, " %s |", sw_label[v]);
    fprintf(f, " lab's moment, model's rates | model's moment, lab's rates | model, lab's rule "
               "| lab, model's rule | swing hip's acceleration, model / measured, RMS AP, "
               "vertical [m/s^2] |\n| --- | --- | --- |");
    for (int v = 0; v < SW_COUNT + 5; v++)
        fprintf(f, " --- |");
    fprintf(f, "\n");
    /* sums over the conditions: [0] excess (model - lab), [1] model - M_lab x w_model
     * (the moment's part), [2] the rate's part, [3..] model - variant */
    /* [3 + SW_COUNT]: model - the model summed by the lab's rule (the measure) */
    double sum[4 + SW_COUNT], sum_os[4 + SW_COUNT], check_worst = 0;
    memset(sum, 0, sizeof sum);
    memset(sum_os, 0, sizeof sum_os);
    const size_t nc = conds->count;
    int any_os = 0;
    for (size_t ci = 0; ci < nc + (opensim ? 1 : 0); ci++) {
        condition cd;
        if ((ci < nc ? load_condition(dir, &conds->items[ci], &cd, err)
                     : load_opensim(opensim, &cd, err)) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            return -1;
        }
        const gp_ren_input in = {cd.speed, cd.period, cd.ds_s, cd.mass, cd.height};
        swing_diag sd;
        if (swing_diagnose(&in, &cd, &sd) != 0)
            return -1;
        char name[64];
        if (ci < nc)
            snprintf(name, sizeof name, "%.*s", (int)(strstr(cd.file, "_gaitcycle") ?
                     (size_t)(strstr(cd.file, "_gaitcycle") - cd.file) : strlen(cd.file)), cd.file);
        else
            snprintf(name, sizeof name, "OpenSim subject01_walk");
        fprintf(f, "| %s |", name);
        swing_cell(f, sd.lab);
        swing_cell(f, sd.model_J);
        for (int v = 0; v < SW_COUNT; v++)
            swing_cell(f, sd.w[v]);
        swing_cell(f, sd.mlab_wmodel);
        swing_cell(f, sd.mmodel_wlab);
        swing_cell(f, sd.model_lab_rule);
        swing_cell(f, sd.lab_exact);
        if (sd.has_measured)
            fprintf(f, " %.2f, %.2f / %.2f, %.2f |\n", sd.hip_acc_rms[0][0], sd.hip_acc_rms[0][1],
                    sd.hip_acc_rms[1][0], sd.hip_acc_rms[1][1]);
        else
            fprintf(f, " %.2f, %.2f / - |\n", sd.hip_acc_rms[0][0], sd.hip_acc_rms[0][1]);
        const double dm = fabs(sum3(sd.w[SW_MODEL]) - sum3(sd.model_J)) / sum3(sd.model_J);
        if (dm > check_worst)
            check_worst = dm;
        double *acc = ci < nc ? sum : sum_os;
        const double wm = sum3(sd.w[SW_MODEL]);
        acc[0] += wm - sum3(sd.lab);
        acc[1] += wm - sum3(sd.mlab_wmodel);
        acc[2] += sum3(sd.mlab_wmodel) - sum3(sd.lab);
        for (int v = 0; v < SW_COUNT; v++)
            acc[3 + v] += isfinite(sd.w[v][0]) ? wm - sum3(sd.w[v]) : (double)NAN;
        acc[3 + SW_COUNT] += wm - sum3(sd.model_lab_rule);
        any_os |= ci >= nc;
    }
    {
        gp_ren_options od;
        gp_ren_options_default(&od);
        const gp_deleva_row *rt = gp_deleva_table(GP_DELEVA_THIGH, GP_DELEVA_MALE),
                            *rs = gp_deleva_table(GP_DELEVA_SHANK, GP_DELEVA_MALE),
                            *rf = gp_deleva_table(GP_DELEVA_FOOT, GP_DELEVA_MALE);
        fprintf(f, "\nThe radius of gyration the model uses for sagittal rotation is de Leva's "
                   "column %s (`gyration_axis`, the default). De Leva's male radii / segment "
                   "length, \"sagittal\" against \"transverse\": thigh %.3f / %.3f, shank %.3f / "
                   "%.3f, foot %.3f / %.3f; the column *de Leva transverse radii* is the "
                   "sensitivity.\n", od.gyration_axis == GP_DELEVA_AXIS_SAGITTAL ? "\"sagittal\""
                                                                             : "\"transverse\"",
                rt->gyration[GP_DELEVA_AXIS_SAGITTAL], rt->gyration[GP_DELEVA_AXIS_TRANSVERSE],
                rs->gyration[GP_DELEVA_AXIS_SAGITTAL], rs->gyration[GP_DELEVA_AXIS_TRANSVERSE],
                rf->gyration[GP_DELEVA_AXIS_SAGITTAL], rf->gyration[GP_DELEVA_AXIS_TRANSVERSE]);
    }
    fprintf(f, "\nThe re-solved swing leg gives back the model's own swing work within %.1e "
               "(relative, worst condition), so the top-down solution is the model's.\n\n",
            check_worst);
    /* the sentence: each factor's share of the excess */
    const double ex = sum[0];
    fprintf(f, "Which factor accounts for how much (WBDS, summed over the %zu conditions): the "
               "model's swing legs cost %.1f J more than the lab's. Split by the work's two "
               "factors, the moment accounts for %.1f J (%.0f %%: the lab's moment with the "
               "model's joint rates is that much closer to the lab) and the joint rates for "
               "%.1f J (%.0f %%); the work measure (the model summed by the lab's rule at 101 "
               "points) for %.1f J (%.0f %%). Changed one at a time, the model's swing work "
               "falls by %.1f J (%.0f %% of the excess) with the hip unaccelerated, %.1f J "
               "(%.0f %%) with de Leva's transverse radii, %.1f J (%.0f %%) with the rates by "
               "central differences and %.1f J (%.0f %%) with the angles low-passed at 6 Hz.",
            nc, ex, sum[1], 100 * sum[1] / ex, sum[2], 100 * sum[2] / ex, sum[3 + SW_COUNT],
            100 * sum[3 + SW_COUNT] / ex, sum[3 + SW_STILL], 100 * sum[3 + SW_STILL] / ex,
            sum[3 + SW_TRANSV], 100 * sum[3 + SW_TRANSV] / ex, sum[3 + SW_FD],
            100 * sum[3 + SW_FD] / ex, sum[3 + SW_LOWPASS], 100 * sum[3 + SW_LOWPASS] / ex);
    double best = 0; /* the largest share of the excess one candidate takes, WBDS or OpenSim */
    for (int v = SW_STILL; v < SW_COUNT; v++)
        if (isfinite(sum[3 + v]) && sum[3 + v] / ex > best)
            best = sum[3 + v] / ex;
    if (any_os) {
        const double eo = sum_os[0];
        fprintf(f, " On OpenSim's subject01 the excess is %.1f J, the moment's part %.1f J "
                   "(%.0f %%), the rates' %.1f J (%.0f %%), the measure's %.1f J; the model's "
                   "swing work falls by %.1f J (%.0f %%) with the measured hip path, %.1f J "
                   "(%.0f %%) with the hip unaccelerated, %.1f J (%.0f %%) with the lab's "
                   "segments, %.1f J with the transverse radii, %.1f J (%.0f %%) with central "
                   "differences, %.1f J (%.0f %%) low-passed, and %.1f J (%.0f %%) with all of "
                   "the lab's at once (its hip path, segments and low-pass).",
                eo, sum_os[1], 100 * sum_os[1] / eo, sum_os[2], 100 * sum_os[2] / eo,
                sum_os[3 + SW_COUNT], sum_os[3 + SW_MEASURED], 100 * sum_os[3 + SW_MEASURED] / eo,
                sum_os[3 + SW_STILL], 100 * sum_os[3 + SW_STILL] / eo,
                sum_os[3 + SW_LABSEG], 100 * sum_os[3 + SW_LABSEG] / eo, sum_os[3 + SW_TRANSV],
                sum_os[3 + SW_FD], 100 * sum_os[3 + SW_FD] / eo, sum_os[3 + SW_LOWPASS],
                100 * sum_os[3 + SW_LOWPASS] / eo, sum_os[3 + SW_ALL], 100 * sum_os[3 + SW_ALL] / eo);
        for (int v = SW_STILL; v < SW_COUNT; v++)
            if (isfinite(sum_os[3 + v]) && sum_os[3 + v] / eo > best)
                best = sum_os[3 + v] / eo;
    }
    if (fabs(sum[1]) > 0.5 * fabs(ex) && best < 0.5)
        fprintf(f, " So the gap is in the swing leg's joint moments, not in its joint rates or in "
                   "how the work is summed; and no one of the candidates (the hip's path, the "
                   "segment parameters, how the angles are differentiated or filtered) accounts "
                   "for most of it (the largest takes %.0f %% of its excess). No mend of the "
                   "model follows from these runs.", 100 * best);
    else if (best >= 0.5)
        fprintf(f, " One candidate accounts for most of the excess (%.0f %%).", 100 * best);
    fprintf(f, "\n\n");
    return 0;
}

/* ---- the swing leg by the lab's own route (issue 18, fifth pass) -------- */

/* OpenSim's subject01 only: the swing leg's moments computed the way
 * OpenSim's ID does (the scaled model's geometry, the coordinates low-passed
 * near 6 Hz and then differentiated), on the 60 Hz frames, on the 101-point
 * cycle, and on the Ren pipeline's own kinematics, so that each step from the
 * lab's moments to the model's can be seen on its own. Rows: */
enum {
    RT_LAB = 0,  /* OpenSim's ID (the 101-point files' moments) */
    RT_FRAMES,   /* (a) the lab's route on the 60 Hz frames */
    RT_CYCLE,    /* (b) the same on the 101-point cycle (periodic, the same filter) */
    RT_FOURIER,  /* (b') the 101-point cycle as 5th-order Fourier series low-passed at 6 Hz */
    RT_REN_KIN,  /* (c) the Ren pipeline's kinematics (SW_ALL's angles and hip path) */
    RT_REN_RIGID,/* (d1) its own mechanics on them: rigid segments of OpenSim's lengths, the
                    angles at OpenSim's rotations (the constant offset removed) */
    RT_REN_LEN,  /* (d2) the same on the model's segment lengths */
    RT_REN_ID,   /* (d) the Ren pipeline's own inverse dynamics (SW_ALL): (d2) with the
                    angles' constant offset */
    RT_COUNT
};
static const char *const rt_label[RT_COUNT] = {
    "lab: OpenSim's ID",
    "(a) lab's route on the 60 Hz frames",
    "(b) the same on the 101-point cycle",
    "(b') the 101-point cycle as 5th-order Fourier series, low-passed at 6 Hz",
    "(c) the Ren pipeline's kinematics through the lab's route",
    "(d1) the Ren pipeline's mechanics on them: rigid segments of OpenSim's lengths, angles "
    "at OpenSim's rotations",
    "(d2) the same on the model's segment lengths",
    "(d) the Ren pipeline's own inverse dynamics (`all the lab's at once`)"};

/* the knee's tibia origin in the femur frame [m] at knee_angle ka [rad]
 * (OpenSim's SimmSplines taken as linear between their knots, as
 * validate_id's case C does) */
static double knee_offset(const condition *c, int a, double ka)
{
    const double *x = c->knee_kx[a], *y = c->knee_ky[a];
    const size_t n = c->knee_n[a];
    double v = y[n - 1];
    if (ka <= x[0])
        v = y[0];
    else
        for (size_t k = 1; k < n; k++)
            if (ka <= x[k]) {
                v = y[k - 1] + (y[k] - y[k - 1]) * (ka - x[k - 1]) / (x[k] - x[k - 1]);
                break;
            }
    return c->knee_scale[a] * v;
}

/* a point at local (lx, ly) [m] of a body (x forward, y up at angle 0) whose
 * origin moves as p0 and whose rotation about z (OpenSim's convention, =
 * gp_body's theta for the body's -y axis) is q */
static gp_point body_point(const gp_point *p0, const gp_angle *q, double lx, double ly)
{
    return sw_offset(p0, q, -ly, lx);
}

/* One leg's swing moments by the lab's route: the scaled model's femur,
 * tibia and foot (talus + calcaneus + toes) with their COMs where the .osim
 * puts them, the tibia's origin sliding in the femur frame as the knee angle
 * moves it, Newton-Euler from the unloaded foot up (gp_body.h). hip: the hip
 * centre's kinematics; fem, tib, tal: the bodies' rotations about z [rad]
 * (hip_flexion + pelvis_tilt, + knee_angle, + ankle_angle). Q: OpenSim's
 * generalized forces [N m]: hip_flexion (flexor +), knee_angle (extensor +;
 * the moment plus the knee force's work along the tibia's slide),
 * ankle_angle (dorsiflexor +). slide = 0 freezes the tibia's origin where
 * it is at full extension (a pin knee: the Ren model's mechanics). */
static void lab_leg_id(const condition *c, int slide, const gp_point *hip, const gp_angle *fem,
                       const gp_angle *tib, const gp_angle *tal, double Q[3])
{
    const gp_segment *sg = c->lab_seg;
    const double ka = tib->theta_rad - fem->theta_rad, kw = tib->omega_rad_s - fem->omega_rad_s,
                 kal = tib->alpha_rad_s2 - fem->alpha_rad_s2;
    /* the slide s(ka) and its first two derivatives in ka, by central
     * differences over +/-0.1 rad of the linear-knot spline (a smooth stand-in
     * for OpenSim's cubic one) */
    const double h = 0.1;
    double s[2], s1[2], s2[2];
    for (int a = 0; a < 2; a++) {
        const double kq = slide ? ka : 0.0;
        const double sm = knee_offset(c, a, kq - h), s0 = knee_offset(c, a, kq),
                     sp = knee_offset(c, a, kq + h);
        s[a] = s0;
        s1[a] = slide ? (sp - sm) / (2 * h) : 0.0;
        s2[a] = slide ? (sp - 2 * s0 + sm) / (h * h) : 0.0;
    }
    gp_point knee = body_point(hip, fem, s[0], s[1]);
    {
        const double cf = cos(fem->theta_rad), sf = sin(fem->theta_rad), w = fem->omega_rad_s;
        const double ld[2] = {s1[0] * kw, s1[1] * kw};
        const double ldd[2] = {s2[0] * kw * kw + s1[0] * kal, s2[1] * kw * kw + s1[1] * kal};
        const double vx = cf * ld[0] - sf * ld[1], vy = sf * ld[0] + cf * ld[1];
        knee.vel_m_s.x += vx;
        knee.vel_m_s.y += vy;
        knee.acc_m_s2.x += cf * ldd[0] - sf * ldd[1] - 2 * w * vy;
        knee.acc_m_s2.y += sf * ldd[0] + cf * ldd[1] + 2 * w * vx;
    }
    const gp_point tcom = body_point(hip, fem, c->lab_com[0][0], c->lab_com[0][1]);
    const gp_point scom = body_point(&knee, tib, c->lab_com[1][0], c->lab_com[1][1]);
    const gp_point ankle = body_point(&knee, tib, c->lab_ankle[0], c->lab_ankle[1]);
    const gp_point fcom = body_point(&ankle, tal, c->lab_foot_com[0], c->lab_foot_com[1]);
    const gp_load none = {{0, 0}, 0, ankle.pos_m};
    const gp_load lf = gp_newton_euler_com(&sg[2], &ankle, &fcom, tal->alpha_rad_s2, &none);
    const gp_load da = {{-lf.force_N.x, -lf.force_N.y}, -lf.moment_Nm, ankle.pos_m};
    const gp_load ls = gp_newton_euler_com(&sg[1], &knee, &scom, tib->alpha_rad_s2, &da);
    const gp_load dk = {{-ls.force_N.x, -ls.force_N.y}, -ls.moment_Nm, knee.pos_m};
    const gp_load lt = gp_newton_euler_com(&sg[0], hip, &tcom, fem->alpha_rad_s2, &dk);
    const double cf = cos(fem->theta_rad), sf = sin(fem->theta_rad);
    Q[0] = lt.moment_Nm;
    Q[1] = ls.moment_Nm + ls.force_N.x * (cf * s1[0] - sf * s1[1]) +
           ls.force_N.y * (sf * s1[0] + cf * s1[1]);
    Q[2] = lf.moment_Nm;
}

/* the coordinates the route needs, OpenSim's names and signs: pelvis_tx,
 * pelvis_ty [m], pelvis_tilt, hip_flexion, knee_angle, ankle_angle [rad] */
enum { LQ_TX = 0, LQ_TY, LQ_TILT, LQ_HIP, LQ_KNEE, LQ_ANKLE, LQ_COUNT };

/* the route from the coordinates (value, rate, acceleration of each) */
static void lab_leg_from_q(const condition *c, const gp_angle q[LQ_COUNT], double Q[3])
{
    const gp_point pel = {{q[LQ_TX].theta_rad, q[LQ_TY].theta_rad},
                          {q[LQ_TX].omega_rad_s, q[LQ_TY].omega_rad_s},
                          {q[LQ_TX].alpha_rad_s2, q[LQ_TY].alpha_rad_s2}};
    const gp_point hip = body_point(&pel, &q[LQ_TILT], c->hjc_m[0], c->hjc_m[1]);
    gp_angle b[3];
    b[0] = q[LQ_TILT];
    for (int j = 0; j < 3; j++) {
        const gp_angle *p = j == 0 ? &q[LQ_TILT] : &b[j - 1];
        b[j].theta_rad = p->theta_rad + q[LQ_HIP + j].theta_rad;
        b[j].omega_rad_s = p->omega_rad_s + q[LQ_HIP + j].omega_rad_s;
        b[j].alpha_rad_s2 = p->alpha_rad_s2 + q[LQ_HIP + j].alpha_rad_s2;
    }
    lab_leg_id(c, 1, &hip, &b[0], &b[1], &b[2], Q);
}

/* Savitzky-Golay as validate_id's case C chooses it (gp_savgol.h): cubic,
 * the half window from Schafer's rule f_c / (f_s / 2) ~ (N + 1) / (3.2 M -
 * 4.6) with f_c at OpenSim's 6 Hz, for a sampling interval dt [s] */
static gp_savgol_spec lab_savgol(double dt)
{
    const unsigned order = 3;
    const gp_savgol_spec sg = {gp_savgol_half_window_for_cutoff(order, 1.0 / dt, LAB_LOWPASS_HZ),
                               order};
    return sg;
}

/* value, first and second derivative of x[0..n) by sg (gp_savgol_filter) */
static int savgol3(const gp_savgol_spec *sg, double dt, const double *x, size_t n, double *v,
                   double *d1, double *d2)
{
    return gp_savgol_filter(sg, 0, dt, x, n, v) != GP_OK ||
                   gp_savgol_filter(sg, 1, dt, x, n, d1) != GP_OK ||
                   gp_savgol_filter(sg, 2, dt, x, n, d2) != GP_OK
               ? -1
               : 0;
}

/* a 5th-order Fourier series cf (fit_one's layout) over a period T [s] at
 * fraction u: value, rate, acceleration */
static gp_angle series_at(const double *cf, double u, double T)
{
    gp_angle r = {cf[0], 0, 0};
    const double wc = 2.0 * GP_PI;
    for (int h = 1; h <= GP_REN_ORDER; h++) {
        const double kw = h * wc, co = cos(kw * u), si = sin(kw * u);
        const double a = cf[2 * h - 1], b = cf[2 * h];
        r.theta_rad += a * co + b * si;
        r.omega_rad_s += kw * (-a * si + b * co) / T;
        r.alpha_rad_s2 -= kw * kw * (a * co + b * si) / (T * T);
    }
    return r;
}

/* the fifth pass's figures, [row][side 0 right, 1 left][joint] */
typedef struct route_diag {
    double w[RT_COUNT][2][3];    /* swing work, the lab's rule with the lab's angles [J] */
    double late_hip[RT_COUNT][2];/* mean hip flexor moment over 80-84 % of the cycle [N m] */
    double rmse[RT_COUNT][2][3]; /* against OpenSim's ID over the swing, 101 points [N m] */
    double rmse_frames[2][3];    /* (a) against OpenSim's ID over the swing, 60 Hz frames */
    double rigid_rms_Nm;         /* the route with the knee's slide frozen against (d1) on the
                                    same kinematics, RMS over the swing points and joints [N m] */
    double own_J;                /* (d) by the model's own |P| over 200 samples [J] */
    double ren_offset_deg;       /* (c): the constant the Ren angles carry against OpenSim's */
    double len_m[2][2];          /* thigh, shank length [m]: [0] OpenSim's, [1] the model's */
    size_t swing_frames[2];
    gp_savgol_spec sg_frames, sg_cycle;
} route_diag;

/* the frames' column into out[0..n) */
static int frame_col(const vd_table *t, const char *name, double *out, char *err)
{
    return vd_table_numeric(t, name, out, err, VD_ERR_LEN);
}

/* the moments of every row at the 101 points of each side's cycle:
 * M[row][side][joint][i], OpenSim's signs [N m] */
typedef double route_moments[RT_COUNT][2][3][NPTS];

static int route_diagnose(const char *opensim, const gp_ren_input *in, const condition *c,
                          route_diag *o)
{
    memset(o, 0, sizeof *o);
    if (!c->has_lab_seg || !c->has_hip_path || !c->has_tilt)
        return -1;
    char err[VD_ERR_LEN] = "", path[1024];
    route_moments *M = calloc(1, sizeof *M);
    double *buf = NULL;
    vd_table t;
    int rc = -1;
    memset(&t, 0, sizeof t);
    if (!M)
        return -1;
    /* each side's cycle times (the files' time_s) */
    double tcyc[2][NPTS];
    static const char *const file[2] = {"gaitcycle_right_101pts.csv", "gaitcycle_left_101pts.csv"};
    for (int k = 0; k < 2; k++) {
        vd_table g;
        snprintf(path, sizeof path, "%s/%s", opensim, file[k]);
        if (vd_table_read(path, &g, err, VD_ERR_LEN) != 0)
            goto fail;
        const int bad = g.nrows != NPTS || vd_table_numeric(&g, "time_s", tcyc[k], err, VD_ERR_LEN);
        vd_table_free(&g);
        if (bad)
            goto fail;
    }
    /* the Ren pipeline's `all the lab's at once` (SW_ALL) for (c) and (d) */
    double x[GP_REN_NX], xl[GP_REN_NX];
    in_model e;
    gp_ren_model m;
    if (evaluate_measured(in, c->female, CHAIN_PLAIN, GP_REN_DS_STA, c, &e, x) != 0 ||
        model_for(in, c->female, CHAIN_PLAIN, GP_REN_DS_STA, &m) != 0)
        goto fail;
    const double T = m.in.period_s, d = m.ds;
    memcpy(xl, x, sizeof xl);
    for (int j = 0; j < 4; j++)
        lowpass_series(xl + j * GP_REN_NCOEF, T);
    const swing_ctx qa = {&m, xl, {c->lab_seg[0], c->lab_seg[1], c->lab_seg[2]},
                          c->lab_foot_com[0], c->lab_foot_com[1], 2, c, NULL};
    /* the Ren thigh against OpenSim's femur: hip flexion less the tilt's change
     * about its mean less the fitted offset, i.e. the femur's rotation plus
     * the mean anterior tilt less the offset (see measured_angles) */
    double tmean = 0;
    for (int i = 0; i < 100; i++)
        tmean += c->tilt[i] / 100.0;
    const double coff = gp_deg_to_rad(tmean - e.offset_deg);
    o->ren_offset_deg = deg(coff);
    /* (d1), (d2): the same mechanics with the offset taken out of the three
     * leg segments' means, on OpenSim's lengths (hip to the tibia's origin at
     * full extension, the tibia's origin to the ankle) or the model's */
    double xo[GP_REN_NX];
    memcpy(xo, xl, sizeof xo);
    for (int j = 1; j < 4; j++)
        xo[j * GP_REN_NCOEF] -= coff;
    gp_ren_model mo = m;
    mo.thigh.length_m = hypot(knee_offset(c, 0, 0.0), knee_offset(c, 1, 0.0));
    mo.shank.length_m = hypot(c->lab_ankle[0], c->lab_ankle[1]);
    o->len_m[0][0] = mo.thigh.length_m;
    o->len_m[0][1] = mo.shank.length_m;
    o->len_m[1][0] = m.thigh.length_m;
    o->len_m[1][1] = m.shank.length_m;
    swing_ctx qr = qa;
    qr.m = &mo;
    qr.x = xo;
    swing_ctx ql = qa;
    ql.x = xo;

    /* ---- the lab's ID at the 101 points (native signs) ---- */
    static const double lab_sign[3] = {-1.0, 1.0, -1.0}; /* clinical -> OpenSim's */
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 3; j++)
            for (int i = 0; i < NPTS; i++)
                (*M)[RT_LAB][k][j][i] = lab_sign[j] * c->mom[k][j][i] * c->mass;

    /* ---- (a) the 60 Hz frames ---- */
    snprintf(path, sizeof path, "%s/frames_ik_id_60Hz.csv", opensim);
    if (vd_table_read(path, &t, err, VD_ERR_LEN) != 0)
        goto fail;
    const size_t n = t.nrows;
    buf = malloc(sizeof(double) * n * (1 + 2 * LQ_COUNT + 2 * 3));
    if (!buf || n < 40)
        goto fail;
    /* raw[(size_t)(k * LQ_COUNT + q) * n + f], idm[(size_t)(k * 3 + j) * n + f] (OpenSim's ID) */
    double *tm = buf, *raw = buf + n, *idm = raw + 2 * LQ_COUNT * n;
    static const char *const side_c[2] = {"r", "l"};
    static const char *const jq[3] = {"hip_flexion", "knee_angle", "ankle_angle"};
    if (frame_col(&t, "time_s", tm, err))
        goto fail;
    for (int k = 0; k < 2; k++) {
        char nm[64];
        if (frame_col(&t, "pelvis_tx_m", raw + (size_t)(k * LQ_COUNT + LQ_TX) * n, err) ||
            frame_col(&t, "pelvis_ty_m", raw + (size_t)(k * LQ_COUNT + LQ_TY) * n, err) ||
            frame_col(&t, "pelvis_tilt_deg", raw + (size_t)(k * LQ_COUNT + LQ_TILT) * n, err))
            goto fail;
        for (int j = 0; j < 3; j++) {
            snprintf(nm, sizeof nm, "%s_%s_deg", jq[j], side_c[k]);
            if (frame_col(&t, nm, raw + (size_t)(k * LQ_COUNT + LQ_HIP + j) * n, err))
                goto fail;
            snprintf(nm, sizeof nm, "%s_%s_moment_Nm", jq[j], side_c[k]);
            if (frame_col(&t, nm, idm + (size_t)(k * 3 + j) * n, err))
                goto fail;
        }
        for (int q = LQ_TILT; q < LQ_COUNT; q++)
            for (size_t f = 0; f < n; f++)
                raw[(size_t)(k * LQ_COUNT + q) * n + f] = gp_deg_to_rad(raw[(size_t)(k * LQ_COUNT + q) * n + f]);
    }
    const double dt = (tm[n - 1] - tm[0]) / (double)(n - 1);
    o->sg_frames = lab_savgol(dt);
    /* fq[((k * LQ_COUNT + q) * 3 + deriv) * n + f] */
    double *fqs = malloc(sizeof(double) * n * 2 * LQ_COUNT * 3);
    if (!fqs)
        goto fail;
    for (int kq = 0; kq < 2 * LQ_COUNT; kq++)
        if (savgol3(&o->sg_frames, dt, raw + (size_t)kq * n, n, fqs + (size_t)(kq * 3) * n, fqs + (size_t)(kq * 3 + 1) * n,
                    fqs + (size_t)(kq * 3 + 2) * n) != 0) {
            free(fqs);
            goto fail;
        }
    double *qm = malloc(sizeof(double) * n * 2 * 3); /* (a)'s moments at the frames */
    if (!qm) {
        free(fqs);
        goto fail;
    }
    for (int k = 0; k < 2; k++)
        for (size_t f = 0; f < n; f++) {
            gp_angle q[LQ_COUNT];
            for (int a = 0; a < LQ_COUNT; a++) {
                const double *b = fqs + (size_t)((k * LQ_COUNT + a) * 3) * n;
                q[a] = (gp_angle){b[f], b[n + f], b[2 * n + f]};
            }
            double Q[3];
            lab_leg_from_q(c, q, Q);
            for (int j = 0; j < 3; j++)
                qm[(size_t)(k * 3 + j) * n + f] = Q[j];
        }
    free(fqs);
    for (int k = 0; k < 2; k++) {
        const double t0 = tcyc[k][0], t1 = tcyc[k][NPTS - 1];
        double se[3] = {0, 0, 0};
        size_t ns = 0;
        for (size_t f = 0; f < n; f++) {
            if (tm[f] < t0 || tm[f] > t1 ||
                limb_phase((tm[f] - t0) / (t1 - t0), d) != PH_SWING)
                continue;
            for (int j = 0; j < 3; j++) {
                const double dv = qm[(size_t)(k * 3 + j) * n + f] - idm[(size_t)(k * 3 + j) * n + f];
                se[j] += dv * dv;
            }
            ns++;
        }
        o->swing_frames[k] = ns;
        for (int j = 0; j < 3; j++)
            o->rmse_frames[k][j] = ns ? sqrt(se[j] / (double)ns) : (double)NAN;
        /* to the 101 points, as the files were made (linear interpolation) */
        for (int i = 0; i < NPTS; i++) {
            double wf;
            const size_t f = interval_at(tm, n, tcyc[k][i], &wf);
            for (int j = 0; j < 3; j++) {
                const double *y = qm + (size_t)(k * 3 + j) * n;
                (*M)[RT_FRAMES][k][j][i] = y[f] + wf * (y[f + 1] - y[f]);
            }
        }
    }
    free(qm);

    /* ---- (b), (b') the 101-point cycle: the files' angles, the pelvis at
     * the files' times ---- */
    for (int k = 0; k < 2; k++) {
        double cyc[LQ_COUNT][NPTS];
        for (int i = 0; i < NPTS; i++) {
            double wf;
            const size_t f = interval_at(tm, n, tcyc[k][i], &wf);
            for (int a = 0; a < 3; a++) {
                const double *y = raw + (size_t)(k * LQ_COUNT + a) * n;
                cyc[a][i] = y[f] + wf * (y[f + 1] - y[f]);
            }
            /* the files' clinical angles -> OpenSim's (knee_angle = -flexion) */
            cyc[LQ_HIP][i] = gp_deg_to_rad(c->ang[k][0][i]);
            cyc[LQ_KNEE][i] = -gp_deg_to_rad(c->ang[k][1][i]);
            cyc[LQ_ANKLE][i] = gp_deg_to_rad(c->ang[k][2][i]);
        }
        const double Tk = tcyc[k][NPTS - 1] - tcyc[k][0], dtc = Tk / 100.0;
        /* (b): three periods laid end to end (each shifted by the cycle's
         * drift, so the series is continuous), the same Savitzky-Golay at the
         * cycle's rate, the middle period kept */
        o->sg_cycle = lab_savgol(dtc);
        gp_angle qb[LQ_COUNT][NPTS];
        for (int a = 0; a < LQ_COUNT; a++) {
            double ext[300], v[300], d1[300], d2[300];
            const double drift = cyc[a][100] - cyc[a][0];
            for (int i = 0; i < 300; i++)
                ext[i] = cyc[a][i % 100] + drift * (double)(i / 100 - 1);
            if (savgol3(&o->sg_cycle, dtc, ext, 300, v, d1, d2) != 0)
                goto fail;
            for (int i = 0; i < NPTS; i++)
                qb[a][i] = (gp_angle){v[100 + i], d1[100 + i], d2[100 + i]};
        }
        /* (b'): each coordinate's 5th-order series of its 100 points (its
         * drift taken out linearly and put back), low-passed at 6 Hz */
        double cf[LQ_COUNT][GP_REN_NCOEF], dr[LQ_COUNT];
        for (int a = 0; a < LQ_COUNT; a++) {
            double y[100];
            dr[a] = cyc[a][100] - cyc[a][0];
            for (int i = 0; i < 100; i++)
                y[i] = cyc[a][i] - dr[a] * i / 100.0;
            fit_one(y, cf[a]);
            lowpass_series(cf[a], Tk);
        }
        for (int i = 0; i < NPTS; i++) {
            gp_angle q[LQ_COUNT], qf[LQ_COUNT];
            for (int a = 0; a < LQ_COUNT; a++) {
                q[a] = qb[a][i];
                qf[a] = series_at(cf[a], i / 100.0, Tk);
                qf[a].theta_rad += dr[a] * i / 100.0;
                qf[a].omega_rad_s += dr[a] / Tk;
            }
            double Q[3], Qf[3];
            lab_leg_from_q(c, q, Q);
            lab_leg_from_q(c, qf, Qf);
            for (int j = 0; j < 3; j++) {
                (*M)[RT_CYCLE][k][j][i] = Q[j];
                (*M)[RT_FOURIER][k][j][i] = Qf[j];
            }
        }
    }

    double rig_se = 0;
    size_t rig_n = 0;
    /* ---- (c) the Ren kinematics through the lab's route, (d) the Ren ID:
     * both legs from the right side's angles (the model is symmetric), the
     * hip on the measured hip path (c->hip_fit) half a cycle later for the
     * left leg, as swing_at does ---- */
    for (int k = 0; k < 2; k++)
        for (int i = 0; i < NPTS; i++) {
            const double u = i / 100.0, ua = u + 0.5 * k;
            gp_angle b[3];
            for (int j = 0; j < 3; j++) {
                b[j] = gp_ren_angle(&m, xl, (gp_ren_dof)(1 + j), u * T);
                b[j].theta_rad -= coff + (j == 2 ? 0.5 * GP_PI : 0.0);
            }
            const gp_angle hx = series_at(c->hip_fit[0], ua, T), hy = series_at(c->hip_fit[1], ua, T);
            const gp_point hip = {{hx.theta_rad, hy.theta_rad},
                                  {hx.omega_rad_s, hy.omega_rad_s},
                                  {hx.alpha_rad_s2, hy.alpha_rad_s2}};
            double Q[3], Qr[3], Md[3], Mr[3], Ml[3], r[3], a[3];
            lab_leg_id(c, 1, &hip, &b[0], &b[1], &b[2], Q);
            lab_leg_id(c, 0, &hip, &b[0], &b[1], &b[2], Qr);
            swing_at(&qa, k, u, Md, r, a, NULL);
            swing_at(&qr, k, u, Mr, r, a, NULL);
            swing_at(&ql, k, u, Ml, r, a, NULL);
            for (int j = 0; j < 3; j++) {
                (*M)[RT_REN_KIN][k][j][i] = Q[j];
                (*M)[RT_REN_RIGID][k][j][i] = Mr[j];
                (*M)[RT_REN_LEN][k][j][i] = Ml[j];
                (*M)[RT_REN_ID][k][j][i] = Md[j];
                if (limb_phase(u, d) == PH_SWING) {
                    rig_se += (Qr[j] - Mr[j]) * (Qr[j] - Mr[j]);
                    rig_n++;
                }
            }
        }
    o->rigid_rms_Nm = rig_n ? sqrt(rig_se / (double)rig_n) : (double)NAN;
    /* (d) by the model's own measure (as the pass-4 column) */
    {
        const size_t ns = m.opt.samples;
        const double dts = T / (double)ns;
        for (size_t i = 0; i < ns; i++)
            for (int k = 0; k < 2; k++) {
                const double uu = (double)i / (double)ns - 0.5 * k, uk = uu - floor(uu);
                if (limb_phase(uk, d) != PH_SWING)
                    continue;
                double Md[3], r[3], a[3];
                swing_at(&qa, k, uk, Md, r, a, NULL);
                for (int j = 0; j < 3; j++)
                    o->own_J += fabs(Md[j] * r[j]) * dts;
            }
    }

    /* ---- the figures: work by the lab's rule with the lab's angles, the
     * late-swing hip moment, RMSE against the lab over the swing ---- */
    for (int r = 0; r < RT_COUNT; r++)
        for (int k = 0; k < 2; k++) {
            double lh = 0;
            for (int i = 80; i <= 84; i++)
                lh += (*M)[r][k][0][i] / 5.0;
            o->late_hip[r][k] = lh;
            for (int j = 0; j < 3; j++) {
                const double *y = (*M)[r][k][j], *l = (*M)[RT_LAB][k][j];
                double w = 0, se = 0;
                size_t np = 0;
                for (int i = 0; i < NPTS - 1; i++)
                    if (limb_phase((i + 0.5) / 100.0, d) == PH_SWING)
                        w += fabs(0.5 * (y[i] + y[i + 1]) *
                                  gp_deg_to_rad(c->ang[k][j][i + 1] - c->ang[k][j][i]));
                for (int i = 0; i < NPTS; i++)
                    if (limb_phase(i / 100.0, d) == PH_SWING) {
                        se += (y[i] - l[i]) * (y[i] - l[i]);
                        np++;
                    }
                o->w[r][k][j] = w;
                o->rmse[r][k][j] = np ? sqrt(se / (double)np) : (double)NAN;
            }
        }
    rc = 0;
fail:
    if (rc != 0)
        fprintf(stderr, "validate_ren: fifth pass: %s\n", err[0] ? err : "failed");
    free(M);
    free(buf);
    vd_table_free(&t);
    return rc;
}

static double route_sum(const double w[2][3]) { return sum3(w[0]) + sum3(w[1]); }

/* The fifth pass's table and sentence (OpenSim's subject01 only). */
static int route_md(FILE *f, const char *opensim)
{
    char err[VD_ERR_LEN];
    condition cd;
    if (load_opensim(opensim, &cd, err) != 0) {
        fprintf(stderr, "validate_ren: %s\n", err);
        return -1;
    }
    const gp_ren_input in = {cd.speed, cd.period, cd.ds_s, cd.mass, cd.height};
    route_diag o;
    if (route_diagnose(opensim, &in, &cd, &o) != 0)
        return -1;
    fprintf(f, "### The swing leg by the lab's own route: which step departs from OpenSim's ID? "
               "(issue 18, fifth pass)\n\n"
               "OpenSim's subject01 only, each leg in its own swing (from 0.5 + d of its cycle, "
               "as above). The swing leg's moments are computed as OpenSim's ID does, with the "
               "project's body layer (gp_body.h, Newton-Euler from the unloaded foot up): the "
               "scaled model's segments as raw/subject01.osim gives them (femur, tibia, talus + "
               "calcaneus + toes: masses, Izz and the COMs where the .osim puts them, off the "
               "segment's axis where it does), the hip centre at its place in the pelvis frame "
               "(pelvis_tx, pelvis_ty, pelvis_tilt), the ankle at its place in the tibia frame, "
               "and the knee as the .osim's CustomJoint: the tibia's origin slides in the "
               "femur frame as knee_angle moves it (its two SimmSplines, taken as linear "
               "between the knots as validate-id's case C does, their slope and curvature by "
               "central differences over +/-0.1 rad), and the knee's generalized force "
               "includes the knee force's work along that slide. The coordinates are smoothed "
               "and differentiated by a cubic Savitzky-Golay filter of %zu samples at 60 Hz "
               "(gp_savgol.h; validate-id's choice, its cut-off near OpenSim's 6 Hz by "
               "Schafer's rule; OpenSim itself low-passes at 6 Hz and differentiates splines). "
               "Rows, one step at a time: (a) the 60 Hz frames (`frames_ik_id_60Hz.csv`), the "
               "moments then interpolated to the 101 points; (b) the same coordinates "
               "resampled to the 101-point cycle (the files' angles, the pelvis at the files' "
               "times), three periods end to end and the same filter at the cycle's rate (%zu "
               "samples); (b') the 101-point cycle as 5th-order Fourier series low-passed at "
               "6 Hz (the Ren pipeline's representation, each side's own angles); (c) the Ren "
               "pipeline's own kinematics in the fourth pass's *all the lab's at once*: its "
               "segment angles (the right side's, for both legs: the model is symmetric) less "
               "the constant %.1f deg they carry against OpenSim's segment rotations, and its "
               "hip on the measured hip path; (d) the Ren pipeline's own inverse dynamics on "
               "them (rigid segments of the model's lengths, the knee a pin on the thigh's "
               "axis, the COMs on the axes). Work [J] is the lab's rule (sum of |M dtheta| "
               "over the 101-point intervals) with each row's moment and the lab's joint "
               "angles, so rows differ by their moments alone; total (hip / knee), both legs. "
               "Hip moment: OpenSim's sign (flexor +), mean over 80-84 %% of the cycle. RMSE "
               "against OpenSim's ID over the swing at the 101 points [N m]:\n\n",
            2 * o.sg_frames.half_window + 1, 2 * o.sg_cycle.half_window + 1, o.ren_offset_deg);
    fprintf(f, "| step | swing work, both legs [J] | right | left | hip moment at 80-84 %%, "
               "right / left [N m] | RMSE hip / knee / ankle, right [N m] | left [N m] |\n"
               "| --- | --- | --- | --- | --- | --- | --- |\n");
    for (int r = 0; r < RT_COUNT; r++) {
        double both[3];
        for (int j = 0; j < 3; j++)
            both[j] = o.w[r][0][j] + o.w[r][1][j];
        fprintf(f, "| %s |", rt_label[r]);
        swing_cell(f, both);
        swing_cell(f, o.w[r][0]);
        swing_cell(f, o.w[r][1]);
        fprintf(f, " %.1f / %.1f |", o.late_hip[r][0], o.late_hip[r][1]);
        if (r == RT_LAB)
            fprintf(f, " - | - |\n");
        else
            fprintf(f, " %.1f / %.1f / %.1f | %.1f / %.1f / %.1f |\n", o.rmse[r][0][0],
                    o.rmse[r][0][1], o.rmse[r][0][2], o.rmse[r][1][0], o.rmse[r][1][1],
                    o.rmse[r][1][2]);
    }
    const double wl = route_sum(o.w[RT_LAB]);
    double step[RT_COUNT];
    int big = RT_FRAMES;
    for (int r = RT_FRAMES; r < RT_COUNT; r++) {
        step[r] = route_sum(o.w[r]) - route_sum(o.w[r - 1]);
        if (fabs(step[r]) > fabs(step[big]))
            big = r;
    }
    const double ex = route_sum(o.w[RT_REN_ID]) - wl;
    fprintf(f, "\nAt the 60 Hz frames themselves, route (a) is %.1f / %.1f / %.1f N m RMS from "
               "OpenSim's swing moments (hip / knee / ankle, right; %zu frames) and %.1f / %.1f / "
               "%.1f N m (left; %zu frames): the lab's route reproduces the lab's swing moments "
               "(the route carries no ground load, so only the swing is compared; validate-id's "
               "case C, the same mechanics with the ground's load, is within 3.5-4.9 %% of each "
               "moment's range over whole cycles). The same route with the knee's slide frozen "
               "gives back the Ren pipeline's mechanics (d1) on the same kinematics to %.2f N m "
               "RMS (two codings of one rigid leg; what is left is the COMs' and the knee's "
               "sub-centimetre offsets from the segments' axes), so (c) to (d1) is the knee's "
               "slide alone. Segment lengths, thigh / shank [m]: OpenSim's %.3f / %.3f (hip to "
               "the tibia's origin at full extension; the tibia's origin to the ankle), the "
               "model's %.3f / %.3f. Row (d) by the model's own measure (|P| over 200 samples, "
               "the fourth pass's column) is %.1f J.\n\n",
            o.rmse_frames[0][0], o.rmse_frames[0][1], o.rmse_frames[0][2], o.swing_frames[0],
            o.rmse_frames[1][0], o.rmse_frames[1][1], o.rmse_frames[1][2], o.swing_frames[1],
            o.rigid_rms_Nm, o.len_m[0][0], o.len_m[0][1], o.len_m[1][0], o.len_m[1][1], o.own_J);
    fprintf(f, "Step by step (the lab's rule throughout), the swing work goes from the lab's "
               "%.1f J to %.1f J in the Ren pipeline's own inverse dynamics, %+.1f J: %+.1f J "
               "from OpenSim's ID to the lab's route on its frames (a), %+.1f J from resampling "
               "to 101 points (b), %+.1f J from the 5th-order low-passed series (b'), %+.1f J "
               "from the rest of the Ren pipeline's kinematics (c: the right leg's angles for "
               "both legs and the measured hip path's series), %+.1f J from its pin knee (d1), "
               "%+.1f J from its segment lengths (d2) and %+.1f J from the %.1f deg its angles "
               "carry (d). The kinematics' steps (b' and c) come to %+.1f J, the mechanics' (d1 "
               "to d) to %+.1f J; the largest single step, %s, carries %.0f %% of the %.1f J. Late in the swing (80-84 %% of "
               "the cycle) the hip's flexor moment rises from the lab's %.1f / %.1f N m (right / "
               "left) through %.1f / %.1f (a) and %.1f / %.1f (c) to %.1f / %.1f (d).\n\n",
            wl, route_sum(o.w[RT_REN_ID]), ex, step[RT_FRAMES], step[RT_CYCLE], step[RT_FOURIER],
            step[RT_REN_KIN], step[RT_REN_RIGID], step[RT_REN_LEN], step[RT_REN_ID],
            o.ren_offset_deg, step[RT_FOURIER] + step[RT_REN_KIN],
            step[RT_REN_RIGID] + step[RT_REN_LEN] + step[RT_REN_ID], rt_label[big],
            100 * step[big] / ex, ex,
            o.late_hip[RT_LAB][0], o.late_hip[RT_LAB][1], o.late_hip[RT_FRAMES][0],
            o.late_hip[RT_FRAMES][1], o.late_hip[RT_REN_KIN][0], o.late_hip[RT_REN_KIN][1],
            o.late_hip[RT_REN_ID][0], o.late_hip[RT_REN_ID][1]);
    return 0;
}

/* ---- the starts map (issue 18): how the families appear as starts grow -- */

/* One case solved from n starts (the rule of the default options): the
 * lowest energy among the first 8, 64 and all n starts (the start points are
 * drawn in order from the seeded generator, so the first k of n starts are
 * the k-start run), and every family with the first start that found it. */
static int starts_map_case(FILE *f, const char *name, const gp_ren_input *in, int female,
                           size_t n, unsigned evals)
{
    gp_ren_model m;
    gp_solve_result r;
    fprintf(stderr, "validate_ren: starts map, %s, %zu starts\n", name, n);
    if (solve_case(in, female, 0, n, evals, &m, &r) != 0)
        return -1;
    fprintf(f, "### %s\n\n", name);
    static const size_t ks[3] = {8, 64, 256};
    fprintf(f, "| starts | feasible | lowest energy [J] | its swing knee peak [deg] |\n"
               "| --- | --- | --- | --- |\n");
    for (int q = 0; q < 3; q++) {
        const size_t k = ks[q] < r.n_starts ? ks[q] : r.n_starts;
        size_t feas = 0, best = SIZE_MAX;
        for (size_t i = 0; i < k; i++)
            if (r.starts[i].feasible) {
                feas++;
                if (best == SIZE_MAX || r.starts[i].energy_J < r.starts[best].energy_J)
                    best = i;
            }
        if (best == SIZE_MAX)
            fprintf(f, "| %zu | 0 | - | - |\n", k);
        else
            fprintf(f, "| %zu | %zu | %.1f | %.1f |\n", k, feas, r.starts[best].energy_J,
                    deg(r.families[r.starts[best].family].swing_knee_peak_rad));
        if (k == r.n_starts)
            break;
    }
    fprintf(f, "\nFamilies of all %zu starts:\n\n", r.n_starts);
    fprintf(f, "| family | members | first found at start | lowest energy [J] | highest [J] | "
               "swing knee peak [deg] | stance knee min [deg] | ankle min [deg] | trunk range "
               "[deg] |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (size_t i = 0; i < r.n_families; i++) {
        const gp_solve_family *F = &r.families[i];
        size_t first = SIZE_MAX;
        for (size_t s = 0; s < r.n_starts && first == SIZE_MAX; s++)
            if (r.starts[s].family == i)
                first = s;
        fprintf(f, "| %zu | %zu | %zu | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |\n", i + 1,
                F->members, first, F->energy_min_J, F->energy_max_J,
                deg(F->swing_knee_peak_rad), deg(F->stance_knee_min_rad), deg(F->ankle_min_rad),
                deg(F->trunk_range_rad));
    }
    fprintf(f, "\n");
    fflush(f);
    gp_solve_result_free(&r);
    return 0;
}

static int starts_map(const char *out, const char *dir, const char *opensim, size_t n,
                      size_t n_measured, unsigned evals)
{
    FILE *f = fopen(out, "w");
    if (!f) {
        perror(out);
        return 1;
    }
    gp_ren_options ro;
    gp_ren_options_default(&ro);
    fprintf(f, "# The Ren (2007) predictor: families as the starts grow\n\n"
               "Generated by `make validate-ren-starts` (tests/validation_ren/validate_ren.c, "
               "`--starts-map`); do not edit. %zu starts for the paper's case and %zu for each "
               "measured condition, at a few seconds per start, so it is not part of `make "
               "validate-ren`. Default model options (double-support rule `%s`), multistart seed "
               "1, at most %u evaluations per optimiser run, starts from upright standing with a0 "
               "within +/-0.15 rad.\n\n", n, n_measured,
            gp_ren_ds_rule_name((gp_ren_ds_rule)ro.ds_rule), evals);
    const gp_ren_input paper = {1.5, 1.0, 0.18, 101.7, 1.78};
    if (starts_map_case(f, "The paper's case (1.5 m/s, 1.0 s, 0.18 s, 101.7 kg, 1.78 m)", &paper,
                        0, n, evals) != 0)
        return 1;
    char err[VD_ERR_LEN];
    vd_json meta;
    if (read_meta(dir, &meta) != 0)
        return 1;
    const vd_json *conds = vd_json_get(&meta, "conditions");
    static const char *const wanted[3] = {"WBDS01_treadmill_T02", "WBDS01_treadmill_T05",
                                          "WBDS11_treadmill_T05"};
    for (size_t ci = 0; conds && ci < conds->count; ci++) {
        condition cd;
        if (load_condition(dir, &conds->items[ci], &cd, err) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            return 1;
        }
        int want = 0;
        for (int w = 0; w < 3; w++)
            want |= strncmp(cd.file, wanted[w], strlen(wanted[w])) == 0;
        if (!want)
            continue;
        const gp_ren_input in = {cd.speed, cd.period, cd.ds_s, cd.mass, cd.height};
        if (starts_map_case(f, cd.file, &in, cd.female, n_measured, evals) != 0)
            return 1;
    }
    vd_json_free(&meta);
    if (opensim) {
        condition cd;
        if (load_opensim(opensim, &cd, err) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            return 1;
        }
        const gp_ren_input in = {cd.speed, cd.period, cd.ds_s, cd.mass, cd.height};
        if (starts_map_case(f, "OpenSim subject01_walk", &in, 0, n_measured, evals) != 0)
            return 1;
    }
    fclose(f);
    return 0;
}

/* --check-tilt (issue 18), per condition, cmocka-style lines, 0 when all hold:
 *  "tilt":   the pelvis's measured tilt is read (101 finite values whose
 *            swing over the cycle is 1-15 deg, a pelvis's);
 *  "before": with it the model (default options) charges the measured
 *            walking less than with the tilt held constant, as before;
 *  "base":   the chain's base passing midway through double support (option
 *            ds_base midway) charges it less again (`sta`, plain chain);
 *  "trunk":  (OpenSim only) the torso's measured pitch is read (101 finite
 *            values swinging 1-15 deg over the cycle). */
/** The range [lo, hi] of a measured angle series [deg]; 1 if it is there
 *  (has) and every sample is finite. */
static int swing_deg(int has, const double x[NPTS], double *lo, double *hi)
{
    *lo = HUGE_VAL;
    *hi = -HUGE_VAL;
    int finite = has;
    for (int i = 0; i < NPTS && finite; i++) {
        finite = isfinite(x[i]);
        *lo = x[i] < *lo ? x[i] : *lo;
        *hi = x[i] > *hi ? x[i] : *hi;
    }
    return finite;
}

/* ds_diag.labcop_* alone for a measured condition (plain chain, `linear`,
 * as the report's "plates' loads" column): the check's lighter path */
static int labcop_only(const gp_ren_input *in, const condition *c, ds_diag *out)
{
    memset(out, 0, sizeof *out);
    double x[GP_REN_NX];
    gp_ren_model m;
    if (evaluate_measured(in, c->female, CHAIN_PLAIN, GP_REN_DS_LINEAR, c, &out->e, x) != 0 ||
        model_for(in, c->female, CHAIN_PLAIN, GP_REN_DS_LINEAR, &m) != 0)
        return -1;
    const size_t n = m.opt.samples;
    const double bw = c->mass * GP_GRAVITY_M_S2;
    gp_ren_sample *s = calloc(n, sizeof *s);
    double *g = malloc(sizeof(double) * n * 4);
    int rc = -1;
    if (s && g && gp_ren_trajectory(&m, x, s, n, NULL) == GP_OK) {
        for (size_t i = 0; i < n; i++)
            for (int k = 0; k < 2; k++) {
                g[(size_t)(2 * k) * n + i] = meas_load(c, k, 1, s[i].cycle) * bw;
                g[(size_t)(2 * k + 1) * n + i] = meas_load(c, k, 0, s[i].cycle) * bw;
            }
        labcop_variants(&m, c, x, s, g, n, out);
        rc = 0;
    }
    free(s);
    free(g);
    return rc;
}

static int check_tilt(const char *dir, const char *opensim)
{
    char err[VD_ERR_LEN];
    vd_json meta;
    if (read_meta(dir, &meta) != 0)
        return 1;
    const vd_json *conds = vd_json_get(&meta, "conditions");
    const size_t nc = conds && conds->type == VD_JSON_ARRAY ? conds->count : 0;
    size_t run = 0, failed = 0;
    char names[32][300];
    for (size_t ci = 0; ci < nc + (opensim ? 1 : 0); ci++) {
        condition c;
        const int rc = ci < nc ? load_condition(dir, &conds->items[ci], &c, err)
                               : load_opensim(opensim, &c, err);
        if (rc != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            vd_json_free(&meta);
            return 1;
        }
        const gp_ren_input in = {c.speed, c.period, c.ds_s, c.mass, c.height};
        double lo, hi, tlo, thi;
        const int finite = swing_deg(c.has_tilt, c.tilt, &lo, &hi);
        /* OpenSim's trial records the torso (pelvis_tilt + lumbar_extension):
         * it must be read, 101 finite values with a trunk's swing (1-15 deg) */
        const int tfin = swing_deg(c.has_trunk, c.trunk, &tlo, &thi);
        condition c0 = c;
        c0.has_tilt = 0;
        in_model now, mid, before;
        const int ev = evaluate_measured(&in, c.female, CHAIN_PLAIN, GP_REN_DS_STA, &c, &now, NULL) == 0 &&
                       evaluate_measured(&in, c.female, CHAIN_MIDWAY, GP_REN_DS_STA, &c, &mid, NULL) == 0 &&
                       evaluate_measured(&in, c.female, CHAIN_PLAIN, GP_REN_DS_STA, &c0, &before, NULL) == 0;
        /* the lab's CoP (issue 18): the one its ankle moment implies must give
         * the model the lab's ankle moment back, to the foot's own weight and
         * inertia (about 1 kg x g x 0.1 m lever: 2 N m RMS allowed); OpenSim's
         * plates' CoP, placed by the heel and toe markers, must progress from
         * the heel half of the foot to the toe half over stance */
        ds_diag lc;
        const int lok = labcop_only(&in, &c, &lc) == 0;
        /* issue 18, fourth pass: the swing leg re-solved top down from the
         * model's own hip path and segments must give back the model's swing
         * work (the same mechanics, so to rounding: 1e-3 relative allowed;
         * a sign or lever slip moves it by tens of per cent); on OpenSim the
         * measured hip path must be read and finite with a walking pelvis's
         * acceleration (0.2-10 m/s^2 RMS fore-aft over the swing), and the
         * scaled model's body masses must sum to the subject's mass (72.6 kg)
         * within 1 % */
        swing_diag sd;
        const int sok = swing_diagnose(&in, &c, &sd) == 0;
        const double sdev = sok ? fabs(sum3(sd.w[SW_MODEL]) - sum3(sd.model_J)) / sum3(sd.model_J)
                                : (double)NAN;
        /* issue 18, fifth pass (OpenSim only): the lab's route on the 60 Hz
         * frames must reproduce OpenSim's own swing moments, hip and knee
         * within 5 N m RMS on each side (validate-id's case C, the same
         * mechanics with the ground's load, is at 3.5-4.9 % of each moment's
         * range over whole cycles, about 4-6 N m at the hip; a lost hip
         * offset, COM or sign moves the swing moments by 10 N m or more);
         * frozen at the knee, the route must give back the Ren pipeline's rigid
         * mechanics on the same kinematics within 0.5 N m RMS (the same rigid
         * leg coded twice; only sub-centimetre COM offsets differ, 0.16 N m);
         * and the table must be finite, its row (d) by the model's measure the
         * fourth pass's `all the lab's at once` to 1e-6 */
        route_diag rd;
        const int rok = ci >= nc && sok && route_diagnose(opensim, &in, &c, &rd) == 0;
        double rworst = NAN;
        int rfin = rok;
        if (rok) {
            rworst = 0;
            for (int k = 0; k < 2; k++)
                for (int j = 0; j < 2; j++)
                    rworst = fmax(rworst, rd.rmse_frames[k][j]);
            for (int r = 0; r < RT_COUNT; r++)
                for (int k = 0; k < 2; k++) {
                    rfin = rfin && isfinite(rd.late_hip[r][k]);
                    for (int j = 0; j < 3; j++)
                        rfin = rfin && isfinite(rd.w[r][k][j]) && rd.w[r][k][j] > 0 &&
                               (r == RT_LAB || isfinite(rd.rmse[r][k][j]));
                }
            for (int k = 0; k < 2; k++)
                for (int j = 0; j < 3; j++)
                    rfin = rfin && isfinite(rd.rmse_frames[k][j]);
        }
        const double all_J = sok ? sum3(sd.w[SW_ALL]) : (double)NAN;
        const struct {
            const char *name;
            int ok;
            double a, b;
        } t[12] = {
            {"tilt", finite && hi - lo >= 1.0 && hi - lo <= 15.0, lo, hi},
            {"before", ev && now.energy_J < before.energy_J, now.energy_J, before.energy_J},
            {"base", ev && mid.energy_J < now.energy_J, mid.energy_J, now.energy_J},
            {"cop-ankle", lok && lc.labcop_ankle_rms_Nm <= 2.0 && isfinite(lc.labcop_J[0]),
             lc.labcop_ankle_rms_Nm, lc.labcop_J[0]},
            {"trunk", tfin && thi - tlo >= 1.0 && thi - tlo <= 15.0, tlo, thi},
            {"cop-plates", lok && c.has_foot_markers && isfinite(lc.labcop_J[1]) &&
                               lc.cop_frac_lab[0] < 0.5 && lc.cop_frac_lab[1] > 0.5,
             lc.cop_frac_lab[0], lc.cop_frac_lab[1]},
            {"swing-resolve", sok && sdev <= 1e-3, sok ? sum3(sd.w[SW_MODEL]) : (double)NAN,
             sok ? sum3(sd.model_J) : (double)NAN},
            {"hip-path", sok && c.has_hip_path && isfinite(sum3(sd.w[SW_MEASURED])) &&
                             sd.hip_acc_rms[1][0] >= 0.2 && sd.hip_acc_rms[1][0] <= 10.0 &&
                             isfinite(sd.hip_acc_rms[1][1]),
             sok ? sd.hip_acc_rms[1][0] : (double)NAN, sok ? sd.hip_acc_rms[1][1] : (double)NAN},
            {"lab-mass", c.has_lab_seg && fabs(c.lab_mass_kg - c.mass) <= 0.01 * c.mass &&
                             c.lab_seg[0].mass_kg > 0 && c.lab_seg[1].mass_kg > 0 &&
                             c.lab_seg[2].mass_kg > 0,
             c.lab_mass_kg, c.mass},
            {"route-frames", rok && isfinite(rworst) && rworst <= 5.0 &&
                                 rd.swing_frames[0] >= 15 && rd.swing_frames[1] >= 15,
             rworst, rok ? (double)rd.swing_frames[0] : (double)NAN},
            {"route-rigid", rok && rd.rigid_rms_Nm <= 0.5, rok ? rd.rigid_rms_Nm : (double)NAN,
             0.5},
            {"route-table", rfin && fabs(rd.own_J - all_J) <= 1e-6 * all_J,
             rok ? rd.own_J : (double)NAN, all_J},
        };
        /* the trunk, plates' CoP, hip path and lab's masses only where measured */
        const int wb[5] = {0, 1, 2, 3, 6}, os[12] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
        const int nt = ci < nc ? 5 : 12;
        for (int kk = 0; kk < nt; kk++) {
            const int k = ci < nc ? wb[kk] : os[kk];
            printf("[ RUN      ] %s %s\n", t[k].name, c.file);
            if (t[k].ok) {
                printf("[       OK ] %s %s (%.1f, %.1f)\n", t[k].name, c.file, t[k].a, t[k].b);
            } else {
                printf("[  FAILED  ] %s %s (%.1f, %.1f)\n", t[k].name, c.file, t[k].a, t[k].b);
                if (failed < 32)
                    snprintf(names[failed], sizeof names[failed], "%s %s", t[k].name, c.file);
                failed++;
            }
            run++;
        }
    }
    vd_json_free(&meta);
    if (run == 0 || failed) {
        printf("[  FAILED  ] %zu test(s), listed below:\n", run == 0 ? (size_t)1 : failed);
        for (size_t i = 0; i < failed && i < 32; i++)
            printf("[  FAILED  ] %s\n", names[i]);
        return 1;
    }
    printf("[  PASSED  ] %zu test(s).\n", run);
    return 0;
}

int main(int argc, char **argv)
{
    const char *dir = NULL, *out = NULL, *csv = "docs/ren-paper-case.csv", *winter = NULL,
               *opensim = NULL;
    size_t starts = 4, paper_starts = 8;
    unsigned evals = 1200;
    const char *starts_map_out = NULL;
    int check = 0;
    const char *swing_out = NULL; /* --swing FILE: only the swing leg's section */
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--data"))
            dir = argv[i + 1];
        else if (!strcmp(argv[i], "--out"))
            out = argv[i + 1];
        else if (!strcmp(argv[i], "--opensim"))
            opensim = argv[i + 1];
        else if (!strcmp(argv[i], "--winter"))
            winter = argv[i + 1];
        else if (!strcmp(argv[i], "--csv"))
            csv = argv[i + 1];
        else if (!strcmp(argv[i], "--starts"))
            starts = (size_t)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--paper-starts"))
            paper_starts = (size_t)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--evals"))
            evals = (unsigned)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--starts-map"))
            starts_map_out = argv[i + 1];
        else if (!strcmp(argv[i], "--check-tilt"))
            check = !strcmp(argv[i + 1], "1");
        else if (!strcmp(argv[i], "--swing"))
            swing_out = argv[i + 1];
    }
    if (dir && check)
        return check_tilt(dir, opensim);
    if (!dir || (!out && !starts_map_out && !swing_out)) {
        fprintf(stderr, "usage: validate_ren --data DIR --out FILE.md [--csv FILE] [--opensim DIR] [--winter MARKERS.csv] "
                        "[--starts N] "
                        "[--paper-starts N] [--evals N]\n");
        return 2;
    }
    if (starts_map_out)
        return starts_map(starts_map_out, dir, opensim, paper_starts, starts, evals);
    char err[VD_ERR_LEN];
    vd_json meta;
    if (read_meta(dir, &meta) != 0)
        return 1;
    const vd_json *conds = vd_json_get(&meta, "conditions");
    if (!conds || conds->type != VD_JSON_ARRAY) {
        fprintf(stderr, "validate_ren: meta.json has no conditions\n");
        return 1;
    }
    if (swing_out) {
        FILE *fs = fopen(swing_out, "w");
        const int rs = fs ? (swing_md(fs, conds, dir, opensim) != 0 ||
                             (opensim && route_md(fs, opensim) != 0))
                          : -1;
        if (fs)
            fclose(fs);
        vd_json_free(&meta);
        return rs != 0;
    }
    FILE *f = fopen(out, "w");
    if (!f) {
        perror(out);
        return 1;
    }
    fprintf(f, "# Validation of the Ren (2007) predictor\n\n");
    fprintf(f, "Generated by `make validate-ren` (tests/validation_ren/validate_ren.c); do not edit. "
               "Model and decisions: [ren.md](ren.md). Default model and solver options; multistart "
               "seed 1, at most %u evaluations per optimiser run (a start makes several: ren.md).\n\n", evals);

    /* ---- the paper's case ---- */
    const gp_ren_input paper = {1.5, 1.0, 0.18, 101.7, 1.78};
    gp_ren_model m;
    gp_solve_result r;
    opt_table ot;
    memset(&ot, 0, sizeof ot);
    if (measured_summary_md(f, conds, dir, opensim) != 0 || swing_md(f, conds, dir, opensim) != 0 ||
        (opensim && route_md(f, opensim) != 0))
        return 1;
    if (paper_starts == 0)
        goto measured; /* --paper-starts 0: no paper's case */
    fprintf(stderr, "validate_ren: paper case, %zu starts\n", paper_starts);
    if (solve_case(&paper, 0, 0, paper_starts, evals, &m, &r) != 0)
        return 1;
    fprintf(f, "## The paper's case\n\n");
    fprintf(f, "Inputs: 1.5 m/s, period 1.0 s, double stance 0.18 s, 101.7 kg, 1.78 m (male); "
               "stride %.2f m, %.2f of stature. ", paper.speed_m_s * paper.period_s,
            paper.speed_m_s * paper.period_s / paper.height_m);
    fprintf(f, 
               "Ren et al. report four families: 510.50 J (stiff knee), 419.39 J (inadequate stance "
               "knee extension), 383.17 J (excessive plantar flexion), 285.22 J (normal-looking, "
               "the lowest). Found here (double-support rule `%s`, %zu starts from upright "
               "standing, a0 within +/-0.15 rad):\n\n",
            gp_ren_ds_rule_name((gp_ren_ds_rule)m.opt.ds_rule), paper_starts);
    families_md(f, &r);
    if (r.best != SIZE_MAX) {
        const gp_solve_start *b = &r.starts[r.best];
        fprintf(f, "Chosen (lowest-energy feasible): %.1f J smoothed, %.1f J exact. Its cycle "
                   "(trunk, hip, knee, ankle angles, GRFs and joint moments of both sides) is in "
                   "`%s`.\n\n", b->energy_J, b->energy_exact_J, csv);
        gp_ren_sample *s = calloc(m.opt.samples, sizeof *s);
        FILE *c = s ? fopen(csv, "w") : NULL;
        if (c) {
            gp_ren_trajectory(&m, b->x, s, m.opt.samples, NULL);
            fprintf(c, "cycle_pct,trunk_lean_deg,hip_flexion_r_deg,knee_flexion_r_deg,ankle_dorsiflexion_r_deg,"
                       "hip_flexion_l_deg,knee_flexion_l_deg,ankle_dorsiflexion_l_deg,"
                       "grf_x_r_BW,grf_y_r_BW,grf_x_l_BW,grf_y_l_BW,"
                       "hip_extensor_r_Nm,knee_extensor_r_Nm,ankle_plantarflexor_r_Nm,"
                       "hip_extensor_l_Nm,knee_extensor_l_Nm,ankle_plantarflexor_l_Nm\n");
            const double M = paper.body_mass_kg;
            for (size_t i = 0; i < m.opt.samples; i++) {
                const gp_ren_sample *q = &s[i];
                fprintf(c, "%.2f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f\n",
                        100 * q->cycle, deg(q->trunk_lean_rad), deg(q->hip_flexion_rad[0]),
                        deg(q->knee_flexion_rad[0]), deg(q->ankle_dorsiflexion_rad[0]),
                        deg(q->hip_flexion_rad[1]), deg(q->knee_flexion_rad[1]),
                        deg(q->ankle_dorsiflexion_rad[1]), gp_force_to_bw(q->grf_x_N[0], M),
                        gp_force_to_bw(q->grf_y_N[0], M), gp_force_to_bw(q->grf_x_N[1], M),
                        gp_force_to_bw(q->grf_y_N[1], M), q->hip_extensor_Nm[0], q->knee_extensor_Nm[0],
                        q->ankle_plantarflexor_Nm[0], q->hip_extensor_Nm[1], q->knee_extensor_Nm[1],
                        q->ankle_plantarflexor_Nm[1]);
            }
            fclose(c);
        }
        free(s);
    } else {
        fprintf(f, "No feasible solution within the budget.\n\n");
    }
    gp_solve_result_free(&r);

    /* the same starts with the blended double support (an option, off by
     * default; docs/ren.md says why) */
    fprintf(stderr, "validate_ren: paper case with ds_blend, %zu starts\n", paper_starts);
    if (solve_case(&paper, 0, 1, paper_starts, evals, &m, &r) != 0)
        return 1;
    fprintf(f, "### The paper's case with blended double support (`ds_blend`)\n\n"
               "The same %zu starts and budget:\n\n", paper_starts);
    families_md(f, &r);
    if (r.best != SIZE_MAX) {
        gp_ren_sample *s = calloc(m.opt.samples, sizeof *s);
        if (s && gp_ren_trajectory(&m, r.starts[r.best].x, s, m.opt.samples, NULL) == GP_OK) {
            double lo = HUGE_VAL, hi = -HUGE_VAL;
            for (size_t i = 0; i < m.opt.samples; i++) {
                const double fy = gp_force_to_bw(s[i].grf_y_N[0] + s[i].grf_y_N[1], paper.body_mass_kg);
                lo = fy < lo ? fy : lo;
                hi = fy > hi ? fy : hi;
            }
            fprintf(f, "Lowest-energy solution: %.1f J; its total vertical GRF ranges %.2f-%.2f BW "
                       "over the cycle.\n\n", r.starts[r.best].energy_J, lo, hi);
        }
        free(s);
    }
    gp_solve_result_free(&r);

    if (sensitivity_md(f, &paper, paper_starts, evals) != 0)
        return 1;

    /* ---- measured walking ---- */
measured:
    fprintf(f, "## Fukuchi 2018 WBDS, treadmill, per-condition mean cycles\n\n");
    fprintf(f, "Ren inputs per condition: speed = treadmill speed, period = stride time from "
               "cadence (meta.json), stature and mass (subjects' anthropometrics), sex for de Leva's "
               "table; double stance = half the fraction of the right-foot cycle (100 points) in "
               "which both feet carry more than %.1f N/kg vertically (the left series is in the "
               "left's own cycle, so it is shifted by 50 points, assuming symmetry), times the "
               "period. Compared: right hip, knee and ankle angles (the model's hip is thigh vs "
               "HAT, Visual3D's thigh vs pelvis; the ankle zero differs by segment definitions, "
               "hence the offset-removed column), right vertical and AP GRF in body weights. "
               "rRMSE = RMSE / measured range (gp_stats.h).\n\n", LOADED_N_PER_KG);
    for (size_t ci = 0; ci < conds->count; ci++) {
        condition cd;
        if (load_condition(dir, &conds->items[ci], &cd, err) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            return 1;
        }
        if (condition_md(f, &cd, starts, evals, &ot) != 0)
            return 1;
    }
    if (opensim) {
        condition cd;
        if (load_opensim(opensim, &cd, err) != 0) {
            fprintf(stderr, "validate_ren: %s\n", err);
            return 1;
        }
        fprintf(f, "## OpenSim subject01_walk, treadmill, one stride per side\n\n"
                   "`opensim_subject01_walk`: the trial's per-side cycles (OpenSim IK and ID, "
                   "6 Hz low-pass by the source), inputs from its meta.json (estimated belt speed, "
                   "right stride time, mass, stature). The sex is not given; de Leva's male table "
                   "is used. Double stance as for WBDS.\n\n");
        if (condition_md(f, &cd, starts, evals, &ot) != 0)
            return 1;
    }
    vd_json_free(&meta);
    if (starts > 0)
        opt_summary_md(f, &ot, starts);
    if (winter && winter_md(f, winter, starts, evals) != 0)
        return 1;
    fclose(f);
    return 0;
}
