"""Public checks of ``mcl_step`` (notebook 05): one step of AMCL's filter on the room.

Six particles in the room, its true distances as the likelihood field, noiseless motion (all
alphas 0) so that the moved particles are known exactly. The fixture builder stored the moved
particles, the new weights and the averages of augmented MCL (and the weights and averages of
typical mistakes); the checks compare with those, and test what is random by properties: a
resampled set is drawn from the moved particles with equal weights, random particles are put
in about as often as ``p_random`` says (a binomial test over 40 seeds), KLD-sampling keeps as
many particles as the bound asks for the bins of the set.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text, crash, returned_none
from labkit.checks.lidar_localization.common import P_MIN, ROOM_GRID, quiet, room, stored
from labkit.checks.lidar_localization.field import room_case
from labkit.checks.lidar_localization.likelihood import GEOMETRY, GEOMETRY60
from labkit.checks.recurring import expect_refusals, expect_unchanged, expect_uses_rng, refusal
from labkit.localization import MCLMap, MCLParams, MCLState

STEP_PARTICLES = np.array(
    [
        [0.31, 1.21, 0.1],
        [0.52, 1.03, -0.3],
        [1.61, 1.02, 0.6],
        [0.02, 1.91, 2.0],
        [1.57, 2.03, -2.5],
        [0.92, 1.62, 1.2],
    ]
)
"""Six particles in the room's free space."""
STEP_WEIGHTS = np.array([0.1, 0.2, 0.15, 0.25, 0.2, 0.1])
ODOM_PREV = np.array([2.0, -1.0, 0.5])
ODOM_NOW = np.array([2.0 + 0.3 * math.cos(0.5), -1.0 + 0.3 * math.sin(0.5), 0.7])
"""0.3 m straight ahead of ODOM_PREV, then 0.2 rad to the left: more than update_min_d."""
STEP_RANGES = np.array([0.45, 0.62, 0.38, 0.7, 0.52, 0.33, 0.6, 0.41])
"""An 8-beam scan (``likelihood.GEOMETRY``)."""
STEP_RANGES60 = np.round(0.5 + 0.2 * np.sin(np.arange(60) * 0.9), 3)
"""A 60-beam scan (``likelihood.GEOMETRY60``)."""
NO_LASER = np.zeros(3)
NOISELESS = (0.0, 0.0, 0.0, 0.0)
WEIGHTS_PARAMS = MCLParams(alphas=NOISELESS, resample_interval=10)
"""Noiseless, and no resampling before the tenth update."""
LOG_PARAMS = MCLParams(
    alphas=NOISELESS, sigma_hit=0.05, z_rand=0.0, max_dist=1.0, max_beams=60, resample_interval=10
)
"""Every particle's log-likelihood far below -745: exp of it is 0 in float64 (each beam's
likelihood stays above it: d <= max_dist = 1 m is 200 sigma^2 at most)."""
AUGMENTED_PARAMS = MCLParams(
    alphas=NOISELESS, augmented=True, alpha_fast=0.5, resample_interval=1, resample_threshold=1.0
)
AVERAGES = (5.0, 5.0)
"""w_slow and w_fast of the augmented case's state: the scan fits far worse than that."""
KLD_PARAMS = MCLParams(
    alphas=NOISELESS,
    kld=True,
    kld_err=0.05,
    min_particles=20,
    max_particles=400,
    likelihood_power=0.02,
    resample_interval=1,
    resample_threshold=1.0,
)
"""KLD-sampling, resampling at every update; a weak likelihood keeps the weights near equal."""
TIGHT = np.array([[0.6, 1.3, 0.02 * k] for k in range(6)])
"""Six particles in one bin of KLD's histogram."""


def mcl_map() -> MCLMap:
    """The room as the filter sees it: its stored distances, its free cells."""
    return MCLMap(ROOM_GRID, stored_floats(room_case()["expected"]), ~room())


def _state(
    particles: FloatArray = STEP_PARTICLES,
    weights: FloatArray = STEP_WEIGHTS,
    **fields: Any,
) -> MCLState:
    return MCLState(particles, weights, ODOM_PREV, **fields)


