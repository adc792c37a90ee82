"""Tests of the public checks of notebook 03 (labkit.checks.motion_models).

Every check must pass for the reference solution and for independent correct implementations
written here (an RK4 integration of the unicycle, a centre-of-rotation formula, per-particle
loops), and every plausible wrong answer must fail the check meant for it with a report that
names its mistake (asserted on a distinctive substring of the hint). The hand-computed spreads
of the one-alpha-at-a-time checks are re-derived by Monte Carlo with a plain per-particle loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import labkit.checks.motion_models as mm
import solutions.motion_models as ref
from labkit.checks.core import CheckReport, registered, run_checks

PI, TAU = math.pi, 2 * math.pi


def wrap(a: Any) -> Any:
    return (np.asarray(a, dtype=float) + PI) % TAU - PI


def report_of(fn: Callable[..., Any], name: str) -> CheckReport:
    """Run the checks of exercise ``name`` on ``fn`` (renamed so that ``check`` finds them)."""
    fn.__name__ = name
    return run_checks(fn)


def title_of(name: str, check: Callable[..., Any]) -> str:
    (title,) = [t for t, f in registered(name) if f is check]
    return title


def assert_fails_with(report: CheckReport, name: str, check: Callable[..., Any], hint: str):
    """The check ``check`` failed, and its report contains ``hint``."""
    title = title_of(name, check)
    (result,) = [r for r in report.results if r.title == title]
    assert not result.passed, f"{title!r} passed"
    assert hint in result.detail, result.detail
    assert hint in str(report)


def careful(poses: Any, dt: float = 0.0, alphas: Any = None, n_alphas: int = 0, **finite: Any):
    """The checks a careful student writes first: a ValueError naming the bad argument.

    ``finite`` maps an argument's name to ``(its shape, its value)``.
    """
    p = np.asarray(poses, dtype=float)
    if p.shape[-1:] != (3,) or p.ndim > 2 or p.size == 0 or not np.isfinite(p).all():
        raise ValueError(f"poses must be finite, of shape (3,) or (N, 3), found {p.shape}")
    for name, (shape, value) in finite.items():
        if np.shape(value) != shape or not np.isfinite(value).all():
            raise ValueError(f"{name} must be finite, of shape {shape}, found {value!r}")
    if not dt >= 0:
        raise ValueError(f"dt must be >= 0 seconds, found {dt!r}")
    if n_alphas and (len(alphas) != n_alphas or min(alphas) < 0):
        raise ValueError(f"alphas must be {n_alphas} numbers >= 0, found {alphas!r}")


# ----------------------------------------------------------------- correct velocity_motion
def vm_rk4(poses, v, omega, dt):
    """Independent: integrate x' = v cos th, y' = v sin th, th' = omega with RK4 (2000 steps)."""
    careful(poses, dt, v=((), v), omega=((), omega))
    p = np.array(poses, dtype=float)
    x, y, th = p[..., 0], p[..., 1], p[..., 2]
    h = dt / 2000
    for _ in range(2000):

        def f(t):
            return v * np.cos(t), v * np.sin(t)

        k1, k2 = f(th), f(th + omega * h / 2)
        k4 = f(th + omega * h)
        x = x + h / 6 * (k1[0] + 4 * k2[0] + k4[0])  # k2 == k3: th' does not depend on x, y
        y = y + h / 6 * (k1[1] + 4 * k2[1] + k4[1])
        th = th + omega * h
    return np.stack([x, y, wrap(th)], axis=-1)


def vm_centre(poses, v, omega, dt):
    """Independent: rotate about the centre of the circle; a straight line for tiny omega."""
    careful(poses, dt, v=((), v), omega=((), omega))
    p = np.array(poses, dtype=float)
    z = p[..., 0] + 1j * p[..., 1]
    th = p[..., 2]
    if abs(omega) < 1e-9:
        z = z + v * dt * np.exp(1j * th)
    else:
        centre = z + (v / omega) * 1j * np.exp(1j * th)
        z = centre + (z - centre) * np.exp(1j * omega * dt)
    return np.stack([z.real, z.imag, wrap(th + omega * dt)], axis=-1)


