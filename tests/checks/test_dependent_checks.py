"""A dependent exercise's check says first when a helper it calls fails its own checks.

Each namespace here is compiled from source with ``exec``, as a notebook's cells are: the
functions' ``__globals__`` is the namespace, and ``run_checks`` finds the helpers there. The
helper's own report, run on its own, is the oracle of the note's numbers.
"""

from __future__ import annotations

import dataclasses
import textwrap
from typing import Any

import numpy as np
import pytest

import solutions.grids_and_bresenham as ref01
import solutions.motion_models as ref03
import solutions.occupancy_mapping as ref02
import solutions.particle_filter as ref04
from labkit.checks import check, run_checks
from labkit.checks.core import CheckReport, HelperNote
from labkit.checks.dependencies import called_helpers, global_names
from labkit.exercises import CATALOGUE, get_exercise
from labkit.filtering import FilterParams

STEP = """
def particle_filter_step(particles, weights, odom_prev, odom_now, ips_pose, params, rng):
    if not isinstance(params, FilterParams):
        raise ValueError(f"params must be a FilterParams, found {params!r}")
    p, w = np.asarray(particles, dtype=float), np.asarray(weights, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
        raise ValueError(f"particles must be finite poses (N, 3), found shape {p.shape}")
    if w.shape != (len(p),) or not np.isfinite(w).all() or w.min() < 0 or w.sum() <= 0:
        raise ValueError(f"weights must be one per particle, >= 0, not all 0: {w}")
    for name, o in (("odom_prev", odom_prev), ("odom_now", odom_now), ("ips_pose", ips_pose)):
        if o is not None and (np.shape(o) != (3,) or not np.isfinite(o).all()):
            raise ValueError(f"{name} must be a finite pose (3,), found {o}")
    moved = sample_motion_odometry(particles, odom_prev, odom_now, params.alphas, rng)
    w = w / w.sum()
    if ips_pose is None:
        return moved, w
    with np.errstate(divide="ignore"):
        lw = np.log(w) + ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw)
    w = normalize_log_weights(lw)
    if effective_sample_size(w) < params.resample_threshold * len(w):
        resample = resampling_wheel if params.resampler == "wheel" else low_variance_resample
        moved = moved[resample(w, rng)]
        w = np.full(len(w), 1.0 / len(w))
    return moved, w
"""
IPS_SIGMA_NOT_SQUARED = """
def ips_likelihood(particles, ips_pose, sigma_xy, sigma_yaw):
    d = np.asarray(particles, dtype=float) - np.asarray(ips_pose, dtype=float)
    dyaw = np.mod(d[:, 2] + np.pi, 2 * np.pi) - np.pi
    return -(d[:, 0] ** 2 + d[:, 1] ** 2) / (2 * sigma_xy) - dyaw**2 / (2 * sigma_yaw)
"""
BUILD = """
def build_map(log, grid, params, beam_stride=1):
    if not isinstance(beam_stride, int) or beam_stride < 1:
        raise ValueError(f"beam_stride must be a positive integer, found {beam_stride!r}")
    if log.n_scans == 0:
        raise ValueError("the log has no scans")
    geo = log.scan_geometry
    n_kept, inc = len(range(0, geo.n_beams, beam_stride)), geo.angle_increment * beam_stride
    kept = dataclasses.replace(geo, angle_increment=inc, n_beams=n_kept)
    out = np.full(grid.shape, params.l_prior)
    for pose, ranges in zip(log.scan_pose, log.scan_ranges):
        out = integrate_scan(out, grid, pose, ranges[::beam_stride], kept, params)
    return out
"""


def namespace(source: str, **names: Any) -> dict[str, Any]:
    """A notebook's namespace: ``names`` (earlier cells), then ``source`` run in it."""
    ns: dict[str, Any] = {
        "np": np,
        "dataclasses": dataclasses,
        "FilterParams": FilterParams,
        **names,
    }
    exec(compile(textwrap.dedent(source), "<notebook cell>", "exec"), ns)
    return ns


