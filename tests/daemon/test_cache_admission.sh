#!/bin/sh
# gaitpredictd's cache admission rule (--cache-min-uses N, server/gp_door.h),
# end to end with the default N = 2: a first ask is computed and not stored
# (counted in gaitpredict_cache_writes_deferred_total), the second is
# computed and stored, on disk and in memory, the third is a hit from
# memory, and after a restart a hit from SQLite; N = 1 stores a first ask;
# N outside 1..16 is refused at start.
here=$(dirname "$0")
. "$here/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"

QA='leg_length_cm=93&body_mass_kg=61&cadence_steps_per_min=109&samples=11'
QB='leg_length_cm=93&body_mass_kg=62&cadence_steps_per_min=109&samples=11'

# cleanly STEPS: run them; on failure stop the daemon they left running
# (the next test starts its own)
cleanly() {
    "$@" && return 0
    [ -z "$PID" ] || { kill -TERM "$PID"; wait "$PID"; PID=""; }
    return 1
}
# rows KEY_PART: cache rows whose key contains KEY_PART (a cache key holds
# each input as %.17g: body_mass_kg=61; is exact, a length in m is not)
rows() { sqlite3 "$DB" "SELECT count(*) FROM cache WHERE instr(key, '$1') > 0"; }
# wait_rows KEY_PART N: until rows KEY_PART is N (the write-behind thread), 5 s at most
wait_rows() {
    i=0
    while [ $i -lt 100 ]; do
        [ "$(rows "$1")" = "$2" ] && return 0
        sleep 0.05
        i=$((i + 1))
    done
    echo "rows with '$1': $(rows "$1"), expected $2 within 5 s"
    return 1
}
metric() { http GET /metrics && sed -n "s/^$1 //p" "$T/body"; }
x_cache_is() { [ "$(header X-Cache)" = "$1" ] || { echo "X-Cache: '$(header X-Cache)', expected $1"; return 1; }; }
hot_hits() { metric gaitpredict_hot_cache_hits_total; }

