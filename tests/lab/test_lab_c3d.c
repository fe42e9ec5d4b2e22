/**
 * @file test_lab_c3d.c
 * @brief C3D reader: generated files in every processor format and storage
 *        type, force plates of types 1-4 with known answers, the real files
 *        in ../shared/data/c3d (frame-250 reference values of its README),
 *        and malformed files -> the expected error and where.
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
#include <dirent.h>

#include "c3d_writer.h"
#include "gp_lab.h"

#define SHARED_C3D "../shared/data/c3d"

static void near(double a, double b, double tol, const char *what, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("line %d: %s: %.9g != %.9g (tol %g)\n", line, what, a, b, tol);
        fail();
    }
}
#define NEAR(a, b, tol) near((a), (b), (tol), #a, __LINE__)

/* ---- a generated trial ------------------------------------------------ */

enum { NP = 3, NF = 5, NA = 8, PER = 2 };

typedef struct trial {
    double xyz[NF * NP * 3];
    int invalid[NF * NP];
    double analog[NF * PER * NA];
    double scale[NA], offset[NA];
    c3dw_spec spec;
} trial;

/* Point p, frame f, axis k: multiples of 0.5 mm, exact in int16 * 0.1. */
static double xyz_value(size_t f, size_t p, int k)
{
    return 100.0 * (double)p + 0.5 * (double)f + 10.0 * k - 20.0;
}

static void make_trial(trial *t, int proc, int fl)
{
    memset(t, 0, sizeof *t);
    for (size_t f = 0; f < NF; f++)
        for (size_t p = 0; p < NP; p++) {
            for (int k = 0; k < 3; k++)
                t->xyz[(f * NP + p) * 3 + (size_t)k] = xyz_value(f, p, k);
            t->invalid[f * NP + p] = (f == 2 && p == 1);
        }
    for (size_t s = 0; s < NF * PER; s++)
        for (size_t c = 0; c < NA; c++)
            t->analog[s * NA + c] = (double)(100 * (int)c + (int)s) - 300.0;
    for (size_t c = 0; c < NA; c++) {
        t->scale[c] = 0.25 * (double)(c + 1);
        t->offset[c] = (double)c;
    }
    c3dw_spec *s = &t->spec;
    s->proc = proc;
    s->float_storage = fl;
    s->scale = 0.1;
    s->rate = 100.0;
    s->units = "mm";
    s->first_frame = 7;
    s->n_points = NP;
    s->n_frames = NF;
    s->xyz = t->xyz;
    s->invalid = t->invalid;
    s->residual_byte = 4;
    s->n_analog = NA;
    s->per_frame = PER;
    s->analog = t->analog;
    s->an_scale = t->scale;
    s->an_offset = t->offset;
    s->gen_scale = 2.0;
}

static gp_lab_c3d *parse_ok(const c3dw_spec *s)
{
    size_t len = 0;
    unsigned char *buf = c3dw_write(s, &len);
    assert_non_null(buf);
    gp_lab_c3d *c = NULL;
    gp_lab_error e;
    memset(&e, 0, sizeof e);
    gp_status st = gp_lab_c3d_parse(buf, len, NULL, &c, &e);
    if (st != GP_OK) {
        char msg[300];
        print_error("parse failed: %s\n", gp_lab_error_format(&e, msg, sizeof msg));
    }
    assert_int_equal(st, GP_OK);
    free(buf);
    return c;
}

static void check_trial(int proc, int fl)
{
    trial t;
    make_trial(&t, proc, fl);
    gp_lab_c3d *c = parse_ok(&t.spec);
    assert_int_equal(c->processor, proc);
    assert_int_equal(c->float_storage, fl);
    NEAR(fabs(c->point_scale), 0.1, 1e-7);
    NEAR(c->length_to_m, 0.001, 0);
    const gp_lab_markers *m = c->markers;
    assert_int_equal(m->n_frames, NF);
    assert_int_equal(m->n_markers, NP);
    NEAR(m->rate_hz, 100.0, 1e-9);
    assert_int_equal(m->first_frame, 7);
    NEAR(m->time_s[0], 0.06, 1e-12);
    NEAR(m->time_s[4], 0.10, 1e-12);
    assert_string_equal(m->names[0], "LASI");
    assert_string_equal(m->names[2], "LHEE");
    assert_int_equal(gp_lab_markers_find(m, "RASI"), 1);
    assert_int_equal(m->frame.vertical, GP_LAB_AXIS_POS_Z);
    for (size_t f = 0; f < NF; f++)
        for (size_t p = 0; p < NP; p++) {
            size_t at = f * NP + p;
            if (t.invalid[at]) {
                assert_true(isnan(m->xyz_m[at * 3]));
                assert_true(isnan(m->residual_m[at]));
                continue;
            }
            /* POINT:SCALE is a float32 (0.1f = 0.100000001): 1e-8 m */
            for (int k = 0; k < 3; k++)
                NEAR(m->xyz_m[at * 3 + (size_t)k], xyz_value(f, p, k) * 0.001, 1e-8);
            NEAR(m->residual_m[at], 4 * 0.1 * 0.001, 1e-9);
        }
    const gp_lab_analog *a = c->analog;
    assert_int_equal(a->n_channels, NA);
    assert_int_equal(a->per_frame, PER);
    assert_int_equal(a->n_samples, NF * PER);
    NEAR(a->rate_hz, 200.0, 1e-9);
    NEAR(a->gen_scale, 2.0, 1e-7);
    assert_string_equal(a->names[3], "A03");
    assert_string_equal(a->units[3], "N");
    for (size_t s = 0; s < NF * PER; s++)
        for (size_t ch = 0; ch < NA; ch++) {
            double raw = t.analog[s * NA + ch];
            NEAR(a->raw[s * NA + ch], raw, 1e-9);
            NEAR(a->data[s * NA + ch], (raw - t.offset[ch]) * t.scale[ch] * 2.0, 1e-6);
        }
    const gp_lab_c3d_param *p = gp_lab_c3d_find(c, "point", "rate");
    assert_non_null(p);
    assert_int_equal(p->type, 4);
    NEAR(p->values[0], 100.0, 1e-9);
    assert_null(c->forces);
    gp_lab_c3d_free(c);
}

