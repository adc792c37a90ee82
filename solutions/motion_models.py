"""Reference solutions of notebook 03 (motion models).

Poses are ``(x, y, theta)`` in metres and radians (ROS frames: x forward, y left, theta
counter-clockwise), as float64 arrays of shape ``(3,)`` or ``(N, 3)``; one row per particle.
Every angle returned is wrapped to ``[-pi, pi)``. Every sampler takes an explicit
``rng: numpy.random.Generator`` and is vectorised over the particles (no Python loop over them).

Three models, after Probabilistic Robotics (Thrun, Burgard and Fox, 2005), chapter 5:

* :func:`velocity_motion`: the noiseless motion of a robot driving a constant twist
  ``(v, omega)`` for ``dt``: an arc of a circle (eq. 5.9), a straight line when ``omega == 0``.
* :func:`sample_motion_velocity`: table 5.3, the velocity model with Gaussian noise.
* :func:`sample_motion_odometry`: table 5.6, the odometry model (ROS AMCL's ``diff`` model),
  with backward motion and pure rotation handled (the seed lab's ``abs(dist)`` lost the sign of
  backward motion; table 5.6 as printed turns by pi to drive backwards).

Why one file of some 550 lines: :mod:`autograder.solve` writes each exercise of the solved
notebook from this module's own source, the function with the module-level helpers it uses; a
helper imported from another module would be missing from the solved cell. Notebook 04's
carry-over cell brings ``sample_motion_odometry`` with its helpers, which is how
:mod:`solutions.particle_filter` may import ``_float_array``, ``_odom_pose``, ``_common_turns``
and ``_sample_odometry`` from here.

Examples
--------
>>> rng = np.random.default_rng(0)
>>> velocity_motion([0.0, 0.0, 0.0], v=1.0, omega=np.pi / 2, dt=1.0).round(4).tolist()
[0.6366, 0.6366, 1.5708]
>>> particles = np.array([[0.0, 0.0, 0.0], [5.0, 5.0, np.pi / 2]])  # facing +x and +y
>>> sample_motion_odometry(particles, [0, 0, 0], [0.1, 0, 0], (0, 0, 0, 0), rng).round(4).tolist()
[[0.1, 0.0, 0.0], [5.0, 5.1, 1.5708]]
>>> moved = sample_motion_odometry(np.zeros((1000, 3)), [0, 0, 0], [0.1, 0, 0], (0.2,) * 4, rng)
>>> moved.shape, round(float(moved[:, 0].mean()), 2)
((1000, 3), 0.1)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MIN_TRANSLATION",
    "OMEGA_EPS",
    "sample_motion_odometry",
    "sample_motion_velocity",
    "velocity_motion",
]

FloatArray = NDArray[np.float64]

OMEGA_EPS: Final[float] = 1e-9
"""Below this ``|omega|`` (rad/s) :func:`velocity_motion` drives a straight line."""

MIN_TRANSLATION: Final[float] = 1e-6
"""Odometry translations shorter than this (metres) count as a pure rotation (``rot1 = 0``)."""

_TWO_PI: Final[float] = 2.0 * math.pi


def _wrap(angle: ArrayLike) -> FloatArray:
    """Wrap angles to ``[-pi, pi)``; values already in range are returned bit-for-bit.

    ``a - 2 pi floor((a + pi) / 2 pi)`` (``np.floor``: 6x faster than ``np.mod``), then a
    correction by ``-+2 pi`` for rounding, which can land a result on ``pi`` or just below
    ``-pi``, computed from the two masks as a number ``+1, 0, -1`` rather than with
    ``np.where`` (which costs as much as ten additions here). An angle in range has
    ``floor(...) = 0`` and comes back as ``a - 0.0``, unchanged, ``-0.0`` included (or, when
    ``a + pi`` rounds up to ``2 pi``, as ``a - 2 pi`` plus ``2 pi``, exactly ``a`` again).
    """
    a = np.asarray(angle, dtype=np.float64)
    wrapped = a - _TWO_PI * np.floor((a + np.pi) / _TWO_PI)
    correction = np.subtract(wrapped >= np.pi, wrapped < -np.pi, dtype=np.float64)
    return wrapped - _TWO_PI * correction


def _wrap_into(angle: FloatArray, scratch: FloatArray, out: FloatArray) -> FloatArray:
    """:func:`_wrap` of a float64 array written into ``out``, bit-for-bit the same values.

    For the particle filter's inner loop: no temporary array at all (the same operations in
    place, ``out=``), at the price of overwriting ``angle`` and ``scratch`` (same shape as
    ``angle``; ``out`` may be a strided view, such as a column of an ``(N, 3)`` array). The
    rounding correction, almost always zero, is skipped when no result needs it (``a - 0.0``
    is ``a``, so the values are those of :func:`_wrap` either way), and so is everything when
    every angle is in range already (the common case for particles that were wrapped at the
    last step and turned a little: :func:`_wrap` returns such angles bit-for-bit). Returns
    ``scratch``, free for the caller's next use.
    """
    if -np.pi <= angle.min() and angle.max() < np.pi:  # two reductions instead of ten passes
        out[...] = angle
        return scratch
    np.add(angle, np.pi, out=scratch)
    scratch /= _TWO_PI
    np.floor(scratch, out=scratch)
    scratch *= _TWO_PI
    wrapped = np.subtract(angle, scratch, out=angle)
    if wrapped.max() >= np.pi or wrapped.min() < -np.pi:  # two reductions, no mask arrays
        np.subtract(wrapped >= np.pi, wrapped < -np.pi, out=scratch, dtype=np.float64)
        scratch *= _TWO_PI
        np.subtract(wrapped, scratch, out=out)
    else:
        out[...] = wrapped
    return scratch


def _common_turns(angle: FloatArray) -> float | None:
    """``rint(angle / 2 pi)`` when it is the same number for every element, else None.

    Dividing by ``2 pi`` and rounding never reverse an order, so the smallest and the largest
    angle decide: two reductions, cheaper than the three passes that compute every element's.
    """
    turns = np.rint(angle.min() / _TWO_PI)
    return float(turns) if turns == np.rint(angle.max() / _TWO_PI) else None


def _wrap_float(a: float) -> float:
    """:func:`_wrap` of one Python float, with :mod:`math`.

    Numpy costs ~1 us per operation on a scalar; this is called twice per motion step.
    """
    if not math.isfinite(a):  # two finite headings beyond 1e307 rad whose difference overflows
        raise ValueError(
            "sample_motion_odometry: odom_prev and odom_now headings must be ordinary angles, "
            f"found a heading change of {a!r} rad"
        )
    wrapped = a - _TWO_PI * math.floor((a + math.pi) / _TWO_PI)
    if wrapped >= math.pi:
        wrapped -= _TWO_PI
    if wrapped < -math.pi:
        wrapped += _TWO_PI
    return wrapped


def _float_array(value: ArrayLike, fn: str, name: str, what: str) -> FloatArray:
    """``value`` as a float64 array (itself when it is one already), or a ValueError.

    The error names the function ``fn``, the argument ``name``, ``what`` it must be and what was
    found. Every validator of this module and of :mod:`solutions.particle_filter` starts here.
    """
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{fn}: {name} must be {what}, found {value!r} ({exc})") from None


def _poses(poses: ArrayLike, fn: str, name: str = "poses") -> FloatArray:
    """Validated float64 poses of shape (3,) or (N, 3), N >= 1, all finite.

    Not a copy when ``poses`` is already a float64 array: the callers never modify it.
    """
    p = _float_array(poses, fn, name, "an array of floats")
    if p.ndim not in (1, 2) or p.shape[-1] != 3:
        raise ValueError(f"{fn}: {name} must have shape (3,) or (N, 3), found {p.shape}")
    if p.shape[0] == 0 and p.ndim == 2:
        raise ValueError(f"{fn}: {name} is an empty particle set (shape {p.shape}); need N >= 1")
    if not np.isfinite(p).all():
        raise ValueError(f"{fn}: {name} must be finite, found non-finite values in {name}")
    return p


def _odom_pose(pose: ArrayLike, fn: str, name: str) -> FloatArray:
    """Validated odometry pose, shape (3,), finite."""
    p = _float_array(pose, fn, name, "a pose (x, y, theta)")
    if p.shape != (3,):
        raise ValueError(f"{fn}: {name} must be one pose of shape (3,), found shape {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError(f"{fn}: {name} must be finite, found {p.tolist()}")
    return p


def _alphas(alphas: ArrayLike, n: int, fn: str) -> FloatArray:
    """Validated alphas: ``n`` finite numbers ``>= 0``."""
    a = _float_array(alphas, fn, "alphas", f"{n} numbers >= 0")
    if a.shape != (n,) or not all(math.isfinite(v) and v >= 0 for v in a.tolist()):
        raise ValueError(f"{fn}: alphas must be {n} finite numbers >= 0, found {alphas!r}")
    return a


def _finite_array(value: ArrayLike, fn: str, name: str) -> FloatArray:
    """Validated finite number(s)."""
    a = _float_array(value, fn, name, "a number")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{fn}: {name} must be finite, found {value!r}")
    return a


def _dt(dt: float, fn: str) -> float:
    if isinstance(dt, bool) or not (isinstance(dt, int | float | np.number) and math.isfinite(dt)):
        raise ValueError(f"{fn}: dt must be a finite number of seconds >= 0, found {dt!r}")
    if dt < 0:
        raise ValueError(f"{fn}: dt must be >= 0 seconds, found {dt!r}")
    return float(dt)


def _arc(
    p: FloatArray,
    v: FloatArray | float,
    omega: FloatArray | float,
    dt: float,
    extra_turn: FloatArray | float = 0.0,
) -> FloatArray:
    """Exact arc motion of validated poses ``p`` (..., 3) with broadcastable ``v``, ``omega``.

    ``extra_turn`` (rad) is added to the final heading.
    """
    x, y, theta = p[..., 0], p[..., 1], p[..., 2]
    turn = omega * dt
    straight = np.abs(omega) < OMEGA_EPS
    # Eq. 5.9: x' = x - (v/w) sin(th) + (v/w) sin(th + w dt), and likewise y. By the sum-to-
    # product identity this is the chord of the arc, of length v dt sinc(w dt / 2), along the
    # mid-arc heading th + w dt / 2: no division by omega, continuous as omega -> 0.
    half = 0.5 * turn
    chord = v * dt * np.sinc(half / np.pi)  # np.sinc(x) = sin(pi x) / (pi x)
    heading = np.where(straight, theta, theta + half)
    chord = np.where(straight, v * dt, chord)
    out = np.empty(np.broadcast_shapes(p.shape, (*np.shape(chord), 3)), dtype=np.float64)
    out[..., 0] = x + chord * np.cos(heading)
    out[..., 1] = y + chord * np.sin(heading)
    out[..., 2] = _wrap(theta + turn + extra_turn)
    return out


def velocity_motion(poses: ArrayLike, v: ArrayLike, omega: ArrayLike, dt: float) -> FloatArray:
    """Poses after driving the twist ``(v, omega)`` for ``dt`` seconds, exactly along the arc.

    The noiseless velocity motion model (Probabilistic Robotics, eq. 5.9)::

        x' = x - (v / omega) sin(theta) + (v / omega) sin(theta + omega dt)
        y' = y + (v / omega) cos(theta) - (v / omega) cos(theta + omega dt)
        theta' = theta + omega dt

    computed in the equivalent chord form ``x' = x + v dt sinc(omega dt / 2) cos(theta +
    omega dt / 2)`` (likewise ``y`` with ``sin``; ``sinc(u) = sin(u) / u``), which never divides
    by ``omega`` and is continuous as ``omega -> 0``. For ``|omega| < 1e-9`` rad/s
    (:data:`OMEGA_EPS`) the robot drives the straight line ``x' = x + v dt cos(theta)``.

    Parameters
    ----------
    poses : array_like of float, shape (3,) or (N, 3)
        Start poses ``(x, y, theta)``, metres and radians.
    v : float or array_like of float, shape (N,)
        Linear velocity, m/s, along the robot's heading; negative drives backwards. An array
        gives one velocity per pose.
    omega : float or array_like of float, shape (N,)
        Angular velocity, rad/s, counter-clockwise positive.
    dt : float
        Duration, seconds, ``>= 0``.

    Returns
    -------
    ndarray of float64, shape (3,) or (N, 3)
        End poses (the broadcast shape of ``poses`` and the velocities), theta wrapped to
        ``[-pi, pi)``. The input is not modified.

    Raises
    ------
    ValueError
        If ``poses`` does not have shape (3,) or (N, 3), or anything is not finite, or
        ``dt < 0``.

    Examples
    --------
    A quarter circle of radius ``v / omega = 2 / pi`` m:

    >>> velocity_motion([0.0, 0.0, 0.0], v=1.0, omega=np.pi / 2, dt=1.0).round(4).tolist()
    [0.6366, 0.6366, 1.5708]
    >>> velocity_motion([[1.0, 2.0, np.pi / 2]], v=-0.5, omega=0.0, dt=2.0).round(4).tolist()
    [[1.0, 1.0, 1.5708]]
    """
    fn = "velocity_motion"
    p = _poses(poses, fn)
    v_ = _finite_array(v, fn, "v")
    w_ = _finite_array(omega, fn, "omega")
    return _arc(p, v_, w_, _dt(dt, fn))


def sample_motion_velocity(
    poses: ArrayLike,
    v: float,
    omega: float,
    dt: float,
    alphas: ArrayLike,
    rng: np.random.Generator,
) -> FloatArray:
    """Sample the velocity motion model (Probabilistic Robotics, table 5.3), one draw per pose.

    For each particle, with Gaussian noise of the given *variances* (table 5.3 of the book's
    corrected printing; standard deviation ``sqrt(variance)``)::

        v_hat     = v     + N(0, alpha1 v^2 + alpha2 omega^2)
        omega_hat = omega + N(0, alpha3 v^2 + alpha4 omega^2)
        gamma_hat =         N(0, alpha5 v^2 + alpha6 omega^2)

    then the exact arc of :func:`velocity_motion` with ``(v_hat, omega_hat)``, and a final
    rotation ``theta' += gamma_hat dt`` (without it the end poses would lie on a 2-D manifold of
    the 3-D pose space).

    Parameters
    ----------
    poses : array_like of float, shape (N, 3) (or (3,) for one particle)
        Particle poses ``(x, y, theta)``, metres and radians.
    v, omega : float
        Commanded (or measured) twist, m/s and rad/s.
    dt : float
        Duration, seconds, ``>= 0``.
    alphas : array_like of float, shape (6,)
        ``alpha1..alpha6`` of table 5.3, dimensionless, ``>= 0``.
    rng : numpy.random.Generator
        Source of noise: draws one ``(N, 3)`` array of standard normals.

    Returns
    -------
    ndarray of float64, same shape as ``poses``
        Sampled end poses, theta wrapped to ``[-pi, pi)``. With all alphas zero, exactly
        :func:`velocity_motion`.

    Raises
    ------
    ValueError
        On an empty particle set, non-finite inputs, ``dt < 0`` or alphas that are not six
        numbers ``>= 0``.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> p = sample_motion_velocity(np.zeros((20000, 3)), 1.0, 0.0, 1.0, (0.01, 0, 0, 0, 0, 0), rng)
    >>> round(float(p[:, 0].std()), 2)  # sqrt(alpha1 v^2) dt
    0.1
    """
    fn = "sample_motion_velocity"
    p = _poses(poses, fn)
    a = _alphas(alphas, 6, fn)
    v_ = float(_finite_array(v, fn, "v"))
    w_ = float(_finite_array(omega, fn, "omega"))
    dt_ = _dt(dt, fn)
    rows = p.reshape(-1, 3)
    v2, w2 = v_ * v_, w_ * w_
    std = np.sqrt([a[0] * v2 + a[1] * w2, a[2] * v2 + a[3] * w2, a[4] * v2 + a[5] * w2])  # (3,)
    z = rng.standard_normal((rows.shape[0], 3)) * std
    v_hat = v_ + z[:, 0]
    w_hat = w_ + z[:, 1]
    out = _arc(rows, v_hat, w_hat, dt_, extra_turn=z[:, 2] * dt_)
    return out.reshape(p.shape)


_FLOAT32_TRIG_MIN_SD: Final[float] = 1e-3
"""Heading noise (rad, standard deviation) from which :func:`_cos_sin` works in float32."""


def _cos_sin(
    heading: FloatArray, noise_sd: float, scratch: FloatArray
) -> tuple[NDArray[np.floating], NDArray[np.floating]]:
    """``cos`` and ``sin`` of noisy headings (rad, shape (N,)), float32 when the noise allows.

    Why: numpy computes float64 ``np.cos`` and ``np.sin`` one value at a time with the C
    library (10-16 ns a value on the course machine: a quarter of a whole filter step with
    10,000 particles) but float32 ones with SIMD, 10x faster. The price: the heading, first
    reduced to ``[-pi, pi]`` in float64 (so that unwrapped input headings cost no precision),
    is rounded to float32 (by at most 1.2e-7 rad) and float32 ``cos``/``sin`` are good to
    about 1e-7, so a particle's position moves by at most ``2e-7 |trans_hat|`` (0.2 um per
    metre driven). When the heading noise has a standard deviation ``noise_sd`` of at least
    :data:`_FLOAT32_TRIG_MIN_SD` (1e-3 rad: any real motion with AMCL's alphas), that is under
    0.02 % of the spread the noise itself gives the positions across the heading,
    ``|trans| noise_sd``: no statistic of the samples can see it. Below it (noiseless or nearly
    noiseless motion, which must be exact to rounding) float64. The float32 results are upcast
    by the caller's float64 arithmetic. ``scratch`` (float64, shape (N,)) is overwritten: it
    holds the reduction's intermediate, so that no float64 temporary is allocated.
    """
    if noise_sd >= _FLOAT32_TRIG_MIN_SD:
        # heading - 2 pi rint(heading / 2 pi), rounded to float32 on the way out of the last
        # operation (the same value as .astype(float32)), with no float64 temporary
        cos_h = np.empty(heading.shape, np.float32)
        turns = _common_turns(heading)
        if turns is None:  # in place in scratch
            np.divide(heading, _TWO_PI, out=scratch)
            np.rint(scratch, out=scratch)  # the nearest multiple of 2 pi, in turns
            scratch *= _TWO_PI
            np.subtract(heading, scratch, out=cos_h)
        else:  # one pass, h + (0.0 - 2 pi k): for k = 0 that adds +0.0, which turns a heading
            # of -0.0 into 0.0 exactly as h - 2 pi rint(h / 2 pi) does
            np.add(heading, 0.0 - _TWO_PI * turns, out=cos_h)
        sin_h = np.sin(cos_h)
        np.cos(cos_h, out=cos_h)  # in place: the reduced heading is not needed any more
        return cos_h, sin_h
    return np.cos(heading), np.sin(heading)


def _odometry_deltas(odom_prev: FloatArray, odom_now: FloatArray) -> tuple[float, float, float]:
    """``(rot1, trans, rot2)`` of the odometry displacement; ``trans < 0`` when reversing."""
    (x0, y0, th0), (x1, y1, th1) = odom_prev.tolist(), odom_now.tolist()  # Python floats
    dx, dy = x1 - x0, y1 - y0
    c, s = math.cos(th0), math.sin(th0)
    bx = c * dx + s * dy  # displacement in odom_prev's body frame: ahead
    by = -s * dx + c * dy  # and to the left
    dtheta = _wrap_float(th1 - th0)
    length = math.hypot(bx, by)
    if length < MIN_TRANSLATION:  # pure rotation: the bearing of a tiny step is meaningless
        return 0.0, bx, dtheta
    if bx < 0.0:  # reversing: drive backwards with rotations relative to the heading
        rot1 = math.atan2(-by, -bx)
        trans = -length
    else:
        rot1 = math.atan2(by, bx)
        trans = length
    return rot1, trans, _wrap_float(dtheta - rot1)


def sample_motion_odometry(
    poses: ArrayLike,
    odom_prev: ArrayLike,
    odom_now: ArrayLike,
    alphas: ArrayLike,
    rng: np.random.Generator,
) -> FloatArray:
    """Sample the odometry motion model (Probabilistic Robotics, table 5.6), one draw per pose.

    The odometry displacement from ``odom_prev`` to ``odom_now`` (both in the odometry frame) is
    decomposed into a rotation, a straight translation and a second rotation::

        rot1  = atan2(y' - y, x' - x) - theta      (wrapped)
        trans = sqrt((x' - x)^2 + (y' - y)^2)
        rot2  = theta' - theta - rot1              (wrapped)

    Each particle then moves by noisy copies of them, in its own frame, with Gaussian noise of
    the given *variances* (standard deviation ``sqrt(variance)``)::

        rot1_hat  = rot1  - N(0, alpha1 rot1^2 + alpha2 trans^2)
        trans_hat = trans - N(0, alpha3 trans^2 + alpha4 rot1^2 + alpha4 rot2^2)
        rot2_hat  = rot2  - N(0, alpha1 rot2^2 + alpha2 trans^2)
        x' = x + trans_hat cos(theta + rot1_hat)
        y' = y + trans_hat sin(theta + rot1_hat)
        theta' = theta + rot1_hat + rot2_hat

    The alphas mean what ROS AMCL's ``odom_alpha1..4`` mean (``odom_model_type: diff``, default
    0.2 each, :class:`labkit.filtering.FilterParams`): ``alpha1`` rotation noise from
    rotation, ``alpha2`` rotation noise from translation, ``alpha3`` translation noise from
    translation, ``alpha4`` translation noise from rotation (dimensionless: variances in
    rad^2 and m^2 per rad^2 or m^2 of motion).

    Two cases the printed table gets wrong or leaves open:

    * **Backward motion.** When the displacement points behind ``odom_prev``'s heading
      (its component along the heading is negative), table 5.6 as printed would turn by about
      pi (``rot1 ~ +-pi``), drive forwards, and turn back by ``rot2 ~ -+pi``: the same mean
      motion, but with rotation noise ``alpha1 pi^2`` on a robot that never turned (and the
      seed lab's ``abs(dist)`` drove such a robot forwards). Here reversing is detected and the
      translation is negative, ``trans = -sqrt(...)``, with ``rot1 = atan2(-dy_b, -dx_b)``, the
      bearing of the *reversed* displacement relative to the heading (``dx_b, dy_b``: the
      displacement in ``odom_prev``'s frame), so ``rot1`` and ``rot2`` stay small. The noise
      uses ``trans^2``, so it does not depend on the sign. (AMCL keeps ``rot1 ~ pi`` but uses
      ``min(|rot|, |pi - rot|)`` in the variances: the same idea.)
    * **Pure rotation.** When the translation is shorter than :data:`MIN_TRANSLATION`
      (1e-6 m), its bearing is meaningless (``atan2`` of rounding noise): ``rot1 = 0``,
      ``rot2`` is the whole heading change and ``trans`` is the (signed) component of the
      displacement along the heading.

    With all alphas zero every particle moves by exactly the odometry displacement expressed in
    its own frame (to rounding; within 1e-6 m for a translation shorter than
    :data:`MIN_TRANSLATION`).

    Speed (this is the inner loop of the particle filter): everything is vectorised over the
    particles, and when the heading noise ``sqrt(alpha1 rot1^2 + alpha2 trans^2)`` is at least
    1e-3 rad, ``cos`` and ``sin`` of the noisy headings are taken in float32 (10x faster than
    float64 here), which moves each position by at most ``2e-7 |trans_hat|``, under 0.02 % of
    the noise's own spread (:func:`_cos_sin`); noiseless motion stays exact in float64.

    Parameters
    ----------
    poses : array_like of float, shape (N, 3) (or (3,) for one particle)
        Particle poses ``(x, y, theta)`` in the world frame, metres and radians, ``N >= 1``.
    odom_prev, odom_now : array_like of float, shape (3,)
        Consecutive odometry poses in the odometry frame, metres and radians (thetas need not
        be wrapped).
    alphas : array_like of float, shape (4,)
        ``alpha1..alpha4``, dimensionless, ``>= 0``.
    rng : numpy.random.Generator
        Source of noise: three calls of ``N`` standard normals each, float64, for ``rot1``,
        then ``trans``, then ``rot2`` (the same numbers as one call
        ``rng.standard_normal((3, N))``, row by row).

    Returns
    -------
    ndarray of float64, same shape as ``poses``
        Sampled new poses, theta wrapped to ``[-pi, pi)``. The input is not modified.

    Raises
    ------
    ValueError
        Naming the argument: an empty particle set, a pose that is not finite or of the wrong
        shape, alphas that are not four numbers ``>= 0``.

    Examples
    --------
    Reversing 0.5 m, noiseless, from two particles facing +x and +y:

    >>> rng = np.random.default_rng(0)
    >>> p = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, np.pi / 2]])
    >>> sample_motion_odometry(p, [2.0, 0, 0], [1.5, 0, 0], (0, 0, 0, 0), rng).round(6).tolist()
    [[-0.5, 0.0, 0.0], [1.0, 0.5, 1.570796]]
    >>> sample_motion_odometry(p, [0, 0, 0], [0, 0, np.nan], (0, 0, 0, 0), rng)
    Traceback (most recent call last):
    ...
    ValueError: sample_motion_odometry: odom_now must be finite, found [0.0, 0.0, nan]
    """
    fn = "sample_motion_odometry"
    p = _poses(poses, fn)
    prev = _odom_pose(odom_prev, fn, "odom_prev")
    now = _odom_pose(odom_now, fn, "odom_now")
    return _sample_odometry(p, prev, now, _alphas(alphas, 4, fn).tolist(), rng)


def _sample_odometry(
    p: FloatArray,
    odom_prev: FloatArray,
    odom_now: FloatArray,
    alphas: Sequence[float],
    rng: np.random.Generator,
) -> FloatArray:
    """:func:`sample_motion_odometry` on validated input (what the particle filter calls).

    Every array operation writes into an existing array (``out=``, ``+=``, ``*=``): the filter
    calls this at every step, and fresh temporaries of N floats each cost time to allocate
    and, when the C library hands freed memory back to the system between steps, page faults
    to get it back. Three arrays of N float64 and two of N float32 besides the result; the
    values are those of the formulas in the order they are written (``rot1 - sd z`` as
    ``(-sd) z + rot1``: negation is exact, so the float64 results are the same).
    """
    a1, a2, a3, a4 = alphas  # Python floats: scalar maths is cheaper
    rot1, trans, rot2 = _odometry_deltas(odom_prev, odom_now)
    r1, t2, r2 = rot1 * rot1, trans * trans, rot2 * rot2
    sd_rot1 = math.sqrt(a1 * r1 + a2 * t2)  # the standard deviations of the three noises
    sd_trans = math.sqrt(a3 * t2 + a4 * (r1 + r2))
    sd_rot2 = math.sqrt(a1 * r2 + a2 * t2)
    rows = p.reshape(-1, 3)
    n = rows.shape[0]
    heading = rng.standard_normal(n)  # the rot1 noise, then rot1_hat, then the heading
    heading *= -sd_rot1
    heading += rot1  # rot1_hat
    heading += rows[:, 2]  # theta + rot1_hat: the direction of the translation
    trans_hat = np.empty(n)  # first the scratch of _cos_sin
    cos_h, sin_h = _cos_sin(heading, sd_rot1, trans_hat)
    rng.standard_normal(out=trans_hat)  # the trans noise, in place
    trans_hat *= -sd_trans
    trans_hat += trans
    rot2_hat = rng.standard_normal(n)  # the rot2 noise
    rot2_hat *= -sd_rot2
    rot2_hat += rot2
    heading += rot2_hat  # theta + rot1_hat + rot2_hat
    out = np.empty_like(rows)
    x, y, theta = out[:, 0], out[:, 1], out[:, 2]  # column views, written in place
    scratch = _wrap_into(heading, rot2_hat, theta)  # rot2_hat is free now: the wrap's scratch
    np.multiply(trans_hat, cos_h, out=scratch)  # contiguous, then one pass into the column
    np.add(rows[:, 0], scratch, out=x)
    np.multiply(trans_hat, sin_h, out=scratch)
    np.add(rows[:, 1], scratch, out=y)
    return out.reshape(p.shape)
