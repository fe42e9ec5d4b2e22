/**
 * @file lab_id.c
 * @brief POST /v1/inverse-dynamics: an uploaded walking trial (JSON, CSV or
 *        C3D) -> the hip, knee and ankle torques, joint powers and work of
 *        Boonlupyanan et al. 2026 (gp_boon_run).
 *
 * Every kind of body is turned into the same sagittal trial: hip, knee,
 * ankle and 5th-metatarsal (or toe) positions, x forward and y up [m], and
 * the ground reaction force on the foot and its centre of pressure, at one
 * rate. Leading and trailing frames where a point is missing are dropped; a
 * gap inside the trial is an error naming the point and the frame.
 * Segment parameters: the client's, or de Leva (1996) mass fractions,
 * centre-of-mass fractions and radii of gyration on the lengths measured
 * between the points (docs/api.md "Inverse dynamics").
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <jansson.h>

#include "gp_boon.h"
#include "gp_deleva.h"
#include "gp_lab.h"
#include "gp_lab_api.h"
#include "gp_units.h"
#include "json_body.h"

enum { P_HIP = 0, P_KNEE, P_ANKLE, P_META, NPTS };
static const char *const PT_NAME[NPTS] = {"hip", "knee", "ankle", "meta"};

/** Options of a request, whatever the body. */
typedef struct id_opts {
    double mass_kg;          /**< NAN until given */
    int female;
    char side[8];
    long window;             /**< SG window (odd), 0 = default */
    long order;              /**< -1 = default */
    double contact_N;        /**< NAN = default */
    /* C3D only */
    char label[NPTS][GP_LAB_NAME_MAX];
    long plate;              /**< 1-based; 0 = default 1 */
    gp_lab_axis forward, vertical;
    int have_segments;
    gp_boon_model segments;
} id_opts;

/** The trial in the model's plane. */
typedef struct trial2 {
    size_t n;
    double dt_s, t0_s;
    size_t first_frame;      /**< index in the file of frame 0 here */
    gp_vec2 *pt[NPTS];
    gp_vec2 *grf, *cop;
    double *mz;
} trial2;

static void trial_free(trial2 *t)
{
    for (int i = 0; i < NPTS; i++)
        free(t->pt[i]);
    free(t->grf);
    free(t->cop);
    free(t->mz);
    memset(t, 0, sizeof *t);
}

static gp_status trial_alloc(trial2 *t, size_t n, gp_api_error *err)
{
    memset(t, 0, sizeof *t);
    t->n = n;
    int bad = 0;
    for (int i = 0; i < NPTS; i++)
        bad |= (t->pt[i] = calloc(n, sizeof(gp_vec2))) == NULL;
    bad |= (t->grf = calloc(n, sizeof(gp_vec2))) == NULL;
    bad |= (t->cop = calloc(n, sizeof(gp_vec2))) == NULL;
    bad |= (t->mz = calloc(n, sizeof(double))) == NULL;
    if (bad) {
        trial_free(t);
        gp_api_error_set(err, 500, "internal", NULL, "out of memory for %zu frames", n);
        return GP_ESIZE;
    }
    return GP_OK;
}

/* ---- options ------------------------------------------------------------ */

static int parse_double(const char *s, double *v)
{
    if (s == NULL || *s == '\0')
        return 0;
    char *end;
    double x = strtod(s, &end);
    if (*end != '\0' || !isfinite(x))
        return 0;
    *v = x;
    return 1;
}

static int parse_axis(const char *s, gp_lab_axis *a)
{
    /* "+x", "-x" or "x"; a '+' in a query string arrives as a space */
    if (s == NULL)
        return 0;
    int neg = s[0] == '-';
    if (s[0] == '+' || s[0] == '-' || s[0] == ' ')
        s++;
    if (strlen(s) != 1)
        return 0;
    int k = s[0] == 'x' || s[0] == 'X' ? 1 : s[0] == 'y' || s[0] == 'Y' ? 2
          : s[0] == 'z' || s[0] == 'Z' ? 3 : 0;
    if (k == 0)
        return 0;
    *a = (gp_lab_axis)(neg ? -k : k);
    return 1;
}

/**
 * One option by name; text is its value as text (query, CSV comment) or
 * NULL with num set (a JSON number). c3d: the C3D-only names are allowed.
 * Returns 1 when handled, 0 for an unknown name, -1 on a bad value (*err).
 */
