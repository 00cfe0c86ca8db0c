"""`kicklab train --algo cmaes`: a real CMA-ES run through the CLI, its checkpoint, resume,
Ctrl-C and bad input."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from kicklab.cli import cli
from kicklab.cmaes import GeneticRun
from kicklab.kicks import load_kick, read_keyframe
from tests.commands.checks import assert_one_line_error

#: a tiny search: 3 candidates on 1 start a generation (4 episodes with the centre), here
TINY = ["train", "--algo", "cmaes", "--runs-dir", "runs", "--workers", "1", "--envs", "1",
        "--set", "popsize=3", "--set", "cma_episodes=1", "--init", "keyframe"]
GENERATION_STEPS = 3 * 18  #: the candidates' transitions a generation (the centre's uncounted)


def _scores(run: Path) -> list[tuple[float, float]]:
    with open(run / "metrics.csv", newline="") as fh:
        return [(float(r["population_reward"]), float(r["mean_reward"]))
                for r in csv.DictReader(fh)]


def test_a_cmaes_run_writes_its_folder_and_a_keyframe_kick(runner):
    """A run writes PPO's run files, a loadable keyframe kick with how it was made, and a
    checkpoint that loads without unpickling."""
    result = runner.invoke(cli, [*TINY, "--name", "g", "--steps", str(2 * GENERATION_STEPS)])
    assert result.exit_code == 0, result.output
    run = Path("runs/g")
    for name in ("profile.toml", "command.txt", "seed", "metrics.csv", "curve.png",
                 "train.log", "kick.toml", "checkpoints/latest.npz"):
        assert (run / name).is_file(), name
    kick = read_keyframe(run / "kick.toml")
    assert len(kick.phases) == 4 and load_kick(str(run / "kick.toml"), "naotoe")
    assert "--algo cmaes" in (run / "kick.toml").read_text()
    with np.load(run / "checkpoints/latest.npz", allow_pickle=False) as z:
        assert z["scores"].shape == (2, 3)
    assert len(_scores(run)) == 2


def test_resume_continues_exactly_where_the_run_stopped(runner):
    """Two generations and a resume for two more give the scores of four in one go."""
    steps = 2 * GENERATION_STEPS
    assert runner.invoke(cli, [*TINY, "--name", "a", "--steps", str(2 * steps)]).exit_code == 0
    assert runner.invoke(cli, [*TINY, "--name", "b", "--steps", str(steps)]).exit_code == 0
    result = runner.invoke(cli, ["train", "--resume", "runs/b", "--steps", str(2 * steps)])
    assert result.exit_code == 0, result.output
    assert _scores(Path("runs/a")) == _scores(Path("runs/b"))
    assert "--resume runs/b" in Path("runs/b/command.txt").read_text()


def test_ctrl_c_ends_the_generation_and_saves(tmp_path):
    """SIGINT during a search saves the checkpoint and the kick, then exits 0."""
    proc = subprocess.Popen([sys.executable, "-m", "kicklab.cli", *TINY, "--name", "c",
                             "--steps", "10000000"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    metrics = tmp_path / "runs" / "c" / "metrics.csv"
    deadline = time.monotonic() + 120
    while not metrics.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "stopped" in out
    run = GeneticRun(tmp_path / "runs" / "c")
    assert run.latest_checkpoint()["meta"]["generation"] >= 1
    assert read_keyframe(run.kick_path).robot == "naotoe"


def _bad_keyframe(path: Path) -> str:
    path.write_text('name = "bad"\nrobot = "naotoe"\n[[phase]]\ncycles = 3\n'
                    "joints.rle4 = { angle = 200.0, speed = 3.0 }\n")
    return str(path)


@pytest.mark.parametrize("args, needle", [
    (["--set", "popsize=1"], "popsize"),
    (["--init", "ppo"], "keyframe kick"),
    (["--multi-dir"], "straight"),
    (["--init", "nosuch"], "nosuch"),
    (["--set", "keyframes=19"], "keyframes"),
])
def test_bad_cmaes_input_is_one_line_exit_2(runner, args, needle):
    """Each bad CMA-ES setting fails with one `error:` line, exit 2, and no run folder."""
    result = runner.invoke(cli, ["train", "--algo", "cmaes", "--name", "x", *args])
    assert_one_line_error(result, needle)
    assert not Path("runs/x").exists()


def test_an_init_keyframe_outside_the_joint_range_is_refused(runner, tmp_path):
    """A start kick whose angle lies past a joint's stop is refused, naming the field."""
    bad = _bad_keyframe(tmp_path / "bad.toml")
    result = runner.invoke(cli, ["train", "--algo", "cmaes", "--init", bad, "--name", "x"])
    assert_one_line_error(result, "rle4", "range")


def test_resume_with_algo_is_refused(runner):
    """--resume takes the run's own learner; --algo with it is a one-line error."""
    result = runner.invoke(cli, ["train", "--resume", "runs/none", "--algo", "cmaes"])
    assert_one_line_error(result, "--algo")
