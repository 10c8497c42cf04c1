"""The golden vectors' generators: protocol/generate.py writes protocol/vectors/*.vec from them.

They build their records with snailctl itself (the table builder, the player, the EEPROM record), so
that the firmware's C++ tests and the host tests check both sides against the same bytes.
"""


def files():
    """{file name in protocol/vectors/: its text} for every golden vector file."""
    from golden import frames, tables
    return {"tables.vec": "\n".join(tables.table_records()) + "\n",
            "frames.vec": "\n".join(frames.frame_records()) + "\n"}
