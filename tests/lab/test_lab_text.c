/**
 * @file test_lab_text.c
 * @brief Text readers: OpenSim .trc / .mot / .sto (real files of
 *        ../shared/data/opensim_subject01_walk, values read off the raw
 *        text), the project CSV format, and malformed input -> the expected
 *        error with its line, frame and column.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gp_lab.h"

#define SHARED "../shared/data"
#define OSIM SHARED "/opensim_subject01_walk/raw"

static void near(double a, double b, double tol, const char *what, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("line %d: %s: %.10g != %.10g (tol %g)\n", line, what, a, b, tol);
        fail();
    }
}
#define NEAR(a, b, tol) near((a), (b), (tol), #a, __LINE__)

static int have(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return 0;
    fclose(f);
    return 1;
}

#define NEED(path)                                                           \
    do {                                                                     \
        if (!have(path)) {                                                   \
            print_message("[  SKIPPED ] %s is absent\n", path);             \
            skip();                                                          \
        }                                                                    \
    } while (0)

static void *load(const char *path, size_t *len)
{
    void *buf = NULL;
    gp_lab_error e;
    if (gp_lab_read_file(path, 0, &buf, len, &e) != GP_OK) {
        print_error("%s: %s\n", path, e.message);
        fail();
    }
    return buf;
}

static void report(const gp_lab_error *e)
{
    char msg[300];
    print_error("%s\n", gp_lab_error_format(e, msg, sizeof msg));
}

/* ---- OpenSim, real files ------------------------------------------------ */

static void test_trc_opensim(void **state)
{
    (void)state;
    NEED(OSIM "/subject01_walk.trc");
    size_t len;
    void *buf = load(OSIM "/subject01_walk.trc", &len);
    gp_lab_markers *m = NULL;
    gp_lab_error e;
    if (gp_lab_trc_parse(buf, len, &m, &e) != GP_OK)
        report(&e);
    free(buf);
    assert_non_null(m);
    assert_int_equal(m->n_frames, 151);
    assert_int_equal(m->n_markers, 41);
    NEAR(m->rate_hz, 60.0, 0);
    assert_int_equal(m->first_frame, 1);
    assert_null(m->residual_m);
    assert_int_equal(m->frame.vertical, GP_LAB_AXIS_POS_Y);
    assert_int_equal(m->frame.forward, GP_LAB_AXIS_POS_X);
    assert_string_equal(m->names[0], "R.ASIS");
    assert_string_equal(m->names[40], "Top.Head");
    /* line 7: "1  0.000000  617.247620  1055.275020  170.781980 ..." (mm) */
    NEAR(m->time_s[0], 0.0, 0);
    NEAR(m->xyz_m[0], 0.617247620, 1e-12);
    NEAR(m->xyz_m[1], 1.055275020, 1e-12);
    NEAR(m->xyz_m[2], 0.170781980, 1e-12);
    /* line 82: Frame# 76, Time 1.250000; R.ASIS x 588.907170; Top.Head
     * (716.997620, 1751.473390, 51.178550) */
    NEAR(m->time_s[75], 1.25, 1e-12);
    NEAR(m->xyz_m[(75 * 41 + 0) * 3], 0.588907170, 1e-12);
    long th = gp_lab_markers_find(m, "Top.Head");
    assert_int_equal(th, 40);
    NEAR(m->xyz_m[(75 * 41 + 40) * 3 + 0], 0.716997620, 1e-12);
    NEAR(m->xyz_m[(75 * 41 + 40) * 3 + 1], 1.751473390, 1e-12);
    NEAR(m->xyz_m[(75 * 41 + 40) * 3 + 2], 0.051178550, 1e-12);
    gp_lab_markers_free(m);
}

