// A block that the frame interrupt cannot split: interrupts off on the AVR, a plain block on the host.
#ifndef SNAILFW_HW_CRITICAL_H
#define SNAILFW_HW_CRITICAL_H

#ifdef __AVR__
#include <util/atomic.h>
#define SNAIL_CRITICAL ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
#else
#define SNAIL_CRITICAL if (true)
#endif

#endif  // SNAILFW_HW_CRITICAL_H
