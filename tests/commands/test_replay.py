"""`kicklab replay`: a recorded SimSpark motion replays and compares; bad files are one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from kicklab.cli import cli
from tests.commands.checks import assert_one_line_error

#: copies of a few recordings of the real server (tests/data/simspark/README.md)
REPLAYS = Path(__file__).resolve().parents[1] / "data" / "simspark"


HEADER = ("cycle,he1,he2,lae1,lae2,lae3,lae4,rae1,rae2,rae3,rae4,lle1,lle2,lle3,lle4,lle5,"
          "lle6,lle7,rle1,rle2,rle3,rle4,rle5,rle6,rle7")


def _log(tmp_path: Path, lines: list[str], header: str = HEADER) -> str:
    path = tmp_path / "c.csv"
    path.write_text("\n".join([header, *lines]) + "\n")
    return str(path)


def _zeros(n: int = 24) -> str:
    return ",".join(["0"] * n)


def test_a_log_replays_and_prints_its_outcome(runner, tmp_path):
    """A short log of zero commands replays (to row 500) and prints the outcome table."""
    result = runner.invoke(cli, ["replay", _log(tmp_path, [f"0,{_zeros()}", f"1,{_zeros()}"]),
                                 "--plot", "p.png"])
    assert result.exit_code == 0, result.output
    assert "top ball speed" in result.output and (tmp_path / "p.png").stat().st_size > 0


@pytest.mark.parametrize("header, lines, needles", [
    (HEADER.replace(",rle7", ""), [f"0,{_zeros(23)}"], ["line 1", "missing column 'rle7'"]),
    (HEADER + ",xyz", [f"0,{_zeros(25)}"], ["line 1, column 26 'xyz'", "extra column"]),
    (HEADER.replace("rle6", "rle9"), [f"0,{_zeros()}"], ["'rle9'", "no effector"]),
    (HEADER, [f"0,{_zeros(23)},nan"], ["line 2, column rle7", "not a finite number"]),
    (HEADER, [f"0,abc,{_zeros(23)}"], ["line 2, column he1", "'abc' is not a number"]),
    (HEADER, [f"0,{_zeros()}", f"5,{_zeros()}"], ["line 3, column cycle", "expected cycle 1"]),
    (HEADER, [f"0,{_zeros(20)}"], ["line 2", "21 values"]),
])
def test_bad_log_is_one_line_naming_row_and_column(runner, tmp_path, header, lines, needles):
    """A log with a missing or extra column, an unknown effector, a NaN, a non-number, a
    cycle out of order or a short row is one line naming the file, the line and the column."""
    result = runner.invoke(cli, ["replay", _log(tmp_path, lines, header)])
    assert_one_line_error(result, "c.csv", *needles)


def test_log_for_another_robot_is_refused(runner, tmp_path):
    """A NAOToe log (toe columns) replayed with --robot nao is one line naming the column."""
    result = runner.invoke(cli, ["replay", _log(tmp_path, [f"0,{_zeros()}"]), "--robot", "nao"])
    assert_one_line_error(result, "'lle7'", "robot 'nao' has no effector")


def test_bad_ball_and_outputs(runner, tmp_path):
    """--ball that is not X,Y[,Z] and an output of the wrong kind are one line each."""
    log = _log(tmp_path, [f"0,{_zeros()}"])
    assert_one_line_error(runner.invoke(cli, ["replay", log, "--ball", "1"]), "--ball")
    assert_one_line_error(runner.invoke(cli, ["replay", log, "--plot", "p.jpg"]), ".png")
    assert_one_line_error(runner.invoke(cli, ["replay", "no-such.csv"]), "no-such.csv")


def test_recording_of_another_motion_is_refused(runner, tmp_path):
    """--run of another motion's recording, or a log longer than the recording's motion, is
    one line naming both files."""
    m1, m7a = str(REPLAYS / "M1_commands.csv"), str(REPLAYS / "M7a_run.csv")
    assert_one_line_error(runner.invoke(cli, ["replay", m1, "--run", m7a]),
                          "is beyond the recording", "M7a_run.csv")
    short = tmp_path / "M7a_short.csv"
    lines = (REPLAYS / "M7a_commands.csv").read_text().splitlines()
    short.write_text("\n".join(lines[:60]) + "\n")
    assert_one_line_error(runner.invoke(cli, ["replay", str(short), "--run", m7a]),
                          "is not a recording of", "93 rows")
    rows = [line.split(",") for line in lines]
    rows[4][rows[0].index("rle4")] = "1.5"  # row 3 of the motion: another command
    (tmp_path / "m.csv").write_text("\n".join(",".join(r) for r in rows) + "\n")
    assert_one_line_error(runner.invoke(cli, ["replay", str(tmp_path / "m.csv"), "--run", m7a]),
                          "is not a recording of", "row 3 sent rle4")


def test_recorded_crouch_replays_within_the_trace_targets(runner, tmp_path):
    """The recorded M5b crouch (both legs, toes bent) replays within every trace target
    (joint RMS <= 1 deg, torso height <= 2 mm, lateral <= 5 mm, yaw <= 2 deg) and stands, as
    in the real server; the table says pass and the PNG is written."""
    from kicklab.replay import compare, replay_log

    sim, real = replay_log(REPLAYS / "M5b_commands.csv", REPLAYS / "M5b_run.csv")
    c = compare(sim, real)
    assert all(c.passes().values()), c
    assert c.rows_compared == 501 and c.fell == (False, False)
    result = runner.invoke(cli, ["replay", str(REPLAYS / "M5b_commands.csv"), "--run",
                                 str(REPLAYS / "M5b_run.csv"), "--plot", "m5b.png"])
    assert result.exit_code == 0, result.output
    assert "FAIL" not in result.output and (tmp_path / "m5b.png").stat().st_size > 0


@pytest.mark.parametrize("motion", ["M1", "M7a"])
def test_weight_shift_and_slow_kick_replay_as_the_real_server(motion):
    """The recorded weight shift (M1) and slow right kick (M7a) replay within every trace
    target before the ball is touched, stand as in the server, and M7a's ball ends within
    15% of the server's distance with its top speed within 20% (+16% measured)."""
    from kicklab.replay import compare, replay_log

    c = compare(*replay_log(REPLAYS / f"{motion}_commands.csv", REPLAYS / f"{motion}_run.csv"))
    assert all(c.passes().values()), c
    ours, theirs = c.ball_distance
    assert abs(ours - theirs) <= 0.15 * theirs + 1e-4  # M1 has no ball: both ~0
    ours, theirs = c.top_ball_speed
    assert abs(ours - theirs) <= 0.20 * theirs + 1e-4  # M1 has no ball: both ~0
