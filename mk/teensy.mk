# teensy.mk — the flashable Teensy 4.0 image (`make teensy`), built from PJRC's
# Teensyduino core, Wire and EEPROM exactly as PJRC ships them, our Teensy HAL
# (firmware/src/hal/teensy), the portable firmware and shared_c.
#
#   make teensy                    build/teensy/firmware.{elf,hex,map} + memory report
#   make teensy TEENSY_ROOT=DIR    use another copy of the core (DIR/cores/teensy4 and
#                                  DIR/libraries/{Wire,EEPROM}: PlatformIO's
#                                  framework-arduinoteensy package has this layout)
#   make teensy-check              the image checks CI runs (application linked,
#                                  no heap, stack room, no shared_c/src/sim symbol)
#   make teensy-flags              the compiler flags, one per line (platformio.ini
#                                  is compared against them by a test)
#
# The third-party code is compiled with the core's own flags and included as
# system headers (-isystem), so its warnings never fail our -Werror build; our own
# files keep -Wall -Wextra -Werror.

# Where the core lives: an explicit TEENSY_ROOT, else the first of these that holds
# the core (a third_party folder next to the checkout, PlatformIO's package;
# docs/bringup.md).
TEENSY_SEARCH := ../shared/third_party/teensy $(HOME)/.platformio/packages/framework-arduinoteensy
TEENSY_ROOT ?= $(firstword $(foreach d,$(TEENSY_SEARCH),$(if $(wildcard $(d)/cores/teensy4/imxrt1062.ld),$(d))))
TEENSY_CORE := $(TEENSY_ROOT)/cores/teensy4
TEENSY_LIBS := $(TEENSY_ROOT)/libraries
TEENSY_LD := $(TEENSY_CORE)/imxrt1062.ld
TNY ?= $(BUILD)/teensy

# Flags: mk/teensy_flags.txt, which PlatformIO's [env:teensy40] reads as well.
TEENSY_FLAGS_FILE := mk/teensy_flags.txt
teensy_flags = $(shell sed -n 's/^$(1):[[:space:]]*//p' $(TEENSY_FLAGS_FILE))
TEENSY_DEFS := $(call teensy_flags,core_defines) $(call teensy_flags,own_defines)
TEENSY_CPU := $(call teensy_flags,cpu)
TEENSY_OPT := $(call teensy_flags,opt)
TEENSY_CXX_CORE := $(call teensy_flags,core_cxx)
TEENSY_CXX_OWN := $(call teensy_flags,own_cxx)
TEENSY_C_OWN := $(call teensy_flags,own_c)
TEENSY_WARN := $(call teensy_flags,own_warn)
TEENSY_SYS := -isystem $(TEENSY_CORE) -isystem $(TEENSY_LIBS)/Wire -isystem $(TEENSY_LIBS)/EEPROM
TEENSY_LDFLAGS := $(TEENSY_CPU) $(call teensy_flags,link) -T$(TEENSY_LD) -Wl,-Map=$(TNY)/firmware.map
TEENSY_LIBS_LD := $(call teensy_flags,libs)

