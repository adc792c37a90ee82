"""Reader for classic 2D laser CARMEN robot logs (plain text or gzip), e.g. the Intel Research Lab.

A CARMEN log is a text file with one message per line, the message type first. Two types are
read:

``FLASER n r1 ... rn x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp``
    A front laser scan: ``n`` ranges (metres), the (corrected) robot pose and the odometry pose
    at the scan, the IPC timestamp (seconds), the host name and the logger's timestamp.
``ODOM x y theta tv rv accel ipc_timestamp hostname logger_timestamp``
    Odometry: pose in the odom frame, translational and rotational velocity, acceleration.

``PARAM name value ...`` lines are kept as strings in ``metadata["carmen_params"]``; those that
describe the front laser (field of view, angular resolution, maximum range) set the scan
geometry, see :func:`read_carmen`. Everything else is skipped: blank lines, ``#`` comments and
other message types (``SYNC``, ``NEFF``, ``RLASER`` (rear laser), ``TRUEPOS``, ``RAWLASER*``,
``ROBOTLASER*``...).

The rules the reader applies (field of view, "no return" codes, non-finite ranges, text
encoding, uninformative timestamps, the pose echoes of the Intel log) are listed in the Notes of
:func:`read_carmen` and recorded, for each file, in the returned log's ``metadata``.

Modules: :mod:`~labkit.world.carmen.errors` (the error and warning types),
:mod:`~labkit.world.carmen.text` (file to FLASER/ODOM/PARAM rows and numbers),
:mod:`~labkit.world.carmen.laser` (PARAM lines, field of view, maximum range and no return),
:mod:`~labkit.world.carmen.reader` (:func:`read_carmen`).
"""

from labkit.world.carmen.errors import CarmenFormatError, CarmenLogNotFoundError, CarmenWarning
from labkit.world.carmen.laser import FLASER_FOV
from labkit.world.carmen.reader import read_carmen

__all__ = [
    "FLASER_FOV",
    "CarmenFormatError",
    "CarmenLogNotFoundError",
    "CarmenWarning",
    "read_carmen",
]
