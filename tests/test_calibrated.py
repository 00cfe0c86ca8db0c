"""Invariants of calibrated kicks: the command model fits and picks as its formula says, the
kick plays its inner kick with the picked command, and the model travels in the kick file."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kickfile import read_kick_file, save_kick_file
from kicklab.kicks import load_kick
from kicklab.kicks.calibrated import (
    FEATURES,
    CalibratedKick,
    CommandModel,
    CommandSamples,
    feature_columns,
    fit_command_model,
    sample_commands,
    write_calibrated,
)
from kicklab.kicks.carried import unwrap
from kicklab.kicks.residual import ResidualKick
from kicklab.layout import task_columns
from kicklab.profile import Profile
from kicklab.robot import get_robot
from kicklab.warmstart import check_init
from tests.kickfiles import CALIBRATED, ROOT, UNCALIBRATED

N_FEATURES = len(feature_columns("naotoe"))


def exact_model(commands, falls=None) -> CommandModel:
    """A model whose every command sends the ball exactly to the command's own target point."""
    commands = np.asarray(commands, dtype=np.float64)
    weights = np.zeros((len(commands), 1 + 2 * N_FEATURES, 2))
    a = np.radians(commands[:, 0])
    weights[:, 0, 0], weights[:, 0, 1] = commands[:, 1] * np.cos(a), commands[:, 1] * np.sin(a)
    falls = np.zeros(len(commands)) if falls is None else np.asarray(falls, dtype=np.float64)
    return CommandModel(commands, np.zeros(N_FEATURES), np.ones(N_FEATURES), weights,
                        np.zeros(len(commands)), falls, -12.0)


def test_fit_recovers_ends_that_depend_linearly_on_the_features():
    """Noise-free ends, linear in the features per command, are predicted to within 2 cm."""
    rng = np.random.default_rng(0)
    grid = np.array([[0.0, 5.0], [20.0, 8.0]])
    commands = np.repeat(grid, 300, axis=0)
    features = rng.normal(size=(len(commands), N_FEATURES))
    slope = rng.normal(scale=0.3, size=(N_FEATURES, 2))
    ends = features @ slope + np.where(commands[:, :1] > 0, [6.0, 2.0], [5.0, 0.0])
    model = fit_command_model(commands, features, ends, np.zeros(len(commands), bool),
                              np.zeros(len(commands)))
    for i in (0, 450):
        k = int(commands[i, 0] > 0)
        assert np.abs(model.predict(features[i])[k] - ends[i]).max() < 0.02
    assert model.spread.max() < 1e-3


def test_fit_counts_falls_and_their_mean_reward():
    """A command's fall share and the samples' mean fall reward are what the samples say."""
    rng = np.random.default_rng(1)
    commands = np.repeat([[0.0, 5.0]], 100, axis=0)
    fell = np.arange(100) < 10
    model = fit_command_model(commands, rng.normal(size=(100, N_FEATURES)),
                              rng.normal(size=(100, 2)), fell, np.where(fell, -8.0, 50.0))
    assert model.falls[0] == pytest.approx(0.1)
    assert model.fall_value == pytest.approx(-8.0)


def test_fit_with_too_few_standing_samples_is_an_error():
    """A command with fewer standing samples than coefficients is a clear error."""
    with pytest.raises(KicklabError, match="standing samples"):
        fit_command_model(np.zeros((5, 2)), np.zeros((5, N_FEATURES)), np.zeros((5, 2)),
                          np.zeros(5, bool), np.zeros(5))


def test_choose_picks_the_command_whose_end_is_nearest_the_target():
    """With exact predictions and no falls the pick is the grid command nearest the target."""
    grid = [(a, d) for a in (-20.0, 0.0, 20.0) for d in (3.0, 6.0, 9.0)]
    model = exact_model(grid)
    f = np.zeros(N_FEATURES)
    assert model.choose(f, math.radians(20.0), 6.0).tolist() == [20.0, 6.0]
    assert model.choose(f, math.radians(-17.0), 8.2).tolist() == [-20.0, 9.0]
    assert model.choose(f, 0.0, 3.4).tolist() == [0.0, 3.0]


def test_falls_weigh_against_a_command():
    """Of two commands predicted alike, the one that falls half the time is not picked."""
    model = exact_model([(0.0, 6.0), (0.0, 6.0001)], falls=[0.5, 0.0])
    assert model.choose(np.zeros(N_FEATURES), 0.0, 6.0).tolist() == [0.0, 6.0001]


def test_scores_are_the_expected_multidir_reward():
    """A standing command's score is 100 (d - sqrt(miss^2 + spread)) / d."""
    model = exact_model([(0.0, 5.0)])
    model.spread[0] = 0.25
    score = model.scores(np.zeros(N_FEATURES), 0.0, 6.0)[0]
    assert score == pytest.approx(100 * (6.0 - math.sqrt(1.0 + 0.25)) / 6.0)


class Recorder:
    """A kick that records the observations it is given and acts zero."""

    name, robot = "recorder", "naotoe"

    def __init__(self):
        self.seen = []

    def reset(self, actions):
        self.seen = []

    def act(self, obs, cycle):
        self.seen.append(np.array(obs))
        return np.zeros(4)


def test_calibrated_kick_plays_its_kick_with_the_picked_command():
    """Every cycle the inner kick sees the command picked at cycle 0, in radians and tenths."""
    inner = Recorder()
    kick = CalibratedKick(inner, exact_model([(-20.0, 3.0), (20.0, 9.0)]))
    kick.reset(None)
    di, dd = task_columns(get_robot("naotoe"))
    obs = np.zeros(120)
    obs[di], obs[dd] = math.radians(25.0), 0.85
    for cycle in range(3):
        kick.act(obs, cycle)
    assert kick.command.tolist() == [20.0, 9.0]
    for seen in inner.seen:
        assert seen[di] == pytest.approx(math.radians(20.0))
        assert seen[dd] == pytest.approx(0.9)
    assert obs[di] == pytest.approx(math.radians(25.0))  # the env's observation is untouched


