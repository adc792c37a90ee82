"""Tests of the public checks of notebook 05 (labkit.checks.lidar_localization).

The reference and the faithful alternatives of the hidden tests' matrix
(``tests/autograder/test_hidden_05.py``, read by path) pass every check; each wrong answer of
that matrix fails the check it should, with a report that names its mistake (asserted on a
distinctive substring of the hint), and passes the public bad-input check exactly when it passes
the hidden one. The values the fixture builder stored, and the hand-worked ones, are the
reference's. ``mcl_step``'s report names a failing helper first. Refusals: the reference with its
ValueErrors swallowed fails exactly the bad-input checks, whose bad calls are not the hidden
tests' ones, and whose hints quote the stub's Raises section.
"""

from __future__ import annotations

import ast
import importlib.util
import inspect
import json
import math
import re
import textwrap
import warnings
from collections.abc import Callable
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

import solutions.lidar_localization as ref
import solutions.motion_models as ref03
import solutions.particle_filter as ref04
from autograder.plugin import StudentError
from labkit.checks import registered, run_checks
from labkit.checks.core import CheckReport
from labkit.checks.fixtures import FIXTURES_DIR, stored_floats
from labkit.checks.lidar_localization import kld, likelihood, step
from labkit.checks.lidar_localization.common import ROOM_GRID, room
from labkit.exercises import METADATA_KEY, exercises_in
from labkit.grid import GridSpec
from labkit.localization import MCLMap, MCLState

REPO = Path(__file__).resolve().parents[2]
NAMES = [e.name for e in exercises_in("05_lidar_localization")]


@cache
def load(path: Path) -> ModuleType:
    """A test module loaded by path (the hidden tests, their matrix), their marks unknown here."""
    spec = importlib.util.spec_from_file_location(f"_loaded_{path.stem}", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pytest.PytestUnknownMarkWarning)
        spec.loader.exec_module(module)
    return module


MATRIX = load(REPO / "tests" / "autograder" / "test_hidden_05.py")
HIDDEN = load(REPO / "autograder" / "hidden" / "test_05_lidar_localization.py")


def compiled(exercise: str, source: str) -> Callable[..., Any]:
    """A variant's function, defined as in a notebook: the imports, the reference's helpers."""
    ns: dict[str, Any] = {}
    exec(MATRIX.IMPORTS, ns)
    ns["sample_motion_odometry"] = ref03.sample_motion_odometry
    ns["low_variance_resample"] = ref04.low_variance_resample
    ns.update({name: getattr(ref, name) for name in NAMES})
    exec(compile(textwrap.dedent(source), "<notebook cell>", "exec"), ns)
    fn: Callable[..., Any] = ns[exercise]
    return fn


def failing(report: CheckReport) -> dict[str, str]:
    return {r.title: r.detail for r in report.results if not r.passed}


def refusal_title(name: str) -> str:
    ((title, _),) = [(t, f) for t, f in registered(name) if "ValueError" in t]
    return title


# ----------------------------------------------------------------------------- right answers
@pytest.mark.parametrize("name", NAMES)
def test_the_reference_passes_every_check(name: str) -> None:
    report = run_checks(getattr(ref, name))
    assert report.passed and not report.helpers, str(report)
    assert len(report.results) >= 3


@pytest.mark.parametrize("variant", sorted(MATRIX.CORRECT))
def test_faithful_alternatives_pass_every_check(variant: str) -> None:
    exercise, source = MATRIX.CORRECT[variant]
    report = run_checks(compiled(exercise, source))
    assert report.passed, str(report)


