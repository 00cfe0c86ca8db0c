"""Invariants of kickable-area maps: grid cells, start draws, areas and a real tiny map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kicklab.area import (
    AreaGrid,
    AreaMap,
    CellStats,
    default_y,
    parse_cells,
    parse_threshold,
    run_area,
    training_rectangle,
)
from kicklab.areaplots import area_figure, outline_segments
from kicklab.errors import KicklabError
from kicklab.evaluation import NO_TRIGGER, EngineSettings, KickInfo, evaluate, kick_info

KEYFRAME = KickInfo("keyframe", "naotoe", "straight")


def _map(rewards: list[list[float]], xs, ys) -> AreaMap:
    grid = AreaGrid(tuple(xs), tuple(ys), 1)
    cells = [CellStats(x, y, 1, 0 if math.isnan(r) else 1, r, 0.0, r)
             for x, row in zip(xs, rewards) for y, r in zip(ys, row)]
    return AreaMap(KEYFRAME, grid, cells)


def test_parse_cells_includes_the_end_and_the_step():
    """A:B:STEP gives A..B in STEP steps (B included) and STEP as the cell size."""
    values, step = parse_cells("-0.34:-0.09:0.025")
    assert len(values) == 11 and values[0] == -0.34 and values[-1] == pytest.approx(-0.09)
    assert step == 0.025


@pytest.mark.parametrize(("text", "needle"), [("0:1:0", "STEP"), ("0.1:0:0.05", "exceed"),
                                              ("0.1", "A:B:STEP"), ("a:b:c", "A:B:STEP")])
def test_parse_cells_refuses_bad_ranges(text, needle):
    """A zero step, a reversed range, one number or text are one-line errors."""
    with pytest.raises(KicklabError, match=needle) as e:
        parse_cells(text, "x range")
    assert "x range" in str(e.value) and "\n" not in str(e.value)


def test_threshold_share_and_absolute():
    """'50%' is half the best cell's reward; a number is itself; 0% or text is an error."""
    assert parse_threshold("50%").resolve(4.0) == 2.0
    assert parse_threshold("1.5").resolve(4.0) == 1.5
    for bad in ("0%", "150%", "much"):
        with pytest.raises(KicklabError):
            parse_threshold(bad)


def test_one_kick_per_cell_starts_at_the_centres():
    """With one kick per cell, the scenarios start at the cell centres, x outer, y inner."""
    grid = AreaGrid.parse("-0.2:-0.15:0.05", "0.03:0.08:0.05", 1)
    assert [s.start for s in grid.scenarios()] == grid.cells
    assert grid.cell_area_cm2 == pytest.approx(25.0)


def test_several_kicks_spread_over_their_cell():
    """More kicks per cell start inside the cell, all differently, the same draws each time."""
    grid = AreaGrid.parse("-0.2:-0.15:0.05", "0.03:0.08:0.05", 5)
    scenarios = grid.scenarios()
    assert scenarios == grid.scenarios() and len(scenarios) == 20
    assert len({s.seed for s in scenarios}) == 20
    for i, (x, y) in enumerate(grid.cells):
        starts = np.array([s.start for s in scenarios[5 * i:5 * i + 5]])
        assert np.all(np.abs(starts - (x, y)) <= (0.025, 0.025))
        assert len({tuple(p) for p in starts}) == 5


def test_kicks_per_cell_zero_refused():
    """Zero kicks per cell is an error."""
    with pytest.raises(KicklabError, match="kicks per cell"):
        AreaGrid.parse("-0.2:-0.15:0.05", "0.03:0.08:0.05", 0)


def test_area_counts_passing_cells_and_clips_to_the_rectangle():
    """The area is passing cells x cell area; the training part is their overlap with it."""
    # 2.5 cm cells centred at x -0.15 / -0.125 and y 0.0 / 0.025: the training rectangle
    # (x <= -0.15, y >= 0.005) overlaps the cell (-0.15, 0.025) over 1.25 x 2.5 cm
    amap = _map([[1.0, 3.0], [3.0, float("nan")]], (-0.15, -0.125), (0.0, 0.025))
    assert amap.area_cm2(2.0) == pytest.approx(2 * 6.25)
    assert amap.area_inside_cm2(2.0) == pytest.approx(1.25 * 2.5)
    assert amap.best().reward_mean == 3.0 and amap.passing(-10.0).sum() == 3
    assert amap.summary(2.0)["no_trigger_cells"] == 1


def test_outline_follows_the_border_of_passing_cells():
    """An L of three passing cells has an outline of 8 cell edges."""
    mask = np.array([[True, True], [True, False]])
    assert len(outline_segments(mask, np.arange(3.0), np.arange(3.0))) == 8


def test_left_leg_mirrors_rectangle_and_default_y():
    """A left-leg kick's training rectangle and default y range are the right's mirrored."""
    (_, (y0, y1)), (_, (l0, l1)) = training_rectangle("right"), training_rectangle("left")
    assert (l0, l1) == (-y1, -y0)
    right, _ = parse_cells(default_y("right"))
    left, _ = parse_cells(default_y("left"))
    assert np.allclose(sorted(-np.array(right)), left)


def test_tiny_map_matches_the_engine(tmp_path):
    """A map's cells are the engine's episodes from the cell centres; the figure is a PNG."""
    grid = AreaGrid.parse("-0.2:-0.15:0.05", "0.03:0.08:0.05", 1)
    info = kick_info("keyframe")
    amap = run_area(info, grid, EngineSettings(workers=1))
    direct = evaluate(info, grid.scenarios(), EngineSettings(workers=1)).results
    assert [c.reward_mean for c in amap.cells] == [r.reward for r in direct]
    assert all(c.valid == 1 for c in amap.cells)
    area_figure(amap, 1.0, tmp_path / "a.png")
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"


def test_start_without_trigger_is_an_empty_cell():
    """A start on the ball, where the walk-in falls, is a cell without a valid kick."""
    grid = AreaGrid((-0.09,), (0.005,), 1, 0.025, 0.025)
    amap = run_area(kick_info("keyframe"), grid, EngineSettings(workers=1))
    cell = amap.cells[0]
    assert (cell.kicks, cell.valid) == (1, 0) and math.isnan(cell.reward_mean)
    assert amap.area_cm2(-100.0) == 0.0
    assert NO_TRIGGER.startswith("no kick trigger")
