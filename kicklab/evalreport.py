"""``kicklab eval``'s library: which scenarios a kick plays, the evaluation of one kick (or two
on the same scenarios), the per-cell means of an aim grid and the output folder.

An ``EvalPlan`` names the kicks and the scenarios: ``count`` held-out scenarios from
``HELD_OUT_SEED + seed``, or a grid of desired direction x distance (``AimGrid``, for
multi-directional kicks).  ``run_plan`` plays every kick of the plan over the same scenarios
with ``kicklab.evaluation.evaluate``; ``write_outputs`` writes the records, the summary and
the plots into the output folder.  Nothing here prints: progress goes through callbacks.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from kicklab import atomic
from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import (
    HELD_OUT_SEED,
    EngineSettings,
    Evaluation,
    KickInfo,
    Scenario,
    aim_grid,
    evaluate,
    held_out,
    kick_info,
)
from kicklab.kickstats import Summary, summarise, write_records

#: every file ``write_outputs`` may write (``--force`` removes the ones a run does not rewrite)
OUTPUT_FILES = ("records.csv", "records-vs.csv", "summary.json", "scatter.png", "grid.csv",
                "heatmap.png", "difference.png", "joints.png")


# --- input ---------------------------------------------------------------------------------
def default_out_dir(kicks: list[KickInfo]) -> Path:
    """``eval-<kick>`` (``eval-<kick>-vs-<other>`` for two kicks) in the working directory."""
    return Path("-vs-".join(["eval-" + kick_label(kicks[0])] + [kick_label(k)
                                                                  for k in kicks[1:]]))


def kick_label(info: KickInfo) -> str:
    """A short name of a kick: a bundled name as given, a file by its stem."""
    from kicklab.kicks import bundled_kicks

    return info.ref if info.ref in bundled_kicks() else Path(info.ref).stem


def check_out_dir(path: str | os.PathLike, force: bool) -> Path:
    """``path`` if the outputs may go there: absent, or a folder and ``force``."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise KicklabError(f"output folder {str(path)!r} is a file")
    if path.exists() and not force:
        raise KicklabError(f"output folder {str(path)!r} exists; use --force to replace "
                           "its evaluation files")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise KicklabError(f"folder {str(parent)!r} of output {str(path)!r} does not exist")
    if not os.access(parent if not path.exists() else path, os.W_OK):
        raise KicklabError(f"cannot write into {str(path)!r}: permission denied")
    return path


def load_kicks(ref: str, robot: str | None, vs: str | None, trust: bool) -> list[KickInfo]:
    """The kick (checked against ``robot`` if given) and the ``vs`` kick (on its own robot)."""
    kicks = [kick_info(ref, robot, trust)]
    if vs is not None:
        kicks.append(kick_info(vs, None, trust))
    return kicks


# --- the plan --------------------------------------------------------------------------------
@dataclass(frozen=True)
class AimGrid:
    """Desired direction (deg) x distance (m), ``per_cell`` episodes each."""

    directions: tuple[float, ...]
    distances: tuple[float, ...]
    per_cell: int

    def cells(self) -> list[tuple[float, float]]:
        """Every (direction, distance), in the order the scenarios visit them."""
        return [(a, b) for a in self.directions for b in self.distances]


@dataclass(frozen=True)
class EvalPlan:
    """The kicks to play and the scenarios every one of them plays."""

    kicks: list[KickInfo]
    scenarios: list[Scenario]
    grid: AimGrid | None = None

    @property
    def first_seed(self) -> int:
        """The seed of the first scenario."""
        return self.scenarios[0].seed

    def seeds(self) -> dict[str, int]:
        """The scenarios' consecutive seeds: first, last and count."""
        return {"first": self.first_seed, "last": self.scenarios[-1].seed,
                "count": len(self.scenarios)}


def make_plan(kicks: list[KickInfo], count: int, seed: int = 0,
              grid: AimGrid | None = None) -> EvalPlan:
    """``count`` held-out scenarios from ``HELD_OUT_SEED + seed``, or the aim ``grid``'s
    (multi-directional kicks only)."""
    if count < 1 or (grid is not None and grid.per_cell < 1):
        raise KicklabError("the number of kicks must be at least 1")
    first = HELD_OUT_SEED + seed
    if grid is None:
        return EvalPlan(kicks, held_out(count, first))
    straight = [k.ref for k in kicks if k.task != "multidir"]
    if straight:
        raise KicklabError(f"--multi-dir-grid needs multi-directional kicks; {straight[0]!r} "
                           "is a straight kick")
    return EvalPlan(kicks, aim_grid(grid.directions, grid.distances, grid.per_cell, first),
                    grid)


