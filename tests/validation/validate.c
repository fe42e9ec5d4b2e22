/**
 * @file validate.c
 * @brief `make validate`: the Zhao et al. (2026) predictor against measured
 *        walking from two independent labs, the Fukuchi et al. (2018) data
 *        set and OpenSim's example trial subject01_walk; writes
 *        docs/validation.md and docs/figures/<condition>.svg and prints a
 *        compact summary.
 *
 * Usage: validate --data DIR [--data-opensim DIR] --out DIR [--dump DIR]
 *                 [--readme README.md]
 *
 * --data DIR/meta.json lists the Fukuchi conditions (file, subject's leg
 * length and body mass, cadence). --data-opensim DIR/meta.json describes the
 * one OpenSim trial (body mass, static-marker leg lengths, stride times), and
 * that trial becomes one more condition. Every input comes from those files;
 * nothing is typed in here.
 * Each measured side is in its own gait cycle (from its own heel strike);
 * the model's cycle starts at left heel strike, so the model's right side
 * is shifted by half a cycle before it is compared. Units are converted
 * only through gp_units.h (except the OpenSim leg length's mm -> m, which
 * gp_units.h lacks: MM_PER_M, in one place); agreement only through
 * gp_stats.h.
 *
 * Exit status: 0 on success, 1 on any read, compute or write failure (with
 * a message naming the file and line), 2 on a usage error.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "csv.h"
#include "gp_error.h"
#include "gp_reference.h"
#include "gp_stats.h"
#include "gp_units.h"
#include "gp_zhao.h"
#include "svg.h"

/* 101 samples over 0..100 % inclusive; one period is samples 0..99. */
#define NS 101
#define NP 100
#define HALF 50
#define NSIDE 2
#define NVAR 7
#define NVARIANT ((size_t)GP_ZHAO_VARIANT_COUNT)
/* The rows of every table: the Zhao variants, then the normative mean (the
 * clinic's alternative: the mean of the other subjects, per kg) and the
 * data-driven reference model, both fitted leave-one-subject-out on the
 * WBDS conditions and on all of them for another lab's subject. */
#define ROW_MEAN NVARIANT
#define ROW_REF (NVARIANT + 1)
#define NMODEL (NVARIANT + 2)
/* the seven variables the Zhao model predicts, then the ankle angle */
#define NVAR_ALL 8

typedef enum var_kind { K_ANGLE, K_MOMENT, K_FORCE } var_kind;

/** One compared variable, with the paper's reported accuracy for it. */
typedef struct var_def {
    const char *title;      /**< for tables and panel titles */
    const char *unit;       /**< the comparison unit */
    const char *column;     /**< measured column without the side prefix */
    var_kind kind;
    /* Zhao H, Wei G, Xie J, et al. PLoS One 2026;21(1):e0338041, Tables
     * 2-4: mean rRMSE [%] and Pearson rho over its 4 test subjects. */
    double paper_rrmse_pct;
    double paper_rho;
} var_def;

static const var_def VARS[NVAR_ALL] = {
    {"Hip flexion angle", "deg", "hip_flexion_deg", K_ANGLE, 7.38, 0.99},
    {"Knee flexion angle", "deg", "knee_flexion_deg", K_ANGLE, 9.84, 0.98},
    {"Hip extensor moment", "N·m/kg", "hip_extensor_moment_Nm_per_kg",
     K_MOMENT, 17.32, 0.86},
    {"Knee extensor moment", "N·m/kg", "knee_extensor_moment_Nm_per_kg",
     K_MOMENT, 20.95, 0.84},
    {"Ankle plantarflexor moment", "N·m/kg",
     "ankle_plantarflexor_moment_Nm_per_kg", K_MOMENT, 13.06, 0.93},
    {"Vertical GRF", "BW", "grf_vertical_BW", K_FORCE, 9.99, 0.94},
    {"Anterior-posterior GRF", "BW", "grf_anterior_BW", K_FORCE, 11.83, 0.93},
    /* not in the Zhao model (MODEL-NOTES 3): no paper figure */
    {"Ankle dorsiflexion angle", "deg", "ankle_dorsiflexion_deg", K_ANGLE, NAN, NAN},
};

/** A table row's name. */
static const char *row_name(size_t row)
{
    if (row == ROW_MEAN)
        return "normative mean";
    if (row == ROW_REF)
        return GP_REFERENCE_MODEL_NAME;
    return gp_zhao_variant_name((gp_zhao_variant)row);
}

static const char *const SIDE_NAME[NSIDE] = {"left", "right"};

/** The model series of variable `var` of one side (SI). */
static const double *side_series(const gp_zhao_side *s, size_t var)
{
    return gp_gait_side_series(s, var);
}

/** SI model value to the comparison unit: the only conversion, gp_units.h. */
static double to_unit(var_kind k, double si, double mass_kg)
{
    switch (k) {
    case K_ANGLE: return gp_rad_to_deg(si);
    case K_MOMENT: return gp_moment_per_kg(si, mass_kg);
    default: return gp_force_to_bw(si, mass_kg);
    }
}

/** Results of one variant on one condition. */
typedef struct variant_run {
    double pred[NSIDE][NVAR_ALL][NS]; /**< each side in its own cycle, unit of VARS */
    /** the prediction band, where the row has one (has_band) */
    double lo[NSIDE][NVAR_ALL][NS], hi[NSIDE][NVAR_ALL][NS];
    int has_band, has_ankle;
    gp_agreement ag[NSIDE][NVAR_ALL];
    int best_lag[NSIDE][NVAR_ALL];    /**< % of cycle; > 0: the prediction is early */
    double best_rho[NSIDE][NVAR_ALL];
    double mean_v_bw, mean_ap_bw; /**< total GRF cycle means / (M g) */
    gp_gait_events events;
    double period_s;
    /** max over variables and samples 0..99 of |right (own cycle) - left| /
     *  measured range: the model's right side should be its left shifted by
     *  half a cycle. */
    double asymmetry;
    /** max over variables of |left[100] - left[0]| / measured range: the
     *  cycle should close (sample 100 is the next left heel strike). */
    double closure;
    size_t closure_var;
} variant_run;

/** The measured data sets (folders with a meta.json) this program reads. */
typedef enum dataset_kind { DS_FUKUCHI = 0, DS_OPENSIM, DS_COUNT } dataset_kind;

static const char *const DATASET_NAME[DS_COUNT] = {"Fukuchi 2018 WBDS",
                                                   "OpenSim subject01_walk"};

typedef struct dataset {
    int present;            /**< 0: not asked for on the command line */
    const char *dir;        /**< as given on the command line */
    char folder[256];       /**< its last path component, for the report */
    vd_json meta;
    uint64_t meta_fnv;
    char extra_files[160];  /**< further fingerprinted files (", `x` fnv") */
} dataset;

typedef struct condition {
    char id[128];        /**< Fukuchi: file name without ".csv" and
                              "_gaitcycle_101pts"; OpenSim: fixed */
    dataset_kind ds;
    size_t nfile;        /**< measured files: 1 (both sides) or 2 (per side) */
    char file[NSIDE][256];
    uint64_t fnv[NSIDE];
    long meta_line;      /**< line of the condition in meta.json */
    long subject;        /**< Fukuchi subject number (cross-check key) */
    char subject_s[32];  /**< subject as shown in the tables */
    char cond[32];
    double speed_m_s;    /**< NaN if absent */
    double leg_m, mass_kg, height_m, cadence_spm, cadence_sps;
    char crosscheck[200];
    double meas[NSIDE][NVAR_ALL][NS]; /**< each side in its own cycle */
    double meas_mean_v_bw, meas_mean_ap_bw;
    variant_run run[NMODEL];
} condition;

static void die(const char *msg)
{
    fprintf(stderr, "validate: %s\n", msg);
    exit(1);
}

/* ---- meta.json ----------------------------------------------------------- */

static int json_number(const vd_json *obj, const char *key, const char *path,
                       size_t idx, double *out, char *err)
{
    const vd_json *v = vd_json_get(obj, key);
    if (v == NULL || v->type != VD_JSON_NUMBER || !isfinite(v->number)) {
        vd_errorf(err, VD_ERR_LEN,
                  "%s:%ld: conditions[%zu]: missing or non-numeric \"%s\"",
                  path, v ? v->line : obj->line, idx, key);
        return -1;
    }
    *out = v->number;
    return 0;
}

static int json_string(const vd_json *obj, const char *key, const char *path,
                       size_t idx, char *out, size_t outlen, char *err)
{
    const vd_json *v = vd_json_get(obj, key);
    if (v == NULL || v->type != VD_JSON_STRING) {
        vd_errorf(err, VD_ERR_LEN,
                  "%s:%ld: conditions[%zu]: missing string \"%s\"", path,
                  v ? v->line : obj->line, idx, key);
        return -1;
    }
    if (strlen(v->string) >= outlen) {
        vd_errorf(err, VD_ERR_LEN, "%s:%ld: conditions[%zu]: \"%s\" too long",
                  path, v->line, idx, key);
        return -1;
    }
    strcpy(out, v->string);
    return 0;
}

static void make_id(const char *file, char *id, size_t len)
{
    snprintf(id, len, "%s", file);
    size_t n = strlen(id);
    if (n > 4 && strcmp(id + n - 4, ".csv") == 0)
        id[n -= 4] = '\0';
    const char *suffix = "_gaitcycle_101pts";
    size_t sl = strlen(suffix);
    if (n > sl && strcmp(id + n - sl, suffix) == 0)
        id[n - sl] = '\0';
}

/** Fill the per-condition inputs from meta.json's "conditions". */
static condition *read_meta(const vd_json *meta, const char *path, size_t *ncond,
                            char *err)
{
    const vd_json *arr = vd_json_get(meta, "conditions");
    if (arr == NULL || arr->type != VD_JSON_ARRAY || arr->count == 0) {
        vd_errorf(err, VD_ERR_LEN, "%s:%ld: no non-empty \"conditions\" array",
                  path, meta->line);
        return NULL;
    }
    condition *c = calloc(arr->count, sizeof *c);
    if (c == NULL) {
        vd_errorf(err, VD_ERR_LEN, "out of memory");
        return NULL;
    }
    for (size_t i = 0; i < arr->count; i++) {
        const vd_json *o = &arr->items[i];
        condition *ci = &c[i];
        double subj = 0.0;
        if (o->type != VD_JSON_OBJECT) {
            vd_errorf(err, VD_ERR_LEN, "%s:%ld: conditions[%zu] is not an object",
                      path, o->line, i);
            free(c);
            return NULL;
        }
        ci->meta_line = o->line;
        const vd_json *anth = vd_json_get(o, "subject_anthropometrics");
        if (anth == NULL || anth->type != VD_JSON_OBJECT) {
            vd_errorf(err, VD_ERR_LEN,
                      "%s:%ld: conditions[%zu]: no \"subject_anthropometrics\" object",
                      path, o->line, i);
            free(c);
            return NULL;
        }
        ci->ds = DS_FUKUCHI;
        ci->nfile = 1;
        if (json_string(o, "file", path, i, ci->file[0], sizeof ci->file[0], err) ||
            json_string(o, "condition", path, i, ci->cond, sizeof ci->cond, err) ||
            json_number(o, "subject", path, i, &subj, err) ||
            json_number(o, "cadence_steps_per_min", path, i, &ci->cadence_spm, err) ||
            json_number(anth, "leg_length_m", path, i, &ci->leg_m, err) ||
            json_number(anth, "body_mass_kg", path, i, &ci->mass_kg, err)) {
            free(c);
            return NULL;
        }
        if (strchr(ci->file[0], '/') != NULL) {
            vd_errorf(err, VD_ERR_LEN, "%s:%ld: conditions[%zu]: file \"%s\" "
                      "must be a plain name in the data folder",
                      path, o->line, i, ci->file[0]);
            free(c);
            return NULL;
        }
        ci->subject = lround(subj);
        snprintf(ci->subject_s, sizeof ci->subject_s, "%ld", ci->subject);
        if (json_number(anth, "height_m", path, i, &ci->height_m, err) != 0)
            ci->height_m = NAN;
        if (json_number(o, "treadmill_speed_m_s", path, i, &ci->speed_m_s, err) != 0)
            ci->speed_m_s = NAN;
        err[0] = '\0';
        ci->cadence_sps = gp_steps_per_min_to_strides_per_s(ci->cadence_spm);
        make_id(ci->file[0], ci->id, sizeof ci->id);
    }
    *ncond = arr->count;
    return c;
}

