"""Tests for labkit.world.world_model: the World type's views, equality and round trip."""

from __future__ import annotations

import numpy as np
import pytest
from world_docs import mini_world

from labkit.world.catalogue import available_worlds
from labkit.world.worlds import World, load_world, parse_world


def test_optional_lists_may_be_left_out():
    d = mini_world()
    for key in ("walls", "obstacles", "movable_boxes"):
        del d[key]
    w = parse_world(d)
    assert w.walls == () and w.obstacles == () and w.movable_boxes == ()
    assert w.static_polygons == ()
    assert w.static_circles.shape == (0, 3)
    assert w.static_segments.shape == (0, 4)


def test_worlds_loaded_twice_compare_equal():
    a = load_world("office")
    b = load_world("office")
    assert a == b
    c = parse_world(mini_world())
    assert c != a


@pytest.mark.parametrize("name", available_worlds())
def test_to_dict_is_the_document_it_was_read_from(name):
    w = load_world(name)
    again = parse_world(w.to_dict(), source="copy")
    assert again == w and again.source == "copy"
    for a, b in zip(again.static_polygons, w.static_polygons, strict=True):
        np.testing.assert_array_equal(a, b)


def test_worlds_are_not_hashable():
    with pytest.raises(TypeError):
        hash(parse_world(mini_world()))


def test_views_of_the_mini_world():
    w = parse_world(mini_world())
    assert isinstance(w, World)
    assert w.bounds == (0.0, 0.0, 6.0, 4.0)
    # four wall pieces (a closed square), the box and the triangle
    assert len(w.static_polygons) == 4 + 1 + 1
    assert w.static_circles.tolist() == [[4.0, 2.5, 0.3]]
    assert w.static_segments.shape == (4 * 4 + 4 + 3, 4)
    (box,) = w.movable_polygons()
    assert sorted(map(tuple, box.tolist())) == [(4.3, 1.0), (4.3, 1.4), (4.7, 1.0), (4.7, 1.4)]


def test_content_bounds_hold_every_solid_and_stay_in_the_area():
    w = parse_world(mini_world())
    x0, y0, x1, y1 = w.content_bounds(margin=0.0)
    # the closed wall's outer faces are at 0.45 and 5.55 / 3.55: the wall encloses the rest
    assert (x0, y0, x1, y1) == pytest.approx((0.45, 0.45, 5.55, 3.55))
    assert w.content_bounds(margin=10.0) == w.bounds  # clipped to the area
