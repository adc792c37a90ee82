"""The hidden tests of notebook 04 (the particle filter), graded end to end.

Issue 14 added the wheel's random start (Thrun's loop always started at particle 0, and the
contract's walk from position 0, kept full marks before) and the bad-input tests: the templates
below check their input as a careful student does, the standalone wrong answers do not and lose
their exercise's bad-input test too.

The reference scores full marks, stubs score 0, and each wrong answer, written as a student
would write it, loses exactly the tests of what it gets wrong (the matrix ``WRONG``); correct
alternatives (Thrun's resampling wheel as a loop, ``rng.choice``, an inline filter step, a loop
pose estimate) keep full marks. Every grading runs a minimal notebook built with nbformat:
imports, the carried-over ``sample_motion_odometry`` of notebook 03, and exercise cells.

Grading takes functions by name from the final namespace and each hidden test calls only its
own exercise's function, so one notebook can hold one variant of every exercise at once: the
variants are batched into a handful of notebooks (``GROUPS``), which keeps this file fast.
It is one file of some 600 lines because most of it is that table of variants (student code as
text), next to the notebooks it is graded in.
"""

from __future__ import annotations

import nbformat
import pytest
from submissions import (
    ReferenceAndStubs,
    assert_loses_exactly,
    batch_variants,
    code_cell,
    grade_batches,
)

import solutions.motion_models as motion_ref
import solutions.particle_filter as ref
from autograder.grade import GradeResult
from autograder.solve import solution_source
from labkit.exercises import exercises_in

NOTEBOOK = "04_particle_filter"
EXERCISES = {e.name: e for e in exercises_in(NOTEBOOK)}
TESTS = {
    "init_particles": {
        "test_init_box_and_shape",
        "test_init_uniform_and_rng",
        "test_init_bad_input",
    },
    "ips_likelihood": {
        "test_ips_gaussian_differences",
        "test_ips_wrapped_yaw",
        "test_ips_perfect_particle_and_ref",
        "test_ips_bad_input",
    },
    "normalize_log_weights": {
        "test_normalize_values",
        "test_normalize_extreme",
        "test_normalize_bad_input",
    },
    "effective_sample_size": {"test_ess", "test_ess_bad_input"},
    "resampling_wheel": {
        "test_wheel_indices",
        "test_wheel_multinomial_counts",
        "test_wheel_count_variance",
        "test_wheel_random_start",
        "test_wheel_bad_input",
    },
    "low_variance_resample": {
        "test_lv_indices",
        "test_lv_count_bounds",
        "test_lv_unbiased",
        "test_lv_bad_input",
    },
    "estimate_pose": {"test_pose_xy_weighted", "test_pose_circular_yaw", "test_pose_bad_input"},
    "particle_filter_step": {
        "test_step_predict",
        "test_step_resample_policy",
        "test_step_posterior",
        "test_step_bad_input",
    },
}
BAD_INPUT = {ex: next(t for t in tests if t.endswith("_bad_input")) for ex, tests in TESTS.items()}
"""Each exercise's bad-input test (issue 14: the ValueErrors its docstring promises)."""
POINTS = {
    "test_step_posterior": 1.5,
    "test_init_box_and_shape": 0.5,
    "test_ips_perfect_particle_and_ref": 0.5,
    "test_normalize_values": 0.5,
    "test_ess": 0.5,
    "test_wheel_indices": 0.5,
    "test_wheel_count_variance": 0.5,
    "test_wheel_random_start": 0.5,
    "test_lv_indices": 0.5,
    "test_pose_xy_weighted": 0.5,
    **dict.fromkeys(BAD_INPUT.values(), 0.5),
}
"""Tests worth another number of points than 1."""


