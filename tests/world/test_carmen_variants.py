"""read_carmen on CARMEN logs from other robots: synthetic variants, answers known independently.

Each test writes a small log in the layout of one robot or writer (SICK LMS 181/361 beams,
PARAM lines, a 50 m PLS, SICK overflow codes, zero timestamps, BOM/CRLF/tabs, non-finite
values...) and checks angles, no-return masks and metadata computed here, from the file's
description, never taken from the reader.
"""

from __future__ import annotations

import gzip
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from labkit.world.carmen import (
    CarmenFormatError,
    CarmenLogNotFoundError,
    CarmenWarning,
    read_carmen,
)
from labkit.world.log import load_log, save_log

RNG_SEED = 20240601


def flaser(ranges, pose=(0.0, 0.0, 0.0), odom=None, t=1.0, sep=" "):
    odom = pose if odom is None else odom
    fields = ["FLASER", str(len(ranges)), *(str(r) for r in ranges)]
    fields += [str(v) for v in (*pose, *odom)] + [str(t), "host", str(t)]
    return sep.join(fields)


def odom_line(pose, t, tv=0.0, rv=0.0, sep=" "):
    fields = ["ODOM", *(str(v) for v in pose), str(tv), str(rv), "0", str(t), "host", str(t)]
    return sep.join(fields)


def write(tmp_path: Path, lines: list[str], name="run.log") -> Path:
    p = tmp_path / name
    p.write_bytes(("\n".join(lines) + "\n").encode())
    return p


def random_ranges(rng, n_scans, n_beams, lo=0.3, hi=25.0, decimals=2):
    """Readings as the strings a logger writes, and their float values."""
    vals = np.round(rng.uniform(lo, hi, size=(n_scans, n_beams)), decimals)
    text = [[f"{v:.{decimals}f}" for v in row] for row in vals]
    return text, np.array([[float(s) for s in row] for row in text])


def scans_log(tokens, header=(), dt=0.2):
    """One FLASER per row of range tokens, with an ODOM between scans, times dt apart."""
    lines = list(header)
    for i, row in enumerate(tokens):
        pose = (0.01 * i, 0.0, 0.001 * i)
        lines.append(odom_line((0.01 * i - 0.005, 0.0, 0.0), t=10.0 + i * dt - dt / 2))
        lines.append(flaser(row, pose=pose, t=10.0 + i * dt))
    return lines


