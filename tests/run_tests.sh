#!/bin/sh
# Run test programs (cmocka binaries or scripts that print cmocka-style
# summary lines) and print their output. With VALGRIND=1 each runs under
# valgrind memcheck, failing on any error or leak.
# Exit status: non-zero if any program failed.
status=0
for t in "$@"; do
    echo "== $t"
    if [ "${VALGRIND:-0}" = 1 ]; then
        valgrind -q --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect "$t" || status=1
    else
        "$t" || status=1
    fi
done
exit $status
