"""The hidden tests of notebook 03 (motion models), graded end to end on minimal notebooks.

The bad-input tests (issue 14) ask for the ValueErrors the stubs' docstrings promise: the
templates below check their input as a careful student does; the two standalone wrong answers
(an Euler step, in place) do not, and lose their bad_input test too.

The reference scores full marks, stubs score 0, other correct implementations (written here the
way a student would, with ``v / omega`` and explicit branches) score full marks, and each wrong
answer a student would plausibly write, the seed lab's bugs among them, loses exactly the tests
of what it gets wrong. Each submission is a minimal notebook built with nbformat (the imports
and the three exercise cells, tagged so that grading identifies notebook 03), which is faithful
because grading takes the functions by name from the final namespace.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import nbformat
import pytest
from submissions import ReferenceAndStubs, code_cell, failed, grade

import solutions.motion_models as ref
from autograder.solve import solution_source
from labkit.exercises import exercises_in

NOTEBOOK = "03_motion_models"
NAMES = ("velocity_motion", "sample_motion_velocity", "sample_motion_odometry")
POINTS = {e.name: e.points for e in exercises_in(NOTEBOOK)}
REF = {name: solution_source(ref, name) for name in NAMES}

VM_TESTS = {
    "test_velocity_motion_arcs",
    "test_velocity_motion_straight",
    "test_velocity_motion_wrapped",
    "test_velocity_motion_backward_and_one_pose",
    "test_velocity_motion_bad_input",
}
SMV_TESTS = {
    "test_velocity_sampler_noiseless",
    "test_velocity_sampler_moments",
    "test_velocity_sampler_each_alpha",
    "test_velocity_sampler_rng",
    "test_velocity_sampler_bad_input",
}
SMO_TESTS = {
    "test_odometry_noiseless",
    "test_odometry_backward",
    "test_odometry_moments",
    "test_odometry_each_alpha",
    "test_odometry_rng",
    "test_odometry_bad_input",
}
VM_MODEL = VM_TESTS - {"test_velocity_motion_bad_input"}
SMV_MODEL = SMV_TESTS - {"test_velocity_sampler_bad_input"}
SMO_MODEL = SMO_TESTS - {"test_odometry_bad_input"}
"""The tests of what a function computes (the templates below check their input)."""
TESTS = {"velocity_motion": VM_TESTS, "sample_motion_velocity": SMV_TESTS}
TESTS["sample_motion_odometry"] = SMO_TESTS


# ----------------------------------------------------------------------------- notebooks
def minimal_notebook(**sources: str) -> nbformat.NotebookNode:
    """Imports, then the three exercise cells (the reference unless given by name)."""
    unknown = set(sources) - set(NAMES)
    assert not unknown, unknown
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        code_cell("import math\nimport numpy as np"),
        *(code_cell(sources.get(name, REF[name]), name) for name in NAMES),
    ]
    return nb


# ----------------------------------------------------------------------------- student code
WRAP = "(a + np.pi) % (2 * np.pi) - np.pi"

_VM = """
def velocity_motion(poses, v, omega, dt):
    p = np.array(poses, dtype=float)
    if p.shape[-1:] != (3,) or p.ndim > 2 or not np.all(np.isfinite(p)):
        raise ValueError(f"poses must be finite, of shape (3,) or (N, 3), found {{p.shape}}")
    if not (np.isfinite(v) and np.isfinite(omega) and dt >= 0):
        raise ValueError(f"v and omega must be finite and dt >= 0, found {{v}}, {{omega}}, {{dt}}")
    x, y, th = p[{col}0], p[{col}1], p[{col}2]
    v = {speed}
    if {straight}:
        nx = x + v * dt * np.{c}(th)
        ny = y + v * dt * np.{s}(th)
    else:
        r = v / omega
        nx = x - r * np.{arc_s}(th) + r * np.{arc_s}(th + omega * dt)
        ny = y + r * np.{arc_c}(th) - r * np.{arc_c}(th + omega * dt)
    a = th + omega * dt
    return np.stack([nx, ny, {wrap}], axis=-1)
