"""Tests for labkit.world.carmen: synthetic CARMEN files with known values and the Intel log."""

from __future__ import annotations

import gzip
import math
from itertools import accumulate, pairwise
from pathlib import Path

import numpy as np
import pytest

from labkit.data import INTEL_LOG
from labkit.world.carmen import CarmenFormatError, CarmenWarning, read_carmen
from labkit.world.log import load_log, save_log

INTEL = INTEL_LOG

# The synthetic logs here have 1 to 4 beams and no PARAM lines, so the reader warns that it
# assumed a 180-degree field of view; tests/world/test_carmen_variants.py tests that warning.
pytestmark = pytest.mark.filterwarnings(
    "ignore:.*no PARAM line gives the field of view:labkit.world.carmen.CarmenWarning"
)


def flaser(ranges, pose, odom, t, host="host"):
    vals = " ".join(str(r) for r in ranges)
    p = " ".join(str(v) for v in (*pose, *odom))
    return f"FLASER {len(ranges)} {vals} {p} {t} {host} {t}"


def odom(pose, tv, rv, t, accel=0.0, host="host"):
    return f"ODOM {pose[0]} {pose[1]} {pose[2]} {tv} {rv} {accel} {t} {host} {t}"


def write(tmp_path: Path, lines: list[str], name="run.log", compress=False) -> Path:
    p = tmp_path / name
    data = ("\n".join(lines) + "\n").encode()
    p.write_bytes(gzip.compress(data) if compress else data)
    return p


SYNTH = [
    "# message formats defined: PARAM SYNC ODOM FLASER RLASER TRUEPOS",
    "PARAM robot_frontlaser_offset 0.25 nohost 0",
    odom((0.0, 0.0, 0.0), 0.0, 0.0, 10.0),
    odom((0.1, 0.0, 0.05), 0.5, 0.25, 10.2, accel=0.3),
    "SYNC foo 10.25 host 10.25",
    flaser([1.5, 81.83, 2.25, 0.5], (1.0, 2.0, 0.5), (0.11, 0.01, 0.06), 10.3),
    "",
    "NEFF 15",
    "RLASER 2 1.0 1.0 0 0 0 0 0 0 10.35 host 10.35",
    "TRUEPOS 1 2 0.5 0.1 0 0.05 10.36 host 10.36",
    odom((0.2, 0.01, 0.1), 0.5, 0.25, 10.4),
    flaser([3.0, 4.0, 5.0, 6.0], (1.5, 2.5, 3.5), (0.3, 0.02, -3.3), 10.5),
    "   # indented comment",
]


# ---------------------------------------------------------------- synthetic files


def test_synthetic_parse(tmp_path):
    log = read_carmen(write(tmp_path, SYNTH))
    assert log.n_scans == 2
    assert log.scan_t.tolist() == [10.3, 10.5]
    # 81.83 is the SICK LMS "no return" code: +inf (REP 117)
    assert log.scan_ranges.tolist() == [[1.5, math.inf, 2.25, 0.5], [3.0, 4.0, 5.0, 6.0]]
    assert log.scan_pose[0].tolist() == [1.0, 2.0, 0.5]
    assert log.scan_odom_pose[0].tolist() == [0.11, 0.01, 0.06]
    # 3.5 rad and -3.3 rad wrap to [-pi, pi)
    assert log.scan_pose[1, :2].tolist() == [1.5, 2.5]
    assert log.scan_pose[1, 2] == pytest.approx(3.5 - 2 * math.pi, abs=1e-15)
    assert log.scan_odom_pose[1, 2] == pytest.approx(-3.3 + 2 * math.pi, abs=1e-15)
    # ground truth = scan poses at scan times
    assert np.array_equal(log.true_t, log.scan_t)
    assert np.array_equal(log.true_pose, log.scan_pose)
    # odometry
    assert log.odom_t.tolist() == [10.0, 10.2, 10.4]
    assert log.odom_pose.tolist() == [[0.0, 0.0, 0.0], [0.1, 0.0, 0.05], [0.2, 0.01, 0.1]]
    assert log.odom_twist.tolist() == [[0.0, 0.0], [0.5, 0.25], [0.5, 0.25]]
    # no commands, no IPS
    assert log.cmd.shape == (0, 2) and log.ips_pose.shape == (0, 3)
    assert log.name == "run" and log.source == "carmen:run.log"
    assert log.metadata["carmen_params"] == {"robot_frontlaser_offset": "0.25"}
    assert log.metadata["skipped_messages"] == {
        "#": 2,
        "NEFF": 1,
        "PARAM": 1,
        "RLASER": 1,
        "SYNC": 1,
        "TRUEPOS": 1,
    }


