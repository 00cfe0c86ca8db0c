"""kicklab's world next to the real SimSpark (``shared/specs/simspark-measured.md``).

    python benchmarks/fidelity.py [--markdown] [--substeps 1 2 4]

Each row: the quantity, kicklab's value, SimSpark's, the relative error and
PASS/FAIL against the target tolerance ("info" rows have no SimSpark
measurement).  The measurement functions are reused by
``tests/test_fidelity_world.py``.  Runtime: a few seconds per substep setting.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass

import numpy as np

from kicklab.ball import BallSpec
from kicklab.robot import MAX_SPEED, get_robot
from kicklab.world import CYCLE, GRAVITY, PhysicsSettings, World

#: SimSpark roll-out: distance along x (m) after 1, 2, 4, 8 s for each v0 (m/s).
ROLL_TIMES = (1, 2, 4, 8)
SIMSPARK_ROLL = {
    1: (0.4432, 0.5962, 0.6674, 0.6768),
    2: (0.8864, 1.1925, 1.3349, 1.3539),
    3: (1.3296, 1.7887, 2.0023, 2.0309),
    5: (2.2160, 2.9812, 3.3372, 3.3848),
    8: (3.5456, 4.7699, 5.3395, 5.4157),
}
SIMSPARK_BALL_REST_Z = 0.04027
SIMSPARK_TORSO_Z = 0.383879
SIMSPARK_FOOT_FZ = 16.513
SIMSPARK_TOE_FZ = 6.080
SIMSPARK_ACC_Z = 9.810
SIMSPARK_LATENCY = 2  #: percepts after the one answered until the joint moves
SIMSPARK_SPEED_CLIP = MAX_SPEED  #: 6.1395 rad/s (6.132 measured for -10 commanded)

BALL_LANE = (-3.0, 3.0)  #: where roll-outs start, clear of the robot at the origin


def make_world(substeps: int = 1, command_delay: int = 1) -> World:
    """A NAOToe world with the default physics except the given substeps and delay."""
    return World(get_robot("naotoe"), PhysicsSettings(substeps=substeps,
                                                      command_delay=command_delay))


# --- ball -----------------------------------------------------------------------
def ball_rollout(world: World, v0: float, times=ROLL_TIMES) -> dict[float, float]:
    """Ball at rest on its ground, given (v0, 0, 0) without spin: x travelled after each time."""
    x0, y0 = BALL_LANE
    world.place_ball(x0, y0, world.physics.ball.rest_height)
    for _ in range(5):
        world.cycle()
    world.place_ball(x0, y0, world.physics.ball.rest_height, velocity=(v0, 0.0, 0.0))
    want = {round(t / CYCLE): t for t in times}
    out = {}
    for k in range(1, max(want) + 1):
        world.cycle()
        if k in want:
            out[want[k]] = float(world.ball_state()[0][0] - x0)
    return out


def ball_rest_height(world: World, cycles: int = 100) -> float:
    """Centre height of the ball placed at z = radius and left on the ground for ``cycles``.

    At one substep the 1.7 mm fall sinks it 2 mm deep and Bullet's contact ERP
    takes about 1 s to push it back to its rest height.
    """
    x0, y0 = BALL_LANE
    world.place_ball(x0, y0, world.physics.ball.radius)
    for _ in range(cycles):
        world.cycle()
    return float(world.ball_state()[0][2])


def ball_bounce(world: World, impact_speed: float) -> float:
    """Rebound speed / impact speed of a ball meeting the ground at ``impact_speed`` (m/s).

    The ball starts 1 mm above its rest height moving straight down, so it lands
    in the first step.  The rebound speed is the ball's speed at ground level
    after that step, ``sqrt(vz**2 + 2 g (z - rest))`` from its height and
    vertical speed (a free flight conserves it), so the gravity of the rest of
    the step does not count as lost bounce; 0 = no bounce.
    """
    x0, y0 = BALL_LANE
    spec = world.physics.ball
    start = spec.rest_height + 0.001
    world.place_ball(x0, y0, start, velocity=(0.0, 0.0, -impact_speed))
    world.cycle()
    pos, vel, _ = world.ball_state()
    if vel[2] <= 0.0:
        return 0.0
    impact = math.sqrt(impact_speed ** 2 + 2 * GRAVITY * 0.001)
    return math.sqrt(vel[2] ** 2 + 2 * GRAVITY * max(0.0, pos[2] - spec.rest_height)) / impact


def ball_drop(world: World, height: float = 0.15, seconds: float = 8.0
              ) -> tuple[list[float], float]:
    """A ball dropped from ``height`` (centre, m): its centre height after every cycle, and
    the seconds until it lies still on the ground (inf if it does not within ``seconds``)."""
    x0, y0 = BALL_LANE
    rest = world.physics.ball.rest_height
    world.place_ball(x0, y0, height)
    heights, settled = [], math.inf
    for i in range(int(seconds / CYCLE)):
        world.cycle()
        pos, vel, _ = world.ball_state()
        heights.append(float(pos[2]))
        if settled == math.inf and i > 5 and abs(vel[2]) < 0.01 and abs(pos[2] - rest) < 1e-3:
            settled = (i + 1) * CYCLE
    return heights, settled


# --- robot ----------------------------------------------------------------------
@dataclass
class RestState:
    """The robot after a beam and settling with every joint velocity 0."""

    torso_z: float
    torso_up_z: float
    forces: dict[str, float]  #: vertical force per FRP (lf, rf, lf1, rf1), N
    acc: np.ndarray


def robot_rest(world: World, seconds: float = 2.0) -> RestState:
    """Beam to (0, 0) in the zero pose, ball far away, all joint velocities 0 for ``seconds``."""
    world.place_ball(8.0, 8.0, world.physics.ball.rest_height)
    world.beam(0.0, 0.0)
    world.set_pose(np.zeros(len(world.joint_ids)))
    zero = np.zeros(len(world.joint_ids))
    for _ in range(round(seconds / CYCLE)):
        world.motors.command(zero)
        percept = world.cycle()
    pos, rot = world.torso_pose()
    forces = {name: percept.force(name) for name in ("lf", "rf", "lf1", "rf1")}
    return RestState(float(pos[2]), float(rot[2, 2]), forces, percept.acc.copy())


def _settled(world: World, cycles: int = 25):
    world.place_ball(8.0, 8.0, world.physics.ball.rest_height)
    world.beam(0.0, 0.0)
    world.set_pose(np.zeros(len(world.joint_ids)))
    zero = np.zeros(len(world.joint_ids))
    for _ in range(cycles):
        world.motors.command(zero)
        percept = world.cycle()
    return percept


def latency(world: World, joint: str = "he1", speed: float = 1.0,
            max_cycles: int = 6) -> tuple[int, float]:
    """Percepts until a velocity command answering percept k first moves the joint.

    The agent answers every percept, as in sync mode: the command after
    percept k, then "no message" (NaN) after each later one.  (A command
    given once and never followed by another ``command`` call stays queued
    with ``command_delay=1``: ``HingeMotors.realize`` releases a command only
    when a newer one arrives.)  Returns (n, step): the command shows first in
    percept k + n, and ``step`` is the angle change there in units of
    ``speed * CYCLE`` (1 = exactly one 20 ms step of the commanded motion).
    """
    i = [j.effector for j in world.spec.joints].index(joint)
    base = _settled(world).joint_angles[i]
    cmd = np.zeros(len(world.joint_ids))
    cmd[i] = speed
    silent = np.full(len(world.joint_ids), np.nan)
    world.motors.command(cmd)
    for n in range(1, max_cycles + 1):
        a = world.cycle().joint_angles[i]
        world.motors.command(silent)
        if abs(a - base) > 1e-4 * speed * CYCLE:
            return n, float((a - base) / (speed * CYCLE))
    return max_cycles + 1, 0.0


def speed_clip(world: World, joint: str = "he1", command: float = -10.0) -> float:
    """Joint speed (rad/s, magnitude) measured while ``command`` rad/s is held."""
    i = [j.effector for j in world.spec.joints].index(joint)
    _settled(world)
    cmd = np.zeros(len(world.joint_ids))
    cmd[i] = command
    angles = []
    for _ in range(6):
        world.motors.command(cmd)
        angles.append(world.cycle().joint_angles[i])
    return float(abs(angles[5] - angles[3]) / (2 * CYCLE))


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