/**
 * Cross-check one condition's inputs against the dataset authors' table
 * subjects_speeds_cadence_h2a.csv (treadmill Tnn = SpeedCat Vn). A missing
 * row is noted; a disagreeing row is an error.
 */
static int crosscheck(condition *c, const vd_table *h2a, char *err)
{
    long cs = vd_table_col(h2a, "Subject"), cc = vd_table_col(h2a, "SpeedCat");
    long cl = vd_table_col(h2a, "LegLength"), cm = vd_table_col(h2a, "Mass");
    long ck = vd_table_col(h2a, "Cadence");
    if (cs < 0 || cc < 0 || cl < 0 || cm < 0 || ck < 0) {
        vd_errorf(err, VD_ERR_LEN, "%s:1: expected columns Subject, SpeedCat, "
                  "LegLength, Mass, Cadence", h2a->path);
        return -1;
    }
    char cat[40];
    if (c->cond[0] != 'T') {
        snprintf(c->crosscheck, sizeof c->crosscheck,
                 "not cross-checked (condition %s is not treadmill)", c->cond);
        return 0;
    }
    snprintf(cat, sizeof cat, "V%ld", strtol(c->cond + 1, NULL, 10));
    for (size_t r = 0; r < h2a->nrows; r++) {
        if (strtol(vd_table_cell(h2a, r, (size_t)cs), NULL, 10) != c->subject ||
            strcmp(vd_table_cell(h2a, r, (size_t)cc), cat) != 0)
            continue;
        double leg = strtod(vd_table_cell(h2a, r, (size_t)cl), NULL);
        double mass = strtod(vd_table_cell(h2a, r, (size_t)cm), NULL);
        double cad = strtod(vd_table_cell(h2a, r, (size_t)ck), NULL);
        if (fabs(leg - c->leg_m) > 1e-9 * fabs(leg) + 1e-12 ||
            fabs(mass - c->mass_kg) > 1e-9 * fabs(mass) + 1e-12 ||
            fabs(cad - c->cadence_spm) > 1e-9 * fabs(cad) + 1e-12) {
            vd_errorf(err, VD_ERR_LEN,
                      "%s:%zu: subject %ld %s: leg %.6g m, mass %.6g kg, cadence "
                      "%.10g steps/min disagree with meta.json line %ld "
                      "(%.6g, %.6g, %.10g)",
                      h2a->path, h2a->row_line[r], c->subject, cat, leg, mass, cad,
                      c->meta_line, c->leg_m, c->mass_kg, c->cadence_spm);
            return -1;
        }
        snprintf(c->crosscheck, sizeof c->crosscheck,
                 "agrees with subjects_speeds_cadence_h2a.csv line %zu",
                 h2a->row_line[r]);
        return 0;
    }
    snprintf(c->crosscheck, sizeof c->crosscheck,
             "no row for subject %ld %s in subjects_speeds_cadence_h2a.csv",
             c->subject, cat);
    return 0;
}

/* ---- measured curves ----------------------------------------------------- */

/** Read a 101-row cycle file and check its gait_cycle_pct column is 0..100.
 *  On success the caller frees t. */
static int read_cycle_table(const char *path, vd_table *t, char *err)
{
    double pct[NS + 1];
    if (vd_table_read(path, t, err, VD_ERR_LEN) != 0)
        return -1;
    if (t->nrows != NS) {
        vd_errorf(err, VD_ERR_LEN, "%s: %zu data rows, expected %d (0..100 %%)",
                  path, t->nrows, NS);
        vd_table_free(t);
        return -1;
    }
    if (vd_table_numeric(t, "gait_cycle_pct", pct, err, VD_ERR_LEN) != 0) {
        vd_table_free(t);
        return -1;
    }
    for (size_t k = 0; k < NS; k++)
        if (!(fabs(pct[k] - (double)k) < 1e-9)) {
            vd_errorf(err, VD_ERR_LEN, "%s:%zu: gait_cycle_pct is %g, expected %zu",
                      path, t->row_line[k], pct[k], k);
            vd_table_free(t);
            return -1;
        }
    return 0;
}

/** Total GRF in the left cycle: right foot's own-cycle sample (k+50) mod
 *  100 is left-cycle sample k. A missing (NaN) foot force counts as 0. */
static void total_grf_means(condition *c)
{
    double sv = 0.0, sa = 0.0;
    for (size_t k = 0; k < NP; k++) {
        size_t kr = (k + HALF) % NP;
        double lv = c->meas[0][5][k], rv = c->meas[1][5][kr];
        double la = c->meas[0][6][k], ra = c->meas[1][6][kr];
        sv += (isfinite(lv) ? lv : 0.0) + (isfinite(rv) ? rv : 0.0);
        sa += (isfinite(la) ? la : 0.0) + (isfinite(ra) ? ra : 0.0);
    }
    c->meas_mean_v_bw = sv / NP;
    c->meas_mean_ap_bw = sa / NP;
}

/** Fukuchi: one file, both sides, already in the comparison units and signs
 *  (meta.json: hip flexion +, knee flexion +, internal extensor /
 *  plantarflexor moments + in N·m/kg, GRF on the foot, up and forward +,
 *  in BW). */
static int read_measured(condition *c, const char *dir, char *err)
{
    char path[4096];
    vd_table t;
    snprintf(path, sizeof path, "%s/%s", dir, c->file[0]);
    if (read_cycle_table(path, &t, err) != 0)
        return -1;
    c->fnv[0] = t.fnv1a;
    for (size_t s = 0; s < NSIDE; s++)
        for (size_t v = 0; v < NVAR_ALL; v++) {
            char name[128];
            snprintf(name, sizeof name, "%s_%s", SIDE_NAME[s], VARS[v].column);
            if (vd_table_numeric(&t, name, c->meas[s][v], err, VD_ERR_LEN) != 0) {
                vd_table_free(&t);
                return -1;
            }
        }
    vd_table_free(&t);
    total_grf_means(c);
    return 0;
}

/* ---- the OpenSim trial --------------------------------------------------- */

/* The one place where millimetres become metres: gp_units.h has no mm
 * conversion, and meta.json gives the static-marker leg lengths in mm. */
#define MM_PER_M 1000.0


/**
 * Where each compared variable (the order of VARS) comes from in the OpenSim
 * cycle files: a native column, in OpenSim's own names and signs (meta.json
 * units_and_conventions: native_angles, native_moments, grf), and the sign
 * that turns it into the Fukuchi CSVs' convention. Angles stay in degrees;
 * moments go N·m -> N·m/kg and forces N -> BW through gp_units.h with the
 * body mass from meta.json. The files also carry columns already converted
 * (named as VARS[].column); those are only a cross-check of this table.
 */
typedef struct opensim_col {
    const char *native;
    double sign;
} opensim_col;

static const opensim_col OPENSIM_COLS[NVAR_ALL] = {
    /* hip_flexion: + = flexion, as Fukuchi's hip flexion. */
    {"native_hip_flexion_deg", +1.0},
    /* knee_angle: + = EXTENSION (flexion negative); Fukuchi: + = flexion. */
    {"native_knee_angle_deg", -1.0},
    /* hip_flexion_moment: net internal moment, + = flexor; Fukuchi: the
     * internal moment with + = extensor. */
    {"native_hip_flexion_moment_Nm", -1.0},
    /* knee_angle_moment: + along + knee_angle (extension) = extensor, as
     * Fukuchi's knee extensor moment. */
    {"native_knee_angle_moment_Nm", +1.0},
    /* ankle_angle_moment: + = dorsiflexor; Fukuchi: + = plantarflexor. */
    {"native_ankle_angle_moment_Nm", -1.0},
    /* Force of the ground on the foot, + = up, in N (Fukuchi: the same, in
     * N/kg and BW). */
    {"grf_vertical_N", +1.0},
    /* Force of the ground on the foot, + = anterior (walking direction,
     * propulsive), as Fukuchi's. */
    {"grf_anterior_N", +1.0},
    /* ankle_angle: + = dorsiflexion, as Fukuchi's. */
    {"native_ankle_angle_deg", +1.0},
};

/** An OpenSim native value in the comparison unit and sign of VARS[v]. */
static double opensim_to_unit(size_t v, double native, double mass_kg)
{
    double x = OPENSIM_COLS[v].sign * native;
    switch (VARS[v].kind) {
    case K_ANGLE: return x; /* already degrees */
    case K_MOMENT: return gp_moment_per_kg(x, mass_kg);
    default: return gp_force_to_bw(x, mass_kg);
    }
}

static const char *const OPENSIM_FILE[NSIDE] = {"gaitcycle_left_101pts.csv",
                                                "gaitcycle_right_101pts.csv"};

/**
 * The OpenSim trial as one condition: its inputs from meta.json (body mass;
 * leg length = mean of the right and left static-marker ASIS-to-medial-
 * malleolus distances; cadence from the mean of the right and left stride
 * times) and its curves from the two per-side cycle files (each side in its
 * own cycle, from its own heel strike, like Fukuchi's).
 */