def test_synthetic_geometry_and_validity(tmp_path):
    log = read_carmen(write(tmp_path, SYNTH))
    g = log.scan_geometry
    assert g is not None
    assert g.n_beams == 4
    assert g.angle_min == pytest.approx(-math.pi / 2)
    assert g.angle_increment == pytest.approx(math.radians(45))
    assert g.range_min == 0.0 and g.range_max == 80.0
    # 81.83 ("no return") became +inf: invalid
    assert g.valid(log.scan_ranges[0]).tolist() == [True, False, True, True]
    # a range_max above the code does not make the code a hit: it stays a no return
    log2 = read_carmen(write(tmp_path, SYNTH), range_min=0.6, range_max=90.0, name="x")
    assert log2.name == "x" and log2.scan_geometry.range_max == 90.0
    assert log2.scan_geometry.valid(log2.scan_ranges[0]).tolist() == [True, False, True, False]
    assert log2.scan_ranges[0, 1] == math.inf


def test_180_beams_are_one_degree_apart_from_minus_90(tmp_path):
    p = write(tmp_path, [flaser([1.0] * 180, (0, 0, 0), (0, 0, 0), 1.0)])
    g = read_carmen(p).scan_geometry
    deg = np.degrees(g.angles())
    np.testing.assert_allclose(deg, np.arange(-90, 90), atol=1e-9)


@pytest.mark.parametrize(("name", "compress"), [("a.log", True), ("b.log.gz", False), ("c", True)])
def test_gzip_detected_by_magic_not_suffix(tmp_path, name, compress):
    log = read_carmen(write(tmp_path, SYNTH, name=name, compress=compress))
    assert log.scan_ranges[1].tolist() == [3.0, 4.0, 5.0, 6.0]


def test_default_name_strips_log_and_gz(tmp_path):
    log = read_carmen(write(tmp_path, SYNTH, name="intel.log.gz", compress=True))
    assert log.name == "intel"
    assert log.source == "carmen:intel.log.gz"


def test_out_of_order_streams_sorted_stably(tmp_path):
    lines = [
        odom((1, 0, 0), 0, 0, 2.0),
        odom((2, 0, 0), 0, 0, 1.0),
        odom((3, 0, 0), 0, 0, 2.0),
        odom((4, 0, 0), 0, 0, 1.5),
        flaser([1, 1], (5, 0, 0), (5, 0, 0), 3.0),
        flaser([2, 2], (6, 0, 0), (6, 0, 0), 2.5),
    ]
    log = read_carmen(write(tmp_path, lines), drop_pose_echoes=False, order="time")
    assert log.odom_t.tolist() == [1.0, 1.5, 2.0, 2.0]
    assert log.odom_pose[:, 0].tolist() == [2, 4, 1, 3]  # the two 2.0 keep file order
    assert log.scan_t.tolist() == [2.5, 3.0]
    assert log.scan_ranges.tolist() == [[2, 2], [1, 1]]
    assert log.true_pose[:, 0].tolist() == [6, 5]
    assert log.metadata["backward_timestamps"] == {"scan": 1, "odom": 2}


