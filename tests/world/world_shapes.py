"""Independent oracles for world shapes, shared by the world tests.

Every solid of a world as ``(label, kind, geometry)`` rebuilt from its parsed fields, "deep
inside" from scipy.spatial.ConvexHull half-planes, and plain distances and bounding boxes.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull

from labkit.world.worlds import CircleObstacle, World


def deep_inside_polygon(points: np.ndarray, poly: np.ndarray, margin: float) -> np.ndarray:
    """Points at least ``margin`` inside a convex polygon (half-planes from scipy's hull)."""
    eq = ConvexHull(poly).equations  # normal . x + offset <= 0 inside, unit normals
    return np.all(points @ eq[:, :2].T + eq[:, 2] < -margin, axis=1)


def deep_inside_circle(points: np.ndarray, circle: np.ndarray, margin: float) -> np.ndarray:
    cx, cy, r = circle
    return np.hypot(points[:, 0] - cx, points[:, 1] - cy) < r - margin


def point_polygon_distance(p: np.ndarray, poly: np.ndarray) -> float:
    """Distance from a point to a convex polygon, 0 inside."""
    if deep_inside_polygon(p[None, :], poly, 0.0)[0]:
        return 0.0
    best = math.inf
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ab = b - a
        t = min(max(float((p - a) @ ab) / float(ab @ ab), 0.0), 1.0)
        best = min(best, float(np.linalg.norm(p - (a + t * ab))))
    return best


def solids_of(world: World) -> list[tuple[str, str, np.ndarray]]:
    """(label, kind, geometry) for every solid, rebuilt from the parsed fields."""
    out: list[tuple[str, str, np.ndarray]] = []
    for i, wall in enumerate(world.walls):
        out += [(f"walls[{i}]", "poly", p) for p in wall.polygons()]
    for i, ob in enumerate(world.obstacles):
        if isinstance(ob, CircleObstacle):
            out.append((f"obstacles[{i}]", "circle", np.r_[ob.center, ob.radius]))
        else:
            out.append((f"obstacles[{i}]", "poly", np.asarray(ob.polygon())))
    for i, box in enumerate(world.movable_boxes):
        out.append((f"movable_boxes[{i}]", "poly", box.polygon()))
    return out


def bbox(kind: str, geom: np.ndarray) -> tuple[float, float, float, float]:
    if kind == "circle":
        cx, cy, r = geom
        return cx - r, cy - r, cx + r, cy + r
    return (*geom.min(axis=0), *geom.max(axis=0))
