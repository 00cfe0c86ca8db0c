"""Offscreen frames of a world, overlays on them, and video / PNG writing.

Frames are data: ``Renderer.frame()`` returns an RGB ``np.uint8`` array of
shape (height, width, 3), rendered by the world's own client with Bullet's
CPU tiny renderer (no display needed).  Overlays (cycle, phase, ball track,
ball end, distance, fell) are drawn onto that array with OpenCV.  Writing is
separate: ``VideoWriter`` / ``write_video`` (OpenCV ``mp4v``, atomic: temp file
then rename) and ``FrameWriter`` / ``write_frames`` (numbered PNGs).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import cv2
import numpy as np

from kicklab.atomic import user_file_mode
from kicklab.bullet import pybullet
from kicklab.errors import KicklabError
from kicklab.outputs import (  # noqa: F401  (re-exported: the checks are render's too)
    CAMERAS,
    FPS,
    MAX_SIZE,
    MIN_SIZE,
    check_frames_dir,
    check_size,
    check_writable,
)
from kicklab.world import World

_WHITE, _YELLOW, _RED, _CYAN = (255, 255, 255), (255, 220, 0), (255, 60, 60), (0, 220, 255)
_MAGENTA = (255, 60, 255)
#: radius of the ring drawn around a multi-directional kick's desired ball end, m
TARGET_RING_M = 0.5


@dataclass(frozen=True)
class Overlay:
    """What is drawn on one frame; every field is optional."""

    cycle: int | None = None  #: cycle number since the episode started
    phase: str = ""  #: scenario phase name, e.g. "step", "kick", "stability"
    #: past ball positions (world x, y, z), oldest first, drawn as a track
    ball_track: Sequence[Sequence[float]] = ()
    #: where the ball ends (world x, y), drawn as a marker and kept in view
    ball_end: Sequence[float] | None = None
    distance: float | None = None  #: kick distance, m
    fell: bool | None = None  #: the robot fell (shown only when True)
    title: str = ""  #: free text in the top-right corner, e.g. "episode 1/3"
    ball_ring: bool = True  #: circle the ball, which is small and white on white lines
    #: the desired kick (x0, y0, direction deg, distance m) of a multi-directional task,
    #: drawn as an arrow from the ball's start and a ring of ``TARGET_RING_M`` at its end
    target: Sequence[float] | None = None


class _Camera:
    """Smoothed camera state: look-at target and distance."""

    target: np.ndarray | None = None
    distance: float = 0.0
    view: list[float] = field(default_factory=list)
    proj: list[float] = field(default_factory=list)


class Renderer:
    """RGB frames of a world from a camera that follows robot and ball."""

    def __init__(self, world: World, size: tuple[int, int] = (640, 360),
                 camera: str = "follow", smoothing: float = 0.15,
                 fov_deg: float = 45.0, shadows: bool = False) -> None:
        if camera not in CAMERAS:
            raise KicklabError(f"unknown camera {camera!r}; valid cameras: {', '.join(CAMERAS)}")
        self.world = world
        self.size = check_size(size)
        self.camera = camera
        self.smoothing = smoothing
        self.fov_deg = fov_deg
        self.shadows = shadows
        self._cam = _Camera()
        self._hide_ball_ground()

    def _hide_ball_ground(self) -> None:
        """Make the ball's own ground plane invisible (visual only, physics untouched).

        It has no visual shape, so Bullet draws its collision plane, a checkerboard
        over the green field; alpha 0 also makes the tiny renderer skip it.
        """
        self.world.client.changeVisualShape(self.world.ball_ground, -1,
                                            rgbaColor=[0, 0, 0, 0], textureUniqueId=-1)

    def reset(self) -> None:
        """Forget the smoothed camera state (call at the start of each episode)."""
        self._cam = _Camera()

    # --- camera -------------------------------------------------------------------
    def _focus(self, extra: Sequence[Sequence[float]]) -> tuple[np.ndarray, float]:
        """Target (midpoint of torso, ball and the ``extra`` ground points) and its spread."""
        torso = self.world.torso_pose()[0]
        ball = self.world.ball_state()[0]
        points = [torso[:2], ball[:2], *(np.asarray(p, dtype=float)[:2] for p in extra)]
        pts = np.array(points)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = np.append((lo + hi) / 2, 0.2)
        return centre, float(np.linalg.norm(hi - lo))

    def _update_camera(self, extra: Sequence[Sequence[float]]) -> None:
        target, spread = self._focus(extra)
        distance = 1.2 + 0.45 * spread / math.tan(math.radians(self.fov_deg / 2))
        cam, a = self._cam, self.smoothing
        if cam.target is None:
            cam.target, cam.distance = target, distance
        else:
            cam.target = (1 - a) * cam.target + a * target
            cam.distance = (1 - a) * cam.distance + a * distance
        eye = cam.target + cam.distance * np.array(CAMERAS[self.camera])
        up = (0, 1, 0) if self.camera == "top" else (0, 0, 1)  # top: +x to the right
        c, (w, h) = self.world.client, self.size
        cam.view = c.computeViewMatrix(eye.tolist(), cam.target.tolist(), up)
        cam.proj = c.computeProjectionMatrixFOV(self.fov_deg, w / h, 0.05, 200.0)

    def project(self, points: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
        """Pixel (x, y) of world points in the last frame, and which lie in front of it."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        view = np.array(self._cam.view).reshape(4, 4).T  # pybullet is column-major
        proj = np.array(self._cam.proj).reshape(4, 4).T
        clip = (proj @ view @ np.c_[pts, np.ones(len(pts))].T).T
        front = clip[:, 3] > 1e-6
        ndc = clip[:, :2] / np.where(front, clip[:, 3], 1.0)[:, None]
        w, h = self.size
        pix = np.c_[(ndc[:, 0] + 1) * 0.5 * w, (1 - ndc[:, 1]) * 0.5 * h]
        return pix, front

    # --- frames -------------------------------------------------------------------
    def frame(self, overlay: Overlay | None = None) -> np.ndarray:
        """Render the world now, draw ``overlay`` on it, return RGB uint8 (h, w, 3)."""
        overlay = overlay or Overlay()
        self._update_camera(_outcome_points(overlay))
        w, h = self.size
        img = self.world.client.getCameraImage(
            w, h, self._cam.view, self._cam.proj, renderer=pybullet.ER_TINY_RENDERER,
            lightDirection=[-2, -3, 6], shadow=int(self.shadows),
            flags=pybullet.ER_NO_SEGMENTATION_MASK)[2]
        rgb = np.ascontiguousarray(np.asarray(img, dtype=np.uint8).reshape(h, w, 4)[:, :, :3])
        draw_overlay(rgb, overlay, self)
        return rgb


