"""Tune the hand-designed keyframe kick's few angles with CMA-ES (the ``cma`` package).

    python benchmarks/tune_keyframe.py --evals 240 --episodes 8 --substeps 1 2 --seed 7 \\
        --out kicklab/kicks/keyframe.toml

The motion is designed by hand -- shift the weight onto the left foot, wind
the right leg up, swing it through the ball, recover to the stand pose -- and
only its angles and phase lengths are searched, starting from the hand-made
values in ``PARAMS``.  Each candidate plays seeded episodes 0..N-1 of the
straight task at every listed physics substep count, so the kick found must
work whatever the step size.  The score rewards ball distance (30% of it after
a fall), standing through the 88 cycles, and kicks of >= 2.2 m that stay up,
and subtracts the spread of the mean distance between substep counts
(``--objective distance``: the ball's forward distance alone, falls allowed -- how
far this kick shape can get the ball at all).  ``--robot nao`` tunes the same
motion without the toe joints.  The best candidate is written as a keyframe TOML
file with this command in it.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import read_keyframe
from kicklab.kicks.carried import world_of
from kicklab.robot import WORLD_VERSION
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


def from_toml(path: str) -> dict[str, float]:
    """The parameters of a keyframe file written by ``to_toml``."""
    import tomllib

    whole = tomllib.loads(open(path).read())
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


def evaluate(envs, path: str, episodes: int, good_bonus: float = 2.0,
             objective: str = "kick") -> tuple[float, list[float], int, int]:
    """(score, mean distance per env, falls, good kicks) on seeds 0..episodes-1 in each env.

    ``objective`` "kick" scores a kick that stays up; "distance" scores the ball's
    forward distance alone, falls allowed (how far any kick of this shape gets the ball).
    """
    kick = read_keyframe(path)
    value, means, falls, good = 0.0, [], 0, 0
    for env in envs:
        rows = [run_episode(env, kick, s) for s in range(episodes)]
        means.append(float(np.mean([r.distance for r in rows])))
        falls += sum(r.fell for r in rows)
        good += sum(r.distance >= 2.0 and not r.fell for r in rows)
        value += float(np.mean([_score(r, good_bonus, objective) for r in rows]))
    return value / len(envs) - (max(means) - min(means)), means, falls, good


def _score(r, good_bonus: float, objective: str) -> float:
    """One episode's score under the objective."""
    if objective == "distance":
        return float(r.ball_end[0])
    return ((0.3 if r.fell else 1.0) * min(r.distance, 6.0) + 3.0 * r.stable_cycles / 88
            + good_bonus * (r.distance >= 2.2 and not r.fell))


def main() -> None:
    """Run CMA-ES and write the best kick."""
    import cma

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", choices=["naotoe", "nao"], default="naotoe")
    ap.add_argument("--evals", type=int, default=240)
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--substeps", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default="keyframe-tuned.toml")
    ap.add_argument("--start", help="a keyframe file written by this script to start from "
                    "instead of the hand-made values")
    ap.add_argument("--sigma", type=float, default=0.15)
    ap.add_argument("--name", help="the kick's name in the file (default keyframe, "
                    "keyframe-nao)")
    ap.add_argument("--reach", action="store_true",
                    help="also search a support-toe bend and a swing-phase lean (more reach)")
    ap.add_argument("--adapt", action="store_true",
                    help="also search reach gains: swing hip and knee, support lean and ankle "
                    "follow the ball's distance at the trigger")
    ap.add_argument("--only-adapt", action="store_true",
                    help="search only the --adapt gains; every other value stays --start's")
    ap.add_argument("--objective", choices=["kick", "distance"], default="kick",
                    help="kick: long kicks that stay up; distance: ball distance alone, "
                    "falls allowed")
    ap.add_argument("--good-bonus", type=float, default=2.0,
                    help="score added per kick of >= 2.2 m that stays up")
    args = ap.parse_args()
    command = "python benchmarks/tune_keyframe.py " + " ".join(sys.argv[1:])
    envs = [make_env(args.robot, "straight", physics=replace(PhysicsSettings(), substeps=s))
            for s in args.substeps]
    params = {**PARAMS, **(REACH_PARAMS if args.reach else {}),
              **(ADAPT_PARAMS if args.adapt or args.only_adapt else {})}
    given = from_toml(args.start) if args.start else {}
    start = {k: v[2] for k, v in params.items()}
    start.update({k: v for k, v in given.items() if k in params})
    fixed = {}
    if args.only_adapt:  # the kick as it is (--reach values included); CMA-ES moves the gains
        fixed = {k: v for k, v in {**start, **given}.items() if k not in ADAPT_PARAMS}
        params = {k: v for k, v in params.items() if k in ADAPT_PARAMS}
    x0 = np.array([(start[k] - lo) / (hi - lo) for k, (lo, hi, _) in params.items()])
    es = cma.CMAEvolutionStrategy(x0, args.sigma, {"bounds": [0, 1], "seed": args.seed,
                                             "popsize": 10, "maxfevals": args.evals,
                                             "verbose": -9, "tolflatfitness": 1000})
    best, tmp, i = -1e9, args.out + ".candidate", 0
    while not es.stop():
        xs, losses = es.ask(), []
        for x in xs:
            cand = {**fixed, **decode(x, params)}
            with open(tmp, "w") as fh:
                fh.write(to_toml(cand, robot=args.robot))
            score, means, falls, good = evaluate(envs, tmp, args.episodes, args.good_bonus,
                                                    args.objective)
            print(f"{i:3d} score {score:6.2f} means {' '.join(f'{m:.2f}' for m in means)} "
                  f"falls {falls} good {good}", flush=True)
            if score > best:
                best = score
                with open(args.out, "w") as fh:
                    fh.write(to_toml(cand, f"{command} (evaluation {i}, score {score:.2f})",
                                     args.robot, args.name))
            losses.append(-score)
            i += 1
        es.tell(xs, losses)
    Path(tmp).unlink(missing_ok=True)
    print("best score", best)


if __name__ == "__main__":
    main()
