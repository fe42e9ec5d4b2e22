/**
 * @file fuzz_lab_table.c
 * @brief libFuzzer harness: gp_lab_table_parse (.mot/.sto or CSV) on
 *        arbitrary bytes, then markers and force plates picked out of it.
 */
#include <stddef.h>
#include <stdint.h>

#include "gp_lab.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gp_lab_table *t = NULL;
    gp_lab_error e;
    char msg[400];
    if (gp_lab_table_parse(data, size, &t, &e) != GP_OK) {
        gp_lab_error_format(&e, msg, sizeof msg);
        return 0;
    }
    gp_lab_markers *m = NULL;
    if (gp_lab_markers_from_table(t, &m, &e) == GP_OK)
        gp_lab_markers_free(m);
    gp_lab_forces *f = NULL;
    if (gp_lab_forces_from_table(t, NULL, 0, &f, &e) == GP_OK) {
        gp_lab_forces *g = NULL;
        if (gp_lab_forces_average(f, 3, &g, NULL) == GP_OK)
            gp_lab_forces_free(g);
        gp_lab_forces_free(f);
    }
    (void)gp_lab_table_key(t, "nRows");
    gp_lab_table_free(t);
    return 0;
}