static void test_intel_int(void **state) { (void)state; check_trial(84, 0); }
static void test_intel_float(void **state) { (void)state; check_trial(84, 1); }
static void test_dec_int(void **state) { (void)state; check_trial(85, 0); }
static void test_dec_float(void **state) { (void)state; check_trial(85, 1); }
static void test_mips_int(void **state) { (void)state; check_trial(86, 0); }
static void test_mips_float(void **state) { (void)state; check_trial(86, 1); }

/* ---- force plates with known answers ---------------------------------- */

/* A 500 x 600 mm plate whose axes are the lab's, centre (250, 300, 0) mm;
 * sensor origin 40 mm below the surface. Load: F = (10, 20, 700) N at
 * COP (+50, -100) mm from the centre, free moment Tz = 2 N*m. */
static const double LOAD_F[3] = {10.0, 20.0, 700.0};
static const double LOAD_COP[2] = {0.050, -0.100};
static const double LOAD_TZ = 2.0;

static void plate_geometry(c3dw_plate *pl, double oz)
{
    static const double cn[12] = {500, 600, 0, 0, 600, 0, 0, 0, 0, 500, 0, 0};
    memcpy(pl->corners, cn, sizeof cn);
    pl->origin[0] = 0;
    pl->origin[1] = 0;
    pl->origin[2] = oz;
    for (int k = 0; k < 8; k++)
        pl->channel[k] = k + 1;
}

/* Sensor moments [N*m] of the load above for a plate whose ORIGIN is org [m]
 * (moments about the sensor: M_o = M_surface - F x org). */
static void sensor_moments(const double org[3], double mo[3])
{
    double r[3] = {LOAD_COP[0], LOAD_COP[1], 0};
    const double *F = LOAD_F;
    double ms[3] = {r[1] * F[2] - r[2] * F[1], r[2] * F[0] - r[0] * F[2],
                    r[0] * F[1] - r[1] * F[0] + LOAD_TZ};
    double fxo[3] = {F[1] * org[2] - F[2] * org[1], F[2] * org[0] - F[0] * org[2],
                     F[0] * org[1] - F[1] * org[0]};
    for (int k = 0; k < 3; k++)
        mo[k] = ms[k] - fxo[k];
}

static void check_load(const gp_lab_c3d *c, size_t s, double tol_cop)
{
    assert_non_null(c->forces);
    const gp_lab_plate *pl = &c->forces->plates[0];
    for (int k = 0; k < 3; k++)
        NEAR(pl->force_n[s * 3 + (size_t)k], LOAD_F[k], 1e-3);
    NEAR(pl->cop_m[s * 3 + 0], 0.250 + LOAD_COP[0], tol_cop);
    NEAR(pl->cop_m[s * 3 + 1], 0.300 + LOAD_COP[1], tol_cop);
    NEAR(pl->cop_m[s * 3 + 2], 0.0, 1e-12);
    NEAR(pl->moment_nm[s * 3 + 0], 0.0, 1e-9);
    NEAR(pl->moment_nm[s * 3 + 1], 0.0, 1e-9);
    NEAR(pl->moment_nm[s * 3 + 2], LOAD_TZ, 1e-3);
}

