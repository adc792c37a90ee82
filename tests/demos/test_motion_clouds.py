"""Tests for the demos of notebooks 03-04 and the stored, stub form of those notebooks.

The demos take the function they demonstrate as a parameter, so each is tested against an
independent run of the same function: the clouds must be the samples the sampling function
gives for the same seed, chained by hand here; a spin of the wheel must be the resampler's
draws for the documented generator; the tracker's estimates must be those of the filter loop
written out here from the module's documented recipe. The stub notebooks are run top
to bottom in-process (``autograder.notebook.run_notebook``): no cell may raise.
"""

from __future__ import annotations

import io
from contextlib import redirect_stdout
from pathlib import Path

import ipywidgets as widgets
import nbformat
import numpy as np
import pytest
from matplotlib.figure import Figure

from autograder.notebook import run_notebook
from labkit.angles import normalize_angle
from labkit.demos import (
    MotionClouds,
    MotionCloudsWidget,
    ResamplingWheel,
    ResamplingWheelWidget,
    Tracker,
    TrackerWidget,
    motion_clouds,
    resampling_wheel_demo,
    tracking_demo,
)
from labkit.exercises import exercises_in
from labkit.filtering import FilterParams
from labkit.world import load_log, load_world
from labkit.world.make_logs import LOGS_DIR
from solutions import motion_models as mm
from solutions import particle_filter as pf

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
NB03 = NOTEBOOKS / "03_motion_models.ipynb"
NB04 = NOTEBOOKS / "04_particle_filter.ipynb"


def stub(*args, **kwargs):
    raise NotImplementedError


# ----------------------------------------------------------------------------- motion clouds
@pytest.mark.parametrize("steps", [1, 3])
def test_velocity_clouds_are_the_functions_samples_for_the_seed(steps: int) -> None:
    alphas, command, start = (0.1, 0.02, 0.03, 0.1, 0.01, 0.02), (0.5, 0.8, 1.5), (1.0, -2.0, 0.3)
    clouds = MotionClouds(
        mm.sample_motion_velocity, "velocity", alphas, command, n=500, steps=steps,
        start=start, seed=11,
    )  # fmt: skip
    rng = np.random.default_rng(11)
    p = np.tile(start, (500, 1))
    expected = []
    for _ in range(steps):
        p = mm.sample_motion_velocity(p, 0.5, 0.8, 1.5, alphas, rng)
        expected.append(p)
    got = clouds.clouds()
    assert len(got) == steps
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_array_equal(g, e)


def test_odometry_clouds_apply_the_displacement_from_the_origin_each_step() -> None:
    command = (0.8, 0.2, -0.4)
    clouds = MotionClouds(mm.sample_motion_odometry, "odometry", None, command, n=300, steps=2)
    rng = np.random.default_rng(0)
    p = np.zeros((300, 3))
    for cloud in clouds.clouds():
        p = mm.sample_motion_odometry(p, [0.0, 0.0, 0.0], command, (0.2,) * 4, rng)
        np.testing.assert_array_equal(cloud, p)


def test_noiseless_odometry_clouds_collapse_onto_the_composed_pose() -> None:
    """Oracle: two noiseless steps of (dx, 0, dtheta) from the origin, composed by hand."""
    dx, dth = 0.5, 0.3
    clouds = MotionClouds(
        mm.sample_motion_odometry, "odometry", (0,) * 4, (dx, 0.0, dth), n=5, steps=2
    )
    second = clouds.clouds()[1]
    expected = [dx + dx * np.cos(dth), dx * np.sin(dth), 2 * dth]
    np.testing.assert_allclose(second, np.tile(expected, (5, 1)), atol=1e-12)


def test_clouds_are_cached_and_recomputed_on_change() -> None:
    clouds = MotionClouds(mm.sample_motion_velocity, n=100, steps=2)
    first = clouds.clouds()
    assert clouds.clouds() is first and clouds.calls == 2
    clouds.alphas = np.array([0.2, 0, 0, 0, 0, 0])
    assert clouds.clouds() is not first and clouds.calls == 4


def test_stub_sampler_says_not_implemented_in_one_line() -> None:
    def sample_motion_velocity(poses, v, omega, dt, alphas, rng):
        raise NotImplementedError

    out = io.StringIO()
    with redirect_stdout(out):
        clouds = MotionClouds(sample_motion_velocity)
        assert clouds.clouds() is None
        clouds.draw(Figure().add_subplot())
    lines = out.getvalue().strip().splitlines()
    assert lines and all("sample_motion_velocity is not implemented yet" in x for x in lines)


