"""Random search over the hand-designed keyframe kick's few parameters.

    python benchmarks/tune_keyframe.py --candidates 60 --episodes 8 --seed 1 --out kick.toml

Each candidate is the same four-phase motion (weight shift, wind-up, swing,
recover) with different angles and durations; the score rewards the ball
distance (30% of it after a fall) and the cycles stood.  The best candidate
is written as a keyframe TOML file.
"""

from __future__ import annotations

import argparse

import numpy as np

from kicklab.env import make_env, with_scenario
from kicklab.episodes import run_episode
from kicklab.kicks import read_keyframe

RANGES = {  # name: (low, high) -- degrees, or cycles for the *_cycles entries
    "shift": (2.0, 8.0), "lean": (0.0, 12.0), "wind_hip": (-15.0, 15.0),
    "wind_knee": (-110.0, -70.0), "wind_ankle": (5.0, 60.0), "swing_hip": (30.0, 90.0),
    "swing_knee": (-40.0, -5.0), "swing_ankle": (-20.0, 20.0), "shift_cycles": (2, 4),
    "wind_cycles": (3, 6), "swing_cycles": (3, 7),
}
STAND = {"hip": 24.1, "knee": -53.1, "ankle": 29.0}


def sample(rng: np.random.Generator) -> dict[str, float]:
    """One random candidate."""
    out = {}
    for name, (lo, hi) in RANGES.items():
        is_int = name.endswith("cycles")
        out[name] = int(rng.integers(lo, hi + 1)) if is_int else rng.uniform(lo, hi)
    return out


def _j(**joints) -> str:
    return "".join(f"joints.{k} = {{ angle = {a:.1f}, speed = {s:.4f} }}\n"
                   for k, (a, s) in joints.items())


def to_toml(c: dict[str, float], comment: str = "") -> str:
    """The keyframe file of a candidate."""
    sh, top = c["shift"], 6.1395
    recover = 18 - c["shift_cycles"] - c["wind_cycles"] - c["swing_cycles"]
    return (
        "# Hand-designed open-loop right-leg kick for NAOToe (18 learning cycles after the\n"
        "# trigger). Angles in degrees (SimSpark signs), speeds in rad/s.\n"
        f"# Parameters tuned by benchmarks/tune_keyframe.py {comment}\n"
        'name = "keyframe"\nrobot = "naotoe"\n'
        'description = "Weight shift left, wind up, swing, recover (hand-designed, tuned)."\n'
        'made_by = "benchmarks/tune_keyframe.py ' + comment + '"\n\n'
        f"[[phase]]  # shift the weight onto the left foot\ncycles = {c['shift_cycles']}\n"
        + _j(lle2=(sh, 3.0), rle2=(-sh, 3.0), lle6=(-sh, 3.0), rle6=(sh, 3.0),
             lle3=(STAND["hip"] + c["lean"], 3.0))
        + f"\n[[phase]]  # wind up\ncycles = {c['wind_cycles']}\n"
        + _j(rle3=(c["wind_hip"], top), rle4=(c["wind_knee"], top), rle5=(c["wind_ankle"], top))
        + f"\n[[phase]]  # swing through the ball\ncycles = {c['swing_cycles']}\n"
        + _j(rle3=(c["swing_hip"], top), rle4=(c["swing_knee"], top),
             rle5=(c["swing_ankle"], top))
        + f"\n[[phase]]  # back to the stand pose\ncycles = {recover}\n"
        + _j(lle2=(0.0, 3.0), rle2=(0.0, 3.0), lle6=(0.0, 3.0), rle6=(0.0, 3.0),
             lle3=(STAND["hip"], 3.0), rle3=(STAND["hip"], 4.0), rle4=(STAND["knee"], 4.0),
             rle5=(STAND["ankle"], 4.0)))


