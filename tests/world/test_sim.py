"""The simulator against independent oracles: geometry, kinematics, and repeatability."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from labkit.world import (
    LaserConfig,
    OdometryConfig,
    RobotConfig,
    Scripted,
    Simulator,
    load_log,
    save_log,
)
from labkit.world.worlds import parse_world

RADIUS = RobotConfig().radius


def room(walls=(), obstacles=(), movable=(), start=(0.0, 0.0, 0.0), half=3.0, thickness=0.1):
    """A closed square room of inner half-width ``half`` centred on the origin."""
    h = half + thickness / 2
    data = {
        "format": "labkit-world/1",
        "name": "test_room",
        "origin": [-half - 1, -half - 1],
        "size": [2 * half + 2, 2 * half + 2],
        "walls": [
            {
                "points": [[-h, -h], [h, -h], [h, h], [-h, h]],
                "thickness": thickness,
                "closed": True,
            },
            *walls,
        ],
        "obstacles": list(obstacles),
        "movable_boxes": list(movable),
        "start_pose": list(start),
    }
    return parse_world(data)


def quiet_sim(world, **kw):
    """A simulator without sensor noise (noise is tested in test_laser_model.py and others)."""
    kw.setdefault("laser", None)
    kw.setdefault("ips", None)
    kw.setdefault("odometry", None)
    return Simulator(world, rng=np.random.default_rng(0), **kw)


def point_segment_distance(p, a, b):
    """Plain-Python distance from point p to segment ab (the test's own oracle)."""
    ax, ay = a
    bx, by = b
    px, py = p
    dx, dy = bx - ax, by - ay
    t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)
    t = min(1.0, max(0.0, t))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


# ----------------------------------------------------------------------------- tunnelling
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    heading=st.floats(-math.pi, math.pi),
    offset=st.floats(-1.5, 1.5),
    speed_request=st.sampled_from([0.7, 5.0, 1e3]),
    thickness=st.sampled_from([0.01, 0.03, 0.1]),
)
def test_robot_never_passes_through_a_thin_wall(heading, offset, speed_request, thickness):
    # A thin wall along x = 0 splits the room; the robot starts left of it at full throttle,
    # aimed anywhere (at the wall or away from it), with commands beyond every limit.
    wall = {"points": [[0.0, -2.9], [0.0, 2.9]], "thickness": thickness}
    world = room(walls=[wall], start=(-1.0, offset, heading))
    sim = quiet_sim(world)
    face = -thickness / 2  # the wall's left face
    worst = np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # clipping warnings are tested elsewhere
        for tick in range(300):
            turn = 3.14 if tick > 150 else 0.0  # then grind along it while turning
            sim.step(speed_request, turn)
            x, _y, _ = sim.pose()
            worst = min(worst, face - x)
    # The centre never gets closer to the wall face than the radius (less a millimetre of
    # contact slop), so it never crosses.
    assert worst >= RADIUS - 2e-3


@pytest.mark.parametrize("angle_deg", [0, 20, 45, 70, 89])
def test_full_speed_into_a_corner_stays_clear_of_both_walls(angle_deg):
    world = room(half=2.0, start=(0.0, 0.0, math.radians(angle_deg)))
    sim = quiet_sim(world)
    inner = 2.0
    for _ in range(600):
        sim.step(0.7, 0.0)
        x, y, _ = sim.pose()
        assert inner - x >= RADIUS - 2e-3
        assert inner - y >= RADIUS - 2e-3


