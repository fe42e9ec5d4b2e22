/**
 * @file csv.h
 * @brief Readers for the validation data files: comma-separated tables with
 *        a header row, and a minimal JSON reader (enough for meta.json).
 *
 * Test-side code only (tests/validation/); the core never does I/O.
 * Every function that can fail returns 0 on success, -1 on failure, and on
 * failure writes a message naming the file and line into `err` (the caller
 * owns that buffer). Ownership: a filled vd_table / vd_json belongs to the
 * caller, who releases it with vd_table_free / vd_json_free.
 */
#ifndef GP_VALIDATION_CSV_H
#define GP_VALIDATION_CSV_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/** Size of the error buffers the validation code passes around. */
#define VD_ERR_LEN 512

/** snprintf into err (NULL-safe). */
void vd_errorf(char *err, size_t len, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/** A CSV table: header names and the cells as strings (row-major). */
typedef struct vd_table {
    char *path;       /**< copy of the file's path, for messages */
    size_t ncols;
    size_t nrows;     /**< data rows (header not counted) */
    char **names;     /**< ncols header names */
    char **cells;     /**< nrows * ncols cell strings, row-major */
    size_t *row_line; /**< the file line of each data row (1-based) */
    uint64_t fnv1a;   /**< FNV-1a 64 of the file's bytes */
    size_t bytes;     /**< file size */
} vd_table;

/**
 * Read a CSV file (comma-separated, first line the header, no quoting, CR
 * LF or LF line ends, blank trailing lines ignored). Every row must have the
 * header's column count. On failure nothing is left allocated.
 */
int vd_table_read(const char *path, vd_table *out, char *err, size_t errlen);

/** Release a table (NULL-safe, idempotent). */
void vd_table_free(vd_table *t);

/** Index of a column by name, or -1. */
long vd_table_col(const vd_table *t, const char *name);

/**
 * Parse column `name` as numbers into out[0 .. nrows-1] (the caller owns
 * out, at least t->nrows doubles). Empty cells and "NaN"/"nan" give NaN;
 * anything else not a number is an error naming file, line and column.
 */
int vd_table_numeric(const vd_table *t, const char *name, double *out,
                     char *err, size_t errlen);

/** The cell at (row, col) (a string owned by the table). */
const char *vd_table_cell(const vd_table *t, size_t row, size_t col);

/* ---- JSON ---------------------------------------------------------------- */

typedef enum vd_json_type {
    VD_JSON_NULL = 0,
    VD_JSON_BOOL,
    VD_JSON_NUMBER,
    VD_JSON_STRING,
    VD_JSON_ARRAY,
    VD_JSON_OBJECT
} vd_json_type;

/** A JSON value. Arrays and objects own `count` items (objects also keys). */
typedef struct vd_json {
    vd_json_type type;
    int boolean;
    double number;
    char *string;           /**< UTF-8, NUL-terminated (strings only) */
    size_t count;
    char **keys;            /**< objects: count keys */
    struct vd_json *items;  /**< arrays and objects: count values */
    long line;              /**< line of the value's first character */
} vd_json;

/** Parse a whole JSON file. On failure nothing is left allocated. */
int vd_json_read(const char *path, vd_json *out, uint64_t *fnv1a,
                 char *err, size_t errlen);

/** Release a value (NULL-safe). */
void vd_json_free(vd_json *v);

/** Member of an object by key, or NULL (also NULL if v is not an object). */
const vd_json *vd_json_get(const vd_json *v, const char *key);

/**
 * The finite number at a dotted key path ("a.b.c") below root, or -1 with a
 * message naming file and line in err.
 */
int vd_json_path_number(const vd_json *root, const char *file, const char *keys, double *out,
                        char *err);

/* ---- writing a report file whole or not at all ---------------------------- */

/** Path of the temporary file a report is written to before it replaces
 *  `path`; PATH_MAX-sized buffers are enough. */
#define VD_TMP_LEN 4200

/**
 * Open `path`.tmp for writing (its name in tmp, VD_TMP_LEN bytes). NULL with
 * a message in err when the path is too long or the file cannot be created.
 */
FILE *vd_create_tmp(const char *path, char *tmp, char *err, size_t errlen);

/**
 * Close f (opened by vd_create_tmp as tmp) and rename it over path; on any
 * write, close or rename error remove tmp, write err and return -1.
 */
int vd_replace_with_tmp(FILE *f, const char *tmp, const char *path, char *err,
                        size_t errlen);

/** FNV-1a 64 of a byte buffer (the file fingerprints in validation.md). */
uint64_t vd_fnv1a(const unsigned char *p, size_t n);

#endif /* GP_VALIDATION_CSV_H */