def grey_fraction(png: bytes) -> float:
    """The share of a PNG's pixels that are grey (not white, not coloured)."""
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    grey = (rgb.max(axis=2) < 230) & (rgb.max(axis=2) - rgb.min(axis=2) < 20)
    return float(grey.mean())


def test_unfinished_sampler_shows_a_message_and_no_disc() -> None:
    """With the exercise unfinished the figure says so; the start disc no longer fills it.

    Oracle: the pixels. The old frame was a grey disc over half the image (autoscaled to the
    start pose alone); the message's box and the axes are a few percent.
    """

    def sample_motion_velocity(poses, v, omega, dt, alphas, rng):
        raise NotImplementedError

    with redirect_stdout(io.StringIO()):
        demo = MotionCloudsWidget(MotionClouds(sample_motion_velocity))
        ax = demo.figure.axes[0]
        assert len(ax.patches) == 0 and len(ax.lines) == 0  # no robot disc, no heading
        message = " ".join(t.get_text() for t in ax.texts)
        assert "sample_motion_velocity" in message and "not implemented yet" in message
        assert "not implemented yet" in ax.get_title()
        assert grey_fraction(demo.last_png) < 0.06
        # the plain class draws the same on any axes
        plain = Figure().add_subplot()
        demo.clouds.draw(plain)
        assert len(plain.patches) == 0 and "not implemented yet" in plain.texts[0].get_text()


def test_a_working_sampler_draws_the_start_disc_and_the_clouds() -> None:
    demo = MotionCloudsWidget(MotionClouds(mm.sample_motion_velocity, n=200, steps=2))
    ax = demo.figure.axes[0]
    assert len(ax.patches) == 1 and len(ax.texts) == 0  # the start pose, no message
    x0, x1, y0, y1 = *ax.get_xlim(), *ax.get_ylim()
    for cloud in demo.clouds.clouds():  # the view holds every particle
        assert np.all((x0 <= cloud[:, 0]) & (cloud[:, 0] <= x1))
        assert np.all((y0 <= cloud[:, 1]) & (cloud[:, 1] <= y1))


