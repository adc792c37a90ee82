"""The derived fixtures of the public checks: current, small, right, and readable by the checks.

``labkit/data/fixtures/*.derived.json`` are written by ``autograder/fixture_builders`` (they
hold the expected values the checks must not compute). Here: a fresh build equals the committed
files byte for byte (so the two cannot drift), the stored values agree with the reference
solutions and with exact arithmetic (independent oracles), every stored mistake has a hint, the
encoding round-trips, and a stale file is a clear kit error, never blamed on the student.
"""

from __future__ import annotations

import ast
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import labkit.checks.occupancy_mapping.cases as om
import solutions.motion_models as ref03
import solutions.occupancy_mapping as ref02
import solutions.particle_filter as ref04
from autograder.fixture_builders import BUILDERS, build_all, derived_path, stale, write_all
from autograder.fixture_builders.encoding import changes_json, floats_json, grid_json
from labkit.checks import run_checks
from labkit.checks.core import KitError
from labkit.checks.fixtures import (
    FIXTURES_DIR,
    FixtureError,
    derived_case,
    load_fixture,
    stored_changes,
    stored_floats,
    stored_grid,
)
from labkit.checks.occupancy_mapping.build import BUILD_HINTS
from labkit.checks.occupancy_mapping.logodds import L2P_GRID, L2P_STABLE
from labkit.checks.occupancy_mapping.scans import MAP_HINTS
from labkit.checks.particle_filter import estimate, likelihood, step, weights
from labkit.filtering import FilterParams

REPO = Path(__file__).resolve().parents[2]


def derived(name: str) -> dict:
    return load_fixture(derived_path(name))


# ------------------------------------------------------------------------------ no drift
def test_the_committed_derived_fixtures_are_a_fresh_build() -> None:
    assert stale() == [], "run `python -m autograder.fixture_builders` and commit the result"


def test_write_all_writes_what_build_all_gives(tmp_path: Path) -> None:
    written = write_all(tmp_path)
    texts = build_all()
    assert sorted(p.name for p in written) == sorted(f"{n}.derived.json" for n in BUILDERS)
    for name, text in texts.items():
        assert derived_path(name, tmp_path).read_text(encoding="utf-8") == text
    assert stale(tmp_path) == []
    derived_path("particle_filter", tmp_path).write_text("{}\n", encoding="utf-8")
    assert stale(tmp_path) == ["particle_filter"]


def test_derived_fixtures_are_small() -> None:
    sizes = {name: derived_path(name).stat().st_size for name in BUILDERS}
    assert all(size < 32_000 for size in sizes.values()), sizes
    assert sum(sizes.values()) < 64_000, sizes


