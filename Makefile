# aerohook — the builds of the shared C core and the firmware, and every test.
#
#   make setup          the venv (.venv) and the Python extension aerohook._core
#   make sim            set up and fly the main job (see README)
#   make test           every stage CI runs: pytest, C tests on the host, SITL build,
#                       Cortex-M7 cross build, C tests under qemu, Teensy image checks
#   make pytest         the pytest suites only (PYTEST_WORKERS=auto)
#   make host-test      C unit tests of shared_c on the host (ASan/UBSan)
#   make fwlib          the firmware as a host library (build/host/libah_fw.so)
#   make sitl           the standalone SITL binary (build/sitl/aerohook_sitl)
#   make gen            generated code: parameter tables, MAVLink headers (make mavlink)
#   make target         cross-compile shared_c/src/flight + firmware (minus the Teensy HAL)
#   make target-test    C unit tests on the Cortex-M7 under qemu (mps2-an500)
#   make teensy         the flashable Teensy 4.0 image build/teensy/firmware.hex
#   make teensy-check   the image checks (no heap, stack room, no simulation code linked)
#   make teensy-repro teensy-flags teensy-hal-test   (see mk/teensy.mk)
#   make fuzz-mavlink dxl-fuzz                       fuzzers (mk/fuzz.mk)
#   make bench          benchmarks (print figures, never gate); single ones in mk/bench.mk:
#                       mavlink-bench dxl-bench mission-bench sensor-cycle app-cycle
#   make clean
#
# The rules live in mk/: host.mk (venv, extension, host C tests), gen.mk (generated
# code), fwlib.mk (firmware on the host: library and SITL binary), target.mk
# (Cortex-M7 archives), qemu.mk (C tests under qemu), fuzz.mk, bench.mk, teensy.mk.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
BUILD := build
JOBS ?= 2

