"""``kicklab export``: a trained kick written as an SB3 zip, and one-line errors for bad input."""

from __future__ import annotations

import zipfile

from kicklab.cli import cli
from kicklab.kicks import load_kick
from tests.commands.checks import assert_one_line_error


def test_export_writes_a_zip_that_loads_back(runner, tmp_path):
    """export writes an SB3 zip that load_kick reads back, without --trust, as the kick."""
    result = runner.invoke(cli, ["export", "ppo-nao", "nao.zip"])
    assert result.exit_code == 0, result.output
    path = tmp_path / "nao.zip"
    assert {"policy.pth", "data", "kicklab.json"} <= set(zipfile.ZipFile(path).namelist())
    kick = load_kick(str(path), "nao")
    assert kick.meta["name"] == load_kick("ppo-nao", "nao").meta["name"]


def test_existing_out_needs_force(runner, tmp_path):
    """An existing OUT is refused unless --force, which replaces it."""
    (tmp_path / "k.zip").write_bytes(b"old")
    assert_one_line_error(runner.invoke(cli, ["export", "ppo-nao", "k.zip"]), "--force")
    result = runner.invoke(cli, ["export", "ppo-nao", "k.zip", "--force"])
    assert result.exit_code == 0, result.output
    assert zipfile.is_zipfile(tmp_path / "k.zip")


def test_keyframe_kick_is_one_line(runner):
    """A keyframe kick has no network to export: one line."""
    assert_one_line_error(runner.invoke(cli, ["export", "keyframe", "k.zip"]),
                          "not a trained kick")


def test_unknown_kick_and_bad_suffix_are_one_line(runner):
    """An unknown kick, and an OUT not ending in .zip, are one line each."""
    assert_one_line_error(runner.invoke(cli, ["export", "nope", "k.zip"]), "unknown kick")
    assert_one_line_error(runner.invoke(cli, ["export", "ppo-nao", "k.kick"]), ".zip")
