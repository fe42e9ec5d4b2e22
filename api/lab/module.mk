# api/lab/: the lab-data layer (CSV, OpenSim .trc/.mot/.sto, C3D) -> libgplab.a
# libc + libm + core headers only (gp_error.h, gp_units.h).
LAB_SRC := $(sort $(wildcard api/lab/*.c))
LAB_OBJ := $(LAB_SRC:%.c=$(BUILD)/%.o)
LAB_LIB := $(BUILD)/lib/libgplab.a

$(LAB_LIB): $(LAB_OBJ)
	@mkdir -p $(dir $@)
	$(AR) rcs $@ $^

all: $(LAB_LIB)
