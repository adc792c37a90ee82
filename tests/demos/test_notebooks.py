"""The student notebooks that show the demos: stored stripped, and their stub form runs clean.

The notebooks are not executed for their outputs here (``make test`` runs them with nbval);
their stub form is run top to bottom in-process (``autograder.notebook.run_notebook``): no cell
may raise, and each unfinished exercise says so in one line.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

from autograder.notebook import run_notebook
from labkit.exercises import exercises_in

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
NB00 = NOTEBOOKS / "00_robot_world.ipynb"
NB01 = NOTEBOOKS / "01_grids_and_bresenham.ipynb"
NB02 = NOTEBOOKS / "02_occupancy_mapping.ipynb"
NB03 = NOTEBOOKS / "03_motion_models.ipynb"
NB04 = NOTEBOOKS / "04_particle_filter.ipynb"
NB05 = NOTEBOOKS / "05_lidar_localization.ipynb"


@pytest.mark.parametrize("path", [NB00, NB01, NB02, NB03, NB04, NB05], ids=lambda p: p.stem)
def test_notebook_is_stored_stripped_as_nbformat4(path: Path) -> None:
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    assert nb.nbformat == 4
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "the notebook has no code cells"
    for i, cell in enumerate(code):
        assert cell.outputs == [], f"code cell {i} has stored outputs"
        assert cell.execution_count is None, f"code cell {i} has an execution count"
        for line in cell.source.splitlines():  # no magics or shell escapes
            assert not line.lstrip().startswith(("%", "!")), line


def test_notebook00_uses_the_demo_and_the_shipped_log() -> None:
    source = "\n".join(c.source for c in nbformat.read(NB00, as_version=4).cells)
    assert "drive_demo(" in source
    assert "lab_room_kinect.npz" in source and "LOGS_DIR" in source
    assert "read_carmen(INTEL_LOG)" in source  # the Intel log, from the kit's own data
    from labkit.data import INTEL_LOG

    assert INTEL_LOG.name == "intel-corrected.log.gz" and INTEL_LOG.is_file()


@pytest.mark.parametrize(
    ("path", "names"),
    [
        (NB01, ["world_to_cell", "cell_to_world", "bresenham", "grid_traversal"]),
        (
            NB02,
            [
                "prob_to_logodds",
                "logodds_to_prob",
                "inverse_sensor_model",
                "integrate_scan",
                "build_map",
            ],
        ),
    ],
    ids=["01", "02"],
)
def test_stub_notebook_runs_clean_and_says_what_is_missing(path: Path, names: list[str]) -> None:
    run = run_notebook(path)
    assert run.errors == []
    assert "Traceback" not in run.output
    lines = run.output.splitlines()
    for name in names:
        assert any(line.startswith(f"{name} is not implemented yet") for line in lines), name
    code = [c for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
    sources = [c.source for c in code]
    for name in names:  # each exercise cell is followed by its check cell
        i = next(
            j for j, c in enumerate(code) if c.metadata.get("labkit", {}).get("exercise") == name
        )
        assert sources[i + 1] == f"check({name})"


@pytest.mark.parametrize("path", [NB03, NB04, NB05], ids=lambda p: p.stem)
def test_notebook_has_one_stub_per_exercise_each_followed_by_its_check(path: Path) -> None:
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    code = [c for c in nb.cells if c.cell_type == "code"]
    tagged = [c for c in code if "exercise" in c.metadata.get("labkit", {})]
    names = [c.metadata["labkit"]["exercise"] for c in tagged]
    expected = exercises_in(path.stem)
    assert names == [e.name for e in expected]
    for cell, ex in zip(tagged, expected, strict=True):
        assert cell.source.lstrip().startswith(f"def {ex.name}{ex.signature}:")
        assert cell.source.rstrip().endswith("raise NotImplementedError")
        following = code[code.index(cell) + 1]
        assert following.source.strip() == f"check({ex.name})"


@pytest.mark.parametrize("path", [NB03, NB04, NB05], ids=lambda p: p.stem)
def test_stub_notebook_runs_clean(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    run = run_notebook(nb)
    assert run.errors == [], "\n".join(map(str, run.errors))
    first = exercises_in(path.stem)[0].name
    assert f"{first} is not implemented yet" in run.output
