"""Markers of the hidden tests that :mod:`autograder.plugin` does not register yet.

The grader runs the hidden tests with ``--strict-markers`` and ``--confcutdir`` at this folder,
so this conftest is loaded and an unknown marker would stop grading. ``misconception(text)``
names the typical mistake a test catches (for the class summary); ``hint(text)`` is a hint for
the student, without hidden inputs. Once the plugin registers both, this file can go (a marker
registered twice is harmless).
"""

from __future__ import annotations

import pytest

MARKERS = {
    "misconception": "misconception(text): the typical mistake a hidden test catches",
    "hint": "hint(text): a student-facing hint for a failing hidden test, no hidden values",
}


def pytest_configure(config: pytest.Config) -> None:
    """Register the markers the plugin does not (yet) register."""
    known = {line.split("(")[0].split(":")[0] for line in config.getini("markers")}
    for name, line in MARKERS.items():
        if name not in known:
            config.addinivalue_line("markers", line)
