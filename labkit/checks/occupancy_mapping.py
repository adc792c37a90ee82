"""Public checks of notebook 02 (occupancy mapping with log-odds).

``prob_to_logodds`` and ``logodds_to_prob`` are checked on known values and properties (symmetry,
inverse of each other, any shape, no overflow for huge log-odds). ``inverse_sensor_model`` is
checked on tiny beams. ``integrate_scan`` and ``build_map`` are checked on small hand-traced
scans stored in ``labkit/data/fixtures/occupancy_mapping.json``: each beam is listed with its kind
(hit, beyond the usable range, no return, invalid) and its Bresenham cells, so the expected map
is the start map plus one increment per listed cell inside the grid, clamped. The same lists
give what typical wrong answers produce (the hit cell freed, no-return beams giving a hit, a hit
beyond the usable range marked occupied, the seed lab's never-cleared Bresenham vectors, a
transposed or y-flipped map, clamping after each beam ...), so the feedback can name the
mistake. Nothing here uses the hidden solutions, and the hidden tests use other cases.

Examples
--------
>>> import numpy as np
>>> from labkit.checks import run_checks
>>> def prob_to_logodds(p):
...     p = np.asarray(p, dtype=float)
...     return np.log10(p / (1 - p))
>>> "natural logarithm" in str(run_checks(prob_to_logodds))
True
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch, public_check
from labkit.checks.grids_and_bresenham import _crash, _expect_value_error, _quiet_call
from labkit.checks.robot_world import FIXTURES_DIR, _returned_none, _Text, load_fixture
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

__all__ = ["FIXTURE", "Beam", "MapCase", "expected_map", "map_case"]

FIXTURE = FIXTURES_DIR / "occupancy_mapping.json"
"""The hand-computed cases of notebook 02's checks."""

ATOL = 1e-9
"""Absolute tolerance of log-odds and probability comparisons."""

Fn = Callable[..., Any]
FloatArray = NDArray[np.float64]


def _fixture() -> dict[str, Any]:
    return load_fixture(FIXTURE)


def _floats(values: list[Any]) -> FloatArray:
    return np.array([float(v) for v in values], dtype=np.float64)


