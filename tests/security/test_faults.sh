#!/bin/sh
# Faults, end to end (docs/security.md): kill -9 during write-heavy load,
# a full disk under the databases, a corrupted cache at start, and a
# records database that is never replaced. The real daemon on 127.0.0.1,
# free ports, temporary files; every loop is bounded.
here=$(dirname "$0")
. "$here/../daemon/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"
GAITPREDICTD=$(cd "$(dirname "$GAITPREDICTD")" && pwd)/$(basename "$GAITPREDICTD") # nsenter changes directory

# The cache faults here are about the store itself (rows written by one ask
# each, then damaged or moved aside; puts failing on a full disk): every
# daemon stores its first ask (--cache-min-uses 1). The default rule has its
# own tests (tests/daemon/test_cache_admission.sh).
GAITPREDICT_CACHE_MIN_USES=1
export GAITPREDICT_CACHE_MIN_USES

JSON='Content-Type: application/json'
RDB="$T/gaitpredict-records.sqlite"
REC='"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"samples":5'

# writer N COUNT TOKEN URL: POST records one after another; every 2xx id to $T/ack.N
writer() {
    n=$1 count=$2 tok=$3 url=$4
    i=0 fails=0
    : >"$T/ack.$n"
    while [ $i -lt "$count" ] && [ $fails -lt 3 ]; do
        out=$(curl -s --max-time 5 -w '\n%{http_code}' -H "Authorization: Bearer $tok" -H "$JSON" \
            -d "{\"patient_id\":\"w$n\",\"clinician_id\":\"c$n\",$REC}" "$url/v1/records")
        code=$(echo "$out" | tail -1)
        if [ "$code" = 201 ]; then
            echo "$out" | sed -n 's/^{"record":{"id":\([0-9]*\),.*/\1/p' >>"$T/ack.$n"
        else
            fails=$((fails + 1))
        fi
        i=$((i + 1))
    done
}

t_kill9_during_writes() {
    start_daemon || return 1
    TOK=$("$GAITPREDICTD" keys create --role records --db "$DB" 2>/dev/null) || return 1
    pids=""
    for n in 1 2 3 4; do
        writer $n 2000 "$TOK" "http://127.0.0.1:$PORT" &
        pids="$pids $!"
    done
    # kill once writes are flowing: 40 acknowledged, or 10 s (a loaded CI machine)
    i=0
    while [ $i -lt 50 ] && [ "$(cat "$T"/ack.* 2>/dev/null | wc -l)" -lt 40 ]; do
        sleep 0.2
        i=$((i + 1))
    done
    kill -KILL "$PID"
    wait "$PID" 2>/dev/null
    PID=""
    for p in $pids; do wait "$p"; done
    cat "$T"/ack.* | sort -n >"$T/acked"
    acked=$(wc -l <"$T/acked")
    [ "$acked" -ge 5 ] || { echo "only $acked records acknowledged before the kill"; return 1; }
    if ! store_on_pg records; then
        ic=$(sqlite3 "$RDB" 'PRAGMA integrity_check')
        [ "$ic" = ok ] || { echo "integrity_check: $ic"; return 1; }
    fi
    # (on PostgreSQL: each record's audit row came with it, none without)
    store_on_pg records && { [ "$(store_sql records "SELECT count(*) FROM records r WHERE NOT EXISTS
        (SELECT 1 FROM audit a WHERE a.record_id = r.id AND a.action = 'record_create')")" = 0 ] ||
        { echo "records without their audit row"; return 1; }; }
    store_sql records 'SELECT id FROM records' | sort -n >"$T/stored"
    missing=$(comm -23 "$T/acked" "$T/stored" | wc -l)
    echo "acknowledged $acked, stored $(wc -l <"$T/stored"), missing $missing"
    [ "$missing" -eq 0 ] || return 1
    # and the daemon starts again on it, serving the same records
    start_daemon || return 1
    http GET "/v1/records?patient_id=w1&clinician_id=c&limit=500" -H "Authorization: Bearer $TOK" && status_is 200 || return 1
    { store_on_pg records || [ "$(sqlite3 "$RDB" 'PRAGMA quick_check')" = ok ]; } && stop_daemon
}

