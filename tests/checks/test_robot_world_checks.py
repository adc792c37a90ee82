"""Tests of the public checks of notebook 00 (labkit.checks.robot_world) and of the runner.

Every check must pass for the reference solution and for independent correct implementations
written here, and every plausible wrong answer must fail at least one check with a report that
names its mistake (asserted on a distinctive substring of the hint). The fixture itself is
re-derived here in plain math, loop by loop, so a wrong stored value cannot hide.
"""

from __future__ import annotations

import ast
import inspect
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import labkit
import labkit.checks.robot_world as rw
import solutions.robot_world as ref
from labkit.checks import check
from labkit.checks.core import CheckReport, KitError, registered, run_checks
from labkit.checks.fixtures import FIXTURES_DIR, FixtureError
from labkit.exercises import attempt

PI, TAU = math.pi, 2 * math.pi


def report_of(fn: Callable[..., Any], name: str) -> CheckReport:
    """Run the checks of exercise ``name`` on ``fn`` (renamed so that ``check`` finds them)."""
    fn.__name__ = name
    return run_checks(fn)


# ------------------------------------------------------------------------ correct wrap_angle
def wrap_remainder(angle):
    """Independent: math.remainder gives [-pi, pi]; move +pi down; vectorised over arrays."""

    def one(a: float) -> float:
        r = math.remainder(a, TAU)
        return r - TAU if r >= PI else r

    out = np.vectorize(one, otypes=[float])(angle)
    return float(out) if np.ndim(angle) == 0 else out


def wrap_floor(angle):
    """Independent: subtract whole turns counted with floor, then fix the rounding at pi."""
    a = np.array(angle, dtype=float)  # a copy
    a -= TAU * np.floor((a + PI) / TAU)
    a[a >= PI] -= TAU
    return a[()] if a.ndim == 0 else a


@pytest.mark.parametrize(
    "fn", [ref.wrap_angle, wrap_remainder, wrap_floor], ids=lambda f: f.__name__
)
def test_correct_wrap_angles_pass_every_check(fn: Callable[..., Any]) -> None:
    report = report_of(fn, "wrap_angle")
    assert report.passed, str(report)
    assert len(report.results) == len(registered("wrap_angle")) >= 7
    assert str(report).startswith("wrap_angle: 7 of 7 checks pass. Well done!")


# -------------------------------------------------------------------------- wrong wrap_angle
def wrap_degrees(angle):
    return ((np.asarray(angle, dtype=float) + 180.0) % 360.0) - 180.0


def wrap_zero_two_pi(angle):
    return np.mod(angle, TAU)


def wrap_arctan2(angle):
    return np.arctan2(np.sin(angle), np.cos(angle))


def wrap_identity(angle):
    return angle


def wrap_math_only(angle):
    r = math.remainder(angle, TAU)
    return r - TAU if r >= PI else r


def wrap_if_loops(angle):
    while angle >= PI:
        angle -= TAU
    while angle < -PI:
        angle += TAU
    return angle


def wrap_in_place(angle):
    a = np.asarray(angle, dtype=float)
    if a.ndim == 0:
        return float(np.mod(a + PI, TAU) - PI)
    a += PI  # changes the caller's float array
    np.mod(a, TAU, out=a)
    a -= PI
    return a


def wrap_one_turn(angle):
    a = np.asarray(angle, dtype=float)
    return np.where(a >= PI, a - TAU, np.where(a < -PI, a + TAU, a))


def wrap_one_element(angle):
    return np.atleast_1d(np.mod(np.asarray(angle, dtype=float) + PI, TAU) - PI)


def wrap_no_return(angle):
    np.mod(np.asarray(angle) + PI, TAU) - PI


def wrap_list_out(angle):
    a = np.asarray(angle, dtype=float)
    if a.ndim == 0:
        return float(np.mod(a + PI, TAU) - PI)
    return (np.mod(a + PI, TAU) - PI).tolist()


def wrap_needs_array(angle):
    return np.mod(angle + np.pi, TAU) - np.pi  # a list + a float fails


WRONG_WRAPS = [
    (wrap_degrees, "treats radians as degrees"),
    (wrap_zero_two_pi, "not [0, 2 pi)"),
    (wrap_arctan2, "arctan2(np.sin(a), np.cos(a)) returns +pi at pi"),
    (wrap_arctan2, "[-pi, pi) includes -pi but not pi"),
    (wrap_identity, "returns its input unchanged"),
    (wrap_math_only, "use numpy operations"),
    (wrap_math_only, "not math.* or `if`"),
    (wrap_if_loops, "not math.* or `if`"),
    (wrap_in_place, "do not change the caller's array in place"),
    (wrap_one_turn, "one +-2 pi is not enough"),
    (wrap_one_element, "not an array of shape (1,)"),
    (wrap_no_return, "did you forget the `return`"),
    (wrap_list_out, "return a numpy array (your function returned a list)"),
    (wrap_needs_array, "array_like includes plain lists"),
]


