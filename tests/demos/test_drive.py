"""Tests for labkit.demos.drive (the teleoperation demo).

The drive checks use an analytic oracle: from rest, with acceleration limit ``a`` and a forward
command ``v`` held for ``t > v / a`` seconds, the robot covers ``v t - v^2 / (2 a)`` metres along
its heading. The simulator ramps the speed once per pymunk substep (``h = 1 / (physics_hz *
substeps)``), which shifts that distance by at most ``v h / 2``; the tolerance allows for that
and for the contact solver, and nothing more.
"""

from __future__ import annotations

import math

import ipywidgets as widgets
import numpy as np
import pytest
from matplotlib.figure import Figure

from labkit.angles import normalize_angle
from labkit.demos import DriveDemo, DriveSession, drive_demo
from labkit.world.robot import RobotConfig
from labkit.world.worlds import World, load_world, parse_world

LAB_START = load_world("lab_room").start_pose


def open_room(
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    half: float = 4.0,
    movable_boxes: tuple[dict, ...] = (),
) -> World:
    """An empty square room of inner half-width ``half`` m centred on the origin."""
    h = half + 0.05
    return parse_world(
        {
            "format": "labkit-world/1",
            "name": "open_room",
            "origin": [-half - 1, -half - 1],
            "size": [2 * half + 2, 2 * half + 2],
            "walls": [
                {"points": [[-h, -h], [h, -h], [h, h], [-h, h]], "thickness": 0.1, "closed": True}
            ],
            "movable_boxes": list(movable_boxes),
            "start_pose": list(start),
        }
    )


def ramp_tolerance(session: DriveSession, v: float) -> float:
    """Discretisation allowance of the speed ramp (half a substep at speed ``v``) plus 0.5 mm."""
    h = 1.0 / (session.sim.physics_hz * session.sim.substeps)
    return abs(v) * h / 2 + 5e-4


# ----------------------------------------------------------------------------- DriveSession
@pytest.mark.parametrize(
    ("v", "seconds"), [(0.5, 2.0), (0.3, 1.0), (0.7, 3.0), (-0.4, 1.5)], ids=str
)
def test_straight_drive_covers_v_t_minus_the_ramp(v: float, seconds: float) -> None:
    theta0 = 0.7
    session = DriveSession(open_room(start=(-1.0, -1.0, theta0)), seed=0, laser=None)
    a = session.robot.max_accel
    assert seconds > abs(v) / a  # the ramp is over before the end
    start = session.pose
    session.drive(v, 0.0, seconds)
    expected = abs(v) * seconds - v**2 / (2 * a)
    moved = session.pose[:2] - start[:2]
    heading = np.array([math.cos(theta0), math.sin(theta0)])
    along = float(moved @ heading)
    across = float(moved @ np.array([-heading[1], heading[0]]))
    assert along == pytest.approx(math.copysign(expected, v), abs=ramp_tolerance(session, v))
    assert abs(across) < 1e-6
    assert abs(float(normalize_angle(session.pose[2] - theta0))) < 1e-6
    assert session.t == pytest.approx(seconds)


def test_drive_from_the_lab_room_start_moves_along_its_heading() -> None:
    session = DriveSession("lab_room", seed=0)
    session.drive(0.5, 0.0, 2.0)
    moved = session.pose[:2] - LAB_START[:2]
    assert np.hypot(*moved) == pytest.approx(0.5 * 2.0 - 0.5**2 / 2.0, abs=2e-3)
    assert math.atan2(moved[1], moved[0]) == pytest.approx(LAB_START[2], abs=1e-6)


def test_turning_in_place_turns_by_omega_t_minus_the_turn_ramp() -> None:
    session = DriveSession(open_room(), seed=0, laser=None)
    w, seconds = 1.0, 2.0
    alpha = session.robot.max_turn_accel
    session.drive(0.0, w, seconds)
    expected = w * seconds - w**2 / (2 * alpha)
    assert float(session.pose[2]) == pytest.approx(expected, abs=5e-3)
    assert np.hypot(*session.pose[:2]) < 1e-6
    session.reset()
    session.drive(0.0, -w, seconds)
    assert float(session.pose[2]) == pytest.approx(-expected, abs=5e-3)


def test_ramp_carries_over_between_drives() -> None:
    """Two drives of 1 s cover what one drive of 2 s covers: the speed is not reset."""
    one = DriveSession(open_room(), seed=0, laser=None)
    two = DriveSession(open_room(), seed=0, laser=None)
    one.drive(0.5, 0.0, 2.0)
    two.drive(0.5, 0.0, 1.0)
    two.drive(0.5, 0.0, 1.0)
    np.testing.assert_allclose(two.pose, one.pose, atol=1e-9)


def test_reset_restores_the_start_pose_exactly_and_replays() -> None:
    session = DriveSession("lab_room", seed=3, laser="kinect")
    start = session.pose
    np.testing.assert_allclose(start, LAB_START, atol=1e-12)
    first_scan = session.scan()[0].copy()
    session.drive(0.6, 1.2, 2.0)
    after = session.pose
    assert not np.array_equal(after, start)
    session.reset()
    assert np.array_equal(session.pose, start)
    assert np.array_equal(session.start_pose, start)
    assert session.t == 0.0
    assert session.path.shape == (1, 3)
    np.testing.assert_array_equal(session.scan()[0], first_scan)  # same noise stream
    session.drive(0.6, 1.2, 2.0)
    assert np.array_equal(session.pose, after)


