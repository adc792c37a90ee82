"""The grading loop end to end: stub -> 0, solved -> full marks, each wrong answer loses its tests.

Only two gradings run the whole of notebook 00 (about 10 s each): the stub and its solved copy.
Everything else grades a minimal notebook (imports plus the exercise cells, built with
nbformat), which is faithful because grading takes the functions by name from the final
namespace.
"""

from __future__ import annotations

import inspect
import json
import os
import textwrap
from pathlib import Path

import nbformat
import numpy as np
import pytest
from submissions import code_cell, failed

import solutions.robot_world as ref
from autograder import solve
from autograder.cli import main as grade_main
from autograder.grade import (
    GradeResult,
    GradingError,
    grade_notebook,
    hidden_points,
    identify_notebook,
)
from autograder.notebook import (
    CellError,
    NotebookError,
    code_of,
    exercise_cells,
    read_notebook,
    run_notebook,
)
from autograder.solve import CHECK_OUTPUT_MARKER, solve_notebook
from labkit.exercises import METADATA_KEY, exercises_in

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = REPO / "notebooks"
STUB = NOTEBOOKS / "00_robot_world.ipynb"
WRAP_TESTS = {
    "test_wrap_range",
    "test_wrap_equivalent",
    "test_wrap_boundaries",
    "test_wrap_shapes_and_ref",
}
SCAN_TESTS = {
    "test_points_frame",
    "test_points_skip_invalid",
    "test_points_range_limits_inclusive",
    "test_points_all_invalid",
}
REF_WRAP = inspect.getsource(ref.wrap_angle)
REF_SCAN = inspect.getsource(ref.scan_to_points)


# ----------------------------------------------------------------------------- helpers
def assert_stripped_but_check_cells(nb) -> None:
    """Solved notebooks carry no outputs, except each check cell's expected report.

    That is the all-pass report of each ``check(name)`` cell, marked for nbval, which lists
    every registered check title.
    """
    from labkit.checks import registered

    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        if cell.source.startswith(CHECK_OUTPUT_MARKER):
            name = cell.source.splitlines()[1].removeprefix("check(").removesuffix(")")
            (out,) = cell.outputs
            titles = [t for t, _ in registered(name)]
            assert out["text"].splitlines()[0] == (
                f"{name}: {len(titles)} of {len(titles)} checks pass. Well done!"
            )
            assert [line.removeprefix("  ✔ ") for line in out["text"].splitlines()[1:]] == titles
        else:
            assert cell.get("outputs", []) == []