# --- overlays ---------------------------------------------------------------------
def _target_end(target: Sequence[float]) -> tuple[float, float]:
    """The desired ball end (x, y) of a target (x0, y0, direction deg, distance m)."""
    x0, y0, direction, distance = (float(v) for v in target)
    a = math.radians(direction)
    return x0 + distance * math.cos(a), y0 + distance * math.sin(a)


def _outcome_points(overlay: Overlay) -> list[Sequence[float]]:
    """Ground points the camera keeps in view besides torso and ball: once the outcome is
    shown, the ball's end and the desired end."""
    if overlay.ball_end is None:
        return []
    return [overlay.ball_end, *([_target_end(overlay.target)] if overlay.target else [])]


def _text(img: np.ndarray, text: str, org: tuple[int, int], color, scale: float) -> None:
    """Text on a translucent dark box, so it reads on grass, lines and sky."""
    font, thick = cv2.FONT_HERSHEY_SIMPLEX, 1 if scale < 0.55 else 2
    (tw, th), base = cv2.getTextSize(text, font, scale, thick)
    x, y = org
    x0, y0 = max(x - 3, 0), max(y - th - 3, 0)
    x1, y1 = min(x + tw + 3, img.shape[1]), min(y + base + 1, img.shape[0])
    if x1 > x0 and y1 > y0:
        box = img[y0:y1, x0:x1]
        box[:] = (box * 0.45).astype(np.uint8)
    cv2.putText(img, text, org, font, scale, color, thick, cv2.LINE_AA)


def _draw_track(img: np.ndarray, overlay: Overlay, renderer: Renderer) -> None:
    if len(overlay.ball_track) < 2:
        return
    pix, front = renderer.project(overlay.ball_track)
    pts = np.round(pix[front]).astype(np.int32)
    if len(pts) >= 2:
        cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, _YELLOW, 2, cv2.LINE_AA)


def _draw_ball(img: np.ndarray, overlay: Overlay, renderer: Renderer, scale: float) -> None:
    if not overlay.ball_ring:
        return
    pix, front = renderer.project([renderer.world.ball_state()[0]])
    if front[0]:
        centre = tuple(int(round(v)) for v in pix[0])
        cv2.circle(img, centre, max(6, round(12 * scale)), _YELLOW, 1, cv2.LINE_AA)


