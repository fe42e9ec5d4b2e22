#!/usr/bin/env bash
# Static and semi-static checks of deploy/: what can be checked on a machine
# with no systemd running as PID 1, no container engine and no cluster.
#
#   systemd  systemd-analyze verify of both units in a temporary --root (with
#            a negative control, so a verify that checks nothing fails);
#            the two units' hardening identical; the offline exposure score
#            (systemd-analyze security --offline); every system call and
#            address family the real daemon uses in a short run under strace
#            (as an unprivileged user, as under DynamicUser=) is allowed by
#            the units' SystemCallFilter= / RestrictAddressFamilies=, and no
#            mapping is writable and executable (MemoryDenyWriteExecute=).
#   nginx    nginx -t of deploy/nginx/gaitpredict.conf as shipped, with only
#            the certificate paths pointed at a fresh self-signed pair; the
#            body limit equals the daemon's --max-body-bytes default.
#   container every COPY source exists; the build stage's `make` command run
#            on exactly the copied files builds a daemon that starts; the
#            runtime stage installs the packages of every library the daemon
#            links; non-root USER, EXPOSE 8080, HEALTHCHECK on /v1/health,
#            bind 0.0.0.0.
#   k8s      yamllint; tests/deploy/check_k8s.py (structure, probes,
#            security context, volumes); `kubectl kustomize` when kubectl
#            is installed.
# A check whose tool cannot run here is printed as SKIPPED with the reason,
# never as passed. Loopback only. cmocka-style summary; non-zero on failure.
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tests/deploy/lib.sh
. "$HERE/lib.sh"
cd "$GP_ROOT" || exit 1

