"""The hidden tests of notebook 05 (lidar Monte Carlo localization), graded end to end.

The reference scores full marks (in the jail and in-process), stubs score 0, and each wrong
answer, written as a student would write it, loses exactly the tests of what it gets wrong (the
matrix ``WRONG``); faithful alternatives (the field by a hand search over the obstacles, the scan
model as a loop over the particles or over the beams, poses by rejection sampling, bins as a set
of tuples, the exact chi-square quantile, a step written with its helpers) keep full marks.
Every grading runs a minimal notebook built with nbformat: imports, the carry-over cell (the
functions ``solutions.lidar_localization`` imports from other notebooks' solutions), and one
tagged cell per exercise: a variant, or the reference (for ``mcl_step`` the step written with
its helpers, since the reference's cell brings its own copies of the helpers).

The templates check their input as a careful student does; a variant without input checks loses
its exercise's bad-input test too. Grading takes functions by name from the final namespace and
each hidden test calls only its own exercise's function (``mcl_step`` its helpers, with error
carried forward), so one notebook can hold one variant of every exercise at once: the variants
are batched into some two dozen notebooks (``GROUPS``). One file of some 900 lines because most of
it is that table of variants (student code as text), next to the notebooks it is graded in.
"""

from __future__ import annotations

import ast
import inspect

import nbformat
import pytest
from submissions import (
    ReferenceAndStubs,
    assert_loses_exactly,
    batch_variants,
    code_cell,
    grade_batches,
)

import solutions.lidar_localization as ref
from autograder.grade import GradeResult
from autograder.solve import solution_source
from labkit.exercises import exercises_in, get_exercise

NOTEBOOK = "05_lidar_localization"
EXERCISES = {e.name: e for e in exercises_in(NOTEBOOK)}
TESTS = {
    "likelihood_field": {
        "test_field_euclidean_metres",
        "test_field_cap",
        "test_field_threshold",
        "test_field_bad_input",
    },
    "scan_log_likelihood": {
        "test_scan_values",
        "test_scan_mount",
        "test_scan_no_hit",
        "test_scan_log_space",
        "test_scan_beams_and_power",
        "test_scan_off_map",
        "test_scan_bad_input",
    },
    "augmented_mcl_update": {
        "test_augmented_averages",
        "test_augmented_start",
        "test_augmented_bad_input",
    },
    "sample_free_poses": {
        "test_free_poses_inside",
        "test_free_poses_uniform",
        "test_free_poses_bad_input",
    },
    "kld_bin_count": {"test_kld_bins_distinct", "test_kld_bins_one_bin", "test_kld_bins_bad_input"},
    "kld_sample_size": {"test_kld_size_bound", "test_kld_size_clamp", "test_kld_size_bad_input"},
    "mcl_step": {
        "test_mcl_update_rule",
        "test_mcl_weights",
        "test_mcl_resampling_policy",
        "test_mcl_augmented",
        "test_mcl_kld",
        "test_mcl_posterior",
        "test_mcl_bad_input",
    },
}
BAD_INPUT = {ex: next(t for t in tests if t.endswith("_bad_input")) for ex, tests in TESTS.items()}
POINTS = {
    "test_field_euclidean_metres": 1.5,
    "test_scan_values": 2,
    "test_augmented_averages": 1,
    "test_free_poses_uniform": 1,
    "test_kld_bins_distinct": 1,
    "test_kld_size_bound": 1,
    "test_mcl_weights": 1,
}
"""Tests worth another number of points than 0.5."""


def carried_over() -> list[str]:
    """The functions solutions.lidar_localization imports from other notebooks' solutions."""
    names = []
    for node in ast.parse(inspect.getsource(ref)).body:
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("solutions."):
            names += [a.name for a in node.names]
    return names


CARRY_OVER = carried_over()


# ----------------------------------------------------------------------------- notebooks
IMPORTS = """
import math

import numpy as np
from scipy import ndimage, stats

from labkit.grid import GridSpec
from labkit.localization import MCLMap, MCLParams, MCLState, beam_indices
from labkit.scan import ScanGeometry
"""


def reference_source(name: str) -> str:
    """The reference's cell for ``name``, with postponed annotations as in the module."""
    return "from __future__ import annotations\n" + solution_source(ref, name)


