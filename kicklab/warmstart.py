"""Warm starts: a training run's policy from a kick (its weights, or cloned from a keyframe kick).

``init_from`` is what a run's profile ``init`` does before the first update: a trained
``.kick`` lends its weights (carried from an older world when needed) and its normaliser
statistics; a keyframe, reach or aim kick (TOML) is cloned into the policy by behaviour
cloning, or, for a residual run, becomes the base that the policy's actions are added to.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import torch

from kicklab.errors import KicklabError
from kicklab.kickfile import load_policy_state, normaliser_stats, read_kick_file
from kicklab.layout import DISTANCE_SCALE, task_columns
from kicklab.profile import Profile
from kicklab.robot import WORLD_VERSION, get_robot


def init_from(profile: Profile, model, norm, log: logging.Logger, trust: bool = False) -> None:
    """Start from a trained kick's weights, or clone a keyframe kick into the policy."""
    path = kick_ref(profile.init)
    if path.suffix == ".toml":
        from kicklab.imitation import clone_into
        from kicklab.kicks import load_kick

        kick = load_kick(str(path), profile.robot, trust=trust)
        base = getattr(kick, "base_path", None)  # a reach kick on a trained kick
        if base is not None and base.suffix == ".kick":
            open_weights(profile, model, norm, base, log, trust)
            log.info("started from the weights of %s, the base of %s", base, profile.init)
        if profile.residual:
            zero_action_layer(model, profile.init_std)
        env_kwargs = profile.env_kwargs()
        report = clone_into(model, norm, kick, env_kwargs, episodes=profile.clone_episodes,
                            epochs=profile.clone_epochs, fit_actions=not profile.residual)
        how = "as the base of a residual policy (value net fitted)" if profile.residual \
            else "by behaviour cloning"
        log.info("initialised from kick %s %s: %s", profile.init, how, report)
        return
    meta = open_weights(profile, model, norm, path, log, trust)
    if profile.residual:  # a residual kick goes on as one
        log.info("initialised from residual kick %s (%s): PPO goes on adding to its base",
                 profile.init, meta.get("name"))
    else:
        log.info("initialised from kick %s (%s)", profile.init, meta.get("name"))

def open_weights(profile: Profile, model, norm, path: Path, log: logging.Logger,
             trust: bool = False) -> dict:
    """Load a kick file's weights (its learned std too, unless the profile resets it); a
    straight kick starting a multidir run gets its direction and distance inputs opened.
    Its metadata."""
    meta = load_weights(profile, model, norm, path, trust)
    if not profile.keep_kick_std:
        set_policy_std(model, profile.init_std)
        log.info("policy std reset to init_std %g", profile.init_std)
    if meta.get("task") == "straight" and profile.task == "multidir":
        open_task_inputs(model, norm, profile)
        log.info("straight kick -> multidir: direction and distance inputs opened")
    return meta

def load_weights(profile: Profile, model, norm, path: Path, trust: bool = False) -> dict:
    """Load a trained kick file's policy weights (and normaliser stats); its metadata."""
    from kicklab.kicks.carried import carry_weights, world_of
    from kicklab.kicks.residual import own_tensors

    tensors, meta = check_init(profile, trust, path)
    tensors = own_tensors(tensors)  # a residual kick's base is not the policy's
    if world_of(meta) < WORLD_VERSION:  # made when some left axes were mirrored
        tensors = carry_weights(tensors, profile.robot, world_of(meta))
    load_policy_state(model, tensors, meta)
    if norm.enabled:
        load_obs_stats(norm.rms, tensors)
    return meta


