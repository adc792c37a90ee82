"""Error carried forward: one mistake costs once.

Some exercises call the student's other exercises: ``particle_filter_step`` calls their
``sample_motion_odometry``, ``ips_likelihood``, ``normalize_log_weights``, ... (the catalogue's
:attr:`labkit.exercises.Exercise.uses`). A wrong helper would otherwise also cost every point of
a correct dependent function. So a hidden test of a dependent function computes what it expects
from a :class:`Helpers` (the fixture ``given``): the plugin runs it with the reference's helpers
first and, if it fails, once more with the student's own helpers. A function that is right
*given what its helpers return* keeps its points; the feedback says that it was graded with
the student's helpers.

A composition (:func:`particle_filter_step`, :func:`integrate_scan`, :func:`build_map`,
:func:`ips_likelihood`, :func:`mcl_step`) is the reference algorithm written as calls of its
helpers, in the order and with the random streams the stub's contract gives. With the
reference's helpers it returns what the reference returns (``tests/autograder/
test_carry_forward.py`` checks it); with the student's helpers it returns what a correct
dependent function returns on top of them.

The student's helpers are called through :class:`autograder.plugin.StudentFunction` (in the
jail when there is one), on copies; a ``numpy.random.Generator`` argument comes back as the
helper left it and is advanced in place, so a composition draws the same random numbers the
student's own dependent function would.

One file of some 500 lines: the compositions, the helpers' two sources and the pytest hook that
runs a test again with the student's helpers are one mechanism, which the hidden tests of every
notebook import as one module (``cf.<exercise>``).

Examples
--------
>>> import numpy as np
>>> h = reference_helpers()
>>> p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 3.1]])
>>> z = [0.0, 0.0, -3.1]
>>> bool(np.allclose(ips_likelihood(h, p, z, 0.3, 0.2), h.ips_likelihood(p, z, 0.3, 0.2)))
True
"""

from __future__ import annotations

import copy
import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from labkit.exercises import get_exercise
from labkit.localization import MCLState, beam_indices
from labkit.scan import ScanGeometry

__all__ = [
    "CARRIED",
    "Carried",
    "Helpers",
    "build_map",
    "integrate_scan",
    "ips_likelihood",
    "mcl_step",
    "particle_filter_step",
    "reference_helpers",
    "student_helpers",
]

FloatArray = NDArray[np.float64]


class Helpers:
    """Where a composition takes its helper functions from, by exercise name.

    Parameters
    ----------
    lookup : callable
        ``lookup(name)`` returns the function of that exercise.
    label : str
        ``"reference"`` or ``"student"``: whose helpers these are (for messages).
    """

    def __init__(self, lookup: Callable[[str], Callable[..., Any]], label: str) -> None:
        self._lookup = lookup
        self.label = label

    def __getattr__(self, name: str) -> Callable[..., Any]:
        if name.startswith("_"):
            raise AttributeError(name)
        return self._lookup(name)

    def __repr__(self) -> str:
        return f"<{self.label} helpers>"


def _reference_function(name: str) -> Callable[..., Any]:
    """The reference solution of exercise ``name`` (from its notebook's solutions module)."""
    notebook = get_exercise(name).notebook
    module = importlib.import_module(f"solutions.{notebook[3:]}")
    fn: Callable[..., Any] = getattr(module, name)
    return fn


def reference_helpers() -> Helpers:
    """The reference solutions as helpers: a composition then returns the reference's answer."""
    return Helpers(_reference_function, "reference")


def student_helpers(student: Any, differs: set[str] | None = None) -> Helpers:
    """The student's own functions as helpers (``student`` is the plugin's ``student`` fixture).

    Each call goes through ``student.NAME.call`` (copies in, copies out); a
    ``numpy.random.Generator`` argument is then set to the state the student's function left
    its copy in, so the random stream goes on as in the student's own dependent function.
    A helper that raises raises :class:`autograder.plugin.StudentError`.

    Parameters
    ----------
    student : autograder.plugin.Student
        The graded namespace's functions.
    differs : set of str, optional
        If given, every call is also made to the reference on copies of the same inputs
        (the same random numbers), and the names of the helpers whose answer differed from the
        reference's are added to it: these are the helpers the feedback names.
    """

    def lookup(name: str) -> Callable[..., Any]:
        fn = getattr(student, name)

        def call(*args: Any, **kwargs: Any) -> Any:
            before = copy.deepcopy((args, kwargs)) if differs is not None else None
            done = fn.call(*args, **kwargs)
            _advance_generators(args, done.args)
            _advance_generators(kwargs, done.kwargs)
            if before is not None and differs is not None and name not in differs:
                if not _agrees(name, done.result, _reference_function(name), *before):
                    differs.add(name)
            return done.result

        call.__name__ = name
        return call

    return Helpers(lookup, "student")


