# Arduino IDE-style build of the unchanged sketch folder with Debian's arduino-mk and core 1.8.7.
# Run from the sketch folder: make -C firmware/snailfw -f firmware/arduino.mk OBJDIR=build/firmware/arduino
BOARD_TAG = uno
ARDUINO_DIR = /usr/share/arduino
ARDMK_DIR = /usr/share/arduino
AVR_TOOLS_DIR = /usr
ARDUINO_SKETCHBOOK = $(OBJDIR)/sketchbook
USER_LIB_PATH = $(OBJDIR)/sketchbook/libraries
MONITOR_PORT = /dev/null
# Core 1.8.7's WString.cpp needs DECIMAL_DIG, which Debian's avr-gcc 5.4 spells __DECIMAL_DIG__.
CXXFLAGS += -DDECIMAL_DIG=__DECIMAL_DIG__
# -MP: Arduino.mk's -MMD dependency files also list each header as a target of its own, so that
# renaming or removing a header does not break the next incremental build.
CPPFLAGS += -MP
include /usr/share/arduino/Arduino.mk