# ----------------------------------------------------------------------------- notebooks
def reference_source(name: str) -> str:
    """The reference's cell for ``name``, with postponed annotations as in the module.

    solution_source leaves out imports from ``solutions``: ``sample_motion_odometry`` (and the
    helpers it shares with notebook 04) come from the carry-over cell; the module's helpers may
    be annotated with classes defined further down.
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


# ----------------------------------------------------------------------------- full marks, zero
class TestReferenceAndStubs(ReferenceAndStubs):
    NOTEBOOK, TESTS, MAX_TOTAL, FILE = NOTEBOOK, set().union(*TESTS.values()), 20, NOTEBOOK
    notebook, reference_cell = staticmethod(notebook), staticmethod(reference_source)


# ----------------------------------------------------------------------------- wrong answers
INIT_TEMPLATE = """
def init_particles(n, bounds, rng):
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be an integer >= 1, found {{n!r}}")
    if len(bounds) != 4 or not np.all(np.isfinite(bounds)):
        raise ValueError(f"bounds must be 4 finite numbers, found {{bounds!r}}")
    xmin, ymin, xmax, ymax = bounds
    if not (xmin < xmax and ymin < ymax):
        raise ValueError(f"bounds must have xmin < xmax and ymin < ymax, found {{bounds!r}}")
    x = {x}
    y = {y}
    yaw = {yaw}
    return np.column_stack([x, y, yaw])
"""
IPS_TEMPLATE = """
def ips_likelihood(particles, ips_pose, sigma_xy, sigma_yaw):
    p = np.asarray(particles, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"particles must be a finite (N, 3) array, found shape {{p.shape}}")
    if np.shape(ips_pose) != (3,) or not np.all(np.isfinite(ips_pose)):
        raise ValueError(f"ips_pose must be 3 finite numbers, found {{ips_pose}}")
    if not (sigma_xy > 0 and sigma_yaw > 0):
        raise ValueError(f"sigma_xy and sigma_yaw must be > 0, found {{sigma_xy}}, {{sigma_yaw}}")
    dx = p[:, 0] - ips_pose[0]
    dy = p[:, 1] - ips_pose[1]
    a = p[:, 2] - ips_pose[2]
    dyaw = {dyaw}
    return {result}
"""
WRAPPED = "(a + np.pi) % (2 * np.pi) - np.pi"
SEED_ANGDIFF = "np.where(np.abs(a) >= np.pi, np.abs(a) - np.pi, np.abs(a))"
GAUSS = "-(dx**2 + dy**2) / (2 * sigma_xy**2) - dyaw**2 / (2 * sigma_yaw**2)"

WEIGHTS_CHECK = """
    if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w)) or w.min() < 0 or w.sum() <= 0:
        raise ValueError(f"weights must be >= 0 with a positive sum, found {{weights}}")
""".strip("\n")
"""The check a careful student writes (in a template: braces doubled)."""
THRUN_WHEEL = """
def resampling_wheel(weights, rng):
    w = np.asarray(weights, dtype=float)
WEIGHTS_CHECK
    w = w / w.sum()
    n = len(w)
    index = int(rng.integers({start}))
    beta = 0.0
    top = w.max()
    out = []
    for _ in range(n):
        beta += {stride}
        while beta > w[index]:
            beta -= w[index]
            index = (index + 1) % {modulo}
        out.append({take})
    return np.array(out)
"""
SYSTEMATIC = """
def {name}(weights, rng):
    w = np.asarray(weights, dtype=float)
WEIGHTS_CHECK
    n = len(w)
    c = np.cumsum(w){normalise}
    u = {pointers}
    return np.minimum(np.searchsorted(c, u, side="right"), n - 1)
"""
POSE_CHECK = """
    if p.ndim != 2 or p.shape[1:] != (3,) or len(p) == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"particles must be a finite (N, 3) array, found shape {{p.shape}}")
    if w.shape != (len(p),) or not np.all(np.isfinite(w)) or w.min() < 0 or w.sum() <= 0:
        raise ValueError(f"weights must be one per particle, >= 0, found shape {{w.shape}}")
""".strip("\n")
POSE_TEMPLATE = """
def estimate_pose(particles, weights):
    p = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
POSE_CHECK
    w = w / w.sum()
    x, y = {xy}
    yaw = {yaw}
    return {result}
"""
STEP_TEMPLATE = """
def particle_filter_step(particles, weights, odom_prev, odom_now, ips_pose, params, rng):
    if not isinstance(params, FilterParams):
        raise ValueError(f"params must be a FilterParams, found {{type(params).__name__}}")
    p = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
POSE_CHECK
    for name, o in (("odom_prev", odom_prev), ("odom_now", odom_now), ("ips_pose", ips_pose)):
        if o is not None and (np.shape(o) != (3,) or not np.all(np.isfinite(o))):
            raise ValueError(f"{{name}} must be a finite pose (x, y, theta), found {{o}}")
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
THRUN_WHEEL = THRUN_WHEEL.replace("WEIGHTS_CHECK", WEIGHTS_CHECK)
SYSTEMATIC = SYSTEMATIC.replace("WEIGHTS_CHECK", WEIGHTS_CHECK)
POSE_TEMPLATE = POSE_TEMPLATE.replace("POSE_CHECK", POSE_CHECK)
STEP_TEMPLATE = STEP_TEMPLATE.replace("POSE_CHECK", POSE_CHECK)


