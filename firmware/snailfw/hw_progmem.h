// Constant tables in flash: PROGMEM and its reads on the AVR, plain constants on the host.
#ifndef SNAILFW_HW_PROGMEM_H
#define SNAILFW_HW_PROGMEM_H

#ifdef __AVR__
#include <avr/pgmspace.h>
#define SNAIL_FLASH PROGMEM
#define snail_flash_u16(addr) pgm_read_word(addr)
#define snail_flash_u32(addr) pgm_read_dword(addr)
#else
#define SNAIL_FLASH
#define snail_flash_u16(addr) (*(addr))
#define snail_flash_u32(addr) (*(addr))
#endif

#endif  // SNAILFW_HW_PROGMEM_H