t_corrupted_cache_moved_aside() {
    start_daemon || return 1
    for c in 100 101 102 103 104 105; do
        http GET "/v1/predictions?leg_length_cm=90&body_mass_kg=70&cadence_steps_per_min=$c" || return 1
    done
    stop_daemon || return 1
    [ "$(sqlite3 "$DB" 'SELECT count(*) FROM cache')" -ge 6 ] || return 1
    # scribble over the second page (a b-tree page): header intact, content not
    head -c 4096 /dev/urandom | dd of="$DB" bs=4096 seek=1 conv=notrunc 2>/dev/null
    start_daemon || return 1
    grep -q 'event=cache_corrupt action=moved_aside moved_to=.*cache.sqlite.corrupt-' "$LOG" || { cat "$LOG"; return 1; }
    ls "$T"/cache.sqlite.corrupt-* >/dev/null || return 1
    http GET '/v1/predictions?leg_length_cm=90&body_mass_kg=70&cadence_steps_per_min=100' &&
        status_is 200 && [ "$(header X-Cache)" = miss ] || return 1
    http GET /v1/health && body_has '"status":"ok"' && stop_daemon || return 1
    [ "$(sqlite3 "$DB" 'PRAGMA integrity_check')" = ok ]
}

# A cache damaged at every start (a failing disk) must not fill the disk
# with copies: the newest 3 stay, older ones (and their -wal) go.
t_corrupt_copies_pruned() {
    start_daemon || return 1
    http GET '/v1/predictions?leg_length_cm=90&body_mass_kg=70&cadence_steps_per_min=100' || return 1
    stop_daemon || return 1
    rm -f "$T"/cache.sqlite.corrupt-*
    for t in 1000000001 1000000002 1000000003 1000000004; do : >"$T/cache.sqlite.corrupt-$t"; done
    : >"$T/cache.sqlite.corrupt-1000000001-wal"
    head -c 4096 /dev/urandom | dd of="$DB" bs=4096 seek=1 conv=notrunc 2>/dev/null
    start_daemon || return 1 # moves the damaged cache aside: 5 copies, 3 kept
    grep -q 'event=cache_corrupt action=moved_aside' "$LOG" &&
        grep -q 'event=cache_corrupt_pruned removed=2 kept_newest=3' "$LOG" || { cat "$LOG"; return 1; }
    ls "$T"/cache.sqlite.corrupt-* | grep -v -- -wal >"$T/copies"
    [ "$(wc -l <"$T/copies")" -eq 3 ] && ! [ -e "$T/cache.sqlite.corrupt-1000000001" ] &&
        ! [ -e "$T/cache.sqlite.corrupt-1000000001-wal" ] && ! [ -e "$T/cache.sqlite.corrupt-1000000002" ] &&
        [ -e "$T/cache.sqlite.corrupt-1000000004" ] || { cat "$T/copies"; return 1; }
    stop_daemon
}

# One flipped digit inside a cached body, in the file (SQLite pages carry no
# checksum, so SQLite reads it happily): the body's checksum (schema 3)
# catches it, the prediction is recomputed, the damage logged once, and the
# answer is the right one.
# cleanly STEPS: run them; on failure stop the daemon they left running
# (the later tests start their own on the same files)
cleanly() {
    "$@" && return 0
    [ -z "$PID" ] || { kill -TERM "$PID"; wait "$PID"; PID=""; }
    return 1
}

