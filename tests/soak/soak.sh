#!/bin/sh
# make soak: gaitpredictd under wrk at 64 connections on mixed routes
# (tests/soak/mixed.lua), on 127.0.0.1 only, bounded in time. Prints
# requests, errors, 5xx, p99 and the daemon's RSS before and after, then
# checks the targets: 0 errors, 0 5xx, RSS after within 10 % of before.
#   SOAK_SECONDS=60 SOAK_WARMUP_SECONDS=15 SOAK_CONNECTIONS=64
#   SOAK_WRK_THREADS=2 SOAK_DAEMON_THREADS=2 GAITPREDICTD=path
set -u
SECS=${SOAK_SECONDS:-60}
WARM=${SOAK_WARMUP_SECONDS:-15}
CONNS=${SOAK_CONNECTIONS:-64}
WT=${SOAK_WRK_THREADS:-2}
DT=${SOAK_DAEMON_THREADS:-2}
D=${GAITPREDICTD:-build/bin/gaitpredictd}
HERE=$(cd "$(dirname "$0")" && pwd)
command -v wrk >/dev/null || { echo "soak: needs wrk (deploy/install-deps)"; exit 1; }
[ -x "$D" ] || { echo "soak: $D not built"; exit 1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/gp-soak.XXXXXX")
PID=""
cleanup() {
    [ -n "$PID" ] && kill -KILL "$PID" 2>/dev/null
    rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

TOKEN=$("$D" keys create --role records --label soak --db "$T/cache.sqlite" 2>/dev/null) || exit 1
ADMIN=$("$D" keys create --role admin --label soak-admin --db "$T/cache.sqlite" 2>/dev/null) || exit 1
"$D" --bind 127.0.0.1 --port 0 --db "$T/cache.sqlite" --threads "$DT" --cache-max-rows 20000 \
    --log-level warn 2>"$T/daemon.log" &
PID=$!
i=0
while [ $i -lt 100 ] && ! grep -q event=listening "$T/daemon.log"; do sleep 0.1; i=$((i + 1)); done
# the listening line is info; at warn we learn the port from the socket table
PORT=""
i=0
while [ $i -lt 50 ] && [ -z "$PORT" ]; do
    PORT=$(ss -ltnpH 2>/dev/null | grep "pid=$PID," | sed -n 's/.*127\.0\.0\.1:\([0-9]*\) .*/\1/p' | head -1)
    [ -n "$PORT" ] || sleep 0.1
    i=$((i + 1))
done
[ -n "$PORT" ] || { echo "soak: daemon did not start"; cat "$T/daemon.log"; exit 1; }
URL="http://127.0.0.1:$PORT"
rss() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$PID/status"; }
hwm() { sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$PID/status"; }

export SOAK_TOKEN="$TOKEN" SOAK_ADMIN_TOKEN="$ADMIN"
rss0=$(rss)
echo "soak: gaitpredictd on $URL, $DT threads; wrk $WT threads, $CONNS connections"
echo "soak: warm-up ${WARM} s (fills the bounded caches and pools)"
wrk -t"$WT" -c"$CONNS" -d"${WARM}s" --timeout 10s -s "$HERE/mixed.lua" "$URL" >"$T/warm.txt" 2>&1 ||
    { cat "$T/warm.txt"; exit 1; }
sleep 1
rss1=$(rss)
echo "soak: run ${SECS} s"
wrk -t"$WT" -c"$CONNS" -d"${SECS}s" --timeout 10s --latency -s "$HERE/mixed.lua" "$URL" >"$T/run.txt" 2>&1 ||
    { cat "$T/run.txt"; exit 1; }
sleep 1
rss2=$(rss)
peak=$(hwm)
grep '^SOAK' "$T/run.txt"
set -- $(sed -n 's/^SOAK socket_errors connect=\([0-9]*\) read=\([0-9]*\) write=\([0-9]*\) timeout=\([0-9]*\)/\1 \2 \3 \4/p' "$T/run.txt")
sockerr=$(( $1 + $2 + $3 + $4 ))
set -- $(sed -n 's/^SOAK status 2xx=\([0-9]*\) 3xx=\([0-9]*\) 4xx=\([0-9]*\) 5xx=\([0-9]*\) other=\([0-9]*\)/\1 \2 \3 \4 \5/p' "$T/run.txt")
n4xx=$3 n5xx=$4 nother=$5
errors=$((sockerr + n4xx + n5xx + nother))
p99=$(sed -n 's/^SOAK latency_ms .* p99=\([0-9.]*\) .*/\1/p' "$T/run.txt")
grows=$(awk -v a="$rss1" -v b="$rss2" 'BEGIN { printf "%.1f", (b - a) * 100.0 / a }')
echo "soak: RSS start ${rss0} kB, before ${rss1} kB (after warm-up), after ${rss2} kB (${grows} %), peak ${peak} kB"
echo "soak: errors ${errors} (socket ${sockerr}, 4xx ${n4xx}, other ${nother}), 5xx ${n5xx}, p99 ${p99} ms"
kill -TERM "$PID"
i=0
while [ $i -lt 100 ] && kill -0 "$PID" 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
wait "$PID"
rc=$?
PID=""
grep -E 'level=(error|warn)' "$T/daemon.log" | grep -v 'event=shutdown' | sort | uniq -c | sort -rn | head -5
ok=1
[ "$errors" -eq 0 ] || { echo "soak: FAIL errors"; ok=0; }
[ "$n5xx" -eq 0 ] || { echo "soak: FAIL 5xx"; ok=0; }
awk -v a="$rss1" -v b="$rss2" 'BEGIN { exit !(b <= a * 1.10) }' || { echo "soak: FAIL RSS grew more than 10 %"; ok=0; }
[ "$rc" -eq 0 ] || { echo "soak: FAIL daemon exit $rc"; ok=0; }
if [ $ok -eq 1 ]; then
    echo "soak: targets met (0 errors, 0 5xx, RSS within 10 %)"
    echo "1 passed, 0 failed"
    exit 0
fi
echo "0 passed, 1 failed"
exit 1
