"""Invariants of aim kicks (reach kicks with aim tables) and of straight kicks in a
multi-directional env: offsets follow the desired direction and distance, files are checked."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kicks import load_kick
from kicklab.kicks.carried import unwrap
from kicklab.kicks.reach import Aim, ReachKick


@pytest.fixture(scope="module")
def env():
    """A NAOToe multi-directional env."""
    e = make_env("naotoe", "multidir")
    yield e
    e.close()


@pytest.fixture(scope="module")
def ppo():
    """The bundled straight kick, in the world it was made in (world 1: ``unwrap``), so that
    reach kicks built on it here are in that world too."""
    return unwrap(load_kick("ppo"))


def _obs(env, direction_deg: float, distance: float) -> np.ndarray:
    obs, _ = env.reset(seed=11)
    obs = obs.copy()
    obs[118], obs[119] = math.radians(direction_deg), distance / 10
    return obs


def _aim_kick(base) -> ReachKick:
    aim = Aim(aim_left={"rle2": 0.2}, aim_right={"lle2": -0.1}, shorten={"rle4": 0.3},
              full_deg=40.0, distances=(3.0, 10.0))
    return ReachKick("a", base, {}, 0.5, 0.5, aim=aim)


def test_straight_kick_ignores_the_desired_inputs(env, ppo):
    """A straight kick acts the same whatever direction and distance a multidir env asks."""
    ppo.reset(env.actions)
    a = ppo.act(_obs(env, 0.0, 20.0), 0)
    for direction, distance in ((30.0, 3.0), (-45.0, 10.0)):
        assert np.array_equal(ppo.act(_obs(env, direction, distance), 0), a)


def test_multidir_kick_reads_the_desired_inputs(env):
    """A multi-directional kick's action depends on its desired direction."""
    kick = load_kick("ppo-multidir")
    kick.reset(env.actions)
    assert not np.array_equal(kick.act(_obs(env, 30.0, 6.0), 0), kick.act(_obs(env, -30.0, 6.0), 0))


def test_aim_offsets_scale_with_direction_and_distance(env, ppo):
    """aim_left applies in full at +aim_full, aim_right half at -aim_full/2, shorten in full
    at the shortest distance and not at the longest; straight ahead at 10 m adds nothing."""
    kick = _aim_kick(ppo)
    i = {eff: 2 * k for k, eff in enumerate(kick._leg)}
    left = kick.offset(_obs(env, 50.0, 10.0))
    assert (left == left[0]).all()  # no cycle windows: the same offset on every cycle
    left = left[0]
    assert left[i["rle2"]] == pytest.approx(0.2) and np.count_nonzero(left) == 1
    right = kick.offset(_obs(env, -20.0, 10.0))[0]
    assert right[i["lle2"]] == pytest.approx(-0.05) and np.count_nonzero(right) == 1
    short = kick.offset(_obs(env, 0.0, 3.0))[0]
    assert short[i["rle4"]] == pytest.approx(0.3) and np.count_nonzero(short) == 1
    assert kick.offset(_obs(env, 0.0, 6.5))[0][i["rle4"]] == pytest.approx(0.15)
    assert not kick.offset(_obs(env, 0.0, 10.0)).any()


def test_zero_offset_plays_the_base_exactly(env, ppo):
    """With no offset (straight ahead, longest distance) the aim kick returns the base's action."""
    kick = _aim_kick(ppo)
    kick.reset(env.actions)
    obs = _obs(env, 0.0, 10.0)
    assert np.array_equal(kick.act(obs, 0), ppo.act(obs, 0))