def robots_differ(plan: EvalPlan) -> bool:
    """True when the plan compares kicks of different robots (each plays on its own)."""
    return len({k.robot for k in plan.kicks}) > 1


# --- playing ---------------------------------------------------------------------------------
def run_plan(plan: EvalPlan, settings: EngineSettings | None = None,
             on_result: Callable[[int, int, EpisodeResult], None] | None = None
             ) -> list[Evaluation]:
    """Play every kick of ``plan`` over its scenarios; ``on_result(kick, done, result)``.

    Ctrl-C ends the kick being played (its ``Evaluation`` is ``interrupted``) and the kicks
    after it are not played."""
    out: list[Evaluation] = []
    for k, info in enumerate(plan.kicks):
        callback = None if on_result is None else (lambda d, r, k=k: on_result(k, d, r))
        out.append(evaluate(info, plan.scenarios, settings, on_result=callback))
        if out[-1].interrupted:
            break
    return out


def interrupted(evaluations: list[Evaluation], plan: EvalPlan) -> bool:
    """True when a kick of the plan was stopped early or not played."""
    return len(evaluations) < len(plan.kicks) or any(e.interrupted for e in evaluations)


def summary_of(evaluation: Evaluation) -> Summary:
    """The kick statistics of an evaluation's played episodes."""
    return summarise(evaluation.played(), evaluation.kick.task == "multidir")


# --- aim grids -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cell:
    """The statistics of one (desired direction, distance) cell of an aim grid."""

    direction_deg: float
    distance: float
    summary: Summary


def grid_cells(evaluation: Evaluation, grid: AimGrid) -> list[Cell]:
    """Per grid cell, the summary of its played episodes (in ``grid.cells()`` order)."""
    by_cell: dict[tuple[float, float], list[EpisodeResult]] = {c: [] for c in grid.cells()}
    for scenario, result in zip(evaluation.scenarios, evaluation.results):
        if result is not None:
            by_cell[(scenario.direction_deg, scenario.distance)].append(result)
    return [Cell(a, b, summarise(rs, multidir=True)) for (a, b), rs in by_cell.items()]


def reward_matrix(cells: list[Cell], grid: AimGrid) -> list[list[float]]:
    """Mean reward per cell as rows of distance x columns of direction (nan: no episode)."""
    at = {(c.direction_deg, c.distance): c.summary.reward_mean for c in cells}
    return [[at[(a, b)] for a in grid.directions] for b in grid.distances]


GRID_FIELDS = ("kick", "desired_direction_deg", "desired_distance", "episodes", "valid",
               "reward_mean", "distance_mean", "distance_error", "direction_error_deg",
               "falls_per_100")


def grid_rows(label: str, cells: list[Cell]) -> list[dict]:
    """The CSV rows of one kick's grid cells."""
    return [{"kick": label, "desired_direction_deg": c.direction_deg,
             "desired_distance": c.distance, "episodes": c.summary.kicks,
             "valid": c.summary.valid, **{k: _number(getattr(c.summary, k))
                                          for k in GRID_FIELDS[5:]}} for c in cells]


def _number(v: float) -> float | str:
    return "" if isinstance(v, float) and math.isnan(v) else v