def filter_namespace(ips_source: str = "", **names: Any) -> dict[str, Any]:
    helpers = {
        "sample_motion_odometry": ref03.sample_motion_odometry,
        "ips_likelihood": ref04.ips_likelihood,
        "normalize_log_weights": ref04.normalize_log_weights,
        "effective_sample_size": ref04.effective_sample_size,
        "resampling_wheel": ref04.resampling_wheel,
        "low_variance_resample": ref04.low_variance_resample,
    }
    return namespace(ips_source + STEP, **(helpers | names))


def helper_line(caller: str, helper: str, own: CheckReport) -> str:
    failed = sum(not r.passed for r in own.results)
    return (
        f"{caller} calls your {helper}, which fails {failed} of {len(own.results)} of its "
        f"checks: fix {helper} first (check({helper})); the results below may be caused by it."
    )


# --------------------------------------------------------------------------- the catalogue
def test_every_declared_helper_is_an_exercise_of_an_earlier_or_the_same_notebook() -> None:
    order = [e.name for e in CATALOGUE]
    for exercise in CATALOGUE:
        for helper in exercise.uses:
            assert get_exercise(helper).notebook <= exercise.notebook, (exercise.name, helper)
            assert order.index(helper) < order.index(exercise.name)


# ------------------------------------------------------------------------- the filter step
def test_a_wrong_ips_likelihood_is_named_first_in_the_step_report() -> None:
    ns = filter_namespace(IPS_SIGMA_NOT_SQUARED)
    own = run_checks(ns["ips_likelihood"])
    assert own.implemented and not own.passed
    report = run_checks(ns["particle_filter_step"])
    assert report.helpers == [
        HelperNote(
            "particle_filter_step",
            "ips_likelihood",
            True,
            sum(not r.passed for r in own.results),
            len(own.results),
        )
    ]
    text = str(report)
    assert text.splitlines()[0] == helper_line("particle_filter_step", "ips_likelihood", own)
    assert text.splitlines()[1].startswith("particle_filter_step: ")
    # the note comes on top; the step's own results are those of a run without it
    alone = run_checks(ns["particle_filter_step"], helpers=False)
    assert alone.helpers == [] and alone.results == report.results
    assert str(alone) == "\n".join(text.splitlines()[1:])


def test_right_helpers_add_nothing() -> None:
    ns = filter_namespace()
    report = run_checks(ns["particle_filter_step"])
    assert report.passed and report.helpers == []
    assert str(report).startswith("particle_filter_step: 6 of 6 checks pass. Well done!")


def test_a_wrong_helper_that_is_not_called_is_not_blamed() -> None:
    inline = STEP.replace("effective_sample_size(w)", "1.0 / np.sum(w**2)").replace(
        "ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw)",
        "ref.ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw)",
    )
    wrong_ess = "def effective_sample_size(weights):\n    return 0.0\n"
    ns = filter_namespace(IPS_SIGMA_NOT_SQUARED + wrong_ess, ref=ref04)
    exec(compile(textwrap.dedent(inline), "<notebook cell>", "exec"), ns)
    assert not run_checks(ns["ips_likelihood"]).passed
    assert not run_checks(ns["effective_sample_size"]).passed
    step = ns["particle_filter_step"]
    found = called_helpers(step, get_exercise("particle_filter_step").uses)
    assert "ips_likelihood" not in found and "effective_sample_size" not in found
    report = run_checks(step)
    assert report.helpers == [] and report.passed, str(report)


def test_a_helper_called_through_a_helper_cell_of_the_student_is_found() -> None:
    via = """
    def weigh(moved, ips_pose, params):
        return ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw)
    """
    step = STEP.replace(
        "ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw)",
        "weigh(moved, ips_pose, params)",
    )
    ns = namespace(
        IPS_SIGMA_NOT_SQUARED + textwrap.dedent(via) + step,
        **{k: v for k, v in filter_namespace().items() if k != "ips_likelihood"},
    )
    assert "ips_likelihood" in global_names(ns["particle_filter_step"])
    report = run_checks(ns["particle_filter_step"])
    assert [n.helper for n in report.helpers] == ["ips_likelihood"]