def test_robot_stays_clear_of_a_circle_and_a_rotated_box():
    obstacles = [
        {"type": "circle", "center": [1.5, 0.0], "radius": 0.3},
        {"type": "box", "center": [0.0, 1.5], "size": [1.0, 0.2], "angle": 0.7},
    ]
    world = room(obstacles=obstacles, start=(0.0, 0.0, 0.0))
    box = world.obstacles[1].polygon()
    for heading, target in ((0.0, "circle"), (math.pi / 2, "box")):
        sim = quiet_sim(world)
        sim._body.angle = heading  # aim straight at the obstacle
        for _ in range(400):
            sim.step(0.7, 0.0)
            p = sim.pose()[:2]
            if target == "circle":
                assert math.hypot(p[0] - 1.5, p[1]) >= 0.3 + RADIUS - 2e-3
            else:
                edges = zip(box, np.roll(box, -1, axis=0), strict=True)
                assert min(point_segment_distance(p, a, b) for a, b in edges) >= RADIUS - 2e-3


# ----------------------------------------------------------------------------- kinematics
def test_straight_line_follows_the_acceleration_ramp():
    cfg = RobotConfig()
    world = room(half=5.0, start=(-4.0, 0.0, 0.0))
    sim = quiet_sim(world)
    v, a = 0.5, cfg.max_accel
    for _ in range(200):  # 2 s
        sim.step(v, 0.0)
    t = 2.0
    expected = v * t - v * v / (2 * a)  # ramp to v at a, then cruise (t > v / a)
    x, y, th = sim.pose()
    assert x - (-4.0) == pytest.approx(expected, abs=0.01)
    assert abs(y) < 1e-3 and abs(th) < 1e-3


def test_constant_twist_traces_a_circle_of_radius_v_over_omega():
    world = room(half=4.0, start=(0.0, -1.0, 0.0))
    sim = quiet_sim(world)
    v, w = 0.4, 0.4  # radius 1 m, centred on (0, 0)
    for _ in range(100):  # let the ramps settle
        sim.step(v, w)
    dists = []
    for _ in range(800):
        sim.step(v, w)
        x, y, _ = sim.pose()
        dists.append(math.hypot(x, y))
    # The ramp shifts the circle's centre a little; its radius is v / omega.
    d = np.array(dists)
    centre_shift = (d.max() - d.min()) / 2
    assert (d.max() + d.min()) / 2 == pytest.approx(v / w, abs=0.02)
    assert centre_shift < 0.1