t_cache_checksum() {
    CQ='leg_length_cm=92&body_mass_kg=72&cadence_steps_per_min=110&samples=11'
    start_daemon || return 1
    http GET "/v1/predictions?$CQ" && status_is 200 && [ "$(header X-Cache)" = miss ] || return 1
    cp "$T/body" "$T/good.json"
    stop_daemon || return 1 # the write-behind queue is stored and the WAL checkpointed
    python3 - "$DB" "$T/good.json" <<'PY' || return 1
import sys
db, good = sys.argv[1], open(sys.argv[2], 'rb').read()
data = bytearray(open(db, 'rb').read())
# a stretch of the body's numbers, found once in the file; change one digit
for start in range(len(good) // 2, len(good) - 24):
    chunk = good[start:start + 24]
    if chunk[0:1].isdigit() and data.count(chunk) == 1:
        break
else:
    sys.exit('no unique stretch of the body in the cache file')
at = data.find(chunk)
data[at] = ord('9') if data[at] != ord('9') else ord('1')
open(db, 'r+b').write(data)
print('flipped the digit at byte', at)
PY
    start_daemon || return 1
    http GET "/v1/predictions?$CQ" && status_is 200 && [ "$(header X-Cache)" = miss ] ||
        { echo "the damaged row was served (X-Cache: $(header X-Cache))"; return 1; }
    cmp -s "$T/body" "$T/good.json" || { echo "served body differs from the computed one"; return 1; }
    [ "$(grep -c 'event=cache_error op=checksum rows=1 a cached body failed its checksum' "$LOG")" -eq 1 ] ||
        { cat "$LOG"; return 1; }
    # stored again (with its sum) and served as a hit, the same numbers
    i=0
    while [ $i -lt 50 ]; do
        http GET "/v1/predictions?$CQ" && [ "$(header X-Cache)" = hit ] && break
        sleep 0.1
        i=$((i + 1))
    done
    [ "$(header X-Cache)" = hit ] || return 1
    sed 's/"cached":true/"cached":false/' "$T/body" | cmp -s - "$T/good.json" || return 1
    [ "$(grep -c 'op=checksum' "$LOG")" -eq 1 ] && stop_daemon
}

t_records_never_replaced() {
    # garbage where the records database should be
    printf 'patient records of another system\n' >"$T/r1.sqlite"
    sum=$(cksum <"$T/r1.sqlite")
    "$GAITPREDICTD" --port 0 --db "$T/c1.sqlite" --records-db "$T/r1.sqlite" 2>"$T/err" && return 1
    grep -q 'not an SQLite database: refusing to use or replace it' "$T/err" &&
        [ "$(cksum <"$T/r1.sqlite")" = "$sum" ] || { cat "$T/err"; return 1; }
    # a records database with a damaged page
    cp "$RDB" "$T/r2.sqlite"
    sqlite3 "$T/r2.sqlite" 'PRAGMA wal_checkpoint(TRUNCATE)' >/dev/null
    head -c 4096 /dev/urandom | dd of="$T/r2.sqlite" bs=4096 seek=2 conv=notrunc 2>/dev/null
    sum=$(cksum <"$T/r2.sqlite")
    "$GAITPREDICTD" --port 0 --db "$T/c2.sqlite" --records-db "$T/r2.sqlite" 2>"$T/err" && return 1
    grep -q 'never replaced\|cannot read the records database\|refusing' "$T/err" &&
        [ "$(cksum <"$T/r2.sqlite")" = "$sum" ] || { cat "$T/err"; return 1; }
    # another application's database, and a cache given as the records database
    sqlite3 "$T/r3.sqlite" 'CREATE TABLE patients(x); INSERT INTO patients VALUES (1)'
    "$GAITPREDICTD" --port 0 --db "$T/c3.sqlite" --records-db "$T/r3.sqlite" 2>"$T/err" && return 1
    grep -q 'is not a gaitpredict records database' "$T/err" &&
        [ "$(sqlite3 "$T/r3.sqlite" 'SELECT count(*) FROM patients')" = 1 ] || return 1
    "$GAITPREDICTD" --port 0 --db "$T/c4.sqlite" --records-db "$DB" 2>"$T/err" && return 1
    grep -q 'is not a gaitpredict records database' "$T/err" || return 1
    # and the records database given as the cache is refused, not moved aside
    "$GAITPREDICTD" --port 0 --db "$RDB" --records-db "$T/r5.sqlite" 2>"$T/err" && return 1
    grep -q 'is the records database, not a cache' "$T/err" && [ -f "$RDB" ] &&
        [ "$(sqlite3 "$RDB" 'PRAGMA quick_check')" = ok ]
}

# Databases on a read-only mount (or, not as root, in a directory without
# write permission) at start: the daemon says exactly that and exits 1,
# for the cache as for the records (neither is taken for damage, nothing is
# moved aside or changed). Root ignores chmod, so as root the directory is
# bind-mounted read-only in a mount namespace of the test's own.
t_read_only_at_start() {
    RO="$T/ro"
    mkdir -p "$RO" "$T/rw"
    cp "$DB" "$RO/cache.sqlite" && cp "$RDB" "$RO/gaitpredict-records.sqlite" || return 1
    before=$(cat "$RO"/* | cksum)
    # shellcheck disable=SC2016
    run='"$1" --port 0 --db "$2/cache.sqlite" 2>"$3/ro1.err"; echo $? >"$3/ro1.rc"
         "$1" --port 0 --db "$3/rw/cache.sqlite" --records-db "$2/gaitpredict-records.sqlite" 2>"$3/ro2.err"; echo $? >"$3/ro2.rc"'
    if [ "$(id -u)" -eq 0 ]; then
        if ! unshare -m true 2>/dev/null; then
            echo "skipped: root needs unshare -m for a read-only bind mount (chmod does not stop root)"
            return 0
        fi
        why='read-only file system'
        unshare -m --propagation private sh -c             'mount --bind "$2" "$2" && mount -o remount,bind,ro "$2" || exit 9
             '"$run" sh "$GAITPREDICTD" "$RO" "$T" || { echo "read-only bind mount failed"; return 1; }
    else
        why='permission denied'
        chmod 555 "$RO"
        sh -c "$run" sh "$GAITPREDICTD" "$RO" "$T"
        chmod 755 "$RO"
    fi
    cat "$T/ro1.err" "$T/ro2.err"
    [ "$(cat "$T/ro1.rc")" = 1 ] && [ "$(cat "$T/ro2.rc")" = 1 ] || return 1
    grep -q "cannot write the cache $RO/cache.sqlite: $why" "$T/ro1.err" &&
        grep -q "cannot write the records database $RO/gaitpredict-records.sqlite: $why" "$T/ro2.err" || return 1
    ! grep -q 'corrupt\|restore it from a backup' "$T/ro1.err" "$T/ro2.err" || return 1
    ! ls "$RO"/*.corrupt-* >/dev/null 2>&1 && [ "$(cat "$RO"/* | cksum)" = "$before" ]
}

# The databases on a 3 MiB tmpfs in a mount namespace of the daemon's own.
t_disk_full() {
    if [ "$(id -u)" -ne 0 ] || ! unshare -m true 2>/dev/null; then
        echo "skipped: needs root and unshare -m (mount namespaces)"
        return 0
    fi
    F="$T/full"
    mkdir -p "$F"
    RUN=$((RUN + 1))
    LOG="$T/daemon.$RUN.log"
    unshare -m --propagation private sh -c \
        'mount -t tmpfs -o size=3m gp-full "$1" && exec "$2" --bind 127.0.0.1 --port 0 --threads 2 --db "$1/cache.sqlite" --cache-max-rows 0' \
        sh "$F" "$GAITPREDICTD" 2>"$LOG" &
    PID=$!
    i=0
    while [ $i -lt 100 ] && ! grep -q event=listening "$LOG"; do sleep 0.05; i=$((i + 1)); done
    PORT=$(sed -n 's/.*event=listening.* port=\([0-9][0-9]*\).*/\1/p' "$LOG")
    [ -n "$PORT" ] || { cat "$LOG"; return 1; }
    ns() { nsenter -t "$PID" -m "$@"; }
    TOK=$(ns "$GAITPREDICTD" keys create --role records --db "$F/cache.sqlite" 2>/dev/null) || return 1
    A=$(ns "$GAITPREDICTD" keys create --role admin --db "$F/cache.sqlite" 2>/dev/null) || return 1
    : >"$T/full.acked"
    post() {
        http POST /v1/records -H "Authorization: Bearer $TOK" -H "$JSON" \
            -d "{\"patient_id\":\"$1\",\"clinician_id\":\"c\",$REC}"
        [ "$STATUS" = 201 ] && sed -n 's/^{"record":{"id":\([0-9]*\),.*/\1/p' "$T/body" >>"$T/full.acked"
        return 0
    }
    post before-full
    status_is 201 || return 1
    # fill the disk
    ns dd if=/dev/zero of="$F/filler" bs=64k 2>/dev/null
    i=0
    while [ $i -lt 400 ]; do
        post during-full
        [ "$STATUS" = 201 ] || break
        i=$((i + 1))
    done
    status_is 507 && body_has '"code":"insufficient_storage"' || return 1
    grep -q 'event=records_error op=create kind=full' "$LOG" || return 1
    # predictions are still served (uncached), health answers
    i=0
    while [ $i -lt 5 ]; do
        http GET "/v1/predictions?leg_length_cm=91&body_mass_kg=70&cadence_steps_per_min=$((120 + i))"
        status_is 200 || return 1
        i=$((i + 1))
    done
    http GET /v1/health && status_is 200 || return 1
    # nothing corrupted
    ic=$(ns sqlite3 "$F/gaitpredict-records.sqlite" 'PRAGMA integrity_check')
    [ "$ic" = ok ] || { echo "records integrity_check on a full disk: $ic"; return 1; }
    # space returns: writing resumes, every acknowledged record is there
    ns rm -f "$F/filler"
    post after-full
    status_is 201 || return 1
    http GET "/v1/records?patient_id=after-full&clinician_id=c" -H "Authorization: Bearer $TOK" && status_is 200 &&
        body_has '"id":' || return 1
    ns sqlite3 "$F/gaitpredict-records.sqlite" 'SELECT id FROM records' | sort -n >"$T/full.stored"
    sort -n "$T/full.acked" >"$T/full.acked.s"
    [ "$(comm -23 "$T/full.acked.s" "$T/full.stored" | wc -l)" -eq 0 ] || return 1
    [ "$(ns sqlite3 "$F/gaitpredict-records.sqlite" 'PRAGMA integrity_check')" = ok ] || return 1
    echo "acknowledged $(wc -l <"$T/full.acked") records around the full disk; all present"
    stop_daemon
}

for c in curl sqlite3 python3; do
    command -v $c >/dev/null || { echo "needs $c (deploy/install-deps)"; FAILED=1; finish; }
done

check kill9_during_writes_integrity_and_acked_present t_kill9_during_writes
if store_on_pg records; then
    # the rest are faults of SQLite files (the cache stays one): the SQLite pass covers them
    echo "[  SKIPPED ] corrupted cache, foreign records file, full disk: SQLite-file faults, run in the SQLite pass"
else
check corrupted_cache_moved_aside_and_rebuilt t_corrupted_cache_moved_aside
check corrupt_copies_pruned_newest_3_kept cleanly t_corrupt_copies_pruned
check cache_checksum_flipped_digit_recomputed cleanly t_cache_checksum
check records_database_never_replaced t_records_never_replaced
check read_only_at_start_said_exit_1 t_read_only_at_start
check disk_full_507_predictions_served_resumes t_disk_full
fi
finish
