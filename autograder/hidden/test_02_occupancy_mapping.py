"""Hidden tests of notebook 02 (occupancy mapping).

``prob_to_logodds`` (1 point: values 0.5, bad input 0.5), ``logodds_to_prob`` (2),
``inverse_sensor_model`` (2), ``integrate_scan`` (6: 1 per test, but 0.5 for
``scan_invalid_readings``, ``scan_usable_range``, ``scan_new_array`` and ``scan_bad_input``),
``build_map`` (4: 1 per test, but 0.5 for ``build_map_matches_ref`` and ``build_map_bad_input``).
The bad-input tests came with issue 14 (every promise of a stub's docstring graded); their points
were taken from the usable range (an extension of the lab) and from the plain run of build_map
(which every other build test also exercises).

Instructors only. Loaded by path by :func:`autograder.grade.grade_notebook` with the plugin
:mod:`autograder.plugin` (fixtures ``student`` and ``ref``). Inputs are drawn from fixed seeds;
the probability functions and the inverse sensor model are checked against their formulas, the
maps against the reference solution (:mod:`solutions.occupancy_mapping`).

Each function is graded as it behaves in the submission: an ``integrate_scan`` that traces its
beams with the ``world_to_cell`` and ``bresenham`` pasted into the carry-over cell, or a
``build_map`` that calls the student's ``integrate_scan``, depends on them. No test here calls
the carry-over functions for points (they are notebook 01's), but when a map test fails and they
are broken, its message says so first. (Grading 02's functions apart from them would mean
rebinding those names inside the jail, to code the student's process could read back.)

The map tests are built so that each aspect fails its own test: outside the clamp test, every
cell's log-odds stays within +-4.5 (so any clamp, or none, gives the same map there), the
readings are all valid except in the tests about invalid and no-return readings and the usable
range, the usable range (``MappingParams.usable_range``) is infinite except in its own test,
and every beam stays inside the grid except in the test about leaving it.
``tests/autograder/test_hidden_0102.py`` holds the matrix:

=====================================  ==================================================
wrong answer                           tests it fails
=====================================  ==================================================
prob_to_logodds: ``np.log10``          prob_to_logodds_values
logodds_to_prob: ``e / (1 + e)``,      logodds_to_prob_stable (nan at l = 1000)
``e = exp(l)``
logodds_to_prob: ``1 / (1 + exp(-l))`` none: its values are right (its overflow warning for
                                       l << 0 cannot be seen through the jail)
inverse_sensor_model: hit cell free    ism_hit
ism: hit cell free *and* occupied      ism_hit
ism: ``if hit is True``                ism_hit (numpy bools, what array comparisons give)
ism: last cell dropped without a hit   ism_no_hit_and_empty
integrate_scan: seed, Bresenham        every integrate_scan test but scan_new_array
vectors never cleared between beams
scan: seed, y flipped (``map[-iy]``)   every integrate_scan test but scan_new_array
scan: ``np.flipud`` of the map         every integrate_scan test but scan_new_array
scan: hit cell free, or also free      every integrate_scan test but scan_new_array
scan: seed, end point clamped to the   scan_leaving_grid
positive edge; or clipped into grid
scan: seed, clamp at +-50; guarded     scan_clamp
add (``if l < l_max: l += l_occ``)
scan: clamp before summing, or after   scan_clamp
every beam
scan: max-range reading makes a hit;   scan_no_return, scan_usable_range (which has
or no-return readings skipped          no-return readings too)
scan: range_min ignored                scan_invalid_readings
scan: usable range ignored; a hit      scan_usable_range
beyond it occupied (at the reading or
at the usable range); one beyond it
skipped; ``r < usable_range``; the
no-return traced to range_max, or to
the usable range past range_max
scan: input map modified in place      scan_new_array
any function: no input checks          its bad_input test
build_map: starts at 0, not the prior  build_map_prior
build_map: scans at odometry poses     build_map_poses_and_order
build_map: stride without a new        build_map_beam_stride
geometry, or with the old increment
=====================================  ==================================================

Failure messages show one offending case at most, never the inputs in bulk.

One file per notebook, whatever its length: the grader runs one hidden test file per notebook,
``autograder/hidden/test_<notebook>.py`` (:func:`autograder.grade.hidden_test_file`); the helpers
every notebook's tests share live in :mod:`autograder.hidden._common`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import solutions.grids_and_bresenham as notebook01
from autograder import carry_forward as cf
from autograder.hidden._common import HINT, MISTAKE, Refusal, as_array, assert_refuses, show, wrap
from autograder.plugin import NotImplementedByStudent, StudentError
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

P2L = pytest.mark.exercise("prob_to_logodds")
L2P = pytest.mark.exercise("logodds_to_prob")
ISM = pytest.mark.exercise("inverse_sensor_model")
SCAN = pytest.mark.exercise("integrate_scan")
BUILD = pytest.mark.exercise("build_map")

UNCLAMPED = 4.5
"""Outside the clamp test, every cell of every expected map stays within +-UNCLAMPED."""

TOL = 1e-9
"""Absolute tolerance on log-odds (sums of a few dozen increments, in any order)."""


# ----------------------------------------------------------------------------- carry-over
CARRY_OVER_PROBES = {
    "world_to_cell": [((np.array([[0.3, -0.7], [2.5, 1.2], [-3.1, -0.05]]), (-1.0, 0.5), 0.25))],
    "bresenham": [(0, 0, 5, 2), (3, 1, -4, -6), (0, 0, 4, 2), (2, -1, -3, 4), (1, 1, 1, 1)],
}
"""Calls that show whether the carry-over cell's functions behave like notebook 01's."""


def _carry_over_problem(student: Any) -> str:
    """``""`` if the submission's world_to_cell and bresenham pass a few probes; else why not."""
    for name, calls in CARRY_OVER_PROBES.items():
        for args in calls:
            shown = f"{name}{args}" if name == "bresenham" else f"{name}(...)"
            try:
                got = np.asarray(getattr(student, name)(*args))
            except NotImplementedByStudent:
                return f"the carry-over cell's {name} is not implemented yet"
            except (StudentError, TypeError, ValueError) as exc:
                return f"the carry-over cell's {name} fails ({exc})"
            except pytest.fail.Exception as exc:  # no such function (older plugins fail here)
                return f"the carry-over cell has a problem ({exc.msg})"
            want = getattr(notebook01, name)(*args)
            if got.shape != want.shape or not np.array_equal(got, want):
                return f"the carry-over cell's {name} is wrong ({shown} = {got.tolist()})"
    return ""