_UP_TO_A_CONSTANT = frozenset({"ips_likelihood"})
"""Helpers whose answers are equivalent up to an additive constant (a log-likelihood)."""


def _agrees(
    name: str, got: Any, reference: Callable[..., Any], args: Any, kwargs: dict[str, Any]
) -> bool:
    """Whether ``got`` is what ``reference(*args, **kwargs)`` returns (tolerances of 1e-9)."""
    try:
        want = reference(*args, **kwargs)
        a, b = np.asarray(got, dtype=np.float64), np.asarray(want, dtype=np.float64)
    except (TypeError, ValueError):  # ragged or not numbers: the student's answer is not it
        return False
    if a.shape != b.shape:
        return False
    if name in _UP_TO_A_CONSTANT and a.size:
        a, b = a - a.flat[0], b - b.flat[0]
    return bool(np.allclose(a, b, rtol=1e-9, atol=1e-9, equal_nan=True))


def _advance_generators(before: Any, after: Any) -> None:
    """Give each ``numpy.random.Generator`` in ``before`` the state of its copy in ``after``."""
    pairs = before.items() if isinstance(before, Mapping) else enumerate(before)
    for key, value in pairs:
        if isinstance(value, np.random.Generator):
            copy = after.get(key) if isinstance(after, Mapping) else _nth(after, key)
            if isinstance(copy, np.random.Generator):
                value.bit_generator.state = copy.bit_generator.state


def _nth(items: Any, k: Any) -> Any:
    return items[k] if isinstance(k, int) and 0 <= k < len(items) else None


# ----------------------------------------------------------------------------- compositions
def ips_likelihood(
    h: Helpers, particles: Any, ips_pose: Any, sigma_xy: float, sigma_yaw: float
) -> FloatArray:
    """``ips_likelihood`` with the yaw difference wrapped by ``h.wrap_angle``.

    Parameters
    ----------
    h : Helpers
        Supplies ``wrap_angle``.
    particles : array_like of float, shape (N, 3)
        Particle poses, metres and radians.
    ips_pose : array_like of float, shape (3,)
        The reading ``(x, y, yaw)``.
    sigma_xy, sigma_yaw : float
        Standard deviations, metres and radians.

    Returns
    -------
    ndarray of float64, shape (N,)
        The Gaussian log-density of the reading, constants included.
    """
    p = np.asarray(particles, dtype=np.float64)
    z = np.asarray(ips_pose, dtype=np.float64)
    dyaw = np.asarray(h.wrap_angle(z[2] - p[:, 2]), dtype=np.float64)
    sq = (z[0] - p[:, 0]) ** 2 + (z[1] - p[:, 1]) ** 2
    const = math.log(2 * math.pi * sigma_xy**2) + math.log(math.sqrt(2 * math.pi) * sigma_yaw)
    out: FloatArray = -sq / (2 * sigma_xy**2) - dyaw**2 / (2 * sigma_yaw**2) - const
    return out


def particle_filter_step(
    h: Helpers,
    particles: Any,
    weights: Any,
    odom_prev: Any,
    odom_now: Any,
    ips_pose: Any,
    params: Any,
    rng: np.random.Generator,
) -> tuple[FloatArray, FloatArray]:
    """One step of the IPS particle filter, written as calls of its helpers.

    Predict with ``h.sample_motion_odometry`` (the motion noise first from ``rng``), weight
    with ``h.ips_likelihood`` and ``h.normalize_log_weights``, and, when
    ``h.effective_sample_size`` is below ``params.resample_threshold * N``, resample with
    ``h.low_variance_resample`` or ``h.resampling_wheel`` (``params.resampler``) from ``rng``.

    Parameters
    ----------
    h : Helpers
        Supplies the helpers named above.
    particles, weights, odom_prev, odom_now, ips_pose, params, rng
        As ``particle_filter_step`` (notebook 04).

    Returns
    -------
    particles : ndarray of float64, shape (N, 3)
        The new particles.
    weights : ndarray of float64, shape (N,)
        Their weights, summing to 1.
    """
    p = np.asarray(particles, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    moved = np.asarray(
        h.sample_motion_odometry(p, odom_prev, odom_now, params.alphas, rng), dtype=np.float64
    )
    if ips_pose is None:
        return moved, w
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    log_w = log_w + np.asarray(
        h.ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw), dtype=np.float64
    )
    w = np.asarray(h.normalize_log_weights(log_w), dtype=np.float64)
    n = w.shape[0]
    if float(h.effective_sample_size(w)) >= params.resample_threshold * n:
        return moved, w
    resample = h.resampling_wheel if params.resampler == "wheel" else h.low_variance_resample
    idx = np.asarray(resample(w, rng), dtype=np.intp)
    return moved[idx], np.full(n, 1.0 / n)