static void test_mot_grf_opensim(void **state)
{
    (void)state;
    NEED(OSIM "/subject01_walk_grf.mot");
    size_t len;
    void *buf = load(OSIM "/subject01_walk_grf.mot", &len);
    gp_lab_table *t = NULL;
    gp_lab_error e;
    if (gp_lab_table_parse(buf, len, &t, &e) != GP_OK)
        report(&e);
    free(buf);
    assert_non_null(t);
    assert_string_equal(t->title, "subject01_walk1_grf.mot");
    assert_int_equal(t->n_rows, 1501);
    assert_int_equal(t->n_cols, 19);
    assert_int_equal(t->in_degrees, 1);
    assert_string_equal(gp_lab_table_key(t, "nRows"), "1501");
    assert_string_equal(gp_lab_table_key(t, "version"), "1");
    assert_null(gp_lab_table_key(t, "nope"));
    assert_int_equal(gp_lab_table_col(t, "1_ground_torque_z"), 18);
    gp_lab_forces *f = NULL;
    if (gp_lab_forces_from_table(t, NULL, 0, &f, &e) != GP_OK)
        report(&e);
    assert_non_null(f);
    assert_int_equal(f->n_plates, 2);
    assert_string_equal(f->plates[0].name, "");
    assert_string_equal(f->plates[1].name, "1_");
    assert_int_equal(f->n_samples, 1501);
    NEAR(f->rate_hz, 600.0, 1e-9);
    assert_int_equal(f->frame.vertical, GP_LAB_AXIS_POS_Y);
    /* line 8 (row 0): 101.5119767 745.4661142 -47.44870554 0.37898285 -0.0075 0.12774652 */
    NEAR(f->plates[0].force_n[0], 101.5119767, 1e-9);
    NEAR(f->plates[0].force_n[1], 745.4661142, 1e-9);
    NEAR(f->plates[0].force_n[2], -47.44870554, 1e-9);
    NEAR(f->plates[0].cop_m[0], 0.37898285, 1e-12);
    NEAR(f->plates[0].cop_m[1], -0.0075, 1e-12);
    NEAR(f->plates[0].cop_m[2], 0.12774652, 1e-12);
    NEAR(f->plates[0].moment_nm[1], 13.53783445, 1e-9);
    /* line 758 (row 750, t = 1.25): 112.788875 761.9386815 -42.41862836 ...
     * 1_ground_force_vx 6.25807536, 1_ground_torque_z 0.54436294 */
    NEAR(f->time_s[750], 1.25, 1e-12);
    NEAR(f->plates[0].force_n[750 * 3 + 0], 112.788875, 1e-9);
    NEAR(f->plates[0].force_n[750 * 3 + 1], 761.9386815, 1e-9);
    NEAR(f->plates[0].force_n[750 * 3 + 2], -42.41862836, 1e-9);
    NEAR(f->plates[1].force_n[750 * 3 + 0], 6.25807536, 1e-9);
    NEAR(f->plates[1].moment_nm[750 * 3 + 2], 0.54436294, 1e-9);
    gp_lab_forces_free(f);
    /* choosing the plate by prefix */
    const char *const only[] = {"1_"};
    f = NULL;
    assert_int_equal(gp_lab_forces_from_table(t, only, 1, &f, NULL), GP_OK);
    assert_int_equal(f->n_plates, 1);
    NEAR(f->plates[0].force_n[0], 17.26938127, 1e-9);
    /* to 60 Hz frames by averaging groups of 10 */
    gp_lab_forces *g = NULL;
    assert_int_equal(gp_lab_forces_average(f, 10, &g, NULL), GP_OK);
    assert_int_equal(g->n_samples, 150);
    NEAR(g->rate_hz, 60.0, 1e-9);
    double mean = 0;
    for (int i = 0; i < 10; i++)
        mean += f->plates[0].force_n[i * 3 + 1] / 10.0;
    NEAR(g->plates[0].force_n[1], mean, 1e-9);
    gp_lab_forces_free(g);
    gp_lab_forces_free(f);
    gp_lab_table_free(t);
}