def test_sort_is_stable_for_many_equal_timestamps(tmp_path):
    times = [(i * 7) % 5 for i in range(300)]
    lines = [odom((i, 0, 0), 0, 0, t) for i, t in enumerate(times)]
    lines.append(flaser([1.0], (0, 0, 0), (0, 0, 0), 9.0))
    # 5 distinct timestamps for 300 ODOM lines carry no information: the reader says so
    with pytest.warns(CarmenWarning, match=r"run\.log: the odometry \(ODOM\) timestamps"):
        log = read_carmen(write(tmp_path, lines), order="time")
    want = sorted(range(300), key=lambda i: times[i])  # Python's sort is stable
    assert log.odom_pose[:, 0].tolist() == want


def test_order_file_keeps_file_order_with_running_max(tmp_path):
    lines = [
        odom((1, 0, 0), 0, 0, 2.0),
        odom((2, 0, 0), 0, 0, 1.0),
        odom((3, 0, 0), 0, 0, 3.0),
        flaser([1, 1], (5, 0, 0), (5, 0, 0), 3.0),
        flaser([2, 2], (6, 0, 0), (6, 0, 0), 2.5),
    ]
    log = read_carmen(write(tmp_path, lines), order="file")
    assert log.odom_t.tolist() == [2.0, 2.0, 3.0]
    assert log.odom_pose[:, 0].tolist() == [1, 2, 3]
    assert log.scan_t.tolist() == [3.0, 3.0]
    assert log.scan_ranges.tolist() == [[1, 1], [2, 2]]
    assert log.metadata["order"] == "file"
    with pytest.raises(ValueError, match="order"):
        read_carmen(write(tmp_path, lines), order="random")  # type: ignore[arg-type]


def test_pose_echo_after_scan_dropped(tmp_path):
    lines = [
        odom((0.0, 0.0, 0.0), 0, 0, 1.0),
        flaser([1, 1], (0.5, 0.25, 0.125), (0.5, 0.25, 0.125), 1.1),
        odom((0.5, 0.25, 0.125), 0, 0, 0),  # echo: same pose, garbage time
        odom((0.6, 0.25, 0.125), 0, 0, 1.2),
        flaser([1, 1], (0.7, 0.25, 0.125), (0.7, 0.25, 0.125), 1.3),
        odom((0.7, 0.25, 0.125), 0, 0, 1e-300),  # echo
        flaser([1, 1], (0.8, 0.0, 0.0), (0.8, 0.0, 0.0), 1.4),
        odom((0.8, 0.0, 0.0), 0, 0, 1.5),  # same pose but a later time: a real reading
        odom((0.9, 0.0, 0.0), 0, 0, 0.5),  # earlier time but not right after a scan: kept
    ]
    p = write(tmp_path, lines)
    log = read_carmen(p, order="time")
    assert log.odom_t.tolist() == [0.5, 1.0, 1.2, 1.5]
    assert log.odom_pose[:, 0].tolist() == [0.9, 0.0, 0.6, 0.8]
    assert log.metadata["odom_pose_echoes_dropped"] == 2
    raw = read_carmen(p, drop_pose_echoes=False, order="time")
    assert raw.odom_t.tolist() == [0.0, 1e-300, 0.5, 1.0, 1.2, 1.5]
    assert raw.metadata["odom_pose_echoes_dropped"] == 0


def test_in_range_angles_kept_bit_for_bit(tmp_path):
    thetas = [0.1, -3.14159, 3.14159, -math.pi, 1e-17]
    lines = [flaser([1.0], (0, 0, th), (0, 0, th), i) for i, th in enumerate(thetas)]
    log = read_carmen(write(tmp_path, lines))
    assert log.scan_pose[:, 2].tolist() == [float(repr(th)) for th in thetas]