T=$(mktemp -d "${TMPDIR:-/tmp}/gp-deploy-configs.XXXXXX")
chmod 0755 "$T"
DPID="" DCHILD=""
cleanup() {
    [ -n "$DCHILD" ] && kill -TERM "$DCHILD" 2>/dev/null
    [ -n "$DPID" ] && gp_stop_pid "$DPID" 5
    rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

echo "[==========] deploy/ configuration checks (work dir $T)"
gp_need_cmds systemd-analyze:systemd nginx:nginx openssl:openssl curl:curl \
    yamllint:yamllint objdump:binutils >/dev/null ||
    echo "note: some tools could not be installed; their checks are skipped"
/usr/bin/python3 -c 'import yaml' 2>/dev/null || gp_need_cmds __none__:python3-yaml >/dev/null 2>&1
PY=python3
/usr/bin/python3 -c 'import yaml' 2>/dev/null && PY=/usr/bin/python3

UNIT=deploy/systemd/gaitpredictd.service
TUNIT=deploy/systemd/gaitpredictd@.service

# =========================================================================
# systemd
# =========================================================================
# An offline root: the host's system units (for sysinit.target & co.), the
# daemon at the path ExecStart names, and our units.
SDROOT=$T/sdroot
mkdir -p "$SDROOT/etc/systemd/system" "$SDROOT/usr/local/bin" "$SDROOT/usr/lib/systemd"
[ -d /usr/lib/systemd/system ] && cp -r /usr/lib/systemd/system "$SDROOT/usr/lib/systemd/"
[ -d /lib/systemd/system ] && [ ! -d "$SDROOT/usr/lib/systemd/system" ] &&
    cp -r /lib/systemd/system "$SDROOT/usr/lib/systemd/"
if [ -x "$GAITPREDICTD" ]; then cp "$GAITPREDICTD" "$SDROOT/usr/local/bin/gaitpredictd"
else printf '#!/bin/sh\nexit 0\n' >"$SDROOT/usr/local/bin/gaitpredictd"; fi
chmod 0755 "$SDROOT/usr/local/bin/gaitpredictd"
cp "$UNIT" "$TUNIT" "$SDROOT/etc/systemd/system/"
printf '[Unit]\nDescription=control\n[Service]\nExecStart=/usr/local/bin/gaitpredictd\n' \
    >"$SDROOT/etc/systemd/system/gp-control-good.service"
sed -e 's/^ProtectSystem=strict/ProtectSystem=sometimes/' -e 's/^NoNewPrivileges=yes/NoNewPrivilege=yes/' \
    "$UNIT" >"$SDROOT/etc/systemd/system/gp-control-bad.service"

# verify UNIT: exit 0 and not a word of output (warnings count as errors).
sd_verify() {
    local out rc
    out=$(systemd-analyze verify --root="$SDROOT" "$1" 2>&1); rc=$?
    printf '%s' "$out"
    [ $rc -eq 0 ] && [ -z "$out" ]
}

SD_OK=0
if ! command -v systemd-analyze >/dev/null 2>&1; then
    gp_skip "systemd-analyze verify" "systemd-analyze not installed (Debian package systemd)"
elif ! ctl=$(sd_verify gp-control-good.service); then
    gp_skip "systemd-analyze verify" "systemd-analyze cannot verify even a trivial unit in this container: ${ctl:0:200}"
else
    SD_OK=1
    gp_run "systemd-analyze verify catches errors (negative control)"
    if bad=$(sd_verify gp-control-bad.service); then
        gp_fail "systemd-analyze verify catches errors (negative control)" "a broken unit verified clean"
    else
        gp_pass "systemd-analyze verify catches errors (negative control: $(printf '%s' "$bad" | grep -c .) complaints)"
    fi
    gp_check "systemd-analyze verify deploy/systemd/gaitpredictd.service" sd_verify gaitpredictd.service
    gp_check "systemd-analyze verify deploy/systemd/gaitpredictd@.service (as gaitpredictd@8081)" \
        sd_verify gaitpredictd@8081.service
fi

hardening() {
    grep -E '^(DynamicUser|User|Group|UMask|Protect|Private|Restrict|SystemCall|Capability|Ambient|NoNew|Memory|Lock|Kill|Timeout|Device|Remove|IPAddress|Limit|Tasks|Restart|Type)' "$1"
}
gp_run "gaitpredictd.service and gaitpredictd@.service have the same hardening"
if d=$(diff <(hardening "$UNIT") <(hardening "$TUNIT")); then
    gp_pass "gaitpredictd.service and gaitpredictd@.service have the same hardening ($(hardening "$UNIT" | wc -l) directives)"
else
    gp_fail "gaitpredictd.service and gaitpredictd@.service have the same hardening" "$d"
fi

gp_run "required hardening directives present"
missing=""
for want in 'DynamicUser=yes' 'StateDirectory=gaitpredict' 'WorkingDirectory=%S/gaitpredict' \
    'ProtectSystem=strict' 'ProtectHome=yes' 'PrivateTmp=yes' 'NoNewPrivileges=yes' \
    'PrivateDevices=yes' 'RestrictAddressFamilies=AF_INET AF_INET6 AF_UNIX' \
    'SystemCallFilter=@system-service' 'CapabilityBoundingSet=' 'MemoryDenyWriteExecute=yes' \
    'LockPersonality=yes' 'RestrictNamespaces=yes' 'KillSignal=SIGTERM' 'TimeoutStopSec=30s'; do
    grep -qxF "$want" "$UNIT" || missing="$missing [$want]"
done
if [ -z "$missing" ]; then gp_pass "required hardening directives present"
else gp_fail "required hardening directives present" "missing:$missing"; fi

if [ $SD_OK = 1 ]; then
    gp_run "systemd-analyze security --offline: exposure <= 2.0"
    sec=$(systemd-analyze security --offline=yes --root="$SDROOT" --threshold=20 gaitpredictd.service 2>&1); rc=$?
    score=$(printf '%s\n' "$sec" | sed -n 's/.*Overall exposure level for gaitpredictd.service: \([0-9.]*\).*/\1/p')
    if [ -z "$score" ]; then
        gp_skip "systemd-analyze security --offline" "no score printed: $(printf '%s' "$sec" | tail -n 1)"
    elif [ $rc -eq 0 ]; then
        gp_pass "systemd-analyze security --offline: exposure $score (<= 2.0; 0 = locked down, 10 = none)"
    else
        gp_fail "systemd-analyze security --offline: exposure <= 2.0" "exposure $score"
    fi
fi

# ---- the real daemon under strace vs. the unit's filters ----------------------
# Expand a systemd syscall group recursively into system call names.
expand_group() {
    systemd-analyze syscall-filter "$1" 2>/dev/null | awk 'NR > 1 && $1 !~ /^#/ && NF { print $1 }' |
        while read -r s; do
            case $s in @*) expand_group "$s" ;; *) echo "$s" ;; esac
        done
}
if ! command -v strace >/dev/null 2>&1; then
    gp_skip "daemon system calls within SystemCallFilter=" "strace not installed (Debian package strace)"
