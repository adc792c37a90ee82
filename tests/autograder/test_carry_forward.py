"""The compositions of error carried forward (:mod:`autograder.carry_forward`).

With the reference's helpers a composition must return what the reference solution returns
(the reference is the oracle: it is written independently, vectorised, without the helpers);
with a student's helpers it must use them, with the same random stream the student's own
dependent function would use.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import solutions.motion_models as motion_ref
import solutions.occupancy_mapping as mapping_ref
import solutions.particle_filter as pf_ref
from autograder import carry_forward as cf
from autograder.plugin import Student
from labkit.filtering import FilterParams
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

REF = cf.reference_helpers()


def _cloud(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-math.pi, math.pi, n)]
    )


@pytest.mark.parametrize("seed", range(6))
def test_ips_likelihood_composition_is_the_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = _cloud(rng, 50)
    z = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-7, 7)])
    got = cf.ips_likelihood(REF, p, z, 0.3, 0.2)
    want = pf_ref.ips_likelihood(p, z, 0.3, 0.2)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(
    ("resampler", "threshold", "with_reading"),
    [
        ("low_variance", 0.5, True),
        ("wheel", 1.0, True),
        ("wheel", 0.05, True),
        ("wheel", 1.0, False),
    ],
)
def test_filter_step_composition_is_the_reference(
    resampler: str, threshold: float, with_reading: bool
) -> None:
    rng = np.random.default_rng(11)
    params = FilterParams(resampler=resampler, resample_threshold=threshold)
    for seed in range(20):
        p0 = _cloud(rng, 40)
        w0 = rng.dirichlet(np.full(40, 3.0))
        prev, now = np.array([0.0, 0.0, 0.1]), np.array([0.3, 0.05, 0.4])
        z = np.array([0.5, 0.2, 0.3]) if with_reading else None
        got = cf.particle_filter_step(
            REF, p0, w0, prev, now, z, params, np.random.default_rng(seed)
        )
        want = pf_ref.particle_filter_step(
            p0, w0, prev, now, z, params, np.random.default_rng(seed)
        )
        np.testing.assert_allclose(got[0], want[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[1], want[1], rtol=1e-10, atol=1e-15)


def _random_scan(rng: np.random.Generator, n_beams: int) -> tuple[np.ndarray, ScanGeometry]:
    geometry = ScanGeometry(
        angle_min=-math.pi,
        angle_increment=2 * math.pi / n_beams,
        n_beams=n_beams,
        range_min=0.1,
        range_max=4.0,
    )
    ranges = rng.uniform(0.0, 5.0, n_beams)
    ranges[rng.random(n_beams) < 0.1] = np.inf
    ranges[rng.random(n_beams) < 0.05] = np.nan
    return ranges, geometry


@pytest.mark.parametrize("usable", [math.inf, 2.5])
def test_integrate_scan_composition_is_the_reference(usable: float) -> None:
    rng = np.random.default_rng(3)
    grid = GridSpec(resolution=0.25, width=30, height=24, origin_x=-3.0, origin_y=-2.5)
    params = MappingParams(usable_range=usable)
    for _ in range(8):
        ranges, geometry = _random_scan(rng, 36)
        pose = np.array([rng.uniform(-2, 4), rng.uniform(-2, 3), rng.uniform(-3, 3)])
        lo = rng.uniform(-1, 1, grid.shape)
        got = cf.integrate_scan(REF, lo, grid, pose, ranges, geometry, params)
        want = mapping_ref.integrate_scan(lo, grid, pose, ranges, geometry, params)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("stride", [1, 3])
def test_build_map_composition_is_the_reference(stride: int) -> None:
    rng = np.random.default_rng(4)
    scans = [_random_scan(rng, 24) for _ in range(5)]
    poses = np.column_stack([rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5), rng.uniform(-3, 3, 5)])
    log = RunLog(
        name="five",
        source="test",
        scan_geometry=scans[0][1],
        scan_t=np.arange(5.0),
        scan_ranges=np.array([s[0] for s in scans]),
        scan_pose=poses,
        scan_odom_pose=poses,
    )
    grid = GridSpec(resolution=0.2, width=40, height=40, origin_x=-4.0, origin_y=-4.0)
    got = cf.build_map(REF, log, grid, MappingParams(), beam_stride=stride)
    want = mapping_ref.build_map(log, grid, MappingParams(), beam_stride=stride)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_student_helpers_are_used_and_advance_the_generator() -> None:
    """A student's helper is called (its wrong answer shows) and the rng goes on after it."""
    calls: list[str] = []

    def sample_motion_odometry(poses, odom_prev, odom_now, alphas, rng):  # type: ignore[no-untyped-def]
        calls.append("motion")
        return motion_ref.sample_motion_odometry(poses, odom_prev, odom_now, alphas, rng)

    def ips_likelihood(particles, ips_pose, sigma_xy, sigma_yaw):  # type: ignore[no-untyped-def]
        calls.append("ips")  # sigma instead of sigma squared: a typical mistake
        return pf_ref.ips_likelihood(particles, ips_pose, math.sqrt(sigma_xy), sigma_yaw)

    namespace = {
        "sample_motion_odometry": sample_motion_odometry,
        "ips_likelihood": ips_likelihood,
        "normalize_log_weights": pf_ref.normalize_log_weights,
        "effective_sample_size": pf_ref.effective_sample_size,
        "resampling_wheel": pf_ref.resampling_wheel,
        "low_variance_resample": pf_ref.low_variance_resample,
    }
    mine = cf.student_helpers(Student(namespace))
    rng = np.random.default_rng(5)
    p0, w0 = _cloud(rng, 30), np.full(30, 1 / 30)
    prev, now, z = np.zeros(3), np.array([0.2, 0.0, 0.1]), np.array([0.1, 0.1, 0.1])
    params = FilterParams(resample_threshold=1.0)  # always resample: the rng is used twice

    got = cf.particle_filter_step(mine, p0, w0, prev, now, z, params, np.random.default_rng(9))
    assert calls == ["motion", "ips"]

    # What a correct step gives on top of these helpers, computed without the compositions:
    # the same motion draws, the wrong likelihood, and the resampler's draws from the stream
    # the motion model left.
    stream = np.random.default_rng(9)
    moved = motion_ref.sample_motion_odometry(p0, prev, now, params.alphas, stream)
    w = pf_ref.normalize_log_weights(np.log(w0) + ips_likelihood(moved, z, 0.3, 0.2))
    idx = pf_ref.low_variance_resample(w, stream)
    np.testing.assert_array_equal(got[0], moved[idx])
    plain = cf.particle_filter_step(REF, p0, w0, prev, now, z, params, np.random.default_rng(9))
    assert not np.array_equal(plain[0], got[0]), "the wrong likelihood made no difference"