def notebook(cells: dict[str, str]) -> nbformat.NotebookNode:
    """Imports, the carried-over functions, then one tagged cell per exercise."""
    carry = []
    for name in CARRY_OVER:
        module = __import__(f"solutions.{get_exercise(name).notebook[3:]}", fromlist=["_"])
        carry.append(solution_source(module, name))
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        code_cell(IMPORTS),
        code_cell("\n\n\n".join(carry), carry_over=CARRY_OVER),
        *(code_cell(src, name) for name, src in cells.items()),
    ]
    return nb


# ----------------------------------------------------------------------------- full marks, zero
class TestReferenceAndStubs(ReferenceAndStubs):
    NOTEBOOK, TESTS, MAX_TOTAL, FILE = NOTEBOOK, set().union(*TESTS.values()), 20, NOTEBOOK
    notebook, reference_cell = staticmethod(notebook), staticmethod(reference_source)


def test_the_carry_over_is_what_the_reference_imports() -> None:
    assert sorted(CARRY_OVER) == [
        "estimate_pose",
        "low_variance_resample",
        "sample_motion_odometry",
    ]


# ----------------------------------------------------------------------------- wrong answers
FIELD_TEMPLATE = """
def likelihood_field(occupancy, grid, max_dist=2.0, occupied_thresh=0.65):
    if not isinstance(grid, GridSpec):
        raise ValueError(f"grid must be a GridSpec, found {type(grid).__name__}")
    p = np.asarray(occupancy, dtype=float)
    if p.shape != grid.shape or not np.all(np.isfinite(p)) or p.min() < 0 or p.max() > 1:
        raise ValueError(f"occupancy must be probabilities of shape {grid.shape}, found {p.shape}")
    if not (math.isfinite(max_dist) and max_dist > 0):
        raise ValueError(f"max_dist must be a number > 0, found {max_dist!r}")
    if not 0 <= occupied_thresh < 1:
        raise ValueError(f"occupied_thresh must be in [0, 1), found {occupied_thresh!r}")
    obstacle = @OBSTACLE@
    @EMPTY@
    @DISTANCE@
    return @RESULT@
"""
EMPTY = """if not obstacle.any():
        return np.full(grid.shape, float(max_dist))"""
EDT = "d = ndimage.distance_transform_edt(~obstacle) * grid.resolution"
HAND_SEARCH = """d = np.full(grid.shape, np.inf)
    iy, ix = np.indices(grid.shape)
    for oy, ox in zip(*np.nonzero(obstacle)):
        d = np.minimum(d, np.hypot(ix - ox, iy - oy))
    d = d * grid.resolution"""
BFS4 = """from collections import deque
    steps = np.full(grid.shape, -1)
    queue = deque()
    for iy, ix in zip(*np.nonzero(obstacle)):
        steps[iy, ix] = 0
        queue.append((iy, ix))
    while queue:
        iy, ix = queue.popleft()
        for jy, jx in ((iy + 1, ix), (iy - 1, ix), (iy, ix + 1), (iy, ix - 1)):
            if 0 <= jy < grid.height and 0 <= jx < grid.width and steps[jy, jx] < 0:
                steps[jy, jx] = steps[iy, ix] + 1
                queue.append((jy, jx))
    d = steps * grid.resolution"""


def field_variant(
    obstacle: str = "p > occupied_thresh",
    distance: str = EDT,
    result: str = "np.minimum(d, max_dist)",
    empty: str = EMPTY,
) -> str:
    return (
        FIELD_TEMPLATE.replace("@OBSTACLE@", obstacle)
        .replace("@EMPTY@", empty)
        .replace("@DISTANCE@", distance)
        .replace("@RESULT@", result)
    )


