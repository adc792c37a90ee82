"""The two_rooms world and its run: a real symmetry, broken by one crate the robot sees late.

The symmetry is computed here from the world file itself: the half turn about the door's
centre, ``(x, y) -> (14 - x, 6.4 - y)``, applied to every solid, to the ground-truth raster and
to noiseless lidar scans. Nothing is copied from the file into the expectations.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from world_shapes import point_polygon_distance, solids_of

from labkit.grid import GridSpec
from labkit.world import load_log, load_world, occupancy_raster
from labkit.world.laser import lidar360_config
from labkit.world.laser_model import simulate_scan
from labkit.world.make_logs import LOGS_DIR, RUNS
from labkit.world.worlds import parse_world

WORLD = load_world("two_rooms")
CENTER = WORLD.origin + WORLD.size / 2  # the half turn is about the middle of the area
CRATE = "obstacles[12]"
QUIET = lidar360_config(range_noise_std=0.0, dropout_prob=0.0)
RANGE = QUIET.range_max
RUN = load_log(LOGS_DIR / "two_rooms_lidar.npz")


def turned(points):
    """Points (..., 2) turned half a turn about CENTER."""
    return 2 * CENTER - np.asarray(points, dtype=float)


def turned_pose(pose):
    """The pose whose scan the half turn makes identical: (2 cx - x, 2 cy - y, theta + pi)."""
    x, y, th = pose
    return np.array([2 * CENTER[0] - x, 2 * CENTER[1] - y, (th + 2 * math.pi) % math.tau - math.pi])


def same_solid(a, b, tol=1e-9):
    (ka, ga), (kb, gb) = a, b
    if ka != kb or len(ga) != len(gb):
        return False
    if ka == "circle":
        return bool(np.allclose(ga, gb, atol=tol, rtol=0))
    # the same vertex set, in any order
    return all(np.min(np.linalg.norm(gb - v, axis=1)) < tol for v in ga)


def without_crate():
    doc = WORLD.to_dict()
    index = int(CRATE.split("[")[1].rstrip("]"))
    doc["obstacles"] = [o for i, o in enumerate(doc["obstacles"]) if i != index]
    return parse_world(doc, source="two_rooms without the crate")


def crate_polygon():
    (poly,) = [g for label, _, g in solids_of(WORLD) if label == CRATE]
    return poly


def distance_to_polygon(points, poly):
    """Distance from each point (N, 2) to a convex polygon, 0 inside, metres."""
    return np.array([point_polygon_distance(p, poly) for p in points])


def noiseless_scan(world, pose):
    """The lidar's scan without noise or dropouts: +inf where nothing is within range."""
    return simulate_scan(
        QUIET, pose, world.static_segments, world.static_circles, np.random.default_rng(0)
    )


def differ(ra, rb, tol=0.05):
    """Whether two scans differ by more than tol on some beam (inf and inf agree)."""
    with np.errstate(invalid="ignore"):  # inf - inf
        close = np.abs(ra - rb) <= tol
    return bool(np.any(~(close | (np.isinf(ra) & np.isinf(rb)))))


def scans_differ(world, a, b):
    """Whether the noiseless scans from poses a and b in ``world`` differ."""
    return differ(noiseless_scan(world, a), noiseless_scan(world, b))


# ----------------------------------------------------------------------------- the world
def test_every_solid_but_the_crate_has_its_half_turn_image_in_the_world():
    everything = solids_of(WORLD)
    lonely = []
    for label, kind, geom in everything:
        image = (kind, np.r_[turned(geom[:2]), geom[2]] if kind == "circle" else turned(geom))
        if not any(same_solid(image, (k, g)) for _, k, g in everything):
            lonely.append(label)
    assert lonely == [CRATE]
    # and the crate's image is empty floor: it overlaps no solid's area
    image = turned(crate_polygon())
    occ = occupancy_raster(WORLD, GridSpec.covering(*WORLD.bounds, resolution=0.05), "center")
    ix = ((image[:, 0] - WORLD.origin[0]) / 0.05).astype(int)
    iy = ((image[:, 1] - WORLD.origin[1]) / 0.05).astype(int)
    assert not occ[iy.min() : iy.max() + 1, ix.min() : ix.max() + 1].any()


def test_the_two_rooms_are_one_room_turned_and_joined_by_a_door():
    # the half turn maps the area onto itself
    assert tuple(turned(WORLD.origin)) == pytest.approx(tuple(WORLD.origin + WORLD.size))
    # the door: the wall between the rooms (x = CENTER) is open only around the centre
    g = GridSpec.covering(*WORLD.bounds, resolution=0.05)
    occ = occupancy_raster(WORLD, g)
    column = occ[:, int((CENTER[0] - g.origin_x) / g.resolution)]
    y = g.origin_y + (np.arange(g.height) + 0.5) * g.resolution
    inside = (y > 0.3) & (y < WORLD.size[1] - 0.3)
    gap = y[inside & ~column]
    assert gap.min() > CENTER[1] - 0.6 and gap.max() < CENTER[1] + 0.6
    assert gap.max() - gap.min() > 2 * 0.177 + 0.3  # the robot fits through


