"""Slow checks (``pytest -m slow``): the bundled trained kicks still kick as their records say.

Each bundled kick plays 200 held-out kicks (seeds from 900,000,000, never used in training,
the evaluation band of the multi-directional task) and must stay near the figure recorded
for it in world 3 (BENCHMARKS.md, README's tables, ``kicklab/kicks/<name>.kick.md``): a change to
the world, the observation or the kick files that moves a bundled kick shows up here.
"""

from __future__ import annotations

import numpy as np
import pytest

from kicklab.evaluation import EngineSettings, evaluate, held_out, kick_info

KICKS = 200

#: kick -> (recorded mean over the first 200 held-out kicks in world 3 (2026-12-24, after the
#: trained kicks were re-made there; BENCHMARKS.md and README's tables): distance m (straight)
#: or reward (multidir), tolerance (about 3 standard errors), recorded falls %).  The figures
#: guard against unnoticed changes, not for quality.
RECORDED = {
    "genetic": (6.53, 0.4, 3.0),
    "ppo": (6.37, 0.35, 1.0),
    "ppo-left": (6.37, 0.35, 1.0),
    "ppo-nao": (3.70, 0.1, 9.5),
    "ppo-multidir": (52.5, 6.0, 0.5),
    "ppo-nao-multidir": (52.0, 4.0, 0.0),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RECORDED))
def test_bundled_kick_matches_its_record(name):
    """200 held-out kicks of a bundled kick: at most 10% rejected by the physics guard; over
    the rest its mean distance (straight) or reward (multidir) within ~3 standard errors of
    the record, falls at most 5 points above it."""
    info = kick_info(name)
    task = info.task
    valid = evaluate(info, held_out(KICKS), EngineSettings(workers=2)).valid()
    recorded, tolerance, falls = RECORDED[name]
    measure = np.mean([r.distance if task == "straight" else r.reward for r in valid])
    fell = 100.0 * np.mean([r.fell for r in valid])
    assert len(valid) >= 0.9 * KICKS, f"{name}: {KICKS - len(valid)} invalid episodes"
    assert abs(measure - recorded) <= tolerance, f"{name}: {measure:.2f} vs {recorded}"
    assert fell <= falls + 5.0, f"{name}: {fell:.1f}% falls vs {falls}%"
