"""Invariants of kick files and loading."""

import numpy as np
import pytest

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kicks import KeyframeKick, bundled_kicks, load_kick, read_keyframe

GOOD = """name = "k"
robot = "naotoe"
[[phase]]
cycles = 3
joints.rle3 = { angle = 10, speed = 5.0 }
"""


def _write(tmp_path, text):
    path = tmp_path / "kick.toml"
    path.write_text(text)
    return path


def test_bundled_keyframe_loads():
    """The bundled keyframe kick loads by name and is for NAOToe."""
    assert "keyframe" in bundled_kicks()
    kick = load_kick("keyframe", "naotoe")
    assert isinstance(kick, KeyframeKick) and kick.robot == "naotoe"  # world 2: not carried
    assert sum(p.cycles for p in kick.phases) <= 18


@pytest.mark.parametrize("name", sorted(bundled_kicks()))
def test_every_bundled_kick_kicks(name):
    """Every bundled kick loads for its own robot, has a record, and kicks in its own task:
    one of six seeded episodes sends the ball over 1 m."""
    from kicklab.episodes import run_episode

    kick = load_kick(name)
    task = getattr(kick, "meta", {}).get("task") or "straight"
    path = bundled_kicks()[name]
    if path.suffix == ".kick":
        assert path.with_name(path.name + ".md").exists()
    from kicklab.mirror import kick_leg

    env = make_env(kick.robot, task, leg=kick_leg(kick))  # a left-leg kick: its own world
    results = [run_episode(env, kick, seed) for seed in range(6)]
    env.close()
    assert all(np.isfinite(r.reward) for r in results)
    assert max(r.distance for r in results) > 1.0


def test_load_by_path(tmp_path):
    """A kick file loads from a path."""
    assert load_kick(str(_write(tmp_path, GOOD))).name == "k"


@pytest.mark.parametrize("text,field", [
    (GOOD.replace('name = "k"\n', ""), "name"),
    (GOOD.replace("cycles = 3", "cycles = 0"), "phase[0].cycles"),
    (GOOD.replace("angle = 10", "angle = 130"), "phase[0].joints.rle3.angle"),
    (GOOD.replace("speed = 5.0", "speed = 9.0"), "phase[0].joints.rle3.speed"),
    (GOOD.replace("rle3", "rle9"), "phase[0].joints.rle9"),
    (GOOD.replace("angle = 10", 'angle = "x"'), "phase[0].joints.rle3.angle"),
    (GOOD.replace("cycles = 3", "cycles = 19"), "phase"),
    ("colour = 1\n" + GOOD, "colour"),
    (GOOD.replace("speed = 5.0", "speed = 5.0, reach = 2.0"), "reach_ref"),
    ("reach_ref = 0.2\n" + GOOD.replace("speed = 5.0", "speed = 5.0, reach = 40"),
     "phase[0].joints.rle3.reach"),
    ("reach_ref = 3.0\n" + GOOD, "reach_ref"),
])
def test_bad_field_is_named(tmp_path, text, field):
    """A missing or out-of-range field raises an error naming that field."""
    with pytest.raises(KicklabError, match=field.replace("[", r"\[").replace("]", r"\]")):
        read_keyframe(_write(tmp_path, text))


def test_not_toml(tmp_path):
    """A file that is not TOML is a clear error."""
    with pytest.raises(KicklabError, match="not valid TOML"):
        read_keyframe(_write(tmp_path, "[[phase"))


def test_unknown_kick_lists_bundled():
    """An unknown kick name lists the bundled kicks."""
    with pytest.raises(KicklabError, match="keyframe"):
        load_kick("no-such-kick")


def test_wrong_robot(tmp_path):
    """A kick for NAOToe given to NAO is refused."""
    with pytest.raises(KicklabError, match="for robot 'naotoe'"):
        load_kick("keyframe", "nao")


def _first_actions(on: str = "all") -> tuple[np.ndarray, list[np.ndarray]]:
    """The keyframe kick's first action, and that of two NoisyKicks (std 0.05, seed 3)."""
    from kicklab.kicks import NoisyKick

    env = make_env("naotoe", "straight")
    obs, _ = env.reset(seed=0)
    base = load_kick("keyframe", "naotoe")
    base.reset(env.actions)
    clean = base.act(obs, 0)
    noisy = []
    for _ in range(2):
        kick = NoisyKick(load_kick("keyframe", "naotoe"), 0.05, seed=3, on=on)
        kick.reset(env.actions)
        noisy.append(kick.act(obs, 0))
    env.close()
    return clean, noisy