elif [ $SD_OK = 0 ] || [ ! -x "$GAITPREDICTD" ]; then
    gp_skip "daemon system calls within SystemCallFilter=" "needs systemd-analyze and a built daemon"
elif ! strace -f -qq -o /dev/null true 2>/dev/null; then
    gp_skip "daemon system calls within SystemCallFilter=" "strace cannot trace here (no ptrace)"
else
    mkdir -p "$T/strace" && chmod 0777 "$T/strace"
    AS=()
    # As root, run as nobody like DynamicUser= (SQLite chowns files as root).
    [ "$(id -u)" -eq 0 ] && command -v setpriv >/dev/null &&
        AS=(setpriv --reuid=65534 --regid=65534 --clear-groups)
    strace -f -qq -o "$T/strace/trace" "${AS[@]}" "$GAITPREDICTD" --bind 127.0.0.1 --port 0 \
        --db "$T/strace/cache.sqlite" --threads 2 2>"$T/strace/log" &
    DPID=$!   # strace's; the daemon is its child (SIGTERM to strace only detaches)
    port=""
    for ((i = 0; i < 100; i++)); do
        [ -z "$DCHILD" ] && DCHILD=$(ps -o pid= --ppid "$DPID" 2>/dev/null | head -n 1 | tr -d ' ')
        port=$(sed -n 's/.*event=listening .*port=\([0-9][0-9]*\).*/\1/p' "$T/strace/log" | head -n 1)
        [ -n "$port" ] && break; sleep 0.05
    done
    if [ -n "$port" ] && gp_wait_http "http://127.0.0.1:$port/v1/health" 10; then
        q='leg_length_m=0.89&body_mass_kg=74.3&cadence_steps_per_min=112'
        for u in /v1/health /v1/version /v1/openapi.json /metrics "/v1/predictions?$q" \
                 "/v1/predictions?$q" /nope; do
            curl -s -o /dev/null --max-time 5 "http://127.0.0.1:$port$u"
        done
        curl -s -o /dev/null --max-time 5 -H 'Content-Type: application/json' \
            --data '{"leg_length_m":0.9,"body_mass_kg":71,"cadence_steps_per_min":110}' \
            "http://127.0.0.1:$port/v1/predictions"
        curl -s -o /dev/null --max-time 5 -H 'Accept: text/csv' "http://127.0.0.1:$port/v1/predictions?$q"
    fi
    [ -z "$DCHILD" ] && DCHILD=$(ps -o pid= --ppid "$DPID" 2>/dev/null | head -n 1 | tr -d ' ')
    [ -n "$DCHILD" ] && kill -TERM "$DCHILD" 2>/dev/null
    for ((i = 0; i < 200; i++)); do kill -0 "$DPID" 2>/dev/null || break; sleep 0.05; done
    gp_stop_pid "$DPID" 5; DPID="" DCHILD=""
    # System calls made after execve of the daemon (setpriv's own are before).
    awk -v d="$(basename "$GAITPREDICTD")" '
        !seen && index($0, "execve(") && index($0, d) { seen = 1; next }
        seen {
            l = $0; sub(/^[0-9]+ +/, "", l)
            if (match(l, /^[a-z0-9_]+\(/)) print substr(l, 1, RLENGTH - 1)
            else if (match(l, /^<\.\.\. [a-z0-9_]+ resumed/)) { split(l, a, " "); print a[2] }
        }' "$T/strace/trace" | sort -u >"$T/strace/used"
    { expand_group @system-service; } | sort -u >"$T/strace/allow"
    { expand_group @privileged; expand_group @resources; } | sort -u >"$T/strace/deny"
    comm -23 "$T/strace/allow" "$T/strace/deny" >"$T/strace/allowed"
    bad=$(comm -23 "$T/strace/used" "$T/strace/allowed" | tr '\n' ' ')
    n=$(wc -l <"$T/strace/used")
    gp_run "daemon system calls within SystemCallFilter=@system-service ~@privileged @resources"
    if [ -z "$port" ] || [ "$n" -lt 20 ]; then
        gp_fail "daemon system calls within SystemCallFilter=" "the traced daemon did not run: $(tail -3 "$T/strace/log")"
    elif [ -z "$bad" ]; then
        gp_pass "daemon system calls within SystemCallFilter=@system-service ~@privileged @resources ($n distinct calls, all allowed)"
    else
        gp_fail "daemon system calls within SystemCallFilter=" "not allowed: $bad"
    fi
    gp_run "daemon sockets within RestrictAddressFamilies=AF_INET AF_INET6 AF_UNIX"
    fams=$(grep -o 'socket(AF_[A-Z0-9]*' "$T/strace/trace" | sed 's/socket(//' | sort -u | tr '\n' ' ')
    badf=$(printf '%s' "$fams" | tr ' ' '\n' | grep -v -E '^(AF_INET|AF_INET6|AF_UNIX|)$' | tr '\n' ' ')
    if [ -z "$badf" ]; then gp_pass "daemon sockets within RestrictAddressFamilies= (used: ${fams:-none})"
    else gp_fail "daemon sockets within RestrictAddressFamilies=" "also used: $badf"; fi
    gp_run "no writable+executable mapping (MemoryDenyWriteExecute=)"
    wx=$(grep -E '(mmap|mprotect)\(.*PROT_WRITE\|PROT_EXEC|(mmap|mprotect)\(.*PROT_EXEC\|PROT_WRITE' "$T/strace/trace" | head -n 3)
    if [ -z "$wx" ]; then gp_pass "no writable+executable mapping (MemoryDenyWriteExecute=)"
    else gp_fail "no writable+executable mapping (MemoryDenyWriteExecute=)" "$wx"; fi
fi

# =========================================================================
# nginx
# =========================================================================
if ! command -v nginx >/dev/null 2>&1 && [ ! -x /usr/sbin/nginx ]; then
    gp_skip "nginx -t" "nginx not installed (Debian package nginx)"
else
    mkdir -p "$T/ng/tls"
    gp_selfsigned "$T/ng/tls" gaitpredict.example.org
    sed -e "s#/etc/gaitpredict/tls/fullchain.pem#$T/ng/tls/cert.pem#" \
        -e "s#/etc/gaitpredict/tls/privkey.pem#$T/ng/tls/key.pem#" \
        deploy/nginx/gaitpredict.conf >"$T/ng/gaitpredict.conf"
    gp_nginx_main_conf "$T/ng" "$T/ng/gaitpredict.conf"
    gp_check "nginx -t deploy/nginx/gaitpredict.conf (as shipped but for the certificate paths)" \
        "$(gp_nginx_bin)" -t -q -p "$T/ng" -c "$T/ng/nginx.conf" -e "$T/ng/error.log"
fi

gp_run "nginx client_max_body_size equals the daemon's --max-body-bytes"
ng_body=$(sed -n 's/^ *client_max_body_size \([0-9]*\)k;.*/\1/p' deploy/nginx/gaitpredict.conf)
ng_body=$(( ${ng_body:-0} * 1024 ))
d_body=""
[ -x "$GAITPREDICTD" ] && d_body=$("$GAITPREDICTD" --help | awk '/--max-body-bytes/ { getline; if (match($0, /default [0-9]+/)) print substr($0, RSTART + 8, RLENGTH - 8) }')
u_body=$(sed -n 's/^Environment=GAITPREDICT_MAX_BODY_BYTES=//p' "$UNIT")
c_body=$(sed -n 's/^ *GAITPREDICT_MAX_BODY_BYTES=\([0-9]*\).*/\1/p' deploy/container/Containerfile)
if [ "$ng_body" = "${d_body:-$u_body}" ] && [ "$ng_body" = "$u_body" ] && [ "$ng_body" = "$c_body" ] &&
   grep -q "larger than $ng_body bytes" deploy/nginx/gaitpredict.conf; then
    gp_pass "nginx client_max_body_size equals the daemon's --max-body-bytes ($ng_body: daemon ${d_body:-not built}, unit, image)"
else
    gp_fail "nginx client_max_body_size equals the daemon's --max-body-bytes" \
        "nginx $ng_body, daemon default ${d_body:-?}, unit $u_body, image $c_body"
fi

# =========================================================================
# container
# =========================================================================
CF=deploy/container/Containerfile
# The build stage: from its FROM to the next FROM.
build_stage() { awk '/^FROM /{n++} n == 1' "$CF"; }
runtime_stage() { awk '/^FROM /{n++} n == 2' "$CF"; }
# The packages an apt-get install line (with continuations) names.
apt_pkgs() {
    sed -e ':a' -e '/\\$/N; s/\\\n//; ta' | grep 'apt-get install' |
        sed -e 's/.*apt-get install//' -e 's/&&.*//' | tr ' ' '\n' | grep -E '^[a-z0-9][a-z0-9.+-]+$'
}

gp_run "Containerfile: every COPY source exists"
bad=""
while read -r src; do
    [ -e "$src" ] || bad="$bad $src"
done < <(grep -E '^COPY ' "$CF" | grep -v -- '--from=' | awk '{ for (i = 2; i < NF; i++) print $i }')
if [ -z "$bad" ]; then gp_pass "Containerfile: every COPY source exists ($(grep -cE '^COPY ' "$CF") COPY lines)"
else gp_fail "Containerfile: every COPY source exists" "missing:$bad"; fi

gp_run "Containerfile: Debian 12 slim, non-root USER, EXPOSE 8080, HEALTHCHECK /v1/health, bind 0.0.0.0"
why=""
[ "$(grep -cE '^FROM debian:12-slim( |$)' "$CF")" -eq 2 ] || why="$why [both stages FROM debian:12-slim]"
u=$(sed -n 's/^USER \([^: ]*\).*/\1/p' "$CF" | tail -n 1)
case $u in ''|0|root) why="$why [USER non-root]" ;; esac
grep -qE '^EXPOSE 8080$' "$CF" || why="$why [EXPOSE 8080]"
grep -A1 '^HEALTHCHECK' "$CF" | grep -q '/v1/health' || why="$why [HEALTHCHECK /v1/health]"
grep -qE 'GAITPREDICT_BIND=0\.0\.0\.0' "$CF" || why="$why [bind 0.0.0.0]"
grep -qi 'api key' "$CF" || why="$why [comment on a future API key]"
if [ -z "$why" ]; then gp_pass "Containerfile: Debian 12 slim, non-root USER ($u), EXPOSE 8080, HEALTHCHECK /v1/health, bind 0.0.0.0"
else gp_fail "Containerfile: Debian 12 slim, non-root USER, EXPOSE 8080, HEALTHCHECK /v1/health, bind 0.0.0.0" "wrong:$why"; fi

