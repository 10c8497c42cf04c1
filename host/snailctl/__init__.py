"""snailctl: plan, predict, upload and run gaits on the friction-driven three-foot snail robot."""
__version__ = "0.1.0"
