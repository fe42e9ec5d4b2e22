#!/bin/sh
# Access control, patient records, TLS and limits, end to end: the real
# daemon on 127.0.0.1 (and 0.0.0.0 for the bind policy; traffic only to
# 127.0.0.1/127.0.0.2), free ports, temporary databases. docs/security.md.
here=$(dirname "$0")
. "$here/../daemon/lib.sh"
: "${GAITPREDICTD:?set GAITPREDICTD to the daemon binary}"
GAITPREDICTD=$(cd "$(dirname "$GAITPREDICTD")" && pwd)/$(basename "$GAITPREDICTD") # nsenter changes directory

JSON='Content-Type: application/json'
Q='leg_length_cm=92&body_mass_kg=72&cadence_steps_per_min=110&samples=11'
REC='"leg_length_cm":92,"body_mass_kg":72,"cadence_steps_per_min":110,"samples":5'
RDB="$T/gaitpredict-records.sqlite"
PATIENT='MRN-4711-secret'
CLIN='dr.hidden-name'

keys() { "$GAITPREDICTD" keys "$@" --db "$DB"; }
# call TOKEN METHOD PATH [curl args]
call() {
    tok=$1
    shift
    if [ -n "$tok" ]; then
        http "$@" -H "Authorization: Bearer $tok"
    else
        http "$@"
    fi
}
record() { # record TOKEN PATIENT
    call "$1" POST /v1/records -H "$JSON" -d "{\"patient_id\":\"$2\",\"clinician_id\":\"$CLIN\",$REC}"
}

