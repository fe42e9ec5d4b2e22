#!/usr/bin/env bash
# Two real gaitpredictd on 127.0.0.1 (free ports, temporary databases)
# behind nginx running deploy/nginx/gaitpredict.conf as a plain process
# (temporary prefix and pid file, TLS with a self-signed certificate that
# curl trusts through --cacert). A bounded number of requests goes through
# nginx; each daemon's /metrics and access log show that both answered.
# Then one daemon is stopped and nginx keeps answering from the other.
#
# Loopback only; about 5 s; cleans up after itself (trap). Prints
# cmocka-style summary lines and exits non-zero if any check failed.
#
#   tests/deploy/test_nginx_two_daemons.sh      (GAITPREDICTD=path overrides
#                                                build/bin/gaitpredictd)
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tests/deploy/lib.sh
. "$HERE/lib.sh"

REQUESTS=${REQUESTS:-40}      # through nginx, bounded
NAME=gaitpredict.test
Q='leg_length_m=0.89&body_mass_kg=74.3&cadence_steps_per_min=112'

T=$(mktemp -d "${TMPDIR:-/tmp}/gp-deploy-test.XXXXXX")
chmod 0755 "$T"
PID_A="" PID_B="" GP_NGINX_PID=""
cleanup() {
    [ -n "$GP_NGINX_PID" ] && gp_stop_pid "$GP_NGINX_PID" 5
    [ -n "$PID_A" ] && gp_stop_pid "$PID_A" 10
    [ -n "$PID_B" ] && gp_stop_pid "$PID_B" 10
    rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

echo "[==========] nginx in front of two gaitpredictd (work dir $T)"

if ! gp_need_cmds nginx:nginx curl:curl openssl:openssl; then
    gp_run "prerequisites"
    gp_fail "prerequisites" "nginx, curl or openssl missing and could not be installed"
    gp_summary; exit 1
fi
if [ ! -x "$GAITPREDICTD" ]; then
    gp_run "prerequisites"
    gp_fail "prerequisites" "$GAITPREDICTD not built (run make)"
    gp_summary; exit 1
fi

# ---- two daemons ---------------------------------------------------------------
gp_run "two daemons start on 127.0.0.1 with their own databases"
ok=1
gp_start_daemon "$T" a --threads 2 --log-level info || ok=0
PID_A=$GP_DAEMON_PID PORT_A=$GP_DAEMON_PORT
gp_start_daemon "$T" b --threads 2 --log-level info || ok=0
PID_B=$GP_DAEMON_PID PORT_B=$GP_DAEMON_PORT
if [ $ok = 1 ]; then
    gp_pass "two daemons start on 127.0.0.1 with their own databases (ports $PORT_A, $PORT_B)"
else
    gp_fail "two daemons start on 127.0.0.1 with their own databases"
    gp_summary; exit 1
fi

# ---- nginx ---------------------------------------------------------------------
HTTPS_PORT=$(gp_free_port)
HTTP_PORT=$(gp_free_port)
while [ "$HTTP_PORT" = "$HTTPS_PORT" ]; do HTTP_PORT=$(gp_free_port); done
mkdir -p "$T/nginx" "$T/tls"
gp_selfsigned "$T/tls" "$NAME"
gp_render_nginx_conf "$T/nginx/gaitpredict.conf" "$T/tls/cert.pem" "$T/tls/key.pem" \
    "$HTTPS_PORT" "$HTTP_PORT" "$PORT_A" "$PORT_B"
gp_nginx_main_conf "$T/nginx" "$T/nginx/gaitpredict.conf"
NGINX=$(gp_nginx_bin)

gp_check "nginx -t accepts deploy/nginx/gaitpredict.conf (TLS, upstream of two)" \
    "$NGINX" -t -q -p "$T/nginx" -c "$T/nginx/nginx.conf" -e "$T/nginx/logs/error.log"

gp_start_nginx "$T/nginx"
CURL=(curl -s --max-time 5 --cacert "$T/tls/cert.pem" --resolve "$NAME:$HTTPS_PORT:127.0.0.1"
      --resolve "$NAME:$HTTP_PORT:127.0.0.1")
BASE="https://$NAME:$HTTPS_PORT"

gp_run "nginx answers /v1/health over TLS"
if gp_wait_http "$BASE/v1/health" 10 "${CURL[@]:1}"; then
    gp_pass "nginx answers /v1/health over TLS (https 127.0.0.1:$HTTPS_PORT)"
else
    gp_fail "nginx answers /v1/health over TLS" "$(cat "$T/nginx/logs/error.log" "$T/nginx/logs/stderr.log" 2>/dev/null | tail -5)"
    gp_summary; exit 1
fi

# ---- a bounded batch through nginx ---------------------------------------------
pred_a0=$(gp_metric "$PORT_A" gaitpredict_requests_total 'route="/v1/predictions"')
pred_b0=$(gp_metric "$PORT_B" gaitpredict_requests_total 'route="/v1/predictions"')

gp_run "$REQUESTS GET /v1/predictions through nginx all answer 200"
bad=0
for ((i = 0; i < REQUESTS; i++)); do
    code=$("${CURL[@]}" -o /dev/null -w '%{http_code}' "$BASE/v1/predictions?$Q")
    [ "$code" = 200 ] || bad=$((bad + 1))
done
if [ $bad -eq 0 ]; then gp_pass "$REQUESTS GET /v1/predictions through nginx all answer 200"
else gp_fail "$REQUESTS GET /v1/predictions through nginx all answer 200" "$bad answered otherwise"; fi

# A daemon counts a request (gaitpredict_requests_total, then its access
# line) when libmicrohttpd reports it completed, after the answer went out:
# the last answers can reach curl before they are counted. So wait until
# the metrics add up to the batch and both logs have its lines (10 s at
# most, it takes microseconds); a count that never gets there, or goes
# past, still fails below.
access_lines() { grep -c 'event=access method=GET path=/v1/predictions status=200' "$T/$1.log"; }
for ((i = 0; i < 100; i++)); do
    pred_a=$(( $(gp_metric "$PORT_A" gaitpredict_requests_total 'route="/v1/predictions"') - pred_a0 ))
    pred_b=$(( $(gp_metric "$PORT_B" gaitpredict_requests_total 'route="/v1/predictions"') - pred_b0 ))
    [ $((pred_a + pred_b)) -ge "$REQUESTS" ] &&
        [ $(( $(access_lines a) + $(access_lines b) )) -ge "$REQUESTS" ] && break
    sleep 0.1
done
echo "             daemon A (port $PORT_A) answered $pred_a, daemon B (port $PORT_B) answered $pred_b"
gp_run "both daemons answered (each daemon's /metrics)"
if [ "$pred_a" -ge 1 ] && [ "$pred_b" -ge 1 ] && [ $((pred_a + pred_b)) -eq "$REQUESTS" ]; then
    gp_pass "both daemons answered (each daemon's /metrics): $pred_a + $pred_b = $REQUESTS"
else
    gp_fail "both daemons answered (each daemon's /metrics)" "A=$pred_a B=$pred_b, want both >= 1 and sum $REQUESTS"
fi

# Each replica computes the URL twice, then serves it from its own cache:
# with the default --cache-min-uses 2 the first ask is not stored, the
# second is (one replica's row never serves the other). So 2 misses each
# (1 for a replica that got one request).
gp_run "both access logs show predictions, each replica with its own cache"
la=$(access_lines a)
lb=$(access_lines b)
ma=$(grep -c 'path=/v1/predictions status=200 .*cache=miss' "$T/a.log")
mb=$(grep -c 'path=/v1/predictions status=200 .*cache=miss' "$T/b.log")
wa=$((la < 2 ? la : 2)) wb=$((lb < 2 ? lb : 2))
if [ "$la" -ge 1 ] && [ "$lb" -ge 1 ] && [ "$ma" -eq "$wa" ] && [ "$mb" -eq "$wb" ]; then
    gp_pass "both access logs show predictions ($la and $lb lines), two misses each then hits"
else
    gp_fail "both access logs show predictions, each replica with its own cache" \
        "lines A=$la B=$lb misses A=$ma B=$mb (want >=1, >=1, $wa, $wb)"
fi

gp_run "proxy headers: X-Cache passes through, one nosniff, HSTS"
hdr=$("${CURL[@]}" -D - -o /dev/null "$BASE/v1/predictions?$Q")
nos=$(printf '%s' "$hdr" | grep -ci '^x-content-type-options: nosniff')
if printf '%s' "$hdr" | grep -qi '^x-cache: hit' && [ "$nos" -eq 1 ] &&
   printf '%s' "$hdr" | grep -qi '^strict-transport-security:'; then
    gp_pass "proxy headers: X-Cache passes through, one nosniff, HSTS"
else
    gp_fail "proxy headers: X-Cache passes through, one nosniff, HSTS" "$hdr"
fi

gp_run "POST /v1/predictions through nginx"
code=$("${CURL[@]}" -o "$T/post.json" -w '%{http_code}' -H 'Content-Type: application/json' \
    --data '{"leg_length_m":0.91,"body_mass_kg":70,"cadence_steps_per_min":108}' \
    "$BASE/v1/predictions")
if [ "$code" = 200 ] && grep -q '"series"' "$T/post.json"; then gp_pass "POST /v1/predictions through nginx"
else gp_fail "POST /v1/predictions through nginx" "status $code: $(head -c 300 "$T/post.json")"; fi

gp_run "a body over the daemon's 16384-byte limit is refused by nginx with JSON 413"
head -c 20000 /dev/zero | tr '\0' ' ' >"$T/big.json"
code=$("${CURL[@]}" -o "$T/big.out" -w '%{http_code}' -H 'Content-Type: application/json' \
    --data-binary "@$T/big.json" "$BASE/v1/predictions")
if [ "$code" = 413 ] && grep -q '"body_too_large"' "$T/big.out"; then
    gp_pass "a body over the daemon's 16384-byte limit is refused by nginx with JSON 413"
else
    gp_fail "a body over the daemon's 16384-byte limit is refused by nginx with JSON 413" \
        "status $code: $(head -c 200 "$T/big.out")"
fi

gp_run "plain HTTP redirects to HTTPS (308)"
loc=$("${CURL[@]}" -o /dev/null -w '%{http_code} %{redirect_url}' "http://$NAME:$HTTP_PORT/v1/health")
if [ "${loc%% *}" = 308 ] && [ "${loc#* }" = "https://$NAME/v1/health" ]; then
    gp_pass "plain HTTP redirects to HTTPS (308)"
else
    gp_fail "plain HTTP redirects to HTTPS (308)" "got: $loc"
fi

# ---- one replica down -----------------------------------------------------------
gp_run "daemon B stops on SIGTERM with status 0"
kill -TERM "$PID_B"
wait "$PID_B"; rc=$?
PID_B=""
if [ $rc -eq 0 ] && grep -q 'event=stopped' "$T/b.log"; then gp_pass "daemon B stops on SIGTERM with status 0"
else gp_fail "daemon B stops on SIGTERM with status 0" "exit $rc; $(tail -3 "$T/b.log")"; fi

gp_run "with B down, nginx keeps answering from A"
bad=0
for ((i = 0; i < 10; i++)); do
    code=$("${CURL[@]}" -o /dev/null -w '%{http_code}' "$BASE/v1/predictions?$Q")
    [ "$code" = 200 ] || bad=$((bad + 1))
done
if [ $bad -eq 0 ]; then gp_pass "with B down, nginx keeps answering from A (10 of 10)"
else gp_fail "with B down, nginx keeps answering from A" "$bad of 10 failed"; fi

# ---- shutdown -------------------------------------------------------------------
gp_run "nginx and daemon A stop cleanly"
gp_stop_pid "$GP_NGINX_PID" 5; n_rc=$?
GP_NGINX_PID=""
kill -TERM "$PID_A"; wait "$PID_A"; a_rc=$?
PID_A=""
if [ $n_rc -eq 0 ] && [ $a_rc -eq 0 ]; then gp_pass "nginx and daemon A stop cleanly"
else gp_fail "nginx and daemon A stop cleanly" "nginx stop $n_rc, daemon exit $a_rc"; fi

gp_summary
