"""The Gradescope bundle: its contents, and ``run_autograder`` in a Gradescope-like layout.

The bundle is unpacked into ``<tmp>/source`` as Gradescope does (``/autograder/source``), the
submission goes to ``<tmp>/submission``, and the real ``run_autograder`` script runs with
``GRADESCOPE_ROOT=<tmp>`` and ``LABKIT_PYTHON`` set to this interpreter (Gradescope's would be
the venv ``setup.sh`` makes). Expected scores come from the hidden tests' declared points
(:func:`autograder.grade.hidden_points`): a solved notebook earns all of them, the stub none.
The format is checked against Gradescope's published specification
(https://gradescope-autograders.readthedocs.io/en/latest/specs/), written out here.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat
import pytest

from autograder.cli import main as grade_main
from autograder.grade import hidden_points
from autograder.gradescope import build_bundle
from autograder.solve import solve_notebook
from labkit.exercises import exercises_in

REPO = Path(__file__).resolve().parents[2]
NB01 = "01_grids_and_bresenham"
STUB01 = REPO / "notebooks" / f"{NB01}.ipynb"

# Gradescope's results.json (the specification's "Output format").
TOP_KEYS = {
    "score",
    "execution_time",
    "output",
    "output_format",
    "test_output_format",
    "test_name_format",
    "visibility",
    "stdout_visibility",
    "extra_data",
    "tests",
    "leaderboard",
}
TEST_KEYS = {
    "score",
    "max_score",
    "status",
    "name",
    "name_format",
    "number",
    "output",
    "output_format",
    "tags",
    "visibility",
    "extra_data",
}
VISIBILITY = {"hidden", "after_due_date", "after_published", "visible"}


def bonus_points(test: dict) -> float:
    """The points on offer of a bonus test (extra credit), 0 for any other test."""
    extra = test.get("extra_data") or {}
    return float(extra.get("bonus_points", 0)) if extra.get("bonus") else 0.0


def check_spec(results: dict) -> None:
    """Assert that ``results`` follows Gradescope's results.json format."""
    assert set(results) <= TOP_KEYS, set(results) - TOP_KEYS
    assert isinstance(results["score"], int | float)
    assert results.get("visibility", "visible") in VISIBILITY
    assert results.get("stdout_visibility", "hidden") in VISIBILITY
    assert isinstance(results.get("output", ""), str)
    for t in results["tests"]:
        assert set(t) <= TEST_KEYS, set(t) - TEST_KEYS
        assert isinstance(t["name"], str) and t["name"]
        assert isinstance(t["score"], int | float) and isinstance(t["max_score"], int | float)
        assert t.get("status", "passed") in {"passed", "failed"}
        if bonus_points(t):  # extra credit: nothing counts towards the maximum
            assert t["max_score"] == 0 and "(bonus)" in t["name"]
            assert t["score"] in (0, bonus_points(t))
            assert (t["status"] == "passed") == (t["score"] == bonus_points(t))
        else:
            assert 0 <= t["score"] <= t["max_score"]
            assert (t.get("status") == "passed") == (t["score"] == t["max_score"])
        assert isinstance(t.get("output", ""), str)
        assert t.get("visibility", "visible") in VISIBILITY
    # the overall score is the sum of the tests' (none else is given)
    assert results["score"] == pytest.approx(sum(t["score"] for t in results["tests"]))


def unpack(bundle: Path, root: Path) -> Path:
    """Unpack as Gradescope does, keeping the archive's unix modes; the layout's root."""
    source = root / "source"
    source.mkdir(parents=True)
    with zipfile.ZipFile(bundle) as z:
        for info in z.infolist():
            target = source / info.filename
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(z.read(info))
            mode = (info.external_attr >> 16) & 0o777
            if mode:
                target.chmod(mode)
    (root / "submission").mkdir()
    return root


