/** @file testutil.h  @brief Shared helpers for the core unit tests. */
#ifndef GP_TESTUTIL_H
#define GP_TESTUTIL_H

#include <stddef.h>

#include "gp_zhao.h"

/** Reference subject: Fukuchi WBDS01 (0.89 m, 74.3 kg, 112.85 steps/min). */
gp_zhao_input tu_reference_input(void);

/** A result bound to heap storage (freed by tu_result_free). */
typedef struct tu_result {
    gp_zhao_result r;
    void *storage;
} tu_result;

void tu_result_alloc(tu_result *t, size_t samples);
void tu_result_free(tu_result *t);

/** Predict or fail the test. */
void tu_predict(const gp_zhao_input *in, const gp_zhao_options *opt, tu_result *t);

/** Fail unless |a - b| <= tol (doubles; cmocka 1.1 compares floats only). */
#define TU_NEAR(a, b, tol) tu_near((a), (b), (tol), #a, #b, __FILE__, __LINE__)
void tu_near(double a, double b, double tol, const char *ea, const char *eb,
             const char *file, int line);

/** max |x| over a series */
double tu_max_abs(const double *x, size_t n);

#endif