# ----------------------------------------------------------------------------- wrong answers
HINTS = {
    "field_in_cells": ("hand-worked 4 x 3", "your distances are in cells"),
    "field_bfs_4_connected": ("12 x 8 room", "4-connected step counts"),
    "field_not_capped": ("above max_dist", "np.minimum(d, max_dist)"),
    "field_empty_map_forgotten": ("above max_dist", "with no obstacle"),
    "field_unknown_is_obstacle": ("occupied_thresh", "unknown cells (0.5"),
    "field_fixed_threshold": ("occupied_thresh", "not a fixed 0.65"),
    "field_width_height": ("hand-worked 4 x 3", "rows are y. Your field is transposed"),
    "field_unchecked": ("ValueError", "check occupancy"),
    "scan_sigma_squared_normaliser": ("one value per particle", "sigma, not sigma^2, in front"),
    "scan_sigma_in_exponent": ("one value per particle", "not by sigma"),
    "scan_no_normaliser": ("one value per particle", "with its 1 / (sigma sqrt(2 pi))"),
    "scan_rows_and_columns_swapped": ("one value per particle", "field[iy, ix] (rows are y)"),
    "scan_likelihood_not_log": ("one value per particle", "return the log-likelihood"),
    "scan_product_then_log": ("60 beams", "underflowed to 0 before the log"),
    "scan_mount_forgotten": ("mounting offset", "not at its centre"),
    "scan_mount_not_turned": ("mounting offset", "turn it with the particle's heading"),
    "scan_max_range_is_a_hit": ("carry no hit", "r >= range_max is a max-range reading"),
    "scan_every_beam": ("max_beams beams evenly spaced", "beam_indices(geometry.n_beams"),
    "scan_power_ignored": ("max_beams beams evenly spaced", "params.likelihood_power"),
    "scan_clipped_to_the_border": ("outside the map", "not the value of the border cell"),
    "scan_int_truncation": ("outside the map", "truncate towards 0"),
    "augmented_rates_swapped": ("own rate", "alpha_slow goes with w_slow"),
    "augmented_ratio_inverted": ("own rate", "not w_slow / w_fast"),
    "augmented_not_clamped": ("never negative", "never negative"),
    "augmented_old_averages": ("own rate", "not the averages from before the update"),
    "augmented_started_from_zero": ("first update", "set it to w_avg"),
    "free_rows_swapped": ("inside a free cell", "rows are y"),
    "free_origin_forgotten": ("inside a free cell", "add the grid's origin"),
    "free_heading_0_2pi": ("inside a free cell", "not [0, 2 pi)"),
    "free_cell_centres": ("equally likely", "at the centre of its cell"),
    "free_x_and_y_one_draw": ("equally likely", "independently"),
    "free_global_random": ("draws from rng", "same seed gave different results"),
    "bins_over_particles": ("not the particles", "not the particles"),
    "bins_int_truncation": ("also below 0", "int() truncates towards 0"),
    "bins_heading_ignored": ("heading is binned", "the heading is binned too"),
    "bins_unique_numbers": ("not the particles", "k is the number of occupied bins"),
    "size_amcl_z": ("Wilson-Hilferty", "not kld_z itself"),
    "size_rounded_down": ("Wilson-Hilferty", "round the bound up"),
    "size_k_degrees": ("Wilson-Hilferty", "k - 1 degrees of freedom"),
    "size_not_clamped": ("clamped", "the bound is clamped"),
    "size_small_k_divides_by_zero": ("clamped", "before dividing by 9 (k - 1)"),
    "step_always_updates": ("no update", "return the state unchanged"),
    "step_turn_not_wrapped": ("no update", "wrap the turn"),
    "step_old_weights_forgotten": ("noiseless motion", "multiply the old weights"),
    "step_linear_space": ("log space", "normalise the weights in log space"),
    "step_resamples_always": ("resampled only when due", "not yet"),
    "step_never_resamples": ("resampled only when due", "resample when updates_since_resample"),
    "step_injects_without_augmented": ("augmented MCL", "params.augmented is False"),
    "step_kld_ignored": ("KLD-sampling", "with params.kld"),
    "step_global_random": ("draws from rng", "same seed gave different results"),
}
"""Each wrong answer of the matrix: a failing check's title, and its hint."""


def test_every_wrong_answer_of_the_matrix_has_its_hint() -> None:
    assert set(HINTS) == set(MATRIX.WRONG)


@pytest.mark.parametrize("variant", sorted(MATRIX.WRONG))
def test_a_wrong_answer_fails_with_its_hint(variant: str) -> None:
    exercise, source, _ = MATRIX.WRONG[variant]
    title_part, hint_part = HINTS[variant]
    report = run_checks(compiled(exercise, source))
    bad = failing(report)
    titles = [t for t in bad if title_part in t]
    assert titles, f"no failing check titled like {title_part!r}:\n{report}"
    assert hint_part in bad[titles[0]], str(report)


