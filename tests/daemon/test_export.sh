#!/bin/sh
# gaitpredictd: the web page and the exports, end to end on 127.0.0.1 —
# / and /web/* embedded (types, CSP), /v1/version inputs, format= and
# Accept negotiation (json, csv, sto, fhir), patient_reference checks,
# POST bodies with output options, no caching of exports; opensim_model,
# the ground reactions (.mot) and ExternalLoads XML, and download names
# built from the patient, model, version and inputs; the FHIR CodeSystem
# at its canonical URL. The browser tests (tests/browser) validate the
# FHIR Bundle against the R4 schema, tests/fhir with Medplum.
here=$(dirname "$0")
. "$here/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"

Q='leg_length_cm=92&body_mass_kg=72&cadence_steps_per_min=110&samples=11'
JSON='Content-Type: application/json'

t_page() {
    http GET / && status_is 200 && [ "$(header Content-Type)" = "text/html; charset=utf-8" ] &&
        body_has '<form id="predict-form"' && body_has '/web/app.js' &&
        header Content-Security-Policy | grep -q "default-src 'none'" || return 1
    for f in app.js plot.js app.css; do
        http GET "/web/$f" && status_is 200 || return 1
    done
    http GET /web/app.js && header Content-Type | grep -q '^text/javascript' &&
        http GET /web/app.css && header Content-Type | grep -q '^text/css' &&
        ! grep -q 'https\?://' "$T/body"
}
t_no_cdn() {
    for f in / /web/app.js /web/plot.js /web/app.css; do
        http GET "$f" || return 1
        # the only URLs in the assets: the SVG namespace
        if grep -o 'https\?://[^"'"'"' )]*' "$T/body" | grep -v '^http://www.w3.org/2000/svg$' | grep -q .; then
            echo "$f loads something from outside"; return 1
        fi
    done
}
t_version_inputs() {
    http GET /v1/version && status_is 200 && body_has '"inputs":{"leg_length_m":{' &&
        body_has '"leg_length_in":{"quantity":"leg_length","unit":"in","min":23.62' &&
        body_has '"body_mass_lb":{"quantity":"body_mass","unit":"lb","min":66.13'
}
t_inch_pound_fields() {
    http GET '/v1/predictions?leg_length_in=36&body_mass_lb=160&cadence_steps_per_min=110&samples=3' &&
        status_is 200 && body_has '"leg_length_m":0.914[34]' || return 1
    http GET '/v1/predictions?leg_length_in=50&body_mass_lb=160&cadence_steps_per_min=110' &&
        status_is 422 && body_has 'leg_length_in must be between 23.6221 and 47.244 in (got 50)'
}
t_format_csv_equals_accept_csv() {
    http GET "/v1/predictions?$Q&format=csv" && status_is 200 &&
        header Content-Type | grep -q '^text/csv' || return 1
    cp "$T/body" "$T/a.csv"
    http GET "/v1/predictions?$Q" -H 'Accept: text/csv' && cmp -s "$T/body" "$T/a.csv" || return 1
    # format wins over Accept
    http GET "/v1/predictions?$Q&format=json" -H 'Accept: text/csv' && body_has '^{"cached"'
}
t_sto() {
    http GET "/v1/predictions?$Q&format=sto" && status_is 200 || return 1
    header Content-Disposition |
        grep -q 'attachment; filename="gaitpredict_reference-1.0.0_leg92cm_mass72kg_cad110spm_gait2392.sto"' &&
        [ "$(header Cache-Control)" = no-store ] || return 1
    # the default model: time, 7 + 7, the ankle angles, and both band edges of those 16
    sed -n 2,5p "$T/body" | tr '\n' ' ' | grep -q '^version=1 nRows=11 nColumns=49 inDegrees=yes $' || return 1
    n=$(sed '1,/^endheader$/d' "$T/body" | wc -l)
    [ "$n" -eq 12 ] || { echo "rows+labels $n"; return 1; }
    sed '1,/^endheader$/d' "$T/body" | head -1 | cut -f1-3 | grep -q "^time	hip_flexion_r	knee_angle_r$" &&
        sed '1,/^endheader$/d' "$T/body" | awk -F'\t' 'NF != 49 { exit 1 }' || return 1
    # zhao2026: the original 15 columns
    http GET "/v1/predictions?$Q&format=sto&model=zhao2026" && status_is 200 || return 1
    sed -n 2,5p "$T/body" | tr '\n' ' ' | grep -q '^version=1 nRows=11 nColumns=15 inDegrees=yes $' &&
        sed '1,/^endheader$/d' "$T/body" | awk -F'\t' 'NF != 15 { exit 1 }'
}
t_fhir() {
    http GET "/v1/predictions?$Q&format=fhir&patient_reference=Patient/p-9" && status_is 200 &&
        header Content-Type | grep -q '^application/fhir+json' || return 1
    body_has '"resourceType":"Bundle"' && body_has '"resourceType":"DiagnosticReport"' &&
        body_has '"subject":{"reference":"Patient/p-9"}' &&
        [ "$(grep -o '"resourceType":"Observation"' "$T/body" | wc -l)" -eq 18 ] &&
        body_has '"system":"http://unitsofmeasure.org","code":"N.m"' || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: application/fhir+json' && status_is 200 &&
        body_has '"resourceType":"Bundle"' && ! body_has '"subject"'
}
t_fhir_post_body_options() {
    http POST /v1/predictions -H "$JSON" \
        -d '{"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"samples":11,"format":"fhir","patient_reference":"urn:uuid:0f8fad5b-d9cb-469f-a165-70867728950e"}' &&
        status_is 200 && body_has '"reference":"urn:uuid:0f8fad5b-d9cb-469f-a165-70867728950e"' || return 1
    http POST /v1/predictions -H "$JSON" \
        -d '{"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"samples":11,"format":"csv"}' &&
        status_is 200 && head -1 "$T/body" | grep -q '^# model=reference' &&
        grep -v '^# ' "$T/body" | head -1 | grep -q '^cycle_fraction,'
}
t_export_errors() {
    http GET "/v1/predictions?$Q&format=xml" && status_is 422 && body_has '"field":"format"' || return 1
    http GET "/v1/predictions?$Q&format=fhir&patient_reference=Patient/%3Cx%3E" && status_is 422 &&
        body_has '"field":"patient_reference"' || return 1
    http GET "/v1/predictions?$Q&patient_reference=Patient/1" && status_is 422 &&
        body_has '"field":"patient_reference"' && body_has 'not to JSON' || return 1
    http GET "/v1/predictions?$Q&format=sto&format=csv" && status_is 422 &&
        body_has '"code":"duplicate_field"' || return 1
    http GET "/v1/predictions?leg_length_cm=200&body_mass_kg=72&cadence_steps_per_min=110&format=sto" &&
        status_is 422 && body_has 'between 60 and 120 cm'
}
t_exports_not_cached() {
    # asked twice: with the default --cache-min-uses 2 a prediction's second
    # ask is the one stored, so only a second ask could store an export
    for ask in 1 2; do
        http GET '/v1/predictions?leg_length_cm=91&body_mass_kg=71&cadence_steps_per_min=111&format=fhir' &&
            status_is 200 && [ -z "$(header X-Cache)" ] || return 1
    done
    # then the same inputs as JSON, twice: stored. The write-behind thread
    # stores rows in the order they came, so once the JSON row is in, a row
    # of the exports would be too: the inputs' only row is the JSON one.
    for ask in 1 2; do
        http GET '/v1/predictions?leg_length_cm=91&body_mass_kg=71&cadence_steps_per_min=111' &&
            status_is 200 || return 1
    done
    n() { sqlite3 "$DB" "SELECT count(*) FROM cache WHERE instr(key, 'body_mass_kg=71;') > 0 $1"; }
    i=0
    while [ $i -lt 100 ] && [ "$(n "AND instr(key, 'format=json;') > 0")" = 0 ]; do
        sleep 0.05
        i=$((i + 1))
    done
    [ "$(n "AND instr(key, 'format=json;') > 0")" = 1 ] && [ "$(n '')" = 1 ] ||
        { sqlite3 "$DB" "SELECT key FROM cache WHERE instr(key, 'body_mass_kg=71;') > 0"; return 1; }
}

