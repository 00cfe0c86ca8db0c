"""``kicklab render``: a video of a kick, one or more episodes, with overlays."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from kicklab.commands._options import robot_option, seed_option, task_option, trust_option
from kicklab.errors import KicklabError
from kicklab.outputs import CAMERAS, check_frames_dir, check_size, check_writable
from kicklab.robot import get_robot


class SizeType(click.ParamType):
    """``WxH`` -> (width, height), each even and within the renderer's limits."""

    name = "WxH"

    def convert(self, value, param, ctx) -> tuple[int, int]:
        """Parse and check a frame size."""
        if isinstance(value, tuple):
            return value
        parts = str(value).lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            self.fail(f"{value!r} is not WIDTHxHEIGHT, e.g. 640x360", param, ctx)
        try:
            return check_size((int(parts[0]), int(parts[1])))
        except KicklabError as e:
            self.fail(str(e), param, ctx)


def _results_table(rows: list[tuple[int, object]], multidir: bool) -> Table:
    table = Table("episode", "seed", *(("desired deg", "desired m") if multidir else ()),
                  "distance m", "direction deg", "fell", "stable cycles", "reward",
                  title="kick outcome")
    for i, (seed, r) in enumerate(rows, 1):
        desired = (f"{r.desired_direction_deg:+.1f}", f"{r.desired_distance:.2f}")
        table.add_row(str(i), str(seed), *(desired if multidir else ()), f"{r.distance:.2f}",
                      f"{r.direction_deg:+.1f}", "yes" if r.fell else "no",
                      str(r.stable_cycles), f"{r.reward:.3f}")
    return table


def _record(env, kick, seeds: list[int], renderer, sinks, progress: Progress):
    """Run one episode per seed, sending every rendered frame to every sink."""
    from kicklab.episodes import run_episode  # heavy (env, physics); only when rendering
    from kicklab.render import EpisodeRecorder

    bar = progress.add_task("starting", total=len(seeds))
    target = env.desired_target if env.task.name == "multidir" else None

    def sink(frame) -> None:  # reads the loop's current ``i`` and ``rec``
        for s in sinks:
            s.write(frame)
        progress.update(bar, description=f"episode {i}/{len(seeds)} · frame {rec.frames}")

    results = []
    for i, seed in enumerate(seeds, 1):
        rec = EpisodeRecorder(renderer, sink, title=f"episode {i}/{len(seeds)}  seed {seed}",
                              target=target)
        result = run_episode(env, kick, seed, on_cycle=rec.on_cycle)
        rec.finish(result, origin=env.scenario.ball_start)
        results.append((seed, result))
        progress.advance(bar)
    return results


def _task_for(kick, ref: str, task: str | None) -> str:
    """The task to play ``kick`` in: its own unless ``--task`` says; a multi-directional
    kick in the straight task is refused (it would be asked for 20 m, past its range)."""
    from kicklab.kicks import kick_task

    own = kick_task(kick)
    if task is None:
        return own
    if own == "multidir" and task == "straight":
        raise KicklabError(f"kick {ref!r} is multi-directional: the straight task "
                           "would ask it for 20 m at 0 deg, outside what it was trained "
                           "for; render it with --task multidir (the default for it)")
    return task


@click.command("render")
@click.argument("out", type=click.Path(path_type=Path))
@click.option("--kick", "kick_ref", default="keyframe", show_default=True,
              help="Bundled kick name or path to a kick file.")
@robot_option()
@task_option()
@seed_option(0, "Seed of the first episode; episode k uses seed + k - 1.")
@click.option("--episodes", type=click.IntRange(min=1), default=1, show_default=True,
              help="Number of episodes, one after the other in the video.")
@click.option("--size", type=SizeType(), default="640x360", show_default=True,
              help="Frame size in pixels (even numbers).")
@click.option("--camera", type=click.Choice(list(CAMERAS)), default="follow",
              show_default=True, help="Camera placement.")
@click.option("--frames", "frames_dir", type=click.Path(path_type=Path),
              help="Also write every frame as a PNG into this directory.")
@trust_option()
def command(out: Path, kick_ref: str, robot: str, task: str | None, seed: int, episodes: int,
            size: tuple[int, int], camera: str, frames_dir: Path | None, trust: bool) -> None:
    """Render episodes of a kick to OUT (an .mp4 video, 50 frames per second)."""
    check_writable(out, ".mp4")
    if frames_dir is not None:
        check_frames_dir(frames_dir)
    get_robot(robot)
    from kicklab.env import make_env  # heavy imports only once the input is checked
    from kicklab.kicks import load_kick
    from kicklab.render import FPS, FrameWriter, Renderer, VideoWriter

    kick = load_kick(kick_ref, robot, trust=trust)
    task = _task_for(kick, kick_ref, task)
    from kicklab.mirror import kick_leg

    env = make_env(robot, task, with_field=True, leg=kick_leg(kick))  # a left kick: its world
    console = Console()
    try:
        renderer = Renderer(env.world, size=size, camera=camera)
        with VideoWriter(out, FPS) as video, Progress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TimeElapsedColumn(), console=Console(stderr=True), transient=True) as progress:
            sinks = [video] + ([FrameWriter(frames_dir)] if frames_dir is not None else [])
            results = _record(env, kick, list(range(seed, seed + episodes)), renderer, sinks,
                              progress)
    finally:
        env.close()
    console.print(_results_table(results, task == "multidir"))
    console.print(f"wrote {out} ({video.frames} frames, {size[0]}x{size[1]}, {FPS} fps)"
                  + (f" and PNGs in {frames_dir}" if frames_dir is not None else ""))