@pytest.mark.parametrize("variant", sorted(MATRIX.VARIANTS))
def test_the_bad_input_check_agrees_with_the_hidden_test(variant: str) -> None:
    exercise, source, lost = MATRIX.VARIANTS[variant]
    report = run_checks(compiled(exercise, source), helpers=False)
    passed = {r.title: r.passed for r in report.results}
    assert passed[refusal_title(exercise)] == (MATRIX.BAD_INPUT[exercise] not in lost), str(report)


def test_other_shapes_and_types_are_named() -> None:
    def likelihood_field(occupancy, grid, max_dist=2.0, occupied_thresh=0.65):  # type: ignore[no-untyped-def]
        ref.likelihood_field(occupancy, grid, max_dist, occupied_thresh)  # no return

    def kld_bin_count(particles, bin_size):  # type: ignore[no-untyped-def]
        return float(ref.kld_bin_count(particles, bin_size))

    def augmented_mcl_update(w_slow, w_fast, w_avg, alpha_slow, alpha_fast):  # type: ignore[no-untyped-def]
        slow, fast, p = ref.augmented_mcl_update(w_slow, w_fast, w_avg, alpha_slow, alpha_fast)
        return p, slow, fast

    for fn, hint in (
        (likelihood_field, "did you forget the `return`?"),
        (kld_bin_count, "return k as an int"),
        (augmented_mcl_update, "in this order: w_slow, w_fast, p_random"),
    ):
        report = run_checks(fn)
        assert not report.passed and any(hint in d for d in failing(report).values()), str(report)


# ----------------------------------------------------------------------------- stored values
def test_the_stored_fields_are_the_references() -> None:
    case = json.loads((FIXTURES_DIR / "lidar_localization.json").read_text())["likelihood_field"]
    for c in case.values():
        grid = GridSpec(c["resolution"], c["width"], c["height"], *c["origin"])
        got = ref.likelihood_field(stored_floats(c["occupancy"]), grid, c["max_dist"])
        np.testing.assert_allclose(got, stored_floats(c["expected"]), rtol=0, atol=1e-15)
    field = ref.likelihood_field(room(), ROOM_GRID, 10.0)
    np.testing.assert_allclose(field, step.mcl_map().distance, rtol=0, atol=1e-12)


def _derived() -> dict[str, Any]:
    path = FIXTURES_DIR / "lidar_localization.derived.json"
    data: dict[str, Any] = json.loads(path.read_text())
    return data


@pytest.mark.parametrize(
    ("case", "args"),
    [
        ("values", {}),
        ("mount", {"laser": likelihood.LASER}),
        ("invalid", {"ranges": likelihood.INVALID_RANGES, "geometry": likelihood.SHORT_GEOMETRY}),
        (
            "log_space",
            {
                "ranges": likelihood.RANGES60,
                "geometry": likelihood.GEOMETRY60,
                "field": likelihood.FAR_FIELD,
                "params": likelihood.PARAMS60,
            },
        ),
        (
            "beams_and_power",
            {
                "ranges": likelihood.RANGES36,
                "geometry": likelihood.GEOMETRY36,
                "params": likelihood.PARAMS36,
            },
        ),
        ("off_map", {"particles": likelihood.EDGE_PARTICLES}),
    ],
)
def test_the_stored_log_likelihoods_are_the_references(case: str, args: dict[str, Any]) -> None:
    call = likelihood._args(**args)
    want = stored_floats(_derived()["scan_log_likelihood"][case]["expected"])
    np.testing.assert_allclose(ref.scan_log_likelihood(*call), want, rtol=1e-12, atol=1e-12)