def _strict(fn: Fn, *args: Any) -> Any:
    """Call ``fn`` with numpy's floating-point warnings turned into errors."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            return fn(*args)


# ---------------------------------------------------------------------------- prob_to_logodds
LOG10_HINT = (
    "use the natural logarithm, np.log, not np.log10: log-odds are log(p / (1 - p)) with base "
    "e (0.9 gives log 9 = 2.197, not 0.954)"
)
LOGODDS_RULE = "log-odds are log(p / (1 - p)): 0.5 -> 0, 0.9 -> log 9 = 2.197, 0.1 -> -2.197"


def _p2l_hint(p: FloatArray, got: FloatArray) -> str:
    with np.errstate(all="ignore"):
        if np.allclose(got, np.log10(p / (1 - p)), atol=1e-9):
            return LOG10_HINT
        if np.allclose(got, np.log((1 - p) / p), atol=1e-9):
            return "the ratio is upside down: log(p / (1 - p)), not log((1 - p) / p)"
        if np.allclose(got, np.log(p), atol=1e-9):
            return "log(p) alone is not the log-odds: divide by 1 - p first, log(p / (1 - p))"
        if np.allclose(got, p / (1 - p), atol=1e-9):
            return "p / (1 - p) are the odds: take their natural logarithm"
    return LOGODDS_RULE


def _array_result(got: Any, shown: Any, expected: FloatArray) -> FloatArray:
    _returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray):
        raise Mismatch(
            shown,
            expected,
            got,
            f"for an array input, return a numpy array (yours is a {type(got).__name__})",
        )
    if got.shape != expected.shape:
        raise Mismatch(
            shown,
            expected,
            got,
            f"return an array of the input's shape {expected.shape}, not {got.shape}",
        )
    return got.astype(np.float64)


def _scalar_result(got: Any, shown: Any, expected: float) -> float:
    _returned_none(got, shown, expected)
    if isinstance(got, float | np.floating) or (isinstance(got, np.ndarray) and got.ndim == 0):
        return float(got)
    raise Mismatch(
        shown, expected, got, f"for one number, return one float, not a {type(got).__name__}"
    )


@public_check(
    "prob_to_logodds", "known values: 0.5 -> 0, 0.9 -> log 9, 0.1 -> -log 9, 0.4 -> log(2/3)"
)
def check_p2l_known(fn: Fn) -> None:
    """Six probabilities, one call each (floats in, floats out)."""
    case = _fixture()["prob_to_logodds"]
    p, expected = _floats(case["p"]), _floats(case["expected"])
    got = np.array(
        [_scalar_result(fn(float(x)), float(x), float(e)) for x, e in zip(p, expected, strict=True)]
    )
    if not np.allclose(got, expected, rtol=0, atol=1e-12):
        raise Mismatch(p, expected, got, _p2l_hint(p, got))


@public_check(
    "prob_to_logodds",
    "199 probabilities: increasing, odd about 0.5 (l(1 - p) = -l(p)), and exp(l) = p / (1 - p)",
)
def check_p2l_properties(fn: Fn) -> None:
    """Properties on an array input (one call)."""
    p = np.linspace(0.005, 0.995, 199)
    shown = _Text("p = np.linspace(0.005, 0.995, 199)")
    got = _array_result(fn(p.copy()), shown, p)
    with np.errstate(all="ignore"):
        odds_ok = np.allclose(np.exp(got), p / (1 - p), rtol=1e-9, atol=0)
    if not odds_ok or not np.all(np.diff(got) > 0) or not np.allclose(got, -got[::-1], atol=1e-9):
        raise Mismatch(shown, _Text("log(p / (1 - p)) for each p"), got, _p2l_hint(p, got))


@public_check(
    "prob_to_logodds", "arrays of any shape and lists keep their shape; the input is not changed"
)
def check_p2l_shapes(fn: Fn) -> None:
    """A (2, 3) array and a list."""
    case = _fixture()["prob_to_logodds"]
    p, expected = _floats(case["p"]).reshape(2, 3), _floats(case["expected"]).reshape(2, 3)
    before = p.copy()
    try:
        got = _array_result(fn(p), p, expected)
        got_list = _array_result(fn(before[0].tolist()), before[0].tolist(), expected[0])
    except (TypeError, ValueError) as exc:
        raise Mismatch(
            before,
            expected,
            _crash(exc),
            "p may be a float, an array of any shape or a list: convert with "
            "np.asarray(p, dtype=float) and use numpy functions (np.log), not math.log",
        ) from None
    if not np.array_equal(p, before):
        raise Mismatch(
            before,
            _Text("p left as it was"),
            _Text(f"p became {p.tolist()}"),
            "do not change the caller's array in place: compute a new array",
        )
    for g, e in ((got, expected), (got_list, expected[0])):
        if not np.allclose(g, e, rtol=0, atol=1e-12):
            raise Mismatch(before, expected, got, _p2l_hint(before.ravel(), got.ravel()))


@public_check(
    "prob_to_logodds",
    "p = 0, 1, -0.1, 1.5 or nan raises ValueError naming p (the log-odds would be infinite or "
    "undefined)",
)
def check_p2l_bad_input(fn: Fn) -> None:
    """Probabilities outside (0, 1) are refused, as scalars and inside arrays."""
    for p in (0.0, 1.0, -0.1, 1.5, math.nan, np.array([0.2, 1.0, 0.5])):
        shown = p.tolist() if isinstance(p, np.ndarray) else p
        _expect_value_error(fn, (p,), shown, "p")


# ---------------------------------------------------------------------------- logodds_to_prob
STABLE_HINT = (
    "np.exp overflows for large |l| (exp(1000) is inf, with a RuntimeWarning, and inf / inf is "
    "nan): compute with e = np.exp(-np.abs(l)), which is at most 1, and use 1 / (1 + e) where "
    "l >= 0 and e / (1 + e) where l < 0 (np.where)"
)
PROB_RULE = "p = 1 / (1 + exp(-l)): 0 -> 0.5, log 9 -> 0.9, -log 9 -> 0.1"


def _l2p_hint(lo: FloatArray, got: FloatArray) -> str:
    if not np.all(np.isfinite(got)):
        return STABLE_HINT
    with np.errstate(all="ignore"):
        if np.allclose(got, 1 / (1 + 10.0 ** (-lo)), atol=1e-9):
            return "log-odds use the natural logarithm: p = 1 / (1 + exp(-l)), not 10 ** -l"
        if np.allclose(got, 1 / (1 + np.exp(lo)), atol=1e-9):
            return "the sign is flipped: p = 1 / (1 + exp(-l)), so positive log-odds give p > 0.5"
        if np.allclose(got, np.exp(lo), atol=1e-9):
            return "exp(l) are the odds p / (1 - p), not the probability: p = odds / (1 + odds)"
    return PROB_RULE


@public_check(
    "logodds_to_prob", "known values: 0 -> 0.5, log 9 -> 0.9, -log 9 -> 0.1, log 3 -> 0.75"
)
def check_l2p_known(fn: Fn) -> None:
    """One call per value, floats in and out."""
    lo = np.array([0.0, math.log(9), -math.log(9), math.log(3), math.log(2 / 3)])
    expected = np.array([0.5, 0.9, 0.1, 0.75, 0.4])
    got = np.array(
        [
            _scalar_result(fn(float(x)), float(x), float(e))
            for x, e in zip(lo, expected, strict=True)
        ]
    )
    if not np.allclose(got, expected, rtol=0, atol=1e-12):
        raise Mismatch(lo, expected, got, _l2p_hint(lo, got))


@public_check(
    "logodds_to_prob",
    "huge log-odds: -1000, -800, 710, 1000 give 0 and 1 with no overflow warning and no nan; "
    "-inf and inf give 0 and 1",
)
def check_l2p_stable(fn: Fn) -> None:
    """The numerically stable formula (no RuntimeWarning, every output in [0, 1])."""
    lo = np.array([-1000.0, -800.0, -40.0, 40.0, 710.0, 1000.0, 1e300, -1e300])
    expected = 1.0 / (1.0 + np.exp(-np.clip(lo, -700, 700)))
    try:
        got = _strict(fn, lo.copy())
    except (FloatingPointError, RuntimeWarning) as exc:
        raise Mismatch(lo, expected, _crash(exc), STABLE_HINT) from None
    got = _array_result(got, lo, expected)
    if not np.allclose(got, expected, rtol=0, atol=1e-12):
        raise Mismatch(lo, expected, got, _l2p_hint(lo, got))
    inf = np.array([-np.inf, np.inf])
    got = _array_result(_quiet_call(fn, inf.copy()), inf, np.array([0.0, 1.0]))
    if not np.array_equal(got, [0.0, 1.0]):
        raise Mismatch(inf, np.array([0.0, 1.0]), got, STABLE_HINT)


@public_check(
    "logodds_to_prob",
    "201 log-odds in [-30, 30]: p / (1 - p) = exp(l), p(-l) = 1 - p(l), values in [0, 1]",
)
def check_l2p_properties(fn: Fn) -> None:
    """The inverse of the log-odds and its symmetry, on an array input."""
    lo = np.linspace(-30.0, 30.0, 201)
    shown = _Text("l = np.linspace(-30, 30, 201)")
    want = 1.0 / (1.0 + np.exp(-lo))
    got = _array_result(_quiet_call(fn, lo.copy()), shown, want)
    ok = (
        np.all((got >= 0) & (got <= 1))
        and np.allclose(got, want, rtol=1e-9, atol=1e-15)
        and np.allclose(got + got[::-1], 1.0, rtol=0, atol=1e-12)
    )
    if not ok:
        raise Mismatch(shown, want, got, _l2p_hint(lo, got))


@public_check(
    "logodds_to_prob", "arrays of any shape and lists keep their shape; the input is not changed"
)
def check_l2p_shapes(fn: Fn) -> None:
    """A (2, 2) array and a list."""
    lo = np.array([[0.0, math.log(9)], [-math.log(9), math.log(3)]])
    expected = np.array([[0.5, 0.9], [0.1, 0.75]])
    before = lo.copy()
    try:
        got = _array_result(_quiet_call(fn, lo), before, expected)
        got_list = _array_result(_quiet_call(fn, before[1].tolist()), before[1], expected[1])
    except (TypeError, ValueError) as exc:
        raise Mismatch(
            before,
            expected,
            _crash(exc),
            "logodds may be a float, an array of any shape or a list: convert with "
            "np.asarray(logodds, dtype=float) and use numpy functions (np.exp), not math.exp",
        ) from None
    if not np.array_equal(lo, before):
        raise Mismatch(
            before,
            _Text("logodds left as it was"),
            _Text(f"it became {lo.tolist()}"),
            "do not change the caller's array in place: compute a new array",
        )
    for g, e in ((got, expected), (got_list, expected[1])):
        if not np.allclose(g, e, rtol=0, atol=1e-12):
            raise Mismatch(before, expected, got, _l2p_hint(before.ravel(), got.ravel()))


# ----------------------------------------------------------------------- inverse_sensor_model
ISM_RULE = (
    "every cell of the beam gets l_free, except the last one, which gets l_occ when hit is true "
    "(the beam ended on an obstacle there)"
)


def _ism(fn: Fn, cells: Any, hit: Any, l_occ: float, l_free: float, expected: FloatArray) -> None:
    shown = _Text(
        f"ray_cells={np.asarray(cells).tolist()}, hit={hit}, l_occ={l_occ}, l_free={l_free}"
    )
    got = fn(cells, hit, l_occ, l_free)
    got = _array_result(got, shown, expected)
    if np.allclose(got, expected, rtol=0, atol=ATOL):
        return
    n = expected.size
    hint = ISM_RULE
    if hit and n and np.allclose(got[-1], l_free) and np.allclose(got[:-1], expected[:-1]):
        hint = "the hit cell gets l_occ, not l_free: " + ISM_RULE
    elif hit and n and np.isclose(got[-1], l_free + l_occ):
        hint = "a beam counts each cell once: the hit cell gets l_occ only, not l_free + l_occ"
    elif not hit and n and np.isclose(got[-1], l_occ):
        hint = (
            "hit is False (a no-return reading: nothing was hit), so the last cell is free too: "
            "no l_occ anywhere"
        )
    elif hit and n > 1 and np.isclose(got[0], l_occ):
        hint = "the hit is the last cell (the end of the beam), not the first (the robot's cell)"
    elif np.allclose(got, np.where(expected == l_occ, 2.1972245773, -0.4054651081), atol=1e-6):
        hint = "use the l_occ and l_free arguments, not fixed numbers (the seed lab's 0.9 and 0.4)"
    raise Mismatch(shown, expected, got, hint)


@public_check(
    "inverse_sensor_model",
    "a hit: 3 cells give [l_free, l_free, l_occ] (here l_occ 1.25, l_free -0.75)",
)
def check_ism_hit(fn: Fn) -> None:
    """The hit is the last cell."""
    cells = np.array([[0, 0], [1, 0], [2, 1]])
    _ism(fn, cells, True, 1.25, -0.75, np.array([-0.75, -0.75, 1.25]))
    _ism(fn, cells, np.bool_(True), 2.0, -0.5, np.array([-0.5, -0.5, 2.0]))


@public_check("inverse_sensor_model", "no hit (a no-return beam): every cell gets l_free")
def check_ism_no_hit(fn: Fn) -> None:
    """A beam that hit nothing frees all its cells."""
    cells = np.array([[5, 5], [4, 5], [3, 6], [2, 6]])
    _ism(fn, cells, False, 1.25, -0.75, np.full(4, -0.75))


@public_check(
    "inverse_sensor_model",
    "a one-cell beam gives [l_occ] (hit) or [l_free]; an empty beam (0, 2) gives shape (0,)",
)
def check_ism_short(fn: Fn) -> None:
    """The robot's own cell as the whole beam, and no cells at all."""
    one = np.array([[3, -1]])
    _ism(fn, one, True, 1.25, -0.75, np.array([1.25]))
    _ism(fn, one, False, 1.25, -0.75, np.array([-0.75]))
    empty = np.empty((0, 2), dtype=np.int64)
    for hit in (True, False):
        try:
            _ism(fn, empty, hit, 1.25, -0.75, np.empty(0))
        except IndexError as exc:
            raise Mismatch(
                _Text(f"ray_cells of shape (0, 2), hit={hit}"),
                np.empty(0),
                _crash(exc),
                "an empty beam has no last cell: only mark the last cell when there is one "
                "(if hit and n > 0)",
            ) from None


