"""Regenerate every recorded run in ``labkit/data/logs/``, reproducibly.

Run ``make logs`` (or ``python -m labkit.world.make_logs``). Each run is defined once in
:data:`RUNS` by its world, sensors, controller, duration and seed; the same definition gives a
bit-identical file on every machine with the same numpy and pymunk. ``--check`` regenerates in
memory and reports which shipped files differ, without writing.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from labkit.data import LOGS_DIR
from labkit.world.controllers import Explorer, WallFollower, WaypointFollower
from labkit.world.ips import IPSConfig
from labkit.world.laser import kinect_config, lidar360_config
from labkit.world.log import RunLog, load_log, save_log
from labkit.world.odometry import OdometryConfig
from labkit.world.sim import Controller, Simulator

__all__ = ["LOGS_DIR", "RUNS", "RunSpec", "generate", "main"]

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


@dataclass(frozen=True)
class RunSpec:
    """One recorded run: what drives where, with which sensors, for how long, from which seed."""

    name: str
    world: str
    controller: Callable[[], Controller]
    duration: float
    seed: int
    laser: str = "lidar360"
    description: str = ""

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
        sim.run(self.controller(), self.duration)
        return sim.log(
            name=self.name,
            metadata={
                "seed": self.seed,
                "duration": self.duration,
                "description": self.description,
                "controller": type(self.controller()).__name__,
            },
        )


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
