#!/bin/sh
# gaitpredictd: request bodies — the daemon-wide budget for buffered bodies
# (server/http.c, GP_BODY_BUDGET_UPLOADS = 8 maximal uploads). With
# --max-upload-bytes 4096 the budget is ~32 KiB: sixteen slow 4000-byte
# uploads at once cannot all be buffered, so some are answered 503, none is
# lost to a crash, and once they are done the budget is free again.
here=$(dirname "$0")
. "$here/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"

head -c 4000 /dev/zero | tr '\0' 'x' > "$T/upload.csv"

t_budget() {
    start_daemon --max-upload-bytes 4096 --max-connections 64 || return 1
    i=0
    while [ $i -lt 16 ]; do
        # 1000 bytes/s: each body takes ~4 s to arrive, so all overlap
        curl -s -o /dev/null -w '%{http_code}\n' --max-time 20 --limit-rate 1000 \
            -H 'Content-Type: text/csv' --data-binary @"$T/upload.csv" \
            "http://127.0.0.1:$PORT/v1/inverse-dynamics" >>"$T/codes" &
        i=$((i + 1))
    done
    wait_curls=0
    while [ "$(wc -l <"$T/codes" 2>/dev/null || echo 0)" -lt 16 ] && [ $wait_curls -lt 300 ]; do
        sleep 0.1
        wait_curls=$((wait_curls + 1))
    done
    n503=$(grep -c '^503$' "$T/codes")
    nother=$(grep -vc '^503$' "$T/codes")
    echo "body budget: $n503 of 16 uploads refused with 503, $nother answered otherwise"
    [ "$n503" -ge 1 ] && [ "$nother" -ge 1 ] || { cat "$T/codes"; return 1; }
    # the budget is released: a later upload is read and answered (422: not a valid trial)
    http POST /v1/inverse-dynamics -H 'Content-Type: text/csv' --data-binary @"$T/upload.csv" &&
        [ "$STATUS" != 503 ] || { echo "still refused: $STATUS"; return 1; }
    http GET /v1/health && status_is 200 && stop_daemon
}

# A body on a route that takes none is the client's mistake: 400 saying so
# (not 413 "larger than 0 bytes"), and the daemon goes on answering.
t_no_body_route() {
    start_daemon || return 1
    http GET /v1/health -d '{}' && status_is 400 && body_has '"code":"body_not_allowed"' &&
        http GET /v1/health && status_is 200 && stop_daemon
}

# Graceful shutdown (issue 3): a request still arriving when SIGTERM comes is
# read to the end and answered, then the daemon exits 0 with the database
# closed. The upload trickles at 1000 bytes/s (~4 s); SIGTERM once it is
# in flight.
t_sigterm_lets_inflight_finish() {
    start_daemon --max-upload-bytes 8192 || return 1
    curl -s -o "$T/inflight.body" -w '%{http_code}' --max-time 30 --limit-rate 1000 \
        -H 'Content-Type: text/csv' --data-binary @"$T/upload.csv" \
        "http://127.0.0.1:$PORT/v1/inverse-dynamics" >"$T/inflight.code" &
    CURL=$!
    # SIGTERM once the daemon has the request (a fixed 1 s could come before
    # a slow machine's curl had connected, and nothing was in flight): the
    # in-flight gauge counts the /metrics request itself, so 2 means the
    # upload too. 10 s at most; the upload itself takes ~4 s.
    i=0
    while [ $i -lt 100 ]; do
        http GET /metrics && [ "$(sed -n 's/^gaitpredict_requests_in_flight //p' "$T/body")" -ge 2 ] 2>/dev/null && break
        sleep 0.1
        i=$((i + 1))
    done
    [ $i -lt 100 ] || { echo "the upload was never in flight"; kill "$CURL"; stop_daemon; return 1; }
    kill -TERM "$PID"
    wait "$CURL"
    code=$(cat "$T/inflight.code")
    # answered in full (422: the test body is not a trial), not cut off (000)
    [ "$code" = 422 ] || { echo "in-flight request got '$code'"; return 1; }
    grep -q '"code":"missing_column"' "$T/inflight.body" || return 1
    stop_daemon
}

check body_budget_503_then_released t_budget
check sigterm_lets_inflight_request_finish t_sigterm_lets_inflight_finish
check body_on_a_route_without_one_400 t_no_body_route
finish
