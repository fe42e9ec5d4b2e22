# Helpers for shell tests that print cmocka's summary lines.
# Source it; set GAITPREDICTD to the daemon binary. Every wait is bounded.
#
#   check NAME CONDITION...   run CONDITION (a command); count pass/fail
#   start_daemon [ARGS...]    start on 127.0.0.1, a free port, $T/cache.sqlite
#   stop_daemon               SIGTERM, wait (bounded), expect exit 0
#   http METHOD PATH [CURL ARGS...]  sets $STATUS, body in $T/body, headers in $T/headers
#   log_has PATTERN           the daemon's log has PATTERN (waits up to 10 s)
#   finish                    print the summary, exit non-zero on failures

set -u
PASSED=0
FAILED=0
FAILED_NAMES=""
T=$(mktemp -d "${TMPDIR:-/tmp}/gp_daemon_test.XXXXXX")
DB="$T/cache.sqlite"
PID=""
PORT=""
LOG=""
RUN=0
trap 'cleanup' EXIT

# The shared stores (docs/security.md): with GP_TEST_PG_URL set
# (tests/pg/with_pg.sh starts a throwaway server) each script gets fresh
# PostgreSQL databases for the records (GAITPREDICT_RECORDS_DB) and, unless
# GP_TEST_PG_STORES leaves "jobs" out, the jobs (GAITPREDICT_JOBS_DB), seen
# by the daemon and its keys command alike; else the SQLite defaults.
#   fresh_pg_db          a new empty database; prints its connection string
#   store_sql STORE SQL  rows of SQL ("a|b") on the records or jobs store
#                        ($RDB, or $DB for the jobs, when they are SQLite)
fresh_pg_db() {
    n="gp_t_$$_$(od -An -N4 -tx4 /dev/urandom | tr -d ' ')"
    psql "$GP_TEST_PG_URL" -X -q -c "CREATE DATABASE $n" >/dev/null || return 1
    echo "$GP_TEST_PG_URL" | sed "s/dbname=[^ ]*/dbname=$n/"
}
store_on_pg() { # store_on_pg records|jobs
    case $1 in
    records) case ${GAITPREDICT_RECORDS_DB:-} in *=*|postgres*) return 0 ;; esac ;;
    jobs) case ${GAITPREDICT_JOBS_DB:-} in *=*|postgres*) return 0 ;; esac ;;
    esac
    return 1
}
store_sql() {
    if store_on_pg "$1"; then
        if [ "$1" = records ]; then u=$GAITPREDICT_RECORDS_DB; else u=$GAITPREDICT_JOBS_DB; fi
        psql "$u" -X -Atq -v ON_ERROR_STOP=1 -c "$2"
    elif [ "$1" = records ]; then
        sqlite3 "${RDB:-$T/gaitpredict-records.sqlite}" "$2"
    else
        sqlite3 "$DB" "$2"
    fi
}
if [ -n "${GP_TEST_PG_URL:-}" ]; then
    GAITPREDICT_RECORDS_DB=$(fresh_pg_db) || { echo "cannot create a PostgreSQL database"; exit 1; }
    export GAITPREDICT_RECORDS_DB
    case " ${GP_TEST_PG_STORES:-records jobs} " in
    *" jobs "*) GAITPREDICT_JOBS_DB=$GAITPREDICT_RECORDS_DB; export GAITPREDICT_JOBS_DB ;;
    esac
fi

cleanup() {
    if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then
        kill -KILL "$PID" 2>/dev/null
    fi
    rm -rf "$T"
}

check() {
    name=$1
    shift
    echo "[ RUN      ] $name"
    if "$@"; then
        echo "[       OK ] $name"
        PASSED=$((PASSED + 1))
    else
        echo "[  FAILED  ] $name"
        FAILED=$((FAILED + 1))
        FAILED_NAMES="$FAILED_NAMES $name"
    fi
}

# The daemon binary's start line gives the port it got (--port 0).
start_daemon() {
    RUN=$((RUN + 1))
    LOG="$T/daemon.$RUN.log"
    "$GAITPREDICTD" --bind 127.0.0.1 --port 0 --db "$DB" --threads 2 "$@" 2>"$LOG" &
    PID=$!
    i=0
    while [ $i -lt 200 ]; do
        PORT=$(sed -n 's/.*event=listening.* port=\([0-9][0-9]*\).*/\1/p' "$LOG")
        [ -n "$PORT" ] && return 0
        kill -0 "$PID" 2>/dev/null || break
        sleep 0.05
        i=$((i + 1))
    done
    echo "daemon did not start:"
    cat "$LOG"
    return 1
}

stop_daemon() {
    [ -n "$PID" ] || return 1
    kill -TERM "$PID"
    i=0
    while [ $i -lt 200 ] && kill -0 "$PID" 2>/dev/null; do
        sleep 0.05
        i=$((i + 1))
    done
    if kill -0 "$PID" 2>/dev/null; then
        echo "daemon did not stop within 10 s"
        kill -KILL "$PID"
        PID=""
        return 1
    fi
    wait "$PID"
    rc=$?
    PID=""
    if [ $rc -ne 0 ] || grep -q 'ERROR: \(Address\|Leak\|Undefined\)Sanitizer\|runtime error' "$LOG"; then
        echo "daemon exit status $rc; log:"
        tail -40 "$LOG"
        return 1
    fi
    grep -q 'event=stopped' "$LOG"
}

http() {
    method=$1
    path=$2
    shift 2
    rm -f "$T/body" "$T/headers" # curl leaves them alone when nothing arrives
    STATUS=$(curl -s -o "$T/body" -D "$T/headers" -w '%{http_code}' --max-time 10 \
        -X "$method" "$@" "http://127.0.0.1:$PORT$path")
}

# header NAME: the value of a response header of the last http call
header() {
    tr -d '\r' <"$T/headers" | sed -n "s/^$1: //Ip" | head -1
}

body_has() { grep -q -- "$1" "$T/body"; }

# log_has PATTERN: grep -q PATTERN in the daemon's log, waiting up to 10 s
# for it. The access line (and the request counters) are written when
# libmicrohttpd reports the request completed, after the answer went out,
# so a client can read its answer before that line is there.
log_has() {
    i=0
    while [ $i -lt 100 ]; do
        grep -q -- "$1" "$LOG" && return 0
        sleep 0.1
        i=$((i + 1))
    done
    return 1
}
status_is() { [ "$STATUS" = "$1" ] || { echo "status $STATUS, expected $1"; head -c 300 "$T/body"; echo; return 1; }; }

finish() {
    echo "[==========] $((PASSED + FAILED)) test(s) run."
    echo "[  PASSED  ] $PASSED test(s)."
    if [ $FAILED -gt 0 ]; then
        echo "[  FAILED  ] $FAILED test(s), listed below:"
        for n in $FAILED_NAMES; do echo "[  FAILED  ] $n"; done
        exit 1
    fi
    exit 0
}
