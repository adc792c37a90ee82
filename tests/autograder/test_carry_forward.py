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

import solutions.lidar_localization as mcl_ref
import solutions.motion_models as motion_ref
import solutions.occupancy_mapping as mapping_ref
import solutions.particle_filter as pf_ref
from autograder import carry_forward as cf
from autograder.plugin import Student
from labkit.filtering import FilterParams
from labkit.grid import GridSpec
from labkit.localization import MCLParams, MCLState, gaussian_poses
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world import load_log
from labkit.world.log import RunLog
from labkit.world.make_logs import LOGS_DIR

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


# ----------------------------------------------------------------------------- notebook 05
@pytest.fixture(scope="module")
def lab_room() -> tuple[RunLog, object]:
    """The lab room's lidar run and its map."""
    return load_log(LOGS_DIR / "lab_room_lidar.npz"), mcl_ref.world_map("lab_room")


def _same_state(a: MCLState, b: MCLState) -> bool:
    return (
        np.array_equal(a.particles, b.particles)
        and np.array_equal(a.weights, b.weights)
        and np.array_equal(a.odom, b.odom)
        and (a.force_update, a.updates_since_resample) == (b.force_update, b.updates_since_resample)
        and (a.w_slow, a.w_fast) == (b.w_slow, b.w_fast)
    )


MCL_SETTINGS = {
    "amcl": MCLParams(),
    "augmented": MCLParams(augmented=True, alpha_fast=0.5, resample_interval=1),
    "kld": MCLParams(kld=True, min_particles=100, max_particles=1500),
    "kld_augmented": MCLParams(
        kld=True, augmented=True, alpha_fast=0.5, min_particles=100, max_particles=1500
    ),
    "tempered_60_beams": MCLParams(max_beams=60, likelihood_power=0.4, resample_threshold=0.9),
}


@pytest.mark.parametrize("setting", sorted(MCL_SETTINGS))
def test_mcl_step_composition_is_the_reference(setting: str, lab_room) -> None:  # type: ignore[no-untyped-def]
    """Step after step of a run, from a state whose averages make augmented MCL inject."""
    log, world = lab_room
    params = MCL_SETTINGS[setting]
    rng = np.random.default_rng(21)
    start = gaussian_poses(log.scan_pose[0], (0.4, 0.4, 0.3), 300, rng)
    ours = theirs = MCLState(start, np.full(300, 1 / 300), log.scan_odom_pose[0], True, 0, 4.0, 4.0)
    resampled = injected = 0
    for i in range(0, log.n_scans, 3):
        args = (log.scan_odom_pose[i], log.scan_ranges[i], log.scan_geometry, np.zeros(3), world)
        mine = cf.mcl_step(REF, ours, *args, params, np.random.default_rng(i))
        want = mcl_ref.mcl_step(theirs, *args, params, np.random.default_rng(i))
        assert (mine is ours) == (want is theirs), i
        assert _same_state(mine, want), i
        if mine is not ours and mine.updates_since_resample == 0:
            resampled += 1
            injected += int(np.sum(~np.isin(mine.particles[:, 0], ours.particles[:, 0])))
        ours, theirs = mine, want
    assert resampled >= 3, "the run hardly resamples: the comparison is weak"
    if params.augmented:
        assert injected > 0, "augmented MCL injected nothing: the comparison is weak"


def test_mcl_step_composition_uses_every_helper_and_the_stream(lab_room) -> None:  # type: ignore[no-untyped-def]
    """A student's helpers are called, in order, and a wrong one changes the step."""
    log, world = lab_room
    calls: list[str] = []

    def recorded(name: str, wrong: bool = False):  # type: ignore[no-untyped-def]
        fn = getattr(mcl_ref, name)

        def call(*args, **kwargs):  # type: ignore[no-untyped-def]
            calls.append(name)
            if wrong:  # sigma used where sigma squared goes: a typical mistake
                args = (*args[:-1], MCLParams(sigma_hit=math.sqrt(args[-1].sigma_hit)))
            return fn(*args, **kwargs)

        call.__name__ = name
        return call

    names = [
        "sample_motion_odometry",
        "scan_log_likelihood",
        "augmented_mcl_update",
        "low_variance_resample",
        "sample_free_poses",
        "kld_bin_count",
        "kld_sample_size",
    ]
    namespace = {name: recorded(name) for name in names}
    start = gaussian_poses(log.scan_pose[0], (0.4, 0.4, 0.3), 200, np.random.default_rng(2))
    state = MCLState(start, np.full(200, 1 / 200), log.scan_odom_pose[0], True, 1, 6.0, 6.0)
    scan = (log.scan_odom_pose[0], log.scan_ranges[0], log.scan_geometry, np.zeros(3), world)
    for params, unused in (
        (
            MCLParams(kld=True, augmented=True, min_particles=50, max_particles=800),
            {"low_variance_resample"},
        ),
        (MCLParams(augmented=True), {"kld_bin_count", "kld_sample_size"}),
    ):
        calls.clear()
        h = cf.student_helpers(Student(namespace))
        mine = cf.mcl_step(h, state, *scan, params, np.random.default_rng(4))
        assert calls[:3] == names[:3] and set(calls) == set(names) - unused, calls
        assert _same_state(mine, mcl_ref.mcl_step(state, *scan, params, np.random.default_rng(4)))
    namespace["scan_log_likelihood"] = recorded("scan_log_likelihood", wrong=True)
    h = cf.student_helpers(Student(namespace))
    other = cf.mcl_step(h, state, *scan, params, np.random.default_rng(4))
    assert not _same_state(other, mine), "the wrong scan likelihood made no difference"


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


