"""kicklab eval's library: ranges, plans, grid cells, output folder, joint traces."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from kicklab import evalreport as er
from kicklab.errors import KicklabError
from kicklab.evaluation import HELD_OUT_SEED, EngineSettings, kick_info
from kicklab.ranges import MAX_RANGE_VALUES, parse_range
from kicklab.traces import CONTACT_MOVE, effectors, parse_joints, trace_joints


# --- ranges ----------------------------------------------------------------------------------
def test_range_includes_both_ends():
    """A:B:STEP runs from A to B inclusive in STEP increments."""
    assert parse_range("-30:30:10") == (-30, -20, -10, 0, 10, 20, 30)
    assert parse_range("3:10:1") == tuple(float(v) for v in range(3, 11))
    assert parse_range("0.1:0.3:0.1") == (0.1, 0.2, 0.3)


def test_range_of_one_number_is_one_value():
    """A single number, or A:A:STEP, is one value."""
    assert parse_range("5") == (5.0,)
    assert parse_range("5:5:1") == (5.0,)


@pytest.mark.parametrize("text, needle", [("3:10:0", "STEP must be positive"),
                                          ("3:10:-1", "STEP must be positive"),
                                          ("10:3:1", "must not exceed"),
                                          ("a:b:c", "A:B:STEP"), ("3:10", "A:B:STEP"),
                                          ("", "A:B:STEP"), ("0:inf:1", "A:B:STEP"),
                                          (f"0:{MAX_RANGE_VALUES}:1", "more than")])
def test_bad_ranges_are_one_line_errors(text, needle):
    """Step 0 or negative, reversed, non-numeric and huge ranges are user errors."""
    with pytest.raises(KicklabError, match=needle):
        parse_range(text, "--directions")


# --- plans -----------------------------------------------------------------------------------
def _info(task="straight", ref="keyframe", robot="naotoe"):
    from kicklab.evaluation import KickInfo

    return KickInfo(ref, robot, task)


def test_held_out_plan_starts_at_the_offset_seed():
    """--seed S makes the held-out seeds HELD_OUT_SEED + S, + S + 1, ..."""
    plan = er.make_plan([_info()], 4, seed=7)
    assert [s.seed for s in plan.scenarios] == [HELD_OUT_SEED + 7 + i for i in range(4)]
    assert plan.seeds() == {"first": HELD_OUT_SEED + 7, "last": HELD_OUT_SEED + 10, "count": 4}


def test_grid_plan_visits_every_cell_per_cell_times():
    """An aim grid has per_cell scenarios for every (direction, distance), each fixing both."""
    grid = er.AimGrid((-10.0, 10.0), (5.0, 6.0, 7.0), 2)
    plan = er.make_plan([_info("multidir")], 2, grid=grid)
    assert len(plan.scenarios) == 12 and len({s.seed for s in plan.scenarios}) == 12
    cells = [(s.direction_deg, s.distance) for s in plan.scenarios]
    assert sorted(set(cells)) == sorted(grid.cells())
    assert all(cells.count(c) == 2 for c in grid.cells())


def test_grid_plan_refuses_a_straight_kick():
    """--multi-dir-grid with a straight kick (either of the two) is a user error."""
    grid = er.AimGrid((0.0,), (5.0,), 1)
    with pytest.raises(KicklabError, match="straight kick"):
        er.make_plan([_info("multidir", "a"), _info("straight", "b")], 1, grid=grid)


def test_out_dir_checks(tmp_path):
    """An existing output folder needs force; a file there is refused either way."""
    assert er.check_out_dir(tmp_path / "new", force=False) == tmp_path / "new"
    with pytest.raises(KicklabError, match="--force"):
        er.check_out_dir(tmp_path, force=False)
    assert er.check_out_dir(tmp_path, force=True) == tmp_path
    (tmp_path / "f").write_text("x")
    with pytest.raises(KicklabError, match="is a file"):
        er.check_out_dir(tmp_path / "f", force=True)
    with pytest.raises(KicklabError, match="does not exist"):
        er.check_out_dir(tmp_path / "no" / "such", force=False)


def test_default_out_dir_names_the_kicks(tmp_path):
    """eval-<kick>, eval-<kick>-vs-<other>; a kick file is named by its stem."""
    assert str(er.default_out_dir([_info(ref="ppo")])) == "eval-ppo"
    other = _info(ref=str(tmp_path / "mine.kick"))
    assert str(er.default_out_dir([_info(ref="ppo"), other])) == "eval-ppo-vs-mine"


# --- playing, grids and outputs --------------------------------------------------------------
@pytest.fixture(scope="module")
def grid_run():
    """ppo-multidir over a 2 x 1 aim grid, one episode per cell, and its plan."""
    grid = er.AimGrid((-10.0, 10.0), (5.0,), 1)
    plan = er.make_plan([kick_info("ppo-multidir")], 1, grid=grid)
    return plan, er.run_plan(plan, EngineSettings(workers=1))


def test_grid_cells_are_the_cells_episodes(grid_run):
    """Each cell's summary is that of the episodes played with its desired target."""
    plan, (ev,) = grid_run
    cells = er.grid_cells(ev, plan.grid)
    assert [(c.direction_deg, c.distance) for c in cells] == plan.grid.cells()
    for cell, result in zip(cells, ev.results):
        assert result.desired_direction_deg == pytest.approx(cell.direction_deg)
        if result.invalid is None:
            assert cell.summary.reward_mean == pytest.approx(result.reward)
    matrix = er.reward_matrix(cells, plan.grid)
    assert np.shape(matrix) == (1, 2)


