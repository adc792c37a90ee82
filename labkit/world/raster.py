"""Ground-truth occupancy rasters of a world, at any resolution and origin.

This is what student maps are graded against: a cell is occupied when a solid covers part of it
(``mode="area"``, the default: thin walls stay connected at any resolution) or covers its centre
(``mode="center"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from labkit.grid import GridSpec
from labkit.world.geometry import ensure_ccw

if TYPE_CHECKING:
    from labkit.world.world_model import World

__all__ = ["occupancy_raster"]


def occupancy_raster(
    world: World,
    grid: GridSpec,
    mode: Literal["area", "center"] = "area",
    movable_polygons: Sequence[NDArray[np.float64]] | None = None,
) -> NDArray[np.bool_]:
    """Rasterise a world's solids onto a grid.

    Parameters
    ----------
    world : World
        The world; its walls, static obstacles and movable boxes are drawn.
    grid : GridSpec
        Resolution, size and origin of the raster (``nav_msgs/OccupancyGrid`` semantics).
    mode : {"area", "center"}
        ``"area"``: a cell is occupied when any solid overlaps its square by more than 1e-9 m
        (touching an edge does not count). ``"center"``: when its centre lies inside a solid.
    movable_polygons : sequence of ndarray (4, 2), optional
        Where the movable boxes are (for example at the end of a run); default their start poses.

    Returns
    -------
    ndarray of bool, shape (height, width)
        ``True`` for occupied cells, indexed ``[iy, ix]``.

    Examples
    --------
    >>> from labkit.world.worlds import load_world
    >>> w = load_world("lab_room")
    >>> g = GridSpec.covering(*w.bounds, resolution=0.1)
    >>> occ = occupancy_raster(w, g)
    >>> occ.shape == g.shape and bool(occ.any()) and bool((~occ).any())
    True
    """
    if mode not in ("area", "center"):
        raise ValueError(f"occupancy_raster: mode must be 'area' or 'center', found {mode!r}")
    occupied = np.zeros(grid.shape, dtype=bool)
    polygons = list(world.static_polygons)
    polygons += list(world.movable_polygons() if movable_polygons is None else movable_polygons)
    for poly in polygons:
        _fill_polygon(occupied, grid, ensure_ccw(poly), mode)
    for cx, cy, r in world.static_circles:
        _fill_circle(occupied, grid, cx, cy, r, mode)
    return occupied


def _cell_window(
    grid: GridSpec, xmin: float, ymin: float, xmax: float, ymax: float
) -> tuple[slice, slice] | None:
    """Rows and columns of the cells that the box may touch, or None when off the grid."""
    res = grid.resolution
    ix0 = max(int(np.floor((xmin - grid.origin_x) / res)), 0)
    iy0 = max(int(np.floor((ymin - grid.origin_y) / res)), 0)
    ix1 = min(int(np.floor((xmax - grid.origin_x) / res)), grid.width - 1)
    iy1 = min(int(np.floor((ymax - grid.origin_y) / res)), grid.height - 1)
    if ix0 > ix1 or iy0 > iy1:
        return None
    return slice(iy0, iy1 + 1), slice(ix0, ix1 + 1)


def _cell_bounds(grid: GridSpec, rows: slice, cols: slice) -> tuple[NDArray, NDArray]:
    res = grid.resolution
    x_lo = grid.origin_x + np.arange(cols.start, cols.stop) * res
    y_lo = grid.origin_y + np.arange(rows.start, rows.stop) * res
    return np.meshgrid(x_lo, y_lo)


def _fill_polygon(out: NDArray, grid: GridSpec, poly: NDArray, mode: str) -> None:
    window = _cell_window(grid, *poly.min(axis=0), *poly.max(axis=0))
    if window is None:
        return
    rows, cols = window
    x_lo, y_lo = _cell_bounds(grid, rows, cols)
    res = grid.resolution
    edge = np.roll(poly, -1, axis=0) - poly
    normal = np.column_stack([edge[:, 1], -edge[:, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    offset = np.einsum("ij,ij->i", normal, poly)  # outward normal . point on the edge
    if mode == "center":
        px, py = x_lo + 0.5 * res, y_lo + 0.5 * res
        inside = np.ones(px.shape, dtype=bool)
        for (nx, ny), d in zip(normal, offset, strict=True):
            inside &= nx * px + ny * py < d
    else:
        # Separating axis theorem between each cell square and the convex polygon. The x and y
        # axes: compare the polygon's bounding box with the cell; then every polygon edge normal.
        tol = 1e-9
        pmin, pmax = poly.min(axis=0), poly.max(axis=0)
        inside = (x_lo < pmax[0] - tol) & (x_lo + res > pmin[0] + tol)
        inside &= (y_lo < pmax[1] - tol) & (y_lo + res > pmin[1] + tol)
        for (nx, ny), d in zip(normal, offset, strict=True):
            # the cell corner that goes furthest against the normal
            lowest = nx * x_lo + ny * y_lo + min(nx, 0.0) * res + min(ny, 0.0) * res
            inside &= lowest < d - tol
    out[rows, cols] |= inside


def _fill_circle(out: NDArray, grid: GridSpec, cx: float, cy: float, r: float, mode: str) -> None:
    window = _cell_window(grid, cx - r, cy - r, cx + r, cy + r)
    if window is None:
        return
    rows, cols = window
    x_lo, y_lo = _cell_bounds(grid, rows, cols)
    res = grid.resolution
    if mode == "center":
        dx, dy = x_lo + 0.5 * res - cx, y_lo + 0.5 * res - cy
    else:
        dx = np.clip(cx, x_lo, x_lo + res) - cx
        dy = np.clip(cy, y_lo, y_lo + res) - cy
    out[rows, cols] |= dx * dx + dy * dy < r * r - 1e-12
