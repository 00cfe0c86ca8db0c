"""``kicklab calibrate``: fit the command a multi-directional kick should be given."""

from __future__ import annotations

import time
from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from kicklab.commands._cmdline import command_line
from kicklab.commands._options import Numbers, trust_option, workers_option
from kicklab.errors import KicklabError

DIRECTIONS = "-30,-20,-10,0,10,20,30"
DISTANCES = "3,3.5,4,4.5,5,5.5,6,7,8,9,10"
FEATURES = "ball,up,ball_angle"


def _progress() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), console=Console(stderr=True), transient=True)


def _samples(info, samples_file, seeds, commands, features, workers):
    """Samples from the file, or played under a progress bar."""
    from kicklab import calibrate as cal
    from kicklab.kicks.calibrated import CommandSamples

    if samples_file is not None:
        samples = CommandSamples.load(samples_file)
        cal.check_samples(samples, info.robot, features)
        return samples
    with _progress() as progress:
        bar = progress.add_task("sample kicks", total=len(seeds) * len(commands))
        return cal.collect_samples(info, seeds, commands, features, workers,
                                   lambda done, _r: progress.update(bar, completed=done))


def _check_table(checks, n: int) -> Table:
    table = Table("kick", "reward", "falls", "distance", "direction slope", "distance slope",
                  "direction error", title=f"{n} monitoring seeds, -30..30 deg, 3..10 m")
    for c in checks:
        s, a = c.summary, c.aim
        table.add_row(c.ref, f"{s.reward_mean:.2f}", f"{s.falls_per_100:.1f}%",
                      f"{s.distance_mean:.2f} m", f"{a.direction_slope:.3f}",
                      f"{a.distance_slope:.3f}", f"{a.direction_error_deg:.1f} deg")
    return table


def _check(infos, n: int, workers: int):
    from kicklab.calibrate import check

    with _progress() as progress:
        bar = progress.add_task("check", total=n * len(infos))
        return check(infos, n, workers, lambda done, _r: progress.update(bar, completed=done))


@click.command("calibrate")
@click.argument("kick")
@click.option("--out", type=click.Path(path_type=Path), required=True,
              help="The calibrated kick file to write (.kick).")
@click.option("--force", is_flag=True, help="Replace an existing --out file.")
@click.option("--seeds", type=click.IntRange(min=1), default=300, show_default=True,
              help="Start states to sample every command on.")
@click.option("--first-seed", type=click.IntRange(min=0), default=None,
              help="First seed of the start states (default 600,000,000: the fitting band).")
@click.option("--directions", type=Numbers(), default=DIRECTIONS, show_default=True,
              help="Commanded directions of the grid, deg.")
@click.option("--distances", type=Numbers(), default=DISTANCES, show_default=True,
              help="Commanded distances of the grid, m.")
@click.option("--features", default=FEATURES, show_default=True,
              help="Observation fields the model reads (kicklab.layout), comma-separated.")
@click.option("--ridge", type=click.FloatRange(min=0.0), default=1.0, show_default=True,
              help="Ridge penalty of the fit.")
@click.option("--check", "check_n", type=click.IntRange(min=0), default=0, show_default=True,
              help="Score KICK and --out side by side on this many monitoring seeds.")
@click.option("--save-samples", type=click.Path(path_type=Path), metavar="NPZ",
              help="Also write the sample kicks here.")
@click.option("--samples", "samples_file", type=click.Path(path_type=Path), metavar="NPZ",
              help="Fit from these samples instead of playing (seed and grid options ignored).")
@workers_option(2)
@trust_option()
def command(kick: str, out: Path, force: bool, seeds: int, first_seed: int | None,
            directions, distances, features: str, ridge: float, check_n: int,
            save_samples: Path | None, samples_file: Path | None, workers: int,
            trust: bool) -> None:
    """Play KICK (a multi-directional kick) with every command of a grid on many start
    states, fit a command model and write --out: KICK with the model, which then picks the
    command for each kick."""
    from kicklab import calibrate as cal
    from kicklab.kicks.calibrated import write_calibrated

    if out.exists() and not force:
        raise KicklabError(f"{out} exists; pass --force to replace it")
    names = [f for f in features.split(",") if f]
    info = cal.check_source(kick, trust)
    first = cal.FIT_SEED if first_seed is None else first_seed
    seed_list = list(range(first, first + seeds))
    commands = cal.commands_of(directions, distances)
    t0 = time.time()
    samples = _samples(info, samples_file, seed_list, commands, names, workers)
    if save_samples is not None:
        samples.save(save_samples)
    model = samples.fit(ridge)
    grid = len(model.commands)
    meta = {"from": kick, "seeds": len(samples.fell) // grid,
            "first_seed": None if samples_file else first,
            "samples_file": None if samples_file is None else str(samples_file),
            "samples": len(samples.fell), "ridge": ridge, "made_by": command_line()}
    write_calibrated(kick, out, model, meta, names)
    console = Console()
    console.print(f"{len(samples.fell)} sample kicks ({len(samples.fell) // grid} seeds x "
                  f"{grid} commands) in {time.time() - t0:.0f} s; "
                  f"{100 * samples.fell.mean():.1f}% fell; wrote {out}")
    if check_n:
        from dataclasses import replace

        checks = _check([info, replace(info, ref=str(out))], check_n, workers)
        console.print(_check_table(checks, check_n))
