#!/bin/sh
# Run test programs (cmocka binaries, or scripts printing cmocka-style
# "[  PASSED  ] N test(s)." / "[  FAILED  ] N test(s)" lines) and show their
# output. A program that exits without such a line (a crash, a sanitizer
# abort) is reported as "== CRASHED", which tests/summarize.sh counts as a
# failure. With VALGRIND=1 each runs under valgrind memcheck and any error
# or definite leak fails it.
status=0
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for t in "$@"; do
    echo "== $t"
    if [ "${VALGRIND:-0}" = 1 ]; then
        valgrind -q --error-exitcode=99 --leak-check=full \
            --errors-for-leak-kinds=definite,indirect "$t" >"$out" 2>&1
    else
        "$t" >"$out" 2>&1
    fi
    rc=$?
    cat "$out"
    if ! grep -qE '\[  (PASSED|FAILED)  \] [0-9]+ test' "$out" || [ $rc -ge 99 ]; then
        echo "== CRASHED $t (exit $rc)"
    fi
    [ $rc -eq 0 ] || status=1
done
exit $status
