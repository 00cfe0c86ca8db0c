"""`kicklab tune keyframe|reach|aim|curve`: tiny searches run and write loadable kicks; bad
input is one line."""

from __future__ import annotations

import pytest

from kicklab.cli import cli
from kicklab.kicks import load_kick
from kicklab.kicks.reach import Aim
from kicklab.tuning.aim import aim_toml
from tests.commands.checks import assert_one_line_error


@pytest.fixture
def aim_file(tmp_path):
    """An aim kick of the bundled ppo that turns the kick with one left-table gain."""
    path = tmp_path / "aim.toml"
    path.write_text(aim_toml("a", "ppo", Aim(aim_left={"rle2": 0.1}), "test"))
    return path


def test_keyframe_search_writes_a_keyframe_kick(runner, tmp_path):
    """One generation on one seed writes the best candidate as a keyframe kick that loads,
    its command recorded."""
    out = tmp_path / "k.toml"
    result = runner.invoke(cli, ["tune", "keyframe", "--evals", "2", "--episodes", "1",
                                 "--substeps", "1", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "best score" in result.output
    assert load_kick(str(out)).robot == "naotoe"
    assert 'made_by = "kicklab tune keyframe --evals 2' in out.read_text()


def test_aim_search_writes_an_aim_kick(runner, tmp_path):
    """One generation of one gain writes an aim kick of the kept gains, which loads."""
    out = tmp_path / "a.toml"
    result = runner.invoke(cli, ["tune", "aim", "--kick", "ppo", "--tables", "aim_left",
                                 "--keys", "rle2", "--evals", "2", "--episodes", "1",
                                 "--test-episodes", "1", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "kept the " in result.output
    kick = load_kick(str(out))
    assert set(kick.aim.aim_left) <= {"rle2"} and not kick.aim.shorten


def test_curve_search_writes_curves_through_its_choices(runner, tmp_path, aim_file):
    """Two grid distances, one share, the residual off or on: the written kick's curves pass
    through a choice at each grid distance and keep the start's tables."""
    out = tmp_path / "c.toml"
    result = runner.invoke(cli, ["tune", "curve", "--start", str(aim_file), "--grid", "4,8",
                                 "--shares", "0.5", "--episodes", "1", "--test-episodes", "1",
                                 "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    aim = load_kick(str(out)).aim
    assert aim.aim_left == {"rle2": 0.1}
    assert aim.weights(0.0, 4.0)["shorten"] == pytest.approx(0.5)
    assert aim.residual_scale(4.0) in (0.0, 1.0) and aim.residual_scale(8.0) in (0.0, 1.0)


def test_reach_search_writes_a_reach_kick(runner, tmp_path):
    """One generation on one far start writes a reach kick of the leg joints' gains."""
    out = tmp_path / "r.toml"
    result = runner.invoke(cli, ["tune", "reach", "--kick", "ppo", "--evals", "2", "--episodes",
                                 "1", "--test-episodes", "1", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    kick = load_kick(str(out))
    assert len(kick.gains) == 14 and kick.reach_ref == 0.225


@pytest.mark.parametrize("args, needle", [
    (["keyframe", "--evals", "0"], "--evals must be >= 1"),
    (["keyframe", "--sigma", "0"], "--sigma must be > 0"),
    (["keyframe", "--substeps", "1,x"], "is not a comma-separated list of integers"),
    (["keyframe", "--start", "nonesuch.toml"], "--start nonesuch.toml: cannot read it"),
    (["keyframe", "--start", "BUNDLED_PPO_AIM"], "not a keyframe file of this search's shape"),
    (["keyframe", "--objective", "far"], "--objective"),
    (["reach", "--episodes", "0"], "--episodes must be >= 1"),
    (["reach", "--ref", "1.5"], "--ref and --span in 0..1 m"),
    (["reach", "--kick", "nonesuch"], "unknown kick 'nonesuch'"),
    (["aim", "--kick", "ppo", "--test-episodes", "0"], "--test-episodes must be >= 1"),
    (["aim", "--kick", "ppo", "--distances", "3"], "--distances takes LO,HI"),
    (["aim", "--kick", "ppo", "--distances", "8,3"], "0 < LO < HI"),
    (["aim", "--kick", "ppo", "--tables", "aim_up"], "unknown choice 'aim_up'"),
    (["aim", "--kick", "ppo", "--keys", "rle9"], "--keys: rle9 is not a leg joint's"),
    (["aim", "--kick", "ppo", "--keys", "rle2@9-4"], "--keys: rle2@9-4"),
    (["aim", "--start", "keyframe"], "--start keyframe: not an aim (reach) kick file"),
    (["curve"], "Missing option '--start'"),
    (["curve", "--start", "keyframe"], "--start keyframe: not an aim (reach) kick file"),
    (["curve", "--start", "AIM", "--grid", "4"], "--grid needs two or more distances"),
    (["curve", "--start", "AIM", "--shares", "1.5"], "--shares values in 0..1"),
    (["curve", "--start", "AIM", "--out", "EXISTS"], "exists; pass --force"),
])
def test_bad_input_is_one_line(runner, tmp_path, aim_file, args, needle):
    """Bad counts, steps, grids, keys and start files: one line, exit 2, nothing played."""
    (tmp_path / "exists.toml").write_text("keep")
    swap = {"AIM": str(aim_file), "EXISTS": str(tmp_path / "exists.toml"),
            "BUNDLED_PPO_AIM": str(aim_file)}
    result = runner.invoke(cli, ["tune", *[swap.get(a, a) for a in args]])
    assert_one_line_error(result, needle)
    assert (tmp_path / "exists.toml").read_text() == "keep"
