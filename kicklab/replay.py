"""Replay a SimSpark agent's per-cycle effector log in the world, and compare with a recording.

A *command log* is a CSV with the header ``cycle,<effector>,...`` (every effector of the
robot once, in any order) and one line per cycle c = 0, 1, ...: the joint velocities
(rad/s) the agent sent in reply to percept c.  A *recording* is the ``<motion>_run.csv`` of
the real rcssserver3d (``shared/specs/simspark-replays/README.md``): rows -63..500 of
percepts, monitor frames, the commands and trainer commands sent.

``replay`` plays a log under that protocol: the robot is moved to (-3, 0) facing +x with
every joint at 0 and dropped from 0.4 m, the ball placed, 51 cycles settle (rows -51..-1),
then line c answers row c (the world's two-cycle latency: its effect shows in row c + 2),
and zero commands follow up to row 500.  A trainer ball command sent with row c shows in
row c + 2, as in the server.  ``compare`` gives the trace errors of the fidelity targets
before the ball is first touched (and before the recorded robot falls), and the outcomes:
fell, ball end and distance, top ball speed, bounce apexes, rebound speed.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kicklab.errors import KicklabError
from kicklab.robot import RobotSpec, get_robot

#: where the protocol moves the robot (torso x, y; facing +x) and the last row it records
START_XY, LAST_ROW = (-3.0, 0.0), 500
#: rows -51..-1: the robot drops from 0.4 m and settles before the first command answers row 0
SETTLE_CYCLES = 51
#: the ball's place when a motion needs none (the protocol's)
NO_BALL = (10.0, 8.0, 0.042)
#: a row where the ball moved more than this from row 0 is the first touch (m)
BALL_MOVED_M = 1e-4
#: SimSpark's fell flag: torso up-z below this or torso height below FELL_Z
FELL_UP_Z, FELL_Z = 0.6, 0.25
_BALL_COMMAND = re.compile(r"\(ball \(pos ([^)]*)\)(?: \(vel ([^)]*)\))?\)")
_CYCLE = 0.02


@dataclass(frozen=True)
class CommandLog:
    """The velocities (rad/s) an agent sent, one row per cycle, columns in spec order."""

    path: Path
    robot: str
    velocities: np.ndarray  #: (N, joints) rad/s

    def __len__(self) -> int:
        return len(self.velocities)


@dataclass(frozen=True)
class BallCommand:
    """A trainer ``(ball (pos x y z) (vel vx vy vz))`` command."""

    pos: tuple[float, float, float]
    vel: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class Trace:
    """Rows 0..500 of one run, in the recording's units (deg, m)."""

    rows: np.ndarray  #: (T,) row numbers
    joints_deg: np.ndarray  #: (T, joints) percept angles, spec order
    torso: np.ndarray  #: (T, 3) torso centre, m
    torso_yaw_deg: np.ndarray  #: (T,) heading of body +y, 0 = world +x
    torso_up_z: np.ndarray  #: (T,) R22, 1 when upright
    ball: np.ndarray  #: (T, 3) ball centre, m
    placed: set[int] = field(default_factory=set)  #: rows where a trainer command moved the ball
    #: the velocity the last trainer command gave the ball (None: it set none)
    ball_vel_cmd: tuple[float, float, float] | None = None
    joint_names: tuple[str, ...] = ()  #: perceptor names of the joint columns

    @property
    def fell(self) -> np.ndarray:
        """SimSpark's fell flag per row."""
        return (self.torso_up_z < FELL_UP_Z) | (self.torso[:, 2] < FELL_Z)

    def ball_speeds(self) -> np.ndarray:
        """3D ball speed per row (finite difference over one cycle; 0 at a trainer move)."""
        v = np.linalg.norm(np.diff(self.ball, axis=0), axis=1) / _CYCLE
        v[[i - 1 for i, r in enumerate(self.rows[1:], 1) if int(r) in self.placed]] = 0.0
        return np.concatenate([[0.0], v])

    def bounce_apexes(self, count: int = 3) -> list[float]:
        """The first ``count`` apex heights (m) of the ball centre after the last trainer
        move: rows higher than both neighbours, above the resting height by 5 mm."""
        start = max([0, *(self._index(r) for r in self.placed)])
        z = self.ball[start:, 2]
        rest = z[-1]
        tops = [float(z[i]) for i in range(1, len(z) - 1)
                if z[i] > z[i - 1] and z[i] >= z[i + 1] and z[i] > rest + 0.005]
        return tops[:count]

    def rebound_speed(self) -> float:
        """For a ball the trainer sent moving: its fastest speed back against that velocity
        after the last trainer move, m/s (0 if it never came back, or none was sent)."""
        if self.ball_vel_cmd is None or not np.any(self.ball_vel_cmd):
            return 0.0
        start = max([0, *(self._index(r) for r in self.placed)])
        direction = np.asarray(self.ball_vel_cmd) / np.linalg.norm(self.ball_vel_cmd)
        v = np.diff(self.ball[start:], axis=0) / _CYCLE
        return float(max(0.0, -(v @ direction).min())) if len(v) else 0.0

    def first_touch(self) -> int:
        """Index of the first row whose ball moved from where it lay at the last trainer move
        (or row 0): the ball's first contact; len(rows) if it never moved."""
        start = max([0, *(self._index(r) for r in self.placed)])
        moved = np.linalg.norm(self.ball[start:] - self.ball[start], axis=1) > BALL_MOVED_M
        return int(start + np.argmax(moved)) if moved.any() else len(self.rows)

    def _index(self, row: int) -> int:
        return int(np.searchsorted(self.rows, row))


