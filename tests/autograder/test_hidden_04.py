"""The hidden tests of notebook 04 (the particle filter), graded end to end.

The reference scores full marks, stubs score 0, and each wrong answer, written as a student
would write it, loses exactly the tests of what it gets wrong (the matrix ``WRONG``); correct
alternatives (Thrun's resampling wheel as a loop, ``rng.choice``, an inline filter step, a loop
pose estimate) keep full marks. Every grading runs a minimal notebook built with nbformat:
imports, the carried-over ``sample_motion_odometry`` of notebook 03, and exercise cells.

Grading takes functions by name from the final namespace and each hidden test calls only its
own exercise's function, so one notebook can hold one variant of every exercise at once: the
variants are batched into a handful of notebooks (``GROUPS``), which keeps this file fast.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import nbformat
import pytest

import solutions.motion_models as motion_ref
import solutions.particle_filter as ref
from autograder.grade import GradeResult, grade_notebook, hidden_points
from autograder.solve import solution_source
from labkit.exercises import METADATA_KEY, exercises_in

NOTEBOOK = "04_particle_filter"
EXERCISES = {e.name: e for e in exercises_in(NOTEBOOK)}
TESTS = {
    "init_particles": {"test_init_box_and_shape", "test_init_uniform_and_rng"},
    "ips_likelihood": {
        "test_ips_gaussian_differences",
        "test_ips_wrapped_yaw",
        "test_ips_perfect_particle_and_ref",
    },
    "normalize_log_weights": {"test_normalize_values", "test_normalize_extreme"},
    "effective_sample_size": {"test_ess"},
    "resampling_wheel": {
        "test_wheel_indices",
        "test_wheel_multinomial_counts",
        "test_wheel_count_variance",
    },
    "low_variance_resample": {"test_lv_indices", "test_lv_count_bounds", "test_lv_unbiased"},
    "estimate_pose": {"test_pose_xy_weighted", "test_pose_circular_yaw"},
    "particle_filter_step": {
        "test_step_predict",
        "test_step_resample_policy",
        "test_step_posterior",
    },
}
POINTS = {"test_step_posterior": 2}
"""Tests worth more than 1 point."""


# ----------------------------------------------------------------------------- notebooks
def code_cell(source: str, exercise: str | None = None, carry_over: list[str] | None = None):
    cell = nbformat.v4.new_code_cell(textwrap.dedent(source).strip("\n"))
    if exercise is not None:
        cell.metadata[METADATA_KEY] = {"exercise": exercise}
    if carry_over is not None:
        cell.metadata[METADATA_KEY] = {"carry_over": carry_over}
    return cell


def reference_source(name: str) -> str:
    """The reference's cell for ``name`` (solution_source leaves out imports from
    ``solutions``: ``sample_motion_odometry`` comes from the carry-over cell), with postponed
    annotations as in the module (its helpers may be annotated with classes defined further
    down).
    """
    return "from __future__ import annotations\n" + solution_source(ref, name)


def notebook(cells: dict[str, str]) -> nbformat.NotebookNode:
    """Imports, the carried-over motion model, then one tagged cell per exercise given."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        code_cell("import math\n\nimport numpy as np\n\nfrom labkit.filtering import FilterParams"),
        code_cell(
            solution_source(motion_ref, "sample_motion_odometry"),
            carry_over=["sample_motion_odometry"],
        ),
        *(code_cell(src, name) for name, src in cells.items()),
    ]
    return nb


def grade(cells: dict[str, str], tmp_path: Path, isolation: str = "inprocess") -> GradeResult:
    """Grade the cells; in-process by default (the matrix tests what the hidden tests tell
    apart, the jail is tested in test_jail.py), jailed where a test says so.
    """
    path = tmp_path / f"{NOTEBOOK}.ipynb"
    nbformat.write(notebook(cells), path)
    return grade_notebook(path, isolation=isolation)


def failed(result: GradeResult, exercise: str) -> set[str]:
    return {t.name for t in result.tests if not t.passed and t.exercise == exercise}