@public_check(
    "inverse_sensor_model",
    "float64 array of shape (n,); ray_cells may be a list; the cells are not changed",
)
def check_ism_types(fn: Fn) -> None:
    """Type and shape of the increments."""
    cells = [[0, 0], [1, 1], [2, 1], [3, 2]]
    expected = np.array([-0.75, -0.75, -0.75, 1.25])
    _ism(fn, cells, True, 1.25, -0.75, expected)
    arr = np.array(cells)
    before = arr.copy()
    got = fn(arr, True, 1.25, -0.75)
    if not np.array_equal(arr, before):
        raise Mismatch(
            before,
            _Text("ray_cells left as they were"),
            _Text(f"they became {arr.tolist()}"),
            "do not change the caller's array: build a new array of increments",
        )
    if got.dtype != np.float64:
        raise Mismatch(
            before,
            expected,
            got,
            f"return float64 increments, not {got.dtype}: np.full(n, l_free, dtype=float)",
        )


# ----------------------------------------------------------------------------- integrate_scan
class Beam:
    """One traced beam of a fixture case: its kind and its cells ``(n, 2)`` ``[ix, iy]``.

    Kinds: ``hit`` (a valid reading up to the usable range, its last cell occupied),
    ``beyond_usable`` (a valid reading beyond ``params.usable_range``, traced to it, all free),
    ``no_return`` (traced to ``min(range_max, usable_range)``, all free), ``invalid``.
    """

    def __init__(self, raw: dict[str, Any]) -> None:
        self.kind: str = raw["kind"]
        self.cells = np.array(raw["cells"], dtype=np.int64).reshape(-1, 2)
        self.at_range_max: bool = bool(raw.get("at_range_max", False))
        self.at_usable_range: bool = bool(raw.get("at_usable_range", False))

    @property
    def hit(self) -> bool:
        return self.kind == "hit"


