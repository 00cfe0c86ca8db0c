"""kicklab.select: the pick among checkpoint kicks and what it plays."""

from __future__ import annotations

import math
import shutil

import pytest

from kicklab.errors import KicklabError
from kicklab.kicks import bundled_kicks
from kicklab.kickstats import Summary
from kicklab.select import checkpoint_kicks, pick, score_checkpoints


def _s(reward: float, falls: float) -> Summary:
    nan = math.nan
    return Summary(kicks=300, valid=300, invalid_per_100=0.0, distance_mean=nan,
                   distance_median=nan, distance_p10=nan, distance_max=nan,
                   direction_error_deg=nan, distance_error=nan, falls_per_100=falls,
                   under5_per_100=nan, misses_per_100=nan, reward_mean=reward)


def test_pick_is_the_best_reward_within_the_falls_bound():
    """The pick is the highest mean reward among the kicks whose falls are within the bound."""
    scores = [_s(3.9, 8.3), _s(3.4, 6.3), _s(4.1, 1.0), _s(3.8, 3.3)]
    assert pick(scores, 7.0) == 2
    assert pick(scores, 10.0) == 2
    assert pick([_s(5.0, 9.0), _s(3.0, 2.0)], 7.0) == 1


def test_no_pick_when_every_kick_falls_too_often():
    """No kick within the bound gives no pick."""
    assert pick([_s(4.0, 9.0), _s(4.5, 12.0)], 7.0) is None


def test_a_kick_exactly_at_the_bound_is_within_it():
    """21 falls in 300 kicks (7%, 7.000000000000001 in floating point) is within a 7% bound."""
    assert pick([_s(1.9, 100 * 21 / 300), _s(1.8, 9.7)], 7.0) == 0


def _run(tmp_path, kicks: dict[str, str]):
    folder = tmp_path / "run"
    (folder / "kicks").mkdir(parents=True)
    for name, source in kicks.items():
        shutil.copy(source, folder / "kicks" / name)
    return folder


def test_checkpoint_kicks_are_oldest_first_and_last_n(tmp_path):
    """The kept kicks come oldest update first; --last keeps the newest N; none is an error."""
    src = bundled_kicks()["ppo-nao"]
    run = _run(tmp_path, {"update-00010.kick": src, "update-00002.kick": src,
                          "update-x.kick": src})
    assert [p.name for p in checkpoint_kicks(run)] == ["update-00002.kick", "update-00010.kick"]
    assert [p.name for p in checkpoint_kicks(run, 1)] == ["update-00010.kick"]
    with pytest.raises(KicklabError, match="keeps no checkpoint kicks"):
        checkpoint_kicks(_run(tmp_path / "empty", {}))


def test_checkpoints_play_the_same_seeds_as_each_kick_alone(tmp_path):
    """Two copies of one kick played on the same monitoring seeds score the same."""
    paths = [tmp_path / "a.toml", tmp_path / "b.toml"]  # keyframe kicks: cheap episodes
    for p in paths:
        shutil.copy(bundled_kicks()["keyframe-nao"], p)
    out, interrupted = score_checkpoints(paths, 2, workers=1)
    assert not interrupted and len(out) == 2
    assert out[0].summary == out[1].summary and out[0].summary.kicks == 2
