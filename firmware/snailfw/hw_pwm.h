// Timer1 servo pulses on D9 (OC1A, tail) and D10 (OC1B, head); the frame interrupt copies the next frame.
#ifndef SNAILFW_HW_PWM_H
#define SNAILFW_HW_PWM_H

#include "next_frame.h"

// Starts Timer1 in fast PWM mode 14 (ICR1 = 39999, prescaler 8: 20 ms frames), outputs
// disconnected and pins low; from then on every overflow takes next's frame when it is ready
// (and repeats the last one, flagging an underrun, when it is not). A frame without pulses lets go
// of each pin only at its compare match, once the pulse in progress has ended: never a runt.
void pwm_init(NextFrame* next);

// Timer1 ticks since the current frame began (TCNT1, 0..39999), read with interrupts held off (the frame
// interrupt's 16-bit OCR writes share TCNT1's TEMP register).
uint16_t pwm_frame_ticks(void);

#endif  // SNAILFW_HW_PWM_H
