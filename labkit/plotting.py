"""Matplotlib drawings of worlds, robots, scans, trajectories and grid maps.

Every function draws on the axes it is given (or the current axes) and returns the artists it
made, so that notebooks and widgets can update them. World coordinates are metres, with equal
axis scaling; grid maps are drawn with ``origin="lower"`` and metric extents.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.patches import Circle, Patch, Polygon
from numpy.typing import ArrayLike

from labkit.grid import GridSpec
from labkit.scan import ScanGeometry

if TYPE_CHECKING:
    from labkit.world.worlds import World

__all__ = ["draw_grid", "draw_robot", "draw_scan", "draw_trajectory", "draw_world"]

WALL_COLOR = "0.15"
OBSTACLE_COLOR = "0.45"
MOVABLE_COLOR = "tab:orange"


def _segments(seg: np.ndarray) -> Any:
    """Line segments, shape (K, 2, 2), as ``LineCollection`` takes them.

    Its type stubs want a sequence; an array of segments is one.
    """
    return seg


def _axes(ax: Axes | None) -> Axes:
    import matplotlib.pyplot as plt

    return plt.gca() if ax is None else ax


def draw_world(
    world: World,
    ax: Axes | None = None,
    movable_polygons: Sequence[np.ndarray] | None = None,
    show_start: bool = True,
    limits: str = "content",
) -> list[Any]:
    """Draw a world's walls, obstacles, movable boxes and start pose.

    Parameters
    ----------
    world : World
        The world to draw.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    movable_polygons : sequence of ndarray (4, 2), optional
        Current corners of the movable boxes; default their start poses.
    show_start : bool
        Mark the robot's start pose.
    limits : {"content", "area", "keep"}
        Axis limits: around the solids (default), the world's whole area, or leave them.

    Returns
    -------
    list of matplotlib artists
    """
    ax = _axes(ax)
    artists: list[Any] = []
    walls = [Polygon(p, closed=True) for w in world.walls for p in w.polygons()]
    static: list[Patch] = [
        Polygon(o.polygon(), closed=True) for o in world.obstacles if hasattr(o, "polygon")
    ]
    static += [Circle(tuple(c[:2]), c[2]) for c in world.static_circles]
    movable = movable_polygons if movable_polygons is not None else world.movable_polygons()
    for patches, color in ((walls, WALL_COLOR), (static, OBSTACLE_COLOR)):
        coll = PatchCollection(patches, facecolor=color, edgecolor=color, linewidth=0.5)
        artists.append(ax.add_collection(coll))
    coll = PatchCollection(
        [Polygon(p, closed=True) for p in movable],
        facecolor=MOVABLE_COLOR,
        edgecolor="0.2",
        linewidth=0.8,
    )
    artists.append(ax.add_collection(coll))
    if show_start:
        artists += draw_robot(world.start_pose, ax=ax, color="tab:green", alpha=0.5)
    if limits not in ("content", "area", "keep"):
        raise ValueError(
            f"draw_world: limits must be 'content', 'area' or 'keep', found {limits!r}"
        )
    if limits != "keep":
        x0, y0, x1, y1 = world.content_bounds() if limits == "content" else world.bounds
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(world.name)
    return artists


def draw_robot(
    pose: ArrayLike,
    ax: Axes | None = None,
    radius: float = 0.177,
    color: str = "tab:blue",
    alpha: float = 0.9,
) -> list[Any]:
    """Draw the robot as a disc with a heading line. ``pose`` ``(3,)``: x, y (m), theta (rad)."""
    ax = _axes(ax)
    x, y, th = np.asarray(pose, dtype=float)
    body = ax.add_patch(Circle((x, y), radius, facecolor=color, edgecolor="k", alpha=alpha))
    (heading,) = ax.plot(
        [x, x + radius * np.cos(th)], [y, y + radius * np.sin(th)], color="k", linewidth=1.5
    )
    return [body, heading]


def draw_scan(
    pose: ArrayLike,
    ranges: ArrayLike,
    geometry: ScanGeometry,
    ax: Axes | None = None,
    mount_x: float = 0.0,
    rays: bool = True,
    color: str = "tab:red",
    max_rays: int | None = None,
) -> list[Any]:
    """Draw a scan from ``pose``: rays to valid hits (optional) and the hit points.

    Invalid readings (see :mod:`labkit.scan`) carry no hit and are drawn as faint rays out to
    ``range_max`` when ``rays`` is true.

    Parameters
    ----------
    pose : array_like, shape (3,)
        Robot pose, m and rad.
    ranges : array_like, shape (n_beams,)
        Readings, m.
    geometry : ScanGeometry
        Beam directions and valid interval.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    mount_x : float
        Sensor offset forward of the robot centre, m.
    rays : bool
        Draw the rays (to the hits, and the faint ones of invalid readings).
    color : str
        Colour of the hits and of the rays to them.
    max_rays : int, optional
        Draw the rays of every ``ceil(n_beams / max_rays)``-th beam only, ``>= 1``; every hit
        is still drawn. For a widget's frame, whose limits are set: hundreds of rays cost it
        tens of milliseconds and look like a hundred, a solid fan. Thinned rays leave the
        axes' data limits alone, and a kind of ray with none to draw adds no collection.
        None (the default) draws every ray.

    Returns
    -------
    list of matplotlib artists
        The rays to the hits and the faint rays (a ``LineCollection`` each, when drawn), then
        the hits.

    Raises
    ------
    ValueError
        When ``max_rays`` is not an integer ``>= 1``.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> ax = Figure().add_subplot()
    >>> g = ScanGeometry(-1.0, 0.01, 200, 0.1, 4.0)
    >>> ranges = np.r_[np.full(150, 2.0), np.full(50, np.inf)]  # 50 readings without a hit
    >>> rays, far, hits = draw_scan((0, 0, 0), ranges, g, ax=ax, max_rays=50)
    >>> len(rays.get_segments()), len(far.get_segments()), len(hits.get_offsets())
    (38, 12, 150)
    """
    if max_rays is not None and (
        isinstance(max_rays, bool) or not isinstance(max_rays, int | np.integer) or max_rays < 1
    ):
        raise ValueError(f"draw_scan: max_rays must be an integer >= 1 or None, found {max_rays!r}")
    ax = _axes(ax)
    x, y, th = np.asarray(pose, dtype=float)
    r = np.asarray(ranges, dtype=float)
    ox, oy = x + mount_x * np.cos(th), y + mount_x * np.sin(th)
    ang = th + geometry.angles()
    valid = geometry.valid(r)
    hx = ox + np.where(valid, r, 0.0) * np.cos(ang)
    hy = oy + np.where(valid, r, 0.0) * np.sin(ang)
    artists: list[Any] = []
    if rays:
        length = np.where(valid, r, geometry.range_max)
        ends = np.stack([ox + length * np.cos(ang), oy + length * np.sin(ang)], axis=1)
        segments = np.stack([np.broadcast_to([ox, oy], ends.shape), ends], axis=1)
        thin = max_rays is not None
        every = max(1, -(-len(r) // int(max_rays))) if max_rays is not None else 1
        pick = np.arange(len(r)) % every == 0
        styles: tuple[tuple[np.ndarray, dict[str, Any]], ...] = (
            (pick & valid, {"colors": color, "alpha": 0.25, "lw": 0.6}),
            (pick & ~valid, {"colors": "0.6", "alpha": 0.2, "lw": 0.5, "linestyles": "dotted"}),
        )
        artists += [
            ax.add_collection(LineCollection(_segments(segments[which]), **style), autolim=not thin)
            for which, style in styles
            if not thin or which.any()  # an empty collection costs a frame a millisecond
        ]
    artists.append(ax.scatter(hx[valid], hy[valid], s=4, color=color, zorder=3))
    return artists


def draw_trajectory(
    poses: ArrayLike,
    ax: Axes | None = None,
    label: str | None = None,
    color: str | None = None,
    **kwargs: Any,
) -> list[Any]:
    """Draw a path through poses ``(N, 3)`` (or positions ``(N, 2)``), metres."""
    ax = _axes(ax)
    p = np.asarray(poses, dtype=float).reshape(-1, np.shape(poses)[-1])
    return list(ax.plot(p[:, 0], p[:, 1], label=label, color=color, **kwargs))


def draw_grid(
    values: ArrayLike,
    grid: GridSpec,
    ax: Axes | None = None,
    cmap: str = "gray_r",
    vmin: float = 0.0,
    vmax: float = 1.0,
    colorbar: bool = False,
    **kwargs: Any,
) -> Any:
    """Draw a grid map ``(height, width)`` with ``origin="lower"`` and metric extents.

    Occupancy probabilities are drawn dark for occupied (1), light for free (0) and mid-grey for
    unknown (0.5) with the default colour map. Returns the ``AxesImage``.
    """
    ax = _axes(ax)
    v = np.asarray(values)
    if v.shape != grid.shape:
        raise ValueError(
            f"draw_grid: values must have the grid's shape (height, width) = {grid.shape}, "
            f"found {v.shape}"
        )
    image = ax.imshow(
        v,
        origin="lower",
        extent=grid.extent(),
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        interpolation="nearest",
        **kwargs,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if colorbar:
        ax.figure.colorbar(image, ax=ax, label="P(occupied)")
    return image
