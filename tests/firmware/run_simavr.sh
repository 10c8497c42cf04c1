#!/bin/bash
# Runs an AVR test ELF in simavr through run_avr, bounded by emulated cycles (not wall time: a loaded
# machine only takes longer); passes only when the ELF ended on its PASS line with no FAIL.
# Usage: run_simavr.sh RUN_AVR FILE.elf [MAX_CYCLES]
# MAX_CYCLES defaults to 2.4e9 (150 s emulated): 4 times the longest ELF's 604 M cycles (player_tests;
# store_tests 36 M, core_tests 4 M). The wall-clock timeout only catches a stuck simulator: 600 s,
# 80 times player_tests' 7.5 s on a 2-core machine.
set -u
runner=$1
elf=$2
max_cycles=${3:-2400000000}
log=${elf%.elf}.log
timeout 600 "$runner" "$max_cycles" "$elf" >"$log" 2>&1
code=$?
grep -E '^(snailfw|suite|  |FAIL|PASS|run_avr)' "$log" | sed "s|^|$(basename "$elf"): |"
if [ $code -eq 124 ]; then echo "$(basename "$elf"): the simulator made no progress in 600 s of wall time"; exit 1; fi
if [ $code -ne 0 ] || grep -q 'FAIL' "$log" || ! grep -q 'PASS: ' "$log"; then exit 1; fi
