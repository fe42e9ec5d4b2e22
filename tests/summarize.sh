#!/bin/sh
# Sum the cmocka-style summary lines of test logs into one closing line:
#   tests: N passed, N failed
# Exits non-zero if anything failed or nothing ran.
passed=0; failed=0
for log in "$@"; do
    p=$(sed -n 's/.*\[  PASSED  \] \([0-9][0-9]*\) test.*/\1/p' "$log" | awk '{s+=$1} END {print s+0}')
    f=$(sed -n 's/.*\[  FAILED  \] \([0-9][0-9]*\) test.*/\1/p' "$log" | awk '{s+=$1} END {print s+0}')
    crashed=$(grep -c '^== CRASHED' "$log")
    passed=$((passed + p)); failed=$((failed + f + crashed))
done
echo "tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