/* Float storage, one plate of `type`; analog channels filled by `fill`. */
static gp_lab_c3d *plate_file(int proc, int type, const double ch[8],
                              const double cal[36], int omit_cal, double oz)
{
    static double analog[NF * PER * 8];
    static double xyz[NF * 3];
    static const char *const units[8] = {"N", "N", "N", "Nmm", "Nmm", "Nmm", "N", "N"};
    for (size_t s = 0; s < NF * PER; s++)
        for (int k = 0; k < 8; k++)
            analog[s * 8 + (size_t)k] = s == 3 ? ch[k] : 0.0;
    memset(xyz, 0, sizeof xyz);
    c3dw_spec sp;
    memset(&sp, 0, sizeof sp);
    sp.proc = proc;
    sp.float_storage = 1;
    sp.scale = 0.1;
    sp.rate = 100;
    sp.units = "mm";
    sp.first_frame = 1;
    sp.n_points = 1;
    sp.n_frames = NF;
    sp.xyz = xyz;
    sp.n_analog = 8;
    sp.per_frame = PER;
    sp.analog = analog;
    sp.an_units = type == 1 ? (const char *const[8]){"N", "N", "N", "mm", "mm", "Nmm", "N", "N"}
                            : units;
    sp.n_plates = 1;
    sp.plates[0].type = type;
    plate_geometry(&sp.plates[0], oz);
    if (cal != NULL)
        memcpy(sp.plates[0].cal, cal, sizeof sp.plates[0].cal);
    sp.omit_cal = omit_cal;
    size_t len;
    unsigned char *buf = c3dw_write(&sp, &len);
    assert_non_null(buf);
    gp_lab_c3d *c = NULL;
    gp_lab_error e;
    gp_status st = gp_lab_c3d_parse(buf, len, NULL, &c, &e);
    free(buf);
    if (st != GP_OK) {
        char msg[300];
        print_error("%s\n", gp_lab_error_format(&e, msg, sizeof msg));
        return NULL;
    }
    return c;
}

static void test_plate_type2(void **state)
{
    (void)state;
    double org[3] = {0, 0, -0.040}, mo[3];
    sensor_moments(org, mo);
    double ch[8] = {LOAD_F[0], LOAD_F[1], LOAD_F[2], mo[0] * 1000, mo[1] * 1000, mo[2] * 1000, 0, 0};
    for (int proc = 84; proc <= 86; proc++) {
        gp_lab_c3d *c = plate_file(proc, 2, ch, NULL, 0, -40);
        assert_non_null(c);
        check_load(c, 3, 1e-6);
        const gp_lab_plate *pl = &c->forces->plates[0];
        assert_int_equal(pl->type, 2);
        assert_true(pl->has_geometry);
        NEAR(pl->origin_m[2], -0.040, 1e-9);
        NEAR(pl->corners_m[0][1], 0.600, 1e-9);
        assert_int_equal(c->forces->n_samples, NF * PER);
        NEAR(c->forces->rate_hz, 200, 1e-9);
        /* unloaded samples: no COP, no free moment */
        assert_true(isnan(pl->cop_m[0]));
        NEAR(pl->moment_nm[2], 0.0, 0);
        /* averaging to frames: frame 1 holds samples 2 (zero) and 3 (load) */
        gp_lab_forces *fr = NULL;
        assert_int_equal(gp_lab_forces_average(c->forces, PER, &fr, NULL), GP_OK);
        assert_int_equal(fr->n_samples, NF);
        NEAR(fr->rate_hz, 100, 1e-9);
        NEAR(fr->plates[0].force_n[1 * 3 + 2], LOAD_F[2] / 2, 1e-3);
        NEAR(fr->plates[0].cop_m[1 * 3 + 0], 0.300, 1e-6);
        assert_true(isnan(fr->plates[0].cop_m[0]));
        gp_lab_forces_free(fr);
        gp_lab_c3d_free(c);
    }
}

/* ORIGIN given with z > 0 (some writers): the reader flips it to z < 0. */
static void test_plate_origin_sign(void **state)
{
    (void)state;
    double org[3] = {0, 0, -0.040}, mo[3];
    sensor_moments(org, mo);
    double ch[8] = {LOAD_F[0], LOAD_F[1], LOAD_F[2], mo[0] * 1000, mo[1] * 1000, mo[2] * 1000, 0, 0};
    gp_lab_c3d *c = plate_file(84, 2, ch, NULL, 0, +40);
    assert_non_null(c);
    check_load(c, 3, 1e-6);
    gp_lab_c3d_free(c);
}

static void test_plate_type4(void **state)
{
    (void)state;
    double org[3] = {0, 0, -0.040}, mo[3];
    sensor_moments(org, mo);
    double v[6] = {LOAD_F[0], LOAD_F[1], LOAD_F[2], mo[0] * 1000, mo[1] * 1000, mo[2] * 1000};
    /* CAL = diag(2, 4, 5, 10, 10, 10) plus 0.5 at row 0, column 1
     * (column-major: index 1*6 + 0). out = CAL * raw. */
    double cal[36] = {0};
    const double dg[6] = {2, 4, 5, 10, 10, 10};
    for (int i = 0; i < 6; i++)
        cal[i * 6 + i] = dg[i];
    cal[6] = 0.5;
    double raw[8] = {0};
    for (int i = 1; i < 6; i++)
        raw[i] = v[i] / dg[i];
    raw[0] = (v[0] - 0.5 * raw[1]) / dg[0];
    gp_lab_c3d *c = plate_file(85, 4, raw, cal, 0, -40);
    assert_non_null(c);
    check_load(c, 3, 1e-6);
    gp_lab_c3d_free(c);
}