def test_commands_beyond_limits_are_clipped_with_one_warning():
    sim = quiet_sim(room())
    with pytest.warns(UserWarning, match=r"exceeds the robot's limits"):
        sim.step(2.0, -10.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.step(3.0, 0.0)  # counted, not warned again
    log = sim.log()
    assert log.cmd.tolist() == [[0.7, -3.14], [0.7, 0.0]]
    assert log.metadata["clipped_commands"] == 2


@pytest.mark.parametrize(
    ("v", "w", "name"),
    [
        (math.nan, 0.0, "v"),
        (0.0, math.inf, "omega"),
        ("fast", 0.0, "v"),
        (0.1, None, "omega"),
        (10**400, 0.0, "v"),  # an int beyond float's range
        (0.0, np.float32("nan"), "omega"),
    ],
)
def test_bad_commands_raise_naming_the_argument(v, w, name):
    sim = quiet_sim(room())
    with pytest.raises(ValueError, match=rf"command {name} must be"):
        sim.step(v, w)


def test_simulator_requires_a_generator():
    with pytest.raises(TypeError, match=r"numpy\.random\.Generator"):
        Simulator(room(), rng=0)


def test_sensor_rate_must_divide_physics_rate():
    bad = LaserConfig(n_beams=4, fov=math.pi, range_min=0.1, range_max=4.0, rate_hz=7.0)
    with pytest.raises(ValueError, match=r"laser.rate_hz must divide physics_hz=100"):
        Simulator(room(), rng=np.random.default_rng(0), laser=bad)


def test_sensors_fire_at_their_rates():
    sim = Simulator(room(), rng=np.random.default_rng(0))
    for _ in range(300):  # 3 s
        sim.step(0.0, 0.0)
    log = sim.log()
    assert len(log.true_t) == 301
    assert len(log.scan_t) == 31  # 10 Hz, including t = 0
    assert len(log.odom_t) == 61  # 20 Hz
    assert len(log.ips_t) == 16  # 5 Hz
    np.testing.assert_allclose(np.diff(log.scan_t), 0.1, atol=1e-12)


# ----------------------------------------------------------------------------- pushing
def test_robot_pushes_a_movable_box_but_not_a_static_one():
    movable = [{"center": [1.0, 0.0], "size": [0.4, 0.4], "mass": 3.0, "friction": 0.5}]
    world = room(movable=movable, start=(0.0, 0.0, 0.0))
    sim = quiet_sim(world)
    for _ in range(300):
        sim.step(0.4, 0.0)
    box = sim.box_polygons()[0].mean(axis=0)
    robot = sim.pose()
    travel = 0.4 * 3.0 - 0.4**2 / (2 * RobotConfig().max_accel)  # ramp, then cruise
    gap = 1.0 - 0.2 - RADIUS  # from the bumper to the box face at the start
    assert box[0] == pytest.approx(1.0 + travel - gap, abs=0.03)  # pushed the rest of the way
    assert abs(box[1]) < 0.1
    assert box[0] - robot[0] >= 0.2 + RADIUS - 5e-3  # still in front, not overlapped

    static = [{"type": "box", "center": [1.0, 0.0], "size": [0.4, 0.4]}]
    sim = quiet_sim(room(obstacles=static))
    for _ in range(300):
        sim.step(0.4, 0.0)
    assert sim.pose()[0] <= 0.8 - RADIUS + 2e-3


# ----------------------------------------------------------------------------- sensing
def test_scan_in_sim_equals_analytic_distance_to_the_room_walls():
    half, thickness = 3.0, 0.1
    x0, y0, th = 0.4, -0.7, 0.3
    world = room(half=half, thickness=thickness, start=(x0, y0, th))
    laser = LaserConfig(n_beams=360, fov=2 * math.pi, range_min=0.05, range_max=20.0)
    sim = Simulator(world, rng=np.random.default_rng(0), laser=laser, odometry=None, ips=None)
    ranges = sim.log().scan_ranges[0]
    angles = th + laser.geometry().angles()
    # Distance from (x0, y0) to the inner faces x = +-half, y = +-half along each ray.
    with np.errstate(divide="ignore"):
        tx = np.where(np.cos(angles) > 0, half - x0, -half - x0) / np.cos(angles)
        ty = np.where(np.sin(angles) > 0, half - y0, -half - y0) / np.sin(angles)
    expected = np.minimum(np.where(tx > 0, tx, np.inf), np.where(ty > 0, ty, np.inf))
    np.testing.assert_allclose(ranges, expected, rtol=0, atol=1e-9)


def test_noiseless_odometry_is_the_true_motion_in_the_odom_frame():
    world = room(half=4.0, start=(1.0, -0.5, 0.8))
    sim = Simulator(
        world,
        rng=np.random.default_rng(0),
        laser=None,
        ips=None,
        odometry=OdometryConfig.noiseless(),
    )
    controller = Scripted([(2.0, 0.4, 0.6), (1.0, -0.3, 0.0), (2.0, 0.5, -1.2)])
    log = sim.run(controller, 5.0)
    start = log.true_pose[0]
    true_at_odom = log.true_pose[np.searchsorted(log.true_t, log.odom_t - 1e-9)]
    c, s = math.cos(start[2]), math.sin(start[2])
    dx, dy = true_at_odom[:, 0] - start[0], true_at_odom[:, 1] - start[1]
    expected_x = c * dx + s * dy
    expected_y = -s * dx + c * dy
    # The odometer integrates 20 Hz increments of an arc with the midpoint heading: exact to
    # second order in the step, so millimetres over 5 s.
    np.testing.assert_allclose(log.odom_pose[:, 0], expected_x, atol=5e-3)
    np.testing.assert_allclose(log.odom_pose[:, 1], expected_y, atol=5e-3)
    dth = np.angle(np.exp(1j * (log.odom_pose[:, 2] - (true_at_odom[:, 2] - start[2]))))
    assert np.max(np.abs(dth)) < 1e-6


# ----------------------------------------------------------------------------- repeatability
def _drive(seed):
    sim = Simulator("office", rng=np.random.default_rng(seed))
    controller = Scripted([(1.5, 0.5, 0.0), (1.0, 0.2, 1.0), (1.5, 0.6, -0.4)])
    return sim.run(controller, 4.0)


FIELDS = ("true_t", "true_pose", "cmd", "odom_pose", "odom_twist", "scan_ranges", "ips_pose")


def test_same_seed_same_commands_give_a_bit_identical_log(tmp_path):
    a, b = _drive(11), _drive(11)
    for f in FIELDS:
        assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True), f
    # and the file written from it is byte-identical too
    pa, pb = save_log(a, tmp_path / "a.npz"), save_log(b, tmp_path / "b.npz")
    assert load_log(pa).same_data(load_log(pb))


