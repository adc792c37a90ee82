"""Regenerate every recorded run in ``labkit/data/logs/``, reproducibly.

Run ``make logs`` (or ``python -m labkit.world.make_logs``). Each run is defined once in
:data:`RUNS` by its world, sensors, controller, duration and seed, and optionally a
:class:`Kidnap` (the robot carried elsewhere mid-run); the same definition gives a bit-identical
file on every machine with the same numpy and pymunk. ``--check`` regenerates in memory and
reports which shipped files differ, without writing. What each run is for is in
``labkit/data/logs/README.md``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from labkit.data import LOGS_DIR
from labkit.world.controllers import Explorer, Switch, WallFollower, WaypointFollower
from labkit.world.ips import IPSConfig
from labkit.world.laser import kinect_config, lidar360_config
from labkit.world.log import RunLog, load_log, save_log
from labkit.world.odometry import OdometryConfig
from labkit.world.sim import Controller, Simulator

__all__ = ["LOGS_DIR", "RUNS", "Kidnap", "RunSpec", "generate", "main"]

# The IPS noise the particle-filter lessons are specified against (0.3 m, 0.2 rad).
SEED_LAB_IPS = IPSConfig(position_std=0.3, yaw_std=0.2, rate_hz=5.0)

LAB_TOUR = [
    (0.5, 0.2),
    (3.5, -0.7),
    (3.6, 2.4),
    (1.2, 3.0),
    (-1.8, 2.0),
    (-1.8, 4.3),
    (1.0, 4.4),
    (4.8, 4.4),
    (4.9, 2.2),
    (3.6, -0.9),
    (-1.6, -0.9),
    (-1.5, -0.5),
]
OFFICE_TOUR = [
    (2.5, 6.0),
    (2.5, 4.2),
    (1.2, 3.0),
    (3.2, 2.2),
    (2.5, 4.2),
    (2.5, 6.0),
    (8.5, 6.0),
    (8.5, 8.0),
    (9.2, 10.8),
    (8.5, 8.0),
    (8.5, 6.0),
    (12.5, 6.0),
    (12.5, 4.2),
    (14.0, 3.5),
    (12.5, 4.2),
    (12.5, 6.0),
    (18.0, 6.0),
    (18.0, 8.0),
    (16.5, 9.5),
    (18.0, 8.0),
    (18.0, 6.0),
    (10.0, 6.0),
]
WAREHOUSE_TOUR = [
    (8.0, 1.5),
    (13.5, 1.6),
    (13.5, 4.75),
    (9.0, 4.75),
    (8.0, 8.25),
    (13.8, 8.25),
    (13.8, 11.8),
    (8.0, 11.8),
    (1.5, 11.8),
    (1.2, 6.0),
    (1.2, 1.5),
]


# two_rooms_lidar: a turn of the west room, then east past the crate (in view from 10.5 s),
# through the door and round the east room.
TWO_ROOMS_TOUR = [
    (1.5, 3.7),
    (2.4, 3.7),
    (2.4, 2.5),
    (5.0, 2.6),
    (6.2, 3.2),
    (8.0, 3.2),
    (9.6, 3.3),
    (11.0, 4.6),
    (9.2, 4.9),
    (8.3, 2.2),
    (10.0, 1.5),
    (12.3, 3.0),
]
# office_kidnap_lidar after the kidnap: round the north-east room, west along the corridor and
# into the next room.
AFTER_KIDNAP_TOUR = [
    (16.4, 9.7),
    (18.3, 9.8),
    (18.2, 8.0),
    (18.0, 6.0),
    (13.5, 6.0),
    (13.5, 8.3),
    (11.3, 8.2),
]


@dataclass(frozen=True)
class Kidnap:
    """The kidnapped robot: at ``t`` seconds it is carried to ``to`` (:meth:`Simulator.carry`).

    Parameters
    ----------
    t : float
        When, seconds after the start, ``> 0``.
    to : tuple of float
        Where it is put down, ``(x, y, theta)`` in metres and radians.

    Examples
    --------
    >>> Kidnap(15.0, (16.3, 8.3, 0.6)).t
    15.0
    >>> Kidnap(-1.0, (0.0, 0.0, 0.0))
    Traceback (most recent call last):
    ...
    ValueError: Kidnap: t must be a finite time > 0 s, found -1.0
    """

    t: float
    to: tuple[float, float, float]

    def __post_init__(self) -> None:
        t = self.t
        if isinstance(t, bool) or not (isinstance(t, int | float) and math.isfinite(t) and t > 0):
            raise ValueError(f"Kidnap: t must be a finite time > 0 s, found {self.t!r}")
        if len(self.to) != 3 or not all(math.isfinite(v) for v in self.to):
            raise ValueError(f"Kidnap: to must be a finite pose (x, y, theta), found {self.to!r}")


@dataclass(frozen=True)
class RunSpec:
    """One recorded run: what drives where, with which sensors, for how long, from which seed.

    ``kidnap`` carries the robot elsewhere mid-run (recorded in the log's metadata under
    ``"kidnaps"``); ``notes`` are facts about the run measured once and checked by the tests
    (``metadata["notes"]``).
    """

    name: str
    world: str
    controller: Callable[[], Controller]
    duration: float
    seed: int
    laser: str = "lidar360"
    description: str = ""
    kidnap: Kidnap | None = None
    notes: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kidnap is not None and not self.kidnap.t < self.duration:
            raise ValueError(
                f"RunSpec {self.name!r}: kidnap.t must fall within the run's duration "
                f"{self.duration} s, found {self.kidnap.t} s"
            )

    def simulate(self) -> RunLog:
        """Run the simulation and return its log (nothing is written)."""
        laser = kinect_config() if self.laser == "kinect" else lidar360_config()
        sim = Simulator(
            self.world,
            rng=np.random.default_rng(self.seed),
            laser=laser,
            odometry=OdometryConfig(),
            ips=SEED_LAB_IPS,
        )
        controller = self.controller()
        if self.kidnap is None:
            sim.run(controller, self.duration)
        else:
            sim.run(controller, self.kidnap.t)
            sim.carry(self.kidnap.to)
            sim.run(controller, self.duration - self.kidnap.t)
        return sim.log(
            name=self.name,
            metadata={
                "seed": self.seed,
                "duration": self.duration,
                "description": self.description,
                "controller": type(self.controller()).__name__,
            }
            | ({"notes": dict(self.notes)} if self.notes else {}),
        )


#: When and where office_kidnap_lidar's robot is carried: after office_lidar's first 15 s, from
#: the south-west room to the north-east one.
OFFICE_KIDNAP = Kidnap(15.0, (16.2, 8.2, 0.8))
#: The first scan time (s) at which two_rooms_lidar's noiseless scans from the true pose and
#: from its image (14 - x, 6.4 - y, theta + pi) differ: measured once, checked by
#: tests/world/test_two_rooms.py.
SYMMETRY_BROKEN_T = 10.5


RUNS: tuple[RunSpec, ...] = (
    RunSpec(
        "lab_room_kinect",
        "lab_room",
        lambda: WaypointFollower(LAB_TOUR, speed=0.4, loop=True),
        60.0,
        544,
        "kinect",
        "The seed lab's set-up: a tour of the lab room with the Kinect fake laser "
        "(640 beams over 57 degrees).",
    ),
    RunSpec(
        "lab_room_lidar",
        "lab_room",
        lambda: Explorer(np.random.default_rng(5)),
        60.0,
        17,
        description="Exploring the lab room (drive ahead, turn toward open space) with a "
        "360-degree lidar.",
    ),
    RunSpec(
        "office_wall_follow",
        "office",
        lambda: WallFollower("left"),
        60.0,
        6,
        description="Wall following along the office corridor, 360-degree lidar.",
    ),
    RunSpec(
        "lab_room_fast",
        "lab_room",
        lambda: WaypointFollower(LAB_TOUR, speed=0.7, turn_gain=8.0, loop=True),
        45.0,
        2,
        description="The lab-room tour at the robot's top speed and turn rate "
        "(0.7 m/s, 3.14 rad/s), for testing filters under fast turns.",
    ),
    RunSpec(
        "office_lidar",
        "office",
        lambda: WaypointFollower(OFFICE_TOUR, speed=0.5),
        90.0,
        3,
        description="Through the office corridor and into four rooms, 360-degree lidar.",
    ),
    RunSpec(
        "warehouse_lidar",
        "warehouse",
        lambda: WaypointFollower(WAREHOUSE_TOUR, speed=0.5),
        80.0,
        4,
        description="Along the warehouse aisles, 360-degree lidar.",
    ),
    RunSpec(
        "two_rooms_lidar",
        "two_rooms",
        lambda: WaypointFollower(TWO_ROOMS_TOUR, speed=0.5),
        45.0,
        7,
        description="Global localization in two identical rooms, 360-degree lidar: a turn of "
        "the west room that the laser cannot tell from the same turn in the east room, until "
        "the crate by the door comes into view; then through the door and round the east "
        "room.",
        notes={
            "symmetry_center": [7.0, 3.2],
            "symmetry_feature": "obstacles[12]",
            "symmetry_broken_t": SYMMETRY_BROKEN_T,
        },
    ),
    RunSpec(
        "office_kidnap_lidar",
        "office",
        lambda: Switch(
            WaypointFollower(OFFICE_TOUR, speed=0.5),
            WaypointFollower(AFTER_KIDNAP_TOUR, speed=0.5),
            at=OFFICE_KIDNAP.t,
        ),
        50.0,
        3,
        description="The kidnapped robot, 360-degree lidar: office_lidar's first 15 s, then "
        "carried from the south-west room to the north-east one (the odometry sees no "
        "motion), round it, along the corridor and into the next room.",
        kidnap=OFFICE_KIDNAP,
    ),
)


def generate(spec: RunSpec, out_dir: Path = LOGS_DIR) -> Path:
    """Simulate ``spec`` and save it as ``out_dir / f"{spec.name}.npz"``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    return save_log(spec.simulate(), out_dir / f"{spec.name}.npz")


def main(argv: list[str] | None = None) -> int:
    """Command line: regenerate (default) or ``--check`` the shipped logs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=LOGS_DIR, help="folder to write to")
    parser.add_argument(
        "--check", action="store_true", help="compare with the files in --out instead of writing"
    )
    parser.add_argument("names", nargs="*", help="runs to make (default: all)")
    args = parser.parse_args(argv)
    known = {r.name: r for r in RUNS}
    unknown = [n for n in args.names if n not in known]
    if unknown:
        parser.error(f"unknown run(s) {unknown}; known runs are {sorted(known)}")
    specs = [known[n] for n in args.names] if args.names else list(RUNS)
    status = 0
    for spec in specs:
        if args.check:
            path = args.out / f"{spec.name}.npz"
            same = path.exists() and spec.simulate().same_data(load_log(path))
            print(f"{spec.name}: {'identical' if same else 'DIFFERS'}")
            status |= not same
        else:
            path = generate(spec, args.out)
            print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return status


if __name__ == "__main__":
    sys.exit(main())
