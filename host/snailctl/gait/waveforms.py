"""The waveform names, apart from the schedules' numpy code, so that a command line can offer them cheaply."""

WAVEFORMS = ("cosine-line", "cosine")
