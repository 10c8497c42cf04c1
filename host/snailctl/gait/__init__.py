"""What to play, no I/O: the schedules of Table I (`schedule`, `waveforms`), phases as the user types them
(`phase`), gaits from knots (`knots`) and gait files (`gaitfile`).
"""