gp_run "Containerfile: build stage installs the -dev packages of deploy/debian-packages.txt"
want=$(grep -E '^lib.*-dev$' deploy/debian-packages.txt | grep -v cmocka | sort)
have=$(build_stage | apt_pkgs | sort)
miss=$(comm -23 <(printf '%s\n' "$want") <(printf '%s\n' "$have") | tr '\n' ' ')
if [ -z "$miss" ]; then gp_pass "Containerfile: build stage installs the -dev packages of deploy/debian-packages.txt"
else gp_fail "Containerfile: build stage installs the -dev packages of deploy/debian-packages.txt" "missing: $miss"; fi

if [ ! -x "$GAITPREDICTD" ] || ! command -v objdump >/dev/null 2>&1; then
    gp_skip "Containerfile: runtime packages provide every linked library" "needs a built daemon and objdump"
else
    gp_run "Containerfile: runtime packages provide every linked library"
    rt=$(runtime_stage | apt_pkgs | sort)
    miss=""
    for lib in $(objdump -p "$GAITPREDICTD" | awk '$1 == "NEEDED" { print $2 }'); do
        path=$(ldconfig -p | awk -v l="$lib" '$1 == l { print $NF; exit }')
        pkg=$(dpkg -S "$(readlink -f "$path")" 2>/dev/null | head -n 1 | cut -d: -f1)
        [ -z "$pkg" ] && pkg=$(dpkg -S "$path" 2>/dev/null | head -n 1 | cut -d: -f1)
        case $pkg in
            libc6) ;;  # in every Debian image
            '') miss="$miss $lib(no package found)" ;;
            *) printf '%s\n' "$rt" | grep -qx "$pkg" || miss="$miss $lib($pkg)" ;;
        esac
    done
    if [ -z "$miss" ]; then gp_pass "Containerfile: runtime packages provide every linked library ($(printf '%s' "$rt" | tr '\n' ' '))"
    else gp_fail "Containerfile: runtime packages provide every linked library" "not installed:$miss"; fi