static void test_plate_type1(void **state)
{
    (void)state;
    /* channels Fx Fy Fz, COPx COPy [mm] from the centre, Tz [N*mm] */
    double ch[8] = {LOAD_F[0], LOAD_F[1], LOAD_F[2], LOAD_COP[0] * 1000,
                    LOAD_COP[1] * 1000, LOAD_TZ * 1000, 0, 0};
    gp_lab_c3d *c = plate_file(86, 1, ch, NULL, 0, 0);
    assert_non_null(c);
    check_load(c, 3, 1e-6);
    gp_lab_c3d_free(c);
}

static void test_plate_type3(void **state)
{
    (void)state;
    /* Kistler: fx12 fx34 fy14 fy23 fz1..fz4; ORIGIN (a, b, az0) = (0, 0, -40)
     * here is degenerate for moments, so use a = 200, b = 300 mm. */
    double fz[4] = {250, 150, 150, 150};
    double ch[8] = {4, 6, 8, 12, fz[0], fz[1], fz[2], fz[3]};
    /* Oracle: Kistler's formulas with a, b, az0 in m. */
    double a = 0.2, b = 0.3, az0 = -0.040;
    double Fx = ch[0] + ch[1], Fy = ch[2] + ch[3], Fz = fz[0] + fz[1] + fz[2] + fz[3];
    double Mx = b * (fz[0] + fz[1] - fz[2] - fz[3]);
    double My = a * (-fz[0] + fz[1] + fz[2] - fz[3]);
    double Mz = b * (-ch[0] + ch[1]) + a * (ch[2] - ch[3]);
    double ax = (Fx * az0 - My) / Fz, ay = (Fy * az0 + Mx) / Fz;
    double tz = Mz - Fy * ax + Fx * ay;
    static double analog[NF * PER * 8];
    static double xyz[NF * 3];
    for (size_t s = 0; s < NF * PER; s++)
        for (int k = 0; k < 8; k++)
            analog[s * 8 + (size_t)k] = ch[k];
    c3dw_spec sp;
    memset(&sp, 0, sizeof sp);
    sp.proc = 84;
    sp.float_storage = 0;
    sp.scale = 0.1;
    sp.rate = 100;
    sp.units = "mm";
    sp.first_frame = 1;
    sp.n_points = 1;
    sp.n_frames = NF;
    sp.xyz = xyz;
    sp.n_analog = 8;
    sp.per_frame = PER;
    sp.analog = analog;
    sp.n_plates = 1;
    sp.plates[0].type = 3;
    plate_geometry(&sp.plates[0], -40);
    sp.plates[0].origin[0] = 200;
    sp.plates[0].origin[1] = 300;
    size_t len;
    unsigned char *buf = c3dw_write(&sp, &len);
    gp_lab_c3d *c = NULL;
    assert_int_equal(gp_lab_c3d_parse(buf, len, NULL, &c, NULL), GP_OK);
    free(buf);
    const gp_lab_plate *pl = &c->forces->plates[0];
    NEAR(pl->force_n[0], Fx, 1e-9);
    NEAR(pl->force_n[1], Fy, 1e-9);
    NEAR(pl->force_n[2], Fz, 1e-9);
    NEAR(pl->cop_m[0], 0.250 + ax, 1e-9);
    NEAR(pl->cop_m[1], 0.300 + ay, 1e-9);
    NEAR(pl->moment_nm[2], tz, 1e-9);
    gp_lab_c3d_free(c);
}

/* ---- malformed input ---------------------------------------------------- */

static void expect_fail(const unsigned char *buf, size_t len, gp_status want,
                        const char *param, const char *msg_part)
{
    gp_lab_c3d *sentinel = (gp_lab_c3d *)(uintptr_t)0x1, *c = sentinel;
    gp_lab_error e;
    memset(&e, 0, sizeof e);
    gp_status st = gp_lab_c3d_parse(buf, len, NULL, &c, &e);
    char line[300];
    gp_lab_error_format(&e, line, sizeof line);
    if (st != want || c != sentinel ||
        (param != NULL && strcmp(e.parameter, param) != 0) ||
        (msg_part != NULL && strstr(e.message, msg_part) == NULL)) {
        print_error("got status %d (%s), want %d %s '%s'\n", st, line, want,
                    param ? param : "", msg_part ? msg_part : "");
        fail();
    }
    assert_int_equal(e.status, want);
}

