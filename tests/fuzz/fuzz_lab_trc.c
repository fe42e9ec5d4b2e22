/**
 * @file fuzz_lab_trc.c
 * @brief libFuzzer harness: gp_lab_trc_parse on arbitrary bytes.
 */
#include <stddef.h>
#include <stdint.h>

#include "gp_lab.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gp_lab_markers *m = NULL;
    gp_lab_error e;
    char msg[400];
    if (gp_lab_trc_parse(data, size, &m, &e) != GP_OK) {
        gp_lab_error_format(&e, msg, sizeof msg);
        return 0;
    }
    if (m->n_markers > 0)
        (void)gp_lab_markers_find(m, m->names[m->n_markers - 1]);
    gp_lab_markers_free(m);
    return 0;
}