def _draw_end(img: np.ndarray, overlay: Overlay, renderer: Renderer, scale: float) -> None:
    if overlay.ball_end is None:
        return
    x, y = (float(v) for v in overlay.ball_end[:2])
    pix, front = renderer.project([(x, y, 0.0)])
    if not front[0]:
        return
    h, w = img.shape[:2]
    px, py = (int(round(v)) for v in pix[0])
    px, py = min(max(px, 0), w - 1), min(max(py, 0), h - 1)  # pinned to the border
    r = max(4, round(8 * scale))
    cv2.drawMarker(img, (px, py), _CYAN, cv2.MARKER_TILTED_CROSS, 2 * r, 2, cv2.LINE_AA)
    cv2.circle(img, (px, py), r, _CYAN, 2, cv2.LINE_AA)
    label = "end" if overlay.distance is None else f"{overlay.distance:.2f} m"
    _text(img, label, (min(px + r + 2, w - 6 * len(label) - 4), max(py - r, 12)), _CYAN,
          0.5 * scale)


def _draw_target(img: np.ndarray, overlay: Overlay, renderer: Renderer, scale: float) -> None:
    """The desired kick: an arrow from the ball's start along the desired direction, as
    long as the desired distance, and a ring around its end."""
    if overlay.target is None:
        return
    x0, y0 = (float(v) for v in overlay.target[:2])
    tx, ty = _target_end(overlay.target)
    ring = [(tx + TARGET_RING_M * math.cos(t), ty + TARGET_RING_M * math.sin(t), 0.0)
            for t in np.linspace(0.0, 2 * math.pi, 49)]
    pix, front = renderer.project([(x0, y0, 0.0), (tx, ty, 0.0), *ring])
    thick = max(1, round(2 * scale))
    if front[0] and front[1]:
        start, end = (tuple(int(round(v)) for v in pix[i]) for i in (0, 1))
        cv2.arrowedLine(img, start, end, _MAGENTA, thick, cv2.LINE_AA, tipLength=0.04)
    pts = np.round(pix[2:][front[2:]]).astype(np.int32)
    if len(pts) >= 2:
        cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, _MAGENTA, thick, cv2.LINE_AA)


def _draw_labels(img: np.ndarray, overlay: Overlay, scale: float) -> None:
    h, w = img.shape[:2]
    step = round(22 * scale)
    lines = []
    if overlay.cycle is not None:
        lines.append((f"cycle {overlay.cycle}", _WHITE))
    if overlay.phase:
        lines.append((f"phase {overlay.phase}", _WHITE))
    if overlay.target is not None:
        lines.append((f"desired {overlay.target[2]:+.0f} deg, {overlay.target[3]:.1f} m",
                      _MAGENTA))
    if overlay.distance is not None:
        lines.append((f"distance {overlay.distance:.2f} m", _CYAN))
    if overlay.fell:
        lines.append(("FELL", _RED))
    for i, (text, color) in enumerate(lines):
        _text(img, text, (6, step * (i + 1)), color, 0.6 * scale)
    if overlay.title:
        (tw, _), _ = cv2.getTextSize(overlay.title, cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale, 1)
        _text(img, overlay.title, (max(w - tw - 8, 0), step), _WHITE, 0.6 * scale)


def draw_overlay(img: np.ndarray, overlay: Overlay, renderer: Renderer) -> None:
    """Draw ``overlay`` in place on an RGB frame just made by ``renderer``."""
    scale = max(0.35, img.shape[0] / 480)
    _draw_track(img, overlay, renderer)
    _draw_ball(img, overlay, renderer, scale)
    _draw_target(img, overlay, renderer, scale)
    _draw_end(img, overlay, renderer, scale)
    _draw_labels(img, overlay, scale)


# --- episodes --------------------------------------------------------------------
class EpisodeRecorder:
    """Turns an episode's per-cycle callbacks into overlaid frames for a sink.

    Pass ``on_cycle`` as the episode runner's callback (it reads ``cycle``,
    ``phase`` and ``ball_pos`` of each cycle's info), then call ``finish`` with
    the episode's result (``ball_end``, ``distance``, ``fell``): it appends
    ``hold`` still frames that show the outcome while the camera pulls back to
    the ball's end point.  A cycle number that does not grow starts a new
    attempt (a scenario that retries its start): the track and camera restart.
    """

    def __init__(self, renderer: Renderer, sink: Callable[[np.ndarray], object],
                 title: str = "", hold: int = FPS,
                 target: Callable[[], Sequence[float]] | None = None) -> None:
        self.renderer, self.sink, self.title, self.hold = renderer, sink, title, hold
        self.target = target  #: the episode's desired kick, read each frame (multidir)
        self.track: list[np.ndarray] = []
        self.frames = 0
        self.last_cycle = -1
        renderer.reset()

    def _emit(self, overlay: Overlay) -> None:
        self.sink(self.renderer.frame(overlay))
        self.frames += 1

    def on_cycle(self, info) -> None:
        """Render the world after one cycle (an episode runner's ``on_cycle``)."""
        if info.cycle <= self.last_cycle:
            self.track.clear()
            self.renderer.reset()
        self.track.append(np.asarray(info.ball_pos, dtype=float))
        self.last_cycle = info.cycle
        self._emit(Overlay(cycle=info.cycle, phase=info.phase, ball_track=self.track,
                           title=self.title, target=self._target()))

    def _target(self) -> Sequence[float] | None:
        return None if self.target is None else tuple(self.target())

    def finish(self, result, origin: Sequence[float] = (0.0, 0.0)) -> None:
        """Append the still frames that show the episode's outcome.

        ``result.ball_end`` is relative to ``origin``, the ball's start in the world.
        """
        end = np.asarray(result.ball_end, dtype=float)[:2] + np.asarray(origin, dtype=float)
        overlay = Overlay(cycle=max(self.last_cycle, 0), phase="result", ball_track=self.track,
                          ball_end=tuple(end), distance=float(result.distance),
                          fell=bool(result.fell), title=self.title, target=self._target())
        for _ in range(self.hold):
            self._emit(overlay)


