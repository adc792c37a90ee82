"""Grading benchmarks: the grader's own cost per submission, and a whole class.

* ``grade.overhead_s``: grading one complete submission (the solved notebooks 00-04, built by
  :func:`autograder.solve.solve_notebook`) through the jail as a class is graded (one sandbox
  for the submission, :class:`autograder.jail.JailHost`, a fresh worker per notebook), minus
  the time the notebooks' own code needs: each notebook's code cells run top to bottom in a
  fresh Python interpreter (a plain ``exec`` of each cell, matplotlib headless: what a fresh
  kernel pays, imports included, without the kernel's own start-up), in the same run. Median over
  ``LABKIT_BENCH_GRADE_REPEAT`` repetitions (default 3); the grading and own times are
  recorded too (``grade.submission_s``, ``grade.own_code_s``), and the own time of the same
  cells re-run in a warm process where everything is imported already
  (``grade.own_code_warm_s``, for comparison: the first version of this benchmark subtracted
  that, which counted the notebooks' own imports as the grader's overhead).
  Target: at most 3 s. What it measures: the sandbox's start-up, the jail's worker, the
  boundary and the hidden tests (with the student functions' work in them). It can be
  negative: the submission's sandbox imports the kit once, the fresh interpreters once per
  notebook. Against the warm run (``grade.submission_s - grade.own_code_warm_s``) it is the
  grader's cost with every import counted against it.
* ``grade.class_s``: the example class (``data/example_class``) duplicated to N students,
  graded by :func:`autograder.batch.grade_class` with ``jobs=2`` and the limits of
  ``make grade``; target at most 600 s for 100 students; ``grade.class_students_per_min``.
  N is ``LABKIT_BENCH_CLASS_STUDENTS`` (or ``--students``), default **24** so that ``make
  bench`` stays within minutes: ``grade.class_s`` is then extrapolated to 100 students from
  the measured rate (printed as such); set 100 for the real figure.

Run alone: ``python -m benchmarks.bench_grade [--students N] [--repeat R]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks._common import record

REPO = Path(__file__).resolve().parents[1]
CLASS_DIR = REPO / "data" / "example_class"
NOTEBOOKS = REPO / "notebooks"


def _env_int(name: str, default: int) -> int:
    text = os.environ.get(name, "")
    if not text:
        return default
    value = int(text)
    if value < 1:
        raise ValueError(f"{name} must be an integer >= 1, found {text!r}")
    return value


def _solved() -> list[tuple[str, object]]:
    from autograder.grade import identify_notebook
    from autograder.notebook import read_notebook
    from autograder.solve import solve_notebook

    out = []
    for path in sorted(NOTEBOOKS.glob("0[0-4]_*.ipynb")):
        nb = solve_notebook(read_notebook(path))
        out.append((identify_notebook(nb, filename=path.name), nb))
    return out


_FRESH_RUNNER = """
import json, sys
import matplotlib
matplotlib.use("Agg")
namespace = {"__name__": "__main__", "display": lambda *a, **k: None}
for source in json.load(open(sys.argv[1])):
    exec(compile(source, "<cell>", "exec"), namespace)
"""


def _own_code_seconds(solved: list, workdir: Path) -> float:
    """Each notebook's cells in a fresh interpreter, as a fresh kernel would run them."""
    import json
    import subprocess
    import sys

    from autograder.grade import notebook_cells

    total = 0.0
    for name, nb in solved:
        cells = workdir / f"{name}.cells.json"
        cells.write_text(json.dumps([source for _, source in notebook_cells(nb)]))
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-c", _FRESH_RUNNER, str(cells)],
            cwd=workdir,
            env={**os.environ, "MPLBACKEND": "Agg"},
            check=True,
            capture_output=True,
        )
        total += time.perf_counter() - start
    return total


def _own_code_warm_seconds(solved: list, workdir: Path) -> float:
    """The same cells in this process, everything already imported."""
    from autograder.notebook import run_notebook

    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        for _, nb in solved:
            run_notebook(nb, cwd=workdir)
    return time.perf_counter() - start


def _grading_seconds(solved: list) -> float:
    """The submission graded as ``grade_class`` grades a student: one sandbox, a worker each."""
    from autograder.grade import Prepared, grade_jailed, notebook_cells
    from autograder.jail import JailHost

    start = time.perf_counter()
    with JailHost() as host:
        for name, nb in solved:
            result = grade_jailed(Prepared(nb, name, notebook_cells(nb)), host=host)
            assert result.total == result.max_total, f"{name}: the solved notebook lost points"
    return time.perf_counter() - start


def bench_overhead(repeat: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    solved = _solved()
    with tempfile.TemporaryDirectory(prefix="labkit-bench-") as tmp:
        _own_code_warm_seconds(solved, Path(tmp))  # warm-up: imports, font cache
        grading, own, warm = [], [], []
        for _ in range(repeat):
            grading.append(_grading_seconds(solved))
            own.append(_own_code_seconds(solved, Path(tmp)))
            warm.append(_own_code_warm_seconds(solved, Path(tmp)))
    overhead = [g - o for g, o in zip(grading, own, strict=True)]
    record("grade.submission_s", statistics.median(grading), "s")
    record("grade.own_code_s", statistics.median(own), "s")
    record("grade.own_code_warm_s", statistics.median(warm), "s")
    record("grade.overhead_s", statistics.median(overhead), "s", "<= 3 s")


def duplicate_class(n: int, dest: Path) -> Path:
    """``n`` students: the example class's folders copied round-robin, ``dest``."""
    originals = sorted(p for p in CLASS_DIR.glob("student_*") if p.is_dir())
    if not originals:
        raise FileNotFoundError(f"no student folders in {CLASS_DIR}")
    dest.mkdir(parents=True)
    for i in range(n):
        src = originals[i % len(originals)]
        shutil.copytree(src, dest / f"{src.name}_copy{i // len(originals):02d}")
    return dest


def bench_class(students: int) -> None:
    from autograder.batch import grade_class
    from autograder.jail import Limits

    limits = Limits(call_timeout=5.0, cell_timeout=10.0)  # as in `make grade`
    with tempfile.TemporaryDirectory(prefix="labkit-bench-class-") as tmp:
        submissions = duplicate_class(students, Path(tmp) / "class")
        start = time.perf_counter()
        summary = grade_class(submissions, Path(tmp) / "out", jobs=2, limits=limits)
        seconds = time.perf_counter() - start
    assert summary["graded"] == students, summary["not_graded"]
    rate = students / seconds * 60.0
    record("grade.class_students_per_min", rate, "students/min")
    if students == 100:
        record("grade.class_s", seconds, "s", "<= 600 s for 100 students, jobs 2")
    else:
        print(f"grade.class ({students} students)    {seconds:12.1f} s measured")
        record(
            "grade.class_s",
            100 / rate * 60.0,
            "s",
            f"<= 600 s; extrapolated to 100 from {students} students",
        )


def main(students: int | None = None, repeat: int | None = None) -> None:
    bench_overhead(repeat or _env_int("LABKIT_BENCH_GRADE_REPEAT", 3))
    bench_class(students or _env_int("LABKIT_BENCH_CLASS_STUDENTS", 24))


if __name__ == "__main__":
    from benchmarks._common import single_core

    single_core()
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_grade")
    parser.add_argument("--students", type=int, default=None, help="class size (24)")
    parser.add_argument("--repeat", type=int, default=None, help="overhead repetitions (3)")
    ns = parser.parse_args()
    main(ns.students, ns.repeat)
