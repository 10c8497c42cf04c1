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
                simavr libsimavr-dev libelf-dev clang libclang-rt-14-dev pkg-config python3-venv \
                chromium-headless-shell

.PHONY: help deps venv lock generate generate-check test demo bench bench-all bench-host clean
help:
	@echo "make demo                 set up and run 'snailctl run --phase T/2 --dry-run'"
	@echo "make test                 set up (Debian packages, .venv) and run every test"
	@echo "make lock                 refresh host/constraints.txt, the versions make venv installs"
	@echo "make firmware             build build/firmware/snailfw.elf and .hex, print avr-size"
	@echo "make flash PORT=/dev/ttyACM0   upload the firmware to an UNO with avrdude"
	@echo "make firmware-package     refresh the committed snailfw.hex and .json in host/snailctl/firmware/"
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

# The .venv holds the versions the tests were run with: host/constraints.txt, which `make lock` writes.
LOCK := $(ROOT)/host/constraints.txt
EXTRAS := test,plot,fit,optimize,video,parquet,serve,record
venv: $(VENV)/.installed
$(VENV)/.installed: host/pyproject.toml $(LOCK)
	@mkdir -p $(BUILD)
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -c $(LOCK) --upgrade pip >/dev/null
	$(VENV)/bin/pip install --quiet -c $(LOCK) -e 'host[$(EXTRAS)]'
	@touch $@

# The newest versions pip picks for host[test,plot,fit,optimize,video] (pytest-xdist is in `test`), frozen from a
# fresh venv; commit the result, and every `make venv` from then on installs exactly those.
LOCK_VENV := $(BUILD)/lock-venv
lock:
	@rm -rf $(LOCK_VENV) && mkdir -p $(BUILD)
	python3 -m venv $(LOCK_VENV)
	$(LOCK_VENV)/bin/pip install --quiet --upgrade pip >/dev/null
	$(LOCK_VENV)/bin/pip install --quiet './host[$(EXTRAS)]'
	@{ echo "# Written by \`make lock\` (pip freeze of a fresh venv of host[$(EXTRAS)], $$($(LOCK_VENV)/bin/python --version));"; \
	   echo "# \`make venv\` installs with -c this file. Refresh it with \`make lock\` and commit it."; \
	   $(LOCK_VENV)/bin/pip freeze --all | grep -v -i '^snailctl[= @]'; } > $(LOCK).tmp
	@mv $(LOCK).tmp $(LOCK) && rm -rf $(LOCK_VENV)
	@echo "wrote $(LOCK): $$(grep -c '==' $(LOCK)) pinned packages"

# The generator builds the golden vectors with the checkout's snailctl: it runs in the .venv.
generate: venv
	$(PY) protocol/generate.py

generate-check: venv
	$(PY) protocol/generate.py --check

# pytest-xdist with one worker more than there are cores (TEST_WORKERS=1: one process): a third of the suite
# waits (emulated UNOs in real time, pip, ports that time out), and the extra worker runs meanwhile. The tests
# that share a make-driven build, a folder or a module's fixture carry an xdist_group and run on one worker.
# REQUIRE_AVR_BUILD: a test marked avr fails, not skips, without the build (the prerequisites have just made it).
TEST_WORKERS ?= $(shell echo $$(( $$(nproc 2>/dev/null || echo 1) + 1 )))
test: deps venv generate-check firmware-test firmware-package-check harness-selftest fuzz-smoke public-client
	REQUIRE_AVR_BUILD=1 REQUIRE_BROWSER=1 $(PYTEST) -q -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder tests

# The toolchain comes first, also under `make -j`.
firmware-test firmware-package-check harness-selftest fuzz-smoke firmware harness public-client: | deps

# One table of every figure against its limit, measured in this run (bench/report.py), and build/bench.json.
bench: firmware harness $(FUZZ_BIN) venv
	@$(PY) bench/report.py

bench-all: bench-firmware bench-firmware-imu bench-emulator bench-hil bench-experiment bench-fuzz bench-host bench-design bench-live

# The frame interrupt while snailfw reads its MPU-6050 (min/mean/max cycles) and a read's bus time, in simavr.
.PHONY: bench-firmware-imu
bench-firmware-imu: venv firmware harness
	$(PY) bench/firmware_imu.py

# The host: snailsim:// speed, a dry run as a whole process, the three start-up ratios (bench/startup.py), and the
# video tracker's time for a 1080p frame on one core (bench/video_speed.py).
bench-host: venv
	$(PY) bench/snailsim_speed.py
	$(PY) bench/video_speed.py

# snailctl serve: e-stop latency, notification lag with 10 clients, the server's CPU at 50 Hz (README "Live").
.PHONY: bench-live
bench-live: venv firmware harness
	$(PY) bench/live_bench.py --avrsim

# The optimiser's gaits beside the best cosine-line, and how long each optimisation takes (docs/gaits.md).
.PHONY: bench-design
bench-design: venv
	$(PY) $(ROOT)/bench/gait_design.py

demo: venv
	$(SNAILCTL) run --phase T/2 --dry-run

clean:
	rm -rf build