def test_wrapped_angles_are_in_half_open_interval(tmp_path):
    thetas = [math.pi, 4.0, -4.0, 7.0, -10.0, float(np.nextafter(-math.pi, -4.0))]
    lines = [odom((0, 0, th), 0, 0, i) for i, th in enumerate(thetas)]
    lines.append(flaser([1.0], (0, 0, 0), (0, 0, 0), 99.0))
    th = read_carmen(write(tmp_path, lines)).odom_pose[:, 2]
    assert np.all((th >= -math.pi) & (th < math.pi))
    diffs = [math.remainder(a - b, 2 * math.pi) for a, b in zip(th, thetas, strict=True)]
    assert np.allclose(diffs, 0.0, atol=1e-14)


def test_round_trip_through_npz(tmp_path):
    log = read_carmen(write(tmp_path, SYNTH))
    back = load_log(save_log(log, tmp_path / "synth.npz"))
    for f in ("scan_t", "scan_ranges", "scan_pose", "scan_odom_pose", "odom_t", "odom_pose"):
        assert np.array_equal(getattr(log, f), getattr(back, f), equal_nan=True), f
    assert back.metadata == log.metadata and back.scan_geometry == log.scan_geometry


def test_nan_and_inf_ranges_kept_verbatim(tmp_path):
    p = write(tmp_path, [flaser(["nan", "inf", "-inf", "1e-3"], (0, 0, 0), (0, 0, 0), 1.0)])
    r = read_carmen(p).scan_ranges[0]
    assert np.isnan(r[0]) and r[1] == np.inf and r[2] == -np.inf and r[3] == 0.001


# ---------------------------------------------------------------- errors


def _error_for(tmp_path, lines, **kw) -> str:
    with pytest.raises(CarmenFormatError) as info:
        read_carmen(write(tmp_path, lines), **kw)
    return str(info.value)


def test_carmen_format_error_is_value_error():
    assert issubclass(CarmenFormatError, ValueError)


def test_flaser_range_count_disagrees_with_n(tmp_path):
    lines = list(SYNTH)
    good = flaser([1.0, 2.0, 3.0, 4.0], (0, 0, 0), (0, 0, 0), 11.0)
    # drop one range but keep n = 4
    lines.insert(6, good.replace(" 4.0 ", " ", 1))  # becomes line 7 (1-based)
    msg = _error_for(tmp_path, lines)
    assert "run.log:7:" in msg and "FLASER" in msg
    assert "expected 15 fields" in msg and "found 14" in msg


def test_odom_wrong_field_count_reports_line(tmp_path):
    lines = list(SYNTH)
    lines[3] = "ODOM 0.1 0.0 0.05 0.5 0.25 0.3 10.2 host"  # line 4, hostname but no logger time
    msg = _error_for(tmp_path, lines)
    assert "run.log:4:" in msg and "ODOM" in msg and "expected 10 fields" in msg
    assert "found 9" in msg


def test_non_numeric_value_reports_line_and_token(tmp_path):
    lines = list(SYNTH)
    lines[10] = odom((0.2, "zero", 0.1), 0.5, 0.25, 10.4)  # line 11
    msg = _error_for(tmp_path, lines)
    assert "run.log:11:" in msg and "ODOM" in msg and "'zero'" in msg


def test_non_numeric_range_reports_line(tmp_path):
    lines = list(SYNTH)
    lines[11] = flaser([3.0, "x4", 5.0, 6.0], (1.5, 2.5, 3.5), (0.3, 0.02, -3.3), 10.5)
    msg = _error_for(tmp_path, lines)
    assert "run.log:12:" in msg and "FLASER" in msg and "'x4'" in msg


@pytest.mark.parametrize("n", ["four", "4.0", "-1", "0"])
def test_bad_beam_count(tmp_path, n):
    lines = [flaser([1.0] * 4, (0, 0, 0), (0, 0, 0), 1.0).replace("FLASER 4", f"FLASER {n}")]
    msg = _error_for(tmp_path, lines)
    assert "run.log:1:" in msg and "FLASER" in msg and "beam count" in msg