static int set_option(id_opts *o, const char *key, const char *text, double num, int c3d,
                      gp_api_error *err)
{
    double v = num;
    int is_num = text == NULL ? 1 : parse_double(text, &v);
    if (strcmp(key, "body_mass_kg") == 0) {
        if (!is_num || v < GP_ZHAO_BODY_MASS_MIN_KG || v > GP_ZHAO_BODY_MASS_MAX_KG) {
            gp_api_error_set(err, 422, "out_of_range", key,
                             "body_mass_kg must be a number between %g and %g kg",
                             GP_ZHAO_BODY_MASS_MIN_KG, GP_ZHAO_BODY_MASS_MAX_KG);
            return -1;
        }
        o->mass_kg = v;
        return 1;
    }
    if (strcmp(key, "savgol_window") == 0) {
        if (!is_num || v != floor(v) || v < 5 || v > 101 || fmod(v, 2.0) != 1.0) {
            gp_api_error_set(err, 422, "out_of_range", key,
                             "savgol_window must be an odd whole number of samples, 5 to 101");
            return -1;
        }
        o->window = (long)v;
        return 1;
    }
    if (strcmp(key, "savgol_order") == 0) {
        if (!is_num || v != floor(v) || v < 2 || v > 5) {
            gp_api_error_set(err, 422, "out_of_range", key,
                             "savgol_order must be a whole number from 2 to 5 (accelerations "
                             "need at least 2)");
            return -1;
        }
        o->order = (long)v;
        return 1;
    }
    if (strcmp(key, "contact_N") == 0) {
        if (!is_num || v < 0 || v > 2000) {
            gp_api_error_set(err, 422, "out_of_range", key,
                             "contact_N must be a force between 0 and 2000 N");
            return -1;
        }
        o->contact_N = v;
        return 1;
    }
    if (strcmp(key, "sex") == 0 || strcmp(key, "side") == 0) {
        const int sex = key[1] == 'e';
        const char *a = sex ? "male" : "left", *b = sex ? "female" : "right";
        if (text == NULL || (strcmp(text, a) != 0 && strcmp(text, b) != 0)) {
            gp_api_error_set(err, 422, "invalid_value", key, "%s must be \"%s\" or \"%s\"", key,
                             a, b);
            return -1;
        }
        if (sex)
            o->female = strcmp(text, b) == 0;
        else
            snprintf(o->side, sizeof o->side, "%s", text);
        return 1;
    }
    if (!c3d)
        return 0;
    for (int i = 0; i < NPTS; i++) {
        if (strcmp(key, PT_NAME[i]) == 0) {
            if (text == NULL || *text == '\0' || strlen(text) >= GP_LAB_NAME_MAX) {
                gp_api_error_set(err, 422, "invalid_value", key,
                                 "%s must be the label of a point in POINT:LABELS", key);
                return -1;
            }
            snprintf(o->label[i], sizeof o->label[i], "%s", text);
            return 1;
        }
    }
    if (strcmp(key, "plate") == 0) {
        if (!is_num || v != floor(v) || v < 1 || v > GP_LAB_MAX_PLATES) {
            gp_api_error_set(err, 422, "out_of_range", key,
                             "plate must be a force plate number, 1 to FORCE_PLATFORM:USED");
            return -1;
        }
        o->plate = (long)v;
        return 1;
    }
    if (strcmp(key, "forward_axis") == 0 || strcmp(key, "vertical_axis") == 0) {
        gp_lab_axis a;
        if (!parse_axis(text, &a)) {
            gp_api_error_set(err, 422, "invalid_value", key,
                             "%s must be one of +x, -x, +y, -y, +z, -z (the lab axis)", key);
            return -1;
        }
        if (key[0] == 'f')
            o->forward = a;
        else
            o->vertical = a;
        return 1;
    }
    return 0;
}

static gp_status options_from_kv(id_opts *o, const gp_api_kv *kv, size_t n, int c3d,
                                 gp_api_error *err)
{
    for (size_t i = 0; i < n; i++) {
        const char *val = kv[i].value != NULL ? kv[i].value : "";
        int r = set_option(o, kv[i].key, val, 0, c3d, err);
        if (r < 0)
            return GP_ERANGE;
        if (r == 0) {
            gp_api_error_set(err, 422, "unknown_field", kv[i].key,
                             "unknown query parameter '%.40s'; accepted: body_mass_kg, sex, "
                             "side, savgol_window, savgol_order, contact_N%s",
                             kv[i].key,
                             c3d ? ", hip, knee, ankle, meta, plate, forward_axis, vertical_axis"
                                 : "");
            return GP_EINVAL;
        }
    }
    return GP_OK;
}

/* ---- JSON --------------------------------------------------------------- */

static gp_status json_pairs(const json_t *a, const char *name, size_t n, gp_vec2 *out,
                            int optional_nan, gp_api_error *err)
{
    if (!json_is_array(a) || json_array_size(a) != n) {
        gp_api_error_set(err, 422, "wrong_type", name,
                         "%s must be an array of %zu [x, y] pairs (one per frame of time_s)",
                         name, n);
        return GP_EINVAL;
    }
    for (size_t f = 0; f < n; f++) {
        const json_t *p = json_array_get(a, f);
        double v[2];
        for (size_t k = 0; k < 2; k++) {
            const json_t *x = json_is_array(p) && json_array_size(p) == 2
                                  ? json_array_get(p, k) : NULL;
            if (x != NULL && json_is_number(x)) {
                v[k] = json_number_value(x);
            } else if (x != NULL && json_is_null(x) && optional_nan) {
                v[k] = NAN;
            } else {
                gp_api_error_set(err, 422, "wrong_type", name,
                                 "%s, frame %zu: expected [x, y] with two numbers%s", name, f,
                                 optional_nan ? " (null for a missing value)" : "");
                return GP_EINVAL;
            }
        }
        out[f] = (gp_vec2){v[0], v[1]};
    }
    return GP_OK;
}

static gp_status json_segment(const json_t *seg, const char *name, gp_segment *s,
                              gp_api_error *err)
{
    static const char *const F[4] = {"mass_kg", "length_m", "com_m", "inertia_kg_m2"};
    double v[4];
    const json_t *o = json_object_get(seg, name);
    for (int i = 0; i < 4; i++) {
        const json_t *x = json_is_object(o) ? json_object_get(o, F[i]) : NULL;
        if (x == NULL || !json_is_number(x)) {
            gp_api_error_set(err, 422, "missing_field", name,
                             "segments.%s.%s must be a number (segments gives thigh, shank and "
                             "foot, each with mass_kg, length_m, com_m, inertia_kg_m2)",
                             name, F[i]);
            return GP_EINVAL;
        }
        v[i] = json_number_value(x);
    }
    *s = (gp_segment){v[0], v[1], v[2], v[3]};
    return GP_OK;
}

