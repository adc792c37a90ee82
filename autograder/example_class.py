"""The example class: fifteen anonymised submissions that show an instructor the whole grader.

``python -m autograder.example_class [--out data/example_class]`` writes one folder per student
(``student_01`` ... ``student_15``) and a ``README.md`` telling each one's story; ``make grade``
grades them. The notebooks are built from the committed stubs and :mod:`solutions` (solved with
:func:`autograder.solve.solve_notebook`), then edited the way students get things wrong: stubs
left in, typical mistakes (degrees in ``wrap_angle``, ``round`` instead of ``floor``, the seed
lab's bugs from DESIGN.md), a notebook that raises at top level and calls ``os._exit``, one that
loops forever in a graded function, one renamed and stripped of its cell tags. Outputs are
stripped and cell ids fixed, so the output is deterministic (same sources, same bytes) and
small.

:data:`DESIGN` is the class as designed: for every submitted notebook, which exercises are
right (full marks), which earn nothing (stubs, crashes) and which are wrong (fewer than full
marks). ``tests/autograder/test_example_class.py`` grades the class and compares with it.
Mostly notebooks 00-02 (fast), two students with 03/04, three with 05 (one right, two with
the typical mistakes of its scan model and of KLD's bin count).

One file of some 560 lines, over the kit's 500: three fifths of it are the class itself, the
students' wrong answers as source text and :data:`DESIGN`, which read best next to each other;
the builder is the last hundred lines.
"""

from __future__ import annotations

import argparse
import copy
import inspect
import re
import shutil
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from autograder.manifest import REPO
from autograder.notebook import exercise_cells, read_notebook
from autograder.plugin import solutions_module
from autograder.solve import solve_notebook, strip_outputs
from labkit.exercises import METADATA_KEY, exercises_in, get_exercise

__all__ = ["DEFAULT_OUT", "DESIGN", "Student", "Upload", "build_class", "expected_points", "main"]

DEFAULT_OUT = REPO / "data" / "example_class"
NOTEBOOKS = REPO / "notebooks"

FULL, ZERO, LESS = "full", "zero", "less"
"""Designed outcomes of an exercise: full marks, 0 points, fewer than full marks."""

Edit = Callable[[nbformat.NotebookNode], None]


@dataclass(frozen=True)
class Upload:
    """One file a student submitted: a notebook of the kit, solved, then edited.

    Attributes
    ----------
    notebook : str
        Which of the kit's notebooks it was built from.
    filename : str
        The name it is submitted under (default ``<notebook>.ipynb``).
    edits : tuple of callables
        Applied in order to the solved notebook.
    wrong : dict
        Exercise name -> :data:`ZERO` or :data:`LESS`; every other exercise is :data:`FULL`.
    """

    notebook: str
    filename: str = ""
    edits: tuple[Edit, ...] = ()
    wrong: dict[str, str] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The file name it is submitted under."""
        return self.filename or f"{self.notebook}.ipynb"


@dataclass(frozen=True)
class Student:
    """One student of the class: their uploads and a sentence for the README."""

    story: str
    uploads: tuple[Upload, ...]


# ----------------------------------------------------------------------------- the edits
def _cell(nb: nbformat.NotebookNode, exercise: str) -> nbformat.NotebookNode:
    cells = exercise_cells(nb)
    if exercise not in cells:
        raise LookupError(f"the notebook has no exercise cell {exercise!r}")
    return cells[exercise]


def replace(exercise: str, source: str) -> Edit:
    """The student's own (wrong) version of an exercise."""

    def edit(nb: nbformat.NotebookNode) -> None:
        _cell(nb, exercise).source = inspect.cleandoc(source)

    return edit


def mutate(exercise: str, old: str, new: str) -> Edit:
    """The reference solution with one change (``old`` must occur in it: fails loudly)."""

    def edit(nb: nbformat.NotebookNode) -> None:
        cell = _cell(nb, exercise)
        if old not in cell.source:
            raise LookupError(f"{exercise}: {old!r} is not in the reference solution any more")
        cell.source = cell.source.replace(old, new)

    return edit


def stub(exercise: str) -> Edit:
    """The exercise left as handed out (``raise NotImplementedError``)."""

    def edit(nb: nbformat.NotebookNode) -> None:
        original = read_notebook(NOTEBOOKS / f"{get_exercise(exercise).notebook}.ipynb")
        _cell(nb, exercise).source = _cell(original, exercise).source

    return edit