@pytest.mark.parametrize("fn", [ref.velocity_motion, vm_rk4, vm_centre], ids=lambda f: f.__name__)
def test_correct_velocity_motions_pass_every_check(fn: Callable[..., Any]) -> None:
    report = report_of(fn, "velocity_motion")
    assert report.passed, str(report)
    assert len(report.results) == len(registered("velocity_motion"))


# ----------------------------------------------------------------- wrong velocity_motion
def vm_variant(straight="abs(omega) < 1e-9", c="cos", s="sin", arc=True, speed=False,
               wrapped=True, degrees=False, rows_only=False, in_place=False):  # fmt: skip
    def velocity_motion(poses, v, omega, dt):
        p = np.asarray(poses, dtype=float) if in_place else np.array(poses, dtype=float)
        if rows_only:
            x, y, th = p[:, 0], p[:, 1], p[:, 2].copy()
        else:
            x, y, th = p[..., 0], p[..., 1], p[..., 2].copy()
        v = abs(v) if speed else v
        cf, sf = getattr(np, c), getattr(np, s)
        is_straight = {"abs(omega) < 1e-9": abs(omega) < 1e-9, "omega == 0": omega == 0,
                       "never": False}[straight]  # fmt: skip
        with np.errstate(all="ignore"):
            if is_straight or not arc:
                nx, ny = x + v * dt * cf(th), y + v * dt * sf(th)
            else:
                r = np.float64(v) / np.float64(omega)
                nx = x - r * sf(th) + r * sf(th + omega * dt)
                ny = y + r * cf(th) - r * cf(th + omega * dt)
        a = th + omega * dt
        a = wrap(a) if wrapped else a
        a = np.degrees(a) if degrees else a
        if in_place:
            p[..., 0], p[..., 1], p[..., 2] = nx, ny, a
            return p
        return np.stack([nx, ny, a], axis=-1)

    return velocity_motion


WRONG_VM = {
    "division_by_zero": (vm_variant(straight="never"), mm.check_straight, "divides by omega"),
    "seed_frame_mixup": (vm_variant(c="sin", s="cos"), mm.check_straight, "x and y are mixed up"),
    "euler_step": (vm_variant(arc=False), mm.check_quarter_circle, "one straight Euler step"),
    "not_wrapped": (vm_variant(wrapped=False), mm.check_wrapped, "the heading is not wrapped"),
    "degrees_out": (vm_variant(degrees=True), mm.check_wrapped, "radians, not degrees"),
    "seed_abs_speed": (vm_variant(speed=True), mm.check_backward, "must drive backwards"),
    "only_exact_zero": (vm_variant(straight="omega == 0"), mm.check_tiny_omega,
                        "almost zero"),
    "rows_only": (vm_variant(rows_only=True), mm.check_straight, "one pose of shape (3,)"),
    "in_place": (vm_variant(in_place=True), mm.check_vm_no_side_effect, "in place"),
    "no_validation": (vm_variant(), mm.check_vm_bad_input,
                      "under Raises: ValueError if poses does not have shape (3,) or (N, 3)"),
}  # fmt: skip


def vm_arc_swapped(poses, v, omega, dt):
    p = np.array(poses, dtype=float)
    x, y, th = p[..., 0], p[..., 1], p[..., 2]
    if abs(omega) < 1e-9:
        return np.stack([x + v * dt * np.cos(th), y + v * dt * np.sin(th), wrap(th)], axis=-1)
    r = v / omega
    nx = x + r * np.cos(th) - r * np.cos(th + omega * dt)
    ny = y - r * np.sin(th) + r * np.sin(th + omega * dt)
    return np.stack([nx, ny, wrap(th + omega * dt)], axis=-1)


WRONG_VM["arc_sin_cos_swap"] = (vm_arc_swapped, mm.check_quarter_circle, "sin and cos are swapped")


@pytest.mark.parametrize("variant", sorted(WRONG_VM))
def test_each_wrong_velocity_motion_fails_its_check_with_its_hint(variant: str) -> None:
    fn, check, hint = WRONG_VM[variant]
    report = report_of(fn, "velocity_motion")
    assert not report.passed
    assert_fails_with(report, "velocity_motion", check, hint)


# ----------------------------------------------------------------- samplers, independent
def _arc(x, y, th, v, w, dt):
    if abs(w) < 1e-9:
        return x + v * dt * math.cos(th), y + v * dt * math.sin(th)
    r = v / w
    return x - r * math.sin(th) + r * math.sin(th + w * dt), y + r * math.cos(th) - r * math.cos(
        th + w * dt
    )