# ----------------------------------------------------------------------------- through the jail
# Each case: a dependent function written as a student would, calling its helpers; graded with
# correct helpers (A) and with one wrong helper (B), through the jail. The dependent function
# must score the same in both; the wrong helper loses points where it is graded (a carried-over
# helper is graded in its own notebook: there, nothing else may change).
STEP_WITH_HELPERS = """
def particle_filter_step(particles, weights, odom_prev, odom_now, ips_pose, params, rng):
    p = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    moved = sample_motion_odometry(p, odom_prev, odom_now, params.alphas, rng)
    if ips_pose is None:
        return moved, w
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    ll = ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw)
    w = normalize_log_weights(log_w + ll)
    n = len(w)
    if effective_sample_size(w) >= params.resample_threshold * n:
        return moved, w
    resample = resampling_wheel if params.resampler == "wheel" else low_variance_resample
    return moved[resample(w, rng)], np.full(n, 1.0 / n)
"""

IPS_WITH_WRAP = """
def ips_likelihood(particles, ips_pose, sigma_xy, sigma_yaw):
    p = np.asarray(particles, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"particles must be a finite (N, 3) array, found shape {p.shape}")
    z = np.asarray(ips_pose, dtype=float)
    if z.shape != (3,) or not np.all(np.isfinite(z)):
        raise ValueError(f"ips_pose must be 3 finite numbers, found {ips_pose!r}")
    if not (sigma_xy > 0 and sigma_yaw > 0):
        raise ValueError(f"sigma_xy and sigma_yaw must be > 0, found {sigma_xy}, {sigma_yaw}")
    dyaw = wrap_angle(z[2] - p[:, 2])
    sq = (z[0] - p[:, 0]) ** 2 + (z[1] - p[:, 1]) ** 2
    return -sq / (2 * sigma_xy**2) - dyaw**2 / (2 * sigma_yaw**2)
"""

IPS_SIGMA_NOT_SQUARED = IPS_WITH_WRAP.replace("sigma_xy**2", "sigma_xy").replace(
    "sigma_yaw**2", "sigma_yaw"
)

WRAP_TO_0_2PI = """
def wrap_angle(angle):
    return np.mod(angle, 2 * np.pi)  # [0, 2 pi): the classic mistake
"""

SCAN_WITH_HELPERS = """
def integrate_scan(logodds, grid, pose, ranges, geometry, params):
    out = np.array(logodds, dtype=float)
    pose, r = np.asarray(pose, dtype=float), np.asarray(ranges, dtype=float)
    if out.shape != grid.shape:
        raise ValueError(f"logodds must have the grid's shape {grid.shape}, found {out.shape}")
    if pose.shape != (3,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"pose must be 3 finite numbers, found {pose.tolist()}")
    if r.shape != (geometry.n_beams,):
        raise ValueError(f"ranges must hold {geometry.n_beams} readings, found {r.shape}")
    origin, res = np.array([grid.origin_x, grid.origin_y]), grid.resolution
    robot = world_to_cell(pose[:2], origin, res)
    for r_i, a in zip(r, pose[2] + geometry.angles()):
        if not r_i >= geometry.range_min:
            continue
        hit = r_i <= min(geometry.range_max, params.usable_range)
        d = r_i if hit else min(geometry.range_max, params.usable_range)
        end = world_to_cell(pose[:2] + d * np.array([np.cos(a), np.sin(a)]), origin, res)
        cells = np.asarray(bresenham(robot[0], robot[1], end[0], end[1])).reshape(-1, 2)
        increments = inverse_sensor_model(cells, hit, params.l_occ, params.l_free)
        for (ix, iy), v in zip(cells, increments):
            if 0 <= ix < grid.width and 0 <= iy < grid.height:
                out[iy, ix] += v
    return np.clip(out, params.l_min, params.l_max)
"""