def test_beam_count_changes_between_scans(tmp_path):
    lines = [
        flaser([1.0] * 4, (0, 0, 0), (0, 0, 0), 1.0),
        "# comment",
        flaser([1.0] * 5, (0, 0, 0), (0, 0, 0), 2.0),
    ]
    msg = _error_for(tmp_path, lines)
    assert "run.log:3:" in msg and "n = 4" in msg and "line 1" in msg and "n = 5" in msg


def test_nonfinite_timestamp_reports_line(tmp_path):
    lines = [odom((0, 0, 0), 0, 0, 1.0), odom((0, 0, 0), 0, 0, "nan")]
    lines.append(flaser([1.0], (0, 0, 0), (0, 0, 0), 2.0))
    msg = _error_for(tmp_path, lines)
    assert "run.log:2:" in msg and "ODOM" in msg and "finite" in msg


def test_nonfinite_pose_in_flaser_reports_line(tmp_path):
    lines = [odom((0, 0, 0), 0, 0, 1.0), flaser([1.0], (0, "inf", 0), (0, 0, 0), 2.0)]
    msg = _error_for(tmp_path, lines)
    assert "run.log:2:" in msg and "FLASER" in msg and "finite" in msg


@pytest.mark.parametrize("content", ["", "\n\n   \n"])
def test_empty_file(tmp_path, content):
    p = tmp_path / "empty.log"
    p.write_text(content)
    with pytest.raises(CarmenFormatError, match=r"empty\.log: empty file"):
        read_carmen(p)


def test_no_flaser_lines(tmp_path):
    lines = ["# only odometry", odom((0, 0, 0), 0, 0, 1.0), odom((0, 0, 0), 0, 0, 2.0)]
    msg = _error_for(tmp_path, lines)
    assert "run.log" in msg and "FLASER" in msg and "2 ODOM" in msg


def test_truncated_gzip(tmp_path):
    data = gzip.compress(("\n".join(SYNTH) + "\n").encode() * 50)
    p = tmp_path / "cut.log.gz"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(CarmenFormatError, match=r"cut\.log\.gz"):
        read_carmen(p)


# ---------------------------------------------------------------- the real Intel log


@pytest.fixture(scope="module")
def intel_lines() -> list[list[str]]:
    # the log ships with the kit (labkit/data/carmen): its absence is a failure, not a skip
    with gzip.open(INTEL, "rt") as f:
        return [line.split() for line in f if line.strip()]


@pytest.fixture(scope="module")
def intel_log(intel_lines):
    return read_carmen(INTEL)


def _wrap_oracle(theta: float) -> float:
    if -math.pi <= theta < math.pi:
        return theta
    return math.remainder(theta, 2 * math.pi)


def test_intel_counts(intel_log, intel_lines):
    assert intel_log.n_scans == 910
    assert intel_log.scan_ranges.shape == (910, 180)
    assert intel_log.scan_geometry.n_beams == 180
    assert intel_log.scan_geometry.angle_increment == pytest.approx(math.radians(1.0))
    assert sum(1 for t in intel_lines if t[0] == "FLASER") == 910
    assert intel_log.name == "intel-corrected"
    assert intel_log.source == "carmen:intel-corrected.log.gz"


def test_intel_odom_count_matches_line_count(intel_lines):
    n_odom = sum(1 for t in intel_lines if t[0] == "ODOM")
    raw = read_carmen(INTEL, drop_pose_echoes=False)
    assert len(raw.odom_t) == n_odom == 14541


def test_intel_pose_echoes(intel_log, intel_lines):
    # independent count: ODOM lines directly after a FLASER line repeating its x y theta text
    echoes = 0
    for prev, cur in pairwise(intel_lines):
        if prev[0] == "FLASER" and cur[0] == "ODOM" and cur[1:4] == prev[182:185]:
            echoes += 1
    n_odom = sum(1 for t in intel_lines if t[0] == "ODOM")
    assert echoes == 910
    assert len(intel_log.odom_t) == n_odom - echoes
    assert intel_log.metadata["odom_pose_echoes_dropped"] == echoes


