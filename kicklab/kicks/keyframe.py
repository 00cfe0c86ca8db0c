"""Keyframe kicks: open-loop phases of (target angle, speed) per leg joint, from TOML.

A ``KeyframeKick`` holds each phase for a number of learning cycles.  A joint may also
carry a ``reach`` (deg per cm): its angle then moves with how far the ball lies ahead of the
torso, at the trigger, beyond the file's ``reach_ref`` -- the motion is still fixed once the
kick starts, but chosen for where the ball is, as RoboCup keyframe kicks are.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kicklab.errors import KicklabError
from kicklab.layout import ActionMap, obs_fields
from kicklab.robot import RobotSpec, get_robot
from kicklab.scenario import KICK_CYCLES

REACH_LIMIT = 0.10


@dataclass(frozen=True)
class Phase:
    """Hold these joint targets (rad) at these speeds (rad/s) for ``cycles`` cycles.

    ``reach`` (rad per m) moves a joint's target with the ball's offset ahead of
    ``KeyframeKick.reach_ref`` at the trigger."""

    cycles: int
    angles: dict[str, float]
    speeds: dict[str, float]
    reach: dict[str, float] = field(default_factory=dict)


class KeyframeKick:
    """An open-loop kick: a list of phases of leg-joint targets and speeds.

    With ``reach`` entries the schedule is fixed at the first learning cycle from
    the observed ball position (``ball_offset``); otherwise at ``reset``."""

    def __init__(self, name: str, robot: str, phases: list[Phase], description: str = "",
                 reach_ref: float | None = None, leg: str = "right") -> None:
        self.name, self.robot, self.phases = name, robot, phases
        self.leg = leg  #: the kicking leg ("left": made by ``kicklab mirror``)
        self.description, self.reach_ref = description, reach_ref
        self.adaptive = any(p.reach for p in phases)
        if self.adaptive and reach_ref is None:
            raise ValueError("a keyframe kick with reach entries needs reach_ref")
        spec = get_robot(robot)
        self._ball_forward = obs_fields(spec)["ball"].start + 1  # torso frame: +y forward
        self._schedule: list[np.ndarray] = []
        self._actions: ActionMap | None = None

    def reset(self, actions: ActionMap) -> None:
        """Precompute the action of every learning cycle for this action map."""
        self._actions = actions
        self._schedule = self.schedule(0.0)

    def ball_offset(self, obs: np.ndarray) -> float:
        """How far (m) the ball lies ahead of the torso beyond ``reach_ref``, within the limit."""
        ahead = float(obs[self._ball_forward]) - (self.reach_ref or 0.0)
        return float(np.clip(ahead, -REACH_LIMIT, REACH_LIMIT))

    def schedule(self, offset: float) -> list[np.ndarray]:
        """The action of every learning cycle for a ball ``offset`` m beyond ``reach_ref``."""
        actions = self._actions
        if actions is None:
            raise RuntimeError("KeyframeKick.reset(actions) must be called first")
        spec = get_robot(self.robot)
        joints = [spec.joints[i] for i in actions.index]
        angles, speeds = actions.start.copy(), actions.max_speed.copy()
        out: list[np.ndarray] = []
        for phase in self.phases:
            for k, j in enumerate(joints):
                eff = j.effector
                if eff in phase.angles:
                    a = phase.angles[eff] + phase.reach.get(eff, 0.0) * offset
                    angles[k] = min(max(a, j.lower), j.upper)
                speeds[k] = phase.speeds.get(eff, speeds[k])
            out += [actions.encode(angles, speeds)] * phase.cycles
        while len(out) < KICK_CYCLES:
            out.append(out[-1] if out else actions.encode(angles, speeds))
        return out

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """This cycle's action; an adaptive kick fixes its schedule from ``obs`` at cycle 0."""
        if self._actions is None:
            raise RuntimeError("KeyframeKick.reset(actions) must be called first")
        if cycle == 0 and self.adaptive:
            self._schedule = self.schedule(self.ball_offset(obs))
        return self._schedule[min(cycle, len(self._schedule) - 1)]


# --- the keyframe file format ------------------------------------------------------------
def _fail(path: Path, where: str, why: str) -> KicklabError:
    return KicklabError(f"{path.name}: {where}: {why}")


def _number(path: Path, where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, where, f"must be a number, got {value!r}")
    return float(value)


#: the largest |reach| a keyframe file may give, deg per cm
MAX_REACH = 10.0


