"""Drawing: grid maps land where their cells are in the world; worlds draw their solids."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from labkit.grid import GridSpec
from labkit.plotting import draw_grid, draw_scan, draw_world
from labkit.scan import ScanGeometry
from labkit.world import load_world


def rendered_value_at(fig, ax, x, y):
    """The RGB value drawn at world point (x, y), read back from the rendered canvas."""
    fig.canvas.draw()
    px, py = ax.transData.transform((x, y))
    buf = np.asarray(fig.canvas.buffer_rgba())
    height = buf.shape[0]
    return buf[round(height - py), round(px), :3]


def test_grid_cell_is_drawn_at_its_world_position():
    grid = GridSpec(resolution=0.5, width=6, height=4, origin_x=-1.0, origin_y=2.0)
    values = np.zeros(grid.shape)
    values[3, 1] = 1.0  # top row (iy = 3), second column (ix = 1)
    fig, ax = plt.subplots(figsize=(4, 3), dpi=100)
    draw_grid(values, grid, ax=ax)
    # the cell [3, 1] covers x in [-0.5, 0], y in [3.5, 4.0]: its centre is dark
    dark = rendered_value_at(fig, ax, -0.25, 3.75)
    light = rendered_value_at(fig, ax, -0.25, 2.25)  # the cell [0, 1], value 0
    assert dark.mean() < 60 and light.mean() > 200
    assert ax.get_xlim() == pytest.approx((-1.0, 2.0))
    assert ax.get_ylim() == pytest.approx((2.0, 4.0))
    plt.close(fig)


def test_grid_shape_mismatch_is_a_clear_error():
    grid = GridSpec(resolution=1.0, width=3, height=2)
    with pytest.raises(ValueError, match=r"\(height, width\) = \(2, 3\), found \(3, 2\)"):
        draw_grid(np.zeros((3, 2)), grid, ax=plt.figure().gca())
    plt.close("all")


def test_world_walls_are_drawn_dark_and_free_floor_light():
    world = load_world("lab_room")
    fig, ax = plt.subplots(figsize=(6, 6), dpi=100)
    draw_world(world, ax=ax, show_start=False)
    # the south wall runs along y = -1.5 (0.15 m thick) from x = -2.5 to 5.5
    assert rendered_value_at(fig, ax, 1.0, -1.5).mean() < 100
    assert rendered_value_at(fig, ax, 1.0, 2.5).mean() > 200
    x0, _, x1, _ = world.content_bounds()
    assert ax.get_xlim() == pytest.approx((x0, x1))
    plt.close(fig)


def test_scan_hits_are_plotted_at_their_world_positions():
    g = ScanGeometry(
        angle_min=0.0, angle_increment=np.pi / 2, n_beams=3, range_min=0.1, range_max=5.0
    )
    fig, ax = plt.subplots()
    artists = draw_scan([1.0, 1.0, np.pi / 2], [2.0, np.nan, 1.0], g, ax=ax)
    points = artists[-1].get_offsets()
    # beam 0 along +y (theta = pi/2): (1, 3); beam 1 invalid; beam 2 along -y: (1, 0)
    np.testing.assert_allclose(points, [[1.0, 3.0], [1.0, 0.0]], atol=1e-12)
    plt.close(fig)


def test_scan_rays_go_to_the_hits_and_faintly_out_to_range_max():
    """Oracle: the three beams of the test above, their ends worked out by hand."""
    g = ScanGeometry(
        angle_min=0.0, angle_increment=np.pi / 2, n_beams=3, range_min=0.1, range_max=5.0
    )
    fig, ax = plt.subplots()
    rays, far, _ = draw_scan([1.0, 1.0, np.pi / 2], [2.0, np.nan, 1.0], g, ax=ax)
    np.testing.assert_allclose(
        rays.get_segments(), [[[1, 1], [1, 3]], [[1, 1], [1, 0]]], atol=1e-12
    )
    np.testing.assert_allclose(far.get_segments(), [[[1, 1], [-4, 1]]], atol=1e-12)  # beam 1: -x
    assert far.get_linestyle() != rays.get_linestyle()  # dotted
    # thinned to every second beam (ceil(3 / 2)): beams 0 and 2, no faint ray left to draw
    thin = draw_scan([1.0, 1.0, np.pi / 2], [2.0, np.nan, 1.0], g, ax=ax, max_rays=2)
    assert len(thin) == 2
    np.testing.assert_allclose(thin[0].get_segments(), rays.get_segments())
    plt.close(fig)


def test_a_thinned_scan_keeps_every_hit_and_some_of_draw_scans_rays() -> None:
    from matplotlib.figure import Figure

    geometry = ScanGeometry(-0.5, 0.002, 640, 0.45, 4.0)
    ranges = np.random.default_rng(8).uniform(0.3, 5.0, 640)  # some too near, some too far
    pose, ax_all, ax_thin = (1.0, -2.0, 0.4), Figure().add_subplot(), Figure().add_subplot()
    rays, far, hits = draw_scan(pose, ranges, geometry, ax=ax_all, mount_x=0.1)
    thin = draw_scan(pose, ranges, geometry, ax=ax_thin, mount_x=0.1, max_rays=100)
    np.testing.assert_allclose(thin[-1].get_offsets(), hits.get_offsets())
    kept = 0
    for ours, theirs in zip(thin[:2], (rays, far), strict=True):
        segments = {tuple(np.round(seg, 9).ravel()) for seg in theirs.get_segments()}
        assert all(tuple(np.round(seg, 9).ravel()) in segments for seg in ours.get_segments())
        assert ours.get_linestyle() == theirs.get_linestyle()
        np.testing.assert_allclose(ours.get_color(), theirs.get_color())
        kept += len(ours.get_segments())
    assert 90 <= kept <= 100
    # thinned rays leave the data limits to the hits: those of a scan drawn without rays
    ax_hits = Figure().add_subplot()
    draw_scan(pose, ranges, geometry, ax=ax_hits, mount_x=0.1, rays=False)
    np.testing.assert_allclose(ax_thin.dataLim.get_points(), ax_hits.dataLim.get_points())
    assert ax_all.dataLim.width > ax_hits.dataLim.width  # every ray, out to range_max


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "100"])
def test_draw_scan_refuses_a_bad_max_rays(bad):
    g = ScanGeometry(0.0, 0.1, 3, 0.1, 5.0)
    with pytest.raises(ValueError, match=r"max_rays must be an integer >= 1 or None, found"):
        draw_scan([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], g, ax=plt.figure().gca(), max_rays=bad)
    plt.close("all")
