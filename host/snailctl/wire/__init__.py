"""The wire protocol without I/O, shared by the host's client and the simulated board.

defs.py (generated from protocol/snailproto.toml), codec.py (frames: COBS, CRC, decoder),
messages.py (payloads), table.py (table bytes and checks), eeprom.py (the saved record).
"""