BRESENHAM_WITHOUT_END = """
def bresenham(x0, y0, x1, y1):
    cells = _reference_bresenham(x0, y0, x1, y1)
    return cells[:-1] if len(cells) > 1 else cells  # the end cell dropped: no hit is marked
"""

BUILD_WITH_HELPERS = """
def build_map(log, grid, params, beam_stride=1):
    if isinstance(beam_stride, bool) or not isinstance(beam_stride, int) or beam_stride < 1:
        raise ValueError(f"beam_stride must be a positive integer, found {beam_stride!r}")
    if log.n_scans == 0:
        raise ValueError("build_map: the log has no scans")
    g = log.scan_geometry
    n = len(range(0, g.n_beams, beam_stride))
    step = g.angle_increment * beam_stride
    geometry = ScanGeometry(g.angle_min, step, n, g.range_min, g.range_max)
    lo = np.full(grid.shape, params.l_prior)
    for pose, ranges in zip(log.scan_pose, log.scan_ranges):
        lo = integrate_scan(lo, grid, pose, ranges[::beam_stride], geometry, params)
    return lo
"""


def _cell(source: str, meta: dict | None = None):  # type: ignore[no-untyped-def, type-arg]
    import nbformat

    cell = nbformat.v4.new_code_cell(source.strip("\n"))
    if meta:
        cell.metadata["labkit"] = meta
    return cell


def _graded(tmp_path, name: str, notebook: str, overrides: dict, carry: dict):  # type: ignore[no-untyped-def, type-arg]
    """Grade, in the jail, the reference notebook with ``overrides`` and carry-over ``carry``."""
    import nbformat

    from autograder.grade import grade_notebook
    from autograder.solve import solution_source
    from labkit.exercises import exercises_in

    module = __import__(f"solutions.{notebook[3:]}", fromlist=["_"])
    imports = (
        "from __future__ import annotations\nimport math\nimport numbers\nimport numpy as np\n"
        "from labkit.grid import GridSpec\nfrom labkit.mapping import MappingParams\n"
        "from labkit.scan import ScanGeometry\nfrom labkit.filtering import FilterParams\n"
        "from labkit.world.log import RunLog\nfrom scipy import ndimage, stats\n"
        "from labkit.localization import MCLMap, MCLParams, MCLState, beam_indices"
    )
    nb = nbformat.v4.new_notebook()
    nb.cells = [_cell(imports), _cell("\n\n".join(carry.values()), {"carry_over": list(carry)})]
    for ex in exercises_in(notebook):
        source = overrides.get(ex.name) or solution_source(module, ex.name)
        nb.cells.append(
            _cell("from __future__ import annotations\n" + source, {"exercise": ex.name})
        )
    folder = tmp_path / name
    folder.mkdir()
    path = folder / f"{notebook}.ipynb"
    nbformat.write(nb, path)
    return grade_notebook(path, isolation="jail")


def _reference(name: str) -> str:
    from autograder.solve import solution_source
    from labkit.exercises import get_exercise

    module = __import__(f"solutions.{get_exercise(name).notebook[3:]}", fromlist=["_"])
    return solution_source(module, name)


def _points(result) -> dict:  # type: ignore[no-untyped-def, type-arg]
    return {name: got for name, (got, _) in result.by_exercise().items()}


def _carry_04(wrap: str | None = None) -> dict[str, str]:
    return {
        "wrap_angle": wrap or _reference("wrap_angle"),
        "sample_motion_odometry": _reference("sample_motion_odometry"),
    }


def _carry_02(bresenham: str | None = None) -> dict[str, str]:
    reference = _reference("bresenham")
    if bresenham is not None:
        bresenham = reference.replace("def bresenham(", "def _reference_bresenham(") + bresenham
    return {"world_to_cell": _reference("world_to_cell"), "bresenham": bresenham or reference}


def _assert_only_the_helper_pays(a, b, dependent: str, helper: str | None) -> None:  # type: ignore[no-untyped-def]
    pa, pb = _points(a), _points(b)
    assert pb[dependent] == pa[dependent], (dependent, pa, pb)
    carried = [t for t in b.tests if t.exercise == dependent and t.carried_forward]
    assert carried, "no test of the dependent function needed the student's helpers"
    if helper is None:  # a carried-over helper: graded in its own notebook only
        assert pb == pa
    else:
        assert pb[helper] < pa[helper]
        assert {k: v for k, v in pb.items() if k != helper} == {
            k: v for k, v in pa.items() if k != helper
        }
        assert all(helper in t.carried_forward for t in carried), [
            t.carried_forward for t in carried
        ]


