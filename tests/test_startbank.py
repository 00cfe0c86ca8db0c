"""Saved trigger states: exact restores, and the bank never changes an episode."""

import numpy as np
import pytest

from kicklab.env import make_env


def _percepts(scenario, cycles=40):
    """Percept values of the next cycles under a fixed, moving command sequence."""
    out = []
    for k in range(cycles):
        targets = scenario.gait[k % len(scenario.gait)] + 0.2 * np.sin(k / 4)
        p = scenario.kick_cycle(targets, None)
        forces = [p.force(n) for n in ("lf", "rf", "lf1", "rf1")]
        out.append(np.concatenate([p.joint_angles, p.gyro, p.acc, p.torso_up, p.ball_rel,
                                   forces]))
    return np.array(out)


def _episode(env, seed):
    obs, _ = env.reset(seed=seed)
    first, done = obs.copy(), False
    while not done:
        obs, reward, done, _, info = env.step(np.full(env.action_space.shape, 0.3))
    return first, reward, info["ball_end"]


@pytest.mark.parametrize("substeps", [1, 2])
def test_restore_repeats_the_continuation(substeps):
    """Restoring a snapshot and continuing gives exactly the percepts of the original run."""
    from kicklab.world import PhysicsSettings

    env = make_env("naotoe", physics=PhysicsSettings(substeps=substeps))
    env.reset(seed=3)
    snap = env.scenario.snapshot()
    original = _percepts(env.scenario)
    env.reset(seed=5)  # somewhere else entirely
    env.scenario.restore(snap)
    assert np.array_equal(_percepts(env.scenario), original)
    env.world.discard(snap.world)
    env.close()


def test_bank_episode_is_a_function_of_the_seed():
    """With the bank a seed gives the same episode whether its start state is cached or not."""
    banked = make_env("naotoe", start_state_uses=4)
    fresh = make_env("naotoe", start_state_uses=4)
    a = [_episode(banked, s) for s in (8, 9, 8)]  # 9 and the second 8 restore walk-in 2
    assert banked.bank.walk_ins == 1 and banked.bank.restores == 2
    b = _episode(fresh, 8)  # walks in
    for x in (a[2], b):
        assert np.array_equal(a[0][0], x[0]) and a[0][1] == x[1]
        assert np.array_equal(a[0][2], x[2])
    assert np.array_equal(a[0][0][:-3], a[1][0][:-3])  # seeds 8 and 9 share the start state
    banked.close()
    fresh.close()


def test_bank_entries_are_used_at_most_uses_times():
    """Unseeded resets draw a new walk-in every ``uses`` resets."""
    env = make_env("naotoe", start_state_uses=2)
    env.reset(seed=0)
    starts = [env.reset()[0] for _ in range(4)]
    assert env.bank.walk_ins == 3  # seed 0's, then one per two unseeded resets
    assert np.array_equal(starts[0], starts[1]) and np.array_equal(starts[2], starts[3])
    assert not np.array_equal(starts[1], starts[2])
    env.close()