static gp_status from_json(const char *body, size_t len, id_opts *o, trial2 *t,
                           gp_api_error *err)
{
    json_t *root = gp_api_json_load(body, len, 1, err);
    if (root == NULL)
        return GP_EINVAL;
    gp_status st = GP_EINVAL;
    if (!json_is_object(root)) {
        gp_api_error_set(err, 422, "invalid_body", NULL, "the body must be a JSON object");
        goto done;
    }
    static const char *const ARRAYS[] = {"time_s", "hip_m", "knee_m", "ankle_m", "meta_m",
                                         "grf_N", "cop_m", "free_moment_Nm", "segments",
                                         "rate_hz"};
    const char *key;
    json_t *val;
    json_object_foreach(root, key, val) {
        int known = 0;
        for (size_t i = 0; i < sizeof ARRAYS / sizeof ARRAYS[0]; i++)
            known |= strcmp(key, ARRAYS[i]) == 0;
        if (known)
            continue;
        int r = set_option(o, key, json_is_string(val) ? json_string_value(val) : NULL,
                           json_is_number(val) ? json_number_value(val) : (double)NAN, 0, err);
        if (r < 0)
            goto done;
        if (r == 0) {
            gp_api_error_set(err, 422, "unknown_field", key,
                             "unknown field '%.40s'; see docs/api.md (inverse dynamics)", key);
            goto done;
        }
    }
    const json_t *time = json_object_get(root, "time_s");
    const json_t *rate = json_object_get(root, "rate_hz");
    const json_t *hip = json_object_get(root, "hip_m");
    if (!json_is_array(hip) || json_array_size(hip) < 1) {
        gp_api_error_set(err, 422, "missing_field", "hip_m",
                         "hip_m, knee_m, ankle_m, meta_m, grf_N and cop_m are required: arrays "
                         "of [x, y] per frame, x forward and y up");
        goto done;
    }
    size_t n = json_array_size(hip);
    if (n > GP_LAB_API_MAX_FRAMES) {
        gp_api_error_set(err, 422, "too_many_frames", "hip_m",
                         "%zu frames; at most %d are accepted", n, GP_LAB_API_MAX_FRAMES);
        goto done;
    }
    if ((st = trial_alloc(t, n, err)) != GP_OK)
        goto done;
    st = GP_EINVAL;
    if ((time == NULL) == (rate == NULL)) {
        gp_api_error_set(err, 422, time == NULL ? "missing_field" : "conflicting_fields",
                         "time_s", "give either time_s (one per frame, evenly spaced) or rate_hz");
        goto done;
    }
    if (rate != NULL) {
        double r = json_is_number(rate) ? json_number_value(rate) : 0;
        if (!(r >= 1.0 && r <= 100000.0)) {
            gp_api_error_set(err, 422, "out_of_range", "rate_hz",
                             "rate_hz must be a number from 1 to 100000");
            goto done;
        }
        t->dt_s = 1.0 / r;
    } else {
        if (!json_is_array(time) || json_array_size(time) != n || n < 2) {
            gp_api_error_set(err, 422, "wrong_type", "time_s",
                             "time_s must be an array of %zu numbers (one per frame)", n);
            goto done;
        }
        double t0 = json_number_value(json_array_get(time, 0));
        double t1 = json_number_value(json_array_get(time, n - 1));
        t->dt_s = (t1 - t0) / (double)(n - 1);
        t->t0_s = t0;
        for (size_t f = 0; f < n; f++) {
            const json_t *x = json_array_get(time, f);
            double want = t0 + (double)f * t->dt_s;
            if (!json_is_number(x) || !(t->dt_s > 0) ||
                fabs(json_number_value(x) - want) > 0.01 * t->dt_s) {
                gp_api_error_set(err, 422, "uneven_time", "time_s",
                                 "time_s, frame %zu: not a number on an evenly spaced, "
                                 "increasing time axis (step %g s)",
                                 f, t->dt_s);
                goto done;
            }
        }
    }
    for (int i = 0; i < NPTS; i++) {
        char name[16];
        snprintf(name, sizeof name, "%s_m", PT_NAME[i]);
        if ((st = json_pairs(json_object_get(root, name), name, n, t->pt[i], 1, err)) != GP_OK)
            goto done;
    }
    if ((st = json_pairs(json_object_get(root, "grf_N"), "grf_N", n, t->grf, 0, err)) != GP_OK ||
        (st = json_pairs(json_object_get(root, "cop_m"), "cop_m", n, t->cop, 1, err)) != GP_OK)
        goto done;
    st = GP_EINVAL;
    const json_t *mz = json_object_get(root, "free_moment_Nm");
    if (mz != NULL) {
        if (!json_is_array(mz) || json_array_size(mz) != n) {
            gp_api_error_set(err, 422, "wrong_type", "free_moment_Nm",
                             "free_moment_Nm must be an array of %zu numbers", n);
            goto done;
        }
        for (size_t f = 0; f < n; f++) {
            const json_t *x = json_array_get(mz, f);
            if (!json_is_number(x)) {
                gp_api_error_set(err, 422, "wrong_type", "free_moment_Nm",
                                 "free_moment_Nm, frame %zu: not a number", f);
                goto done;
            }
            t->mz[f] = json_number_value(x);
        }
    }
    const json_t *seg = json_object_get(root, "segments");
    if (seg != NULL) {
        if ((st = json_segment(seg, "thigh", &o->segments.thigh, err)) != GP_OK ||
            (st = json_segment(seg, "shank", &o->segments.shank, err)) != GP_OK ||
            (st = json_segment(seg, "foot", &o->segments.foot, err)) != GP_OK)
            goto done;
        o->have_segments = 1;
    }
    st = GP_OK;
done:
    json_decref(root);
    return st;
}