def test_aim_file_loads_and_is_a_multidir_kick(tmp_path):
    """A file with only aim tables loads; the kick says it is for the multidir task."""
    path = tmp_path / "aim.toml"
    path.write_text('name = "a"\nworld = 3\nbase = "ppo"\naim_full = 30.0\n[aim_left]\nrle2 = 0.1\n'
                    '[shorten]\nrle4 = -0.2\n')
    kick = load_kick(str(path))
    assert kick.meta["task"] == "multidir" and kick.aim.full_deg == 30.0
    assert kick.aim.aim_left == {"rle2": 0.1} and kick.aim.shorten == {"rle4": -0.2}


def test_a_cycle_window_limits_an_offset_to_its_cycles(env, ppo):
    """``rle2@4-8`` offsets cycles 4..8 only, adding to an all-cycle ``rle2`` gain."""
    aim = Aim(aim_left={"rle2": 0.1, "rle2@4-8": 0.2})
    kick = ReachKick("w", ppo, {}, 0.5, 0.5, aim=aim)
    col = 2 * kick._leg.index("rle2")
    rows = kick.offset(_obs(env, 45.0, 10.0))[:, col]
    assert rows[4:9] == pytest.approx([0.3] * 5)
    assert rows[:4] == pytest.approx([0.1] * 4) and rows[9:] == pytest.approx([0.1] * 9)
    kick.reset(env.actions)
    ppo.reset(env.actions)
    obs = _obs(env, 45.0, 10.0)
    kick.act(obs, 0)
    assert kick.act(obs, 5)[col] == pytest.approx(min(1.0, ppo.act(obs, 5)[col] + 0.3), abs=1e-6)


def test_residual_distances_scale_the_base_residual(env, ppo):
    """residual_distances [5, 8]: at 8 m and beyond the residual base plays as it is, at 5 m
    and below its base's base alone, half the residual at 6.5 m."""
    from kicklab.kicks.residual import combine

    kick = ReachKick("r", ppo, {}, 0.5, 0.5, aim=Aim(residual=(5.0, 8.0)))
    for distance, scale in ((8.0, 1.0), (10.0, 1.0), (5.0, 0.0), (3.0, 0.0), (6.5, 0.5)):
        obs = _obs(env, 0.0, distance)
        kick.reset(env.actions)
        ppo.reset(env.actions)
        got = [kick.act(obs, c) for c in range(3)]
        want = [combine(ppo.base.act(obs, c), scale * ppo.policy.act(obs, c)) for c in range(3)]
        assert all(np.allclose(g, w, atol=1e-6) for g, w in zip(got, want)), distance
    assert kick.meta["task"] == "multidir"


def test_residual_distances_file_round_trips_and_needs_a_residual_base(tmp_path, ppo):
    """A file with only residual_distances loads (and `kicklab tune aim` writes it back); on a
    base that is not a residual kick it is a one-line error."""
    from kicklab.tuning.aim import aim_toml

    path = tmp_path / "aim.toml"
    path.write_text('name = "a"\nworld = 3\nbase = "ppo"\nresidual_distances = [5.0, 8.0]\n')
    kick = load_kick(str(path))
    assert kick.aim.residual == (5.0, 8.0)
    path.write_text(aim_toml("a", "ppo", kick.aim, "test"))
    assert load_kick(str(path)).aim == kick.aim
    path.write_text('name = "a"\nbase = "keyframe"\nresidual_distances = [5.0, 8.0]\n')
    with pytest.raises(KicklabError, match="residual_distances: needs a residual base kick"):
        load_kick(str(path))


def test_residual_distances_kick_survives_packing_as_a_residual_base(tmp_path, env):
    """A residual run's base packed from a residual_distances file acts as the file does."""
    from kicklab.kicks.residual import pack_base, unpack_base

    path = tmp_path / "aim.toml"
    path.write_text('name = "a"\nworld = 3\nbase = "ppo"\nresidual_distances = [5.0, 8.0]\n')
    kick, back = load_kick(str(path)), unpack_base(*pack_base(path))
    assert back.aim.residual == (5.0, 8.0)
    obs = _obs(env, 10.0, 6.0)
    for k in (kick, back):
        k.reset(env.actions)
    assert all(np.array_equal(kick.act(obs, c), back.act(obs, c)) for c in range(3))


