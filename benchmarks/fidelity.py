"""kicklab's world next to the real SimSpark (``shared/specs/simspark-measured.md``).

    python benchmarks/fidelity.py [--markdown] [--substeps 1 2 4]

Each row: the quantity, kicklab's value, SimSpark's, the relative error and
PASS/FAIL against the target tolerance ("info" rows have no SimSpark
measurement).  The measurements and SimSpark's figures are ``kicklab.fidelity``'s (the
tests hold them to their tolerances).  Runtime: a few seconds per substep setting.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

from kicklab.ball import BallSpec
from kicklab.fidelity import (
    ROLL_TIMES,
    SIMSPARK_ACC_Z,
    SIMSPARK_BALL_REST_Z,
    SIMSPARK_FOOT_FZ,
    SIMSPARK_LATENCY,
    SIMSPARK_ROLL,
    SIMSPARK_SPEED_CLIP,
    SIMSPARK_TOE_FZ,
    SIMSPARK_TORSO_Z,
    ball_bounce,
    ball_drop,
    ball_rest_height,
    ball_rollout,
    latency,
    make_world,
    robot_rest,
    speed_clip,
)
from kicklab.world import CYCLE


# --- table ----------------------------------------------------------------------
@dataclass
class Row:
    name: str
    kicklab: float
    simspark: float | None
    ok: bool | None  #: None = information only
    fmt: str = "{:.4f}"
    target: str = ""

    @property
    def error(self) -> str:
        if self.simspark is None or self.simspark == 0:
            return ""
        return f"{(self.kicklab - self.simspark) / self.simspark * 100:+.2f}%"


def _rel(tol: float):
    return lambda ours, ref: abs(ours - ref) <= tol * abs(ref)


def _abs(tol: float):
    return lambda ours, ref: abs(ours - ref) <= tol


def measure(substeps: int = 1) -> list[Row]:
    """Every fidelity row for one substep setting."""
    rows: list[Row] = []
    world = make_world(substeps)
    try:
        for v0, ref in SIMSPARK_ROLL.items():
            got = ball_rollout(world, v0)
            for t, r in zip(ROLL_TIMES, ref):
                rows.append(Row(f"ball roll v0={v0} m/s, x after {t} s (m)", got[t], r,
                                _rel(0.02)(got[t], r), target="±2%"))
        z = ball_rest_height(world)
        rows.append(Row("ball rest centre height (m)", z, SIMSPARK_BALL_REST_Z,
                        _abs(0.0002)(z, SIMSPARK_BALL_REST_Z), "{:.5f}", "±0.2 mm"))
        e = BallSpec().restitution  # fitted to the server's recorded drops (BENCHMARKS.md)
        for v, ref in ((3.0, e), (1.5, e), (0.5, 0.0)):
            got = ball_bounce(world, v)
            rows.append(Row(f"ball bounce ratio, impact {v} m/s (restitution fitted to M10a)",
                            got, ref, _abs(0.02)(got, ref), "{:.3f}", "±0.02"))
        rows.append(Row("ball dropped from 0.15 m: at rest after (s)", ball_drop(world)[1],
                        None, None, "{:.2f}", "info"))
    finally:
        world.close()
    world = make_world(substeps)  # a fresh robot for every robot measurement
    try:
        rest = robot_rest(world)
        rows.append(Row("torso height at rest (m)", rest.torso_z, SIMSPARK_TORSO_Z,
                        _abs(0.002)(rest.torso_z, SIMSPARK_TORSO_Z), "{:.5f}", "±2 mm"))
        for name, ref in (("lf", SIMSPARK_FOOT_FZ), ("rf", SIMSPARK_FOOT_FZ),
                          ("lf1", SIMSPARK_TOE_FZ), ("rf1", SIMSPARK_TOE_FZ)):
            f = rest.forces[name]
            rows.append(Row(f"FRP {name} f_z at rest (N)", f, ref, _rel(0.10)(f, ref),
                            "{:.3f}", "±10%"))
        total = sum(rest.forces.values())
        rows.append(Row("FRP total f_z at rest (N)", total, 45.186, _rel(0.01)(total, 45.186),
                        "{:.3f}", "±1%"))
        rows.append(Row("accelerometer z at rest (m/s²)", float(rest.acc[2]), SIMSPARK_ACC_Z,
                        _abs(0.05)(rest.acc[2], SIMSPARK_ACC_Z), "{:.3f}", "±0.05"))
    finally:
        world.close()
    world = make_world(substeps)
    try:
        n, step = latency(world)
        rows.append(Row("latency: command after percept k shows in k+n, n", n,
                        SIMSPARK_LATENCY, n == SIMSPARK_LATENCY, "{:.0f}", "exact"))
        rows.append(Row("  first visible motion (steps of the command)", step, 1.0,
                        _rel(0.05)(step, 1.0), "{:.3f}", "±5%"))
    finally:
        world.close()
    world = make_world(substeps)
    try:
        s = speed_clip(world)
        rows.append(Row("speed clip, -10 rad/s commanded (rad/s)", s, SIMSPARK_SPEED_CLIP,
                        _rel(0.01)(s, SIMSPARK_SPEED_CLIP), "{:.4f}", "±1%"))
    finally:
        world.close()
    world0 = make_world(substeps, command_delay=0)
    try:
        n0, _ = latency(world0)
        rows.append(Row("latency with command_delay=0, n", n0, None, n0 == 1, "{:.0f}",
                        "exact 1"))
    finally:
        world0.close()
    return rows


def render(rows: list[Row], substeps: int, markdown: bool) -> str:
    head = ("quantity", "kicklab", "SimSpark", "error", "target", "result")
    body = []
    for r in rows:
        ref = "" if r.simspark is None else r.fmt.format(r.simspark)
        res = "info" if r.ok is None else ("PASS" if r.ok else "FAIL")
        body.append((r.name, r.fmt.format(r.kicklab), ref, r.error, r.target, res))
    title = f"substeps = {substeps} (physics step {CYCLE / substeps * 1000:g} ms)"
    if markdown:
        lines = [f"### {title}", "", "| " + " | ".join(head) + " |",
                 "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(b) + " |" for b in body]
        return "\n".join(lines)
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
    return "\n".join([title, fmt.format(*head), *(fmt.format(*b) for b in body)])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--markdown", action="store_true", help="print Markdown tables")
    ap.add_argument("--substeps", type=int, nargs="+", default=[1],
                    help="physics substeps per 20 ms cycle (several: one table each)")
    args = ap.parse_args(argv)
    failed = 0
    for sub in args.substeps:
        rows = measure(sub)
        failed += sum(r.ok is False for r in rows)
        print(render(rows, sub, args.markdown))
        print()
    print(f"{failed} row(s) miss their target")
    return 0


if __name__ == "__main__":
    sys.exit(main())
