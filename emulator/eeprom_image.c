// EEPROM image file load and save through simavr's EEPROM ioctls.
#include "eeprom_image.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_eeprom.h"
#include "protocol.h"  // SNAIL_EEPROM_SIZE: the ATmega328P's E2END + 1
#include "sim_io.h"

int eeprom_image_load(avr_t *avr, const char *path)
{
	uint8_t buf[SNAIL_EEPROM_SIZE];
	FILE *f = fopen(path, "rb");
	if (!f)
		return errno == ENOENT ? 0 : -1;
	size_t n = fread(buf, 1, sizeof(buf), f);
	fclose(f);
	if (n == 0)
		return 1;
	avr_eeprom_desc_t d = { .ee = buf, .offset = 0, .size = (uint32_t)n };
	avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d);
	return 1;
}

int eeprom_image_save(avr_t *avr, const char *path)
{
	uint8_t buf[SNAIL_EEPROM_SIZE];
	avr_eeprom_desc_t d = { .ee = buf, .offset = 0, .size = SNAIL_EEPROM_SIZE };
	avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
	size_t len = strlen(path) + 8;
	char *tmp = malloc(len);
	if (!tmp)
		return -1;
	snprintf(tmp, len, "%s.tmp", path);
	FILE *f = fopen(tmp, "wb");
	int ok = f && fwrite(buf, 1, sizeof(buf), f) == sizeof(buf);
	if (f && fclose(f) != 0)
		ok = 0;
	if (ok && rename(tmp, path) != 0)
		ok = 0;
	if (!ok)
		remove(tmp);
	free(tmp);
	return ok ? 0 : -1;
}
