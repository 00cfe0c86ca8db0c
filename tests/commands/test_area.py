"""``kicklab area``: the map's files from a real tiny grid, and one-line errors for bad input."""

from __future__ import annotations

import csv
import json

import pytest

from kicklab.cli import cli
from tests.commands.checks import assert_one_line_error

TINY = ["--x", "-0.2:-0.15:0.05", "--y", "0.03:0.08:0.05", "--kicks-per-cell", "1",
        "--workers", "1"]


def test_area_writes_cells_summary_and_figure(runner, tmp_path):
    """A tiny map writes 4 cells, a summary whose area is passing cells x 25 cm², a PNG."""
    result = runner.invoke(cli, ["area", "keyframe", *TINY])
    assert result.exit_code == 0, result.output
    out = tmp_path / "area-keyframe"
    rows = list(csv.DictReader((out / "cells.csv").open()))
    summary = json.loads((out / "summary.json").read_text())
    assert len(rows) == 4 and summary["grid"]["cells"] == 4
    passing = sum(int(r["passes"]) for r in rows)
    assert summary["kick"]["area_cm2"] == pytest.approx(25.0 * passing)
    assert summary["threshold"]["given"] == "50%"
    assert (out / "area.png").read_bytes()[:4] == b"\x89PNG"
    assert "kickable area" in result.output


def test_area_vs_writes_both_maps(runner, tmp_path):
    """--vs plays both kicks: both areas in the summary, cells of both, area-vs.png."""
    result = runner.invoke(cli, ["area", "--policy", "keyframe", "--vs", "keyframe-reach",
                                 "--threshold", "1.0", "--out", "cmp", *TINY])
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "cmp" / "summary.json").read_text())
    assert summary["kick"]["kick"] == "keyframe" and summary["vs"]["kick"] == "keyframe-reach"
    assert summary["threshold"]["reward"] == 1.0
    assert (tmp_path / "cmp" / "area-vs.png").is_file()
    assert len((tmp_path / "cmp" / "cells.csv").read_text().splitlines()) == 9


@pytest.mark.parametrize(("args", "needle"), [
    (["--x", "-0.2:-0.1:0"], "STEP must be positive"),
    (["--y", "0.1:0.0:0.05"], "must not exceed"),
    (["--kicks-per-cell", "0"], "kicks per cell"),
    (["--threshold", "0%"], "threshold"),
])
def test_bad_grid_is_one_line(runner, args, needle):
    """A zero or reversed range, zero kicks per cell, a bad threshold: one line, exit 2."""
    assert_one_line_error(runner.invoke(cli, ["area", "keyframe", *args]), needle)


def test_unknown_kick_is_one_line(runner):
    """An unknown kick name is one line naming it."""
    assert_one_line_error(runner.invoke(cli, ["area", "no-such-kick", *TINY]), "no-such-kick")


def test_kick_for_another_robot_is_one_line(runner):
    """A NAO kick asked for the NAOToe, or --vs a kick of another robot, is one line."""
    assert_one_line_error(runner.invoke(cli, ["area", "keyframe-nao", "--robot", "naotoe",
                                              *TINY]), "'nao'")
    assert_one_line_error(runner.invoke(cli, ["area", "keyframe", "--vs", "keyframe-nao",
                                              *TINY]), "'nao'")


def test_out_folder_exists_is_one_line(runner, tmp_path):
    """An existing output folder is refused unless --force."""
    (tmp_path / "area-keyframe").mkdir()
    assert_one_line_error(runner.invoke(cli, ["area", "keyframe", *TINY]), "--force")


def test_kick_and_policy_both_is_one_line(runner):
    """KICK and --policy together, or neither, are one line each."""
    assert_one_line_error(runner.invoke(cli, ["area", "keyframe", "--policy", "ppo"]),
                          "not both")
    assert_one_line_error(runner.invoke(cli, ["area"]), "give a kick")