@pytest.mark.parametrize(
    ("fn", "hint"), WRONG_WRAPS, ids=[f"{f.__name__}-{i}" for i, (f, _) in enumerate(WRONG_WRAPS)]
)
def test_wrong_wrap_angle_fails_with_its_hint(fn: Callable[..., Any], hint: str) -> None:
    report = report_of(fn, "wrap_angle")
    assert report.implemented
    assert not report.passed
    assert any(not r.passed for r in report.results)
    assert hint in str(report), str(report)


def test_degrees_and_identity_get_different_hints() -> None:
    degrees = str(report_of(wrap_degrees, "wrap_angle"))
    identity = str(report_of(wrap_identity, "wrap_angle"))
    assert "treats radians as degrees" not in identity
    assert "treats radians as degrees" in degrees


def test_math_only_version_passes_the_scalar_checks() -> None:
    results = {r.title: r.passed for r in report_of(wrap_math_only, "wrap_angle").results}
    failed = [t for t, ok in results.items() if not ok]
    assert len(failed) == 2 and all("array" in t for t in failed), failed


def test_a_mismatch_shows_input_expected_got_and_hint() -> None:
    text = str(report_of(wrap_arctan2, "wrap_angle"))
    assert "✘ the half-open interval: pi -> -pi" in text
    for label in ("input:", "expected:", "got:", "hint:"):
        assert label in text


# -------------------------------------------------------------------- correct scan_to_points
def scan_loops(ranges, pose, angle_min, angle_increment, range_min, range_max):
    """Independent: one beam at a time, plain math."""
    x, y, theta = (float(v) for v in pose)
    rows = []
    for i, d in enumerate(ranges):
        d = float(d)
        if math.isfinite(d) and range_min <= d <= range_max:
            w = theta + angle_min + i * angle_increment
            rows.append((x + d * math.cos(w), y + d * math.sin(w)))
    return np.array(rows, dtype=float).reshape(-1, 2)


def scan_rotation_matrix(ranges, pose, angle_min, angle_increment, range_min, range_max):
    """Independent: robot-frame points, then a rotation matrix and a translation."""
    r = np.asarray(ranges, dtype=float)
    b = angle_min + angle_increment * np.arange(r.size)
    with np.errstate(invalid="ignore"):
        keep = np.isfinite(r) & (r >= range_min) & (r <= range_max)
    local = np.stack([r[keep] * np.cos(b[keep]), r[keep] * np.sin(b[keep])])  # (2, k)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    world = np.array([[c, -s], [s, c]]) @ local + np.asarray(pose[:2], dtype=float)[:, None]
    return world.T.copy()


@pytest.mark.parametrize(
    "fn", [ref.scan_to_points, scan_loops, scan_rotation_matrix], ids=lambda f: f.__name__
)
def test_correct_scan_to_points_pass_every_check(fn: Callable[..., Any]) -> None:
    report = report_of(fn, "scan_to_points")
    assert report.passed, str(report)
    assert len(report.results) == len(registered("scan_to_points")) >= 6


# ---------------------------------------------------------------------- wrong scan_to_points
def make_scan(
    mask: str = "full",
    heading: bool = True,
    swap: bool = False,
    position: bool = True,
    sign: float = 1.0,
    layout: str = "rows",
    mutate: bool = False,
    reverse: bool = False,
) -> Callable[..., Any]:
    """A scan_to_points with one chosen mistake (the defaults give a correct function)."""

    def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):
        r = np.asarray(ranges, dtype=float)
        x, y, theta = pose
        b = angle_min + angle_increment * np.arange(r.size)
        with np.errstate(invalid="ignore"):
            keep = {
                "full": np.isfinite(r) & (r >= range_min) & (r <= range_max),
                "none": np.ones(r.size, dtype=bool),
                "exclusive": np.isfinite(r) & (r > range_min) & (r < range_max),
                "finite_only": np.isfinite(r),
                "seed": r > 0,  # the seed's `if (ranges[i] > 0)`
            }[mask]
        if mutate:
            r[~keep] = 0.0
        w = (theta if heading else 0.0) + sign * b[keep]
        d = r[keep]
        cx, cy = (np.sin, np.cos) if swap else (np.cos, np.sin)
        px = (x if position else 0.0) + d * cx(w)
        py = (y if position else 0.0) + d * cy(w)
        if reverse:
            px, py = px[::-1], py[::-1]
        if layout == "columns":
            return np.vstack([px, py])
        if layout == "list":
            return [[float(a), float(c)] for a, c in zip(px, py, strict=True)]
        if layout == "flat_empty" and px.size == 0:
            return np.array([])
        return np.column_stack([px, py])

    return scan_to_points


