#!/bin/sh
# Sum the cmocka-style summary lines of test logs into one closing line:
#   tests: N passed, N failed
# Exits non-zero if anything failed or nothing ran.
passed=0; failed=0
for log in "$@"; do
    p=$(sed -n 's/.*\[  PASSED  \] \([0-9][0-9]*\) test.*/\1/p' "$log" | awk '{s+=$1} END {print s+0}')
    f=$(sed -n 's/.*\[  FAILED  \] \([0-9][0-9]*\) test.*/\1/p' "$log" | awk '{s+=$1} END {print s+0}')
    crashed=$(grep -c '^== CRASHED' "$log")
    # a make that failed (a build error, a test target that exited non-zero
    # without a summary line) counts as one failure
    if grep -q '^== make exit [1-9]' "$log" && [ "$((f + crashed))" -eq 0 ]; then
        echo "summarize: $log: make failed (see the log above)" >&2
        crashed=$((crashed + 1))
    fi
    passed=$((passed + p)); failed=$((failed + f + crashed))
done
echo "tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