def read_quietly(path, **kw):
    """read_carmen, failing the test if the reader warns."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", CarmenWarning)
        return read_carmen(path, **kw)


# ---------------------------------------------------------------- field of view from beam count


@pytest.mark.parametrize("n", [181, 361])
def test_sick_181_and_361_beams_cover_both_ends(tmp_path, n):
    log = read_quietly(write(tmp_path, [flaser([1.0] * n)]))
    want = np.deg2rad(np.linspace(-90.0, 90.0, n))
    np.testing.assert_allclose(log.scan_geometry.angles(), want, rtol=0, atol=1e-12)
    assert log.scan_geometry.angle_max == pytest.approx(math.pi / 2, abs=1e-12)
    assert log.metadata["fov_rule"] == f"beam count {n}: both ends"
    assert log.metadata["fov"] == pytest.approx(math.pi)


@pytest.mark.parametrize("n", [180, 360])
def test_180_and_360_beams_start_at_minus_90_last_end_omitted(tmp_path, n):
    log = read_quietly(write(tmp_path, [flaser([1.0] * n)]))
    g = log.scan_geometry
    want = np.deg2rad(np.arange(n) * (180.0 / n) - 90.0)
    np.testing.assert_allclose(g.angles(), want, rtol=0, atol=1e-12)
    # bit-identical to the reader's original rule
    assert g.angle_min == -math.pi / 2 and g.angle_increment == math.pi / n
    assert log.metadata["fov_rule"].startswith(f"beam count {n}: pi/n from -pi/2")


def test_other_beam_count_warns_and_assumes_180_degrees(tmp_path):
    n = 270
    p = write(tmp_path, [flaser([1.0] * n)], name="hokuyo.log")
    with pytest.warns(CarmenWarning, match=r"hokuyo\.log: FLASER has n = 270 beams.*assumed 180"):
        log = read_carmen(p)
    want = np.deg2rad(np.linspace(-90.0, 90.0, n + 1)[:-1])
    np.testing.assert_allclose(log.scan_geometry.angles(), want, rtol=0, atol=1e-12)
    assert "unknown, assumed 180 deg" in log.metadata["fov_rule"]


# ---------------------------------------------------------------- field of view from PARAM lines


def test_361_beams_with_laser_module_params(tmp_path):
    rng = np.random.default_rng(RNG_SEED)
    tokens, values = random_ranges(rng, 5, 361)
    tokens[1][7] = "81.9"  # the maximum CARMEN's LMS config writes
    tokens[2][100] = "81.83"  # a SICK code below the PARAM maximum
    header = [
        "PARAM laser_front_laser_fov 180 nohost 0",
        "PARAM laser_front_laser_resolution 0.5 nohost 0",
        "PARAM robot_front_laser_max 81.9 nohost 0",
    ]
    log = read_quietly(write(tmp_path, scans_log(tokens, header)))
    g = log.scan_geometry
    np.testing.assert_allclose(g.angles(), np.deg2rad(np.linspace(-90, 90, 361)), atol=1e-12)
    assert g.range_max == 81.9
    assert log.metadata["fov_rule"].startswith(
        "PARAM laser_front_laser_fov and laser_front_laser_resolution: both ends"
    )
    assert log.metadata["range_max_rule"] == "PARAM robot_front_laser_max"
    want = values.copy()
    want[1, 7] = want[2, 100] = np.inf
    assert np.array_equal(log.scan_ranges, want)
    assert log.metadata["no_return"]["codes"] == [81.83, 81.9]
    assert log.metadata["no_return"]["count"] == 2


@pytest.mark.parametrize(
    ("header", "n", "want_deg", "rule"),
    [
        # resolution alone, n * res = 180: CARMEN's 360-beam layout, -90 .. +89.5
        (["PARAM laser_front_laser_resolution 0.5"], 360, np.arange(360) * 0.5 - 90, "PARAM"),
        # resolution alone, (n - 1) * res = 180: both ends
        (["PARAM laser_front_laser_resolution 1.0"], 181, np.linspace(-90, 90, 181), "PARAM"),
        # SICK 100-degree modes
        (["PARAM laser_front_laser_fov 100"], 101, np.linspace(-50, 50, 101), "PARAM"),
        (["PARAM laser_front_laser_fov 100"], 100, np.arange(100) * 1.0 - 50, "PARAM"),
        (
            ["PARAM laser_front_laser_fov 100", "PARAM laser_front_laser_resolution 0.25"],
            401,
            np.linspace(-50, 50, 401),
            "PARAM",
        ),
        # other spellings
        (["PARAM laser_frontlaser_fov 180"], 181, np.linspace(-90, 90, 181), "PARAM"),
        (["PARAM robot_frontlaser_fov 180"], 181, np.linspace(-90, 90, 181), "PARAM"),
        # newer CARMEN: laserN, with N the front laser's id
        (
            [
                "PARAM robot_frontlaser_id 2",
                "PARAM laser_laser2_fov 100",
                "PARAM laser_laser1_fov 180",
            ],
            101,
            np.linspace(-50, 50, 101),
            "PARAM laser_laser2_fov",
        ),
        # a field of view that is not SICK's: both ends
        (["PARAM laser_front_laser_fov 240"], 7, np.linspace(-120, 120, 7), "PARAM"),
    ],
)
def test_fov_from_params(tmp_path, header, n, want_deg, rule):
    log = read_quietly(write(tmp_path, [*header, flaser([1.0] * n)]))
    np.testing.assert_allclose(log.scan_geometry.angles(), np.deg2rad(want_deg), atol=1e-12)
    assert log.metadata["fov_rule"].startswith(rule)


def test_param_fov_in_radians_is_an_error_naming_the_line(tmp_path):
    lines = ["# log", "PARAM laser_front_laser_fov 3.14159 nohost 0", flaser([1.0] * 181)]
    with pytest.raises(CarmenFormatError) as info:
        read_carmen(write(tmp_path, lines))
    msg = str(info.value)
    assert "run.log:2:" in msg and "laser_front_laser_fov" in msg and "'3.14159'" in msg
    assert "degrees" in msg
    # the keyword overrides the PARAM line (which is then not read)
    log = read_quietly(write(tmp_path, lines), fov=math.pi)
    np.testing.assert_allclose(log.scan_geometry.angles(), np.deg2rad(np.linspace(-90, 90, 181)))


def test_param_fov_and_resolution_disagreeing_with_beam_count(tmp_path):
    lines = [
        "PARAM laser_front_laser_fov 180",
        "PARAM laser_front_laser_resolution 1.0",
        flaser([1.0] * 361),
    ]
    with pytest.raises(CarmenFormatError) as info:
        read_carmen(write(tmp_path, lines))
    msg = str(info.value)
    assert "run.log:1:" in msg and "n = 361" in msg and "line 3" in msg and "180 deg" in msg


@pytest.mark.parametrize(
    ("param", "value"),
    [("laser_front_laser_resolution", "half"), ("robot_front_laser_max", "nan")],
)
def test_param_value_not_a_number(tmp_path, param, value):
    lines = [f"PARAM {param} {value} nohost 0", flaser([1.0] * 181)]
    with pytest.raises(CarmenFormatError) as info:
        read_carmen(write(tmp_path, lines))
    msg = str(info.value)
    assert "run.log:1:" in msg and param in msg and repr(value) in msg


# ---------------------------------------------------------------- fov / angle_increment keywords


@pytest.mark.parametrize(
    ("n", "kw", "want_deg"),
    [
        (181, {"fov": np.deg2rad(100.0)}, np.linspace(-50, 50, 181)),
        (181, {"angle_increment": np.deg2rad(0.5)}, np.linspace(-45, 45, 181)),
        (180, {"fov": math.pi, "angle_increment": math.pi / 180}, np.arange(180) - 90.0),
        (181, {"fov": math.pi, "angle_increment": math.pi / 180}, np.linspace(-90, 90, 181)),
        (180, {"fov": math.pi}, np.arange(180) - 90.0),  # pi/180 is a SICK resolution
        (5, {"fov": np.deg2rad(270.0)}, np.linspace(-135, 135, 5)),
    ],
)
def test_fov_and_angle_increment_keywords(tmp_path, n, kw, want_deg):
    # a PARAM line saying otherwise is overridden
    lines = ["PARAM laser_front_laser_fov 180", "PARAM laser_front_laser_resolution 0.25"]
    log = read_quietly(write(tmp_path, [*lines, flaser([1.0] * n)]), **kw)
    np.testing.assert_allclose(log.scan_geometry.angles(), np.deg2rad(want_deg), atol=1e-12)
    assert log.metadata["fov_rule"].startswith("keyword ")


@pytest.mark.parametrize(
    "kw",
    [
        {"fov": math.pi, "angle_increment": math.pi / 100},  # 181 beams: disagree
        {"fov": 0.0},
        {"fov": math.nan},
        {"fov": 7.0},
        {"angle_increment": -0.01},
    ],
)
def test_bad_fov_keywords(tmp_path, kw):
    with pytest.raises(ValueError, match=r"read_carmen: (fov|angle_increment)"):
        read_carmen(write(tmp_path, [flaser([1.0] * 181)]), **kw)


# ---------------------------------------------------------------- no-return codes


@pytest.mark.parametrize(
    ("codes", "want_max"),
    [((32.765, 32.766, 32.767), 32.0), ((81.83, 81.86, 81.91), 80.0)],
)
def test_181_beam_sick_log_with_overflow_codes(tmp_path, codes, want_max):
    rng = np.random.default_rng(RNG_SEED)
    tokens, _ = random_ranges(rng, 40, 181, hi=30.0, decimals=3)
    where = rng.choice(40 * 181, size=300, replace=False)
    for k, idx in enumerate(where):
        tokens[idx // 181][idx % 181] = f"{codes[k % 3]}"
    raw = np.array([[float(s) for s in row] for row in tokens])
    log = read_quietly(write(tmp_path, scans_log(tokens)))
    is_code = np.isin(raw, codes)
    assert is_code.sum() == 300
    np.testing.assert_allclose(
        log.scan_geometry.angles(), np.deg2rad(np.linspace(-90, 90, 181)), atol=1e-12
    )
    assert log.scan_geometry.range_max == want_max
    assert np.all(log.scan_ranges[is_code] == np.inf)
    assert np.array_equal(log.scan_ranges[~is_code], raw[~is_code])
    valid = log.scan_geometry.valid(log.scan_ranges)
    assert np.array_equal(valid, ~is_code)
    nr = log.metadata["no_return"]
    assert nr["count"] == 300 and nr["codes"] == sorted(codes) and sum(nr["counts"]) == 300
    assert "SICK LMS" in log.metadata["range_max_rule"]


def test_sick_code_value_below_real_readings_is_a_hit(tmp_path):
    # 32.765 m is an overflow code only when no reading lies above the code band
    tokens = [["32.765", "45.0", "3.0"] + ["1.0"] * 178]
    log = read_quietly(write(tmp_path, scans_log(tokens)))
    assert log.scan_ranges[0, :3].tolist() == [32.765, 45.0, 3.0]
    assert log.scan_geometry.range_max == 80.0
    assert log.metadata["no_return"]["count"] == 0


def test_50m_max_range_log(tmp_path):
    rng = np.random.default_rng(RNG_SEED + 1)
    tokens, _ = random_ranges(rng, 30, 181, hi=20.0)
    mask = rng.random((30, 181)) < 0.1
    for i, j in zip(*np.nonzero(mask), strict=True):
        tokens[i][j] = "50.0"
    raw = np.array([[float(s) for s in row] for row in tokens])
    p = write(tmp_path, scans_log(tokens))
    log = read_quietly(p)
    assert log.scan_geometry.range_max == 50.0
    assert "50.0 m" in log.metadata["range_max_rule"]
    assert np.array_equal(np.isinf(log.scan_ranges), mask)
    assert np.array_equal(log.scan_ranges[~mask], raw[~mask])
    assert log.metadata["no_return"]["codes"] == [50.0]
    assert log.metadata["no_return"]["count"] == int(mask.sum())
    # the same from a PARAM line
    with_param = read_quietly(
        write(tmp_path, ["PARAM robot_front_laser_max 50", *scans_log(tokens)])
    )
    assert with_param.same_data(log)
    assert with_param.metadata["range_max_rule"] == "PARAM robot_front_laser_max"


def test_50m_reading_below_sick_codes_is_a_hit(tmp_path):
    tokens = [["50.0", "81.83", "2.0"] + ["1.0"] * 178]
    log = read_quietly(write(tmp_path, scans_log(tokens)))
    assert log.scan_ranges[0, :3].tolist() == [50.0, math.inf, 2.0]
    assert log.scan_geometry.range_max == 80.0


def test_80m_written_as_maximum(tmp_path):
    tokens = [["80.0", "12.5", "80.0"] + ["1.0"] * 178]
    log = read_quietly(write(tmp_path, scans_log(tokens)))
    assert log.scan_ranges[0, :3].tolist() == [math.inf, 12.5, math.inf]
    assert log.scan_geometry.range_max == 80.0


def test_default_maximum_warns_when_it_removes_readings(tmp_path):
    tokens = [["95.5", "12.5", "85.0"] + ["1.0"] * 178]
    p = write(tmp_path, scans_log(tokens), name="outdoor.log")
    with pytest.warns(CarmenWarning, match=r"outdoor\.log: .*assumed 80 m.*2 readings up to 95\.5"):
        log = read_carmen(p)
    assert log.scan_ranges[0, :3].tolist() == [math.inf, 12.5, math.inf]
    assert log.metadata["range_max_rule"].startswith("default")
    # an explicit maximum keeps them
    log = read_quietly(p, max_range=100.0)
    assert log.scan_ranges[0, :3].tolist() == [95.5, 12.5, 85.0]


def test_range_max_keyword_and_synonym(tmp_path):
    tokens = [["30.0", "81.83", "20.0", "19.99"] + ["1.0"] * 177]
    lines = ["PARAM robot_front_laser_max 81.9", *scans_log(tokens)]
    p = write(tmp_path, lines)
    a = read_quietly(p, range_max=20.0)
    b = read_quietly(p, max_range=20.0)
    c = read_quietly(p, range_max=20.0, max_range=20.0)
    for log in (a, b, c):
        assert log.scan_geometry.range_max == 20.0  # keyword beats PARAM
        # at or above range_max: nothing was hit within range_max
        assert log.scan_ranges[0, :4].tolist() == [math.inf, math.inf, math.inf, 19.99]
    assert a.metadata["range_max_rule"] == "keyword range_max"
    assert b.metadata["range_max_rule"] == "keyword max_range"
    assert a.metadata["no_return"]["codes"] == [20.0, 30.0, 81.83]
    with pytest.raises(ValueError, match="range_max and max_range"):
        read_carmen(p, range_max=20.0, max_range=30.0)
    with pytest.raises(ValueError, match="range_max"):
        read_carmen(p, range_max=math.inf)


# ---------------------------------------------------------------- non-finite values in the file


def test_nonfinite_ranges_follow_rep117(tmp_path):
    row = ["nan", "inf", "-inf", "1e400", "-1e400", "Infinity", "NaN", "2.5"] + ["1.0"] * 173
    p = write(tmp_path, scans_log([row]))
    log = read_quietly(p)
    r = log.scan_ranges[0, :8]
    assert np.isnan(r[0]) and np.isnan(r[6])
    assert r[1] == r[3] == r[5] == np.inf  # no return
    assert r[2] == r[4] == -np.inf  # closer than range_min
    assert r[7] == 2.5
    assert not log.scan_geometry.valid(r[:7]).any()
    assert log.metadata["nonfinite_ranges"] == {"inf": 3, "-inf": 2, "nan": 2}
    assert log.metadata["no_return"]["count"] == 0  # no finite code was replaced
    # the metadata stays JSON (no nan/inf in it): the log saves and loads
    back = load_log(save_log(log, tmp_path / "nonfinite.npz"))
    assert back.same_data(log) and back.metadata == log.metadata


@pytest.mark.parametrize("bad", ["1e400", "nan", "-inf"])
def test_nonfinite_pose_or_timestamp_is_an_error(tmp_path, bad):
    lines = [flaser([1.0] * 181), flaser([1.0] * 181, pose=(0.0, bad, 0.0), t=2.0)]
    with pytest.raises(CarmenFormatError, match=r"run\.log:2: FLASER: field y: expected a finite"):
        read_carmen(write(tmp_path, lines))
    lines = [odom_line((0, 0, 0), 1.0), odom_line((0, 0, 0), bad), flaser([1.0] * 181, t=3.0)]
    with pytest.raises(CarmenFormatError, match=r"run\.log:2: ODOM: field ipc_timestamp"):
        read_carmen(write(tmp_path, lines))


# ---------------------------------------------------------------- encoding: BOM, CRLF, CR, tabs


def _plain_lines():
    rng = np.random.default_rng(RNG_SEED + 2)
    tokens, _ = random_ranges(rng, 6, 181)
    tokens[2][5] = "81.83"
    return scans_log(tokens, header=["# message formats", "PARAM robot_frontlaser_offset 0.0"])


@pytest.mark.parametrize(
    ("bom", "eol", "sep", "gz"),
    [
        (True, "\n", " ", False),
        (False, "\r\n", " ", False),
        (False, "\r", " ", False),
        (False, "\n", "\t", False),
        (True, "\r\n", "\t", False),
        (True, "\r\n", " \t ", True),
    ],
)
def test_bom_line_ends_and_tabs_load_the_same_data(tmp_path, bom, eol, sep, gz):
    plain_lines = _plain_lines()
    plain = read_quietly(write(tmp_path, plain_lines, name="plain.log"))
    text = eol.join(line.replace(" ", sep) for line in plain_lines) + eol
    data = (b"\xef\xbb\xbf" if bom else b"") + text.encode()
    p = tmp_path / "variant.log"
    p.write_bytes(gzip.compress(data) if gz else data)
    log = read_quietly(p)
    assert log.n_scans == plain.n_scans == 6  # today's BOM bug dropped the first line
    assert log.same_data(plain)
    assert log.scan_geometry == plain.scan_geometry
    drop = ("text", "file")
    assert {k: v for k, v in log.metadata.items() if k not in drop} == {
        k: v for k, v in plain.metadata.items() if k not in drop
    }
    want_ends = {"\n": "LF", "\r\n": "CRLF", "\r": "CR"}[eol]
    assert log.metadata["text"] == {"bom": bom, "line_ends": want_ends}


@pytest.mark.parametrize("eol", ["\n", "\r\n"])
def test_bom_file_errors_report_the_right_line(tmp_path, eol):
    lines = ["# c", flaser([1.0] * 181), "", odom_line((0, "x", 0), 1.0)]
    p = tmp_path / "bom.log"
    p.write_bytes(b"\xef\xbb\xbf" + eol.join(lines).encode())
    with pytest.raises(CarmenFormatError, match=r"bom\.log:4: ODOM: field y: .*'x'"):
        read_carmen(p)


def test_bom_before_first_flaser_line(tmp_path):
    p = tmp_path / "bom.log"
    p.write_bytes(b"\xef\xbb\xbf" + (flaser([1.0] * 181) + "\n").encode())
    assert read_quietly(p).n_scans == 1


# ---------------------------------------------------------------- timestamps without information


def _echo_log(times_scan, times_odom):
    """FLASER, its pose echo (ODOM repeating x y theta), then a real ODOM, per scan."""
    lines = []
    for i, (ts, to) in enumerate(zip(times_scan, times_odom, strict=True)):
        pose = (0.05 * i, 0.01 * i, 0.002 * i)
        lines.append(flaser([1.0] * 181, pose=pose, t=ts))
        lines.append(odom_line(pose, t=ts))  # echo, same time as the scan
        lines.append(odom_line((0.05 * i + 0.02, 0.01 * i, 0.002 * i), t=to))
    return lines


@pytest.mark.parametrize(
    "times",
    [
        [0.0] * 300,  # all zero
        [float(i % 3) for i in range(300)],  # a handful of values for hundreds of scans
    ],
)
def test_uninformative_timestamps_warn_and_echoes_use_file_order(tmp_path, times):
    p = write(tmp_path, _echo_log(times, times), name="zeros.log")
    with pytest.warns(CarmenWarning) as record:
        log = read_carmen(p)
    messages = [str(w.message) for w in record]
    assert len(messages) == 2
    assert messages[0].startswith(f"{p}: the scan (FLASER) timestamps carry no information")
    assert messages[1].startswith(f"{p}: the odometry (ODOM) timestamps carry no information")
    # the 300 echoes (pose repeated right after the scan) are found without the timestamps
    assert log.metadata["odom_pose_echoes_dropped"] == 300
    assert len(log.odom_t) == 300
    np.testing.assert_array_equal(log.odom_pose[:, 0], 0.05 * np.arange(300) + 0.02)
    assert log.metadata["timestamps"]["scan"]["informative"] is False
    assert "not used" in log.metadata["pose_echo_rule"]
    assert log.scan_t.tolist() == list(np.maximum.accumulate(times))


def test_informative_timestamps_do_not_warn(tmp_path):
    ts = [10.0 + 0.2 * i for i in range(300)]
    p = write(tmp_path, _echo_log(ts, [t + 0.1 for t in ts]))
    log = read_quietly(p)
    # the echo carries the scan's own time, not an earlier one: with informative timestamps
    # the time rule applies, so these are kept as readings
    assert log.metadata["odom_pose_echoes_dropped"] == 0
    assert log.metadata["timestamps"]["scan"] == {"distinct": 300, "informative": True}
    assert "earlier than the scan's" in log.metadata["pose_echo_rule"]


def test_every_warning_names_the_caller_of_read_carmen(tmp_path):
    """Each of the four warnings points at this file's line calling read_carmen (stacklevel)."""
    lines = [odom_line((0.0, 0.0, 0.0), t=0.0), odom_line((0.1, 0.0, 0.0), t=0.0)]
    lines += [flaser([1.0] * 269 + [95.5], t=0.0), flaser([1.0] * 270, t=0.0)]
    p = write(tmp_path, lines, name="all_warnings.log")
    with pytest.warns(CarmenWarning) as record:
        read_carmen(p)
    messages = [str(w.message) for w in record]
    assert len(messages) == 4
    assert "no PARAM line gives the field of view" in messages[0]
    assert "assumed 80 m" in messages[1]
    assert "scan (FLASER) timestamps carry no information" in messages[2]
    assert "odometry (ODOM) timestamps carry no information" in messages[3]
    assert [w.filename for w in record] == [__file__] * 4


# ---------------------------------------------------------------- missing file


def test_missing_file(tmp_path):
    p = tmp_path / "nowhere" / "robot.log.gz"
    with pytest.raises(FileNotFoundError) as info:
        read_carmen(p)
    assert isinstance(info.value, CarmenLogNotFoundError)
    assert info.value.filename == str(p)
    msg = str(info.value)
    assert str(p) in msg and "CARMEN log" in msg and "not found" in msg