# ----------------------------------------------------------------------------- full marks, zero
@pytest.mark.parametrize("isolation", ["jail", "inprocess"])
def test_reference_scores_full_marks(tmp_path: Path, isolation: str) -> None:
    result = grade({name: reference_source(name) for name in EXERCISES}, tmp_path, isolation)
    assert result.notebook == NOTEBOOK
    assert (result.total, result.max_total) == (20, 20), [
        (t.name, t.message) for t in result.tests if not t.passed
    ]
    assert result.by_exercise() == {name: (e.points, e.points) for name, e in EXERCISES.items()}
    assert {t.name for t in result.tests} == set().union(*TESTS.values())
    assert result.cell_errors == []


@pytest.mark.parametrize("isolation", ["jail", "inprocess"])
def test_stubs_score_zero(tmp_path: Path, isolation: str) -> None:
    stubs = {
        name: f"def {name}{e.signature}:\n    raise NotImplementedError"
        for name, e in EXERCISES.items()
    }
    result = grade(stubs, tmp_path, isolation)
    assert (result.total, result.max_total) == (0, 20)
    assert {t.message for t in result.tests} == {"not implemented yet"}


def test_hidden_points_equal_the_catalogue() -> None:
    assert hidden_points(NOTEBOOK) == {name: e.points for name, e in EXERCISES.items()}


# ----------------------------------------------------------------------------- wrong answers
INIT_TEMPLATE = """
def init_particles(n, bounds, rng):
    xmin, ymin, xmax, ymax = bounds
    x = {x}
    y = {y}
    yaw = {yaw}
    return np.column_stack([x, y, yaw])
"""
IPS_TEMPLATE = """
def ips_likelihood(particles, ips_pose, sigma_xy, sigma_yaw):
    p = np.asarray(particles, dtype=float)
    dx = p[:, 0] - ips_pose[0]
    dy = p[:, 1] - ips_pose[1]
    a = p[:, 2] - ips_pose[2]
    dyaw = {dyaw}
    return {result}
"""
WRAPPED = "(a + np.pi) % (2 * np.pi) - np.pi"
SEED_ANGDIFF = "np.where(np.abs(a) >= np.pi, np.abs(a) - np.pi, np.abs(a))"
GAUSS = "-(dx**2 + dy**2) / (2 * sigma_xy**2) - dyaw**2 / (2 * sigma_yaw**2)"

THRUN_WHEEL = """
def resampling_wheel(weights, rng):
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    n = len(w)
    index = int(rng.integers({start}))
    beta = 0.0
    top = w.max()
    out = []
    for _ in range(n):
        beta += rng.uniform(0, 2 * top)
        while beta > w[index]:
            beta -= w[index]
            index = (index + 1) % {modulo}
        out.append({take})
    return np.array(out)
"""
SYSTEMATIC = """
def {name}(weights, rng):
    w = np.asarray(weights, dtype=float)
    n = len(w)
    c = np.cumsum(w){normalise}
    u = {pointers}
    return np.minimum(np.searchsorted(c, u, side="right"), n - 1)
"""
POSE_TEMPLATE = """
def estimate_pose(particles, weights):
    p = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    x, y = {xy}
    yaw = {yaw}
    return {result}
"""
STEP_TEMPLATE = """
def particle_filter_step(particles, weights, odom_prev, odom_now, ips_pose, params, rng):
    {rng_line}
    moved = sample_motion_odometry(particles, odom_prev, odom_now, params.alphas, rng)
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    {in_place}
    if ips_pose is None:
        return moved, w
    d2 = (moved[:, 0] - ips_pose[0]) ** 2 + (moved[:, 1] - ips_pose[1]) ** 2
    dyaw = (moved[:, 2] - ips_pose[2] + np.pi) % (2 * np.pi) - np.pi
    with np.errstate(divide="ignore"):
        lw = np.log(w) - d2 / (2 * params.sigma_xy**2) - dyaw**2 / (2 * params.sigma_yaw**2)
    w = np.exp(lw - lw.max())
    w = w / w.sum()
    n = len(w)
    if {condition}:
        c = np.cumsum(w)
        c[-1] = 1.0
        if params.resampler == "wheel":
            u = rng.random(n)
        else:
            u = (rng.random() + np.arange(n)) / n
        idx = np.minimum(np.searchsorted(c, u, side="right"), n - 1)
        moved = moved[idx]
        w = np.full(n, 1.0 / n)
    return moved, w
"""
RESAMPLE_WHEN = "1.0 / np.sum(w**2) < params.resample_threshold * n"