def test_the_stored_kld_values_are_the_references() -> None:
    derived = _derived()
    assert derived["kld_bin_count"]["cloud"]["expected"] == ref.kld_bin_count(kld.CLOUD, kld.BIN)
    hand = json.loads((FIXTURES_DIR / "lidar_localization.json").read_text())["kld_bin_count"]
    for name, c in hand.items():
        assert ref.kld_bin_count(c["particles"], c["bin_size"]) == c["expected"], name
    for case in derived["kld_sample_size"].values():
        got = [ref.kld_sample_size(k, case["kld_err"], case["kld_z"], 1, 10**7) for k in case["k"]]
        assert got == [int(v) for v in case["wilson_hilferty"]]


def test_the_hand_worked_averages_are_the_references() -> None:
    cases = json.loads((FIXTURES_DIR / "lidar_localization.json").read_text())
    for name, c in cases["augmented_mcl_update"].items():
        got = ref.augmented_mcl_update(*c["args"])
        np.testing.assert_allclose(got, c["expected"], rtol=0, atol=1e-15, err_msg=name)


def _reference_step(
    particles: np.ndarray, ranges: np.ndarray, params: Any, **fields: Any
) -> MCLState:
    state = MCLState(particles, step.STEP_WEIGHTS, step.ODOM_PREV, **fields)
    geometry = likelihood.GEOMETRY if ranges.size == 8 else likelihood.GEOMETRY60
    return ref.mcl_step(
        state,
        step.ODOM_NOW,
        ranges,
        geometry,
        np.zeros(3),
        step.mcl_map(),
        params,
        np.random.default_rng(0),
    )


def test_the_stored_steps_are_the_references() -> None:
    cases = _derived()["mcl_step"]
    got = _reference_step(step.STEP_PARTICLES, step.STEP_RANGES, step.WEIGHTS_PARAMS)
    np.testing.assert_allclose(got.particles, stored_floats(cases["weights"]["moved"]), atol=1e-12)
    np.testing.assert_allclose(got.weights, stored_floats(cases["weights"]["expected"]), rtol=1e-9)
    got = _reference_step(step.STEP_PARTICLES, step.STEP_RANGES60, step.LOG_PARAMS)
    np.testing.assert_allclose(
        got.weights, stored_floats(cases["log_space"]["expected"]), rtol=1e-9
    )
    got = _reference_step(
        step.STEP_PARTICLES,
        step.STEP_RANGES,
        step.AUGMENTED_PARAMS,
        w_slow=step.AVERAGES[0],
        w_fast=step.AVERAGES[1],
    )
    averages = stored_floats(cases["augmented"]["averages"])
    np.testing.assert_allclose([got.w_slow, got.w_fast], averages[:2], rtol=1e-12)
    assert math.isclose(1 - got.w_fast / got.w_slow, averages[2], rel_tol=1e-12)
    p = step.KLD_PARAMS
    assert cases["kld"]["n_six_bins"] == ref.kld_sample_size(
        6, p.kld_err, p.kld_z, p.min_particles, p.max_particles
    )
    sizes = {_reference_step(step.STEP_PARTICLES, step.STEP_RANGES, p).n_particles}
    assert sizes == {cases["kld"]["n_six_bins"]}


# ----------------------------------------------------------------------------- helpers first
def test_a_wrong_helper_is_named_first_in_the_step_report() -> None:
    wrong = MATRIX.WRONG["scan_sigma_in_exponent"][1]
    ns: dict[str, Any] = {}
    exec(MATRIX.IMPORTS, ns)
    ns["sample_motion_odometry"] = ref03.sample_motion_odometry
    ns["low_variance_resample"] = ref04.low_variance_resample
    ns.update({name: getattr(ref, name) for name in NAMES if name != "mcl_step"})
    exec(compile(wrong + MATRIX.step_variant(), "<notebook cell>", "exec"), ns)
    own = run_checks(ns["scan_log_likelihood"])
    failed = sum(not r.passed for r in own.results)
    report = run_checks(ns["mcl_step"])
    first = str(report).splitlines()[0]
    assert first == (
        f"mcl_step calls your scan_log_likelihood, which fails {failed} of {len(own.results)} of "
        "its checks: fix scan_log_likelihood first (check(scan_log_likelihood)); the results "
        "below may be caused by it."
    ), str(report)
    assert [n.helper for n in report.helpers] == ["scan_log_likelihood"]