def test_the_helpers_run_quietly(capsys: pytest.CaptureFixture) -> None:
    noisy = IPS_SIGMA_NOT_SQUARED.replace("    d = ", "    print('debugging ips')\n    d = ")
    ns = filter_namespace(noisy)
    print(run_checks(ns["particle_filter_step"], helpers=False))  # the step's own checks
    alone = capsys.readouterr().out
    check(ns["particle_filter_step"])
    out = capsys.readouterr()
    assert "debugging ips" in alone  # the step calls it: its prints show, as they always did
    assert out.out.count("debugging ips") == alone.count("debugging ips")  # none from the helper
    assert out.err == ""
    report = out.out.split("debugging ips\n")[-1]  # printed after the step's own calls
    assert report.startswith("particle_filter_step calls your ips_likelihood, which fails")


# ------------------------------------------------------------------------------- mapping
HIT_FREE = """
def integrate_scan(logodds, grid, pose, ranges, geometry, params):
    # the hit cell gets l_free too: p_occ replaced by p_free
    return ref02.integrate_scan(
        logodds, grid, pose, ranges, geometry, dataclasses.replace(params, p_occ=params.p_free)
    )
"""


def test_build_map_over_a_wrong_integrate_scan_names_it_first() -> None:
    ns = namespace(HIT_FREE + BUILD, ref02=ref02)
    own = run_checks(ns["integrate_scan"])
    assert own.implemented and not own.passed
    report = run_checks(ns["build_map"])
    assert str(report).splitlines()[0] == helper_line("build_map", "integrate_scan", own)
    assert str(report).splitlines()[1].startswith("build_map: ")


def test_a_helper_under_another_name_is_checked_as_its_exercise() -> None:
    def my_tracer(logodds, grid, pose, ranges, geometry, params):
        return np.asarray(logodds, dtype=float).copy()  # forgets every beam

    ns = namespace(BUILD, integrate_scan=my_tracer)
    report = run_checks(ns["build_map"])
    assert [(n.helper, n.implemented) for n in report.helpers] == [("integrate_scan", True)]
    assert report.helpers[0].failed > 0


def test_a_stubbed_helper_is_not_taken_for_a_stubbed_caller() -> None:
    stub = "def integrate_scan(logodds, grid, pose, ranges, geometry, params):\n"
    ns = namespace(stub + "    raise NotImplementedError\n" + BUILD)
    report = run_checks(ns["build_map"])
    assert report.implemented and not report.passed
    lines = str(report).splitlines()
    assert lines[0] == (
        "build_map calls your integrate_scan, which is not implemented yet: fill in "
        "integrate_scan first (check(integrate_scan)); the results below may be caused by it."
    )
    assert lines[1].startswith("build_map: ") and "NotImplementedError" in str(report)
    alone = run_checks(ns["integrate_scan"])
    assert not alone.implemented and alone.helpers == []


def test_a_passing_caller_over_a_failing_helper_is_told_to_fix_it_too() -> None:
    src = """
    def integrate_scan(logodds, grid, pose, ranges, geometry, params):
        world_to_cell(pose[:2], (grid.origin_x, grid.origin_y), grid.resolution)  # not needed
        return ref02.integrate_scan(logodds, grid, pose, ranges, geometry, params)
    """
    wrong_w2c = "def world_to_cell(points, origin, resolution):\n    return np.zeros(2, int)\n"
    ns = namespace(wrong_w2c + textwrap.dedent(src), ref02=ref02, bresenham=ref01.bresenham)
    report = run_checks(ns["integrate_scan"])
    assert report.passed
    own = run_checks(ns["world_to_cell"])
    failed = sum(not r.passed for r in own.results)
    assert str(report).splitlines()[:2] == [
        f"integrate_scan calls your world_to_cell, which fails {failed} of {len(own.results)} "
        "of its checks: fix world_to_cell too (check(world_to_cell)).",
        f"integrate_scan: {len(report.results)} of {len(report.results)} checks pass. Well done!",
    ]