static int read_opensim(condition *c, const dataset *d, char *err)
{
    char mpath[4096], path[4096];
    const vd_json *m = &d->meta;
    double leg_mm[NSIDE], stride_s[NSIDE], hs_s[NSIDE];
    static const char *const CYCLE_KEY[NSIDE] = {"left_cycle", "right_cycle"};
    static const char *const LEG_KEY[NSIDE] = {"L", "R"};
    double worst_conv = 0.0, worst_time = 0.0;

    snprintf(mpath, sizeof mpath, "%s/meta.json", d->dir);
    memset(c, 0, sizeof *c);
    c->ds = DS_OPENSIM;
    c->nfile = NSIDE;
    c->meta_line = m->line;
    snprintf(c->id, sizeof c->id, "OpenSim_subject01");
    snprintf(c->subject_s, sizeof c->subject_s, "subject01");
    snprintf(c->cond, sizeof c->cond, "walk");

    const vd_json *type = vd_json_get(vd_json_get(m, "trial"), "type");
    if (type == NULL || type->type != VD_JSON_STRING ||
        strncmp(type->string, "treadmill", 9) != 0) {
        vd_errorf(err, VD_ERR_LEN, "%s:%ld: trial.type is not \"treadmill ...\"; "
                  "the GRF-mean checks assume steady treadmill walking",
                  mpath, type ? type->line : m->line);
        return -1;
    }
    if (vd_json_path_number(m, mpath, "subject.body_mass_kg", &c->mass_kg, err) != 0)
        return -1;
    for (size_t s = 0; s < NSIDE; s++) {
        char key[160];
        snprintf(key, sizeof key,
                 "subject.leg_length_mm_static_markers.%s.ASIS_to_medial_malleolus_mm",
                 LEG_KEY[s]);
        if (vd_json_path_number(m, mpath, key, &leg_mm[s], err) != 0)
            return -1;
        snprintf(key, sizeof key, "trial.%s.stride_time_s", CYCLE_KEY[s]);
        if (vd_json_path_number(m, mpath, key, &stride_s[s], err) != 0)
            return -1;
        snprintf(key, sizeof key, "trial.%s.heel_strike_s", CYCLE_KEY[s]);
        if (vd_json_path_number(m, mpath, key, &hs_s[s], err) != 0)
            return -1;
        if (!(stride_s[s] > 0.0)) {
            vd_errorf(err, VD_ERR_LEN, "%s: trial.%s.stride_time_s is %g",
                      mpath, CYCLE_KEY[s], stride_s[s]);
            return -1;
        }
    }
    if (vd_json_path_number(m, mpath, "subject.height_m", &c->height_m, err) != 0)
        c->height_m = NAN;
    if (vd_json_path_number(m, mpath, "trial.estimated_belt_speed_m_per_s",
                         &c->speed_m_s, err) != 0)
        c->speed_m_s = NAN;
    err[0] = '\0';
    /* Static-marker leg length (not a tape measure), mean of both legs. */
    c->leg_m = 0.5 * (leg_mm[0] + leg_mm[1]) / MM_PER_M;
    /* One stride per stride time: strides/s = 1 / mean stride time [s]. */
    c->cadence_sps = 1.0 / (0.5 * (stride_s[0] + stride_s[1]));
    c->cadence_spm = gp_strides_per_s_to_steps_per_min(c->cadence_sps);

    for (size_t s = 0; s < NSIDE; s++) {
        vd_table t;
        double time_s[NS], native[NS], conv[NS];
        snprintf(c->file[s], sizeof c->file[s], "%s", OPENSIM_FILE[s]);
        snprintf(path, sizeof path, "%s/%s", d->dir, OPENSIM_FILE[s]);
        if (read_cycle_table(path, &t, err) != 0)
            return -1;
        c->fnv[s] = t.fnv1a;
        /* The file's cycle must be the one meta.json times (its time_s runs
         * from this side's heel strike to the next). */
        if (vd_table_numeric(&t, "time_s", time_s, err, VD_ERR_LEN) != 0) {
            vd_table_free(&t);
            return -1;
        }
        double dt0 = fabs(time_s[0] - hs_s[s]);
        double dt1 = fabs(time_s[NP] - time_s[0] - stride_s[s]);
        worst_time = fmax(worst_time, fmax(dt0, dt1));
        if (!(dt0 < 1e-3 && dt1 < 1e-3)) {
            vd_errorf(err, VD_ERR_LEN, "%s: time_s %.6f..%.6f s disagrees with "
                      "meta.json trial.%s (heel strike %.6f s, stride %.6f s)",
                      path, time_s[0], time_s[NP], CYCLE_KEY[s], hs_s[s],
                      stride_s[s]);
            vd_table_free(&t);
            return -1;
        }
        for (size_t v = 0; v < NVAR_ALL; v++) {
            if (vd_table_numeric(&t, OPENSIM_COLS[v].native, native, err,
                                 VD_ERR_LEN) != 0 ||
                vd_table_numeric(&t, VARS[v].column, conv, err, VD_ERR_LEN) != 0) {
                vd_table_free(&t);
                return -1;
            }
            double lo = INFINITY, hi = -INFINITY;
            for (size_t k = 0; k < NS; k++) {
                c->meas[s][v][k] = opensim_to_unit(v, native[k], c->mass_kg);
                if (isfinite(conv[k])) {
                    lo = fmin(lo, conv[k]);
                    hi = fmax(hi, conv[k]);
                }
            }
            /* Cross-check the sign table and units against the file's own
             * converted column (written to 6 significant digits). */
            for (size_t k = 0; k < NS; k++) {
                double dif = fabs(c->meas[s][v][k] - conv[k]) / (hi - lo);
                if (!(dif < 1e-4)) {
                    vd_errorf(err, VD_ERR_LEN,
                              "%s:%zu: %s converted from %s is %.6g, the "
                              "file's column says %.6g (sign or unit?)",
                              path, t.row_line[k], VARS[v].column,
                              OPENSIM_COLS[v].native, c->meas[s][v][k], conv[k]);
                    vd_table_free(&t);
                    return -1;
                }
                worst_conv = fmax(worst_conv, dif);
            }
        }
        vd_table_free(&t);
    }
    snprintf(c->crosscheck, sizeof c->crosscheck,
             "native columns with the signs above agree with the files' "
             "converted columns (max %.1g of range); time_s with meta.json "
             "stride times (max %.1g s)",
             worst_conv, worst_time);
    total_grf_means(c);
    return 0;
}

/* ---- prediction and agreement -------------------------------------------- */

/* A model's prediction of condition c (in res) into row `row`: each side in
 * its own cycle, in the comparison units, with agreement figures. */
static int record_run(condition *c, size_t row, const gp_gait_result *res, char *err);

static int run_variant(condition *c, gp_zhao_variant var, void *storage,
                       size_t bytes, char *err)
{
    gp_zhao_input in = {c->leg_m, c->mass_kg, c->cadence_sps};
    gp_zhao_options opt = gp_zhao_options_default();
    gp_zhao_result res;
    gp_field_error fe;
    gp_status st;
    opt.samples = NS;
    opt.variant = var;
    memset(&fe, 0, sizeof fe);
    if ((st = gp_gait_result_bind(&res, storage, bytes, NS)) != GP_OK) {
        vd_errorf(err, VD_ERR_LEN, "gp_gait_result_bind: %s", gp_strerror(st));
        return -1;
    }
    st = gp_zhao_predict(&in, &opt, &res, &fe);
    if (st != GP_OK) {
        vd_errorf(err, VD_ERR_LEN,
                  "%s: gp_zhao_predict (variant %s, leg %g m, mass %g kg, "
                  "cadence %g strides/s): %s (field %s [%s] = %g, accepted %g..%g)",
                  c->id, gp_zhao_variant_name(var), in.leg_length_m,
                  in.body_mass_kg, in.cadence_strides_per_s, gp_strerror(st),
                  fe.field ? fe.field : "?", fe.unit ? fe.unit : "?", fe.value,
                  fe.min, fe.max);
        return -1;
    }
    if (res.samples != NS) {
        vd_errorf(err, VD_ERR_LEN, "%s: gp_zhao_predict returned %zu samples, "
                  "asked for %d", c->id, res.samples, NS);
        return -1;
    }
    return record_run(c, (size_t)var, &res, err);
}

static int record_run(condition *c, size_t row, const gp_gait_result *res, char *err)
{
    variant_run *r = &c->run[row];
    gp_status st;
    const size_t nvar = res->has_ankle ? NVAR_ALL : NVAR;
    r->has_band = res->band_level > 0.0;
    r->has_ankle = res->has_ankle;
    for (size_t v = 0; v < NVAR_ALL; v++) {
        const int have = v < nvar;
        const double *l = have ? side_series(&res->left, v) : NULL;
        const double *rt = have ? side_series(&res->right, v) : NULL;
        for (size_t k = 0; k < NS; k++) {
            /* left: model cycle = left cycle; right: right heel strike is at
             * model sample 50, so right-cycle k is model (k+50) mod 100. */
            const size_t kr = (k + HALF) % NP;
            r->pred[0][v][k] = have ? to_unit(VARS[v].kind, l[k], c->mass_kg) : (double)NAN;
            r->pred[1][v][k] = have ? to_unit(VARS[v].kind, rt[kr], c->mass_kg) : (double)NAN;
            r->lo[0][v][k] = r->has_band && have ? to_unit(VARS[v].kind, res->left.lower[v][k], c->mass_kg) : (double)NAN;
            r->hi[0][v][k] = r->has_band && have ? to_unit(VARS[v].kind, res->left.upper[v][k], c->mass_kg) : (double)NAN;
            r->lo[1][v][k] = r->has_band && have ? to_unit(VARS[v].kind, res->right.lower[v][kr], c->mass_kg) : (double)NAN;
            r->hi[1][v][k] = r->has_band && have ? to_unit(VARS[v].kind, res->right.upper[v][kr], c->mass_kg) : (double)NAN;
        }
    }
    r->asymmetry = 0.0;
    r->closure = 0.0;
    r->closure_var = 0;
    for (size_t v = 0; v < NVAR; v++) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t k = 0; k < NS; k++)
            if (isfinite(c->meas[0][v][k])) {
                lo = fmin(lo, c->meas[0][v][k]);
                hi = fmax(hi, c->meas[0][v][k]);
            }
        for (size_t k = 0; k < NP; k++) {
            double d = fabs(r->pred[1][v][k] - r->pred[0][v][k]) / (hi - lo);
            if (!(d <= r->asymmetry))
                r->asymmetry = d; /* NaN propagates */
        }
        double d = fabs(r->pred[0][v][NP] - r->pred[0][v][0]) / (hi - lo);
        if (!(d <= r->closure)) {
            r->closure = d;
            r->closure_var = v;
        }
    }
    r->mean_v_bw = gp_force_to_bw(res->mean_grf_vertical_N, c->mass_kg);
    r->mean_ap_bw = gp_force_to_bw(res->mean_grf_anterior_N, c->mass_kg);
    r->events = res->events;
    r->period_s = res->cycle_period_s;

    for (size_t s = 0; s < NSIDE; s++)
        for (size_t v = 0; v < NVAR_ALL; v++) {
            if (v >= nvar) {
                memset(&r->ag[s][v], 0, sizeof r->ag[s][v]);
                r->ag[s][v].rrmse = r->ag[s][v].rmse = r->ag[s][v].rho = NAN;
                r->ag[s][v].rrmse_offset_removed = NAN;
                continue;
            }
            st = gp_agreement_compute(r->pred[s][v], c->meas[s][v], NS,
                                      &r->ag[s][v]);
            if (st != GP_OK) {
                vd_errorf(err, VD_ERR_LEN,
                          "%s: gp_agreement_compute (variant %s, %s %s): %s",
                          c->id, row_name(row), SIDE_NAME[s],
                          VARS[v].title, gp_strerror(st));
                return -1;
            }
            if (r->ag[s][v].n != NS)
                fprintf(stderr, "validate: warning: %s %s %s %s: %zu of %d "
                        "pairs finite\n", c->id, row_name(row),
                        SIDE_NAME[s], VARS[v].title, r->ag[s][v].n, NS);
            /* Diagnostic: the circular delay of the prediction (in % of the
             * cycle) that best correlates with the measurement. */
            int best = 0;
            double best_rho = -2.0;
            for (int lag = -HALF; lag < HALF; lag++) {
                double sh[NS];
                gp_agreement a;
                for (size_t k = 0; k < NP; k++) {
                    long src = ((long)k - lag) % NP;
                    if (src < 0)
                        src += NP;
                    sh[k] = r->pred[s][v][(size_t)src];
                }
                sh[NP] = sh[0];
                if (gp_agreement_compute(sh, c->meas[s][v], NS, &a) == GP_OK &&
                    (a.rho > best_rho + 1e-12 ||
                     (fabs(a.rho - best_rho) <= 1e-12 && abs(lag) < abs(best)))) {
                    best_rho = a.rho;
                    best = lag;
                }
            }
            r->best_lag[s][v] = best;
            r->best_rho[s][v] = best_rho;
        }
    return 0;
}

/** A check value: "< 1e-9" below that (rounding noise, so the file does not
 *  depend on the last bits of the arithmetic), else 2 significant digits. */