@contextlib.contextmanager
def _blame_carry_over(student: Any, function: str) -> Iterator[None]:
    """On a failure, say first when the carry-over functions that ``function`` may use are broken.

    ``function`` is graded as it behaves in the submission, with whatever world_to_cell and
    bresenham it calls; a "not implemented yet" is left as it is.
    """
    try:
        yield
    except NotImplementedByStudent:
        raise
    except (pytest.fail.Exception, StudentError) as exc:
        problem = _carry_over_problem(student)
        if not problem:
            raise
        text = exc.describe() if isinstance(exc, StudentError) else str(exc.msg)
        pytest.fail(f"{problem}, and {function} may use it: fix it there first. {text}")


# ----------------------------------------------------------------------------- helpers
def _close(got: np.ndarray, want: np.ndarray, rtol: float, atol: float) -> np.ndarray:
    """Elementwise |got - want| <= atol + rtol |want|, infinities equal to themselves."""
    with np.errstate(invalid="ignore"):
        ok = np.abs(got - want) <= atol + rtol * np.abs(want)
    return ok | (got == want)


def _check_values(got: Any, want: np.ndarray, x: np.ndarray, call: str, rtol: float) -> None:
    """``got`` has ``want``'s shape (a float for a scalar) and its values; fail on one element."""
    if want.ndim == 0:
        if np.ndim(got) != 0:
            pytest.fail(f"{call} returned shape {np.shape(got)}, expected a single float")
        got = as_array(got, call)
    else:
        got = as_array(got, call)
        if got.shape != want.shape:
            pytest.fail(f"{call} returned shape {got.shape}, expected {want.shape}")
    bad = np.flatnonzero(~_close(got, want, rtol, 1e-12).reshape(-1))
    if bad.size:
        i = int(bad[0])
        pytest.fail(
            f"{call}: for {float(x.reshape(-1)[i])!r} you return {float(got.reshape(-1)[i])!r}, "
            f"expected {float(want.reshape(-1)[i])!r}"
        )


def _float64(value: Any, x: np.ndarray, call: str) -> None:
    """For an array input, fail unless ``value`` is a float64 numpy array."""
    if x.ndim and not (isinstance(value, np.ndarray) and value.dtype == np.float64):
        kind = f"dtype {value.dtype}" if isinstance(value, np.ndarray) else type(value).__name__
        pytest.fail(f"{call} returned {kind}, expected a numpy array of float64")


# ----------------------------------------------------------------------------- prob_to_logodds
@P2L
@pytest.mark.points(0.5)
@MISTAKE("log10 (or log2) instead of the natural log")
@HINT("Log-odds use the natural logarithm: np.log(p / (1 - p)).")
def test_prob_to_logodds_values(student: Any) -> None:
    """The natural log of p / (1 - p), near 0 and 1 too: a float for a float, arrays of float64."""
    rng = np.random.default_rng(544_501)
    inputs: list[Any] = [0.5, 0.9, 0.4, float(rng.uniform(0.01, 0.99)), 1e-7, 1.0 - 1e-7]
    inputs += [rng.uniform(0.001, 0.999, 9), rng.uniform(0.01, 0.99, (3, 4))]
    inputs.append(np.concatenate([rng.uniform(1e-9, 1e-3, 5), 1.0 - rng.uniform(1e-9, 1e-3, 5)]))
    for p in inputs:
        x = np.asarray(p, dtype=np.float64)
        want = np.vectorize(lambda q: math.log(q) - math.log1p(-q))(x).astype(np.float64)
        call = "prob_to_logodds(" + (f"{p!r})" if x.ndim == 0 else f"array of shape {x.shape})")
        got = student.prob_to_logodds(p)
        _check_values(got, want, x, call, rtol=1e-9)
        _float64(got, x, call)


@P2L
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("0, 1 and anything outside (0, 1) have no finite log-odds: raise ValueError naming p.")
def test_prob_to_logodds_bad_input(student: Any) -> None:
    """Probabilities that are not strictly between 0 and 1 raise ValueError naming p."""
    cases: list[Refusal] = [
        (f"p = {v!r}", (v,), "p") for v in (0.0, 1.0, -0.1, 1.5, math.nan, math.inf)
    ]
    cases.append(("an array holding a 0", (np.array([0.2, 0.0, 0.7]),), "p"))
    assert_refuses(student.prob_to_logodds, "prob_to_logodds", cases)