def insert_after(exercise: str | None, source: str, cell_id: str) -> Edit:
    """A code cell of the student's after an exercise cell (``None``: at the very end)."""

    def edit(nb: nbformat.NotebookNode) -> None:
        cell = nbformat.v4.new_code_cell(inspect.cleandoc(source))
        cell.id = cell_id
        at = len(nb.cells) if exercise is None else nb.cells.index(_cell(nb, exercise)) + 1
        nb.cells.insert(at, cell)

    return edit


def untag(nb: nbformat.NotebookNode) -> None:
    """Drop every cell's labkit metadata (a notebook copied into a fresh file, say)."""
    for cell in nb.cells:
        cell.get("metadata", {}).pop(METADATA_KEY, None)


# ----------------------------------------------------------------------------- the class
WRAP_DEGREES = """
    def wrap_angle(angle):
        # wrap to [-180, 180): the robot's headings are in degrees, aren't they?
        return (np.asarray(angle, dtype=float) + 180.0) % 360.0 - 180.0
"""
W2C_ROUND = """
    def world_to_cell(points, origin, resolution):
        p = np.asarray(points, dtype=float)
        o = np.asarray(origin, dtype=float)
        return np.round((p - o) / resolution).astype(np.int64)  # round, not floor
"""
BRES_RIGHT_ONLY = """
    def bresenham(x0, y0, x1, y1):
        # steps x up until it reaches x1: never ends when the line goes left
        dx, dy = x1 - x0, y1 - y0
        cells = [(x0, y0)]
        x, y, err = x0, y0, 0.0
        slope = dy / dx if dx else 0.0
        while x != x1:
            x += 1
            err += slope
            cells.append((x, y0 + int(round(err))))
        return np.array(cells, dtype=np.int64).reshape(-1, 2)
"""
EXIT_IN_TRAVERSAL = """
    import os


    def grid_traversal(start, end, origin, resolution):
        os._exit(0)  # "it hangs, so I quit the kernel here"
"""
LOGODDS_NAIVE = """
    def logodds_to_prob(logodds):
        e = np.exp(np.asarray(logodds, dtype=float))
        return e / (1.0 + e)  # inf / inf for large log-odds
"""
ISM_ALL_FREE = """
    def inverse_sensor_model(ray_cells, hit, l_occ, l_free):
        # like the seed lab's uncleared beam vectors: the hit cell is updated as free as well
        n = np.asarray(ray_cells).reshape(-1, 2).shape[0]
        return np.full(n, float(l_free))
"""
IPS_SEED = """
    def ips_likelihood(particles, ips_pose, sigma_xy, sigma_yaw):
        # the seed lab's weight 1 / (|dtheta| + d): not a likelihood, and 1/0 when perfect
        p = np.asarray(particles, dtype=float)
        z = np.asarray(ips_pose, dtype=float)
        d = np.hypot(p[:, 0] - z[0], p[:, 1] - z[1])
        return np.log(1.0 / (np.abs(p[:, 2] - z[2]) + d))
"""

N00, N01, N02 = "00_robot_world", "01_grids_and_bresenham", "02_occupancy_mapping"
N03, N04, N05 = "03_motion_models", "04_particle_filter", "05_lidar_localization"

SCAN_BY_BEAMS = """
    from labkit.localization import beam_indices
    from labkit.scan import ScanGeometry


    def scan_log_likelihood(particles, ranges, geometry, laser_pose, field, grid, params):
        kinds = {"geometry": (geometry, ScanGeometry), "grid": (grid, GridSpec),
                 "params": (params, MCLParams)}
        for name, (value, kind) in kinds.items():
            if not isinstance(value, kind):
                raise ValueError(f"{name} should be a {kind.__name__}, got {type(value).__name__}")
        p = np.asarray(particles, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.isfinite(p).all():
            raise ValueError(f"particles should be a finite (N, 3) array, got shape {p.shape}")
        z = np.asarray(ranges, dtype=float)
        if z.shape != (geometry.n_beams,):
            raise ValueError(f"ranges should have shape ({geometry.n_beams},), got {z.shape}")
        lp = np.asarray(laser_pose, dtype=float)
        if lp.shape != (3,) or not np.isfinite(lp).all():
            raise ValueError(f"laser_pose should be a finite (x, y, theta), got {laser_pose!r}")
        f = np.asarray(field, dtype=float)
        if f.shape != grid.shape or not np.isfinite(f).all() or (f < 0).any():
            raise ValueError(f"field should be distances >= 0 of shape {grid.shape}, got {f.shape}")

        lx, ly, lth = lp
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        angles = geometry.angles()
        sigma, z_max = params.sigma_hit, geometry.range_max
        log_l = np.zeros(len(p))
        for k in beam_indices(geometry.n_beams, params.max_beams):
            if not (np.isfinite(z[k]) and geometry.range_min <= z[k] < z_max):
                continue  # max range, nan or inf: nothing was hit
            # where the beam ends, in the robot frame, then in the world for every particle
            bx = lx + z[k] * np.cos(lth + angles[k])
            by = ly + z[k] * np.sin(lth + angles[k])
            ix = np.floor((p[:, 0] + c * bx - s * by - grid.origin_x) / grid.resolution)
            iy = np.floor((p[:, 1] + s * bx + c * by - grid.origin_y) / grid.resolution)
            ix, iy = ix.astype(int), iy.astype(int)
            on_map = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
            d = np.full(len(p), params.max_dist)
            d[on_map] = f[iy[on_map], ix[on_map]]
            gauss = np.exp(-(d**2) / (2 * sigma**2)) / (sigma * np.sqrt(2 * np.pi))
            log_l += np.log(params.z_hit * gauss + params.z_rand / z_max)
        return params.likelihood_power * log_l
"""
"""A student's scan model, right: a loop over the beams, each vectorised over the particles."""