def test_student_helper_errors_are_student_errors() -> None:
    from autograder.plugin import NotImplementedByStudent

    def wrap_angle(angle):  # type: ignore[no-untyped-def]
        raise NotImplementedError

    h = cf.student_helpers(Student({"wrap_angle": wrap_angle}))
    with pytest.raises(NotImplementedByStudent):
        cf.ips_likelihood(h, np.zeros((2, 3)), [0.0, 0.0, 0.0], 0.3, 0.2)


def test_every_dependent_exercise_has_a_composition() -> None:
    from labkit.exercises import CATALOGUE, get_exercise

    for exercise in CATALOGUE:
        for helper in exercise.uses:
            assert get_exercise(helper).name != exercise.name
        if exercise.uses:
            assert callable(getattr(cf, exercise.name, None)), exercise.name


# ----------------------------------------------------------------------------- through pytest
HIDDEN_02 = '''
import numpy as np
import pytest

from autograder import carry_forward as cf
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

{others}

@pytest.mark.exercise("build_map")
@pytest.mark.points({points})
def test_build_map_given_integrate_scan(student, given):
    """The map of a three-scan run."""
    geo = ScanGeometry(0.0, np.pi / 2, 4, 0.1, 5.0)
    poses = np.array([[1.1, 1.2, 0.0], [1.5, 1.3, 0.3], [2.0, 1.1, 0.6]])
    log = RunLog(name="three", source="test", scan_geometry=geo, scan_t=[0.0, 1.0, 2.0],
                 scan_ranges=[[1.0, 2.0, np.inf, 0.5]] * 3, scan_pose=poses, scan_odom_pose=poses)
    grid = GridSpec(0.25, 16, 16)
    params = MappingParams(l_max=1.0)
    got = student.build_map(log, grid, params)
    want = cf.build_map(given, log, grid, params)
    assert np.allclose(got, want), "build_map is not integrate_scan scan after scan"
'''

