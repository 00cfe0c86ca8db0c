"""Shared fixtures: a bare world to render, and a CLI runner in a temporary home."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from click.testing import CliRunner

from kicklab.robot import get_robot
from kicklab.world import World


@pytest.fixture
def world() -> Iterator[World]:
    """NAOToe beamed 0.2 m behind the ball on the field, settled for 5 cycles."""
    w = World(get_robot("naotoe"), with_field=True)
    w.beam(-0.2, 0.05)
    w.place_ball(0.0, 0.0)
    for _ in range(5):
        w.cycle()
    yield w
    w.close()


@pytest.fixture
def runner(tmp_path, monkeypatch) -> CliRunner:
    """A click runner whose cwd and HOME are a fresh temporary directory."""
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(tmp_path)
    return CliRunner(catch_exceptions=False)