def step_variant(
    condition: str = RESAMPLE_WHEN, in_place: str = "pass", rng_line: str = "pass"
) -> str:
    return STEP_TEMPLATE.format(condition=condition, in_place=in_place, rng_line=rng_line)


WRONG = {
    # init_particles
    "init_yaw_0_2pi": (
        "init_particles",
        INIT_TEMPLATE.format(
            x="rng.uniform(xmin, xmax, n)",
            y="rng.uniform(ymin, ymax, n)",
            yaw="rng.uniform(0, 2 * np.pi, n)",
        ),
        {"test_init_box_and_shape"},
    ),
    "init_global_random": (
        "init_particles",
        INIT_TEMPLATE.format(
            x="np.random.uniform(xmin, xmax, n)",
            y="np.random.uniform(ymin, ymax, n)",
            yaw="np.random.uniform(-np.pi, np.pi, n)",
        ),
        {"test_init_uniform_and_rng"},
    ),
    "init_bounds_misread": (
        "init_particles",
        INIT_TEMPLATE.replace(
            "xmin, ymin, xmax, ymax = bounds", "xmin, xmax, ymin, ymax = bounds"
        ).format(
            x="rng.uniform(xmin, xmax, n)",
            y="rng.uniform(ymin, ymax, n)",
            yaw="rng.uniform(-np.pi, np.pi, n)",
        ),
        TESTS["init_particles"],
    ),
    # ips_likelihood
    "ips_seed_weight": (
        "ips_likelihood",
        IPS_TEMPLATE.format(dyaw=SEED_ANGDIFF, result="1.0 / (np.sqrt(dx**2 + dy**2) + dyaw)"),
        TESTS["ips_likelihood"],
    ),
    "ips_unwrapped": (
        "ips_likelihood",
        IPS_TEMPLATE.format(dyaw="a", result=GAUSS),
        {"test_ips_wrapped_yaw"},
    ),
    "ips_seed_angdiff": (
        "ips_likelihood",
        IPS_TEMPLATE.format(dyaw=SEED_ANGDIFF, result=GAUSS),
        {"test_ips_wrapped_yaw"},
    ),
    "ips_linear_likelihood": (
        "ips_likelihood",
        IPS_TEMPLATE.format(dyaw=WRAPPED, result=f"np.exp({GAUSS})"),
        TESTS["ips_likelihood"],
    ),
    # normalize_log_weights, effective_sample_size
    "normalize_linear_space": (
        "normalize_log_weights",
        "def normalize_log_weights(log_weights):\n"
        "    w = np.exp(log_weights)\n"
        "    return w / w.sum()",
        {"test_normalize_extreme"},
    ),
    "ess_not_normalised": (
        "effective_sample_size",
        "def effective_sample_size(weights):\n    return 1.0 / np.sum(np.asarray(weights) ** 2)",
        {"test_ess"},
    ),
    # resampling_wheel
    "wheel_modulo_n_minus_1": (
        "resampling_wheel",
        THRUN_WHEEL.format(start="n - 1", modulo="(n - 1)", take="index"),
        {"test_wheel_indices", "test_wheel_multinomial_counts"},
    ),
    "wheel_returns_weights": (
        "resampling_wheel",
        THRUN_WHEEL.format(start="n", modulo="n", take="w[index]"),
        TESTS["resampling_wheel"],
    ),
    "wheel_systematic": (
        "resampling_wheel",
        SYSTEMATIC.format(
            name="resampling_wheel",
            normalise=" / w.sum()",
            pointers="(rng.random() + np.arange(n)) / n",
        ),
        {"test_wheel_count_variance"},
    ),
    # low_variance_resample
    "lv_n_random_numbers": (
        "low_variance_resample",
        SYSTEMATIC.format(
            name="low_variance_resample", normalise=" / w.sum()", pointers="rng.random(n)"
        ),
        {"test_lv_count_bounds"},
    ),
    "lv_not_normalised": (
        "low_variance_resample",
        SYSTEMATIC.format(
            name="low_variance_resample", normalise="", pointers="(rng.random() + np.arange(n)) / n"
        ),
        {"test_lv_unbiased"},
    ),
    # estimate_pose
    "pose_arithmetic_yaw": (
        "estimate_pose",
        POSE_TEMPLATE.format(xy="w @ p[:, :2]", yaw="w @ p[:, 2]", result="np.array([x, y, yaw])"),
        {"test_pose_circular_yaw"},
    ),
    "pose_no_yaw": (
        "estimate_pose",
        POSE_TEMPLATE.format(xy="w @ p[:, :2]", yaw="None", result="np.array([x, y])"),
        {"test_pose_circular_yaw"},
    ),
    "pose_unweighted_seed": (
        "estimate_pose",
        POSE_TEMPLATE.format(
            xy="p[:, :2].mean(axis=0)",
            yaw="np.arctan2(w @ np.sin(p[:, 2]), w @ np.cos(p[:, 2]))",
            result="np.array([x, y, yaw])",
        ),
        {"test_pose_xy_weighted"},
    ),
    # particle_filter_step
    "step_resamples_always": (
        "particle_filter_step",
        step_variant(condition="True"),
        {"test_step_predict", "test_step_resample_policy"},
    ),
    "step_never_resamples": (
        "particle_filter_step",
        step_variant(condition="False"),
        {"test_step_resample_policy"},
    ),
    "step_in_place": (
        "particle_filter_step",
        step_variant(in_place="particles[:] = moved"),
        {"test_step_predict"},
    ),
    "step_global_random": (
        "particle_filter_step",
        step_variant(rng_line="rng = np.random.default_rng()"),
        {"test_step_posterior"},
    ),
}