static void fmt_check(char *buf, size_t n, double v)
{
    if (v < 1e-9)
        snprintf(buf, n, "< 1e-9");
    else
        snprintf(buf, n, "%.2g", v);
}

/* ---- summaries ----------------------------------------------------------- */

typedef struct summary {
    double rrmse, rrmse_off, rho, rmse;
} summary;

/** Mean over both sides of the conditions of data set `only` (DS_COUNT: of
 *  all conditions); NaN if there are none. */
static summary summarize_ds(const condition *c, size_t nc, size_t var, size_t v,
                            dataset_kind only)
{
    summary s = {0.0, 0.0, 0.0, 0.0};
    double n = 0.0;
    for (size_t i = 0; i < nc; i++)
        for (size_t side = 0; side < NSIDE; side++) {
            if (only != DS_COUNT && c[i].ds != only)
                continue;
            const gp_agreement *a = &c[i].run[var].ag[side][v];
            s.rrmse += a->rrmse;
            s.rrmse_off += a->rrmse_offset_removed;
            s.rho += a->rho;
            s.rmse += a->rmse;
            n += 1.0;
        }
    s.rrmse /= n;
    s.rrmse_off /= n;
    s.rho /= n;
    s.rmse /= n;
    return s;
}


static size_t count_ds(const condition *c, size_t nc, dataset_kind ds)
{
    size_t n = 0;
    for (size_t i = 0; i < nc; i++)
        n += c[i].ds == ds;
    return n;
}

/** "4 conditions (3 Fukuchi 2018 WBDS, 1 OpenSim subject01_walk)". */
static void describe_conditions(char *buf, size_t len, const condition *c,
                                size_t nc)
{
    size_t used = (size_t)snprintf(buf, len, "%zu condition%s (", nc,
                                   nc == 1 ? "" : "s");
    const char *sep = "";
    for (int d = 0; d < DS_COUNT && used < len; d++) {
        size_t n = count_ds(c, nc, (dataset_kind)d);
        if (n == 0)
            continue;
        used += (size_t)snprintf(buf + used, len - used, "%s%zu %s", sep, n,
                                 DATASET_NAME[d]);
        sep = ", ";
    }
    if (used < len)
        snprintf(buf + used, len - used, ")");
}

static void print_summary(const condition *c, size_t nc, size_t def)
{
    char what[160];
    describe_conditions(what, sizeof what, c, nc);
    printf("validate: %s %s against %s x 2 sides\n", GP_ZHAO_MODEL_NAME,
           GP_ZHAO_MODEL_VERSION, what);
    /* all conditions, then each data set that is present on its own */
    for (int d = -1; d < DS_COUNT; d++) {
        dataset_kind only = d < 0 ? DS_COUNT : (dataset_kind)d;
        size_t n = d < 0 ? nc : count_ds(c, nc, only);
        if (n == 0 || (d >= 0 && n == nc))
            continue;
        if (d < 0)
            printf("mean over all %s x 2 sides:\n", what);
        else
            printf("mean over the %zu %s condition%s x 2 sides only:\n", n,
                   DATASET_NAME[d], n == 1 ? "" : "s");
        printf("mean rRMSE %% / rRMSE offset removed %% / rho (paper: rRMSE %% rho)\n");
        printf("%-27s %14s", "variable", "paper rRMSE rho");
        for (size_t var = 0; var < NMODEL; var++) {
            char h[64];
            snprintf(h, sizeof h, "%s%s", row_name(var),
                     var == (size_t)def ? " (default)" : "");
            printf("  %23s", h);
        }
        printf("\n");
        for (size_t v = 0; v < NVAR; v++) {
            printf("%-27s %6.2f  %5.2f", VARS[v].title, VARS[v].paper_rrmse_pct,
                   VARS[v].paper_rho);
            for (size_t var = 0; var < NMODEL; var++) {
                summary s = summarize_ds(c, nc, var, v, only);
                printf("  %6.1f / %6.1f / %5.2f", 100.0 * s.rrmse,
                       100.0 * s.rrmse_off, s.rho);
            }
            printf("\n");
        }
    }
    printf("model checks (fractions of the measured range): max |right(own "
           "cycle) - left| over samples 0..99; max |sample 100 - sample 0|\n");
    for (size_t var = 0; var < NMODEL; var++)
        for (size_t i = 0; i < nc; i++) {
            const variant_run *r = &c[i].run[var];
            char a[32], b[32];
            fmt_check(a, sizeof a, r->asymmetry);
            fmt_check(b, sizeof b, r->closure);
            printf("  %-9s %-22s symmetry %-7s closure %-7s%s%s\n",
                   row_name(var), c[i].id, a, b,
                   r->closure >= 1e-9 ? " worst: " : "",
                   r->closure >= 1e-9 ? VARS[r->closure_var].title : "");
        }
    printf("total GRF cycle means [BW] vertical, AP: measured");
    for (size_t var = 0; var < NMODEL; var++)
        printf(" | %s", row_name(var));
    printf("\n");
    for (size_t i = 0; i < nc; i++) {
        printf("  %-22s %6.3f %7.4f", c[i].id, c[i].meas_mean_v_bw,
               c[i].meas_mean_ap_bw);
        for (size_t var = 0; var < NMODEL; var++)
            printf(" | %6.3f %7.4f", c[i].run[var].mean_v_bw,
                   c[i].run[var].mean_ap_bw);
        printf("\n");
    }
}

/* ---- against the normative mean ------------------------------------------ */

/** Share of the measured samples (both sides, every finite one) of data set
 *  `only` that lie inside row `row`'s band of variable v; NaN without band. */
static double band_coverage(const condition *c, size_t nc, size_t row, size_t v,
                            dataset_kind only)
{
    double in = 0.0, n = 0.0;
    for (size_t i = 0; i < nc; i++) {
        const variant_run *r = &c[i].run[row];
        if (c[i].ds != only || !r->has_band)
            continue;
        for (size_t s = 0; s < NSIDE; s++)
            for (size_t k = 0; k < NS; k++) {
                const double m = c[i].meas[s][v][k];
                if (!isfinite(m) || !isfinite(r->lo[s][v][k]))
                    continue;
                n += 1.0;
                in += m >= r->lo[s][v][k] && m <= r->hi[s][v][k];
            }
    }
    return n > 0.0 ? in / n : (double)NAN;
}

/** The rows that every model is judged by: per variable, rRMSE (hip angle
 *  with the mean offset removed: labs define the pelvis differently) and
 *  rho of each model, leave-one-subject-out on WBDS (the mean and the
 *  reference model fitted without the subject) or across labs (fitted on
 *  all WBDS, tested on OpenSim's subject), and the reference bands'
 *  coverage. */
static void md_baseline_tables(FILE *f, const condition *c, size_t nc, size_t def)
{
    static const size_t order[NMODEL] = {ROW_MEAN, ROW_REF, GP_ZHAO_ROLLOVER, GP_ZHAO_PENDULUM,
                                         GP_ZHAO_LITERAL};
    for (int d = 0; d < DS_COUNT; d++) {
        const dataset_kind only = (dataset_kind)d;
        if (count_ds(c, nc, only) == 0)
            continue;
        fprintf(f, "%s, rRMSE %% / ρ (%s):\n\n",
                only == DS_FUKUCHI ? "**Leave one subject out**: each WBDS condition predicted "
                                     "by models fitted on the other subjects' conditions"
                                   : "**Across labs**: OpenSim's subject01 predicted by models "
                                     "fitted on every WBDS condition",
                only == DS_FUKUCHI ? "mean over the conditions and both sides" : "both sides");
        fprintf(f, "| variable |");
        for (size_t j = 0; j < NMODEL; j++)
            fprintf(f, " %s%s%s |", order[j] < NVARIANT ? "zhao2026 " : "", row_name(order[j]),
                    order[j] == def ? " (default)" : "");
        fprintf(f, " %s band coverage (nominal %.0f %%) |\n|---|", row_name(ROW_REF),
                100.0 * GP_REF_BAND_LEVEL);
        for (size_t j = 0; j <= NMODEL; j++)
            fprintf(f, "---:|");
        fprintf(f, "\n");
        for (size_t v = 0; v < NVAR_ALL; v++) {
            fprintf(f, "| %s%s |", VARS[v].title, v == 0 ? " (offset removed)" : "");
            for (size_t j = 0; j < NMODEL; j++) {
                const summary sm = summarize_ds(c, nc, order[j], v, only);
                const double e = v == 0 ? sm.rrmse_off : sm.rrmse;
                if (isfinite(e))
                    fprintf(f, " %.1f / %.2f |", 100.0 * e, sm.rho);
                else
                    fprintf(f, " — |");
            }
            fprintf(f, " %.0f %% |\n", 100.0 * band_coverage(c, nc, ROW_REF, v, only));
        }
        fprintf(f, "\n");
    }
}

/* The README's headline table, between two marker lines, rewritten in
 * place so that the figures it quotes always come from this program. */
#define README_BEGIN "<!-- validation-summary:begin (generated by make validate) -->"
#define README_END "<!-- validation-summary:end -->"

static int write_readme_block(const char *path, const condition *c, size_t nc,
                              size_t def, char *err)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        snprintf(err, VD_ERR_LEN, "%.400s: cannot open", path);
        return -1;
    }
    size_t cap = 1 << 16, len = 0;
    char *text = malloc(cap);
    while (text != NULL) {
        const size_t got = fread(text + len, 1, cap - len - 1, f);
        len += got;
        if (got == 0)
            break;
        if (len + 1 == cap) {
            char *t = realloc(text, cap * 2);
            if (t == NULL) { free(text); text = NULL; break; }
            text = t;
            cap *= 2;
        }
    }
    fclose(f);
    if (text == NULL) {
        snprintf(err, VD_ERR_LEN, "%.400s: out of memory", path);
        return -1;
    }
    text[len] = '\0';
    char *b = strstr(text, README_BEGIN), *e = b ? strstr(b, README_END) : NULL;
    if (b == NULL || e == NULL) {
        snprintf(err, VD_ERR_LEN, "%.300s: no generated summary block (markers)", path);
        free(text);
        return -1;
    }
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *o = fopen(tmp, "wb");
    if (o == NULL) {
        snprintf(err, VD_ERR_LEN, "%.400s: cannot write", tmp);
        free(text);
        return -1;
    }
    fwrite(text, 1, (size_t)(b - text), o);
    char what[160];
    describe_conditions(what, sizeof what, c, nc);
    fprintf(o, "%s\n", README_BEGIN);
    fprintf(o, "Every model against the normative mean (the clinic's alternative: the mean "
               "curve of other healthy subjects, per kg), on %s of treadmill walking; "
               "%s %s, %s %s. Details and each condition: `docs/validation.md`.\n\n",
            what, GP_REFERENCE_MODEL_NAME, GP_REFERENCE_MODEL_VERSION, GP_ZHAO_MODEL_NAME,
            GP_ZHAO_MODEL_VERSION);
    md_baseline_tables(o, c, nc, def);
    fprintf(o, "The paper's own figures (Zhao 2026, Tables 2-4, its 4 test subjects), rRMSE %% / ρ:");
    for (size_t v = 0; v < NVAR; v++)
        fprintf(o, " %s %.1f / %.2f%s", VARS[v].title, VARS[v].paper_rrmse_pct, VARS[v].paper_rho,
                v + 1 < NVAR ? ";" : ".\n");
    fputs(e, o);
    free(text);
    if (fclose(o) != 0 || rename(tmp, path) != 0) {
        snprintf(err, VD_ERR_LEN, "%.400s: cannot replace", path);
        return -1;
    }
    return 0;
}

