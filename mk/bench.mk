# bench.mk — benchmarks: they print figures (median of repeats, instruction counts
# under qemu -icount) and never gate.
#   bench          shared_c on the host and on the Cortex-M7, then `python -m aerohook.bench.dynamics`
#   mavlink-bench  CPU cost of the MAVLink layer on the Cortex-M7
#   dxl-bench      one 200 Hz Dynamixel cycle on the Cortex-M7
#   mission-bench  one Mission::step over a scripted pick-and-place mission
#   sensor-cycle   the real drivers + SensorHub against an in-memory I2C bus: instructions
#                  per driver read, per sensor read cycle and per hub pass (bus time excluded)
#   app-cycle      the flight application's passes on the Cortex-M7

.PHONY: bench mavlink-bench dxl-bench mission-bench sensor-cycle app-cycle

# startup.o and counter.o of the mps2-an500 image, compiled into the bench's folder
# $(1): the folder
define mps2_objs
	@mkdir -p $(1)
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -I$(CTEST_DIR) -c $(MPS2)/startup.c -o $(1)/startup.o
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -I$(CTEST_DIR) -c $(MPS2)/counter.c -o $(1)/counter.o
endef
MPS2_SRC := $(MPS2)/startup.c $(MPS2)/counter.c

# ---------------------------------------------------------------- shared_c
$(TGT)/ah_cbench.elf: $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) $(MPS2_SRC) $(BUILD)/cbench/ah_test_suites.h target
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ishared_c/include -I$(CTEST_DIR) -I$(CTEST_DIR)/bench \
	  -I$(BUILD)/cbench $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) $(MPS2_SRC) $(TGT_LDFLAGS) -o $@
$(BUILD)/host/ah_cbench: $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) $(CTEST_DIR)/ah_test_host.c \
                         $(BUILD)/cbench/ah_test_suites.h
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) -O2 -Ishared_c/include -I$(CTEST_DIR) -I$(CTEST_DIR)/bench -I$(BUILD)/cbench \
	  $(SHARED_SRC) $(CBENCH_SRC) $(CTEST_MAIN) $(CTEST_DIR)/ah_test_host.c -lm -o $@

bench: setup $(BUILD)/host/ah_cbench $(TGT)/ah_cbench.elf
	@echo "== shared_c on the host (ns per call, median) =="
	$(BUILD)/host/ah_cbench
	@echo "== shared_c on the Cortex-M7 under qemu (instructions per call) =="
	timeout 600 $(QEMU) -kernel $(TGT)/ah_cbench.elf
	$(PY) -m aerohook.bench.dynamics

# ---------------------------------------------------------------- MAVLink layer
# (MAV_FW_SRC, MAV_SHARED: mk/fuzz.mk)
MAV_BENCH := $(TGT)/mavlink_bench.elf
$(MAV_BENCH): firmware/bench/mavlink_bench.cpp $(MAV_FW_SRC) $(MAV_SHARED) $(GEN_PARAM_TABLE) $(GEN_PARAM_IDS) \
              $(MPS2_SRC) $(MAV_FW_HDR) | gen
	@mkdir -p $(@D)/mavbench
	for f in $(MAV_SHARED) $(GEN_PARAM_TABLE) $(MPS2_SRC); do \
	  $(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -I$(CTEST_DIR) -c $$f -o $(@D)/mavbench/$$(basename $$f .c).o; done
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) firmware/bench/mavlink_bench.cpp $(MAV_FW_SRC) \
	  $(patsubst %.c,$(@D)/mavbench/%.o,$(notdir $(MAV_SHARED) $(GEN_PARAM_TABLE) $(MPS2_SRC))) \
	  $(TGT_LDFLAGS) -o $@
mavlink-bench: $(MAV_BENCH)
	timeout 120 $(QEMU) -kernel $<

# ---------------------------------------------------------------- Dynamixel cycle
DXL_BENCH := $(TGT)/dxl_cycle_bench.elf
DXL_BENCH_SRC := firmware/bench/dxl_cycle_bench.cpp $(wildcard firmware/src/dynamixel/*.cpp)
$(DXL_BENCH): $(DXL_BENCH_SRC) $(wildcard firmware/src/dynamixel/*.h) $(MPS2_SRC)
	$(call mps2_objs,$(TGT)/dxl_bench)
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ishared_c/include -Ifirmware/src $(DXL_BENCH_SRC) \
	  $(TGT)/dxl_bench/startup.o $(TGT)/dxl_bench/counter.o $(TGT_LDFLAGS) -o $@
dxl-bench: $(DXL_BENCH)
	timeout 120 $(QEMU) -kernel $<

# ---------------------------------------------------------------- pick-and-place mission
MISSION_BENCH := $(TGT)/mission_bench.elf
MISSION_BENCH_SRC := firmware/bench/mission_bench.cpp firmware/src/mission/mission.cpp
$(MISSION_BENCH): $(MISSION_BENCH_SRC) firmware/src/mission/mission.h $(MPS2_SRC)
	$(call mps2_objs,$(TGT)/mission_bench)
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ifirmware/src $(MISSION_BENCH_SRC) \
	  $(TGT)/mission_bench/startup.o $(TGT)/mission_bench/counter.o $(TGT_LDFLAGS) -o $@
mission-bench: $(MISSION_BENCH)
	timeout 120 $(QEMU) -kernel $<

# ---------------------------------------------------------------- sensor read cycle
SENSOR_CYCLE_SRC := $(sort $(wildcard firmware/src/drivers/*.cpp)) firmware/src/sensors/sensor_hub.cpp \
                    firmware/src/hal/i2c.cpp firmware/target/sensor_cycle/sensor_cycle_main.cpp
SENSOR_CYCLE := $(TGT)/sensor_cycle.elf
$(SENSOR_CYCLE): $(SENSOR_CYCLE_SRC) $(MPS2_SRC) \
                 $(shell find firmware/src/drivers firmware/src/sensors firmware/src/hal -name '*.h')
	$(call mps2_objs,$(TGT)/sensor_cycle)
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) -Ifirmware/src $(SENSOR_CYCLE_SRC) \
	  $(TGT)/sensor_cycle/startup.o $(TGT)/sensor_cycle/counter.o $(TGT_LDFLAGS) -o $@
sensor-cycle: $(SENSOR_CYCLE)
	@$(ARM)size $< | tail -n 1 | awk '{printf "sensor_cycle image: text %d data %d bss %d\n", $$1, $$2, $$3}'
	timeout 120 $(QEMU) -kernel $<

# ---------------------------------------------------------------- flight application passes
APP_CYCLE := $(TGT)/app_cycle.elf
$(APP_CYCLE): firmware/target/app_cycle/app_cycle_main.cpp $(MPS2_SRC) target
	$(call mps2_objs,$(TGT)/app_cycle)
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) firmware/target/app_cycle/app_cycle_main.cpp \
	  $(TGT)/app_cycle/startup.o $(TGT)/app_cycle/counter.o $(TGT)/libah_firmware.a $(TGT)/libah_shared.a \
	  $(TGT_LDFLAGS) -o $@
app-cycle: $(APP_CYCLE)
	@$(ARM)size $< | tail -n 1 | awk '{printf "app_cycle image: text %d data %d bss %d\n", $$1, $$2, $$3}'
	timeout 300 $(QEMU) -kernel $<