def _add_beams(
    out: FloatArray,
    beams: list[Beam],
    params: MappingParams,
    *,
    variant: str = "",
) -> FloatArray:
    """Add the increments of ``beams`` (one scan) to ``out`` in place, as ``variant`` would."""
    h, w = out.shape
    earlier: list[FloatArray] = []  # the seed's never-cleared vectors
    last_seen: dict[tuple[int, int], float] = {}
    for beam in beams:
        cells, hit = beam.cells, beam.hit
        if beam.kind == "invalid" or (variant == "no_return_ignored" and beam.kind == "no_return"):
            continue
        if variant == "beyond_usable_ignored" and beam.kind == "beyond_usable":
            continue
        if variant == "no_return_hit" and beam.kind == "no_return":
            hit = True
        if variant == "beyond_usable_hit" and beam.kind == "beyond_usable":
            hit = True
        if variant == "range_max_exclusive" and beam.at_range_max:
            hit = False
        if variant == "usable_range_exclusive" and beam.at_usable_range:
            hit = False
        if variant == "endpoint_excluded":
            cells = cells[:-1]
        if variant == "robot_cell_skipped":
            cells = cells[1:]
        inc = np.full(cells.shape[0], params.l_free)
        if hit and inc.size:
            inc[-1] = params.l_free if variant == "hit_free" else params.l_occ
            if variant == "hit_both":
                inc[-1] += params.l_free
        if variant == "seed_uncleared":
            earlier.append(cells)
            cells = np.concatenate(earlier)
            inc = np.full(cells.shape[0], params.l_free)
            if hit:
                inc[-1] = params.l_occ
        ix, iy = cells[:, 0], cells[:, 1]
        if variant == "wrap_around":
            if np.any(ix >= w) or np.any(iy >= h):
                raise IndexError("outside")
            ix, iy = ix % w, iy % h
        keep = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
        if variant == "duplicates_once":
            for x, y, v in zip(ix[keep], iy[keep], inc[keep], strict=True):
                last_seen[(int(x), int(y))] = float(v)
            continue
        np.add.at(out, (iy[keep], ix[keep]), inc[keep])
        if variant == "per_beam_clamp":
            np.clip(out, params.l_min, params.l_max, out=out)
    for (x, y), v in last_seen.items():
        out[y, x] += v
    return out


class MapCase:
    """One stored ``integrate_scan`` case, with fresh inputs on every construction."""

    def __init__(self, name: str, raw: dict[str, Any]) -> None:
        self.name, self.comment = name, raw["comment"]
        self.grid = GridSpec(**raw["grid"])
        self.pose = np.array(raw["pose"], dtype=np.float64)
        self.geometry = ScanGeometry(**raw["geometry"])
        self.ranges = _floats(raw["ranges"])
        self.params = MappingParams(**raw["params"])
        start = np.full(self.grid.shape, float(raw["start"]["fill"]))
        for ix, iy, v in raw["start"]["cells"]:
            start[iy, ix] = v
        self.start = start
        self.beams = [Beam(b) for b in raw["beams"]]
        self.mistakes: dict[str, list[list[float]]] = raw.get("likely_mistakes", {})

    def args(self) -> tuple[Any, ...]:
        """The arguments of ``integrate_scan``, copies the student may not harm."""
        return (
            self.start.copy(),
            self.grid,
            self.pose.copy(),
            self.ranges.copy(),
            self.geometry,
            self.params,
        )

    def shown(self) -> _Text:
        g, geo = self.grid, self.geometry
        ranges = ", ".join(f"{v:g}" for v in self.ranges)
        x, y, th = self.pose
        u = self.params.usable_range
        usable = f"; usable_range {u:g}" if math.isfinite(u) else ""
        return _Text(
            f"case {self.name!r} (labkit/data/fixtures/occupancy_mapping.json): grid {g.width} x "
            f"{g.height} cells of {g.resolution:g} m, origin ({g.origin_x:g}, {g.origin_y:g}); "
            f"pose ({x:g}, {y:g}, {th:.4g}); ranges [{ranges}]; beams from {geo.angle_min:.4g} "
            f"every {geo.angle_increment:.4g} rad, valid in [{geo.range_min:g}, "
            f"{geo.range_max:g}]; l_occ {self.params.l_occ:.4g}, l_free {self.params.l_free:.4g},"
            f" clamp [{self.params.l_min:g}, {self.params.l_max:g}]{usable}"
        )