@dataclass(frozen=True)
class Comparison:
    """kicklab's replay against SimSpark's recording of the same commands."""

    rows_compared: int  #: rows 0..first touch (or fall) - 1: the trace errors' window
    joint_rms_deg: float
    torso_height_rms_mm: float
    torso_lateral_rms_mm: float
    torso_yaw_rms_deg: float
    fell: tuple[bool, bool]  #: (kicklab, SimSpark)
    ball_end: tuple[tuple[float, float], tuple[float, float]]
    ball_distance: tuple[float, float]  #: from the ball's start to its end, m
    top_ball_speed: tuple[float, float]  #: m/s
    bounce_apexes: tuple[list[float], list[float]]  #: the first 3 apex heights, m
    rebound_speed: tuple[float, float]  #: back against a trainer-sent ball's velocity, m/s

    #: the fidelity targets of the trace errors (before ball contact)
    TARGETS = {"joint_rms_deg": 1.0, "torso_height_rms_mm": 2.0, "torso_lateral_rms_mm": 5.0,
               "torso_yaw_rms_deg": 2.0}

    def passes(self) -> dict[str, bool]:
        """Each trace target met or not, and whether kicklab falls as SimSpark does."""
        out = {k: getattr(self, k) <= limit for k, limit in self.TARGETS.items()}
        out["fell"] = self.fell[0] == self.fell[1]
        return out


