"""Tests for labkit.world.world_layout: solids inside the area, clear of one another, room to start.

Each case moves one solid of the small valid world (world_docs.py) and checks that the error
names the file and the fields involved.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from world_docs import append_to, cases, load_error, mini_world, mutated_error, set_at

from labkit.world.robot import RobotConfig
from labkit.world.world_layout import DEFAULT_ROBOT_RADIUS, OUTSIDE_AREA, robot_overlap
from labkit.world.worlds import WorldFormatError, parse_world

# (id, mutation, fields the message must name, words it must contain)
BAD_LAYOUTS = [
    (
        "overlapping obstacles",
        set_at("obstacles[2].center", [2.2, 2.1]),
        ["obstacles[2]", "obstacles[0]"],
        ["overlap"],
    ),
    (
        "overlapping circle and polygon",
        set_at("obstacles[2].center", [3.3, 1.3]),
        ["obstacles[2]", "obstacles[1]"],
        ["overlap"],
    ),
    (
        "movable box on an obstacle",
        set_at("movable_boxes[0].center", [3.3, 1.2]),
        ["movable_boxes[0]", "obstacles[1]"],
        ["overlap"],
    ),
    (
        "movable box in a wall",
        set_at("movable_boxes[0].center", [5.45, 1.2]),
        ["movable_boxes[0]", "walls[0]"],
        ["overlap"],
    ),
    (
        "circle outside the area",
        set_at("obstacles[2].center", [5.9, 2.5]),
        ["obstacles[2]"],
        ["outside", "x in [0, 6]", "y in [0, 4]"],
    ),
    (
        "box outside the area",
        set_at("obstacles[0].center", [-0.5, 2.0]),
        ["obstacles[0]"],
        ["outside"],
    ),
    (
        "wall outside the area",
        append_to("walls", {"points": [[1.0, 3.98], [3.0, 3.98]], "thickness": 0.1}),
        ["walls[1]"],
        ["outside"],
    ),
    (
        "start inside a wall",
        set_at("start_pose", [0.5, 2.0, 0.0]),
        ["start_pose", "walls[0]"],
        ["[0.5, 2.0]"],
    ),
    (
        "start inside an obstacle",
        set_at("start_pose", [2.0, 2.0, 0.0]),
        ["start_pose", "obstacles[0]"],
        ["[2.0, 2.0]"],
    ),
    (
        "start within robot radius of a movable box",
        set_at("start_pose", [4.5, 1.5, 0.0]),
        ["start_pose", "movable_boxes[0]"],
        ["0.177"],
    ),
    (
        "start within robot radius of a circle",
        set_at("start_pose", [4.0, 2.05, 0.0]),
        ["start_pose", "obstacles[2]"],
        ["0.177"],
    ),
    (
        "start outside the area",
        set_at("start_pose", [7.0, 2.0, 0.0]),
        ["start_pose"],
        ["[7.0, 2.0]", "area"],
    ),
    (
        "robot sticking out of the area",
        set_at("start_pose", [0.1, 2.0, 0.0]),
        ["start_pose"],
        ["[0.1, 2.0]", "area"],
    ),
]


@pytest.mark.parametrize(("mutate", "fields", "words"), cases(BAD_LAYOUTS))
def test_bad_layout_is_reported_with_file_and_fields(tmp_path, mutate, fields, words):
    path, msg = mutated_error(tmp_path, mutate)
    assert str(path) in msg
    for f in fields:
        assert f"'{f}'" in msg, msg
    for word in words:
        assert word in msg, msg


def test_robot_radius_is_used_for_the_start_check():
    d = mini_world()
    d["start_pose"] = [1.2, 1.2, 0.0]  # 0.65 m from the wall's inner faces
    parse_world(d, robot_radius=0.6)
    with pytest.raises(WorldFormatError, match="start_pose"):
        parse_world(d, robot_radius=0.7)


@pytest.mark.parametrize(
    "obstacle",
    [
        {"type": "box", "center": [5.5, 2.0], "size": [0.6, 0.6]},
        {"type": "circle", "center": [3.0, 0.5], "radius": 0.2},
    ],
)
def test_static_obstacle_overlapping_a_wall_is_rejected(tmp_path, obstacle):
    """README: walls may overlap one another 'but no other solid' (once not checked)."""
    d = mini_world()
    d["obstacles"].append(obstacle)
    path, msg = load_error(tmp_path, d)
    assert str(path) in msg and "'obstacles[3]'" in msg and "'walls[0]'" in msg


def test_touching_solids_are_allowed():
    d = mini_world()
    d["obstacles"][0] = {"type": "box", "center": [2.0, 2.0], "size": [0.5, 0.5]}
    d["obstacles"].append({"type": "box", "center": [2.5, 2.0], "size": [0.5, 0.5]})  # shared edge
    d["obstacles"].append({"type": "circle", "center": [2.0, 2.55], "radius": 0.3 - 1e-12})
    d["movable_boxes"][0]["center"] = [5.25, 1.2]  # touches the wall's inner face at x = 5.45
    w = parse_world(d)
    assert len(w.obstacles) == 5


def test_default_robot_radius_is_the_simulated_turtlebot_of_the_readme():
    # labkit/data/worlds/README.md documents 0.177 m, the Kobuki base the simulator drives.
    assert DEFAULT_ROBOT_RADIUS == 0.177 == RobotConfig().radius


def test_robot_overlap_names_what_a_robot_there_would_overlap():
    w = parse_world(mini_world())  # room 0.5..5.5 x 0.5..3.5 (walls 0.1 thick), solids inside
    r = DEFAULT_ROBOT_RADIUS
    assert robot_overlap(w, [1.2, 1.2]) is None
    # right above the box's top corner (0.5 m square at (2, 2) turned 0.3 rad)
    c, s = math.cos(0.3), math.sin(0.3)
    corner = np.array([2.0 + 0.25 * (c - s), 2.0 + 0.25 * (s + c)])
    assert robot_overlap(w, corner + np.array([0.0, r + 0.01])) is None
    assert robot_overlap(w, corner + np.array([0.0, r - 0.01])) == "obstacles[0]"
    assert robot_overlap(w, [4.0, 2.5]) == "obstacles[2]"  # the circle
    assert robot_overlap(w, [4.5, 1.2]) == "movable_boxes[0]"
    assert robot_overlap(w, [0.6, 2.0]) == "walls[0]"
    assert robot_overlap(w, [0.1, 2.0]) == OUTSIDE_AREA == "outside the area"
    assert robot_overlap(w, [1.2, 1.2], robot_radius=0.8) == "walls[0]"
    # the movable boxes where they are now, not where the file put them
    moved = [w.movable_polygons()[0] + [0.0, 1.5]]
    assert robot_overlap(w, [4.5, 1.2], movable_polygons=moved) is None
    assert robot_overlap(w, [4.5, 2.7], movable_polygons=moved) == "movable_boxes[0]"
