"""Tune the hand-designed keyframe kick's few angles with CMA-ES.

The motion is designed by hand -- shift the weight onto the left foot, wind the right leg
up, swing it through the ball, recover to the stand pose -- and only its angles and phase
lengths are searched, starting from the hand-made values in ``PARAMS``.  Each candidate plays
seeded episodes 0..N-1 of the straight task at every listed physics substep count, so the
kick found must work whatever the step size.  The score rewards ball distance (30% of it
after a fall), standing through the 88 cycles, and kicks of >= 2.2 m that stay up, and
subtracts the spread of the mean distance between substep counts (objective "distance": the
ball's forward distance alone, falls allowed -- how far this kick shape can get the ball at
all).  The best candidate is a keyframe TOML file (``to_toml``).
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, Scenario
from kicklab.kicks.carried import world_of
from kicklab.robot import WORLD_VERSION
from kicklab.tuning.search import (
    Candidate,
    Report,
    candidate_folder,
    check_counts,
    cma_search,
    play_groups,
    quiet,
    write_candidate,
)
from kicklab.world import PhysicsSettings

#: name: (low, high, hand-made start) -- degrees, or cycles for the *_cycles entries
PARAMS = {
    "shift": (2.0, 10.0, 6.0), "lift_knee": (0.0, 30.0, 10.0),
    "lean": (-20.0, 15.0, 2.0), "support_ankle": (-10.0, 10.0, 0.0),
    "wind_hip": (-20.0, 20.0, 15.0), "wind_knee": (-120.0, -60.0, -71.0),
    "wind_ankle": (0.0, 60.0, 40.0), "wind_toe": (0.0, 40.0, 0.0),
    "swing_hip": (30.0, 95.0, 70.0), "swing_knee": (-50.0, 0.0, -14.0),
    "swing_ankle": (-44.0, 30.0, -5.0), "swing_toe": (0.0, 40.0, 0.0),
    "shift_cycles": (2.0, 5.0, 3.0), "wind_cycles": (2.0, 6.0, 4.0),
    "swing_cycles": (3.0, 8.0, 5.0),
}
#: with --reach: the support toe bends (heel up) and the support hip leans on in the swing
REACH_PARAMS = {"support_toe": (0.0, 40.0, 3.0), "swing_lean": (-20.0, 20.0, 0.0)}
#: with --adapt: deg per cm of the ball's distance ahead of the torso beyond ADAPT_REF, at the
#: trigger, added to the swing hip and knee, the support hip (lean) and ankle of the wind-up
ADAPT_PARAMS = {"swing_hip_reach": (-6.0, 6.0, 0.0), "swing_knee_reach": (-6.0, 6.0, 0.0),
                "lean_reach": (-6.0, 6.0, 0.0), "support_ankle_reach": (-6.0, 6.0, 0.0)}
ADAPT_REF = 0.21  #: m: the middle of the paper's start rectangle behind the ball
STAND = {"hip": 24.1, "knee": -53.1, "ankle": 29.0}
TOP = 6.1395


def _j(**joints) -> str:
    """TOML lines of joints given as (angle, speed) or (angle, speed, reach)."""
    return "".join(f"joints.{k} = {{ angle = {v[0]:.1f}, speed = {v[1]:.4f}"
                   + (f", reach = {v[2]:.2f}" if len(v) > 2 and v[2] else "") + " }\n"
                   for k, v in joints.items())


def decode(x: np.ndarray, params: dict = PARAMS) -> dict[str, float]:
    """Candidate parameters from a point of the unit cube."""
    out = {}
    for (name, (lo, hi, _)), v in zip(params.items(), x):
        value = lo + float(np.clip(v, 0.0, 1.0)) * (hi - lo)
        out[name] = int(round(value)) if name.endswith("cycles") else value
    # the three moving phases leave at least one cycle of the 18 for the recovery
    if "swing_cycles" in out:
        out["swing_cycles"] = min(out["swing_cycles"],
                                  17 - out["shift_cycles"] - out["wind_cycles"])
    return out


def _robot_joints(robot: str, text: str) -> str:
    """``text`` without the toe joints' lines when the robot has no toes (NAO)."""
    if robot == "naotoe":
        return text
    return "".join(line for line in text.splitlines(keepends=True) if "le7 " not in line)