# --- reading -----------------------------------------------------------------------------
def _number(path: Path, line: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise KicklabError(f"{path}: line {line}, column {column}: {text!r} is not a "
                           "number") from None
    if not math.isfinite(value):
        raise KicklabError(f"{path}: line {line}, column {column}: {text!r} is not a finite "
                           "number")
    return value


def _check_header(path: Path, header: list[str], spec: RobotSpec) -> list[int]:
    """The column of each spec joint in a command log's header; errors name the column."""
    effectors = [j.effector for j in spec.joints]
    if not header or header[0] != "cycle":
        raise KicklabError(f"{path}: line 1: the first column must be 'cycle', got "
                           f"{(header or [''])[0]!r}")
    for i, name in enumerate(header[1:], 2):
        if name not in effectors:
            what = "a column twice" if header.count(name) > 1 else "an extra column"
            hint = (f": robot {spec.name!r} has no effector {name!r}" if re.fullmatch(
                r"[lr](le|ae)\d|he\d", name) else " (not an effector name)")
            raise KicklabError(f"{path}: line 1, column {i} {name!r}: {what}{hint}")
        if header.count(name) > 1:
            raise KicklabError(f"{path}: line 1, column {i} {name!r}: a column twice")
    missing = [e for e in effectors if e not in header]
    if missing:
        raise KicklabError(f"{path}: line 1: missing column {missing[0]!r} (robot "
                           f"{spec.name!r} has {len(effectors)} effectors)")
    return [header.index(e) for e in effectors]


def read_commands(path: str | Path, robot: str = "naotoe") -> CommandLog:
    """A command log for ``robot``; a malformed file is a ``KicklabError`` naming the file,
    the line and the column."""
    path, spec = Path(path), get_robot(robot)
    rows = _csv_rows(path)
    columns = _check_header(path, rows[0] if rows else [], spec)
    out = []
    for line, row in enumerate(rows[1:], 2):
        if len(row) != len(rows[0]):
            raise KicklabError(f"{path}: line {line}: {len(row)} values, the header has "
                               f"{len(rows[0])}")
        if _number(path, line, "cycle", row[0]) != line - 2:
            raise KicklabError(f"{path}: line {line}, column cycle: expected cycle {line - 2}, "
                               f"got {row[0]!r}")
        out.append([_number(path, line, rows[0][c], row[c]) for c in columns])
    velocities = np.array(out, dtype=float).reshape(-1, len(spec.joints))
    return CommandLog(path, spec.name, velocities)


def _csv_rows(path: Path) -> list[list[str]]:
    try:
        with open(path, newline="") as fh:
            return [[cell.strip() for cell in row] for row in csv.reader(fh) if row]
    except OSError as e:
        raise KicklabError(f"cannot read {path}: {e.strerror or e}") from None
    except (UnicodeDecodeError, csv.Error) as e:
        raise KicklabError(f"{path}: not a CSV text file ({e})") from None


@dataclass
class Recording:
    """A SimSpark run file: its columns by name (blank cells NaN), phases and trainer
    commands by row."""

    path: Path
    rows: np.ndarray
    columns: dict[str, np.ndarray]
    phases: list[str]
    trainer: dict[int, str]

    @property
    def motion_rows(self) -> int:
        """How many rows the motion's command file answered."""
        return self.phases.count("motion")

    def ball_start(self) -> BallCommand:
        """The ball placement sent with the robot's move (row -53), or the protocol's."""
        for row in sorted(self.trainer):
            if row < 0 and (cmd := parse_ball_command(self.trainer[row])) is not None:
                return cmd
        return BallCommand(NO_BALL)

    def ball_commands(self) -> dict[int, BallCommand]:
        """Trainer ball commands sent with rows >= 0, by row."""
        found = {r: parse_ball_command(t) for r, t in self.trainer.items() if r >= 0}
        return {r: c for r, c in found.items() if c is not None}

    def trace(self, spec: RobotSpec) -> Trace:
        """Rows 0..500 as a ``Trace``."""
        keep = self.rows >= 0
        col = self.columns
        joints = np.stack([col[f"ang_{j.perceptor}"][keep] for j in spec.joints], axis=1)
        torso = np.stack([col[f"torso_{a}"][keep] for a in "xyz"], axis=1)
        ball = np.stack([col[f"ball_{a}"][keep] for a in "xyz"], axis=1)
        commands = self.ball_commands()
        return Trace(self.rows[keep].astype(int), joints, torso, col["torso_yaw_deg"][keep],
                     col["torso_R22"][keep], ball, {r + 2 for r in commands},
                     _last_velocity(commands), tuple(j.perceptor for j in spec.joints))


RUN_COLUMNS = ("cycle", "phase", "torso_x", "torso_y", "torso_z", "torso_yaw_deg",
               "torso_R22", "ball_x", "ball_y", "ball_z", "trainer")


def read_run(path: str | Path, robot: str = "naotoe") -> Recording:
    """A SimSpark run file; one missing a column kicklab compares is a ``KicklabError``."""
    path, spec = Path(path), get_robot(robot)
    rows = _csv_rows(path)
    header = rows[0] if rows else []
    needed = [*RUN_COLUMNS, *(f"ang_{j.perceptor}" for j in spec.joints),
              *(f"cmd_{j.effector}" for j in spec.joints)]
    missing = [c for c in needed if c not in header]
    if missing:
        raise KicklabError(f"{path}: not a SimSpark run file of robot {spec.name!r}: no "
                           f"column {missing[0]!r}")
    text = {"phase", "trainer"}
    body = [r + [""] * (len(header) - len(r)) for r in rows[1:]]
    columns = {}
    for i, name in enumerate(header):
        if name in text:
            continue
        cells = [r[i] for r in body]
        columns[name] = np.array([float(c) if c not in ("", "nan") else math.nan
                                  for c in cells]) if _numeric(cells) else np.array([])
    phase, trainer = header.index("phase"), header.index("trainer")
    cycles = columns["cycle"].astype(int)
    return Recording(path, cycles, columns, [r[phase] for r in body],
                     {int(c): r[trainer] for c, r in zip(cycles, body) if r[trainer]})


def _last_velocity(commands: dict[int, BallCommand]) -> tuple[float, float, float] | None:
    return commands[max(commands)].vel if commands else None


def _numeric(cells: list[str]) -> bool:
    try:
        for c in cells:
            if c:
                float(c)
    except ValueError:
        return False
    return True


def parse_ball_command(text: str) -> BallCommand | None:
    """The ``(ball (pos ...) (vel ...))`` part of a trainer command string, if any."""
    match = _BALL_COMMAND.search(text)
    if match is None:
        return None
    pos = tuple(float(v) for v in match.group(1).split())
    vel = tuple(float(v) for v in match.group(2).split()) if match.group(2) else (0.0,) * 3
    return BallCommand(pos, vel)


def check_same_motion(log: CommandLog, rec: Recording) -> None:
    """A ``KicklabError`` unless ``rec`` recorded exactly these commands (rows 0..N-1)."""
    spec = get_robot(log.robot)
    if len(log) > rec.motion_rows:
        raise KicklabError(f"{log.path}: line {rec.motion_rows + 2} (row {rec.motion_rows}) "
                           f"is beyond the recording {rec.path}: its motion has "
                           f"{rec.motion_rows} rows")
    start = int(np.searchsorted(rec.rows, 0))
    for j, joint in enumerate(spec.joints):
        sent = rec.columns[f"cmd_{joint.effector}"][start:start + len(log)]
        bad = np.flatnonzero(np.abs(sent - log.velocities[:, j]) > 1e-6)
        if bad.size:
            raise KicklabError(f"{rec.path} is not a recording of {log.path}: row {bad[0]} "
                               f"sent {joint.effector} = {sent[bad[0]]:g}, the log says "
                               f"{log.velocities[bad[0], j]:g}")
    if rec.motion_rows > len(log):
        raise KicklabError(f"{rec.path} is not a recording of {log.path}: its motion has "
                           f"{rec.motion_rows} rows, the log {len(log)}")


# --- replaying ---------------------------------------------------------------------------
def replay(log: CommandLog, ball: BallCommand = BallCommand(NO_BALL),
           ball_commands: dict[int, BallCommand] | None = None, physics=None,
           on_cycle: Callable[[object, int], None] | None = None) -> Trace:
    """Play ``log`` in a new world under SimSpark's protocol; rows 0..500 as a ``Trace``.
    ``on_cycle(world, row)`` sees the world after each row (e.g. to render it)."""
    from kicklab.simspark import SimSparkSession

    agent = SimSparkSession(log.robot, physics)
    try:
        return _play(agent, log, ball, ball_commands or {}, on_cycle)
    finally:
        agent.close()


def _play(agent, log: CommandLog, ball: BallCommand, commands: dict[int, BallCommand],
          on_cycle) -> Trace:
    world, effectors = agent.world, [j.effector for j in agent.spec.joints]
    agent.beam(*START_XY, 0.0)
    agent.move_ball(*ball.pos, velocity=ball.vel)
    zero = dict.fromkeys(effectors, 0.0)
    for _ in range(SETTLE_CYCLES):
        agent.step(zero)
    samples = [_sample(world)]
    for row in range(LAST_ROW):
        if row - 1 in commands:  # sent with row - 1, shows in row + 1
            agent.move_ball(*commands[row - 1].pos, velocity=commands[row - 1].vel)
        velocities = log.velocities[row] if row < len(log) else np.zeros(len(effectors))
        agent.step(dict(zip(effectors, velocities.tolist())))
        samples.append(_sample(world))
        if on_cycle is not None:
            on_cycle(world, row + 1)
    trace = _trace(samples, {r + 2 for r in commands})
    trace.ball_vel_cmd = _last_velocity(commands)
    trace.joint_names = tuple(j.perceptor for j in agent.spec.joints)
    return trace


def _sample(world) -> tuple:
    pos, rot = world.torso_pose()
    return (np.degrees(world.sensors.last_angles), pos, rot, world.ball_state()[0])


def _trace(samples: list[tuple], placed: set[int]) -> Trace:
    angles, pos, rot, ball = zip(*samples)
    rot = np.array(rot)
    yaw = np.degrees(np.arctan2(rot[:, 1, 1], rot[:, 0, 1]))  # heading of body +y
    return Trace(np.arange(len(samples)), np.array(angles), np.array(pos), yaw,
                 rot[:, 2, 2], np.array(ball), placed)


# --- comparing ---------------------------------------------------------------------------
def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a)))) if a.size else 0.0