# ----------------------------------------------------------------------------- logodds_to_prob
def _expit(values: np.ndarray) -> np.ndarray:
    """1 / (1 + exp(-l)) element by element in exact-enough Python floats (|l| <= 700)."""
    return np.vectorize(lambda v: 1.0 / (1.0 + math.exp(-v)))(values).astype(np.float64)


@L2P
@pytest.mark.points(1)
@MISTAKE("the log-odds formula inverted the wrong way")
@HINT("p = 1 / (1 + exp(-l)) undoes l = log(p / (1 - p)).")
def test_logodds_to_prob_values(student: Any) -> None:
    """1 / (1 + exp(-l)) for moderate log-odds: a float for a float, arrays of float64."""
    rng = np.random.default_rng(544_502)
    inputs: list[Any] = [0.0, 2.1972245773362196, -0.4054651081081644, float(rng.uniform(-9, 9))]
    inputs += [rng.uniform(-20.0, 20.0, 11), rng.uniform(-5.0, 5.0, (2, 3, 4))]
    for lo in inputs:
        x = np.asarray(lo, dtype=np.float64)
        call = "logodds_to_prob(" + (f"{lo!r})" if x.ndim == 0 else f"array of shape {x.shape})")
        got = student.logodds_to_prob(lo)
        _check_values(got, _expit(x), x, call, rtol=1e-12)
        _float64(got, x, call)


@L2P
@pytest.mark.points(1)
@MISTAKE("exp(l) overflows: e / (1 + e) gives nan for large log-odds")
@HINT("Compute from exp(-|l|), which is at most 1, choosing the formula by the sign of l.")
def test_logodds_to_prob_stable(student: Any) -> None:
    """Huge log-odds (and +-inf) give 0 and 1, never nan."""
    extremes = np.array([-1000.0, 1000.0, -745.5, 745.5, -709.0, 710.0, -1e300, 1e300])
    cases = [extremes, np.array([-np.inf, 0.0, np.inf]), -800.0, 800.0]
    for lo in cases:
        x = np.asarray(lo, dtype=np.float64)
        with np.errstate(all="ignore"):
            want = np.where(x >= 0, 1.0 / (1.0 + np.exp(-np.abs(x))), 0.0)
        want = np.where(np.abs(x) < 700, _expit(np.clip(x, -700, 700)), want)
        call = "logodds_to_prob(" + (f"{lo!r})" if x.ndim == 0 else f"{x.tolist()})")
        got = student.logodds_to_prob(lo)
        got_a = as_array(got, call)
        if np.any(np.isnan(got_a)):
            i = int(np.flatnonzero(np.isnan(got_a.reshape(-1)))[0])
            pytest.fail(
                f"{call} gives nan for {float(x.reshape(-1)[i])!r}: exp overflowed to inf "
                "(inf / inf); compute from exp(-|l|), which is at most 1"
            )
        _check_values(got, want, x, call, rtol=1e-12)


# ----------------------------------------------------------------------------- inverse_sensor_model
def _random_ray(rng: np.random.Generator, n: int) -> np.ndarray:
    """A Bresenham ray (n, 2) of ``n`` cells from a random cell, in a random direction."""
    x0, y0 = (int(v) for v in rng.integers(-50, 50, 2))
    angle = rng.uniform(-math.pi, math.pi)
    m = n - 1
    if abs(math.cos(angle)) >= abs(math.sin(angle)):
        x1, y1 = x0 + int(math.copysign(m, math.cos(angle))), y0 + round(m * math.tan(angle))
    else:
        x1, y1 = x0 + round(m / math.tan(angle)), y0 + int(math.copysign(m, math.sin(angle)))
    ray = notebook01.bresenham(x0, y0, x1, y1)
    return ray[:n]


def _random_rays(rng: np.random.Generator, count: int) -> Iterator[tuple[int, Any, float, float]]:
    """``(k, cells, l_occ, l_free)`` for rays of 1 (the first) to 39 cells."""
    for k in range(count):
        n = 1 if k == 0 else int(rng.integers(2, 40))
        cells = _random_ray(rng, n)
        yield k, cells, float(rng.uniform(0.2, 3.0)), float(-rng.uniform(0.05, 2.0))


def _check_increments(
    student: Any, cells: Any, hit: Any, l_occ: float, l_free: float, dtype: bool = False
) -> None:
    """The student's increments for one ray are the contract's, or fail on the first cell."""
    n = len(cells)
    want = np.full(n, l_free)
    if hit and n:
        want[-1] = l_occ
    kind = f"{type(hit).__module__}.{type(hit).__name__}" if not isinstance(hit, bool) else "bool"
    ray = f"a ray of {n} cell{'s' * (n != 1)}"
    call = f"inverse_sensor_model({ray}, hit={hit!r} ({kind}), {l_occ:.4g}, {l_free:.4g})"
    value = student.inverse_sensor_model(cells, hit, l_occ, l_free)
    got = as_array(value, call)
    if got.shape != (n,):
        pytest.fail(f"{call} returned shape {got.shape}, expected ({n},): one value per cell")
    if dtype and not (isinstance(value, np.ndarray) and value.dtype == np.float64):
        pytest.fail(f"{call} returned {type(value).__name__}, expected a numpy array of float64")
    bad = np.flatnonzero(~(np.abs(got - want) <= 1e-12))
    if bad.size:
        i = int(bad[0])
        which = "the last cell" if i == n - 1 else f"cell {i} of {n}"
        pytest.fail(f"{call}: {which} gets {float(got[i])!r}, expected {float(want[i])!r}")