def test_noisy_kick_adds_seeded_bounded_noise():
    """NoisyKick's actions are the kick's plus seeded noise, clipped to [-1, 1]."""
    clean, runs = _first_actions()
    assert np.array_equal(runs[0], runs[1])
    assert np.all(np.abs(runs[0]) <= 1.0) and not np.allclose(runs[0], clean)
    inside = np.abs(clean) < 0.8
    assert np.abs(runs[0] - clean)[inside].max() < 0.05 * 6


def test_noisy_kick_on_angles_leaves_the_speeds_alone():
    """Noise on "angles" changes only the even (target-angle) entries; a bad choice is refused."""
    from kicklab.kicks import NoisyKick

    clean, (a, _) = _first_actions("angles")
    assert np.array_equal(a[1::2], clean[1::2]) and not np.allclose(a[0::2], clean[0::2])
    with pytest.raises(KicklabError, match="angles"):
        NoisyKick(load_kick("keyframe", "naotoe"), 0.05, seed=3, on="elbows")


def test_keyframe_tuner_writes_back_the_bundled_kick(tmp_path):
    """The tuner's parameter read-back of the bundled kick writes the same phases (so its
    recorded command still describes the bundled file), also with the --reach and --adapt
    entries."""
    import tomllib

    from kicklab.tuning.keyframe import from_toml, to_toml

    path = bundled_kicks()["keyframe"]
    params = from_toml(str(path))
    assert tomllib.loads(to_toml(params))["phase"] == tomllib.loads(path.read_text())["phase"]
    reach = tmp_path / "reach.toml"
    reach.write_text(to_toml({**params, "support_toe": 10.0, "swing_lean": -3.0}))
    back = from_toml(str(reach))
    assert back["support_toe"] == 10.0 and back["swing_lean"] == -3.0
    assert read_keyframe(reach).robot == "naotoe"
    gains = {"swing_hip_reach": 1.5, "swing_knee_reach": -2.0, "lean_reach": 0.5,
             "support_ankle_reach": -0.25}
    adapt = tmp_path / "adapt.toml"
    adapt.write_text(to_toml({**params, **gains}))
    assert {k: from_toml(str(adapt))[k] for k in gains} == gains
    assert read_keyframe(adapt).adaptive


def _reach_kick(tmp_path, reach: float) -> KeyframeKick:
    text = "reach_ref = 0.2\n" + GOOD.replace("speed = 5.0", f"speed = 5.0, reach = {reach}")
    return read_keyframe(_write(tmp_path, text))


def test_reach_moves_the_angle_with_the_ball(tmp_path):
    """A joint with reach r deg/cm aims r * (cm the ball lies beyond reach_ref) further; none at
    the reference, and the schedule is fixed from the first learning cycle's observation."""
    env = make_env("naotoe", "straight")
    obs, _ = env.reset(seed=0)
    kick, plain = _reach_kick(tmp_path, 2.0), _reach_kick(tmp_path, 0.0)
    assert kick.adaptive and not plain.adaptive
    kick.reset(env.actions)
    plain.reset(env.actions)
    k = env.actions.index.tolist().index(env.spec_robot.joints.index(env.spec_robot.joint("rle3")))
    ahead = obs.copy()
    ahead[kick._ball_forward] = 0.2 + 0.03  # 3 cm beyond the reference
    at_ref = obs.copy()
    at_ref[kick._ball_forward] = 0.2
    angle = lambda a: env.actions.decode(a)[0][k]  # noqa: E731
    assert np.allclose(kick.act(at_ref, 0), plain.act(at_ref, 0))
    moved = angle(kick.act(ahead, 0)) - angle(plain.act(ahead, 0))
    assert moved == pytest.approx(np.radians(6.0), abs=1e-6)
    later = kick.act(at_ref, 5)  # no re-planning after cycle 0
    assert angle(later) - angle(plain.act(at_ref, 5)) == pytest.approx(np.radians(6.0), abs=1e-6)
