/**
 * @file c3d_writer.h
 * @brief Test helper: writes small C3D files with known contents in any
 *        processor format (Intel 84, DEC 85, MIPS 86) and storage type.
 *        Used by the tests and to generate the fuzz seed corpus.
 */
#ifndef GP_TEST_C3D_WRITER_H
#define GP_TEST_C3D_WRITER_H

#include <stddef.h>

#define C3DW_MAX_PLATES 4

typedef struct c3dw_plate {
    int type;               /* 1..4 */
    double corners[12];     /* 4 corners x (x, y, z), POINT:UNITS */
    double origin[3];       /* POINT:UNITS */
    int channel[8];         /* 1-based analog channels */
    double cal[36];         /* CAL_MATRIX, column-major (type 4) */
} c3dw_plate;

typedef struct c3dw_spec {
    int proc;               /* 84, 85, 86 */
    int float_storage;      /* 1: POINT:SCALE negative, float data */
    double scale;           /* |POINT:SCALE| */
    double rate;            /* POINT:RATE [Hz] */
    const char *units;      /* POINT:UNITS, e.g. "mm" */
    int first_frame;        /* header word 4 */
    size_t n_points, n_frames;
    const double *xyz;      /* [n_frames][n_points][3] in POINT:UNITS */
    const int *invalid;     /* [n_frames][n_points], 1: residual -1 (may be NULL) */
    int residual_byte;      /* low byte of the residual word of valid points */
    size_t n_analog, per_frame;
    const double *analog;   /* [n_frames*per_frame][n_analog] stored values */
    const double *an_scale; /* [n_analog] ANALOG:SCALE (NULL: 1) */
    const double *an_offset;/* [n_analog] ANALOG:OFFSET (NULL: 0) */
    double gen_scale;       /* ANALOG:GEN_SCALE (0 means 1) */
    const char *const *an_units; /* [n_analog] ANALOG:UNITS (NULL: "N") */
    size_t n_plates;
    c3dw_plate plates[C3DW_MAX_PLATES];
    /* deliberate faults for the malformed-input tests */
    int omit_cal;           /* no FORCE_PLATFORM:CAL_MATRIX */
    int point_used_override;/* if > 0: POINT:USED and header word 2 */
    int huge_param;         /* a parameter whose dimensions run past the section */
    int short_scale;        /* ANALOG:SCALE with one value too few */
} c3dw_spec;

/** The whole file, malloc'd (*len bytes); NULL on allocation failure. */
unsigned char *c3dw_write(const c3dw_spec *s, size_t *len);

#endif
