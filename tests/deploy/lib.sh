# shellcheck shell=bash
# Helpers shared by tests/deploy/*.sh and tests/bench/http/bench_http.sh:
# packages, free loopback ports, daemons and nginx as plain processes in a
# temporary directory, and cmocka-style summary lines.
#
# Everything here listens on and talks to 127.0.0.1 only.

GP_ROOT=${GP_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
GAITPREDICTD=${GAITPREDICTD:-$GP_ROOT/build/bin/gaitpredictd}

# ---- cmocka-style results --------------------------------------------------
GP_PASSED=0
GP_FAILED=0
GP_SKIPPED=0
GP_FAILED_NAMES=()

gp_pass() { GP_PASSED=$((GP_PASSED + 1)); printf '[       OK ] %s\n' "$1"; }
gp_fail() {
    GP_FAILED=$((GP_FAILED + 1)); GP_FAILED_NAMES+=("$1")
    printf '[  FAILED  ] %s\n' "$1"
    [ $# -gt 1 ] && printf '             %s\n' "${@:2}"
    return 0
}
gp_skip() { GP_SKIPPED=$((GP_SKIPPED + 1)); printf '[  SKIPPED ] %s: %s\n' "$1" "$2"; }
gp_run() { printf '[ RUN      ] %s\n' "$1"; }

# gp_check NAME COMMAND...: run COMMAND, pass if it exits 0.
gp_check() {
    local name=$1; shift
    gp_run "$name"
    local out
    if out=$("$@" 2>&1); then
        gp_pass "$name"
    else
        gp_fail "$name" "$(printf '%s' "$out" | tail -n 20)"
    fi
}

# Print the summary exactly as cmocka does; return non-zero on failure.
gp_summary() {
    local total=$((GP_PASSED + GP_FAILED))
    printf '[==========] %d test(s) run.\n' "$total"
    printf '[  PASSED  ] %d test(s).\n' "$GP_PASSED"
    if [ "$GP_SKIPPED" -gt 0 ]; then
        printf '[  SKIPPED ] %d test(s).\n' "$GP_SKIPPED"
    fi
    if [ "$GP_FAILED" -gt 0 ]; then
        printf '[  FAILED  ] %d test(s), listed below:\n' "$GP_FAILED"
        local n
        for n in "${GP_FAILED_NAMES[@]}"; do printf '[  FAILED  ] %s\n' "$n"; done
        return 1
    fi
    return 0
}

# ---- packages ----------------------------------------------------------------
# gp_need_cmds CMD:PACKAGE ...: install the Debian packages of missing
# commands (CI runs as root on a fresh Debian 12). Returns 1 if any is still
# missing afterwards.
gp_need_cmds() {
    local missing_pkgs=() pair cmd pkg
    for pair in "$@"; do
        cmd=${pair%%:*}; pkg=${pair#*:}
        command -v "$cmd" >/dev/null 2>&1 || [ -x "/usr/sbin/$cmd" ] || missing_pkgs+=("$pkg")
    done
    [ ${#missing_pkgs[@]} -eq 0 ] && return 0
    if [ "$(id -u)" -ne 0 ] && ! command -v sudo >/dev/null 2>&1; then
        echo "lib.sh: missing ${missing_pkgs[*]} and not root: apt-get install ${missing_pkgs[*]}" >&2
        return 1
    fi
    local SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
    echo "lib.sh: installing Debian packages: ${missing_pkgs[*]}" >&2
    # policy-rc.d 101: the packages must not start system services (nginx).
    local prc=/usr/sbin/policy-rc.d made_prc=0
    if [ ! -e "$prc" ]; then
        printf '#!/bin/sh\nexit 101\n' | $SUDO tee "$prc" >/dev/null && $SUDO chmod 0755 "$prc" && made_prc=1
    fi
    $SUDO apt-get update -qq >/dev/null 2>&1 || true
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
        "${missing_pkgs[@]}" >/dev/null 2>&1
    local rc=$?
    [ "$made_prc" -eq 1 ] && $SUDO rm -f "$prc"
    for pair in "$@"; do
        cmd=${pair%%:*}
        command -v "$cmd" >/dev/null 2>&1 || [ -x "/usr/sbin/$cmd" ] || return 1
    done
    return $rc
}

gp_nginx_bin() { command -v nginx 2>/dev/null || echo /usr/sbin/nginx; }

# ---- ports and waiting -----------------------------------------------------
# A TCP port on 127.0.0.1 nobody listens on (bind-and-release: there is a
# tiny race, harmless for tests). The daemons take --port 0 instead.
gp_free_port() {
    if command -v python3 >/dev/null 2>&1; then
        python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
        return
    fi
    local p
    while :; do
        p=$((20000 + RANDOM % 40000))
        (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null || { echo "$p"; return; }
    done
}

# gp_wait_http URL [SECONDS] [CURL-ARGS...]: wait until URL answers 200.
gp_wait_http() {
    local url=$1 secs=${2:-10}; shift 2 || shift $#
    local i
    for ((i = 0; i < secs * 20; i++)); do
        [ "$(curl -s -o /dev/null -w '%{http_code}' --max-time 1 "$@" "$url")" = 200 ] && return 0
        sleep 0.05
    done
    return 1
}

# ---- daemons -------------------------------------------------------------------
# gp_start_daemon DIR NAME [FLAGS...]: start gaitpredictd on 127.0.0.1 and
# DIR/NAME.sqlite; stderr (the access log) in DIR/NAME.log. The port is 0
# (the daemon picks a free one and logs it at level info) unless
# GP_DAEMON_WANT_PORT is set (needed below --log-level info, which does not
# log the port). Sets GP_DAEMON_PID and GP_DAEMON_PORT; returns 1 if it did
# not come up.
gp_start_daemon() {
    local dir=$1 name=$2; shift 2
    "$GAITPREDICTD" --bind 127.0.0.1 --port "${GP_DAEMON_WANT_PORT:-0}" \
        --db "$dir/$name.sqlite" "$@" 2>"$dir/$name.log" &
    GP_DAEMON_PID=$!
    echo "$GP_DAEMON_PID" >"$dir/$name.pid"
    GP_DAEMON_PORT=${GP_DAEMON_WANT_PORT:-}
    local i
    for ((i = 0; i < 200; i++)); do
        [ -n "$GP_DAEMON_PORT" ] && break
        GP_DAEMON_PORT=$(sed -n 's/.*event=listening .*port=\([0-9][0-9]*\).*/\1/p' "$dir/$name.log" | head -n 1)
        [ -n "$GP_DAEMON_PORT" ] && break
        kill -0 "$GP_DAEMON_PID" 2>/dev/null || break
        sleep 0.05
    done
    if [ -z "$GP_DAEMON_PORT" ] || ! gp_wait_http "http://127.0.0.1:$GP_DAEMON_PORT/v1/health" 10; then
        echo "lib.sh: $name did not start:" >&2; cat "$dir/$name.log" >&2
        gp_stop_pid "$GP_DAEMON_PID" 5
        return 1
    fi
}

# gp_stop_pid PID [SECONDS]: SIGTERM, wait, SIGKILL if still there.
gp_stop_pid() {
    local pid=$1 secs=${2:-10} i
    [ -n "$pid" ] || return 0
    kill -TERM "$pid" 2>/dev/null || return 0
    for ((i = 0; i < secs * 20; i++)); do
        kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null; return 0; }
        sleep 0.05
    done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    return 1
}

# ---- nginx -----------------------------------------------------------------------
# gp_render_nginx_conf OUT CERT KEY HTTPS_PORT HTTP_PORT UPSTREAM_PORT...:
# deploy/nginx/gaitpredict.conf with its placeholders replaced, listening
# on 127.0.0.1 only (the [::] listeners are dropped).
gp_render_nginx_conf() {
    local out=$1 cert=$2 key=$3 https=$4 http=$5; shift 5
    local servers="" p
    for p in "$@"; do
        servers="$servers    server 127.0.0.1:$p max_fails=3 fail_timeout=10s;\\n"
    done
    sed -e "s#/etc/gaitpredict/tls/fullchain.pem#$cert#" \
        -e "s#/etc/gaitpredict/tls/privkey.pem#$key#" \
        -e "s/gaitpredict.example.org/gaitpredict.test/" \
        -e '/listen \[::\]:/d' \
        -e "s/listen 443 /listen 127.0.0.1:$https /" \
        -e "s/listen 80;/listen 127.0.0.1:$http;/" \
        -e '/server 127\.0\.0\.1:8082 /d' \
        -e "s/^    server 127\\.0\\.0\\.1:8081 .*\$/$servers/" \
        "$GP_ROOT/deploy/nginx/gaitpredict.conf" >"$out"
}

# gp_nginx_main_conf PREFIX EXTRA...: PREFIX/nginx.conf, a minimal main
# configuration that runs nginx as a plain process: pid, logs and temp
# files in PREFIX, one worker, and each EXTRA file included in http{}.
gp_nginx_main_conf() {
    local prefix=$1; shift
    mkdir -p "$prefix/logs" "$prefix/tmp"
    chmod 0755 "$prefix" "$prefix/logs" "$prefix/tmp"
    {
        echo "worker_processes ${GP_NGINX_WORKERS:-1};"
        echo "pid $prefix/nginx.pid;"
        echo "error_log $prefix/logs/error.log warn;"
        # As root, workers switch to an unprivileged user; the temp dirs
        # are world-writable for them (the test's files only).
        [ "$(id -u)" -eq 0 ] && echo "user nobody nogroup;"
        echo "events { worker_connections 1024; }"
        echo "http {"
        echo "    include /etc/nginx/mime.types;"
        echo "    default_type application/octet-stream;"
        echo "    access_log $prefix/logs/access.log;"
        echo "    client_body_temp_path $prefix/tmp/body;"
        echo "    proxy_temp_path $prefix/tmp/proxy;"
        echo "    fastcgi_temp_path $prefix/tmp/fastcgi;"
        echo "    uwsgi_temp_path $prefix/tmp/uwsgi;"
        echo "    scgi_temp_path $prefix/tmp/scgi;"
        echo "    sendfile on;"
        echo "    tcp_nopush on;"
        local f
        for f in "$@"; do echo "    include $f;"; done
        echo "}"
    } >"$prefix/nginx.conf"
    chmod 0777 "$prefix/tmp"
}

# gp_start_nginx PREFIX: start nginx in the foreground of a background job.
gp_start_nginx() {
    local prefix=$1 ng
    ng=$(gp_nginx_bin)
    "$ng" -p "$prefix" -c "$prefix/nginx.conf" -e "$prefix/logs/error.log" \
        -g 'daemon off;' 2>>"$prefix/logs/stderr.log" &
    GP_NGINX_PID=$!
    echo "$GP_NGINX_PID" >"$prefix/nginx.job.pid"
}

# gp_selfsigned DIR NAME: DIR/cert.pem and DIR/key.pem for NAME (and
# 127.0.0.1), valid one day.
gp_selfsigned() {
    local dir=$1 name=$2
    openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj "/CN=$name" \
        -addext "subjectAltName=DNS:$name,IP:127.0.0.1" \
        -keyout "$dir/key.pem" -out "$dir/cert.pem" >/dev/null 2>&1
    chmod 0600 "$dir/key.pem"
}

# gp_metric PORT NAME [LABELS]: a metric's value from a daemon's /metrics,
# summed over the label sets that contain the text LABELS; 0 if absent.
gp_metric() {
    curl -s --max-time 2 "http://127.0.0.1:$1/metrics" |
        awk -v n="$2" -v l="${3:-}" '
            ($1 == n || index($1, n "{") == 1) && index($1, l) > 0 { s += $2 }
            END { printf "%d\n", s }'
}
