/**
 * @file fuzz_lab_c3d.c
 * @brief libFuzzer harness: gp_lab_c3d_parse on arbitrary bytes, then the
 *        consumers of its result (lookups, averaging to frames).
 */
#include <stddef.h>
#include <stdint.h>

#include "gp_lab.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gp_lab_c3d *c = NULL;
    gp_lab_error e;
    char msg[400];
    if (gp_lab_c3d_parse(data, size, NULL, &c, &e) != GP_OK) {
        gp_lab_error_format(&e, msg, sizeof msg);
        return 0;
    }
    (void)gp_lab_c3d_find(c, "POINT", "LABELS");
    (void)gp_lab_markers_find(c->markers, "LASI");
    if (c->forces != NULL && c->analog->per_frame > 0) {
        gp_lab_forces *f = NULL;
        if (gp_lab_forces_average(c->forces, c->analog->per_frame, &f, NULL) == GP_OK)
            gp_lab_forces_free(f);
    }
    gp_lab_c3d_free(c);
    return 0;
}
