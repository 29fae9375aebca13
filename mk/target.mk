# target.mk — the Cortex-M7 cross build (`make target`): shared_c/src/flight as
# libah_shared.a and the portable firmware (minus the Teensy HAL) with the generated
# tables as libah_firmware.a, checked for heap, stdio, exception and RTTI symbols.
# Simulation code (shared_c/src/sim) is not part of the target archives.

.PHONY: target

TGT_SHARED_OBJ := $(patsubst shared_c/src/%.c,$(TGT)/shared_c/%.o,$(SHARED_FLIGHT_SRC))
TGT_FW_OBJ := $(patsubst %.cpp,$(TGT)/%.o,$(FW_SRC))
TGT_GEN_OBJ := $(TGT)/gen/vehicle_default.o $(TGT)/gen/param_table.o
$(TGT)/shared_c/%.o: shared_c/src/%.c $(SHARED_HDR)
	@mkdir -p $(@D)
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -c $< -o $@
$(TGT)/gen/%.o: $(GEN)/%.c $(GEN_PARAM_IDS)
	@mkdir -p $(@D)
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -c $< -o $@
$(TGT)/%.o: %.cpp $(SHARED_HDR) $(FW_HDR) | gen
	@mkdir -p $(@D)
	$(ARM)g++ $(CXXSTD) $(WARN) $(ARM_CPU) $(ARM_OPT) $(INC) -c $< -o $@
$(TGT)/libah_shared.a: $(TGT_SHARED_OBJ)
	rm -f $@ && $(ARM)ar rcs $@ $^
$(TGT)/libah_firmware.a: $(TGT_FW_OBJ) $(TGT_GEN_OBJ)
	rm -f $@ && $(ARM)ar rcs $@ $^
$(TGT_FW_OBJ): $(GEN_PARAM_IDS)
$(TGT)/firmware/src/mavlink/gcs_identity.o: $(GEN_FW_GIT)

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