"""


def vm(
    col: str = "..., ",
    speed: str = "v",
    straight: str = "abs(omega) < 1e-9",
    c: str = "cos",
    s: str = "sin",
    wrap: str = WRAP,
    arc_c: str | None = None,
    arc_s: str | None = None,
) -> str:
    """``velocity_motion`` as a student writes it: eq. 5.9 with a straight-line branch."""
    return _VM.format(
        col=col, speed=speed, straight=straight, c=c, s=s, wrap=wrap,
        arc_c=arc_c or c, arc_s=arc_s or s,
    )  # fmt: skip


VM_IN_PLACE = """
def velocity_motion(poses, v, omega, dt):
    p = np.asarray(poses, dtype=float)
    th = p[..., 2].copy()
    if abs(omega) < 1e-9:
        p[..., 0] += v * dt * np.cos(th)
        p[..., 1] += v * dt * np.sin(th)
    else:
        r = v / omega
        p[..., 0] += -r * np.sin(th) + r * np.sin(th + omega * dt)
        p[..., 1] += r * np.cos(th) - r * np.cos(th + omega * dt)
    p[..., 2] = (th + omega * dt + np.pi) % (2 * np.pi) - np.pi
    return p
"""

VM_EULER = """
def velocity_motion(poses, v, omega, dt):
    p = np.array(poses, dtype=float)
    th = p[..., 2]
    x = p[..., 0] + v * dt * np.cos(th)
    y = p[..., 1] + v * dt * np.sin(th)
    return np.stack([x, y, (th + omega * dt + np.pi) % (2 * np.pi) - np.pi], axis=-1)
"""

_SMV = """
def sample_motion_velocity(poses, v, omega, dt, alphas, rng):
    p = np.array(poses, dtype=float)
    rows = p.reshape(-1, 3)
    n = len(rows)
    if n == 0 or not np.all(np.isfinite(p)) or not (np.isfinite(v) and np.isfinite(omega)):
        raise ValueError("poses must be a non-empty finite particle set, v and omega finite")
    if dt < 0 or len(alphas) != 6 or min(alphas) < 0:
        raise ValueError(f"dt must be >= 0 and alphas six numbers >= 0, found {{dt}}, {{alphas}}")
    a1, a2, a3, a4, a5, a6 = alphas
    {gen}
    v_hat = {speed} + {normal}(0.0, {sd_v}, {size})
    w_hat = omega + {normal}(0.0, {sd_w}, {size})
    g_hat = {normal}(0.0, {sd_g}, {size})
    x, y, th = rows[:, 0], rows[:, 1], rows[:, 2]
    straight = np.abs(w_hat) < 1e-9
    w = np.where(straight, 1.0, w_hat)
    r = v_hat / w
    arc_x = x - r * np.sin(th) + r * np.sin(th + w * dt)
    arc_y = y + r * np.cos(th) - r * np.cos(th + w * dt)
    nx = np.where(straight, x + v_hat * dt * np.cos(th), arc_x)
    ny = np.where(straight, y + v_hat * dt * np.sin(th), arc_y)
    a = th + w_hat * dt + {gamma}
    return np.column_stack([nx, ny, {wrap}]).reshape(p.shape)
"""


def smv(
    gen: str = "",
    speed: str = "v",
    normal: str = "rng.normal",
    sd_v: str = "np.sqrt(a1 * v**2 + a2 * omega**2)",
    sd_w: str = "np.sqrt(a3 * v**2 + a4 * omega**2)",
    sd_g: str = "np.sqrt(a5 * v**2 + a6 * omega**2)",
    size: str = "n",
    gamma: str = "g_hat * dt",
    wrap: str = WRAP,
) -> str:
    """``sample_motion_velocity`` as a student writes it: table 5.3, then the arc."""
    return _SMV.format(
        gen=gen, speed=speed, normal=normal, sd_v=sd_v, sd_w=sd_w, sd_g=sd_g, size=size,
        gamma=gamma, wrap=wrap,
    )  # fmt: skip


_SMO = """
def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def sample_motion_odometry(poses, odom_prev, odom_now, alphas, rng):
    p = {copy}(poses, dtype=float)
    if p.shape[-1:] != (3,) or p.size == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"poses must be a non-empty finite (N, 3) set, found {{p.shape}}")
    for name, o in (("odom_prev", odom_prev), ("odom_now", odom_now)):
        if np.shape(o) != (3,) or not np.all(np.isfinite(o)):
            raise ValueError(f"{{name}} must be a finite pose (x, y, theta), found {{o}}")
    if len(alphas) != 4 or min(alphas) < 0:
        raise ValueError(f"alphas must be four numbers >= 0, found {{alphas}}")
    rows = p.reshape(-1, 3)
    n = len(rows)
    a1, a2, a3, a4 = alphas
    x0, y0, t0 = np.asarray(odom_prev, dtype=float)
    x1, y1, t1 = np.asarray(odom_now, dtype=float)
    dx, dy = x1 - x0, y1 - y0
    {decompose}
    {gen}
    r1 = rot1 - {normal}(0.0, {sd_r1}, n)
    tr = trans - {normal}(0.0, {sd_tr}, n)
    r2 = rot2 - {normal}(0.0, {sd_r2}, n)
    h = rows[:, 2] + r1
    {result}
    return out.reshape(p.shape)
