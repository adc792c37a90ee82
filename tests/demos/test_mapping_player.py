"""Tests of the Bresenham explorer and the mapping player (no browser), and notebooks 01-02.

Oracles:

* Bresenham cells: a naive line written here with exact rational arithmetic (one cell per step of
  the major axis, the minor coordinate rounded half up), independent of the kit and of
  ``solutions``; its properties (end cells, ``max(|dx|, |dy|) + 1`` cells, 8-connected steps) are
  what :func:`cell_problems` must accept, and each single corruption of it is what it must reject.
* Mapping player: a plain loop over the scans with the same one-scan function, and the reference
  ``build_map`` (a separate in-place implementation that never calls ``integrate_scan``); a toy
  one-scan update that does not commute (``0.5 * logodds + k``), so that any scan skipped, repeated
  or taken out of order changes the map; call counts derived from the checkpoint rule.
* Notebooks: the stub notebooks run top to bottom through ``autograder.notebook.run_notebook`` with
  no cell error, and say in one line that an exercise is not implemented yet.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import ipywidgets as widgets
import nbformat
import numpy as np
import pytest
from matplotlib.figure import Figure

from autograder.notebook import run_notebook
from labkit.demos import (
    BresenhamExplorer,
    BresenhamExplorerWidget,
    MappingPlayer,
    MappingPlayerWidget,
    bresenham_explorer,
    mapping_player,
)
from labkit.demos.bresenham_explorer import cell_problems
from labkit.demos.mapping_player import strided_geometry
from labkit.grid import GridSpec, seed_lab_grid
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world import load_log
from labkit.world.log import RunLog
from labkit.world.make_logs import LOGS_DIR
from solutions.occupancy_mapping import build_map, integrate_scan

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
NB01 = NOTEBOOKS / "01_grids_and_bresenham.ipynb"
NB02 = NOTEBOOKS / "02_occupancy_mapping.ipynb"


def naive_line(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    """One cell per major step; the minor coordinate is the ideal one rounded half up, exactly."""
    dx, dy = x1 - x0, y1 - y0
    m = max(abs(dx), abs(dy))
    if m == 0:
        return np.array([[x0, y0]])
    rows = []
    for t in range(m + 1):
        fx, fy = Fraction(x0) + Fraction(t * dx, m), Fraction(y0) + Fraction(t * dy, m)
        rows.append([int(np.floor(fx + Fraction(1, 2))), int(np.floor(fy + Fraction(1, 2)))])
    return np.array(rows, dtype=np.int64)


def stub(*args: object) -> None:
    raise NotImplementedError


# ----------------------------------------------------------------------------- cell_problems
ENDS = [(0, 0, 7, 3), (0, 0, -7, 3), (2, -1, -3, -9), (0, 0, 0, 5), (4, 4, 4, 4), (-5, 2, 5, -2)]


@pytest.mark.parametrize("ends", ENDS, ids=str)
def test_cell_problems_accepts_a_correct_line(ends: tuple[int, int, int, int]) -> None:
    assert cell_problems(naive_line(*ends), ends[:2], ends[2:]) == []


def test_cell_problems_names_each_corruption() -> None:
    good = naive_line(0, 0, 7, 3)
    assert any("ends at" in p for p in cell_problems(good[:-1], (0, 0), (7, 3)))
    assert any("starts at" in p for p in cell_problems(good[1:], (0, 0), (7, 3)))
    gap = np.delete(good, 3, axis=0)
    problems = cell_problems(gap, (0, 0), (7, 3))
    assert any("max(|dx|, |dy|) + 1 = 8" in p for p in problems)
    assert any("not to a neighbour" in p for p in problems)
    assert cell_problems(good[:, :1], (0, 0), (7, 3)) == [
        "returned shape (8, 1), expected (n, 2) rows [ix, iy]"
    ]
    assert cell_problems(good + 0.5, (0, 0), (7, 3)) == ["returned cells that are not integers"]


# ----------------------------------------------------------------------------- explorer
def test_explorer_cells_are_the_given_implementations() -> None:
    calls = []

    def spy(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        calls.append((x0, y0, x1, y1))
        return naive_line(x0, y0, x1, y1)

    ex = BresenhamExplorer(spy, start=(1, 2), end=(-6, 9), span=10)
    for ends in ENDS:
        ex.set_endpoints(*ends)
        np.testing.assert_array_equal(ex.cells(), naive_line(*ends))
        assert calls[-1] == ends
        assert ex.problems() == []


def test_explorer_reports_a_wrong_implementation() -> None:
    def horizontal(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        return np.array([[x, y0] for x in range(x0, x1 + 1)])

    ex = BresenhamExplorer(horizontal, start=(0, 0), end=(3, 2))
    assert ex.problems() == ["ends at [3, 0], not at the end cell [3, 2]"]


def test_explorer_calls_the_traversal_with_the_cell_centres() -> None:
    seen = []

    def traversal(start, end, origin, resolution):
        seen.append((tuple(start), tuple(end), tuple(origin), resolution))
        return np.array([[0, 0]])

    ex = BresenhamExplorer(naive_line, traversal, start=(-2, 3), end=(4, -1))
    assert ex.traversal() is not None and ex.traversal_note == ""
    assert seen == [((-1.5, 3.5), (4.5, -0.5), (0.0, 0.0), 1.0)]
    ex_stub = BresenhamExplorer(naive_line, stub)
    assert ex_stub.traversal() is None
    assert ex_stub.traversal_note == "stub is not implemented yet"
    assert BresenhamExplorer(naive_line).traversal() is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"bresenham_fn": 3}, "bresenham"),
        ({"bresenham_fn": naive_line, "traversal_fn": "no"}, "traversal_fn"),
        ({"bresenham_fn": naive_line, "span": 0}, "span"),
        ({"bresenham_fn": naive_line, "end": (11, 0)}, "x1"),
        ({"bresenham_fn": naive_line, "start": (0, 1.5)}, "y0"),
    ],
)
def test_explorer_rejects_bad_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises((TypeError, ValueError), match=match):
        BresenhamExplorer(**kwargs)


def test_explorer_draws_its_cells_and_the_ideal_line() -> None:
    ex = BresenhamExplorer(naive_line, start=(0, 0), end=(5, 2), span=6)
    ax = Figure().add_subplot()
    assert ex.draw(ax, show_traversal=False) == []
    ideal = [line for line in ax.lines if line.get_label() == "ideal line"]
    assert len(ideal) == 1
    np.testing.assert_allclose(ideal[0].get_xydata(), [[0.5, 0.5], [5.5, 2.5]])
    assert ax.get_xlim() == (-7.0, 7.0)
    assert "8-connected" in ax.get_title()


def test_explorer_widget_sliders_recompute_and_redraw() -> None:
    demo = BresenhamExplorerWidget(BresenhamExplorer(naive_line, start=(0, 0), end=(7, 3)))
    assert demo.frames == 1 and demo.last_png.startswith(b"\x89PNG")
    assert demo.status.value == "8 cells"  # max(7, 3) + 1
    demo.x1.value = -4
    demo.y1.value = 9  # steep: max(4, 9) + 1 = 10 cells
    assert demo.frames == 3
    assert demo.explorer.end == (-4, 9)
    np.testing.assert_array_equal(demo.explorer.last_cells, naive_line(0, 0, -4, 9))
    assert demo.status.value == "10 cells"


def test_explorer_widget_reuses_its_axes_and_leaves_no_stale_artists() -> None:
    demo = BresenhamExplorerWidget(BresenhamExplorer(naive_line, start=(0, 0), end=(7, 3)))
    ax = demo._ax
    n_children = len(ax.get_children())
    for x1 in (2, -3, 7):
        demo.x1.value = x1
    assert demo._ax is ax
    assert len(ax.get_children()) == n_children


def test_explorer_widget_shows_an_error_instead_of_raising() -> None:
    def broken(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        if x1 < 0:
            raise ZeroDivisionError("oops")
        return naive_line(x0, y0, x1, y1)

    demo = BresenhamExplorerWidget(BresenhamExplorer(broken))
    demo.x1.value = -2
    assert demo.status.value == "error: ZeroDivisionError: oops"
    demo.x1.value = 2  # and it recovers: (0, 0) -> (2, 3), max(2, 3) + 1 cells
    assert demo.status.value == "4 cells"


def test_explorer_with_a_stub_raises_before_anything_is_shown() -> None:
    with pytest.raises(NotImplementedError):
        bresenham_explorer(stub)


def test_explorer_factory_returns_a_vbox_with_its_demo() -> None:
    box = bresenham_explorer(naive_line, stub, start=(1, 1), end=(4, 3), span=5)
    assert isinstance(box, widgets.VBox)
    assert box.demo.explorer.start == (1, 1) and box.demo.x0.max == 5
    assert "not implemented yet" in box.demo.status.value  # the traversal stub


def test_redraws_print_nothing_without_a_kernel(capsys: pytest.CaptureFixture[str]) -> None:
    demo = BresenhamExplorerWidget(BresenhamExplorer(naive_line))
    demo.x1.value = 3
    assert capsys.readouterr().out == ""


# ----------------------------------------------------------------------------- player
def toy_log(n_scans: int = 7, n_beams: int = 4) -> RunLog:
    rng = np.random.default_rng(5)
    poses = np.column_stack(
        [rng.uniform(1, 3, n_scans), rng.uniform(1, 3, n_scans), rng.uniform(-3, 3, n_scans)]
    )
    return RunLog(
        name="toy",
        source="test",
        scan_geometry=ScanGeometry(-1.0, 0.5, n_beams, 0.1, 2.0),
        scan_t=np.arange(n_scans) * 0.1,
        scan_ranges=rng.uniform(0.2, 2.5, (n_scans, n_beams)),
        scan_pose=poses,
        scan_odom_pose=poses,
    )


def halve_and_add(logodds, grid, pose, ranges, geometry, params):
    """A one-scan update that does not commute: 0.5 * logodds + pose_x + n_beams."""
    return 0.5 * np.asarray(logodds) + pose[0] + len(ranges)


def loop_oracle(log: RunLog, grid: GridSpec, update, k: int, stride: int = 1) -> np.ndarray:
    geometry = strided_geometry(log.scan_geometry, stride)
    lo = np.full(grid.shape, MappingParams().l_prior)
    for i in range(k + 1):
        lo = update(lo, grid, log.scan_pose[i], log.scan_ranges[i, ::stride], geometry, None)
    return lo


def test_player_maps_follow_the_scans_in_order_forward_and_back() -> None:
    log, grid = toy_log(), GridSpec(1.0, 3, 2)
    player = MappingPlayer(log, grid, halve_and_add, checkpoint_every=3)
    for k in (4, 6, 1, 5, 0, -1, 2):
        np.testing.assert_allclose(player.map_at(k), loop_oracle(log, grid, halve_and_add, k))


def test_player_steps_cost_one_call_and_back_steps_restart_at_a_checkpoint() -> None:
    log, grid = toy_log(n_scans=130), GridSpec(1.0, 2, 2)
    player = MappingPlayer(log, grid, halve_and_add, checkpoint_every=50)
    player.map_at(120)
    assert player.calls == 121
    player.map_at(121)
    assert player.calls == 122
    player.map_at(60)  # nearest checkpoint at or before 60: scan 50 -> 10 calls
    assert player.calls == 132
    player.map_at(40)  # checkpoint 0 -> 40 calls
    assert player.calls == 172


def test_player_map_is_not_aliased_to_its_cache() -> None:
    player = MappingPlayer(toy_log(), GridSpec(1.0, 2, 2), halve_and_add)
    m = player.map_at(3)
    m[:] = 1e9
    np.testing.assert_allclose(
        player.map_at(3), loop_oracle(player.log, player.grid, halve_and_add, 3)
    )


@pytest.mark.parametrize("stride", [1, 64])
def test_player_map_equals_build_map_on_a_recorded_run(stride: int) -> None:
    log = load_log(LOGS_DIR / "lab_room_kinect.npz")
    sub = RunLog(
        name="sub",
        source="test",
        scan_geometry=log.scan_geometry,
        scan_t=log.scan_t[:40],
        scan_ranges=log.scan_ranges[:40],
        scan_pose=log.scan_pose[:40],
        scan_odom_pose=log.scan_odom_pose[:40],
    )
    grid, params = seed_lab_grid(), MappingParams.seed_lab()
    player = MappingPlayer(sub, grid, integrate_scan, params=params, beam_stride=stride)
    np.testing.assert_allclose(
        player.map_at(39), build_map(sub, grid, params, beam_stride=stride), atol=1e-9
    )
    assert player.geometry.n_beams == len(range(0, 640, stride))


def test_player_parameter_changes_rebuild_from_the_first_scan() -> None:
    log, grid = toy_log(), GridSpec(0.5, 8, 8)
    player = MappingPlayer(log, grid, integrate_scan)
    player.map_at(6)
    assert not player.set_params(p_occ=0.9, p_free=0.4, clamp=5.0, beam_stride=1)
    assert player.rebuilds == 0
    assert player.set_params(p_occ=0.7, clamp=2.0, beam_stride=2)
    assert player.rebuilds == 1
    expected = build_map(log, grid, MappingParams(p_occ=0.7, l_min=-2.0, l_max=2.0), beam_stride=2)
    np.testing.assert_allclose(player.map_at(6), expected, atol=1e-12)
    with pytest.raises(ValueError, match="p_free"):
        player.set_params(p_free=1.0)
    assert player.params.p_occ == 0.7  # nothing changed


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"log": RunLog(name="empty", source="test")}, ValueError, "at least one scan"),
        ({"grid": (3, 3)}, ValueError, "GridSpec"),
        ({"integrate_scan_fn": None}, TypeError, "integrate_scan"),
        ({"beam_stride": 0}, ValueError, "beam_stride"),
        ({"params": {"p_occ": 0.9}}, ValueError, "MappingParams"),
    ],
)
def test_player_rejects_bad_arguments(kwargs: dict, error: type, match: str) -> None:
    args = {"log": toy_log(), "grid": GridSpec(1.0, 2, 2), "integrate_scan_fn": halve_and_add}
    with pytest.raises(error, match=match):
        MappingPlayer(**{**args, **kwargs})


def test_player_refuses_a_map_of_the_wrong_shape_and_bad_indices() -> None:
    player = MappingPlayer(toy_log(), GridSpec(1.0, 2, 2), lambda *a: np.zeros(3))
    with pytest.raises(ValueError, match=r"expected a log-odds map of the grid's shape \(2, 2\)"):
        player.map_at(0)
    with pytest.raises(IndexError, match=r"-1 \.\. 6"):
        player.map_at(7)


def test_player_widget_sliders_recompute() -> None:
    log = toy_log(n_scans=20, n_beams=40)
    demo = MappingPlayerWidget(MappingPlayer(log, GridSpec(0.5, 8, 8), integrate_scan))
    assert demo.frames == 1 and demo.last_png.startswith(b"\x89PNG")
    assert demo.beam_stride.max == 4  # down to 10 of 40 beams
    demo.scan.value = 13  # the 13th scan: index 12
    assert demo.player.k == 12 and demo.frames == 2
    assert demo.status.value.startswith("scan 13 of 20")
    demo.p_occ.value = 0.75
    assert demo.player.params.p_occ == 0.75 and demo.player.rebuilds == 1
    demo.beam_stride.value = 4
    assert demo.player.geometry.n_beams == 10 and demo.player.rebuilds == 2
    expected = build_map(
        RunLog(
            name="first13",
            source="test",
            scan_geometry=log.scan_geometry,
            scan_t=log.scan_t[:13],
            scan_ranges=log.scan_ranges[:13],
            scan_pose=log.scan_pose[:13],
            scan_odom_pose=log.scan_odom_pose[:13],
        ),
        demo.player.grid,
        MappingParams(p_occ=0.75),
        beam_stride=4,
    )
    np.testing.assert_allclose(demo.player.map_at(12), expected, atol=1e-12)
    assert demo.frames == 4


def test_player_widget_shows_an_error_and_keeps_going() -> None:
    log = toy_log(n_scans=7)

    def fails_at_scan_index_4(logodds, grid, pose, ranges, geometry, params):
        if np.array_equal(pose, log.scan_pose[4]):
            raise RuntimeError("late failure")
        return np.asarray(logodds) + 1.0

    demo = MappingPlayerWidget(MappingPlayer(log, GridSpec(1.0, 2, 2), fails_at_scan_index_4))
    demo.scan.value = 4
    assert demo.status.value.startswith("scan 4 of 7")
    demo.scan.value = 7  # scan index 4 (the 5th scan) fails on the way
    assert demo.status.value == "error at scan 5: RuntimeError: late failure"
    demo.scan.value = 3  # back before the failure: fine again
    assert demo.status.value.startswith("scan 3 of 7")


def test_mapping_player_factory_and_its_stub() -> None:
    log = toy_log()
    box = mapping_player(log, GridSpec(1.0, 2, 2), halve_and_add, start=3, play_step=2)
    assert isinstance(box, widgets.VBox)
    assert box.demo.scan.value == 3 and box.demo.play.step == 2
    assert box.demo.player.k == 2  # the third scan
    np.testing.assert_array_equal(
        box.demo.player.map_at(2), loop_oracle(log, GridSpec(1.0, 2, 2), halve_and_add, 2)
    )
    assert mapping_player(log, GridSpec(1.0, 2, 2), halve_and_add, start=7).demo.player.k == 6
    for bad in (0, 8, 2.5):
        with pytest.raises(ValueError, match="start"):
            mapping_player(log, GridSpec(1.0, 2, 2), halve_and_add, start=bad)
    with pytest.raises(NotImplementedError):
        mapping_player(log, GridSpec(1.0, 2, 2), stub)


def test_player_widget_counts_scans_from_one_on_slider_play_label_and_title() -> None:
    """The slider, the play button, the status line and the title name the same scan."""
    log = toy_log(n_scans=7)
    demo = MappingPlayerWidget(MappingPlayer(log, GridSpec(1.0, 2, 2), halve_and_add))
    assert (demo.scan.min, demo.scan.max) == (1, 7) and (demo.play.min, demo.play.max) == (1, 7)
    for shown in (1, 4, 7):
        demo.scan.value = shown
        assert demo.play.value == shown  # linked
        assert demo.status.value.startswith(f"scan {shown} of 7")
        assert demo.figure.axes[0].get_title().startswith(f"scan {shown} of 7,")
        assert demo.player.k == shown - 1
        np.testing.assert_array_equal(
            demo.player.map_at(shown - 1),
            loop_oracle(log, demo.player.grid, halve_and_add, shown - 1),
        )
    demo.play.value = 2  # the play button moves the slider and the frame with it
    assert demo.scan.value == 2 and demo.status.value.startswith("scan 2 of 7")


# ----------------------------------------------------------------------------- notebooks 01-02
@pytest.mark.parametrize("path", [NB01, NB02], ids=lambda p: p.stem)
def test_notebook_is_stored_stripped(path: Path) -> None:
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    assert nb.nbformat == 4
    nbformat.validate(nb)
    for i, cell in enumerate(c for c in nb.cells if c.cell_type == "code"):
        assert cell.outputs == [], f"code cell {i} has stored outputs"
        assert cell.execution_count is None, f"code cell {i} has an execution count"
        for line in cell.source.splitlines():
            assert not line.lstrip().startswith(("%", "!")), line


@pytest.mark.parametrize(
    ("path", "names"),
    [
        (NB01, ["world_to_cell", "cell_to_world", "bresenham", "grid_traversal"]),
        (
            NB02,
            [
                "prob_to_logodds",
                "logodds_to_prob",
                "inverse_sensor_model",
                "integrate_scan",
                "build_map",
            ],
        ),
    ],
    ids=["01", "02"],
)
def test_stub_notebook_runs_clean_and_says_what_is_missing(path: Path, names: list[str]) -> None:
    run = run_notebook(path)
    assert run.errors == []
    assert "Traceback" not in run.output
    lines = run.output.splitlines()
    for name in names:
        assert any(line.startswith(f"{name} is not implemented yet") for line in lines), name
    code = [c for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
    sources = [c.source for c in code]
    for name in names:  # each exercise cell is followed by its check cell
        i = next(
            j for j, c in enumerate(code) if c.metadata.get("labkit", {}).get("exercise") == name
        )
        assert sources[i + 1] == f"check({name})"
