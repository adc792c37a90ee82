"""Tests of the global-localization demo (no browser): the filter run, the kidnap, the widget.

Oracles that do not come from the demo's code:

* the reference's own whole-run driver (``solutions.lidar_localization.run_mcl``) on the same
  seed: the demo's scan-by-scan run must be that run;
* a kidnapped log spliced here, with its own pose arithmetic (complex numbers): the demo's run
  after the button must be the reference driver's run on that log, where nothing tells the
  filter either;
* the shipped runs' documented facts: ``two_rooms_lidar``'s symmetry (``metadata["notes"]``:
  the cloud has a cluster at the truth and one at its image until the crate is seen at 10.5 s),
  ``office_kidnap_lidar``'s recorded carry at 15 s;
* the issue's targets: converged within 15 s (0.3 m, 10 degrees); augmented MCL recovers
  within 15 s of a kidnap, plain MCL does not.
"""

from __future__ import annotations

import dataclasses
import io
import math
from functools import cache
from typing import Any

import numpy as np
import pytest

import labkit.demos.display as display
from labkit.demos import (
    GlobalLocalization,
    GlobalLocalizationWidget,
    PlayedRun,
    global_localization_demo,
)
from labkit.demos.kidnap import MIN_JUMP
from labkit.demos.localization_model import CHECKPOINT, DEFAULT_PARAMS
from labkit.localization import MCLMap, gaussian_poses
from labkit.world import RunLog, load_log
from labkit.world.make_logs import LOGS_DIR
from solutions import lidar_localization as ll
from solutions import particle_filter as pf

DEG = math.pi / 180
FNS = (ll.mcl_step, ll.sample_free_poses, pf.estimate_pose)
UNTEMPERED = dataclasses.replace(DEFAULT_PARAMS, likelihood_power=1.0)
"""What the demo's steps take once the cloud is compact (the reference driver's ``tracking``)."""


@cache
def shipped(name: str) -> tuple[RunLog, MCLMap]:
    log = load_log(LOGS_DIR / f"{name}.npz")
    return log, ll.world_map(log.metadata["world"])


def model(name: str = "two_rooms_lidar", **kwargs: Any) -> GlobalLocalization:
    log, m = shipped(name)
    return GlobalLocalization(log, m, *FNS, **kwargs)


def converged_after(history: Any, since: float) -> float | None:
    """Seconds from ``since`` until the error stays within 0.3 m and 10 degrees to the end."""
    pos, yaw = history.errors()
    bad = np.flatnonzero((pos >= 0.3) | (yaw >= 10 * DEG))
    if bad.size and bad[-1] == len(pos) - 1:
        return None
    first = history.t[bad[-1] + 1] if bad.size else history.t[0]
    return max(0.0, float(first - since))


def stub(name: str) -> Any:
    def fn(*args: Any) -> Any:
        raise NotImplementedError

    fn.__name__ = fn.__qualname__ = name
    return fn


# ----------------------------------------------------------------------------- the filter run
def test_the_run_is_the_reference_drivers_run_on_the_same_seed() -> None:
    log, m = shipped("two_rooms_lidar")
    demo = model(n_particles=3000, seed=3)
    h = demo.history()
    rng = np.random.default_rng(3)
    start = ll.sample_free_poses(3000, m.free, m.grid, rng)
    track = ll.run_mcl(log, m, start, DEFAULT_PARAMS, rng, tracking=UNTEMPERED)
    np.testing.assert_array_equal(h.n_particles, track.n_particles)
    np.testing.assert_array_equal(h.w_slow, track.w_slow)
    np.testing.assert_array_equal(h.w_fast, track.w_fast)
    np.testing.assert_array_equal(h.updated, track.updated)
    np.testing.assert_allclose(h.pose, track.pose, atol=1e-9)
    np.testing.assert_array_equal(h.truth, log.scan_pose)
    for i in (0, 37, 200, log.n_scans - 1):  # at most `keep` of the scan's particles drawn
        cloud = demo.cloud(i)
        assert 0 < len(cloud) <= demo.keep and cloud.shape[1] == 3


