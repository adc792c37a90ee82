"""The kit is self-contained: its run-time data is package data, and nothing reaches outside.

- no source file of the kit (notebooks, labkit, autograder, tests, benchmarks, the Makefile, CI)
  names the team folder that sits next to our checkouts;
- the guard in ``tests/conftest.py`` really refuses to read that folder;
- ``labkit.data`` is the one place that says where data lives, and every data file matches a
  ``package-data`` pattern of ``pyproject.toml`` (so a wheel carries it).
"""

from __future__ import annotations

import fnmatch
import importlib.resources
import re
import tomllib
from pathlib import Path

import pytest
from conftest import TEAM_FOLDER, OutsideTheKitError

import labkit.data

REPO = Path(__file__).resolve().parents[1]
_WORD = "sha" + "red"
TEAM_FOLDER_REFERENCE = re.compile(
    rf"\.\./{_WORD}\b|[\"']{_WORD}[\"']|\\\"{_WORD}\\\"|/\s*[\"']{_WORD}[\"']"
)
SOURCES = ("notebooks", "labkit", "autograder", "tests", "benchmarks", "solutions", ".ci")
TOP_FILES = ("Makefile", "pyproject.toml")


def _source_files() -> list[Path]:
    files = [REPO / name for name in TOP_FILES]
    for top in SOURCES:
        for path in sorted((REPO / top).rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                if path.suffix in {".py", ".ipynb", ".md", ".toml", ".json", ".txt", ""}:
                    files.append(path)
    return files


def test_no_source_names_the_team_folder() -> None:
    files = _source_files()
    assert len(files) > 50 and REPO / "notebooks" / "02_occupancy_mapping.ipynb" in files
    found = [
        f"{path.relative_to(REPO)}:{n}: {line.strip()[:100]}"
        for path in files
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if TEAM_FOLDER_REFERENCE.search(line)
    ]
    assert not found, "run-time paths outside the kit:\n" + "\n".join(found)


@pytest.mark.parametrize(
    "line",
    [
        'CARMEN_DIR = REPO.parent / "' + _WORD + '" / "data" / "carmen"',
        '    "CARMEN_DIR = REPO.parent / \\"' + _WORD + '\\" / \\"data\\"\\n",',
        "see ../" + _WORD + "/data/carmen/ next to the repository",
    ],
)
def test_the_pattern_catches_the_old_spellings(line: str) -> None:
    assert TEAM_FOLDER_REFERENCE.search(line)


def test_the_pattern_spares_ordinary_words() -> None:
    for line in ("a shared sandbox", "shared = tmp_path / 'x'", "shared_memory"):
        assert not TEAM_FOLDER_REFERENCE.search(line), line


def test_the_guard_refuses_to_read_the_team_folder() -> None:
    with pytest.raises(OutsideTheKitError, match="team folder"):
        open(Path(TEAM_FOLDER) / "data" / "anything.txt", "rb")
    with pytest.raises(OutsideTheKitError):
        list(Path(TEAM_FOLDER).iterdir())


def test_labkit_data_is_the_package_folder() -> None:
    assert labkit.data.DATA_DIR == Path(str(importlib.resources.files("labkit"))) / "data"
    for folder in ("WORLDS_DIR", "LOGS_DIR", "FIXTURES_DIR", "CARMEN_DIR"):
        path = getattr(labkit.data, folder)
        assert path.parent == labkit.data.DATA_DIR and path.is_dir(), folder
        assert any(path.iterdir()), f"{folder} is empty"
    for file in ("INTEL_LOG", "INTEL_MAP_PNG"):
        assert getattr(labkit.data, file).is_file(), file
    assert (labkit.data.CARMEN_DIR / "README.md").is_file(), "the Intel log's provenance"


def test_every_data_file_is_package_data() -> None:
    patterns = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["labkit"]
    package = REPO / "labkit"
    data_files = [
        p.relative_to(package).as_posix()
        for p in sorted(labkit.data.DATA_DIR.rglob("*"))
        if p.is_file() and p.suffix not in {".py", ".pyc"}
    ]
    assert len(data_files) >= 14
    missed = [f for f in data_files if not any(fnmatch.fnmatchcase(f, pat) for pat in patterns)]
    assert not missed, f"data files a wheel would leave out: {missed}"


def test_data_paths_are_spelled_in_one_place() -> None:
    """No module of the kit builds a path to its data by climbing out of its own folder."""
    climbing = re.compile(
        r"parents\[\d\]\s*/\s*[\"']data[\"']|/\s*[\"']data[\"']\s*/\s*[\"'](worlds|logs|fixtures|carmen)"
    )
    found = [
        f"{path.relative_to(REPO)}:{n}"
        for top in ("labkit", "autograder", "solutions", "benchmarks")
        for path in sorted((REPO / top).rglob("*.py"))
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if climbing.search(line)
    ]
    assert not found, found
