"""One owner of a port: a `snailctl serve` keeps a board's port open, and every other snailctl given that port
speaks through it, so an UNO is not reset by a second open.

The owner registers the port in the runtime directory ($SNAILCTL_RUNTIME_DIR, else $XDG_RUNTIME_DIR/snailctl,
else /tmp/snailctl-<uid>; a directory only its user may enter): `<key>.json` names the port, the owner's pid, its
page and `<key>.sock`, a Unix socket, where the key is a hash of the port as opened (a device path through its
symlinks, or the URL as given). session.connected() looks there first (find()); a live entry gives a ServedPort,
a serial-like object over that socket which carries the protocol's frames unchanged. The owner (LinkRelay) takes
each request frame a connection sends, makes the same request of the board under its own seq, through the one
LinkLock every user of the board holds for one exchange, and answers with the connection's seq: a retransmission
of the request just answered gets the same answer again, not a second request. An entry whose pid is gone is
stale: find() removes it and the port is opened as usual.

Bad cases, each one sentence: a second owner of a served port is refused naming the first; an entry whose owner
lives but does not answer its socket is a BoardError naming its pid (the port would be busy anyway); a runtime
directory of another user, or open to others, is refused; a connection whose owner goes away mid-request is a
lost link (BoardError through BoardClient._io); two clients uploading tables through one owner at once corrupt
each other's uploads (the board takes one upload at a time): the board's CRC check then refuses the table.
"""
import contextlib
import hashlib
import json
import logging
import os
import select
import socket
import stat
import tempfile
import threading
import time

import serial

from snailctl.board import ports
from snailctl.errors import BoardError
from snailctl.wire import messages
from snailctl.wire.codec import FrameDecoder, encode_frame

log = logging.getLogger("snailctl.link")
RUNTIME_ENV = "SNAILCTL_RUNTIME_DIR"
ENTRY_BYTES_MAX = 64 * 1024     # a registry entry: a port's URL (16 KiB at most) and a few fields
CONNECT_TIMEOUT_S = 2.0         # a served port's socket that does not accept within this is not answering
RELAY_CONNECTIONS_MAX = 32      # connections one owner serves at once (each a thread); more are refused


def runtime_dir(create=False):
    """The registry's directory (module docstring); with create, made (mode 0700) if missing. BoardError if it
    belongs to another user or others may write into it."""
    base = os.environ.get(RUNTIME_ENV)
    if not base:
        xdg = os.environ.get("XDG_RUNTIME_DIR")
        base = os.path.join(xdg, "snailctl") if xdg else os.path.join(tempfile.gettempdir(), f"snailctl-{os.getuid()}")
    if create:
        os.makedirs(base, mode=0o700, exist_ok=True)
    try:
        info = os.stat(base)
    except FileNotFoundError:
        return base
    if info.st_uid != os.getuid() or info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise BoardError(f"the runtime directory {base} belongs to another user or others may write to it: "
                         f"set {RUNTIME_ENV} to a directory of your own")
    return base


def port_key(url):
    """The registry key of a port: the device path with its symlinks resolved (/dev/serial/by-id/... and
    /dev/ttyACM0 are one port), or the URL as given; hashed (a socket's path is at most 107 bytes)."""
    canonical = url if "://" in url else os.path.realpath(url)
    return hashlib.sha256(canonical.encode("utf-8", "surrogateescape")).hexdigest()[:20]


def _paths(url, directory):
    key = port_key(url)
    return os.path.join(directory, key + ".json"), os.path.join(directory, key + ".sock")


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_entry(url, directory=None):
    """The live registry entry (a dict: url, pid, socket, http) of `url`, or None; a stale one is removed."""
    if os.name == "nt":
        return None       # no Unix sockets: every command opens its port
    directory = runtime_dir() if directory is None else directory
    entry_path, _ = _paths(url, directory)
    try:
        with open(entry_path, "rb") as f:
            entry = json.loads(f.read(ENTRY_BYTES_MAX).decode("utf-8"))
        pid = int(entry["pid"])
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError, UnicodeDecodeError):
        entry, pid = None, 0    # a damaged entry: its owner cannot be told, so it is stale
    if entry is not None and pid and _alive(pid):
        return entry
    log.info("removed the stale entry of %s (pid %s is gone)", url, pid or "unknown")
    with contextlib.suppress(FileNotFoundError):
        os.unlink(entry_path)
    if entry is not None and isinstance(entry.get("socket"), str):
        with contextlib.suppress(OSError):
            os.unlink(entry["socket"])
    return None


def find(url, directory=None):
    """A ServedPort to the owner of `url`, or None when nothing serves it (the caller opens the port)."""
    if url == ports.AUTO:
        try:
            url = ports.resolve(url)
        except BoardError:
            return None      # no UNO, or several: opening says so
    entry = read_entry(url, directory)
    if entry is None:
        return None
    try:
        port = ServedPort(entry["socket"], url)
    except OSError as e:
        raise BoardError(f"snailctl serve (pid {entry['pid']}) owns {url} but does not answer on its socket "
                         f"{entry['socket']} ({os.strerror(e.errno) if e.errno else e}): stop it, or wait until "
                         "it has started") from None
    log.info("talking to the board on %s through snailctl serve (pid %s, %s) instead of opening the port",
             url, entry["pid"], entry.get("http") or entry["socket"])
    return port


