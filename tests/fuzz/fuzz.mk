# libFuzzer target over snailfw's link + dispatcher + player (tests/fuzz/fuzz_device.cpp).
# Included by the top-level Makefile (ROOT, BUILD defined there); reuses firmware.mk's FW_CORE.
#   make fuzz                  fuzz for FUZZ_SECONDS (60) from the committed corpus; new inputs go
#                              to build/fuzz/corpus, merged into tests/fuzz/corpus only with FUZZ_MERGE=1
#   make fuzz-smoke            replay every corpus file, then fuzz FUZZ_SMOKE_SECONDS (12); part of make test
#   make bench-fuzz            the fuzzer's speed (exec/s wall and per CPU second, 50,000 runs)
#   make fuzz-long             FUZZ_LONG_RUNS (10^7) executions from the committed corpus, seed 1
#                              (about 30 min on one core); log in build/fuzz/long.log
#   make fuzz-coverage         line coverage of the firmware core by the committed corpus and, when
#                              present, fuzz-long's (llvm-cov over a profiling build of the target)
#   make fuzz-seeds            regenerate the seed-* files of the corpus from protocol/vectors
#   make fuzz-repro INPUT=f    run one input (a crash file) and say which check failed
# corpus/seed-* come from make_seeds.py; corpus/regress-* are the minimal inputs of bugs found.
FUZZ_DIR := $(ROOT)/tests/fuzz
FUZZ_BUILD := $(BUILD)/fuzz
FUZZ_BIN := $(FUZZ_BUILD)/fuzz_device
FUZZ_CORPUS := $(FUZZ_DIR)/corpus
FUZZ_SECONDS ?= 60
FUZZ_SMOKE_SECONDS ?= 12
FUZZ_MERGE ?= 0
FUZZ_LONG_RUNS ?= 10000000
# Inputs of at most 1 KB in the long run (a whole upload and its ops fit): longer ones made the
# executions 3 x slower as the corpus grew, with no coverage they alone reach.
FUZZ_LONG_MAX_LEN ?= 1024
# Extra -D flags for the target build (e.g. -DSNAILFW_TEST_HOOKS).
FUZZ_DEFS ?=
FUZZ_FW_SRC := $(or $(FW_SKETCH),$(ROOT)/firmware/snailfw)
FUZZ_FW_CORE := $(or $(FW_CORE),crc cobs link table player next_frame store device)
FUZZ_SRCS := $(FUZZ_DIR)/fuzz_device.cpp $(FUZZ_DIR)/ref_model.cpp $(FUZZ_DIR)/ref_wire.cpp \
             $(FUZZ_DIR)/ref_store.cpp \
             $(patsubst %,$(FUZZ_FW_SRC)/%.cpp,$(FUZZ_FW_CORE))
FUZZ_CXX := clang++
FUZZ_CXXFLAGS := -std=gnu++14 -g -O1 -Wall -Wextra -Werror \
                 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
# Comparison tracing (trace-cmp) only where it guides the fuzzer to inputs: the firmware's
# receiver, dispatcher, tables and store. The per-frame player loop, the CRC loops, the reference
# model and the harness keep their edge counters but not trace-cmp: those hooks were 60-75% of the
# time and compare nothing an input controls there (the harness's tick loop has no coverage at
# all, see fuzz_device.cpp).
FUZZ_NO_CMP := $(FUZZ_FW_SRC)/player.cpp $(FUZZ_FW_SRC)/next_frame.cpp $(FUZZ_FW_SRC)/crc.cpp $(FUZZ_DIR)/fuzz_device.cpp \
               $(FUZZ_DIR)/ref_model.cpp $(FUZZ_DIR)/ref_wire.cpp $(FUZZ_DIR)/ref_store.cpp
FUZZ_RUN_FLAGS := -max_len=4096 -timeout=10 -dict=$(FUZZ_DIR)/fuzz_device.dict \
                  -artifact_prefix=$(FUZZ_BUILD)/ -print_final_stats=1

.PHONY: fuzz fuzz-smoke fuzz-long fuzz-coverage fuzz-seeds fuzz-repro bench-fuzz FUZZ_ALWAYS

# Rebuild when FUZZ_DEFS changes.
$(FUZZ_BUILD)/defs: FUZZ_ALWAYS
	@mkdir -p $(@D)
	@echo '$(FUZZ_DEFS)' | cmp -s - $@ || echo '$(FUZZ_DEFS)' > $@
FUZZ_ALWAYS:

FUZZ_OBJS := $(patsubst %.cpp,$(FUZZ_BUILD)/obj/%.o,$(notdir $(FUZZ_SRCS)))
FUZZ_DEPS := $(FUZZ_DIR)/ref_model.h $(wildcard $(FUZZ_FW_SRC)/*.h) $(FUZZ_DIR)/fuzz.mk $(FUZZ_BUILD)/defs

$(FUZZ_BUILD)/obj/%.o: $(FUZZ_DIR)/%.cpp $(FUZZ_DEPS)
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_CXXFLAGS) $(if $(filter $<,$(FUZZ_NO_CMP)),-fno-sanitize-coverage=trace-cmp) $(FUZZ_DEFS) -I$(FUZZ_FW_SRC) -I$(FUZZ_DIR) -c $< -o $@

$(FUZZ_BUILD)/obj/%.o: $(FUZZ_FW_SRC)/%.cpp $(FUZZ_DEPS)
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_CXXFLAGS) $(if $(filter $<,$(FUZZ_NO_CMP)),-fno-sanitize-coverage=trace-cmp) $(FUZZ_DEFS) -I$(FUZZ_FW_SRC) -I$(FUZZ_DIR) -c $< -o $@

$(FUZZ_BIN): $(FUZZ_OBJS)
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_CXXFLAGS) $(FUZZ_OBJS) -o $@

fuzz: $(FUZZ_BIN)
	@mkdir -p $(FUZZ_BUILD)/corpus
	$(FUZZ_BIN) $(FUZZ_RUN_FLAGS) -max_total_time=$(FUZZ_SECONDS) $(FUZZ_BUILD)/corpus $(FUZZ_CORPUS)
	@if [ "$(FUZZ_MERGE)" = 1 ]; then \
	  $(FUZZ_BIN) -merge=1 -max_len=4096 $(FUZZ_CORPUS) $(FUZZ_BUILD)/corpus; \
	fi

FUZZ_CORPUS_FILES = $(sort $(wildcard $(FUZZ_CORPUS)/*))
fuzz-smoke: $(FUZZ_BIN)
	@rm -rf $(FUZZ_BUILD)/smoke && mkdir -p $(FUZZ_BUILD)/smoke
	@$(FUZZ_BIN) -artifact_prefix=$(FUZZ_BUILD)/ $(FUZZ_CORPUS_FILES) >$(FUZZ_BUILD)/replay.log 2>&1 \
	  || { grep -E "^Running|check failed|runtime error|ERROR" $(FUZZ_BUILD)/replay.log | tail -5; \
	       echo "fuzz-smoke: a corpus file fails (log: $(FUZZ_BUILD)/replay.log)"; exit 1; }
	@echo "fuzz-smoke: replayed $(words $(FUZZ_CORPUS_FILES)) corpus files"
	@$(FUZZ_BIN) $(FUZZ_RUN_FLAGS) -max_total_time=$(FUZZ_SMOKE_SECONDS) $(FUZZ_BUILD)/smoke $(FUZZ_CORPUS) \
	  >$(FUZZ_BUILD)/smoke.log 2>&1 \
	  || { grep -E "check failed|runtime error|ERROR|SUMMARY|Test unit written" $(FUZZ_BUILD)/smoke.log; \
	       echo "fuzz-smoke: found a failing input (make fuzz-repro INPUT=...; log: $(FUZZ_BUILD)/smoke.log)"; exit 1; }
	@grep -E "^stat::(number_of_executed_units|average_exec_per_sec)" $(FUZZ_BUILD)/smoke.log | sed 's/^/fuzz-smoke: /'

fuzz-long: $(FUZZ_BIN)
	@rm -rf $(FUZZ_BUILD)/long && mkdir -p $(FUZZ_BUILD)/long/corpus
	@cp $(FUZZ_BIN) $(FUZZ_BUILD)/long/fuzz_device  # its own copy: builds may go on meanwhile
	@echo "fuzz-long: $(FUZZ_LONG_RUNS) executions, log in $(FUZZ_BUILD)/long.log"
	@$(FUZZ_BUILD)/long/fuzz_device $(FUZZ_RUN_FLAGS) -max_len=$(FUZZ_LONG_MAX_LEN) -seed=1 -runs=$(FUZZ_LONG_RUNS) $(FUZZ_BUILD)/long/corpus $(FUZZ_CORPUS) \
	  >$(FUZZ_BUILD)/long.log 2>&1 \
	  || { grep -E "check failed|runtime error|ERROR|SUMMARY|Test unit written" $(FUZZ_BUILD)/long.log; \
	       echo "fuzz-long: found a failing input (make fuzz-repro INPUT=...)"; exit 1; }
	@grep -E "^#[0-9]+ +DONE" $(FUZZ_BUILD)/long.log | sed 's/^/fuzz-long: /'
	@grep -E "^stat::" $(FUZZ_BUILD)/long.log | sed 's/^/fuzz-long: /'

# The fuzzer's executions per wall and per CPU second over 50,000 runs from the committed corpus.
bench-fuzz: $(FUZZ_BIN) venv
	@$(PY) $(ROOT)/bench/firmware_fuzz_speed.py --bin $(FUZZ_BIN)

FUZZ_COV_BIN := $(FUZZ_BUILD)/fuzz_device_cov
$(FUZZ_COV_BIN): $(FUZZ_SRCS) $(FUZZ_DEPS)
	@mkdir -p $(@D)
	$(FUZZ_CXX) -std=gnu++14 -g -O1 -fsanitize=fuzzer -fprofile-instr-generate -fcoverage-mapping $(FUZZ_DEFS) \
	  -I$(FUZZ_FW_SRC) -I$(FUZZ_DIR) $(FUZZ_SRCS) -o $@

fuzz-coverage: $(FUZZ_COV_BIN)
	@rm -f $(FUZZ_BUILD)/cov.profraw
	@LLVM_PROFILE_FILE=$(FUZZ_BUILD)/cov.profraw $(FUZZ_COV_BIN) -runs=0 $(FUZZ_CORPUS) \
	  $(wildcard $(FUZZ_BUILD)/long/corpus) >$(FUZZ_BUILD)/cov.log 2>&1
	@llvm-profdata merge -sparse $(FUZZ_BUILD)/cov.profraw -o $(FUZZ_BUILD)/cov.profdata
	@llvm-cov report $(FUZZ_COV_BIN) -instr-profile=$(FUZZ_BUILD)/cov.profdata \
	  $(patsubst %,$(FUZZ_FW_SRC)/%.cpp,$(FUZZ_FW_CORE)) | sed 's|$(FUZZ_FW_SRC)/||'

fuzz-seeds: venv
	$(PY) $(FUZZ_DIR)/make_seeds.py $(FUZZ_CORPUS)

fuzz-repro: $(FUZZ_BIN)
	@test -n "$(INPUT)" || { echo "usage: make fuzz-repro INPUT=build/fuzz/crash-..."; exit 2; }
	$(FUZZ_BIN) $(INPUT)