def smv_loop(poses, v, omega, dt, alphas, rng):
    """Independent: table 5.3, one particle at a time, three scalar draws each."""
    careful(poses, dt, alphas, 6, v=((), v), omega=((), omega))
    p = np.array(poses, dtype=float)
    rows = p.reshape(-1, 3)
    a = alphas
    out = np.empty_like(rows)
    for i, (x, y, th) in enumerate(rows):
        vh = v + rng.normal(0.0, math.sqrt(a[0] * v * v + a[1] * omega * omega))
        wh = omega + rng.normal(0.0, math.sqrt(a[2] * v * v + a[3] * omega * omega))
        gh = rng.normal(0.0, math.sqrt(a[4] * v * v + a[5] * omega * omega))
        out[i, :2] = _arc(x, y, th, vh, wh, dt)
        out[i, 2] = float(wrap(th + wh * dt + gh * dt))
    return out.reshape(p.shape)


def smo_loop(poses, odom_prev, odom_now, alphas, rng):
    """Independent: table 5.6 per particle, the step taken in odom_prev's frame; reversing."""
    careful(poses, 0.0, alphas, 4, odom_prev=((3,), odom_prev), odom_now=((3,), odom_now))
    p = np.array(poses, dtype=float)
    rows = p.reshape(-1, 3)
    (x0, y0, t0), (x1, y1, t1) = odom_prev, odom_now
    a1, a2, a3, a4 = alphas
    step = complex(x1 - x0, y1 - y0) * complex(math.cos(-t0), math.sin(-t0))  # body frame
    trans = abs(step)
    if trans < 1e-9:
        rot1, trans = 0.0, step.real
    elif step.real < 0:
        rot1, trans = math.atan2(-step.imag, -step.real), -trans
    else:
        rot1 = math.atan2(step.imag, step.real)
    rot2 = float(wrap(t1 - t0 - rot1))
    out = np.empty_like(rows)
    for i, (x, y, th) in enumerate(rows):
        r1 = rot1 - rng.normal(0, math.sqrt(a1 * rot1**2 + a2 * trans**2))
        tr = trans - rng.normal(0, math.sqrt(a3 * trans**2 + a4 * (rot1**2 + rot2**2)))
        r2 = rot2 - rng.normal(0, math.sqrt(a1 * rot2**2 + a2 * trans**2))
        out[i] = x + tr * math.cos(th + r1), y + tr * math.sin(th + r1), float(wrap(th + r1 + r2))
    return out.reshape(p.shape)


@pytest.mark.parametrize("fn", [ref.sample_motion_velocity, smv_loop], ids=lambda f: f.__name__)
def test_correct_velocity_samplers_pass_every_check(fn: Callable[..., Any]) -> None:
    report = report_of(fn, "sample_motion_velocity")
    assert report.passed, str(report)


@pytest.mark.parametrize("fn", [ref.sample_motion_odometry, smo_loop], ids=lambda f: f.__name__)
def test_correct_odometry_samplers_pass_every_check(fn: Callable[..., Any]) -> None:
    report = report_of(fn, "sample_motion_odometry")
    assert report.passed, str(report)


def test_the_hand_computed_spreads_hold_by_monte_carlo() -> None:
    rng = np.random.default_rng(7)
    n = 40_000
    for i, v, omega, stds, exact, centre in mm.SMV_ALPHA_CASES:
        alphas = tuple(0.01 if j == i else 0.0 for j in range(6))
        s = mm.spreads(smv_loop(np.zeros((n, 3)), v, omega, 1.0, alphas, rng), np.array(centre))
        for k, sd in stds.items():
            assert abs(s[k] - sd) <= 0.02 * sd, (i, k, s[k], sd)
        assert all(s[k] <= 1e-12 for k in exact), (i, s)
    for i, now, stds, exact, centre in mm.SMO_ALPHA_CASES:
        alphas = tuple(0.01 if j == i else 0.0 for j in range(4))
        got = smo_loop(np.zeros((n, 3)), (0.0, 0.0, 0.0), now, alphas, rng)
        s = mm.spreads(got, np.array(centre))
        for k, sd in stds.items():
            assert abs(s[k] - sd) <= 0.02 * sd, (i, k, s[k], sd)
        assert all(s[k] <= 1e-12 for k in exact), (i, s)