static unsigned char *good_file(size_t *len, trial *t)
{
    make_trial(t, 84, 0);
    unsigned char *buf = c3dw_write(&t->spec, len);
    assert_non_null(buf);
    return buf;
}

static void test_bad_truncated(void **state)
{
    (void)state;
    trial t;
    size_t len;
    unsigned char *buf = good_file(&len, &t);
    expect_fail(buf, 300, GP_ESIZE, "", "truncated");
    expect_fail(buf, 0, GP_ESIZE, "", "truncated");
    /* the data section cut short: names the first missing frame */
    size_t frame_bytes = (4 * NP + NA * PER) * 2;
    size_t data_end = len; /* padded: find the data start from the header */
    size_t start = ((size_t)buf[16] | (size_t)buf[17] << 8) - 1;
    data_end = start * 512 + NF * frame_bytes;
    gp_lab_c3d *c = NULL;
    gp_lab_error e;
    assert_int_equal(gp_lab_c3d_parse(buf, data_end, NULL, &c, &e), GP_OK);
    gp_lab_c3d_free(c);
    expect_fail(buf, data_end - 1, GP_ESIZE, "", "truncated: data");
    memset(&e, 0, sizeof e);
    c = NULL;
    assert_int_equal(gp_lab_c3d_parse(buf, data_end - frame_bytes - 1, NULL, &c, &e), GP_ESIZE);
    assert_int_equal(e.frame, NF - 2);
    free(buf);
}

static void test_bad_magic(void **state)
{
    (void)state;
    trial t;
    size_t len;
    unsigned char *buf = good_file(&len, &t);
    buf[1] = 0x51;
    expect_fail(buf, len, GP_ERANGE, "", "not a C3D file");
    buf[1] = 0x50;
    buf[512 + 3] = 99; /* processor byte */
    expect_fail(buf, len, GP_ERANGE, "", "processor type 99");
    buf[512 + 3] = 84;
    buf[0] = 200; /* parameter block beyond the file */
    expect_fail(buf, len, GP_ESIZE, "", "no parameter section");
    free(buf);
}

static void test_bad_counts(void **state)
{
    (void)state;
    trial t;
    make_trial(&t, 86, 1);
    size_t len;
    t.spec.point_used_override = 30000;
    unsigned char *buf = c3dw_write(&t.spec, &len);
    expect_fail(buf, len, GP_ESIZE, "POINT:USED", "exceed the cap");
    free(buf);
    make_trial(&t, 85, 0);
    t.spec.point_used_override = 1000; /* under the cap, but no data for it */
    buf = c3dw_write(&t.spec, &len);
    expect_fail(buf, len, GP_ESIZE, "", "truncated: data");
    free(buf);
    make_trial(&t, 84, 0);
    t.spec.huge_param = 1;
    buf = c3dw_write(&t.spec, &len);
    expect_fail(buf, len, GP_ESIZE, "POINT:HUGE", "run past the parameter section");
    free(buf);
    make_trial(&t, 84, 1);
    t.spec.short_scale = 1;
    buf = c3dw_write(&t.spec, &len);
    expect_fail(buf, len, GP_ESIZE, "ANALOG:SCALE", "7 values for 8 channels");
    free(buf);
}

static void test_bad_scale_rate(void **state)
{
    (void)state;
    trial t;
    make_trial(&t, 84, 0);
    t.spec.scale = 0;
    size_t len;
    unsigned char *buf = c3dw_write(&t.spec, &len);
    expect_fail(buf, len, GP_ERANGE, "POINT:SCALE", "non-zero");
    free(buf);
    make_trial(&t, 84, 0);
    t.spec.rate = NAN;
    buf = c3dw_write(&t.spec, &len);
    expect_fail(buf, len, GP_ERANGE, "POINT:RATE", NULL);
    free(buf);
    make_trial(&t, 84, 0);
    t.spec.units = "furlong";
    buf = c3dw_write(&t.spec, &len);
    expect_fail(buf, len, GP_ERANGE, "POINT:UNITS", "furlong");
    free(buf);
}