t_opensim_model() {
    http GET "/v1/predictions?$Q&format=sto&opensim_model=rajagopal2015" && status_is 200 &&
        body_has '^opensim_model=rajagopal2015$' &&
        header Content-Disposition | grep -q '_rajagopal2015\.sto"$' || return 1
    # knee flexion positive: the first right knee angle (column 3) is >= 0 here, < 0 by default
    k=$(sed '1,/^endheader$/d' "$T/body" | sed -n 2p | cut -f3)
    awk -v k="$k" 'BEGIN { exit !(k >= 0) }' || return 1
    http POST /v1/predictions -H "$JSON" \
        -d '{"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"samples":11,"format":"sto","opensim_model":"gait2392"}' &&
        status_is 200 && body_has '^opensim_model=gait2392$' || return 1
    k=$(sed '1,/^endheader$/d' "$T/body" | sed -n 2p | cut -f3)
    awk -v k="$k" 'BEGIN { exit !(k <= 0) }' || return 1
    http GET "/v1/predictions?$Q&format=sto&opensim_model=nope" && status_is 422 &&
        body_has '"field":"opensim_model"' && body_has 'gait2392 (default), rajagopal2015' || return 1
    http GET "/v1/predictions?$Q&format=csv&opensim_model=rajagopal2015" && status_is 422 &&
        body_has '"field":"opensim_model"' && body_has 'format=sto' || return 1
    http GET "/v1/predictions?$Q&opensim_model=gait2392" && status_is 422 &&
        body_has '"field":"opensim_model"'
}
t_grf_mot_and_xml() {
    http GET "/v1/predictions?$Q&format=grf_mot&patient_reference=Patient/p-9" && status_is 200 &&
        header Content-Type | grep -q '^text/plain' && [ "$(header Cache-Control)" = no-store ] &&
        body_has '^nColumns=19$' && body_has '^body_mass_kg=72$' &&
        header Content-Disposition |
        grep -q 'filename="gaitpredict_p-9_reference-1.0.0_leg92cm_mass72kg_cad110spm_grf.mot"' || return 1
    sed '1,/^endheader$/d' "$T/body" | head -1 | cut -f1-3 | grep -q '^time	ground_force_vx	ground_force_vy$' || return 1
    http GET "/v1/predictions?$Q&format=external_loads_xml&patient_reference=Patient/p-9" && status_is 200 &&
        header Content-Type | grep -q '^application/xml' &&
        body_has '<datafile>gaitpredict_p-9_reference-1.0.0_leg92cm_mass72kg_cad110spm_grf.mot</datafile>' &&
        header Content-Disposition | grep -q '_p-9_reference-1.0.0_leg92cm_mass72kg_cad110spm_external_loads.xml"' || return 1
    http GET "/v1/predictions?$Q&format=grf_mot&normalisation=body_mass" && status_is 422 &&
        body_has '"field":"normalisation"'
}
t_csv_download_names() {
    http GET "/v1/predictions?$Q&format=csv" && status_is 200 &&
        header Content-Disposition | grep -q 'attachment; filename="gaitpredict_reference-1.0.0_leg92cm_mass72kg_cad110spm.csv"' &&
        header Cache-Control | grep -q '^public' || return 1
    cp "$T/body" "$T/plain.csv"
    # two patients: two names, the same (cached) table, kept out of shared caches
    http GET "/v1/predictions?$Q&format=csv&patient_reference=Patient/a-1" && status_is 200 &&
        header Content-Disposition | grep -q 'filename="gaitpredict_a-1_reference-' &&
        [ "$(header Cache-Control)" = "private, no-store" ] && cmp -s "$T/body" "$T/plain.csv" || return 1
    http GET "/v1/predictions?$Q" -H 'Accept: text/csv' -G --data-urlencode 'patient_reference=https://h.example/fhir/Patient/b-2' &&
        status_is 200 && header Content-Disposition | grep -q 'filename="gaitpredict_b-2_reference-' || return 1
    # JSON is no download: no name, and no patient
    http GET "/v1/predictions?$Q" && [ -z "$(header Content-Disposition)" ]
}