static void test_mot_ik_id_opensim(void **state)
{
    (void)state;
    NEED(OSIM "/subject01_walk_IK.mot");
    size_t len;
    void *buf = load(OSIM "/subject01_walk_IK.mot", &len);
    gp_lab_table *t = NULL;
    assert_int_equal(gp_lab_mot_parse(buf, len, &t, NULL), GP_OK);
    free(buf);
    assert_string_equal(t->title, "Coordinates");
    assert_int_equal(t->n_rows, 151);
    assert_int_equal(t->n_cols, 11);
    assert_int_equal(t->in_degrees, 1);
    /* line 111 (row 99): 1.65000000 ... hip_flexion_r 19.69501401, knee_angle_r -51.37853871 */
    long hip = gp_lab_table_col(t, "hip_flexion_r"), knee = gp_lab_table_col(t, "knee_angle_r");
    assert_int_equal(hip, 4);
    NEAR(t->data[99 * 11 + 0], 1.65, 1e-12);
    NEAR(t->data[99 * 11 + (size_t)hip], 19.69501401, 1e-9);
    NEAR(t->data[99 * 11 + (size_t)knee], -51.37853871, 1e-9);
    /* a kinematics file has no force columns: error names the column sought */
    gp_lab_forces *f = NULL;
    gp_lab_error e;
    assert_int_equal(gp_lab_forces_from_table(t, NULL, 0, &f, &e), GP_ESIZE);
    assert_null(f);
    assert_string_equal(e.column, "ground_force_vx");
    gp_lab_table_free(t);

    NEED(OSIM "/subject01_walk_ID.sto");
    buf = load(OSIM "/subject01_walk_ID.sto", &len);
    assert_int_equal(gp_lab_table_parse(buf, len, &t, NULL), GP_OK);
    free(buf);
    assert_string_equal(t->title, "Inverse Dynamics Generalized Forces");
    assert_int_equal(t->in_degrees, 0);
    assert_int_equal(t->n_rows, 151);
    /* last line: 2.49999850 -25.35586118 -122.00403531 ... */
    NEAR(t->data[150 * 11 + 0], 2.49999850, 1e-12);
    NEAR(t->data[150 * 11 + 1], -25.35586118, 1e-9);
    NEAR(t->data[150 * 11 + 2], -122.00403531, 1e-9);
    NEAR(t->data[0], -0.00000050, 1e-15);
    gp_lab_table_free(t);
}

static void test_csv_winter(void **state)
{
    (void)state;
    const char *path = SHARED "/winter2009_tableA1/markers_raw.csv";
    NEED(path);
    size_t len;
    void *buf = load(path, &len);
    gp_lab_table *t = NULL;
    assert_int_equal(gp_lab_table_parse(buf, len, &t, NULL), GP_OK);
    free(buf);
    assert_int_equal(t->n_rows, 106);
    gp_lab_markers *m = NULL;
    gp_lab_error e;
    if (gp_lab_markers_from_table(t, &m, &e) != GP_OK)
        report(&e);
    assert_non_null(m);
    assert_int_equal(m->n_markers, 8);
    assert_string_equal(m->names[1], "right_hip");
    /* row 1: right_hip 44.94, 78.58 cm; planar -> z = 0 */
    NEAR(m->xyz_m[3 + 0], 0.4494, 1e-12);
    NEAR(m->xyz_m[3 + 1], 0.7858, 1e-12);
    NEAR(m->xyz_m[3 + 2], 0.0, 0);
    NEAR(m->rate_hz, 69.95, 0.5); /* time column rounded to 1 ms */
    gp_lab_markers_free(m);
    gp_lab_table_free(t);
}

/* ---- generated files ---------------------------------------------------- */

static const char CSV_MARKERS[] =
    "# source=test\n"
    "# vertical_axis=+z\n"
    "# forward_axis=-y\n"
    "time_s,LASI_x_mm,LASI_y_mm,LASI_z_mm,note,\"RHEE_x_m\",RHEE_y_m,RHEE_z_m\n"
    "0.00,1000,2000,3000,7,1.5,2.5,3.5\n"
    "\n"
    "0.01,1001,,3001,7,NaN,2.6,3.6\r\n"
    "0.02,1002,2002,3002,7,1.7,2.7,3.7\n";