def test_reset_puts_pushed_boxes_back() -> None:
    box = {"center": [1.0, 0.0], "size": [0.4, 0.4], "mass": 2.0, "friction": 0.4}
    world = open_room(movable_boxes=(box,))
    session = DriveSession(world, seed=0, laser=None)
    box0 = session.sim.box_polygons()[0].copy()
    session.drive(0.4, 0.0, 4.0)  # about 1.5 m: the box, 0.6 m ahead, is pushed
    assert session.sim.box_polygons()[0].mean(axis=0)[0] > 1.5
    session.reset()
    np.testing.assert_array_equal(session.sim.box_polygons()[0], box0)


def test_path_records_every_tick() -> None:
    session = DriveSession(open_room(), seed=0, laser=None)
    session.drive(0.2, 0.0, 0.5)
    session.drive(0.2, 0.5, 0.25)
    hz = session.sim.physics_hz
    assert session.path.shape == (1 + round(0.75 * hz), 3)
    assert np.array_equal(session.path[-1], session.pose)


@pytest.mark.parametrize("seconds", [-0.1, math.inf, math.nan])
def test_drive_rejects_bad_durations(seconds: float) -> None:
    session = DriveSession(open_room(), seed=0, laser=None)
    with pytest.raises(ValueError, match="seconds"):
        session.drive(0.1, 0.0, seconds)


def test_unknown_laser_name_is_an_error() -> None:
    with pytest.raises(ValueError, match="lidar360"):
        DriveSession("lab_room", laser="sonar")


def test_scan_is_none_without_a_laser_and_shaped_with_one() -> None:
    assert DriveSession(open_room(), laser=None).scan() is None
    ranges, geometry = DriveSession("lab_room", laser="kinect").scan()
    assert ranges.shape == (640,) and geometry.n_beams == 640


def test_draw_puts_the_robot_and_scan_on_the_axes() -> None:
    session = DriveSession("lab_room", seed=0)
    session.drive(0.3, 0.2, 1.0)
    with_scan = Figure().add_subplot()
    session.draw(with_scan, show_scan=True)
    without = Figure().add_subplot()
    session.draw(without, show_scan=False)
    assert len(with_scan.collections) > len(without.collections)
    x0, x1 = with_scan.get_xlim()
    assert x0 < session.pose[0] < x1
    assert "t = 1.0 s" in with_scan.get_title()


# ----------------------------------------------------------------------------- the widget
def _walk(widget: widgets.Widget) -> list[widgets.Widget]:
    out = [widget]
    for child in getattr(widget, "children", ()):
        out += _walk(child)
    return out


def test_drive_demo_builds_the_expected_widgets() -> None:
    box = drive_demo(world="lab_room", seed=0, laser="lidar360")
    assert isinstance(box, widgets.VBox)
    parts = _walk(box)
    sliders = [p for p in parts if isinstance(p, widgets.FloatSlider)]
    buttons = {p.description for p in parts if isinstance(p, widgets.Button)}
    checkboxes = [p for p in parts if isinstance(p, widgets.Checkbox)]
    outputs = [p for p in parts if isinstance(p, widgets.Output)]
    assert buttons == {"drive 0.5 s", "drive 2 s", "reset"}
    assert len(checkboxes) == 1 and checkboxes[0].value is True
    assert len(outputs) == 1
    cfg = RobotConfig()
    by_name = {s.description.split()[0]: s for s in sliders}
    assert set(by_name) == {"v", "ω"}
    assert (by_name["v"].min, by_name["v"].max) == (-cfg.max_speed, cfg.max_speed)
    assert (by_name["ω"].min, by_name["ω"].max) == (-cfg.max_turn_rate, cfg.max_turn_rate)
    assert box.demo.frames == 1 and box.demo.last_png.startswith(b"\x89PNG")


def test_sliders_follow_a_custom_robot() -> None:
    robot = RobotConfig(max_speed=0.25, max_turn_rate=1.0)
    demo = DriveDemo(DriveSession("lab_room", robot=robot))
    assert (demo.v.min, demo.v.max) == (-0.25, 0.25)
    assert (demo.omega.min, demo.omega.max) == (-1.0, 1.0)
    assert -0.25 <= demo.v.value <= 0.25


def test_buttons_drive_reset_and_redraw() -> None:
    demo = DriveDemo(DriveSession("lab_room", seed=0))
    start = demo.session.pose
    demo.v.value, demo.omega.value = 0.5, 0.0
    demo.drive_long.click()
    assert demo.session.t == pytest.approx(2.0)
    moved = demo.session.pose[:2] - start[:2]
    assert np.hypot(*moved) == pytest.approx(0.875, abs=2e-3)
    demo.drive_short.click()
    assert demo.session.t == pytest.approx(2.5)
    assert demo.frames == 3
    assert "t = 2.5 s" in demo.status.value
    demo.show_scan.value = False  # toggling the checkbox redraws
    assert demo.frames == 4
    demo.reset.click()
    assert np.array_equal(demo.session.pose, start)
    assert demo.session.t == 0.0 and demo.frames == 5
