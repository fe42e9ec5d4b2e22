#!/usr/bin/env bash
# HTTP benchmark of gaitpredictd on loopback (issue 3, item 7): figures, not
# a pass/fail test. With wrk at 64 connections, in one run:
#   (a) cache hits    one repeated GET /v1/predictions URL (warmed first)
#   (b) cache misses  distinct inputs per request (tests/bench/http/miss.lua)
#   (c) nginx         the same response bytes as a static file: the
#                     practical limit of this machine for that response
#   (d) nginx again, driven by miss.lua as (b) is: the client's own CPU per
#                     request (wrk shares the CPUs) then the same on both sides
# and, per request, the CPU time of the server's processes and of wrk
# then the ratios (a)/(c), (b)/(c) and (b)/(d) against the targets (>= 70 %, >= 50 %),
# p99 against 5 ms, and the daemon's peak RSS (VmHWM) under that load.
#
#   BENCH_SECONDS=10   duration of each wrk run (default 10)
#   BENCH_CONNECTIONS=64, BENCH_THREADS=2 (wrk threads), DAEMON_THREADS=2
#   BENCH_CACHE_ROWS=20000 (--cache-max-rows: bounds the temporary database)
#   GAITPREDICTD=path  the daemon (default build/bin/gaitpredictd)
# Temporary database and free ports on 127.0.0.1; everything it starts is
# stopped at exit. Exit status is non-zero only if it could not measure.
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tests/deploy/lib.sh
. "$HERE/../../deploy/lib.sh"

SECS=${BENCH_SECONDS:-10}
CONNS=${BENCH_CONNECTIONS:-64}
WTHREADS=${BENCH_THREADS:-2}
DTHREADS=${DAEMON_THREADS:-2}
# A cached prediction is ~25 kB on disk: bound the run's database (~500 MB).
CACHE_ROWS=${BENCH_CACHE_ROWS:-20000}
Q='leg_length_m=0.89&body_mass_kg=74.3&cadence_steps_per_min=112'

T=$(mktemp -d "${TMPDIR:-/tmp}/gp-bench-http.XXXXXX")
chmod 0755 "$T"
DPID="" GP_NGINX_PID=""
cleanup() {
    [ -n "$GP_NGINX_PID" ] && gp_stop_pid "$GP_NGINX_PID" 5
    [ -n "$DPID" ] && gp_stop_pid "$DPID" 10
    rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

die() { echo "bench_http: $*" >&2; exit 1; }
gp_need_cmds wrk:wrk nginx:nginx curl:curl || die "wrk, nginx or curl missing (apt-get install wrk nginx curl)"
[ -x "$GAITPREDICTD" ] || die "$GAITPREDICTD not built (run make)"

# ---- parse wrk --latency output ---------------------------------------------
# to_ms "1.23ms" | "456.00us" | "1.02s" -> milliseconds
to_ms() {
    awk -v v="$1" 'BEGIN {
        if (v ~ /us$/) { sub(/us$/, "", v); printf "%.3f", v / 1000 }
        else if (v ~ /ms$/) { sub(/ms$/, "", v); printf "%.3f", v }
        else if (v ~ /m$/) { sub(/m$/, "", v); printf "%.3f", v * 60000 }
        else if (v ~ /s$/) { sub(/s$/, "", v); printf "%.3f", v * 1000 }
        else printf "nan" }'
}
# cpu_ticks PID...: user + system clock ticks of these processes so far
cpu_ticks() {
    local t=0 p
    for p in "$@"; do
        [ -r "/proc/$p/stat" ] || continue
        t=$((t + $(awk '{ print $14 + $15 }' "/proc/$p/stat")))
    done
    echo "$t"
}
TCK=$(getconf CLK_TCK)
# run_wrk NAME URL [wrk args...]: sets RPS, P50, P99 (ms), NON2XX, SOCKERR, REQS,
# and the CPU each request cost: SRV_US (the processes in $SERVER_PIDS, user +
# system) and CLI_US (wrk's own, from bash's time), in microseconds
run_wrk() {
    local name=$1 url=$2; shift 2
    local s0 s1 TIMEFORMAT='%U %S'
    s0=$(cpu_ticks $SERVER_PIDS)
    { time wrk -t"$WTHREADS" -c"$CONNS" -d"${SECS}s" --timeout 5s --latency "$@" "$url" \
        >"$T/wrk-$name.txt" 2>&1; } 2>"$T/time-$name.txt" ||
        die "wrk failed for $name: $(tail -3 "$T/wrk-$name.txt")"
    s1=$(cpu_ticks $SERVER_PIDS)
    RPS=$(awk '/^Requests\/sec:/ { print $2 }' "$T/wrk-$name.txt")
    P50=$(to_ms "$(awk '$1 == "50%" { print $2 }' "$T/wrk-$name.txt")")
    P99=$(to_ms "$(awk '$1 == "99%" { print $2 }' "$T/wrk-$name.txt")")
    REQS=$(awk '/requests in/ { print $1 }' "$T/wrk-$name.txt")
    NON2XX=$(awk '/Non-2xx or 3xx responses:/ { print $NF }' "$T/wrk-$name.txt")
    SOCKERR=$(sed -n 's/.*Socket errors: *//p' "$T/wrk-$name.txt")
    NON2XX=${NON2XX:-0}
    SOCKERR=${SOCKERR:-none}
    SRV_US=$(awk -v d=$((s1 - s0)) -v t="$TCK" -v n="$REQS" 'BEGIN { printf "%.0f", 1e6 * d / t / n }')
    CLI_US=$(awk -v n="$REQS" '{ printf "%.0f", 1e6 * ($1 + $2) / n }' "$T/time-$name.txt")
}
vm() { awk -v k="$2:" '$1 == k { print $2 }' "/proc/$1/status"; }