static void test_csv_markers(void **state)
{
    (void)state;
    gp_lab_table *t = NULL;
    gp_lab_error e;
    if (gp_lab_csv_parse(CSV_MARKERS, sizeof CSV_MARKERS - 1, &t, &e) != GP_OK)
        report(&e);
    assert_non_null(t);
    assert_int_equal(t->n_rows, 3);
    assert_int_equal(t->n_cols, 8);
    assert_int_equal(t->n_keys, 3);
    assert_string_equal(gp_lab_table_key(t, "source"), "test");
    assert_string_equal(t->col_names[5], "RHEE_x_m");
    gp_lab_markers *m = NULL;
    assert_int_equal(gp_lab_markers_from_table(t, &m, &e), GP_OK);
    assert_int_equal(m->n_markers, 2);
    assert_int_equal(m->n_frames, 3);
    assert_string_equal(m->names[0], "LASI");
    assert_string_equal(m->names[1], "RHEE");
    NEAR(m->rate_hz, 100.0, 1e-9);
    assert_int_equal(m->frame.vertical, GP_LAB_AXIS_POS_Z);
    assert_int_equal(m->frame.forward, GP_LAB_AXIS_NEG_Y);
    NEAR(m->xyz_m[0], 1.0, 1e-12);
    NEAR(m->xyz_m[2], 3.0, 1e-12);
    NEAR(m->xyz_m[3], 1.5, 1e-12);
    assert_true(isnan(m->xyz_m[6 + 1])); /* empty cell */
    assert_true(isnan(m->xyz_m[6 + 3])); /* NaN cell */
    NEAR(m->xyz_m[12 + 5], 3.7, 1e-12);
    gp_lab_markers_free(m);
    gp_lab_table_free(t);
}

static const char CSV_FORCES[] =
    "time_s;R_force_x_N;R_force_y_N;R_force_z_N;R_cop_x_m;R_cop_y_m;R_cop_z_m;R_moment_y_Nm\n"
    "0;1;700;3;0.1;0;0.2;5\n"
    "0.001;2;710;4;0.11;0;0.21;6\n";

static void test_csv_forces(void **state)
{
    (void)state;
    gp_lab_table *t = NULL;
    assert_int_equal(gp_lab_table_parse(CSV_FORCES, sizeof CSV_FORCES - 1, &t, NULL), GP_OK);
    gp_lab_forces *f = NULL;
    gp_lab_error e;
    if (gp_lab_forces_from_table(t, NULL, 0, &f, &e) != GP_OK)
        report(&e);
    assert_non_null(f);
    assert_int_equal(f->n_plates, 1);
    assert_string_equal(f->plates[0].name, "R_");
    NEAR(f->rate_hz, 1000, 1e-6);
    NEAR(f->plates[0].force_n[3 + 1], 710, 0);
    NEAR(f->plates[0].cop_m[3 + 2], 0.21, 1e-12);
    NEAR(f->plates[0].moment_nm[3 + 0], 0, 0); /* absent column: 0 */
    NEAR(f->plates[0].moment_nm[3 + 1], 6, 0);
    assert_int_equal(f->frame.vertical, GP_LAB_AXIS_UNKNOWN);
    gp_lab_forces_free(f);
    gp_lab_table_free(t);
}

static const char TRC_GAPS[] =
    "PathFileType\t4\t(X/Y/Z)\tgen.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
    "100.00\t100.00\t3\t2\tcm\t100.00\t5\t3\n"
    "Frame#\tTime\tA\t\t\tB\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n"
    "5\t0.04\t1\t2\t3\t4\t5\t6\n"
    "6\t0.05\t\t\t\t14\t15\t16\n"
    "7\t0.06\t21\t22\t23\n";

static void test_trc_gaps(void **state)
{
    (void)state;
    gp_lab_markers *m = NULL;
    gp_lab_error e;
    if (gp_lab_trc_parse(TRC_GAPS, sizeof TRC_GAPS - 1, &m, &e) != GP_OK)
        report(&e);
    assert_non_null(m);
    assert_int_equal(m->first_frame, 5);
    NEAR(m->time_s[2], 0.06, 1e-12);
    NEAR(m->xyz_m[0], 0.01, 1e-12);
    assert_true(isnan(m->xyz_m[6]));      /* frame 1, A: empty cells */
    NEAR(m->xyz_m[6 + 3], 0.14, 1e-12);
    NEAR(m->xyz_m[12 + 2], 0.23, 1e-12);
    assert_true(isnan(m->xyz_m[12 + 3])); /* frame 2, B: short row */
    assert_true(isnan(m->xyz_m[12 + 5]));
    gp_lab_markers_free(m);
}

/* ---- malformed input ---------------------------------------------------- */

