"""Tests for labkit.world.log_file: the ``.npz`` file of a run log, through save_log and load_log.

A saved log must come back bit-identical, hold plain arrays only, be written atomically, and
every broken or tampered file must raise a LogFormatError naming the file and the field.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from log_samples import ARRAY_FIELDS, assert_logs_identical, full_log

from labkit.scan import ScanGeometry
from labkit.world import log_file
from labkit.world.log import FORMAT_VERSION, LogFormatError, RunLog, load_log, save_log

# ---------------------------------------------------------------- storage


def test_round_trip_bit_identical(tmp_path):
    log = full_log(true_pose=[[-0.0, 0, 0.1], [0.5, 0, 0.2], [1.0, 0.1, 0.3], [1.4, 0.3, -3.0]])
    p = save_log(log, tmp_path / "run.npz")
    assert p == tmp_path / "run.npz"
    back = load_log(p)
    assert_logs_identical(log, back)
    assert math.copysign(1.0, back.true_pose[0, 0]) == -1.0


def test_round_trip_empty_log_and_odd_strings(tmp_path):
    log = RunLog(name="trailing nul\x00", source="", metadata={"ü": "\x00 é"})
    back = load_log(save_log(log, tmp_path / "e.npz"))
    assert_logs_identical(log, back)
    assert back.name == "trailing nul\x00" and back.source == ""


def test_saved_file_holds_plain_arrays_only(tmp_path):
    p = save_log(full_log(), tmp_path / "plain.npz")
    with zipfile.ZipFile(p) as zf:
        assert all(info.compress_type == zipfile.ZIP_DEFLATED for info in zf.infolist())
    with np.load(p, allow_pickle=False) as z:
        keys = set(z.files)
        assert keys == {
            *ARRAY_FIELDS,
            "name",
            "source",
            "metadata",
            "scan_geometry",
            "format_version",
        }
        for k in keys:
            a = z[k]
            assert a.dtype != object
            if k in ARRAY_FIELDS:
                assert a.dtype == np.float64
            elif k == "format_version":
                assert a.shape == () and int(a) == FORMAT_VERSION
            else:
                assert a.shape == () and a.dtype.kind == "U"
        assert json.loads(str(z["metadata"]))["lidar"] == {"beams": 5, "fov": [1.0, -1.0]}
        assert json.loads(str(z["scan_geometry"]))["n_beams"] == 5


def test_save_does_not_add_suffix(tmp_path):
    p = save_log(full_log(), tmp_path / "run.dat")
    assert p.exists() and not (tmp_path / "run.dat.npz").exists()
    assert load_log(p).n_scans == 2


def test_save_overwrites_and_leaves_no_temp_files(tmp_path):
    p = tmp_path / "run.npz"
    save_log(full_log(name="first"), p)
    save_log(full_log(name="second"), p)
    assert load_log(p).name == "second"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["run.npz"]


def test_failed_save_keeps_old_file_intact(tmp_path, monkeypatch):
    p = tmp_path / "run.npz"
    save_log(full_log(name="old"), p)
    before = p.read_bytes()

    def exploding_savez(f, **arrays):
        f.write(b"PK\x03\x04 half a zip")
        raise OSError("disk full")

    monkeypatch.setattr(log_file.np, "savez_compressed", exploding_savez)
    with pytest.raises(OSError, match="disk full"):
        save_log(full_log(name="new"), p)
    monkeypatch.undo()
    assert p.read_bytes() == before
    assert load_log(p).name == "old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["run.npz"]


def test_save_refuses_non_runlog(tmp_path):
    with pytest.raises(TypeError):
        save_log({"name": "x"}, tmp_path / "x.npz")  # type: ignore[arg-type]


# ---------------------------------------------------------------- load errors


def _entries(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture
def good_file(tmp_path) -> Path:
    return save_log(full_log(), tmp_path / "good.npz")


def test_load_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_log(tmp_path / "absent.npz")


@pytest.mark.parametrize("keep", [0.5, 0.9, 10])
def test_load_truncated_file(good_file, tmp_path, keep):
    data = good_file.read_bytes()
    n = int(len(data) * keep) if keep < 1 else keep
    bad = tmp_path / "trunc.npz"
    bad.write_bytes(data[:n])
    with pytest.raises(LogFormatError, match=r"trunc\.npz"):
        load_log(bad)


def test_load_corrupt_member(good_file, tmp_path):
    data = bytearray(good_file.read_bytes())
    # flip bytes inside the compressed data of the first members (after the local headers)
    for i in range(200, 260):
        data[i] ^= 0xFF
    bad = tmp_path / "corrupt.npz"
    bad.write_bytes(bytes(data))
    with pytest.raises(LogFormatError, match=r"corrupt\.npz"):
        load_log(bad)


def test_load_not_a_zip(tmp_path):
    bad = tmp_path / "text.npz"
    bad.write_text("FLASER 180 1 2 3\n")
    with pytest.raises(LogFormatError, match=r"text\.npz"):
        load_log(bad)


def test_load_npy_instead_of_npz(tmp_path):
    bad = tmp_path / "single.npz"
    with open(bad, "wb") as f:
        np.save(f, np.zeros(3))
    with pytest.raises(LogFormatError, match=r"expected a \.npz archive"):
        load_log(bad)


def test_log_format_error_is_value_error():
    assert issubclass(LogFormatError, ValueError)


DROP = object()  # in a change: delete the member


def _tampered(good_file: Path, tmp_path: Path, name: str, changes: dict) -> Path:
    """The good file's members with ``changes`` applied (DROP deletes one), saved as ``name``."""
    entries = _entries(good_file)
    for key, value in changes.items():
        if value is DROP:
            del entries[key]
        else:
            entries[key] = value
    bad = tmp_path / name
    np.savez(bad, **entries)  # allow_pickle defaults to True for saving
    return bad


