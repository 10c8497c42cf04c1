"""The physics, no I/O: the robot files (`robot`), the feet's friction balance (`friction`), the quasi-static
model of the paper (`quasistatic`, `chain`), the dynamic model (`dynamic`), one entry for predict and sweep
(`predictions`), and measured pulses back into motion (`measure`).
"""