# --- writing ----------------------------------------------------------------------
class VideoWriter:
    """An ``mp4v`` video written to a temp file and renamed onto ``path`` on success.

    Use as a context manager; on an exception the temp file is removed and
    ``path`` is left as it was.
    """

    def __init__(self, path: str | os.PathLike, fps: float = FPS) -> None:
        self.path = check_writable(path, ".mp4")
        self.fps = fps
        self.frames = 0
        self._tmp: Path | None = None
        self._writer: cv2.VideoWriter | None = None
        self._size: tuple[int, int] | None = None

    def _open(self, size: tuple[int, int]) -> None:
        check_size(size)
        try:
            fd, name = tempfile.mkstemp(prefix=f".{self.path.stem}.", suffix=".part.mp4",
                                        dir=self.path.parent if str(self.path.parent) else ".")
        except OSError as e:
            raise KicklabError(f"cannot write {str(self.path)!r}: "
                               f"{(e.strerror or str(e)).lower()}") from None
        os.close(fd)
        self._tmp, self._size = Path(name), size
        self._writer = cv2.VideoWriter(name, cv2.VideoWriter_fourcc(*"mp4v"), self.fps, size)
        if not self._writer.isOpened():
            self._discard()
            raise KicklabError(f"cannot open a video writer for {str(self.path)!r}")

    def write(self, frame: np.ndarray) -> None:
        """Append one RGB uint8 frame; every frame must have the first frame's size."""
        h, w = frame.shape[:2]
        if self._writer is None:
            self._open((w, h))
        if (w, h) != self._size:
            raise ValueError(f"frame size {w}x{h} differs from the video's "
                             f"{self._size[0]}x{self._size[1]}")
        self._writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self) -> None:
        """Finish the file and move it onto ``path``; safe to call twice."""
        if self._writer is None:
            if self.frames == 0 and self._tmp is None:
                raise KicklabError(f"no frames to write to {str(self.path)!r}")
            return
        self._writer.release()
        self._writer = None
        os.chmod(self._tmp, user_file_mode())  # mkstemp made it 0o600
        os.replace(self._tmp, self.path)
        self._tmp = None

    def _discard(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        if self._tmp is not None:
            self._tmp.unlink(missing_ok=True)
            self._tmp = None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:
            self._discard()


class FrameWriter:
    """Numbered PNG frames ``frame_00000.png``, ... in a directory (created if missing)."""

    def __init__(self, directory: str | os.PathLike) -> None:
        self.directory = check_frames_dir(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.frames = 0

    def write(self, frame: np.ndarray) -> Path:
        """Write one RGB uint8 frame as the next PNG; return its path."""
        path = self.directory / f"frame_{self.frames:05d}.png"
        tmp = path.with_name(f".{path.name}.part.png")
        if not cv2.imwrite(str(tmp), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)):
            tmp.unlink(missing_ok=True)
            raise KicklabError(f"cannot write frame {str(path)!r}")
        os.replace(tmp, path)
        self.frames += 1
        return path


def write_video(frames: Iterable[np.ndarray], fps: float, path: str | os.PathLike) -> int:
    """Write RGB frames as an ``mp4v`` video at ``path`` atomically; return the frame count."""
    with VideoWriter(path, fps) as video:
        for f in frames:
            video.write(f)
    return video.frames


def write_frames(frames: Iterable[np.ndarray], directory: str | os.PathLike) -> int:
    """Write RGB frames as numbered PNGs into ``directory``; return the frame count."""
    out = FrameWriter(directory)
    for f in frames:
        out.write(f)
    return out.frames