# ----------------------------------------------------------------- wrong samplers
def smv_variant(gen=None, normal="rng", sd=None, size=True, speed=False, wrapped=True,
                frame=False, rows_only=False, in_place=False):  # fmt: skip
    def sample_motion_velocity(poses, v, omega, dt, alphas, rng):
        p = np.asarray(poses, dtype=float) if in_place else np.array(poses, dtype=float)
        if rows_only:
            p[:, :]  # a (3,) input raises IndexError: too many indices
        rows = p.reshape(-1, 3)
        n = len(rows)
        if gen is not None:
            rng = gen()
        a1, a2, a3, a4, a5, a6 = alphas
        std = sd or (lambda x, y, v, w: np.sqrt(x * v**2 + y * w**2))
        draw = {
            "rng": lambda s: rng.normal(0.0, s, n if size else None),
            "global": lambda s: np.random.normal(0.0, s, n),  # noqa: NPY002
            "uniform": lambda s: rng.random(n) * s,
        }[normal]
        vh = (abs(v) if speed else v) + draw(std(a1, a2, v, omega))
        wh = omega + draw(std(a3, a4, v, omega))
        gh = draw(std(a5, a6, v, omega))
        out = np.empty_like(rows)
        for i in range(n):
            vi, wi = np.broadcast_to(vh, (n,))[i], np.broadcast_to(wh, (n,))[i]
            x, y = _arc(rows[i, 0], rows[i, 1], rows[i, 2], vi, wi, dt)
            out[i, :2] = (y, x) if frame else (x, y)
            out[i, 2] = rows[i, 2] + wi * dt + np.broadcast_to(gh, (n,))[i] * dt
        out[:, 2] = wrap(out[:, 2]) if wrapped else out[:, 2]
        if in_place:
            rows[...] = out
            return p
        return out.reshape(p.shape)

    return sample_motion_velocity


def _frame_mixed(fn):
    """Swap x and y of the displacement (not of the absolute position)."""

    def sample_motion_velocity(poses, v, omega, dt, alphas, rng):
        p = np.array(poses, dtype=float)
        out = np.array(fn(p, v, omega, dt, alphas, rng), dtype=float)
        d = out[..., :2] - p[..., :2]
        out[..., 0], out[..., 1] = p[..., 0] + d[..., 1], p[..., 1] + d[..., 0]
        return out

    return sample_motion_velocity


WRONG_SMV = {
    "seed_recreated_generator": (smv_variant(gen=lambda: np.random.default_rng(0)),
                                 mm.check_smv_rng, "the same rng gave identical samples"),
    "global_np_random": (smv_variant(normal="global"), mm.check_smv_rng, "np.random.normal"),
    "ignores_rng": (smv_variant(gen=np.random.default_rng), mm.check_smv_rng,
                    "does not draw from the rng"),
    "one_noise_for_all": (smv_variant(size=False), mm.check_smv_rng,
                          "all particles got the same noise"),
    "std_not_variance": (smv_variant(sd=lambda x, y, v, w: x * v**2 + y * w**2),
                         mm.check_smv_each_alpha, "are variances"),
    "alphas_column_wise": (smv_variant(sd=None), None, None),  # replaced below
    "seed_linear_std": (smv_variant(sd=lambda x, y, v, w: x * v + y * w), mm.check_smv_speed,
                        "negative standard deviation"),
    "variance_not_squared": (smv_variant(sd=lambda x, y, v, w: np.sqrt(x * v + y * w)),
                             mm.check_smv_speed, "contain nan"),
    "mean_off": (smv_variant(normal="uniform"), mm.check_smv_mean, "zero mean"),
    "seed_abs_speed": (smv_variant(speed=True), mm.check_smv_speed, "must drive backwards"),
    "not_wrapped": (smv_variant(wrapped=False), mm.check_smv_wrapped,
                    "the heading is not wrapped"),
    "seed_frame_mixup": (_frame_mixed(ref.sample_motion_velocity), mm.check_smv_noiseless,
                         "x and y are mixed up"),
    "rows_only": (smv_variant(rows_only=True), mm.check_smv_shapes, "one pose of shape (3,)"),
    "in_place": (smv_variant(in_place=True), mm.check_smv_shapes, "in place"),
}  # fmt: skip