static void test_bad_plates(void **state)
{
    (void)state;
    double ch[8] = {0};
    /* type 4 without its calibration matrix */
    assert_null(plate_file(84, 4, ch, NULL, 1, -40));
    static double analog[NF * PER * 8];
    static double xyz[NF * 3];
    c3dw_spec sp;
    memset(&sp, 0, sizeof sp);
    sp.proc = 84;
    sp.scale = 0.1;
    sp.rate = 100;
    sp.units = "mm";
    sp.first_frame = 1;
    sp.n_points = 1;
    sp.n_frames = NF;
    sp.xyz = xyz;
    sp.n_analog = 8;
    sp.per_frame = PER;
    sp.analog = analog;
    sp.n_plates = 1;
    sp.plates[0].type = 4;
    plate_geometry(&sp.plates[0], -40);
    size_t len;
    sp.omit_cal = 1;
    unsigned char *buf = c3dw_write(&sp, &len);
    expect_fail(buf, len, GP_ESIZE, "FORCE_PLATFORM:CAL_MATRIX", "type 4");
    free(buf);
    sp.omit_cal = 0;
    sp.plates[0].type = 2;
    sp.plates[0].channel[4] = 9; /* only 8 channels */
    buf = c3dw_write(&sp, &len);
    expect_fail(buf, len, GP_ERANGE, "FORCE_PLATFORM:CHANNEL", "channel 5 is 9");
    free(buf);
    sp.plates[0].channel[4] = 5;
    sp.plates[0].type = 7;
    buf = c3dw_write(&sp, &len);
    expect_fail(buf, len, GP_ERANGE, "FORCE_PLATFORM:TYPE", "type 7");
    free(buf);
    sp.plates[0].type = 2;
    memset(sp.plates[0].corners, 0, sizeof sp.plates[0].corners);
    buf = c3dw_write(&sp, &len);
    expect_fail(buf, len, GP_ERANGE, "FORCE_PLATFORM:CORNERS", "plane");
    /* skip_forces reads the rest anyway */
    gp_lab_c3d_options opt = {10.0, 1};
    gp_lab_c3d *c = NULL;
    assert_int_equal(gp_lab_c3d_parse(buf, len, &opt, &c, NULL), GP_OK);
    assert_null(c->forces);
    gp_lab_c3d_free(c);
    free(buf);
}

/* ---- the real files ----------------------------------------------------- */

static int have_shared(void)
{
    FILE *f = fopen(SHARED_C3D "/README.md", "rb");
    if (f == NULL)
        return 0;
    fclose(f);
    return 1;
}

static gp_lab_c3d *load_real(const char *name)
{
    char path[256];
    snprintf(path, sizeof path, SHARED_C3D "/%s", name);
    void *buf = NULL;
    size_t len = 0;
    gp_lab_error e;
    if (gp_lab_read_file(path, 0, &buf, &len, &e) != GP_OK) {
        print_error("%s: %s\n", path, e.message);
        fail();
    }
    gp_lab_c3d *c = NULL;
    gp_status st = gp_lab_c3d_parse(buf, len, NULL, &c, &e);
    free(buf);
    if (st != GP_OK) {
        char msg[300];
        print_error("%s: %s\n", path, gp_lab_error_format(&e, msg, sizeof msg));
        fail();
    }
    return c;
}

typedef struct ref {
    const char *file;
    int proc, fl;
    size_t points, frames, analog, plates;
    double rate, arate;
    double pt[3][3];  /* frame 250, points 0..2 [mm] */
    double an[6];     /* frame 250, first 6 stored analog words */
    double an_tol;
} ref;

/* Values from ../shared/data/c3d/README.md ("Reference values"), frame 250. */
static const ref REFS[] = {
#define EB(f, p, fl) {f, p, fl, 26, 450, 16, 2, 50, 200,                      \
        {{222.833, 891.417, 100.917}, {191.917, 943.083, 133.500}, {215.000, 864.333, 158.750}}, \
        {2110, 2048, 2079, 2102, 2057, 2074}, 0.0}
    EB("eb015pi.c3d", 84, 0), EB("eb015pr.c3d", 84, 1), EB("eb015vi.c3d", 85, 0),
    EB("eb015vr.c3d", 85, 1), EB("eb015si.c3d", 86, 0), EB("eb015sr.c3d", 86, 1),
#undef EB
    {"vicon_nexus_cgm24_walking01.c3d", 84, 1, 171, 493, 6, 1, 100, 1000,
     {{191.574, 216.012, 892.823}, {194.872, 54.967, 874.411}, {353.600, 218.757, 897.834}},
     {-14.629, 16.177, -587.348, -8039.62, 19880.1, 2579.82}, 1e-4},
    {"mac_eva_gait_bmclab.c3d", 85, 0, 33, 487, 28, 2, 100, 1000,
     {{538.710, 154.023, 1354.662}, {677.033, 114.736, 1270.879}, {473.976, 252.837, 1036.868}},
     {29, 7, 0, -11, -5, -11}, 0.0},
};