def _check_flaser_line(log, tokens, i):
    n = int(tokens[1])
    assert n == 180 and len(tokens) == 191
    ranges = [math.inf if x == "81.83" else float(x) for x in tokens[2 : 2 + n]]
    x, y, th, ox, oy, oth, t = (float(v) for v in tokens[2 + n : 9 + n])
    assert log.scan_ranges[i].tolist() == ranges
    assert log.scan_t[i] == t
    assert log.scan_pose[i, 0] == x and log.scan_pose[i, 1] == y
    assert log.scan_odom_pose[i, 0] == ox and log.scan_odom_pose[i, 1] == oy
    assert log.scan_pose[i, 2] == pytest.approx(_wrap_oracle(th), abs=1e-15)
    assert log.scan_odom_pose[i, 2] == pytest.approx(_wrap_oracle(oth), abs=1e-15)


def test_intel_first_and_last_scan_match_plain_split(intel_log, intel_lines):
    scans = [t for t in intel_lines if t[0] == "FLASER"]
    # first and last FLASER lines are also first and last in time
    _check_flaser_line(intel_log, scans[0], 0)
    _check_flaser_line(intel_log, scans[-1], intel_log.n_scans - 1)
    assert scans[0][2:5] == ["1.09", "1.08", "1.08"]


def test_intel_all_scans_match_plain_split_in_file_order(intel_log, intel_lines):
    scans = [t for t in intel_lines if t[0] == "FLASER"]
    want = np.array([[float(v) for v in s[2:182]] for s in scans])
    want[want == 81.83] = np.inf  # the "no return" code; every other reading is bit-identical
    assert np.array_equal(intel_log.scan_ranges, want)
    want_t = list(accumulate((float(s[188]) for s in scans), max))  # running maximum
    assert intel_log.scan_t.tolist() == want_t
    backward = sum(1 for a, b in pairwise(scans) if float(b[188]) < float(a[188]))
    assert intel_log.metadata["backward_timestamps"]["scan"] == backward == 4


def test_intel_no_return_value_is_invalid(intel_log, intel_lines):
    n_8183 = sum(t[2:182].count("81.83") for t in intel_lines if t[0] == "FLASER")
    n_invalid = int(np.count_nonzero(~intel_log.scan_geometry.valid(intel_log.scan_ranges)))
    assert n_8183 > 0
    assert n_invalid == n_8183
    # the no returns are +inf now (REP 117), and still above range_max = 80 m
    r = intel_log.scan_ranges
    assert int(np.count_nonzero(r == np.inf)) == n_8183
    assert int(np.count_nonzero(r > intel_log.scan_geometry.range_max)) == n_8183
    assert intel_log.scan_geometry.range_max == 80.0
    nr = intel_log.metadata["no_return"]
    assert nr["count"] == n_8183 and nr["codes"] == [81.83] and nr["counts"] == [n_8183]


def test_intel_streams_sorted_and_wrapped(intel_log):
    for t in (intel_log.scan_t, intel_log.odom_t, intel_log.true_t):
        assert np.all(np.diff(t) >= 0)
    for p in (intel_log.scan_pose, intel_log.odom_pose, intel_log.scan_odom_pose):
        assert np.all((p[:, 2] >= -math.pi) & (p[:, 2] < math.pi))


def test_intel_thetas_above_pi_are_wrapped(intel_log, intel_lines):
    scans = [t for t in intel_lines if t[0] == "FLASER"]
    file_theta = np.array([float(s[184]) for s in scans])
    outside = file_theta >= math.pi
    assert outside.sum() > 0  # the file has thetas up to about 3.247 rad
    want = np.array([_wrap_oracle(v) for v in file_theta])
    np.testing.assert_allclose(intel_log.scan_pose[:, 2], want, rtol=0, atol=1e-15)
    assert np.array_equal(intel_log.scan_pose[~outside, 2], file_theta[~outside])
