# aerohook — one Makefile for the three builds of the shared C core (Python
# extension via cffi, host firmware/SITL, Cortex-M7 target) and every test.
#
#   make sim          set up and fly the main job (see README)
#   make test         set up and run every test: pytest, C unit tests on the host,
#                     SITL build, Cortex-M7 cross build and the C tests under qemu
#   make teensy       the flashable Teensy 4.0 image build/teensy/firmware.hex
#   make target       cross-compile shared_c + firmware (minus the Teensy HAL)
#   make target-test  C unit tests on the Cortex-M7 under qemu (mps2-an500)
#   make bench        benchmarks (print figures, never gate)

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
BUILD := build
JOBS ?= 2

# ---------------------------------------------------------------- sources
SHARED_SRC := $(sort $(wildcard shared_c/src/*.c))
SHARED_HDR := $(sort $(wildcard shared_c/include/aerohook/*.h))
# internal headers next to the sources (ah_spatial.h, ...) are dependencies as well
SHARED_HDR += $(sort $(wildcard shared_c/src/*.h))
CTEST_SRC := $(sort $(wildcard tests/c/test_*.c))
# the runner and the helpers every C test and benchmark links (SPEC vehicle, ...)
CTEST_MAIN := tests/c/ah_test_main.c tests/c/ah_test_vehicle.c
CTEST_SUITES := $(patsubst tests/c/test_%.c,%,$(CTEST_SRC))
CBENCH_SRC := $(sort $(wildcard tests/c/bench/bench_*.c)) tests/c/bench/ah_bench.c
CBENCH_SUITES := $(patsubst tests/c/bench/bench_%.c,%,$(sort $(wildcard tests/c/bench/bench_*.c)))
# firmware/src is portable C++ (built for host and target) except hal/teensy/
FW_SRC := $(sort $(shell find firmware/src -name '*.cpp' -not -path 'firmware/src/hal/teensy/*'))
SITL_SRC := $(sort $(wildcard firmware/sitl/*.cpp))
PARAMS_TOML := host/aerohook/data/params.toml
GEN := $(BUILD)/gen
GEN_PARAMS := $(GEN)/vehicle_default.c
MAVLINK := $(BUILD)/mavlink
MAVLINK_STAMP := $(MAVLINK)/.stamp
VECTORS_STAMP := $(BUILD)/vectors/.stamp
MPS2 := firmware/target/mps2_an500

# ---------------------------------------------------------------- flags
WARN := -Wall -Wextra -Werror
CSTD := -std=c99 -pedantic
CXXSTD := -std=c++17 -fno-exceptions -fno-rtti
INC := -Ishared_c/include -Ifirmware/src -I$(MAVLINK)/c
HOST_CC ?= gcc
HOST_CXX ?= g++
HOST_OPT := -O2 -g
ARM := arm-none-eabi-
# Teensy 4.0: i.MX RT1062, Cortex-M7 with the double-precision FPv5-D16
ARM_CPU := -mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-d16
ARM_OPT := -Os -ffunction-sections -fdata-sections
QEMU := qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
        -semihosting-config enable=on,target=native -icount shift=0

.PHONY: help setup ext mavlink gen fwlib sitl target target-test host-test pytest test sim bench clean

help:
	@sed -n '2,12p' Makefile | sed 's/^# \{0,1\}//'

# ---------------------------------------------------------------- python
$(VENV)/.stamp: pyproject.toml setup.py
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]"
	@touch $@

setup: $(VENV)/.stamp ext

# rebuild aerohook.core._core in place when shared_c changes (the editable install
# points at host/aerohook, so this is all a C change needs)
ext: $(VENV)/.stamp host/aerohook/.core_stamp
host/aerohook/.core_stamp: $(SHARED_SRC) $(SHARED_HDR) host/aerohook/core/_build_core.py host/aerohook/_fastcall.c
	$(PY) setup.py -q build_ext --inplace >/dev/null
	@touch $@

# ---------------------------------------------------------------- generated
$(MAVLINK_STAMP): firmware/mavlink/aerohook.xml tools/gen_mavlink.py | $(VENV)/.stamp
	rm -rf $(MAVLINK)
	$(PY) tools/gen_mavlink.py $(MAVLINK) >/dev/null
	@touch $@
mavlink: $(MAVLINK_STAMP)

$(GEN_PARAMS): $(PARAMS_TOML) tools/gen_params_c.py
	$(PYTHON) tools/gen_params_c.py $< $@
gen: $(GEN_PARAMS) $(MAVLINK_STAMP)

$(VECTORS_STAMP): $(wildcard tests/vectors/*.py) $(wildcard tests/helpers/est_reference.py) | $(VENV)/.stamp
	$(PY) tests/vectors/write_c_headers.py $(BUILD)/vectors
	@touch $@

$(BUILD)/ctest/ah_test_suites.h: $(CTEST_SRC)
	@mkdir -p $(@D)
	@echo '#define AH_TEST_SUITES $(foreach s,$(CTEST_SUITES),AH_SUITE($(s)))' > $@
$(BUILD)/cbench/ah_test_suites.h: $(CBENCH_SRC)
	@mkdir -p $(@D)
	@echo '#define AH_TEST_SUITES $(foreach s,$(CBENCH_SUITES),AH_SUITE($(s)))' > $@

# ---------------------------------------------------------------- host C tests
HOST_CTEST := $(BUILD)/host/ah_ctest
$(HOST_CTEST): $(SHARED_SRC) $(SHARED_HDR) $(CTEST_SRC) $(CTEST_MAIN) tests/c/ah_test_host.c \
               tests/c/ah_test.h $(BUILD)/ctest/ah_test_suites.h $(VECTORS_STAMP)
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) $(HOST_OPT) -fsanitize=address,undefined -fno-sanitize-recover=all \
	  -Ishared_c/include -Itests/c -I$(BUILD)/ctest -I$(BUILD)/vectors \
	  $(SHARED_SRC) $(CTEST_SRC) $(CTEST_MAIN) tests/c/ah_test_host.c -lm -o $@

host-test: $(HOST_CTEST)
	$(HOST_CTEST)

# ---------------------------------------------------------------- SITL (host firmware)
SITL_BIN := $(BUILD)/sitl/aerohook_sitl
SITL_OBJ := $(patsubst %.c,$(BUILD)/sitl/obj/%.o,$(SHARED_SRC) $(GEN_PARAMS)) \
            $(patsubst %.cpp,$(BUILD)/sitl/obj/%.o,$(FW_SRC) $(SITL_SRC))
$(BUILD)/sitl/obj/%.o: %.c $(SHARED_HDR) | gen
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) $(HOST_OPT) $(INC) -c $< -o $@
$(BUILD)/sitl/obj/%.o: %.cpp $(SHARED_HDR) $(shell find firmware/src firmware/sitl -name '*.h' 2>/dev/null) | gen
	@mkdir -p $(@D)
	$(HOST_CXX) $(CXXSTD) $(WARN) $(HOST_OPT) $(INC) -c $< -o $@
$(SITL_BIN): $(SITL_OBJ)
	$(HOST_CXX) $^ -lm -o $@.tmp.$$$$ && mv -f $@.tmp.$$$$ $@  # atomic: a running test never execs half a file
sitl: $(SITL_BIN)
	@echo "built $(SITL_BIN)"

# ---------------------------------------------------------------- firmware as a host library
# firmware/src (minus the Teensy HAL) + firmware/hostlib (extern "C" surface and the
# sim HAL) + shared_c as one shared object that pytest loads through cffi (ABI mode).
HOSTLIB_SRC := $(sort $(wildcard firmware/hostlib/*.cpp))
FWLIB := $(BUILD)/host/libah_fw.so
FWLIB_OBJ := $(patsubst %.c,$(BUILD)/fwlib/obj/%.o,$(SHARED_SRC) $(GEN_PARAMS)) \
             $(patsubst %.cpp,$(BUILD)/fwlib/obj/%.o,$(FW_SRC) $(HOSTLIB_SRC))
$(BUILD)/fwlib/obj/%.o: %.c $(SHARED_HDR) | gen
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) $(HOST_OPT) -fPIC $(INC) -c $< -o $@
$(BUILD)/fwlib/obj/%.o: %.cpp $(SHARED_HDR) $(shell find firmware/src firmware/hostlib -name '*.h' 2>/dev/null) | gen
	@mkdir -p $(@D)
	$(HOST_CXX) $(CXXSTD) $(WARN) $(HOST_OPT) -fPIC $(INC) -c $< -o $@
$(FWLIB): $(FWLIB_OBJ)
	@mkdir -p $(@D)
	$(HOST_CXX) -shared $^ -lm -o $@.tmp.$$$$ && mv -f $@.tmp.$$$$ $@  # atomic: loaders never see half a file
fwlib: $(FWLIB)

# ---------------------------------------------------------------- Cortex-M7 target
TGT := $(BUILD)/target
TGT_SHARED_OBJ := $(patsubst shared_c/src/%.c,$(TGT)/shared_c/%.o,$(SHARED_SRC))
TGT_FW_OBJ := $(patsubst %.cpp,$(TGT)/%.o,$(FW_SRC)) $(TGT)/gen/vehicle_default.o
$(TGT)/shared_c/%.o: shared_c/src/%.c $(SHARED_HDR)
	@mkdir -p $(@D)
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -c $< -o $@
$(TGT)/gen/vehicle_default.o: $(GEN_PARAMS)
	@mkdir -p $(@D)
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -c $< -o $@
$(TGT)/%.o: %.cpp $(SHARED_HDR) $(shell find firmware/src -name '*.h' 2>/dev/null) | gen
	@mkdir -p $(@D)
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -c $< -o $@
$(TGT)/libah_shared.a: $(TGT_SHARED_OBJ)
	rm -f $@ && $(ARM)ar rcs $@ $^
$(TGT)/libah_firmware.a: $(TGT_FW_OBJ)
	rm -f $@ && $(ARM)ar rcs $@ $^

# shared_c must stay allocation- and stdio-free on the target
FORBIDDEN := malloc|calloc|realloc|free|printf|fprintf|sprintf|snprintf|puts|putchar|_sbrk|_Znwj|_Znaj|_ZdlPv
target: $(TGT)/libah_shared.a $(TGT)/libah_firmware.a
	@bad=$$($(ARM)nm -u $(TGT)/libah_shared.a | grep -Ew '$(FORBIDDEN)' || true); \
	  if [ -n "$$bad" ]; then echo "shared_c references forbidden symbols:"; echo "$$bad"; exit 1; fi
	@bad=$$($(ARM)nm -u $(TGT)/libah_firmware.a | grep -Ew '$(FORBIDDEN)|__cxa_allocate_exception|_ZTI' || true); \
	  if [ -n "$$bad" ]; then echo "firmware references heap/exception/RTTI symbols:"; echo "$$bad"; exit 1; fi
	@echo "Cortex-M7 objects (text/data/bss per archive; -Os, fpv5-d16 hard float):"
	@$(ARM)size -t $(TGT)/libah_shared.a | tail -n 1 | awk '{printf "  shared_c  text %7d  data %5d  bss %6d\n", $$1, $$2, $$3}'
	@$(ARM)size -t $(TGT)/libah_firmware.a | tail -n 1 | awk '{printf "  firmware  text %7d  data %5d  bss %6d\n", $$1, $$2, $$3}'

# C unit tests (and benchmarks) linked for qemu's mps2-an500 with newlib semihosting
TGT_LDFLAGS := $(ARM_CPU) --specs=rdimon.specs -nostartfiles -T $(MPS2)/mps2_an500.ld -Wl,--gc-sections -lm
$(TGT)/ah_ctest.elf: $(SHARED_SRC) $(CTEST_SRC) $(CTEST_MAIN) $(MPS2)/startup.c $(MPS2)/counter.c \
                     $(BUILD)/ctest/ah_test_suites.h $(VECTORS_STAMP) target
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) -O2 -ffunction-sections -fdata-sections \
	  -Ishared_c/include -Itests/c -I$(BUILD)/ctest -I$(BUILD)/vectors \
	  $(SHARED_SRC) $(CTEST_SRC) $(CTEST_MAIN) $(MPS2)/startup.c $(MPS2)/counter.c $(TGT_LDFLAGS) -o $@
target-test: $(TGT)/ah_ctest.elf
	@$(ARM)size $< | tail -n 1 | awk '{printf "target test image: text %d data %d bss %d\n", $$1, $$2, $$3}'
	timeout 600 $(QEMU) -kernel $<

$(TGT)/ah_cbench.elf: $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) $(MPS2)/startup.c $(MPS2)/counter.c \
                      $(BUILD)/cbench/ah_test_suites.h target
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ishared_c/include -Itests/c -Itests/c/bench -I$(BUILD)/cbench \
	  $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) $(MPS2)/startup.c $(MPS2)/counter.c $(TGT_LDFLAGS) -o $@
$(BUILD)/host/ah_cbench: $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) tests/c/ah_test_host.c \
                         $(BUILD)/cbench/ah_test_suites.h
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) -O2 -Ishared_c/include -Itests/c -Itests/c/bench -I$(BUILD)/cbench \
	  $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) tests/c/ah_test_host.c -lm -o $@

# ---------------------------------------------------------------- top-level jobs
# every core: pytest-xdist workers, one test file per worker at a time (module
# fixtures such as a flying SITL are set up once per file)
PYTEST_WORKERS ?= auto
pytest: setup
	$(PY) -m pytest -q -n $(PYTEST_WORKERS) --dist loadfile

test: setup
	$(MAKE) --no-print-directory pytest
	$(MAKE) --no-print-directory host-test
	$(MAKE) --no-print-directory sitl
	$(MAKE) --no-print-directory target
	$(MAKE) --no-print-directory target-test
	$(MAKE) --no-print-directory teensy-hal-test
	$(MAKE) --no-print-directory teensy-check
	$(MAKE) --no-print-directory teensy-repro
	@echo "make test: all stages passed"

sim: setup sitl
	$(VENV)/bin/aerohook sim --duration 10 --out out/sim --no-gui

bench: setup $(BUILD)/host/ah_cbench $(TGT)/ah_cbench.elf
	@echo "== shared_c on the host (ns per call, median) =="
	$(BUILD)/host/ah_cbench
	@echo "== shared_c on the Cortex-M7 under qemu (instructions per call) =="
	timeout 600 $(QEMU) -kernel $(TGT)/ah_cbench.elf
	$(PY) -m aerohook.bench.dynamics

clean:
	rm -rf $(BUILD) host/aerohook/core/_core*.so host/aerohook/_fastcall*.so host/aerohook/.core_stamp

# ---------------------------------------------------------------- MAVLink parameters, fuzzing
# The firmware's tunable-parameter table is generated from the [[tunable]] section of
# params.toml; every firmware build (gen, sitl, fwlib, target) compiles it in.
GEN_PARAM_TABLE := $(GEN)/param_table.c
GEN_PARAM_IDS := $(GEN)/param_ids.h
INC += -I$(GEN)
$(GEN_PARAM_TABLE) $(GEN_PARAM_IDS) &: $(PARAMS_TOML) tools/gen_param_table.py
	$(PYTHON) tools/gen_param_table.py $< $(GEN)
gen: $(GEN_PARAM_TABLE) $(GEN_PARAM_IDS)
$(SITL_BIN): $(BUILD)/sitl/obj/$(GEN)/param_table.o

# The commit's first 8 hex digits for AUTOPILOT_VERSION (gcs_identity.cpp), rewritten
# only when the commit changes, so nothing else rebuilds.
GEN_FW_GIT := $(GEN)/fw_git.h
FW_GIT_HASH := $(shell git rev-parse HEAD 2>/dev/null | cut -c1-8)
$(GEN_FW_GIT): fw-git-check
	@:
fw-git-check:
	@mkdir -p $(GEN)
	@echo '#define AH_FW_GIT_HASH "$(or $(FW_GIT_HASH),00000000)"' > $(GEN_FW_GIT).tmp
	@cmp -s $(GEN_FW_GIT).tmp $(GEN_FW_GIT) || mv -f $(GEN_FW_GIT).tmp $(GEN_FW_GIT); rm -f $(GEN_FW_GIT).tmp
.PHONY: fw-git-check
gen: $(GEN_FW_GIT)
$(BUILD)/sitl/obj/firmware/src/mavlink/gcs_identity.o $(BUILD)/fwlib/obj/firmware/src/mavlink/gcs_identity.o \
  $(TGT)/firmware/src/mavlink/gcs_identity.o: $(GEN_FW_GIT)
$(FWLIB): $(BUILD)/fwlib/obj/$(GEN)/param_table.o
$(TGT)/libah_firmware.a: $(TGT)/gen/param_table.o
$(TGT)/gen/param_table.o: $(GEN_PARAM_TABLE) $(GEN_PARAM_IDS)
	@mkdir -p $(@D)
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -c $< -o $@
# objects that include the generated indices rebuild when the table changes
MAV_FW_SRC := $(sort $(wildcard firmware/src/mavlink/*.cpp firmware/src/comm/*.cpp))
$(patsubst %.cpp,$(BUILD)/sitl/obj/%.o,$(MAV_FW_SRC) $(SITL_SRC)) \
$(patsubst %.cpp,$(BUILD)/fwlib/obj/%.o,$(MAV_FW_SRC) $(HOSTLIB_SRC)) \
$(patsubst %.cpp,$(TGT)/%.o,$(MAV_FW_SRC)): $(GEN_PARAM_IDS)

# MAVLink receive-path fuzzer (ASan/UBSan): the firmware's MAVLink layer fed random
# bytes, truncated and bit-flipped frames (tests/test_mavlink_fuzz.py runs it).
FUZZ_MAV := $(BUILD)/fuzz/fuzz_mavlink_rx
# only the shared_c modules the MAVLink layer calls (frame changes)
FUZZ_SHARED := $(filter %/ah_rotation.c %/ah_math.c,$(SHARED_SRC))
$(FUZZ_MAV): firmware/fuzz/fuzz_mavlink_rx.cpp $(MAV_FW_SRC) $(FUZZ_SHARED) $(GEN_PARAM_TABLE) $(GEN_PARAM_IDS) \
             $(shell find firmware/src/mavlink firmware/src/comm -name '*.h' 2>/dev/null) | gen
	@mkdir -p $(@D)
	for f in $(FUZZ_SHARED) $(GEN_PARAM_TABLE); do \
	  $(HOST_CC) $(CSTD) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all $(INC) \
	    -c $$f -o $(@D)/$$(basename $$f .c).o; done
	$(HOST_CXX) $(CXXSTD) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all $(INC) \
	  firmware/fuzz/fuzz_mavlink_rx.cpp $(MAV_FW_SRC) \
	  $(patsubst %.c,$(@D)/%.o,$(notdir $(FUZZ_SHARED) $(GEN_PARAM_TABLE))) -lm -o $@
fuzz-mavlink: $(FUZZ_MAV)
.PHONY: fuzz-mavlink

# CPU cost of the MAVLink layer on the Cortex-M7 under qemu (prints instruction
# counts, never gates; firmware/bench/mavlink_bench.cpp).
MAV_BENCH := $(TGT)/mavlink_bench.elf
$(MAV_BENCH): firmware/bench/mavlink_bench.cpp $(MAV_FW_SRC) $(FUZZ_SHARED) $(GEN_PARAM_TABLE) $(GEN_PARAM_IDS) \
              $(MPS2)/startup.c $(MPS2)/counter.c $(shell find firmware/src/mavlink firmware/src/comm -name '*.h') | gen
	@mkdir -p $(@D)/mavbench
	for f in $(FUZZ_SHARED) $(GEN_PARAM_TABLE) $(MPS2)/startup.c $(MPS2)/counter.c; do \
	  $(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -Itests/c -c $$f -o $(@D)/mavbench/$$(basename $$f .c).o; done
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) firmware/bench/mavlink_bench.cpp $(MAV_FW_SRC) \
	  $(patsubst %.c,$(@D)/mavbench/%.o,$(notdir $(FUZZ_SHARED) $(GEN_PARAM_TABLE) $(MPS2)/startup.c $(MPS2)/counter.c)) \
	  $(TGT_LDFLAGS) -o $@
mavlink-bench: $(MAV_BENCH)
	timeout 120 $(QEMU) -kernel $<
.PHONY: mavlink-bench

# ---------------------------------------------------------------- Dynamixel status-parser fuzzer
# The Protocol 2.0 status parser fed 1,000,000 random, bit-flipped and valid bytes
# under ASan/UBSan (firmware/fuzz/dxl_status_fuzz.cpp; tests/test_dynamixel_fuzz.py runs it).
FUZZ_DXL := $(BUILD)/fuzz/dxl_status_fuzz
FUZZ_DXL_SRC := firmware/fuzz/dxl_status_fuzz.cpp firmware/src/dynamixel/dxl_protocol.cpp
$(FUZZ_DXL): $(FUZZ_DXL_SRC) firmware/src/dynamixel/dxl_protocol.h
	@mkdir -p $(@D)
	$(HOST_CXX) $(CXXSTD) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all \
	  -Ishared_c/include -Ifirmware/src $(FUZZ_DXL_SRC) -o $@
dxl-fuzz: $(FUZZ_DXL)
.PHONY: dxl-fuzz

# ---------------------------------------------------------------- sensor read cycle under qemu
# The real drivers + SensorHub against an in-memory fake I2C bus on the Cortex-M7
# (mps2-an500, -icount shift=0): prints instructions per driver read, per full
# sensor read cycle and per hub pass. Bus time is not part of the count.
SENSOR_CYCLE_SRC := $(sort $(wildcard firmware/src/drivers/*.cpp)) firmware/src/sensors/sensor_hub.cpp \
                    firmware/src/hal/i2c.cpp firmware/target/sensor_cycle/sensor_cycle_main.cpp
SENSOR_CYCLE := $(TGT)/sensor_cycle.elf
$(SENSOR_CYCLE): $(SENSOR_CYCLE_SRC) $(MPS2)/startup.c $(MPS2)/counter.c \
                 $(shell find firmware/src/drivers firmware/src/sensors firmware/src/hal -name '*.h')
	@mkdir -p $(TGT)/sensor_cycle
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Itests/c -c $(MPS2)/startup.c -o $(TGT)/sensor_cycle/startup.o
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Itests/c -c $(MPS2)/counter.c -o $(TGT)/sensor_cycle/counter.o
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ifirmware/src $(SENSOR_CYCLE_SRC) \
	  $(TGT)/sensor_cycle/startup.o $(TGT)/sensor_cycle/counter.o $(TGT_LDFLAGS) -o $@
sensor-cycle: $(SENSOR_CYCLE)
	@$(ARM)size $< | tail -n 1 | awk '{printf "sensor_cycle image: text %d data %d bss %d\n", $$1, $$2, $$3}'
	timeout 120 $(QEMU) -kernel $<
.PHONY: sensor-cycle

# CPU cost of one 200 Hz Dynamixel cycle on the Cortex-M7 under qemu (prints figures,
# never gates; firmware/bench/dxl_cycle_bench.cpp).
DXL_BENCH := $(TGT)/dxl_cycle_bench.elf
DXL_BENCH_SRC := firmware/bench/dxl_cycle_bench.cpp $(wildcard firmware/src/dynamixel/*.cpp)
$(DXL_BENCH): $(DXL_BENCH_SRC) $(wildcard firmware/src/dynamixel/*.h) $(MPS2)/startup.c $(MPS2)/counter.c
	@mkdir -p $(@D)
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ishared_c/include -Itests/c -c $(MPS2)/startup.c -o $(@D)/dxl_bench_startup.o
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ishared_c/include -Itests/c -c $(MPS2)/counter.c -o $(@D)/dxl_bench_counter.o
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ishared_c/include -Ifirmware/src $(DXL_BENCH_SRC) \
	  $(@D)/dxl_bench_startup.o $(@D)/dxl_bench_counter.o $(TGT_LDFLAGS) -o $@
dxl-bench: $(DXL_BENCH)
	timeout 120 $(QEMU) -kernel $<
.PHONY: dxl-bench

# ---------------------------------------------------------------- lockstep SITL of the flight application
# `aerohook sim` flies firmware/src/app through build/host/libah_fw.so (firmware/hostlib/
# app_api.cpp + host/aerohook/sim/sitl.py); the standalone SITL binary is still built.
sim: fwlib
# CPU cost of the flight application's passes on the Cortex-M7 under qemu (prints
# figures, never gates; firmware/target/app_cycle/app_cycle_main.cpp).
APP_CYCLE := $(TGT)/app_cycle.elf
$(APP_CYCLE): firmware/target/app_cycle/app_cycle_main.cpp $(MPS2)/startup.c $(MPS2)/counter.c target
	@mkdir -p $(TGT)/app_cycle
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Itests/c -c $(MPS2)/startup.c -o $(TGT)/app_cycle/startup.o
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Itests/c -c $(MPS2)/counter.c -o $(TGT)/app_cycle/counter.o
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) firmware/target/app_cycle/app_cycle_main.cpp \
	  $(TGT)/app_cycle/startup.o $(TGT)/app_cycle/counter.o $(TGT)/libah_firmware.a $(TGT)/libah_shared.a \
	  $(TGT_LDFLAGS) -o $@
app-cycle: $(APP_CYCLE)
	@$(ARM)size $< | tail -n 1 | awk '{printf "app_cycle image: text %d data %d bss %d\n", $$1, $$2, $$3}'
	timeout 300 $(QEMU) -kernel $<
.PHONY: app-cycle

# ---------------------------------------------------------------- pick-and-place mission
# CPU cost of one Mission::step on the Cortex-M7 under qemu over a scripted mission
# (prints figures, never gates; firmware/bench/mission_bench.cpp).
MISSION_BENCH := $(TGT)/mission_bench.elf
MISSION_BENCH_SRC := firmware/bench/mission_bench.cpp firmware/src/mission/mission.cpp
$(MISSION_BENCH): $(MISSION_BENCH_SRC) firmware/src/mission/mission.h $(MPS2)/startup.c $(MPS2)/counter.c
	@mkdir -p $(TGT)/mission_bench
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Itests/c -c $(MPS2)/startup.c -o $(TGT)/mission_bench/startup.o
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Itests/c -c $(MPS2)/counter.c -o $(TGT)/mission_bench/counter.o
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ifirmware/src $(MISSION_BENCH_SRC) \
	  $(TGT)/mission_bench/startup.o $(TGT)/mission_bench/counter.o $(TGT_LDFLAGS) -o $@
mission-bench: $(MISSION_BENCH)
	timeout 120 $(QEMU) -kernel $<
.PHONY: mission-bench

# ---------------------------------------------------------------- flight parameters
# Every firmware object can see mav::Node (its Params array is AH_PARAM_COUNT long) or
# the AH_PARAM_* indices (the flight application reads the gains through them): all of
# them rebuild when the parameter table changes, not only the MAVLink layer's.
$(patsubst %.cpp,$(BUILD)/sitl/obj/%.o,$(FW_SRC)) \
$(patsubst %.cpp,$(BUILD)/fwlib/obj/%.o,$(FW_SRC)) \
$(patsubst %.cpp,$(TGT)/%.o,$(FW_SRC)): $(GEN_PARAM_IDS)

# ---------------------------------------------------------------- the Teensy 4.0 image
include mk/teensy.mk