def minimal_notebook(
    wrap: str = REF_WRAP, scan: str = REF_SCAN, *, before: tuple = (), after: tuple = ()
) -> nbformat.NotebookNode:
    """Imports, then the two exercise cells; ``before``/``after`` cells around them."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        code_cell("import numpy as np"),
        *before,
        code_cell(wrap, "wrap_angle"),
        code_cell(scan, "scan_to_points"),
        *after,
    ]
    return nb


def write(nb: nbformat.NotebookNode, path: Path) -> Path:
    nbformat.write(nb, path)
    return path


# ----------------------------------------------------------------------------- full notebook 00
@pytest.fixture(scope="module")
def stub_result() -> GradeResult:
    return grade_notebook(STUB)


@pytest.fixture(scope="module")
def solved_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("solved")
    return write(solve_notebook(read_notebook(STUB)), folder / STUB.name)


@pytest.fixture(scope="module")
def solved_result(solved_path: Path) -> GradeResult:
    return grade_notebook(solved_path)


def test_a_stub_scores_zero_and_says_not_implemented(stub_result: GradeResult) -> None:
    assert stub_result.notebook == "00_robot_world"
    assert (stub_result.total, stub_result.max_total) == (0, 10)
    assert {t.name for t in stub_result.tests} == WRAP_TESTS | SCAN_TESTS
    assert {t.message for t in stub_result.tests} == {"not implemented yet"}
    assert stub_result.cell_errors == [], "the stub notebook must run top to bottom cleanly"


def test_b_solved_notebook_scores_full_marks(solved_result: GradeResult) -> None:
    assert (solved_result.total, solved_result.max_total) == (10, 10), [
        (t.name, t.message) for t in solved_result.tests if not t.passed
    ]
    assert solved_result.by_exercise() == {"wrap_angle": (4, 4), "scan_to_points": (6, 6)}
    assert solved_result.cell_errors == []


def test_b_solve_keeps_metadata_and_puts_imports_first() -> None:
    stub = read_notebook(STUB)
    before = nbformat.writes(stub)
    solved = solve_notebook(stub)
    assert nbformat.writes(stub) == before, "solve_notebook must not change its input"
    cells = exercise_cells(solved)
    assert list(cells) == ["wrap_angle", "scan_to_points"]
    for name, cell in cells.items():
        assert cell.metadata[METADATA_KEY] == {"exercise": name}
        assert cell.source.startswith("import numpy as np\n")
        assert inspect.getsource(getattr(ref, name)).strip() in cell.source
        assert "raise NotImplementedError" not in cell.source
    assert len(solved.cells) == len(stub.cells)
    assert_stripped_but_check_cells(solved)


# ----------------------------------------------------------------------------- (c) wrong answers
WRONG_WRAP = {
    "degrees": (
        "def wrap_angle(angle):\n    return (angle + 180) % 360 - 180",
        WRAP_TESTS,
    ),
    "zero_to_two_pi": (
        "def wrap_angle(angle):\n    return angle % (2 * np.pi)",
        WRAP_TESTS - {"test_wrap_equivalent"},
    ),
    "arctan2": (
        "def wrap_angle(angle):\n    return np.arctan2(np.sin(angle), np.cos(angle))",
        {"test_wrap_boundaries"},
    ),
}

_SCAN_TEMPLATE = """
def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):
    r = np.asarray(ranges, dtype=np.float64)
    x, y, theta = np.asarray(pose, dtype=np.float64)
    beam = angle_min + angle_increment * np.arange(r.size)
    valid = {mask}
    world = {heading} + beam[valid]
    return np.column_stack([x + r[valid] * np.{x_fn}(world), y + r[valid] * np.{y_fn}(world)])