# issue 13: the CodeSystem at the canonical URL Bundles carry; by default
# /fhir/CodeSystem/gaitpredict on the listen address, so it resolves here
t_fhir_codesystem_default_url() {
    U="http://127.0.0.1:$PORT/fhir/CodeSystem/gaitpredict"
    grep -q "event=fhir_codesystem url=$U" "$LOG" || { echo "no start line with $U"; return 1; }
    http GET /fhir/CodeSystem/gaitpredict && status_is 200 &&
        header Content-Type | grep -q '^application/fhir+json' &&
        body_has '^{"resourceType":"CodeSystem","id":"gaitpredict","url":"'"$U"'"' &&
        body_has '"content":"complete"' && body_has '"code":"total-grf-anterior-band-upper"' ||
        return 1
    cp "$T/body" "$T/cs.json"
    # rendered once at start (the log says its size) and those bytes served
    # to every GET: the same length, and the second GET the same to the byte
    n=$(sed -n "s|.*event=fhir_codesystem url=$U bytes=\([0-9]*\).*|\1|p" "$LOG")
    [ -n "$n" ] && [ "$(wc -c <"$T/cs.json")" -eq "$n" ] ||
        { echo "served $(wc -c <"$T/cs.json") bytes, start line says '${n}'"; return 1; }
    http GET /fhir/CodeSystem/gaitpredict && status_is 200 && cmp -s "$T/body" "$T/cs.json" ||
        { echo "the second GET differs"; return 1; }
    http HEAD /fhir/CodeSystem/gaitpredict -I && status_is 200 || return 1
    http GET "/v1/predictions?$Q&format=fhir" && status_is 200 || return 1
    # every coding of ours names that URL and a code the served CodeSystem has;
    # Observations: category exam, effectiveDateTime = issued
    python3 - "$T/body" "$T/cs.json" "$U" <<'PY'
import json, sys
b, cs, url = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
codes = {c["code"] for c in cs["concept"]}
n = 0
for e in b["entry"]:
    r = e["resource"]
    if r["resourceType"] == "CodeSystem":
        assert r["url"] == url, r["url"]
        continue
    for c in [r["code"]] + [k["code"] for k in r.get("component", [])]:
        assert c["coding"][0]["system"] == url and c["coding"][0]["code"] in codes, c
        n += 1
    assert r["effectiveDateTime"] == r["issued"] == b["timestamp"], r["resourceType"]
    if r["resourceType"] == "Observation":
        assert r["category"][0]["coding"][0]["code"] == "exam"
assert n == 1 + 18 * 3, n
PY
}
# an operator's public URL: carried as given, still served here, no key
# needed (terminology, no patient data); bad URLs stop the start
t_fhir_codesystem_configured_url() {
    U=https://gait.hospital.test/gp/fhir/CodeSystem/gaitpredict
    stop_daemon && start_daemon --anonymous off --fhir-codesystem-url "$U" || return 1
    http GET /fhir/CodeSystem/gaitpredict && status_is 200 && body_has '"url":"'"$U"'"' ||
        return 1
    http POST /fhir/CodeSystem/gaitpredict && status_is 405 || return 1
    for bad in 'https://h.test/fhir/CodeSystem/gaitpredict?x=1|must have no query (?) or fragment (#)' \
        'urn:gaitpredict:fhir:CodeSystem:gait-series|must start with http:// or https://' \
        'https://h.test/fhir/CodeSystem/series|must end in /CodeSystem/gaitpredict'; do
        timeout 10 "$GAITPREDICTD" --port 0 --db "$T/x.sqlite" --fhir-codesystem-url "${bad%%|*}" \
            >/dev/null 2>"$T/err" && { echo "started with ${bad%%|*}"; return 1; }
        grep -qF -- "--fhir-codesystem-url ${bad#*|}" "$T/err" || { cat "$T/err"; return 1; }
    done
    GAITPREDICT_FHIR_CODESYSTEM_URL=ftp://h/CodeSystem/gaitpredict timeout 10 "$GAITPREDICTD" --port 0 \
        --db "$T/x.sqlite" >/dev/null 2>"$T/err" && return 1
    grep -qF 'GAITPREDICT_FHIR_CODESYSTEM_URL must start with http:// or https://' "$T/err"
}

start_daemon || { finish; }
check web_page_and_assets t_page
check web_assets_load_nothing_from_outside t_no_cdn
check version_lists_input_ranges t_version_inputs
check inch_and_pound_fields t_inch_pound_fields
check format_csv_equals_accept_csv t_format_csv_equals_accept_csv
check export_sto t_sto
check export_fhir_get_and_accept t_fhir
check export_post_body_options t_fhir_post_body_options
check export_errors t_export_errors
check exports_are_not_cached t_exports_not_cached
check export_opensim_model t_opensim_model
check export_grf_mot_and_external_loads_xml t_grf_mot_and_xml
check csv_download_names t_csv_download_names
check fhir_codesystem_served_at_the_default_url t_fhir_codesystem_default_url
check fhir_codesystem_configured_url t_fhir_codesystem_configured_url
check daemon_stops_cleanly stop_daemon
finish
