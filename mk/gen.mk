# gen.mk — generated code every firmware build compiles in: the MAVLink C headers
# (mavgen over firmware/mavlink/aerohook.xml), the default vehicle and the tunable-
# parameter table (both from params.toml), the commit for AUTOPILOT_VERSION, and the
# reference vectors the C tests read.

PARAMS_TOML := host/aerohook/data/params.toml
GEN_PARAMS := $(GEN)/vehicle_default.c
# the firmware's tunable-parameter table: the [[tunable]] section of params.toml
GEN_PARAM_TABLE := $(GEN)/param_table.c
GEN_PARAM_IDS := $(GEN)/param_ids.h
# the commit's first 8 hex digits for AUTOPILOT_VERSION (gcs_identity.cpp)
GEN_FW_GIT := $(GEN)/fw_git.h
GEN_C := $(GEN_PARAMS) $(GEN_PARAM_TABLE)
MAVLINK_STAMP := $(MAVLINK)/.stamp
VECTORS_STAMP := $(BUILD)/vectors/.stamp

.PHONY: mavlink gen fw-git-check

$(MAVLINK_STAMP): firmware/mavlink/aerohook.xml tools/gen_mavlink.py | $(VENV)/.stamp
	rm -rf $(MAVLINK)
	$(PY) tools/gen_mavlink.py $(MAVLINK) >/dev/null
	@touch $@
mavlink: $(MAVLINK_STAMP)

$(GEN_PARAMS): $(PARAMS_TOML) tools/gen_params_c.py host/aerohook/vehicle_fields.py
	$(PYTHON) tools/gen_params_c.py $< $@

# the controller's default gains, from the flight tunables of params.toml: kept in the
# tree (every shared_c build sees it as a header), rewritten when the file changes
shared_c/include/aerohook/ah_control_defaults.h: $(PARAMS_TOML) tools/gen_params_c.py
	$(PYTHON) tools/gen_params_c.py --gains $< $@

$(GEN_PARAM_TABLE) $(GEN_PARAM_IDS) &: $(PARAMS_TOML) tools/gen_param_table.py
	$(PYTHON) tools/gen_param_table.py $< $(GEN)

# rewritten only when the commit changes, so nothing else rebuilds
FW_GIT_HASH := $(shell git rev-parse HEAD 2>/dev/null | cut -c1-8)
$(GEN_FW_GIT): fw-git-check
	@:
fw-git-check:
	@mkdir -p $(GEN)
	@# one shell, a temporary of its own: teensy-repro's make runs this beside the outer one
	@tmp=$(GEN_FW_GIT).tmp.$$$$; echo '#define AH_FW_GIT_HASH "$(or $(FW_GIT_HASH),00000000)"' > $$tmp; \
	  cmp -s $$tmp $(GEN_FW_GIT) || mv -f $$tmp $(GEN_FW_GIT); rm -f $$tmp

gen: $(GEN_PARAMS) $(GEN_PARAM_TABLE) $(GEN_PARAM_IDS) $(GEN_FW_GIT) $(MAVLINK_STAMP)

$(VECTORS_STAMP): $(wildcard tests/vectors/*.py) $(wildcard tests/helpers/est_reference.py) | $(VENV)/.stamp
	$(PY) tests/vectors/write_c_headers.py $(BUILD)/vectors
	@touch $@

# the C test runner's suite list (one AH_SUITE per test_NAME.c / bench_NAME.c)
$(BUILD)/ctest/ah_test_suites.h: $(CTEST_SRC)
	@mkdir -p $(@D)
	@echo '#define AH_TEST_SUITES $(foreach s,$(CTEST_SUITES),AH_SUITE($(s)))' > $@
$(BUILD)/cbench/ah_test_suites.h: $(CBENCH_SRC)
	@mkdir -p $(@D)
	@echo '#define AH_TEST_SUITES $(foreach s,$(CBENCH_SUITES),AH_SUITE($(s)))' > $@