def open_task_inputs(model, norm, profile: Profile) -> None:
    """Let a straight kick start a multidir run: the desired direction and distance (the last
    observations) were constant in the straight task, so their first-layer weights never
    trained and their normaliser variance sits at its floor.  Zero those weights (the kick acts
    exactly as before, whatever the inputs) and give the normaliser the task's uniform ranges."""
    cols = list(task_columns(get_robot(profile.robot)))
    extractor = model.policy.mlp_extractor
    with torch.no_grad():
        for net in (extractor.policy_net, extractor.value_net):
            net[0].weight[:, cols] = 0.0
    if norm.enabled:
        lo, hi = (math.radians(a) for a in profile.directions)
        dlo, dhi = (d * DISTANCE_SCALE for d in profile.distances)
        norm.rms.mean[cols] = ((lo + hi) / 2, (dlo + dhi) / 2)
        norm.rms.var[cols] = ((hi - lo) ** 2 / 12, (dhi - dlo) ** 2 / 12)


def set_policy_std(model, std: float) -> None:
    """Set the policy's exploration std (every action) to ``std``."""
    with torch.no_grad():
        model.policy.log_std.fill_(math.log(std))


def zero_action_layer(model, std: float) -> None:
    """Zero the policy's last layer, so its mean action is 0 for every observation, and set
    its exploration std (a residual policy starts fresh: the base kick's weights bring their
    own std, which would otherwise override the profile's ``init_std``)."""
    with torch.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
    set_policy_std(model, std)


def check_init(profile: Profile, trust: bool = False,
               path: Path | None = None) -> tuple[dict, dict]:
    """The tensors and metadata of the profile's init kick (or of the kick file ``path``);
    another robot's kick is an error.

    A keyframe or reach kick (TOML) has no tensors: it is checked by loading it for the robot.
    """
    path = path or kick_ref(profile.init)
    if path.suffix == ".toml":
        from kicklab.kicks import load_kick
        from kicklab.mirror import kick_leg

        try:
            leg = kick_leg(load_kick(str(path), profile.robot, trust=trust))
        except KicklabError as e:
            raise KicklabError(f"--init {profile.init}: {e}") from None
        if leg != "right":  # training runs in the right-leg world
            raise KicklabError(f"--init {profile.init}: a {leg}-leg kick; train from the "
                               "right-leg kick and mirror the result (kicklab mirror)")
        return {}, {"robot": profile.robot}
    tensors, meta = read_kick_file(path, trust=trust)
    if "mirror" in meta:  # its tensors are its source's: training would go on with that
        raise KicklabError(f"--init {profile.init}: a mirrored kick; train from its source "
                           f"{meta['mirror'].get('file')!r} and mirror the result")
    if "calibration" in meta:
        raise KicklabError(f"--init {profile.init}: a calibrated kick picks its own command; "
                           f"train from the kick it calibrates ({meta['calibration'].get('from')})")
    if profile.residual and "base" not in meta and path == kick_ref(profile.init):
        raise KicklabError(f"--init {profile.init}: a residual run starts from a keyframe or "
                           "reach kick (.toml) or a residual kick, not a plain trained kick")
    if meta.get("robot") != profile.robot:
        raise KicklabError(f"--init {profile.init}: a kick for robot {meta.get('robot')!r}, "
                           f"this run trains {profile.robot!r}")
    return tensors, meta


#: the weight of a trained kick's normaliser stats: one rollout must not swamp them
KICK_STATS_COUNT = 1e4


def load_obs_stats(rms, tensors) -> bool:
    """Put a kick's stored normaliser statistics into a RunningMeanStd (kicklab's or SB3
    VecNormalize's ``obs_rms``); False if the kick has none."""
    stats = normaliser_stats(tensors)
    if stats is None:
        return False
    rms.mean, rms.var = stats
    rms.count = KICK_STATS_COUNT
    return True


def kick_ref(init: str) -> Path:
    """A kick reference for --init: a bundled trained kick name or a path."""
    from kicklab.kicks import bundled_kicks

    bundled = bundled_kicks()
    if init in bundled:
        return bundled[init]
    path = Path(init)
    if not path.exists():
        raise KicklabError(f"--init {init}: no such kick file; bundled: {', '.join(bundled)}")
    return path
