"""Invariants of kick files and loading."""

import pytest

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
    assert isinstance(kick, KeyframeKick) and kick.robot == "naotoe"
    assert sum(p.cycles for p in kick.phases) <= 18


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
