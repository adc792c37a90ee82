"""Tests of the mapping player (no browser): the maps it replays, its cache and its widget.

Oracles: a plain loop over the scans with the same one-scan function, and the reference
``build_map`` (a separate in-place implementation that never calls ``integrate_scan``); a toy
one-scan update that does not commute (``0.5 * logodds + k``), so that any scan skipped, repeated
or taken out of order changes the map; call counts derived from the checkpoint rule.
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np
import pytest

from labkit.demos import MappingPlayer, MappingPlayerWidget, mapping_player
from labkit.demos.mapping_player import strided_geometry
from labkit.grid import GridSpec, seed_lab_grid
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world import load_log
from labkit.world.log import RunLog
from labkit.world.make_logs import LOGS_DIR
from solutions.occupancy_mapping import build_map, integrate_scan


def stub(*args: object) -> None:
    raise NotImplementedError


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


def first_scans(log: RunLog, n: int) -> RunLog:
    """The first ``n`` scans of ``log``, as a run of their own."""
    return RunLog(
        name=f"first{n}",
        source="test",
        scan_geometry=log.scan_geometry,
        scan_t=log.scan_t[:n],
        scan_ranges=log.scan_ranges[:n],
        scan_pose=log.scan_pose[:n],
        scan_odom_pose=log.scan_odom_pose[:n],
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
    sub = first_scans(load_log(LOGS_DIR / "lab_room_kinect.npz"), 40)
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
        first_scans(log, 13), demo.player.grid, MappingParams(p_occ=0.75), beam_stride=4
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