def test_a_helper_not_implemented_is_named_too() -> None:
    ns: dict[str, Any] = {}
    exec(MATRIX.IMPORTS, ns)
    ns["sample_motion_odometry"] = ref03.sample_motion_odometry
    ns["low_variance_resample"] = ref04.low_variance_resample
    ns.update({name: getattr(ref, name) for name in NAMES if name != "mcl_step"})
    stub = "def kld_bin_count(particles, bin_size):\n    raise NotImplementedError\n"
    exec(compile(stub + MATRIX.step_variant(), "<notebook cell>", "exec"), ns)
    report = run_checks(ns["mcl_step"])
    assert "mcl_step calls your kld_bin_count, which is not implemented yet" in str(report)


# ----------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("name", NAMES)
def test_only_the_bad_input_check_needs_a_value_error(name: str) -> None:
    reference = getattr(ref, name)

    def never_raises(*args: Any, **kwargs: Any) -> Any:
        try:
            return reference(*args, **kwargs)
        except ValueError:
            return np.zeros(3)

    never_raises.__name__ = name
    report = run_checks(never_raises, helpers=False)
    assert set(failing(report)) == {refusal_title(name)}, str(report)


def _recorder(name: str, calls: list[tuple[Any, ...]], error: type[Exception]) -> Any:
    names = " ".join(inspect.signature(getattr(ref, name)).parameters)

    def fn(*args: Any) -> Any:
        calls.append(args)
        if error is StudentError:
            raise StudentError(name, "ValueError", f"bad input: {names}")
        raise ValueError(f"bad input: {names}")

    fn.__name__ = name
    return fn


def _same_call(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.random.Generator) and isinstance(y, np.random.Generator):
            continue
        if isinstance(x, MCLState | MCLMap | GridSpec) or isinstance(y, MCLState | MCLMap):
            if type(x) is not type(y):
                return False
            continue  # the cases differ in their plain arguments
        try:
            if not np.array_equal(
                np.asarray(x, dtype=float), np.asarray(y, dtype=float), equal_nan=True
            ):
                return False
        except (TypeError, ValueError):
            if x != y:
                return False
    return True


@pytest.mark.parametrize("name", NAMES)
def test_the_public_bad_calls_are_not_the_hidden_ones(name: str) -> None:
    public: list[tuple[Any, ...]] = []
    ((_, run),) = [(t, f) for t, f in registered(name) if "ValueError" in t]
    run(_recorder(name, public, ValueError))
    hidden: list[tuple[Any, ...]] = []
    test = MATRIX.BAD_INPUT[name]
    student = type("Student", (), {name: staticmethod(_recorder(name, hidden, StudentError))})
    getattr(HIDDEN, test)(student)
    assert len(public) >= 4 and len(hidden) >= 5
    for call in public:
        assert not any(_same_call(call, h) for h in hidden), (name, call)


NOTEBOOK = REPO / "notebooks" / "05_lidar_localization.ipynb"


def _raises_section(name: str) -> str:
    cells = json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]
    (source,) = [
        "".join(c["source"])
        for c in cells
        if c.get("metadata", {}).get(METADATA_KEY, {}).get("exercise") == name
    ]
    (fn,) = [n for n in ast.parse(source).body if isinstance(n, ast.FunctionDef)]
    body = (ast.get_docstring(fn) or "").split("Raises\n------\nValueError\n")[1].split("\n\n")[0]
    return " ".join(body.replace("``", "").split()).removesuffix(".")


@pytest.mark.skipif(not NOTEBOOK.is_file(), reason="notebook 05 is not written yet")
@pytest.mark.parametrize("name", NAMES)
def test_the_hint_quotes_the_stubs_raises_section(name: str) -> None:
    def returns(*args: Any, **kwargs: Any) -> Any:
        return 0.0

    returns.__name__ = name
    (result,) = [
        r for r in run_checks(returns, helpers=False).results if r.title == refusal_title(name)
    ]
    promise = re.search(r"\(the docstring promises, under Raises: (.*)\)$", result.detail)
    assert promise, result.detail
    said = promise.group(1).removeprefix("ValueError ")
    assert said[0].upper() + said[1:] == _raises_section(name)