def to_toml(c: dict[str, float], made_by: str = "", robot: str = "naotoe",
            name: str | None = None) -> str:
    """The keyframe file of a candidate (the toe entries are dropped for NAO)."""
    default, model = ("keyframe", "NAOToe") if robot == "naotoe" else (f"keyframe-{robot}", "NAO")
    return _robot_joints(robot, _keyframe_text(c, made_by, name or default, robot, model))


def _keyframe_text(c: dict[str, float], made_by: str, name: str, robot: str, model: str) -> str:
    sh = c["shift"]
    recover = max(1, 18 - c["shift_cycles"] - c["wind_cycles"] - c["swing_cycles"])
    return (
        f"# Hand-designed open-loop right-leg kick for {model}, played in the 18 learning\n"
        "# cycles after the trigger. Angles in degrees (SimSpark signs), speeds in rad/s.\n"
        + ("# reach: deg per cm the ball lies ahead of the torso beyond reach_ref, read at\n"
           "# the first learning cycle (the motion is open loop from then on).\n"
           if _adaptive(c) else "")
        + f'name = "{name}"\nrobot = "{robot}"\nworld = {WORLD_VERSION}\n'
        'description = "Shift the weight left, wind up, swing through the ball, recover.'
        + (" The lean and the swing follow the ball's distance at the trigger." if _adaptive(c)
           else "") + '"\n'
        f'made_by = "{made_by}"\n'
        + (f"reach_ref = {ADAPT_REF}  # m ahead of the torso at which the angles apply as "
           "written\n" if _adaptive(c) else "") + "\n"
        f"[[phase]]  # shift the weight onto the left foot, unload the right\n"
        f"cycles = {c['shift_cycles']}\n"
        + _j(lle2=(-sh, 3.0), rle2=(-sh, 3.0), lle6=(sh, 3.0), rle6=(sh, 3.0),
             rle4=(STAND["knee"] - c["lift_knee"], TOP))
        + f"\n[[phase]]  # wind up the right leg, lean over the support foot\n"
        f"cycles = {c['wind_cycles']}\n"
        + _j(lle3=(STAND["hip"] + c["lean"], 3.0, c.get("lean_reach", 0.0)),
             lle5=(STAND["ankle"] + c["support_ankle"], 3.0, c.get("support_ankle_reach", 0.0)),
             rle3=(c["wind_hip"], TOP), rle4=(c["wind_knee"], TOP), rle5=(c["wind_ankle"], TOP),
             rle7=(c["wind_toe"], TOP), **_reach_wind(c))
        + f"\n[[phase]]  # swing through the ball\ncycles = {c['swing_cycles']}\n"
        + _j(rle3=(c["swing_hip"], TOP, c.get("swing_hip_reach", 0.0)),
             rle4=(c["swing_knee"], TOP, c.get("swing_knee_reach", 0.0)),
             rle5=(c["swing_ankle"], TOP), rle7=(c["swing_toe"], TOP), **_reach_swing(c))
        + f"\n[[phase]]  # back to the stand pose\ncycles = {recover}\n"
        + _j(lle2=(0.0, 3.0), rle2=(0.0, 3.0), lle6=(0.0, 3.0), rle6=(0.0, 3.0),
             lle3=(STAND["hip"], 3.0), lle5=(STAND["ankle"], 3.0), rle3=(STAND["hip"], 4.0),
             rle4=(STAND["knee"], 4.0), rle5=(STAND["ankle"], 4.0), rle7=(0.0, 4.0),
             **({"lle7": (0.0, 3.0)} if "support_toe" in c else {})))


def _adaptive(c: dict[str, float]) -> bool:
    """Whether a candidate has --adapt gains (its file then needs ``reach_ref``)."""
    return any(c.get(k) for k in ADAPT_PARAMS)


def _reach_wind(c: dict[str, float]) -> dict[str, tuple[float, float]]:
    """The --reach entries of the wind-up phase: the support toe bends."""
    return {"lle7": (c["support_toe"], 3.0)} if "support_toe" in c else {}


