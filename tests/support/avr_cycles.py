"""The cycles an interrupt handler of an AVR ELF takes on each of its paths, worked out from its disassembly
(avr-objdump) and the instruction timings of the AVR instruction set manual for the ATmega328P (16-bit PC):
an oracle for what the emulator measures that shares no code with it. Handles loop-free handlers that call
nothing, as the firmware's frame interrupt is; anything else raises."""
import re
import subprocess

RESPONSE_CYCLES = 4   # the hardware's interrupt response: PC pushed, jump to the vector
TIMER1_OVF_VECTOR = 13   # avr-libc's __vector_13 (the datasheet's vector 14, address 0x001A in words)

FIXED = {   # cycles of the instructions that take one time (ATmega328P)
    **dict.fromkeys("add adc sub subi sbc sbci and andi or ori eor com neg inc dec tst clr ser cp cpc cpi mov movw "
                    "ldi in out lsl lsr rol ror asr swap bst bld bset bclr sec clc sen cln sez clz sei cli ses cls "
                    "sev clv set clt seh clh nop wdr sleep".split(), 1),
    **dict.fromkeys("adiw sbiw mul muls mulsu fmul fmuls fmulsu ld ldd lds st std sts push pop sbi cbi rjmp ijmp"
                    .split(), 2),
    **dict.fromkeys("jmp lpm".split(), 3),
    "reti": 4,
}
SKIPS = {"cpse", "sbrc", "sbrs", "sbic", "sbis"}   # 1 cycle, 2 skipping a one-word instruction, 3 a two-word one
BRANCHES = re.compile(r"br[a-z]{2}$")              # 1 cycle, 2 taken
LINE = re.compile(r"^\s*([0-9a-f]+):\t((?:[0-9a-f]{2} )+)\s*\t(\S+)\s*([^;]*?)\s*(?:;\s*(?:0x([0-9a-f]+))?.*)?$")


def disassembly(elf, symbol):
    """{address: (words, mnemonic, target address or None)} of the function `symbol`."""
    text = subprocess.run(["avr-objdump", "-d", str(elf)], capture_output=True, text=True, check=True).stdout
    body = text.split(f"<{symbol}>:\n", 1)[1].split("\n\n", 1)[0]
    out = {}
    for line in body.splitlines():
        found = LINE.match(line)
        if found:
            address, code, mnemonic, _, target = found.groups()
            out[int(address, 16)] = (len(code.split()) // 2, mnemonic, int(target, 16) if target else None)
    return out


def _successors(code, address):
    """[(next address or None at the end, cycles)] of the instruction at `address`."""
    words, mnemonic, target = code[address]
    after = address + 2 * words
    if mnemonic == "reti":
        return [(None, 4)]
    if mnemonic in ("rjmp", "jmp"):
        return [(target, FIXED[mnemonic])]
    if BRANCHES.match(mnemonic):
        return [(after, 1), (target, 2)]
    if mnemonic in SKIPS:
        return [(after, 1), (after + 2 * code[after][0], 1 + code[after][0])]
    if mnemonic in FIXED:
        return [(after, FIXED[mnemonic])]
    raise ValueError(f"{mnemonic} at {address:#x}: not a loop-free, call-free handler's instruction (add its cycles)")


def path_cycles(elf, vector=TIMER1_OVF_VECTOR):
    """The sorted set of cycles an occurrence of interrupt `vector` takes, one a path through its handler: the
    response, the vector table's jump and the handler through the end of its RETI."""
    table = disassembly(elf, "__vectors")
    words, mnemonic, handler = table[4 * vector]
    entry = FIXED[mnemonic]
    code = disassembly(elf, f"__vector_{vector}")
    totals, stack = set(), [(handler, RESPONSE_CYCLES + entry, 0)]
    while stack:
        address, cycles, depth = stack.pop()
        if depth > len(code):
            raise ValueError(f"__vector_{vector} loops")
        for successor, spent in _successors(code, address):
            if successor is None:
                totals.add(cycles + spent)
            else:
                stack.append((successor, cycles + spent, depth + 1))
    return sorted(totals)
