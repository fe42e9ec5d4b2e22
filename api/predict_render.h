/**
 * @file predict_render.h
 * @brief Internal to api/: validate a request, run the Zhao prediction and
 *        render it with a given renderer — the one sequence behind every
 *        output format (JSON, CSV, OpenSim .sto, FHIR).
 */
#ifndef GP_API_PREDICT_RENDER_H
#define GP_API_PREDICT_RENDER_H

#include <stddef.h>

#include "gp_api.h"
#include "gp_strbuf.h"
#include "gp_zhao.h"

/** Appends the rendering of prediction r for req to b; ctx is the
 *  renderer's own (may be NULL). Sets b->failed = 2 for a non-finite value. */
typedef void (*gp_api_renderer)(gp_strbuf *b, const gp_api_request *req,
                                const gp_zhao_result *r, const void *ctx);

/**
 * Validate req (4xx in *err), predict (a failure after validation is ours:
 * 500), render with fn. On success *out is the malloc'd body (caller frees)
 * and *out_len its length. `what` names the output in error messages.
 */
gp_status gp_api_predict_render(const gp_api_request *req, gp_api_renderer fn,
                                const void *ctx, const char *what, char **out,
                                size_t *out_len, gp_api_error *err);

#endif