"""

SMO_DECOMPOSE = """
    ahead = np.cos(t0) * dx + np.sin(t0) * dy
    left = -np.sin(t0) * dx + np.cos(t0) * dy
    trans = np.hypot(dx, dy)
    if trans < 1e-9:
        rot1 = 0.0
    elif ahead < 0:  # reversing
        rot1, trans = np.arctan2(-left, -ahead), -trans
    else:
        rot1 = np.arctan2(left, ahead)
    rot2 = wrap(t1 - t0 - rot1)
"""
BOOK_DECOMPOSE = """
    rot1 = wrap(np.arctan2(dy, dx) - t0)
    trans = np.sqrt(dx**2 + dy**2)
    rot2 = wrap(t1 - t0 - rot1)
"""
SEED_DECOMPOSE = """
    rot1 = 0.0
    trans = abs(np.sqrt(dx**2 + dy**2))
    rot2 = wrap(t1 - t0)
"""
SMO_RESULT = (
    "out = np.column_stack([rows[:, 0] + tr * np.cos(h), rows[:, 1] + tr * np.sin(h), {wrap}])"
)


def smo(
    copy: str = "np.array",
    decompose: str = SMO_DECOMPOSE,
    gen: str = "",
    normal: str = "rng.normal",
    sd_r1: str = "np.sqrt(a1 * rot1**2 + a2 * trans**2)",
    sd_tr: str = "np.sqrt(a3 * trans**2 + a4 * (rot1**2 + rot2**2))",
    sd_r2: str = "np.sqrt(a1 * rot2**2 + a2 * trans**2)",
    result: str = SMO_RESULT.format(wrap="wrap(h + r2)"),
) -> str:
    """``sample_motion_odometry`` as a student writes it: table 5.6 with reversing handled."""
    return _SMO.format(
        copy=copy, decompose=textwrap.indent(textwrap.dedent(decompose).strip(), "    ").strip(),
        gen=gen, normal=normal, sd_r1=sd_r1, sd_tr=sd_tr, sd_r2=sd_r2, result=result,
    )  # fmt: skip


SMO_IN_PLACE_RESULT = """
    out = rows
    out[:, 0] += tr * np.cos(h)
    out[:, 1] += tr * np.sin(h)
    out[:, 2] = wrap(h + r2)
