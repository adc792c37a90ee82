"""The files the grader writes from templates: one place, one way to render them.

The templates are package data in ``autograder/templates/`` (Jinja2, undefined names are
errors): the student release's ``Makefile``, ``README.md``, ``.gitignore`` and
``requirements.txt``; Gradescope's ``setup.sh`` and ``run_autograder``; each student's
``feedback.md`` and ``feedback.html``, two renderings of one record.

Three environments, by what the output is read as:

- ``"markdown"``: every ``{{ value }}`` goes through :func:`autograder.escape.markdown_text`
  (no way to forget it: a template marks trusted Markdown with ``|safe_markdown``);
- ``"html"``: autoescaped, control characters dropped first (:func:`~autograder.escape.html_text`);
- ``"plain"``: values as they are (scripts and files the kit writes from its own values).
"""

from __future__ import annotations

import functools
from typing import Any, Literal

import jinja2

from autograder.escape import markdown_text, plain_text

__all__ = ["render"]

Kind = Literal["markdown", "html", "plain"]


class _Trusted(str):
    """Markdown the template itself composed (not student text): not escaped again."""


def _markdown_finalize(value: object) -> str:
    return value if isinstance(value, _Trusted) else markdown_text(value)


@functools.cache
def _environment(kind: Kind) -> jinja2.Environment:
    options: dict[str, Any] = {
        "loader": jinja2.PackageLoader("autograder", "templates"),
        "undefined": jinja2.StrictUndefined,
        "keep_trailing_newline": True,
        "trim_blocks": True,
        "lstrip_blocks": True,
    }
    if kind == "markdown":
        env = jinja2.Environment(autoescape=False, finalize=_markdown_finalize, **options)
        env.filters["safe_markdown"] = _Trusted
    elif kind == "html":
        env = jinja2.Environment(autoescape=True, finalize=plain_text, **options)
    else:
        env = jinja2.Environment(autoescape=False, **options)
    return env


def render(name: str, kind: Kind = "plain", **context: Any) -> str:
    """Render the template ``name`` (a path under ``autograder/templates``) with ``context``.

    Examples
    --------
    >>> text = render("release/gitignore")
    >>> ".venv/" in text.splitlines()
    True
    """
    return _environment(kind).get_template(name).render(**context)
