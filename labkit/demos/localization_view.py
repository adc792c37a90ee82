"""The picture of the global-localization demo: the map with the cloud, and the curves over time.

Drawn for a :class:`~labkit.demos.localization_model.GlobalLocalization` (its
``draw_static`` and ``draw_state`` call these) on the four axes of :func:`localization_axes`:
:func:`draw_map` what stays (the map, the time axes' limits and labels, a legend),
:func:`draw_filter` what one played scan shows (the cloud, the true robot, the estimate and the
scan placed at it, the error, the particle count and ``w_fast / w_slow`` so far).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from labkit.demos.kidnap import compose

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from labkit.demos.localization_model import GlobalLocalization

__all__ = ["draw_filter", "draw_map", "localization_axes"]


def draw_map(model: GlobalLocalization, axes: tuple[Axes, ...]) -> None:
    """The map (obstacles dark, free cells white, the rest grey), the time axes, a legend.

    Parameters
    ----------
    model : GlobalLocalization
        Its map, time span and particle axis are drawn.
    axes : tuple of 4 matplotlib Axes
        The map's and the three time axes (:func:`localization_axes`).
    """
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullLocator
    from matplotlib.transforms import blended_transform_factory

    from labkit.plotting import draw_grid

    ax_map, ax_err, ax_n, ax_w = axes
    m = model.map
    draw_grid(np.where(m.distance <= 0.0, 1.0, np.where(m.free, 0.0, 0.3)), m.grid, ax=ax_map)
    iy, ix = np.nonzero(m.free)
    r, g = m.grid.resolution, m.grid
    x0, x1 = g.origin_x + r * ix.min() - 0.5, g.origin_x + r * (ix.max() + 1) + 0.5
    y0, y1 = g.origin_y + r * iy.min() - 0.5, g.origin_y + r * (iy.max() + 1) + 0.5
    ax_map.set(xlim=(x0, x1), ylim=(y0, y1))
    handles = [
        Line2D([], [], ls="", marker=".", color="tab:red", label="particles"),
        Line2D([], [], ls="", marker="o", color="tab:blue", label="true robot"),
        Line2D([], [], color="tab:green", lw=2, marker="o", ms=4, label="estimate"),
        Line2D([], [], ls="", marker=".", color="tab:orange", label="scan at the estimate"),
    ]
    under = blended_transform_factory(ax_map.transAxes, ax_map.figure.transFigure)
    ax_map.legend(
        handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0), bbox_transform=under,
        ncol=4, fontsize=7, frameon=False,
    )  # fmt: skip  # at the figure's foot, however tall the map is
    span = model.span()
    ax_err.set(xlim=span, yscale="log", ylim=(0.01, math.hypot(x1 - x0, y1 - y0)))
    ax_n.set(xlim=span, ylim=(0.0, model.count_limit()))
    ax_w.set(xlim=span, yscale="log", ylim=(0.1, 10.0))
    ax_w.axhline(1.0, color="0.5", ls=":", lw=1)
    ax_w.set_xlabel("t [s]", fontsize=8)
    for ax, label in ((ax_err, "error [m]"), (ax_n, "particles"), (ax_w, "w_fast / w_slow")):
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7, labelbottom=ax is ax_w)
        ax.yaxis.set_minor_locator(NullLocator())  # a log axis's minor ticks: slow, unread
    ax_map.tick_params(labelsize=7)


def draw_filter(model: GlobalLocalization, axes: tuple[Axes, ...], i: int | None = None) -> None:
    """The cloud, the true robot, the estimate with its scan at played scan ``i``; the curves.

    Parameters
    ----------
    model : GlobalLocalization
        The filter shown; it runs up to ``i`` first.
    axes : tuple of 4 matplotlib Axes
        As :func:`draw_map` drew them (their limits are left as they are).
    i : int, optional
        The played scan (default the last).
    """
    from labkit.plotting import draw_robot

    ax_map, ax_err, ax_n, ax_w = axes
    i = model.length - 1 if i is None else int(np.clip(i, 0, model.length - 1))
    h, t_i = model.history(i), float(model.played.t[i])
    robot = draw_robot(model.played.truth[i], ax=ax_map, color="tab:blue", alpha=0.8)
    for artist in robot:
        artist.set_zorder(4)  # over the cloud and the estimate
    if h is None:
        ax_map.set_title(f"t = {t_i:.1f} s · a filter function is not implemented yet", fontsize=9)
        return
    p = model.cloud(i)
    assert p is not None  # the history is there
    ax_map.plot(p[:, 0], p[:, 1], ".", ms=2.5, color="tab:red", alpha=0.4, mec="none")
    est, g = h.pose[-1], model.log.scan_geometry
    assert g is not None
    ranges = model.log.scan_ranges[model.played.schedule[i]]
    ok = g.valid(ranges)
    laser = compose(est, model.mount)[0]
    angles = laser[2] + g.angles()[ok]
    ax_map.plot(
        laser[0] + ranges[ok] * np.cos(angles), laser[1] + ranges[ok] * np.sin(angles), ".",
        ms=2.5, color="tab:orange", mec="none",
    )  # fmt: skip
    ax_map.plot(
        [est[0], est[0] + 0.5 * math.cos(est[2])], [est[1], est[1] + 0.5 * math.sin(est[2])],
        color="tab:green", lw=2, marker="o", ms=4, markevery=[0], zorder=3,
    )  # fmt: skip
    pos, yaw = h.errors()
    ax_map.set_title(
        f"t = {t_i:.1f} s · {h.n_particles[-1]} particles · error {pos[-1]:.2f} m, "
        f"{math.degrees(yaw[-1]):.0f}°",
        fontsize=9,
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(h.w_slow > 0, h.w_fast / h.w_slow, np.nan)
    ax_err.plot(h.t, np.clip(pos, *ax_err.get_ylim()), color="tab:green", lw=1.2)
    ax_n.plot(h.t, h.n_particles, color="tab:red", lw=1.2)
    ax_w.plot(h.t, np.clip(ratio, *ax_w.get_ylim()), color="tab:purple", lw=1.2)
    marks = model.played.kidnap_times()
    for ax in (ax_err, ax_n, ax_w):
        ax.axvline(t_i, color="0.3", lw=0.8)
        for t in marks:
            ax.axvline(t, color="tab:purple", ls="--", lw=0.8)


def localization_axes(fig: Figure) -> tuple[Axes, ...]:
    """The demo's axes on ``fig``: the map on the left; error, count and ``w_fast / w_slow``.

    The time axes share their limits but are not ``sharex``-linked: a linked axes costs every
    artist added to it a walk over its siblings.
    """
    grid = fig.add_gridspec(3, 2, width_ratios=[2.0, 1.0], left=0.055, right=0.985, bottom=0.17,
                            top=0.93, wspace=0.2, hspace=0.12)  # fmt: skip
    return (fig.add_subplot(grid[:, 0]), *(fig.add_subplot(grid[k, 1]) for k in range(3)))
