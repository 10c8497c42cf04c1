// Keeps the emulated EEPROM in a file across runs, as a real board keeps it across power cycles.
#ifndef EEPROM_IMAGE_H
#define EEPROM_IMAGE_H

#include "sim_avr.h"

// Copies the file into the EEPROM; 1 if loaded, 0 if the file does not exist, -1 on error.
int eeprom_image_load(avr_t *avr, const char *path);

// Writes the whole EEPROM to the file (through a temporary file and rename); 0 or -1.
int eeprom_image_save(avr_t *avr, const char *path);

#endif