def map_case(name: str) -> MapCase:
    """A stored ``integrate_scan`` case by name (``"one_beam"``, ``"two_beams"``, ...)."""
    cases = _fixture()["integrate_scan"]
    if name not in cases:
        raise KeyError(f"no integrate_scan case {name!r} in {FIXTURE} (known: {sorted(cases)})")
    return MapCase(name, cases[name])


def expected_map(case: MapCase, variant: str = "") -> FloatArray:
    """The map after ``case``'s scan (``variant``: what a typical wrong answer gives)."""
    out = case.start.copy()
    _add_beams(out, case.beams, case.params, variant=variant)
    if variant != "no_clamp":
        np.clip(out, case.params.l_min, case.params.l_max, out=out)
    return out


def _counts_map(case: MapCase, counts: list[list[float]]) -> FloatArray:
    out = case.start.copy()
    for ix, iy, n_free, n_occ in counts:
        out[int(iy), int(ix)] += n_free * case.params.l_free + n_occ * case.params.l_occ
    return np.clip(out, case.params.l_min, case.params.l_max)


SEED_UNCLEARED_HINT = (
    "the cells of earlier beams are updated again: trace each beam into a new, empty list. "
    "(The seed lab never cleared its Bresenham vectors, so every beam re-freed all earlier "
    "beams' cells, their hits included: the edges faded as more beams were used.)"
)
MAP_HINTS = {
    "transposed": (
        "the map is indexed [iy, ix] (row = y, column = x): logodds[iy, ix], not logodds[ix, iy]"
    ),
    "y_flipped": (
        "y is flipped: row 0 is the bottom row (origin at the lower-left corner), so a cell's "
        "row is iy itself, not height - 1 - iy. (The seed's index origin + x - y * width made "
        "the same flip.)"
    ),
    "hit_free": "the hit cell (the last cell of a valid reading's beam) gets l_occ, not l_free",
    "hit_both": (
        "a beam counts each of its cells once: its hit cell gets l_occ only, not l_free as well"
    ),
    "no_return_hit": (
        "a no-return reading (+inf, or above range_max) hit nothing: trace it to range_max (or "
        "to params.usable_range, if shorter) and mark all its cells free, none occupied"
    ),
    "no_return_ignored": (
        "a no-return reading (+inf, or above range_max) still says the beam's cells up to "
        "range_max are free: trace it to min(range_max, params.usable_range), l_free for all "
        "its cells"
    ),
    "usable_range_ignored": (
        "use params.usable_range: a beam is trusted only up to it. A valid reading beyond it "
        "frees the cells up to usable_range and marks nothing occupied; a no-return reading "
        "frees the cells up to min(range_max, usable_range)"
    ),
    "beyond_usable_at_its_range": (
        "a hit beyond the usable range was marked occupied: a valid reading r > "
        "params.usable_range is not trusted as a hit; trace it free up to usable_range, "
        "nothing occupied"
    ),
    "beyond_usable_hit": (
        "a hit beyond the usable range was marked occupied (at the usable range): a reading "
        "r > params.usable_range is traced free up to usable_range, its last cell included"
    ),
    "beyond_usable_traced_to_its_range": (
        "a reading beyond params.usable_range is trusted only up to it: trace it free up to "
        "usable_range, not up to the reading"
    ),
    "beyond_usable_ignored": (
        "a valid reading beyond params.usable_range is not invalid: it still says the cells up "
        "to usable_range are free (trace it to usable_range, l_free for all its cells)"
    ),
    "no_return_to_range_max": (
        "the no-return beam was traced to range_max, not to the usable range: a no-return "
        "reading is free up to min(range_max, params.usable_range)"
    ),
    "no_return_to_usable": (
        "a no-return reading is free up to min(range_max, params.usable_range): a usable range "
        "beyond range_max changes nothing (the laser saw nothing within range_max, and says "
        "nothing about what lies further)"
    ),
    "usable_range_exclusive": (
        "a reading exactly at params.usable_range is a hit (r <= usable_range), as a reading "
        "exactly at range_max is"
    ),
    "range_max_exclusive": (
        "a reading exactly at range_max is valid, a hit: [range_min, range_max] includes both "
        "ends (the seed's `ranges[i] < range_max` dropped it)"
    ),
    "endpoint_excluded": (
        "each beam runs from the robot's cell to the end cell inclusive: is the last cell "
        "missing from your bresenham?"
    ),
    "robot_cell_skipped": "the robot's own cell is the first cell of every beam and is free too",
    "seed_uncleared": SEED_UNCLEARED_HINT,
    "duplicates_once": (
        "cells traced by several beams must get every beam's increment: logodds[iy, ix] += inc "
        "with repeated cells adds only once per cell; use np.add.at(out, (iy, ix), inc) or a loop"
    ),
    "wrap_around": (
        "negative cell indices wrap around in numpy (a[-1] is the last row): drop the cells "
        "outside the grid (ix < 0, iy < 0, ix >= width, iy >= height) before indexing"
    ),
    "per_beam_clamp": (
        "clamp once, after adding the increments of the whole scan, not after each beam"
    ),
    "no_clamp": (
        "clamp the result to [params.l_min, params.l_max]: np.clip(out, params.l_min, "
        "params.l_max), after adding the whole scan"
    ),
    "default_params": (
        "use params.l_occ, params.l_free, params.l_min and params.l_max, not fixed numbers"
    ),
    "seed_positive_edge": (
        "cells outside the grid are dropped, never moved to an edge: the seed lab set any "
        "out-of-map end coordinate to the positive edge, even a negative one"
    ),
    "clamped_to_edge": (
        "cells outside the grid are dropped, not clamped to the nearest edge: a beam that leaves "
        "the map marks nothing at the border"
    ),
    "heading_ignored": (
        "the beams ignore the robot's heading: beam i points at world angle "
        "theta + angle_min + i * angle_increment"
    ),
    "origin_forgotten": (
        "cells are counted from the grid's origin: ix = floor((x - origin_x) / resolution) "
        "(use your world_to_cell with (grid.origin_x, grid.origin_y))"
    ),
    "robot_outside_skipped": (
        "a robot outside the map still sees into it: trace the beam and keep the cells that "
        "fall inside the grid"
    ),
}
DERIVED = (
    "hit_free",
    "hit_both",
    "no_return_hit",
    "no_return_ignored",
    "range_max_exclusive",
    "beyond_usable_hit",
    "beyond_usable_ignored",
    "usable_range_exclusive",
    "endpoint_excluded",
    "robot_cell_skipped",
    "seed_uncleared",
    "duplicates_once",
    "wrap_around",
    "per_beam_clamp",
    "no_clamp",
)
MAP_RULE = (
    "trace each beam with Bresenham from the robot's cell to its end cell: l_free for the cells "
    "before the end, l_occ for the hit cell (valid readings up to params.usable_range only); "
    "sum over the beams, drop cells outside the grid, then clamp"
)
OUTSIDE_HINT = (
    "cells outside the grid must be dropped (a beam may leave the map): keep only "
    "0 <= ix < width and 0 <= iy < height before indexing the array"
)


