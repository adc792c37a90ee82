"""Public checks of notebook 03 (motion models).

``velocity_motion`` is checked on hand-computed cases: a straight line, a quarter circle, a turn
across pi, backward motion, an angular rate of almost zero, arrays of poses and no side effects.
The samplers ``sample_motion_velocity`` and ``sample_motion_odometry`` are checked with fixed
seeds and generous tolerances: noiseless cases (all alphas zero) against hand-computed poses,
the use of ``rng``, where each alpha puts its noise (one alpha at a time, spreads worked out by
hand from the tables of Probabilistic Robotics), noise growing with speed, backward motion and
the sample mean. All three refuse bad input with the ValueError their docstrings promise. Each
failure names the likely mistake: the seed lab's x += d sin(theta) frame mix-up, a division by
omega = 0, a heading not wrapped, degrees, the seed's ``abs(dist)``, a noise generator
re-created on every call, global ``np.random``, standard deviations that are not built from
squares, alphas used as standard deviations. Nothing here uses the hidden solutions.

Every expected value below is worked out by hand in its comment (``R = 2 / pi`` is the radius
of a quarter circle driven at 1 m/s and pi/2 rad/s); ``tests/checks/test_motion_checks.py``
re-derives them independently.

The hints and pose helpers every exercise's checks use are in
:mod:`~labkit.checks.motion_models.common`; the checks of ``velocity_motion`` in
:mod:`~labkit.checks.motion_models.velocity`, what both samplers' checks share in
:mod:`~labkit.checks.motion_models.sampling`, and the checks of ``sample_motion_velocity`` and
``sample_motion_odometry`` in :mod:`~labkit.checks.motion_models.velocity_sampler` and
:mod:`~labkit.checks.motion_models.odometry_sampler`.

Examples
--------
>>> import numpy as np
>>> from labkit.checks import run_checks
>>> def velocity_motion(poses, v, omega, dt):
...     p = np.array(poses, dtype=float)
...     r = v / omega  # divides by zero when driving straight
...     p[..., 0] += -r * np.sin(p[..., 2]) + r * np.sin(p[..., 2] + omega * dt)
...     p[..., 1] += r * np.cos(p[..., 2]) - r * np.cos(p[..., 2] + omega * dt)
...     p[..., 2] += omega * dt
...     return p
>>> report = run_checks(velocity_motion)
>>> report.passed
False
>>> "divides by omega" in str(report)
True
"""

from labkit.checks.motion_models.common import N_SAMPLES, SEED
from labkit.checks.motion_models.odometry_sampler import (
    SMO_ALPHA_CASES,
    check_smo_backward,
    check_smo_bad_input,
    check_smo_each_alpha,
    check_smo_mean,
    check_smo_reverse_no_rotation_noise,
    check_smo_rng,
    check_smo_shapes,
    check_smo_straight,
    check_smo_turn,
    check_smo_turned_frame,
)
from labkit.checks.motion_models.sampling import spreads
from labkit.checks.motion_models.velocity import (
    check_backward,
    check_many_poses,
    check_quarter_circle,
    check_straight,
    check_tiny_omega,
    check_vm_bad_input,
    check_vm_no_side_effect,
    check_wrapped,
)
from labkit.checks.motion_models.velocity_sampler import (
    SMV_ALPHA_CASES,
    check_smv_bad_input,
    check_smv_each_alpha,
    check_smv_mean,
    check_smv_noiseless,
    check_smv_rng,
    check_smv_shapes,
    check_smv_speed,
    check_smv_wrapped,
)

__all__ = [
    "N_SAMPLES",
    "SEED",
    "SMO_ALPHA_CASES",
    "SMV_ALPHA_CASES",
    "check_backward",
    "check_many_poses",
    "check_quarter_circle",
    "check_smo_backward",
    "check_smo_bad_input",
    "check_smo_each_alpha",
    "check_smo_mean",
    "check_smo_reverse_no_rotation_noise",
    "check_smo_rng",
    "check_smo_shapes",
    "check_smo_straight",
    "check_smo_turn",
    "check_smo_turned_frame",
    "check_smv_bad_input",
    "check_smv_each_alpha",
    "check_smv_mean",
    "check_smv_noiseless",
    "check_smv_rng",
    "check_smv_shapes",
    "check_smv_speed",
    "check_smv_wrapped",
    "check_straight",
    "check_tiny_omega",
    "check_vm_bad_input",
    "check_vm_no_side_effect",
    "check_wrapped",
    "spreads",
]