# ---------------------------------------------------------------- sources
# shared_c/src/flight: what the Teensy links (math, dynamics, estimator, control,
# allocation); shared_c/src/sim: what only simulates (plant, world, contact,
# sensor models, rng). The Python extension and the host firmware library get both;
# the Cortex-M7 archive and the Teensy image get flight only.
SHARED_FLIGHT_SRC := $(sort $(shell find shared_c/src/flight -name '*.c'))
SHARED_SIM_SRC := $(sort $(shell find shared_c/src/sim -name '*.c'))
SHARED_SRC := $(SHARED_FLIGHT_SRC) $(SHARED_SIM_SRC)
# internal headers next to the sources (ah_spatial.h, ...) are dependencies as well
SHARED_HDR := $(sort $(wildcard shared_c/include/aerohook/*.h) $(shell find shared_c/src -name '*.h'))
CTEST_DIR := tests/shared_c/c
CTEST_SRC := $(sort $(wildcard $(CTEST_DIR)/test_*.c))
# the runner and the helpers every C test and benchmark links (the default vehicle, ...)
CTEST_MAIN := $(CTEST_DIR)/ah_test_main.c $(CTEST_DIR)/ah_test_vehicle.c
CTEST_SUITES := $(patsubst $(CTEST_DIR)/test_%.c,%,$(CTEST_SRC))
CBENCH_SRC := $(sort $(wildcard $(CTEST_DIR)/bench/bench_*.c)) $(CTEST_DIR)/bench/ah_bench.c
CBENCH_SUITES := $(patsubst $(CTEST_DIR)/bench/bench_%.c,%,$(sort $(wildcard $(CTEST_DIR)/bench/bench_*.c)))
# firmware/src is portable C++ (built for host and target) except hal/teensy/
FW_SRC := $(sort $(shell find firmware/src -name '*.cpp' -not -path 'firmware/src/hal/teensy/*'))
FW_HDR := $(shell find firmware/src -name '*.h')
MPS2 := firmware/target/mps2_an500

# ---------------------------------------------------------------- build folders
GEN := $(BUILD)/gen
MAVLINK := $(BUILD)/mavlink
TGT := $(BUILD)/target

# ---------------------------------------------------------------- flags
WARN := -Wall -Wextra -Werror
CSTD := -std=c99 -pedantic
CXXSTD := -std=c++17 -fno-exceptions -fno-rtti
INC := -Ishared_c/include -Ifirmware/src -I$(MAVLINK)/c -I$(GEN)
HOST_CC ?= gcc
HOST_CXX ?= g++
HOST_OPT := -O2 -g
SANITIZE := -fsanitize=address,undefined -fno-sanitize-recover=all
ARM := arm-none-eabi-
# Teensy 4.0: i.MX RT1062, Cortex-M7 with the double-precision FPv5-D16
ARM_CPU := -mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-d16
ARM_OPT := -Os -ffunction-sections -fdata-sections
# C tests and benchmarks linked for qemu's mps2-an500 with newlib semihosting
TGT_LDFLAGS := $(ARM_CPU) --specs=rdimon.specs -nostartfiles -T $(MPS2)/mps2_an500.ld -Wl,--gc-sections -lm
QEMU := qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
        -semihosting-config enable=on,target=native -icount shift=0

.PHONY: help pytest test sim clean

help:
	@sed -n '1,/^$$/p' Makefile | sed 's/^# \{0,1\}//'

# gen.mk first: the others name its outputs as prerequisites
include mk/gen.mk
include mk/host.mk
include mk/fwlib.mk
include mk/target.mk
include mk/qemu.mk
include mk/fuzz.mk
include mk/bench.mk
include mk/teensy.mk

# ---------------------------------------------------------------- top-level jobs
# every core: pytest-xdist workers. A file whose tests share a module fixture (a
# flying SITL, ...) runs whole on one worker, set up once; the other tests are shared
# out one by one after those files (tests/conftest.py marks the groups and orders them)
PYTEST_WORKERS ?= auto
# The two pick-and-place Monte Carlo campaigns at CI size: the same checks (no crash,
# >= 95 % of the seeded runs succeed, each success against the truth, the plant really
# spread) over 40 runs on the true state and 20 with the firmware in the loop, not 100
# and 32 (a third of the suite's CPU time). A bare `pytest`, or these variables set
# higher, fly the full campaigns; `aerohook sim --scenario pick_and_place --runs N` is
# the long one.
export AEROHOOK_MC_RUNS ?= 40
export AEROHOOK_SITL_MC_RUNS ?= 20
pytest: setup
	$(PY) -m pytest -q -n $(PYTEST_WORKERS) --dist loadgroup --no-loadscope-reorder

# The C stages (builds and the tests that need no Python test) run first, JOBS jobs at
# a time: two compilers where each build was one, the second Teensy build of
# teensy-repro beside the others, a failing C stage reported before the long pytest
# run. The same make builds the Python extension and what pytest runs besides the
# SITL and the Teensy image (C stages themselves): the firmware library and the
# fuzzers. So no pytest worker compiles (its builds were one make at a time, the
# other worker waiting on the build lock). -O keeps each stage's output in one piece.
C_STAGES := host-test sitl target target-test teensy-hal-test teensy-check teensy-repro
PYTEST_BUILDS := fwlib fuzz-mavlink dxl-fuzz
test: $(VENV)/.stamp
	$(MAKE) --no-print-directory -j$(JOBS) --output-sync=target ext $(C_STAGES) $(PYTEST_BUILDS)
	$(MAKE) --no-print-directory pytest
	@echo "make test: all stages passed"

# `aerohook sim` flies firmware/src/app through build/host/libah_fw.so
# (firmware/hostlib/app_api.cpp + host/aerohook/sim/sitl.py); the standalone SITL
# binary is built as well.
sim: setup sitl fwlib
	$(VENV)/bin/aerohook sim --duration 10 --out out/sim --no-gui

clean:
	rm -rf $(BUILD) host/aerohook/core/_core*.so host/aerohook/_fastcall*.so host/aerohook/vision/_vis*.so host/aerohook/.core_stamp
