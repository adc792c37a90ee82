"""Tests of the motion clouds demo (no browser): its clouds, its view and its widget.

The demo takes the sampling function it demonstrates as a parameter, so it is tested against an
independent run of the same function: the clouds must be the samples the sampling function
gives for the same seed, chained by hand here; noiseless clouds must sit on the pose composed
by hand.
"""

from __future__ import annotations

import io
from contextlib import redirect_stdout

import ipywidgets as widgets
import numpy as np
import pytest
from matplotlib.figure import Figure

from labkit.demos import MotionClouds, MotionCloudsWidget, motion_clouds
from solutions import motion_models as mm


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
