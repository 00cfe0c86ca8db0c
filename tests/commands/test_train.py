"""`kicklab train`: a real quick PPO run through the CLI, resume, Ctrl-C, bad input."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kicklab.cli import cli
from kicklab.kicks import load_kick
from kicklab.runs import RunFolder
from tests.commands.checks import assert_one_line_error

QUICK = ["train", "--profile", "quick", "--runs-dir", "runs"]




@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    """One real `kicklab train --profile quick` run, shared by the tests that read it."""
    root = tmp_path_factory.mktemp("train")
    from click.testing import CliRunner

    cwd = os.getcwd()
    os.chdir(root)
    try:
        result = CliRunner().invoke(cli, [*QUICK, "--name", "q", "--steps", "256"])
    finally:
        os.chdir(cwd)
    assert result.exit_code == 0, result.output
    return root / "runs" / "q"


@pytest.fixture(scope="module")
def ppo_residual(tmp_path_factory) -> Path:
    """A residual kick file on a reach kick on a plain trained kick (its policy: that kick's)."""
    from kicklab.kickfile import save_kick_file
    from kicklab.kicks.residual import pack_base
    from tests.test_residual import plain_kick_file

    folder = tmp_path_factory.mktemp("res")
    tensors, meta, plain = plain_kick_file(folder)
    reach = folder / "reach.toml"
    reach.write_text(f'name = "r"\nworld = 3\nbase = "{plain.name}"\nreach_ref = 0.2\n'
                     'reach_span = 0.05\n'
                     '[gain]\nrle4 = 0.1\n')
    own = {k: v for k, v in tensors.items() if not k.startswith("obs_rms")}
    extra, spec = pack_base(reach)
    save_kick_file(folder / "res.kick", own, {**meta, "base": spec}, None, extra)
    return folder / "res.kick"


def test_quick_run_writes_the_run_folder(quick_run):
    """A run folder holds profile, command, seed, metrics, curve, log, checkpoint and kick."""
    for name in ("profile.toml", "command.txt", "seed", "metrics.csv", "curve.png", "train.log",
                 "checkpoints/latest.pt", "kick.kick"):
        assert (quick_run / name).is_file(), name
    assert "train --profile quick" in (quick_run / "command.txt").read_text()


def test_checkpoint_kicks_are_kept(quick_run):
    """With keep_kicks each checkpoint's kick is kept by update; the last is the run's kick."""
    kept = RunFolder(quick_run).kept_kicks()
    last = int(RunFolder(quick_run).metrics()[-1]["update"])
    assert kept and kept[-1].name == f"update-{last:05d}.kick"
    assert kept[-1].read_bytes() == (quick_run / "kick.kick").read_bytes()
    assert load_kick(str(kept[-1]), "naotoe").robot == "naotoe"


def test_kept_kicks_sort_by_update_number(tmp_path):
    """Kept kicks come in update order past 99,999 updates; other files are ignored."""
    (tmp_path / "kicks").mkdir()
    for name in ("update-100000.kick", "update-99999.kick", "update-00007.kick", "notes.kick"):
        (tmp_path / "kicks" / name).write_bytes(b"")
    names = [p.name for p in RunFolder(tmp_path).kept_kicks()]
    assert names == ["update-00007.kick", "update-99999.kick", "update-100000.kick"]


def test_steps_count_real_transitions(quick_run):
    """The step counter is the sum of the rollouts' real transitions and reaches the budget."""
    rows = RunFolder(quick_run).metrics()
    assert rows and rows[-1]["steps"] >= 256
    assert rows[-1]["steps"] == sum(r["rollout_steps"] for r in rows)


def test_kick_file_plays_an_episode(quick_run):
    """The run's kick file loads through load_kick and plays a full episode."""
    from kicklab.env import make_env
    from kicklab.episodes import run_episode

    kick = load_kick(str(quick_run / "kick.kick"), "naotoe")
    env = make_env("naotoe", "straight")
    result = run_episode(env, kick, seed=5)
    env.close()
    assert result.stable_cycles >= 0 and result.distance >= 0


def test_resume_continues_the_step_count(quick_run, tmp_path, runner):
    """--resume with a larger budget starts from the checkpoint's steps and goes on."""
    import shutil

    run = tmp_path / "runs" / "r"
    shutil.copytree(quick_run, run)
    before = RunFolder(run).metrics()[-1]
    result = runner.invoke(cli, ["train", "--resume", str(run), "--steps",
                                 str(int(before["steps"]) + 256)])
    assert result.exit_code == 0, result.output
    rows = RunFolder(run).metrics()
    assert rows[len(RunFolder(quick_run).metrics()) - 1] == before
    assert rows[-1]["update"] > before["update"] and rows[-1]["steps"] > before["steps"]
    assert "resumed at update" in (run / "train.log").read_text()
    first = (run / "metrics.csv").read_text().splitlines()[1].split(",")
    assert "." not in first[0] + first[1] + first[2] + first[8]  # counts stay integers
    history = RunFolder(run).commands()
    assert len(history) == 2 and "--resume" in history[1] and "--resume" not in history[0]


def _first_std(run: str) -> float:
    """The policy std the run's first update ended with (metrics.csv)."""
    return float(RunFolder(Path(run)).metrics()[0]["std"])


def test_init_from_a_kick_file(quick_run, runner):
    """--init takes a kick file: the new run starts from its weights, and its std."""
    result = runner.invoke(cli, [*QUICK, "--name", "i", "--steps", "128", "--init",
                                 str(quick_run / "kick.kick")])
    assert result.exit_code == 0, result.output
    assert "initialised from kick" in Path("runs/i/train.log").read_text()
    kick_std = float(RunFolder(quick_run).metrics()[-1]["std"])
    assert _first_std("runs/i") == pytest.approx(kick_std, rel=0.05)


@pytest.mark.parametrize("init", ["kick", "reach"])
def test_init_from_a_kick_file_may_reset_its_std(quick_run, runner, tmp_path, init):
    """keep_kick_std=false starts a run from a kick file, or from a reach kick cloned on
    one, at the profile's init_std."""
    ref = quick_run / "kick.kick"
    if init == "reach":
        ref = tmp_path / "reach.toml"
        ref.write_text(f'name = "r"\nworld = 3\nbase = "{quick_run / "kick.kick"}"\n'
                     'reach_ref = 0.2\n'
                       'reach_span = 0.05\n[gain]\nrle1 = 0.1\n')
    result = runner.invoke(cli, [*QUICK, "--name", "s", "--steps", "128", "--init", str(ref),
                                 "--set", "keep_kick_std=false", "--set", "init_std=0.007",
                                 "--set", "clone_episodes=4", "--set", "clone_epochs=2"])
    assert result.exit_code == 0, result.output
    assert "std reset to init_std 0.007" in Path("runs/s/train.log").read_text()
    assert _first_std("runs/s") == pytest.approx(0.007, rel=0.05)


def test_init_from_a_reach_kick_starts_from_its_base_weights(quick_run, runner, tmp_path):
    """--init with a reach kick on a trained kick loads the base's weights, then clones."""
    reach = tmp_path / "reach.toml"
    reach.write_text(f'name = "r"\nworld = 3\nbase = "{quick_run / "kick.kick"}"\n'
                     'reach_ref = 0.2\n'
                     'reach_span = 0.05\n[gain]\nrle1 = 0.1\n')
    result = runner.invoke(cli, [*QUICK, "--name", "rk", "--steps", "128", "--init", str(reach)])
    assert result.exit_code == 0, result.output
    log = Path("runs/rk/train.log").read_text()
    assert "started from the weights of" in log and "by behaviour cloning" in log


def test_multidir_init_from_an_aim_kick_opens_the_task_inputs(quick_run, runner, tmp_path):
    """--multi-dir --init with an aim kick on a straight kick opens the base's direction and
    distance inputs before cloning, so the policy can learn to follow them."""
    aim = tmp_path / "aim.toml"
    aim.write_text(f'name = "a"\nbase = "{quick_run / "kick.kick"}"\n[aim_left]\nrle2 = 0.1\n')
    result = runner.invoke(cli, ["train", "--multi-dir", "--envs", "2", "--steps", "100",
                                 "--name", "ma", "--init", str(aim), "--set", "clone_episodes=8",
                                 "--set", "clone_epochs=5"])
    assert result.exit_code == 0, result.output
    log = Path("runs/ma/train.log").read_text()
    assert "inputs opened" in log and "by behaviour cloning" in log


def _residual_run(runner, tmp_path: Path, quick_run: Path, name: str) -> Path:
    """A quick residual run ``runs/<name>`` on a reach kick (named "r") on the quick run's
    kick; the reach file's path."""
    reach = tmp_path / "reach.toml"
    reach.write_text(f'name = "r"\nworld = 3\nbase = "{quick_run / "kick.kick"}"\n'
                     'reach_ref = 0.2\n'
                     'reach_span = 0.05\n[gain]\nrle1 = 0.1\n')
    result = runner.invoke(cli, [*QUICK, "--name", name, "--steps", "128", "--init", str(reach),
                                 "--set", "residual=true", "--set", "clone_episodes=4",
                                 "--set", "clone_epochs=2"])
    assert result.exit_code == 0, result.output
    return reach


def test_residual_run_adds_to_its_base_and_ships_it(quick_run, runner, tmp_path):
    """--set residual=true with a reach kick trains on top of the kick (no cloning) and the
    run's kick file carries the base: it loads after the reach file is gone."""
    from kicklab.kicks.residual import ResidualKick

    reach = _residual_run(runner, tmp_path, quick_run, "res")
    log = Path("runs/res/train.log").read_text()
    assert "residual policy" in log and "by behaviour cloning" not in log
    reach.unlink()
    kick = load_kick("runs/res/kick.kick")
    assert isinstance(kick, ResidualKick) and kick.base.name == "r"


def test_init_from_a_residual_kick_goes_on_as_a_residual_run(runner, tmp_path, quick_run):
    """--init with a residual kick makes the new run residual over the same base (also a
    multidir run from a straight residual kick), and its kick carries that base."""
    from kicklab.kicks.residual import ResidualKick
    from kicklab.profile import load_profile

    _residual_run(runner, tmp_path, quick_run, "r1")
    result = runner.invoke(cli, ["train", "--multi-dir", "--envs", "2", "--steps", "100",
                                 "--name", "r2", "--init", "runs/r1/kick.kick"])
    assert result.exit_code == 0, result.output
    log = Path("runs/r2/train.log").read_text()
    assert "initialised from residual kick" in log and "inputs opened" in log
    assert load_profile("runs/r2/profile.toml").residual
    kick = load_kick("runs/r2/kick.kick")
    assert isinstance(kick, ResidualKick) and kick.base.name == "r"


def test_a_reach_kick_on_a_residual_kick_starts_a_residual_run(runner, tmp_path, ppo_residual):
    """A reach kick whose base is a residual kick starts a residual run; its kick file nests
    both bases and plays after the files it came from are gone."""
    import shutil

    from kicklab.env import make_env
    from kicklab.episodes import run_episode
    from kicklab.kicks.reach import ReachKick
    from kicklab.kicks.residual import ResidualKick

    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(ppo_residual, src / "res.kick")
    reach = src / "on_res.toml"
    reach.write_text('name = "x"\nworld = 3\nbase = "res.kick"\n[aim_left]\nrle2 = 0.1\n')
    result = runner.invoke(cli, [*QUICK, "--name", "rr", "--steps", "128", "--init", str(reach),
                                 "--set", "residual=true", "--set", "clone_episodes=4",
                                 "--set", "clone_epochs=2"])
    assert result.exit_code == 0, result.output
    shutil.rmtree(src)
    kick = load_kick("runs/rr/kick.kick")
    assert isinstance(kick, ResidualKick) and isinstance(kick.base, ReachKick)
    inner = kick.base.base
    assert isinstance(inner, ResidualKick) and inner.base.name == "r"
    env = make_env("naotoe", "straight")
    try:
        assert run_episode(env, kick, 5).distance >= 0
    finally:
        env.close()


def test_residual_run_refuses_a_trained_init(quick_run, runner):
    """A residual run needs a keyframe or reach kick to add to: a .kick init is one line."""
    result = runner.invoke(cli, [*QUICK, "--name", "rb", "--steps", "128", "--init",
                                 str(quick_run / "kick.kick"), "--set", "residual=true"])
    assert_one_line_error(result, "residual run starts from a keyframe or reach kick",
                          "not a plain trained kick")
    assert not Path("runs/rb").exists()


@pytest.mark.parametrize("acting", ["learner", "workers"])
def test_ctrl_c_saves_a_valid_kick(tmp_path, acting):
    """SIGINT to a running `kicklab train` saves a checkpoint and the kick, then exits 0,
    whether the learner or the workers compute the actions."""
    proc = subprocess.Popen([sys.executable, "-m", "kicklab.cli", *QUICK, "--name", "c",
                             "--steps", "1000000", "--set", f"acting={acting}"],
                            cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    metrics = tmp_path / "runs" / "c" / "metrics.csv"
    deadline = time.monotonic() + 120
    while not metrics.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "stopped" in out
    assert not any(b in out for b in ("pybullet build time", "Constraint Solver", "switched"))
    kick = load_kick(str(tmp_path / "runs" / "c" / "kick.kick"), "naotoe")
    assert kick.robot == "naotoe"
    assert RunFolder(tmp_path / "runs" / "c").latest_checkpoint().update >= 1


@pytest.mark.parametrize("args, needle", [
    (["--profile", "nosuch"], "nosuch"),
    (["--envs", "0"], "envs"),
    (["--envs", "2", "--workers", "3"], "workers"),
    (["--robot", "asimo"], "naotoe"),
    (["--seed", "-1"], "--seed"),
    (["--steps", "0"], "steps"),
    (["--hours", "-1"], "hours"),
])
def test_bad_option_is_one_line_exit_2(runner, args, needle):
    """Each bad training option fails with one `error:` line, exit 2, and no run folder."""
    result = runner.invoke(cli, ["train", *args])
    assert_one_line_error(result, needle)
    assert not any(Path("runs").glob("*/kick.kick"))


def test_corrupt_profile_file(runner):
    """A profile file that is not TOML is one error line naming the file."""
    Path("bad.toml").write_text("learning_rate = = 3\n")
    assert_one_line_error(runner.invoke(cli, ["train", "--profile", "bad.toml"]), "bad.toml")


def test_unknown_profile_key(runner):
    """An unknown key in a profile names the key and the file."""
    Path("odd.toml").write_text('name = "odd"\nlearning_rat = 0.1\n')
    assert_one_line_error(runner.invoke(cli, ["train", "--profile", "odd.toml"]),
                           "learning_rat", "odd.toml")


def test_resume_may_switch_collection_during_updates(quick_run, tmp_path, runner):
    """--resume --[no-]collect-during-update changes only that setting; the history says so."""
    import shutil

    run = tmp_path / "runs" / "c"
    shutil.copytree(quick_run, run)
    before = RunFolder(run).profile()
    for flag, value in (("--collect-during-update", True), ("--no-collect-during-update", False)):
        steps = int(RunFolder(run).metrics()[-1]["steps"]) + 128
        result = runner.invoke(cli, ["train", "--resume", str(run), "--steps", str(steps), flag])
        assert result.exit_code == 0, result.output
        after = RunFolder(run).profile()
        assert after.collect_during_update is value
        assert after.with_overrides(collect_during_update=before.collect_during_update,
                                    steps=before.steps) == before
        assert RunFolder(run).commands()[-1].endswith(flag)


def test_resume_may_set_the_reward(quick_run, tmp_path, runner):
    """--resume --set fall_weight=3 changes that profile value only, and the history says so."""
    import shutil

    run = tmp_path / "runs" / "f"
    shutil.copytree(quick_run, run)
    before = RunFolder(run).profile()
    steps = int(RunFolder(run).metrics()[-1]["steps"]) + 128
    result = runner.invoke(cli, ["train", "--resume", str(run), "--steps", str(steps),
                                 "--set", "fall_weight=3"])
    assert result.exit_code == 0, result.output
    after = RunFolder(run).profile()
    assert after.fall_weight == 3.0 and after.reward_weights()["fall"] == 3.0
    assert after.with_overrides(steps=before.steps).to_dict() == \
        {**before.to_dict(), "fall_weight": 3.0}
    assert RunFolder(run).commands()[-1].endswith("--set fall_weight=3")


def test_set_changes_a_new_run_profile(runner):
    """--set on a new run lands in its resolved profile; a flag given too wins over --set."""
    result = runner.invoke(cli, [*QUICK, "--name", "s", "--steps", "64", "--set",
                                 "fall_weight=2.5", "--set", "envs=4", "--envs", "2"])
    assert result.exit_code == 0, result.output
    profile = RunFolder(Path("runs/s")).profile()
    assert profile.fall_weight == 2.5 and profile.envs == 2


@pytest.mark.parametrize("args, words", [
    (["--set", "fall_wieght=3"], ("fall_wieght", "fall_weight")),
    (["--set", "learning_rate=-1"], ("learning_rate",)),
    (["--set", "noequals"], ("KEY=VALUE",)),
    (["--set", "envs=zero"], ("envs",)),
])
def test_bad_set_is_one_line(args, words, runner):
    """A --set with an unknown key, a bad value or no '=' is a one-line error naming it."""
    result = runner.invoke(cli, [*QUICK, "--name", "bad", *args])
    assert_one_line_error(result, *words)
    assert not Path("runs/bad").exists()


def test_resume_refuses_to_set_the_network(quick_run, runner):
    """--resume --set net_arch=... is refused: the checkpoint fixes the network."""
    result = runner.invoke(cli, ["train", "--resume", str(quick_run), "--set", "net_arch=[8]"])
    assert_one_line_error(result, "net_arch", "fixed by the run")


def test_resume_of_a_folder_that_is_not_a_run(runner):
    """--resume of a folder without a run's files says it is not a run."""
    Path("notarun").mkdir()
    result = runner.invoke(cli, ["train", "--resume", "notarun"])
    assert_one_line_error(result, "not a kicklab run")


def test_init_with_a_kick_for_another_robot(quick_run, runner):
    """--init with a NAOToe kick for a NAO run is refused before training."""
    result = runner.invoke(cli, [*QUICK, "--robot", "nao", "--name", "n", "--init",
                                 str(quick_run / "kick.kick")])
    assert_one_line_error(result, "naotoe", "nao")


def test_unwritable_runs_folder(runner):
    """A runs folder that cannot be created (its parent is a file) is one error line."""
    Path("afile").write_text("not a folder\n")
    result = runner.invoke(cli, ["train", "--profile", "quick", "--runs-dir", "afile/runs"])
    assert_one_line_error(result, "afile/runs")


def test_disk_full_during_checkpoint_keeps_the_old_one(quick_run, tmp_path, monkeypatch):
    """A write that fails midway (disk full) leaves the old checkpoint intact and no temp file."""
    import errno
    import shutil

    import torch

    run_path = tmp_path / "full"
    shutil.copytree(quick_run, run_path)
    ckpt = run_path / "checkpoints" / "latest.pt"
    before = ckpt.read_bytes()

    def full_disk(obj, f, *a, **k):
        open(f, "wb").write(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device")

    from kicklab.env import make_env
    from kicklab.runs import Checkpoint
    from kicklab.training import Normaliser, build_model

    run = RunFolder(run_path)
    env = make_env("naotoe", "straight")
    model = build_model(run.profile(), env.observation_space, env.action_space, 0)
    env.close()
    monkeypatch.setattr(torch, "save", full_disk)
    with pytest.raises(OSError):
        run.save(model, Normaliser(120, True), Checkpoint(update=99), None)
    assert ckpt.read_bytes() == before
    assert list(ckpt.parent.iterdir()) == [ckpt]
    assert RunFolder(run_path).latest_checkpoint().update >= 1


def test_multi_dir_works_as_written(runner):
    """`kicklab train --multi-dir` trains the multidir profile (from its start kick) and
    writes a multi-directional kick file."""
    from kicklab.kickfile import read_kick_file

    result = runner.invoke(cli, ["train", "--multi-dir", "--envs", "2", "--steps", "100",
                                 "--name", "md"])
    assert result.exit_code == 0, result.output
    _, meta = read_kick_file("runs/md/kick.kick")
    assert meta["task"] == "multidir" and meta["robot"] == "naotoe"


def test_resume_without_a_checkpoint_is_refused_and_changes_nothing(runner):
    """--resume of a run that has no checkpoint is one line saying what the folder holds and
    how to start afresh; it trains nothing and writes nothing."""
    from kicklab.profile import load_profile

    run = RunFolder.create("runs", "early", load_profile("quick"), "kicklab train --name early")
    before = {p.name: p.read_bytes() for p in run.path.iterdir() if p.is_file()}
    result = runner.invoke(cli, ["train", "--resume", "runs/early"])
    assert_one_line_error(result, "no checkpoint", "command.txt", "remove the folder",
                          "kicklab train --name early")
    assert {p.name: p.read_bytes() for p in run.path.iterdir() if p.is_file()} == before


def test_killed_run_resumes_from_its_first_update(tmp_path):
    """SIGKILL after the first update (checkpoints every 10 minutes): the run has a checkpoint
    already, resumes from it, and metrics.csv's updates count up without folding back."""
    proc = subprocess.Popen([sys.executable, "-m", "kicklab.cli", *QUICK, "--name", "k",
                             "--steps", "1000000", "--checkpoint-minutes", "10"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    run = RunFolder(tmp_path / "runs" / "k")
    deadline = time.monotonic() + 120
    while not (run.path / "checkpoints" / "latest.pt").exists() and proc.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.1)
    proc.kill()
    proc.communicate(timeout=60)
    saved = run.latest_checkpoint().update
    assert saved >= 1
    result = subprocess.run([sys.executable, "-m", "kicklab.cli", "train", "--resume", "runs/k",
                             "--steps", str(run.latest_checkpoint().steps + 128)],
                            cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    updates = [int(r["update"]) for r in run.metrics()]
    assert updates == list(range(1, len(updates) + 1)) and updates[-1] > saved


@pytest.mark.parametrize("name", ["../../escape", "a/b", "..", ".", " x"])
def test_run_name_is_one_folder_name(runner, name):
    """--name that is not a single folder name is one line; nothing is written anywhere."""
    result = runner.invoke(cli, [*QUICK, "--name", name, "--steps", "64"])
    assert_one_line_error(result, "--name", "one folder name")
    assert not any(Path(".").rglob("profile.toml")) and not Path("../escape").exists()


def test_resume_of_a_spent_run_says_so(quick_run, tmp_path, runner):
    """--resume of a run whose budget is spent is one line saying so; nothing is recorded."""
    import shutil

    run = tmp_path / "runs" / "spent"
    shutil.copytree(quick_run, run)
    before = (run / "command.txt").read_text()
    result = runner.invoke(cli, ["train", "--resume", str(run)])
    assert_one_line_error(result, "spent its budget", "--steps")
    assert (run / "command.txt").read_text() == before


def test_corrupt_checkpoint_names_the_intact_kicks(quick_run, tmp_path, runner):
    """A checkpoint that does not load is called corrupt, with the run's intact kick files
    named (not torch's advice to unpickle)."""
    import shutil

    run = tmp_path / "runs" / "bad"
    shutil.copytree(quick_run, run)
    (run / "checkpoints" / "latest.pt").write_bytes(b"\x80\x04 truncated")
    result = runner.invoke(cli, ["train", "--resume", str(run), "--steps", "100000"])
    assert_one_line_error(result, "corrupt", "kick.kick")
    assert "weights_only" not in result.stderr


def test_uneven_pool_says_how_it_spreads_the_envs(runner):
    """--envs 3 --workers 2 trains, and the view says how the envs are spread."""
    result = runner.invoke(cli, [*QUICK, "--name", "u", "--envs", "3", "--workers", "2",
                                 "--steps", "64"])
    assert result.exit_code == 0, result.output
    assert "3 envs on 2 workers (2 + 1)" in " ".join(result.output.split())