SCAN_CHECKS = """
    p = np.asarray(particles, dtype=float)
    r = np.asarray(ranges, dtype=float)
    lp = np.asarray(laser_pose, dtype=float)
    f = np.asarray(field, dtype=float)
    for name, value, kind in (("geometry", geometry, ScanGeometry), ("grid", grid, GridSpec),
                              ("params", params, MCLParams)):
        if not isinstance(value, kind):
            raise ValueError(f"{name} must be a {kind.__name__}, found {type(value).__name__}")
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"particles must be a finite (N, 3) array, found shape {p.shape}")
    if r.shape != (geometry.n_beams,):
        raise ValueError(f"ranges must hold {geometry.n_beams} readings, found {r.shape}")
    if lp.shape != (3,) or not np.all(np.isfinite(lp)):
        raise ValueError(f"laser_pose must be a finite pose, found {laser_pose!r}")
    if f.shape != grid.shape or not np.all(np.isfinite(f)) or f.min() < 0:
        raise ValueError(f"field must be distances >= 0 of shape {grid.shape}, found {f.shape}")
"""
SCAN_TEMPLATE = """
def scan_log_likelihood(particles, ranges, geometry, laser_pose, field, grid, params):
SCAN_CHECKS
    angles = geometry.angles()
    total = np.zeros(len(p))
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    sigma = params.sigma_hit
    for b in @BEAMS@:
        rb = r[b]
        if not (@HIT@):
            continue
        bx = @BX@
        by = @BY@
        ex = @EX@
        ey = @EY@
        ix = @IX@
        iy = @IY@
        inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
        d = np.full(len(p), params.max_dist)
        d[inside] = @LOOKUP@
        like = params.z_hit * @DENSITY@ + params.z_rand / geometry.range_max
        total += np.log(like)
    return @RESULT@
""".replace("SCAN_CHECKS", SCAN_CHECKS.strip("\n"))
SCAN_DEFAULTS = {
    "BEAMS": "beam_indices(geometry.n_beams, params.max_beams)",
    "HIT": "np.isfinite(rb) and geometry.range_min <= rb < geometry.range_max",
    "BX": "lp[0] + rb * np.cos(lp[2] + angles[b])",
    "BY": "lp[1] + rb * np.sin(lp[2] + angles[b])",
    "EX": "p[:, 0] + c * bx - s * by",
    "EY": "p[:, 1] + s * bx + c * by",
    "IX": "np.floor((ex - grid.origin_x) / grid.resolution).astype(int)",
    "IY": "np.floor((ey - grid.origin_y) / grid.resolution).astype(int)",
    "LOOKUP": "f[iy[inside], ix[inside]]",
    "DENSITY": "np.exp(-(d**2) / (2 * sigma**2)) / (sigma * np.sqrt(2 * np.pi))",
    "RESULT": "params.likelihood_power * total",
}


def scan_variant(**slots: str) -> str:
    source = SCAN_TEMPLATE
    for key, default in SCAN_DEFAULTS.items():
        source = source.replace(f"@{key}@", slots.get(key, default))
    return source


SCAN_PER_PARTICLE = """
def scan_log_likelihood(particles, ranges, geometry, laser_pose, field, grid, params):
SCAN_CHECKS
    angles = geometry.angles()
    sigma = params.sigma_hit
    out = []
    for x, y, theta in p:
        total = 0.0
        for b in beam_indices(geometry.n_beams, params.max_beams):
            rb = r[b]
            if not (math.isfinite(rb) and geometry.range_min <= rb < geometry.range_max):
                continue
            lx = lp[0] + rb * math.cos(lp[2] + angles[b])
            ly = lp[1] + rb * math.sin(lp[2] + angles[b])
            ex = x + math.cos(theta) * lx - math.sin(theta) * ly
            ey = y + math.sin(theta) * lx + math.cos(theta) * ly
            ix = math.floor((ex - grid.origin_x) / grid.resolution)
            iy = math.floor((ey - grid.origin_y) / grid.resolution)
            inside = 0 <= ix < grid.width and 0 <= iy < grid.height
            d = f[iy, ix] if inside else params.max_dist
            hit = math.exp(-d * d / (2 * sigma * sigma)) / (sigma * math.sqrt(2 * math.pi))
            total += math.log(params.z_hit * hit + params.z_rand / geometry.range_max)
        out.append(params.likelihood_power * total)
    return np.array(out)
""".replace("SCAN_CHECKS", SCAN_CHECKS.strip("\n"))

AUGMENTED_TEMPLATE = """
def augmented_mcl_update(w_slow, w_fast, w_avg, alpha_slow, alpha_fast):
    for name, v in (("w_slow", w_slow), ("w_fast", w_fast), ("w_avg", w_avg)):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, found {v!r}")
    if not 0 < alpha_slow < alpha_fast <= 1:
        raise ValueError(
            f"need 0 < alpha_slow < alpha_fast <= 1, found alpha_slow={alpha_slow!r}, "
            f"alpha_fast={alpha_fast!r}"
        )
    slow = @SLOW@
    fast = @FAST@
    p_random = @P_RANDOM@
    return slow, fast, p_random
"""


def augmented_variant(
    slow: str = "w_avg if w_slow == 0 else w_slow + alpha_slow * (w_avg - w_slow)",
    fast: str = "w_avg if w_fast == 0 else w_fast + alpha_fast * (w_avg - w_fast)",
    p_random: str = "max(0.0, 1.0 - fast / slow) if slow > 0 else 0.0",
) -> str:
    return (
        AUGMENTED_TEMPLATE.replace("@SLOW@", slow)
        .replace("@FAST@", fast)
        .replace("@P_RANDOM@", p_random)
    )


