# snailctl: one entry point for every routine task. `make help` lists them.
# Each area keeps its rules in its own fragment; this file holds setup and the aggregates.
SHELL := /bin/bash
ROOT := $(abspath .)
BUILD := $(ROOT)/build
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
PYTEST := $(VENV)/bin/pytest
SNAILCTL := $(VENV)/bin/snailctl

# Debian packages the build and the tests need; `make deps` installs the missing ones when root.
APT_PACKAGES := gcc-avr avr-libc binutils-avr avrdude arduino-core-avr arduino-mk \
                simavr libsimavr-dev libelf-dev clang libclang-rt-14-dev pkg-config python3-venv

.PHONY: help deps venv generate generate-check test demo bench bench-all bench-host clean
help:
	@echo "make demo                 set up and run 'snailctl run --phase T/2 --dry-run'"
	@echo "make test                 set up (Debian packages, .venv) and run every test"
	@echo "make firmware             build build/firmware/snailfw.elf and .hex, print avr-size"
	@echo "make flash PORT=/dev/ttyACM0   upload the firmware to an UNO with avrdude"
	@echo "make hil-demo             run 'snailctl run --phase T/2' on the firmware in simavr"
	@echo "make bench                one table: every measured figure beside its limit (also build/bench.json)"
	@echo "make bench-all            every bench script's own report, one after the other"
	@echo "make figures              draw the paper's figures from a snailsim:// run into docs/figures/"
	@echo "make fuzz [FUZZ_SECONDS=60]   fuzz the firmware's link, dispatcher and player (libFuzzer)"
	@echo "make fuzz-long            10^7 fuzz executions (about 30 min), for docs/reliability.md"
	@echo "make generate             regenerate protocol.h, wire/defs.py, PROTOCOL.md and the golden vectors"
	@echo "make generate-check       fail if any generated file or golden vector is stale"

include firmware/firmware.mk
include emulator/emulator.mk
include tests/fuzz/fuzz.mk
include docs/figures/figures.mk

deps: $(BUILD)/.deps-ok
$(BUILD)/.deps-ok: Makefile
	@mkdir -p $(BUILD)
	@missing=$$(for p in $(APT_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian packages: $$missing"; \
	    (apt-get install -y --no-install-recommends $$missing || (apt-get update && apt-get install -y --no-install-recommends $$missing)) \
	      >$(BUILD)/apt.log 2>&1 || { cat $(BUILD)/apt.log; exit 1; }; \
	  else echo "missing Debian packages (run as root or install them): $$missing"; exit 1; fi; \
	fi
	@mkdir -p $(BUILD) && touch $@

venv: $(VENV)/.installed
$(VENV)/.installed: host/pyproject.toml
	@mkdir -p $(BUILD)
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip >/dev/null
	$(VENV)/bin/pip install --quiet -e 'host[test,plot,fit,optimize]'
	@touch $@

# The generator builds the golden vectors with the checkout's snailctl: it runs in the .venv.
generate: venv
	$(PY) protocol/generate.py

generate-check: venv
	$(PY) protocol/generate.py --check

test: deps venv generate-check firmware-test harness-selftest fuzz-smoke
	$(PYTEST) -q tests

# The toolchain comes first, also under `make -j`.
firmware-test harness-selftest fuzz-smoke firmware harness: | deps

# One table of every figure against its limit, measured in this run (bench/report.py), and build/bench.json.
bench: firmware harness $(FUZZ_BIN) venv
	@$(PY) bench/report.py

bench-all: bench-firmware bench-emulator bench-hil bench-experiment bench-fuzz bench-host bench-design

# The host: snailsim:// speed, a dry run as a whole process, the three start-up ratios (bench/startup.py).
bench-host: venv
	$(PY) bench/snailsim_speed.py

# The optimiser's gaits beside the best cosine-line, and how long each optimisation takes (docs/gaits.md).
.PHONY: bench-design
bench-design: venv
	$(PY) $(ROOT)/bench/gait_design.py

demo: venv
	$(SNAILCTL) run --phase T/2 --dry-run

clean:
	rm -rf build