"""


def scan_variant(
    mask: str = "np.isfinite(r) & (r >= range_min) & (r <= range_max)",
    heading: str = "theta",
    x_fn: str = "cos",
    y_fn: str = "sin",
) -> str:
    return _SCAN_TEMPLATE.format(mask=mask, heading=heading, x_fn=x_fn, y_fn=y_fn)


WRONG_SCAN = {
    "no_mask": (
        scan_variant(mask="np.ones(r.size, dtype=bool)"),
        {"test_points_skip_invalid", "test_points_all_invalid"},
    ),
    "heading_forgotten": (
        scan_variant(heading="0.0"),
        SCAN_TESTS - {"test_points_all_invalid"},
    ),
    "sin_cos_swapped": (
        scan_variant(x_fn="sin", y_fn="cos"),
        SCAN_TESTS - {"test_points_all_invalid"},
    ),
    "exclusive_limits": (
        scan_variant(mask="np.isfinite(r) & (r > range_min) & (r < range_max)"),
        {"test_points_range_limits_inclusive"},
    ),
}


@pytest.mark.parametrize("variant", sorted(WRONG_WRAP))
def test_c_each_wrong_wrap_angle_loses_exactly_its_tests(variant: str, tmp_path: Path) -> None:
    source, lost = WRONG_WRAP[variant]
    result = grade_notebook(write(minimal_notebook(wrap=source), tmp_path / "sub.ipynb"))
    assert failed(result) == lost
    assert result.by_exercise()["wrap_angle"] == (4 - len(lost), 4)
    assert result.by_exercise()["scan_to_points"] == (6, 6)


@pytest.mark.parametrize("variant", sorted(WRONG_SCAN))
def test_c_each_wrong_scan_to_points_loses_exactly_its_tests(variant: str, tmp_path: Path) -> None:
    source, lost = WRONG_SCAN[variant]
    result = grade_notebook(write(minimal_notebook(scan=source), tmp_path / "sub.ipynb"))
    assert failed(result) == lost
    points = {"test_points_frame": 2, "test_points_skip_invalid": 2}
    assert result.by_exercise()["scan_to_points"] == (6 - sum(points.get(t, 1) for t in lost), 6)
    assert result.by_exercise()["wrap_angle"] == (4, 4)
    for t in result.tests:  # short reasons that show one case, never the inputs in bulk
        assert len(t.message) <= 300 and "\n" not in t.message


CORRECT_ALTERNATIVES = {
    "wrap_floor": minimal_notebook(
        wrap="""
        def wrap_angle(angle):
            a = np.asarray(angle, dtype=float)
            w = a - 2 * np.pi * np.floor((a + np.pi) / (2 * np.pi))
            return float(w) if w.ndim == 0 else w
        """
    ),
    "scan_loop": minimal_notebook(
        scan="""
        def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):
            c, s = np.cos(pose[2]), np.sin(pose[2])
            points = []
            for i, r in enumerate(ranges):
                if np.isfinite(r) and range_min <= r <= range_max:
                    b = angle_min + i * angle_increment
                    px, py = r * np.cos(b), r * np.sin(b)
                    points.append((pose[0] + c * px - s * py, pose[1] + s * px + c * py))
            return np.array(points, dtype=float).reshape(-1, 2)
        """
    ),
}


@pytest.mark.parametrize("name", sorted(CORRECT_ALTERNATIVES))
def test_c_other_correct_answers_score_full_marks(name: str, tmp_path: Path) -> None:
    result = grade_notebook(write(CORRECT_ALTERNATIVES[name], tmp_path / "sub.ipynb"))
    assert failed(result) == set(), [t.message for t in result.tests if not t.passed]


# ----------------------------------------------------------------------------- (d) points
def test_d_hidden_points_equal_the_catalogue(solved_result: GradeResult) -> None:
    catalogue = {e.name: e.points for e in exercises_in("00_robot_world")}
    assert hidden_points("00_robot_world") == catalogue
    assert {k: top for k, (_, top) in solved_result.by_exercise().items()} == catalogue


def test_d_grading_refuses_hidden_tests_that_do_not_add_up(tmp_path: Path) -> None:
    hidden = tmp_path / "hidden"
    hidden.mkdir()
    (hidden / "test_00_robot_world.py").write_text(
        textwrap.dedent(
            """
            import pytest

            @pytest.mark.exercise("wrap_angle")
            @pytest.mark.points(3)
            def test_too_few_points(student):
                assert student.wrap_angle(0.0) == 0.0
            """
        )
    )
    nb = write(minimal_notebook(), tmp_path / "sub.ipynb")
    with pytest.raises(GradingError, match="catalogue"):
        grade_notebook(nb, hidden_dir=hidden)
    (hidden / "test_00_robot_world.py").write_text("def test_unmarked(student):\n    pass\n")
    with pytest.raises(GradingError, match="points"):
        grade_notebook(nb, hidden_dir=hidden)


def test_d_inner_pytest_rewrites_asserts_and_ignores_outer_config(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Were --doctest-modules (pyproject's addopts, or PYTEST_ADDOPTS) to leak into the inner
    # run, the doctest below would be an unmarked test, and grading would refuse to run.
    monkeypatch.setenv("PYTEST_ADDOPTS", "--doctest-modules -x")
    hidden = tmp_path / "hidden"
    hidden.mkdir()
    (hidden / "test_00_robot_world.py").write_text(
        textwrap.dedent(
            """
            '''Hidden tests.

            >>> 1 / 0
            '''
            import pytest

            @pytest.mark.exercise("wrap_angle")
            @pytest.mark.points(4)
            def test_bare_assert(student):
                assert student.wrap_angle(0.5) == 2.5

            @pytest.mark.exercise("scan_to_points")
            @pytest.mark.points(6)
            def test_passes(student):
                pass
            """
        )
    )
    result = grade_notebook(write(minimal_notebook(), tmp_path / "s.ipynb"), hidden_dir=hidden)
    (outcome,) = [t for t in result.tests if not t.passed]
    assert outcome.message == "assert 0.5 == 2.5"
    assert (result.total, result.max_total) == (6, 10)


# ----------------------------------------------------------------------------- (e), (f) layout
def test_e_moved_exercise_cell_and_helper_cell_grade_full_marks(tmp_path: Path) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell("# my submission"),
        code_cell("import numpy as np"),
        code_cell(
            """
            def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):
                r = np.asarray(ranges, dtype=float)
                keep = valid_mask(r, range_min, range_max)
                beams = angle_min + angle_increment * np.flatnonzero(keep)
                return to_world(pose, r[keep], beams)
            """,
            "scan_to_points",
        ),
        code_cell("print(wrap_angle(4.0))"),  # used before it is defined: a NameError
        code_cell(
            """
            def valid_mask(r, lo, hi):
                with np.errstate(invalid="ignore"):
                    return np.isfinite(r) & (r >= lo) & (r <= hi)


            def to_world(pose, r, beams):
                x, y, theta = np.asarray(pose, dtype=float)
                a = theta + beams
                return np.column_stack([x + r * np.cos(a), y + r * np.sin(a)])
            """
        ),
        code_cell(REF_WRAP, "wrap_angle"),  # moved to the very end
    ]
    result = grade_notebook(write(nb, tmp_path / "renamed by the student.ipynb"))
    assert result.notebook == "00_robot_world"
    assert (result.total, result.max_total) == (10, 10)
    assert [(e.index, e.exc_type) for e in result.cell_errors] == [(3, "NameError")]


def test_f_a_raising_cell_is_recorded_and_the_rest_still_grades(tmp_path: Path) -> None:
    nb = minimal_notebook(before=(code_cell("x = 1\nraise RuntimeError('boom')"),))
    result = grade_notebook(write(nb, tmp_path / "00_robot_world.ipynb"))
    assert (result.total, result.max_total) == (10, 10)
    assert result.cell_errors == [CellError(1, "RuntimeError", "boom", line=2)]


def test_f_a_broken_helper_fails_only_what_depends_on_it(tmp_path: Path) -> None:
    scan = "def scan_to_points(*args):\n    return helper(*args)"
    nb = minimal_notebook(scan=scan, after=(code_cell("def helper(*args)\n    return 1"),))
    result = grade_notebook(write(nb, tmp_path / "00_robot_world.ipynb"))
    assert result.by_exercise() == {"wrap_angle": (4, 4), "scan_to_points": (0, 6)}
    assert [(e.index, e.exc_type, e.line) for e in result.cell_errors] == [(3, "SyntaxError", 1)]
    messages = {t.message for t in result.tests if not t.passed}
    assert messages == {
        "scan_to_points raised NameError: name 'helper' is not defined (cell 2, line 2)"
    }


def test_f_missing_function_and_student_exceptions_give_clear_reasons(tmp_path: Path) -> None:
    nb = minimal_notebook(wrap="def wrap_angle(angle):\n    raise ValueError('no angles today')")
    del nb.cells[2]  # no scan_to_points at all
    result = grade_notebook(write(nb, tmp_path / "00_robot_world.ipynb"))
    reasons = {t.exercise: t.message for t in result.tests}
    assert reasons == {
        "wrap_angle": "wrap_angle raised ValueError: no angles today (cell 1, line 2)",
        "scan_to_points": "the notebook defines no function named scan_to_points",
    }
    assert result.total == 0


def test_grading_is_deterministic_and_does_not_leak_between_runs(tmp_path: Path) -> None:
    wrong = write(minimal_notebook(wrap=WRONG_WRAP["degrees"][0]), tmp_path / "a.ipynb")
    right = write(minimal_notebook(), tmp_path / "b.ipynb")
    first, second, third = grade_notebook(wrong), grade_notebook(right), grade_notebook(wrong)
    assert first == third
    assert first.to_dict() == third.to_dict()
    assert (first.total, second.total) == (6, 10)


# ----------------------------------------------------------------------------- (g) magics
def test_g_magics_and_shell_escapes_do_not_run(tmp_path: Path) -> None:
    markers = [tmp_path / f"marker-{i}-{os.getpid()}" for i in range(4)]
    nb = minimal_notebook(
        before=(
            code_cell(f"%matplotlib inline\n!touch {markers[0]}\nfiles = !ls\nx = 1"),
            code_cell(f"%%bash\ntouch {markers[1]}"),
            code_cell(f"if True:\n    !touch {markers[2]}\n    y = 2\nnp.mean?"),
            code_cell(f"%%time\nz = 3\n!touch {markers[3]} \\\n  more"),
        )
    )
    result = grade_notebook(write(nb, tmp_path / "00_robot_world.ipynb"))
    assert [m for m in markers if m.exists()] == []
    assert result.cell_errors == []
    assert result.total == 10
    run = run_notebook(nb)
    assert (run.namespace["x"], run.namespace["y"], run.namespace["z"]) == (1, 2, 3)
    assert run.namespace["files"] is None


def test_g_code_of_keeps_line_numbers_and_leaves_python_alone() -> None:
    source = "%time t = 4\nfor i in range(2):\n    !echo $i\n    pass\nx = (1\n  % 2)\n%ls"
    out = code_of(source)
    assert len(out.splitlines()) == len(source.splitlines())
    namespace: dict = {}
    exec(compile(out, "<cell>", "exec"), namespace)
    assert (namespace["t"], namespace["x"]) == (4, 1)
    python = "x = (10\n% 3)\ny = (1\n!= 2)"
    assert code_of(python) == python
    assert code_of("%%bash\necho hi\nrm -rf /\n").splitlines()[1:] == ["# echo hi", "# rm -rf /"]


# ----------------------------------------------------------------------------- run_notebook
def test_run_notebook_captures_output_restores_cwd_and_uses_agg(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        code_cell("import os, matplotlib, matplotlib.pyplot as plt"),
        code_cell("print('hello from the notebook')\nopen('here.txt', 'w').write('x')"),
        code_cell("plt.plot([1, 2]); plt.show()\nbackend = matplotlib.get_backend()"),
        code_cell("name = __name__\nanswer = input()"),
    ]
    cwd = os.getcwd()
    run = run_notebook(write(nb, tmp_path / "nb.ipynb"))
    assert os.getcwd() == cwd
    assert (tmp_path / "here.txt").exists()
    assert "hello from the notebook" in run.output
    assert capsys.readouterr().out == ""
    assert run.namespace["backend"].lower() == "agg"
    assert run.namespace["name"] == "__main__"
    assert [(e.index, e.exc_type) for e in run.errors] == [(3, "EOFError")]


# ----------------------------------------------------------------------------- reading, naming
def test_read_notebook_names_the_file_and_what_it_found(tmp_path: Path) -> None:
    bad_json = tmp_path / "a.ipynb"
    bad_json.write_text("{not json")
    latin1 = tmp_path / "b.ipynb"
    latin1.write_bytes('{"cells": [], "nbformat": 4, "x": "é"}'.encode("latin-1"))
    old = tmp_path / "c.ipynb"
    old.write_text(json.dumps({"worksheets": [], "nbformat": 3, "nbformat_minor": 0}))
    other = tmp_path / "d.ipynb"
    other.write_text("[1, 2]")
    for path, found in [
        (bad_json, "not valid JSON"),
        (latin1, "not UTF-8"),
        (old, "nbformat = 3"),
        (other, "JSON list"),
        (tmp_path / "missing.ipynb", "no such file"),
    ]:
        with pytest.raises(NotebookError, match=found) as info:
            read_notebook(path)
        assert str(path) in str(info.value)


def test_exercise_cells_refuse_duplicates_but_grading_tolerates_them(tmp_path: Path) -> None:
    nb = minimal_notebook(after=(code_cell(REF_WRAP, "wrap_angle"),))  # a copied cell
    with pytest.raises(NotebookError, match="cells 1 and 3"):
        exercise_cells(nb)
    assert grade_notebook(write(nb, tmp_path / "x.ipynb")).total == 10


def test_identify_notebook_by_metadata_then_name_then_functions() -> None:
    tagged = minimal_notebook()
    assert identify_notebook(tagged, filename="my homework.ipynb") == "00_robot_world"
    untagged = minimal_notebook()
    for cell in untagged.cells:
        cell.metadata = {}
    assert identify_notebook(untagged, filename="00_robot_world-jdoe.ipynb") == "00_robot_world"
    assert identify_notebook(untagged, filename="final.ipynb") == "00_robot_world"
    empty = nbformat.v4.new_notebook()
    with pytest.raises(NotebookError, match=r"cannot tell which notebook final\.ipynb is"):
        identify_notebook(empty, filename="final.ipynb")


# ----------------------------------------------------------------------------- (h) CLI
def test_h_cli_prints_the_table_and_writes_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(minimal_notebook(wrap=WRONG_WRAP["arctan2"][0]), tmp_path / "sub.ipynb")
    message = "wrap_angle(pi) = 3.141592653589793, expected -3.141592653589793"
    assert grade_main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "✘ test_wrap_boundaries" in out and "✔ test_points_frame" in out
    assert "wrong answer" in out and message not in out  # the default level: --feedback reasons
    assert out.rstrip().splitlines()[-1].split() == ["total", "9", "/", "10"]
    assert grade_main([str(path), "--feedback", "full"]) == 0
    out = capsys.readouterr().out
    assert f"wrong answer: {message}" in out
    assert out.rstrip().splitlines()[-1].split() == ["total", "9", "/", "10"]
    report = tmp_path / "result.json"
    assert grade_main([str(path), "--json", str(report)]) == 0
    data = json.loads(report.read_text())
    assert (data["total"], data["max_total"]) == (9, 10)
    assert data["exercises"]["wrap_angle"] == {"points": 3, "max_points": 4}
    assert len(data["tests"]) == 8


def test_h_cli_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    stub = nbformat.v4.new_notebook()
    stub.cells = [code_cell("def wrap_angle(angle):\n    raise NotImplementedError", "wrap_angle")]
    assert grade_main([str(write(stub, tmp_path / "zero.ipynb"))]) == 0  # a 0 is a grade
    assert capsys.readouterr().out.rstrip().splitlines()[-1].split()[-3:] == ["0", "/", "10"]
    text = tmp_path / "essay.txt"
    text.write_text("my answers are in the email")
    assert grade_main([str(text)]) == 2
    assert str(text) in capsys.readouterr().err
    assert grade_main([]) == 2
    assert grade_main(["a.ipynb", "--bogus"]) == 2


# ----------------------------------------------------------------------------- (i) solve
def test_i_solve_refuses_to_write_into_notebooks(capsys: pytest.CaptureFixture[str]) -> None:
    before = {p.name: p.stat().st_mtime_ns for p in NOTEBOOKS.iterdir()}
    assert solve.main(["--out", str(NOTEBOOKS)]) == 2
    assert "refusing" in capsys.readouterr().err
    assert solve.main(["--out", str(NOTEBOOKS / "solved")]) == 2
    assert {p.name: p.stat().st_mtime_ns for p in NOTEBOOKS.iterdir()} == before


def test_i_solve_writes_a_complete_stripped_lecture_set(tmp_path: Path) -> None:
    out = tmp_path / "solved"
    assert solve.main(["--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        p.name for p in NOTEBOOKS.glob("*.ipynb")
    )
    nb = read_notebook(out / STUB.name)
    assert "raise NotImplementedError" not in exercise_cells(nb)["wrap_angle"].source
    assert_stripped_but_check_cells(nb)
    fn = run_notebook(minimal_notebook(wrap=exercise_cells(nb)["wrap_angle"].source)).namespace
    assert fn["wrap_angle"](np.pi) == -np.pi
