"""Tests for labkit.atomic.write_atomic: all or nothing, never a half-written file."""

from __future__ import annotations

import os

import pytest

from labkit.atomic import write_atomic


def test_writes_a_new_file_and_returns_its_path(tmp_path):
    p = write_atomic(str(tmp_path / "new.bin"), lambda f: f.write(b"\x00\x01data"))
    assert p == tmp_path / "new.bin"
    assert p.read_bytes() == b"\x00\x01data"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["new.bin"]


def test_replaces_an_existing_file_in_one_step(tmp_path):
    p = tmp_path / "f.txt"
    p.write_bytes(b"old")
    seen = []

    def write(f):
        seen.append(p.read_bytes())  # while writing, the old content is still in place
        f.write(b"new")
        f.write(b" content")

    write_atomic(p, write)
    assert seen == [b"old"]
    assert p.read_bytes() == b"new content"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["f.txt"]


@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt()])
def test_a_failing_write_leaves_the_old_file_and_no_temporary(tmp_path, error):
    p = tmp_path / "f.txt"
    p.write_bytes(b"old")

    def write(f):
        f.write(b"half of the new")
        raise error

    with pytest.raises(type(error)):
        write_atomic(p, write)
    assert p.read_bytes() == b"old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["f.txt"]


def test_the_temporary_file_sits_beside_the_target_and_is_hidden(tmp_path):
    listings = []
    write_atomic(tmp_path / "m.pgm", lambda f: listings.append(os.listdir(tmp_path)))
    ((name,),) = listings  # while writing, only the temporary file is there
    assert name.startswith(".m.pgm.") and name.endswith(".tmp")
    assert (tmp_path / "m.pgm").read_bytes() == b""


def test_a_missing_folder_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        write_atomic(tmp_path / "absent" / "f.txt", lambda f: f.write(b"x"))