def integrate_scan(
    h: Helpers, logodds: Any, grid: Any, pose: Any, ranges: Any, geometry: Any, params: Any
) -> FloatArray:
    """One scan into a log-odds map, written as calls of its helpers.

    Beam end points and kinds as the contract says (a valid reading up to the usable range is
    a hit; beyond it, or a no-return, is traced free to ``min(range_max, usable_range)``;
    anything else is skipped); each traced beam's cells from ``h.bresenham`` between the
    cells ``h.world_to_cell`` gives the robot and the end point, its increments from
    ``h.inverse_sensor_model``; cells outside the grid dropped; summed; clamped.

    Parameters
    ----------
    h : Helpers
        Supplies ``world_to_cell``, ``bresenham`` and ``inverse_sensor_model``.
    logodds, grid, pose, ranges, geometry, params
        As ``integrate_scan`` (notebook 02).

    Returns
    -------
    ndarray of float64, shape (height, width)
        The clamped log-odds map after the scan.
    """
    out = np.array(logodds, dtype=np.float64)
    p = np.asarray(pose, dtype=np.float64)
    r = np.asarray(ranges, dtype=np.float64)
    rmin, rmax = float(geometry.range_min), float(geometry.range_max)
    usable = float(params.usable_range)
    with np.errstate(invalid="ignore"):
        valid = (r >= rmin) & (r <= rmax)
        no_return = r > rmax
        hit = valid & (r <= usable)
    traced = np.flatnonzero(valid | no_return)
    origin = np.array([grid.origin_x, grid.origin_y])
    if traced.size:
        dist = np.where(hit, r, min(rmax, usable))[traced]
        angle = p[2] + np.asarray(geometry.angles())[traced]
        ends = np.column_stack([p[0] + dist * np.cos(angle), p[1] + dist * np.sin(angle)])
        c0 = np.asarray(h.world_to_cell(p[:2], origin, grid.resolution)).reshape(2)
        c1 = np.asarray(h.world_to_cell(ends, origin, grid.resolution)).reshape(-1, 2)
        for k, beam in enumerate(traced):
            cells = np.asarray(
                h.bresenham(int(c0[0]), int(c0[1]), int(c1[k, 0]), int(c1[k, 1]))
            ).reshape(-1, 2)
            inc = np.asarray(
                h.inverse_sensor_model(cells, bool(hit[beam]), params.l_occ, params.l_free),
                dtype=np.float64,
            ).reshape(-1)
            ix, iy = cells[:, 0], cells[:, 1]
            inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
            np.add.at(out, (iy[inside], ix[inside]), inc[inside])
    result: FloatArray = np.clip(out, params.l_min, params.l_max)
    return result


def build_map(h: Helpers, log: Any, grid: Any, params: Any, beam_stride: int = 1) -> FloatArray:
    """The map of a whole run, written as calls of ``h.integrate_scan``, scan after scan.

    Parameters
    ----------
    h : Helpers
        Supplies ``integrate_scan``.
    log, grid, params, beam_stride
        As ``build_map`` (notebook 02): every cell starts at ``params.l_prior``, scan ``k``
        is integrated at ``log.scan_pose[k]`` with beams ``0, beam_stride, ...``.

    Returns
    -------
    ndarray of float64, shape (height, width)
        The log-odds map after the last scan.
    """
    g = log.scan_geometry
    geometry = ScanGeometry(
        angle_min=g.angle_min,
        angle_increment=g.angle_increment * beam_stride,
        n_beams=len(range(0, g.n_beams, beam_stride)),
        range_min=g.range_min,
        range_max=g.range_max,
    )
    lo: FloatArray = np.full(grid.shape, float(params.l_prior))
    for pose, ranges in zip(log.scan_pose, log.scan_ranges, strict=True):
        lo = np.asarray(
            h.integrate_scan(lo, grid, pose, ranges[::beam_stride], geometry, params),
            dtype=np.float64,
        )
    return lo


