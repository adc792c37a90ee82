"""Tests of the public checks of notebooks 01 and 02 (grids, Bresenham, occupancy mapping).

The reference solutions pass every check; each plausible wrong implementation, written here the
way a student would write it, fails and the report carries the hint that names its mistake
(asserted on a distinctive substring). The fixtures are re-derived independently: cells with
exact rational arithmetic (``fractions.Fraction``), Bresenham as the ideal line rounded half up
in exact arithmetic, traversals from exact segment/square intersections, beams traced from the
LaserScan semantics.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

import labkit.checks.grids_and_bresenham as gb
import labkit.checks.occupancy_mapping.cases as om
import solutions.grids_and_bresenham as ref01
import solutions.occupancy_mapping as ref02
from autograder.fixture_builders.occupancy_mapping import log_map
from labkit.checks import check, registered, run_checks
from labkit.checks.core import CheckReport, Mismatch
from labkit.checks.fixtures import load_fixture
from labkit.checks.occupancy_mapping.scans import compare_scan
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry

Fn = Callable[..., Any]
NB01 = ["world_to_cell", "cell_to_world", "bresenham", "grid_traversal"]
NB02 = ["prob_to_logodds", "logodds_to_prob", "inverse_sensor_model", "integrate_scan", "build_map"]


def report_of(fn: Fn, name: str) -> CheckReport:
    """Run the checks of exercise ``name`` on ``fn`` (renamed so that ``check`` finds them)."""
    fn.__name__ = name
    return run_checks(fn)


def assert_fails_with(fn: Fn, name: str, hint: str) -> None:
    report = report_of(fn, name)
    assert report.implemented
    assert not report.passed
    assert hint in str(report), str(report)


# ------------------------------------------------------------------------- references, stubs
@pytest.mark.parametrize("name", NB01 + NB02)
def test_reference_passes_every_check(name: str) -> None:
    fn = getattr(ref01, name, None) or getattr(ref02, name)
    report = run_checks(fn)
    assert report.passed, str(report)
    assert 4 <= len(report.results) == len(registered(name)) <= 9


@pytest.mark.parametrize("name", NB01 + NB02)
def test_a_stub_is_reported_as_not_implemented(name: str, capsys: pytest.CaptureFixture) -> None:
    def stub(*args: Any, **kwargs: Any) -> Any:
        raise NotImplementedError

    stub.__name__ = name
    check(stub)
    assert capsys.readouterr().out == (
        f"{name} is not implemented yet: fill in its cell, then check again.\n"
    )


def test_checks_are_fast() -> None:
    for name in NB01 + NB02:
        fn = getattr(ref01, name, None) or getattr(ref02, name)
        t0 = time.perf_counter()
        run_checks(fn)
        assert time.perf_counter() - t0 < 1.0, name


# ------------------------------------------------------------------ independent oracles (exact)
def q(x: float) -> Fraction:
    """The decimal a fixture value was written as, exactly."""
    return Fraction(repr(float(x)))


def exact_cell(p: list[float], origin: list[float], res: float) -> list[int]:
    return [math.floor((q(p[a]) - q(origin[a])) / q(res)) for a in (0, 1)]


def exact_line(x0: int, y0: int, x1: int, y1: int) -> list[list[int]]:
    """The ideal line sampled at each major step, rounded half up, exactly."""
    dx, dy = x1 - x0, y1 - y0
    m = max(abs(dx), abs(dy))
    if m == 0:
        return [[x0, y0]]
    return [
        [x0 + math.floor(Fraction(t * dx, m) + Fraction(1, 2)),
         y0 + math.floor(Fraction(t * dy, m) + Fraction(1, 2))]
        for t in range(m + 1)
    ]  # fmt: skip


def exact_traversal(p0: list[float], p1: list[float], origin: list[float], res: float) -> list:
    """Cells whose open interior the segment crosses, by entry parameter (no corner ties)."""
    a, b = [q(v) for v in p0], [q(v) for v in p1]
    o, r = [q(v) for v in origin], q(res)
    c0, c1 = exact_cell(p0, origin, res), exact_cell(p1, origin, res)
    found = []
    for ix in range(min(c0[0], c1[0]), max(c0[0], c1[0]) + 1):
        for iy in range(min(c0[1], c1[1]), max(c0[1], c1[1]) + 1):
            s0, s1 = Fraction(0), Fraction(1)
            ok = True
            for k, i in ((0, ix), (1, iy)):
                lo, hi, d = o[k] + i * r, o[k] + (i + 1) * r, b[k] - a[k]
                if d == 0:
                    ok &= lo <= a[k] < hi
                    continue
                t0, t1 = sorted(((lo - a[k]) / d, (hi - a[k]) / d))
                s0, s1 = max(s0, t0), min(s1, t1)
            if ok and (s0 < s1 or (s0 == s1 and [ix, iy] in (c0, c1))):
                found.append((s0, s1, [ix, iy]))
    return [c for *_, c in sorted(found, key=lambda e: (e[0], e[1]))]


def test_fixture_world_to_cell_and_cell_to_world_are_exact() -> None:
    data = load_fixture(gb.FIXTURE)
    for name, case in data["world_to_cell"].items():
        got = [exact_cell(p, case["origin"], case["resolution"]) for p in case["points"]]
        assert got == case["expected"], name
        assert case["comment"].strip()
    for case in data["cell_to_world"].values():
        o, r = case["origin"], q(case["resolution"])
        for c, e in zip(case["cells"], case["expected"], strict=True):
            assert [q(o[a]) + (c[a] + Fraction(1, 2)) * r for a in (0, 1)] == [q(v) for v in e]


def test_fixture_bresenham_lines_are_the_rounded_ideal_lines() -> None:
    for name, case in load_fixture(gb.FIXTURE)["bresenham"].items():
        for line, expected in zip(case["lines"], case["expected"], strict=True):
            assert exact_line(*line) == expected, (name, line)
    ties = gb.fixture_case("bresenham", "ties")
    for k in range(0, len(ties["lines"]), 2):
        assert ties["expected"][k] == ties["expected"][k + 1][::-1]


def test_fixture_traversals_are_the_cells_the_segment_crosses() -> None:
    for name, case in load_fixture(gb.FIXTURE)["grid_traversal"].items():
        for (p0, p1), expected in zip(case["segments"], case["expected"], strict=True):
            cells = exact_traversal(p0, p1, case["origin"], case["resolution"])
            if name == "corners":  # corner-only cells are the x-first rule's choice
                assert [c for c in expected if c in cells] == cells
            else:
                assert cells == expected, name


def oracle_beams(case: om.MapCase) -> list[dict[str, Any]]:
    """Trace a case's beams from the LaserScan semantics and the usable range with exact_line."""
    g, geo, (x, y, th) = case.grid, case.geometry, case.pose
    org = [g.origin_x, g.origin_y]
    c0 = exact_cell([x, y], org, g.resolution)
    usable = case.params.usable_range
    out = []
    for i, r in enumerate(case.ranges):
        a = th + geo.angle_min + i * geo.angle_increment
        if math.isfinite(r) and geo.range_min <= r <= geo.range_max:
            kind, d = ("hit", r) if r <= usable else ("beyond_usable", usable)
        elif r > geo.range_max:
            kind, d = "no_return", min(geo.range_max, usable)
        else:
            out.append({"kind": "invalid", "cells": []})
            continue
        end = [x + d * math.cos(a), y + d * math.sin(a)]
        c1 = [math.floor((end[k] - org[k]) / g.resolution) for k in (0, 1)]
        out.append({"kind": kind, "cells": exact_line(*c0, *c1)})
    return out