def _shown(state: MCLState, odom_now: FloatArray, n_beams: int, params: MCLParams) -> Text:
    changed = {
        f: getattr(params, f)
        for f in params.__dataclass_fields__
        if getattr(params, f) != getattr(MCLParams(), f)
    }
    return Text(
        f"state: {state.n_particles} particles in the room, weights "
        f"{np.round(state.weights, 4).tolist()}, odom {state.odom.tolist()}, force_update "
        f"{state.force_update}, updates_since_resample {state.updates_since_resample}, "
        f"w_slow {state.w_slow:g}, w_fast {state.w_fast:g}; odom_now "
        f"{np.round(odom_now, 4).tolist()}, a {n_beams}-beam scan, laser_pose [0, 0, 0], the "
        f"room's map, params=MCLParams({', '.join(f'{k}={v!r}' for k, v in changed.items())}), rng"
    )


def _step(
    fn: Fn,
    state: MCLState,
    params: MCLParams,
    *,
    odom_now: FloatArray = ODOM_NOW,
    ranges: FloatArray = STEP_RANGES,
    seed: int = 0,
) -> tuple[MCLState, Text]:
    """The student's new state, or a Mismatch saying what came back instead."""
    geometry = GEOMETRY if ranges.shape[0] == 8 else GEOMETRY60
    shown = _shown(state, odom_now, ranges.shape[0], params)
    expected = Text("a new MCLState")
    try:
        got = quiet(
            fn,
            state,
            odom_now.copy(),
            ranges.copy(),
            geometry,
            NO_LASER.copy(),
            mcl_map(),
            params,
            np.random.default_rng(seed),
        )
    except ValueError as exc:
        if "weights" not in str(exc):
            raise
        raise Mismatch(
            shown,
            expected,
            crash(exc),
            "normalise the weights in log space: log w = log w_old + log-likelihood, minus its "
            "largest value before np.exp (exp of a log-likelihood of -1000 is 0, and 0 / 0 nan)",
        ) from None
    returned_none(got, shown, expected)
    if not isinstance(got, MCLState):
        raise Mismatch(
            shown,
            expected,
            got,
            "return an MCLState(particles, weights, odom, force_update, updates_since_resample, "
            "w_slow, w_fast)",
        )
    return got, shown


def _moved(case: dict[str, Any]) -> FloatArray:
    return stored_floats(case["moved"])


def _step_case(name: str, ranges: FloatArray = STEP_RANGES) -> dict[str, Any]:
    return stored(
        "mcl_step",
        name,
        particles=STEP_PARTICLES,
        weights=STEP_WEIGHTS,
        odom_prev=ODOM_PREV,
        odom_now=ODOM_NOW,
        ranges=ranges,
    )


def _same_state(a: MCLState, b: MCLState) -> bool:
    return (
        np.array_equal(a.particles, b.particles)
        and np.array_equal(a.weights, b.weights)
        and np.array_equal(a.odom, b.odom)
        and a.force_update == b.force_update
        and a.updates_since_resample == b.updates_since_resample
        and (a.w_slow, a.w_fast) == (b.w_slow, b.w_fast)
    )


@public_check(
    "mcl_step",
    "no update (the state returned as it was) until the odometry moved update_min_d or turned "
    "update_min_a (wrapped); force_update always updates",
)
def check_step_waits(fn: Fn) -> None:
    """0.1 m ahead; a turn from 3.0 to -3.0 rad (0.28 rad); 0.3 m; a forced first update."""
    ahead = ODOM_PREV + 0.1 * np.array([math.cos(0.5), math.sin(0.5), 0.0])
    turned = np.array([ODOM_PREV[0], ODOM_PREV[1], -3.0])
    still = _state(STEP_PARTICLES, STEP_WEIGHTS)
    across = MCLState(STEP_PARTICLES, STEP_WEIGHTS, np.array([ODOM_PREV[0], ODOM_PREV[1], 3.0]))
    for state, now, why in (
        (still, ahead, "the robot moved 0.1 m < update_min_d = 0.2 m"),
        (across, turned, "it turned 0.283 rad (3.0 to -3.0, wrapped) < update_min_a = 0.524"),
    ):
        got, shown = _step(fn, state, WEIGHTS_PARAMS, odom_now=now)
        if not _same_state(got, state):
            hint = f"{why}: return the state unchanged (no motion, no weighting, no resampling)"
            if "wrapped" in why:
                hint += "; wrap the turn to [-pi, pi) before comparing it"
            raise Mismatch(shown, Text("the same state"), Text("another state"), hint)
    for state, now, why in (
        (still, ODOM_NOW, "the robot moved 0.3 m >= update_min_d"),
        (_state(force_update=True), ODOM_PREV, "state.force_update is True"),
    ):
        got, shown = _step(fn, state, WEIGHTS_PARAMS, odom_now=now)
        if not (np.array_equal(got.odom, now) and not got.force_update):
            raise Mismatch(
                shown,
                Text(f"an updated state: odom {np.round(now, 4).tolist()}, force_update False"),
                Text(f"odom {np.round(got.odom, 4).tolist()}, force_update {got.force_update}"),
                f"{why}: update, and remember odom_now as the pose of this update",
            )