echo "== HTTP benchmark: wrk -t$WTHREADS -c$CONNS -d${SECS}s on 127.0.0.1, daemon --threads $DTHREADS, $(nproc) CPUs"
echo "   $("$GAITPREDICTD" --version) ; $(wrk -v 2>&1 | head -n 1 | cut -d' ' -f1-2) ; $("$(gp_nginx_bin)" -v 2>&1 | sed 's/.*: //')"

# ---- the daemon ------------------------------------------------------------------
# Access log at warn: one info line per request would make the log file the
# thing measured (both it and nginx's log are off for the same reason).
GP_DAEMON_WANT_PORT=$(gp_free_port) gp_start_daemon "$T" d --threads "$DTHREADS" --log-level warn \
    --max-connections 1024 --cache-max-rows "$CACHE_ROWS" ||
    die "the daemon did not start"
DPID=$GP_DAEMON_PID
DPORT=$GP_DAEMON_PORT
URL="http://127.0.0.1:$DPORT/v1/predictions?$Q"
# the default --cache-min-uses 2: the first ask is computed and not stored,
# the second computed and stored (on disk and in memory), the third a hit
curl -s -o "$T/response.json" -D "$T/response.hdr" "$URL" || die "first request failed"
curl -s -o /dev/null "$URL"
grep -qi '^x-cache: hit' <(curl -s -D - -o /dev/null "$URL") || die "a repeated request is not a cache hit"
BYTES=$(wc -c <"$T/response.json")
echo "   response: $BYTES bytes of application/json; RSS at start $(vm "$DPID" VmRSS) kB"

