"""Replay a recorded run scan by scan and watch an occupancy map grow.

The logic lives in :class:`MappingPlayer`, plain Python that needs no browser: it owns a run, a
grid, the mapping parameters and an ``integrate_scan`` function (any implementation: the
student's, or the reference in a lecture), and gives the log-odds map after any number of scans.
It caches the map it built last, so that stepping forward one scan costs one ``integrate_scan``
call, and keeps a checkpoint every few scans, so that stepping back is cheap too. Changing a
parameter (``p_occ``, ``p_free``, the clamp or the beam stride) rebuilds from the first scan.

The widget (:class:`MappingPlayerWidget`, built by :func:`mapping_player`) is a thin layer over
a player: a scan slider with a play button, sliders for ``p_occ``, ``p_free``, the clamp and the
beam stride, a status line and an ``ipywidgets.Output`` in which the map, the robot and its
beams are redrawn.

One file of some 530 lines, a little over the kit's 500: like every module of
:mod:`labkit.demos` it holds one demo whole, the plain class, its widget and the function a
notebook calls, so that a reader finds them together; the player's map cache and its parameters
are one object, whose state the widget reads.

Examples
--------
>>> from labkit.scan import ScanGeometry
>>> from labkit.world.log import RunLog
>>> log = RunLog(name="two", source="test", scan_geometry=ScanGeometry(0.0, 1.0, 1, 0.1, 5.0),
...              scan_t=[0.0, 1.0], scan_ranges=[[1.0], [2.0]],
...              scan_pose=[[0.5, 0.5, 0.0]] * 2, scan_odom_pose=[[0.5, 0.5, 0.0]] * 2)
>>> def add_one(logodds, grid, pose, ranges, geometry, params):  # a toy "integrate_scan"
...     return logodds + 1.0
>>> player = MappingPlayer(log, GridSpec(1.0, 3, 1), add_one)
>>> player.map_at(1).tolist()
[[2.0, 2.0, 2.0]]
>>> player.calls
2
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from labkit.demos.controls import slider
from labkit.demos.display import FRAME_RAYS, FigureWidget
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.plotting import draw_robot, draw_scan
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.axes import Axes

__all__ = [
    "DEFAULT_PARAMS",
    "MappingPlayer",
    "MappingPlayerWidget",
    "mapping_player",
    "strided_geometry",
]

FloatArray = NDArray[np.float64]

IntegrateScanFn = Callable[
    [FloatArray, GridSpec, FloatArray, FloatArray, ScanGeometry, MappingParams], Any
]
"""``integrate_scan(logodds, grid, pose, ranges, geometry, params) -> logodds``, notebook 02."""

DEFAULT_PARAMS = MappingParams()
"""The seed lab's inverse sensor model with the kit's +-5 clamp (:class:`MappingParams`)."""


def strided_geometry(geometry: ScanGeometry, beam_stride: int) -> ScanGeometry:
    """The geometry of beams ``0, beam_stride, 2 * beam_stride, ...`` of a scan.

    Examples
    --------
    >>> g = strided_geometry(ScanGeometry(-0.5, 0.001, 640, 0.45, 4.0), 64)
    >>> g.n_beams, round(g.angle_increment, 3)
    (10, 0.064)
    """
    stride = int(beam_stride)
    if stride == 1:
        return geometry
    return ScanGeometry(
        angle_min=geometry.angle_min,
        angle_increment=geometry.angle_increment * stride,
        n_beams=len(range(0, geometry.n_beams, stride)),
        range_min=geometry.range_min,
        range_max=geometry.range_max,
    )


def _stable_prob(logodds: FloatArray) -> FloatArray:
    e = np.exp(-np.abs(logodds))
    return np.where(logodds >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))


def _positive_int(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) < 1:
        raise ValueError(f"MappingPlayer: {name} must be a positive integer, found {value!r}")
    return int(value)


class MappingPlayer:
    """A recorded run, mapped scan by scan with any ``integrate_scan``: the widget's logic.

    Parameters
    ----------
    log : RunLog
        A run with at least one scan; scan ``k`` is integrated at ``log.scan_pose[k]``.
    grid : GridSpec
        The map's placement and size.
    integrate_scan_fn : callable
        ``integrate_scan_fn(logodds, grid, pose, ranges, geometry, params)`` returning the
        log-odds map ``(height, width)`` after one scan (notebook 02's ``integrate_scan``).
    params : MappingParams
        Inverse sensor model and clamp; every cell starts at ``params.l_prior``.
    beam_stride : int
        Use beams ``0, beam_stride, 2 * beam_stride, ...`` of every scan.
    checkpoint_every : int
        Keep a copy of the map every this many scans, so that stepping back rebuilds from the
        nearest checkpoint instead of from the first scan.

    Attributes
    ----------
    k : int
        The index of the latest scan shown (by :meth:`map_at` or :meth:`draw`), from 0 (the
        widget shows it as scan ``k + 1``).
    calls : int
        How many times ``integrate_scan_fn`` was called, in total.
    rebuilds : int
        How many times a parameter change threw the cached maps away.
    last_scan : int
        The scan index given to the latest ``integrate_scan_fn`` call (-1 before the first):
        after an error, the scan it failed on.

    Raises
    ------
    ValueError
        For a log without scans, a grid that is not a :class:`GridSpec` or a bad stride.
    """

    def __init__(
        self,
        log: RunLog,
        grid: GridSpec,
        integrate_scan_fn: IntegrateScanFn,
        params: MappingParams = DEFAULT_PARAMS,
        beam_stride: int = 1,
        checkpoint_every: int = 50,
    ) -> None:
        if not isinstance(log, RunLog) or log.n_scans == 0 or log.scan_geometry is None:
            raise ValueError("MappingPlayer needs a RunLog with at least one scan")
        if not isinstance(grid, GridSpec):
            raise ValueError(f"MappingPlayer: grid must be a GridSpec, found {type(grid).__name__}")
        if not callable(integrate_scan_fn):
            raise TypeError(
                "MappingPlayer needs a function integrate_scan(logodds, grid, pose, ranges, "
                f"geometry, params), found {type(integrate_scan_fn).__name__}"
            )
        if not isinstance(params, MappingParams):
            raise ValueError(
                f"MappingPlayer: params must be a MappingParams, found {type(params).__name__}"
            )
        self.log = log
        self.grid = grid
        self.integrate_scan_fn = integrate_scan_fn
        self.checkpoint_every = _positive_int(checkpoint_every, "checkpoint_every")
        self._params = params
        self._stride = _positive_int(beam_stride, "beam_stride")
        self.k = 0
        self.calls = 0
        self.rebuilds = 0
        self.last_scan = -1
        self._reset_cache()

    # ------------------------------------------------------------------ parameters
    @property
    def params(self) -> MappingParams:
        """The mapping parameters in use."""
        return self._params

    @property
    def beam_stride(self) -> int:
        """The beam stride in use."""
        return self._stride

    @property
    def n_scans(self) -> int:
        """Number of scans in the run."""
        return int(self.log.n_scans)

    @property
    def geometry(self) -> ScanGeometry:
        """The geometry of the beams in use (every ``beam_stride``-th beam)."""
        assert self.log.scan_geometry is not None
        return strided_geometry(self.log.scan_geometry, self._stride)

    def set_params(
        self,
        params: MappingParams | None = None,
        *,
        p_occ: float | None = None,
        p_free: float | None = None,
        clamp: float | None = None,
        beam_stride: int | None = None,
    ) -> bool:
        """Change the parameters; the cached maps are thrown away when anything changed.

        Parameters
        ----------
        params : MappingParams, optional
            New parameters as a whole; the keywords then change fields of it.
        p_occ, p_free : float, optional
            New ``MappingParams.p_occ`` and ``p_free``.
        clamp : float, optional
            A symmetric clamp: ``l_min = -clamp``, ``l_max = clamp``.
        beam_stride : int, optional
            A new beam stride.

        Returns
        -------
        bool
            Whether anything changed (and the map will be rebuilt from the first scan).

        Raises
        ------
        ValueError
            For parameters :class:`MappingParams` refuses, or a bad stride; nothing changes then.
        """
        new = params if params is not None else self._params
        changes: dict[str, float] = {}
        if p_occ is not None:
            changes["p_occ"] = float(p_occ)
        if p_free is not None:
            changes["p_free"] = float(p_free)
        if clamp is not None:
            changes["l_min"], changes["l_max"] = -float(clamp), float(clamp)
        if changes:
            new = dataclasses.replace(new, **changes)
        stride = self._stride if beam_stride is None else _positive_int(beam_stride, "beam_stride")
        if new == self._params and stride == self._stride:
            return False
        self._params, self._stride = new, stride
        self.rebuilds += 1
        self._reset_cache()
        return True

    # ------------------------------------------------------------------ the maps
    def _reset_cache(self) -> None:
        prior = np.full(self.grid.shape, self._params.l_prior, dtype=np.float64)
        self._checkpoints: dict[int, FloatArray] = {-1: prior}
        self._cached_k = -1
        self._state = prior.copy()

    def _integrate(self, k: int, logodds: FloatArray) -> FloatArray:
        self.last_scan = k
        ranges = self.log.scan_ranges[k, :: self._stride]
        out = self.integrate_scan_fn(
            logodds, self.grid, self.log.scan_pose[k], ranges, self.geometry, self._params
        )
        self.calls += 1
        try:
            result = np.array(out, dtype=np.float64)
        except (TypeError, ValueError):
            result = np.empty(0)
        if result.shape != self.grid.shape:
            name = getattr(self.integrate_scan_fn, "__name__", "integrate_scan")
            shape = result.shape if out is not None else None
            raise ValueError(
                f"{name} returned {shape if shape is not None else 'None'} for scan {k}, "
                f"expected a log-odds map of the grid's shape {self.grid.shape}"
            )
        return result

    def map_at(self, k: int) -> FloatArray:
        """The log-odds map after integrating scans ``0 .. k`` (a new array).

        ``k = -1`` gives the prior. Moving forward from the cached map costs one
        ``integrate_scan`` call per scan; moving back restarts from the nearest checkpoint.

        Raises
        ------
        IndexError
            For ``k`` outside ``-1 .. n_scans - 1``.
        """
        if isinstance(k, bool) or not isinstance(k, numbers.Integral):
            raise IndexError(f"MappingPlayer.map_at: k must be an integer scan index, found {k!r}")
        k = int(k)
        if not -1 <= k < self.n_scans:
            raise IndexError(
                f"MappingPlayer.map_at: k must be in -1 .. {self.n_scans - 1}, found {k}"
            )
        if k < self._cached_k:
            start = max(c for c in self._checkpoints if c <= k)
            self._cached_k, self._state = start, self._checkpoints[start].copy()
        while self._cached_k < k:
            nxt = self._cached_k + 1
            self._state = self._integrate(nxt, self._state)
            self._cached_k = nxt
            if nxt % self.checkpoint_every == 0:
                self._checkpoints[nxt] = self._state.copy()
        self.k = max(k, 0)
        return self._state.copy()

    def prob_at(self, k: int) -> FloatArray:
        """The occupancy probabilities after scans ``0 .. k``, shape ``(height, width)``."""
        return _stable_prob(self.map_at(k))

    # ------------------------------------------------------------------ drawing
    def draw(self, ax: Axes, k: int | None = None, show_beams: bool = True) -> None:
        """Draw the probability map after scan ``k``, the robot and the beams of scan ``k``.

        The same as :meth:`draw_static` then :meth:`draw_state` (its ``k`` and ``show_beams``).
        """
        self.draw_static(ax)
        self.draw_state(ax, k=k, show_beams=show_beams)

    def draw_static(self, ax: Axes) -> None:
        """Set what does not change from scan to scan: the map's limits, aspect and labels.

        The x label names the parameters in use (beams, ``p_occ``, ``p_free``, the clamp).
        """
        x0, x1, y0, y1 = self.grid.extent()
        p = self._params
        xlabel = (
            f"x [m]    ({self.geometry.n_beams} beams, p_occ {p.p_occ:.2f}, "
            f"p_free {p.p_free:.2f}, clamp ±{max(abs(p.l_min), abs(p.l_max)):g})"
        )
        ax.set(xlim=(x0, x1), ylim=(y0, y1), aspect="equal", xlabel=xlabel, ylabel="y [m]")

    def draw_state(self, ax: Axes, k: int | None = None, show_beams: bool = True) -> None:
        """Draw the probability map after scan ``k``, the robot, its beams and a title.

        Parameters
        ----------
        ax : matplotlib Axes
            Where to draw, after :meth:`draw_static` (the axis limits are left as they are).
        k : int, optional
            The scan index, from 0; default the latest one shown (:attr:`k`). The title counts
            scans from 1: "scan k + 1 of n_scans".
        show_beams : bool
            Draw the beams in use (every ``beam_stride``-th one) of scan ``k``: all their hits,
            and about a hundred of their rays (:data:`~labkit.demos.display.FRAME_RAYS`).
        """
        k = self.k if k is None else int(k)
        prob = self.prob_at(k)
        ax.imshow(
            prob,
            origin="lower",
            extent=self.grid.extent(),
            cmap="gray_r",
            vmin=0.0,
            vmax=1.0,
            interpolation="nearest",
        )  # as draw_grid draws it, leaving draw_static's labels alone
        pose = self.log.scan_pose[k]
        if show_beams:
            ranges = self.log.scan_ranges[k, :: self._stride]
            draw_scan(pose, ranges, self.geometry, ax=ax, max_rays=FRAME_RAYS)
        draw_robot(pose, ax=ax)
        ax.set_title(f"scan {k + 1} of {self.n_scans}, t = {self.log.scan_t[k]:.1f} s", fontsize=8)


class MappingPlayerWidget(FigureWidget):
    """The widget over a :class:`MappingPlayer`: play button, sliders and a figure.

    The widget counts scans from 1, as a student does: the scan slider, the play button, the
    status line and the title all show scan ``k + 1`` of ``n_scans`` when the player is at
    scan index ``k`` (:attr:`MappingPlayer.k`, from 0).

    Parameters
    ----------
    player : MappingPlayer
        What to play (the widget's :attr:`~labkit.demos.display.FigureWidget.model`); the widget
        starts at its scan :attr:`MappingPlayer.k`.
    play_step : int
        Scans per step of the play button.
    interval : int
        Milliseconds between steps of the play button.
    figsize, dpi
        As for :class:`~labkit.demos.display.FigureWidget`.

    Attributes
    ----------
    scan : ipywidgets.IntSlider
        The scan shown, counted from 1: ``1 .. n_scans``.
    play : ipywidgets.Play
        Steps ``scan`` forward (linked to it).
    p_occ, p_free, clamp : ipywidgets.FloatSlider
        ``MappingParams.p_occ`` in ``[0.51, 0.99]``, ``p_free`` in ``[0.01, 0.49]`` and the
        symmetric clamp ``l_max = -l_min`` in ``[0.5, 50]``.
    beam_stride : ipywidgets.IntSlider
        Every how many beams one is used, ``1 .. max(1, n_beams // 10)`` (down to 10 beams).
    show_beams : ipywidgets.Checkbox
        Draw the beams of the current scan.
    status : ipywidgets.Label
        What is shown, or the message of an error.

    Notes
    -----
    The axes, ticks and labels are the background (:class:`~labkit.demos.display.FigureWidget`,
    whose ``output``, ``widget``, ``frames`` and ``last_png`` it has too): a frame draws only
    the map, the beams, the robot and the title.
    """

    margins: ClassVar[dict[str, float]] = {"left": 0.1, "right": 0.98, "bottom": 0.09, "top": 0.93}

    def __init__(
        self,
        player: MappingPlayer,
        play_step: int = 5,
        interval: int = 200,
        figsize: tuple[float, float] = (6.0, 5.0),
        dpi: int = 72,
    ) -> None:
        import ipywidgets as w

        super().__init__(figsize, dpi, model=player)
        self.player = player
        p, n, k = player.params, player.n_scans, player.k
        self.scan = slider("scan", k + 1, 1, n)
        self.play = w.Play(value=k + 1, min=1, max=n, step=int(play_step), interval=int(interval))
        w.link((self.play, "value"), (self.scan, "value"))
        self.p_occ = slider("p_occ", p.p_occ, 0.51, 0.99, 0.01, live=False)
        self.p_free = slider("p_free", p.p_free, 0.01, 0.49, 0.01, live=False)
        clamp = max(abs(p.l_min), abs(p.l_max))
        self.clamp = slider("clamp ±", clamp, 0.5, 50.0, 0.5, live=False)
        assert player.log.scan_geometry is not None
        max_stride = max(1, player.log.scan_geometry.n_beams // 10)
        self.beam_stride = slider("beam stride", player.beam_stride, 1, max_stride, live=False)
        self.show_beams = w.Checkbox(value=True, description="show beams")
        self.scan.observe(lambda _change: self.redraw(), names="value")
        self.show_beams.observe(lambda _change: self.redraw(), names="value")
        for control in (self.p_occ, self.p_free, self.clamp, self.beam_stride):
            control.observe(lambda _change: self._params_changed(), names="value")
        self.layout(
            w.HBox([self.play, self.scan, self.show_beams]),
            w.HBox([self.p_occ, self.p_free]),
            w.HBox([self.clamp, self.beam_stride]),
        )
        player.map_at(self.k)  # a stub raises NotImplementedError here
        self.redraw()

    @property
    def k(self) -> int:
        """The scan index shown, from 0: ``scan.value - 1``."""
        return int(self.scan.value) - 1

    def _params_changed(self) -> None:
        self.apply(
            lambda: self.player.set_params(
                p_occ=float(self.p_occ.value),
                p_free=float(self.p_free.value),
                clamp=float(self.clamp.value),
                beam_stride=int(self.beam_stride.value),
            )
        )

    def background_key(self) -> Hashable:
        """The grid (its extent sets the limits) and the parameters (the x label names them)."""
        return (self.player.grid, self.player.params, self.player.beam_stride)

    def draw_frame(self) -> str:
        """The map after the slider's scan, the robot and its beams; what is shown, or an error."""
        ax = self.figure.axes[0]
        k = self.k
        try:
            self.player.draw_state(ax, k=k, show_beams=bool(self.show_beams.value))
        except Exception as exc:  # the student's integrate_scan failed: say so, keep the widget
            failed = self.player.last_scan + 1  # counted from 1, as in "scan 13 of 20"
            status = f"error at scan {failed}: {type(exc).__name__}: {exc}"
            ax.set_title(status[:90], fontsize=8)
            return status
        return (
            f"scan {k + 1} of {self.player.n_scans}; integrate_scan calls so far: "
            f"{self.player.calls}"
        )


def mapping_player(
    log: RunLog,
    grid: GridSpec,
    integrate_scan_fn: IntegrateScanFn,
    params: MappingParams = DEFAULT_PARAMS,
    beam_stride: int = 1,
    start: int = 1,
    play_step: int = 5,
) -> ipywidgets.VBox:
    """A widget that replays a run and redraws the map, the robot and its beams as it goes.

    Parameters
    ----------
    log : RunLog
        A recorded run with scans.
    grid : GridSpec
        The map's grid.
    integrate_scan_fn : callable
        ``integrate_scan_fn(logodds, grid, pose, ranges, geometry, params) -> logodds``: yours,
        or any other implementation.
    params : MappingParams
        The parameters at first (the sliders change them).
    beam_stride : int
        The beam stride at first.
    start : int
        The scan shown at first, counted from 1 as on the widget's slider: ``1 .. n_scans``.
    play_step : int
        Scans per step of the play button.

    Returns
    -------
    ipywidgets.VBox
        Display it (make it the last expression of a cell). The :class:`MappingPlayerWidget`
        behind it is its ``demo`` attribute, the :class:`MappingPlayer` is ``demo.player``.

    Raises
    ------
    NotImplementedError
        When ``integrate_scan_fn`` is a stub (call it through :func:`labkit.exercises.attempt`
        to get one line instead).
    """
    player = MappingPlayer(log, grid, integrate_scan_fn, params=params, beam_stride=beam_stride)
    if isinstance(start, bool) or not isinstance(start, numbers.Integral):
        raise ValueError(f"mapping_player: start must be an integer scan number, found {start!r}")
    if not 1 <= int(start) <= player.n_scans:
        raise ValueError(
            f"mapping_player: start must be a scan number in 1 .. {player.n_scans} (counted "
            f"from 1, as on the slider), found {start!r}"
        )
    player.k = int(start) - 1
    return MappingPlayerWidget(player, play_step=play_step).boxed()