@pytest.mark.parametrize("name", sorted(om.fixture()["integrate_scan"]))
def test_fixture_scan_beams_are_traced_right(name: str) -> None:
    case = om.map_case(name)
    raw = om.fixture()["integrate_scan"][name]
    assert [{k: b[k] for k in ("kind", "cells")} for b in raw["beams"]] == oracle_beams(case)
    assert case.comment.strip()
    np.testing.assert_allclose(om.expected_map(case), ref02.integrate_scan(*case.args()))


def test_fixture_log_cases_match_the_reference() -> None:
    for name in om.fixture()["build_map"]:
        case = om.log_case(name)
        for stride in (1, 2, 3):  # the builder's model of the stored beams, every stride
            np.testing.assert_allclose(
                log_map(case, stride=stride),
                ref02.build_map(case.log(), case.grid, case.params, beam_stride=stride),
            )
        for stride in om.beam_strides(name):  # the stored maps the checks compare with
            np.testing.assert_allclose(
                case.expected(stride),
                ref02.build_map(case.log(), case.grid, case.params, beam_stride=stride),
            )


def test_fixture_logodds_values() -> None:
    case = om.fixture()["prob_to_logodds"]
    for p, e in zip(case["p"], case["expected"], strict=True):
        assert math.log(p / (1 - p)) == pytest.approx(e, abs=1e-15)