def thrun(
    start: str = "n",
    modulo: str = "n",
    take: str = "index",
    stride: str = "rng.uniform(0, 2 * top)",
) -> str:
    """Thrun's loop wheel: a random starting particle, random steps ``U(0, 2 max w)``."""
    return THRUN_WHEEL.format(start=start, modulo=modulo, take=take, stride=stride)


EXPONENTIAL_WHEEL = (
    """
def resampling_wheel(weights, rng):
    # the contract's walk: a random start u, then N + 1 exponential gaps once round the wheel
    w = np.asarray(weights, dtype=float)
WEIGHTS_CHECK
    n = len(w)
    c = np.cumsum(w){normalise}
    u = {start}
    e = rng.standard_exponential(n + 1)
    pointers = (u + np.cumsum(e)[:n] / e.sum()) % 1.0
    return np.minimum(np.searchsorted(c, pointers, side="right"), n - 1)
"""
).replace("WEIGHTS_CHECK", WEIGHTS_CHECK)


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
        TESTS["init_particles"] - {BAD_INPUT["init_particles"]},
    ),
    "init_one_pose_for_all": (
        "init_particles",
        INIT_TEMPLATE.format(
            x="np.full(n, rng.uniform(xmin, xmax))",
            y="np.full(n, rng.uniform(ymin, ymax))",
            yaw="np.full(n, rng.uniform(-np.pi, np.pi))",
        ),
        {"test_init_uniform_and_rng"},
    ),
    "init_x_and_y_one_draw": (
        "init_particles",
        INIT_TEMPLATE.format(
            x="xmin + (xmax - xmin) * (u := rng.random(n))",
            y="ymin + (ymax - ymin) * u",
            yaw="rng.uniform(-np.pi, np.pi, n)",
        ),
        {"test_init_uniform_and_rng"},
    ),
    # ips_likelihood
    "ips_seed_weight": (
        "ips_likelihood",
        IPS_TEMPLATE.format(dyaw=SEED_ANGDIFF, result="1.0 / (np.sqrt(dx**2 + dy**2) + dyaw)"),
        TESTS["ips_likelihood"] - {BAD_INPUT["ips_likelihood"]},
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
        TESTS["ips_likelihood"] - {BAD_INPUT["ips_likelihood"]},
    ),
    "ips_log_of_density": (  # right near the reading, -inf where the density underflows
        "ips_likelihood",
        IPS_TEMPLATE.format(dyaw=WRAPPED, result=f"np.log(np.exp({GAUSS}))"),
        {"test_ips_gaussian_differences", "test_ips_perfect_particle_and_ref"},
    ),
    # normalize_log_weights, effective_sample_size
    "normalize_linear_space": (
        "normalize_log_weights",
        "def normalize_log_weights(log_weights):\n"
        "    w = np.exp(log_weights)\n"
        "    return w / w.sum()",
        {"test_normalize_extreme", "test_normalize_bad_input"},
    ),
    "ess_not_normalised": (
        "effective_sample_size",
        "def effective_sample_size(weights):\n    return 1.0 / np.sum(np.asarray(weights) ** 2)",
        {"test_ess", "test_ess_bad_input"},
    ),
    # resampling_wheel
    "wheel_modulo_n_minus_1": (
        "resampling_wheel",
        thrun(start="n - 1", modulo="(n - 1)"),  # its start is never particle N - 1 either
        {"test_wheel_indices", "test_wheel_multinomial_counts", "test_wheel_random_start"},
    ),
    "wheel_returns_weights": (
        "resampling_wheel",
        thrun(take="w[index]"),
        TESTS["resampling_wheel"] - {BAD_INPUT["resampling_wheel"]},
    ),
    "wheel_systematic": (
        "resampling_wheel",
        SYSTEMATIC.format(
            name="resampling_wheel",
            normalise=" / w.sum()",
            pointers="(rng.random() + np.arange(n)) / n",
        ),
        {"test_wheel_count_variance", "test_wheel_random_start"},  # starts in particle 0's 1 / N
    ),
    "wheel_fixed_start": (  # Thrun's loop, always from particle 0 (issue 14)
        "resampling_wheel",
        thrun(start="1"),
        {"test_wheel_random_start"},
    ),
    "wheel_walk_from_position_0": (  # the contract's walk with its start u ignored
        "resampling_wheel",
        EXPONENTIAL_WHEEL.format(normalise=" / w.sum()", start="0.0 * rng.random()"),
        {"test_wheel_random_start"},
    ),
    "wheel_not_normalised": (
        "resampling_wheel",
        EXPONENTIAL_WHEEL.format(normalise="", start="rng.random()"),
        {"test_wheel_multinomial_counts"},
    ),
    "wheel_constant_stride": (  # steps of exactly max w: a biased stride
        "resampling_wheel",
        thrun(stride="top"),
        {"test_wheel_multinomial_counts", "test_wheel_count_variance"},
    ),
    # low_variance_resample
    "lv_n_random_numbers": (
        "low_variance_resample",
        SYSTEMATIC.format(
            name="low_variance_resample", normalise=" / w.sum()", pointers="rng.random(n)"
        ),
        {"test_lv_count_bounds", "test_lv_indices"},  # unsorted pointers: unsorted indices
    ),
    "lv_not_normalised": (
        "low_variance_resample",
        SYSTEMATIC.format(
            name="low_variance_resample", normalise="", pointers="(rng.random() + np.arange(n)) / n"
        ),
        {"test_lv_unbiased"},
    ),
    "lv_fixed_offset": (  # r = 1 / (2 N) every time: a biased offset
        "low_variance_resample",
        SYSTEMATIC.format(
            name="low_variance_resample",
            normalise=" / w.sum()",
            pointers="(0.5 + np.arange(n)) / n",
        ),
        {"test_lv_unbiased"},
    ),
    "lv_not_ascending": (
        "low_variance_resample",
        SYSTEMATIC.format(
            name="low_variance_resample",
            normalise=" / w.sum()",
            pointers="rng.permutation((rng.random() + np.arange(n)) / n)",
        ),
        {"test_lv_indices"},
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
    "pose_yaw_0_2pi": (
        "estimate_pose",
        POSE_TEMPLATE.format(
            xy="w @ p[:, :2]",
            yaw="np.arctan2(w @ np.sin(p[:, 2]), w @ np.cos(p[:, 2])) % (2 * np.pi)",
            result="np.array([x, y, yaw])",
        ),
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
        thrun(),
    ),
    "wheel_rng_choice": (
        "resampling_wheel",
        "def resampling_wheel(weights, rng):\n"
        "    w = np.asarray(weights, dtype=float)\n"
        + WEIGHTS_CHECK.replace("{{", "{").replace("}}", "}")
        + "\n    return rng.choice(len(w), size=len(w), p=w / w.sum())",
    ),
    "wheel_exponential_gaps": (
        "resampling_wheel",
        EXPONENTIAL_WHEEL.format(normalise=" / w.sum()", start="rng.random()"),
    ),
    "step_inline": ("particle_filter_step", step_variant()),
    "pose_loop": (
        "estimate_pose",
        """
        def estimate_pose(particles, weights):
            if len(particles) == 0 or len(weights) != len(particles):
                raise ValueError(f"need one weight per particle, found {len(weights)}")
            if min(weights) < 0 or sum(weights) <= 0 or not np.all(np.isfinite(particles)):
                raise ValueError("weights must be >= 0 with a positive sum, particles finite")
            if any(len(row) != 3 for row in particles):
                raise ValueError("particles must be poses (x, y, yaw)")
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


GROUPS = batch_variants(VARIANTS, EXERCISES)
"""The variants batched into notebooks: the step variants are self-contained."""


@pytest.fixture(scope="module")
def graded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, GradeResult]:
    """Variant name -> the grade of the notebook that holds it."""

    def cells(group: dict[str, str]) -> dict[str, str]:
        return {exercise: VARIANTS[name][1] for exercise, name in group.items()}

    return grade_batches(GROUPS, cells, notebook, NOTEBOOK, tmp_path_factory)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_each_variant_loses_exactly_its_tests(variant: str, graded: dict[str, GradeResult]) -> None:
    exercise, _, lost = VARIANTS[variant]
    assert_loses_exactly(graded[variant], exercise, lost, lambda t: POINTS.get(t, 1))