def test_the_builders_are_not_part_of_labkit() -> None:
    assert not (REPO / "labkit" / "fixture_builders").exists()
    for path in sorted((REPO / "labkit" / "checks").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        # the formulas that compute answers live in the builders only
        assert not names & {"add_beams", "log_gauss", "softmax", "noiseless_move", "log_map"}


# ---------------------------------------------------------------------------- the format
def test_floats_round_trip_with_nan_and_infinities() -> None:
    values = np.array([[0.1, -0.0, np.inf], [-np.inf, np.nan, 1e300]])
    encoded = floats_json(values)
    assert encoded[0][2] == "inf" and encoded[1][:2] == ["-inf", "nan"]
    back = stored_floats(encoded)
    assert back.shape == values.shape
    assert np.array_equal(back, values, equal_nan=True)


def test_maps_round_trip_whole_and_as_changes() -> None:
    rng = np.random.default_rng(3)
    base = np.where(rng.random((4, 5)) < 0.5, 0.25, rng.normal(size=(4, 5)))
    assert np.array_equal(stored_grid(grid_json(base, 0.25), base.shape), base)
    other = base.copy()
    other[3, 1] = -7.5
    other[0, 4] = base[0, 4] + 1e-12
    changes = changes_json(other, base)
    assert changes == {"changed": [[4, 0, float(other[0, 4])], [1, 3, -7.5]]}
    assert np.array_equal(stored_changes(changes, base), other)
    assert np.array_equal(base[3, 1], stored_changes({"changed": []}, base)[3, 1])


# ------------------------------------------------------------------- stale files, clear errors
def test_a_stale_case_is_a_kit_error_naming_the_rebuild() -> None:
    lw = weights.NORMALIZE_CASES["small"]
    assert derived_case("particle_filter", "normalize_log_weights", "small", log_weights=lw)
    with pytest.raises(FixtureError, match=r"stale.*python -m autograder\.fixture_builders"):
        derived_case("particle_filter", "normalize_log_weights", "small", log_weights=lw + 1)
    with pytest.raises(FixtureError, match="no normalize_log_weights case 'nope'"):
        derived_case("particle_filter", "normalize_log_weights", "nope")
    assert issubclass(FixtureError, KitError)


def test_a_stale_file_is_not_blamed_on_the_student(monkeypatch: pytest.MonkeyPatch) -> None:
    changed = dict(weights.NORMALIZE_CASES, small=np.log([1.0, 2.0, 3.0, 5.0]))
    monkeypatch.setattr(weights, "NORMALIZE_CASES", changed)
    with pytest.raises(KitError, match="stale"):
        run_checks(ref04.normalize_log_weights)


# --------------------------------------------------------- notebook 01: exact arithmetic
def test_random_segments_end_cells_are_exact() -> None:
    case = derived("grids_and_bresenham")["grid_traversal"]["random"]
    o = [Fraction(repr(v)) for v in case["origin"]]
    r = Fraction(repr(case["resolution"]))
    segments = stored_floats(case["segments"])
    assert segments.shape == (100, 2, 2) and np.all(np.abs(segments) <= 4.0)
    for ends, cells in zip(segments, case["end_cells"], strict=True):
        exact = [[math.floor((Fraction(p[a]) - o[a]) / r) for a in (0, 1)] for p in ends]
        assert exact == cells


# ------------------------------------------------------------- notebook 02: the references
@pytest.mark.parametrize("name", sorted(om.fixture()["integrate_scan"]))
def test_scan_maps_are_the_references_and_their_mistakes_have_hints(name: str) -> None:
    case = om.map_case(name)
    np.testing.assert_allclose(om.expected_map(case), ref02.integrate_scan(*case.args()))
    stored = derived("occupancy_mapping")["integrate_scan"][name]
    for which in ("likely_mistakes", "variants"):
        assert set(stored[which]) <= set(MAP_HINTS), which
        for alt in om.mistake_maps(case, which).values():
            assert alt.shape == case.grid.shape and np.all(np.isfinite(alt))
    assert set(stored["likely_mistakes"]) == set(case.mistakes)


@pytest.mark.parametrize("name", sorted(om.fixture()["build_map"]))
def test_log_maps_are_the_references_and_their_mistakes_have_hints(name: str) -> None:
    case = om.log_case(name)
    for stride in om.beam_strides(name):
        got = ref02.build_map(case.log(), case.grid, case.params, beam_stride=stride)
        np.testing.assert_allclose(case.expected(stride), got)
        assert set(case.variants(stride)) <= set(BUILD_HINTS)


def test_logodds_to_prob_values_are_the_references() -> None:
    stored = derived("occupancy_mapping")["logodds_to_prob"]
    for name, lo in (("stable", L2P_STABLE), ("grid", L2P_GRID)):
        want = stored_floats(stored[name]["expected"])
        np.testing.assert_allclose(want, ref02.logodds_to_prob(lo), rtol=1e-15, atol=1e-300)
    stable = stored_floats(stored["stable"]["expected"])
    assert np.all((stable >= 0) & (stable <= 1)) and stable.tolist()[3:7] == [1.0] * 4


# ------------------------------------------------------------- notebook 04: the references
def test_ips_values_are_the_references_up_to_a_constant() -> None:
    stored = derived("particle_filter")["ips_likelihood"]
    assert set(stored) == {"perfect_particle", "gaussian", "other_sigmas", "wrapped"}
    for name, case in stored.items():
        off = stored_floats(case["offsets"])
        sxy, syaw = case["sigma_xy"], case["sigma_yaw"]
        ips = likelihood.WRAP_IPS if name == "wrapped" else likelihood.IPS_POSE
        ref = ref04.ips_likelihood(ips + off, ips, sxy, syaw)
        for values in [case["clues"]["right"]] + ([case["want"]] if "want" in case else []):
            d = stored_floats(values) - ref
            assert np.ptp(d) < 1e-9, name
        assert list(case["clues"]["candidates"]) == list(likelihood.MISTAKE_HINTS)
        assert case["clues"]["perfect"] == [bool(np.all(row == 0)) for row in off]


def test_weights_ess_and_poses_are_the_references() -> None:
    stored = derived("particle_filter")
    for name, lw in weights.NORMALIZE_CASES.items():
        got = stored_floats(stored["normalize_log_weights"][name]["weights"])
        np.testing.assert_allclose(got, ref04.normalize_log_weights(lw), rtol=1e-12, atol=1e-300)
    for name, w in weights.ESS_CASES.items():
        case = stored["effective_sample_size"][name]
        assert case["ratio"] == pytest.approx(ref04.effective_sample_size(w), rel=1e-12)
        assert case["normalised"] == pytest.approx(case["ratio"], rel=1e-12)
        assert case["reciprocal"] == pytest.approx(1.0 / float(np.sum(w * w)), rel=1e-12)
    for name, (p, w) in estimate.POSE_CASES.items():
        got = stored_floats(stored["estimate_pose"][name]["pose"])
        np.testing.assert_allclose(got, ref04.estimate_pose(p, w), rtol=0, atol=1e-12)


def test_the_filter_step_values_are_the_references() -> None:
    case = derived("particle_filter")["particle_filter_step"]["noiseless"]
    rng = np.random.default_rng(0)
    moved = ref03.sample_motion_odometry(
        step.STEP_PARTICLES, step.ODOM_PREV, step.ODOM_NOW, step.NOISELESS, rng
    )
    np.testing.assert_allclose(stored_floats(case["moved"]), moved, rtol=0, atol=1e-12)
    sxy, syaw = step.WEIGHTS_SIGMAS
    params = FilterParams(alphas=step.NOISELESS, sigma_xy=sxy, sigma_yaw=syaw)
    ips = stored_floats(case["no_resampling"]["ips_pose"])
    np.testing.assert_allclose(ips, moved[0] + step.WEIGHTS_OFFSET, rtol=0, atol=1e-12)
    p, w = ref04.particle_filter_step(
        step.STEP_PARTICLES, step.STEP_WEIGHTS, step.ODOM_PREV, step.ODOM_NOW, ips, params, rng
    )
    np.testing.assert_allclose(p, moved, rtol=0, atol=1e-12)  # not resampled
    np.testing.assert_allclose(stored_floats(case["no_resampling"]["expected"]), w, rtol=1e-12)


def test_every_derived_file_is_in_the_fixtures_folder() -> None:
    names = sorted(p.name for p in FIXTURES_DIR.glob("*.derived.json"))
    assert names == sorted(f"{n}.derived.json" for n in BUILDERS)