""".strip()

# ----------------------------------------------------------------------------- the matrix
WRONG = {
    # velocity_motion
    "vm_division_by_zero": ("velocity_motion", vm(straight="False"),
                            {"test_velocity_motion_straight"}),
    "vm_only_exact_zero": ("velocity_motion", vm(straight="omega == 0"),
                           {"test_velocity_motion_straight"}),
    "vm_not_wrapped": ("velocity_motion", vm(wrap="a"), {"test_velocity_motion_wrapped"}),
    "vm_wrapped_in_degrees": ("velocity_motion", vm(wrap="(a + 180) % 360 - 180"),
                              {"test_velocity_motion_wrapped"}),
    "vm_seed_frame_mixup": ("velocity_motion", vm(c="sin", s="cos"),
                            VM_MODEL - {"test_velocity_motion_wrapped"}),
    "vm_arc_sin_cos_swap": ("velocity_motion", vm(arc_c="sin", arc_s="cos"),
                            {"test_velocity_motion_arcs",
                             "test_velocity_motion_backward_and_one_pose"}),
    "vm_seed_abs_speed": ("velocity_motion", vm(speed="abs(v)"),
                          {"test_velocity_motion_straight",
                           "test_velocity_motion_backward_and_one_pose"}),
    "vm_euler_step": ("velocity_motion", VM_EULER,
                      {"test_velocity_motion_arcs", "test_velocity_motion_backward_and_one_pose",
                       "test_velocity_motion_bad_input"}),
    "vm_many_poses_only": ("velocity_motion", vm(col=":, "),
                           {"test_velocity_motion_backward_and_one_pose"}),
    "vm_in_place": ("velocity_motion", VM_IN_PLACE, {"test_velocity_motion_backward_and_one_pose",
                                                      "test_velocity_motion_bad_input"}),
    # sample_motion_velocity
    "smv_std_not_variance": ("sample_motion_velocity",
                             smv(sd_v="a1 * v**2 + a2 * omega**2", sd_w="a3 * v**2 + a4 * omega**2",
                                 sd_g="a5 * v**2 + a6 * omega**2"),
                             {"test_velocity_sampler_moments", "test_velocity_sampler_each_alpha"}),
    "smv_seed_linear_std": ("sample_motion_velocity",
                            smv(sd_v="a1 * v + a2 * omega", sd_w="a3 * v + a4 * omega",
                                sd_g="a5 * v + a6 * omega"),
                            # rng.normal(0, -0.0) raises: it fails even without noise, backwards
                            SMV_MODEL - {"test_velocity_sampler_rng"}),
    "smv_alphas_column_wise": ("sample_motion_velocity",
                               smv(sd_v="np.sqrt(a1 * v**2 + a3 * omega**2)",
                                   sd_w="np.sqrt(a2 * v**2 + a4 * omega**2)"),
                               {"test_velocity_sampler_moments",
                                "test_velocity_sampler_each_alpha"}),
    "smv_no_final_rotation": ("sample_motion_velocity", smv(gamma="0.0"),
                              {"test_velocity_sampler_moments",
                               "test_velocity_sampler_each_alpha"}),
    "smv_mean_off": ("sample_motion_velocity",
                     smv(normal="(lambda mu, sd, n: rng.random(n) * sd)"),
                     {"test_velocity_sampler_moments", "test_velocity_sampler_each_alpha"}),
    "smv_seed_abs_speed": ("sample_motion_velocity", smv(speed="abs(v)"),
                           {"test_velocity_sampler_noiseless", "test_velocity_sampler_moments",
                            "test_velocity_sampler_each_alpha"}),
    "smv_not_wrapped": ("sample_motion_velocity", smv(wrap="a"),
                        {"test_velocity_sampler_noiseless"}),
    "smv_seed_recreated_generator": ("sample_motion_velocity",
                                     smv(gen="rng = np.random.default_rng(0)"),
                                     {"test_velocity_sampler_rng"}),
    "smv_global_np_random": ("sample_motion_velocity", smv(normal="np.random.normal"),
                             {"test_velocity_sampler_rng"}),
    "smv_ignores_rng": ("sample_motion_velocity", smv(gen="rng = np.random.default_rng()"),
                        {"test_velocity_sampler_rng"}),
    "smv_one_noise_for_all": ("sample_motion_velocity", smv(size="None"), SMV_MODEL - {
                              "test_velocity_sampler_noiseless"}),
    # sample_motion_odometry
    "smo_book_as_printed": ("sample_motion_odometry", smo(decompose=BOOK_DECOMPOSE),
                            {"test_odometry_backward"}),
    "smo_seed_model": ("sample_motion_odometry", smo(decompose=SEED_DECOMPOSE),
                       SMO_MODEL - {"test_odometry_rng"}),
    "smo_seed_frame_mixup": ("sample_motion_odometry",
                             smo(result="out = np.column_stack([rows[:, 0] + tr * np.sin(h), "
                                 "rows[:, 1] + tr * np.cos(h), wrap(h + r2)])"),
                             SMO_MODEL - {"test_odometry_rng"}),
    "smo_not_wrapped": ("sample_motion_odometry", smo(result=SMO_RESULT.format(wrap="h + r2")),
                        {"test_odometry_noiseless", "test_odometry_backward"}),
    "smo_std_not_variance": ("sample_motion_odometry",
                             smo(sd_r1="a1 * rot1**2 + a2 * trans**2",
                                 sd_tr="a3 * trans**2 + a4 * (rot1**2 + rot2**2)",
                                 sd_r2="a1 * rot2**2 + a2 * trans**2"),
                             {"test_odometry_backward", "test_odometry_moments",
                              "test_odometry_each_alpha"}),
    "smo_seed_linear_std": ("sample_motion_odometry",
                            smo(sd_r1="a1 * rot1 + a2 * trans",
                                sd_tr="a3 * trans + a4 * (rot1 + rot2)",
                                sd_r2="a1 * rot2 + a2 * trans"),
                            {"test_odometry_backward", "test_odometry_moments",
                             "test_odometry_each_alpha"}),
    "smo_alphas_2_3_swapped": ("sample_motion_odometry",
                               smo(sd_r1="np.sqrt(a1 * rot1**2 + a3 * trans**2)",
                                   sd_tr="np.sqrt(a2 * trans**2 + a4 * (rot1**2 + rot2**2))",
                                   sd_r2="np.sqrt(a1 * rot2**2 + a3 * trans**2)"),
                               {"test_odometry_moments", "test_odometry_each_alpha"}),
    "smo_seed_recreated_generator": ("sample_motion_odometry",
                                     smo(gen="rng = np.random.default_rng(0)"),
                                     {"test_odometry_rng"}),
    "smo_global_np_random": ("sample_motion_odometry", smo(normal="np.random.normal"),
                             {"test_odometry_rng"}),
    "smo_ignores_rng": ("sample_motion_odometry", smo(gen="rng = np.random.default_rng()"),
                        {"test_odometry_rng"}),
    "smo_in_place": ("sample_motion_odometry", smo(copy="np.asarray", result=SMO_IN_PLACE_RESULT),
                     {"test_odometry_noiseless", "test_odometry_backward"}),
    "smo_mean_off": ("sample_motion_odometry",  # noise with a mean: a biased offset
                     smo(normal="(lambda mu, sd, n: rng.random(n) * sd)"),
                     {"test_odometry_backward", "test_odometry_moments",
                      "test_odometry_each_alpha"}),
}  # fmt: skip

CORRECT = {
    "velocity_motion": vm(),
    "sample_motion_velocity": smv(),
    "sample_motion_odometry": smo(),
}


# ----------------------------------------------------------------------------- tests
class TestReferenceAndStubs(ReferenceAndStubs):
    NOTEBOOK, TESTS, MAX_TOTAL = NOTEBOOK, VM_TESTS | SMV_TESTS | SMO_TESTS, 13

    def reference(self) -> nbformat.NotebookNode:
        return minimal_notebook()

    def stubs(self) -> nbformat.NotebookNode:
        """The stubs, with a docstring as the notebook's have."""
        body = '    """To do."""\n    raise NotImplementedError'
        return minimal_notebook(
            **{e.name: f"def {e.name}{e.signature}:\n{body}" for e in exercises_in(NOTEBOOK)}
        )


