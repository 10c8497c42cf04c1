"""Gait design: the fastest and the most efficient periodic gaits the servos allow (no I/O, no printing)."""
