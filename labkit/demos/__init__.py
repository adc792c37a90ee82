"""Interactive demos for the notebooks (ipywidgets).

Each demo keeps its logic in a plain Python class that runs and tests without a browser (it
draws itself on any axes: ``draw_static`` what stays, ``draw_state`` what moves, ``draw``
both), and wraps it in a thin widget layer: a :class:`~labkit.demos.display.FigureWidget`
that keeps one figure, draws the static part once as a background and each frame only what
changed (a redraw in tens of milliseconds), with sliders made one way
(:func:`~labkit.demos.controls.slider`). The demos of the exercises take the function to
demonstrate as a parameter: the student's own, or the reference in a lecture.

* :mod:`~labkit.demos.drive`: teleoperate the simulated robot with sliders and buttons
  (:class:`~labkit.demos.drive.DriveSession`, :func:`~labkit.demos.drive.drive_demo`).
* :mod:`~labkit.demos.bresenham_explorer`: drag the end points of a Bresenham line and compare
  it with the exact grid traversal (:class:`~labkit.demos.bresenham_explorer.BresenhamExplorer`,
  :func:`~labkit.demos.bresenham_explorer.bresenham_explorer`).
* :mod:`~labkit.demos.mapping_player`: replay a recorded run and watch the occupancy map grow,
  with sliders for the mapping parameters
  (:class:`~labkit.demos.mapping_player.MappingPlayer`,
  :func:`~labkit.demos.mapping_player.mapping_player`).
* :mod:`~labkit.demos.motion_clouds`, :mod:`~labkit.demos.resampling_wheel`,
  :mod:`~labkit.demos.tracking`: sample clouds of a motion model, the resampling wheel, a
  particle filter tracking a recorded run (notebooks 03-04).
* :mod:`~labkit.demos.global_localization`: lidar Monte Carlo localization from a uniform
  start, and the kidnapped robot (notebook 05; its model
  :mod:`~labkit.demos.localization_model`, picture :mod:`~labkit.demos.localization_view` and
  played run :mod:`~labkit.demos.kidnap`).
"""

from labkit.demos.bresenham_explorer import (
    BresenhamExplorer,
    BresenhamExplorerWidget,
    bresenham_explorer,
    draw_cell_lines,
    draw_cells,
)
from labkit.demos.drive import DriveDemo, DriveSession, drive_demo
from labkit.demos.mapping_player import MappingPlayer, MappingPlayerWidget, mapping_player

__all__ = [
    "BresenhamExplorer",
    "BresenhamExplorerWidget",
    "DriveDemo",
    "DriveSession",
    "MappingPlayer",
    "MappingPlayerWidget",
    "bresenham_explorer",
    "draw_cell_lines",
    "draw_cells",
    "drive_demo",
    "mapping_player",
]

# Notebooks 03-05 (motion models, particle filter, lidar MCL): sample clouds, the resampling
# wheel, live tracking, global localization and the kidnapped robot on recorded runs, each taking
# the function(s) to demonstrate as parameters.
from labkit.demos.global_localization import GlobalLocalizationWidget, global_localization_demo
from labkit.demos.kidnap import Kidnap, PlayedRun
from labkit.demos.localization_model import GlobalLocalization, LocalizationHistory
from labkit.demos.motion_clouds import MotionClouds, MotionCloudsWidget, motion_clouds
from labkit.demos.resampling_wheel import (
    ResamplingWheel,
    ResamplingWheelWidget,
    resampling_wheel_demo,
)
from labkit.demos.tracking import Tracker, TrackerWidget, TrackingResult, tracking_demo

__all__ += [
    "MotionClouds",
    "MotionCloudsWidget",
    "ResamplingWheel",
    "ResamplingWheelWidget",
    "Tracker",
    "TrackerWidget",
    "TrackingResult",
    "motion_clouds",
    "resampling_wheel_demo",
    "tracking_demo",
]

__all__ += [  # notebook 05 (lidar MCL): global localization and the kidnapped robot
    "GlobalLocalization",
    "GlobalLocalizationWidget",
    "Kidnap",
    "LocalizationHistory",
    "PlayedRun",
    "global_localization_demo",
]