def _reach_swing(c: dict[str, float]) -> dict[str, tuple[float, float]]:
    """The --reach entries of the swing phase: the support hip leans on."""
    if "swing_lean" not in c:
        return {}
    return {"lle3": (STAND["hip"] + c["lean"] + c["swing_lean"], 3.0)}


def from_toml(path: str | Path) -> dict[str, float]:
    """The parameters of a keyframe file written by ``to_toml``."""
    whole = tomllib.loads(Path(path).read_text())
    raw = whole["phase"]
    j = [{k: v["angle"] for k, v in p["joints"].items()} for p in raw]
    # the shift is the right hip roll's lean: -lle2 (world 2) or +lle2 (world 1, whose left
    # roll axes were reflected)
    shift_sign = -1.0 if world_of(whole) >= 2 else 1.0
    gain = [{k: v["reach"] for k, v in p["joints"].items() if "reach" in v} for p in raw]
    adapt = {"swing_hip_reach": gain[2].get("rle3"), "swing_knee_reach": gain[2].get("rle4"),
             "lean_reach": gain[1].get("lle3"), "support_ankle_reach": gain[1].get("lle5")}
    return {"shift": shift_sign * j[0]["lle2"], "lift_knee": STAND["knee"] - j[0]["rle4"],
            "lean": j[1]["lle3"] - STAND["hip"], "support_ankle": j[1]["lle5"] - STAND["ankle"],
            "wind_hip": j[1]["rle3"], "wind_knee": j[1]["rle4"], "wind_ankle": j[1]["rle5"],
            "wind_toe": j[1].get("rle7", 0.0), "swing_hip": j[2]["rle3"],
            "swing_knee": j[2]["rle4"], "swing_ankle": j[2]["rle5"],
            "swing_toe": j[2].get("rle7", 0.0),
            "shift_cycles": raw[0]["cycles"], "wind_cycles": raw[1]["cycles"],
            "swing_cycles": raw[2]["cycles"],
            **({"support_toe": j[1]["lle7"]} if "lle7" in j[1] else {}),
            **({"swing_lean": j[2]["lle3"] - j[1]["lle3"]} if "lle3" in j[2] else {}),
            **{k: v for k, v in adapt.items() if v is not None}}


OBJECTIVES = ("kick", "distance")


def start_values(path: str | Path) -> dict[str, float]:
    """``from_toml`` of a ``--start`` file; a file it cannot read is a KicklabError."""
    try:
        return from_toml(path)
    except OSError as e:
        raise KicklabError(f"--start {path}: cannot read it ({e.strerror})") from None
    except (KeyError, IndexError, TypeError, ValueError, tomllib.TOMLDecodeError):
        raise KicklabError(f"--start {path}: not a keyframe file of this search's shape "
                           "(four phases: shift, wind up, swing, recover)") from None


@dataclass(frozen=True)
class KeyframeSearch:
    """What the keyframe search does (the ``kicklab tune keyframe`` options)."""

    robot: str = "naotoe"
    evals: int = 240
    episodes: int = 8
    substeps: tuple[int, ...] = (1, 2)
    seed: int = 7
    sigma: float = 0.15
    start: str | None = None  #: a keyframe file written by ``to_toml`` to start from
    reach: bool = False  #: also search REACH_PARAMS
    adapt: bool = False  #: also search ADAPT_PARAMS
    only_adapt: bool = False  #: search only ADAPT_PARAMS; the rest stays ``start``'s
    objective: str = "kick"
    good_bonus: float = 2.0
    workers: int = 2


@dataclass(frozen=True)
class Score:
    """A candidate's score, mean distance per substep count, falls and good kicks."""

    value: float
    means: tuple[float, ...]
    falls: int
    good: int

    def detail(self) -> str:
        """The figures as one line."""
        return (f"means {' '.join(f'{m:.2f}' for m in self.means)} falls {self.falls} "
                f"good {self.good}")


def episode_score(r: EpisodeResult, good_bonus: float, objective: str) -> float:
    """One episode's score under the objective."""
    if objective == "distance":
        return float(r.ball_end[0])
    return ((0.3 if r.fell else 1.0) * min(r.distance, 6.0) + 3.0 * r.stable_cycles / 88
            + good_bonus * (r.distance >= 2.2 and not r.fell))


