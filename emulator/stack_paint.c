// Paints the free SRAM of the emulated MCU and scans it for the stack's deepest point.
#include "stack_paint.h"

#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <string.h>
#include <unistd.h>

#define AVR_DATA_OFFSET 0x800000u /* avr-gcc puts SRAM addresses at 0x800000 in the ELF */

static const char *const END_SYMBOLS[] = { "__heap_start", "_end", "__bss_end" };
#define END_SYMBOL_COUNT (sizeof(END_SYMBOLS) / sizeof(END_SYMBOLS[0]))

static void match_symbols(Elf *e, Elf_Scn *scn, const GElf_Shdr *sh, uint32_t values[], int found[])
{
	Elf_Data *data = elf_getdata(scn, NULL);
	size_t n = sh->sh_entsize ? sh->sh_size / sh->sh_entsize : 0;
	for (size_t i = 0; data && i < n; i++) {
		GElf_Sym sym;
		if (!gelf_getsym(data, (int)i, &sym))
			continue;
		const char *name = elf_strptr(e, sh->sh_link, sym.st_name);
		for (size_t k = 0; name && k < END_SYMBOL_COUNT; k++) {
			if (strcmp(name, END_SYMBOLS[k]) == 0) {
				values[k] = (uint32_t)sym.st_value;
				found[k] = 1;
			}
		}
	}
}

// The SRAM address of the first END_SYMBOLS entry the ELF defines; -1 if none.
static int32_t static_ram_end(const char *elf_path)
{
	uint32_t values[END_SYMBOL_COUNT] = { 0 };
	int found[END_SYMBOL_COUNT] = { 0 };
	int32_t result = -1;

	if (elf_version(EV_CURRENT) == EV_NONE)
		return -1;
	int fd = open(elf_path, O_RDONLY);
	if (fd < 0)
		return -1;
	Elf *e = elf_begin(fd, ELF_C_READ, NULL);
	for (Elf_Scn *scn = NULL; e && (scn = elf_nextscn(e, scn)) != NULL;) {
		GElf_Shdr sh;
		if (gelf_getshdr(scn, &sh) && sh.sh_type == SHT_SYMTAB)
			match_symbols(e, scn, &sh, values, found);
	}
	for (size_t k = 0; k < END_SYMBOL_COUNT && result < 0; k++)
		if (found[k])
			result = (int32_t)(values[k] - AVR_DATA_OFFSET);
	if (e)
		elf_end(e);
	close(fd);
	return result;
}

int stack_paint_apply(stack_paint_t *p, avr_t *avr, const char *elf_path)
{
	int32_t low = static_ram_end(elf_path);
	memset(p, 0, sizeof(*p));
	if (low < 0 || low > avr->ramend) {
		fprintf(stderr, "snail-emu: --stack-paint found no __heap_start, _end or __bss_end within SRAM in %s\n",
				elf_path);
		return -1;
	}
	p->avr = avr;
	p->low = (uint16_t)low;
	p->high = avr->ramend;
	memset(avr->data + p->low, STACK_PAINT_BYTE, (size_t)(p->high - p->low) + 1u);
	return 0;
}

void stack_paint_scan(const stack_paint_t *p, uint32_t *used_bytes, uint32_t *free_bytes)
{
	uint32_t lowest = (uint32_t)p->high + 1u; /* nothing changed yet */
	for (uint32_t a = p->low; a <= p->high; a++) {
		if (p->avr->data[a] != STACK_PAINT_BYTE) {
			lowest = a;
			break;
		}
	}
	*used_bytes = (uint32_t)p->high + 1u - lowest;
	*free_bytes = lowest - p->low;
}

void stack_paint_report(const stack_paint_t *p, FILE *out)
{
	uint32_t used, free_bytes;
	stack_paint_scan(p, &used, &free_bytes);
	fprintf(out, "STACK %u %u\n", used, free_bytes);
}
