/**
 * @file gp_api_records.h
 * @brief The API layer's part of patient-linked records: the body of
 *        POST /v1/records (a prediction request that names a patient and a
 *        clinician) to a validated gp_api_request, and identifier checks.
 *
 * Error messages never repeat a patient or clinician identifier, nor any
 * text of the body (jansson's "near '...'" is dropped), so they are safe to
 * log. Depends on gp_api.h and jansson; thread-safe, no global state.
 */
#ifndef GP_API_RECORDS_H
#define GP_API_RECORDS_H

#include <stddef.h>

#include "gp_api.h"

/** Longest patient or clinician identifier (bytes). */
#define GP_API_ID_MAX 64

typedef struct gp_api_record_request {
    gp_api_request req;                  /**< parsed and validated */
    char patient_id[GP_API_ID_MAX + 1];
    char clinician_id[GP_API_ID_MAX + 1];
    char *inputs_json; /**< malloc'd: the prediction fields, compact, keys sorted */
} gp_api_record_request;

/**
 * Parse and validate {"patient_id", "clinician_id", <prediction fields>}.
 * On success the caller frees with gp_api_record_request_free. On failure
 * *out holds nothing to free and *err says why (400 malformed_json, 422 as
 * gp_api_parse_json and gp_api_validate, plus missing_field / invalid_value
 * for the identifiers).
 */
gp_status gp_api_parse_record_json(const char *body, size_t len, gp_api_record_request *out,
                                   gp_api_error *err);
void gp_api_record_request_free(gp_api_record_request *r);

/** 1..64 characters of [A-Za-z0-9._:/-]: safe in any log, URL or file name. */
int gp_api_id_valid(const char *s);

#endif /* GP_API_RECORDS_H */
