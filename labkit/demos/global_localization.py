"""Global localization with a laser (notebook 05): the particle cloud on the map, and a kidnap.

A lecturer's demo of lidar Monte Carlo localization as AMCL does it, on a recorded run: start
the filter uniform over the free cells of the map (or at the known start), play the run and
watch the cloud narrow down (on ``two_rooms_lidar`` it stays in two clusters, one per room,
until the crate by the door comes into view at 10.5 s; the likelihood is tempered while the
cloud is spread and taken whole once it is compact, so that KLD's count falls from thousands to
hundreds), switch between plain and augmented MCL and between a fixed and a KLD particle count,
and press "kidnap": the robot is carried to
another place of the run, at least 2 m away, without telling the filter
(:mod:`labkit.demos.kidnap`: the scans jump, the odometry does not).

The logic is :class:`~labkit.demos.localization_model.GlobalLocalization`, plain Python (no
browser); :class:`GlobalLocalizationWidget`, built by :func:`global_localization_demo`, is a
thin :class:`~labkit.demos.display.FigureWidget` over it. The figure shows the map, the cloud
(at most 2000 particles drawn), the true robot (blue), the estimate (green) with the scan
placed at it (orange: it fits the walls when the estimate is right), and the position error,
the particle count and ``w_fast / w_slow`` over time (augmented MCL injects random particles
while the ratio is below 1); the status line has the readouts, and says what a kidnap did.

Examples
--------
>>> GlobalLocalizationWidget.MODES, GlobalLocalizationWidget.COUNTS
(('plain MCL', 'augmented MCL'), ('fixed count', 'KLD'))
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING, Any, ClassVar

from numpy.typing import ArrayLike

from labkit.demos.controls import slider
from labkit.demos.display import FigureWidget
from labkit.demos.localization_model import GlobalLocalization
from labkit.demos.localization_view import localization_axes
from labkit.localization import MCLMap, MCLParams
from labkit.world.log import RunLog

if TYPE_CHECKING:
    import ipywidgets

__all__ = ["GlobalLocalizationWidget", "global_localization_demo"]


class GlobalLocalizationWidget(FigureWidget):
    """The widget over a :class:`GlobalLocalization`: time, filter modes, particles, kidnap.

    Parameters
    ----------
    localization : GlobalLocalization
        The filter shown (the widget's :attr:`~labkit.demos.display.FigureWidget.model`).
    figsize, dpi
        As for :class:`~labkit.demos.display.FigureWidget`.

    Attributes
    ----------
    time : ipywidgets.IntSlider
        The played scan shown ("scan"); ``play`` steps it, two scans every 0.2 s (real time).
    mode, count, start : ipywidgets.ToggleButtons
        Plain or augmented MCL, a fixed or a KLD particle count, a uniform or a known start.
    n : ipywidgets.IntSlider
        Particles at the start (the fixed count), 100 to 10000.
    kidnap : ipywidgets.Button
        Carries the robot, after the shown scan, to another place of the run: the filter is not
        told (:meth:`GlobalLocalization.kidnap`); the slider moves to the next scan.
    status : ipywidgets.Label
        Time, particle count, error, ``w_slow`` and ``w_fast``; what a kidnap did; an error.

    Notes
    -----
    Moving the time slider runs the filter forward only as far as needed (earlier steps are
    kept) and draws on the kept background; the toggles and the particle slider restart the
    filter from the first scan, on the same played run (kidnaps included).
    """

    MODES: ClassVar[tuple[str, str]] = ("plain MCL", "augmented MCL")
    COUNTS: ClassVar[tuple[str, str]] = ("fixed count", "KLD")
    STARTS: ClassVar[tuple[str, str]] = ("uniform start", "known start")

    def __init__(
        self,
        localization: GlobalLocalization,
        figsize: tuple[float, float] = (10.0, 4.6),
        dpi: int = 80,
    ) -> None:
        import ipywidgets as w

        super().__init__(figsize, dpi, model=localization)
        self.localization = loc = localization
        last = loc.length - 1
        self.time = slider("scan", 0, 0, last, live=False)
        self.play = w.Play(value=0, min=0, max=last, step=2, interval=200)
        w.jslink((self.play, "value"), (self.time, "value"))
        style = {"button_width": "130px"}
        p = loc.params
        self.mode = w.ToggleButtons(options=self.MODES, value=self.MODES[p.augmented], style=style)
        self.count = w.ToggleButtons(options=self.COUNTS, value=self.COUNTS[p.kld], style=style)
        start = self.STARTS[loc.start == "known"]
        self.start = w.ToggleButtons(options=self.STARTS, value=start, style=style)
        self.n = slider("particles", loc.n_particles, 100, 10000, 100, live=False)
        self.kidnap = w.Button(
            description="kidnap", button_style="warning",
            tooltip="carry the robot elsewhere now; the filter is not told",
        )  # fmt: skip
        self._quiet = False
        self.time.observe(lambda _c: None if self._quiet else self.redraw(), names="value")
        for control in (self.mode, self.count, self.start, self.n):
            control.observe(lambda _c: self.apply(self._copy_controls), names="value")
        self.kidnap.on_click(lambda _b: self.carry())
        self.layout(
            w.HBox([self.play, self.time, self.kidnap]),
            w.HBox([self.mode, self.count]),
            w.HBox([self.start, self.n]),
        )
        self.redraw()

    def _copy_controls(self) -> None:
        loc = self.localization
        loc.n_particles = int(self.n.value)
        loc.params = dataclasses.replace(
            loc.params, augmented=self.mode.value == self.MODES[1],
            kld=self.count.value == self.COUNTS[1],
        )  # fmt: skip
        loc.start = "known" if self.start.value == self.STARTS[1] else "global"

    def carry(self) -> None:
        """The kidnap button: carry the robot after the shown scan, show the next scan.

        The frame goes out before the sliders' new range (a new range makes the browser lay
        the sliders out again, which would hold the picture back).
        """
        at = int(self.time.value)
        kidnap = self.localization.kidnap(at)
        last = self.localization.length - 1  # >= at + 1: the run goes on after the carry
        self._quiet = True
        try:
            if at + 1 > self.time.max:
                self.play.max = self.time.max = last
            self.time.value = at + 1
        finally:
            self._quiet = False
        self.redraw()
        self.play.max = self.time.max = last
        if self.status is not None and self.localization.missing is None:
            self.status.value = kidnap.describe(self.localization.log)

    def draw_background(self) -> None:
        """The map and the three time axes, from the model's static part."""
        self.localization.draw_static(localization_axes(self.figure))

    def background_key(self) -> Hashable:
        """The model's: its time axis and its particle axis."""
        return self.localization.background_key()

    def draw_frame(self) -> str | None:
        """The filter at the shown scan; the readouts, or the stub's line (also printed)."""
        i = int(self.time.value)
        self.localization.draw_state(tuple(self.figure.axes), i)
        if self.localization.missing is not None:
            print(self.localization.missing)
        return self.localization.status(i)


