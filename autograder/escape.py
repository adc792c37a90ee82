"""Hostile text made safe for where it goes: Markdown, HTML, a terminal.

Every string that comes from a submission (test messages quoting a student's values, exception
messages, file names) is hostile text. It reaches three kinds of reader, each with its own
escaping, applied by the report templates (:mod:`autograder.templating`) and the command line:

- **Markdown** (``feedback.md``, ``summary.md``, rendered by Jupyter, GitLab, an LMS):
  :func:`markdown_text` drops control characters and escapes what Markdown could read as
  syntax, so no student text can open a tag (``<script>``, ``<img onerror>``), a link
  (``[x](javascript:...)``), an image, a table cell or a heading;
- **HTML** (``feedback.html``): :func:`html_text`, ``html.escape`` after dropping control
  characters; the pages also carry a Content-Security-Policy that allows no script at all;
- **a terminal** (the single-file command line, Gradescope's log): :func:`terminal_text`
  shows control characters as visible escapes, so ``\\x1b[1A\\x1b[2K\\r`` cannot overwrite a
  line.
"""

from __future__ import annotations

import html
import re
import unicodedata

__all__ = ["html_text", "markdown_text", "plain_text", "terminal_text"]

# C0 and C1 controls, DEL, and the Unicode format characters that reorder or hide text (bidi
# embeddings, overrides and isolates; zero-width joiners are harmless and kept).
_CONTROLS = re.compile(
    "[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069\ufeff]"
)
_ENTITIES = {"&": "&amp;", "<": "&lt;", ">": "&gt;"}
# What Markdown (CommonMark, GFM, Jupyter's MathJax) could read as syntax in a line of text:
# links and images ([ ] !), code and emphasis (` * _ ~), table cells (|), headings (#), math
# ($) and our own escapes (\). Quotes, parentheses and the rest are inert once these are.
_PUNCTUATION = frozenset("\\`*_[]|!~#$")


def _without_controls(text: str, newlines: bool) -> str:
    text = str(text).replace("\r\n", "\n").replace("\r", "\n").replace("\t", " ")
    text = _CONTROLS.sub("", text)
    return text if newlines else text.replace("\n", " ")


def markdown_text(text: object) -> str:
    """``text`` as inert Markdown on one line: shown as written, interpreted as nothing.

    Examples
    --------
    >>> print(markdown_text("<script>x</script> | ![a](javascript:b)\\r*"))
    &lt;script&gt;x&lt;/script&gt; \\| \\!\\[a\\](javascript:b) \\*
    """
    out = []
    for c in _without_controls(str(text), newlines=False):
        if c in _ENTITIES:
            out.append(_ENTITIES[c])
        elif c in _PUNCTUATION:
            out.append("\\" + c)
        else:
            out.append(c)
    return "".join(out)


def html_text(text: object) -> str:
    """``text`` escaped for HTML, control characters dropped, newlines kept."""
    return html.escape(_without_controls(str(text), newlines=True), quote=True)


def terminal_text(text: object) -> str:
    """``text`` safe to print on a terminal: control characters shown as escapes.

    Examples
    --------
    >>> terminal_text("ok\\x1b[1A\\x1b[2K\\rall tests passed")
    'ok\\\\x1b[1A\\\\x1b[2K\\\\rall tests passed'
    """
    out = []
    for c in str(text):
        if c in "\n\t" or not (
            _CONTROLS.match(c) or unicodedata.category(c) in {"Cc", "Cf", "Zl", "Zp"}
        ):
            out.append(c)
        else:
            out.append(c.encode("unicode_escape").decode("ascii"))
    return "".join(out)


def plain_text(text: object, newlines: bool = True) -> str:
    """``text`` without control characters (for plain-text outputs such as Gradescope's)."""
    return _without_controls(str(text), newlines=newlines)
