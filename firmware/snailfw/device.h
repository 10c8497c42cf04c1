// The request dispatcher: one message in, a status and the reply fields out.
#ifndef SNAILFW_DEVICE_H
#define SNAILFW_DEVICE_H

#include <stdint.h>

#include "link.h"
#include "player.h"
#include "table.h"

struct Device {
  TableStore tables;
  Player player;                 // also driven by the frame interrupt (player_tick)
  uint8_t link_faults;           // SNAIL_FAULT_RX_OVERFLOW once the receive ring lost a byte
  const LinkCounters* counters;  // reported by STATUS
};

// Power-up state: no table, player IDLE; counters is the link whose counters STATUS reports.
void device_init(Device* dev, const LinkCounters* counters);
// A LinkHandler (ctx is the Device): executes msg with its payload, writes status and reply
// fields to body and returns their length.
uint8_t device_handle(void* ctx, uint8_t msg, const uint8_t* payload, uint8_t len, uint8_t* body);

#endif  // SNAILFW_DEVICE_H
