"""The mathematics, no I/O: schedules, phases, the quasi-static model, calibration, the table builder,
the bit-exact twin of the firmware's player, and measured pulses back into motion.
"""
