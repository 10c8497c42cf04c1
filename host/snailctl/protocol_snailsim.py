"""pyserial URL handler of `snailsim://`: serial_for_url finds it once 'snailctl' is in protocol_handler_packages."""
from .sim.port import SimSerial as Serial

__all__ = ["Serial"]