def test_outputs_of_a_grid(grid_run, tmp_path):
    """write_outputs writes records, summary, scatter, grid.csv and heatmap; --force cleans."""
    plan, evaluations = grid_run
    (tmp_path / "difference.png").write_text("stale")
    out = er.write_outputs(tmp_path, plan, evaluations, EngineSettings(workers=1))
    names = sorted(p.name for p in out.files)
    assert names == ["grid.csv", "heatmap.png", "records.csv", "scatter.png", "summary.json"]
    assert not (tmp_path / "difference.png").exists()
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert (doc["kick"], doc["robot"], doc["task"]) == ("ppo-multidir", "naotoe", "multidir")
    assert doc["interrupted"] is False and doc["scenarios"] == "aim-grid"
    assert doc["grid"] == {"directions_deg": [-10.0, 10.0], "distances": [5.0], "per_cell": 1}
    with open(tmp_path / "grid.csv") as f:
        assert len(list(csv.DictReader(f))) == 2
    with open(tmp_path / "records.csv") as f:
        assert [int(r["seed"]) for r in csv.DictReader(f)] == [HELD_OUT_SEED, HELD_OUT_SEED + 1]


def test_ctrl_c_keeps_the_played_episodes(tmp_path):
    """Ctrl-C after the first episode: it is kept, the second kick is not played, and the
    summary says interrupted."""
    plan = er.make_plan([kick_info("keyframe"), kick_info("keyframe-nao")], 3)

    def stop(kick: int, done: int, _result) -> None:
        raise KeyboardInterrupt

    evaluations = er.run_plan(plan, EngineSettings(workers=1), stop)
    assert len(evaluations) == 1 and evaluations[0].interrupted
    assert len(evaluations[0].played()) == 1
    er.write_outputs(tmp_path, plan, evaluations, EngineSettings(workers=1))
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["interrupted"] is True and doc["played"] == 1 and doc["vs"]["played"] == 0


# --- joint traces ----------------------------------------------------------------------------
def test_unknown_joint_lists_the_valid_ones():
    """A joint the robot lacks is an error naming every valid effector (NAO: no toes)."""
    assert parse_joints(["rle7,lle7", "rle7"], "naotoe") == ("rle7", "lle7")
    with pytest.raises(KicklabError, match="unknown joint rle7.*valid: he1"):
        parse_joints(["rle7"], "nao")
    assert "rle7" not in effectors("nao") and "rle7" in effectors("naotoe")


def test_trace_is_the_evaluated_episode():
    """The traced episode is the engine's episode of the same scenario; the trace covers
    the kick, the ball is first hit during the learning cycles and the joint moves then."""
    info = kick_info("keyframe")
    plan = er.make_plan([info], 1)
    (ev,) = er.run_plan(plan, EngineSettings(workers=1))
    trace = trace_joints(info, plan.scenarios[0], ("rle7",))
    assert trace.result.distance == ev.results[0].distance
    assert trace.cycles[0] < 0 < trace.kick_cycles < trace.cycles[-1]
    assert trace.angles_deg.shape == (len(trace.cycles), 1)
    assert trace.contact_cycle is not None and 1 <= trace.contact_cycle <= trace.kick_cycles
    kick = (trace.cycles >= 1) & (trace.cycles <= trace.kick_cycles)
    assert np.ptp(trace.angles_deg[kick, 0]) > 1.0  # the toe moves during the kick
    assert ev.results[0].distance > 10 * CONTACT_MOVE