def global_localization_demo(
    log: RunLog,
    mcl_map: MCLMap,
    mcl_step: Callable[..., Any],
    sample_free_poses: Callable[..., Any],
    estimate_pose: Callable[..., Any],
    params: MCLParams | None = None,
    n_particles: int = 5000,
    start: str = "global",
    seed: int = 0,
    odometry: ArrayLike | None = None,
) -> ipywidgets.VBox:
    """A widget that localizes the robot of a recorded run on a map, and kidnaps it on demand.

    Parameters
    ----------
    log : RunLog
        A lidar run (``load_log(LOGS_DIR / "two_rooms_lidar.npz")``, say).
    mcl_map : MCLMap
        The map to localize in: ``MCLMap(grid, likelihood_field(raster, grid), free)``.
    mcl_step, sample_free_poses, estimate_pose : callable
        Your functions of notebooks 05 and 04, or any with their signatures.
    params, n_particles, start, seed, odometry
        As for :class:`~labkit.demos.localization_model.GlobalLocalization` (default
        :data:`~labkit.demos.localization_model.DEFAULT_PARAMS`, 5000 particles, a uniform
        start, the log's odometry); the toggles start from ``params.augmented`` and
        ``params.kld``.

    Returns
    -------
    ipywidgets.VBox
        Display it. Its ``demo`` attribute is the :class:`GlobalLocalizationWidget`, and
        ``demo.localization.history()`` the filter's rows (errors, counts, ``w_slow``...).
    """
    localization = GlobalLocalization(
        log, mcl_map, mcl_step, sample_free_poses, estimate_pose, params=params,
        n_particles=n_particles, start=start, seed=seed, odometry=odometry,
    )  # fmt: skip
    return GlobalLocalizationWidget(localization).boxed()