@public_check(
    "mcl_step",
    "noiseless motion moves each particle by the odometry in its own frame; weights w * p(z | x), "
    "normalised; no resampling yet",
)
def check_step_weights(fn: Fn) -> None:
    """Alphas 0, resample_interval 10: the stored moved particles and new weights."""
    case = _step_case("weights")
    got, shown = _step(fn, _state(), WEIGHTS_PARAMS)
    moved, want = _moved(case), stored_floats(case["expected"])
    if got.n_particles != moved.shape[0] or not np.allclose(got.particles, moved, atol=1e-9):
        same = got.n_particles == moved.shape[0]
        hint = (
            "your particles did not move: move them with sample_motion_odometry(state.particles, "
            "state.odom, odom_now, params.alphas, rng)"
            if same and np.allclose(got.particles, STEP_PARTICLES)
            else "move every particle with sample_motion_odometry from state.odom to odom_now, "
            "and do not resample before the interval allows it"
        )
        raise Mismatch(shown, moved, got.particles, hint)
    if not np.allclose(got.weights, want, rtol=1e-7, atol=1e-12):
        hint = "new weights = normalise(log(state.weights) + scan_log_likelihood(moved, ...))"
        for name, text in (
            ("old_weights_forgotten", "multiply the old weights by the likelihood: log w += ll"),
            ("weighted_before_moving", "weight the moved particles: predict first, then weigh"),
        ):
            if np.allclose(got.weights, stored_floats(case[name]), rtol=1e-7, atol=1e-12):
                hint = text
        raise Mismatch(shown, want, got.weights, hint)
    if got.updates_since_resample != 1 or not np.array_equal(got.odom, ODOM_NOW):
        raise Mismatch(
            shown,
            Text("odom = odom_now, updates_since_resample 1, force_update False"),
            Text(f"odom {got.odom.tolist()}, updates_since_resample {got.updates_since_resample}"),
            "after an update without resampling: odom_now becomes the state's odom, and the "
            "counter of updates since the last resampling goes up by one",
        )


@public_check(
    "mcl_step",
    "60 beams whose log-likelihoods are all below -745 (exp of them is 0): weights normalised in "
    "log space",
)
def check_step_log_space(fn: Fn) -> None:
    """sigma_hit 0.05, z_rand 0: the stored weights, finite."""
    case = _step_case("log_space", STEP_RANGES60)
    got, shown = _step(fn, _state(), LOG_PARAMS, ranges=STEP_RANGES60)
    want = stored_floats(case["expected"])
    if not np.allclose(got.weights, want, rtol=1e-7, atol=1e-12):
        raise Mismatch(
            shown,
            want,
            got.weights,
            "normalise in log space: subtract the largest log-weight before np.exp",
        )


def _resampled(got: MCLState, moved: FloatArray) -> bool:
    """Whether ``got`` is a resampled set: equal weights, every particle a moved one."""
    n = got.n_particles
    from_moved = all(np.any(np.all(np.abs(moved - row) <= 1e-9, axis=1)) for row in got.particles)
    return bool(from_moved and np.allclose(got.weights, 1.0 / n, rtol=0, atol=1e-12))