/* ---- CSV (and .mot/.sto tables) ------------------------------------------ */

static void lab_error_to_api(const gp_lab_error *le, const char *what, gp_api_error *err)
{
    char line[400];
    gp_lab_error_format(le, line, sizeof line);
    const char *field = le->parameter[0] ? le->parameter : le->column[0] ? le->column : NULL;
    gp_api_error_set(err, le->status == GP_ESIZE && strstr(le->message, "memory") ? 500 : 422,
                     "invalid_file", field, "%s: %s", what, line);
}

/** Column "<base>_<u>" with u one of m, cm, mm (or exactly `force` for N). */
static long table_col_len(const gp_lab_table *tb, const char *base, double *scale)
{
    static const struct { const char *s; double f; } U[] = {{"m", 1.0}, {"cm", 0.01},
                                                            {"mm", 0.001}};
    char name[96];
    for (size_t i = 0; i < 3; i++) {
        snprintf(name, sizeof name, "%s_%s", base, U[i].s);
        long c = gp_lab_table_col(tb, name);
        if (c >= 0) {
            *scale = U[i].f;
            return c;
        }
    }
    return -1;
}

static gp_status csv_column(const gp_lab_table *tb, const char *base, int length, long *col,
                            double *scale, gp_api_error *err)
{
    *scale = 1.0;
    *col = length ? table_col_len(tb, base, scale) : gp_lab_table_col(tb, base);
    if (*col < 0) {
        gp_api_error_set(err, 422, "missing_column", base,
                         "the CSV has no column %s%s (columns: time_s, hip_x_m, hip_y_m, knee_*, "
                         "ankle_*, meta_*, grf_x_N, grf_y_N, cop_x_m, cop_y_m; lengths in m, cm "
                         "or mm)",
                         base, length ? "_m (or _cm, _mm)" : "");
        return GP_ESIZE;
    }
    return GP_OK;
}

static gp_status from_csv(const void *body, size_t len, id_opts *o, trial2 *t,
                          gp_api_error *err)
{
    gp_lab_table *tb = NULL;
    gp_lab_error le;
    memset(&le, 0, sizeof le);
    if (gp_lab_table_parse(body, len, &tb, &le) != GP_OK) {
        lab_error_to_api(&le, "CSV", err);
        return GP_ERANGE;
    }
    gp_status st = GP_ERANGE;
    /* "# key=value" comments carry options (the query string wins). */
    for (size_t k = 0; k < tb->n_keys; k++) {
        id_opts tmp = *o;
        int r = set_option(&tmp, tb->keys[k], tb->key_values[k], 0, 0, err);
        if (r < 0)
            goto done;
        if (r > 0 && (strcmp(tb->keys[k], "body_mass_kg") != 0 || isnan(o->mass_kg)))
            *o = tmp;
    }
    long tc = gp_lab_table_col(tb, "time_s");
    if (tc < 0)
        tc = gp_lab_table_col(tb, "time");
    if (tc < 0) {
        gp_api_error_set(err, 422, "missing_column", "time_s",
                         "the CSV has no time_s column (time in seconds, evenly spaced)");
        goto done;
    }
    size_t n = tb->n_rows;
    if (n < 2 || n > GP_LAB_API_MAX_FRAMES) {
        gp_api_error_set(err, 422, "out_of_range", NULL,
                         "the CSV has %zu rows; between 2 and %d frames are accepted", n,
                         GP_LAB_API_MAX_FRAMES);
        goto done;
    }
    long col[NPTS + 2][2];
    double scale[NPTS + 2][2];
    for (int i = 0; i < NPTS + 2; i++) {
        for (int k = 0; k < 2; k++) {
            char base[32];
            if (i < NPTS)
                snprintf(base, sizeof base, "%s_%c", PT_NAME[i], "xy"[k]);
            else if (i == NPTS)
                snprintf(base, sizeof base, "grf_%c_N", "xy"[k]);
            else
                snprintf(base, sizeof base, "cop_%c", "xy"[k]);
            if ((st = csv_column(tb, base, i != NPTS, &col[i][k], &scale[i][k], err)) != GP_OK)
                goto done;
        }
    }
    st = GP_ERANGE;
    long mzc = gp_lab_table_col(tb, "free_moment_Nm");
    if ((st = trial_alloc(t, n, err)) != GP_OK)
        goto done;
    st = GP_ERANGE;
    const double *d = tb->data;
    const size_t nc = tb->n_cols;
    double t0 = d[(size_t)tc], t1 = d[(n - 1) * nc + (size_t)tc];
    t->dt_s = (t1 - t0) / (double)(n - 1);
    t->t0_s = t0;
    for (size_t f = 0; f < n; f++) {
        double tv = d[f * nc + (size_t)tc];
        if (!isfinite(tv) || !(t->dt_s > 0) ||
            fabs(tv - (t0 + (double)f * t->dt_s)) > 0.01 * t->dt_s) {
            gp_api_error_set(err, 422, "uneven_time", tb->col_names[tc],
                             "column %s, frame %zu: time is missing or not evenly spaced "
                             "(step %g s)",
                             tb->col_names[tc], f, t->dt_s);
            goto done;
        }
        for (int i = 0; i < NPTS + 2; i++) {
            double v[2];
            for (int k = 0; k < 2; k++)
                v[k] = d[f * nc + (size_t)col[i][k]] * scale[i][k];
            gp_vec2 p = {v[0], v[1]};
            if (i < NPTS)
                t->pt[i][f] = p;
            else if (i == NPTS)
                t->grf[f] = p;
            else
                t->cop[f] = p;
        }
        if (mzc >= 0)
            t->mz[f] = d[f * nc + (size_t)mzc];
        if (!isfinite(t->grf[f].x) || !isfinite(t->grf[f].y) || !isfinite(t->mz[f])) {
            const char *cn = !isfinite(t->grf[f].x) ? tb->col_names[col[NPTS][0]]
                           : !isfinite(t->grf[f].y) ? tb->col_names[col[NPTS][1]]
                                                    : tb->col_names[mzc];
            gp_api_error_set(err, 422, "missing_value", cn,
                             "column %s, frame %zu: the force is missing (write 0 off the plate)",
                             cn, f);
            goto done;
        }
    }
    st = GP_OK;
done:
    gp_lab_table_free(tb);
    return st;
}

