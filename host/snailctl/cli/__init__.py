"""The snailctl command line: click only (options, thin commands, rendering) over the pure core.

`main` is the console entry point and `python -m snailctl`; `cli` is the click group.
"""
from snailctl.cli.app import cli, main

__all__ = ["cli", "main"]