def run_autograder(root: Path, python: str = sys.executable) -> tuple[dict, str]:
    """Run the layout's ``run_autograder`` script; (results.json, its stdout + stderr)."""
    env = {
        **{k: v for k, v in os.environ.items() if not k.startswith(("PYTEST", "COV"))},
        "GRADESCOPE_ROOT": str(root),
        "LABKIT_PYTHON": python,
        "PYTHONPATH": "",
    }
    proc = subprocess.run(
        [str(root / "source" / "run_autograder")],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    results = json.loads((root / "results" / "results.json").read_text(encoding="utf-8"))
    check_spec(results)
    return results, proc.stdout + proc.stderr


def submit(root: Path, files: dict[str, nbformat.NotebookNode | str]) -> None:
    folder = root / "submission"
    shutil.rmtree(folder)
    folder.mkdir()
    for name, content in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            path.write_text(content, encoding="utf-8")
        else:
            nbformat.write(content, path)


@pytest.fixture(scope="module")
def bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_bundle(tmp_path_factory.mktemp("bundle") / "autograder.zip")


@pytest.fixture(scope="module")
def layout(bundle: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return unpack(bundle, tmp_path_factory.mktemp("gradescope"))


# ----------------------------------------------------------------------------- the zip
def test_bundle_contents(bundle: Path, tmp_path: Path) -> None:
    with zipfile.ZipFile(bundle) as z:
        infos = {i.filename: i for i in z.infolist()}
        names = set(infos)
        for script in ("setup.sh", "run_autograder"):
            assert (infos[script].external_attr >> 16) & 0o111, f"{script} is not executable"
            assert z.read(script).startswith(b"#!/usr/bin/env bash\n")
        requirements = z.read("requirements.txt").decode().split()
    for nb in ("00_robot_world", NB01, "02_occupancy_mapping"):
        assert f"autograder/hidden/test_{nb}.py" in names
    assert {"solutions/__init__.py", "labkit/__init__.py", "autograder/jail/worker.py"} <= names
    assert {"pyproject.toml", "gradescope.json", "labkit/data/worlds/office.json"} <= names
    assert "labkit/data/carmen/intel-corrected.log.gz" in names
    assert any(n.startswith("labkit/data/logs/") for n in names)
    assert not [n for n in names if n.startswith(("tests/", "benchmarks/", "data/example_class"))]
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    assert {r.split(">")[0].split("=")[0] for r in requirements} >= {"numpy", "pytest", "pymunk"}
    # the same sources give the same zip, byte for byte
    again = build_bundle(tmp_path / "again.zip")
    assert again.read_bytes() == bundle.read_bytes()


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_scripts_parse(layout: Path) -> None:
    for script in ("setup.sh", "run_autograder"):
        proc = subprocess.run(["bash", "-n", str(layout / "source" / script)], capture_output=True)
        assert proc.returncode == 0, proc.stderr


def test_cli_subcommand_and_paths(
    tmp_path: Path, capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "ag.zip"
    assert grade_main(["gradescope-bundle", "--out", str(out), "--notebook", NB01]) == 0
    with zipfile.ZipFile(out) as z:
        assert json.loads(z.read("gradescope.json"))["notebooks"] == [NB01]
        assert json.loads(z.read("gradescope.json"))["feedback"] == "reasons"
        assert '--feedback "reasons"' in z.read("run_autograder").decode()
    full = tmp_path / "full.zip"
    assert grade_main(["gradescope-bundle", "--out", str(full), "--feedback", "full"]) == 0
    with zipfile.ZipFile(full) as z:
        assert json.loads(z.read("gradescope.json"))["feedback"] == "full"
        assert '--feedback "full"' in z.read("run_autograder").decode()
    assert grade_main(["gradescope-bundle", "--out", str(full), "--feedback", "all"]) == 2
    assert grade_main(["gradescope-bundle", "--out", str(tmp_path / "x.tar")]) == 2
    assert grade_main(["gradescope-bundle", "--out", str(out), "--notebook", "99_nope"]) == 2
    assert "99_nope" in capsys.readouterr().err
    # a file that happens to be called like the subcommand is still a path
    odd = tmp_path / "gradescope-bundle"
    odd.write_text("not a notebook")
    monkeypatch.chdir(tmp_path)
    assert grade_main(["./gradescope-bundle"]) == 2
    assert "gradescope-bundle" in capsys.readouterr().err


# ----------------------------------------------------------------------------- run_autograder
def test_solved_notebook_full_marks_and_stub_zero(layout: Path) -> None:
    expected = hidden_points(NB01)
    bonus = {e.name for e in exercises_in(NB01) if e.bonus}
    assert bonus, "notebook 01 has a bonus exercise (grid_traversal)"
    top = sum(v for k, v in expected.items() if k not in bonus)  # 11: marked out of
    stub = nbformat.read(STUB01, as_version=4)
    submit(layout, {"work/my homework.ipynb": solve_notebook(stub), "README.txt": "hi"})
    results, log = run_autograder(layout)
    assert str(layout / "source" / "autograder") in log  # the bundle's own grader ran
    assert results["score"] == pytest.approx(sum(expected.values()))  # 14: the bonus on top
    assert sum(t["max_score"] for t in results["tests"]) == pytest.approx(top)
    assert all(t["status"] == "passed" for t in results["tests"])
    per: dict[str, float] = {}
    for t in results["tests"]:
        assert t["name"].startswith(f"{NB01} / ")
        (exercise,) = t["tags"]
        assert (exercise in bonus) == (bonus_points(t) > 0)
        per[exercise] = per.get(exercise, 0) + t["max_score"] + bonus_points(t)
    assert per == pytest.approx(expected)
    n_tests = len(results["tests"])

    submit(layout, {f"{NB01}.ipynb": stub})
    results, _ = run_autograder(layout)
    assert results["score"] == 0
    assert len(results["tests"]) == n_tests
    assert sum(t["max_score"] for t in results["tests"]) == pytest.approx(top)
    assert all(t["status"] == "failed" and t["output"] for t in results["tests"])
    assert {t["output"] for t in results["tests"]} == {"not implemented yet"}


def test_broken_submissions_still_get_results(layout: Path) -> None:
    submit(layout, {"notes.txt": "I could not do it"})
    results, _ = run_autograder(layout)
    assert results["score"] == 0 and results["tests"] == []
    assert ".ipynb" in results["output"] and "notes.txt" in results["output"]

    submit(layout, {"hw.ipynb": "{ this is not json"})
    results, _ = run_autograder(layout)
    assert results["score"] == 0 and "hw.ipynb" in results["output"]

    submit(layout, {})
    results, _ = run_autograder(layout)
    assert results["score"] == 0 and "empty" in results["output"]


def test_assignment_notebooks_missing_count_zero(tmp_path: Path) -> None:
    bundle = build_bundle(tmp_path / "ag.zip", notebooks=["00_robot_world"])
    root = unpack(bundle, tmp_path / "layout")
    submit(root, {})
    results, _ = run_autograder(root)
    catalogue = {e.name: e.points for e in exercises_in("00_robot_world")}
    assert {t["tags"][0]: t["max_score"] for t in results["tests"]} == catalogue
    assert results["score"] == 0


def test_grader_failure_still_writes_results(layout: Path) -> None:
    submit(layout, {})
    results, log = run_autograder(layout, python=str(layout / "no-such-python"))
    assert results["score"] == 0 and "not your fault" in results["output"]
    assert "wrote no results.json" in log
    config = layout / "source" / "gradescope.json"
    saved = config.read_bytes()
    try:
        config.write_text("{}")  # a broken bundle: Python runs, the configuration is wrong
        results, log = run_autograder(layout)
        assert results["score"] == 0 and "not your fault" in results["output"]
        assert "Traceback" in log
    finally:
        config.write_bytes(saved)
    assert stat.S_IMODE(config.stat().st_mode) & 0o444
