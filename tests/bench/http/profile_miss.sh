#!/usr/bin/env bash
# Where a cache miss's instructions go (docs/performance.md, "The miss path"):
# the daemon under valgrind's callgrind, one worker thread, no in-memory
# cache, N distinct GET /v1/predictions of the default model (every one a
# miss), then the inclusive instruction counts of the pieces a miss runs
# through, per request. Instruction counts are exact for a binary and its
# inputs, whatever else the machine does; wall-clock figures are bench_http.sh's.
#
#   GAITPREDICTD=path (default build/bin/gaitpredictd)   PROFILE_REQUESTS=300
# Needs valgrind (callgrind_annotate) and curl. Figures, not a test.
set -u
BIN=${GAITPREDICTD:-build/bin/gaitpredictd}
N=${PROFILE_REQUESTS:-300}
for c in valgrind callgrind_annotate curl; do
    command -v "$c" >/dev/null || { echo "profile_miss: $c missing"; exit 1; }
done
[ -x "$BIN" ] || { echo "profile_miss: $BIN not built (run make)"; exit 1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/gp-profile.XXXXXX")
PID=""
cleanup() { [ -n "$PID" ] && kill "$PID" 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
# --cache-min-uses 1: every miss is stored, so that the profile keeps the
# store's share (writer_main); with the default 2 these one-off asks write nothing
valgrind --tool=callgrind --callgrind-out-file="$T/cg.out" "$BIN" --port 0 --threads 1 \
    --hot-cache-bytes 0 --cache-min-uses 1 --log-level info --db "$T/cache.sqlite" >"$T/log" 2>&1 &
PID=$!
PORT=""
for _ in $(seq 1 300); do
    PORT=$(sed -n 's/.*event=listening.* port=\([0-9][0-9]*\).*/\1/p' "$T/log")
    [ -n "$PORT" ] && break
    sleep 0.1
done
[ -n "$PORT" ] || { echo "profile_miss: the daemon did not start"; cat "$T/log"; exit 1; }
bytes=0
for i in $(seq 1 "$N"); do
    b=$(curl -s -o /dev/null -w '%{size_download}' \
        "http://127.0.0.1:$PORT/v1/predictions?leg_length_m=0.9&body_mass_kg=$((50 + i % 100)).$((i / 100))&cadence_steps_per_min=110")
    bytes=$((bytes + b))
done
kill -INT "$PID"
wait "$PID" 2>/dev/null
PID=""
misses=$(grep -c 'event=access method=GET path=/v1/predictions status=200.*cache=miss' "$T/log")
[ "$misses" -gt 0 ] || { echo "profile_miss: no misses logged"; exit 1; }
callgrind_annotate --inclusive=yes --threshold=100 "$T/cg.out" 2>/dev/null >"$T/ann"
# inclusive instructions of the first line naming a function, per miss
per() { awk -v f="$1" -v n="$misses" '$0 ~ f { gsub(",", "", $1); printf "%.0f", $1 / n; exit }' "$T/ann"; }
total=$(awk -v n="$misses" '/PROGRAM TOTALS/ { gsub(",", "", $1); printf "%.0f", $1 / n; exit }' "$T/ann")
echo "== miss-path profile: $misses misses of $((bytes / N)) bytes each, callgrind, one worker thread"
printf '%-58s %12s\n' "piece (inclusive instructions per miss)" "instructions"
printf '%-58s %12s\n' "everything (start-up included, spread over the misses)" "$total"
printf '%-58s %12s\n' "the request (gp_http_access)" "$(per ':gp_http_access ')"
printf '%-58s %12s\n' "  rendering the JSON (render_json_fn)" "$(per ':render_json_fn ')"
printf '%-58s %12s\n' "    number formatting (gp_fmt_g_list)" "$(per ':gp_fmt_g_list ')"
printf '%-58s %12s\n' "  the prediction (gp_reference_predict)" "$(per ':gp_reference_predict ')"
printf '%-58s %12s\n' "the cache's writer thread (writer_main)" "$(per ':writer_main ')"
