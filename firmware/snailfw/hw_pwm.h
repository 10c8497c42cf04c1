// Timer1 servo pulses on D9 (OC1A, tail) and D10 (OC1B, head); the frame interrupt runs the player.
#ifndef SNAILFW_HW_PWM_H
#define SNAILFW_HW_PWM_H

#include "player.h"

// Starts Timer1 in fast PWM mode 14 (ICR1 = 39999, prescaler 8: 20 ms frames), outputs
// disconnected and pins low; from then on every overflow calls player_tick(player).
void pwm_init(Player* player);

#endif  // SNAILFW_HW_PWM_H