CORRECT = {
    "wheel_thrun_loop": (
        "resampling_wheel",
        THRUN_WHEEL.format(start="n", modulo="n", take="index"),
    ),
    "wheel_rng_choice": (
        "resampling_wheel",
        "def resampling_wheel(weights, rng):\n"
        "    w = np.asarray(weights, dtype=float)\n"
        "    return rng.choice(len(w), size=len(w), p=w / w.sum())",
    ),
    "step_inline": ("particle_filter_step", step_variant()),
    "pose_loop": (
        "estimate_pose",
        """
        def estimate_pose(particles, weights):
            sx = sy = ss = sc = total = 0.0
            for (x, y, yaw), w in zip(particles, weights):
                sx += w * x
                sy += w * y
                ss += w * math.sin(yaw)
                sc += w * math.cos(yaw)
                total += w
            return np.array([sx / total, sy / total, math.atan2(ss, sc)])
        """,
    ),
}


VARIANTS = {**WRONG, **{name: (ex, src, set()) for name, (ex, src) in CORRECT.items()}}
"""Every variant: (exercise, source, the tests it must fail); correct ones fail none."""


def _groups() -> list[dict[str, str]]:
    """Variants batched into notebooks, at most one per exercise in each: the tests of an
    exercise call only that exercise's function (the step variants are self-contained), so one
    grading serves several variants.
    """
    groups: list[dict[str, str]] = []
    for exercise in EXERCISES:
        names = sorted(n for n, (ex, _, _) in VARIANTS.items() if ex == exercise)
        for i, name in enumerate(names):
            if i == len(groups):
                groups.append({})
            groups[i][exercise] = name
    return groups


GROUPS = _groups()


@pytest.fixture(scope="module")
def graded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, GradeResult]:
    """Variant name -> the grade of the notebook that holds it."""
    out: dict[str, GradeResult] = {}
    for group in GROUPS:
        cells = {exercise: VARIANTS[name][1] for exercise, name in group.items()}
        result = grade(cells, tmp_path_factory.mktemp("variants"))
        out.update(dict.fromkeys(group.values(), result))
    return out


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_each_variant_loses_exactly_its_tests(variant: str, graded: dict[str, GradeResult]) -> None:
    exercise, _, lost = VARIANTS[variant]
    result = graded[variant]
    assert failed(result, exercise) == lost, [
        (t.name, t.message) for t in result.tests if t.exercise == exercise and not t.passed
    ]
    top = EXERCISES[exercise].points
    assert result.by_exercise()[exercise] == (top - sum(POINTS.get(t, 1) for t in lost), top)
    for t in result.tests:  # short reasons that show one case, never the inputs in bulk
        assert len(t.message) <= 300 and "\n" not in t.message