def _yaw_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a - b + 180.0) % 360.0 - 180.0


def compare(sim: Trace, real: Trace) -> Comparison:
    """Trace errors before the recording's first ball touch (and before it falls: a fall's
    direction is compared by the outcome, not row by row), and both outcomes."""
    n = min(len(sim.rows), len(real.rows))
    fell = np.flatnonzero(real.fell)
    window = slice(0, min(real.first_touch(), int(fell[0]) if fell.size else n, n))
    start = real.ball[min(max(real.placed, default=0), n - 1)]
    sim_start = sim.ball[min(max(sim.placed, default=0), n - 1)]
    return Comparison(
        rows_compared=window.stop,
        joint_rms_deg=_rms(sim.joints_deg[window] - real.joints_deg[window]),
        torso_height_rms_mm=1e3 * _rms(sim.torso[window, 2] - real.torso[window, 2]),
        torso_lateral_rms_mm=1e3 * _rms(sim.torso[window, 1] - real.torso[window, 1]),
        torso_yaw_rms_deg=_rms(_yaw_difference(sim.torso_yaw_deg[window],
                                               real.torso_yaw_deg[window])),
        fell=(bool(sim.fell[:n].any()), bool(real.fell[:n].any())),
        ball_end=(tuple(sim.ball[n - 1, :2]), tuple(real.ball[n - 1, :2])),
        ball_distance=(float(np.linalg.norm(sim.ball[n - 1, :2] - sim_start[:2])),
                       float(np.linalg.norm(real.ball[n - 1, :2] - start[:2]))),
        top_ball_speed=(float(sim.ball_speeds()[:n].max()), float(real.ball_speeds()[:n].max())),
        bounce_apexes=(sim.bounce_apexes(), real.bounce_apexes()),
        rebound_speed=(sim.rebound_speed(), real.rebound_speed()))