def write_grid_csv(path: str | Path, rows: list[dict]) -> None:
    """Write the grid cells' means (one row per kick and cell) atomically."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=GRID_FIELDS)
    writer.writeheader()
    writer.writerows(rows)
    atomic.write_text(path, buf.getvalue())


# --- the output folder -----------------------------------------------------------------------
@dataclass
class Outputs:
    """What ``write_outputs`` wrote."""

    folder: Path
    files: list[Path] = field(default_factory=list)


def prepare_out_dir(path: Path) -> None:
    """Create the output folder; remove the evaluation files an earlier run left there."""
    path.mkdir(parents=True, exist_ok=True)
    for name in OUTPUT_FILES:
        (path / name).unlink(missing_ok=True)


def summary_document(plan: EvalPlan, evaluations: list[Evaluation],
                     settings: EngineSettings) -> dict:
    """The content of ``summary.json``: the kick, its robot and task, the seeds, the summary
    and whether the run was interrupted (a ``vs`` entry for a second kick)."""
    def entry(info: KickInfo, ev: Evaluation | None) -> dict:
        summary = summary_of(ev) if ev is not None else summarise([], info.task == "multidir")
        return {"kick": info.ref, "robot": info.robot, "task": info.task,
                "played": summary.kicks, "summary": summary.as_dict()}

    padded = list(evaluations) + [None] * (len(plan.kicks) - len(evaluations))
    doc = entry(plan.kicks[0], padded[0])
    doc.update({"seeds": plan.seeds(), "scenarios": "aim-grid" if plan.grid else "held-out",
                "grid": None if plan.grid is None else {
                    "directions_deg": list(plan.grid.directions),
                    "distances": list(plan.grid.distances), "per_cell": plan.grid.per_cell},
                "noise": settings.noise, "interrupted": interrupted(evaluations, plan),
                "vs": entry(plan.kicks[1], padded[1]) if len(plan.kicks) > 1 else None})
    return doc


def write_outputs(folder: Path, plan: EvalPlan, evaluations: list[Evaluation],
                  settings: EngineSettings, trace=None) -> Outputs:
    """Write records, summary, scatter and (aim grids) grid CSV, heatmap and difference map;
    ``trace`` (``kicklab.traces.JointTrace`` list) adds ``joints.png``."""
    from kicklab import evalplots

    prepare_out_dir(folder)
    out = Outputs(folder)
    for name, ev in zip(("records.csv", "records-vs.csv"), evaluations):
        write_records(folder / name, ev.played())
        out.files.append(folder / name)
    doc = summary_document(plan, evaluations, settings)
    atomic.write_text(folder / "summary.json", json.dumps(doc, indent=2) + "\n")
    out.files.append(folder / "summary.json")
    labels = [kick_label(e.kick) for e in evaluations]
    _write_png(out, "scatter.png", lambda p: evalplots.scatter(
        [(lab, e.valid()) for lab, e in zip(labels, evaluations)], p,
        title=_title(labels, plan), band=plan.kicks[0].task == "multidir"))
    if plan.grid is not None and evaluations:
        _write_grid(out, plan, evaluations, labels)
    if trace:
        _write_png(out, "joints.png", lambda p: evalplots.joint_traces(trace, p))
    return out


def _title(labels: list[str], plan: EvalPlan) -> str:
    kind = "aim grid" if plan.grid else "held-out"
    return f"{' vs '.join(labels)}: {len(plan.scenarios)} {kind} scenarios"


def _write_png(out: Outputs, name: str, plot: Callable[[Path], None]) -> None:
    atomic.write_with(out.folder / name, plot)
    out.files.append(out.folder / name)


def _write_grid(out: Outputs, plan: EvalPlan, evaluations: list[Evaluation],
                labels: list[str]) -> None:
    from kicklab import evalplots

    grid = plan.grid
    cells = [grid_cells(e, grid) for e in evaluations]
    write_grid_csv(out.folder / "grid.csv",
                   [row for lab, c in zip(labels, cells) for row in grid_rows(lab, c)])
    out.files.append(out.folder / "grid.csv")
    matrices = [reward_matrix(c, grid) for c in cells]
    per_cell = f" ({grid.per_cell} episode{'s' if grid.per_cell > 1 else ''} per cell)"
    _write_png(out, "heatmap.png", lambda p: evalplots.reward_heatmaps(
        list(zip(labels, matrices)), grid.directions, grid.distances, p, per_cell))
    if len(matrices) == 2:
        diff = [[a - b for a, b in zip(ra, rb)] for ra, rb in zip(*matrices)]
        _write_png(out, "difference.png", lambda p: evalplots.difference_heatmap(
            diff, grid.directions, grid.distances, p, title=f"{labels[0]} − {labels[1]}",
            subtitle=per_cell))


# --- joint traces ----------------------------------------------------------------------------
def trace_plan(plan: EvalPlan, joints: tuple[str, ...],
               settings: EngineSettings | None = None) -> list:
    """``kicklab.traces.JointTrace`` for every kick (a second kick: those of ``joints`` its
    robot has; none, no trace) of the plan's first scenario, or with a grid of the first
    scenario of each desired direction (the paper's Fig. 12: straight, left, right)."""
    from kicklab.traces import effectors, trace_joints

    picks = [(plan.scenarios[0], "")]
    if plan.grid is not None:
        first: dict[float, Scenario] = {}
        for s in plan.scenarios:
            first.setdefault(s.direction_deg, s)
        picks = [(s, f", desired {s.direction_deg:+g} deg, {s.distance:g} m")
                 for s in first.values()]
    out = []
    for info in plan.kicks:
        have = tuple(j for j in joints if j in effectors(info.robot))
        for scenario, tag in picks if have else []:
            out.append(trace_joints(info, scenario, have, settings, kick_label(info) + tag))
    return out
