"""Invariants of the renderer and of video / PNG writing."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from kicklab.errors import KicklabError
from kicklab.render import (
    CAMERAS,
    EpisodeRecorder,
    Overlay,
    Renderer,
    check_size,
    write_frames,
    write_video,
)


def _read_video(path) -> tuple[int, tuple[int, int] | None]:
    cap = cv2.VideoCapture(str(path))
    count, size = 0, None
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        count, size = count + 1, (frame.shape[1], frame.shape[0])
    cap.release()
    return count, size


def _frames(n: int, size=(160, 120)) -> list[np.ndarray]:
    w, h = size
    return [np.full((h, w, 3), (10 * i) % 256, np.uint8) for i in range(n)]


@pytest.mark.parametrize("camera", list(CAMERAS))
def test_frame_has_requested_size_and_is_not_blank(world, camera):
    """Every camera gives an RGB uint8 frame of the asked size with real content."""
    frame = Renderer(world, size=(160, 120), camera=camera).frame()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10, "frame is nearly one colour"
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20


def test_projected_ball_is_where_the_ball_is_drawn(world):
    """The overlay projection puts the ball's centre on white (ball) pixels."""
    renderer = Renderer(world, size=(320, 240), camera="side")
    frame = renderer.frame(Overlay(ball_ring=False))
    pix, front = renderer.project([world.ball_state()[0]])
    x, y = np.round(pix[0]).astype(int)
    assert front[0] and 0 <= x < 320 and 0 <= y < 240
    assert frame[y, x].min() > 180, f"pixel {frame[y, x]} at the ball is not white"


def test_overlay_changes_the_frame(world):
    """An overlay with text and a track draws on the frame; without one the frame is bare."""
    renderer = Renderer(world, size=(320, 240))
    bare = renderer.frame(Overlay(ball_ring=False))
    again = renderer.frame(Overlay(ball_ring=False))
    marked = renderer.frame(Overlay(cycle=7, phase="kick", distance=3.2, fell=True,
                                    ball_track=[(0, 0, 0.04), (0.3, 0, 0.1)]))
    assert np.array_equal(bare, again)
    assert (np.abs(marked.astype(int) - bare).sum(axis=2) > 30).sum() > 200


def test_unknown_camera_lists_valid_ones(world):
    """An unknown camera name is a user error naming the valid cameras."""
    with pytest.raises(KicklabError, match="follow"):
        Renderer(world, camera="fisheye")


@pytest.mark.parametrize("size", [(16, 120), (160, 8000), (161, 120)])
def test_bad_sizes_are_user_errors(size):
    """Too small, too large or odd frame sizes are rejected."""
    with pytest.raises(KicklabError):
        check_size(size)


def test_video_has_every_frame_at_its_size(tmp_path):
    """A written video plays back with the same frame count and size."""
    out = tmp_path / "v.mp4"
    assert write_video(_frames(7), 50, out) == 7
    assert _read_video(out) == (7, (160, 120))


def test_video_write_leaves_no_temp_file(tmp_path):
    """After a successful write only the video itself is in its directory."""
    write_video(_frames(3), 50, tmp_path / "v.mp4")
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]


def test_failed_video_write_keeps_old_file_and_no_temp(tmp_path):
    """A write that fails midway leaves the previous file untouched and no temp file."""
    out = tmp_path / "v.mp4"
    out.write_bytes(b"old")

    def broken():
        yield from _frames(2)
        raise RuntimeError("simulation broke")

    with pytest.raises(RuntimeError):
        write_video(broken(), 50, out)
    assert out.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]


def test_png_frames_are_numbered_and_sized(tmp_path):
    """write_frames writes one readable PNG per frame, in order."""
    assert write_frames(_frames(3), tmp_path / "f") == 3
    names = sorted(p.name for p in (tmp_path / "f").iterdir())
    assert names == ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
    assert cv2.imread(str(tmp_path / "f" / names[2])).shape == (120, 160, 3)


def test_recorder_gives_one_frame_per_cycle_plus_hold(world):
    """The episode recorder emits a frame per cycle and `hold` frames for the result."""
    frames = []
    rec = EpisodeRecorder(Renderer(world, size=(96, 64)), frames.append, hold=4)
    for k in range(3):
        world.cycle()
        rec.on_cycle(SimpleNamespace(cycle=k, phase="step", world=world,
                                     ball_pos=world.ball_state()[0], trigger_cycle=None))
    rec.finish(SimpleNamespace(ball_end=np.array([2.0, 0.1]), distance=2.0, fell=False))
    assert len(frames) == rec.frames == 7
    assert all(f.shape == (64, 96, 3) for f in frames)


def test_multidir_target_is_drawn_where_it_projects(world):
    """A desired kick's arrow and ring are drawn in magenta at the projected target."""
    from kicklab.render import TARGET_RING_M

    renderer = Renderer(world, size=(320, 240), camera="top")
    bare = renderer.frame(Overlay(ball_ring=False))
    target = (0.0, 0.0, 0.0, 1.0)  # 1 m straight ahead: in view of the top camera
    drawn = renderer.frame(Overlay(ball_ring=False, target=target))
    magenta = (drawn[:, :, 0] > 200) & (drawn[:, :, 1] < 120) & (drawn[:, :, 2] > 200)
    assert magenta.sum() > 50 and not np.array_equal(bare, drawn)
    ring = [(1.0 + TARGET_RING_M * np.cos(t), TARGET_RING_M * np.sin(t), 0.0)
            for t in np.linspace(0, 2 * np.pi, 12, endpoint=False)]
    pix, front = renderer.project(ring)
    inside = [(int(round(x)), int(round(y))) for (x, y), f in zip(pix, front)
              if f and 3 <= x < 317 and 3 <= y < 237]
    assert inside, "no point of the ring is in view"
    assert all(magenta[y - 3:y + 4, x - 3:x + 4].any() for x, y in inside)


def test_video_takes_the_users_umask(tmp_path):
    """A written video gets 0666 & ~umask, like any file the user creates (not 0600)."""
    import os

    old = os.umask(0o022)
    try:
        write_video(_frames(3), 50, tmp_path / "v.mp4")
    finally:
        os.umask(old)
    assert (tmp_path / "v.mp4").stat().st_mode & 0o777 == 0o644
