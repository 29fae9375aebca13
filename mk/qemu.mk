# qemu.mk — the shared_c C unit tests on the Cortex-M7 (`make target-test`): linked
# for qemu's mps2-an500 (newlib semihosting) and run with -icount. The tests cover
# the whole core, so the image links shared_c/src/sim as well (it is a test image,
# not the firmware).

.PHONY: target-test

$(TGT)/ah_ctest.elf: $(SHARED_SRC) $(CTEST_SRC) $(CTEST_MAIN) $(MPS2)/startup.c $(MPS2)/counter.c \
                     $(BUILD)/ctest/ah_test_suites.h $(VECTORS_STAMP) target
	$(ARM)gcc $(CSTD) $(WARN) $(ARM_CPU) -O2 -ffunction-sections -fdata-sections \
	  -Ishared_c/include -I$(CTEST_DIR) -I$(BUILD)/ctest -I$(BUILD)/vectors \
	  $(SHARED_SRC) $(CTEST_SRC) $(CTEST_MAIN) $(MPS2)/startup.c $(MPS2)/counter.c $(TGT_LDFLAGS) -o $@
target-test: $(TGT)/ah_ctest.elf
	@$(ARM)size $< | tail -n 1 | awk '{printf "target test image: text %d data %d bss %d\n", $$1, $$2, $$3}'
	timeout 600 $(QEMU) -kernel $<