# ---- nginx serving the same bytes as a static file -------------------------------
NPORT=$(gp_free_port)
mkdir -p "$T/nginx/www/v1"
cp "$T/response.json" "$T/nginx/www/v1/predictions.json"
chmod -R a+rX "$T/nginx/www"
cat >"$T/nginx/static.conf" <<EOF
# As nginx's own tuning guidance serves static files: sendfile and
# tcp_nopush (in gp_nginx_main_conf), one worker per core, no access log,
# and open file descriptors cached so no request opens or stats the file.
open_file_cache max=1000 inactive=60s;
open_file_cache_valid 60s;
open_file_cache_min_uses 1;
open_file_cache_errors on;
server {
    listen 127.0.0.1:$NPORT;
    access_log off;
    keepalive_requests 1000000;
    location = /v1/predictions {
        default_type application/json;
        alias $T/nginx/www/v1/predictions.json;
    }
}
EOF
GP_NGINX_WORKERS=$(nproc) gp_nginx_main_conf "$T/nginx" "$T/nginx/static.conf"
"$(gp_nginx_bin)" -t -q -p "$T/nginx" -c "$T/nginx/nginx.conf" -e "$T/nginx/logs/error.log" ||
    die "nginx -t failed"
gp_start_nginx "$T/nginx"
NURL="http://127.0.0.1:$NPORT/v1/predictions?$Q"
gp_wait_http "$NURL" 10 || die "nginx did not start: $(cat "$T/nginx/logs/error.log")"
cmp -s <(curl -s "$NURL") "$T/response.json" || die "nginx does not serve the same bytes"

# ---- the three runs --------------------------------------------------------------
LOAD0=$(cut -d' ' -f1-3 /proc/loadavg)
hits0=$(gp_metric "$DPORT" gaitpredict_cache_hits_total)
def0=$(gp_metric "$DPORT" gaitpredict_cache_writes_deferred_total)
hot0=$(gp_metric "$DPORT" gaitpredict_hot_cache_hits_total)
miss0=$(gp_metric "$DPORT" gaitpredict_cache_misses_total)
SERVER_PIDS=$DPID
run_wrk hit "$URL"
H_RPS=$RPS H_P50=$P50 H_P99=$P99 H_BAD=$NON2XX H_SE=$SOCKERR H_N=$REQS H_SRV=$SRV_US H_CLI=$CLI_US
hits1=$(gp_metric "$DPORT" gaitpredict_cache_hits_total)
hot1=$(gp_metric "$DPORT" gaitpredict_hot_cache_hits_total)
H_HWM=$(vm "$DPID" VmHWM)

run_wrk miss "http://127.0.0.1:$DPORT/" -s "$HERE/miss.lua"
M_RPS=$RPS M_P50=$P50 M_P99=$P99 M_BAD=$NON2XX M_SE=$SOCKERR M_N=$REQS M_SRV=$SRV_US M_CLI=$CLI_US
miss2=$(gp_metric "$DPORT" gaitpredict_cache_misses_total)
def2=$(gp_metric "$DPORT" gaitpredict_cache_writes_deferred_total)
hits2=$(gp_metric "$DPORT" gaitpredict_cache_hits_total)
M_HWM=$(vm "$DPID" VmHWM)
ROWS=$(gp_metric "$DPORT" gaitpredict_cache_rows)
DB_MB=$(du -sm "$T"/d.sqlite* 2>/dev/null | awk '{ s += $1 } END { print s + 0 }')

# nginx's master and its workers
SERVER_PIDS="$GP_NGINX_PID $(pgrep -P "$GP_NGINX_PID" | tr '\n' ' ')"
run_wrk nginx "$NURL"
N_RPS=$RPS N_P50=$P50 N_P99=$P99 N_BAD=$NON2XX N_SE=$SOCKERR N_N=$REQS N_SRV=$SRV_US N_CLI=$CLI_US
# nginx again, driven by the same request script as the misses (a new query
# string per request, which nginx ignores: the same bytes): wrk and the
# server share the CPUs, so the client's own cost per request must be the
# same on both sides of the miss ratio
run_wrk nginx_script "http://127.0.0.1:$NPORT/" -s "$HERE/miss.lua"
NS_RPS=$RPS NS_P50=$P50 NS_P99=$P99 NS_BAD=$NON2XX NS_SE=$SOCKERR NS_N=$REQS NS_SRV=$SRV_US NS_CLI=$CLI_US

