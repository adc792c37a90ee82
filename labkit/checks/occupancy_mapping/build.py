"""Public checks of ``build_map`` (notebook 02): a whole log, scan by scan, from the prior.

The expected maps, and the maps of typical mistakes that the hints name, are stored per case
and beam stride (:meth:`~labkit.checks.occupancy_mapping.cases.LogCase.expected`,
:meth:`~labkit.checks.occupancy_mapping.cases.LogCase.variants`). A map with wrong values is
reported by the cells that differ (:func:`~labkit.checks.helpers.cell_differences`).
"""

from __future__ import annotations

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import FloatArray, Fn, Text, cell_differences, crash, returned_none
from labkit.checks.occupancy_mapping.cases import ATOL, LogCase, beam_strides, log_case
from labkit.checks.recurring import expect_some_value_error, expect_value_error
from labkit.world.log import RunLog

BUILD_RULE = (
    "start every cell at params.l_prior, then integrate_scan every scan in time order at "
    "log.scan_pose[k], with the beams 0, beam_stride, 2 * beam_stride, ..."
)
BUILD_HINTS = {
    "prior_ignored": "every cell starts at params.l_prior (the prior's log-odds), not at 0",
    "clamp_end": (
        "clamp after every scan (integrate_scan does), not once at the end: without it a cell "
        "hit many times can practically never be freed again (the seed's +-50)"
    ),
    "no_clamp": "clamp after every scan, to [params.l_min, params.l_max] (integrate_scan does)",
    "odom_pose": (
        "build the map at log.scan_pose (the true pose at each scan), not log.scan_odom_pose"
    ),
    "first_pose_only": "each scan is integrated at its own pose, log.scan_pose[k]",
    "last_scan_only": "evidence adds up over the scans: keep one map and update it scan by scan",
    "first_scan_only": "integrate every scan of the log, not only the first",
    "stride_ignored": "use only the beams 0, beam_stride, 2 * beam_stride, ... (ranges[::stride])",
    "stride_offset": (
        "the kept beams start at beam 0: ranges[::beam_stride], not ranges[beam_stride - 1::...]"
    ),
    "geometry_not_adjusted": (
        "with a stride, the kept beams are beam_stride * angle_increment apart: pass integrate_"
        "scan a ScanGeometry with angle_increment * beam_stride and n_beams = len(kept ranges)"
    ),
}


def _build(fn: Fn, case: LogCase, stride: int | None = None) -> FloatArray:
    log = case.log()
    expected = case.expected(stride or 1)
    try:
        if stride is None:
            got = fn(log, case.grid, case.params)
        else:
            got = fn(log, case.grid, case.params, beam_stride=stride)
    except ValueError as exc:
        if stride and stride > 1:
            raise Mismatch(
                case.shown(stride),
                Text(f"a log-odds map of shape {expected.shape}"),
                crash(exc),
                BUILD_HINTS["geometry_not_adjusted"],
            ) from None
        raise
    shown = case.shown(stride)
    returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray) or got.shape != expected.shape:
        raise Mismatch(
            shown,
            expected,
            got,
            f"return the log-odds map, a numpy array of shape {expected.shape} (height, width)",
        )
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        want, found = cell_differences(expected, got, ATOL)
        raise Mismatch(shown, want, found, _build_hint(case, got, stride or 1))
    return got


def _build_hint(case: LogCase, got: FloatArray, stride: int) -> str:
    for name, alt in case.variants(stride).items():
        if np.allclose(got, alt, atol=ATOL):
            return BUILD_HINTS[name]
    return BUILD_RULE


@public_check(
    "build_map", "a one-scan log gives integrate_scan's map from the prior (float64 (h, w))"
)
def check_build_one_scan(fn: Fn) -> None:
    """The default beam_stride is 1."""
    got = _build(fn, log_case("one_scan"))
    if got.dtype != np.float64:
        raise Mismatch(
            log_case("one_scan").shown(), Text("float64"), got.dtype, "return float64 log-odds"
        )


@public_check("build_map", "every cell starts at params.l_prior (here p_prior 0.3, not 0.5)")
def check_build_prior(fn: Fn) -> None:
    """Untouched cells keep the prior's log-odds."""
    _build(fn, log_case("prior"))


@public_check(
    "build_map",
    "five scans from two poses: evidence adds up in time order, at log.scan_pose, clamped "
    "after every scan",
)
def check_build_sequence(fn: Fn) -> None:
    """A cell hit three times against the clamp, then passed through twice."""
    _build(fn, log_case("sequence"))


STRIDES = beam_strides("stride")
"""The strides of the stride case, 1, 2, 3 and 5 over its 4 beams (as its check's title says)."""


@public_check(
    "build_map",
    "beam_stride 1, 2, 3 and 5 on 4 beams: stride s keeps beams 0, s, 2s, ... (2: beams 0 and 2; "
    "3: 0 and 3; 5: 0 alone), each in its own direction",
)
def check_build_stride(fn: Fn) -> None:
    """The strided geometry: kept beams keep their directions."""
    case = log_case("stride")
    for stride in STRIDES:
        _build(fn, case, stride)


@public_check(
    "build_map",
    "bad input raises ValueError: beam_stride 0, -1 or 1.5, a log without scans",
)
def check_build_bad_input(fn: Fn) -> None:
    """The errors of the docstring."""
    case = log_case("one_scan")
    for stride in (0, -1, 1.5):
        shown = case.shown(stride)  # type: ignore[arg-type]
        expect_value_error(
            lambda s=stride: fn(case.log(), case.grid, case.params, beam_stride=s),
            (),
            shown,
            "beam_stride",
        )
    empty = RunLog(name="no-scans", source="labkit.checks")
    expect_some_value_error(
        fn,
        (empty, case.grid, case.params),
        Text("a RunLog without scans (log.n_scans == 0, log.scan_geometry None)"),
        "a log without scans cannot make a map: check log.n_scans and raise ValueError",
    )
