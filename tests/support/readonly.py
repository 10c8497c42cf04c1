"""Read-only files and folders that stay read-only for the test's own process, root included.

chmod alone does not stop root: CAP_DAC_OVERRIDE writes anyway. For root, read_only() also drops that
capability (and CAP_DAC_READ_SEARCH) from the calling thread's effective set while the files are read-only
(capset(2) acts on one thread: the test's), and raises it again afterwards. Linux only for root; any user
elsewhere.
"""
import contextlib
import ctypes
import ctypes.util
import os
import stat

_CAP_VERSION_3 = 0x20080522
_DAC_CAPS = (1 << 1) | (1 << 2)     # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH


class _Header(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _Data(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]


@contextlib.contextmanager
def unprivileged():
    """Inside: root's override of file permissions is off for this thread (nothing changes for another user)."""
    if os.geteuid() != 0:
        yield
        return
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    data = (_Data * 2)()
    if libc.capget(ctypes.byref(_Header(_CAP_VERSION_3, 0)), data) != 0:
        raise OSError(ctypes.get_errno(), "capget")
    saved = data[0].effective
    data[0].effective &= ~_DAC_CAPS
    if libc.capset(ctypes.byref(_Header(_CAP_VERSION_3, 0)), data) != 0:
        raise OSError(ctypes.get_errno(), "capset")
    try:
        yield
    finally:
        data[0].effective = saved
        libc.capset(ctypes.byref(_Header(_CAP_VERSION_3, 0)), data)


@contextlib.contextmanager
def read_only(*paths):
    """Inside: every path (a file or a folder) is read-only to this thread; afterwards as it was."""
    modes = [os.stat(p).st_mode for p in paths]
    for p, mode in zip(paths, modes):
        os.chmod(p, mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    try:
        with unprivileged():
            yield
    finally:
        for p, mode in zip(paths, modes):
            os.chmod(p, stat.S_IMODE(mode))
