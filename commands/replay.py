"""``kicklab replay``: play a SimSpark agent's effector log; compare with a server recording."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console
from rich.table import Table

from kicklab.commands._options import robot_option
from kicklab.errors import KicklabError
from kicklab.outputs import check_writable
from kicklab.robot import get_robot


def _ball(text: str | None) -> tuple[float, ...] | None:
    """``X,Y`` or ``X,Y,Z`` (m) -> a tuple, else a one-line error."""
    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) not in (2, 3):
        raise KicklabError(f"--ball {text!r}: give X,Y or X,Y,Z in m, e.g. -2.795,-0.075")
    return values


def _fmt(pair: tuple, unit: str = "", digits: int = 3) -> tuple[str, str]:
    return tuple(f"{v:.{digits}f}{unit}" if isinstance(v, float) else str(v) for v in pair)


def _outcome_table(c, with_run: bool) -> Table:
    table = Table("measure", "kicklab", *(("SimSpark", "target") if with_run else ()),
                  title="replay")
    if with_run:
        ok = c.passes()
        for name, label, unit in (("joint_rms_deg", "joint RMS", " deg"),
                                  ("torso_height_rms_mm", "torso height RMS", " mm"),
                                  ("torso_lateral_rms_mm", "torso lateral RMS", " mm"),
                                  ("torso_yaw_rms_deg", "torso yaw RMS", " deg")):
            mark = "[green]pass[/]" if ok[name] else "[red]FAIL[/]"
            table.add_row(f"{label} (rows 0..{c.rows_compared - 1})",
                          f"{getattr(c, name):.2f}{unit}", "", f"<= {c.TARGETS[name]:g} {mark}")
    rows = (("fell", tuple("yes" if f else "no" for f in c.fell)),
            ("ball end x, y (m)", tuple(f"{x:.3f}, {y:.3f}" for x, y in c.ball_end)),
            ("ball distance", _fmt(c.ball_distance, " m")),
            ("top ball speed", _fmt(c.top_ball_speed, " m/s", 2)),
            ("bounce apexes (m)", tuple(", ".join(f"{z:.3f}" for z in a) or "-"
                                        for a in c.bounce_apexes)),
            ("rebound speed", _fmt(c.rebound_speed, " m/s", 2)))
    for label, (mine, theirs) in rows:
        table.add_row(label, mine, *((theirs, "") if with_run else ()))
    return table


@click.command("replay")
@click.argument("commands", type=click.Path(path_type=Path))
@click.option("--run", "run_file", type=click.Path(path_type=Path),
              help="SimSpark recording of these commands (<motion>_run.csv): compare with it.")
@robot_option()
@click.option("--ball", "ball_text", metavar="X,Y[,Z]",
              help="Ball placement in m (default: the recording's, else out of the way).")
@click.option("--video", type=click.Path(path_type=Path), help="Also render an .mp4 video.")
@click.option("--plot", type=click.Path(path_type=Path),
              help="Write the traces (and the recording's) as a PNG.")
def command(commands: Path, run_file: Path | None, robot: str, ball_text: str | None,
            video: Path | None, plot: Path | None) -> None:
    """Play COMMANDS (a SimSpark effector log: cycle,he1,...,rle7 in rad/s) under the
    server's protocol; with --run, compare with the server's recording of it."""
    get_robot(robot)
    for out, suffix in ((video, ".mp4"), (plot, ".png")):
        if out is not None:
            check_writable(out, suffix)
    ball = _ball(ball_text)
    from kicklab.replay import BallCommand, compare, replay_log

    sim, real = replay_log(commands, run_file, robot,
                           BallCommand(ball if len(ball) == 3 else (*ball, 0.042))
                           if ball else None, video)
    if plot is not None:
        from kicklab import atomic
        from kicklab.plots import replay_traces

        atomic.write_with(plot, lambda tmp: replay_traces(sim, real, tmp, title=commands.name))
    console = Console()
    console.print(_outcome_table(compare(sim, real if real is not None else sim),
                                 real is not None))
    wrote = [str(p) for p in (video, plot) if p is not None]
    if wrote:
        console.print(f"wrote {' and '.join(wrote)}")