def test_two_rooms_stay_bimodal_until_the_crate_then_the_cloud_is_on_the_robot() -> None:
    log, _ = shipped("two_rooms_lidar")
    notes = log.metadata["notes"]
    cx, cy = notes["symmetry_center"]
    demo = model()
    h = demo.history()

    def near(i: int, point: np.ndarray, radius: float) -> float:
        cloud = demo.cloud(i)
        return float(np.mean(np.hypot(*(cloud[:, :2] - point).T) < radius))

    i = int(np.searchsorted(h.t, 8.0))  # still ambiguous: a cluster at the truth and its image
    truth = h.truth[i, :2]
    image = np.array([2 * cx - truth[0], 2 * cy - truth[1]])
    assert near(i, truth, 1.0) > 0.2 and near(i, image, 1.0) > 0.2
    assert h.errors()[0][i] > 1.0  # the mean of two clusters is in neither
    after = converged_after(h, since=float(h.t[0]))
    assert after is not None and notes["symmetry_broken_t"] < after <= 15.0
    j = int(np.searchsorted(h.t, 16.0))
    assert near(j, h.truth[j, :2], 0.5) > 0.9
    assert h.n_particles.max() <= 5000
    # converged, the steps take the full likelihood and KLD shrinks the set (tempered to the
    # end it kept 1500-4000)
    soon = (h.t >= h.t[0] + after) & (h.t <= h.t[0] + after + 5.0)
    assert h.n_particles[soon].min() < 1000


def test_a_step_far_back_is_run_again_from_a_checkpoint_to_the_same_state() -> None:
    demo = model(n_particles=1000)
    demo.run(2 * CHECKPOINT + 5)
    again = model(n_particles=1000)
    for i in (CHECKPOINT + 7, 2 * CHECKPOINT):
        again.run(i)
        first, replayed = again.state(i), demo.state(i)
        np.testing.assert_array_equal(first.particles, replayed.particles)
        np.testing.assert_array_equal(first.weights, replayed.weights)


# ----------------------------------------------------------------------------- the kidnap
def carried_log(log: RunLog, at: int, to: int) -> RunLog:
    """``log`` as if the robot had been carried after scan ``at`` to where it was at ``to - 1``.

    Poses as complex numbers: ``x + iy`` and a unit ``e^(i theta)``; the odometry after the
    carry is the motion since ``to - 1`` (in that pose's frame), from the odometry at ``at``.
    """
    o = log.scan_odom_pose
    z = o[:, 0] + 1j * o[:, 1]
    turn = np.exp(1j * o[:, 2])
    local = (z[to:] - z[to - 1]) / turn[to - 1]  # the motion, in the frame of scan to - 1
    after = z[at] + turn[at] * local
    heading = np.angle(turn[at] * turn[to:] / turn[to - 1])
    odom = np.r_[o[: at + 1], np.column_stack([after.real, after.imag, heading])]
    t = np.r_[log.scan_t[: at + 1], log.scan_t[at] + log.scan_t[to:] - log.scan_t[to - 1]]
    return RunLog(
        name=f"{log.name}_carried", source=log.source, metadata=log.metadata,
        scan_geometry=log.scan_geometry, scan_t=t,
        scan_ranges=np.r_[log.scan_ranges[: at + 1], log.scan_ranges[to:]],
        scan_pose=np.r_[log.scan_pose[: at + 1], log.scan_pose[to:]],
        scan_odom_pose=odom,
    )  # fmt: skip


