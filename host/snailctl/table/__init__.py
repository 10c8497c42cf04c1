"""What the firmware plays, no I/O: the servo calibration (`calibration`), the table's samples (`sampling`),
the builder that checks a gait against the servos and makes the table (`build`), how well a table plays a
gait from knots (`fidelity`), and the firmware's player twin, bit for bit (`player`).
"""