BAD_GEOMETRY = {
    "angle_min": 0.0,
    "angle_increment": 0.1,
    "n_beams": 5,
    "range_min": 5.0,
    "range_max": 1.0,
}

# (file name, changes to the good file's members, what the error must match)
TAMPERED = [
    *(
        pytest.param("missing.npz", {key: DROP}, rf"missing.npz.*{key}", id=f"missing-{key}")
        for key in ["odom_t", "scan_ranges", "metadata", "name", "format_version"]
    ),
    pytest.param(
        "object.npz",
        {"true_t": np.array([0.0, 0.5, {"evil": 1}, 1.5], dtype=object)},
        r"object.npz.*'true_t'.*object",
        id="object-array",
    ),
    pytest.param(
        "objmeta.npz",
        {"metadata": np.array({"world": "office"}, dtype=object)},
        r"'metadata'.*object",
        id="object-metadata",
    ),
    *(
        pytest.param(
            "dtype.npz",
            {"cmd": np.zeros((2, 2), dtype=dtype)},
            r"'cmd': expected dtype float64",
            id=f"dtype-{np.dtype(dtype)}",
        )
        for dtype in [np.int64, np.float32, np.complex128, "U3"]
    ),
    pytest.param(
        "sdtype.npz", {"source": np.array(3.0)}, r"'source': expected a 0-d unicode", id="sdtype"
    ),
    pytest.param(
        "shape.npz",
        {"scan_odom_pose": np.zeros((3, 3))},
        r"shape.npz.*scan_odom_pose: expected shape \(2, 3\), found \(3, 3\)",
        id="shape",
    ),
    *(
        pytest.param(
            "version.npz",
            {"format_version": np.array(version)},
            rf"format_version.*found {version}",
            id=f"version-{version}",
        )
        for version in [0, 2, 99]
    ),
    pytest.param("vstr.npz", {"format_version": np.array("1")}, "format_version", id="vstr"),
    pytest.param("extra.npz", {"password": np.zeros(1)}, "password", id="unexpected-key"),
    *(
        pytest.param("json.npz", {key: np.array(text)}, pattern, id=f"json-{key}-{i}")
        for i, (key, text, pattern) in enumerate(
            [
                ("metadata", "{not json", "'metadata': expected JSON"),
                ("metadata", "[1, 2]", "'metadata': expected a JSON object"),
                ("name", "42", "'name': expected a JSON string"),
                (
                    "scan_geometry",
                    '{"angle_min": 0}',
                    "'scan_geometry': expected null or an object",
                ),
                (
                    "scan_geometry",
                    json.dumps(BAD_GEOMETRY),
                    "'scan_geometry'.*range_min < range_max",
                ),
            ]
        )
    ),
    pytest.param(
        "order.npz",
        {"odom_t": np.array([0.0, -1.0, 1.0])},  # the good file's odom_t with t[1] = -1
        r"order.npz.*odom_t: expected non-decreasing",
        id="content-validation",
    ),
]


@pytest.mark.parametrize(("name", "changes", "pattern"), TAMPERED)
def test_load_rejects_a_tampered_file(good_file, tmp_path, name, changes, pattern):
    with pytest.raises(LogFormatError, match=pattern):
        load_log(_tampered(good_file, tmp_path, name, changes))


# ---------------------------------------------------------------- round-trip property

finite = st.floats(-1e6, 1e6, allow_nan=False)
any_float = st.floats(allow_nan=True, allow_infinity=True)
theta = st.floats(-math.pi, math.pi, exclude_max=True)
json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**63), 2**63) | finite | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=3)
    ),
    max_leaves=8,
)


@st.composite
def run_logs(draw) -> RunLog:
    def times(n):
        return np.sort(draw(hnp.arrays(np.float64, n, elements=finite)))

    def poses(n, wrapped=True):
        xy = draw(hnp.arrays(np.float64, (n, 2), elements=finite))
        th = draw(hnp.arrays(np.float64, (n, 1), elements=theta if wrapped else finite))
        return np.hstack([xy, th])

    k, c, o, s, m = (draw(st.integers(0, 4)) for _ in range(5))
    b = draw(st.integers(1, 6))
    geometry = ScanGeometry(
        angle_min=draw(st.floats(-3.0, 0.0)),
        angle_increment=draw(st.floats(0.001, 0.1)),
        n_beams=b,
        range_min=draw(st.floats(0.0, 1.0)),
        range_max=draw(st.floats(2.0, 100.0)),
    )
    has_geometry = s > 0 or draw(st.booleans())
    return RunLog(
        name=draw(st.text(max_size=8)),
        source=draw(st.text(max_size=8)),
        metadata=draw(st.dictionaries(st.text(max_size=5), json_values, max_size=4)),
        true_t=times(k),
        true_pose=poses(k),
        cmd_t=times(c),
        cmd=draw(hnp.arrays(np.float64, (c, 2), elements=finite)),
        odom_t=times(o),
        odom_pose=poses(o),
        odom_twist=draw(hnp.arrays(np.float64, (o, 2), elements=finite)),
        scan_geometry=geometry if has_geometry else None,
        scan_t=times(s),
        scan_ranges=draw(hnp.arrays(np.float64, (s, b if has_geometry else 0), elements=any_float)),
        scan_pose=poses(s),
        scan_odom_pose=poses(s),
        ips_t=times(m),
        ips_pose=poses(m, wrapped=False),
    )


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(log=run_logs())
def test_round_trip_property(tmp_path, log):
    p = save_log(log, tmp_path / "prop.npz")
    assert_logs_identical(log, load_log(p))