typedef gp_status (*parse_fn)(const void *, size_t, void **, gp_lab_error *);

static gp_status trc_fn(const void *b, size_t n, void **out, gp_lab_error *e)
{
    gp_lab_markers *m = (gp_lab_markers *)*out;
    gp_status st = gp_lab_trc_parse(b, n, &m, e);
    if (st == GP_OK)
        gp_lab_markers_free(m);
    else
        *out = m;
    return st;
}

static gp_status table_fn(const void *b, size_t n, void **out, gp_lab_error *e)
{
    gp_lab_table *t = (gp_lab_table *)*out;
    gp_status st = gp_lab_table_parse(b, n, &t, e);
    if (st == GP_OK)
        gp_lab_table_free(t);
    else
        *out = t;
    return st;
}

/* Parse text with `fn`; must fail with `want`, on `line` (0: any), naming
 * `column` (NULL: any) and with `msg` in the message, output untouched. */
static void expect(parse_fn fn, const char *text, gp_status want, long line,
                   long frame, const char *column, const char *msg)
{
    void *sentinel = (void *)(uintptr_t)0x1, *out = sentinel;
    gp_lab_error e;
    memset(&e, 0, sizeof e);
    gp_status st = fn(text, strlen(text), &out, &e);
    char buf[300];
    gp_lab_error_format(&e, buf, sizeof buf);
    if (st != want || out != sentinel || (line > 0 && e.line != line) ||
        (frame >= 0 && e.frame != frame) ||
        (column != NULL && strcmp(e.column, column) != 0) ||
        (msg != NULL && strstr(e.message, msg) == NULL)) {
        print_error("got %d '%s' (line %ld frame %ld column '%s'); want %d line %ld frame %ld column '%s' '%s'\n",
                    st, buf, e.line, e.frame, e.column, want, line, frame,
                    column ? column : "*", msg ? msg : "");
        fail();
    }
}

#define TRC_HEAD                                                             \
    "PathFileType\t4\t(X/Y/Z)\tbad.trc\n"                                    \
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"

static void test_bad_trc(void **state)
{
    (void)state;
    expect(trc_fn, "PathFile\t4\n", GP_ERANGE, 1, -1, NULL, "PathFileType");
    expect(trc_fn, "", GP_ERANGE, 1, -1, NULL, "PathFileType");
    expect(trc_fn, TRC_HEAD, GP_ESIZE, 0, -1, NULL, "truncated header");
    /* truncated: two of three frames */
    expect(trc_fn, TRC_HEAD "60\t60\t3\t1\tmm\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n"
                            "1\t0\t1\t2\t3\n2\t0.1\t1\t2\t3\n",
           GP_ESIZE, 0, 2, NULL, "truncated: 2 rows but NumFrames=3");
    /* huge counts */
    expect(trc_fn, TRC_HEAD "60\t60\t3\t100000\tmm\n", GP_ESIZE, 3, -1,
           "NumMarkers", "exceed the cap");
    expect(trc_fn, TRC_HEAD "60\t60\t10000000\t1\tmm\nFrame#\tTime\tA\n", GP_ESIZE,
           3, -1, "NumFrames", "fewer lines");
    expect(trc_fn, TRC_HEAD "60\t60\t-3\t1\tmm\n", GP_ERANGE, 3, -1, "NumFrames", NULL);
    expect(trc_fn, TRC_HEAD "60\t60\t1\t1\tfurlong\n", GP_ERANGE, 3, -1, "Units", "furlong");
    expect(trc_fn, TRC_HEAD "nan\t60\t1\t1\tmm\n", GP_ERANGE, 3, -1, "DataRate", NULL);
    /* NaN / garbage text in cells */
    expect(trc_fn, TRC_HEAD "60\t60\t2\t1\tmm\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n"
                            "1\t0\t1\t2\t3\n2\t0.1\t1\tabc\t3\n",
           GP_ERANGE, 7, 1, "A", "'abc' is not a number");
    expect(trc_fn, TRC_HEAD "60\t60\t1\t1\tmm\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n"
                            "1\t0\t1e999\t2\t3\n",
           GP_ENOTFINITE, 6, 0, "A", "infinite");
    expect(trc_fn, TRC_HEAD "60\t60\t2\t1\tmm\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n"
                            "1\t0\t1\t2\t3\n2\tNaN\t1\t2\t3\n",
           GP_ERANGE, 7, 1, "Time", "does not increase");
    /* marker names vs NumMarkers; extra cells */
    expect(trc_fn, TRC_HEAD "60\t60\t1\t2\tmm\nFrame#\tTime\tA\n", GP_ESIZE, 4, -1,
           NULL, "1 marker names but NumMarkers=2");
    expect(trc_fn, TRC_HEAD "60\t60\t1\t1\tmm\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n"
                            "1\t0\t1\t2\t3\t4\n",
           GP_ESIZE, 6, 0, NULL, "more than 5 cells");
    expect(trc_fn, TRC_HEAD "60\t60\t1\t1\tmm\nFrame\tTme\tA\n", GP_ERANGE, 4, -1,
           NULL, "Frame# and Time");
}

