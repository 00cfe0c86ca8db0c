"""``kicklab duel``: bad input is one line and exit 2; a duel from cached records writes its
files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kicklab.cli import cli
from kicklab.duel.records import COLUMNS, KickRecords, RecordSpec, cache_key, cache_path, to_json


def run(runner, *args):
    """Invoke ``kicklab duel ARGS``."""
    return runner.invoke(cli, ["duel", *args])


@pytest.mark.parametrize("args, words", [
    (["nope", "ppo"], "unknown kick"),
    (["ppo", "ppo-nao"], "for robot"),
    (["ppo", "keyframe", "--games", "0"], "games must be"),
    (["ppo", "keyframe", "--players", "0"], "players must be"),
    (["ppo", "keyframe", "--players", "12"], "players must be"),
    (["ppo", "keyframe", "--minutes", "0"], "minutes must be"),
    (["ppo", "keyframe", "--players", "5", "--a-players", "6"], "--a-players"),
])
def test_bad_input_is_one_line_and_exit_2(runner, args, words):
    """Each bad input ends with one 'error:' line naming the problem, exit code 2."""
    result = run(runner, *args, "--cache", "cache")
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and words in lines[0], lines


def _seed_cache(cache, ref: str) -> None:
    """A cache file for ``ref`` under the default spec, with synthetic records."""
    spec = RecordSpec()
    n = 99
    table = np.zeros((n, len(COLUMNS)))
    table[:, 0:2] = spec.starts(n)
    table[:, 2:4] = np.nan
    table[:, 4] = np.linspace(3, 6, n)
    table[:, 8] = 1.0
    key = cache_key(ref, spec)
    path = cache_path(cache, ref, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(to_json(KickRecords(ref, "straight", "right", spec, table), key))


def test_duel_from_cached_records_writes_its_files(runner, tmp_path):
    """With cached records, a short duel writes games.csv, summary.json and the histogram."""
    for ref in ("ppo", "keyframe"):
        _seed_cache(tmp_path / "cache", ref)
    result = run(runner, "ppo", "keyframe", "--games", "4", "--players", "3", "--minutes", "2",
                 "--cache", str(tmp_path / "cache"), "--workers", "1", "--out", "d")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert summary["games"] == 4 and "Wilcoxon" in summary["test"]["name"]
    assert len((tmp_path / "d" / "games.csv").read_text().splitlines()) == 5
    assert (tmp_path / "d" / "goal-difference.png").stat().st_size > 0
