"""pyserial's name for the avrsim:// handler (serial_for_url imports <package>.protocol_<scheme>)."""
from .avrsim import Serial

__all__ = ["Serial"]
