"""Kick records from the physics world and their cache (tiny specs, the real engine)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kicklab.duel.records import (
    KickRecords,
    RecordSpec,
    cache_key,
    cache_path,
    cripple,
    load_records,
)
from kicklab.evaluation import kick_info

TINY = RecordSpec(xs=(-0.2,), ys=(0.03, 0.07), per_cell=1, directions=(0.0,),
                  distances=(5.0,), per_aim=2)


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """ppo's tiny records, measured once into a fresh cache."""
    cache = tmp_path_factory.mktemp("records")
    played = []
    rec = load_records(kick_info("ppo"), TINY, cache, 1, lambda d, r: played.append(r))
    return rec, cache, len(played)


def test_measured_records_have_one_row_per_episode(measured):
    """A fresh measurement plays every episode of the spec and records its start."""
    rec, _, played = measured
    assert played == TINY.episodes("straight") == len(rec.table)
    assert not rec.cached
    assert np.allclose(rec.starts[:, 0], -0.2, atol=TINY.step / 2)


def test_cache_hit_gives_identical_records_without_replay(measured):
    """A second load reads the cache: the same table, no episode played."""
    rec, cache, _ = measured
    played = []
    again = load_records(kick_info("ppo"), TINY, cache, 1, lambda d, r: played.append(r))
    assert again.cached and not played
    assert np.array_equal(again.table, rec.table, equal_nan=True)


def test_corrupt_cache_is_measured_again_with_a_warning(measured, tmp_path):
    """A cache file that does not read back warns once and is replaced by a fresh
    measurement (the same records: episodes are seeded)."""
    rec, _, _ = measured
    path = cache_path(tmp_path, "ppo", cache_key("ppo", TINY))
    path.write_text('{"format": 1, "key": "trunc')
    warnings = []
    again = load_records(kick_info("ppo"), TINY, tmp_path, 1, on_warning=warnings.append)
    assert len(warnings) == 1 and "measuring again" in warnings[0]
    assert np.array_equal(again.table, rec.table, equal_nan=True)
    assert json.loads(path.read_text())["key"] == cache_key("ppo", TINY)


def test_cache_key_follows_file_and_spec():
    """Another spec or another kick file gives another key."""
    other = RecordSpec(per_cell=2)
    assert cache_key("ppo", TINY) != cache_key("ppo", other)
    assert cache_key("ppo", TINY) != cache_key("keyframe", TINY)


def test_multidir_records_cover_the_aim_grid(tmp_path):
    """A multi-directional kick is measured at every aim cell of the spec."""
    rec = load_records(kick_info("ppo-multidir"), TINY, tmp_path, 1)
    assert len(rec.table) == TINY.episodes("multidir") == 2
    assert np.all(rec.column("desired_distance") == 5.0)


def test_left_leg_spec_mirrors_the_start_grid():
    """A left-leg kick's starts are the right leg's with y negated."""
    assert TINY.for_leg("left").ys == (-0.07, -0.03)


def test_cripple_scales_every_displacement(measured):
    """cripple(records, f) multiplies the ball displacements by f and leaves the rest."""
    rec, _, _ = measured
    half = cripple(rec, 0.5)
    assert np.allclose(half.ends, rec.ends * 0.5)
    assert np.array_equal(half.starts, rec.starts)


def test_invalid_records_are_kept_out_of_draws():
    """Records the physics guard rejected are never kickable."""
    table = np.zeros((4, 9))
    table[:, 0:2] = (-0.2, 0.05)
    table[:, 8] = 1.0
    table[0, 7] = 1.0
    rec = KickRecords("k", "straight", "right", TINY, table)
    assert rec.invalid_count == 1
    assert not rec.kickable()[0] and rec.kickable()[1:].all()