@public_check(
    "mcl_step",
    "resampled only when due: updates_since_resample + 1 >= resample_interval and the ESS below "
    "resample_threshold * N; then weights 1 / N and the counter 0",
)
def check_step_resampling(fn: Fn) -> None:
    """Four cases of the interval, the counter and the threshold."""
    moved = _moved(_step_case("weights"))
    for interval, counter, threshold, due in (
        (2, 0, 1.0, False),  # the interval forbids it
        (2, 1, 1.0, True),
        (1, 0, 0.05, False),  # the ESS (at least 1) is above 0.05 * 6
        (1, 0, 1.0, True),
    ):
        params = replace(WEIGHTS_PARAMS, resample_interval=interval, resample_threshold=threshold)
        state = _state(updates_since_resample=counter)
        got, shown = _step(fn, state, params)
        done = _resampled(got, moved) and got.updates_since_resample == 0
        kept = np.allclose(got.particles, moved, atol=1e-9)
        kept = kept and got.updates_since_resample == counter + 1
        if due and not done:
            hint = (
                "resample when updates_since_resample + 1 >= params.resample_interval and the "
                "effective sample size 1 / sum(w^2) < params.resample_threshold * N: "
                "low_variance_resample, weights 1 / N, counter 0"
            )
            raise Mismatch(shown, Text("a resampled set"), Text("no resampling"), hint)
        if not due and not kept:
            hint = (
                "not yet: resample only when updates_since_resample + 1 >= resample_interval"
                if interval > counter + 1
                else "the effective sample size is above resample_threshold * N: do not resample"
            )
            raise Mismatch(shown, Text("the moved particles, counter + 1"), Text("another"), hint)


@public_check(
    "mcl_step",
    "augmented MCL: w_slow and w_fast follow the per-beam likelihood; random free poses replace "
    "resampled particles with probability p_random, only with params.augmented",
)
def check_step_augmented(fn: Fn) -> None:
    """State averages 5: p_random about 0.5; 40 seeds, a binomial test of the injections."""
    from scipy import stats  # here, not at the top: scipy.stats costs 0.5 s to import

    case = _step_case("augmented")
    moved, averages = _moved(case), stored_floats(case["averages"])
    state = _state(w_slow=AVERAGES[0], w_fast=AVERAGES[1])
    injected = trials = 0
    for seed in range(40):
        got, shown = _step(fn, state, AUGMENTED_PARAMS, seed=seed)
        _expect_averages(got, averages, case, shown)
        fresh = [not np.any(np.all(np.abs(moved - row) <= 1e-9, axis=1)) for row in got.particles]
        free = _free_poses(got.particles[np.array(fresh, dtype=bool)])
        if not free:
            raise Mismatch(
                shown, Text("random particles in free cells"), got.particles, _INJECT_HINT
            )
        injected, trials = injected + sum(fresh), trials + got.n_particles
    p_random = float(averages[2])
    pvalue = stats.binomtest(injected, trials, p_random).pvalue
    if pvalue < P_MIN:
        raise Mismatch(
            Text(f"the augmented case, 40 seeds ({trials} resampled particles)"),
            Text(f"about {p_random * trials:.0f} random particles (p_random = {p_random:.4f})"),
            Text(f"{injected} (binomial p = {pvalue:.2g})"),
            _INJECT_HINT,
        )
    for params, why in (
        (replace(AUGMENTED_PARAMS, augmented=False), "params.augmented is False"),
        (replace(AUGMENTED_PARAMS, resample_interval=3), "the step does not resample"),
    ):
        got, shown = _step(fn, state, params)
        _expect_averages(got, averages, case, shown)
        if not all(np.any(np.all(np.abs(moved - row) <= 1e-9, axis=1)) for row in got.particles):
            raise Mismatch(
                shown,
                Text("only moved particles"),
                Text("random ones too"),
                f"{why}: no random particles (they are put in only when augmented MCL resamples)",
            )


_INJECT_HINT = (
    "after resampling, replace each particle with probability p_random (rng.random(N) < "
    "p_random) by a pose from sample_free_poses(m, mcl_map.free, mcl_map.grid, rng)"
)


def _free_poses(p: FloatArray) -> bool:
    ix = np.floor((p[:, 0] - ROOM_GRID.origin_x) / ROOM_GRID.resolution).astype(np.int64)
    iy = np.floor((p[:, 1] - ROOM_GRID.origin_y) / ROOM_GRID.resolution).astype(np.int64)
    inside = (ix >= 0) & (ix < ROOM_GRID.width) & (iy >= 0) & (iy < ROOM_GRID.height)
    return bool(np.all(inside) and np.all(~room()[iy[inside], ix[inside]]))