FREE_CHECKS = """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be an integer >= 0, found {n!r}")
    mask = np.asarray(free)
    if mask.dtype != bool or mask.shape != grid.shape or not mask.any():
        raise ValueError(f"free must be a boolean mask of shape {grid.shape} with a free cell")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy Generator, found {type(rng).__name__}")
"""
FREE_TEMPLATE = """
def sample_free_poses(n, free, grid, rng):
FREE_CHECKS
    iy, ix = np.nonzero(mask)
    k = rng.integers(len(ix), size=n)
    u = @U@
    x = @X@
    y = @Y@
    theta = @THETA@
    return np.column_stack([x, y, theta])
""".replace("FREE_CHECKS", FREE_CHECKS.strip("\n"))


def free_variant(
    u: str = "rng.random((n, 3))",
    x: str = "grid.origin_x + (ix[k] + u[:, 0]) * grid.resolution",
    y: str = "grid.origin_y + (iy[k] + u[:, 1]) * grid.resolution",
    theta: str = "(u[:, 2] - 0.5) * 2 * np.pi",
) -> str:
    return (
        FREE_TEMPLATE.replace("@U@", u)
        .replace("@X@", x)
        .replace("@Y@", y)
        .replace("@THETA@", theta)
    )


FREE_REJECTION = """
def sample_free_poses(n, free, grid, rng):
FREE_CHECKS
    out = np.empty((0, 3))
    while len(out) < n:  # uniform over the map's box; keep the poses that land in free cells
        m = 2 * (n - len(out)) + 10
        x = grid.origin_x + rng.random(m) * grid.width * grid.resolution
        y = grid.origin_y + rng.random(m) * grid.height * grid.resolution
        ix = np.floor((x - grid.origin_x) / grid.resolution).astype(int)
        iy = np.floor((y - grid.origin_y) / grid.resolution).astype(int)
        keep = mask[np.minimum(iy, grid.height - 1), np.minimum(ix, grid.width - 1)]
        theta = rng.uniform(-np.pi, np.pi, m)
        out = np.vstack([out, np.column_stack([x, y, theta])[keep]])
    return out[:n]
""".replace("FREE_CHECKS", FREE_CHECKS.strip("\n"))

BINS_TEMPLATE = """
def kld_bin_count(particles, bin_size):
    p = np.asarray(particles, dtype=float)
    b = np.asarray(bin_size, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"particles must be a finite (N, 3) array, found shape {p.shape}")
    if b.shape != (3,) or not np.all(np.isfinite(b)) or b.min() <= 0:
        raise ValueError(f"bin_size must be 3 finite numbers > 0, found {bin_size!r}")
    cells = @CELLS@
    return @COUNT@
"""


def bins_variant(
    cells: str = "np.floor(p / b).astype(np.int64)", count: str = "len(np.unique(cells, axis=0))"
) -> str:
    return BINS_TEMPLATE.replace("@CELLS@", cells).replace("@COUNT@", count)


SIZE_TEMPLATE = """
def kld_sample_size(k, kld_err, kld_z, min_particles, max_particles):
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise ValueError(f"k must be an integer >= 0, found {k!r}")
    if not (math.isfinite(kld_err) and kld_err > 0):
        raise ValueError(f"kld_err must be a number > 0, found {kld_err!r}")
    if not 0.5 < kld_z < 1:
        raise ValueError(f"kld_z must be in (0.5, 1), found {kld_z!r}")
    if not (isinstance(min_particles, int) and isinstance(max_particles, int)
            and 1 <= min_particles <= max_particles):
        raise ValueError(
            f"need 1 <= min_particles <= max_particles, found {min_particles!r}, {max_particles!r}"
        )
    @SMALL@
    z = @Z@
    b = 2 / (9 * (@DOF@))
    n = @N@
    return @RESULT@
"""


def size_variant(
    small: str = "if k <= 1:\n        return min_particles",
    z: str = "stats.norm.ppf(kld_z)",
    dof: str = "k - 1",
    n: str = "math.ceil((@DOF@) / (2 * kld_err) * (1 - b + math.sqrt(b) * z) ** 3)",
    result: str = "int(min(max(n, min_particles), max_particles))",
) -> str:
    source = SIZE_TEMPLATE.replace("@SMALL@", small).replace("@Z@", z).replace("@N@", n)
    return source.replace("@RESULT@", result).replace("@DOF@", dof)