WRONG_SCANS = [
    ("no_mask", make_scan(mask="none"), "skip readings that are not finite or outside"),
    ("no_mask_labkit_scan", make_scan(mask="none"), "LaserScan semantics, see labkit.scan"),
    ("finite_only", make_scan(mask="finite_only"), "skip readings that are not finite"),
    ("seed_positive", make_scan(mask="seed"), "skip readings that are not finite"),
    ("exclusive_limits", make_scan(mask="exclusive"), "includes both ends"),
    ("no_theta", make_scan(heading=False), "ignore the robot's heading"),
    ("sin_cos_swap", make_scan(swap=True), "sin and cos swapped"),
    ("sin_cos_swap_seed", make_scan(swap=True), "seed report's equations 2-3"),
    ("no_position", make_scan(position=False), "not around the robot"),
    ("subtracted", make_scan(sign=-1.0), "added to the heading, not subtracted"),
    ("columns", make_scan(layout="columns"), "not (2, k)"),
    ("list", make_scan(layout="list"), "return a numpy array, not a list"),
    ("flat_empty", make_scan(layout="flat_empty"), "not (0,)"),
    ("mutates_ranges", make_scan(mutate=True), "changed the ranges array"),
    ("reversed", make_scan(reverse=True), "keep the beam order"),
]


@pytest.mark.parametrize(
    ("fn", "hint"), [w[1:] for w in WRONG_SCANS], ids=[w[0] for w in WRONG_SCANS]
)
def test_wrong_scan_to_points_fails_with_its_hint(fn: Callable[..., Any], hint: str) -> None:
    report = report_of(fn, "scan_to_points")
    assert report.implemented
    assert not report.passed
    assert hint in str(report), str(report)


def test_the_correct_variant_of_make_scan_passes() -> None:
    assert report_of(make_scan(), "scan_to_points").passed


def test_scan_mismatch_shows_the_call_with_angles_in_pi() -> None:
    text = str(report_of(make_scan(heading=False), "scan_to_points"))
    assert "pose=(1, 2, pi/2), angle_min=-pi/2, angle_increment=pi/2" in text
    assert "pose=(0.5, -1, -2pi/3)" not in text  # the first failing case stops the check


# ---------------------------------------------------------------- stubs, crashes, the runner
def stub_wrap(angle):
    raise NotImplementedError


def stub_scan(ranges, pose, angle_min, angle_increment, range_min, range_max):
    raise NotImplementedError