# A token's secret half, whole: the 43 characters after "gpk_", the 16-digit
# id and its '_'. Not ${tok##*_}: the secret may hold '_' itself, and the tail
# after its last '_' can be a few characters found in any log or file by chance.
secret_of() {
    sec=$(echo "$1" | cut -c22-)
    [ ${#sec} -eq 43 ] || { echo "secret_of: not a token: $1" >&2; return 1; }
    echo "$sec"
}

t_anonymous_loopback() {
    http GET "/v1/predictions?$Q" && status_is 200 &&
        log_has 'event=access method=GET path=/v1/predictions status=200 .* key=anonymous' &&
        grep -q 'event=security tls=off api_keys=0 anonymous=loopback' "$LOG"
}
t_records_store_named() {
    if ! store_on_pg records; then
        grep -q "records_db=$RDB\$" "$LOG"
        return
    fi
    grep -q 'records_db=postgresql host=.* dbname=gp_t_' "$LOG" || { grep event=security "$LOG"; return 1; }
    # a password in the connection string never reaches the log or the keys command's messages
    shared=$GAITPREDICT_RECORDS_DB
    GAITPREDICT_RECORDS_DB="$shared password=hunter2-secret"
    "$GAITPREDICTD" keys create --role predict --label pw --db "$DB" >/dev/null 2>"$T/pw.err"
    rc=$?
    GAITPREDICT_RECORDS_DB=$shared
    [ $rc -eq 0 ] && grep -q 'in postgresql host=' "$T/pw.err" && ! grep -q hunter2 "$T/pw.err" ||
        { cat "$T/pw.err"; return 1; }
    "$GAITPREDICTD" keys revoke "$(sed -n 's/^created key \([0-9a-f]*\) .*/\1/p' "$T/pw.err")" \
        --db "$DB" 2>/dev/null
}
t_keys_cli() {
    P_TOK=$(keys create --role predict --label "lab system" 2>"$T/kc.err") || { cat "$T/kc.err"; return 1; }
    R_TOK=$(keys create --role records --label "rehab records" 2>/dev/null) || return 1
    A_TOK=$(keys create --role admin --label "dpo" 2>/dev/null) || return 1
    X_TOK=$(keys create --role predict --label "to revoke" 2>/dev/null) || return 1
    echo "$P_TOK" | grep -qE '^gpk_[0-9a-f]{16}_[A-Za-z0-9_-]{43}$' || { echo "token shape: $P_TOK"; return 1; }
    grep -q 'shown only now' "$T/kc.err" || return 1
    keys list >"$T/list" || return 1
    [ "$(grep -c 'predict\|records\|admin' "$T/list")" -ge 4 ] || { cat "$T/list"; return 1; }
    secret=$(secret_of "$P_TOK") || return 1
    # only hashes are stored: neither the token nor its secret half is in the file
    ! grep -q -- "$secret" "$T/list" && ! grep -qa -- "$secret" "$RDB" &&
        [ "$(store_sql records 'SELECT min(length(hash)), max(length(hash)) FROM api_keys')" = "32|32" ] &&
        keys create --role root >/dev/null 2>&1
    [ $? -ne 0 ] || return 1
    keys create --role predict --label "$(printf 'bad\001')" >/dev/null 2>&1 && return 1
    return 0
}
t_401() {
    call "" POST /v1/records -H "$JSON" -d "{\"patient_id\":\"p1\",\"clinician_id\":\"c\",$REC}" &&
        status_is 401 && body_has '"code":"unauthorized"' &&
        [ "$(header WWW-Authenticate)" = 'Bearer realm="gaitpredict"' ] || return 1
    call "gpk_0000000000000000_AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA" GET "/v1/predictions?$Q" &&
        status_is 401 && body_has '"code":"invalid_token"' &&
        header WWW-Authenticate | grep -q 'error="invalid_token"' || return 1
    # the right id with a wrong secret
    wrong="${P_TOK%_*}_BBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBB"
    call "$wrong" GET "/v1/predictions?$Q" && status_is 401 || return 1
    http GET "/v1/predictions?$Q" -H 'Authorization: Basic dXNlcjpwYXNz' && status_is 401 || return 1
    # a bad key is refused even where none is needed
    call "not-a-token" GET /v1/health && status_is 401
}
t_403_and_roles() {
    record "$P_TOK" p1 && status_is 403 && body_has '"code":"forbidden"' &&
        body_has "role 'predict'" || return 1
    call "$R_TOK" DELETE "/v1/records?patient_id=p1&clinician_id=c" && status_is 403 || return 1
    call "$R_TOK" GET /v1/audit && status_is 403 || return 1
    call "$P_TOK" GET /v1/audit && status_is 403 || return 1
    # roles include the ones below them
    call "$R_TOK" GET "/v1/predictions?$Q" && status_is 200 || return 1
    call "$A_TOK" GET "/v1/records?patient_id=p1&clinician_id=c" && status_is 200 || return 1
    call "$P_TOK" GET /metrics && status_is 200 || return 1
    grep -q "key=${P_TOK#gpk_}" "$LOG" && return 1 # the log names the id only, not the secret
    grep -q "key=$(echo "$P_TOK" | cut -c5-20)" "$LOG"
}
t_revoke_immediate() {
    call "$X_TOK" GET "/v1/predictions?$Q" && status_is 200 || return 1
    id=$(echo "$X_TOK" | cut -c5-20)
    keys revoke "$id" 2>/dev/null || return 1
    call "$X_TOK" GET "/v1/predictions?$Q" && status_is 401 || return 1
    keys revoke "$id" 2>/dev/null && return 1
    keys list | grep "^$id" | grep -q '20[0-9-]*T[0-9:]*Z  to revoke'
}
t_records_flow() {
    for i in 1 2 3; do record "$R_TOK" "$PATIENT" && status_is 201 || return 1; done
    body_has "\"patient_id\":\"$PATIENT\"" && body_has '"prediction":{"cached":false' &&
        [ "$(header Cache-Control)" = no-store ] || return 1
    record "$R_TOK" other-patient && status_is 201 || return 1
    call "$R_TOK" GET "/v1/records?patient_id=$PATIENT&clinician_id=$CLIN" && status_is 200 &&
        [ "$(grep -o '"id":[0-9]*,"created"' "$T/body" | wc -l)" -eq 3 ] &&
        body_has '"next_after_id":null' || return 1
    call "$R_TOK" GET "/v1/records?patient_id=$PATIENT&clinician_id=$CLIN&limit=2" && status_is 200 || return 1
    next=$(sed -n 's/.*"next_after_id":\([0-9]*\)}.*/\1/p' "$T/body")
    [ -n "$next" ] || return 1
    call "$R_TOK" GET "/v1/records?patient_id=$PATIENT&clinician_id=$CLIN&after_id=$next" &&
        [ "$(grep -o '"id":[0-9]*,"created"' "$T/body" | wc -l)" -eq 1 ] || return 1
    # bad queries
    call "$R_TOK" GET "/v1/records" && status_is 422 && body_has '"field":"patient_id"' || return 1
    call "$R_TOK" GET "/v1/records?patient_id=$PATIENT&clinician_id=$CLIN&sort=x" && status_is 422 || return 1
    # erasure (admin), then nothing is left of that patient; the other stays
    call "$A_TOK" DELETE "/v1/records?patient_id=$PATIENT&clinician_id=$CLIN" && status_is 200 &&
        body_has '"deleted":3' || return 1
    call "$R_TOK" GET "/v1/records?patient_id=$PATIENT&clinician_id=$CLIN" && status_is 200 && body_has '"records":\[\]' || return 1
    [ "$(store_sql records "SELECT count(*) FROM records WHERE patient_id='$PATIENT'")" = 0 ] &&
        [ "$(store_sql records "SELECT count(*) FROM records WHERE patient_id='other-patient'")" = 1 ] &&
        { store_on_pg records || [ "$(sqlite3 "$RDB" 'PRAGMA secure_delete')" -ge 0 ]; }
}
t_audit() {
    call "$A_TOK" GET "/v1/audit?patient_id=$PATIENT&clinician_id=dpo" && status_is 200 || return 1
    rid=$(echo "$R_TOK" | cut -c5-20)
    aid=$(echo "$A_TOK" | cut -c5-20)
    [ "$(grep -o '"action":"record_create"' "$T/body" | wc -l)" -eq 3 ] &&
        body_has "\"key_id\":\"$rid\",\"clinician_id\":\"$CLIN\",\"patient_id\":\"$PATIENT\",\"action\":\"records_list\"" &&
        body_has "\"key_id\":\"$aid\",\"clinician_id\":\"$CLIN\",\"patient_id\":\"$PATIENT\",\"action\":\"records_erase\",\"outcome\":\"ok\",\"record_id\":null,\"count\":3" &&
        body_has '"time":"20[0-9-]*T' || return 1
    # reading the audit log is itself audited; the log is append-only
    call "$A_TOK" GET "/v1/audit?limit=1&clinician_id=dpo" && body_has '"action":"audit_read"' || return 1
    store_sql records 'DELETE FROM audit' 2>/dev/null && return 1
    store_sql records "UPDATE audit SET patient_id='x'" 2>/dev/null && return 1
    [ "$(store_sql records "SELECT count(*) FROM audit WHERE patient_id='$PATIENT'")" -ge 7 ]
}
t_audit_read_names_clinician() {
    # reading the audit log is patient data too: the reader is named
    call "$A_TOK" GET "/v1/audit" && status_is 422 && body_has '"field":"clinician_id"' || return 1
    call "$A_TOK" GET "/v1/audit?clinician_id=bad%20name" && status_is 422 &&
        body_has '"field":"clinician_id"' || return 1
    call "$A_TOK" GET "/v1/audit?clinician_id=dpo-reader&limit=1" && status_is 200 || return 1
    [ "$(store_sql records "SELECT clinician_id || '|' || outcome FROM audit WHERE action='audit_read' ORDER BY id DESC LIMIT 1")" = 'dpo-reader|ok' ]
}
# Refused requests to the records and audit routes are audit rows too
# (outcome denied, the status, who, the patient the query names); run
# after revoke_takes_effect_at_once (X_TOK is revoked).
t_denied_audited() {
    xid=$(echo "$X_TOK" | cut -c5-20)
    pid=$(echo "$P_TOK" | cut -c5-20)
    call "$P_TOK" GET "/v1/records?patient_id=probed-1&clinician_id=$CLIN" && status_is 403 || return 1
    call "" GET "/v1/records?patient_id=probed-2&clinician_id=$CLIN" && status_is 401 || return 1
    call "$X_TOK" DELETE "/v1/records?patient_id=probed-3&clinician_id=$CLIN" && status_is 401 || return 1
    call "not-a-token" GET "/v1/audit?clinician_id=$CLIN" && status_is 401 || return 1
    call "$P_TOK" POST /v1/records -H "$JSON" -d "{\"patient_id\":\"probed-4\",\"clinician_id\":\"c\",$REC}" &&
        status_is 403 || return 1
    call "$A_TOK" GET "/v1/audit?clinician_id=dpo&limit=6" && status_is 200 || return 1
    d='"outcome":"denied","record_id":null,"count":1'
    body_has "\"key_id\":\"$pid\",\"clinician_id\":\"$CLIN\",\"patient_id\":\"probed-1\",\"action\":\"records_list\",$d,\"status\":403" &&
        body_has "\"key_id\":\"anonymous\",\"clinician_id\":\"$CLIN\",\"patient_id\":\"probed-2\",\"action\":\"records_list\",$d,\"status\":401" &&
        body_has "\"key_id\":\"$xid\",\"clinician_id\":\"$CLIN\",\"patient_id\":\"probed-3\",\"action\":\"records_erase\",$d,\"status\":401" &&
        body_has "\"key_id\":\"malformed\",\"clinician_id\":\"$CLIN\",\"patient_id\":null,\"action\":\"audit_read\",$d,\"status\":401" &&
        body_has "\"key_id\":\"$pid\",\"clinician_id\":\"\",\"patient_id\":null,\"action\":\"record_create\",$d,\"status\":403" &&
        body_has '"outcome":"ok","record_id":null,"count":null,"status":null' || { cat "$T/body"; return 1; }
    # never a secret: neither the revoked token's secret half nor the junk token
    xsec=$(secret_of "$X_TOK") || return 1
    ! store_sql records 'SELECT * FROM audit' | grep -qF -e "$xsec" -e "not-a-token"
}
# A refused key is logged by its public id (rotation can be watched), a
# token not of the key format as "malformed"; never by its secret.
t_refused_key_logged_by_id() {
    xid=$(echo "$X_TOK" | cut -c5-20)
    pid=$(echo "$P_TOK" | cut -c5-20)
    # the right id, a wrong secret (the secret half may hold '_': cut, not %_*)
    call "$(echo "$P_TOK" | cut -c1-21)BBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBBB" GET "/v1/predictions?$Q" &&
        status_is 401 || return 1
    grep -q "event=auth_refused reason=revoked_key key=$xid route=/v1/records" "$LOG" &&
        grep -q "event=access method=DELETE path=/v1/records status=401 .* key=$xid\$" "$LOG" &&
        grep -q "event=auth_refused reason=unknown_key key=0000000000000000 route=/v1/predictions" "$LOG" &&
        grep -q "event=auth_refused reason=wrong_secret key=$pid route=/v1/predictions" "$LOG" &&
        grep -q "event=auth_refused reason=malformed key=malformed route=/v1/audit" "$LOG" &&
        grep -q "event=access method=GET path=/v1/health status=401 .* key=malformed\$" "$LOG" ||
        { grep 'auth_refused\|status=401' "$LOG"; return 1; }
    xsec=$(secret_of "$X_TOK") && psec=$(secret_of "$P_TOK") || return 1
    ! grep -q 'status=401 .* key=-$' "$LOG" &&
        ! grep -qF -e "$xsec" -e "$psec" -e "not-a-token" "$LOG"
}
# A flood of refused requests cannot grow the records database without
# bound: at most GP_AUDIT_DENIED_PER_MIN (60) rows a minute, the rest
# counted in one "denied_requests" row (written in the next minute or at
# shutdown). 150 refusals take a few seconds, so they span at most two
# minutes: at most 60 + 60 + the shutdown's summary row, and every refusal
# is counted.
t_denied_flood_bounded() {
    stop_daemon || return 1
    before=$(store_sql records 'SELECT coalesce(max(id), 0) FROM audit')
    start_daemon || return 1
    i=0
    while [ $i -lt 150 ]; do
        call "$P_TOK" GET "/v1/records?patient_id=flood-p&clinician_id=c"
        status_is 403 || return 1
        i=$((i + 1))
    done
    stop_daemon || return 1
    rows=$(store_sql records "SELECT count(*) FROM audit WHERE id > $before AND outcome = 'denied'")
    total=$(store_sql records "SELECT sum(count) FROM audit WHERE id > $before AND outcome = 'denied'")
    summary=$(store_sql records "SELECT count(*) FROM audit WHERE id > $before AND action = 'denied_requests' AND key_id = 'various'")
    echo "denied rows: $rows, refusals counted: $total, summary rows: $summary"
    start_daemon || return 1 # the later checks need it, whatever the counts
    [ "$rows" -le 121 ] && [ "$total" = 150 ] && [ "$summary" -ge 1 ]
}
t_no_patient_data_in_logs_or_errors() {
    # a malformed body holding an identifier: the message gives a position only
    call "$R_TOK" POST /v1/records -H "$JSON" -d "{\"patient_id\":\"$PATIENT\", oops}" &&
        status_is 400 && ! body_has "$PATIENT" || return 1
    call "$R_TOK" POST /v1/records -H "$JSON" -d "{\"patient_id\":\"Smith, John\",\"clinician_id\":\"c\",$REC}" &&
        status_is 422 && ! body_has 'Smith' || return 1
    call "$R_TOK" GET "/v1/records?patient_id=Smith%2C%20John&clinician_id=c" && status_is 422 && ! body_has Smith || return 1
    # reads and erasures name the clinician, for the audit log
    call "$R_TOK" GET "/v1/records?patient_id=$PATIENT" && status_is 422 &&
        body_has '"field":"clinician_id"' || return 1
    call "$R_TOK" POST /v1/records -H "$JSON" -d "{\"patient_id\":\"$PATIENT\",\"clinician_id\":\"$CLIN\",\"leg_length_cm\":500,\"body_mass_kg\":72,\"cadence_steps_per_min\":110}" &&
        status_is 422 && ! body_has "$PATIENT" || return 1
    # a REST-style guess with the identifier in the path: 404, and the
    # access log keeps only the path's first segments (checked below)
    call "$R_TOK" GET "/v1/records/$PATIENT" && status_is 404 || return 1
    # a malformed prediction body carrying a FHIR patient reference: the
    # parser's text (which quotes the body) is not echoed
    call "$P_TOK" POST /v1/predictions -H "$JSON" -d '{"format":"fhir","patient_reference" "Patient/MRN-4711"}' &&
        status_is 400 && ! body_has 'MRN-4711' || return 1
    ! grep -q -- "$PATIENT\|$CLIN\|other-patient\|Smith" "$LOG" &&
        grep -q 'event=access method=POST path=/v1/records status=201' "$LOG"
}
t_anonymous_off() {
    stop_daemon || return 1
    start_daemon --anonymous off || return 1
    http GET "/v1/predictions?$Q" && status_is 401 || return 1
    call "$P_TOK" GET "/v1/predictions?$Q" && status_is 200 || return 1
    http GET /v1/health && status_is 200 && http GET /v1/version && status_is 200 &&
        http GET /v1/openapi.json && status_is 200
}
t_refuse_network_without_keys() {
    mkdir -p "$T/nokeys"
    # an empty records store: on PostgreSQL a database of its own
    if store_on_pg records; then
        shared=$GAITPREDICT_RECORDS_DB
        GAITPREDICT_RECORDS_DB=$(fresh_pg_db) || return 1
        t_refuse_network_without_keys_
        rc=$?
        GAITPREDICT_RECORDS_DB=$shared
        return $rc
    fi
    t_refuse_network_without_keys_
}
t_refuse_network_without_keys_() {
    "$GAITPREDICTD" --bind 0.0.0.0 --port 0 --db "$T/nokeys/cache.sqlite" 2>"$T/err" &&
        return 1
    grep -q 'refusing to listen on 0.0.0.0' "$T/err" &&
        grep -q 'gaitpredictd keys create --role predict' "$T/err" || { cat "$T/err"; return 1; }
    # bad combinations are configuration errors
    "$GAITPREDICTD" --port 0 --db "$T/nokeys/cache.sqlite" --tls-cert "$T/err" 2>/dev/null
    [ $? -eq 2 ] || return 1
    "$GAITPREDICTD" --port 0 --db "$T/nokeys/cache.sqlite" --anonymous maybe 2>/dev/null
    [ $? -eq 2 ]
}
t_network_bind_needs_keys() {
    stop_daemon || return 1
    # keys exist: it starts; a loopback peer gets no anonymous access on a
    # non-loopback bind; the automatic limits are on
    LOG="$T/daemon.net.log"
    "$GAITPREDICTD" --bind 0.0.0.0 --port 0 --db "$DB" --threads 2 2>"$LOG" &
    PID=$!
    i=0
    while [ $i -lt 100 ] && ! grep -q event=listening "$LOG"; do sleep 0.05; i=$((i + 1)); done
    PORT=$(sed -n 's/.*event=listening.* port=\([0-9][0-9]*\).*/\1/p' "$LOG")
    [ -n "$PORT" ] || { cat "$LOG"; return 1; }
    grep -q 'anonymous=off rate_limit_per_s=50 burst=100 max_connections_per_ip=64' "$LOG" &&
        grep -q 'event=insecure_transport' "$LOG" || { cat "$LOG"; return 1; }
    http GET "/v1/predictions?$Q" && status_is 401 || return 1
    call "$P_TOK" GET "/v1/predictions?$Q" && status_is 200 || return 1
    stop_daemon
}
t_tls() {
    openssl req -x509 -newkey rsa:2048 -nodes -keyout "$T/key.pem" -out "$T/cert.pem" -days 2 \
        -subj '/CN=127.0.0.1' -addext 'subjectAltName=IP:127.0.0.1' >/dev/null 2>&1 || return 1
    chmod 600 "$T/key.pem"
    start_daemon --tls-cert "$T/cert.pem" --tls-key "$T/key.pem" || return 1
    grep -q 'event=security tls=on' "$LOG" || return 1
    st=$(curl -s -o "$T/body" -w '%{http_code}' --max-time 10 --cacert "$T/cert.pem" \
        "https://127.0.0.1:$PORT/v1/health")
    [ "$st" = 200 ] && body_has '"status":"ok"' || { echo "https health: $st"; return 1; }
    st=$(curl -s -o "$T/body" -w '%{http_code}' --max-time 10 --cacert "$T/cert.pem" \
        -H "Authorization: Bearer $R_TOK" -H "$JSON" -X POST \
        -d "{\"patient_id\":\"tls-p\",\"clinician_id\":\"c\",$REC}" "https://127.0.0.1:$PORT/v1/records")
    [ "$st" = 201 ] || { echo "https record: $st"; return 1; }
    # a client that does not trust the certificate, or speaks plain HTTP, gets nothing
    curl -s -o /dev/null --max-time 5 "https://127.0.0.1:$PORT/v1/health" && return 1
    st=$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 "http://127.0.0.1:$PORT/v1/health")
    [ "$st" != 200 ] || return 1
    # TLS 1.1 is refused
    curl -s -o /dev/null --max-time 5 --cacert "$T/cert.pem" --tlsv1.1 --tls-max 1.1 \
        "https://127.0.0.1:$PORT/v1/health" && return 1
    stop_daemon
}
# Only forward-secret AEAD suites, as Mozilla's "intermediate" server profile
# (https://wiki.mozilla.org/Security/Server_Side_TLS, version 5.7): TLS 1.3,
# and on TLS 1.2 ECDHE/DHE key exchange with AES-GCM or ChaCha20-Poly1305.
# Static-RSA key exchange (no forward secrecy) and CBC-mode suites
# (Lucky13-class padding oracles) are refused. openssl s_client offers one
# suite at a time; "Cipher is" names what the server chose, or (NONE).
tls_suite() { # $1 = -tls1_2 | -tls1_3, $2 = OpenSSL suite name (TLS 1.2 only)
    if [ "$1" = -tls1_3 ]; then
        set -- "$1" ""
    else
        set -- "$1" "-cipher $2"
    fi
    # shellcheck disable=SC2086
    echo | timeout 10 openssl s_client -connect "127.0.0.1:$PORT" -servername 127.0.0.1 \
        $1 $2 -CAfile "$T/cert.pem" 2>/dev/null |
        sed -n 's/^.*Cipher is \([A-Za-z0-9_-]*\).*$/\1/p' | head -n 1
}
t_tls_suites() {
    [ -f "$T/cert.pem" ] || return 1
    start_daemon --tls-cert "$T/cert.pem" --tls-key "$T/key.pem" || return 1
    for good in ECDHE-RSA-AES128-GCM-SHA256 ECDHE-RSA-AES256-GCM-SHA384 \
        ECDHE-RSA-CHACHA20-POLY1305; do
        got=$(tls_suite -tls1_2 "$good")
        [ "$got" = "$good" ] || { echo "TLS 1.2 $good refused (got '$got')"; return 1; }
    done
    got=$(tls_suite -tls1_3)
    case "$got" in TLS_AES_*|TLS_CHACHA20_*) ;; *) echo "TLS 1.3: '$got'"; return 1 ;; esac
    for bad in AES128-SHA AES256-SHA AES128-GCM-SHA256 AES256-SHA256 ECDHE-RSA-AES128-SHA \
        ECDHE-RSA-AES256-SHA384 ; do
        got=$(tls_suite -tls1_2 "$bad")
        case "$got" in ""|"(NONE)"|0000) ;; *) echo "TLS 1.2 $bad accepted"; return 1 ;; esac
    done
    stop_daemon
}
t_header_cap() {
    start_daemon --max-header-bytes 8192 || return 1
    big=$(head -c 12000 /dev/zero | tr '\0' 'a')
    http GET /v1/health -H "X-Big: $big"
    status_is 431 || return 1
    http GET /v1/health && status_is 200
}
t_rate_limit() {
    stop_daemon || return 1
    # 1 a second, bursts of 3: of 12 calls in a row at most 3 + 1 per
    # second they took are answered, the rest refused. The bound comes from
    # the measured time (it spans the daemon's first and last take): a
    # loaded machine makes each call slower and earns the client more
    # tokens, which a fixed "at least 5 refused" counted as a failure. A
    # limiter that does not limit still fails unless the 12 calls took 9 s.
    start_daemon --rate-limit-per-s 1 --rate-limit-burst 3 || return 1
    n429=0
    n200=0
    i=0
    t0=$(date +%s%N)
    while [ $i -lt 12 ]; do
        call "$P_TOK" GET "/v1/predictions?$Q"
        case $STATUS in
        429) n429=$((n429 + 1)); ra=$(header Retry-After); body_has '"code":"rate_limited"' || return 1 ;;
        200) n200=$((n200 + 1)) ;;
        esac
        i=$((i + 1))
    done
    t1=$(date +%s%N)
    allowed=$((3 + (t1 - t0) / 1000000000))
    [ "$n200" -ge 3 ] && [ "$n200" -le "$allowed" ] && [ $((n200 + n429)) -eq 12 ] &&
        { [ "$n429" -eq 0 ] || [ "${ra:-0}" -ge 1 ]; } ||
        { echo "200: $n200 (at most $allowed in $(((t1 - t0) / 1000000)) ms) 429: $n429 Retry-After: ${ra:-}"; return 1; }
    # another client (key) has its own bucket; health is never limited
    call "$R_TOK" GET "/v1/predictions?$Q" && status_is 200 || return 1
    i=0
    while [ $i -lt 10 ]; do http GET /v1/health; status_is 200 || return 1; i=$((i + 1)); done
    sleep 1.3
    call "$P_TOK" GET "/v1/predictions?$Q" && status_is 200 || return 1
    http GET /metrics -H "Authorization: Bearer $A_TOK"
    body_has 'status="429"'
}
t_slow_clients_per_ip() {
    stop_daemon || return 1
    start_daemon --max-connections-per-ip 16 --connection-timeout-s 30 || return 1
    python3 "$here/slow_clients.py" "$PORT" --idle 150 --trickle 40 --source 127.0.0.2 \
        --seconds 3 --normal 20 --max-latency 1.0 >"$T/slow.out" || { cat "$T/slow.out"; return 1; }
    cat "$T/slow.out"
    # all but the 16 allowed from 127.0.0.2 were closed at once
    closed=$(sed -n 's/.*idle_closed_by_server=\([0-9]*\).*/\1/p' "$T/slow.out")
    [ "$closed" -ge 134 ]
}
t_slow_clients_timeout() {
    stop_daemon || return 1
    start_daemon --connection-timeout-s 2 || return 1
    # no per-address limit: 300 idle + 40 trickling connections, normal
    # requests still answered at once, idle ones closed after the timeout
    python3 "$here/slow_clients.py" "$PORT" --idle 300 --trickle 40 --source 127.0.0.3 \
        --seconds 2 --normal 20 --max-latency 1.0 --expect-timeout 4.5 >"$T/slow.out" ||
        { cat "$T/slow.out"; return 1; }
    cat "$T/slow.out"
    http GET /v1/health && status_is 200
}

