"""``kicklab train``: PPO on the kick task over the async env pool, into a run folder."""

from __future__ import annotations

import shlex
import time

import click
from rich.console import Console, Group
from rich.live import Live
from rich.spinner import Spinner
from rich.table import Table

from kicklab.commands._options import multi_dir_option, robot_option
from kicklab.errors import KicklabError

#: the profile used when --profile is not given, by (robot, task)
DEFAULT_PROFILES = {("naotoe", "straight"): "straight", ("naotoe", "multidir"): "multidir",
                    ("nao", "straight"): "nao-straight", ("nao", "multidir"): "nao-multidir"}


def _pool_text(profile) -> str:
    """How the pool spreads its envs, e.g. "3 envs on 2 workers (2 + 1)"."""
    from kicklab.pool import split_envs

    sizes = [len(group) for group in split_envs(profile.envs, profile.workers)]
    spread = f" ({' + '.join(map(str, sizes))})" if len(set(sizes)) > 1 else ""
    return f"{profile.envs} envs on {profile.workers} workers{spread}, {profile.acting} acting"


def _view(stats, eta: float, started: float, name: str, pool: str) -> Table:
    table = Table(title=f"kicklab train: {name}", show_header=False, min_width=48)
    table.add_column("measure", style="bold")
    table.add_column("value", justify="right")
    table.add_row("pool", pool)
    if stats is None:
        table.add_row("status", "collecting the first rollout")
    else:
        rows = [("updates", f"{stats.update}"), ("steps", f"{stats.steps:,}"),
                ("episodes", f"{stats.episodes:,}"),
                ("episodes/s", f"{stats.episodes_per_s:.1f}"),
                ("mean reward", f"{stats.mean_reward:.3f}"),
                ("mean kick distance", f"{stats.mean_distance:.2f} m"),
                ("falls per 100", f"{stats.falls_per_100:.1f}"),
                ("invalid per 100 (physics guard)", f"{stats.invalid_per_100:.1f}"),
                ("dropped episodes / worker restarts",
                 f"{stats.dropped_episodes} / {stats.restarts}"),
                ("ETA", _duration(eta))]
        for k, v in rows:
            table.add_row(k, v)
    table.caption = f"running {_duration(time.monotonic() - started)}; Ctrl-C saves and stops"
    return table


def _duration(seconds: float) -> str:
    if seconds == float("inf"):
        return "?"
    s = int(seconds)
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def _resolve(profile, multi_dir, robot, overrides, algo=None):
    """Load the profile (default by robot, task and learner) and apply the flags."""
    from kicklab.profile import load_profile

    task = "multidir" if multi_dir else None
    if profile is None:
        profile = ("genetic" if algo == "cmaes"
                   else DEFAULT_PROFILES[(robot or "naotoe", task or "straight")])
    loaded = load_profile(profile)
    return loaded.with_overrides(robot=robot, task=task, algo=algo, **overrides)


def _command_line() -> str:
    """The command as typed: the options given on the command line, in canonical form."""
    ctx = click.get_current_context()
    parts = [ctx.command_path]
    for param in ctx.command.params:
        if ctx.get_parameter_source(param.name) != click.core.ParameterSource.COMMANDLINE:
            continue
        value, flag = ctx.params[param.name], param.opts[0]
        if param.is_flag and param.secondary_opts and not value:
            flag = param.secondary_opts[0]  # --no-...
        if param.multiple:
            parts += [x for v in value for x in (flag, shlex.quote(str(v)))]
        else:
            parts += [flag] if param.is_flag else [flag, shlex.quote(str(value))]
    return " ".join(parts)


def _open_run(resume, profile, multi_dir, robot, name, runs_dir, overrides, settings, trust,
              algo=None):
    from kicklab.cmaes import GeneticRun
    from kicklab.profile import RESUMABLE
    from kicklab.runs import RunFolder, run_folder

    command = _command_line()
    if resume and algo:
        raise KicklabError("--resume continues a run with its own learner; leave out --algo")
    if resume:
        given = {k: v for k, v in overrides.items() if v is not None}
        if any(k not in RESUMABLE for k in given) or profile or multi_dir or robot or name:
            raise KicklabError("--resume continues a run with its own profile; only --steps, "
                               "--hours, --checkpoint-minutes, --[no-]collect-during-update "
                               "and --set may change")
        locked = [k for k in settings if k not in RESUMABLE]
        if locked:
            raise KicklabError(f"--resume: --set {locked[0]} is fixed by the run; --set may "
                               f"change {', '.join(RESUMABLE)}")
        from kicklab.training import check_budget_left

        run = type(run_folder(resume)).open(resume)
        resumed = run.profile().with_overrides(**settings, **given)
        check_budget_left(run, resumed)
        if given or settings:
            run.update_profile(resumed)
        run.record_command(command)
        return run
    given = {k: v for k, v in overrides.items() if v is not None}  # flags win over --set
    resolved = _resolve(profile, multi_dir, robot, {**settings, **given}, algo)
    name = name or f"{resolved.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    folder = GeneticRun if resolved.algo == "cmaes" else RunFolder
    return folder.create(runs_dir, name, resolved, command, trust=trust)




@click.command()
@click.option("--profile", "profile", metavar="P",
              help="bundled profile name or a .toml path (default: by robot, task and --algo)")