@pytest.mark.parametrize(
    ("fn", "name"), [(stub_wrap, "wrap_angle"), (stub_scan, "scan_to_points")], ids=["wrap", "scan"]
)
def test_a_stub_is_reported_as_not_implemented_and_nothing_else(
    fn: Callable[..., Any], name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    fn.__name__ = name
    check(fn)
    printed = capsys.readouterr().out
    report = run_checks(fn)
    assert not report.implemented and not report.passed
    assert report.results == []
    assert printed == f"{name} is not implemented yet: fill in its cell, then check again.\n"


def crash_wrap(angle):
    return angle + 1 / 0


def crash_scan(ranges, pose, angle_min, angle_increment, range_min, range_max):
    return 1 // 0


@pytest.mark.parametrize(
    ("fn", "name"),
    [(crash_wrap, "wrap_angle"), (crash_scan, "scan_to_points")],
    ids=["wrap", "scan"],
)
def test_a_crash_is_a_failed_check_that_names_the_exception(
    fn: Callable[..., Any], name: str
) -> None:
    report = report_of(fn, name)
    assert report.implemented and not report.passed
    crashed = [r for r in report.results if "ZeroDivisionError" in r.detail]
    assert crashed, str(report)
    assert all(not r.passed for r in crashed)
    assert "your function raised ZeroDivisionError" in crashed[0].detail


def test_attempt_prints_one_line_for_a_stub_and_returns_none(
    capsys: pytest.CaptureFixture[str],
) -> None:
    stub_wrap.__name__ = "wrap_angle"
    assert attempt(stub_wrap, 1.0) is None
    out = capsys.readouterr().out
    assert (
        out
        == "wrap_angle is not implemented yet: fill in its cell above, then run this cell again.\n"
    )


def test_attempt_returns_the_value_and_lets_other_errors_through(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert attempt(ref.wrap_angle, np.pi) == pytest.approx(-np.pi)
    points = attempt(ref.scan_to_points, [1.0], (1.0, 2.0, 0.0), 0.0, 0.1, 0.1, 5.0)
    np.testing.assert_allclose(points, [[2.0, 2.0]])
    with pytest.raises(ZeroDivisionError):
        attempt(crash_wrap, 1.0)
    assert capsys.readouterr().out == ""


def test_check_of_an_unknown_name_suggests_the_closest_exercise() -> None:
    def wrap_angles(angle):
        return angle

    with pytest.raises(KeyError, match="did you mean 'wrap_angle'"):
        check(wrap_angles)


def test_check_rejects_what_is_not_a_function() -> None:
    with pytest.raises(TypeError, match="takes your exercise function"):
        check(1.0)  # type: ignore[arg-type]


# ------------------------------------------------------------------------------ the fixture
def test_fixture_lives_in_the_package_and_loads() -> None:
    assert rw.FIXTURE == Path(labkit.__file__).resolve().parent / "data" / "fixtures" / (
        "robot_world.json"
    )
    data = rw.load_fixture()
    assert set(data["scan_to_points"]) >= {
        "origin",
        "turned_pose",
        "negative_heading",
        "invalid_readings",
        "inclusive_limits",
        "all_invalid",
        "empty_scan",
    }
    for name, raw in data["scan_to_points"].items():
        assert raw["comment"].strip(), name


def derive(case: rw.ScanCase, mistake: str | None = None) -> np.ndarray:
    """The hit points of a stored case, or of one wrong answer, in plain math."""
    x, y, theta = case.pose.tolist()
    rows = []
    for i, d in enumerate(case.ranges.tolist()):
        if not (math.isfinite(d) and case.range_min <= d <= case.range_max):
            continue
        b = case.angle_min + i * case.angle_increment
        w = {"heading_forgotten": b, "angle_subtracted": theta - b}.get(mistake, theta + b)
        cx, cy = (math.sin, math.cos) if mistake == "sin_cos_swapped" else (math.cos, math.sin)
        ox, oy = (0.0, 0.0) if mistake == "position_forgotten" else (x, y)
        rows.append((ox + d * cx(w), oy + d * cy(w)))
    return np.array(rows, dtype=float).reshape(-1, 2)


@pytest.mark.parametrize("name", sorted(rw.load_fixture()["scan_to_points"]))
def test_every_stored_case_agrees_with_a_plain_math_derivation(name: str) -> None:
    case = rw.scan_case(name)
    np.testing.assert_allclose(case.expected, derive(case), atol=1e-11)
    valid = [
        i
        for i, d in enumerate(case.ranges)
        if math.isfinite(d) and case.range_min <= d <= case.range_max
    ]
    if case.valid_beams:
        assert case.valid_beams == valid
    for b in case.boundary_beams:
        assert case.ranges[b] in (case.range_min, case.range_max)
    for mistake, points in case.mistakes.items():
        assert mistake in rw.MISTAKE_HINTS
        np.testing.assert_allclose(points, derive(case, mistake), atol=1e-11)
        assert not np.allclose(points, case.expected), mistake  # a mistake must show


def test_stored_mistakes_of_a_case_are_told_apart() -> None:
    for name in rw.load_fixture()["scan_to_points"]:
        mistakes = list(rw.scan_case(name).mistakes.values())
        for i, a in enumerate(mistakes):
            for b in mistakes[i + 1 :]:
                assert not np.allclose(a, b), name


def test_cases_hand_out_fresh_arrays() -> None:
    case = rw.scan_case("invalid_readings")
    ranges, *_ = case.args()
    ranges[:] = 0.0
    assert np.isnan(rw.scan_case("invalid_readings").ranges[1])
    assert np.isnan(case.ranges[1])


def test_missing_fixture_is_a_clear_error(tmp_path: Path) -> None:
    missing = tmp_path / "robot_world.json"
    with pytest.raises(FixtureError, match=r"fixture file is missing: .*robot_world\.json"):
        rw.load_fixture(missing)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(FixtureError, match="not valid JSON"):
        rw.load_fixture(bad)


def test_missing_fixture_is_not_blamed_on_the_student(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(rw.scans, "FIXTURE", tmp_path / "robot_world.json")
    with pytest.raises(KitError, match="fixture file is missing"):
        report_of(ref.scan_to_points, "scan_to_points")
    json.loads(Path(FIXTURES_DIR / "robot_world.json").read_text(encoding="utf-8"))


def test_public_checks_never_import_the_solutions() -> None:
    tree = ast.parse(inspect.getsource(rw))
    imported = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    imported += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert imported and not [m for m in imported if m.split(".")[0] == "solutions"]