fi

gp_run "Containerfile: the build stage's make, on exactly the COPY'd files, builds a daemon that starts"
CB=$T/cbuild
mkdir -p "$CB"
# COPY SRC DST with DST a directory under WORKDIR: a directory's contents,
# or a file, go into DST (Docker's semantics for these forms).
while read -r src dst; do
    mkdir -p "$CB/$dst"
    if [ -d "$src" ]; then cp -r "$src/." "$CB/$dst"; else cp "$src" "$CB/$dst"; fi
done < <(build_stage | grep -E '^COPY ' | grep -v -- '--from=' | awk 'NF == 3 { print $2, $3 }')
runcmd=$(build_stage | sed -e ':a' -e '/\\$/N; s/\\\n//; ta' | sed -n 's/^RUN \(make .*\)/\1/p' | head -n 1)
if [ -z "$runcmd" ]; then
    gp_fail "Containerfile: the build stage's make" "no 'RUN make ...' line found"
elif out=$(cd "$CB" && sh -c "$runcmd" 2>&1) && [ -x "$CB/build/bin/gaitpredictd" ]; then
    gp_pass "Containerfile: the build stage's make, on exactly the COPY'd files, builds a daemon that starts ($(printf '%s' "$out" | tail -n 1))"
else
    gp_fail "Containerfile: the build stage's make, on exactly the COPY'd files, builds a daemon that starts" \
        "$(printf '%s' "$out" | tail -n 8)"