@pytest.mark.parametrize("resolution", [0.025, 0.04, 0.05, 0.08, 0.1, 0.2])
def test_raster_is_symmetric_except_at_the_crate(resolution):
    # The default "area" raster, the one maps are graded against. ("center" mode decides a cell
    # whose centre lies exactly on an edge by rounding, e.g. the wall face y = 0.125 at 0.05 m.)
    g = GridSpec.covering(*WORLD.bounds, resolution=resolution)
    assert (g.width * resolution, g.height * resolution) == pytest.approx(tuple(WORLD.size))
    occ = occupancy_raster(WORLD, g)
    bare = occupancy_raster(without_crate(), g)
    assert np.array_equal(bare, bare[::-1, ::-1])  # the half turn of the grid
    crate = occ & ~bare
    assert crate.sum() > 0 and np.array_equal(occ, bare | crate)
    differs = occ != occ[::-1, ::-1]
    assert np.array_equal(differs, crate | crate[::-1, ::-1])


def test_the_lidar_cannot_tell_the_rooms_apart_away_from_the_crate():
    rng = np.random.default_rng(3)
    g = GridSpec.covering(*WORLD.bounds, resolution=0.05)
    free = ~occupancy_raster(WORLD, g)
    xy = rng.uniform(WORLD.origin, WORLD.origin + WORLD.size, size=(400, 2))
    ix, iy = ((xy - WORLD.origin) / 0.05).astype(int).T
    poses = np.column_stack([xy, rng.uniform(-np.pi, np.pi, len(xy))])[free[iy, ix]]
    clearance = np.minimum(
        distance_to_polygon(poses[:, :2], crate_polygon()),
        distance_to_polygon(poses[:, :2], turned(crate_polygon())),
    )
    far = poses[clearance > RANGE]
    assert len(far) >= 30
    for p in far:
        a, b = noiseless_scan(WORLD, p), noiseless_scan(WORLD, turned_pose(p))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)  # inf where both see nothing
    # within a metre of the crate, in its room, the scans tell the rooms apart
    near = poses[
        (distance_to_polygon(poses[:, :2], crate_polygon()) < 1.0) & (poses[:, 0] < CENTER[0])
    ]
    assert len(near) >= 5
    assert all(scans_differ(WORLD, p, turned_pose(p)) for p in near)


# ----------------------------------------------------------------------------- the run
def test_run_has_the_lidar_and_rates_of_office_lidar():
    office = load_log(LOGS_DIR / "office_lidar.npz")
    for key in ("laser", "odometry", "ips", "physics_hz", "control_hz", "robot"):
        assert RUN.metadata[key] == office.metadata[key], key
    assert RUN.scan_geometry == office.scan_geometry
    for stream in ("scan_t", "odom_t", "ips_t", "true_t"):
        assert np.diff(getattr(RUN, stream)) == pytest.approx(np.diff(getattr(office, stream))[0])
    assert RUN.metadata["world"] == "two_rooms"


def test_run_is_ambiguous_for_over_10_s_then_the_robot_sees_the_crate():
    bare = without_crate()
    broken_at = next(
        t
        for t, p in zip(RUN.scan_t, RUN.scan_pose, strict=True)
        if scans_differ(WORLD, p, turned_pose(p))
    )
    notes = RUN.metadata["notes"]
    assert notes["symmetry_broken_t"] == pytest.approx(broken_at)
    assert notes["symmetry_feature"] == CRATE
    assert notes["symmetry_center"] == pytest.approx(CENTER.tolist())
    assert broken_at >= 10.0
    before = RUN.true_t <= broken_at
    assert RUN.true_pose[before, 0].max() < CENTER[0] - 1.0  # all that time in the west room
    path = np.sum(np.linalg.norm(np.diff(RUN.true_pose[before, :2], axis=0), axis=1))
    assert path > 3.0  # and moving, so that the filter narrows down to the two clusters
    # what breaks it is the robot seeing the crate itself: the first scan the crate changes
    first_seen = next(
        t
        for t, p in zip(RUN.scan_t, RUN.scan_pose, strict=True)
        if differ(noiseless_scan(WORLD, p), noiseless_scan(bare, p))
    )
    assert first_seen == broken_at
    # later it goes through the door and round the east room
    assert RUN.true_pose[:, 0].max() > CENTER[0] + 3.0


def test_run_is_small_enough_to_ship():
    (spec,) = [r for r in RUNS if r.name == "two_rooms_lidar"]
    assert (LOGS_DIR / "two_rooms_lidar.npz").stat().st_size < 2.5e6
    assert RUN.duration == pytest.approx(spec.duration)
