"""What a virtual board shows the host beyond its serial line: the one observer interface.

A real UNO has only its serial port. The simulated board (snailsim://) and the emulated firmware
(avrsim://) each hand the host an observer with these methods and types, so the core never asks
what kind of port it holds: it takes an observer or None. An observer only looks: what a board is (a
simulated robot's calibration, its robot file) is fixed when its port is opened (snailctl.board.ports).
"""
import abc


class BoardObserver(abc.ABC):
    """The board's clock, its servo pulses and (where simulated) its feet."""

    @abc.abstractmethod
    def sleep(self, seconds):
        """Let `seconds` pass on the board's clock (virtual time: at once; a real clock: that long)."""

    @abc.abstractmethod
    def clock_s(self):
        """The board's clock: seconds since its power-up (the port's open)."""

    @abc.abstractmethod
    def clear_pulses(self):
        """Forget the pulses put out so far (the session calls it just before START)."""

    @abc.abstractmethod
    def pulses(self):
        """The (tail, head) pulse in ticks of every 20 ms frame since power-up or the last clear_pulses(),
        oldest first: a numpy int64 array of shape (frames, 2)."""

    def feet_mm(self):
        """(x1, x2, x3) of the feet now in mm, or None where the board does not simulate them."""
        return None

    def playback_start_feet_mm(self):
        """(x1, x2, x3) in mm when the last START's ramp ended, or None (not simulated, or not yet)."""
        return None

    def feet_frames_mm(self):
        """The feet (x1, x2, x3) in mm after each frame of pulses(), a (frames, 3) numpy array, or None where the
        board does not simulate them (what a camera filming the robot would see: snailctl.video)."""
        return None


class PortObserver(BoardObserver):
    """A BoardObserver over a virtual port whose own sleep(), clear_pulses() and pulses() already keep the
    contract; a subclass adds the clock."""

    def __init__(self, port):
        self._port = port

    def sleep(self, seconds):
        self._port.sleep(seconds)

    def clear_pulses(self):
        self._port.clear_pulses()

    def pulses(self):
        return self._port.pulses()
