"""`kicklab calibrate`: bad kicks and samples are one line; a small grid calibrates a kick."""

from __future__ import annotations

import numpy as np
import pytest

from kicklab.cli import cli
from kicklab.kickfile import read_kick_file
from kicklab.kicks import load_kick
from kicklab.kicks.calibrated import CommandSamples
from tests.commands.checks import assert_one_line_error
from tests.kickfiles import CALIBRATED, UNCALIBRATED


@pytest.mark.parametrize("kick, why", [("ppo", "ppo is not a multi-directional kick"),
                                       (str(CALIBRATED), "calibrated.kick is calibrated already"),
                                       ("nonesuch", "unknown kick 'nonesuch'")])
def test_bad_kicks_are_refused_before_sampling(runner, tmp_path, kick, why):
    """A straight, calibrated or unknown kick: one line, exit 2, nothing written."""
    result = runner.invoke(cli, ["calibrate", kick, "--out", str(tmp_path / "x.kick")])
    assert_one_line_error(result, why)
    assert not (tmp_path / "x.kick").exists()


def test_samples_of_other_features_are_refused(runner, tmp_path):
    """`--samples` whose feature count differs from `--features`: one line, exit 2."""
    rng = np.random.default_rng(3)
    CommandSamples(np.zeros((30, 2)), rng.normal(size=(30, 3)), rng.normal(size=(30, 2)),
                   np.zeros(30, bool), np.zeros(30)).save(tmp_path / "s.npz")
    result = runner.invoke(cli, ["calibrate", str(UNCALIBRATED), "--out", str(tmp_path / "x.kick"),
                                 "--samples", str(tmp_path / "s.npz")])
    assert_one_line_error(result, "the samples hold 3 features, --features ball up ball_angle "
                                  "are 9")
    assert not (tmp_path / "x.kick").exists()


@pytest.mark.parametrize("args, needle", [
    (["--directions", "a,b"], "'a,b' is not a comma-separated list of numbers"),
    (["--seeds", "0"], "--seeds"),
    (["--features", "ball,nonesuch"], "unknown observation field(s) nonesuch"),
])
def test_bad_options_are_one_line(runner, tmp_path, args, needle):
    """A bad grid, seed count or feature name: one line, exit 2."""
    rng = np.random.default_rng(3)
    CommandSamples(np.zeros((30, 2)), rng.normal(size=(30, 9)), rng.normal(size=(30, 2)),
                   np.zeros(30, bool), np.zeros(30)).save(tmp_path / "s.npz")
    result = runner.invoke(cli, ["calibrate", str(UNCALIBRATED), "--out", str(tmp_path / "x.kick"),
                                 "--samples", str(tmp_path / "s.npz"), *args])
    assert_one_line_error(result, needle)


def test_an_existing_out_needs_force(runner, tmp_path):
    """An --out file that exists is an error unless --force."""
    (tmp_path / "x.kick").write_text("keep")
    result = runner.invoke(cli, ["calibrate", str(UNCALIBRATED), "--out", str(tmp_path / "x.kick")])
    assert_one_line_error(result, "exists; pass --force")
    assert (tmp_path / "x.kick").read_text() == "keep"


def test_one_command_calibrates_and_the_samples_refit_alike(runner, tmp_path):
    """A one-command grid on 20 start states (the ball's position as the only feature) writes
    a calibrated kick whose model holds that command, with the samples saved; refitting from
    them writes the same model."""
    out, npz = tmp_path / "c.kick", tmp_path / "s.npz"
    result = runner.invoke(cli, ["calibrate", str(UNCALIBRATED), "--out", str(out),
                                 "--seeds", "20", "--directions", "0", "--distances", "6",
                                 "--features", "ball", "--save-samples", str(npz),
                                 "--workers", "1"])
    assert result.exit_code == 0, result.output
    assert "20 sample kicks (20 seeds x 1 commands)" in result.output
    kick = load_kick(str(out))
    assert kick.model.commands.tolist() == [[0.0, 6.0]]
    meta = read_kick_file(out)[1]["calibration"]
    assert meta["made_by"].startswith("kicklab calibrate ") and meta["seeds"] == 20
    again = tmp_path / "again.kick"
    result = runner.invoke(cli, ["calibrate", str(UNCALIBRATED), "--out", str(again),
                                 "--samples", str(npz), "--features", "ball"])
    assert result.exit_code == 0, result.output
    np.testing.assert_array_equal(load_kick(str(again)).model.weights, kick.model.weights)