STEP_TEMPLATE = """
def mcl_step(state, odom_now, ranges, geometry, laser_pose, mcl_map, params, rng):
    for name, value, kind in (("state", state, MCLState), ("geometry", geometry, ScanGeometry),
                              ("mcl_map", mcl_map, MCLMap), ("params", params, MCLParams),
                              ("rng", rng, np.random.Generator)):
        if not isinstance(value, kind):
            raise ValueError(f"{name} must be a {kind.__name__}, found {type(value).__name__}")
    odom, r, lp = (np.asarray(a, dtype=float) for a in (odom_now, ranges, laser_pose))
    for name, pose in (("odom_now", odom), ("laser_pose", lp)):
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise ValueError(f"{name} must be a finite pose (x, y, theta), found {pose.tolist()}")
    if r.shape != (geometry.n_beams,):
        raise ValueError(f"ranges must hold {geometry.n_beams} readings, found {r.shape}")
    dx, dy = odom[:2] - state.odom[:2]
    turn = @TURN@
    moved_enough = math.hypot(dx, dy) >= params.update_min_d or turn >= params.update_min_a
    if @WAIT@:
        return state
    moved = sample_motion_odometry(state.particles, state.odom, odom, params.alphas, @RNG@)
    ll = scan_log_likelihood(moved, r, geometry, lp, mcl_map.distance, mcl_map.grid, params)
    with np.errstate(divide="ignore"):
        log_prior = np.log(state.weights)
    @WEIGHTS@
    used = r[beam_indices(geometry.n_beams, params.max_beams)]
    m = int(np.sum(np.isfinite(used) & (used >= geometry.range_min) & (used < geometry.range_max)))
    w_slow, w_fast, p_random = state.w_slow, state.w_fast, 0.0
    if m:
        w_avg = float(np.sum(np.exp(log_prior + ll / (params.likelihood_power * m))))
        w_slow, w_fast, p_random = augmented_mcl_update(
            w_slow, w_fast, w_avg, params.alpha_slow, params.alpha_fast
        )
    @AUGMENTED@
    n, updates = len(w), state.updates_since_resample + 1
    if @KEEP@:
        return MCLState(moved, w, odom, False, updates, w_slow, w_fast)
    if @KLD@:
        candidates = moved[rng.choice(n, size=params.max_particles, p=w)]
        inject(candidates, p_random, mcl_map, rng)
        size = params.min_particles
        while True:
            k = kld_bin_count(candidates[:size], params.kld_bin)
            need = kld_sample_size(
                k, params.kld_err, params.kld_z, params.min_particles, params.max_particles
            )
            if need <= size:
                break
            size = need
        particles = candidates[:size]
    else:
        particles = moved[low_variance_resample(w, rng)]
        inject(particles, p_random, mcl_map, rng)
    return MCLState(particles, np.full(len(particles), 1 / len(particles)), odom, False, 0,
                    w_slow, w_fast)


def inject(particles, p_random, mcl_map, rng):
    if p_random > 0:
        slots = rng.random(len(particles)) < p_random
        if slots.any():
            particles[slots] = sample_free_poses(
                int(slots.sum()), mcl_map.free, mcl_map.grid, rng
            )
"""
STEP_DEFAULTS = {
    "TURN": "abs((odom[2] - state.odom[2] + np.pi) % (2 * np.pi) - np.pi)",
    "WAIT": "not (state.force_update or moved_enough)",
    "RNG": "rng",
    "WEIGHTS": "log_w = log_prior + ll\n    w = np.exp(log_w - log_w.max())\n    w = w / w.sum()",
    "AUGMENTED": "p_random = p_random if params.augmented else 0.0",
    "KEEP": "updates < params.resample_interval "
    "or 1 / np.sum(w**2) >= params.resample_threshold * n",
    "KLD": "params.kld",
}


def step_variant(**slots: str) -> str:
    source = STEP_TEMPLATE
    for key, default in STEP_DEFAULTS.items():
        source = source.replace(f"@{key}@", slots.get(key, default))
    return source


FILLERS = {name: reference_source(name) for name in EXERCISES} | {"mcl_step": step_variant()}
"""The cell of each exercise in a notebook where it has no variant: the reference, and for
``mcl_step`` the step written with its helpers (the reference's cell redefines them)."""