@ISM
@pytest.mark.points(1)
@MISTAKE("the hit cell updated as free (or as free and occupied)")
@HINT("With a hit, the last cell gets l_occ instead of l_free; test `if hit:`, not `is True`.")
def test_ism_hit(student: Any) -> None:
    """A hit: l_free for every cell but the last, l_occ for the last (also for numpy's bool)."""
    for k, cells, l_occ, l_free in _random_rays(np.random.default_rng(544_601), 16):
        hit = True if k % 2 else np.bool_(True)
        _check_increments(student, cells if k % 3 else cells.tolist(), hit, l_occ, l_free)


@ISM
@pytest.mark.points(1)
@MISTAKE("the last cell dropped when there is no hit")
@HINT("Without a hit every cell, the last one too, is free; an empty ray gives an empty array.")
def test_ism_no_hit_and_empty(student: Any) -> None:
    """No hit: l_free for every cell, the last included; float64 arrays, shape (0,) when empty."""
    for k, cells, l_occ, l_free in _random_rays(np.random.default_rng(544_602), 12):
        hit = False if k % 2 else np.bool_(False)
        _check_increments(student, cells, hit, l_occ, l_free, dtype=True)
    for hit in (True, False):
        _check_increments(student, np.empty((0, 2), dtype=np.int64), hit, 2.2, -0.4, dtype=True)


# ----------------------------------------------------------------------------- scan cases
class Case:
    """One call of integrate_scan: its arguments and a short description."""

    def __init__(
        self,
        logodds: np.ndarray,
        grid: GridSpec,
        pose: np.ndarray,
        ranges: np.ndarray,
        geometry: ScanGeometry,
        params: MappingParams,
        label: str = "",
    ) -> None:
        self.logodds, self.grid, self.pose, self.ranges = logodds, grid, pose, ranges
        self.geometry, self.params, self.label = geometry, params, label

    def args(self) -> tuple[Any, ...]:
        """Fresh copies of the arguments."""
        return (
            self.logodds.copy(),
            self.grid,
            self.pose.copy(),
            self.ranges.copy(),
            self.geometry,
            self.params,
        )

    def describe(self) -> str:
        g = self.grid
        text = (
            f"integrate_scan: a {self.geometry.n_beams}-beam scan from pose "
            f"{show(self.pose, '.4g')} "
            f"into a {g.width}x{g.height} grid at {g.resolution:.4g} m"
        )
        return text + (f" ({self.label})" if self.label else "")


def _params(rng: np.random.Generator, clamp: tuple[float, float] | None = None) -> MappingParams:
    """Increments small enough that a scan stays far from any clamp, unless ``clamp`` is given."""
    prior = float(rng.choice([0.5, 0.5, 0.45, 0.55]))
    if clamp is not None:
        return MappingParams(p_occ=0.9, p_free=0.4, p_prior=0.5, l_min=clamp[0], l_max=clamp[1])
    return MappingParams(
        p_occ=float(rng.uniform(0.62, 0.75)),
        p_free=float(rng.uniform(0.44, 0.475)),
        p_prior=prior,
        l_min=-float(rng.uniform(5.5, 8.0)),
        l_max=float(rng.uniform(5.5, 8.0)),
    )


def _wide(params: MappingParams) -> MappingParams:
    """The same inverse sensor model and usable range, with a clamp that never binds."""
    return dataclasses.replace(params, l_min=-1e6, l_max=1e6)


def _grid(rng: np.random.Generator) -> GridSpec:
    res = float(rng.choice([0.05, 0.1, 0.2, 0.25, 15.0 / 101]))
    width, height = int(rng.integers(40, 90)), int(rng.integers(40, 90))
    if width == height:
        width += 3
    return GridSpec(res, width, height, float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)))


def _geometry(rng: np.random.Generator, n_beams: int, range_max: float) -> ScanGeometry:
    fov = rng.uniform(0.8, 2.0 * math.pi)
    sign = float(rng.choice([-1.0, 1.0]))
    return ScanGeometry(
        angle_min=float(rng.uniform(-math.pi, math.pi)),
        angle_increment=sign * fov / n_beams,
        n_beams=n_beams,
        range_min=float(rng.uniform(0.02, 0.15) * range_max),
        range_max=float(range_max),
    )


def _valid(rng: np.random.Generator, geometry: ScanGeometry, n: int) -> np.ndarray:
    lo, hi = geometry.range_min, geometry.range_max
    return lo + (hi - lo) * rng.uniform(0.01, 0.99, n)