t_start_default() {
    start_daemon && grep -q 'event=listening.* cache_min_uses=2' "$LOG"
}
# first ask: computed, not stored. The writer stores rows in the order they
# were queued: once B's row (stored on its second ask) is in, A's would be
# too, had it been queued. So A's absence then is no matter of timing.
t_first_ask_not_stored() {
    http GET "/v1/predictions?$QA" && status_is 200 && x_cache_is miss &&
        body_has '"cached":false' || return 1
    [ "$(metric gaitpredict_cache_writes_deferred_total)" = 1 ] || { echo "deferred not 1"; return 1; }
    http GET "/v1/predictions?$QB" && x_cache_is miss && http GET "/v1/predictions?$QB" &&
        x_cache_is miss || return 1
    wait_rows "body_mass_kg=62;" 1 || return 1
    [ "$(rows "body_mass_kg=61;")" = 0 ] || { echo "A's first ask was stored"; return 1; }
    # none of the three read the file: no key was ever stored before B's
    # second ask was answered (the cache's filter of its keys, gp_db.h)
    [ "$(metric gaitpredict_cache_lookups_skipped_total)" = 3 ] ||
        { echo "lookups skipped: $(metric gaitpredict_cache_lookups_skipped_total), expected 3"; return 1; }
}
# second ask: computed again (a miss), stored: one row
t_second_ask_stored() {
    http GET "/v1/predictions?$QA" && status_is 200 && x_cache_is miss &&
        body_has '"cached":false' || return 1
    wait_rows "body_mass_kg=61;" 1 &&
        [ "$(metric gaitpredict_cache_writes_deferred_total)" = 2 ] # A once, B once
}
# third ask: a hit, from memory (put there on the second ask)
t_third_ask_hot_hit() {
    h0=$(hot_hits)
    http GET "/v1/predictions?$QA" && status_is 200 && x_cache_is hit &&
        head -c 16 "$T/body" | grep -q '^{"cached":true,' || return 1
    # complete JSON (its length is the marked body's)
    python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["cached"] is True' "$T/body" ||
        return 1
    [ "$(hot_hits)" = $((h0 + 1)) ] || { echo "not served from memory"; return 1; }
    [ "$(metric gaitpredict_cache_writes_deferred_total)" = 2 ]
}
# a restart keeps it (SQLite), with an empty doorkeeper
t_restart_hit() {
    stop_daemon && start_daemon || return 1
    http GET "/v1/predictions?$QA" && status_is 200 && x_cache_is hit &&
        [ "$(metric gaitpredict_cache_writes_deferred_total)" = 0 ] && stop_daemon
}
# N = 1: today's rule, every miss stored, nothing deferred, not in memory
t_min_uses_one() {
    start_daemon --cache-min-uses 1 && grep -q 'cache_min_uses=1' "$LOG" || return 1
    q='leg_length_cm=93&body_mass_kg=63&cadence_steps_per_min=109&samples=11'
    http GET "/v1/predictions?$q" && x_cache_is miss && wait_rows "body_mass_kg=63;" 1 || return 1
    h0=$(hot_hits)
    http GET "/v1/predictions?$q" && x_cache_is hit || return 1 # from SQLite
    [ "$(hot_hits)" = "$h0" ] && [ "$(metric gaitpredict_cache_writes_deferred_total)" = 0 ] &&
        stop_daemon
}
# N = 3 through the environment: two misses deferred, the third stored
t_min_uses_three_env() {
    GAITPREDICT_CACHE_MIN_USES=3 start_daemon || return 1
    q='leg_length_cm=93&body_mass_kg=64&cadence_steps_per_min=109&samples=11'
    for want in miss miss miss hit; do
        http GET "/v1/predictions?$q" && x_cache_is $want || return 1
    done
    wait_rows "body_mass_kg=64;" 1 && [ "$(metric gaitpredict_cache_writes_deferred_total)" = 2 ] &&
        stop_daemon
}
t_help_names_it() {
    "$GAITPREDICTD" --help >"$T/help" && grep -q -- '--cache-min-uses *GAITPREDICT_CACHE_MIN_USES' "$T/help" &&
        grep -q 'proxy_cache_min_uses.*(default 2)' "$T/help"
}
t_out_of_range_refused() {
    for v in 0 17 -1 two; do
        timeout 10 "$GAITPREDICTD" --port 0 --db "$T/never.sqlite" --cache-min-uses $v 2>"$T/err"
        rc=$?
        [ $rc -eq 2 ] && grep -q -- "--cache-min-uses must be an integer between 1 and 16 (got '$v')" "$T/err" ||
            { echo "--cache-min-uses $v: exit $rc, $(cat "$T/err")"; return 1; }
    done
    GAITPREDICT_CACHE_MIN_USES=17 timeout 10 "$GAITPREDICTD" --port 0 --db "$T/never.sqlite" 2>"$T/err"
    rc=$?
    [ $rc -eq 2 ] && grep -q "GAITPREDICT_CACHE_MIN_USES must be an integer between 1 and 16 (got '17')" "$T/err" &&
        [ ! -e "$T/never.sqlite" ]
}

if ! command -v curl >/dev/null || ! command -v sqlite3 >/dev/null; then
    echo "needs curl and sqlite3 (deploy/install-deps)"
    FAILED=1
    finish
fi

check start_default_min_uses_2 t_start_default
check first_ask_miss_not_stored_deferred t_first_ask_not_stored
check second_ask_miss_stored t_second_ask_stored
check third_ask_hit_from_memory t_third_ask_hot_hit
check restart_keeps_it cleanly t_restart_hit
check min_uses_1_stores_first_ask cleanly t_min_uses_one
check min_uses_3_from_environment cleanly t_min_uses_three_env
check help_names_the_option t_help_names_it
check min_uses_0_17_refused_exit_2 t_out_of_range_refused
finish