fi
gp_skip "container image build and run" "no container engine on this machine (docker/podman build need one)"

# =========================================================================
# Kubernetes
# =========================================================================
if command -v yamllint >/dev/null 2>&1; then
    gp_check "yamllint deploy/k8s/" yamllint -s -d \
        '{extends: default, rules: {line-length: {max: 100}, document-start: disable}}' deploy/k8s/
else
    gp_skip "yamllint deploy/k8s/" "yamllint not installed (Debian package yamllint)"
fi
if "$PY" -c 'import yaml' 2>/dev/null; then
    gp_check "deploy/k8s/ structure (tests/deploy/check_k8s.py)" "$PY" tests/deploy/check_k8s.py deploy/k8s deploy/nginx/gaitpredict.conf
else
    gp_skip "deploy/k8s/ structure" "PyYAML not available (Debian package python3-yaml)"
fi
if command -v kubectl >/dev/null 2>&1; then
    gp_check "kubectl kustomize deploy/k8s/ (offline: parses every object)" \
        env KUBECONFIG=/dev/null kubectl kustomize deploy/k8s/
else
    gp_skip "kubectl kustomize deploy/k8s/" "kubectl not installed"
fi
gp_skip "Kubernetes schema and server-side validation" "no cluster here (kubectl --dry-run needs an API server)"

gp_summary