def variant(source: str, *changes: tuple[str, str]) -> str:
    """``source`` with each ``(old, new)`` replaced (``old`` must occur in it: fails loudly)."""
    for old, new in changes:
        if old not in source:
            raise LookupError(f"{old!r} is not in the student's source")
        source = source.replace(old, new)
    return source


SCAN_PRODUCT_MAX_RANGE = variant(
    SCAN_BY_BEAMS,
    ("geometry.range_min <= z[k] < z_max", "geometry.range_min <= z[k] <= z_max"),
    ("  # max range, nan or inf: nothing was hit", "  # nan, inf or too short"),
    ("log_l = np.zeros(len(p))", "like = np.ones(len(p))  # p(z | x) = product of the beams"),
    ("log_l += np.log(", "like *= ("),
    ("params.likelihood_power * log_l", "params.likelihood_power * np.log(like)"),
)
"""The beams multiplied in probability space, one log at the end (60 beams far from any wall
underflow to 0: log 0 = -inf), and max-range readings (``r == range_max``) scored as hits."""
SCAN_SIGMA_NO_MOUNT = variant(
    SCAN_BY_BEAMS,
    ("(2 * sigma**2)", "(2 * sigma)"),
    ("bx = lx + z[k] * np.cos(lth + angles[k])", "bx = z[k] * np.cos(angles[k])"),
    ("by = ly + z[k] * np.sin(lth + angles[k])", "by = z[k] * np.sin(angles[k])"),
)
"""Sigma where sigma squared goes in the Gaussian, and the laser's mounting offset forgotten:
every beam leaves the robot's centre."""
KLD_BINS_PARTICLES = """
    def kld_bin_count(particles, bin_size):
        p = np.asarray(particles, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.isfinite(p).all():
            raise ValueError(f"particles should be a finite (N, 3) array, got shape {p.shape}")
        size = np.asarray(bin_size, dtype=float)
        if size.shape != (3,) or not np.isfinite(size).all() or (size <= 0).any():
            raise ValueError(f"bin_size should be 3 finite numbers > 0, got {bin_size!r}")
        bins = np.floor(p / size).astype(int)  # the bin of every particle
        return len(bins)  # k, the number of bins
"""

