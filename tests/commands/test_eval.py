"""``kicklab eval``: the real command on a few real episodes; every bad input one line."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from kicklab.cli import cli
from kicklab.evaluation import HELD_OUT_SEED
from tests.commands.checks import assert_one_line_error

FAST = ["--kicks", "2", "--workers", "1"]
SMALL_GRID = ["--multi-dir-grid", "--directions", "-10:10:10", "--distances", "5:5:1",
              "--kicks", "1", "--workers", "1"]


def _rows(path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))


def test_eval_writes_records_summary_and_scatter(runner, tmp_path):
    """A plain run prints the summary table and writes eval-<kick>/ with its three files."""
    result = runner.invoke(cli, ["eval", "keyframe", *FAST, "--seed", "5"])
    assert result.exit_code == 0, result.output
    assert "mean reward" in result.stdout and "distance median" in result.stdout
    out = tmp_path / "eval-keyframe"
    assert sorted(p.name for p in out.iterdir()) == ["records.csv", "scatter.png",
                                                     "summary.json"]
    assert [int(r["seed"]) for r in _rows(out / "records.csv")] == [HELD_OUT_SEED + 5,
                                                                    HELD_OUT_SEED + 6]
    doc = json.loads((out / "summary.json").read_text())
    assert doc["seeds"]["first"] == HELD_OUT_SEED + 5 and doc["interrupted"] is False
    assert doc["summary"]["kicks"] == 2 and doc["vs"] is None


def test_existing_out_needs_force(runner, tmp_path):
    """An existing output folder is an error; --force replaces its evaluation files."""
    (tmp_path / "o").mkdir()
    assert_one_line_error(runner.invoke(cli, ["eval", "keyframe", *FAST, "--out", "o"]),
                          "exists", "--force")
    result = runner.invoke(cli, ["eval", "keyframe", "--kicks", "1", "--workers", "1",
                                 "--out", "o", "--force"])
    assert result.exit_code == 0, result.output
    assert len(_rows(tmp_path / "o" / "records.csv")) == 1


def test_vs_a_kick_of_another_robot(runner, tmp_path):
    """--vs with a NAO kick notes the two robots and writes both kicks' records."""
    result = runner.invoke(cli, ["eval", "keyframe", *FAST, "--vs", "keyframe-nao"])
    assert result.exit_code == 0, result.output
    assert "note: keyframe plays on naotoe, keyframe-nao on nao" in " ".join(
        result.stdout.split())
    out = tmp_path / "eval-keyframe-vs-keyframe-nao"
    a, b = _rows(out / "records.csv"), _rows(out / "records-vs.csv")
    assert [r["seed"] for r in a] == [r["seed"] for r in b]
    doc = json.loads((out / "summary.json").read_text())
    assert (doc["vs"]["kick"], doc["vs"]["robot"]) == ("keyframe-nao", "nao")


def test_grid_vs_itself_has_a_zero_difference(runner, tmp_path):
    """A kick's aim grid against itself: heatmap, grid.csv with equal rows and a difference
    map (of zeros, the same scenarios giving the same episodes)."""
    result = runner.invoke(cli, ["eval", "ppo-multidir", *SMALL_GRID, "--vs", "ppo-multidir",
                                 "--out", "g"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "g"
    for name in ("heatmap.png", "difference.png", "grid.csv", "scatter.png"):
        assert (out / name).stat().st_size > 0, name
    rows = _rows(out / "grid.csv")
    assert len(rows) == 6
    first, second = rows[:3], rows[3:]
    assert [r["reward_mean"] for r in first] == [r["reward_mean"] for r in second]


def test_joints_trace(runner, tmp_path):
    """--joints (repeated or comma list) writes joints.png."""
    result = runner.invoke(cli, ["eval", "keyframe", "--kicks", "1", "--workers", "1",
                                 "--joints", "rle7,lle7", "--joints", "rle6"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "eval-keyframe" / "joints.png").stat().st_size > 0


@pytest.mark.parametrize("args, needles", [
    (["no-such.kick"], ("unknown kick",)),
    (["keyframe", "--robot", "nao"], ("for robot 'naotoe', not 'nao'",)),
    (["keyframe", "--kicks", "0"], ("--kicks",)),
    (["keyframe", "--multi-dir-grid"], ("--multi-dir-grid", "straight kick")),
    (["ppo-multidir", "--multi-dir-grid", "--directions", "-10:10:0"], ("STEP must be",)),
    (["ppo-multidir", "--multi-dir-grid", "--distances", "10:3:1"], ("must not exceed",)),
    (["ppo-multidir", "--multi-dir-grid", "--distances", "three"], ("A:B:STEP",)),
    (["keyframe", "--directions", "-10:10:10"], ("need --multi-dir-grid",)),
    (["keyframe", "--joints", "rle7,knee"], ("unknown joint knee", "valid: he1")),
    (["keyframe-nao", "--joints", "rle7"], ("unknown joint rle7", "robot nao")),
])
def test_bad_input_is_one_line(runner, args, needles):
    """Bad kicks, robots, counts, ranges and joints: one error line, exit 2."""
    assert_one_line_error(runner.invoke(cli, ["eval", *args]), *needles)


def test_corrupt_kick_file(runner, tmp_path):
    """Random bytes in a .kick file are a one-line error."""
    (tmp_path / "bad.kick").write_bytes(os.urandom(2048))
    assert_one_line_error(runner.invoke(cli, ["eval", "bad.kick"]), "bad.kick")


def _default_sigint() -> None:
    # a suite started in the background (`cmd &` in a script) inherits SIGINT ignored, and
    # so would the child: give it the default disposition a terminal's Ctrl-C meets
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_writes_what_was_played(tmp_path):
    """SIGINT while playing: exit 0, the outputs written, summary.json marked interrupted."""
    proc = subprocess.Popen([sys.executable, "-m", "kicklab.cli", "eval", "keyframe",
                             "--kicks", "500", "--workers", "1", "--out", "o"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=_default_sigint)
    try:
        line = proc.stderr.readline()  # "playing ..." once the episodes start
        assert line.startswith("playing"), line
        time.sleep(1.5)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    assert "interrupted" in stdout
    doc = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert doc["interrupted"] is True and 0 < doc["played"] < 500
    assert len(_rows(tmp_path / "o" / "records.csv")) == doc["played"]
