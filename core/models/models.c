/**
 * @file models.c
 * @brief The model table (gp_model.h).
 */
#include <string.h>

#include "gp_model.h"
#include "gp_reference.h"

static gp_status reference_validate(const gp_gait_input *in, const gp_zhao_options *opt,
                                    gp_field_error *err)
{
    return gp_reference_validate(in, opt ? opt->samples : 0, err);
}

static gp_status reference_predict(const gp_gait_input *in, const gp_zhao_options *opt,
                                   gp_gait_result *res, gp_field_error *err)
{
    if (!opt)
        return GP_EINVAL;
    return gp_reference_predict(gp_reference_builtin(), in, opt->samples, res, err);
}

static const gp_model TABLE[GP_MODEL_COUNT] = {
    [GP_MODEL_REFERENCE] = {GP_REFERENCE_MODEL_NAME, GP_REFERENCE_MODEL_VERSION,
                            "Normative curves of measured healthy treadmill walking (Fukuchi "
                            "2018), scaled to the patient's leg length and mass (Hof 1996), "
                            "with 90 % prediction bands.",
                            0, reference_validate, reference_predict},
    [GP_MODEL_ZHAO2026] = {GP_ZHAO_MODEL_NAME, GP_ZHAO_MODEL_VERSION,
                           "Zhao et al. (2026): Fourier joint angles driving a rigid-body "
                           "model from leg length, mass and cadence; no bands, no ankle angle.",
                           1, gp_zhao_validate, gp_zhao_predict},
};

const gp_model *gp_model_get(gp_model_id id)
{
    if ((int)id < 0 || id >= GP_MODEL_COUNT)
        return NULL;
    return &TABLE[id];
}

gp_status gp_model_from_name(const char *name, gp_model_id *out)
{
    if (!name || !out)
        return GP_EINVAL;
    for (int i = 0; i < GP_MODEL_COUNT; i++)
        if (strcmp(name, TABLE[i].name) == 0) {
            *out = (gp_model_id)i;
            return GP_OK;
        }
    return GP_EVARIANT;
}