def _parse_joint(path: Path, where: str, spec: RobotSpec, eff: str,
                 entry) -> tuple[float, float, float]:
    try:
        joint = spec.joint(eff)
    except KeyError:
        legs = ", ".join(j.effector for j in spec.leg_joints)
        raise _fail(path, where, f"unknown leg joint {eff!r}; valid: {legs}") from None
    if joint.group != "leg":
        raise _fail(path, where, f"{eff!r} is not a leg joint")
    if not isinstance(entry, dict) or set(entry) - {"angle", "speed", "reach"} \
            or "angle" not in entry:
        raise _fail(path, where, "must be a table {angle = deg, speed = rad/s, "
                    "reach = deg/cm (optional)}")
    angle = _number(path, f"{where}.angle", entry["angle"])
    if not joint.lower_deg <= angle <= joint.upper_deg:
        raise _fail(path, f"{where}.angle", f"{angle} outside the joint range "
                    f"{joint.lower_deg:g}..{joint.upper_deg:g} deg")
    speed = _number(path, f"{where}.speed", entry.get("speed", joint.max_speed))
    if not 0 < speed <= joint.max_speed + 1e-9:
        raise _fail(path, f"{where}.speed", f"{speed} outside 0..{joint.max_speed:.4f} rad/s")
    reach = _number(path, f"{where}.reach", entry.get("reach", 0.0))
    if abs(reach) > MAX_REACH:
        raise _fail(path, f"{where}.reach", f"{reach} outside -{MAX_REACH:g}..{MAX_REACH:g} "
                    "deg per cm")
    return math.radians(angle), speed, math.radians(reach) * 100.0  # rad per m


def _parse_phase(path: Path, i: int, spec: RobotSpec, raw) -> Phase:
    where = f"phase[{i}]"
    if not isinstance(raw, dict) or set(raw) - {"cycles", "joints"}:
        raise _fail(path, where, "must have exactly the keys 'cycles' and 'joints'")
    if "cycles" not in raw:
        raise _fail(path, where, "missing field 'cycles'")
    cycles = raw["cycles"]
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise _fail(path, f"{where}.cycles", f"must be a positive integer, got {cycles!r}")
    joints = raw.get("joints", {})
    if not isinstance(joints, dict):
        raise _fail(path, f"{where}.joints", "must be a table of joints")
    angles, speeds, reach = {}, {}, {}
    for eff, entry in joints.items():
        angles[eff], speeds[eff], r = _parse_joint(path, f"{where}.joints.{eff}", spec, eff,
                                                   entry)
        if r:
            reach[eff] = r
    return Phase(cycles, angles, speeds, reach)


def read_keyframe(path: str | Path) -> KeyframeKick:
    """Load and validate a keyframe kick file; errors name the file and the field."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except OSError as exc:
        raise KicklabError(f"cannot read kick file {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise KicklabError(f"{path}: not a kick file: a keyframe kick is TOML text, a trained "
                           "kick a file ending in .kick (or an SB3 .zip)") from None
    except tomllib.TOMLDecodeError as exc:
        raise KicklabError(f"{path.name}: not valid TOML: {exc}") from None
    return keyframe_from_raw(path, raw)


def keyframe_from_raw(path: Path, raw: dict) -> KeyframeKick:
    """The keyframe kick of a parsed kick file (named ``path`` in errors), validated."""
    for key in ("name", "robot", "phase"):
        if key not in raw:
            raise _fail(path, key, "missing field")
    unknown = set(raw) - {"name", "robot", "description", "phase", "made_by", "reach_ref",
                          "world", "leg"}
    if unknown:
        raise _fail(path, sorted(unknown)[0], "unknown field")
    spec = get_robot(str(raw["robot"]))
    if not isinstance(raw["phase"], list) or not raw["phase"]:
        raise _fail(path, "phase", "must be a non-empty array of tables [[phase]]")
    phases = [_parse_phase(path, i, spec, p) for i, p in enumerate(raw["phase"])]
    total = sum(p.cycles for p in phases)
    if total > KICK_CYCLES:
        raise _fail(path, "phase", f"phases last {total} cycles; a kick has {KICK_CYCLES}")
    reach_ref = raw.get("reach_ref")
    if reach_ref is not None:
        reach_ref = _number(path, "reach_ref", reach_ref)
        if not 0.0 < reach_ref < 1.0:
            raise _fail(path, "reach_ref", f"{reach_ref} m outside 0..1 m ahead of the torso")
    if any(p.reach for p in phases) and reach_ref is None:
        raise _fail(path, "reach_ref", "missing field (needed by the joints' reach entries: the "
                    "ball's distance ahead of the torso, m, at which the angles apply as written)")
    leg = raw.get("leg", "right")
    if leg not in ("right", "left"):
        raise _fail(path, "leg", f"{leg!r}: must be \"right\" or \"left\"")
    return KeyframeKick(str(raw["name"]), spec.name, phases, str(raw.get("description", "")),
                        reach_ref, leg)