/* ---- C3D ---------------------------------------------------------------- */

static double axis_of(const double *v3, gp_lab_axis a)
{
    int k = a < 0 ? -(int)a : (int)a;
    return (a < 0 ? -1.0 : 1.0) * v3[k - 1];
}

static gp_status from_c3d(const void *body, size_t len, id_opts *o, trial2 *t,
                          gp_api_error *err)
{
    for (int i = 0; i < NPTS; i++) {
        if (o->label[i][0] == '\0') {
            gp_api_error_set(err, 422, "missing_field", PT_NAME[i],
                             "a C3D upload names its points in the query: hip=, knee=, ankle=, "
                             "meta= (labels in POINT:LABELS, e.g. RHJC, RKJC, RAJC, RTOE)");
            return GP_EINVAL;
        }
    }
    gp_lab_c3d *c = NULL;
    gp_lab_error le;
    memset(&le, 0, sizeof le);
    if (gp_lab_c3d_parse(body, len, NULL, &c, &le) != GP_OK) {
        lab_error_to_api(&le, "C3D", err);
        return GP_ERANGE;
    }
    gp_status st = GP_ERANGE;
    gp_lab_forces *fa = NULL;
    const gp_lab_markers *m = c->markers;
    gp_lab_axis vert = o->vertical != GP_LAB_AXIS_UNKNOWN ? o->vertical : m->frame.vertical;
    gp_lab_axis fwd = o->forward != GP_LAB_AXIS_UNKNOWN ? o->forward : m->frame.forward;
    if (vert == GP_LAB_AXIS_UNKNOWN) {
        gp_api_error_set(err, 422, "missing_field", "vertical_axis",
                         "POINT:Y_SCREEN is absent, so the vertical axis is unknown: give "
                         "vertical_axis= (e.g. +z)");
        goto done;
    }
    if (fwd == GP_LAB_AXIS_UNKNOWN) {
        gp_api_error_set(err, 422, "missing_field", "forward_axis",
                         "a C3D file does not say which way the subject walks (POINT:X_SCREEN "
                         "is a display choice): give forward_axis= (+x, -x, +y or -y)");
        goto done;
    }
    if (fwd == vert || fwd == -vert) {
        gp_api_error_set(err, 422, "invalid_value", "forward_axis",
                         "forward_axis and vertical_axis must be different axes");
        goto done;
    }
    long idx[NPTS];
    for (int i = 0; i < NPTS; i++) {
        idx[i] = gp_lab_markers_find(m, o->label[i]);
        if (idx[i] < 0 || (m->kind != NULL && m->kind[idx[i]] != GP_LAB_POINT_MARKER)) {
            gp_api_error_set(err, 422, "unknown_point", PT_NAME[i],
                             "%s=%s: POINT:LABELS has no marker of that label (%zu points)",
                             PT_NAME[i], o->label[i], m->n_markers);
            goto done;
        }
    }
    if (c->forces == NULL || c->forces->n_plates == 0) {
        gp_api_error_set(err, 422, "invalid_file", "FORCE_PLATFORM:USED",
                         "C3D: FORCE_PLATFORM:USED is 0 or absent: no ground reaction force");
        goto done;
    }
    size_t plate = o->plate > 0 ? (size_t)o->plate : 1;
    if (plate > c->forces->n_plates) {
        gp_api_error_set(err, 422, "out_of_range", "plate",
                         "plate=%zu but FORCE_PLATFORM:USED is %zu", plate,
                         c->forces->n_plates);
        goto done;
    }
    size_t per = c->analog->per_frame > 0 ? c->analog->per_frame : 1;
    if (gp_lab_forces_average(c->forces, per, &fa, &le) != GP_OK) {
        lab_error_to_api(&le, "C3D forces", err);
        goto done;
    }
    size_t n = m->n_frames < fa->n_samples ? m->n_frames : fa->n_samples;
    if (n < 2 || n > GP_LAB_API_MAX_FRAMES || !(m->rate_hz > 0)) {
        gp_api_error_set(err, 422, "invalid_file", "POINT:FRAMES",
                         "C3D: %zu frames at POINT:RATE %g Hz; 2 to %d frames are accepted", n,
                         m->rate_hz, GP_LAB_API_MAX_FRAMES);
        goto done;
    }
    if ((st = trial_alloc(t, n, err)) != GP_OK)
        goto done;
    st = GP_ERANGE;
    t->dt_s = 1.0 / m->rate_hz;
    t->t0_s = m->time_s[0];
    const gp_lab_plate *pl = &fa->plates[plate - 1];
    for (size_t f = 0; f < n; f++) {
        for (int i = 0; i < NPTS; i++) {
            const double *v = &m->xyz_m[(f * m->n_markers + (size_t)idx[i]) * 3];
            t->pt[i][f] = (gp_vec2){axis_of(v, fwd), axis_of(v, vert)};
        }
        const double *fv = &pl->force_n[f * 3], *cv = &pl->cop_m[f * 3];
        t->grf[f] = (gp_vec2){axis_of(fv, fwd), axis_of(fv, vert)};
        t->cop[f] = (gp_vec2){axis_of(cv, fwd), axis_of(cv, vert)};
        if (!isfinite(t->grf[f].x) || !isfinite(t->grf[f].y)) {
            gp_api_error_set(err, 422, "invalid_file", "FORCE_PLATFORM:CHANNEL",
                             "C3D: plate %zu has no force at frame %zu (check its analog "
                             "channels)",
                             plate, f);
            goto done;
        }
    }
    st = GP_OK;
done:
    gp_lab_forces_free(fa);
    gp_lab_c3d_free(c);
    return st;
}

