"""Driving a board live: drive lines (commands) and the Driver that plays them on a connected board (driver)."""
