/* Counts the cycles of every TIMER1_OVF interrupt of an ELF in simavr, of every TIMER1_COMPA and
 * TIMER1_COMPB interrupt (a release letting go of the pins), and of every stretch with GPIOR1 = 1
 * (the main loop's frame refill) or 2 (a COMMIT); prints the worst of each (and the overflow
 * interrupt's shortest, in the underrun scenario the path that finds no frame ready).
 * Usage: firmware_isr_cycles FILE.elf  (the ELF writes its scenario number to GPIOR0). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

#include "timer_fix.h"

#define TIMER1_COMPA_VECTOR 11
#define TIMER1_COMPB_VECTOR 12
#define TIMER1_OVF_VECTOR 13
#define GPIOR0_ADDR 0x3E
#define GPIOR1_ADDR 0x4A
#define RESPONSE_CYCLES 4 /* datasheet: 4 cycles from the interrupt to the vector, not counted below */
#define SCENARIOS 9
#define COMPARES 2

static void no_sleep(avr_t* avr, avr_cycle_count_t how_long) {
  (void)avr;
  (void)how_long;
}

static uint16_t sp_of(const avr_t* avr) { return (uint16_t)(avr->data[R_SPL] | (avr->data[R_SPH] << 8)); }

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s FILE.elf\n", argv[0]);
    return 2;
  }
  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(argv[1], &fw) != 0) {
    fprintf(stderr, "cannot read %s\n", argv[1]);
    return 2;
  }
  avr_t* avr = avr_make_mcu_by_name("atmega328p");
  if (!avr) return 2;
  avr_init(avr);
  avr_load_firmware(avr, &fw);
  if (timer_fix_mode14(avr) != 0 || timer_fix_disconnect(avr) != 0) { /* Timer1 as snail-emu runs it */
    fprintf(stderr, "cannot correct simavr's Timer1\n");
    return 2;
  }
  avr->frequency = 16000000;
  avr->sleep = no_sleep; /* run unthrottled */
  avr->log = 0;
  const avr_flashaddr_t vector = (avr_flashaddr_t)(TIMER1_OVF_VECTOR * avr->vector_size);
  const avr_flashaddr_t compare_vector[COMPARES] = {(avr_flashaddr_t)(TIMER1_COMPA_VECTOR * avr->vector_size),
                                                    (avr_flashaddr_t)(TIMER1_COMPB_VECTOR * avr->vector_size)};
  unsigned long compare_worst[COMPARES] = {0};
  unsigned long compare_calls[COMPARES] = {0};
  int compare = -1; /* the compare interrupt being timed (they do not nest with the overflow's) */
  unsigned long worst[SCENARIOS] = {0};
  unsigned long best[SCENARIOS] = {0};
  unsigned long calls[SCENARIOS] = {0};
  unsigned long refill_worst[SCENARIOS] = {0};
  int inside = 0, refilling = 0;
  avr_cycle_count_t refill_from = 0;
  unsigned long commit_worst = 0;
  avr_cycle_count_t entered = 0;
  uint16_t sp_before = 0;
  uint8_t scenario = 0;
  for (;;) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) break;
    uint8_t mark = avr->data[GPIOR1_ADDR];
    if (!inside && !refilling && (mark == 1 || mark == 2)) {
      refilling = mark;
      refill_from = avr->cycle;
    } else if (refilling && mark == 0) {
      unsigned long cycles = (unsigned long)(avr->cycle - refill_from);
      uint8_t s = avr->data[GPIOR0_ADDR] % SCENARIOS;
      if (refilling == 1 && cycles > refill_worst[s]) refill_worst[s] = cycles;
      if (refilling == 2 && cycles > commit_worst) commit_worst = cycles;
      refilling = 0;
    }
    if (!inside && (avr->pc == vector || avr->pc == compare_vector[0] || avr->pc == compare_vector[1])) {
      inside = 1;
      compare = avr->pc == vector ? -1 : avr->pc == compare_vector[0] ? 0 : 1;
      entered = avr->cycle;
      sp_before = (uint16_t)(sp_of(avr) + 2); /* the return address is on the stack */
      scenario = avr->data[GPIOR0_ADDR] % SCENARIOS;
    } else if (inside && sp_of(avr) >= sp_before) {
      unsigned long cycles = (unsigned long)(avr->cycle - entered) + RESPONSE_CYCLES;
      inside = 0;
      if (compare >= 0) {
        compare_calls[compare]++;
        if (cycles > compare_worst[compare]) compare_worst[compare] = cycles;
        continue;
      }
      calls[scenario]++;
      if (cycles > worst[scenario]) worst[scenario] = cycles;
      if (!best[scenario] || cycles < best[scenario]) best[scenario] = cycles;
    }
  }
  const char* names[SCENARIOS] = {"-", "idle", "ramp", "run_clamp_wrap", "cycle_end", "run_odd_step", "underrun",
                                  "release", "live_slew"};
  unsigned long all = 0, refill_all = 0;
  for (int s = 1; s < SCENARIOS; s++) {
    if (!calls[s]) continue;
    printf("isr %-15s frames %5lu  worst %4lu cycles  best %4lu  refill (main loop) worst %5lu cycles\n",
           names[s], calls[s], worst[s], best[s], refill_worst[s]);
    if (worst[s] > all) all = worst[s];
    if (refill_worst[s] > refill_all) refill_all = refill_worst[s];
  }
  for (int c = 0; c < COMPARES; c++) {
    printf("isr compare_%c        calls %5lu  worst %4lu cycles  (a release letting go of %s)\n", 'a' + c,
           compare_calls[c], compare_worst[c], c ? "D10" : "D9");
    if (compare_worst[c] > all) all = compare_worst[c];
  }
  printf("isr_worst_cycles %lu\n", all);
  printf("isr refill_worst_cycles %lu (main loop, once a frame; a frame is 320000 cycles)\n", refill_all);
  printf("isr commit_worst_cycles %lu (COMMIT of the largest table, 500 bytes: CRC-32 and sample check)\n", commit_worst);
  return all ? 0 : 1;
}
