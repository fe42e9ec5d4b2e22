#!/bin/sh
# The layers point down only: core/ uses libc, libm and its own headers;
# api/ may use core; db/ may use core; server/ may use all below it.
# Also: no mutable file-scope state in core/ (the daemon is threaded).
set -u
bad=0
core_hdrs='gp_error.h|gp_body.h|gp_zhao.h|gp_units.h|gp_stats.h'
std='assert|ctype|errno|float|limits|math|stdbool|stddef|stdint|string|stdlib|complex'
for f in $(find core -name '*.[ch]'); do
    grep -hE '^[[:space:]]*#[[:space:]]*include' "$f" | while read -r line; do
        h=$(echo "$line" | sed -E 's/.*[<"]([^>"]+)[>"].*/\1/')
        echo "$h" | grep -qE "^($std)\.h$" && continue
        echo "$h" | grep -qE "^($core_hdrs)$" && continue
        echo "$h" | grep -qE '^[a-z_]+\.h$' && [ -f "$(dirname "$f")/$h" ] && continue
        echo "check-layers: $f includes <$h>: core may use libc, libm and core headers only"
        exit 1
    done || bad=1
done
# file-scope variables in core that are not const
if grep -nE '^(static[[:space:]]+)?(double|int|float|size_t|char|unsigned|long|gp_[a-z_]+)[[:space:]]+[a-z_][a-z0-9_]*[[:space:]]*(\[[^]]*\])?[[:space:]]*(=|;)' $(find core -name '*.c') | grep -v const; then
    echo "check-layers: mutable file-scope state in core/ (above)"; bad=1
fi
for f in $(find api db -name '*.[ch]' 2>/dev/null); do
    if grep -qE '#[[:space:]]*include[[:space:]]*[<"](gp_server|microhttpd)\.h' "$f"; then
        echo "check-layers: $f reaches up into the server layer"; bad=1
    fi
done
for f in $(find api -name '*.[ch]' 2>/dev/null); do
    if grep -qE '#[[:space:]]*include[[:space:]]*[<"](sqlite3|gp_db)\.h' "$f"; then
        echo "check-layers: $f (api) uses the database layer"; bad=1
    fi
done
[ $bad -eq 0 ] && echo "check-layers: ok"
exit $bad
