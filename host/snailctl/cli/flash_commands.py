"""snailctl flash: write the firmware this snailctl ships (or --hex FILE) to an UNO, verify, identify."""
import sys

import click

from snailctl.cli import json_out
from snailctl.cli.options import json_option, option, port_option


class _Bars:
    """One progress bar on stderr per avrdude phase (writing, verifying); outside a terminal, where a bar would
    show only its label, a line at each quarter ("writing: 25%")."""

    def __init__(self, tty=None):
        self.phase, self.bar, self.done = None, None, 0
        self.tty = sys.stderr.isatty() if tty is None else tty

    def __call__(self, phase, fraction):
        if phase != self.phase:
            self.close()
            self.phase, self.done = phase, 0
            if self.tty:
                self.bar = click.progressbar(length=100, label=f"{phase:9}", file=sys.stderr,
                                             show_eta=False).__enter__()
            else:
                click.echo(f"{phase}: 0%", err=True)
        percent = int(fraction * 100)
        if not self.tty:
            for quarter in (25, 50, 75, 100):
                if self.done < quarter <= percent:
                    click.echo(f"{phase}: {quarter}%", err=True)
            self.done = max(self.done, percent)
            return
        step = percent - self.done
        if step > 0:
            self.bar.update(step)
            self.done += step

    def close(self):
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
            self.bar = None


@click.command("flash")
@port_option
@option("--hex", "hex_path", metavar="FILE", default=None,
        help="Intel hex file to write instead of the snailfw this snailctl ships.")
@json_option
def flash_cmd(port_url, hex_path, as_json):
    """Write snailfw to the UNO through its bootloader (avrdude), verify it, then identify it.

    Needs avrdude on PATH. The UNO keeps its bootloader: this is what `make flash` does, without a
    toolchain, with the firmware built into this snailctl.

    \b
    Example:
      snailctl flash
      snailctl flash --port /dev/ttyACM0 --hex build/firmware/snailfw.hex
    """
    from snailctl.board import flash
    bars = _Bars()
    try:
        result = flash.flash(port_url, hex_path, progress=None if as_json else bars)
    finally:
        bars.close()
    if as_json:
        click.echo(json_out.dumps(result.as_dict()))
        return
    board = f" ({result.board})" if result.board else ""
    click.echo(f"flashed {result.port}{board}: {result.bytes_written} bytes written and verified "
               f"in {result.seconds:.1f} s")
    click.echo(f"snail board on {result.port}: snailfw protocol v{result.info['proto_version']}, "
               f"build {result.info['build_id']:08x}")
