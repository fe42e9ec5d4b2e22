/**
 * @file gp_model.h
 * @brief The model table: every gait predictor the product serves, by name.
 *        The API, CLI, exports and page reach models only through it, so a
 *        new model is a folder in core/ and a row here.
 */
#ifndef GP_MODEL_H
#define GP_MODEL_H

#include "gp_error.h"
#include "gp_gait.h"
#include "gp_zhao.h"

typedef enum gp_model_id {
    /** The data-driven reference (gp_reference.h): the default, because it
     *  is the model at or below the normative mean (docs/validation.md). */
    GP_MODEL_REFERENCE = 0,
    /** Zhao et al. 2026 (gp_zhao.h), with its variants. */
    GP_MODEL_ZHAO2026 = 1,
    GP_MODEL_COUNT
} gp_model_id;

#define GP_MODEL_DEFAULT GP_MODEL_REFERENCE

/** One row. The options are gp_zhao_options: `samples` for every model;
 *  `variant` and `double_support_fraction` only where takes_zhao_options. */
typedef struct gp_model {
    const char *name;
    const char *version;
    /** One sentence: what the model is. */
    const char *summary;
    /** 1: takes variant and double_support_fraction (zhao2026). */
    int takes_zhao_options;
    gp_status (*validate)(const gp_gait_input *in, const gp_zhao_options *opt,
                          gp_field_error *err);
    gp_status (*predict)(const gp_gait_input *in, const gp_zhao_options *opt,
                         gp_gait_result *res, gp_field_error *err);
} gp_model;

/** The row of a model id, or NULL for a bad id. */
const gp_model *gp_model_get(gp_model_id id);
/** The id of a model name; writes *out only on success (else GP_EVARIANT). */
gp_status gp_model_from_name(const char *name, gp_model_id *out);

#endif /* GP_MODEL_H */
