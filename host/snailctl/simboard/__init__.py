"""The simulated snail board behind `snailsim://`: the protocol's second implementation, on a virtual clock.

One module per firmware file it mirrors: link.py (framing, counters, reply cache: link.cpp),
device.py (message semantics: device.cpp), board.py (the clock, UART, frame interrupt and watchdog:
the hw_ files), eeprom.py (the EEPROM cells and their write time). The table, the
player and the saved record are shared with the host (snailctl.wire.table, snailctl.table.player,
snailctl.wire.eeprom). servo.py is the robot: servos, L1 and L2, and the feet through the model.
The pyserial port is snailctl.urlhandler.protocol_snailsim.
"""