def smv_column_wise(poses, v, omega, dt, alphas, rng):
    a1, a2, a3, a4, a5, a6 = alphas
    return ref.sample_motion_velocity(poses, v, omega, dt, (a1, a3, a2, a4, a5, a6), rng)


WRONG_SMV["alphas_column_wise"] = (smv_column_wise, mm.check_smv_each_alpha, "wrong order")
WRONG_SMV["no_validation"] = (
    smv_variant(),
    mm.check_smv_bad_input,
    "under Raises: ValueError on an empty particle set, non-finite inputs",
)


@pytest.mark.parametrize("variant", sorted(WRONG_SMV))
def test_each_wrong_velocity_sampler_fails_its_check_with_its_hint(variant: str) -> None:
    fn, check, hint = WRONG_SMV[variant]
    report = report_of(fn, "sample_motion_velocity")
    assert_fails_with(report, "sample_motion_velocity", check, hint)


def smo_variant(decompose="ref", gen=None, normal="rng", sd=None, result="ref",
                wrapped=True, in_place=False):  # fmt: skip
    def sample_motion_odometry(poses, odom_prev, odom_now, alphas, rng):
        p = np.asarray(poses, dtype=float) if in_place else np.array(poses, dtype=float)
        rows = p.reshape(-1, 3)
        n = len(rows)
        if gen is not None:
            rng = gen()
        (x0, y0, t0), (x1, y1, t1) = np.asarray(odom_prev, float), np.asarray(odom_now, float)
        dx, dy = x1 - x0, y1 - y0
        if decompose == "book":
            rot1, trans = float(wrap(math.atan2(dy, dx) - t0)), math.hypot(dx, dy)
        elif decompose == "seed":
            rot1, trans = 0.0, abs(math.sqrt(dx * dx + dy * dy))
        else:
            ahead = math.cos(t0) * dx + math.sin(t0) * dy
            left = -math.sin(t0) * dx + math.cos(t0) * dy
            trans = math.hypot(dx, dy)
            if trans < 1e-9:
                rot1 = 0.0
            elif ahead < 0:
                rot1, trans = math.atan2(-left, -ahead), -trans
            else:
                rot1 = math.atan2(left, ahead)
        rot2 = float(wrap(t1 - t0 - rot1))
        a1, a2, a3, a4 = alphas
        sds = (
            sd
            or (
                lambda r1, t, r2: (
                    np.sqrt(a1 * r1**2 + a2 * t**2),
                    np.sqrt(a3 * t**2 + a4 * (r1**2 + r2**2)),
                    np.sqrt(a1 * r2**2 + a2 * t**2),
                )
            )
        )(rot1, trans, rot2)
        draw = {
            "rng": lambda s: rng.normal(0.0, s, n),
            "global": lambda s: np.random.normal(0.0, s, n),  # noqa: NPY002
        }[normal]
        r1, tr, r2 = rot1 - draw(sds[0]), trans - draw(sds[1]), rot2 - draw(sds[2])
        h = rows[:, 2] + r1
        if result == "frame":
            x, y = rows[:, 0] + tr * np.sin(h), rows[:, 1] + tr * np.cos(h)
        elif result == "world":
            x, y, h = rows[:, 0] + dx, rows[:, 1] + dy, rows[:, 2] + r1
        else:
            x, y = rows[:, 0] + tr * np.cos(h), rows[:, 1] + tr * np.sin(h)
        th = h + r2
        th = wrap(th) if wrapped else th
        if in_place:
            rows[:, 0], rows[:, 1], rows[:, 2] = x, y, th
            return p
        return np.column_stack([x, y, th]).reshape(p.shape)

    return sample_motion_odometry