/* ---- common ------------------------------------------------------------- */

static int pt_ok(gp_vec2 p) { return isfinite(p.x) && isfinite(p.y); }

/** Drop leading/trailing frames with a missing point; a gap inside: error. */
static gp_status trim(trial2 *t, gp_api_error *err)
{
    size_t a = 0, b = t->n;
    while (a < b && !(pt_ok(t->pt[0][a]) && pt_ok(t->pt[1][a]) && pt_ok(t->pt[2][a]) &&
                      pt_ok(t->pt[3][a])))
        a++;
    while (b > a && !(pt_ok(t->pt[0][b - 1]) && pt_ok(t->pt[1][b - 1]) &&
                      pt_ok(t->pt[2][b - 1]) && pt_ok(t->pt[3][b - 1])))
        b--;
    if (a == b) {
        gp_api_error_set(err, 422, "missing_value", NULL,
                         "no frame has all four points (hip, knee, ankle, meta)");
        return GP_ERANGE;
    }
    for (size_t f = a; f < b; f++)
        for (int i = 0; i < NPTS; i++)
            if (!pt_ok(t->pt[i][f])) {
                gp_api_error_set(err, 422, "missing_value", PT_NAME[i],
                                 "%s, frame %zu: the point is missing inside the trial (frames "
                                 "%zu-%zu have all points); fill the gap or cut the trial",
                                 PT_NAME[i], f, a, b - 1);
                return GP_ERANGE;
            }
    if (a > 0) {
        for (int i = 0; i < NPTS; i++)
            memmove(t->pt[i], t->pt[i] + a, (b - a) * sizeof(gp_vec2));
        memmove(t->grf, t->grf + a, (b - a) * sizeof(gp_vec2));
        memmove(t->cop, t->cop + a, (b - a) * sizeof(gp_vec2));
        memmove(t->mz, t->mz + a, (b - a) * sizeof(double));
    }
    t->first_frame = a;
    t->t0_s += (double)a * t->dt_s;
    t->n = b - a;
    return GP_OK;
}

static double mean_dist(const gp_vec2 *p, const gp_vec2 *q, size_t n)
{
    double s = 0;
    for (size_t f = 0; f < n; f++)
        s += hypot(q[f].x - p[f].x, q[f].y - p[f].y);
    return s / (double)n;
}

static gp_segment deleva(gp_deleva_segment id, int female, double mass, double length,
                         double com_fraction_override)
{
    const gp_deleva_row *r = gp_deleva_table(id, female ? GP_DELEVA_FEMALE : GP_DELEVA_MALE);
    double mseg = r->mass_fraction * mass;
    double com = com_fraction_override >= 0 ? com_fraction_override : r->com_fraction;
    double k = r->gyration[GP_DELEVA_AXIS_SAGITTAL] * length;
    return (gp_segment){mseg, length, com * length, mseg * k * k};
}

/* ---- rendering ---------------------------------------------------------- */