def test_other_correct_implementations_score_full_marks(tmp_path: Path) -> None:
    result = grade(minimal_notebook(**CORRECT), tmp_path)
    assert failed(result) == set(), [(t.name, t.message) for t in result.tests if not t.passed]


@pytest.mark.parametrize("variant", sorted(WRONG))
def test_each_wrong_answer_loses_exactly_its_tests(variant: str, tmp_path: Path) -> None:
    name, source, lost = WRONG[variant]
    result = grade(minimal_notebook(**{name: source}), tmp_path)
    assert result.cell_errors == []
    assert failed(result) == lost, [(t.name, t.message) for t in result.tests if not t.passed]
    points = {t.name: t.max_points for t in result.tests}
    for exercise, (got, top) in result.by_exercise().items():
        lost_here = sum(points[t] for t in lost if t in TESTS[exercise])
        assert (got, top) == (POINTS[exercise] - lost_here, POINTS[exercise])
    for t in result.tests:  # short reasons that show one case, never the inputs in bulk
        assert len(t.message) <= 300 and "\n" not in t.message


def test_grading_is_deterministic(tmp_path: Path) -> None:
    nb = minimal_notebook(sample_motion_odometry=WRONG["smo_alphas_2_3_swapped"][1])
    first, second = grade(nb, tmp_path), grade(nb, tmp_path)
    assert first.tests == second.tests
    assert first.to_dict()["exercises"] == second.to_dict()["exercises"]
