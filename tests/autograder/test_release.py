"""The student release (`make release`): complete, leak-free, safe to rebuild, installable.

One release is built per session (``release``); every test that changes it works on its own copy.

- ``find_leaks`` reports nothing on it, and finds each deliberately planted leak in a copy;
- its ``labkit`` imports nothing of ``solutions``/``autograder`` (static ``ast`` scan);
- ``build_release`` never touches a folder that is not a previous release, nor the repository;
- every notebook's stubs score 0 of a positive total with the real grader;
- it installs in a fresh venv that cannot see the repository, and notebook 00 runs there, top to
  bottom, in a real Jupyter kernel, importing ``labkit`` from the release.
"""

from __future__ import annotations

import ast
import inspect
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import textwrap
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import nbformat
import pytest

import solutions.robot_world as reference
from autograder.leaks import Leak, find_leaks
from autograder.leaks import main as leaks_main
from autograder.release import MARKER, ReleaseError, build_release
from autograder.release import main as release_main

REPO = Path(__file__).resolve().parents[2]
PRIVATE = ("solutions", "autograder")


@pytest.fixture(scope="session")
def release(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A release of the repository, built once (tests must not change it: use ``copy_of``)."""
    return build_release(tmp_path_factory.mktemp("release") / "student")


def copy_of(release: Path, tmp_path: Path) -> Path:
    """A private copy of the release, to plant leaks in or install from."""
    return Path(shutil.copytree(release, tmp_path / "student", symlinks=True))


def tree(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` with its bytes."""
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


# ------------------------------------------------------------------------------- contents


def test_release_holds_the_student_material_and_nothing_else(release: Path) -> None:
    files = set(tree(release))
    top = {Path(f).parts[0] for f in files}
    assert top <= {"notebooks", "labkit", "README.md", "pyproject.toml", "Makefile"} | {
        "requirements.txt",
        ".gitignore",
        MARKER,
    }
    assert {"README.md", "pyproject.toml", "requirements.txt", "Makefile", MARKER} <= files
    notebooks = sorted(p.name for p in (REPO / "notebooks").glob("*.ipynb"))
    assert sorted(f.removeprefix("notebooks/") for f in files if f.startswith("notebooks/")) == (
        notebooks
    )
    expected_labkit = {
        p.relative_to(REPO).as_posix()
        for p in (REPO / "labkit").rglob("*")
        if p.is_file()
        and not any(part == "__pycache__" or part.startswith(".") for part in p.parts)
        and p.suffix not in {".pyc", ".pyo"}
    }
    assert {f for f in files if f.startswith("labkit/")} == expected_labkit
    data_dirs = {"/".join(Path(f).parts[:3]) for f in files if f.startswith("labkit/data/")}
    assert data_dirs == {
        "labkit/data/__init__.py",
        *(f"labkit/data/{d}" for d in ("worlds", "logs", "fixtures", "carmen")),
    }
    assert "labkit/data/carmen/intel-corrected.log.gz" in files
    assert not any(part in PRIVATE for f in files for part in Path(f).parts)
    assert not any(f.endswith((".pyc", ".pyo")) or "__pycache__" in f for f in files)

    for name in notebooks:
        nb = nbformat.read(release / "notebooks" / name, as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert all(c.outputs == [] and c.execution_count is None for c in code), name

    marker = json.loads((release / MARKER).read_text())
    assert marker["format"] == "labkit-release/1"
    assert set(marker["files"]) == files - {MARKER}


def test_student_pyproject_packages_labkit_only(release: Path) -> None:
    ours = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    theirs = tomllib.loads((release / "pyproject.toml").read_text())
    project = theirs["project"]
    assert project["name"] == "labkit"
    assert project["version"] == ours["version"]
    assert project["dependencies"] == ours["dependencies"]
    assert set(project["optional-dependencies"]) == {"lab"}
    assert any(r.startswith("jupyterlab") for r in project["optional-dependencies"]["lab"])
    assert theirs["tool"]["setuptools"]["packages"]["find"]["include"] == ["labkit*"]
    text = (release / "pyproject.toml").read_text()
    assert "solutions" not in text and "autograder" not in text


def test_student_readme_and_makefile(release: Path) -> None:
    readme = (release / "README.md").read_text()
    assert "make lab" in readme and "check(" in readme and "NotImplementedError" in readme
    for name in (p.name for p in (REPO / "notebooks").glob("*.ipynb")):
        assert name in readme
    for word in ("solutions", "autograder", "hidden test", "reference solution"):
        assert word not in readme.lower()
    # points as the notebooks say them: the bonus marked, the plural right, one rule
    assert "`grid_traversal` (bonus, 3 points)" in readme and "`bresenham` (6 points)" in readme
    assert "`prob_to_logodds` (1 point)" in readme and "11 points + 3 bonus" in readme
    assert " pts" not in readme and not re.search(r"(?<![\d.])1 points", readme)
    makefile = (release / "Makefile").read_text()
    assert "pip install --quiet -e '.[lab]'" in makefile
    assert "jupyter lab $(ALLOW_ROOT) $(LAB_ARGS) notebooks/" in makefile
    if shutil.which("make"):  # the Makefile parses and plans what the brief says
        plan = subprocess.run(
            ["make", "-n", "-C", str(release), "lab"], capture_output=True, text=True, check=True
        ).stdout
        assert "-m venv .venv" in plan and "jupyter lab" in plan


# ----------------------------------------------------------------------------------- leaks


def test_clean_release_has_no_leaks(release: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert find_leaks(release) == []
    assert leaks_main([str(release)]) == 0
    assert "no leaks" in capsys.readouterr().out


def _add_cell(release: Path, source: str, cell_type: str = "code") -> None:
    path = release / "notebooks" / "00_robot_world.ipynb"
    nb = nbformat.read(path, as_version=4)
    new = nbformat.v4.new_code_cell if cell_type == "code" else nbformat.v4.new_markdown_cell
    nb.cells.append(new(source))
    nbformat.write(nb, path)


def _append(path: Path, text: str) -> None:
    path.write_text(path.read_text() + "\n\n" + text + "\n")


def _body_lines(fn: Callable[..., object]) -> list[str]:
    """The source lines of a reference function's body after its docstring, indented as is."""
    source = textwrap.dedent(inspect.getsource(fn))
    node = ast.parse(source).body[0]
    assert isinstance(node, ast.FunctionDef)
    return source.splitlines()[node.body[1].lineno - 1 :]


def _plant_solution_module(rel: Path) -> None:
    shutil.copy(REPO / "solutions" / "robot_world.py", rel / "labkit" / "robot_world.py")


def _plant_reference_cell(rel: Path) -> None:
    _add_cell(rel, inspect.getsource(reference.wrap_angle))


def _plant_renamed_body(rel: Path) -> None:
    signature = "def _beam_points(ranges, pose, angle_min, angle_increment, range_min, range_max):"
    _append(
        rel / "labkit" / "grid.py", "\n".join([signature, *_body_lines(reference.scan_to_points)])
    )


def _plant_reformatted_body(rel: Path) -> None:
    node = ast.parse(textwrap.dedent(inspect.getsource(reference.wrap_angle))).body[0]
    assert isinstance(node, ast.FunctionDef)
    node.name = "tidy_angle"
    node.body = node.body[1:]  # no docstring, and ast.unparse's own formatting
    _append(rel / "labkit" / "plotting.py", ast.unparse(node))


def _plant_fragment_in_markdown(rel: Path) -> None:
    lines = textwrap.dedent("\n".join(_body_lines(reference.scan_to_points)[:5]))
    _add_cell(rel, f"A hint:\n\n```python\n{lines}\n```\n", cell_type="markdown")


def _plant_import(rel: Path) -> None:
    _append(rel / "labkit" / "scan.py", "import solutions  # a shortcut")


def _plant_from_import(rel: Path) -> None:
    _add_cell(rel, "from autograder.grade import grade_notebook")


def _plant_bytecode(rel: Path) -> None:
    cache = rel / "labkit" / "__pycache__"
    cache.mkdir()
    (cache / "angles.cpython-311.pyc").write_bytes(b"\x00bytecode")


def _plant_solved_cell(rel: Path) -> None:
    path = rel / "notebooks" / "00_robot_world.ipynb"
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.metadata.get("labkit", {}).get("exercise") == "wrap_angle":
            cell.source = cell.source.replace(
                "raise NotImplementedError", "return (angle + 3.14159) % 6.28318 - 3.14159"
            )
    nbformat.write(nb, path)


def _plant_solutions_folder(rel: Path) -> None:
    (rel / "solutions").mkdir()
    (rel / "solutions" / "notes.txt").write_text("answers later\n")


PLANTS: dict[str, tuple[Callable[[Path], None], str, str]] = {
    # name: (plant, release path expected in a leak, kind expected)
    "solution module under labkit": (
        _plant_solution_module,
        "labkit/robot_world.py",
        "private-path",
    ),
    "solution module content": (_plant_solution_module, "labkit/robot_world.py", "copied-file"),
    "reference wrap_angle in a notebook cell": (
        _plant_reference_cell,
        "notebooks/00_robot_world.ipynb",
        "solution-body",
    ),
    "reference body under another name": (_plant_renamed_body, "labkit/grid.py", "solution-body"),
    "reference body reformatted": (_plant_reformatted_body, "labkit/plotting.py", "solution-body"),
    "reference fragment in markdown": (
        _plant_fragment_in_markdown,
        "notebooks/00_robot_world.ipynb",
        "solution-fragment",
    ),
    "import solutions in labkit": (_plant_import, "labkit/scan.py", "forbidden-import"),
    "from autograder import in a cell": (
        _plant_from_import,
        "notebooks/00_robot_world.ipynb",
        "forbidden-import",
    ),
    "bytecode": (_plant_bytecode, "labkit/__pycache__/angles.cpython-311.pyc", "build-artifact"),
    "solved exercise cell": (
        _plant_solved_cell,
        "notebooks/00_robot_world.ipynb",
        "unstubbed-exercise",
    ),
    "a solutions folder": (_plant_solutions_folder, "solutions", "private-path"),
}


@pytest.mark.parametrize("plant", list(PLANTS), ids=list(PLANTS))
def test_planted_leak_is_found(release: Path, tmp_path: Path, plant: str) -> None:
    act, where, kind = PLANTS[plant]
    copy = copy_of(release, tmp_path)
    act(copy)
    leaks = find_leaks(copy)
    assert Leak in {type(leak) for leak in leaks}
    assert any(leak.path == Path(where) and leak.kind == kind for leak in leaks), (
        f"no {kind} leak at {where}; found: {[str(leak) for leak in leaks]}"
    )
    assert leaks_main([str(copy)]) == 1


def _hidden_tests() -> list[Path]:
    return sorted((REPO / "autograder" / "hidden").glob("test_*.py"))


def test_there_are_hidden_tests_to_plant() -> None:
    assert _hidden_tests(), "autograder/hidden/ has no test_*.py: nothing to check leaks against"


@pytest.mark.parametrize("renamed", [False, True], ids=["same name", "renamed"])
def test_planted_hidden_test_file_is_found(release: Path, tmp_path: Path, renamed: bool) -> None:
    hidden = _hidden_tests()
    assert hidden, "autograder/hidden/ has no test_*.py"
    copy = copy_of(release, tmp_path)
    for path in hidden:
        name = f"extra_cases_{path.stem}.py" if renamed else path.name
        dest = copy / "labkit" / "checks" / name
        shutil.copy(path, dest)
        leaks = [leak for leak in find_leaks(copy) if leak.path == dest.relative_to(copy)]
        kinds = {leak.kind for leak in leaks}
        assert {"copied-file", "hidden-test", "hidden-fragment"} <= kinds, leaks
        assert ("private-path" in kinds) is not renamed, leaks


def test_hidden_test_names_are_found_in_any_text(release: Path, tmp_path: Path) -> None:
    hidden = _hidden_tests()
    assert hidden
    names = [
        n.name
        for n in ast.walk(ast.parse(hidden[0].read_text()))
        if isinstance(n, ast.FunctionDef) and n.name.startswith("test")
    ]
    copy = copy_of(release, tmp_path)
    _add_cell(copy, f"Graded by `{names[0]}`, worth a look.", cell_type="markdown")
    leaks = find_leaks(copy)
    assert any(leak.kind == "hidden-test" and names[0] in leak.detail for leak in leaks), leaks


def test_release_builder_refuses_a_leaking_repository(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    for part in ("labkit", "notebooks", "data", "solutions", "autograder"):
        shutil.copytree(REPO / part, repo / part, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", repo / "pyproject.toml")
    _append(repo / "labkit" / "scan.py", "from solutions.robot_world import wrap_angle")
    out = tmp_path / "out"
    with pytest.raises(ReleaseError, match="forbidden-import"):
        build_release(out, repo)
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["repo"]  # no staging folder left behind


def test_release_labkit_imports_nothing_private(release: Path) -> None:
    found = []
    for path in sorted((release / "labkit").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            found += [f"{path.name}:{node.lineno} {n}" for n in names if n.split(".")[0] in PRIVATE]
    assert found == []


# --------------------------------------------------------------------- where it may write


def test_refuses_a_folder_that_is_not_a_release(tmp_path: Path) -> None:
    out = tmp_path / "student"
    (out / "work").mkdir(parents=True)
    (out / "work" / "mine.ipynb").write_text("{}")
    (out / "notes.txt").write_text("my notes\n")
    before = tree(out)
    with pytest.raises(ReleaseError, match="not a labkit release"):
        build_release(out)
    assert tree(out) == before
    assert release_main(["--out", str(out)]) == 2
    assert tree(out) == before
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ReleaseError, match="not a labkit release"):
        build_release(empty)
    file = tmp_path / "a_file"
    file.write_text("x")
    with pytest.raises(ReleaseError, match="not a folder"):
        build_release(file)
    assert file.read_text() == "x"


@pytest.mark.parametrize(
    "inside", [".", "labkit", "notebooks/student", "solutions", "data/release", ".."]
)
def test_refuses_the_repository_and_its_sources(inside: str) -> None:
    before = sorted(p.name for p in REPO.iterdir())
    with pytest.raises(ReleaseError, match="refusing to write"):
        build_release(REPO / inside)
    assert sorted(p.name for p in REPO.iterdir()) == before


def test_rebuilds_over_a_previous_release(release: Path, tmp_path: Path) -> None:
    out = tmp_path / "dist" / "student"
    first = build_release(out)
    assert first == out.resolve()
    inode = out.stat().st_ino
    second = build_release(out)  # an unchanged previous release is replaced
    assert second == first and out.stat().st_ino != inode
    assert tree(out).keys() == tree(release).keys()
    assert sorted(p.name for p in out.parent.iterdir()) == ["student"]  # no temp folders left

    (out / "notebooks" / "00_robot_world.ipynb").write_text("{}")  # a student's edit
    (out / "my_notes.md").write_text("mine\n")
    with pytest.raises(ReleaseError, match="changed since it was built"):
        build_release(out)
    assert (out / "my_notes.md").read_text() == "mine\n"
    assert (out / "notebooks" / "00_robot_world.ipynb").read_text() == "{}"
    build_release(out, force=True)
    assert not (out / "my_notes.md").exists()
    assert find_leaks(out) == []


# ------------------------------------------------------------------------------ the grader


def test_every_stub_notebook_scores_zero(release: Path) -> None:
    from autograder.grade import grade_notebook  # written alongside; must exist, not skipped

    graded = 0
    for path in sorted((release / "notebooks").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        if not any(c.metadata.get("labkit", {}).get("exercise") for c in nb.cells):
            continue
        result = grade_notebook(path)
        assert result.max_total > 0, path.name
        assert result.total == 0, f"{path.name}: a stub scored {result.total}"
        graded += 1
    assert graded > 0, "no release notebook has exercise cells"


# ---------------------------------------------------------------------- a fresh install

_REPO_ENTRIES = ("labkit", "solutions", "autograder", "__editable__", "__pycache__")

# Each cell is timed: one that waits out most of its timeout and then goes on is the headless
# widget stall (nbclient's lost wake-up, see labkit.demos.display), never a slow cell here.
_RUN_NOTEBOOK = """
import json, sys, time
import nbformat
from nbclient import NotebookClient

path, cwd, executed = sys.argv[1], sys.argv[2], sys.argv[3]
nb = nbformat.read(path, as_version=4)
probe = nbformat.v4.new_code_cell(
    "import importlib.util, json, sys, labkit\\n"
    "print(json.dumps({'executable': sys.executable, 'labkit': labkit.__file__,\\n"
    "    'solutions': importlib.util.find_spec('solutions') is not None,\\n"
    "    'autograder': importlib.util.find_spec('autograder') is not None}))"
)
nb.cells.append(probe)
starts, slow = {}, []
def _start(cell, cell_index, **_):
    starts[cell_index] = time.monotonic()
def _done(cell, cell_index, **_):
    if time.monotonic() - starts[cell_index] > 60:
        slow.append(cell_index)
NotebookClient(
    nb, kernel_name="python3", timeout=90, resources={"metadata": {"path": cwd}},
    on_cell_execute=_start, on_cell_executed=_done,
).execute()
assert not slow, f"cells {slow} waited for their 90 s timeout (a headless widget stall)"
nbformat.write(nb, executed)
print(probe.outputs[0]["text"].strip().splitlines()[-1])
"""


def _dev_packages(tmp_path: Path) -> Path:
    """A folder of links to the dev venv's third-party packages, without the repo's own ones.

    A ``.pth`` line naming the dev venv's site-packages would also expose its ``labkit``
    dist-info (pip would then see labkit as installed); links let us leave those out.
    """
    shared = tmp_path / "dev-packages"
    shared.mkdir()
    dirs = {Path(sysconfig.get_paths()[k]) for k in ("purelib", "platlib")}
    for site in sorted(dirs):
        for entry in sorted(site.iterdir()):
            name = entry.name
            if name.startswith(_REPO_ENTRIES) or name.endswith(".pth"):
                continue
            if not (shared / name).exists():
                (shared / name).symlink_to(entry)
    return shared


def _clean_env(venv: Path, home: Path) -> dict[str, str]:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("PYTHON", "PYTEST", "COVERAGE", "JUPYTER", "IPYTHON", "PIP_"))
        and k not in {"VIRTUAL_ENV", "MPLBACKEND"}
    }
    env.update(
        PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}",
        VIRTUAL_ENV=str(venv),
        PIP_CONFIG_FILE=os.devnull,
        PIP_DISABLE_PIP_VERSION_CHECK="1",
        PIP_NO_INPUT="1",
        JUPYTER_CONFIG_DIR=str(home / "jupyter-config"),
        JUPYTER_DATA_DIR=str(home / "jupyter-data"),
        JUPYTER_RUNTIME_DIR=str(home / "jupyter-runtime"),
        IPYTHONDIR=str(home / "ipython"),
        MPLCONFIGDIR=str(home / "matplotlib"),
        PYTHONNOUSERSITE="1",
    )
    return env


def _require_offline_build_backend() -> None:
    """Fail clearly when the dev venv cannot build the release without a network."""
    import importlib.util

    import setuptools

    major, minor = (int(x) for x in setuptools.__version__.split(".")[:2])
    if (major, minor) < (70, 1) and importlib.util.find_spec("wheel") is None:
        pytest.fail(
            f"the dev venv has setuptools {setuptools.__version__} and no `wheel`: it cannot "
            "build the release offline. The [dev] extra needs setuptools>=70.1 (`make setup`)."
        )


class FreshVenv:
    """A venv outside the repository that sees the dev venv's third-party packages only.

    No ``labkit``, ``solutions`` or ``autograder`` until something is installed into it; its
    commands run in ``work``, a folder that is not the checkout, with a scrubbed environment.
    """

    def __init__(self, tmp_path: Path) -> None:
        _require_offline_build_backend()
        self.venv, self.work = tmp_path / "venv", tmp_path / "work"
        self.work.mkdir()
        self.env = _clean_env(self.venv, tmp_path / "home")
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(self.venv)], check=True)
        site = Path(self.run("-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"))
        self.site = Path(site.as_posix().strip())
        (self.site / "labkit-dev-packages.pth").write_text(f"{_dev_packages(tmp_path)}\n")

    def run(self, *args: str) -> str:
        done = subprocess.run(
            [str(self.venv / "bin" / "python"), *args],
            cwd=self.work,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert done.returncode == 0, (
            f"{args[:3]} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        )
        return done.stdout

    def pip_install(self, *args: str) -> None:
        """``pip install`` offline, without dependencies (they come from the dev venv)."""
        self.run("-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index", *args)

    def packages(self) -> dict[str, bool]:
        """Which of labkit, solutions and autograder this venv can import."""
        probe = (
            "import importlib.util as u, json; "
            "print(json.dumps({m: u.find_spec(m) is not None for m in NAMES}))"
        ).replace("NAMES", repr((*PRIVATE, "labkit")))
        return json.loads(self.run("-c", probe))

    def run_notebook(self, path: Path) -> tuple[dict[str, Any], nbformat.NotebookNode]:
        """Execute a notebook in a real kernel of this venv, in ``work``.

        Returns what the kernel saw (its ``sys.executable``, ``labkit.__file__``, whether
        ``solutions`` and ``autograder`` are importable) and the executed notebook.
        """
        executed = self.work / f"executed-{path.name}"
        out = self.run("-c", _RUN_NOTEBOOK, str(path), str(self.work), str(executed))
        seen = json.loads(out.strip().splitlines()[-1])
        assert Path(seen["executable"]).parent == self.venv / "bin", seen
        assert not Path(seen["labkit"]).resolve().is_relative_to(REPO), seen
        return seen, nbformat.read(executed, as_version=4)


def _errors_and_text(nb: nbformat.NotebookNode) -> tuple[list[str], str]:
    """The error outputs of an executed notebook, and all its printed text."""
    errors, text = [], []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                errors.append(f"{out.get('ename')}: {out.get('evalue')}")
            text.append(str(out.get("text", "")))
            text.append(str(out.get("data", {}).get("text/plain", "")))
    return errors, "\n".join(text)


def _has_picture(nb: nbformat.NotebookNode, source_part: str) -> bool:
    """Whether a cell whose source contains ``source_part`` drew a picture."""
    return any(
        source_part in cell.source
        and any("image/png" in out.get("data", {}) for out in cell.get("outputs", []))
        for cell in nb.cells
        if cell.cell_type == "code"
    )


def test_release_installs_in_a_fresh_venv_and_runs_notebook_00(
    release: Path, tmp_path: Path
) -> None:
    copy = copy_of(release, tmp_path)
    fresh = FreshVenv(tmp_path)
    assert fresh.packages() == {"solutions": False, "autograder": False, "labkit": False}

    # what `make lab` does, offline: an editable install of the release, nothing else
    fresh.pip_install("-e", str(copy))
    assert fresh.packages() == {"solutions": False, "autograder": False, "labkit": True}
    where = fresh.run("-c", "import labkit; print(labkit.__file__)").strip()
    assert Path(where).resolve().is_relative_to(copy.resolve())

    seen, _ = fresh.run_notebook(copy / "notebooks" / "00_robot_world.ipynb")
    assert Path(seen["labkit"]).resolve().is_relative_to(copy.resolve()), seen
    assert seen["solutions"] is False and seen["autograder"] is False, seen


def test_release_pip_install_dot_runs_its_notebooks(release: Path, tmp_path: Path) -> None:
    """`pip install .` (not editable) in the release, then its notebooks run.

    labkit and its data land in site-packages, and the notebooks, stubs and all, run top to
    bottom from a folder that is not the release.
    """
    copy = copy_of(release, tmp_path)
    fresh = FreshVenv(tmp_path)
    fresh.pip_install(str(copy))
    assert fresh.packages() == {"solutions": False, "autograder": False, "labkit": True}
    data = fresh.run("-c", "import labkit.data as d; print(d.INTEL_LOG); print(d.LOGS_DIR)")
    for line in data.split():
        assert Path(line).exists() and Path(line).is_relative_to(fresh.site), data
    shutil.rmtree(copy)  # nothing may need the folder it was installed from
    executed = {}
    for name in ("00_robot_world.ipynb", "02_occupancy_mapping.ipynb"):
        seen, executed[name] = fresh.run_notebook(release / "notebooks" / name)
        assert Path(seen["labkit"]).is_relative_to(fresh.site), seen
        errors, text = _errors_and_text(executed[name])
        assert not errors, (name, errors)
        assert "not found" not in text, (name, text[-2000:])
    # the Intel log's reference map is drawn whatever the student has written so far
    assert _has_picture(executed["00_robot_world.ipynb"], "INTEL_MAP_PNG")


def test_wheel_installs_outside_the_checkout_and_runs_notebooks_00_and_02(
    tmp_path: Path,
) -> None:
    """The repository's wheel carries labkit's data.

    Solved notebooks 00 and 02 run from it in a folder that is not the checkout, Intel log and
    usable-range pictures included.
    """
    source = tmp_path / "source"  # build from a copy: setuptools writes build/ and egg-info
    for name in ("pyproject.toml", "README.md"):
        (source / name).parent.mkdir(exist_ok=True)
        shutil.copy2(REPO / name, source / name)
    for name in ("labkit", *PRIVATE):
        shutil.copytree(
            REPO / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
        )
    wheels = tmp_path / "wheels"
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation"]
    build += ["--no-index", "--quiet", "-w", str(wheels), str(source)]
    env = {**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"}
    subprocess.run(build, check=True, capture_output=True, env=env)
    (wheel,) = wheels.glob("labkit-*.whl")
    shutil.rmtree(source)

    fresh = FreshVenv(tmp_path)
    fresh.pip_install(str(wheel))
    assert fresh.packages() == {"solutions": True, "autograder": True, "labkit": True}
    solved = tmp_path / "solved"
    from autograder.solve import main as solve_main

    notebooks = [
        REPO / "notebooks" / n for n in ("00_robot_world.ipynb", "02_occupancy_mapping.ipynb")
    ]
    assert solve_main(["--out", str(solved), *map(str, notebooks)]) == 0
    for path in notebooks:
        seen, nb = fresh.run_notebook(solved / path.name)
        assert Path(seen["labkit"]).is_relative_to(fresh.site), seen
        errors, text = _errors_and_text(nb)
        assert not errors, (path.name, errors)
        assert "not found" not in text and "not implemented yet" not in text, text[-2000:]
        assert _has_picture(nb, "INTEL_MAP_PNG"), f"{path.name}: no picture of the Intel map"
    # notebook 02 (g): the Intel map with and without a usable range, side by side
    assert _has_picture(nb, "outline = hull.points"), "no usable-range comparison in notebook 02"
