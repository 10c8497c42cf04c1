// Stack high-water mark by paint and scan: SRAM above the firmware's static data is filled with a
// pattern before the first instruction; the lowest byte that lost it is the deepest the stack went.
#ifndef STACK_PAINT_H
#define STACK_PAINT_H

#include <stdint.h>
#include <stdio.h>

#include "sim_avr.h"

#define STACK_PAINT_BYTE 0xA5u

typedef struct stack_paint_t {
	avr_t *avr;
	uint16_t low;  /* first painted address: the ELF's end of .bss/.noinit (heap start) */
	uint16_t high; /* last painted address: RAMEND */
} stack_paint_t;

// Finds the end of static RAM in the ELF (__heap_start, _end or __bss_end) and paints from there to
// RAMEND; call after loading and before running. 0, or -1 (message on stderr) if no such symbol.
int stack_paint_apply(stack_paint_t *p, avr_t *avr, const char *elf_path);

// The deepest stack use so far (bytes from RAMEND down to the lowest changed byte) and the painted
// bytes below it that were never touched.
void stack_paint_scan(const stack_paint_t *p, uint32_t *used_bytes, uint32_t *free_bytes);

// Writes "STACK <max bytes used> <bytes free>" to out.
void stack_paint_report(const stack_paint_t *p, FILE *out);

#endif
