#!/bin/sh
# Two daemons on one PostgreSQL jobs queue (docs/security.md "Stores"):
# every job submitted to one of them runs exactly once, the idle daemon
# takes queued jobs of the busy one (FOR UPDATE SKIP LOCKED), and when a
# daemon is killed (-9) while running a job the other puts that job back to
# queued and runs it. Run by tests/pg/with_pg.sh (GP_TEST_PG_URL); each
# daemon keeps its own SQLite cache.
here=$(dirname "$0")
. "$here/../daemon/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"
if [ -z "${GP_TEST_PG_URL:-}" ]; then
    echo "[  SKIPPED ] shared jobs: no PostgreSQL server (run through tests/pg/with_pg.sh)"
    echo "[  SKIPPED ] 1 test(s)."
    exit 0
fi

JSON='Content-Type: application/json'
IN='"speed_m_s":1.5,"cycle_period_s":1.0,"double_stance_s":0.18,"body_mass_kg":101.7,"height_m":1.78'
# a solve of a few tenths of a second, so that jobs queue up behind one worker
job() { echo "{$IN,\"starts\":2,\"max_evaluations\":600,\"samples\":40,\"seed\":$1}"; }
N=6
PA="" PB="" LA="" LB="" PORTA="" PORTB=""
cleanup_both() {
    for p in $PA $PB; do kill -KILL "$p" 2>/dev/null; done
}
trap 'cleanup_both; cleanup' EXIT

start_two() {
    DB="$T/cache-a.sqlite"
    start_daemon --job-workers 1 --job-queue-per-key 0 --job-evaluations-per-key 0 || return 1
    PA=$PID LA=$LOG PORTA=$PORT
    PID=""
    DB="$T/cache-b.sqlite"
    start_daemon --job-workers 1 --job-queue-per-key 0 --job-evaluations-per-key 0 || return 1
    PB=$PID LB=$LOG PORTB=$PORT
    PID=""
    grep -q 'shared=yes' "$LA" && grep -q 'shared=yes' "$LB"
}
# submit N jobs to daemon A only; their ids to $T/ids
submit_to_a() {
    : >"$T/ids"
    i=1
    while [ $i -le $N ]; do
        PORT=$PORTA
        http POST /v1/jobs -H "$JSON" -d "$(job "$1$i")"
        [ "$STATUS" = 202 ] || { echo "POST $i: $STATUS"; return 1; }
        sed -n 's/.*"id":"\([0-9a-f]\{32\}\)".*/\1/p' "$T/body" | head -1 >>"$T/ids"
        i=$((i + 1))
    done
}
wait_all_done() { # at most $1 s
    n=0
    while [ $n -lt $(($1 * 10)) ]; do
        done=$(store_sql jobs "SELECT count(*) FROM ren_jobs WHERE status = 'done'")
        [ "$done" -ge "$N" ] && return 0
        sleep 0.1
        n=$((n + 1))
    done
    echo "after $1 s: $(store_sql jobs "SELECT status, count(*) FROM ren_jobs GROUP BY status")"
    return 1
}
# wait_done_logged: a worker stores a job's row as done before it logs
# event=job_done (server/jobs.c: the row, the cache put, then the line), so
# a poll of the rows can see the last job done before its line is written:
# wait for every job's line (10 s at most, the gap is a cache put) before
# the lines are counted; the counts that follow fail if one never comes.
wait_done_logged() {
    n=0
    while [ $n -lt 100 ]; do
        all=1
        for id in $(cat "$T/ids"); do
            cat "$LA" "$LB" | grep -q "event=job_done job=$id" || { all=0; break; }
        done
        [ $all = 1 ] && return 0
        sleep 0.1
        n=$((n + 1))
    done
    return 0
}

t_each_job_once() {
    start_two || return 1
    submit_to_a 1 || return 1
    wait_all_done 120 || return 1
    wait_done_logged
    for id in $(cat "$T/ids"); do
        runs=$(cat "$LA" "$LB" | grep -c "event=job_started job=$id")
        [ "$runs" = 1 ] || { echo "job $id started $runs times"; return 1; }
    done
    # the idle daemon took part of the busy one's queue
    taken=$(grep -c 'event=job_taken job=.* queued_by=another_instance' "$LB")
    ran_a=$(grep -c 'event=job_done' "$LA")
    echo "daemon A ran $ran_a, daemon B took $taken of A's $N jobs"
    [ "$taken" -ge 1 ] && [ $((ran_a + taken)) -eq $N ] || return 1
    # and either daemon answers for any job (one shared table)
    PORT=$PORTB
    http GET "/v1/jobs/$(head -1 "$T/ids")" && status_is 200 && body_has '"status":"done"'
}

t_kill9_running_job_taken_over() {
    submit_to_a 2 || return 1
    # kill A while it runs one of them: whichever A started (B, idle, may
    # take any of A's jobs first, the first one included) and is still running
    n=0 on_a=""
    while [ $n -lt 400 ] && [ -z "$on_a" ]; do
        for id in $(cat "$T/ids"); do
            grep -q "event=job_started job=$id" "$LA" && ! grep -q "event=job_done job=$id" "$LA" &&
                [ "$(store_sql jobs "SELECT status FROM ren_jobs WHERE id = '$id'")" = running ] &&
                { on_a=$id; break; }
        done
        [ -n "$on_a" ] || sleep 0.05
        n=$((n + 1))
    done
    [ -n "$on_a" ] || { echo "A never held a running job"; tail -5 "$LA"; return 1; }
    kill -KILL "$PA"
    wait "$PA" 2>/dev/null
    PA=""
    # B puts A's running row back to queued and runs every job; each done once
    n=0
    while [ $n -lt 1200 ]; do
        left=$(store_sql jobs "SELECT count(*) FROM ren_jobs WHERE status <> 'done'")
        [ "$left" = 0 ] && break
        sleep 0.1
        n=$((n + 1))
    done
    [ "$left" = 0 ] || { store_sql jobs "SELECT id, status, error FROM ren_jobs WHERE status <> 'done'"; return 1; }
    grep -q 'event=jobs_requeued count=1 reason=daemon_gone' "$LB" || { tail -5 "$LB"; return 1; }
    wait_done_logged
    for id in $(cat "$T/ids"); do
        d=$(cat "$LA" "$LB" | grep -c "event=job_done job=$id")
        [ "$d" = 1 ] || { echo "job $id done $d times"; return 1; }
    done
    [ "$(store_sql jobs "SELECT count(*) FROM ren_jobs WHERE status = 'running'")" = 0 ]
}

t_stop_b() {
    PID=$PB LOG=$LB
    PB=""
    stop_daemon
}

check two_daemons_each_job_runs_once t_each_job_once
check kill9_running_job_taken_over_by_the_other t_kill9_running_job_taken_over
check graceful_stop t_stop_b
finish