def test_a_kidnap_moves_the_truth_not_the_odometry_and_the_filter_is_not_told() -> None:
    log, m = shipped("two_rooms_lidar")
    demo = model(start="known", n_particles=2000)
    at = 160  # not a checkpoint: the state there is run again from scan 150's
    assert demo.history().errors()[0][at] < 0.3  # tracking; the whole run was run: it is cut
    kidnap = demo.kidnap(at)
    run = demo.played
    assert kidnap.at == at and run.kidnaps == (kidnap,)
    assert run.schedule[at + 1] == kidnap.scan_to and kidnap.scan_from == at
    # the truth jumps at least MIN_JUMP (less one scan's motion, < 0.1 m) ...
    jump = np.hypot(*(run.truth[at + 1, :2] - run.truth[at, :2]))
    assert kidnap.distance >= MIN_JUMP and jump > MIN_JUMP - 0.1
    # ... the odometry only moves as the log's did between the scans it goes on with
    o = log.scan_odom_pose
    step = np.hypot(*(run.odometry[at + 1, :2] - run.odometry[at, :2]))
    assert step == pytest.approx(np.hypot(*(o[kidnap.scan_to, :2] - o[kidnap.scan_to - 1, :2])))
    h = demo.history()
    assert h.errors()[0][at + 1] > MIN_JUMP - 0.5  # the estimate stays where the robot was
    # the demo's run is the reference driver's on a log where the robot was really carried
    spliced = carried_log(log, at, kidnap.scan_to)
    np.testing.assert_allclose(run.odometry, spliced.scan_odom_pose, atol=1e-9)
    np.testing.assert_allclose(run.t, spliced.scan_t, atol=1e-9)
    rng = np.random.default_rng(0)
    start = gaussian_poses(log.scan_pose[0], (0.3, 0.3, 0.2), 2000, rng)
    track = ll.run_mcl(spliced, m, start, DEFAULT_PARAMS, rng, tracking=UNTEMPERED)
    np.testing.assert_array_equal(h.n_particles, track.n_particles)
    np.testing.assert_allclose(h.pose, track.pose, atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_augmented_mcl_finds_the_robot_after_the_kidnap_button_and_plain_mcl_does_not(
    seed: int,
) -> None:
    """The lab room, tracking from the known start, carried after 20 s (seeds 0-3 alike).

    Within 15 s of the carry augmented MCL has an estimate within 0.3 m of the robot; plain MCL
    stays more than 1 m away. (In ``two_rooms`` the robot may be found in the mirror room.)
    """
    nearest = {}
    for augmented in (False, True):
        params = dataclasses.replace(DEFAULT_PARAMS, augmented=augmented)
        demo = model("lab_room_lidar", params=params, start="known", seed=seed)
        kidnap = demo.kidnap(200)
        h = demo.history()
        pos = h.errors()[0]
        assert kidnap.distance >= MIN_JUMP
        if not augmented:  # tracking before (augmented MCL's injections pull the mean at times)
            assert np.median(pos[150:201]) < 0.1
        window = (h.t > kidnap.t) & (h.t <= kidnap.t + 15.0)
        nearest[augmented] = float(pos[window].min())
        if augmented:  # it injected because w_fast fell below w_slow
            assert np.any(h.w_fast[window] < h.w_slow[window])
    assert nearest[True] < 0.3 and nearest[False] > 1.0


def test_the_recorded_kidnap_of_the_office_run_is_marked_and_augmented_mcl_recovers() -> None:
    log, _ = shipped("office_kidnap_lidar")
    (recorded,) = log.metadata["kidnaps"]
    demo = model("office_kidnap_lidar", start="known")
    times = demo.played.kidnap_times()
    assert len(times) == 1 and times[0] == pytest.approx(recorded["t"], abs=0.11)
    demo.params = dataclasses.replace(DEFAULT_PARAMS, augmented=True)
    after = converged_after(demo.history(), since=recorded["t"])
    assert after is not None and after <= 15.0


def test_a_later_kidnap_replaces_the_run_after_an_earlier_point() -> None:
    demo = model(n_particles=500)
    first = demo.kidnap(100)
    second = demo.kidnap(50, to=300)  # carried earlier: the first kidnap's scans are gone
    assert demo.kidnaps == (second,) and first not in demo.kidnaps
    assert demo.played.schedule[51] == 300 and demo.length == 51 + demo.log.n_scans - 300
    with pytest.raises(
        ValueError, match=rf"at must be an integer in 0\.\.{demo.length - 1}, found"
    ):
        demo.kidnap(demo.length)
    with pytest.raises(ValueError, match=r"to must be an integer in 1\.\.450, found 0"):
        demo.kidnap(10, to=0)


# ----------------------------------------------------------------------------- stubs, refusals
@pytest.mark.parametrize("missing", ["mcl_step", "sample_free_poses", "estimate_pose"])
def test_a_stub_says_it_is_not_implemented_instead_of_a_traceback(missing: str) -> None:
    fns = {f.__name__: f for f in FNS} | {missing: stub(missing)}
    log, m = shipped("two_rooms_lidar")
    box = global_localization_demo(
        log, m, fns["mcl_step"], fns["sample_free_poses"], fns["estimate_pose"], n_particles=200
    )
    demo = box.demo
    line = f"{missing} is not implemented yet"
    assert line in demo.status.value and demo.last_png.startswith(b"\x89PNG")
    assert demo.localization.history() is None
    demo.time.value = 20  # still no traceback, still a frame
    demo.kidnap.click()
    assert line in demo.status.value and demo.frames == 3
    if missing == "sample_free_poses":  # a known start does not need it
        demo.start.value = GlobalLocalizationWidget.STARTS[1]
        assert demo.localization.history() is not None and "error" in demo.status.value


def test_the_stub_line_is_shown_above_the_frame(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(display, "in_kernel", lambda: True)
    log, m = shipped("two_rooms_lidar")
    demo = global_localization_demo(log, m, stub("mcl_step"), *FNS[1:], n_particles=100).demo
    kinds = [(o["output_type"], o.get("name")) for o in demo.output.outputs]
    assert kinds == [("stream", "stdout"), ("display_data", None)]
    assert "mcl_step is not implemented yet" in demo.output.outputs[0]["text"]


def test_bad_settings_are_refused_with_their_name() -> None:
    log, m = shipped("two_rooms_lidar")
    with pytest.raises(ValueError, match="n_particles"):
        GlobalLocalization(log, m, *FNS, n_particles=0)
    with pytest.raises(ValueError, match="start must be 'global' or 'known'"):
        GlobalLocalization(log, m, *FNS, start="uniform")
    with pytest.raises(ValueError, match="mcl_map must be an MCLMap"):
        GlobalLocalization(log, np.zeros((3, 3)), *FNS)
    with pytest.raises(ValueError, match="keep"):
        GlobalLocalization(log, m, *FNS, keep=0)
    with pytest.raises(TypeError, match="step must be a function"):
        GlobalLocalization(log, m, None, *FNS[1:])
    with pytest.raises(ValueError, match=r"odometry must be finite poses of shape \(451, 3\)"):
        PlayedRun.of(log, np.zeros((450, 3)))
    with pytest.raises(ValueError, match="at least 2 scans"):
        PlayedRun.of(RunLog(name="empty", source="test"))


def test_a_step_that_returns_something_else_is_named() -> None:
    def mcl_step(*args: Any) -> Any:
        return args[0].particles, args[0].weights

    demo = model(n_particles=100)
    demo.step = mcl_step
    with pytest.raises(TypeError, match="mcl_step must return an MCLState, found tuple"):
        demo.run(3)


# ----------------------------------------------------------------------------- the widget
def rgb(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def test_moving_in_time_draws_on_the_kept_background_what_a_full_draw_shows() -> None:
    log, m = shipped("two_rooms_lidar")
    demo = global_localization_demo(log, m, *FNS, n_particles=1000).demo
    for k in (5, 9, 40, 12):
        demo.time.value = k
        everything = io.BytesIO()  # oracle: matplotlib's full draw (savefig draws every artist)
        demo.figure.savefig(everything, format="png")
        shown, full = rgb(demo.last_png), rgb(everything.getvalue())
        assert shown.shape == full.shape
        assert np.any(shown != full, axis=2).mean() < 1e-3, f"frame at scan {k}"
    assert demo.frames == 5 and demo.backgrounds == 1
    demo.kidnap.click()  # to a later part of the run: the time axis stays, no new background
    assert demo.backgrounds == 1
    assert "not told" in demo.status.value and demo.time.value == 13
    assert demo.time.max == demo.play.max == demo.localization.length - 1


def test_the_toggles_set_the_filter_and_restart_it_on_the_same_played_run() -> None:
    log, m = shipped("two_rooms_lidar")
    demo = global_localization_demo(log, m, *FNS, n_particles=1000).demo
    loc = demo.localization
    assert (loc.params.augmented, loc.params.kld) == (False, True)
    demo.time.value = 30
    demo.kidnap.click()
    schedule = loc.played.schedule.copy()
    demo.mode.value = "augmented MCL"
    assert loc.params.augmented and "augmented MCL injects" in demo.status.value
    demo.count.value = "fixed count"
    assert not loc.params.kld and set(loc.history(demo.time.value).n_particles) == {1000}
    demo.n.value = 500
    assert loc.n_particles == 500 and loc.history(demo.time.value).n_particles[0] == 500
    demo.start.value = "known start"
    assert loc.start == "known"
    np.testing.assert_array_equal(loc.played.schedule, schedule)  # the kidnap is kept


def test_the_same_seed_and_clicks_give_the_same_frames() -> None:
    log, m = shipped("two_rooms_lidar")

    def session(seed: int) -> tuple[bytes, Any]:
        demo = global_localization_demo(log, m, *FNS, n_particles=800, seed=seed).demo
        demo.time.value = 25
        demo.mode.value = "augmented MCL"
        demo.kidnap.click()
        demo.time.value = demo.time.value + 6
        return demo.last_png, demo.localization.history()

    (png_a, a), (png_b, b), (_, c) = session(1), session(1), session(2)
    assert png_a == png_b
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.n_particles, b.n_particles)
    assert not np.array_equal(a.pose, c.pose)
