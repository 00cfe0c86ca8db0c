"""`kicklab mirror`: a left-leg kick file from a right-leg one; bad input is one line."""

from __future__ import annotations

import tomllib

from kicklab.cli import cli
from kicklab.kicks import bundled_kicks, load_kick
from kicklab.mirror import MirroredKick, kick_leg
from tests.commands.checks import assert_one_line_error


def test_a_keyframe_kick_mirrors_to_a_left_toml_and_back(runner):
    """keyframe -> left.toml (a left keyframe kick) -> right.toml: the original's phases."""
    result = runner.invoke(cli, ["mirror", "keyframe", "-o", "left.toml"])
    assert result.exit_code == 0, result.output
    assert "wrote left.toml" in result.output
    kick = load_kick("left.toml")
    assert kick.name == "left" and kick_leg(kick) == "left"
    result = runner.invoke(cli, ["mirror", "left.toml", "-o", "right.toml", "--name", "again"])
    assert result.exit_code == 0, result.output
    back = tomllib.loads(open("right.toml").read())
    assert back["name"] == "again" and "leg" not in back
    assert back["phase"] == tomllib.loads(bundled_kicks()["keyframe"].read_text())["phase"]


def test_a_trained_kick_mirrors_to_a_kick_file_that_plays_mirrored(runner):
    """ppo -> l.kick loads as a left-leg MirroredKick named after the file."""
    result = runner.invoke(cli, ["mirror", "ppo", "-o", "l.kick"])
    assert result.exit_code == 0, result.output
    kick = load_kick("l.kick")
    assert isinstance(kick, MirroredKick) and kick.name == "l" and kick_leg(kick) == "left"


def test_an_existing_output_needs_force(runner):
    """An existing OUT is an error without --force and overwritten with it."""
    open("k.toml", "w").write("old")
    assert_one_line_error(runner.invoke(cli, ["mirror", "keyframe", "-o", "k.toml"]),
                          "exists", "--force")
    result = runner.invoke(cli, ["mirror", "keyframe", "-o", "k.toml", "--force"])
    assert result.exit_code == 0, result.output
    assert kick_leg(load_kick("k.toml")) == "left"


def test_an_unknown_kick_is_one_line(runner):
    """A kick that is neither bundled nor a file: one line listing the bundled kicks."""
    assert_one_line_error(runner.invoke(cli, ["mirror", "nope", "-o", "x.kick"]),
                          "unknown kick 'nope'", "ppo")


def test_the_output_suffix_follows_the_kind_of_kick(runner):
    """A trained kick's mirror must be a .kick, a keyframe kick's a .toml."""
    assert_one_line_error(runner.invoke(cli, ["mirror", "ppo", "-o", "x.toml"]), ".kick")
    assert_one_line_error(runner.invoke(cli, ["mirror", "keyframe", "-o", "x.kick"]), ".toml")


def test_a_reach_kick_file_is_refused(runner):
    """A reach kick (a TOML on a base kick file) is not mirrored: one line saying so."""
    open("reach.toml", "w").write('name = "r"\nrobot = "naotoe"\nbase = "ppo"\n')
    assert_one_line_error(runner.invoke(cli, ["mirror", "reach.toml", "-o", "x.toml"]),
                          "reach kick")


def test_a_keyframe_file_of_an_older_world_is_refused(runner):
    """A keyframe file made in world 1 (other joint signs) is refused, not mirrored wrong."""
    text = bundled_kicks()["keyframe"].read_text().replace("world = 3", "world = 1")
    open("old.toml", "w").write(text)
    assert_one_line_error(runner.invoke(cli, ["mirror", "old.toml", "-o", "x.toml"]),
                          "world 1")


def test_a_broken_source_file_is_one_line(runner):
    """A source that is no kick file: the reader's one-line error."""
    open("bad.toml", "w").write("this is = not [toml")
    assert_one_line_error(runner.invoke(cli, ["mirror", "bad.toml", "-o", "x.toml"]),
                          "bad.toml")
    open("bad.kick", "wb").write(b"\x00\x01garbage")
    assert_one_line_error(runner.invoke(cli, ["mirror", "bad.kick", "-o", "x.kick"]),
                          "bad.kick")


def test_training_from_a_mirrored_kick_is_refused(runner):
    """`kicklab train --init` a left-leg kick (trained or keyframe) is one line: training
    runs in the right-leg world, so train the right kick and mirror the result."""
    runner.invoke(cli, ["mirror", "ppo", "-o", "l.kick"])
    runner.invoke(cli, ["mirror", "keyframe", "-o", "l.toml"])
    for init, needle in (("l.kick", "a mirrored kick"), ("l.toml", "a left-leg kick")):
        result = runner.invoke(cli, ["train", "--profile", "straight", "--init", init,
                                     "--runs-dir", "runs", "--hours", "0.001"])
        assert_one_line_error(result, needle)
