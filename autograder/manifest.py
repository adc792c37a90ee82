"""What is public: the one list that the jail, the student release and the Gradescope bundle read.

The kit's packages are of two kinds. :data:`PUBLIC_PACKAGE` (``labkit``, its data included as
package data under ``labkit/data``) is what students get and what student code may see: the
release copies it (:data:`PUBLIC_SOURCES`, with the notebooks), and the jail binds its folder
read-only and nothing else of the repository. :data:`PRIVATE_PACKAGES` (``solutions``,
``autograder``) never reach a student: the release leaves them behind, the jail hides them
wherever they are installed, and only the Gradescope bundle, which runs on the instructors'
side, carries them (:data:`GRADER_PACKAGES`).

Standard library only, no imports of the kit: :mod:`autograder.jail.sandbox`,
:mod:`autograder.release` and :mod:`autograder.gradescope` read it.
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "GRADER_PACKAGES",
    "PRIVATE_PACKAGES",
    "PUBLIC_PACKAGE",
    "PUBLIC_SOURCES",
    "REPO",
    "REQUIRED_DATA",
]

REPO = Path(__file__).resolve().parents[1]
"""The repository (or unpacked bundle) the grader runs from: the folder that holds the packages."""

PUBLIC_PACKAGE = "labkit"
"""The package students get; the only folder of the repository the jail binds."""

PRIVATE_PACKAGES: tuple[str, ...] = ("solutions", "autograder")
"""The instructors' packages: never in the release, hidden inside the jail."""

PUBLIC_SOURCES: tuple[str, ...] = (PUBLIC_PACKAGE, "notebooks")
"""Every folder of the repository that the release copies from (all the rest stays behind)."""

REQUIRED_DATA: tuple[str, ...] = ("worlds", "logs", "fixtures", "carmen")
"""The folders of ``labkit/data/`` without which the notebooks cannot run."""

GRADER_PACKAGES: tuple[str, ...] = (PUBLIC_PACKAGE, *PRIVATE_PACKAGES)
"""The packages the Gradescope bundle copies: the kit, its solutions and the grader."""
