"""`kicklab select`: a run's checkpoint kicks are played and picked; bad runs are one line."""

from __future__ import annotations

import shutil

import pytest

from kicklab.cli import cli
from kicklab.kicks import bundled_kicks
from tests.commands.checks import assert_one_line_error


def _run(tmp_path, n: int):
    """A run folder keeping ``n`` copies of the bundled ppo-nao as checkpoint kicks."""
    kicks = tmp_path / "run" / "kicks"
    kicks.mkdir(parents=True)
    for u in range(1, n + 1):
        shutil.copy(bundled_kicks()["ppo-nao"], kicks / f"update-{u:05d}.kick")
    return tmp_path / "run"


def test_two_checkpoints_are_played_and_one_is_picked(runner, tmp_path):
    """Both kept kicks get a row on the same monitoring seeds, and one is the pick."""
    run = _run(tmp_path, 2)
    result = runner.invoke(cli, ["select", str(run), "--kicks", "2", "--workers", "1",
                                 "--max-falls", "100"])
    assert result.exit_code == 0, result.output
    assert "update-00001.kick" in result.output and "update-00002.kick" in result.output
    assert "800,000,000..800,000,001" in result.output
    assert "pick: " in result.output


def test_last_plays_only_the_newest(runner, tmp_path):
    """--last 1 plays the newest kept kick only."""
    result = runner.invoke(cli, ["select", str(_run(tmp_path, 2)), "--last", "1", "--kicks", "1",
                                 "--workers", "1", "--seed", "5"])
    assert result.exit_code == 0, result.output
    assert "update-00002.kick" in result.output and "update-00001.kick" not in result.output
    assert "800,000,005..800,000,005" in result.output


@pytest.mark.parametrize("args, needle", [
    (["nonesuch"], "no run folder nonesuch"),
    (["EMPTY"], "keeps no checkpoint kicks"),
    (["RUN", "--kicks", "0"], "--kicks"),
    (["RUN", "--last", "-1"], "--last"),
    (["RUN", "--max-falls", "-2"], "--max-falls"),
    (["RUN", "--workers", "0"], "--workers"),
])
def test_bad_input_is_one_line(runner, tmp_path, args, needle):
    """A missing or empty run and bad counts: one line, exit 2."""
    (tmp_path / "empty").mkdir()
    run = str(_run(tmp_path, 1))
    args = [{"EMPTY": str(tmp_path / "empty"), "RUN": run}.get(a, a) for a in args]
    assert_one_line_error(runner.invoke(cli, ["select", *args]), needle)