for c in curl sqlite3 openssl python3; do
    command -v $c >/dev/null || { echo "needs $c (deploy/install-deps)"; FAILED=1; finish; }
done

check start start_daemon
check anonymous_prediction_on_loopback t_anonymous_loopback
check records_store_named_without_secrets t_records_store_named
check keys_create_list_hash_only t_keys_cli
check status_401_missing_or_bad_key t_401
check status_403_role_too_low_roles_nest t_403_and_roles
check revoke_takes_effect_at_once t_revoke_immediate
check records_store_list_page_erase t_records_flow
check audit_log_who_when_patient_what t_audit
check audit_read_names_the_clinician t_audit_read_names_clinician
check denied_record_and_audit_requests_audited t_denied_audited
check refused_key_logged_by_id_not_secret t_refused_key_logged_by_id
check no_patient_data_in_logs_or_errors t_no_patient_data_in_logs_or_errors
check denied_audit_flood_bounded t_denied_flood_bounded
check anonymous_off t_anonymous_off
check refuse_network_bind_without_keys t_refuse_network_without_keys
check network_bind_with_keys_no_anonymous t_network_bind_needs_keys
check tls_self_signed_curl_cacert t_tls
check tls_only_forward_secret_aead_suites t_tls_suites
check header_cap_431 t_header_cap
check rate_limit_429_retry_after t_rate_limit
check slow_clients_per_address_limit t_slow_clients_per_ip
check slow_clients_idle_timeout t_slow_clients_timeout
check graceful_stop stop_daemon
finish
