"""Invariants of reach kicks: the base kick near, base plus gain far, checked files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kicks import load_kick
from kicklab.kicks.reach import ReachKick

KEYFRAME = str(Path(__file__).resolve().parents[1] / "kicklab" / "kicks" / "keyframe.toml")


def _write(tmp_path, body: str, base: str = KEYFRAME) -> str:
    path = tmp_path / "reach.toml"
    path.write_text(f'name = "r"\nworld = 3\nbase = "{base}"\nreach_ref = 0.2\n'
                    f'reach_span = 0.05\n{body}')
    return str(path)


@pytest.fixture(scope="module")
def env():
    """A NAOToe straight-kick env."""
    e = make_env("naotoe", "straight")
    yield e
    e.close()


def _obs_with_ball_ahead(env, kick: ReachKick, ahead: float) -> np.ndarray:
    obs, _ = env.reset(seed=3)
    obs = obs.copy()
    obs[kick._ball_forward] = ahead
    return obs


def test_near_ball_plays_the_base_kick(env, tmp_path):
    """With the ball no farther ahead than reach_ref, a reach kick acts as its base."""
    kick = load_kick(_write(tmp_path, "[gain]\nrle1 = 0.3\nlle3 = -0.2\n"))
    base = load_kick(KEYFRAME)
    obs = _obs_with_ball_ahead(env, kick, 0.19)
    kick.reset(env.actions)
    base.reset(env.actions)
    for cycle in range(18):
        assert np.array_equal(kick.act(obs, cycle), base.act(obs, cycle))


def test_far_ball_adds_the_gain_to_the_angle_actions_only(env, tmp_path):
    """From reach_ref + span on, each listed joint's angle action moves by its full gain,
    fixed at cycle 0; speed halves and other joints are the base kick's."""
    kick = load_kick(_write(tmp_path, "[gain]\nrle1 = 0.3\nlle3 = -0.2\n"))
    base = load_kick(KEYFRAME)
    kick.reset(env.actions)
    base.reset(env.actions)
    far = _obs_with_ball_ahead(env, kick, 0.3)
    near = _obs_with_ball_ahead(env, kick, 0.1)
    expected = np.zeros(env.actions.size)
    expected[2 * 7] = 0.3   # rle1: the first right-leg joint, after lle1..lle7
    expected[2 * 2] = -0.2  # lle3
    for cycle in range(18):
        obs = far if cycle == 0 else near  # later observations do not move the offset
        assert np.allclose(kick.act(obs, cycle),
                           np.clip(base.act(obs, cycle) + expected, -1.0, 1.0))


def test_ramp_grows_linearly_between_ref_and_span(tmp_path):
    """The ramp is 0 up to reach_ref, linear over reach_span, 1 beyond."""
    kick = load_kick(_write(tmp_path, "[gain]\nrle1 = 0.3\n"))
    obs = np.zeros(200)
    for ahead, ramp in ((0.1, 0.0), (0.199, 0.0), (0.225, 0.5), (0.25, 1.0), (0.4, 1.0)):
        obs[kick._ball_forward] = ahead
        assert kick.ramp(obs) == pytest.approx(ramp)


def test_base_is_read_from_the_files_folder(tmp_path):
    """A relative base path is read from the reach file's folder, not the working dir."""
    (tmp_path / "k").mkdir()
    (tmp_path / "k" / "base.toml").write_text(Path(KEYFRAME).read_text())
    path = tmp_path / "k" / "reach.toml"
    path.write_text('name = "r"\nbase = "base.toml"\nreach_ref = 0.2\nreach_span = 0.05\n'
                    "[gain]\nrle1 = 0.1\n")
    kick = load_kick(str(path), "naotoe")
    assert kick.base_path == tmp_path / "k" / "base.toml" and kick.robot == "naotoe"


@pytest.mark.parametrize("body,where", [
    ("[gain]\nrle9 = 0.1\n", "gain.rle9"),
    ("[gain]\nrle1 = 1.5\n", "gain.rle1"),
    ('[gain]\nrle1 = "far"\n', "gain.rle1"),
    ("gain = 3\n", "gain"),
    ("colour = 1\n[gain]\nrle1 = 0.1\n", "colour"),
    ("", "gain"),
    ('robot = "nao"\n[gain]\nrle1 = 0.1\n', "robot"),
])
def test_bad_reach_file_is_one_line_naming_file_and_field(tmp_path, body, where):
    """Each bad reach file is one KicklabError line naming the file and the field."""
    path = _write(tmp_path, body)
    with pytest.raises(KicklabError) as info:
        load_kick(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: {where}")


def test_a_reach_kick_cannot_be_the_base_of_another(tmp_path):
    """A reach kick whose base is a reach kick (or itself) is refused, not looped on."""
    path = _write(tmp_path, "[gain]\nrle1 = 0.1\n", base="reach.toml")
    with pytest.raises(KicklabError, match="is a reach kick itself"):
        load_kick(path)


def test_missing_base_is_an_error(tmp_path):
    """A base that is neither a file nor a bundled kick is named in the error."""
    path = _write(tmp_path, "[gain]\nrle1 = 0.1\n", base="nowhere.kick")
    with pytest.raises(KicklabError, match="'nowhere.kick' is neither"):
        load_kick(path)