static void test_real_reference_values(void **state)
{
    (void)state;
    if (!have_shared()) {
        print_message("[  SKIPPED ] " SHARED_C3D " is absent\n");
        skip();
    }
    for (size_t i = 0; i < sizeof REFS / sizeof REFS[0]; i++) {
        const ref *r = &REFS[i];
        gp_lab_c3d *c = load_real(r->file);
        assert_int_equal(c->processor, r->proc);
        assert_int_equal(c->float_storage, r->fl);
        const gp_lab_markers *m = c->markers;
        assert_int_equal(m->n_markers, r->points);
        assert_int_equal(m->n_frames, r->frames);
        NEAR(m->rate_hz, r->rate, 1e-6);
        assert_int_equal(c->analog->n_channels, r->analog);
        NEAR(c->analog->rate_hz, r->arate, 1e-6);
        assert_non_null(c->forces);
        assert_int_equal(c->forces->n_plates, r->plates);
        for (size_t p = 0; p < 3; p++)
            for (int k = 0; k < 3; k++)
                NEAR(m->xyz_m[(250 * m->n_markers + p) * 3 + (size_t)k] * 1000.0,
                     r->pt[p][k], 1e-3);
        const gp_lab_analog *a = c->analog;
        for (size_t k = 0; k < 6; k++) {
            double want = r->an[k];
            double tol = r->an_tol * fmax(1.0, fabs(want)); /* README: 6 digits */
            NEAR(a->raw[250 * a->per_frame * a->n_channels + k], want, tol);
        }
        if (r->points == 171) {
            /* pyCGM2 outputs: POINT:ANGLES etc. are kept as stored (deg) */
            size_t kinds[6] = {0};
            for (size_t p = 0; p < m->n_markers; p++)
                kinds[m->kind[p]]++;
            assert_int_equal(kinds[GP_LAB_POINT_MARKER], 108);
            assert_int_equal(kinds[GP_LAB_POINT_ANGLE], 24);
            assert_int_equal(kinds[GP_LAB_POINT_FORCE], 14);
            assert_int_equal(kinds[GP_LAB_POINT_MOMENT], 13);
            assert_int_equal(kinds[GP_LAB_POINT_POWER], 12);
            long knee = gp_lab_markers_find(m, "LKneeAngles");
            assert_true(knee >= 0);
            assert_int_equal(m->kind[knee], GP_LAB_POINT_ANGLE);
            double kx = m->xyz_m[(250 * m->n_markers + (size_t)knee) * 3];
            assert_true(kx > 1 && kx < 90); /* degrees, not scaled to m */
        }
        gp_lab_c3d_free(c);
    }
}

/* The six eb015 files hold the same trial: everything decodes identically
 * (int16 storage quantises to the same |scale| steps the float files hold). */
static void test_real_eb015_identical(void **state)
{
    (void)state;
    if (!have_shared()) {
        print_message("[  SKIPPED ] " SHARED_C3D " is absent\n");
        skip();
    }
    static const char *const files[] = {"eb015pi.c3d", "eb015pr.c3d", "eb015vi.c3d",
                                        "eb015vr.c3d", "eb015si.c3d", "eb015sr.c3d"};
    gp_lab_c3d *ref0 = load_real(files[0]);
    for (size_t i = 1; i < 6; i++) {
        gp_lab_c3d *c = load_real(files[i]);
        const gp_lab_markers *a = ref0->markers, *b = c->markers;
        assert_int_equal(a->n_frames, b->n_frames);
        assert_int_equal(a->n_markers, b->n_markers);
        for (size_t p = 0; p < a->n_markers; p++)
            assert_string_equal(a->names[p], b->names[p]);
        size_t nv = a->n_frames * a->n_markers * 3, mismatch = 0;
        for (size_t k = 0; k < nv; k++) {
            double x = a->xyz_m[k], y = b->xyz_m[k];
            if (isnan(x) != isnan(y) || (!isnan(x) && fabs(x - y) > 1e-6))
                mismatch++;
        }
        assert_int_equal(mismatch, 0);
        const gp_lab_analog *aa = ref0->analog, *ab = c->analog;
        assert_int_equal(aa->n_samples, ab->n_samples);
        for (size_t k = 0; k < aa->n_samples * aa->n_channels; k++)
            if (fabs(aa->data[k] - ab->data[k]) > 1e-3)
                mismatch++;
        assert_int_equal(mismatch, 0);
        for (size_t p = 0; p < 2; p++)
            for (size_t k = 0; k < ref0->forces->n_samples * 3; k++) {
                double x = ref0->forces->plates[p].cop_m[k], y = c->forces->plates[p].cop_m[k];
                if (fabs(ref0->forces->plates[p].force_n[k] - c->forces->plates[p].force_n[k]) > 1e-3 ||
                    isnan(x) != isnan(y) || (!isnan(x) && fabs(x - y) > 1e-6))
                    mismatch++;
            }
        assert_int_equal(mismatch, 0);
        gp_lab_c3d_free(c);
    }
    gp_lab_c3d_free(ref0);
}

/* Plausibility of the force plates of each real file: the README's peaks,
 * GRF pointing up (lab +Z), COP inside the plate outline during stance. */