def _expect_averages(
    got: MCLState, averages: FloatArray, case: dict[str, Any], shown: Text
) -> None:
    if np.allclose([got.w_slow, got.w_fast], averages[:2], rtol=1e-9, atol=1e-12):
        return
    hint = (
        "w_avg = sum_i w_i exp(ll_i / (likelihood_power * M)), the old weights times each "
        "particle's per-beam likelihood (M: the scan's usable beams), then augmented_mcl_update"
    )
    for name, text in (
        (
            "whole_scan",
            "average the per-beam likelihood exp(ll / (power M)), not exp(ll): the "
            "scan's likelihood grows with its number of beams",
        ),
        ("new_weights", "weigh the average with the weights from before this update"),
    ):
        if np.allclose([got.w_slow, got.w_fast], stored_floats(case[name]), rtol=1e-9):
            hint = text
    raise Mismatch(shown, averages[:2], np.array([got.w_slow, got.w_fast]), hint)


@public_check(
    "mcl_step",
    "KLD-sampling (params.kld): one bin needs min_particles; six bins the bound for k = 6",
)
def check_step_kld(fn: Fn) -> None:
    """Six particles in one bin, then in six bins; min 20, max 400 particles."""
    case = _step_case("kld")
    for particles, want, what in (
        (TIGHT, KLD_PARAMS.min_particles, "all in one bin"),
        (STEP_PARTICLES, int(case["n_six_bins"]), "in six bins"),
    ):
        got, shown = _step(fn, _state(particles=particles), KLD_PARAMS)
        if got.n_particles != want:
            raise Mismatch(
                shown,
                Text(f"{want} particles ({what})"),
                Text(f"{got.n_particles}"),
                "with params.kld, draw particles from the weights until the set holds "
                "kld_sample_size(kld_bin_count(set), ...) of them: the shortest prefix of the "
                "max_particles candidates that is long enough",
            )


@public_check("mcl_step", "draws from rng (same seed, same state); the arguments are unchanged")
def check_step_rng_and_inputs(fn: Fn) -> None:
    """AMCL's noise (alphas 0.2), resampling due; seeds 7, 7 and 8."""
    params = MCLParams(resample_interval=1)
    state = _state()
    shown = _shown(state, ODOM_NOW, 8, params)

    def call(rng: np.random.Generator) -> Any:
        new = quiet(
            fn,
            state,
            ODOM_NOW.copy(),
            STEP_RANGES.copy(),
            GEOMETRY,
            NO_LASER.copy(),
            mcl_map(),
            params,
            rng,
        )
        return (new.particles, new.weights) if isinstance(new, MCLState) else new

    expect_uses_rng(call, shown)
    odom, ranges, laser = ODOM_NOW.copy(), STEP_RANGES.copy(), NO_LASER.copy()
    quiet(fn, state, odom, ranges, GEOMETRY, laser, mcl_map(), params, np.random.default_rng(1))
    for name, before, after in (
        ("odom_now", ODOM_NOW, odom),
        ("ranges", STEP_RANGES, ranges),
        ("laser_pose", NO_LASER, laser),
        ("state.particles", STEP_PARTICLES, state.particles),
    ):
        expect_unchanged(before, after, shown, name)


STEP_RAISES = (
    "ValueError naming the argument: a state, geometry, map or params of the wrong type, a "
    "malformed or non-finite odometry or laser pose, ranges of another length than the "
    "geometry's"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "mcl_step",
    "bad input raises ValueError naming the argument: state as a dict, odom_now (2,) or with nan, "
    "7 readings for 8 beams, laser_pose (4,), mcl_map=None, params=None",
)
def check_step_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    good: dict[str, Any] = {
        "state": _state(),
        "odom_now": ODOM_NOW,
        "ranges": STEP_RANGES,
        "geometry": GEOMETRY,
        "laser_pose": NO_LASER,
        "mcl_map": mcl_map(),
        "params": WEIGHTS_PARAMS,
        "rng": np.random.default_rng(0),
    }
    calls = [
        refusal("state", good, state={"particles": STEP_PARTICLES}),
        refusal("odom_now", good, odom_now=ODOM_NOW[:2].copy()),
        refusal("odom_now", good, odom_now=np.array([2.1, math.nan, 0.6])),
        refusal("ranges", good, ranges=STEP_RANGES[:7].copy()),
        refusal("laser_pose", good, laser_pose=np.zeros(4)),
        refusal("mcl_map", good, mcl_map=None),
        refusal("params", good, params=None),
    ]
    expect_refusals(fn, calls, STEP_RAISES)