def _wrap(angle: float) -> float:
    """An angle wrapped to ``[-pi, pi)``."""
    wrapped = angle - 2.0 * math.pi * math.floor((angle + math.pi) / (2.0 * math.pi))
    return wrapped - 2.0 * math.pi if wrapped >= math.pi else wrapped


def _inject(h: Helpers, particles: FloatArray, p_random: float, mcl_map: Any, rng: Any) -> None:
    """Replace each particle by ``h.sample_free_poses`` with probability ``p_random``, in place."""
    slots = np.less(rng.random(particles.shape[0]), p_random)
    m = int(slots.sum())
    if m:
        particles[slots] = np.asarray(
            h.sample_free_poses(m, mcl_map.free, mcl_map.grid, rng), dtype=np.float64
        )


def _kld_set(
    h: Helpers,
    moved: FloatArray,
    w: FloatArray,
    p_random: float,
    mcl_map: Any,
    params: Any,
    rng: Any,
) -> FloatArray:
    """KLD-sampling's new set: the shortest prefix of candidates that ``h``'s bound allows."""
    n_max = params.max_particles
    cumulative = np.cumsum(w)
    idx = np.searchsorted(cumulative, rng.random(n_max) * cumulative[-1], side="right")
    candidates = moved[np.minimum(idx, w.shape[0] - 1)]
    if p_random > 0:
        _inject(h, candidates, p_random, mcl_map, rng)
    n = params.min_particles
    while n < n_max:  # n <- need(n) from min_particles: the first n with need(n) <= n
        k = h.kld_bin_count(candidates[:n], params.kld_bin)
        need = int(h.kld_sample_size(k, params.kld_err, params.kld_z, params.min_particles, n_max))
        if need <= n:
            break
        n = min(need, n_max)
    out: FloatArray = candidates[:n]
    return out


def mcl_step(
    h: Helpers,
    state: Any,
    odom_now: Any,
    ranges: Any,
    geometry: Any,
    laser_pose: Any,
    mcl_map: Any,
    params: Any,
    rng: np.random.Generator,
) -> Any:
    """One step of lidar MCL (notebook 05, AMCL's), written as calls of its helpers.

    Unless forced, nothing happens before the odometry moved ``update_min_d`` or turned
    ``update_min_a``. Then ``h.sample_motion_odometry`` (the motion noise first from ``rng``),
    weights ``w * exp(h.scan_log_likelihood(...))`` normalised in log space, the per-beam
    average likelihood into ``h.augmented_mcl_update``, and, when the interval allows and the
    effective sample size is below the threshold, resampling: ``h.low_variance_resample`` or
    KLD's draws (``rng.random(max_particles)``) sized by ``h.kld_bin_count`` and
    ``h.kld_sample_size``, with ``h.sample_free_poses`` injected (augmented MCL).

    Parameters
    ----------
    h : Helpers
        Supplies the helpers named above.
    state, odom_now, ranges, geometry, laser_pose, mcl_map, params, rng
        As ``mcl_step`` (notebook 05).

    Returns
    -------
    labkit.localization.MCLState
        The new state (``state`` itself when the step does not update).
    """
    odom = np.asarray(odom_now, dtype=np.float64)
    r = np.asarray(ranges, dtype=np.float64)
    if not _update_due(state, odom, params):
        return state
    moved = np.asarray(
        h.sample_motion_odometry(state.particles, state.odom, odom, params.alphas, rng),
        dtype=np.float64,
    )
    ll = np.asarray(
        h.scan_log_likelihood(
            moved, r, geometry, laser_pose, mcl_map.distance, mcl_map.grid, params
        ),
        dtype=np.float64,
    )
    with np.errstate(divide="ignore"):
        log_prior = np.log(state.weights)
    log_w = ll + log_prior
    w = np.exp(log_w - log_w.max())
    w /= w.sum()
    slow, fast, p_random = _averages(h, state, log_prior, ll, r, geometry, params)
    n, updates = w.shape[0], state.updates_since_resample + 1
    if updates < params.resample_interval or 1.0 / np.dot(w, w) >= params.resample_threshold * n:
        return MCLState(moved, w, odom, False, updates, slow, fast)
    if params.kld:
        particles = _kld_set(h, moved, w, p_random, mcl_map, params, rng)
    else:
        particles = moved[np.asarray(h.low_variance_resample(w, rng), dtype=np.intp)]
        if p_random > 0:
            _inject(h, particles, p_random, mcl_map, rng)
    size = particles.shape[0]
    return MCLState(particles, np.full(size, 1.0 / size), odom, False, 0, slow, fast)


