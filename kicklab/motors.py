"""SimSpark hinge effectors (hingeeffector.cpp), their ODE stops, the angle controller.

A command is a target angular velocity per joint that persists until the next
command, clamped to the joint's max speed, realized with at most 10 N*m.  A
command is applied ``command_delay`` cycles after it is given: SimSpark's
pipeline is ``command_delay = 1``, so a command answering percept k first shows
in percept k + 2 (40 ms).  ``0`` applies it to the very next step (k + 1).

The stops are ODE's hinge limits as SimSpark sets them (stop ERP 0.8, bounce 1, stop CFM
1e-8): checked at the start of a step, a joint at or past a stop is driven back inside at
the larger of 0.8 x its overshoot per step and its approach speed (bounce 1), with no force
bound; between stops the joint is free.  Bullet's own limit constraint is switched off
(it holds a joint pinned, and flips it when hit hard).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from kicklab.robot import MAX_TORQUE, RobotSpec

STOP_ERP = 0.8  #: SimSpark's setStopERP
STOP_BOUNCE = 1.0  #: SimSpark's setBounce at the stops
#: N*m: an ODE stop is a constraint without a force bound; this bound is far above what
#: the motors (10 N*m) or a kick's contacts ask of a stop in one cycle
STOP_TORQUE = 1000.0


class JointStops:
    """ODE's hinge stops with SimSpark's settings, applied once per 20 ms step."""

    def __init__(self, spec: RobotSpec, dt: float, erp: float = STOP_ERP,
                 bounce: float = STOP_BOUNCE, enabled: bool = True) -> None:
        """``enabled`` False: no stops here (Bullet's own limits act instead)."""
        self.enabled = enabled
        self.lower = np.array([j.lower for j in spec.joints])
        self.upper = np.array([j.upper for j in spec.joints])
        self.gain, self.bounce = erp / dt, bounce
        self._free = [MAX_TORQUE] * len(spec.joints)

    def apply(self, motor: np.ndarray, angles: np.ndarray | None,
              rates: np.ndarray | None) -> tuple[np.ndarray, list[float]]:
        """Velocity targets and force bounds for this step: the motor's, except at a stop.

        At a stop the joint returns at ``c`` = max(ERP x overshoot / dt, bounce x approach
        speed); a motor that already drives it back faster keeps its own target and torque.
        """
        if angles is None or not self.enabled:
            return motor, self._free
        high, low = angles >= self.upper, angles <= self.lower
        if not (high.any() or low.any()):
            return motor, self._free
        c_high = np.maximum(self.gain * (angles - self.upper), self.bounce * np.maximum(rates, 0.0))
        c_low = np.maximum(self.gain * (self.lower - angles), self.bounce * np.maximum(-rates, 0.0))
        back_high, back_low = high & (motor > -c_high), low & (motor < c_low)
        targets = np.where(back_high, -c_high, np.where(back_low, c_low, motor))
        forces = np.where(back_high | back_low, STOP_TORQUE, MAX_TORQUE).tolist()
        return targets, forces


class HingeMotors:
    """Persistent, clamped, delayed velocity targets for every hinge of one robot."""

    def __init__(self, spec: RobotSpec, command_delay: int = 1) -> None:
        if command_delay < 0:
            raise ValueError("command_delay must be >= 0")
        self.delay = command_delay
        self.max_speed = np.array([j.max_speed for j in spec.joints])
        self.lower = np.array([j.lower for j in spec.joints])
        self.upper = np.array([j.upper for j in spec.joints])
        self._min_speed = -self.max_speed
        self.forces = [MAX_TORQUE] * len(spec.joints)
        self.velocity = np.zeros(len(spec.joints))
        self._queue: deque[tuple[int, np.ndarray]] = deque()
        self._tick = 0  #: cycles realized so far

    def reset(self, hold: bool = True) -> None:
        """Forget queued commands; with ``hold`` every target velocity becomes 0."""
        self._queue.clear()
        self._tick = 0
        if hold:
            self.velocity[:] = 0.0

    def snapshot(self) -> tuple:
        """The motors' state (targets, queued commands, tick), for ``restore``."""
        return self.velocity.copy(), [(due, cmd.copy()) for due, cmd in self._queue], self._tick

    def restore(self, snap: tuple) -> None:
        """Return to a state taken by ``snapshot``."""
        velocity, queue, self._tick = snap
        self.velocity[:] = velocity
        self._queue = deque((due, cmd.copy()) for due, cmd in queue)

    def command(self, velocity: np.ndarray) -> None:
        """Give this cycle's command: target velocities (rad/s; NaN = no message)."""
        due = self._tick + 1 + self.delay
        self._queue.append((due, np.asarray(velocity, dtype=float)))

    def realize(self, angles: np.ndarray | None) -> np.ndarray:
        """Start of a cycle: apply the commands now due; return the target velocities.

        A joint takes a new value only while its angle is strictly inside its
        limits (SimSpark's rule); otherwise its previous velocity stays.
        """
        self._tick += 1
        queue = self._queue
        while queue and queue[0][0] <= self._tick:
            cmd = queue.popleft()[1]
            ok = cmd == cmd  # not NaN
            if angles is not None:
                ok &= (angles > self.lower) & (angles < self.upper)
            np.copyto(self.velocity, self._clip(cmd), where=ok)
        return self.velocity

    def _clip(self, cmd: np.ndarray) -> np.ndarray:
        # np.clip's result, without its dispatch overhead (this runs every cycle)
        return np.minimum(np.maximum(cmd, self._min_speed), self.max_speed)

    def in_flight(self) -> np.ndarray:
        """Velocity summed over the cycles that run before a command given now takes effect."""
        total = None
        last = self.velocity.copy()
        step = self._tick + 1
        for due, cmd in self._queue:
            if due > step:
                total = last * (due - step) if total is None else total + last * (due - step)
            step = max(step, due)
            np.copyto(last, self._clip(cmd), where=cmd == cmd)
        n = self._tick + 1 + self.delay - step
        rest = last * n if n > 0 else np.zeros_like(last)
        return rest if total is None else total + rest


def angle_controller(target: np.ndarray, max_speed: np.ndarray, perceived: np.ndarray,
                     in_flight: np.ndarray, dt: float, gain: float = 1.0) -> np.ndarray:
    """Velocity that moves each joint toward ``target`` at most at ``max_speed`` (rad/s).

    ``in_flight`` (rad/s summed over the queued cycles) predicts where the joint
    will be when this command starts acting, compensating the pipeline delay.
    """
    predicted = perceived + in_flight * dt
    v = gain * (target - predicted) / dt
    return np.minimum(np.maximum(v, -max_speed), max_speed)  # np.clip, without its overhead