@pytest.mark.parametrize(
    ("dependent", "helper"),
    [("particle_filter_step", "ips_likelihood"), ("ips_likelihood", None)],
)
def test_notebook_04_one_wrong_helper_costs_only_its_own_points(
    tmp_path, dependent, helper
) -> None:  # type: ignore[no-untyped-def]
    base = {"particle_filter_step": STEP_WITH_HELPERS, "ips_likelihood": IPS_WITH_WRAP}
    a = _graded(tmp_path, "a", "04_particle_filter", base, _carry_04())
    if helper == "ips_likelihood":
        b = _graded(
            tmp_path,
            "b",
            "04_particle_filter",
            base | {"ips_likelihood": IPS_SIGMA_NOT_SQUARED},
            _carry_04(),
        )
    else:  # ips_likelihood over a wrong carried-over wrap_angle
        b = _graded(tmp_path, "b", "04_particle_filter", base, _carry_04(WRAP_TO_0_2PI))
    _assert_only_the_helper_pays(a, b, dependent, helper)


@pytest.mark.parametrize(
    ("dependent", "helper"), [("integrate_scan", None), ("build_map", "integrate_scan")]
)
def test_notebook_02_one_wrong_helper_costs_only_its_own_points(
    tmp_path, dependent, helper
) -> None:  # type: ignore[no-untyped-def]
    base = {"integrate_scan": SCAN_WITH_HELPERS, "build_map": BUILD_WITH_HELPERS}
    a = _graded(tmp_path, "a", "02_occupancy_mapping", base, _carry_02())
    if helper == "integrate_scan":  # never clamped
        wrong = SCAN_WITH_HELPERS.replace(
            "return np.clip(out, params.l_min, params.l_max)", "return out"
        )
        b = _graded(
            tmp_path, "b", "02_occupancy_mapping", base | {"integrate_scan": wrong}, _carry_02()
        )
    else:  # integrate_scan over a wrong carried-over bresenham
        b = _graded(tmp_path, "b", "02_occupancy_mapping", base, _carry_02(BRESENHAM_WITHOUT_END))
    _assert_only_the_helper_pays(a, b, dependent, helper)


# notebook 05: the step written with its helpers and the wrong scan model come from the hidden
# tests' matrix (tests/autograder/test_hidden_05.py, imported from beside this file)
MOTION_SWAPPED = """
def sample_motion_odometry(poses, odom_prev, odom_now, alphas, rng):
    out = _reference_motion(poses, odom_prev, odom_now, alphas, rng)
    dx, dy = out[:, 0] - poses[:, 0], out[:, 1] - poses[:, 1]
    out[:, 0], out[:, 1] = poses[:, 0] + dy, poses[:, 1] + dx  # the seed's x += d sin(theta)
    return out
"""


def _carry_05(motion: str | None = None) -> dict[str, str]:
    reference = _reference("sample_motion_odometry")
    if motion is not None:
        motion = reference.replace("def sample_motion_odometry(", "def _reference_motion(") + motion
    return {
        "sample_motion_odometry": motion or reference,
        "low_variance_resample": _reference("low_variance_resample"),
        "estimate_pose": _reference("estimate_pose"),
    }


@pytest.mark.parametrize(
    ("dependent", "helper"),
    [("mcl_step", "scan_log_likelihood"), ("mcl_step", "kld_bin_count"), ("mcl_step", None)],
)
def test_notebook_05_one_wrong_helper_costs_only_its_own_points(
    tmp_path, dependent, helper
) -> None:  # type: ignore[no-untyped-def]
    import test_hidden_05 as m05  # the matrix of notebook 05's hidden tests, beside this file

    base = {"mcl_step": m05.step_variant()}
    nb = "05_lidar_localization"
    a = _graded(tmp_path, "a", nb, base, _carry_05())
    if helper is None:  # a wrong carried-over motion model: graded in notebook 03 only
        b = _graded(tmp_path, "b", nb, base, _carry_05(MOTION_SWAPPED))
    else:
        wrong = {
            "scan_log_likelihood": m05.WRONG["scan_sigma_in_exponent"][1],
            "kld_bin_count": m05.WRONG["bins_over_particles"][1],
        }[helper]
        b = _graded(tmp_path, "b", nb, base | {helper: wrong}, _carry_05())
    _assert_only_the_helper_pays(a, b, dependent, helper)
