"""Tests for labkit.world.world_file: reading a world file and checking every field.

The bad-input tests write JSON files derived from a small valid world (world_docs.py) into
tmp_path and check that the error names the file, the field and what was found.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from world_docs import (
    DELETE,
    append_to,
    cases,
    load_error,
    mini_world,
    mutated_error,
    rename_at,
    set_at,
    write,
)

from labkit.world.worlds import (
    CircleObstacle,
    WorldFormatError,
    load_world,
    parse_world,
    with_start_pose,
)


def test_mini_world_is_valid(tmp_path):
    w = load_world(write(tmp_path, mini_world()))
    assert w.name == "mini"
    assert w.source == str(tmp_path / "world.json")
    assert len(w.obstacles) == 3 and len(w.movable_boxes) == 1
    assert isinstance(w.obstacles[2], CircleObstacle)
    assert w.obstacles[2].radius == 0.3


# (id, mutation, field named in the message, what the message must show as found)
BAD_FIELDS = [
    ("missing start_pose", set_at("start_pose", DELETE), "start_pose", "missing"),
    ("missing format", set_at("format", DELETE), "format", "missing"),
    (
        "missing wall thickness",
        set_at("walls[0].thickness", DELETE),
        "walls[0].thickness",
        "missing",
    ),
    ("missing radius", set_at("obstacles[2].radius", DELETE), "obstacles[2].radius", "missing"),
    (
        "missing box size",
        set_at("movable_boxes[0].size", DELETE),
        "movable_boxes[0].size",
        "missing",
    ),
    (
        "typo thicknes",
        rename_at("walls[0].thickness", "thicknes"),
        "walls[0].thicknes",
        "thickness",
    ),
    ("typo radus", rename_at("obstacles[2].radius", "radus"), "obstacles[2].radus", "radius"),
    ("typo start_pos", rename_at("start_pose", "start_pos"), "start_pos", "start_pose"),
    ("radius as string", set_at("obstacles[2].radius", "0.3"), "obstacles[2].radius", '"0.3"'),
    ("thickness as bool", set_at("walls[0].thickness", True), "walls[0].thickness", "true"),
    ("mass as bool", set_at("movable_boxes[0].mass", False), "movable_boxes[0].mass", "false"),
    ("center with bool", set_at("obstacles[0].center", [2.0, True]), "obstacles[0].center", "true"),
    ("origin as string", set_at("origin", "0, 0"), "origin", '"0, 0"'),
    ("closed as string", set_at("walls[0].closed", "yes"), "walls[0].closed", '"yes"'),
    ("name as number", set_at("name", 7), "name", "7"),
    ("empty name", set_at("name", ""), "name", '""'),
    ("start pose too short", set_at("start_pose", [1.2, 1.2]), "start_pose", "[1.2, 1.2]"),
    ("walls not a list", set_at("walls", {"points": []}), "walls", '{"points": []}'),
    ("obstacle not an object", set_at("obstacles[1]", 5), "obstacles[1]", "5"),
    (
        "unknown obstacle type",
        set_at("obstacles[0].type", "triangle"),
        "obstacles[0].type",
        '"triangle"',
    ),
    (
        "3-d point",
        set_at("obstacles[1].points", [[3.0, 1.0, 0.0], [3.6, 1.0], [3.3, 1.5]]),
        "obstacles[1].points",
        "[3.0, 1.0, 0.0]",
    ),
    ("radius NaN", set_at("obstacles[2].radius", math.nan), "obstacles[2].radius", "nan"),
    ("origin NaN", set_at("origin", [math.nan, 0.0]), "origin", "nan"),
    ("angle infinite", set_at("obstacles[0].angle", math.inf), "obstacles[0].angle", "inf"),
    ("theta infinite", set_at("start_pose", [1.2, 1.2, -math.inf]), "start_pose", "inf"),
    (
        "point NaN",
        set_at("walls[0].points", [[0.5, 0.5], [math.nan, 0.5]]),
        "walls[0].points",
        "nan",
    ),
    ("zero box size", set_at("obstacles[0].size", [0, 0.5]), "obstacles[0].size", "[0, 0.5]"),
    ("negative radius", set_at("obstacles[2].radius", -0.3), "obstacles[2].radius", "-0.3"),
    ("zero thickness", set_at("walls[0].thickness", 0), "walls[0].thickness", "found 0"),
    ("negative world size", set_at("size", [6.0, -4.0]), "size", "[6.0, -4.0]"),
    ("zero mass", set_at("movable_boxes[0].mass", 0.0), "movable_boxes[0].mass", "found 0"),
    (
        "negative friction",
        set_at("movable_boxes[0].friction", -0.1),
        "movable_boxes[0].friction",
        "-0.1",
    ),
    (
        "negative movable size",
        set_at("movable_boxes[0].size", [0.4, -0.4]),
        "movable_boxes[0].size",
        "[0.4, -0.4]",
    ),
    (
        "zero-length segment",
        append_to("walls", {"points": [[1, 1], [2, 1], [2, 1]], "thickness": 0.1}),
        "walls[1].points[1]",
        "[2.0, 1.0]",
    ),
    (
        "closed wall of two points",
        append_to("walls", {"points": [[1, 1], [2, 1]], "thickness": 0.1, "closed": True}),
        "walls[1].points",
        "[[1.0, 1.0], [2.0, 1.0]]",
    ),
    (
        "one-point wall",
        append_to("walls", {"points": [[1, 1]], "thickness": 0.1}),
        "walls[1].points",
        "[[1, 1]]",
    ),
    (
        "concave polygon",
        set_at("obstacles[1].points", [[3.0, 1.0], [3.6, 1.0], [3.3, 1.1], [3.3, 1.5]]),
        "obstacles[1].points",
        "[3.3, 1.1]",
    ),
    (
        "collinear polygon",
        set_at("obstacles[1].points", [[3.0, 1.0], [3.3, 1.0], [3.6, 1.0]]),
        "obstacles[1].points",
        "[3.3, 1.0]",
    ),
    (
        "pentagram polygon",
        set_at(
            "obstacles[1].points",
            [
                [3.3 + 0.3 * math.cos(a), 1.3 + 0.3 * math.sin(a)]
                for a in math.pi / 2 + np.arange(5) * 4 * math.pi / 5
            ],
        ),
        "obstacles[1].points",
        "3.3",
    ),
    ("wrong format", set_at("format", "labkit-world/2"), "format", '"labkit-world/2"'),
    ("format as number", set_at("format", 1), "format", "1"),
]


@pytest.mark.parametrize(("mutate", "field", "found"), cases(BAD_FIELDS))
def test_bad_field_is_reported_with_file_field_and_value(tmp_path, mutate, field, found):
    path, msg = mutated_error(tmp_path, mutate)
    assert str(path) in msg
    assert f"'{field}'" in msg
    assert "expected" in msg
    assert found.lower() in msg.lower(), msg


@pytest.mark.parametrize(
    ("old", "new", "hint"),
    [("thickness", "thicknes", "thickness"), ("closed", "closd", "closed")],
)
def test_misspelled_field_gets_a_did_you_mean_hint(tmp_path, old, new, hint):
    d = mini_world()
    d["walls"][0][new] = d["walls"][0].pop(old)
    _, msg = load_error(tmp_path, d)
    assert f"did you mean '{hint}'" in msg
    assert "unknown field" in msg


def test_unrelated_unknown_field_gets_no_hint(tmp_path):
    d = mini_world()
    d["colour"] = "red"
    path, msg = load_error(tmp_path, d)
    assert str(path) in msg and "'colour'" in msg and "unknown field" in msg
    assert "did you mean" not in msg


def test_invalid_json_reports_line_and_column(tmp_path):
    lines = json.dumps(mini_world(), indent=1).splitlines()
    i = next(k for k, line in enumerate(lines) if line.strip().startswith('"name"'))
    assert lines[i].endswith(",")
    lines[i] = lines[i][:-1]  # drop the comma: the next member is where parsing stops
    nxt = lines[i + 1]
    line_no, col_no = i + 2, len(nxt) - len(nxt.lstrip()) + 1
    path, msg = load_error(tmp_path, "\n".join(lines))
    assert str(path) in msg
    assert f"line {line_no}" in msg and f"column {col_no}" in msg, msg


def test_truncated_json_is_a_world_format_error(tmp_path):
    text = json.dumps(mini_world(), indent=1)
    path, msg = load_error(tmp_path, text[: len(text) // 2])
    assert str(path) in msg and "line" in msg and "column" in msg


def test_non_utf8_bytes_are_reported(tmp_path):
    d = mini_world()
    d["description"] = "caf\u00e9 lab"
    raw = json.dumps(d, ensure_ascii=False).encode("latin-1")  # 0xe9: not valid UTF-8
    path, msg = load_error(tmp_path, raw)
    assert str(path) in msg
    assert "UTF-8" in msg


def test_top_level_must_be_an_object(tmp_path):
    path, msg = load_error(tmp_path, "[1, 2, 3]")
    assert str(path) in msg and "JSON object" in msg and "[1, 2, 3]" in msg


def test_parse_world_names_the_source_given(tmp_path):
    d = mini_world()
    d["obstacles"][2]["radius"] = -1
    with pytest.raises(WorldFormatError) as info:
        parse_world(d)
    assert str(info.value).startswith("<dict>:")
    with pytest.raises(WorldFormatError) as info:
        parse_world(d, source="my/world.json")
    assert "my/world.json" in str(info.value) and "'obstacles[2].radius'" in str(info.value)


@pytest.mark.parametrize("kind", [["box"], {"box": 1}])
def test_unhashable_obstacle_type_is_a_world_format_error(tmp_path, kind):
    """A list or object as the obstacle type (once a TypeError: unhashable type)."""
    d = mini_world()
    d["obstacles"][0]["type"] = kind
    path, msg = load_error(tmp_path, d)
    assert str(path) in msg and "'obstacles[0].type'" in msg


@pytest.mark.parametrize(
    ("where", "field"),
    [("radius", "obstacles[2].radius"), ("center", "obstacles[2].center")],
)
def test_huge_integer_is_a_world_format_error(tmp_path, where, field):
    """A JSON integer too large for a float (once an OverflowError from float())."""
    d = mini_world()
    d["obstacles"][2][where] = 10**400 if where == "radius" else [10**400, 2.5]
    path, msg = load_error(tmp_path, json.dumps(d))
    assert str(path) in msg and f"'{field}'" in msg


def test_polygon_winding_is_normalised_and_defaults_apply():
    d = mini_world()
    d["obstacles"][1]["points"] = [[3.0, 1.0], [3.3, 1.5], [3.6, 1.0]]  # clockwise
    d["movable_boxes"] = [{"center": [4.5, 1.2], "size": [0.4, 0.4]}]
    d["walls"] = [{"points": [[0.5, 3.5], [5.5, 3.5]], "thickness": 0.1}]
    del d["description"]
    w = parse_world(d)
    pts = w.obstacles[1].points
    x, y = pts[:, 0], pts[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(0.15)
    assert sorted(map(tuple, pts.tolist())) == [(3.0, 1.0), (3.3, 1.5), (3.6, 1.0)]
    box = w.movable_boxes[0]
    assert (box.angle, box.mass, box.friction) == (0.0, 4.0, 0.5)  # README defaults
    assert w.walls[0].closed is False
    assert w.description == ""


@pytest.mark.parametrize(
    ("theta", "wrapped"),
    [
        (0.4, 0.4),
        (3 * math.pi / 2, -math.pi / 2),
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (7.0, 7.0 - 2 * math.pi),
        (-20.0, -20.0 + 6 * math.pi),
    ],
)
def test_start_heading_is_wrapped_to_minus_pi_pi(theta, wrapped):
    d = mini_world()
    d["start_pose"] = [1.2, 1.2, theta]
    w = parse_world(d)
    assert -math.pi <= w.start_pose[2] < math.pi
    assert w.start_pose[2] == pytest.approx(wrapped, abs=1e-12)
    assert w.start_pose[:2].tolist() == [1.2, 1.2]


def test_with_start_pose_moves_the_start_and_checks_it():
    w = parse_world(mini_world())
    moved = with_start_pose(w, [2.5, 3.0, 4.0])
    assert moved.start_pose[:2].tolist() == [2.5, 3.0]
    assert moved.start_pose[2] == pytest.approx(4.0 - 2 * math.pi, abs=1e-12)
    assert moved.source == w.source
    assert moved.to_dict() | {"start_pose": None} == w.to_dict() | {"start_pose": None}
    assert w.start_pose.tolist() == [1.2, 1.2, 0.0]  # the original is unchanged
    with pytest.raises(WorldFormatError, match=r"'start_pose'.*'obstacles\[0\]'"):
        with_start_pose(w, [2.0, 2.0, 0.0])  # on the box
    with pytest.raises(ValueError, match="start_pose must be"):
        with_start_pose(w, [2.5, 3.0])