def test_distance_curves_interpolate_and_are_flat_beyond_their_ends():
    """A curve's value is its points' linear interpolation, its end values beyond them; a
    (lo, hi) pair is the curve from 1 to 0 (shorten) or 0 to 1 (residual)."""
    curve = ((3.0, 0.9), (4.8, 0.3), (4.9, 0.7), (8.0, 0.0))
    aim = Aim(shorten={"rle4": 0.3}, distances=curve, residual=((4.8, 0.0), (4.9, 1.0)))
    for d, share in ((2.0, 0.9), (3.0, 0.9), (3.9, 0.6), (4.85, 0.5), (6.45, 0.35), (9.0, 0.0)):
        assert aim.weights(0.0, d)["shorten"] == pytest.approx(share), d
    for d, scale in ((3.0, 0.0), (4.8, 0.0), (4.85, 0.5), (4.9, 1.0), (10.0, 1.0)):
        assert aim.residual_scale(d) == pytest.approx(scale), d
    pair = Aim(distances=(3.0, 7.0), residual=(5.0, 8.0))
    assert pair.weights(0.0, 4.0)["shorten"] == pytest.approx(0.75)
    assert pair.residual_scale(7.25) == pytest.approx(0.75)


def test_distance_curve_file_round_trips(tmp_path):
    """A file with curves for both distance fields loads, and `kicklab tune aim` writes it
    back."""
    from kicklab.tuning.aim import aim_toml

    path = tmp_path / "aim.toml"
    path.write_text('name = "a"\nworld = 3\nbase = "ppo"\naim_distances = [[3, 0.9], [8, 0]]\n'
                    'residual_distances = [[4.8, 0.0], [4.9, 1.0], [9.0, 0.5]]\n'
                    '[shorten]\nrle4_speed = -1.0\n')
    kick = load_kick(str(path))
    assert kick.aim.distances == ((3.0, 0.9), (8.0, 0.0))
    assert kick.aim.residual_scale(9.5) == pytest.approx(0.5)
    path.write_text(aim_toml("a", "ppo", kick.aim, "test"))
    assert load_kick(str(path)).aim == kick.aim


def test_tune_aim_keeps_the_start_when_no_candidate_beats_it():
    """The aim search keeps whichever of best candidate, CMA-ES mean and start scores highest
    on the test seeds, the earlier one on a tie."""
    from kicklab.tuning.aim import keep_best

    x = [np.full(2, k) for k in range(3)]
    assert keep_best([("best", x[0], 62.0), ("mean", x[1], 60.0),
                      ("start", x[2], 64.0)])[0] == "start"
    label, gains = keep_best([("best", x[0], 64.0), ("mean", x[1], 64.0), ("start", x[2], 60.0)])
    assert label == "best" and gains is x[0]


def test_tune_curve_steps_where_the_residual_choice_changes():
    """The curve search's curves pass through every grid choice, and step half way between
    two points whose residual choice differs, the shorten share stepping with it."""
    from kicklab.tuning.curve import STEP, curves

    short, resid = curves([3.0, 4.0, 5.0], [(0.6, 0.0), (0.3, 0.0), (0.7, 1.0)])
    aim = Aim(shorten={"rle4": 0.1}, distances=short, residual=resid)
    for d, share, scale in ((3.0, 0.6, 0.0), (3.5, 0.45, 0.0), (4.0, 0.3, 0.0),
                            (4.5 - STEP, 0.3, 0.0), (4.5 + STEP, 0.7, 1.0), (5.0, 0.7, 1.0)):
        assert aim.weights(0.0, d)["shorten"] == pytest.approx(share), d
        assert aim.residual_scale(d) == pytest.approx(scale), d
    assert curves([3.0, 4.0], [(0.5, None), (0.2, None)])[1] is None