WRONG = {
    # likelihood_field
    "field_in_cells": (
        "likelihood_field",
        field_variant(distance="d = ndimage.distance_transform_edt(~obstacle)"),
        {"test_field_euclidean_metres"},
    ),
    "field_bfs_4_connected": (
        "likelihood_field",
        field_variant(distance=BFS4),
        {"test_field_euclidean_metres"},
    ),
    "field_not_capped": ("likelihood_field", field_variant(result="d"), {"test_field_cap"}),
    "field_empty_map_forgotten": (
        "likelihood_field",
        field_variant(empty="pass"),
        {"test_field_cap"},
    ),
    "field_unknown_is_obstacle": (
        "likelihood_field",
        field_variant(obstacle="p >= 0.5"),
        {"test_field_threshold"},
    ),
    "field_fixed_threshold": (
        "likelihood_field",
        field_variant(obstacle="p > 0.65"),
        {"test_field_threshold"},
    ),
    "field_width_height": (
        "likelihood_field",
        field_variant(result="np.minimum(d, max_dist).T"),
        TESTS["likelihood_field"] - {BAD_INPUT["likelihood_field"]},
    ),
    "field_unchecked": (
        "likelihood_field",
        "def likelihood_field(occupancy, grid, max_dist=2.0, occupied_thresh=0.65):\n"
        "    obstacle = np.asarray(occupancy) > occupied_thresh\n"
        "    if not obstacle.any():\n"
        "        return np.full(grid.shape, float(max_dist))\n"
        "    d = ndimage.distance_transform_edt(~obstacle) * grid.resolution\n"
        "    return np.minimum(d, max_dist)",
        {"test_field_bad_input"},
    ),
    # scan_log_likelihood
    "scan_sigma_squared_normaliser": (
        "scan_log_likelihood",
        scan_variant(DENSITY="np.exp(-(d**2) / (2 * sigma**2)) / (sigma**2 * np.sqrt(2 * np.pi))"),
        {"test_scan_values"},
    ),
    "scan_sigma_in_exponent": (
        "scan_log_likelihood",
        scan_variant(DENSITY="np.exp(-(d**2) / (2 * sigma)) / (sigma * np.sqrt(2 * np.pi))"),
        {"test_scan_values"},
    ),
    "scan_no_normaliser": (  # AMCL's own code
        "scan_log_likelihood",
        scan_variant(DENSITY="np.exp(-(d**2) / (2 * sigma**2))"),
        {"test_scan_values"},
    ),
    "scan_rows_and_columns_swapped": (
        "scan_log_likelihood",
        scan_variant(LOOKUP="f[ix[inside], iy[inside]]"),
        {"test_scan_values"},
    ),
    "scan_likelihood_not_log": (
        "scan_log_likelihood",
        scan_variant(RESULT="np.exp(params.likelihood_power * total)"),
        {
            "test_scan_values",
            "test_scan_no_hit",
            "test_scan_log_space",
            "test_scan_beams_and_power",
        },
    ),
    "scan_product_then_log": (  # log(prod p): the product underflows for 60 far beams
        "scan_log_likelihood",
        scan_variant(RESULT="params.likelihood_power * np.log(np.exp(total))"),
        {"test_scan_log_space"},
    ),
    "scan_mount_forgotten": (
        "scan_log_likelihood",
        scan_variant(BX="rb * np.cos(angles[b])", BY="rb * np.sin(angles[b])"),
        {"test_scan_mount"},
    ),
    "scan_mount_not_turned": (
        "scan_log_likelihood",
        scan_variant(
            BX="rb * np.cos(lp[2] + angles[b])",
            BY="rb * np.sin(lp[2] + angles[b])",
            EX="p[:, 0] + lp[0] + c * bx - s * by",
            EY="p[:, 1] + lp[1] + s * bx + c * by",
        ),
        {"test_scan_mount"},
    ),
    "scan_max_range_is_a_hit": (
        "scan_log_likelihood",
        scan_variant(HIT="np.isfinite(rb) and geometry.range_min <= rb <= geometry.range_max"),
        {"test_scan_no_hit"},
    ),
    "scan_every_beam": (
        "scan_log_likelihood",
        scan_variant(BEAMS="range(geometry.n_beams)"),
        {"test_scan_beams_and_power"},
    ),
    "scan_power_ignored": (
        "scan_log_likelihood",
        scan_variant(RESULT="total"),
        {"test_scan_beams_and_power"},
    ),
    "scan_clipped_to_the_border": (
        "scan_log_likelihood",
        scan_variant(
            IX="np.clip(np.floor((ex - grid.origin_x) / grid.resolution), 0, grid.width - 1)"
            ".astype(int)",
            IY="np.clip(np.floor((ey - grid.origin_y) / grid.resolution), 0, grid.height - 1)"
            ".astype(int)",
        ),
        {"test_scan_off_map"},
    ),
    "scan_int_truncation": (
        "scan_log_likelihood",
        scan_variant(
            IX="((ex - grid.origin_x) / grid.resolution).astype(int)",
            IY="((ey - grid.origin_y) / grid.resolution).astype(int)",
        ),
        {"test_scan_off_map"},
    ),
    # augmented_mcl_update
    "augmented_rates_swapped": (
        "augmented_mcl_update",
        augmented_variant(
            slow="w_avg if w_slow == 0 else w_slow + alpha_fast * (w_avg - w_slow)",
            fast="w_avg if w_fast == 0 else w_fast + alpha_slow * (w_avg - w_fast)",
        ),
        {"test_augmented_averages"},
    ),
    "augmented_ratio_inverted": (
        "augmented_mcl_update",
        augmented_variant(p_random="max(0.0, 1.0 - slow / fast) if fast > 0 else 0.0"),
        {"test_augmented_averages"},
    ),
    "augmented_not_clamped": (
        "augmented_mcl_update",
        augmented_variant(p_random="1.0 - fast / slow if slow > 0 else 0.0"),
        {"test_augmented_averages"},
    ),
    "augmented_old_averages": (
        "augmented_mcl_update",
        augmented_variant(p_random="max(0.0, 1.0 - w_fast / w_slow) if w_slow > 0 else 0.0"),
        {"test_augmented_averages"},
    ),
    "augmented_started_from_zero": (
        "augmented_mcl_update",
        augmented_variant(
            slow="w_slow + alpha_slow * (w_avg - w_slow)",
            fast="w_fast + alpha_fast * (w_avg - w_fast)",
        ),
        {"test_augmented_start"},
    ),
    # sample_free_poses
    "free_rows_swapped": (
        "sample_free_poses",
        free_variant(
            x="grid.origin_x + (iy[k] + u[:, 0]) * grid.resolution",
            y="grid.origin_y + (ix[k] + u[:, 1]) * grid.resolution",
        ),
        {"test_free_poses_inside"},
    ),
    "free_origin_forgotten": (
        "sample_free_poses",
        free_variant(
            x="(ix[k] + u[:, 0]) * grid.resolution", y="(iy[k] + u[:, 1]) * grid.resolution"
        ),
        {"test_free_poses_inside"},
    ),
    "free_heading_0_2pi": (
        "sample_free_poses",
        free_variant(theta="2 * np.pi * u[:, 2]"),
        {"test_free_poses_inside"},
    ),
    "free_cell_centres": (
        "sample_free_poses",
        free_variant(
            x="grid.origin_x + (ix[k] + 0.5) * grid.resolution",
            y="grid.origin_y + (iy[k] + 0.5) * grid.resolution",
        ),
        {"test_free_poses_uniform"},
    ),
    "free_x_and_y_one_draw": (
        "sample_free_poses",
        free_variant(y="grid.origin_y + (iy[k] + u[:, 0]) * grid.resolution"),
        {"test_free_poses_uniform"},
    ),
    "free_global_random": (
        "sample_free_poses",
        free_variant(u="np.random.random((n, 3))"),
        {"test_free_poses_uniform"},
    ),
    # kld_bin_count
    "bins_over_particles": (
        "kld_bin_count",
        bins_variant(count="len(cells)"),
        {"test_kld_bins_distinct", "test_kld_bins_one_bin"},
    ),
    "bins_int_truncation": (
        "kld_bin_count",
        bins_variant(cells="(p / b).astype(np.int64)"),
        {"test_kld_bins_distinct"},
    ),
    "bins_heading_ignored": (
        "kld_bin_count",
        bins_variant(cells="np.floor(p[:, :2] / b[:2]).astype(np.int64)"),
        {"test_kld_bins_distinct"},
    ),
    "bins_unique_numbers": (
        "kld_bin_count",
        bins_variant(count="len(np.unique(cells))"),
        {"test_kld_bins_distinct", "test_kld_bins_one_bin"},
    ),
    # kld_sample_size
    "size_amcl_z": ("kld_sample_size", size_variant(z="kld_z"), {"test_kld_size_bound"}),
    "size_rounded_down": (
        "kld_sample_size",
        size_variant(n="math.floor((k - 1) / (2 * kld_err) * (1 - b + math.sqrt(b) * z) ** 3)"),
        {"test_kld_size_bound"},
    ),
    "size_k_degrees": ("kld_sample_size", size_variant(dof="k"), {"test_kld_size_bound"}),
    "size_not_clamped": ("kld_sample_size", size_variant(result="int(n)"), {"test_kld_size_clamp"}),
    "size_small_k_divides_by_zero": (
        "kld_sample_size",
        size_variant(small="pass"),
        {"test_kld_size_clamp"},
    ),
    # mcl_step
    "step_always_updates": ("mcl_step", step_variant(WAIT="False"), {"test_mcl_update_rule"}),
    "step_turn_not_wrapped": (
        "mcl_step",
        step_variant(TURN="abs(odom[2] - state.odom[2])"),
        {"test_mcl_update_rule"},
    ),
    "step_old_weights_forgotten": (
        "mcl_step",
        step_variant(
            WEIGHTS="log_w = ll\n    w = np.exp(log_w - log_w.max())\n    w = w / w.sum()"
        ),
        {"test_mcl_weights"},
    ),
    "step_linear_space": (
        "mcl_step",
        step_variant(WEIGHTS="w = state.weights * np.exp(ll)\n    w = w / w.sum()"),
        {"test_mcl_weights"},
    ),
    "step_resamples_always": (
        "mcl_step",
        step_variant(KEEP="False"),
        {"test_mcl_weights", "test_mcl_resampling_policy", "test_mcl_augmented"},
    ),
    "step_never_resamples": (
        "mcl_step",
        step_variant(KEEP="True"),
        {"test_mcl_resampling_policy", "test_mcl_augmented", "test_mcl_kld"},
    ),
    "step_injects_without_augmented": (
        "mcl_step",
        step_variant(AUGMENTED="pass"),
        {"test_mcl_augmented"},
    ),
    "step_kld_ignored": ("mcl_step", step_variant(KLD="False"), {"test_mcl_kld"}),
    "step_global_random": (
        "mcl_step",
        step_variant(RNG="np.random.default_rng()"),
        {"test_mcl_posterior"},
    ),
}

