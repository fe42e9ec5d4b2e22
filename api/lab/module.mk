# api/lab/: the lab-data layer (CSV, OpenSim .trc/.mot/.sto, C3D) -> libgplab.a
# libc + libm + core headers only (gp_error.h, gp_units.h).
LAB_SRC := $(sort $(wildcard api/lab/*.c))
LAB_OBJ := $(LAB_SRC:%.c=$(BUILD)/%.o)
LAB_LIB := $(BUILD)/lib/libgplab.a

$(LAB_LIB): $(LAB_OBJ)
	@mkdir -p $(dir $@)
	$(AR) rcs $@ $^

all: $(LAB_LIB)

# ---- tests: cmocka programs in tests/lab/ (run normally and under ASan+UBSan)
LAB_TEST_SRC := $(sort $(wildcard tests/lab/test_*.c))
LAB_TEST_BIN := $(LAB_TEST_SRC:tests/lab/%.c=$(BUILD)/tests/lab/%)
LAB_TEST_EXTRA := $(BUILD)/tests/lab/c3d_writer.o

$(BUILD)/tests/lab/test_%: $(BUILD)/tests/lab/test_%.o $(LAB_TEST_EXTRA) $(LAB_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ -o $@ -lcmocka -lm

.PHONY: lab-test
lab-test: $(LAB_TEST_BIN)
	@tests/run_tests.sh $(LAB_TEST_BIN)

TEST_TARGETS += lab-test
SAN_TEST_TARGETS += lab-test
