"""How long ``kicklab eval`` takes: its library path (plan, play, write the outputs).

    python benchmarks/eval_speed.py [--kick ppo] [--kicks 1000] [--workers 2] [--seed 0]

Target: 1,000 straight kicks of ``ppo`` on 2 workers in at most 2 minutes on 2 idle cores.
Prints the time to play (pool start included), the time to write records, summary and
scatter, the episodes per second and the time 1,000 kicks would take at that rate.  The
machine must be idle: a training run beside it halves the figure.  With ``--workers 1`` the
episodes run in this process, and it also prints their CPU seconds per episode and what
1,000 kicks would take on 2 idle cores at that cost (a figure a busy machine changes less).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from kicklab import evalreport as er
from kicklab.evaluation import EngineSettings

TARGET_S, TARGET_KICKS = 120.0, 1000


def measure(kick: str, kicks: int, workers: int, seed: int) -> dict[str, float]:
    """Seconds to play and to write ``kicks`` held-out episodes of ``kick``."""
    settings = EngineSettings(workers=workers)
    started, cpu = time.perf_counter(), time.process_time()
    plan = er.make_plan(er.load_kicks(kick, None, None, trust=False), kicks, seed)
    evaluations = er.run_plan(plan, settings)
    played, cpu = time.perf_counter(), time.process_time() - cpu
    with tempfile.TemporaryDirectory() as tmp:
        er.write_outputs(Path(tmp) / "out", plan, evaluations, settings)
    written = time.perf_counter()
    return {"play_s": played - started, "write_s": written - played, "cpu_s": cpu,
            "episodes": len(evaluations[0].played())}


def main() -> None:
    """Parse the arguments, measure, print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kick", default="ppo")
    parser.add_argument("--kicks", type=int, default=TARGET_KICKS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    m = measure(args.kick, args.kicks, args.workers, args.seed)
    rate = m["episodes"] / m["play_s"]
    projected = TARGET_KICKS / rate + m["write_s"]
    print(f"{args.kick}: {m['episodes']} kicks on {args.workers} workers: play "
          f"{m['play_s']:.1f} s ({rate:.2f} episodes/s, pool start included), write "
          f"{m['write_s']:.1f} s")
    verdict = "meets" if projected <= TARGET_S else "misses"
    print(f"{TARGET_KICKS} kicks at this rate: {projected:.0f} s ({verdict} the "
          f"{TARGET_S:.0f} s target)")
    if args.workers == 1:
        per = m["cpu_s"] / m["episodes"]
        print(f"CPU {per:.3f} s per episode (setup included): {TARGET_KICKS} kicks on 2 idle "
              f"cores ~ {TARGET_KICKS * per / 2 + m['write_s']:.0f} s")


if __name__ == "__main__":
    main()