def replay_log(commands: str | Path, run: str | Path | None = None, robot: str = "naotoe",
               ball: BallCommand | None = None, video: str | Path | None = None,
               physics=None) -> tuple[Trace, Trace | None]:
    """Read and replay a command log (checked against the recording ``run`` when given,
    whose ball placement and trainer commands it then uses, unless ``ball`` is given);
    with ``video`` also render it.  (kicklab's trace, the recording's or None)."""
    log = read_commands(commands, robot)
    rec = read_run(run, robot) if run is not None else None
    if rec is not None:
        check_same_motion(log, rec)
    start = ball or (rec.ball_start() if rec is not None else BallCommand(NO_BALL))
    moves = rec.ball_commands() if rec is not None else {}
    if video is None:
        sim = replay(log, start, moves, physics)
    else:
        sim = _replay_on_video(log, start, moves, physics, Path(video))
    return sim, (rec.trace(get_robot(robot)) if rec is not None else None)


def _replay_on_video(log: CommandLog, ball: BallCommand, moves: dict[int, BallCommand],
                     physics, path: Path) -> Trace:
    """``replay`` with every row rendered into an .mp4 video (side camera)."""
    from kicklab.render import FPS, Overlay, Renderer, VideoWriter

    renderer: list[Renderer] = []
    with VideoWriter(path, FPS) as out:
        def frame(world, row: int) -> None:
            if not renderer:
                renderer.append(Renderer(world, size=(640, 360), camera="side"))
            out.write(renderer[0].frame(Overlay(cycle=row, phase="replay",
                                                title=log.path.name)))

        return replay(log, ball, moves, physics, on_cycle=frame)
