# api/solve: the Ren (2007) optimiser (NLopt SLSQP, multistart, families)
# -> libgpsolve.a; its tests, benchmark and validation.
SOLVE_SRC := $(sort $(wildcard api/solve/*.c))
SOLVE_OBJ := $(SOLVE_SRC:%.c=$(BUILD)/%.o)
SOLVE_LIB := $(BUILD)/lib/libgpsolve.a
# -pthread: gp_solve_ren runs its starts on threads (gp_solve_options.threads)
LDLIBS_SOLVE := -lnlopt $(LDLIBS_CORE) -pthread

$(SOLVE_LIB): $(SOLVE_OBJ)
	@mkdir -p $(dir $@)
	$(AR) rcs $@ $^

all: $(SOLVE_LIB)

# ---- tests (tests/solve/test_*.c, cmocka) -------------------------------
SOLVE_TEST_SRC := $(sort $(wildcard tests/solve/test_*.c))
SOLVE_TEST_BIN := $(SOLVE_TEST_SRC:tests/solve/%.c=$(BUILD)/tests/solve/%)

$(BUILD)/tests/solve/test_%: $(BUILD)/tests/solve/test_%.o $(SOLVE_LIB) $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ -lcmocka $(LDLIBS_SOLVE)

# test_solve_fail makes one model evaluation fail: gp_ren_evaluate wrapped
$(BUILD)/tests/solve/test_solve_fail: LDFLAGS += -Wl,--wrap=gp_ren_evaluate

.PHONY: solve-test validate-ren validate-ren-starts
solve-test: $(SOLVE_TEST_BIN)
	@tests/run_tests.sh $(SOLVE_TEST_BIN)

TEST_TARGETS += solve-test
SAN_TEST_TARGETS += solve-test

# ---- benchmark: the paper's case, time per start and in total -----------
BENCH_REN_BIN := $(BUILD)/tests/bench_ren
$(BENCH_REN_BIN): $(BUILD)/tests/bench/bench_ren.o $(SOLVE_LIB) $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ $(LDLIBS_SOLVE)

BENCH_EXTRA += $(BENCH_REN_BIN)
BENCH_EXTRA_RUN += $(BENCH_REN_BIN)

# ---- validation against Fukuchi 2018 WBDS -> docs/validation-ren.md -----
VALIDATE_REN_SRC := $(sort $(wildcard tests/validation_ren/*.c))
VALIDATE_REN_BIN := $(BUILD)/tests/validate_ren
$(VALIDATE_REN_BIN): $(VALIDATE_REN_SRC:%.c=$(BUILD)/%.o) $(BUILD)/tests/validation/csv.o \
    $(BUILD)/tests/validation_id/osim.o $(SOLVE_LIB) $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ $(LDLIBS_SOLVE)

validate-ren: $(VALIDATE_REN_BIN)
	$(VALIDATE_REN_BIN) --data $(SHARED)/data/fukuchi2018_wbds --out docs/validation-ren.md --csv docs/ren-paper-case.csv \
	    --opensim $(SHARED)/data/opensim_subject01_walk \
	    --winter $(SHARED)/data/winter2009_tableA1/markers_raw.csv

# the measured pelvic tilt is read and lowers the model's work on each
# measured condition (issue 18; about 10 s, no optimisation)
.PHONY: validate-ren-tilt-test
validate-ren-tilt-test: $(VALIDATE_REN_BIN)
	@if [ -d $(SHARED)/data/fukuchi2018_wbds ]; then \
	    $(VALIDATE_REN_BIN) --data $(SHARED)/data/fukuchi2018_wbds --opensim $(SHARED)/data/opensim_subject01_walk --check-tilt 1; \
	else echo "validate-ren-tilt-test: skipped (no $(SHARED)/data/fukuchi2018_wbds)"; fi
TEST_TARGETS += validate-ren-tilt-test

# the families as the starts grow (issue 18): 256 starts for the paper's case,
# 64 for each measured condition -- tens of minutes, so not part of
# validate-ren; its output is committed (docs/validation-ren-starts.md)
validate-ren-starts: $(VALIDATE_REN_BIN)
	$(VALIDATE_REN_BIN) --data $(SHARED)/data/fukuchi2018_wbds --opensim $(SHARED)/data/opensim_subject01_walk \
	    --starts-map docs/validation-ren-starts.md --paper-starts 256 --starts 64