@pytest.fixture(scope="module")
def calibrated_file(tmp_path_factory):
    """The multidir kick of trained/ppo-multidir-8 (update 147) with an exact model in a file."""
    path = tmp_path_factory.mktemp("cal") / "cal.kick"
    model = exact_model([(a, d) for a in (-20.0, 0.0, 20.0) for d in (3.0, 6.0, 9.0)])
    write_calibrated(UNCALIBRATED, path, model, {"from": str(UNCALIBRATED), "seeds": 0})
    return path, model


def test_calibrated_file_loads_as_a_calibrated_kick_with_its_model(calibrated_file):
    """The model read back equals the one written; the inner kick is the residual kick."""
    path, model = calibrated_file
    kick = load_kick(str(path), "naotoe")
    assert isinstance(unwrap(kick), CalibratedKick) and isinstance(kick.kick, ResidualKick)
    for name in ("commands", "weights", "falls", "spread", "mean", "scale"):
        np.testing.assert_array_equal(getattr(kick.model, name), getattr(model, name))
    _, meta = read_kick_file(path)
    assert meta["calibration"]["features"] == list(FEATURES)
    assert kick.meta["task"] == "multidir"


def test_the_kept_calibrated_kick_calibrates_a_kick_that_ships():
    """The world-1 calibrated kick kept with its run loads calibrated, and the kick it
    calibrates is in the repo."""
    kick = load_kick(str(CALIBRATED), "naotoe")
    assert isinstance(unwrap(kick), CalibratedKick)
    _, meta = read_kick_file(CALIBRATED)
    assert (ROOT / meta["calibration"]["from"]) == UNCALIBRATED and UNCALIBRATED.exists()
    info = meta["calibration"]
    assert len(kick.model.commands) == info["samples"] // info["seeds"]


def test_calibrating_a_calibrated_kick_is_an_error(calibrated_file, tmp_path):
    """A calibrated kick cannot be calibrated again (its model would be fitted on itself)."""
    path, model = calibrated_file
    with pytest.raises(KicklabError, match="calibrated already"):
        write_calibrated(str(path), tmp_path / "again.kick", model, {})


def test_init_from_a_calibrated_kick_is_an_error(calibrated_file):
    """`kicklab train --init` refuses a calibrated kick and names the kick it calibrates."""
    path, _ = calibrated_file
    profile = Profile(name="t", task="multidir", init=str(path))
    with pytest.raises(KicklabError, match="calibrated kick.*ppo-multidir"):
        check_init(profile)


def test_damaged_calibration_is_a_clear_error(calibrated_file, tmp_path):
    """A calibration tensor of the wrong shape makes loading a one-line KicklabError."""
    path, _ = calibrated_file
    tensors, meta = read_kick_file(path)
    tensors["calibration/falls"] = torch.zeros(3, dtype=torch.float64)
    policy = {k: v for k, v in tensors.items()
              if not k.startswith(("base/", "calibration/", "obs_rms"))}
    extra = {k: v for k, v in tensors.items() if k.startswith(("base/", "calibration/"))}
    bad = tmp_path / "bad.kick"
    save_kick_file(bad, policy, meta, (tensors["obs_rms.mean"].numpy(),
                                       tensors["obs_rms.var"].numpy()), extra)
    with pytest.raises(KicklabError, match="bad.kick.*falls has shape"):
        load_kick(str(bad), "naotoe")


def test_sample_commands_plays_each_command_on_the_same_start():
    """Samples of a real kick: one row per (seed, command); a replay gives the same end."""
    env = make_env("naotoe", "multidir", directions=(-30.0, 30.0), distances=(3.0, 10.0))
    kick = load_kick(str(UNCALIBRATED), "naotoe")
    try:
        s = sample_commands(env, kick, [5], [(0.0, 4.0), (0.0, 8.0)])
        again = sample_commands(env, kick, [5], [(0.0, 8.0)])
    finally:
        env.close()
    assert s.commands.tolist() == [[0.0, 4.0], [0.0, 8.0]]
    assert s.features.shape == (2, N_FEATURES)
    np.testing.assert_array_equal(s.features[0], s.features[1])  # one start state per seed
    np.testing.assert_allclose(again.ends[0], s.ends[1])
    both = CommandSamples.concat([s, again])
    assert len(both.fell) == 3 and both.fell.dtype == bool


def test_sampling_a_calibrated_kick_is_an_error():
    """A calibrated kick would override the sampled commands: sampling it is refused."""
    with pytest.raises(KicklabError, match="calibrated already"):
        sample_commands(None, load_kick(str(CALIBRATED)), [1], [(0.0, 5.0)])


def test_samples_round_trip_through_npz(tmp_path):
    """Saved samples load back equal, and a damaged file is a one-line error."""
    rng = np.random.default_rng(2)
    s = CommandSamples(rng.normal(size=(4, 2)), rng.normal(size=(4, N_FEATURES)),
                       rng.normal(size=(4, 2)), np.array([True, False, False, True]),
                       rng.normal(size=4))
    s.save(tmp_path / "s.npz")
    back = CommandSamples.load(tmp_path / "s.npz")
    for name in ("commands", "features", "ends", "fell", "rewards"):
        np.testing.assert_array_equal(getattr(back, name), getattr(s, name))
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(KicklabError, match="cannot read samples"):
        CommandSamples.load(tmp_path / "bad.npz")