def _ends_stable(case: Case) -> bool:
    """Whether no traced end point lies within 1e-6 cells of a border.

    Then any correct way of computing it (other rounding of the angle or of the division) finds
    the same cell.
    """
    g, geo, r = case.grid, case.geometry, case.ranges
    with np.errstate(invalid="ignore"):
        traced = r >= geo.range_min
    dist = np.minimum(np.minimum(r[traced], geo.range_max), case.params.usable_range)
    angle = case.pose[2] + geo.angles()[traced]
    ends = case.pose[:2] + dist[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    rel = (ends - [g.origin_x, g.origin_y]) / g.resolution
    frac = rel - np.floor(rel)
    return bool(np.all((frac > 1e-6) & (frac < 1 - 1e-6)))


def _keep(case: Case, ref: Any) -> bool:
    """A case of the tests that are not about clamping: far from any clamp, stable ends."""
    wide = ref.integrate_scan(
        case.logodds, case.grid, case.pose, case.ranges, case.geometry, _wide(case.params)
    )
    return bool(np.abs(wide).max() <= UNCLAMPED) and _ends_stable(case)


def _interior_case(rng: np.random.Generator, ref: Any, readings: str) -> Case:
    """A scan from inside a grid whose every beam stays inside it, far from any clamp."""
    while True:
        grid = _grid(rng)
        res = grid.resolution
        rmax = 0.3 * min(grid.width, grid.height) * res
        n = int(rng.integers(12, 25))
        geometry = _geometry(rng, n, rmax)
        margin = rmax + 2 * res
        pose = np.array(
            [
                rng.uniform(grid.origin_x + margin, grid.origin_x + grid.width * res - margin),
                rng.uniform(grid.origin_y + margin, grid.origin_y + grid.height * res - margin),
                rng.uniform(-math.pi, math.pi),
            ]
        )
        ranges = _valid(rng, geometry, n)
        idx = rng.permutation(n)
        if readings == "invalid":  # nan, -inf, below range_min (0 and negative too), range_min
            bad = idx[: n // 2]
            kinds = np.arange(bad.size) % 5
            ranges[bad[kinds == 0]] = np.nan
            ranges[bad[kinds == 1]] = -np.inf
            ranges[bad[kinds == 2]] = geometry.range_min * rng.uniform(
                0.0, 0.98, (kinds == 2).sum()
            )
            ranges[bad[kinds == 3]] = -rng.uniform(0.0, 1.0, (kinds == 3).sum())
            ranges[bad[kinds == 4]] = geometry.range_min  # valid: the interval is closed
        elif readings == "no_return":  # +inf, finite above range_max, and exactly range_max
            bad = idx[: n // 2]
            kinds = np.arange(bad.size) % 3
            ranges[bad[kinds == 0]] = np.inf
            ranges[bad[kinds == 1]] = geometry.range_max * rng.uniform(
                1.01, 30.0, (kinds == 1).sum()
            )
            ranges[bad[kinds == 2]] = geometry.range_max  # valid: a hit at range_max
        params = _params(rng)
        if readings.startswith("usable"):  # "usable_range", "usable_beyond_range_max"
            params = _usable(rng, params, geometry, beyond=readings != "usable_range")
            ranges = _usable_readings(rng, ranges, geometry, params.usable_range)
        logodds = params.l_prior + rng.uniform(-0.5, 0.5, grid.shape)
        case = Case(logodds, grid, pose, ranges, geometry, params)
        if _keep(case, ref):
            return case


def _usable(
    rng: np.random.Generator, params: MappingParams, geometry: ScanGeometry, beyond: bool
) -> MappingParams:
    """``params`` with a usable range inside [range_min, range_max], or ``beyond`` range_max."""
    lo, hi = geometry.range_min, geometry.range_max
    if beyond:  # no-returns still stop at range_max: the beams past it stay inside the grid
        usable = hi * float(rng.uniform(1.2, 2.0))
    else:
        usable = lo + (hi - lo) * float(rng.uniform(0.3, 0.75))
    return dataclasses.replace(params, usable_range=usable)


def _usable_readings(
    rng: np.random.Generator, ranges: np.ndarray, geometry: ScanGeometry, usable: float
) -> np.ndarray:
    """Valid readings below and beyond the usable range, exactly at it, and no-returns."""
    n = ranges.size
    lo, hi = geometry.range_min, geometry.range_max
    out = lo + (min(usable, hi) - lo) * rng.uniform(0.01, 0.99, n)  # below it: hits
    idx = rng.permutation(n)
    kinds = np.arange(n) % 6
    if usable < hi:
        beyond = idx[(kinds == 0) | (kinds == 1)]
        out[beyond] = usable + (hi - usable) * rng.uniform(0.02, 1.0, beyond.size)
        out[idx[kinds == 2]] = usable  # exactly at it: a hit
    out[idx[kinds == 3]] = np.inf
    out[idx[kinds == 4]] = hi * rng.uniform(1.01, 30.0, (kinds == 4).sum())
    return out


def _check_map(student: Any, given: Any, case: Case) -> None:
    """The student's map equals the reference's within TOL, or fail on the first wrong cell.

    The expected map is integrate_scan written as calls of its helpers (``given``: the
    reference's, then the student's own world_to_cell, bresenham and inverse_sensor_model,
    error carried forward).
    """
    want = cf.integrate_scan(given, *case.args())
    what = case.describe()
    with _blame_carry_over(student, "integrate_scan"):
        got = as_array(student.integrate_scan(*case.args()), what)
        _compare_maps(got, want, what, case.params)


def _compare_maps(got: np.ndarray, want: np.ndarray, what: str, params: MappingParams) -> None:
    if got.shape != want.shape:
        pytest.fail(f"{what}: returned shape {got.shape}, expected {want.shape} (height, width)")
    wrong = ~(np.abs(got - want) <= TOL)
    if not np.any(wrong):
        return
    iy, ix = (int(v) for v in np.argwhere(wrong)[0])
    hint = ""
    if np.allclose(got, want[::-1]) or np.allclose(got, np.roll(want[::-1], 1, axis=0)):
        hint = "; the map is upside down: row iy = 0 is the bottom row, at origin_y"
    elif np.nanmax(got) > params.l_max + TOL or np.nanmin(got) < params.l_min - TOL:
        hint = "; some values lie outside [params.l_min, params.l_max]"
    pytest.fail(
        f"{what}: cell [ix={ix}, iy={iy}] is {got[iy, ix]:.6g}, expected {want[iy, ix]:.6g} "
        f"({int(wrong.sum())} cells differ){hint}"
    )


# ----------------------------------------------------------------------------- integrate_scan
@SCAN
@pytest.mark.points(1)
@MISTAKE("beam cells not cleared between beams, or the map indexed [ix, iy] / upside down")
@HINT("Trace each beam on its own; the map is indexed [iy, ix] with row 0 at the bottom.")
def test_scan_valid_readings(student: Any, ref: Any, given: Any) -> None:
    """Each valid beam frees the cells it crosses and marks its end cell occupied, on the map."""
    # non-square grids, any origin, either sweep direction
    rng = np.random.default_rng(544_701)
    for _ in range(8):
        _check_map(student, given, _interior_case(rng, ref, "valid"))


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("readings below range_min used")
@HINT("nan, -inf and readings below range_min carry no information: skip them.")
def test_scan_invalid_readings(student: Any, ref: Any, given: Any) -> None:
    """Nan, -inf and readings below range_min change nothing; range_min itself is valid."""
    rng = np.random.default_rng(544_702)
    for _ in range(6):
        _check_map(student, given, _interior_case(rng, ref, "invalid"))
    case = _interior_case(rng, ref, "valid")
    case.ranges = np.array([np.nan, -np.inf, 0.0, -1.0, case.geometry.range_min / 2] * 9)[
        : case.geometry.n_beams
    ]
    case.label = "no valid reading: the map must not change"
    _check_map(student, given, case)


@SCAN
@pytest.mark.points(1)
@MISTAKE("a no-return reading (inf, beyond range_max) marked as a hit, or skipped")
@HINT("A no-return beam saw free space up to range_max: free cells, no occupied cell.")
def test_scan_no_return(student: Any, ref: Any, given: Any) -> None:
    """No-return readings free the cells up to range_max with no hit; range_max itself is a hit."""
    rng = np.random.default_rng(544_703)
    for _ in range(6):
        _check_map(student, given, _interior_case(rng, ref, "no_return"))


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("params.usable_range ignored")
@HINT("A reading beyond the usable range only frees cells up to it; one exactly at it is a hit.")
def test_scan_usable_range(student: Any, ref: Any, given: Any) -> None:
    """Beyond params.usable_range a beam frees cells up to it and marks nothing occupied."""
    rng = np.random.default_rng(544_707)
    for k in range(8):
        readings = "usable_beyond_range_max" if k % 4 == 3 else "usable_range"
        case = _interior_case(rng, ref, readings)
        case.label = f"params.usable_range {case.params.usable_range:.4g} m"
        _check_map(student, given, case)


def _border_cases(rng: np.random.Generator, ref: Any) -> Iterator[Case]:
    """A small grid, beams longer than it, robots near, on and outside its borders."""
    grid = GridSpec(
        0.25, 12, 9, -1.5, -1.0
    )  # exact binary borders: x in [-1.5, 1.5], y in [-1, 1.25]
    left, right = grid.origin_x, grid.origin_x + grid.width * grid.resolution
    bottom, top = grid.origin_y, grid.origin_y + grid.height * grid.resolution
    poses = {
        "near the left border": (left + 0.1, 0.3, 0.4),
        "on the left border": (left, 0.1, -0.3),
        "on the bottom border": (0.2, bottom, 1.9),
        "on the lower-left corner": (left, bottom, 0.8),
        "on the right border, outside": (right, 0.6, 3.0),
        "on the top border, outside": (-0.4, top, -1.6),
        "outside, below left": (left - 0.8, bottom - 0.6, 0.6),
        "outside, beyond the right border": (right + 1.2, 0.2, math.pi - 0.2),
        "outside, facing away": (right + 0.5, 0.0, 0.0),
    }
    for label, pose in poses.items():
        while True:
            n = int(rng.integers(12, 20))
            geometry = ScanGeometry(
                angle_min=float(-rng.uniform(0.5, 1.2)),
                angle_increment=float(rng.uniform(2.0, 2.4) / n),
                n_beams=n,
                range_min=0.1,
                range_max=5.0,
            )
            ranges = 0.3 + 4.6 * rng.uniform(0.0, 1.0, n)
            params = _params(rng)
            logodds = params.l_prior + rng.uniform(-0.5, 0.5, grid.shape)
            case = Case(logodds, grid, np.array(pose), ranges, geometry, params, label)
            if _keep(case, ref):
                yield case
                break


@SCAN
@pytest.mark.points(1)
@MISTAKE("cells outside the map clamped onto its edge instead of dropped")
@HINT("Skip the cells of a beam that lie outside the grid; never move them onto its edge.")
def test_scan_leaving_grid(student: Any, ref: Any, given: Any) -> None:
    """Cells outside the grid are dropped, never moved onto an edge, also for a robot outside."""
    rng = np.random.default_rng(544_704)
    for case in _border_cases(rng, ref):
        _check_map(student, given, case)


def _clamp_cases(rng: np.random.Generator) -> Iterator[Case]:
    """Repeated hits on the same cells, and maps near the clamp that a scan hits and frees."""
    for l_min, l_max in [(-2.5, 3.0), (-4.0, 1.5), (-1.2, 6.5)]:
        grid = GridSpec(0.1, 40, 30, -2.0, -1.5)
        params = MappingParams(0.9, 0.4, 0.5, l_min, l_max)
        n = 40
        geometry = ScanGeometry(float(rng.uniform(-3, 3)), 0.0005, n, 0.05, 1.3)
        pose = np.array([0.03, 0.02, float(rng.uniform(-math.pi, math.pi))])
        case = Case(
            np.zeros(grid.shape), grid, pose, np.zeros(n), geometry, params, "repeated hits"
        )
        while True:
            case.ranges = np.full(n, 1.1) + rng.uniform(0.0, 1e-3, n)  # (nearly) one far cell
            if _ends_stable(case):
                break
        yield case
        near = np.where(rng.uniform(size=grid.shape) < 0.5, l_max - 0.05, l_min + 0.05)
        geometry = ScanGeometry(float(rng.uniform(-3, 3)), 2 * math.pi / 90, 90, 0.05, 1.3)
        case = Case(near, grid, pose, np.zeros(90), geometry, params, "a map near the clamp")
        while True:
            case.ranges = rng.uniform(0.1, 1.25, 90)
            if _ends_stable(case):
                break
        yield case
        inside = rng.uniform(l_min, l_max, grid.shape)
        yield Case(inside, grid, pose, case.ranges, geometry, params, "a random map")


@SCAN
@pytest.mark.points(1)
@MISTAKE("log-odds clamped at fixed bounds (+-50), or before the scan is added")
@HINT("Add the increments of every beam first, then clip to [params.l_min, params.l_max].")
def test_scan_clamp(student: Any, ref: Any, given: Any) -> None:
    """The map is clamped to [params.l_min, params.l_max] once, after the whole scan is added."""
    rng = np.random.default_rng(544_705)
    for case in _clamp_cases(rng):
        _check_map(student, given, case)


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("the input map modified in place")
@HINT("Work on a copy: out = np.array(logodds, dtype=float), and return it.")
def test_scan_new_array(student: Any, ref: Any) -> None:
    """A new float array of the grid's shape; the map, pose and ranges passed in are unchanged."""
    rng = np.random.default_rng(544_706)
    for readings in ("valid", "invalid", "no_return"):
        case = _interior_case(rng, ref, readings)
        with _blame_carry_over(student, "integrate_scan"):
            call = student.integrate_scan.call(*case.args())
        what = case.describe()
        for i, name, original in [
            (0, "logodds", case.logodds),
            (2, "pose", case.pose),
            (3, "ranges", case.ranges),
        ]:
            if not np.array_equal(call.args[i], original, equal_nan=True):
                pytest.fail(
                    f"{what}: integrate_scan changed the {name} passed to it; work on a copy "
                    "(np.array(logodds, dtype=float)) and return the new map"
                )
        got = as_array(call.result, what)
        assert got.shape == case.grid.shape, (
            f"{what}: returned shape {got.shape}, expected the grid's {case.grid.shape}"
        )
        assert np.issubdtype(np.asarray(call.result).dtype, np.floating), (
            f"{what}: returned dtype {np.asarray(call.result).dtype}, expected float64"
        )


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check the map's shape, the pose and the number of readings first; raise ValueError.")
def test_scan_bad_input(student: Any, ref: Any) -> None:
    """A map of the wrong shape, a bad pose or the wrong number of readings raise ValueError."""
    case = _interior_case(np.random.default_rng(544_708), ref, "valid")
    lo, grid, pose, ranges, geometry, params = case.args()
    nan_pose = np.array([pose[0], math.nan, pose[2]])
    cases: list[Refusal] = [
        ("a map of shape (width, height)", (lo.T.copy(), grid, pose, ranges, geometry, params), ""),
        ("a pose with nan", (lo, grid, nan_pose, ranges, geometry, params), ""),
        ("a pose of 2 numbers", (lo, grid, pose[:2].copy(), ranges, geometry, params), ""),
        ("one reading too many", (lo, grid, pose, np.append(ranges, 1.0), geometry, params), ""),
        ("one reading too few", (lo, grid, pose, ranges[:-1].copy(), geometry, params), ""),
    ]
    with _blame_carry_over(student, "integrate_scan"):
        assert_refuses(student.integrate_scan, "integrate_scan", cases)


# ----------------------------------------------------------------------------- build_map
def _run(
    rng: np.random.Generator,
    grid: GridSpec,
    geometry: ScanGeometry,
    n_scans: int,
    odom_drift: bool = False,
) -> RunLog:
    """A synthetic run: a random walk inside the grid, scans with a few invalid readings."""
    c = np.array(
        [
            grid.origin_x + grid.width * grid.resolution / 2,
            grid.origin_y + grid.height * grid.resolution / 2,
        ]
    )
    steps = rng.normal(0.0, 0.15, (n_scans, 2))
    xy = c + np.cumsum(steps, axis=0) - steps[0]
    theta = wrap(rng.uniform(-math.pi, math.pi) + np.cumsum(rng.normal(0, 0.3, n_scans)))
    pose = np.column_stack([xy, theta])
    ranges = _valid(rng, geometry, n_scans * geometry.n_beams).reshape(n_scans, -1)
    kinds = rng.uniform(size=ranges.shape)
    ranges[kinds < 0.08] = np.inf
    ranges[(kinds >= 0.08) & (kinds < 0.12)] = np.nan
    odom = pose.copy()
    if odom_drift:
        odom[:, :2] += np.cumsum(rng.normal(0.0, 0.05, (n_scans, 2)), axis=0) + 0.3
        odom[:, 2] = wrap(odom[:, 2] + 0.2)
    return RunLog(
        name="hidden",
        source="sim:hidden",
        scan_geometry=geometry,
        scan_t=0.1 * np.arange(n_scans),
        scan_ranges=ranges,
        scan_pose=pose,
        scan_odom_pose=odom,
    )


def _check_build(
    student: Any,
    given: Any,
    log: RunLog,
    grid: GridSpec,
    params: MappingParams,
    label: str,
    **kwargs: Any,
) -> None:
    want = cf.build_map(given, log, grid, params, **kwargs)  # error carried forward
    extra = "".join(f", {k}={v!r}" for k, v in kwargs.items())
    what = (
        f"build_map ({label}: {log.n_scans} scans of {log.scan_geometry.n_beams} beams into a "
        f"{grid.width}x{grid.height} grid{extra})"
    )
    with _blame_carry_over(student, "build_map"):
        got = as_array(student.build_map(log, grid, params, **kwargs), what)
        _compare_maps(got, want, what, params)


@BUILD
@pytest.mark.points(0.5)
@HINT("Start from the prior, then integrate_scan every scan at log.scan_pose, in order.")
def test_build_map_matches_ref(student: Any, ref: Any, given: Any) -> None:
    """Every scan of a run is integrated at its pose, in time order, from the prior."""
    rng = np.random.default_rng(544_801)
    for k in range(3):
        grid = GridSpec(0.1, 70 + 5 * k, 60, -3.0 + k, -2.0)
        geometry = _geometry(rng, int(rng.integers(20, 40)), 1.5)
        params = MappingParams(0.9, 0.4, 0.5, -float(rng.uniform(3, 6)), float(rng.uniform(3, 6)))
        _check_build(student, given, _run(rng, grid, geometry, 12), grid, params, "a random run")


@BUILD
@pytest.mark.points(1)
@MISTAKE("the map started at 0 instead of the prior's log-odds")
@HINT("Start with np.full(grid.shape, params.l_prior): 0 is the prior only when p_prior is 0.5.")
def test_build_map_prior(student: Any, ref: Any, given: Any) -> None:
    """Every cell starts at params.l_prior, so unobserved cells keep it (also for p != 0.5)."""
    rng = np.random.default_rng(544_802)
    for prior in (0.3, 0.65):
        grid = GridSpec(0.1, 60, 64, -3.0, -3.2)
        geometry = _geometry(rng, 24, 1.2)
        params = MappingParams(0.9, 0.25, prior, -6.0, 6.0)
        log = _run(rng, grid, geometry, 8)
        _check_build(student, given, log, grid, params, f"prior {prior}")


@BUILD
@pytest.mark.points(1)
@MISTAKE("beam_stride: beams skipped but the old angle increment kept")
@HINT("Beams 0, k, 2k, ... keep their own angles: the increment between them is k times larger.")
def test_build_map_beam_stride(student: Any, ref: Any, given: Any) -> None:
    """beam_stride k uses beams 0, k, 2k, ... of every scan, each at its own angle."""
    # the seed lab used 10 of 640 beams: a stride of 64
    rng = np.random.default_rng(544_803)
    grid = GridSpec(0.1, 80, 70, -4.0, -3.5)
    params = MappingParams()
    kinect = ScanGeometry(-math.radians(28.5), math.radians(57.0) / 639, 640, 0.45, 4.0)
    log = _run(rng, grid, kinect, 6)
    _check_build(student, given, log, grid, params, "Kinect scans", beam_stride=64)
    sick = ScanGeometry(-math.pi / 2, math.pi / 180, 181, 0.05, 2.5)
    log = _run(rng, grid, sick, 6)
    _check_build(student, given, log, grid, params, "181-beam scans", beam_stride=7)
    want = cf.build_map(given, log, grid, params, 3)
    what = "build_map (181-beam scans, beam_stride 3 given as the fourth positional argument)"
    with _blame_carry_over(student, "build_map"):
        _compare_maps(as_array(student.build_map(log, grid, params, 3), what), want, what, params)


@BUILD
@pytest.mark.points(1)
@MISTAKE("scans placed at the odometry pose instead of log.scan_pose")
@HINT("Integrate scan k at log.scan_pose[k], the pose the map is built from, in time order.")
def test_build_map_poses_and_order(student: Any, ref: Any, given: Any) -> None:
    """Scans are placed at their scan_pose (not the drifting odometry), in time order."""
    # the order matters once the clamp binds
    rng = np.random.default_rng(544_804)
    for k in range(2):
        grid = GridSpec(0.1, 64, 60, -3.2, -3.0)
        geometry = _geometry(rng, 30, 1.4)
        params = MappingParams(0.9, 0.4, 0.5, -1.5 - k, 1.0 + k)
        log = _run(rng, grid, geometry, 14, odom_drift=True)
        _check_build(student, given, log, grid, params, "odometry drifts, tight clamp")


@BUILD
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check beam_stride (a positive integer) and that the log has scans; raise ValueError.")
def test_build_map_bad_input(student: Any) -> None:
    """A beam_stride that is not a positive integer, or a log without scans, raise ValueError."""
    rng = np.random.default_rng(544_805)
    grid = GridSpec(0.1, 40, 30, -2.0, -1.5)
    log = _run(rng, grid, _geometry(rng, 12, 1.0), 3)
    empty = RunLog(name="no scans", source="sim:hidden")
    params = MappingParams()
    cases: list[Refusal] = [
        ("beam_stride 0", (log, grid, params, 0), ""),
        ("beam_stride -1", (log, grid, params, -1), ""),
        ("beam_stride 1.5", (log, grid, params, 1.5), ""),
        ("a log without scans", (empty, grid, params), ""),
    ]
    with _blame_carry_over(student, "build_map"):
        assert_refuses(student.build_map, "build_map", cases)
