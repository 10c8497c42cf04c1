// Compile-time options of snailfw, checked here so that impossible combinations fail the build.
#ifndef SNAILFW_CONFIG_H
#define SNAILFW_CONFIG_H

#include "protocol.h"

// The build id: the first 8 hex digits of the SHA-256 of the sources and flags, passed by firmware.mk
// (-DSNAILFW_BUILD_ID=0x...); 0 in other builds (the Arduino IDE's).
#ifndef SNAILFW_BUILD_ID
#define SNAILFW_BUILD_ID 0
#endif

// UART ring sizes in bytes (powers of two, at most 256: the indices are u8).
#define SNAILFW_UART_RX_SIZE 64
#define SNAILFW_UART_TX_SIZE 64

// Samples per channel the firmware can hold (each of the two tables).
#define SNAILFW_TABLE_CAPACITY SNAIL_TABLE_SAMPLES_MAX
#define SNAILFW_TABLE_BYTES_MAX (SNAIL_TABLE_HEADER_SIZE + 2 * SNAIL_TABLE_CHANNELS * SNAILFW_TABLE_CAPACITY)

// Timer1 frame: fast PWM mode 14, prescaler 8 at 16 MHz gives 0.5 us ticks, TOP = frame_ticks - 1.
#define SNAILFW_TIMER1_TOP (SNAIL_FRAME_TICKS - 1)

#if (SNAILFW_UART_RX_SIZE & (SNAILFW_UART_RX_SIZE - 1)) || SNAILFW_UART_RX_SIZE > 256
#error "SNAILFW_UART_RX_SIZE must be a power of two, at most 256"
#endif
#if (SNAILFW_UART_TX_SIZE & (SNAILFW_UART_TX_SIZE - 1)) || SNAILFW_UART_TX_SIZE > 256
#error "SNAILFW_UART_TX_SIZE must be a power of two, at most 256"
#endif
#if SNAILFW_UART_RX_SIZE < SNAIL_FRAME_WIRE_MAX
#error "the receive ring must hold a whole frame (stop-and-wait relies on it)"
#endif
#if SNAILFW_UART_RX_SIZE < SNAIL_WINDOW_BYTES
#error "the receive ring must hold the upload window of PROTOCOL.md (protocol.window_bytes)"
#endif
#if SNAILFW_UART_TX_SIZE < SNAIL_FRAME_WIRE_MAX
#error "the transmit ring must hold a whole reply frame"
#endif
#if SNAILFW_TABLE_CAPACITY > 255 || SNAILFW_TABLE_CAPACITY < SNAIL_TABLE_SAMPLES_MIN
#error "the table capacity must fit the u8 sample count of the header"
#endif
#if SNAIL_TABLE_SAMPLE_UNITS_PER_TICK != 8 || SNAIL_TABLE_PHASE_FRAC_BITS != 24
#error "player.cpp's interpolation assumes 1/8-tick samples and a 2^-24 phase"
#endif
#if SNAIL_RAW_MAX + 1 > SNAIL_FRAME_WIRE_MAX - 2
#error "a COBS-encoded raw frame must fit between the two delimiters"
#endif
#if SNAIL_IDENTIFY_REP_SIZE > SNAIL_STATUS_REP_SIZE || SNAIL_COMMIT_REP_SIZE > SNAIL_STATUS_REP_SIZE || \
    SNAIL_SAVE_REP_SIZE > SNAIL_STATUS_REP_SIZE || SNAIL_BEGIN_REP_SIZE > SNAIL_STATUS_REP_SIZE
#error "link.h sizes the reply cache for STATUS, the largest reply"
#endif
#if SNAIL_EEPROM_REC_RECORD_CRC16 + 2 != SNAIL_EEPROM_RECORD_SIZE
#error "store.cpp appends record_crc16 as the record's last two bytes"
#endif
#if SNAIL_EEPROM_TABLE_OFFSET + SNAILFW_TABLE_BYTES_MAX > SNAIL_EEPROM_SIZE || \
    SNAIL_EEPROM_RECORD_SIZE > SNAIL_EEPROM_TABLE_OFFSET
#error "the EEPROM record and the largest table must fit the EEPROM"
#endif
#if SNAIL_TABLE_PULSE_MIN_TICKS < 64
#error "hw_pwm.cpp's release clears the compare flags after BOTTOM: pulses must outlast the frame interrupt's delay"
#endif
#if defined(__AVR__) && defined(F_CPU) && F_CPU != 16000000UL
#error "snailfw's baud rate and Timer1 frame assume F_CPU = 16 MHz"
#endif

#endif  // SNAILFW_CONFIG_H
