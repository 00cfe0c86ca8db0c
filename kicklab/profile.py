"""Training profiles: every hyperparameter of a run, read from ``profiles/<name>.toml``.

A profile file is flat TOML whose keys are exactly the fields of ``Profile``;
a key that is missing takes the field's default, an unknown key is an error.
Every value is checked when the profile is built, so a ``Profile`` always
holds sane values; errors are one ``KicklabError`` line naming the key and the
file.  The values derived from the paper's PPO2 names (SB3's rollout and
minibatch sizes, the env's reward weights) are computed in one place, the
properties and methods of ``Profile``.
"""

from __future__ import annotations

import difflib
import json
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from kicklab.env import TASKS, with_scenario
from kicklab.errors import KicklabError
from kicklab.layout import ACTION_MAPS
from kicklab.paths import data_path
from kicklab.pool import ACTING
from kicklab.rewards import MULTIDIR_WEIGHTS, STRAIGHT_WEIGHTS
from kicklab.robot import ROBOTS
from kicklab.scenario import KICK_CYCLES, ScenarioParams
from kicklab.world import PhysicsSettings

#: the learners ``kicklab train --algo`` offers
ALGOS = ("ppo", "cmaes")


@dataclass(frozen=True)
class Profile:
    """The hyperparameters of one training run (PPO names as in stable-baselines' PPO2)."""

    name: str = "custom"
    """The profile's name (a profile file without ``name`` takes its file name)."""
    robot: str = "naotoe"
    """Robot type: ``naotoe`` (SimSpark type 4, with toes) or ``nao`` (type 0)."""
    task: str = "straight"
    """``straight`` (section V-C) or ``multidir`` (desired direction and distance, V-E)."""
    directions: tuple[float, float] = (-45.0, 45.0)
    """Desired kick directions drawn per episode (lo, hi deg, + = left), multidir only;
    the paper's range is -45..45; the observation allows -90..90."""
    distances: tuple[float, float] = (3.0, 10.0)
    """Desired kick distances drawn per episode (lo, hi m), multidir only; the paper's 3..10,
    the observation allows up to 20."""

    learning_rate: float = 3e-4
    """Adam step size; the paper's default 0.0003 (section V-A1)."""
    gamma: float = 0.99
    """Discount factor; the paper's 0.99 (V-A2: 0.99, 0.995 and 1 are equally good)."""
    gae_lambda: float = 0.95
    """GAE lambda (PPO2's ``lam``); 0.95 of the baselines PPO2 setup the paper's values match."""
    n_steps: int = 2048
    """Transitions collected per env for one update (PPO2's ``nsteps``); the paper's 2048."""
    nminibatches: int = 32
    """Minibatches one rollout is split into (PPO2's ``nminibatches``); the paper's 32."""
    n_epochs: int = 10
    """Passes over each rollout per update (PPO2's ``noptepochs``); 10 of the baselines PPO2
    setup whose other values (lr, nsteps, nminibatches) the paper reports."""
    clip_range: float = 0.2
    """PPO's clipping parameter epsilon (PPO2's ``cliprange``)."""
    ent_coef: float = 0.0
    """Entropy bonus coefficient; 0 as in the baselines PPO2 setup."""
    vf_coef: float = 0.5
    """Value loss coefficient."""
    max_grad_norm: float = 0.5
    """Gradient norm clip."""
    target_kl: float | None = None
    """Stop an update's epochs early once the approximate KL divergence from the rollout's
    policy exceeds 1.5 x this (SB3's ``target_kl``); None = all epochs.  With the small
    initial std the kick needs, ten full epochs moved the policy by KL 100-400 per update
    and undid a cloned kick within five updates."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of the policy and, separately, of the value network (tanh); PPO2's
    default two layers of 64 used by the paper (V-A5)."""
    init_std: float = 0.05
    """Initial standard deviation of the policy's Gaussian.  SB3's default 1 makes every
    episode fall, so nothing is learned; 0.02-0.05 around the start pose lets learning begin."""
    collect_during_update: bool = False
    """Collect the next rollout while PPO updates on the last one, so that the workers do not
    wait through the update.  That rollout then comes from the policy one update behind; it
    is decoupled before its update (``kicklab.training.decouple_behaviour``: the clip centred
    on the current policy, advantages weighted by current/behaviour probability).  Before
    that decoupling PPO's clip stayed centred on the older policy and a run's reward went
    flat for 100 updates with this on.  Off by default: on 2 cores the update then takes its
    CPU from the workers, and it bought +1.4% transitions and no episodes/s
    (docs/benchmarks/pool.md, "Collecting during the update, decoupled"); it can help where
    the learner has a core of its own."""
    acting: str = "learner"
    """Where the pool computes actions: ``learner`` (the learner takes whichever envs are
    ready and samples their actions in one batched call) or ``workers`` (each worker runs a
    numpy copy of the policy on its own envs and sends back complete episodes; the action
    noise is then drawn per env, seeded from the run's seed and update)."""
    noise_hold: float = 0.0
    """Share of the policy's exploration noise variance held for a whole episode (needs
    ``acting = "workers"``): 0 = a fresh draw every step (PPO's usual), 1 = one draw per
    episode.  Per-step noise of std 0.02 scrambles a kick's direction by ~20 deg while the
    same noise held for the kick moves it ~3.5 deg (docs/benchmarks/aiming.md), so held noise
    explores the direction smoothly."""
    normalize_obs: bool = True
    """Normalise observations with running mean and variance (like SB3's VecNormalize)."""

    envs: int = 8
    """Number of kick environments collecting transitions."""
    workers: int = 2
    """Worker processes the envs are spread over (at most ``envs``)."""
    steps: int = 1_000_000
    """Budget of real transitions (learning cycles) of the run; ~1.5 h at the ~180
    transitions/s two cores give.  ``hours``, when given, wins."""
    hours: float | None = None
    """Wall-clock budget of the run in hours; when given it wins over ``steps``."""
    seed: int = 0
    """Seed of the policy initialisation and of the envs."""
    checkpoint_minutes: float = 10.0
    """Minutes between checkpoints (and kick files) of the run."""
    keep_kicks: bool = True
    """Also keep each checkpoint's kick file as ``kicks/update-NNNNN.kick`` in the run folder
    (~110 kB each): a PPO policy's mean action moves with every update, so the deterministic
    kick of one checkpoint can fall several points more often than the next; keeping them lets
    ``benchmarks/select_kick.py`` pick one on monitoring seeds."""
    init: str = ""
    """A kick to start from (bundled name or ``.kick`` path); empty = a fresh network."""
    clone_episodes: int = 200
    """Episodes of a keyframe or reach ``init`` kick played for behaviour cloning (half with
    action noise).  A trained kick is sensitive to small action errors: cloning a reach kick
    from 200 episodes fell in 9% of monitoring kicks, from 800 in 1.7%
    (docs/benchmarks/limits.md)."""
    clone_epochs: int = 200
    """Passes over the cloning samples."""
    residual: bool = False
    """Train PPO on an action added to the ``init`` kick's (a keyframe or reach kick) instead
    of cloning that kick: the policy's action layer starts at zero, so PPO starts from the
    kick itself (``kicklab.kicks.residual``).  ``clone_episodes`` of the kick then fit only
    the value net, and the policy's std is reset to ``init_std`` (the base's weights carry
    their own).  The run's kick files carry the base kick."""
    keep_kick_std: bool = True
    """A run that starts from a trained kick's weights (a ``.kick`` init, plain or residual,
    or the trained base of a reach kick that is cloned) keeps the std that kick's PPO run
    learned; false resets it to ``init_std``, e.g. to go on fine-tuning a kick with less
    exploration noise.  (A residual run from a keyframe or reach kick always starts at
    ``init_std``; so does a fresh network.)"""
    action_map: str = "centered"
    """How an action's angle maps onto the joint range (``kicklab.layout``): ``centered``
    (0 = start pose) makes a zero-mean initial policy stand still; ``linear`` is the paper's."""

    fall_weight: float | None = None
    """Weight of the fall term; None = the task's (1 straight, the paper's a2 = 25 multidir)."""
    fall_distance_credit: float = 1.0
    """Share of the distance/accuracy terms kept when the robot falls (0..1); 1 = the paper's
    reward, lower values stop a fall from paying for a long kick."""
    accuracy_weight: float = 100.0
    """Weight of the accuracy term (multidir; the paper's a1 = 100)."""

    physics_substeps: int = PhysicsSettings().substeps
    """Physics substeps per 20 ms cycle (``kicklab.world.PhysicsSettings.substeps``)."""
    start_state_uses: int = 1
    """Resets served by each saved walk-in to the trigger (1 = a fresh walk-in every reset)."""
    start_x: tuple[float, float] = ScenarioParams().start_x
    """Training starts: the torso's x range behind the ball (m; the scenario's own range by
    default).  A narrower range is a curriculum: ``[-0.28, -0.2]`` trains mostly on the far
    starts a kick misses.  Evaluation (``kicklab eval``, the benchmarks) keeps the scenario's
    range, so a kick trained this way is still measured on every start."""

    algo: str = "ppo"
    """The learner: ``ppo`` (stable-baselines3) or ``cmaes`` (the genetic baseline: CMA-ES
    over a keyframe kick's angles, speeds and durations, ``kicklab.genetic``)."""
    popsize: int = 16
    """CMA-ES: candidates per generation (at least 2)."""
    sigma0: float = 0.2
    """CMA-ES: the initial step size, in the unit cube each parameter is scaled to."""
    cma_episodes: int = 4
    """CMA-ES: episodes (random starts, the same for every candidate of a generation) that
    score one candidate."""
    keyframes: int = 4
    """CMA-ES: keyframes of the kick (each a target angle and speed per leg joint and a
    duration in cycles)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _COERCE[f.type](f.name, getattr(self, f.name)))
        for key, (ok, text) in _RULES.items():
            value = getattr(self, key)
            if not ok(value):
                raise KicklabError(f"{key} {text}, got {_show(value)}")
        _check_together(self)

    # --- derived values --------------------------------------------------------------------
    @property
    def rollout_steps(self) -> int:
        """Transitions per update over all envs (``n_steps * envs``; SB3's ``n_steps``
        when the envs are one pool)."""
        return self.n_steps * self.envs

    @property
    def batch_size(self) -> int:
        """SB3's minibatch size: the rollout split into ``nminibatches`` parts."""
        return self.rollout_steps // self.nminibatches

    def reward_weights(self) -> dict[str, float]:
        """The weights of the task's reward terms (keys as in ``kicklab.rewards``)."""
        if self.task == "straight":
            weights = dict(STRAIGHT_WEIGHTS)
        else:
            weights = {**MULTIDIR_WEIGHTS, "accuracy": self.accuracy_weight}
        if self.fall_weight is not None:
            weights["fall"] = self.fall_weight
        return weights

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``kicklab.env.make_env`` for this profile."""
        return {"robot": self.robot, "task": self.task, "action_map": self.action_map,
                "directions": self.directions, "distances": self.distances,
                "reward_weights": self.reward_weights(),
                "physics": replace(PhysicsSettings(), substeps=self.physics_substeps),
                "start_state_uses": self.start_state_uses,
                "scenario": with_scenario(start_x=self.start_x),
                "fall_credit": self.fall_distance_credit}

    @property
    def base_kick(self) -> str | None:
        """The kick a residual run's actions are added to (its ``init``), else None."""
        return self.init if self.residual else None

    # --- changing and writing --------------------------------------------------------------
    def with_overrides(self, **changes: Any) -> Profile:
        """A copy with some fields changed and checked again; None values are ignored."""
        names = [f.name for f in fields(self)]
        for key in changes:
            if key not in names:
                raise KicklabError(f"profile {self.name!r}: {_unknown(key, names)}")
        changes = {k: v for k, v in changes.items() if v is not None}
        try:
            return replace(self, **changes)
        except KicklabError as exc:
            raise KicklabError(f"profile {self.name!r}: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain JSON/TOML values (tuples become lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    def to_toml(self) -> str:
        """The profile as a TOML file that ``load_profile`` reads back to an equal profile."""
        lines = [f"# kicklab profile {self.name!r}, resolved"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in self.to_dict().items() if v is not None]
        return "\n".join(lines) + "\n"


# --- checking values -----------------------------------------------------------------------
def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return "(" + ", ".join(_show(v) for v in value) + ")"
    return repr(value)


def _as_str(key: str, v: Any) -> str:
    if not isinstance(v, str):
        raise KicklabError(f"{key} must be a string, got {_show(v)}")
    return v


def _as_bool(key: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise KicklabError(f"{key} must be true or false, got {_show(v)}")
    return v


def _as_int(key: str, v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise KicklabError(f"{key} must be an integer, got {_show(v)}")
    return v


def _as_float(key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise KicklabError(f"{key} must be a number, got {_show(v)}")
    if not math.isfinite(v):
        raise KicklabError(f"{key} must be a finite number, got {_show(v)}")
    return float(v)


def _as_optional_float(key: str, v: Any) -> float | None:
    return None if v is None else _as_float(key, v)


def _as_pair(key: str, v: Any) -> tuple[float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise KicklabError(f"{key} must be a pair [lo, hi], got {_show(v)}")
    lo, hi = (_as_float(key, x) for x in v)
    if lo > hi:
        raise KicklabError(f"{key} must be [lo, hi] with lo <= hi, got {_show((lo, hi))}")
    return lo, hi


def _as_sizes(key: str, v: Any) -> tuple[int, ...]:
    if not isinstance(v, (list, tuple)) or not v:
        raise KicklabError(f"{key} must be a non-empty list of layer sizes, got {_show(v)}")
    return tuple(_as_int(key, x) for x in v)


#: field type (as written in ``Profile``) -> converter that checks it
_COERCE: dict[str, Callable[[str, Any], Any]] = {
    "str": _as_str, "bool": _as_bool, "int": _as_int, "float": _as_float,
    "float | None": _as_optional_float, "tuple[float, float]": _as_pair,
    "tuple[int, ...]": _as_sizes,
}


def _one_of(valid) -> tuple[Callable[[Any], bool], str]:
    return (lambda v: v in valid), "must be one of " + ", ".join(valid)


def _at_least(lo: float) -> tuple[Callable[[Any], bool], str]:
    return (lambda v: v >= lo), f"must be >= {lo:g}"


_POSITIVE = (lambda v: v > 0), "must be > 0"
_OPTIONAL_POSITIVE = (lambda v: v is None or v > 0), "must be > 0"

#: key -> (test of a converted value, what it must be)
_RULES: dict[str, tuple[Callable[[Any], bool], str]] = {
    "name": ((lambda v: bool(v.strip())), "must not be empty"),
    "robot": _one_of(tuple(ROBOTS)),
    "task": _one_of(TASKS),
    "action_map": _one_of(ACTION_MAPS),
    "acting": _one_of(ACTING),
    "noise_hold": ((lambda v: 0 <= v <= 1), "must be in [0, 1]"),
    "directions": ((lambda v: -90 <= v[0] and v[1] <= 90), "must lie within -90..90 deg"),
    "distances": ((lambda v: 0 < v[0] and v[1] <= 20), "must lie within 0..20 m (lo > 0)"),
    "learning_rate": _POSITIVE,
    "gamma": ((lambda v: 0 < v <= 1), "must be in (0, 1]"),
    "gae_lambda": ((lambda v: 0 <= v <= 1), "must be in [0, 1]"),
    "n_steps": _at_least(1), "nminibatches": _at_least(1), "n_epochs": _at_least(1),
    "clip_range": _POSITIVE, "ent_coef": _at_least(0), "vf_coef": _at_least(0),
    "max_grad_norm": _POSITIVE, "target_kl": _OPTIONAL_POSITIVE,
    "net_arch": ((lambda v: min(v) >= 1), "must hold layer sizes >= 1"),
    "init_std": _POSITIVE,
    "envs": _at_least(1), "workers": _at_least(1), "steps": _at_least(1),
    "hours": _OPTIONAL_POSITIVE, "seed": _at_least(0), "checkpoint_minutes": _POSITIVE,
    "fall_weight": ((lambda v: v is None or v >= 0), "must be >= 0"),
    "fall_distance_credit": ((lambda v: 0 <= v <= 1), "must be in [0, 1]"),
    "accuracy_weight": _at_least(0),
    "physics_substeps": _at_least(1), "start_state_uses": _at_least(1),
    "clone_episodes": _at_least(2), "clone_epochs": _at_least(1),
    "start_x": ((lambda v: -0.5 <= v[0] and v[1] <= -0.1), "must lie within -0.5..-0.1 m"),
    "algo": _one_of(ALGOS),
    "popsize": _at_least(2), "sigma0": ((lambda v: 0 < v <= 1), "must be in (0, 1]"),
    "cma_episodes": _at_least(1),
    "keyframes": ((lambda v: 1 <= v <= KICK_CYCLES), f"must be in 1..{KICK_CYCLES}"),
}


def _check_together(p: Profile) -> None:
    """The rules that tie two fields together."""
    if p.workers > p.envs:
        raise KicklabError(f"workers must be <= envs ({p.envs}), got {p.workers}")
    if p.algo == "cmaes" and (p.task != "straight" or p.residual):
        raise KicklabError("algo cmaes learns a straight keyframe kick: task must be "
                           "\"straight\" and residual false")
    if p.residual and not p.init:
        raise KicklabError("residual needs an init kick (--init, a keyframe or reach kick) "
                           "to add the policy's action to")
    if p.noise_hold and p.acting != "workers":
        raise KicklabError("noise_hold needs acting = \"workers\" (the workers draw the noise)")
    if p.rollout_steps % p.nminibatches:
        raise KicklabError(f"nminibatches must divide n_steps * envs ({p.rollout_steps}), "
                           f"got {p.nminibatches}")


def _unknown(key: str, names: list[str]) -> str:
    close = difflib.get_close_matches(key, names, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else f"; valid keys: {', '.join(names)}"
    return f"unknown key {key!r}{hint}"


def _toml_value(v: Any) -> str:
    """A TOML literal for a str, bool, int, float or list of them."""
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a valid TOML basic string
    return repr(v)


#: fields ``--set`` may change when a run is resumed: the reward and the optimiser's steps; the
#: rest (robot, task, network, action map, normaliser, init, seed, pool size) are the run's own
RESUMABLE = ("learning_rate", "gamma", "gae_lambda", "n_steps", "nminibatches", "n_epochs",
             "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "target_kl", "directions",
             "distances", "fall_weight", "fall_distance_credit", "accuracy_weight", "steps",
             "hours", "checkpoint_minutes", "collect_during_update", "keep_kicks", "start_x",
             "acting", "noise_hold")


def parse_settings(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``KEY=VALUE`` strings (``--set``) as profile changes; a VALUE is read as TOML
    (``3``, ``1e-4``, ``[16, 16]``, ``true``) or else taken as a string (``init=ppo``).
    Unknown keys are an error naming the key; values are checked by ``with_overrides``."""
    names = [f.name for f in fields(Profile)]
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise KicklabError(f"--set {item!r}: expected KEY=VALUE, e.g. fall_weight=3")
        if key not in names:
            raise KicklabError(f"--set: {_unknown(key, names)}")
        try:
            out[key] = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            out[key] = text.strip()
    return out


# --- reading files -------------------------------------------------------------------------
def bundled_profiles() -> list[str]:
    """Names of the profiles shipped with kicklab."""
    return sorted(p.stem for p in data_path("profiles").glob("*.toml"))


def _bundled_hint() -> str:
    return "bundled profiles: " + ", ".join(bundled_profiles())


def _locate(ref: str) -> tuple[Path, str]:
    """(file, the label errors use) of a bundled profile name or a path."""
    if ref in bundled_profiles():
        return data_path("profiles", f"{ref}.toml"), f"profiles/{ref}.toml"
    path = Path(ref)
    if path.suffix == ".toml" or path.exists() or "/" in ref:
        return path, str(path)
    raise KicklabError(f"unknown profile {ref!r}; {_bundled_hint()}")


def profile_from_mapping(raw: Mapping[str, Any], where: str, name: str = "custom") -> Profile:
    """A checked profile from TOML-like data; errors start with ``where`` (e.g. the file)."""
    names = [f.name for f in fields(Profile)]
    for key in raw:
        if key not in names:
            raise KicklabError(f"{where}: {_unknown(key, names)}")
    try:
        return Profile(**{"name": name, **raw})
    except KicklabError as exc:
        raise KicklabError(f"{where}: {exc}") from None


def load_profile(name_or_path: str) -> Profile:
    """A bundled profile by name (``straight``) or a profile file by path, checked."""
    path, label = _locate(name_or_path)
    try:
        raw = tomllib.loads(path.read_text())
    except OSError as exc:
        raise KicklabError(f"cannot read profile {label}: {exc.strerror}; "
                           f"{_bundled_hint()}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise KicklabError(f"{label}: not valid TOML ({exc}); {_bundled_hint()}") from None
    return profile_from_mapping(raw, label, name=path.stem)