static void test_real_force_plates(void **state)
{
    (void)state;
    if (!have_shared()) {
        print_message("[  SKIPPED ] " SHARED_C3D " is absent\n");
        skip();
    }
    static const struct {
        const char *file;
        double peak[2];   /* |vertical| peaks per plate [N], from the README */
        double tol;
    } cases[] = {{"eb015pi.c3d", {838, 836}, 5},
                 {"vicon_nexus_cgm24_walking01.c3d", {1035, 0}, 5},
                 {"mac_eva_gait_bmclab.c3d", {0, 0}, 0}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        gp_lab_c3d *c = load_real(cases[i].file);
        const gp_lab_forces *f = c->forces;
        assert_int_equal(f->frame.vertical, GP_LAB_AXIS_POS_Z);
        for (size_t p = 0; p < f->n_plates; p++) {
            const gp_lab_plate *pl = &f->plates[p];
            double peak = 0, lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
            for (int k = 0; k < 4; k++)
                for (int a = 0; a < 2; a++) {
                    lo[a] = fmin(lo[a], pl->corners_m[k][a]);
                    hi[a] = fmax(hi[a], pl->corners_m[k][a]);
                }
            size_t outside = 0, stance = 0;
            for (size_t s = 0; s < f->n_samples; s++) {
                double fz = pl->force_n[s * 3 + 2];
                peak = fmax(peak, fz);
                if (fz > 200) {
                    stance++;
                    for (int a = 0; a < 2; a++)
                        if (!(pl->cop_m[s * 3 + (size_t)a] >= lo[a] - 0.01 &&
                              pl->cop_m[s * 3 + (size_t)a] <= hi[a] + 0.01))
                            outside++;
                }
            }
            if (cases[i].peak[p] > 0)
                NEAR(peak, cases[i].peak[p], cases[i].tol);
            else
                assert_true(peak > 600 && peak < 1200);
            assert_true(stance > 100);
            assert_int_equal(outside, 0);
        }
        gp_lab_c3d_free(c);
    }
}

/* ---- fuzz corpora replay ---------------------------------------------- */

/* Every seed and every crash input the fuzzers found (tests/fuzz/corpus/,
 * crash-* files) goes through its parser again: under ASan+UBSan in the
 * sanitizer pass this is the regression test of each fixed crash. */
static void test_fuzz_corpus_replay(void **state)
{
    (void)state;
    static const char *const dirs[] = {"tests/fuzz/corpus/c3d", "tests/fuzz/corpus/trc",
                                       "tests/fuzz/corpus/table"};
    size_t files = 0;
    for (int d = 0; d < 3; d++) {
        DIR *dir = opendir(dirs[d]);
        if (dir == NULL) {
            print_message("[  SKIPPED ] %s is absent (run from the repository root)\n", dirs[d]);
            skip();
        }
        struct dirent *de;
        while ((de = readdir(dir)) != NULL) {
            if (de->d_name[0] == '.')
                continue;
            char path[512];
            snprintf(path, sizeof path, "%s/%s", dirs[d], de->d_name);
            void *buf = NULL;
            size_t len = 0;
            assert_int_equal(gp_lab_read_file(path, 0, &buf, &len, NULL), GP_OK);
            if (d == 0) {
                gp_lab_c3d *c = NULL;
                if (gp_lab_c3d_parse(buf, len, NULL, &c, NULL) == GP_OK)
                    gp_lab_c3d_free(c);
            } else if (d == 1) {
                gp_lab_markers *m = NULL;
                if (gp_lab_trc_parse(buf, len, &m, NULL) == GP_OK)
                    gp_lab_markers_free(m);
            } else {
                gp_lab_table *t = NULL;
                if (gp_lab_table_parse(buf, len, &t, NULL) == GP_OK) {
                    gp_lab_markers *m = NULL;
                    gp_lab_forces *f = NULL;
                    if (gp_lab_markers_from_table(t, &m, NULL) == GP_OK)
                        gp_lab_markers_free(m);
                    if (gp_lab_forces_from_table(t, NULL, 0, &f, NULL) == GP_OK)
                        gp_lab_forces_free(f);
                    gp_lab_table_free(t);
                }
            }
            free(buf);
            files++;
        }
        closedir(dir);
    }
    assert_true(files >= 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_intel_int),
        cmocka_unit_test(test_intel_float),
        cmocka_unit_test(test_dec_int),
        cmocka_unit_test(test_dec_float),
        cmocka_unit_test(test_mips_int),
        cmocka_unit_test(test_mips_float),
        cmocka_unit_test(test_plate_type2),
        cmocka_unit_test(test_plate_origin_sign),
        cmocka_unit_test(test_plate_type4),
        cmocka_unit_test(test_plate_type1),
        cmocka_unit_test(test_plate_type3),
        cmocka_unit_test(test_bad_truncated),
        cmocka_unit_test(test_bad_magic),
        cmocka_unit_test(test_bad_counts),
        cmocka_unit_test(test_bad_scale_rate),
        cmocka_unit_test(test_bad_plates),
        cmocka_unit_test(test_real_reference_values),
        cmocka_unit_test(test_real_eb015_identical),
        cmocka_unit_test(test_real_force_plates),
        cmocka_unit_test(test_fuzz_corpus_replay),
    };
    return cmocka_run_group_tests_name("lab_c3d", tests, NULL, NULL);
}