# third-party sources (the core's C, C++ and assembly, Wire, EEPROM)
TEENSY_CORE_SRC = $(sort $(wildcard $(TEENSY_CORE)/*.c $(TEENSY_CORE)/*.cpp $(TEENSY_CORE)/*.S))
TEENSY_LIB_SRC = $(sort $(wildcard $(TEENSY_LIBS)/Wire/*.cpp $(TEENSY_LIBS)/EEPROM/*.cpp))
TEENSY_CORE_OBJ = $(patsubst $(TEENSY_ROOT)/%,$(TNY)/core/%.o,$(TEENSY_CORE_SRC) $(TEENSY_LIB_SRC))
# our sources: the Teensy HAL (the only Arduino code), the portable firmware, the
# flight half of shared_c
TEENSY_HAL_SRC := $(sort $(wildcard firmware/src/hal/teensy/*.cpp))
TEENSY_OWN_OBJ := $(patsubst %.cpp,$(TNY)/own/%.o,$(TEENSY_HAL_SRC) $(FW_SRC)) \
                  $(patsubst %.c,$(TNY)/own/%.o,$(SHARED_FLIGHT_SRC)) \
                  $(TNY)/own/gen/vehicle_default.o $(TNY)/own/gen/param_table.o

.PHONY: teensy teensy-check teensy-flags teensy-root teensy-repro
teensy-root:
	@if [ -z "$(TEENSY_ROOT)" ] || [ ! -f "$(TEENSY_LD)" ]; then \
	  echo "make teensy: no Teensyduino core found (looked for cores/teensy4/imxrt1062.ld in: $(or $(TEENSY_ROOT),$(TEENSY_SEARCH)))."; \
	  echo "  Point TEENSY_ROOT at a folder with cores/teensy4 and libraries/{Wire,EEPROM}, e.g."; \
	  echo "  make teensy TEENSY_ROOT=~/.platformio/packages/framework-arduinoteensy"; exit 2; fi

TEENSY_CORE_DEFS := $(call teensy_flags,core_defines)
$(TNY)/core/%.c.o: $(TEENSY_ROOT)/%.c $(TEENSY_FLAGS_FILE) | teensy-root
	@mkdir -p $(@D)
	$(ARM)gcc $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_CORE_DEFS) -I$(TEENSY_CORE) -w -c $< -o $@
$(TNY)/core/%.cpp.o: $(TEENSY_ROOT)/%.cpp $(TEENSY_FLAGS_FILE) | teensy-root
	@mkdir -p $(@D)
	$(ARM)g++ $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_CORE_DEFS) $(TEENSY_CXX_CORE) -I$(TEENSY_CORE) \
	  -I$(TEENSY_LIBS)/Wire -I$(TEENSY_LIBS)/EEPROM -w -c $< -o $@
$(TNY)/core/%.S.o: $(TEENSY_ROOT)/%.S $(TEENSY_FLAGS_FILE) | teensy-root
	@mkdir -p $(@D)
	$(ARM)gcc $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_CORE_DEFS) -x assembler-with-cpp -I$(TEENSY_CORE) -c $< -o $@
$(TNY)/libteensy_core.a: $(TEENSY_CORE_OBJ)
	rm -f $@ && $(ARM)ar rcsD $@ $^

TEENSY_OWN_HDR := $(TEENSY_FLAGS_FILE) $(SHARED_HDR) $(shell find firmware/src -name '*.h' 2>/dev/null)
$(TNY)/own/firmware/src/hal/teensy/%.o: firmware/src/hal/teensy/%.cpp $(TEENSY_OWN_HDR) | gen teensy-root
	@mkdir -p $(@D)
	$(ARM)g++ $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_DEFS) $(TEENSY_CXX_OWN) $(TEENSY_WARN) $(INC) $(TEENSY_SYS) -c $< -o $@
$(TNY)/own/%.o: %.cpp $(TEENSY_OWN_HDR) $(GEN_PARAM_IDS) | gen
	@mkdir -p $(@D)
	$(ARM)g++ $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_DEFS) $(TEENSY_CXX_OWN) $(TEENSY_WARN) $(INC) -c $< -o $@
$(TNY)/own/%.o: %.c $(SHARED_HDR) | gen
	@mkdir -p $(@D)
	$(ARM)gcc $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_DEFS) $(TEENSY_C_OWN) $(TEENSY_WARN) $(INC) -c $< -o $@
$(TNY)/own/gen/%.o: $(GEN)/%.c $(GEN_PARAM_IDS)
	@mkdir -p $(@D)
	$(ARM)gcc $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_DEFS) $(TEENSY_C_OWN) $(TEENSY_WARN) $(INC) -c $< -o $@

# AUTOPILOT_VERSION carries the commit (gen/fw_git.h): rebuilt when the commit changes
$(TNY)/own/firmware/src/mavlink/gcs_identity.o: $(GEN_FW_GIT)

# The core's objects go in as an archive after ours, as Arduino links them: only what
# the application pulls in (and the startup code it references) is kept.
$(TNY)/firmware.elf: $(TEENSY_OWN_OBJ) $(TNY)/libteensy_core.a $(TEENSY_LD)
	$(ARM)g++ $(TEENSY_LDFLAGS) -o $@.tmp $(TEENSY_OWN_OBJ) $(TNY)/libteensy_core.a $(TEENSY_LIBS_LD)
	mv -f $@.tmp $@
$(TNY)/firmware.hex: $(TNY)/firmware.elf
	$(ARM)objcopy -O ihex -R .eeprom $< $@

teensy: $(TNY)/firmware.hex
	@PYTHONPATH=host $(PY) -m aerohook.board.teensy_image report $(TNY)/firmware.elf

# What CI checks on the image (aerohook.board.teensy_image check): setup/loop and
# HardwareSerialIMXRT linked (with --gc-sections they vanish unless the core's
# main() runs the application), no malloc/operator new, RAM1 stack >= 256 KiB,
# and the hex is a Teensy 4.0 image.
teensy-check: teensy teensy-sim-check
	@PYTHONPATH=host $(PY) -m aerohook.board.teensy_image check $(TNY)/firmware.elf --hex $(TNY)/firmware.hex

# No simulation code in the image: the sim objects are compiled with the image's own
# flags (never linked) and none of their global symbols may be defined in firmware.elf
# (tools/check_sim_symbols.py; tests/firmware/test_no_sim_in_firmware.py).
TEENSY_SIM_OBJ := $(patsubst %.c,$(TNY)/own/%.o,$(SHARED_SIM_SRC))
.PHONY: teensy-sim-check
teensy-sim-check: $(TNY)/firmware.elf $(TEENSY_SIM_OBJ)
	@$(PYTHON) tools/check_sim_symbols.py --nm $(ARM)nm $(TNY)/firmware.elf $(TEENSY_SIM_OBJ)

# Two clean builds give the same image: a second one from scratch in another folder,
# compared byte for byte (nothing in the image depends on the time or the folder).
teensy-repro: teensy
	rm -rf $(BUILD)/teensy-repro
	$(MAKE) --no-print-directory -s teensy TNY=$(BUILD)/teensy-repro >/dev/null
	cmp $(TNY)/firmware.hex $(BUILD)/teensy-repro/firmware.hex
	@echo "teensy-repro: two clean builds give the same firmware.hex ($$(sha256sum < $(TNY)/firmware.hex | cut -c1-16))"

teensy-flags:
	@echo "core_c: $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_CORE_DEFS)"
	@echo "core_cxx: $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_CORE_DEFS) $(TEENSY_CXX_CORE)"
	@echo "own_c: $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_DEFS) $(TEENSY_C_OWN) $(TEENSY_WARN)"
	@echo "own_cxx: $(TEENSY_CPU) $(TEENSY_OPT) $(TEENSY_DEFS) $(TEENSY_CXX_OWN) $(TEENSY_WARN)"
	@echo "link: $(TEENSY_LDFLAGS) $(TEENSY_LIBS_LD)"

# The Teensy HAL's own logic on the host (ASan/UBSan) against a stand-in of the
# Teensyduino API (tests/firmware/teensy_api): every Wire result code, the UART
# set-up of the radio and servo bus.
TEENSY_HAL_TEST := $(BUILD)/host/teensy_hal_test
TEENSY_HAL_TEST_SRC := tests/firmware/teensy_hal_test.cpp tests/firmware/teensy_api/teensy_api.cpp \
                       firmware/src/hal/teensy/i2c_teensy.cpp firmware/src/hal/teensy/teensy_uart.cpp firmware/src/hal/i2c.cpp
$(TEENSY_HAL_TEST): $(TEENSY_HAL_TEST_SRC) $(wildcard tests/firmware/teensy_api/*.h) $(shell find firmware/src/hal -name '*.h')
	@mkdir -p $(@D)
	$(HOST_CXX) -std=gnu++17 -fno-exceptions -fno-rtti $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all \
	  -Itests/firmware/teensy_api -Ifirmware/src -Ishared_c/include $(TEENSY_HAL_TEST_SRC) -o $@
.PHONY: teensy-hal-test
teensy-hal-test: $(TEENSY_HAL_TEST)
	$(TEENSY_HAL_TEST)