CORRECT = {
    "field_hand_search": ("likelihood_field", field_variant(distance=HAND_SEARCH)),
    "field_edt_sampling": (
        "likelihood_field",
        field_variant(
            distance="d = ndimage.distance_transform_edt(~obstacle, sampling=grid.resolution)"
        ),
    ),
    "scan_per_beam_over_particles": ("scan_log_likelihood", scan_variant()),
    "scan_per_particle_loop": ("scan_log_likelihood", SCAN_PER_PARTICLE),
    "augmented_template": ("augmented_mcl_update", augmented_variant()),
    "free_template": ("sample_free_poses", free_variant()),
    "free_rejection_sampling": ("sample_free_poses", FREE_REJECTION),
    "bins_set_of_tuples": (
        "kld_bin_count",
        bins_variant(count="len({tuple(row) for row in cells.tolist()})"),
    ),
    "size_exact_chi_square": (
        "kld_sample_size",
        size_variant(n="math.ceil(stats.chi2.ppf(kld_z, k - 1) / (2 * kld_err))"),
    ),
    "size_template": ("kld_sample_size", size_variant()),
    "step_with_helpers": ("mcl_step", step_variant()),
}

VARIANTS = {**WRONG, **{name: (ex, src, set()) for name, (ex, src) in CORRECT.items()}}
"""Every variant: (exercise, source, the tests it must fail); correct ones fail none."""


GROUPS = batch_variants(VARIANTS, EXERCISES, alone={"mcl_step"})
"""The variants batched into notebooks. Those of ``mcl_step`` get notebooks of their own, whose
helpers are right: a helper can be so wrong (a likelihood of e^(10^23)) that no step can work on
top of it, and error carried forward through helpers is tested in ``test_carry_forward.py``."""


@pytest.fixture(scope="module")
def graded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, GradeResult]:
    """Variant name -> the grade of the notebook that holds it (other exercises: FILLERS)."""

    def cells(group: dict[str, str]) -> dict[str, str]:
        return {ex: VARIANTS[group[ex]][1] if ex in group else FILLERS[ex] for ex in EXERCISES}

    return grade_batches(GROUPS, cells, notebook, NOTEBOOK, tmp_path_factory)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_each_variant_loses_exactly_its_tests(variant: str, graded: dict[str, GradeResult]) -> None:
    exercise, _, lost = VARIANTS[variant]
    assert_loses_exactly(graded[variant], exercise, lost, lambda t: POINTS.get(t, 0.5))