# ---- report ------------------------------------------------------------------------
pct() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.1f", 100 * a / b; else printf "nan" }'; }
ok() { awk -v v="$1" -v t="$2" -v op="$3" 'BEGIN {
    if (v == "nan") { print "n/a"; exit }
    r = (op == ">=") ? (v >= t) : (v <= t); print r ? "meets" : "MISSES" }'; }

echo
printf '%-26s %12s %10s %10s %10s %9s %9s %9s  %s\n' "run (64 connections)" "requests/s" "p50 ms" "p99 ms" "requests" "non-2xx" "server us" "wrk us" "socket errors"
printf '%-26s %12.0f %10.3f %10.3f %10s %9s %9s %9s  %s\n' "(a) daemon, cache hits" "$H_RPS" "$H_P50" "$H_P99" "$H_N" "$H_BAD" "$H_SRV" "$H_CLI" "$H_SE"
printf '%-26s %12.0f %10.3f %10.3f %10s %9s %9s %9s  %s\n' "(b) daemon, cache misses" "$M_RPS" "$M_P50" "$M_P99" "$M_N" "$M_BAD" "$M_SRV" "$M_CLI" "$M_SE"
printf '%-26s %12.0f %10.3f %10.3f %10s %9s %9s %9s  %s\n' "(c) nginx, static file" "$N_RPS" "$N_P50" "$N_P99" "$N_N" "$N_BAD" "$N_SRV" "$N_CLI" "$N_SE"
printf '%-26s %12.0f %10.3f %10.3f %10s %9s %9s %9s  %s\n' "(d) nginx, miss.lua client" "$NS_RPS" "$NS_P50" "$NS_P99" "$NS_N" "$NS_BAD" "$NS_SRV" "$NS_CLI" "$NS_SE"
echo "(server us, wrk us: CPU time per request, user + system, of the server's processes and of wrk;"
echo " with both on these $(nproc) CPUs, requests/s is at most $(nproc) s / (server us + wrk us + the kernel's share of neither))"
echo
echo "cache counters during (a): $((hits1 - hits0)) hits ($((${hot1:-0} - ${hot0:-0})) from memory); during (b): $((miss2 - miss0)) misses ($((${def2:-0} - ${def0:-0})) not stored: first asks), $((hits2 - hits1)) hits"
echo "cache after (b): $ROWS rows, ${DB_MB} MB on disk (--cache-max-rows $CACHE_ROWS)"
R_H=$(pct "$H_RPS" "$N_RPS")
R_M=$(pct "$M_RPS" "$N_RPS")
R_MS=$(pct "$M_RPS" "$NS_RPS")
echo
printf 'cached / nginx   = %6s %%   target >= 70 %%   %s   (a)/(c), the same client\n' "$R_H" "$(ok "$R_H" 70 '>=')"
printf 'uncached / nginx = %6s %%   target >= 50 %%   %s   (b)/(c), a fixed URL for nginx\n' "$R_M" "$(ok "$R_M" 50 '>=')"
printf 'uncached / nginx = %6s %%   target >= 50 %%   %s   (b)/(d), the same client (miss.lua) for both\n' "$R_MS" "$(ok "$R_MS" 50 '>=')"
printf 'p99 cache hits   = %6.3f ms  target <= 5 ms    %s\n' "$H_P99" "$(ok "$H_P99" 5 '<=')"
printf 'p99 cache misses = %6.3f ms  target <= 5 ms    %s\n' "$M_P99" "$(ok "$M_P99" 5 '<=')"
printf 'p99 nginx static = %6.3f ms  (this machine'"'"'s floor for 64 connections)\n' "$N_P99"
echo "daemon peak RSS (VmHWM): $H_HWM kB after (a), $M_HWM kB after (b); VmRSS now $(vm "$DPID" VmRSS) kB"
echo "(wrk and the server share this machine's $(nproc) CPUs; figures vary by a few per cent run to run)"
echo "load average before the runs: $LOAD0; after: $(cut -d' ' -f1-3 /proc/loadavg) (above $(nproc), other work competed for the CPUs: compare ratios, not absolutes)"
exit 0