# ------------------------------------------------------------------------ wrong world_to_cell
def w2c(kind: str = "") -> Fn:
    def world_to_cell(points, origin, resolution):
        if kind != "no_checks":
            if not (np.isfinite(resolution) and resolution > 0):
                raise ValueError(f"resolution must be positive, found {resolution}")
            if np.shape(points)[-1] != 2:
                raise ValueError("points must have shape (..., 2)")
        p = np.asarray(points, dtype=float)
        o = np.asarray(origin, dtype=float)
        if kind == "in_place":
            p -= o
            q_ = p / resolution
        else:
            q_ = {
                "origin_forgotten": p / resolution,
                "origin_added": (p + o) / resolution,
                "times_resolution": (p - o) * resolution,
            }.get(kind, (p - o) / resolution)
        cells = {
            "rounded": np.round(q_),
            "ceil_minus_one": np.ceil(q_) - 1,
            "truncated": np.trunc(q_),
            "clipped": np.maximum(np.floor(q_), 0),
        }.get(kind, np.floor(q_))
        if kind == "swapped":
            cells = cells[..., ::-1]
        if kind == "flattened":
            cells = cells.reshape(-1, 2)
        return cells if kind == "floats" else cells.astype(np.int64)

    return world_to_cell


WRONG_W2C = [
    ("rounded", "use floor, not round"),
    ("truncated", "truncate towards zero"),
    ("clipped", "no clipping"),
    ("swapped", "x and y are swapped"),
    ("origin_forgotten", "subtract the origin first"),
    ("origin_added", "do not add it"),
    ("times_resolution", "do not multiply"),
    ("ceil_minus_one", "belongs to the cell above it"),
    ("floats", "not float64"),
    ("flattened", "keep the input's shape"),
    ("in_place", "do not change the caller's array in place"),
    ("no_checks", "ValueError naming 'resolution'"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_W2C, ids=[k for k, _ in WRONG_W2C])
def test_wrong_world_to_cell(kind: str, hint: str) -> None:
    assert_fails_with(w2c(kind), "world_to_cell", hint)


def test_correct_world_to_cell_variant_passes() -> None:
    assert report_of(w2c(), "world_to_cell").passed


# ------------------------------------------------------------------------ wrong cell_to_world
def c2w(kind: str = "") -> Fn:
    def cell_to_world(cells, origin, resolution):
        if kind != "no_checks":
            if not (np.isfinite(resolution) and resolution > 0):
                raise ValueError(f"resolution must be positive, found {resolution}")
            if np.shape(cells)[-1] != 2:
                raise ValueError("cells must have shape (..., 2)")
        o = np.asarray(origin, dtype=float)
        if kind == "integers":
            return (o + (np.asarray(cells) + 0.5) * resolution).astype(int)
        c = np.asarray(cells) if kind == "in_place" else np.asarray(cells, dtype=float)
        if kind == "in_place":
            if c.dtype.kind == "f":
                c += 0.5
                return o + c * resolution
            return o + (c + 0.5) * resolution
        return {
            "corner": o + c * resolution,
            "upper_corner": o + (c + 1) * resolution,
            "swapped": o + (c[..., ::-1] + 0.5) * resolution,
            "origin_forgotten": (c + 0.5) * resolution,
            "divided": o + (c + 0.5) / resolution,
        }.get(kind, o + (c + 0.5) * resolution)

    return cell_to_world


WRONG_C2W = [
    ("corner", "lower-left corner"),
    ("upper_corner", "upper-right corner"),
    ("swapped", "x first"),
    ("origin_forgotten", "add the origin"),
    ("divided", "do not divide"),
    ("integers", "return float coordinates"),
    ("in_place", "do not change the caller's array in place"),
    ("no_checks", "ValueError naming 'resolution'"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_C2W, ids=[k for k, _ in WRONG_C2W])
def test_wrong_cell_to_world(kind: str, hint: str) -> None:
    assert_fails_with(c2w(kind), "cell_to_world", hint)


def test_correct_cell_to_world_variant_passes() -> None:
    assert report_of(c2w(), "cell_to_world").passed


# ---------------------------------------------------------------------------- wrong bresenham
def _validate(*values: Any) -> list[int]:
    out = []
    for name, v in zip(("x0", "y0", "x1", "y1"), values, strict=True):
        if not (np.isfinite(v) and float(v).is_integer()):
            raise ValueError(f"{name} must be an integer, found {v!r}")
        out.append(int(v))
    return out


def bres_classic(x0, y0, x1, y1):
    """The textbook all-octant error-term loop (ties go towards the end of the line)."""
    x, y, x1, y1 = _validate(x0, y0, x1, y1)
    dx, sx = abs(x1 - x), 1 if x < x1 else -1
    dy, sy = -abs(y1 - y), 1 if y < y1 else -1
    err, cells = dx + dy, [(x, y)]
    while (x, y) != (x1, y1):
        twice = 2 * err
        if twice >= dy:  # a step along x
            err, x = err + dy, x + sx
        if twice <= dx:  # a step along y
            err, y = err + dx, y + sy
        cells.append((x, y))
    return np.array(cells, dtype=np.int64)


def bres_classic_fixed(x0, y0, x1, y1):
    """The classic loop with the tie rule of the contract: trace towards +inf in the minor axis."""
    x0, y0, x1, y1 = _validate(x0, y0, x1, y1)
    minor_up = (y1 >= y0) if abs(x1 - x0) >= abs(y1 - y0) else (x1 >= x0)
    if minor_up:
        return bres_classic(x0, y0, x1, y1)
    return bres_classic(x1, y1, x0, y0)[::-1].copy()


_KEPT: list[list[int]] = []


def make_bres(kind: str) -> Fn:
    def bresenham(x0, y0, x1, y1):
        if kind == "no_checks":
            x0, y0, x1, y1 = int(x0), int(y0), int(x1), int(y1)
        else:
            x0, y0, x1, y1 = _validate(x0, y0, x1, y1)
        if kind == "first_octant":  # x major and increasing only
            cells = [[x, round(y0 + (x - x0) * (y1 - y0) / (x1 - x0))] for x in range(x0, x1 + 1)]
            return np.array(cells, dtype=np.int64).reshape(-1, 2)
        m = max(abs(x1 - x0), abs(y1 - y0))
        t = np.arange(m + 1) if kind != "exclusive" else np.arange(m)
        frac = t / max(m, 1)
        if kind == "truncated":
            xs = np.floor(x0 + frac * (x1 - x0) + 1e-9)
            ys = np.floor(y0 + frac * (y1 - y0) + 1e-9)
        else:
            xs = np.floor(x0 + frac * (x1 - x0) + 0.5)
            ys = np.floor(y0 + frac * (y1 - y0) + 0.5)
        out = np.column_stack([xs, ys])
        if kind == "floats":
            return out
        if kind == "list":
            return out.astype(int).tolist()
        if kind == "columns":
            return out.T.astype(np.int64)
        if kind == "kept":
            _KEPT.extend(out.astype(int).tolist())
            return np.array(_KEPT, dtype=np.int64)
        return out.astype(np.int64)

    return bresenham


WRONG_BRES = [
    ("first_octant", "every octant"),
    ("exclusive", "both ends are included"),
    ("truncated", "not down"),
    ("floats", "return integer cell indices"),
    ("list", "not a list"),
    ("columns", "one row per cell"),
    ("kept", "never cleared between beams"),
    ("no_checks", "ValueError naming 'x1'"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_BRES, ids=[k for k, _ in WRONG_BRES])
def test_wrong_bresenham(kind: str, hint: str) -> None:
    _KEPT.clear()
    assert_fails_with(make_bres(kind), "bresenham", hint)


def test_classic_error_term_bresenham_fails_only_the_tie_check() -> None:
    report = report_of(bres_classic, "bresenham")
    failed = [r for r in report.results if not r.passed]
    assert [r.title for r in failed] == [
        t for t, _ in registered("bresenham") if t.startswith("ties round half up")
    ], str(report)
    assert "breaks a tie towards the end" in failed[0].detail


@pytest.mark.parametrize("fn", [make_bres(""), bres_classic_fixed], ids=["closed", "classic"])
def test_correct_bresenham_variants_pass(fn: Fn) -> None:
    assert report_of(fn, "bresenham").passed, str(report_of(fn, "bresenham"))


# ----------------------------------------------------------------------- wrong grid_traversal
def make_traversal(kind: str) -> Fn:
    def grid_traversal(start, end, origin, resolution):
        p0, p1 = np.asarray(start, float), np.asarray(end, float)
        o = np.asarray(origin, float)
        if kind != "no_checks":
            for name, point in (("start", p0), ("end", p1), ("origin", o)):
                if point.shape != (2,) or not np.isfinite(point).all():
                    raise ValueError(f"{name} must be a finite point (x, y), found {point}")
            if not (math.isfinite(resolution) and resolution > 0):
                raise ValueError(f"resolution must be a number > 0, found {resolution!r}")
        c0 = np.floor((p0 - o) / resolution).astype(int)
        c1 = np.floor((p1 - o) / resolution).astype(int)
        if kind == "bresenham":
            return ref01.bresenham(*c0, *c1)
        d, cell, out = p1 - p0, c0.copy(), [c0.copy()]
        step = np.sign(c1 - c0)
        while not np.array_equal(cell, c1):
            s = [np.inf, np.inf]
            for a in (0, 1):
                if step[a] != 0 and cell[a] != c1[a]:
                    border = o[a] + (cell[a] + (step[a] > 0)) * resolution
                    s[a] = (border - p0[a]) / d[a]
            if kind == "diagonal" and s[0] == s[1]:
                cell = cell + step
            else:
                first_y = s[1] <= s[0] if kind == "y_first" else s[1] < s[0]
                a = 1 if first_y else 0
                cell = cell.copy()
                cell[a] += step[a]
            out.append(cell.copy())
        return out if kind == "list" else np.array(out, dtype=np.int64)

    return grid_traversal


WRONG_TRAV = [
    ("bresenham", "those are Bresenham's cells"),
    ("y_first", "take the step in x first"),
    ("diagonal", "do not jump diagonally"),
    ("list", "return a numpy array"),
    ("no_checks", "bad input must not give an answer: check resolution"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_TRAV, ids=[k for k, _ in WRONG_TRAV])
def test_wrong_grid_traversal(kind: str, hint: str) -> None:
    assert_fails_with(make_traversal(kind), "grid_traversal", hint)


def test_correct_grid_traversal_loop_passes() -> None:
    report = report_of(make_traversal(""), "grid_traversal")
    assert report.passed, str(report)


def test_a_traversal_whose_errors_name_nothing_fails_the_bad_input_check() -> None:
    good = make_traversal("")

    def grid_traversal(start, end, origin, resolution):
        try:
            return good(start, end, origin, resolution)
        except ValueError:
            raise ValueError("invalid input") from None

    report = report_of(grid_traversal, "grid_traversal")
    (failed,) = [r for r in report.results if not r.passed]
    assert failed.title.startswith("bad input raises ValueError naming the argument")
    assert "the message should name 'resolution'" in failed.detail


# ------------------------------------------------------------------- wrong log-odds functions
def make_p2l(kind: str) -> Fn:
    def prob_to_logodds(p):
        if kind == "math":
            if not 0 < p < 1:
                raise ValueError(f"p must be in (0, 1), found {p}")
            return math.log(p / (1 - p))
        a = np.asarray(p, dtype=float)
        if kind != "no_checks" and not np.all((a > 0) & (a < 1)):
            raise ValueError(f"p must be strictly between 0 and 1, found {p}")
        with np.errstate(all="ignore"):
            out = {
                "log10": np.log10(a / (1 - a)),
                "inverted": np.log((1 - a) / a),
            }.get(kind, np.log(a / (1 - a)))
        return float(out) if out.ndim == 0 else out

    return prob_to_logodds


WRONG_P2L = [
    ("log10", "natural logarithm"),
    ("inverted", "upside down"),
    ("no_checks", "ValueError naming 'p'"),
    ("math", "not math.log"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_P2L, ids=[k for k, _ in WRONG_P2L])
def test_wrong_prob_to_logodds(kind: str, hint: str) -> None:
    assert_fails_with(make_p2l(kind), "prob_to_logodds", hint)


def make_l2p(kind: str) -> Fn:
    def logodds_to_prob(logodds):
        if kind == "math":
            return 1 / (1 + math.exp(-logodds))
        a = np.asarray(logodds, dtype=float)
        out = {
            "naive": lambda: 1 / (1 + np.exp(-a)),
            "odds_form": lambda: np.exp(a) / (1 + np.exp(a)),
            "base10": lambda: 1 / (1 + 10.0 ** (-np.clip(a, -300, 300))),
            "sign": lambda: 1 / (1 + np.exp(np.clip(a, -700, 700))),
            "": lambda: np.where(
                a >= 0, 1 / (1 + np.exp(-np.abs(a))), np.exp(-np.abs(a)) / (1 + np.exp(-np.abs(a)))
            ),
        }[kind]()
        return float(out) if out.ndim == 0 else out

    return logodds_to_prob


WRONG_L2P = [
    ("naive", "np.exp overflows for large |l|"),
    ("odds_form", "np.exp overflows for large |l|"),
    ("base10", "not 10 ** -l"),
    ("sign", "the sign is flipped"),
    ("math", "not math.exp"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_L2P, ids=[k for k, _ in WRONG_L2P])
def test_wrong_logodds_to_prob(kind: str, hint: str) -> None:
    assert_fails_with(make_l2p(kind), "logodds_to_prob", hint)


def test_correct_log_odds_variants_pass() -> None:
    assert report_of(make_p2l(""), "prob_to_logodds").passed
    assert report_of(make_l2p(""), "logodds_to_prob").passed


def test_naive_logistic_fails_only_the_stability_check() -> None:
    report = report_of(make_l2p("naive"), "logodds_to_prob")
    assert [r.passed for r in report.results].count(False) == 1, str(report)


# ------------------------------------------------------------------ wrong inverse_sensor_model
def make_ism(kind: str) -> Fn:
    def inverse_sensor_model(ray_cells, hit, l_occ, l_free):
        n = len(ray_cells)
        if kind == "seed_values":
            l_occ, l_free = math.log(9), math.log(0.4 / 0.6)
        out = np.full(n, float(l_free))
        if kind == "list":
            return out.tolist()
        if kind == "no_guard":
            out[-1] = l_occ if hit else l_free
            return out
        if kind == "first":
            if hit and n:
                out[0] = l_occ
            return out
        if kind == "always_hit" and n:
            out[-1] = l_occ
        elif hit and n:
            out[-1] = {"hit_free": l_free, "hit_both": l_free + l_occ}.get(kind, l_occ)
        return out

    return inverse_sensor_model


WRONG_ISM = [
    ("hit_free", "the hit cell gets l_occ, not l_free"),
    ("hit_both", "not l_free + l_occ"),
    ("always_hit", "the last cell is free too"),
    ("first", "not the first"),
    ("seed_values", "not fixed numbers"),
    ("no_guard", "an empty beam has no last cell"),
    ("list", "return a numpy array"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_ISM, ids=[k for k, _ in WRONG_ISM])
def test_wrong_inverse_sensor_model(kind: str, hint: str) -> None:
    assert_fails_with(make_ism(kind), "inverse_sensor_model", hint)


def test_correct_inverse_sensor_model_variant_passes() -> None:
    assert report_of(make_ism(""), "inverse_sensor_model").passed


# ---------------------------------------------------------------------- wrong integrate_scan
def make_integrate(**bug: bool) -> Fn:
    """A per-beam loop integrate_scan (the test's own tracer) with the chosen mistakes."""

    def integrate_scan(logodds, grid, pose, ranges, geometry, params):
        lo = np.asarray(logodds, dtype=float)
        if not bug.get("no_checks"):
            if lo.shape != grid.shape:
                raise ValueError("logodds has the wrong shape")
            if len(pose) != 3 or not np.all(np.isfinite(pose)):
                raise ValueError("pose must be 3 finite numbers")
            if len(ranges) != geometry.n_beams:
                raise ValueError("ranges must hold geometry.n_beams readings")
        if not bug.get("in_place"):
            lo = lo.copy()
        p = MappingParams() if bug.get("default_params") else params
        usable = math.inf if bug.get("usable_ignored") else float(p.usable_range)
        h, w = grid.shape
        x, y, th = (float(v) for v in pose)
        org = (grid.origin_x, grid.origin_y)
        if bug.get("origin_forgotten"):
            org = (0.0, 0.0)

        def cell(px: float, py: float) -> list[int]:
            return [math.floor((px - org[0]) / grid.resolution),
                    math.floor((py - org[1]) / grid.resolution)]  # fmt: skip

        c0 = cell(x, y)
        vector: list[list[int]] = []
        batch: list[tuple[int, int, float]] = []
        for i, r in enumerate(np.asarray(ranges, dtype=float)):
            a = (0.0 if bug.get("heading_ignored") else th) + geometry.angle_min
            a += i * geometry.angle_increment
            top = (
                r < geometry.range_max
                if bug.get("range_max_exclusive")
                else (r <= geometry.range_max)
            )
            valid = math.isfinite(r) and geometry.range_min <= r and top
            no_return = not valid and r >= geometry.range_max
            within = r < usable if bug.get("usable_exclusive") else r <= usable
            beyond = valid and not within  # a valid reading beyond the usable range
            if bug.get("robot_outside_skipped") and not (0 <= c0[0] < w and 0 <= c0[1] < h):
                continue
            if not (valid or no_return) or (no_return and bug.get("no_return_ignored")):
                continue
            if beyond and bug.get("beyond_usable_skipped"):
                continue
            if valid:
                d = r if within or bug.get("beyond_trusted") or bug.get("beyond_full") else usable
            elif bug.get("no_return_to_range_max"):
                d = geometry.range_max
            elif bug.get("no_return_to_usable"):  # forgets the min with range_max
                d = usable if math.isfinite(usable) else geometry.range_max
            else:
                d = min(geometry.range_max, usable)
            c1 = cell(x + d * math.cos(a), y + d * math.sin(a))
            if bug.get("clamped_to_edge"):
                c1 = [min(max(c1[0], 0), w - 1), min(max(c1[1], 0), h - 1)]
            if bug.get("seed_positive_edge"):
                c1 = [c1[0] if 0 <= c1[0] < w else w - 1, c1[1] if 0 <= c1[1] < h else h - 1]
            cells = exact_line(*c0, *c1)
            if bug.get("endpoint_excluded"):
                cells = cells[:-1]
            hit = (valid and not beyond) or (no_return and bool(bug.get("no_return_hit")))
            if beyond and (bug.get("beyond_trusted") or bug.get("beyond_hit_at_usable")):
                hit = True
            if bug.get("seed_uncleared"):
                vector.extend(cells)
                cells = vector
            for j, (cx, cy) in enumerate(cells):
                last = j == len(cells) - 1
                inc = p.l_occ if (hit and last and not bug.get("hit_free")) else p.l_free
                if hit and last and bug.get("hit_both"):
                    inc = p.l_occ + p.l_free
                inside = 0 <= cx < w and 0 <= cy < h
                if not inside and not bug.get("no_drop"):
                    continue
                row = h - 1 - cy if bug.get("y_flipped") else cy
                if bug.get("duplicates_once"):
                    batch.append((row, cx, inc))
                elif bug.get("transposed"):
                    lo[cx, row] += inc
                else:
                    lo[row, cx] += inc
            if bug.get("per_beam_clamp"):
                np.clip(lo, p.l_min, p.l_max, out=lo)
        if batch:
            rows, cols, incs = (np.array(v) for v in zip(*batch, strict=True))
            lo[rows, cols] += incs
        if not bug.get("no_clamp"):
            lo = np.clip(lo, p.l_min, p.l_max, out=lo if bug.get("in_place") else None)
        return lo

    return integrate_scan


WRONG_SCANS = [
    ("transposed", "logodds[iy, ix], not logodds[ix, iy]"),
    ("y_flipped", "y is flipped"),
    ("y_flipped", "origin + x - y * width"),
    ("hit_free", "gets l_occ, not l_free"),
    ("hit_both", "its hit cell gets l_occ only"),
    ("no_return_hit", "hit nothing: trace it to range_max"),
    ("no_return_ignored", "still says the beam's cells up to"),
    ("range_max_exclusive", "exactly at range_max is valid"),
    ("endpoint_excluded", "is the last cell missing from your bresenham"),
    ("seed_uncleared", "never cleared its Bresenham vectors"),
    ("duplicates_once", "np.add.at"),
    ("no_drop", "negative cell indices wrap around"),
    ("seed_positive_edge", "the seed lab set any out-of-map end coordinate to the positive edge"),
    ("clamped_to_edge", "not clamped to the nearest edge"),
    ("robot_outside_skipped", "a robot outside the map still sees into it"),
    ("per_beam_clamp", "not after each beam"),
    ("no_clamp", "clamp the result to [params.l_min, params.l_max]"),
    ("default_params", "not fixed numbers"),
    ("usable_ignored", "use params.usable_range: a beam is trusted only up to it"),
    ("beyond_trusted", "a hit beyond the usable range was marked occupied"),
    ("beyond_hit_at_usable", "a hit beyond the usable range was marked occupied (at the usable"),
    ("beyond_full", "trusted only up to it: trace it free up to usable_range, not up to the"),
    ("beyond_usable_skipped", "a valid reading beyond params.usable_range is not invalid"),
    ("no_return_to_range_max", "the no-return beam was traced to range_max, not to the usable"),
    ("no_return_to_usable", "a usable range beyond range_max changes nothing"),
    ("usable_exclusive", "exactly at params.usable_range is a hit"),
    ("heading_ignored", "ignore the robot's heading"),
    ("origin_forgotten", "counted from the grid's origin"),
    ("in_place", "work on a copy"),
    ("no_checks", "raise ValueError with a message that names it"),
]


@pytest.mark.parametrize(
    ("bug", "hint"), WRONG_SCANS, ids=[f"{b}-{i}" for i, (b, _) in enumerate(WRONG_SCANS)]
)
def test_wrong_integrate_scan(bug: str, hint: str) -> None:
    assert_fails_with(make_integrate(**{bug: True}), "integrate_scan", hint)


def test_leaving_the_map_without_dropping_cells_names_index_error() -> None:
    fn = make_integrate(no_drop=True)
    case = om.map_case("leaving_high")
    with pytest.raises(IndexError):
        fn(*case.args())
    with pytest.raises(Mismatch, match="cells outside the grid must be dropped"):
        fn.__name__ = "integrate_scan"
        compare_scan(fn, "leaving_high")


def test_correct_integrate_scan_loop_passes() -> None:
    report = report_of(make_integrate(), "integrate_scan")
    assert report.passed, str(report)


# --------------------------------------------------------------------------- wrong build_map
def make_build(kind: str = "") -> Fn:
    def build_map(log, grid, params, beam_stride=1):
        if kind != "no_checks":
            if not isinstance(beam_stride, int) or isinstance(beam_stride, bool):
                raise ValueError(f"beam_stride must be a positive integer, found {beam_stride}")
            if beam_stride < 1:
                raise ValueError(f"beam_stride must be a positive integer, found {beam_stride}")
            if log.n_scans == 0:
                raise ValueError("the log has no scans")
        s = int(beam_stride)
        g = log.scan_geometry
        start = 1 if kind == "first_scan_only" else 0  # (a loop bound mistake, see below)
        del start
        stride = 1 if kind == "stride_ignored" else s
        offset = stride - 1 if kind == "stride_offset" else 0
        ranges = log.scan_ranges[:, offset::stride]
        geo = g if kind == "geometry_not_adjusted" else ScanGeometry(
            g.angle_min + offset * g.angle_increment, g.angle_increment * stride,
            ranges.shape[1], g.range_min, g.range_max,
        )  # fmt: skip
        lo = np.full(grid.shape, 0.0 if kind == "prior_ignored" else params.l_prior)
        p = params
        if kind == "clamp_end":
            p = MappingParams(params.p_occ, params.p_free, params.p_prior, -1e9, 1e9)
        poses = log.scan_odom_pose if kind == "odom_pose" else log.scan_pose
        if kind == "first_pose_only":
            poses = np.repeat(log.scan_pose[:1], log.n_scans, axis=0)
        n = 1 if kind == "first_scan_only" else log.n_scans
        for k in range(n):
            fresh = np.full(grid.shape, params.l_prior)
            lo = ref02.integrate_scan(
                fresh if kind == "last_scan_only" else lo, grid, poses[k], ranges[k], geo, p
            )
        if kind == "clamp_end":
            lo = np.clip(lo, params.l_min, params.l_max)
        return lo

    return build_map


WRONG_BUILDS = [
    ("prior_ignored", "every cell starts at params.l_prior"),
    ("clamp_end", "not once at the end"),
    ("odom_pose", "not log.scan_odom_pose"),
    ("first_pose_only", "each scan is integrated at its own pose"),
    ("last_scan_only", "evidence adds up over the scans"),
    ("first_scan_only", "integrate every scan of the log"),
    ("stride_ignored", "use only the beams 0, beam_stride"),
    ("stride_offset", "the kept beams start at beam 0"),
    ("geometry_not_adjusted", "a ScanGeometry with angle_increment * beam_stride"),
    ("no_checks", "ValueError naming 'beam_stride'"),
]


@pytest.mark.parametrize(("kind", "hint"), WRONG_BUILDS, ids=[k for k, _ in WRONG_BUILDS])
def test_wrong_build_map(kind: str, hint: str) -> None:
    assert_fails_with(make_build(kind), "build_map", hint)


def test_correct_build_map_variant_passes() -> None:
    report = report_of(make_build(), "build_map")
    assert report.passed, str(report)


def test_the_stride_check_says_which_strides_it_runs() -> None:
    (title,) = [t for t, _ in registered("build_map") if t.startswith("beam_stride")]
    strides = om.beam_strides("stride")
    listed = ", ".join(map(str, strides[:-1])) + f" and {strides[-1]}"
    assert title.startswith(f"beam_stride {listed} on 4 beams"), title
    assert om.log_case("stride").geometry.n_beams == 4


def test_a_wrong_map_is_shown_by_the_cells_that_differ() -> None:
    case = om.log_case("stride")
    want = ref02.build_map(case.log(), case.grid, case.params, beam_stride=2)
    got = make_build("stride_offset")(case.log(), case.grid, case.params, beam_stride=2)
    iy, ix = np.argwhere(np.abs(got - want) > 1e-9).T  # row-major, as the report lists them
    report = report_of(make_build("stride_offset"), "build_map")
    detail = next(r.detail for r in report.results if not r.passed)
    lines = {line.split(":")[0].strip(): line for line in detail.splitlines()}
    first = f"cell [ix={ix[0]}, iy={iy[0]}]: "
    assert lines["expected"].split("expected: ")[1].startswith(first + f"{want[iy[0], ix[0]]:.4g}")
    assert lines["got"].split("got:      ")[1].startswith(first + f"{got[iy[0], ix[0]]:.4g}")
    assert lines["got"].endswith(f"({len(ix)} of {want.size} cells differ)")
    assert "array(" not in detail and "[[" not in detail


def test_a_mismatch_report_shows_the_case_and_the_labels() -> None:
    text = str(report_of(make_integrate(hit_free=True), "integrate_scan"))
    assert "case 'one_beam' (labkit/data/fixtures/occupancy_mapping.json)" in text
    for label in ("input:", "expected:", "got:", "hint:"):
        assert label in text
