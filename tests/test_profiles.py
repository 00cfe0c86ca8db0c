"""Invariants of training profiles: bundled files load, values are checked, derived sizes."""

from __future__ import annotations

import pytest

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.profile import Profile, bundled_profiles, load_profile

MAIN = ("straight", "multidir", "nao-straight", "nao-multidir")


def _write(tmp_path, text: str, name: str = "x.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _error(ref: str) -> str:
    with pytest.raises(KicklabError) as info:
        load_profile(ref)
    message = str(info.value)
    assert "\n" not in message, message
    return message


@pytest.mark.parametrize("name", bundled_profiles())
def test_bundled_profile_loads(name):
    """Every bundled profile loads, keeps its name and fits its rollout into minibatches."""
    p = load_profile(name)
    assert p.name == name
    assert p.batch_size * p.nminibatches == p.rollout_steps


def test_all_profiles_are_bundled():
    """The four main profiles and ``quick`` are bundled."""
    assert set(MAIN) | {"quick"} <= set(bundled_profiles())


def test_defaults_are_the_paper_values():
    """Profile's defaults are the paper's lr, gamma, nsteps, nminibatches and 64x64 net."""
    p = Profile()
    assert (p.learning_rate, p.gamma, p.n_steps, p.nminibatches, p.net_arch) == \
        (3e-4, 0.99, 2048, 32, (64, 64))


@pytest.mark.parametrize("name", MAIN)
def test_main_profiles_keep_the_paper_network_and_discount(name):
    """The main profiles keep the paper's gamma, nminibatches and 64x64 net (lr and nsteps
    differ where the profile file says why)."""
    p = load_profile(name)
    assert (p.gamma, p.nminibatches, p.net_arch) == (0.99, 32, (64, 64))


def test_multidir_profiles_start_from_a_straight_kick_that_exists():
    """Multi-directional profiles start from a bundled straight kick of their robot, as the
    paper did, or from scratch when the robot has none."""
    from kicklab.kicks import bundled_kicks, load_kick

    for name in ("multidir", "nao-multidir"):
        p = load_profile(name)
        assert p.directions == (-45.0, 45.0) and p.distances == (3.0, 10.0)
        if p.init:
            assert p.init in bundled_kicks()
            assert load_kick(p.init, p.robot).robot == p.robot


@pytest.mark.parametrize("name", bundled_profiles())
def test_to_toml_round_trips(tmp_path, name):
    """to_toml() reads back to an equal profile."""
    p = load_profile(name)
    assert load_profile(_write(tmp_path, p.to_toml())) == p


def test_to_toml_round_trips_optional_and_odd_values(tmp_path):
    """Optional fields, odd strings and small floats survive to_toml()."""
    p = Profile(name='odd "name" \\ ü', hours=1.5, fall_weight=3.0, learning_rate=1e-7,
                init="runs/a b/kick.kick", normalize_obs=False)
    assert load_profile(_write(tmp_path, p.to_toml())) == p


def test_batch_size_follows_sb3_convention():
    """SB3's batch size is n_steps * envs / nminibatches (PPO2's nminibatches)."""
    p = Profile(n_steps=2048, envs=8, nminibatches=32)
    assert (p.rollout_steps, p.batch_size) == (16384, 512)


def test_reward_weights_per_task():
    """Reward weights: the task's defaults, fall_weight and accuracy_weight when given."""
    assert Profile().reward_weights() == {"forward": 1.0, "lateral": 1.0, "fall": 1.0}
    multi = Profile(task="multidir")
    assert multi.reward_weights() == {"accuracy": 100.0, "fall": 25.0}
    assert multi.with_overrides(fall_weight=5, accuracy_weight=50).reward_weights() == \
        {"accuracy": 50.0, "fall": 5.0}


def test_env_kwargs_build_the_env():
    """env_kwargs() make the env the profile describes."""
    p = Profile(task="multidir", physics_substeps=2, fall_weight=10.0, fall_distance_credit=0.5)
    kwargs = p.env_kwargs()
    env = make_env(**kwargs)
    try:
        assert env.task.reward_weights() == p.reward_weights()
        assert env.world.physics.substeps == 2
        assert env.fall_credit == 0.5 and env.task.name == "multidir"
    finally:
        env.close()


def test_start_x_narrows_only_the_training_starts():
    """start_x sets the training env's start range; the default is the scenario's own."""
    from kicklab.scenario import ScenarioParams

    assert Profile().start_x == ScenarioParams().start_x
    env = make_env(**Profile(start_x=(-0.28, -0.2)).env_kwargs())
    try:
        assert env.scenario.params.start_x == (-0.28, -0.2)
        assert env.scenario.params.start_y == ScenarioParams().start_y
    finally:
        env.close()


def test_overrides_change_and_check():
    """with_overrides changes fields, ignores None and checks the result."""
    p = load_profile("straight")
    q = p.with_overrides(learning_rate=1e-3, envs=None, seed=7)
    assert (q.learning_rate, q.envs, q.seed) == (1e-3, p.envs, 7)
    with pytest.raises(KicklabError, match="learning_rate must be > 0"):
        p.with_overrides(learning_rate=-1.0)


def test_override_of_unknown_field_fails():
    """with_overrides with an unknown name is an error naming it."""
    with pytest.raises(KicklabError, match="'lr'"):
        Profile().with_overrides(lr=1e-3)


def test_unknown_key_names_key_and_file(tmp_path):
    """An unknown key is an error naming the key and the file."""
    path = _write(tmp_path, "learning_rat = 0.001\n")
    message = _error(path)
    assert path in message and "'learning_rat'" in message and "learning_rate" in message


def test_wrong_type_names_key_and_file(tmp_path):
    """A string where a number belongs is an error naming the key and the file."""
    path = _write(tmp_path, 'learning_rate = "fast"\n')
    message = _error(path)
    assert path in message and "learning_rate must be a number" in message


def test_negative_learning_rate(tmp_path):
    """A negative learning rate is rejected with the key, file and value."""
    path = _write(tmp_path, "learning_rate = -1\n")
    assert _error(path) == f"{path}: learning_rate must be > 0, got -1"


def test_zero_envs(tmp_path):
    """Zero envs is rejected."""
    assert "envs must be >= 1, got 0" in _error(_write(tmp_path, "envs = 0\nworkers = 1\n"))


def test_more_workers_than_envs(tmp_path):
    """More workers than envs is rejected."""
    assert "workers must be <= envs (2), got 3" in _error(
        _write(tmp_path, "envs = 2\nworkers = 3\nn_steps = 64\n"))


@pytest.mark.parametrize("text,key", [
    ("gamma = 1.5\n", "gamma"),
    ("n_steps = 0\n", "n_steps"),
    ("nminibatches = 0\n", "nminibatches"),
    ("nminibatches = 3\n", "nminibatches must divide"),
    ("init_std = 0\n", "init_std"),
    ('robot = "nao6"\n', "robot must be one of naotoe, nao"),
    ('task = "dribble"\n', "task"),
    ('action_map = "log"\n', "action_map"),
    ("hours = 0\n", "hours"),
    ("steps = 0\n", "steps"),
    ("checkpoint_minutes = -1\n", "checkpoint_minutes"),
    ("directions = [45, -45]\n", "directions"),
    ("distances = [3]\n", "distances"),
    ("fall_distance_credit = 1.5\n", "fall_distance_credit"),
    ("envs = 2.0\n", "envs must be an integer"),
    ("normalize_obs = 1\n", "normalize_obs"),
    ("net_arch = []\n", "net_arch"),
    ("learning_rate = inf\n", "learning_rate must be a finite number"),
    ("start_x = [-0.2, -0.28]\n", "start_x must be [lo, hi]"),
    ("start_x = [-0.28, 0.1]\n", "start_x must lie within"),
    ("clone_episodes = 1\n", "clone_episodes must be >= 2"),
    ('acting = "gpu"\n', "acting must be one of learner, workers"),
    ("noise_hold = 0.5\n", "noise_hold needs acting"),
    ('acting = "workers"\nnoise_hold = -0.1\n', "noise_hold must be in [0, 1]"),
])
def test_nonsense_value_names_key_and_file(tmp_path, text, key):
    """Each nonsense value is one error line naming the key and the file."""
    path = _write(tmp_path, text)
    message = _error(path)
    assert message.startswith(f"{path}: ") and key in message


def test_missing_file_lists_bundled(tmp_path):
    """A missing profile file is an error naming it and listing the bundled profiles."""
    path = str(tmp_path / "nope.toml")
    message = _error(path)
    assert path in message and "straight" in message and "quick" in message


def test_unknown_name_lists_bundled():
    """An unknown profile name lists the bundled profiles."""
    assert "multidir" in _error("no-such-profile")


def test_corrupt_toml_names_file(tmp_path):
    """A file that is not TOML is an error naming it and listing the bundled profiles."""
    path = _write(tmp_path, "learning_rate = = 3\n")
    message = _error(path)
    assert path in message and "not valid TOML" in message and "straight" in message


def test_override_error_names_the_profile():
    """Errors in overrides of a bundled profile name the profile."""
    with pytest.raises(KicklabError, match="profile 'quick': envs must be >= 1"):
        load_profile("quick").with_overrides(envs=0)
