# fwlib.mk — the firmware on the host. Both builds compile firmware/src (minus the
# Teensy HAL), the generated tables and every shared_c source (flight and sim):
#   fwlib  build/host/libah_fw.so: + firmware/hostlib (the simulation HAL, the
#          extern "C" surface, the chip models), loaded by Python through cffi
#   sitl   build/sitl/aerohook_sitl: the same + firmware/sitl (UDP and serial links,
#          the board: FlightApp on the simulation HAL fed by the bench or by HIL frames),
#          a standalone binary a ground station or `aerohook hil` talks to

.PHONY: fwlib sitl

# firmware/hostlib is collected recursively: it is organised in subfolders by job
HOSTLIB_SRC := $(sort $(shell find firmware/hostlib -name '*.cpp'))
HOSTLIB_HDR := $(shell find firmware/hostlib -name '*.h')
FWLIB := $(BUILD)/host/libah_fw.so
FWLIB_FW_OBJ := $(patsubst %.cpp,$(BUILD)/fwlib/obj/%.o,$(FW_SRC) $(HOSTLIB_SRC))
FWLIB_OBJ := $(patsubst %.c,$(BUILD)/fwlib/obj/%.o,$(SHARED_SRC) $(GEN_C)) $(FWLIB_FW_OBJ)
# The lockstep SITL runs the firmware, the chip models and the world in this library,
# about 170k instructions per simulated 1 ms: link-time optimisation lets the small
# shared_c helpers (vector algebra, finiteness checks) inline across files, and
# -fno-semantic-interposition lets calls inside the library skip the PLT. Neither changes
# a floating-point result (no -ffast-math; baseline x86-64 has no FMA to contract into).
FWLIB_OPT := $(HOST_OPT) -flto=auto -fno-semantic-interposition
$(BUILD)/fwlib/obj/%.o: %.c $(SHARED_HDR) | gen
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) $(FWLIB_OPT) -fPIC $(INC) -c $< -o $@
$(BUILD)/fwlib/obj/%.o: %.cpp $(SHARED_HDR) $(FW_HDR) $(HOSTLIB_HDR) | gen
	@mkdir -p $(@D)
	$(HOST_CXX) $(CXXSTD) $(WARN) $(FWLIB_OPT) -fPIC $(INC) -c $< -o $@
$(FWLIB): $(FWLIB_OBJ)
	@mkdir -p $(@D)
	$(HOST_CXX) $(FWLIB_OPT) -fPIC -shared $^ -lm -o $@.tmp.$$$$ && mv -f $@.tmp.$$$$ $@  # atomic: loaders never see half a file
fwlib: $(FWLIB)

SITL_SRC := $(sort $(shell find firmware/sitl -name '*.cpp'))
SITL_HDR := $(shell find firmware/sitl -name '*.h')
SITL_BIN := $(BUILD)/sitl/aerohook_sitl
SITL_FW_OBJ := $(patsubst %.cpp,$(BUILD)/sitl/obj/%.o,$(FW_SRC) $(HOSTLIB_SRC) $(SITL_SRC))
SITL_OBJ := $(patsubst %.c,$(BUILD)/sitl/obj/%.o,$(SHARED_SRC) $(GEN_C)) $(SITL_FW_OBJ)
$(BUILD)/sitl/obj/%.o: %.c $(SHARED_HDR) | gen
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) $(HOST_OPT) $(INC) -c $< -o $@
$(BUILD)/sitl/obj/%.o: %.cpp $(SHARED_HDR) $(FW_HDR) $(HOSTLIB_HDR) $(SITL_HDR) | gen
	@mkdir -p $(@D)
	$(HOST_CXX) $(CXXSTD) $(WARN) $(HOST_OPT) $(INC) -Ifirmware/hostlib -c $< -o $@
$(SITL_BIN): $(SITL_OBJ)
	$(HOST_CXX) $^ -lm -o $@.tmp.$$$$ && mv -f $@.tmp.$$$$ $@  # atomic: a running test never execs half a file
# the stage boots it too: 2 simulated s on the bench, flat out; a module that refuses its
# set-up exits 1 (the tests in tests/firmware/sitl and tests/host/sitl fly and talk to it)
sitl: $(SITL_BIN)
	@$(SITL_BIN) 2 | tail -1
	@echo "built $(SITL_BIN)"

# Every firmware object can see mav::Node (its Params array is AH_PARAM_COUNT long) or
# the AH_PARAM_* indices (the flight application reads the gains through them): all
# rebuild when the parameter table changes. AUTOPILOT_VERSION carries the commit.
$(FWLIB_FW_OBJ) $(SITL_FW_OBJ): $(GEN_PARAM_IDS)
$(BUILD)/fwlib/obj/firmware/src/mavlink/gcs_identity.o $(BUILD)/sitl/obj/firmware/src/mavlink/gcs_identity.o: $(GEN_FW_GIT)