def test_a_different_seed_changes_the_noise_but_not_the_physics():
    a, b = _drive(11), _drive(12)
    assert np.array_equal(a.true_pose, b.true_pose)  # noise does not push the robot
    assert not np.array_equal(a.scan_ranges, b.scan_ranges, equal_nan=True)
    assert not np.array_equal(a.ips_pose, b.ips_pose)


# ----------------------------------------------------------------------------- carrying
def compose(a, b):
    """Pose b expressed in the frame of pose a, back in a's parent frame (the test's own)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]])


def relative(a, b):
    """Pose b in the frame of pose a: the inverse of compose."""
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, b[2] - a[2]])


def carried_run(t_carry, to, duration=4.0):
    """Drive in an 8 m x 8 m room with noiseless odometry, carried to ``to`` at ``t_carry``."""
    sim = Simulator(
        room(half=4.0, start=(-2.0, -2.0, 0.3)),
        rng=np.random.default_rng(0),
        laser=None,
        ips=None,
        odometry=OdometryConfig.noiseless(),
    )
    controller = Scripted([(2.5, 0.4, 0.3), (9.0, 0.3, -0.5)])
    sim.run(controller, t_carry)
    sim.carry(to)
    return sim.run(controller, duration - t_carry)


def angle_error(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


@pytest.mark.parametrize("t_carry", [2.0, 2.02])  # on an odometry tick, and between two
def test_carry_moves_the_truth_and_the_odometry_sees_only_the_wheels(t_carry):
    to = np.array([2.0, 1.5, 2.0])
    log = carried_run(t_carry, to)
    k = round(t_carry * 100)
    assert log.true_t[k] == pytest.approx(t_carry)
    before, after = log.true_pose[k], log.true_pose[k + 1]
    (kidnap,) = log.metadata["kidnaps"]
    assert kidnap == {"t": log.true_t[k], "from": before.tolist(), "to": to.tolist()}
    # the truth jumps: picked up at `before`, one tick later next to `to`, at rest
    assert math.dist(before[:2], after[:2]) > 4.0
    assert math.dist(after[:2], to[:2]) < 1e-3 and angle_error(after[2], to[2]) < 1e-3
    # put down at rest: the speed ramps up again from 0 (max_accel 1 m/s^2), not 0.3 m/s on
    rest = 0.5 * RobotConfig().max_accel * 0.2**2
    assert math.dist(log.true_pose[k + 20][:2], after[:2]) < rest + 1e-3
    # noiseless odometry = the wheels' motion: before the carry, the motion since the start;
    # after it, the motion up to the carry, then the motion since being put down
    i_last = int(np.searchsorted(log.odom_t, t_carry + 1e-9)) - 1  # last reading before
    for i, t in enumerate(log.odom_t):
        j = int(np.argmin(np.abs(log.true_t - t)))
        if i <= i_last:
            expected = relative(log.true_pose[0], log.true_pose[j])
        else:
            wheels = relative(log.true_pose[0], before)
            expected = compose(wheels, relative(to, log.true_pose[j]))
        assert log.odom_pose[i][:2] == pytest.approx(expected[:2], abs=5e-3), t
        assert angle_error(log.odom_pose[i][2], expected[2]) < 1e-6, t
    # across the jump the odometry moves by what the wheels did in one 0.05 s reading
    step = math.dist(log.odom_pose[i_last][:2], log.odom_pose[i_last + 1][:2])
    assert step < 0.3 * 0.05 + 1e-3


def test_carry_draws_no_random_numbers_and_changes_nothing_before_it():
    def drive(carry):
        sim = Simulator("office", rng=np.random.default_rng(5))
        controller = Scripted([(2.0, 0.4, 0.0), (9.0, 0.2, 0.5)])
        sim.run(controller, 2.0)
        if carry:
            sim.carry([16.5, 9.0, 1.0])
        return sim.run(controller, 2.0)

    a, b = drive(carry=True), drive(carry=False)
    assert "kidnaps" not in b.metadata  # a run without a carry has no such key
    for stream in ("true", "odom", "scan", "ips"):
        t = getattr(a, f"{stream}_t")
        assert np.array_equal(t, getattr(b, f"{stream}_t"))
        upto = t <= 2.0 + 1e-9
        assert upto.sum() > 1 and (~upto).sum() > 1
        for f in FIELDS:
            if f.startswith(stream):
                assert np.array_equal(getattr(a, f)[upto], getattr(b, f)[upto], equal_nan=True), f
    # after it, the same noise draws: IPS errors about the (different) true poses are equal
    ea = a.ips_pose[:, :2] - a.pose_at(a.ips_t)[:, :2]
    eb = b.ips_pose[:, :2] - b.pose_at(b.ips_t)[:, :2]
    np.testing.assert_allclose(ea, eb, atol=1e-9)


@pytest.mark.parametrize(
    ("pose", "words"),
    [
        ((1.0, 0.0, 0.0), "overlapping 'obstacles[0]'"),  # on the static box
        ((-1.0, 1.0, 0.0), "overlapping 'movable_boxes[0]'"),
        ((2.95, 0.0, 0.0), "overlapping 'walls[0]'"),  # its bumper in the wall
        ((9.0, 0.0, 0.0), "inside the world's area, found it outside it"),
        ((1.0, 2.0), "shape (3,)"),
        ((1.0, math.nan, 0.0), "finite"),
    ],
)
def test_carry_refuses_a_place_the_robot_cannot_be(pose, words):
    world = room(
        obstacles=[{"type": "box", "center": [1.0, 0.0], "size": [0.4, 0.4]}],
        movable=[{"center": [-1.0, 1.0], "size": [0.4, 0.4]}],
    )
    sim = quiet_sim(world)
    with pytest.raises(ValueError, match=r"Simulator\.carry: pose") as info:
        sim.carry(pose)
    assert words in str(info.value)
    assert sim.pose().tolist() == [0.0, 0.0, 0.0] and "kidnaps" not in sim.metadata()


def test_carry_wraps_the_heading_and_puts_the_robot_where_the_boxes_are_now():
    world = room(movable=[{"center": [1.0, 0.0], "size": [0.4, 0.4], "mass": 1.0}])
    sim = quiet_sim(world)
    for _ in range(300):  # push the box well away from where it started
        sim.step(0.5, 0.0)
    pushed = sim.box_polygons()[0].mean(axis=0)
    assert pushed[0] > 1.0 + 0.2 + RADIUS + 0.2  # its start spot is free for the robot now
    sim.carry([1.0, 0.0, 4.0])  # where the box was: free now
    assert sim.pose()[2] == pytest.approx(4.0 - 2 * math.pi)
    assert sim.metadata()["kidnaps"][0]["to"][2] == pytest.approx(4.0 - 2 * math.pi)
    with pytest.raises(ValueError, match="movable_boxes"):
        sim.carry([*pushed, 0.0])
