"""The simulated snail board behind `snailsim://`: the protocol's second implementation, on a virtual clock.

link.py (framing, counters, reply cache) and dispatch.py (message semantics) mirror the firmware;
player.Player plays the table; eeprom.py holds the saved record (laid out by snailctl.store);
servo.py moves the servos and the feet; device.py runs the clock, the boot and the watchdog;
port.py is the pyserial port class that snailctl.protocol_snailsim hands to serial_for_url.
"""