def _map_result(got: Any, case: MapCase, expected: FloatArray) -> FloatArray:
    shown = case.shown()
    _returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray):
        raise Mismatch(shown, expected, got, f"return a numpy array, not a {type(got).__name__}")
    if got.shape != expected.shape:
        raise Mismatch(
            shown,
            expected,
            got,
            f"return the whole map, shape (height, width) = {expected.shape}, not {got.shape}",
        )
    if not np.issubdtype(got.dtype, np.floating):
        raise Mismatch(shown, expected, got, f"return float64 log-odds, not {got.dtype}")
    return got.astype(np.float64)


def _map_hint(case: MapCase, got: FloatArray, expected: FloatArray) -> str:
    # the case's own stored mistakes first: a rotated robot's map can look transposed
    hints = [
        MAP_HINTS[name]
        for name, counts in case.mistakes.items()
        if np.allclose(got, _counts_map(case, counts), atol=ATOL)
    ]
    if hints:
        return hints[0]
    if expected.shape[0] == expected.shape[1] and np.allclose(got, expected.T, atol=ATOL):
        hints.append(MAP_HINTS["transposed"])
    if np.allclose(got, expected[::-1], atol=ATOL):
        hints.append(MAP_HINTS["y_flipped"])
    for name in DERIVED:
        try:
            alt = expected_map(case, name)
        except IndexError:
            continue
        if not np.allclose(alt, expected, atol=ATOL) and np.allclose(got, alt, atol=ATOL):
            hints.append(MAP_HINTS[name])
    default = MappingParams()
    if case.params != default:
        alt_case = MapCase.__new__(MapCase)
        alt_case.__dict__.update(case.__dict__, params=default)
        if np.allclose(got, expected_map(alt_case), atol=ATOL):
            hints.append(MAP_HINTS["default_params"])
    if len(hints) > 1:
        return "one of these: " + "; or ".join(hints)
    return hints[0] if hints else MAP_RULE


def _scan_check(fn: Fn, name: str) -> None:
    case = map_case(name)
    expected = expected_map(case)
    try:
        got = fn(*case.args())
    except IndexError as exc:
        raise Mismatch(case.shown(), expected, _crash(exc), OUTSIDE_HINT) from None
    except (ValueError, OverflowError) as exc:
        if np.any(~np.isfinite(case.ranges)):
            raise Mismatch(
                case.shown(),
                expected,
                _crash(exc),
                "nan and -inf readings carry no hit and change nothing: skip them; +inf means no "
                "return, traced to min(range_max, params.usable_range) (check the reading before "
                "computing its end point)",
            ) from None
        raise
    got = _map_result(got, case, expected)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        raise Mismatch(case.shown(), expected, got, _map_hint(case, got, expected))


@public_check(
    "integrate_scan", "one beam 3 cells ahead: the robot's cell and 2 more free, the hit occupied"
)
def check_scan_one_beam(fn: Fn) -> None:
    """The simplest scan: a transposed or y-flipped map shows here."""
    _scan_check(fn, "one_beam")


@public_check(
    "integrate_scan", "a turned robot (theta = pi/2), 0.5 m cells, origin (-1, -1): three beams"
)
def check_scan_turned(fn: Fn) -> None:
    """Heading, resolution and origin all matter."""
    _scan_check(fn, "turned_robot")


@public_check(
    "integrate_scan",
    "no-return readings (+inf, above range_max) free their cells up to range_max, no hit; nan, "
    "-inf and below range_min change nothing; range_max itself is a hit",
)
def check_scan_invalid(fn: Fn) -> None:
    """LaserScan semantics, one beam of each kind."""
    _scan_check(fn, "invalid_and_no_return")


@public_check(
    "integrate_scan",
    "params.usable_range (2 m, range_max 4 m): a hit beyond it is traced free up to it, nothing "
    "occupied; a no-return only up to it; a hit exactly at it is a hit; beyond range_max it "
    "changes nothing",
)
def check_scan_usable_range(fn: Fn) -> None:
    """GMapping's maxUrange: beams trusted only up to the usable range."""
    for name in ("usable_range", "usable_beyond_range_max"):
        _scan_check(fn, name)


