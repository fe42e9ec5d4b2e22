#!/bin/sh
# gaitpredictd end to end: the real daemon on 127.0.0.1, a free port and a
# temporary database; every endpoint and error status, the cache (hit,
# restart, model version, concurrency, a locked database), hostile
# requests, start-up errors and graceful shutdown.
here=$(dirname "$0")
. "$here/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"

Q='leg_length_cm=92&body_mass_kg=72&cadence_steps_per_min=110&samples=11'
J='{"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"samples":11}'
JSON='Content-Type: application/json'
# The cache tests here are about the store itself (a miss written, then a
# hit from SQLite, across a restart, under a lock, one row for 32 at once):
# every daemon stores its first ask (--cache-min-uses 1). The default rule,
# a first ask not stored, has its own tests (test_cache_admission.sh).
GAITPREDICT_CACHE_MIN_USES=1
export GAITPREDICT_CACHE_MIN_USES

t_health() {
    http GET /v1/health && status_is 200 && body_has '"status":"ok"' && body_has '"database":"ok"'
}
t_version() {
    http GET /v1/version && status_is 200 && body_has '"name":"zhao2026"' &&
        body_has '"version":"1.0.0"' && body_has '"api_version":"v1"' &&
        python3 -c "import json,sys; d=json.load(open('$T/body')); j={x['kind']: x for x in d['jobs']}; sys.exit(0 if j['ren2007']['experimental'] is True and 'stiff-kneed' in j['ren2007']['note'] and j['simulation']['path'] == '/v1/simulations' else 1)"
}
t_openapi() {
    http GET /v1/openapi.json && status_is 200 && body_has '"openapi": "3.0.3"' &&
        [ "$(header Content-Type)" = "application/json" ] &&
        for p in /v1/predictions /v1/health /v1/version /v1/openapi.json /metrics; do
            body_has "\"$p\"" || { echo "openapi lacks $p"; return 1; }
        done
}
t_post_miss_then_hit() {
    http POST /v1/predictions -H "$JSON" -d "$J" && status_is 200 || return 1
    [ "$(header X-Cache)" = miss ] && body_has '"cached":false' || return 1
    body_has '"hip_flexion_deg":\[' && body_has '"grf_vertical_N":\[' &&
        body_has '"leg_length_m":0.92' && body_has '"model":{"name":"reference","version":"1.0.0",' || return 1
    tag1=$(header ETag)
    http POST /v1/predictions -H "$JSON" -d "$J" && status_is 200 || return 1
    [ "$(header X-Cache)" = hit ] && body_has '"cached":true' && [ "$(header ETag)" = "$tag1" ]
}
t_get_query() {
    # the same fields as query parameters land on the same cache row
    http GET "/v1/predictions?$Q" && status_is 200 && [ "$(header X-Cache)" = hit ]
}
t_head() {
    STATUS=$(curl -s -o /dev/null -w '%{http_code}' --max-time 10 -I "http://127.0.0.1:$PORT/v1/health")
    status_is 200
}
t_normalised() {
    http GET "/v1/predictions?$Q&normalisation=body_mass" && status_is 200 &&
        body_has '"hip_extensor_moment_Nm_per_kg":\[' && body_has '"grf_vertical_percent_bw":\[' &&
        ! body_has '"grf_vertical_N"'
}
t_csv() {
    http GET "/v1/predictions?$Q" -H 'Accept: text/csv' && status_is 200 || return 1
    case "$(header Content-Type)" in text/csv*) ;; *) echo "not CSV"; return 1 ;; esac
    grep -v '^# ' "$T/body" | head -1 | grep -q '^cycle_fraction,time_s,phase,left_hip_flexion_deg,' &&
        [ "$(wc -l <"$T/body")" -eq 17 ]  # 5 "# key=value" lines, the header, 11 rows
}
t_etag_304() {
    http GET "/v1/predictions?$Q" && tag=$(header ETag) && [ -n "$tag" ] || return 1
    http GET "/v1/predictions?$Q" -H "If-None-Match: $tag" && status_is 304 &&
        [ ! -s "$T/body" ]
}
t_400_malformed() {
    http POST /v1/predictions -H "$JSON" -d '{"leg_length_cm": 92,' && status_is 400 &&
        body_has '"code":"malformed_json"'
}
t_404() {
    http GET /v1/nothing-here && status_is 404 && body_has '"error":{"code":"not_found"'
}
t_405_allow() {
    http DELETE /v1/predictions && status_is 405 && [ "$(header Allow)" = "POST, GET, HEAD" ] &&
        http PUT /v1/health && status_is 405 && [ "$(header Allow)" = "GET, HEAD" ]
}
t_413() {
    head -c 20000 /dev/zero | tr '\0' ' ' >"$T/big.json"
    http POST /v1/predictions -H "$JSON" --data-binary @"$T/big.json" && status_is 413 &&
        body_has '"code":"body_too_large"' &&
        http POST /v1/predictions -H "$JSON" -H 'Transfer-Encoding: chunked' \
            --data-binary @"$T/big.json" && status_is 413
}
t_415() {
    http POST /v1/predictions -H 'Content-Type: text/plain' -d "$J" && status_is 415 &&
        http POST /v1/predictions -d "$J" && status_is 415
}
t_422_range_in_client_units() {
    http POST /v1/predictions -H "$JSON" \
        -d '{"leg_length_cm":200,"body_mass_kg":72,"cadence_steps_per_min":110}' &&
        status_is 422 && body_has '"field":"leg_length_cm"' &&
        body_has 'leg_length_cm must be between 60 and 120 cm' || return 1
    http GET '/v1/predictions?leg_length_m=0.9&body_mass_kg=72&cadence_steps_per_min=300' &&
        status_is 422 && body_has 'cadence_steps_per_min must be between 60 and 180 steps/min' || return 1
    http GET '/v1/predictions?leg_length_m=0.9&body_mass_kg=72&cadence_strides_per_s=0.1' &&
        status_is 422 && body_has 'cadence_strides_per_s must be between 0.5 and 1.5 strides/s'
}
t_422_missing_unknown_conflict() {
    http POST /v1/predictions -H "$JSON" -d '{"leg_length_cm":92,"cadence_steps_per_min":110}' &&
        status_is 422 && body_has '"code":"missing_field"' && body_has '"field":"body_mass_kg"' || return 1
    http POST /v1/predictions -H "$JSON" -d '{"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"height_m":1.8}' &&
        status_is 422 && body_has '"code":"unknown_field"' || return 1
    http GET "/v1/predictions?$Q&leg_length_m=0.9" && status_is 422 &&
        body_has '"code":"conflicting_fields"' || return 1
    http POST /v1/predictions -H "$JSON" -d '{"leg_length_cm":"92","body_mass_kg":72,"cadence_steps_per_min":110}' &&
        status_is 422 && body_has '"code":"invalid_type"' || return 1
    http POST /v1/predictions -H "$JSON" -d '[1,2]' && status_is 422 || return 1
    http GET "/v1/predictions?$Q&variant=quantum" && status_is 422 && body_has '"field":"variant"'
}
t_metrics() {
    # gaitpredict_cache_rows counts rows the write-behind thread has stored;
    # nothing but time orders that before this read: wait for a row (10 s at
    # most, it takes milliseconds; none by then still fails below)
    i=0
    while [ $i -lt 100 ] && ! { http GET /metrics && body_has '^gaitpredict_cache_rows [1-9]'; }; do
        sleep 0.1
        i=$((i + 1))
    done
    http GET /metrics && status_is 200 || return 1
    body_has 'gaitpredict_requests_total{route="/v1/predictions",status="200"}' &&
        body_has 'gaitpredict_requests_total{route="/v1/predictions",status="422"}' &&
        body_has 'gaitpredict_request_duration_seconds_bucket{le="+Inf"}' &&
        body_has '^gaitpredict_cache_hits_total [1-9]' && body_has '^gaitpredict_cache_misses_total [1-9]' &&
        body_has '^gaitpredict_cache_rows [1-9]'
}
t_10mb_body() {
    head -c 10485760 /dev/zero >"$T/10mb"
    http POST /v1/predictions -H "$JSON" --data-binary @"$T/10mb" && status_is 413 || return 1
    http POST /v1/predictions -H "$JSON" -H 'Transfer-Encoding: chunked' --data-binary @"$T/10mb"
    status_is 413 || return 1
    rm -f "$T/10mb"
    http GET /v1/health && status_is 200
}
t_10000_headers() {
    seq 10000 | sed 's/.*/header = "X-Filler-&: some value"/' >"$T/hdrs.cfg"
    http GET /v1/health -K "$T/hdrs.cfg"
    case "$STATUS" in 4[0-9][0-9]) ;; *) echo "10,000 headers got $STATUS"; return 1 ;; esac
    http GET /v1/health && status_is 200
}
t_32_concurrent() {
    # rows of these inputs (a key holds each input as %.17g, so
    # body_mass_kg=64.5; is exact), not all rows: rows of earlier tests may
    # still be in the write-behind queue and land while this runs
    mine() { sqlite3 "$DB" "SELECT count(*) FROM cache WHERE instr(key, 'body_mass_kg=64.5;') > 0"; }
    before=$(mine)
    body='{"leg_length_m":0.81,"body_mass_kg":64.5,"cadence_strides_per_s":0.95}'
    i=0
    pids=""
    while [ $i -lt 32 ]; do
        curl -s -o /dev/null -w '%{http_code}\n' --max-time 20 -X POST -H "$JSON" -d "$body" \
            "http://127.0.0.1:$PORT/v1/predictions" >"$T/c.$i" &
        pids="$pids $!"
        i=$((i + 1))
    done
    for p in $pids; do wait "$p"; done # not a bare wait: the daemon is a child too
    ok=$(cat "$T"/c.* | grep -c '^200$')
    rm -f "$T"/c.*
    # the row is stored by the write-behind thread, after the answers may
    # have gone out (each put is only queued before its answer): wait for it,
    # 10 s at most (the write takes milliseconds), then count. A missing row
    # still fails after the deadline; a second row (another key for the same
    # inputs) is caught when the writer stored it in the same batch or before.
    i=0
    while [ $i -lt 200 ] && [ "$(mine)" -eq 0 ]; do
        sleep 0.05
        i=$((i + 1))
    done
    after=$(mine)
    [ "$ok" -eq 32 ] && [ "$before" -eq 0 ] && [ "$after" -eq 1 ] || { echo "ok=$ok rows of these inputs $before -> $after"; return 1; }
}
t_access_log_has_no_bodies() {
    grep -q 'event=access method=POST path=/v1/predictions status=200 duration_ms=[0-9.]* cache=hit' "$LOG" &&
        ! grep -q 'body_mass_kg\|cadence_steps_per_min' "$LOG"
}
t_stop_gracefully() { stop_daemon; }