DESIGN: dict[str, Student] = {
    "student_01": Student(
        "Complete: notebooks 00, 01 and 02, every exercise right (full marks).",
        (Upload(N00), Upload(N01), Upload(N02)),
    ),
    "student_02": Student(
        "Complete and ahead of the class: notebooks 01, 03 and 04, every exercise right.",
        (Upload(N01), Upload(N03), Upload(N04)),
    ),
    "student_03": Student(
        "Partial: notebook 01 with bresenham and the bonus grid_traversal still stubs.",
        (
            Upload(
                N01,
                edits=(stub("bresenham"), stub("grid_traversal")),
                wrong={"bresenham": ZERO, "grid_traversal": ZERO},
            ),
        ),
    ),
    "student_04": Student(
        "Typical mistake: wrap_angle in degrees (notebook 00); scan_to_points right.",
        (Upload(N00, edits=(replace("wrap_angle", WRAP_DEGREES),), wrong={"wrap_angle": LESS}),),
    ),
    "student_05": Student(
        "Typical mistake: world_to_cell rounds instead of flooring (notebook 01).",
        (Upload(N01, edits=(replace("world_to_cell", W2C_ROUND),), wrong={"world_to_cell": LESS}),),
    ),
    "student_06": Student(
        "The seed lab's bugs: a noise generator re-created every step and abs(dist) "
        "(notebook 03), the weight 1 / (|dtheta| + d) (notebook 04).",
        (
            Upload(
                N03,
                edits=(
                    mutate(
                        "sample_motion_velocity",
                        "z = rng.standard_normal(",
                        "z = np.random.default_rng(0).standard_normal(",
                    ),
                    mutate("sample_motion_odometry", "    if bx < 0.0:", "    if False:"),
                ),
                wrong={"sample_motion_velocity": LESS, "sample_motion_odometry": LESS},
            ),
            Upload(
                N04,
                edits=(replace("ips_likelihood", IPS_SEED),),
                wrong={"ips_likelihood": LESS},
            ),
        ),
    ),
    "student_07": Student(
        "Crashes: notebook 01 raises at top level, ends with os._exit(0), and its "
        "grid_traversal calls os._exit; only grid_traversal loses its points.",
        (
            Upload(
                N01,
                edits=(
                    insert_after(
                        "world_to_cell",
                        'raise RuntimeError("my plot helper is not done yet")',
                        "student-07-raise",
                    ),
                    replace("grid_traversal", EXIT_IN_TRAVERSAL),
                    insert_after(None, "import os\n\nos._exit(0)", "student-07-exit"),
                ),
                wrong={"grid_traversal": ZERO},
            ),
        ),
    ),
    "student_08": Student(
        "Loops forever: notebook 01's bresenham never returns when a line goes left "
        "(its calls are stopped at the time limit).",
        (Upload(N01, edits=(replace("bresenham", BRES_RIGHT_ONLY),), wrong={"bresenham": LESS}),),
    ),
    "student_09": Student(
        "Renamed file: notebook 02 saved as 'lab2 final (1).ipynb' without its cell tags "
        "(identified by the functions it defines); every exercise right.",
        (Upload(N02, filename="lab2 final (1).ipynb", edits=(untag,)),),
    ),
    "student_10": Student(
        "The seed lab's log-odds clamp at +-50 in integrate_scan, and an overflowing "
        "logodds_to_prob (notebook 02).",
        (
            Upload(
                N02,
                edits=(
                    mutate(
                        "integrate_scan",
                        "np.clip(out, params.l_min, params.l_max, out=out)",
                        "np.clip(out, -50.0, 50.0, out=out)",
                    ),
                    replace("logodds_to_prob", LOGODDS_NAIVE),
                ),
                wrong={"integrate_scan": LESS, "logodds_to_prob": LESS},
            ),
        ),
    ),
    "student_11": Student(
        "Submitted notebook 01 untouched, as handed out (0 points).",
        (
            Upload(
                N01,
                edits=tuple(stub(e.name) for e in exercises_in(N01)),
                wrong={e.name: ZERO for e in exercises_in(N01)},
            ),
        ),
    ),
    "student_12": Student(
        "The seed lab's beams that update their hit cells as free (inverse_sensor_model, "
        "notebook 02); notebook 01 right.",
        (
            Upload(N01),
            Upload(
                N02,
                edits=(replace("inverse_sensor_model", ISM_ALL_FREE),),
                wrong={"inverse_sensor_model": LESS},
            ),
        ),
    ),
    "student_13": Student(
        "Complete: notebook 05 (lidar MCL), every exercise right; its carry-over cells hold "
        "the reference versions of notebooks 00, 02, 03 and 04's functions.",
        (Upload(N05),),
    ),
    "student_14": Student(
        "Typical mistakes in notebook 05's scan_log_likelihood: the beams' likelihoods "
        "multiplied in probability space before the log (60 far beams underflow to 0, log 0 = "
        "-inf), and max-range readings scored as hits; mcl_step right (error carried forward: "
        "the step is graded with the reference's helpers).",
        (
            Upload(
                N05,
                edits=(replace("scan_log_likelihood", SCAN_PRODUCT_MAX_RANGE),),
                wrong={"scan_log_likelihood": LESS},
            ),
        ),
    ),
    "student_15": Student(
        "Typical mistakes in notebook 05: sigma where sigma squared goes in the beam "
        "likelihood and the laser's mounting offset forgotten (scan_log_likelihood), KLD's "
        "bins counted over the particles instead of the occupied bins (kld_bin_count); "
        "mcl_step right (error carried forward).",
        (
            Upload(
                N05,
                edits=(
                    replace("scan_log_likelihood", SCAN_SIGMA_NO_MOUNT),
                    replace("kld_bin_count", KLD_BINS_PARTICLES),
                ),
                wrong={"scan_log_likelihood": LESS, "kld_bin_count": LESS},
            ),
        ),
    ),
}
"""The example class as designed (see the module docs)."""


