#!/bin/sh
# Run gaitpredictd under valgrind memcheck (for `make daemon-valgrind`):
# any error or definite leak makes the daemon exit 99, which stop_daemon
# in lib.sh reports as a failed test.
exec valgrind -q --error-exitcode=99 --leak-check=full \
    --errors-for-leak-kinds=definite,indirect "$GAITPREDICTD_REAL" "$@"
