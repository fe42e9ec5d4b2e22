/**
 * @file json_body.h
 * @brief Internal to api/: loading a request body as JSON, with the one
 *        mapping of a parse failure to a 400 "malformed_json" error.
 */
#ifndef GP_API_JSON_BODY_H
#define GP_API_JSON_BODY_H

#include <stddef.h>

#include <jansson.h>

#include "gp_api.h"

/**
 * Parse body[0..len) as JSON, rejecting duplicate keys. On failure fills
 * *err (400 malformed_json, with the line and column) and returns NULL.
 * quote_parser_text: also quote the parser's message, which can contain a
 * piece of the body — pass 0 where the body may hold patient identifiers.
 * The caller owns the returned reference (json_decref).
 */
json_t *gp_api_json_load(const char *body, size_t len, int quote_parser_text,
                         gp_api_error *err);

#endif