class ServedPort:
    """The pyserial calls BoardClient makes (read, write, in_waiting, timeout, close), over a served port's socket."""

    def __init__(self, socket_path, name):
        self.port = name
        self.timeout = None
        self._buffer = bytearray()
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.settimeout(CONNECT_TIMEOUT_S)
        try:
            self._sock.connect(socket_path)
        except OSError:
            self._sock.close()
            raise
        self._sock.settimeout(None)
        self.is_open = True

    def _pull(self, wait_s):
        """Read what the socket has within wait_s (0: only what is there) into the buffer."""
        ready, _, _ = select.select([self._sock], [], [], max(0.0, wait_s))
        if not ready:
            return
        try:
            data = self._sock.recv(65536)
        except OSError as e:
            raise serial.SerialException(f"the snailctl serve that owns the port went away ({e})") from None
        if not data:
            raise serial.SerialException("the snailctl serve that owns the port closed the connection")
        self._buffer += data

    @property
    def in_waiting(self):
        self._pull(0)
        return len(self._buffer)

    def read(self, size=1):
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        while len(self._buffer) < size:
            left = 3600.0 if deadline is None else deadline - time.monotonic()
            if left <= 0:
                break
            self._pull(left)
        out, self._buffer = bytes(self._buffer[:size]), self._buffer[size:]
        return out

    def write(self, data):
        try:
            self._sock.sendall(bytes(data))
        except OSError as e:
            raise serial.SerialException(f"the snailctl serve that owns the port went away ({e})") from None
        return len(data)

    def close(self):
        if self.is_open:
            self.is_open = False
            self._sock.close()


class LinkLock:
    """The one lock over a BoardClient shared by threads, held for one exchange at a time; an urgent holder (an
    emergency stop) goes before every ordinary one waiting."""

    def __init__(self):
        self._cond = threading.Condition()
        self._held = False
        self._urgent_waiting = 0

    @contextlib.contextmanager
    def hold(self, urgent=False):
        with self._cond:
            self._urgent_waiting += urgent
            while self._held or (not urgent and self._urgent_waiting):
                self._cond.wait()
            self._urgent_waiting -= urgent
            self._held = True
        try:
            yield
        finally:
            with self._cond:
                self._held = False
                self._cond.notify_all()


class LinkRelay:
    """The owner's end of a served port: registers `url` and answers each connection's request frames by making
    the same requests of `board` (a connected BoardClient) under `lock` (module docstring)."""

    def __init__(self, board, url, lock, http=None, directory=None):
        self.board, self.url, self.lock, self.http = board, url, lock, http
        self.directory = runtime_dir(create=True) if directory is None else directory
        self.entry_path, self.socket_path = _paths(url, self.directory)
        self.requests = 0            # requests relayed, for tests and the page
        self._server = None
        self._threads = []
        self._connections = set()
        self._closing = False

    def start(self):
        """Bind the socket and write the entry; BoardError if a live owner has the port already."""
        entry = read_entry(self.url, self.directory)
        if entry is not None:
            raise BoardError(f"{self.url} is served already by snailctl serve (pid {entry['pid']}"
                             f"{', ' + entry['http'] if entry.get('http') else ''}): use that one, or stop it first")
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.socket_path)
        self._server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._server.bind(self.socket_path)
        os.chmod(self.socket_path, 0o600)
        self._server.listen(8)
        tmp = self.entry_path + f".{os.getpid()}.tmp"
        with open(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), "w", encoding="utf-8") as f:
            json.dump({"url": self.url, "pid": os.getpid(), "socket": self.socket_path, "http": self.http}, f)
        os.replace(tmp, self.entry_path)
        thread = threading.Thread(target=self._accept, name="snailctl-relay", daemon=True)
        thread.start()
        self._threads.append(thread)
        return self

    def close(self):
        """Remove the entry and the socket, end every connection."""
        self._closing = True
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.entry_path)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.socket_path)
        if self._server is not None:
            with contextlib.suppress(OSError):
                self._server.shutdown(socket.SHUT_RDWR)
            self._server.close()
        for conn in list(self._connections):
            with contextlib.suppress(OSError):
                conn.shutdown(socket.SHUT_RDWR)

    def _accept(self):
        while not self._closing:
            try:
                conn, _ = self._server.accept()
            except OSError:
                return
            if len(self._connections) >= RELAY_CONNECTIONS_MAX:
                conn.close()
                continue
            self._connections.add(conn)
            threading.Thread(target=self._serve, args=(conn,), name="snailctl-relay-conn", daemon=True).start()

    def _serve(self, conn):
        decoder, last = FrameDecoder(), None     # last: (request frame's bytes, the answer sent)
        try:
            while True:
                data = conn.recv(4096)
                if not data:
                    return
                for frame in decoder.feed(data):
                    if not frame.crc_ok:
                        continue
                    key = (frame.seq, frame.msg, bytes(frame.payload))
                    if last is not None and last[0] == key:
                        conn.sendall(last[1])        # a retransmission: the same answer, not a second request
                        continue
                    with self.lock.hold():
                        payload = self.board.exchange(frame.msg, bytes(frame.payload))
                    self.requests += 1
                    answer = encode_frame(frame.seq, messages.reply_msg(frame.msg), payload)
                    last = (key, answer)
                    conn.sendall(answer)
        except (OSError, BoardError) as e:
            log.info("relay connection ended: %s", e)
        finally:
            self._connections.discard(conn)
            conn.close()
