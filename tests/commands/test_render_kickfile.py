"""`kicklab render --kick FILE` with a broken keyframe file."""

from click.testing import CliRunner

from kicklab.cli import cli


def test_broken_kick_file_names_the_field(tmp_path):
    """A keyframe file with an out-of-range angle fails with one line naming the field."""
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "b"\nrobot = "naotoe"\n[[phase]]\ncycles = 2\n'
                   "joints.rle4 = { angle = 20, speed = 3.0 }\n")
    result = CliRunner().invoke(cli, ["render", str(tmp_path / "o.mp4"), "--kick", str(bad)])
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "phase[0].joints.rle4.angle" in lines[0], result.stderr
