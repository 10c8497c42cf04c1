#!/bin/bash
# Runs an AVR test ELF in simavr (bounded by a timeout); passes only on its PASS line and no FAIL.
set -u
elf=$1
log=${elf%.elf}.log
timeout 120 simavr -m atmega328p -f 16000000 "$elf" >"$log" 2>&1
code=$?
# simavr wraps each UART line in colour codes and a trailing dot.
sed -e 's/\x1b\[[0-9;]*m//g' -e 's/\.$//' "$log" | grep -E '^(snailfw|suite|  |FAIL|PASS)' | sed "s|^|$(basename "$elf"): |"
if [ $code -eq 124 ]; then echo "$(basename "$elf"): simavr timed out"; exit 1; fi
if grep -q 'FAIL' "$log" || ! grep -q 'PASS: ' "$log"; then exit 1; fi
