"""A short hyperparameter check against the paper's findings (section V-A), side by side.

    python -m benchmarks.hparams [--minutes 12] [--configs base lr3e-4 net16 nsteps2048 overlap]
        [--episodes 200] [--runs-dir /tmp/kicklab-hparams] [--seed 1]

Each configuration is the ``straight`` profile with a few values changed through
``kicklab train --set`` (so the runs are made by the CLI itself), trained one after the
other for the same wall time from the same start (the profile's behaviour cloning of
``keyframe``, seed ``--seed``).  Then, per run: the training reward, distance and falls
per 100 in thirds of the time (the mean over the updates of each third, from
``metrics.csv``), the updates and transitions done, the final kick on ``--episodes``
held-out kicks (the policy's mean action, seeds 900,000,000+), and the mean KL each update
moved the policy (SB3's ``approx_kl``) and its rollout's behaviour-to-current KL.  The
paper found learning rate 3e-4 better than 3e-5 and 64 hidden units better than 16
(V-A1, V-A3).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np

from benchmarks.trained_kicks import FIRST_SEED, kick_results
from kicklab.runs import RunFolder

#: name -> the --set values that make it from the ``straight`` profile
CONFIGS = {
    "base": [],
    "lr3e-4": ["learning_rate=3e-4"],
    "net16": ["net_arch=[16, 16]"],
    "nsteps2048": ["n_steps=2048"],
    # not a paper hyperparameter: the next rollout collected during PPO's update (decoupled)
    "overlap": ["collect_during_update=true"],
}


def train(name: str, settings: list[str], minutes: float, runs_dir: Path, seed: int) -> Path:
    """Run ``kicklab train`` for one configuration; the run folder."""
    command = [sys.executable, "-m", "kicklab.cli", "train", "--profile", "straight",
               "--hours", f"{minutes / 60:.6f}", "--seed", str(seed), "--name", f"hp-{name}",
               "--runs-dir", str(runs_dir)]
    for item in settings:
        command += ["--set", item]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return runs_dir / f"hp-{name}"


def thirds(rows: list[dict], minutes: float) -> list[tuple[float, float, float]]:
    """(reward, distance, falls per 100) averaged over the updates of each third of the time."""
    out = []
    for k in range(3):
        lo, hi = k * minutes * 20.0, (k + 1) * minutes * 20.0  # seconds: a third is 20 * min
        part = [r for r in rows if lo <= r["wall_s"] < hi] or rows[-1:]
        out.append(tuple(float(np.mean([r[key] for r in part]))
                         for key in ("mean_reward", "mean_distance", "falls_per_100")))
    return out


def held_out(kick: Path, episodes: int) -> tuple[float, float, float]:
    """(mean distance, falls %, mean reward) of a straight kick on held-out seeds, 2 processes."""
    rows = kick_results(str(kick), episodes, FIRST_SEED)
    d = np.array([r.distance for r in rows])
    return float(d.mean()), 100.0 * float(np.mean([r.fell for r in rows])), \
        float(np.mean([r.reward for r in rows]))


def main() -> None:
    """Train every configuration, then print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=12.0)
    ap.add_argument("--configs", nargs="+", default=["base", "lr3e-4", "net16", "nsteps2048"],
                    choices=list(CONFIGS))
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--runs-dir", default="/tmp/kicklab-hparams")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    if args.minutes <= 0 or args.episodes < 1:
        ap.error("--minutes must be > 0 and --episodes >= 1")
    runs_dir = Path(args.runs_dir)
    results = {}
    for name in args.configs:
        run = train(name, CONFIGS[name], args.minutes, runs_dir, args.seed)
        rows = RunFolder(run).metrics()
        results[name] = (rows, thirds(rows, args.minutes), held_out(run / "kick.kick",
                                                                    args.episodes))
        print(f"{name}: {len(rows)} updates", flush=True)
    third = args.minutes / 3
    print(f"\nstraight profile, {args.minutes:g} min each, seed {args.seed}; training reward / "
          f"distance m / falls per 100 over each {third:g}-minute third; then "
          f"{args.episodes} held-out kicks")
    print("| config | --set | updates | transitions | " + " | ".join(
        f"{k * third:g}–{(k + 1) * third:g} min" for k in range(3))
        + " | held-out distance, falls, reward | approx KL, behaviour KL |")
    print("|---" * 9 + "|")
    for name, (rows, parts, (dist, falls, reward)) in results.items():
        cells = " | ".join(f"{r:.2f} / {d:.2f} / {f:.0f}" for r, d, f in parts)
        print(f"| {name} | {' '.join(CONFIGS[name]) or '(profile)'} | {len(rows)} | "
              f"{int(rows[-1]['steps']):,} | {cells} | {dist:.2f} m, {falls:.1f}%, "
              f"{reward:.2f} | {_mean(rows, 'approx_kl'):.3f}, "
              f"{_mean(rows, 'behaviour_kl'):.3f} |")


def _mean(rows: list[dict], key: str) -> float:
    """Mean of a metrics column over the updates that logged it (nan if none did)."""
    values = [r[key] for r in rows if not np.isnan(r.get(key, np.nan))]
    return float(np.mean(values)) if values else float("nan")


if __name__ == "__main__":
    main()
