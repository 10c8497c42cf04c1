#!/bin/bash
# Prints snailfw's flash and RAM use and the Timer1 frame interrupt's worst case in cycles (simavr).
set -euo pipefail
cd "$(dirname "$0")/.."
make --no-print-directory bench-firmware