#define MOT_HEAD "bad\nversion=1\nnRows=2\nnColumns=3\ninDegrees=yes\nendheader\n"

static void test_bad_mot(void **state)
{
    (void)state;
    expect(table_fn, "x\nnRows=1\nendheadr\ntime\ta\n0\t1\n", GP_ERANGE, 0, -1, NULL,
           NULL); /* no endheader: read as CSV, whose rows do not match */
    gp_lab_table *t = NULL;
    gp_lab_error e;
    const char *noend = "x\nnRows=1\ntime\ta\n";
    assert_int_equal(gp_lab_mot_parse(noend, strlen(noend), &t, &e), GP_ERANGE);
    assert_null(t);
    assert_non_null(strstr(e.message, "endheader"));
    /* row and column counts */
    expect(table_fn, MOT_HEAD "time\ta\tb\n0\t1\t2\n", GP_ESIZE, 3, -1, NULL,
           "nRows=2 but 1 rows follow");
    expect(table_fn, MOT_HEAD "time\ta\n0\t1\n0.1\t2\n", GP_ESIZE, 4, -1, NULL,
           "nColumns=3 but 2 columns");
    expect(table_fn, MOT_HEAD "time\ta\tb\n0\t1\t2\n0.1\t2\n", GP_ESIZE, 9, 1, "b",
           "row has 2 of the 3 columns");
    expect(table_fn, MOT_HEAD "time\ta\tb\n0\t1\t2\n0.1\t2\t3\t4\n", GP_ESIZE, 9, 1,
           NULL, "more than the 3 columns");
    expect(table_fn, MOT_HEAD "time\ta\tb\n0\t1\t2\n0.1\t1.2.3\t3\n", GP_ERANGE, 9, 1,
           "a", "'1.2.3' is not a number");
    expect(table_fn, MOT_HEAD "time\ta\tb\n0\t1\t2\n0.1\t-inf\t3\n", GP_ERANGE, 9, 1,
           "a", "not a number");
    expect(table_fn, MOT_HEAD "time\ta\tb\n0\t1\t2\n0.1\t1e400\t3\n", GP_ENOTFINITE, 9,
           1, "a", "infinite");
    expect(table_fn, MOT_HEAD, GP_ESIZE, 0, -1, NULL, "no column-name line");
    expect(table_fn, "", GP_ESIZE, 0, -1, NULL, "no header line");
}