t_restart_hits() {
    start_daemon || return 1
    http POST /v1/predictions -H "$JSON" -d "$J" && status_is 200 && [ "$(header X-Cache)" = hit ]
}
t_locked_db_still_serves() {
    # Another process holds the write lock: the put fails after the busy
    # timeout (2 s), the prediction is served, the failure counted. The
    # lock is held from when the sqlite3 shell has it (it touches $T/locked)
    # until the daemon has logged the failed put (30 s at most), not for
    # fixed times: 0.5 s to take it and 3 s in all left the 2 s put 0.5 s
    # of margin on a loaded machine.
    rm -f "$T/locked" "$T/release"
    (
        printf '.bail on\n.timeout 10000\nBEGIN IMMEDIATE;\n'
        printf "INSERT INTO cache (key, model_version, body, created_ms, last_used_ms) VALUES ('lock','x',x'00',0,0);\n"
        printf '.system touch %s\n' "$T/locked"
        i=0
        while [ $i -lt 600 ] && [ ! -e "$T/release" ]; do sleep 0.05; i=$((i + 1)); done
        printf 'ROLLBACK;\n'
    ) | sqlite3 "$DB" &
    lockpid=$!
    i=0
    while [ $i -lt 200 ] && [ ! -e "$T/locked" ]; do sleep 0.05; i=$((i + 1)); done
    [ -e "$T/locked" ] || { echo "sqlite3 did not take the lock in 10 s"; touch "$T/release"; wait $lockpid; return 1; }
    http GET '/v1/predictions?leg_length_m=0.77&body_mass_kg=55&cadence_strides_per_s=1.1'
    st=$STATUS
    i=0
    while [ $i -lt 600 ] && ! grep -q 'event=cache_error op=put' "$LOG"; do sleep 0.05; i=$((i + 1)); done
    touch "$T/release"
    wait $lockpid
    [ "$st" = 200 ] || { echo "status $st under a locked cache"; return 1; }
    grep -q 'event=cache_error op=put' "$LOG" || { echo "no failed put logged within 30 s"; return 1; }
    http GET /metrics && body_has '^gaitpredict_cache_errors_total [1-9]'
}
t_model_version_misses() {
    stop_daemon || return 1
    GAITPREDICT_TEST_MODEL_VERSION=9.9.9-test start_daemon || return 1
    http POST /v1/predictions -H "$JSON" -d "$J" && status_is 200 && [ "$(header X-Cache)" = miss ] ||
        return 1
    http POST /v1/predictions -H "$JSON" -d "$J" && [ "$(header X-Cache)" = hit ] && stop_daemon
}
t_startup_errors() {
    start_daemon || return 1
    "$GAITPREDICTD" --port "$PORT" --db "$T/other.sqlite" 2>"$T/err" && return 1
    grep -q "cannot listen on 127.0.0.1 port $PORT: Address already in use" "$T/err" || { cat "$T/err"; return 1; }
    stop_daemon || return 1
    "$GAITPREDICTD" --port 0 --db /nonexistent-dir/cache.sqlite 2>"$T/err" && return 1
    grep -q 'cannot open database /nonexistent-dir/cache.sqlite' "$T/err" || { cat "$T/err"; return 1; }
    "$GAITPREDICTD" --threads zero 2>"$T/err"
    [ $? -eq 2 ] && grep -q -- '--threads must be an integer between 1 and 256' "$T/err" || return 1
    "$GAITPREDICTD" --no-such-flag 2>/dev/null
    [ $? -eq 2 ] || return 1
    printf 'not a database, not ours\n' >"$T/notdb"
    "$GAITPREDICTD" --port 0 --db "$T/notdb" 2>"$T/err" && return 1
    grep -q 'not ours' "$T/notdb" && [ -s "$T/err" ]
}
t_help() {
    "$GAITPREDICTD" --help >"$T/help" || return 1
    for f in bind port db threads max-body-bytes max-connections cache-max-rows log-level; do
        grep -q -- "--$f" "$T/help" || { echo "--help lacks --$f"; return 1; }
    done
    grep -q GAITPREDICT_PORT "$T/help"
}

if ! command -v curl >/dev/null || ! command -v sqlite3 >/dev/null; then
    echo "needs curl and sqlite3 (deploy/install-deps)"
    FAILED=1
    finish
fi

check start start_daemon
check health t_health
check version t_version
check openapi t_openapi
check post_miss_then_hit t_post_miss_then_hit
check get_query_same_cache_row t_get_query
check head t_head
check normalisation_units t_normalised
check csv t_csv
check etag_304 t_etag_304
check status_400_malformed t_400_malformed
check status_404 t_404
check status_405_allow t_405_allow
check status_413 t_413
check status_415 t_415
check status_422_range_in_client_units t_422_range_in_client_units
check status_422_missing_unknown_conflict t_422_missing_unknown_conflict
check metrics t_metrics
check ten_mb_body_refused t_10mb_body
check ten_thousand_headers_refused t_10000_headers
check concurrent_32_one_row t_32_concurrent
check access_log_has_no_bodies t_access_log_has_no_bodies
check graceful_stop t_stop_gracefully
check restart_keeps_cache t_restart_hits
check locked_db_still_serves t_locked_db_still_serves
check model_version_change_misses t_model_version_misses
check startup_errors t_startup_errors
check help t_help
finish
