"""``kicklab eval``: play a kick on held-out scenarios (or an aim grid), print its statistics,
write records, summary and figures into a folder."""

from __future__ import annotations

import math
from pathlib import Path

import click
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from kicklab.commands._options import robot_option, seed_option, trust_option, workers_option
from kicklab.errors import KicklabError
from kicklab.ranges import parse_range

HELD_OUT_KICKS, GRID_KICKS = 1000, 5
DEFAULT_DIRECTIONS, DEFAULT_DISTANCES = "-30:30:10", "3:10:1"

#: summary rows: label, Summary field, format (a multidir-only row ends with True)
ROWS = (("distance mean (m)", "distance_mean", ".2f"),
        ("distance median (m)", "distance_median", ".2f"),
        ("distance p10 (m)", "distance_p10", ".2f"),
        ("direction error (deg)", "direction_error_deg", ".1f"),
        ("distance error (m)", "distance_error", ".2f", True),
        ("falls per 100", "falls_per_100", ".1f"),
        ("invalid per 100 (physics guard)", "invalid_per_100", ".1f"),
        ("kicks under 5 m per 100", "under5_per_100", ".1f"),
        ("misses per 100 (ball < 0.5 m)", "misses_per_100", ".1f"),
        ("mean reward", "reward_mean", ".3f"))


class RangeType(click.ParamType):
    """``A:B:STEP`` -> the tuple of its values (``kicklab.ranges.parse_range``)."""

    name = "A:B:STEP"

    def convert(self, value, param, ctx) -> tuple[float, ...]:
        """Parse a range; a bad one is a usage error."""
        if isinstance(value, tuple):
            return value
        try:
            return parse_range(value, "range")
        except KicklabError as e:
            self.fail(str(e), param, ctx)


def _grid(multi_dir_grid: bool, directions, distances, kicks: int | None):
    """The aim grid of the options, or None (the range options need --multi-dir-grid)."""
    from kicklab.evalreport import AimGrid

    if not multi_dir_grid:
        if directions is not None or distances is not None:
            raise KicklabError("--directions and --distances need --multi-dir-grid")
        return None
    return AimGrid(directions or parse_range(DEFAULT_DIRECTIONS),
                   distances or parse_range(DEFAULT_DISTANCES), kicks or GRID_KICKS)


def _play(plan, settings) -> list:
    """Run the plan under a progress bar per kick."""
    from kicklab.evalreport import kick_label, run_plan

    err = Console(stderr=True, emoji=False)
    err.print(f"playing {len(plan.scenarios)} scenarios with "
              f"{' and '.join(kick_label(k) for k in plan.kicks)} on {settings.workers} "
              f"worker{'s' if settings.workers > 1 else ''}")
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                  TextColumn("[dim]Ctrl-C keeps what was played"),
                  console=err, transient=True) as progress:
        bars = [progress.add_task(kick_label(k), total=len(plan.scenarios))
                for k in plan.kicks]
        return run_plan(plan, settings,
                        lambda k, done, _r: progress.update(bars[k], completed=done))


def _cell(summary, name: str, fmt: str) -> str:
    value = getattr(summary, name)
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) \
        else format(value, fmt)


def _summary_table(plan, evaluations) -> Table:
    from kicklab.evalreport import interrupted, kick_label, summary_of

    summaries = [summary_of(e) for e in evaluations]
    multidir = any(k.task == "multidir" for k in plan.kicks)
    seeds = plan.seeds()
    kind = (f"scenarios (aim grid: {len(plan.grid.directions)} directions x "
            f"{len(plan.grid.distances)} distances x {plan.grid.per_cell})" if plan.grid
            else "held-out scenarios")
    table = Table("measure", *(f"{kick_label(k)} ({k.robot}, {k.task})"
                               for k in plan.kicks[:len(summaries)]),
                  title=f"kicklab eval: {seeds['count']} {kind}, seeds "
                        f"{seeds['first']:,}..{seeds['last']:,}")
    table.add_row("episodes played / valid", *(f"{s.kicks} / {s.valid}" for s in summaries))
    for label, name, fmt, *only_multidir in ROWS:
        if not only_multidir or multidir:
            table.add_row(label, *(_cell(s, name, fmt) for s in summaries))
    if interrupted(evaluations, plan):
        table.caption = "[bold yellow]interrupted[/]: the figures are those of the played episodes"
    return table