def score(per_substeps: list[list[EpisodeResult]], good_bonus: float = 2.0,
          objective: str = "kick") -> Score:
    """The ``Score`` of one candidate's episodes at each substep count."""
    value, means, falls, good = 0.0, [], 0, 0
    for rows in per_substeps:
        means.append(float(np.mean([r.distance for r in rows])))
        falls += sum(r.fell for r in rows)
        good += sum(r.distance >= 2.0 and not r.fell for r in rows)
        value += float(np.mean([episode_score(r, good_bonus, objective) for r in rows]))
    return Score(value / len(per_substeps) - (max(means) - min(means)), tuple(means), falls, good)


def search_space(s: KeyframeSearch) -> tuple[dict, dict[str, float], dict[str, float]]:
    """(the searched params, their start values, the values held fixed)."""
    params = {**PARAMS, **(REACH_PARAMS if s.reach else {}),
              **(ADAPT_PARAMS if s.adapt or s.only_adapt else {})}
    given = start_values(s.start) if s.start else {}
    start = {k: v[2] for k, v in params.items()}
    start.update({k: v for k, v in given.items() if k in params})
    fixed: dict[str, float] = {}
    if s.only_adapt:  # the kick as it is (--reach values included); CMA-ES moves the gains
        fixed = {k: v for k, v in {**start, **given}.items() if k not in ADAPT_PARAMS}
        params = {k: v for k, v in params.items() if k in ADAPT_PARAMS}
    return params, start, fixed


def check_search(s: KeyframeSearch) -> None:
    """Counts at least 1, a positive step size, a known objective (else a KicklabError)."""
    check_counts(evals=s.evals, episodes=s.episodes, workers=s.workers)
    if s.sigma <= 0 or not s.substeps or min(s.substeps) < 1:
        raise KicklabError("--sigma must be > 0 and every --substeps >= 1")
    if s.objective not in OBJECTIVES:
        raise KicklabError(f"--objective {s.objective!r}: choose one of {', '.join(OBJECTIVES)}")
    if s.start:
        start_values(s.start)


def _envs(substeps: tuple[int, ...]) -> list[dict]:
    return [{"physics": replace(PhysicsSettings(), substeps=n)} for n in substeps]


def tune_keyframe(s: KeyframeSearch, on_best: Callable[[dict[str, float], int, Score], None],
                  report: Report = quiet) -> tuple[dict[str, float], Score]:
    """Run CMA-ES over the keyframe parameters; ``on_best(candidate, index, score)`` each
    time a candidate beats every earlier one (the best is the last one given)."""
    check_search(s)
    params, start, fixed = search_space(s)
    x0 = np.array([(start[k] - lo) / (hi - lo) for k, (lo, hi, _) in params.items()])
    scenarios = [Scenario(seed) for seed in range(s.episodes)]
    state = {"index": 0, "best": None}

    def scores_of(xs) -> list[float]:
        cands = [{**fixed, **decode(x, params)} for x in xs]
        with candidate_folder() as folder:
            infos = [KickInfo(write_candidate(folder, state["index"] + i,
                                              to_toml(c, robot=s.robot)), s.robot, "straight")
                     for i, c in enumerate(cands)]
            groups = [(info, scenarios, kw) for info in infos for kw in _envs(s.substeps)]
            rows = play_groups(groups, s.workers, report,
                               f"evaluations {state['index'] + 1}..{state['index'] + len(xs)}")
        n = len(s.substeps)
        out = []
        for i, c in enumerate(cands):
            sc = score(rows[i * n:(i + 1) * n], s.good_bonus, s.objective)
            report(Candidate(state["index"], sc.value, sc.detail()))
            if state["best"] is None or sc.value > state["best"][1].value:
                state["best"] = (c, sc)
                on_best(c, state["index"], sc)
            state["index"] += 1
            out.append(sc.value)
        return out

    cma_search(x0, s.sigma, s.seed, s.evals, scores_of, report, popsize=10, bounds=(0.0, 1.0))
    return state["best"]
