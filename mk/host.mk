# host.mk — the Python side and the C core on the host: the venv, the cffi extension
# aerohook._core (every shared_c source, flight and sim) and the C unit tests of
# shared_c under ASan/UBSan.

.PHONY: setup ext host-test

$(VENV)/.stamp: pyproject.toml setup.py
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]"
	@touch $@

setup: $(VENV)/.stamp ext

# rebuild aerohook.core._core, aerohook._fastcall and aerohook.vision._vis in place when
# their C changes (the editable install points at host/aerohook, so this is all it needs)
ext: $(VENV)/.stamp host/aerohook/.core_stamp
host/aerohook/.core_stamp: $(SHARED_SRC) $(SHARED_HDR) host/aerohook/core/_build_core.py $(wildcard host/aerohook/_fastcall*.[ch]) \
                           $(wildcard host/aerohook/vision/csrc/*.[ch])
	$(PY) setup.py -q build_ext --inplace >/dev/null
	@touch $@

HOST_CTEST := $(BUILD)/host/ah_ctest
$(HOST_CTEST): $(SHARED_SRC) $(SHARED_HDR) $(CTEST_SRC) $(CTEST_MAIN) $(CTEST_DIR)/ah_test_host.c \
               $(CTEST_DIR)/ah_test.h $(BUILD)/ctest/ah_test_suites.h $(VECTORS_STAMP)
	@mkdir -p $(@D)
	$(HOST_CC) $(CSTD) $(WARN) $(HOST_OPT) $(SANITIZE) \
	  -Ishared_c/include -I$(CTEST_DIR) -I$(BUILD)/ctest -I$(BUILD)/vectors \
	  $(SHARED_SRC) $(CTEST_SRC) $(CTEST_MAIN) $(CTEST_DIR)/ah_test_host.c -lm -o $@

host-test: $(HOST_CTEST)
	$(HOST_CTEST)