static void test_bad_columns(void **state)
{
    (void)state;
    /* forces: plate found by its vx column but py missing */
    const char *txt = "t\nendheader\ntime\tground_force_vx\tground_force_vy\tground_force_vz\t"
                      "ground_force_px\tground_force_pz\n0\t1\t2\t3\t4\t5\n";
    gp_lab_table *t = NULL;
    assert_int_equal(gp_lab_mot_parse(txt, strlen(txt), &t, NULL), GP_OK);
    gp_lab_forces *sentinel = (gp_lab_forces *)(uintptr_t)0x1, *f = sentinel;
    gp_lab_error e;
    assert_int_equal(gp_lab_forces_from_table(t, NULL, 0, &f, &e), GP_ESIZE);
    assert_ptr_equal(f, sentinel);
    assert_string_equal(e.column, "ground_force_py");
    const char *const want[] = {"2_"};
    assert_int_equal(gp_lab_forces_from_table(t, want, 1, &f, &e), GP_ESIZE);
    assert_string_equal(e.column, "2_ground_force_vx");
    gp_lab_table_free(t);

    /* markers: y column missing; time missing; NaN time */
    const char *c1 = "time_s,LASI_x_mm,LASI_z_mm\n0,1,2\n";
    assert_int_equal(gp_lab_csv_parse(c1, strlen(c1), &t, NULL), GP_OK);
    gp_lab_markers *ms = (gp_lab_markers *)(uintptr_t)0x1, *m = ms;
    assert_int_equal(gp_lab_markers_from_table(t, &m, &e), GP_ESIZE);
    assert_ptr_equal(m, ms);
    assert_string_equal(e.column, "LASI_y_mm");
    gp_lab_table_free(t);
    const char *c2 = "t_s,LASI_x_mm,LASI_y_mm\n0,1,2\n";
    assert_int_equal(gp_lab_csv_parse(c2, strlen(c2), &t, NULL), GP_OK);
    assert_int_equal(gp_lab_markers_from_table(t, &m, &e), GP_ESIZE);
    assert_string_equal(e.column, "time_s");
    gp_lab_table_free(t);
    const char *c3 = "time_s,LASI_x_mm,LASI_y_mm\n0,1,2\nNaN,1,2\n";
    assert_int_equal(gp_lab_csv_parse(c3, strlen(c3), &t, NULL), GP_OK);
    assert_int_equal(gp_lab_markers_from_table(t, &m, &e), GP_ENOTFINITE);
    assert_string_equal(e.column, "time_s");
    assert_int_equal(e.frame, 1);
    gp_lab_table_free(t);
    const char *c4 = "time_s,a\n0,1\n0,2\n";
    assert_int_equal(gp_lab_csv_parse(c4, strlen(c4), &t, NULL), GP_OK);
    assert_int_equal(gp_lab_markers_from_table(t, &m, &e), GP_ESIZE);
    assert_non_null(strstr(e.message, "no marker columns"));
    gp_lab_table_free(t);
    /* CSV: an unnamed column */
    expect(table_fn, "time_s,,b\n0,1,2\n", GP_ERANGE, 1, -1, NULL, "has no name");
}

static void test_read_file_errors(void **state)
{
    (void)state;
    void *buf = (void *)(uintptr_t)0x1;
    size_t len = 77;
    gp_lab_error e;
    assert_int_equal(gp_lab_read_file("/nonexistent/x.c3d", 0, &buf, &len, &e), GP_EINVAL);
    assert_ptr_equal(buf, (void *)(uintptr_t)0x1);
    assert_int_equal(len, 77);
    assert_non_null(strstr(e.message, "cannot open"));
    if (have("/etc/passwd")) {
        assert_int_equal(gp_lab_read_file("/etc/passwd", 4, &buf, &len, &e), GP_ESIZE);
        assert_ptr_equal(buf, (void *)(uintptr_t)0x1);
    }
    /* NULL arguments are reported, not dereferenced */
    assert_int_equal(gp_lab_trc_parse(NULL, 0, NULL, NULL), GP_EINVAL);
    assert_int_equal(gp_lab_c3d_parse(NULL, 10, NULL, NULL, NULL), GP_EINVAL);
    gp_lab_markers_free(NULL);
    gp_lab_forces_free(NULL);
    gp_lab_table_free(NULL);
    gp_lab_c3d_free(NULL);
    char out[8];
    gp_lab_error_format(NULL, out, sizeof out);
    assert_string_equal(out, "");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_trc_opensim),
        cmocka_unit_test(test_mot_grf_opensim),
        cmocka_unit_test(test_mot_ik_id_opensim),
        cmocka_unit_test(test_csv_winter),
        cmocka_unit_test(test_csv_markers),
        cmocka_unit_test(test_csv_forces),
        cmocka_unit_test(test_trc_gaps),
        cmocka_unit_test(test_bad_trc),
        cmocka_unit_test(test_bad_mot),
        cmocka_unit_test(test_bad_columns),
        cmocka_unit_test(test_read_file_errors),
    };
    return cmocka_run_group_tests_name("lab_text", tests, NULL, NULL);
}