def _update_due(state: Any, odom: FloatArray, params: Any) -> bool:
    """Whether the filter updates: forced, or moved ``update_min_d`` or turned ``update_min_a``."""
    dx, dy = float(odom[0] - state.odom[0]), float(odom[1] - state.odom[1])
    turn = abs(_wrap(float(odom[2] - state.odom[2])))
    return bool(
        state.force_update
        or math.hypot(dx, dy) >= params.update_min_d
        or turn >= params.update_min_a
    )


def _averages(
    h: Helpers,
    state: Any,
    log_prior: FloatArray,
    ll: FloatArray,
    r: FloatArray,
    geometry: Any,
    params: Any,
) -> tuple[float, float, float]:
    """``(w_slow, w_fast, p_random)`` after a scan, by ``h.augmented_mcl_update``.

    The average is the weighted mean of each particle's per-beam likelihood over the beams used
    that carry a hit; without such a beam the averages stay and ``p_random`` is 0, as it is
    without ``params.augmented``.
    """
    used = r[beam_indices(geometry.n_beams, params.max_beams)]
    with np.errstate(invalid="ignore"):
        m = int(
            np.sum(np.isfinite(used) & (used >= geometry.range_min) & (used < geometry.range_max))
        )
    slow, fast, p_random = state.w_slow, state.w_fast, 0.0
    if m:  # the weighted average of each particle's per-beam likelihood
        x = log_prior + ll / (params.likelihood_power * m)
        top = float(x.max())
        w_avg = math.exp(top) * float(np.exp(x - top).sum())
        new = h.augmented_mcl_update(slow, fast, w_avg, params.alpha_slow, params.alpha_fast)
        slow, fast, p_random = (float(v) for v in new)
    if not params.augmented:
        p_random = 0.0
    return slow, fast, p_random


# ----------------------------------------------------------------------------- the plugin part
@dataclass(frozen=True)
class Carried:
    """A test that passed only given the student's own helpers.

    Attributes
    ----------
    helpers : tuple of str
        The helpers whose answers differed from the reference's during the test (sorted);
        may be empty when the difference was in the random numbers they drew.
    """

    helpers: tuple[str, ...]

    def describe(self, exercise: str) -> str:
        """One line for the feedback, e.g. ``graded given your own ips_likelihood ...``."""
        if not self.helpers:
            return f"{exercise} is right given what your own helpers return (graded with them)"
        names = ", ".join(self.helpers)
        return (
            f"{exercise} is right given your own {names} (graded with them): the mistake is "
            f"in {names}, and costs points there only"
        )


CARRIED = pytest.StashKey[Carried]()
"""Stash key of a test item that passed given the student's helpers."""


@pytest.fixture
def given() -> Helpers:
    """The helpers a dependent exercise's test computes its expectations with.

    The reference's helpers; when the test fails with them, :func:`pytest_pyfunc_call` runs
    it once more with the student's own (error carried forward).
    """
    return reference_helpers()


@pytest.hookimpl(tryfirst=True)
def pytest_pyfunc_call(pyfuncitem: pytest.Function) -> bool | None:
    """Run a test that takes ``given``; if it fails, once more with the student's helpers.

    Only tests of an exercise with :attr:`~labkit.exercises.Exercise.uses`, and only after a
    wrong answer (an assertion or ``pytest.fail``), not after an error or a time-out.
    """
    if "given" not in pyfuncitem.funcargs:
        return None
    marker = pyfuncitem.get_closest_marker("exercise")
    uses = get_exercise(marker.args[0]).uses if marker is not None and marker.args else ()
    names = pyfuncitem._fixtureinfo.argnames
    args = {name: pyfuncitem.funcargs[name] for name in names}
    if not uses or "student" not in pyfuncitem.funcargs:
        pyfuncitem.obj(**args)
        return True
    try:
        pyfuncitem.obj(**args)
    except (AssertionError, pytest.fail.Exception) as plain:
        differs: set[str] = set()
        args["given"] = student_helpers(pyfuncitem.funcargs["student"], differs)
        try:
            pyfuncitem.obj(**args)
        except (Exception, pytest.fail.Exception):
            raise plain from None
        pyfuncitem.stash[CARRIED] = Carried(tuple(sorted(differs)))
    return True
