"""Tests of the tracking demo (no browser): the filter run it makes and its widget.

The tracker's estimates must be those of the filter loop written out here from the module's
documented recipe, with the same step functions; a working filter must beat the raw IPS
readings it is fed.
"""

from __future__ import annotations

import io
from contextlib import redirect_stdout

import numpy as np
import pytest
from matplotlib.figure import Figure

from labkit.angles import normalize_angle
from labkit.demos import Tracker, TrackerWidget, tracking_demo
from labkit.filtering import FilterParams
from labkit.world import load_log, load_world
from labkit.world.make_logs import LOGS_DIR
from solutions import particle_filter as pf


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