WRONG_SMO = {
    "book_as_printed": (smo_variant(decompose="book"), mm.check_smo_reverse_no_rotation_noise,
                        "table 5.6 as printed turns by"),
    "seed_model_turn": (smo_variant(decompose="seed"), mm.check_smo_turn,
                        "first turn by rot1"),
    "seed_model_abs_dist": (smo_variant(decompose="seed"), mm.check_smo_backward,
                            "must drive backwards"),
    "world_delta": (smo_variant(result="world"), mm.check_smo_turned_frame,
                    "measured in the odometry frame"),
    "seed_frame_mixup": (smo_variant(result="frame"), mm.check_smo_straight,
                         "x and y are mixed up"),
    "not_wrapped": (smo_variant(wrapped=False), mm.check_smo_turn, "the heading is not wrapped"),
    "std_not_variance": (smo_variant(sd=lambda r1, t, r2: (0.01 * (r1**2 + t**2),) * 3),
                         None, None),  # replaced below
    "seed_recreated_generator": (smo_variant(gen=lambda: np.random.default_rng(0)),
                                 mm.check_smo_rng, "the same rng gave identical samples"),
    "global_np_random": (smo_variant(normal="global"), mm.check_smo_rng, "np.random.normal"),
    "ignores_rng": (smo_variant(gen=np.random.default_rng), mm.check_smo_rng,
                    "does not draw from the rng"),
    "in_place": (smo_variant(in_place=True), mm.check_smo_shapes, "in place"),
}  # fmt: skip


def smo_sd(kind: str):
    """Wrong standard deviations, closing over the alphas at call time."""

    def variant(poses, odom_prev, odom_now, alphas, rng):
        a1, a2, a3, a4 = alphas
        sd = {
            "var": lambda r1, t, r2: (a1 * r1**2 + a2 * t**2, a3 * t**2 + a4 * (r1**2 + r2**2),
                                      a1 * r2**2 + a2 * t**2),
            "linear": lambda r1, t, r2: (a1 * r1 + a2 * t, a3 * t + a4 * (r1 + r2),
                                         a1 * r2 + a2 * t),
            "swap23": lambda r1, t, r2: (np.sqrt(a1 * r1**2 + a3 * t**2),
                                         np.sqrt(a2 * t**2 + a4 * (r1**2 + r2**2)),
                                         np.sqrt(a1 * r2**2 + a3 * t**2)),
        }[kind]  # fmt: skip
        return smo_variant(sd=sd)(poses, odom_prev, odom_now, alphas, rng)

    return variant


WRONG_SMO["std_not_variance"] = (smo_sd("var"), mm.check_smo_each_alpha, "are variances")
WRONG_SMO["seed_linear_std"] = (smo_sd("linear"), mm.check_smo_each_alpha,
                                "negative standard deviation")  # fmt: skip
WRONG_SMO["alphas_2_3_swapped"] = (smo_sd("swap23"), mm.check_smo_each_alpha, "wrong order")
WRONG_SMO["no_validation"] = (
    smo_variant(),
    mm.check_smo_bad_input,
    "bad input must not give an answer: check poses and raise ValueError naming it",
)


def smo_unnamed(poses, odom_prev, odom_now, alphas, rng):
    """Refuses bad input, but its message does not say which argument is wrong."""
    try:
        careful(poses, 0.0, alphas, 4, odom_prev=((3,), odom_prev), odom_now=((3,), odom_now))
    except ValueError:
        raise ValueError("invalid input") from None
    return ref.sample_motion_odometry(poses, odom_prev, odom_now, alphas, rng)


WRONG_SMO["message_names_nothing"] = (
    smo_unnamed,
    mm.check_smo_bad_input,
    "the message should name 'poses'",
)


@pytest.mark.parametrize("variant", sorted(WRONG_SMO))
def test_each_wrong_odometry_sampler_fails_its_check_with_its_hint(variant: str) -> None:
    fn, check, hint = WRONG_SMO[variant]
    report = report_of(fn, "sample_motion_odometry")
    assert_fails_with(report, "sample_motion_odometry", check, hint)


def test_stubs_are_reported_as_not_implemented() -> None:
    for name in ("velocity_motion", "sample_motion_velocity", "sample_motion_odometry"):

        def stub(*args):
            raise NotImplementedError

        report = report_of(stub, name)
        assert not report.implemented
        assert "not implemented yet" in str(report)


def test_the_checks_do_not_touch_the_global_random_state() -> None:
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    for fn, name in [(ref.velocity_motion, "velocity_motion"),
                     (ref.sample_motion_velocity, "sample_motion_velocity"),
                     (ref.sample_motion_odometry, "sample_motion_odometry")]:  # fmt: skip
        assert report_of(fn, name).passed
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
