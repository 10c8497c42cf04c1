// snailfw: plays two-channel servo waveform tables for the three-foot snail robot (wiring only).
#include "device.h"
#include "hw_board.h"
#include "hw_eeprom.h"
#include "hw_pwm.h"
#include "hw_twi.h"
#include "hw_uart.h"
#include "hw_watchdog.h"
#include "link.h"
#include "next_frame.h"

static Link serial_link;
static Device device;
static NextFrame next_frame;

// The main loop's frame work: the player's next frame, one frame ahead of the interrupt, the readings of the
// frame just ended to the slip detector, and the sensor's next read when its time has come.
static void refill(void*) {
  uint8_t run = device.player.state == SNAIL_STATE_RUN;
  uint32_t pos = device.player.pos;
  if (next_frame_refill(&next_frame, &device.player)) device_frame(&device, run, pos);
  imu_service(&device.imu, pwm_frame_ticks());
  board_tick(device.imu.state == SNAIL_IMU_OK);
}

void setup() {
  board_init();
  link_init(&serial_link);
  device_init(&device, &serial_link.counters);
  uart_init();
  twi_init();
  board_enable_interrupts();  // the TWI's interrupt runs the probe; Timer1 is not running yet
  imu_probe(&device.imu, &twi_hw);
  device_boot(&device, &eeprom_hw, watchdog_caused_reset() ? SNAIL_FAULT_WATCHDOG : 0);
  next_frame_init(&next_frame);
  refill(0);
  eeprom_set_busy_hook(refill, 0);
  pwm_init(&next_frame);
  watchdog_start();
}

void loop() {
  uint8_t byte;
  watchdog_feed();
  refill(0);
  while (uart_read(&byte)) {
    uint8_t wire[LINK_WIRE_MAX];
    watchdog_feed();
    if (uart_take_overflow()) device.link_faults |= SNAIL_FAULT_RX_OVERFLOW;
    uint8_t n = link_process(&serial_link, byte, device_handle, &device, wire);
#ifdef SNAILFW_TEST_HOOKS
    if (device.hang) watchdog_hang();  // TEST_HANG: no reply, the watchdog resets the board
#endif
    if (n) uart_write(wire, n);
    refill(0);
  }
  board_sleep_until_rx(&next_frame.ready);
}