/* ---- figures ------------------------------------------------------------- */

static const char *const VARIANT_COLOR[] = {"#1f5fbf", "#d2452b", "#2a9d4b",
                                            "#8e44ad", "#e08a00"};

static svg_style variant_style(size_t var, size_t def)
{
    svg_style s;
    static char labels[8][96];
    size_t slot = var < 8 ? var : 7;
    snprintf(labels[slot], sizeof labels[slot], "predicted, %s%s",
             row_name(var),
             var == (size_t)def ? " (default)" : "");
    s.color = VARIANT_COLOR[var % (sizeof VARIANT_COLOR / sizeof *VARIANT_COLOR)];
    s.dash = var == (size_t)def ? SVG_DASHED : SVG_DOTTED;
    s.width = var == (size_t)def ? 1.8 : 2.2;
    s.label = labels[slot];
    return s;
}

#define NOTE                                                                   \
    "Grey dotted verticals: the model's gait events\n"                        \
    "(right toe-off, right heel strike, left toe-off).\n"                     \
    "Model hip angle = thigh from vertical; measured =\n"                     \
    "thigh relative to pelvis (offset: the lab's pelvis tilt)."
#define NOTE_CLIPPED                                                           \
    NOTE "\nDotted curves far outside the measured range are\n"               \
         "clipped at the panel edges (see the tables)."

static void span_of(const double *y, double *lo, double *hi)
{
    for (size_t k = 0; k < NS; k++)
        if (isfinite(y[k])) {
            *lo = fmin(*lo, y[k]);
            *hi = fmax(*hi, y[k]);
        }
}

static int write_figure(const condition *c, const char *path, size_t def,
                        char *err)
{
    static double x[NS];
    svg_panel panels[NVAR];
    svg_series series[NVAR][2 + NMODEL];
    svg_style legend[2 + NMODEL];
    char titles[NVAR][96], ylabels[NVAR][64];
    const svg_style meas_l = {"#000000", SVG_SOLID, 1.6,
                              "measured, left side (left cycle)"};
    const svg_style meas_r = {"#a8a8a8", SVG_SOLID, 1.2,
                              "measured, right side (its own cycle)"};
    const gp_gait_events *ev = &c->run[def].events;
    double vlines[3] = {100.0 * ev->right_toe_off, 100.0 * ev->right_heel_strike,
                        100.0 * ev->left_toe_off};
    char title[256], subtitle[256];
    size_t ns = 0;
    int clipped = 0;

    for (size_t k = 0; k < NS; k++)
        x[k] = (double)k;
    legend[0] = meas_l;
    legend[1] = meas_r;
    for (size_t var = 0; var < NMODEL; var++)
        legend[2 + var] = variant_style(var, def);
    for (size_t v = 0; v < NVAR; v++) {
        ns = 0;
        /* The y range follows the measured curves and the default; another
         * variant counts only if it stays within twice that span (else it
         * is clipped at the panel's edges, and the legend says so). */
        double lo = INFINITY, hi = -INFINITY;
        span_of(c->meas[0][v], &lo, &hi);
        span_of(c->meas[1][v], &lo, &hi);
        span_of(c->run[def].pred[0][v], &lo, &hi);
        series[v][ns++] = (svg_series){x, c->meas[1][v], NS, meas_r, 0};
        series[v][ns++] = (svg_series){x, c->meas[0][v], NS, meas_l, 0};
        /* draw the default last, on top */
        for (size_t var = 0; var < NMODEL; var++)
            if (var != (size_t)def) {
                double vlo = lo, vhi = hi;
                span_of(c->run[var].pred[0][v], &vlo, &vhi);
                int clip = (vhi - vlo) > 2.0 * (hi - lo);
                clipped |= clip;
                series[v][ns++] = (svg_series){x, c->run[var].pred[0][v], NS,
                                               legend[2 + var], clip};
            }
        series[v][ns++] = (svg_series){x, c->run[def].pred[0][v], NS,
                                       legend[2 + (size_t)def], 0};
        snprintf(titles[v], sizeof titles[v], "%s", VARS[v].title);
        snprintf(ylabels[v], sizeof ylabels[v], "%s [%s]", VARS[v].title,
                 VARS[v].unit);
        panels[v] = (svg_panel){titles[v], "% gait cycle (left heel strike = 0)",
                                ylabels[v], 0.0, 100.0, series[v], ns, vlines, 3};
    }
    snprintf(title, sizeof title,
             "%s: Zhao 2026 (%s %s) vs %s", c->id,
             GP_ZHAO_MODEL_NAME, GP_ZHAO_MODEL_VERSION, DATASET_NAME[c->ds]);
    if (c->ds == DS_OPENSIM) /* shorter wording: the line has to fit */
        snprintf(subtitle, sizeof subtitle,
                 "%s, %s: leg length %.3f m (static markers), mass %.2f kg, "
                 "%.2f steps/min (%.4f strides/s)",
                 c->subject_s, c->cond, c->leg_m, c->mass_kg, c->cadence_spm,
                 c->cadence_sps);
    else
        snprintf(subtitle, sizeof subtitle,
                 "subject %s, %s: leg length %.3f m, body mass %.2f kg, cadence "
                 "%.2f steps/min (%.4f strides/s)",
                 c->subject_s, c->cond, c->leg_m, c->mass_kg, c->cadence_spm,
                 c->cadence_sps);
    svg_figure fig = {title, subtitle, panels, NVAR, 2, legend,
                      2 + NMODEL,
                      clipped ? NOTE_CLIPPED : NOTE};
    return svg_write_figure(path, &fig, err, VD_ERR_LEN);
}

/* ---- validation.md ------------------------------------------------------- */

static void md_escape_pipes(FILE *f, const char *s)
{
    for (; *s; s++) {
        if (*s == '|')
            fputs("\\|", f);
        else
            fputc(*s, f);
    }
}

static void fmt_num(char *buf, size_t n, double v, int prec)
{
    if (!isfinite(v))
        snprintf(buf, n, "n/a");
    else
        snprintf(buf, n, "%.*f", prec, fabs(v) < 0.5 * pow(10.0, -prec) ? 0.0 : v);
}

/** A string member of a data set's meta.json, or "(not given)". */
static const char *meta_string(const dataset *d, const char *key)
{
    const vd_json *v = vd_json_get(&d->meta, key);
    return v && v->type == VD_JSON_STRING ? v->string : "(not given)";
}

/** One summary table: rows = variables, per variant RMSE, rRMSE, rRMSE
 *  offset removed and ρ, over the conditions of `only` (DS_COUNT: all). */
static void md_summary_table(FILE *f, const condition *c, size_t nc,
                             size_t def, dataset_kind only)
{
    fprintf(f, "| variable | paper rRMSE %% | paper ρ |");
    for (size_t var = 0; var < NMODEL; var++) {
        const char *n = row_name(var);
        const char *d = var == (size_t)def ? " (default)" : "";
        fprintf(f, " %s%s RMSE | %s%s rRMSE %% | %s%s rRMSE offset removed %% "
                   "| %s%s ρ |",
                n, d, n, d, n, d, n, d);
    }
    fprintf(f, "\n|---|---:|---:|");
    for (size_t var = 0; var < NMODEL; var++)
        fprintf(f, "---:|---:|---:|---:|");
    fprintf(f, "\n");
    for (size_t v = 0; v < NVAR; v++) {
        fprintf(f, "| %s [%s] | %.2f | %.2f |", VARS[v].title, VARS[v].unit,
                VARS[v].paper_rrmse_pct, VARS[v].paper_rho);
        for (size_t var = 0; var < NMODEL; var++) {
            summary s = summarize_ds(c, nc, var, v, only);
            fprintf(f, " %.3f | %.1f | %.1f | %.2f |", s.rmse, 100.0 * s.rrmse,
                    100.0 * s.rrmse_off, s.rho);
        }
        fprintf(f, "\n");
    }
}