static json_t *num(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static json_t *arr(const double *v, size_t n, double scale)
{
    json_t *a = json_array();
    for (size_t i = 0; i < n; i++)
        json_array_append_new(a, num(v[i] * scale));
    return a;
}

static json_t *seg_json(const gp_segment *s)
{
    return json_pack("{s:o,s:o,s:o,s:o}", "mass_kg", num(s->mass_kg), "length_m",
                     num(s->length_m), "com_m", num(s->com_m), "inertia_kg_m2",
                     num(s->inertia_kg_m2));
}

/* Output series: name, and how to get it from the result. */
enum { S_HIP_M = 0, S_KNEE_M, S_ANKLE_M, S_HIP_P, S_KNEE_P, S_ANKLE_P, S_HIP_A, S_KNEE_A, NS };
static const char *const S_NAME[NS] = {
    "hip_extensor_moment_Nm", "knee_extensor_moment_Nm", "ankle_plantarflexor_moment_Nm",
    "hip_power_W",            "knee_power_W",            "ankle_power_W",
    "hip_flexion_deg",        "knee_flexion_deg"};

static double s_value(const gp_boon_result *r, int s, size_t i)
{
    switch (s) {
    case S_HIP_M: return r->hip_extensor_Nm[i];
    case S_KNEE_M: return r->knee_extensor_Nm[i];
    case S_ANKLE_M: return r->ankle_plantarflexor_Nm[i];
    case S_HIP_P: return r->power_W[GP_BOON_HIP][i];
    case S_KNEE_P: return r->power_W[GP_BOON_KNEE][i];
    case S_ANKLE_P: return r->power_W[GP_BOON_ANKLE][i];
    case S_HIP_A: return gp_rad_to_deg(r->q[GP_BOON_A1][i]);
    default: return gp_rad_to_deg(r->q[GP_BOON_A1][i] - r->q[GP_BOON_A2][i]);
    }
}

static json_t *render(const trial2 *t, const id_opts *o, const gp_boon_options *bo,
                      const gp_boon_model *md, const gp_boon_result *r, const char *source)
{
    const size_t n = t->n;
    json_t *series = json_object();
    double *tmp = malloc(n * sizeof *tmp);
    if (series == NULL || tmp == NULL) {
        free(tmp);
        json_decref(series);
        return NULL;
    }
    for (size_t i = 0; i < n; i++)
        tmp[i] = t->t0_s + (double)i * t->dt_s;
    json_object_set_new(series, "time_s", arr(tmp, n, 1.0));
    json_t *stance = json_array();
    for (size_t i = 0; i < n; i++)
        json_array_append_new(stance, json_integer(r->stance[i]));
    json_object_set_new(series, "stance", stance);
    for (int s = 0; s < NS; s++) {
        for (size_t i = 0; i < n; i++)
            tmp[i] = s_value(r, s, i);
        json_object_set_new(series, S_NAME[s], arr(tmp, n, 1.0));
    }
    free(tmp);

    static const char *const JN[GP_BOON_NJ] = {"hip", "knee", "ankle"};
    json_t *work = json_object();
    for (int j = 0; j < GP_BOON_NJ; j++)
        json_object_set_new(
            work, JN[j],
            json_pack("{s:{s:o,s:o},s:{s:o,s:o}}", "stance", "positive_J",
                      num(r->work[j][GP_BOON_STANCE].positive_J), "negative_J",
                      num(r->work[j][GP_BOON_STANCE].negative_J), "swing", "positive_J",
                      num(r->work[j][GP_BOON_SWING].positive_J), "negative_J",
                      num(r->work[j][GP_BOON_SWING].negative_J)));

    /* One cycle: contact onset to the next contact onset, 101 points. */
    size_t on[2], non = 0;
    for (size_t i = 1; i < n && non < 2; i++)
        if (r->stance[i] && !r->stance[i - 1])
            on[non++] = i;
    json_t *cycle;
    if (non == 2) {
        cycle = json_object();
        const size_t a = on[0], b = on[1];
        json_object_set_new(cycle, "start_s", num(t->t0_s + (double)a * t->dt_s));
        json_object_set_new(cycle, "end_s", num(t->t0_s + (double)b * t->dt_s));
        json_object_set_new(cycle, "side", json_string(o->side[0] ? o->side : "unspecified"));
        json_t *px = json_array();
        for (int k = 0; k < GP_LAB_API_CYCLE_POINTS; k++)
            json_array_append_new(px, json_real(100.0 * k / (GP_LAB_API_CYCLE_POINTS - 1)));
        json_object_set_new(cycle, "percent_cycle", px);
        for (int s = 0; s < NS; s++) {
            json_t *ya = json_array();
            for (int k = 0; k < GP_LAB_API_CYCLE_POINTS; k++) {
                double pos = (double)a + (double)(b - a) * k / (GP_LAB_API_CYCLE_POINTS - 1);
                size_t i = (size_t)pos;
                double w = pos - (double)i;
                double v = i + 1 < n ? s_value(r, s, i) * (1 - w) + s_value(r, s, i + 1) * w
                                     : s_value(r, s, i);
                json_array_append_new(ya, num(v));
            }
            json_object_set_new(cycle, S_NAME[s], ya);
        }
    } else {
        cycle = json_null();
    }
    json_t *doc = json_pack(
        "{s:s,s:{s:s,s:s},s:s,s:s,s:o,s:{s:I,s:I,s:I,s:o},s:{s:I,s:I,s:o},s:{s:o,s:o,s:o,s:s},"
        "s:o,s:o,s:o}",
        "api_version", GP_API_VERSION, "model", "name", "boonlupyanan2026", "reference",
        "Boonlupyanan, Jintanawan & Phanomchoeng, Mathematics 2026, 14, 2400", "source", source,
        "side", o->side[0] ? o->side : "unspecified", "body_mass_kg", num(o->mass_kg),
        "frames", "used", (json_int_t)n, "first", (json_int_t)t->first_frame, "last",
        (json_int_t)(t->first_frame + n - 1), "rate_hz", num(1.0 / t->dt_s), "options",
        "savgol_window", (json_int_t)(2 * bo->savgol.half_window + 1), "savgol_order",
        (json_int_t)bo->savgol.order, "contact_N", num(bo->contact_N), "segments", "thigh",
        seg_json(&md->thigh), "shank", seg_json(&md->shank), "foot", seg_json(&md->foot),
        "source", o->have_segments ? "request" : "de_leva_1996_on_measured_lengths", "series",
        series, "work", work, "cycle", cycle);
    return doc;
}

int gp_lab_api_kind_from_content_type(const char *ct, gp_lab_api_kind *kind)
{
    static const struct { const char *t; gp_lab_api_kind k; } T[] = {
        {"application/json", GP_LAB_API_JSON},    {"text/csv", GP_LAB_API_CSV},
        {"text/plain", GP_LAB_API_CSV},           {"application/x-c3d", GP_LAB_API_C3D},
        {"application/octet-stream", GP_LAB_API_C3D}, {"application/c3d", GP_LAB_API_C3D}};
    if (ct == NULL || kind == NULL)
        return -1;
    while (*ct == ' ')
        ct++;
    size_t l = strcspn(ct, "; \t");
    for (size_t i = 0; i < sizeof T / sizeof T[0]; i++)
        if (strlen(T[i].t) == l && strncasecmp(ct, T[i].t, l) == 0) {
            *kind = T[i].k;
            return 0;
        }
    return -1;
}

gp_status gp_lab_api_inverse_dynamics(const void *body, size_t len, gp_lab_api_kind kind,
                                      const gp_api_kv *params, size_t n_params, char **out,
                                      size_t *out_len, gp_api_error *err)
{
    if (body == NULL || out == NULL || out_len == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "internal error: bad arguments");
        return GP_EINVAL;
    }
    id_opts o;
    memset(&o, 0, sizeof o);
    o.mass_kg = NAN;
    o.order = -1;
    o.contact_N = NAN;
    trial2 t;
    memset(&t, 0, sizeof t);
    gp_status st;
    const char *source = kind == GP_LAB_API_JSON ? "json" : kind == GP_LAB_API_CSV ? "csv" : "c3d";
    if (kind == GP_LAB_API_JSON) {
        if (n_params > 0) {
            gp_api_error_set(err, 422, "unknown_field", params[0].key,
                             "a JSON body carries its options as members, not in the query");
            return GP_EINVAL;
        }
        st = from_json(body, len, &o, &t, err);
    } else {
        if ((st = options_from_kv(&o, params, n_params, kind == GP_LAB_API_C3D, err)) != GP_OK)
            return st;
        st = kind == GP_LAB_API_CSV ? from_csv(body, len, &o, &t, err)
                                    : from_c3d(body, len, &o, &t, err);
    }
    if (st != GP_OK) {
        trial_free(&t);
        return st;
    }
    void *store = NULL;
    json_t *doc = NULL;
    st = GP_ERANGE;
    if (isnan(o.mass_kg) && !o.have_segments) {
        gp_api_error_set(err, 422, "missing_field", "body_mass_kg",
                         "body_mass_kg is required (segment masses and inertias are scaled from "
                         "it): a JSON member, a query parameter or a CSV '# body_mass_kg=' line");
        goto done;
    }
    if ((st = trim(&t, err)) != GP_OK)
        goto done;
    st = GP_ERANGE;
    gp_boon_options bo = gp_boon_default_options();
    if (o.window > 0)
        bo.savgol.half_window = (size_t)(o.window - 1) / 2;
    if (o.order >= 0)
        bo.savgol.order = (unsigned)o.order;
    if (!isnan(o.contact_N))
        bo.contact_N = o.contact_N;
    if (bo.savgol.order > 2 * bo.savgol.half_window) {
        gp_api_error_set(err, 422, "out_of_range", "savgol_order",
                         "savgol_order %u needs a window of at least %u samples",
                         bo.savgol.order, bo.savgol.order + 1);
        goto done;
    }
    if (t.n < 2 * bo.savgol.half_window + 1) {
        gp_api_error_set(err, 422, "too_few_frames", NULL,
                         "%zu frames with all points; the %zu-sample filter needs more", t.n,
                         2 * bo.savgol.half_window + 1);
        goto done;
    }
    /* Centre of pressure off the plate: any finite point (it is not used). */
    for (size_t f = 0; f < t.n; f++) {
        if (pt_ok(t.cop[f]))
            continue;
        if (hypot(t.grf[f].x, t.grf[f].y) > bo.contact_N) {
            gp_api_error_set(err, 422, "missing_value", "cop",
                             "centre of pressure, frame %zu: missing while the force is %.0f N",
                             f + t.first_frame, hypot(t.grf[f].x, t.grf[f].y));
            goto done;
        }
        t.cop[f] = t.pt[P_ANKLE][f];
    }
    gp_boon_model md;
    if (o.have_segments) {
        md = o.segments;
    } else {
        double l1 = mean_dist(t.pt[P_HIP], t.pt[P_KNEE], t.n);
        double l2 = mean_dist(t.pt[P_KNEE], t.pt[P_ANKLE], t.n);
        double l3 = mean_dist(t.pt[P_ANKLE], t.pt[P_META], t.n);
        md.thigh = deleva(GP_DELEVA_THIGH, o.female, o.mass_kg, l1, -1);
        md.shank = deleva(GP_DELEVA_SHANK, o.female, o.mass_kg, l2, -1);
        md.foot = deleva(GP_DELEVA_FOOT, o.female, o.mass_kg, l3, 0.5);
    }
    gp_field_error fe;
    memset(&fe, 0, sizeof fe);
    if (gp_boon_model_check(&md, &fe) != GP_OK) {
        gp_api_error_set(err, 422, "out_of_range", "segments",
                         "segment parameter %s = %g %s is outside %g..%g",
                         fe.field != NULL ? fe.field : "?", fe.value, fe.unit != NULL ? fe.unit : "",
                         fe.min, fe.max);
        goto done;
    }
    gp_boon_trial tr = {t.n, t.dt_s, t.pt[P_HIP], t.pt[P_KNEE], t.pt[P_ANKLE], t.pt[P_META],
                        t.grf, t.cop, t.mz, NULL};
    gp_boon_result res;
    size_t bytes = gp_boon_result_bytes(t.n);
    store = malloc(bytes);
    if (store == NULL || gp_boon_result_bind(&res, store, bytes, t.n) != GP_OK) {
        gp_api_error_set(err, 500, "internal", NULL, "out of memory for %zu frames", t.n);
        goto done;
    }
    st = gp_boon_run(&md, &tr, &bo, &res, &fe);
    if (st != GP_OK) {
        gp_api_error_set(err, 422, "not_computable", NULL,
                         "the inverse dynamics could not be computed: %s (check units and that "
                         "x is forward, y up)",
                         gp_strerror(st));
        goto done;
    }
    st = GP_ERANGE;
    doc = render(&t, &o, &bo, &md, &res, source);
    char *text = doc != NULL ? json_dumps(doc, JSON_COMPACT | JSON_REAL_PRECISION(7)) : NULL;
    if (text == NULL) {
        gp_api_error_set(err, 500, "internal", NULL, "out of memory rendering the result");
        goto done;
    }
    *out = text;
    *out_len = strlen(text);
    st = GP_OK;
done:
    json_decref(doc);
    free(store);
    trial_free(&t);
    return st;
}
