# fuzz.mk — fuzzers under ASan/UBSan on the host.
#   fuzz-mavlink  the firmware's MAVLink receive path fed random bytes, truncated and
#                 bit-flipped frames (tests/test_mavlink_fuzz.py runs it)
#   dxl-fuzz      the Dynamixel Protocol 2.0 status parser fed 1,000,000 random,
#                 bit-flipped and valid bytes (tests/test_dynamixel_fuzz.py runs it)

.PHONY: fuzz-mavlink dxl-fuzz

# the MAVLink layer and the shared_c modules it calls (frame changes)
MAV_FW_SRC := $(sort $(wildcard firmware/src/mavlink/*.cpp firmware/src/comm/*.cpp))
MAV_FW_HDR := $(shell find firmware/src/mavlink firmware/src/comm -name '*.h')
MAV_SHARED := $(filter %/ah_rotation.c %/ah_math.c,$(SHARED_FLIGHT_SRC))

FUZZ_MAV := $(BUILD)/fuzz/fuzz_mavlink_rx
$(FUZZ_MAV): firmware/fuzz/fuzz_mavlink_rx.cpp $(MAV_FW_SRC) $(MAV_SHARED) $(GEN_PARAM_TABLE) $(GEN_PARAM_IDS) \
             $(MAV_FW_HDR) | gen
	@mkdir -p $(@D)
	for f in $(MAV_SHARED) $(GEN_PARAM_TABLE); do \
	  $(HOST_CC) $(CSTD) $(WARN) -O1 -g $(SANITIZE) $(INC) -c $$f -o $(@D)/$$(basename $$f .c).o; done
	$(HOST_CXX) $(CXXSTD) $(WARN) -O1 -g $(SANITIZE) $(INC) \
	  firmware/fuzz/fuzz_mavlink_rx.cpp $(MAV_FW_SRC) \
	  $(patsubst %.c,$(@D)/%.o,$(notdir $(MAV_SHARED) $(GEN_PARAM_TABLE))) -lm -o $@
fuzz-mavlink: $(FUZZ_MAV)

FUZZ_DXL := $(BUILD)/fuzz/dxl_status_fuzz
FUZZ_DXL_SRC := firmware/fuzz/dxl_status_fuzz.cpp firmware/src/dynamixel/dxl_protocol.cpp
$(FUZZ_DXL): $(FUZZ_DXL_SRC) firmware/src/dynamixel/dxl_protocol.h
	@mkdir -p $(@D)
	$(HOST_CXX) $(CXXSTD) $(WARN) -O1 -g $(SANITIZE) -Ishared_c/include -Ifirmware/src $(FUZZ_DXL_SRC) -o $@
dxl-fuzz: $(FUZZ_DXL)
