"""PyBullet, imported and connected without its banner on stdout.

PyBullet's C code prints to the process's stdout (file descriptor 1) when it is imported
("pybullet build time ..."), when a client connects ("argv[0]=") and when the constraint
solver is chosen ("PyBullet: Constraint Solver ...", "switched solver"), and its import
banner to stderr.  None of it is the command's output, and ``2>/dev/null`` cannot
silence the stdout part; so every PyBullet import and connection of kicklab goes through
this module, which points those descriptors at /dev/null for the duration.  Python
exceptions still raise.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator


def _flush_c_stdio() -> None:
    """Flush the C library's stdio buffers (PyBullet's printf output may sit there)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def c_stdout_silenced(fds: tuple[int, ...] = (1,)) -> Iterator[None]:
    """Send what the process writes to these descriptors (default: stdout) to /dev/null
    while the block runs."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError, OSError):
            stream.flush()
    _flush_c_stdio()
    saved = {}
    with contextlib.ExitStack() as restore:
        for fd in fds:
            try:
                saved[fd] = os.dup(fd)
            except OSError:  # not open: nothing to protect
                continue
            restore.callback(_restore, fd, saved[fd])
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, fd)
            os.close(devnull)
        yield
        _flush_c_stdio()


def _restore(fd: int, saved: int) -> None:
    os.dup2(saved, fd)
    os.close(saved)


# the import banner ("pybullet build time") goes to stderr; a real import error raises
with c_stdout_silenced((1, 2)):
    import pybullet  # noqa: E402  (re-exported: kicklab imports PyBullet from here)
    from pybullet_utils.bullet_client import BulletClient  # noqa: E402


def connect() -> BulletClient:
    """A new physics client of its own (``DIRECT``: no window), connected quietly."""
    with c_stdout_silenced():
        return BulletClient(connection_mode=pybullet.DIRECT)


__all__ = ["BulletClient", "c_stdout_silenced", "connect", "pybullet"]
