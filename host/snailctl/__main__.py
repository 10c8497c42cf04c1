"""python -m snailctl: the same command line as the `snailctl` program."""
from snailctl.cli import main

main()