def test_small_slider_moves_keep_the_view_and_its_background() -> None:
    demo = MotionCloudsWidget(MotionClouds(mm.sample_motion_velocity, n=500, steps=2))
    view = demo.figure.axes[0].get_xlim()
    for a1 in (0.055, 0.06, 0.065):
        demo.alpha_sliders[0].value = a1
    assert demo.frames == 4 and demo.backgrounds == 1
    assert demo.figure.axes[0].get_xlim() == view
    demo.command_sliders[2].value = 5.0  # 2.5 times the time: the clouds leave the view
    assert demo.backgrounds == 2 and demo.figure.axes[0].get_xlim() != view
    x0, x1, y0, y1 = *demo.figure.axes[0].get_xlim(), *demo.figure.axes[0].get_ylim()
    last = demo.clouds.clouds()[-1]
    assert np.all((x0 <= last[:, 0]) & (last[:, 0] <= x1) & (y0 <= last[:, 1]) & (last[:, 1] <= y1))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kind": "ackermann"}, "kind"),
        ({"alphas": (0.1,) * 4}, "alphas"),
        ({"alphas": (-0.1,) * 6}, "alphas"),
        ({"command": (0.5, np.nan, 1.0)}, "command"),
        ({"command": (0.5, 0.1, -1.0)}, "dt"),
        ({"n": 0}, "n must"),
        ({"steps": 1.5}, "steps"),
    ],
)
def test_motion_clouds_reject_bad_settings(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        MotionClouds(mm.sample_motion_velocity, **kwargs)


def test_sampler_returning_the_wrong_shape_is_named() -> None:
    def sample_motion_velocity(poses, v, omega, dt, alphas, rng):
        return poses[:, :2]

    with pytest.raises(ValueError, match="sample_motion_velocity should return 10 finite poses"):
        MotionClouds(sample_motion_velocity, n=10).clouds()


def test_motion_clouds_widget_sliders_drive_the_clouds() -> None:
    box = motion_clouds(mm.sample_motion_odometry, kind="odometry", n=200)
    demo = box.demo
    assert isinstance(demo, MotionCloudsWidget) and len(demo.alpha_sliders) == 4
    assert demo.frames == 1 and demo.last_png.startswith(b"\x89PNG")
    demo.alpha_sliders[2].value = 0.5
    demo.command_sliders[0].value = 1.5
    assert demo.frames == 3
    assert demo.clouds.alphas.tolist() == [0.2, 0.2, 0.5, 0.2]
    rng = np.random.default_rng(0)
    p = mm.sample_motion_odometry(
        np.zeros((200, 3)), [0, 0, 0], [1.5, 0.3, 0.5], demo.clouds.alphas, rng
    )
    np.testing.assert_array_equal(demo.clouds.clouds()[0], p)
    sliders = [p for p in [*demo.alpha_sliders, *demo.command_sliders, demo.n, demo.steps]]
    assert all(isinstance(s, widgets.FloatSlider | widgets.IntSlider) for s in sliders)
    assert (demo.n.min, demo.n.max) == (50, 5000)


# ----------------------------------------------------------------------------- the wheel
WEIGHTS = np.random.default_rng(5).dirichlet(np.ones(15))


@pytest.mark.parametrize("resampler", [pf.resampling_wheel, pf.low_variance_resample])
def test_each_spin_is_the_resamplers_draw_for_its_generator(resampler) -> None:
    wheel = ResamplingWheel(WEIGHTS, resampler, seed=7)
    for k in range(3):
        got = wheel.spin()
        expected = resampler(WEIGHTS / WEIGHTS.sum(), np.random.default_rng(7 + k))
        np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(wheel.counts(), np.bincount(expected, minlength=15))
    assert wheel.spins == 3


def test_wheel_normalises_the_weights_it_is_given() -> None:
    seen = []

    def record(weights, rng):
        seen.append(weights)
        return np.arange(len(weights))

    ResamplingWheel([2.0, 6.0, 2.0], record).spin()
    np.testing.assert_allclose(seen[0], [0.2, 0.6, 0.2])


@pytest.mark.parametrize(
    "weights", [[], [[0.5, 0.5]], [0.0, 0.0], [0.5, np.nan], [0.6, -0.1, 0.5]], ids=str
)
def test_wheel_rejects_bad_weights(weights) -> None:
    with pytest.raises(ValueError, match="weights"):
        ResamplingWheel(weights, pf.resampling_wheel)


def test_wheel_rejects_indices_out_of_range_and_floats() -> None:
    with pytest.raises(ValueError, match="outside"):
        ResamplingWheel([0.5, 0.5], lambda w, rng: np.array([0, 2])).spin()
    with pytest.raises(ValueError, match="integer indices"):
        ResamplingWheel([0.5, 0.5], lambda w, rng: np.array([0.0, 1.0])).spin()


def test_wheel_widget_steps_through_the_draws_and_spins_again() -> None:
    box = resampling_wheel_demo(
        WEIGHTS, pf.resampling_wheel, others={"low variance": pf.low_variance_resample}
    )
    demo = box.demo
    assert isinstance(demo, ResamplingWheelWidget)
    assert demo.wheel.spins == 1 and demo.frames == 1
    demo.draw_slider.value = 3
    assert demo.frames == 2
    demo.spin_again.click()
    assert demo.wheel.spins == 2
    demo.choice.value = "low variance"
    assert demo.wheel.resampler is pf.low_variance_resample
    expected = pf.low_variance_resample(WEIGHTS / WEIGHTS.sum(), np.random.default_rng(2))
    np.testing.assert_array_equal(demo.wheel.indices, expected)
    counts, nw = demo.wheel.counts(), 15 * WEIGHTS / WEIGHTS.sum()
    assert np.all((np.floor(nw) <= counts) & (counts <= np.ceil(nw)))  # table 4.4's bound


def test_wheel_widget_with_a_stub_says_so() -> None:
    def resampling_wheel(weights, rng):
        raise NotImplementedError

    demo = ResamplingWheelWidget(ResamplingWheel(WEIGHTS, resampling_wheel))
    assert demo.wheel.indices is None and demo.frames == 1
    assert demo.wheel.counts().sum() == 0


# ----------------------------------------------------------------------------- tracking
@pytest.fixture(scope="module")
def fast_log():
    return load_log(LOGS_DIR / "lab_room_fast.npz")


def test_tracker_estimates_are_the_given_step_functions(fast_log) -> None:
    params = FilterParams(sigma_xy=0.3, sigma_yaw=0.2)
    tracker = Tracker(
        fast_log, pf.particle_filter_step, pf.init_particles, pf.estimate_pose,
        n_particles=300, params=params, seed=4,
    )  # fmt: skip
    result = tracker.run()
    # the loop of the module docstring, written out
    bounds = load_world("lab_room").bounds
    rng = np.random.default_rng(4)
    particles, weights = pf.init_particles(300, bounds, rng), np.full(300, 1 / 300)
    i = np.searchsorted(fast_log.odom_t, fast_log.ips_t + 1e-6, side="right") - 1
    odom = fast_log.odom_pose[i]
    expected = []
    for k in range(len(fast_log.ips_t)):
        prev = odom[k - 1] if k else odom[0]
        particles, weights = pf.particle_filter_step(
            particles, weights, prev, odom[k], fast_log.ips_pose[k], params, rng
        )
        expected.append(pf.estimate_pose(particles, weights))
    np.testing.assert_array_equal(result.estimates, np.array(expected))
    np.testing.assert_array_equal(result.truth, fast_log.pose_at(fast_log.ips_t))
    # a working filter beats the raw readings it is fed (oracle: the readings' own error)
    late = result.t >= 3.0
    raw = np.hypot(*(fast_log.ips_pose[late, :2] - result.truth[late, :2]).T)
    raw_yaw = normalize_angle(fast_log.ips_pose[late, 2] - result.truth[late, 2])
    pos, yaw = result.rmse(after=3.0)
    assert pos < np.sqrt(np.mean(raw**2)) and yaw < np.sqrt(np.mean(raw_yaw**2))
    assert len(result.particles) == len(fast_log.ips_t) and result.particles[0].shape[1] == 3


def test_tracker_caches_and_reruns_on_new_settings(fast_log) -> None:
    tracker = Tracker(
        fast_log, pf.particle_filter_step, pf.init_particles, pf.estimate_pose, n_particles=100
    )
    first = tracker.run()
    assert tracker.run() is first and tracker.calls == 1
    tracker.n_particles = 200
    assert tracker.run() is not first and tracker.calls == 2
    assert len(first.particles[0]) == 100 and len(tracker.run().particles[0]) == 200


def test_tracker_with_a_stub_step_returns_none_and_says_so(fast_log) -> None:
    def particle_filter_step(particles, weights, odom_prev, odom_now, ips_pose, params, rng):
        raise NotImplementedError

    out = io.StringIO()
    with redirect_stdout(out):
        tracker = Tracker(fast_log, particle_filter_step, pf.init_particles, pf.estimate_pose)
        assert tracker.run() is None
        tracker.draw(Figure().add_subplot())
    assert "particle_filter_step is not implemented yet" in out.getvalue()


def test_tracker_rejects_bad_settings(fast_log) -> None:
    fns = (pf.particle_filter_step, pf.init_particles, pf.estimate_pose)
    with pytest.raises(ValueError, match="n_particles"):
        Tracker(fast_log, *fns, n_particles=0)
    with pytest.raises(ValueError, match="bounds"):
        Tracker(fast_log, *fns, bounds=(1, 0, 0, 1))
    with pytest.raises(TypeError, match="step"):
        Tracker(fast_log, None, *fns[1:])


def test_tracking_widget_sliders_rerun_the_filter(fast_log) -> None:
    box = tracking_demo(
        fast_log, pf.particle_filter_step, pf.init_particles, pf.estimate_pose, n_particles=100
    )
    demo = box.demo
    assert isinstance(demo, TrackerWidget)
    assert (demo.n.min, demo.n.max) == (50, 5000)
    assert demo.frames == 1 and "RMSE" in demo.status.value
    demo.time.value = 10
    assert demo.tracker.calls == 1 and demo.frames == 2
    demo.sigma_xy.value = 0.5
    assert demo.tracker.params.sigma_xy == 0.5 and demo.tracker.calls == 2
    demo.alpha.value = 0.1
    assert demo.tracker.params.alphas == (0.1,) * 4 and demo.tracker.calls == 3


# ----------------------------------------------------------------------------- notebooks
@pytest.mark.parametrize("path", [NB03, NB04], ids=lambda p: p.stem)
def test_notebook_is_stored_stripped_with_one_stub_per_exercise(path: Path) -> None:
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    for cell in code:
        assert cell.outputs == [] and cell.execution_count is None
        assert not any(line.lstrip().startswith(("%", "!")) for line in cell.source.splitlines())
    tagged = [c for c in code if "exercise" in c.metadata.get("labkit", {})]
    names = [c.metadata["labkit"]["exercise"] for c in tagged]
    expected = exercises_in(path.stem)
    assert names == [e.name for e in expected]
    for cell, ex in zip(tagged, expected, strict=True):
        assert cell.source.lstrip().startswith(f"def {ex.name}{ex.signature}:")
        assert cell.source.rstrip().endswith("raise NotImplementedError")
        following = code[code.index(cell) + 1]
        assert following.source.strip() == f"check({ex.name})"


@pytest.mark.parametrize("path", [NB03, NB04], ids=lambda p: p.stem)
def test_stub_notebook_runs_clean(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    run = run_notebook(nb)
    assert run.errors == [], "\n".join(map(str, run.errors))
    first = exercises_in(path.stem)[0].name
    assert f"{first} is not implemented yet" in run.output
