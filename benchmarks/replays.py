"""kicklab against the real rcssserver3d: every recorded motion replayed and compared.

    python benchmarks/replays.py [--folder ../shared/specs/simspark-replays] [--substeps 1]
                                 [--motions M1 M7a ...] [--markdown]

For each ``<motion>_commands.csv`` with its ``<motion>_run.csv`` in the folder:
``kicklab.replay`` plays the commands under SimSpark's protocol and compares.  Trace errors
are before the recording's first ball touch (targets: joint RMS <= 1 deg, torso height
<= 2 mm, lateral <= 5 mm, yaw <= 2 deg, the same fall / no fall); the outcome columns are
kicklab / SimSpark: ball distance (m), top ball speed (m/s), first bounce apex (m),
rebound speed (m/s).  The last line counts the targets met and the replay speed.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

from kicklab.replay import compare, replay_log
from kicklab.world import PhysicsSettings

DEFAULT_FOLDER = Path(__file__).resolve().parents[2] / "shared" / "specs" / "simspark-replays"


def motions(folder: Path, only: list[str] | None) -> list[str]:
    """Motion names with both files in ``folder`` (all, or those of ``only``), sorted."""
    names = sorted(p.name.removesuffix("_commands.csv") for p in folder.glob("*_commands.csv")
                   if (folder / p.name.replace("_commands", "_run")).exists())
    return [n for n in names if only is None or n in only]


def _pair(a: float, b: float, digits: int = 2) -> str:
    return f"{a:.{digits}f} / {b:.{digits}f}"


def row(folder: Path, motion: str, physics: PhysicsSettings) -> tuple[list[str], int, int]:
    """The table cells of one motion, the targets it meets and how many it has."""
    sim, real = replay_log(folder / f"{motion}_commands.csv", folder / f"{motion}_run.csv",
                           physics=physics)
    c = compare(sim, real)
    ok = c.passes()
    apex = [a[0] if a else 0.0 for a in c.bounce_apexes]
    mark = {True: "", False: " ✗"}
    cells = [motion, str(c.rows_compared),
             f"{c.joint_rms_deg:.2f}{mark[ok['joint_rms_deg']]}",
             f"{c.torso_height_rms_mm:.1f}{mark[ok['torso_height_rms_mm']]}",
             f"{c.torso_lateral_rms_mm:.1f}{mark[ok['torso_lateral_rms_mm']]}",
             f"{c.torso_yaw_rms_deg:.2f}{mark[ok['torso_yaw_rms_deg']]}",
             f"{'yes' if c.fell[0] else 'no'} / {'yes' if c.fell[1] else 'no'}{mark[ok['fell']]}",
             _pair(*c.ball_distance, 3), _pair(*c.top_ball_speed), _pair(*apex, 3),
             _pair(*c.rebound_speed)]
    return cells, sum(ok.values()), len(ok)


HEADER = ["motion", "rows", "joint RMS deg", "torso z RMS mm", "lateral RMS mm", "yaw RMS deg",
          "fell k / S", "ball distance m", "top ball speed m/s", "first apex m", "rebound m/s"]


def main() -> None:
    """Replay every motion, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--folder", type=Path, default=DEFAULT_FOLDER)
    ap.add_argument("--substeps", type=int, default=None)
    ap.add_argument("--motions", nargs="*", default=None)
    args = ap.parse_args()
    physics = PhysicsSettings()
    if args.substeps:
        physics = replace(physics, substeps=args.substeps)
    names = motions(args.folder, args.motions)
    print("| " + " | ".join(HEADER) + " |")
    print("|" + "---|" * len(HEADER))
    met = total = 0
    t0 = time.perf_counter()
    for name in names:
        cells, good, count = row(args.folder, name, physics)
        met, total = met + good, total + count
        print("| " + " | ".join(cells) + " |", flush=True)
    seconds = time.perf_counter() - t0
    print(f"\n{len(names)} motions, trace targets met {met} of {total} (✗ = missed); "
          f"substeps {physics.substeps}; {len(names) * 551 / seconds:.0f} replayed cycles/s")


if __name__ == "__main__":
    main()