static int write_md(const char *path, const condition *c, size_t nc,
                    const dataset *ds, size_t def, char *err)
{
    char tmp[VD_TMP_LEN];
    FILE *f = vd_create_tmp(path, tmp, err, VD_ERR_LEN);
    if (f == NULL)
        return -1;
    gp_zhao_options opt = gp_zhao_options_default();
    char what[160];
    describe_conditions(what, sizeof what, c, nc);

    fprintf(f, "# Validation against measured walking\n\n");
    fprintf(f, "<!-- GENERATED FILE: written by `make validate` "
               "(tests/validation/validate.c). Never edit it by hand; change "
               "the program or the model and regenerate. -->\n\n");
    fprintf(f, "Generated by `make validate` (`tests/validation/validate.c`); "
               "never hand-edited. It carries no date on purpose: it depends "
               "only on the model and the inputs listed below, so the same "
               "model and data give the same bytes.\n\n");
    fprintf(f, "- Model: `%s` version `%s` (Zhao et al., PLoS One 2026, "
               "e0338041), every variant; options from "
               "`gp_zhao_options_default()` except `samples` = %d: double "
               "support %.2f of the cycle, default variant `%s`.\n",
            GP_ZHAO_MODEL_NAME, GP_ZHAO_MODEL_VERSION, NS,
            opt.double_support_fraction, gp_zhao_variant_name(opt.variant));
    fprintf(f, "- Models also: `%s` version `%s` (the data-driven reference, "
               "docs/reference.md), and the normative mean (the plain mean per kg of the "
               "training conditions, with the same bands) it is judged against; both refitted "
               "for every left-out subject, so no condition is predicted from itself. Their "
               "rows, the default and why: the first section below.\n",
            GP_REFERENCE_MODEL_NAME, GP_REFERENCE_MODEL_VERSION);
    fprintf(f, "- Conditions: %s%s.\n", what,
            ds[DS_FUKUCHI].present && ds[DS_OPENSIM].present
                ? ", from two independent labs" : "");
    for (int d = 0; d < DS_COUNT; d++) {
        if (!ds[d].present)
            continue;
        fprintf(f, "- Data, %s: ", DATASET_NAME[d]);
        md_escape_pipes(f, meta_string(&ds[d], "source_name"));
        if (vd_json_get(&ds[d].meta, "repo") != NULL) {
            fprintf(f, "; repository `");
            md_escape_pipes(f, meta_string(&ds[d], "repo"));
            fprintf(f, "` at commit `");
            md_escape_pipes(f, meta_string(&ds[d], "commit"));
            fprintf(f, "`");
        }
        fprintf(f, ".\n  - Licence: ");
        md_escape_pipes(f, meta_string(&ds[d], "licence"));
        fprintf(f, "\n  - Input files (folder `shared/data/%s/`, FNV-1a 64-bit "
                   "fingerprints): `meta.json` %016llx",
                ds[d].folder, (unsigned long long)ds[d].meta_fnv);
        for (size_t i = 0; i < nc; i++)
            for (size_t k = 0; k < c[i].nfile; k++)
                if (c[i].ds == (dataset_kind)d)
                    fprintf(f, ", `%s` %016llx", c[i].file[k],
                            (unsigned long long)c[i].fnv[k]);
        fprintf(f, "%s.\n", ds[d].extra_files);
    }
    fprintf(f, "\n");
    fprintf(f, "## Against the normative mean\n\n"
               "A clinic already has normative curves: the mean of healthy people, per "
               "kilogram. Every model is judged against that mean, per variable, on subjects "
               "it was not fitted to and on another lab's subject. The default model is `%s`. "
               "Band coverage is the share of the left-out measured samples inside the "
               "reference model's pointwise %.0f %% prediction band.\n\n",
            row_name(def), 100.0 * GP_REF_BAND_LEVEL);
    md_baseline_tables(f, c, nc, def);

    fprintf(f, "## Method\n\n");
    fprintf(f,
            "For every condition the subject's leg length and body mass and "
            "the cadence are the only inputs, all read from the data set's "
            "`meta.json`:\n\n");
    if (ds[DS_FUKUCHI].present)
        fprintf(f,
                "- *%s*: leg length and body mass from each condition's "
                "`subject_anthropometrics`, cadence from "
                "`cadence_steps_per_min` (steps/min, converted to strides/s "
                "by `gp_steps_per_min_to_strides_per_s`); cross-checked "
                "against the authors' table when it is present.\n",
                DATASET_NAME[DS_FUKUCHI]);
    if (ds[DS_OPENSIM].present) {
        double opensim_speed = NAN;
        for (size_t i = 0; i < nc; i++)
            if (c[i].ds == DS_OPENSIM)
                opensim_speed = c[i].speed_m_s;
        fprintf(f,
                "- *%s*: body mass `subject.body_mass_kg`; leg length the "
                "mean of the right and left "
                "`subject.leg_length_mm_static_markers.*.ASIS_to_medial_malleolus_mm` "
                "(mm / %.0f), i.e. **derived from the static trial's skin "
                "markers, not measured with a tape** as an anthropometric leg "
                "length would be; cadence 1 / (mean of "
                "`trial.right_cycle.stride_time_s` and "
                "`trial.left_cycle.stride_time_s`) strides/s. The trial is "
                "**treadmill walking at about %.2f m/s** (belt speed "
                "estimated in `meta.json` from the heel marker, not reported "
                "by the source), and each side is **one stride**, not a mean "
                "over many strides as Fukuchi's curves are. Source "
                "processing: ",
                DATASET_NAME[DS_OPENSIM], MM_PER_M, opensim_speed);
        md_escape_pipes(f, meta_string(&ds[DS_OPENSIM], "processing_by_source"));
        fprintf(f, "\n");
    }
    fprintf(f,
            "\nThe model is run with %d samples over 0..100 %% of its "
            "cycle, which starts at left heel strike.\n\n"
            "The measured curves are cycles with **each side normalised "
            "to its own heel strike** (both data sets). The model's left side "
            "is compared as is; its right side is shifted by half a cycle "
            "(right heel strike is at 50 %% of the model's cycle, so "
            "right-cycle sample k is model sample (k+50) mod 100) and then "
            "compared with the measured right side. Model outputs are "
            "converted only by `gp_units.h` (`gp_rad_to_deg`, "
            "`gp_moment_per_kg`, `gp_force_to_bw`). Agreement is "
            "`gp_agreement_compute` over all %d "
            "samples: RMSE, rRMSE = RMSE / (max − min of the measured curve) "
            "(the paper's eq. 18), rRMSE after removing the mean difference, "
            "and Pearson's ρ. *Bias* is mean(predicted − measured). *Best "
            "lag* is a diagnostic: the circular delay of the prediction, in "
            "%% of the cycle, that maximises ρ (positive: the prediction runs "
            "early), with that ρ.\n\n",
            NS, NS);
    fprintf(f,
            "**Sign conventions of the measurements.** Compared as: hip and "
            "knee flexion angle + = flexion (deg); net internal joint "
            "moments, hip and knee + = extensor, ankle + = plantarflexor "
            "(N·m/kg); GRF = force of the ground on the foot, vertical + = "
            "up, anterior-posterior + = forward (propulsive), in body "
            "weights.");
    if (ds[DS_FUKUCHI].present)
        fprintf(f, " %s: its CSV columns are already in these conventions "
                   "and units (moments N·m/kg, `*_BW` GRF columns).",
                DATASET_NAME[DS_FUKUCHI]);
    if (ds[DS_OPENSIM].present)
        fprintf(f, " %s: converted here from OpenSim's native columns: "
                   "`hip_flexion` (+ = flexion) kept; `knee_angle` (+ = "
                   "extension) negated; `hip_flexion_moment` (+ = flexor) "
                   "negated; `knee_angle_moment` (+ = extensor) kept; "
                   "`ankle_angle_moment` (+ = dorsiflexor) negated; moments "
                   "N·m / body mass; GRF (on the foot, + up, + anterior, N) "
                   "kept and divided by M g (g = 9.80665 m/s²). The result must "
                   "agree with the files' own converted columns (the inputs "
                   "cross-check says by how much).",
                DATASET_NAME[DS_OPENSIM]);
    fprintf(f, "\n\n");
    fprintf(f,
            "**Hip angle convention.** The model's hip angle is the thigh's "
            "angle from the vertical (its pelvis is upright); the labs' "
            "(Fukuchi's Visual3D angle, OpenSim's `hip_flexion` coordinate) "
            "is the thigh relative to the pelvis, and the pelvis is tilted "
            "in walking (Fukuchi's forward by roughly 10°). The levels "
            "therefore differ by the tilt of each lab's pelvis frame while "
            "the shapes can agree.");
    if (ds[DS_OPENSIM].present)
        fprintf(f, " That offset depends on the lab: the model's hip angle "
                   "lies below Fukuchi's but above OpenSim's (the *bias* "
                   "column), whose model pelvis frame is tilted the other "
                   "way in this trial (OpenSim's `pelvis_tilt` coordinate is "
                   "positive throughout).");
    fprintf(f, " The offset-removed rRMSE column is the fairer measure of "
               "the hip angle.\n\n");

    fprintf(f, "## Inputs\n\n");
    fprintf(f, "| condition | data set | subject | trial | treadmill speed "
               "[m/s] | leg length [m] | body mass [kg] | height [m] | "
               "cadence [steps/min] | cadence [strides/s] | model period [s] "
               "| inputs cross-check |\n");
    fprintf(f, "|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
    for (size_t i = 0; i < nc; i++) {
        char sp[32], ht[32];
        fmt_num(sp, sizeof sp, c[i].speed_m_s, 2);
        fmt_num(ht, sizeof ht, c[i].height_m, 3);
        fprintf(f, "| %s | %s | %s | %s | %s | %.3f | %.2f | %s | %.3f | %.4f "
                   "| %.4f | %s |\n",
                c[i].id, DATASET_NAME[c[i].ds], c[i].subject_s, c[i].cond, sp,
                c[i].leg_m, c[i].mass_kg, ht, c[i].cadence_spm,
                c[i].cadence_sps, c[i].run[def].period_s, c[i].crosscheck);
    }

    fprintf(f, "\n## Summary\n\n");
    fprintf(f, "Mean over all %s × 2 sides, every condition and side "
               "weighing the same, beside the paper's figures (Zhao et al. "
               "2026, Tables 2-4: mean over its 4 test subjects; its "
               "measurement and processing differ from these data sets).\n\n",
            what);
    md_summary_table(f, c, nc, def, DS_COUNT);

    fprintf(f, "\n## Summary per data set\n\n");
    fprintf(f, "The same means over the conditions of each data set on its "
               "own.\n");
    for (int d = 0; d < DS_COUNT; d++) {
        size_t n = count_ds(c, nc, (dataset_kind)d);
        if (n == 0)
            continue;
        fprintf(f, "\n### %s: %zu condition%s × 2 sides\n\n", DATASET_NAME[d],
                n, n == 1 ? "" : "s");
        md_summary_table(f, c, nc, def, (dataset_kind)d);
    }

    fprintf(f, "\n## Cycle means of the total GRF\n\n");
    fprintf(f, "Both feet summed over one period (samples 0..99 of the left "
               "cycle; the measured right foot shifted by 50 samples into the "
               "left cycle first), in body weights. Steady walking on a "
               "treadmill at constant speed implies a vertical mean of 1 BW and "
               "an AP mean of 0; the model's means are `mean_grf_vertical_N` and "
               "`mean_grf_anterior_N` over M g, and a gap says where its phases "
               "do not join.\n\n");
    fprintf(f, "| condition | measured vertical [BW] | measured AP [BW] |");
    for (size_t var = 0; var < NMODEL; var++)
        fprintf(f, " %s%s vertical [BW] | %s%s AP [BW] |",
                row_name(var),
                var == (size_t)def ? " (default)" : "",
                row_name(var),
                var == (size_t)def ? " (default)" : "");
    fprintf(f, "\n|---|---:|---:|");
    for (size_t var = 0; var < NMODEL; var++)
        fprintf(f, "---:|---:|");
    fprintf(f, "\n");
    for (size_t i = 0; i < nc; i++) {
        fprintf(f, "| %s | %.3f | %.4f |", c[i].id, c[i].meas_mean_v_bw,
                c[i].meas_mean_ap_bw);
        for (size_t var = 0; var < NMODEL; var++) {
            char a[32], b[32];
            fmt_num(a, sizeof a, c[i].run[var].mean_v_bw, 3);
            fmt_num(b, sizeof b, c[i].run[var].mean_ap_bw, 4);
            fprintf(f, " %s | %s |", a, b);
        }
        fprintf(f, "\n");
    }

    fprintf(f, "\n## Model checks\n\n");
    fprintf(f, "Two properties the model must have whatever its accuracy, "
               "as fractions of the measured curve's range (largest over the "
               "seven variables): *symmetry*, the largest |right side in its "
               "own cycle − left side| over samples 0..99 (0: the right side "
               "is the left one shifted by half a cycle); *closure*, |sample "
               "100 − sample 0| of the left side (0: the cycle closes; sample "
               "100 is the next left heel strike).\n\n");
    fprintf(f, "| condition | variant | symmetry | closure | worst closure |\n");
    fprintf(f, "|---|---|---:|---:|---|\n");
    for (size_t i = 0; i < nc; i++)
        for (size_t var = 0; var < NMODEL; var++) {
            const variant_run *r = &c[i].run[var];
            char a[32], b[32];
            fmt_check(a, sizeof a, r->asymmetry);
            fmt_check(b, sizeof b, r->closure);
            fprintf(f, "| %s | %s | %s | %s | %s |\n", c[i].id,
                    row_name(var), a, b,
                    r->closure >= 1e-9 ? VARS[r->closure_var].title : "");
        }

    fprintf(f, "\n## Per variable, condition and side\n\n");
    for (size_t v = 0; v < NVAR; v++) {
        fprintf(f, "### %s [%s]\n\n", VARS[v].title, VARS[v].unit);
        fprintf(f, "Paper: rRMSE %.2f %%, ρ %.2f.\n\n", VARS[v].paper_rrmse_pct,
                VARS[v].paper_rho);
        fprintf(f, "| condition | side | variant | RMSE [%s] | bias [%s] | "
                   "rRMSE %% | rRMSE offset removed %% | ρ | best lag %% | ρ "
                   "at best lag |\n",
                VARS[v].unit, VARS[v].unit);
        fprintf(f, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
        for (size_t i = 0; i < nc; i++)
            for (size_t s = 0; s < NSIDE; s++)
                for (size_t var = 0; var < NMODEL; var++) {
                    const variant_run *r = &c[i].run[var];
                    const gp_agreement *a = &r->ag[s][v];
                    char n_note[32] = "";
                    if (a->n != NS)
                        snprintf(n_note, sizeof n_note, " (n = %zu)", a->n);
                    fprintf(f, "| %s | %s | %s%s | %.3f | %.3f | %.1f | %.1f | "
                               "%.2f%s | %+d | %.2f |\n",
                            c[i].id, SIDE_NAME[s],
                            row_name(var),
                            var == (size_t)def ? " (default)" : "", a->rmse,
                            a->mean_difference, 100.0 * a->rrmse,
                            100.0 * a->rrmse_offset_removed, a->rho, n_note,
                            r->best_lag[s][v], r->best_rho[s][v]);
                }
        fprintf(f, "\n");
    }

    fprintf(f, "## Figures\n\n");
    fprintf(f, "Left side in the left cycle: measured (solid black), the "
               "measured right side in its own cycle for the between-sides "
               "spread (solid grey), predicted by the default variant "
               "(dashed) and by the other variants (dotted).\n\n");
    for (size_t i = 0; i < nc; i++)
        fprintf(f, "- [%s](figures/%s.svg)\n", c[i].id, c[i].id);
    fprintf(f, "\n");
    for (size_t i = 0; i < nc; i++)
        fprintf(f, "![%s](figures/%s.svg)\n\n", c[i].id, c[i].id);

    return vd_replace_with_tmp(f, tmp, path, err, VD_ERR_LEN);
}

/** --dump: one CSV per condition of measured and predicted curves, each side
 *  in its own cycle, in the comparison units (for looking at the numbers). */
static int write_dump(const condition *c, const char *dir, char *err)
{
    char path[4096];
    if ((size_t)snprintf(path, sizeof path, "%s/%s_compared.csv", dir, c->id) >=
        sizeof path) {
        vd_errorf(err, VD_ERR_LEN, "%s: path too long", dir);
        return -1;
    }
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        vd_errorf(err, VD_ERR_LEN, "%s: cannot create: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "own_cycle_pct");
    for (size_t s = 0; s < NSIDE; s++)
        for (size_t v = 0; v < NVAR; v++) {
            fprintf(f, ",%s_%s_measured", SIDE_NAME[s], VARS[v].column);
            for (size_t var = 0; var < NMODEL; var++)
                fprintf(f, ",%s_%s_%s", SIDE_NAME[s], VARS[v].column,
                        row_name(var));
        }
    fprintf(f, "\n");
    for (size_t k = 0; k < NS; k++) {
        fprintf(f, "%zu", k);
        for (size_t s = 0; s < NSIDE; s++)
            for (size_t v = 0; v < NVAR; v++) {
                fprintf(f, ",%.6g", c->meas[s][v][k]);
                for (size_t var = 0; var < NMODEL; var++)
                    fprintf(f, ",%.6g", c->run[var].pred[s][v][k]);
            }
        fprintf(f, "\n");
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) {
        vd_errorf(err, VD_ERR_LEN, "%s: write error", path);
        return -1;
    }
    return 0;
}

/* ---- main ---------------------------------------------------------------- */

static int make_dir(const char *path, char *err)
{
    if (mkdir(path, 0777) != 0 && errno != EEXIST) {
        vd_errorf(err, VD_ERR_LEN, "%s: cannot create directory: %s", path,
                  strerror(errno));
        return -1;
    }
    return 0;
}

/** The last component of a folder path ("../shared/data/x/" -> "x"). */
static void folder_name(const char *dir, char *out, size_t len)
{
    size_t n = strlen(dir);
    while (n > 1 && dir[n - 1] == '/')
        n--;
    size_t b = n;
    while (b > 0 && dir[b - 1] != '/')
        b--;
    snprintf(out, len, "%.*s", (int)(n - b), dir + b);
}

/* ---- the accuracy sentence the API and the page show ----------------------- */

/** Mean over the Zhao model's seven variables of row's rRMSE (hip angle
 *  with the offset removed, as in the tables) on data set `only`. */
static double mean_rrmse(const condition *c, size_t nc, size_t row, dataset_kind only)
{
    double s = 0.0;
    for (size_t v = 0; v < NVAR; v++) {
        const summary sm = summarize_ds(c, nc, row, v, only);
        s += v == 0 ? sm.rrmse_off : sm.rrmse;
    }
    return 100.0 * s / NVAR;
}

/** api/model_accuracy.c: one sentence per model of the table, from the
 *  figures of this run (make validate writes it; make test checks it). */
static int write_accuracy(const char *path, const condition *c, size_t nc, char *err)
{
    char tmp[VD_TMP_LEN];
    FILE *f = vd_create_tmp(path, tmp, err, VD_ERR_LEN);
    if (f == NULL)
        return -1;
    const size_t nw = count_ds(c, nc, DS_FUKUCHI);
    fprintf(f, "/* Generated by `make validate` (tests/validation/validate.c\n"
               " * --accuracy-out) from the figures of docs/validation.md; do not edit. */\n"
               "#include \"gp_api.h\"\n\n"
               "const char *gp_api_model_accuracy(gp_model_id id)\n{\n    switch (id) {\n");
    static const struct {
        const char *id;
        size_t row;
    } MODELS[] = {{"GP_MODEL_REFERENCE", ROW_REF}, {"GP_MODEL_ZHAO2026", GP_ZHAO_ROLLOVER}};
    for (size_t m = 0; m < sizeof MODELS / sizeof *MODELS; m++) {
        fprintf(f, "    case %s:\n        return \"Mean rRMSE over 7 variables %.1f %% on %zu "
                   "WBDS conditions of subjects it was not fitted to (normative mean %.1f %%)",
                MODELS[m].id, mean_rrmse(c, nc, MODELS[m].row, DS_FUKUCHI), nw,
                mean_rrmse(c, nc, ROW_MEAN, DS_FUKUCHI));
        if (count_ds(c, nc, DS_OPENSIM) > 0)
            fprintf(f, " and %.1f %% on another lab's subject (mean %.1f %%)",
                    mean_rrmse(c, nc, MODELS[m].row, DS_OPENSIM),
                    mean_rrmse(c, nc, ROW_MEAN, DS_OPENSIM));
        fprintf(f, "%s; docs/validation.md.\";\n",
                MODELS[m].row < NVARIANT ? ", variant rollover" : "");
    }
    fprintf(f, "    default:\n        return \"\";\n    }\n}\n");
    return vd_replace_with_tmp(f, tmp, path, err, VD_ERR_LEN);
}

/* ---- the reference model: observations, leave-one-subject-out fits ------ */

/** A WBDS condition as an observation for gp_reference_fit (SI per kg). */
static int to_observation(const condition *c, gp_reference_obs *o, char *err)
{
    memset(o, 0, sizeof *o);
    o->subject = c->subject;
    o->input = (gp_gait_input){c->leg_m, c->mass_kg, c->cadence_sps};
    /* N/kg per body weight: the inverse of the one BW conversion */
    const double n_per_kg_per_bw = 1.0 / gp_force_to_bw(1.0, 1.0);
    for (size_t s = 0; s < NSIDE; s++)
        for (size_t v = 0; v < NVAR_ALL; v++)
            for (size_t k = 0; k < NS; k++) {
                double x = c->meas[s][v][k];
                if (!isfinite(x)) {
                    if (VARS[v].kind != K_FORCE) {
                        vd_errorf(err, VD_ERR_LEN, "%s: %s %s at %zu %% is not a number",
                                  c->file[0], SIDE_NAME[s], VARS[v].column, k);
                        return -1;
                    }
                    x = 0.0; /* the foot is in the air */
                }
                o->curve[s][v][k] = VARS[v].kind == K_ANGLE    ? gp_deg_to_rad(x)
                                    : VARS[v].kind == K_MOMENT ? x
                                                               : x * n_per_kg_per_bw;
            }
    return 0;
}

/** Fit the normative mean and the reference model on every WBDS condition
 *  of another subject than c[i]'s (all of them for another lab's subject)
 *  and record both predictions of c[i]. */
static int run_fitted(condition *c, size_t i, const gp_reference_obs *obs,
                      size_t nobs, void *storage, size_t bytes, char *err)
{
    gp_reference_obs *train = calloc(nobs, sizeof *train);
    if (train == NULL) {
        vd_errorf(err, VD_ERR_LEN, "out of memory");
        return -1;
    }
    size_t n = 0;
    for (size_t j = 0; j < nobs; j++)
        if (c[i].ds != DS_FUKUCHI || obs[j].subject != c[i].subject)
            train[n++] = obs[j];
    static const gp_reference_fit_options how[2] = {
        {GP_REF_SCALE_PER_KG, 1}, /* ROW_MEAN */
        {GP_REF_SCALE_HOF, 0},    /* ROW_REF */
    };
    int rc = 0;
    for (size_t m = 0; m < 2 && rc == 0; m++) {
        gp_reference_coef coef;
        gp_gait_result res;
        gp_field_error fe;
        const gp_gait_input in = {c[i].leg_m, c[i].mass_kg, c[i].cadence_sps};
        gp_status st = gp_reference_fit(train, n, &how[m], &coef);
        if (st == GP_OK)
            st = gp_gait_result_bind(&res, storage, bytes, NS);
        if (st == GP_OK)
            st = gp_reference_predict(&coef, &in, NS, &res, &fe);
        if (st != GP_OK) {
            vd_errorf(err, VD_ERR_LEN, "%s: %s fitted on %zu conditions: %s", c[i].id,
                      row_name(ROW_MEAN + m), n, gp_strerror(st));
            rc = -1;
        } else {
            rc = record_run(&c[i], ROW_MEAN + m, &res, err);
        }
    }
    free(train);
    return rc;
}

static void put_matrix(FILE *f, const char *name, const double (*x)[GP_REF_KNOTS])
{
    fprintf(f, "    .%s = {\n", name);
    for (size_t s = 0; s < GP_REF_SERIES; s++) {
        fprintf(f, "        {");
        for (size_t k = 0; k < GP_REF_KNOTS; k++)
            fprintf(f, "%s%.17g,", k % 4 == 0 ? "\n            " : " ", x[s][k]);
        fprintf(f, "},\n");
    }
    fprintf(f, "    },\n");
}

static const gp_reference_fit_options MODEL_FIT = {GP_REF_SCALE_HOF, 0};

/** make fit-reference: fit on every WBDS condition and write the C table. */
static int write_reference_table(const char *path, const gp_reference_obs *obs, size_t n,
                                 const dataset *ds, const condition *c, char *err)
{
    gp_reference_coef k;
    gp_status st = gp_reference_fit(obs, n, &MODEL_FIT, &k);
    if (st != GP_OK) {
        vd_errorf(err, VD_ERR_LEN, "gp_reference_fit: %s", gp_strerror(st));
        return -1;
    }
    char tmp[VD_TMP_LEN];
    FILE *f = vd_create_tmp(path, tmp, err, VD_ERR_LEN);
    if (f == NULL)
        return -1;
    fprintf(f, "/* Generated by `make fit-reference` (tests/validation/validate.c\n"
               " * --write-reference-table) from the measured files named in the\n"
               " * provenance below; do not edit. `make test` refits and compares. */\n"
               "#include <math.h>\n\n#include \"gp_reference.h\"\n\n"
               "static const gp_reference_coef table = {\n");
    fprintf(f, "    .scaling = %s,\n", k.scaling == GP_REF_SCALE_HOF ? "GP_REF_SCALE_HOF"
                                                                    : "GP_REF_SCALE_PER_KG");
    fprintf(f, "    .observations = %zu,\n    .subjects = %zu,\n", k.observations, k.subjects);
    fprintf(f, "    .x_mean = %.17g,\n    .x_min = %.17g,\n    .x_max = %.17g,\n", k.x_mean,
            k.x_min, k.x_max);
    fprintf(f, "    .lambda = {");
    for (size_t s = 0; s < GP_REF_SERIES; s++)
        if (isinf(k.lambda[s]))
            fprintf(f, "%sINFINITY", s ? ", " : "");
        else
            fprintf(f, "%s%.17g", s ? ", " : "", k.lambda[s]);
    fprintf(f, "},\n");
    put_matrix(f, "mean", (const double (*)[GP_REF_KNOTS])k.mean);
    put_matrix(f, "slope", (const double (*)[GP_REF_KNOTS])k.slope);
    put_matrix(f, "resid_sd", (const double (*)[GP_REF_KNOTS])k.resid_sd);
    fprintf(f, "    .band_multiplier = %.17g,\n};\n\n", k.band_multiplier);
    fprintf(f, "const gp_reference_coef *gp_reference_builtin(void)\n{\n    return &table;\n}\n\n");
    fprintf(f, "const char *gp_reference_builtin_provenance(void)\n{\n    return \"Fitted on %zu "
               "conditions of %zu subjects of Fukuchi CA, Fukuchi RK, Duarte M (2018), "
               "PeerJ 6:e4640, doi:10.6084/m9.figshare.5722711, CC BY 4.0: meta.json "
               "%016llx",
            k.observations, k.subjects, (unsigned long long)ds[DS_FUKUCHI].meta_fnv);
    for (size_t i = 0; i < n; i++)
        fprintf(f, ", %s %016llx", c[i].file[0], (unsigned long long)c[i].fnv[0]);
    fprintf(f, "\";\n}\n");
    if (vd_replace_with_tmp(f, tmp, path, err, VD_ERR_LEN) != 0)
        return -1;
    printf("wrote %s: %zu conditions of %zu subjects\n", path, k.observations, k.subjects);
    return 0;
}

/* Agreement of two fitted values: the table prints 17 significant digits,
 * which read back exactly, so only a different floating-point evaluation
 * (another compiler or libm) can move a value; 1e-12 relative allows that
 * and nothing else (a change of data or method moves values by far more). */
static int same_value(double a, double b)
{
    if (isinf(a) || isinf(b))
        return a == b;
    return fabs(a - b) <= 1e-12 * fmax(1.0, fmax(fabs(a), fabs(b)));
}

/** make test: refit and compare with the compiled-in table. */
static int check_reference_table(const gp_reference_obs *obs, size_t n, char *err)
{
    gp_reference_coef k;
    const gp_reference_coef *b = gp_reference_builtin();
    gp_status st = gp_reference_fit(obs, n, &MODEL_FIT, &k);
    if (st != GP_OK) {
        vd_errorf(err, VD_ERR_LEN, "gp_reference_fit: %s", gp_strerror(st));
        return -1;
    }
    size_t bad = 0;
    for (size_t m = 0; m < 3; m++) {
        const double *xa = m == 0 ? &k.mean[0][0] : m == 1 ? &k.slope[0][0] : &k.resid_sd[0][0];
        const double *xb = m == 0 ? &b->mean[0][0] : m == 1 ? &b->slope[0][0] : &b->resid_sd[0][0];
        for (size_t j = 0; j < GP_REF_SERIES * GP_REF_KNOTS; j++)
            bad += (size_t)!same_value(xa[j], xb[j]);
    }
    for (size_t s = 0; s < GP_REF_SERIES; s++)
        bad += (size_t)!same_value(k.lambda[s], b->lambda[s]);
    bad += (size_t)(!same_value(k.x_mean, b->x_mean) + !same_value(k.x_min, b->x_min) +
                    !same_value(k.x_max, b->x_max) +
                    !same_value(k.band_multiplier, b->band_multiplier));
    bad += (size_t)(k.observations != b->observations || k.subjects != b->subjects ||
                    k.scaling != b->scaling);
    if (bad != 0) {
        vd_errorf(err, VD_ERR_LEN, "core/reference/reference_table.c differs from a refit "
                  "of the data in %zu values: run make fit-reference", bad);
        return -1;
    }
    printf("reference table: matches a refit of %zu conditions (%zu subjects)\n", n,
           k.subjects);
    return 0;
}

static void usage(void)
{
    fprintf(stderr, "usage: validate --data DIR [--data-opensim DIR] --out DIR "
                    "[--dump DIR] [--readme README.md]\n"
                    "  reads DIR/meta.json and the CSVs it lists; writes "
                    "OUT/validation.md and OUT/figures/<condition>.svg;\n"
                    "  --data-opensim adds OpenSim's subject01_walk trial "
                    "(DIR/meta.json, DIR/gaitcycle_{left,right}_101pts.csv)\n"
                    "  as one more condition;\n"
                    "  --dump also writes <condition>_compared.csv (measured "
                    "and predicted, each side in its own cycle);\n"
                    "  --readme rewrites the README's generated summary block;\n"
                    "  --write-reference-table FILE fits the reference model on the\n"
                    "  --data conditions and writes its C table (make fit-reference);\n"
                    "  --accuracy-out FILE writes the models' accuracy sentences\n"
                    "  (api/model_accuracy.c) from this run's figures;\n"
                    "  --check-reference-table refits and compares with the\n"
                    "  compiled-in table (exit 1 if they differ)\n");
    exit(2);
}

int main(int argc, char **argv)
{
    const char *data = NULL, *out = NULL, *dump = NULL, *readme = NULL;
    const char *data_opensim = NULL, *table_out = NULL, *accuracy_out = NULL;
    int check_table = 0;
    char err[VD_ERR_LEN] = "";
    char path[4096];
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--data") == 0 && i + 1 < argc)
            data = argv[++i];
        else if (strcmp(argv[i], "--data-opensim") == 0 && i + 1 < argc)
            data_opensim = argv[++i];
        else if (strcmp(argv[i], "--out") == 0 && i + 1 < argc)
            out = argv[++i];
        else if (strcmp(argv[i], "--dump") == 0 && i + 1 < argc)
            dump = argv[++i];
        else if (strcmp(argv[i], "--readme") == 0 && i + 1 < argc)
            readme = argv[++i];
        else if (strcmp(argv[i], "--write-reference-table") == 0 && i + 1 < argc)
            table_out = argv[++i];
        else if (strcmp(argv[i], "--check-reference-table") == 0)
            check_table = 1;
        else if (strcmp(argv[i], "--accuracy-out") == 0 && i + 1 < argc)
            accuracy_out = argv[++i];
        else
            usage();
    }
    if (data == NULL || (out == NULL && table_out == NULL && !check_table))
        usage();
    if (out == NULL)
        out = ".";
    if (strlen(data) > 3000 || strlen(out) > 3000 ||
        (dump != NULL && strlen(dump) > 3000) ||
        (data_opensim != NULL && strlen(data_opensim) > 3000))
        die("--data, --data-opensim or --out path too long");

    dataset ds[DS_COUNT];
    memset(ds, 0, sizeof ds);
    ds[DS_FUKUCHI].dir = data;
    ds[DS_OPENSIM].dir = data_opensim;
    for (int d = 0; d < DS_COUNT; d++) {
        if (ds[d].dir == NULL)
            continue;
        ds[d].present = 1;
        folder_name(ds[d].dir, ds[d].folder, sizeof ds[d].folder);
        snprintf(path, sizeof path, "%s/meta.json", ds[d].dir);
        if (vd_json_read(path, &ds[d].meta, &ds[d].meta_fnv, err, sizeof err) != 0)
            die(err);
    }
    size_t nfk = 0;
    snprintf(path, sizeof path, "%s/meta.json", data);
    condition *fk = read_meta(&ds[DS_FUKUCHI].meta, path, &nfk, err);
    if (fk == NULL)
        die(err);
    /* the Fukuchi conditions, then (with --data-opensim) the OpenSim one */
    size_t nc = nfk + (size_t)ds[DS_OPENSIM].present;
    condition *c = realloc(fk, nc * sizeof *c);
    if (c == NULL)
        die("out of memory");
    if (ds[DS_OPENSIM].present && read_opensim(&c[nfk], &ds[DS_OPENSIM], err) != 0)
        die(err);

    /* optional cross-check of the Fukuchi inputs against the authors' table */
    vd_table h2a;
    snprintf(path, sizeof path, "%s/subjects_speeds_cadence_h2a.csv", data);
    if (vd_table_read(path, &h2a, err, sizeof err) == 0) {
        snprintf(ds[DS_FUKUCHI].extra_files, sizeof ds[DS_FUKUCHI].extra_files,
                 ", `subjects_speeds_cadence_h2a.csv` %016llx (cross-check only)",
                 (unsigned long long)h2a.fnv1a);
        for (size_t i = 0; i < nfk; i++)
            if (crosscheck(&c[i], &h2a, err) != 0)
                die(err);
        vd_table_free(&h2a);
    } else {
        fprintf(stderr, "validate: note: %s; inputs not cross-checked\n", err);
        for (size_t i = 0; i < nfk; i++)
            snprintf(c[i].crosscheck, sizeof c[i].crosscheck, "not cross-checked");
    }

    size_t bytes = gp_gait_result_bytes(NS);
    void *storage = malloc(bytes);
    if (storage == NULL)
        die("out of memory");
    const size_t def = ROW_REF; /* the default model: docs/reference.md */
    for (size_t var = 0; var < NVARIANT; var++)
        if (gp_zhao_variant_name((gp_zhao_variant)var) == NULL) {
            snprintf(err, sizeof err, "gp_zhao_variant_name(%zu) is NULL", var);
            die(err);
        }

    for (size_t i = 0; i < nfk; i++)
        if (read_measured(&c[i], data, err) != 0)
            die(err);
    gp_reference_obs *obs = calloc(nfk, sizeof *obs);
    if (obs == NULL)
        die("out of memory");
    for (size_t i = 0; i < nfk; i++)
        if (to_observation(&c[i], &obs[i], err) != 0)
            die(err);
    if (table_out != NULL || check_table) {
        int rc = table_out != NULL ? write_reference_table(table_out, obs, nfk, ds, c, err)
                                   : check_reference_table(obs, nfk, err);
        if (rc != 0)
            die(err);
        free(obs);
        free(storage);
        free(c);
        for (int d = 0; d < DS_COUNT; d++)
            vd_json_free(&ds[d].meta);
        return 0;
    }
    for (size_t i = 0; i < nc; i++) {
        for (size_t var = 0; var < NVARIANT; var++)
            if (run_variant(&c[i], (gp_zhao_variant)var, storage, bytes, err) != 0)
                die(err);
        if (run_fitted(c, i, obs, nfk, storage, bytes, err) != 0)
            die(err);
    }
    free(obs);
    free(storage);

    if (make_dir(out, err) != 0)
        die(err);
    snprintf(path, sizeof path, "%s/figures", out);
    if (make_dir(path, err) != 0)
        die(err);
    for (size_t i = 0; i < nc; i++) {
        snprintf(path, sizeof path, "%s/figures/%s.svg", out, c[i].id);
        if (write_figure(&c[i], path, def, err) != 0)
            die(err);
    }
    if (dump != NULL) {
        if (make_dir(dump, err) != 0)
            die(err);
        for (size_t i = 0; i < nc; i++)
            if (write_dump(&c[i], dump, err) != 0)
                die(err);
    }
    snprintf(path, sizeof path, "%s/validation.md", out);
    if (write_md(path, c, nc, ds, def, err) != 0)
        die(err);

    if (accuracy_out != NULL && write_accuracy(accuracy_out, c, nc, err) != 0)
        die(err);
    if (readme != NULL && write_readme_block(readme, c, nc, def, err) != 0)
        die(err);
    print_summary(c, nc, def);
    printf("wrote %s and %zu figures in %s/figures/%s%s\n", path, nc, out,
           readme ? ", and the summary in " : "", readme ? readme : "");
    free(c);
    for (int d = 0; d < DS_COUNT; d++)
        vd_json_free(&ds[d].meta);
    return 0;
}
