"""snailctl serve: one owner of a board's port, the bench in a browser, and the record of a live session."""
