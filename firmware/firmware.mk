# snailfw: bare avr-gcc build, Arduino-core build check, flashing, native + simavr tests, ISR bench.
# Included by the top-level Makefile (ROOT, BUILD defined there).
FW_DIR := $(ROOT)/firmware
FW_SKETCH := $(FW_DIR)/snailfw
FW_BUILD := $(BUILD)/firmware
FW_TESTS := $(ROOT)/tests/firmware
FW_TEST_BUILD := $(BUILD)/tests-firmware
FW_ELF := $(FW_BUILD)/snailfw.elf
FW_HEX := $(FW_BUILD)/snailfw.hex
FW_TEST_ELF := $(FW_BUILD)/snailfw-test.elf

# The logic (plain C++, also built and unit-tested with the host's g++) and the registers-only layer
# (hw_*: the only files that include avr-libc's register headers; firmware-layer-check holds to it).
FW_CORE := crc cobs link table player next_frame store imu slip device
FW_HW := hw_uart hw_pwm hw_board hw_watchdog hw_eeprom hw_twi
FW_HEADERS := $(wildcard $(FW_SKETCH)/*.h)
FW_FLASH_MAX := 16384
FW_RAM_MAX := 1600

AVR_CXX := avr-g++
AVR_MCU_FLAGS := -mmcu=atmega328p -DF_CPU=16000000UL
AVR_CXXFLAGS := $(AVR_MCU_FLAGS) -Os -std=gnu++14 -Wall -Wextra -Werror -ffunction-sections -fdata-sections
AVR_LDFLAGS := $(AVR_MCU_FLAGS) -Wl,--gc-sections
HOST_CXXFLAGS := -std=gnu++14 -O1 -g -Wall -Wextra -Werror -fsanitize=address,undefined -fno-sanitize-recover=all

# The build id IDENTIFY reports (device.cpp, -DSNAILFW_BUILD_ID): the first 8 hex digits of the SHA-256 of
# what the firmware is built from, the sources (their paths in the checkout and their bytes) and the flags.
# No path, time or commit: the same sources give the same bytes in any folder, clone or archive.
FW_ID_INPUTS := $(sort $(wildcard $(FW_SKETCH)/*.cpp $(FW_SKETCH)/*.h $(FW_SKETCH)/*.ino)) $(FW_DIR)/bare/main.cpp
FW_ID_DEF = -DSNAILFW_BUILD_ID=$$(cat $(FW_BUILD)/build-id)

.PHONY: firmware firmware-test-elf firmware-arduino-check flash firmware-test firmware-size-check \
        firmware-layer-check bench-firmware

# ---- the firmware, bare (no Arduino core) ----
firmware: $(FW_ELF) $(FW_HEX) $(FW_BUILD)/snailfw.json
	@avr-size -C --mcu=atmega328p $(FW_ELF)

# Written only when the id changes, so that only device.cpp's objects rebuild for it.
$(FW_BUILD)/build-id: FORCE
	@mkdir -p $(@D)
	@id=0x$$(cd $(ROOT) && { echo '$(AVR_CXXFLAGS) | $(AVR_LDFLAGS)'; \
	  for f in $(patsubst $(ROOT)/%,%,$(FW_ID_INPUTS)); do echo "$$f"; cat "$$f"; done; } | sha256sum | cut -c1-8); \
	  echo $$id | cmp -s - $@ || echo $$id > $@
FORCE:

$(FW_BUILD)/obj/device.o $(FW_BUILD)/test-obj/device.o: $(FW_BUILD)/build-id
$(FW_BUILD)/obj/device.o $(FW_BUILD)/test-obj/device.o: FW_OBJ_DEFS = $(FW_ID_DEF)

$(FW_BUILD)/obj/%.o: $(FW_SKETCH)/%.cpp $(FW_HEADERS)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) $(FW_OBJ_DEFS) -c $< -o $@

$(FW_BUILD)/obj/snailfw.ino.o: $(FW_SKETCH)/snailfw.ino $(FW_HEADERS)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -I$(FW_SKETCH) -x c++ -c $< -o $@

$(FW_BUILD)/obj/bare_main.o: $(FW_DIR)/bare/main.cpp
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -c $< -o $@

FW_OBJS := $(patsubst %,$(FW_BUILD)/obj/%.o,$(FW_CORE) $(FW_HW) snailfw.ino bare_main)

$(FW_ELF): $(FW_OBJS)
	$(AVR_CXX) $(AVR_LDFLAGS) $^ -o $@

$(FW_HEX): $(FW_ELF)
	avr-objcopy -O ihex -R .eeprom $< $@

# ---- the same firmware with the test hooks (TEST_HANG), for the emulator tests; never flashed ----
firmware-test-elf: $(FW_TEST_ELF)

$(FW_BUILD)/test-obj/%.o: $(FW_SKETCH)/%.cpp $(FW_HEADERS)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -DSNAILFW_TEST_HOOKS $(FW_OBJ_DEFS) -c $< -o $@

$(FW_BUILD)/test-obj/snailfw.ino.o: $(FW_SKETCH)/snailfw.ino $(FW_HEADERS)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -DSNAILFW_TEST_HOOKS -I$(FW_SKETCH) -x c++ -c $< -o $@

$(FW_TEST_ELF): $(patsubst %,$(FW_BUILD)/test-obj/%.o,$(FW_CORE) $(FW_HW) snailfw.ino) $(FW_BUILD)/obj/bare_main.o
	$(AVR_CXX) $(AVR_LDFLAGS) $^ -o $@

# Fails when the firmware leaves its flash or RAM budget (Berkeley sizes: flash = text + data).
firmware-size-check: $(FW_ELF)
	@avr-size $(FW_ELF) | awk -v fmax=$(FW_FLASH_MAX) -v rmax=$(FW_RAM_MAX) 'NR == 2 { \
	  flash = $$1 + $$2; ram = $$2 + $$3; \
	  printf "snailfw: flash %d bytes (budget %d), data+bss %d bytes (budget %d)\n", flash, fmax, ram, rmax; \
	  if (flash > fmax || ram > rmax) { print "snailfw is over its size budget"; exit 1 } }'
	@if avr-nm $(FW_ELF) | grep -q watchdog_hang; then echo "snailfw.elf contains the TEST_HANG hook"; exit 1; fi

# Fails when a register header is included outside the hw_* files, or a sketch .cpp is in neither list.
FW_SKETCH_CPP := $(basename $(notdir $(wildcard $(FW_SKETCH)/*.cpp)))
firmware-layer-check:
	@bad=$$(grep -l -E '^[[:space:]]*#[[:space:]]*include[[:space:]]*<(avr|util)/' \
	  $(filter-out $(FW_SKETCH)/hw_%,$(wildcard $(FW_SKETCH)/*.cpp $(FW_SKETCH)/*.h $(FW_SKETCH)/*.ino))); \
	  if [ -n "$$bad" ]; then echo "register headers outside the hw_* files: $$bad"; exit 1; fi
	@stray='$(filter-out $(FW_CORE) $(FW_HW),$(FW_SKETCH_CPP)) $(filter hw_%,$(FW_CORE)) $(filter-out hw_%,$(FW_HW))'; \
	  if [ -n "$${stray// }" ]; then echo "firmware.mk: FW_CORE must list the logic, FW_HW the hw_* files: $$stray"; exit 1; fi
	@echo "snailfw: register headers only in the hw_* files; $(words $(FW_CORE)) logic files, $(words $(FW_HW)) hw_* files"

# ---- the same sketch folder through the Arduino core (arduino-mk), sources unchanged ----
firmware-arduino-check:
	@mkdir -p $(FW_BUILD)/arduino/sketchbook/libraries
	@$(MAKE) --no-print-directory -s -C $(FW_SKETCH) -f $(FW_DIR)/arduino.mk OBJDIR=$(FW_BUILD)/arduino >$(FW_BUILD)/arduino/build.log 2>&1 \
	  || { cat $(FW_BUILD)/arduino/build.log; exit 1; }
	@test -f $(FW_BUILD)/arduino/snailfw_.hex
	@stray=$$(ls $(FW_SKETCH) | grep -v -E '\.(h|cpp|ino)$$'); \
	  if [ -n "$$stray" ]; then echo "the Arduino build wrote into the sketch folder: $$stray"; exit 1; fi
	@echo "snailfw builds with the Arduino core: $$(avr-size $(FW_BUILD)/arduino/snailfw_.elf | awk 'NR == 2 { print $$1 + $$2 " bytes flash, " $$2 + $$3 " bytes data+bss" }')"

# ---- flashing an UNO ----
flash: $(FW_HEX)
	@if [ -z "$(PORT)" ]; then echo "Say which serial port the UNO is on, e.g. make flash PORT=/dev/ttyACM0"; exit 2; fi
	avrdude -p atmega328p -c arduino -b 115200 -P $(PORT) -U flash:w:$(FW_HEX):i

# The hex inside the Python package (`snailctl flash` writes it, `pip install ./host` needs no toolchain),
# with its build id and protocol version: committed, as esptool ships its stubs. `make firmware-package`
# refreshes the committed copy from a fresh build; `make firmware-package-check` (part of `make test`)
# fails while it is not the firmware these sources build.
FW_PACKAGE := $(ROOT)/host/snailctl/firmware
.PHONY: firmware-package firmware-package-check

$(FW_BUILD)/snailfw.json: $(FW_HEX) $(FW_BUILD)/build-id $(FW_SKETCH)/protocol.h
	@printf '{"build_id": %d, "protocol_version": %d, "flash_bytes": %d}\n' $$(cat $(FW_BUILD)/build-id) \
	  $$(awk '/^#define SNAIL_PROTO_VERSION / { print $$3 }' $(FW_SKETCH)/protocol.h) \
	  $$(avr-size $(FW_ELF) | awk 'NR == 2 { print $$1 + $$2 }') > $@

firmware-package: $(FW_HEX) $(FW_BUILD)/snailfw.json
	@mkdir -p $(FW_PACKAGE)
	@for f in snailfw.hex snailfw.json; do cmp -s $(FW_BUILD)/$$f $(FW_PACKAGE)/$$f || cp $(FW_BUILD)/$$f $(FW_PACKAGE)/$$f; done
	@echo "host/snailctl/firmware: $$(cat $(FW_PACKAGE)/snailfw.json) (commit both files)"

firmware-package-check: $(FW_HEX) $(FW_BUILD)/snailfw.json
	@for f in snailfw.hex snailfw.json; do cmp -s $(FW_BUILD)/$$f $(FW_PACKAGE)/$$f || { \
	  echo "host/snailctl/firmware/$$f is not the firmware these sources build ($(FW_BUILD)/$$f):" \
	       "run \`make firmware-package\` and commit it"; exit 1; }; done
	@echo "host/snailctl/firmware: the committed snailfw is this build, $$(cat $(FW_PACKAGE)/snailfw.json)"

# ---- tests: native (g++ with sanitizers) and on the AVR (simavr) ----
FW_TEST_COMMON := check fixture fake_eeprom store_fixture test_crc test_cobs test_link test_table test_device test_player test_next_frame test_store test_store_writes
FW_NATIVE := $(FW_TEST_BUILD)/native/snailfw_tests

$(FW_TEST_BUILD)/native/fw_%.o: $(FW_SKETCH)/%.cpp $(FW_HEADERS)
	@mkdir -p $(@D)
	g++ $(HOST_CXXFLAGS) -I$(FW_SKETCH) -c $< -o $@

$(FW_TEST_BUILD)/native/t_%.o: $(FW_TESTS)/%.cpp $(FW_HEADERS) $(wildcard $(FW_TESTS)/*.h)
	@mkdir -p $(@D)
	g++ $(HOST_CXXFLAGS) -I$(FW_SKETCH) -I$(FW_TESTS) -DCHECK_FILE='"$(notdir $<)"' -c $< -o $@

$(FW_NATIVE): $(patsubst %,$(FW_TEST_BUILD)/native/fw_%.o,$(FW_CORE)) \
              $(patsubst %,$(FW_TEST_BUILD)/native/t_%.o,$(FW_TEST_COMMON) test_vectors host_main)
	g++ $(HOST_CXXFLAGS) $^ -o $@

# AVR test objects: the core as the firmware compiles it; the tests without inlining, which
# keeps their stack inside the RAM the two tables leave.
$(FW_TEST_BUILD)/avr/fw_%.o: $(FW_SKETCH)/%.cpp $(FW_HEADERS)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -c $< -o $@

$(FW_TEST_BUILD)/avr/t_%.o: $(FW_TESTS)/%.cpp $(FW_HEADERS) $(wildcard $(FW_TESTS)/*.h)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -fno-inline -I$(FW_SKETCH) -I$(FW_TESTS) -DCHECK_FILE='"$(notdir $<)"' -c $< -o $@

$(FW_TEST_BUILD)/avr/t_avr_main_player.o: $(FW_TESTS)/avr_main.cpp $(wildcard $(FW_TESTS)/*.h)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -fno-inline -DSNAILFW_TEST_PART_PLAYER -I$(FW_SKETCH) -I$(FW_TESTS) -c $< -o $@

$(FW_TEST_BUILD)/avr/t_avr_main_store.o: $(FW_TESTS)/avr_main.cpp $(wildcard $(FW_TESTS)/*.h)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -fno-inline -DSNAILFW_TEST_PART_STORE -I$(FW_SKETCH) -I$(FW_TESTS) -c $< -o $@

FW_AVR_CORE_OBJS := $(patsubst %,$(FW_TEST_BUILD)/avr/fw_%.o,$(FW_CORE))

# The suites do not fit 32 KB of flash (nor their stacks the RAM) together: one ELF for the player,
# one for the tables and the store (whose fake EEPROM is the real one, through avr-libc), one for the rest;
# the player's also holds the look-ahead suite (playback during a SAVE, on the fake EEPROM).
$(FW_TEST_BUILD)/avr/core_tests.elf: $(FW_AVR_CORE_OBJS) \
    $(patsubst %,$(FW_TEST_BUILD)/avr/t_%.o,check fixture test_crc test_cobs test_link test_device avr_main)
	$(AVR_CXX) $(AVR_LDFLAGS) $^ -lm -o $@

$(FW_TEST_BUILD)/avr/player_tests.elf: $(FW_AVR_CORE_OBJS) \
    $(patsubst %,$(FW_TEST_BUILD)/avr/t_%.o,check fixture fake_eeprom store_fixture test_player test_next_frame avr_main_player)
	$(AVR_CXX) $(AVR_LDFLAGS) $^ -lm -o $@

$(FW_TEST_BUILD)/avr/store_tests.elf: $(FW_AVR_CORE_OBJS) \
    $(patsubst %,$(FW_TEST_BUILD)/avr/t_%.o,check fixture fake_eeprom store_fixture test_table test_store test_store_writes avr_main_store)
	$(AVR_CXX) $(AVR_LDFLAGS) $^ -lm -o $@

FW_AVR_TESTS := $(patsubst %,$(FW_TEST_BUILD)/avr/%_tests.elf,core player store)

# Runs a test ELF in libsimavr, unthrottled, bounded by emulated cycles (run_simavr.sh says how many).
FW_RUN_AVR := $(FW_TEST_BUILD)/run_avr
$(FW_RUN_AVR): $(FW_TESTS)/run_avr.c
	@mkdir -p $(@D)
	gcc -O2 -Wall -Wextra -Werror $< $$(pkg-config --cflags --libs simavr) -lelf -o $@

firmware-test: firmware firmware-test-elf firmware-size-check firmware-layer-check firmware-arduino-check $(FW_NATIVE) \
               $(FW_AVR_TESTS) $(FW_RUN_AVR)
	@echo "native tests ($(FW_NATIVE)):"
	@$(FW_NATIVE) $(ROOT)/protocol/vectors | sed -n '/^FAIL\|^  \|^PASS/p'; test $${PIPESTATUS[0]} -eq 0
	@for elf in $(FW_AVR_TESTS); do $(FW_TESTS)/run_simavr.sh $(FW_RUN_AVR) $$elf || exit 1; done

# ---- bench: flash, RAM and the frame interrupt's worst case in cycles ----
$(FW_TEST_BUILD)/bench/isr_load.elf: $(patsubst %,$(FW_TEST_BUILD)/avr/fw_%.o,$(FW_CORE) hw_pwm) \
                                     $(ROOT)/bench/firmware_isr_load.cpp $(FW_HEADERS)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -I$(FW_SKETCH) -c $(ROOT)/bench/firmware_isr_load.cpp -o $(@D)/isr_load.o
	$(AVR_CXX) $(AVR_LDFLAGS) $(filter %.o,$^) $(@D)/isr_load.o -o $@

$(FW_TEST_BUILD)/bench/isr_cycles: $(ROOT)/bench/firmware_isr_cycles.c $(ROOT)/emulator/timer_fix.c $(ROOT)/emulator/timer_fix.h
	@mkdir -p $(@D)
	gcc -O2 -Wall -Wextra -Werror -I$(ROOT)/emulator $(filter %.c,$^) $$(pkg-config --cflags --libs simavr) -lelf -o $@

bench-firmware: firmware $(FW_TEST_BUILD)/bench/isr_load.elf $(FW_TEST_BUILD)/bench/isr_cycles
	@$(MAKE) --no-print-directory firmware-size-check
	@$(FW_TEST_BUILD)/bench/isr_cycles $(FW_TEST_BUILD)/bench/isr_load.elf 2>/dev/null | grep "^isr"
