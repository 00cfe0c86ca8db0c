"""A team-level 2D game on SimSpark's field, played from one ball contact to the next.

Two teams of kinematic players (a goalkeeper and field players in a formation that follows
the ball; the team that kicked last pushed upfield) play two halves on the 30 x 20 m field.

1. **Race.**  Every player's time to the ball is its wait (busy kicking or getting up) plus
   distance / walk speed plus a reaction; the earliest takes the ball (a goalkeeper only
   inside its penalty area).  At a restart (kick-off, kick-in, goal kick, corner) only the
   restarting team goes (the others keep the free-kick distance).
2. **Choice.**  Shoot (``SHOT_AIM`` of the way to the post away from the goalkeeper) when the
   goal is within the kick's median distance plus ``shot_margin``; else pass to the
   team-mate furthest upfield that is ahead, in range and free; else kick upfield into space
   (of seven directions within 45 deg of the goal's, the landing point furthest from the
   opponents) if no opponent can reach the ball before the kick leaves the foot (always at
   a restart: kick-off, kick-in, goal kick, corner); else dribble towards the goal (up to
   ``dribble_m``, stopping where an opponent would meet the ball).
3. **Aim.**  A straight kick turns around the ball to face its target (less the kick's mean
   ball direction, which the team knows); a multi-directional kick picks direction and
   distance within its trained band and turns only for what lies outside it.  The player
   turns on its way to the ball (at ``approach_turn`` of its turning speed while walking),
   so only the turn its approach did not cover is left at the ball.
4. **Line-up and contest.**  The ball leaves the foot after the turn left, the kick's fine
   line-up time (from its kickable area) and its contact cycles.  If an opponent reaches
   the ball before that, the kick gets off with the chance of the share of the line-up
   done when it came; else the two duel: the winner (the first to arrive, more likely the
   larger its head start, for sure from ``duel_lead_s``) walks the ball ``scramble_m``
   upfield and stays at it, the loser is held up.
5. **Kick.**  A record of the kick is drawn (``KickModel.draw``) and turned into the field
   frame; the kicker is busy for the kick's cycles, plus the get-up time if it fell.
6. **Roll.**  The ball rolls along a straight line with SimSpark's roll-out law
   (s(t) = D (1 - exp(-t / tau))).  The first player (either team, not the kicker) that can
   be at a point of the path in time stops it there: a field player once the ball is
   slower than ``block_speed``, a goalkeeper at any speed but only within its dive reach
   of where it stands.  A ball wholly past the goal line between the posts is a goal
   (kick-off for the other team); past a side line, a kick-in for the other team where it
   left; past a goal line elsewhere, a goal kick for the defenders or, if a defender
   kicked it out, a corner for the attackers.

Everything random comes from one generator seeded by the game's seed and is drawn by role
(left team, right team), so a game is a function of its seed and its two teams' kicks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kicklab.duel.kickmodel import KickModel
from kicklab.duel.params import GameParams

#: salt of a game's generator (with its seed)
GAME_KEY = 0x67616D65
#: points of a kick's path where players may stop the ball: fractions of its way
FRACTIONS = np.array([0.03, 0.08, 0.15, 0.25, 0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.93, 0.99])
#: the goalkeeper's place (team frame: own goal at x = -15)
KEEPER_SLOT = (-14.2, 0.0)
#: field players' places with the ball at the centre (team frame: attacking +x), in the
#: order a team of fewer than 11 fills them and team A's kick is handed out
FIELD_SLOTS = ((-3.0, 0.0), (-9.0, 0.0), (-1.0, 5.0), (-1.0, -5.0), (-6.0, 4.0), (-6.0, -4.0),
               (-10.0, 5.5), (-10.0, -5.5), (-2.0, 2.0), (-2.0, -2.0))
#: a chasing player waits this far behind the ball (towards its own goal), m
CHASE_BEHIND = 0.3
#: the first part of a kick's way no player blocks (the duel at the ball covers it), m
CLEAR = 0.5
#: the field players of the team that kicked last move this much further upfield, m
ATTACK_PUSH = 4.0
#: the directions a player kicks upfield into, relative to the goal, deg
UPFIELD_DEG = np.array([-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0])
#: a shot aims this share of the way from the goal's centre to a post
SHOT_AIM = 0.6
#: how far the formation follows the ball (x, y)
SHIFT = (0.7, 0.4)
#: a pass goes to a team-mate at least this far ahead, with no opponent this close, m
PASS_AHEAD, PASS_FREE = 2.0, 1.5


def slots(players: int) -> tuple[np.ndarray, np.ndarray]:
    """(places (P, 2), goalkeeper mask) of a team: a goalkeeper from 2 players on."""
    if players == 1:
        return np.array(FIELD_SLOTS[:1]), np.zeros(1, dtype=bool)
    places = np.array([KEEPER_SLOT, *FIELD_SLOTS[:players - 1]])
    return places, np.arange(players) == 0


def team_kicks(players: int, first: int, rest: int, n_first: int | None = None
               ) -> tuple[int, ...]:
    """Per player, its kick: ``first`` for ``n_first`` players (field players in
    ``FIELD_SLOTS`` order, the goalkeeper last; all if None), ``rest`` for the others."""
    n_first = players if n_first is None else n_first
    order = list(range(1, players)) + [0] if players > 1 else [0]
    out = [rest] * players
    for i in order[:n_first]:
        out[i] = first
    return tuple(out)


@dataclass
class GameResult:
    """One game, per team (index 0: the team that starts on the left and kicks off)."""

    seed: int
    goals: list[int] = field(default_factory=lambda: [0, 0])
    kicks: list[int] = field(default_factory=lambda: [0, 0])
    shots: list[int] = field(default_factory=lambda: [0, 0])
    falls: list[int] = field(default_factory=lambda: [0, 0])
    contests: int = 0
    goal_y: list[float] = field(default_factory=list)  #: y where each goal crossed the line
    trace: list[tuple[float, float, float]] = field(default_factory=list)  #: (t, x, y) rests


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class Game:
    """One game between two teams, each a tuple of kick indices into ``models``."""

    def __init__(self, seed: int, teams: Sequence[Sequence[int]], models: Sequence[KickModel],
                 params: GameParams | None = None) -> None:
        self.p = params or GameParams()
        self.models = models
        self.kick_of = np.array([list(t) for t in teams], dtype=int)
        base, keeper = slots(self.p.players)
        self.base, self.keeper = base, np.broadcast_to(keeper, self.kick_of.shape)
        self.rng = np.random.default_rng([seed, GAME_KEY])
        self.result = GameResult(seed)
        self.t, self.half = 0.0, 0
        self.ball = np.zeros(2)
        self.pos = np.zeros((2, self.p.players, 2))
        self.heading = np.zeros((2, self.p.players))
        self.busy = np.zeros((2, self.p.players))
        self.restart: int | None = None
        self.attacking: int | None = None  #: the team that kicked last (pushes up)

    # --- geometry ------------------------------------------------------------------------
    def sign(self, team: int) -> float:
        """+1 if ``team`` attacks +x now (team 0 in the first half), else -1."""
        return 1.0 if (team == 0) == (self.half == 0) else -1.0

    @property
    def half_end(self) -> float:
        """When the current half ends, s."""
        return self.p.seconds * (self.half + 1) / 2

    def formation(self, ball: np.ndarray) -> np.ndarray:
        """Every player's place for a ball at ``ball``, (2, P, 2)."""
        p, out = self.p, np.empty_like(self.pos)
        for team in (0, 1):
            s = self.sign(team)
            place = self.base + np.array(SHIFT) * (s * ball)
            if team == self.attacking:
                place[:, 0] += ATTACK_PUSH
            place[:, 0] = np.clip(place[:, 0], -p.field_x + p.penalty_x, p.field_x - 0.5)
            place[:, 1] = np.clip(place[:, 1], -p.field_y + 0.5, p.field_y - 0.5)
            keep = self.keeper[team]
            place[keep] = (KEEPER_SLOT[0], float(np.clip(0.3 * s * ball[1], -0.8, 0.8)))
            out[team] = s * place
        return out

    def in_own_box(self, team: int, point: np.ndarray) -> bool:
        """Whether ``point`` lies in ``team``'s own penalty area."""
        x = self.sign(team) * point[0]
        return x < -(self.p.field_x - self.p.penalty_x) and abs(point[1]) < self.p.penalty_y

    def reach(self, point: np.ndarray) -> np.ndarray:
        """Every player's time to ``point`` from now, (2, P) s (inf: a goalkeeper outside
        its area)."""
        d = np.hypot(*(self.pos - point).transpose(2, 0, 1))
        t = np.maximum(self.busy - self.t, 0) + d / self.p.walk_speed + self.p.react_s * (d > .05)
        for team in (0, 1):
            if not self.in_own_box(team, point):
                t[team][self.keeper[team]] = np.inf
        return t

    # --- moving --------------------------------------------------------------------------
    def advance(self, until: float, point: np.ndarray) -> None:
        """Move every player for the time up to ``until``: each team's nearest field player
        towards ``point``, the others to their places."""
        target = self.formation(point)
        d = np.hypot(*(self.pos - point).transpose(2, 0, 1))
        d[self.keeper] = np.inf
        for team in (0, 1):
            target[team, int(np.argmin(d[team]))] = point - (self.sign(team) * CHASE_BEHIND, 0)
        free = np.clip(until - np.maximum(self.busy, self.t), 0, None)
        delta = target - self.pos
        dist = np.hypot(delta[..., 0], delta[..., 1])
        step = np.minimum(dist, self.p.walk_speed * free)
        moved = dist > 1e-9
        scale = np.where(moved, step / np.where(moved, dist, 1), 0)
        self.pos += delta * scale[..., None]
        self.heading = np.where(moved & (step > 0), np.arctan2(delta[..., 1], delta[..., 0]),
                                self.heading)

    def kickoff(self, team: int) -> None:
        """Ball to the centre, players to their places, ``team`` to kick off."""
        self.ball, self.attacking = np.zeros(2), None
        self.pos = self.formation(self.ball)
        self.heading = np.array([[0.0 if self.sign(k) > 0 else math.pi] * self.p.players
                                 for k in (0, 1)])
        self.restart = team

    # --- one ball contact ----------------------------------------------------------------
    def possessor(self) -> tuple[int, int, float]:
        """(team, player, arrival time) of the player who takes the ball next."""
        r = self.reach(self.ball)
        if self.restart is not None:
            team = self.restart
        else:
            a, b = r.min(axis=1)
            team = int(b < a) if a != b else int(self.rng.random() < 0.5)
        i = int(np.argmin(r[team]))
        return team, i, self.t + float(r[team, i])

    def choose(self, team: int, i: int, model: KickModel) -> tuple[np.ndarray, float, bool]:
        """(target point, wanted distance, is a shot) of a player at the ball."""
        s = self.sign(team)
        goal = np.array([s * self.p.field_x, 0.0])
        to_goal = float(np.hypot(*(goal - self.ball)))
        if to_goal <= model.shot_range:
            return self.shot_point(team), to_goal + 1.0, True
        mates = self.pos[team]
        gap = np.hypot(*(mates - self.ball).T)
        opp = self.pos[1 - team]
        free = np.hypot(*(mates[:, None] - opp[None]).transpose(2, 0, 1)).min(axis=1) > PASS_FREE
        ok = (s * (mates[:, 0] - self.ball[0]) >= PASS_AHEAD) & (gap >= 3.0) & free \
            & (gap <= model.shot_range) & ~self.keeper[team] & (np.arange(len(mates)) != i)
        if ok.any():
            j = int(np.argmax(np.where(ok, s * mates[:, 0], -np.inf)))
            return mates[j].copy(), float(gap[j]), False
        return goal, 0.0, False  # no shot, no pass

    def dribble(self, team: int, i: int, t_arr: float, goal: np.ndarray) -> None:
        """Walk the ball towards ``goal`` for up to ``dribble_m``, stopping where the nearest
        opponent would meet it."""
        p = self.p
        way = goal - self.ball
        n = way / max(float(np.hypot(*way)), 1e-9)
        steps = np.linspace(0.25, p.dribble_m, 8)
        pts = self.ball + steps[:, None] * n
        t_at = t_arr + steps / p.dribble_speed
        self.t = t_arr
        opp = np.array([self.reach(q)[1 - team].min() for q in pts]) + t_arr
        if t_at[0] > self.half_end:
            self.advance(self.half_end, self.ball)
            self.t = self.half_end
            return
        free = (opp > t_at) & (t_at <= self.half_end)
        k = len(free) - 1 if free.all() else int(np.argmin(free)) - 1  # last of the free run
        if k < 0:
            return self.scramble(team, i, t_arr)
        self.advance(t_at[k], pts[k])
        self.ball = pts[k].copy()
        self.pos[team, i] = self.ball - n * CHASE_BEHIND
        self.t = float(t_at[k])
        self.attacking = team
        self.result.trace.append((self.t, float(self.ball[0]), float(self.ball[1])))

    def space(self, team: int, goal: np.ndarray, length: float) -> np.ndarray:
        """Where to kick upfield: of the points ``length`` away towards the goal +-45 deg, the
        one on the field furthest from every opponent."""
        p = self.p
        ahead = math.atan2(*(goal - self.ball)[::-1])
        a = ahead + np.radians(UPFIELD_DEG)
        pts = self.ball + length * np.stack([np.cos(a), np.sin(a)], axis=1)
        on = (np.abs(pts[:, 0]) < p.field_x - .5) & (np.abs(pts[:, 1]) < p.field_y - .5)
        gap = np.hypot(*(pts[:, None] - self.pos[1 - team][None]).transpose(2, 0, 1)).min(axis=1)
        return pts[int(np.argmax(np.where(on, gap, -np.inf)))] if on.any() else goal

    def shot_point(self, team: int) -> np.ndarray:
        """Where a shot aims: ``SHOT_AIM`` of the way from the goal's centre to the post away
        from the opponents' goalkeeper (either side when it stands in the middle)."""
        keeper = self.pos[1 - team][self.keeper[1 - team]]
        y = float(keeper[0, 1]) if len(keeper) else 0.0
        coin = 1.0 if self.rng.random() < .5 else -1.0
        side = -math.copysign(1.0, y) if abs(y) > 0.05 else coin
        return np.array([self.sign(team) * self.p.field_x, side * SHOT_AIM * self.p.goal_half])

    def aim(self, team: int, i: int, model: KickModel, target: np.ndarray, dist: float
            ) -> tuple[float, tuple[float, float] | None, float]:
        """(kick heading, desired (deg, m) or None, turning time s) towards ``target``: the
        player turns around the ball while it walks to it (an omni walk curving onto the
        kick's line), so only the turn its approach walk did not cover is left."""
        away = self.ball - self.pos[team, i]
        gap = float(np.hypot(*away))
        approach = math.atan2(away[1], away[0]) if gap > .05 else self.heading[team, i]
        want = math.atan2(*(target - self.ball)[::-1])
        rel = math.degrees(_wrap(want - approach))
        walk = gap / self.p.walk_speed
        if not model.multidir:
            return want - model.offset, None, self.turn_left(abs(rel), walk)
        c = float(np.clip(rel, *model.directions))
        desired = (c, float(np.clip(dist, *model.distances)))
        return want - math.radians(c), desired, self.turn_left(abs(rel - c), walk)

    def turn_left(self, turn_deg: float, walk_s: float) -> float:
        """Turning time left at the ball, s: a turn of ``turn_deg`` less what ``walk_s`` of
        approach covered (``approach_turn`` of the turning speed while walking)."""
        return max(0.0, turn_deg / self.p.turn_speed_deg - self.p.approach_turn * walk_s)

    def step(self) -> None:
        """Play from now to the next ball contact (or the end of the half)."""
        team, i, t_arr = self.possessor()
        model = self.models[self.kick_of[team, i]]
        target, dist, shot = self.choose(team, i, model)
        if not shot and dist <= 0:  # no shot, no pass: kick upfield into space, or dribble
            goal = np.array([self.sign(team) * self.p.field_x, 0.0])
            target, dist = self.upfield(team, model)
            if self.restart is None and self.opponent_at(team) < self.leave_time(
                    team, i, model, t_arr, target, dist):
                return self.dribble(team, i, t_arr, goal)
        heading, desired, turn_s = self.aim(team, i, model, target, dist)
        t_leave = t_arr + turn_s + model.align_s + self.p.contact_s
        if t_leave > self.half_end:
            self.advance(self.half_end, self.ball)
            self.t = self.half_end
            return
        if self.restart is None:
            t_opp = self.opponent_at(team)
            if self.rng.random() >= self.kick_chance(t_arr, t_opp, t_leave):
                return self.scramble(team, i, max(t_arr, t_opp))
        self.restart = None
        self.advance(t_leave, self.ball)
        self.t = t_leave
        self.kick(team, i, model, heading, desired, shot)

    def upfield(self, team: int, model: KickModel) -> tuple[np.ndarray, float]:
        """(target, wanted distance) of a kick upfield into space (``space``)."""
        goal = np.array([self.sign(team) * self.p.field_x, 0.0])
        to_goal = float(np.hypot(*(goal - self.ball)))
        return self.space(team, goal, model.shot_range - self.p.shot_margin), \
            min(to_goal, model.shot_range)

    def leave_time(self, team: int, i: int, model: KickModel, t_arr: float,
                   target: np.ndarray, dist: float) -> float:
        """When the ball would leave the foot of player ``i`` arriving at ``t_arr`` and
        kicking towards ``target``, s."""
        return t_arr + self.aim(team, i, model, target, dist)[2] + model.align_s \
            + self.p.contact_s

    def opponent_at(self, team: int) -> float:
        """When the first of ``team``'s opponents can be at the ball, s."""
        return self.t + float(self.reach(self.ball)[1 - team].min())

    @staticmethod
    def kick_chance(t_arr: float, t_opp: float, t_leave: float) -> float:
        """The chance that the kick gets off when the nearest opponent arrives at ``t_opp``:
        the share of the line-up (arrival to ball leaving) done by then."""
        if t_opp >= t_leave:
            return 1.0
        return max(0.0, (t_opp - t_arr) / (t_leave - t_arr))

    def scramble(self, team: int, i: int, when: float) -> None:
        """A contested ball at ``when``: the first to arrive (``team``'s player ``i``) wins the
        duel with chance 1/2 + its head start / (2 ``duel_lead_s``); the winner walks the ball
        about a metre upfield and stays at it, the loser is held up for twice ``scramble_s``."""
        p = self.p
        self.advance(when, self.ball)
        r = self.reach(self.ball)
        j = int(np.argmin(r[1 - team]))
        lead = float(r[1 - team, j] - r[team, i])
        first_wins = self.rng.random() < min(1.0, 0.5 + max(lead, 0.0) / (2 * p.duel_lead_s))
        winner, loser = ((team, i), (1 - team, j)) if first_wins else ((1 - team, j), (team, i))
        angle = self.rng.uniform(-math.pi / 4, math.pi / 4)
        way = self.sign(winner[0]) * np.array([math.cos(angle), math.sin(angle)])
        self.ball = np.clip(self.ball + p.scramble_m * way, [-p.field_x + .1, -p.field_y + .1],
                            [p.field_x - .1, p.field_y - .1])
        self.pos[winner] = self.ball - CHASE_BEHIND * way
        self.heading[winner] = math.atan2(way[1], way[0])
        self.busy[loser] = when + 2 * p.scramble_s
        self.busy[winner] = when + p.scramble_s
        self.t = when + p.scramble_s
        self.attacking = winner[0]
        self.result.contests += 1

    def kick(self, team: int, i: int, model: KickModel, heading: float,
             desired: tuple[float, float] | None, shot: bool) -> None:
        """Player ``i`` of ``team`` kicks now; the ball rolls until stopped, out or in."""
        end, fell = model.draw(self.rng, desired)
        c, s = math.cos(heading), math.sin(heading)
        disp = np.array([c * end[0] - s * end[1], s * end[0] + c * end[1]])
        res = self.result
        self.attacking = team
        res.kicks[team] += 1
        res.shots[team] += int(shot)
        res.falls[team] += int(fell)
        self.busy[team, i] = self.t - self.p.contact_s + self.p.kick_busy_s \
            + (self.p.getup_s if fell else 0.0)
        self.heading[team, i] = heading
        frac, dt = self.stopped_at(team, i, disp)
        self.land(team, disp, frac, dt)

    def stopped_at(self, team: int, i: int, disp: np.ndarray) -> tuple[float, float]:
        """(fraction of its way, time s) where the kicked ball stops: at the first path
        point a player (not the kicker) reaches in time, where the ball is slow enough for a
        field player to stop (any speed for a goalkeeper), else at its end."""
        p, dist = self.p, float(np.hypot(*disp))
        rest = p.roll_tau * math.log(1.0 + dist / 0.02)
        if dist < 0.3:
            return 1.0, rest
        times = -p.roll_tau * np.log1p(-FRACTIONS)
        pts = self.ball + FRACTIONS[:, None] * disp
        inside = (np.abs(pts[:, 0]) <= p.field_x) & (np.abs(pts[:, 1]) <= p.field_y) \
            & (FRACTIONS * dist >= CLEAR)
        pos = self.pos.reshape(-1, 2)
        radius = np.where(self.keeper.reshape(-1), p.keeper_reach, p.body_radius)
        gap = np.clip(np.hypot(*(pos[:, None] - pts[None]).transpose(2, 0, 1)) - radius[:, None],
                      0, None)
        wait = np.maximum(self.busy.reshape(-1) - self.t, 0)[:, None]
        arrive = wait + np.where(gap > 0, gap / p.walk_speed + p.react_s, 0.0)
        keeper = self.keeper.reshape(-1)
        arrive[keeper] = np.where(gap[keeper] > 0, np.inf, wait[keeper])  # dives, no walk
        arrive[team * p.players + i] = np.inf
        speed = dist / p.roll_tau * (1 - FRACTIONS)
        slow = self.keeper.reshape(-1)[:, None] | (speed <= p.block_speed)[None]
        ok = (arrive <= times[None]) & inside[None] & slow
        hit = np.flatnonzero(ok.any(axis=0))
        return (float(FRACTIONS[hit[0]]), float(times[hit[0]])) if hit.size else (1.0, rest)

    def crossing(self, disp: np.ndarray, frac: float) -> tuple[str, float, np.ndarray] | None:
        """Where the ball's way up to ``frac`` leaves the field: (line "goal" or "side",
        fraction of its way, crossing point), None if it stays on."""
        p, r = self.p, self.p.ball_radius
        end = self.ball + frac * disp
        out = []
        for axis, limit, line in ((0, p.field_x + r, "goal"), (1, p.field_y + r, "side")):
            if abs(end[axis]) > limit:
                f = (math.copysign(limit, end[axis]) - self.ball[axis]) / disp[axis]
                out.append((f, line))
        if not out:
            return None
        f, line = min(out)
        return line, f, self.ball + f * disp

    def land(self, team: int, disp: np.ndarray, frac: float, dt: float) -> None:
        """The kicked ball's end: a goal, out of play, or at rest on the field."""
        p, res = self.p, self.result
        cross = self.crossing(disp, frac)
        if cross is None:
            self.ball = self.ball + frac * disp
            when = self.t + dt
        else:
            line, f, point = cross
            when = self.t - p.roll_tau * math.log1p(-min(f, 0.999))
            if line == "goal" and abs(point[1]) < p.goal_half - p.ball_radius:
                return self.goal(point, when)
            self.out(team, line, point)
        self.advance(when, self.ball)
        self.t = when
        res.trace.append((self.t, float(self.ball[0]), float(self.ball[1])))

    def goal(self, point: np.ndarray, when: float) -> None:
        """A goal at ``point`` (on a goal line): counted, then the other team kicks off."""
        scorer = 0 if self.sign(0) * point[0] > 0 else 1
        self.result.goals[scorer] += 1
        self.result.goal_y.append(float(point[1]))
        self.t = when + self.p.goal_pause_s
        self.kickoff(1 - scorer)

    def out(self, team: int, line: str, point: np.ndarray) -> None:
        """The ball went out at ``point`` after ``team`` kicked it: kick-in, goal kick or
        corner for the other team."""
        p, s = self.p, self.sign(team)
        side_x, side_y = math.copysign(1, point[0]), math.copysign(1, point[1])
        if line == "side":
            self.ball = np.array([np.clip(point[0], -p.field_x + .1, p.field_x - .1),
                                  side_y * (p.field_y - .1)])
        elif side_x == s:  # over the goal line it attacks: goal kick
            self.ball = np.array([s * (p.field_x - p.penalty_x / 2), 0.0])
        else:  # over its own goal line: corner
            self.ball = np.array([side_x * (p.field_x - .1), side_y * (p.field_y - .1)])
        self.restart = 1 - team

    # --- the whole game ------------------------------------------------------------------
    def play(self) -> GameResult:
        """Both halves; the team on the right kicks off the second."""
        self.kickoff(0)
        while True:
            if self.t >= self.half_end:
                if self.half == 1:
                    return self.result
                self.t, self.half = self.half_end, 1
                self.kickoff(1)
                continue
            self.step()


def play_game(seed: int, teams: Sequence[Sequence[int]], models: Sequence[KickModel],
              params: GameParams | None = None) -> GameResult:
    """One game (``teams[0]`` starts on the left and kicks off)."""
    return Game(seed, teams, models, params).play()