@public_check(
    "integrate_scan",
    "two beams sharing cells: the increments add up, each beam traced on its own",
)
def check_scan_two_beams(fn: Fn) -> None:
    """Catches the seed's never-cleared vectors and fancy-index += with repeated cells."""
    _scan_check(fn, "two_beams")


@public_check(
    "integrate_scan",
    "beams leaving the map (left, bottom, right, top) and a robot outside it: cells outside "
    "the grid are dropped, never clamped to an edge",
)
def check_scan_outside(fn: Fn) -> None:
    """Negative indices, indices past the size, a robot left of the map."""
    for name in ("leaving_low", "leaving_high", "robot_outside"):
        _scan_check(fn, name)


@public_check(
    "integrate_scan",
    "clamping to [params.l_min, params.l_max] after the whole scan (here [-2, 2], p_occ 0.75, "
    "p_free 0.25)",
)
def check_scan_clamp(fn: Fn) -> None:
    """A start map near both bounds; a cell both hit and passed through."""
    _scan_check(fn, "clamp")


@public_check(
    "integrate_scan", "returns a new float64 (height, width) array; the input map is not modified"
)
def check_scan_new_array(fn: Fn) -> None:
    """The caller's map stays as it was."""
    case = map_case("clamp")
    args = case.args()
    got = fn(*args)
    if got is args[0] or not np.array_equal(args[0], case.start):
        raise Mismatch(
            case.shown(),
            _Text("a new map; the input map left as it was"),
            _Text("the input map was changed in place"),
            "work on a copy: out = np.array(logodds, dtype=float) (np.asarray does not copy), "
            "then add to out and return it",
        )
    _map_result(got, case, case.start)


@public_check(
    "integrate_scan",
    "bad input raises ValueError: ranges of the wrong length, a nan pose, a map of the wrong shape",
)
def check_scan_bad_input(fn: Fn) -> None:
    """The three errors of the docstring."""
    case = map_case("two_beams")
    start, grid, pose, ranges, geometry, params = case.args()
    bad = [
        ("ranges", "ranges with 3 readings for geometry.n_beams = 2", 3, np.append(ranges, 1.0)),
        ("pose", "pose (nan, 2.5, 0)", 2, np.array([np.nan, 2.5, 0.0])),
        ("logodds", f"a map of shape (3, 3) for grid.shape {grid.shape}", 0, np.zeros((3, 3))),
    ]
    for argument, what, index, value in bad:
        args = [start.copy(), grid, pose.copy(), ranges.copy(), geometry, params]
        args[index] = value
        try:
            got = _quiet_call(fn, *args)
        except ValueError:
            continue
        except Exception as exc:
            got = _crash(exc)
        raise Mismatch(
            _Text(what),
            _Text("ValueError"),
            got if isinstance(got, _Text) else _Text("no error"),
            f"check {argument} first and raise ValueError with a message that names it",
        )


# ---------------------------------------------------------------------------------- build_map
class LogCase:
    """One stored ``build_map`` case: a tiny RunLog and the beams of every scan."""

    def __init__(self, name: str, raw: dict[str, Any]) -> None:
        self.name, self.comment = name, raw["comment"]
        self.grid = GridSpec(**raw["grid"])
        self.geometry = ScanGeometry(**raw["geometry"])
        self.params = MappingParams(**raw["params"])
        self.scans = raw["scans"]
        self.mistakes: dict[str, list[list[dict[str, Any]]]] = raw.get("likely_mistakes", {})

    def log(self) -> RunLog:
        n = len(self.scans)
        return RunLog(
            name=f"check-{self.name}",
            source="labkit.checks",
            scan_geometry=self.geometry,
            scan_t=np.arange(n, dtype=np.float64) * 0.1,
            scan_ranges=[_floats(s["ranges"]) for s in self.scans],
            scan_pose=[s["pose"] for s in self.scans],
            scan_odom_pose=[s["odom_pose"] for s in self.scans],
        )

    def shown(self, stride: int | None = None) -> _Text:
        g = self.grid
        st = "" if stride is None else f", beam_stride={stride}"
        return _Text(
            f"case {self.name!r} (labkit/data/fixtures/occupancy_mapping.json): {len(self.scans)} "
            f"scan(s) of {self.geometry.n_beams} beam(s); grid {g.width} x {g.height} cells of "
            f"{g.resolution:g} m; p_prior {self.params.p_prior}, clamp [{self.params.l_min:g}, "
            f"{self.params.l_max:g}]{st}"
        )

    def expected(
        self,
        scans: list[list[dict[str, Any]]] | None = None,
        *,
        stride: int = 1,
        offset: int = 0,
        prior: bool = True,
        clamp: str = "scan",
    ) -> FloatArray:
        """The map after the stored beams (or ``scans``), as ``build_map`` (or a mistake) gives."""
        p = self.params
        out = np.full(self.grid.shape, p.l_prior if prior else 0.0)
        lists = scans if scans is not None else [s["beams"] for s in self.scans]
        for beams in lists:
            _add_beams(out, [Beam(b) for b in beams[offset::stride]], p)
            if clamp == "scan":
                np.clip(out, p.l_min, p.l_max, out=out)
        if clamp == "end":
            np.clip(out, p.l_min, p.l_max, out=out)
        return out


def log_case(name: str) -> LogCase:
    """A stored ``build_map`` case by name (``"one_scan"``, ``"sequence"``, ...)."""
    cases = _fixture()["build_map"]
    if name not in cases:
        raise KeyError(f"no build_map case {name!r} in {FIXTURE} (known: {sorted(cases)})")
    return LogCase(name, cases[name])


