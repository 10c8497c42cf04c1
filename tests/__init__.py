"""The snailctl test suite: firmware (C++ in tests/firmware), host, conformance, emulator."""