@pytest.mark.parametrize("body,where", [
    ('[aim_left]\n"rle2@9-4" = 0.1\n', "aim_left.rle2@9-4"),
    ('[aim_left]\n"rle2@3-18" = 0.1\n', "aim_left.rle2@3-18"),
    ('[aim_left]\n"rle9@3-5" = 0.1\n', "aim_left.rle9@3-5"),
    ("aim_full = 0\n[aim_left]\nrle2 = 0.1\n", "aim_full"),
    ("aim_distances = [10.0, 3.0]\n[aim_left]\nrle2 = 0.1\n", "aim_distances"),
    ("aim_distances = 5\n[aim_left]\nrle2 = 0.1\n", "aim_distances"),
    ("[aim_right]\nrle9 = 0.1\n", "aim_right.rle9"),
    ("[shorten]\nrle4 = 2.0\n", "shorten.rle4"),
    ("reach_ref = 0.2\n[aim_left]\nrle2 = 0.1\n", "reach_span"),
    ("", "gain"),
    ("residual_distances = [8.0, 5.0]\n", "residual_distances"),
    ("residual_distances = [5.0]\n", "residual_distances"),
    ("residual_distances = [[5.0, 0.0]]\n", "residual_distances"),
    ("residual_distances = [[5.0, 0.0], [4.0, 1.0]]\n", "residual_distances"),
    ("aim_distances = [[3.0, 1.5], [8.0, 0.0]]\n[shorten]\nrle4 = 0.1\n", "aim_distances"),
    ("aim_distances = [[3.0, 1.0], [8.0]]\n[shorten]\nrle4 = 0.1\n", "aim_distances"),
    ("aim_distances = [[3.0, 1.0], 8.0]\n[shorten]\nrle4 = 0.1\n", "aim_distances"),
])
def test_bad_aim_file_is_one_line_naming_file_and_field(tmp_path, body, where):
    """Each bad aim file is one KicklabError line naming the file and the field."""
    path = tmp_path / "aim.toml"
    path.write_text(f'name = "a"\nworld = 3\nbase = "ppo"\n{body}')
    with pytest.raises(KicklabError) as info:
        load_kick(str(path))
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: {where}")


def test_tune_aim_file_round_trips(tmp_path, ppo):
    """The aim search's layout places each gain in its table and entry, and the file it
    writes loads back to the same offsets."""
    from kicklab.tuning.aim import aim_of, aim_toml, entries

    keys = entries("naotoe", "right", "both")
    assert len(keys) == 14 and all(k.startswith("rle") for k in keys)
    assert sum(k.endswith("_speed") for k in keys) == 7
    layout = [("shorten", "rle4_speed"), ("aim_left", "rle2"), ("aim_right", "rle6@5-8")]
    aim = aim_of(layout, [-0.5, 0.1, 0.2], Aim(distances=(3.0, 6.0)))
    path = tmp_path / "aim.toml"
    path.write_text(aim_toml("a", "ppo", aim, "test"))
    back = load_kick(str(path))
    assert back.aim == aim
    assert back._aim["shorten"][0, 2 * back._leg.index("rle4") + 1] == -0.5
    assert back._aim["aim_left"][0, 2 * back._leg.index("rle2")] == 0.1
    wide = aim_of(layout, [-1.3, 0.1, 1.2], Aim(distances=(3.0, 6.0)))
    assert wide.shorten["rle4_speed"] == -1.0 and wide.aim_right["rle6@5-8"] == 1.0
    path.write_text(aim_toml("a", "ppo", wide, "test"))
    assert load_kick(str(path)).aim == wide  # a gain past the file's limit is clipped
    zero = aim_of(layout, [0.0, 0.0, 0.0], Aim(distances=(3.0, 6.0)))
    path.write_text(aim_toml("a", "ppo", zero, "", zeros=True))  # a candidate at the start
    assert load_kick(str(path)).aim == zero