BUILD_RULE = (
    "start every cell at params.l_prior, then integrate_scan every scan in time order at "
    "log.scan_pose[k], with the beams 0, beam_stride, 2 * beam_stride, ..."
)
BUILD_HINTS = {
    "prior_ignored": "every cell starts at params.l_prior (the prior's log-odds), not at 0",
    "clamp_end": (
        "clamp after every scan (integrate_scan does), not once at the end: without it a cell "
        "hit many times can practically never be freed again (the seed's +-50)"
    ),
    "no_clamp": "clamp after every scan, to [params.l_min, params.l_max] (integrate_scan does)",
    "odom_pose": (
        "build the map at log.scan_pose (the true pose at each scan), not log.scan_odom_pose"
    ),
    "first_pose_only": "each scan is integrated at its own pose, log.scan_pose[k]",
    "last_scan_only": "evidence adds up over the scans: keep one map and update it scan by scan",
    "first_scan_only": "integrate every scan of the log, not only the first",
    "stride_ignored": "use only the beams 0, beam_stride, 2 * beam_stride, ... (ranges[::stride])",
    "stride_offset": (
        "the kept beams start at beam 0: ranges[::beam_stride], not ranges[beam_stride - 1::...]"
    ),
    "geometry_not_adjusted": (
        "with a stride, the kept beams are beam_stride * angle_increment apart: pass integrate_"
        "scan a ScanGeometry with angle_increment * beam_stride and n_beams = len(kept ranges)"
    ),
}


def _build(fn: Fn, case: LogCase, stride: int | None = None) -> FloatArray:
    log = case.log()
    expected = case.expected(stride=stride or 1)
    try:
        if stride is None:
            got = fn(log, case.grid, case.params)
        else:
            got = fn(log, case.grid, case.params, beam_stride=stride)
    except ValueError as exc:
        if stride and stride > 1:
            raise Mismatch(
                case.shown(stride), expected, _crash(exc), BUILD_HINTS["geometry_not_adjusted"]
            ) from None
        raise
    shown = case.shown(stride)
    _returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray) or got.shape != expected.shape:
        raise Mismatch(
            shown,
            expected,
            got,
            f"return the log-odds map, a numpy array of shape {expected.shape} (height, width)",
        )
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        raise Mismatch(shown, expected, got, _build_hint(case, got, stride or 1))
    return got


def _build_hint(case: LogCase, got: FloatArray, stride: int) -> str:
    scans = [s["beams"] for s in case.scans]
    variants = {
        "prior_ignored": case.expected(stride=stride, prior=False),
        "clamp_end": case.expected(stride=stride, clamp="end"),
        "no_clamp": case.expected(stride=stride, clamp="none"),
        "last_scan_only": case.expected(scans[-1:], stride=stride),
        "first_scan_only": case.expected(scans[:1], stride=stride),
    }
    if stride > 1:
        variants["stride_ignored"] = case.expected()
        variants["stride_offset"] = case.expected(stride=stride, offset=stride - 1)
    for name, beams in case.mistakes.items():
        key = name.rsplit("_", 1)[0] if name[-1].isdigit() else name
        if name[-1].isdigit() and int(name.rsplit("_", 1)[1]) != stride:
            continue
        variants[key] = case.expected(beams)
    expected = case.expected(stride=stride)
    hints = [
        BUILD_HINTS[name]
        for name, alt in variants.items()
        if not np.allclose(alt, expected, atol=ATOL) and np.allclose(got, alt, atol=ATOL)
    ]
    return hints[0] if hints else BUILD_RULE


@public_check(
    "build_map", "a one-scan log gives integrate_scan's map from the prior (float64 (h, w))"
)
def check_build_one_scan(fn: Fn) -> None:
    """The default beam_stride is 1."""
    got = _build(fn, log_case("one_scan"))
    if got.dtype != np.float64:
        raise Mismatch(
            log_case("one_scan").shown(), _Text("float64"), got.dtype, "return float64 log-odds"
        )


@public_check("build_map", "every cell starts at params.l_prior (here p_prior 0.3, not 0.5)")
def check_build_prior(fn: Fn) -> None:
    """Untouched cells keep the prior's log-odds."""
    _build(fn, log_case("prior"))


@public_check(
    "build_map",
    "five scans from two poses: evidence adds up in time order, at log.scan_pose, clamped "
    "after every scan",
)
def check_build_sequence(fn: Fn) -> None:
    """A cell hit three times against the clamp, then passed through twice."""
    _build(fn, log_case("sequence"))


@public_check("build_map", "beam_stride 2 keeps beams 0 and 2 of 4; beam_stride 3 beams 0 and 3")
def check_build_stride(fn: Fn) -> None:
    """The strided geometry: kept beams keep their directions."""
    case = log_case("stride")
    for stride in (1, 2, 3, 5):
        _build(fn, case, stride)


@public_check(
    "build_map",
    "bad input raises ValueError: beam_stride 0, -1 or 1.5, a log without scans",
)
def check_build_bad_input(fn: Fn) -> None:
    """The errors of the docstring."""
    case = log_case("one_scan")
    for stride in (0, -1, 1.5):
        shown = case.shown(stride)  # type: ignore[arg-type]
        _expect_value_error(
            lambda s=stride: fn(case.log(), case.grid, case.params, beam_stride=s),
            (),
            shown,
            "beam_stride",
        )
    empty = RunLog(name="no-scans", source="labkit.checks")
    try:
        got = _quiet_call(fn, empty, case.grid, case.params)
    except ValueError:
        return
    except Exception as exc:
        got = _crash(exc)
    raise Mismatch(
        _Text("a RunLog without scans (log.n_scans == 0, log.scan_geometry None)"),
        _Text("ValueError"),
        got if isinstance(got, _Text) else _Text("no error"),
        "a log without scans cannot make a map: check log.n_scans and raise ValueError",
    )
