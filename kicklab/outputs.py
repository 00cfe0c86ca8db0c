"""What the output files of kicklab's commands must be, checked before any work starts.

Light on purpose (no PyBullet, no OpenCV): commands use these checks and constants while
they parse their options, so ``kicklab --help`` and a bad option cost no physics import.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from kicklab.errors import KicklabError

#: Frames per second of a real-time video: one frame per 20 ms cycle (``world.CYCLE``).
FPS = 50
MIN_SIZE, MAX_SIZE = 32, 4096
#: Camera name -> unit direction from the target to the eye (robot faces +x).
CAMERAS: dict[str, tuple[float, float, float]] = {
    "follow": (-0.55, -0.70, 0.45),
    "side": (0.0, -0.96, 0.28),
    "top": (0.0, 0.0, 1.0),
    "behind": (-0.90, 0.0, 0.43),
}


def check_size(size: tuple[int, int]) -> tuple[int, int]:
    """Return ``size`` if it is a valid (width, height) for frames and videos, else raise."""
    w, h = size
    for name, v in (("width", w), ("height", h)):
        if not MIN_SIZE <= v <= MAX_SIZE:
            raise KicklabError(f"frame {name} {v} is out of range {MIN_SIZE}..{MAX_SIZE}")
        if v % 2:
            raise KicklabError(f"frame {name} {v} must be even (mp4v needs even sizes)")
    return w, h


def _probe(directory: Path) -> str | None:
    """None if a file can be created in ``directory`` (tried for real: permissions, a
    read-only mount, a full disk), else why not."""
    try:
        fd, name = tempfile.mkstemp(prefix=".kicklab-probe-", dir=directory)
    except OSError as e:
        return e.strerror or str(e)
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return None


def check_writable(path: str | os.PathLike, suffix: str | None = None) -> Path:
    """Return ``path`` if a file can be created there, else raise a ``KicklabError``."""
    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix:
        raise KicklabError(f"output {str(path)!r} must end in {suffix}")
    if path.is_dir():
        raise KicklabError(f"output {str(path)!r} is a directory")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise KicklabError(f"directory {str(parent)!r} of output {str(path)!r} does not exist")
    why = _probe(parent)
    if why is None and path.exists() and not os.access(path, os.W_OK):
        why = "permission denied"
    if why is not None:
        raise KicklabError(f"cannot write {str(path)!r}: {why.lower()}")
    return path


def check_frames_dir(directory: str | os.PathLike) -> Path:
    """Return ``directory`` if PNG frames can be written into it (created if missing)."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise KicklabError(f"frames directory {str(directory)!r} is a file")
    probe = directory
    while not probe.exists():
        probe = probe.parent
    why = "not a directory" if not probe.is_dir() else _probe(probe)
    if why is not None:
        raise KicklabError(f"cannot write frames into {str(directory)!r}: {why.lower()}")
    return directory

