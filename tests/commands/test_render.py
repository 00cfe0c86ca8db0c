"""`kicklab render`: bad input is a one-line error with exit 2; a real render works."""

from __future__ import annotations

import os

import cv2
import pytest

from kicklab.cli import cli
from tests.commands.checks import assert_one_line_error


def _run(runner, *args):
    return runner.invoke(cli, ["render", *args])




@pytest.mark.parametrize("args, needle", [
    (["--size", "big"], "WIDTHxHEIGHT"),
    (["--size", "640x"], "WIDTHxHEIGHT"),
    (["--size", "16x16"], "out of range"),
    (["--size", "100000x480"], "out of range"),
    (["--size", "641x360"], "even"),
    (["--seed", "-1"], "--seed"),
    (["--episodes", "-3"], "--episodes"),
    (["--episodes", "0"], "--episodes"),
    (["--camera", "fisheye"], "follow"),
    (["--robot", "asimo"], "naotoe"),
    (["--task", "curved"], "multidir"),
])
def test_bad_option_is_one_line_exit_2(runner, args, needle):
    """Each malformed option value fails with one `error:` line and exit code 2."""
    result = _run(runner, "out.mp4", *args)
    assert_one_line_error(result, needle)
    assert not os.path.exists("out.mp4")


def test_missing_output_directory(runner):
    """An output in a directory that does not exist is refused before any simulation."""
    assert_one_line_error(_run(runner, "no/such/dir/out.mp4"), "does not exist")


def test_output_is_a_directory(runner, tmp_path):
    """An output path that is a directory is refused."""
    (tmp_path / "d.mp4").mkdir()
    assert_one_line_error(_run(runner, "d.mp4"), "is a directory")


def test_output_must_be_mp4(runner):
    """An output that is not .mp4 is refused (OpenCV picks the container by suffix)."""
    assert_one_line_error(_run(runner, "out.avi"), ".mp4")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_output_directory(runner, tmp_path):
    """An output in a read-only directory is refused."""
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    assert_one_line_error(_run(runner, "ro/out.mp4"), "permission denied")


@pytest.mark.skipif(not os.path.isdir("/sys"), reason="needs Linux's /sys")
def test_output_where_even_root_cannot_write(runner):
    """An output in a directory no user may create files in (/sys) is one line, whoever
    runs it: the check tries to create a file instead of trusting permission bits."""
    assert_one_line_error(_run(runner, "/sys/out.mp4"), "cannot write", "permission denied")


def test_binary_kick_file_is_one_line(runner, tmp_path):
    """A --kick file that is neither TOML text nor a .kick/.zip file is one line."""
    (tmp_path / "blob.bin").write_bytes(bytes(range(256)) * 8)
    assert_one_line_error(_run(runner, "out.mp4", "--kick", "blob.bin"), "not a kick file")


def test_multidir_kick_in_the_straight_task_is_refused(runner):
    """A multi-directional kick with --task straight is refused, naming the right task."""
    result = _run(runner, "out.mp4", "--kick", "ppo-multidir", "--task", "straight")
    assert_one_line_error(result, "multi-directional", "--task multidir")


def test_multidir_render_lists_the_desired_kick(runner, tmp_path):
    """A multi-directional kick renders in its own task by default; the table lists the
    desired direction and distance of each episode."""
    result = _run(runner, "md.mp4", "--kick", "ppo-multidir", "--size", "64x48")
    assert result.exit_code == 0, result.output
    assert "desired" in result.output and (tmp_path / "md.mp4").stat().st_size > 0


def test_frames_path_is_a_file(runner, tmp_path):
    """--frames naming an existing file is refused."""
    (tmp_path / "f").write_text("x")
    assert_one_line_error(_run(runner, "out.mp4", "--frames", "f"), "is a file")


def test_unknown_command_and_option_exit_2(runner):
    """click's own usage errors exit with 2 as one line."""
    assert_one_line_error(runner.invoke(cli, ["no-such-command"]), "No such command")
    assert_one_line_error(runner.invoke(cli, ["render", "--bogus"]), "--bogus")


def test_version(runner):
    """--version prints the package version."""
    import kicklab

    result = runner.invoke(cli, ["--version"])
    assert result.exit_code == 0 and kicklab.__version__ in result.output


def test_small_render_writes_playable_video(runner, tmp_path):
    """A 160x120 one-episode render writes a playable video and the PNG frames."""
    result = _run(runner, "kick.mp4", "--size", "160x120", "--episodes", "1",
                  "--frames", "frames")
    assert result.exit_code == 0, result.output
    cap = cv2.VideoCapture(str(tmp_path / "kick.mp4"))
    count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    ok, frame = cap.read()
    assert ok and frame.shape == (120, 160, 3)
    assert count > 50 and count == len(list((tmp_path / "frames").glob("frame_*.png")))
    assert [p.name for p in tmp_path.glob("*.mp4")] == ["kick.mp4"]


def test_unknown_kick_lists_bundled_ones(runner):
    """An unknown kick name is one line naming the bundled kicks."""
    assert_one_line_error(_run(runner, "out.mp4", "--kick", "nosuchkick"), "keyframe")