@click.command("eval")
@click.argument("kick")
@click.option("--kicks", type=click.IntRange(min=1), default=None,
              help=f"Episodes: held-out scenarios (default {HELD_OUT_KICKS}), or per grid "
                   f"cell with --multi-dir-grid (default {GRID_KICKS}).")
@seed_option(0, "Offset of the first seed in the held-out band (seeds 900,000,000 + S on).")
@robot_option(default=None)
@click.option("--multi-dir-grid", is_flag=True,
              help="Scenarios over a grid of desired direction x distance (multi-directional "
                   "kicks): heatmap.png and grid.csv.")
@click.option("--directions", type=RangeType(), default=None,
              help=f"Grid directions in deg, A:B:STEP (default {DEFAULT_DIRECTIONS}).")
@click.option("--distances", type=RangeType(), default=None,
              help=f"Grid distances in m, A:B:STEP (default {DEFAULT_DISTANCES}).")
@click.option("--vs", "vs", metavar="OTHER",
              help="Also play kick OTHER on the same scenarios (on its own robot) and compare.")
@click.option("--joints", multiple=True, metavar="J[,J...]",
              help="Also trace these joints (effector names, e.g. rle7,lle7; repeatable) over "
                   "the first scenario's kick: joints.png.")
@click.option("--out", type=click.Path(path_type=Path), default=None,
              help="Output folder (default eval-KICK, eval-KICK-vs-OTHER with --vs).")
@click.option("--force", is_flag=True, help="Replace the evaluation files of an existing --out.")
@workers_option(2)
@click.option("--noise", type=click.FloatRange(min=0.0), default=0.0, show_default=True,
              help="Gaussian action-noise std added to the kick's actions.")
@trust_option()
def command(kick: str, kicks: int | None, seed: int, robot: str | None, multi_dir_grid: bool,
            directions, distances, vs: str | None, joints: tuple[str, ...], out: Path | None,
            force: bool, workers: int, noise: float, trust: bool) -> None:
    """Play KICK on held-out scenarios and report how far, how straight and how safely it
    kicks; writes records.csv, summary.json and scatter.png (and the grid's figures)."""
    grid = _grid(multi_dir_grid, directions, distances, kicks)
    from kicklab import evalreport as er  # physics imports only once the options parse
    from kicklab.evaluation import EngineSettings
    from kicklab.traces import parse_joints

    infos = er.load_kicks(kick, robot, vs, trust)
    joint_names = parse_joints(joints, infos[0].robot) if joints else ()
    plan = er.make_plan(infos, kicks or HELD_OUT_KICKS, seed, grid)
    folder = er.check_out_dir(out or er.default_out_dir(infos), force)
    console = Console(emoji=False)
    if er.robots_differ(plan):
        console.print(f"note: {infos[0].ref} plays on {infos[0].robot}, {infos[1].ref} on "
                      f"{infos[1].robot}: the same scenarios, each kick on its own robot")
    settings = EngineSettings(workers=workers, noise=noise)
    evaluations = _play(plan, settings)
    traces = (er.trace_plan(plan, joint_names, settings)
              if joint_names and not er.interrupted(evaluations, plan) else [])
    outputs = er.write_outputs(folder, plan, evaluations, settings, traces)
    console.print(_summary_table(plan, evaluations))
    console.print(f"wrote {', '.join(p.name for p in outputs.files)} in {folder}")
