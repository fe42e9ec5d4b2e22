# server/: the libmicrohttpd daemon gaitpredictd, `make run`, daemon tests.
SERVER_SRC := $(sort $(wildcard server/*.c))
SERVER_OBJ := $(SERVER_SRC:%.c=$(BUILD)/%.o)
SERVER_BIN := $(BUILD)/bin/gaitpredictd
# libgpsim (api/sim, included after this file: named here by its path) for
# POST /v1/simulations, with SUNDIALS and GSL.
LDLIBS_SERVER := -lmicrohttpd -lsodium $(LDLIBS_DB) $(LDLIBS_API) $(LDLIBS_SOLVE) \
    -lsundials_cvode -lsundials_nvecserial -lgsl -lgslcblas

$(SERVER_OBJ): ALL_CFLAGS += -Iserver

# The web page (server/web/): its files embedded in the daemon at build time.
WEB_ASSETS := $(sort $(wildcard server/web/*.html server/web/*.css server/web/*.js))
$(BUILD)/gen/web_assets.c: server/web/embed.sh $(WEB_ASSETS)
	@mkdir -p $(dir $@)
	@sh server/web/embed.sh $(WEB_ASSETS) > $@.tmp && mv $@.tmp $@
$(BUILD)/gen/web_assets.o: $(BUILD)/gen/web_assets.c
	$(CC) $(ALL_CFLAGS) -Iserver -c $< -o $@
SERVER_OBJ += $(BUILD)/gen/web_assets.o

$(SERVER_BIN): $(SERVER_OBJ) $(BUILD)/lib/libgpsim.a $(API_LIB) $(BUILD)/lib/libgplab.a $(SOLVE_LIB) $(DB_LIB) $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ $(LDLIBS_SERVER)

all: $(SERVER_BIN)

# Start the daemon on its embedded defaults (127.0.0.1:8080,
# ./gaitpredict-cache.sqlite), or with flags: make run ARGS='--port 8089'
# (any of gaitpredictd --help). exec: signals reach the daemon itself.
ARGS ?=
run: all $(SERVER_BIN)
	exec $(SERVER_BIN) $(ARGS)

DAEMON_TESTS := $(sort $(wildcard tests/daemon/test_*.sh))
.PHONY: daemon-test
daemon-test: $(SERVER_BIN) $(CLI_BIN)
	@GAITPREDICTD=$(SERVER_BIN) tests/run_tests.sh $(DAEMON_TESTS)

# The same tests with the daemon under valgrind (not part of `make test`:
# ~3x slower; run it before a release).
.PHONY: daemon-valgrind
daemon-valgrind: $(SERVER_BIN) $(CLI_BIN)
	@GAITPREDICTD_REAL=$(SERVER_BIN) GAITPREDICTD=tests/daemon/valgrind-daemon.sh \
	    tests/run_tests.sh $(DAEMON_TESTS)

TEST_TARGETS += daemon-test
SAN_TEST_TARGETS += daemon-test

# Unit tests of the daemon's own pieces that need no daemon (tests/server).
SERVER_UNIT_BIN := $(BUILD)/tests/server/test_log $(BUILD)/tests/server/test_client_addr \
    $(BUILD)/tests/server/test_door
$(BUILD)/tests/server/test_log: $(BUILD)/tests/server/test_log.o $(BUILD)/server/log.o
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ -lcmocka
$(BUILD)/tests/server/test_client_addr: $(BUILD)/tests/server/test_client_addr.o \
    $(BUILD)/server/client_addr.o
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ -lmicrohttpd -lcmocka
# the cache's doorkeeper (server/gp_door.h)
$(BUILD)/tests/server/test_door: $(BUILD)/tests/server/test_door.o $(BUILD)/server/door.o \
    $(API_LIB) $(BUILD)/lib/libgplab.a $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ -lpthread -lcmocka $(LDLIBS_API)
$(BUILD)/tests/server/%.o: ALL_CFLAGS += -Iserver
.PHONY: server-unit-test
server-unit-test: $(SERVER_UNIT_BIN)
	@tests/run_tests.sh $(SERVER_UNIT_BIN)
TEST_TARGETS += server-unit-test
SAN_TEST_TARGETS += server-unit-test

# Security tests, fuzzing and the soak test (docs/security.md).
-include tests/security/module.mk

# The records and jobs stores on PostgreSQL (tests/pg/).
-include tests/pg/module.mk