@click.option("--algo", type=click.Choice(["ppo", "cmaes"]), default=None,
              help="the learner: ppo (default) or cmaes, the genetic baseline (a keyframe "
              "kick searched by CMA-ES; default profile 'genetic')")
@multi_dir_option()
@robot_option(None)
@click.option("--envs", type=int, help="envs in the pool")
@click.option("--workers", type=int, help="worker processes (each owns envs/workers envs)")
@click.option("--steps", type=int, help="budget in real transitions")
@click.option("--hours", type=float, help="budget in wall-clock hours (wins over --steps)")
@click.option("--seed", type=int)
@click.option("--name", help="run folder name (default: profile-date-time)")
@click.option("--init", "init", metavar="KICK", help="kick file to start from")
@click.option("--resume", metavar="RUN", help="continue the run in this folder")
@click.option("--backend", type=click.Choice(["process"]), default="process", show_default=True,
              help="where the env workers run")
@click.option("--runs-dir", default="runs", show_default=True, help="parent of run folders")
@click.option("--checkpoint-minutes", type=float, help="minutes between checkpoints")
@click.option("--collect-during-update/--no-collect-during-update", default=None,
              help="collect the next rollout while PPO updates (profile value by default; "
              "may change on --resume)")
@click.option("--set", "settings", metavar="KEY=VALUE", multiple=True,
              help="change any profile value, e.g. --set fall_weight=3 (repeatable; on "
              "--resume the reward and optimiser values)")
@click.option("--trust", is_flag=True, help="allow an --init kick file that needs unpickling "
              "(an SB3 .zip); only for files you trust")
def command(profile, algo, multi_dir, robot, envs, workers, steps, hours, seed, name, init, resume,
            backend, runs_dir, checkpoint_minutes, collect_during_update, settings,
            trust) -> None:
    """Train a kick with PPO, or with --algo cmaes the genetic baseline (CMA-ES over a keyframe
    kick); writes runs/NAME/ (profile, metrics, curve, checkpoints, kick)."""
    if seed is not None and seed < 0:
        raise KicklabError(f"--seed must be >= 0, got {seed}")
    overrides = {"envs": envs, "workers": workers, "steps": steps, "hours": hours, "seed": seed,
                 "init": init, "checkpoint_minutes": checkpoint_minutes,
                 "collect_during_update": collect_during_update}
    from kicklab.profile import parse_settings

    run = _open_run(resume, profile, multi_dir, robot, name, runs_dir, overrides,
                    parse_settings(settings), trust, algo)
    if run.profile().algo == "cmaes":
        _train_genetic(run)
        return
    from kicklab.training import train_run

    console = Console()
    started, name, pool = time.monotonic(), run.path.name, _pool_text(run.profile())
    with Live(Group(Spinner("dots"), _view(None, 0, started, name, pool)), console=console,
              refresh_per_second=2, transient=False) as live:
        def on_update(stats, eta):
            live.update(_view(stats, eta, started, name, pool))

        result = train_run(run, on_update)
    what = "stopped" if result.interrupted else "finished"
    console.line()
    console.print(f"{what}: checkpoint and kick saved; kick file [bold]{run.kick_path}[/]")


def _genetic_view(stats, eta: float, started: float, name: str, profile) -> Table:
    table = Table(title=f"kicklab train --algo cmaes: {name}", show_header=False, min_width=48)
    table.add_column("measure", style="bold")
    table.add_column("value", justify="right")
    table.add_row("search", f"{profile.popsize} candidates x {profile.cma_episodes} starts a "
                  f"generation, {profile.workers} workers")
    if stats is None:
        table.add_row("status", "playing the first generation")
    else:
        rows = [("generations", f"{stats.update}"), ("evaluations", f"{stats.evaluations:,}"),
                ("episodes", f"{stats.episodes:,}"),
                ("episodes/s", f"{stats.episodes_per_s:.1f}"),
                ("centre kick reward", f"{stats.mean_reward:.3f}"),
                ("centre kick distance", f"{stats.mean_distance:.2f} m"),
                ("centre kick falls per 100", f"{stats.falls_per_100:.1f}"),
                ("best candidate so far", f"{stats.best_so_far:.3f}"),
                ("step size (sigma)", f"{stats.sigma:.4f}"),
                ("invalid per 100 (physics guard)", f"{stats.invalid_per_100:.1f}"),
                ("ETA", _duration(eta))]
        for k, v in rows:
            table.add_row(k, v)
    table.caption = (f"running {_duration(time.monotonic() - started)}; Ctrl-C ends the "
                     "generation, saves and stops")
    return table


def _train_genetic(run) -> None:
    from kicklab.cmaes import train_genetic

    console, profile = Console(), run.profile()
    started, name = time.monotonic(), run.path.name
    with Live(Group(Spinner("dots"), _genetic_view(None, 0, started, name, profile)),
              console=console, refresh_per_second=2, transient=False) as live:
        def on_generation(stats, eta):
            live.update(_genetic_view(stats, eta, started, name, profile))

        _, stopped = train_genetic(run, on_generation)
    console.line()
    console.print(f"{'stopped' if stopped else 'finished'}: checkpoint and kick saved; kick "
                  f"file [bold]{run.kick_path}[/]")
