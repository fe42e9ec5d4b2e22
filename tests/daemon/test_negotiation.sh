#!/bin/sh
# gaitpredictd: content negotiation and shared caches on /v1/predictions —
# a response chosen by Accept says Vary: Accept (on misses, hits from memory
# and from SQLite, 304s, exports and errors after negotiation), one fixed by
# format= does not; q values and wildcards; an Accept naming nothing served
# is 406 listing what is. And what a client reads back: the echoed inputs in
# their shortest exact form, "cached":true on a hit, every problem of a bad
# request with its unit and range.
here=$(dirname "$0")
. "$here/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"

Q='leg_length_m=0.89&body_mass_kg=74.3&cadence_steps_per_min=113&samples=11'
JSON='Content-Type: application/json'
# Hits from SQLite and from memory are told apart here (a second ask from
# SQLite, a third from memory): the daemon stores a first ask
# (--cache-min-uses 1), as the rule was before test_cache_admission.sh's.
GAITPREDICT_CACHE_MIN_USES=1
export GAITPREDICT_CACHE_MIN_USES

vary_accept() { [ "$(header Vary)" = Accept ] || { echo "Vary: '$(header Vary)'"; return 1; }; }
no_vary() { [ -z "$(header Vary)" ] || { echo "unexpected Vary: $(header Vary)"; return 1; }; }
ctype_is() { header Content-Type | grep -q "^$1" || { echo "Content-Type: $(header Content-Type)"; return 1; }; }

t_accept_csv_varies() {
    http GET "/v1/predictions?$Q" -H 'Accept: text/csv' && status_is 200 && ctype_is text/csv &&
        vary_accept && header Cache-Control | grep -q public || return 1
    # the same URL for another client: JSON, and it varies too
    http GET "/v1/predictions?$Q" && status_is 200 && ctype_is application/json && vary_accept
}
t_hits_vary() {
    # the second and third asks come from SQLite, then from memory
    for i in 1 2 3; do
        http GET "/v1/predictions?$Q" -H 'Accept: text/csv' && status_is 200 && vary_accept || return 1
    done
    [ "$(header X-Cache)" = hit ] && ctype_is text/csv
}
t_not_modified_varies() {
    http GET "/v1/predictions?$Q" && tag=$(header ETag) && [ -n "$tag" ] || return 1
    http GET "/v1/predictions?$Q" -H "If-None-Match: $tag" && status_is 304 && vary_accept
}
t_format_param_does_not_vary() {
    http GET "/v1/predictions?$Q&format=csv" -H 'Accept: application/json' && status_is 200 &&
        ctype_is text/csv && no_vary || return 1
    # format= wins even over an Accept nothing here could meet
    http GET "/v1/predictions?$Q&format=json" -H 'Accept: text/html' && status_is 200 &&
        ctype_is application/json && no_vary
}
t_406_lists_what_is_served() {
    http GET "/v1/predictions?$Q" -H 'Accept: text/html' && status_is 406 && vary_accept &&
        ctype_is application/json && body_has '"code":"not_acceptable"' &&
        body_has 'application/json, text/csv, application/fhir+json' &&
        body_has 'format=json|csv|sto|grf_mot|external_loads_xml|fhir' || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: application/json;q=0' && status_is 406 || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: image/*, application/xml' && status_is 406 || return 1
    http POST /v1/predictions -H "$JSON" -H 'Accept: text/plain' \
        -d '{"leg_length_m":0.89,"body_mass_kg":74.3,"cadence_steps_per_min":113}' &&
        status_is 406 && vary_accept
}
t_q_values_and_wildcards() {
    http GET "/v1/predictions?$Q" -H 'Accept: text/csv;q=0.5, application/json' && status_is 200 &&
        ctype_is application/json || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: application/json;q=0.5, text/csv' && status_is 200 &&
        ctype_is text/csv || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: text/*' && status_is 200 && ctype_is text/csv || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: */*' && status_is 200 && ctype_is application/json || return 1
    # what a browser sends
    http GET "/v1/predictions?$Q" \
        -H 'Accept: text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8' &&
        status_is 200 && ctype_is application/json
}
t_post_and_fhir_vary() {
    http POST /v1/predictions -H "$JSON" -H 'Accept: text/csv' \
        -d '{"leg_length_m":0.89,"body_mass_kg":74.3,"cadence_steps_per_min":113,"samples":5}' &&
        status_is 200 && ctype_is text/csv && vary_accept || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: application/fhir+json' && status_is 200 &&
        ctype_is application/fhir+json && vary_accept && [ "$(header Cache-Control)" = no-store ]
}
t_echo_shortest_and_cached_true() {
    q='leg_length_m=0.89&body_mass_kg=74.3&cadence_strides_per_s=0.94&samples=5'
    http GET "/v1/predictions?$q" && status_is 200 &&
        body_has '"input":{"leg_length_m":0.89,"body_mass_kg":74.3,"cadence_strides_per_s":0.94}' || return 1
    for i in 1 2; do # from SQLite, then from memory
        http GET "/v1/predictions?$q" && status_is 200 && [ "$(header X-Cache)" = hit ] &&
            head -c 30 "$T/body" | grep -q '^{"cached":true,"api_version":' &&
            body_has '"leg_length_m":0.89,' || { head -c 60 "$T/body"; echo; return 1; }
        # the whole body arrived and is JSON (Content-Length matches the shorter body)
        python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["cached"] is True' "$T/body" || return 1
    done
}
t_every_problem_with_unit_and_range() {
    http GET '/v1/predictions?samples=5' && status_is 422 || return 1
    python3 - "$T/body" <<'EOF' || return 1
import json, sys
e = json.load(open(sys.argv[1]))["error"]
assert e["code"] == "missing_field" and e["field"] == "leg_length_m or leg_length_cm", e
fields = [x["field"] for x in e["errors"]]
assert fields == ["leg_length_m or leg_length_cm", "body_mass_kg",
                  "cadence_steps_per_min or cadence_strides_per_s"], fields
assert "60..120 cm" in e["errors"][0]["message"], e
assert "30..250 kg" in e["errors"][1]["message"], e
EOF
    http POST /v1/predictions -H "$JSON" -d '{"leg_length_cm":null,"body_mass_kg":"72","cadence_steps_per_min":110}' &&
        status_is 422 && body_has '"field":"leg_length_cm"' &&
        body_has 'leg_length_cm must be a number between 60 and 120 cm (got null)' &&
        body_has 'body_mass_kg must be a number between 30 and 250 kg (got a string)'
}

check start start_daemon
check accept_csv_varies t_accept_csv_varies
check cache_hits_vary t_hits_vary
check not_modified_varies t_not_modified_varies
check format_param_does_not_vary t_format_param_does_not_vary
check unacceptable_is_406_listing_served t_406_lists_what_is_served
check q_values_and_wildcards t_q_values_and_wildcards
check post_and_fhir_vary t_post_and_fhir_vary
check echo_shortest_and_cached_true t_echo_shortest_and_cached_true
check every_problem_with_unit_and_range t_every_problem_with_unit_and_range
check daemon_stops_cleanly stop_daemon
finish