BUILD_MAP = """
import numpy as np
def build_map(log, grid, params, beam_stride=1):
    lo = np.full(grid.shape, params.l_prior)
    for pose, ranges in zip(log.scan_pose, log.scan_ranges):
        lo = integrate_scan(lo, grid, pose, ranges, log.scan_geometry, params)
    return lo
"""

UNCLAMPED_INTEGRATE_SCAN = """
import numpy as np
from solutions.occupancy_mapping import _scan_increments
def integrate_scan(logodds, grid, pose, ranges, geometry, params):
    out = np.array(logodds, dtype=float)
    flat, weights = _scan_increments(grid, pose, ranges, geometry, params)
    np.add.at(out.reshape(-1), flat, weights)
    return out  # never clamped: the helper's mistake
"""


def _hidden_dir(tmp_path):  # type: ignore[no-untyped-def]
    from labkit.exercises import exercises_in

    others = "\n".join(
        f'@pytest.mark.exercise("{e.name}")\n@pytest.mark.points({e.points})\n'
        f"def test_{e.name}(student):\n    pass\n"
        for e in exercises_in("02_occupancy_mapping")
        if e.name != "build_map"
    )
    from labkit.exercises import get_exercise

    source = HIDDEN_02.format(others=others, points=get_exercise("build_map").points)
    (tmp_path / "test_02_occupancy_mapping.py").write_text(source)
    return tmp_path


def _namespace(*sources: str) -> dict:  # type: ignore[type-arg]
    namespace: dict = {}  # type: ignore[type-arg]
    for source in sources:
        exec(compile(source, "<cell>", "exec"), namespace)
    return namespace


def test_a_right_build_map_over_a_wrong_integrate_scan_keeps_its_points(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from autograder.grade import run_hidden_tests

    namespace = _namespace(UNCLAMPED_INTEGRATE_SCAN, BUILD_MAP)
    outcomes = run_hidden_tests("02_occupancy_mapping", namespace, hidden_dir=_hidden_dir(tmp_path))
    (test,) = [o for o in outcomes if o.exercise == "build_map"]
    assert test.passed and test.points == test.max_points
    assert "integrate_scan" in test.carried_forward, test.carried_forward


def test_a_wrong_build_map_loses_its_points_whatever_its_helpers(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from autograder.grade import run_hidden_tests

    first_scan_only = BUILD_MAP.replace(
        "zip(log.scan_pose, log.scan_ranges)", "zip(log.scan_pose[:1], log.scan_ranges[:1])"
    )
    namespace = _namespace(UNCLAMPED_INTEGRATE_SCAN, first_scan_only)
    outcomes = run_hidden_tests("02_occupancy_mapping", namespace, hidden_dir=_hidden_dir(tmp_path))
    (test,) = [o for o in outcomes if o.exercise == "build_map"]
    assert not test.passed and test.points == 0
    assert test.carried_forward == ""
    assert "integrate_scan scan after scan" in test.message


def test_a_right_build_map_over_a_right_helper_passes_plainly(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from autograder.grade import run_hidden_tests

    right = UNCLAMPED_INTEGRATE_SCAN.replace(
        "return out  # never clamped: the helper's mistake",
        "return np.clip(out, params.l_min, params.l_max)",
    )
    outcomes = run_hidden_tests(
        "02_occupancy_mapping", _namespace(right, BUILD_MAP), hidden_dir=_hidden_dir(tmp_path)
    )
    (test,) = [o for o in outcomes if o.exercise == "build_map"]
    assert test.passed and test.carried_forward == ""