def score(env, path, episodes: int) -> tuple[float, float, int]:
    """(score, mean distance of non-falls, falls) over seeds 0..episodes-1."""
    kick = read_keyframe(path)
    rows = [run_episode(env, kick, s) for s in range(episodes)]
    falls = sum(r.fell for r in rows)
    dist = [r.distance for r in rows if not r.fell]
    mean = float(np.mean(dist)) if dist else 0.0
    # smooth score: full credit for distance without a fall, 30% with one, plus
    # 3 points for staying up through the 88 cycles (so all-fall candidates still rank)
    # and 2 for a kick of >= 2.2 m that stays up (the target counts kicks >= 2 m)
    value = np.mean([(0.3 if r.fell else 1.0) * r.distance + 3.0 * r.stable_cycles / 88
                     + 2.0 * (r.distance >= 2.2 and not r.fell) for r in rows])
    return float(value), mean, falls


#: the hand-designed start point (first hand-made version, then a first CMA run's best)
MANUAL = {"shift": 6.0, "lean": 1.6, "wind_hip": 15.0, "wind_knee": -71.0, "wind_ankle": 39.9,
          "swing_hip": 70.7, "swing_knee": -14.5, "swing_ankle": -5.6, "shift_cycles": 3,
          "wind_cycles": 4, "swing_cycles": 5}
CONTINUOUS = [k for k in RANGES if not k.endswith("cycles")]


def cma_search(env, args, out: str) -> None:
    """CMA-ES (the cma package) over the continuous angles, from the manual kick."""
    import cma

    lo = np.array([RANGES[k][0] for k in CONTINUOUS])
    hi = np.array([RANGES[k][1] for k in CONTINUOUS])
    x0 = (np.array([MANUAL[k] for k in CONTINUOUS]) - lo) / (hi - lo)
    es = cma.CMAEvolutionStrategy(x0, 0.15, {"bounds": [0, 1], "seed": args.seed,
                                             "popsize": 8, "maxfevals": args.candidates,
                                             "verbose": -9, "tolflatfitness": 1000})
    best, tmp, i = -1e9, out + ".candidate", 0
    while not es.stop():
        xs, scores = es.ask(), []
        for x in xs:
            cand = {**MANUAL, **dict(zip(CONTINUOUS, lo + np.asarray(x) * (hi - lo)))}
            with open(tmp, "w") as fh:
                fh.write(to_toml(cand))
            s, mean, falls = score(env, tmp, args.episodes)
            print(f"{i:3d} score {s:6.2f} mean {mean:5.2f} falls {falls}", flush=True)
            if s > best:
                best = s
                comment = (f"--cma --candidates {args.candidates} --episodes {args.episodes} "
                           f"--seed {args.seed} (evaluation {i}, score {s:.2f})")
                with open(out, "w") as fh:
                    fh.write(to_toml(cand, comment))
            scores.append(-s)
            i += 1
        es.tell(xs, scores)
    print("best score", best)


def main() -> None:
    """Run the search and write the best kick."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--candidates", type=int, default=60)
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="keyframe-tuned.toml")
    ap.add_argument("--cma", action="store_true", help="CMA-ES from the manual kick")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    env = make_env("naotoe", "straight", scenario=with_scenario(ball_end="predict"))
    if args.cma:
        return cma_search(env, args, args.out)
    best = (-1e9, None)
    tmp = args.out + ".candidate"
    for i in range(args.candidates):
        cand = sample(rng)
        with open(tmp, "w") as fh:
            fh.write(to_toml(cand))
        s, mean, falls = score(env, tmp, args.episodes)
        print(f"{i:3d} score {s:6.2f} mean {mean:5.2f} falls {falls}", flush=True)
        if s > best[0]:
            best = (s, cand)
            comment = (f"--candidates {args.candidates} --episodes {args.episodes} "
                       f"--seed {args.seed} (candidate {i}, score {s:.2f})")
            with open(args.out, "w") as fh:
                fh.write(to_toml(cand, comment))
    print("best", best)


if __name__ == "__main__":
    main()