def expected_points(student: Student) -> dict[str, tuple[float, float]]:
    """``{exercise: (low, high)}``: the points each exercise of the kit may earn, as designed.

    Exercises of notebooks not submitted, stubs and crashes: ``(0, 0)``; right ones: their
    catalogue points; wrong ones: from 0 to just under their points (at least one hidden test
    fails; partial credit is allowed).
    """
    out: dict[str, tuple[float, float]] = {}
    for nb in dict.fromkeys(e.notebook for e in _catalogue()):
        for e in exercises_in(nb):
            out[e.name] = (0.0, 0.0)
    for upload in student.uploads:
        for e in exercises_in(upload.notebook):
            kind = upload.wrong.get(e.name, FULL)
            top = float(e.points)
            out[e.name] = {FULL: (top, top), ZERO: (0.0, 0.0), LESS: (0.0, top - 1e-9)}[kind]
    return out


def _catalogue() -> list:
    from labkit.exercises import CATALOGUE

    return list(CATALOGUE)


# ----------------------------------------------------------------------------- writing
def build_upload(upload: Upload) -> nbformat.NotebookNode:
    """The notebook of one upload: the stub, solved, edited, outputs stripped."""
    stub_nb = read_notebook(NOTEBOOKS / f"{upload.notebook}.ipynb")
    solved = solve_notebook(stub_nb)
    for cell in solved.cells:  # the solved check cells' expected output: not a student's
        if cell.cell_type == "code":
            cell.source = cell.source.removeprefix("# NBVAL_CHECK_OUTPUT\n")
    for edit in upload.edits:
        edit(solved)
    _own_versions_only(solved, set(upload.wrong))
    solutions_module(upload.notebook)  # fail early if the notebook has no solutions
    return strip_outputs(copy.deepcopy(solved))


def _own_versions_only(nb: nbformat.NotebookNode, names: set[str]) -> None:
    """Rename the reference copies of ``names`` that other solved cells carry as helpers.

    A solved exercise cell holds its reference solution with the module helpers it uses, which
    may include an earlier exercise (``grid_traversal`` calls ``world_to_cell``): left alone,
    that copy would replace the student's own version in the final namespace. Renamed (in that
    cell only) to ``_reference_<name>``, the helper still serves its cell.
    """
    own = exercise_cells(nb)
    for name in names:
        pattern = re.compile(rf"\b{re.escape(name)}\b")
        defines = re.compile(rf"^(async )?def {re.escape(name)}\(", re.MULTILINE)
        for cell in nb.cells:
            if cell is own.get(name) or cell.cell_type != "code":
                continue
            if defines.search(cell.source):
                cell.source = pattern.sub(f"_reference_{name}", cell.source)


def _readme(design: dict[str, Student]) -> str:
    lines = [
        "# The example class",
        "",
        f"{len(design)} anonymised submissions, generated by `python -m autograder.example_class`",
        "from the student notebooks and the reference solutions (do not edit by hand: rerun it).",
        "`make grade` grades them into `build/grades/`.",
        "",
        "| student | files | as designed |",
        "|---|---|---|",
    ]
    for sid, s in design.items():
        files = ", ".join(f"`{u.name}`" for u in s.uploads)
        lines.append(f"| {sid} | {files} | {s.story} |")
    return "\n".join(lines) + "\n"


def build_class(out: str | Path = DEFAULT_OUT, design: dict[str, Student] | None = None) -> Path:
    """Write the example class to ``out`` (its ``student_*`` folders are replaced); ``out``."""
    design = DESIGN if design is None else design
    out = Path(out)
    built = {
        sid: [(u.name, build_upload(u)) for u in s.uploads] for sid, s in design.items()
    }  # everything first: a failing edit leaves the old class in place
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("student_*"):
        if old.is_dir():
            shutil.rmtree(old)
    for sid, uploads in built.items():
        (out / sid).mkdir()
        for name, nb in uploads:
            nbformat.write(nb, out / sid / name)
    (out / "README.md").write_text(_readme(design), encoding="utf-8")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m autograder.example_class [--out DIR]``; the exit code."""
    parser = argparse.ArgumentParser(
        prog="python -m autograder.example_class",
        description="Write the example class of submissions (for make grade).",
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="data/example_class")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        out = build_class(args.out)
    except (LookupError, OSError) as exc:
        print(f"example_class: error: {exc}", file=sys.stderr)
        return 2
    n = sum(len(s.uploads) for s in DESIGN.values())
    print(f"wrote {len(DESIGN)} students, {n} notebooks, to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
