#!/bin/sh
# The disk-fill attack (issue 14 item 3): one anonymous loopback client asks
# for large distinct predictions until far more
# than the volume holds has been served (the issue's case: samples=10001 on
# a 64 MiB volume). The cache's byte bound must keep the
# volume from filling, so patient records can still be written; and health
# must say "full" for a store that cannot take writes. The databases sit on a
# small tmpfs (DISK_FILL_MIB, default 64 MiB) in the daemon's own mount
# namespace; needs root and unshare -m, else skipped.
here=$(dirname "$0")
. "$here/../daemon/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"
GAITPREDICTD=$(cd "$(dirname "$GAITPREDICTD")" && pwd)/$(basename "$GAITPREDICTD") # nsenter changes directory

MIB=${DISK_FILL_MIB:-64}
SAMPLES=${DISK_FILL_SAMPLES:-10001} # ~5 MB a response: three fit the 16 MiB bound, so rows are evicted
JSON='Content-Type: application/json'
REC='"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"samples":5'
F="$T/vol"

ns() { nsenter -t "$PID" -m "$@"; }
health_field() { sed -n "s/.*\"$1\":\"*\([^\",}]*\).*/\1/p" "$T/body"; }

# --cache-min-uses 1: the flood asks for each prediction once, and what is
# tested is the byte bound on what the cache stores (with the default 2
# nothing of it would be stored at all)
t_start_on_small_volume() {
    mkdir -p "$F"
    RUN=$((RUN + 1))
    LOG="$T/daemon.$RUN.log"
    unshare -m --propagation private sh -c \
        'mount -t tmpfs -o size="$3"m gp-fill "$1" && exec "$2" --bind 127.0.0.1 --port 0 --threads 2 --db "$1/cache.sqlite" --cache-min-uses 1' \
        sh "$F" "$GAITPREDICTD" "$MIB" 2>"$LOG" &
    PID=$!
    i=0
    while [ $i -lt 100 ] && ! grep -q event=listening "$LOG"; do sleep 0.05; i=$((i + 1)); done
    PORT=$(sed -n 's/.*event=listening.* port=\([0-9][0-9]*\).*/\1/p' "$LOG")
    [ -n "$PORT" ] || { cat "$LOG"; return 1; }
    TOK=$(ns "$GAITPREDICTD" keys create --role records --db "$F/cache.sqlite" 2>/dev/null)
}

t_flood_leaves_room_for_records() {
    # 3x the volume in distinct large responses, as fast as they come
    want=$((3 * MIB * 1024 * 1024)) served=0 n=0 t0=$(date +%s.%N)
    while [ $served -lt $want ] && [ $n -lt 200 ]; do
        http GET "/v1/predictions?leg_length_cm=90&body_mass_kg=70&cadence_steps_per_min=$((60 + n))&samples=$SAMPLES"
        status_is 200 || return 1
        served=$((served + $(wc -c <"$T/body")))
        n=$((n + 1))
    done
    t1=$(date +%s.%N)
    sleep 1 # the write-behind queue drains (bounded: 16 MiB)
    used=$(ns df -k --output=used "$F" | tail -1)
    avail=$(ns df -k --output=avail "$F" | tail -1)
    ls_out=$(ns ls -l "$F" | tail -n +2 | awk '{printf "%s=%s ", $NF, $5}')
    echo "flood: $n responses, $served bytes in $(echo "$t1 - $t0" | bc) s onto a $MIB MiB volume;" \
        "after: used ${used} KiB, free ${avail} KiB; files: $ls_out"
    http POST /v1/records -H "Authorization: Bearer $TOK" -H "$JSON" \
        -d "{\"patient_id\":\"after-flood\",\"clinician_id\":\"c\",$REC}"
    status_is 201 || return 1
    http GET /v1/health && status_is 200 || return 1
    cat "$T/body"
    [ "$(health_field status)" = ok ] && [ "$(health_field records)" = ok ] &&
        [ "$(health_field database)" = ok ] || return 1
    bytes=$(health_field cache_bytes) max=$(health_field cache_max_bytes)
    # the automatic bound: a quarter of the volume (what was free at start plus the empty cache)
    [ "$max" -gt 0 ] && [ "$max" -le $((MIB * 1024 * 1024 / 4)) ] && [ "$bytes" -le "$max" ] || return 1
    # rows were stored and evicted by bytes, not refused altogether
    [ "$(health_field cache_rows)" -ge 1 ] || return 1
    # and the volume keeps at least half its space (bound 1/4 + keys, pages, WAL)
    [ "$avail" -ge $((MIB * 1024 / 2)) ]
}

t_health_says_full() {
    ns dd if=/dev/zero of="$F/filler" bs=64k 2>/dev/null
    http GET /v1/health && status_is 200 || return 1
    cat "$T/body"
    [ "$(health_field status)" = degraded ] && [ "$(health_field records)" = full ] &&
        [ "$(health_field database)" = full ] || return 1
    # a record now fails, and health keeps saying so
    http POST /v1/records -H "Authorization: Bearer $TOK" -H "$JSON" \
        -d "{\"patient_id\":\"during-full\",\"clinician_id\":\"c\",$REC}"
    status_is 507 || return 1
    http GET /v1/health && [ "$(health_field records)" = full ] || return 1
    grep -q 'event=health_records_error state=full' "$LOG" || return 1
    # space returns: a record is written, health is ok again
    ns rm -f "$F/filler"
    http POST /v1/records -H "Authorization: Bearer $TOK" -H "$JSON" \
        -d "{\"patient_id\":\"after-full\",\"clinician_id\":\"c\",$REC}"
    status_is 201 || return 1
    http GET /v1/health && [ "$(health_field status)" = ok ] && [ "$(health_field records)" = ok ]
}

if [ "$(id -u)" -ne 0 ] || ! unshare -m true 2>/dev/null; then
    echo "[  SKIPPED ] disk fill: needs root and unshare -m (mount namespaces)"
    finish
fi
for c in curl bc nsenter; do
    command -v $c >/dev/null || { echo "needs $c (deploy/install-deps)"; FAILED=1; finish; }
done
check start_on_a_small_volume t_start_on_small_volume
check flood_of_large_predictions_leaves_room_for_records t_flood_leaves_room_for_records
check health_says_full_when_records_cannot_be_written t_health_says_full
check graceful_stop stop_daemon
finish
